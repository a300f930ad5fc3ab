//! The clutter of real places at leg scale (issue 11): side chairs and stools on legs of
//! 1-2 cm radius 0.4-0.5 m apart, poles and stanchions, plant pots with foliage, bags on the
//! floor, railings on posts, coat stands with coats hanging from them: static things 2-8 cm
//! across at laser height that a detector can take for legs (the false positives of the ROS
//! leg detectors in offices and stations, Leigh et al. 2015, and of DROW's "static clutter"
//! class, Beyer et al. 2016).
//!
//! The part geometry of each [`StaticKind`] added here lives in [`make`]; [`place`] puts a
//! room type's worth ([`ClutterStyle`]: office, ward, atrium, station, cafe) in a rectangle
//! (the generated buildings furnish their rooms with it), and [`add_to_hall`] gives an existing
//! hall the clutter of a style (`[hall] clutter = "office"`), after everything else the hall
//! draws, so the rest of the scene is the one it was without the key.

use crate::geom::{Shape2, add, norm, rotate, sub};
use crate::scene::{Part, Scene, StaticKind, StaticObject};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// The room styles (a configuration key, defined with the configuration).
pub use crate::config::ClutterStyle;

/// An axis-aligned rectangle of floor, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Lowest corner.
    pub min: [f64; 2],
    /// Highest corner.
    pub max: [f64; 2],
}

impl Rect {
    fn area(&self) -> f64 {
        (self.max[0] - self.min[0]).max(0.0) * (self.max[1] - self.min[1]).max(0.0)
    }
}

/// Free passage kept between placement groups, metres.
const GROUP_GAP: f64 = 0.7;
/// Tries to place one group before giving up on it.
const ATTEMPTS: usize = 60;

fn circle(center: [f64; 2], radius: f64, z_min: f64, z_max: f64) -> Part {
    Part {
        shape: Shape2::Circle { center, radius },
        z_min,
        z_max,
    }
}

fn boxed(center: [f64; 2], half: [f64; 2], yaw: f64, z_min: f64, z_max: f64) -> Part {
    Part {
        shape: Shape2::Box { center, half, yaw },
        z_min,
        z_max,
    }
}

/// One object of `kind` at `c` turned by `yaw`, its sizes drawn from `rng`: the leg-scale
/// kinds of this module, and tables (for desks). `None` for the other kinds (they are the
/// hall's own, see `crate::scene`).
pub fn make(
    kind: StaticKind,
    id: u32,
    c: [f64; 2],
    yaw: f64,
    rng: &mut ChaCha8Rng,
) -> Option<StaticObject> {
    let at = |local: [f64; 2]| add(c, rotate(local, yaw));
    let rect = |half: [f64; 2]| Shape2::Box {
        center: c,
        half,
        yaw,
    };
    let (footprint, parts) = match kind {
        StaticKind::SideChair => {
            // Legs 0.4-0.5 m apart, 1-2 cm radius; front legs to the seat, back legs on up to
            // the backrest.
            let h = rng.random_range(0.4..=0.5) / 2.0;
            let r = rng.random_range(0.01..=0.02);
            let seat = rng.random_range(0.43..0.48);
            let mut parts: Vec<Part> = [[h, -h], [h, h]]
                .iter()
                .map(|p| circle(at(*p), r, 0.0, seat))
                .collect();
            parts.extend(
                [[-h, -h], [-h, h]]
                    .iter()
                    .map(|p| circle(at(*p), r, 0.0, 0.9)),
            );
            parts.push(boxed(c, [h + r, h + r], yaw, seat, seat + 0.04));
            (rect([h + r, h + r]), parts)
        }
        StaticKind::Stool => {
            // Three or four legs on a circle 0.4-0.5 m across, splayed: seat 0.45-0.75 m.
            let n = if rng.random_bool(0.5) { 3 } else { 4 };
            let spread = rng.random_range(0.4..=0.5) / 2.0;
            let r = rng.random_range(0.01..=0.02);
            let seat = rng.random_range(0.45..0.75);
            let mut parts: Vec<Part> = (0..n)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::TAU / n as f64;
                    circle(at(rotate([spread, 0.0], a)), r, 0.0, seat)
                })
                .collect();
            parts.push(circle(c, 0.17, seat, seat + 0.05));
            (
                Shape2::Circle {
                    center: c,
                    radius: spread + r,
                },
                parts,
            )
        }
        StaticKind::Pole => {
            // A stanchion, IV pole or sign post: 2-4 cm radius, 1-1.9 m, on a low base.
            let r = rng.random_range(0.02..=0.04);
            let top = rng.random_range(1.0..1.9);
            let base = rng.random_range(0.12..0.2);
            (
                Shape2::Circle {
                    center: c,
                    radius: base,
                },
                vec![circle(c, base, 0.0, 0.03), circle(c, r, 0.0, top)],
            )
        }
        StaticKind::PlantPot => {
            // A pot 12-25 cm in radius up to 0.3-0.5 m, then stems and leaves a little wider
            // (a few stems of 1-2 cm the lasers see through the foliage's gaps).
            let r = rng.random_range(0.12..=0.25);
            let top = rng.random_range(0.3..0.5);
            let mut parts = vec![circle(c, r, 0.0, top)];
            let stems = rng.random_range(3..=6);
            for _ in 0..stems {
                let a = rng.random_range(0.0..std::f64::consts::TAU);
                let d = rng.random_range(0.0..r * 1.2);
                parts.push(circle(
                    add(c, rotate([d, 0.0], a)),
                    rng.random_range(0.01..0.025),
                    top,
                    top + rng.random_range(0.4..1.0),
                ));
            }
            (
                Shape2::Circle {
                    center: c,
                    radius: r * 1.3,
                },
                parts,
            )
        }
        StaticKind::Bag => {
            // A bag, backpack or case on the floor: 25-50 x 12-25 cm, 25-55 cm tall.
            let half = [rng.random_range(0.125..0.25), rng.random_range(0.06..0.125)];
            let top = rng.random_range(0.25..0.55);
            (rect(half), vec![boxed(c, half, yaw, 0.0, top)])
        }
        StaticKind::Railing => {
            // Posts of 2-3 cm radius every 1-1.5 m along 2-5 m, a handrail at 0.9-1.0 m.
            let len: f64 = rng.random_range(2.0..5.0);
            let every = rng.random_range(1.0..1.5);
            let r = rng.random_range(0.02..=0.03);
            let posts = (len / every).floor() as usize + 1;
            let step = len / (posts - 1).max(1) as f64;
            let mut parts: Vec<Part> = (0..posts)
                .map(|i| circle(at([-len / 2.0 + i as f64 * step, 0.0]), r, 0.0, 1.0))
                .collect();
            parts.push(boxed(c, [len / 2.0 + r, r], yaw, 0.9, 1.0));
            (rect([len / 2.0 + r, 0.1]), parts)
        }
        StaticKind::CoatStand => {
            // A pole of 2.5 cm radius to 1.8 m on three splayed feet, coats hanging from the
            // hooks down to 0.5-0.9 m.
            let mut parts = vec![circle(c, 0.025, 0.0, 1.8)];
            for i in 0..3 {
                let a = yaw + i as f64 * std::f64::consts::TAU / 3.0;
                parts.push(circle(add(c, rotate([0.22, 0.0], a)), 0.02, 0.0, 0.05));
            }
            let coats = rng.random_range(0..=3);
            for i in 0..coats {
                let a = yaw + 0.5 + i as f64 * 2.1;
                let hem = rng.random_range(0.5..0.9);
                parts.push(circle(add(c, rotate([0.12, 0.0], a)), 0.12, hem, 1.7));
            }
            (
                Shape2::Circle {
                    center: c,
                    radius: 0.28,
                },
                parts,
            )
        }
        StaticKind::Table => {
            let half = [rng.random_range(0.3..0.7), rng.random_range(0.3..0.4)];
            let r = rng.random_range(0.015..0.03);
            let (x, y) = (half[0] - 0.04, half[1] - 0.04);
            let parts = [[-x, -y], [x, -y], [x, y], [-x, y]]
                .iter()
                .map(|p| circle(at(*p), r, 0.0, 0.72))
                .collect();
            (rect(half), parts)
        }
        _ => return None,
    };
    Some(StaticObject {
        id,
        kind,
        footprint,
        parts,
    })
}

/// What a room type places: each group's kinds with their places relative to the group's
/// centre (the first is the group's anchor).
fn group_of(style: ClutterStyle, rng: &mut ChaCha8Rng) -> Vec<(StaticKind, [f64; 2], f64)> {
    use StaticKind as K;
    let pick = |rng: &mut ChaCha8Rng, table: &[(K, u32)]| {
        let total: u32 = table.iter().map(|t| t.1).sum();
        let mut x = rng.random_range(0..total);
        for &(k, w) in table {
            if x < w {
                return k;
            }
            x -= w;
        }
        table[0].0
    };
    let single = |k: K| vec![(k, [0.0, 0.0], 0.0)];
    match style {
        ClutterStyle::None => Vec::new(),
        ClutterStyle::Office | ClutterStyle::Cafe => {
            let table = if style == ClutterStyle::Office {
                [
                    (K::Table, 5),
                    (K::Bin, 1),
                    (K::Bag, 2),
                    (K::CoatStand, 1),
                    (K::PlantPot, 1),
                ]
            } else {
                [
                    (K::Table, 6),
                    (K::Stool, 2),
                    (K::Bag, 1),
                    (K::PlantPot, 1),
                    (K::Bin, 0),
                ]
            };
            let k = pick(rng, &table);
            if k != K::Table {
                return single(k);
            }
            // A desk or cafe table with 1-4 chairs or stools pulled up to its sides.
            let mut g = single(K::Table);
            let seat = if style == ClutterStyle::Cafe && rng.random_bool(0.5) {
                K::Stool
            } else {
                K::SideChair
            };
            let n = rng.random_range(1..=4);
            for i in 0..n {
                let side: [f64; 2] = [[0.0, -0.75], [0.0, 0.75], [-0.95, 0.0], [0.95, 0.0]][i];
                let yaw = (side[1]).atan2(side[0]) + std::f64::consts::PI;
                g.push((seat, side, yaw));
            }
            g
        }
        ClutterStyle::Ward => single(pick(
            rng,
            &[
                (K::Pole, 4),
                (K::SideChair, 3),
                (K::Bin, 1),
                (K::Railing, 1),
                (K::PlantPot, 1),
            ],
        )),
        ClutterStyle::Atrium => single(pick(
            rng,
            &[
                (K::PlantPot, 4),
                (K::Bench, 2),
                (K::Pole, 2),
                (K::Railing, 1),
                (K::Bin, 1),
            ],
        )),
        ClutterStyle::Station => {
            let k = pick(
                rng,
                &[
                    (K::Pole, 4),
                    (K::Bin, 1),
                    (K::Bag, 2),
                    (K::Railing, 1),
                    (K::Bench, 1),
                ],
            );
            if k != K::Pole {
                return single(k);
            }
            // A row of 3-5 queue stanchions 1.0-1.5 m apart.
            let n = rng.random_range(3..=5);
            let step = rng.random_range(1.0..1.5);
            (0..n)
                .map(|i| {
                    (
                        K::Pole,
                        [(i as f64 - (n - 1) as f64 / 2.0) * step, 0.0],
                        0.0,
                    )
                })
                .collect()
        }
    }
}

/// An object of one of the hall's own kinds (bins, benches) for a group.
fn hall_kind(
    kind: StaticKind,
    id: u32,
    c: [f64; 2],
    yaw: f64,
    rng: &mut ChaCha8Rng,
) -> StaticObject {
    match kind {
        StaticKind::Bench => {
            let hx = rng.random_range(0.6..0.9);
            let hy = 0.2;
            let b = |local: [f64; 2], half: [f64; 2], z0: f64, z1: f64| {
                boxed(add(c, rotate(local, yaw)), half, yaw, z0, z1)
            };
            StaticObject {
                id,
                kind,
                footprint: Shape2::Box {
                    center: c,
                    half: [hx, hy],
                    yaw,
                },
                parts: vec![
                    b([-(hx - 0.03), 0.0], [0.03, hy], 0.0, 0.45),
                    b([hx - 0.03, 0.0], [0.03, hy], 0.0, 0.45),
                    b([0.0, hy - 0.03], [hx, 0.03], 0.55, 0.85),
                ],
            }
        }
        _ => {
            let shape = Shape2::Circle {
                center: c,
                radius: rng.random_range(0.15..0.2),
            };
            StaticObject {
                id,
                kind: StaticKind::Bin,
                footprint: shape,
                parts: vec![Part {
                    shape,
                    z_min: 0.0,
                    z_max: 0.55,
                }],
            }
        }
    }
}

/// Places the clutter of `style` in `area`, about `style.per_100m2()` groups per 100 m^2,
/// with ids from `first_id`: each group at a random place and turn inside `area`, kept
/// [`GROUP_GAP`] from `existing` objects and from the groups placed before it, and where
/// `allowed(centre, radius)` says it may go; a group that does not fit in [`ATTEMPTS`] tries
/// is left out.
pub fn place(
    style: ClutterStyle,
    area: Rect,
    existing: &[StaticObject],
    allowed: &dyn Fn([f64; 2], f64) -> bool,
    first_id: u32,
    rng: &mut ChaCha8Rng,
) -> Vec<StaticObject> {
    let wanted = (style.per_100m2() * area.area() / 100.0).round() as usize;
    let mut out: Vec<StaticObject> = Vec::new();
    let mut id = first_id;
    for _ in 0..wanted {
        let group = group_of(style, rng);
        for _attempt in 0..ATTEMPTS {
            let yaw = rng.random_range(0.0..std::f64::consts::PI);
            let c = [
                rng.random_range(area.min[0]..area.max[0].max(area.min[0] + 1e-9)),
                rng.random_range(area.min[1]..area.max[1].max(area.min[1] + 1e-9)),
            ];
            let objs: Vec<StaticObject> = group
                .iter()
                .enumerate()
                .map(|(i, &(kind, local, turn))| {
                    let at = add(c, rotate(local, yaw));
                    let oid = id + i as u32;
                    make(kind, oid, at, yaw + turn, rng)
                        .unwrap_or_else(|| hall_kind(kind, oid, at, yaw + turn, rng))
                })
                .collect();
            // The group's bounding circle about its centre.
            let radius = objs
                .iter()
                .map(|o| norm(sub(o.footprint.center(), c)) + o.footprint.bounding_radius())
                .fold(0.0, f64::max);
            let inside = c[0] - radius >= area.min[0]
                && c[0] + radius <= area.max[0]
                && c[1] - radius >= area.min[1]
                && c[1] + radius <= area.max[1];
            let apart = existing.iter().chain(&out).all(|o| {
                norm(sub(o.footprint.center(), c))
                    > radius + o.footprint.bounding_radius() + GROUP_GAP
            });
            if inside && apart && allowed(c, radius) {
                id += objs.len() as u32;
                out.extend(objs);
                break;
            }
        }
    }
    out
}

/// Adds the clutter of `style` to a hall whose robot drives along `robot_y`: the hall's
/// floor inside the wall margin, the robot's lane and the entrances kept clear as for the
/// hall's own clutter.
pub(crate) fn add_to_hall(
    scene: &mut Scene,
    style: ClutterStyle,
    robot_y: f64,
    rng: &mut ChaCha8Rng,
) {
    if style == ClutterStyle::None {
        return;
    }
    let area = Rect {
        min: [0.3, 0.3],
        max: [scene.length_m - 0.3, scene.width_m - 0.3],
    };
    let probe = |c: [f64; 2], r: f64| StaticObject {
        id: 0,
        kind: StaticKind::Pole,
        footprint: Shape2::Circle {
            center: c,
            radius: r,
        },
        parts: Vec::new(),
    };
    let first = scene.objects.len() as u32;
    let view = scene.clone();
    let allowed = |c: [f64; 2], r: f64| view.placement_ok(&probe(c, r), robot_y);
    let added = place(style, area, &scene.objects, &allowed, first, rng);
    scene.objects.extend(added);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Legs of the kinds at laser height (0.4 m): what a detector sees.
    fn legs_at(o: &StaticObject, z: f64) -> Vec<(f64, [f64; 2])> {
        o.parts
            .iter()
            .filter(|p| p.visible_at(z))
            .filter_map(|p| match p.shape {
                Shape2::Circle { center, radius } => Some((radius, center)),
                _ => None,
            })
            .collect()
    }

    /// `[hall] clutter` adds a style's clutter after the hall's own, out of the robot's lane,
    /// and leaves the rest of the scene as it was.
    #[test]
    fn a_hall_with_a_clutter_style_keeps_its_own_scene_and_the_robot_lane() {
        use crate::config::HallConfig;
        let plain = HallConfig::default();
        let styled = HallConfig {
            clutter: ClutterStyle::Station,
            ..plain.clone()
        };
        let a = crate::hall::generate(&plain, 5.0, &mut ChaCha8Rng::seed_from_u64(8));
        let b = crate::hall::generate(&styled, 5.0, &mut ChaCha8Rng::seed_from_u64(8));
        assert_eq!(b.objects[..a.objects.len()], a.objects[..]);
        let added = &b.objects[a.objects.len()..];
        assert!(added.len() >= 4, "{}", added.len());
        for (i, o) in b.objects.iter().enumerate() {
            assert_eq!(o.id as usize, i);
        }
        for o in added {
            let c = o.footprint.center();
            assert!(
                (c[1] - 5.0).abs() >= crate::scene::ROBOT_LANE_HALF,
                "in the robot's lane: {o:?}"
            );
        }
    }

    #[test]
    fn chairs_and_stools_stand_on_thin_legs_half_a_metre_apart() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..50 {
            let chair = make(StaticKind::SideChair, 0, [2.0, 2.0], 0.7, &mut rng).unwrap();
            let legs = legs_at(&chair, 0.4);
            assert_eq!(legs.len(), 4, "{chair:?}");
            for (r, _) in &legs {
                assert!((0.01..=0.02).contains(r));
            }
            // Neighbouring legs (the square's side) 0.4-0.5 m apart.
            let side = norm(sub(legs[0].1, legs[1].1));
            assert!((0.4 - 1e-9..=0.5 + 1e-9).contains(&side), "{side}");
            // Only the back legs reach the rear laser's plane at 0.6 m.
            assert_eq!(legs_at(&chair, 0.6).len(), 2);
            let stool = make(StaticKind::Stool, 1, [0.0, 0.0], 0.0, &mut rng).unwrap();
            let legs = legs_at(&stool, 0.4);
            assert!(legs.len() == 3 || legs.len() == 4);
            for (r, c) in legs {
                assert!((0.01..=0.02).contains(&r));
                assert!((0.2 - 1e-9..=0.25 + 1e-9).contains(&norm(c)));
            }
        }
    }

    #[test]
    fn leg_scale_things_are_two_to_eight_centimetres_across() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for kind in [StaticKind::Pole, StaticKind::Railing, StaticKind::CoatStand] {
            for _ in 0..20 {
                let o = make(kind, 0, [3.0, 3.0], 0.3, &mut rng).unwrap();
                let legs = legs_at(&o, 0.4);
                assert!(!legs.is_empty(), "{kind:?}");
                for (r, _) in legs {
                    assert!((0.01..=0.04).contains(&r), "{kind:?} {r}");
                }
            }
        }
        assert!(make(StaticKind::Pillar, 0, [0.0, 0.0], 0.0, &mut rng).is_none());
    }

    #[test]
    fn each_room_type_fills_its_rectangle_without_overlaps() {
        let area = Rect {
            min: [1.0, 1.0],
            max: [21.0, 11.0],
        };
        for style in [
            ClutterStyle::Office,
            ClutterStyle::Ward,
            ClutterStyle::Atrium,
            ClutterStyle::Station,
            ClutterStyle::Cafe,
        ] {
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let objs = place(style, area, &[], &|_, _| true, 10, &mut rng);
            assert!(objs.len() >= 6, "{style:?}: {}", objs.len());
            for (i, o) in objs.iter().enumerate() {
                assert_eq!(o.id, 10 + i as u32);
                let c = o.footprint.center();
                let r = o.footprint.bounding_radius();
                assert!(
                    c[0] - r >= area.min[0] - 1e-9 && c[0] + r <= area.max[0] + 1e-9,
                    "{style:?} {o:?}"
                );
            }
            let again = place(
                style,
                area,
                &[],
                &|_, _| true,
                10,
                &mut ChaCha8Rng::seed_from_u64(3),
            );
            assert_eq!(objs, again);
            // Nothing where the caller forbids it.
            let left = place(style, area, &[], &|c, r| c[0] + r < 11.0, 0, &mut rng);
            assert!(left.iter().all(|o| o.footprint.center()[0] < 11.0));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let office = place(ClutterStyle::Office, area, &[], &|_, _| true, 0, &mut rng);
        assert!(office.iter().any(|o| o.kind == StaticKind::SideChair));
        let station = place(ClutterStyle::Station, area, &[], &|_, _| true, 0, &mut rng);
        assert!(
            station
                .iter()
                .filter(|o| o.kind == StaticKind::Pole)
                .count()
                >= 3
        );
    }
}
