//! The hall's static geometry: walls with an opening at each end, clutter generated from
//! the seed (pillars, tables and chairs, bins, benches) and structure mounted on the long
//! walls (door frames, pilasters, radiators, wall cabinets, fire extinguishers), each part
//! visible over a height band so that every laser sees its own cross-section.
//!
//! Clutter keeps out of the robot's lane and away from the walls, so a narrow hall (a 3 m
//! corridor) has no room for it; wall features are what such a hall has instead: the static
//! local minima of its range profile. [`Scene::placement`] tells how much of what the
//! configuration asked for was placed.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::{HallConfig, Placement};
use crate::geom::{Shape2, add, norm, rotate, sub};

/// What a piece of clutter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StaticKind {
    /// A pillar from floor to ceiling (round or square).
    Pillar,
    /// A table: four thin legs up to 72 cm.
    Table,
    /// A chair: four legs to the seat at 45 cm, the back legs up to 90 cm.
    Chair,
    /// A waste bin, 55 cm tall.
    Bin,
    /// A bench: two end slabs to the seat at 45 cm and a backrest from 55 to 85 cm.
    Bench,
    /// A door frame on a long wall: two jambs 6-12 cm wide protruding 5-10 cm, up to 2.1 m,
    /// either side of a closed door 0.8-1.2 m wide that is flush with the wall.
    DoorFrame,
    /// A pilaster: a pier 25-50 cm wide protruding 10-30 cm from a long wall, floor to
    /// ceiling.
    Pilaster,
    /// A radiator on a long wall: 0.5-1.2 m long, 6-10 cm deep, standing 3-6 cm off the
    /// wall on its brackets, from 10 to 80 cm.
    Radiator,
    /// A wall-mounted box (fire-hose or extinguisher cabinet, electrical box): 40-70 cm
    /// wide, protruding 15-30 cm, from 30 cm to 1.5 m.
    WallCabinet,
    /// A fire extinguisher on a low wall bracket: a cylinder 14-20 cm across standing 3-8 cm
    /// off the wall, from 10 to 70 cm (seen from the side, much like a leg).
    FireExtinguisher,
    /// A side chair on legs of 1-2 cm radius 0.4-0.5 m apart (see [`crate::clutter`] for
    /// these leg-scale kinds' geometry).
    SideChair,
    /// A stool: three or four legs of 1-2 cm on a circle 0.4-0.5 m across.
    Stool,
    /// A pole, stanchion or IV stand: 2-4 cm radius on a low base.
    Pole,
    /// A plant pot with a few thin stems above it.
    PlantPot,
    /// A bag, backpack or case on the floor.
    Bag,
    /// A railing: posts of 2-3 cm every 1-1.5 m and a handrail above the lasers.
    Railing,
    /// A coat stand: one pole, three low feet, coats hanging from its hooks.
    CoatStand,
}

impl StaticKind {
    /// Whether this is structure mounted on a long wall (placed by
    /// `hall.wall_features_per_10m`) rather than clutter (`hall.clutter_per_100m2`).
    pub fn is_wall_feature(self) -> bool {
        matches!(
            self,
            StaticKind::DoorFrame
                | StaticKind::Pilaster
                | StaticKind::Radiator
                | StaticKind::WallCabinet
                | StaticKind::FireExtinguisher
        )
    }
}

/// One visible part of a static object: a shape over a band of heights.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// The cross-section, world frame.
    pub shape: Shape2,
    /// Lowest height of the part, metres.
    pub z_min: f64,
    /// Highest height of the part, metres.
    pub z_max: f64,
}

impl Part {
    /// Whether a scan plane at `height` cuts this part.
    pub fn visible_at(&self, height: f64) -> bool {
        self.z_min <= height && height <= self.z_max
    }
}

/// A static object: what people walk around (`footprint`) and what lasers see (`parts`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StaticObject {
    /// Identifier, as in [`crate::BeamLabel::Static`].
    pub id: u32,
    /// What it is.
    pub kind: StaticKind,
    /// The floor area people cannot enter.
    pub footprint: Shape2,
    /// The parts lasers can see.
    pub parts: Vec<Part>,
}

/// The static scene: hall size, wall faces and clutter, world frame (the hall spans
/// `[0, length_m] x [0, width_m]`; the openings are centred on `y = width_m / 2`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Hall length along x, metres.
    pub length_m: f64,
    /// Hall width along y, metres.
    pub width_m: f64,
    /// Width of the opening in each end wall, metres.
    pub opening_m: f64,
    /// The walls as segments (their inner faces; every laser sees them).
    pub walls: Vec<[[f64; 2]; 2]>,
    /// The clutter.
    pub objects: Vec<StaticObject>,
}

/// How far from the walls clutter stays, metres.
const WALL_MARGIN: f64 = 0.3;
/// Free passage kept between two objects, metres.
const OBJECT_GAP: f64 = 0.8;
/// Half width of the clear lane along the robot's path, metres.
pub(crate) const ROBOT_LANE_HALF: f64 = 1.2;
/// Wall features keep this far from the end walls (where people enter and leave), metres.
const FEATURE_END_CLEAR: f64 = 1.5;
/// Bare wall left between two features on the same wall, metres.
const FEATURE_GAP: f64 = 0.3;
/// Half width of the lane along the robot's path that wall features leave free: the
/// robot's half width (0.25 m) and room for a walker beside it, metres.
const FEATURE_LANE_HALF: f64 = 0.75;
/// How far a wall feature's box reaches behind the wall's face (no ray slips between the
/// two), metres.
const FEATURE_EMBED: f64 = 0.02;
/// Shallowest protrusion of a wall feature, metres: a wall with less room gets none.
const FEATURE_MIN_DEPTH: f64 = 0.05;
/// Deepest protrusion of a wall feature, metres.
const FEATURE_MAX_DEPTH: f64 = 0.3;
/// Tries to place one wall feature before giving up on it.
const FEATURE_ATTEMPTS: usize = 100;

/// One long wall: its face's `y` and the direction into the hall (+1 or -1).
#[derive(Clone, Copy, Debug)]
struct LongWall {
    y: f64,
    inward: f64,
}

impl Scene {
    /// The `y` range of the openings.
    pub fn opening_y(&self) -> (f64, f64) {
        let half = (self.opening_m / 2.0).min(self.width_m / 2.0);
        (self.width_m / 2.0 - half, self.width_m / 2.0 + half)
    }

    /// The wall segments as shapes.
    pub fn wall_shapes(&self) -> impl Iterator<Item = Shape2> + '_ {
        self.walls
            .iter()
            .map(|w| Shape2::Segment { a: w[0], b: w[1] })
    }

    /// How much of the clutter and wall structure `hall` (the configuration this scene was
    /// generated from) asks for is in the scene.
    pub fn placement(&self, hall: &HallConfig) -> Placement {
        let features = self
            .objects
            .iter()
            .filter(|o| o.kind.is_wall_feature())
            .count();
        Placement {
            clutter_wanted: hall.clutter_wanted(),
            clutter_placed: self.objects.len() - features,
            wall_features_wanted: 2 * hall.wall_features_wanted_per_wall(),
            wall_features_placed: features,
        }
    }

    /// Places `hall.wall_features_per_10m` features along each long wall, after the clutter
    /// (draws nothing from `rng` when there are none to place, so scenes without wall
    /// features are those of before the key existed). A feature leaves the robot's lane,
    /// the ends of the hall and the clutter free; one that does not fit in
    /// [`FEATURE_ATTEMPTS`] tries is left out.
    pub(crate) fn add_wall_features(
        &mut self,
        hall: &HallConfig,
        robot_y: f64,
        rng: &mut ChaCha8Rng,
    ) {
        let per_wall = hall.wall_features_wanted_per_wall();
        if per_wall == 0 {
            return;
        }
        let walls = [
            LongWall {
                y: 0.0,
                inward: 1.0,
            },
            LongWall {
                y: self.width_m,
                inward: -1.0,
            },
        ];
        for wall in walls {
            let room = (robot_y - wall.y).abs() - FEATURE_LANE_HALF;
            let max_depth = room.min(FEATURE_MAX_DEPTH);
            if max_depth < FEATURE_MIN_DEPTH {
                continue;
            }
            for _ in 0..per_wall {
                let kind = match rng.random_range(0..9u32) {
                    0 | 1 => StaticKind::DoorFrame,
                    2 | 3 => StaticKind::Pilaster,
                    4 | 5 => StaticKind::Radiator,
                    6 => StaticKind::WallCabinet,
                    _ => StaticKind::FireExtinguisher,
                };
                for _attempt in 0..FEATURE_ATTEMPTS {
                    let id = self.objects.len() as u32;
                    let Some(obj) =
                        make_wall_feature(id, kind, wall, max_depth, self.length_m, rng)
                    else {
                        break;
                    };
                    if self.feature_fits(&obj, wall) {
                        self.objects.push(obj);
                        break;
                    }
                }
            }
        }
    }

    /// Whether a wall feature on `wall` leaves a gap to the features on the same wall and
    /// passage to the clutter.
    fn feature_fits(&self, obj: &StaticObject, wall: LongWall) -> bool {
        let (x_lo, x_hi) = x_extent(&obj.footprint);
        let c = obj.footprint.center();
        let r = obj.footprint.bounding_radius();
        self.objects.iter().all(|o| {
            if o.kind.is_wall_feature() {
                let on_same_wall = ((o.footprint.center()[1] - wall.y).abs()) < self.width_m / 2.0;
                let (lo, hi) = x_extent(&o.footprint);
                !on_same_wall || hi + FEATURE_GAP <= x_lo || x_hi + FEATURE_GAP <= lo
            } else {
                norm(sub(o.footprint.center(), c)) > r + o.footprint.bounding_radius() + OBJECT_GAP
            }
        })
    }

    pub(crate) fn placement_ok(&self, obj: &StaticObject, robot_y: f64) -> bool {
        let c = obj.footprint.center();
        let r = obj.footprint.bounding_radius();
        let (l, w) = (self.length_m, self.width_m);
        if c[0] < r + WALL_MARGIN || c[0] > l - r - WALL_MARGIN {
            return false;
        }
        if c[1] < r + WALL_MARGIN || c[1] > w - r - WALL_MARGIN {
            return false;
        }
        if (c[1] - robot_y).abs() < r + ROBOT_LANE_HALF {
            return false;
        }
        let (y_lo, y_hi) = self.opening_y();
        let near_end = c[0] < 2.5 + r || c[0] > l - 2.5 - r;
        if near_end && c[1] > y_lo - r - OBJECT_GAP && c[1] < y_hi + r + OBJECT_GAP {
            return false;
        }
        self.objects.iter().all(|o| {
            norm(sub(o.footprint.center(), c)) > r + o.footprint.bounding_radius() + OBJECT_GAP
        })
    }
}

/// The `x` range a footprint covers (exact for the axis-aligned boxes of wall features, the
/// bounding circle's otherwise).
fn x_extent(shape: &Shape2) -> (f64, f64) {
    match *shape {
        Shape2::Box {
            center,
            half,
            yaw: 0.0,
        } => (center[0] - half[0], center[0] + half[0]),
        _ => {
            let (c, r) = (shape.center(), shape.bounding_radius());
            (c[0] - r, c[0] + r)
        }
    }
}

/// Draws one wall feature of `kind` on `wall` at a random `x`, protruding at most
/// `max_depth` (placement is checked after); `None` if the hall is too short for it.
///
/// The footprint runs from [`FEATURE_EMBED`] behind the wall's face to the feature's front;
/// the parts of a radiator or an extinguisher stand off the wall on their brackets, so that
/// lasers see the wall behind them: seen along the wall, a part touching the wall continues
/// the wall's range profile on its near side (one depth jump, no local minimum), a part
/// standing off it has a jump on both sides.
fn make_wall_feature(
    id: u32,
    kind: StaticKind,
    wall: LongWall,
    max_depth: f64,
    length: f64,
    rng: &mut ChaCha8Rng,
) -> Option<StaticObject> {
    // (gap behind the part, the part's own depth, its height band); the whole protrusion is
    // scaled down to `max_depth` if need be.
    let (standoff, thick, z_min, z_max) = match kind {
        StaticKind::DoorFrame => (0.0, rng.random_range(0.05..=0.1), 0.0, 2.1),
        StaticKind::Pilaster => (0.0, rng.random_range(0.1..=0.3), 0.0, 3.0),
        StaticKind::Radiator => (
            rng.random_range(0.03..=0.06),
            rng.random_range(0.06..=0.1),
            0.1,
            0.8,
        ),
        StaticKind::FireExtinguisher => (
            rng.random_range(0.03..=0.08),
            2.0 * rng.random_range(0.07..=0.1),
            0.1,
            0.7,
        ),
        _ => (0.0, rng.random_range(0.15..=0.3), 0.3, 1.5),
    };
    let k = (max_depth / (standoff + thick)).min(1.0);
    let (standoff, thick) = (standoff * k, thick * k);
    let depth = standoff + thick;
    // The door and each jamb (door frames), or the whole width (the others).
    let (door, width) = match kind {
        StaticKind::DoorFrame => (rng.random_range(0.8..1.2), rng.random_range(0.06..0.12)),
        StaticKind::Pilaster => (0.0, rng.random_range(0.25..0.5)),
        StaticKind::Radiator => (0.0, rng.random_range(0.5..1.2)),
        StaticKind::FireExtinguisher => (0.0, thick),
        _ => (0.0, rng.random_range(0.4..0.7)),
    };
    let half_len = if door > 0.0 {
        door / 2.0 + width
    } else {
        width / 2.0
    };
    let (lo, hi) = (
        FEATURE_END_CLEAR + half_len,
        length - FEATURE_END_CLEAR - half_len,
    );
    if lo >= hi {
        return None;
    }
    let x = rng.random_range(lo..hi);
    // A box over `[from, to]` away from the wall's face.
    let boxed = |cx: f64, half_x: f64, from: f64, to: f64| Shape2::Box {
        center: [cx, wall.y + wall.inward * (from + to) / 2.0],
        half: [half_x, (to - from) / 2.0],
        yaw: 0.0,
    };
    let footprint = boxed(x, half_len, -FEATURE_EMBED, depth);
    let part = |shape| Part {
        shape,
        z_min,
        z_max,
    };
    let parts = match kind {
        StaticKind::DoorFrame => {
            let off = door / 2.0 + width / 2.0;
            vec![
                part(boxed(x - off, width / 2.0, -FEATURE_EMBED, depth)),
                part(boxed(x + off, width / 2.0, -FEATURE_EMBED, depth)),
            ]
        }
        StaticKind::FireExtinguisher => vec![part(Shape2::Circle {
            center: [x, wall.y + wall.inward * (standoff + thick / 2.0)],
            radius: thick / 2.0,
        })],
        _ if standoff > 0.0 => vec![part(boxed(x, half_len, standoff, depth))],
        _ => vec![part(footprint)],
    };
    Some(StaticObject {
        id,
        kind,
        footprint,
        parts,
    })
}

/// Draws one object of `kind` at a random place in the hall (placement is checked after); a
/// wall feature goes on the long wall nearest that place (`None` if it does not fit there).
pub(crate) fn make_object(
    id: u32,
    kind: StaticKind,
    rng: &mut ChaCha8Rng,
    scene: &Scene,
) -> Option<StaticObject> {
    let c = [
        rng.random_range(0.0..scene.length_m),
        rng.random_range(0.0..scene.width_m),
    ];
    let yaw = rng.random_range(0.0..std::f64::consts::PI);
    let at = |local: [f64; 2]| add(c, rotate(local, yaw));
    let leg = |local: [f64; 2], r: f64, z_max: f64| Part {
        shape: Shape2::Circle {
            center: at(local),
            radius: r,
        },
        z_min: 0.0,
        z_max,
    };
    let boxed = |local: [f64; 2], half: [f64; 2], z_min: f64, z_max: f64| Part {
        shape: Shape2::Box {
            center: at(local),
            half,
            yaw,
        },
        z_min,
        z_max,
    };
    let obj = match kind {
        StaticKind::Pillar => {
            let shape = if rng.random_bool(0.5) {
                Shape2::Circle {
                    center: c,
                    radius: rng.random_range(0.15..0.3),
                }
            } else {
                let h = rng.random_range(0.15..0.25);
                Shape2::Box {
                    center: c,
                    half: [h, h],
                    yaw,
                }
            };
            StaticObject {
                id,
                kind,
                footprint: shape,
                parts: vec![Part {
                    shape,
                    z_min: 0.0,
                    z_max: 3.0,
                }],
            }
        }
        StaticKind::Table => {
            let half = [rng.random_range(0.3..0.6), rng.random_range(0.25..0.4)];
            let (x, y) = (half[0] - 0.05, half[1] - 0.05);
            let parts = [[-x, -y], [x, -y], [x, y], [-x, y]]
                .map(|p| leg(p, 0.025, 0.72))
                .to_vec();
            StaticObject {
                id,
                kind,
                footprint: Shape2::Box {
                    center: c,
                    half,
                    yaw,
                },
                parts,
            }
        }
        StaticKind::Chair => {
            let h = 0.2;
            let i = h - 0.02;
            let parts = vec![
                leg([i, -i], 0.015, 0.45),
                leg([i, i], 0.015, 0.45),
                leg([-i, -i], 0.015, 0.9),
                leg([-i, i], 0.015, 0.9),
                boxed([0.0, 0.0], [h, h], 0.43, 0.47),
            ];
            StaticObject {
                id,
                kind,
                footprint: Shape2::Box {
                    center: c,
                    half: [h, h],
                    yaw,
                },
                parts,
            }
        }
        StaticKind::Bin => {
            let shape = Shape2::Circle {
                center: c,
                radius: rng.random_range(0.15..0.2),
            };
            StaticObject {
                id,
                kind,
                footprint: shape,
                parts: vec![Part {
                    shape,
                    z_min: 0.0,
                    z_max: 0.55,
                }],
            }
        }
        StaticKind::Bench => {
            let hx = rng.random_range(0.6..0.9);
            let hy = 0.2;
            let parts = vec![
                boxed([-(hx - 0.03), 0.0], [0.03, hy], 0.0, 0.45),
                boxed([hx - 0.03, 0.0], [0.03, hy], 0.0, 0.45),
                boxed([0.0, hy - 0.03], [hx, 0.03], 0.55, 0.85),
            ];
            StaticObject {
                id,
                kind,
                footprint: Shape2::Box {
                    center: c,
                    half: [hx, hy],
                    yaw,
                },
                parts,
            }
        }
        kind => {
            let wall = if c[1] < scene.width_m / 2.0 {
                LongWall {
                    y: 0.0,
                    inward: 1.0,
                }
            } else {
                LongWall {
                    y: scene.width_m,
                    inward: -1.0,
                }
            };
            return make_wall_feature(id, kind, wall, FEATURE_MAX_DEPTH, scene.length_m, rng);
        }
    };
    Some(obj)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn walls_leave_openings_and_clutter_respects_margins() {
        let cfg = HallConfig {
            clutter_per_100m2: 5.0,
            ..HallConfig::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let s = crate::hall::generate(&cfg, 5.0, &mut rng);
        assert_eq!(s.walls.len(), 6);
        let (lo, hi) = s.opening_y();
        assert!((hi - lo - cfg.opening_m).abs() < 1e-12);
        assert!(!s.objects.is_empty());
        for o in &s.objects {
            let c = o.footprint.center();
            assert!(
                (c[1] - 5.0).abs() >= ROBOT_LANE_HALF,
                "object in the robot lane: {o:?}"
            );
            assert!(c[0] > 0.3 && c[0] < cfg.length_m - 0.3);
        }
        let again = crate::hall::generate(&cfg, 5.0, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(s, again);
    }

    fn corridor_hall(features: f64) -> HallConfig {
        HallConfig {
            length_m: 30.0,
            width_m: 3.0,
            opening_m: 2.5,
            clutter_per_100m2: 2.0,
            wall_features_per_10m: features,
            ..HallConfig::default()
        }
    }

    /// Checks the invariants every wall feature keeps: on a long wall, protruding 0.05-0.3 m,
    /// clear of the hall's ends, the robot's lane and each other; ids are indices.
    fn check_wall_features(s: &Scene, robot_y: f64) -> usize {
        let mut features = Vec::new();
        for (i, o) in s.objects.iter().enumerate() {
            assert_eq!(o.id as usize, i, "ids index the objects");
            if !o.kind.is_wall_feature() {
                continue;
            }
            let Shape2::Box { center, half, yaw } = o.footprint else {
                panic!("a wall feature's footprint is a box: {o:?}");
            };
            assert_eq!(yaw, 0.0);
            let (wall_y, face) = if center[1] < s.width_m / 2.0 {
                (0.0, center[1] + half[1])
            } else {
                (s.width_m, center[1] - half[1])
            };
            let depth = (face - wall_y).abs();
            assert!(
                (FEATURE_MIN_DEPTH - 1e-9..=FEATURE_MAX_DEPTH + 1e-9).contains(&depth),
                "depth {depth}: {o:?}"
            );
            let behind = (center[1] - half[1]).min(s.width_m - center[1] - half[1]);
            assert!(
                (behind + FEATURE_EMBED).abs() < 1e-9,
                "reaches {FEATURE_EMBED} m into the wall: {o:?}"
            );
            assert!(
                (face - robot_y).abs() >= FEATURE_LANE_HALF - 1e-9,
                "in the robot's lane: {o:?}"
            );
            assert!(center[0] - half[0] >= FEATURE_END_CLEAR - 1e-9);
            assert!(center[0] + half[0] <= s.length_m - FEATURE_END_CLEAR + 1e-9);
            assert!(!o.parts.is_empty());
            for p in &o.parts {
                assert!(
                    p.visible_at(0.4) && p.visible_at(0.6),
                    "both lasers see {o:?}"
                );
                let (lo, hi) = x_extent(&p.shape);
                assert!(lo >= center[0] - half[0] - 1e-9 && hi <= center[0] + half[0] + 1e-9);
            }
            features.push((wall_y, center[0] - half[0], center[0] + half[0]));
        }
        for (i, a) in features.iter().enumerate() {
            for b in &features[i + 1..] {
                assert!(
                    a.0 != b.0
                        || a.2 + FEATURE_GAP <= b.1 + 1e-9
                        || b.2 + FEATURE_GAP <= a.1 + 1e-9,
                    "features overlap on a wall: {a:?} {b:?}"
                );
            }
        }
        features.len()
    }

    #[test]
    fn a_corridor_has_no_room_for_clutter_and_says_so() {
        let cfg = corridor_hall(0.0);
        let s = crate::hall::generate(&cfg, 1.5, &mut ChaCha8Rng::seed_from_u64(1));
        let p = s.placement(&cfg);
        // 2 per 100 m^2 of 90 m^2, rounded; the lane and the wall margins fill the width.
        assert_eq!(p.clutter_wanted, 2);
        assert_eq!(p.clutter_placed, 0);
        assert_eq!((p.wall_features_wanted, p.wall_features_placed), (0, 0));
        assert!(!p.is_complete());
        assert_eq!(
            p.to_string(),
            "clutter 0 of 2 placed, wall features 0 of 0 placed"
        );
    }

    #[test]
    fn wall_features_line_both_walls_of_a_corridor() {
        let cfg = corridor_hall(3.0);
        let s = crate::hall::generate(&cfg, 1.5, &mut ChaCha8Rng::seed_from_u64(1));
        let p = s.placement(&cfg);
        // 3 per 10 m of each 30 m wall.
        assert_eq!(p.wall_features_wanted, 18);
        assert_eq!(p.wall_features_placed, check_wall_features(&s, 1.5));
        assert!(p.wall_features_placed >= 15, "{p}");
        let low = s
            .objects
            .iter()
            .filter(|o| o.kind.is_wall_feature() && o.footprint.center()[1] < 1.5)
            .count();
        assert!(
            low >= 7 && p.wall_features_placed - low >= 7,
            "{low} of {p}"
        );
        let kinds: std::collections::BTreeSet<String> =
            s.objects.iter().map(|o| format!("{:?}", o.kind)).collect();
        assert!(kinds.len() >= 3, "{kinds:?}");
        let again = crate::hall::generate(&cfg, 1.5, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(s, again);
        let other = crate::hall::generate(&cfg, 1.5, &mut ChaCha8Rng::seed_from_u64(2));
        assert_ne!(s, other);
    }

    #[test]
    fn a_door_frame_is_two_jambs_around_a_flush_door() {
        let wall = LongWall {
            y: 3.0,
            inward: -1.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let o = make_wall_feature(7, StaticKind::DoorFrame, wall, 0.3, 30.0, &mut rng).unwrap();
        assert_eq!(o.id, 7);
        assert_eq!(o.parts.len(), 2);
        let Shape2::Box { center, half, .. } = o.footprint else {
            panic!("{o:?}");
        };
        let (a, b) = (x_extent(&o.parts[0].shape), x_extent(&o.parts[1].shape));
        let (jamb, door) = (a.1 - a.0, b.0 - a.1);
        assert!(
            (0.06..0.12).contains(&jamb) && (0.8..1.2).contains(&door),
            "{o:?}"
        );
        assert!((b.1 - b.0 - jamb).abs() < 1e-12);
        assert!((a.0 - (center[0] - half[0])).abs() < 1e-12);
        assert!((b.1 - (center[0] + half[0])).abs() < 1e-12);
        let depth = 3.0 - (center[1] - half[1]);
        assert!((0.05..=0.1).contains(&depth), "{depth}");
        assert!(o.parts.iter().all(|p| p.z_min == 0.0 && p.z_max == 2.1));
        // A hall too short for the feature and its end clearances gets none.
        assert!(make_wall_feature(0, StaticKind::Radiator, wall, 0.3, 3.0, &mut rng).is_none());
    }

    #[test]
    fn without_wall_features_the_scene_is_the_clutter_alone() {
        // The features come after the clutter and draw nothing when there are none: a
        // configuration without the key gives the scene it gave before the key existed.
        let base = HallConfig::default();
        assert_eq!(base.wall_features_per_10m, 0.0);
        let with = HallConfig {
            wall_features_per_10m: 2.0,
            ..base.clone()
        };
        let mut r0 = ChaCha8Rng::seed_from_u64(11);
        let s0 = crate::hall::generate(&base, 5.0, &mut r0);
        let s1 = crate::hall::generate(&with, 5.0, &mut ChaCha8Rng::seed_from_u64(11));
        let p0 = s0.placement(&base);
        assert_eq!((p0.clutter_wanted, p0.wall_features_wanted), (6, 0));
        assert!(p0.is_complete(), "{p0}");
        assert_eq!(s1.objects[..s0.objects.len()], s0.objects[..]);
        assert_eq!(s1.placement(&with).wall_features_wanted, 8);
        assert!(s1.objects.len() > s0.objects.len());
        check_wall_features(&s1, 5.0);
        // Features draw after the clutter, from the same stream.
        let mut r1 = ChaCha8Rng::seed_from_u64(11);
        let _ = crate::hall::generate(&with, 5.0, &mut r1);
        assert!(r1.get_word_pos() > r0.get_word_pos());
    }

    #[test]
    fn a_hall_too_narrow_for_the_lane_gets_no_features_and_says_so() {
        let cfg = HallConfig {
            length_m: 12.0,
            width_m: 2.0,
            opening_m: 1.0,
            clutter_per_100m2: 0.0,
            wall_features_per_10m: 4.0,
            ..HallConfig::default()
        };
        // The robot's lane 0.78 m from the low wall leaves it 3 cm: less than the
        // shallowest feature, so they all go on the high wall.
        let s = crate::hall::generate(&cfg, 0.78, &mut ChaCha8Rng::seed_from_u64(4));
        let p = s.placement(&cfg);
        assert_eq!(p.wall_features_wanted, 10);
        assert_eq!(p.wall_features_placed, check_wall_features(&s, 0.78));
        assert!(
            p.wall_features_placed > 0 && p.wall_features_placed <= 5,
            "{p}"
        );
        assert!(!p.is_complete());
        assert!(s.objects.iter().all(|o| o.footprint.center()[1] > 1.0));
    }

    /// A corridor lined with wall features, run with its crowd and a driving robot: every
    /// laser sees the features as `Static(id)` objects, and nobody walks into them.
    #[test]
    fn people_walk_past_wall_features_that_both_lasers_see() {
        use crate::config::{CrowdConfig, PhaseConfig, SimConfig};
        use crate::{BeamLabel, Simulation};
        let cfg = SimConfig {
            hall: corridor_hall(4.0),
            crowd: CrowdConfig {
                people: 14,
                max_group_size: 4,
                ..CrowdConfig::default()
            },
            phase: vec![
                PhaseConfig {
                    duration_s: 8.0,
                    ..PhaseConfig::default()
                },
                PhaseConfig {
                    duration_s: 8.0,
                    robot_speed_mps: 0.4,
                    ..PhaseConfig::default()
                },
            ],
            ..SimConfig::default()
        };
        let mut sim = Simulation::new(&cfg, 3).unwrap();
        let scene = sim.scene();
        let p = scene.placement(&cfg.hall);
        assert!(p.wall_features_placed >= 18, "{p}");
        let mut seen = vec![[0usize; 2]; scene.objects.len()];
        let mut closest = f64::INFINITY;
        while let Some(f) = sim.next_frame() {
            for (scan, labels) in f.scans.iter().zip(&f.labels) {
                for l in labels {
                    if let BeamLabel::Static(id) = l {
                        seen[*id as usize][scan.laser] += 1;
                    }
                }
            }
            for person in &f.people {
                for o in scene.objects.iter() {
                    closest = closest.min(o.footprint.distance(person.position).0);
                }
            }
        }
        assert!(
            closest >= crate::world::BODY_RADIUS - 0.01,
            "a torso came {closest} m from a wall feature"
        );
        // People did come near them: the features narrow the walking lanes.
        assert!(closest < 0.6, "nobody passed near a feature ({closest} m)");
        // The front laser looks ahead, the rear one behind, both 8 m: the features beside
        // the robot are in both scans, most others in one.
        let any = seen.iter().filter(|s| s[0] + s[1] > 0).count();
        let both = seen.iter().filter(|s| s[0] > 0 && s[1] > 0).count();
        assert!(
            any * 3 >= scene.objects.len() * 2 && both >= 2,
            "{any} of {} features seen, {both} by both lasers: {seen:?}",
            scene.objects.len()
        );
    }

    /// Seen along the wall, a part standing off it lets the beams just before its near edge
    /// reach the wall behind it (a depth jump on both sides: a local minimum), while a
    /// pilaster's near side continues the wall.
    #[test]
    fn a_ray_along_the_wall_sees_behind_stand_off_parts_only() {
        let wall = LongWall {
            y: 0.0,
            inward: 1.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let e =
            make_wall_feature(0, StaticKind::FireExtinguisher, wall, 0.3, 30.0, &mut rng).unwrap();
        let Shape2::Circle { center, radius } = e.parts[0].shape else {
            panic!("{e:?}");
        };
        let standoff = center[1] - radius;
        assert!((0.03..=0.08).contains(&standoff), "{e:?}");
        assert!((0.07..=0.1).contains(&radius));
        // From the corridor's centre line 4 m before it, a beam aimed at the wall 2 cm behind
        // the extinguisher's near edge passes through the gap and hits the wall.
        let origin = [center[0] - 4.0, 1.5];
        let target = [center[0], standoff / 2.0];
        let d = sub(target, origin);
        let dir = [d[0] / norm(d), d[1] / norm(d)];
        assert!(e.parts[0].shape.ray(origin, dir, 10.0).is_none());
        let wall_face = Shape2::Segment {
            a: [0.0, 0.0],
            b: [30.0, 0.0],
        };
        let behind = wall_face.ray(origin, dir, 10.0).unwrap();
        let front = {
            let t = [center[0], center[1]];
            let d = sub(t, origin);
            e.parts[0]
                .shape
                .ray(origin, [d[0] / norm(d), d[1] / norm(d)], 10.0)
                .unwrap()
        };
        assert!(behind - front > 0.1, "jump {}", behind - front);
        // A radiator stands off the wall too.
        let r = make_wall_feature(1, StaticKind::Radiator, wall, 0.3, 30.0, &mut rng).unwrap();
        let Shape2::Box { center, half, .. } = r.parts[0].shape else {
            panic!("{r:?}");
        };
        assert!(
            (0.03..=0.06 + 1e-12).contains(&(center[1] - half[1])),
            "{r:?}"
        );
        // A pilaster touches it: the same beam towards its near foot hits the pilaster.
        let p = make_wall_feature(2, StaticKind::Pilaster, wall, 0.3, 30.0, &mut rng).unwrap();
        let Shape2::Box { center, half, .. } = p.parts[0].shape else {
            panic!("{p:?}");
        };
        let near_foot = [center[0] - half[0], 0.01];
        let origin = [near_foot[0] - 4.0, 1.5];
        let d = sub(near_foot, origin);
        let hit = p.parts[0]
            .shape
            .ray(origin, [d[0] / norm(d), d[1] / norm(d)], 10.0);
        assert!(hit.is_some_and(|t| (t - norm(d)).abs() < 0.05), "{hit:?}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Whatever the hall and the densities, wall features keep their invariants and the
        /// placement counts what the scene holds.
        #[test]
        fn wall_features_keep_their_invariants(
            length in 4.0f64..60.0,
            width in 2.0f64..12.0,
            clutter in 0.0f64..10.0,
            features in 0.0f64..10.0,
            seed in 0u64..10_000,
        ) {
            let cfg = HallConfig {
                length_m: length,
                width_m: width,
                opening_m: 1.5,
                clutter_per_100m2: clutter,
                wall_features_per_10m: features,
                ..HallConfig::default()
            };
            let s = crate::hall::generate(&cfg, width / 2.0, &mut ChaCha8Rng::seed_from_u64(seed));
            let n = check_wall_features(&s, width / 2.0);
            let p = s.placement(&cfg);
            proptest::prop_assert_eq!(p.wall_features_placed, n);
            proptest::prop_assert!(n <= p.wall_features_wanted);
            proptest::prop_assert!(p.clutter_placed <= p.clutter_wanted);
            proptest::prop_assert_eq!(p.clutter_placed + n, s.objects.len());
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(12))]
        /// Any valid hall lined with wall features simulates: scans are well formed, every
        /// `Static` label names an object its laser's plane cuts, and nobody stands inside a
        /// feature.
        #[test]
        fn halls_with_wall_features_simulate(
            length in 4.0f64..40.0,
            width in 2.0f64..8.0,
            features in 0.5f64..10.0,
            people in 0u32..12,
            speed in 0.0f64..1.0,
            seed in 0u64..1000,
        ) {
            use crate::config::{PhaseConfig, SimConfig};
            use crate::{BeamLabel, Simulation};
            let mut cfg = SimConfig {
                hall: HallConfig {
                    length_m: length,
                    width_m: width,
                    opening_m: 1.5,
                    clutter_per_100m2: 0.0,
                    wall_features_per_10m: features,
                    ..HallConfig::default()
                },
                phase: vec![PhaseConfig {
                    duration_s: 2.0,
                    robot_speed_mps: speed,
                    ..PhaseConfig::default()
                }],
                ..SimConfig::default()
            };
            cfg.crowd.people = people;
            cfg.crowd.max_group_size = 3;
            let Ok(mut sim) = Simulation::new(&cfg, seed) else {
                proptest::prop_assert!(f64::from(people) > length * width / 1.5);
                return Ok(());
            };
            let scene = sim.scene();
            let heights: Vec<f64> = sim.lasers().iter().map(|l| l.mount.height).collect();
            check_wall_features(&scene, width / 2.0);
            while let Some(f) = sim.next_frame() {
                for (scan, labels) in f.scans.iter().zip(&f.labels) {
                    proptest::prop_assert!(scan.validate().is_ok());
                    for l in labels {
                        if let BeamLabel::Static(id) = l {
                            let o = &scene.objects[*id as usize];
                            proptest::prop_assert!(o.parts.iter().any(|p| p.visible_at(heights[scan.laser])));
                        }
                    }
                }
                for person in &f.people {
                    for o in &scene.objects {
                        let d = o.footprint.distance(person.position).0;
                        proptest::prop_assert!(d >= crate::world::BODY_RADIUS - 0.02, "{d} {o:?}");
                    }
                }
            }
        }
    }
}
