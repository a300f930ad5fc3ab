//! The detector and tracker as scans arrive: the same steps as `qftr detect` and `qftr track`
//! on a log (perception, the knowledge base, the tracker), one instant at a time, with the
//! checks a live stream needs. A scan that cannot be right (a laser the rig does not have, no
//! ranges, a number of ranges that changed, non-finite angles, a zero or negative increment,
//! a stamp that is not after the previous one of its laser) is counted by cause and skipped. A
//! gap in the scans longer than `gap_s` is counted and starts the detector and the tracker
//! afresh: the grid's temporal window and the tracks' motion no longer hold across it.

use std::collections::BTreeMap;

use qftr_core::method::KnowledgeBase;
use qftr_core::pattern::Pattern;
use qftr_core::perception::{Perception, PerceptionParams};
use qftr_core::scan::{LaserMount, LaserScan, Pose2};
use qftr_core::track::{Tracker, TrackerParams};
use qftr_scenarios::recordings::Instant;

use crate::cmd::detect::{DetectRun, ScanOut, detect_instant};
use crate::cmd::track::{TrackScanOut, track_instant};

/// Why a scan was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Bad {
    /// Its laser index is beyond the rig.
    UnknownLaser,
    /// It has no ranges.
    Empty,
    /// Its number of ranges differs from its laser's first scan.
    WrongBeams,
    /// `angle_min` or `angle_increment` is not finite.
    NonFiniteAngles,
    /// `angle_increment` is zero or negative.
    NonPositiveIncrement,
    /// Its stamp is not finite, or not after its laser's previous scan.
    OutOfOrder,
    /// Perception refused it.
    Refused,
}

impl Bad {
    /// The cause's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Bad::UnknownLaser => "unknown_laser",
            Bad::Empty => "empty",
            Bad::WrongBeams => "wrong_beams",
            Bad::NonFiniteAngles => "non_finite_angles",
            Bad::NonPositiveIncrement => "bad_increment",
            Bad::OutOfOrder => "out_of_order",
            Bad::Refused => "refused",
        }
    }
}

/// What the detector counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counts {
    /// Instants processed.
    pub instants: u64,
    /// Scans skipped, by cause.
    pub bad: BTreeMap<Bad, u64>,
    /// Gaps in the scans that restarted the detector.
    pub gaps: u64,
}

impl Counts {
    /// Scans skipped, over every cause.
    pub fn bad_total(&self) -> u64 {
        self.bad.values().sum()
    }
}

/// One processed instant: per laser message, its detections and the confirmed tracks.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveOutput {
    /// As `qftr detect --json` prints them.
    pub detections: Vec<ScanOut>,
    /// As `qftr track --json` prints them.
    pub tracks: Vec<TrackScanOut>,
    /// Each message's laser pose in the odometry frame.
    pub laser_poses: Vec<Pose2>,
}

/// The detector and tracker of a live stream.
pub struct LiveDetector {
    kb: KnowledgeBase,
    params: PerceptionParams,
    rig: Vec<LaserMount>,
    tp: TrackerParams,
    perception: Perception,
    tracker: Tracker,
    run: DetectRun,
    patterns: Vec<Pattern>,
    beams: Vec<Option<usize>>,
    last: Vec<f64>,
    last_any: Option<f64>,
    gap_s: f64,
    next_message: usize,
    /// What was counted so far.
    pub counts: Counts,
}

impl LiveDetector {
    /// A detector of `kb` with perception `params` on `rig`, tracking with `tp`; a pause of
    /// more than `gap_s` seconds between scans restarts it.
    pub fn new(
        kb: KnowledgeBase,
        params: PerceptionParams,
        rig: Vec<LaserMount>,
        tp: TrackerParams,
        gap_s: f64,
    ) -> anyhow::Result<Self> {
        let perception = Perception::new(params.clone(), &rig)?;
        let run = DetectRun::new(0, &kb, &params);
        let tracker = Tracker::new(tp.clone())?;
        let n = rig.len();
        Ok(Self {
            kb,
            params,
            rig,
            tp,
            perception,
            tracker,
            run,
            patterns: Vec::new(),
            beams: vec![None; n],
            last: vec![f64::NEG_INFINITY; n],
            last_any: None,
            gap_s,
            next_message: 0,
            counts: Counts::default(),
        })
    }

    fn check(&self, s: &LaserScan) -> Result<(), Bad> {
        if s.laser >= self.rig.len() {
            return Err(Bad::UnknownLaser);
        }
        if s.ranges.is_empty() {
            return Err(Bad::Empty);
        }
        if !s.angle_min.is_finite() || !s.angle_increment.is_finite() {
            return Err(Bad::NonFiniteAngles);
        }
        if s.angle_increment <= 0.0 {
            return Err(Bad::NonPositiveIncrement);
        }
        if self.beams[s.laser].is_some_and(|n| n != s.ranges.len()) {
            return Err(Bad::WrongBeams);
        }
        if !s.timestamp.is_finite() || s.timestamp <= self.last[s.laser] {
            return Err(Bad::OutOfOrder);
        }
        Ok(())
    }

    fn restart(&mut self) -> anyhow::Result<()> {
        self.perception = Perception::new(self.params.clone(), &self.rig)?;
        self.tracker = Tracker::new(self.tp.clone())?;
        self.run.forget_places();
        self.last.iter_mut().for_each(|t| *t = f64::NEG_INFINITY);
        Ok(())
    }

    /// Processes one instant (the scans of one moment, the robot's odometry pose then).
    /// Scans that fail the checks are counted and left out; `None` when none is left or
    /// perception refused the instant.
    pub fn instant(
        &mut self,
        scans: Vec<LaserScan>,
        odom: Pose2,
    ) -> anyhow::Result<Option<LiveOutput>> {
        let mut kept = Vec::with_capacity(scans.len());
        for s in scans {
            match self.check(&s) {
                Ok(()) => kept.push(s),
                Err(b) => *self.counts.bad.entry(b).or_default() += 1,
            }
        }
        let Some(t) = kept.iter().map(|s| s.timestamp).reduce(f64::max) else {
            return Ok(None);
        };
        if self.last_any.is_some_and(|prev| t - prev > self.gap_s) {
            self.counts.gaps += 1;
            self.restart()?;
        }
        self.last_any = Some(t);
        for s in &kept {
            self.beams[s.laser].get_or_insert(s.ranges.len());
            self.last[s.laser] = s.timestamp;
        }
        let inst = Instant {
            scans: kept,
            odom,
            first_message: self.next_message,
        };
        self.next_message += inst.scans.len();
        let failed = self.run.failed;
        let path = std::path::Path::new("live");
        let detections = detect_instant(
            &self.kb,
            &mut self.perception,
            &inst,
            path,
            0,
            &mut self.run,
            &mut self.patterns,
        );
        if self.run.failed > failed {
            *self.counts.bad.entry(Bad::Refused).or_default() += 1;
            return Ok(None);
        }
        self.counts.instants += 1;
        let tracks = track_instant(&self.perception, &detections, &mut self.tracker, &self.tp);
        let pose = self.perception.pose();
        let laser_poses = detections
            .iter()
            .map(|m| pose.compose(&self.rig[m.laser].pose()))
            .collect();
        Ok(Some(LiveOutput {
            detections,
            tracks,
            laser_poses,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(laser: usize, t: f64, n: usize) -> LaserScan {
        LaserScan {
            laser,
            timestamp: t,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: std::f64::consts::PI / (n - 1) as f64,
            range_min: 0.02,
            range_max: 8.0,
            ranges: vec![3.0; n],
        }
    }

    fn detector() -> LiveDetector {
        LiveDetector::new(
            KnowledgeBase::new(Vec::new()),
            PerceptionParams::default(),
            vec![LaserMount::default()],
            TrackerParams::default(),
            1.0,
        )
        .unwrap()
    }

    #[test]
    fn bad_scans_are_counted_by_cause_and_skipped() {
        let mut d = detector();
        let odom = Pose2::default();
        assert!(d.instant(vec![scan(0, 1.0, 181)], odom).unwrap().is_some());
        let mut nan = scan(0, 1.1, 181);
        nan.angle_min = f64::NAN;
        let mut zero = scan(0, 1.2, 181);
        zero.angle_increment = 0.0;
        let mut empty = scan(0, 1.3, 181);
        empty.ranges.clear();
        for s in [
            scan(0, 1.05, 200),
            nan,
            zero,
            empty,
            scan(3, 1.4, 181),
            scan(0, 0.5, 181),
        ] {
            assert!(d.instant(vec![s], odom).unwrap().is_none());
        }
        let bad: Vec<(&str, u64)> = d.counts.bad.iter().map(|(b, n)| (b.name(), *n)).collect();
        assert_eq!(
            bad,
            [
                ("unknown_laser", 1),
                ("empty", 1),
                ("wrong_beams", 1),
                ("non_finite_angles", 1),
                ("bad_increment", 1),
                ("out_of_order", 1)
            ]
        );
        // It keeps running, and a pause of more than a second restarts it.
        assert!(d.instant(vec![scan(0, 1.5, 181)], odom).unwrap().is_some());
        assert_eq!(d.counts.gaps, 0);
        assert!(d.instant(vec![scan(0, 3.0, 181)], odom).unwrap().is_some());
        assert_eq!((d.counts.gaps, d.counts.instants), (1, 3));
    }
}
