//! qftr-scenarios: what turns the simulator into data sets users point at their own questions.
//!
//! - [`Scenario`]: a complete, validated scenario (the world as [`qftr_sim::SimConfig`], the
//!   perception front end, how the data set is sampled). [`builtin`] / [`builtins`] give the
//!   built-ins ([`BUILTIN_NAMES`]: `paper-hall`, `empty-hall`, `corridor`, `dense-crowd`,
//!   `quick`, `wheelchair` and the generated buildings); [`resolve`] reads a built-in name or a
//!   TOML file with `extends`, every key documented in [`keys`] and validated on load (errors
//!   name the file, line and key: [`ScenarioError::is_input`]). All in [`scenario`].
//! - [`build_dataset`]: simulate -> perception -> patterns labelled moving / static from ground
//!   truth, in memory; [`dataset_from_dir`] does the same from a `qftr simulate` folder, with the
//!   same result ([`dataset`]).
//! - [`write_dataset_dir`]: the `qftr simulate` folder (`scans.clf`, `truth.jsonl`,
//!   `manifest.json`, and `drow/`, `drow-450/` or `dataset.mcap` on request), written atomically
//!   ([`output`]).
//! - [`formats`]: CARMEN logs written, `truth.jsonl`, DROW-style CSV, MCAP with the Foxglove
//!   schemas, tracks in MCAP.
//! - [`recordings`] as inputs: [`recordings::read_any`] reads a CARMEN log, a ROS 1 bag or an
//!   MCAP file (ROS 2 CDR, our Foxglove export) into the same [`recordings::LaserLog`].
//!
//! ```no_run
//! let s = qftr_scenarios::resolve("quick").unwrap();
//! let built = qftr_scenarios::build_dataset(&s, s.seed, &mut |_, _| {}).unwrap();
//! println!("{} moving, {} static", built.dataset.moving(), built.dataset.static_count());
//! ```
#![warn(missing_docs)]

pub mod dataset;
mod error;
pub mod formats;
pub mod keys;
pub mod output;
pub mod recordings;
pub mod scenario;

pub use dataset::{BuiltDataset, DatasetBuilder, build_dataset, dataset_from_dir};
pub use error::{Location, ScenarioError};
pub use output::{
    Format, Manifest, StagedDir, folder_path, parse_formats, remove_leftovers, sync_dir,
    write_dataset_dir,
};
pub use scenario::ros_map::{read_map, write_map};
pub use scenario::{
    BUILTIN_NAMES, DatasetConfig, PAPER_HALL_SAMPLE_EVERY, Scenario, builtin, builtins,
    documented_keys, effective_laser, expected_frames, from_toml_str, load_file, resolve,
};
