//! Helpers the commands share: reading a knowledge base, resolving a scenario and mapping its
//! errors to the exit codes, building or reading a data set with a progress bar, choosing the
//! perception settings for a knowledge base, rounding and flushing output.

use super::InputError;
use qftr_bench::progress;
use qftr_core::method::KnowledgeBase;
use qftr_core::perception::PerceptionParams;
use qftr_scenarios::expected_frames;
use qftr_scenarios::{BuiltDataset, DatasetBuilder, Scenario, ScenarioError};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// Reads a knowledge base; any failure is an input error naming the file.
pub fn read_kb(path: &Path) -> anyhow::Result<KnowledgeBase> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", path.display())))?;
    KnowledgeBase::from_json(&text)
        .map_err(|e| InputError(format!("{}: not a knowledge base: {e}", path.display())).into())
}

/// Maps a scenario-crate error to the CLI's error (input errors exit 2).
pub fn scenario_error(e: ScenarioError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        anyhow::Error::new(e)
    }
}

/// The error of a run on a simulation: the scenario's as [`scenario_error`] has it, the
/// front end's refusal as it says it.
pub fn person_sim_error(e: qftr_bench::person_sim::PersonLevelError) -> anyhow::Error {
    match e {
        qftr_bench::person_sim::PersonLevelError::Scenario(e) => scenario_error(e),
        qftr_bench::person_sim::PersonLevelError::Perception(r) => anyhow::anyhow!(r),
    }
}

/// Resolves a built-in name or a TOML file.
pub fn resolve_scenario(name_or_path: &str) -> anyhow::Result<Scenario> {
    qftr_scenarios::resolve(name_or_path).map_err(scenario_error)
}

/// A data set built by simulation, with the time of each stage.
pub struct Timed {
    /// The data set.
    pub built: BuiltDataset,
    /// Seconds in the simulator.
    pub simulate_s: f64,
    /// Seconds in perception and labelling.
    pub examples_s: f64,
}

/// Simulates `s` with `seed` and builds its labelled patterns (what
/// [`qftr_scenarios::build_dataset`] does, timing the simulator and the examples apart), with
/// a progress bar.
pub fn build_timed(s: &Scenario, seed: u64, quiet: bool) -> anyhow::Result<Timed> {
    let t0 = Instant::now();
    let mut sim = qftr_sim::Simulation::new(&s.sim, seed)
        .map_err(|e| scenario_error(ScenarioError::from(e)))?;
    let mut builder = DatasetBuilder::new(s, &sim.rig()).map_err(scenario_error)?;
    let total = expected_frames(s);
    let bar = progress::bar("simulate", total as u64, quiet);
    let (mut simulate_s, mut examples_s) = (t0.elapsed().as_secs_f64(), 0.0);
    loop {
        let t = Instant::now();
        let Some(frame) = sim.next_frame() else {
            simulate_s += t.elapsed().as_secs_f64();
            break;
        };
        let t1 = Instant::now();
        simulate_s += (t1 - t).as_secs_f64();
        builder
            .push(
                frame.index,
                &frame.scans,
                frame.odom,
                &frame.labels,
                &frame.people,
            )
            .map_err(scenario_error)?;
        examples_s += t1.elapsed().as_secs_f64();
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(Timed {
        built: builder.finish(sim.duration_s()),
        simulate_s,
        examples_s,
    })
}

/// Simulates `s` with `seed` and builds its labelled patterns, with a progress bar.
pub fn build(s: &Scenario, seed: u64, quiet: bool) -> anyhow::Result<BuiltDataset> {
    Ok(build_timed(s, seed, quiet)?.built)
}

/// Reads the labelled patterns of a `qftr simulate` folder, with a progress bar.
pub fn load_dir(dir: &Path, quiet: bool) -> anyhow::Result<BuiltDataset> {
    if !dir.is_dir() {
        return Err(InputError(format!("{} is not a folder", dir.display())).into());
    }
    let bar = progress::bar("read", 0, quiet);
    let built = qftr_scenarios::dataset_from_dir(dir, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })
    .map_err(scenario_error)?;
    bar.finish_and_clear();
    Ok(built)
}

/// Scenario and seed recorded in a `qftr simulate` folder's `manifest.json`.
pub fn manifest_scenario_seed(dir: &Path) -> anyhow::Result<(Scenario, u64)> {
    let m = qftr_scenarios::output::read_manifest(dir).map_err(scenario_error)?;
    Ok((m.scenario, m.seed))
}

/// The perception settings for running `kb`: those of `--perception S` when given (with a
/// warning on stderr when the knowledge base records others), else the knowledge base's,
/// else the built-in defaults.
pub fn perception_for(
    kb: &KnowledgeBase,
    chosen: Option<&str>,
) -> anyhow::Result<PerceptionParams> {
    match chosen {
        Some(s) => {
            let scen = resolve_scenario(s)?;
            warn_if_other_perception(kb, &scen.perception, &format!("`{s}`"));
            Ok(scen.perception)
        }
        None => Ok(kb.perception.clone().unwrap_or_default()),
    }
}

/// The settings where `a` and `b` differ: `key a vs b`, in key order.
pub fn perception_diff(a: &PerceptionParams, b: &PerceptionParams) -> Vec<String> {
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
        (serde_json::to_value(a), serde_json::to_value(b))
    else {
        return Vec::new();
    };
    // Settings are f32: print them as such (0.05, not 0.05000000074505806).
    let show = |v: Option<&serde_json::Value>| match v {
        Some(serde_json::Value::Number(n)) if n.is_f64() => {
            format!("{}", n.as_f64().unwrap_or(f64::NAN) as f32)
        }
        Some(v) => v.to_string(),
        None => "none".to_owned(),
    };
    a.iter()
        .filter(|(k, v)| b.get(*k) != Some(*v))
        .map(|(k, v)| format!("{k} {} vs {}", show(Some(v)), show(b.get(k))))
        .collect()
}

/// Warns on stderr when `kb` was learned with other perception settings than `used` (the
/// settings of `what`): its rules then judge patterns of another kind.
pub fn warn_if_other_perception(kb: &KnowledgeBase, used: &PerceptionParams, what: &str) {
    if let Some(own) = &kb.perception {
        let diff = perception_diff(used, own);
        if !diff.is_empty() {
            eprintln!(
                "warning: the perception settings of {what} differ from those the knowledge \
                 base was learned with ({}); its rules judge patterns of another kind",
                diff.join(", ")
            );
        }
    }
}

/// Labelled patterns from `--data DIR` or `--scenario S [--seed N]`, with the scenario's
/// name, the seed and the seconds it took.
pub struct Loaded {
    /// Scenario name.
    pub name: String,
    /// Seed of the simulation.
    pub seed: u64,
    /// The data set.
    pub built: BuiltDataset,
    /// Wall-clock seconds to simulate or read it.
    pub seconds: f64,
    /// The perception settings its patterns were built with.
    pub perception: PerceptionParams,
}

/// Loads the data of `--data` or `--scenario`, labelled for `target` (default: the scenario's;
/// a folder labelled for another target is an error).
pub fn load(
    data: Option<&Path>,
    scenario: Option<&str>,
    seed: Option<u64>,
    quiet: bool,
    target: Option<qftr_core::target::Target>,
) -> anyhow::Result<Loaded> {
    let t0 = Instant::now();
    match (data, scenario) {
        (Some(dir), _) => {
            let (scen, s) = manifest_scenario_seed(dir)?;
            if let Some(t) = target.filter(|t| *t != scen.dataset.target) {
                return Err(InputError(format!(
                    "target `{t}`: {} was labelled for `{}` (its manifest's dataset.target); \
                     give --target {} or a scenario",
                    dir.display(),
                    scen.dataset.target,
                    scen.dataset.target
                ))
                .into());
            }
            let built = load_dir(dir, quiet)?;
            Ok(Loaded {
                name: scen.name,
                seed: seed.unwrap_or(s),
                built,
                seconds: t0.elapsed().as_secs_f64(),
                perception: scen.perception,
            })
        }
        (None, Some(s)) => {
            let mut scen = resolve_scenario(s)?;
            if let Some(t) = target {
                scen.dataset.target = t;
            }
            let seed = seed.unwrap_or(scen.seed);
            let built = build(&scen, seed, quiet)?;
            Ok(Loaded {
                name: scen.name.clone(),
                seed,
                built,
                seconds: t0.elapsed().as_secs_f64(),
                perception: scen.perception,
            })
        }
        (None, None) => Err(InputError("give --data DIR or --scenario S".into()).into()),
    }
}

/// Rounds to 3 decimals (millimetres, thousandths) for the JSON Lines outputs.
pub fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Flushes `out` (stdout); a reader that closed the pipe is no error.
pub fn flush(out: &mut impl Write) -> anyhow::Result<()> {
    match out.flush() {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// `--target moving|people` of `paper`, `train`, `sweep` and `eval` (see
/// [`qftr_core::target::Target`]).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TargetArg {
    /// What the detector finds: `moving` (the paper's moving objects) or `people` (anyone's
    /// legs, walking or standing). Default: the scenario's `dataset.target` (`moving`); for
    /// `eval`, the knowledge base's.
    #[arg(long, value_name = "T", value_parser = ["moving", "people"])]
    pub target: Option<String>,
}

impl TargetArg {
    /// The target asked for, if any.
    pub fn get(&self) -> Option<qftr_core::target::Target> {
        self.target
            .as_deref()
            .and_then(qftr_core::target::Target::parse)
    }

    /// `s` with the target asked for, if any.
    pub fn apply(&self, s: &mut Scenario) {
        if let Some(t) = self.get() {
            s.dataset.target = t;
        }
    }
}
