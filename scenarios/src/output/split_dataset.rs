//! `qftr dataset`: the DROW sequences of many runs (scenarios x seeds) in DR-SPAAM's layout,
//! `train/`, `val/` and `test/`, each a folder of sequences that `DROWDataset(data_path,
//! split)` globs (`<split>/*.csv`), with a `manifest.json` of what went where.
//!
//! Every run is simulated and written on its own (rayon, one run per task), straight into its
//! split's folder under names unique per scenario, seed and laser
//! ([`crate::formats::drow::NAMING`]). The folder is staged and put in place whole
//! ([`StagedDir`]): an interrupted run leaves no partial dataset. The files do not depend on
//! the number of threads; only the manifest's timings do.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use qftr_sim::Simulation;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{ScenarioError, werr};
use crate::formats::drow::{DrowOptions, DrowSequence, DrowWriter, NAMING};
use crate::formats::rig::rig_of;
use crate::output::format::Format;
use crate::output::manifest::{MANIFEST, SPLIT_KIND, write_manifest};
use crate::output::staged::StagedDir;
use crate::scenario::{Scenario, expected_frames};

/// The part of a dataset a run belongs to (DR-SPAAM's `split`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// `train/`.
    Train,
    /// `val/`.
    Val,
    /// `test/`.
    Test,
}

impl Split {
    /// The split's folder name.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

/// One run of a dataset: a scenario simulated with a seed, written to a split.
#[derive(Clone, Debug)]
pub struct DatasetRun {
    /// Where its sequences go.
    pub split: Split,
    /// The scenario, resolved.
    pub scenario: Scenario,
    /// The seed.
    pub seed: u64,
}

/// What one run wrote, as `manifest.json` records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    /// Its split.
    pub split: Split,
    /// The scenario's name (resolved under the manifest's `scenarios`).
    pub scenario: String,
    /// The seed.
    pub seed: u64,
    /// Simulated time, seconds.
    pub simulated_s: f64,
    /// Wall-clock time of the run alone (simulation and writing), seconds.
    pub wall_s: f64,
    /// Its sequences, one per laser.
    pub sequences: Vec<DrowSequence>,
}

/// `manifest.json` of a `qftr dataset` folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitManifest {
    /// `"qftr-dataset"`: a split DROW dataset, not a `qftr simulate` folder.
    pub kind: String,
    /// The program's version.
    pub version: String,
    /// The layout: `drow` (each laser's own beams) or `drow-450`.
    pub format: Format,
    /// Every how many scans one is annotated.
    pub every: usize,
    /// How the sequences are named.
    pub naming: String,
    /// Each split's runs, `scenario seed` pairs.
    pub splits: BTreeMap<Split, Vec<String>>,
    /// Every run, in the order given.
    pub runs: Vec<RunEntry>,
    /// The scenarios, resolved (every key), by name.
    pub scenarios: BTreeMap<String, Scenario>,
    /// Scans written, over every sequence.
    pub scans: usize,
    /// Scans annotated, over every sequence.
    pub annotated_scans: usize,
    /// Simulated time, seconds, over every run.
    pub simulated_s: f64,
    /// Wall-clock time of the whole dataset, seconds.
    pub wall_s: f64,
    /// The runs' own wall-clock times added up: what one at a time would take, seconds.
    pub sequential_s: f64,
    /// Threads the runs were spread over.
    pub threads: usize,
}

fn invalid(reason: String) -> ScenarioError {
    ScenarioError::BadDataset {
        file: "dataset".into(),
        line: None,
        reason,
    }
}

/// Checks that `runs` make one dataset: at least one run, a DROW `format`, no scenario and
/// seed twice (their files would share names, and a seed in two splits leaks the test into
/// training), and no two different scenarios under one name.
pub fn check_runs(runs: &[DatasetRun], format: Format) -> Result<(), ScenarioError> {
    if !matches!(format, Format::Drow | Format::Drow450) {
        return Err(invalid(format!(
            "format {format:?}: a split dataset is written as `drow` (each laser's own beams) \
             or `drow-450` (DROW's layout); `qftr simulate` writes the others"
        )));
    }
    if runs.is_empty() {
        return Err(invalid("no run: give a scenario and seeds".into()));
    }
    let mut seen: BTreeMap<(&str, u64), Split> = BTreeMap::new();
    let mut by_name: BTreeMap<&str, &Scenario> = BTreeMap::new();
    for r in runs {
        if let Some(first) = seen.insert((&r.scenario.name, r.seed), r.split) {
            return Err(invalid(format!(
                "scenario {} seed {} is in {} and in {}: each run goes to one split",
                r.scenario.name,
                r.seed,
                first.name(),
                r.split.name()
            )));
        }
        if let Some(other) = by_name.insert(&r.scenario.name, &r.scenario)
            && other != &r.scenario
        {
            return Err(invalid(format!(
                "two different scenarios are named `{}`: their sequences would share names",
                r.scenario.name
            )));
        }
    }
    Ok(())
}

/// Simulates every run and writes the split dataset `out` in `format`, annotating every
/// `every`-th scan; `progress()` is called after every frame, from any thread. Returns the
/// manifest written.
pub fn write_split_dataset(
    runs: &[DatasetRun],
    out: &Path,
    format: Format,
    every: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<SplitManifest, ScenarioError> {
    check_runs(runs, format)?;
    let staged = StagedDir::new(out, MANIFEST)?;
    let manifest = write_into(runs, staged.path(), format, every.max(1), progress)
        .map_err(|e| staged.public_error(e))?;
    staged.commit()?;
    Ok(manifest)
}

/// The frames the runs will simulate, for a progress bar.
pub fn expected_run_frames(runs: &[DatasetRun]) -> usize {
    runs.iter().map(|r| expected_frames(&r.scenario)).sum()
}

fn write_run(
    run: &DatasetRun,
    dir: &Path,
    options: DrowOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<RunEntry, ScenarioError> {
    let start = Instant::now();
    let folder = run.split.name();
    let mut sim = Simulation::new(&run.scenario.sim, run.seed)?;
    let rig = rig_of(&sim);
    let mut w = DrowWriter::create(
        &dir.join(folder),
        folder,
        &run.scenario.name,
        run.seed,
        &rig,
        options,
    )?;
    let mut scans = 0;
    while let Some(frame) = sim.next_frame() {
        w.frame(&frame, scans)?;
        scans += frame.scans.len();
        progress();
    }
    Ok(RunEntry {
        split: run.split,
        scenario: run.scenario.name.clone(),
        seed: run.seed,
        simulated_s: sim.duration_s(),
        wall_s: start.elapsed().as_secs_f64(),
        sequences: w.finish()?,
    })
}

fn write_into(
    runs: &[DatasetRun],
    dir: &Path,
    format: Format,
    every: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<SplitManifest, ScenarioError> {
    let start = Instant::now();
    for split in [Split::Train, Split::Val, Split::Test] {
        let d = dir.join(split.name());
        std::fs::create_dir_all(&d).map_err(werr(&d))?;
    }
    let options = DrowOptions {
        resample: format == Format::Drow450,
        every,
    };
    let frames = AtomicUsize::new(0);
    let tick = || {
        frames.fetch_add(1, Ordering::Relaxed);
        progress();
    };
    let entries: Vec<RunEntry> = runs
        .par_iter()
        .map(|r| write_run(r, dir, options, &tick))
        .collect::<Result<_, _>>()?;
    let mut splits: BTreeMap<Split, Vec<String>> = BTreeMap::new();
    let mut scenarios = BTreeMap::new();
    for r in runs {
        splits
            .entry(r.split)
            .or_default()
            .push(format!("{} {}", r.scenario.name, r.seed));
        scenarios
            .entry(r.scenario.name.clone())
            .or_insert_with(|| r.scenario.clone());
    }
    let seqs = || entries.iter().flat_map(|e| &e.sequences);
    let manifest = SplitManifest {
        kind: SPLIT_KIND.into(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        format,
        every,
        naming: format!("<split>/{NAMING}"),
        splits,
        scans: seqs().map(|s| s.scans).sum(),
        annotated_scans: seqs().map(|s| s.annotated_scans).sum(),
        simulated_s: entries.iter().map(|e| e.simulated_s).sum(),
        sequential_s: entries.iter().map(|e| e.wall_s).sum(),
        wall_s: start.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
        runs: entries,
        scenarios,
    };
    write_manifest(dir, &manifest)?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;

    fn run(split: Split, name: &str, seed: u64) -> DatasetRun {
        let mut scenario = builtin("quick").unwrap();
        scenario.name = name.into();
        DatasetRun {
            split,
            scenario,
            seed,
        }
    }

    #[test]
    fn a_run_in_two_splits_or_two_scenarios_under_one_name_are_refused() {
        let ok = [run(Split::Train, "a", 1), run(Split::Val, "a", 2)];
        assert!(check_runs(&ok, Format::Drow450).is_ok());
        let e = check_runs(&ok, Format::Mcap).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("drow-450"), "{e}");
        let twice = [run(Split::Train, "a", 1), run(Split::Test, "a", 1)];
        let e = check_runs(&twice, Format::Drow).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("in train and in test"),
            "{e}"
        );
        let mut other = run(Split::Val, "a", 2);
        other.scenario.sim.crowd.people += 1;
        let e = check_runs(&[run(Split::Train, "a", 1), other], Format::Drow).unwrap_err();
        assert!(e.to_string().contains("two different scenarios"), "{e}");
        assert!(check_runs(&[], Format::Drow).is_err());
    }

    #[test]
    fn the_files_do_not_depend_on_the_number_of_threads() {
        let runs = [
            run(Split::Train, "a", 1),
            run(Split::Train, "b", 1),
            run(Split::Test, "a", 2),
        ];
        let tmp = tempfile::tempdir().unwrap();
        let write = |name: &str, threads: usize| {
            let out = tmp.path().join(name);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let m = pool
                .install(|| write_split_dataset(&runs, &out, Format::Drow450, 3, &|| {}))
                .unwrap();
            (out, m)
        };
        let (a, ma) = write("one", 1);
        let (b, mb) = write("three", 3);
        let mut names = Vec::new();
        for split in ["train", "val", "test"] {
            let mut files: Vec<_> = std::fs::read_dir(a.join(split))
                .unwrap()
                .map(|e| e.unwrap().file_name())
                .collect();
            files.sort();
            for f in &files {
                assert_eq!(
                    std::fs::read(a.join(split).join(f)).unwrap(),
                    std::fs::read(b.join(split).join(f)).unwrap(),
                    "{split}/{f:?}"
                );
                names.push(format!("{split}/{}", f.to_string_lossy()));
            }
        }
        // Two lasers x five files per run; `val/` is there, empty.
        assert_eq!(names.len(), 3 * 2 * 5, "{names:?}");
        assert!(names.contains(&"train/a-s1-front.csv".to_string()));
        assert!(names.contains(&"test/a-s2-rear.wp".to_string()));
        let timeless = |m: &SplitManifest| {
            let mut m = m.clone();
            m.wall_s = 0.0;
            m.sequential_s = 0.0;
            m.threads = 0;
            for r in &mut m.runs {
                r.wall_s = 0.0;
            }
            m
        };
        assert_eq!(timeless(&ma), timeless(&mb));
        // One scan in three is annotated, counted from each laser's first.
        for s in ma.runs.iter().flat_map(|r| &r.sequences) {
            assert_eq!(s.annotated_scans, s.scans.div_ceil(3), "{}", s.stem);
            let wp = std::fs::read_to_string(a.join(&s.stem).with_extension("wp")).unwrap();
            assert_eq!(wp.lines().count(), s.annotated_scans);
        }
    }
}
