//! Floor plans: the static world of a building instead of the rectangular hall. A plan comes
//! from a ROS `map_server` occupancy map (read by `qftr-scenarios` into a
//! [`MapRaster`](crate::map::MapRaster), see [`crate::map`]), from `[[wall]]` polylines
//! written by hand, or from the building generator (`[building] kind`, [`crate::building`]);
//! the robot follows `[[waypoint]]`s through it (`[route]`).

use crate::config::{MapConfig, WaypointConfig};
use crate::error::SimError;
use crate::geom::{Shape2, norm, sub};
use crate::map::{Cell, MapRaster};
use crate::scene::StaticObject;

/// A box's four faces as wall segments.
pub(crate) fn box_faces(shape: &Shape2) -> Vec<[[f64; 2]; 2]> {
    match *shape {
        Shape2::Box { center, half, yaw } => {
            let (s, c) = yaw.sin_cos();
            let p = |u: f64, v: f64| {
                let (dx, dy) = (u * half[0], v * half[1]);
                [center[0] + c * dx - s * dy, center[1] + s * dx + c * dy]
            };
            let k = [p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)];
            (0..4).map(|i| [k[i], k[(i + 1) % 4]]).collect()
        }
        Shape2::Segment { a, b } => vec![[a, b]],
        Shape2::Circle { .. } => Vec::new(),
    }
}

/// An axis-aligned box over `[x0, y0, x1, y1]`.
pub(crate) fn rect(r: [f64; 4]) -> Shape2 {
    Shape2::Box {
        center: [(r[0] + r[2]) / 2.0, (r[1] + r[3]) / 2.0],
        half: [(r[2] - r[0]) / 2.0, (r[3] - r[1]) / 2.0],
        yaw: 0.0,
    }
}

/// A wall of `thickness` from `a` to `b` (its ends squared off, reaching `thickness / 2` past
/// the points so that the pieces of a polyline overlap at the corners).
pub(crate) fn wall_box(a: [f64; 2], b: [f64; 2], thickness: f64) -> Shape2 {
    let d = sub(b, a);
    let len = norm(d);
    Shape2::Box {
        center: [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
        half: [len / 2.0 + thickness / 2.0, thickness / 2.0],
        yaw: d[1].atan2(d[0]),
    }
}

/// The static world of a plan: what the simulation builds its scene, obstacles and route from.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PlanGeometry {
    /// Solid wall boxes (their faces are the scene's walls).
    pub(crate) walls: Vec<Shape2>,
    /// Furniture and structure.
    pub(crate) objects: Vec<StaticObject>,
    /// Regions nobody walks into but beams pass (a map's unknown cells).
    pub(crate) no_walk: Vec<Shape2>,
    /// The extent `[x0, y0, x1, y1]`, metres.
    pub(crate) bounds: [f64; 4],
    /// The robot's route.
    pub(crate) route: Vec<WaypointConfig>,
    /// A map's cleaned cells, whose occupied ones are the first `map_walls` of `walls`: beams
    /// are cast on the cells ([`crate::raster_caster`]), not on those boxes' faces.
    pub(crate) map: Option<MapRaster>,
    /// How many of `walls`, from the first, are a map's occupied cells.
    pub(crate) map_walls: usize,
}

impl PlanGeometry {
    /// The plan of `cfg` (`None`: the hall): `generated`, the building the generator laid
    /// out when `[building] kind` asks for one (see [`crate::building`]), or a map and / or
    /// hand walls; with the configuration's waypoints.
    pub(crate) fn of(
        cfg: &crate::SimConfig,
        generated: Option<PlanGeometry>,
    ) -> Result<Option<PlanGeometry>, SimError> {
        let mut plan = if let Some(building) = generated {
            building
        } else if cfg.occupancy.is_some() || !cfg.wall.is_empty() {
            let mut p = PlanGeometry {
                walls: Vec::new(),
                objects: Vec::new(),
                no_walk: Vec::new(),
                bounds: [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ],
                route: Vec::new(),
                map: None,
                map_walls: 0,
            };
            if let Some(grid) = &cfg.occupancy {
                p.add_map(grid, &cfg.map);
            }
            for w in &cfg.wall {
                for pair in w.points.windows(2) {
                    let b = wall_box(pair[0], pair[1], w.thickness_m);
                    p.grow(&b);
                    p.walls.push(b);
                }
            }
            if cfg.waypoint.is_empty() {
                return Err(SimError::config(
                    "waypoint",
                    "a plan from [map] or [[wall]] needs at least one [[waypoint]]: the robot starts at the first",
                ));
            }
            p
        } else {
            return Ok(None);
        };
        if !cfg.waypoint.is_empty() {
            plan.route = cfg.waypoint.clone();
        }
        Ok(Some(plan))
    }

    fn grow(&mut self, s: &Shape2) {
        let b = crate::spatial::bbox(s);
        self.bounds = [
            self.bounds[0].min(b[0]),
            self.bounds[1].min(b[1]),
            self.bounds[2].max(b[2]),
            self.bounds[3].max(b[3]),
        ];
    }

    fn add_map(&mut self, grid: &MapRaster, map: &MapConfig) {
        let clean = grid.cleaned(map.speck_m2, map.close_m);
        let r = grid.resolution;
        self.bounds = [
            self.bounds[0].min(grid.origin[0]),
            self.bounds[1].min(grid.origin[1]),
            self.bounds[2].max(grid.origin[0] + grid.width as f64 * r),
            self.bounds[3].max(grid.origin[1] + grid.height as f64 * r),
        ];
        debug_assert!(self.walls.is_empty(), "a map's walls come first");
        self.walls
            .extend(clean.rectangles(Cell::Occupied).into_iter().map(rect));
        self.map_walls = self.walls.len();
        self.no_walk
            .extend(clean.rectangles(Cell::Unknown).into_iter().map(rect));
        self.map = Some(clean);
    }

    /// The start pose: on the first waypoint, facing the second (or +x).
    pub(crate) fn start(&self) -> qftr_core::scan::Pose2 {
        let p = |w: &WaypointConfig| [w.x_m, w.y_m];
        match self.route.as_slice() {
            [] => qftr_core::scan::Pose2::new(
                (self.bounds[0] + self.bounds[2]) / 2.0,
                (self.bounds[1] + self.bounds[3]) / 2.0,
                0.0,
            ),
            [a] => qftr_core::scan::Pose2::new(a.x_m, a.y_m, 0.0),
            [a, b, ..] => {
                let d = sub(p(b), p(a));
                qftr_core::scan::Pose2::new(a.x_m, a.y_m, d[1].atan2(d[0]))
            }
        }
    }

    /// Every wall face.
    pub(crate) fn wall_segments(&self) -> Vec<[[f64; 2]; 2]> {
        self.walls.iter().flat_map(box_faces).collect()
    }

    /// The plan as a scene: the wall faces and the objects (`length_m` and `width_m` are the
    /// plan's upper bounds).
    pub(crate) fn scene(&self, opening_m: f64) -> crate::scene::Scene {
        crate::scene::Scene {
            length_m: self.bounds[2],
            width_m: self.bounds[3],
            opening_m,
            walls: self.wall_segments(),
            objects: self.objects.clone(),
        }
    }
}

/// The walkable region of plan `p` around `obstacles`, connected to the robot's `start`;
/// an error when the start is not in free space or the crowd does not fit.
pub(crate) fn walk_of(
    p: &PlanGeometry,
    cfg: &crate::SimConfig,
    obstacles: &crate::spatial::Obstacles,
    start: qftr_core::scan::Pose2,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Result<crate::walk::Walk, SimError> {
    let field = if cfg.waypoint.is_empty() {
        "building.kind"
    } else {
        "waypoint[0].x_m"
    };
    let route = p.route.iter().map(|w| [w.x_m, w.y_m]).collect();
    let walk = crate::walk::Walk::new(p.bounds, obstacles, [start.x, start.y], route, rng)
        .map_err(|e| SimError::config(field, e))?;
    // The robot is kinematic: a leg through a wall would drive it through the wall.
    for (i, leg) in p.route.windows(2).enumerate() {
        let (a, b) = ([leg[0].x_m, leg[0].y_m], [leg[1].x_m, leg[1].y_m]);
        if !walk.in_sight(a, b) {
            let f = if cfg.waypoint.is_empty() {
                "building.kind".to_string()
            } else {
                // The point that is off the free space: the leg's start, or its end.
                format!("waypoint[{}].x_m", if walk.walkable(a) { i + 1 } else { i })
            };
            return Err(SimError::config(
                f,
                format!(
                    "the route's leg from ({:.2}, {:.2}) to ({:.2}, {:.2}) leaves the free space the start reaches (it crosses a wall, furniture or unknown cells, or comes within {:.2} m of them)",
                    a[0],
                    a[1],
                    b[0],
                    b[1],
                    crate::walk::CLEARANCE
                ),
            ));
        }
    }
    let people = u64::from(cfg.crowd.people) + u64::from(cfg.crowd.standing);
    let room = (walk.area() / 1.5).floor() as u64;
    if people > room {
        return Err(SimError::config(
            "crowd.people",
            format!(
                "{people} people do not fit the {:.0} m^2 the robot's start reaches (at most {room})",
                walk.area()
            ),
        ));
    }
    Ok(walk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::WallConfig;

    #[test]
    fn box_faces_close_around_the_box() {
        let f = box_faces(&rect([0.0, 0.0, 2.0, 1.0]));
        assert_eq!(f.len(), 4);
        assert_eq!(f[0], [[0.0, 0.0], [2.0, 0.0]]);
        assert_eq!(f[3][1], [0.0, 0.0]);
    }

    /// A hand-written plan: a room of `[[wall]]`s with a route inside simulates; a route
    /// through a wall, a start in a wall, a plan without waypoints are errors naming the key.
    #[test]
    fn hand_walls_make_a_plan_and_bad_routes_are_named() {
        let mut cfg = crate::SimConfig {
            wall: vec![
                WallConfig {
                    points: vec![[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0], [0.0, 0.0]],
                    thickness_m: 0.2,
                },
                WallConfig {
                    points: vec![[5.0, 0.0], [5.0, 4.0]],
                    thickness_m: 0.1,
                },
            ],
            ..crate::SimConfig::default()
        };
        cfg.crowd.people = 3;
        cfg.crowd.max_group_size = 1;
        cfg.phase = vec![crate::PhaseConfig {
            duration_s: 3.0,
            robot_speed_mps: 0.4,
            ..crate::PhaseConfig::default()
        }];
        let wp = |x: f64, y: f64| WaypointConfig {
            x_m: x,
            y_m: y,
            ..WaypointConfig::default()
        };
        let field = |cfg: &crate::SimConfig| match crate::Simulation::new(cfg, 1) {
            Err(SimError::Config { field, .. }) => field,
            Err(e) => format!("{e}"),
            Ok(_) => "ok".into(),
        };
        assert_eq!(field(&cfg), "waypoint");
        cfg.waypoint = vec![wp(2.0, 2.0), wp(2.0, 5.0), wp(8.0, 5.0), wp(8.0, 2.0)];
        assert_eq!(field(&cfg), "ok");
        let sim = crate::Simulation::new(&cfg, 1).unwrap();
        // Each polyline piece is a box: 4 + 1 boxes, 4 faces each.
        assert_eq!(sim.scene().walls.len(), 20);
        assert!((sim.true_pose().theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        cfg.waypoint = vec![wp(2.0, 2.0), wp(8.0, 2.0)];
        assert_eq!(field(&cfg), "waypoint[1].x_m");
        cfg.waypoint = vec![wp(5.0, 2.0), wp(8.0, 2.0)];
        assert_eq!(field(&cfg), "waypoint[0].x_m");
        cfg.waypoint = vec![wp(2.0, 2.0), wp(2.0, 5.0)];
        cfg.wall[0].points.truncate(1);
        assert_eq!(field(&cfg), "wall[0].points");
    }
}
