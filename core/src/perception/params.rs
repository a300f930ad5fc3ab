//! The front end's settings ([`PerceptionParams`], a scenario's `[perception]` table) and
//! errors ([`PerceptionError`]); [`PerceptionParams::check`] names a bad setting.

use crate::candidates::Candidates;
use crate::icp::IcpParams;
use crate::scan::{ErrorValues, Pose2, ScanError};
use crate::segment::SegmentParams;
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
    /// Instants a hit cell keeps its hit from the beams that cross it: a cell hit in the last
    /// `hold_hits` instants is not cleared (default 0, the paper's inverse sensor model). A
    /// furniture leg thinner than a cell is hit by some beams and passed by others in the same
    /// cell; without a hold, those pass it free and its next hit reads as new.
    pub hold_hits: usize,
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
    /// ICP: a scan that repeats the key scan beam for beam has not moved: when at least this
    /// share of the beams that hit in both lie within [`UNMOVED_TOLERANCE_M`] of the key scan's
    /// ranges, the pose is kept and scan matching skipped (default 0.8; 0 = always match). A
    /// still scanner's background repeats itself up to noise, and only the people change;
    /// matching its jitter instead makes a still robot look as if it moved.
    pub icp_unmoved_share: f64,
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
    /// While the robot has stayed within `still_m` metres and `still_deg` degrees of its pose
    /// over the last `t_before` instants, it is still and `unseen_not_free` is not applied:
    /// a still scanner sees no surface for the first time unless what hid it moved, so an
    /// unobserved cell reads the paper's 0.5 (Eq. 1). Metres; default 0 (never still).
    pub still_m: f64,
    /// The heading part of `still_m`, degrees (default 2; read only when `still_m > 0`).
    pub still_deg: f64,
    /// A "no return" marks free space only this far from its laser, metres (default 0: up to
    /// `range_max`, the paper's reading). A real scanner also reports no return from dark or
    /// shiny surfaces and at grazing angles; clearing such a beam's whole length clears cells
    /// of objects that are there, which then read new at their next return.
    pub no_return_free_m: f32,
    /// How candidates are made: `minima` (the paper's local minima, default) or `segments`
    /// (every jump-distance segment of plausible width; see [`crate::candidates`]).
    #[serde(skip_serializing_if = "Candidates::is_minima")]
    pub candidates: Candidates,
    /// What a reading below a laser's `range_min` means (a scanner's error value, see
    /// [`ErrorValues`]): `unknown` (REP 117), `no-return`, or `auto` (default: decided from
    /// each scan, a run at an end of the field of view is the robot's body). Every reader keeps
    /// the log's raw ranges; the front end applies this one meaning to all of them.
    pub error_values: ErrorValues,
    /// With the target `moving`: a detection within `dwell_m` of a place of the odometry
    /// frame detected without a break since more than `dwell_s` ago is dropped (see
    /// [`crate::dwell`]). Metres (default [`DEFAULT_DWELL_M`]).
    pub dwell_m: f64,
    /// How long a place may be detected before its detections are dropped, seconds (default
    /// [`DEFAULT_DWELL_S`], 0: never; the wheelchair robot's scenarios set 3).
    pub dwell_s: f64,
    /// A place not detected for this long is forgotten, seconds (default
    /// [`DEFAULT_DWELL_GAP_S`]).
    pub dwell_gap_s: f64,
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
            hold_hits: 0,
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
            icp_unmoved_share: 0.8,
            free_margin_m: 0.0,
            max_range_m: 0.0,
            unseen_not_free: false,
            still_m: 0.0,
            still_deg: DEFAULT_STILL_DEG,
            no_return_free_m: 0.0,
            candidates: Candidates::Minima,
            error_values: ErrorValues::Auto,
            dwell_m: DEFAULT_DWELL_M,
            dwell_s: DEFAULT_DWELL_S,
            dwell_gap_s: DEFAULT_DWELL_GAP_S,
        }
    }
}

/// The default of [`PerceptionParams::dwell_m`], chosen with `dwell_s = 3` on the wheelchair
/// robot's simulated still and driving scenes (docs/dwell.md).
pub const DEFAULT_DWELL_M: f64 = 0.15;

/// The default of [`PerceptionParams::dwell_s`]: 0, off, the paper's detector (docs/dwell.md:
/// in a crowd, walkers following each other renew a place and are dropped).
pub const DEFAULT_DWELL_S: f64 = 0.0;

/// The default of [`PerceptionParams::dwell_gap_s`] (docs/dwell.md).
pub const DEFAULT_DWELL_GAP_S: f64 = 3.0;

/// How close a range must be to the key scan's on the same beam to count as repeated by
/// [`PerceptionParams::icp_unmoved_share`], metres.
pub const UNMOVED_TOLERANCE_M: f32 = 0.05;

/// The default of [`PerceptionParams::still_deg`].
pub const DEFAULT_STILL_DEG: f64 = 2.0;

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
pub(super) fn grid_side_cells(side_m: f32, cell_size_m: f32) -> Result<usize, PerceptionError> {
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

/// Checks that setting `field` is finite and not negative; the error shows `v` as written
/// in its own type.
fn non_negative<T: Copy + Into<f64> + std::fmt::Display>(
    field: &'static str,
    v: T,
) -> Result<(), PerceptionError> {
    let x: f64 = v.into();
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(param(field, format!("must be finite and >= 0, got {v}")))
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
        if self.hold_hits > 64 {
            return Err(param(
                "hold_hits",
                format!("must be in 0..=64 instants, got {}", self.hold_hits),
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
        non_negative("min_gap_m", self.min_gap_m)?;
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
            non_negative(field, v)?;
        }
        non_negative("icp_prior_weight", self.icp_prior_weight)?;
        non_negative("still_m", self.still_m)?;
        let u = self.icp_unmoved_share;
        if !(0.0..=1.0).contains(&u) {
            return Err(param(
                "icp_unmoved_share",
                format!("must be in [0, 1], got {u}"),
            ));
        }
        non_negative("still_deg", self.still_deg)?;
        for (field, v) in [
            ("dwell_m", self.dwell_m),
            ("dwell_s", self.dwell_s),
            ("dwell_gap_s", self.dwell_gap_s),
        ] {
            non_negative(field, v)?;
        }
        if self.icp_max_iterations == 0 {
            return Err(param("icp_max_iterations", "must be > 0"));
        }
        Ok(())
    }

    /// The dwell filter's settings ([`crate::dwell`]).
    pub fn dwell(&self) -> crate::dwell::DwellParams {
        crate::dwell::DwellParams {
            radius_m: self.dwell_m,
            hold_s: self.dwell_s,
            gap_s: self.dwell_gap_s,
        }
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

    /// Whether the robot is still by `still_m` and `still_deg`: `recent` holds its poses of
    /// the last `t_before + 1` instants, the present one last (fewer: not still yet).
    pub fn still(&self, recent: &[Pose2]) -> bool {
        let Some(now) = recent.last() else {
            return false;
        };
        self.still_m > 0.0
            && recent.len() > self.t_before
            && recent.iter().all(|p| {
                (p.x - now.x).hypot(p.y - now.y) <= self.still_m
                    && crate::scan::normalize_angle(p.theta - now.theta)
                        .abs()
                        .to_degrees()
                        <= self.still_deg
            })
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
