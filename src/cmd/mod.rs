//! One module per subcommand; each owns its `Args` and its `run`.

pub mod calibrate;
pub mod common;
pub mod convert;
pub mod dataset;
pub mod detect;
pub mod eval;
pub mod gate;
pub mod live;
pub mod map;
pub mod merge;
pub mod odometry;
pub mod paper;
pub mod realism;
pub mod recording;
pub mod render;
pub mod replay;
pub mod scenarios;
pub mod scenes;
pub mod simulate;
pub mod sweep;
pub mod track;
pub mod train;

use std::process::ExitCode;

/// How a command ended, mapped to the contract's exit codes.
#[derive(Debug)]
pub enum Outcome {
    /// Success (exit 0).
    Ok,
    /// A gate was not met (exit 1); the message says by how much.
    GateFailed(String),
}

/// An error that is the user's input: bad usage, a malformed file (exit 2).
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Result of a command: an [`Outcome`], or an error (exit 2 when it is an [`InputError`]
/// anywhere in its chain, else 1).
pub type CmdResult = anyhow::Result<Outcome>;

/// Prints the outcome and maps it to an exit code.
pub fn finish(result: CmdResult) -> ExitCode {
    match result {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::GateFailed(msg)) => {
            println!("{msg}");
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.chain().any(|c| c.is::<InputError>()) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
