//! `qftr train`: learn a knowledge base on every example of a data folder or a simulated
//! scenario, and write it as JSON.

use super::common::{Loaded, TargetArg, load, manifest_scenario_seed};
use super::scenes::{Seeds, build_union, describe, resolve_scenes, seeds_arg, union_name};
use super::{CmdResult, InputError, Outcome};
use qftr_bench::atomic::write_atomic;
use qftr_bench::cv::figures;
use qftr_bench::progress;
use qftr_core::candidates::Candidates;
use qftr_core::learner::{GaParams, LearnerError};
use qftr_core::method::KnowledgeBase;
use qftr_core::metrics::table_figures;
use qftr_core::target::Target;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `qftr train`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["data", "scenario"])))]
pub struct Args {
    /// A folder written by `qftr simulate`.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// A scenario (built-in name or TOML file) to simulate; repeat it to learn on the union
    /// of several (scenario order, then seed order).
    #[arg(long, value_name = "S")]
    pub scenario: Vec<String>,
    /// Seed of the simulation and of the GA (default: the scenario's, or the folder's
    /// manifest's); with --seeds, the GA's only (default: the first of --seeds).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Simulation seeds of every --scenario: `1..=5`, `1..6`, `1,3,7` (learn on the union).
    #[arg(long, value_name = "LIST", value_parser = seeds_arg, conflicts_with = "data")]
    pub seeds: Option<Seeds>,
    /// Where to write the knowledge base.
    #[arg(long, value_name = "KB.json")]
    pub out: PathBuf,
    /// The GA's settings.
    #[command(flatten)]
    pub ga: super::paper::GaArgs,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// The detection method (see `qftr paper --method`); the file records it.
    #[arg(long, value_name = "M", default_value = "qftr", value_parser = super::paper::method_parser())]
    pub method: String,
    /// How candidates are made (see `qftr paper --candidates`); with --scenario only.
    #[arg(long, value_name = "C", default_value = "minima", value_parser = ["minima", "segments"])]
    pub candidates: String,
    /// The target; the file records it (a data folder's patterns are labelled for its
    /// manifest's `dataset.target`).
    #[command(flatten)]
    pub target: TargetArg,
}

/// Runs `qftr train`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    let candidates = super::paper::candidates_of(&args.candidates)?;
    let mut scenes = Vec::new();
    let target: Target;
    if let (Some(dir), Some(t)) = (&args.data, args.target.get()) {
        let (scen, _) = manifest_scenario_seed(dir)?;
        if scen.dataset.target != t {
            return Err(InputError(format!(
                "--target {t}: {} was labelled for `{}` (its manifest's dataset.target); give --scenario",
                dir.display(),
                scen.dataset.target
            ))
            .into());
        }
    }
    let loaded = match (&args.data, candidates) {
        (Some(dir), Candidates::Minima) => {
            target = manifest_scenario_seed(dir)?.0.dataset.target;
            load(args.data.as_deref(), None, args.seed, args.quiet, None)?
        }
        (None, c) => {
            let t = Instant::now();
            let seeds = args.seeds.as_ref().map_or(&[][..], |s| &s.0[..]);
            // The paper's minima keep a scenario file's own choice, as before.
            let c = (c != Candidates::Minima).then_some(c);
            let list = resolve_scenes(&args.scenario, seeds, args.seed, c, &args.target)?;
            target = list[0].0.dataset.target;
            let union = build_union(&list, args.quiet)?;
            scenes = union.scenes;
            Loaded {
                name: union_name(&list),
                seed: args.seed.unwrap_or(list[0].1),
                built: union.built,
                seconds: t.elapsed().as_secs_f64(),
                perception: list[0].0.perception.clone(),
            }
        }
        (Some(_), c) => {
            return Err(InputError(format!(
                "--candidates {}: give --scenario (a data folder's patterns are built with its own settings)",
                c.as_str()
            ))
            .into());
        }
    };
    // With the target `people`, rules also read the pattern's width.
    let params = args.ga.apply(GaParams {
        width: !target.is_moving(),
        ..GaParams::default()
    })?;
    let seed = loaded.seed;
    let refs: Vec<_> = loaded.built.dataset.patterns.iter().collect();
    // Patterns seen while the robot was still (`perception.still_m`) get their own model.
    let runs = if qftr_core::method::splits_by_phase(&refs) {
        2
    } else {
        1
    };
    let bar = progress::bar("learn", runs * params.max_iterations as u64, args.quiet);
    let method = super::paper::method_of(&args.method)?;
    let kb =
        qftr_core::method::fit_by_phase(method.method(), &refs, &params, seed, &mut |_| bar.inc(1))
            .map_err(|e| match e {
                // Data with nothing to learn from (e.g. `empty-hall`) is the user's input.
                LearnerError::NoExamples { .. } | LearnerError::InconsistentPatterns { .. } => {
                    anyhow::Error::new(InputError(format!("`{}`: {e}", loaded.name)))
                }
                other => anyhow::Error::new(other),
            })?;
    bar.finish_and_clear();
    // The rules judge patterns built with these settings: eval and detect use them.
    let kb = KnowledgeBase {
        target,
        ..kb.with_perception(loaded.perception.clone())
    };
    write_atomic(&args.out, kb.to_json().as_bytes())?;
    let f = figures(&table_figures(&kb, &refs));
    let of = if scenes.len() > 1 {
        format!(
            "{} scenes ({}; GA seed {seed})",
            scenes.len(),
            describe(&scenes)
        )
    } else {
        format!("`{}` (seed {seed})", loaded.name)
    };
    println!(
        "learned `{}` ({} rules, threshold {}{}) on {} moving / {} static patterns of {of} in \
         {:.1} s: training fp {} fn {} % correct {:.2}; wrote {}",
        kb.method,
        kb.rules.len(),
        kb.threshold,
        if target.is_moving() {
            String::new()
        } else {
            format!(", target {target}")
        },
        loaded.built.dataset.moving(),
        loaded.built.dataset.static_count(),
        t0.elapsed().as_secs_f64(),
        f.fp,
        f.fn_,
        f.percent_correct,
        args.out.display()
    );
    for (i, r) in kb.rules.iter().enumerate() {
        println!("{i}. {r}");
    }
    if let Some(still) = &kb.still {
        let n = refs.iter().filter(|p| p.pattern.still).count();
        println!(
            "while the robot is still ({n} of {} patterns): {} rules, threshold {}",
            refs.len(),
            still.rules.len(),
            still.threshold
        );
        for (i, r) in still.rules.iter().enumerate() {
            println!("{}. {r}", kb.rules.len() + i);
        }
    }
    Ok(Outcome::Ok)
}
