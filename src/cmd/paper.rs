//! `qftr paper`: the paper's experiment in simulation (the default command). Simulates the
//! scenario, builds the examples, runs k-fold cross-validation with the paper's GA
//! parameters, prints Table I beside the paper's row with the detection metrics and the
//! timing of each stage, and writes `report.json`, `report.md`, `kb-fold-K.json` and PNG
//! figures. Also the other evaluation protocols (`blocked` folds of contiguous time blocks,
//! `fresh_scenes`: learn on seed s, test on seeds s+1000 ..., on by default), any method
//! behind `--method`, and optionally the *measure* table.

use super::eval::{build, resolve_scenario, scenario_error};
use super::scenes::{Seeds, build_union, resolve_scenes, seeds_arg, union_name};
use super::{CmdResult, InputError, Outcome};
use anyhow::Context;
use qftr_bench::atomic::write_atomic;
use qftr_bench::cv::{
    CvError, CvResult, cross_validate_splits, detection_figures, domains, examples_of, figures,
    fold_seed, pr_thresholds, rule_labels,
};
use qftr_bench::folds::FoldError;
use qftr_bench::markdown::report_md;
use qftr_bench::plots::{membership_png, pr_png};
use qftr_bench::progress;
use qftr_bench::protocol::{
    Split, blocked_splits, protocol_figures, shuffled_splits, temporal_window,
};
use qftr_bench::report::{
    Examples, FreshSeed, MeasureRow, PersonStats, ProtocolFigures, Protocols, Report, ScanCounts,
    ScenarioFigures, Stat, Timing,
};
use qftr_bench::sweep::{PersonLevelError, PersonLevels, person_levels};
use qftr_bench::table::summary;
use qftr_core::candidates::Candidates;
use qftr_core::dataset::Dataset;
use qftr_core::learner::{Confidence, ExampleValues, GaParams, LearnerError, ValidGaParams};
use qftr_core::method::MethodName;
use qftr_core::metrics::{detection, table_figures};
use qftr_scenarios::Scenario;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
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
        }
    }

    /// The GA's parameters: the paper's, reduced with --quick, then the overrides.
    pub fn ga_params(&self) -> anyhow::Result<ValidGaParams> {
        let mut ga = GaParams::default();
        if self.quick {
            ga.max_iterations = 15;
            ga.pop_size = 30;
        }
        self.ga.apply(ga)
    }
}

/// Seed of the fresh-seed test's simulation (the first of the fresh scenes).
pub fn fresh_seed_of(seed: u64) -> u64 {
    seed.wrapping_add(1000)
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

/// Cross-validates `method` on the paper's shuffled folds, with a progress bar of folds x
/// iterations.
#[allow(clippy::too_many_arguments)]
fn run_cv(
    data: &Dataset,
    folds: usize,
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    stage: &str,
    quiet: bool,
    scenario: &str,
) -> anyhow::Result<CvResult> {
    let splits = shuffled_splits(data, folds, seed).map_err(|e| cv_error(e.into(), scenario))?;
    run_splits(data, &splits, method, params, seed, stage, quiet, scenario)
}

/// Learns and tests `method` on each split, with a progress bar of splits x iterations.
#[allow(clippy::too_many_arguments)]
fn run_splits(
    data: &Dataset,
    splits: &[Split],
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    stage: &str,
    quiet: bool,
    scenario: &str,
) -> anyhow::Result<CvResult> {
    let bar = progress::bar(stage, (splits.len() * params.max_iterations) as u64, quiet);
    let cv = cross_validate_splits(data, splits, method, params, seed, &mut |k, s| {
        bar.set_message(format!("fold {} best fitness {:.3}", k + 1, s.best_fitness));
        bar.inc(1);
    })
    .map_err(|e| cv_error(e, scenario))?;
    bar.finish_and_clear();
    Ok(cv)
}

/// A protocol's figures from a cross-validation's test folds.
fn cv_protocol(cv: &CvResult) -> ProtocolFigures {
    let runs: Vec<_> = cv
        .folds
        .iter()
        .map(|f| detection_figures(&f.detection))
        .collect();
    protocol_figures(&runs)
}

/// The `blocked` protocol: folds of contiguous time blocks, training scans within the
/// temporal window of the test block left out.
#[allow(clippy::too_many_arguments)]
fn blocked_protocol(
    data: &Dataset,
    folds: usize,
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    quiet: bool,
    scenario: &str,
) -> anyhow::Result<ProtocolFigures> {
    let gap = temporal_window(data);
    let splits = blocked_splits(data, folds, gap).map_err(|e| cv_error(e.into(), scenario))?;
    let cv = run_splits(
        data, &splits, method, params, seed, "blocked", quiet, scenario,
    )?;
    Ok(ProtocolFigures {
        gap_scans: Some(gap),
        ..cv_protocol(&cv)
    })
}

/// What the fresh-scenes protocol gives: its figures (pooled, and per scenario when there
/// are several), the first scene as the fresh-seed test, and the model learned on all of the
/// run's patterns.
struct FreshScenes {
    figures: ProtocolFigures,
    per_scenario: Vec<ScenarioFigures>,
    first: FreshSeed,
    kb: qftr_core::method::KnowledgeBase,
}

/// The fresh-scenes protocol: learn `method` on all of `data`, test on new simulations of
/// each of `scens` with seeds `s+1000 ... s+1000+scenes-1` (built in parallel; each scene
/// depends on its seed only).
#[allow(clippy::too_many_arguments)]
fn fresh_scenes_test(
    scens: &[Scenario],
    data: &Dataset,
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    folds: usize,
    scenes: usize,
    quiet: bool,
) -> anyhow::Result<FreshScenes> {
    let names = scens
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join("+");
    let all: Vec<_> = data.patterns.iter().collect();
    let bar = progress::bar("learn all", params.max_iterations as u64, quiet);
    let kb = method
        .method()
        .fit(&all, params, fold_seed(seed, folds), &mut |_| bar.inc(1))
        .map_err(|e| InputError(format!("scenario `{names}`: {e}")))?;
    bar.finish_and_clear();
    let seeds: Vec<u64> = (0..scenes as u64)
        .map(|i| fresh_seed_of(seed).wrapping_add(i))
        .collect();
    let jobs: Vec<(&Scenario, u64)> = scens
        .iter()
        .flat_map(|sc| seeds.iter().map(move |&s| (sc, s)))
        .collect();
    let bar = progress::bar("fresh scenes", jobs.len() as u64, quiet);
    let (built, persons): (Vec<_>, Vec<_>) = jobs
        .par_iter()
        .map(|&(scen, s)| -> anyhow::Result<_> {
            let b = build(scen, s, true)?;
            let p = person_levels(scen, s, &kb).map_err(|e| match e {
                PersonLevelError::Scenario(e) => scenario_error(e),
                PersonLevelError::Perception(r) => anyhow::anyhow!("seed {s}: {r}"),
            })?;
            bar.inc(1);
            Ok((b, p))
        })
        .collect::<anyhow::Result<Vec<_>>>()?
        .into_iter()
        .unzip();
    bar.finish_and_clear();
    let person_stats = |persons: &[PersonLevels]| {
        let stat =
            |f: fn(&PersonLevels) -> f64| Stat::of(&persons.iter().map(f).collect::<Vec<_>>());
        PersonStats {
            precision: stat(|p| p.all.precision),
            recall_all: stat(|p| p.all.recall),
            recall_visible: stat(|p| p.visible.recall),
            f1: stat(|p| p.all.f1),
        }
    };
    let runs: Vec<_> = built
        .iter()
        .map(|b| {
            let test: Vec<_> = b.dataset.patterns.iter().collect();
            detection_figures(&detection(&kb, &test))
        })
        .collect();
    let first_test: Vec<_> = built[0].dataset.patterns.iter().collect();
    let first = FreshSeed {
        seed: seeds[0],
        examples: examples_of(&first_test),
        train: figures(&table_figures(&kb, &all)),
        test: figures(&table_figures(&kb, &first_test)),
        detection: runs[0],
    };
    let n = seeds.len();
    let per_scenario = if scens.len() > 1 {
        scens
            .iter()
            .enumerate()
            .map(|(i, sc)| ScenarioFigures {
                scenario: sc.name.clone(),
                figures: ProtocolFigures {
                    seeds: seeds.clone(),
                    person: Some(person_stats(&persons[i * n..(i + 1) * n])),
                    ..protocol_figures(&runs[i * n..(i + 1) * n])
                },
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(FreshScenes {
        figures: ProtocolFigures {
            seeds,
            person: Some(person_stats(&persons)),
            ..protocol_figures(&runs)
        },
        per_scenario,
        first,
        kb,
    })
}

fn measure_row(
    scenario: &str,
    choice: &str,
    variant: &str,
    default: bool,
    cv: &CvResult,
    seconds: f64,
) -> MeasureRow {
    let pcs: Vec<f64> = cv.folds.iter().map(|f| f.test.percent_correct).collect();
    let rules: Vec<f64> = cv.folds.iter().map(|f| f.kb.rules.len() as f64).collect();
    MeasureRow {
        scenario: scenario.to_owned(),
        choice: choice.to_owned(),
        variant: variant.to_owned(),
        default,
        test_percent_correct: Stat::of(&pcs),
        rules: Stat::of(&rules),
        test_detection: detection_figures(&cv.test_detection()),
        seconds,
    }
}

fn confidence_name(c: Confidence) -> &'static str {
    match c {
        Confidence::FpOverTp => "1/(1+k*fp/tp)",
        Confidence::Fp => "1/(1+k*fp)",
    }
}

fn example_values_name(e: ExampleValues) -> &'static str {
    match e {
        ExampleValues::Random => "random draw",
        ExampleValues::BestAveragePnew => "best average_pnew",
    }
}

/// The *measure* table (paper-notes.md): for each scenario, the default settings and one
/// alternative per choice, each by `folds`-fold cross-validation.
fn measure(
    scenarios: &[String],
    params: &ValidGaParams,
    folds: usize,
    seed: Option<u64>,
    quiet: bool,
) -> anyhow::Result<Vec<MeasureRow>> {
    let mut rows = Vec::new();
    let base = params.params().clone();
    for name in scenarios {
        let scen = resolve_scenario(name)?;
        let seed = seed.unwrap_or(scen.seed);
        let built = build(&scen, seed, quiet)?;
        let t = Instant::now();
        let qftr = MethodName::Qftr;
        let cv = run_cv(
            &built.dataset,
            folds,
            qftr,
            params,
            seed,
            "measure",
            quiet,
            name,
        )?;
        let default_s = t.elapsed().as_secs_f64();
        // One choice: the default's row, then the variant's, cross-validated on `data` with
        // `alt` (timed from `started`, so a rebuilt data set counts in the variant's time).
        let mut compare = |choice: &str,
                           default: &str,
                           variant: &str,
                           data: &Dataset,
                           alt: &ValidGaParams,
                           started: Instant|
         -> anyhow::Result<()> {
            let alt_cv = run_cv(data, folds, qftr, alt, seed, "measure", quiet, name)?;
            let alt_s = started.elapsed().as_secs_f64();
            rows.push(measure_row(name, choice, default, true, &cv, default_s));
            rows.push(measure_row(name, choice, variant, false, &alt_cv, alt_s));
            Ok(())
        };
        // Eq. (11) reading.
        let mut alt = base.clone();
        alt.confidence = match base.confidence {
            Confidence::FpOverTp => Confidence::Fp,
            Confidence::Fp => Confidence::FpOverTp,
        };
        compare(
            "Eq. 11",
            confidence_name(base.confidence),
            confidence_name(alt.confidence),
            &built.dataset,
            &alt.check()?,
            Instant::now(),
        )?;
        // Example values.
        let mut alt = base.clone();
        alt.example_values = match base.example_values {
            ExampleValues::Random => ExampleValues::BestAveragePnew,
            ExampleValues::BestAveragePnew => ExampleValues::Random,
        };
        compare(
            "example values",
            example_values_name(base.example_values),
            example_values_name(alt.example_values),
            &built.dataset,
            &alt.check()?,
            Instant::now(),
        )?;
        // Scan matching: a new data set with the front end's setting flipped.
        let mut flipped = scen.clone();
        flipped.perception.scan_matching = !scen.perception.scan_matching;
        let t = Instant::now();
        let built_alt = build(&flipped, seed, quiet)?;
        let on_off = |b: bool| if b { "on" } else { "off" };
        compare(
            "scan matching",
            on_off(scen.perception.scan_matching),
            on_off(flipped.perception.scan_matching),
            &built_alt.dataset,
            params,
            t,
        )?;
    }
    Ok(rows)
}

/// Writes the run's models and figures into `out`: `kb-fold-K.json` (and `kb-all.json` from
/// the fresh-scenes protocol), `rules-fold-K.png`, `pr.png`; returns the figures' names.
fn write_figures(
    out: &Path,
    report: &Report,
    cv: &CvResult,
    kb_all: Option<&qftr_core::method::KnowledgeBase>,
    data: &Dataset,
    perception: &qftr_core::perception::PerceptionParams,
) -> anyhow::Result<Vec<String>> {
    // Each knowledge base records the perception settings of its patterns (eval and detect
    // use them).
    let with_perception = |kb: &qftr_core::method::KnowledgeBase| {
        kb.clone().with_perception(perception.clone()).to_json()
    };
    std::fs::create_dir_all(out)
        .map_err(|e| InputError(format!("cannot create {}: {e}", out.display())))?;
    let mut figures = Vec::new();
    let dom = domains(data);
    for f in &cv.folds {
        write_atomic(
            &out.join(format!("kb-fold-{}.json", f.fold)),
            with_perception(&f.kb).as_bytes(),
        )?;
        let name = format!("rules-fold-{}.png", f.fold);
        let labels: Vec<_> = f.kb.rules.iter().map(rule_labels).collect();
        membership_png(
            &out.join(&name),
            &format!(
                "Membership functions of the {} rule{} learned in fold {} ({})",
                labels.len(),
                if labels.len() == 1 { "" } else { "s" },
                f.fold,
                report.scenario
            ),
            &labels,
            dom,
        )?;
        figures.push(name);
    }
    if let Some(kb) = kb_all {
        write_atomic(&out.join("kb-all.json"), with_perception(kb).as_bytes())?;
    }
    let threshold = cv.folds.first().map(|f| f.kb.threshold).unwrap_or(0.5);
    pr_png(
        &out.join("pr.png"),
        &format!(
            "Precision-recall over the threshold, test folds ({})",
            report.scenario
        ),
        &report.pr_curve,
        threshold,
    )?;
    figures.insert(0, "pr.png".into());
    Ok(figures)
}

/// Writes `report.json` and `report.md` (listing `figures`) into `out`, and removes what an
/// earlier run left there.
fn write_report(
    out: &Path,
    report: &Report,
    figures: &[String],
    folds: usize,
    wrote_kb_all: bool,
) -> anyhow::Result<()> {
    let names: Vec<&str> = figures.iter().map(String::as_str).collect();
    write_atomic(&out.join("report.md"), report_md(report, &names).as_bytes())?;
    write_atomic(&out.join("report.json"), report.to_json().as_bytes())?;
    remove_stale_outputs(out, folds, wrote_kb_all)
}

/// Removes what an earlier run with more folds (or with the fresh-seed test) left in `out`,
/// so the folder holds one run's files only.
fn remove_stale_outputs(out: &Path, folds: usize, wrote_kb_all: bool) -> anyhow::Result<()> {
    let entries = std::fs::read_dir(out)
        .map_err(|e| InputError(format!("cannot read {}: {e}", out.display())))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let fold = name
            .strip_prefix("kb-fold-")
            .and_then(|r| r.strip_suffix(".json"))
            .or_else(|| {
                name.strip_prefix("rules-fold-")
                    .and_then(|r| r.strip_suffix(".png"))
            })
            .and_then(|k| k.parse::<usize>().ok());
        let stale = match fold {
            Some(k) => k >= folds,
            None => name == "kb-all.json" && !wrote_kb_all,
        };
        if stale {
            std::fs::remove_file(entry.path())?;
        }
    }
    Ok(())
}

/// Runs `qftr paper`.
pub fn run(mut args: Args) -> CmdResult {
    let started = Instant::now();
    // `--out d/.` is the folder `d`.
    args.out = qftr_scenarios::folder_path(&args.out);
    if args.folds < 2 {
        return Err(InputError(format!("--folds must be at least 2, got {}", args.folds)).into());
    }
    let params = args.ga_params()?;
    let names = if args.scenario.is_empty() {
        vec![if args.quick { "quick" } else { "paper-hall" }.to_owned()]
    } else {
        args.scenario.clone()
    };
    let candidates = candidates_of(&args.candidates)?;
    let seeds = args.seeds.as_ref().map_or(&[][..], |s| &s.0[..]);
    let list = resolve_scenes(&names, seeds, args.seed, Some(candidates))?;
    // The distinct scenarios, in order: the fresh scenes test each.
    let mut scens: Vec<Scenario> = Vec::new();
    for (s, _) in &list {
        if !scens.iter().any(|x| x.name == s.name) {
            scens.push(s.clone());
        }
    }
    let scen = scens[0].clone();
    let run_name = union_name(&list);
    let seed = args.seed.unwrap_or(list[0].1);
    // Every file goes to a hidden folder beside --out, put in place whole at the end.
    let staged =
        qftr_scenarios::StagedDir::new(&args.out, "report.json").map_err(scenario_error)?;

    let union = build_union(&list, args.quiet)?;
    let built = &union.built;

    let method = method_of(&args.method)?;
    let t = Instant::now();
    let cv = run_cv(
        &built.dataset,
        args.folds,
        method,
        &params,
        seed,
        "learn",
        args.quiet,
        &run_name,
    )?;
    let learn_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let blocked = if args.no_blocked {
        None
    } else {
        Some(blocked_protocol(
            &built.dataset,
            args.folds,
            method,
            &params,
            seed,
            args.quiet,
            &run_name,
        )?)
    };
    let blocked_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let fresh = if args.no_fresh_seed || args.fresh_scenes == 0 {
        None
    } else {
        Some(fresh_scenes_test(
            &scens,
            &built.dataset,
            method,
            &params,
            seed,
            args.folds,
            args.fresh_scenes,
            args.quiet,
        )?)
    };
    let fresh_s = if fresh.is_some() {
        t.elapsed().as_secs_f64()
    } else {
        0.0
    };

    let measure_rows = if args.measure {
        measure(
            &args.measure_scenarios,
            &params,
            args.folds,
            args.seed,
            args.quiet,
        )?
    } else {
        Vec::new()
    };

    let (fresh_figures, per_scenario, first, kb_all) = match fresh {
        Some(f) => (Some(f.figures), f.per_scenario, Some(f.first), Some(f.kb)),
        None => (None, Vec::new(), None, None),
    };
    let mut report = Report {
        scenario: run_name.clone(),
        seed,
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
        measure: measure_rows,
        method: method.as_str().to_owned(),
        candidates: args.candidates.clone(),
        protocols: Protocols {
            shuffled: Some(cv_protocol(&cv)),
            blocked,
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
        &cv,
        kb_all.as_ref(),
        &built.dataset,
        &scen.perception,
    )
    .with_context(|| format!("writing {}", args.out.display()))?;
    // One total: the run up to its report (figures and models written), the same figure in
    // report.json and on the terminal.
    report.timing_s = Timing {
        simulate: union.simulate_s,
        examples: union.examples_s,
        learn: learn_s,
        fresh_seed: fresh_s,
        blocked: blocked_s,
        total: started.elapsed().as_secs_f64(),
    };
    write_report(
        staged.path(),
        &report,
        &figures,
        cv.folds.len(),
        kb_all.is_some(),
    )
    .with_context(|| format!("writing {}", args.out.display()))?;
    staged.commit().map_err(scenario_error)?;
    if args.json {
        print!("{}", report.to_json());
    } else {
        print!("{}", summary(&report));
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
        println!("wrote {}", args.out.join("report.json").display());
    }
    Ok(Outcome::Ok)
}
