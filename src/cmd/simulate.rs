//! `qftr simulate`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr simulate`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("simulate")
}
