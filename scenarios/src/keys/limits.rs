//! The limits of scenario values that keep a run within memory and time (hall size, lasers,
//! beams, scans, floor per person), shared by the key table and the checks across keys.

/// Largest hall side, metres: beyond it grids and worlds exhaust memory.
pub const MAX_HALL_M: f64 = 1000.0;
/// Most lasers a rig may carry.
pub const MAX_LASERS: usize = 30;
/// Largest number of beams one scan may have.
pub const MAX_BEAMS_PER_SCAN: usize = 20_001;
/// Largest number of laser scans a run may produce (about a day of two lasers at 10 Hz).
pub const MAX_SCANS: f64 = 2.0e6;
/// Floor area each person needs, m^2 (the simulator's own bound: about 1 m^2 to walk).
pub const FLOOR_PER_PERSON_M2: f64 = 1.5;
