//! Where people can walk in a plan, and how they get from one place to another: a grid of
//! 0.2 m cells, walkable where a body fits (the cell's centre at least a body radius and a
//! margin from every obstacle), kept to the region connected to the robot's start (a flood
//! fill); goals are places spread over that region, and each place has a shortest-path field
//! (Dijkstra with costs 10 / 14 per straight / diagonal step, computed once, when a walker
//! first heads there), so a
//! walker's path to a goal is a descent of the goal's field, shortened to the corners that
//! the straight lines between them need (line of sight over walkable cells).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::geom::{norm, sub};
use crate::spatial::Obstacles;
use crate::world::BODY_RADIUS;

/// Side of a walk cell, metres.
pub(crate) const WALK_CELL: f64 = 0.2;
/// Free space a walkable cell's centre keeps to obstacles, metres.
pub(crate) const CLEARANCE: f64 = BODY_RADIUS + 0.1;
/// Floor area per goal place, m^2.
const AREA_PER_PLACE: f64 = 30.0;
/// Fewest and most goal places.
const PLACES: (usize, usize) = (2, 40);
/// Goal places keep this far apart, metres.
const PLACE_SPACING: f64 = 3.0;

/// The walkable region of a plan.
#[derive(Clone, Debug)]
pub(crate) struct Walk {
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
    /// Walkable and connected to the start.
    region: Vec<bool>,
    /// The region's cells, ascending.
    cells: Vec<u32>,
    /// Goal places (cells).
    pub(crate) places: Vec<u32>,
    /// Per place: the path cost from every cell (u32::MAX: unreachable), computed when a
    /// walker first heads there.
    fields: Vec<std::sync::OnceLock<Vec<u32>>>,
    /// The robot's route (standing people keep off it).
    pub(crate) route: Vec<[f64; 2]>,
}

impl Walk {
    /// The region of `bounds` walkable around `obstacles` and connected to `start`; goal
    /// places drawn from `rng`. An error says why there is none.
    pub(crate) fn new(
        bounds: [f64; 4],
        obstacles: &Obstacles,
        start: [f64; 2],
        route: Vec<[f64; 2]>,
        rng: &mut ChaCha8Rng,
    ) -> Result<Walk, String> {
        let (x0, y0) = (bounds[0], bounds[1]);
        let nx = (((bounds[2] - x0) / WALK_CELL).ceil() as usize).max(1);
        let ny = (((bounds[3] - y0) / WALK_CELL).ceil() as usize).max(1);
        if nx * ny > 25_000_000 {
            return Err(format!(
                "the plan is {:.0} m x {:.0} m: too large to walk (at most 1000 m x 1000 m)",
                bounds[2] - x0,
                bounds[3] - y0
            ));
        }
        let mut w = Walk {
            x0,
            y0,
            nx,
            ny,
            region: vec![false; nx * ny],
            cells: Vec::new(),
            places: Vec::new(),
            fields: Vec::new(),
            route,
        };
        let mut ok = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let c = w.center((j * nx + i) as u32);
                ok[j * nx + i] = obstacles.near(c).all(|o| o.distance(c).0 >= CLEARANCE);
            }
        }
        let outside = start[0] < bounds[0]
            || start[1] < bounds[1]
            || start[0] > bounds[2]
            || start[1] > bounds[3];
        // The start's cell, or the nearest walkable cell within a metre.
        let s = w.cell_of(start);
        let first = (0..=5i64)
            .flat_map(|r| {
                let (si, sj) = ((s % nx as u32) as i64, (s / nx as u32) as i64);
                (-r..=r).flat_map(move |dj| (-r..=r).map(move |di| (si + di, sj + dj)))
            })
            .find(|&(i, j)| {
                !outside
                    && i >= 0 && j >= 0 && (i as usize) < nx && (j as usize) < ny && ok[j as usize * nx + i as usize]
            })
            .ok_or_else(|| {
                format!(
                    "the robot's start ({:.2}, {:.2}) is not in free space (walls, unknown cells or furniture within {CLEARANCE} m)",
                    start[0], start[1]
                )
            })?;
        let first = first.1 as usize * nx + first.0 as usize;
        let mut stack = vec![first];
        w.region[first] = true;
        let mut region = std::mem::take(&mut w.region);
        while let Some(c) = stack.pop() {
            for (n, _) in w.neighbours(c as u32, &ok) {
                if !region[n as usize] {
                    region[n as usize] = true;
                    stack.push(n as usize);
                }
            }
        }
        w.region = region;
        w.cells = (0..nx * ny)
            .filter(|&c| w.region[c])
            .map(|c| c as u32)
            .collect();
        let area = w.cells.len() as f64 * WALK_CELL * WALK_CELL;
        let want = ((area / AREA_PER_PLACE).round() as usize).clamp(PLACES.0, PLACES.1);
        for _ in 0..want {
            for _attempt in 0..50 {
                let c = w.cells[rng.random_range(0..w.cells.len())];
                let p = w.center(c);
                if w.places
                    .iter()
                    .all(|q| norm(sub(w.center(*q), p)) >= PLACE_SPACING)
                {
                    w.places.push(c);
                    break;
                }
            }
        }
        if w.places.is_empty() {
            w.places.push(first as u32);
        }
        w.fields = w
            .places
            .iter()
            .map(|_| std::sync::OnceLock::new())
            .collect();
        Ok(w)
    }

    /// Centre of cell `c`.
    pub(crate) fn center(&self, c: u32) -> [f64; 2] {
        let (i, j) = (c as usize % self.nx, c as usize / self.nx);
        [
            self.x0 + (i as f64 + 0.5) * WALK_CELL,
            self.y0 + (j as f64 + 0.5) * WALK_CELL,
        ]
    }

    fn cell_of(&self, p: [f64; 2]) -> u32 {
        let i = (((p[0] - self.x0) / WALK_CELL).floor().max(0.0) as usize).min(self.nx - 1);
        let j = (((p[1] - self.y0) / WALK_CELL).floor().max(0.0) as usize).min(self.ny - 1);
        (j * self.nx + i) as u32
    }

    /// Whether `p` lies in the walkable region.
    pub(crate) fn walkable(&self, p: [f64; 2]) -> bool {
        p[0] >= self.x0
            && p[1] >= self.y0
            && p[0] < self.x0 + self.nx as f64 * WALK_CELL
            && p[1] < self.y0 + self.ny as f64 * WALK_CELL
            && self.region[self.cell_of(p) as usize]
    }

    /// The region's area, m^2.
    pub(crate) fn area(&self) -> f64 {
        self.cells.len() as f64 * WALK_CELL * WALK_CELL
    }

    /// A random point of the region (a cell's centre).
    pub(crate) fn random_point(&self, rng: &mut ChaCha8Rng) -> [f64; 2] {
        self.center(self.cells[rng.random_range(0..self.cells.len())])
    }

    /// The 8 neighbours of `c` that `ok` allows, with their step cost (a diagonal step only
    /// where both straight steps are allowed too: no corner cutting), in a fixed order: +x,
    /// -x, +y, -y, then the diagonals (+x+y, +x-y, -x+y, -x-y).
    fn neighbours<'a>(&'a self, c: u32, ok: &'a [bool]) -> impl Iterator<Item = (u32, u32)> + 'a {
        let (i, j) = (c as usize % self.nx, c as usize / self.nx);
        let c = c as usize;
        let nx = self.nx;
        let free = |k: usize| ok[k];
        let px = i + 1 < self.nx && free(c + 1);
        let mx = i > 0 && free(c - 1);
        let py = j + 1 < self.ny && free(c + nx);
        let my = j > 0 && free(c - nx);
        let mut out = [(0u32, 0u32); 8];
        let mut n = 0;
        let mut push = |ok: bool, k: usize, step: u32| {
            if ok {
                out[n] = (k as u32, step);
                n += 1;
            }
        };
        push(px, c + 1, 10);
        push(mx, c.wrapping_sub(1), 10);
        push(py, c + nx, 10);
        push(my, c.wrapping_sub(nx), 10);
        push(px && py && free(c + nx + 1), c + nx + 1, 14);
        push(px && my && free(c + 1 - nx), (c + 1).wrapping_sub(nx), 14);
        push(mx && py && free(c + nx - 1), (c + nx).wrapping_sub(1), 14);
        push(mx && my && free(c - nx - 1), c.wrapping_sub(nx + 1), 14);
        out.into_iter().take(n)
    }

    /// Path costs to `goal` from every cell of the region: Dijkstra's, with the steps' small
    /// integer costs (10 straight, 14 diagonal) kept in Dial's circular buckets instead of a
    /// heap (the same costs, in time linear in the region's cells).
    fn field(&self, goal: u32) -> Vec<u32> {
        /// The largest step's cost and one: a step never lands in the bucket being emptied.
        const SPAN: usize = 15;
        let mut d = vec![u32::MAX; self.nx * self.ny];
        let mut buckets: [Vec<u32>; SPAN] = Default::default();
        d[goal as usize] = 0;
        buckets[0].push(goal);
        let (mut cost, mut pending) = (0u32, 1usize);
        while pending > 0 {
            let b = cost as usize % SPAN;
            while let Some(c) = buckets[b].pop() {
                pending -= 1;
                if d[c as usize] != cost {
                    continue;
                }
                for (n, step) in self.neighbours(c, &self.region) {
                    let nc = cost + step;
                    if nc < d[n as usize] {
                        d[n as usize] = nc;
                        buckets[nc as usize % SPAN].push(n);
                        pending += 1;
                    }
                }
            }
            cost += 1;
        }
        d
    }

    /// The nearest region cell to `p` (within 1 m), if any.
    fn region_cell_near(&self, p: [f64; 2]) -> Option<u32> {
        let c = self.cell_of(p);
        if self.region[c as usize] {
            return Some(c);
        }
        let (ci, cj) = ((c as usize % self.nx) as i64, (c as usize / self.nx) as i64);
        let mut best: Option<(f64, u32)> = None;
        for dj in -5..=5i64 {
            for di in -5..=5i64 {
                let (i, j) = (ci + di, cj + dj);
                if i < 0 || j < 0 || i >= self.nx as i64 || j >= self.ny as i64 {
                    continue;
                }
                let n = (j as usize * self.nx + i as usize) as u32;
                if self.region[n as usize] {
                    let d = norm(sub(self.center(n), p));
                    if best.is_none_or(|b| d < b.0) {
                        best = Some((d, n));
                    }
                }
            }
        }
        best.map(|b| b.1)
    }

    /// Waypoints from `from` to goal place `k`: the corners of the shortest path, ending at
    /// the place. Empty when `from` is not near the region.
    pub(crate) fn path(&self, from: [f64; 2], k: usize) -> Vec<[f64; 2]> {
        let Some(mut c) = self.region_cell_near(from) else {
            return Vec::new();
        };
        let k = k % self.fields.len();
        let field = self.fields[k].get_or_init(|| self.field(self.places[k]));
        if field[c as usize] == u32::MAX {
            return Vec::new();
        }
        let mut cells = vec![c];
        while field[c as usize] > 0 {
            let Some((n, _)) = self
                .neighbours(c, &self.region)
                .map(|(n, _)| (n, field[n as usize]))
                .min_by_key(|&(n, f)| (f, n))
            else {
                break;
            };
            if field[n as usize] >= field[c as usize] {
                break;
            }
            c = n;
            cells.push(c);
        }
        // The corners: from each anchor, the farthest cell still in sight.
        let mut out = Vec::new();
        let mut anchor = from;
        let mut i = 0;
        while i + 1 < cells.len() {
            let mut j = i + 1;
            while j + 1 < cells.len() && self.in_sight(anchor, self.center(cells[j + 1])) {
                j += 1;
            }
            let p = self.center(cells[j]);
            out.push(p);
            anchor = p;
            i = j;
        }
        if out.is_empty() {
            out.push(self.center(cells[0]));
        }
        out
    }

    /// Whether the straight line from `a` to `b` stays on walkable cells.
    pub(crate) fn in_sight(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let d = norm(sub(b, a));
        let n = (d / (WALK_CELL / 3.0)).ceil() as usize;
        (0..=n).all(|s| {
            let t = if n == 0 { 0.0 } else { s as f64 / n as f64 };
            self.walkable([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        })
    }

    /// The index of a goal place other than the one nearest `p`, drawn from `rng`.
    pub(crate) fn draw_goal(&self, p: [f64; 2], rng: &mut ChaCha8Rng) -> usize {
        let n = self.places.len();
        if n < 2 {
            return 0;
        }
        let nearest = (0..n)
            .min_by(|&a, &b| {
                norm(sub(self.center(self.places[a]), p))
                    .total_cmp(&norm(sub(self.center(self.places[b]), p)))
            })
            .unwrap_or(0);
        let k = rng.random_range(0..n - 1);
        if k >= nearest { k + 1 } else { k }
    }

    /// Distance from `p` to the robot's route polyline, metres.
    pub(crate) fn route_distance(&self, p: [f64; 2]) -> f64 {
        match self.route.as_slice() {
            [] => f64::INFINITY,
            [a] => norm(sub(p, *a)),
            r => r
                .windows(2)
                .map(|w| {
                    crate::geom::Shape2::Segment { a: w[0], b: w[1] }
                        .distance(p)
                        .0
                })
                .fold(f64::INFINITY, f64::min),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Shape2;
    use rand::SeedableRng;

    /// Two rooms joined by a 1.2 m door in a wall at x = 5, and a closed-off room beyond a
    /// wall at x = 9.
    fn two_rooms() -> Obstacles {
        let seg = |a: [f64; 2], b: [f64; 2]| Shape2::Segment { a, b };
        Obstacles::new(
            vec![
                seg([0.0, 0.0], [12.0, 0.0]),
                seg([12.0, 0.0], [12.0, 6.0]),
                seg([12.0, 6.0], [0.0, 6.0]),
                seg([0.0, 6.0], [0.0, 0.0]),
                seg([5.0, 0.0], [5.0, 2.4]),
                seg([5.0, 3.6], [5.0, 6.0]),
                seg([9.0, 0.0], [9.0, 6.0]),
            ],
            2.0,
        )
    }

    #[test]
    fn the_region_is_what_the_start_reaches_and_paths_go_through_the_door() {
        let obs = two_rooms();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let w = Walk::new(
            [0.0, 0.0, 12.0, 6.0],
            &obs,
            [1.0, 1.0],
            Vec::new(),
            &mut rng,
        )
        .unwrap();
        assert!(w.walkable([7.0, 3.0]), "through the door");
        assert!(!w.walkable([10.5, 3.0]), "the closed room is not reached");
        assert!(!w.walkable([5.0, 1.0]), "the wall");
        assert!(!w.walkable([0.1, 3.0]), "too near a wall");
        // Clearance: every region cell is CLEARANCE from every wall.
        for c in &w.cells {
            let p = w.center(*c);
            assert!(obs.all().iter().all(|o| o.distance(p).0 >= CLEARANCE));
        }
        // The region: 0.3 m from the walls of 5 m x 6 m and 4 m x 6 m rooms and the door.
        let area = w.area();
        assert!(
            area > 4.4 * 5.4 + 3.4 * 5.4 - 2.0 && area < 4.4 * 5.4 + 3.4 * 5.4 + 2.0,
            "{area}"
        );
        // A path from the first room to a place in the second passes the door's gap.
        let k = (0..w.places.len())
            .find(|&k| w.center(w.places[k])[0] > 5.5)
            .expect("a place in the second room");
        let path = w.path([1.0, 1.0], k);
        assert_eq!(*path.last().unwrap(), w.center(w.places[k]));
        let mut a = [1.0, 1.0];
        for p in &path {
            assert!(w.in_sight(a, *p), "{a:?} -> {p:?} in {path:?}");
            a = *p;
        }
        assert!(path.len() >= 2, "a corner at the door: {path:?}");
        // Not in the region: no path, and an error for a start in a wall.
        assert!(w.path([10.5, 3.0], k).is_empty());
        let err = Walk::new(
            [0.0, 0.0, 12.0, 6.0],
            &obs,
            [5.0, 1.0],
            Vec::new(),
            &mut rng,
        );
        assert!(err.is_ok(), "a start 1 cell off the region snaps to it");
        let err = Walk::new(
            [0.0, 0.0, 12.0, 6.0],
            &obs,
            [-3.0, -3.0],
            Vec::new(),
            &mut rng,
        );
        assert!(err.unwrap_err().contains("not in free space"));
    }
}
