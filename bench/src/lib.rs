//! qftr-bench: cross-validation runs, reports, plots and sweeps on top of the simulator and
//! the detector.
//!
//! - [`cv`]: [`cv::cross_validate`], the GA over k folds with Table I and detection
//!   figures per fold.
//! - [`folds`]: k folds over scans, balanced by moving examples (static patterns follow their
//!   scan).
//! - [`protocol`]: the evaluation protocols (`shuffled`, `blocked`, `fresh_scenes`);
//!   [`paper`] runs them for `qftr paper` ([`fresh`]: the fresh scenes, [`measure`]: the
//!   *measure* table, [`paper_files`]: the run's files).
//! - [`report`]: `report.json` (the contract's schema) and its parts; [`markdown`] writes
//!   `report.md`, [`table`] prints Table I beside the paper's row.
//! - [`person`]: person-level scoring on real logs (DROW convention); [`truth`]: their
//!   `truth.csv` annotations; [`person_sim`]: the same scoring on a simulation; [`legs`]:
//!   leg-level scoring of a still-scanner log in a wedge, with "don't care" legs; [`funnel`]:
//!   the last stage each annotation reaches, from the wedge to a matched detection.
//! - [`clear_mot`]: CLEAR-MOT tracking figures with the Leigh et al. benchmark's protocol.
//! - [`plots`]: PNG figures with a shipped font ([`membership`]: what the rules' figure
//!   draws); [`atomic`]: files written by temp + rename.
//! - [`progress`]: stderr progress bars, hidden when stderr is not a terminal.
//! - [`visible`]: which people a scan can see (a leg hit by at least 3 beams).
//! - [`sweep`]: density and group-size sweeps (`qftr sweep`, `qftr merge`).
//! - [`gate`]: the bars of `qftr gate` and the report field it reads; [`junit`]: its JUnit XML.
//! - [`tracking`]: the tracker in simulation, scored with CLEAR-MOT on true identities.
//! - [`calibrate`]: a scenario fitted to a recording's raw scans (`qftr calibrate`).
//! - [`realism`]: how far a simulation is from a real recording (`qftr realism`), and
//!   [`realism_sim`] the simulation with the recording's rig it compares;
//!   [`moving_people`]: a real log scored on the people who walk.
//!
//! ```
//! use qftr_bench::cv::cross_validate;
//! use qftr_bench::report::Report;
//! use qftr_core::dataset::Dataset;
//! use qftr_core::learner::GaParams;
//! use qftr_core::learner::synthetic::{SyntheticSpec, synthetic};
//!
//! let spec = SyntheticSpec { moving: 60, statics: 240, cells: 4, ..Default::default() };
//! let data = Dataset { patterns: synthetic(&spec, 1) };
//! let params = GaParams { max_iterations: 3, pop_size: 10, ..Default::default() }.check()?;
//! let cv = cross_validate(&data, 3, &params, 1, &mut |_fold, _stats| {})?;
//! let mut report = Report { per_fold: cv.fold_reports(), ..Default::default() };
//! report.summarise_folds();
//! assert_eq!(report.folds, 3);
//! println!("{}", qftr_bench::table::table_i(&report));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod atomic;
pub mod calibrate;
pub mod clear_mot;
pub mod cv;
pub mod folds;
pub mod fresh;
pub mod funnel;
pub mod funnel_sim;
pub mod gate;
pub mod junit;
pub mod legs;
pub mod markdown;
pub mod measure;
pub mod membership;
pub mod moving_people;
pub mod paper;
pub mod paper_files;
pub mod person;
pub mod person_sim;
pub mod plots;
pub mod progress;
pub mod protocol;
pub mod realism;
pub mod realism_sim;
pub mod report;
pub mod sweep;
pub mod table;
pub mod tracking;
pub mod truth;
pub mod visible;
