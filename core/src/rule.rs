//! QFTR rules (Fig. 4).
//!
//! A [`Rule`] reads "IF gap is big_gap AND P_new(n) is high_new in Q_s of the cells in Q_t of
//! S_t AND beams is high_beams THEN moving object"; its degree of fulfilment on a pattern is
//! the minimum of the three propositions. The rules are held by a
//! [`KnowledgeBase`](crate::method::KnowledgeBase) (issue 2), the model of every method.

use std::fmt;

use crate::fuzzy::Trapezoid;
use crate::pattern::Pattern;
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
    /// An extension for the target `people` (not in the paper): the label `leg_width` on the
    /// pattern's width ([`Pattern::width`], metres), a band that tells a leg from a chair leg
    /// or a pillar when newness cannot (a person standing). `None` (the paper's rules): no
    /// such proposition, and the JSON leaves it out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg_width: Option<Trapezoid>,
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
    /// P_new(n_neighbors), mu_high_beams(beams))` (and `mu_leg_width(width)` when the rule has
    /// it), in `[0, 1]`. 0 when `n_neighbors >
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
        let mut beams = gap.min(self.high_beams.label(p.beams as f32));
        if let Some(w) = &self.leg_width {
            beams = beams.min(w.label(p.width()));
        }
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
        match &self.leg_width {
            Some(w) => {
                write!(f, " AND width ")?;
                label(f, w, 2, " m")?;
                write!(f, " THEN person")
            }
            None => write!(f, " THEN moving object"),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    pub(crate) fn t(a: f32, b: f32, c: f32, d: f32) -> Trapezoid {
        Trapezoid::new(a, b, c, d).unwrap()
    }

    pub(crate) fn shoulder(b: f32, prec: f32, max: f32) -> Trapezoid {
        Trapezoid::right_shoulder(b, prec, max).unwrap()
    }

    /// The example rule.
    pub(crate) fn rule() -> Rule {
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
            leg_width: None,
        }
    }

    /// n_max 1, t_before 4, 2 cells, `instants` of history.
    pub(crate) fn pattern(gap: f32, beams: u32, instants: usize) -> Pattern {
        let mut p_new = vec![0.0; 2 * 4 * 2];
        // n = 1 block: t_b = 1: both high; 2: one high; 3: both high; 4: none.
        p_new[8..16].copy_from_slice(&[0.9, 0.8, 0.9, 0.1, 0.7, 0.95, 0.0, 0.2]);
        Pattern {
            still: false,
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

    pub(crate) fn close(x: f32, y: f32) -> bool {
        (x - y).abs() < 1e-5
    }

    /// A rule that also reads the width (target `people`): the band `<0.05, 0.08, 0.2,
    /// 0.25>` m; a pattern without a shape has no width and fulfils none of it.
    #[test]
    fn leg_width_by_hand() {
        let r = Rule {
            leg_width: Some(t(0.05, 0.08, 0.2, 0.25)),
            ..rule()
        };
        let wide = |w: f32| Pattern {
            still: false,
            shape: crate::features::Shape {
                points: vec![[1.0, 0.0], [1.0, w / 2.0], [1.0, w]],
                occluded: [false; 2],
            },
            ..pattern(0.5, 5, 4)
        };
        assert!(close(wide(0.12).width(), 0.12));
        assert_eq!(r.dof(&wide(0.12)), 1.0);
        // On the slopes: 0.065 -> 0.5, 0.2375 -> 0.25; a chair leg (0.03) and a pillar (0.4)
        // -> 0.
        assert!(close(r.dof(&wide(0.065)), 0.5));
        assert!(close(r.dof(&wide(0.2375)), 0.25));
        assert_eq!(r.dof(&wide(0.03)), 0.0);
        assert_eq!(r.dof(&wide(0.4)), 0.0);
        assert!(pattern(0.5, 5, 4).width().is_nan());
        assert_eq!(r.dof(&pattern(0.5, 5, 4)), 0.0);
        // The paper's rule ignores the width.
        assert_eq!(rule().dof(&wide(0.4)), 1.0);
        let text = r.to_string();
        assert!(
            text.ends_with("AND width is <0.05, 0.08, 0.20, 0.25> m THEN person"),
            "{text}"
        );
        assert!(rule().to_string().ends_with("THEN moving object"));
        let json = serde_json::to_value(rule()).unwrap();
        assert!(json.get("leg_width").is_none());
        let back: Rule = serde_json::from_value(serde_json::to_value(&r).unwrap()).unwrap();
        assert_eq!(back, r);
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

    pub(crate) fn rule_strategy() -> impl Strategy<Value = Rule> {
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
                    leg_width: None,
                },
            )
    }

    /// A pattern with n_max 5, t_before 10, 1..8 cells and 0..=10 instants of history.
    fn pattern_strategy() -> impl Strategy<Value = Pattern> {
        (1usize..8, 0usize..=10, 0.0f32..3.0, 1u32..40).prop_flat_map(
            |(n_cells, instants, gap, beams)| {
                prop::collection::vec(0.0f32..=1.0, 6 * 10 * n_cells).prop_map(move |p_new| {
                    Pattern {
                        still: false,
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
    }
}
