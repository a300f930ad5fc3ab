//! How far a simulation is from a real recording: raw-scan statistics of both, no
//! annotations used (`qftr realism`).
//!
//! Every statistic is a sample (one value per moving scan, per blob, per pattern or per scan
//! pair) computed the same way on the recording and on the simulation; the distance of the
//! two samples is the two-sample Kolmogorov-Smirnov statistic (largest gap between the
//! empirical CDFs, in [0, 1]), and the summary is the mean distance over the statistics.
//! `inputs` is the same mean over [`INPUT_STATS`], what the detector itself reads (the
//! minima's gap and newness): a perception setting for which it is large makes the
//! simulation's verdict on that setting untrustworthy for this robot, however well the scans
//! themselves match.
//!
//! - `no_return`, `invalid`: per scan, the share of beams with no return (at or beyond
//!   `range_max`) and of invalid readings (below `range_min`, REP 117).
//! - `surface_gaps`: per scan, how many runs of at most [`SURFACE_GAP_MAX_BEAMS`] no-returns
//!   lie inside a surface: between two hits within 5.5 m whose ranges differ by less than
//!   [`SURFACE_GAP_JUMP_M`] (a wall or an object that dropped out for a beam or a few).
//! - `error_runs`, `error_beams`, `error_beside_hits`: a scanner's error values (readings in
//!   `[0, range_min)`, see [`qftr_core::scan::ErrorValues`]) in runs that do not reach an end of
//!   the field of view (those are the robot's body): per scan, how many such runs, the share of
//!   beams in them, and how many of their ends border a hit (a leg with error values either side
//!   of it, as a scanner that reports no echo as an error value shows).
//! - `rehit_k1`, `rehit_k4`: per scan, the share of its end points within 5.5 m whose 0.1 m
//!   cell (or a neighbour) is hit again 1 and 4 scans later, by odometry.
//! - `blob_new_1s`: per blob (a leg-sized run of end points within 5.5 m, 0.05-0.5 m wide),
//!   the share of its points whose cells were not hit by the scan of 1 s earlier.
//! - `blobs_per_scan`, `blob_width_m`, `blob_beams`, `blob_range_m`: the blobs themselves.
//! - `minimum_gap_m`, `pattern_pnew`: per local minimum of the detector's front end (the
//!   scenario's perception), its gap and its `P_new` (Eq. 2, `n_neighbors` 0, the oldest
//!   `t_b`), averaged over its cells.
//! - `structure_pnew`: per local minimum on structure (its centre's cell, or a neighbour, was
//!   hit by at least 60 % of the scans between 2 s and 1 s before: a wall, a post, a person
//!   standing), its newness as a rule sees it: the largest over `t_b` of its `P_new`
//!   (`n_neighbors` 2) averaged over its cells. A real scanner's intermittent returns make
//!   structure read new; this is how much.
//! - `turn_rate_dps`: per moving scan, how fast the odometry turned since the scan before,
//!   degrees per second.
//! - `odom_error_k5_m`, `icp_heading_k5_deg`: per scan pair 5 apart, how far and how much
//!   scan matching (ICP, `qftr_core::icp`) moves the odometry's relative pose.
//! - `mover_speed_mps`: how fast the things that move walk. A *mover* is a cluster of new
//!   blobs (at least 80 % of a blob's points new, as in `blob_new_1s`; blobs whose centres are
//!   within 0.5 m are one mover, at their mean, in the odometry frame). Each mover of a moving
//!   scan is paired with its mutual nearest mover 0.5 s later within 1.5 m; the sample is the
//!   pair's distance over the time, when at least [`MOVER_MIN_MPS`]. People dominate it (a
//!   leg pair's centre moves with the walker); mismatched pairs add the rest.

use std::collections::{BTreeMap, HashSet, VecDeque};
use std::path::Path;

use plotters::prelude::*;
use qftr_core::features::dist;
use qftr_core::icp::{self, IcpParams, IcpReference};
use qftr_core::perception::{Perception, PerceptionParams};
use qftr_core::scan::{LaserMount, LaserScan, Pose2, Reading, classify_range, is_error_value};
use serde::Serialize;

use crate::atomic::produce_atomic;
use crate::plots::{PlotError, draw_err, flatten, font};

/// Range within which end points count (the recording's people are within it), metres.
pub const NEAR_M: f64 = 5.5;
/// Cell side of the re-hit and newness tests, metres.
pub const CELL_M: f64 = 0.1;
/// Slowest mover that `mover_speed_mps` counts, m/s: slower pairs are mostly faint structure
/// read new twice at the same place (its share is `structure_pnew`'s business), not walkers.
pub const MOVER_MIN_MPS: f64 = 0.3;

/// A sequence of laser instants with odometry: a recording or a simulation of one.
pub struct ScanSequence {
    /// Each laser's mounting on the robot.
    pub rig: Vec<LaserMount>,
    /// The instants in time order: the scans taken then and the odometry pose.
    pub instants: Vec<(Vec<LaserScan>, Pose2)>,
}

/// The samples of every statistic, by name.
pub type Samples = BTreeMap<&'static str, Vec<f64>>;

/// One row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StatRow {
    /// The statistic's name.
    pub name: String,
    /// The recording's mean.
    pub real: f64,
    /// The simulation's mean.
    pub sim: f64,
    /// Two-sample Kolmogorov-Smirnov distance, in [0, 1].
    pub distance: f64,
    /// The recording's 90th percentile.
    pub real_p90: f64,
    /// The simulation's 90th percentile.
    pub sim_p90: f64,
    /// Sample sizes, recording and simulation.
    pub n: [usize; 2],
    /// Whether the row counts in `summary` (and `inputs`): not when the recording cannot show
    /// the statistic (see [`EGO_MOTION_STATS`]).
    pub in_summary: bool,
}

/// The comparison: `{"summary": D, "stats": [...]}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RealismReport {
    /// Mean distance over the statistics.
    pub summary: f64,
    /// Mean distance over [`INPUT_STATS`], the detector's own inputs.
    pub inputs: f64,
    /// One row per statistic.
    pub stats: Vec<StatRow>,
}

fn cell(p: [f64; 2]) -> (i64, i64) {
    (
        (p[0] / CELL_M).floor() as i64,
        (p[1] / CELL_M).floor() as i64,
    )
}

fn near_cell(set: &HashSet<(i64, i64)>, c: (i64, i64)) -> bool {
    (-1..=1).any(|dx| (-1..=1).any(|dy| set.contains(&(c.0 + dx, c.1 + dy))))
}

/// A scan's end points within [`NEAR_M`], with their beam index, laser frame and world frame.
struct Points {
    local: Vec<(usize, [f64; 2])>,
    world: Vec<[f64; 2]>,
}

fn points(scan: &LaserScan, laser_pose: Pose2) -> Points {
    let mut local = Vec::new();
    let mut world = Vec::new();
    for (i, &r) in scan.ranges.iter().enumerate() {
        if let Reading::Hit(r) = classify_range(r, scan.range_min, scan.range_max) {
            let r = f64::from(r);
            if r < NEAR_M {
                let a = scan.angle_min + i as f64 * scan.angle_increment;
                let l = [r * a.cos(), r * a.sin()];
                local.push((i, l));
                world.push(laser_pose.transform_point(l));
            }
        }
    }
    Points { local, world }
}

/// Leg-sized blobs of a scan: runs of consecutive beams within [`NEAR_M`] whose end points
/// are less than 0.1 m apart, 0.05-0.5 m from first to last point. Each blob as the indices
/// of its points in `pts.local`.
fn blobs(pts: &Points) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut run: Vec<usize> = Vec::new();
    let close = |a: usize, b: usize| {
        let (ia, pa) = pts.local[a];
        let (ib, pb) = pts.local[b];
        ib == ia + 1 && ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)).sqrt() < 0.1
    };
    let mut flush = |run: &mut Vec<usize>| {
        if run.len() >= 2 {
            let a = pts.local[run[0]].1;
            let b = pts.local[run[run.len() - 1]].1;
            let w = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            if (0.05..=0.5).contains(&w) {
                out.push(std::mem::take(run));
            }
        }
        run.clear();
    };
    for k in 0..pts.local.len() {
        if let Some(&last) = run.last()
            && !close(last, k)
        {
            flush(&mut run);
        }
        run.push(k);
    }
    flush(&mut run);
    out
}

/// The movers of a scan (see `mover_speed_mps`): its blobs with at least 80 % of their points
/// in cells not hit by the scan of 1 s earlier (`before`), clustered within 0.5 m (single
/// linkage on the blob centres), each at the mean of its blobs' centres, odometry frame.
fn movers_of(pts: &Points, before: &HashSet<(i64, i64)>) -> Vec<[f64; 2]> {
    let centres: Vec<[f64; 2]> = blobs(pts)
        .iter()
        .filter(|b| {
            let new = b
                .iter()
                .filter(|&&i| !near_cell(before, cell(pts.world[i])))
                .count();
            5 * new >= 4 * b.len()
        })
        .map(|b| {
            let (x, y) = b.iter().fold((0.0, 0.0), |(x, y), &i| {
                (x + pts.world[i][0], y + pts.world[i][1])
            });
            [x / b.len() as f64, y / b.len() as f64]
        })
        .collect();
    let mut cluster: Vec<usize> = (0..centres.len()).collect();
    for i in 0..centres.len() {
        for j in 0..i {
            if dist(centres[i], centres[j]) < 0.5 {
                let (a, b) = (cluster[i], cluster[j]);
                for c in &mut cluster {
                    if *c == a {
                        *c = b;
                    }
                }
            }
        }
    }
    let mut ids: Vec<usize> = cluster.clone();
    ids.sort_unstable();
    ids.dedup();
    ids.iter()
        .map(|&id| {
            let m: Vec<&[f64; 2]> = centres
                .iter()
                .zip(&cluster)
                .filter(|(_, c)| **c == id)
                .map(|(p, _)| p)
                .collect();
            let k = m.len() as f64;
            [
                m.iter().map(|p| p[0]).sum::<f64>() / k,
                m.iter().map(|p| p[1]).sum::<f64>() / k,
            ]
        })
        .collect()
}

/// Longest run of no-returns that [`surface_gaps`] counts, beams.
pub const SURFACE_GAP_MAX_BEAMS: usize = 5;
/// Largest range difference of the hits either side of a run that [`surface_gaps`] counts
/// (the run lies inside one surface), metres.
pub const SURFACE_GAP_JUMP_M: f32 = 0.3;

/// The runs of error values of one scan (readings in `[0, range_min)`) that reach neither end
/// of the field of view: `(runs, beams in them, run ends that border a hit)`.
pub fn inner_error_runs(ranges: &[f32], range_min: f32, range_max: f32) -> (usize, usize, usize) {
    let n = ranges.len();
    let is_error = |i: usize| is_error_value(ranges[i], range_min);
    let is_hit = |i: usize| {
        matches!(
            classify_range(ranges[i], range_min, range_max),
            Reading::Hit(_)
        )
    };
    let (mut runs, mut beams, mut beside) = (0, 0, 0);
    let mut i = 0;
    while i < n {
        if !is_error(i) {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && is_error(i) {
            i += 1;
        }
        if start > 0 && i < n {
            runs += 1;
            beams += i - start;
            beside += usize::from(is_hit(start - 1)) + usize::from(is_hit(i));
        }
    }
    (runs, beams, beside)
}

/// `surface_gaps` of one scan: the runs of 1 to [`SURFACE_GAP_MAX_BEAMS`] no-returns between
/// two hits within [`NEAR_M`] whose ranges differ by less than [`SURFACE_GAP_JUMP_M`]. An
/// invalid reading ends a run without counting it.
pub fn surface_gaps(ranges: &[f32], range_min: f32, range_max: f32) -> usize {
    let mut gaps = 0;
    // The last hit, and the no-returns since.
    let mut last: Option<f32> = None;
    let mut run = 0usize;
    for &r in ranges {
        match classify_range(r, range_min, range_max) {
            Reading::Hit(h) => {
                if let Some(a) = last
                    && (1..=SURFACE_GAP_MAX_BEAMS).contains(&run)
                    && (a - h).abs() < SURFACE_GAP_JUMP_M
                    && (a.max(h) as f64) < NEAR_M
                {
                    gaps += 1;
                }
                last = Some(h);
                run = 0;
            }
            Reading::NoReturn => run += 1,
            Reading::Invalid => {
                last = None;
                run = 0;
            }
        }
    }
    gaps
}

/// The distances of the mutual nearest neighbours of `a` in `b` within `gate` metres.
fn mover_speeds(a: &[[f64; 2]], b: &[[f64; 2]], gate: f64) -> Vec<f64> {
    let nearest = |p: [f64; 2], set: &[[f64; 2]]| {
        set.iter()
            .enumerate()
            .map(|(i, q)| (i, dist(p, *q)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
    };
    a.iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let (j, d) = nearest(*p, b)?;
            let (back, _) = nearest(b[j], a)?;
            (back == i && d <= gate).then_some(d)
        })
        .collect()
}

/// The end points, cells and movers of one scan, which [`statistics`] reads again a few scans
/// on (re-hits, newness, movers' speeds) or back (scan matching 5 scans before, structure 1-3 s
/// before).
struct ScanGeometry {
    pts: Option<Points>,
    cells: HashSet<(i64, i64)>,
    movers: Vec<[f64; 2]>,
}

/// [`ScanGeometry`] of the scans from `base` on, computed as [`statistics`] reaches them and
/// dropped once it is past them: a window of a few seconds, whatever the recording's length
/// (the whole of a ten-minute log of 1,081 beams at 40 Hz took 1.7 GB).
struct Window<'a> {
    rec: &'a ScanSequence,
    mount: LaserMount,
    one_s: usize,
    base: usize,
    scans: VecDeque<ScanGeometry>,
}

impl<'a> Window<'a> {
    fn new(rec: &'a ScanSequence, one_s: usize) -> Self {
        Window {
            rec,
            mount: rec.rig.first().copied().unwrap_or_default(),
            one_s,
            base: 0,
            scans: VecDeque::new(),
        }
    }

    /// Scan `k` of laser 0 at instant `k`.
    fn scan0(&self, k: usize) -> Option<&'a LaserScan> {
        self.rec.instants[k].0.iter().find(|s| s.laser == 0)
    }

    /// Scan `k`'s geometry (`k` within the window).
    fn at(&self, k: usize) -> &ScanGeometry {
        &self.scans[k - self.base]
    }

    /// Computes the scans up to `last` (which must be within the recording), keeping those from
    /// `first` on; a mover needs the cells of the scan 1 s before it, so `first` must reach at
    /// least `one_s` back from `last`.
    fn cover(&mut self, first: usize, last: usize) {
        while self.base + self.scans.len() <= last {
            let k = self.base + self.scans.len();
            let pose = self.rec.instants[k].1.compose(&self.mount.pose());
            let pts = self.scan0(k).map(|sc| points(sc, pose));
            let cells = pts
                .as_ref()
                .map_or_else(HashSet::new, |p| p.world.iter().map(|w| cell(*w)).collect());
            let movers = pts
                .as_ref()
                .filter(|_| k >= self.one_s)
                .map_or_else(Vec::new, |p| movers_of(p, &self.at(k - self.one_s).cells));
            self.scans.push_back(ScanGeometry { pts, cells, movers });
        }
        while self.base < first {
            self.scans.pop_front();
            self.base += 1;
        }
    }
}

/// Computes every statistic of `rec`; perception (for the minima's gaps and `P_new`) runs
/// with `params`. One pass over the scans, each statistic's samples in scan order.
pub fn statistics(rec: &ScanSequence, params: &PerceptionParams) -> Samples {
    let mut s: Samples = BTreeMap::new();
    let n = rec.instants.len();
    if n == 0 {
        return s;
    }
    // The scan period, for "1 s earlier".
    let span = rec.instants[n - 1]
        .0
        .first()
        .zip(rec.instants[0].0.first())
        .map_or(0.0, |(a, b)| a.timestamp - b.timestamp);
    let period = if n > 1 && span > 0.0 {
        span / (n - 1) as f64
    } else {
        0.1
    };
    let one_s = ((1.0 / period).round() as usize).max(1);
    // Moving instants: the odometry moved at least 0.1 m/s or turned 3 deg/s since the last.
    let moving: Vec<bool> = (0..n)
        .map(|k| {
            if k == 0 {
                return false;
            }
            let d = rec.instants[k - 1].1.inverse().compose(&rec.instants[k].1);
            d.x.hypot(d.y) / period > 0.1 || d.theta.abs() / period > 3f64.to_radians()
        })
        .collect();
    let use_all = moving.iter().filter(|m| **m).count() < 10;
    let counts = |k: usize| use_all || moving[k];

    // Laser 0 carries the scan statistics (the other lasers' would be pooled the same way).
    let half_s = ((0.5 / period).round() as usize).max(1);
    // How far the statistics of scan k look ahead (movers 0.5 s on, re-hits 4 scans on) and
    // back (structure 3 s before, scan matching 5 scans before, movers' cells 1 s before).
    let ahead = half_s.max(4);
    let back = (3 * one_s).max(5);
    let mut window = Window::new(rec, one_s);
    // The detector's front end: local minima, their gap and P_new.
    let mut perception = Perception::new(params.clone(), &rec.rig).ok();

    for k in 0..n {
        window.cover(k.saturating_sub(back), (k + ahead).min(n - 1));
        let at = |j: usize| window.at(j);
        if counts(k) && k + half_s < n {
            let dt = half_s as f64 * period;
            for v in mover_speeds(&at(k).movers, &at(k + half_s).movers, 1.5) {
                if v / dt >= MOVER_MIN_MPS {
                    s.entry("mover_speed_mps").or_default().push(v / dt);
                }
            }
        }

        'scan: {
            if !counts(k) {
                break 'scan;
            }
            let Some(sc) = window.scan0(k) else {
                break 'scan;
            };
            let beams = sc.ranges.len().max(1) as f64;
            let mut nr = 0usize;
            let mut inv = 0usize;
            for &r in &sc.ranges {
                match classify_range(r, sc.range_min, sc.range_max) {
                    Reading::NoReturn => nr += 1,
                    Reading::Invalid => inv += 1,
                    Reading::Hit(_) => {}
                }
            }
            s.entry("no_return").or_default().push(nr as f64 / beams);
            s.entry("surface_gaps").or_default().push(surface_gaps(
                &sc.ranges,
                sc.range_min,
                sc.range_max,
            ) as f64);
            if k > 0 {
                let turn = rec.instants[k - 1]
                    .1
                    .inverse()
                    .compose(&rec.instants[k].1)
                    .theta;
                s.entry("turn_rate_dps")
                    .or_default()
                    .push(turn.abs().to_degrees() / period);
            }
            s.entry("invalid").or_default().push(inv as f64 / beams);
            let (runs, in_runs, beside) = inner_error_runs(&sc.ranges, sc.range_min, sc.range_max);
            s.entry("error_runs").or_default().push(runs as f64);
            s.entry("error_beams")
                .or_default()
                .push(in_runs as f64 / beams);
            s.entry("error_beside_hits")
                .or_default()
                .push(beside as f64);
            let Some(p) = &at(k).pts else {
                break 'scan;
            };
            for (name, d) in [("rehit_k1", 1usize), ("rehit_k4", 4)] {
                if k + d < n && !p.world.is_empty() {
                    let later = &at(k + d).cells;
                    let hit = p
                        .world
                        .iter()
                        .filter(|w| near_cell(later, cell(**w)))
                        .count();
                    s.entry(name)
                        .or_default()
                        .push(hit as f64 / p.world.len() as f64);
                }
            }
            let bl = blobs(p);
            s.entry("blobs_per_scan").or_default().push(bl.len() as f64);
            for b in &bl {
                let a = p.local[b[0]].1;
                let z = p.local[b[b.len() - 1]].1;
                s.entry("blob_width_m")
                    .or_default()
                    .push(((a[0] - z[0]).powi(2) + (a[1] - z[1]).powi(2)).sqrt());
                s.entry("blob_beams").or_default().push(b.len() as f64);
                let c = b
                    .iter()
                    .map(|&i| p.local[i].1[0].hypot(p.local[i].1[1]))
                    .sum::<f64>()
                    / b.len() as f64;
                s.entry("blob_range_m").or_default().push(c);
                if k >= one_s {
                    let before = &at(k - one_s).cells;
                    let new = b
                        .iter()
                        .filter(|&&i| !near_cell(before, cell(p.world[i])))
                        .count();
                    s.entry("blob_new_1s")
                        .or_default()
                        .push(new as f64 / b.len() as f64);
                }
            }
            // Scan matching of this scan against the one 5 scans before.
            if k >= 5
                && let Some(prev) = &at(k - 5).pts
                && prev.world.len() >= 20
                && p.local.len() >= 20
            {
                let ip = IcpParams::default();
                let reference = IcpReference::new(&prev.world, 0.25, ip.normal_neighbour_m);
                // The current points in the robot's frame; the prediction is the odometry's
                // pose.
                let robot_pts: Vec<[f64; 2]> = p
                    .local
                    .iter()
                    .map(|(_, l)| window.mount.pose().transform_point(*l))
                    .collect();
                let predicted = rec.instants[k].1;
                if let Ok(r) = icp::align(&reference, &robot_pts, predicted, &ip)
                    && r.converged
                {
                    let d = predicted.inverse().compose(&r.pose);
                    s.entry("odom_error_k5_m").or_default().push(d.x.hypot(d.y));
                    s.entry("icp_heading_k5_deg")
                        .or_default()
                        .push(d.theta.abs().to_degrees());
                }
            }
        }

        let Some(perception) = perception.as_mut() else {
            continue;
        };
        let (scans, odom) = &rec.instants[k];
        if perception.update(scans, *odom).is_err() || !counts(k) {
            continue;
        }
        for pat in perception.patterns() {
            if pat.laser_xy[0].hypot(pat.laser_xy[1]) > NEAR_M {
                continue;
            }
            if k >= 3 * one_s && pat.instants > 0 && pat.n_max >= 2 {
                let c = cell(pat.odom_xy);
                let before = k - 3 * one_s..k - one_s;
                let seen = before.len() as f64;
                let hit = before.filter(|&j| near_cell(&at(j).cells, c)).count() as f64;
                if hit >= 0.3 * seen {
                    let view = pat.view(2);
                    let newness = (1..=pat.instants)
                        .map(|tb| {
                            let row = view.row(tb);
                            row.iter().map(|v| f64::from(*v)).sum::<f64>() / row.len().max(1) as f64
                        })
                        .fold(0.0, f64::max);
                    s.entry("structure_pnew").or_default().push(newness);
                }
            }
            s.entry("minimum_gap_m")
                .or_default()
                .push(f64::from(pat.gap));
            if pat.instants > 0 {
                let view = pat.view(0);
                let row = view.row(pat.instants);
                if !row.is_empty() {
                    let m = row.iter().map(|v| f64::from(*v)).sum::<f64>() / row.len() as f64;
                    s.entry("pattern_pnew").or_default().push(m);
                }
            }
        }
    }
    s
}

/// The two-sample Kolmogorov-Smirnov statistic: the largest gap between the empirical
/// distribution functions of `a` and `b` (1 when one of them is empty).
pub fn ks(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return 1.0;
    }
    let mut a: Vec<f64> = a.to_vec();
    let mut b: Vec<f64> = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// How far apart two samples lie when they do not overlap at all, where the KS distance
/// saturates at 1 and says nothing more: the distance of their means in units of the sum of
/// their standard deviations, `d`, squashed to `d / (1 + d)` in `[0, 1)`. 0 when the samples
/// overlap (KS below 1) or either is empty; 1 for two different constants. Approaching the
/// recording, the separation falls, and it drops to 0 as the samples come to overlap, so that
/// `ks + separation` ([`search_distance`]) falls all the way in.
pub fn separation(a: &[f64], b: &[f64]) -> f64 {
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(*x), hi.max(*x))
            })
    };
    let ((a_lo, a_hi), (b_lo, b_hi)) = (range(a), range(b));
    // Wholly apart (the KS distance 1) exactly when one's largest is below the other's least.
    if a.is_empty() || b.is_empty() || !(a_hi < b_lo || b_hi < a_lo) {
        return 0.0;
    }
    let sd = |v: &[f64], m: f64| {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let (ma, mb) = (mean(a), mean(b));
    let spread = sd(a, ma) + sd(b, mb);
    if spread <= 0.0 {
        return 1.0;
    }
    let d = (ma - mb).abs() / spread;
    d / (1.0 + d)
}

/// The distance a search minimises (`qftr calibrate`): the summary plus the mean
/// [`separation`] over the same statistics. It equals the summary wherever every statistic's
/// samples overlap; where one's do not, its KS is stuck at 1 however far the simulation
/// lies, and the separation gives the search a slope back towards the recording.
pub fn search_distance(real: &Samples, sim: &Samples, report: &RealismReport) -> f64 {
    let empty = Vec::new();
    let seps: Vec<f64> = report
        .stats
        .iter()
        .filter(|s| s.in_summary)
        .map(|s| {
            let name = s.name.as_str();
            separation(
                real.get(name).unwrap_or(&empty),
                sim.get(name).unwrap_or(&empty),
            )
        })
        .collect();
    report.summary + mean(&seps)
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The `q`-quantile (nearest rank) of `v`, 0 for an empty sample.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let i = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    s[i]
}

/// The names of the statistics, in report order.
pub const STATS: [&str; 21] = [
    "no_return",
    "surface_gaps",
    "invalid",
    "error_runs",
    "error_beams",
    "error_beside_hits",
    "rehit_k1",
    "rehit_k4",
    "blob_new_1s",
    "blobs_per_scan",
    "blob_width_m",
    "blob_beams",
    "blob_range_m",
    "minimum_gap_m",
    "pattern_pnew",
    "structure_pnew",
    "odom_error_k5_m",
    "icp_heading_k5_deg",
    "turn_rate_dps",
    "mover_speed_mps",
    "moving_scans",
];

/// The statistics of the detector's own inputs under the scenario's perception settings.
pub const INPUT_STATS: [&str; 3] = ["minimum_gap_m", "pattern_pnew", "structure_pnew"];

/// The statistics of the robot's own motion and odometry. A recording without odometry cannot
/// show them: its ego-motion is scan matching's estimate (a still scanner's matcher jitters a
/// few tenths of a degree a second where the robot stands), so they are reported but left out
/// of the summary of such a recording ([`compare_observed`]).
pub const EGO_MOTION_STATS: [&str; 3] = ["odom_error_k5_m", "icp_heading_k5_deg", "turn_rate_dps"];

/// Compares the samples of a recording and a simulation.
pub fn compare(real: &Samples, sim: &Samples) -> RealismReport {
    compare_observed(real, sim, &[])
}

/// [`compare`] with the statistics `unobserved` (which the recording cannot show) reported but
/// left out of the summary and of `inputs`.
pub fn compare_observed(real: &Samples, sim: &Samples, unobserved: &[&str]) -> RealismReport {
    let empty = Vec::new();
    let stats: Vec<StatRow> = STATS
        .iter()
        .filter(|n| **n != "moving_scans")
        .map(|name| {
            let a = real.get(name).unwrap_or(&empty);
            let b = sim.get(name).unwrap_or(&empty);
            StatRow {
                name: (*name).to_string(),
                real: mean(a),
                sim: mean(b),
                distance: ks(a, b),
                real_p90: quantile(a, 0.9),
                sim_p90: quantile(b, 0.9),
                n: [a.len(), b.len()],
                in_summary: !unobserved.contains(name),
            }
        })
        .collect();
    let summary = mean(
        &stats
            .iter()
            .filter(|s| s.in_summary)
            .map(|s| s.distance)
            .collect::<Vec<_>>(),
    );
    let inputs = mean(
        &stats
            .iter()
            .filter(|s| s.in_summary && INPUT_STATS.contains(&s.name.as_str()))
            .map(|s| s.distance)
            .collect::<Vec<_>>(),
    );
    RealismReport {
        summary,
        inputs,
        stats,
    }
}

/// The bar colour of a simulation in the histograms (orange).
pub const SIM_COLOR: RGBColor = RGBColor(230, 120, 20);

/// Draws one histogram panel per row of `rows` into `panels` (in order): the recording's
/// sample (blue) beside each of `sims` (their colours), bars side by side in 20 bins from the
/// smallest value to the 99th percentile of all, each sample's shares; `caption` titles a
/// panel. Errors name `path`.
pub fn histogram_panels<DB: DrawingBackend>(
    path: &Path,
    panels: &[DrawingArea<DB, plotters::coord::Shift>],
    rows: &[StatRow],
    real: &Samples,
    sims: &[(&Samples, RGBColor)],
    caption: &dyn Fn(&StatRow) -> String,
) -> Result<(), PlotError> {
    let empty = Vec::new();
    for (row, area) in rows.iter().zip(panels.iter()) {
        let a = real.get(row.name.as_str()).unwrap_or(&empty);
        let series: Vec<(&Vec<f64>, RGBColor)> = std::iter::once((a, BLUE))
            .chain(
                sims.iter()
                    .map(|(s, c)| (s.get(row.name.as_str()).unwrap_or(&empty), *c)),
            )
            .collect();
        let all: Vec<f64> = series.iter().flat_map(|(v, _)| v.iter().copied()).collect();
        let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = quantile(&all, 0.99);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (0.0, 1.0)
        };
        let bins = 20usize;
        let w = (hi - lo) / bins as f64;
        let hist = |v: &[f64]| -> Vec<f64> {
            let mut h = vec![0.0; bins];
            for x in v {
                let i = (((x - lo) / w).floor().max(0.0) as usize).min(bins - 1);
                h[i] += 1.0;
            }
            let n = v.len().max(1) as f64;
            h.iter().map(|c| c / n).collect()
        };
        let hists: Vec<(Vec<f64>, RGBColor)> = series.iter().map(|(v, c)| (hist(v), *c)).collect();
        let top = hists
            .iter()
            .flat_map(|(h, _)| h.iter().copied())
            .fold(0.0f64, f64::max)
            .max(1e-3)
            * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(caption(row), ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(25)
            .y_label_area_size(35)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_labels(4)
            .y_labels(3)
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let k = hists.len() as f64;
        for (j, (h, color)) in hists.iter().enumerate() {
            let off = j as f64 / k;
            chart
                .draw_series(h.iter().enumerate().map(|(i, v)| {
                    let x0 = lo + (i as f64 + off) * w;
                    Rectangle::new([(x0, 0.0), (x0 + w / k, *v)], color.mix(0.8).filled())
                }))
                .map_err(|e| draw_err(path, e))?;
        }
    }
    Ok(())
}

/// Histograms of every statistic, recording (blue) beside simulation (orange), one panel per
/// statistic, written to `path` (PNG).
pub fn realism_png(
    path: &Path,
    report: &RealismReport,
    real: &Samples,
    sim: &Samples,
) -> Result<(), PlotError> {
    font()?;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1500, 1300)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let panels = root.split_evenly((4, 5));
        histogram_panels(
            path,
            &panels,
            &report.stats,
            real,
            &[(sim, SIM_COLOR)],
            &|row| format!("{} (KS {:.2})", row.name, row.distance),
        )?;
        if let Some(area) = panels.get(report.stats.len()) {
            let style = ("sans-serif", 18).into_font();
            for (i, line) in [
                "blue: recording".to_string(),
                "orange: simulation".to_string(),
                format!("summary distance {:.3}", report.summary),
            ]
            .iter()
            .enumerate()
            {
                area.draw(&Text::new(
                    line.clone(),
                    (20, 40 + 30 * i as i32),
                    style.clone(),
                ))
                .map_err(|e| draw_err(path, e))?;
            }
        }
        root.present().map_err(|e| draw_err(path, e))
    })
    .map_err(flatten)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_error_runs_by_hand() {
        // Beams 0-1: a run at the start (the robot's body, not counted); beam 3: one error value
        // between two hits (2 ends beside hits); beams 5-6: two zeros between a hit and a no
        // return (1 end beside a hit); the last beam: a run at the end, not counted.
        let inf = f32::INFINITY;
        let r = [0.0, 0.0, 2.0, 0.01, 2.1, 0.0, 0.0, inf, 3.0, 0.0];
        assert_eq!(inner_error_runs(&r, 0.03, 10.0), (2, 3, 3));
        assert_eq!(
            inner_error_runs(&[1.0, f32::NAN, 1.0], 0.03, 10.0),
            (0, 0, 0)
        );
    }

    #[test]
    fn surface_gaps_count_short_dropouts_inside_a_surface() {
        let inf = f32::INFINITY;
        // range_max 10: 10.0 and inf are no-returns, 0.01 (< range_min) is invalid.
        let r = [
            2.0, inf, 2.1, // one beam inside a surface: counted
            2.1, inf, inf, 10.0, 2.2, // three: counted
            3.0, inf, 4.0, // a 1 m jump: an edge, not counted
            4.0, inf, inf, inf, inf, inf, inf, 4.0, // six beams: too long
            4.0, inf, 0.01, inf, 4.0, // an invalid reading ends the run
            5.4, inf, 5.6, // beyond 5.5 m: not counted
        ];
        assert_eq!(surface_gaps(&r, 0.03, 10.0), 2);
        // Leading and trailing no-returns have a hit on one side only.
        assert_eq!(surface_gaps(&[inf, 2.0, 2.0, inf], 0.03, 10.0), 0);
        assert_eq!(surface_gaps(&[], 0.03, 10.0), 0);
    }

    #[test]
    fn separation_of_hand_made_samples() {
        // {1,2} (mean 1.5, sd 0.5) against {4,6} (mean 5, sd 1): d = 3.5 / 1.5, d / (1 + d) = 0.7.
        assert!((separation(&[1.0, 2.0], &[4.0, 6.0]) - 0.7).abs() < 1e-12);
        assert!((separation(&[4.0, 6.0], &[1.0, 2.0]) - 0.7).abs() < 1e-12);
        // Overlapping or touching samples (KS below 1): 0.
        assert_eq!(separation(&[1.0, 3.0], &[2.0, 4.0]), 0.0);
        assert_eq!(separation(&[1.0, 2.0], &[2.0, 4.0]), 0.0);
        assert_eq!(separation(&[], &[2.0]), 0.0);
        // Two different constants: 1.
        assert_eq!(separation(&[1.0, 1.0], &[2.0]), 1.0);
    }

    proptest::proptest! {
        #[test]
        fn separation_is_positive_exactly_where_ks_saturates(
            a in proptest::collection::vec(0i32..20, 1..8),
            b in proptest::collection::vec(0i32..20, 1..8),
        ) {
            let a: Vec<f64> = a.into_iter().map(f64::from).collect();
            let b: Vec<f64> = b.into_iter().map(f64::from).collect();
            let s = separation(&a, &b);
            proptest::prop_assert_eq!(s > 0.0, ks(&a, &b) == 1.0);
            proptest::prop_assert!((0.0..=1.0).contains(&s));
        }
    }

    #[test]
    fn the_search_distance_is_the_summary_unless_samples_do_not_overlap() {
        let mut real = Samples::new();
        let mut sim = Samples::new();
        real.insert("no_return", vec![0.6, 0.7]);
        real.insert("blob_beams", vec![5.0, 7.0]);
        sim.insert("blob_beams", vec![6.0, 8.0]);
        // no_return overlaps: the search distance is the summary.
        sim.insert("no_return", vec![0.65, 0.9]);
        let r = compare(&real, &sim);
        assert_eq!(search_distance(&real, &sim, &r), r.summary);
        // no_return far above: KS 1 both times, the same summary, the farther scores worse.
        sim.insert("no_return", vec![0.8, 0.9]);
        let r_near = compare(&real, &sim);
        let near = search_distance(&real, &sim, &r_near);
        sim.insert("no_return", vec![0.95, 1.0]);
        let r_far = compare(&real, &sim);
        let far = search_distance(&real, &sim, &r_far);
        assert_eq!(r_near.summary, r_far.summary);
        let s = r_far.summary;
        // Each separation counts as one of the summary's statistics.
        let n = r_far.stats.iter().filter(|s| s.in_summary).count() as f64;
        assert!((near - s - separation(&[0.6, 0.7], &[0.8, 0.9]) / n).abs() < 1e-12);
        assert!((far - s - separation(&[0.6, 0.7], &[0.95, 1.0]) / n).abs() < 1e-12);
        assert!(far > near && near > s);
    }

    #[test]
    fn ks_of_hand_made_samples() {
        // {1,2,3,4} against {3,4,5,6}: at x = 2 the CDFs are 0.5 and 0: D = 0.5.
        assert!((ks(&[1.0, 2.0, 3.0, 4.0], &[3.0, 4.0, 5.0, 6.0]) - 0.5).abs() < 1e-12);
        assert_eq!(ks(&[1.0, 2.0], &[1.0, 2.0]), 0.0);
        assert_eq!(ks(&[1.0], &[2.0]), 1.0);
        assert_eq!(ks(&[], &[2.0]), 1.0);
        // Ties: {0,0,1} against {0,1,1}: at 0, 2/3 against 1/3.
        assert!((ks(&[0.0, 0.0, 1.0], &[0.0, 1.0, 1.0]) - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.9), 9.0);
        assert_eq!(quantile(&v, 0.5), 5.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }

    #[test]
    fn movers_pair_by_mutual_nearest_neighbour_within_the_gate() {
        // a0 and b0 are each other's nearest (0.3 m); a1's nearest is b0 too (0.4 m), which
        // prefers a0, so a1 has no pair; a2 is 2 m from b1, outside a 1.5 m gate.
        let a = [[0.0, 0.0], [0.7, 0.0], [10.0, 0.0]];
        let b = [[0.3, 0.0], [12.0, 0.0]];
        let d = mover_speeds(&a, &b, 1.5);
        assert_eq!(d.len(), 1);
        assert!((d[0] - 0.3).abs() < 1e-12);
        assert!(mover_speeds(&a, &[], 1.5).is_empty());
        assert!(mover_speeds(&[], &b, 1.5).is_empty());
    }

    /// Two leg-sized runs 0.3 m apart (one mover at their mean) and a third run 2 m away;
    /// the third one's cells were hit a second before, so it is no mover.
    #[test]
    fn movers_are_new_blobs_clustered_within_half_a_metre() {
        // Points at x = 3 m in the laser frame (the laser at the origin, laser and world frames
        // alike): runs of 4 points 2 cm apart along y, separated by beams with no point (a jump
        // in the beam index).
        let mut local = Vec::new();
        let mut beam = 0;
        for start in [1.0, 1.3, 3.3] {
            for i in 0..4 {
                local.push((beam, [3.0, start + 0.02 * f64::from(i)]));
                beam += 1;
            }
            beam += 5;
        }
        let world: Vec<[f64; 2]> = local.iter().map(|(_, p)| *p).collect();
        let pts = Points { local, world };
        let before: HashSet<(i64, i64)> = pts.world[8..].iter().map(|w| cell(*w)).collect();
        let m = movers_of(&pts, &before);
        assert_eq!(m.len(), 1, "{m:?}");
        // Centres of the two runs: y = 1.03 and 1.33; the mover at their mean.
        assert!(
            (m[0][0] - 3.0).abs() < 1e-12 && (m[0][1] - 1.18).abs() < 1e-9,
            "{m:?}"
        );
        // Nothing hit before: two movers (the third run is 2 m from the others).
        assert_eq!(movers_of(&pts, &HashSet::new()).len(), 2);
    }
}
