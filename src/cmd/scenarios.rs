//! `qftr scenarios`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr scenarios`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr scenarios`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("scenarios")
}
