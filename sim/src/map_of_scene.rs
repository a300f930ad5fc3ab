//! A scene as a ROS occupancy map ([`MapRaster::of_scene`]), and the noise a SLAM map of it
//! would carry ([`MapRaster::with_slam_noise`]): rough wall edges, broken walls and speckle.
//!
//! This is how a generated building becomes a map of the kind a robot team builds with
//! gmapping or slam_toolbox, to stress the simulator on what such maps hold (thousands of
//! wall pixels, specks, gaps) and to hand a plan to tools that read ROS maps.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::map::{Cell, MapRaster};
use crate::scene::Scene;
use crate::spatial::bbox;

/// The noise of a SLAM map, per [`MapRaster::with_slam_noise`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlamNoise {
    /// Probability that a free cell beside a wall is drawn occupied (rough wall edges).
    pub roughness: f64,
    /// Gaps in the walls (1 to 3 cells cleared across a wall), per 10 m of wall.
    pub wall_gaps_per_10m: f64,
    /// Occupied specks (1 to 2 cells) in free space, per square metre of it.
    pub speckle_per_m2: f64,
}

impl Default for SlamNoise {
    fn default() -> Self {
        SlamNoise {
            roughness: 0.15,
            wall_gaps_per_10m: 0.5,
            speckle_per_m2: 0.05,
        }
    }
}

impl MapRaster {
    /// The scene's walls and the parts of its objects cut by a scan plane at `height`, as
    /// occupied cells of side `resolution` on free space; `margin_m` of unknown around it
    /// (what the mapping laser never saw). A cell is occupied when a wall face passes through
    /// it or a part covers its centre or lies within `0.71 * resolution` of it, so that a
    /// chair leg thinner than a cell is still one occupied cell, as a SLAM map draws it.
    pub fn of_scene(scene: &Scene, height: f64, resolution: f64, margin_m: f64) -> MapRaster {
        let parts: Vec<_> = scene
            .objects
            .iter()
            .flat_map(|o| o.parts.iter().filter(|p| p.visible_at(height)))
            .collect();
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut grow = |r: [f64; 4]| {
            b = [
                b[0].min(r[0]),
                b[1].min(r[1]),
                b[2].max(r[2]),
                b[3].max(r[3]),
            ];
        };
        for w in &scene.walls {
            grow([
                w[0][0].min(w[1][0]),
                w[0][1].min(w[1][1]),
                w[0][0].max(w[1][0]),
                w[0][1].max(w[1][1]),
            ]);
        }
        for p in &parts {
            grow(bbox(&p.shape));
        }
        if !b[0].is_finite() {
            b = [0.0, 0.0, scene.length_m.max(1.0), scene.width_m.max(1.0)];
        }
        let m = (margin_m / resolution).ceil() as usize;
        let origin = [b[0] - m as f64 * resolution, b[1] - m as f64 * resolution];
        let width = ((b[2] - b[0]) / resolution).ceil() as usize + 2 * m + 1;
        let height_cells = ((b[3] - b[1]) / resolution).ceil() as usize + 2 * m + 1;
        let mut cells = vec![Cell::Unknown; width * height_cells];
        for j in m..height_cells.saturating_sub(m) {
            for i in m..width.saturating_sub(m) {
                cells[j * width + i] = Cell::Free;
            }
        }
        let mut raster = MapRaster {
            resolution,
            origin,
            width,
            height: height_cells,
            cells,
        };
        for w in &scene.walls {
            let len = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            let steps = (len / (resolution * 0.25)).ceil().max(1.0) as usize;
            for s in 0..=steps {
                let t = s as f64 / steps as f64;
                let p = [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ];
                raster.set(p, Cell::Occupied);
            }
        }
        let reach = 0.71 * resolution;
        for p in &parts {
            let r = bbox(&p.shape);
            let (i0, j0) = raster.index_of([r[0] - reach, r[1] - reach]);
            let (i1, j1) = raster.index_of([r[2] + reach, r[3] + reach]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = raster.centre(i, j);
                    if p.shape.distance(c).0 <= reach {
                        raster.cells[j * width + i] = Cell::Occupied;
                    }
                }
            }
        }
        raster
    }

    /// The map with SLAM noise drawn from `seed`: free cells beside walls drawn occupied with
    /// probability `roughness`, then `wall_gaps_per_10m` gaps cleared across the walls (free
    /// runs of 1 to 3 cells through an occupied cell), then speckle in free space. Unknown
    /// cells stay unknown. The same map, noise and seed give the same cells.
    pub fn with_slam_noise(&self, noise: &SlamNoise, seed: u64) -> MapRaster {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, h) = (self.width, self.height);
        let mut out = self.clone();
        let occupied: Vec<usize> = (0..w * h)
            .filter(|&c| self.cells[c] == Cell::Occupied)
            .collect();
        let neighbours = |c: usize| {
            let (i, j) = ((c % w) as i64, (c / w) as i64);
            [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .into_iter()
                .map(move |(di, dj)| (i + di, j + dj))
                .filter(move |&(a, b)| a >= 0 && b >= 0 && a < w as i64 && b < h as i64)
                .map(move |(a, b)| b as usize * w + a as usize)
        };
        for &c in &occupied {
            for n in neighbours(c) {
                if self.cells[n] == Cell::Free && rng.random_bool(noise.roughness.clamp(0.0, 1.0)) {
                    out.cells[n] = Cell::Occupied;
                }
            }
        }
        let wall_m = occupied.len() as f64 * self.resolution;
        let gaps = (noise.wall_gaps_per_10m.max(0.0) * wall_m / 10.0).round() as usize;
        for _ in 0..gaps.min(occupied.len()) {
            let c = occupied[rng.random_range(0..occupied.len())];
            let (i, j) = ((c % w) as i64, (c / w) as i64);
            let along_x = rng.random_bool(0.5);
            let len = rng.random_range(1..=3i64);
            // Across the wall: clear the wall's thickness (up to 4 cells either side).
            for k in 0..len {
                for t in -4..=4i64 {
                    let (a, b) = if along_x {
                        (i + k, j + t)
                    } else {
                        (i + t, j + k)
                    };
                    if a >= 0 && b >= 0 && a < w as i64 && b < h as i64 {
                        let n = b as usize * w + a as usize;
                        if out.cells[n] == Cell::Occupied {
                            out.cells[n] = Cell::Free;
                        }
                    }
                }
            }
        }
        let free: Vec<usize> = (0..w * h).filter(|&c| out.cells[c] == Cell::Free).collect();
        let area = free.len() as f64 * self.resolution * self.resolution;
        let specks = (noise.speckle_per_m2.max(0.0) * area).round() as usize;
        for _ in 0..specks.min(free.len()) {
            let c = free[rng.random_range(0..free.len())];
            out.cells[c] = Cell::Occupied;
            if rng.random_bool(0.3)
                && let Some(n) = neighbours(c).find(|&n| out.cells[n] == Cell::Free)
            {
                out.cells[n] = Cell::Occupied;
            }
        }
        out
    }

    /// The map with `clean`'s cells restored within `radius` of the polyline `path`: where the
    /// mapping robot drove, its laser saw the floor free at close range, so a SLAM map has no
    /// speck or rough edge there that the plan itself does not have.
    pub fn restored_along(&self, clean: &MapRaster, path: &[[f64; 2]], radius: f64) -> MapRaster {
        let mut out = self.clone();
        if clean.width != self.width || clean.height != self.height {
            return out;
        }
        for leg in path.windows(2) {
            let s = crate::geom::Shape2::Segment {
                a: leg[0],
                b: leg[1],
            };
            let b = bbox(&s);
            let (i0, j0) = self.index_of([b[0] - radius, b[1] - radius]);
            let (i1, j1) = self.index_of([b[2] + radius, b[3] + radius]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    if s.distance(self.centre(i, j)).0 <= radius {
                        let k = j * self.width + i;
                        out.cells[k] = clean.cells[k];
                    }
                }
            }
        }
        out
    }

    /// The cell holding `p`, clamped to the map.
    fn index_of(&self, p: [f64; 2]) -> (usize, usize) {
        let i = ((p[0] - self.origin[0]) / self.resolution).floor();
        let j = ((p[1] - self.origin[1]) / self.resolution).floor();
        (
            (i.max(0.0) as usize).min(self.width - 1),
            (j.max(0.0) as usize).min(self.height - 1),
        )
    }

    /// The centre of cell `(i, j)`.
    fn centre(&self, i: usize, j: usize) -> [f64; 2] {
        [
            self.origin[0] + (i as f64 + 0.5) * self.resolution,
            self.origin[1] + (j as f64 + 0.5) * self.resolution,
        ]
    }

    fn set(&mut self, p: [f64; 2], c: Cell) {
        let (i, j) = self.index_of(p);
        self.cells[j * self.width + i] = c;
    }

    /// How many cells are `what`.
    pub fn count(&self, what: Cell) -> usize {
        self.cells.iter().filter(|c| **c == what).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Shape2;
    use crate::scene::{Part, StaticKind, StaticObject};

    fn room() -> Scene {
        Scene {
            length_m: 4.0,
            width_m: 3.0,
            opening_m: 0.0,
            walls: vec![
                [[0.0, 0.0], [4.0, 0.0]],
                [[4.0, 0.0], [4.0, 3.0]],
                [[4.0, 3.0], [0.0, 3.0]],
                [[0.0, 3.0], [0.0, 0.0]],
            ],
            objects: vec![StaticObject {
                id: 1,
                kind: StaticKind::Pole,
                footprint: Shape2::Circle {
                    center: [2.03, 1.51],
                    radius: 0.01,
                },
                parts: vec![
                    Part {
                        shape: Shape2::Circle {
                            center: [2.03, 1.51],
                            radius: 0.01,
                        },
                        z_min: 0.0,
                        z_max: 1.0,
                    },
                    // Above the scan plane: not in the map.
                    Part {
                        shape: Shape2::Box {
                            center: [1.0, 1.0],
                            half: [0.3, 0.3],
                            yaw: 0.0,
                        },
                        z_min: 1.5,
                        z_max: 2.0,
                    },
                ],
            }],
        }
    }

    #[test]
    fn a_room_rasterises_to_its_walls_a_thin_pole_and_an_unknown_margin() {
        let m = MapRaster::of_scene(&room(), 0.3, 0.1, 0.5);
        // 4 m + 2 x 0.5 m margin, one cell of slack.
        assert_eq!((m.width, m.height), (51, 41));
        assert_eq!(m.origin, [-0.5, -0.5]);
        // Walls: the cells along the four faces (x = 0 and x = 4 fall on cell borders, the
        // faces' cells on either side of them are the same few).
        let occ = m.count(Cell::Occupied);
        assert!((140..=160).contains(&occ), "{occ} occupied");
        // The pole, 1 cm thick, is one cell.
        let (i, j) = m.index_of([2.03, 1.51]);
        assert_eq!(m.cells[j * m.width + i], Cell::Occupied);
        // The box above the plane is not drawn.
        let (i, j) = m.index_of([1.0, 1.0]);
        assert_eq!(m.cells[j * m.width + i], Cell::Free);
        // The margin is unknown: 51 x 41 cells less the 41 x 31 inside.
        assert_eq!(m.count(Cell::Unknown), 51 * 41 - 41 * 31);
    }

    #[test]
    fn slam_noise_is_deterministic_and_adds_what_it_says() {
        let m = MapRaster::of_scene(&room(), 0.3, 0.05, 0.5);
        let noise = SlamNoise {
            roughness: 0.2,
            wall_gaps_per_10m: 2.0,
            speckle_per_m2: 1.0,
        };
        let a = m.with_slam_noise(&noise, 7);
        assert_eq!(a, m.with_slam_noise(&noise, 7));
        assert_ne!(a, m.with_slam_noise(&noise, 8));
        assert_eq!(a.count(Cell::Unknown), m.count(Cell::Unknown));
        // Rough edges add a fifth of the walls' inner neighbours (about 280 x 0.2), specks 1.3
        // cells per square metre (12 m^2), and the gaps (2.8 on 14 m of wall) take 2 to 18.
        let added = a.count(Cell::Occupied) as i64 - m.count(Cell::Occupied) as i64;
        assert!(added > 30 && added < 120, "{added}");
        let none = m.with_slam_noise(
            &SlamNoise {
                roughness: 0.0,
                wall_gaps_per_10m: 0.0,
                speckle_per_m2: 0.0,
            },
            7,
        );
        assert_eq!(none, m);
    }
}
