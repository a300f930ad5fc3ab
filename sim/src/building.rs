//! The building generator: seeded floor plans of the kinds of places robots work in, each a
//! new layout per seed, filling `hall.length_m` x `hall.width_m`:
//!
//! - `office-floor`: a corridor along the building with offices on both sides (3.5-6 m wide,
//!   one 1-1.3 m doorway each), desks with chairs along the room walls, bins;
//! - `hospital-ward`: a wide corridor (2.4-3 m) with wards (5-7.5 m, doorways 1.2-1.5 m), beds
//!   on legs against the outer wall with a chair beside each, benches and bins in the corridor;
//! - `atrium`: an open hall with a grid of pillars, benches and plant pots between them and a
//!   cafe corner of tables and chairs;
//! - `station-concourse`: a large hall with rows of square pillars, back-to-back benches,
//!   bins, kiosks along the walls and side exits in the long walls (beams leave through them).
//!
//! Each comes with a route through doors and around corners (the robot enters two rooms of
//! a corridor building, or circles the pillars of a hall). Furniture keeps off the route and
//! out of doorways; placement for each room type is one function (`furnish_*`), so new kinds
//! of clutter go in one place.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::config::ClutterStyle;
use crate::config::HallConfig;
use crate::config::{BuildingKind, WaypointConfig};
use crate::geom::{Shape2, add, norm, rotate, sub};
use crate::plan::{PlanGeometry, rect};
use crate::scene::{Part, StaticKind, StaticObject};

/// Thickness of outer and inner walls, metres.
const OUTER_WALL: f64 = 0.25;
const INNER_WALL: f64 = 0.12;
/// Furniture keeps this far from the robot's route, metres.
const ROUTE_CLEAR: f64 = 0.9;
/// ... and this far from a doorway's centre, metres.
const DOOR_CLEAR: f64 = 1.3;
/// Free passage between two pieces of furniture (bounding boxes), metres.
const FURNITURE_GAP: f64 = 0.5;
/// Furniture keeps this far from the walls of its room, metres (desks may touch them).
const WALL_GAP: f64 = 0.05;

/// A room: its floor `[x0, y0, x1, y1]` and the centre of its doorway.
#[derive(Clone, Copy, Debug)]
struct Room {
    floor: [f64; 4],
    door: [f64; 2],
    /// +1 when the room lies above the corridor (its outer wall at the top), -1 below.
    side: f64,
}

/// What is being built.
struct Builder {
    plan: PlanGeometry,
    doors: Vec<[f64; 2]>,
    /// Objects from this index on belong to the set being placed (they may touch).
    set_start: Option<usize>,
}

impl Builder {
    fn new(l: f64, w: f64) -> Self {
        let t = OUTER_WALL;
        let walls = vec![
            rect([-t, -t, l + t, 0.0]),
            rect([-t, w, l + t, w + t]),
            rect([-t, 0.0, 0.0, w]),
            rect([l, 0.0, l + t, w]),
        ];
        Builder {
            plan: PlanGeometry {
                walls,
                objects: Vec::new(),
                no_walk: Vec::new(),
                bounds: [-t, -t, l + t, w + t],
                route: Vec::new(),
                map: None,
                map_walls: 0,
            },
            doors: Vec::new(),
            set_start: None,
        }
    }

    fn route(&mut self, pts: &[[f64; 2]]) {
        self.plan.route = pts
            .iter()
            .map(|p| WaypointConfig {
                x_m: p[0],
                y_m: p[1],
                ..WaypointConfig::default()
            })
            .collect();
    }

    /// A wall along x at `y` from `x0` to `x1` with doorways `(centre x, width)` left open.
    fn wall_x(&mut self, y: f64, x0: f64, x1: f64, doors: &[(f64, f64)]) {
        let mut x = x0;
        let mut doors = doors.to_vec();
        doors.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (c, dw) in doors {
            let a = c - dw / 2.0;
            if a > x + 0.05 {
                self.plan
                    .walls
                    .push(rect([x, y - INNER_WALL / 2.0, a, y + INNER_WALL / 2.0]));
            }
            x = c + dw / 2.0;
            self.doors.push([c, y]);
        }
        if x1 > x + 0.05 {
            self.plan
                .walls
                .push(rect([x, y - INNER_WALL / 2.0, x1, y + INNER_WALL / 2.0]));
        }
    }

    /// A wall along y at `x` from `y0` to `y1`.
    fn wall_y(&mut self, x: f64, y0: f64, y1: f64) {
        self.plan
            .walls
            .push(rect([x - INNER_WALL / 2.0, y0, x + INNER_WALL / 2.0, y1]));
    }

    /// Places `obj` if its footprint lies in `floor`, clear of the other furniture, the
    /// route and the doorways; returns whether it did.
    fn place(&mut self, mut obj: StaticObject, floor: [f64; 4]) -> bool {
        let b = crate::spatial::bbox(&obj.footprint);
        if b[0] < floor[0] + WALL_GAP
            || b[1] < floor[1] + WALL_GAP
            || b[2] > floor[2] - WALL_GAP
            || b[3] > floor[3] - WALL_GAP
        {
            return false;
        }
        let fp = obj.footprint;
        let clear_of_route = self.plan.route.windows(2).all(|w| {
            let seg = Shape2::Segment {
                a: [w[0].x_m, w[0].y_m],
                b: [w[1].x_m, w[1].y_m],
            };
            corner_distance(&fp, &seg) >= ROUTE_CLEAR
        });
        let clear_of_doors = self.doors.iter().all(|d| fp.distance(*d).0 >= DOOR_CLEAR);
        let others = self.set_start.unwrap_or(self.plan.objects.len());
        let clear_of_others = self.plan.objects[..others].iter().all(|o| {
            let q = crate::spatial::bbox(&o.footprint);
            b[2] + FURNITURE_GAP <= q[0]
                || q[2] + FURNITURE_GAP <= b[0]
                || b[3] + FURNITURE_GAP <= q[1]
                || q[3] + FURNITURE_GAP <= b[1]
        });
        if !(clear_of_route && clear_of_doors && clear_of_others) {
            return false;
        }
        obj.id = self.plan.objects.len() as u32;
        self.plan.objects.push(obj);
        true
    }

    /// Places `obj` and the objects of `with` together (a desk and its chair), or none.
    fn place_set(&mut self, objs: Vec<StaticObject>, floor: [f64; 4]) -> bool {
        let n = self.plan.objects.len();
        self.set_start = Some(n);
        let ok = objs.into_iter().all(|o| self.place(o, floor));
        self.set_start = None;
        if !ok {
            self.plan.objects.truncate(n);
        }
        ok
    }
}

/// Distance from a footprint to a route segment: the least over the footprint's boundary
/// samples (exact enough for boxes and discs a few metres across).
fn corner_distance(fp: &Shape2, seg: &Shape2) -> f64 {
    let c = fp.center();
    let r = fp.bounding_radius();
    (seg.distance(c).0 - r).max(0.0)
}

// --- Furniture: the existing static kinds, placed at a pose. ---

fn at(c: [f64; 2], yaw: f64, local: [f64; 2]) -> [f64; 2] {
    add(c, rotate(local, yaw))
}

fn leg(c: [f64; 2], yaw: f64, local: [f64; 2], r: f64, z_max: f64) -> Part {
    Part {
        shape: Shape2::Circle {
            center: at(c, yaw, local),
            radius: r,
        },
        z_min: 0.0,
        z_max,
    }
}

/// A table (or a desk, or a bed frame): four legs of radius `leg_r` up to `height`.
fn table(c: [f64; 2], half: [f64; 2], yaw: f64, leg_r: f64, height: f64) -> StaticObject {
    let (x, y) = (half[0] - 0.05, half[1] - 0.05);
    StaticObject {
        id: 0,
        kind: StaticKind::Table,
        footprint: Shape2::Box {
            center: c,
            half,
            yaw,
        },
        parts: [[-x, -y], [x, -y], [x, y], [-x, y]]
            .map(|p| leg(c, yaw, p, leg_r, height))
            .to_vec(),
    }
}

/// A chair facing `yaw` (its back behind): legs to the seat at 45 cm, back legs to 90 cm.
fn chair(c: [f64; 2], yaw: f64) -> StaticObject {
    let h = 0.2;
    let i = h - 0.02;
    StaticObject {
        id: 0,
        kind: StaticKind::Chair,
        footprint: Shape2::Box {
            center: c,
            half: [h, h],
            yaw,
        },
        parts: vec![
            leg(c, yaw, [i, -i], 0.015, 0.45),
            leg(c, yaw, [i, i], 0.015, 0.45),
            leg(c, yaw, [-i, -i], 0.015, 0.9),
            leg(c, yaw, [-i, i], 0.015, 0.9),
            Part {
                shape: Shape2::Box {
                    center: c,
                    half: [h, h],
                    yaw,
                },
                z_min: 0.43,
                z_max: 0.47,
            },
        ],
    }
}

/// A pillar, floor to ceiling: round of radius `r`, or square of half side `r`.
fn pillar(c: [f64; 2], r: f64, round: bool) -> StaticObject {
    let shape = if round {
        Shape2::Circle {
            center: c,
            radius: r,
        }
    } else {
        Shape2::Box {
            center: c,
            half: [r, r],
            yaw: 0.0,
        }
    };
    StaticObject {
        id: 0,
        kind: StaticKind::Pillar,
        footprint: shape,
        parts: vec![Part {
            shape,
            z_min: 0.0,
            z_max: 3.0,
        }],
    }
}

/// A kiosk or counter: a solid box floor to 1.1 m.
fn kiosk(c: [f64; 2], half: [f64; 2]) -> StaticObject {
    let shape = Shape2::Box {
        center: c,
        half,
        yaw: 0.0,
    };
    StaticObject {
        id: 0,
        kind: StaticKind::Pillar,
        footprint: shape,
        parts: vec![Part {
            shape,
            z_min: 0.0,
            z_max: 1.1,
        }],
    }
}

/// A bench of half length `hx` along `yaw`: two end slabs and a backrest.
fn bench(c: [f64; 2], hx: f64, yaw: f64) -> StaticObject {
    let hy = 0.2;
    let boxed = |local: [f64; 2], half: [f64; 2], z_min: f64, z_max: f64| Part {
        shape: Shape2::Box {
            center: at(c, yaw, local),
            half,
            yaw,
        },
        z_min,
        z_max,
    };
    StaticObject {
        id: 0,
        kind: StaticKind::Bench,
        footprint: Shape2::Box {
            center: c,
            half: [hx, hy],
            yaw,
        },
        parts: vec![
            boxed([-(hx - 0.03), 0.0], [0.03, hy], 0.0, 0.45),
            boxed([hx - 0.03, 0.0], [0.03, hy], 0.0, 0.45),
            boxed([0.0, hy - 0.03], [hx, 0.03], 0.55, 0.85),
        ],
    }
}

/// A bin, or a plant pot: a cylinder of radius `r` up to `height`.
fn bin(c: [f64; 2], r: f64, height: f64) -> StaticObject {
    let shape = Shape2::Circle {
        center: c,
        radius: r,
    };
    StaticObject {
        id: 0,
        kind: StaticKind::Bin,
        footprint: shape,
        parts: vec![Part {
            shape,
            z_min: 0.0,
            z_max: height,
        }],
    }
}

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

fn random_in(rng: &mut ChaCha8Rng, f: [f64; 4]) -> [f64; 2] {
    [uniform(rng, f[0], f[2]), uniform(rng, f[1], f[3])]
}

// --- Room types. ---

/// An office: desks along the walls, each with its chair, and a bin or two.
/// Adds the leg-scale clutter of a room type (`crate::clutter`: chair and stool legs, poles,
/// pots, bags, railings, coat stands) to `floor`, each object kept only where
/// [`Builder::place`] allows it (clear of the route, the doorways and the furniture).
fn add_clutter(b: &mut Builder, floor: [f64; 4], rng: &mut ChaCha8Rng, style: ClutterStyle) {
    let area = crate::clutter::Rect {
        min: [floor[0], floor[1]],
        max: [floor[2], floor[3]],
    };
    let first = b.plan.objects.len() as u32;
    let objs = crate::clutter::place(style, area, &b.plan.objects, &|_, _| true, first, rng);
    for o in objs {
        b.place(o, floor);
    }
}

fn furnish_office(b: &mut Builder, room: Room, rng: &mut ChaCha8Rng) {
    let f = room.floor;
    let area = (f[2] - f[0]) * (f[3] - f[1]);
    let desks = ((area / 7.0).round() as usize).clamp(1, 6);
    let mut placed = 0;
    for _ in 0..desks * 30 {
        if placed >= desks {
            break;
        }
        // A desk against one of the room's walls, its chair in front of it.
        let half = [uniform(rng, 0.55, 0.8), uniform(rng, 0.3, 0.4)];
        let wall = rng.random_range(0..4u32);
        let (c, yaw) = match wall {
            0 => ([uniform(rng, f[0], f[2]), f[1] + half[1] + 0.06], 0.0),
            1 => (
                [uniform(rng, f[0], f[2]), f[3] - half[1] - 0.06],
                std::f64::consts::PI,
            ),
            2 => (
                [f[0] + half[1] + 0.06, uniform(rng, f[1], f[3])],
                -std::f64::consts::FRAC_PI_2,
            ),
            _ => (
                [f[2] - half[1] - 0.06, uniform(rng, f[1], f[3])],
                std::f64::consts::FRAC_PI_2,
            ),
        };
        // The desk's "front" (+y in its frame, rotated) faces into the room.
        let front = rotate([0.0, 1.0], yaw);
        let chair_at = add(c, [front[0] * (half[1] + 0.3), front[1] * (half[1] + 0.3)]);
        let desk = table(c, half, yaw, 0.025, 0.72);
        let seat = chair(
            chair_at,
            (-front[1]).atan2(-front[0]) + std::f64::consts::PI,
        );
        if b.place_set(vec![desk, seat], f) {
            placed += 1;
        }
    }
    for _ in 0..rng.random_range(1..=2u32) {
        for _ in 0..20 {
            let c = random_in(rng, f);
            if b.place(bin(c, uniform(rng, 0.13, 0.18), 0.5), f) {
                break;
            }
        }
    }
    add_clutter(b, room.floor, rng, ClutterStyle::Office);
}

/// A ward: beds against the outer wall (their heads to it), a chair beside each, a bin.
fn furnish_ward(b: &mut Builder, room: Room, rng: &mut ChaCha8Rng) {
    let f = room.floor;
    let width = f[2] - f[0];
    let beds = ((width / 2.3).floor() as usize).clamp(1, 4);
    let pitch = width / beds as f64;
    for k in 0..beds {
        let x = f[0] + pitch * (k as f64 + 0.5) + uniform(rng, -0.2, 0.2);
        let half = [0.45, 1.0];
        let y = if room.side > 0.0 {
            f[3] - half[1] - 0.08
        } else {
            f[1] + half[1] + 0.08
        };
        let cx = x + if rng.random_bool(0.5) { 0.85 } else { -0.85 };
        let bed = table([x, y], half, 0.0, 0.03, 0.6);
        let seat = chair([cx, y - room.side * 0.3], 0.0);
        if !b.place_set(vec![bed.clone(), seat], f) {
            b.place(bed, f);
        }
    }
    for _ in 0..20 {
        let c = random_in(rng, f);
        if b.place(bin(c, uniform(rng, 0.13, 0.18), 0.5), f) {
            break;
        }
    }
    add_clutter(b, room.floor, rng, ClutterStyle::Ward);
}

/// A corridor: benches against its walls between the doorways, and bins.
fn furnish_corridor(b: &mut Builder, floor: [f64; 4], benches: usize, rng: &mut ChaCha8Rng) {
    for _ in 0..benches {
        for _ in 0..20 {
            let hx = uniform(rng, 0.6, 0.9);
            let low = rng.random_bool(0.5);
            let y = if low {
                floor[1] + 0.26
            } else {
                floor[3] - 0.26
            };
            let yaw = if low { std::f64::consts::PI } else { 0.0 };
            let x = uniform(rng, floor[0] + 1.0, floor[2] - 1.0);
            if b.place(bench([x, y], hx, yaw), floor) {
                break;
            }
        }
    }
    for _ in 0..benches / 2 + 1 {
        for _ in 0..20 {
            let low = rng.random_bool(0.5);
            let y = if low {
                floor[1] + 0.25
            } else {
                floor[3] - 0.25
            };
            let x = uniform(rng, floor[0] + 1.0, floor[2] - 1.0);
            if b.place(bin([x, y], 0.17, 0.55), floor) {
                break;
            }
        }
    }
}

/// An atrium's open floor: benches and plant pots between the pillars, a cafe corner.
fn furnish_atrium(b: &mut Builder, floor: [f64; 4], rng: &mut ChaCha8Rng) {
    let area = (floor[2] - floor[0]) * (floor[3] - floor[1]);
    for _ in 0..((area / 60.0).round() as usize).max(2) {
        for _ in 0..30 {
            let yaw = if rng.random_bool(0.5) {
                0.0
            } else {
                std::f64::consts::FRAC_PI_2
            };
            if b.place(
                bench(random_in(rng, floor), uniform(rng, 0.7, 1.0), yaw),
                floor,
            ) {
                break;
            }
        }
    }
    for _ in 0..((area / 40.0).round() as usize).max(2) {
        for _ in 0..30 {
            if b.place(
                bin(random_in(rng, floor), uniform(rng, 0.22, 0.35), 0.6),
                floor,
            ) {
                break;
            }
        }
    }
    // The cafe: tables with two to four chairs in one corner.
    let cw = 7.0f64.min((floor[2] - floor[0]) / 3.0);
    let ch = 5.0f64.min((floor[3] - floor[1]) / 3.0);
    let cafe = if rng.random_bool(0.5) {
        [floor[2] - cw, floor[3] - ch, floor[2], floor[3]]
    } else {
        [floor[0], floor[3] - ch, floor[0] + cw, floor[3]]
    };
    for _ in 0..6 {
        for _ in 0..20 {
            let c = random_in(rng, cafe);
            let r = uniform(rng, 0.35, 0.45);
            let mut set = vec![table(c, [r, r], 0.0, 0.03, 0.74)];
            let n = rng.random_range(2..=4u32);
            for k in 0..n {
                let a = k as f64 * std::f64::consts::TAU / n as f64;
                let p = add(c, rotate([r + 0.35, 0.0], a));
                set.push(chair(p, a + std::f64::consts::PI));
            }
            if b.place_set(set, cafe) {
                break;
            }
        }
    }
    add_clutter(b, floor, rng, ClutterStyle::Atrium);
}

/// A concourse floor: back-to-back benches, bins, kiosks against the walls.
fn furnish_concourse(b: &mut Builder, floor: [f64; 4], rng: &mut ChaCha8Rng) {
    let area = (floor[2] - floor[0]) * (floor[3] - floor[1]);
    for _ in 0..((area / 120.0).round() as usize).max(2) {
        for _ in 0..30 {
            let c = random_in(rng, floor);
            let hx = uniform(rng, 0.8, 1.2);
            // Two benches back to back: one object.
            let (front, back) = (
                bench([c[0], c[1] - 0.21], hx, std::f64::consts::PI),
                bench([c[0], c[1] + 0.21], hx, 0.0),
            );
            let mut pair = front;
            pair.footprint = Shape2::Box {
                center: c,
                half: [hx, 0.41],
                yaw: 0.0,
            };
            pair.parts.extend(back.parts);
            if b.place(pair, floor) {
                break;
            }
        }
    }
    for _ in 0..((area / 80.0).round() as usize).max(2) {
        for _ in 0..30 {
            if b.place(
                bin(random_in(rng, floor), uniform(rng, 0.15, 0.2), 0.6),
                floor,
            ) {
                break;
            }
        }
    }
    for _ in 0..rng.random_range(2..=4u32) {
        for _ in 0..30 {
            let half = [uniform(rng, 0.8, 1.5), uniform(rng, 0.5, 0.8)];
            let low = rng.random_bool(0.5);
            let y = if low {
                floor[1] + half[1] + 0.06
            } else {
                floor[3] - half[1] - 0.06
            };
            let x = uniform(rng, floor[0] + half[0], floor[2] - half[0]);
            if b.place(kiosk([x, y], half), floor) {
                break;
            }
        }
    }
    add_clutter(b, floor, rng, ClutterStyle::Station);
}

// --- Layouts. ---

/// Cuts `[x0, x1]` into rooms `lo..hi` m wide (the last takes what is left).
fn cut(rng: &mut ChaCha8Rng, x0: f64, x1: f64, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut x = x0;
    while x1 - x > 1e-9 {
        let mut w = uniform(rng, lo, hi);
        if x1 - x - w < lo {
            w = x1 - x;
        }
        out.push((x, x + w));
        x += w;
    }
    out
}

/// A corridor building: rooms on both sides of a corridor along x.
fn corridor_building(kind: BuildingKind, l: f64, w: f64, rng: &mut ChaCha8Rng) -> PlanGeometry {
    let ward = kind == BuildingKind::HospitalWard;
    let (cw, rooms_w, door_w) = if ward {
        (uniform(rng, 2.4, 3.0), (5.0, 7.5), (1.2, 1.5))
    } else {
        (uniform(rng, 1.8, 2.4), (3.5, 6.0), (1.0, 1.3))
    };
    let cw = cw.min(w - 2.0);
    let yc = (w / 2.0 + uniform(rng, -0.5, 0.5)).clamp(cw / 2.0 + 1.0, w - cw / 2.0 - 1.0);
    let (y_lo, y_hi) = (yc - cw / 2.0, yc + cw / 2.0);
    let mut b = Builder::new(l, w);
    let mut rooms = Vec::new();
    for side in [-1.0, 1.0] {
        let (r0, r1) = if side < 0.0 { (0.0, y_lo) } else { (y_hi, w) };
        if r1 - r0 < 2.5 {
            // No room for rooms on this side: the corridor wall is the outer wall.
            b.wall_x(if side < 0.0 { y_lo } else { y_hi }, 0.0, l, &[]);
            continue;
        }
        let mut doors = Vec::new();
        let cuts = cut(rng, 0.0, l, rooms_w.0, rooms_w.1);
        for (k, &(x0, x1)) in cuts.iter().enumerate() {
            if k > 0 {
                b.wall_y(x0, r0, r1);
            }
            let dw = uniform(rng, door_w.0, door_w.1).min(x1 - x0 - 0.8);
            let dx = uniform(rng, x0 + 0.4 + dw / 2.0, x1 - 0.4 - dw / 2.0);
            doors.push((dx, dw));
            let wall_y = if side < 0.0 { y_lo } else { y_hi };
            let t = INNER_WALL / 2.0;
            let floor = if side < 0.0 {
                [x0 + t, r0, x1 - t, r1 - t]
            } else {
                [x0 + t, r0 + t, x1 - t, r1]
            };
            rooms.push(Room {
                floor,
                door: [dx, wall_y],
                side,
            });
        }
        b.wall_x(if side < 0.0 { y_lo } else { y_hi }, 0.0, l, &doors);
    }
    // The route: along the corridor, into a room on each side and out again.
    let mut pts = vec![[1.0, yc]];
    let below: Vec<&Room> = rooms.iter().filter(|r| r.side < 0.0).collect();
    let above: Vec<&Room> = rooms.iter().filter(|r| r.side > 0.0).collect();
    let first = below
        .iter()
        .find(|r| r.door[0] > 2.5 && r.door[0] < l / 2.0);
    let second = above
        .iter()
        .find(|r| r.door[0] > l / 2.0 && r.door[0] < l - 2.5)
        .or_else(|| {
            above
                .iter()
                .find(|r| r.door[0] > 2.5 && r.door[0] < l - 2.5)
        });
    for r in [first, second].into_iter().flatten() {
        let inside = [r.door[0], r.door[1] + r.side * 1.2];
        let mid = [
            ((r.floor[0] + r.floor[2]) / 2.0).clamp(r.floor[0] + 1.0, r.floor[2] - 1.0),
            (r.floor[1] + r.floor[3]) / 2.0,
        ];
        pts.push([r.door[0], yc]);
        pts.push(inside);
        pts.push(mid);
        pts.push(inside);
        pts.push([r.door[0], yc]);
    }
    pts.push([l - 1.0, yc]);
    // Consecutive duplicates (a room centre straight in from its door) go.
    pts.dedup_by(|a, b| norm(sub(*a, *b)) < 0.3);
    b.route(&pts);
    let corridor = [0.0, y_lo + INNER_WALL / 2.0, l, y_hi - INNER_WALL / 2.0];
    for r in &rooms {
        if ward {
            furnish_ward(&mut b, *r, rng);
        } else {
            furnish_office(&mut b, *r, rng);
        }
    }
    let benches = if ward {
        (l / 8.0) as usize
    } else {
        (l / 20.0) as usize
    };
    furnish_corridor(&mut b, corridor, benches, rng);
    b.plan
}

/// An open hall: a grid of pillars, its own furniture, a route around and between them.
fn open_hall(kind: BuildingKind, l: f64, w: f64, rng: &mut ChaCha8Rng) -> PlanGeometry {
    let station = kind == BuildingKind::StationConcourse;
    let mut b = Builder::new(l, w);
    if station {
        // Side exits: 3 m openings in each long wall (beams leave through them; people do
        // not: the walkable region ends with the plan).
        b.plan.walls.clear();
        let t = OUTER_WALL;
        let exits: Vec<f64> = (0..2)
            .map(|k| l * (0.3 + 0.4 * k as f64) + uniform(rng, -2.0, 2.0))
            .collect();
        for (y0, y1) in [(-t, 0.0), (w, w + t)] {
            let mut x = -t;
            for &e in &exits {
                b.plan.walls.push(rect([x, y0, e - 1.5, y1]));
                x = e + 1.5;
            }
            b.plan.walls.push(rect([x, y0, l + t, y1]));
        }
        b.plan.walls.push(rect([-t, 0.0, 0.0, w]));
        b.plan.walls.push(rect([l, 0.0, l + t, w]));
        // Beyond an exit nobody walks: a strip outside the long walls is no-walk space.
        b.plan.no_walk.push(rect([-t, -t - 1.0, l + t, -t]));
        b.plan.no_walk.push(rect([-t, w + t, l + t, w + t + 1.0]));
        b.plan.bounds = [-t, -t - 1.0, l + t, w + t + 1.0];
    }
    let (sx, sy) = if station {
        (uniform(rng, 7.0, 10.0), uniform(rng, 7.0, 9.0))
    } else {
        (uniform(rng, 5.0, 8.0), uniform(rng, 5.0, 7.0))
    };
    let nx = (((l - 6.0) / sx).floor() as usize).max(1);
    let ny = (((w - 6.0) / sy).floor() as usize).max(1);
    let ox = (l - (nx - 1) as f64 * sx) / 2.0;
    let oy = (w - (ny - 1) as f64 * sy) / 2.0;
    let round = !station && rng.random_bool(0.6);
    let r = if station {
        uniform(rng, 0.3, 0.45)
    } else {
        uniform(rng, 0.2, 0.35)
    };
    // The route first (pillars are on a grid clear of it by construction: it runs 1.5 m from
    // the walls and through the middle of a gap between two columns).
    // Through the first or second gap between two columns (a corner soon after the start).
    let gx = if nx >= 3 && !station {
        ox + sx * (rng.random_range(0..2usize) as f64 + 0.5)
    } else {
        ox + sx / 2.0
    };
    let m = 1.5;
    let pts = if station {
        let gy = if ny >= 2 { oy + sy * 0.5 } else { w / 2.0 };
        vec![
            [m, m],
            [gx, m],
            [gx, gy],
            [l - m, gy],
            [l - m, w - m],
            [m, w - m],
        ]
    } else {
        // A loop around the corner block of pillars.
        let gy = if ny >= 2 { oy + sy * 0.5 } else { w - m };
        vec![[m, m], [gx, m], [gx, gy], [m, gy]]
    };
    b.route(&pts);
    for i in 0..nx {
        for j in 0..ny {
            let c = [ox + i as f64 * sx, oy + j as f64 * sy];
            let mut p = pillar(c, r, round);
            p.id = b.plan.objects.len() as u32;
            // Pillars keep off the route too (a small hall's grid may fall on it).
            let fp = p.footprint;
            let clear = b.plan.route.windows(2).all(|wp| {
                let seg = Shape2::Segment {
                    a: [wp[0].x_m, wp[0].y_m],
                    b: [wp[1].x_m, wp[1].y_m],
                };
                corner_distance(&fp, &seg) >= ROUTE_CLEAR
            });
            if clear {
                b.plan.objects.push(p);
            }
        }
    }
    let inner = [0.3, 0.3, l - 0.3, w - 0.3];
    if station {
        furnish_concourse(&mut b, inner, rng);
    } else {
        furnish_atrium(&mut b, inner, rng);
    }
    b.plan
}

/// A building of `kind` filling `hall.length_m` x `hall.width_m`, drawn from `rng`.
pub(crate) fn generate(
    kind: BuildingKind,
    hall: &HallConfig,
    rng: &mut ChaCha8Rng,
) -> PlanGeometry {
    let (l, w) = (hall.length_m, hall.width_m);
    match kind {
        BuildingKind::OfficeFloor | BuildingKind::HospitalWard => {
            corridor_building(kind, l, w, rng)
        }
        BuildingKind::Atrium | BuildingKind::StationConcourse => open_hall(kind, l, w, rng),
        BuildingKind::None | BuildingKind::Mix => Builder::new(l, w).plan,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn hall(l: f64, w: f64) -> HallConfig {
        HallConfig {
            length_m: l,
            width_m: w,
            ..HallConfig::default()
        }
    }

    #[test]
    fn every_kind_is_seeded_with_a_new_layout_per_seed_and_furniture_off_the_route() {
        for (kind, l, w) in [
            (BuildingKind::OfficeFloor, 36.0, 14.0),
            (BuildingKind::HospitalWard, 40.0, 16.0),
            (BuildingKind::Atrium, 30.0, 24.0),
            (BuildingKind::StationConcourse, 48.0, 30.0),
        ] {
            let g = |s| generate(kind, &hall(l, w), &mut ChaCha8Rng::seed_from_u64(s));
            let (a, again, other) = (g(1), g(1), g(2));
            assert_eq!(a, again, "{kind:?}");
            assert_ne!(a.objects, other.objects, "{kind:?}: a new layout per seed");
            if matches!(kind, BuildingKind::OfficeFloor | BuildingKind::HospitalWard) {
                assert_ne!(a.walls, other.walls, "{kind:?}: new rooms per seed");
            }
            assert!(a.route.len() >= 4, "{kind:?}: {:?}", a.route);
            assert!(
                a.objects.len() >= 8,
                "{kind:?}: {} objects",
                a.objects.len()
            );
            for (k, o) in a.objects.iter().enumerate() {
                assert_eq!(o.id as usize, k);
                let c = o.footprint.center();
                assert!(
                    c[0] > 0.0 && c[0] < l && c[1] > 0.0 && c[1] < w,
                    "{kind:?} {o:?}"
                );
                for seg in a.route.windows(2) {
                    let s = Shape2::Segment {
                        a: [seg[0].x_m, seg[0].y_m],
                        b: [seg[1].x_m, seg[1].y_m],
                    };
                    assert!(
                        corner_distance(&o.footprint, &s) >= ROUTE_CLEAR - 1e-9,
                        "{kind:?}"
                    );
                }
            }
        }
    }

    /// Every generated route stays in the free space its start reaches (the simulation
    /// refuses a route through a wall), over many seeds of each kind.
    #[test]
    fn generated_routes_stay_in_free_space() {
        for (kind, l, w) in [
            (BuildingKind::OfficeFloor, 36.0, 14.0),
            (BuildingKind::HospitalWard, 40.0, 16.0),
            (BuildingKind::Atrium, 30.0, 24.0),
            (BuildingKind::StationConcourse, 48.0, 30.0),
        ] {
            let mut cfg = crate::SimConfig::default();
            cfg.building.kind = kind;
            cfg.hall.length_m = l;
            cfg.hall.width_m = w;
            cfg.crowd.people = 0;
            cfg.phase.truncate(1);
            cfg.phase[0].duration_s = 0.2;
            for seed in 1..=25 {
                if let Err(e) = crate::Simulation::new(&cfg, seed) {
                    panic!("{kind:?} seed {seed}: {e}");
                }
            }
        }
    }
}
