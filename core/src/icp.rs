//! Scan matching: point-to-line ICP against the previous scans (issue 3).
//!
//! The paper tried iterative point correspondence (its ref. [13]) to correct odometry. Here the
//! reference is a set of earlier end points in the odometry frame (the pipeline keeps a key
//! scan of static cells, see [`crate::perception`]), with a normal per point fitted to its
//! neighbours in scan order ([`IcpReference`]); [`align`] finds the pose of the
//! robot that puts the current points (given in the robot's frame) on the reference's lines,
//! starting from the odometry prediction. Each iteration pairs every point with the nearest
//! reference point within a distance (a bucket grid, no allocation per query) and solves the
//! linearised 3x3 least-squares problem of the point-to-line distances (Censi's PL-ICP without
//! the exact solver). A prior pulls the pose towards the prediction with stiffness
//! `prior_weight` (per metre squared, as if that many points constrained each axis), so that
//! directions the scene does not constrain (a bare corridor's axis, a scene crossed by people)
//! stay at the odometry prediction instead of drifting. Pairs are weighted by a Cauchy kernel
//! of their distance so that people and clutter pull little, and a translation direction the
//! data barely constrain (a corridor's axis, where nearest-point pairs would pull the pose back
//! to the reference) is left at the prediction.

use crate::scan::{Pose2, normalize_angle};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// ICP settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IcpParams {
    /// Iterations at most.
    pub max_iterations: usize,
    /// Pairing distance of the first iterations, metres.
    pub max_correspondence_m: f64,
    /// Pairing distance once the first stage has converged, metres.
    pub final_correspondence_m: f64,
    /// Fewest pairs accepted.
    pub min_correspondences: usize,
    /// Reference points further than this from both neighbours get no normal, metres.
    pub normal_neighbour_m: f64,
    /// Stiffness of the prior towards the initial pose (see the module docs; 0 = none).
    pub prior_weight: f64,
    /// Scale of the Cauchy weight of a pair, `1 / (1 + (e / scale)^2)`, metres.
    pub robust_scale_m: f64,
    /// A translation direction whose information is below this fraction of the pairs' total
    /// weight is degenerate and left at the prediction (0 = never).
    pub degenerate_ratio: f64,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self {
            max_iterations: 40,
            max_correspondence_m: 0.5,
            final_correspondence_m: 0.1,
            min_correspondences: 20,
            normal_neighbour_m: 0.3,
            prior_weight: 2.0,
            robust_scale_m: 0.05,
            degenerate_ratio: 0.05,
        }
    }
}

/// Why scan matching gave no pose.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IcpError {
    /// Too few points could be paired with the reference.
    #[error("ICP found {got} correspondences, needs at least {need}")]
    TooFewCorrespondences {
        /// Pairs found.
        got: usize,
        /// Pairs needed.
        need: usize,
    },
    /// The initial pose is not finite.
    #[error("ICP initial pose is not finite")]
    BadInitialPose,
}

/// The outcome of [`align`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IcpResult {
    /// The robot's corrected pose.
    pub pose: Pose2,
    /// Iterations run.
    pub iterations: usize,
    /// Pairs used in the last iteration.
    pub correspondences: usize,
    /// Root mean square point-to-line distance of the last iteration, metres.
    pub rms: f64,
    /// Whether the increments fell below the tolerance before `max_iterations`.
    pub converged: bool,
}

/// Reference points with normals in a bucket grid for nearest-neighbour queries.
#[derive(Clone, Debug, Default)]
pub struct IcpReference {
    points: Vec<[f64; 2]>,
    normals: Vec<[f64; 2]>,
    bucket: f64,
    origin: [i64; 2],
    dims: [usize; 2],
    /// CSR layout: bucket `b` holds `items[offsets[b]..offsets[b + 1]]`.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl IcpReference {
    /// Builds a reference from end points in scan order (odometry frame). Non-finite points
    /// and points without a close neighbour (no normal) are dropped.
    pub fn new(points_in_order: &[[f64; 2]], bucket_m: f64, normal_neighbour_m: f64) -> Self {
        let bucket = if bucket_m.is_finite() && bucket_m > 0.0 {
            bucket_m
        } else {
            0.5
        };
        let near2 = normal_neighbour_m * normal_neighbour_m;
        let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        let ok = |p: [f64; 2]| p[0].is_finite() && p[1].is_finite();
        let mut points = Vec::new();
        let mut normals = Vec::new();
        let n = points_in_order.len();
        for i in 0..n {
            let q = points_in_order[i];
            if !ok(q) {
                continue;
            }
            // Neighbours in scan order within `normal_neighbour_m`, up to 3 on each side, stopping
            // at the first gap; the normal is the least-variance direction of them (PCA).
            let mut nb = [q; 7];
            let mut m = 1;
            for dir in [-1i64, 1] {
                let mut last = q;
                for k in 1..=3i64 {
                    let j = i as i64 + dir * k;
                    if j < 0 || j as usize >= n {
                        break;
                    }
                    let p = points_in_order[j as usize];
                    if !ok(p) || d2(p, last) > near2 {
                        break;
                    }
                    nb[m] = p;
                    m += 1;
                    last = p;
                }
            }
            if m < 3 {
                continue;
            }
            let nb = &nb[..m];
            let c = nb
                .iter()
                .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
            let c = [c[0] / m as f64, c[1] / m as f64];
            let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
            for p in nb {
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                sxx += dx * dx;
                sxy += dx * dy;
                syy += dy * dy;
            }
            let half = 0.5 * (sxx - syy);
            let root = (half * half + sxy * sxy).sqrt();
            let (big, small) = (0.5 * (sxx + syy) + root, 0.5 * (sxx + syy) - root);
            // Not a line (a corner, a leg, noise as large as the spread): no normal.
            if big.is_nan() || big <= 1e-12 || small > 0.05 * big {
                continue;
            }
            let th = 0.5 * (2.0 * sxy).atan2(sxx - syy);
            points.push(q);
            normals.push([-th.sin(), th.cos()]);
        }
        let mut r = Self {
            points,
            normals,
            bucket,
            ..Self::default()
        };
        r.build_buckets();
        r
    }

    fn build_buckets(&mut self) {
        if self.points.is_empty() {
            return;
        }
        let key = |p: [f64; 2], b: f64| [(p[0] / b).floor() as i64, (p[1] / b).floor() as i64];
        let (mut lo, mut hi) = ([i64::MAX; 2], [i64::MIN; 2]);
        for &p in &self.points {
            let k = key(p, self.bucket);
            for a in 0..2 {
                lo[a] = lo[a].min(k[a]);
                hi[a] = hi[a].max(k[a]);
            }
        }
        self.origin = lo;
        self.dims = [(hi[0] - lo[0] + 1) as usize, (hi[1] - lo[1] + 1) as usize];
        let nb = self.dims[0] * self.dims[1];
        let mut counts = vec![0u32; nb + 1];
        let slot = |k: [i64; 2], o: [i64; 2], d: [usize; 2]| {
            (k[1] - o[1]) as usize * d[0] + (k[0] - o[0]) as usize
        };
        for &p in &self.points {
            counts[slot(key(p, self.bucket), self.origin, self.dims) + 1] += 1;
        }
        for b in 0..nb {
            counts[b + 1] += counts[b];
        }
        let mut fill = counts.clone();
        self.items = vec![0; self.points.len()];
        for (i, &p) in self.points.iter().enumerate() {
            let s = slot(key(p, self.bucket), self.origin, self.dims);
            self.items[fill[s] as usize] = i as u32;
            fill[s] += 1;
        }
        self.offsets = counts;
    }

    /// Number of reference points (with a normal).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the reference has no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The nearest reference point to `p` within `max_d`: its index.
    pub fn nearest(&self, p: [f64; 2], max_d: f64) -> Option<usize> {
        if self.points.is_empty() {
            return None;
        }
        let k = [
            (p[0] / self.bucket).floor() as i64,
            (p[1] / self.bucket).floor() as i64,
        ];
        let reach = (max_d / self.bucket).ceil() as i64;
        let mut best = None;
        let mut best_d2 = max_d * max_d;
        for by in k[1] - reach..=k[1] + reach {
            let y = by - self.origin[1];
            if y < 0 || y as usize >= self.dims[1] {
                continue;
            }
            for bx in k[0] - reach..=k[0] + reach {
                let x = bx - self.origin[0];
                if x < 0 || x as usize >= self.dims[0] {
                    continue;
                }
                let b = y as usize * self.dims[0] + x as usize;
                for &i in &self.items[self.offsets[b] as usize..self.offsets[b + 1] as usize] {
                    let q = self.points[i as usize];
                    let d2 = (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
                    if d2 <= best_d2 {
                        best_d2 = d2;
                        best = Some(i as usize);
                    }
                }
            }
        }
        best
    }
}

/// Solves the 3x3 system `a x = b` by Gaussian elimination with partial pivoting.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let piv = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-15 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot_row = a[col];
        for row in col + 1..3 {
            let f = a[row][col] / pivot_row[col];
            for (k, v) in a[row].iter_mut().enumerate().skip(col) {
                *v -= f * pivot_row[k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let mut s = b[row];
        for k in row + 1..3 {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Aligns `points` (the current scan's end points in the robot's frame) to `reference`,
/// starting from `initial` (the odometry prediction of the robot's pose).
pub fn align(
    reference: &IcpReference,
    points: &[[f64; 2]],
    initial: Pose2,
    p: &IcpParams,
) -> Result<IcpResult, IcpError> {
    if !(initial.x.is_finite() && initial.y.is_finite() && initial.theta.is_finite()) {
        return Err(IcpError::BadInitialPose);
    }
    let need = p.min_correspondences.max(3);
    let mut pose = initial;
    let mut thr = p.max_correspondence_m.max(p.final_correspondence_m);
    let mut last = (0usize, f64::INFINITY);
    let mut iterations = 0;
    let mut converged = false;
    let inv_scale = 1.0 / p.robust_scale_m.max(1e-6);
    while iterations < p.max_iterations {
        iterations += 1;
        let mut a = [[0.0f64; 3]; 3];
        let mut b = [0.0f64; 3];
        let (mut pairs, mut sq) = (0usize, 0.0f64);
        // Unweighted translation information: geometry only, whatever the alignment (weighted
        // information would call a direction degenerate just because it is still misaligned).
        let (mut t00, mut t01, mut t11) = (0.0f64, 0.0f64, 0.0f64);
        let (s, c) = pose.theta.sin_cos();
        for &q in points {
            if !(q[0].is_finite() && q[1].is_finite()) {
                continue;
            }
            // Point relative to the robot's position, rotated into the odometry frame.
            let rel = [c * q[0] - s * q[1], s * q[0] + c * q[1]];
            let w = [pose.x + rel[0], pose.y + rel[1]];
            let Some(i) = reference.nearest(w, thr) else {
                continue;
            };
            let (r, n) = (reference.points[i], reference.normals[i]);
            let e = (w[0] - r[0]) * n[0] + (w[1] - r[1]) * n[1];
            let j = [n[0], n[1], -rel[1] * n[0] + rel[0] * n[1]];
            // Cauchy weight: pairs far off their line (people, clutter) count little.
            let wt = 1.0 / (1.0 + (e * inv_scale).powi(2));
            for u in 0..3 {
                for v in 0..3 {
                    a[u][v] += wt * j[u] * j[v];
                }
                b[u] -= wt * j[u] * e;
            }
            pairs += 1;
            sq += e * e;
            t00 += n[0] * n[0];
            t01 += n[0] * n[1];
            t11 += n[1] * n[1];
        }
        // Degeneracy of the translation (a corridor's axis): the weakest direction of the
        // translation block of the pairs' normals, if it carries less than `degenerate_ratio`
        // of the pairs, is not updated (it stays at the prediction).
        let half = 0.5 * (t00 - t11);
        let root = (half * half + t01 * t01).sqrt();
        let weakest = 0.5 * (t00 + t11) - root;
        let degenerate = (weakest < p.degenerate_ratio * pairs as f64).then(|| {
            // Eigenvector of the smaller eigenvalue.
            let v = if t01.abs() > 1e-12 {
                [weakest - t11, t01]
            } else if t00 <= t11 {
                [1.0, 0.0]
            } else {
                [0.0, 1.0]
            };
            let len = v[0].hypot(v[1]).max(1e-300);
            [v[0] / len, v[1] / len]
        });
        if pairs < need {
            return Err(IcpError::TooFewCorrespondences { got: pairs, need });
        }
        last = (pairs, (sq / pairs as f64).sqrt());
        // Prior: prior_weight * |pose + d - initial|^2, plus a tiny damping for conditioning.
        let damping = 1e-9 * (a[0][0] + a[1][1] + a[2][2]).max(1e-12);
        let lambda = p.prior_weight.max(0.0);
        let off = [
            initial.x - pose.x,
            initial.y - pose.y,
            normalize_angle(initial.theta - pose.theta),
        ];
        for (u, row) in a.iter_mut().enumerate() {
            row[u] += lambda + damping;
            b[u] += lambda * off[u];
        }
        let Some(mut d) = solve3(a, b) else { break };
        if let Some(v) = degenerate {
            let along = d[0] * v[0] + d[1] * v[1];
            d[0] -= along * v[0];
            d[1] -= along * v[1];
        }
        pose = Pose2::new(
            pose.x + d[0],
            pose.y + d[1],
            normalize_angle(pose.theta + d[2]),
        );
        if d[0].abs() < 1e-5 && d[1].abs() < 1e-5 && d[2].abs() < 1e-5 {
            if thr > p.final_correspondence_m {
                thr = p.final_correspondence_m;
            } else {
                converged = true;
                break;
            }
        }
    }
    Ok(IcpResult {
        pose,
        iterations,
        correspondences: last.0,
        rms: last.1,
        converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::synthetic::Scene;

    /// End points of a 360-degree scan at `pose`, in scan order, in the robot frame.
    fn scan_points(pose: Pose2, beams: usize) -> Vec<[f64; 2]> {
        let scene = Scene::corridor();
        let mut out = Vec::new();
        for i in 0..beams {
            let a = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / beams as f64;
            let d = [(pose.theta + a).cos(), (pose.theta + a).sin()];
            if let Some(r) = scene.cast([pose.x, pose.y], d, 8.0) {
                out.push([r * a.cos(), r * a.sin()]);
            }
        }
        out
    }

    #[test]
    fn recovers_a_known_offset_on_a_corridor() {
        let reference_pose = Pose2::new(0.5, 0.0, 0.0);
        let truth = Pose2::new(0.7, -0.05, 3.0f64.to_radians());
        let ref_world: Vec<[f64; 2]> = scan_points(reference_pose, 720)
            .into_iter()
            .map(|p| reference_pose.transform_point(p))
            .collect();
        let reference = IcpReference::new(&ref_world, 0.5, 0.3);
        let current = scan_points(truth, 720);
        // Odometry says the robot did not move: the error is 0.2 m, 0.05 m and 3 degrees.
        let r = align(&reference, &current, reference_pose, &IcpParams::default()).unwrap();
        let dx = r.pose.x - truth.x;
        let dy = r.pose.y - truth.y;
        let dth = normalize_angle(r.pose.theta - truth.theta).to_degrees();
        assert!(
            (dx * dx + dy * dy).sqrt() < 0.01,
            "position error {dx} {dy}, {r:?}"
        );
        assert!(dth.abs() < 0.2, "heading error {dth} degrees");
        assert!(r.converged);
        assert!(r.iterations < 30, "{} iterations", r.iterations);
    }

    #[test]
    fn identity_stays_identity() {
        let pose = Pose2::new(1.0, 0.3, 0.2);
        let world: Vec<[f64; 2]> = scan_points(pose, 361)
            .into_iter()
            .map(|p| pose.transform_point(p))
            .collect();
        let reference = IcpReference::new(&world, 0.5, 0.3);
        let r = align(
            &reference,
            &scan_points(pose, 361),
            pose,
            &IcpParams::default(),
        )
        .unwrap();
        // Points dropped as non-linear (corners) pair with a neighbour: sub-millimetre error.
        assert!((r.pose.x - pose.x).abs() < 1e-3 && (r.pose.y - pose.y).abs() < 1e-3);
        assert!((r.pose.theta - pose.theta).abs() < 1e-5);
        assert!(r.rms < 0.01, "{r:?}");
    }

    #[test]
    fn too_few_points_is_an_error_not_a_panic() {
        let reference = IcpReference::new(&[], 0.5, 0.3);
        assert!(reference.is_empty());
        let e = align(
            &reference,
            &[[1.0, 0.0]],
            Pose2::default(),
            &IcpParams::default(),
        );
        assert!(matches!(e, Err(IcpError::TooFewCorrespondences { .. })));
        let e = align(
            &reference,
            &[],
            Pose2::new(f64::NAN, 0.0, 0.0),
            &IcpParams::default(),
        );
        assert_eq!(e, Err(IcpError::BadInitialPose));
    }

    #[test]
    fn solve3_by_hand() {
        let x = solve3(
            [[2.0, 0.0, 0.0], [0.0, 4.0, 0.0], [1.0, 0.0, 1.0]],
            [2.0, 8.0, 4.0],
        )
        .unwrap();
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
        assert!((x[2] - 3.0).abs() < 1e-12);
        assert!(solve3([[0.0; 3]; 3], [1.0; 3]).is_none());
    }
}
