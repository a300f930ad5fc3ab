//! Density and group-size sweeps (`qftr sweep`, `qftr merge`): how many people, in how large
//! groups and at which robot speed the detector survives.
//!
//! A sweep is a grid of cells (people x largest group x robot speed) over a base scenario, each
//! run with several seeds. A job (one cell, one seed) simulates the cell's scenario with the
//! seed, learns a knowledge base on all its examples, and tests it on a fresh simulation of the
//! same cell (seed + 1000): the fresh-seed protocol of the contract, so a cell's figures are
//! not flattered by scans shared between training and test. Jobs are independent and seeded,
//! so their order (rayon, shards) never changes a result, and a merge of shards gives the rows
//! of one whole run.
//!
//! Two kinds of figures come out of the test simulation:
//! - **pattern level** (the paper's): every local minimum is a pattern with a label, and the
//!   knowledge base classifies it (true negatives included);
//! - **person level** (what a user of the detector sees): on every sampled scan, detections
//!   merged into people are matched one-to-one within 0.5 m to the walking people within the
//!   lasers' range, occluded ones included (the DROW convention of the real-data scoring,
//!   [`crate::person`], run by [`crate::person_sim`]). Crowding hides legs: pattern-level figures do not see that, recall
//!   at person level does.
//!
//! The breaking point of a series (one group size and speed, people growing) is the fewest
//! people whose mean person-level F1 over seeds falls below the bar.

use crate::cv::{detection_figures, figures};
use crate::person_sim::{PersonLevelError, person_levels};
use crate::protocol::fresh_seed;
use crate::report::{DetectionFigures, Stat};
use qftr_core::learner::ValidGaParams;
use qftr_core::method::MethodName;
use qftr_core::metrics::{detection, table_figures};
use qftr_scenarios::{Scenario, ScenarioError, build_dataset};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a sweep could not run.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A list, shard or bar on the command line is malformed.
    #[error("{flag}: {reason}")]
    Arg {
        /// The flag.
        flag: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A cell's scenario is out of range, or its simulation failed.
    #[error("cell {cell}: {source}")]
    Scenario {
        /// The cell.
        cell: String,
        /// The scenario's error (boxed: it is large).
        #[source]
        source: Box<ScenarioError>,
    },
    /// A cell gave nothing to learn from.
    #[error("cell {cell}, seed {seed}: {reason}")]
    Learn {
        /// The cell.
        cell: String,
        /// The seed.
        seed: u64,
        /// The learner's error.
        reason: String,
    },
    /// Sweeps to merge do not belong together.
    #[error("cannot merge: {0}")]
    Merge(String),
}

impl SweepError {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_input(&self) -> bool {
        match self {
            SweepError::Arg { .. } | SweepError::Learn { .. } | SweepError::Merge(_) => true,
            SweepError::Scenario { source, .. } => source.is_input(),
        }
    }
}

fn arg(flag: &'static str, reason: impl Into<String>) -> SweepError {
    SweepError::Arg {
        flag,
        reason: reason.into(),
    }
}

/// Parses a LIST of the contract: comma-separated values, or an inclusive integer range
/// `a..=b`.
pub fn parse_list_u32(flag: &'static str, s: &str) -> Result<Vec<u32>, SweepError> {
    let s = s.trim();
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| arg(flag, format!("`{}` is not a whole number", v.trim())))
    };
    let out: Vec<u32> = if let Some((a, b)) = s.split_once("..=") {
        let (a, b) = (parse(a)?, parse(b)?);
        if a > b {
            return Err(arg(flag, format!("empty range {a}..={b}")));
        }
        if b - a > 10_000 {
            return Err(arg(flag, format!("range {a}..={b} has too many values")));
        }
        (a..=b).collect()
    } else {
        s.split(',').map(parse).collect::<Result<_, _>>()?
    };
    if out.is_empty() {
        return Err(arg(flag, "no value"));
    }
    Ok(out)
}

/// Parses a LIST of speeds (m/s): comma-separated non-negative numbers.
pub fn parse_list_f64(flag: &'static str, s: &str) -> Result<Vec<f64>, SweepError> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| arg(flag, format!("`{}` is not a speed >= 0", v.trim())))
        })
        .collect()
}

/// The `K/N` of `--shard`: the K-th (from 1) of N disjoint parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, 1..=n.
    pub k: usize,
    /// How many parts.
    pub n: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N` with `1 <= K <= N`.
    pub fn parse(s: &str) -> Result<Self, SweepError> {
        let bad = || {
            arg(
                "--shard",
                format!("expected K/N with 1 <= K <= N, got `{s}`"),
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether job `index` (in grid order) belongs to this part: jobs are dealt round-robin.
    pub fn has(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// One cell of the grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// People in the hall at any time.
    pub people: u32,
    /// Largest group (groups of 1..=this walk together).
    pub group_size: u32,
    /// The robot's speed in its moving phases, m/s.
    pub robot_speed_mps: f64,
}

impl std::fmt::Display for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "people {} group {} speed {} m/s",
            self.people, self.group_size, self.robot_speed_mps
        )
    }
}

/// The jobs of a sweep in grid order (people, then group size, then speed, then seed), with
/// their index; only those of `shard`.
pub fn jobs(
    people: &[u32],
    groups: &[u32],
    speeds: &[f64],
    seeds: &[u64],
    shard: Shard,
) -> Vec<(usize, Cell, u64)> {
    let mut out = Vec::new();
    let mut index = 0;
    for &p in people {
        for &g in groups {
            for &v in speeds {
                for &seed in seeds {
                    if shard.has(index) {
                        let cell = Cell {
                            people: p,
                            group_size: g,
                            robot_speed_mps: v,
                        };
                        out.push((index, cell, seed));
                    }
                    index += 1;
                }
            }
        }
    }
    out
}

/// The base scenario with the cell's crowd and speed: `crowd.people`, `crowd.max_group_size`,
/// and the speed of every phase in which the robot moves (of the last phase if it never does);
/// validated as a scenario file would be.
pub fn variant(base: &Scenario, cell: Cell) -> Result<Scenario, SweepError> {
    let mut s = base.clone();
    s.name = format!(
        "{}-p{}-g{}-v{}",
        base.name, cell.people, cell.group_size, cell.robot_speed_mps
    );
    s.sim.crowd.people = cell.people;
    s.sim.crowd.max_group_size = cell.group_size;
    let moving: Vec<usize> = (0..s.sim.phase.len())
        .filter(|&i| s.sim.phase[i].robot_speed_mps > 0.0)
        .collect();
    let targets = if moving.is_empty() {
        s.sim.phase.len().checked_sub(1).into_iter().collect()
    } else {
        moving
    };
    for i in targets {
        s.sim.phase[i].robot_speed_mps = cell.robot_speed_mps;
    }
    s.validate().map_err(|source| SweepError::Scenario {
        cell: cell.to_string(),
        source: Box::new(source),
    })?;
    Ok(s)
}

/// The figures of one job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// People.
    pub people: u32,
    /// Largest group.
    pub group_size: u32,
    /// Robot speed, m/s.
    pub robot_speed_mps: f64,
    /// Seed of the training simulation and of the GA (the test uses seed + 1000).
    pub seed: u64,
    /// Moving examples and static patterns learned on.
    pub train_moving: usize,
    /// Static patterns learned on.
    pub train_static: usize,
    /// Rules learned.
    pub rules: usize,
    /// Moving examples of the test simulation.
    pub test_moving: usize,
    /// Static patterns of the test simulation.
    pub test_static: usize,
    /// Table I % correct on the test simulation.
    pub test_percent_correct: f64,
    /// Pattern-level detection metrics on the test simulation (true negatives included).
    pub test: DetectionFigures,
    /// Person-level detection metrics on the test simulation (`tn` is 0: there are no
    /// negatives at person level).
    pub person: DetectionFigures,
    /// The tracker (default settings) on the test simulation, CLEAR-MOT against the true
    /// identities ([`crate::tracking`]); absent in sweeps written before it.
    #[serde(default)]
    pub tracking: Option<crate::tracking::TrackingFigures>,
    /// Person-level figures against the visible people only (a leg hit by at least 3 beams):
    /// read its recall beside `person`'s (sweeps written before this field: zeros).
    #[serde(default)]
    pub person_visible: DetectionFigures,
}

impl Row {
    /// The row's cell.
    pub fn cell(&self) -> Cell {
        Cell {
            people: self.people,
            group_size: self.group_size,
            robot_speed_mps: self.robot_speed_mps,
        }
    }

    fn key(&self) -> (u32, u32, u64, u64) {
        (
            self.people,
            self.group_size,
            self.robot_speed_mps.to_bits(),
            self.seed,
        )
    }
}

/// Runs one job: simulate the cell with `seed`, learn on all its examples, test on the cell
/// simulated with [`fresh_seed`] (as `qftr paper`'s fresh scenes).
pub fn run_job(
    base: &Scenario,
    cell: Cell,
    seed: u64,
    params: &ValidGaParams,
) -> Result<Row, SweepError> {
    run_job_with(base, cell, seed, params, MethodName::Qftr)
}

/// [`run_job`] with any detection method.
pub fn run_job_with(
    base: &Scenario,
    cell: Cell,
    seed: u64,
    params: &ValidGaParams,
    method: MethodName,
) -> Result<Row, SweepError> {
    let s = variant(base, cell)?;
    let sim_err = |source| SweepError::Scenario {
        cell: cell.to_string(),
        source: Box::new(source),
    };
    let train = build_dataset(&s, seed, &mut |_, _| {}).map_err(sim_err)?;
    let all: Vec<_> = train.dataset.patterns.iter().collect();
    let kb = qftr_core::method::fit_by_phase(method.method(), &all, params, seed, &mut |_| {})
        .map_err(|e| SweepError::Learn {
            cell: cell.to_string(),
            seed,
            reason: e.to_string(),
        })?;
    let test = build_dataset(&s, fresh_seed(seed), &mut |_, _| {}).map_err(sim_err)?;
    let test_refs: Vec<_> = test.dataset.patterns.iter().collect();
    let f = figures(&table_figures(&kb, &test_refs));
    let person = person_levels(&s, fresh_seed(seed), &kb).map_err(|e| match e {
        PersonLevelError::Scenario(source) => sim_err(source),
        PersonLevelError::Perception(reason) => SweepError::Learn {
            cell: cell.to_string(),
            seed,
            reason,
        },
    })?;
    let tracking = crate::tracking::track_simulation(
        &s,
        fresh_seed(seed),
        &kb,
        &qftr_core::track::TrackerParams::default(),
    )
    .map(|t| crate::tracking::TrackingFigures::from(&t))
    .map_err(|e| match e {
        PersonLevelError::Scenario(source) => sim_err(source),
        PersonLevelError::Perception(reason) => SweepError::Learn {
            cell: cell.to_string(),
            seed,
            reason,
        },
    })?;
    Ok(Row {
        tracking: Some(tracking),
        people: cell.people,
        group_size: cell.group_size,
        robot_speed_mps: cell.robot_speed_mps,
        seed,
        train_moving: train.dataset.moving(),
        train_static: train.dataset.static_count(),
        rules: kb.rules.len(),
        test_moving: test.dataset.moving(),
        test_static: test.dataset.static_count(),
        test_percent_correct: f.percent_correct,
        test: detection_figures(&detection(&kb, &test_refs)),
        person: person.all,
        person_visible: person.visible,
    })
}

/// One cell over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// People.
    pub people: u32,
    /// Largest group.
    pub group_size: u32,
    /// Robot speed, m/s.
    pub robot_speed_mps: f64,
    /// Seeds run.
    pub seeds: usize,
    /// Test F1 over seeds.
    pub f1: Stat,
    /// Test precision over seeds.
    pub precision: Stat,
    /// Test recall over seeds.
    pub recall: Stat,
    /// Test % correct (Table I) over seeds.
    pub percent_correct: Stat,
    /// Rules over seeds.
    pub rules: Stat,
    /// Person-level F1 over seeds.
    pub person_f1: Stat,
    /// Person-level recall over seeds.
    pub person_recall: Stat,
    /// Person-level precision over seeds.
    pub person_precision: Stat,
    /// Tracker MOTA over the seeds that have it (none: absent).
    #[serde(default)]
    pub mota: Option<Stat>,
    /// Tracker recall (people matched to a track) over the seeds that have it.
    #[serde(default)]
    pub track_recall: Option<Stat>,
    /// Person-level recall over the visible people, over seeds.
    #[serde(default)]
    pub person_visible_recall: Stat,
}

/// Where a series (one group size and speed, people growing) breaks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BreakingPoint {
    /// Largest group of the series.
    pub group_size: u32,
    /// Robot speed of the series, m/s.
    pub robot_speed_mps: f64,
    /// The fewest people whose mean person-level F1 is below the bar; None if no cell is.
    pub people: Option<u32>,
    /// The most people of the series whose mean F1 met the bar below the breaking point.
    pub last_ok: Option<u32>,
    /// The fewest people whose mean person-level recall over all people in range is below
    /// the bar; None if no cell is.
    #[serde(default)]
    pub recall_all: Option<u32>,
    /// The fewest people whose mean person-level recall over the visible people is below the
    /// bar; None if no cell is. Between the two lies what occlusion takes.
    #[serde(default)]
    pub recall_visible: Option<u32>,
}

/// A sweep's results: `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepReport {
    /// qftr's version.
    pub version: String,
    /// The base scenario's name.
    pub scenario: String,
    /// The GA's settings, as the learner serialises them.
    pub ga: serde_json::Value,
    /// The bar of the breaking point: mean person-level F1 below it breaks.
    pub min_f1: f64,
    /// The part of the sweep these rows are (1/1 for a whole or merged sweep).
    pub shard: Shard,
    /// Every job, in grid order.
    pub rows: Vec<Row>,
    /// Every cell over its seeds, in grid order.
    pub summary: Vec<Summary>,
    /// Every series' breaking point.
    pub breaking_points: Vec<BreakingPoint>,
    /// Every series' breaking point on the tracker's mean MOTA (bar [`MIN_MOTA`]).
    #[serde(default)]
    pub mota_breaking_points: Vec<BreakingPoint>,
    /// The detection method (sweeps written before this field: `qftr`).
    #[serde(default)]
    pub method: MethodName,
}

/// The bar of the tracking breaking point: mean MOTA below it breaks (issue 13's target on
/// the real benchmark).
pub const MIN_MOTA: f64 = 0.3;

/// The breaking point of every series on the tracker's mean MOTA: the fewest people whose
/// mean MOTA is below `min_mota` (a cell without tracking figures breaks nothing).
pub fn mota_breaking_points(summary: &[Summary], min_mota: f64) -> Vec<BreakingPoint> {
    series(summary)
        .into_iter()
        .map(|(g, v, cells)| {
            let broken = cells
                .iter()
                .position(|s| s.mota.is_some_and(|m| m.mean < min_mota));
            BreakingPoint {
                group_size: g,
                robot_speed_mps: v,
                people: broken.map(|k| cells[k].people),
                last_ok: last_ok(&cells, broken),
                recall_all: None,
                recall_visible: None,
            }
        })
        .collect()
}

impl SweepReport {
    /// The report of `rows` (sorted into grid order), with summaries and breaking points.
    pub fn new(
        scenario: &str,
        ga: serde_json::Value,
        min_f1: f64,
        shard: Shard,
        mut rows: Vec<Row>,
    ) -> Self {
        rows.sort_by_key(Row::key);
        let summary = summarise(&rows);
        let breaking_points = breaking_points(&summary, min_f1);
        let mota_breaking_points = mota_breaking_points(&summary, MIN_MOTA);
        Self {
            mota_breaking_points,
            version: env!("CARGO_PKG_VERSION").to_owned(),
            scenario: scenario.to_owned(),
            ga,
            min_f1,
            shard,
            rows,
            summary,
            breaking_points,
            method: MethodName::Qftr,
        }
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a sweep report always serialises")
    }

    /// `sweep.csv`: one line per job, a header first.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "people,group_size,robot_speed_mps,seed,train_moving,train_static,rules,test_moving,\
             test_static,test_percent_correct,tp,fp,fn,tn,precision,recall,f1,person_tp,\
             person_fp,person_fn,person_precision,person_recall,person_f1,mota,track_recall\n",
        );
        for r in &self.rows {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{:.4},{},{},{},{},{:.4},{:.4},{:.4},{},{},{},{:.4},{:.4},{:.4},{},{}\n",
                r.people,
                r.group_size,
                r.robot_speed_mps,
                r.seed,
                r.train_moving,
                r.train_static,
                r.rules,
                r.test_moving,
                r.test_static,
                r.test_percent_correct,
                r.test.tp,
                r.test.fp,
                r.test.fn_,
                r.test.tn,
                r.test.precision,
                r.test.recall,
                r.test.f1,
                r.person.tp,
                r.person.fp,
                r.person.fn_,
                r.person.precision,
                r.person.recall,
                r.person.f1,
                opt4(r.tracking.as_ref().and_then(|t| t.mota)),
                opt4(r.tracking.as_ref().and_then(|t| t.track_recall))
            ));
        }
        s
    }

    /// Merges the rows of several parts of one sweep (same scenario, GA and bar): a job found
    /// in several parts must have the same figures in each.
    pub fn merge(parts: Vec<SweepReport>) -> Result<SweepReport, SweepError> {
        let first = parts
            .first()
            .ok_or_else(|| SweepError::Merge("no sweep given".into()))?;
        let (scenario, ga, min_f1) = (first.scenario.clone(), first.ga.clone(), first.min_f1);
        let mut rows: Vec<Row> = Vec::new();
        for p in &parts {
            if p.scenario != scenario
                || p.ga != ga
                || p.min_f1 != min_f1
                || p.method != first.method
            {
                return Err(SweepError::Merge(format!(
                    "sweeps of `{}` and `{}` differ in scenario, GA settings, method or --min-f1",
                    scenario, p.scenario
                )));
            }
            for r in &p.rows {
                match rows.iter().find(|q| q.key() == r.key()) {
                    Some(q) if q != r => {
                        return Err(SweepError::Merge(format!(
                            "{} seed {} has different figures in two sweeps",
                            r.cell(),
                            r.seed
                        )));
                    }
                    Some(_) => {}
                    None => rows.push(r.clone()),
                }
            }
        }
        let mut merged = SweepReport::new(&scenario, ga, min_f1, Shard::ALL, rows);
        merged.method = first.method;
        Ok(merged)
    }
}

/// A figure with 4 decimals, or an empty CSV field.
fn opt4(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:.4}"))
}

/// Mean and sd of the values some rows have (None when no row has one).
fn stat_of_some(values: impl Iterator<Item = Option<f64>>) -> Option<Stat> {
    let v: Vec<f64> = values.flatten().collect();
    (!v.is_empty()).then(|| Stat::of(&v))
}

/// Each cell over its seeds, in grid order (`rows` sorted).
pub fn summarise(rows: &[Row]) -> Vec<Summary> {
    let mut out: Vec<Summary> = Vec::new();
    let mut i = 0;
    while i < rows.len() {
        let cell = rows[i].cell();
        let j = i + rows[i..].iter().take_while(|r| r.cell() == cell).count();
        let of = |f: fn(&Row) -> f64| Stat::of(&rows[i..j].iter().map(f).collect::<Vec<_>>());
        out.push(Summary {
            people: cell.people,
            group_size: cell.group_size,
            robot_speed_mps: cell.robot_speed_mps,
            seeds: j - i,
            f1: of(|r| r.test.f1),
            precision: of(|r| r.test.precision),
            recall: of(|r| r.test.recall),
            percent_correct: of(|r| r.test_percent_correct),
            rules: of(|r| r.rules as f64),
            person_f1: of(|r| r.person.f1),
            person_recall: of(|r| r.person.recall),
            person_precision: of(|r| r.person.precision),
            mota: stat_of_some(
                rows[i..j]
                    .iter()
                    .map(|r| r.tracking.as_ref().and_then(|t| t.mota)),
            ),
            track_recall: stat_of_some(
                rows[i..j]
                    .iter()
                    .map(|r| r.tracking.as_ref().and_then(|t| t.track_recall)),
            ),
            person_visible_recall: of(|r| r.person_visible.recall),
        });
        i = j;
    }
    out
}

/// The breaking point of every series (group size, speed), people in increasing order.
pub fn breaking_points(summary: &[Summary], min_f1: f64) -> Vec<BreakingPoint> {
    series(summary)
        .into_iter()
        .map(|(g, v, cells)| {
            let broken = cells.iter().position(|s| s.person_f1.mean < min_f1);
            let below =
                |f: fn(&Summary) -> f64| cells.iter().find(|s| f(s) < min_f1).map(|s| s.people);
            BreakingPoint {
                group_size: g,
                robot_speed_mps: v,
                people: broken.map(|k| cells[k].people),
                last_ok: last_ok(&cells, broken),
                recall_all: below(|s| s.person_recall.mean),
                recall_visible: below(|s| s.person_visible_recall.mean),
            }
        })
        .collect()
}

/// The series of a sweep (largest group, robot speed) with their cells by number of people.
fn series(summary: &[Summary]) -> Vec<(u32, f64, Vec<&Summary>)> {
    let mut keys: Vec<(u32, u64)> = summary
        .iter()
        .map(|s| (s.group_size, s.robot_speed_mps.to_bits()))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys.into_iter()
        .map(|(g, v)| {
            let mut cells: Vec<&Summary> = summary
                .iter()
                .filter(|s| s.group_size == g && s.robot_speed_mps.to_bits() == v)
                .collect();
            cells.sort_by_key(|s| s.people);
            (g, f64::from_bits(v), cells)
        })
        .collect()
}

/// The most people of a series that met the bar below its breaking cell `broken`.
fn last_ok(cells: &[&Summary], broken: Option<usize>) -> Option<u32> {
    match broken {
        Some(0) => None,
        Some(k) => Some(cells[k - 1].people),
        None => cells.last().map(|s| s.people),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(people: u32, group: u32, seed: u64, f1: f64) -> Row {
        Row {
            people,
            group_size: group,
            robot_speed_mps: 0.21,
            seed,
            train_moving: 10,
            train_static: 5,
            rules: 2,
            test_moving: 10,
            test_static: 5,
            test_percent_correct: 100.0 * f1,
            test: DetectionFigures {
                f1,
                ..Default::default()
            },
            person: DetectionFigures {
                f1,
                ..Default::default()
            },
            tracking: None,
            person_visible: DetectionFigures::default(),
        }
    }

    /// MOTA 0.5, 0.35 and 0.2 at 2, 4 and 8 people: the tracking series breaks at 8 (bar
    /// 0.3), 4 held; rows without tracking figures leave the summary's MOTA absent.
    #[test]
    fn tracking_breaking_point_on_mean_mota() {
        let with = |people, mota: f64| {
            let mut r = row(people, 1, 1, 0.9);
            r.tracking = Some(crate::tracking::TrackingFigures {
                mota: Some(mota),
                motp_m: Some(0.1),
                track_recall: Some(0.5),
                id_switches: 0,
                fp: 0,
                misses: 1,
                objects: 2,
            });
            r
        };
        let rows = vec![
            with(2, 0.5),
            with(4, 0.35),
            with(8, 0.2),
            row(16, 1, 1, 0.9),
        ];
        let summary = summarise(&rows);
        assert_eq!(summary[0].mota.map(|m| m.mean), Some(0.5));
        assert_eq!(summary[3].mota, None);
        let b = mota_breaking_points(&summary, MIN_MOTA);
        assert_eq!((b[0].people, b[0].last_ok), (Some(8), Some(4)));
    }

    #[test]
    fn lists_parse_values_and_ranges_and_name_the_flag() {
        assert_eq!(parse_list_u32("--people", "2,4, 8").unwrap(), vec![2, 4, 8]);
        assert_eq!(
            parse_list_u32("--people", "3..=6").unwrap(),
            vec![3, 4, 5, 6]
        );
        for bad in ["", "a", "4..=2", "1,,2", "-1", "0..=99999"] {
            let e = parse_list_u32("--people", bad).unwrap_err().to_string();
            assert!(e.starts_with("--people:"), "{bad}: {e}");
        }
        assert_eq!(
            parse_list_f64("--robot-speed", "0, 0.21,1").unwrap(),
            vec![0.0, 0.21, 1.0]
        );
        assert!(parse_list_f64("--robot-speed", "-1").is_err());
        assert!(parse_list_f64("--robot-speed", "nan").is_err());
    }

    #[test]
    fn shards_deal_every_job_to_exactly_one_part() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
        for bad in ["0/3", "4/3", "1", "a/b", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let all = jobs(&[1, 2, 3], &[1, 2], &[0.21], &[1, 2], Shard::ALL);
        assert_eq!(all.len(), 12);
        let mut dealt: Vec<usize> = (1..=5)
            .flat_map(|k| jobs(&[1, 2, 3], &[1, 2], &[0.21], &[1, 2], Shard { k, n: 5 }))
            .map(|(i, _, _)| i)
            .collect();
        dealt.sort_unstable();
        assert_eq!(dealt, (0..12).collect::<Vec<_>>());
    }

    #[test]
    fn summaries_and_breaking_points_by_hand() {
        // Series group 1: F1 0.99 (2 people), 0.95 / 0.85 -> mean 0.90 (4), 0.5 (8).
        let rows = vec![
            row(8, 1, 1, 0.5),
            row(2, 1, 1, 0.99),
            row(4, 1, 2, 0.85),
            row(4, 1, 1, 0.95),
            row(2, 2, 1, 0.97),
        ];
        let r = SweepReport::new("x", serde_json::Value::Null, 0.92, Shard::ALL, rows);
        let cells: Vec<(u32, u32, u64)> = r
            .rows
            .iter()
            .map(|r| (r.people, r.group_size, r.seed))
            .collect();
        assert_eq!(
            cells,
            vec![(2, 1, 1), (2, 2, 1), (4, 1, 1), (4, 1, 2), (8, 1, 1)]
        );
        let four = r.summary.iter().find(|s| s.people == 4).unwrap();
        assert_eq!(four.seeds, 2);
        assert!((four.f1.mean - 0.90).abs() < 1e-12);
        assert!((four.f1.sd - 0.0707107).abs() < 1e-6);
        let g1 = r
            .breaking_points
            .iter()
            .find(|b| b.group_size == 1)
            .unwrap();
        assert_eq!((g1.people, g1.last_ok), (Some(4), Some(2)));
        let g2 = r
            .breaking_points
            .iter()
            .find(|b| b.group_size == 2)
            .unwrap();
        assert_eq!((g2.people, g2.last_ok), (None, Some(2)));
        let csv = r.to_csv();
        assert_eq!(csv.lines().count(), 6);
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("2,1,0.21,1,10,5,2,10,5,99.0000,")
        );
    }

    #[test]
    fn merging_parts_gives_the_whole_and_refuses_conflicts() {
        let whole = SweepReport::new(
            "x",
            serde_json::Value::Null,
            0.9,
            Shard::ALL,
            vec![row(2, 1, 1, 0.99), row(4, 1, 1, 0.8), row(4, 1, 2, 0.7)],
        );
        let a = SweepReport::new(
            "x",
            serde_json::Value::Null,
            0.9,
            Shard { k: 1, n: 2 },
            vec![row(4, 1, 2, 0.7), row(2, 1, 1, 0.99)],
        );
        let b = SweepReport::new(
            "x",
            serde_json::Value::Null,
            0.9,
            Shard { k: 2, n: 2 },
            vec![row(4, 1, 1, 0.8), row(2, 1, 1, 0.99)],
        );
        let merged = SweepReport::merge(vec![a.clone(), b]).unwrap();
        assert_eq!(merged, whole);
        let clash = SweepReport::new(
            "x",
            serde_json::Value::Null,
            0.9,
            Shard::ALL,
            vec![row(2, 1, 1, 0.5)],
        );
        assert!(SweepReport::merge(vec![a.clone(), clash]).is_err());
        let other = SweepReport::new("y", serde_json::Value::Null, 0.9, Shard::ALL, vec![]);
        assert!(SweepReport::merge(vec![a, other]).is_err());
        assert!(SweepReport::merge(vec![]).is_err());
    }
}
