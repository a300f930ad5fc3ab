//! The robot: a kinematic body following the scenario's phases, and its odometry (the true
//! motion integrated with a per-run bias and per-step noise).

use qftr_core::scan::{Pose2, normalize_angle};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::config::{OdometryConfig, PhaseConfig, RobotMotion};
use crate::geom::Shape2;
use crate::world::ROBOT_HALF;

mod route;
pub(crate) use route::Route;

/// Turning rate of a back-and-forth robot at the end of its run, rad/s.
const TURN_RATE: f64 = 0.8;
/// A back-and-forth robot turns when the wall ahead is this close, metres.
const TURN_DISTANCE: f64 = 1.5;
/// A weaving robot's heading swings this far either side of the hall's axis, degrees.
const WEAVE_DEG: f64 = 6.0;
/// Period of the weave, seconds.
const WEAVE_PERIOD_S: f64 = 9.0;
/// A weaving robot steers back to the hall's centre line by this much heading per metre off
/// it, radians per metre.
const WEAVE_CENTRE_GAIN: f64 = 0.15;
/// Turning rate of a weaving robot before the walls, degrees per second.
const WEAVE_TURN_DPS: f64 = 30.0;
/// Free space a driving robot keeps ahead of its front, metres.
pub(crate) const SAFETY_GAP: f64 = 0.3;
/// A straight-driving robot stops this far from a wall, metres.
const STOP_DISTANCE: f64 = 1.0;

/// The robot's true motion.
pub(crate) struct Robot {
    pub(crate) pose: Pose2,
    phases: Vec<PhaseConfig>,
    length: f64,
    width: f64,
    /// Rotation left in a turn, radians.
    turning: f64,
    /// The route through a floor plan, if any (then the phases set only speed and time).
    pub(crate) route: Option<Route>,
}

impl Robot {
    /// The start pose: on the hall's centre line, placed so that the straight phases fit.
    pub(crate) fn start_pose(phases: &[PhaseConfig], length: f64, width: f64) -> Pose2 {
        let straight: f64 = phases
            .iter()
            .filter(|p| p.motion == RobotMotion::Straight)
            .map(|p| p.robot_speed_mps * p.duration_s)
            .sum();
        let lo = STOP_DISTANCE + ROBOT_HALF[0] + 0.5;
        let x = (length / 2.0 - straight / 2.0)
            .clamp(lo.min(length / 2.0), (length - lo).max(length / 2.0));
        Pose2::new(x, width / 2.0, 0.0)
    }

    pub(crate) fn new(phases: &[PhaseConfig], length: f64, width: f64) -> Self {
        Robot {
            pose: Self::start_pose(phases, length, width),
            phases: phases.to_vec(),
            length,
            width,
            turning: 0.0,
            route: None,
        }
    }

    fn phase_at(&self, t: f64) -> &PhaseConfig {
        let mut end = 0.0;
        for p in &self.phases {
            end += p.duration_s;
            if t < end {
                return p;
            }
        }
        &self.phases[self.phases.len() - 1]
    }

    fn inside(&self, x: f64, y: f64, margin: f64) -> bool {
        x >= margin
            && x <= self.length - margin
            && y >= margin.min(self.width / 2.0)
            && y <= self.width - margin.min(self.width / 2.0)
    }

    /// The footprint people keep clear of at time `t`: the robot's body and, while its phase
    /// drives it, the [`SAFETY_GAP`] ahead of it (people pass behind a moving base or beside
    /// it, not through the space it is about to take).
    pub(crate) fn keep_clear(&self, t: f64) -> Shape2 {
        let p = self.pose;
        let ahead = if self.phase_at(t).robot_speed_mps > 0.0 {
            SAFETY_GAP
        } else {
            0.0
        };
        let (s, c) = p.theta.sin_cos();
        Shape2::Box {
            center: [p.x + c * ahead / 2.0, p.y + s * ahead / 2.0],
            half: [ROBOT_HALF[0] + ahead / 2.0, ROBOT_HALF[1]],
            yaw: p.theta,
        }
    }

    /// Whether a body at `q` stands in the robot's way: within [`SAFETY_GAP`] ahead of its
    /// front (a real base stops for people in front of it).
    pub(crate) fn blocked_by(&self, q: [f64; 2], body_radius: f64) -> bool {
        let l = self.pose.inverse_transform_point(q);
        let reach = ROBOT_HALF[0] + SAFETY_GAP + body_radius;
        l[0] > 0.0 && l[0] < reach && l[1].abs() < ROBOT_HALF[1] + body_radius + 0.05
    }

    /// The pose after moving from time `t` for `dt`; a `blocked` robot does not drive forward
    /// (it may still turn).
    pub(crate) fn advance(&mut self, t: f64, dt: f64, blocked: bool) -> Pose2 {
        let phase = self.phase_at(t).clone();
        if let Some(route) = self.route.as_mut() {
            self.pose = route.advance(self.pose, phase.robot_speed_mps, dt, blocked);
            return self.pose;
        }
        let p = self.pose;
        let (s, c) = p.theta.sin_cos();
        let step = if blocked {
            0.0
        } else {
            phase.robot_speed_mps * dt
        };
        self.pose = match phase.motion {
            RobotMotion::Straight => {
                let (x, y) = (p.x + c * step, p.y + s * step);
                let (fx, fy) = (
                    x + c * (ROBOT_HALF[0] + STOP_DISTANCE),
                    y + s * (ROBOT_HALF[0] + STOP_DISTANCE),
                );
                if step > 0.0 && self.inside(fx, fy, 0.0) {
                    Pose2::new(x, y, p.theta)
                } else {
                    p
                }
            }
            RobotMotion::Weave => self.weave(t, dt, step),
            RobotMotion::BackAndForth => {
                if self.turning > 0.0 {
                    let d = (TURN_RATE * dt).min(self.turning);
                    self.turning -= d;
                    Pose2::new(p.x, p.y, normalize_angle(p.theta + d))
                } else if step <= 0.0 {
                    p
                } else {
                    let (ax, ay) = (
                        p.x + c * (ROBOT_HALF[0] + TURN_DISTANCE),
                        p.y + s * (ROBOT_HALF[0] + TURN_DISTANCE),
                    );
                    if self.inside(ax, ay, 0.0) {
                        Pose2::new(p.x + c * step, p.y + s * step, p.theta)
                    } else {
                        self.turning = std::f64::consts::PI;
                        p
                    }
                }
            }
        };
        self.pose
    }

    /// One step of [`RobotMotion::Weave`]: turn before the walls, else steer towards the
    /// weaving heading (the axis of travel, swinging by `WEAVE_DEG`, pulled to the centre line)
    /// at most at the turning rate.
    fn weave(&mut self, t: f64, dt: f64, step: f64) -> Pose2 {
        let p = self.pose;
        let rate = WEAVE_TURN_DPS.to_radians();
        if self.turning > 0.0 {
            let d = (rate * dt).min(self.turning);
            self.turning -= d;
            return Pose2::new(p.x, p.y, normalize_angle(p.theta + d));
        }
        if step <= 0.0 {
            return p;
        }
        let (s, c) = p.theta.sin_cos();
        let ahead = [
            p.x + c * (ROBOT_HALF[0] + TURN_DISTANCE),
            p.y + s * (ROBOT_HALF[0] + TURN_DISTANCE),
        ];
        if !self.inside(ahead[0], ahead[1], 0.0) {
            self.turning = std::f64::consts::PI;
            return p;
        }
        // The axis of travel: along +x or -x, whichever the robot faces.
        let (axis, sign) = if c >= 0.0 {
            (0.0, 1.0)
        } else {
            (std::f64::consts::PI, -1.0)
        };
        let off = p.y - self.width / 2.0;
        let swing = WEAVE_DEG.to_radians() * (std::f64::consts::TAU * t / WEAVE_PERIOD_S).sin();
        let target = axis + swing - sign * (WEAVE_CENTRE_GAIN * off).clamp(-0.5, 0.5);
        let turn = normalize_angle(target - p.theta).clamp(-rate * dt, rate * dt);
        let theta = normalize_angle(p.theta + turn);
        let (s, c) = theta.sin_cos();
        Pose2::new(p.x + c * step, p.y + s * step, theta)
    }
}

/// Odometry: the robot's belief about its pose.
pub(crate) struct Odometry {
    pub(crate) pose: Pose2,
    drift: bool,
    /// Per-run biases: distance scale, heading scale, heading per metre.
    bias: [f64; 3],
    noise_distance: f64,
    noise_heading: f64,
    rng: ChaCha8Rng,
}

impl Odometry {
    pub(crate) fn new(cfg: &OdometryConfig, start: Pose2, mut rng: ChaCha8Rng) -> Self {
        let mut draw = |max: f64| {
            if max > 0.0 {
                rng.random_range(-max..=max)
            } else {
                0.0
            }
        };
        let bias = [
            draw(cfg.bias_distance),
            draw(cfg.bias_heading),
            draw(cfg.bias_heading_per_m),
        ];
        Odometry {
            pose: start,
            drift: cfg.drift,
            bias,
            noise_distance: cfg.noise_distance,
            noise_heading: cfg.noise_heading,
            rng,
        }
    }

    /// Integrates the true motion from `before` to `after`.
    pub(crate) fn update(&mut self, before: Pose2, after: Pose2) {
        let z1: f64 = self.rng.sample(StandardNormal);
        let z2: f64 = self.rng.sample(StandardNormal);
        if !self.drift {
            self.pose = after;
            return;
        }
        let delta = before.inverse().compose(&after);
        let d = (delta.x * delta.x + delta.y * delta.y).sqrt();
        let k = 1.0 + self.bias[0] + self.noise_distance * z1;
        let rot = delta.theta;
        let dtheta = rot * (1.0 + self.bias[1])
            + self.bias[2] * d
            + self.noise_heading * (rot.abs() + 0.1 * d) * z2;
        self.pose = self
            .pose
            .compose(&Pose2::new(delta.x * k, delta.y * k, dtheta));
    }

    /// The per-run biases drawn: distance fraction, heading fraction, heading per metre.
    pub(crate) fn bias(&self) -> [f64; 3] {
        self.bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A weaving chair drives a 40 m x 5 m hall for 120 s: it stays inside, covers nearly its
    /// whole distance, and turns as the shared recording's chair does (median turn rate a few
    /// degrees per second, not the straight driver's zero; some fast turns at the ends).
    #[test]
    fn a_weaving_robot_turns_gently_stays_inside_and_keeps_going() {
        let phase = PhaseConfig {
            duration_s: 120.0,
            robot_speed_mps: 0.9,
            motion: RobotMotion::Weave,
        };
        let (length, width) = (40.0, 5.0);
        let mut robot = Robot::new(std::slice::from_ref(&phase), length, width);
        let dt = 0.05;
        let mut rates = Vec::new();
        let mut travelled = 0.0;
        let mut t = 0.0;
        while t < phase.duration_s {
            let before = robot.pose;
            let after = robot.advance(t, dt, false);
            travelled += (after.x - before.x).hypot(after.y - before.y);
            rates.push(
                normalize_angle(after.theta - before.theta)
                    .abs()
                    .to_degrees()
                    / dt,
            );
            let (s, c) = after.theta.sin_cos();
            for (fx, fy) in [(ROBOT_HALF[0], 0.0), (-ROBOT_HALF[0], 0.0)] {
                let p = [after.x + c * fx - s * fy, after.y + s * fx + c * fy];
                assert!(
                    (0.0..=length).contains(&p[0]) && (0.0..=width).contains(&p[1]),
                    "left the hall at t = {t:.2}: {p:?}"
                );
            }
            t += dt;
        }
        rates.sort_by(f64::total_cmp);
        let median = rates[rates.len() / 2];
        let p95 = rates[rates.len() * 95 / 100];
        assert!(
            (1.0..=6.0).contains(&median),
            "median turn rate {median:.2} deg/s"
        );
        assert!(p95 >= 15.0, "95th percentile turn rate {p95:.2} deg/s");
        assert!(
            rates.iter().all(|r| *r <= WEAVE_TURN_DPS + 1e-6),
            "turned faster than {WEAVE_TURN_DPS} deg/s"
        );
        // Turning in place at the ends takes 6 s per end (180 deg at 30 deg/s).
        assert!(
            travelled >= 0.75 * 0.9 * 120.0,
            "travelled {travelled:.1} m"
        );
    }
}
