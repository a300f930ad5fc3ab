//! QFTR rules (Fig. 4) and knowledge bases (issue 2).
//!
//! A [`Rule`] reads "IF gap is big_gap AND P_new(n) is high_new in Q_s of the cells in Q_t of
//! S_t AND beams is high_beams THEN moving object"; its degree of fulfilment on a pattern is
//! the minimum of the three propositions. A [`KnowledgeBase`] classifies a pattern as a moving
//! object when the largest DOF of its rules reaches its threshold.

use std::fmt;

use crate::fuzzy::Trapezoid;
use crate::method::MethodName;
use crate::pattern::Pattern;
use crate::perception::PerceptionParams;
use crate::qftp::{Persistence, Qftp};
use serde::{Deserialize, Serialize};

/// A quantified fuzzy temporal rule for the class *moving object* (Fig. 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// Proposition (3): the label `big_gap` on the pattern's `gap` (metres).
    pub big_gap: Trapezoid,
    /// The window size of Eq. (2) whose `P_new` block the QFTP reads.
    pub n_neighbors: usize,
    /// Proposition (4): the QFTP on `P_new(n_neighbors)`.
    pub qftp: Qftp,
    /// Proposition (5): the label `high_beams` on the pattern's `beams`.
    pub high_beams: Trapezoid,
}

/// `true` when `p`'s `P_new` block has the size its `t_before`, `n_max`, `n_cells` and
/// `instants` claim (so that [`Pattern::view`] cannot panic).
#[inline]
fn well_formed(p: &Pattern) -> bool {
    p.instants <= p.t_before
        && p.n_max
            .checked_add(1)
            .and_then(|n| n.checked_mul(p.t_before))
            .and_then(|n| n.checked_mul(p.n_cells))
            .is_some_and(|len| p.p_new.len() >= len)
}

impl Rule {
    /// Degree of fulfilment on a pattern (Fig. 4): `min(mu_big_gap(gap), QFTP DOF on
    /// P_new(n_neighbors), mu_high_beams(beams))`, in `[0, 1]`. 0 when `n_neighbors >
    /// p.n_max` or the pattern's `P_new` block is malformed. Does not allocate.
    #[inline]
    pub fn dof(&self, p: &Pattern) -> f32 {
        if self.n_neighbors > p.n_max || !well_formed(p) {
            return 0.0;
        }
        let gap = self.big_gap.label(p.gap);
        if gap <= 0.0 {
            return 0.0;
        }
        let beams = gap.min(self.high_beams.label(p.beams as f32));
        if beams <= 0.0 {
            return 0.0;
        }
        beams.min(self.qftp.dof(p.view(self.n_neighbors)))
    }
}

/// Formats a fraction of `[0, 1]` as a percentage with no needless decimals.
fn percent(x: f32) -> String {
    let p = x * 100.0;
    if (p - p.round()).abs() < 0.05 {
        format!("{:.0}", p)
    } else {
        format!("{:.1}", p)
    }
}

/// Formats an instant (a `t_b`) with no needless decimals.
fn instant(x: f32) -> String {
    if (x - x.round()).abs() < 1e-4 {
        format!("{:.0}", x)
    } else {
        format!("{:.2}", x)
    }
}

/// "is >= b" for a right shoulder, "is <a, b, c, d>" otherwise.
fn label(f: &mut fmt::Formatter<'_>, t: &Trapezoid, digits: usize, unit: &str) -> fmt::Result {
    if t.is_right_shoulder() {
        write!(f, "is >= {:.*}{unit}", digits, t.b())
    } else {
        write!(
            f,
            "is <{:.*}, {:.*}, {:.*}, {:.*}>{unit}",
            digits,
            t.a(),
            digits,
            t.b(),
            digits,
            t.c(),
            digits,
            t.d()
        )
    }
}

/// A quantifier on `[0, 1]`: ">= 70 %" for a right shoulder.
fn quantifier(f: &mut fmt::Formatter<'_>, q: &Trapezoid) -> fmt::Result {
    if q.is_right_shoulder() {
        write!(f, ">= {} %", percent(q.b()))
    } else {
        write!(
            f,
            "<{}, {}, {}, {}> %",
            percent(q.a()),
            percent(q.b()),
            percent(q.c()),
            percent(q.d())
        )
    }
}

/// `S_t` as "scans 1-4" (crisp) or "scans 2-3 (partly 1-4)" (fuzzy).
fn scans(f: &mut fmt::Formatter<'_>, s: &Trapezoid) -> fmt::Result {
    let range = |lo: f32, hi: f32| {
        if instant(lo) == instant(hi) {
            format!("scan {}", instant(lo))
        } else {
            format!("scans {}-{}", instant(lo), instant(hi))
        }
    };
    write!(f, "{}", range(s.b(), s.c()))?;
    if s.a() != s.b() || s.c() != s.d() {
        let (lo, hi) = (s.a(), s.d());
        if instant(lo) == instant(hi) {
            write!(f, " (partly {})", instant(lo))?;
        } else {
            write!(f, " (partly {}-{})", instant(lo), instant(hi))?;
        }
    }
    Ok(())
}

impl fmt::Display for Rule {
    /// The paper's sentence, e.g. `IF gap is >= 0.31 m AND P_new(n=3) is >= 0.62 in >= 70 %
    /// of the cells in >= 40 % of scans 1-4 before now AND beams is >= 3 THEN moving object`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "IF gap ")?;
        label(f, &self.big_gap, 2, " m")?;
        write!(f, " AND P_new(n={}) ", self.n_neighbors)?;
        label(f, &self.qftp.high_new, 2, "")?;
        write!(f, " in ")?;
        quantifier(f, &self.qftp.q_s)?;
        write!(f, " of the cells ")?;
        match self.qftp.persistence {
            Persistence::PartialPersistence => {
                write!(f, "in ")?;
                quantifier(f, &self.qftp.q_t)?;
                write!(f, " of ")?;
            }
            Persistence::NonPersistence => write!(f, "in at least one of ")?,
            Persistence::Persistence => write!(f, "throughout ")?,
        }
        scans(f, &self.qftp.s_t)?;
        write!(f, " before now AND beams ")?;
        label(f, &self.high_beams, 0, "")?;
        write!(f, " THEN moving object")
    }
}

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
    pub forest: Option<crate::method::geometric_rf::Forest>,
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
    /// `(0.0, None)` when there is no rule or every rule gives 0.
    pub fn best(&self, p: &Pattern) -> (f32, Option<usize>) {
        self.method.method().score(self, p)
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
        rule.is_some() && dof >= self.threshold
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
    /// cannot score a pattern ([`Forest::check`](crate::method::geometric_rf::Forest::check)).
    /// The threshold must be in (0, 1]: at 0 a pattern that no rule fires on would count as
    /// detected.
    pub fn from_json(s: &str) -> Result<Self, serde_json::Error> {
        let kb: Self = serde_json::from_str(s)?;
        if !(kb.threshold > 0.0 && kb.threshold <= 1.0) {
            return Err(serde::de::Error::custom(format!(
                "threshold must be in (0, 1], got {}",
                kb.threshold
            )));
        }
        if let Some(p) = &kb.perception {
            p.check().map_err(serde::de::Error::custom)?;
        }
        if let Some(f) = &kb.forest {
            f.check().map_err(serde::de::Error::custom)?;
        }
        Ok(kb)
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
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn t(a: f32, b: f32, c: f32, d: f32) -> Trapezoid {
        Trapezoid::new(a, b, c, d).unwrap()
    }

    fn shoulder(b: f32, prec: f32, max: f32) -> Trapezoid {
        Trapezoid::right_shoulder(b, prec, max).unwrap()
    }

    /// The issue's example rule.
    fn rule() -> Rule {
        Rule {
            big_gap: shoulder(0.31, 0.01, 2.0),
            n_neighbors: 1,
            qftp: Qftp {
                high_new: shoulder(0.62, 0.01, 1.0),
                q_s: shoulder(0.7, 0.01, 1.0),
                s_t: t(1.0, 1.0, 4.0, 4.0),
                q_t: shoulder(0.4, 0.01, 1.0),
                persistence: Persistence::PartialPersistence,
            },
            high_beams: shoulder(3.0, 1.0, 20.0),
        }
    }

    /// n_max 1, t_before 4, 2 cells, `instants` of history.
    fn pattern(gap: f32, beams: u32, instants: usize) -> Pattern {
        let mut p_new = vec![0.0; 2 * 4 * 2];
        // n = 1 block: t_b = 1: both high; 2: one high; 3: both high; 4: none.
        p_new[8..16].copy_from_slice(&[0.9, 0.8, 0.9, 0.1, 0.7, 0.95, 0.0, 0.2]);
        Pattern {
            gap,
            beams,
            beam_ids: vec![],
            n_cells: 2,
            t_before: 4,
            n_max: 1,
            instants,
            p_new,
            laser: 0,
            laser_xy: [0.0; 2],
            odom_xy: [0.0; 2],
            shape: Default::default(),
        }
    }

    fn close(x: f32, y: f32) -> bool {
        (x - y).abs() < 1e-5
    }

    #[test]
    fn rule_dof_by_hand() {
        let r = rule();
        // sc: t_b 1 -> Q_s(1) = 1; 2 -> Q_s(0.5) = 0; 3 -> 1; 4 -> 0. Eq. (9) over 1..4:
        // 2 / 4 = 0.5 -> Q_t 1. gap 0.5 -> 1, beams 5 -> 1.
        assert_eq!(r.dof(&pattern(0.5, 5, 4)), 1.0);
        // gap on the slope: 0.305 -> 0.5.
        assert!(close(r.dof(&pattern(0.305, 5, 4)), 0.5));
        // beams below 3 - 1 -> 0.
        assert_eq!(r.dof(&pattern(0.5, 2, 4)), 0.0);
        // beams and gap beyond their universes still count as high / big.
        assert_eq!(r.dof(&pattern(9.0, 400, 4)), 1.0);
        // Q_s at 0.7 with prec 0.01 -> sc of t_b 2 is 0; with S_t = 2..2 the QFTP is 0.
        let mut r2 = r.clone();
        r2.qftp.s_t = t(2.0, 2.0, 2.0, 2.0);
        assert_eq!(r2.dof(&pattern(0.5, 5, 4)), 0.0);
        // Q_t = <0.4, 0.6, 1, 1>: 0.5 -> 0.5.
        let mut r3 = r.clone();
        r3.qftp.q_t = shoulder(0.6, 0.2, 1.0);
        assert!(close(r3.dof(&pattern(0.5, 5, 4)), 0.5));
        // Missing history: only t_b = 1 exists: 1 / 1 -> 1.
        assert_eq!(r3.dof(&pattern(0.5, 5, 1)), 1.0);
        // No history at all: 0.
        assert_eq!(r.dof(&pattern(0.5, 5, 0)), 0.0);
    }

    #[test]
    fn rule_dof_edge_cases() {
        let mut r = rule();
        r.n_neighbors = 2; // > n_max
        assert_eq!(r.dof(&pattern(0.5, 5, 4)), 0.0);
        // A malformed pattern never panics.
        let r = rule();
        let mut p = pattern(0.5, 5, 4);
        p.p_new.truncate(5);
        assert_eq!(r.dof(&p), 0.0);
        let mut p = pattern(0.5, 5, 4);
        p.instants = 9;
        assert_eq!(r.dof(&p), 0.0);
        let mut p = pattern(f32::NAN, 5, 4);
        assert_eq!(r.dof(&p), 0.0);
        p.gap = 0.5;
        p.n_cells = 0;
        p.p_new.clear();
        assert_eq!(r.dof(&p), 0.0);
    }

    #[test]
    fn display_reads_as_the_paper() {
        let mut r = rule();
        r.n_neighbors = 3;
        assert_eq!(
            r.to_string(),
            "IF gap is >= 0.31 m AND P_new(n=3) is >= 0.62 in >= 70 % of the cells in >= 40 % \
             of scans 1-4 before now AND beams is >= 3 THEN moving object"
        );
        r.qftp.s_t = t(1.0, 2.0, 3.0, 5.0);
        r.qftp.persistence = Persistence::Persistence;
        assert_eq!(
            r.to_string(),
            "IF gap is >= 0.31 m AND P_new(n=3) is >= 0.62 in >= 70 % of the cells throughout \
             scans 2-3 (partly 1-5) before now AND beams is >= 3 THEN moving object"
        );
        r.qftp.s_t = t(2.0, 2.0, 2.0, 2.0);
        r.qftp.persistence = Persistence::NonPersistence;
        r.qftp.q_s = shoulder(0.625, 0.01, 1.0);
        assert_eq!(
            r.to_string(),
            "IF gap is >= 0.31 m AND P_new(n=3) is >= 0.62 in >= 62.5 % of the cells in at \
             least one of scan 2 before now AND beams is >= 3 THEN moving object"
        );
    }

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
        };
        let p0 = pattern(0.0, 5, 4);
        assert_eq!(kb.best(&p0), (0.0, None));
        assert!(!kb.is_moving(&p0));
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

    fn shoulder_strategy(max: f32) -> impl Strategy<Value = Trapezoid> {
        (0.0f32..max * 1.2, 0.0f32..max / 10.0).prop_map(move |(b, p)| shoulder(b, p, max))
    }

    fn s_t_strategy() -> impl Strategy<Value = Trapezoid> {
        prop::array::uniform4(1u8..=10).prop_map(|mut p| {
            p.sort();
            t(p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32)
        })
    }

    fn persistence_strategy() -> impl Strategy<Value = Persistence> {
        prop_oneof![
            Just(Persistence::NonPersistence),
            Just(Persistence::Persistence),
            Just(Persistence::PartialPersistence),
        ]
    }

    fn rule_strategy() -> impl Strategy<Value = Rule> {
        (
            shoulder_strategy(2.0),
            0usize..=5,
            shoulder_strategy(1.0),
            shoulder_strategy(1.0),
            s_t_strategy(),
            shoulder_strategy(1.0),
            persistence_strategy(),
            (1u32..30).prop_map(|b| shoulder(b as f32, 1.0, 25.0)),
        )
            .prop_map(
                |(big_gap, n_neighbors, high_new, q_s, s_t, q_t, persistence, high_beams)| Rule {
                    big_gap,
                    n_neighbors,
                    qftp: Qftp {
                        high_new,
                        q_s,
                        s_t,
                        q_t,
                        persistence,
                    },
                    high_beams,
                },
            )
    }

    /// A pattern with n_max 5, t_before 10, 1..8 cells and 0..=10 instants of history.
    fn pattern_strategy() -> impl Strategy<Value = Pattern> {
        (1usize..8, 0usize..=10, 0.0f32..3.0, 1u32..40).prop_flat_map(
            |(n_cells, instants, gap, beams)| {
                prop::collection::vec(0.0f32..=1.0, 6 * 10 * n_cells).prop_map(move |p_new| {
                    Pattern {
                        gap,
                        beams,
                        beam_ids: vec![],
                        n_cells,
                        t_before: 10,
                        n_max: 5,
                        instants,
                        p_new,
                        laser: 0,
                        laser_xy: [0.0; 2],
                        odom_xy: [0.0; 2],
                        shape: Default::default(),
                    }
                })
            },
        )
    }

    proptest! {
        #[test]
        fn rule_dof_is_a_degree(r in rule_strategy(), p in pattern_strategy()) {
            let d = r.dof(&p);
            prop_assert!((0.0..=1.0).contains(&d), "{d}");
        }

        /// Raising gap, beams or any P_new value (all under "big"/"high" labels) never
        /// lowers a rule's DOF.
        #[test]
        fn raising_a_high_value_never_lowers_the_dof(
            r in rule_strategy(), p in pattern_strategy(),
            d_gap in 0.0f32..2.0, d_beams in 0u32..10,
            which in any::<prop::sample::Index>(), d_new in 0.0f32..1.0,
        ) {
            let before = r.dof(&p);
            let mut q = p.clone();
            q.gap += d_gap;
            prop_assert!(r.dof(&q) >= before);
            let mut q = p.clone();
            q.beams += d_beams;
            prop_assert!(r.dof(&q) >= before);
            let mut q = p.clone();
            let i = which.index(q.p_new.len());
            q.p_new[i] = (q.p_new[i] + d_new).min(1.0);
            prop_assert!(r.dof(&q) >= before);
        }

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
            let kb = KnowledgeBase { rules, threshold, perception: None, method: MethodName::Qftr, forest: None };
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
