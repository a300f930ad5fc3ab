//! `qftr-no-temporal`: the paper's rules and GA with the temporal part fixed to the current
//! scan. Every pattern is seen with its `P_new` history cut to `t_b = 1`, in learning and in
//! classification, so the quantifier `Q_t` over `S_t` (Eq. 7-9) can only read the present
//! instant; what `qftr` gains over this method is what the temporal rules add.

use super::{KnowledgeBase, Method, MethodName};
use crate::dataset::LabeledPattern;
use crate::learner::{IterStats, LearnerError, ValidGaParams, learn};
use crate::pattern::{Pattern, PnewView};
use crate::rule::Rule;

/// The paper's rules on the current scan only.
#[derive(Clone, Copy, Debug, Default)]
pub struct QftrNoTemporal;

/// `p` with its history cut to the current scan (`instants` at most 1; the `P_new` layout is
/// unchanged, so only the rows of `t_b = 1` are ever read).
pub fn current_only(p: &Pattern) -> Pattern {
    Pattern {
        still: false,
        instants: p.instants.min(1),
        ..p.clone()
    }
}

/// The DOF of `r` on `p` cut to the current scan: [`Rule::dof`] of [`current_only`]`(p)`,
/// without the copy.
pub fn current_dof(r: &Rule, p: &Pattern) -> f32 {
    if p.instants <= 1 {
        return r.dof(p);
    }
    if r.n_neighbors > p.n_max {
        return 0.0;
    }
    let start = r.n_neighbors * p.t_before * p.n_cells;
    let Some(row) = p.p_new.get(start..start + p.n_cells) else {
        return 0.0;
    };
    let gap = r.big_gap.label(p.gap);
    if gap <= 0.0 {
        return 0.0;
    }
    let beams = gap.min(r.high_beams.label(p.beams as f32));
    if beams <= 0.0 {
        return 0.0;
    }
    beams.min(r.qftp.dof(PnewView::new(row, p.n_cells, 1)))
}

impl Method for QftrNoTemporal {
    fn name(&self) -> MethodName {
        MethodName::QftrNoTemporal
    }

    fn fit(
        &self,
        train: &[&LabeledPattern],
        params: &ValidGaParams,
        seed: u64,
        observer: &mut dyn FnMut(&IterStats),
    ) -> Result<KnowledgeBase, LearnerError> {
        let cut: Vec<LabeledPattern> = train
            .iter()
            .map(|l| LabeledPattern {
                pattern: current_only(&l.pattern),
                moving: l.moving,
                scan: l.scan,
            })
            .collect();
        let refs: Vec<&LabeledPattern> = cut.iter().collect();
        let mut kb = KnowledgeBase::from(learn(&refs, params, seed, observer)?);
        kb.method = MethodName::QftrNoTemporal;
        Ok(kb)
    }

    fn score(&self, kb: &KnowledgeBase, p: &Pattern) -> (f32, Option<usize>) {
        kb.best_rule(p, current_dof)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::Trapezoid;
    use crate::qftp::{Persistence, Qftp};

    fn pattern() -> Pattern {
        // 2 cells, t_before 3, n_max 0, 3 instants: the current scan is quiet, the past busy.
        Pattern {
            still: false,
            gap: 0.5,
            beams: 6,
            beam_ids: vec![],
            n_cells: 2,
            t_before: 3,
            n_max: 0,
            instants: 3,
            p_new: vec![0.1, 0.1, 0.9, 0.9, 0.9, 0.9],
            laser: 0,
            laser_xy: [0.0; 2],
            odom_xy: [0.0; 2],
            shape: Default::default(),
        }
    }

    #[test]
    fn current_dof_equals_dof_of_the_cut_pattern() {
        let t = |a, b, c, d| Trapezoid::new(a, b, c, d).unwrap();
        let rule = Rule {
            big_gap: t(0.0, 0.1, 10.0, 10.0),
            n_neighbors: 0,
            qftp: Qftp {
                high_new: t(0.0, 0.5, 1.0, 1.0),
                q_s: t(0.0, 0.5, 1.0, 1.0),
                s_t: t(0.0, 1.0, 3.0, 3.0),
                q_t: t(0.0, 0.5, 1.0, 1.0),
                persistence: Persistence::NonPersistence,
            },
            high_beams: t(0.0, 1.0, 100.0, 100.0),
            leg_width: None,
        };
        let p = pattern();
        let cut = current_only(&p);
        assert_eq!(cut.instants, 1);
        assert_eq!(current_dof(&rule, &p), rule.dof(&cut));
        // With history the rule sees the busy past; cut to now it sees 0.1 of P_new only.
        assert!(rule.dof(&p) > current_dof(&rule, &p));
        // mu_high_new(0.1) = 0.2 on both cells: Q_s(1.0) = 1 of cells at degree 0.2 => 0.2.
        assert!(current_dof(&rule, &p) < 0.5);
    }
}
