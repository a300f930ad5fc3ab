//! `qftr eval`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr eval`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr eval`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("eval")
}
