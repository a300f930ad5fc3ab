//! Errors of the learner.

/// Why the learner could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnerError {
    /// A parameter of [`GaParams`](super::GaParams) is out of its range.
    #[error("invalid GA parameter `{name}`: {reason}")]
    InvalidParam {
        /// The parameter's field name (as in the TOML settings).
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// The training data hold no moving-object example: there is nothing to learn from.
    #[error("the training data hold no moving-object example ({patterns} patterns in all)")]
    NoExamples {
        /// Number of (static) patterns that were given.
        patterns: usize,
    },
    /// The patterns do not share one `t_before` / `n_max` (they come from different
    /// perception settings), so one chromosome cannot be decoded for all of them.
    #[error(
        "pattern {index} has t_before {t_before} and n_max {n_max}, the first pattern \
         t_before {expected_t_before} and n_max {expected_n_max}"
    )]
    InconsistentPatterns {
        /// Index of the first pattern that differs.
        index: usize,
        /// Its `t_before`.
        t_before: usize,
        /// Its `n_max`.
        n_max: usize,
        /// The first pattern's `t_before`.
        expected_t_before: usize,
        /// The first pattern's `n_max`.
        expected_n_max: usize,
    },
    /// A pattern's `P_new` block is smaller than its `t_before`, `n_max` and `n_cells` say,
    /// or holds a value that is not finite.
    #[error("pattern {index} has a malformed P_new block: {reason}")]
    MalformedPattern {
        /// Index of the pattern in the data.
        index: usize,
        /// What is wrong.
        reason: String,
    },
}
