//! DROW-style export (`qftr simulate --format drow` or `drow-450`), for learned detectors
//! (DROW, DR-SPAAM), laid out as the DROW data set is and read by DR-SPAAM's `DROWHandle`.
//!
//! One sequence per laser of the rig, in `drow/` (or `drow-450/`, or a split folder of
//! `qftr dataset`), named `<scenario>-s<seed>-<laser>` ([`NAMING`]) so that the sequences of
//! runs of different scenarios and seeds can share one folder:
//! - `<stem>.csv`: one scan per line, `seq,time,range_0,...,range_{n-1}`; a beam with no return
//!   is [`NO_RETURN`] (29.96 m, what DROW's SICK S300 logs hold), as in DROW;
//! - `<stem>.wp`: person annotations, `seq,[[r,phi],...]` (JSON after the first comma): the
//!   centre of every person that at least one beam of the written scan hits, in polar
//!   coordinates in the laser's frame (`r` metres, `phi` radians, 0 straight ahead, positive to
//!   the left, DROW's convention). One line per scan, or per `every`-th scan
//!   ([`DrowOptions::every`]): as in DROW's own data, every scan is in the `.csv` (the temporal
//!   context DR-SPAAM and DROW-T5 read) and the annotated ones are the training samples;
//! - `<stem>.wc`, `.wa`: wheelchair and walker annotations (DROW's other classes), on the same
//!   scans as `.wp`, with `seq,[]` lines, since the simulator has neither;
//! - `<stem>.odom2`: `seq,time,x,y,a`, the *scanner's* pose in the odometry frame (the robot's
//!   odometry pose composed with the laser's mounting), as DROW's `.odom2` files.
//!
//! **Beam angles.** Beam `i` of a line has bearing `angle_min + i * angle_increment` (radians,
//! in the laser's frame, counter-clockwise), the values the manifest records for the
//! sequence. `drow` keeps each laser's own beams: the whole field of view, for any beam count.
//! A simulated laser is centred ahead, so its bearings are what DR-SPAAM's
//! `get_laser_phi(angle_inc, num_pts)` (its `Detector.set_laser_spec`) computes from the
//! manifest's `angle_increment` and `beams` ([`DrowSequence::centred`]). DR-SPAAM's training
//! loader assumes DROW's layout, 450 beams 0.5 degrees apart centred ahead (`-112.25` to
//! `+112.25` degrees). `drow-450` ([`DROW_LAYOUT`]) resamples every laser to that layout (each
//! DROW beam takes the nearest beam of the laser within half a step, otherwise no return), so
//! DR-SPAAM trains and evaluates on the export unchanged; a wider laser loses its outer beams.
//!
//! `seq` is the scan's index among the laser lines of `scans.clf` (and `scan` of
//! `truth.jsonl`), so the three formats cross-reference.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use qftr_sim::{BeamLabel, Frame};
use serde::{Deserialize, Serialize};

use crate::error::{ScenarioError, werr};
use crate::formats::rig::RigEntry;

/// The range DROW's logs hold for a beam with no return, metres.
pub const NO_RETURN: f32 = 29.96;

/// A scan layout: beams, first bearing and step (radians, in the laser's frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamLayout {
    /// Beams per scan.
    pub beams: usize,
    /// Bearing of beam 0, radians.
    pub angle_min: f64,
    /// Bearing step between beams, radians.
    pub angle_increment: f64,
}

impl BeamLayout {
    /// The bearing of beam `i`, radians.
    pub fn angle(&self, i: usize) -> f64 {
        self.angle_min + i as f64 * self.angle_increment
    }
}

/// DROW's own layout (a SICK S300: 450 beams 0.5 degrees apart over 224.5 degrees, centred
/// ahead), the one DR-SPAAM's `DROWHandle.get_laser_phi` assumes.
pub const DROW_LAYOUT: BeamLayout = BeamLayout {
    beams: 450,
    angle_min: -449.0 * 0.5 * std::f64::consts::PI / 180.0 / 2.0,
    angle_increment: 0.5 * std::f64::consts::PI / 180.0,
};

/// How a sequence's files are named: scenario, seed and laser, each with characters other
/// than ASCII letters, digits, `-` and `_` replaced by `_` (recorded in the manifest).
pub const NAMING: &str = "<scenario>-s<seed>-<laser>";

/// The files' common name of `laser`'s sequence of a run of `scenario` with `seed` ([`NAMING`]).
pub fn stem(scenario: &str, seed: u64, laser: &str) -> String {
    format!("{}-s{seed}-{}", sanitize(scenario), sanitize(laser))
}

/// How the sequences of a run are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrowOptions {
    /// Resample every laser to [`DROW_LAYOUT`] (`drow-450`); else each laser's own beams.
    pub resample: bool,
    /// Annotate every `every`-th scan of a laser (its first scan, then every `every`-th;
    /// 1: every scan). Every scan is written to the `.csv` and `.odom2` whatever `every`.
    pub every: usize,
}

/// One written sequence, as the manifest records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DrowSequence {
    /// The laser's rig index.
    pub laser: usize,
    /// The files' common path, relative to the dataset folder, without extension.
    pub stem: String,
    /// The layout of the `.csv` lines.
    pub layout: BeamLayout,
    /// Whether the laser's beams were resampled to [`DROW_LAYOUT`].
    pub resampled: bool,
    /// The range written for no return, metres.
    pub no_return_m: f32,
    /// The scenario simulated.
    #[serde(default)]
    pub scenario: String,
    /// The seed of the run.
    #[serde(default)]
    pub seed: u64,
    /// The laser's name.
    #[serde(default)]
    pub laser_name: String,
    /// The field of view the `.csv` lines span, `(beams - 1) * angle_increment`, degrees.
    #[serde(default)]
    pub fov_deg: f64,
    /// Whether the beams are centred ahead (`angle_min = -fov / 2`): then DR-SPAAM's
    /// `get_laser_phi(angle_increment, beams)` gives their bearings.
    #[serde(default)]
    pub centred: bool,
    /// Every how many scans one is annotated (1: every scan).
    #[serde(default = "one")]
    pub annotated_every: usize,
    /// Scans written (lines of the `.csv`).
    #[serde(default)]
    pub scans: usize,
    /// Scans annotated (lines of the `.wp`).
    #[serde(default)]
    pub annotated_scans: usize,
    /// People annotated, summed over the annotated scans.
    #[serde(default)]
    pub people: usize,
}

fn one() -> usize {
    1
}

struct Seq {
    files: [(PathBuf, BufWriter<File>); 5],
    mount: qftr_core::scan::LaserMount,
    layout: BeamLayout,
    entry: DrowSequence,
}

/// Writes the DROW-style files of a run.
pub struct DrowWriter {
    seqs: Vec<Seq>,
    names: Vec<String>,
    options: DrowOptions,
}

const EXT: [&str; 5] = ["csv", "wp", "wc", "wa", "odom2"];

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The source beam that DROW beam `j` takes when `scan`'s beams (`from`) are resampled to `to`:
/// the nearest one within half a step of `to`'s bearing (ties to the lower index), or `None`
/// outside the laser's field of view.
pub fn nearest_beam(from: &BeamLayout, to: &BeamLayout, j: usize) -> Option<usize> {
    if from.beams == 0 || from.angle_increment <= 0.0 {
        return None;
    }
    let x = (to.angle(j) - from.angle_min) / from.angle_increment;
    let i = (x + 0.5 - 1e-9).floor().clamp(0.0, (from.beams - 1) as f64);
    ((x - i).abs() <= 0.5 + 1e-9).then_some(i as usize)
}

/// A reading as DROW writes it: the range, or [`NO_RETURN`] for a beam with no return (at or
/// beyond the laser's maximum range, or not a number).
fn drow_range(r: f32, range_max: f32) -> f32 {
    if r.is_finite() && r > 0.0 && r < range_max {
        r
    } else {
        NO_RETURN
    }
}

impl DrowWriter {
    /// Creates `dir` and one sequence of files per laser of a run of `scenario` with `seed`.
    /// `folder` is `dir`'s path inside the dataset folder (the stems' prefix).
    pub fn create(
        dir: &Path,
        folder: &str,
        scenario: &str,
        seed: u64,
        rig: &[RigEntry],
        options: DrowOptions,
    ) -> Result<Self, ScenarioError> {
        std::fs::create_dir_all(dir).map_err(werr(dir))?;
        let options = DrowOptions {
            every: options.every.max(1),
            ..options
        };
        let mut seqs = Vec::new();
        let mut names = Vec::new();
        for r in rig {
            let stem = stem(scenario, seed, &r.name);
            let mut open = |ext: &str| -> Result<(PathBuf, BufWriter<File>), ScenarioError> {
                let p = dir.join(format!("{stem}.{ext}"));
                if p.exists() {
                    return Err(ScenarioError::Write {
                        path: p.clone(),
                        source: std::io::Error::new(
                            std::io::ErrorKind::AlreadyExists,
                            "two sequences of the dataset have this name",
                        ),
                    });
                }
                names.push(format!("{folder}/{stem}.{ext}"));
                let f = File::create(&p).map_err(werr(&p))?;
                Ok((p, BufWriter::new(f)))
            };
            let files = [
                open(EXT[0])?,
                open(EXT[1])?,
                open(EXT[2])?,
                open(EXT[3])?,
                open(EXT[4])?,
            ];
            let own = BeamLayout {
                beams: r.beams,
                angle_min: r.angle_min,
                angle_increment: r.angle_increment,
            };
            let layout = if options.resample { DROW_LAYOUT } else { own };
            let span = layout.beams.saturating_sub(1) as f64 * layout.angle_increment;
            let entry = DrowSequence {
                laser: r.index,
                stem: format!("{folder}/{stem}"),
                layout,
                resampled: options.resample,
                no_return_m: NO_RETURN,
                scenario: scenario.to_string(),
                seed,
                laser_name: r.name.clone(),
                fov_deg: span.to_degrees(),
                centred: (layout.angle_min + span / 2.0).abs() < 1e-9,
                annotated_every: options.every,
                scans: 0,
                annotated_scans: 0,
                people: 0,
            };
            seqs.push(Seq {
                files,
                mount: r.mount,
                layout,
                entry,
            });
        }
        Ok(Self {
            seqs,
            names,
            options,
        })
    }

    /// The files, relative to the dataset folder.
    pub fn files(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Writes the scans of `frame`; `first_scan` is the index of its first scan in the log.
    pub fn frame(&mut self, frame: &Frame, first_scan: usize) -> Result<(), ScenarioError> {
        for (k, scan) in frame.scans.iter().enumerate() {
            let Some(seq) = self.seqs.get_mut(scan.laser) else {
                continue;
            };
            let id = first_scan + k;
            let own = BeamLayout {
                beams: scan.ranges.len(),
                angle_min: scan.angle_min,
                angle_increment: scan.angle_increment,
            };
            // Which source beam each written beam shows.
            let source: Vec<Option<usize>> = if self.options.resample {
                (0..seq.layout.beams)
                    .map(|j| nearest_beam(&own, &seq.layout, j))
                    .collect()
            } else {
                (0..own.beams).map(Some).collect()
            };
            let mut line = format!("{id},{}", frame.time);
            for i in &source {
                let r = i.map_or(NO_RETURN, |i| drow_range(scan.ranges[i], scan.range_max));
                let _ = write!(line, ",{r}");
            }
            let o = frame.odom.compose(&seq.mount.pose());
            let odom = format!("{id},{},{},{},{}", frame.time, o.x, o.y, o.theta);
            let annotated = seq.entry.scans % self.options.every == 0;
            seq.entry.scans += 1;
            let (csv, rest) = seq.files.split_at_mut(1);
            let (dets, odom2) = rest.split_at_mut(3);
            for ((path, w), l) in csv.iter_mut().chain(odom2.iter_mut()).zip([line, odom]) {
                writeln!(w, "{l}").map_err(werr(path))?;
            }
            if !annotated {
                continue;
            }
            let labels = frame.labels.get(k);
            let hit: BTreeSet<u32> = source
                .iter()
                .flatten()
                .filter_map(|&i| match labels.and_then(|l| l.get(i)) {
                    Some(BeamLabel::Leg { person, .. }) => Some(*person),
                    _ => None,
                })
                .collect();
            // The laser's true pose in the world: the annotations are ground truth.
            let laser_pose = frame.true_pose.compose(&seq.mount.pose());
            let people: Vec<String> = frame
                .people
                .iter()
                .filter(|p| hit.contains(&p.id))
                .map(|p| {
                    let [x, y] = laser_pose.inverse_transform_point(p.position);
                    format!("[{},{}]", x.hypot(y), y.atan2(x))
                })
                .collect();
            seq.entry.annotated_scans += 1;
            seq.entry.people += people.len();
            let lines = [
                format!("{id},[{}]", people.join(",")),
                format!("{id},[]"),
                format!("{id},[]"),
            ];
            for ((path, w), l) in dets.iter_mut().zip(lines) {
                writeln!(w, "{l}").map_err(werr(path))?;
            }
        }
        Ok(())
    }

    /// Flushes every file; returns the sequences written, for the manifest.
    pub fn finish(self) -> Result<Vec<DrowSequence>, ScenarioError> {
        let mut out = Vec::new();
        for seq in self.seqs {
            for (path, w) in seq.files {
                let f = w.into_inner().map_err(|e| werr(&path)(e.into_error()))?;
                f.sync_all().map_err(werr(&path))?;
            }
            out.push(seq.entry);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drow_layout_is_dr_spaams() {
        // DR-SPAAM: linspace(-fov / 2, fov / 2, 450) with fov = 449 * 0.5 degrees.
        let deg = |r: f64| r.to_degrees();
        assert!((deg(DROW_LAYOUT.angle(0)) + 112.25).abs() < 1e-9);
        assert!((deg(DROW_LAYOUT.angle(449)) - 112.25).abs() < 1e-9);
        assert!((deg(DROW_LAYOUT.angle(225)) - 0.25).abs() < 1e-9);
    }

    #[test]
    fn resampling_takes_the_nearest_beam_inside_the_field_of_view() {
        // The paper's laser: 361 beams 0.5 degrees apart from -90 degrees.
        let paper = BeamLayout {
            beams: 361,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: 0.5f64.to_radians(),
        };
        // DROW beam 0 at -112.25: outside; beam 44 at -90.25 is half a step from beam 0 (the
        // only neighbour), beam 45 at -89.75 ties between 0 and 1: ties go to the lower index.
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 0), None);
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 43), None);
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 44), Some(0));
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 45), Some(0));
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 46), Some(1));
        // DROW beam 225 at +0.25 degrees: between 180 (0) and 181 (0.5): 180.
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 225), Some(180));
        // +89.75 ties between 359 and 360; +90.25 is half a step past the last beam.
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 404), Some(359));
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 405), Some(360));
        assert_eq!(nearest_beam(&paper, &DROW_LAYOUT, 406), None);
        // A beam never lies more than half a step from the bearing it stands for.
        for j in 0..DROW_LAYOUT.beams {
            if let Some(i) = nearest_beam(&paper, &DROW_LAYOUT, j) {
                let d = (paper.angle(i) - DROW_LAYOUT.angle(j)).abs();
                assert!(d <= paper.angle_increment / 2.0 + 1e-9, "{j} -> {i}: {d}");
            }
        }
    }

    #[test]
    fn no_return_is_drows() {
        assert_eq!(drow_range(8.0, 8.0), NO_RETURN);
        assert_eq!(drow_range(f32::NAN, 8.0), NO_RETURN);
        assert_eq!(drow_range(f32::INFINITY, 8.0), NO_RETURN);
        assert_eq!(drow_range(7.5, 8.0), 7.5);
    }
}
