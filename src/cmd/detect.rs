//! `qftr detect`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr detect`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr detect`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("detect")
}
