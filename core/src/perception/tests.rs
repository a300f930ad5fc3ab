//! Tests of the front end on synthetic scenes: patterns, occlusion, free space, scrolling,
//! REP 117 readings, bad input, scan matching and the settings' round trip.

use super::synthetic::{Scene, paper_rig, paper_scans};
use super::*;
use crate::candidates::Candidates;
use crate::grid::{OccupancyGrid, Ray};
use crate::pattern::BeamId;
use crate::pattern::Pattern;
use crate::scan::{LaserMount, LaserScan, Pose2, ScanError};
use crate::segment::HistBeam;
use proptest::prelude::*;

fn front_only() -> Vec<LaserMount> {
    vec![LaserMount {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
        height: 0.4,
    }]
}

fn front_scan(scene: &Scene) -> LaserScan {
    let inc = 0.5f64.to_radians();
    scene.scan(
        0,
        &front_only()[0],
        Pose2::default(),
        -std::f64::consts::FRAC_PI_2,
        inc,
        361,
        8.0,
    )
}

#[test]
fn wall_and_one_leg_give_one_minimum_with_its_beams_and_gap() {
    let wall = Scene {
        segments: vec![[[3.0, -10.0], [3.0, 10.0]]],
        circles: vec![],
    };
    let mut scene = wall.clone();
    scene.circles.push(([1.5, 0.2], 0.06));
    let scan = front_scan(&scene);
    let bare = front_scan(&wall);
    // The leg's beams: those whose range differs from the bare wall's.
    let leg: Vec<usize> = (0..361)
        .filter(|&i| (scan.ranges[i] - bare.ranges[i]).abs() > 1e-3)
        .collect();
    assert!(leg.len() >= 3, "{leg:?}");
    let (first, last) = (leg[0], *leg.last().unwrap());
    let gap = (scan.ranges[first - 1] - scan.ranges[first])
        .min(scan.ranges[last + 1] - scan.ranges[last]);
    let mut p = Perception::new(PerceptionParams::default(), &front_only()).unwrap();
    p.update(&[scan], Pose2::default()).unwrap();
    let pats = p.patterns();
    assert_eq!(pats.len(), 1, "{pats:?}");
    let pat = &pats[0];
    let ids: Vec<BeamId> = leg
        .iter()
        .map(|&i| BeamId {
            laser: 0,
            beam: i as u16,
        })
        .collect();
    assert_eq!(pat.beam_ids, ids);
    assert_eq!(pat.beams as usize, leg.len());
    assert!((pat.gap - gap).abs() < 1e-6, "{} vs {gap}", pat.gap);
    assert!((pat.odom_xy[0] - 1.45).abs() < 0.03 && (pat.odom_xy[1] - 0.2).abs() < 0.05);
    assert_eq!(pat.laser_xy, pat.odom_xy);
    assert!(pat.n_cells >= 1 && pat.n_cells <= pat.beams as usize);
    // First scan: no history yet.
    assert_eq!(pat.instants, 0);
    assert_eq!(pat.p_new.len(), 6 * 10 * pat.n_cells);
}

#[test]
fn a_pattern_carries_its_points_in_the_laser_frame_for_the_features() {
    // A leg of radius 0.1 m at (2, 0.2) in the odometry frame, before a wall; the robot
    // (and its one laser) at x = 0.5, so the leg's centre is (1.5, 0.2) in the laser frame.
    let scene = Scene {
        segments: vec![[[3.5, -10.0], [3.5, 10.0]]],
        circles: vec![([2.0, 0.2], 0.1)],
    };
    let robot = Pose2 {
        x: 0.5,
        y: 0.0,
        theta: 0.0,
    };
    let inc = 0.5f64.to_radians();
    let scan = scene.scan(
        0,
        &front_only()[0],
        robot,
        -std::f64::consts::FRAC_PI_2,
        inc,
        361,
        8.0,
    );
    let mut p = Perception::new(PerceptionParams::default(), &front_only()).unwrap();
    p.update(&[scan], robot).unwrap();
    let pats = p.patterns();
    assert_eq!(pats.len(), 1, "{pats:?}");
    let shape = &pats[0].shape;
    assert_eq!(shape.points.len(), pats[0].beams as usize);
    for q in &shape.points {
        let d = (q[0] as f64 - 1.5).hypot(q[1] as f64 - 0.2);
        assert!(
            (d - 0.1).abs() < 1e-3,
            "{q:?} is {d} m from the leg's centre"
        );
    }
    // The wall behind is farther on both sides: not occluded.
    assert_eq!(shape.occluded, [false, false]);
    let f = crate::features::geometric(shape);
    assert!((f[6] - 0.1).abs() < 5e-3, "radius {}", f[6]);
    assert!(f[5] < 1e-3, "circularity {}", f[5]);
    assert!((f[14] - 1.45).abs() < 0.03, "distance {}", f[14]);
}

#[test]
fn a_segment_beside_a_nearer_post_is_occluded_on_that_side() {
    // The leg spans bearings of about 3.8..11.4 degrees; a post at 1 m, bearing 1.5
    // degrees, spans about -1.4..4.4: it hides the leg's lower-bearing edge, which comes
    // first in beam order.
    let b = 1.5f64.to_radians();
    let scene = Scene {
        segments: vec![[[3.0, -10.0], [3.0, 10.0]]],
        circles: vec![([1.5, 0.2], 0.1), ([b.cos(), b.sin()], 0.05)],
    };
    let params = PerceptionParams {
        candidates: Candidates::Segments,
        ..PerceptionParams::default()
    };
    let mut p = Perception::new(params, &front_only()).unwrap();
    p.update(&[front_scan(&scene)], Pose2::default()).unwrap();
    let pats = p.patterns();
    let leg = pats
        .iter()
        .find(|q| (q.laser_xy[0] - 1.45).abs() < 0.1 && (q.laser_xy[1] - 0.2).abs() < 0.1)
        .unwrap_or_else(|| panic!("no leg segment in {pats:?}"));
    assert_eq!(leg.shape.occluded, [true, false]);
    let post = pats
        .iter()
        .find(|q| (q.laser_xy[0] - 0.96).abs() < 0.1 && q.laser_xy[1].abs() < 0.1)
        .unwrap_or_else(|| panic!("no post segment in {pats:?}"));
    assert_eq!(post.shape.occluded, [false, false]);
}

fn hall_with_posts() -> Scene {
    let mut s = Scene::hall(-5.0, -3.0, 5.0, 3.0);
    s.circles
        .extend([([2.0, 1.0], 0.03), ([-1.5, -1.2], 0.1), ([0.5, 2.0], 0.05)]);
    s
}

#[test]
fn max_range_and_min_width_drop_far_and_narrow_minima() {
    // Legs (radius 0.06 m) at 1.5 m and 5 m in front of a wall at 7 m; 0.5-degree beams.
    let mut scene = Scene {
        segments: vec![[[7.0, -10.0], [7.0, 10.0]]],
        circles: vec![],
    };
    scene.circles.push(([1.5, 0.5], 0.06));
    scene.circles.push(([5.0, -0.5], 0.06));
    let scan = front_scan(&scene);
    let ranges = |params: PerceptionParams| {
        let mut p = Perception::new(params, &front_only()).unwrap();
        p.update(std::slice::from_ref(&scan), Pose2::default())
            .unwrap();
        let mut r: Vec<f64> = p
            .patterns()
            .iter()
            .map(|q| q.laser_xy[0].hypot(q.laser_xy[1]))
            .collect();
        r.sort_by(f64::total_cmp);
        r
    };
    let all = ranges(PerceptionParams::default());
    assert_eq!(all.len(), 2, "{all:?}");
    assert!(
        (all[0] - 1.5).abs() < 0.1 && (all[1] - 5.0).abs() < 0.1,
        "{all:?}"
    );
    // The nearer leg only, within 3 m.
    let near = ranges(PerceptionParams {
        max_range_m: 3.0,
        ..Default::default()
    });
    assert_eq!(near.len(), 1, "{near:?}");
    assert!((near[0] - 1.5).abs() < 0.1);
    // At 5 m, 0.5-degree beams 0.044 m apart: the 0.12 m leg spans 2-3 beams, under
    // 0.1 m from first to last end point; at 1.5 m it spans 0.1 m or more.
    let wide = ranges(PerceptionParams {
        min_width_m: 0.095,
        ..Default::default()
    });
    assert_eq!(wide.len(), 1, "{wide:?}");
    assert!((wide[0] - 1.5).abs() < 0.1);
    let bad = PerceptionParams {
        max_range_m: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        bad.check(),
        Err(PerceptionError::Param {
            field: "max_range_m",
            ..
        })
    ));
}

#[test]
fn free_margin_keeps_a_grazed_post_occupied_and_unseen_cells_are_not_new() {
    // A post seen once, then grazed: the beams of a slightly turned scan pass within a
    // cell of it. With a free margin its cell stays occupied.
    let scene = hall_with_posts();
    let robot = Pose2::new(0.1, -0.2, 0.3);
    let post = [2.0 - 0.03, 1.0];
    let occ_after = |params: PerceptionParams| {
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        p.update(&paper_scans(&scene, robot), robot).unwrap();
        for k in 1..=6 {
            let r = Pose2::new(0.1, -0.2, 0.3 + 0.002 * k as f64);
            p.update(&paper_scans(&scene, r), r).unwrap();
        }
        let g = p.grid().unwrap();
        g.p_occ(g.cell_of(post))
    };
    let with_margin = occ_after(PerceptionParams {
        free_margin_m: 0.1,
        ..Default::default()
    });
    assert!(with_margin > 0.9, "{with_margin}");
    assert!(with_margin >= occ_after(PerceptionParams::default()));

    // A post at (3, 0) hidden at the first instant behind a 0.5 m drum at (1.5, 0): its
    // cells were unseen one instant before, so it reads about P_occ / 2 "new" in the
    // paper's reading and 0 when unseen cells are not free.
    let mut hidden = Scene::hall(-5.0, -3.0, 5.0, 3.0);
    hidden.circles.push(([1.5, 0.0], 0.5));
    let mut shown = Scene::hall(-5.0, -3.0, 5.0, 3.0);
    shown.circles.push(([3.0, 0.0], 0.06));
    let origin = Pose2::default();
    let post_p_new = |unseen_not_free: bool| {
        let params = PerceptionParams {
            unseen_not_free,
            ..Default::default()
        };
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        p.update(&paper_scans(&hidden, origin), origin).unwrap();
        p.update(&paper_scans(&shown, origin), origin).unwrap();
        let pats = p.patterns();
        let q = pats
            .iter()
            .find(|q| (q.odom_xy[0] - 2.95).hypot(q.odom_xy[1]) < 0.1)
            .expect("the post is a local minimum")
            .clone();
        assert_eq!(q.instants, 1);
        q.view(0).row(1).to_vec()
    };
    let (plain, strict) = (post_p_new(false), post_p_new(true));
    assert!(plain.iter().all(|&v| v > 0.4 && v <= 0.5), "{plain:?}");
    assert!(strict.iter().all(|&v| v == 0.0), "{strict:?}");
}

#[test]
fn a_still_robot_reads_unseen_cells_as_the_paper_does_and_says_so() {
    // The post of the test above, hidden by the drum and then shown, with unseen cells not
    // free. Scanned from one pose twice, the robot is still (t_before = 1: two poses within
    // still_m): the post reads the paper's P_occ / 2 and its pattern is `still`. Scanned
    // after a 0.1 m step it is not still, and the unseen cells are not free.
    let mut hidden = Scene::hall(-5.0, -3.0, 5.0, 3.0);
    hidden.circles.push(([1.5, 0.0], 0.5));
    let mut shown = Scene::hall(-5.0, -3.0, 5.0, 3.0);
    shown.circles.push(([3.0, 0.0], 0.06));
    let post = |second: Pose2| {
        let params = PerceptionParams {
            unseen_not_free: true,
            still_m: 0.05,
            t_before: 1,
            ..Default::default()
        };
        let origin = Pose2::default();
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        p.update(&paper_scans(&hidden, origin), origin).unwrap();
        assert!(!p.still(), "one pose is not yet a still robot");
        p.update(&paper_scans(&shown, second), second).unwrap();
        let q = p
            .patterns()
            .into_iter()
            .find(|q| (q.odom_xy[0] - 2.95).hypot(q.odom_xy[1]) < 0.1)
            .expect("the post is a local minimum");
        (p.still(), q.still, q.view(0).row(1).to_vec())
    };
    let (still, flagged, p_new) = post(Pose2::default());
    assert!(still && flagged);
    assert!(p_new.iter().all(|&v| v > 0.4 && v <= 0.5), "{p_new:?}");
    let (still, flagged, p_new) = post(Pose2::new(0.0, 0.1, 0.0));
    assert!(!still && !flagged);
    assert!(p_new.iter().all(|&v| v == 0.0), "{p_new:?}");
}

#[test]
fn still_means_every_recent_pose_within_still_m_and_still_deg() {
    let params = PerceptionParams {
        still_m: 0.05,
        still_deg: 2.0,
        t_before: 2,
        ..Default::default()
    };
    let at = |x: f64, deg: f64| Pose2::new(x, 0.0, deg.to_radians());
    // Three poses (t_before + 1) within 0.05 m and 2 degrees of the last one.
    assert!(params.still(&[at(0.0, 0.0), at(0.03, 1.0), at(0.04, 0.5)]));
    // 0.06 m from the last pose, or 2.5 degrees: not still.
    assert!(!params.still(&[at(-0.02, 0.0), at(0.03, 0.0), at(0.04, 0.0)]));
    assert!(!params.still(&[at(0.0, -2.0), at(0.0, 0.0), at(0.0, 0.5)]));
    // Too few poses yet, or the setting off.
    assert!(!params.still(&[at(0.0, 0.0), at(0.0, 0.0)]));
    let off = PerceptionParams {
        still_m: 0.0,
        ..params.clone()
    };
    assert!(!off.still(&[at(0.0, 0.0); 3]));
    assert!(!params.still(&[]));
    for (field, bad) in [
        (
            "still_m",
            PerceptionParams {
                still_m: -0.1,
                ..params.clone()
            },
        ),
        (
            "still_deg",
            PerceptionParams {
                still_deg: f64::NAN,
                ..params.clone()
            },
        ),
    ] {
        assert!(
            matches!(bad.check(), Err(PerceptionError::Param { field: f, .. }) if f == field),
            "{field}"
        );
    }
}

#[test]
fn a_no_return_clears_only_its_first_metres() {
    // One laser facing +x in open space (no return on every beam): cells 1 m and 5 m
    // ahead are cleared in the paper's reading; with a 3 m limit only the first is.
    let scene = Scene {
        segments: vec![],
        circles: vec![],
    };
    let scan = front_scan(&scene);
    let p_occ = |no_return_free_m: f32| {
        let params = PerceptionParams {
            no_return_free_m,
            ..Default::default()
        };
        let mut p = Perception::new(params, &front_only()).unwrap();
        p.update(std::slice::from_ref(&scan), Pose2::default())
            .unwrap();
        let g = p.grid().unwrap();
        (
            g.p_occ(g.cell_of([1.02, 0.02])),
            g.p_occ(g.cell_of([5.02, 0.02])),
        )
    };
    let (near, far) = p_occ(0.0);
    assert!(near < 0.5 && far < 0.5, "{near} {far}");
    let (near, far) = p_occ(3.0);
    assert!(near < 0.5, "{near}");
    assert_eq!(far, 0.5);
}

#[test]
fn a_static_scene_scanned_twice_has_p_new_near_zero() {
    let scene = hall_with_posts();
    let robot = Pose2::new(0.1, -0.2, 0.3);
    let mut p = Perception::new(PerceptionParams::default(), &paper_rig()).unwrap();
    let scans = paper_scans(&scene, robot);
    p.update(&scans, robot).unwrap();
    p.update(&scans, robot).unwrap();
    let pats = p.patterns();
    assert!(pats.len() >= 3, "posts give minima: {}", pats.len());
    for pat in &pats {
        assert_eq!(pat.instants, 1);
        for n in 0..=pat.n_max {
            for &v in pat.view(n).row(1) {
                assert!(v < 0.02, "n {n}: {v}");
            }
        }
    }
    // Every occupied cell of the grid, not only the patterns'.
    let grid = p.grid().unwrap();
    let cells = grid.hit_cells().to_vec();
    assert!(cells.len() > 300);
    let (_, block) = crate::pnew::pnew_block(grid, &cells, 0, 1, &mut Default::default());
    assert!(block.iter().all(|&v| v < 0.02));
}

#[test]
fn static_objects_stay_old_while_the_robot_drives_and_the_grid_scrolls() {
    let scene = hall_with_posts();
    let mut p = Perception::new(PerceptionParams::default(), &paper_rig()).unwrap();
    let mut last = Vec::new();
    // 3 m at 0.21 m/s and 10 Hz: the window scrolls by 60 cells.
    for k in 0..143 {
        let robot = Pose2::new(-1.5 + 0.021 * k as f64, 0.1, 0.02 * (k as f64 * 0.05).sin());
        p.update(&paper_scans(&scene, robot), robot).unwrap();
        if k >= 133 {
            last = p.patterns();
            assert!(!last.is_empty());
            for q in &last {
                assert_eq!(q.instants, 10);
                for t_b in 1..=10 {
                    let r = q.view(1).row(t_b);
                    let mean = r.iter().sum::<f32>() / r.len() as f32;
                    assert!(mean < 0.05, "k {k} at {:?} t_b {t_b}: {mean}", q.odom_xy);
                }
            }
        }
    }
    assert!(last.len() >= 3);
}

#[test]
fn an_object_appearing_in_free_space_is_new_and_the_window_spots_a_wall() {
    let scene = hall_with_posts();
    let robot = Pose2::default();
    let mut p = Perception::new(PerceptionParams::default(), &paper_rig()).unwrap();
    // Enough scans for the free space to be well known at every t_b <= T_BEFORE.
    for _ in 0..14 {
        p.update(&paper_scans(&scene, robot), robot).unwrap();
    }
    let mut now = scene.clone();
    now.circles.push(([1.5, -0.5], 0.06)); // in free space
    now.circles.push(([4.8, 0.8], 0.06)); // 14 cm from the wall x = 5
    p.update(&paper_scans(&now, robot), robot).unwrap();
    let pats = p.patterns();
    let near = |xy: [f64; 2], c: [f64; 2]| (xy[0] - c[0]).hypot(xy[1] - c[1]) < 0.1;
    let free = pats
        .iter()
        .find(|q| near(q.odom_xy, [1.45, -0.49]))
        .expect("free leg");
    let by_wall = pats
        .iter()
        .find(|q| near(q.odom_xy, [4.75, 0.79]))
        .expect("leg by wall");
    let mean = |q: &Pattern, n: usize, t_b: usize| {
        let r = q.view(n).row(t_b);
        r.iter().sum::<f32>() / r.len() as f32
    };
    assert_eq!(free.instants, 10);
    for t_b in 1..=10 {
        assert!(
            mean(free, 0, t_b) > 0.85,
            "t_b {t_b}: {}",
            mean(free, 0, t_b)
        );
        // Nothing occupied within 25 cm of the free leg.
        assert!(mean(free, 5, t_b) > 0.85);
        assert!(mean(by_wall, 0, t_b) > 0.85);
        assert!(mean(by_wall, 5, t_b) < 0.05, "{}", mean(by_wall, 5, t_b));
        for n in 0..5 {
            assert!(mean(by_wall, n + 1, t_b) <= mean(by_wall, n, t_b));
        }
    }
    // The static posts stay near 0.
    let post = pats
        .iter()
        .find(|q| near(q.odom_xy, [1.97, 0.99]))
        .expect("post");
    assert!(mean(post, 0, 1) < 0.02);
}

#[test]
fn fan_starts_leave_the_grid_as_tracing_every_beam_from_the_laser() {
    let mut scene = hall_with_posts();
    scene
        .circles
        .extend([([1.0, 0.3], 0.06), ([1.1, 0.5], 0.06), ([-0.6, -0.4], 0.07)]);
    for (robot, rig) in [
        (Pose2::new(0.1, -0.2, 0.3), paper_rig()),
        (Pose2::new(-2.0, 1.0, -2.0), paper_rig()),
    ] {
        let scans = paper_scans(&scene, robot);
        let mut p = Perception::new(PerceptionParams::default(), &rig).unwrap();
        p.update(&scans, robot).unwrap();
        let fast = p.grid().unwrap();
        let mut full = OccupancyGrid::new(*fast.config(), [robot.x, robot.y]);
        let rays: Vec<Ray> = p.histogram().beams.iter().map(HistBeam::ray).collect();
        full.integrate([robot.x, robot.y], &rays);
        let (o, side) = full.window();
        let (mut touched, mut differ) = (0, 0);
        for y in 0..side as i64 {
            for x in 0..side as i64 {
                let c = [o[0] + x, o[1] + y];
                let (a, b) = (full.log_odds_at(c), fast.log_odds_at(c));
                touched += (a != 0.0) as usize;
                differ += (a != b) as usize;
                // Never an occupied cell in one and not in the other.
                assert_eq!(a > 0.0, b > 0.0, "cell {c:?}");
            }
        }
        assert!(touched > 5000, "{touched}");
        // Cells met only at a corner may differ.
        assert!(differ * 1000 <= touched, "{differ} of {touched}");
    }
}

#[test]
fn rep117_readings_never_mark_cells_occupied_nor_panic() {
    let specials = [
        f32::NAN,
        f32::INFINITY,
        0.0,
        -1.0,
        f32::NEG_INFINITY,
        0.01,
        8.0,
        9.5,
    ];
    let ranges: Vec<f32> = (0..361).map(|i| specials[i % specials.len()]).collect();
    let inc = 0.5f64.to_radians();
    let scan = LaserScan {
        laser: 0,
        timestamp: 0.0,
        angle_min: -std::f64::consts::FRAC_PI_2,
        angle_increment: inc,
        range_min: 0.02,
        range_max: 8.0,
        ranges,
    };
    let mut p = Perception::new(PerceptionParams::default(), &front_only()).unwrap();
    for k in 0..4 {
        // The last instants with range_min = 0 (and -0.0 for 0.01): a zero range is still
        // no obstacle.
        let mut scan = scan.clone();
        if k >= 2 {
            scan.range_min = 0.0;
            scan.ranges
                .iter_mut()
                .filter(|r| **r == 0.01)
                .for_each(|r| *r = -0.0);
        }
        p.update(std::slice::from_ref(&scan), Pose2::default())
            .unwrap();
        assert!(p.patterns().is_empty());
    }
    let grid = p.grid().unwrap();
    assert!(grid.hit_cells().is_empty());
    let (o, side) = grid.window();
    let mut free = 0;
    for y in 0..side as i64 {
        for x in 0..side as i64 {
            let l = grid.log_odds_at([o[0] + x, o[1] + y]);
            assert!(l <= 0.0, "cell occupied at {x} {y}");
            free += (l < 0.0) as usize;
        }
    }
    // The no-return beams (inf, 8.0, 9.5) still clear free space.
    assert!(free > 1000, "{free}");
}

#[test]
fn absurd_sizes_are_errors_not_huge_allocations() {
    // ICP buckets of 1e-12 m would need more buckets than memory holds.
    let tiny_icp = PerceptionParams {
        icp_max_correspondence_m: 1e-12,
        scan_matching: true,
        ..Default::default()
    };
    assert!(matches!(
        tiny_icp.check(),
        Err(PerceptionError::Param {
            field: "icp_max_correspondence_m",
            ..
        })
    ));
    // A 500 m grid of 5 mm cells is 10^5 cells a side.
    let huge_grid = PerceptionParams {
        grid_side_m: 500.0,
        cell_size_m: 0.005,
        ..Default::default()
    };
    assert!(matches!(
        huge_grid.check(),
        Err(PerceptionError::Param {
            field: "cell_size_m",
            ..
        })
    ));
    // The automatic size (twice the range) fails the same way at the first scan.
    let tiny_cells = PerceptionParams {
        cell_size_m: 0.005,
        ..Default::default()
    };
    let mut p = Perception::new(tiny_cells, &paper_rig()).unwrap();
    let mut scans = paper_scans(&Scene::hall(-3.0, -2.0, 5.0, 2.0), Pose2::default());
    for s in &mut scans {
        s.range_max = 100.0;
    }
    assert!(matches!(
        p.update(&scans, Pose2::default()),
        Err(PerceptionError::Param {
            field: "cell_size_m",
            ..
        })
    ));
}

#[test]
fn bad_input_is_a_typed_error_and_leaves_no_patterns() {
    let mut p = Perception::new(PerceptionParams::default(), &front_only()).unwrap();
    assert!(p.patterns().is_empty());
    assert_eq!(
        p.update(&[], Pose2::default()),
        Err(PerceptionError::NoScans)
    );
    let mut scan = front_scan(&hall_with_posts());
    p.update(std::slice::from_ref(&scan), Pose2::default())
        .unwrap();
    assert!(!p.patterns().is_empty());
    let good = scan.clone();
    scan.ranges.clear();
    assert_eq!(
        p.update(std::slice::from_ref(&scan), Pose2::default()),
        Err(PerceptionError::Scan {
            laser: 0,
            source: ScanError::Empty
        })
    );
    assert!(p.patterns().is_empty());
    let mut other = good.clone();
    other.laser = 3;
    assert!(matches!(
        p.update(&[other], Pose2::default()),
        Err(PerceptionError::UnknownLaser { laser: 3, rig: 1 })
    ));
    assert!(matches!(
        p.update(&[good.clone(), good.clone()], Pose2::default()),
        Err(PerceptionError::DuplicateLaser { laser: 0 })
    ));
    assert!(matches!(
        p.update(std::slice::from_ref(&good), Pose2::new(f64::NAN, 0.0, 0.0)),
        Err(PerceptionError::BadOdometry(_))
    ));
    let mut bad = good.clone();
    bad.angle_increment = 0.0;
    assert!(matches!(
        p.update(&[bad], Pose2::default()),
        Err(PerceptionError::Scan { .. })
    ));
    assert_eq!(
        Perception::new(PerceptionParams::default(), &[]).err(),
        Some(PerceptionError::EmptyRig)
    );
    let bad_params = PerceptionParams {
        cell_size_m: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        bad_params.check(),
        Err(PerceptionError::Param {
            field: "cell_size_m",
            ..
        })
    ));
    let bad_params = PerceptionParams {
        t_before: 0,
        ..Default::default()
    };
    assert!(matches!(
        Perception::new(bad_params, &front_only()),
        Err(PerceptionError::Param {
            field: "t_before",
            ..
        })
    ));
}

#[test]
fn a_270_degree_laser_of_768_beams_works() {
    let mount = LaserMount {
        x: 0.85,
        y: 0.24,
        yaw: 42.1f64.to_radians(),
        height: 0.3,
    };
    let mut scene = Scene::corridor();
    scene.circles.push(([3.0, 0.0], 0.07));
    let inc = 270f64.to_radians() / 767.0;
    let mut p = Perception::new(PerceptionParams::default(), &[mount]).unwrap();
    for k in 0..3 {
        let robot = Pose2::new(0.05 * k as f64, 0.0, -0.5);
        let scan = scene.scan(0, &mount, robot, -135f64.to_radians(), inc, 768, 11.0);
        p.update(&[scan], robot).unwrap();
    }
    assert!(!p.histogram().circular);
    let pats = p.patterns();
    let leg = pats
        .iter()
        .find(|q| (q.odom_xy[0] - 2.95).abs() < 0.1 && q.odom_xy[1].abs() < 0.1)
        .expect("the leg is a minimum");
    assert!(leg.beam_ids.iter().all(|b| b.laser == 0 && b.beam < 768));
    assert_eq!(leg.instants, 2);
    // laser_xy is the leg seen from the laser.
    let lp = Pose2::new(0.1, 0.0, -0.5).compose(&mount.pose());
    let back = lp.transform_point(leg.laser_xy);
    assert!((back[0] - leg.odom_xy[0]).abs() < 1e-9 && (back[1] - leg.odom_xy[1]).abs() < 1e-9);
}

#[test]
fn scan_matching_corrects_drifting_odometry() {
    let scene = Scene::corridor();
    let run = |matching: bool| {
        let params = PerceptionParams {
            scan_matching: matching,
            ..Default::default()
        };
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        let mut odom = Pose2::default();
        let mut truth = Pose2::default();
        for _ in 0..30 {
            let step = Pose2::new(0.08, 0.0, 0.01);
            truth = truth.compose(&step);
            // Odometry over-reads distance by 5 % and turns 0.4 degrees too much per step.
            odom = odom.compose(&Pose2::new(0.084, 0.002, 0.01 + 0.4f64.to_radians()));
            p.update(&paper_scans(&scene, truth), odom).unwrap();
        }
        let e = p.pose();
        (
            (e.x - truth.x).hypot(e.y - truth.y),
            normalize(e.theta - truth.theta),
        )
    };
    fn normalize(a: f64) -> f64 {
        crate::scan::normalize_angle(a).abs().to_degrees()
    }
    let (d_odom, a_odom) = run(false);
    let (d_icp, a_icp) = run(true);
    assert!(d_odom > 0.2 && a_odom > 10.0, "{d_odom} {a_odom}");
    // Matching each scan to the previous one leaves a small drift of its own.
    assert!(d_icp < 0.03 && a_icp < 0.5, "{d_icp} {a_icp}");
}

/// Without odometry (the pose never changes), a robot speeding up down the corridor is
/// followed by scan matching when each pose is predicted by the last matched motion (the
/// matcher finds only the change of speed); with the "still" prediction it must find the
/// whole motion every scan, and once a step exceeds the correction limit it loses the robot.
#[test]
fn constant_velocity_prediction_follows_a_robot_without_odometry() {
    let scene = Scene::corridor();
    let run = |constant_velocity: bool| {
        let params = PerceptionParams {
            scan_matching: true,
            constant_velocity,
            icp_prior_weight: 0.0,
            icp_max_correction_m: 0.2,
            ..Default::default()
        };
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        let mut truth = Pose2::default();
        for k in 0..30 {
            // 0.05 m per scan, 0.01 m faster every scan: 0.34 m at the end.
            truth = truth.compose(&Pose2::new(0.05 + 0.01 * k as f64, 0.0, 0.005));
            p.update(&paper_scans(&scene, truth), Pose2::default())
                .unwrap();
        }
        let e = p.pose();
        (e.x - truth.x).hypot(e.y - truth.y)
    };
    let still = run(false);
    let moving = run(true);
    assert!(still > 1.0, "the still prediction kept up: {still} m");
    assert!(moving < 0.1, "constant velocity fell behind: {moving} m");
}

#[test]
fn a_scan_that_repeats_the_key_scan_keeps_the_pose_without_matching() {
    // Scan matching with the odometry fixed, a person walking in front of a still laser in
    // a corridor: every scan repeats the key scan's background beam for beam, so the pose
    // stays exactly where it was and ICP never runs. With the test off, ICP matches each scan
    // and its pose is no longer exactly the start. Once the laser really moves 0.3 m the
    // background changes and ICP runs again.
    let scene = |person_x: f64| {
        let mut s = Scene::corridor();
        s.circles.push(([person_x, 0.5], 0.06));
        s
    };
    let run = |icp_unmoved_share: f64| {
        let params = PerceptionParams {
            scan_matching: true,
            icp_unmoved_share,
            ..Default::default()
        };
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        let mut matched = 0;
        for k in 0..10 {
            let s = scene(1.0 + 0.12 * k as f64);
            p.update(&paper_scans(&s, Pose2::default()), Pose2::default())
                .unwrap();
            matched += p.last_icp().is_some() as usize;
        }
        (p, matched)
    };
    let (mut kept, matched) = run(0.8);
    assert_eq!(matched, 0);
    assert_eq!(kept.pose(), Pose2::default());
    let (_, matched) = run(0.0);
    assert_eq!(matched, 9, "every scan after the first is matched");
    let moved = Pose2::new(0.3, 0.0, 0.0);
    kept.update(&paper_scans(&scene(2.2), moved), Pose2::default())
        .unwrap();
    assert!(kept.last_icp().is_some(), "a moved laser is matched");
    let bad = PerceptionParams {
        icp_unmoved_share: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        bad.check(),
        Err(PerceptionError::Param {
            field: "icp_unmoved_share",
            ..
        })
    ));
}

#[test]
fn params_round_trip_and_reject_unknown_keys() {
    let p = PerceptionParams::default();
    let s = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<PerceptionParams>(&s).unwrap(), p);
    let partial: PerceptionParams = serde_json::from_str(r#"{"t_before": 4}"#).unwrap();
    assert_eq!(partial.t_before, 4);
    assert_eq!(partial.n_max, 5);
    assert!(serde_json::from_str::<PerceptionParams>(r#"{"t_befor": 4}"#).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn any_readings_give_well_formed_patterns(
        ranges in proptest::collection::vec(
            prop_oneof![
                4 => 0.0f32..9.0,
                1 => Just(f32::NAN),
                1 => Just(f32::INFINITY),
                1 => Just(-1.0f32),
            ],
            722,
        ),
        x in -50.0f64..50.0, y in -50.0f64..50.0, th in -4.0f64..4.0,
    ) {
        let inc = 0.5f64.to_radians();
        let mk = |l: usize, r: &[f32]| LaserScan {
            laser: l, timestamp: 0.0, angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: inc, range_min: 0.02, range_max: 8.0, ranges: r.to_vec(),
        };
        let params = PerceptionParams { t_before: 3, n_max: 2, ..Default::default() };
        let mut p = Perception::new(params, &paper_rig()).unwrap();
        for k in 0..3 {
            let odom = Pose2::new(x + 0.1 * k as f64, y, th);
            p.update(&[mk(1, &ranges[361..]), mk(0, &ranges[..361])], odom).unwrap();
            for q in p.patterns() {
                prop_assert_eq!(q.beams as usize, q.beam_ids.len());
                prop_assert!(q.gap > 0.0);
                prop_assert!(q.instants <= k && q.instants <= 3);
                prop_assert_eq!(q.p_new.len(), 3 * 3 * q.n_cells);
                prop_assert!(q.p_new.iter().all(|v| (0.0..=1.0).contains(v)));
                // beam_ids name the position in the slice given: rear first here.
                let given = [&ranges[361..], &ranges[..361]];
                for b in &q.beam_ids {
                    let r = given[b.laser as usize][b.beam as usize];
                    prop_assert!(r.is_finite() && (0.02..8.0).contains(&r));
                }
            }
        }
    }
}
