//! People and the robot pass each other (issue 16): in `paper-hall` seeds 1 and 2 a person who
//! walked towards the robot stopped 0.68 m ahead of it at 46 s and stayed to the end, while the
//! robot waited for them, so the paper's "moving" phase never moved. In every built-in scenario
//! and seeds 1-10 the robot must now cover at least 90 % of the distance its phases ask for, and
//! nobody labelled walking may stand still for more than 3 s. People who stop on purpose
//! (issue 11: a group talking in a ring, a walker pausing) say so in their ground truth
//! (`stop`) and are left out while stopped; `scenarios/files/busy-hall.toml`, whose people do
//! both, is held to the same bars.

use qftr_scenarios::builtins;
use qftr_sim::{RobotMotion, Simulation};
use std::collections::HashMap;
use std::path::Path;

/// Below this body speed a walker counts as still (the label's moving threshold).
const STILL_MPS: f64 = 0.1;
/// The longest a walker may stay still, seconds.
const MAX_STILL_S: f64 = 3.0;

/// What one run shows: the distance the robot covered and asked for, and the longest time any
/// walker stayed still (with who and when).
struct Motion {
    covered_m: f64,
    planned_m: f64,
    longest_still: (f64, u32, f64),
}

fn run(sim_cfg: &qftr_sim::SimConfig, seed: u64) -> Motion {
    let mut sim = Simulation::new(sim_cfg, seed).expect("scenario builds");
    let planned_m = sim_cfg
        .phase
        .iter()
        .filter(|p| p.motion == RobotMotion::Straight)
        .map(|p| p.robot_speed_mps * p.duration_s)
        .sum();
    let mut covered_m = 0.0;
    let mut last = sim.true_pose();
    let mut still_since: HashMap<u32, f64> = HashMap::new();
    let mut longest_still = (0.0, 0, 0.0);
    while let Some(f) = sim.next_frame() {
        covered_m += (f.true_pose.x - last.x).hypot(f.true_pose.y - last.y);
        last = f.true_pose;
        for p in f.people.iter().filter(|p| !p.standing) {
            if p.stop.is_some() {
                still_since.remove(&p.id);
                continue;
            }
            let speed = p.velocity[0].hypot(p.velocity[1]);
            if speed < STILL_MPS {
                let since = *still_since.entry(p.id).or_insert(f.time);
                if f.time - since > longest_still.0 {
                    longest_still = (f.time - since, p.id, f.time);
                }
            } else {
                still_since.remove(&p.id);
            }
        }
    }
    Motion {
        covered_m,
        planned_m,
        longest_still,
    }
}

#[test]
fn robot_drives_and_walkers_walk_in_every_builtin() {
    let mut failures = Vec::new();
    let busy = qftr_scenarios::resolve(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/files/busy-hall.toml")
            .to_string_lossy(),
    )
    .expect("busy-hall.toml loads");
    // Built-in buildings follow routes: tests/buildings.rs checks them.
    for s in builtins()
        .into_iter()
        .filter(|s| s.sim.building.kind == qftr_sim::BuildingKind::None)
        .chain([busy])
    {
        for seed in 1..=10 {
            let m = run(&s.sim, seed);
            if m.covered_m < 0.9 * m.planned_m {
                failures.push(format!(
                    "{} seed {seed}: the robot covered {:.2} m of {:.2} m",
                    s.name, m.covered_m, m.planned_m
                ));
            }
            let (still, id, at) = m.longest_still;
            if still > MAX_STILL_S {
                failures.push(format!(
                    "{} seed {seed}: walker {id} stood still for {still:.1} s (until {at:.1} s)",
                    s.name
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
