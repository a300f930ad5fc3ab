//! `qftr paper`'s learning runs: the `shuffled` and `blocked` protocols
//! ([`crate::protocol`]) cross-validated with progress reports, how a run reports its
//! progress ([`Progress`]) and why it fails ([`PaperError`]). The fresh-scenes protocol is
//! [`crate::fresh`], the *measure* table [`crate::measure`], the files of a run
//! [`crate::paper_files`].

use crate::atomic::WriteError;
use crate::cv::{CvError, CvResult, cross_validate_splits, detection_figures};
use crate::plots::PlotError;
use crate::protocol::{Split, blocked_splits, protocol_figures, shuffled_splits, temporal_window};
use crate::report::ProtocolFigures;
use qftr_core::dataset::Dataset;
use qftr_core::learner::{LearnerError, ValidGaParams};
use qftr_core::method::MethodName;
use qftr_scenarios::ScenarioError;
use thiserror::Error;

/// Why a step of `qftr paper` failed.
#[derive(Debug, Error)]
pub enum PaperError {
    /// A cross-validation of `scenario` failed.
    #[error("scenario `{scenario}`")]
    Cv {
        /// The run's scenario name.
        scenario: String,
        /// The cross-validation's error.
        #[source]
        source: CvError,
    },
    /// Learning on all the patterns of `scenario` failed (the fresh-scenes protocol).
    #[error("scenario `{scenario}`: {learner}")]
    LearnAll {
        /// The run's scenario name.
        scenario: String,
        /// The learner's error (its message is part of this one's).
        learner: LearnerError,
    },
    /// A scenario could not be resolved or simulated.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The front end refused a scan of a fresh scene.
    #[error("seed {seed}: {reason}")]
    Perception {
        /// The scene's seed.
        seed: u64,
        /// What the front end said.
        reason: String,
    },
    /// The GA settings of a *measure* variant are out of range.
    #[error(transparent)]
    Params(#[from] LearnerError),
    /// The output folder could not be created.
    #[error("cannot create {path}: {reason}")]
    CreateDir {
        /// The folder.
        path: String,
        /// The system's message.
        reason: String,
    },
    /// The output folder could not be listed.
    #[error("cannot read {path}: {reason}")]
    ReadDir {
        /// The folder.
        path: String,
        /// The system's message.
        reason: String,
    },
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A stale file could not be removed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

impl PaperError {
    /// Whether the error is the user's input (exit code 2): a scenario the user named, too
    /// many folds, nothing to learn from, an output folder that cannot be made or read. A
    /// cross-validation's other failures are not.
    pub fn is_input(&self) -> bool {
        match self {
            PaperError::Cv { source, .. } => matches!(
                source,
                CvError::Folds(
                    crate::folds::FoldError::TooFewFolds(_)
                        | crate::folds::FoldError::TooFewScans { .. }
                ) | CvError::Learner {
                    source: LearnerError::NoExamples { .. },
                    ..
                }
            ),
            PaperError::Scenario(e) => e.is_input(),
            PaperError::LearnAll { .. }
            | PaperError::CreateDir { .. }
            | PaperError::ReadDir { .. } => true,
            PaperError::Perception { .. }
            | PaperError::Params(_)
            | PaperError::Plot(_)
            | PaperError::Write(_)
            | PaperError::Io(_) => false,
        }
    }
}

/// How a run shows its progress, one stage at a time (the binary draws a progress bar per
/// stage; [`NoProgress`] shows nothing). Steps may be reported from several threads.
pub trait Progress: Sync {
    /// A stage of `len` steps begins.
    fn start(&self, stage: &str, len: u64);
    /// One step of the current stage is done (after showing `message`, when given).
    fn step(&self, message: Option<String>);
    /// The current stage is over.
    fn finish(&self);
}

/// Progress shown nowhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _stage: &str, _len: u64) {}
    fn step(&self, _message: Option<String>) {}
    fn finish(&self) {}
}

fn cv_error(source: CvError, scenario: &str) -> PaperError {
    PaperError::Cv {
        scenario: scenario.to_owned(),
        source,
    }
}

/// Cross-validates `method` on the paper's shuffled folds, a stage `stage` of folds x
/// iterations.
#[allow(clippy::too_many_arguments)]
pub fn run_cv(
    data: &Dataset,
    folds: usize,
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    stage: &str,
    scenario: &str,
    progress: &dyn Progress,
) -> Result<CvResult, PaperError> {
    let splits = shuffled_splits(data, folds, seed).map_err(|e| cv_error(e.into(), scenario))?;
    run_splits(
        data, &splits, method, params, seed, stage, scenario, progress,
    )
}

/// Learns and tests `method` on each split, a stage `stage` of splits x iterations.
#[allow(clippy::too_many_arguments)]
pub fn run_splits(
    data: &Dataset,
    splits: &[Split],
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    stage: &str,
    scenario: &str,
    progress: &dyn Progress,
) -> Result<CvResult, PaperError> {
    progress.start(stage, (splits.len() * params.max_iterations) as u64);
    let cv = cross_validate_splits(data, splits, method, params, seed, &mut |k, s| {
        progress.step(Some(format!(
            "fold {} best fitness {:.3}",
            k + 1,
            s.best_fitness
        )));
    })
    .map_err(|e| cv_error(e, scenario))?;
    progress.finish();
    Ok(cv)
}

/// A protocol's figures from a cross-validation's test folds.
pub fn cv_protocol(cv: &CvResult) -> ProtocolFigures {
    let runs: Vec<_> = cv
        .folds
        .iter()
        .map(|f| detection_figures(&f.detection))
        .collect();
    protocol_figures(&runs)
}

/// The `blocked` protocol: folds of contiguous time blocks, training scans within the
/// temporal window of the test block left out (stage `blocked`).
pub fn blocked_protocol(
    data: &Dataset,
    folds: usize,
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    scenario: &str,
    progress: &dyn Progress,
) -> Result<ProtocolFigures, PaperError> {
    let gap = temporal_window(data);
    let splits = blocked_splits(data, folds, gap).map_err(|e| cv_error(e.into(), scenario))?;
    let cv = run_splits(
        data, &splits, method, params, seed, "blocked", scenario, progress,
    )?;
    Ok(ProtocolFigures {
        gap_scans: Some(gap),
        ..cv_protocol(&cv)
    })
}
