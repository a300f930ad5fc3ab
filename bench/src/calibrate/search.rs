//! The search: the objective (the mean over the seeds of `qftr realism`'s summary for the
//! scenario at a point of the unit box), Nelder-Mead stepping through it within a budget of
//! evaluations, and the best point seen.
//!
//! One evaluation is one point run with every seed; the points a step asks for and their
//! seeds run in parallel (rayon), each a pure function of its point and seed, collected in
//! order, so the result is the same bytes whatever the number of threads. A point whose
//! scenario the simulator refuses (a crowd that cannot fit the hall) scores 1, the worst KS.

use rayon::prelude::*;
use serde::Serialize;

use qftr_core::perception::PerceptionParams;
use qftr_scenarios::Scenario;

use super::nelder_mead::NelderMead;
use super::params::{Param, Value};
use crate::realism::{self, RealismReport, Samples, StatRow};
use crate::realism_sim::simulated_statistics;

/// Side of the initial simplex in the unit box: a fifth of each key's range.
pub const INITIAL_STEP: f64 = 0.2;

/// What to fit and how hard to try.
#[derive(Clone, Debug)]
pub struct Search<'a> {
    /// The recording's statistics.
    pub real: &'a Samples,
    /// The scenario before fitting: the base with the recording's facts.
    pub start: &'a Scenario,
    /// Perception for the statistics (the base's).
    pub perception: &'a PerceptionParams,
    /// The keys fitted, in order.
    pub params: Vec<&'static Param>,
    /// The simulation seeds each point is averaged over.
    pub seeds: Vec<u64>,
    /// Evaluations at most.
    pub budget: usize,
}

/// One evaluation in the history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// 0-based index (0: the start).
    pub evaluation: usize,
    /// The fitted keys' values, in [`Search::params`] order.
    pub values: Vec<Value>,
    /// Mean summary over the seeds.
    pub summary: f64,
    /// Each seed's summary.
    pub per_seed: Vec<f64>,
    /// The best summary seen up to and including this evaluation.
    pub best_so_far: f64,
    /// Why a simulation failed (its seeds score 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A point's comparison, averaged over the seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointReport {
    /// Mean summary over the seeds.
    pub summary: f64,
    /// Each seed's summary (the first is what `qftr realism` gives with the first seed).
    pub per_seed: Vec<f64>,
    /// Mean `inputs` over the seeds.
    pub inputs: f64,
    /// Each statistic: the recording's mean, the simulation's mean over seeds and the KS
    /// distance averaged over seeds.
    pub stats: Vec<StatRow>,
}

/// What the search found.
#[derive(Clone, Debug)]
pub struct Found {
    /// Every evaluation, in order.
    pub history: Vec<Evaluation>,
    /// The index of the best evaluation (the earliest of equals).
    pub best: usize,
    /// The start's comparison.
    pub before: PointReport,
    /// The best's comparison.
    pub after: PointReport,
    /// The start's samples with the first seed.
    pub before_samples: Samples,
    /// The best's samples with the first seed.
    pub after_samples: Samples,
    /// The fitted scenario (the start with the best values).
    pub scenario: Scenario,
    /// Nelder-Mead's restarts.
    pub restarts: usize,
}

/// One point's runs, one per seed.
#[derive(Clone)]
struct PointRuns {
    runs: Vec<Result<(RealismReport, Samples), String>>,
}

impl PointRuns {
    fn per_seed(&self) -> Vec<f64> {
        self.runs
            .iter()
            .map(|r| r.as_ref().map_or(1.0, |(rep, _)| rep.summary))
            .collect()
    }

    fn summary(&self) -> f64 {
        let v = self.per_seed();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }

    fn error(&self) -> Option<String> {
        self.runs.iter().find_map(|r| r.as_ref().err().cloned())
    }

    fn report(&self, real: &Samples) -> PointReport {
        let ok: Vec<&RealismReport> = self
            .runs
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .map(|(r, _)| r)
            .collect();
        let per_seed = self.per_seed();
        let k = ok.len().max(1) as f64;
        let stats = match ok.first() {
            Some(first) => first
                .stats
                .iter()
                .enumerate()
                .map(|(i, row)| StatRow {
                    sim: ok.iter().map(|r| r.stats[i].sim).sum::<f64>() / k,
                    distance: ok.iter().map(|r| r.stats[i].distance).sum::<f64>() / k,
                    sim_p90: ok.iter().map(|r| r.stats[i].sim_p90).sum::<f64>() / k,
                    ..row.clone()
                })
                .collect(),
            None => realism::compare(real, &Samples::new()).stats,
        };
        PointReport {
            summary: self.summary(),
            per_seed,
            inputs: ok.iter().map(|r| r.inputs).sum::<f64>() / k,
            stats,
        }
    }

    /// The first seed's samples (empty when it failed).
    fn first_samples(&self) -> Samples {
        match self.runs.first() {
            Some(Ok((_, s))) => s.clone(),
            _ => Samples::new(),
        }
    }
}

impl Search<'_> {
    /// The fitted keys' values at `u`.
    pub fn values(&self, u: &[f64]) -> Vec<Value> {
        self.params
            .iter()
            .zip(u)
            .map(|(p, u)| p.value(*u))
            .collect()
    }

    /// The start with `values` set.
    pub fn scenario_with(&self, values: &[Value]) -> Scenario {
        let mut s = self.start.clone();
        for (p, v) in self.params.iter().zip(values) {
            p.set(&mut s, v);
        }
        s
    }

    /// The start's point in the unit box.
    pub fn start_point(&self) -> Vec<f64> {
        self.params
            .iter()
            .map(|p| p.unit(&p.get(self.start)))
            .collect()
    }

    /// Runs every point with every seed, in parallel, results in order.
    fn run_points(&self, points: &[Vec<Value>]) -> Vec<PointRuns> {
        let k = self.seeds.len();
        let jobs: Vec<(usize, u64)> = (0..points.len())
            .flat_map(|i| self.seeds.iter().map(move |s| (i, *s)))
            .collect();
        let mut results: Vec<Result<(RealismReport, Samples), String>> = jobs
            .par_iter()
            .map(|&(i, seed)| {
                let s = self.scenario_with(&points[i]);
                simulated_statistics(&s, seed, self.perception)
                    .map(|(samples, _)| (realism::compare(self.real, &samples), samples))
                    .map_err(|e| e.to_string())
            })
            .collect();
        let mut out = Vec::with_capacity(points.len());
        for _ in 0..points.len() {
            let rest = results.split_off(k.min(results.len()));
            out.push(PointRuns {
                runs: std::mem::replace(&mut results, rest),
            });
        }
        out
    }

    /// Searches until the budget is spent, calling `observe` after each evaluation.
    pub fn run(&self, observe: &mut dyn FnMut(&Evaluation)) -> Found {
        let mut nm = NelderMead::new(&self.start_point(), INITIAL_STEP);
        let mut history: Vec<Evaluation> = Vec::new();
        let mut best: Option<(usize, PointRuns)> = None;
        let mut before: Option<PointRuns> = None;
        while history.len() < self.budget {
            let asked = nm.ask();
            let room = self.budget - history.len();
            let points: Vec<Vec<Value>> = asked.iter().take(room).map(|u| self.values(u)).collect();
            let runs = self.run_points(&points);
            let mut values = Vec::with_capacity(runs.len());
            for (v, r) in points.into_iter().zip(runs) {
                let summary = r.summary();
                values.push(summary);
                let improves = best.as_ref().is_none_or(|(_, b)| summary < b.summary());
                let e = Evaluation {
                    evaluation: history.len(),
                    values: v,
                    summary,
                    per_seed: r.per_seed(),
                    best_so_far: match &best {
                        Some((_, b)) if !improves => b.summary(),
                        _ => summary,
                    },
                    error: r.error(),
                };
                observe(&e);
                if before.is_none() {
                    before = Some(r.clone());
                }
                if improves {
                    best = Some((e.evaluation, r));
                }
                history.push(e);
            }
            if values.len() < asked.len() {
                break;
            }
            nm.tell(&values);
        }
        let before = before.unwrap_or(PointRuns { runs: Vec::new() });
        let (best_index, best_runs) = best.unwrap_or((0, before.clone()));
        let scenario = history
            .get(best_index)
            .map_or_else(|| self.start.clone(), |e| self.scenario_with(&e.values));
        Found {
            before: before.report(self.real),
            after: best_runs.report(self.real),
            before_samples: before.first_samples(),
            after_samples: best_runs.first_samples(),
            history,
            best: best_index,
            scenario,
            restarts: nm.restarts,
        }
    }
}
