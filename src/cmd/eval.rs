//! `qftr eval`: evaluate a knowledge base on a data folder or a simulated scenario (Table-I
//! figures and detection metrics), or at person level on a real log against its annotations
//! (at leg level with `--legs`: [`legs`]; the funnel of the annotations with `--funnel`:
//! [`funnel`]); `qftr eval --track` is [`track`].

mod funnel;
mod legs;
mod track;

use super::common::warn_if_other_perception;
use super::common::{
    Loaded, TargetArg, load, manifest_scenario_seed, perception_for, person_sim_error, read_kb,
    resolve_scenario,
};
use super::{CmdResult, InputError, Outcome};
use qftr_bench::cv::{detection_figures, dofs, figures, pr_curve, pr_thresholds};
use qftr_bench::funnel::{FunnelReport, Unit};
use qftr_bench::legs::{LegLevel, score_legs, without_dont_care};
use qftr_bench::moving_people::{MovingLevel, classify, score_moving};
use qftr_bench::person::{PersonLevel, Window, score};
use qftr_bench::report::{Examples, Report, ScanCounts, Stat, TableStats, Timing};
use qftr_bench::truth::parse_truth_ids;
use qftr_core::method::KnowledgeBase;
use qftr_core::metrics::{detection, table_figures};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `qftr eval`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["data", "scenario", "log"])))]
pub struct Args {
    /// The knowledge base (written by `qftr train` or `qftr paper`).
    #[arg(long, value_name = "KB.json")]
    pub kb: PathBuf,
    /// A folder written by `qftr simulate`.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// A scenario (built-in name or TOML file) to simulate.
    #[arg(long, value_name = "S")]
    pub scenario: Option<String>,
    /// Seed of the simulation (default: the scenario's).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// A real CARMEN log (or ROS 1 bag, or MCAP file) to score at person level against
    /// `--truth` (DROW convention, see the data set's README).
    #[arg(long, value_name = "FILE.clf|.bag|.mcap", requires = "truth")]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub input: super::recording::LogArgs,
    /// Annotated people of `--log` (`scan_index,timestamp,person_id,x,y`, laser frame).
    #[arg(long, value_name = "truth.csv", requires = "log")]
    pub truth: Option<PathBuf>,
    /// With `--log`: take the perception settings (grid, `P_new`, segmentation) from this
    /// scenario (built-in name or TOML file) instead of the ones the knowledge base records
    /// (`qftr train` and `qftr paper` record them; without them, the built-in defaults).
    #[arg(long, value_name = "S", requires = "log")]
    pub perception: Option<String>,
    /// Bearing window scored with `--log`, degrees (default: the benchmark's -80,12). Also
    /// spelled `--window`.
    #[arg(long, visible_alias = "window", value_name = "MIN,MAX", value_delimiter = ',', allow_hyphen_values = true, default_values_t = [-80.0, 12.0])]
    pub window_deg: Vec<f64>,
    /// With `--log`: labels and detections at or beyond this range (metres) are not scored
    /// (default: no limit).
    #[arg(long, value_name = "M", requires = "log", allow_hyphen_values = true)]
    pub max_range: Option<f64>,
    /// With `--log`: `--truth` labels legs, not people: score legs one-to-one within 0.3 m
    /// (no merging into people), as a still-scanner log's README says (`leg_level`).
    #[arg(long, requires = "truth")]
    pub legs: bool,
    /// With `--legs`: annotations that are "don't care" (the columns of `--truth`): their rows
    /// leave the truth, and a detection left unmatched within 0.3 m of one is not a false
    /// positive.
    #[arg(long, value_name = "FILE.csv", requires = "legs")]
    pub dont_care: Option<PathBuf>,
    /// With `--log --truth`: for every annotated person (or leg, with `--legs`) of every
    /// scan, the last stage it reaches, from the wedge to a matched detection (`funnel`);
    /// with `--scenario` or `--data`, every walking person in range, and why each one is lost
    /// (`--data`: the folder's scenario and seed from its manifest, simulated again).
    #[arg(long, conflicts_with = "track")]
    pub funnel: bool,
    /// With `--log`: ego-motion from the log's odometry or by scan matching (default: the
    /// log's, scan matching when the log has none).
    #[arg(long, value_enum, requires = "log")]
    pub odometry: Option<super::odometry::OdometryMode>,
    /// Track people and score the tracks with CLEAR-MOT (Leigh et al.'s benchmark protocol
    /// with `--log --truth`; the true identities with `--scenario`).
    #[arg(long, conflicts_with = "data")]
    pub track: bool,
    /// With `--track`: tracker settings (JSON, `TrackerParams` fields).
    #[arg(long, value_name = "TRACKER.json", requires = "track")]
    pub tracker: Option<PathBuf>,
    /// Print report.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// The target scored (default: the knowledge base's): with `people`, the simulated people
    /// standing are scored too.
    #[command(flatten)]
    pub target: TargetArg,
}

fn one(x: f64) -> Stat {
    Stat { mean: x, sd: 0.0 }
}

/// The report of `kb` on `loaded` (folds 1, sd 0; `train` and `test` both hold the figures
/// on the evaluated data).
pub fn evaluate(kb: &KnowledgeBase, loaded: &Loaded, started: Instant) -> Report {
    let refs: Vec<_> = loaded.built.dataset.patterns.iter().collect();
    let t0 = Instant::now();
    let f = figures(&table_figures(kb, &refs));
    let d = detection_figures(&detection(kb, &refs));
    let pr = pr_curve(&dofs(kb, &refs), &pr_thresholds());
    let stats = TableStats {
        rules: one(f.rules as f64),
        fp: one(f.fp as f64),
        fn_: one(f.fn_ as f64),
        percent_correct: one(f.percent_correct),
    };
    Report {
        scenario: loaded.name.clone(),
        seed: loaded.seed,
        folds: 1,
        examples: Examples {
            moving: loaded.built.dataset.moving(),
            static_: loaded.built.dataset.static_count(),
        },
        train: stats,
        test: stats,
        test_detection: d,
        simulated_s: loaded.built.simulated_s,
        timing_s: Timing {
            simulate: loaded.seconds,
            examples: 0.0,
            learn: t0.elapsed().as_secs_f64(),
            fresh_seed: 0.0,
            blocked: 0.0,
            total: started.elapsed().as_secs_f64(),
        },
        version: env!("CARGO_PKG_VERSION").to_owned(),
        scans: ScanCounts {
            total: loaded.built.scans,
            sampled: loaded.built.sampled_scans,
        },
        pr_curve: pr,
        method: kb.method.as_str().to_owned(),
        ..Default::default()
    }
}

/// `qftr eval --log --truth --json`.
#[derive(Serialize)]
struct PersonReport<'a> {
    kb: String,
    /// The knowledge base's target (`moving`, `people`).
    target: &'static str,
    log: String,
    truth: String,
    window_deg: [f64; 2],
    laser_messages: usize,
    person_level: &'a PersonLevel,
    /// The same on the people who walk (the paper's moving objects); those standing are
    /// not scored.
    moving_people: &'a MovingLevel,
    /// `--max-range`, metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_range_m: Option<f64>,
    /// `--dont-care`.
    #[serde(skip_serializing_if = "Option::is_none")]
    dont_care_file: Option<String>,
    /// With `--legs`.
    #[serde(skip_serializing_if = "Option::is_none")]
    leg_level: Option<&'a LegLevel>,
    /// With `--funnel`.
    #[serde(skip_serializing_if = "Option::is_none")]
    funnel: Option<&'a FunnelReport>,
}

/// `--window-deg` checked: `(min, max)` degrees, finite, min < max.
pub fn window_deg(args: &Args) -> Result<(f64, f64), InputError> {
    match args.window_deg[..] {
        [lo, hi] if lo.is_finite() && hi.is_finite() && lo < hi => Ok((lo, hi)),
        _ => Err(InputError(format!(
            "--window-deg needs MIN,MAX with MIN < MAX, got {:?}",
            args.window_deg
        ))),
    }
}

/// Person-level evaluation on a real log.
fn eval_log(args: &Args, kb: &KnowledgeBase, log_path: &Path, truth_path: &Path) -> CmdResult {
    let text = std::fs::read_to_string(truth_path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", truth_path.display())))?;
    let ids = parse_truth_ids(&text, &truth_path.display().to_string())
        .map_err(|e| InputError(e.to_string()))?;
    let mut truth: std::collections::BTreeMap<usize, Vec<[f64; 2]>> = ids
        .iter()
        .map(|(k, people)| (*k, people.iter().map(|p| p.xy).collect()))
        .collect();
    let (lo, hi) = window_deg(args)?;
    let max_range = legs::max_range(args.max_range)?;
    let dont_care = match &args.dont_care {
        Some(p) => Some(legs::read_rows(p, "--dont-care")?),
        None => None,
    };
    let window = Window {
        min: lo.to_radians(),
        max: hi.to_radians(),
    };
    let wedge = legs::wedge(window, max_range);
    let mut params = perception_for(kb, args.perception.as_deref())?;
    let log = super::recording::read_log(log_path, &args.input)?;
    super::odometry::apply(args.odometry, &log, log_path, &mut params);
    // Annotations of scans the log does not have cannot be scored: say so rather than drop
    // them silently (a truth file of another log, or a log cut short).
    let past: usize = truth.range(log.lasers.len()..).map(|(_, p)| p.len()).sum();
    if past > 0 {
        eprintln!(
            "warning: {} annotation{} of {} name scans past the end of {} ({} laser scans); \
             they are not scored",
            past,
            if past == 1 { "" } else { "s" },
            truth_path.display(),
            log_path.display(),
            log.lasers.len()
        );
    }
    // The funnel follows every annotation (the wedge is its first stage); at leg level
    // without the "don't care" rows, as the scoring.
    let no_dc = std::collections::BTreeMap::new();
    let dc = dont_care.as_ref().unwrap_or(&no_dc);
    let followed = if args.legs {
        without_dont_care(&truth, dc)
    } else {
        truth.clone()
    };
    let unit = if args.legs { Unit::Leg } else { Unit::Person };
    let mut fun = args
        .funnel
        .then(|| funnel::FunnelRun::new(unit, wedge, &followed));
    let run =
        super::detect::detect_log_patterns(kb, &log, log_path, params, |_, pats, msgs, _| {
            if let Some(f) = fun.as_mut() {
                f.observe(kb, &log, pats, msgs);
            }
        })?;
    let funnel_report = fun.map(|f| f.funnel.report());
    let mut dets: Vec<Vec<[f64; 2]>> = run
        .scans
        .iter()
        .map(|s| s.detections.iter().map(|d| d.laser_xy).collect())
        .collect();
    let leg_level = args.legs.then(|| score_legs(&dets, &truth, dc, wedge));
    // Person level inside the range limit: what lies beyond it is dropped before scoring.
    let mut ids = ids;
    if let Some(m) = max_range {
        for d in &mut dets {
            legs::in_range(d, m);
        }
        for t in truth.values_mut() {
            legs::in_range(t, m);
        }
        for people in ids.values_mut() {
            people.retain(|p| p.xy[0].hypot(p.xy[1]) < m);
        }
    }
    let pl = score(&dets, &truth, window);
    let times: Vec<f64> = log.lasers.iter().map(|m| m.scan.timestamp).collect();
    let poses: Vec<_> = log.lasers.iter().map(|m| m.laser_pose).collect();
    let moving = score_moving(&dets, &classify(&ids, &times, &poses), window);
    if args.json {
        let r = PersonReport {
            kb: args.kb.display().to_string(),
            target: kb.target.as_str(),
            log: log_path.display().to_string(),
            truth: truth_path.display().to_string(),
            window_deg: [lo, hi],
            laser_messages: log.lasers.len(),
            person_level: &pl,
            moving_people: &moving,
            max_range_m: max_range,
            dont_care_file: args.dont_care.as_ref().map(|p| p.display().to_string()),
            leg_level: leg_level.as_ref(),
            funnel: funnel_report.as_ref(),
        };
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{} on {}: {} scans ({} with people annotated in the {lo}..{hi} degree window)",
            args.kb.display(),
            log_path.display(),
            pl.scans,
            pl.annotated_scans
        );
        println!(
            "person level, all scans: tp {} fp {} fn {}  precision {:.4} recall {:.4} F1 {:.4}",
            pl.all.tp, pl.all.fp, pl.all.fn_, pl.all.precision, pl.all.recall, pl.all.f1
        );
        println!(
            "person level, annotated scans: tp {} fp {} fn {}  precision {:.4} recall {:.4} F1 {:.4}",
            pl.annotated.tp,
            pl.annotated.fp,
            pl.annotated.fn_,
            pl.annotated.precision,
            pl.annotated.recall,
            pl.annotated.f1
        );
        let m = &moving.all;
        println!(
            "people walking (> {} m/s; {} of {} annotations, detections on the {} standing \
             ignored: {}): tp {} fp {} fn {}  precision {:.4} recall {:.4} F1 {:.4}",
            moving.moving_mps,
            moving.moving,
            moving.moving + moving.standing,
            moving.standing,
            moving.ignored,
            m.tp,
            m.fp,
            m.fn_,
            m.precision,
            m.recall,
            m.f1
        );
        println!(
            "people standing: {} of {} found, recall {:.4}",
            moving.ignored, moving.standing, moving.standing_recall
        );
        if let Some(l) = &leg_level {
            println!("{}", legs::line(l));
        }
        if let Some(f) = &funnel_report {
            print!("{}", f.table());
        }
    }
    Ok(Outcome::Ok)
}

/// Runs `qftr eval`.
pub fn run(args: Args) -> CmdResult {
    let started = Instant::now();
    let kb = read_kb(&args.kb)?;
    if args.track {
        return track::eval_track(&args, &kb);
    }
    if let (Some(log), Some(truth)) = (&args.log, &args.truth) {
        return eval_log(&args, &kb, log, truth);
    }
    let target = args.target.get().unwrap_or(kb.target);
    let loaded = load(
        args.data.as_deref(),
        args.scenario.as_deref(),
        args.seed,
        args.quiet,
        Some(target),
    )?;
    warn_if_other_perception(&kb, &loaded.perception, &format!("`{}`", loaded.name));
    let mut report = evaluate(&kb, &loaded, started);
    let mut funnel_report = None;
    if let Some(name) = &args.scenario {
        // Person level needs the simulation's people: a scenario, not a data folder.
        let mut scen = resolve_scenario(name)?;
        scen.dataset.target = target;
        report.person = Some(
            qftr_bench::person_sim::person_levels(&scen, loaded.seed, &kb)
                .map_err(person_sim_error)?,
        );
        if args.funnel {
            funnel_report = Some(
                qftr_bench::funnel_sim::funnel_simulation(&scen, loaded.seed, &kb)
                    .map_err(person_sim_error)?,
            );
        }
    } else if let (true, Some(dir)) = (args.funnel, &args.data) {
        // The folder's scans are its scenario's run with its seed (a run is deterministic):
        // the simulator's truth for the causes comes from running it again.
        let (mut scen, _) = manifest_scenario_seed(dir)?;
        scen.dataset.target = target;
        funnel_report = Some(
            qftr_bench::funnel_sim::funnel_simulation(&scen, loaded.seed, &kb)
                .map_err(person_sim_error)?,
        );
    }
    if args.json {
        match &funnel_report {
            // report.json with the funnel beside its keys.
            Some(f) => {
                let mut v = serde_json::to_value(&report)?;
                if let Some(o) = v.as_object_mut() {
                    o.insert("funnel".into(), serde_json::to_value(f)?);
                }
                println!("{}", serde_json::to_string_pretty(&v)?);
            }
            None => print!("{}", report.to_json()),
        }
    } else {
        let t = &report.test;
        println!(
            "{} (`{}`) on `{}` (seed {}): {} rules, {} moving / {} static patterns",
            args.kb.display(),
            kb.method,
            report.scenario,
            report.seed,
            kb.rules.len(),
            report.examples.moving,
            report.examples.static_
        );
        println!(
            "Table I figures: fp {:.0} fn {:.0} % correct {:.2} (paper's test: fp 2.20 fn 7.40 96.10 per fold of 246 examples)",
            t.fp.mean, t.fn_.mean, t.percent_correct.mean
        );
        println!(
            "{}",
            qftr_bench::table::detection_line("detection (all patterns)", &report.test_detection)
        );
        if let Some(p) = &report.person {
            println!(
                "person level: precision {:.4}, recall {:.4} over all {} in range, {:.4} over visible ones (a leg of >= 3 beams), F1 {:.4}",
                p.all.precision,
                p.all.recall,
                if target.is_moving() {
                    "walking people"
                } else {
                    "people, walking or standing"
                },
                p.visible.recall,
                p.all.f1
            );
            if let Some(v) = &p.visible_split {
                println!(
                    "visible people walking ({}): precision {:.4} recall {:.4} F1 {:.4}; standing ({}): recall {:.4}, precision {:.4} (of the detections not on walkers)",
                    v.moving,
                    v.all.precision,
                    v.all.recall,
                    v.all.f1,
                    v.standing,
                    v.standing_recall,
                    v.standing_precision
                );
            }
        }
        if let Some(f) = &funnel_report {
            print!("{}", f.table());
        }
    }
    Ok(Outcome::Ok)
}
