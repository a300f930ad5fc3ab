//! Synthetic labelled patterns for tests and benches of the learner (no simulation).
//!
//! Moving objects have a clear gap, a few beams and high `P_new` that grows with `t_b` (a
//! slow leg still covers part of its cells one scan before) and drops a little with
//! `n_neighbors`; static patterns mostly have low `P_new`, with some noisy cells at small
//! windows that larger windows filter out, and small gaps half of the time. A few moving
//! objects look static (occlusions), so no rule base reaches 100 %.

use crate::dataset::LabeledPattern;
use crate::pattern::Pattern;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Shape of a synthetic data set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyntheticSpec {
    /// Moving-object examples.
    pub moving: usize,
    /// Static patterns.
    pub statics: usize,
    /// `T_BEFORE`.
    pub t_before: usize,
    /// `N_MAX`.
    pub n_max: usize,
    /// Mean number of cells per pattern (cells are drawn in `mean/2 ..= 3 mean/2`).
    pub cells: usize,
    /// Fraction of moving objects that look static (unlearnable).
    pub occluded: f64,
}

impl Default for SyntheticSpec {
    /// About the size of one training fold of `paper-hall`: 1000 moving and 5000 static
    /// patterns of about 8 cells, 10 instants, `n_max` 5, 2 % occluded.
    fn default() -> Self {
        Self {
            moving: 1000,
            statics: 5000,
            t_before: 10,
            n_max: 5,
            cells: 8,
            occluded: 0.02,
        }
    }
}

fn pattern<R: Rng + ?Sized>(spec: &SyntheticSpec, moving: bool, rng: &mut R) -> Pattern {
    let cells = rng.random_range((spec.cells / 2).max(1)..=(spec.cells * 3 / 2).max(1));
    let instants = if rng.random_bool(0.05) {
        rng.random_range(1..=spec.t_before.max(1))
    } else {
        spec.t_before
    };
    let looks_moving = moving && !rng.random_bool(spec.occluded);
    let (gap, beams) = if moving {
        (rng.random_range(0.2f32..3.0), rng.random_range(2u32..=10))
    } else if rng.random_bool(0.5) {
        (rng.random_range(0.0f32..0.3), rng.random_range(1u32..=30))
    } else {
        (rng.random_range(0.2f32..3.0), rng.random_range(1u32..=30))
    };
    let level: f32 = if looks_moving {
        rng.random_range(0.55..0.95)
    } else {
        rng.random_range(0.0..0.3)
    };
    let noisy = !looks_moving && rng.random_bool(0.2);
    let mut p_new = vec![0.0f32; (spec.n_max + 1) * spec.t_before * cells];
    for n in 0..=spec.n_max {
        for t_b in 1..=instants {
            for c in 0..cells {
                let base = if looks_moving {
                    (level - 0.04 * n as f32) * (0.5 + 0.15 * t_b as f32).min(1.0)
                } else if noisy && n < 2 && rng.random_bool(0.5) {
                    rng.random_range(0.5..1.0)
                } else {
                    level * 0.8f32.powi(n as i32)
                };
                let v = base + rng.random_range(-0.1f32..0.1);
                p_new[(n * spec.t_before + t_b - 1) * cells + c] = v.clamp(0.0, 1.0);
            }
        }
    }
    Pattern {
        still: false,
        gap,
        beams,
        beam_ids: Vec::new(),
        n_cells: cells,
        t_before: spec.t_before,
        n_max: spec.n_max,
        instants,
        p_new,
        laser: 0,
        laser_xy: [0.0, 0.0],
        odom_xy: [0.0, 0.0],
        shape: Default::default(),
    }
}

/// A synthetic data set drawn from `seed`: the moving examples and the static patterns
/// interleaved as scans would give them (scan index = position / 6).
pub fn synthetic(spec: &SyntheticSpec, seed: u64) -> Vec<LabeledPattern> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let total = spec.moving + spec.statics;
    let (mut m, mut s) = (0, 0);
    (0..total)
        .map(|i| {
            // Spread the moving examples evenly through the data.
            let moving = m < spec.moving && (s >= spec.statics || m * total <= i * spec.moving);
            if moving {
                m += 1;
            } else {
                s += 1;
            }
            LabeledPattern {
                pattern: pattern(spec, moving, &mut rng),
                moving,
                scan: i / 6,
            }
        })
        .collect()
}
