//! `qftr realism`: how far a scenario is from a real recording. The scenario is simulated
//! with the log's rig (its laser's mounting, field of view, resolution, range and rate), and
//! raw-scan statistics of both are compared (`qftr_bench::realism`); no annotations are read.

use std::path::PathBuf;
use std::time::Instant;

use super::common::scenario_error;
use super::{CmdResult, InputError, Outcome};
use qftr_bench::realism::{self, ScanSequence};
use qftr_core::scan::LaserMount;
use qftr_scenarios::recordings::LaserLog;
use qftr_sim::Simulation;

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

/// The log's rig (laser poses relative to the robot's, from each laser's first message) and
/// its instants.
pub fn log_scan_sequence(log: &LaserLog) -> ScanSequence {
    let n = log
        .lasers
        .iter()
        .map(|m| m.laser)
        .max()
        .map_or(0, |m| m + 1);
    let mut rig: Vec<Option<LaserMount>> = vec![None; n];
    for m in &log.lasers {
        if rig[m.laser].is_none() {
            let rel = m.robot_pose.inverse().compose(&m.laser_pose);
            rig[m.laser] = Some(LaserMount {
                x: rel.x,
                y: rel.y,
                yaw: rel.theta,
                height: 0.4,
            });
        }
    }
    ScanSequence {
        rig: rig.into_iter().map(Option::unwrap_or_default).collect(),
        instants: log
            .instants()
            .into_iter()
            .map(|i| (i.scans, i.odom))
            .collect(),
    }
}

/// Runs `qftr realism`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    let log = super::recording::read_log(&args.log, &args.input)?;
    let mut real = log_scan_sequence(&log);
    let mut s = qftr_scenarios::resolve(&args.scenario).map_err(scenario_error)?;
    if let Some(p) = &args.perception {
        s.perception = qftr_scenarios::resolve(p)
            .map_err(scenario_error)?
            .perception;
    }
    let mut matching = s.perception.clone();
    matching.scan_matching = false;
    super::odometry::apply(args.odometry, &log, &args.log, &mut matching);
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
    let seed = args.seed.unwrap_or(s.seed);
    // The log's laser 0 replaces the scenario's first laser (the others are dropped).
    let first = log
        .lasers
        .iter()
        .find(|m| m.laser == 0)
        .ok_or_else(|| InputError(format!("{}: no message of laser 0", args.log.display())))?;
    let mount = real.rig[0];
    let sc = &first.scan;
    let times: Vec<f64> = log
        .lasers
        .iter()
        .filter(|m| m.laser == 0)
        .map(|m| m.scan.timestamp)
        .collect();
    let rate = if times.len() > 1 && times[times.len() - 1] > times[0] {
        (times.len() - 1) as f64 / (times[times.len() - 1] - times[0])
    } else {
        s.sim.laser.rate_hz
    };
    let mut laser = s.sim.rig.first().cloned().unwrap_or_default();
    laser.x_m = mount.x;
    laser.y_m = mount.y;
    laser.yaw_deg = mount.yaw.to_degrees();
    let inc = sc.angle_increment.to_degrees();
    laser.resolution_deg = Some(inc);
    laser.fov_deg = inc * (sc.ranges.len().max(1) - 1) as f64;
    laser.max_range_m = Some(f64::from(sc.range_max));
    laser.rate_hz = Some((rate * 1000.0).round() / 1000.0);
    s.sim.rig = vec![laser];
    s.validate().map_err(scenario_error)?;
    let mut sim = Simulation::new(&s.sim, seed)
        .map_err(|e| InputError(format!("scenario {}: {e}", s.name)))?;
    let mut instants = Vec::new();
    while let Some(f) = sim.next_frame() {
        instants.push((f.scans, f.odom));
    }
    let simulated = ScanSequence {
        rig: sim.rig(),
        instants,
    };
    let (a, b) = rayon::join(
        || realism::statistics(&real, &s.perception),
        || realism::statistics(&simulated, &s.perception),
    );
    let report = realism::compare(&a, &b);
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
                "{:<20} {:>10.3} {:>10.3} {:>9.3}",
                r.name, r.real, r.sim, r.distance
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
