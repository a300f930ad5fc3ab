//! The simulator's must-show checks: lasers against known geometry, layers, the robot's own
//! body, odometry, bodies never passing through walls or each other, the analytic caster
//! against rapier's, and determinism.

use super::*;
use crate::config::{PhaseConfig, RigLaserConfig, RobotMotion};
use crate::crowd::NewPerson;
use crate::scene::{Part, StaticKind, StaticObject};
use crate::world::{BODY_RADIUS, ROBOT_HALF};

/// A still robot in an empty hall for `duration` seconds.
fn empty_cfg(duration: f64) -> SimConfig {
    let mut cfg = SimConfig::default();
    cfg.crowd.people = 0;
    cfg.crowd.standing = 0;
    cfg.hall.clutter_per_100m2 = 0.0;
    cfg.phase = vec![PhaseConfig {
        duration_s: duration,
        robot_speed_mps: 0.0,
        motion: RobotMotion::Straight,
    }];
    cfg
}

fn moving_cfg(drift: bool) -> SimConfig {
    let mut cfg = empty_cfg(1.0);
    cfg.hall.length_m = 12.0;
    cfg.phase = vec![
        PhaseConfig {
            duration_s: 2.0,
            robot_speed_mps: 0.0,
            motion: RobotMotion::Straight,
        },
        PhaseConfig {
            duration_s: 6.0,
            robot_speed_mps: 0.5,
            motion: RobotMotion::Straight,
        },
        PhaseConfig {
            duration_s: 30.0,
            robot_speed_mps: 0.6,
            motion: RobotMotion::BackAndForth,
        },
    ];
    cfg.odometry.drift = drift;
    cfg
}

fn short(mut cfg: SimConfig, seconds: f64) -> SimConfig {
    cfg.phase = vec![
        PhaseConfig {
            duration_s: seconds / 2.0,
            robot_speed_mps: 0.0,
            motion: RobotMotion::Straight,
        },
        PhaseConfig {
            duration_s: seconds / 2.0,
            robot_speed_mps: 0.21,
            motion: RobotMotion::Straight,
        },
    ];
    cfg
}

#[test]
fn laser_facing_a_wall_reads_its_distance_on_every_beam() {
    let mut cfg = empty_cfg(1.0);
    cfg.hall.width_m = 6.0;
    cfg.rig = vec![RigLaserConfig {
        name: "side".into(),
        x_m: 0.2,
        yaw_deg: 90.0,
        fov_deg: 120.0,
        ..RigLaserConfig::default()
    }];
    let sd = cfg.laser.range_noise_sd_m;
    let mut sim = Simulation::new(&cfg, 11).unwrap();
    let start = sim.true_pose();
    let wall_dist = cfg.hall.width_m - start.y; // the laser sits on the robot's centre line
    let mut frames = 0;
    while let Some(f) = sim.next_frame() {
        frames += 1;
        let scan = &f.scans[0];
        assert_eq!(scan.ranges.len(), 241);
        for (i, r) in scan.ranges.iter().enumerate() {
            let expected = wall_dist / scan.angle(i).cos();
            assert!(
                (f64::from(*r) - expected).abs() < 5.0 * sd,
                "beam {i}: {r} vs {expected}"
            );
            assert_eq!(f.labels[0][i], BeamLabel::Wall);
        }
    }
    assert_eq!(frames, 10, "1 s at 10 Hz");
}

#[test]
fn a_leg_at_a_known_place_is_hit_by_the_expected_beams_and_labelled() {
    let cfg = empty_cfg(0.5);
    let mut sim = Simulation::new(&cfg, 5).unwrap();
    let pose = sim.true_pose();
    // A standing person 2 m ahead of the front laser, facing the robot: legs side by side.
    let pos = [pose.x + 2.5, pose.y + 0.3];
    let n = NewPerson {
        group: 99,
        pos,
        heading: [-1.0, 0.0],
        standing: true,
        speed: 0.0,
        slot: [0.0, 0.0],
        traits: None,
    };
    sim.crowd.new_person(n, &mut sim.world);
    let person = sim.crowd.people[0].id;
    let frame = sim.next_frame().unwrap();
    let laser = sim.laser_pose(0);
    let scan = &frame.scans[0];
    let mut seen = [0usize; 2];
    for truth in frame.people[0].legs.iter().filter(|l| l.laser == 0) {
        let d = [truth.position[0] - laser.x, truth.position[1] - laser.y];
        let dist = d[0].hypot(d[1]);
        let bearing = d[1].atan2(d[0]) - laser.theta;
        let half = (truth.radius / dist).asin();
        for i in 0..scan.ranges.len() {
            let off = (scan.angle(i) - bearing).abs();
            let label = frame.labels[0][i];
            if off < half * 0.9 {
                assert_eq!(
                    label,
                    BeamLabel::Leg {
                        person,
                        leg: truth.leg
                    },
                    "beam {i}"
                );
                // Range: the near side of the disc along the beam.
                let expected =
                    dist * off.cos() - (truth.radius.powi(2) - (dist * off.sin()).powi(2)).sqrt();
                assert!(
                    (f64::from(scan.ranges[i]) - expected).abs() < 0.05,
                    "beam {i}"
                );
                seen[truth.leg as usize] += 1;
            } else if off > half * 1.1 {
                assert_ne!(
                    label,
                    BeamLabel::Leg {
                        person,
                        leg: truth.leg
                    },
                    "beam {i} outside the leg"
                );
            }
        }
    }
    // A 6-7 cm leg at about 2.4 m spans about 3 degrees: 5-7 beams at 0.5 degrees.
    assert!(seen.iter().all(|s| (3..=8).contains(s)), "{seen:?}");
}

#[test]
fn the_robots_own_body_is_never_hit() {
    let cfg = short(SimConfig::default(), 4.0);
    let mut sim = Simulation::new(&cfg, 3).unwrap();
    let mut frames = 0;
    while let Some(f) = sim.next_frame() {
        frames += 1;
        for k in 0..sim.lasers.len() {
            let pose = sim.laser_pose(k);
            for caster in [Caster::Analytic, Caster::Rapier] {
                for h in sim.cast(k, caster).into_iter().flatten() {
                    // The lasers sit inside the robot's box: a hit on it would be at 0.
                    assert!(h.0 > 0.1, "laser {k} {caster:?} hit at {}", h.0);
                }
            }
            // Without the exclusion, rapier's cast does hit the robot (so the check can fail).
            let d = sim.local_dirs[k][0];
            let dir = crate::geom::rotate(d, pose.theta);
            let hit = sim
                .world
                .cast_ray_including_robot(k, [pose.x, pose.y], dir, 8.0);
            assert_eq!(hit.map(|h| h.1), Some(true));
        }
        assert!(f.scans.iter().all(|s| s.ranges.iter().all(|r| *r > 0.1)));
    }
    assert!(frames > 30);
}

fn object(id: u32, center: [f64; 2], z: (f64, f64)) -> StaticObject {
    let shape = Shape2::Circle {
        center,
        radius: 0.15,
    };
    StaticObject {
        id,
        kind: StaticKind::Bin,
        footprint: shape,
        parts: vec![Part {
            shape,
            z_min: z.0,
            z_max: z.1,
        }],
    }
}

#[test]
fn each_laser_sees_only_its_own_height() {
    let cfg = empty_cfg(0.3);
    let start = Robot::start_pose(&cfg.phase, cfg.hall.length_m, cfg.hall.width_m);
    let mut scene = crate::hall::generate(&cfg.hall, start.y, &mut stream(0, STREAM_HALL));
    let (x, y) = (start.x, start.y);
    scene.objects = vec![
        object(0, [x + 2.0, y + 0.5], (0.5, 0.7)), // 60 cm only, ahead
        object(1, [x + 2.0, y - 0.5], (0.3, 0.5)), // 40 cm only, ahead
        object(2, [x - 2.0, y + 0.5], (0.5, 0.7)), // 60 cm only, behind
        object(3, [x - 2.0, y - 0.5], (0.3, 0.5)), // 40 cm only, behind
    ];
    let mut sim = Simulation::with_scene(&cfg, 1, Some(scene)).unwrap();
    let f = sim.next_frame().unwrap();
    let seen = |k: usize, id: u32| f.labels[k].contains(&BeamLabel::Static(id));
    assert!(
        seen(0, 1) && !seen(0, 0),
        "front (40 cm) sees the 40 cm object only"
    );
    assert!(
        seen(1, 2) && !seen(1, 3),
        "rear (60 cm) sees the 60 cm object only"
    );
    for k in 0..2 {
        let rapier = sim.cast(k, Caster::Rapier);
        let has = |id: u32| {
            rapier
                .iter()
                .flatten()
                .any(|h| h.1 == BeamLabel::Static(id))
        };
        assert_eq!(
            (has(0), has(1), has(2), has(3)),
            if k == 0 {
                (false, true, false, false)
            } else {
                (false, false, true, false)
            }
        );
    }
}

#[test]
fn odometry_without_drift_is_the_true_pose() {
    let mut sim = Simulation::new(&moving_cfg(false), 4).unwrap();
    let first = sim.true_pose();
    let mut moved = 0.0f64;
    while let Some(f) = sim.next_frame() {
        assert_eq!(f.odom, f.true_pose);
        moved = moved.max((f.true_pose.x - first.x).abs());
    }
    assert!(moved > 2.0, "the robot moved {moved} m");
}

#[test]
fn odometry_with_drift_diverges_within_the_configured_bias() {
    for seed in 0..4 {
        let cfg = moving_cfg(true);
        let mut sim = Simulation::new(&cfg, seed).unwrap();
        let o = &cfg.odometry;
        let [bd, bh, bhm] = sim.odometry_bias();
        assert!(
            bd.abs() <= o.bias_distance
                && bh.abs() <= o.bias_heading
                && bhm.abs() <= o.bias_heading_per_m
        );
        let mut prev = sim.true_pose();
        let (mut dist, mut rot, mut max_err) = (0.0f64, 0.0f64, 0.0f64);
        let start = sim.true_pose();
        while let Some(f) = sim.next_frame() {
            let p = f.true_pose;
            dist += (p.x - prev.x).hypot(p.y - prev.y);
            rot += qftr_core::scan::normalize_angle(p.theta - prev.theta).abs();
            prev = p;
            let heading_err = qftr_core::scan::normalize_angle(f.odom.theta - p.theta).abs();
            let heading_bound = o.bias_heading * rot + o.bias_heading_per_m * dist + 0.02;
            assert!(
                heading_err <= heading_bound,
                "seed {seed} t {}: heading {heading_err} > {heading_bound}",
                f.time
            );
            let pos_err = (f.odom.x - p.x).hypot(f.odom.y - p.y);
            let pos_bound = (o.bias_distance + heading_bound) * dist + 0.02;
            assert!(
                pos_err <= pos_bound,
                "seed {seed} t {}: position {pos_err} > {pos_bound}",
                f.time
            );
            max_err = max_err.max(pos_err);
            if f.time < 2.0 {
                assert_eq!(f.odom, start, "a still robot's odometry does not move");
            }
        }
        assert!(
            dist > 10.0 && rot > 3.0,
            "the run drove {dist} m and turned {rot} rad"
        );
        assert!(
            max_err > 1e-3,
            "seed {seed}: odometry never diverged ({max_err})"
        );
    }
}

/// Checks every body against the walls, clutter, robot and each other after each physics
/// step, and that no step crosses a wall.
fn check_no_passing_through(cfg: &SimConfig, seed: u64, seconds: f64, tol: f64) -> usize {
    let mut sim = Simulation::new(cfg, seed).unwrap();
    let steps = (seconds * cfg.physics.rate_hz) as usize;
    let walls: Vec<Shape2> = sim.scene.wall_shapes().collect();
    let mut prev: Vec<(u32, [f64; 2])> = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for step in 0..steps {
        sim.physics_step();
        let people = sim.people();
        for (i, p) in people.iter().enumerate() {
            seen.insert(p.id);
            let c = p.position;
            for w in &walls {
                let d = w.distance(c).0;
                assert!(
                    d >= BODY_RADIUS - tol,
                    "step {step}: person {} {c:?} is {d} m from a wall",
                    p.id
                );
            }
            for o in &sim.scene.objects {
                let d = o.footprint.distance(c).0;
                assert!(
                    d >= BODY_RADIUS - tol,
                    "step {step}: person {} inside object {} ({:?}, {d}) at {c:?} v {:?} standing {}",
                    p.id,
                    o.id,
                    o.footprint,
                    p.velocity,
                    p.standing
                );
            }
            let r = sim.true_pose();
            let robot = Shape2::Box {
                center: [r.x, r.y],
                half: ROBOT_HALF,
                yaw: r.theta,
            };
            let d = robot.distance(c).0;
            assert!(
                d >= BODY_RADIUS - tol,
                "step {step}: person {} inside the robot ({d}) {:?} {:?} robot {r:?} local {:?}",
                p.id,
                p.position,
                p.velocity,
                r.inverse_transform_point(p.position)
            );
            for q in &people[i + 1..] {
                let d = (q.position[0] - c[0]).hypot(q.position[1] - c[1]);
                assert!(
                    d >= 2.0 * BODY_RADIUS - tol,
                    "step {step}: persons {} and {} overlap ({d} m)",
                    p.id,
                    q.id
                );
            }
            if let Some((_, before)) = prev.iter().find(|(id, _)| *id == p.id) {
                let path = Shape2::Segment { a: *before, b: c };
                for w in &walls {
                    if let Shape2::Segment { a, b } = *w {
                        let e = [b[0] - a[0], b[1] - a[1]];
                        let len = e[0].hypot(e[1]);
                        let dir = [e[0] / len, e[1] / len];
                        assert!(
                            path.ray(a, dir, len).is_none_or(|_| false),
                            "step {step}: person {} crossed a wall",
                            p.id
                        );
                    }
                }
            }
        }
        prev = people.iter().map(|p| (p.id, p.position)).collect();
    }
    seen.len()
}

#[test]
fn nobody_walks_through_walls_or_each_other_in_paper_hall() {
    let cfg = SimConfig::default();
    // Contact resolution leaves at most 2 cm of compression between bodies.
    let people = check_no_passing_through(&cfg, 2, 60.0, 0.02);
    assert!(people > 15, "people came and went: {people}");
}

#[test]
fn nobody_walks_through_walls_or_each_other_in_a_dense_narrow_hall() {
    let mut cfg = SimConfig::default();
    cfg.hall.width_m = 5.0;
    cfg.hall.length_m = 16.0;
    cfg.crowd.people = 20;
    cfg.crowd.standing = 2;
    cfg.phase[0].robot_speed_mps = 0.3;
    // Under crowd pressure bodies compress by up to 5 cm; nobody passes through.
    let people = check_no_passing_through(&cfg, 9, 40.0, 0.05);
    assert!(people > 25, "people came and went: {people}");
}

/// The cosine between beam `dir` and the surface it meets at distance `t` on the target of
/// `label` (1 head-on, 0 grazing), and the target's size (a circle's radius; 1 m otherwise).
fn incidence(
    targets: &[Target],
    origin: [f64; 2],
    dir: [f64; 2],
    label: BeamLabel,
    t: f64,
) -> (f64, f64) {
    let p = [origin[0] + t * dir[0], origin[1] + t * dir[1]];
    let on = targets.iter().filter(|x| x.label == label).min_by(|x, y| {
        x.shape
            .distance(p)
            .0
            .abs()
            .total_cmp(&y.shape.distance(p).0.abs())
    });
    on.map_or((0.0, 1.0), |x| match x.shape {
        Shape2::Circle { center, radius } => {
            let n = [p[0] - center[0], p[1] - center[1]];
            let len = n[0].hypot(n[1]).max(1e-12);
            (((n[0] * dir[0] + n[1] * dir[1]) / len).abs(), radius)
        }
        Shape2::Segment { a, b } => {
            let e = [b[0] - a[0], b[1] - a[1]];
            let len = e[0].hypot(e[1]).max(1e-12);
            (((e[0] * dir[1] - e[1] * dir[0]) / len).abs(), 1.0)
        }
        // A box face: the beam's angle to the nearer face normal.
        Shape2::Box { yaw, .. } => {
            let (s, c) = yaw.sin_cos();
            (
                (c * dir[0] + s * dir[1])
                    .abs()
                    .max((-s * dir[0] + c * dir[1]).abs()),
                1.0,
            )
        }
    })
}

#[test]
fn analytic_caster_equals_rapier_beam_for_beam() {
    let mut cfg = short(SimConfig::default(), 6.0);
    cfg.crowd.standing = 2;
    cfg.hall.clutter_per_100m2 = 6.0;
    let mut sim = Simulation::new(&cfg, 8).unwrap();
    let (mut beams, mut hits, mut legs, mut beyond) = (0usize, 0usize, 0usize, 0usize);
    while sim.next_frame().is_some() {
        for k in 0..sim.lasers.len() {
            let a = sim.cast(k, Caster::Analytic);
            let r = sim.cast(k, Caster::Rapier);
            assert_eq!(a.len(), r.len());
            let targets: Vec<Target> = sim.static_targets[k]
                .iter()
                .copied()
                .chain(sim.leg_targets(k, [0.0, 0.0], 0.0))
                .collect();
            let pose = sim.laser_pose(k);
            let origin = [pose.x, pose.y];
            for (i, (a, r)) in a.iter().zip(&r).enumerate() {
                beams += 1;
                let dir = crate::geom::rotate(sim.local_dirs[k][i], pose.theta);
                // rapier computes in f32 (world coordinates near 10 m, squared distances near
                // 50 m^2 in its ray-disc quadratic): its error grows with range squared over
                // the target's size and the cosine of incidence. Within that bound the two
                // agree; beyond 0.1 mm must stay rare.
                let f32_bound = |h: &(f64, BeamLabel)| {
                    let (cos, size) = incidence(&targets, origin, dir, h.1, h.0);
                    1e-4 + 4.0 * f64::from(f32::EPSILON) * (h.0 * h.0 + 100.0)
                        / (size * cos.max(1e-3))
                };
                match (a, r) {
                    (None, None) => {}
                    (Some(a), Some(r)) => {
                        hits += 1;
                        legs += usize::from(matches!(a.1, BeamLabel::Leg { .. }));
                        let diff = (a.0 - r.0).abs();
                        if diff < 1e-4 && a.1 == r.1 {
                            continue;
                        }
                        beyond += 1;
                        if a.1 != r.1 {
                            // One caster grazed a target in front of what the other hit: the
                            // nearer hit must be at grazing incidence, as for a lone hit below.
                            let near = if a.0 < r.0 { a } else { r };
                            let (cos, _) = incidence(&targets, origin, dir, near.1, near.0);
                            assert!(
                                cos < 0.05,
                                "t {} laser {k} beam {i}: {a:?} vs {r:?}",
                                sim.time()
                            );
                            continue;
                        }
                        let bound = f32_bound(a).max(f32_bound(r));
                        assert!(
                            diff < bound,
                            "t {} laser {k} beam {i}: {a:?} vs {r:?}, bound {bound}",
                            sim.time()
                        );
                    }
                    (Some(h), None) | (None, Some(h)) => {
                        beyond += 1;
                        let (cos, _) = incidence(&targets, origin, dir, h.1, h.0);
                        assert!(
                            cos < 0.05,
                            "t {} laser {k} beam {i}: {a:?} vs {r:?}",
                            sim.time()
                        );
                    }
                }
            }
        }
    }
    assert!(
        hits > beams / 3 && legs > 100,
        "beams {beams} hits {hits} legs {legs}"
    );
    assert!(
        beyond * 100 < hits,
        "{beyond} of {hits} hits differ by more than 0.1 mm"
    );
    eprintln!("{beams} beams, {hits} hits ({legs} on legs), {beyond} differ by more than 0.1 mm");
}

#[test]
fn beams_only_hit_what_their_plane_cuts() {
    let mut cfg = short(SimConfig::default(), 10.0);
    cfg.hall.clutter_per_100m2 = 8.0;
    let mut sim = Simulation::new(&cfg, 6).unwrap();
    let heights: Vec<f64> = sim.lasers.iter().map(|l| l.mount.height).collect();
    let scene = sim.scene();
    let mut statics = 0;
    while let Some(f) = sim.next_frame() {
        for (s, labels) in f.scans.iter().zip(&f.labels) {
            let h = heights[s.laser];
            for l in labels {
                if let BeamLabel::Static(id) = l {
                    statics += 1;
                    let o = &scene.objects[*id as usize];
                    assert!(
                        o.parts.iter().any(|p| p.visible_at(h)),
                        "laser at {h} m saw {:?} {id}",
                        o.kind
                    );
                }
            }
        }
    }
    assert!(statics > 0);
}

fn frames_json(cfg: &SimConfig, seed: u64) -> Vec<String> {
    let mut sim = Simulation::new(cfg, seed).unwrap();
    std::iter::from_fn(|| sim.next_frame())
        .map(|f| serde_json::to_string(&f).unwrap())
        .collect()
}

#[test]
fn same_seed_gives_byte_identical_frames_on_any_thread_count() {
    let mut cfg = short(SimConfig::default(), 3.0);
    cfg.crowd.standing = 1;
    let a = frames_json(&cfg, 21);
    let b = frames_json(&cfg, 21);
    assert_eq!(a.len(), 30);
    assert!(a == b, "two runs differ");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        // Two simulations at once on the pool's threads, each must equal the serial run.
        let (x, y) =
            pool.install(|| rayon::join(|| frames_json(&cfg, 21), || frames_json(&cfg, 21)));
        assert!(x == a && y == a, "{threads} threads differ");
    }
    let other = frames_json(&cfg, 22);
    assert!(other != a, "another seed gives another run");
}

#[test]
fn a_layout_seed_keeps_the_place_and_lets_the_people_change() {
    let mut cfg = short(SimConfig::default(), 2.0);
    cfg.hall.wall_features_per_10m = 1.0;
    let objects = |cfg: &SimConfig, seed| Simulation::new(cfg, seed).unwrap().scene().objects;
    let keys = |cfg: &SimConfig, seed| {
        let s = Simulation::new(cfg, seed).unwrap();
        (s.art_key, s.material_key)
    };
    // Without it, every run is its own place, its surfaces keyed by the run.
    assert_ne!(objects(&cfg, 1), objects(&cfg, 2));
    let (art, material) = keys(&cfg, 1);
    assert_eq!(art, material);
    cfg.hall.layout_seed = Some(9);
    let place = objects(&cfg, 1);
    assert!(!place.is_empty());
    assert_eq!(place, objects(&cfg, 2));
    assert_eq!(
        keys(&cfg, 1).1,
        keys(&cfg, 2).1,
        "the same surfaces are dark"
    );
    assert_ne!(
        keys(&cfg, 1).0,
        keys(&cfg, 2).0,
        "patches drop out at other moments"
    );
    // The place of layout seed 9 is the place of run 9 without one.
    let mut plain = cfg.clone();
    plain.hall.layout_seed = None;
    assert_eq!(place, objects(&plain, 9));
    assert_eq!(keys(&cfg, 1).1, keys(&plain, 9).1);
    // The people are the run's.
    assert!(frames_json(&cfg, 1) != frames_json(&cfg, 2));
}

#[test]
fn bad_values_name_their_key() {
    let mut cfg = SimConfig::default();
    cfg.crowd.people = 10_000;
    let field = |cfg: &SimConfig| match Simulation::new(cfg, 0) {
        Err(SimError::Config { field, .. }) => field,
        Err(e) => panic!("{e}"),
        Ok(_) => "ok".to_string(),
    };
    assert_eq!(field(&cfg), "crowd.people");
    let mut cfg = SimConfig::default();
    cfg.rig[1].fov_deg = 400.0;
    assert_eq!(field(&cfg), "rig[1].fov_deg");
    let mut cfg = SimConfig::default();
    cfg.rig[0].rate_hz = Some(f64::NAN);
    assert_eq!(field(&cfg), "rig[0].rate_hz");
    let mut cfg = SimConfig::default();
    cfg.phase.clear();
    assert_eq!(field(&cfg), "phase");
    let mut cfg = SimConfig::default();
    cfg.laser.min_range_m = 9.0;
    assert_eq!(field(&cfg), "laser.min_range_m");
    // Absurd sizes are bounded in total, not just in density: they would otherwise hang.
    let mut cfg = SimConfig::default();
    (cfg.hall.length_m, cfg.hall.width_m) = (1000.0, 1000.0);
    cfg.hall.clutter_per_100m2 = 1.0;
    assert_eq!(field(&cfg), "hall.clutter_per_100m2");
    cfg.hall.clutter_per_100m2 = 0.0;
    cfg.crowd.people = 1001;
    assert_eq!(field(&cfg), "crowd.people");
    assert_eq!(field(&SimConfig::default()), "ok");
}

#[test]
fn lasers_follow_their_own_rates() {
    let mut cfg = empty_cfg(2.0);
    cfg.rig[1].rate_hz = Some(7.5);
    let mut sim = Simulation::new(&cfg, 0).unwrap();
    let mut counts = [0usize; 2];
    while let Some(f) = sim.next_frame() {
        for s in &f.scans {
            counts[s.laser] += 1;
            assert_eq!(s.timestamp, f.time);
        }
    }
    assert_eq!(counts, [20, 15]);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    /// Any configuration that passes `check` runs without panicking, keeps its people inside
    /// the world and produces well-formed scans.
    #[test]
    fn any_valid_configuration_runs(
        length in 4.0f64..40.0,
        width in 2.0f64..15.0,
        opening in 0.8f64..16.0,
        clutter in 0.0f64..20.0,
        people in 0u32..25,
        group in 1u32..8,
        standing in 0u32..3,
        speed in 0.0f64..1.5,
        back_and_forth in proptest::bool::ANY,
        fov in 10.0f64..360.0,
        res in 0.25f64..2.0,
        height in 0.1f64..1.2,
        seed in 0u64..1000,
    ) {
        let mut cfg = SimConfig::default();
        cfg.hall.length_m = length;
        cfg.hall.width_m = width;
        cfg.hall.opening_m = opening;
        cfg.hall.clutter_per_100m2 = clutter;
        cfg.crowd.people = people;
        cfg.crowd.max_group_size = group;
        cfg.crowd.standing = standing;
        let motion = if back_and_forth { RobotMotion::BackAndForth } else { RobotMotion::Straight };
        cfg.phase = vec![PhaseConfig { duration_s: 1.5, robot_speed_mps: speed, motion }];
        cfg.rig[0].fov_deg = fov;
        cfg.rig[0].resolution_deg = Some(res);
        cfg.rig[1].height_m = height;
        let Ok(mut sim) = Simulation::new(&cfg, seed) else {
            // Only a crowd too large for the hall is refused here.
            proptest::prop_assert!(f64::from(people + standing) > length * width / 1.5);
            return Ok(());
        };
        let beams = sim.lasers()[0].beams;
        let mut frames = 0;
        while let Some(f) = sim.next_frame() {
            frames += 1;
            for (s, l) in f.scans.iter().zip(&f.labels) {
                proptest::prop_assert!(s.validate().is_ok());
                proptest::prop_assert_eq!(s.ranges.len(), l.len());
                proptest::prop_assert!(s.ranges.iter().all(|r| r.is_finite() && *r >= s.range_min && *r <= s.range_max));
            }
            proptest::prop_assert_eq!(f.scans[0].ranges.len(), beams);
            for p in &f.people {
                proptest::prop_assert!(p.position[0].is_finite() && p.position[1].is_finite());
                proptest::prop_assert!(p.position[1] > -0.5 && p.position[1] < width + 0.5);
            }
        }
        proptest::prop_assert_eq!(frames, 15);
    }
}

/// On a ROS map the beams are cast on the map's cells; they hit what the wall boxes' faces
/// made of those cells would, beam for beam, with the people and furniture in front.
#[test]
fn a_maps_cells_cast_as_its_wall_faces() {
    use crate::config::WaypointConfig;
    use crate::map::{Cell, MapRaster};
    // A 16 x 10 m room at 0.05 m: walls two cells thick, an inner wall with a door, specks
    // (kept: no cleaning) and an unknown patch.
    let (w, h) = (320usize, 200usize);
    let mut cells = vec![Cell::Free; w * h];
    for j in 0..h {
        for i in 0..w {
            let wall = i < 2 || j < 2 || i >= w - 2 || j >= h - 2;
            let inner = (150..152).contains(&i) && !(80..110).contains(&j);
            // Specks off the robot's lane (y = 2 to 4.5 m).
            let speck = (i * 7 + j * 13) % 997 == 0 && i > 10 && j > 10 && !(60..=110).contains(&j);
            if wall || inner || speck {
                cells[j * w + i] = Cell::Occupied;
            } else if (250..270).contains(&i) && (150..170).contains(&j) {
                cells[j * w + i] = Cell::Unknown;
            }
        }
    }
    let map = MapRaster {
        resolution: 0.05,
        origin: [-1.0, -1.0],
        width: w,
        height: h,
        cells,
    };
    let mut cfg = short(SimConfig::default(), 8.0);
    cfg.occupancy = Some(std::sync::Arc::new(map));
    cfg.map.speck_m2 = 0.0;
    cfg.map.close_m = 0.0;
    cfg.crowd.people = 6;
    // Off the cell borders: a beam along one grazes the cells either side.
    cfg.waypoint = [[1.013, 3.757], [12.011, 3.757]]
        .into_iter()
        .map(|[x_m, y_m]| WaypointConfig {
            x_m,
            y_m,
            ..WaypointConfig::default()
        })
        .collect();
    let mut sim = Simulation::new(&cfg, 3).unwrap();
    assert!(sim.map_caster.is_some());
    let scene = sim.scene();
    let (mut beams, mut walls, mut others) = (0usize, 0usize, 0usize);
    while let Some(f) = sim.next_frame() {
        if f.time > 6.0 {
            break;
        }
        for k in 0..sim.lasers.len() {
            let fast = sim.cast(k, Caster::Analytic);
            // Every wall face as a target, then the furniture and the legs, as a plan
            // without a map is cast.
            let h = sim.lasers[k].mount.height;
            let pose = sim.laser_pose(k);
            let origin = [pose.x, pose.y];
            let targets: Vec<Target> = scene
                .wall_shapes()
                .map(|shape| Target {
                    shape,
                    label: BeamLabel::Wall,
                })
                .chain(scene.objects.iter().flat_map(|o| {
                    o.parts.iter().filter(|p| p.visible_at(h)).map(|p| Target {
                        shape: p.shape,
                        label: BeamLabel::Static(o.id),
                    })
                }))
                .chain(sim.leg_targets(k, origin, 0.0))
                .collect();
            let dirs: Vec<[f64; 2]> = sim.local_dirs[k]
                .iter()
                .map(|d| crate::geom::rotate(*d, pose.theta))
                .collect();
            let spec = &sim.lasers[k];
            let b = Beams {
                origin,
                first: pose.theta + spec.angle_min(),
                increment: spec.increment,
                dirs: &dirs,
                max_range: spec.max_range,
            };
            let mut slow = Vec::new();
            caster::cast(&b, &targets, &mut slow);
            for (i, (a, s)) in fast.iter().zip(&slow).enumerate() {
                beams += 1;
                match (a, s) {
                    (Some(a), Some(s)) => {
                        assert!((a.0 - s.0).abs() < 1e-9, "beam {i}: {a:?} vs {s:?}");
                        assert_eq!(a.1, s.1, "beam {i}");
                        if a.1 == BeamLabel::Wall {
                            walls += 1;
                        } else {
                            others += 1;
                        }
                    }
                    (None, None) => {}
                    _ => panic!("beam {i}: {a:?} vs {s:?}"),
                }
            }
        }
    }
    assert!(
        beams > 10_000 && walls * 2 > beams && others > 0,
        "{beams} {walls} {others}"
    );
}
