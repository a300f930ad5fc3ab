//! The perception pipeline: scans and odometry in, patterns out (issue 3).
//!
//! [`Perception`] is fed, in time order, the scans taken at one instant (one or several lasers
//! of any geometry) and the robot's odometry pose. Each [`Perception::update`]:
//! 1. validates the scans (REP 117 readings are classified, never rejected; a scan whose
//!    parameters are wrong is a typed error);
//! 2. optionally corrects the odometry pose by ICP ([`crate::icp`], `scan_matching`) against a
//!    key scan: the end points of an earlier instant whose cells were occupied over the whole
//!    history (static), replaced when the robot has moved `icp_keyframe_m` / `icp_keyframe_deg`
//!    from it; a correction beyond `icp_max_correction_*` keeps the odometry prediction;
//! 3. merges the scans into one histogram with end points in the odometry frame
//!    ([`crate::segment::Histogram`]);
//! 4. integrates the beams into the scrolling log-odds grid ([`crate::grid`]).
//!
//! [`Perception::patterns`] then segments the histogram into local minima and computes their
//! `P_new` blocks (Eq. 2, [`crate::pnew`]): only on the instants the caller samples.
//!
//! The settings ([`PerceptionParams`]) deserialise from a scenario's `[perception]` table with
//! defaults for every key; [`PerceptionParams::check`] names a bad one.
//!
//! # Example
//! ```
//! use qftr_core::perception::synthetic::{Scene, paper_rig, paper_scans};
//! use qftr_core::perception::{Perception, PerceptionParams};
//! use qftr_core::scan::Pose2;
//!
//! let mut hall = Scene::hall(-5.0, -3.0, 5.0, 3.0);
//! let robot = Pose2::default();
//! let mut p = Perception::new(PerceptionParams::default(), &paper_rig())?;
//! for _ in 0..5 {
//!     p.update(&paper_scans(&hall, robot), robot)?;
//! }
//! hall.circles.push(([1.5, 0.5], 0.06)); // a leg appears in free space
//! p.update(&paper_scans(&hall, robot), robot)?;
//! let patterns = p.patterns();
//! let leg = patterns.iter().find(|q| (q.odom_xy[0] - 1.45).abs() < 0.1).expect("a minimum");
//! // P_new(t, t_b = 1, n_neighbors = 0) is high on every cell of the leg.
//! assert!(leg.view(0).row(1).iter().all(|&v| v > 0.5));
//! # Ok::<(), qftr_core::perception::PerceptionError>(())
//! ```

use crate::candidates::Candidates;
use crate::features::Shape;
use crate::grid::{GridConfig, OccupancyGrid, Ray, fan_starts};
use crate::icp::{self, IcpParams, IcpReference, IcpResult};
use crate::pattern::Pattern;
use crate::pnew::{PnewScratch, pnew_block};
use crate::scan::{LaserMount, LaserScan, Pose2, Reading, ScanError, classify_range};
use crate::segment::{Histogram, Run, SegmentParams};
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
    /// Correct the odometry pose by ICP before each grid update (default false: on the
    /// simulator's scenarios, whose odometry drifts a few centimetres, the corrected pose is no
    /// closer to the true pose than odometry; its effect on accuracy is the learner's to
    /// measure).
    pub scan_matching: bool,
    /// With `scan_matching`, predict each pose by the motion scan matching found for the scan
    /// before (a constant-velocity model) instead of by odometry (default false). For logs
    /// without odometry, whose poses are all the same: the last motion is a far better guess
    /// of where a driving robot is than standing still.
    pub constant_velocity: bool,
    /// Consecutive ranges further apart than this start a new run of the histogram, metres
    /// (default 0.1).
    pub jump_m: f32,
    /// Smallest `gap` of a local minimum, metres (default 0.1).
    pub min_gap_m: f32,
    /// Widest local minimum (distance between its first and last end points), metres
    /// (default 1.0).
    pub max_width_m: f32,
    /// Narrowest local minimum (distance between its first and last end points), metres
    /// (default 0: any, one beam included). A leg is 0.1-0.15 m wide; one seen in part still
    /// spans about 0.05 m.
    pub min_width_m: f32,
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
    /// ICP: stiffness of the prior towards the odometry prediction (default 2.0; see
    /// [`crate::icp`]).
    pub icp_prior_weight: f64,
    /// ICP: a correction moving the pose further than this from the odometry prediction is
    /// rejected (the prediction is kept), metres (default 0.3).
    pub icp_max_correction_m: f64,
    /// ICP: likewise for heading, degrees (default 10).
    pub icp_max_correction_deg: f64,
    /// ICP: the reference (a key scan) is replaced once the robot is this far from where it
    /// was taken, metres (default 0.3); a still robot keeps matching the same key scan, so
    /// match errors do not accumulate.
    pub icp_keyframe_m: f64,
    /// ICP: likewise for heading, degrees (default 5).
    pub icp_keyframe_deg: f64,
    /// A beam marks free space only up to this distance short of its end point, metres
    /// (default 0: up to the end point's cell). A margin of the order of the range noise
    /// and a cell keeps a thin obstacle's cell from being cleared by the beams grazing it,
    /// which would make it read new again at every hit.
    pub free_margin_m: f32,
    /// Local minima whose nearest beam is farther than this from its laser give no pattern,
    /// metres (default 0: no limit). Past it a leg has too few beams to tell it from clutter.
    pub max_range_m: f32,
    /// Eq. (1) reads `1 - P_occ(t - t_b)` as "was free"; a cell never observed at
    /// `t - t_b` (log-odds exactly 0) reads 0.5 there, so every surface seen for the first
    /// time (a doorway, the far side of a post, a wall coming into range) is half "new". When
    /// `true`, an unobserved cell is not free: its `P_new` at that `t_b` is 0 for every
    /// window (the window's minimum includes the cell itself). Default false (the paper's
    /// reading).
    pub unseen_not_free: bool,
    /// A "no return" marks free space only this far from its laser, metres (default 0: up to
    /// `range_max`, the paper's reading). A real scanner also reports no return from dark or
    /// shiny surfaces and at grazing angles; clearing such a beam's whole length clears cells
    /// of objects that are there, which then read new at their next return.
    pub no_return_free_m: f32,
    /// How candidates are made: `minima` (the paper's local minima, default) or `segments`
    /// (every jump-distance segment of plausible width; see [`crate::candidates`]).
    #[serde(skip_serializing_if = "Candidates::is_minima")]
    pub candidates: Candidates,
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
            constant_velocity: false,
            jump_m: seg.jump_m,
            min_gap_m: seg.min_gap_m,
            max_width_m: seg.max_width_m,
            min_width_m: seg.min_width_m,
            l_occ: 7.0,
            l_free: -0.85,
            grid_side_m: 0.0,
            icp_max_iterations: icp.max_iterations,
            icp_max_correspondence_m: icp.max_correspondence_m,
            icp_final_correspondence_m: icp.final_correspondence_m,
            icp_min_correspondences: icp.min_correspondences,
            icp_prior_weight: icp.prior_weight,
            icp_max_correction_m: 0.3,
            icp_max_correction_deg: 10.0,
            icp_keyframe_m: 0.3,
            icp_keyframe_deg: 5.0,
            free_margin_m: 0.0,
            max_range_m: 0.0,
            unseen_not_free: false,
            no_return_free_m: 0.0,
            candidates: Candidates::Minima,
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

/// The most cells on a side of the scrolling grid (4096^2 cells take about 200 MB).
pub const MAX_GRID_SIDE_CELLS: usize = 4096;

/// Cells on a side of a grid `side_m` wide with cells of `cell_size_m`, or an error naming
/// the settings when that exceeds [`MAX_GRID_SIDE_CELLS`].
fn grid_side_cells(side_m: f32, cell_size_m: f32) -> Result<usize, PerceptionError> {
    let cells = (side_m as f64 / cell_size_m as f64).ceil();
    if cells > MAX_GRID_SIDE_CELLS as f64 {
        return Err(param(
            "cell_size_m",
            format!(
                "a {side_m} m grid of {cell_size_m} m cells needs {cells} cells a side, more \
                 than {MAX_GRID_SIDE_CELLS}: use larger cells or a smaller grid_side_m"
            ),
        ));
    }
    Ok(cells as usize)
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
        let positive: [(&'static str, f64); 7] = [
            ("icp_keyframe_m", self.icp_keyframe_m),
            ("icp_keyframe_deg", self.icp_keyframe_deg),
            ("icp_max_correction_m", self.icp_max_correction_m),
            ("icp_max_correction_deg", self.icp_max_correction_deg),
            ("jump_m", self.jump_m as f64),
            ("max_width_m", self.max_width_m as f64),
            ("l_occ", self.l_occ as f64),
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
        for (field, v) in [
            ("icp_max_correspondence_m", self.icp_max_correspondence_m),
            (
                "icp_final_correspondence_m",
                self.icp_final_correspondence_m,
            ),
        ] {
            // ICP buckets its reference points by this distance: a tiny one would need an
            // absurd number of buckets.
            if !(0.01..=10.0).contains(&v) {
                return Err(param(field, format!("must be in [0.01, 10] m, got {v}")));
            }
        }
        let s = self.grid_side_m;
        if !(s.is_finite() && (s == 0.0 || (1.0..=500.0).contains(&s))) {
            return Err(param(
                "grid_side_m",
                format!("must be 0 (auto) or in [1, 500] m, got {s}"),
            ));
        }
        if s > 0.0 {
            grid_side_cells(s, c)?;
        }
        for (field, v) in [
            ("free_margin_m", self.free_margin_m),
            ("max_range_m", self.max_range_m),
            ("min_width_m", self.min_width_m),
            ("no_return_free_m", self.no_return_free_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(param(field, format!("must be finite and >= 0, got {v}")));
            }
        }
        let w = self.icp_prior_weight;
        if !(w.is_finite() && w >= 0.0) {
            return Err(param(
                "icp_prior_weight",
                format!("must be finite and >= 0, got {w}"),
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
            min_width_m: self.min_width_m,
        }
    }

    /// The ICP settings.
    pub fn icp(&self) -> IcpParams {
        IcpParams {
            max_iterations: self.icp_max_iterations,
            max_correspondence_m: self.icp_max_correspondence_m,
            final_correspondence_m: self.icp_final_correspondence_m,
            min_correspondences: self.icp_min_correspondences,
            prior_weight: self.icp_prior_weight,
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
    /// Per scan of the update: where each beam starts tracing free space.
    starts: Vec<Vec<f32>>,
    scratch: PnewScratch,
    last_odom: Option<Pose2>,
    /// The motion from the pose before the last update to the last pose (robot frame).
    last_step: Pose2,
    pose: Pose2,
    reference: Option<IcpReference>,
    /// The pose at which the reference (key scan) was taken.
    reference_pose: Pose2,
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
            starts: Vec::new(),
            scratch: PnewScratch::default(),
            last_odom: None,
            last_step: Pose2::default(),
            pose: Pose2::default(),
            reference: None,
            reference_pose: Pose2::default(),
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
                Some(_) if self.params.constant_velocity => self.pose.compose(&self.last_step),
                Some(prev) => self.pose.compose(&prev.inverse().compose(&odom)),
                None => odom,
            };
            match &self.reference {
                Some(reference) => {
                    let pts = self.robot_frame_points(&ordered);
                    match icp::align(reference, &pts, predicted, &self.params.icp()) {
                        Ok(r) if self.plausible(&r.pose, &predicted) => {
                            self.last_icp = Some(r);
                            r.pose
                        }
                        _ => predicted,
                    }
                }
                None => predicted,
            }
        } else {
            odom
        };
        if self.last_odom.is_some() {
            self.last_step = self.pose.inverse().compose(&pose);
        }
        self.pose = pose;
        self.last_odom = Some(odom);

        self.hist = Histogram::merge(scans, &self.rig, pose);
        self.build_rays(scans);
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
                    side_cells: grid_side_cells(side_m, self.params.cell_size_m)?,
                    l_occ: self.params.l_occ,
                    l_free: self.params.l_free,
                    t_before: self.params.t_before,
                };
                self.grid.insert(OccupancyGrid::new(cfg, [pose.x, pose.y]))
            }
        };
        grid.integrate([pose.x, pose.y], &self.rays);

        if self.params.scan_matching && self.needs_keyframe(pose) {
            // The reference keeps only static end points: cells occupied at every instant of
            // the history there is (up to T_BEFORE), so that moving people do not drag the
            // pose. The first instant has no history and keeps every end point.
            let grid = self.grid.as_ref().expect("integrated above");
            let mut hist = vec![0.0f32; grid.instants()];
            let pts: Vec<[f64; 2]> = self
                .hist
                .beams
                .iter()
                .filter(|b| b.hit)
                .filter(|b| {
                    grid.history(grid.cell_of(b.end), &mut hist);
                    hist.iter().all(|&l| l > 0.0)
                })
                .map(|b| b.end)
                .collect();
            // Buckets of half the pairing distance: 5 x 5 buckets per first-stage query.
            self.reference = Some(IcpReference::new(
                &pts,
                self.params.icp_max_correspondence_m / 2.0,
                IcpParams::default().normal_neighbour_m,
            ));
            self.reference_pose = pose;
        }
        self.ready = true;
        Ok(())
    }

    /// The rays of the histogram's beams for the grid, each starting where the fan of its
    /// scan stops covering it ([`fan_starts`]).
    fn build_rays(&mut self, scans: &[LaserScan]) {
        let cell = self.params.cell_size_m as f64;
        self.starts.resize(scans.len(), Vec::new());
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
            let first_angle = self.hist.laser_poses[s.laser].map_or(0.0, |p| p.theta) + s.angle_min;
            fan_starts(
                &seen,
                first_angle,
                s.angle_increment,
                cell,
                &mut self.starts[slot],
            );
        }
        self.rays.clear();
        for b in &self.hist.beams {
            let start = self.starts[b.id.laser as usize][b.id.beam as usize] as f64;
            let f = if b.range > 0.0 {
                (start / b.range as f64).min(1.0)
            } else {
                0.0
            };
            let origin = [
                b.origin[0] + f * (b.end[0] - b.origin[0]),
                b.origin[1] + f * (b.end[1] - b.origin[1]),
            ];
            let limit = self.params.no_return_free_m as f64;
            if !b.hit && limit > 0.0 && (b.range as f64) > limit {
                if start < limit {
                    let k = limit / b.range as f64;
                    self.rays.push(Ray {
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
            let margin = self.params.free_margin_m as f64;
            if b.hit && margin > 0.0 {
                // The end point's cell alone (a traversal from it to itself marks nothing
                // free), then free space up to `margin` short of it (no end point).
                self.rays.push(Ray {
                    origin: b.end,
                    end: b.end,
                    hit: true,
                });
                let (dx, dy) = (b.end[0] - origin[0], b.end[1] - origin[1]);
                let len = (dx * dx + dy * dy).sqrt();
                if len > margin {
                    let k = (len - margin) / len;
                    self.rays.push(Ray {
                        origin,
                        end: [origin[0] + k * dx, origin[1] + k * dy],
                        hit: false,
                    });
                }
            } else {
                self.rays.push(Ray {
                    origin,
                    end: b.end,
                    hit: b.hit,
                });
            }
        }
    }

    /// Whether the key scan must be replaced at `pose`: none yet (or an empty one), or the robot
    /// moved away from it.
    fn needs_keyframe(&self, pose: Pose2) -> bool {
        let Some(r) = &self.reference else {
            return true;
        };
        let k = self.reference_pose;
        r.len() < self.params.icp_min_correspondences
            || (pose.x - k.x).hypot(pose.y - k.y) > self.params.icp_keyframe_m
            || crate::scan::normalize_angle(pose.theta - k.theta)
                .abs()
                .to_degrees()
                > self.params.icp_keyframe_deg
    }

    /// Whether an ICP pose stays within the allowed correction of the odometry prediction.
    fn plausible(&self, pose: &Pose2, predicted: &Pose2) -> bool {
        let d = (pose.x - predicted.x).hypot(pose.y - predicted.y);
        let a = crate::scan::normalize_angle(pose.theta - predicted.theta)
            .abs()
            .to_degrees();
        d <= self.params.icp_max_correction_m && a <= self.params.icp_max_correction_deg
    }

    /// Obstacle end points of the scans in the robot's frame (for ICP).
    fn robot_frame_points(&self, scans: &[&LaserScan]) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        for s in scans {
            let mount = self.rig[s.laser].pose();
            for (i, &r) in s.ranges.iter().enumerate() {
                if let Reading::Hit(r) = classify_range(r, s.range_min, s.range_max) {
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
        let runs = self.params.candidates.runs(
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
        let max_range = self.params.max_range_m;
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
            let laser_xy = self.hist.laser_poses[laser]
                .map(|p| p.inverse_transform_point(centre))
                .unwrap_or(centre);
            let (instants, mut p_new) =
                pnew_block(grid, &cells, n_max, t_before, &mut self.scratch);
            if self.params.unseen_not_free {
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
            let shape = self.shape_of(&run, laser, &ranges, &hits);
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
                shape,
            });
        }
        out
    }

    /// The run's end points in the frame of `laser` and whether a nearer return lies just
    /// before its first or just after its last beam (histogram order; the ends of a
    /// non-circular histogram are not occluded).
    fn shape_of(&self, run: &Run, laser: usize, ranges: &[f32], hits: &[bool]) -> Shape {
        let beams = &self.hist.beams;
        let n = beams.len();
        let pose = self.hist.laser_poses[laser];
        let points = run
            .indices(n)
            .map(|i| {
                let e = beams[i].end;
                let q = pose.map(|p| p.inverse_transform_point(e)).unwrap_or(e);
                [q[0] as f32, q[1] as f32]
            })
            .collect();
        let circular = self.hist.circular;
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
}

/// Synthetic scenes (segments and circles) and noise-free scans of them, for tests and
/// benches.
pub mod synthetic {
    use crate::scan::{LaserMount, LaserScan, Pose2};

    /// Walls as segments and legs or posts as circles, in the odometry frame.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct Scene {
        /// Wall segments `[a, b]`.
        pub segments: Vec<[[f64; 2]; 2]>,
        /// Circles `(centre, radius)`.
        pub circles: Vec<([f64; 2], f64)>,
    }

    impl Scene {
        /// A rectangular hall `[x0, x1] x [y0, y1]`.
        pub fn hall(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
            Self {
                segments: vec![
                    [[x0, y0], [x1, y0]],
                    [[x1, y0], [x1, y1]],
                    [[x1, y1], [x0, y1]],
                    [[x0, y1], [x0, y0]],
                ],
                circles: Vec::new(),
            }
        }

        /// A corridor 3 m wide from x = -4 to x = 8 with end walls, door recesses and a
        /// square pillar: enough structure to fix every degree of freedom of a scan match.
        pub fn corridor() -> Self {
            let mut segments = vec![
                [[-4.0, -1.5], [2.0, -1.5]],
                [[2.0, -1.5], [2.0, -2.0]],
                [[2.0, -2.0], [3.0, -2.0]],
                [[3.0, -2.0], [3.0, -1.5]],
                [[3.0, -1.5], [8.0, -1.5]],
                [[-4.0, 1.5], [5.0, 1.5]],
                [[5.0, 1.5], [5.0, 2.2]],
                [[5.0, 2.2], [6.2, 2.2]],
                [[6.2, 2.2], [6.2, 1.5]],
                [[6.2, 1.5], [8.0, 1.5]],
                [[8.0, -1.5], [8.0, 1.5]],
                [[-4.0, -1.5], [-4.0, 1.5]],
            ];
            let (cx, cy, h) = (4.0, 0.6, 0.15);
            segments.push([[cx - h, cy - h], [cx + h, cy - h]]);
            segments.push([[cx + h, cy - h], [cx + h, cy + h]]);
            segments.push([[cx + h, cy + h], [cx - h, cy + h]]);
            segments.push([[cx - h, cy + h], [cx - h, cy - h]]);
            Self {
                segments,
                circles: Vec::new(),
            }
        }

        /// The range from `o` along the unit direction `d` to the nearest obstacle within
        /// `max`.
        pub fn cast(&self, o: [f64; 2], d: [f64; 2], max: f64) -> Option<f64> {
            let mut best: Option<f64> = None;
            let mut keep = |t: f64| {
                if t > 1e-9 && t < max && best.is_none_or(|b| t < b) {
                    best = Some(t);
                }
            };
            for s in &self.segments {
                let (a, b) = (s[0], s[1]);
                let e = [b[0] - a[0], b[1] - a[1]];
                let den = d[0] * e[1] - d[1] * e[0];
                if den.abs() < 1e-12 {
                    continue;
                }
                let w = [a[0] - o[0], a[1] - o[1]];
                let t = (w[0] * e[1] - w[1] * e[0]) / den;
                let u = (w[0] * d[1] - w[1] * d[0]) / den;
                if (0.0..=1.0).contains(&u) {
                    keep(t);
                }
            }
            for &(c, r) in &self.circles {
                let w = [o[0] - c[0], o[1] - c[1]];
                let b = w[0] * d[0] + w[1] * d[1];
                let disc = b * b - (w[0] * w[0] + w[1] * w[1] - r * r);
                if disc >= 0.0 {
                    keep(-b - disc.sqrt());
                }
            }
            best
        }

        /// A noise-free scan of `beams` beams from `angle_min` in steps of `increment` by the
        /// laser `laser` mounted at `mount` on a robot at `robot`; misses read `range_max`.
        #[allow(clippy::too_many_arguments)]
        pub fn scan(
            &self,
            laser: usize,
            mount: &LaserMount,
            robot: Pose2,
            angle_min: f64,
            increment: f64,
            beams: usize,
            range_max: f32,
        ) -> LaserScan {
            let pose = robot.compose(&mount.pose());
            let ranges = (0..beams)
                .map(|i| {
                    let a = pose.theta + angle_min + i as f64 * increment;
                    self.cast([pose.x, pose.y], [a.cos(), a.sin()], range_max as f64)
                        .map_or(range_max, |r| r as f32)
                })
                .collect();
            LaserScan {
                laser,
                timestamp: 0.0,
                angle_min,
                angle_increment: increment,
                range_min: 0.02,
                range_max,
                ranges,
            }
        }
    }

    /// The paper's rig: a front laser at 40 cm facing forward and a rear one at 60 cm facing
    /// backward, 180 degrees each.
    pub fn paper_rig() -> Vec<LaserMount> {
        vec![
            LaserMount {
                x: 0.2,
                y: 0.0,
                yaw: 0.0,
                height: 0.4,
            },
            LaserMount {
                x: -0.2,
                y: 0.0,
                yaw: std::f64::consts::PI,
                height: 0.6,
            },
        ]
    }

    /// Both scans of [`paper_rig`] (361 beams of 0.5 degrees, 8 m) of `scene` from `robot`.
    pub fn paper_scans(scene: &Scene, robot: Pose2) -> Vec<LaserScan> {
        let inc = 0.5f64.to_radians();
        paper_rig()
            .iter()
            .enumerate()
            .map(|(l, m)| scene.scan(l, m, robot, -std::f64::consts::FRAC_PI_2, inc, 361, 8.0))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::synthetic::{Scene, paper_rig, paper_scans};
    use super::*;
    use crate::pattern::BeamId;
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
            let rays: Vec<Ray> = p
                .histogram()
                .beams
                .iter()
                .map(|b| Ray {
                    origin: b.origin,
                    end: b.end,
                    hit: b.hit,
                })
                .collect();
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
}
