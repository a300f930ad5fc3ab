//! CARMEN logs written: `ODOM`, `TRUEPOS` and `ROBOTLASERk` lines in CARMEN's field order (the
//! layout is in [`crate::recordings::carmen`], which reads them back), every number in Rust's
//! shortest round-trip form so that a log read back gives exactly the values written.
//!
//! The numbers are found by zmij's shortest-digit search (the one serde_json uses), several
//! times faster than the standard library's: a simulated second of a ROS map writes 7,200
//! ranges. Where two shortest decimals lie equally near a value, zmij writes the even one and
//! `Display` may write the other (3.0976562 for the f32 3.09765625, where `Display` writes
//! 3.0976563); both read back as the value.

use std::fmt::Display;
use std::io::Write;

use qftr_core::scan::{LaserScan, Pose2};

/// Hostname written in every line.
pub const HOSTNAME: &str = "qftr";

/// Writes CARMEN lines; numbers in shortest round-trip form.
pub struct CarmenWriter<W: Write> {
    out: W,
    /// The line being built, kept between lines.
    line: String,
}

/// A line being built: fields joined by single spaces.
struct Line<'a> {
    s: &'a mut String,
    buf: zmij::Buffer,
}

impl<'a> Line<'a> {
    /// Starts the line `head` in `s` (emptied).
    fn new(s: &'a mut String, head: &str) -> Self {
        s.clear();
        s.push_str(head);
        Line {
            s,
            buf: zmij::Buffer::new(),
        }
    }

    /// Appends `text` as it is.
    fn text(&mut self, text: &str) {
        self.s.push_str(text);
    }

    /// Appends ` n`.
    fn int(&mut self, n: usize) {
        self.s.push(' ');
        self.s.push_str(itoa::Buffer::new().format(n));
    }

    /// Appends ` x` ([`push_shortest`]).
    fn num<F: zmij::Float + Display + Copy>(&mut self, x: F) {
        self.s.push(' ');
        push_shortest(self.s, x, &mut self.buf);
    }

    /// Appends the line's end: ` t hostname t`.
    fn stamp(&mut self, t: f64) {
        self.num(t);
        self.s.push(' ');
        self.s.push_str(HOSTNAME);
        self.num(t);
    }
}

/// Appends `x` to `s` as the shortest decimal that reads back as `x`, in `Display`'s notation:
/// zmij's fixed notation with a whole number's `.0` dropped; where zmij would write an exponent
/// (beyond 1e16 or below 1e-5, rare in a log) `Display` itself. NaN and the infinities as
/// `Display` writes them.
pub fn push_shortest<F: zmij::Float + Display + Copy>(
    s: &mut String,
    x: F,
    buf: &mut zmij::Buffer,
) {
    let t = buf.format(x);
    if t.contains('e') {
        use std::fmt::Write as _;
        let _ = write!(s, "{x}");
    } else {
        s.push_str(t.strip_suffix(".0").unwrap_or(t));
    }
}

impl<W: Write> CarmenWriter<W> {
    /// Wraps `out`.
    pub fn new(out: W) -> Self {
        Self {
            out,
            line: String::new(),
        }
    }

    /// Writes a `# ...` comment line.
    pub fn comment(&mut self, text: &str) -> std::io::Result<()> {
        for l in text.lines() {
            writeln!(self.out, "# {l}")?;
        }
        Ok(())
    }

    /// Writes an `ODOM` line.
    pub fn odom(&mut self, pose: Pose2, tv: f64, rv: f64, timestamp: f64) -> std::io::Result<()> {
        let mut l = Line::new(&mut self.line, "ODOM");
        for x in [pose.x, pose.y, pose.theta, tv, rv] {
            l.num(x);
        }
        l.text(" 0");
        l.stamp(timestamp);
        self.emit()
    }

    /// Writes a `TRUEPOS` line.
    pub fn truepos(
        &mut self,
        true_pose: Pose2,
        odom: Pose2,
        timestamp: f64,
    ) -> std::io::Result<()> {
        let mut l = Line::new(&mut self.line, "TRUEPOS");
        for x in [
            true_pose.x,
            true_pose.y,
            true_pose.theta,
            odom.x,
            odom.y,
            odom.theta,
        ] {
            l.num(x);
        }
        l.stamp(timestamp);
        self.emit()
    }

    /// Writes a `ROBOTLASERk` line, `k = scan.laser + 1`. `accuracy` is the range accuracy
    /// (noise sd), metres; the laser's pose is `robot_pose` composed with `mount`.
    pub fn robot_laser(
        &mut self,
        scan: &LaserScan,
        robot_pose: Pose2,
        laser_pose: Pose2,
        accuracy: f64,
        tv: f64,
        rv: f64,
    ) -> std::io::Result<()> {
        let n = scan.ranges.len();
        // fov is first to last beam; a single beam has none, and a fov of 0 reads back as
        // nothing, so it is written in the drivers' `n * increment` form the reader also takes.
        let fov = scan.angle_increment * (n.max(2) - 1) as f64;
        let mut l = Line::new(&mut self.line, "ROBOTLASER");
        l.text(itoa::Buffer::new().format(scan.laser + 1));
        l.text(" 0");
        for x in [scan.angle_min, fov, scan.angle_increment] {
            l.num(x);
        }
        l.num(scan.range_max);
        l.num(accuracy);
        l.text(" 0");
        l.int(n);
        for r in &scan.ranges {
            l.num(*r);
        }
        l.text(" 0");
        for x in [
            laser_pose.x,
            laser_pose.y,
            laser_pose.theta,
            robot_pose.x,
            robot_pose.y,
            robot_pose.theta,
            tv,
            rv,
        ] {
            l.num(x);
        }
        l.text(" 0 0 0");
        l.stamp(scan.timestamp);
        self.emit()
    }

    /// Writes the line built in `self.line` and a newline.
    fn emit(&mut self) -> std::io::Result<()> {
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    /// Flushes and returns the writer.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recordings::carmen::tests::scan;
    use crate::recordings::carmen::{ReadOptions, parse_log};

    /// `push_shortest` of `x` reads back as `x` and is as long as `Display`'s (the same but
    /// for a tie between two shortest decimals).
    fn shortest_as_display<F>(x: F)
    where
        F: zmij::Float + Display + Copy + std::str::FromStr + PartialEq + std::fmt::Debug,
        <F as std::str::FromStr>::Err: std::fmt::Debug,
    {
        let mut s = String::new();
        push_shortest(&mut s, x, &mut zmij::Buffer::new());
        let d = x.to_string();
        assert_eq!(s.len(), d.len(), "{s} against {d}");
        assert_eq!(s.contains('.'), d.contains('.'), "{s} against {d}");
        let back: F = s.parse().unwrap();
        if d != "NaN" {
            assert_eq!(back, x, "{s}");
        } else {
            assert_eq!(s, "NaN");
        }
        // Apart from a tie, the same bytes: they differ in the last digit by one at most.
        if s != d {
            let (a, b) = (s.as_bytes(), d.as_bytes());
            let n = a.len() - 1;
            assert_eq!(a[..n], b[..n], "{s} against {d}");
            assert_eq!((a[n] as i32 - b[n] as i32).abs(), 1, "{s} against {d}");
        }
    }

    #[test]
    fn numbers_are_the_shortest_that_read_back() {
        for x in [
            0.0f64,
            -0.0,
            1.0,
            -2.0,
            0.1,
            1.0 / 3.0,
            1e-5,
            9.9e-6,
            1e15,
            1e16,
            1.5e17,
            123456.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            shortest_as_display(x);
            shortest_as_display(x as f32);
        }
        // A tie: the f32 3.09765625 lies halfway between 3.0976562 and 3.0976563.
        let mut s = String::new();
        push_shortest(&mut s, 3.097_656_2f32, &mut zmij::Buffer::new());
        assert_eq!(s, "3.0976562");
        // Every 997th f32 from 0 to 60 m, and the ranges a scanner writes (millimetres).
        let mut b = 0u32;
        while f32::from_bits(b) < 60.0 {
            shortest_as_display(f32::from_bits(b));
            b += 997;
        }
        for mm in 0..60_000 {
            shortest_as_display(mm as f32 / 1000.0);
            shortest_as_display(mm as f64 / 1000.0);
        }
    }

    proptest::proptest! {
        #[test]
        fn any_float_is_written_shortest(b32: u32, b64: u64) {
            shortest_as_display(f32::from_bits(b32));
            shortest_as_display(f64::from_bits(b64));
        }
    }

    #[test]
    fn write_then_read_gives_the_same_values() {
        let mut w = CarmenWriter::new(Vec::new());
        let robot = Pose2::new(1.0 / 3.0, -2.5, 0.1 + 0.2);
        let lpose = robot.compose(&Pose2::new(-0.2, 0.0, std::f64::consts::PI));
        let s0 = scan(0, 12.3, vec![1.0 / 3.0, 8.0, 2.5e-3, 0.5, f32::INFINITY]);
        let s1 = scan(1, 12.3, vec![0.1, 0.2, 7.99999]);
        w.comment("a test\nof two lines").unwrap();
        w.odom(robot, 0.21, -0.01, 12.3).unwrap();
        w.truepos(Pose2::new(5.0, 5.0, 1e-9), robot, 12.3).unwrap();
        w.robot_laser(&s0, robot, lpose, 0.01, 0.21, 0.0).unwrap();
        w.robot_laser(&s1, robot, lpose, 0.01, 0.21, 0.0).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let opts = ReadOptions {
            range_min: vec![0.02, 0.02],
            ..ReadOptions::default()
        };
        let log = parse_log(&text, "t.clf", &opts).unwrap();
        assert_eq!(log.comments, 2);
        assert_eq!(log.lasers.len(), 2);
        assert_eq!(log.lasers[0].scan, s0);
        assert_eq!(log.lasers[1].scan, s1);
        assert_eq!(log.lasers[1].laser, 1);
        assert_eq!(log.lasers[0].robot_pose, robot);
        assert_eq!(log.lasers[0].laser_pose, lpose);
        assert_eq!(log.odom[0].pose, robot);
        assert_eq!(log.truepos[0].true_pose, Pose2::new(5.0, 5.0, 1e-9));
        let inst = log.instants();
        assert_eq!(inst.len(), 1);
        assert_eq!(inst[0].scans.len(), 2);
        assert!(text.lines().nth(4).unwrap().starts_with("ROBOTLASER1 0 "));
        assert!(text.lines().nth(5).unwrap().starts_with("ROBOTLASER2 0 "));
    }
}
