//! criterion bench of the perception front end (issue 3): the grid update for two 361-beam
//! scans at 8 m range, `P_new` for one scan's patterns, ICP for one scan pair, and the whole
//! per-scan front end (merge, grid, segmentation, `P_new`), on the paper's rig and on one
//! 270-degree laser of 768 beams at 11 m (the real recording's geometry).
//!
//! Data: a 20 x 10 m hall with posts and eight people's legs (16 circles) moving between
//! frames, the robot driving at 0.21 m/s; 64 frames built outside the timed closures and
//! cycled. Target: the front end at >= 5,000 scan pairs per second on one core (200 us).
//!
//! Measured 2026-12-14 on the shared 2-core Xeon (criterion means, machine otherwise idle):
//! update 120 us, patterns 33 us, `P_new` alone 28 us, front end 169 us on the paper's rig
//! (~5,900 pairs/s per core) and 163 us on the real rig; ICP 482 us. The first version: update
//! 222 us, patterns 54 us, front end 317 us (~3,200 pairs/s). What took it there: the toroidal
//! seam moved away from the frame's origin (rays near the robot no longer take the masked
//! path), an integer traversal with branch-free free updates (select hints where the compiler
//! made jumps), no update at all of cells at the free clamp, fan starts that use a cell's width
//! across the beams, and `P_new` in fixed point (i16 window minima, a sigmoid table, one walk
//! down a cell's changes with no division).
//!
//! `cargo bench -p qftr-bench --bench perception -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use qftr_core::grid::{OccupancyGrid, Ray};
use qftr_core::icp::{IcpParams, IcpReference, align};
use qftr_core::perception::{Perception, PerceptionParams};
use qftr_core::pnew::{PnewScratch, pnew_block};
// `scan` by name too: the shared synthetic scene below reads its types as `crate::scan::*`.
use qftr_core::scan::{self, LaserMount, LaserScan, Pose2};
use qftr_core::segment::{HistBeam, Histogram};
use std::hint::black_box;
use synthetic::{Scene, paper_rig, paper_scans};

/// The synthetic scenes of core's tests (test-only there, not library API), shared by path.
#[allow(dead_code)]
#[path = "../../core/src/perception/synthetic.rs"]
mod synthetic;

const FRAMES: usize = 64;

/// The hall at frame `k`: walls, posts, and legs walking on circles around the robot.
fn scene(k: usize) -> Scene {
    let mut s = Scene::hall(-10.0, -5.0, 10.0, 5.0);
    s.circles
        .extend([([3.0, 2.0], 0.05), ([-4.0, -2.5], 0.1), ([6.0, -3.0], 0.2)]);
    for person in 0..8 {
        let phase = person as f64 * 0.785 + k as f64 * 0.02;
        let radius = 1.5 + 0.5 * person as f64;
        let c = [radius * phase.cos(), radius * phase.sin()];
        let swing = 0.12 * ((k as f64) * 0.9 + person as f64).sin();
        let dir = [-phase.sin(), phase.cos()];
        for leg in [-1.0, 1.0] {
            let off = [c[0] + leg * swing * dir[0], c[1] + leg * swing * dir[1]];
            s.circles.push((
                [off[0] - leg * 0.1 * dir[1], off[1] + leg * 0.1 * dir[0]],
                0.06,
            ));
        }
    }
    s
}

fn robot(k: usize) -> Pose2 {
    Pose2::new(-1.0 + 0.021 * k as f64, 0.3, 0.05)
}

fn paper_frames() -> Vec<(Vec<LaserScan>, Pose2)> {
    (0..FRAMES)
        .map(|k| (paper_scans(&scene(k), robot(k)), robot(k)))
        .collect()
}

fn real_rig() -> Vec<LaserMount> {
    vec![LaserMount {
        x: 0.85,
        y: 0.24,
        yaw: 42.1f64.to_radians(),
        height: 0.3,
    }]
}

fn real_frames() -> Vec<(Vec<LaserScan>, Pose2)> {
    let mount = real_rig()[0];
    let inc = 270f64.to_radians() / 767.0;
    (0..FRAMES)
        .map(|k| {
            let scan = scene(k).scan(0, &mount, robot(k), -135f64.to_radians(), inc, 768, 11.0);
            (vec![scan], robot(k))
        })
        .collect()
}

/// A pipeline that has seen `warm` frames (history full).
fn warmed(
    params: &PerceptionParams,
    rig: &[LaserMount],
    frames: &[(Vec<LaserScan>, Pose2)],
    warm: usize,
) -> Perception {
    let mut p = Perception::new(params.clone(), rig).expect("valid settings");
    for (scans, odom) in frames.iter().cycle().take(warm) {
        p.update(scans, *odom).expect("valid scans");
    }
    p
}

fn perception(c: &mut Criterion) {
    let params = PerceptionParams::default();
    let frames = paper_frames();
    let rig = paper_rig();
    let mut group = c.benchmark_group("perception");

    // Grid update: merge both scans, rays from the fan starts, integrate (what `update` does).
    let mut p = warmed(&params, &rig, &frames, 20);
    let mut k = 0;
    group.bench_function("update/beams=722-range_m=8-cell_m=0.05", |b| {
        b.iter(|| {
            let (scans, odom) = &frames[k % FRAMES];
            k += 1;
            p.update(black_box(scans), *odom).expect("valid scans")
        })
    });
    // The grid alone with every beam traced from the laser (no fan starts), for comparison.
    let rays: Vec<Vec<Ray>> = frames
        .iter()
        .map(|(scans, pose)| {
            Histogram::merge(scans, &rig, *pose)
                .beams
                .iter()
                .map(HistBeam::ray)
                .collect()
        })
        .collect();
    let cfg = *p.grid().expect("updated").config();
    let mut grid = OccupancyGrid::new(cfg, [frames[0].1.x, frames[0].1.y]);
    let mut k = 0;
    group.bench_function("integrate-full-rays/beams=722-range_m=8-cell_m=0.05", |b| {
        b.iter(|| {
            let (_, pose) = &frames[k % FRAMES];
            grid.integrate([pose.x, pose.y], black_box(&rays[k % FRAMES]));
            k += 1;
        })
    });

    // P_new for one scan's patterns (segmentation included), history full.
    let mut p = warmed(&params, &rig, &frames, 20);
    let n_patterns = p.patterns().len();
    group.bench_function(
        format!("patterns/patterns={n_patterns}-n_max=5-t_before=10"),
        |b| b.iter(|| black_box(p.patterns())),
    );
    // P_new alone for the same cells.
    let grid_w = p.grid().expect("updated").clone();
    let cells: Vec<Vec<[i64; 2]>> = p
        .patterns()
        .iter()
        .map(|q| {
            let mut cs: Vec<[i64; 2]> = Vec::new();
            for id in &q.beam_ids {
                let b = p
                    .histogram()
                    .beams
                    .iter()
                    .find(|b| b.id == *id)
                    .expect("beam");
                let c = grid_w.cell_of(b.end);
                if !cs.contains(&c) {
                    cs.push(c);
                }
            }
            cs
        })
        .collect();
    let total: usize = cells.iter().map(Vec::len).sum();
    let mut scratch = PnewScratch::default();
    group.bench_function(
        format!("pnew/patterns={n_patterns}-cells={total}-n_max=5-t_before=10"),
        |b| {
            b.iter(|| {
                for cs in &cells {
                    black_box(pnew_block(&grid_w, cs, 5, 10, &mut scratch));
                }
            })
        },
    );

    // ICP for one scan pair: frame 1 against frame 0, odometry off by 0.2 m and 3 degrees.
    let ends = |k: usize| -> Vec<[f64; 2]> {
        Histogram::merge(&frames[k].0, &rig, frames[k].1)
            .beams
            .iter()
            .filter(|b| b.hit)
            .map(|b| b.end)
            .collect()
    };
    let icp = IcpParams::default();
    let reference = IcpReference::new(&ends(0), icp.max_correspondence_m, icp.normal_neighbour_m);
    let truth = frames[1].1;
    let current: Vec<[f64; 2]> = ends(1)
        .iter()
        .map(|&p| truth.inverse_transform_point(p))
        .collect();
    let guess = Pose2::new(truth.x + 0.2, truth.y, truth.theta + 3f64.to_radians());
    group.bench_function(
        format!("icp/points={}-offset=0.2m-3deg", current.len()),
        |b| b.iter(|| align(black_box(&reference), black_box(&current), guess, &icp)),
    );

    // The whole per-scan front end: update (merge, grid) + patterns (segmentation, P_new).
    for (name, rig, frames) in [
        (
            "front-end/rig=paper-beams=2x361-range_m=8",
            rig.clone(),
            frames.clone(),
        ),
        (
            "front-end/rig=real-beams=768-range_m=11",
            real_rig(),
            real_frames(),
        ),
    ] {
        let mut p = warmed(&params, &rig, &frames, 20);
        let mut k = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                let (scans, odom) = &frames[k % FRAMES];
                p.update(scans, *odom).expect("valid scans");
                k += 1;
                black_box(p.patterns())
            })
        });
    }
    let sm = PerceptionParams {
        scan_matching: true,
        ..params.clone()
    };
    let mut p = warmed(&sm, &rig, &frames, 20);
    let mut k = 0;
    group.bench_function(
        "front-end/rig=paper-beams=2x361-range_m=8-scan_matching",
        |b| {
            b.iter(|| {
                let (scans, odom) = &frames[k % FRAMES];
                p.update(scans, *odom).expect("valid scans");
                k += 1;
                black_box(p.patterns())
            })
        },
    );
    group.finish();
}

criterion_group!(benches, perception);
criterion_main!(benches);
