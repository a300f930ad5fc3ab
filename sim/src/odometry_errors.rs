//! Odometry errors on top of the drifting odometry of `robot.rs`: wheel-radius and
//! track-width calibration errors (Borenstein & Feng's systematic errors of differential-drive
//! odometry, *UMBmark*, 1996), wheel slip when the robot accelerates or turns (random, grows
//! with the speed change and the rotation), and a laser-to-odometry time offset (the pose
//! handed out with a scan is the one of `lag` seconds before it).
//!
//! With every error 0 the reported pose is the drifting odometry's, bit for bit.

use std::collections::VecDeque;

use qftr_core::scan::{Pose2, normalize_angle};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::config::OdometryConfig;

/// The reported odometry: the drifting odometry with calibration errors, slip and lag.
pub(crate) struct OdometryErrors {
    /// Errors change the increments (false: the reported pose is the odometry's own).
    active: bool,
    wheel: f64,
    track: f64,
    slip_accel: f64,
    slip_turn: f64,
    /// Pose with the errors applied, now.
    pose: Pose2,
    /// The true speed of the last step, m/s.
    last_speed: f64,
    /// The reported poses of the last steps, newest last, with their times.
    history: VecDeque<(f64, Pose2)>,
    lag: f64,
    rng: ChaCha8Rng,
}

impl OdometryErrors {
    pub(crate) fn new(cfg: &OdometryConfig, lag_s: f64, start: Pose2, rng: ChaCha8Rng) -> Self {
        let active = cfg.wheel_radius_error != 0.0
            || cfg.track_width_error != 0.0
            || cfg.slip_accel != 0.0
            || cfg.slip_turn != 0.0;
        let mut history = VecDeque::new();
        history.push_back((0.0, start));
        OdometryErrors {
            active,
            wheel: cfg.wheel_radius_error,
            track: cfg.track_width_error,
            slip_accel: cfg.slip_accel,
            slip_turn: cfg.slip_turn,
            pose: start,
            last_speed: 0.0,
            history,
            lag: lag_s,
            rng,
        }
    }

    /// Whether anything differs from the drifting odometry.
    pub(crate) fn any(&self) -> bool {
        self.active || self.lag > 0.0
    }

    /// One physics step of length `dt` ending at time `t`: the drifting odometry moved from
    /// `odom_before` to `odom_after` while the robot truly moved from `true_before` to
    /// `true_after`.
    pub(crate) fn update(
        &mut self,
        t: f64,
        dt: f64,
        (odom_before, odom_after): (Pose2, Pose2),
        (true_before, true_after): (Pose2, Pose2),
    ) {
        if self.active {
            let delta = odom_before.inverse().compose(&odom_after);
            let moved = true_before.inverse().compose(&true_after);
            let speed = (moved.x * moved.x + moved.y * moved.y).sqrt() / dt;
            let dv = (speed - self.last_speed).abs();
            self.last_speed = speed;
            let z1: f64 = self.rng.sample(StandardNormal);
            let z2: f64 = self.rng.sample(StandardNormal);
            self.pose = self.pose.compose(&apply(
                delta,
                [self.wheel, self.track, self.slip_accel, self.slip_turn],
                dv,
                [z1, z2],
            ));
        } else {
            self.pose = odom_after;
        }
        if self.lag > 0.0 {
            self.history.push_back((t, self.pose));
            while self.history.len() > 2 && self.history[1].0 <= t - self.lag {
                self.history.pop_front();
            }
        }
    }

    /// The pose reported with a scan at time `t`: the errors' pose `lag` seconds earlier
    /// (interpolated between physics steps; the start pose before the run began).
    pub(crate) fn reported(&self, t: f64) -> Pose2 {
        if self.lag <= 0.0 {
            return self.pose;
        }
        let at = t - self.lag;
        let h = &self.history;
        match h.iter().position(|(s, _)| *s > at) {
            None => h.back().map_or(self.pose, |x| x.1),
            Some(0) => h[0].1,
            Some(i) => interpolate(h[i - 1], h[i], at),
        }
    }
}

/// The odometry increment `delta` with the calibration errors and slip: distance scaled by
/// `1 + wheel` plus slip `slip_accel * dv * z1` (metres per m/s of speed change), rotation
/// divided by `1 + track` (a track believed wider turns less) plus slip
/// `slip_turn * |rotation| * z2`.
pub(crate) fn apply(delta: Pose2, errors: [f64; 4], dv: f64, z: [f64; 2]) -> Pose2 {
    let [wheel, track, slip_accel, slip_turn] = errors;
    let d = (delta.x * delta.x + delta.y * delta.y).sqrt();
    let k = if d > 1e-12 {
        (d * (1.0 + wheel) + slip_accel * dv * z[0]) / d
    } else {
        1.0
    };
    let rot = delta.theta / (1.0 + track) + slip_turn * delta.theta.abs() * z[1];
    Pose2::new(delta.x * k, delta.y * k, rot)
}

fn interpolate(a: (f64, Pose2), b: (f64, Pose2), t: f64) -> Pose2 {
    let w = if b.0 > a.0 {
        ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let dth = normalize_angle(b.1.theta - a.1.theta);
    Pose2::new(
        a.1.x + w * (b.1.x - a.1.x),
        a.1.y + w * (b.1.y - a.1.y),
        normalize_angle(a.1.theta + w * dth),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn calibration_errors_scale_distance_and_rotation() {
        // 1 m forward and 0.3 rad: a wheel 2 % large reads 1.02 m, a track 5 % wide turns
        // 0.3 / 1.05 = 0.285714 rad.
        let d = apply(
            Pose2::new(1.0, 0.0, 0.3),
            [0.02, 0.05, 0.0, 0.0],
            0.0,
            [0.0; 2],
        );
        assert!((d.x - 1.02).abs() < 1e-12 && d.y.abs() < 1e-12);
        assert!((d.theta - 0.285_714_285_7).abs() < 1e-9);
        // Slip: 0.1 m per m/s at a speed change of 0.5 m/s and z = 1 adds 0.05 m; 10 % turn
        // slip at z = -1 removes 0.03 rad.
        let d = apply(
            Pose2::new(1.0, 0.0, 0.3),
            [0.0, 0.0, 0.1, 0.1],
            0.5,
            [1.0, -1.0],
        );
        assert!((d.x - 1.05).abs() < 1e-12);
        assert!((d.theta - 0.27).abs() < 1e-12);
    }

    #[test]
    fn a_straight_drive_reads_long_with_a_large_wheel() {
        let cfg = OdometryConfig {
            wheel_radius_error: 0.03,
            ..OdometryConfig::default()
        };
        let start = Pose2::new(0.0, 0.0, 0.0);
        let mut e = OdometryErrors::new(&cfg, 0.0, start, ChaCha8Rng::seed_from_u64(1));
        let mut p = start;
        for i in 0..100 {
            let q = Pose2::new(p.x + 0.1, 0.0, 0.0);
            e.update(i as f64 * 0.1, 0.1, (p, q), (p, q));
            p = q;
        }
        assert!((e.reported(10.0).x - 10.3).abs() < 1e-9);
    }

    #[test]
    fn the_lag_hands_out_an_earlier_pose() {
        let cfg = OdometryConfig::default();
        let start = Pose2::new(0.0, 0.0, 0.0);
        let mut e = OdometryErrors::new(&cfg, 0.125, start, ChaCha8Rng::seed_from_u64(1));
        assert!(e.any());
        // Driving at 1 m/s in steps of 0.02 s: 0.125 s ago the robot was 0.125 m behind.
        let mut p = start;
        for i in 1..=100 {
            let q = Pose2::new(i as f64 * 0.02, 0.0, 0.0);
            e.update(i as f64 * 0.02, 0.02, (p, q), (p, q));
            p = q;
        }
        let r = e.reported(2.0);
        assert!((r.x - 1.875).abs() < 1e-9, "{}", r.x);
        // Without errors or lag, the odometry's own pose.
        let mut e = OdometryErrors::new(&cfg, 0.0, start, ChaCha8Rng::seed_from_u64(1));
        assert!(!e.any());
        let q = Pose2::new(0.3, 0.1, 0.2);
        e.update(0.02, 0.02, (start, q), (start, start));
        assert_eq!(e.reported(0.02), q);
    }
}
