//! Output folders: `qftr simulate`'s dataset folder ([`write_dataset_dir`] in the chosen
//! [`Format`]s, described by its [`Manifest`]), `qftr dataset`'s split DROW dataset
//! ([`write_split_dataset`]), and the staged folders every command writes whole or not at all
//! ([`StagedDir`]).

mod dataset_dir;
mod format;
pub mod manifest;
pub mod split_dataset;
pub mod staged;

pub use dataset_dir::write_dataset_dir;
pub use format::{Format, parse_formats};
pub use manifest::{MANIFEST, Manifest, read_manifest};
pub use split_dataset::{DatasetRun, Split, SplitManifest, write_split_dataset};
pub use staged::{StagedDir, folder_path, remove_leftovers, sync_dir};
