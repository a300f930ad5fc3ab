//! Beams cast on an occupancy map's cells: the walls of a ROS map, however many pixels and
//! specks it has, at a cost that grows with the distance a beam travels, not with the map.
//!
//! A beam steps through free space by the distance to the nearest occupied cell, and stops at
//! the first occupied one. Every cell records its chessboard distance to the nearest occupied
//! cell, `r` (two raster passes); the square of cells `r - 1` around it is then free, and the
//! beam jumps to where it leaves that square ("proximity clouds", Cohen and Sheffer, *The
//! Visual Computer* 10, 1994). Across an open hall a beam takes a few jumps; along a wall it
//! steps cell by cell. The geometry is the occupied cells' union, the same as the rectangles
//! the plan makes of them (`MapRaster::rectangles`): a hit is where the beam enters the first
//! occupied cell, 0 when it starts inside one.

use crate::map::{Cell, MapRaster};

/// An occupancy map's occupied cells, ready for beams.
#[derive(Clone, Debug)]
pub(crate) struct RasterCaster {
    origin: [f64; 2],
    res: f64,
    w: usize,
    h: usize,
    /// Per cell, in one 5-byte record so that a step reads memory once:
    /// - `[0]`: the chessboard distance to the nearest occupied cell in cells (0: occupied),
    ///   capped at 255;
    /// - `[1..5]`: how many cells from it along its row (+x, -x) and its column (+y, -y) are
    ///   free, itself included, capped at 255: a beam along a wall's row skips to the run's
    ///   end or to where it leaves the row, whichever is nearer (a capped run ends in free
    ///   space, and the beam steps on from there).
    cells: Vec<[u8; 5]>,
}

/// The lesser of two exits. No exit is NaN, so a plain comparison gives `f64::min`'s value
/// without its NaN handling, a third of a step's instructions. A zero direction component makes
/// every exit on its axis +inf: the cell holds the ray's line there, and `k >= 1` cells out is
/// past it. Any other component, a beam's cosine or sine, is far from the subnormals whose
/// reciprocal would be infinite.
fn least(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// The greater of two exits (see [`least`]).
fn most(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// A little past a border, so that the point found lies in the next cell (in cells).
const NUDGE: f64 = 1e-9;

impl RasterCaster {
    /// The caster of `map`'s occupied cells (`None` when it has none).
    pub(crate) fn new(map: &MapRaster) -> Option<Self> {
        let (w, h) = (map.width, map.height);
        if !map.cells.contains(&Cell::Occupied) {
            return None;
        }
        let mut clear: Vec<u8> = map
            .cells
            .iter()
            .map(|c| if *c == Cell::Occupied { 0 } else { u8::MAX })
            .collect();
        let relax = |clear: &mut Vec<u8>, k: usize, n: usize| {
            let v = clear[n].saturating_add(1);
            if v < clear[k] {
                clear[k] = v;
            }
        };
        for j in 0..h {
            for i in 0..w {
                let k = j * w + i;
                if i > 0 {
                    relax(&mut clear, k, k - 1);
                }
                if j > 0 {
                    relax(&mut clear, k, k - w);
                    if i > 0 {
                        relax(&mut clear, k, k - w - 1);
                    }
                    if i + 1 < w {
                        relax(&mut clear, k, k - w + 1);
                    }
                }
            }
        }
        for j in (0..h).rev() {
            for i in (0..w).rev() {
                let k = j * w + i;
                if i + 1 < w {
                    relax(&mut clear, k, k + 1);
                }
                if j + 1 < h {
                    relax(&mut clear, k, k + w);
                    if i + 1 < w {
                        relax(&mut clear, k, k + w + 1);
                    }
                    if i > 0 {
                        relax(&mut clear, k, k + w - 1);
                    }
                }
            }
        }
        let mut runs = vec![[0u8; 4]; w * h];
        let free = |k: usize| clear[k] != 0;
        for j in 0..h {
            let row = j * w;
            for i in (0..w).rev() {
                let k = row + i;
                runs[k][0] = if !free(k) {
                    0
                } else if i + 1 < w {
                    runs[k + 1][0].saturating_add(1)
                } else {
                    1
                };
            }
            for i in 0..w {
                let k = row + i;
                runs[k][1] = if !free(k) {
                    0
                } else if i > 0 {
                    runs[k - 1][1].saturating_add(1)
                } else {
                    1
                };
            }
        }
        for j in (0..h).rev() {
            for i in 0..w {
                let k = j * w + i;
                runs[k][2] = if !free(k) {
                    0
                } else if j + 1 < h {
                    runs[k + w][2].saturating_add(1)
                } else {
                    1
                };
            }
        }
        for j in 0..h {
            for i in 0..w {
                let k = j * w + i;
                runs[k][3] = if !free(k) {
                    0
                } else if j > 0 {
                    runs[k - w][3].saturating_add(1)
                } else {
                    1
                };
            }
        }
        let cells = clear
            .iter()
            .zip(&runs)
            .map(|(c, r)| [*c, r[0], r[1], r[2], r[3]])
            .collect();
        Some(RasterCaster {
            origin: map.origin,
            res: map.resolution,
            w,
            h,
            cells,
        })
    }

    /// Distance along `origin + t * dir` (`dir` a unit vector) to the first occupied cell, up
    /// to `max_t`; 0 when the origin is in one.
    pub(crate) fn ray(&self, origin: [f64; 2], dir: [f64; 2], max_t: f64) -> Option<f64> {
        if !(dir[0].is_finite()
            && dir[1].is_finite()
            && origin[0].is_finite()
            && origin[1].is_finite())
        {
            return None;
        }
        // The map in cell units.
        let o = [
            (origin[0] - self.origin[0]) / self.res,
            (origin[1] - self.origin[1]) / self.res,
        ];
        let (w, h) = (self.w as f64, self.h as f64);
        // Clip the ray to the map's rectangle.
        let (mut t, mut t1) = (0.0f64, max_t / self.res);
        for (oa, da, hi) in [(o[0], dir[0], w), (o[1], dir[1], h)] {
            if da == 0.0 {
                if oa < 0.0 || oa >= hi {
                    return None;
                }
            } else {
                let (a, b) = ((0.0 - oa) / da, (hi - oa) / da);
                t = t.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        // Per axis: the reciprocal of the direction (infinite along the other axis), the way
        // the ray goes (`s`, +1 or -1) and which border of a square `k` cells out it leaves by:
        // `i + s * k + c`, the upper one (`c` = 0) going up, the lower one (`c` = 1) going down.
        // Along an axis (a zero component), the upper border: an infinite exit on that axis.
        let recip = |d: f64| if d == 0.0 { f64::INFINITY } else { 1.0 / d };
        let inv = [recip(dir[0]), recip(dir[1])];
        let (sx, cx, run_x) = if dir[0] >= 0.0 { (1, 0, 1) } else { (-1, 1, 2) };
        let (sy, cy, run_y) = if dir[1] >= 0.0 { (1, 0, 3) } else { (-1, 1, 4) };
        while t <= t1 {
            let p = [o[0] + dir[0] * (t + NUDGE), o[1] + dir[1] * (t + NUDGE)];
            // In the map (the clip above keeps p within a nudge of it): truncation is floor.
            if !(p[0] >= 0.0 && p[1] >= 0.0 && p[0] < w && p[1] < h) {
                return None;
            }
            let (i, j) = (p[0] as i64, p[1] as i64);
            let cell = self.cells.get(j as usize * self.w + i as usize)?;
            let r = i64::from(cell[0]);
            if r == 0 {
                return Some(t * self.res);
            }
            // Three free rectangles hold the cell: the square of cells [i - r + 1, i + r - 1]
            // x [j - r + 1, j + r - 1], the free run along the row and the one along the
            // column. The beam goes on from the farthest of their exits.
            let exit_x = |k: i64| ((i + sx * k + cx) as f64 - o[0]) * inv[0];
            let exit_y = |k: i64| ((j + sy * k + cy) as f64 - o[1]) * inv[1];
            let square = least(exit_x(r), exit_y(r));
            let row = least(exit_x(i64::from(cell[run_x])), exit_y(1));
            let column = least(exit_y(i64::from(cell[run_y])), exit_x(1));
            let exit = most(most(square, row), column);
            t = if exit > t + NUDGE { exit } else { t + NUDGE };
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Shape2;

    /// A map of specks, walls and blocks, 0.05 m cells, with its rectangles as shapes.
    fn map() -> MapRaster {
        let (w, h) = (157usize, 121usize);
        let mut cells = vec![Cell::Free; w * h];
        let mut put = |i: usize, j: usize, c: Cell| cells[j * w + i] = c;
        for i in 0..w {
            put(i, 0, Cell::Occupied);
            put(i, h - 1, Cell::Occupied);
        }
        for j in 0..h {
            put(0, j, Cell::Occupied);
            put(w - 1, j, Cell::Occupied);
        }
        // A wall with a gap, a block, specks and unknown cells (beams pass those).
        for j in 20..100 {
            if !(50..53).contains(&j) {
                put(70, j, Cell::Occupied);
                put(71, j, Cell::Occupied);
            }
        }
        for j in 30..40 {
            for i in 100..120 {
                put(i, j, Cell::Occupied);
            }
        }
        for k in 0..40usize {
            put(5 + (k * 37) % 140, 5 + (k * 53) % 110, Cell::Occupied);
            put(3 + (k * 29) % 150, 3 + (k * 31) % 115, Cell::Unknown);
        }
        MapRaster {
            resolution: 0.05,
            origin: [-2.0, 1.0],
            width: w,
            height: h,
            cells,
        }
    }

    fn brute(shapes: &[Shape2], o: [f64; 2], d: [f64; 2], max_t: f64) -> Option<f64> {
        shapes
            .iter()
            .filter_map(|s| s.ray(o, d, max_t))
            .min_by(f64::total_cmp)
    }

    #[test]
    fn beams_on_the_cells_hit_the_rectangles_they_make() {
        let m = map();
        let shapes: Vec<Shape2> = m
            .rectangles(Cell::Occupied)
            .into_iter()
            .map(crate::plan::rect)
            .collect();
        let caster = RasterCaster::new(&m).unwrap();
        let mut hits = 0;
        for (k, o) in [
            [0.113, 2.007],
            [3.31, 4.12],
            [1.513, 3.522],
            [5.217, 6.509],
            [-1.93, 1.11],
        ]
        .into_iter()
        .enumerate()
        {
            for b in 0..720 {
                let a = (b as f64 * 0.5 + k as f64 * 0.13).to_radians();
                let d = [a.cos(), a.sin()];
                let fast = caster.ray(o, d, 6.0);
                let slow = brute(&shapes, o, d, 6.0);
                match (fast, slow) {
                    (Some(f), Some(s)) => {
                        assert!((f - s).abs() < 1e-9, "{o:?} beam {b}: {f} vs {s}");
                        hits += 1;
                    }
                    (None, None) => {}
                    _ => panic!("{o:?} beam {b}: {fast:?} vs {slow:?}"),
                }
            }
        }
        assert!(hits > 3000, "{hits}");
        // Along the axes and from outside the map (off the cell borders: a beam along a border
        // grazes the cells either side, and either answer is right).
        for (o, d) in [
            ([0.52, 3.01], [1.0, 0.0]),
            ([0.52, 3.01], [0.0, -1.0]),
            ([1.51, 1.52], [0.0, 1.0]),
            ([-5.0, 2.01], [1.0, 0.0]),
            ([-5.0, 2.01], [-1.0, 0.0]),
        ] {
            let (f, s) = (caster.ray(o, d, 20.0), brute(&shapes, o, d, 20.0));
            assert_eq!(f.is_some(), s.is_some(), "{o:?} {d:?}");
            if let (Some(f), Some(s)) = (f, s) {
                assert!((f - s).abs() < 1e-9, "{o:?} {d:?}: {f} vs {s}");
            }
        }
        // From inside an occupied cell: 0, as a solid shape.
        assert_eq!(caster.ray([-1.99, 1.01], [1.0, 0.0], 5.0), Some(0.0));
    }
}
