//! qftr-bench: cross-validation runs, reports, plots and sweeps on top of the simulator and
//! the detector.
//!
//! - [`cv`]: [`cv::cross_validate`], the GA over k folds with Table I and detection
//!   figures per fold.
//! - [`folds`]: k folds over scans, balanced by moving examples (static patterns follow their
//!   scan).
//! - [`report`]: `report.json` (the contract's schema) and its parts; [`markdown`] writes
//!   `report.md`, [`table`] prints Table I beside the paper's row.
//! - [`person`]: person-level scoring on real logs (DROW convention).
//! - [`plots`]: PNG figures with a shipped font; [`atomic`]: files written by temp + rename.
//! - [`progress`]: stderr progress bars, hidden when stderr is not a terminal.
#![warn(missing_docs)]

pub mod atomic;
pub mod cv;
pub mod folds;
pub mod markdown;
pub mod person;
pub mod plots;
pub mod progress;
pub mod report;
pub mod table;
