//! `qftr`: the command-line program. Thin: it parses arguments and calls the libraries.
//! See `../shared/spec/contract.md` for the contract of every command.

mod cmd;
mod live;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// People detection with Quantified Fuzzy Temporal Rules: simulate, learn, evaluate.
#[derive(Parser)]
#[command(name = "qftr", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// The paper's experiment in simulation: simulate, learn, cross-validate, print Table I.
    Paper(cmd::paper::Args),
    /// Write a ground-truthed dataset (CARMEN log, truth, manifest).
    Simulate(cmd::simulate::Args),
    /// Write a synthetic DROW dataset in train/val/test splits (DR-SPAAM's layout).
    Dataset(cmd::dataset::Args),
    /// Learn a knowledge base on all examples.
    Train(cmd::train::Args),
    /// Evaluate a knowledge base: Table-I figures and detection metrics.
    Eval(cmd::eval::Args),
    /// Run the detector over a log (CARMEN, ROS 1 bag, MCAP) and print detections per scan.
    Detect(cmd::detect::Args),
    /// Track people over a log (CARMEN, ROS 1 bag, MCAP) and print the confirmed tracks per scan.
    Track(cmd::track::Args),
    /// A ROS 1 bag or an MCAP file to a CARMEN log (and its annotations to truth.csv).
    Convert(cmd::convert::Args),
    /// Density and group-size stress test.
    Sweep(cmd::sweep::Args),
    /// Merge sharded sweep results.
    Merge(cmd::merge::Args),
    /// Exit 0 if test % correct reaches a bar, else 1.
    Gate(cmd::gate::Args),
    /// A picture of the scene at a given time.
    Render(cmd::render::Args),
    /// A scenario's floor plan as a ROS map with SLAM noise, and a scenario on that map.
    Map(cmd::map::Args),
    /// List the built-in scenarios (or document every key with --keys).
    Scenarios(cmd::scenarios::Args),
    /// Compare a real log's raw-scan statistics with a simulation of a scenario.
    Realism(cmd::realism::Args),
    /// Fit a scenario's free keys to a recording's raw scans (minimising `realism`'s summary).
    Calibrate(cmd::calibrate::Args),
    /// Detect and track as scans arrive: a ROS 2 node, or a recording at its own timing.
    Live(cmd::live::Args),
    /// Publish a recording as ROS 2 topics at its own timing.
    Replay(cmd::replay::Args),
}

fn main() -> ExitCode {
    restore_sigpipe();
    stdout_errors_exit_1();
    let cli = Cli::parse();
    let result = match cli.command {
        None => cmd::paper::run(cmd::paper::Args::default_args()),
        Some(Command::Paper(a)) => cmd::paper::run(a),
        Some(Command::Simulate(a)) => cmd::simulate::run(a),
        Some(Command::Dataset(a)) => cmd::dataset::run(a),
        Some(Command::Train(a)) => cmd::train::run(a),
        Some(Command::Eval(a)) => cmd::eval::run(a),
        Some(Command::Detect(a)) => cmd::detect::run(a),
        Some(Command::Track(a)) => cmd::track::run(a),
        Some(Command::Convert(a)) => cmd::convert::run(a),
        Some(Command::Sweep(a)) => cmd::sweep::run(a),
        Some(Command::Live(a)) => cmd::live::run(a),
        Some(Command::Replay(a)) => cmd::replay::run(a),
        Some(Command::Merge(a)) => cmd::merge::run(a),
        Some(Command::Gate(a)) => cmd::gate::run(a),
        Some(Command::Render(a)) => cmd::render::run(a),
        Some(Command::Map(a)) => cmd::map::run(a),
        Some(Command::Scenarios(a)) => cmd::scenarios::run(a),
        Some(Command::Realism(a)) => cmd::realism::run(a),
        Some(Command::Calibrate(a)) => cmd::calibrate::run(a),
    };
    cmd::finish(result)
}

/// Restores the default action of SIGPIPE (the Rust runtime ignores it), so that a closed
/// pipe on stdout (`qftr scenarios --keys | head -1`) ends the program quietly, as it does
/// any Unix tool, rather than making `println!` panic.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any other thread exists; setting a signal
    // disposition to SIG_DFL has no other precondition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// A failed write to stdout (a full disk behind `qftr ... > out.txt`, `/dev/full`) ends the
/// program with a clear error and exit code 1, not a panic: `println!` reports such a failure
/// by panicking, and this hook turns that one panic into the contract's error. Every other
/// panic goes to the default hook.
fn stdout_errors_exit_1() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied());
        if let Some(rest) = msg.and_then(|m| m.strip_prefix("failed printing to stdout: ")) {
            eprintln!("error: cannot write the output to stdout: {rest}");
            std::process::exit(1);
        }
        default(info);
    }));
}
