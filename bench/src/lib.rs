//! qftr-bench: cross-validation runs, reports, plots and sweeps on top of the simulator and
//! the detector.
#![warn(missing_docs)]
