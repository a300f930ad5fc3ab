//! Evaluation of rules on the training patterns (the GA's hot loop) and the fitness of
//! Eq. (11)-(14).
//!
//! [`PatternTable`] copies, once, what a rule reads of each pattern: `gap`, `beams` and a
//! compact `P_new` block (only the instants with history, for every `n_neighbors`). The
//! moving-object examples come first, so that the index of an example is its token.

use super::LearnerError;
use crate::dataset::LabeledPattern;
use crate::pattern::PnewView;
use crate::qftp::Persistence;
use crate::rule::Rule;

/// The training patterns in the layout the evaluation reads.
#[derive(Clone, Debug)]
pub struct PatternTable {
    /// Number of examples (moving patterns): rows `0..n_ex`; static patterns follow.
    n_ex: usize,
    /// `N_MAX` shared by every pattern.
    n_max: usize,
    /// `T_BEFORE` shared by every pattern.
    t_before: usize,
    gap: Vec<f32>,
    beams: Vec<f32>,
    /// [`crate::pattern::Pattern::width`] (NaN without a shape).
    width: Vec<f32>,
    cells: Vec<u32>,
    instants: Vec<u32>,
    /// Start of each pattern's block in `values`; block `n` starts at
    /// `offset + n * instants * cells`.
    offset: Vec<usize>,
    values: Vec<f32>,
    /// Largest `P_new` of each pattern's block `n` (row-major, `n_max + 1` per pattern; 0
    /// for an empty block).
    block_max: Vec<f32>,
}

/// What a rule does on the training patterns: Eq. (11)-(13)'s inputs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Evaluation {
    /// True positives: sum of the rule's DOF over the examples.
    pub tp: f64,
    /// False positives: sum of the rule's DOF over the static patterns.
    pub fp: f64,
    /// Examples (token indices, increasing) with DOF > 0: the rule covers them.
    pub covered: Vec<u32>,
}

impl PatternTable {
    /// Builds the table from labelled patterns (examples first, each group in data order).
    ///
    /// Errors: the patterns disagree on `t_before` / `n_max`, or a `P_new` block is too
    /// short, or a value read by the rules is not finite.
    pub fn new(data: &[&LabeledPattern]) -> Result<Self, LearnerError> {
        let (t_before, n_max) = data
            .first()
            .map(|p| (p.pattern.t_before, p.pattern.n_max))
            .unwrap_or((0, 0));
        let order = data
            .iter()
            .enumerate()
            .filter(|(_, p)| p.moving)
            .chain(data.iter().enumerate().filter(|(_, p)| !p.moving));
        let mut t = PatternTable {
            n_ex: data.iter().filter(|p| p.moving).count(),
            n_max,
            t_before,
            gap: Vec::with_capacity(data.len()),
            beams: Vec::with_capacity(data.len()),
            width: Vec::with_capacity(data.len()),
            cells: Vec::with_capacity(data.len()),
            instants: Vec::with_capacity(data.len()),
            offset: Vec::with_capacity(data.len()),
            values: Vec::new(),
            block_max: Vec::with_capacity(data.len() * (n_max + 1)),
        };
        for (index, lp) in order {
            let p = &lp.pattern;
            if p.t_before != t_before || p.n_max != n_max {
                return Err(LearnerError::InconsistentPatterns {
                    index,
                    t_before: p.t_before,
                    n_max: p.n_max,
                    expected_t_before: t_before,
                    expected_n_max: n_max,
                });
            }
            let malformed = |reason: String| LearnerError::MalformedPattern { index, reason };
            if p.instants > p.t_before {
                return Err(malformed(format!(
                    "{} instants > t_before {}",
                    p.instants, p.t_before
                )));
            }
            let need = (n_max + 1) * t_before * p.n_cells;
            if p.p_new.len() < need {
                return Err(malformed(format!(
                    "{} values, {need} expected",
                    p.p_new.len()
                )));
            }
            if !p.gap.is_finite() {
                return Err(malformed(format!("gap is {}", p.gap)));
            }
            let (Ok(cells), Ok(instants)) = (u32::try_from(p.n_cells), u32::try_from(p.instants))
            else {
                return Err(malformed("too many cells or instants".into()));
            };
            t.gap.push(p.gap);
            t.beams.push(p.beams as f32);
            t.width.push(p.width());
            t.cells.push(cells);
            t.instants.push(instants);
            t.offset.push(t.values.len());
            let used = p.instants * p.n_cells;
            for n in 0..=n_max {
                let start = n * t_before * p.n_cells;
                let block = &p.p_new[start..start + used];
                if let Some(v) = block.iter().find(|v| !v.is_finite()) {
                    return Err(malformed(format!("P_new value {v}")));
                }
                t.values.extend_from_slice(block);
                t.block_max.push(block.iter().copied().fold(0.0, f32::max));
            }
        }
        Ok(t)
    }

    /// Number of examples (moving patterns), i.e. of tokens.
    pub fn n_ex(&self) -> usize {
        self.n_ex
    }

    /// Number of patterns.
    pub fn len(&self) -> usize {
        self.gap.len()
    }

    /// Whether the table holds no pattern.
    pub fn is_empty(&self) -> bool {
        self.gap.is_empty()
    }

    /// `N_MAX` of the patterns.
    pub fn n_max(&self) -> usize {
        self.n_max
    }

    /// `T_BEFORE` of the patterns.
    pub fn t_before(&self) -> usize {
        self.t_before
    }

    /// The DOF of `rule` on row `i`: the same value as [`Rule::dof`] on that pattern.
    /// The fuzzy labels on `gap` and `beams` are tried first; the QFTP is evaluated only
    /// when both are > 0 and the pattern's `P_new` block can fulfil it ([`LowPnewBound`]).
    pub fn dof(&self, rule: &Rule, i: usize) -> f32 {
        self.dof_bounded(rule, LowPnewBound::of(rule), i)
    }

    fn dof_bounded(&self, rule: &Rule, bound: Option<f32>, i: usize) -> f32 {
        if rule.n_neighbors > self.n_max {
            return 0.0;
        }
        let g = rule.big_gap.label(self.gap[i]);
        if g <= 0.0 {
            return 0.0;
        }
        let mut b = g.min(rule.high_beams.label(self.beams[i]));
        if let Some(w) = &rule.leg_width {
            b = b.min(w.label(self.width[i]));
        }
        if b <= 0.0 {
            return 0.0;
        }
        let n = rule.n_neighbors;
        if let Some(bound) = bound
            && self.block_max[i * (self.n_max + 1) + n] <= bound
        {
            return 0.0;
        }
        let (cells, instants) = (self.cells[i] as usize, self.instants[i] as usize);
        let used = cells * instants;
        let start = self.offset[i] + n * used;
        let view = PnewView::new(&self.values[start..start + used], cells, instants);
        b.min(rule.qftp.dof(view))
    }

    /// tp, fp and the covered examples of `rule` over every pattern, summed in row order.
    pub fn evaluate(&self, rule: &Rule) -> Evaluation {
        let bound = LowPnewBound::of(rule);
        let mut e = Evaluation::default();
        for i in 0..self.len() {
            let dof = self.dof_bounded(rule, bound, i);
            if dof > 0.0 {
                if i < self.n_ex {
                    e.tp += f64::from(dof);
                    e.covered.push(i as u32);
                } else {
                    e.fp += f64::from(dof);
                }
            }
        }
        e
    }
}

/// A shortcut that is exact: when `high_new` is a right shoulder (never decreasing) with
/// degree 0 at `x`, every `P_new <= x` has degree 0, so every `sc(tau_p)` of Eq. (6) is
/// `mu_Qs(0)`. If that is 0, Eq. (7) gives 0 and Eq. (9) gives `mu_Qt(0)`; if that is 0 too,
/// a pattern whose largest `P_new` (for the rule's `n_neighbors`) is `<= x` has DOF 0 and its
/// QFTP need not be evaluated. Eq. (8) has no such shortcut (`1 - mu_St` may be > 0).
pub struct LowPnewBound;

impl LowPnewBound {
    /// The largest `P_new` at or below which `rule`'s QFTP is certainly 0, if there is one
    /// (`high_new`'s `a`).
    pub fn of(rule: &Rule) -> Option<f32> {
        let q = &rule.qftp;
        let a = q.high_new.a();
        let zero_sc = q.high_new.is_right_shoulder() && q.high_new.label(a) == 0.0;
        let zero_sc = zero_sc && q.q_s.label(0.0) == 0.0;
        let zero_dof = match q.persistence {
            Persistence::NonPersistence => true,
            Persistence::PartialPersistence => q.q_t.label(0.0) == 0.0,
            Persistence::Persistence => false,
        };
        (zero_sc && zero_dof).then_some(a)
    }
}

/// Eq. (12): `support = tp / (tp + fn)` with `fn = n_ex - tp`, i.e. `tp / n_ex`
/// (0 with no example).
pub fn support(tp: f64, n_ex: usize) -> f64 {
    if n_ex == 0 { 0.0 } else { tp / n_ex as f64 }
}

/// Eq. (14): `fitness = fitness_raw * seized_ex / covered_ex` (0 when nothing is covered).
pub fn fitness(fitness_raw: f64, seized: usize, covered: usize) -> f64 {
    if covered == 0 {
        0.0
    } else {
        fitness_raw * seized as f64 / covered as f64
    }
}

/// Token competition: each example's token goes to the individual with the highest
/// `fitness_raw` among those covering it; on a tie the individual earlier in the list wins
/// (parents before offspring, fitter before less fit after a resize). Returns the number of
/// tokens each individual seized.
pub fn token_competition(covered: &[&[u32]], fitness_raw: &[f64], n_ex: usize) -> Vec<usize> {
    const NONE: usize = usize::MAX;
    let mut owner = vec![NONE; n_ex];
    for (j, cov) in covered.iter().enumerate() {
        for &e in cov.iter() {
            let o = &mut owner[e as usize];
            if *o == NONE || fitness_raw[j] > fitness_raw[*o] {
                *o = j;
            }
        }
    }
    let mut seized = vec![0; covered.len()];
    for o in owner.into_iter().filter(|&o| o != NONE) {
        seized[o] += 1;
    }
    seized
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_competition_by_hand() {
        // Three individuals over five examples:
        //   A covers {0, 1, 2}, raw 0.5; B covers {2, 3}, raw 0.7; C covers {3, 4}, raw 0.7.
        // Example 2: B (0.7 > 0.5). Example 3: B and C tie at 0.7 -> B (earlier).
        // Example 4: C. Seized: A 2 (0, 1), B 2 (2, 3), C 1 (4).
        let a: &[u32] = &[0, 1, 2];
        let b: &[u32] = &[2, 3];
        let c: &[u32] = &[3, 4];
        let raw = [0.5, 0.7, 0.7];
        let seized = token_competition(&[a, b, c], &raw, 5);
        assert_eq!(seized, vec![2, 2, 1]);
        // Eq. (14): A 0.5 * 2/3, B 0.7 * 2/2, C 0.7 * 1/2.
        assert!((fitness(0.5, 2, 3) - 1.0 / 3.0).abs() < 1e-12);
        assert!((fitness(0.7, 2, 2) - 0.7).abs() < 1e-12);
        assert!((fitness(0.7, 1, 2) - 0.35).abs() < 1e-12);
        assert_eq!(fitness(0.7, 0, 0), 0.0);
        // A duplicate placed after its twin seizes nothing.
        let seized = token_competition(&[a, a], &[0.5, 0.5], 5);
        assert_eq!(seized, vec![3, 0]);
    }

    #[test]
    fn support_is_tp_over_n_ex() {
        // tp + fn = tp + (n_ex - tp) = n_ex.
        assert!((support(3.0, 12) - 0.25).abs() < 1e-12);
        assert_eq!(support(0.0, 0), 0.0);
    }
}
