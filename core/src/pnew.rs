//! Eq. (1) and (2): the probability that a cell is newly occupied (issue 3).
//!
//! Eq. (2) is `min_{k,l} P_occ(t) * (1 - P_occ^{i+k,j+l}(t - t_b))`. `P_occ(t)` of the centre
//! cell does not depend on the window, so the minimum is `P_occ(t)` times the window minimum of
//! `1 - P_occ(t - t_b)`. That minimum is computed only for the cells of the patterns, on a
//! small patch of the grid's history around them, and for `n + 1` it is the minimum for `n`
//! and of the ring of cells at Chebyshev distance `n + 1` ([`window_minima`]): each cell of the
//! largest window is read once.

use crate::grid::{OccupancyGrid, probability_fixed};

/// Eq. (1): `P_new(t, t_b) = P_occ(t) * (1 - P_occ(t - t_b))` for one cell.
#[inline]
pub fn p_new_eq1(p_occ_now: f32, p_occ_before: f32) -> f32 {
    p_occ_now * (1.0 - p_occ_before)
}

/// Window minima of a dense row-major patch of width `w` around `(cx, cy)`: `out[n]` is the
/// minimum over the `(2n + 1)^2` cells within Chebyshev distance `n`, for `n = 0..out.len()`.
/// The minimum for `n + 1` is the one for `n` and the ring at distance `n + 1`.
///
/// Cells of a window that fall outside the patch are skipped (the patch is expected to hold
/// every window; [`pnew_block`] builds it so).
pub fn window_minima(patch: &[f32], w: usize, cx: usize, cy: usize, out: &mut [f32]) {
    if out.is_empty() || w == 0 {
        return;
    }
    let h = patch.len() / w;
    let n = out.len() - 1;
    if cx < w && cy < h && cx >= n && cy >= n && cx + n < w && cy + n < h {
        // Every window inside the patch: rows are slices, no bounds tests per cell.
        let mut m = patch[cy * w + cx];
        out[0] = m;
        for (r, slot) in out.iter_mut().enumerate().skip(1) {
            let top = &patch[(cy - r) * w + cx - r..=(cy - r) * w + cx + r];
            let bottom = &patch[(cy + r) * w + cx - r..=(cy + r) * w + cx + r];
            // `if a < m` rather than f32::min: the values are finite, and this is one `minss`.
            for (&a, &b) in top.iter().zip(bottom) {
                let ab = if a < b { a } else { b };
                m = if ab < m { ab } else { m };
            }
            for y in cy - r + 1..cy + r {
                let (a, b) = (patch[y * w + cx - r], patch[y * w + cx + r]);
                let ab = if a < b { a } else { b };
                m = if ab < m { ab } else { m };
            }
            *slot = m;
        }
        return;
    }
    let at = |x: i64, y: i64| -> f32 {
        if x < 0 || y < 0 || x as usize >= w || y as usize >= h {
            f32::INFINITY
        } else {
            patch[y as usize * w + x as usize]
        }
    };
    let (cx, cy) = (cx as i64, cy as i64);
    let mut m = at(cx, cy);
    out[0] = m;
    for (r, slot) in out.iter_mut().enumerate().skip(1) {
        let r = r as i64;
        for x in cx - r..=cx + r {
            m = m.min(at(x, cy - r)).min(at(x, cy + r));
        }
        for y in cy - r + 1..cy + r {
            m = m.min(at(cx - r, y)).min(at(cx + r, y));
        }
        *slot = m;
    }
}

/// The window minimum of [`window_minima`] by brute force (the reference of the tests).
pub fn window_min_brute(patch: &[f32], w: usize, cx: usize, cy: usize, n: usize) -> f32 {
    let h = patch.len() / w.max(1);
    let mut m = f32::INFINITY;
    for y in cy.saturating_sub(n)..=(cy + n).min(h.saturating_sub(1)) {
        for x in cx.saturating_sub(n)..=(cx + n).min(w.saturating_sub(1)) {
            m = m.min(patch[y * w + x]);
        }
    }
    m
}

/// Reusable buffers for [`pnew_block`] (no allocation per pattern once warm).
#[derive(Clone, Debug, Default)]
pub struct PnewScratch {
    free: Vec<i16>,
    mins: Vec<i16>,
}

/// Eq. (2) for every cell of a pattern: returns `(instants, p_new)` with `p_new` laid out as
/// `Pattern::p_new`, `[n][t_b - 1][cell]` for `n = 0..=n_max`, `t_b = 1..=t_before`; rows
/// beyond `instants` (the history the grid has) are zero.
pub fn pnew_block(
    grid: &OccupancyGrid,
    cells: &[[i64; 2]],
    n_max: usize,
    t_before: usize,
    scratch: &mut PnewScratch,
) -> (usize, Vec<f32>) {
    let instants = grid.instants().min(t_before);
    let n_cells = cells.len();
    let mut p_new = vec![0.0f32; (n_max + 1) * t_before * n_cells];
    if n_cells == 0 || instants == 0 {
        return (instants, p_new);
    }
    let n = n_max as i64;
    let (mut x0, mut y0, mut x1, mut y1) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
    for c in cells {
        x0 = x0.min(c[0]);
        y0 = y0.min(c[1]);
        x1 = x1.max(c[0]);
        y1 = y1.max(c[1]);
    }
    let (x0, y0) = (x0 - n, y0 - n);
    let w = (x1 + n - x0 + 1) as usize;
    let h = (y1 + n - y0 + 1) as usize;
    // free[(py * w + px) * stride + t_b - 1] = -L(t - t_b) over the patch, in fixed point: the
    // instants of a cell side by side, so that one window pass takes the minima of every
    // instant at once (LANES instants per vector). 1 - P_occ = sigmoid(-L) is monotonic in -L,
    // so the window minimum is taken on -L and one sigmoid (a table) is applied to it. The
    // buffer only grows: every value read is written first (lanes past `instants` hold
    // leftovers, whose minima are never read).
    let stride = instants.div_ceil(LANES) * LANES;
    if scratch.free.len() < w * h * stride {
        scratch.free.resize(w * h * stride, 0);
    }
    for py in 0..h {
        for px in 0..w {
            let base = (py * w + px) * stride;
            let c = [x0 + px as i64, y0 + py as i64];
            if let Some(l) = grid.unchanged_for(c, instants) {
                // Most cells: one value for every instant, written a vector at a time.
                for chunk in scratch.free[base..base + stride].chunks_exact_mut(LANES) {
                    chunk.copy_from_slice(&[-l; LANES]);
                }
                continue;
            }
            let slot = &mut scratch.free[base..base + instants];
            grid.history_fixed(c, slot);
            slot.iter_mut().for_each(|l| *l = -*l);
        }
    }
    if scratch.mins.len() < (n_max + 1) * stride {
        scratch.mins.resize((n_max + 1) * stride, 0);
    }
    let block = t_before * n_cells;
    let patch = &scratch.free[..w * h * stride];
    for (ci, c) in cells.iter().enumerate() {
        let p_now = grid.p_occ(*c);
        let (cx, cy) = ((c[0] - x0) as usize, (c[1] - y0) as usize);
        window_minima_lanes(patch, w, stride, cx, cy, n_max, &mut scratch.mins);
        for k in 0..instants {
            // The minimum only falls as the window grows: one product per distinct value.
            let mut last = (i16::MIN, 0.0f32);
            for nn in 0..=n_max {
                let m = scratch.mins[nn * stride + k];
                if m != last.0 {
                    last = (m, p_now * probability_fixed(m as i32));
                }
                p_new[nn * block + k * n_cells + ci] = last.1;
            }
        }
    }
    (instants, p_new)
}

/// Instants handled together by [`window_minima_lanes`] (16 fixed-point values: two SSE2
/// vectors).
const LANES: usize = 16;

/// [`window_minima`] for every instant at once: `patch` holds `stride` fixed-point values
/// per cell (`stride` a multiple of [`LANES`]), and `out[n * stride + k]` gets the minimum of
/// value `k` over the window of Chebyshev radius `n` around `(cx, cy)`, for `n = 0..=n_max`.
/// Every window must lie inside the patch (as [`pnew_block`] builds it); if not, nothing is
/// written.
fn window_minima_lanes(
    patch: &[i16],
    w: usize,
    stride: usize,
    cx: usize,
    cy: usize,
    n_max: usize,
    out: &mut [i16],
) {
    const L: usize = LANES;
    let h = patch.len() / (w * stride).max(1);
    if !stride.is_multiple_of(L)
        || cx < n_max
        || cy < n_max
        || cx + n_max >= w
        || cy + n_max >= h
        || out.len() < (n_max + 1) * stride
    {
        return;
    }
    let at = |x: usize, y: usize, j: usize| -> [i16; L] {
        let base = (y * w + x) * stride + j;
        <[i16; L]>::try_from(&patch[base..base + L]).unwrap_or([i16::MAX; L])
    };
    // Lane by lane on fixed-size arrays: two `pminsw` per 16 values.
    let min = |m: &mut [i16; L], v: [i16; L]| {
        for k in 0..L {
            m[k] = m[k].min(v[k]);
        }
    };
    for j in (0..stride).step_by(L) {
        let mut m = at(cx, cy, j);
        out[j..j + L].copy_from_slice(&m);
        for r in 1..=n_max {
            for x in cx - r..=cx + r {
                min(&mut m, at(x, cy - r, j));
                min(&mut m, at(x, cy + r, j));
            }
            for y in cy - r + 1..cy + r {
                min(&mut m, at(cx - r, y, j));
                min(&mut m, at(cx + r, y, j));
            }
            out[r * stride + j..r * stride + j + L].copy_from_slice(&m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{GridConfig, Ray, probability};
    use proptest::prelude::*;

    #[test]
    fn eq1_by_hand() {
        assert!((p_new_eq1(0.9, 0.2) - 0.72).abs() < 1e-6);
        assert_eq!(p_new_eq1(0.5, 1.0), 0.0);
    }

    #[test]
    fn window_minima_by_hand() {
        // 5 x 5 patch, centre (2, 2).
        #[rustfmt::skip]
        let patch = [
            0.1, 0.9, 0.9, 0.9, 0.9,
            0.9, 0.9, 0.9, 0.9, 0.9,
            0.9, 0.9, 0.8, 0.9, 0.9,
            0.9, 0.7, 0.9, 0.9, 0.9,
            0.9, 0.9, 0.9, 0.9, 0.9,
        ];
        let mut out = [0.0; 3];
        window_minima(&patch, 5, 2, 2, &mut out);
        assert_eq!(out, [0.8, 0.7, 0.1]);
    }

    proptest! {
        #[test]
        fn window_minima_match_brute_force(
            w in 1usize..14, h in 1usize..14, seed in proptest::collection::vec(0.0f32..1.0, 196),
            cx in 0usize..14, cy in 0usize..14, n_max in 0usize..7,
        ) {
            let patch: Vec<f32> = seed[..w * h].to_vec();
            let (cx, cy) = (cx % w, cy % h);
            let mut out = vec![0.0; n_max + 1];
            window_minima(&patch, w, cx, cy, &mut out);
            for (n, &m) in out.iter().enumerate() {
                prop_assert_eq!(m, window_min_brute(&patch, w, cx, cy, n));
            }
            // Larger windows never raise the minimum.
            for pair in out.windows(2) {
                prop_assert!(pair[1] <= pair[0]);
            }
        }
    }

    proptest! {
        /// The all-instants window pass against [`window_minima`] on each instant's plane.
        #[test]
        fn lane_minima_match_per_instant_minima(
            w in 1usize..12, h in 1usize..12, instants in 1usize..12, n_max in 0usize..5,
            seed in proptest::collection::vec(-5.0f32..5.0, 12 * 12 * 16),
            cx in 0usize..12, cy in 0usize..12,
        ) {
            // Fixed-point values (as `pnew_block` uses), compared with the float reference.
            let stride = instants.div_ceil(LANES) * LANES;
            let patch: Vec<i16> = seed[..w * h * stride].iter().map(|v| (v * 900.0) as i16).collect();
            let (cx, cy) = (cx % w, cy % h);
            let mut out = vec![i16::MIN; (n_max + 1) * stride];
            window_minima_lanes(&patch, w, stride, cx, cy, n_max, &mut out);
            let inside = cx >= n_max && cy >= n_max && cx + n_max < w && cy + n_max < h;
            let mut plane = vec![0.0f32; w * h];
            let mut mins = vec![0.0f32; n_max + 1];
            for k in 0..instants {
                for (i, v) in plane.iter_mut().enumerate() {
                    *v = patch[i * stride + k] as f32;
                }
                window_minima(&plane, w, cx, cy, &mut mins);
                for (n, &m) in mins.iter().enumerate() {
                    let got = out[n * stride + k];
                    if inside {
                        prop_assert_eq!(got as f32, m);
                    } else {
                        // Windows outside the patch: nothing written.
                        prop_assert_eq!(got, i16::MIN);
                    }
                }
            }
        }
    }

    fn grid() -> OccupancyGrid {
        OccupancyGrid::new(
            GridConfig {
                cell_size_m: 0.05,
                side_cells: 64,
                l_occ: 2.0,
                l_free: -0.5,
                t_before: 3,
                hold_hits: 0,
            },
            [0.0, 0.0],
        )
    }

    #[test]
    fn block_matches_eq2_by_brute_force() {
        let mut g = grid();
        let origin = [0.01, 0.01];
        // Two instants with rays to different ends, then the current one.
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin,
                end: [0.41, 0.21],
                hit: true,
            }],
        );
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin,
                end: [0.51, 0.31],
                hit: true,
            }],
        );
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin,
                end: [0.46, 0.26],
                hit: true,
            }],
        );
        let cells = [[9, 5], [8, 4], [10, 6]];
        let mut scratch = PnewScratch::default();
        let n_max = 2;
        let (instants, block) = pnew_block(&g, &cells, n_max, 3, &mut scratch);
        assert_eq!(instants, 2);
        let mut hist = [0.0f32; 3];
        for (ci, &c) in cells.iter().enumerate() {
            for t_b in 1..=3 {
                for n in 0..=n_max {
                    let got = block[n * 3 * cells.len() + (t_b - 1) * cells.len() + ci];
                    if t_b > instants {
                        assert_eq!(got, 0.0);
                        continue;
                    }
                    let mut expect = f32::INFINITY;
                    for dy in -(n as i64)..=n as i64 {
                        for dx in -(n as i64)..=n as i64 {
                            g.history([c[0] + dx, c[1] + dy], &mut hist);
                            let before = probability(hist[t_b - 1]);
                            expect = expect.min(p_new_eq1(g.p_occ(c), before));
                        }
                    }
                    assert!(
                        (got - expect).abs() < 1e-6,
                        "c {c:?} t_b {t_b} n {n}: {got} vs {expect}"
                    );
                }
            }
        }
    }
}
