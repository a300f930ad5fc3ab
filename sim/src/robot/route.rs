//! A route follower for a differential-drive (wheelchair) base: it steers towards the next
//! waypoint with a proportional heading controller, turns in place when the waypoint is more
//! than 45 degrees off its heading, slows down so that it can stop at each waypoint, and
//! keeps within the base's limits of acceleration, turn rate and angular acceleration (the
//! unicycle model of a differential drive: forward speed `v`, turn rate `w`). Blocked by
//! someone in front, it stops at once (as the hall robot does) and may still turn.

use qftr_core::scan::{Pose2, normalize_angle};

use crate::config::{RouteConfig, RouteEnd, WaypointConfig};

/// A waypoint counts as reached within this distance, metres.
const REACHED_M: f64 = 0.25;
/// Heading error beyond which the base turns in place, radians.
const TURN_IN_PLACE: f64 = std::f64::consts::FRAC_PI_4;
/// Gain of the heading controller, 1/s.
const HEADING_GAIN: f64 = 1.5;

/// The state of a robot on its route.
#[derive(Clone, Debug)]
pub(crate) struct Route {
    points: Vec<WaypointConfig>,
    then: RouteEnd,
    accel: f64,
    turn_rate: f64,
    turn_accel: f64,
    /// The waypoint driven to, and the direction of travel along the list (+1 / -1).
    next: usize,
    dir: i64,
    /// The waypoint last reached (its speed holds on the leg leaving it).
    last: usize,
    v: f64,
    w: f64,
    pause_left: f64,
    done: bool,
    /// Waypoints reached so far, in order (for tests and reports).
    pub(crate) reached: Vec<usize>,
}

impl Route {
    pub(crate) fn new(points: Vec<WaypointConfig>, cfg: &RouteConfig) -> Self {
        let done = points.len() < 2;
        Route {
            pause_left: points.first().map_or(0.0, |p| p.pause_s),
            points,
            then: cfg.then,
            accel: cfg.max_accel_mps2,
            turn_rate: cfg.max_turn_rate_dps.to_radians(),
            turn_accel: cfg.max_turn_accel_dps2.to_radians(),
            next: 1,
            dir: 1,
            last: 0,
            v: 0.0,
            w: 0.0,
            done,
            reached: vec![0],
        }
    }

    /// The waypoints, `[x, y]`.
    pub(crate) fn points(&self) -> Vec<[f64; 2]> {
        self.points.iter().map(|p| [p.x_m, p.y_m]).collect()
    }

    /// The forward speed now, m/s.
    #[cfg(test)]
    pub(crate) fn speed(&self) -> f64 {
        self.v
    }

    /// Moves on to the waypoint after `next` (by `then` at the ends of the list).
    fn arrive(&mut self) {
        let n = self.points.len() as i64;
        self.last = self.next;
        self.reached.push(self.next);
        self.pause_left = self.points[self.next].pause_s;
        let mut k = self.next as i64 + self.dir;
        if k >= n {
            match self.then {
                RouteEnd::Back => {
                    self.dir = -1;
                    k = n - 2;
                }
                RouteEnd::Loop => k = 0,
                RouteEnd::Stop => {
                    self.done = true;
                    k = n - 1;
                }
            }
        } else if k < 0 {
            self.dir = 1;
            k = 1;
        }
        self.next = k as usize;
    }

    /// The pose after `dt` from `pose`, cruising at `cruise` m/s where the waypoint sets no
    /// speed (0: hold still); `blocked`: someone is in the way.
    pub(crate) fn advance(&mut self, pose: Pose2, cruise: f64, dt: f64, blocked: bool) -> Pose2 {
        let (mut v_want, mut w_want) = (0.0, 0.0);
        if !self.done && self.pause_left <= 0.0 {
            let t = &self.points[self.next];
            let d = [t.x_m - pose.x, t.y_m - pose.y];
            let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if dist < REACHED_M {
                self.arrive();
            } else {
                let e = normalize_angle(d[1].atan2(d[0]) - pose.theta);
                let speed = if cruise > 0.0 {
                    self.points[self.last].speed_mps.unwrap_or(cruise)
                } else {
                    0.0
                };
                w_want = (HEADING_GAIN * e).clamp(-self.turn_rate, self.turn_rate);
                if speed > 0.0 && e.abs() < TURN_IN_PLACE {
                    // Slow enough to stop at the waypoint, and to make the turn there.
                    let stop = (2.0 * self.accel * (dist - REACHED_M / 2.0).max(0.0)).sqrt();
                    v_want = (speed * e.cos()).min(stop);
                }
                if speed <= 0.0 {
                    w_want = 0.0;
                }
            }
        } else {
            self.pause_left -= dt;
        }
        self.v = if blocked {
            0.0
        } else {
            self.v + (v_want - self.v).clamp(-self.accel * dt, self.accel * dt)
        };
        self.w += (w_want - self.w).clamp(-self.turn_accel * dt, self.turn_accel * dt);
        let mid = pose.theta + self.w * dt / 2.0;
        Pose2::new(
            pose.x + self.v * dt * mid.cos(),
            pose.y + self.v * dt * mid.sin(),
            normalize_angle(pose.theta + self.w * dt),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(x: f64, y: f64) -> WaypointConfig {
        WaypointConfig {
            x_m: x,
            y_m: y,
            ..WaypointConfig::default()
        }
    }

    /// Drives `route` from its start for `secs`; returns the poses and the largest speed
    /// and turn-rate changes per second seen.
    fn drive(route: &mut Route, secs: f64) -> (Vec<Pose2>, f64, f64, f64) {
        let dt = 0.02;
        let p0 = &route.points[0];
        let p1 = &route.points[1];
        let mut pose = Pose2::new(p0.x_m, p0.y_m, (p1.y_m - p0.y_m).atan2(p1.x_m - p0.x_m));
        let mut poses = vec![pose];
        let (mut max_acc, mut max_w, mut max_alpha) = (0.0f64, 0.0f64, 0.0f64);
        let (mut v0, mut w0) = (0.0, 0.0);
        for _ in 0..(secs / dt) as usize {
            pose = route.advance(pose, 0.6, dt, false);
            max_acc = max_acc.max((route.v - v0).abs() / dt);
            max_alpha = max_alpha.max((route.w - w0).abs() / dt);
            max_w = max_w.max(route.w.abs());
            (v0, w0) = (route.v, route.w);
            poses.push(pose);
        }
        (poses, max_acc, max_w, max_alpha)
    }

    #[test]
    fn a_square_route_is_driven_within_the_base_limits_and_back() {
        let cfg = RouteConfig::default();
        let pts = vec![wp(0.0, 0.0), wp(4.0, 0.0), wp(4.0, 3.0), wp(0.0, 3.0)];
        let mut r = Route::new(pts, &cfg);
        let (poses, acc, w, alpha) = drive(&mut r, 80.0);
        assert!(acc <= cfg.max_accel_mps2 + 1e-9, "{acc}");
        assert!(w <= cfg.max_turn_rate_dps.to_radians() + 1e-9, "{w}");
        assert!(
            alpha <= cfg.max_turn_accel_dps2.to_radians() + 1e-9,
            "{alpha}"
        );
        // Back and forth: 0 1 2 3 2 1 0 1 ...
        assert!(r.reached.len() >= 7, "{:?}", r.reached);
        assert_eq!(r.reached[..7], [0, 1, 2, 3, 2, 1, 0]);
        // It stays near the square's edges (corners are turned in place).
        for p in &poses {
            let on_edge = p.y.abs() < 0.3 || (p.x - 4.0).abs() < 0.3 || (p.y - 3.0).abs() < 0.3;
            assert!(on_edge, "{p:?}");
        }
    }

    #[test]
    fn loop_and_stop_and_pauses() {
        let mut cfg = RouteConfig {
            then: RouteEnd::Loop,
            ..RouteConfig::default()
        };
        let pts = vec![wp(0.0, 0.0), wp(3.0, 0.0), wp(3.0, 3.0)];
        let mut r = Route::new(pts.clone(), &cfg);
        drive(&mut r, 60.0);
        assert_eq!(r.reached[..5], [0, 1, 2, 0, 1], "{:?}", r.reached);
        cfg.then = RouteEnd::Stop;
        let mut r = Route::new(pts.clone(), &cfg);
        let (poses, ..) = drive(&mut r, 60.0);
        assert_eq!(r.reached, [0, 1, 2]);
        let end = poses.last().unwrap();
        assert!(
            (end.x - 3.0).abs() < 0.3 && (end.y - 3.0).abs() < 0.3,
            "{end:?}"
        );
        // A pause of 5 s at the second waypoint: 5 s longer to get to the third.
        let mut paused = pts;
        paused[1].pause_s = 5.0;
        let reach_time = |pts: Vec<WaypointConfig>| {
            let mut r = Route::new(pts, &cfg);
            let mut pose = Pose2::new(0.0, 0.0, 0.0);
            for k in 0..5000 {
                pose = r.advance(pose, 0.6, 0.02, false);
                if r.reached.len() == 3 {
                    return k as f64 * 0.02;
                }
            }
            f64::INFINITY
        };
        let mut plain = paused.clone();
        plain[1].pause_s = 0.0;
        let (a, b) = (reach_time(plain), reach_time(paused));
        assert!((b - a - 5.0).abs() < 0.1, "{a} {b}");
    }

    #[test]
    fn blocked_it_stops_and_a_still_phase_holds_it() {
        let cfg = RouteConfig::default();
        let mut r = Route::new(vec![wp(0.0, 0.0), wp(10.0, 0.0)], &cfg);
        let mut pose = Pose2::new(0.0, 0.0, 0.0);
        for _ in 0..200 {
            pose = r.advance(pose, 0.6, 0.02, false);
        }
        assert!(r.speed() > 0.5);
        let before = pose;
        pose = r.advance(pose, 0.6, 0.02, true);
        assert_eq!(r.speed(), 0.0);
        assert_eq!((pose.x, pose.y), (before.x, before.y));
        for _ in 0..100 {
            pose = r.advance(pose, 0.0, 0.02, false);
        }
        let held = pose;
        pose = r.advance(pose, 0.0, 0.02, false);
        assert_eq!(pose, held);
    }
}
