//! `qftr train`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr train`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr train`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("train")
}
