//! Plane geometry in `f64`: the shapes of the scene, ray intersections, distances and the
//! angular span a shape covers as seen from a point. No physics here.

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A 2D shape in the world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape2 {
    /// A disc.
    Circle {
        /// Centre, metres.
        center: [f64; 2],
        /// Radius, metres.
        radius: f64,
    },
    /// An oriented rectangle.
    Box {
        /// Centre, metres.
        center: [f64; 2],
        /// Half extents along the box's own x and y axes, metres.
        half: [f64; 2],
        /// Orientation of the box's x axis, radians.
        yaw: f64,
    },
    /// A line segment (a wall face).
    Segment {
        /// One end, metres.
        a: [f64; 2],
        /// The other end, metres.
        b: [f64; 2],
    },
}

pub(crate) fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

pub(crate) fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

pub(crate) fn scale(a: [f64; 2], k: f64) -> [f64; 2] {
    [a[0] * k, a[1] * k]
}

pub(crate) fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

pub(crate) fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

pub(crate) fn norm(a: [f64; 2]) -> f64 {
    // Not `hypot`: libm's is several times slower and the values here never overflow.
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}

pub(crate) fn rotate(v: [f64; 2], yaw: f64) -> [f64; 2] {
    rotate_by(v, yaw.sin_cos())
}

/// `v` rotated by the angle whose sine and cosine are `sin_cos` (for many vectors turned by
/// one angle: one `sin_cos`, the same numbers as [`rotate`]).
pub(crate) fn rotate_by(v: [f64; 2], (s, c): (f64, f64)) -> [f64; 2] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Wraps an angle into `[-pi, pi)`.
pub(crate) fn wrap_pi(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r.is_finite() { r } else { 0.0 }
}

impl Shape2 {
    /// The corners of a box, counter-clockwise.
    fn box_corners(center: [f64; 2], half: [f64; 2], yaw: f64) -> [[f64; 2]; 4] {
        let hx = rotate([half[0], 0.0], yaw);
        let hy = rotate([0.0, half[1]], yaw);
        [
            sub(sub(center, hx), hy),
            sub(add(center, hx), hy),
            add(add(center, hx), hy),
            add(sub(center, hx), hy),
        ]
    }

    /// A radius that encloses the shape around [`Shape2::center`].
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape2::Circle { radius, .. } => radius,
            Shape2::Box { half, .. } => norm(half),
            Shape2::Segment { a, b } => norm(sub(b, a)) / 2.0,
        }
    }

    /// The shape's centre.
    pub fn center(&self) -> [f64; 2] {
        match *self {
            Shape2::Circle { center, .. } | Shape2::Box { center, .. } => center,
            Shape2::Segment { a, b } => scale(add(a, b), 0.5),
        }
    }

    /// Signed distance from `p` to the shape's boundary (negative inside) and the unit
    /// direction from the shape's closest point towards `p`.
    pub fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        match *self {
            Shape2::Circle { center, radius } => {
                let d = sub(p, center);
                let n = norm(d);
                let dir = if n > 1e-12 {
                    scale(d, 1.0 / n)
                } else {
                    [1.0, 0.0]
                };
                (n - radius, dir)
            }
            Shape2::Segment { a, b } => {
                let e = sub(b, a);
                let len2 = dot(e, e);
                let t = if len2 > 0.0 {
                    (dot(sub(p, a), e) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let q = add(a, scale(e, t));
                let d = sub(p, q);
                let n = norm(d);
                let dir = if n > 1e-12 {
                    scale(d, 1.0 / n)
                } else {
                    [-e[1], e[0]]
                };
                (n, dir)
            }
            Shape2::Box { center, half, yaw } => {
                let l = rotate(sub(p, center), -yaw);
                let q = [l[0].abs() - half[0], l[1].abs() - half[1]];
                if q[0] > 0.0 || q[1] > 0.0 {
                    let out = [q[0].max(0.0) * l[0].signum(), q[1].max(0.0) * l[1].signum()];
                    let n = norm(out);
                    (n, rotate(scale(out, 1.0 / n), yaw))
                } else if q[0] > q[1] {
                    (q[0], rotate([l[0].signum(), 0.0], yaw))
                } else {
                    (q[1], rotate([0.0, l[1].signum()], yaw))
                }
            }
        }
    }

    /// Distance along the ray `origin + t * dir` (`dir` a unit vector) to the first point of
    /// the shape, up to `max_t`; 0 when the origin is inside a solid shape (as rapier's solid
    /// ray casts report).
    pub fn ray(&self, origin: [f64; 2], dir: [f64; 2], max_t: f64) -> Option<f64> {
        let t = match *self {
            Shape2::Circle { center, radius } => ray_circle(origin, dir, center, radius)?,
            Shape2::Segment { a, b } => ray_segment(origin, dir, a, b)?,
            Shape2::Box { center, half, yaw } => {
                let o = rotate(sub(origin, center), -yaw);
                let d = rotate(dir, -yaw);
                ray_aabb(o, d, half)?
            }
        };
        (t <= max_t).then_some(t)
    }

    /// The interval of directions `[lo, hi]` (radians, `hi - lo < 2 pi`) under which the
    /// shape is seen from `p`, or `None` when `p` is inside the shape (every direction).
    pub fn angular_span(&self, p: [f64; 2]) -> Option<(f64, f64)> {
        match *self {
            Shape2::Circle { center, radius } => {
                let d = sub(center, p);
                let n = norm(d);
                if n <= radius {
                    return None;
                }
                let mid = d[1].atan2(d[0]);
                let half = (radius / n).clamp(0.0, 1.0).asin();
                Some((mid - half, mid + half))
            }
            Shape2::Segment { a, b } => {
                let da = sub(a, p);
                let db = sub(b, p);
                let aa = da[1].atan2(da[0]);
                let delta = wrap_pi(db[1].atan2(db[0]) - aa);
                Some((aa + delta.min(0.0), aa + delta.max(0.0)))
            }
            Shape2::Box { center, half, yaw } => {
                if self.distance(p).0 <= 0.0 {
                    return None;
                }
                let d = sub(center, p);
                let mid = d[1].atan2(d[0]);
                let (mut lo, mut hi) = (0.0f64, 0.0f64);
                for c in Self::box_corners(center, half, yaw) {
                    let dc = sub(c, p);
                    let rel = wrap_pi(dc[1].atan2(dc[0]) - mid);
                    lo = lo.min(rel);
                    hi = hi.max(rel);
                }
                Some((mid + lo, mid + hi))
            }
        }
    }
}

fn ray_circle(o: [f64; 2], d: [f64; 2], c: [f64; 2], r: f64) -> Option<f64> {
    let oc = sub(o, c);
    let cc = dot(oc, oc) - r * r;
    if cc <= 0.0 {
        return Some(0.0);
    }
    let b = dot(oc, d);
    if b > 0.0 {
        return None; // outside and pointing away
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return None;
    }
    Some(-b - disc.sqrt())
}

fn ray_segment(o: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let e = sub(b, a);
    let denom = cross(d, e);
    if denom.abs() < 1e-15 {
        return None; // parallel: a grazing ray sees no thickness
    }
    let ao = sub(a, o);
    let t = cross(ao, e) / denom;
    let s = cross(ao, d) / denom;
    (t >= 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
}

fn ray_aabb(o: [f64; 2], d: [f64; 2], half: [f64; 2]) -> Option<f64> {
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for k in 0..2 {
        if d[k].abs() < 1e-15 {
            if o[k].abs() > half[k] {
                return None;
            }
        } else {
            let inv = 1.0 / d[k];
            let mut a = (-half[k] - o[k]) * inv;
            let mut b = (half[k] - o[k]) * inv;
            if a > b {
                std::mem::swap(&mut a, &mut b);
            }
            t0 = t0.max(a);
            t1 = t1.min(b);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_circle_at_hand_computed_distance() {
        let c = Shape2::Circle {
            center: [3.0, 0.0],
            radius: 0.5,
        };
        assert!((c.ray([0.0, 0.0], [1.0, 0.0], 10.0).unwrap() - 2.5).abs() < 1e-12);
        // Off-axis: y = 0.3, hit x = 3 - sqrt(0.25 - 0.09) = 2.6.
        assert!((c.ray([0.0, 0.3], [1.0, 0.0], 10.0).unwrap() - 2.6).abs() < 1e-12);
        assert_eq!(c.ray([0.0, 0.6], [1.0, 0.0], 10.0), None);
        assert_eq!(c.ray([0.0, 0.0], [-1.0, 0.0], 10.0), None);
        assert_eq!(c.ray([0.0, 0.0], [1.0, 0.0], 2.0), None);
        assert_eq!(c.ray([3.1, 0.0], [1.0, 0.0], 10.0), Some(0.0));
    }

    #[test]
    fn ray_hits_segment_and_box() {
        let s = Shape2::Segment {
            a: [2.0, -1.0],
            b: [2.0, 1.0],
        };
        assert!((s.ray([0.0, 0.0], [1.0, 0.0], 10.0).unwrap() - 2.0).abs() < 1e-12);
        let d = [1.0f64.cos(), 1.0f64.sin()];
        assert_eq!(s.ray([0.0, 0.0], d, 10.0), None); // passes above b
        let b = Shape2::Box {
            center: [4.0, 0.0],
            half: [1.0, 0.5],
            yaw: std::f64::consts::FRAC_PI_2,
        };
        // Rotated 90 degrees: extends 0.5 along x, so the near face is at x = 3.5.
        assert!((b.ray([0.0, 0.0], [1.0, 0.0], 10.0).unwrap() - 3.5).abs() < 1e-12);
        assert_eq!(b.ray([4.0, 0.0], [1.0, 0.0], 10.0), Some(0.0));
    }

    #[test]
    fn angular_spans_cover_the_shape() {
        let c = Shape2::Circle {
            center: [2.0, 0.0],
            radius: 1.0,
        };
        let (lo, hi) = c.angular_span([0.0, 0.0]).unwrap();
        assert!((hi - std::f64::consts::FRAC_PI_6).abs() < 1e-12 && (lo + hi).abs() < 1e-12);
        let s = Shape2::Segment {
            a: [-1.0, 1.0],
            b: [-1.0, -1.0],
        };
        let (lo, hi) = s.angular_span([0.0, 0.0]).unwrap();
        assert!((hi - lo - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(c.angular_span([2.0, 0.5]).is_none());
    }

    #[test]
    fn distances_are_signed() {
        let b = Shape2::Box {
            center: [0.0, 0.0],
            half: [1.0, 1.0],
            yaw: 0.0,
        };
        assert!((b.distance([3.0, 0.0]).0 - 2.0).abs() < 1e-12);
        assert!((b.distance([0.5, 0.0]).0 + 0.5).abs() < 1e-12);
        let s = Shape2::Segment {
            a: [0.0, 0.0],
            b: [1.0, 0.0],
        };
        let (d, n) = s.distance([0.5, -0.2]);
        assert!((d - 0.2).abs() < 1e-12 && (n[1] + 1.0).abs() < 1e-12);
    }
}
