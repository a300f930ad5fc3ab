//! The chromosome of Fig. 6 and the genetic operators of Sec. IV (issue 2).
//!
//! A [`Chromosome`] codes one [`Rule`]. Its genes, in crossover order ([`N_GENES`]):
//!
//! | # | gene          | range                  | step (`prec_g`) | decodes to                          |
//! |---|---------------|------------------------|-----------------|-------------------------------------|
//! | 0 | `b_gap`       | `[0, max_gap]` m       | `prec_gap` (0.01 m) | `big_gap = <b - prec, b, max_gap, max_gap>` |
//! | 1 | `n_neighbors` | `0..=n_max`            | 1               | the `P_new` block                   |
//! | 2 | `b_new`       | `[0, 1]`               | 0.01            | `high_new = <b - 0.01, b, 1, 1>`    |
//! | 3 | `b_qs`        | `[0, 1]`               | 0.01            | `Q_s = <b - 0.01, b, 1, 1>`         |
//! | 4 | `s_t`         | `1 <= a <= b <= c <= d <= t_before` | 1 instant | `S_t = <a, b, c, d>` (one gene) |
//! | 5 | `b_qt`        | `[0, 1]`               | 0.01            | `Q_t = <b - 0.01, b, 1, 1>`         |
//! | 6 | `b_beams`     | `1..=max_beams`        | 1               | `high_beams = <b - 1, b, max, max>` |
//! | 7 | `persistence` | Eq. (7), (8), (9)      | -               | changes only if `evolve_persistence`|
//! | 8 | `width`       | `0 <= lo <= hi <= max_width` m | `PREC_WIDTH` (0.01 m) | `leg_width = <lo - prec, lo, hi, hi + prec>` |
//!
//! The `width` gene (an extension for the target `people`, not the paper's) exists only when
//! [`GeneRanges::max_width`] is set; without it a chromosome has the paper's 8 genes and the
//! operators draw exactly the random numbers they always drew.
//!
//! The `S_t` step is one instant (a scan): its points stay on the integers `1..=t_before` when
//! they start there, as [`Chromosome::from_example`] and random mutation make them.

use crate::fuzzy::Trapezoid;
use crate::pattern::{ExampleSummary, Pattern};
use crate::qftp::{Persistence, Qftp};
use crate::rule::Rule;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Precision of `b_new`, `b_qs` and `b_qt` (values on `[0, 1]`).
pub const PREC_UNIT: f32 = 0.01;
/// Precision of `b_beams`.
pub const PREC_BEAMS: u32 = 1;
/// Step of the points of `S_t`, in instants.
pub const STEP_S_T: f32 = 1.0;
/// Default precision of `b_gap`, metres.
pub const PREC_GAP: f32 = 0.01;
/// Precision of the `width` gene's bounds, metres.
pub const PREC_WIDTH: f32 = 0.01;
/// The widest `max_width`, metres (wider patterns are walls, not legs).
pub const MAX_WIDTH_M: f32 = 1.0;

/// Number of genes, in crossover order (`S_t` is one gene): `b_gap`, `n_neighbors`, `b_new`,
/// `b_qs`, `s_t`, `b_qt`, `b_beams`, `persistence`.
pub const N_GENES: usize = 8;

/// Index of the `persistence` gene (the last of the paper's).
const PERSISTENCE_GENE: usize = 7;
/// Index of the `width` gene (with [`GeneRanges::max_width`] only).
const WIDTH_GENE: usize = 8;

/// The ranges and precisions of the genes, from the training data.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeneRanges {
    /// `max_gap`: the largest gap seen, metres (upper bound of `b_gap`).
    pub max_gap: f32,
    /// `prec_gap`: the step of `b_gap`, metres.
    pub prec_gap: f32,
    /// `max_beams`: the largest `beams` seen (upper bound of `b_beams`).
    pub max_beams: u32,
    /// `T_BEFORE`: `S_t` lives on `1..=t_before`.
    pub t_before: usize,
    /// `N_MAX`: `n_neighbors` lives on `0..=n_max`.
    pub n_max: usize,
    /// Whether the `persistence` gene may change (an extension; the paper learns Eq. (9)).
    pub evolve_persistence: bool,
    /// With the `width` gene: the upper bound of its band, metres (`None`: the paper's
    /// chromosome).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_width: Option<f32>,
}

impl GeneRanges {
    /// Ranges from the data: `max_gap` and `max_beams` are the largest values among
    /// `patterns` (non-finite gaps ignored; `max_beams` at least 1), `prec_gap` 0.01 m,
    /// `evolve_persistence` false.
    pub fn from_patterns<'a>(
        patterns: impl IntoIterator<Item = &'a Pattern>,
        t_before: usize,
        n_max: usize,
    ) -> Self {
        let mut max_gap = 0.0f32;
        let mut max_beams = 1u32;
        for p in patterns {
            if p.gap.is_finite() {
                max_gap = max_gap.max(p.gap);
            }
            max_beams = max_beams.max(p.beams);
        }
        Self {
            max_gap,
            prec_gap: PREC_GAP,
            max_beams,
            t_before,
            n_max,
            evolve_persistence: false,
            max_width: None,
        }
    }

    /// Sets [`GeneRanges::max_width`] to the widest finite width among `patterns`, at most
    /// [`MAX_WIDTH_M`] (and at least [`PREC_WIDTH`]).
    pub fn with_width<'a>(self, patterns: impl IntoIterator<Item = &'a Pattern>) -> Self {
        let widest = patterns
            .into_iter()
            .map(Pattern::width)
            .filter(|w| w.is_finite())
            .fold(PREC_WIDTH, f32::max);
        Self {
            max_width: Some(widest.min(MAX_WIDTH_M)),
            ..self
        }
    }

    /// The same ranges made usable whatever they hold: `max_gap` finite and >= 0,
    /// `prec_gap` finite and >= 0 (else 0.01), `max_beams >= 1`, `t_before >= 1`.
    fn sane(&self) -> Self {
        Self {
            max_gap: if self.max_gap.is_finite() {
                self.max_gap.max(0.0)
            } else {
                0.0
            },
            prec_gap: if self.prec_gap.is_finite() && self.prec_gap >= 0.0 {
                self.prec_gap
            } else {
                PREC_GAP
            },
            max_beams: self.max_beams.max(1),
            t_before: self.t_before.max(1),
            max_width: self.max_width.map(|w| {
                if w.is_finite() {
                    w.clamp(PREC_WIDTH, MAX_WIDTH_M)
                } else {
                    MAX_WIDTH_M
                }
            }),
            ..*self
        }
    }

    /// Genes the operators work on: the paper's 8, and `width` with `max_width`.
    fn genes(&self) -> usize {
        if self.max_width.is_some() {
            WIDTH_GENE + 1
        } else {
            N_GENES
        }
    }

    /// `t_before` as the top instant of `S_t`.
    fn t_max(&self) -> f32 {
        self.t_before.max(1) as f32
    }
}

/// One rule in genes (Fig. 6). See the module table for ranges and steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chromosome {
    /// `b_gap`, metres.
    pub b_gap: f32,
    /// `nNeighbors`.
    pub n_neighbors: usize,
    /// `b_new`.
    pub b_new: f32,
    /// `b_Qs`.
    pub b_qs: f32,
    /// `S_t = <a, b, c, d>` on the instants before now.
    pub s_t: [f32; 4],
    /// `b_Qt`.
    pub b_qt: f32,
    /// `b_beams`.
    pub b_beams: u32,
    /// The QFTP's persistence (Eq. 9 unless evolved).
    pub persistence: Persistence,
    /// `[lo, hi]` of the `width` gene, metres (with [`GeneRanges::max_width`] only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<[f32; 2]>,
}

/// `x` clamped into `[lo, hi]`; NaN becomes `lo`.
fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    if x.is_nan() { lo } else { x.clamp(lo, hi) }
}

/// `s` sorted and clamped into `[1, t_max]`.
fn sane_s_t(s: [f32; 4], t_max: f32) -> [f32; 4] {
    let mut s = s.map(|x| clamp(x, 1.0, t_max));
    s.sort_by(f32::total_cmp);
    s
}

/// One step of `x` by `+-prec` (direction drawn), reflected at the bounds of `[lo, hi]`.
fn step<R: rand::Rng + ?Sized>(x: f32, prec: f32, lo: f32, hi: f32, rng: &mut R) -> f32 {
    let up = rng.random_bool(0.5);
    let dir = if up { prec } else { -prec };
    let mut y = x + dir;
    if y < lo || y > hi {
        y = x - dir;
    }
    clamp(y, lo, hi)
}

/// Integer step of `x` by `+-1` in `[lo, hi]`, reflected at the bounds.
fn step_int<R: rand::Rng + ?Sized>(x: u64, lo: u64, hi: u64, rng: &mut R) -> u64 {
    if lo >= hi {
        return lo;
    }
    let x = x.clamp(lo, hi);
    let up = rng.random_bool(0.5);
    match (up, x) {
        (true, x) if x < hi => x + 1,
        (true, x) => x - 1,
        (false, x) if x > lo => x - 1,
        (false, x) => x + 1,
    }
}

/// Step mutation of `S_t` (Sec. IV): shift, expand or contract by one instant, equiprobable,
/// always keeping `1 <= a <= b <= c <= d <= t_max`.
///
/// - shift: all four points move by +-1 together (the other way if the drawn one leaves
///   `[1, t_max]`; unchanged if neither fits);
/// - expand: `a`, `b` move down and `c`, `d` up by 1, each clamped to `[1, t_max]`;
/// - contract: the core `[b, c]` narrows by 1 on each side if it is at least 2 wide, and `a`,
///   `d` move in by 1 without crossing the core.
fn step_s_t<R: rand::Rng + ?Sized>(s: [f32; 4], t_max: f32, rng: &mut R) -> [f32; 4] {
    let [a, b, c, d] = sane_s_t(s, t_max);
    match rng.random_range(0..3u8) {
        0 => {
            let first = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            for dir in [first, -first] {
                let moved = [a, b, c, d].map(|x| x + dir * STEP_S_T);
                if moved[0] >= 1.0 && moved[3] <= t_max {
                    return moved;
                }
            }
            [a, b, c, d]
        }
        1 => [
            (a - STEP_S_T).max(1.0),
            (b - STEP_S_T).max(1.0),
            (c + STEP_S_T).min(t_max),
            (d + STEP_S_T).min(t_max),
        ],
        _ => {
            let (b2, c2) = if c - b >= 2.0 * STEP_S_T {
                (b + STEP_S_T, c - STEP_S_T)
            } else {
                (b, c)
            };
            [(a + STEP_S_T).min(b2), b2, c2, (d - STEP_S_T).max(c2)]
        }
    }
}

/// A random `S_t`: four instants drawn uniformly from `1..=t_before`, sorted.
fn random_s_t<R: rand::Rng + ?Sized>(t_before: usize, rng: &mut R) -> [f32; 4] {
    let mut s = [0.0f32; 4];
    for x in &mut s {
        *x = rng.random_range(1..=t_before.max(1)) as f32;
    }
    s.sort_by(f32::total_cmp);
    s
}

fn random_persistence<R: rand::Rng + ?Sized>(rng: &mut R) -> Persistence {
    match rng.random_range(0..3u8) {
        0 => Persistence::NonPersistence,
        1 => Persistence::Persistence,
        _ => Persistence::PartialPersistence,
    }
}

/// `[lo, hi]` made finite, ordered and clamped into `[0, max]`.
fn sane_band([lo, hi]: [f32; 2], max: f32) -> [f32; 2] {
    let (lo, hi) = (clamp(lo, 0.0, max), clamp(hi, 0.0, max));
    [lo.min(hi), lo.max(hi)]
}

/// A right shoulder from genes already made finite (never fails then; a crisp 0 otherwise).
fn shoulder(b: f32, prec: f32, max: f32) -> Trapezoid {
    Trapezoid::right_shoulder(b, prec, max).unwrap_or_default()
}

impl Chromosome {
    /// The initial chromosome of an example (paper-notes.md "Chromosome"): copies its Eq. (10)
    /// values (`b_gap = gap`, `b_new = average_pnew`, `b_Qs = percentage_cells`,
    /// `b_beams = beams`, `n_neighbors`), `S_t = <t_b - 1, t_b, t_b, t_b + 1>` clamped to
    /// `[1, t_before]`, `b_Qt = 0.5`, partial persistence. Values are clamped into range.
    pub fn from_example(e: &ExampleSummary, r: &GeneRanges) -> Self {
        let r = r.sane();
        let t_max = r.t_max();
        let t_b = (e.t_b.max(1) as f32).min(t_max);
        Self {
            b_gap: clamp(e.gap, 0.0, r.max_gap),
            n_neighbors: e.n_neighbors.min(r.n_max),
            b_new: clamp(e.average_pnew, 0.0, 1.0),
            b_qs: clamp(e.percentage_cells, 0.0, 1.0),
            s_t: sane_s_t([t_b - 1.0, t_b, t_b, t_b + 1.0], t_max),
            b_qt: 0.5,
            b_beams: e.beams.clamp(1, r.max_beams),
            persistence: Persistence::PartialPersistence,
            width: None,
        }
    }

    /// With [`GeneRanges::max_width`], the `width` gene of an example `width` metres wide:
    /// the band `[width - 0.03, width + 0.03]` clamped into `[0, max_width]` (a NaN width: the
    /// whole range); without it, `self` unchanged.
    pub fn with_width(self, width: f32, r: &GeneRanges) -> Self {
        let r = r.sane();
        let Some(max) = r.max_width else {
            return self;
        };
        let band = if width.is_finite() {
            [clamp(width - 0.03, 0.0, max), clamp(width + 0.03, 0.0, max)]
        } else {
            [0.0, max]
        };
        Self {
            width: Some(band),
            ..self
        }
    }

    /// The rule this chromosome codes (Fig. 6): right-shoulder labels
    /// `<b_g - prec_g, b_g, max_g, max_g>` for gap, `P_new`, `Q_s`, `Q_t` and beams, and
    /// `S_t = <a, b, c, d>`. Genes out of range are clamped first, so any chromosome decodes.
    pub fn decode(&self, r: &GeneRanges) -> Rule {
        let r = r.sane();
        let s = sane_s_t(self.s_t, r.t_max());
        Rule {
            big_gap: shoulder(clamp(self.b_gap, 0.0, r.max_gap), r.prec_gap, r.max_gap),
            n_neighbors: self.n_neighbors,
            qftp: Qftp {
                high_new: shoulder(clamp(self.b_new, 0.0, 1.0), PREC_UNIT, 1.0),
                q_s: shoulder(clamp(self.b_qs, 0.0, 1.0), PREC_UNIT, 1.0),
                s_t: Trapezoid::new(s[0], s[1], s[2], s[3]).unwrap_or_default(),
                q_t: shoulder(clamp(self.b_qt, 0.0, 1.0), PREC_UNIT, 1.0),
                persistence: self.persistence,
            },
            high_beams: shoulder(
                self.b_beams.clamp(1, r.max_beams) as f32,
                PREC_BEAMS as f32,
                r.max_beams as f32,
            ),
            leg_width: match (self.width, r.max_width) {
                (Some(w), Some(max)) => {
                    let [lo, hi] = sane_band(w, max);
                    Trapezoid::new((lo - PREC_WIDTH).max(0.0), lo, hi, hi + PREC_WIDTH).ok()
                }
                _ => None,
            },
        }
    }

    /// Swaps gene `g` (crossover order) between `x` and `y`.
    fn swap_gene(x: &mut Self, y: &mut Self, g: usize) {
        use std::mem::swap;
        match g {
            0 => swap(&mut x.b_gap, &mut y.b_gap),
            1 => swap(&mut x.n_neighbors, &mut y.n_neighbors),
            2 => swap(&mut x.b_new, &mut y.b_new),
            3 => swap(&mut x.b_qs, &mut y.b_qs),
            4 => swap(&mut x.s_t, &mut y.s_t),
            5 => swap(&mut x.b_qt, &mut y.b_qt),
            6 => swap(&mut x.b_beams, &mut y.b_beams),
            PERSISTENCE_GENE => swap(&mut x.persistence, &mut y.persistence),
            WIDTH_GENE => swap(&mut x.width, &mut y.width),
            _ => {}
        }
    }

    /// Two-point crossover (Sec. IV): two distinct cut points `i < j` drawn from the
    /// `N_GENES - 1` inner positions (`N_GENES` with the width gene in both); the children
    /// swap genes `i..j`. Each gene keeps its own
    /// range, so valid parents give valid children.
    pub fn two_point_crossover<R: rand::Rng + ?Sized>(
        &self,
        other: &Self,
        rng: &mut R,
    ) -> (Self, Self) {
        let mut x = self.clone();
        let mut y = other.clone();
        // The width gene takes part when both parents have one.
        let n = if self.width.is_some() && other.width.is_some() {
            WIDTH_GENE + 1
        } else {
            N_GENES
        };
        let i = rng.random_range(1..n);
        let mut j = rng.random_range(1..n - 1);
        if j >= i {
            j += 1;
        }
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        for g in i..j {
            Self::swap_gene(&mut x, &mut y, g);
        }
        (x, y)
    }

    /// Random mutation (Sec. IV): redraws gene `gene` uniformly in its range (`S_t`: four
    /// instants of `1..=t_before`, sorted). `persistence` changes only when
    /// `r.evolve_persistence`; an unknown gene index changes nothing.
    pub fn random_mutation<R: rand::Rng + ?Sized>(
        &mut self,
        gene: usize,
        r: &GeneRanges,
        rng: &mut R,
    ) {
        let r = r.sane();
        match gene {
            0 => self.b_gap = rng.random_range(0.0..=r.max_gap),
            1 => self.n_neighbors = rng.random_range(0..=r.n_max),
            2 => self.b_new = rng.random_range(0.0..=1.0),
            3 => self.b_qs = rng.random_range(0.0..=1.0),
            4 => self.s_t = random_s_t(r.t_before, rng),
            5 => self.b_qt = rng.random_range(0.0..=1.0),
            6 => self.b_beams = rng.random_range(1..=r.max_beams),
            PERSISTENCE_GENE if r.evolve_persistence => self.persistence = random_persistence(rng),
            WIDTH_GENE => {
                if let Some(max) = r.max_width {
                    let (a, b) = (rng.random_range(0.0..=max), rng.random_range(0.0..=max));
                    self.width = Some([a.min(b), a.max(b)]);
                }
            }
            _ => {}
        }
    }

    /// Step mutation (Sec. IV): moves gene `gene` by `+-prec_g` with equal probability
    /// (reflected at the range's bounds); `S_t` is shifted, expanded or contracted by one
    /// instant, equiprobably, always staying a valid trapezoid on `[1, t_before]`.
    /// `persistence` steps to another kind only when `r.evolve_persistence`.
    pub fn step_mutation<R: rand::Rng + ?Sized>(
        &mut self,
        gene: usize,
        r: &GeneRanges,
        rng: &mut R,
    ) {
        let r = r.sane();
        match gene {
            0 => self.b_gap = step(self.b_gap, r.prec_gap, 0.0, r.max_gap, rng),
            1 => {
                self.n_neighbors =
                    step_int(self.n_neighbors as u64, 0, r.n_max as u64, rng) as usize
            }
            2 => self.b_new = step(self.b_new, PREC_UNIT, 0.0, 1.0, rng),
            3 => self.b_qs = step(self.b_qs, PREC_UNIT, 0.0, 1.0, rng),
            4 => self.s_t = step_s_t(self.s_t, r.t_max(), rng),
            5 => self.b_qt = step(self.b_qt, PREC_UNIT, 0.0, 1.0, rng),
            6 => self.b_beams = step_int(self.b_beams as u64, 1, r.max_beams as u64, rng) as u32,
            PERSISTENCE_GENE if r.evolve_persistence => {
                use Persistence::{NonPersistence, PartialPersistence, Persistence as Throughout};
                let others = match self.persistence {
                    NonPersistence => [Throughout, PartialPersistence],
                    Throughout => [NonPersistence, PartialPersistence],
                    PartialPersistence => [NonPersistence, Throughout],
                };
                self.persistence = others[usize::from(rng.random_bool(0.5))];
            }
            WIDTH_GENE => {
                if let (Some(max), Some(w)) = (r.max_width, self.width) {
                    let [mut lo, mut hi] = sane_band(w, max);
                    if rng.random_bool(0.5) {
                        lo = step(lo, PREC_WIDTH, 0.0, max, rng);
                    } else {
                        hi = step(hi, PREC_WIDTH, 0.0, max, rng);
                    }
                    self.width = Some([lo.min(hi), lo.max(hi)]);
                }
            }
            _ => {}
        }
    }

    /// Mutation (Sec. IV): one gene chosen uniformly (among the first `N_GENES - 1`, with
    /// `persistence` when `r.evolve_persistence` and `width` when `r.max_width` is set),
    /// mutated at random with probability `p_rm`, else by a step.
    /// `p_rm` is clamped into `[0, 1]` (NaN counts as 0).
    pub fn mutate<R: rand::Rng + ?Sized>(&mut self, p_rm: f64, r: &GeneRanges, rng: &mut R) {
        // The paper's first 7, persistence when it evolves, then width when there is one.
        let extra = usize::from(r.evolve_persistence) + usize::from(r.sane().genes() > N_GENES);
        let drawn = rng.random_range(0..PERSISTENCE_GENE + extra);
        let gene = match drawn {
            g if g < PERSISTENCE_GENE => g,
            PERSISTENCE_GENE if r.evolve_persistence => PERSISTENCE_GENE,
            _ => WIDTH_GENE,
        };
        let p_rm = if p_rm.is_nan() {
            0.0
        } else {
            p_rm.clamp(0.0, 1.0)
        };
        if rng.random_bool(p_rm) {
            self.random_mutation(gene, r, rng);
        } else {
            self.step_mutation(gene, r, rng);
        }
    }

    /// `true` when every gene is in its range (module table) and `S_t` is a valid trapezoid
    /// on `[1, t_before]`; `persistence` must be Eq. (9) unless `r.evolve_persistence`.
    pub fn is_valid(&self, r: &GeneRanges) -> bool {
        let r = r.sane();
        let unit = |x: f32| (0.0..=1.0).contains(&x);
        let [a, b, c, d] = self.s_t;
        (0.0..=r.max_gap).contains(&self.b_gap)
            && self.n_neighbors <= r.n_max
            && unit(self.b_new)
            && unit(self.b_qs)
            && unit(self.b_qt)
            && a >= 1.0
            && a <= b
            && b <= c
            && c <= d
            && d <= r.t_max()
            && (1..=r.max_beams).contains(&self.b_beams)
            && (r.evolve_persistence || self.persistence == Persistence::PartialPersistence)
            && match (self.width, r.max_width) {
                (None, None) => true,
                (Some([lo, hi]), Some(max)) => 0.0 <= lo && lo <= hi && hi <= max,
                _ => false,
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn ranges() -> GeneRanges {
        GeneRanges {
            max_gap: 2.0,
            prec_gap: 0.01,
            max_beams: 20,
            t_before: 10,
            n_max: 5,
            evolve_persistence: false,
            max_width: None,
        }
    }

    fn example(t_b: usize) -> ExampleSummary {
        ExampleSummary {
            gap: 0.31,
            n_neighbors: 3,
            average_pnew: 0.62,
            percentage_cells: 0.7,
            t_b,
            beams: 3,
        }
    }

    #[test]
    fn from_example_copies_eq10() {
        let c = Chromosome::from_example(&example(4), &ranges());
        assert_eq!(
            c,
            Chromosome {
                b_gap: 0.31,
                n_neighbors: 3,
                b_new: 0.62,
                b_qs: 0.7,
                s_t: [3.0, 4.0, 4.0, 5.0],
                b_qt: 0.5,
                b_beams: 3,
                persistence: Persistence::PartialPersistence,
                width: None,
            }
        );
        assert!(c.is_valid(&ranges()));
        // S_t clamped at both ends of 1..=10.
        assert_eq!(
            Chromosome::from_example(&example(1), &ranges()).s_t,
            [1.0, 1.0, 1.0, 2.0]
        );
        assert_eq!(
            Chromosome::from_example(&example(10), &ranges()).s_t,
            [9.0, 10.0, 10.0, 10.0]
        );
        // Out-of-range example values are clamped.
        let e = ExampleSummary {
            gap: 9.0,
            n_neighbors: 9,
            average_pnew: f32::NAN,
            percentage_cells: 1.5,
            t_b: 40,
            beams: 0,
        };
        let c = Chromosome::from_example(&e, &ranges());
        assert!(c.is_valid(&ranges()), "{c:?}");
        assert_eq!((c.b_gap, c.n_neighbors, c.b_beams), (2.0, 5, 1));
    }

    #[test]
    fn decode_builds_the_fig6_labels() {
        let c = Chromosome::from_example(&example(4), &ranges());
        let r = c.decode(&ranges());
        assert_eq!(
            r.big_gap,
            Trapezoid::new(0.31 - 0.01, 0.31, 2.0, 2.0).unwrap()
        );
        assert_eq!(
            r.qftp.high_new,
            Trapezoid::new(0.62 - 0.01, 0.62, 1.0, 1.0).unwrap()
        );
        assert_eq!(
            r.qftp.q_s,
            Trapezoid::new(0.7 - 0.01, 0.7, 1.0, 1.0).unwrap()
        );
        assert_eq!(r.qftp.s_t, Trapezoid::new(3.0, 4.0, 4.0, 5.0).unwrap());
        assert_eq!(r.qftp.q_t, Trapezoid::new(0.49, 0.5, 1.0, 1.0).unwrap());
        assert_eq!(r.high_beams, Trapezoid::new(2.0, 3.0, 20.0, 20.0).unwrap());
        assert_eq!(r.n_neighbors, 3);
        assert_eq!(r.qftp.persistence, Persistence::PartialPersistence);
        assert_eq!(
            r.to_string(),
            "IF gap is >= 0.31 m AND P_new(n=3) is >= 0.62 in >= 70 % of the cells in >= 50 % \
             of scans 4-4 (partly 3-5) before now AND beams is >= 3 THEN moving object"
                .replace("scans 4-4", "scan 4")
        );
        // A garbage chromosome still decodes to a valid rule.
        let bad = Chromosome {
            b_gap: f32::NAN,
            n_neighbors: 1,
            b_new: f32::INFINITY,
            b_qs: -3.0,
            s_t: [7.0, f32::NAN, 2.0, 99.0],
            b_qt: 0.5,
            b_beams: 0,
            persistence: Persistence::Persistence,
            width: None,
        };
        let r = bad.decode(&ranges());
        assert_eq!(r.qftp.s_t, Trapezoid::new(1.0, 2.0, 7.0, 10.0).unwrap());
        assert_eq!(r.high_beams.b(), 1.0);
    }

    #[test]
    fn gene_ranges_from_patterns() {
        let p = |gap: f32, beams: u32| Pattern {
            still: false,
            gap,
            beams,
            beam_ids: vec![],
            n_cells: 0,
            t_before: 10,
            n_max: 5,
            instants: 0,
            p_new: vec![],
            laser: 0,
            laser_xy: [0.0; 2],
            odom_xy: [0.0; 2],
            shape: Default::default(),
        };
        let ps = [p(0.4, 7), p(1.7, 3), p(f32::INFINITY, 2)];
        let r = GeneRanges::from_patterns(&ps, 10, 5);
        assert_eq!(
            r,
            GeneRanges {
                max_gap: 1.7,
                prec_gap: 0.01,
                max_beams: 7,
                t_before: 10,
                n_max: 5,
                evolve_persistence: false,
                max_width: None,
            }
        );
        let r = GeneRanges::from_patterns(std::iter::empty(), 10, 5);
        assert_eq!((r.max_gap, r.max_beams), (0.0, 1));
    }

    #[test]
    fn crossover_swaps_a_middle_segment() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let x = Chromosome::from_example(&example(4), &ranges());
        let y = Chromosome {
            b_gap: 1.5,
            n_neighbors: 0,
            b_new: 0.1,
            b_qs: 0.2,
            s_t: [1.0, 2.0, 8.0, 9.0],
            b_qt: 0.9,
            b_beams: 17,
            persistence: Persistence::PartialPersistence,
            width: None,
        };
        let mut seen_cuts = std::collections::BTreeSet::new();
        for _ in 0..200 {
            let (c, d) = x.two_point_crossover(&y, &mut rng);
            // Gene by gene, each child takes it from one parent and the other child from the
            // other; the swapped genes form one segment i..j, not the whole chromosome.
            let from_y = [
                c.b_gap == y.b_gap,
                c.n_neighbors == y.n_neighbors,
                c.b_new == y.b_new,
                c.b_qs == y.b_qs,
                c.s_t == y.s_t,
                c.b_qt == y.b_qt,
                c.b_beams == y.b_beams,
            ];
            assert_eq!(d.b_gap == x.b_gap, from_y[0]);
            assert_eq!(d.s_t == x.s_t, from_y[4]);
            let i = from_y.iter().position(|&b| b);
            let j = from_y.iter().rposition(|&b| b);
            if let (Some(i), Some(j)) = (i, j) {
                assert!(from_y[i..=j].iter().all(|&b| b), "{from_y:?}");
                seen_cuts.insert((i, j));
            }
            assert!(!from_y.iter().all(|&b| b));
            assert!(c.is_valid(&ranges()) && d.is_valid(&ranges()));
        }
        // Both cut points vary.
        assert!(seen_cuts.len() > 10, "{seen_cuts:?}");
    }

    #[test]
    fn step_mutation_moves_by_one_precision() {
        let r = ranges();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let base = Chromosome::from_example(&example(4), &r);
        for _ in 0..50 {
            let mut c = base.clone();
            c.step_mutation(0, &r, &mut rng);
            assert!(((c.b_gap - base.b_gap).abs() - 0.01).abs() < 1e-6);
            let mut c = base.clone();
            c.step_mutation(2, &r, &mut rng);
            assert!(((c.b_new - base.b_new).abs() - 0.01).abs() < 1e-6);
            let mut c = base.clone();
            c.step_mutation(6, &r, &mut rng);
            assert_eq!(c.b_beams.abs_diff(base.b_beams), 1);
            let mut c = base.clone();
            c.step_mutation(1, &r, &mut rng);
            assert_eq!(c.n_neighbors.abs_diff(base.n_neighbors), 1);
            // Persistence does not evolve by default.
            let mut c = base.clone();
            c.step_mutation(7, &r, &mut rng);
            c.random_mutation(7, &r, &mut rng);
            assert_eq!(c, base);
        }
        // At a bound the step reflects inward.
        let mut c = base.clone();
        c.b_qt = 1.0;
        c.step_mutation(5, &r, &mut rng);
        assert!((c.b_qt - 0.99).abs() < 1e-6);
        let mut c = base.clone();
        c.b_beams = 1;
        c.step_mutation(6, &r, &mut rng);
        assert_eq!(c.b_beams, 2);
    }

    #[test]
    fn s_t_shift_expand_contract_by_hand() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut outcomes = std::collections::BTreeSet::new();
        for _ in 0..300 {
            let s = step_s_t([3.0, 4.0, 6.0, 7.0], 10.0, &mut rng);
            outcomes.insert(s.map(|x| x as i32));
        }
        let expected: std::collections::BTreeSet<[i32; 4]> = [
            [4, 5, 7, 8], // shift up
            [2, 3, 5, 6], // shift down
            [2, 3, 7, 8], // expand
            [4, 5, 5, 6], // contract
        ]
        .into_iter()
        .collect();
        assert_eq!(outcomes, expected);
        // At the edges: shift goes the only way it can; expand clamps; contract keeps a
        // narrow core.
        let mut outcomes = std::collections::BTreeSet::new();
        for _ in 0..300 {
            outcomes.insert(step_s_t([1.0, 1.0, 2.0, 3.0], 3.0, &mut rng).map(|x| x as i32));
        }
        let expected: std::collections::BTreeSet<[i32; 4]> = [
            [1, 1, 2, 3], // shift impossible both ways
            [1, 1, 3, 3], // expand: a, b clamped at 1, c up, d clamped at 3
            [1, 1, 2, 2], // contract: core 1-2 kept, d in by one
        ]
        .into_iter()
        .collect();
        assert_eq!(outcomes, expected);
        let mut outcomes = std::collections::BTreeSet::new();
        for _ in 0..300 {
            outcomes.insert(step_s_t([1.0, 1.0, 1.0, 2.0], 10.0, &mut rng).map(|x| x as i32));
        }
        let expected: std::collections::BTreeSet<[i32; 4]> = [
            [2, 2, 2, 3], // shift (down impossible)
            [1, 1, 2, 3], // expand
            [1, 1, 1, 1], // contract
        ]
        .into_iter()
        .collect();
        assert_eq!(outcomes, expected);
    }

    #[test]
    fn mutate_is_deterministic_per_seed() {
        let r = ranges();
        let run = |seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut c = Chromosome::from_example(&example(4), &r);
            for _ in 0..100 {
                c.mutate(0.25, &r, &mut rng);
            }
            c
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn persistence_evolves_only_when_asked() {
        let r = GeneRanges {
            evolve_persistence: true,
            ..ranges()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut c = Chromosome::from_example(&example(4), &r);
        c.step_mutation(7, &r, &mut rng);
        assert_ne!(c.persistence, Persistence::PartialPersistence);
        assert!(c.is_valid(&r));
        assert!(!c.is_valid(&ranges()));
        let mut kinds = std::collections::BTreeSet::new();
        for _ in 0..100 {
            c.random_mutation(7, &r, &mut rng);
            kinds.insert(format!("{:?}", c.persistence));
        }
        assert_eq!(kinds.len(), 3);
    }

    fn ranges_strategy() -> impl Strategy<Value = GeneRanges> {
        (
            0.0f32..5.0,
            0.001f32..0.1,
            1u32..50,
            1usize..15,
            0usize..7,
            any::<bool>(),
            prop::option::of(-0.5f32..2.0),
        )
            .prop_map(
                |(max_gap, prec_gap, max_beams, t_before, n_max, evolve_persistence, max_width)| {
                    GeneRanges {
                        max_gap,
                        prec_gap,
                        max_beams,
                        t_before,
                        n_max,
                        evolve_persistence,
                        max_width,
                    }
                },
            )
    }

    fn example_strategy() -> impl Strategy<Value = ExampleSummary> {
        (
            -1.0f32..6.0,
            0usize..9,
            -0.5f32..1.5,
            -0.5f32..1.5,
            0usize..20,
            0u32..60,
        )
            .prop_map(
                |(gap, n_neighbors, average_pnew, percentage_cells, t_b, beams)| ExampleSummary {
                    gap,
                    n_neighbors,
                    average_pnew,
                    percentage_cells,
                    t_b,
                    beams,
                },
            )
    }

    fn rule_is_valid(rule: &Rule, r: &GeneRanges) -> bool {
        let t = |t: &Trapezoid| {
            [t.a(), t.b(), t.c(), t.d()].iter().all(|x| x.is_finite())
                && t.a() <= t.b()
                && t.b() <= t.c()
                && t.c() <= t.d()
        };
        t(&rule.big_gap)
            && t(&rule.qftp.high_new)
            && t(&rule.qftp.q_s)
            && t(&rule.qftp.s_t)
            && t(&rule.qftp.q_t)
            && t(&rule.high_beams)
            && rule.qftp.s_t.a() >= 1.0
            && rule.qftp.s_t.d() <= r.t_before as f32
            && rule.n_neighbors <= r.n_max
            && rule.leg_width.is_some() == r.max_width.is_some()
            && rule.leg_width.as_ref().is_none_or(|w| t(w) && w.a() >= 0.0)
    }

    proptest! {
        /// Every operator keeps every gene in range and every decoded trapezoid valid.
        #[test]
        fn operators_keep_genes_in_range(
            r in ranges_strategy(), e1 in example_strategy(), e2 in example_strategy(),
            seed in any::<u64>(), p_rm in 0.0f64..=1.0, steps in 1usize..60,
            w1 in prop::option::of(-0.2f32..1.5), w2 in prop::option::of(-0.2f32..1.5),
        ) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            // A width of None stands for a pattern without a shape (NaN).
            let mut x = Chromosome::from_example(&e1, &r).with_width(w1.unwrap_or(f32::NAN), &r);
            let mut y = Chromosome::from_example(&e2, &r).with_width(w2.unwrap_or(f32::NAN), &r);
            prop_assert!(x.is_valid(&r) && y.is_valid(&r));
            for k in 0..steps {
                let (c, d) = x.two_point_crossover(&y, &mut rng);
                prop_assert!(c.is_valid(&r), "{:?}", c);
                prop_assert!(d.is_valid(&r), "{:?}", d);
                x = c;
                y = d;
                x.mutate(p_rm, &r, &mut rng);
                y.random_mutation(k % (WIDTH_GENE + 1), &r, &mut rng);
                x.step_mutation((k + 3) % (WIDTH_GENE + 1), &r, &mut rng);
                prop_assert!(x.is_valid(&r), "{:?}", x);
                prop_assert!(y.is_valid(&r), "{:?}", y);
                prop_assert!(rule_is_valid(&x.decode(&r), &r));
                prop_assert!(rule_is_valid(&y.decode(&r), &r));
            }
        }
    }
}
