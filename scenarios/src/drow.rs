//! DROW-style export (`qftr simulate --format drow`), for learned detectors (DROW, DR-SPAAM).
//!
//! One sequence per laser of the rig, laid out as the DROW data set is, in `drow/`:
//! - `<scenario>-<laser>.csv`: one scan per line, `seq,time,range_0,...,range_{n-1}`;
//! - `<scenario>-<laser>.wp`: person annotations, one line per scan, `seq,[[r,phi],...]`: the
//!   centre of every person that at least one beam of the scan hits, in polar coordinates in
//!   the laser's frame (`r` metres, `phi` radians, 0 straight ahead, positive to the left; the
//!   scan's beam `i` has bearing `angle_min + i * angle_increment`, see `manifest.json`);
//! - `<scenario>-<laser>.wc`, `.wa`: wheelchair and walker annotations (DROW's other classes):
//!   present with `seq,[]` lines, since the simulator has neither;
//! - `<scenario>-<laser>.odom`: `seq,time,x,y,theta`, the odometry pose.
//!
//! `seq` is the scan's index among the laser lines of `scans.clf` (and `scan` of
//! `truth.jsonl`), so the three formats cross-reference.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use qftr_sim::{BeamLabel, Frame};

use crate::error::ScenarioError;
use crate::output::RigEntry;

struct Seq {
    files: [(PathBuf, BufWriter<File>); 5],
    mount: qftr_core::scan::LaserMount,
}

/// Writes the DROW-style files of a run.
pub struct DrowWriter {
    seqs: Vec<Seq>,
    names: Vec<String>,
}

const EXT: [&str; 5] = ["csv", "wp", "wc", "wa", "odom"];

fn werr(path: &Path, source: std::io::Error) -> ScenarioError {
    ScenarioError::Write {
        path: path.to_path_buf(),
        source,
    }
}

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

impl DrowWriter {
    /// Creates `dir` and one sequence of files per laser.
    pub fn create(dir: &Path, scenario: &str, rig: &[RigEntry]) -> Result<Self, ScenarioError> {
        std::fs::create_dir_all(dir).map_err(|e| werr(dir, e))?;
        let mut seqs = Vec::new();
        let mut names = Vec::new();
        for r in rig {
            let stem = format!("{}-{}", sanitize(scenario), sanitize(&r.name));
            let mut open = |ext: &str| -> Result<(PathBuf, BufWriter<File>), ScenarioError> {
                let p = dir.join(format!("{stem}.{ext}"));
                names.push(format!("drow/{stem}.{ext}"));
                let f = File::create(&p).map_err(|e| werr(&p, e))?;
                Ok((p, BufWriter::new(f)))
            };
            let files = [
                open(EXT[0])?,
                open(EXT[1])?,
                open(EXT[2])?,
                open(EXT[3])?,
                open(EXT[4])?,
            ];
            seqs.push(Seq {
                files,
                mount: r.mount,
            });
        }
        Ok(Self { seqs, names })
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
            let mut line = format!("{id},{}", frame.time);
            for r in &scan.ranges {
                let _ = write!(line, ",{r}");
            }
            let hit: BTreeSet<u32> = frame
                .labels
                .get(k)
                .map(|l| {
                    l.iter()
                        .filter_map(|b| match b {
                            BeamLabel::Leg { person, .. } => Some(*person),
                            _ => None,
                        })
                        .collect()
                })
                .unwrap_or_default();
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
            let o = frame.odom;
            let lines = [
                line,
                format!("{id},[{}]", people.join(",")),
                format!("{id},[]"),
                format!("{id},[]"),
                format!("{id},{},{},{},{}", frame.time, o.x, o.y, o.theta),
            ];
            for ((path, w), l) in seq.files.iter_mut().zip(lines) {
                writeln!(w, "{l}").map_err(|e| werr(path, e))?;
            }
        }
        Ok(())
    }

    /// Flushes every file.
    pub fn finish(self) -> Result<(), ScenarioError> {
        for seq in self.seqs {
            for (path, w) in seq.files {
                let f = w.into_inner().map_err(|e| werr(&path, e.into_error()))?;
                f.sync_all().map_err(|e| werr(&path, e))?;
            }
        }
        Ok(())
    }
}
