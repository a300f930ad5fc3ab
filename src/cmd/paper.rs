//! `qftr paper`: the paper's experiment in simulation (the default command). Simulates the
//! scenario, builds the examples, runs k-fold cross-validation with the paper's GA
//! parameters, prints Table I beside the paper's row with the detection metrics and the
//! timing of each stage, and writes `report.json`, `report.md`, `kb-fold-K.json` and PNG
//! figures. Also the other evaluation protocols (`blocked` folds of contiguous time blocks,
//! `fresh_scenes`: learn on seed s, test on seeds s+1000 ..., on by default), any method
//! behind `--method`, and optionally the *measure* table. The runs are the bench library's
//! ([`qftr_bench::paper`]); here are the arguments, the progress bars and the summary.

use super::common::scenario_error;
use super::scenes::{Seeds, build_union, resolve_scenes, seeds_arg, union_name};
use super::{CmdResult, InputError, Outcome};
use anyhow::Context;
use indicatif::ProgressBar;
use qftr_bench::cv::{CvError, CvResult, pr_thresholds};
use qftr_bench::folds::FoldError;
use qftr_bench::fresh::{FreshScenes, fresh_scenes_test};
use qftr_bench::measure::measure;
use qftr_bench::paper::{PaperError, Progress, blocked_protocol, cv_protocol, run_cv};
use qftr_bench::paper_files::{write_figures, write_report};
use qftr_bench::progress;
use qftr_bench::report::{
    Examples, MeasureRow, ProtocolFigures, Protocols, Report, ScanCounts, Timing,
};
use qftr_bench::table::summary;
use qftr_core::candidates::Candidates;
use qftr_core::dataset::Dataset;
use qftr_core::learner::{Confidence, ExampleValues, GaParams, LearnerError, ValidGaParams};
use qftr_core::method::MethodName;
use qftr_core::target::Target;
use qftr_scenarios::Scenario;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// Arguments of `qftr paper`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario: a built-in name or a TOML file (default `paper-hall`; `quick` with --quick);
    /// repeat it to learn on the union of several (scenario order, then seed order).
    #[arg(long, value_name = "S")]
    pub scenario: Vec<String>,
    /// Seed of the run (default: the scenario's); with --seeds, of the folds, the GA and the
    /// fresh scenes only (default: the first of --seeds).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Simulation seeds of every --scenario: `1..=5`, `1..6`, `1,3,7` (learn on the union).
    #[arg(long, value_name = "LIST", value_parser = seeds_arg)]
    pub seeds: Option<Seeds>,
    /// Folds of the cross-validation.
    #[arg(long, value_name = "K", default_value_t = 5)]
    pub folds: usize,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out/paper")]
    pub out: PathBuf,
    /// Smoke check: the `quick` scenario (unless --scenario) and a reduced GA.
    #[arg(long)]
    pub quick: bool,
    /// Print report.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the fresh-scenes protocol (train on all, test on new simulations).
    #[arg(long)]
    pub no_fresh_seed: bool,
    /// Test scenes of the fresh-scenes protocol (seeds s+1000 ... s+1000+N-1).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub fresh_scenes: usize,
    /// Skip the blocked protocol (folds of contiguous time blocks).
    #[arg(long)]
    pub no_blocked: bool,
    /// The detection method: `qftr` (the paper's rules), `qftr-no-temporal` (the rules on the
    /// current scan only), `pnew-threshold` (one threshold on the mean P_new).
    #[arg(long, value_name = "M", default_value = "qftr", value_parser = method_parser())]
    pub method: String,
    /// How candidates are made: `minima` (the paper's local minima of the range histogram) or
    /// `segments` (every jump-distance segment of plausible width, as the ROS leg detectors).
    #[arg(long, value_name = "C", default_value = "minima", value_parser = ["minima", "segments"])]
    pub candidates: String,
    /// The target (`people`: every person's legs are positive, walking or standing); the
    /// model files record it.
    #[command(flatten)]
    pub target: super::common::TargetArg,
    /// Also run the *measure* table of paper-notes.md (Eq. 11 reading, example values, scan
    /// matching) by cross-validation on each of --measure-scenarios.
    #[arg(long)]
    pub measure: bool,
    /// Scenarios of --measure (comma-separated).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "paper-hall,corridor"
    )]
    pub measure_scenarios: Vec<String>,
    /// The GA's settings.
    #[command(flatten)]
    pub ga: GaArgs,
}

/// The GA's settings on the command line (defaults: the paper's).
#[derive(clap::Args, Debug, Default)]
pub struct GaArgs {
    /// GA iterations (default: the paper's 50; 15 with `paper --quick`).
    #[arg(long, value_name = "N")]
    pub max_iterations: Option<usize>,
    /// GA population size (default: the paper's 50; 30 with `paper --quick`).
    #[arg(long, value_name = "N")]
    pub pop_size: Option<usize>,
    /// Reading of Eq. (11): `fp-over-tp` is 1/(1 + k fp/tp), `fp` is 1/(1 + k fp).
    #[arg(long, value_name = "READING", value_parser = ["fp-over-tp", "fp"])]
    pub confidence: Option<String>,
    /// How an example's n_neighbors and t_b are chosen: `random` or `best-average-pnew`.
    #[arg(long, value_name = "HOW", value_parser = ["random", "best-average-pnew"])]
    pub example_values: Option<String>,
    /// Classification threshold on the largest DOF, in (0, 1].
    #[arg(long, value_name = "T")]
    pub threshold: Option<f32>,
}

impl GaArgs {
    /// Applies the settings given over `ga`, and checks the result.
    pub fn apply(&self, mut ga: GaParams) -> anyhow::Result<ValidGaParams> {
        if let Some(n) = self.max_iterations {
            ga.max_iterations = n;
        }
        if let Some(n) = self.pop_size {
            ga.pop_size = n;
        }
        match self.confidence.as_deref() {
            Some("fp") => ga.confidence = Confidence::Fp,
            Some("fp-over-tp") => ga.confidence = Confidence::FpOverTp,
            _ => {}
        }
        match self.example_values.as_deref() {
            Some("random") => ga.example_values = ExampleValues::Random,
            Some("best-average-pnew") => ga.example_values = ExampleValues::BestAveragePnew,
            _ => {}
        }
        if let Some(t) = self.threshold {
            ga.threshold = t;
        }
        ga.check().map_err(|e| InputError(e.to_string()).into())
    }
}

impl Args {
    /// The arguments of a bare `qftr`.
    pub fn default_args() -> Self {
        Self {
            scenario: Vec::new(),
            seed: None,
            seeds: None,
            folds: 5,
            out: PathBuf::from("out/paper"),
            quick: false,
            json: false,
            quiet: false,
            no_fresh_seed: false,
            fresh_scenes: 5,
            no_blocked: false,
            method: "qftr".into(),
            candidates: "minima".into(),
            measure: false,
            measure_scenarios: vec!["paper-hall".into(), "corridor".into()],
            ga: GaArgs::default(),
            target: Default::default(),
        }
    }

    /// The GA's parameters: the paper's, reduced with --quick, then the overrides; for the
    /// target `people`, rules that read the width.
    pub fn ga_params(&self, target: Target) -> anyhow::Result<ValidGaParams> {
        let mut ga = GaParams {
            width: !target.is_moving(),
            ..GaParams::default()
        };
        if self.quick {
            ga.max_iterations = 15;
            ga.pop_size = 30;
        }
        self.ga.apply(ga)
    }
}

/// The candidates of a `--candidates` value.
pub fn candidates_of(name: &str) -> anyhow::Result<Candidates> {
    name.parse::<Candidates>().map_err(|e| InputError(e).into())
}

/// The `--method` names, for clap.
pub fn method_parser() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(MethodName::ALL.map(MethodName::as_str))
}

/// The method of a `--method` value clap has checked.
pub fn method_of(name: &str) -> anyhow::Result<MethodName> {
    name.parse::<MethodName>()
        .map_err(|e| InputError(e.to_string()).into())
}

/// Maps a cross-validation error: too many folds or no example is the user's input.
fn cv_error(e: CvError, scenario: &str) -> anyhow::Error {
    match e {
        CvError::Folds(f @ (FoldError::TooFewFolds(_) | FoldError::TooFewScans { .. })) => {
            InputError(format!("scenario `{scenario}`: {f}")).into()
        }
        CvError::Learner {
            source: source @ LearnerError::NoExamples { .. },
            fold,
        } => InputError(format!("scenario `{scenario}`, fold {fold}: {source}")).into(),
        other => anyhow::Error::new(other),
    }
}

/// Maps an error of the bench library's runs to the CLI's (input errors exit 2).
fn paper_error(e: PaperError) -> anyhow::Error {
    match e {
        PaperError::Cv { scenario, source } => cv_error(source, &scenario),
        PaperError::Scenario(e) => scenario_error(e),
        e @ (PaperError::LearnAll { .. }
        | PaperError::CreateDir { .. }
        | PaperError::ReadDir { .. }) => InputError(e.to_string()).into(),
        e => anyhow::Error::new(e),
    }
}

/// A progress bar per stage of the library's runs, on stderr (hidden with `--quiet` or
/// when stderr is not a terminal).
struct Bars {
    quiet: bool,
    bar: Mutex<Option<ProgressBar>>,
}

impl Bars {
    fn new(quiet: bool) -> Self {
        Self {
            quiet,
            bar: Mutex::new(None),
        }
    }

    fn current(&self) -> std::sync::MutexGuard<'_, Option<ProgressBar>> {
        self.bar.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Progress for Bars {
    fn start(&self, stage: &str, len: u64) {
        *self.current() = Some(progress::bar(stage, len, self.quiet));
    }

    fn step(&self, message: Option<String>) {
        if let Some(bar) = self.current().as_ref() {
            if let Some(m) = message {
                bar.set_message(m);
            }
            bar.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.current().take() {
            bar.finish_and_clear();
        }
    }
}

/// The scenes of a run: every (scenario, seed) learned on, the distinct scenarios in order
/// (the fresh scenes test each), the run's name and its seed.
struct Scenes {
    list: Vec<(Scenario, u64)>,
    scens: Vec<Scenario>,
    name: String,
    seed: u64,
}

/// The scenes of `--scenario` and `--seeds` (default `paper-hall`, `quick` with --quick).
fn scenes_of(args: &Args) -> anyhow::Result<Scenes> {
    let names = if args.scenario.is_empty() {
        vec![if args.quick { "quick" } else { "paper-hall" }.to_owned()]
    } else {
        args.scenario.clone()
    };
    let candidates = candidates_of(&args.candidates)?;
    let seeds = args.seeds.as_ref().map_or(&[][..], |s| &s.0[..]);
    let list = resolve_scenes(&names, seeds, args.seed, Some(candidates), &args.target)?;
    let mut scens: Vec<Scenario> = Vec::new();
    for (s, _) in &list {
        if !scens.iter().any(|x| x.name == s.name) {
            scens.push(s.clone());
        }
    }
    let name = union_name(&list);
    let seed = args.seed.unwrap_or(list[0].1);
    Ok(Scenes {
        list,
        scens,
        name,
        seed,
    })
}

/// What the protocols of a run gave, with the seconds of each.
struct Runs {
    cv: CvResult,
    learn_s: f64,
    blocked: Option<ProtocolFigures>,
    blocked_s: f64,
    fresh: Option<FreshScenes>,
    fresh_s: f64,
    measure: Vec<MeasureRow>,
}

/// Runs the protocols on `data` in order: shuffled folds, blocked folds, fresh scenes, and
/// the *measure* table.
fn run_protocols(
    args: &Args,
    scenes: &Scenes,
    data: &Dataset,
    method: MethodName,
    params: &ValidGaParams,
    bars: &Bars,
) -> anyhow::Result<Runs> {
    let (seed, name) = (scenes.seed, scenes.name.as_str());
    let t = Instant::now();
    let cv =
        run_cv(data, args.folds, method, params, seed, "learn", name, bars).map_err(paper_error)?;
    let learn_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let blocked = if args.no_blocked {
        None
    } else {
        Some(
            blocked_protocol(data, args.folds, method, params, seed, name, bars)
                .map_err(paper_error)?,
        )
    };
    let blocked_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let fresh = if args.no_fresh_seed || args.fresh_scenes == 0 {
        None
    } else {
        Some(
            fresh_scenes_test(
                &scenes.scens,
                data,
                method,
                params,
                seed,
                args.folds,
                args.fresh_scenes,
                bars,
            )
            .map_err(paper_error)?,
        )
    };
    let fresh_s = if fresh.is_some() {
        t.elapsed().as_secs_f64()
    } else {
        0.0
    };

    let measure = if args.measure {
        measure(&args.measure_scenarios, params, args.folds, args.seed, bars)
            .map_err(paper_error)?
    } else {
        Vec::new()
    };
    Ok(Runs {
        cv,
        learn_s,
        blocked,
        blocked_s,
        fresh,
        fresh_s,
        measure,
    })
}

/// Prints the summary of `report` (written to `out`).
fn print_summary(report: &Report, out: &std::path::Path) {
    print!("{}", summary(report));
    if report.scenes.len() > 1 {
        println!(
            "learned on {} scenes: {}",
            report.scenes.len(),
            super::scenes::describe(&report.scenes)
        );
    }
    for s in &report.protocols.fresh_scenes_per_scenario {
        let f = &s.figures;
        println!(
            "fresh scenes of `{}`: test % correct {:.2} ± {:.2}, F1 {:.3} ± {:.3}, person F1 {:.3}",
            s.scenario,
            f.percent_correct.mean,
            f.percent_correct.sd,
            f.f1.mean,
            f.f1.sd,
            f.person.map_or(0.0, |p| p.f1.mean)
        );
    }
    println!("wrote {}", out.join("report.json").display());
}

/// Runs `qftr paper`.
pub fn run(mut args: Args) -> CmdResult {
    let started = Instant::now();
    // `--out d/.` is the folder `d`.
    args.out = qftr_scenarios::folder_path(&args.out);
    if args.folds < 2 {
        return Err(InputError(format!("--folds must be at least 2, got {}", args.folds)).into());
    }
    let scenes = scenes_of(&args)?;
    let scen = scenes.scens[0].clone();
    // The scenes label for one target (`--target`, else the scenarios' `dataset.target`).
    let params = args.ga_params(scen.dataset.target)?;
    // Every file goes to a hidden folder beside --out, put in place whole at the end.
    let staged =
        qftr_scenarios::StagedDir::new(&args.out, "report.json").map_err(scenario_error)?;

    let union = build_union(&scenes.list, args.quiet)?;
    let built = &union.built;

    let method = method_of(&args.method)?;
    let bars = Bars::new(args.quiet);
    let runs = run_protocols(&args, &scenes, &built.dataset, method, &params, &bars)?;

    let (fresh_figures, per_scenario, first, kb_all) = match runs.fresh {
        Some(f) => (Some(f.figures), f.per_scenario, Some(f.first), Some(f.kb)),
        None => (None, Vec::new(), None, None),
    };
    let cv = &runs.cv;
    let mut report = Report {
        scenario: scenes.name.clone(),
        seed: scenes.seed,
        folds: args.folds,
        examples: Examples {
            moving: built.dataset.moving(),
            static_: built.dataset.static_count(),
        },
        simulated_s: built.simulated_s,
        version: env!("CARGO_PKG_VERSION").to_owned(),
        scans: ScanCounts {
            total: built.scans,
            sampled: built.sampled_scans,
        },
        ga: serde_json::to_value(params.params()).unwrap_or_default(),
        per_fold: cv.fold_reports(),
        pr_curve: cv.pr_curve(&pr_thresholds()),
        test_fresh_seed: first,
        measure: runs.measure,
        method: method.as_str().to_owned(),
        candidates: args.candidates.clone(),
        protocols: Protocols {
            shuffled: Some(cv_protocol(cv)),
            blocked: runs.blocked,
            fresh_scenes: fresh_figures,
            fresh_scenes_per_scenario: per_scenario,
        },
        scenes: union.scenes.clone(),
        ..Default::default()
    };
    report.summarise_folds();
    let figures = write_figures(
        staged.path(),
        &report,
        cv,
        kb_all.as_ref(),
        &built.dataset,
        &scen.perception,
        scen.dataset.target,
    )
    .map_err(paper_error)
    .with_context(|| format!("writing {}", args.out.display()))?;
    // One total: the run up to its report (figures and models written), the same figure in
    // report.json and on the terminal.
    report.timing_s = Timing {
        simulate: union.simulate_s,
        examples: union.examples_s,
        learn: runs.learn_s,
        fresh_seed: runs.fresh_s,
        blocked: runs.blocked_s,
        total: started.elapsed().as_secs_f64(),
    };
    write_report(
        staged.path(),
        &report,
        &figures,
        cv.folds.len(),
        kb_all.is_some(),
    )
    .map_err(paper_error)
    .with_context(|| format!("writing {}", args.out.display()))?;
    staged.commit().map_err(scenario_error)?;
    if args.json {
        print!("{}", report.to_json());
    } else {
        print_summary(&report, &args.out);
    }
    Ok(Outcome::Ok)
}
