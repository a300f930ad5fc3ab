//! The front end's state over time: [`Perception`] validates each instant's scans, estimates
//! the robot's pose (odometry, or odometry corrected by ICP against a key scan), merges the
//! scans into a histogram and integrates them into the scrolling grid.

use super::params::{UNMOVED_TOLERANCE_M, grid_side_cells};
use super::{PerceptionError, PerceptionParams, free_space, patterns};
use crate::grid::{GridConfig, OccupancyGrid, Ray};
use crate::icp::{self, IcpParams, IcpReference, IcpResult};
use crate::pattern::Pattern;
use crate::pnew::PnewScratch;
use crate::scan::{LaserMount, LaserScan, Pose2, Reading, ScanError, classify_range};
use crate::segment::Histogram;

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
    /// The key scan's ranges, per rig laser (empty: none), for `icp_unmoved_share`.
    reference_ranges: Vec<Vec<f32>>,
    last_icp: Option<IcpResult>,
    /// The poses of the last `t_before + 1` updates, the present one last.
    recent: Vec<Pose2>,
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
            reference_ranges: Vec::new(),
            last_icp: None,
            recent: Vec::new(),
            ready: false,
        })
    }

    /// Whether the robot is still over the last `t_before` instants (by `still_m` and
    /// `still_deg`; never when `still_m` is 0).
    pub fn still(&self) -> bool {
        self.params.still(&self.recent)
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
        // One meaning of the scanners' error values for every reader and format.
        let applied: Vec<Option<LaserScan>> = scans
            .iter()
            .map(|s| self.params.error_values.apply(s))
            .collect();
        let read: Option<Vec<LaserScan>> = applied.iter().any(Option::is_some).then(|| {
            applied
                .into_iter()
                .zip(scans)
                .map(|(a, s)| a.unwrap_or_else(|| s.clone()))
                .collect()
        });
        let scans: &[LaserScan] = read.as_deref().unwrap_or(scans);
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
                // The scan repeats the key scan: the robot has not moved since.
                Some(_) if self.unmoved(&ordered) => self.pose,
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
        if self.recent.len() > self.params.t_before {
            self.recent.remove(0);
        }
        self.recent.push(pose);

        self.hist = Histogram::merge(scans, &self.rig, pose);
        free_space::beam_rays(
            &self.params,
            &self.hist,
            scans,
            &mut self.starts,
            &mut self.rays,
        );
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
                    hold_hits: self.params.hold_hits,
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
            self.reference_ranges = vec![Vec::new(); self.rig.len()];
            for s in &ordered {
                self.reference_ranges[s.laser] = s.ranges.clone();
            }
        }
        self.ready = true;
        Ok(())
    }

    /// Whether the scans repeat the key scan beam for beam (`icp_unmoved_share` of the beams
    /// that hit in both within [`UNMOVED_TOLERANCE_M`]; at least `icp_min_correspondences`
    /// such beams).
    fn unmoved(&self, scans: &[&LaserScan]) -> bool {
        let share = self.params.icp_unmoved_share;
        if share <= 0.0 {
            return false;
        }
        let (mut both, mut same) = (0usize, 0usize);
        for s in scans {
            let Some(key) = self.reference_ranges.get(s.laser) else {
                continue;
            };
            let hit =
                |r: f32| matches!(classify_range(r, s.range_min, s.range_max), Reading::Hit(_));
            for (&r, &k) in s.ranges.iter().zip(key) {
                if hit(r) && hit(k) {
                    both += 1;
                    same += ((r - k).abs() <= UNMOVED_TOLERANCE_M) as usize;
                }
            }
        }
        both >= self.params.icp_min_correspondences && same as f64 >= share * both as f64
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
        patterns::patterns_of(
            &self.params,
            self.still(),
            grid,
            &self.hist,
            self.rig.len(),
            &mut self.scratch,
        )
    }
}
