//! `qftr detect`: run the detector over a CARMEN log in time order and print, per laser
//! message, the detected moving objects (position in the laser and odometry frames, DOF,
//! firing rule), as text or JSON Lines (contract: `qftr detect --json`). A CARMEN log is read
//! as a stream (line by line, printing as it goes), so a log of any length runs in bounded
//! memory; ROS 1 bags and MCAP files are read whole.

use super::common::{flush, perception_for, r3, read_kb};
use super::{CmdResult, InputError, Outcome};
use qftr_core::method::KnowledgeBase;
use qftr_core::pattern::Pattern;
use qftr_core::perception::{Perception, PerceptionParams};
use qftr_core::scan::LaserMount;
use qftr_scenarios::recordings::carmen_stream::{CarmenStream, InstantStream, Message};
use qftr_scenarios::recordings::{Instant, LaserLog, LaserMessage};
use qftr_scenarios::recordings::{LogFormat, format_of};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `qftr detect`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The knowledge base.
    #[arg(long, value_name = "KB.json")]
    pub kb: PathBuf,
    /// A CARMEN log (`ROBOTLASERk` lines give the scans and poses), a ROS 1 bag or an MCAP file.
    #[arg(long, value_name = "FILE.clf|.bag|.mcap")]
    pub log: PathBuf,
    #[command(flatten)]
    pub input: super::recording::LogArgs,
    /// Take the perception settings (grid, `P_new`, segmentation) from this scenario instead
    /// of the ones the knowledge base records (`qftr train` and `qftr paper` record them;
    /// without them, the built-in defaults). Also spelled `--perception`, as in `qftr eval`.
    #[arg(long, value_name = "S", visible_alias = "perception")]
    pub scenario: Option<String>,
    /// Print one JSON object per laser message instead of text.
    #[arg(long)]
    pub json: bool,
    /// Ego-motion from the log's odometry or by scan matching (default: the log's, scan
    /// matching when the log has none).
    #[arg(long, value_enum)]
    pub odometry: Option<super::odometry::OdometryMode>,
}

/// One detection: a moving object, or with the target `people` a person.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DetectionOut {
    /// Centre in the laser's frame (x forward, y left), metres.
    pub laser_xy: [f64; 2],
    /// Centre in the odometry frame, metres.
    pub odom_xy: [f64; 2],
    /// The knowledge base's largest DOF.
    pub dof: f32,
    /// Index of the rule that gave it.
    pub rule: Option<usize>,
    /// The pattern's `gap` (smaller depth jump to its neighbours), metres.
    pub gap: f32,
    /// The pattern's `beams`.
    pub beams: u32,
    /// Whether it is moving: always for a knowledge base of the target `moving` (it finds
    /// moving objects only); for `people`, whether its pattern looks new (its best average
    /// `P_new` at least 0.5, the funnel's `p_new` stage).
    pub moving: bool,
}

/// The output line of one laser message.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanOut {
    /// Laser messages counted from 0, in log order.
    pub scan: usize,
    /// The laser's index in the rig.
    pub laser: usize,
    /// The message's timestamp.
    pub timestamp: f64,
    /// Detections at or above the classification threshold.
    pub detections: Vec<DetectionOut>,
}

/// Lasers a rig may have (a log naming a larger index is rejected, not allocated).
pub const MAX_LASERS: usize = 64;

/// The detector's output over a whole log.
pub struct DetectRun {
    /// One entry per laser message, in log order.
    pub scans: Vec<ScanOut>,
    /// Instants perception refused.
    pub failed: usize,
    /// The first refusal, with the file and line.
    pub first_failure: Option<String>,
    /// The first message of the last instant refused.
    last_failed: Option<usize>,
    /// The places detected so far (the target `moving`'s dwell filter).
    dwell: qftr_core::dwell::Dwell,
}

impl DetectRun {
    /// A run of `kb` with perception `params` (its dwell filter) with nothing detected or
    /// refused yet, room for `scans` laser messages.
    pub(crate) fn new(scans: usize, kb: &KnowledgeBase, params: &PerceptionParams) -> Self {
        Self {
            scans: Vec::with_capacity(scans),
            failed: 0,
            first_failure: None,
            last_failed: None,
            dwell: qftr_core::dwell::Dwell::of(kb, params),
        }
    }

    /// Forgets the places the dwell filter knows (the detector starts again).
    pub(crate) fn forget_places(&mut self) {
        self.dwell.forget();
    }
}

/// Reads a CARMEN log, a ROS 1 bag or an MCAP file with the default topics; failures are
/// input errors naming the file (and line or record). Kept for the commands that take no
/// `--scan-topic` of their own.
#[allow(dead_code)]
pub fn read_log(path: &std::path::Path) -> anyhow::Result<qftr_scenarios::recordings::LaserLog> {
    super::recording::read_log(path, &Default::default())
}

/// Runs perception and `kb` over every instant of `log` in time order.
pub fn detect_log(
    kb: &KnowledgeBase,
    log: &LaserLog,
    path: &std::path::Path,
    params: PerceptionParams,
) -> anyhow::Result<DetectRun> {
    detect_log_with(kb, log, path, params, |_, _, _| {})
}

/// [`detect_log`], calling `after(perception, messages, ok)` once per instant with the
/// instant's messages and their detections (`ok` false when perception refused it), before
/// they are stored (`qftr track` runs its tracker there).
pub fn detect_log_with(
    kb: &KnowledgeBase,
    log: &LaserLog,
    path: &std::path::Path,
    params: PerceptionParams,
    mut after: impl FnMut(&Perception, &[ScanOut], bool),
) -> anyhow::Result<DetectRun> {
    detect_log_patterns(kb, log, path, params, |p, _, msgs, ok| after(p, msgs, ok))
}

/// [`detect_log_with`], also handing `after` the instant's patterns (the candidates the
/// knowledge base was given; empty when perception refused the instant or is not ready):
/// `Perception::patterns` needs `&mut`, so they are passed on rather than built again.
pub fn detect_log_patterns(
    kb: &KnowledgeBase,
    log: &LaserLog,
    path: &std::path::Path,
    params: PerceptionParams,
    mut after: impl FnMut(&Perception, &[Pattern], &[ScanOut], bool),
) -> anyhow::Result<DetectRun> {
    let mut rig = RigSurvey::default();
    for m in &log.lasers {
        rig.see(m, path)?;
    }
    let mut run = DetectRun::new(log.lasers.len(), kb, &params);
    let mut perception = rig.perception(params, path)?;
    let mut patterns = Vec::new();
    for inst in log.instants() {
        let line = log.lasers.get(inst.first_message).map_or(0, |m| m.line);
        let per_msg = detect_instant(
            kb,
            &mut perception,
            &inst,
            path,
            line,
            &mut run,
            &mut patterns,
        );
        after(
            &perception,
            &patterns,
            &per_msg,
            per_msg_ok(&run, inst.first_message),
        );
        run.scans.extend(per_msg);
    }
    Ok(run)
}

/// The rig of a log, from the first message of each laser (its pose relative to the robot's),
/// and whether the log has odometry (see [`super::odometry::has_odometry`]).
#[derive(Default)]
pub(crate) struct RigSurvey {
    mounts: Vec<Option<LaserMount>>,
    first_pose: Option<qftr_core::scan::Pose2>,
    moves: bool,
    messages: usize,
}

impl RigSurvey {
    /// Takes in one laser message: its laser's mounting (from the first), the pose.
    pub(crate) fn see(&mut self, m: &LaserMessage, path: &std::path::Path) -> anyhow::Result<()> {
        if m.laser >= MAX_LASERS {
            return Err(InputError(format!(
                "{}: laser index {} is beyond the {MAX_LASERS} lasers a rig may have",
                path.display(),
                m.laser
            ))
            .into());
        }
        if self.mounts.len() <= m.laser {
            self.mounts.resize(m.laser + 1, None);
        }
        if self.mounts[m.laser].is_none() {
            let rel = m.robot_pose.inverse().compose(&m.laser_pose);
            self.mounts[m.laser] = Some(LaserMount {
                x: rel.x,
                y: rel.y,
                yaw: rel.theta,
                height: 0.4,
            });
        }
        self.pose(m.robot_pose);
        self.messages += 1;
        Ok(())
    }

    fn pose(&mut self, p: qftr_core::scan::Pose2) {
        match self.first_pose {
            None => self.first_pose = Some(p),
            Some(f) => self.moves |= p != f,
        }
    }

    /// The rig's lasers, in index order (a laser never seen at the origin).
    pub(crate) fn rig(&self) -> Vec<LaserMount> {
        if self.mounts.is_empty() {
            return vec![LaserMount::default()];
        }
        self.mounts
            .iter()
            .copied()
            .map(Option::unwrap_or_default)
            .collect()
    }

    fn perception(
        &self,
        params: PerceptionParams,
        path: &std::path::Path,
    ) -> anyhow::Result<Perception> {
        Ok(Perception::new(params, &self.rig())
            .map_err(|e| InputError(format!("{}: {e}", path.display())))?)
    }
}

/// Whether the instant starting at message `first` was processed (no failure recorded at it).
fn per_msg_ok(run: &DetectRun, first: usize) -> bool {
    run.last_failed != Some(first)
}

/// Runs perception and `kb` over one instant; a refusal is counted in `run` (the first with
/// its file and `line`). `patterns` is left holding the instant's patterns (empty on a
/// refusal).
pub(crate) fn detect_instant(
    kb: &KnowledgeBase,
    perception: &mut Perception,
    inst: &Instant,
    path: &std::path::Path,
    line: usize,
    run: &mut DetectRun,
    patterns: &mut Vec<Pattern>,
) -> Vec<ScanOut> {
    patterns.clear();
    let mut per_msg: Vec<ScanOut> = inst
        .scans
        .iter()
        .enumerate()
        .map(|(i, s)| ScanOut {
            scan: inst.first_message + i,
            laser: s.laser,
            timestamp: s.timestamp,
            detections: Vec::new(),
        })
        .collect();
    match perception.update(&inst.scans, inst.odom) {
        Ok(()) => {
            *patterns = perception.patterns();
            for p in patterns.iter() {
                let (dof, rule) = kb.best(p);
                if dof < kb.threshold_for(p) || dof <= 0.0 {
                    continue;
                }
                // A pattern belongs to the laser whose beams make most of it.
                if let Some(m) = per_msg.iter_mut().find(|m| m.laser == p.laser as usize) {
                    m.detections.push(DetectionOut {
                        laser_xy: p.laser_xy.map(r3),
                        odom_xy: p.odom_xy.map(r3),
                        dof,
                        rule,
                        gap: (p.gap * 1000.0).round() / 1000.0,
                        beams: p.beams,
                        moving: kb.target.is_moving()
                            || p.best_summary().average_pnew >= qftr_bench::funnel::PNEW_MIN,
                    });
                }
            }
            // What stays at one place is not moving (`perception.dwell_s`).
            if run.dwell.is_on() {
                let t = inst.scans.first().map_or(f64::NAN, |s| s.timestamp);
                let all: Vec<[f64; 2]> = per_msg
                    .iter()
                    .flat_map(|m| m.detections.iter().map(|d| d.odom_xy))
                    .collect();
                let keep = run.dwell.keep(t, &all);
                let mut k = keep.into_iter();
                for m in per_msg.iter_mut() {
                    m.detections.retain(|_| k.next().unwrap_or(true));
                }
            }
        }
        Err(e) => {
            run.failed += 1;
            run.last_failed = Some(inst.first_message);
            if run.first_failure.is_none() {
                run.first_failure = Some(format!("{}:{line}: {e}", path.display()));
            }
        }
    }
    per_msg
}

fn text_line(m: &ScanOut) -> String {
    let items: Vec<String> = m
        .detections
        .iter()
        .map(|d| {
            format!(
                "({:.2}, {:.2}) laser / ({:.2}, {:.2}) odom, DOF {:.2}, rule {}",
                d.laser_xy[0],
                d.laser_xy[1],
                d.odom_xy[0],
                d.odom_xy[1],
                d.dof,
                d.rule.map_or("-".to_owned(), |r| r.to_string())
            )
        })
        .collect();
    format!(
        "scan {} laser {} t {:.3}: {} moving{}{}",
        m.scan,
        m.laser,
        m.timestamp,
        m.detections.len(),
        if items.is_empty() { "" } else { ": " },
        items.join("; ")
    )
}

/// Writes one laser message's line; `Ok(false)` when stdout was closed (`qftr detect | head`).
fn emit(out: &mut impl Write, m: &ScanOut, json: bool) -> anyhow::Result<bool> {
    let line = if json {
        serde_json::to_string(m)?
    } else {
        text_line(m)
    };
    match writeln!(out, "{line}") {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e.into()),
    }
}

/// What a run says on stderr after its output.
fn report(
    path: &std::path::Path,
    skipped: Option<String>,
    run: &DetectRun,
    messages: usize,
    detections: usize,
    json: bool,
) {
    if let Some(skipped) = skipped {
        eprintln!("{}: {skipped}", path.display());
    }
    if let Some(f) = &run.first_failure {
        eprintln!(
            "warning: {} instant(s) could not be processed; first: {f}",
            run.failed
        );
    }
    if !json {
        eprintln!("{messages} laser messages, {detections} detections");
    }
}

/// How a streamed log ended: the counts [`report`] prints.
pub struct StreamEnd {
    /// Failures of perception, as in [`DetectRun`] (its `scans` stay empty: nothing is kept).
    pub run: DetectRun,
    /// Laser messages read.
    pub laser_messages: usize,
    /// What the reader skipped (unknown message types), if anything.
    pub skipped: Option<String>,
    /// Whether `each` asked to stop early (a closed stdout).
    pub stopped: bool,
}

/// Runs perception and `kb` over a CARMEN log file read as a stream: one pass for the rig and
/// whether the log has odometry (`odometry` and the log choose scan matching as
/// [`super::odometry::apply_known`] says), one that calls `each(perception, messages)` per
/// instant as it reads; `each` returns false to stop. Memory is that of the detector's state
/// (its grid and temporal window), whatever the log's length. The file must be a regular
/// file (it is read twice).
pub fn stream_log(
    kb: &KnowledgeBase,
    path: &std::path::Path,
    opts: &qftr_scenarios::recordings::ReadOptions,
    mut params: PerceptionParams,
    odometry: Option<super::odometry::OdometryMode>,
    mut each: impl FnMut(&Perception, &[ScanOut]) -> anyhow::Result<bool>,
) -> anyhow::Result<StreamEnd> {
    let input = |e: qftr_scenarios::recordings::CarmenError| InputError(e.to_string());
    let mut rig = RigSurvey::default();
    let mut stream = CarmenStream::open(path, opts).map_err(input)?;
    for m in stream.by_ref() {
        match m.map_err(input)? {
            Message::Laser(l) => rig.see(&l, path)?,
            Message::Odom(o) => rig.pose(o.pose),
            Message::TruePos(_) => {}
        }
    }
    if rig.messages == 0 {
        return Err(InputError(format!(
            "{}: no laser scan (ROBOTLASERk lines, or LaserScan messages)",
            path.display()
        ))
        .into());
    }
    super::odometry::apply_known(odometry, rig.moves, path, &mut params);
    let mut run = DetectRun::new(0, kb, &params);
    let mut perception = rig.perception(params, path)?;
    let mut instants = InstantStream::new(CarmenStream::open(path, opts).map_err(input)?);
    let mut stopped = false;
    let mut patterns = Vec::new();
    for inst in instants.by_ref() {
        let (inst, line) = inst.map_err(input)?;
        let msgs = detect_instant(
            kb,
            &mut perception,
            &inst,
            path,
            line,
            &mut run,
            &mut patterns,
        );
        if !each(&perception, &msgs)? {
            stopped = true;
            break;
        }
    }
    Ok(StreamEnd {
        run,
        laser_messages: instants.laser_messages(),
        skipped: instants.messages().skipped_summary(),
        stopped,
    })
}

/// `qftr detect` on a CARMEN log, read as a stream ([`stream_log`]), printing as it reads.
fn run_streaming(args: &Args, kb: &KnowledgeBase, params: PerceptionParams) -> CmdResult {
    let opts = args.input.options().carmen;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut detections = 0;
    let end = stream_log(kb, &args.log, &opts, params, args.odometry, |_, msgs| {
        for m in msgs {
            detections += m.detections.len();
            if !emit(&mut out, m, args.json)? {
                return Ok(false);
            }
        }
        Ok(true)
    })?;
    if end.stopped {
        return Ok(Outcome::Ok);
    }
    flush(&mut out)?;
    drop(out);
    report(
        &args.log,
        end.skipped,
        &end.run,
        end.laser_messages,
        detections,
        args.json,
    );
    Ok(Outcome::Ok)
}

/// Runs `qftr detect`.
pub fn run(args: Args) -> CmdResult {
    let kb = read_kb(&args.kb)?;
    let mut params = perception_for(&kb, args.scenario.as_deref())?;
    let format = format_of(&args.log).map_err(|e| InputError(e.to_string()))?;
    // Streaming reads the file twice, so it must be a regular file (not a pipe).
    if format == LogFormat::Carmen && args.log.metadata().is_ok_and(|m| m.is_file()) {
        return run_streaming(&args, &kb, params);
    }
    // Bags and MCAP files are read whole (their readers index the file), and so is a CARMEN
    // log that comes through a pipe.
    let log = super::recording::read_log(&args.log, &args.input)?;
    super::odometry::apply(args.odometry, &log, &args.log, &mut params);
    let run = detect_log(&kb, &log, &args.log, params)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut detections = 0;
    for m in &run.scans {
        detections += m.detections.len();
        if !emit(&mut out, m, args.json)? {
            return Ok(Outcome::Ok);
        }
    }
    flush(&mut out)?;
    drop(out);
    report(
        &args.log,
        log.skipped_summary(),
        &run,
        log.lasers.len(),
        detections,
        args.json,
    );
    Ok(Outcome::Ok)
}
