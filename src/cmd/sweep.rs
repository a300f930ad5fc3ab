//! `qftr sweep`: the density and group-size stress test. Every cell of the grid (people x
//! largest group x robot speed) and every seed is one job: simulate, learn on all examples,
//! test on a fresh simulation of the cell (see [`qftr_bench::sweep`]). Jobs run in parallel
//! (rayon); results do not depend on the number of threads.

use super::common::{resolve_scenario, scenario_error};
use super::paper::GaArgs;
use super::{CmdResult, InputError, Outcome};
use anyhow::Context;
use qftr_bench::atomic::write_atomic;
use qftr_bench::plots::sweep_png;
use qftr_bench::progress;
use qftr_bench::sweep::{
    Row, Shard, SweepError, SweepReport, jobs, parse_list_f64, parse_list_u32, variant,
};
use qftr_core::learner::GaParams;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `qftr sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The base scenario (built-in name or TOML file; default `paper-hall`, `quick` with
    /// --quick).
    #[arg(long, value_name = "S")]
    pub scenario: Option<String>,
    /// People in the hall: comma-separated values or a range `a..=b` (at least 1 each).
    #[arg(long, value_name = "LIST")]
    pub people: String,
    /// Largest group sizes: comma-separated values or a range `a..=b` (at least 1 each).
    #[arg(long, value_name = "LIST")]
    pub group_size: String,
    /// Robot speeds in the moving phases, m/s, comma-separated (default: the scenario's).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub robot_speed: Option<String>,
    /// Seeds per cell: the scenario's seed and the next ones (default 3).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub seeds: u64,
    /// Where to write `sweep.csv`, `sweep.json` and `sweep-f1.png`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Run only the K-th of N disjoint parts of the jobs (merge the parts with `qftr merge`).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// A series breaks at the fewest people whose mean person-level F1 is below this (default
    /// 0.9).
    #[arg(long, value_name = "F1", default_value_t = 0.9)]
    pub min_f1: f64,
    /// A reduced GA (15 iterations, population 30) and the `quick` scenario unless
    /// --scenario.
    #[arg(long)]
    pub quick: bool,
    /// Print sweep.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// The detection method (see `qftr paper --method`).
    #[arg(long, value_name = "M", default_value = "qftr", value_parser = super::paper::method_parser())]
    pub method: String,
    /// The GA's settings.
    #[command(flatten)]
    pub ga: GaArgs,
    /// The target of every job (`people`: standing people are positives and scored).
    #[command(flatten)]
    pub target: super::common::TargetArg,
}

fn input(e: SweepError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        anyhow::Error::new(e)
    }
}

/// Writes `sweep.json`, `sweep.csv` and `sweep-f1.png` into `out`.
pub fn write_outputs(out: &Path, report: &SweepReport) -> anyhow::Result<()> {
    write_atomic(&out.join("sweep.json"), report.to_json().as_bytes())?;
    write_atomic(&out.join("sweep.csv"), report.to_csv().as_bytes())?;
    if !report.summary.is_empty() {
        sweep_png(&out.join("sweep-f1.png"), report)?;
    }
    Ok(())
}

/// The summary on stdout: one line per cell, then the breaking points.
pub fn print_summary(report: &SweepReport) {
    println!(
        "{:>7} {:>6} {:>10} {:>6} | {:>15} {:>15} {:>15} {:>15} | {:>15} {:>15} {:>6}",
        "people",
        "group",
        "speed m/s",
        "seeds",
        "person F1",
        "person recall",
        "visible recall",
        "person prec.",
        "pattern F1",
        "% correct",
        "rules"
    );
    let pm = |s: &qftr_bench::report::Stat, d: usize| format!("{:.d$} ± {:.d$}", s.mean, s.sd);
    for s in &report.summary {
        println!(
            "{:>7} {:>6} {:>10} {:>6} | {:>15} {:>15} {:>15} {:>15} | {:>15} {:>15} {:>6.1}",
            s.people,
            s.group_size,
            s.robot_speed_mps,
            s.seeds,
            pm(&s.person_f1, 3),
            pm(&s.person_recall, 3),
            pm(&s.person_visible_recall, 3),
            pm(&s.person_precision, 3),
            pm(&s.f1, 3),
            pm(&s.percent_correct, 2),
            s.rules.mean
        );
    }
    for s in &report.summary {
        if let (Some(m), Some(r)) = (s.mota, s.track_recall) {
            println!(
                "tracker, {} people, groups up to {}, robot {} m/s: MOTA {} track recall {}",
                s.people,
                s.group_size,
                s.robot_speed_mps,
                pm(&m, 3),
                pm(&r, 3)
            );
        }
    }
    for b in &report.mota_breaking_points {
        match b.people {
            Some(p) => println!(
                "tracking breaking point (groups up to {}, robot {} m/s): {p} people (mean MOTA below {})",
                b.group_size,
                b.robot_speed_mps,
                qftr_bench::sweep::MIN_MOTA
            ),
            None => println!(
                "tracking breaking point (groups up to {}, robot {} m/s): none up to the most people swept (mean MOTA >= {})",
                b.group_size,
                b.robot_speed_mps,
                qftr_bench::sweep::MIN_MOTA
            ),
        }
    }
    for b in &report.breaking_points {
        let series = format!(
            "groups up to {}, robot {} m/s",
            b.group_size, b.robot_speed_mps
        );
        match (b.people, b.last_ok) {
            (Some(p), Some(ok)) => println!(
                "breaking point ({series}): {p} people (mean person-level F1 below {}; {ok} people held)",
                report.min_f1
            ),
            (Some(p), None) => println!(
                "breaking point ({series}): {p} people, the fewest swept (mean person-level F1 below {})",
                report.min_f1
            ),
            (None, _) => println!(
                "breaking point ({series}): none up to the most people swept (mean person-level F1 >= {})",
                report.min_f1
            ),
        }
        let at = |p: Option<u32>| p.map_or("none".to_owned(), |p| format!("{p} people"));
        println!(
            "  person recall below {}: over all people in range at {}, over visible people at {}",
            report.min_f1,
            at(b.recall_all),
            at(b.recall_visible)
        );
    }
}

/// Runs `qftr sweep`.
pub fn run(mut args: Args) -> CmdResult {
    let started = Instant::now();
    args.out = qftr_scenarios::folder_path(&args.out);
    let people = parse_list_u32("--people", &args.people).map_err(input)?;
    if people.contains(&0) {
        return Err(InputError(
            "--people: a hall with nobody in it has nothing to detect; start at 1".into(),
        )
        .into());
    }
    let groups = parse_list_u32("--group-size", &args.group_size).map_err(input)?;
    if groups.contains(&0) {
        return Err(InputError("--group-size: groups have at least 1 person".into()).into());
    }
    if args.seeds == 0 {
        return Err(InputError("--seeds: at least 1".into()).into());
    }
    if !(args.min_f1.is_finite() && (0.0..=1.0).contains(&args.min_f1)) {
        return Err(InputError(format!("--min-f1: must be in [0, 1], got {}", args.min_f1)).into());
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(input)?,
        None => Shard::ALL,
    };
    let name = args
        .scenario
        .clone()
        .unwrap_or_else(|| if args.quick { "quick" } else { "paper-hall" }.to_owned());
    let mut base = resolve_scenario(&name)?;
    args.target.apply(&mut base);
    let speeds = match &args.robot_speed {
        Some(list) => parse_list_f64("--robot-speed", list).map_err(input)?,
        None => vec![
            base.sim
                .phase
                .iter()
                .map(|p| p.robot_speed_mps)
                .fold(0.0, f64::max),
        ],
    };
    let mut ga = GaParams {
        width: !base.dataset.target.is_moving(),
        ..GaParams::default()
    };
    if args.quick {
        ga.max_iterations = 15;
        ga.pop_size = 30;
    }
    let params = args.ga.apply(ga)?;
    let method = super::paper::method_of(&args.method)?;
    let seeds: Vec<u64> = (0..args.seeds).map(|k| base.seed.wrapping_add(k)).collect();
    let todo = jobs(&people, &groups, &speeds, &seeds, shard);
    // Every cell's scenario must be valid before hours of work start.
    for (_, cell, _) in &todo {
        variant(&base, *cell).map_err(input)?;
    }
    // Every file goes to a hidden folder beside --out, put in place whole at the end.
    let staged = qftr_scenarios::StagedDir::new(&args.out, "sweep.json").map_err(scenario_error)?;
    let bar = progress::bar("sweep", todo.len() as u64, args.quiet);
    let rows: Vec<Row> = todo
        .par_iter()
        .map(|(_, cell, seed)| {
            let r = qftr_bench::sweep::run_job_with(&base, *cell, *seed, &params, method);
            bar.inc(1);
            r
        })
        .collect::<Result<_, _>>()
        .map_err(|e| match e {
            SweepError::Scenario { source, .. } if !source.is_input() => scenario_error(*source),
            other => input(other),
        })?;
    bar.finish_and_clear();
    let ga_json = serde_json::to_value(params.params()).unwrap_or_default();
    let mut report = SweepReport::new(&base.name, ga_json, args.min_f1, shard, rows);
    report.method = method;
    write_outputs(staged.path(), &report)
        .with_context(|| format!("writing {}", args.out.display()))?;
    staged.commit().map_err(scenario_error)?;
    if args.json {
        print!("{}", report.to_json());
    } else {
        print_summary(&report);
        let part = if shard == Shard::ALL {
            String::new()
        } else {
            format!(
                " (part {}/{}; merge the parts with `qftr merge`)",
                shard.k, shard.n
            )
        };
        println!(
            "{} jobs on `{}` in {:.1} s{part}; wrote {}",
            report.rows.len(),
            base.name,
            started.elapsed().as_secs_f64(),
            args.out.join("sweep.json").display()
        );
    }
    Ok(Outcome::Ok)
}
