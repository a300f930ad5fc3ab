//! Output folders: `qftr simulate`'s dataset folder ([`write_dataset_dir`] in the chosen
//! [`Format`]s, described by its [`Manifest`]), and the staged folders every command writes
//! whole or not at all ([`StagedDir`]).

mod dataset_dir;
mod format;
pub mod manifest;
pub mod staged;

pub use dataset_dir::write_dataset_dir;
pub use format::{Format, parse_formats};
pub use manifest::{MANIFEST, Manifest, read_manifest};
pub use staged::{StagedDir, folder_path, remove_leftovers, sync_dir};
