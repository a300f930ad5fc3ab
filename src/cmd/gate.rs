//! `qftr gate`.

use super::{CmdResult, not_implemented};

/// Arguments of `qftr gate`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `qftr gate`.
pub fn run(_args: Args) -> CmdResult {
    not_implemented("gate")
}
