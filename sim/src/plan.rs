//! Floor plans: the static world of a building instead of the rectangular hall. A plan comes
//! from a ROS `map_server` occupancy map (read by `qftr-scenarios` into an [`OccupancyGrid`]),
//! from `[[wall]]` polylines written by hand, or from the building generator
//! (`[building] kind`, [`crate::building`]); the robot follows `[[waypoint]]`s through it
//! ([`RouteConfig`]).
//!
//! An occupancy map becomes geometry as the ROS navigation stack reads it: a cell is occupied,
//! free or unknown by `map_server`'s thresholds. SLAM noise is cleaned first: occupied specks
//! smaller than `map.speck_m2` become free, and a morphological closing of the occupied cells
//! (a square of side `map.close_m`) fills the thin free streaks that beams through windows
//! and gaps leave across walls. The occupied cells are then merged into rectangles (runs of
//! a row, stacked while the next row has the same run), each a wall box whose four faces are
//! wall segments. Unknown cells are **not walkable** (people keep out of them as of a wall),
//! but **beams pass them**: unknown is space the mapping laser never saw (beyond its range, or
//! behind glass), not something that returns light.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::geom::{Shape2, norm, sub};
use crate::scene::StaticObject;

/// `[map]`: a ROS map_server map as the static world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapConfig {
    /// The map's YAML file, relative to the scenario file ("" for none); `qftr-scenarios`
    /// reads it into [`SimConfig::occupancy`](crate::SimConfig::occupancy).
    pub file: String,
    /// Occupied specks (8-connected) smaller than this become free, m^2.
    pub speck_m2: f64,
    /// Free streaks narrower than this across occupied cells are closed, metres.
    pub close_m: f64,
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            file: String::new(),
            speck_m2: 0.01,
            close_m: 0.1,
        }
    }
}

/// `[[wall]]`: a wall written by hand, a polyline with a thickness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallConfig {
    /// The polyline's points, `[x, y]` metres in the map's frame (at least two).
    pub points: Vec<[f64; 2]>,
    /// The wall's thickness, metres.
    pub thickness_m: f64,
}

impl Default for WallConfig {
    fn default() -> Self {
        Self {
            points: Vec::new(),
            thickness_m: 0.15,
        }
    }
}

/// `[[waypoint]]`: a point of the robot's route, in the map's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaypointConfig {
    /// x, metres.
    pub x_m: f64,
    /// y, metres.
    pub y_m: f64,
    /// Speed on the leg leaving this waypoint, m/s (default: the phase's `robot_speed_mps`).
    pub speed_mps: Option<f64>,
    /// Time the robot waits on reaching this waypoint, seconds.
    pub pause_s: f64,
}

impl Default for WaypointConfig {
    fn default() -> Self {
        Self {
            x_m: 0.0,
            y_m: 0.0,
            speed_mps: None,
            pause_s: 0.0,
        }
    }
}

/// What the robot does after the last waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RouteEnd {
    /// Follows the waypoints back to the first, then forth again (the default).
    #[default]
    Back,
    /// Drives from the last waypoint to the first and round again.
    Loop,
    /// Stops at the last waypoint.
    Stop,
}

/// `[route]`: how the robot follows its waypoints: a differential-drive (wheelchair) base.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RouteConfig {
    /// After the last waypoint: back, loop or stop.
    pub then: RouteEnd,
    /// Largest linear acceleration (and braking), m/s^2.
    pub max_accel_mps2: f64,
    /// Largest turn rate, degrees/s.
    pub max_turn_rate_dps: f64,
    /// Largest angular acceleration, degrees/s^2.
    pub max_turn_accel_dps2: f64,
}

impl Default for RouteConfig {
    fn default() -> Self {
        Self {
            then: RouteEnd::Back,
            max_accel_mps2: 0.5,
            max_turn_rate_dps: 45.0,
            max_turn_accel_dps2: 90.0,
        }
    }
}

/// Which building the generator lays out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BuildingKind {
    /// No building: the hall (or a map, or `[[wall]]`s).
    #[default]
    None,
    /// A corridor with offices on both sides: doorways, desks and chairs.
    OfficeFloor,
    /// A wide corridor with wards: beds on legs, chairs, bins, benches in the corridor.
    HospitalWard,
    /// An open atrium: pillars, benches, plant pots, a cafe corner of tables and chairs.
    Atrium,
    /// A station concourse: rows of pillars, benches, bins, kiosks and side exits.
    StationConcourse,
    /// Domain randomisation: each seed draws its plan, crowd, robot and sensor settings
    /// (the simulator's `mix` module).
    Mix,
}

/// `[building]`: a generated building filling `hall.length_m` x `hall.width_m`, a new layout
/// per seed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BuildingConfig {
    /// The kind of building (`none`: the hall).
    pub kind: BuildingKind,
}

/// One cell of an occupancy map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Cell {
    /// Free space.
    Free,
    /// An obstacle.
    Occupied,
    /// Never observed.
    Unknown,
}

/// An occupancy map: what `qftr-scenarios` reads from a ROS map (rows from the bottom: cell
/// `(i, j)` covers `x in origin.x + [i, i + 1) * resolution`, `y` likewise with `j`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Side of a cell, metres.
    pub resolution: f64,
    /// The map frame's coordinates of the lower-left corner of cell (0, 0), metres.
    pub origin: [f64; 2],
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major cells, the bottom row first.
    pub cells: Vec<Cell>,
}

impl OccupancyGrid {
    fn at(&self, i: usize, j: usize) -> Cell {
        self.cells[j * self.width + i]
    }

    /// The map with SLAM noise cleaned: occupied components of fewer than `speck_m2` become
    /// free, then the occupied cells are closed by a square of side `close_m`.
    pub fn cleaned(&self, speck_m2: f64, close_m: f64) -> OccupancyGrid {
        let (w, h) = (self.width, self.height);
        let mut out = self.clone();
        let min_cells = (speck_m2 / (self.resolution * self.resolution)).round() as usize;
        if min_cells > 1 {
            let mut seen = vec![false; w * h];
            let mut stack = Vec::new();
            let mut comp = Vec::new();
            for start in 0..w * h {
                if seen[start] || self.cells[start] != Cell::Occupied {
                    continue;
                }
                seen[start] = true;
                stack.push(start);
                comp.clear();
                while let Some(c) = stack.pop() {
                    comp.push(c);
                    let (i, j) = ((c % w) as i64, (c / w) as i64);
                    for dj in -1..=1 {
                        for di in -1..=1 {
                            let (ni, nj) = (i + di, j + dj);
                            if ni < 0 || nj < 0 || ni >= w as i64 || nj >= h as i64 {
                                continue;
                            }
                            let n = nj as usize * w + ni as usize;
                            if !seen[n] && self.cells[n] == Cell::Occupied {
                                seen[n] = true;
                                stack.push(n);
                            }
                        }
                    }
                }
                if comp.len() < min_cells {
                    for &c in &comp {
                        out.cells[c] = Cell::Free;
                    }
                }
            }
        }
        let k = ((close_m / self.resolution / 2.0).round() as usize).min(50);
        if k > 0 {
            let occ: Vec<bool> = out.cells.iter().map(|c| *c == Cell::Occupied).collect();
            let dilated = box_filter(&occ, w, h, k, true);
            let closed = box_filter(&dilated, w, h, k, false);
            for (c, &o) in out.cells.iter_mut().zip(&closed) {
                if o && *c != Cell::Occupied {
                    *c = Cell::Occupied;
                }
            }
        }
        out
    }

    /// The cells equal to `what` as few axis-aligned rectangles `[x0, y0, x1, y1]` (map frame,
    /// metres): runs along each row, stacked while the rows above have the same run.
    pub fn rectangles(&self, what: Cell) -> Vec<[f64; 4]> {
        let (w, h) = (self.width, self.height);
        // Open rectangles: (i0, i1 exclusive, j0).
        let mut open: Vec<(usize, usize, usize)> = Vec::new();
        let mut done = Vec::new();
        for j in 0..=h {
            let mut runs = Vec::new();
            if j < h {
                let mut i = 0;
                while i < w {
                    if self.at(i, j) == what {
                        let s = i;
                        while i < w && self.at(i, j) == what {
                            i += 1;
                        }
                        runs.push((s, i));
                    } else {
                        i += 1;
                    }
                }
            }
            let mut next = Vec::new();
            for (i0, i1, j0) in open.drain(..) {
                if let Some(k) = runs.iter().position(|r| *r == (i0, i1)) {
                    runs.remove(k);
                    next.push((i0, i1, j0));
                } else {
                    done.push((i0, i1, j0, j));
                }
            }
            next.extend(runs.into_iter().map(|(a, b)| (a, b, j)));
            open = next;
        }
        let r = self.resolution;
        done.into_iter()
            .map(|(i0, i1, j0, j1)| {
                [
                    self.origin[0] + i0 as f64 * r,
                    self.origin[1] + j0 as f64 * r,
                    self.origin[0] + i1 as f64 * r,
                    self.origin[1] + j1 as f64 * r,
                ]
            })
            .collect()
    }
}

/// Dilation (`max`) or erosion (`!max`) of a binary image by a square of half side `k`
/// (separable: rows, then columns). Outside the image counts as unset for a dilation and as
/// set for an erosion (a closing leaves the border as it was).
fn box_filter(src: &[bool], w: usize, h: usize, k: usize, max: bool) -> Vec<bool> {
    let pass = |src: &[bool], along_x: bool| -> Vec<bool> {
        let mut out = vec![false; w * h];
        let (n_lines, len) = if along_x { (h, w) } else { (w, h) };
        for line in 0..n_lines {
            let idx = |t: usize| {
                if along_x { line * w + t } else { t * w + line }
            };
            // Running count of set cells in the window.
            let mut count = 0usize;
            let window = 2 * k + 1;
            for t in 0..(len + k) {
                if t < len && src[idx(t)] {
                    count += 1;
                }
                if t >= window && src[idx(t - window)] {
                    count -= 1;
                }
                if t >= k {
                    let c = t - k;
                    let lo = c.saturating_sub(k);
                    let hi = (c + k).min(len - 1);
                    let inside = hi - lo + 1;
                    out[idx(c)] = if max { count > 0 } else { count == inside };
                }
            }
        }
        out
    };
    let rows = pass(src, true);
    pass(&rows, false)
}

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
}

impl PlanGeometry {
    /// The plan of `cfg` (`None`: the hall): a generated building, or a map and / or hand
    /// walls with the configuration's waypoints. Generated buildings draw from `rng`.
    pub(crate) fn of(
        cfg: &crate::SimConfig,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) -> Result<Option<PlanGeometry>, SimError> {
        let mut plan = if cfg.building.kind != BuildingKind::None {
            crate::building::generate(cfg.building.kind, &cfg.hall, rng)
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

    fn add_map(&mut self, grid: &OccupancyGrid, map: &MapConfig) {
        let clean = grid.cleaned(map.speck_m2, map.close_m);
        let r = grid.resolution;
        self.bounds = [
            self.bounds[0].min(grid.origin[0]),
            self.bounds[1].min(grid.origin[1]),
            self.bounds[2].max(grid.origin[0] + grid.width as f64 * r),
            self.bounds[3].max(grid.origin[1] + grid.height as f64 * r),
        ];
        self.walls
            .extend(clean.rectangles(Cell::Occupied).into_iter().map(rect));
        self.no_walk
            .extend(clean.rectangles(Cell::Unknown).into_iter().map(rect));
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

/// Checks the plan keys of `cfg`; the error names the key at fault.
pub(crate) fn check(cfg: &crate::SimConfig) -> Result<(), SimError> {
    let bad = |f: String, r: String| Err(SimError::config(f, r));
    if !cfg.map.file.is_empty() && cfg.occupancy.is_none() {
        return bad(
            "map.file".into(),
            format!(
                "`{}` was not read (qftr-scenarios reads map files)",
                cfg.map.file
            ),
        );
    }
    if !(cfg.map.speck_m2.is_finite() && (0.0..=100.0).contains(&cfg.map.speck_m2)) {
        return bad("map.speck_m2".into(), "must be in [0, 100] m^2".into());
    }
    if !(cfg.map.close_m.is_finite() && (0.0..=2.0).contains(&cfg.map.close_m)) {
        return bad("map.close_m".into(), "must be in [0, 2] m".into());
    }
    if let Some(g) = &cfg.occupancy
        && (g.cells.len() != g.width * g.height
            || g.width == 0
            || g.height == 0
            || !(g.resolution.is_finite() && g.resolution > 0.0))
    {
        return bad(
            "map.file".into(),
            "the map has no cells or a bad resolution".into(),
        );
    }
    for (i, w) in cfg.wall.iter().enumerate() {
        if w.points.len() < 2 {
            return bad(
                format!("wall[{i}].points"),
                format!("a wall needs at least 2 points, got {}", w.points.len()),
            );
        }
        if w.points
            .iter()
            .flatten()
            .any(|v| !v.is_finite() || v.abs() > 1.0e4)
        {
            return bad(
                format!("wall[{i}].points"),
                "points must be finite, within 10 km".into(),
            );
        }
        if !(w.thickness_m.is_finite() && w.thickness_m > 0.0 && w.thickness_m <= 5.0) {
            return bad(
                format!("wall[{i}].thickness_m"),
                format!("must be in (0, 5] m, got {}", w.thickness_m),
            );
        }
    }
    for (i, p) in cfg.waypoint.iter().enumerate() {
        if !(p.x_m.is_finite() && p.y_m.is_finite()) {
            return bad(format!("waypoint[{i}].x_m"), "must be finite".into());
        }
        if let Some(s) = p.speed_mps
            && !(s.is_finite() && s > 0.0 && s <= 3.0)
        {
            return bad(
                format!("waypoint[{i}].speed_mps"),
                format!("must be in (0, 3] m/s, got {s}"),
            );
        }
        if !(p.pause_s.is_finite() && (0.0..=1.0e4).contains(&p.pause_s)) {
            return bad(
                format!("waypoint[{i}].pause_s"),
                format!("must be in [0, 10000] s, got {}", p.pause_s),
            );
        }
    }
    if !cfg.waypoint.is_empty()
        && cfg.building.kind == BuildingKind::None
        && cfg.occupancy.is_none()
        && cfg.wall.is_empty()
    {
        return bad(
            "waypoint".into(),
            "a route needs a plan: [map] file, [[wall]]s or [building] kind".into(),
        );
    }
    let r = &cfg.route;
    for (v, f, max) in [
        (r.max_accel_mps2, "route.max_accel_mps2", 10.0),
        (r.max_turn_rate_dps, "route.max_turn_rate_dps", 720.0),
        (r.max_turn_accel_dps2, "route.max_turn_accel_dps2", 7200.0),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= max) {
            return bad(f.into(), format!("must be in (0, {max}], got {v}"));
        }
    }
    Ok(())
}

/// The map of a scenario, shared between clones of its configuration.
pub type SharedGrid = Arc<OccupancyGrid>;

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> OccupancyGrid {
        // Rows as drawn: the first is the top.
        let height = rows.len();
        let width = rows[0].len();
        let mut cells = Vec::new();
        for r in rows.iter().rev() {
            for ch in r.chars() {
                cells.push(match ch {
                    '#' => Cell::Occupied,
                    '?' => Cell::Unknown,
                    _ => Cell::Free,
                });
            }
        }
        OccupancyGrid {
            resolution: 0.1,
            origin: [-1.0, 2.0],
            width,
            height,
            cells,
        }
    }

    #[test]
    fn occupied_cells_merge_into_few_rectangles_that_cover_them_exactly() {
        let g = grid(&[
            "##########",
            "#........#",
            "#..###...#",
            "#..###...#",
            "#........#",
            "##########",
        ]);
        let rects = g.rectangles(Cell::Occupied);
        // Top and bottom rows, the two side columns between them, the block: 5.
        assert_eq!(rects.len(), 5, "{rects:?}");
        let area: f64 = rects.iter().map(|r| (r[2] - r[0]) * (r[3] - r[1])).sum();
        let cells = g.cells.iter().filter(|c| **c == Cell::Occupied).count();
        assert!((area - cells as f64 * 0.01).abs() < 1e-9);
        // The block: columns 3..6, rows 2..4 from the bottom.
        assert!(rects.iter().any(|r| {
            (r[0] - (-0.7)).abs() < 1e-9
                && (r[2] - (-0.4)).abs() < 1e-9
                && (r[1] - 2.2).abs() < 1e-9
                && (r[3] - 2.4).abs() < 1e-9
        }));
    }

    #[test]
    fn specks_go_and_thin_streaks_close() {
        let g = grid(&["#####.#####", "...........", ".....#.....", "..........."]);
        // One-cell speck (0.01 m^2) below 0.02 m^2 goes; the one-cell free gap in the wall
        // closes with a 0.2 m square (half side 1 cell).
        let c = g.cleaned(0.02, 0.2);
        assert_eq!(c.at(5, 1), Cell::Free, "speck removed");
        assert_eq!(c.at(5, 3), Cell::Occupied, "streak closed");
        // Free space elsewhere stays free.
        assert_eq!(c.at(2, 0), Cell::Free);
        assert_eq!(c.at(0, 2), Cell::Free);
        // Without cleaning both stay.
        let raw = g.cleaned(0.0, 0.0);
        assert_eq!(raw, g);
    }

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
