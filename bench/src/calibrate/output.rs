//! What `qftr calibrate` writes: the scenario file that `extends` the base with the fitted
//! keys (each with a comment giving its value and its statistic's KS), and `calibrate.json`.

use serde::Serialize;

use qftr_scenarios::Scenario;

use super::facts::LogFacts;
use super::params::{Group, PARAMS, Param, Value};
use super::search::{Evaluation, Found, HeldOut, PointReport};

/// One fitted key in the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedRow {
    /// The key.
    pub key: String,
    /// Its group.
    pub group: Group,
    /// The range searched.
    pub range: [f64; 2],
    /// The value before fitting (the base's, or the recording's for `robot.speed_mps`).
    pub before: Value,
    /// The fitted value.
    pub fitted: Value,
    /// The statistic it moves most.
    pub stat: String,
    /// That statistic's KS before and after (means over the seeds).
    pub ks: [f64; 2],
}

/// One key left at the base's value, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KeptRow {
    /// The key.
    pub key: String,
    /// Its group.
    pub group: Group,
    /// Its value (the base's).
    pub value: Value,
    /// Why it was not fitted.
    pub why: String,
}

/// `calibrate.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrateReport {
    /// The recording, as given.
    pub log: String,
    /// The base scenario, as given.
    pub base: String,
    /// The scenario written.
    pub out: String,
    /// `--seed`.
    pub seed: u64,
    /// The simulation seeds each evaluation averages over.
    pub seeds: Vec<u64>,
    /// `--budget`.
    pub budget: usize,
    /// Evaluations made.
    pub evaluations: usize,
    /// Nelder-Mead's restarts.
    pub restarts: usize,
    /// Evaluations of the start and the first round's sweep.
    pub sweep_evaluations: usize,
    /// The evaluation each round began at (`--rounds`; one round: `[0]`; none when the start
    /// alone spends the budget).
    pub round_starts: Vec<usize>,
    /// The best evaluation's index.
    pub best_evaluation: usize,
    /// What the recording shows, set rather than fitted.
    pub facts: LogFacts,
    /// The phases in words.
    pub phases: String,
    /// Whether the physical laser model was switched on (the base had none and laser keys are
    /// fitted).
    pub physical_model_set: bool,
    /// The fitted keys.
    pub fitted: Vec<FittedRow>,
    /// The keys left at the base's values.
    pub kept: Vec<KeptRow>,
    /// The start's comparison.
    pub before: PointReport,
    /// The best's comparison.
    pub after: PointReport,
    /// The seeds the search never saw.
    pub held_out_seeds: Vec<u64>,
    /// The start's and the best's comparisons on them (`before`, `after`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_out: Option<HeldOut>,
    /// Every evaluation.
    pub history: Vec<Evaluation>,
}

/// Seeds as the reports list them: `1, 2`.
pub fn seed_list(seeds: &[u64]) -> String {
    seeds
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The report's fitted rows.
pub fn fitted_rows(params: &[&'static Param], start: &Scenario, found: &Found) -> Vec<FittedRow> {
    params
        .iter()
        .map(|p| FittedRow {
            key: p.key.to_string(),
            group: p.group,
            range: [p.lo, p.hi],
            before: p.get(start),
            fitted: p.get(&found.scenario),
            stat: p.stat.to_string(),
            ks: [found.before.ks(p.stat), found.after.ks(p.stat)],
        })
        .collect()
}

/// The keys not fitted, with why: the log does not show them, or they were not asked for.
pub fn kept_rows(
    params: &[&'static Param],
    start: &Scenario,
    facts: &LogFacts,
    asked: bool,
) -> Vec<KeptRow> {
    PARAMS
        .iter()
        .filter(|p| !params.iter().any(|q| q.key == p.key))
        .map(|p| KeptRow {
            key: p.key.to_string(),
            group: p.group,
            value: p.get(start),
            why: if !p.group.shown_by(facts.moving) {
                format!(
                    "the recording's robot does not move: its {} cannot be seen",
                    if p.group == Group::Odometry {
                        "odometry errors"
                    } else {
                        "motion"
                    }
                )
            } else if asked {
                "not in --params".to_string()
            } else {
                "not in the default search (name it in --params to fit it)".to_string()
            },
        })
        .collect()
}

#[derive(Serialize)]
struct Rig<'a> {
    rig: &'a [qftr_sim::config::RigLaserConfig],
}

#[derive(Serialize)]
struct Phases<'a> {
    phase: &'a [qftr_sim::config::PhaseConfig],
}

/// The scenario file: `extends` the base (`extends` as the file must say it), the recording's
/// rig and phases, then each fitted key of a table with a comment giving its value and its
/// statistic's KS. `model_line`: whether to write `[artefacts] model = "physical"`.
pub fn scenario_toml(
    extends: &str,
    fitted: &Scenario,
    report: &CalibrateReport,
) -> Result<String, toml::ser::Error> {
    let q = |s: &str| toml::Value::String(s.to_string()).to_string();
    let mut t = String::new();
    t.push_str(&format!(
        "# Calibrated by `qftr calibrate` against the raw scans of {} (no annotations read):\n\
         # {} evaluations of {} seed(s) ({}), {}a sweep ({}) then Nelder-Mead over {} keys; summary\n\
         # distance of `qftr realism` {:.3} -> {:.3} (mean over the seeds; seed {}: {:.3}).\n",
        report.log,
        report.evaluations,
        report.seeds.len(),
        seed_list(&report.seeds),
        if report.round_starts.len() > 1 {
            format!("in {} rounds of ", report.round_starts.len())
        } else {
            String::new()
        },
        report.sweep_evaluations,
        report.fitted.len(),
        report.before.summary,
        report.after.summary,
        report.seeds.first().copied().unwrap_or(report.seed),
        report.after.per_seed.first().copied().unwrap_or(1.0),
    ));
    if let Some(h) = &report.held_out {
        t.push_str(&format!(
            "# On seeds the search never saw ({}): {:.3} -> {:.3}.\n",
            seed_list(&report.held_out_seeds),
            h.before.summary,
            h.after.summary
        ));
    }
    t.push_str(&format!("extends = {}\n", q(extends)));
    t.push_str(&format!("name = {}\n", q(&fitted.name)));
    t.push_str(&format!("description = {}\n", q(&fitted.description)));
    t.push_str(&format!("seed = {}\n\n", fitted.seed));
    let stat_comment = |key: &str| -> Option<String> {
        let r = report.fitted.iter().find(|r| r.key == key)?;
        Some(format!(
            "# fitted: {} = {}, {} KS {:.3} (before: {}, KS {:.3})\n",
            r.key, r.fitted, r.stat, r.ks[1], r.before, r.ks[0]
        ))
    };
    t.push_str(
        "# From the recording: its laser's mount, field of view, resolution, range and rate, the\n\
         # sector the robot's body blocks and whether a missing echo reads as an error value.\n",
    );
    if let Some(c) = stat_comment("rig[].range_noise_sd_m") {
        t.push_str(&c);
    }
    t.push_str(&toml::to_string(&Rig {
        rig: &fitted.sim.rig,
    })?);
    t.push_str(&format!("\n# From the recording: {}.\n", report.phases));
    for key in ["robot.motion", "robot.speed_mps"] {
        if let Some(c) = stat_comment(key) {
            t.push_str(&c);
        }
    }
    t.push_str(&toml::to_string(&Phases {
        phase: &fitted.sim.phase,
    })?);
    for section in ["artefacts", "odometry", "crowd", "hall"] {
        let rows: Vec<&FittedRow> = report
            .fitted
            .iter()
            .filter(|r| r.key.split_once('.').is_some_and(|(s, _)| s == section))
            .collect();
        let model = section == "artefacts" && report.physical_model_set;
        if rows.is_empty() && !model {
            continue;
        }
        t.push_str(&format!("\n[{section}]\n"));
        if model {
            t.push_str("# The physical laser model: the base has none, and its keys are fitted.\n");
            t.push_str("model = \"physical\"\n");
        }
        for r in rows {
            if let Some(c) = stat_comment(&r.key) {
                t.push_str(&c);
            }
            let (_, k) = r.key.split_once('.').unwrap_or(("", &r.key));
            t.push_str(&format!("{k} = {}\n", r.fitted.toml()));
            if r.key == "hall.width_m" {
                t.push_str("# The end walls' openings, at most as wide as the hall.\n");
                t.push_str(&format!("opening_m = {:?}\n", fitted.sim.hall.opening_m));
            }
        }
    }
    Ok(t)
}
