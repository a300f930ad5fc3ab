//! The model of every detection method: a [`KnowledgeBase`] (issue 2), its model-file form
//! (JSON) and how it scores a pattern under the method it names.
//!
//! A knowledge base holds QFTR rules ([`crate::rule::Rule`]) for the rule methods, a random
//! forest for the `geometric-rf` ones, the threshold on the score and the perception settings
//! of the patterns it was learned on. It classifies a pattern as a moving object when the
//! score of its method ([`KnowledgeBase::best`]) reaches the threshold.

use std::fmt;

use super::MethodName;
use super::geometric_rf::Forest;
use crate::pattern::Pattern;
use crate::perception::PerceptionParams;
use crate::rule::Rule;
use crate::target::Target;
use serde::{Deserialize, Serialize};

/// The default classification threshold on the best DOF.
pub const DEFAULT_THRESHOLD: f32 = 0.5;

fn default_threshold() -> f32 {
    DEFAULT_THRESHOLD
}

/// A quantified fuzzy temporal knowledge base: rules for the class *moving object*.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KnowledgeBase {
    /// The rules, in the order the learner selected them.
    pub rules: Vec<Rule>,
    /// A pattern is a moving object when its best DOF is at least this (default 0.5).
    #[serde(default = "default_threshold")]
    pub threshold: f32,
    /// The perception settings (grid, `P_new`, segmentation) of the patterns the rules were
    /// learned on, so that a detector builds the same kind of patterns; None when unknown
    /// (knowledge bases written before this field, or built by hand), and the defaults then
    /// apply.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionParams>,
    /// The method that learned this model and scores patterns with it (`qftr`, the default,
    /// is left out of the JSON, so files written before this field read as `qftr`).
    #[serde(default, skip_serializing_if = "MethodName::is_qftr")]
    pub method: MethodName,
    /// The random forest of the `geometric-rf` methods (None for rule-based methods).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forest: Option<Forest>,
    /// What it was learned to find ([`Target`]; `moving`, the default, is left out of the
    /// JSON, so files written before this field read as `moving`).
    #[serde(default, skip_serializing_if = "Target::is_moving")]
    pub target: Target,
    /// The model for patterns seen while the robot is still (`Pattern::still`), learned on
    /// those alone ([`super::fit_by_phase`]); None (left out of the JSON): one model for all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub still: Option<Box<KnowledgeBase>>,
}

impl From<crate::learner::Learned> for KnowledgeBase {
    /// The knowledge base of the GA's rules, with their threshold.
    fn from(l: crate::learner::Learned) -> Self {
        Self {
            threshold: l.threshold,
            ..Self::new(l.rules)
        }
    }
}

impl KnowledgeBase {
    /// A knowledge base with the default threshold 0.5 and no perception settings.
    pub fn new(rules: Vec<Rule>) -> Self {
        Self {
            rules,
            threshold: DEFAULT_THRESHOLD,
            perception: None,
            method: MethodName::Qftr,
            forest: None,
            target: Target::Moving,
            still: None,
        }
    }

    /// The same rules, recording the perception settings they were learned with.
    pub fn with_perception(self, perception: PerceptionParams) -> Self {
        Self {
            perception: Some(perception),
            ..self
        }
    }

    /// The score of `p` under this model's method and the index of the rule that gave it:
    /// for the rule methods the largest DOF of the rules and the (first) rule that gave it,
    /// `(0.0, None)` when there is no rule or every rule gives 0. A pattern seen while the
    /// robot was still goes to the model for a still robot when there is one; its rules are
    /// numbered after this model's (index `rules.len() + i`).
    pub fn best(&self, p: &Pattern) -> (f32, Option<usize>) {
        match &self.still {
            Some(still) if p.still => {
                let (dof, rule) = still.best(p);
                (dof, rule.map(|i| self.rules.len() + i))
            }
            _ => self.method.method().score(self, p),
        }
    }

    /// The threshold that applies to `p` (the still model's for a still pattern, when there
    /// is one).
    pub fn threshold_for(&self, p: &Pattern) -> f32 {
        match &self.still {
            Some(still) if p.still => still.threshold_for(p),
            _ => self.threshold,
        }
    }

    /// The largest `dof(rule, p)` over the rules and the index of the (first) rule that gave
    /// it; `(0.0, None)` when there is no rule or every rule gives 0.
    pub fn best_rule(
        &self,
        p: &Pattern,
        dof: impl Fn(&Rule, &Pattern) -> f32,
    ) -> (f32, Option<usize>) {
        let mut best = (0.0f32, None);
        for (i, r) in self.rules.iter().enumerate() {
            let d = dof(r, p);
            if d > best.0 {
                best = (d, Some(i));
                if d >= 1.0 {
                    break;
                }
            }
        }
        best
    }

    /// `true` when the best DOF on `p` is at least the threshold (and positive).
    pub fn is_moving(&self, p: &Pattern) -> bool {
        let (dof, rule) = self.best(p);
        rule.is_some() && dof >= self.threshold_for(p)
    }

    /// Pretty, stable, human-readable JSON (`serde_json::to_string_pretty` of the derives).
    /// Floats are written with their shortest exact spelling, so
    /// [`KnowledgeBase::from_json`] gives back an equal value.
    pub fn to_json(&self) -> String {
        // Only maps with non-string keys fail to serialise; a knowledge base has none.
        serde_json::to_string_pretty(self).expect("a knowledge base always serialises")
    }

    /// Parses JSON of [`KnowledgeBase::to_json`]'s shape (a missing `threshold` is 0.5, a
    /// missing `perception` None). Trapezoids are validated; unknown trapezoid and perception
    /// fields are errors, and so are perception settings out of range and forests that
    /// cannot score a pattern ([`Forest::check`]).
    /// The threshold must be in (0, 1]: at 0 a pattern that no rule fires on would count as
    /// detected.
    pub fn from_json(s: &str) -> Result<Self, serde_json::Error> {
        let kb: Self = serde_json::from_str(s)?;
        kb.validate().map_err(serde::de::Error::custom)?;
        Ok(kb)
    }

    /// What [`KnowledgeBase::from_json`] checks beyond the JSON's shape, the still model's
    /// too (its errors start with `still: `).
    fn validate(&self) -> Result<(), String> {
        if !(self.threshold > 0.0 && self.threshold <= 1.0) {
            return Err(format!(
                "threshold must be in (0, 1], got {}",
                self.threshold
            ));
        }
        if let Some(p) = &self.perception {
            p.check().map_err(|e| e.to_string())?;
        }
        if let Some(f) = &self.forest {
            f.check().map_err(|e| e.to_string())?;
        }
        if let Some(still) = &self.still {
            still.validate().map_err(|e| format!("still: {e}"))?;
        }
        Ok(())
    }
}

impl fmt::Display for KnowledgeBase {
    /// One rule per line (`R1: IF ...`), then the threshold.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, r) in self.rules.iter().enumerate() {
            writeln!(f, "R{}: {r}", i + 1)?;
        }
        write!(
            f,
            "moving object when the best DOF of {} rule(s) is >= {}",
            self.rules.len(),
            self.threshold
        )?;
        if let Some(still) = &self.still {
            writeln!(f, "\nwhile the robot is still:")?;
            let n = self.rules.len();
            for (i, r) in still.rules.iter().enumerate() {
                writeln!(f, "R{}: {r}", n + i + 1)?;
            }
            write!(
                f,
                "moving object when the best DOF of {} rule(s) is >= {}",
                still.rules.len(),
                still.threshold
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qftp::Persistence;
    use crate::rule::tests::{close, pattern, rule, rule_strategy, t};
    use proptest::prelude::*;

    #[test]
    fn knowledge_base_display_lists_rules() {
        let kb = KnowledgeBase::new(vec![rule(), rule()]);
        let text = kb.to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], format!("R1: {}", rule()));
        assert!(lines[1].starts_with("R2: IF gap is >= 0.31 m"));
        assert_eq!(
            lines[2],
            "moving object when the best DOF of 2 rule(s) is >= 0.5"
        );
    }

    #[test]
    fn knowledge_base_best_and_threshold() {
        let r = rule();
        let mut weak = rule();
        weak.big_gap = t(0.0, 1.0, 2.0, 2.0); // gap 0.5 -> 0.5
        let kb = KnowledgeBase::new(vec![weak.clone(), r.clone()]);
        assert_eq!(kb.threshold, 0.5);
        let p = pattern(0.5, 5, 4);
        assert_eq!(kb.best(&p), (1.0, Some(1)));
        assert!(kb.is_moving(&p));
        let kb = KnowledgeBase::new(vec![weak]);
        let (d, i) = kb.best(&p);
        assert!(close(d, 0.5));
        assert_eq!(i, Some(0));
        assert!(kb.is_moving(&p));
        let kb = KnowledgeBase {
            threshold: 0.6,
            ..kb
        };
        assert!(!kb.is_moving(&p));
        let empty = KnowledgeBase::new(vec![]);
        assert_eq!(empty.best(&p), (0.0, None));
        assert!(!empty.is_moving(&p));
        // All rules 0: None, and not moving even with threshold 0.
        let kb = KnowledgeBase {
            rules: vec![r],
            threshold: 0.0,
            perception: None,
            method: MethodName::Qftr,
            forest: None,
            target: Target::Moving,
            still: None,
        };
        let p0 = pattern(0.0, 5, 4);
        assert_eq!(kb.best(&p0), (0.0, None));
        assert!(!kb.is_moving(&p0));
    }

    #[test]
    fn a_still_pattern_is_scored_by_the_still_model_with_its_rules_numbered_after() {
        // Driving: one rule giving 0.5 on gap 0.5 (threshold 0.5, moving). Still: the full
        // rule (DOF 1) with threshold 0.6, numbered after the driving rule.
        let r = rule();
        let mut weak = rule();
        weak.big_gap = t(0.0, 1.0, 2.0, 2.0);
        let still = KnowledgeBase {
            threshold: 0.6,
            ..KnowledgeBase::new(vec![weak.clone(), r])
        };
        let kb = KnowledgeBase {
            still: Some(Box::new(still)),
            ..KnowledgeBase::new(vec![weak])
        };
        let driving = pattern(0.5, 5, 4);
        let (d, i) = kb.best(&driving);
        assert!(close(d, 0.5));
        assert_eq!(i, Some(0));
        assert_eq!(kb.threshold_for(&driving), 0.5);
        assert!(kb.is_moving(&driving));
        let still_p = Pattern {
            still: true,
            ..driving
        };
        assert_eq!(kb.best(&still_p), (1.0, Some(2)));
        assert_eq!(kb.threshold_for(&still_p), 0.6);
        assert!(kb.is_moving(&still_p));
        // Without a still model a still pattern is scored like any other.
        let one = KnowledgeBase {
            still: None,
            ..kb.clone()
        };
        assert_eq!(
            one.best(&still_p),
            one.best(&Pattern {
                still: false,
                ..still_p.clone()
            })
        );
        // The file round-trips; the listing names the still rules R2, R3.
        assert_eq!(KnowledgeBase::from_json(&kb.to_json()).unwrap(), kb);
        let text = kb.to_string();
        assert!(text.contains("while the robot is still:\nR2: "), "{text}");
        assert!(text.ends_with("of 2 rule(s) is >= 0.6"), "{text}");
        // A bad still model is named.
        let mut bad = kb;
        bad.still.as_mut().unwrap().threshold = 0.0;
        let e = KnowledgeBase::from_json(&bad.to_json()).unwrap_err();
        assert!(
            e.to_string().contains("still: threshold must be in (0, 1]"),
            "{e}"
        );
    }

    #[test]
    fn json_is_serde_json_compatible() {
        let mut kb = KnowledgeBase::new(vec![rule(), rule()]);
        kb.rules[1].qftp.persistence = Persistence::NonPersistence;
        kb.threshold = 0.55;
        let text = kb.to_json();
        assert_eq!(KnowledgeBase::from_json(&text).unwrap(), kb);
        let theirs: KnowledgeBase = serde_json::from_str(&text).unwrap();
        assert_eq!(theirs, kb);
        assert_eq!(
            KnowledgeBase::from_json(&serde_json::to_string_pretty(&kb).unwrap()).unwrap(),
            kb
        );
        assert_eq!(
            KnowledgeBase::from_json(&serde_json::to_string(&kb).unwrap()).unwrap(),
            kb
        );
        // Stable: same value, same text; the layout is serde_json's pretty layout.
        assert_eq!(text, kb.clone().to_json());
        assert_eq!(text, serde_json::to_string_pretty(&kb).unwrap());
        assert!(text.contains("\"persistence\": \"non-persistence\""));
        let empty = KnowledgeBase::new(vec![]);
        assert_eq!(
            empty.to_json(),
            serde_json::to_string_pretty(&empty).unwrap()
        );
        assert_eq!(KnowledgeBase::from_json(&empty.to_json()).unwrap(), empty);
    }

    #[test]
    fn json_rejects_bad_input() {
        assert!(KnowledgeBase::from_json("").is_err());
        assert!(KnowledgeBase::from_json("{").is_err());
        assert!(KnowledgeBase::from_json("[]").is_err());
        assert!(KnowledgeBase::from_json(r#"{"rules": [], "threshold": 0.5} x"#).is_err());
        assert!(KnowledgeBase::from_json(r#"{"threshold": 0.5}"#).is_err());
        for t in ["0", "-1", "5"] {
            let text = format!(r#"{{"rules": [], "threshold": {t}}}"#);
            let e = KnowledgeBase::from_json(&text).unwrap_err();
            assert!(e.to_string().contains("threshold must be in (0, 1]"), "{e}");
        }
        let kb = KnowledgeBase::new(vec![rule()]);
        let bad = kb.to_json().replacen("\"b\": 0.31", "\"b\": 9.5", 1);
        let e = KnowledgeBase::from_json(&bad).unwrap_err();
        assert!(e.to_string().contains("a <= b <= c <= d"), "{e}");
        let bad = kb.to_json().replace("partial-persistence", "sometimes");
        assert!(KnowledgeBase::from_json(&bad).is_err());
        assert_eq!(
            KnowledgeBase::from_json(r#"{"rules": []}"#)
                .unwrap()
                .threshold,
            0.5
        );
    }

    proptest! {
        /// A knowledge base carries its perception settings through JSON; settings out of
        /// range are refused; one written without them reads None.
        #[test]
        fn perception_settings_round_trip(cell in 0.02f32..0.2, n_max in 0usize..6) {
            let p = PerceptionParams { cell_size_m: cell, n_max, ..PerceptionParams::default() };
            let kb = KnowledgeBase::new(vec![]).with_perception(p.clone());
            let back = KnowledgeBase::from_json(&kb.to_json()).unwrap();
            prop_assert_eq!(back.perception.as_ref(), Some(&p));
            let bad = KnowledgeBase::new(vec![])
                .with_perception(PerceptionParams { cell_size_m: -cell, ..p });
            let err = KnowledgeBase::from_json(&bad.to_json()).unwrap_err().to_string();
            prop_assert!(err.contains("cell_size_m"), "{}", err);
            let old = KnowledgeBase::from_json(r#"{"rules": [], "threshold": 0.5}"#).unwrap();
            prop_assert_eq!(old.perception, None);
            prop_assert!(!KnowledgeBase::new(vec![]).to_json().contains("perception"));
        }

        /// The JSON round trip of a knowledge base is exact (bit-equal floats).
        #[test]
        fn json_round_trip_is_exact(
            rules in prop::collection::vec(rule_strategy(), 0..5),
            threshold in 0.0f32..=1.0,
        ) {
            let kb = KnowledgeBase { rules, threshold, perception: None, method: MethodName::Qftr, forest: None, target: Target::Moving, still: None };
            let text = kb.to_json();
            let back = KnowledgeBase::from_json(&text).unwrap();
            prop_assert_eq!(&back, &kb);
            // Bit-exact, not just ==.
            prop_assert_eq!(back.threshold.to_bits(), kb.threshold.to_bits());
            for (x, y) in back.rules.iter().zip(&kb.rules) {
                prop_assert_eq!(x.big_gap.a().to_bits(), y.big_gap.a().to_bits());
                prop_assert_eq!(x.qftp.high_new.a().to_bits(), y.qftp.high_new.a().to_bits());
            }
            let theirs: KnowledgeBase = serde_json::from_str(&text).unwrap();
            prop_assert_eq!(&theirs, &kb);
        }
    }
}
