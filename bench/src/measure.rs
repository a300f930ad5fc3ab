//! The *measure* table of paper-notes.md (`qftr paper --measure`): on each scenario, the
//! default GA and front-end settings beside one alternative per choice (Eq. 11 reading,
//! example values, scan matching), each by cross-validation.

use crate::cv::{CvResult, detection_figures};
use crate::paper::{PaperError, Progress, run_cv};
use crate::report::{MeasureRow, Stat};
use qftr_core::dataset::Dataset;
use qftr_core::learner::{Confidence, ExampleValues, ValidGaParams};
use qftr_core::method::MethodName;
use qftr_scenarios::expected_frames;
use qftr_scenarios::{BuiltDataset, Scenario, build_dataset};
use std::time::Instant;

/// Simulates `s` with `seed` and builds its labelled patterns (stage `simulate`, one step
/// per frame).
fn build(s: &Scenario, seed: u64, progress: &dyn Progress) -> Result<BuiltDataset, PaperError> {
    progress.start("simulate", expected_frames(s) as u64);
    let built = build_dataset(s, seed, &mut |_, _| progress.step(None))?;
    progress.finish();
    Ok(built)
}

/// One row of the table: `cv` of `variant` for `choice` on `scenario`.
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
/// alternative per choice, each by `folds`-fold cross-validation (stages `simulate` and
/// `measure`).
pub fn measure(
    scenarios: &[String],
    params: &ValidGaParams,
    folds: usize,
    seed: Option<u64>,
    progress: &dyn Progress,
) -> Result<Vec<MeasureRow>, PaperError> {
    let mut rows = Vec::new();
    let base = params.params().clone();
    for name in scenarios {
        let scen = qftr_scenarios::resolve(name)?;
        let seed = seed.unwrap_or(scen.seed);
        let built = build(&scen, seed, progress)?;
        let t = Instant::now();
        let qftr = MethodName::Qftr;
        let cv = run_cv(
            &built.dataset,
            folds,
            qftr,
            params,
            seed,
            "measure",
            name,
            progress,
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
         -> Result<(), PaperError> {
            let alt_cv = run_cv(data, folds, qftr, alt, seed, "measure", name, progress)?;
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
        let built_alt = build(&flipped, seed, progress)?;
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
