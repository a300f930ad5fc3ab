//! The nearest blocked cell of an occupancy map from anywhere on it, for walkers: a map of
//! thousands of wall pixels and specks is, to a walker, the one cell nearest to it.
//!
//! Each cell records its nearest blocked cell (occupied or unknown: nobody walks there), by
//! the two raster passes of Danielsson's vector propagation (*Euclidean distance mapping*,
//! Computer Graphics and Image Processing 14, 1980), exact but for rare ties of a cell or so.
//! A walker's obstacle is then that cell as a box: its repulsion is the nearest wall's,
//! whatever the number of pixels and specks drawn along the wall.

use crate::geom::Shape2;
use crate::map::{Cell, MapRaster};

/// Blocked cells farther than this from a cell are not recorded, metres.
const REACH_M: f64 = 3.0;

/// For every map cell, its nearest blocked cell within [`REACH_M`].
#[derive(Clone, Debug)]
pub(crate) struct MapField {
    origin: [f64; 2],
    res: f64,
    w: usize,
    h: usize,
    /// The nearest blocked cell's index, `u32::MAX` for none within reach.
    nearest: Vec<u32>,
}

impl MapField {
    /// The field of `map`'s occupied and unknown cells.
    pub(crate) fn new(map: &MapRaster) -> Self {
        let (w, h) = (map.width, map.height);
        let none = u32::MAX;
        // Per cell: its nearest seed's column and row (-1: none yet) and squared distance.
        let mut si = vec![-1i32; w * h];
        let mut sj = vec![-1i32; w * h];
        let mut d2 = vec![i64::MAX; w * h];
        for (k, c) in map.cells.iter().enumerate() {
            if *c != Cell::Free {
                si[k] = (k % w) as i32;
                sj[k] = (k / w) as i32;
                d2[k] = 0;
            }
        }
        let mut relax = |k: usize, i: i32, j: i32, n: usize| {
            if si[n] >= 0 {
                let d = i64::from(i - si[n]).pow(2) + i64::from(j - sj[n]).pow(2);
                if d < d2[k] {
                    d2[k] = d;
                    si[k] = si[n];
                    sj[k] = sj[n];
                }
            }
        };
        // Forward: from below and from the left; then backward: from above and the right.
        for j in 0..h {
            let jj = j as i32;
            for i in 0..w {
                let (k, ii) = (j * w + i, i as i32);
                if j > 0 {
                    relax(k, ii, jj, k - w);
                    if i > 0 {
                        relax(k, ii, jj, k - w - 1);
                    }
                    if i + 1 < w {
                        relax(k, ii, jj, k - w + 1);
                    }
                }
                if i > 0 {
                    relax(k, ii, jj, k - 1);
                }
            }
            for i in (0..w.saturating_sub(1)).rev() {
                let k = j * w + i;
                relax(k, i as i32, jj, k + 1);
            }
        }
        for j in (0..h).rev() {
            let jj = j as i32;
            for i in (0..w).rev() {
                let (k, ii) = (j * w + i, i as i32);
                if j + 1 < h {
                    relax(k, ii, jj, k + w);
                    if i + 1 < w {
                        relax(k, ii, jj, k + w + 1);
                    }
                    if i > 0 {
                        relax(k, ii, jj, k + w - 1);
                    }
                }
                if i + 1 < w {
                    relax(k, ii, jj, k + 1);
                }
            }
            for i in 1..w {
                let k = j * w + i;
                relax(k, i as i32, jj, k - 1);
            }
        }
        let reach2 = (REACH_M / map.resolution).powi(2);
        let nearest = (0..w * h)
            .map(|k| {
                if si[k] < 0 || d2[k] as f64 > reach2 {
                    none
                } else {
                    sj[k] as u32 * w as u32 + si[k] as u32
                }
            })
            .collect();
        MapField {
            origin: map.origin,
            res: map.resolution,
            w,
            h,
            nearest,
        }
    }

    /// The blocked cell nearest to `p` (within reach), as a box. Outside the map: none.
    pub(crate) fn nearest(&self, p: [f64; 2]) -> Option<Shape2> {
        let i = ((p[0] - self.origin[0]) / self.res).floor();
        let j = ((p[1] - self.origin[1]) / self.res).floor();
        if !(i >= 0.0 && j >= 0.0 && (i as usize) < self.w && (j as usize) < self.h) {
            return None;
        }
        let s = self.nearest[j as usize * self.w + i as usize];
        (s != u32::MAX).then(|| {
            let (si, sj) = ((s as usize % self.w) as f64, (s as usize / self.w) as f64);
            Shape2::Box {
                center: [
                    self.origin[0] + (si + 0.5) * self.res,
                    self.origin[1] + (sj + 0.5) * self.res,
                ],
                half: [self.res / 2.0, self.res / 2.0],
                yaw: 0.0,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_knows_its_nearest_blocked_cell() {
        let (w, h) = (90usize, 70usize);
        let mut cells = vec![Cell::Free; w * h];
        for k in 0..60usize {
            let c = (k * 7919 + 13) % (w * h);
            cells[c] = if k % 5 == 0 {
                Cell::Unknown
            } else {
                Cell::Occupied
            };
        }
        for i in 10..60 {
            cells[40 * w + i] = Cell::Occupied;
        }
        let map = MapRaster {
            resolution: 0.05,
            origin: [1.0, -2.0],
            width: w,
            height: h,
            cells,
        };
        let f = MapField::new(&map);
        let blocked: Vec<usize> = (0..w * h).filter(|&k| map.cells[k] != Cell::Free).collect();
        let mut off = 0;
        for j in 0..h {
            for i in 0..w {
                let p = [
                    1.0 + (i as f64 + 0.5) * 0.05,
                    -2.0 + (j as f64 + 0.5) * 0.05,
                ];
                let best = blocked
                    .iter()
                    .map(|&s| ((s % w) as f64 - i as f64).hypot((s / w) as f64 - j as f64) * 0.05)
                    .fold(f64::INFINITY, f64::min);
                match f.nearest(p) {
                    Some(b) => {
                        let d = crate::geom::norm(crate::geom::sub(b.center(), p));
                        assert!(d <= REACH_M + 1e-9 && d >= best - 1e-9, "{i},{j}");
                        // Vector propagation is exact but for ties within a cell or so.
                        if d > best + 1e-9 {
                            off += 1;
                            assert!(d < best + 0.05, "{i},{j}: {d} vs {best}");
                        }
                    }
                    None => assert!(best > REACH_M - 0.05, "{i},{j}: {best}"),
                }
            }
        }
        assert!(off * 100 < w * h, "{off} cells not the nearest");
        assert!(f.nearest([0.0, 0.0]).is_none());
    }
}
