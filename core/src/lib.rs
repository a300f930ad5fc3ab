//! qftr-core: the people detector of *People Detection with Quantified Fuzzy Temporal Rules*
//! (Mucientes & Bugarín), with no physics and no I/O.
//!
//! - [`scan`]: laser scans, mountings and poses (REP 117 readings).
//! - [`pattern`]: a local minimum of the range histogram and its `P_new` block.
//! - [`dataset`]: labelled patterns.
#![warn(missing_docs)]

pub mod dataset;
pub mod pattern;
pub mod scan;
