//! `qftr track`: the detector and the people tracker over a CARMEN log in time order: per
//! laser message the confirmed tracks (identity, position in the laser and odometry frames,
//! velocity, confidence, age), as JSON Lines (`--json`) or a summary per track.

use super::common::{flush, perception_for, r3, read_kb};
use super::detect::{ScanOut, detect_log_with, stream_log};
use super::{CmdResult, InputError, Outcome};
use qftr_core::method::KnowledgeBase;
use qftr_core::perception::{Perception, PerceptionParams};
use qftr_core::track::occupancy::leg_detections;
use qftr_core::track::{Tracker, TrackerParams};
use qftr_scenarios::recordings::LaserLog;
use qftr_scenarios::recordings::{LogFormat, format_of};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `qftr track`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The knowledge base.
    #[arg(long, value_name = "KB.json")]
    pub kb: PathBuf,
    /// The recording: a CARMEN log, a ROS 1 bag or an MCAP file (by content, else extension).
    #[arg(long, value_name = "FILE")]
    pub log: PathBuf,
    /// How to read a bag or an MCAP file.
    #[command(flatten)]
    pub input: super::recording::LogArgs,
    /// Ego-motion from the log's odometry or by scan matching (default: the log's, scan
    /// matching when the log has none).
    #[arg(long, value_enum)]
    pub odometry: Option<super::odometry::OdometryMode>,
    /// Take the perception settings from this scenario instead of the knowledge base's (as
    /// in `qftr detect`). Also spelled `--perception`.
    #[arg(long, value_name = "S", visible_alias = "perception")]
    pub scenario: Option<String>,
    /// Tracker settings (a JSON object of `TrackerParams` fields; missing ones keep their
    /// defaults).
    #[arg(long, value_name = "TRACKER.json")]
    pub tracker: Option<PathBuf>,
    /// Print one JSON object per laser message instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Also write the scans and the confirmed tracks as MCAP for Foxglove (`/laser/<k>`,
    /// `/tf`, `/tracks` scene entities; written atomically).
    #[arg(long, value_name = "FILE.mcap")]
    pub mcap: Option<PathBuf>,
}

/// One confirmed track at a laser message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackItem {
    /// Identity (from 1, never reused).
    pub id: u64,
    /// Position in the laser's frame (x forward, y left), metres.
    pub laser_xy: [f64; 2],
    /// Position in the odometry frame, metres.
    pub odom_xy: [f64; 2],
    /// Velocity in the odometry frame, m/s.
    pub velocity_xy: [f64; 2],
    /// Share of the last `confirm_window` scans with a detection.
    pub confidence: f64,
    /// Scans since the track started.
    pub age_scans: usize,
    /// Whether the person is walking (speed at least 0.3 m/s) or standing.
    pub moving: bool,
}

/// The output line of one laser message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackScanOut {
    /// Laser messages counted from 0, in log order.
    pub scan: usize,
    /// The laser's index in the rig.
    pub laser: usize,
    /// The message's timestamp.
    pub timestamp: f64,
    /// Confirmed tracks.
    pub tracks: Vec<TrackItem>,
}

/// Reads tracker settings (without a file, the defaults for the knowledge base's `target`:
/// [`TrackerParams::for_target`]); errors name the file.
pub fn read_tracker(
    path: Option<&Path>,
    target: qftr_core::target::Target,
) -> anyhow::Result<TrackerParams> {
    let Some(path) = path else {
        return Ok(TrackerParams::for_target(target));
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
    let p: TrackerParams = serde_json::from_str(&text)
        .map_err(|e| InputError(format!("{}: not tracker settings: {e}", path.display())))?;
    p.check()
        .map_err(|e| InputError(format!("{}: {e}", path.display())))?;
    Ok(p)
}

/// The tracks of a whole log.
pub struct TrackRun {
    /// One entry per laser message, in log order.
    pub scans: Vec<TrackScanOut>,
    /// Instants perception refused (the tracker saw them as scans without detections).
    pub failed: usize,
    /// The first refusal, with the file and line.
    pub first_failure: Option<String>,
}

/// Feeds one instant's detections (`msgs`) to `tracker` and returns, per message, the tracks
/// it reports then.
pub(crate) fn track_instant(
    perception: &Perception,
    msgs: &[ScanOut],
    tracker: &mut Tracker,
    tp: &TrackerParams,
) -> Vec<TrackScanOut> {
    let points: Vec<[f64; 2]> = msgs
        .iter()
        .flat_map(|m| m.detections.iter().map(|d| d.odom_xy))
        .collect();
    let legs = leg_detections(perception.grid(), &points, tp);
    let time = msgs.iter().map(|m| m.timestamp).fold(f64::NAN, f64::max);
    tracker.update(if time.is_finite() { time } else { 0.0 }, &legs);
    let reported = tracker.reported();
    msgs.iter()
        .map(|m| {
            let mount = perception.rig().get(m.laser).copied().unwrap_or_default();
            let laser = perception.pose().compose(&mount.pose());
            TrackScanOut {
                scan: m.scan,
                laser: m.laser,
                timestamp: m.timestamp,
                tracks: reported
                    .iter()
                    .map(|t| TrackItem {
                        id: t.id,
                        laser_xy: laser.inverse_transform_point(t.odom_xy).map(r3),
                        odom_xy: t.odom_xy.map(r3),
                        velocity_xy: t.velocity_xy.map(r3),
                        confidence: r3(t.confidence),
                        age_scans: t.age_scans,
                        moving: t.moving,
                    })
                    .collect(),
            }
        })
        .collect()
}

/// Runs perception, `kb` and the tracker over every instant of `log` in time order.
pub fn track_log(
    kb: &KnowledgeBase,
    log: &LaserLog,
    path: &Path,
    params: PerceptionParams,
    tp: &TrackerParams,
) -> anyhow::Result<TrackRun> {
    let mut tracker = Tracker::new(tp.clone()).map_err(|e| InputError(e.to_string()))?;
    let mut scans = Vec::with_capacity(log.lasers.len());
    let run = detect_log_with(kb, log, path, params, |perception, msgs, _ok| {
        scans.extend(track_instant(perception, msgs, &mut tracker, tp));
    })?;
    Ok(TrackRun {
        scans,
        failed: run.failed,
        first_failure: run.first_failure,
    })
}

/// The per-track summary `qftr track` prints without `--json`, gathered message by message
/// (a streamed log keeps only this).
#[derive(Default)]
struct Summary {
    rows: BTreeMap<u64, SummaryRow>,
    messages: usize,
    reported: usize,
}

/// One track's line of the [`Summary`].
struct SummaryRow {
    first: usize,
    last: usize,
    scans: usize,
    path_m: f64,
    at: [f64; 2],
    speed_sum: f64,
}

impl Summary {
    /// Adds one laser message's tracks.
    fn add(&mut self, s: &TrackScanOut) {
        self.messages += 1;
        self.reported += s.tracks.len();
        for t in &s.tracks {
            let speed = t.velocity_xy[0].hypot(t.velocity_xy[1]);
            let r = self.rows.entry(t.id).or_insert(SummaryRow {
                first: s.scan,
                last: s.scan,
                scans: 0,
                path_m: 0.0,
                at: t.odom_xy,
                speed_sum: 0.0,
            });
            r.path_m += (t.odom_xy[0] - r.at[0]).hypot(t.odom_xy[1] - r.at[1]);
            r.at = t.odom_xy;
            r.last = s.scan;
            r.scans += 1;
            r.speed_sum += speed;
        }
    }

    /// The table: per track id, first and last scan, scans reported, distance walked
    /// (odometry frame), mean speed; then the totals.
    fn table(&self) -> String {
        let mut out = String::from("track  first scan  last scan  scans  path m  mean speed m/s\n");
        for (id, r) in &self.rows {
            out.push_str(&format!(
                "{id:>5}  {:>10}  {:>9}  {:>5}  {:>6.2}  {:>14.2}\n",
                r.first,
                r.last,
                r.scans,
                r.path_m,
                r.speed_sum / r.scans as f64
            ));
        }
        let per_scan = self.reported as f64 / self.messages.max(1) as f64;
        out.push_str(&format!(
            "{} laser messages, {} tracks, {per_scan:.2} confirmed tracks per message",
            self.messages,
            self.rows.len()
        ));
        out
    }
}

/// Prints `line` as JSON on `out`; false when the reader closed the pipe.
fn emit_json(out: &mut impl Write, line: &TrackScanOut) -> anyhow::Result<bool> {
    match writeln!(out, "{}", serde_json::to_string(line)?) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e.into()),
    }
}

/// Warns on stderr about skipped message types and instants perception refused.
fn warn_after(path: &Path, skipped: Option<String>, failed: usize, first: Option<&String>) {
    if let Some(skipped) = skipped {
        eprintln!("{}: {skipped}", path.display());
    }
    if let Some(f) = first {
        eprintln!("warning: {failed} instant(s) could not be processed; first: {f}");
    }
}

/// `qftr track` on a CARMEN log file read as a stream ([`stream_log`]): tracks are printed as
/// the log is read, and memory stays that of the detector's and the tracker's state, whatever
/// the log's length.
fn run_streaming(
    args: &Args,
    kb: &KnowledgeBase,
    params: PerceptionParams,
    tp: &TrackerParams,
) -> CmdResult {
    let opts = args.input.options().carmen;
    let mut tracker = Tracker::new(tp.clone()).map_err(|e| InputError(e.to_string()))?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut summary = Summary::default();
    let end = stream_log(
        kb,
        &args.log,
        &opts,
        params,
        args.odometry,
        |perception, msgs| {
            for line in track_instant(perception, msgs, &mut tracker, tp) {
                if args.json && !emit_json(&mut out, &line)? {
                    return Ok(false);
                }
                summary.add(&line);
            }
            Ok(true)
        },
    )?;
    if end.stopped {
        return Ok(Outcome::Ok);
    }
    flush(&mut out)?;
    drop(out);
    if !args.json {
        println!("{}", summary.table());
    }
    warn_after(
        &args.log,
        end.skipped,
        end.run.failed,
        end.run.first_failure.as_ref(),
    );
    Ok(Outcome::Ok)
}

/// Runs `qftr track`.
pub fn run(args: Args) -> CmdResult {
    let kb = read_kb(&args.kb)?;
    let mut params = perception_for(&kb, args.scenario.as_deref())?;
    let tp = read_tracker(args.tracker.as_deref(), kb.target)?;
    let format = format_of(&args.log).map_err(|e| InputError(e.to_string()))?;
    // A CARMEN log file is streamed (it is read twice: not a pipe); the MCAP export needs the
    // scans again, so with `--mcap` the log is read whole, as bags and MCAP files are.
    if format == LogFormat::Carmen
        && args.mcap.is_none()
        && args.log.metadata().is_ok_and(|m| m.is_file())
    {
        return run_streaming(&args, &kb, params, &tp);
    }
    let log = super::recording::read_log(&args.log, &args.input)?;
    super::odometry::apply(args.odometry, &log, &args.log, &mut params);
    let run = track_log(&kb, &log, &args.log, params, &tp)?;
    if let Some(path) = &args.mcap {
        write_mcap(path, &log, &run)?;
    }
    if args.json {
        let stdout = std::io::stdout();
        let mut out = std::io::BufWriter::new(stdout.lock());
        for m in &run.scans {
            if !emit_json(&mut out, m)? {
                return Ok(Outcome::Ok);
            }
        }
        flush(&mut out)?;
    } else {
        let mut summary = Summary::default();
        for m in &run.scans {
            summary.add(m);
        }
        println!("{}", summary.table());
    }
    warn_after(
        &args.log,
        log.skipped_summary(),
        run.failed,
        run.first_failure.as_ref(),
    );
    Ok(Outcome::Ok)
}

/// The tracks as the Foxglove writers draw them.
pub(crate) fn marks(tracks: &[TrackItem]) -> Vec<qftr_scenarios::formats::track_mcap::TrackMark> {
    tracks
        .iter()
        .map(|t| qftr_scenarios::formats::track_mcap::TrackMark {
            id: t.id,
            odom_xy: t.odom_xy,
            velocity_xy: t.velocity_xy,
            confidence: t.confidence,
            moving: t.moving,
        })
        .collect()
}

/// Writes the log's scans and `run`'s tracks to `path` as MCAP (temporary file, then rename).
fn write_mcap(path: &Path, log: &LaserLog, run: &TrackRun) -> anyhow::Result<()> {
    use qftr_scenarios::formats::track_mcap::{TrackFrame, write_tracks_mcap};
    let lasers = log.lasers.iter().map(|m| m.laser + 1).max().unwrap_or(0);
    let mut range_max = vec![0.0f32; lasers];
    for m in &log.lasers {
        range_max[m.laser] = range_max[m.laser].max(m.scan.range_max);
    }
    let marks: Vec<Vec<_>> = run.scans.iter().map(|s| marks(&s.tracks)).collect();
    let frames = run.scans.iter().zip(&marks).filter_map(|(s, tracks)| {
        log.lasers.get(s.scan).map(|m| TrackFrame {
            scan: &m.scan,
            laser_pose: m.laser_pose,
            tracks,
        })
    });
    qftr_bench::atomic::produce_atomic(path, |tmp| write_tracks_mcap(tmp, &range_max, frames))
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}
