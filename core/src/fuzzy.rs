//! Trapezoidal fuzzy sets, linguistic labels, quantifiers and temporal references (issue 2).
//!
//! Every fuzzy set of the QFTR model (Sec. III, Fig. 4 and 6) is a trapezoid `<a, b, c, d>`:
//!
//! - the linguistic labels `big_gap`, `high_new` and `high_beams` and the fuzzy quantifiers
//!   `Q_s` and `Q_t` (on `[0, 1]`, Fig. 5(b)) are *right shoulders*
//!   `<b - prec, b, max, max>` on a universe `[.., max]` ([`Trapezoid::right_shoulder`]);
//!   they are evaluated with [`Trapezoid::label`], which keeps a value beyond the universe at
//!   the universe's top (a gap wider than any seen in training is still "big");
//! - the temporal reference `S_t` is a full trapezoid on the discrete instants
//!   `t_b = 1..=T_BEFORE` before now (Fig. 5(a)), evaluated with [`Trapezoid::membership`].

use serde::{Deserialize, Serialize};

/// Why a trapezoid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FuzzyError {
    /// One of the four points (or a precision / bound) is NaN or infinite.
    #[error("trapezoid point `{name}` is not finite ({value})")]
    NotFinite {
        /// Which point (`a`, `b`, `c`, `d`, `prec`, `max`).
        name: &'static str,
        /// Its value.
        value: f32,
    },
    /// The points are not ordered `a <= b <= c <= d`.
    #[error("trapezoid points must satisfy a <= b <= c <= d, got <{a}, {b}, {c}, {d}>")]
    Unordered {
        /// First point.
        a: f32,
        /// Second point.
        b: f32,
        /// Third point.
        c: f32,
        /// Fourth point.
        d: f32,
    },
    /// A precision is negative.
    #[error("precision must be >= 0, got {0}")]
    NegativePrecision(f32),
}

/// The serde shape of a trapezoid, validated into a [`Trapezoid`] on deserialisation.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrapezoidRaw {
    a: f32,
    b: f32,
    c: f32,
    d: f32,
}

impl TryFrom<TrapezoidRaw> for Trapezoid {
    type Error = FuzzyError;
    fn try_from(r: TrapezoidRaw) -> Result<Self, FuzzyError> {
        Trapezoid::new(r.a, r.b, r.c, r.d)
    }
}

/// A trapezoidal fuzzy set `<a, b, c, d>`: degree 0 up to `a`, rising linearly to 1 at `b`,
/// 1 on `[b, c]`, falling linearly to 0 at `d`.
///
/// Shapes: a *left shoulder* has `a == b` (no rising side), a *right shoulder* `c == d` (no
/// falling side); where two points coincide the side is a crisp step (degree 1 at the point
/// itself); `a == b == c == d` is a crisp singleton. Serialised as `{"a":..,"b":..,"c":..,"d":..}`
/// and validated (finite, ordered) when deserialised.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TrapezoidRaw")]
pub struct Trapezoid {
    a: f32,
    b: f32,
    c: f32,
    d: f32,
}

impl Default for Trapezoid {
    /// The crisp singleton `<0, 0, 0, 0>`.
    fn default() -> Self {
        Self {
            a: 0.0,
            b: 0.0,
            c: 0.0,
            d: 0.0,
        }
    }
}

fn finite(name: &'static str, value: f32) -> Result<f32, FuzzyError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(FuzzyError::NotFinite { name, value })
    }
}

impl Trapezoid {
    /// Builds `<a, b, c, d>`; every point finite and `a <= b <= c <= d`.
    pub fn new(a: f32, b: f32, c: f32, d: f32) -> Result<Self, FuzzyError> {
        finite("a", a)?;
        finite("b", b)?;
        finite("c", c)?;
        finite("d", d)?;
        if a <= b && b <= c && c <= d {
            Ok(Self { a, b, c, d })
        } else {
            Err(FuzzyError::Unordered { a, b, c, d })
        }
    }

    /// The label of a gene `b` (Fig. 6): the right shoulder `<b - prec, b, max, max>` on a
    /// universe whose largest value is `max`. When `b > max` (a value larger than any seen)
    /// the shoulder is `<b - prec, b, b, b>`.
    pub fn right_shoulder(b: f32, prec: f32, max: f32) -> Result<Self, FuzzyError> {
        finite("b", b)?;
        finite("prec", prec)?;
        finite("max", max)?;
        if prec < 0.0 {
            return Err(FuzzyError::NegativePrecision(prec));
        }
        let top = max.max(b);
        Self::new(b - prec, b, top, top)
    }

    /// The crisp singleton `<x, x, x, x>`.
    pub fn singleton(x: f32) -> Result<Self, FuzzyError> {
        Self::new(x, x, x, x)
    }

    /// The rising side at `x`: 0 up to `a`, linear to 1 at `b`, 1 from `b` on (a crisp step
    /// at `a` when `a == b`); NaN gives 0. Branch-free on `x` (selects only), and the slope's
    /// reciprocal is loop-invariant, so evaluating a row of cells costs no division per cell.
    #[inline]
    fn rise(&self, x: f32) -> f32 {
        if self.a < self.b {
            let r = ((x - self.a) * (1.0 / (self.b - self.a))).clamp(0.0, 1.0);
            // Both compares are false for NaN: 0.
            if x >= self.b {
                1.0
            } else if x > self.a {
                r
            } else {
                0.0
            }
        } else {
            f32::from(x >= self.a)
        }
    }

    /// The falling side at `x`: 1 up to `c`, linear to 0 at `d`, 0 beyond (a crisp step at
    /// `d` when `c == d`); NaN gives 0. Branch-free on `x`.
    #[inline]
    fn fall(&self, x: f32) -> f32 {
        if self.c < self.d {
            let r = ((self.d - x) * (1.0 / (self.d - self.c))).clamp(0.0, 1.0);
            if x <= self.c {
                1.0
            } else if x < self.d {
                r
            } else {
                0.0
            }
        } else {
            f32::from(x <= self.d)
        }
    }

    /// Degree of membership of `x`, in `[0, 1]` (0 for NaN): the smaller of the rising and
    /// the falling side.
    #[inline]
    pub fn membership(&self, x: f32) -> f32 {
        self.rise(x).min(self.fall(x))
    }

    /// Degree of `x` under a linguistic label or quantifier whose universe tops out at `d`:
    /// a value beyond the universe counts as its top (`mu(min(x, d))`), so a right shoulder
    /// (`c == d`) keeps degree 1 beyond `d` (a gap wider than any seen in training is still
    /// "big"). Used for `big_gap`, `high_new`, `Q_s`, `Q_t` and `high_beams`; for a right
    /// shoulder it never decreases as `x` grows. NaN gives 0.
    #[inline]
    pub fn label(&self, x: f32) -> f32 {
        if self.c == self.d {
            // mu(min(x, d)): the falling side is 1 up to d, and the rising side is 1 from
            // b <= d on, so only the rising side remains.
            self.rise(x)
        } else {
            // Beyond d both mu(x) and mu(d) are 0.
            self.membership(x)
        }
    }

    /// `true` when `c == d` (no falling side): a "high" / "big" / "at least" label.
    pub fn is_right_shoulder(&self) -> bool {
        self.c == self.d
    }

    /// First point (degree 0 to its left).
    pub fn a(&self) -> f32 {
        self.a
    }

    /// Second point (degree 1 from it).
    pub fn b(&self) -> f32 {
        self.b
    }

    /// Third point (degree 1 up to it).
    pub fn c(&self) -> f32 {
        self.c
    }

    /// Fourth point (degree 0 to its right).
    pub fn d(&self) -> f32 {
        self.d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn t(a: f32, b: f32, c: f32, d: f32) -> Trapezoid {
        Trapezoid::new(a, b, c, d).unwrap()
    }

    fn close(x: f32, y: f32) -> bool {
        (x - y).abs() < 1e-6
    }

    #[test]
    fn normal_trapezoid_by_hand() {
        let s = t(1.0, 2.0, 4.0, 8.0);
        assert_eq!(s.membership(0.5), 0.0);
        assert_eq!(s.membership(1.0), 0.0);
        assert!(close(s.membership(1.25), 0.25));
        assert!(close(s.membership(1.5), 0.5));
        assert_eq!(s.membership(2.0), 1.0);
        assert_eq!(s.membership(3.0), 1.0);
        assert_eq!(s.membership(4.0), 1.0);
        assert!(close(s.membership(5.0), 0.75));
        assert!(close(s.membership(7.0), 0.25));
        assert_eq!(s.membership(8.0), 0.0);
        assert_eq!(s.membership(9.0), 0.0);
        assert_eq!(s.membership(f32::NAN), 0.0);
    }

    #[test]
    fn left_shoulder_by_hand() {
        let s = t(0.0, 0.0, 0.5, 1.0);
        assert_eq!(s.membership(0.0), 1.0);
        assert_eq!(s.membership(0.5), 1.0);
        assert!(close(s.membership(0.75), 0.5));
        assert_eq!(s.membership(1.0), 0.0);
        // Closed below a, as a plain set and as a label.
        assert_eq!(s.membership(-0.1), 0.0);
        assert_eq!(s.label(-0.1), 0.0);
        assert!(close(s.label(0.75), 0.5));
        assert_eq!(s.label(2.0), 0.0);
    }

    #[test]
    fn right_shoulder_by_hand() {
        let s = Trapezoid::right_shoulder(0.31, 0.01, 1.2).unwrap();
        assert_eq!((s.a(), s.b(), s.c(), s.d()), (0.31 - 0.01, 0.31, 1.2, 1.2));
        assert!(s.is_right_shoulder());
        assert_eq!(s.membership(0.2), 0.0);
        assert!(close(s.membership(0.305), 0.5));
        assert_eq!(s.membership(0.31), 1.0);
        assert_eq!(s.membership(1.2), 1.0);
        // Beyond the universe: 0 as a plain set, 1 as a label.
        assert_eq!(s.membership(1.5), 0.0);
        assert_eq!(s.label(1.5), 1.0);
        assert_eq!(s.label(0.2), 0.0);
        // b over the universe: <b - prec, b, b, b>.
        let s = Trapezoid::right_shoulder(3.0, 1.0, 2.0).unwrap();
        assert_eq!((s.a(), s.b(), s.c(), s.d()), (2.0, 3.0, 3.0, 3.0));
        assert!(close(s.label(2.5), 0.5));
        assert_eq!(s.label(7.0), 1.0);
    }

    #[test]
    fn crisp_steps_by_hand() {
        // Crisp rise at 2 (a == b), crisp fall at 3 (c == d).
        let s = t(2.0, 2.0, 3.0, 3.0);
        assert_eq!(s.membership(1.999), 0.0);
        assert_eq!(s.membership(2.0), 1.0);
        assert_eq!(s.membership(3.0), 1.0);
        assert_eq!(s.membership(3.001), 0.0);
        // A right shoulder with a zero precision is a crisp threshold as a label.
        let s = Trapezoid::right_shoulder(3.0, 0.0, 10.0).unwrap();
        assert_eq!(s.label(2.999), 0.0);
        assert_eq!(s.label(3.0), 1.0);
        assert_eq!(s.label(30.0), 1.0);
    }

    #[test]
    fn singleton_by_hand() {
        let s = Trapezoid::singleton(4.0).unwrap();
        assert_eq!(s.membership(4.0), 1.0);
        assert_eq!(s.membership(3.0), 0.0);
        assert_eq!(s.membership(5.0), 0.0);
        assert_eq!(s.membership(4.0001), 0.0);
    }

    #[test]
    fn construction_is_validated() {
        assert!(matches!(
            Trapezoid::new(1.0, 0.5, 2.0, 3.0),
            Err(FuzzyError::Unordered { .. })
        ));
        assert!(matches!(
            Trapezoid::new(0.0, 0.0, 3.0, 2.0),
            Err(FuzzyError::Unordered { .. })
        ));
        assert!(matches!(
            Trapezoid::new(f32::NAN, 0.0, 1.0, 2.0),
            Err(FuzzyError::NotFinite { name: "a", .. })
        ));
        assert!(matches!(
            Trapezoid::new(0.0, 0.0, 1.0, f32::INFINITY),
            Err(FuzzyError::NotFinite { name: "d", .. })
        ));
        assert!(matches!(
            Trapezoid::right_shoulder(0.5, -0.01, 1.0),
            Err(FuzzyError::NegativePrecision(_))
        ));
        assert!(Trapezoid::right_shoulder(0.5, 0.01, f32::NAN).is_err());
    }

    #[test]
    fn serde_validates() {
        let s: Trapezoid = serde_json::from_str(r#"{"a":0,"b":1,"c":2,"d":3}"#).unwrap();
        assert_eq!(s, t(0.0, 1.0, 2.0, 3.0));
        assert_eq!(
            serde_json::to_string(&s).unwrap(),
            r#"{"a":0.0,"b":1.0,"c":2.0,"d":3.0}"#
        );
        assert!(serde_json::from_str::<Trapezoid>(r#"{"a":0,"b":3,"c":2,"d":3}"#).is_err());
        assert!(serde_json::from_str::<Trapezoid>(r#"{"a":0,"b":1,"c":2}"#).is_err());
    }

    fn trapezoid() -> impl Strategy<Value = Trapezoid> {
        prop::array::uniform4(-10.0f32..10.0).prop_map(|mut p| {
            p.sort_by(f32::total_cmp);
            t(p[0], p[1], p[2], p[3])
        })
    }

    proptest! {
        #[test]
        fn membership_is_a_degree(s in trapezoid(), x in -20.0f32..20.0) {
            let m = s.membership(x);
            prop_assert!((0.0..=1.0).contains(&m));
            let l = s.label(x);
            prop_assert!((0.0..=1.0).contains(&l));
        }

        #[test]
        fn right_shoulder_labels_never_decrease(
            b in -5.0f32..5.0, prec in 0.0f32..1.0, max in -5.0f32..5.0,
            x in -10.0f32..10.0, dx in 0.0f32..10.0,
        ) {
            let s = Trapezoid::right_shoulder(b, prec, max).unwrap();
            prop_assert!(s.label(x + dx) >= s.label(x));
        }
    }
}
