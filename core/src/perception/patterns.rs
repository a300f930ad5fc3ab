//! Patterns from the merged histogram and the grid: the candidates (local minima or segments)
//! of the last update, each with its beams, its cells' `P_new` block (Eq. 2) and its shape in
//! the frame of the laser that saw most of it.

use super::PerceptionParams;
use crate::features::Shape;
use crate::grid::OccupancyGrid;
use crate::pattern::Pattern;
use crate::pnew::{PnewScratch, pnew_block};
use crate::segment::{Histogram, Run};

/// The patterns of `histogram` on `grid`: every candidate of the histogram with its `P_new` block.
/// `beam_ids` name the rig index of the laser (`scan.laser`) and the beam index in that scan;
/// `rig_len` is the number of lasers of the rig. `still`: the robot is still now
/// (`PerceptionParams::still_m`), so `unseen_not_free` does not apply and the patterns say so.
pub(super) fn patterns_of(
    params: &PerceptionParams,
    still: bool,
    grid: &OccupancyGrid,
    histogram: &Histogram,
    rig_len: usize,
    scratch: &mut PnewScratch,
) -> Vec<Pattern> {
    let beams = &histogram.beams;
    let n = beams.len();
    let ranges: Vec<f32> = beams.iter().map(|b| b.range).collect();
    let hits: Vec<bool> = beams.iter().map(|b| b.hit).collect();
    let width = |a: usize, b: usize| {
        let (p, q) = (beams[a].end, beams[b].end);
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() as f32
    };
    let runs = params
        .candidates
        .runs(&ranges, &hits, histogram.circular, &params.segment(), width);
    let (t_before, n_max) = (params.t_before, params.n_max);
    let mut out = Vec::with_capacity(runs.len());
    let mut cells: Vec<[i64; 2]> = Vec::new();
    let mut votes = vec![0usize; rig_len];
    let max_range = params.max_range_m;
    let mut hist: Vec<f32> = Vec::new();
    for run in runs {
        if max_range > 0.0 && run.indices(n).all(|i| beams[i].range > max_range) {
            continue;
        }
        cells.clear();
        votes.iter_mut().for_each(|v| *v = 0);
        let mut beam_ids = Vec::with_capacity(run.len);
        let mut centre = [0.0f64; 2];
        for i in run.indices(n) {
            let b = &beams[i];
            beam_ids.push(b.id);
            votes[b.rig_laser] += 1;
            centre[0] += b.end[0];
            centre[1] += b.end[1];
            let c = grid.cell_of(b.end);
            if !cells.contains(&c) {
                cells.push(c);
            }
        }
        centre = [centre[0] / run.len as f64, centre[1] / run.len as f64];
        // Majority laser; ties go to the smaller index.
        let laser = (0..votes.len())
            .rev()
            .max_by_key(|&l| votes[l])
            .unwrap_or(0);
        let laser_xy = histogram.laser_poses[laser]
            .map(|p| p.inverse_transform_point(centre))
            .unwrap_or(centre);
        let (instants, mut p_new) = pnew_block(grid, &cells, n_max, t_before, scratch);
        if params.unseen_not_free && !still {
            let n_cells = cells.len();
            hist.resize(instants, 0.0);
            for (k, &c) in cells.iter().enumerate() {
                grid.history(c, &mut hist);
                for (tb, _) in hist.iter().enumerate().filter(|(_, l)| **l == 0.0) {
                    for n in 0..=n_max {
                        p_new[(n * t_before + tb) * n_cells + k] = 0.0;
                    }
                }
            }
        }
        let shape = shape_of(histogram, &run, laser, &ranges, &hits);
        out.push(Pattern {
            still,
            gap: run.gap,
            beams: run.len as u32,
            beam_ids,
            n_cells: cells.len(),
            t_before,
            n_max,
            instants,
            p_new,
            laser: laser as u16,
            laser_xy,
            odom_xy: centre,
            shape,
        });
    }
    out
}

/// The run's end points in the frame of `laser` and whether a nearer return lies just
/// before its first or just after its last beam (histogram order; the ends of a
/// non-circular histogram are not occluded).
fn shape_of(hist: &Histogram, run: &Run, laser: usize, ranges: &[f32], hits: &[bool]) -> Shape {
    let beams = &hist.beams;
    let n = beams.len();
    let pose = hist.laser_poses[laser];
    let points = run
        .indices(n)
        .map(|i| {
            let e = beams[i].end;
            let q = pose.map(|p| p.inverse_transform_point(e)).unwrap_or(e);
            [q[0] as f32, q[1] as f32]
        })
        .collect();
    let circular = hist.circular;
    let (s, e) = (run.start, (run.start + run.len - 1) % n.max(1));
    let nearer =
        |nb: Option<usize>, end: usize| nb.is_some_and(|j| hits[j] && ranges[j] < ranges[end]);
    let before = if s > 0 {
        Some(s - 1)
    } else if circular && n > run.len {
        Some(n - 1)
    } else {
        None
    };
    let after = if e + 1 < n {
        Some(e + 1)
    } else if circular && n > run.len {
        Some(0)
    } else {
        None
    };
    Shape {
        points,
        occluded: [nearer(before, s), nearer(after, e)],
    }
}
