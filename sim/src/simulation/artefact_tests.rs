//! The physical laser model inside the simulation: the other random streams are untouched,
//! runs are deterministic, blocked sectors read invalid, surfaces stop returning at range.

use super::*;
use crate::artefacts::ArtefactModel;
use crate::config::{PhaseConfig, RobotMotion};

fn cfg(model: ArtefactModel) -> SimConfig {
    let mut cfg = SimConfig {
        phase: vec![
            PhaseConfig {
                duration_s: 1.0,
                robot_speed_mps: 0.0,
                motion: RobotMotion::Straight,
            },
            PhaseConfig {
                duration_s: 2.0,
                robot_speed_mps: 0.5,
                motion: RobotMotion::Straight,
            },
        ],
        ..SimConfig::default()
    };
    cfg.artefacts.model = model;
    cfg.artefacts.unsynchronised = false;
    cfg
}

fn frames(cfg: &SimConfig, seed: u64) -> Vec<Frame> {
    let mut sim = Simulation::new(cfg, seed).unwrap();
    std::iter::from_fn(|| sim.next_frame()).collect()
}

#[test]
fn artefacts_leave_the_world_and_its_streams_alone() {
    let clean = frames(&cfg(ArtefactModel::None), 5);
    let art = frames(&cfg(ArtefactModel::Physical), 5);
    assert_eq!(clean.len(), art.len());
    for (a, b) in clean.iter().zip(&art) {
        // The crowd, the robot and the odometry draw what they drew without artefacts.
        assert_eq!(a.true_pose, b.true_pose);
        assert_eq!(a.odom, b.odom);
        assert_eq!(a.people, b.people);
    }
    // ... but the scans differ, and the same seed gives the same scans.
    assert_ne!(clean.last().unwrap().scans, art.last().unwrap().scans);
    assert_eq!(art, frames(&cfg(ArtefactModel::Physical), 5));
}

#[test]
fn blocked_sectors_read_invalid_and_far_dark_surfaces_do_not_return() {
    let mut c = cfg(ArtefactModel::Physical);
    c.rig[0].blocked_from_deg = Some(-90.0);
    c.rig[0].blocked_to_deg = Some(-80.0);
    c.artefacts.invalid_prob = 0.0;
    // Half the reach of every material: a matte wall returns half the time at 15 m.
    c.artefacts.reach_scale = 0.5;
    let fr = frames(&c, 3);
    let front: Vec<&LaserScan> = fr
        .iter()
        .flat_map(|f| f.scans.iter().filter(|s| s.laser == 0))
        .collect();
    let spec = &Simulation::new(&c, 3).unwrap().lasers()[0].clone();
    let mut blocked = 0;
    for s in &front {
        for (i, r) in s.ranges.iter().enumerate() {
            let a = spec.angle_min() + i as f64 * spec.increment;
            let inside = (-90f64.to_radians()..=-80f64.to_radians()).contains(&a);
            if inside {
                assert_eq!(*r, 0.0, "beam {i} in the blocked sector");
                blocked += 1;
            } else {
                assert!(*r > 0.0, "beam {i} outside the blocked sector reads {r}");
            }
        }
    }
    assert!(blocked > 0);
    // With a tenth of the reach, most beams of an 8 m laser get no return; with the clean
    // laser almost none do inside a 20 m x 10 m hall seen from its middle.
    let mut far = cfg(ArtefactModel::Physical);
    far.artefacts.reach_scale = 0.1;
    let share = |fr: &[Frame]| {
        let (mut n, mut nr) = (0usize, 0usize);
        for f in fr {
            for s in &f.scans {
                n += s.ranges.len();
                nr += s.ranges.iter().filter(|r| **r >= s.range_max).count();
            }
        }
        nr as f64 / n as f64
    };
    let clean = share(&frames(&cfg(ArtefactModel::None), 3));
    let dark = share(&frames(&far, 3));
    assert!(
        dark > clean + 0.3,
        "no-return share {dark} against clean {clean}"
    );
}
