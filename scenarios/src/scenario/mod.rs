//! Scenarios: the built-ins and TOML scenario files with `extends`, validated on load.
//!
//! A file is read in three steps: (1) every key of the file is checked against the key table
//! ([`crate::keys`]): unknown keys and wrong types are errors naming the file, line and key;
//! (2) the file's values are laid over the scenario it extends (tables key by key; a list,
//! `[[phase]]` or `[[rig]]`, replaces the whole list, and keys missing in a list entry take the
//! defaults of `qftr scenarios --keys`); (3) the result is checked: every value in its range,
//! then the checks that involve several keys (a crowd that cannot fit the hall, a laser with
//! more beams than memory allows, `min_range_m >= max_range_m`, ...), and last the simulator's
//! and perception's own `check`s, their field names mapped back to the file's lines.
//!
//! A file without `name` is named after itself (`corridor-2.toml` => `corridor-2`); other
//! keys it does not set come from the scenario it extends (default `paper-hall`).
//!
//! The flow: `types` (the [`Scenario`]), `builtin` (every built-in, in one place), `source`
//! (key paths and their lines), `validate` (steps 1 and 3), `parse` (one file's text, step 2),
//! `load` (built-in names and files with `extends`: [`resolve`]), `defaults` (the keys with
//! their defaults: [`documented_keys`]) and [`ros_map`] (ROS `map_server` maps, which a
//! scenario's `[map] file` names).

mod builtin;
mod defaults;
mod load;
mod parse;
pub mod ros_map;
mod source;
mod types;
mod validate;

pub use builtin::{BUILTIN_NAMES, builtin, builtins};
pub use defaults::documented_keys;
pub use load::{from_toml_str, load_file, resolve};
pub use types::{
    DatasetConfig, PAPER_HALL_SAMPLE_EVERY, Scenario, effective_laser, expected_frames,
};
