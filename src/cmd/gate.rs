//! `qftr gate`: exit 0 if test % correct reaches a bar, else 1 with a sentence saying by how
//! much. Works from a `report.json` alone, or evaluates a knowledge base on a scenario.

use super::{CmdResult, InputError, Outcome};
use std::path::PathBuf;

/// Arguments of `qftr gate`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["report", "kb"])))]
pub struct Args {
    /// The bar: test % correct (paper's arithmetic) must be at least this.
    #[arg(long, value_name = "X")]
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
    /// Hide progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// Reads `test.percent_correct.mean` from a report file.
pub fn accuracy_from_report(path: &std::path::Path) -> anyhow::Result<f64> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        InputError(format!(
            "{}: line {}, column {}: not JSON: {e}",
            path.display(),
            e.line(),
            e.column()
        ))
    })?;
    v.pointer("/test/percent_correct/mean")
        .and_then(serde_json::Value::as_f64)
        .ok_or_else(|| {
            InputError(format!(
                "{}: field `test.percent_correct.mean` is missing or not a number",
                path.display()
            ))
            .into()
        })
}

/// The gate's verdict: `Ok(sentence)` when `accuracy >= bar`, else `Err(sentence)`.
pub fn verdict(what: &str, accuracy: f64, bar: f64) -> Result<String, String> {
    if accuracy >= bar {
        Ok(format!(
            "gate passed: {what} test % correct {accuracy:.2} meets the bar {bar:.2} (by {:.2} points)",
            accuracy - bar
        ))
    } else {
        Err(format!(
            "gate failed: {what} test % correct {accuracy:.2} is {:.2} points below the bar {bar:.2}",
            bar - accuracy
        ))
    }
}

/// Runs `qftr gate`.
pub fn run(args: Args) -> CmdResult {
    if !args.min_accuracy.is_finite() {
        return Err(InputError(format!(
            "--min-accuracy must be a number, got {}",
            args.min_accuracy
        ))
        .into());
    }
    let (what, accuracy) = match (&args.report, &args.kb, &args.scenario) {
        (Some(report), _, _) => (
            format!("{}:", report.display()),
            accuracy_from_report(report)?,
        ),
        (None, Some(kb), Some(scenario)) => {
            let kb_file = super::eval::read_kb(kb)?;
            let scen = super::eval::resolve_scenario(scenario)?;
            let seed = args.seed.unwrap_or(scen.seed);
            super::eval::warn_if_other_perception(
                &kb_file,
                &scen.perception,
                &format!("`{}`", scen.name),
            );
            let built = super::eval::build(&scen, seed, args.quiet)?;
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
    match verdict(&what, accuracy, args.min_accuracy) {
        Ok(msg) => {
            println!("{msg}");
            Ok(Outcome::Ok)
        }
        Err(msg) => Ok(Outcome::GateFailed(msg)),
    }
}
