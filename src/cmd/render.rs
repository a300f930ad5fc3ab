//! `qftr render`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr render`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr render`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("render")
}
