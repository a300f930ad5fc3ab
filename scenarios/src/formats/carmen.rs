//! CARMEN logs written: `ODOM`, `TRUEPOS` and `ROBOTLASERk` lines in CARMEN's field order (the
//! layout is in [`crate::recordings::carmen`], which reads them back), every number in Rust's
//! shortest round-trip form so that a log read back gives exactly the values written.

use std::io::Write;

use qftr_core::scan::{LaserScan, Pose2};

/// Hostname written in every line.
pub const HOSTNAME: &str = "qftr";

/// Writes CARMEN lines; numbers in shortest round-trip form.
pub struct CarmenWriter<W: Write> {
    out: W,
}

impl<W: Write> CarmenWriter<W> {
    /// Wraps `out`.
    pub fn new(out: W) -> Self {
        Self { out }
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
        writeln!(
            self.out,
            "ODOM {} {} {} {tv} {rv} 0 {timestamp} {HOSTNAME} {timestamp}",
            pose.x, pose.y, pose.theta
        )
    }

    /// Writes a `TRUEPOS` line.
    pub fn truepos(
        &mut self,
        true_pose: Pose2,
        odom: Pose2,
        timestamp: f64,
    ) -> std::io::Result<()> {
        writeln!(
            self.out,
            "TRUEPOS {} {} {} {} {} {} {timestamp} {HOSTNAME} {timestamp}",
            true_pose.x, true_pose.y, true_pose.theta, odom.x, odom.y, odom.theta
        )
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
        let mut line = format!(
            "ROBOTLASER{} 0 {} {fov} {} {} {accuracy} 0 {n}",
            scan.laser + 1,
            scan.angle_min,
            scan.angle_increment,
            scan.range_max
        );
        use std::fmt::Write as _;
        for r in &scan.ranges {
            let _ = write!(line, " {r}");
        }
        let t = scan.timestamp;
        let _ = write!(
            line,
            " 0 {} {} {} {} {} {} {tv} {rv} 0 0 0 {t} {HOSTNAME} {t}",
            laser_pose.x,
            laser_pose.y,
            laser_pose.theta,
            robot_pose.x,
            robot_pose.y,
            robot_pose.theta
        );
        writeln!(self.out, "{line}")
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
