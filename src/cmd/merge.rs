//! `qftr merge`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr merge`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr merge`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("merge")
}
