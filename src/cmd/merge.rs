//! `qftr merge`: merge the parts of a sharded sweep (`qftr sweep --shard K/N`) into one, as if
//! it had run whole.

use super::sweep::{print_summary, write_outputs};
use super::{CmdResult, InputError, Outcome};
use qftr_bench::sweep::SweepReport;
use std::path::PathBuf;

/// Arguments of `qftr merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folders written by `qftr sweep` (each holds a `sweep.json`).
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged `sweep.csv`, `sweep.json` and `sweep-f1.png`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Print the merged sweep.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs `qftr merge`.
pub fn run(mut args: Args) -> CmdResult {
    args.out = qftr_scenarios::folder_path(&args.out);
    let mut parts = Vec::with_capacity(args.dirs.len());
    for dir in &args.dirs {
        let path = dir.join("sweep.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
        let part: SweepReport = serde_json::from_str(&text)
            .map_err(|e| InputError(format!("{}: not a sweep: {e}", path.display())))?;
        parts.push(part);
    }
    let merged = SweepReport::merge(parts).map_err(|e| InputError(e.to_string()))?;
    write_outputs(&args.out, &merged)?;
    if args.json {
        print!("{}", merged.to_json());
    } else {
        print_summary(&merged);
        println!(
            "merged {} jobs of `{}` from {} folders; wrote {}",
            merged.rows.len(),
            merged.scenario,
            args.dirs.len(),
            args.out.join("sweep.json").display()
        );
    }
    Ok(Outcome::Ok)
}
