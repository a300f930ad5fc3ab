//! The simulation loop: physics at `physics.rate_hz`, each laser sampled on its own schedule,
//! a [`Frame`] per sampling instant.

use qftr_core::scan::{LaserMount, LaserScan, Pose2};
use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::caster::{self, Beams, Target};
use crate::config::{LaserSpec, SimConfig};
use crate::crowd::Crowd;
use crate::error::SimError;
use crate::frame::{BeamLabel, Frame};
use crate::geom::Shape2;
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
    static_targets: Vec<Vec<Target>>,
    /// Per laser: beam directions in the laser's own frame.
    local_dirs: Vec<Vec<[f64; 2]>>,
    /// Obstacles people steer around: walls and clutter footprints (the robot is added per
    /// step).
    obstacles: Vec<Shape2>,
}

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
        let lasers = cfg.laser_specs();
        let heights: Vec<f64> = lasers.iter().map(|l| l.mount.height).collect();
        let start = Robot::start_pose(&cfg.phase, cfg.hall.length_m, cfg.hall.width_m);
        let mut hall_rng = stream(seed, STREAM_HALL);
        let generated = Scene::generate(&cfg.hall, start.y, &mut hall_rng);
        let scene = scene.unwrap_or(generated);
        let dt = 1.0 / cfg.physics.rate_hz;
        let mut world = World::new(dt, &scene, &heights, start);
        let robot = Robot::new(&cfg.phase, cfg.hall.length_m, cfg.hall.width_m);
        let odom = Odometry::new(&cfg.odometry, start, stream(seed, STREAM_ODOM));
        let mut crowd = Crowd::new(&cfg.crowd, &heights, stream(seed, STREAM_CROWD));
        crowd.populate(&scene, [start.x, start.y], &mut world);
        world.refresh();

        let static_targets = heights
            .iter()
            .map(|h| {
                let walls = scene.wall_shapes().map(|shape| Target {
                    shape,
                    label: BeamLabel::Wall,
                });
                let parts = scene.objects.iter().flat_map(|o| {
                    o.parts.iter().filter(|p| p.visible_at(*h)).map(|p| Target {
                        shape: p.shape,
                        label: BeamLabel::Static(o.id),
                    })
                });
                walls.chain(parts).collect()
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
        let obstacles = scene
            .wall_shapes()
            .chain(scene.objects.iter().map(|o| o.footprint))
            .collect();
        let total_steps = (cfg.duration_s() * cfg.physics.rate_hz).round() as u64;
        Ok(Simulation {
            cfg: cfg.clone(),
            next_due: vec![(0, 0); lasers.len()],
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

    /// The robot's true pose now.
    pub fn true_pose(&self) -> Pose2 {
        self.robot.pose
    }

    /// The robot's odometry pose now.
    pub fn odom_pose(&self) -> Pose2 {
        self.odom.pose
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
                        .ceil() as u64;
                    self.next_due[*k] = (j, at.max(self.step + 1));
                }
                return Some(self.frame(&due));
            }
            self.physics_step();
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
        self.obstacles.push(self.robot.keep_clear(t));
        let robot_vel = [
            (after.x - before.x) / self.dt,
            (after.y - before.y) / self.dt,
        ];
        let sync_legs = self.next_due.iter().any(|d| d.1 == self.step + 1);
        self.crowd.pre_step(
            sync_legs,
            &self.scene,
            &self.obstacles,
            ([after.x, after.y], robot_vel),
            self.dt,
            &mut self.world,
        );
        self.obstacles.pop();
        self.world.set_robot_next(after);
        self.world.step();
        self.odom.update(before, after);
        self.step += 1;
    }

    /// World pose of laser `k` now.
    fn laser_pose(&self, k: usize) -> Pose2 {
        self.robot.pose.compose(&self.lasers[k].mount.pose())
    }

    /// Casts laser `k` in the current state without noise.
    pub fn cast(&self, k: usize, caster: Caster) -> Vec<BeamHit> {
        let mut hits = Vec::new();
        if k >= self.lasers.len() {
            return hits;
        }
        let spec = &self.lasers[k];
        let pose = self.laser_pose(k);
        let dirs: Vec<[f64; 2]> = self.local_dirs[k]
            .iter()
            .map(|d| crate::geom::rotate(*d, pose.theta))
            .collect();
        match caster {
            Caster::Analytic => {
                let legs: Vec<Target> = self.leg_targets(k);
                let beams = Beams {
                    origin: [pose.x, pose.y],
                    first: pose.theta + spec.angle_min(),
                    increment: spec.increment,
                    dirs: &dirs,
                    max_range: spec.max_range,
                };
                caster::cast(
                    &beams,
                    self.static_targets[k].iter().chain(legs.iter()),
                    &mut hits,
                );
            }
            Caster::Rapier => {
                hits = dirs
                    .iter()
                    .map(|d| self.world.cast_ray(k, [pose.x, pose.y], *d, spec.max_range))
                    .collect();
            }
        }
        hits
    }

    fn leg_targets(&self, k: usize) -> Vec<Target> {
        let layers = self.lasers.len();
        let mut out = Vec::with_capacity(self.crowd.people.len() * 2);
        for p in &self.crowd.people {
            for leg in 0..2 {
                if let Some((center, radius)) = p.legs[leg * layers + k] {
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
            odom: self.odom.pose,
            true_pose: self.robot.pose,
            people: self.crowd.truth(),
        };
        self.frames += 1;
        frame
    }
}

#[cfg(test)]
mod tests;
