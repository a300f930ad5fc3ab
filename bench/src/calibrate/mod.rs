//! Calibration of a scenario to a recording's raw scans (`qftr calibrate`): the free keys of a
//! base scenario are fitted by minimising `qftr realism`'s summary distance (the mean KS
//! distance over the raw-scan statistics of [`crate::realism`]); no annotations are read.
//!
//! - [`facts`]: what the recording shows directly and is set, not fitted: its laser (through
//!   [`crate::realism_sim`]), its blocked sector and error values, whether and how fast the
//!   robot drives.
//! - [`params`]: the calibratable keys, their groups (laser artefacts, odometry, motion, crowd,
//!   structure), ranges and the statistic each moves most.
//! - [`nelder_mead`]: the derivative-free optimiser, stepped by its caller.
//! - [`search`]: the objective (the summary plus any saturated statistic's separation,
//!   averaged over seeds, the seeds' runs in parallel) and the budgeted search (a sweep of each
//!   key, then Nelder-Mead) keeping the best point seen.
//! - [`output`]: the scenario file that `extends` the base, and `calibrate.json`;
//!   [`plot`]: `calibrate.png`.
//!
//! The statistics are unweighted: the objective is `qftr realism`'s summary, so the written
//! scenario can be checked with it and no statistic's weight is chosen by hand, except where
//! a statistic's samples do not overlap the recording's at all. Its KS is then 1 however far
//! off it is, and the objective adds how far ([`crate::realism::separation`], 0 once they
//! overlap), so that the search can move it back.

pub mod facts;
pub mod nelder_mead;
pub mod output;
pub mod params;
pub mod plot;
pub mod search;

pub use facts::{LogFacts, log_facts};
pub use nelder_mead::NelderMead;
pub use output::{CalibrateReport, scenario_toml};
pub use params::{Group, PARAMS, Param, Value};
pub use search::{Evaluation, Found, HeldOut, PointReport, Search, Stage};

/// The keys named by `list` (comma-separated keys or group names; `None`: the default search),
/// those the recording cannot show dropped (returned second, with their group's reason
/// implied). An unknown name is an error naming it and the known ones.
pub fn choose_params(
    list: Option<&str>,
    moving: bool,
) -> Result<(Vec<&'static Param>, Vec<&'static Param>), String> {
    let mut wanted: Vec<&'static Param> = Vec::new();
    match list {
        None => wanted.extend(PARAMS.iter().filter(|p| p.default)),
        Some(list) => {
            for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                let group = Group::ALL.iter().find(|g| g.name() == name);
                let found: Vec<&'static Param> = match group {
                    Some(g) => PARAMS.iter().filter(|p| p.group == *g).collect(),
                    None => params::find(name).into_iter().collect(),
                };
                if found.is_empty() {
                    return Err(format!(
                        "--params: unknown key or group `{name}`; groups: {}; keys: {}",
                        Group::ALL.map(Group::name).join(", "),
                        PARAMS.iter().map(|p| p.key).collect::<Vec<_>>().join(", ")
                    ));
                }
                for p in found {
                    if !wanted.iter().any(|q| q.key == p.key) {
                        wanted.push(p);
                    }
                }
            }
        }
    }
    // Report order.
    wanted.sort_by_key(|p| PARAMS.iter().position(|q| q.key == p.key));
    let (shown, hidden): (Vec<_>, Vec<_>) =
        wanted.into_iter().partition(|p| p.group.shown_by(moving));
    if shown.is_empty() {
        return Err("--params: nothing to fit (the recording cannot show the keys named)".into());
    }
    Ok((shown, hidden))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_by_key_and_group_in_report_order() {
        let (p, hidden) = choose_params(Some("crowd.people, laser"), true).unwrap();
        assert_eq!(p[0].key, "artefacts.reach_scale");
        assert_eq!(p.last().unwrap().key, "crowd.people");
        assert_eq!(p.len(), 12);
        assert!(hidden.is_empty());
        let (p, hidden) = choose_params(Some("odometry,crowd.people"), false).unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!(hidden.len(), 7);
        let e = choose_params(Some("crowd.peple"), true).unwrap_err();
        assert!(
            e.contains("`crowd.peple`") && e.contains("crowd.people"),
            "{e}"
        );
        assert!(choose_params(Some("motion"), false).is_err());
        let (d, _) = choose_params(None, false).unwrap();
        assert!(d.iter().all(|p| p.default && p.group.shown_by(false)));
    }

    #[test]
    fn the_sweep_tries_every_other_choice_zero_and_distinct_points() {
        let motion = params::find("robot.motion").unwrap();
        let u = Search::sweep_candidates(motion, &Value::Choice("straight".into()));
        assert_eq!(u, vec![0.5, 2.5 / 3.0]);
        assert_eq!(motion.value(u[0]), Value::Choice("back-and-forth".into()));
        assert_eq!(motion.value(u[1]), Value::Choice("weave".into()));
        // crowd.standing over 0..10: none first, then 1.25, 3.75, 6.25, 8.75 round to 1, 4,
        // 6, 9; 4 is the current value.
        let standing = params::find("crowd.standing").unwrap();
        let u = Search::sweep_candidates(standing, &Value::Int(4));
        let v: Vec<Value> = u.iter().map(|u| standing.value(*u)).collect();
        assert_eq!(
            v,
            vec![Value::Int(0), Value::Int(1), Value::Int(6), Value::Int(9)]
        );
        // Already none: the middles only.
        assert_eq!(Search::sweep_candidates(standing, &Value::Int(0)).len(), 4);
        // Random error readings over 0..0.02: none, then the four middles.
        let invalid = params::find("artefacts.invalid_prob").unwrap();
        let v: Vec<Value> = Search::sweep_candidates(invalid, &Value::Float(0.002))
            .iter()
            .map(|u| invalid.value(*u))
            .collect();
        assert_eq!(v[0], Value::Float(0.0));
        assert_eq!(v.len(), 5);
        // A log-scaled range never reaches zero: its middles only.
        let reach = params::find("artefacts.reach_scale").unwrap();
        assert_eq!(Search::sweep_candidates(reach, &Value::Float(1.0)).len(), 4);
        // The place: every other one of seeds 1..=8, each read back at its own point.
        let place = params::find("hall.layout_seed").unwrap();
        let u = Search::sweep_candidates(place, &Value::Int(1));
        let v: Vec<Value> = u.iter().map(|u| place.value(*u)).collect();
        assert_eq!(v, (2..=8).map(Value::Int).collect::<Vec<_>>());
        for (u, v) in u.iter().zip(&v) {
            assert_eq!(place.unit(v), *u);
        }
        assert_eq!(place.value(1.0), Value::Int(8));
        // Seeds beyond the places (a run from --seed 100) sweep all eight.
        assert_eq!(Search::sweep_candidates(place, &Value::Int(100)).len(), 8);
    }
}
