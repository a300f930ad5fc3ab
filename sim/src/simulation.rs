//! The simulation loop: physics at `physics.rate_hz`, each laser sampled on its own schedule,
//! a [`Frame`] per sampling instant.

use qftr_core::scan::{LaserMount, LaserScan, Pose2, normalize_angle};
use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::artefacts::{self as art, BeamDraws};
use crate::caster::{self, Beams, Target};
use crate::config::{LaserSpec, SimConfig};
use crate::crowd::Crowd;
use crate::error::SimError;
use crate::frame::{BeamLabel, Frame};
use crate::geom::Shape2;
use crate::material;
use crate::odometry_errors::OdometryErrors;
use crate::raster_caster::RasterCaster;
use crate::robot::{Odometry, Robot};
use crate::scene::Scene;
use crate::world::{BODY_RADIUS, World};

/// Which ray caster computes a scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Caster {
    /// The hall-specialised analytic caster (the default: what frames use).
    Analytic,
    /// rapier's query pipeline (`cast_ray` with the laser's layer filter, robot excluded).
    Rapier,
}

/// One noise-free beam result: distance and what was hit, `None` for no hit within range.
pub type BeamHit = Option<(f64, BeamLabel)>;

// Independent random streams derived from the run's seed.
const STREAM_HALL: u64 = 1;
const STREAM_CROWD: u64 = 2;
const STREAM_NOISE: u64 = 3;
const STREAM_ODOM: u64 = 4;
// Streams of the artefacts (new streams: the ones above draw what they drew without them).
const STREAM_ARTEFACTS: u64 = 5;
const STREAM_ODOM_ERRORS: u64 = 6;
const STREAM_ARTEFACT_SETUP: u64 = 7;
// The floor plan: a generated building's layout, the goal places of its walkers.
const STREAM_PLAN: u64 = 8;
// `[building] kind = "mix"`: the world drawn for the seed.
const STREAM_MIX: u64 = 9;

fn stream(seed: u64, k: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    rng
}

/// A running world: build it from a configuration and a seed, then pull [`Frame`]s.
pub struct Simulation {
    cfg: SimConfig,
    lasers: Vec<LaserSpec>,
    scene: Scene,
    world: World,
    crowd: Crowd,
    robot: Robot,
    odom: Odometry,
    noise: ChaCha8Rng,
    dt: f64,
    step: u64,
    total_steps: u64,
    /// Per laser: index of its next sample and the physics step it is due at.
    next_due: Vec<(u64, u64)>,
    frames: usize,
    /// Per laser layer: the walls and the clutter parts its plane cuts.
    static_targets: Vec<caster::StaticTargets>,
    /// A map's occupied cells, on which beams are cast instead of its wall boxes' faces.
    map_caster: Option<RasterCaster>,
    /// Per laser: beam directions in the laser's own frame.
    local_dirs: Vec<Vec<[f64; 2]>>,
    /// Obstacles people steer around: walls and clutter footprints (the robot is added per
    /// step).
    obstacles: crate::spatial::Obstacles,
    /// Per-beam draws of the artefacts.
    art_rng: ChaCha8Rng,
    /// The run's key for the hashed patch states (and the materials, see `material_key`).
    art_key: u64,
    /// The key of the surfaces' materials: `art_key`, or the place's with `hall.layout_seed`.
    material_key: u64,
    /// Per laser: its schedule's delay, physics steps (unsynchronised lasers).
    laser_offset: Vec<u64>,
    /// Per laser: time and world pose at its last scan (its velocity for the sweep).
    last_laser_pose: Vec<Option<(f64, Pose2)>>,
    /// Calibration errors, slip and lag on top of the drifting odometry.
    odom_err: OdometryErrors,
}

/// How far from a person's body its legs, coat and what it pushes or pulls reach, metres
/// (a trolley's far end is about 1.2 m off).
const PERSON_REACH: f64 = 2.5;

impl Simulation {
    /// Builds the world of `cfg` with everything random drawn from `seed`.
    pub fn new(cfg: &SimConfig, seed: u64) -> Result<Self, SimError> {
        Self::with_scene(cfg, seed, None)
    }

    /// [`Simulation::new`] with the generated scene replaced by `scene` (tests).
    pub(crate) fn with_scene(
        cfg: &SimConfig,
        seed: u64,
        scene: Option<Scene>,
    ) -> Result<Self, SimError> {
        cfg.check()?;
        let drawn;
        let cfg = if cfg.building.kind == crate::config::BuildingKind::Mix {
            drawn = crate::mix::draw(cfg, &mut stream(seed, STREAM_MIX));
            drawn.check()?;
            &drawn
        } else {
            cfg
        };
        let lasers = cfg.laser_specs();
        let heights: Vec<f64> = lasers.iter().map(|l| l.mount.height).collect();
        // The place's own draws: from `hall.layout_seed` when set, else from the run's seed.
        let place = cfg.hall.layout_seed.unwrap_or(seed);
        let mut plan_rng = stream(place, STREAM_PLAN);
        // Generated buildings draw from the plan's stream; maps and hand walls draw nothing.
        let generated = (cfg.building.kind != crate::config::BuildingKind::None)
            .then(|| crate::building::generate(cfg.building.kind, &cfg.hall, &mut plan_rng));
        let plan = crate::plan::PlanGeometry::of(cfg, generated)?;
        let start = match &plan {
            Some(p) => p.start(),
            None => Robot::start_pose(&cfg.phase, cfg.hall.length_m, cfg.hall.width_m),
        };
        let generated = match &plan {
            Some(p) => p.scene(cfg.hall.opening_m),
            None => crate::hall::generate(&cfg.hall, start.y, &mut stream(place, STREAM_HALL)),
        };
        // A map's cells take its walls' beams (unless a test replaced the scene).
        let (map_caster, map_faces) = match (&scene, &plan) {
            (None, Some(p)) => match p.map.as_ref().and_then(RasterCaster::new) {
                Some(c) => (
                    Some(c),
                    p.walls[..p.map_walls]
                        .iter()
                        .map(|w| crate::plan::box_faces(w).len())
                        .sum(),
                ),
                None => (None, 0),
            },
            _ => (None, 0),
        };
        let scene = scene.unwrap_or(generated);
        let dt = 1.0 / cfg.physics.rate_hz;
        let mut world = World::new(dt, &scene, &heights, start, map_faces);
        let mut robot = Robot::new(&cfg.phase, cfg.hall.length_m, cfg.hall.width_m);
        let odom = Odometry::new(&cfg.odometry, start, stream(seed, STREAM_ODOM));
        let mut crowd = Crowd::new(&cfg.crowd, &heights, stream(seed, STREAM_CROWD));
        // A map's walls and unknown cells are, to walkers, its nearest blocked cell.
        let map = plan
            .as_ref()
            .and_then(|p| p.map.as_ref())
            .filter(|_| map_faces > 0);
        let obstacles = crate::spatial::Obstacles::with_map(
            scene
                .wall_shapes()
                .skip(map_faces)
                .chain(scene.objects.iter().map(|o| o.footprint))
                .chain(
                    plan.iter()
                        .filter(|_| map.is_none())
                        .flat_map(|p| p.no_walk.iter().copied()),
                )
                .collect(),
            crate::crowd::OBSTACLE_RANGE,
            map,
        );
        if let Some(p) = &plan {
            robot.pose = start;
            robot.route = Some(crate::robot::Route::new(p.route.clone(), &cfg.route));
            let walk = crate::plan::walk_of(p, cfg, &obstacles, start, &mut plan_rng)?;
            crowd.set_walk(std::sync::Arc::new(walk));
        }
        crowd.populate(&scene, [start.x, start.y], &mut world);
        world.refresh();

        let static_targets: Vec<caster::StaticTargets> = heights
            .iter()
            .map(|h| {
                let walls = scene.wall_shapes().skip(map_faces).map(|shape| Target {
                    shape,
                    label: BeamLabel::Wall,
                });
                let parts = scene.objects.iter().flat_map(|o| {
                    o.parts.iter().filter(|p| p.visible_at(*h)).map(|p| Target {
                        shape: p.shape,
                        label: BeamLabel::Static(o.id),
                    })
                });
                caster::StaticTargets::new(walls.chain(parts).collect())
            })
            .collect();
        let local_dirs = lasers
            .iter()
            .map(|l| {
                (0..l.beams)
                    .map(|i| {
                        let a = l.angle_min() + i as f64 * l.increment;
                        [a.cos(), a.sin()]
                    })
                    .collect()
            })
            .collect();
        let total_steps = (cfg.duration_s() * cfg.physics.rate_hz).round() as u64;
        let mut setup = stream(seed, STREAM_ARTEFACT_SETUP);
        let art_key: u64 = setup.random();
        // Which surfaces are dark belongs to the place (the key hashes each surface); when
        // and where patches drop out belongs to the run.
        let material_key = if place == seed {
            art_key
        } else {
            stream(place, STREAM_ARTEFACT_SETUP).random()
        };
        let laser_offset: Vec<u64> = lasers
            .iter()
            .map(|l| {
                let u: f64 = setup.random();
                if cfg.artefacts.on() && cfg.artefacts.unsynchronised {
                    (u * cfg.physics.rate_hz / l.rate_hz).floor() as u64
                } else {
                    0
                }
            })
            .collect();
        let lag = if cfg.artefacts.on() {
            cfg.artefacts.odometry_lag_s
        } else {
            0.0
        };
        let odom_err =
            OdometryErrors::new(&cfg.odometry, lag, start, stream(seed, STREAM_ODOM_ERRORS));
        Ok(Simulation {
            cfg: cfg.clone(),
            next_due: laser_offset.iter().map(|o| (0, *o)).collect(),
            last_laser_pose: vec![None; lasers.len()],
            laser_offset,
            art_rng: stream(seed, STREAM_ARTEFACTS),
            art_key,
            material_key,
            odom_err,
            lasers,
            scene,
            world,
            crowd,
            robot,
            odom,
            noise: stream(seed, STREAM_NOISE),
            dt,
            step: 0,
            total_steps,
            frames: 0,
            static_targets,
            map_caster,
            local_dirs,
            obstacles,
        })
    }

    /// The rig: one mounting per `cfg.rig` entry, same order.
    pub fn rig(&self) -> Vec<LaserMount> {
        self.lasers.iter().map(|l| l.mount).collect()
    }

    /// The rig's lasers with their settings resolved.
    pub fn lasers(&self) -> &[LaserSpec] {
        &self.lasers
    }

    /// Total simulated time, seconds (the sum of the phases).
    pub fn duration_s(&self) -> f64 {
        self.cfg.duration_s()
    }

    /// Simulated time now, seconds.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// The static geometry: walls, clutter, hall size.
    pub fn scene(&self) -> Scene {
        self.scene.clone()
    }

    /// The configuration this run simulates: the one it was built from, or with
    /// `[building] kind = "mix"` the world drawn for its seed.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The robot's route through a floor plan, `[x, y]` (empty in a hall), and how many
    /// waypoints it has reached so far (the start counts as one).
    pub fn route(&self) -> (Vec<[f64; 2]>, usize) {
        self.robot
            .route
            .as_ref()
            .map_or((Vec::new(), 0), |r| (r.points(), r.reached.len()))
    }

    /// The robot's true pose now.
    pub fn true_pose(&self) -> Pose2 {
        self.robot.pose
    }

    /// The robot's odometry pose now (as a scan taken now would report it: with the
    /// odometry errors and lag of the scenario).
    pub fn odom_pose(&self) -> Pose2 {
        if self.odom_err.any() {
            self.odom_err.reported(self.time())
        } else {
            self.odom.pose
        }
    }

    /// The odometry's per-run biases drawn from the seed: distance fraction, heading
    /// fraction, heading radians per metre (each within the configured bound).
    pub fn odometry_bias(&self) -> [f64; 3] {
        self.odom.bias()
    }

    /// Ground truth of every person now.
    pub fn people(&self) -> Vec<crate::frame::PersonTruth> {
        self.crowd.truth()
    }

    /// Advances the physics to the next laser sample and returns its frame; `None` after the
    /// last phase.
    pub fn next_frame(&mut self) -> Option<Frame> {
        loop {
            if self.step >= self.total_steps {
                return None;
            }
            let due: Vec<usize> = (0..self.lasers.len())
                .filter(|k| self.next_due[*k].1 == self.step)
                .collect();
            if !due.is_empty() {
                for k in &due {
                    let (j, _) = self.next_due[*k];
                    let j = j + 1;
                    let at = (j as f64 * self.cfg.physics.rate_hz / self.lasers[*k].rate_hz - 1e-9)
                        .ceil() as u64
                        + self.laser_offset[*k];
                    self.next_due[*k] = (j, at.max(self.step + 1));
                }
                return Some(self.frame(&due));
            }
            let (odom_before, true_before) = (self.odom.pose, self.robot.pose);
            self.physics_step();
            if self.odom_err.any() {
                self.odom_err.update(
                    self.time(),
                    self.dt,
                    (odom_before, self.odom.pose),
                    (true_before, self.robot.pose),
                );
            }
        }
    }

    /// One physics step: crowd forces, robot motion, rapier, odometry.
    fn physics_step(&mut self) {
        let t = self.time();
        let before = self.robot.pose;
        let blocked = self
            .crowd
            .people
            .iter()
            .any(|p| self.robot.blocked_by(p.pos, BODY_RADIUS));
        let after = self.robot.advance(t, self.dt, blocked);
        self.obstacles.extra.push(self.robot.keep_clear(t));
        let robot_vel = [
            (after.x - before.x) / self.dt,
            (after.y - before.y) / self.dt,
        ];
        self.crowd.pre_step(
            &self.scene,
            &self.obstacles,
            ([after.x, after.y], robot_vel),
            self.dt,
            &mut self.world,
        );
        self.obstacles.extra.pop();
        self.world.set_robot_next(after);
        self.world.step();
        self.odom.update(before, after);
        self.step += 1;
    }

    /// World pose of laser `k` now.
    fn laser_pose(&self, k: usize) -> Pose2 {
        self.robot.pose.compose(&self.lasers[k].mount.pose())
    }

    /// Laser `k`'s beam directions in the world with the laser turned to `theta` (one
    /// `sin_cos` for the scan).
    fn beam_dirs(&self, k: usize, theta: f64) -> Vec<[f64; 2]> {
        let turn = theta.sin_cos();
        self.local_dirs[k]
            .iter()
            .map(|d| crate::geom::rotate_by(*d, turn))
            .collect()
    }

    /// Casts laser `k` in the current state without noise.
    pub fn cast(&self, k: usize, caster: Caster) -> Vec<BeamHit> {
        let mut hits = Vec::new();
        if k >= self.lasers.len() {
            return hits;
        }
        let spec = &self.lasers[k];
        let pose = self.laser_pose(k);
        let dirs = self.beam_dirs(k, pose.theta);
        match caster {
            Caster::Analytic => {
                let divergence = if self.cfg.artefacts.on() {
                    self.cfg.artefacts.beam_divergence_deg.to_radians()
                } else {
                    0.0
                };
                let legs: Vec<Target> = self.leg_targets(k, [pose.x, pose.y], divergence);
                let beams = Beams {
                    origin: [pose.x, pose.y],
                    first: pose.theta + spec.angle_min(),
                    increment: spec.increment,
                    dirs: &dirs,
                    max_range: spec.max_range,
                };
                let mut near = Vec::new();
                if let Some(m) = &self.map_caster {
                    hits.clear();
                    hits.extend(dirs.iter().map(|d| {
                        m.ray([pose.x, pose.y], *d, spec.max_range)
                            .map(|t| (t, BeamLabel::Wall))
                    }));
                }
                caster::cast_onto(
                    &beams,
                    self.static_targets[k]
                        .near([pose.x, pose.y], spec.max_range, &mut near)
                        .chain(legs.iter()),
                    &mut hits,
                );
            }
            Caster::Rapier => {
                let legs = self.leg_targets(k, [pose.x, pose.y], 0.0);
                hits = self
                    .world
                    .cast_rays(k, [pose.x, pose.y], &dirs, spec.max_range, &legs);
            }
        }
        hits
    }

    /// The legs laser `k` sees; with a beam `divergence` (radians) > 0 each grows by the
    /// beam's half-footprint at its distance from `origin`.
    ///
    /// People farther than the laser's range (and [`PERSON_REACH`]) are left out: a beam
    /// cannot reach them, and a crowd spread over a building costs only where the beams pass.
    fn leg_targets(&self, k: usize, origin: [f64; 2], divergence: f64) -> Vec<Target> {
        let layers = self.lasers.len();
        let reach = self.lasers[k].max_range + PERSON_REACH;
        let mut out = Vec::with_capacity(self.crowd.people.len() * 2);
        for p in &self.crowd.people {
            if crate::geom::norm(crate::geom::sub(p.pos, origin)) > reach {
                continue;
            }
            // A long coat or skirt: the lasers see one blob instead of the legs; a trolley
            // or case: the person's third "leg" (see `crate::behaviour`).
            let blob = p.blobs[k].map(|s| (0, s));
            let carried = p.carried_parts[k].map(|s| (2, s));
            for (leg, shape) in blob.into_iter().chain(carried) {
                out.push(Target {
                    shape,
                    label: BeamLabel::Leg { person: p.id, leg },
                });
            }
            for leg in 0..2 {
                if p.blobs[k].is_some() {
                    break;
                }
                if let Some((center, radius)) = p.legs[leg * layers + k] {
                    let radius = if divergence > 0.0 {
                        let d = crate::geom::norm(crate::geom::sub(center, origin));
                        art::widened_radius(radius, d, divergence)
                    } else {
                        radius
                    };
                    out.push(Target {
                        shape: Shape2::Circle { center, radius },
                        label: BeamLabel::Leg {
                            person: p.id,
                            leg: leg as u8,
                        },
                    });
                }
            }
        }
        out
    }

    fn frame(&mut self, due: &[usize]) -> Frame {
        let time = self.time();
        let mut scans = Vec::with_capacity(due.len());
        let mut labels = Vec::with_capacity(due.len());
        for &k in due {
            if self.cfg.artefacts.on() {
                let (mut ranges, beam_labels) = self.physical_scan(k, time);
                let spec = &self.lasers[k];
                no_echo_reading(spec, &mut ranges);
                scans.push(LaserScan {
                    laser: k,
                    timestamp: time,
                    angle_min: spec.angle_min(),
                    angle_increment: spec.increment,
                    range_min: spec.min_range as f32,
                    range_max: spec.max_range as f32,
                    ranges,
                });
                labels.push(beam_labels);
                continue;
            }
            let hits = self.cast(k, Caster::Analytic);
            let spec = &self.lasers[k];
            let (min, max) = (spec.min_range, spec.max_range);
            let mut ranges = Vec::with_capacity(hits.len());
            let mut beam_labels = Vec::with_capacity(hits.len());
            for h in hits {
                // One draw per beam whatever it hit, so streams stay aligned.
                let z: f64 = self.noise.sample(StandardNormal);
                match h {
                    Some((d, label)) if d < max => {
                        let r = (d + spec.noise_sd * z).clamp(min, max);
                        ranges.push(r as f32);
                        beam_labels.push(if r >= max { BeamLabel::Nothing } else { label });
                    }
                    _ => {
                        ranges.push(max as f32);
                        beam_labels.push(BeamLabel::Nothing);
                    }
                }
            }
            no_echo_reading(spec, &mut ranges);
            let scan = LaserScan {
                laser: k,
                timestamp: time,
                angle_min: spec.angle_min(),
                angle_increment: spec.increment,
                range_min: min as f32,
                range_max: max as f32,
                ranges,
            };
            scans.push(scan);
            labels.push(beam_labels);
        }
        let frame = Frame {
            index: self.frames,
            time,
            scans,
            labels,
            odom: self.odom_pose(),
            true_pose: self.robot.pose,
            people: self.crowd.truth(),
        };
        self.frames += 1;
        frame
    }

    /// One scan of laser `k` at `time` with every artefact of `[artefacts]`
    /// (see [`crate::artefacts`]): ranges and per-beam labels (an invalid reading or a
    /// no-return is labelled [`BeamLabel::Nothing`]).
    fn physical_scan(&mut self, k: usize, time: f64) -> (Vec<f32>, Vec<BeamLabel>) {
        let hits = self.cast(k, Caster::Analytic);
        let pose = self.laser_pose(k);
        let a = &self.cfg.artefacts;
        let spec = &self.lasers[k];
        let (min, max) = (spec.min_range, spec.max_range);
        let n = hits.len();
        // The laser's velocity since its last scan: the sweep's motion distortion.
        let (v, w) = match self.last_laser_pose[k] {
            Some((t0, p0)) if time > t0 => {
                let dt = time - t0;
                (
                    [(pose.x - p0.x) / dt, (pose.y - p0.y) / dt],
                    normalize_angle(pose.theta - p0.theta) / dt,
                )
            }
            _ => ([0.0, 0.0], 0.0),
        };
        self.last_laser_pose[k] = Some((time, pose));
        let dirs = self.beam_dirs(k, pose.theta);
        let points: Vec<Option<([f64; 2], BeamLabel)>> = hits
            .iter()
            .zip(&dirs)
            .map(|(h, d)| h.map(|(r, l)| ([pose.x + r * d[0], pose.y + r * d[1]], l)))
            .collect();
        let rho = a.dropout_correlation.sqrt();
        let rest = (1.0 - a.dropout_correlation).sqrt();
        let mut ranges = Vec::with_capacity(n);
        let mut labels = Vec::with_capacity(n);
        let mut draws = Vec::with_capacity(n);
        // Neighbouring beams mostly hit the same patch: its state (a pure function of the
        // patch and the scan's time) is computed once for a run of them.
        let mut last_patch: Option<((i64, i64), f64)> = None;
        for i in 0..n {
            // One noise draw per beam whatever happens, so the noise stream stays aligned.
            let z: f64 = self.noise.sample(StandardNormal);
            let dr = BeamDraws::draw(&mut self.art_rng);
            draws.push(dr);
            let bearing = spec.angle_min() + i as f64 * spec.increment;
            if art::blocked(bearing, spec.blocked) || dr.invalid < a.invalid_prob {
                ranges.push(0.0);
                labels.push(BeamLabel::Nothing);
                continue;
            }
            // Beam i was taken tau before the scan's time: the laser then pointed w * tau
            // less far round and stood v * tau behind.
            let tau = if n > 1 {
                a.sweep_s * (1.0 - i as f64 / (n - 1) as f64)
            } else {
                0.0
            };
            let j = (i as f64 - w * tau / spec.increment)
                .round()
                .clamp(0.0, (n - 1) as f64) as usize;
            let reading = match (hits[j], points[j]) {
                (Some((d, label)), Some((p, _))) if d < max => {
                    let d = d + tau * (v[0] * dirs[j][0] + v[1] * dirs[j][1]);
                    let mat = a
                        .material(self.material_key, label, p)
                        .unwrap_or(material::Material::Matte);
                    let cos = art::incidence_cos(&points, j, dirs[j]);
                    let reach = material::effective_reach(mat, a.reach_scale, cos);
                    let cell = a.patch_of(label, p);
                    let state = match last_patch {
                        Some((c, st)) if c == cell => st,
                        _ => {
                            let st = a.cell_state(self.art_key, cell, time);
                            last_patch = Some((cell, st));
                            st
                        }
                    };
                    let g = rho * state + rest * dr.g;
                    if material::no_return(d, reach, a.dropout_spread, g) {
                        None
                    } else {
                        let r = d + art::noise_sd(spec.noise_sd, a.range_noise_per_m, d) * z;
                        if r < min {
                            Some((0.0, BeamLabel::Nothing))
                        } else if r >= max {
                            None
                        } else {
                            Some((r, label))
                        }
                    }
                }
                _ => None,
            };
            let (r, l) = reading.unwrap_or((max, BeamLabel::Nothing));
            ranges.push(r);
            labels.push(l);
        }
        // Mixed pixels: at a depth edge the far beam may report a range in between.
        let valid = |r: f64| r >= min && r < max;
        let before = ranges.clone();
        for i in 0..n.saturating_sub(1) {
            let (r0, r1) = (before[i], before[i + 1]);
            if valid(r0)
                && valid(r1)
                && (r0 - r1).abs() > a.mixed_min_jump_m
                && draws[i].mixed < a.mixed_pixel_prob
            {
                let (far, near) = if r0 > r1 { (i, r1) } else { (i + 1, r0) };
                ranges[far] = art::mixed_range(near, before[far], draws[i].mix_at);
            }
        }
        (ranges.into_iter().map(|r| r as f32).collect(), labels)
    }
}

/// What `spec`'s scanner reports for a beam without an echo: its maximum range (as cast), or an
/// error value (0) when it is a scanner that reports them so
/// ([`crate::config::RigLaserConfig::no_echo_error_value`]). No random draw.
fn no_echo_reading(spec: &LaserSpec, ranges: &mut [f32]) {
    if spec.no_echo_error_value {
        let max = spec.max_range as f32;
        for r in ranges.iter_mut().filter(|r| **r >= max) {
            *r = 0.0;
        }
    }
}

#[cfg(test)]
mod artefact_tests;
#[cfg(test)]
mod tests;
