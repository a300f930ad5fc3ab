//! The hall's static geometry: walls with an opening at each end and clutter generated from
//! the seed (pillars, tables and chairs, bins, benches), each part visible over a height band
//! so that every laser sees its own cross-section.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::HallConfig;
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

    /// Builds the walls and draws the clutter; `robot_y` is the robot's lane (kept clear).
    pub(crate) fn generate(cfg: &HallConfig, robot_y: f64, rng: &mut ChaCha8Rng) -> Scene {
        let (l, w) = (cfg.length_m, cfg.width_m);
        let mut scene = Scene {
            length_m: l,
            width_m: w,
            opening_m: cfg.opening_m,
            walls: vec![[[0.0, 0.0], [l, 0.0]], [[0.0, w], [l, w]]],
            objects: Vec::new(),
        };
        let (y_lo, y_hi) = scene.opening_y();
        for x in [0.0, l] {
            if y_lo > 1e-9 {
                scene.walls.push([[x, 0.0], [x, y_lo]]);
                scene.walls.push([[x, y_hi], [x, w]]);
            }
        }
        let wanted = (cfg.clutter_per_100m2 * l * w / 100.0).round() as usize;
        let mut id = 0u32;
        for _ in 0..wanted {
            let kind = match rng.random_range(0..9u32) {
                0 | 1 => StaticKind::Pillar,
                2 | 3 => StaticKind::Table,
                4..=6 => StaticKind::Chair,
                7 => StaticKind::Bin,
                _ => StaticKind::Bench,
            };
            for _attempt in 0..200 {
                let obj = make_object(id, kind, rng, &scene);
                if scene.placement_ok(&obj, robot_y) {
                    scene.objects.push(obj);
                    id += 1;
                    break;
                }
            }
        }
        scene
    }

    fn placement_ok(&self, obj: &StaticObject, robot_y: f64) -> bool {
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

/// Draws one object of `kind` at a random place in the hall (placement is checked after).
fn make_object(id: u32, kind: StaticKind, rng: &mut ChaCha8Rng, scene: &Scene) -> StaticObject {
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
    match kind {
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
    }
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
        let s = Scene::generate(&cfg, 5.0, &mut rng);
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
        let again = Scene::generate(&cfg, 5.0, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(s, again);
    }
}
