//! The search: the objective (the mean over the seeds of `qftr realism`'s summary for the
//! scenario at a point of the unit box, plus the separation of any statistic whose samples do
//! not overlap the recording's at all: [`realism::search_distance`]), a sweep of each key then Nelder-Mead stepping through
//! it within a budget of evaluations, and the best point seen.
//!
//! The sweep comes first because Nelder-Mead moves locally and cannot cross the steps of a
//! choice key (how the robot drives) or of a small integer (how many people): from the start,
//! one key at a time, the keys whose statistic is farthest from the recording's first, it
//! tries every other choice of a choice key and [`SWEEP_POINTS`] points across the range of
//! any other key, and keeps the best before it goes on to the next key. Nelder-Mead then
//! starts from the swept point (its value known, not evaluated again).
//!
//! The place (`hall.layout_seed`) is swept last, among [`super::params::PLACES`] seeds, once
//! every other key is near its fit, and Nelder-Mead leaves it there. A recording shows one
//! place; a scenario whose every run draws its own place gives statistics that change more
//! from seed to seed than with any key (leigh-still-7's fit: summaries 0.20-0.34 over six
//! seeds, 0.25-0.31 and 0.27-0.33 with the place fixed to either of two seeds), so a best
//! chosen on two seeds fitted those seeds' places and not the recording's.
//!
//! One evaluation is one point run with every seed; the points a step asks for and their
//! seeds run in parallel (rayon), each a pure function of its point and seed, collected in
//! order, so the result is the same bytes whatever the number of threads. A point whose
//! scenario the simulator refuses (a crowd that cannot fit the hall) scores 1, the worst KS
//! (its objective 2, above any separation).
//!
//! Why not the plain summary: a KS distance saturates. When a statistic's simulated samples
//! all lie on one side of the recording's (leigh-still-demo's `no_return`: 66.5 % of its beams
//! see nothing, the still lobby's 90 %), its KS is 1 however far off the simulation is, and the
//! search has no slope to follow back; the separation gives it one and is 0 once the samples
//! overlap, where the objective is the summary again.

use rayon::prelude::*;
use serde::Serialize;

use qftr_core::perception::PerceptionParams;
use qftr_scenarios::Scenario;

use super::nelder_mead::NelderMead;
use super::params::{Param, Scale, Value};
use crate::realism::{self, RealismReport, Samples, StatRow};
use crate::realism_sim::simulated_statistics;

/// Side of the initial simplex in the unit box: a fifth of each key's range.
pub const INITIAL_STEP: f64 = 0.2;

/// Points the sweep tries across a float or integer key's range: the middles of as many equal
/// parts of its unit interval (a log key's in its log scale).
pub const SWEEP_POINTS: usize = 4;

/// What part of the search an evaluation belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    /// The start: the base with the recording's facts.
    Start,
    /// The sweep of one key from the best point so far.
    Sweep,
    /// Nelder-Mead from the swept point.
    NelderMead,
}

/// What to fit and how hard to try.
#[derive(Clone, Debug)]
pub struct Search<'a> {
    /// The recording's statistics.
    pub real: &'a Samples,
    /// The scenario before fitting: the base with the recording's facts.
    pub start: &'a Scenario,
    /// Perception for the statistics (the base's).
    pub perception: &'a PerceptionParams,
    /// The statistics the recording cannot show, left out of the summary
    /// ([`realism::compare_observed`]).
    pub unobserved: &'a [&'a str],
    /// The keys fitted, in order.
    pub params: Vec<&'static Param>,
    /// The simulation seeds each point is averaged over.
    pub seeds: Vec<u64>,
    /// Seeds the search never sees, on which the start and the best are scored once it is
    /// done ([`Found::held_out`]); none to skip.
    pub held_out: Vec<u64>,
    /// Evaluations at most.
    pub budget: usize,
    /// Rounds the budget is shared among: each sweeps every key from the best point so far,
    /// then runs Nelder-Mead from there (1: one sweep, then Nelder-Mead to the budget).
    pub rounds: usize,
}

/// One evaluation in the history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// 0-based index (0: the start).
    pub evaluation: usize,
    /// Which part of the search asked for it.
    pub stage: Stage,
    /// The key the sweep varied (its name), for a sweep's evaluation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swept: Option<&'static str>,
    /// The fitted keys' values, in [`Search::params`] order.
    pub values: Vec<Value>,
    /// Mean summary over the seeds.
    pub summary: f64,
    /// Mean objective over the seeds: the summary plus the separations
    /// ([`realism::search_distance`]); what the search minimises.
    pub objective: f64,
    /// Each seed's summary.
    pub per_seed: Vec<f64>,
    /// The least objective seen up to and including this evaluation.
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
    /// Mean objective over the seeds ([`realism::search_distance`]).
    pub objective: f64,
    /// Each seed's summary (the first is what `qftr realism` gives with the first seed).
    pub per_seed: Vec<f64>,
    /// Mean `inputs` over the seeds.
    pub inputs: f64,
    /// Each statistic: the recording's mean, the simulation's mean over seeds and the KS
    /// distance averaged over seeds.
    pub stats: Vec<StatRow>,
}

impl PointReport {
    /// The KS of statistic `stat` (1 when missing).
    pub fn ks(&self, stat: &str) -> f64 {
        self.stats
            .iter()
            .find(|s| s.name == stat)
            .map_or(1.0, |s| s.distance)
    }
}

/// What the search found.
#[derive(Clone, Debug)]
pub struct Found {
    /// Every evaluation, in order.
    pub history: Vec<Evaluation>,
    /// The index of the best evaluation (the least objective, the earliest of equals).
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
    /// Evaluations the first round's sweep made (the start's included).
    pub sweep_evaluations: usize,
    /// The evaluation each round began at (the first: 0, the start).
    pub round_starts: Vec<usize>,
    /// The start's and the best's comparisons on [`Search::held_out`]'s seeds, which the
    /// search never saw: a best chosen among many points on the same seeds fits those seeds'
    /// chance a little, and these say how much (`None` without held-out seeds).
    pub held_out: Option<HeldOut>,
}

/// The start and the best scored on seeds the search never saw.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldOut {
    /// The start's comparison.
    pub before: PointReport,
    /// The best's comparison.
    pub after: PointReport,
}

/// One point's runs, one per seed.
#[derive(Clone)]
struct PointRuns {
    /// Each seed's comparison, samples and objective.
    runs: Vec<Result<(RealismReport, Samples, f64), String>>,
}

impl PointRuns {
    fn per_seed(&self) -> Vec<f64> {
        self.runs
            .iter()
            .map(|r| r.as_ref().map_or(1.0, |(rep, _, _)| rep.summary))
            .collect()
    }

    fn summary(&self) -> f64 {
        let v = self.per_seed();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }

    /// The mean objective over the seeds, 2 for a failed seed.
    fn objective(&self) -> f64 {
        let v: Vec<f64> = self
            .runs
            .iter()
            .map(|r| r.as_ref().map_or(2.0, |(_, _, o)| *o))
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }

    fn error(&self) -> Option<String> {
        self.runs.iter().find_map(|r| r.as_ref().err().cloned())
    }

    fn report(&self, real: &Samples, unobserved: &[&str]) -> PointReport {
        let ok: Vec<&RealismReport> = self
            .runs
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .map(|(r, _, _)| r)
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
            None => realism::compare_observed(real, &Samples::new(), unobserved).stats,
        };
        PointReport {
            summary: self.summary(),
            objective: self.objective(),
            per_seed,
            inputs: ok.iter().map(|r| r.inputs).sum::<f64>() / k,
            stats,
        }
    }

    /// The first seed's samples (empty when it failed).
    fn first_samples(&self) -> Samples {
        match self.runs.first() {
            Some(Ok((_, s, _))) => s.clone(),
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
        self.run_points_with(points, &self.seeds)
    }

    /// Runs every point with every one of `seeds`, in parallel, results in order.
    fn run_points_with(&self, points: &[Vec<Value>], seeds: &[u64]) -> Vec<PointRuns> {
        let k = seeds.len();
        let jobs: Vec<(usize, u64)> = (0..points.len())
            .flat_map(|i| seeds.iter().map(move |s| (i, *s)))
            .collect();
        let mut results: Vec<Result<(RealismReport, Samples, f64), String>> = jobs
            .par_iter()
            .map(|&(i, seed)| {
                let s = self.scenario_with(&points[i]);
                simulated_statistics(&s, seed, self.perception)
                    .map(|(samples, _)| {
                        let r = realism::compare_observed(self.real, &samples, self.unobserved);
                        let objective = realism::search_distance(self.real, &samples, &r);
                        (r, samples, objective)
                    })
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

    /// The start's own values (the base's, exactly as it has them).
    pub fn start_values(&self) -> Vec<Value> {
        self.params.iter().map(|p| p.get(self.start)).collect()
    }

    /// The points of the unit interval the sweep tries for `p`, whose value is `current`:
    /// every other choice's middle, or the middles of [`SWEEP_POINTS`] parts, those giving the
    /// current value left out. A key whose range starts at zero (an artefact, an error, a
    /// crowd or clutter that may not be there at all) is tried at zero first: no middle
    /// reaches it, and a recording without, say, random error readings otherwise keeps the
    /// base's few until Nelder-Mead happens on zero.
    pub fn sweep_candidates(p: &Param, current: &Value) -> Vec<f64> {
        let n = match p.scale {
            Scale::Choice(c) => c.len(),
            Scale::Place(n) => n as usize,
            _ => SWEEP_POINTS,
        };
        let mut out: Vec<f64> = Vec::new();
        if matches!(p.scale, Scale::Linear | Scale::Int) && p.lo == 0.0 && p.value(0.0) != *current
        {
            out.push(0.0);
        }
        for j in 0..n {
            let u = (j as f64 + 0.5) / n as f64;
            let v = p.value(u);
            if v != *current && !out.iter().any(|w| p.value(*w) == v) {
                out.push(u);
            }
        }
        out
    }

    /// Whether fitted key `i` is a place (`hall.layout_seed`), which only the sweep moves.
    fn is_place(&self, i: usize) -> bool {
        matches!(self.params[i].scale, Scale::Place(_))
    }

    /// One sweep over the keys `order` from `here` (see [`Search::sweep_candidates`]) until
    /// `until` evaluations: each key's candidates evaluated together, the first of the least
    /// replacing the key's value when it beats the point so far.
    fn sweep(
        &self,
        t: &mut Tally,
        order: &[usize],
        here: &mut Here,
        until: usize,
        observe: &mut dyn FnMut(&Evaluation),
    ) {
        for &i in order {
            if t.history.len() >= until {
                break;
            }
            let p = self.params[i];
            let mut units = Self::sweep_candidates(p, &here.values[i]);
            units.truncate(until - t.history.len());
            let points: Vec<Vec<Value>> = units
                .iter()
                .map(|u| {
                    let mut v = here.values.clone();
                    v[i] = p.value(*u);
                    v
                })
                .collect();
            let f = t.evaluate(self, points.clone(), Stage::Sweep, Some(p.key), observe);
            // The first of the least, if it beats the point so far.
            let mut pick: Option<usize> = None;
            for (j, v) in f.iter().enumerate() {
                if *v < pick.map_or(here.f, |k| f[k]) {
                    pick = Some(j);
                }
            }
            if let Some(j) = pick {
                here.f = f[j];
                here.u[i] = units[j];
                here.values = points[j].clone();
            }
        }
    }

    /// Nelder-Mead from `here` over the keys `free` until `until` evaluations; returns its
    /// restarts.
    fn nelder_mead(
        &self,
        t: &mut Tally,
        free: &[usize],
        here: &Here,
        until: usize,
        observe: &mut dyn FnMut(&Evaluation),
    ) -> usize {
        if free.is_empty() || t.history.len() >= until {
            return 0;
        }
        let sub: Vec<f64> = free.iter().map(|&i| here.u[i]).collect();
        let mut nm = NelderMead::with_value(&sub, here.f, INITIAL_STEP);
        while t.history.len() < until {
            let asked = nm.ask();
            let room = until - t.history.len();
            let points: Vec<Vec<Value>> = asked
                .iter()
                .take(room)
                .map(|a| {
                    let mut u = here.u.clone();
                    for (k, &i) in free.iter().enumerate() {
                        u[i] = a[k];
                    }
                    self.values(&u)
                })
                .collect();
            let values = t.evaluate(self, points, Stage::NelderMead, None, observe);
            if values.len() < asked.len() {
                break;
            }
            nm.tell(&values);
        }
        nm.restarts
    }

    /// Searches until the budget is spent, calling `observe` after each evaluation.
    pub fn run(&self, observe: &mut dyn FnMut(&Evaluation)) -> Found {
        let mut t = Tally {
            history: Vec::new(),
            best: None,
            before: None,
        };
        // The start.
        let values = self.start_values();
        let f0 = t.evaluate(self, vec![values.clone()], Stage::Start, None, observe);
        let mut here = Here {
            u: self.start_point(),
            f: f0.first().copied().unwrap_or(1.0),
            values,
        };
        // The sweep's order: the keys whose statistic is farthest at the start first (ties in
        // the keys' order), the place last, chosen with every other key near its fit.
        let start_report = t
            .before
            .as_ref()
            .map(|r| r.report(self.real, self.unobserved));
        let mut order: Vec<usize> = (0..self.params.len()).collect();
        if let Some(r) = &start_report {
            order.sort_by(|&a, &b| {
                let ks = |i: usize| r.ks(self.params[i].stat);
                ks(b).total_cmp(&ks(a))
            });
        }
        order.sort_by_key(|&i| self.is_place(i));
        // Nelder-Mead moves every key but the place.
        let free: Vec<usize> = (0..self.params.len())
            .filter(|&i| !self.is_place(i))
            .collect();
        // Each round, an equal share of the budget: the sweep from the best point so far,
        // then Nelder-Mead from the swept point.
        let rounds = self.rounds.max(1);
        let mut restarts = 0;
        let mut sweep_evaluations = 0;
        let mut round_starts = Vec::new();
        for round in 0..rounds {
            let until = self.budget * (round + 1) / rounds;
            if t.history.len() >= until {
                continue;
            }
            if round > 0
                && let Some((k, runs)) = &t.best
            {
                let values = t.history[*k].values.clone();
                here = Here {
                    u: self
                        .params
                        .iter()
                        .zip(&values)
                        .map(|(p, v)| p.unit(v))
                        .collect(),
                    f: runs.objective(),
                    values,
                };
            }
            // The first round began with the start.
            round_starts.push(if round == 0 { 0 } else { t.history.len() });
            self.sweep(&mut t, &order, &mut here, until, observe);
            if round == 0 {
                sweep_evaluations = t.history.len();
            }
            restarts += self.nelder_mead(&mut t, &free, &here, until, observe);
        }
        let Tally {
            history,
            best,
            before,
        } = t;
        let before = before.unwrap_or(PointRuns { runs: Vec::new() });
        let (best_index, best_runs) = best.unwrap_or((0, before.clone()));
        let scenario = history
            .get(best_index)
            .map_or_else(|| self.start.clone(), |e| self.scenario_with(&e.values));
        let held_out = (!self.held_out.is_empty()).then(|| {
            let best_values = history
                .get(best_index)
                .map_or_else(|| self.start_values(), |e| e.values.clone());
            let runs = self.run_points_with(&[self.start_values(), best_values], &self.held_out);
            let report = |r: &PointRuns| r.report(self.real, self.unobserved);
            HeldOut {
                before: report(&runs[0]),
                after: report(&runs[1]),
            }
        });
        Found {
            held_out,
            before: before.report(self.real, self.unobserved),
            after: best_runs.report(self.real, self.unobserved),
            before_samples: before.first_samples(),
            after_samples: best_runs.first_samples(),
            history,
            best: best_index,
            scenario,
            restarts,
            sweep_evaluations,
            round_starts,
        }
    }
}

/// Where the search stands: the point's values, its place in the unit box and its objective.
struct Here {
    values: Vec<Value>,
    u: Vec<f64>,
    f: f64,
}

/// The evaluations so far: the history, the best and the start's runs.
struct Tally {
    history: Vec<Evaluation>,
    best: Option<(usize, PointRuns)>,
    before: Option<PointRuns>,
}

impl Tally {
    /// Evaluates `points` (as many as the budget leaves room for, in parallel), records each
    /// in order and returns their objectives.
    fn evaluate(
        &mut self,
        search: &Search<'_>,
        mut points: Vec<Vec<Value>>,
        stage: Stage,
        swept: Option<&'static str>,
        observe: &mut dyn FnMut(&Evaluation),
    ) -> Vec<f64> {
        points.truncate(search.budget.saturating_sub(self.history.len()));
        let runs = search.run_points(&points);
        let mut values = Vec::with_capacity(runs.len());
        for (v, r) in points.into_iter().zip(runs) {
            let objective = r.objective();
            values.push(objective);
            let improves = self
                .best
                .as_ref()
                .is_none_or(|(_, b)| objective < b.objective());
            let e = Evaluation {
                evaluation: self.history.len(),
                stage,
                swept,
                values: v,
                summary: r.summary(),
                objective,
                per_seed: r.per_seed(),
                best_so_far: match &self.best {
                    Some((_, b)) if !improves => b.objective(),
                    _ => objective,
                },
                error: r.error(),
            };
            observe(&e);
            if self.before.is_none() {
                self.before = Some(r.clone());
            }
            if improves {
                self.best = Some((e.evaluation, r));
            }
            self.history.push(e);
        }
        values
    }
}
