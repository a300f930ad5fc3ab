//! Laser scans, laser mountings and robot poses: the types every crate shares.
//!
//! Invalid readings follow ROS REP 117: NaN is an error reading, a range below `range_min` is
//! invalid, `+inf` or a range at or beyond `range_max` is "no return". None of them marks an
//! obstacle.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A rigid 2D pose: position in metres and heading in radians.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
    /// Heading in radians (counter-clockwise from +x).
    pub theta: f64,
}

impl Pose2 {
    /// Creates a pose.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// Maps a point given in this pose's frame into the parent frame.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// Maps a point given in the parent frame into this pose's frame.
    pub fn inverse_transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// Composes `self * other`: `other` is expressed in this pose's frame.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let [x, y] = self.transform_point([other.x, other.y]);
        Pose2::new(x, y, normalize_angle(self.theta + other.theta))
    }

    /// The inverse pose.
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            -c * self.x - s * self.y,
            s * self.x - c * self.y,
            normalize_angle(-self.theta),
        )
    }
}

/// Wraps an angle into `(-pi, pi]`.
pub fn normalize_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

/// Where a laser sits on the robot, in the robot's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserMount {
    /// Forward offset from the robot's reference point, metres.
    pub x: f64,
    /// Leftward offset, metres.
    pub y: f64,
    /// Heading of the laser's x axis relative to the robot's, radians.
    pub yaw: f64,
    /// Height of the scan plane above the floor, metres.
    pub height: f64,
}

impl LaserMount {
    /// The mounting as a pose in the robot's frame.
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x, self.y, self.yaw)
    }
}

/// What one range reading means (ROS REP 117).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reading {
    /// A valid return at this range (metres).
    Hit(f32),
    /// No return within range (`+inf` or `>= range_max`): the beam saw free space up to max range.
    NoReturn,
    /// An error reading (NaN), a range below `range_min`, or a range `<= 0`: tells nothing.
    Invalid,
}

/// What a reading below `range_min` means: a scanner's error value. REP 117 reads it as
/// invalid; many drivers (the Hokuyo UHG-08LX of leg_tracker's recordings) report 0 or a few
/// millimetres where a beam got no usable echo, most often looking into open space or at a dark
/// or shiny surface, and the robot's own body blocks whole sectors at the ends of a wide field
/// of view. Only finite readings in `[0, range_min)` are error values: NaN, infinities and
/// negative ranges keep their REP 117 meaning.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorValues {
    /// Tells nothing (REP 117's invalid reading): neither an obstacle nor free space.
    Unknown,
    /// No usable echo: free space along the beam, as a no return.
    NoReturn,
    /// Decided from the scan (default): a run of error values that reaches an end of the field
    /// of view is the robot's body or the scanner's mount blocking those beams (unknown); every
    /// other error value is a beam with no usable echo (no return).
    #[default]
    Auto,
}

impl ErrorValues {
    /// The name as written in scenario files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorValues::Unknown => "unknown",
            ErrorValues::NoReturn => "no-return",
            ErrorValues::Auto => "auto",
        }
    }

    /// `scan` with its error values written as this meaning reads them: those that mean no
    /// return become `+inf` (REP 117's no return), the others stay as they are (invalid).
    /// `None` when nothing changes, so callers keep the scan they have.
    pub fn apply(self, scan: &LaserScan) -> Option<LaserScan> {
        if self == ErrorValues::Unknown {
            return None;
        }
        let is_error = |r: f32| is_error_value(r, scan.range_min);
        if !scan.ranges.iter().any(|&r| is_error(r)) {
            return None;
        }
        let n = scan.ranges.len();
        let mut out = scan.clone();
        let mut i = 0;
        while i < n {
            if !is_error(scan.ranges[i]) {
                i += 1;
                continue;
            }
            let start = i;
            while i < n && is_error(scan.ranges[i]) {
                i += 1;
            }
            let blocked = self == ErrorValues::Auto && (start == 0 || i == n);
            if !blocked {
                out.ranges[start..i].fill(f32::INFINITY);
            }
        }
        Some(out)
    }
}

/// Whether `r` is a scanner's error value (see [`ErrorValues`]): finite, `>= 0`, and below
/// `range_min` (or exactly 0, which is never a range).
pub fn is_error_value(r: f32, range_min: f32) -> bool {
    r.is_finite() && r >= 0.0 && (r < range_min || r == 0.0)
}

/// One scan of one laser, in the laser's own frame (x forward, y left).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Index of the laser in the rig (0 = front).
    pub laser: usize,
    /// Time of the scan, seconds.
    pub timestamp: f64,
    /// Bearing of the first beam, radians.
    pub angle_min: f64,
    /// Angle between consecutive beams, radians (> 0).
    pub angle_increment: f64,
    /// Smallest valid range, metres.
    pub range_min: f32,
    /// Largest range; a reading at or beyond it is "no return".
    pub range_max: f32,
    /// One range per beam, metres.
    pub ranges: Vec<f32>,
}

/// Why a scan was rejected.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScanError {
    /// The scan has no beams.
    #[error("scan has no beams")]
    Empty,
    /// The number of ranges does not match the field of view and resolution.
    #[error("scan has {got} ranges but its field of view and resolution need {expected}")]
    CountMismatch {
        /// Beams the geometry implies.
        expected: usize,
        /// Ranges present.
        got: usize,
    },
    /// A geometric parameter is not finite or out of range.
    #[error("invalid scan parameter {field}: {value}")]
    BadParameter {
        /// The parameter's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

impl LaserScan {
    /// Builds a scan from a field of view (first to last beam, radians) and checks that the
    /// number of ranges is `round(fov / increment) + 1`.
    #[allow(clippy::too_many_arguments)]
    pub fn from_fov(
        laser: usize,
        timestamp: f64,
        angle_min: f64,
        fov: f64,
        angle_increment: f64,
        range_min: f32,
        range_max: f32,
        ranges: Vec<f32>,
    ) -> Result<Self, ScanError> {
        if !(fov.is_finite() && fov > 0.0) {
            return Err(ScanError::BadParameter {
                field: "fov",
                value: fov,
            });
        }
        if !(angle_increment.is_finite() && angle_increment > 0.0) {
            return Err(ScanError::BadParameter {
                field: "angle_increment",
                value: angle_increment,
            });
        }
        // Counted in f64 first: a huge fov over a tiny increment must be a mismatch, not an
        // integer overflow. No real laser has anywhere near 2^24 beams.
        let steps = (fov / angle_increment).round();
        if steps > (1u64 << 24) as f64 {
            return Err(ScanError::BadParameter {
                field: "fov",
                value: fov,
            });
        }
        let expected = steps as usize + 1;
        // Some drivers report fov as n * increment rather than (n - 1) * increment.
        let alt = steps as usize;
        if ranges.len() != expected && ranges.len() != alt {
            return Err(ScanError::CountMismatch {
                expected,
                got: ranges.len(),
            });
        }
        let scan = Self {
            laser,
            timestamp,
            angle_min,
            angle_increment,
            range_min,
            range_max,
            ranges,
        };
        scan.validate()?;
        Ok(scan)
    }

    /// Checks the scan's parameters (finite, positive increment and range_max, at least one beam).
    pub fn validate(&self) -> Result<(), ScanError> {
        if self.ranges.is_empty() {
            return Err(ScanError::Empty);
        }
        let checks: [(&'static str, f64, bool); 4] = [
            ("angle_min", self.angle_min, self.angle_min.is_finite()),
            (
                "angle_increment",
                self.angle_increment,
                self.angle_increment.is_finite() && self.angle_increment > 0.0,
            ),
            (
                "range_min",
                self.range_min as f64,
                self.range_min.is_finite() && self.range_min >= 0.0,
            ),
            (
                "range_max",
                self.range_max as f64,
                self.range_max.is_finite() && self.range_max > self.range_min,
            ),
        ];
        for (field, value, ok) in checks {
            if !ok {
                return Err(ScanError::BadParameter { field, value });
            }
        }
        Ok(())
    }

    /// Bearing of beam `i` in the laser's frame, radians.
    pub fn angle(&self, i: usize) -> f64 {
        self.angle_min + i as f64 * self.angle_increment
    }

    /// The meaning of beam `i`'s range (REP 117).
    pub fn reading(&self, i: usize) -> Reading {
        classify_range(self.ranges[i], self.range_min, self.range_max)
    }
}

/// REP 117 classification of one range.
pub fn classify_range(r: f32, range_min: f32, range_max: f32) -> Reading {
    if r.is_nan() {
        Reading::Invalid
    } else if r >= range_max {
        Reading::NoReturn
    } else if r < range_min || r <= 0.0 {
        // A zero range is invalid even when `range_min` is 0: it never marks an obstacle.
        Reading::Invalid
    } else {
        Reading::Hit(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan_of(ranges: Vec<f32>) -> LaserScan {
        LaserScan {
            laser: 0,
            timestamp: 0.0,
            angle_min: -1.0,
            angle_increment: 0.1,
            range_min: 0.03,
            range_max: 10.0,
            ranges,
        }
    }

    #[test]
    fn error_values_mean_what_the_setting_says() {
        // Beams 0-1: a run at the start of the field of view (the robot's body); beam 3: an
        // error value between hits (0.01 m); beams 5-6: zeros before the last hit; NaN, -inf
        // and a negative range keep their REP 117 meaning.
        let inf = f32::INFINITY;
        let raw = vec![
            0.0,
            0.0,
            2.0,
            0.01,
            2.5,
            0.0,
            0.0,
            f32::NAN,
            -inf,
            -1.0,
            3.0,
        ];
        let s = scan_of(raw.clone());
        assert_eq!(ErrorValues::Unknown.apply(&s), None);
        let auto = ErrorValues::Auto.apply(&s).unwrap().ranges;
        let want = [0.0, 0.0, 2.0, inf, 2.5, inf, inf];
        assert_eq!(&auto[..7], &want);
        assert!(auto[7].is_nan() && auto[8] == -inf && auto[9] == -1.0 && auto[10] == 3.0);
        let no_return = ErrorValues::NoReturn.apply(&s).unwrap().ranges;
        assert_eq!(&no_return[..7], &[inf, inf, 2.0, inf, 2.5, inf, inf]);
        // A run that reaches the last beam is blocked too; a scan without error values is
        // left alone.
        let end = ErrorValues::Auto
            .apply(&scan_of(vec![1.0, 0.0, 1.0, 0.005, 0.0]))
            .unwrap();
        assert_eq!(end.ranges, vec![1.0, inf, 1.0, 0.005, 0.0]);
        assert_eq!(
            ErrorValues::Auto.apply(&scan_of(vec![1.0, 11.0, f32::NAN])),
            None
        );
        // As read: the no-return beams are no return, the blocked ones invalid.
        assert_eq!(end.reading(1), Reading::NoReturn);
        assert_eq!(end.reading(3), Reading::Invalid);
    }

    #[test]
    fn pose_compose_and_inverse() {
        let a = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let p = a.transform_point([1.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 3.0).abs() < 1e-12);
        let back = a.inverse_transform_point(p);
        assert!((back[0] - 1.0).abs() < 1e-12 && back[1].abs() < 1e-12);
        let id = a.compose(&a.inverse());
        assert!(id.x.abs() < 1e-12 && id.y.abs() < 1e-12 && id.theta.abs() < 1e-12);
    }

    #[test]
    fn rep117_classification() {
        assert_eq!(classify_range(f32::NAN, 0.03, 8.0), Reading::Invalid);
        assert_eq!(classify_range(f32::INFINITY, 0.03, 8.0), Reading::NoReturn);
        assert_eq!(classify_range(8.0, 0.03, 8.0), Reading::NoReturn);
        assert_eq!(classify_range(0.0, 0.03, 8.0), Reading::Invalid);
        assert_eq!(classify_range(-1.0, 0.03, 8.0), Reading::Invalid);
        assert_eq!(
            classify_range(f32::NEG_INFINITY, 0.03, 8.0),
            Reading::Invalid
        );
        assert_eq!(classify_range(2.5, 0.03, 8.0), Reading::Hit(2.5));
        // range_min = 0 does not make a zero range a return.
        assert_eq!(classify_range(0.0, 0.0, 8.0), Reading::Invalid);
        assert_eq!(classify_range(-0.0, 0.0, 8.0), Reading::Invalid);
        assert_eq!(classify_range(0.01, 0.0, 8.0), Reading::Hit(0.01));
    }

    #[test]
    fn absurd_fov_is_an_error_not_an_overflow() {
        let r = LaserScan::from_fov(0, 0.0, 0.0, 1e300, 1e-6, 0.0, 8.0, vec![1.0; 3]);
        assert!(matches!(
            r,
            Err(ScanError::BadParameter { field: "fov", .. })
        ));
    }

    #[test]
    fn count_mismatch_is_rejected() {
        let inc = 0.5f64.to_radians();
        let fov = std::f64::consts::PI;
        assert!(
            LaserScan::from_fov(0, 0.0, -fov / 2.0, fov, inc, 0.0, 8.0, vec![1.0; 361]).is_ok()
        );
        assert_eq!(
            LaserScan::from_fov(0, 0.0, -fov / 2.0, fov, inc, 0.0, 8.0, vec![1.0; 300]),
            Err(ScanError::CountMismatch {
                expected: 361,
                got: 300
            })
        );
    }
}
