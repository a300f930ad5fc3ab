//! CARMEN log files read: `ODOM`, `ROBOTLASER1..`, `TRUEPOS` (and the old `FLASER` /
//! `RLASER`) in CARMEN's field order, into a [`LaserLog`] (written by
//! [`crate::formats::carmen`]).
//!
//! ```text
//! ODOM x y theta tv rv accel timestamp hostname logger_timestamp
//! TRUEPOS true_x true_y true_theta odom_x odom_y odom_theta timestamp hostname logger_timestamp
//! ROBOTLASERk laser_type start_angle fov angular_res max_range accuracy remission_mode
//!             num_readings [range]*num_readings num_remissions [remission]*num_remissions
//!             laser_x laser_y laser_theta robot_x robot_y robot_theta
//!             tv rv forward_safety_dist side_safety_dist turn_axis timestamp hostname logger_timestamp
//! FLASER / RLASER num_readings [range]* x y theta odom_x odom_y odom_theta timestamp hostname logger_timestamp
//! ```
//!
//! **Which laser**: the digit of `ROBOTLASERk` is CARMEN's laser id, `k = rig index + 1`:
//! `ROBOTLASER1` is the front laser (rig 0), `ROBOTLASER2` the rear one (rig 1), and so on
//! (CARMEN's own convention: laser 1 front, laser 2 rear). `FLASER` is laser 0, `RLASER`
//! laser 1 (180 degrees, angles implied).
//!
//! Poses of `ROBOTLASERk` are in the odometry frame: the laser's pose, then the robot's.
//! Numbers are written in Rust's shortest round-trip form, so a log read back gives exactly the
//! values written. CARMEN has no minimum range: the reader takes it from [`ReadOptions`]
//! (default 0.03 m, below which readings are invalid, REP 117); a range at or beyond
//! `max_range` is "no return".
//!
//! Comment lines (`#`), blank lines and unknown message types are skipped and counted
//! ([`LaserLog::skipped_summary`]); a malformed known line is an error naming the file, the
//! line and the field.

use std::path::Path;

use qftr_core::scan::{LaserScan, Pose2};
use thiserror::Error;

use crate::recordings::log::{LaserLog, LaserMessage, OdomMessage, TruePosMessage};

/// Default minimum valid range of logs that do not say (metres).
pub const DEFAULT_RANGE_MIN: f32 = 0.03;
/// Most readings a scan line may have (a garbled count must not allocate gigabytes).
pub const MAX_READINGS: usize = 100_000;

/// Why a CARMEN log could not be read.
#[derive(Debug, Error)]
pub enum CarmenError {
    /// The file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line of a known message type is malformed.
    #[error("{file}:{line}: {message} field `{field}`: {reason}")]
    Malformed {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// The message type (`ROBOTLASER1`, ...).
        message: String,
        /// The field at fault (`num_readings`, `range[12]`, ...).
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// Settings of the reader.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Minimum valid range of laser `i` (`range_min[i]`), for the lasers listed.
    pub range_min: Vec<f32>,
    /// Minimum valid range of the other lasers.
    pub default_range_min: f32,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            range_min: Vec::new(),
            default_range_min: DEFAULT_RANGE_MIN,
        }
    }
}

/// Reads a CARMEN log with the default options.
pub fn read_log(path: &Path) -> Result<LaserLog, CarmenError> {
    read_log_with(path, &ReadOptions::default())
}

/// Reads a CARMEN log.
pub fn read_log_with(path: &Path, opts: &ReadOptions) -> Result<LaserLog, CarmenError> {
    let file = path.display().to_string();
    let text = std::fs::read(path).map_err(|source| CarmenError::Io {
        file: file.clone(),
        source,
    })?;
    let text = String::from_utf8_lossy(&text);
    parse_log(&text, &file, opts)
}

struct Fields<'a> {
    toks: Vec<&'a str>,
    pos: usize,
    file: &'a str,
    line: usize,
    message: &'a str,
}

impl<'a> Fields<'a> {
    fn err(&self, field: &str, reason: String) -> CarmenError {
        CarmenError::Malformed {
            file: self.file.to_string(),
            line: self.line,
            message: self.message.to_string(),
            field: field.to_string(),
            reason,
        }
    }

    fn next(&mut self, field: &str) -> Result<&'a str, CarmenError> {
        let t = self.toks.get(self.pos).copied().ok_or_else(|| {
            self.err(
                field,
                format!(
                    "the line ends after {} fields (truncated?)",
                    self.toks.len()
                ),
            )
        })?;
        self.pos += 1;
        Ok(t)
    }

    fn number<T: std::str::FromStr>(&mut self, field: &str) -> Result<T, CarmenError> {
        let t = self.next(field)?;
        t.parse::<T>()
            .map_err(|_| self.err(field, format!("expected a number, got `{t}`")))
    }

    fn f64(&mut self, field: &str) -> Result<f64, CarmenError> {
        self.number(field)
    }

    fn finite(&mut self, field: &str) -> Result<f64, CarmenError> {
        let v = self.f64(field)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be finite, got {v}")))
        }
    }

    fn f32(&mut self, field: &str) -> Result<f32, CarmenError> {
        self.number(field)
    }

    fn count(&mut self, field: &str) -> Result<usize, CarmenError> {
        let t = self.next(field)?;
        let n: usize = t
            .parse()
            .map_err(|_| self.err(field, format!("expected a count, got `{t}`")))?;
        if n > MAX_READINGS {
            return Err(self.err(field, format!("{n} is more than {MAX_READINGS}")));
        }
        let left = self.toks.len() - self.pos;
        if n > left {
            return Err(self.err(
                field,
                format!("says {n} values but only {left} fields follow (truncated?)"),
            ));
        }
        Ok(n)
    }

    fn pose(&mut self, prefix: &str) -> Result<Pose2, CarmenError> {
        Ok(Pose2::new(
            self.finite(&format!("{prefix}x"))?,
            self.finite(&format!("{prefix}y"))?,
            self.finite(&format!("{prefix}theta"))?,
        ))
    }

    fn ranges(&mut self, n: usize) -> Result<Vec<f32>, CarmenError> {
        (0..n).map(|i| self.f32(&format!("range[{i}]"))).collect()
    }

    /// `timestamp hostname logger_timestamp`: the timestamp, the rest tolerated if missing.
    fn timestamp(&mut self) -> Result<f64, CarmenError> {
        self.finite("timestamp")
    }
}

/// What a laser line (`ROBOTLASERk`, `FLASER`, `RLASER`) says, whatever its kind.
struct LaserLine {
    laser: usize,
    timestamp: f64,
    start_angle: f64,
    fov: f64,
    res: f64,
    max_range: f32,
    ranges: Vec<f32>,
    laser_pose: Pose2,
    robot_pose: Pose2,
    tv: f64,
    rv: f64,
}

impl LaserLine {
    /// The message of the line `f` read, its scan's readings below `range_min` invalid; a
    /// geometry [`LaserScan::from_fov`] refuses is an error at `num_readings`.
    fn message(self, f: &Fields, range_min: f32) -> Result<LaserMessage, CarmenError> {
        let scan = LaserScan::from_fov(
            self.laser,
            self.timestamp,
            self.start_angle,
            self.fov,
            self.res,
            range_min,
            self.max_range,
            self.ranges,
        )
        .map_err(|e| f.err("num_readings", e.to_string()))?;
        Ok(LaserMessage {
            laser: self.laser,
            scan,
            laser_pose: self.laser_pose,
            robot_pose: self.robot_pose,
            tv: self.tv,
            rv: self.rv,
            line: f.line,
        })
    }
}

/// Parses the text of a CARMEN log (`file` names it in errors).
pub fn parse_log(text: &str, file: &str, opts: &ReadOptions) -> Result<LaserLog, CarmenError> {
    let mut log = LaserLog::default();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            log.comments += 1;
            continue;
        }
        let toks: Vec<&str> = trimmed.split_ascii_whitespace().collect();
        let message = toks[0];
        let mut f = Fields {
            toks: toks.clone(),
            pos: 1,
            file,
            line,
            message,
        };
        let range_min = |laser: usize| {
            opts.range_min
                .get(laser)
                .copied()
                .unwrap_or(opts.default_range_min)
        };
        if let Some(digits) = message.strip_prefix("ROBOTLASER") {
            let Some(id) = digits.parse::<usize>().ok().filter(|&k| k >= 1) else {
                *log.skipped.entry(message.to_string()).or_default() += 1;
                continue;
            };
            let laser = id - 1;
            let _laser_type = f.next("laser_type")?;
            let start_angle = f.finite("start_angle")?;
            let fov = f.finite("fov")?;
            let res = f.finite("angular_res")?;
            let max_range = f.f32("max_range")?;
            let _accuracy = f.f64("accuracy")?;
            let _remission_mode = f.next("remission_mode")?;
            let n = f.count("num_readings")?;
            let ranges = f.ranges(n)?;
            let n_rem = f.count("num_remissions")?;
            for k in 0..n_rem {
                f.f64(&format!("remission[{k}]"))?;
            }
            let laser_pose = f.pose("laser_")?;
            let robot_pose = f.pose("robot_")?;
            let tv = f.f64("tv")?;
            let rv = f.f64("rv")?;
            let _fwd = f.f64("forward_safety_dist")?;
            let _side = f.f64("side_safety_dist")?;
            let _turn = f.f64("turn_axis")?;
            let timestamp = f.timestamp()?;
            let said = LaserLine {
                laser,
                timestamp,
                start_angle,
                fov,
                res,
                max_range,
                ranges,
                laser_pose,
                robot_pose,
                tv,
                rv,
            };
            log.lasers.push(said.message(&f, range_min(laser))?);
        } else if message == "FLASER" || message == "RLASER" {
            let laser = usize::from(message == "RLASER");
            let n = f.count("num_readings")?;
            if n < 2 {
                return Err(f.err("num_readings", format!("{n} readings: at least 2 needed")));
            }
            let ranges = f.ranges(n)?;
            let laser_pose = f.pose("")?;
            let robot_pose = f.pose("odom_")?;
            let timestamp = f.timestamp()?;
            let pi = std::f64::consts::PI;
            // Old CARMEN logs carry no angles or maximum range: 180 degrees, 8 m (SICK LMS).
            let said = LaserLine {
                laser,
                timestamp,
                start_angle: -pi / 2.0,
                fov: pi,
                res: pi / (n - 1) as f64,
                max_range: 8.0,
                ranges,
                laser_pose,
                robot_pose,
                tv: 0.0,
                rv: 0.0,
            };
            log.lasers.push(said.message(&f, range_min(laser))?);
        } else if message == "ODOM" {
            let pose = f.pose("")?;
            let tv = f.f64("tv")?;
            let rv = f.f64("rv")?;
            let accel = f.f64("accel")?;
            let timestamp = f.timestamp()?;
            log.odom.push(OdomMessage {
                pose,
                tv,
                rv,
                accel,
                timestamp,
                line,
            });
        } else if message == "TRUEPOS" {
            let true_pose = f.pose("true_")?;
            let odom_pose = f.pose("odom_")?;
            let timestamp = f.timestamp()?;
            log.truepos.push(TruePosMessage {
                true_pose,
                odom_pose,
                timestamp,
                line,
            });
        } else {
            *log.skipped.entry(message.to_string()).or_default() += 1;
        }
    }
    Ok(log)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::formats::carmen::CarmenWriter;

    /// A scan of `laser` at `t` with 0.5-degree beams centred on the heading, 0.02-8 m.
    pub(crate) fn scan(laser: usize, t: f64, ranges: Vec<f32>) -> LaserScan {
        let inc = 0.5f64.to_radians();
        let n = ranges.len();
        LaserScan::from_fov(
            laser,
            t,
            -inc * (n - 1) as f64 / 2.0,
            inc * (n - 1) as f64,
            inc,
            0.02,
            8.0,
            ranges,
        )
        .unwrap()
    }

    proptest::proptest! {
        #[test]
        fn any_line_parses_or_names_its_line(line in "(ODOM|TRUEPOS|ROBOTLASER1|FLASER|X)( [-0-9.naif]{1,6}){0,30}") {
            let text = format!("# header\n{line}\n");
            match parse_log(&text, "f.clf", &ReadOptions::default()) {
                Ok(log) => proptest::prop_assert!(log.lasers.len() + log.odom.len() + log.truepos.len() + log.skipped_total() == 1),
                Err(e) => proptest::prop_assert!(e.to_string().starts_with("f.clf:2:"), "{}", e),
            }
        }
    }

    #[test]
    fn unknown_types_and_comments_are_counted() {
        let text =
            "# hi\n\nPARAM robot_width 0.5\nNMEAGGA 1 2 3\nPARAM x 1\nODOM 1 2 3 0 0 0 5.0 h 5.0\n";
        let log = parse_log(text, "t.clf", &ReadOptions::default()).unwrap();
        assert_eq!(log.comments, 2);
        assert_eq!(log.skipped_total(), 3);
        assert_eq!(log.skipped["PARAM"], 2);
        assert!(log.skipped_summary().unwrap().contains("PARAM x2"));
        assert_eq!(log.odom.len(), 1);
    }

    #[test]
    fn malformed_lines_name_file_line_and_field() {
        let good = {
            let mut w = CarmenWriter::new(Vec::new());
            w.robot_laser(
                &scan(0, 1.0, vec![1.0, 2.0, 3.0]),
                Pose2::default(),
                Pose2::default(),
                0.01,
                0.0,
                0.0,
            )
            .unwrap();
            String::from_utf8(w.into_inner().unwrap()).unwrap()
        };
        let toks: Vec<&str> = good.split_whitespace().collect();
        let truncated = toks[..10].join(" ");
        let garbled = good.replacen(" 2 ", " 2x ", 1);
        let cases = [
            (format!("# c\n{truncated}\n"), 2, "truncated"),
            (format!("\n\n{garbled}"), 3, "range[1]"),
            ("ODOM 1 2\n".to_string(), 1, "`theta`"),
            ("ODOM 1 2 nan 0 0 0 1 h 1\n".to_string(), 1, "`theta`"),
            (
                "ROBOTLASER1 0 -1.5 3 0.5 8 0.01 0 99999999999\n".to_string(),
                1,
                "num_readings",
            ),
            (
                "ROBOTLASER1 0 -1.5 3 0.5 8 0.01 0 4 1 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 1 h 1\n"
                    .to_string(),
                1,
                "num_readings",
            ),
            ("TRUEPOS 1 2 3 4 5 6\n".to_string(), 1, "timestamp"),
        ];
        for (text, line, field) in cases {
            let e = parse_log(&text, "bad.clf", &ReadOptions::default())
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("bad.clf:{line}:")) && e.contains(field),
                "{text:?} => {e}"
            );
        }
    }

    #[test]
    fn rep117_readings_survive_the_round_trip() {
        use qftr_core::scan::Reading;
        let s = scan(0, 0.0, vec![f32::NAN, 0.0, 8.0, f32::INFINITY, 3.0]);
        let mut w = CarmenWriter::new(Vec::new());
        w.robot_laser(&s, Pose2::default(), Pose2::default(), 0.0, 0.0, 0.0)
            .unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let log = parse_log(&text, "t", &ReadOptions::default()).unwrap();
        let r = &log.lasers[0].scan;
        assert_eq!(r.reading(0), Reading::Invalid);
        assert_eq!(r.reading(1), Reading::Invalid);
        assert_eq!(r.reading(2), Reading::NoReturn);
        assert_eq!(r.reading(3), Reading::NoReturn);
        assert_eq!(r.reading(4), Reading::Hit(3.0));
    }

    #[test]
    fn the_real_log_loads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/data/real/leigh-moving-1/scans.clf");
        let log = read_log(&path).unwrap();
        assert_eq!(log.lasers.len(), 873);
        assert!(
            log.lasers
                .iter()
                .all(|m| m.scan.ranges.len() == 768 && m.laser == 0)
        );
        assert_eq!(log.odom.len(), 11554);
        assert_eq!(log.comments, 2);
        assert_eq!(log.skipped_total(), 0);
        assert_eq!(log.instants().len(), 873);
        let s = &log.lasers[0].scan;
        assert!((s.angle_min + 2.356194).abs() < 1e-9);
        assert_eq!(s.range_max, 11.0);
    }
}
