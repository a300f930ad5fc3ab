//! The perception pipeline: scans and odometry in, patterns out (issue 3).
//!
//! [`Perception`] is fed, in time order, the scans taken at one instant (one or several lasers
//! of any geometry) and the robot's odometry pose. Each [`Perception::update`]:
//! 1. validates the scans (REP 117 readings are classified, never rejected; a scan whose
//!    parameters are wrong is a typed error);
//! 2. optionally corrects the odometry pose by ICP against the previous instant
//!    ([`crate::icp`], `scan_matching`);
//! 3. merges the scans into one histogram with end points in the odometry frame
//!    ([`crate::segment::Histogram`]);
//! 4. integrates the beams into the scrolling log-odds grid ([`crate::grid`]).
//!
//! [`Perception::patterns`] then segments the histogram into local minima and computes their
//! `P_new` blocks (Eq. 2, [`crate::pnew`]): only on the instants the caller samples.

use crate::grid::{GridConfig, OccupancyGrid, Ray};
use crate::icp::{self, IcpParams, IcpReference, IcpResult};
use crate::pattern::Pattern;
use crate::pnew::{PnewScratch, pnew_block};
use crate::scan::{LaserMount, LaserScan, Pose2, ScanError};
use crate::segment::{Histogram, SegmentParams, local_minima};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Settings of the front end. Every field has a default; unknown keys are rejected when
/// deserialising.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionParams {
    /// Grid cell side, metres (default 0.05).
    pub cell_size_m: f32,
    /// `T_BEFORE`: instants of history in each pattern (default 10).
    pub t_before: usize,
    /// `N_MAX`: window sizes `n_neighbors = 0..=n_max` of Eq. (2) (default 5).
    pub n_max: usize,
    /// Correct the odometry pose by ICP before each grid update (default false).
    pub scan_matching: bool,
    /// Consecutive ranges further apart than this start a new run of the histogram, metres
    /// (default 0.1).
    pub jump_m: f32,
    /// Smallest `gap` of a local minimum, metres (default 0.1).
    pub min_gap_m: f32,
    /// Widest local minimum (distance between its first and last end points), metres
    /// (default 1.0).
    pub max_width_m: f32,
    /// Log-odds added to a cell holding an end point (default 7.0: one return on a cell seen
    /// free many times reads `P_occ` about 0.9).
    pub l_occ: f32,
    /// Log-odds added to a cell a beam crosses (default -0.85, `P` = 0.3).
    pub l_free: f32,
    /// Side of the scrolling grid window, metres; 0 = twice the largest range plus 2 m
    /// (default 0).
    pub grid_side_m: f32,
    /// ICP: iterations at most (default 40).
    pub icp_max_iterations: usize,
    /// ICP: pairing distance of the first stage, metres (default 0.5).
    pub icp_max_correspondence_m: f64,
    /// ICP: pairing distance of the final stage, metres (default 0.1).
    pub icp_final_correspondence_m: f64,
    /// ICP: fewest pairs for a correction; fewer keep the odometry prediction (default 20).
    pub icp_min_correspondences: usize,
}

impl Default for PerceptionParams {
    fn default() -> Self {
        let icp = IcpParams::default();
        let seg = SegmentParams::default();
        Self {
            cell_size_m: 0.05,
            t_before: 10,
            n_max: 5,
            scan_matching: false,
            jump_m: seg.jump_m,
            min_gap_m: seg.min_gap_m,
            max_width_m: seg.max_width_m,
            l_occ: 7.0,
            l_free: -0.85,
            grid_side_m: 0.0,
            icp_max_iterations: icp.max_iterations,
            icp_max_correspondence_m: icp.max_correspondence_m,
            icp_final_correspondence_m: icp.final_correspondence_m,
            icp_min_correspondences: icp.min_correspondences,
        }
    }
}

/// Why the front end refused its input or settings.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PerceptionError {
    /// A setting is out of range.
    #[error("perception.{field}: {reason}")]
    Param {
        /// The setting's name (its TOML key).
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The rig has no laser.
    #[error("the laser rig is empty")]
    EmptyRig,
    /// A laser mounting is not finite.
    #[error("laser {laser}: mounting is not finite")]
    BadMount {
        /// Rig index.
        laser: usize,
    },
    /// An update came with no scan.
    #[error("update with no scan")]
    NoScans,
    /// A scan names a laser the rig does not have.
    #[error("scan of laser {laser}, but the rig has {rig} lasers")]
    UnknownLaser {
        /// The scan's laser index.
        laser: usize,
        /// Lasers in the rig.
        rig: usize,
    },
    /// Two scans of one update come from the same laser.
    #[error("two scans of laser {laser} in one update")]
    DuplicateLaser {
        /// The laser index.
        laser: usize,
    },
    /// A scan is malformed.
    #[error("laser {laser}: {source}")]
    Scan {
        /// The scan's laser index.
        laser: usize,
        /// The scan's error.
        #[source]
        source: ScanError,
    },
    /// The odometry pose is not finite.
    #[error("odometry pose is not finite: {0:?}")]
    BadOdometry(Pose2),
}

fn param(field: &'static str, reason: impl Into<String>) -> PerceptionError {
    PerceptionError::Param {
        field,
        reason: reason.into(),
    }
}

impl PerceptionParams {
    /// Checks every setting.
    pub fn check(&self) -> Result<(), PerceptionError> {
        let c = self.cell_size_m;
        if !(c.is_finite() && (0.005..=1.0).contains(&c)) {
            return Err(param(
                "cell_size_m",
                format!("must be in [0.005, 1] m, got {c}"),
            ));
        }
        if !(1..=64).contains(&self.t_before) {
            return Err(param(
                "t_before",
                format!("must be in 1..=64, got {}", self.t_before),
            ));
        }
        if self.n_max > 20 {
            return Err(param("n_max", format!("must be <= 20, got {}", self.n_max)));
        }
        let positive: [(&'static str, f64); 5] = [
            ("jump_m", self.jump_m as f64),
            ("max_width_m", self.max_width_m as f64),
            ("l_occ", self.l_occ as f64),
            ("icp_max_correspondence_m", self.icp_max_correspondence_m),
            (
                "icp_final_correspondence_m",
                self.icp_final_correspondence_m,
            ),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(param(field, format!("must be finite and > 0, got {v}")));
            }
        }
        let g = self.min_gap_m;
        if !(g.is_finite() && g >= 0.0) {
            return Err(param(
                "min_gap_m",
                format!("must be finite and >= 0, got {g}"),
            ));
        }
        let l = self.l_free;
        if !(l.is_finite() && l < 0.0) {
            return Err(param("l_free", format!("must be finite and < 0, got {l}")));
        }
        let s = self.grid_side_m;
        if !(s.is_finite() && (s == 0.0 || (1.0..=500.0).contains(&s))) {
            return Err(param(
                "grid_side_m",
                format!("must be 0 (auto) or in [1, 500] m, got {s}"),
            ));
        }
        if self.icp_max_iterations == 0 {
            return Err(param("icp_max_iterations", "must be > 0"));
        }
        Ok(())
    }

    /// The segmentation thresholds.
    pub fn segment(&self) -> SegmentParams {
        SegmentParams {
            jump_m: self.jump_m,
            min_gap_m: self.min_gap_m,
            max_width_m: self.max_width_m,
        }
    }

    /// The ICP settings.
    pub fn icp(&self) -> IcpParams {
        IcpParams {
            max_iterations: self.icp_max_iterations,
            max_correspondence_m: self.icp_max_correspondence_m,
            final_correspondence_m: self.icp_final_correspondence_m,
            min_correspondences: self.icp_min_correspondences,
            ..IcpParams::default()
        }
    }
}

/// The front end: feed it scans and odometry in time order, ask for patterns.
#[derive(Clone, Debug)]
pub struct Perception {
    params: PerceptionParams,
    rig: Vec<LaserMount>,
    grid: Option<OccupancyGrid>,
    hist: Histogram,
    rays: Vec<Ray>,
    scratch: PnewScratch,
    last_odom: Option<Pose2>,
    pose: Pose2,
    reference: Option<IcpReference>,
    last_icp: Option<IcpResult>,
    /// Whether the last update succeeded (patterns are available).
    ready: bool,
}

impl Perception {
    /// Creates the pipeline for a rig (one mounting per laser; `scan.laser` indexes it).
    pub fn new(params: PerceptionParams, rig: &[LaserMount]) -> Result<Self, PerceptionError> {
        params.check()?;
        if rig.is_empty() {
            return Err(PerceptionError::EmptyRig);
        }
        for (laser, m) in rig.iter().enumerate() {
            if ![m.x, m.y, m.yaw].iter().all(|v| v.is_finite()) {
                return Err(PerceptionError::BadMount { laser });
            }
        }
        Ok(Self {
            params,
            rig: rig.to_vec(),
            grid: None,
            hist: Histogram::default(),
            rays: Vec::new(),
            scratch: PnewScratch::default(),
            last_odom: None,
            pose: Pose2::default(),
            reference: None,
            last_icp: None,
            ready: false,
        })
    }

    /// The settings.
    pub fn params(&self) -> &PerceptionParams {
        &self.params
    }

    /// The rig.
    pub fn rig(&self) -> &[LaserMount] {
        &self.rig
    }

    /// The robot's pose used by the last update (odometry, corrected by ICP when
    /// `scan_matching` is on), in the odometry frame.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// The outcome of the last scan matching (None when off or when it fell back to odometry).
    pub fn last_icp(&self) -> Option<&IcpResult> {
        self.last_icp.as_ref()
    }

    /// The occupancy grid (None before the first update).
    pub fn grid(&self) -> Option<&OccupancyGrid> {
        self.grid.as_ref()
    }

    /// The merged histogram of the last update.
    pub fn histogram(&self) -> &Histogram {
        &self.hist
    }

    fn validate(&self, scans: &[LaserScan], odom: Pose2) -> Result<(), PerceptionError> {
        if scans.is_empty() {
            return Err(PerceptionError::NoScans);
        }
        if ![odom.x, odom.y, odom.theta].iter().all(|v| v.is_finite()) {
            return Err(PerceptionError::BadOdometry(odom));
        }
        let mut seen = vec![false; self.rig.len()];
        for s in scans {
            if s.laser >= self.rig.len() {
                return Err(PerceptionError::UnknownLaser {
                    laser: s.laser,
                    rig: self.rig.len(),
                });
            }
            if std::mem::replace(&mut seen[s.laser], true) {
                return Err(PerceptionError::DuplicateLaser { laser: s.laser });
            }
            s.validate().map_err(|source| PerceptionError::Scan {
                laser: s.laser,
                source,
            })?;
            if s.ranges.len() > u16::MAX as usize + 1 {
                return Err(PerceptionError::Scan {
                    laser: s.laser,
                    source: ScanError::BadParameter {
                        field: "ranges",
                        value: s.ranges.len() as f64,
                    },
                });
            }
        }
        Ok(())
    }

    /// Feeds the scans taken at one instant (`scan.laser` indexes the rig; one or several
    /// lasers) and the robot's odometry pose; updates the grid (call it for every scan).
    ///
    /// On error nothing changes except that [`Perception::patterns`] returns no pattern until
    /// the next successful update.
    pub fn update(&mut self, scans: &[LaserScan], odom: Pose2) -> Result<(), PerceptionError> {
        self.ready = false;
        self.validate(scans, odom)?;
        let mut ordered: Vec<&LaserScan> = scans.iter().collect();
        ordered.sort_by_key(|s| s.laser);

        // Pose: odometry, or the odometry prediction corrected by ICP.
        self.last_icp = None;
        let pose = if self.params.scan_matching {
            let predicted = match self.last_odom {
                Some(prev) => self.pose.compose(&prev.inverse().compose(&odom)),
                None => odom,
            };
            match &self.reference {
                Some(reference) => {
                    let pts = self.robot_frame_points(&ordered);
                    match icp::align(reference, &pts, predicted, &self.params.icp()) {
                        Ok(r) => {
                            self.last_icp = Some(r);
                            r.pose
                        }
                        Err(_) => predicted,
                    }
                }
                None => predicted,
            }
        } else {
            odom
        };
        self.pose = pose;
        self.last_odom = Some(odom);

        self.hist = Histogram::merge(&ordered, &self.rig, pose);
        self.rays.clear();
        self.rays.extend(self.hist.beams.iter().map(|b| Ray {
            origin: b.origin,
            end: b.end,
            hit: b.hit,
        }));
        let grid = match &mut self.grid {
            Some(g) => g,
            None => {
                let max_range = ordered.iter().map(|s| s.range_max).fold(0.0f32, f32::max);
                let side_m = if self.params.grid_side_m > 0.0 {
                    self.params.grid_side_m
                } else {
                    2.0 * max_range.min(200.0) + 2.0
                };
                let cfg = GridConfig {
                    cell_size_m: self.params.cell_size_m,
                    side_cells: (side_m / self.params.cell_size_m).ceil() as usize,
                    l_occ: self.params.l_occ,
                    l_free: self.params.l_free,
                    t_before: self.params.t_before,
                };
                self.grid.insert(OccupancyGrid::new(cfg, [pose.x, pose.y]))
            }
        };
        grid.integrate([pose.x, pose.y], &self.rays);

        if self.params.scan_matching {
            let pts: Vec<[f64; 2]> = self
                .hist
                .beams
                .iter()
                .filter(|b| b.hit)
                .map(|b| b.end)
                .collect();
            self.reference = Some(IcpReference::new(
                &pts,
                self.params.icp_max_correspondence_m,
                IcpParams::default().normal_neighbour_m,
            ));
        }
        self.ready = true;
        Ok(())
    }

    /// Obstacle end points of the scans in the robot's frame (for ICP).
    fn robot_frame_points(&self, scans: &[&LaserScan]) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        for s in scans {
            let mount = self.rig[s.laser].pose();
            for (i, &r) in s.ranges.iter().enumerate() {
                if let crate::scan::Reading::Hit(r) =
                    crate::scan::classify_range(r, s.range_min, s.range_max)
                {
                    let a = s.angle(i);
                    let p = [r as f64 * a.cos(), r as f64 * a.sin()];
                    out.push(mount.transform_point(p));
                }
            }
        }
        out
    }

    /// The patterns of the last update: every local minimum of its histogram with its `P_new`
    /// block (computed now, so only for the instants the caller asks about). `beam_ids` name
    /// the rig index of the laser (`scan.laser`) and the beam index in that scan. Empty before
    /// the first update and after a failed one.
    pub fn patterns(&mut self) -> Vec<Pattern> {
        let Some(grid) = self.grid.as_ref().filter(|_| self.ready) else {
            return Vec::new();
        };
        let beams = &self.hist.beams;
        let n = beams.len();
        let ranges: Vec<f32> = beams.iter().map(|b| b.range).collect();
        let hits: Vec<bool> = beams.iter().map(|b| b.hit).collect();
        let width = |a: usize, b: usize| {
            let (p, q) = (beams[a].end, beams[b].end);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() as f32
        };
        let runs = local_minima(
            &ranges,
            &hits,
            self.hist.circular,
            &self.params.segment(),
            width,
        );
        let (t_before, n_max) = (self.params.t_before, self.params.n_max);
        let mut out = Vec::with_capacity(runs.len());
        let mut cells: Vec<[i64; 2]> = Vec::new();
        let mut votes = vec![0usize; self.rig.len()];
        for run in runs {
            cells.clear();
            votes.iter_mut().for_each(|v| *v = 0);
            let mut beam_ids = Vec::with_capacity(run.len);
            let mut centre = [0.0f64; 2];
            for i in run.indices(n) {
                let b = &beams[i];
                beam_ids.push(b.id);
                votes[b.id.laser as usize] += 1;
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
            let laser_xy = self.hist.laser_poses[laser]
                .map(|p| p.inverse_transform_point(centre))
                .unwrap_or(centre);
            let (instants, p_new) = pnew_block(grid, &cells, n_max, t_before, &mut self.scratch);
            out.push(Pattern {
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
            });
        }
        out
    }
}
