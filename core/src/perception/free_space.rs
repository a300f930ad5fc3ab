//! The free-space model of the front end: which stretch of each beam marks cells free in the
//! grid. A beam starts tracing where the fan of its scan stops covering it
//! ([`fan_starts`]); a hit keeps `free_margin_m` short of its end point, and a "no return"
//! clears only its first `no_return_free_m` metres.

use super::PerceptionParams;
use crate::grid::{Ray, fan_starts};
use crate::scan::{LaserScan, Reading, classify_range};
use crate::segment::Histogram;

/// The rays of the histogram's beams for the grid, each starting where the fan of its
/// scan stops covering it ([`fan_starts`]); `starts` is scratch space (per scan of the
/// update: where each beam starts tracing free space).
pub(super) fn beam_rays(
    params: &PerceptionParams,
    hist: &Histogram,
    scans: &[LaserScan],
    starts: &mut Vec<Vec<f32>>,
    rays: &mut Vec<Ray>,
) {
    let cell = params.cell_size_m as f64;
    starts.resize(scans.len(), Vec::new());
    for (slot, s) in scans.iter().enumerate() {
        let seen: Vec<f32> = s
            .ranges
            .iter()
            .map(|&r| match classify_range(r, s.range_min, s.range_max) {
                Reading::Hit(r) => r,
                Reading::NoReturn => s.range_max,
                Reading::Invalid => 0.0,
            })
            .collect();
        let first_angle = hist.laser_poses[s.laser].map_or(0.0, |p| p.theta) + s.angle_min;
        fan_starts(
            &seen,
            first_angle,
            s.angle_increment,
            cell,
            &mut starts[slot],
        );
    }
    rays.clear();
    for b in &hist.beams {
        let start = starts[b.id.laser as usize][b.id.beam as usize] as f64;
        let f = if b.range > 0.0 {
            (start / b.range as f64).min(1.0)
        } else {
            0.0
        };
        let origin = [
            b.origin[0] + f * (b.end[0] - b.origin[0]),
            b.origin[1] + f * (b.end[1] - b.origin[1]),
        ];
        let limit = params.no_return_free_m as f64;
        if !b.hit && limit > 0.0 && (b.range as f64) > limit {
            if start < limit {
                let k = limit / b.range as f64;
                rays.push(Ray {
                    origin,
                    end: [
                        b.origin[0] + k * (b.end[0] - b.origin[0]),
                        b.origin[1] + k * (b.end[1] - b.origin[1]),
                    ],
                    hit: false,
                });
            }
            continue;
        }
        let margin = params.free_margin_m as f64;
        if b.hit && margin > 0.0 {
            // The end point's cell alone (a traversal from it to itself marks nothing
            // free), then free space up to `margin` short of it (no end point).
            rays.push(Ray {
                origin: b.end,
                end: b.end,
                hit: true,
            });
            let (dx, dy) = (b.end[0] - origin[0], b.end[1] - origin[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len > margin {
                let k = (len - margin) / len;
                rays.push(Ray {
                    origin,
                    end: [origin[0] + k * dx, origin[1] + k * dy],
                    hit: false,
                });
            }
        } else {
            rays.push(Ray {
                origin,
                end: b.end,
                hit: b.hit,
            });
        }
    }
}
