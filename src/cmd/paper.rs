//! `qftr paper`: the paper's experiment in simulation (the default command).

use super::{CmdResult, not_implemented};

/// Arguments of `qftr paper`.
#[derive(clap::Args, Debug)]
pub struct Args {}

impl Args {
    /// The arguments of a bare `qftr`.
    pub fn default_args() -> Self {
        Self {}
    }
}

/// Runs `qftr paper`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("paper")
}
