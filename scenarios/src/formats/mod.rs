//! The files a simulated dataset is written in, and what reads our own back: [`carmen`] (CARMEN
//! logs written), [`truth`] (`truth.jsonl`), [`drow`] (DROW-style CSV for learned detectors),
//! [`foxglove`] (MCAP with the Foxglove schemas) and [`track_mcap`] (a tracker's tracks over a
//! recording's scans, in MCAP); [`rig`] is the rig as every writer and the manifest describe it.

pub mod carmen;
pub mod drow;
pub mod foxglove;
pub mod rig;
pub mod track_mcap;
pub mod truth;
