//! Log-odds occupancy grid with a history of the last `T_BEFORE` scans (issue 3).
//!
//! The grid lives in the odometry frame. It is a square window of `side x side` cells (a power
//! of two) that scrolls with the robot: cells are addressed toroidally by their global integer
//! coordinates, and the rows or columns that enter the window when the robot moves are reset
//! to "unknown". Nothing assumes the size of the environment.
//!
//! Each [`OccupancyGrid::integrate`] call is one instant `t`: every cell touched by the rays of
//! that instant is updated exactly once, with the inverse sensor model (a cell holding a ray's
//! end point is occupied; cells the ray crosses before it are free; a "no return" ray marks
//! free space only). Cells are traversed exactly (Amanatides & Woo, 1987), in integer
//! arithmetic on end points quantised to `2^-20` cell, so that the walk always ends in the end
//! cell and never strays from the segment.
//!
//! Speed (issue 3 asks for the front end at >= 5,000 scan pairs per second on one core): the
//! toroidal seam starts at the window's edge rather than at the frame's origin, where robots
//! start, so that most traversals are one linear index stepped by `+-1` or `+-side`; several
//! traversals are stepped together (their steps are independent); a free update is branch-free
//! except for cells at the free clamp, which most cells of explored space are and which a free
//! update leaves alone; and [`fan_starts`] keeps neighbouring beams from tracing the same cells
//! near the laser.
//!
//! History: the grid is never copied. Each instant keeps a list of the changes it made (cell,
//! value before), and each cell points at its newest change, each change at the previous change
//! of the same cell. The value of a cell `t_b` instants ago is found by walking back at most
//! `T_BEFORE` links ([`OccupancyGrid::history`]). Only changed cells cost anything, and cells
//! saturated at the clamp do not change.

use serde::{Deserialize, Serialize};

/// Log-odds of the clamp `P_occ = 0.99` (the grid keeps `P_occ` in `[0.01, 0.99]`), as
/// stored: `4705 / 1024`, `P_occ` 0.98999.
pub const L_CLAMP: f32 = 4.594_727;

/// Log-odds are stored in fixed point, `1 / FIX_SCALE` log-odds units per step (so that a cell
/// with its instant stamp fits in 4 bytes and the grid in the cache).
pub const FIX_SCALE: f32 = 1024.0;

/// [`L_CLAMP`] in fixed point: stored log-odds lie within `+-CLAMP_FIX`.
pub const CLAMP_FIX: i32 = 4705;

#[inline]
fn to_fix(l: f32) -> i32 {
    (l * FIX_SCALE).round().clamp(-32767.0, 32767.0) as i32
}

#[inline]
fn from_fix(v: i16) -> f32 {
    v as f32 / FIX_SCALE
}

/// `x.floor() as i64`, without the call to libm's `floor` that the baseline x86-64 target
/// makes (it has no rounding instruction). Exact for every finite `x` within the `i64` range;
/// NaN gives 0 and infinities saturate, as `as` does.
#[inline(always)]
pub fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t.saturating_sub(((t as f64) > x) as i64)
}

/// [`probability`] of a fixed-point log-odds value within `+-`[`CLAMP_FIX`] (of
/// [`OccupancyGrid::history_fixed`], or its negation), from a table: the same `f32` as
/// `probability(v as f32 / FIX_SCALE)`, without the `exp`. Values outside the clamp are
/// clamped.
#[inline]
pub fn probability_fixed(v: i32) -> f32 {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (-CLAMP_FIX..=CLAMP_FIX)
            .map(|v| probability(v as f32 / FIX_SCALE))
            .collect()
    });
    table[(v.clamp(-CLAMP_FIX, CLAMP_FIX) + CLAMP_FIX) as usize]
}

/// Converts a log-odds value to a probability.
#[inline]
pub fn probability(l: f32) -> f32 {
    1.0 / (1.0 + (-l).exp())
}

/// Converts a probability in `(0, 1)` to log-odds.
#[inline]
pub fn log_odds(p: f32) -> f32 {
    (p / (1.0 - p)).ln()
}

/// One beam for the grid: from the laser's position to its end point, both in the odometry
/// frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ray {
    /// The laser's position, metres.
    pub origin: [f64; 2],
    /// The beam's end point, metres (at `range_max` for a "no return").
    pub end: [f64; 2],
    /// `true` if the end point is an obstacle; `false` for "no return" (free space only).
    pub hit: bool,
}

/// The settings of an [`OccupancyGrid`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridConfig {
    /// Cell side, metres (> 0).
    pub cell_size_m: f32,
    /// Window side in cells; rounded up to a power of two (16 to [`MAX_SIDE`]).
    pub side_cells: usize,
    /// Log-odds added to a cell holding an end point (> 0).
    pub l_occ: f32,
    /// Log-odds added to a cell a beam crosses (< 0; a positive value is read as 0).
    pub l_free: f32,
    /// Instants of history kept (`T_BEFORE`, >= 1).
    pub t_before: usize,
    /// Instants a hit cell is kept from free updates (0: never; see
    /// [`OccupancyGrid::integrate`]).
    pub hold_hits: usize,
}

/// A recorded change: a cell's log-odds before the change.
#[derive(Clone, Copy, Debug)]
struct Change {
    old: i16,
    /// The previous change of the same cell, packed by [`pack`]; 0 = none.
    prev: u64,
}

/// The part of a cell the ray traversal reads, in 4 bytes (the change links live apart): in
/// the low half the current log-odds in fixed point ([`FIX_SCALE`]) offset by the clamp, so
/// that it runs from 0 (`-L_CLAMP`) to `2 * CLAMP_FIX` (`L_CLAMP`) and a free update is one
/// saturating subtraction; in the high half the stamp of the last instant that updated the
/// cell (per-instant deduplication).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell(u32);

impl Default for Cell {
    /// Unknown (log-odds 0), never updated.
    fn default() -> Self {
        Cell::new(0, 0)
    }
}

impl Cell {
    #[inline(always)]
    fn new(l: i16, touched: u16) -> Self {
        Cell((touched as u32) << 16 | (l as i32 + CLAMP_FIX) as u32)
    }

    /// Current log-odds, fixed point.
    #[inline(always)]
    fn l(self) -> i16 {
        Cell::from_offset(self.0 & 0xffff)
    }

    /// The log-odds of an offset value (the low half).
    #[inline(always)]
    fn from_offset(u: u32) -> i16 {
        (u as i32 - CLAMP_FIX) as i16
    }

    /// The stamp of the last instant that updated this cell.
    #[inline(always)]
    fn touched(self) -> u16 {
        (self.0 >> 16) as u16
    }
}

#[inline]
fn pack(stamp: u32, index: usize) -> u64 {
    ((stamp as u64) << 32) | index as u64
}

#[inline]
fn unpack(link: u64) -> (u32, usize) {
    ((link >> 32) as u32, (link & 0xffff_ffff) as usize)
}

/// A scrolling log-odds occupancy grid with history (see the module docs).
#[derive(Clone, Debug)]
pub struct OccupancyGrid {
    cfg: GridConfig,
    inv_cell: f64,
    side: usize,
    shift: u32,
    mask: i64,
    /// Global cell coordinates of the window's lower-left cell.
    origin: [i64; 2],
    /// Global cell coordinates of slot 0: the window's lower-left cell when the grid was
    /// created, so that the toroidal seam (where slots wrap) starts at the window's edge, away
    /// from the robot, rather than at the frame's origin, where robots start.
    base: [i64; 2],
    cells: Vec<Cell>,
    /// Per cell: its newest change, packed by [`pack`]; 0 = none.
    last: Vec<u64>,
    /// `changes[stamp & ring_mask]` holds the changes made at instant `stamp` (a ring of at
    /// least `t_before` lists, a power of two so that the walk down a cell's changes needs no
    /// division).
    changes: Vec<Vec<Change>>,
    ring_mask: usize,
    /// Instants integrated so far (the current instant's number).
    time: u32,
    /// The current instant's deduplication stamp (1..=u16::MAX, wrapping with a reset).
    stamp: u16,
    /// `l_occ` and `l_free` in fixed point.
    d_occ: i32,
    d_free: i32,
    /// This instant's changes before linking: (cell slot, old value).
    changed: Vec<(u32, i16)>,
    /// Cells with an end point at the current instant, deduplicated (global coordinates).
    hit_cells: Vec<[i64; 2]>,
    /// The hit cells of the last `hold_hits` instants before this one, oldest first.
    recent_hits: std::collections::VecDeque<Vec<[i64; 2]>>,
    /// Scratch of the traversal: the seam-free traversals of the current instant.
    pending: Vec<Trace>,
    /// Scratch of the traversal: `pending` grouped by length.
    sorted: Vec<Trace>,
    /// Scratch of the traversal: the changes of a group of traversals.
    log: Box<[u64; LOG_CHUNK]>,
}

impl OccupancyGrid {
    /// Creates an empty grid (every cell unknown) centred on `centre` (odometry frame).
    ///
    /// The configuration is used as given except that `side_cells` is rounded up to a power of
    /// two of at least 16 and `t_before` to at least 1; non-positive sizes fall back to 5 cm.
    pub fn new(cfg: GridConfig, centre: [f64; 2]) -> Self {
        let side = cfg.side_cells.clamp(16, MAX_SIDE).next_power_of_two();
        let cell = if cfg.cell_size_m.is_finite() && cfg.cell_size_m > 0.0 {
            cfg.cell_size_m
        } else {
            0.05
        };
        let cfg = GridConfig {
            cell_size_m: cell,
            side_cells: side,
            t_before: cfg.t_before.max(1),
            ..cfg
        };
        let mut grid = Self {
            cfg,
            inv_cell: 1.0 / cell as f64,
            side,
            shift: side.trailing_zeros(),
            mask: side as i64 - 1,
            origin: [0, 0],
            base: [0, 0],
            cells: vec![Cell::default(); side * side],
            last: vec![0; side * side],
            changes: (0..cfg.t_before.next_power_of_two())
                .map(|_| Vec::new())
                .collect(),
            ring_mask: cfg.t_before.next_power_of_two() - 1,
            time: 0,
            stamp: 0,
            d_occ: to_fix(cfg.l_occ),
            d_free: to_fix(cfg.l_free),
            hit_cells: Vec::new(),
            recent_hits: std::collections::VecDeque::new(),
            changed: Vec::new(),
            pending: Vec::new(),
            sorted: Vec::new(),
            log: vec![0; LOG_CHUNK]
                .into_boxed_slice()
                .try_into()
                .expect("LOG_CHUNK entries"),
        };
        grid.origin = grid.desired_origin(centre);
        grid.base = grid.origin;
        grid
    }

    /// The configuration in use (after rounding).
    pub fn config(&self) -> &GridConfig {
        &self.cfg
    }

    /// Instants integrated so far.
    pub fn time(&self) -> usize {
        self.time as usize
    }

    /// Instants of history with a value: `min(time - 1, T_BEFORE)` (the state before the first
    /// scan is not history).
    pub fn instants(&self) -> usize {
        (self.time as usize)
            .saturating_sub(1)
            .min(self.cfg.t_before)
    }

    /// Global coordinates of the cell holding point `p` (odometry frame).
    #[inline]
    pub fn cell_of(&self, p: [f64; 2]) -> [i64; 2] {
        [
            floor_i64(p[0] * self.inv_cell),
            floor_i64(p[1] * self.inv_cell),
        ]
    }

    /// Centre of a cell, metres.
    pub fn cell_centre(&self, c: [i64; 2]) -> [f64; 2] {
        let s = self.cfg.cell_size_m as f64;
        [(c[0] as f64 + 0.5) * s, (c[1] as f64 + 0.5) * s]
    }

    /// The window: global coordinates of its lower-left cell and its side in cells.
    pub fn window(&self) -> ([i64; 2], usize) {
        (self.origin, self.side)
    }

    /// The cells that held an end point at the last instant, each once, in ray order.
    pub fn hit_cells(&self) -> &[[i64; 2]] {
        &self.hit_cells
    }

    /// Whether a global cell lies inside the current window.
    #[inline]
    pub fn contains(&self, c: [i64; 2]) -> bool {
        ((c[0] - self.origin[0]) as u64) < self.side as u64
            && ((c[1] - self.origin[1]) as u64) < self.side as u64
    }

    #[inline]
    fn index(&self, c: [i64; 2]) -> usize {
        slot(c, self.base, self.mask, self.shift)
    }

    fn desired_origin(&self, centre: [f64; 2]) -> [i64; 2] {
        let half = (self.side / 2) as i64;
        let c = [
            if centre[0].is_finite() {
                floor_i64(centre[0] * self.inv_cell)
            } else {
                0
            },
            if centre[1].is_finite() {
                floor_i64(centre[1] * self.inv_cell)
            } else {
                0
            },
        ];
        [c[0] - half, c[1] - half]
    }

    /// Current log-odds of a cell (0 = unknown outside the window).
    pub fn log_odds_at(&self, c: [i64; 2]) -> f32 {
        if self.contains(c) {
            from_fix(self.cells[self.index(c)].l())
        } else {
            0.0
        }
    }

    /// Current `P_occ` of a cell (0.5 outside the window).
    pub fn p_occ(&self, c: [i64; 2]) -> f32 {
        probability(self.log_odds_at(c))
    }

    /// Fills `out[t_b - 1]` with the log-odds of cell `c` at `t_b` instants before now, for
    /// `t_b = 1..=out.len()` (`out.len() <= T_BEFORE`). Cells outside the window, and instants
    /// before the first scan, read 0 (unknown).
    pub fn history(&self, c: [i64; 2], out: &mut [f32]) {
        let mut fixed = [0i16; 64];
        for (chunk, start) in out.chunks_mut(64).zip((0..).step_by(64)) {
            let part = &mut fixed[..chunk.len()];
            self.history_fixed_from(c, start, part);
            chunk
                .iter_mut()
                .zip(part.iter())
                .for_each(|(v, &f)| *v = from_fix(f));
        }
    }

    /// [`OccupancyGrid::history`] in fixed point ([`FIX_SCALE`] steps of log-odds, within
    /// `+-`[`CLAMP_FIX`]): what `P_new` works on, so that window minima compare integers and a
    /// table gives the probabilities.
    pub fn history_fixed(&self, c: [i64; 2], out: &mut [i16]) {
        self.history_fixed_from(c, 0, out);
    }

    /// `out[k]` = the fixed-point log-odds of cell `c` at `t_b = first + k + 1` instants
    /// before now (0 past `T_BEFORE`).
    fn history_fixed_from(&self, c: [i64; 2], first: usize, out: &mut [i16]) {
        let t_before = self.cfg.t_before;
        let n = (first + out.len()).min(t_before).saturating_sub(first);
        if !self.contains(c) {
            out.fill(0);
            return;
        }
        let idx = self.index(c);
        let mut value = self.cells[idx].l();
        let mut link = self.last[idx];
        let newest = unpack(link).0;
        let deepest = (first + n) as u32;
        if (link == 0 || newest + deepest <= self.time) && self.time > deepest {
            // No change within the history asked for: every instant reads the current value.
            out[..n].fill(value);
            out[n..].fill(0);
            return;
        }
        // One walk down the cell's changes, newest first: the value before a change made at
        // instant `s` is the value of every instant from `s - 1` back to the next change.
        let mut k = 0;
        while k < n {
            let stamp = if link == 0 { 0 } else { unpack(link).0 };
            // t_b = first + k + 1 reads `value` while its instant `time - t_b` >= `stamp`.
            let upto = (self.time.saturating_sub(stamp) as usize)
                .saturating_sub(first)
                .min(n);
            while k < upto {
                // Instants before the first scan (t_b >= time) are unknown.
                let t_b = (first + k) as u32 + 1;
                out[k] = if self.time > t_b { value } else { 0 };
                k += 1;
            }
            // Stop before undoing a change the history does not reach: its list may hold a
            // newer instant's changes by now.
            if link == 0 || k == n {
                break;
            }
            let (stamp, i) = unpack(link);
            let ch = self.changes[stamp as usize & self.ring_mask][i];
            value = ch.old;
            link = ch.prev;
        }
        out[n..].fill(0);
    }

    /// The fixed-point log-odds of cell `c` if it has not changed during the last `n`
    /// instants and there are more than `n` (its history then reads this value for every
    /// `t_b <= n`), else None.
    #[inline]
    pub fn unchanged_for(&self, c: [i64; 2], n: usize) -> Option<i16> {
        if !self.contains(c) || self.time as usize <= n {
            return None;
        }
        let idx = self.index(c);
        let link = self.last[idx];
        (link == 0 || unpack(link).0 as usize + n <= self.time as usize)
            .then(|| self.cells[idx].l())
    }

    /// Moves the window so that `centre` is in its middle, resetting the cells that enter.
    fn recentre(&mut self, centre: [f64; 2]) {
        let new = self.desired_origin(centre);
        let d = [new[0] - self.origin[0], new[1] - self.origin[1]];
        let side = self.side as i64;
        if d[0].abs() >= side || d[1].abs() >= side {
            self.cells.iter_mut().for_each(|c| *c = Cell::default());
            self.last.iter_mut().for_each(|c| *c = 0);
            self.origin = new;
            return;
        }
        // Columns entering: global x in the new window but not the old one.
        let (x_lo, x_hi) = if d[0] > 0 {
            (self.origin[0] + side, new[0] + side)
        } else {
            (new[0], self.origin[0])
        };
        for gx in x_lo..x_hi {
            let col = ((gx - self.base[0]) & self.mask) as usize;
            for row in 0..self.side {
                self.cells[(row << self.shift) | col] = Cell::default();
                self.last[(row << self.shift) | col] = 0;
            }
        }
        let (y_lo, y_hi) = if d[1] > 0 {
            (self.origin[1] + side, new[1] + side)
        } else {
            (new[1], self.origin[1])
        };
        for gy in y_lo..y_hi {
            let row = (((gy - self.base[1]) & self.mask) as usize) << self.shift;
            self.cells[row..row + self.side]
                .iter_mut()
                .for_each(|c| *c = Cell::default());
            self.last[row..row + self.side]
                .iter_mut()
                .for_each(|c| *c = 0);
        }
        self.origin = new;
    }

    /// Integrates one instant: the rays of every laser sampled at it, with the robot at
    /// `centre` (odometry frame). Each touched cell is updated once: occupied if an end point
    /// falls in it, else free. Non-finite rays are ignored.
    pub fn integrate(&mut self, centre: [f64; 2], rays: &[Ray]) {
        self.time += 1;
        if self.stamp == u16::MAX {
            self.cells.iter_mut().for_each(|c| *c = Cell::new(c.l(), 0));
            self.stamp = 0;
        }
        self.stamp += 1;
        self.hit_cells.clear();
        self.recentre(centre);
        let finite = |p: [f64; 2]| p[0].is_finite() && p[1].is_finite();
        self.changed.clear();
        let mut w = Writer {
            cells: &mut self.cells,
            changed: &mut self.changed,
            log: &mut self.log,
            pending: &mut self.pending,
            sorted: &mut self.sorted,
            stamp: self.stamp,
        };
        for r in rays
            .iter()
            .filter(|r| r.hit && finite(r.end) && finite(r.origin))
        {
            let c = [
                floor_i64(r.end[0] * self.inv_cell),
                floor_i64(r.end[1] * self.inv_cell),
            ];
            let (lx, ly) = (c[0] - self.origin[0], c[1] - self.origin[1]);
            if (lx as u64) < self.side as u64 && (ly as u64) < self.side as u64 {
                let idx = slot(c, self.base, self.mask, self.shift);
                if w.apply(idx, self.d_occ) {
                    self.hit_cells.push(c);
                }
            }
        }
        // Cells hit in the last `hold_hits` instants keep their hit: stamped as updated by
        // this instant, the free updates below pass them by (their value does not change).
        for c in self.recent_hits.iter().flatten() {
            let (lx, ly) = (c[0] - self.origin[0], c[1] - self.origin[1]);
            if (lx as u64) < self.side as u64 && (ly as u64) < self.side as u64 {
                w.hold(slot(*c, self.base, self.mask, self.shift));
            }
        }
        let win = Window {
            origin: [self.origin[0] - self.base[0], self.origin[1] - self.base[1]],
            base: [self.base[0] as f64, self.base[1] as f64],
            side: self.side as u64,
            mask: self.mask,
            shift: self.shift,
        };
        for r in rays.iter().filter(|r| finite(r.end) && finite(r.origin)) {
            w.trace_free(&win, r, self.inv_cell, self.d_free);
        }
        w.run_pending(self.d_free);
        if self.cfg.hold_hits > 0 {
            let mut kept = if self.recent_hits.len() >= self.cfg.hold_hits {
                self.recent_hits.pop_front().unwrap_or_default()
            } else {
                Vec::new()
            };
            kept.clear();
            kept.extend_from_slice(&self.hit_cells);
            self.recent_hits.push_back(kept);
        }
        // Link the changes of this instant into the cells' histories.
        let list = &mut self.changes[self.time as usize & self.ring_mask];
        list.clear();
        for &(idx, old) in &self.changed {
            let idx = idx as usize;
            list.push(Change {
                old,
                prev: self.last[idx],
            });
            self.last[idx] = pack(self.time, list.len() - 1);
        }
    }

    /// The global cells an exact traversal from `a` to `b` visits, end cell included (for
    /// tests and tools; the update itself does not allocate).
    pub fn traversal(&self, a: [f64; 2], b: [f64; 2]) -> Vec<[i64; 2]> {
        // As the update quantises: relative to slot 0, bounded so that the error term fits.
        let rel = |p: [f64; 2]| {
            let q = quantise([
                p[0] * self.inv_cell - self.base[0] as f64,
                p[1] * self.inv_cell - self.base[1] as f64,
            ]);
            q.map(|v| v.clamp(-(1 << 40), 1 << 40))
        };
        let mut dda = Dda::from_fixed(rel(a), rel(b));
        let mut out = Vec::with_capacity(dda.steps as usize + 1);
        for _ in 0..=dda.steps {
            out.push([dda.ix + self.base[0], dda.iy + self.base[1]]);
            dda.step();
        }
        out
    }
}

/// The slot of global cell `c` in a toroidal window whose slot 0 is global cell `base`.
#[inline]
fn slot(c: [i64; 2], base: [i64; 2], mask: i64, shift: u32) -> usize {
    ((((c[1] - base[1]) & mask) as usize) << shift) | ((c[0] - base[0]) & mask) as usize
}

/// The window's addressing, copied out of the grid for the traversal loop. Coordinates are in
/// cells relative to the grid's `base` (slot 0).
struct Window {
    /// The window's lower-left cell, relative to `base`.
    origin: [i64; 2],
    /// Global coordinates of slot 0, as floats (subtracted from the rays' cell coordinates).
    base: [f64; 2],
    side: u64,
    mask: i64,
    shift: u32,
}

/// The cells and this instant's change list, borrowed apart from the rest of the grid so that
/// the traversal loop keeps its state in registers.
struct Writer<'a> {
    cells: &'a mut [Cell],
    /// This instant's changes: (slot, old value).
    changed: &'a mut Vec<(u32, i16)>,
    /// Where the traversal loop writes changes before they join `changed`.
    log: &'a mut [u64; LOG_CHUNK],
    /// Seam-free traversals waiting for [`Writer::run_pending`].
    pending: &'a mut Vec<Trace>,
    /// Scratch of [`Writer::run_pending`].
    sorted: &'a mut Vec<Trace>,
    stamp: u16,
}

/// A traversal that does not cross the window's toroidal seam: one linear slot stepped by
/// `+-1` (x) or `+-side` (y), `visits` cells, driven by the integer error term of [`Dda`].
#[derive(Clone, Copy, Debug)]
struct Trace {
    idx: usize,
    /// The error term; `e < 0`: the next step is along x.
    e: i64,
    /// Added to `e` by a y step.
    inc_y: i64,
    /// Added to `e` by an x step, less `inc_y`.
    inc_xy: i64,
    /// Added to `idx` by a y step (`+-side`).
    drow: isize,
    /// Added to `idx` by an x step (`+-1`), less `drow`.
    dcol_row: isize,
    visits: usize,
}

impl Trace {
    /// A traversal of no cell.
    const EMPTY: Trace = Trace {
        idx: 0,
        e: 0,
        inc_y: 0,
        inc_xy: 0,
        drow: 0,
        dcol_row: 0,
        visits: 0,
    };

    /// Visits the current cell and steps to the next one.
    #[inline(always)]
    fn step(&mut self, cells: &mut [Cell], log: &mut Log<'_>, stamp_hi: u32, lower: u32) {
        free(cells, log, self.idx, stamp_hi, lower);
        // All ones for an x step. Masks rather than selects: the compiler turns a select into
        // a jump, which the ray's direction makes unpredictable, or into a load from a table
        // of the two fields, which keeps the lanes out of registers.
        let m = self.e >> 63;
        self.idx = self
            .idx
            .wrapping_add_signed(self.drow + (self.dcol_row & m as isize));
        self.e += self.inc_y + (self.inc_xy & m);
    }
}

/// Traversals stepped together by [`Writer::run_pending`]: each step of one traversal waits
/// for its previous step, so several independent ones keep the core busy.
const LANES: usize = 5;

/// The largest window side, cells (8192: the window then takes 800 MB).
pub const MAX_SIDE: usize = 1 << 13;

/// Entries of the traversal loop's change buffer: more than the visits of [`LANES`]
/// traversals in the largest window (each at most `2 * MAX_SIDE + 1` cells), so that a group
/// never wraps it.
const LOG_CHUNK: usize = 1 << 17;

const _: () = assert!(LOG_CHUNK > LANES * (2 * MAX_SIDE + 1));

/// The changes of the traversal loop: `buf[..n]` are the changes. The buffer has a fixed
/// power-of-two size, so that indexing it needs no bounds test and its count stays in a
/// register; it is emptied into the instant's list after each group of traversals.
struct Log<'a> {
    /// Each change as `slot << 16 | old offset value` (one store).
    buf: &'a mut [u64; LOG_CHUNK],
    n: usize,
}

impl Log<'_> {
    /// Moves the buffered changes to `out`.
    fn drain_into(&mut self, out: &mut Vec<(u32, i16)>) {
        out.extend(
            self.buf[..self.n.min(LOG_CHUNK)]
                .iter()
                .map(|&v| ((v >> 16) as u32, Cell::from_offset(v as u32 & 0xffff))),
        );
        self.n = 0;
    }
}

/// The free update of the traversal loop: lowers cell `idx` by `lower` (fixed point, the
/// negated `d_free`) down to the clamp, unless this instant (stamp `stamp_hi >> 16`) already
/// updated it, and records the old value if it changed. Branch-free: the record is written
/// every time and kept only if the value changed.
#[inline(always)]
fn free(cells: &mut [Cell], log: &mut Log<'_>, idx: usize, stamp_hi: u32, lower: u32) {
    let Some(cell) = cells.get_mut(idx) else {
        return;
    };
    let old = cell.0 & 0xffff;
    if old == 0 {
        // At the free clamp (most cells of explored free space): a free update changes
        // nothing, so the cell is left alone, stamp included. The stamp only keeps a cell from
        // being updated twice in one instant, and hits, which it must protect from free
        // updates, are applied before any free update (a hit cell is not at the free clamp).
        return;
    }
    // `lower` for a cell this instant has not updated yet, else 0 (a select, not a jump:
    // about a third of the visits near the laser are repeats, unpredictably).
    let d = std::hint::select_unpredictable(cell.0 & 0xffff_0000 != stamp_hi, lower, 0);
    let new = old.saturating_sub(d);
    cell.0 = stamp_hi | new;
    if new != old {
        log.buf[log.n & (LOG_CHUNK - 1)] = (idx as u64) << 16 | old as u64;
        log.n += 1;
    }
}

impl Writer<'_> {
    /// Marks cell `idx` as updated by this instant without changing it, so that no free
    /// update of this instant lowers it.
    #[inline]
    fn hold(&mut self, idx: usize) {
        if let Some(cell) = self.cells.get_mut(idx) {
            *cell = Cell::new(cell.l(), self.stamp);
        }
    }

    /// Updates cell `idx` by `delta` (fixed point) unless this instant already did; records the
    /// old value if it changed. Returns whether this instant had not touched the cell yet.
    #[inline(always)]
    fn apply(&mut self, idx: usize, delta: i32) -> bool {
        let Some(cell) = self.cells.get_mut(idx) else {
            return false;
        };
        let fresh = cell.touched() != self.stamp;
        let old = cell.l();
        let new = if fresh {
            (old as i32 + delta).clamp(-CLAMP_FIX, CLAMP_FIX) as i16
        } else {
            old
        };
        *cell = Cell::new(new, self.stamp);
        if new != old {
            self.changed.push((idx as u32, old));
        }
        fresh
    }

    /// Runs the pending seam-free traversals, [`LANES`] at a time (longest first, so that
    /// the traversals of a group are of similar length). Free updates commute (each cell is
    /// updated once per instant by the same `d_free`), so the order does not change the grid.
    fn run_pending(&mut self, d_free: i32) {
        let mut pending = std::mem::take(self.pending);
        let mut sorted = std::mem::take(self.sorted);
        longest_first(&pending, &mut sorted);
        let (stamp_hi, lower) = ((self.stamp as u32) << 16, d_free.min(0).unsigned_abs());
        let cells = &mut *self.cells;
        let mut log = Log {
            buf: self.log,
            n: 0,
        };
        for group in sorted.chunks(LANES) {
            // Built lane by lane (not copied as a slice) so that the lanes live in registers.
            let mut lanes: [Trace; LANES] =
                std::array::from_fn(|k| group.get(k).copied().unwrap_or(Trace::EMPTY));
            // The group's shortest traversal: every lane steps this many times together.
            let common = lanes.iter().map(|t| t.visits).min().unwrap_or(0);
            for _ in 0..common {
                for t in lanes.iter_mut() {
                    t.step(cells, &mut log, stamp_hi, lower);
                }
            }
            // The rest, one lane at a time, on a copy: stepping `lanes` through a reference
            // would keep it in memory during the loop above too.
            for mut t in lanes {
                for _ in common..t.visits {
                    t.step(cells, &mut log, stamp_hi, lower);
                }
            }
            log.drain_into(self.changed);
        }
        pending.clear();
        *self.pending = pending;
        *self.sorted = sorted;
    }

    /// Amanatides-Woo traversal from the ray's origin to its end, updating free cells (the end
    /// cell too for a "no return"), clipped to the window.
    #[inline]
    fn trace_free(&mut self, win: &Window, r: &Ray, inv_cell: f64, d_free: i32) {
        let o = [
            r.origin[0] * inv_cell - win.base[0],
            r.origin[1] * inv_cell - win.base[1],
        ];
        let e = [
            r.end[0] * inv_cell - win.base[0],
            r.end[1] * inv_cell - win.base[1],
        ];
        // The window in cell units, shrunk a little so that clipped points stay inside.
        let lo = [win.origin[0] as f64 + 1e-6, win.origin[1] as f64 + 1e-6];
        let hi = [
            lo[0] + win.side as f64 - 2e-6,
            lo[1] + win.side as f64 - 2e-6,
        ];
        // Liang-Barsky: the part of the segment inside the window, o + t (e - o), t in [t0, t1]
        // (most rays lie inside: no division then).
        let d = [e[0] - o[0], e[1] - o[1]];
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let inside = |p: [f64; 2]| p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1];
        let clip = !(inside(o) && inside(e));
        for a in (0..2).filter(|_| clip) {
            if d[a] == 0.0 {
                if o[a] < lo[a] || o[a] > hi[a] {
                    return;
                }
            } else {
                let (ta, tb) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0 > t1 {
            return;
        }
        let at = |t: f64| [o[0] + t * d[0], o[1] + t * d[1]];
        let (start, end) = (if t0 > 0.0 { at(t0) } else { o }, at(t1));
        let include_end = t1 < 1.0 || !r.hit;
        let end = if t1 < 1.0 { end } else { e };
        // Quantised end points are clamped into the window: for absurd coordinates the clip
        // above may be off by more than its margin.
        let lo_q = [win.origin[0] << Q_BITS, win.origin[1] << Q_BITS];
        let hi_q = [
            ((win.origin[0] + win.side as i64) << Q_BITS) - 1,
            ((win.origin[1] + win.side as i64) << Q_BITS) - 1,
        ];
        let clamp = |p: [i64; 2]| [p[0].clamp(lo_q[0], hi_q[0]), p[1].clamp(lo_q[1], hi_q[1])];
        let dda = Dda::from_fixed(clamp(quantise(start)), clamp(quantise(end)));
        let steps = dda.steps - !include_end as i64;
        if steps < 0 {
            return;
        }
        let (ex, ey) = (dda.ex, dda.ey);
        let same_tile = |a: i64, b: i64| (a.min(b) >> win.shift) == (a.max(b) >> win.shift);
        if same_tile(dda.ix, ex) && same_tile(dda.iy, ey) {
            // The ray does not cross the toroidal seam: one linear slot, stepped by +-1 or
            // +-side, and no masks.
            let idx = (((dda.iy & win.mask) as usize) << win.shift) | (dda.ix & win.mask) as usize;
            let drow = dda.step_y as isize * (1isize << win.shift);
            self.pending.push(Trace {
                idx,
                e: dda.e,
                inc_y: dda.inc_y,
                inc_xy: dda.inc_x - dda.inc_y,
                drow,
                dcol_row: dda.step_x as isize - drow,
                visits: steps as usize + 1,
            });
            return;
        }
        // The slot is kept as (row offset, column) and stepped with wrap-around masks.
        let mask = win.mask as usize;
        let row_mask = mask << win.shift;
        let mut col = (dda.ix & win.mask) as usize;
        let mut row = ((dda.iy & win.mask) as usize) << win.shift;
        let dcol = (dda.step_x as usize) & mask;
        let drow = ((dda.step_y as usize) << win.shift) & row_mask;
        let mut err = dda.e;
        let (stamp_hi, lower) = ((self.stamp as u32) << 16, d_free.min(0).unsigned_abs());
        let mut log = Log {
            buf: self.log,
            n: 0,
        };
        for _ in 0..steps + 1 {
            free(self.cells, &mut log, row | col, stamp_hi, lower);
            let go_x = err < 0;
            col = (col + if go_x { dcol } else { 0 }) & mask;
            row = (row + if go_x { 0 } else { drow }) & row_mask;
            err += if go_x { dda.inc_x } else { dda.inc_y };
        }
        log.drain_into(self.changed);
    }
}

/// Bits of the traversal's fixed point: end points are quantised to `2^-20` cell (50 nm at
/// 5 cm cells), which makes the traversal exact integer arithmetic.
const Q_BITS: u32 = 20;

/// A point in cell units, quantised to the traversal's fixed point.
#[inline]
fn quantise(p: [f64; 2]) -> [i64; 2] {
    let q = (1i64 << Q_BITS) as f64;
    [floor_i64(p[0] * q + 0.5), floor_i64(p[1] * q + 0.5)]
}

/// Amanatides & Woo's exact traversal of the cells a segment crosses, on end points in fixed
/// point ([`Q_BITS`]), in integer arithmetic: the choice between an x and a y step compares
/// the parameters `t_x`, `t_y` at which the segment next crosses a column and a row boundary,
/// through the error term `e = (t_x - t_y) |dx| |dy|` scaled to integers (ties step along y).
/// The number of steps is fixed by the end cell (`|dx| + |dy|` cells), so it always
/// terminates, and the walk ends exactly in the end cell.
///
/// The fixed-point coordinates must stay within `2^42` of each other (a window of 4096 cells
/// is `2^32`), so that the error term fits an `i64`.
struct Dda {
    ix: i64,
    iy: i64,
    step_x: i64,
    step_y: i64,
    /// `e < 0`: the next step is along x.
    e: i64,
    /// Added to `e` by an x step (`2^Q_BITS |dy|`).
    inc_x: i64,
    /// Added to `e` by a y step (`-2^Q_BITS |dx|`).
    inc_y: i64,
    steps: i64,
    /// The end cell.
    ex: i64,
    ey: i64,
}

impl Dda {
    /// The traversal from `a` to `b`, both in fixed point.
    fn from_fixed(a: [i64; 2], b: [i64; 2]) -> Self {
        let q = 1i64 << Q_BITS;
        let (ix, iy) = (a[0] >> Q_BITS, a[1] >> Q_BITS);
        let (ex, ey) = (b[0] >> Q_BITS, b[1] >> Q_BITS);
        let (adx, ady) = ((b[0] - a[0]).abs(), (b[1] - a[1]).abs());
        // Distance to the next boundary along each axis (the step's direction for 0 length
        // does not matter: an axis with no extent is never stepped).
        let axis = |from: i64, to: i64, i: i64| -> (i64, i64) {
            if to >= from {
                (1, ((i + 1) << Q_BITS) - from)
            } else {
                (-1, from - (i << Q_BITS))
            }
        };
        let (step_x, dist_x) = axis(a[0], b[0], ix);
        let (step_y, dist_y) = axis(a[1], b[1], iy);
        Self {
            ix,
            iy,
            step_x,
            step_y,
            e: dist_x * ady - dist_y * adx,
            inc_x: q * ady,
            inc_y: -q * adx,
            steps: (ex - ix).abs() + (ey - iy).abs(),
            ex,
            ey,
        }
    }

    #[inline(always)]
    fn step(&mut self) {
        let go_x = self.e < 0;
        self.ix += if go_x { self.step_x } else { 0 };
        self.iy += if go_x { 0 } else { self.step_y };
        self.e += if go_x { self.inc_x } else { self.inc_y };
    }
}

/// Length classes of [`longest_first`]: traversals of `4k..4k + 3` visits share class `k`.
const LENGTH_CLASSES: usize = 256;

/// `traces` into `out`, longest first by classes of 4 visits (a counting sort: a comparison
/// sort of the traces cost as much as a tenth of the whole update). Within a class the order
/// is the input order.
fn longest_first(traces: &[Trace], out: &mut Vec<Trace>) {
    let class = |t: &Trace| LENGTH_CLASSES - 1 - (t.visits / 4).min(LENGTH_CLASSES - 1);
    let mut start = [0usize; LENGTH_CLASSES + 1];
    for t in traces {
        start[class(t) + 1] += 1;
    }
    for k in 0..LENGTH_CLASSES {
        start[k + 1] += start[k];
    }
    out.clear();
    out.resize(
        traces.len(),
        traces.first().copied().unwrap_or(Trace::EMPTY),
    );
    for t in traces {
        let k = class(t);
        out[start[k]] = *t;
        start[k] += 1;
    }
}

/// Where each beam of one scan must start tracing free space, metres from the laser, so that
/// the fan of beams still visits every cell it covers (near the laser, neighbouring beams cross
/// the same cells; tracing all of them from the laser would visit most cells many times).
///
/// `ranges[i]` is how far beam `i` sees (its range, `range_max` for a "no return", 0 for an
/// invalid reading); beams are consecutive, `increment` radians apart, beam `i` pointing at
/// `first_angle + i * increment` in the grid's frame. Beams on a coarse lattice (every
/// `2^k`-th, and the last) start at the laser; a beam halfway between two beams of the next
/// coarser level starts where those two stop covering the sector between them: at the smaller
/// of their ranges and of the distance where their spacing reaches the narrowest width of a
/// cell across the beams, less two cells of margin. A square cell of side `s` is
/// `s (|cos a| + |sin a|)` wide across beams of direction `a` (from `s` along the axes to
/// `s sqrt 2` along the diagonals), so no cell fits between two rays closer than that: every
/// cell the full fan visits within that distance touches one of the two bracketing rays, and
/// the set of visited cells is unchanged (up to cells met only at a corner).
pub fn fan_starts(ranges: &[f32], first_angle: f64, increment: f64, cell: f64, out: &mut Vec<f32>) {
    let n = ranges.len();
    out.clear();
    out.resize(n, 0.0);
    if n <= 2 || !(increment.is_finite() && increment > 0.0 && cell > 0.0) {
        return;
    }
    let z_max = ((n - 1).ilog2()).min(8);
    let margin = 2.0 * cell;
    // Per beam: the width of a cell across it (in cells) and its quadrant. Directions by
    // rotation, one sin_cos per scan.
    let first_angle = if first_angle.is_finite() {
        first_angle
    } else {
        0.0
    };
    let (mut sa, mut ca) = first_angle.sin_cos();
    let (sd, cd) = increment.sin_cos();
    let per_quarter = std::f64::consts::FRAC_2_PI;
    let mut beam_width = Vec::with_capacity(n);
    for j in 0..n {
        let quadrant = floor_i64((first_angle + j as f64 * increment) * per_quarter);
        beam_width.push((ca.abs() + sa.abs(), quadrant));
        (sa, ca) = (sa * cd + ca * sd, ca * cd - sa * sd);
    }
    // The narrowest width across the beams between j0 and j1: the width is concave within
    // each quadrant, so its minimum is at an end, or 1 where the sector holds an axis.
    let width = |j0: usize, j1: usize| -> f64 {
        let ((w0, q0), (w1, q1)) = (beam_width[j0], beam_width[j1]);
        if q0 != q1 {
            1.0
        } else {
            w0.min(w1).clamp(1.0, std::f64::consts::SQRT_2)
        }
    };
    for z in (0..z_max).rev() {
        let h = 1usize << z;
        // Spacing of the bracketing level: 2h beams.
        let reach = cell / ((2 * h) as f64 * increment);
        let mut i = h;
        while i < n - 1 {
            let (j0, j1) = (i - h, (i + h).min(n - 1));
            let reach = reach * width(j0, j1);
            let cov = (ranges[j0].min(ranges[j1]) as f64).min(reach) - margin;
            out[i] = cov.max(0.0) as f32;
            i += 2 * h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(t_before: usize) -> GridConfig {
        GridConfig {
            cell_size_m: 0.05,
            side_cells: 64,
            l_occ: 2.0,
            l_free: -0.5,
            t_before,
            hold_hits: 0,
        }
    }

    /// A thin leg in one cell, hit by one beam and passed beside by another in the same cell:
    /// without a hold the passing beam clears the cell at the next instant; with `hold_hits`
    /// 1 the hit of the instant before keeps it, and an instant without a hit lets it go.
    #[test]
    fn a_held_hit_is_not_cleared_by_the_beams_beside_it() {
        let leg = [1.0125, 0.0125]; // in cell (20, 0)
        let hit = Ray {
            origin: [0.0, 0.0125],
            end: leg,
            hit: true,
        };
        // Through the same cell 2 cm beside the leg, ending beyond it.
        let beside = Ray {
            origin: [0.0, 0.0375],
            end: [2.0, 0.0075],
            hit: true,
        };
        let c = [20, 0];
        for hold in [0usize, 1] {
            let mut g = OccupancyGrid::new(
                GridConfig {
                    hold_hits: hold,
                    ..cfg(3)
                },
                [0.0, 0.0],
            );
            assert!(g.traversal(beside.origin, beside.end).contains(&c));
            g.integrate([0.0, 0.0], &[hit]);
            assert!((g.log_odds_at(c) - 2.0).abs() < 1e-3);
            g.integrate([0.0, 0.0], &[beside]);
            let expected = if hold == 0 { 1.5 } else { 2.0 };
            assert!(
                (g.log_odds_at(c) - expected).abs() < 1e-3,
                "hold {hold}: {}",
                g.log_odds_at(c)
            );
            // No hit in the instant before: the beam beside clears it, held or not.
            g.integrate([0.0, 0.0], &[beside]);
            assert!(
                (g.log_odds_at(c) - (expected - 0.5)).abs() < 1e-3,
                "hold {hold}"
            );
        }
    }

    /// Whether the closed cell `c` (side 1, cell units) meets the segment `a`-`b`: the
    /// segment clipped to the cell's slab in x, then in y, is not empty (with a tolerance for
    /// the quantisation of the traversal's end points).
    fn meets(c: [i64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
        let eps = 1e-5;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..2 {
            let (lo, hi) = (c[k] as f64 - eps, c[k] as f64 + 1.0 + eps);
            let d = b[k] - a[k];
            if d.abs() < 1e-12 {
                if a[k] < lo || a[k] > hi {
                    return false;
                }
            } else {
                let (u, v) = ((lo - a[k]) / d, (hi - a[k]) / d);
                t0 = t0.max(u.min(v));
                t1 = t1.min(u.max(v));
            }
        }
        t0 <= t1
    }

    proptest::proptest! {
        /// The integer traversal: 4-connected, from the start cell to the end cell, every
        /// visited cell meets the segment, and it visits as many cells as the segment crosses
        /// (`|dx| + |dy| + 1` cells).
        #[test]
        fn traversal_is_exact_on_random_segments(
            a in (-3.0f64..3.0, -3.0f64..3.0),
            b in (-3.0f64..3.0, -3.0f64..3.0),
        ) {
            let g = OccupancyGrid::new(cfg(3), [0.0, 0.0]);
            let (a, b) = ([a.0, a.1], [b.0, b.1]);
            let cells = g.traversal(a, b);
            let first = g.cell_of(a);
            let last = g.cell_of(b);
            proptest::prop_assert_eq!(cells.first(), Some(&first));
            proptest::prop_assert_eq!(cells.last(), Some(&last));
            let expect = (last[0] - first[0]).abs() + (last[1] - first[1]).abs() + 1;
            proptest::prop_assert_eq!(cells.len() as i64, expect);
            for w in cells.windows(2) {
                let d = (w[1][0] - w[0][0]).abs() + (w[1][1] - w[0][1]).abs();
                proptest::prop_assert_eq!(d, 1);
            }
            let to_cells = |p: [f64; 2]| [p[0] / 0.05, p[1] / 0.05];
            for c in &cells {
                proptest::prop_assert!(meets(*c, to_cells(a), to_cells(b)), "cell {:?} off the segment", c);
            }
        }

        /// The fast floor against `f64::floor`.
        #[test]
        fn floor_i64_matches_floor(x in -1e15f64..1e15, k in -1000i64..1000) {
            proptest::prop_assert_eq!(floor_i64(x), x.floor() as i64);
            // Integers and their neighbours.
            let i = k as f64;
            proptest::prop_assert_eq!(floor_i64(i), k);
            proptest::prop_assert_eq!(floor_i64(i - 1e-9), k - 1);
        }
    }

    #[test]
    fn floor_i64_edge_cases_and_probability_table() {
        assert_eq!(floor_i64(f64::NAN), 0);
        assert_eq!(floor_i64(f64::INFINITY), i64::MAX);
        assert_eq!(floor_i64(f64::NEG_INFINITY), i64::MIN);
        assert_eq!(floor_i64(-0.0), 0);
        assert_eq!(floor_i64(-0.5), -1);
        // The table gives the same f32 as the formula, for every stored value, and clamps.
        for v in -CLAMP_FIX..=CLAMP_FIX {
            assert_eq!(
                probability_fixed(v),
                probability(v as f32 / FIX_SCALE),
                "{v}"
            );
        }
        assert_eq!(
            probability_fixed(CLAMP_FIX + 100),
            probability_fixed(CLAMP_FIX)
        );
        assert!((probability_fixed(0) - 0.5).abs() < 1e-7);
    }

    #[test]
    fn unchanged_for_tells_when_the_history_is_one_value() {
        let mut g = OccupancyGrid::new(cfg(4), [0.0, 0.0]);
        let ray = [Ray {
            origin: [0.01, 0.01],
            end: [0.26, 0.01],
            hit: true,
        }];
        g.integrate([0.0, 0.0], &ray);
        // Cell 5 changed at instant 1; cell 20 never did.
        for _ in 0..3 {
            g.integrate([0.0, 0.0], &[]);
        }
        // 4 instants: the change at instant 1 is 3 instants back.
        assert_eq!(g.unchanged_for([5, 0], 3), Some(2048));
        assert_eq!(g.unchanged_for([5, 0], 4), None);
        assert_eq!(g.unchanged_for([20, 0], 3), Some(0));
        // No more instants than asked: None (the oldest instants are unknown).
        assert_eq!(g.unchanged_for([20, 0], 4), None);
        assert_eq!(g.unchanged_for([1000, 0], 1), None);
        let mut fixed = [9i16; 4];
        g.history_fixed([5, 0], &mut fixed);
        assert_eq!(fixed, [2048, 2048, 2048, 0]);
    }

    #[test]
    fn traversal_is_exact_and_connected() {
        let g = OccupancyGrid::new(cfg(3), [0.0, 0.0]);
        let cells = g.traversal([0.01, 0.02], [0.33, 0.12]);
        assert_eq!(cells.first(), Some(&[0, 0]));
        assert_eq!(cells.last(), Some(&[6, 2]));
        // 4-connected: each step moves one cell along one axis.
        for w in cells.windows(2) {
            let d = (w[1][0] - w[0][0]).abs() + (w[1][1] - w[0][1]).abs();
            assert_eq!(d, 1);
        }
        assert_eq!(cells.len(), 6 + 2 + 1);
        // Every visited cell is crossed by the segment (checked by sampling the segment).
        for c in &cells {
            let hit = (0..=10_000).any(|k| {
                let t = k as f64 / 10_000.0;
                let p = [0.01 + t * 0.32, 0.02 + t * 0.10];
                g.cell_of(p) == *c
            });
            assert!(hit, "cell {c:?} not on the segment");
        }
    }

    #[test]
    fn one_update_marks_free_and_occupied_with_hand_values() {
        let mut g = OccupancyGrid::new(cfg(3), [0.0, 0.0]);
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin: [0.01, 0.01],
                end: [0.51, 0.01],
                hit: true,
            }],
        );
        assert!((g.log_odds_at([10, 0]) - 2.0).abs() < 1e-6);
        for x in 0..10 {
            assert!((g.log_odds_at([x, 0]) + 0.5).abs() < 1e-6, "cell {x}");
        }
        assert_eq!(g.log_odds_at([11, 0]), 0.0);
        assert_eq!(g.hit_cells(), &[[10, 0]]);
        // A no-return ray frees its end cell as well.
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin: [0.01, 0.01],
                end: [0.51, 0.01],
                hit: false,
            }],
        );
        assert!((g.log_odds_at([10, 0]) - 1.5).abs() < 1e-6);
        assert!((g.log_odds_at([3, 0]) + 1.0).abs() < 1e-6);
    }

    #[test]
    fn each_cell_is_updated_once_per_instant_occupied_first() {
        let mut g = OccupancyGrid::new(cfg(3), [0.0, 0.0]);
        let rays = [
            Ray {
                origin: [0.01, 0.01],
                end: [0.26, 0.01],
                hit: true,
            },
            Ray {
                origin: [0.01, 0.01],
                end: [0.51, 0.01],
                hit: true,
            },
            Ray {
                origin: [0.01, 0.01],
                end: [0.51, 0.01],
                hit: true,
            },
        ];
        g.integrate([0.0, 0.0], &rays);
        // Cell 5 holds an end point and is crossed by the longer ray: occupied, once.
        assert!((g.log_odds_at([5, 0]) - 2.0).abs() < 1e-6);
        assert!((g.log_odds_at([2, 0]) + 0.5).abs() < 1e-6);
        assert_eq!(g.hit_cells().len(), 2);
    }

    #[test]
    fn history_matches_recorded_snapshots() {
        let t_before = 4;
        let mut g = OccupancyGrid::new(cfg(t_before), [0.0, 0.0]);
        let mut snaps: Vec<Vec<f32>> = Vec::new();
        let probe: Vec<[i64; 2]> = (0..12).map(|x| [x, 0]).collect();
        for k in 0..9 {
            let end = [0.06 + 0.05 * (k % 5) as f64, 0.01];
            g.integrate(
                [0.0, 0.0],
                &[Ray {
                    origin: [0.01, 0.01],
                    end,
                    hit: k % 3 != 2,
                }],
            );
            snaps.push(probe.iter().map(|&c| g.log_odds_at(c)).collect());
            let mut out = vec![9.0; t_before];
            for (ci, &c) in probe.iter().enumerate() {
                g.history(c, &mut out);
                for t_b in 1..=t_before {
                    let expect = if k >= t_b { snaps[k - t_b][ci] } else { 0.0 };
                    assert_eq!(out[t_b - 1], expect, "k {k} t_b {t_b} cell {c:?}");
                }
            }
            assert_eq!(g.instants(), k.min(t_before));
        }
    }

    #[test]
    fn scrolling_resets_entering_cells_and_keeps_the_rest() {
        let mut g = OccupancyGrid::new(cfg(2), [0.0, 0.0]);
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin: [0.01, 0.01],
                end: [0.51, 0.01],
                hit: true,
            }],
        );
        assert!(g.log_odds_at([10, 0]) > 0.0);
        // Move by 60 cells (3 m) along x: the window [28, 92) no longer holds cell 10, and
        // cell 74, which reuses its slot, is unknown.
        g.integrate([3.0, 0.0], &[]);
        assert!(!g.contains([10, 0]));
        assert_eq!(g.log_odds_at([10, 0]), 0.0);
        assert_eq!(g.log_odds_at([74, 0]), 0.0);
        // A small move keeps the cell.
        let mut g = OccupancyGrid::new(cfg(2), [0.0, 0.0]);
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin: [0.01, 0.01],
                end: [0.51, 0.01],
                hit: true,
            }],
        );
        g.integrate([0.3, 0.2], &[]);
        assert!((g.log_odds_at([10, 0]) - 2.0).abs() < 1e-6);
        // Entering cells from the far side are unknown, even though their toroidal slots were
        // used before.
        let mut g = OccupancyGrid::new(cfg(2), [0.0, 0.0]);
        g.integrate(
            [0.0, 0.0],
            &[Ray {
                origin: [0.0, 0.0],
                end: [-1.5, 0.01],
                hit: true,
            }],
        );
        g.integrate([1.0, 0.0], &[]);
        // The window moved from [-32, 32) to [-12, 52): cells 32..52 entered and reuse the
        // slots of -32..-12, which the ray had freed.
        for x in 32..52 {
            assert_eq!(g.log_odds_at([x, 0]), 0.0, "cell {x}");
        }
        for x in -12..0 {
            assert!((g.log_odds_at([x, 0]) + 0.5).abs() < 1e-6, "cell {x}");
        }
    }

    #[test]
    fn instant_stamps_wrap_without_skipping_updates() {
        let mut g = OccupancyGrid::new(cfg(2), [0.0, 0.0]);
        let ray = [Ray {
            origin: [0.01, 0.01],
            end: [0.26, 0.01],
            hit: true,
        }];
        // Instant 1 and instant 65536 (the first after the stamps wrap) both hit cell 5.
        for t in 1..=65_540u32 {
            let rays: &[Ray] = if t == 1 || t == 65_536 { &ray } else { &[] };
            g.integrate([0.0, 0.0], rays);
        }
        assert!(
            (g.log_odds_at([5, 0]) - 4.0).abs() < 1e-3,
            "{}",
            g.log_odds_at([5, 0])
        );
    }

    #[test]
    fn fan_starts_by_hand() {
        let mut out = Vec::new();
        // 9 beams 0.01 rad apart, 5 cm cells: beams 2h apart, the narrower of them pointing at
        // angle a, stay within a cell's width w = |cos a| + |sin a| cells of each other up to
        // 0.05 w / (2h * 0.01) m; two cells (0.1 m) of margin. Along the x axis (beams at 0 to
        // 0.08 rad) w is 1 at beam 0 and 1.0198 at beam 2, ...
        let w = |a: f64| a.cos() + a.sin();
        fan_starts(&[10.0; 9], 0.0, 0.01, 0.05, &mut out);
        let expect = [
            0.0,
            2.5 - 0.1,            // beams 0 and 2: w(0) = 1
            1.25 - 0.1,           // beams 0 and 4
            2.5 * w(0.02) - 0.1,  // beams 2 and 4
            0.625 - 0.1,          // beams 0 and 8
            2.5 * w(0.04) - 0.1,  // beams 4 and 6
            1.25 * w(0.04) - 0.1, // beams 4 and 8
            2.5 * w(0.06) - 0.1,  // beams 6 and 8
            0.0,
        ];
        for (got, want) in out.iter().zip(expect) {
            assert!((*got as f64 - want).abs() < 1e-5, "{out:?}");
        }
        // ... and around 45 degrees it is about sqrt 2: the beams start further out.
        let a0 = std::f64::consts::FRAC_PI_4 - 0.04;
        fan_starts(&[10.0; 9], a0, 0.01, 0.05, &mut out);
        assert!(
            (out[1] as f64 - (2.5 * w(a0) - 0.1)).abs() < 1e-5,
            "{out:?}"
        );
        assert!(
            (out[4] as f64 - (0.625 * w(a0) - 0.1)).abs() < 1e-5,
            "{out:?}"
        );
        assert!(out[3] > 3.43 && out[3] < 3.44, "{out:?}");
        // A sector holding an axis takes the narrowest width, 1 cell.
        fan_starts(&[10.0; 9], -0.01, 0.01, 0.05, &mut out);
        assert!((out[1] - 2.4).abs() < 1e-5, "{out:?}");
        // An obstacle at 0.3 m on beam 4 stops the cover of its neighbours' sectors there.
        let mut r = [10.0f32; 9];
        r[4] = 0.3;
        fan_starts(&r, 0.0, 0.01, 0.05, &mut out);
        let far = (2.5 * w(0.06) - 0.1) as f32;
        let expect = [0.0, 2.4, 0.2, 0.2, 0.525, 0.2, 0.2, far, 0.0];
        for (got, want) in out.iter().zip(expect) {
            assert!((got - want).abs() < 1e-5, "{out:?}");
        }
        // An invalid beam (range 0, no ray) leaves its neighbours to trace from the laser.
        r[4] = 0.0;
        fan_starts(&r, 0.0, 0.01, 0.05, &mut out);
        assert_eq!([out[2], out[3], out[5], out[6]], [0.0; 4]);
        fan_starts(&[1.0, 1.0], 0.0, 0.01, 0.05, &mut out);
        assert_eq!(out, vec![0.0, 0.0]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(40))]
        /// The change-chain history and the scrolling window against a naive model that keeps
        /// a full snapshot of every instant: same values for every cell and every t_b.
        #[test]
        fn history_and_scrolling_match_full_snapshots(
            steps in proptest::collection::vec(
                (
                    (-0.2f64..0.2, -0.2f64..0.2),
                    proptest::collection::vec((-0.7f64..0.7, -0.7f64..0.7, proptest::bool::ANY), 0..12),
                ),
                1..25,
            ),
        ) {
            use std::collections::HashMap;
            let t_before = 4;
            let cfg = GridConfig { cell_size_m: 0.05, side_cells: 32, l_occ: 2.0, l_free: -0.5, t_before, hold_hits: 0 };
            let mut g = OccupancyGrid::new(cfg, [0.0, 0.0]);
            // Naive model: value and entry instant per global cell; one snapshot per instant.
            let mut value: HashMap<[i64; 2], f32> = HashMap::new();
            // (values, window origin) after each instant.
            type Snapshot = (HashMap<[i64; 2], f32>, [i64; 2]);
            let mut snaps: Vec<Snapshot> = vec![(HashMap::new(), g.window().0)];
            let mut centre = [0.0f64, 0.0];
            for (k, ((mx, my), rays)) in steps.iter().enumerate() {
                centre = [centre[0] + mx, centre[1] + my];
                let rays: Vec<Ray> = rays
                    .iter()
                    .map(|&(dx, dy, hit)| Ray { origin: centre, end: [centre[0] + dx, centre[1] + dy], hit })
                    .collect();
                g.integrate(centre, &rays);
                let (o, side) = g.window();
                let inside = |c: [i64; 2]| (0..side as i64).contains(&(c[0] - o[0])) && (0..side as i64).contains(&(c[1] - o[1]));
                // Cells that left the window are forgotten (they re-enter unknown).
                value.retain(|c, _| inside(*c));
                let mut touched = std::collections::HashSet::new();
                for r in rays.iter().filter(|r| r.hit) {
                    let c = g.cell_of(r.end);
                    if inside(c) && touched.insert(c) {
                        let v = value.entry(c).or_insert(0.0);
                        *v = (*v + 2.0).clamp(-L_CLAMP, L_CLAMP);
                    }
                }
                for r in &rays {
                    let mut cells = g.traversal(r.origin, r.end);
                    if r.hit {
                        cells.pop();
                    }
                    for c in cells {
                        if inside(c) && touched.insert(c) {
                            let v = value.entry(c).or_insert(0.0);
                            *v = (*v - 0.5).clamp(-L_CLAMP, L_CLAMP);
                        }
                    }
                }
                snaps.push((value.clone(), o));
                let t = k + 1;
                let mut out = vec![0.0f32; t_before];
                for y in o[1]..o[1] + side as i64 {
                    for x in o[0]..o[0] + side as i64 {
                        let c = [x, y];
                        let now = value.get(&c).copied().unwrap_or(0.0);
                        proptest::prop_assert!((g.log_odds_at(c) - now).abs() < 2e-3);
                        g.history(c, &mut out);
                        for t_b in 1..=t_before {
                            // Unknown before the first scan and before the cell last entered.
                            let expect = if t_b >= t {
                                0.0
                            } else {
                                snaps[t - t_b].0.get(&c).copied().unwrap_or(0.0)
                            };
                            let kept = (t.saturating_sub(t_b) + 1..=t).all(|u| {
                                let ou = snaps[u].1;
                                (0..side as i64).contains(&(c[0] - ou[0])) && (0..side as i64).contains(&(c[1] - ou[1]))
                            });
                            let expect = if kept { expect } else { 0.0 };
                            proptest::prop_assert!(
                                (out[t_b - 1] - expect).abs() < 2e-3,
                                "instant {} cell {:?} t_b {}: {} vs {}", t, c, t_b, out[t_b - 1], expect
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn clamp_keeps_p_occ_in_range_and_non_finite_rays_are_ignored() {
        let mut g = OccupancyGrid::new(cfg(2), [0.0, 0.0]);
        for _ in 0..20 {
            g.integrate(
                [0.0, 0.0],
                &[
                    Ray {
                        origin: [0.01, 0.01],
                        end: [0.51, 0.01],
                        hit: true,
                    },
                    Ray {
                        origin: [0.01, 0.01],
                        end: [f64::NAN, 0.01],
                        hit: true,
                    },
                    Ray {
                        origin: [0.01, 0.01],
                        end: [f64::INFINITY, 0.01],
                        hit: false,
                    },
                ],
            );
        }
        let p = g.p_occ([10, 0]);
        assert!((p - 0.99).abs() < 1e-4, "{p}");
        let p = g.p_occ([3, 0]);
        assert!((p - 0.01).abs() < 1e-4, "{p}");
    }
}
