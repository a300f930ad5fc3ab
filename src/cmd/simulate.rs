//! `qftr simulate`: a ground-truthed dataset folder (`scans.clf`, `truth.jsonl`,
//! `manifest.json`; `drow/`, `drow-450/` and `dataset.mcap` with `--format`), written atomically.

use std::path::PathBuf;

use super::common::scenario_error;
use super::{CmdResult, InputError, Outcome};

/// Arguments of `qftr simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario: a built-in name (`qftr scenarios`) or a TOML scenario file.
    #[arg(long, value_name = "S")]
    pub scenario: String,
    /// Seed of the run (default: the scenario's).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Output folder (replaced if it is an earlier dataset; written atomically).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Formats, comma-separated: carmen (scans.clf + truth.jsonl), drow (each laser's own
    /// beams), drow-450 (resampled to DROW's 450-beam layout, as DR-SPAAM reads it), mcap.
    #[arg(long, value_name = "LIST", default_value = "carmen")]
    pub format: String,
    /// Print manifest.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `qftr simulate`.
pub fn run(mut args: Args) -> CmdResult {
    // `--out d/.` is the folder `d` (and is printed so).
    args.out = qftr_scenarios::folder_path(&args.out);
    let formats = qftr_scenarios::parse_formats(&args.format)
        .map_err(|e| InputError(format!("--format {}: {e}", args.format)))?;
    let s = qftr_scenarios::resolve(&args.scenario).map_err(scenario_error)?;
    let seed = args.seed.unwrap_or(s.seed);
    let total = qftr_scenarios::expected_frames(&s) as u64;
    let bar = qftr_bench::progress::bar("simulate", total, args.quiet);
    let manifest =
        qftr_scenarios::write_dataset_dir(&s, seed, &args.out, &formats, &mut |done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })
        .map_err(scenario_error)?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&manifest)?);
    } else {
        // A map's world takes a while to build once; the steps' own pace is what a longer
        // run of it approaches.
        let stepping_s = (manifest.wall_s - manifest.setup_s).max(1e-9);
        println!(
            "{}: scenario {} seed {}: {} scans ({} frames, {} s simulated) in {:.3} s \
             ({:.0}x real time; the world built in {:.3} s, then {:.0}x, writing included); \
             wrote {}",
            args.out.display(),
            s.name,
            seed,
            manifest.scans,
            manifest.frames,
            manifest.simulated_s,
            manifest.wall_s,
            manifest.simulated_s / manifest.wall_s.max(1e-9),
            manifest.setup_s,
            manifest.simulated_s / stepping_s,
            manifest.files.join(", ")
        );
    }
    Ok(Outcome::Ok)
}
