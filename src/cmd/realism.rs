//! `qftr realism`: how far a scenario is from a real recording. The scenario is simulated
//! with the log's rig (its laser's mounting, field of view, resolution, range and rate), and
//! raw-scan statistics of both are compared (`qftr_bench::realism`); no annotations are read.

use std::path::PathBuf;
use std::time::Instant;

use super::common::scenario_error;
use super::{CmdResult, InputError, Outcome};
use qftr_bench::realism::{self, ScanSequence};
use qftr_bench::realism_sim::{
    RealismSimError, log_rig, log_scan_sequence, simulate, with_log_rig,
};
use qftr_scenarios::recordings::LaserLog;

/// Arguments of `qftr realism`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The real recording: a CARMEN log, a ROS 1 bag or an MCAP file.
    #[arg(long, value_name = "REAL")]
    pub log: PathBuf,
    /// How to read a bag or an MCAP file.
    #[command(flatten)]
    pub input: super::recording::LogArgs,
    /// The scenario to compare: a built-in name or a TOML file.
    #[arg(long, value_name = "S")]
    pub scenario: String,
    /// Seed of the simulation (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Folder for `realism.json` and `realism.png` (default `out/realism`).
    #[arg(long, value_name = "DIR", default_value = "out/realism")]
    pub out: PathBuf,
    /// Print `{"summary": D, "inputs": D, "stats": [...]}` instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run the detector's front end (grid, `P_new`, segmentation) with the perception
    /// settings of this scenario (built-in name or TOML file) instead of `--scenario`'s, on
    /// both logs: how real the detector's inputs look under a setting you consider (`inputs`).
    #[arg(long, value_name = "S")]
    pub perception: Option<String>,
    /// The recording's ego-motion from its odometry or by scan matching (default: the log's,
    /// scan matching when the log has none).
    #[arg(long, value_enum)]
    pub odometry: Option<super::odometry::OdometryMode>,
}

/// The recording as `realism` and `calibrate` compare it: its rig and instants, the poses
/// corrected by scan matching when `odometry` (or the log's lack of odometry) asks, with the
/// perception settings `perception`.
pub fn real_sequence(
    log: &LaserLog,
    path: &std::path::Path,
    odometry: Option<super::odometry::OdometryMode>,
    perception: &qftr_core::perception::PerceptionParams,
) -> ScanSequence {
    let mut real = log_scan_sequence(log);
    let mut matching = perception.clone();
    matching.scan_matching = false;
    super::odometry::apply(odometry, log, path, &mut matching);
    if matching.scan_matching {
        // The recording's poses as scan matching corrects them.
        if let Ok(mut p) = qftr_core::perception::Perception::new(matching, &real.rig) {
            for (scans, odom) in &mut real.instants {
                if p.update(scans, *odom).is_ok() {
                    *odom = p.pose();
                }
            }
        }
    }
    real
}

/// The statistics recording `log` (`path`) cannot show: its ego-motion's, when it has no
/// odometry (said on stderr).
pub fn unobserved(log: &LaserLog, path: &std::path::Path) -> &'static [&'static str] {
    if super::odometry::has_odometry(log) {
        &[]
    } else {
        eprintln!(
            "{}: no odometry: {} are reported but left out of the summary (scan matching's estimate, not the robot's motion)",
            path.display(),
            realism::EGO_MOTION_STATS.join(", ")
        );
        &realism::EGO_MOTION_STATS
    }
}

/// The error of [`realism_sim`] as the contract's exit codes want it (`log` names the
/// recording).
pub fn realism_sim_error(e: RealismSimError, log: &std::path::Path) -> anyhow::Error {
    match e {
        RealismSimError::NoLaser0 => {
            InputError(format!("{}: no message of laser 0", log.display())).into()
        }
        RealismSimError::Scenario(e) => scenario_error(e),
        RealismSimError::Sim { .. } => InputError(e.to_string()).into(),
    }
}

/// Runs `qftr realism`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    let log = super::recording::read_log(&args.log, &args.input)?;
    let mut s = qftr_scenarios::resolve(&args.scenario).map_err(scenario_error)?;
    if let Some(p) = &args.perception {
        s.perception = qftr_scenarios::resolve(p)
            .map_err(scenario_error)?
            .perception;
    }
    let real = real_sequence(&log, &args.log, args.odometry, &s.perception);
    let seed = args.seed.unwrap_or(s.seed);
    // The log's laser 0 replaces the scenario's first laser (the others are dropped).
    let mount = real.rig.first().copied().unwrap_or_default();
    let rig = log_rig(&log, mount).map_err(|e| realism_sim_error(e, &args.log))?;
    with_log_rig(&mut s, &rig);
    let simulated = simulate(&s, seed).map_err(|e| realism_sim_error(e, &args.log))?;
    let (a, b) = rayon::join(
        || realism::statistics(&real, &s.perception),
        || realism::statistics(&simulated, &s.perception),
    );
    let report = realism::compare_observed(&a, &b, unobserved(&log, &args.log));
    std::fs::create_dir_all(&args.out)?;
    let json = serde_json::to_string_pretty(&report)?;
    qftr_bench::atomic::write_atomic(&args.out.join("realism.json"), json.as_bytes())?;
    realism::realism_png(&args.out.join("realism.png"), &report, &a, &b)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "realism: {} against scenario {} seed {} ({} real scans, {} simulated)",
            args.log.display(),
            s.name,
            seed,
            real.instants.len(),
            simulated.instants.len()
        );
        println!(
            "{:<20} {:>10} {:>10} {:>9}",
            "statistic", "real", "sim", "KS"
        );
        for r in &report.stats {
            println!(
                "{:<20} {:>10.3} {:>10.3} {:>9.3}{}",
                r.name,
                r.real,
                r.sim,
                r.distance,
                if r.in_summary {
                    ""
                } else {
                    "   (not in the summary)"
                }
            );
        }
        println!("{:<20} {:>31.3}", "summary", report.summary);
        println!(
            "{:<20} {:>31.3}   (the detector's inputs: {})",
            "inputs",
            report.inputs,
            realism::INPUT_STATS.join(", ")
        );
        println!(
            "wrote {} and {} in {:.1} s",
            args.out.join("realism.json").display(),
            args.out.join("realism.png").display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(Outcome::Ok)
}
