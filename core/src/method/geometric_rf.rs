//! `geometric-rf` and `geometric-rf-pnew`: the geometric leg detectors of ROS (`leg_detector`,
//! Arras et al. 2007) and Leigh's `leg_tracker` (Leigh et al. 2015): a random forest on the
//! cluster features of [`crate::features`], optionally with `P_new` statistics of the
//! pattern's cells (the occupancy cue `leg_tracker` adds with its map).
//!
//! The forest is smartcore's CART trees (Gini, unlimited depth, `sqrt(features)` features
//! tried per split, a class-stratified bootstrap sample per tree). Each tree is fitted on its
//! own seed, derived from the run's seed and the tree's index, so trees can be fitted in
//! parallel and the model is the same bytes whatever the thread count. A pattern's score is the
//! fraction of trees voting *moving object*; the model's threshold is 0.5 (majority vote).

use super::{KnowledgeBase, Method, MethodName};
use crate::dataset::LabeledPattern;
use crate::features::{N_GEOMETRIC, geometric};
use crate::learner::{IterStats, LearnerError, ValidGaParams};
use crate::pattern::Pattern;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use smartcore::ensemble::random_forest_classifier::{
    RandomForestClassifier, RandomForestClassifierParameters,
};
use smartcore::linalg::basic::matrix::DenseMatrix;
use std::sync::Arc;

/// Trees of a forest.
pub const N_TREES: usize = 50;

/// Number of `P_new` features ([`pnew_stats`]).
pub const N_PNEW: usize = 3;

type Cart = RandomForestClassifier<f64, u32, DenseMatrix<f64>, Vec<u32>>;

/// One tree of the forest (a smartcore forest of one tree, shared, compared by its JSON).
#[derive(Clone, Debug)]
pub struct Tree(Arc<Cart>);

impl Serialize for Tree {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Tree {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Cart::deserialize(d).map(|c| Tree(Arc::new(c)))
    }
}

impl PartialEq for Tree {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
            || serde_json::to_string(&*self.0).ok() == serde_json::to_string(&*other.0).ok()
    }
}

/// A learned forest: whether it reads the `P_new` features, and its trees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Forest {
    /// `true` for `geometric-rf-pnew` (the geometric features followed by [`pnew_stats`]).
    pub pnew: bool,
    /// The trees, in the order of their seeds.
    pub trees: Vec<Tree>,
}

impl Forest {
    /// Fraction of the trees that call `p` a moving object.
    pub fn vote(&self, p: &Pattern) -> f32 {
        if self.trees.is_empty() {
            return 0.0;
        }
        let Ok(x) = DenseMatrix::from_2d_vec(&vec![features(p, self.pnew)]) else {
            return 0.0;
        };
        let yes = self
            .trees
            .iter()
            .filter(|t| t.0.predict(&x).is_ok_and(|y| y.first() == Some(&1)))
            .count();
        yes as f32 / self.trees.len() as f32
    }
}

impl Forest {
    /// Checks that every tree can score a pattern: smartcore's prediction indexes nodes,
    /// features and classes without bounds checks and follows children without end, so a
    /// forest read from a file is walked first (from its JSON, smartcore's fields being
    /// private). Each tree needs classes, at least one node, both children or none, children
    /// after their parent (no cycles) and inside the tree, split features among the
    /// [`features`] the forest reads, and leaf outputs among its classes.
    pub fn check(&self) -> Result<(), String> {
        let n_features = N_GEOMETRIC + if self.pnew { N_PNEW } else { 0 };
        for (t, tree) in self.trees.iter().enumerate() {
            let v = serde_json::to_value(&*tree.0).map_err(|e| format!("tree {t}: {e}"))?;
            check_tree(&v, n_features).map_err(|e| format!("forest tree {t}: {e}"))?;
        }
        Ok(())
    }
}

fn check_tree(v: &serde_json::Value, n_features: usize) -> Result<(), String> {
    let n_classes = v["classes"]
        .as_array()
        .map(Vec::len)
        .filter(|&n| n > 0)
        .ok_or("no classes")?;
    let trees = v["trees"].as_array().ok_or("no trees")?;
    for (d, dt) in trees.iter().enumerate() {
        let nodes = dt["nodes"]
            .as_array()
            .filter(|n| !n.is_empty())
            .ok_or_else(|| format!("decision tree {d} has no nodes"))?;
        for (i, node) in nodes.iter().enumerate() {
            let at = || format!("decision tree {d} node {i}");
            let child = |k: &str| node[k].as_u64().map(|c| c as usize);
            match (child("true_child"), child("false_child")) {
                (None, None) => {
                    let out = node["output"].as_u64().map(|o| o as usize);
                    if out.is_none_or(|o| o >= n_classes) {
                        return Err(format!(
                            "{}: output is not one of {n_classes} classes",
                            at()
                        ));
                    }
                }
                (Some(a), Some(b)) => {
                    if !(a > i && b > i && a < nodes.len() && b < nodes.len()) {
                        return Err(format!(
                            "{}: children {a} and {b} must come after it among {} nodes",
                            at(),
                            nodes.len()
                        ));
                    }
                    let f = node["split_feature"].as_u64().map(|f| f as usize);
                    if f.is_none_or(|f| f >= n_features) {
                        return Err(format!(
                            "{}: split_feature is not one of {n_features}",
                            at()
                        ));
                    }
                }
                _ => return Err(format!("{}: one child without the other", at())),
            }
        }
    }
    Ok(())
}

/// `P_new` statistics of the pattern's cells at `n_neighbors = 0`: the mean over the cells in
/// the current scan (`t_b = 1`, Eq. 10's `average_pnew`), the mean over every cell and
/// `t_b = 1..=instants`, and the largest of those values. Zeros without history.
pub fn pnew_stats(p: &Pattern) -> [f64; N_PNEW] {
    if p.instants == 0 || p.n_cells == 0 || p.p_new.len() < p.instants * p.n_cells {
        return [0.0; N_PNEW];
    }
    let v = p.view(0);
    let now = v.row(1);
    let all = &v.values()[..p.instants * p.n_cells];
    let mean = |s: &[f32]| s.iter().map(|&x| x as f64).sum::<f64>() / s.len() as f64;
    let max = all.iter().fold(0.0f64, |m, &x| m.max(x as f64));
    [mean(now), mean(all), max]
}

/// The feature vector of `p`: the geometric features, then the `P_new` ones when `pnew`.
pub fn features(p: &Pattern, pnew: bool) -> Vec<f64> {
    let mut f = Vec::with_capacity(N_GEOMETRIC + N_PNEW);
    f.extend_from_slice(&geometric(&p.shape));
    if pnew {
        f.extend_from_slice(&pnew_stats(p));
    }
    f
}

/// The seed of tree `i` of a run seeded `seed` (SplitMix64 of the pair).
fn tree_seed(seed: u64, i: usize) -> u64 {
    let mut z = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Fits a forest of [`N_TREES`] trees on `train`, seeded.
pub fn fit_forest(
    train: &[&LabeledPattern],
    pnew: bool,
    seed: u64,
) -> Result<Forest, LearnerError> {
    let moving = train.iter().filter(|l| l.moving).count();
    if moving == 0 {
        return Err(LearnerError::NoExamples {
            patterns: train.len(),
        });
    }
    let rows: Vec<Vec<f64>> = train.iter().map(|l| features(&l.pattern, pnew)).collect();
    if let Some((index, _)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.iter().any(|x| !x.is_finite()))
    {
        return Err(LearnerError::MalformedPattern {
            index,
            reason: "a geometric or P_new feature is not finite".into(),
        });
    }
    let y: Vec<u32> = train.iter().map(|l| l.moving as u32).collect();
    let x = DenseMatrix::from_2d_vec(&rows).map_err(|e| LearnerError::InvalidParam {
        name: "features",
        reason: e.to_string(),
    })?;
    let trees = (0..N_TREES)
        .into_par_iter()
        .map(|i| {
            let params = RandomForestClassifierParameters::default()
                .with_n_trees(1)
                .with_seed(tree_seed(seed, i));
            Cart::fit(&x, &y, params)
                .map(|t| Tree(Arc::new(t)))
                .map_err(|e| LearnerError::InvalidParam {
                    name: "forest",
                    reason: e.to_string(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Forest { pnew, trees })
}

/// The random forest on the geometric features (`geometric-rf`), or on those and the `P_new`
/// statistics (`geometric-rf-pnew`).
#[derive(Clone, Copy, Debug, Default)]
pub struct GeometricRf {
    /// Add the `P_new` statistics.
    pub pnew: bool,
}

impl Method for GeometricRf {
    fn name(&self) -> MethodName {
        if self.pnew {
            MethodName::GeometricRfPnew
        } else {
            MethodName::GeometricRf
        }
    }

    fn fit(
        &self,
        train: &[&LabeledPattern],
        _params: &ValidGaParams,
        seed: u64,
        _observer: &mut dyn FnMut(&IterStats),
    ) -> Result<KnowledgeBase, LearnerError> {
        let forest = fit_forest(train, self.pnew, seed)?;
        let mut kb = KnowledgeBase::new(Vec::new());
        kb.threshold = 0.5;
        kb.method = self.name();
        kb.forest = Some(forest);
        Ok(kb)
    }

    fn score(&self, kb: &KnowledgeBase, p: &Pattern) -> (f32, Option<usize>) {
        match &kb.forest {
            Some(f) => (f.vote(p), Some(0)),
            None => (0.0, None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::Shape;

    /// A pattern whose points lie on an arc of radius `r` (a leg) or on a line (a wall), with
    /// `P_new` `pnew` in its one cell.
    fn pattern(leg: bool, k: usize, pnew: f32) -> LabeledPattern {
        let points = (0..6)
            .map(|j| {
                let t = j as f32 / 5.0;
                if leg {
                    let a = std::f32::consts::PI * (0.5 + t);
                    [2.0 + 0.06 * a.cos() + k as f32 * 1e-3, 0.06 * a.sin()]
                } else {
                    [2.0 + k as f32 * 1e-3, -0.3 + 0.6 * t]
                }
            })
            .collect();
        LabeledPattern {
            pattern: Pattern {
                still: false,
                gap: 0.5,
                beams: 6,
                beam_ids: vec![],
                n_cells: 1,
                t_before: 1,
                n_max: 0,
                instants: 1,
                p_new: vec![pnew],
                laser: 0,
                laser_xy: [2.0, 0.0],
                odom_xy: [2.0, 0.0],
                shape: Shape {
                    points,
                    occluded: [false, false],
                },
            },
            moving: leg,
            scan: k,
        }
    }

    fn data() -> Vec<LabeledPattern> {
        (0..20).map(|k| pattern(k % 2 == 0, k, 0.5)).collect()
    }

    #[test]
    fn pnew_stats_by_hand() {
        let mut p = pattern(true, 0, 0.0).pattern;
        p.n_cells = 2;
        p.t_before = 2;
        p.instants = 2;
        p.p_new = vec![0.2, 0.4, 0.9, 0.1];
        let s = pnew_stats(&p);
        assert!((s[0] - 0.3).abs() < 1e-6);
        assert!((s[1] - 0.4).abs() < 1e-6);
        assert!((s[2] - 0.9).abs() < 1e-6);
        p.instants = 0;
        assert_eq!(pnew_stats(&p), [0.0; 3]);
    }

    #[test]
    fn forest_separates_arcs_from_lines_and_is_seeded() {
        let d = data();
        let train: Vec<&LabeledPattern> = d.iter().collect();
        let a = fit_forest(&train, false, 7).unwrap();
        for l in &d {
            let v = a.vote(&l.pattern);
            assert_eq!(v >= 0.5, l.moving, "vote {v}");
        }
        let b = fit_forest(&train, false, 7).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        // Stored and read back, it votes the same.
        let back: Forest = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
        assert_eq!(back, a);
        assert_eq!(back.vote(&d[0].pattern), a.vote(&d[0].pattern));
        // The P_new variant reads three more features.
        assert_eq!(features(&d[0].pattern, true).len(), N_GEOMETRIC + N_PNEW);
        let none: Vec<&LabeledPattern> = train.iter().copied().filter(|l| !l.moving).collect();
        assert!(matches!(
            fit_forest(&none, true, 7),
            Err(LearnerError::NoExamples { .. })
        ));
    }

    #[test]
    fn forest_is_the_same_whatever_the_thread_count() {
        let d = data();
        let train: Vec<&LabeledPattern> = d.iter().collect();
        let json = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| serde_json::to_string(&fit_forest(&train, true, 3).unwrap()).unwrap())
        };
        assert_eq!(json(1), json(2));
    }
}
