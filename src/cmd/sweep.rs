//! `qftr sweep`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr sweep`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("sweep")
}
