//! The `fresh_scenes` protocol of `qftr paper`: learn on all of a run's patterns, test on new
//! simulations of its scenarios, seeds [`crate::protocol::fresh_seed`]`(s)` and on, at
//! pattern and at person level ([`crate::person_sim`]).

use crate::cv::{detection_figures, examples_of, figures, fold_seed};
use crate::paper::{PaperError, Progress};
use crate::person_sim::{PersonLevelError, person_levels};
use crate::protocol::{fresh_seed, protocol_figures};
use crate::report::{FreshSeed, PersonLevels, PersonStats, ProtocolFigures, ScenarioFigures, Stat};
use qftr_core::dataset::Dataset;
use qftr_core::learner::ValidGaParams;
use qftr_core::method::KnowledgeBase;
use qftr_core::method::MethodName;
use qftr_core::metrics::{detection, table_figures};
use qftr_scenarios::{Scenario, build_dataset};
use rayon::prelude::*;

/// What the fresh-scenes protocol gives: its figures (pooled, and per scenario when there
/// are several), the first scene as the fresh-seed test, and the model learned on all of the
/// run's patterns.
pub struct FreshScenes {
    /// Figures over every fresh scene.
    pub figures: ProtocolFigures,
    /// Figures per scenario (empty with one scenario).
    pub per_scenario: Vec<ScenarioFigures>,
    /// The first scene, as the fresh-seed test.
    pub first: FreshSeed,
    /// The model learned on all of the run's patterns.
    pub kb: KnowledgeBase,
}

/// The fresh-scenes protocol: learn `method` on all of `data`, test on new simulations of
/// each of `scens` with seeds `s+1000 ... s+1000+scenes-1` (built in parallel; each scene
/// depends on its seed only): stages `learn all` (iterations) and `fresh scenes`.
#[allow(clippy::too_many_arguments)]
pub fn fresh_scenes_test(
    scens: &[Scenario],
    data: &Dataset,
    method: MethodName,
    params: &ValidGaParams,
    seed: u64,
    folds: usize,
    scenes: usize,
    progress: &dyn Progress,
) -> Result<FreshScenes, PaperError> {
    let names = scens
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join("+");
    let all: Vec<_> = data.patterns.iter().collect();
    let runs = if qftr_core::method::splits_by_phase(&all) {
        2
    } else {
        1
    };
    progress.start("learn all", runs * params.max_iterations as u64);
    let kb = qftr_core::method::fit_by_phase(
        method.method(),
        &all,
        params,
        fold_seed(seed, folds),
        &mut |_| progress.step(None),
    )
    .map_err(|learner| PaperError::LearnAll {
        scenario: names,
        learner,
    })?;
    progress.finish();
    let seeds: Vec<u64> = (0..scenes as u64)
        .map(|i| fresh_seed(seed).wrapping_add(i))
        .collect();
    let jobs: Vec<(&Scenario, u64)> = scens
        .iter()
        .flat_map(|sc| seeds.iter().map(move |&s| (sc, s)))
        .collect();
    progress.start("fresh scenes", jobs.len() as u64);
    let (built, persons): (Vec<_>, Vec<_>) = jobs
        .par_iter()
        .map(|&(scen, s)| -> Result<_, PaperError> {
            let b = build_dataset(scen, s, &mut |_, _| {})?;
            let p = person_levels(scen, s, &kb).map_err(|e| match e {
                PersonLevelError::Scenario(e) => PaperError::Scenario(e),
                PersonLevelError::Perception(reason) => PaperError::Perception { seed: s, reason },
            })?;
            progress.step(None);
            Ok((b, p))
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    progress.finish();
    let person_stats = |persons: &[PersonLevels]| {
        let stat =
            |f: fn(&PersonLevels) -> f64| Stat::of(&persons.iter().map(f).collect::<Vec<_>>());
        PersonStats {
            precision: stat(|p| p.all.precision),
            recall_all: stat(|p| p.all.recall),
            recall_visible: stat(|p| p.visible.recall),
            f1: stat(|p| p.all.f1),
        }
    };
    let runs: Vec<_> = built
        .iter()
        .map(|b| {
            let test: Vec<_> = b.dataset.patterns.iter().collect();
            detection_figures(&detection(&kb, &test))
        })
        .collect();
    let first_test: Vec<_> = built[0].dataset.patterns.iter().collect();
    let first = FreshSeed {
        seed: seeds[0],
        examples: examples_of(&first_test),
        train: figures(&table_figures(&kb, &all)),
        test: figures(&table_figures(&kb, &first_test)),
        detection: runs[0],
    };
    let n = seeds.len();
    let per_scenario = if scens.len() > 1 {
        scens
            .iter()
            .enumerate()
            .map(|(i, sc)| ScenarioFigures {
                scenario: sc.name.clone(),
                figures: ProtocolFigures {
                    seeds: seeds.clone(),
                    person: Some(person_stats(&persons[i * n..(i + 1) * n])),
                    ..protocol_figures(&runs[i * n..(i + 1) * n])
                },
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(FreshScenes {
        figures: ProtocolFigures {
            seeds,
            person: Some(person_stats(&persons)),
            ..protocol_figures(&runs)
        },
        per_scenario,
        first,
        kb,
    })
}
