//! qftr-scenarios: what turns the simulator into data sets users point at their own questions.
//!
//! - [`Scenario`]: a complete, validated scenario (the world as [`qftr_sim::SimConfig`], the
//!   perception front end, how the data set is sampled). [`builtin`] / [`builtins`] give the
//!   built-ins (`paper-hall`, `empty-hall`, `corridor`, `dense-crowd`, `quick`); [`resolve`]
//!   reads a built-in name or a TOML file with `extends`, every key documented in [`keys`] and
//!   validated on load (errors name the file, line and key: [`ScenarioError::is_input`]).
//! - [`build_dataset`]: simulate -> perception -> patterns labelled moving / static from ground
//!   truth, in memory; [`dataset_from_dir`] does the same from a `qftr simulate` folder, with the
//!   same result.
//! - [`write_dataset_dir`]: the `qftr simulate` folder (`scans.clf`, `truth.jsonl`,
//!   `manifest.json`, and `drow/`, `drow-450/` or `dataset.mcap` on request), written atomically.
//! - Formats: [`carmen`] (CARMEN logs, read and written), [`truth`] (`truth.jsonl`), [`drow`]
//!   (DROW-style CSV), [`foxglove`] (MCAP with Foxglove JSON schemas).
//! - Recordings as inputs: [`log_input::read_any`] reads a CARMEN log, a ROS 1 bag ([`bag`]) or
//!   an MCAP file ([`mcap_in`]: ROS 2 CDR, our Foxglove export) into the same [`carmen::CarmenLog`].
//!
//! ```no_run
//! let s = qftr_scenarios::resolve("quick").unwrap();
//! let built = qftr_scenarios::build_dataset(&s, s.seed, &mut |_, _| {}).unwrap();
//! println!("{} moving, {} static", built.dataset.moving(), built.dataset.static_count());
//! ```
#![warn(missing_docs)]

pub mod artefact_keys;
pub mod bag;
pub mod behaviour_keys;
mod buildings;
pub mod carmen;
pub mod carmen_stream;
pub mod dataset;
pub mod drow;
mod error;
pub mod foxglove;
pub mod keys;
pub mod log_input;
pub mod mcap_in;
pub mod output;
pub mod plan_keys;
pub mod ros_map;
mod ros_messages;
mod scenario;
pub mod staged;
pub mod track_mcap;
pub mod truth;

pub use dataset::{BuiltDataset, DatasetBuilder, build_dataset, dataset_from_dir};
pub use error::{Location, ScenarioError};
pub use output::{Format, Manifest, folder_path, parse_formats, sync_dir, write_dataset_dir};
pub use scenario::{
    BUILTIN_NAMES, DatasetConfig, PAPER_HALL_SAMPLE_EVERY, Scenario, builtin, builtins,
    documented_keys, effective_laser, from_toml_str, load_file, resolve,
};
pub use staged::{StagedDir, remove_leftovers};
