//! The occupancy cue of leg_tracker (Leigh et al., ICRA 2015): no track is started on a
//! detection that lies where the occupancy grid has seen an obstacle for long (a static object
//! such as a table leg), because people move and their cells do not stay occupied.

use crate::grid::{OccupancyGrid, log_odds};

/// Whether a cell of the 3 x 3 block around `p` (odometry frame) has had `P_occ >= p_min`
/// now and at each of the last `scans` instants (capped at the grid's history). `scans == 0`
/// switches the cue off.
pub fn occupied_long(grid: &OccupancyGrid, p: [f64; 2], p_min: f32, scans: usize) -> bool {
    let scans = scans.min(grid.config().t_before).min(64);
    if scans == 0 || grid.time() <= scans {
        return false;
    }
    let l_min = log_odds(p_min);
    let [cx, cy] = grid.cell_of(p);
    let mut hist = [0f32; 64];
    for dy in -1..=1 {
        for dx in -1..=1 {
            let c = [cx + dx, cy + dy];
            if !grid.contains(c) || grid.log_odds_at(c) < l_min {
                continue;
            }
            grid.history(c, &mut hist[..scans]);
            if hist[..scans].iter().all(|&l| l >= l_min) {
                return true;
            }
        }
    }
    false
}

/// Leg detections at `points` (odometry frame), each marked with the cue of `params`
/// (`occupied_p`, `occupied_scans`) on `grid` (no grid: no cue).
pub fn leg_detections(
    grid: Option<&OccupancyGrid>,
    points: &[[f64; 2]],
    params: &super::TrackerParams,
) -> Vec<super::LegDetection> {
    points
        .iter()
        .map(|&p| super::LegDetection {
            odom_xy: p,
            static_cell: grid
                .is_some_and(|g| occupied_long(g, p, params.occupied_p, params.occupied_scans)),
        })
        .collect()
}
