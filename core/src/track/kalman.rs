//! A constant-velocity Kalman filter for one person in the odometry frame.
//!
//! State `x = [px, py, vx, vy]`, transition `F = [[I, dt I], [0, I]]`, white-noise
//! acceleration of standard deviation `sigma_a` per axis (the discrete piecewise-constant
//! model: `Q = sigma_a^2 G G^T` with `G = [dt^2/2, dt]` per axis), position measurements
//! `z = H x + v` with `H = [I 0]` and `R = sigma_z^2 I` (Bar-Shalom, Li & Kirubarajan,
//! *Estimation with Applications to Tracking and Navigation*, sec. 6.3.2). The update uses
//! Joseph's form, so the covariance stays symmetric and positive definite.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Matrix4x2, Vector2, Vector4};

/// Position and velocity of one person with their covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct Kalman {
    /// State: position (m) and velocity (m/s), odometry frame.
    pub x: Vector4<f64>,
    /// Covariance of the state.
    pub p: Matrix4<f64>,
}

fn h() -> Matrix2x4<f64> {
    Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
}

impl Kalman {
    /// A person at `pos` at rest, with position standard deviation `pos_sd` and velocity
    /// standard deviation `vel_sd` per axis.
    pub fn new(pos: [f64; 2], pos_sd: f64, vel_sd: f64) -> Self {
        let (a, b) = (pos_sd * pos_sd, vel_sd * vel_sd);
        Self {
            x: Vector4::new(pos[0], pos[1], 0.0, 0.0),
            p: Matrix4::from_diagonal(&Vector4::new(a, a, b, b)),
        }
    }

    /// Position, metres.
    pub fn position(&self) -> [f64; 2] {
        [self.x[0], self.x[1]]
    }

    /// Velocity, m/s.
    pub fn velocity(&self) -> [f64; 2] {
        [self.x[2], self.x[3]]
    }

    /// Prediction `dt` seconds ahead: `x = F x`, `P = F P F^T + Q`.
    pub fn predict(&mut self, dt: f64, accel_sd: f64) {
        let mut f = Matrix4::identity();
        f[(0, 2)] = dt;
        f[(1, 3)] = dt;
        let q = accel_sd * accel_sd;
        let (q_pp, q_pv, q_vv) = (q * dt.powi(4) / 4.0, q * dt.powi(3) / 2.0, q * dt * dt);
        let mut qm = Matrix4::zeros();
        for a in 0..2 {
            qm[(a, a)] = q_pp;
            qm[(a, a + 2)] = q_pv;
            qm[(a + 2, a)] = q_pv;
            qm[(a + 2, a + 2)] = q_vv;
        }
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + qm;
    }

    /// Innovation `y = z - H x` and its covariance `S = H P H^T + R`.
    pub fn innovation(&self, z: [f64; 2], meas_sd: f64) -> (Vector2<f64>, Matrix2<f64>) {
        let y = Vector2::new(z[0] - self.x[0], z[1] - self.x[1]);
        let s = self.p.fixed_view::<2, 2>(0, 0).into_owned()
            + Matrix2::identity() * (meas_sd * meas_sd);
        (y, s)
    }

    /// Squared Mahalanobis distance `y^T S^-1 y` of a measurement (infinite when `S` is
    /// singular).
    pub fn mahalanobis2(&self, z: [f64; 2], meas_sd: f64) -> f64 {
        let (y, s) = self.innovation(z, meas_sd);
        match s.try_inverse() {
            Some(si) => (y.transpose() * si * y)[0],
            None => f64::INFINITY,
        }
    }

    /// Measurement update: `K = P H^T S^-1`, `x += K y`,
    /// `P = (I - K H) P (I - K H)^T + K R K^T` (Joseph's form).
    pub fn update(&mut self, z: [f64; 2], meas_sd: f64) {
        let (y, s) = self.innovation(z, meas_sd);
        let Some(si) = s.try_inverse() else {
            return;
        };
        let h = h();
        let k: Matrix4x2<f64> = self.p * h.transpose() * si;
        self.x += k * y;
        let ikh = Matrix4::identity() - k * h;
        let r = Matrix2::identity() * (meas_sd * meas_sd);
        self.p = ikh * self.p * ikh.transpose() + k * r * k.transpose();
    }

    /// Scales the velocity down to `max_speed` when it is faster.
    pub fn clip_speed(&mut self, max_speed: f64) {
        let v = self.x[2].hypot(self.x[3]);
        if v > max_speed {
            let k = max_speed / v;
            self.x[2] *= k;
            self.x[3] *= k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }

    /// One predict and one update by hand: `P0 = I`, `dt = 1`, `sigma_a = 1`, `R = I`.
    /// Predict: `P_xx = 1 + 1 + 1/4 = 2.25`, `P_xv = 1 + 1/2 = 1.5`, `P_vv = 1 + 1 = 2`.
    /// Measurement `(1, 0)`: `S_xx = 3.25`, `d^2 = 1/3.25`, `K = (2.25, 1.5) / 3.25`,
    /// `x = 0.6923.., vx = 0.4615..`, `P_xx = 2.25 / 3.25`, `P_xv = 1.5 / 3.25`,
    /// `P_vv = 2 - 1.5^2 / 3.25`; the y axis sees `z_y = 0` and keeps its state at 0.
    #[test]
    fn one_step_by_hand() {
        let mut k = Kalman::new([0.0, 0.0], 1.0, 1.0);
        k.predict(1.0, 1.0);
        close(k.p[(0, 0)], 2.25);
        close(k.p[(0, 2)], 1.5);
        close(k.p[(2, 0)], 1.5);
        close(k.p[(2, 2)], 2.0);
        close(k.p[(0, 1)], 0.0);
        close(k.mahalanobis2([1.0, 0.0], 1.0), 1.0 / 3.25);
        k.update([1.0, 0.0], 1.0);
        close(k.x[0], 2.25 / 3.25);
        close(k.x[2], 1.5 / 3.25);
        close(k.x[1], 0.0);
        close(k.x[3], 0.0);
        close(k.p[(0, 0)], 2.25 / 3.25);
        close(k.p[(0, 2)], 1.5 / 3.25);
        close(k.p[(2, 2)], 2.0 - 1.5 * 1.5 / 3.25);
        close(k.p[(1, 1)], 2.25 / 3.25);
    }

    /// Pure prediction moves the position by `v dt` and, without noise, shears `P`.
    #[test]
    fn predict_moves_at_constant_velocity() {
        let mut k = Kalman::new([1.0, 2.0], 0.1, 0.0);
        k.x[2] = 0.5;
        k.x[3] = -1.0;
        k.predict(0.2, 0.0);
        close(k.x[0], 1.1);
        close(k.x[1], 1.8);
        close(k.p[(0, 0)], 0.01);
        k.clip_speed(0.5);
        close(k.x[2].hypot(k.x[3]), 0.5);
    }

    /// A person walking at constant velocity, measured exactly: the filter learns the speed.
    #[test]
    fn converges_on_a_straight_walk() {
        let mut k = Kalman::new([0.0, 0.0], 0.1, 1.0);
        for i in 1..=40 {
            k.predict(0.1, 0.5);
            let t = i as f64 * 0.1;
            k.update([1.2 * t, -0.4 * t], 0.05);
        }
        assert!((k.x[2] - 1.2).abs() < 0.02, "{}", k.x[2]);
        assert!((k.x[3] + 0.4).abs() < 0.02, "{}", k.x[3]);
        // Symmetric.
        assert!((k.p - k.p.transpose()).abs().max() < 1e-12);
    }
}
