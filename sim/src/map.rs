//! ROS `map_server` occupancy maps as raster images ([`MapRaster`]), cleaned of SLAM noise
//! and merged into rectangles for the floor plan (the crate's `plan` module).
//!
//! An occupancy map becomes geometry as the ROS navigation stack reads it: a cell is occupied,
//! free or unknown by `map_server`'s thresholds. SLAM noise is cleaned first: occupied specks
//! smaller than `map.speck_m2` become free, and a morphological closing of the occupied cells
//! (a square of side `map.close_m`) fills the thin free streaks that beams through windows
//! and gaps leave across walls. The occupied cells are then merged into rectangles (runs of
//! a row, stacked while the next row has the same run), each a wall box whose four faces are
//! wall segments. Unknown cells are **not walkable** (people keep out of them as of a wall),
//! but **beams pass them**: unknown is space the mapping laser never saw (beyond its range, or
//! behind glass), not something that returns light.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

/// One cell of an occupancy map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Cell {
    /// Free space.
    Free,
    /// An obstacle.
    Occupied,
    /// Never observed.
    Unknown,
}

/// An occupancy map as a raster image: what `qftr-scenarios` reads from a ROS map (rows from
/// the bottom: cell `(i, j)` covers `x in origin.x + [i, i + 1) * resolution`, `y` likewise
/// with `j`). Not the detector's log-odds grid ([`qftr_core::grid::OccupancyGrid`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapRaster {
    /// Side of a cell, metres.
    pub resolution: f64,
    /// The map frame's coordinates of the lower-left corner of cell (0, 0), metres.
    pub origin: [f64; 2],
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major cells, the bottom row first.
    pub cells: Vec<Cell>,
}

impl MapRaster {
    fn at(&self, i: usize, j: usize) -> Cell {
        self.cells[j * self.width + i]
    }

    /// The map with SLAM noise cleaned: occupied components of fewer than `speck_m2` become
    /// free, then the occupied cells are closed by a square of side `close_m`.
    pub fn cleaned(&self, speck_m2: f64, close_m: f64) -> MapRaster {
        let (w, h) = (self.width, self.height);
        let mut out = self.clone();
        let min_cells = (speck_m2 / (self.resolution * self.resolution)).round() as usize;
        if min_cells > 1 {
            let mut seen = vec![false; w * h];
            let mut stack = Vec::new();
            let mut comp = Vec::new();
            for start in 0..w * h {
                if seen[start] || self.cells[start] != Cell::Occupied {
                    continue;
                }
                seen[start] = true;
                stack.push(start);
                comp.clear();
                while let Some(c) = stack.pop() {
                    comp.push(c);
                    let (i, j) = ((c % w) as i64, (c / w) as i64);
                    for dj in -1..=1 {
                        for di in -1..=1 {
                            let (ni, nj) = (i + di, j + dj);
                            if ni < 0 || nj < 0 || ni >= w as i64 || nj >= h as i64 {
                                continue;
                            }
                            let n = nj as usize * w + ni as usize;
                            if !seen[n] && self.cells[n] == Cell::Occupied {
                                seen[n] = true;
                                stack.push(n);
                            }
                        }
                    }
                }
                if comp.len() < min_cells {
                    for &c in &comp {
                        out.cells[c] = Cell::Free;
                    }
                }
            }
        }
        let k = ((close_m / self.resolution / 2.0).round() as usize).min(50);
        if k > 0 {
            let occ: Vec<bool> = out.cells.iter().map(|c| *c == Cell::Occupied).collect();
            let dilated = box_filter(&occ, w, h, k, true);
            let closed = box_filter(&dilated, w, h, k, false);
            for (c, &o) in out.cells.iter_mut().zip(&closed) {
                if o && *c != Cell::Occupied {
                    *c = Cell::Occupied;
                }
            }
        }
        out
    }

    /// The cells equal to `what` as few axis-aligned rectangles `[x0, y0, x1, y1]` (map frame,
    /// metres): runs along each row, stacked while the rows above have the same run.
    pub fn rectangles(&self, what: Cell) -> Vec<[f64; 4]> {
        let (w, h) = (self.width, self.height);
        // Open rectangles: (i0, i1 exclusive, j0).
        let mut open: Vec<(usize, usize, usize)> = Vec::new();
        let mut done = Vec::new();
        for j in 0..=h {
            let mut runs = Vec::new();
            if j < h {
                let mut i = 0;
                while i < w {
                    if self.at(i, j) == what {
                        let s = i;
                        while i < w && self.at(i, j) == what {
                            i += 1;
                        }
                        runs.push((s, i));
                    } else {
                        i += 1;
                    }
                }
            }
            let mut next = Vec::new();
            for (i0, i1, j0) in open.drain(..) {
                if let Some(k) = runs.iter().position(|r| *r == (i0, i1)) {
                    runs.remove(k);
                    next.push((i0, i1, j0));
                } else {
                    done.push((i0, i1, j0, j));
                }
            }
            next.extend(runs.into_iter().map(|(a, b)| (a, b, j)));
            open = next;
        }
        let r = self.resolution;
        done.into_iter()
            .map(|(i0, i1, j0, j1)| {
                [
                    self.origin[0] + i0 as f64 * r,
                    self.origin[1] + j0 as f64 * r,
                    self.origin[0] + i1 as f64 * r,
                    self.origin[1] + j1 as f64 * r,
                ]
            })
            .collect()
    }
}

/// Dilation (`max`) or erosion (`!max`) of a binary image by a square of half side `k`
/// (separable: rows, then columns). Outside the image counts as unset for a dilation and as
/// set for an erosion (a closing leaves the border as it was).
fn box_filter(src: &[bool], w: usize, h: usize, k: usize, max: bool) -> Vec<bool> {
    let pass = |src: &[bool], along_x: bool| -> Vec<bool> {
        let mut out = vec![false; w * h];
        let (n_lines, len) = if along_x { (h, w) } else { (w, h) };
        for line in 0..n_lines {
            let idx = |t: usize| {
                if along_x { line * w + t } else { t * w + line }
            };
            // Running count of set cells in the window.
            let mut count = 0usize;
            let window = 2 * k + 1;
            for t in 0..(len + k) {
                if t < len && src[idx(t)] {
                    count += 1;
                }
                if t >= window && src[idx(t - window)] {
                    count -= 1;
                }
                if t >= k {
                    let c = t - k;
                    let lo = c.saturating_sub(k);
                    let hi = (c + k).min(len - 1);
                    let inside = hi - lo + 1;
                    out[idx(c)] = if max { count > 0 } else { count == inside };
                }
            }
        }
        out
    };
    let rows = pass(src, true);
    pass(&rows, false)
}

/// The map of a scenario, shared between clones of its configuration.
pub type SharedGrid = Arc<MapRaster>;

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> MapRaster {
        // Rows as drawn: the first is the top.
        let height = rows.len();
        let width = rows[0].len();
        let mut cells = Vec::new();
        for r in rows.iter().rev() {
            for ch in r.chars() {
                cells.push(match ch {
                    '#' => Cell::Occupied,
                    '?' => Cell::Unknown,
                    _ => Cell::Free,
                });
            }
        }
        MapRaster {
            resolution: 0.1,
            origin: [-1.0, 2.0],
            width,
            height,
            cells,
        }
    }

    #[test]
    fn occupied_cells_merge_into_few_rectangles_that_cover_them_exactly() {
        let g = grid(&[
            "##########",
            "#........#",
            "#..###...#",
            "#..###...#",
            "#........#",
            "##########",
        ]);
        let rects = g.rectangles(Cell::Occupied);
        // Top and bottom rows, the two side columns between them, the block: 5.
        assert_eq!(rects.len(), 5, "{rects:?}");
        let area: f64 = rects.iter().map(|r| (r[2] - r[0]) * (r[3] - r[1])).sum();
        let cells = g.cells.iter().filter(|c| **c == Cell::Occupied).count();
        assert!((area - cells as f64 * 0.01).abs() < 1e-9);
        // The block: columns 3..6, rows 2..4 from the bottom.
        assert!(rects.iter().any(|r| {
            (r[0] - (-0.7)).abs() < 1e-9
                && (r[2] - (-0.4)).abs() < 1e-9
                && (r[1] - 2.2).abs() < 1e-9
                && (r[3] - 2.4).abs() < 1e-9
        }));
    }

    #[test]
    fn specks_go_and_thin_streaks_close() {
        let g = grid(&["#####.#####", "...........", ".....#.....", "..........."]);
        // One-cell speck (0.01 m^2) below 0.02 m^2 goes; the one-cell free gap in the wall
        // closes with a 0.2 m square (half side 1 cell).
        let c = g.cleaned(0.02, 0.2);
        assert_eq!(c.at(5, 1), Cell::Free, "speck removed");
        assert_eq!(c.at(5, 3), Cell::Occupied, "streak closed");
        // Free space elsewhere stays free.
        assert_eq!(c.at(2, 0), Cell::Free);
        assert_eq!(c.at(0, 2), Cell::Free);
        // Without cleaning both stay.
        let raw = g.cleaned(0.0, 0.0);
        assert_eq!(raw, g);
    }
}
