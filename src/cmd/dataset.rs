//! `qftr dataset`: a synthetic dataset for a learned detector in DR-SPAAM's layout, `train/`,
//! `val/` and `test/` (`qftr_scenarios::output::split_dataset`): every scenario with every seed
//! of each split, simulated in parallel, written atomically, with a manifest of what went where.

use std::path::PathBuf;

use super::common::scenario_error;
use super::scenes::{Seeds, seeds_arg};
use super::{CmdResult, InputError, Outcome};
use qftr_scenarios::output::split_dataset::{self, DatasetRun, Split};

/// Arguments of `qftr dataset`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A scenario (built-in name or TOML file); repeat it for several. Every scenario is run
    /// with every seed of each split.
    #[arg(long, value_name = "S", required = true)]
    pub scenario: Vec<String>,
    /// Seeds of the training split (`train/`): `1..=10`, `1,3,7`.
    #[arg(long, value_name = "LIST", value_parser = seeds_arg)]
    pub seeds: Seeds,
    /// Seeds of the validation split (`val/`).
    #[arg(long, value_name = "LIST", value_parser = seeds_arg)]
    pub val_seeds: Option<Seeds>,
    /// Seeds of the test split (`test/`).
    #[arg(long, value_name = "LIST", value_parser = seeds_arg)]
    pub test_seeds: Option<Seeds>,
    /// Layout: `drow-450` (DROW's 450 beams, what DR-SPAAM's `DROWDataset` assumes) or `drow`
    /// (each laser's own beams, its whole field of view; angles in the manifest).
    #[arg(long, value_name = "F", default_value = "drow-450")]
    pub format: String,
    /// Annotate every K-th scan of each laser (the training samples); every scan stays in the
    /// `.csv` as the temporal context DR-SPAAM reads.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub every: usize,
    /// Output folder (replaced if it is an earlier dataset; written atomically).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Threads to spread the runs over (default: every core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print manifest.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `qftr dataset`.
pub fn run(mut args: Args) -> CmdResult {
    args.out = qftr_scenarios::folder_path(&args.out);
    let format: qftr_scenarios::Format = args
        .format
        .parse()
        .map_err(|e| InputError(format!("--format {}: {e}", args.format)))?;
    if args.every == 0 {
        return Err(InputError("--every 0: annotate every K-th scan, K >= 1".into()).into());
    }
    if args.threads == Some(0) {
        return Err(InputError("--threads 0: give at least one".into()).into());
    }
    let scenarios = args
        .scenario
        .iter()
        .map(|s| qftr_scenarios::resolve(s).map_err(scenario_error))
        .collect::<Result<Vec<_>, _>>()?;
    let mut runs = Vec::new();
    for (split, seeds) in [
        (Split::Train, Some(&args.seeds)),
        (Split::Val, args.val_seeds.as_ref()),
        (Split::Test, args.test_seeds.as_ref()),
    ] {
        for s in &scenarios {
            for &seed in seeds.map_or(&[][..], |s| &s.0[..]) {
                runs.push(DatasetRun {
                    split,
                    scenario: s.clone(),
                    seed,
                });
            }
        }
    }
    split_dataset::check_runs(&runs, format).map_err(scenario_error)?;
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let total = split_dataset::expected_run_frames(&runs) as u64;
    let bar = qftr_bench::progress::bar("dataset", total, args.quiet);
    let manifest = pool
        .install(|| {
            split_dataset::write_split_dataset(&runs, &args.out, format, args.every, &|| bar.inc(1))
        })
        .map_err(scenario_error)?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&manifest)?);
        return Ok(Outcome::Ok);
    }
    println!(
        "{}: {} runs ({} sequences) as {}: {} scans, {} annotated, {:.0} s simulated",
        args.out.display(),
        manifest.runs.len(),
        manifest
            .runs
            .iter()
            .map(|r| r.sequences.len())
            .sum::<usize>(),
        args.format,
        manifest.scans,
        manifest.annotated_scans,
        manifest.simulated_s,
    );
    println!(
        "{:<6} {:>5} {:>10} {:>10} {:>8}",
        "split", "runs", "scans", "annotated", "people"
    );
    for split in [Split::Train, Split::Val, Split::Test] {
        let seqs: Vec<_> = manifest
            .runs
            .iter()
            .filter(|r| r.split == split)
            .flat_map(|r| &r.sequences)
            .collect();
        println!(
            "{:<6} {:>5} {:>10} {:>10} {:>8}",
            split.name(),
            manifest.runs.iter().filter(|r| r.split == split).count(),
            seqs.iter().map(|s| s.scans).sum::<usize>(),
            seqs.iter().map(|s| s.annotated_scans).sum::<usize>(),
            seqs.iter().map(|s| s.people).sum::<usize>(),
        );
    }
    println!(
        "timing: {:.2} s wall on {} threads; the runs alone add up to {:.2} s ({:.2}x one at a \
         time; {:.0}x real time)",
        manifest.wall_s,
        manifest.threads,
        manifest.sequential_s,
        manifest.sequential_s / manifest.wall_s.max(1e-9),
        manifest.simulated_s / manifest.wall_s.max(1e-9),
    );
    Ok(Outcome::Ok)
}
