//! A uniform grid over static shapes, so that the cost of a laser scan or of a walker's
//! obstacle forces depends on what is near, not on the size of the plan: each shape is
//! listed in every cell its bounding box (grown by a query radius) touches.

use crate::geom::Shape2;
use crate::map::MapRaster;

/// The axis-aligned bounding box `[x0, y0, x1, y1]` of a shape.
pub(crate) fn bbox(s: &Shape2) -> [f64; 4] {
    match *s {
        Shape2::Circle { center, radius } => [
            center[0] - radius,
            center[1] - radius,
            center[0] + radius,
            center[1] + radius,
        ],
        Shape2::Box { center, half, yaw } => {
            let (sn, c) = yaw.sin_cos();
            let ex = (c * half[0]).abs() + (sn * half[1]).abs();
            let ey = (sn * half[0]).abs() + (c * half[1]).abs();
            [
                center[0] - ex,
                center[1] - ey,
                center[0] + ex,
                center[1] + ey,
            ]
        }
        Shape2::Segment { a, b } => [
            a[0].min(b[0]),
            a[1].min(b[1]),
            a[0].max(b[0]),
            a[1].max(b[1]),
        ],
    }
}

/// Cells of a grid over a set of items.
#[derive(Clone, Debug)]
pub(crate) struct Buckets {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
}

/// Most cells a grid has (a huge plan gets coarser cells).
const MAX_CELLS: f64 = 1.0e6;

impl Buckets {
    /// Lists each box of `boxes` (grown by `pad`) in the cells of side `cell` it touches.
    pub(crate) fn new(boxes: &[[f64; 4]], cell: f64, pad: f64) -> Self {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for r in boxes {
            b = [
                b[0].min(r[0]),
                b[1].min(r[1]),
                b[2].max(r[2]),
                b[3].max(r[3]),
            ];
        }
        if !b[0].is_finite() {
            b = [0.0, 0.0, 1.0, 1.0];
        }
        let (x0, y0) = (b[0] - pad, b[1] - pad);
        let (w, h) = (b[2] - b[0] + 2.0 * pad, b[3] - b[1] + 2.0 * pad);
        let cell = cell.max((w * h / MAX_CELLS).sqrt());
        let nx = ((w / cell).ceil() as usize).max(1);
        let ny = ((h / cell).ceil() as usize).max(1);
        let mut grid = Buckets {
            x0,
            y0,
            cell,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
        };
        for (k, r) in boxes.iter().enumerate() {
            let (i0, j0) = grid.cell_of([r[0] - pad, r[1] - pad]);
            let (i1, j1) = grid.cell_of([r[2] + pad, r[3] + pad]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    grid.cells[j * nx + i].push(k as u32);
                }
            }
        }
        grid
    }

    fn cell_of(&self, p: [f64; 2]) -> (usize, usize) {
        let i = ((p[0] - self.x0) / self.cell).floor();
        let j = ((p[1] - self.y0) / self.cell).floor();
        (
            (i.max(0.0) as usize).min(self.nx - 1),
            (j.max(0.0) as usize).min(self.ny - 1),
        )
    }

    /// The items listed in the cell holding `p` (every item whose grown box covers `p`, and
    /// some near it), in ascending order. Outside the grid: the nearest border cell's.
    pub(crate) fn at(&self, p: [f64; 2]) -> &[u32] {
        let (i, j) = self.cell_of(p);
        &self.cells[j * self.nx + i]
    }

    /// Every item listed in a cell that meets the square of half side `r` around `p`,
    /// ascending and without repeats, into `out`.
    pub(crate) fn within(&self, p: [f64; 2], r: f64, out: &mut Vec<u32>) {
        out.clear();
        let (i0, j0) = self.cell_of([p[0] - r, p[1] - r]);
        let (i1, j1) = self.cell_of([p[0] + r, p[1] + r]);
        for j in j0..=j1 {
            for i in i0..=i1 {
                out.extend_from_slice(&self.cells[j * self.nx + i]);
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

/// Static obstacles people steer around, with a grid for the ones near a walker, and a few
/// moving ones (the robot's footprint) that every query returns.
#[derive(Clone, Debug)]
pub(crate) struct Obstacles {
    shapes: Vec<Shape2>,
    grid: Buckets,
    /// A map's blocked cells: the nearest one is returned by every query.
    field: Option<crate::map_field::MapField>,
    /// Obstacles of this step only, returned by every query.
    pub(crate) extra: Vec<Shape2>,
}

/// Grid cell of the obstacle index, metres.
const OBSTACLE_CELL: f64 = 1.0;

impl Obstacles {
    /// Indexes `shapes` for queries within `reach` of a point.
    pub(crate) fn new(shapes: Vec<Shape2>, reach: f64) -> Self {
        let boxes: Vec<[f64; 4]> = shapes.iter().map(bbox).collect();
        Obstacles {
            grid: Buckets::new(&boxes, OBSTACLE_CELL, reach),
            shapes,
            field: None,
            extra: Vec::new(),
        }
    }

    /// [`Obstacles::new`] with a map's blocked cells, of which each query returns the nearest
    /// (see [`crate::map_field`]).
    pub(crate) fn with_map(shapes: Vec<Shape2>, reach: f64, map: Option<&MapRaster>) -> Self {
        let mut o = Self::new(shapes, reach);
        o.field = map.map(crate::map_field::MapField::new);
        o
    }

    /// Every obstacle within the index's reach of `p` (and maybe a few farther), static ones
    /// in their order, then a map's nearest blocked cell, then the extras.
    pub(crate) fn near(&self, p: [f64; 2]) -> impl Iterator<Item = Shape2> + '_ {
        self.grid
            .at(p)
            .iter()
            .map(|k| self.shapes[*k as usize])
            .chain(self.field.as_ref().and_then(|f| f.nearest(p)))
            .chain(self.extra.iter().copied())
    }

    /// The static obstacles.
    #[cfg(test)]
    pub(crate) fn all(&self) -> &[Shape2] {
        &self.shapes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_finds_every_box_within_reach() {
        let shapes: Vec<Shape2> = (0..50)
            .map(|k| Shape2::Circle {
                center: [k as f64 * 1.7, (k % 7) as f64 * 2.3],
                radius: 0.2,
            })
            .collect();
        let obs = Obstacles::new(shapes.clone(), 2.0);
        for k in 0..200 {
            let p = [k as f64 * 0.43 - 3.0, (k % 11) as f64 * 1.3 - 2.0];
            let near: Vec<Shape2> = obs.near(p).collect();
            for s in &shapes {
                if s.distance(p).0 < 2.0 - 0.3 {
                    assert!(near.contains(s), "{s:?} near {p:?}");
                }
            }
        }
        let boxes: Vec<[f64; 4]> = shapes.iter().map(bbox).collect();
        let b = Buckets::new(&boxes, 2.0, 0.0);
        let mut out = Vec::new();
        b.within([10.0, 5.0], 4.0, &mut out);
        for (k, r) in boxes.iter().enumerate() {
            let meets = r[2] >= 6.0 && r[0] <= 14.0 && r[3] >= 1.0 && r[1] <= 9.0;
            if meets {
                assert!(out.contains(&(k as u32)), "{k}");
            }
        }
        assert!(out.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn a_rotated_box_has_its_corners_in_its_bounding_box() {
        let s = Shape2::Box {
            center: [1.0, 2.0],
            half: [1.0, 0.2],
            yaw: 0.7,
        };
        let b = bbox(&s);
        for (u, v) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
            let p = crate::geom::rotate([u * 1.0, v * 0.2], 0.7);
            let q = [1.0 + p[0], 2.0 + p[1]];
            assert!(q[0] >= b[0] - 1e-12 && q[0] <= b[2] + 1e-12);
            assert!(q[1] >= b[1] - 1e-12 && q[1] <= b[3] + 1e-12);
        }
    }
}
