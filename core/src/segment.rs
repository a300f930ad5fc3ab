//! The merged range histogram and its local minima (issue 3).
//!
//! [`Histogram::merge`] puts the scans of one instant, in rig order (front, then rear), into
//! one histogram of beams with their end points in the odometry frame; it is circular when the
//! rig covers about 360 degrees. Invalid readings (REP 117: NaN, below `range_min`) are left
//! out; a "no return" reads `range_max` and is never part of a local minimum.
//!
//! A local minimum ([`local_minima`]) is a run of consecutive beams markedly closer than the
//! beams on both of its sides: the histogram is cut wherever consecutive ranges differ by more
//! than `jump_m`, and a run between two cuts is a minimum when the beams beyond both cuts are
//! farther. `beams` = beams in the run; `gap` = the smaller of the two depth jumps; `cells` =
//! the grid cells of its end points (computed by the caller).

use crate::grid::Ray;
use crate::pattern::BeamId;
use crate::scan::{LaserMount, LaserScan, Pose2, Reading};
use serde::{Deserialize, Serialize};

/// One valid beam of the merged histogram.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistBeam {
    /// Which scan of the merged slice (`id.laser` is the scan's position in the slice given to
    /// [`Histogram::merge`]) and which beam of it.
    pub id: BeamId,
    /// The rig index of the beam's laser (`scan.laser`).
    pub rig_laser: usize,
    /// Range, metres (`range_max` for a "no return").
    pub range: f32,
    /// `true` for an obstacle return; `false` for "no return".
    pub hit: bool,
    /// The laser's position in the odometry frame.
    pub origin: [f64; 2],
    /// The end point in the odometry frame (at `range_max` for a "no return").
    pub end: [f64; 2],
}

impl HistBeam {
    /// The whole beam as the occupancy grid traces it: from the laser to the end point.
    pub fn ray(&self) -> Ray {
        Ray {
            origin: self.origin,
            end: self.end,
            hit: self.hit,
        }
    }
}

/// The merged range histogram of one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Histogram {
    /// The valid beams in histogram order (scans by rig index, beams in scan order).
    pub beams: Vec<HistBeam>,
    /// Whether the last beam neighbours the first (the rig covers about 360 degrees).
    pub circular: bool,
    /// Each scan's laser pose in the odometry frame, by rig index (`None` if not sampled).
    pub laser_poses: Vec<Option<Pose2>>,
}

impl Histogram {
    /// Merges `scans` (already validated; `scan.laser` indexes `rig`) taken with the robot at
    /// `robot` (odometry frame), in rig order whatever their order in the slice. Each beam's
    /// `id.laser` is its scan's position in `scans`. Scans whose laser is not in the rig are
    /// skipped.
    pub fn merge(scans: &[LaserScan], rig: &[LaserMount], robot: Pose2) -> Self {
        let mut h = Histogram {
            beams: Vec::with_capacity(scans.iter().map(|s| s.ranges.len()).sum()),
            circular: false,
            laser_poses: vec![None; rig.len()],
        };
        let mut coverage = 0.0f64;
        let mut max_inc = 0.0f64;
        let mut order: Vec<usize> = (0..scans.len()).collect();
        order.sort_by_key(|&k| scans[k].laser);
        for slot in order {
            let scan = &scans[slot];
            let Some(mount) = rig.get(scan.laser) else {
                continue;
            };
            let pose = robot.compose(&mount.pose());
            h.laser_poses[scan.laser] = Some(pose);
            coverage += scan.ranges.len() as f64 * scan.angle_increment;
            max_inc = max_inc.max(scan.angle_increment);
            let (s0, c0) = pose.theta.sin_cos();
            let (sd, cd) = scan.angle_increment.sin_cos();
            // Beam directions in the odometry frame by rotation, one sin_cos per scan.
            let (sa, ca) = scan.angle_min.sin_cos();
            let (mut s, mut c) = (s0 * ca + c0 * sa, c0 * ca - s0 * sa);
            for (i, &r) in scan.ranges.iter().enumerate() {
                let reading = crate::scan::classify_range(r, scan.range_min, scan.range_max);
                let (range, hit) = match reading {
                    Reading::Hit(r) => (r, true),
                    Reading::NoReturn => (scan.range_max, false),
                    Reading::Invalid => (f32::NAN, false),
                };
                if !range.is_nan() && i <= u16::MAX as usize {
                    let rr = range as f64;
                    h.beams.push(HistBeam {
                        id: BeamId {
                            laser: slot as u16,
                            beam: i as u16,
                        },
                        rig_laser: scan.laser,
                        range,
                        hit,
                        origin: [pose.x, pose.y],
                        end: [pose.x + rr * c, pose.y + rr * s],
                    });
                }
                let (ns, nc) = (s * cd + c * sd, c * cd - s * sd);
                s = ns;
                c = nc;
            }
        }
        h.circular =
            coverage >= std::f64::consts::TAU - 0.5 * max_inc - 1e-9 && !h.beams.is_empty();
        h
    }

    /// The ranges of the valid beams, in histogram order.
    pub fn ranges(&self) -> Vec<f32> {
        self.beams.iter().map(|b| b.range).collect()
    }

    /// The beams' hit flags, in histogram order.
    pub fn hits(&self) -> Vec<bool> {
        self.beams.iter().map(|b| b.hit).collect()
    }
}

/// Thresholds of the segmentation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentParams {
    /// Consecutive ranges further apart than this start a new run, metres.
    pub jump_m: f32,
    /// Smallest `gap` of a local minimum, metres (>= `jump_m` in effect).
    pub min_gap_m: f32,
    /// Largest distance between the first and last end points of a run, metres.
    pub max_width_m: f32,
    /// Smallest distance between the first and last end points of a run, metres (default 0:
    /// no limit; a single beam has width 0).
    #[serde(default)]
    pub min_width_m: f32,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self {
            jump_m: 0.1,
            min_gap_m: 0.1,
            max_width_m: 1.0,
            min_width_m: 0.0,
        }
    }
}

/// A local minimum: `len` beams from histogram index `start` (wrapping around a circular
/// histogram).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// Index of the first beam in the histogram.
    pub start: usize,
    /// Number of beams (`beams`).
    pub len: usize,
    /// The smaller depth jump to the beams on its two sides (`gap`), metres.
    pub gap: f32,
}

impl Run {
    /// Histogram indices of the run's beams, in order.
    pub fn indices(&self, n: usize) -> impl Iterator<Item = usize> + '_ {
        let start = self.start;
        (0..self.len).map(move |k| (start + k) % n.max(1))
    }
}

/// The local minima of a histogram given by its `ranges` and `hits` (same length): runs of
/// obstacle returns whose neighbours beyond both cuts are farther by at least `min_gap_m`.
/// `width` gives the distance between the end points of two beams (for `max_width_m`).
/// Runs touching the ends of a non-circular histogram are not minima (one side is unseen).
pub fn local_minima(
    ranges: &[f32],
    hits: &[bool],
    circular: bool,
    p: &SegmentParams,
    width: impl Fn(usize, usize) -> f32,
) -> Vec<Run> {
    let n = ranges.len().min(hits.len());
    let mut out = Vec::new();
    if n < 3 {
        return out;
    }
    let cut = |i: usize| -> bool {
        // Between beam i and i + 1 (mod n).
        let j = (i + 1) % n;
        (ranges[i] - ranges[j]).abs() > p.jump_m
    };
    // Run starts: beam after a cut. Linear: beam 0 starts the first run.
    let first_cut = if circular {
        match (0..n).find(|&i| cut(i)) {
            Some(i) => i,
            None => return out,
        }
    } else {
        n - 1
    };
    let start0 = (first_cut + 1) % n;
    let mut k = 0; // beams visited from start0
    while k < n {
        let s = (start0 + k) % n;
        let mut len = 1;
        while k + len < n && !cut((s + len - 1) % n) {
            len += 1;
        }
        let e = (s + len - 1) % n;
        k += len;
        let has_left = circular || s > 0;
        let has_right = circular || e < n - 1;
        if !(has_left && has_right) || len >= n {
            continue;
        }
        let left = (s + n - 1) % n;
        let right = (e + 1) % n;
        let gap_l = ranges[left] - ranges[s];
        let gap_r = ranges[right] - ranges[e];
        let gap = gap_l.min(gap_r);
        if !(gap > p.jump_m && gap >= p.min_gap_m) {
            continue;
        }
        if !(0..len).all(|q| hits[(s + q) % n]) {
            continue;
        }
        let w = width(s, e);
        if w > p.max_width_m || w < p.min_width_m {
            continue;
        }
        out.push(Run { start: s, len, gap });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn none(_: usize, _: usize) -> f32 {
        0.0
    }

    #[test]
    fn wall_and_one_leg_is_one_minimum() {
        let mut r = vec![3.0f32; 40];
        for (i, v) in r.iter_mut().enumerate().take(24).skip(20) {
            *v = 1.5 + 0.01 * (i as f32 - 21.0).abs();
        }
        let hits = vec![true; 40];
        let runs = local_minima(&r, &hits, false, &SegmentParams::default(), none);
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].start, 20);
        assert_eq!(runs[0].len, 4);
        // Jumps: 3.0 - 1.51 on the left, 3.0 - 1.52 on the right.
        assert!((runs[0].gap - 1.48).abs() < 1e-5, "{}", runs[0].gap);
    }

    #[test]
    fn edges_and_steps_are_not_minima() {
        // A step (near then far) and a near run at the start of a linear histogram.
        let mut r = vec![1.0f32; 10];
        r.extend(vec![3.0f32; 10]);
        let hits = vec![true; 20];
        assert!(local_minima(&r, &hits, false, &SegmentParams::default(), none).is_empty());
        // Circular: the near run now has the far run on both sides.
        let runs = local_minima(&r, &hits, true, &SegmentParams::default(), none);
        assert_eq!(
            runs,
            vec![Run {
                start: 0,
                len: 10,
                gap: 2.0
            }]
        );
    }

    #[test]
    fn circular_run_wraps_around() {
        let mut r = vec![4.0f32; 30];
        for i in [28, 29, 0, 1] {
            r[i] = 2.0;
        }
        let hits = vec![true; 30];
        let runs = local_minima(&r, &hits, true, &SegmentParams::default(), none);
        assert_eq!(runs.len(), 1);
        assert_eq!((runs[0].start, runs[0].len), (28, 4));
        assert_eq!(runs[0].indices(30).collect::<Vec<_>>(), vec![28, 29, 0, 1]);
    }

    #[test]
    fn runs_narrower_than_min_width_are_rejected() {
        // Two minima: one beam at index 5 (width 0) and three beams 12..=14 whose end points
        // are 0.1 m apart per beam (width of the run: 0.2 m).
        let mut r = vec![3.0f32; 20];
        r[5] = 1.0;
        r[12..15].iter_mut().for_each(|x| *x = 1.5);
        let hits = vec![true; 20];
        let width = |a: usize, b: usize| 0.1 * (b as f32 - a as f32);
        let p = SegmentParams::default();
        assert_eq!(local_minima(&r, &hits, false, &p, width).len(), 2);
        let p = SegmentParams {
            min_width_m: 0.05,
            ..p
        };
        let runs = local_minima(&r, &hits, false, &p, width);
        assert_eq!(runs.len(), 1);
        assert_eq!((runs[0].start, runs[0].len), (12, 3));
        let p = SegmentParams {
            min_width_m: 0.25,
            ..p
        };
        assert!(local_minima(&r, &hits, false, &p, width).is_empty());
    }

    #[test]
    fn small_gaps_no_returns_and_wide_runs_are_rejected() {
        let mut r = vec![3.0f32; 20];
        r[5] = 2.95; // below the jump
        r[10] = 1.0;
        let mut hits = vec![true; 20];
        let p = SegmentParams::default();
        assert_eq!(local_minima(&r, &hits, false, &p, none).len(), 1);
        hits[10] = false;
        assert!(local_minima(&r, &hits, false, &p, none).is_empty());
        hits[10] = true;
        assert!(local_minima(&r, &hits, false, &p, |_, _| 2.0).is_empty());
        let p = SegmentParams {
            min_gap_m: 2.5,
            ..p
        };
        assert!(local_minima(&r, &hits, false, &p, none).is_empty());
    }

    #[test]
    fn merge_places_end_points_and_skips_invalid() {
        let scan = LaserScan {
            laser: 0,
            timestamp: 0.0,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: std::f64::consts::FRAC_PI_2,
            range_min: 0.05,
            range_max: 8.0,
            ranges: vec![1.0, f32::NAN, 9.0],
        };
        let mount = LaserMount {
            x: 0.2,
            y: 0.0,
            yaw: 0.0,
            height: 0.4,
        };
        let robot = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let h = Histogram::merge(std::slice::from_ref(&scan), &[mount], robot);
        assert!(!h.circular);
        assert_eq!(h.beams.len(), 2);
        // Laser at (1, 2.2) facing +y: beam 0 (its right) points along +x, beam 2 along -x.
        let b0 = h.beams[0];
        assert!((b0.origin[0] - 1.0).abs() < 1e-12 && (b0.origin[1] - 2.2).abs() < 1e-12);
        assert!(
            (b0.end[0] - 2.0).abs() < 1e-9 && (b0.end[1] - 2.2).abs() < 1e-9,
            "{:?}",
            b0.end
        );
        let b2 = h.beams[1];
        assert_eq!(b2.id, BeamId { laser: 0, beam: 2 });
        assert!(!b2.hit && b2.range == 8.0);
        assert!((b2.end[0] + 7.0).abs() < 1e-9 && (b2.end[1] - 2.2).abs() < 1e-9);
    }

    #[test]
    fn two_half_scans_are_circular() {
        let inc = 0.5f64.to_radians();
        let mk = |laser| LaserScan {
            laser,
            timestamp: 0.0,
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: inc,
            range_min: 0.05,
            range_max: 8.0,
            ranges: vec![2.0; 361],
        };
        let (f, b) = (mk(0), mk(1));
        let rig = crate::perception::synthetic::paper_rig();
        let h = Histogram::merge(&[b.clone(), f.clone()], &rig, Pose2::default());
        assert!(h.circular);
        assert_eq!(h.beams.len(), 722);
        // Rig order whatever the slice order; ids name the slice position.
        assert_eq!((h.beams[0].rig_laser, h.beams[0].id.laser), (0, 1));
        assert_eq!((h.beams[361].rig_laser, h.beams[361].id.laser), (1, 0));
        let h = Histogram::merge(std::slice::from_ref(&f), &rig, Pose2::default());
        assert!(!h.circular);
    }
}
