//! Nelder-Mead in the unit box `[0, 1]^d`, as an explicit state stepped by its caller (argmin's
//! shape: the solver says which points it wants next, [`NelderMead::ask`], and takes their
//! values, [`NelderMead::tell`]), so that the caller evaluates a batch in parallel, counts the
//! evaluations against its budget and keeps the best point seen.
//!
//! The standard coefficients (Nelder & Mead 1965; reflection 1, expansion 2, contraction 0.5,
//! shrink 0.5), every point clamped into the box. The initial simplex is `x0` and `x0 +- step`
//! along each axis (towards the box's inside). When the simplex has collapsed (every vertex
//! within [`NelderMead::tolerance`] of the best on every axis) the search restarts around the
//! best vertex with half the step, so a budget is never left unspent on a point.
//!
//! A noisy objective is the caller's to tame: `qftr calibrate` averages each point over the
//! same seeds (common random numbers), which makes it a deterministic function of the point.

/// What the solver waits for.
#[derive(Clone, Debug, PartialEq)]
enum Pending {
    /// The new vertices of an initial simplex (the best vertex, kept, is `keep`).
    Init {
        keep: Option<(Vec<f64>, f64)>,
        points: Vec<Vec<f64>>,
    },
    /// The reflection of the worst vertex.
    Reflect(Vec<f64>),
    /// The expansion, after a reflection better than the best.
    Expand {
        reflected: (Vec<f64>, f64),
        point: Vec<f64>,
    },
    /// The outside contraction, after a reflection between the second worst and the worst.
    ContractOutside {
        reflected: (Vec<f64>, f64),
        point: Vec<f64>,
    },
    /// The inside contraction, after a reflection no better than the worst.
    ContractInside(Vec<f64>),
    /// Every vertex but the best, shrunk towards it.
    Shrink(Vec<Vec<f64>>),
}

/// Nelder-Mead's state: the simplex (vertices with their values, best first) and what it waits
/// for.
#[derive(Clone, Debug)]
pub struct NelderMead {
    simplex: Vec<(Vec<f64>, f64)>,
    pending: Pending,
    step: f64,
    /// Collapse size (per axis) below which the search restarts, in the box's units.
    pub tolerance: f64,
    /// Restarts so far.
    pub restarts: usize,
}

fn clamp(x: Vec<f64>) -> Vec<f64> {
    x.into_iter()
        .map(|v| {
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect()
}

/// `x0` and one point per axis `step` away from it, towards the inside of the box.
fn initial_points(x0: &[f64], step: f64) -> Vec<Vec<f64>> {
    (0..x0.len())
        .map(|i| {
            let mut x = x0.to_vec();
            x[i] = if x[i] + step <= 1.0 {
                x[i] + step
            } else {
                x[i] - step
            };
            x
        })
        .collect()
}

/// `a + t (b - a)`, clamped into the box.
fn along(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    clamp(a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect())
}

impl NelderMead {
    /// A search from `x0` (clamped into the box) with an initial simplex of side `step`.
    pub fn new(x0: &[f64], step: f64) -> Self {
        let x0 = clamp(x0.to_vec());
        let mut points = vec![x0.clone()];
        points.extend(initial_points(&x0, step));
        Self {
            simplex: Vec::new(),
            pending: Pending::Init { keep: None, points },
            step,
            tolerance: 1e-3,
            restarts: 0,
        }
    }

    /// A search from `x0` whose value `f0` is known: only the other vertices of the initial
    /// simplex are asked for.
    pub fn with_value(x0: &[f64], f0: f64, step: f64) -> Self {
        let x0 = clamp(x0.to_vec());
        let points = initial_points(&x0, step);
        Self {
            simplex: Vec::new(),
            pending: Pending::Init {
                keep: Some((x0, if f0.is_finite() { f0 } else { f64::INFINITY })),
                points,
            },
            step,
            tolerance: 1e-3,
            restarts: 0,
        }
    }

    /// The points whose values the solver needs next, in order.
    pub fn ask(&self) -> Vec<Vec<f64>> {
        match &self.pending {
            Pending::Init { points, .. } | Pending::Shrink(points) => points.clone(),
            Pending::Reflect(x)
            | Pending::Expand { point: x, .. }
            | Pending::ContractOutside { point: x, .. }
            | Pending::ContractInside(x) => vec![x.clone()],
        }
    }

    /// The simplex, best vertex first (empty before the first [`tell`](Self::tell)).
    pub fn simplex(&self) -> &[(Vec<f64>, f64)] {
        &self.simplex
    }

    /// Takes the values of the points of the last [`ask`](Self::ask), in its order, and
    /// decides the next step. Panics if the count differs (a caller's bug).
    pub fn tell(&mut self, values: &[f64]) {
        let asked = self.ask();
        assert_eq!(asked.len(), values.len(), "tell: one value per asked point");
        // A non-finite value counts as the worst possible.
        let values: Vec<f64> = values
            .iter()
            .map(|v| if v.is_finite() { *v } else { f64::INFINITY })
            .collect();
        let pending = std::mem::replace(&mut self.pending, Pending::Shrink(Vec::new()));
        match pending {
            Pending::Init { keep, points } => {
                self.simplex = keep.into_iter().collect();
                self.simplex.extend(points.into_iter().zip(values));
                self.order();
            }
            Pending::Shrink(points) => {
                self.simplex.truncate(1);
                self.simplex.extend(points.into_iter().zip(values));
                self.order();
            }
            Pending::Reflect(x) => {
                let fr = values[0];
                let n = self.simplex.len();
                let best = self.simplex[0].1;
                let second_worst = self.simplex[n - 2].1;
                let worst = self.simplex[n - 1].1;
                let c = self.centroid();
                if fr < best {
                    let point = along(&c, &x, 2.0);
                    self.pending = Pending::Expand {
                        reflected: (x, fr),
                        point,
                    };
                    return;
                } else if fr < second_worst {
                    self.replace_worst((x, fr));
                } else if fr < worst {
                    let point = along(&c, &x, 0.5);
                    self.pending = Pending::ContractOutside {
                        reflected: (x, fr),
                        point,
                    };
                    return;
                } else {
                    let w = self.simplex[n - 1].0.clone();
                    self.pending = Pending::ContractInside(along(&c, &w, 0.5));
                    return;
                }
            }
            Pending::Expand { reflected, point } => {
                let fe = values[0];
                if fe < reflected.1 {
                    self.replace_worst((point, fe));
                } else {
                    self.replace_worst(reflected);
                }
            }
            Pending::ContractOutside { reflected, point } => {
                let fc = values[0];
                if fc <= reflected.1 {
                    self.replace_worst((point, fc));
                } else {
                    self.pending = self.shrink();
                    return;
                }
            }
            Pending::ContractInside(point) => {
                let fc = values[0];
                let worst = self.simplex[self.simplex.len() - 1].1;
                if fc < worst {
                    self.replace_worst((point, fc));
                } else {
                    self.pending = self.shrink();
                    return;
                }
            }
        }
        self.pending = self.next_reflection();
    }

    /// Sorts the simplex by value, best first (stable: ties keep their order).
    fn order(&mut self) {
        self.simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    }

    fn replace_worst(&mut self, v: (Vec<f64>, f64)) {
        let n = self.simplex.len();
        self.simplex[n - 1] = v;
        self.order();
    }

    /// The centroid of every vertex but the worst.
    fn centroid(&self) -> Vec<f64> {
        let n = self.simplex.len() - 1;
        let d = self.simplex[0].0.len();
        (0..d)
            .map(|i| self.simplex[..n].iter().map(|(x, _)| x[i]).sum::<f64>() / n as f64)
            .collect()
    }

    fn shrink(&self) -> Pending {
        let best = &self.simplex[0].0;
        Pending::Shrink(
            self.simplex[1..]
                .iter()
                .map(|(x, _)| along(best, x, 0.5))
                .collect(),
        )
    }

    /// The reflection of the worst vertex through the others' centroid, or a restart around
    /// the best vertex when the simplex has collapsed.
    fn next_reflection(&mut self) -> Pending {
        let best = self.simplex[0].clone();
        let collapsed = self.simplex.iter().all(|(x, _)| {
            x.iter()
                .zip(&best.0)
                .all(|(a, b)| (a - b).abs() < self.tolerance)
        });
        if collapsed {
            self.restarts += 1;
            self.step = (self.step / 2.0).max(4.0 * self.tolerance);
            let points = initial_points(&best.0, self.step);
            return Pending::Init {
                keep: Some(best),
                points,
            };
        }
        let c = self.centroid();
        let worst = &self.simplex[self.simplex.len() - 1].0;
        Pending::Reflect(along(worst, &c, 2.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    /// The first steps on f(x, y) = (x - 0.9)^2 + (y - 0.9)^2 from (0.5, 0.5), step 0.25, by
    /// hand: the simplex (0.5,0.5) 0.32, (0.75,0.5) 0.1825, (0.5,0.75) 0.1825; best (0.75,0.5)
    /// (the tie keeps the ask order), worst (0.5,0.5); centroid (0.625, 0.625); reflection
    /// (0.75, 0.75) 0.045 < best: expansion (0.875, 0.875) 0.00125, kept.
    #[test]
    fn first_steps_by_hand() {
        let f = |x: &[f64]| (x[0] - 0.9).powi(2) + (x[1] - 0.9).powi(2);
        let mut nm = NelderMead::new(&[0.5, 0.5], 0.25);
        let init = nm.ask();
        assert_eq!(init, vec![vec![0.5, 0.5], vec![0.75, 0.5], vec![0.5, 0.75]]);
        nm.tell(&init.iter().map(|x| f(x)).collect::<Vec<_>>());
        assert!(close(&nm.simplex()[0].0, &[0.75, 0.5]));
        let r = nm.ask();
        assert_eq!(r.len(), 1);
        assert!(close(&r[0], &[0.75, 0.75]), "{r:?}");
        nm.tell(&[f(&r[0])]);
        let e = nm.ask();
        assert!(close(&e[0], &[0.875, 0.875]), "{e:?}");
        nm.tell(&[f(&e[0])]);
        assert!(close(&nm.simplex()[0].0, &[0.875, 0.875]));
        assert!((nm.simplex()[0].1 - 0.00125).abs() < 1e-15);
    }

    /// A reflection worse than every vertex gives the inside contraction, half way from the
    /// centroid to the worst vertex; one no better than that shrinks towards the best.
    #[test]
    fn contraction_and_shrink_by_hand() {
        let mut nm = NelderMead::new(&[0.5, 0.5], 0.25);
        nm.tell(&[3.0, 1.0, 2.0]);
        // Best (0.75, 0.5), then (0.5, 0.75), worst (0.5, 0.5); centroid (0.625, 0.625).
        assert!(close(&nm.ask()[0], &[0.75, 0.75]));
        nm.tell(&[5.0]);
        assert!(close(&nm.ask()[0], &[0.5625, 0.5625]));
        nm.tell(&[9.0]);
        let shrunk = nm.ask();
        assert_eq!(shrunk.len(), 2);
        assert!(close(&shrunk[0], &[0.625, 0.625]) && close(&shrunk[1], &[0.625, 0.5]));
    }

    #[test]
    fn points_stay_in_the_box_and_the_initial_simplex_turns_inwards() {
        let nm = NelderMead::new(&[0.9, 1.5], 0.25);
        assert_eq!(
            nm.ask(),
            vec![vec![0.9, 1.0], vec![0.65, 1.0], vec![0.9, 0.75]]
        );
    }

    /// A convex function in 3 dimensions, its minimum (0.3, 0.7, 0) on the box's face: 400
    /// steps make the simplex collapse (restart) at least once, and a restart keeps the best
    /// vertex, so the best ends within the collapse size of where the last collapse happened.
    /// That is the minimum up to a few collapse sizes: a simplex collapses only where no
    /// reflection, expansion or contraction of it improves, and on a smooth convex function
    /// that is near the minimum. The bound, 5 tolerances (0.005), is that margin; the values at
    /// the end are checked too (f at the minimum is 0).
    #[test]
    fn it_finds_a_quadratic_minimum_and_restarts_when_collapsed() {
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + 2.0 * (x[1] - 0.7).powi(2) + 0.1 * x[2];
        let mut nm = NelderMead::new(&[0.9, 0.1, 0.5], 0.2);
        for _ in 0..400 {
            let pts = nm.ask();
            let v: Vec<f64> = pts.iter().map(|x| f(x)).collect();
            nm.tell(&v);
        }
        let (best, fb) = &nm.simplex()[0];
        let bound = 5.0 * nm.tolerance;
        for (b, m) in best.iter().zip([0.3, 0.7, 0.0]) {
            assert!((b - m).abs() < bound, "{best:?}");
        }
        // Within the bound on every axis f is at most 0.005^2 + 2 x 0.005^2 + 0.1 x 0.005 =
        // 0.000575.
        assert!(*fb < 0.0006 + 1e-12, "{fb}");
        assert!(nm.restarts > 0);
    }

    /// Started with a known value, the solver asks only for the other vertices, and keeps
    /// the start when it is the best.
    #[test]
    fn a_start_with_a_known_value_is_not_asked_again() {
        let mut nm = NelderMead::with_value(&[0.5, 0.5], 0.1, 0.25);
        assert_eq!(nm.ask(), vec![vec![0.75, 0.5], vec![0.5, 0.75]]);
        nm.tell(&[0.3, 0.2]);
        assert_eq!(nm.simplex()[0], (vec![0.5, 0.5], 0.1));
        assert_eq!(nm.simplex().len(), 3);
    }
}
