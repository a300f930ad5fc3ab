//! The pattern: a local minimum of the range histogram with its `P_new` block.
//!
//! This is the interface between perception (which builds patterns from scans) and the QFTR
//! model (which classifies them). See `paper-notes.md`, "The pattern".

use serde::{Deserialize, Serialize};

/// One beam of an instant: which scan, which beam of that scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct BeamId {
    /// Position of the scan in the slice given to `Perception::update` (the rig index when
    /// every laser is sampled at every instant, in rig order, as in the simulator's frames).
    pub laser: u16,
    /// Index of the beam in that laser's scan.
    pub beam: u16,
}

/// A `t_b x cells` view of `P_new` values for one `n_neighbors`: row `t_b - 1` holds the
/// values of every cell of the pattern `t_b` scans before now. Only instants for which history
/// exists are present (`instants() <= T_BEFORE`).
#[derive(Clone, Copy, Debug)]
pub struct PnewView<'a> {
    values: &'a [f32],
    cells: usize,
    instants: usize,
}

impl<'a> PnewView<'a> {
    /// Wraps `values` (row-major, `instants` rows of `cells` values).
    ///
    /// # Panics
    /// If `values.len() != instants * cells`.
    pub fn new(values: &'a [f32], cells: usize, instants: usize) -> Self {
        assert_eq!(values.len(), cells * instants, "P_new view size mismatch");
        Self {
            values,
            cells,
            instants,
        }
    }

    /// Number of cells of the pattern (the `w` index of Eq. 6).
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Number of instants with history (`t_b = 1..=instants()`).
    pub fn instants(&self) -> usize {
        self.instants
    }

    /// Values of every cell at `t_b` (1-based) scans before now.
    pub fn row(&self, t_b: usize) -> &'a [f32] {
        let start = (t_b - 1) * self.cells;
        &self.values[start..start + self.cells]
    }

    /// All values, row-major.
    pub fn values(&self) -> &'a [f32] {
        self.values
    }
}

/// A local minimum of the merged range histogram, ready for the rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pattern {
    /// Depth jump to the background, the smaller of the two sides, metres (`gap`).
    pub gap: f32,
    /// Number of beams in the run (`beams`).
    pub beams: u32,
    /// The beams of the run, in histogram order.
    pub beam_ids: Vec<BeamId>,
    /// Number of distinct grid cells hit by the run's end points.
    pub n_cells: usize,
    /// `T_BEFORE`: instants stored per `n_neighbors` block.
    pub t_before: usize,
    /// `N_MAX`: `n_neighbors` runs over `0..=n_max`.
    pub n_max: usize,
    /// Instants for which history existed when the pattern was built (`<= t_before`).
    pub instants: usize,
    /// `P_new[n][t_b - 1][cell]` (Eq. 2), flattened; rows beyond `instants` are zero and
    /// never read.
    pub p_new: Vec<f32>,
    /// Rig index of the laser whose beams make most of the run (ties: the smaller index).
    pub laser: u16,
    /// Centre of the run's end points in that laser's frame (x forward, y left), metres.
    pub laser_xy: [f64; 2],
    /// Centre of the run's end points in the odometry frame, metres.
    pub odom_xy: [f64; 2],
    /// The run's end points and occlusion flags, for the geometric features
    /// (`crate::features`); empty in patterns stored before the field.
    #[serde(default, skip_serializing_if = "crate::features::Shape::is_empty")]
    pub shape: crate::features::Shape,
    /// Seen while the robot was still (`PerceptionParams::still_m`): a knowledge base with
    /// rules for a still robot scores it with those. Left out of the JSON when false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub still: bool,
}

/// The Eq. (10) summary of a pattern for a given `n_neighbors` and `t_b`: what seeds a
/// chromosome.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExampleSummary {
    /// `gap^l`.
    pub gap: f32,
    /// `nNeighbors^l`.
    pub n_neighbors: usize,
    /// `average_pnew^l`: mean of `P_new(t, t_b, n)` over the pattern's cells.
    pub average_pnew: f32,
    /// `percentage_cells^l`: fraction (0..=1) of cells whose `P_new` is over `average_pnew`.
    pub percentage_cells: f32,
    /// `t_b^l`.
    pub t_b: usize,
    /// `beams^l`.
    pub beams: u32,
}

impl Pattern {
    /// The pattern's width: the distance between the end points of its first and last beams
    /// (metres; NaN for a pattern built without its shape). What a rule's `leg_width` reads.
    pub fn width(&self) -> f32 {
        match (self.shape.points.first(), self.shape.points.last()) {
            (Some(a), Some(b)) => (a[0] - b[0]).hypot(a[1] - b[1]),
            _ => f32::NAN,
        }
    }

    /// The `P_new` view for window size `n_neighbors` (`<= n_max`), with the instants that
    /// have history.
    pub fn view(&self, n_neighbors: usize) -> PnewView<'_> {
        let block = self.t_before * self.n_cells;
        let start = n_neighbors * block;
        PnewView::new(
            &self.p_new[start..start + self.instants * self.n_cells],
            self.n_cells,
            self.instants,
        )
    }

    /// Eq. (10): the example summary for `n_neighbors` and `t_b` (1-based, `<= instants`).
    ///
    /// `percentage_cells` counts cells strictly over the average; a pattern whose cells all
    /// share one value counts all of them (every cell is "at" the average), so that a uniform
    /// pattern is not summarised as 0 %.
    pub fn summary(&self, n_neighbors: usize, t_b: usize) -> ExampleSummary {
        let row = if self.instants == 0 || self.n_cells == 0 {
            &[][..]
        } else {
            self.view(n_neighbors).row(t_b.clamp(1, self.instants))
        };
        let (average_pnew, percentage_cells) = if row.is_empty() {
            (0.0, 0.0)
        } else {
            let avg = row.iter().sum::<f32>() / row.len() as f32;
            // A tolerance keeps rounding of the mean from counting a cell equal to it.
            let over = row.iter().filter(|&&v| v > avg + 1e-6).count();
            let pct = if over == 0 {
                1.0
            } else {
                over as f32 / row.len() as f32
            };
            (avg, pct)
        };
        ExampleSummary {
            gap: self.gap,
            n_neighbors,
            average_pnew,
            percentage_cells,
            t_b,
            beams: self.beams,
        }
    }

    /// The `(n_neighbors, t_b)` pair with the largest `average_pnew` (ties: smallest n, then
    /// smallest t_b).
    pub fn best_summary(&self) -> ExampleSummary {
        let mut best = self.summary(0, 1);
        for n in 0..=self.n_max {
            for t_b in 1..=self.instants.max(1) {
                let s = self.summary(n, t_b);
                if s.average_pnew > best.average_pnew {
                    best = s;
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern() -> Pattern {
        // n_max = 1, t_before = 2, 3 cells, 2 instants.
        Pattern {
            still: false,
            gap: 0.5,
            beams: 4,
            beam_ids: vec![],
            n_cells: 3,
            t_before: 2,
            n_max: 1,
            instants: 2,
            p_new: vec![
                0.9, 0.6, 0.3, // n = 0, t_b = 1
                0.8, 0.8, 0.8, // n = 0, t_b = 2
                0.1, 0.2, 0.6, // n = 1, t_b = 1
                0.0, 0.0, 0.0, // n = 1, t_b = 2
            ],
            laser: 0,
            laser_xy: [0.0, 0.0],
            odom_xy: [0.0, 0.0],
            shape: Default::default(),
        }
    }

    #[test]
    fn views_pick_the_block_of_n() {
        let p = pattern();
        assert_eq!(p.view(0).row(2), &[0.8, 0.8, 0.8]);
        assert_eq!(p.view(1).row(1), &[0.1, 0.2, 0.6]);
    }

    #[test]
    fn eq10_summary_by_hand() {
        let p = pattern();
        let s = p.summary(0, 1);
        assert!((s.average_pnew - 0.6).abs() < 1e-6);
        // 0.9 only is strictly over 0.6.
        assert!((s.percentage_cells - 1.0 / 3.0).abs() < 1e-6);
        let s = p.summary(1, 1);
        assert!((s.average_pnew - 0.3).abs() < 1e-6);
        assert!((s.percentage_cells - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(p.summary(0, 2).percentage_cells, 1.0);
        let b = p.best_summary();
        assert_eq!((b.n_neighbors, b.t_b), (0, 2));
    }
}
