//! `qftr merge`: merge the parts of a sharded sweep (`qftr sweep --shard K/N`) into one, as if
//! it had run whole.

use super::sweep::{print_summary, write_outputs};
use super::{CmdResult, InputError, Outcome};
use anyhow::Context;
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

/// Refuses a set of parts that misses one: for every N of the parts' `--shard K/N` (N > 1),
/// each K of 1..=N must be there, or the merge would quietly be a smaller sweep (a cluster job
/// that died). Parts of 1/1 (whole sweeps) are always complete.
fn check_complete(parts: &[SweepReport], dirs: &[PathBuf]) -> anyhow::Result<()> {
    let mut ns: Vec<usize> = parts.iter().map(|p| p.shard.n).filter(|&n| n > 1).collect();
    ns.sort_unstable();
    ns.dedup();
    for n in ns {
        let missing: Vec<String> = (1..=n)
            .filter(|&k| !parts.iter().any(|p| p.shard.n == n && p.shard.k == k))
            .map(|k| format!("{k}/{n}"))
            .collect();
        if !missing.is_empty() {
            let given: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
            return Err(InputError(format!(
                "cannot merge: shard(s) {} missing from {} (rerun them with `qftr sweep ... --shard K/N`)",
                missing.join(", "),
                given.join(" ")
            ))
            .into());
        }
    }
    Ok(())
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
    check_complete(&parts, &args.dirs)?;
    let merged = SweepReport::merge(parts).map_err(|e| InputError(e.to_string()))?;
    let staged = qftr_scenarios::StagedDir::new(&args.out, "sweep.json")
        .map_err(super::common::scenario_error)?;
    write_outputs(staged.path(), &merged)
        .with_context(|| format!("writing {}", args.out.display()))?;
    staged.commit().map_err(super::common::scenario_error)?;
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
