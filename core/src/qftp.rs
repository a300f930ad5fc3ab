//! Quantified fuzzy temporal propositions: Eq. (6) to (9) (issue 2).
//!
//! Proposition (4) of Fig. 4, "`P_new(n)` is `high_new` in `Q_s` of the cells in `Q_t` of
//! `S_t`", evaluated on a `t_b x cells` [`PnewView`]. The view holds only the instants for which
//! history exists: older instants are left out of every sum, minimum and maximum (they are not
//! zeros). A zero denominator (no cells, or `S_t` empty over the available instants) gives DOF 0.
//! Nothing here allocates.

use crate::fuzzy::Trapezoid;
use crate::pattern::PnewView;
use serde::{Deserialize, Serialize};

/// The temporal persistence of a QFTP (Sec. III): how the spatial degrees `sc(tau_p)` of the
/// instants of `S_t` combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Persistence {
    /// Eq. (7): fulfilled in at least one instant of `S_t`.
    NonPersistence,
    /// Eq. (8): fulfilled throughout `S_t`.
    Persistence,
    /// Eq. (9): fulfilled in `Q_t` of `S_t` (the form the paper learns).
    #[default]
    PartialPersistence,
}

/// A quantified fuzzy temporal proposition on `P_new` (Fig. 4, proposition 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Qftp {
    /// The label `high_new` on `P_new` values.
    pub high_new: Trapezoid,
    /// The spatial quantifier `Q_s` on the fraction of cells (on `[0, 1]`).
    pub q_s: Trapezoid,
    /// The temporal reference `S_t` on the instants `t_b = 1..=T_BEFORE` before now.
    pub s_t: Trapezoid,
    /// The temporal quantifier `Q_t` on the fraction of `S_t` (on `[0, 1]`); used by Eq. (9).
    pub q_t: Trapezoid,
    /// Which of Eq. (7), (8), (9) evaluates the proposition.
    pub persistence: Persistence,
}

/// Eq. (6): the non-temporal degree `sc(tau_p)` of one instant, `mu_Qs` of the mean over the
/// cells of `mu_high_new(P_new)` (`S_s` is "each cell", degree 1). An empty row gives 0.
#[inline]
pub fn spatial(row: &[f32], high_new: &Trapezoid, q_s: &Trapezoid) -> f32 {
    if row.is_empty() {
        return 0.0;
    }
    // Four interleaved partial sums (a fixed order: reproducible) shorten the chain of
    // dependent additions.
    let quads = row.chunks_exact(4);
    let rest = quads.remainder();
    let mut s = [0.0f32; 4];
    for c in quads {
        s[0] += high_new.label(c[0]);
        s[1] += high_new.label(c[1]);
        s[2] += high_new.label(c[2]);
        s[3] += high_new.label(c[3]);
    }
    let mut sum = (s[0] + s[1]) + (s[2] + s[3]);
    for &x in rest {
        sum += high_new.label(x);
    }
    q_s.label(sum / row.len() as f32)
}

/// `mu_St(t_b)` for `t_b = 1..=instants`, zipped with `sc(t_b)` (Eq. 6).
#[inline]
fn instants<'a>(
    view: PnewView<'a>,
    high_new: &'a Trapezoid,
    q_s: &'a Trapezoid,
    s_t: &'a Trapezoid,
) -> impl Iterator<Item = (f32, f32)> + 'a {
    (1..=view.instants()).map(move |t_b| {
        let mu_t = s_t.membership(t_b as f32);
        let sc = if mu_t > 0.0 {
            spatial(view.row(t_b), high_new, q_s)
        } else {
            0.0
        };
        (sc, mu_t)
    })
}

/// `true` when the view can give no degree: no cells or no instants.
#[inline]
fn empty(view: &PnewView<'_>) -> bool {
    view.cells() == 0 || view.instants() == 0
}

/// Eq. (7), non-persistence: `max over tau_p of sc(tau_p) ^ mu_St(tau_p)`. No cells or no
/// instants give 0.
pub fn non_persistence(
    view: PnewView<'_>,
    high_new: &Trapezoid,
    q_s: &Trapezoid,
    s_t: &Trapezoid,
) -> f32 {
    if empty(&view) {
        return 0.0;
    }
    instants(view, high_new, q_s, s_t).fold(0.0, |acc, (sc, mu_t)| acc.max(sc.min(mu_t)))
}

/// Eq. (8), persistence: `min over tau_p of sc(tau_p) v (1 - mu_St(tau_p))`. No cells, no
/// instants, or `S_t` empty over the available instants give 0 (nothing to persist through).
///
/// When `S_t` reaches degree 1 at an available instant, Eq. (8) <= Eq. (7) for the same data.
pub fn persistence(
    view: PnewView<'_>,
    high_new: &Trapezoid,
    q_s: &Trapezoid,
    s_t: &Trapezoid,
) -> f32 {
    if empty(&view) {
        return 0.0;
    }
    let (dof, support) = instants(view, high_new, q_s, s_t)
        .fold((1.0f32, 0.0f32), |(dof, support), (sc, mu_t)| {
            (dof.min(sc.max(1.0 - mu_t)), support + mu_t)
        });
    if support > 0.0 { dof } else { 0.0 }
}

/// Eq. (9), partial persistence: `mu_Qt( sum sc(tau_p) ^ mu_St(tau_p) / sum mu_St(tau_p) )`
/// over the available instants. A zero denominator (no cells, no instants, `S_t` empty over
/// them) gives 0.
pub fn partial_persistence(
    view: PnewView<'_>,
    high_new: &Trapezoid,
    q_s: &Trapezoid,
    s_t: &Trapezoid,
    q_t: &Trapezoid,
) -> f32 {
    if empty(&view) {
        return 0.0;
    }
    let (num, den) = instants(view, high_new, q_s, s_t)
        .fold((0.0f32, 0.0f32), |(num, den), (sc, mu_t)| {
            (num + sc.min(mu_t), den + mu_t)
        });
    if den > 0.0 { q_t.label(num / den) } else { 0.0 }
}

impl Qftp {
    /// The DOF of the proposition on a `P_new` view: Eq. (7), (8) or (9) by
    /// [`Qftp::persistence`]. In `[0, 1]`.
    #[inline]
    pub fn dof(&self, view: PnewView<'_>) -> f32 {
        match self.persistence {
            Persistence::NonPersistence => {
                non_persistence(view, &self.high_new, &self.q_s, &self.s_t)
            }
            Persistence::Persistence => persistence(view, &self.high_new, &self.q_s, &self.s_t),
            Persistence::PartialPersistence => {
                partial_persistence(view, &self.high_new, &self.q_s, &self.s_t, &self.q_t)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn t(a: f32, b: f32, c: f32, d: f32) -> Trapezoid {
        Trapezoid::new(a, b, c, d).unwrap()
    }

    fn close(x: f32, y: f32) -> bool {
        (x - y).abs() < 1e-5
    }

    /// high_new = <0.4, 0.6, 1, 1>: 0.5 -> 0.5, 0.45 -> 0.25, >= 0.6 -> 1, <= 0.4 -> 0.
    fn high_new() -> Trapezoid {
        t(0.4, 0.6, 1.0, 1.0)
    }

    /// Q_s = <0.25, 0.75, 1, 1>: 0.5 -> 0.5.
    fn q_s() -> Trapezoid {
        t(0.25, 0.75, 1.0, 1.0)
    }

    #[test]
    fn eq6_by_hand() {
        // mu = 1, 0.5, 0, 0.25: mean 0.4375; Q_s(0.4375) = (0.4375 - 0.25) / 0.5 = 0.375.
        assert!(close(
            spatial(&[0.9, 0.5, 0.1, 0.45], &high_new(), &q_s()),
            0.375
        ));
        // All high: mean 1, Q_s 1.
        assert_eq!(spatial(&[0.6, 0.7, 1.0], &high_new(), &q_s()), 1.0);
        // Two of four high: mean 0.5, Q_s 0.5.
        assert!(close(
            spatial(&[0.9, 0.9, 0.0, 0.2], &high_new(), &q_s()),
            0.5
        ));
        // Edge: no cells.
        assert_eq!(spatial(&[], &high_new(), &q_s()), 0.0);
    }

    /// Rows of 2 cells with sc = 1, 0.5, 0 (t_b = 1, 2, 3) under high_new and
    /// Q_s = <0, 1, 1, 1> (identity on [0, 1]).
    fn three_instants() -> Vec<f32> {
        vec![0.9, 0.9, 0.9, 0.0, 0.0, 0.1]
    }

    fn q_id() -> Trapezoid {
        t(0.0, 1.0, 1.0, 1.0)
    }

    #[test]
    fn eq7_by_hand() {
        let v = three_instants();
        let view = PnewView::new(&v, 2, 3);
        // S_t = <0, 1, 1, 3>: mu = 1, 0.5, 0. max(min(1,1), min(.5,.5), min(0,0)) = 1.
        assert_eq!(
            non_persistence(view, &high_new(), &q_id(), &t(0.0, 1.0, 1.0, 3.0)),
            1.0
        );
        // S_t = <1, 2, 3, 3>: mu = 0, 1, 1. max(0, 0.5, 0) = 0.5.
        assert!(close(
            non_persistence(view, &high_new(), &q_id(), &t(1.0, 2.0, 3.0, 3.0)),
            0.5
        ));
        // S_t = <2, 3, 3, 3>: only t_b = 3 with sc 0.
        assert_eq!(
            non_persistence(view, &high_new(), &q_id(), &t(2.0, 3.0, 3.0, 3.0)),
            0.0
        );
        // Edge: S_t beyond the history (t_b 5..7 of a 3-instant view), and no cells.
        assert_eq!(
            non_persistence(view, &high_new(), &q_id(), &t(5.0, 5.0, 7.0, 7.0)),
            0.0
        );
        assert_eq!(
            non_persistence(PnewView::new(&[], 0, 3), &high_new(), &q_id(), &q_id()),
            0.0
        );
    }

    #[test]
    fn eq8_by_hand() {
        let v = three_instants();
        let view = PnewView::new(&v, 2, 3);
        // S_t = <1, 1, 1, 3>: mu = 1, 0.5, 0 -> min(max(1,0), max(.5,.5), max(0,1)) = 0.5.
        assert!(close(
            persistence(view, &high_new(), &q_id(), &t(1.0, 1.0, 1.0, 3.0)),
            0.5
        ));
        // S_t = <1, 1, 1, 1>: only t_b = 1 counts, sc 1.
        assert_eq!(
            persistence(view, &high_new(), &q_id(), &t(1.0, 1.0, 1.0, 1.0)),
            1.0
        );
        // S_t = <1, 1, 3, 3>: throughout 1..3, min sc = 0.
        assert_eq!(
            persistence(view, &high_new(), &q_id(), &t(1.0, 1.0, 3.0, 3.0)),
            0.0
        );
        // Edge: S_t empty over the available instants -> 0, not a vacuous 1.
        assert_eq!(
            persistence(view, &high_new(), &q_id(), &t(4.0, 5.0, 6.0, 7.0)),
            0.0
        );
        // Edge: missing history is left out, not a zero: a 1-instant view with sc 1 and
        // S_t = <1, 1, 3, 3> persists (t_b = 2, 3 do not exist).
        assert_eq!(
            persistence(
                PnewView::new(&v[..2], 2, 1),
                &high_new(),
                &q_id(),
                &t(1.0, 1.0, 3.0, 3.0)
            ),
            1.0
        );
    }

    #[test]
    fn eq9_by_hand() {
        let v = three_instants();
        let view = PnewView::new(&v, 2, 3);
        let q_t = t(0.0, 0.5, 1.0, 1.0); // 0.25 -> 0.5, >= 0.5 -> 1
        // S_t = <1, 1, 3, 3>: (1 + 0.5 + 0) / 3 = 0.5 -> Q_t 1.
        assert_eq!(
            partial_persistence(view, &high_new(), &q_id(), &t(1.0, 1.0, 3.0, 3.0), &q_t),
            1.0
        );
        // S_t = <1, 2, 3, 3>: mu 0, 1, 1: (0.5 + 0) / 2 = 0.25 -> Q_t 0.5.
        assert!(close(
            partial_persistence(view, &high_new(), &q_id(), &t(1.0, 2.0, 3.0, 3.0), &q_t),
            0.5
        ));
        // S_t = <0, 1, 1, 3>: mu 1, 0.5, 0: (min(1,1) + min(.5,.5)) / 1.5 = 1 -> 1.
        // With Q_t = <0.8, 1, 1, 1>, 1 -> 1; and with S_t = <1, 2, 2, 4>: mu 0, 1, 0.5:
        // (0.5 + 0) / 1.5 = 1/3 -> Q_t(1/3) = 2/3 under <0, 0.5, 1, 1>.
        assert_eq!(
            partial_persistence(
                view,
                &high_new(),
                &q_id(),
                &t(0.0, 1.0, 1.0, 3.0),
                &t(0.8, 1.0, 1.0, 1.0)
            ),
            1.0
        );
        assert!(close(
            partial_persistence(view, &high_new(), &q_id(), &t(1.0, 2.0, 2.0, 4.0), &q_t),
            2.0 / 3.0
        ));
        // Edge: missing history left out of both sums. A 2-instant view (sc 1, 0.5) with
        // S_t = <1, 1, 10, 10>: (1 + 0.5) / 2 = 0.75, not (1.5) / 10.
        let q_lin = q_id();
        assert!(close(
            partial_persistence(
                PnewView::new(&v[..4], 2, 2),
                &high_new(),
                &q_id(),
                &t(1.0, 1.0, 10.0, 10.0),
                &q_lin
            ),
            0.75
        ));
        // Edge: zero denominator (S_t beyond the history, no instants, no cells).
        assert_eq!(
            partial_persistence(view, &high_new(), &q_id(), &t(4.0, 5.0, 5.0, 6.0), &q_t),
            0.0
        );
        assert_eq!(
            partial_persistence(
                PnewView::new(&[], 2, 0),
                &high_new(),
                &q_id(),
                &q_id(),
                &q_t
            ),
            0.0
        );
        assert_eq!(
            partial_persistence(
                PnewView::new(&[], 0, 3),
                &high_new(),
                &q_id(),
                &q_id(),
                &q_t
            ),
            0.0
        );
    }

    #[test]
    fn dof_dispatches_on_persistence() {
        let v = three_instants();
        let view = PnewView::new(&v, 2, 3);
        let mut q = Qftp {
            high_new: high_new(),
            q_s: q_id(),
            s_t: t(1.0, 1.0, 1.0, 3.0),
            q_t: t(0.0, 1.0, 1.0, 1.0),
            persistence: Persistence::NonPersistence,
        };
        assert_eq!(q.dof(view), 1.0);
        q.persistence = Persistence::Persistence;
        assert!(close(q.dof(view), 0.5));
        q.persistence = Persistence::PartialPersistence;
        // (1 + 0.5 + 0) / 1.5 = 1.
        assert_eq!(q.dof(view), 1.0);
        assert_eq!(Persistence::default(), Persistence::PartialPersistence);
    }

    fn sorted4(lo: f32, hi: f32) -> impl Strategy<Value = Trapezoid> {
        prop::array::uniform4(lo..hi).prop_map(|mut p| {
            p.sort_by(f32::total_cmp);
            t(p[0], p[1], p[2], p[3])
        })
    }

    /// (cells, instants, values).
    fn block() -> impl Strategy<Value = (usize, usize, Vec<f32>)> {
        (0usize..6, 0usize..6).prop_flat_map(|(cells, instants)| {
            (
                Just(cells),
                Just(instants),
                prop::collection::vec(0.0f32..=1.0, cells * instants),
            )
        })
    }

    proptest! {
        #[test]
        fn every_dof_is_a_degree(
            (cells, instants, v) in block(),
            high_new in sorted4(-0.2, 1.2), q_s in sorted4(-0.2, 1.2),
            s_t in sorted4(-1.0, 8.0), q_t in sorted4(-0.2, 1.2),
        ) {
            let view = PnewView::new(&v, cells, instants);
            for d in [
                non_persistence(view, &high_new, &q_s, &s_t),
                persistence(view, &high_new, &q_s, &s_t),
                partial_persistence(view, &high_new, &q_s, &s_t, &q_t),
            ] {
                prop_assert!((0.0..=1.0).contains(&d), "{d}");
            }
        }

        /// With S_t reaching 1 at an available instant (an integer core point b), Eq. (8)
        /// is at most Eq. (7).
        #[test]
        fn persistence_is_at_most_non_persistence(
            (cells, instants, v) in block(),
            high_new in sorted4(-0.2, 1.2), q_s in sorted4(-0.2, 1.2),
            b in 0usize..6, widths in prop::array::uniform3(0.0f32..3.0),
        ) {
            prop_assume!(instants > 0);
            // The core point b is an available instant.
            let b = (1 + b % instants) as f32;
            let s_t = t(b - widths[0], b, b + widths[1], b + widths[1] + widths[2]);
            let view = PnewView::new(&v, cells, instants);
            let p = persistence(view, &high_new, &q_s, &s_t);
            let np = non_persistence(view, &high_new, &q_s, &s_t);
            prop_assert!(p <= np, "persistence {p} > non-persistence {np}");
        }

        /// Raising any P_new value never lowers a DOF when high_new, Q_s and Q_t are
        /// right shoulders ("high", "most").
        #[test]
        fn raising_p_new_never_lowers(
            (cells, instants, v) in block(),
            b_new in 0.0f32..1.0, b_qs in 0.0f32..1.0, b_qt in 0.0f32..1.0,
            s_t in sorted4(0.0, 7.0), which in any::<prop::sample::Index>(),
            up in 0.0f32..1.0,
        ) {
            prop_assume!(!v.is_empty());
            let high_new = Trapezoid::right_shoulder(b_new, 0.01, 1.0).unwrap();
            let q_s = Trapezoid::right_shoulder(b_qs, 0.01, 1.0).unwrap();
            let q_t = Trapezoid::right_shoulder(b_qt, 0.01, 1.0).unwrap();
            let mut raised = v.clone();
            let i = which.index(v.len());
            raised[i] = (raised[i] + up).min(1.0);
            let before = PnewView::new(&v, cells, instants);
            let after = PnewView::new(&raised, cells, instants);
            prop_assert!(
                non_persistence(after, &high_new, &q_s, &s_t)
                    >= non_persistence(before, &high_new, &q_s, &s_t)
            );
            prop_assert!(
                persistence(after, &high_new, &q_s, &s_t)
                    >= persistence(before, &high_new, &q_s, &s_t)
            );
            prop_assert!(
                partial_persistence(after, &high_new, &q_s, &s_t, &q_t)
                    >= partial_persistence(before, &high_new, &q_s, &s_t, &q_t)
            );
        }
    }
}
