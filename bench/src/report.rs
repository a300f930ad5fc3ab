//! `report.json`: the contract's schema (see `contract.md`), plus added fields.
//!
//! The contract's fields keep their names and meaning: `scenario`, `seed`, `folds`,
//! `examples`, `train`, `test`, `test_detection`, `simulated_s`, `timing_s`. Added here:
//! `version`, `per_fold` (the figures and the learned rules of each fold), `pr_curve` (test
//! folds, over the classification threshold), `test_fresh_seed` (the contract's recommended
//! fresh-seed test), `measure` (the *measure* table of paper-notes.md), `method`,
//! `candidates` and `protocols` (`shuffled`, `blocked`, `fresh_scenes`).

use serde::{Deserialize, Serialize};

/// Mean and sample standard deviation of a figure over folds (`{"mean":..,"sd":..}`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1); 0 for fewer than two values.
    pub sd: f64,
}

impl Stat {
    /// Mean and sample standard deviation of `xs` (empty: 0, 0).
    pub fn of(xs: &[f64]) -> Self {
        let m = qftr_core::metrics::mean_sd(xs);
        Self {
            mean: m.mean,
            sd: m.sd,
        }
    }
}

/// Examples in the data set: moving objects and static patterns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Examples {
    /// Moving-object examples.
    pub moving: usize,
    /// Static patterns.
    #[serde(rename = "static")]
    pub static_: usize,
}

/// Table I figures of one knowledge base on one set (paper-notes.md "Table I arithmetic").
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// Rules of the knowledge base.
    pub rules: usize,
    /// Static patterns classified as moving.
    pub fp: usize,
    /// Moving examples classified as static.
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Moving examples of the set (`n_ex`).
    pub n_ex: usize,
    /// `100 * (1 - (fp + fn) / n_ex)`.
    pub percent_correct: f64,
}

impl Figures {
    /// The figures from counts, with the paper's arithmetic: `100 * (1 - (fp + fn) / n_ex)`
    /// (0 when `n_ex` is 0).
    pub fn from_counts(rules: usize, fp: usize, fn_: usize, n_ex: usize) -> Self {
        let percent_correct = if n_ex == 0 {
            0.0
        } else {
            100.0 * (1.0 - (fp + fn_) as f64 / n_ex as f64)
        };
        Self {
            rules,
            fp,
            fn_,
            n_ex,
            percent_correct,
        }
    }
}

/// Table I over folds: mean and sigma of each column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TableStats {
    /// Rules of the knowledge base.
    pub rules: Stat,
    /// False positives.
    pub fp: Stat,
    /// False negatives.
    #[serde(rename = "fn")]
    pub fn_: Stat,
    /// % correct (paper's arithmetic).
    pub percent_correct: Stat,
}

impl TableStats {
    /// Mean and sigma of each column over `folds`.
    pub fn over(folds: &[Figures]) -> Self {
        let col = |f: fn(&Figures) -> f64| Stat::of(&folds.iter().map(f).collect::<Vec<_>>());
        Self {
            rules: col(|f| f.rules as f64),
            fp: col(|f| f.fp as f64),
            fn_: col(|f| f.fn_ as f64),
            percent_correct: col(|f| f.percent_correct),
        }
    }
}

/// Detection metrics over patterns, with true negatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DetectionFigures {
    /// Moving patterns detected.
    pub tp: usize,
    /// Static patterns detected.
    pub fp: usize,
    /// Moving patterns missed.
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Static patterns not detected.
    pub tn: usize,
    /// `tp / (tp + fp)` (0 when nothing was detected).
    pub precision: f64,
    /// `tp / (tp + fn)` (0 when there is nothing to detect).
    pub recall: f64,
    /// Harmonic mean of precision and recall (0 when both are 0).
    pub f1: f64,
}

impl DetectionFigures {
    /// The metrics from the four counts.
    pub fn from_counts(tp: usize, fp: usize, fn_: usize, tn: usize) -> Self {
        let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let precision = ratio(tp, tp + fp);
        let recall = ratio(tp, tp + fn_);
        let f1 = if precision + recall == 0.0 {
            0.0
        } else {
            2.0 * precision * recall / (precision + recall)
        };
        Self {
            tp,
            fp,
            fn_,
            tn,
            precision,
            recall,
            f1,
        }
    }

    /// Adds the counts of `other` and recomputes the ratios.
    pub fn merged(&self, other: &Self) -> Self {
        Self::from_counts(
            self.tp + other.tp,
            self.fp + other.fp,
            self.fn_ + other.fn_,
            self.tn + other.tn,
        )
    }
}

/// Wall-clock time of each stage, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Simulation.
    pub simulate: f64,
    /// Perception and labelling (building the examples).
    pub examples: f64,
    /// Cross-validated learning and evaluation.
    pub learn: f64,
    /// The fresh-seed test (simulation, examples, learning on all, evaluation); 0 if not run.
    /// With the `fresh_scenes` protocol: all of its test scenes.
    #[serde(default)]
    pub fresh_seed: f64,
    /// The `blocked` protocol's cross-validation; 0 if not run.
    #[serde(default)]
    pub blocked: f64,
    /// The whole run.
    pub total: f64,
}

/// One fold of the cross-validation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FoldReport {
    /// Fold index, from 0.
    pub fold: usize,
    /// Table I figures on the training folds.
    pub train: Figures,
    /// Table I figures on the test fold.
    pub test: Figures,
    /// Detection metrics on the test fold.
    pub test_detection: DetectionFigures,
    /// Patterns of the training and test sets.
    pub patterns: Examples,
    /// The learned rules as the paper's sentences.
    pub rules: Vec<String>,
    /// Seconds spent learning this fold.
    pub learn_s: f64,
}

/// One point of the precision-recall curve over the classification threshold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PrPoint {
    /// Classification threshold on the largest DOF.
    pub threshold: f32,
    /// Precision at that threshold.
    pub precision: f64,
    /// Recall at that threshold.
    pub recall: f64,
}

/// The fresh-seed test: trained on every example of the run's seed, tested on a new
/// simulation of the same scenario with another seed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FreshSeed {
    /// Seed of the test simulation.
    pub seed: u64,
    /// Examples of the test simulation.
    pub examples: Examples,
    /// Table I figures of the knowledge base trained on all examples, on its training set.
    pub train: Figures,
    /// Table I figures on the new simulation.
    pub test: Figures,
    /// Detection metrics on the new simulation.
    pub detection: DetectionFigures,
}

/// One row of the *measure* table: a variant of a choice of paper-notes.md and its
/// cross-validated figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeasureRow {
    /// Scenario.
    pub scenario: String,
    /// The choice (e.g. "confidence").
    pub choice: String,
    /// The variant (e.g. "1/(1+k*fp/tp)").
    pub variant: String,
    /// Whether this is the default setting.
    pub default: bool,
    /// Test % correct over folds.
    pub test_percent_correct: Stat,
    /// Rules over folds.
    pub rules: Stat,
    /// Detection metrics over the test folds.
    pub test_detection: DetectionFigures,
    /// Seconds the variant took.
    pub seconds: f64,
}

/// The figures on the people who walk, those standing apart ([`crate::moving_people`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MovingLevel {
    /// True positives, false positives, false negatives (people moving), over every scan.
    pub all: DetectionFigures,
    /// Detections matched with people standing, not scored.
    pub ignored: usize,
    /// Annotations inside the window of people moving.
    pub moving: usize,
    /// Annotations inside the window of people standing.
    pub standing: usize,
    /// The speed above which an annotated person is moving, m/s.
    pub moving_mps: f64,
    /// The people standing matched (`ignored`) over those annotated (`standing`; 0 when there
    /// is none): the recall on people standing.
    #[serde(default)]
    pub standing_recall: f64,
    /// The people standing matched over the detections not matched with people walking
    /// (`ignored / (ignored + fp)`; 0 when there is none): how many of the detections that are
    /// not walkers are people standing (a chair leg is not).
    #[serde(default)]
    pub standing_precision: f64,
}

/// Person-level figures against two sets of people: all the walking people in range, and the
/// visible ones only ([`crate::visible`]: a leg hit by at least 3 beams).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PersonLevels {
    /// Against every walking person in range, occluded ones included.
    pub all: DetectionFigures,
    /// Against the visible walking people in range (its recall is the one to read: a
    /// detection of an occluded person counts as a false positive here).
    pub visible: DetectionFigures,
    /// With the target `people` (where `all` and `visible` count the people standing too):
    /// the visible people split into walking (`all`, those standing "don't care") and
    /// standing (`standing_recall`, `standing_precision`), as a real log's `moving_people`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visible_split: Option<MovingLevel>,
}

/// One evaluation protocol's figures (see [`crate::protocol`]): over its runs (folds, or
/// fresh scenes), the test `percent_correct` (the paper's arithmetic) and pattern F1 as mean
/// and sample sd, and the detection counts pooled.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ProtocolFigures {
    /// Test % correct over runs.
    pub percent_correct: Stat,
    /// Test pattern F1 over runs.
    pub f1: Stat,
    /// Runs (folds or test scenes).
    pub runs: usize,
    /// Detection counts of every run's test patterns, pooled.
    pub detection: DetectionFigures,
    /// Seeds of the test scenes (`fresh_scenes` only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<u64>,
    /// Scans left out between training and test (`blocked` only): the temporal window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_scans: Option<usize>,
    /// Person-level figures over the test scenes (`fresh_scenes` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub person: Option<PersonStats>,
}

/// Person-level figures over runs (walking people in range matched one-to-one within 0.5 m to
/// the detections merged into people): recall over all people in range beside recall over
/// the visible ones (a leg hit by at least 3 beams), so occlusion and the detector's own
/// misses are told apart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PersonStats {
    /// Precision (against all people in range).
    pub precision: Stat,
    /// Recall over all walking people in range, occluded ones included.
    pub recall_all: Stat,
    /// Recall over the visible walking people in range.
    pub recall_visible: Stat,
    /// F1 (against all people in range).
    pub f1: Stat,
}

/// The evaluation protocols of a run (`protocols` in `report.json`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Protocols {
    /// The paper's scan-shuffled folds (Table I).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shuffled: Option<ProtocolFigures>,
    /// Folds of contiguous time blocks with a gap of the temporal window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocked: Option<ProtocolFigures>,
    /// Learn on seed s, test on seeds s+1000 ... (the headline figure).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fresh_scenes: Option<ProtocolFigures>,
    /// With several training scenarios: `fresh_scenes` on each scenario's own test scenes
    /// (`fresh_scenes` pools them all).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fresh_scenes_per_scenario: Vec<ScenarioFigures>,
}

/// `report.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// Seed of the run.
    pub seed: u64,
    /// Folds of the cross-validation (1 for `qftr eval`).
    pub folds: usize,
    /// Examples of the data set.
    pub examples: Examples,
    /// Table I, training columns.
    pub train: TableStats,
    /// Table I, test columns.
    pub test: TableStats,
    /// Detection metrics over all test patterns (folds merged).
    pub test_detection: DetectionFigures,
    /// Simulated seconds.
    pub simulated_s: f64,
    /// Wall-clock time of each stage.
    pub timing_s: Timing,
    /// Version of qftr that wrote the report.
    #[serde(default)]
    pub version: String,
    /// Scans simulated and scans sampled for patterns.
    #[serde(default)]
    pub scans: ScanCounts,
    /// The GA's parameters, as the learner serialises them.
    #[serde(default)]
    pub ga: serde_json::Value,
    /// Each fold.
    #[serde(default)]
    pub per_fold: Vec<FoldReport>,
    /// Precision-recall over the classification threshold, test folds merged.
    #[serde(default)]
    pub pr_curve: Vec<PrPoint>,
    /// The fresh-seed test, when run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_fresh_seed: Option<FreshSeed>,
    /// The *measure* table, when run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub measure: Vec<MeasureRow>,
    /// The detection method (`qftr`, `qftr-no-temporal`, `pnew-threshold`, ...).
    #[serde(default)]
    pub method: String,
    /// How candidates are made (`minima`: the paper's local minima).
    #[serde(default)]
    pub candidates: String,
    /// The evaluation protocols.
    #[serde(default)]
    pub protocols: Protocols,
    /// The scenes (scenario, seed) whose patterns were joined into the training data, in
    /// order (one for a single-scene run; `qftr paper` and `qftr train`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scenes: Vec<SceneEntry>,
    /// Person-level figures against all and against the visible walking people in range
    /// (`qftr eval --scenario`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub person: Option<PersonLevels>,
}

/// One scene (scenario and seed) of a run's training data (`scenes` in `report.json`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneEntry {
    /// Scenario name.
    pub scenario: String,
    /// Seed of its simulation.
    pub seed: u64,
    /// The examples it gave.
    pub examples: Examples,
    /// What its scan indices were shifted by in the joined data set (scenes never share a
    /// scan, so folds over scans keep each scan of each scene whole).
    pub scan_offset: usize,
}

/// The fresh-scenes protocol's figures on one scenario's test scenes, when a run learns on
/// several scenarios.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScenarioFigures {
    /// Scenario name.
    pub scenario: String,
    /// Its fresh scenes' figures (seeds in `seeds`).
    pub figures: ProtocolFigures,
}

/// Scans of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScanCounts {
    /// Scans simulated (every laser sample).
    pub total: usize,
    /// Scans sampled for patterns.
    pub sampled: usize,
}

impl Report {
    /// Table I figures of the folds (training, test), for [`TableStats::over`].
    pub fn fold_figures(folds: &[FoldReport]) -> (Vec<Figures>, Vec<Figures>) {
        (
            folds.iter().map(|f| f.train).collect(),
            folds.iter().map(|f| f.test).collect(),
        )
    }

    /// Fills `train`, `test` and `test_detection` from `per_fold`.
    pub fn summarise_folds(&mut self) {
        let (train, test) = Self::fold_figures(&self.per_fold);
        self.train = TableStats::over(&train);
        self.test = TableStats::over(&test);
        self.test_detection = self
            .per_fold
            .iter()
            .fold(DetectionFigures::default(), |acc, f| {
                acc.merged(&f.test_detection)
            });
        self.folds = self.per_fold.len();
    }

    /// Pretty JSON, with a final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".to_owned());
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_table_i_arithmetic() {
        // paper-notes.md: test fold 246.4 examples, fp 2.2, fn 7.4 => 96.10; training 985.6,
        // fp 11.4, fn 19.6 => 96.85. Scaled by 5 to integers: 1232, 11, 37 => 96.10.
        let t = Figures::from_counts(0, 11, 37, 1232);
        assert!((t.percent_correct - 96.1039).abs() < 1e-3);
        let tr = Figures::from_counts(0, 57, 98, 4928);
        assert!((tr.percent_correct - 96.8547).abs() < 1e-3);
        assert_eq!(Figures::from_counts(3, 0, 0, 0).percent_correct, 0.0);
    }

    #[test]
    fn sample_sd_by_hand() {
        let s = Stat::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert!((s.mean - 5.0).abs() < 1e-12);
        // Sum of squares 32 over n - 1 = 7.
        assert!((s.sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(Stat::of(&[3.0]), Stat { mean: 3.0, sd: 0.0 });
        assert_eq!(Stat::of(&[]), Stat::default());
    }

    #[test]
    fn detection_ratios_by_hand() {
        let d = DetectionFigures::from_counts(8, 2, 2, 100);
        assert!((d.precision - 0.8).abs() < 1e-12);
        assert!((d.recall - 0.8).abs() < 1e-12);
        assert!((d.f1 - 0.8).abs() < 1e-12);
        let z = DetectionFigures::from_counts(0, 0, 0, 5);
        assert_eq!((z.precision, z.recall, z.f1), (0.0, 0.0, 0.0));
        let m = d.merged(&DetectionFigures::from_counts(2, 0, 8, 0));
        assert_eq!((m.tp, m.fp, m.fn_, m.tn), (10, 2, 10, 100));
        assert!((m.recall - 0.5).abs() < 1e-12);
    }

    #[test]
    fn json_has_the_contract_keys() {
        let mut r = Report {
            scenario: "paper-hall".into(),
            seed: 1,
            ..Default::default()
        };
        r.per_fold = vec![
            FoldReport {
                train: Figures::from_counts(20, 10, 20, 1000),
                test: Figures::from_counts(20, 2, 8, 250),
                test_detection: DetectionFigures::from_counts(242, 2, 8, 900),
                ..Default::default()
            },
            FoldReport {
                fold: 1,
                train: Figures::from_counts(30, 12, 18, 1000),
                test: Figures::from_counts(30, 3, 7, 250),
                test_detection: DetectionFigures::from_counts(243, 3, 7, 800),
                ..Default::default()
            },
        ];
        r.summarise_folds();
        assert_eq!(r.folds, 2);
        assert_eq!(r.test.rules.mean, 25.0);
        assert_eq!(r.test_detection.tn, 1700);
        let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        for k in [
            "scenario",
            "seed",
            "folds",
            "examples",
            "train",
            "test",
            "test_detection",
            "simulated_s",
            "timing_s",
        ] {
            assert!(v.get(k).is_some(), "missing {k}");
        }
        assert!(v["examples"].get("static").is_some());
        assert!(v["test"]["fn"].get("sd").is_some());
        assert!(v["test"]["percent_correct"].get("mean").is_some());
        assert!(v["test_detection"].get("fn").is_some());
        for k in ["simulate", "examples", "learn", "total"] {
            assert!(v["timing_s"].get(k).is_some(), "missing timing {k}");
        }
        assert!(v.get("test_fresh_seed").is_none());
        let back: Report = serde_json::from_str(&r.to_json()).unwrap();
        // serde_json's float parsing may differ in the last bit: compare the counts.
        assert_eq!(back.per_fold.len(), 2);
        assert_eq!(back.test.fp.mean, r.test.fp.mean);
        assert_eq!(back.per_fold[1].test, r.per_fold[1].test);
    }

    #[test]
    fn a_minimal_contract_report_parses() {
        let s = r#"{"scenario":"paper-hall","seed":1,"folds":5,
          "examples":{"moving":1232,"static":0},
          "train":{"rules":{"mean":0.0,"sd":0.0},"fp":{"mean":0.0,"sd":0.0},
                   "fn":{"mean":0.0,"sd":0.0},"percent_correct":{"mean":0.0,"sd":0.0}},
          "test":{"rules":{"mean":0.0,"sd":0.0},"fp":{"mean":0.0,"sd":0.0},
                  "fn":{"mean":0.0,"sd":0.0},"percent_correct":{"mean":96.5,"sd":0.0}},
          "test_detection":{"tp":0,"fp":0,"fn":0,"tn":0,"precision":0.0,"recall":0.0,"f1":0.0},
          "simulated_s":67.0,
          "timing_s":{"simulate":0.0,"examples":0.0,"learn":0.0,"total":0.0}}"#;
        let r: Report = serde_json::from_str(s).unwrap();
        assert_eq!(r.test.percent_correct.mean, 96.5);
        assert_eq!(r.examples.moving, 1232);
    }
}
