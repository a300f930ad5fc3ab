//! `qftr gate`: exit 0 if test % correct reaches a bar, else 1 with a sentence saying by how
//! much. Works from a `report.json` alone, or evaluates a knowledge base on a scenario.
//! `--junit FILE` also writes the verdict as a JUnit XML report for CI systems.

use super::{CmdResult, InputError, Outcome};
use std::path::PathBuf;

/// Arguments of `qftr gate`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["report", "kb"])))]
pub struct Args {
    /// The bar: test % correct (paper's arithmetic) must be at least this (0-100).
    // Negative numbers are values, so that `--min-accuracy -1` gets the range message.
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub min_accuracy: f64,
    /// A `report.json` written by `qftr paper` or `qftr eval --json`: its
    /// `test.percent_correct.mean` is compared with the bar.
    #[arg(long, value_name = "report.json", conflicts_with_all = ["kb", "scenario"])]
    pub report: Option<PathBuf>,
    /// A knowledge base to evaluate on `--scenario`.
    #[arg(long, value_name = "KB.json", requires = "scenario")]
    pub kb: Option<PathBuf>,
    /// The scenario (built-in name or TOML file) to simulate and evaluate `--kb` on.
    #[arg(long, value_name = "S", requires = "kb")]
    pub scenario: Option<String>,
    /// Seed of the simulation (default: the scenario's).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Also write the verdict as a JUnit XML report (one test case per bar), which CI
    /// systems display; written even when the gate fails.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Reads `test.percent_correct.mean` from a report file.
pub fn accuracy_from_report(path: &std::path::Path) -> anyhow::Result<f64> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
    qftr_bench::gate::accuracy_from_report(&text, &path.display().to_string())
        .map_err(|e| InputError(e.to_string()).into())
}

/// Runs `qftr gate`.
pub fn run(args: Args) -> CmdResult {
    let bar = qftr_bench::gate::check_bar("--min-accuracy", args.min_accuracy)
        .map_err(|e| InputError(e.to_string()))?;
    let (what, accuracy) = match (&args.report, &args.kb, &args.scenario) {
        (Some(report), _, _) => (
            format!("{}:", report.display()),
            accuracy_from_report(report)?,
        ),
        (None, Some(kb), Some(scenario)) => {
            let kb_file = super::common::read_kb(kb)?;
            let scen = super::common::resolve_scenario(scenario)?;
            let seed = args.seed.unwrap_or(scen.seed);
            super::common::warn_if_other_perception(
                &kb_file,
                &scen.perception,
                &format!("`{}`", scen.name),
            );
            let built = super::common::build(&scen, seed, args.quiet)?;
            let refs: Vec<_> = built.dataset.patterns.iter().collect();
            let f = qftr_core::metrics::table_figures(&kb_file, &refs);
            if f.n_ex == 0 {
                // % correct is relative to the moving examples: with none it measures nothing.
                return Err(InputError(format!(
                    "scenario `{}` (seed {seed}) has no moving-object example to gate on \
                     ({} static patterns)",
                    scen.name,
                    refs.len()
                ))
                .into());
            }
            (
                format!("{} on `{}` (seed {seed}):", kb.display(), scen.name),
                f.percent_correct,
            )
        }
        _ => {
            return Err(InputError(
                "give --report report.json, or --kb KB.json with --scenario S".into(),
            )
            .into());
        }
    };
    let bars = [qftr_bench::gate::Bar::min_accuracy(&what, accuracy, bar)];
    if let Some(path) = &args.junit {
        qftr_bench::junit::write(path, "qftr gate", &bars)?;
    }
    let verdicts: Vec<String> = bars.iter().map(|b| b.sentence()).collect();
    if bars.iter().all(|b| b.passed()) {
        println!("{}", verdicts.join("\n"));
        Ok(Outcome::Ok)
    } else {
        Ok(Outcome::GateFailed(verdicts.join("\n")))
    }
}
