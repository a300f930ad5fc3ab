//! `qftr calibrate`: fits a base scenario's free keys to a recording's raw scans by minimising
//! `qftr realism`'s summary (`qftr_bench::calibrate`); writes a scenario that `extends` the
//! base, `calibrate.json` and `calibrate.png` beside it. No annotations are read.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::common::scenario_error;
use super::realism::{real_sequence, realism_sim_error};
use super::{CmdResult, InputError, Outcome};
use qftr_bench::calibrate::output::{fitted_rows, kept_rows, seed_list};
use qftr_bench::calibrate::params::fmt_short;
use qftr_bench::calibrate::plot::calibrate_png;
use qftr_bench::calibrate::{
    CalibrateReport, Group, Search, choose_params, log_facts, scenario_toml,
};
use qftr_bench::realism;
use qftr_bench::realism_sim::log_rig;
use qftr_sim::artefacts::ArtefactModel;

/// Rounds of the search when `--rounds` is not given (fewer only when the budget is smaller).
/// Chosen on simulated logs: at the default budget of 300, two rounds of 150 fitted each of
/// three scenarios' logs at least as well on held-out seeds as one of 300
/// (docs/calibrate.md#one-round-or-two).
pub const DEFAULT_ROUNDS: usize = 2;

/// Arguments of `qftr calibrate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The real recording: a CARMEN log, a ROS 1 bag or an MCAP file.
    #[arg(long, value_name = "FILE")]
    pub log: PathBuf,
    /// How to read a bag or an MCAP file.
    #[command(flatten)]
    pub input: super::recording::LogArgs,
    /// The scenario to start from: a built-in name or a TOML file.
    #[arg(long, value_name = "S")]
    pub base: String,
    /// The keys to fit, comma-separated scenario keys or groups (laser, odometry, motion,
    /// crowd, structure); default: a subset per group (`calibrate.json` lists the others).
    #[arg(long, value_name = "LIST")]
    pub params: Option<String>,
    /// Evaluations at most (one evaluation: every seed's simulation of one point); the sweep
    /// takes about 4-5 per key, Nelder-Mead the rest.
    #[arg(long, value_name = "N", default_value_t = 300)]
    pub budget: usize,
    /// Rounds sharing the budget equally: each sweeps every key again from the best point so
    /// far, then runs Nelder-Mead from there (default: 2, or 1 with a budget of 1).
    #[arg(long, value_name = "R")]
    pub rounds: Option<usize>,
    /// Simulation seeds each evaluation averages over (`--seed`, `--seed` + 1, ...).
    #[arg(long, value_name = "K", default_value_t = 2)]
    pub seeds: usize,
    /// The first simulation seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The scenario file to write; `calibrate.json` and `calibrate.png` go beside it.
    #[arg(long, value_name = "S.toml")]
    pub out: PathBuf,
    /// Print `calibrate.json` instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The recording's ego-motion from its odometry or by scan matching (default: the log's,
    /// scan matching when the log has none).
    #[arg(long, value_enum)]
    pub odometry: Option<super::odometry::OdometryMode>,
}

/// How the written file names the base: a built-in by name, a file by its path from the
/// output's folder (its file name when beside it, else its absolute path).
fn extends_of(base: &str, out: &Path) -> String {
    if qftr_scenarios::builtin(base).is_some() {
        return base.to_string();
    }
    let b = Path::new(base)
        .canonicalize()
        .unwrap_or_else(|_| PathBuf::from(base));
    let out_dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .canonicalize()
        .ok();
    match (b.parent(), b.file_name(), out_dir) {
        (Some(p), Some(name), Some(d)) if p == d => name.to_string_lossy().into_owned(),
        _ => b.display().to_string(),
    }
}

/// Runs `qftr calibrate`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    if args.budget == 0 {
        return Err(InputError("--budget must be at least 1 evaluation".into()).into());
    }
    if args.seeds == 0 {
        return Err(InputError("--seeds must be at least 1".into()).into());
    }
    let rounds = args.rounds.unwrap_or(DEFAULT_ROUNDS.min(args.budget));
    if rounds == 0 || rounds > args.budget {
        return Err(InputError(format!(
            "--rounds {rounds}: at least 1 and at most --budget ({})",
            args.budget
        ))
        .into());
    }
    if args.out.extension().is_none_or(|e| e != "toml") {
        return Err(InputError(format!(
            "--out {}: the scenario file must end in .toml",
            args.out.display()
        ))
        .into());
    }
    let seeds: Vec<u64> = (0..args.seeds as u64)
        .map(|k| args.seed.checked_add(k))
        .collect::<Option<_>>()
        .ok_or_else(|| InputError("--seed + --seeds overflows a 64-bit seed".into()))?;
    // As many seeds again, which the search never sees, to score the start and the best on.
    let held_out: Vec<u64> = (args.seeds as u64..2 * args.seeds as u64)
        .map(|k| args.seed.checked_add(k))
        .collect::<Option<_>>()
        .ok_or_else(|| InputError("--seed + 2 --seeds overflows a 64-bit seed".into()))?;
    // The names first (a typo is reported before the recording is read).
    choose_params(args.params.as_deref(), true).map_err(|e| InputError(e.to_string()))?;
    let base = qftr_scenarios::resolve(&args.base).map_err(scenario_error)?;
    let log = super::recording::read_log(&args.log, &args.input)?;
    let real = real_sequence(&log, &args.log, args.odometry, &base.perception);
    let mount = real.rig.first().copied().unwrap_or_default();
    let rig = log_rig(&log, mount).map_err(|e| realism_sim_error(e, &args.log))?;
    let facts = log_facts(&real, rig);
    let (params, hidden) = choose_params(args.params.as_deref(), facts.moving)
        .map_err(|e| InputError(format!("{e} (recording {})", args.log.display())))?;
    for p in hidden.iter().filter(|_| args.params.is_some()) {
        eprintln!(
            "calibrate: {} is not fitted: the recording's robot does not move",
            p.key
        );
    }

    let stem = args
        .out
        .file_stem()
        .map_or_else(|| "calibrated".into(), |s| s.to_string_lossy().into_owned());
    let mut start = base.clone();
    start.name = stem;
    start.seed = seeds[0];
    start.description = format!(
        "{} calibrated to the raw scans of {} by qftr calibrate",
        base.name,
        args.log.display()
    );
    facts.apply(&mut start);
    let room_set = facts.apply_room(&mut start, &params);
    // One recording shows one place: when the place is fitted, every run of the search (and
    // of the written scenario) draws it from one seed, the first seed's to start with.
    if params.iter().any(|p| p.key == "hall.layout_seed") {
        start.sim.hall.layout_seed = Some(seeds[0]);
    }
    let physical_model_set = start.sim.artefacts.model == ArtefactModel::None
        && params.iter().any(|p| p.group == Group::Laser);
    if physical_model_set {
        start.sim.artefacts.model = ArtefactModel::Physical;
    }
    start.validate().map_err(scenario_error)?;
    let real_samples = realism::statistics(&real, &base.perception);
    let unobserved = super::realism::unobserved(&log, &args.log);

    let search = Search {
        real: &real_samples,
        start: &start,
        perception: &base.perception,
        unobserved,
        params: params.clone(),
        seeds: seeds.clone(),
        held_out: held_out.clone(),
        budget: args.budget,
        rounds,
    };
    let bar = qftr_bench::progress::bar("calibrate", args.budget as u64, false);
    let found = search.run(&mut |e| {
        bar.inc(1);
        bar.set_message(format!("best {:.3}", e.best_so_far));
    });
    bar.finish_and_clear();
    let search_s = t0.elapsed().as_secs_f64();

    let report = CalibrateReport {
        log: args.log.display().to_string(),
        base: args.base.clone(),
        out: args.out.display().to_string(),
        seed: args.seed,
        seeds: seeds.clone(),
        budget: args.budget,
        evaluations: found.history.len(),
        restarts: found.restarts,
        sweep_evaluations: found.sweep_evaluations,
        round_starts: found.round_starts.clone(),
        best_evaluation: found.best,
        phases: facts.phases_line(),
        facts: facts.clone(),
        physical_model_set,
        fitted: fitted_rows(&params, &start, &found),
        kept: kept_rows(&params, &start, &facts, args.params.is_some()),
        before: found.before.clone(),
        after: found.after.clone(),
        held_out_seeds: held_out.clone(),
        held_out: found.held_out.clone(),
        history: found.history.clone(),
    };
    let text = scenario_toml(&extends_of(&args.base, &args.out), &found.scenario, &report)
        .map_err(|e| anyhow::anyhow!("cannot write the scenario as TOML: {e}"))?;
    // Written through a temporary beside the output, read back and checked to be the fitted
    // scenario before it takes the output's name.
    qftr_bench::atomic::produce_atomic(&args.out, |tmp| -> anyhow::Result<()> {
        std::fs::write(tmp, &text)?;
        let back = qftr_scenarios::load_file(tmp).map_err(scenario_error)?;
        if back.sim != found.scenario.sim || back.perception != found.scenario.perception {
            anyhow::bail!("the written scenario does not read back as the fitted one");
        }
        Ok(())
    })
    .map_err(|e| match e {
        qftr_bench::atomic::AtomicProduceError::Io(w) => anyhow::Error::new(w),
        qftr_bench::atomic::AtomicProduceError::Produce(e) => e,
    })?;
    let dir = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let json_path = dir.join("calibrate.json");
    let png_path = dir.join("calibrate.png");
    let json = serde_json::to_string_pretty(&report)?;
    qftr_bench::atomic::write_atomic(&json_path, json.as_bytes())?;
    calibrate_png(
        &png_path,
        &found.history,
        (&found.before, &found.before_samples),
        (&found.after, &found.after_samples),
        &real_samples,
    )?;

    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(Outcome::Ok);
    }
    println!(
        "calibrate: {} from {} ({} real scans): {}",
        args.log.display(),
        args.base,
        real.instants.len(),
        report.phases
    );
    if let Some(room) = facts.room {
        let d =
            |v: Option<f64>| v.map_or_else(|| "none in range".to_string(), |v| format!("{v:.2} m"));
        let set: Vec<String> = room_set
            .iter()
            .map(|(k, v)| format!("{k} = {v:.2}"))
            .collect();
        let seen = if facts.moving {
            format!(
                "the corridor (driving): clearance left {}, right {}",
                d(room.left_m),
                d(room.right_m)
            )
        } else {
            format!(
                "the room (still scanner): a wall ahead {}, left {}, right {}",
                d(room.ahead_m),
                d(room.left_m),
                d(room.right_m)
            )
        };
        println!(
            "{seen}; the search starts at {}",
            if set.is_empty() {
                "the base's hall".to_string()
            } else {
                set.join(", ")
            }
        );
    }
    println!(
        "{:<30} {:>10} {:>10}   {:<20} {:>6} {:>6}",
        "key", "before", "fitted", "statistic", "KS", "after"
    );
    for r in &report.fitted {
        println!(
            "{:<30} {:>10} {:>10}   {:<20} {:>6.3} {:>6.3}",
            r.key,
            r.before.to_string(),
            r.fitted.to_string(),
            r.stat,
            r.ks[0],
            r.ks[1]
        );
    }
    println!(
        "{:<30} {:>10.3} {:>10.3}   (mean over seeds {}; seed {}: {:.3} -> {:.3})",
        "summary",
        report.before.summary,
        report.after.summary,
        seed_list(&seeds),
        seeds[0],
        report.before.per_seed.first().copied().unwrap_or(1.0),
        report.after.per_seed.first().copied().unwrap_or(1.0),
    );
    println!(
        "{:<30} {:>10.3} {:>10.3}",
        "inputs", report.before.inputs, report.after.inputs
    );
    println!(
        "{:<30} {:>10.3} {:>10.3}   (what the search minimised: the summary plus the separation of statistics that do not overlap the recording's)",
        "objective", report.before.objective, report.after.objective
    );
    if let Some(h) = &report.held_out {
        println!(
            "{:<30} {:>10.3} {:>10.3}   (the summary on seeds {}, which the search never saw)",
            "held out",
            h.before.summary,
            h.after.summary,
            seed_list(&held_out)
        );
    }
    let kept: Vec<String> = report
        .kept
        .iter()
        .map(|k| format!("{} = {}", k.key, k.value))
        .collect();
    println!("kept at the base's values: {}", kept.join(", "));
    if !facts.moving {
        println!("  (odometry errors and motion: the recording's robot does not move)");
    }
    println!(
        "{} evaluations ({} of the start and the sweep{}, {} Nelder-Mead restarts, best #{}) of {} seed(s) in {:.1} s ({} s per evaluation); wrote {}, {} and {}",
        report.evaluations,
        report.sweep_evaluations,
        if report.round_starts.len() > 1 {
            format!(
                "; {} rounds, from #{}",
                report.round_starts.len(),
                report
                    .round_starts
                    .iter()
                    .map(|r| r.to_string())
                    .collect::<Vec<_>>()
                    .join(", #")
            )
        } else {
            String::new()
        },
        report.restarts,
        report.best_evaluation,
        seeds.len(),
        search_s,
        fmt_short(search_s / report.evaluations.max(1) as f64),
        args.out.display(),
        json_path.display(),
        png_path.display()
    );
    Ok(Outcome::Ok)
}
