//! Global nearest-neighbour data association: the assignment of detections to tracks that
//! minimises the total squared Mahalanobis distance, within a gate, by the Hungarian
//! (Kuhn-Munkres) algorithm of the `pathfinding` crate.
//!
//! `pathfinding::kuhn_munkres` maximises a sum of integer weights over a matrix with no more
//! rows than columns. Costs become weights as `w = round((gate - cost) * COST_SCALE)`
//! ([`COST_SCALE`] = 10^6: squared Mahalanobis distances resolved to 10^-6, far below
//! any difference that matters, and far from `i64` overflow). Every track (row) also gets
//! a column of its own, "no detection", of weight 0, and gated-out pairs get
//! [`INFEASIBLE`], so a pair is taken only when its cost is under the gate and the
//! assignment minimises `sum(matched costs) + gate * unmatched tracks` exactly (up to the
//! rounding). The problem is split into the connected components of its feasible pairs first
//! and each is solved alone (the same optimum; in a crowd, 30 tracks become a few small
//! problems instead of one `30 x 70` one).

use pathfinding::kuhn_munkres::{Weights, kuhn_munkres, kuhn_munkres_min};
use pathfinding::matrix::Matrix;

/// Costs are scaled by this before rounding to integers.
pub const COST_SCALE: f64 = 1e6;

/// The weight of a forbidden pair: below any sum of feasible weights (a gate of at most
/// 10^6 on at most 10^4 rows stays above it).
pub const INFEASIBLE: i64 = -(1 << 60);

/// Weights of the gated problem: `rows x cols` pairs, then one "no detection" column per row.
struct Gated {
    rows: usize,
    cols: usize,
    w: Vec<i64>,
}

impl Weights<i64> for Gated {
    fn rows(&self) -> usize {
        self.rows
    }
    fn columns(&self) -> usize {
        self.cols + self.rows
    }
    fn at(&self, row: usize, col: usize) -> i64 {
        if col < self.cols {
            self.w[row * self.cols + col]
        } else if col - self.cols == row {
            0
        } else {
            INFEASIBLE
        }
    }
    fn neg(&self) -> Self {
        // Not used by `kuhn_munkres` (only by `kuhn_munkres_min`); kept exact anyway.
        Gated {
            rows: self.rows,
            cols: self.cols,
            w: self.w.iter().map(|&v| -v).collect(),
        }
    }
}

/// For each of `rows` tracks, the detection (of `cols`) assigned to it, if any: the
/// assignment minimising the total cost of the pairs taken plus `gate` per track left
/// without one. `cost(r, c)` is `None` for a pair outside the gate; costs above `gate` are
/// treated as outside it.
pub fn assign_gated(
    rows: usize,
    cols: usize,
    gate: f64,
    mut cost: impl FnMut(usize, usize) -> Option<f64>,
) -> Vec<Option<usize>> {
    let mut out = vec![None; rows];
    if rows == 0 || cols == 0 {
        return out;
    }
    // Weights of the feasible pairs, and the components of the graph they make: the optimum
    // of the whole problem is the union of the optima of its components (no pair joins two
    // of them), and most components are one track and one detection.
    let mut w = vec![INFEASIBLE; rows * cols];
    let mut parent: Vec<usize> = (0..rows + cols).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for r in 0..rows {
        for c in 0..cols {
            if let Some(v) = cost(r, c).filter(|v| v.is_finite() && *v <= gate) {
                w[r * cols + c] = ((gate - v.max(0.0)) * COST_SCALE).round() as i64;
                let (a, b) = (find(&mut parent, r), find(&mut parent, rows + c));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    // Components in order of their smallest member (a row when it has one).
    let mut members: Vec<(usize, Vec<usize>, Vec<usize>)> = Vec::new();
    let mut slot = vec![usize::MAX; rows + cols];
    for i in 0..rows + cols {
        let root = find(&mut parent, i);
        if slot[root] == usize::MAX {
            slot[root] = members.len();
            members.push((root, Vec::new(), Vec::new()));
        }
        let m = &mut members[slot[root]];
        if i < rows {
            m.1.push(i);
        } else {
            m.2.push(i - rows);
        }
    }
    for (_, rs, cs) in members {
        match (rs.len(), cs.len()) {
            (0, _) | (_, 0) => {}
            (1, 1) => out[rs[0]] = Some(cs[0]),
            _ => {
                let sub = Gated {
                    rows: rs.len(),
                    cols: cs.len(),
                    w: rs
                        .iter()
                        .flat_map(|&r| cs.iter().map(move |&c| (r, c)))
                        .map(|(r, c)| w[r * cols + c])
                        .collect(),
                };
                let (_, cols_of) = kuhn_munkres(&sub);
                for (k, c) in cols_of.into_iter().enumerate() {
                    if c < sub.cols && sub.at(k, c) != INFEASIBLE {
                        out[rs[k]] = Some(cs[c]);
                    }
                }
            }
        }
    }
    out
}

/// The one-to-one pairing of `rows` with `cols` (as many pairs as the smaller side) of least
/// total `dist` (what `munkres.compute` gives on a rectangular matrix), as `(row, col)` in
/// row order; distances are rounded to 10^-6.
pub fn min_total_pairs(
    rows: usize,
    cols: usize,
    mut dist: impl FnMut(usize, usize) -> f64,
) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    let q = |v: f64| (v.clamp(0.0, 1e9) * COST_SCALE).round() as i64;
    if rows <= cols {
        let mut m = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                m.push(q(dist(r, c)));
            }
        }
        let m = Matrix::from_vec(rows, cols, m).expect("rows * cols values");
        let (_, a) = kuhn_munkres_min(&m);
        a.into_iter().enumerate().collect()
    } else {
        let mut m = Vec::with_capacity(rows * cols);
        for c in 0..cols {
            for r in 0..rows {
                m.push(q(dist(r, c)));
            }
        }
        let m = Matrix::from_vec(cols, rows, m).expect("rows * cols values");
        let (_, a) = kuhn_munkres_min(&m);
        let mut pairs: Vec<(usize, usize)> =
            a.into_iter().enumerate().map(|(c, r)| (r, c)).collect();
        pairs.sort_unstable();
        pairs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Greedy nearest-neighbour would give track 0 detection 0 (cost 1) and leave track 1
    /// (cost 2 to detection 0, 8 to detection 1) with 8: total 9. The global optimum is
    /// 0 -> 1 (cost 3), 1 -> 0 (cost 2): total 5.
    #[test]
    fn global_not_greedy() {
        let c = [[1.0, 3.0], [2.0, 8.0]];
        let a = assign_gated(2, 2, 9.0, |r, k| Some(c[r][k]));
        assert_eq!(a, vec![Some(1), Some(0)]);
    }

    /// A pair outside the gate is never taken, even when it is the only one.
    #[test]
    fn gate_is_respected() {
        let a = assign_gated(2, 1, 4.0, |r, _| if r == 0 { Some(5.0) } else { None });
        assert_eq!(a, vec![None, None]);
        let a = assign_gated(2, 1, 4.0, |r, _| Some(if r == 0 { 3.0 } else { 1.0 }));
        assert_eq!(a, vec![None, Some(0)]);
        assert_eq!(assign_gated(3, 0, 4.0, |_, _| Some(0.0)), vec![None; 3]);
    }

    /// Two pairs under the gate beat one cheap pair and one miss when
    /// `c1 + c2 < c_cheap + gate`.
    #[test]
    fn misses_cost_the_gate() {
        // Track 0: det 0 at 1, det 1 at 3.5; track 1: det 0 at 0.5 only.
        let c = [[Some(1.0), Some(3.5)], [Some(0.5), None]];
        let a = assign_gated(2, 2, 4.0, |r, k| c[r][k]);
        // Pairs (0,1) + (1,0): 4.0; (1,0) + miss of 0: 0.5 + 4 = 4.5.
        assert_eq!(a, vec![Some(1), Some(0)]);
    }

    #[test]
    fn min_total_pairs_rectangular() {
        let d = [[1.0, 0.2], [0.3, 5.0], [0.1, 0.4]];
        // rows 3 > cols 2: two pairs, least total: (2,0)=0.1 + (0,1)=0.2.
        assert_eq!(min_total_pairs(3, 2, |r, c| d[r][c]), vec![(0, 1), (2, 0)]);
        let t = [[1.0, 0.3, 0.1], [0.2, 5.0, 0.4]];
        assert_eq!(min_total_pairs(2, 3, |r, c| t[r][c]), vec![(0, 2), (1, 0)]);
    }

    proptest! {
        /// On small problems the assignment equals the brute-force optimum.
        #[test]
        fn optimal_on_small_problems(
            rows in 1usize..4, cols in 1usize..4,
            raw in proptest::collection::vec(0.0f64..12.0, 16),
        ) {
            let gate = 9.0;
            let cost = |r: usize, c: usize| {
                let v = raw[r * 4 + c];
                (v <= gate).then_some(v)
            };
            let a = assign_gated(rows, cols, gate, cost);
            let total = |a: &[Option<usize>]| -> f64 {
                a.iter().enumerate().map(|(r, c)| c.map_or(gate, |c| raw[r * 4 + c])).sum()
            };
            // Brute force over every partial injection.
            fn all(r: usize, rows: usize, cols: usize, used: &mut Vec<bool>,
                   cur: &mut Vec<Option<usize>>, out: &mut Vec<Vec<Option<usize>>>) {
                if r == rows { out.push(cur.clone()); return; }
                cur.push(None);
                all(r + 1, rows, cols, used, cur, out);
                cur.pop();
                for c in 0..cols {
                    if !used[c] {
                        used[c] = true; cur.push(Some(c));
                        all(r + 1, rows, cols, used, cur, out);
                        cur.pop(); used[c] = false;
                    }
                }
            }
            let mut out = Vec::new();
            all(0, rows, cols, &mut vec![false; cols], &mut Vec::new(), &mut out);
            let best = out.iter()
                .filter(|x| x.iter().enumerate().all(|(r, c)| c.is_none_or(|c| raw[r * 4 + c] <= gate)))
                .map(|x| total(x)).fold(f64::INFINITY, f64::min);
            prop_assert!((total(&a) - best).abs() < 1e-4, "{} vs {}", total(&a), best);
            // One-to-one.
            let mut seen = vec![false; cols];
            for c in a.iter().flatten() { prop_assert!(!seen[*c]); seen[*c] = true; }
        }
    }
}
