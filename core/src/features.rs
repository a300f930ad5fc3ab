//! Geometric cluster features of the ROS leg detectors, for the `geometric-rf` baselines.
//!
//! A candidate pattern is a cluster of laser end points (in the frame of the laser that saw
//! most of them). Its features follow `calc_leg_features.cpp` of the ROS `leg_detector`
//! (Arras, Mozos and Burgard, *Using Boosted Features for the Detection of People in 2D Range
//! Data*, ICRA 2007) as reused by Leigh's `leg_tracker` (Leigh et al., ICRA 2015), which feeds
//! them to a random forest:
//!
//! number of points, width (first to last point), length (extent across the chord, the depth
//! of the cluster), standard deviation about the centroid, mean distance from the median,
//! circularity (RMS residual) and radius of the least-squares circle, linearity (RMS residual
//! of the total-least-squares line), boundary length and regularity (sum and standard
//! deviation of the distances between consecutive points), mean curvature (of the circles
//! through consecutive triples), mean angular difference (of consecutive boundary segments),
//! inscribed angular variation (mean and standard deviation of the angles seen from the
//! interior points towards the first and last points), distance from the laser, and the two
//! occlusion flags (a nearer return just before the first or just after the last beam).
//!
//! Everything is computed in `f64`; degenerate clusters (one or two points, collinear points)
//! give finite values (zero where a quantity is undefined), never NaN.

use serde::{Deserialize, Serialize};

/// The points of a candidate and whether it is occluded on either side: what the geometric
/// features need. Empty for patterns built without it (datasets written before the field).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// End points of the run's beams in histogram order, in the frame of the pattern's laser
    /// (x forward, y left), metres.
    pub points: Vec<[f32; 2]>,
    /// `[before, after]`: the beam just before the first (after the last) beam of the run is a
    /// return nearer than that end beam.
    pub occluded: [bool; 2],
}

impl Shape {
    /// `true` when there are no points (a pattern built without its shape).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// Number of geometric features ([`geometric`]).
pub const N_GEOMETRIC: usize = 17;

/// Names of the geometric features, in the order of [`geometric`].
pub const GEOMETRIC_NAMES: [&str; N_GEOMETRIC] = [
    "points",
    "width",
    "length",
    "std_dev",
    "mean_median_dev",
    "circularity",
    "radius",
    "linearity",
    "boundary_length",
    "boundary_regularity",
    "mean_curvature",
    "mean_angular_difference",
    "iav_mean",
    "iav_sd",
    "distance",
    "occluded_before",
    "occluded_after",
];

/// Euclidean distance between two points, metres (`hypot` of the differences).
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    (m, var.sqrt())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Least-squares circle (Kasa fit: `x^2 + y^2 + D x + E y + F = 0` solved by the normal
/// equations, as `leg_detector` does): `(centre, radius)`, None for fewer than three points or
/// collinear points.
pub fn fit_circle(p: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    if p.len() < 3 {
        return None;
    }
    // Centre the points for conditioning.
    let n = p.len() as f64;
    let cx = p.iter().map(|q| q[0]).sum::<f64>() / n;
    let cy = p.iter().map(|q| q[1]).sum::<f64>() / n;
    let (mut suu, mut suv, mut svv, mut suuu, mut svvv, mut suvv, mut svuu) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for q in p {
        let (u, v) = (q[0] - cx, q[1] - cy);
        suu += u * u;
        suv += u * v;
        svv += v * v;
        suuu += u * u * u;
        svvv += v * v * v;
        suvv += u * v * v;
        svuu += v * u * u;
    }
    // Normal equations of the centred fit (Bullock's derivation).
    let det = suu * svv - suv * suv;
    let scale = (suu + svv).powi(2);
    if scale <= 0.0 || det.abs() <= 1e-12 * scale {
        return None;
    }
    let r1 = 0.5 * (suuu + suvv);
    let r2 = 0.5 * (svvv + svuu);
    let uc = (r1 * svv - r2 * suv) / det;
    let vc = (suu * r2 - suv * r1) / det;
    let r = (uc * uc + vc * vc + (suu + svv) / n).sqrt();
    Some(([uc + cx, vc + cy], r))
}

/// The 17 geometric features of `shape` (order: [`GEOMETRIC_NAMES`]). Angles in radians,
/// lengths in metres, flags 0 or 1. An empty shape gives zeros.
pub fn geometric(shape: &Shape) -> [f64; N_GEOMETRIC] {
    let p: Vec<[f64; 2]> = shape
        .points
        .iter()
        .map(|q| [q[0] as f64, q[1] as f64])
        .collect();
    let mut f = [0.0; N_GEOMETRIC];
    let n = p.len();
    f[15] = shape.occluded[0] as u8 as f64;
    f[16] = shape.occluded[1] as u8 as f64;
    if n == 0 {
        return f;
    }
    let nf = n as f64;
    f[0] = nf;
    let (first, last) = (p[0], p[n - 1]);
    let centroid = [
        p.iter().map(|q| q[0]).sum::<f64>() / nf,
        p.iter().map(|q| q[1]).sum::<f64>() / nf,
    ];
    // Width: first to last point; length: extent across that chord.
    let width = dist(first, last);
    f[1] = width;
    if width > 0.0 {
        let normal = [-(last[1] - first[1]) / width, (last[0] - first[0]) / width];
        let d: Vec<f64> = p
            .iter()
            .map(|q| (q[0] - first[0]) * normal[0] + (q[1] - first[1]) * normal[1])
            .collect();
        let (lo, hi) = d
            .iter()
            .fold((0.0f64, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        f[2] = hi - lo;
    }
    // Standard deviation about the centroid (sample, n - 1, as leg_detector).
    if n > 1 {
        let ss: f64 = p.iter().map(|q| dist(*q, centroid).powi(2)).sum();
        f[3] = (ss / (nf - 1.0)).sqrt();
    }
    // Mean distance from the median point (median of x and of y).
    let mut xs: Vec<f64> = p.iter().map(|q| q[0]).collect();
    let mut ys: Vec<f64> = p.iter().map(|q| q[1]).collect();
    let med = [median(&mut xs), median(&mut ys)];
    f[4] = p.iter().map(|q| dist(*q, med)).sum::<f64>() / nf;
    // Circle: RMS residual of distances to the centre, and the radius.
    if let Some((c, r)) = fit_circle(&p) {
        let ss: f64 = p.iter().map(|q| (dist(*q, c) - r).powi(2)).sum();
        f[5] = (ss / nf).sqrt();
        f[6] = r;
    }
    // Linearity: RMS distance to the total-least-squares line (smallest eigenvalue of the
    // scatter matrix over n).
    if n > 1 {
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for q in &p {
            let (u, v) = (q[0] - centroid[0], q[1] - centroid[1]);
            sxx += u * u;
            sxy += u * v;
            syy += v * v;
        }
        let tr = sxx + syy;
        let disc = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
        let lmin = ((tr - disc) / 2.0).max(0.0);
        f[7] = (lmin / nf).sqrt();
    }
    // Boundary length and regularity.
    let steps: Vec<f64> = p.windows(2).map(|w| dist(w[0], w[1])).collect();
    f[8] = steps.iter().sum();
    f[9] = mean_sd(&steps).1;
    // Mean curvature: 1 / circumradius of consecutive triples, `4 A / (a b c)`.
    let curv: Vec<f64> = p
        .windows(3)
        .map(|w| {
            let (a, b, c) = (dist(w[0], w[1]), dist(w[1], w[2]), dist(w[0], w[2]));
            let area2 = ((w[1][0] - w[0][0]) * (w[2][1] - w[0][1])
                - (w[2][0] - w[0][0]) * (w[1][1] - w[0][1]))
                .abs();
            let abc = a * b * c;
            if abc > 0.0 { 2.0 * area2 / abc } else { 0.0 }
        })
        .collect();
    f[10] = mean_sd(&curv).0;
    // Mean angular difference: turning angle between consecutive boundary segments.
    let turns: Vec<f64> = p
        .windows(3)
        .map(|w| {
            let a = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
            let b = (w[2][1] - w[1][1]).atan2(w[2][0] - w[1][0]);
            crate::scan::normalize_angle(b - a).abs()
        })
        .collect();
    f[11] = mean_sd(&turns).0;
    // Inscribed angular variation: angle first-q-last at every interior point.
    let iav: Vec<f64> = p[1..n.saturating_sub(1).max(1)]
        .iter()
        .filter(|_| n >= 3)
        .map(|q| {
            let a = [first[0] - q[0], first[1] - q[1]];
            let b = [last[0] - q[0], last[1] - q[1]];
            let cross = a[0] * b[1] - a[1] * b[0];
            let dot = a[0] * b[0] + a[1] * b[1];
            cross.abs().atan2(dot)
        })
        .collect();
    let (m, sd) = mean_sd(&iav);
    f[12] = m;
    f[13] = sd;
    // Distance from the laser: of the centroid.
    f[14] = centroid[0].hypot(centroid[1]);
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn shape(p: &[[f64; 2]]) -> Shape {
        Shape {
            points: p.iter().map(|q| [q[0] as f32, q[1] as f32]).collect(),
            occluded: [false, true],
        }
    }

    #[test]
    fn line_by_hand() {
        // Four points on the line y = 2, x = 0, 0.1, 0.2, 0.3.
        let f = geometric(&shape(&[[0.0, 2.0], [0.1, 2.0], [0.2, 2.0], [0.3, 2.0]]));
        let e = 1e-6;
        assert_eq!(f[0], 4.0);
        assert!((f[1] - 0.3).abs() < e); // width
        assert!(f[2].abs() < e); // no depth
        // Distances to the centroid 0.15, 0.05, 0.05, 0.15: sum of squares 0.05, / 3.
        assert!((f[3] - (0.05f64 / 3.0).sqrt()).abs() < e);
        // Median (0.15, 2): mean distance (0.15 + 0.05 + 0.05 + 0.15) / 4 = 0.1.
        assert!((f[4] - 0.1).abs() < e);
        // Collinear: no circle.
        assert_eq!((f[5], f[6]), (0.0, 0.0));
        assert!(f[7].abs() < e); // linearity residual
        assert!((f[8] - 0.3).abs() < e); // boundary length
        assert!(f[9].abs() < e); // regular
        assert!(f[10].abs() < e); // no curvature
        assert!(f[11].abs() < e); // no turning
        // Interior points see first and last at 180 degrees.
        assert!((f[12] - PI).abs() < e);
        assert!(f[13].abs() < e);
        assert!((f[14] - (0.15f64.powi(2) + 4.0).sqrt()).abs() < e);
        assert_eq!((f[15], f[16]), (0.0, 1.0));
    }

    #[test]
    fn circle_arc_by_hand() {
        // Five points on a circle of radius 0.1 around (2, 0), angles 90..270 degrees (the
        // half facing the laser at the origin), every 45 degrees.
        let r = 0.1;
        let p: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = PI / 2.0 + k as f64 * PI / 4.0;
                [2.0 + r * a.cos(), r * a.sin()]
            })
            .collect();
        let f = geometric(&shape(&p));
        let e = 1e-5;
        assert!((f[1] - 0.2).abs() < e); // width: the diameter
        assert!((f[2] - 0.1).abs() < e); // length: the radius, across the diameter
        assert!(f[5].abs() < e); // on the circle
        assert!((f[6] - r).abs() < e);
        // Consecutive points 45 degrees apart: chord 2 r sin(22.5 deg), four of them.
        let chord = 2.0 * r * (PI / 8.0).sin();
        assert!((f[8] - 4.0 * chord).abs() < e);
        assert!(f[9].abs() < e);
        assert!((f[10] - 1.0 / r).abs() < 1e-3); // curvature 1 / r
        assert!((f[11] - PI / 4.0).abs() < e); // turning 45 degrees at each point
        // Thales: every interior point sees the diameter at 90 degrees.
        assert!((f[12] - PI / 2.0).abs() < e);
        assert!(f[13].abs() < e);
        // Linearity: the residual is positive for an arc.
        assert!(f[7] > 0.01);
    }

    #[test]
    fn circle_fit_recovers_centre_and_radius() {
        let p: Vec<[f64; 2]> = (0..7)
            .map(|k| {
                let a = 1.0 + k as f64 * 0.3;
                [3.0 + 0.25 * a.cos(), -1.0 + 0.25 * a.sin()]
            })
            .collect();
        let (c, r) = fit_circle(&p).unwrap();
        assert!((c[0] - 3.0).abs() < 1e-9 && (c[1] + 1.0).abs() < 1e-9);
        assert!((r - 0.25).abs() < 1e-9);
        assert!(fit_circle(&p[..2]).is_none());
    }

    #[test]
    fn degenerate_shapes_are_finite() {
        for s in [
            Shape::default(),
            shape(&[[1.0, 1.0]]),
            shape(&[[1.0, 1.0], [1.0, 1.0]]),
            shape(&[[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]),
        ] {
            assert!(geometric(&s).iter().all(|x| x.is_finite()));
        }
        assert_eq!(geometric(&Shape::default())[0], 0.0);
    }
}
