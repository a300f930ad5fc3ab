//! qftr-core: the people detector of *People Detection with Quantified Fuzzy Temporal Rules*
//! (Mucientes & Bugarín), with no physics and no I/O.
//!
//! - [`scan`]: laser scans, mountings and poses (REP 117 readings).
//! - [`pattern`]: a local minimum of the range histogram and its `P_new` block.
//! - [`dataset`]: labelled patterns.
//! - [`fuzzy`], [`qftp`], [`rule`], [`chromosome`]: the QFTR model (Sec. III, Fig. 4, 6).
//! - [`grid`], [`pnew`], [`segment`], [`candidates`], [`icp`], [`perception`]: the front end (Sec. II).
//! - [`learner`], [`metrics`]: the evolutionary algorithm (Sec. IV) and Table I.
//! - [`track`]: people tracking over time (beyond the paper: issue 13).
//! - [`method`]: the detection methods (the paper's and the baselines) behind one trait.
#![warn(missing_docs)]

pub mod candidates;
pub mod chromosome;
pub mod dataset;
pub mod dwell;
pub mod features;
pub mod fuzzy;
pub mod grid;
pub mod icp;
pub mod learner;
pub mod method;
pub mod metrics;
pub mod pattern;
pub mod perception;
pub mod pnew;
pub mod qftp;
pub mod rule;
pub mod scan;
pub mod segment;
pub mod target;
pub mod track;
