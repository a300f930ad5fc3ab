//! The learner's settings: [`GaParams`] (unchecked, deserialisable) and [`ValidGaParams`]
//! (checked; the only way to learn).

use super::LearnerError;
use serde::{Deserialize, Serialize};

/// Which reading of the paper's garbled Eq. (11) the confidence of a rule uses
/// (`k` is [`GaParams::confidence_factor`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Confidence {
    /// Eq. (11) read as `1 / (1 + k * fp / tp)`; 0 when `tp = 0`.
    #[default]
    FpOverTp,
    /// Eq. (11) read as `1 / (1 + k * fp)`.
    Fp,
}

impl Confidence {
    /// Eq. (11): the confidence of a rule with true positives `tp` and false positives `fp`
    /// (sums of DOFs), with factor `k`.
    pub fn value(self, tp: f64, fp: f64, k: f64) -> f64 {
        match self {
            Confidence::FpOverTp => {
                if tp > 0.0 {
                    1.0 / (1.0 + k * fp / tp)
                } else {
                    0.0
                }
            }
            Confidence::Fp => 1.0 / (1.0 + k * fp),
        }
    }
}

/// How the `(n_neighbors^l, t_b^l)` pair of an example (Eq. 10) is chosen when its
/// chromosome is built; the paper does not say.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ExampleValues {
    /// One uniform draw per example from `0..=n_max` and `1..=instants`, from the run's seed.
    #[default]
    Random,
    /// The pair with the largest `average_pnew`
    /// ([`Pattern::best_summary`](crate::pattern::Pattern::best_summary)).
    BestAveragePnew,
}

/// How resize (i) picks the initial population from the examples population: the paper says
/// "the first pop_size individuals".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum InitialPopulation {
    /// The `pop_size` fittest (Eq. 14), as resize (ii) picks; ties keep data order.
    #[default]
    Fittest,
    /// The first `pop_size` in data order (the examples' order in the training data).
    First,
}

/// Settings of the evolutionary algorithm of Fig. 7. Defaults are the paper's (Sec. V):
/// 50 iterations, population 50, `p_c` 0.9, `p_m` 0.5, `p_rm` 0.25.
///
/// Deserialised from TOML or JSON with every field optional (missing => default) and unknown
/// keys rejected; becomes usable only through [`GaParams::check`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaParams {
    /// `maxIterations`: iterations of the loop of Fig. 7 (0 keeps the examples population's
    /// best individuals).
    pub max_iterations: usize,
    /// `pop_size`: individuals kept by each resize (> 0).
    pub pop_size: usize,
    /// `p_c`: probability that a pair is crossed (two-point crossover).
    pub p_c: f64,
    /// `p_m`: probability that an offspring is mutated.
    pub p_m: f64,
    /// `p_rm`: probability that a mutation is a random mutation (else a step mutation).
    pub p_rm: f64,
    /// The reading of Eq. (11).
    pub confidence: Confidence,
    /// The factor `k` of Eq. (11) (the paper's 10).
    pub confidence_factor: f64,
    /// How an example's `n_neighbors^l` and `t_b^l` are chosen.
    pub example_values: ExampleValues,
    /// Classification threshold of the learned knowledge base: moving when the best DOF is
    /// at least this (in `(0, 1]`).
    pub threshold: f32,
    /// Whether the persistence kind (Eq. 7, 8 or 9) is a gene that evolves; otherwise every
    /// rule uses partial persistence (Eq. 9), as the paper's.
    pub evolve_persistence: bool,
    /// How the initial population is taken from the examples population.
    pub initial_population: InitialPopulation,
    /// Whether rules also read the pattern's width (the `width` gene and `leg_width`
    /// proposition, an extension for the target `people`); the paper's rules do not.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub width: bool,
}

impl Default for GaParams {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            pop_size: 50,
            p_c: 0.9,
            p_m: 0.5,
            p_rm: 0.25,
            confidence: Confidence::default(),
            confidence_factor: 10.0,
            example_values: ExampleValues::default(),
            threshold: 0.5,
            evolve_persistence: false,
            initial_population: InitialPopulation::default(),
            width: false,
        }
    }
}

/// Largest accepted `pop_size` (each iteration evaluates up to twice as many rules).
pub const MAX_POP_SIZE: usize = 100_000;

fn probability(name: &'static str, p: f64) -> Result<(), LearnerError> {
    if p.is_finite() && (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(LearnerError::InvalidParam {
            name,
            reason: format!("must be a probability in [0, 1], got {p}"),
        })
    }
}

impl GaParams {
    /// Checks every setting and returns the valid parameters, or an error naming the first
    /// bad one (`pop_size must be > 0`, ...).
    pub fn check(&self) -> Result<ValidGaParams, LearnerError> {
        if self.pop_size == 0 || self.pop_size > MAX_POP_SIZE {
            return Err(LearnerError::InvalidParam {
                name: "pop_size",
                reason: format!("must be in 1..={MAX_POP_SIZE}, got {}", self.pop_size),
            });
        }
        probability("p_c", self.p_c)?;
        probability("p_m", self.p_m)?;
        probability("p_rm", self.p_rm)?;
        if !(self.confidence_factor.is_finite() && self.confidence_factor >= 0.0) {
            return Err(LearnerError::InvalidParam {
                name: "confidence_factor",
                reason: format!("must be finite and >= 0, got {}", self.confidence_factor),
            });
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0 && self.threshold <= 1.0) {
            return Err(LearnerError::InvalidParam {
                name: "threshold",
                reason: format!("must be in (0, 1], got {}", self.threshold),
            });
        }
        Ok(ValidGaParams(self.clone()))
    }
}

/// Parameters that passed [`GaParams::check`]: the only kind the learner accepts.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidGaParams(GaParams);

impl ValidGaParams {
    /// The checked settings.
    pub fn params(&self) -> &GaParams {
        &self.0
    }
}

impl std::ops::Deref for ValidGaParams {
    type Target = GaParams;
    fn deref(&self) -> &GaParams {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let p = GaParams::default();
        assert_eq!((p.max_iterations, p.pop_size), (50, 50));
        assert_eq!((p.p_c, p.p_m, p.p_rm), (0.9, 0.5, 0.25));
        assert_eq!(p.confidence_factor, 10.0);
        assert_eq!(p.threshold, 0.5);
        assert!(p.check().is_ok());
    }

    #[test]
    fn check_names_the_bad_field() {
        let bad = |f: &dyn Fn(&mut GaParams)| {
            let mut p = GaParams::default();
            f(&mut p);
            match p.check() {
                Err(LearnerError::InvalidParam { name, .. }) => name,
                other => panic!("expected an error, got {other:?}"),
            }
        };
        assert_eq!(bad(&|p| p.pop_size = 0), "pop_size");
        assert_eq!(bad(&|p| p.pop_size = MAX_POP_SIZE + 1), "pop_size");
        assert_eq!(bad(&|p| p.p_c = 1.5), "p_c");
        assert_eq!(bad(&|p| p.p_m = f64::NAN), "p_m");
        assert_eq!(bad(&|p| p.p_rm = -0.1), "p_rm");
        assert_eq!(bad(&|p| p.confidence_factor = -1.0), "confidence_factor");
        assert_eq!(bad(&|p| p.threshold = 0.0), "threshold");
        assert_eq!(bad(&|p| p.threshold = 1.5), "threshold");
    }

    #[test]
    fn eq11_both_readings_by_hand() {
        // tp 4, fp 2, k 10: 1 / (1 + 10 * 2 / 4) = 1/6; 1 / (1 + 20) = 1/21.
        assert!((Confidence::FpOverTp.value(4.0, 2.0, 10.0) - 1.0 / 6.0).abs() < 1e-12);
        assert!((Confidence::Fp.value(4.0, 2.0, 10.0) - 1.0 / 21.0).abs() < 1e-12);
        assert_eq!(Confidence::FpOverTp.value(0.0, 2.0, 10.0), 0.0);
        assert_eq!(Confidence::Fp.value(0.0, 0.0, 10.0), 1.0);
    }

    #[test]
    fn deserialises_partial_settings_and_rejects_unknown_keys() {
        let p: GaParams = serde_json::from_str(r#"{"pop_size": 20, "confidence": "fp"}"#).unwrap();
        assert_eq!(p.pop_size, 20);
        assert_eq!(p.confidence, Confidence::Fp);
        assert_eq!(p.max_iterations, 50);
        assert!(serde_json::from_str::<GaParams>(r#"{"pop_sise": 20}"#).is_err());
        let p: GaParams =
            serde_json::from_str(r#"{"example_values": "best-average-pnew"}"#).unwrap();
        assert_eq!(p.example_values, ExampleValues::BestAveragePnew);
    }
}
