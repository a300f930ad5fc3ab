//! Labelled patterns: what the learner trains on and the metrics count.

use crate::pattern::Pattern;
use serde::{Deserialize, Serialize};

/// A pattern with its ground-truth class and the scan it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabeledPattern {
    /// The pattern.
    pub pattern: Pattern,
    /// `true` for a moving object (an example), `false` for a static pattern.
    pub moving: bool,
    /// Index of the scan (frame) it was segmented from; static patterns follow their scan's
    /// cross-validation fold.
    pub scan: usize,
}

/// A set of labelled patterns from the sampled scans of one or more runs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// The patterns, in scan order.
    pub patterns: Vec<LabeledPattern>,
}

impl Dataset {
    /// Number of moving-object examples.
    pub fn moving(&self) -> usize {
        self.patterns.iter().filter(|p| p.moving).count()
    }

    /// Number of static patterns.
    pub fn static_count(&self) -> usize {
        self.patterns.len() - self.moving()
    }
}
