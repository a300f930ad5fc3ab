//! People: groups that enter at one end of the hall and leave at the other, driven by a social
//! force model (goal, repulsion from people and obstacles, group coherence) whose velocities
//! rapier integrates with contacts; and a gait model that places the legs' cross-sections at
//! each laser's height every step.
//!
//! Gait: one leg in stance (its foot still on the floor) while the other swings from where it
//! lifted to ahead of the hip; the step frequency is f = 0.87 + 0.74 v Hz; the cross-section
//! at height z moves (H - z) / H of the foot's excursion from the hip (H: hip height).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::behaviour::{
    self as bh, Build, StopPlan, carried_shape, coat_blob, draw_stop, draw_traits, ring_places,
    weight_shift,
};
use crate::config::CrowdConfig;
use crate::frame::{Carried, CarriedKind, LegTruth, PersonTruth, Stop};
use crate::geom::{Shape2, add, dot, norm, rotate, scale, sub};
use crate::scene::Scene;
use crate::world::{BODY_RADIUS, PersonHandles, ROBOT_HALF, World};

mod plan_goals;

/// Relaxation time of the driving force, seconds (pedsim).
const TAU_RELAX: f64 = 0.5;
/// Person-person repulsion strength (m/s^2) and range (m).
const A_PEOPLE: f64 = 2.0;
const B_PEOPLE: f64 = 0.3;
/// Beyond this distance other people exert no force, metres.
const PEOPLE_RANGE_M: f64 = 3.0;
/// Body-force gain (m/s^2 per metre of overlap) and the margin at which it starts.
const K_BODY: f64 = 60.0;
const CONTACT_MARGIN: f64 = 0.05;
/// Anticipatory avoidance: strength (m/s^2), wanted clearance (m), time scale (s).
const A_AVOID: f64 = 3.0;
const AVOID_CLEARANCE: f64 = 0.35;
const T_AVOID: f64 = 1.5;
/// Weight of people behind (anisotropy, 1 = isotropic).
const LAMBDA: f64 = 0.5;
/// Obstacle repulsion strength (m/s^2) and range (m).
const A_OBST: f64 = 6.0;
const B_OBST: f64 = 0.2;
/// Obstacles farther than this from a walker exert no force, metres.
pub(crate) const OBSTACLE_RANGE: f64 = 2.0;
/// Group coherence gain (1/s^2) and cap (m/s^2): the pull towards one's place in the group.
const K_GROUP: f64 = 1.5;
const MAX_GROUP_ACC: f64 = 1.5;
/// Spacing of group members walking abreast, metres, and between sub-group rows.
const ABREAST: f64 = 0.75;
const ROW_GAP: f64 = 1.1;
/// Density (people per m^2) at which a group is fully bent into a V.
const V_DENSITY: f64 = 0.3;
/// How far past the exit wall a walker is removed, metres.
const EXIT_MARGIN: f64 = 1.5;
/// Going around: the sideways acceleration (m/s^2) with which a walker steers past an obstacle,
/// the robot or a slow person in its way, and the distance (m, from the body's edge) at which
/// it starts. People walk around what blocks them rather than pushing against it: without this
/// a walker heading straight at a still robot or a table stops where the driving force and the
/// repulsion balance, and stays there.
const A_AROUND: f64 = 2.5;
const AROUND_RANGE: f64 = 1.2;
/// A person ahead counts as in the way when their speed along one's heading is below this
/// fraction of one's own desired speed.
const SLOW_AHEAD: f64 = 0.5;
/// A group's waypoint (but its last) counts as reached within this distance of its centroid,
/// metres (a waypoint drawn just in front of a table or the robot is not to be stood at).
const WAYPOINT_RADIUS: f64 = 1.0;
/// Stepping aside: a walker that has been still for `STALL_S` seconds (boxed in by people,
/// furniture or the robot where the forces balance) turns its heading by `DETOUR_ANGLE` to one
/// side for `DETOUR_S` seconds, the right first, then the left, alternating.
const STALL_S: f64 = 1.0;
const DETOUR_S: f64 = 1.5;
const DETOUR_ANGLE: f64 = 1.2;
/// Below this body speed a walker counts as still, m/s (the moving label's threshold).
const STILL_MPS: f64 = 0.1;
/// Offset of the behaviour stream from the crowd's.
const BEHAVIOUR_STREAM: u64 = 1 << 32;
/// A stop is made only this far (m, beyond the ring) from the robot's lane, inside the hall
/// at least this far from the end walls.
const STOP_LANE_CLEAR: f64 = 1.0;
const STOP_END_CLEAR: f64 = 2.0;
/// Fastest walk to one's place in a ring, m/s, and the time scale of getting there, s.
const TO_PLACE_MPS: f64 = 0.8;
const TO_PLACE_S: f64 = 0.5;
/// A pausing walker turns to its new direction in the last this many seconds, at most this
/// fast (rad/s).
const TURN_S: f64 = 1.2;
const TURN_RATE: f64 = 2.5;

/// One person.
pub(crate) struct Person {
    pub(crate) id: u32,
    pub(crate) group: u32,
    pub(crate) standing: bool,
    handles: PersonHandles,
    /// Desired speed, m/s.
    speed: f64,
    /// Place in the group's formation: x forward, y left, metres.
    slot: [f64; 2],
    /// Hip height, leg spacing and radii (adult or child).
    build: Build,
    /// Height of a long coat's or skirt's hem (both legs one blob above it), metres.
    coat_hem: Option<f64>,
    /// The trolley or case this person pushes or pulls.
    carried: Option<CarriedKind>,
    /// Why this walker stands still on purpose now, its place there, the direction it faces
    /// and the seconds since it stopped.
    stop: Option<Stop>,
    stop_place: [f64; 2],
    face: [f64; 2],
    stop_t: f64,
    pub(crate) pos: [f64; 2],
    pub(crate) vel: [f64; 2],
    heading: [f64; 2],
    feet: [[f64; 2]; 2],
    lift: [[f64; 2]; 2],
    stance: usize,
    phase: f64,
    /// Seconds this walker has been still.
    still_s: f64,
    /// Seconds of stepping aside left, and to which side (-1 right, +1 left).
    detour_s: f64,
    detour_side: f64,
    /// Per leg and layer (`leg * layers + k`): cross-section centre and radius.
    pub(crate) legs: Vec<Option<([f64; 2], f64)>>,
    /// Per layer: the blob a long coat or skirt makes of both legs (the lasers see it instead
    /// of the legs).
    pub(crate) blobs: Vec<Option<Shape2>>,
    /// Per layer: the carried object's cross-section.
    pub(crate) carried_parts: Vec<Option<Shape2>>,
}

/// A group walking together.
struct Group {
    id: u32,
    /// +1 walking towards +x, -1 towards -x.
    dir: f64,
    waypoints: Vec<[f64; 2]>,
    wp: usize,
    /// A stop it will make once it has passed waypoint `stop_wp`, and the seconds left of
    /// the stop under way.
    plan: Option<StopPlan>,
    stop_wp: usize,
    stopped_s: Option<f64>,
}

/// A group waiting to enter: drawn once, placed when its entry area is clear.
struct Pending {
    size: usize,
    dir: f64,
    speed: f64,
    lane_in: f64,
    lane_out: f64,
    mid: [f64; 2],
}

/// What a new person starts with.
pub(crate) struct NewPerson {
    pub(crate) group: u32,
    pub(crate) pos: [f64; 2],
    pub(crate) heading: [f64; 2],
    pub(crate) standing: bool,
    pub(crate) speed: f64,
    pub(crate) slot: [f64; 2],
    /// Drawn with the group (children slow it down); `None`: drawn now.
    pub(crate) traits: Option<bh::Traits>,
}

/// The crowd.
pub(crate) struct Crowd {
    cfg: CrowdConfig,
    heights: Vec<f64>,
    pub(crate) people: Vec<Person>,
    groups: Vec<Group>,
    pending: Option<Pending>,
    next_person: u32,
    next_group: u32,
    rng: ChaCha8Rng,
    /// The behaviour draws (children, coats, trolleys, stops): a stream of its own, so the
    /// crowd's draws are those of before the behaviour keys.
    brng: ChaCha8Rng,
    /// A floor plan's walkable region: people live in it and walk between its places.
    walk: Option<std::sync::Arc<crate::walk::Walk>>,
}

/// The sideways acceleration that takes a walker heading `e` at velocity `vel` past something
/// at distance `dist` from its body's edge, whose direction away from it is `away` (unit):
/// along the tangent that keeps most of the heading and of the sideways motion already under
/// way (so the side does not flip-flop), the right-hand one when the encounter is head-on
/// (people keep to the right); zero when the walker is not heading into it or it is out of
/// range.
fn around(e: [f64; 2], vel: [f64; 2], away: [f64; 2], dist: f64) -> [f64; 2] {
    let into = -dot(e, away);
    let near = 1.0 - dist.max(0.0) / AROUND_RANGE;
    if into <= 0.0 || near <= 0.0 {
        return [0.0, 0.0];
    }
    let t = [-away[1], away[0]];
    let along = dot(t, e) + 0.5 * dot(t, vel);
    let right = [e[1], -e[0]];
    let side = if along.abs() > 0.05 {
        along.signum()
    } else if dot(t, right) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    scale(t, side * A_AROUND * into * near)
}

fn normalize(v: [f64; 2]) -> [f64; 2] {
    let n = norm(v);
    if n > 1e-12 {
        scale(v, 1.0 / n)
    } else {
        [0.0, 0.0]
    }
}

/// A group's centroid: the mean position of its walkers, the mean of their formation slots,
/// and how many walkers it has.
type Centroid = ([f64; 2], [f64; 2], usize);

/// What a walker's social forces read in one step besides the people.
struct Surroundings<'a> {
    /// Per group: its centroid.
    centroid: &'a [Centroid],
    /// Per group: its heading.
    heading: &'a [[f64; 2]],
    /// Trolleys and cases with the index of their person ([`Crowd::carried_obstacles`]).
    carried: &'a [(usize, Shape2)],
    /// Walls and clutter.
    obstacles: &'a crate::spatial::Obstacles,
    /// The robot's position and velocity.
    robot: ([f64; 2], [f64; 2]),
}

/// The index in `groups` of the group `id`.
fn group_index(groups: &[Group], id: u32) -> Option<usize> {
    groups.iter().position(|g| g.id == id)
}

/// `acc` plus the anticipatory avoidance of something at `r` from the walker (heading `e`)
/// moving at `u` relative to it (`uu = |u|^2`): steer away from where it will be at the
/// closest approach when that comes within `reach`.
fn avoid_closest_approach(
    r: [f64; 2],
    u: [f64; 2],
    uu: f64,
    reach: f64,
    e: [f64; 2],
    mut acc: [f64; 2],
) -> [f64; 2] {
    let t = (-dot(r, u) / uu).clamp(0.0, 3.0);
    let closest = add(r, scale(u, t));
    let dmin = norm(closest);
    if t > 0.0 && dmin < reach {
        let away = if dmin > 1e-3 {
            scale(closest, -1.0 / dmin)
        } else {
            [e[1], -e[0]]
        };
        let k = A_AVOID * (1.0 - dmin / reach) * (-t / T_AVOID).exp();
        acc = add(acc, scale(away, k));
    }
    acc
}

/// `acc` plus the forces of the other people on walker `i` (`p`, heading `e`): repulsion
/// (weaker from those behind) and body contact, going around those in the way, and
/// anticipation of where they will be.
fn people_forces(
    people: &[Person],
    i: usize,
    p: &Person,
    e: [f64; 2],
    mut acc: [f64; 2],
) -> [f64; 2] {
    for (j, q) in people.iter().enumerate() {
        if j == i {
            continue;
        }
        let d = sub(p.pos, q.pos);
        // Most pairs are far apart: the square settles them without a root (the margin keeps
        // every pair whose rounded root is within range).
        if d[0] * d[0] + d[1] * d[1] > PEOPLE_RANGE_M * PEOPLE_RANGE_M + 1e-9 {
            continue;
        }
        let dist = norm(d);
        if !(1e-9..=PEOPLE_RANGE_M).contains(&dist) {
            continue;
        }
        let nij = scale(d, 1.0 / dist);
        let cos_phi = -dot(nij, e);
        let w = LAMBDA + (1.0 - LAMBDA) * (1.0 + cos_phi) / 2.0;
        let mut f = A_PEOPLE * ((2.0 * BODY_RADIUS - dist) / B_PEOPLE).exp() * w;
        // Body force: bodies in contact push back hard (Helbing's k (r_ij - d_ij)).
        let contact = 2.0 * BODY_RADIUS + CONTACT_MARGIN - dist;
        if contact > 0.0 {
            f += K_BODY * contact;
        }
        acc = add(acc, scale(nij, f));
        // Going around a person who is in the way and not walking on ahead.
        if dot(q.vel, e) < SLOW_AHEAD * p.speed {
            acc = add(acc, around(e, p.vel, nij, dist - 2.0 * BODY_RADIUS));
        }
        // Anticipation: steer away from where the other will be at the closest
        // approach (people sidestep a head-on encounter well before contact).
        let r = scale(d, -1.0);
        let u = sub(q.vel, p.vel);
        let uu = dot(u, u);
        if uu > 1e-6 {
            let reach = 2.0 * BODY_RADIUS + AVOID_CLEARANCE;
            acc = avoid_closest_approach(r, u, uu, reach, e, acc);
        }
    }
    acc
}

/// `acc` plus the anticipation of the robot (position and velocity `robot`), a moving
/// obstacle, by walker `p` heading `e`.
fn robot_avoidance(
    p: &Person,
    e: [f64; 2],
    robot: ([f64; 2], [f64; 2]),
    acc: [f64; 2],
) -> [f64; 2] {
    let r = sub(robot.0, p.pos);
    let u = sub(robot.1, p.vel);
    let uu = dot(u, u);
    let reach = BODY_RADIUS + norm(ROBOT_HALF) + AVOID_CLEARANCE;
    if uu > 1e-6 && norm(r) < 4.0 {
        avoid_closest_approach(r, u, uu, reach, e, acc)
    } else {
        acc
    }
}

/// `acc` plus the repulsion of walls, clutter, the robot and other people's trolleys and
/// cases on walker `i` (`p`, heading `e`), going around them and braking towards them.
fn obstacle_forces(
    i: usize,
    p: &Person,
    e: [f64; 2],
    s: &Surroundings,
    mut acc: [f64; 2],
) -> [f64; 2] {
    let others_carried = s.carried.iter().filter(|(j, _)| *j != i).map(|(_, s)| *s);
    for o in s.obstacles.near(p.pos).chain(others_carried) {
        let (dist, nrm) = o.distance(p.pos);
        if dist < OBSTACLE_RANGE {
            let mut f = A_OBST * ((BODY_RADIUS - dist) / B_OBST).exp();
            let contact = BODY_RADIUS + CONTACT_MARGIN - dist;
            if contact > 0.0 {
                f += K_BODY * contact;
            }
            acc = add(acc, scale(nrm, f.min(50.0)));
            acc = add(acc, around(e, p.vel, nrm, dist - BODY_RADIUS));
            // Walking towards it: slow the approach (people do not bump into
            // furniture or walls head-on).
            let closing = -dot(p.vel, nrm);
            if closing > 0.0 && dist < 1.0 {
                let brake = closing * (1.0 - dist.max(0.0)) / TAU_RELAX;
                acc = add(acc, scale(nrm, brake));
            }
        }
    }
    acc
}

/// `acc` plus group coherence: the pull of walker `p` (of group `g`) towards its place in
/// the formation, capped at `MAX_GROUP_ACC`.
fn group_pull(p: &Person, g: Option<usize>, s: &Surroundings, acc: [f64; 2]) -> [f64; 2] {
    let Some(g) = g.filter(|&g| s.centroid[g].2 > 1) else {
        return acc;
    };
    let (centroid, heading) = (s.centroid[g], s.heading[g]);
    let angle = heading[1].atan2(heading[0]);
    let slot = add(centroid.0, rotate(sub(p.slot, centroid.1), angle));
    let mut pull = scale(sub(slot, p.pos), K_GROUP);
    let m = norm(pull);
    if m > MAX_GROUP_ACC {
        pull = scale(pull, MAX_GROUP_ACC / m);
    }
    add(acc, pull)
}

/// Formation offsets of a group of `size` (x forward, y left): sub-groups of 2-3 walking
/// abreast one behind another; with rising density a row of 3 bends into a V (the middle one
/// walks behind) and tightens.
pub(crate) fn formation(size: usize, density: f64) -> Vec<[f64; 2]> {
    let bend = (density / V_DENSITY).clamp(0.0, 1.0);
    let spacing = ABREAST - 0.15 * bend;
    let rows = size.div_ceil(3).max(1);
    let (base, extra) = (size / rows, size % rows);
    let mut out = Vec::with_capacity(size);
    for r in 0..rows {
        let m = base + usize::from(r < extra);
        let half = (m as f64 - 1.0) / 2.0;
        for i in 0..m {
            let y = (i as f64 - half) * spacing;
            let x = if m >= 3 {
                -0.35 * bend * (1.0 - y.abs() / (half * spacing))
            } else {
                0.0
            };
            out.push([x - ROW_GAP * r as f64, y]);
        }
    }
    out
}

impl Crowd {
    pub(crate) fn new(cfg: &CrowdConfig, heights: &[f64], rng: ChaCha8Rng) -> Self {
        let mut brng = rng.clone();
        brng.set_stream(rng.get_stream().wrapping_add(BEHAVIOUR_STREAM));
        Crowd {
            brng,
            cfg: cfg.clone(),
            heights: heights.to_vec(),
            people: Vec::new(),
            groups: Vec::new(),
            pending: None,
            next_person: 0,
            next_group: 0,
            rng,
            walk: None,
        }
    }

    fn walkers(&self) -> usize {
        self.people.iter().filter(|p| !p.standing).count()
    }

    fn draw_speed(&mut self) -> f64 {
        let z: f64 = self.rng.sample(StandardNormal);
        (self.cfg.speed_mean_mps + self.cfg.speed_sd_mps * z)
            .clamp(0.3 * self.cfg.speed_mean_mps.min(1.0), 2.5)
    }

    /// Adds one person (the new id is the last of `people`).
    pub(crate) fn new_person(&mut self, n: NewPerson, world: &mut World) {
        let NewPerson {
            group,
            pos,
            heading,
            standing,
            speed,
            slot,
            traits,
        } = n;
        let id = self.next_person;
        self.next_person += 1;
        // The adult draws always come from the crowd's stream (so it stays aligned); a child
        // or a coat comes from the behaviour stream.
        let adult = Build::adult(&mut self.rng);
        let traits = match traits {
            Some(t) => t,
            None => draw_traits(&self.cfg, &mut self.brng, false),
        };
        let build = if traits.child {
            Build::child(&mut self.brng)
        } else {
            adult
        };
        let handles = world.add_person(id, pos, standing);
        let layers = self.heights.len();
        let mut p = Person {
            id,
            group,
            standing,
            handles,
            speed,
            slot,
            build,
            coat_hem: traits.coat_hem,
            carried: traits.carried,
            stop: None,
            stop_place: pos,
            face: heading,
            stop_t: 0.0,
            pos,
            vel: [0.0, 0.0],
            heading,
            feet: [pos, pos],
            lift: [pos, pos],
            stance: self.rng.random_range(0..2usize),
            phase: self.rng.random_range(0.0..1.0),
            still_s: 0.0,
            detour_s: 0.0,
            detour_side: 1.0,
            legs: vec![None; 2 * layers],
            blobs: vec![None; layers],
            carried_parts: vec![None; layers],
        };
        p.feet = [p.neutral(0), p.neutral(1)];
        p.lift = p.feet;
        p.place_legs(&self.heights);
        self.people.push(p);
    }

    /// Fills the hall at time 0: walking groups at random places and the standing people.
    pub(crate) fn populate(&mut self, scene: &Scene, robot: [f64; 2], world: &mut World) {
        if self.walk.is_some() {
            return self.populate_plan(robot, world);
        }
        let target = self.cfg.people as usize;
        let mut attempts = 0;
        while self.walkers() < target && attempts < 200 {
            attempts += 1;
            let spec = self.draw_group(scene, target - self.walkers());
            let anchor = [
                self.rng.random_range(1.5..(scene.length_m - 1.5).max(1.6)),
                self.rng.random_range(0.8..(scene.width_m - 0.8).max(0.9)),
            ];
            let slots = formation(spec.size, self.density(scene));
            let heading = [spec.dir, 0.0];
            let members: Vec<[f64; 2]> = slots
                .iter()
                .map(|s| {
                    add(
                        anchor,
                        rotate(
                            *s,
                            if spec.dir > 0.0 {
                                0.0
                            } else {
                                std::f64::consts::PI
                            },
                        ),
                    )
                })
                .collect();
            if members.iter().all(|m| self.free_inside(scene, robot, *m)) {
                let exit = if spec.dir > 0.0 { scene.length_m } else { 0.0 };
                let y = scene.width_m / 2.0 + spec.lane_out;
                let waypoints = vec![[exit - spec.dir * 1.5, y], [exit + spec.dir * 3.0, y]];
                self.add_group(spec, &slots, &members, heading, waypoints, false, world);
            }
        }
        for _ in 0..self.cfg.standing {
            for _attempt in 0..200 {
                let p = [
                    self.rng.random_range(0.6..(scene.length_m - 0.6).max(0.7)),
                    self.rng.random_range(0.6..(scene.width_m - 0.6).max(0.7)),
                ];
                let yaw = self
                    .rng
                    .random_range(-std::f64::consts::PI..std::f64::consts::PI);
                // Standing people keep out of the robot's lane.
                if (p[1] - robot[1]).abs() > 0.8 && self.free_inside(scene, robot, p) {
                    let g = self.next_group;
                    self.next_group += 1;
                    let heading = rotate([1.0, 0.0], yaw);
                    let n = NewPerson {
                        group: g,
                        pos: p,
                        heading,
                        standing: true,
                        speed: 0.0,
                        slot: [0.0, 0.0],
                        traits: None,
                    };
                    self.new_person(n, world);
                    break;
                }
            }
        }
    }

    fn density(&self, scene: &Scene) -> f64 {
        self.people.len() as f64 / (scene.length_m * scene.width_m)
    }

    fn draw_group(&mut self, scene: &Scene, room: usize) -> Pending {
        let size = self
            .rng
            .random_range(1..=(self.cfg.max_group_size as usize).min(room).max(1));
        let dir = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let speed = self.draw_speed();
        let half_width = formation(size, 0.0)
            .iter()
            .map(|s| s[1].abs())
            .fold(0.0, f64::max);
        let a = (scene.opening_m.min(scene.width_m) / 2.0 - 0.4 - half_width).max(0.0);
        let lane_in = if a > 0.0 {
            self.rng.random_range(-a..=a)
        } else {
            0.0
        };
        let lane_out = if a > 0.0 {
            self.rng.random_range(-a..=a)
        } else {
            0.0
        };
        let my = (scene.width_m / 2.0 - 1.0 - half_width).max(0.0);
        let mid_y = scene.width_m / 2.0
            + if my > 0.0 {
                self.rng.random_range(-my..=my)
            } else {
                0.0
            };
        let mid_x = scene.length_m / 2.0 + self.rng.random_range(-1.0..=1.0) * scene.length_m / 6.0;
        Pending {
            size,
            dir,
            speed,
            lane_in,
            lane_out,
            mid: [mid_x, mid_y],
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn add_group(
        &mut self,
        spec: Pending,
        slots: &[[f64; 2]],
        members: &[[f64; 2]],
        heading: [f64; 2],
        mut waypoints: Vec<[f64; 2]>,
        spawned: bool,
        world: &mut World,
    ) {
        let id = self.next_group;
        self.next_group += 1;
        let alone = slots.len() == 1;
        let traits: Vec<bh::Traits> = (0..slots.len())
            .map(|_| draw_traits(&self.cfg, &mut self.brng, alone))
            .collect();
        // A group with a child walks at the child's pace.
        let pace = if traits.iter().any(|t| t.child) {
            bh::CHILD_SPEED
        } else {
            1.0
        };
        for ((s, m), t) in slots.iter().zip(members).zip(traits) {
            let own = spec.speed * (1.0 + 0.03 * self.rng.sample::<f64, _>(StandardNormal));
            let n = NewPerson {
                group: id,
                pos: *m,
                heading,
                standing: false,
                speed: own * pace,
                slot: *s,
                traits: Some(t),
            };
            self.new_person(n, world);
        }
        // A stop on the way: after the middle waypoint of a group that came in, at a point
        // between its place and its exit for one placed at the start.
        let mut plan = draw_stop(&self.cfg, &mut self.brng, slots.len());
        let mut stop_wp = 1;
        if plan.is_some() && !spawned {
            let n = members.len().max(1) as f64;
            let c = scale(members.iter().fold([0.0, 0.0], |a, m| add(a, *m)), 1.0 / n);
            let (lo, hi) = (c[0] + spec.dir, waypoints[0][0] - spec.dir * STOP_END_CLEAR);
            if (hi - lo) * spec.dir > 0.5 {
                let u: f64 = self.brng.random_range(0.0..1.0);
                waypoints.insert(0, [lo + u * (hi - lo), c[1]]);
                stop_wp = 0;
            } else {
                plan = None;
            }
        }
        self.groups.push(Group {
            id,
            dir: spec.dir,
            waypoints,
            wp: 0,
            plan,
            stop_wp,
            stopped_s: None,
        });
    }

    /// Whether a body at `p` fits inside the hall, clear of clutter, the robot and people.
    fn free_inside(&self, scene: &Scene, robot: [f64; 2], p: [f64; 2]) -> bool {
        let r = BODY_RADIUS;
        if p[0] < r + 0.3
            || p[0] > scene.length_m - r - 0.3
            || p[1] < r + 0.3
            || p[1] > scene.width_m - r - 0.3
        {
            return false;
        }
        if norm(sub(p, robot)) < 1.2 {
            return false;
        }
        if scene
            .objects
            .iter()
            .any(|o| o.footprint.distance(p).0 < r + 0.2)
        {
            return false;
        }
        self.people
            .iter()
            .all(|q| norm(sub(q.pos, p)) > 2.0 * r + 0.15)
    }

    /// One step of the crowd before rapier's: leavers out, newcomers in, social forces into
    /// velocities, legs placed for the end of the step.
    /// `robot` is the robot's position and velocity.
    pub(crate) fn pre_step(
        &mut self,
        scene: &Scene,
        obstacles: &crate::spatial::Obstacles,
        robot: ([f64; 2], [f64; 2]),
        dt: f64,
        world: &mut World,
    ) {
        self.read_bodies(world);
        self.remove_leavers(scene, world);
        self.spawn(scene, robot.0, world);
        let (centroid, heading) = self.group_headings();
        self.update_stops(&centroid, &heading, robot.0, scene, dt);
        let carried = self.carried_obstacles();
        let surroundings = Surroundings {
            centroid: &centroid,
            heading: &heading,
            carried: &carried,
            obstacles,
            robot,
        };
        let mut new_vel = vec![[0.0; 2]; self.people.len()];
        for (i, p) in self.people.iter().enumerate() {
            if p.standing {
                continue;
            }
            new_vel[i] = self.velocity(i, p, &surroundings, dt);
        }
        self.apply_velocities(new_vel, dt, world);
    }

    /// Reads every body's position and velocity back from rapier (a non-finite state is
    /// ignored).
    fn read_bodies(&mut self, world: &World) {
        for p in &mut self.people {
            let (pos, vel) = world.body_state(&p.handles);
            if pos[0].is_finite() && pos[1].is_finite() {
                p.pos = pos;
                p.vel = vel;
            }
        }
    }

    /// Every group's centroid (of its walkers' positions and of their formation slots, and
    /// their count) and heading towards its waypoint; moves each group on to its next
    /// waypoint once it has passed the current one (and, on a floor plan, draws its next trip).
    fn group_headings(&mut self) -> (Vec<Centroid>, Vec<[f64; 2]>) {
        let mut centroid: Vec<Centroid> = vec![([0.0; 2], [0.0; 2], 0); self.groups.len()];
        for p in self.people.iter().filter(|p| !p.standing) {
            if let Some(g) = group_index(&self.groups, p.group) {
                centroid[g].0 = add(centroid[g].0, p.pos);
                centroid[g].1 = add(centroid[g].1, p.slot);
                centroid[g].2 += 1;
            }
        }
        let mut heading = vec![[1.0, 0.0]; self.groups.len()];
        for (g, group) in self.groups.iter_mut().enumerate() {
            let n = centroid[g].2.max(1) as f64;
            centroid[g].0 = scale(centroid[g].0, 1.0 / n);
            centroid[g].1 = scale(centroid[g].1, 1.0 / n);
            let c = centroid[g].0;
            while group.wp + 1 < group.waypoints.len()
                && ((group.dir != 0.0 && (c[0] - group.waypoints[group.wp][0]) * group.dir >= 0.0)
                    || norm(sub(c, group.waypoints[group.wp])) < WAYPOINT_RADIUS)
            {
                group.wp += 1;
            }
            if let Some(walk) = &self.walk {
                plan_goals::next_trip(group, c, walk, &mut self.rng);
            }
            let e = normalize(sub(group.waypoints[group.wp], c));
            heading[g] = if norm(e) > 0.0 { e } else { [group.dir, 0.0] };
        }
        (centroid, heading)
    }

    /// Trolleys and cases: obstacles to everybody but their own person (the person's index
    /// and the object's cross-section at the bottom of its height band).
    fn carried_obstacles(&self) -> Vec<(usize, Shape2)> {
        self.people
            .iter()
            .enumerate()
            .filter_map(|(j, q)| {
                q.carried.and_then(|c| {
                    let z = bh::carried_geometry(c).1[0];
                    carried_shape(c, q.pos, q.heading, z).map(|s| (j, s))
                })
            })
            .collect()
    }

    /// The new velocity of walker `i` (`p`, not standing): to its place when stopped on
    /// purpose; otherwise its velocity accelerated for `dt` by the social forces (goal,
    /// people, robot, obstacles, group), capped at 1.3 times its desired speed.
    fn velocity(&self, i: usize, p: &Person, s: &Surroundings, dt: f64) -> [f64; 2] {
        // Stopped on purpose: to one's place (in the ring), then still.
        if p.stop.is_some() {
            let d = sub(p.stop_place, p.pos);
            let dist = norm(d);
            return if dist < 0.03 {
                [0.0, 0.0]
            } else {
                scale(d, (dist / TO_PLACE_S).min(TO_PLACE_MPS) / dist)
            };
        }
        let g = group_index(&self.groups, p.group);
        let mut e = g.map_or([1.0, 0.0], |g| s.heading[g]);
        if p.detour_s > 0.0 {
            e = rotate(e, p.detour_side * DETOUR_ANGLE);
        }
        // Driving force towards the goal at the desired speed.
        let mut acc = scale(sub(scale(e, p.speed), p.vel), 1.0 / TAU_RELAX);
        acc = people_forces(&self.people, i, p, e, acc);
        acc = robot_avoidance(p, e, s.robot, acc);
        acc = obstacle_forces(i, p, e, s, acc);
        acc = group_pull(p, g, s, acc);
        let mut v = add(p.vel, scale(acc, dt));
        let vmax = 1.3 * p.speed;
        let s = norm(v);
        if s > vmax {
            v = scale(v, vmax / s);
        }
        v
    }

    /// Sets the walkers' new velocities in rapier and places their legs for the end of the
    /// step, at the body's predicted place (standing still on purpose, or walking).
    fn apply_velocities(&mut self, new_vel: Vec<[f64; 2]>, dt: f64, world: &mut World) {
        for (p, v) in self.people.iter_mut().zip(new_vel) {
            if p.standing {
                continue;
            }
            if p.stop.is_some() {
                world.set_body_velocity(&p.handles, v);
                let c = add(p.pos, scale(v, dt));
                p.stand(c, v, dt);
                p.place_legs(&self.heights);
                continue;
            }
            p.step_aside(dt);
            world.set_body_velocity(&p.handles, v);
            // Legs for the end of the step, at the body's predicted place.
            let c = add(p.pos, scale(v, dt));
            p.gait(c, v, dt);
            p.place_legs(&self.heights);
        }
    }

    /// Starts the stops of groups that passed their stop waypoint (when the place is clear
    /// of the robot's lane, the ends of the hall and the clutter), counts down those under
    /// way, turns pausing walkers to their new direction and lets everybody walk on at the
    /// end.
    fn update_stops(
        &mut self,
        centroid: &[Centroid],
        heading: &[[f64; 2]],
        robot: [f64; 2],
        scene: &Scene,
        dt: f64,
    ) {
        for g in 0..self.groups.len() {
            let group = &mut self.groups[g];
            let (id, c, n) = (group.id, centroid[g].0, centroid[g].2);
            let Some(plan) = group.plan.clone() else {
                continue;
            };
            let talking = plan.kind == Stop::Talking;
            if let Some(left) = group.stopped_s {
                let after = left - dt;
                if !talking && left > TURN_S && after <= TURN_S {
                    if plan.turn_back {
                        group.dir = -group.dir;
                        let exit = if group.dir > 0.0 { scene.length_m } else { 0.0 };
                        group.waypoints = vec![
                            [exit - group.dir * 1.5, c[1]],
                            [exit + group.dir * 3.0, c[1]],
                        ];
                        group.wp = 0;
                    }
                    let face = normalize(sub(group.waypoints[group.wp], c));
                    for p in self.people.iter_mut().filter(|p| p.group == id) {
                        p.face = face;
                    }
                }
                if after <= 0.0 {
                    group.stopped_s = None;
                    group.plan = None;
                    for p in self.people.iter_mut().filter(|p| p.group == id) {
                        p.stop = None;
                        p.still_s = 0.0;
                    }
                } else {
                    group.stopped_s = Some(after);
                }
                continue;
            }
            if group.wp <= group.stop_wp {
                continue;
            }
            let members: Vec<usize> = (0..self.people.len())
                .filter(|&i| self.people[i].group == id && !self.people[i].standing)
                .collect();
            let positions: Vec<[f64; 2]> = members.iter().map(|&i| self.people[i].pos).collect();
            let r = if talking { bh::ring_radius(n) } else { 0.0 };
            // People step aside out of the robot's lane to stop (up to 3 m).
            let clearance = r + BODY_RADIUS + STOP_LANE_CLEAR;
            let dy = c[1] - robot[1];
            let center = if dy.abs() > clearance {
                c
            } else {
                let side = if dy >= 0.0 { 1.0 } else { -1.0 };
                [c[0], robot[1] + side * (clearance + 0.1)]
            };
            let shift = norm(sub(center, c));
            let places = if talking {
                ring_places(center, &positions)
            } else {
                positions.iter().map(|q| add(*q, sub(center, c))).collect()
            };
            let clear = |q: [f64; 2]| {
                q[0] > STOP_END_CLEAR
                    && q[0] < scene.length_m - STOP_END_CLEAR
                    && q[1] > BODY_RADIUS + 0.3
                    && q[1] < scene.width_m - BODY_RADIUS - 0.3
                    && scene
                        .objects
                        .iter()
                        .all(|o| o.footprint.distance(q).0 > BODY_RADIUS + 0.1)
            };
            let ok = shift <= 3.0 && places.iter().all(|q| clear(*q));
            if !ok {
                group.plan = None;
                continue;
            }
            group.stopped_s = Some(plan.duration_s);
            for (&i, place) in members.iter().zip(places) {
                let look = if talking {
                    0.0
                } else {
                    let a: f64 = self.brng.random_range(0.4..1.2);
                    if self.brng.random_bool(0.5) { a } else { -a }
                };
                let p = &mut self.people[i];
                p.stop = Some(plan.kind);
                p.stop_place = place;
                p.stop_t = 0.0;
                p.face = if talking {
                    normalize(sub(center, place))
                } else {
                    rotate(heading[g], look)
                };
            }
        }
    }

    fn remove_leavers(&mut self, scene: &Scene, world: &mut World) {
        let groups = &self.groups;
        let mut keep = Vec::with_capacity(self.people.len());
        for p in self.people.drain(..) {
            let gone = !p.standing
                && groups.iter().find(|g| g.id == p.group).is_some_and(|g| {
                    let exit = if g.dir > 0.0 { scene.length_m } else { 0.0 };
                    (p.pos[0] - exit) * g.dir > EXIT_MARGIN
                });
            if gone {
                world.remove_person(&p.handles);
            } else {
                keep.push(p);
            }
        }
        self.people = keep;
        let people = &self.people;
        self.groups
            .retain(|g| people.iter().any(|p| p.group == g.id));
    }

    fn spawn(&mut self, scene: &Scene, robot: [f64; 2], world: &mut World) {
        let target = self.cfg.people as usize;
        let walkers = self.walkers();
        if walkers >= target || self.walk.is_some() {
            return;
        }
        let spec = match self.pending.take() {
            Some(s) if s.size <= target - walkers => s,
            _ => self.draw_group(scene, target - walkers),
        };
        let slots = formation(spec.size, self.density(scene));
        let entry = if spec.dir > 0.0 { 0.0 } else { scene.length_m };
        let exit = scene.length_m - entry;
        let y_in = scene.width_m / 2.0 + spec.lane_in;
        let y_out = scene.width_m / 2.0 + spec.lane_out;
        let anchor = [entry - spec.dir * 1.0, y_in];
        let angle = if spec.dir > 0.0 {
            0.0
        } else {
            std::f64::consts::PI
        };
        let members: Vec<[f64; 2]> = slots
            .iter()
            .map(|s| add(anchor, rotate(*s, angle)))
            .collect();
        let clear = members.iter().all(|m| {
            norm(sub(*m, robot)) > 1.2
                && self
                    .people
                    .iter()
                    .all(|q| norm(sub(q.pos, *m)) > 2.0 * BODY_RADIUS + 0.15)
        });
        if !clear {
            self.pending = Some(spec);
            return;
        }
        let waypoints = vec![
            [entry + spec.dir * 1.5, y_in],
            spec.mid,
            [exit - spec.dir * 1.5, y_out],
            [exit + spec.dir * 3.0, y_out],
        ];
        self.add_group(
            spec,
            &slots,
            &members,
            [angle.cos(), angle.sin()],
            waypoints,
            true,
            world,
        );
    }

    /// Ground truth of every person.
    pub(crate) fn truth(&self) -> Vec<PersonTruth> {
        let layers = self.heights.len();
        self.people
            .iter()
            .map(|p| PersonTruth {
                id: p.id,
                group: p.group,
                position: p.pos,
                velocity: p.vel,
                standing: p.standing,
                stop: p.stop,
                carried: p.carried.and_then(|kind| {
                    let z = bh::carried_geometry(kind).1[0];
                    carried_shape(kind, p.pos, p.heading, z).map(|shape| Carried { kind, shape })
                }),
                legs: p
                    .legs
                    .iter()
                    .enumerate()
                    .filter_map(|(i, l)| {
                        l.map(|(position, radius)| LegTruth {
                            leg: (i / layers) as u8,
                            laser: (i % layers) as u16,
                            position,
                            radius,
                        })
                    })
                    .collect(),
            })
            .collect()
    }
}

impl Person {
    /// Counts the time a walker has been still and starts stepping aside after [`STALL_S`].
    fn step_aside(&mut self, dt: f64) {
        self.detour_s = (self.detour_s - dt).max(0.0);
        if norm(self.vel) < STILL_MPS {
            self.still_s += dt;
        } else {
            self.still_s = 0.0;
        }
        if self.still_s >= STALL_S && self.detour_s <= 0.0 {
            self.detour_s = DETOUR_S;
            self.detour_side = -self.detour_side;
            self.still_s = 0.0;
        }
    }

    /// A step of a walker stopped on purpose, body at `c` moving at `v`: walking to its place
    /// (the gait), or standing there: turning towards `face` and shifting its weight from
    /// leg to leg (the unloaded foot eases forward a few centimetres and back).
    fn stand(&mut self, c: [f64; 2], v: [f64; 2], dt: f64) {
        self.stop_t += dt;
        self.still_s = 0.0;
        if norm(v) > 0.15 {
            self.gait(c, v, dt);
            return;
        }
        self.pos = c;
        let cur = self.heading[1].atan2(self.heading[0]);
        let want = self.face[1].atan2(self.face[0]);
        let turn = crate::geom::wrap_pi(want - cur).clamp(-TURN_RATE * dt, TURN_RATE * dt);
        if norm(self.face) > 0.0 {
            self.heading = [(cur + turn).cos(), (cur + turn).sin()];
        }
        let period = 2.0 + 0.37 * f64::from(self.id % 7);
        let (loaded_off, ahead) = weight_shift(self.stop_t, period, 0.06);
        let ease = (dt * 6.0).min(1.0);
        for leg in 0..2 {
            let forward = if leg == loaded_off { ahead } else { 0.0 };
            let target = add(self.neutral(leg), scale(self.heading, forward));
            self.feet[leg] = add(self.feet[leg], scale(sub(target, self.feet[leg]), ease));
        }
        self.lift = self.feet;
        self.phase = 0.0;
    }

    /// The point under leg `leg`'s hip.
    fn neutral(&self, leg: usize) -> [f64; 2] {
        let left = [-self.heading[1], self.heading[0]];
        let side = if leg == 0 { 0.5 } else { -0.5 };
        add(self.pos, scale(left, side * self.build.leg_spacing))
    }

    /// Advances the gait to the body at `c` moving at `v` after `dt`.
    fn gait(&mut self, c: [f64; 2], v: [f64; 2], dt: f64) {
        self.pos = c;
        let s = norm(v);
        if s > 0.1 {
            self.heading = scale(v, 1.0 / s);
        }
        let f = (0.87 + 0.74 * s) * self.build.freq_scale;
        let swing = 1 - self.stance;
        let idle = s < 0.1
            && norm(sub(self.feet[swing], self.neutral(swing))) < 0.03
            && norm(sub(self.feet[self.stance], self.neutral(self.stance))) < 0.1;
        if !idle {
            self.phase += f * dt;
        }
        if self.phase >= 1.0 {
            self.feet[swing] = self.landing(swing, v, f, 1.0);
            self.stance = swing;
            self.phase -= 1.0;
            self.phase = self.phase.min(0.99);
            self.lift[1 - self.stance] = self.feet[1 - self.stance];
        }
        let swing = 1 - self.stance;
        let land = self.landing(swing, v, f, self.phase);
        let k = (1.0 - (std::f64::consts::PI * self.phase).cos()) / 2.0;
        self.feet[swing] = add(self.lift[swing], scale(sub(land, self.lift[swing]), k));
        // A stance foot left far behind (the body was shoved) is put back under the hip.
        let st = self.stance;
        if norm(sub(self.feet[st], self.neutral(st))) > 0.9 {
            self.feet[st] = self.neutral(st);
        }
    }

    /// Where the swing leg will land: ahead of the hip by half a step when the step ends.
    fn landing(&self, leg: usize, v: [f64; 2], f: f64, phase: f64) -> [f64; 2] {
        let s = norm(v);
        let ahead = add(
            scale(v, (1.0 - phase) / f),
            scale(self.heading, s / f / 2.0),
        );
        add(self.neutral(leg), ahead)
    }

    /// Computes each leg's cross-section at each laser height.
    fn place_legs(&mut self, heights: &[f64]) {
        let layers = heights.len();
        for leg in 0..2 {
            let hip = self.neutral(leg);
            for (k, z) in heights.iter().enumerate() {
                let i = leg * layers + k;
                let Some(r) = self.build.leg_radius(*z) else {
                    self.legs[i] = None;
                    continue;
                };
                let hip_h = self.build.hip_height;
                let frac = (hip_h - z) / hip_h;
                let p = add(hip, scale(sub(self.feet[leg], hip), frac));
                self.legs[i] = Some((p, r));
            }
        }
        for (k, z) in heights.iter().enumerate() {
            self.blobs[k] = match (self.coat_hem, self.legs[k], self.legs[layers + k]) {
                (Some(hem), Some((a, ra)), Some((b, rb))) if *z >= hem => {
                    Some(coat_blob(a, b, ra.max(rb)))
                }
                _ => None,
            };
            self.carried_parts[k] = self
                .carried
                .and_then(|c| carried_shape(c, self.pos, self.heading, *z));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formation_splits_large_groups_and_bends_with_density() {
        assert_eq!(formation(1, 0.0), vec![[0.0, 0.0]]);
        let two = formation(2, 0.0);
        assert!((two[1][1] - two[0][1] - ABREAST).abs() < 1e-12);
        let six = formation(6, 0.0);
        assert_eq!(six.len(), 6);
        assert_eq!(
            six.iter().filter(|s| s[0] < -0.5).count(),
            3,
            "two rows of three"
        );
        let v = formation(3, 1.0);
        assert!(v[1][0] < v[0][0] - 0.3, "the middle walks behind in a V");
        let five = formation(5, 0.0);
        assert_eq!(five.iter().filter(|s| s[0] == 0.0).count(), 3);
    }

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    #[test]
    fn around_keeps_right_head_on_and_steers_past_the_near_side() {
        // Head-on at 0.6 m (half of AROUND_RANGE): into 1, near 0.5, to the right (-y).
        let r = around([1.0, 0.0], [0.0, 0.0], [-1.0, 0.0], 0.6);
        assert!(close(r, [0.0, -1.25]), "{r:?}");
        // Already stepping left: keeps going left.
        let r = around([1.0, 0.0], [0.0, 0.3], [-1.0, 0.0], 0.6);
        assert!(close(r, [0.0, 1.25]), "{r:?}");
        // Something ahead and to the right, touching: into 0.8, steer left and on.
        let r = around([1.0, 0.0], [0.0, 0.0], [-0.8, 0.6], 0.0);
        assert!(close(r, [2.5 * 0.8 * 0.6, 2.5 * 0.8 * 0.8]), "{r:?}");
        // Behind, or out of range: nothing.
        assert_eq!(around([1.0, 0.0], [0.0, 0.0], [1.0, 0.0], 0.2), [0.0, 0.0]);
        assert_eq!(around([1.0, 0.0], [0.0, 0.0], [-1.0, 0.0], 1.3), [0.0, 0.0]);
    }

    proptest::proptest! {
        /// Every member gets a place and places are at least a body width apart.
        #[test]
        fn formation_places_everyone_apart(size in 1usize..=12, density in 0.0f64..1.0) {
            let f = formation(size, density);
            proptest::prop_assert_eq!(f.len(), size);
            for (i, a) in f.iter().enumerate() {
                for b in &f[i + 1..] {
                    proptest::prop_assert!(norm(sub(*a, *b)) >= 2.0 * BODY_RADIUS + 0.15);
                }
            }
        }
    }
}
