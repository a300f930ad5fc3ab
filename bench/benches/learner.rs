//! criterion bench of the learner (issue 6): the examples population (`Ga::init`), one GA
//! iteration (`Ga::next_iter`: crossover and mutation, evaluation of the offspring, token
//! competition, resize), one rule's evaluation over a training fold, and one whole fold
//! (`learn`, the paper's 50 iterations).
//!
//! Data, built once outside the timed closures with fixed seeds:
//! - `paper-hall`: the training part (4 of 5 folds, fold 0 held out) of the built-in
//!   scenario's data set at its own seed, as `qftr paper` splits it;
//! - `synthetic`: a larger synthetic training fold (1000 moving and 5000 static patterns of
//!   about 8 cells, 10 instants, n_max 5), a stress case with five times the static patterns.
//!
//! Target: the whole 5-fold cross-validation in <= 20 s, i.e. about 4 s per fold.
//!
//! `cargo bench -p qftr-bench --bench learner -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use qftr_bench::folds::assign_folds;
use qftr_core::dataset::LabeledPattern;
use qftr_core::learner::fitness::PatternTable;
use qftr_core::learner::synthetic::{SyntheticSpec, synthetic};
use qftr_core::learner::{Ga, GaParams, ValidGaParams, learn};
use std::hint::black_box;

/// Benches init, one rule's evaluation, one iteration and (if `whole_fold`) a whole fold on
/// `train`, with `id` naming the data.
fn bench_data(
    c: &mut Criterion,
    group: &str,
    id: &str,
    train: &[&LabeledPattern],
    whole_fold: bool,
) {
    let params = |iterations: usize| -> ValidGaParams {
        GaParams {
            max_iterations: iterations,
            ..GaParams::default()
        }
        .check()
        .expect("the paper's parameters are valid")
    };
    let endless = params(usize::MAX);
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    g.bench_function(format!("init/{id}"), |b| {
        b.iter(|| Ga::init(black_box(train), &endless, 1).map(|ga| ga.stats()))
    });
    let mut ga = Ga::init(train, &endless, 1).expect("the data have examples");
    // Leave the start-up transient: measure iterations of a settled population.
    for _ in 0..10 {
        ga.next_iter();
    }
    let table = PatternTable::new(train).expect("valid patterns");
    let rule = ga.population()[0].rule.clone();
    g.bench_function(format!("evaluate-rule/{id}"), |b| {
        b.iter(|| table.evaluate(black_box(&rule)))
    });
    g.bench_function(format!("iteration/pop=50-{id}"), |b| {
        b.iter(|| ga.next_iter())
    });
    if whole_fold {
        let paper = params(50);
        g.bench_function(format!("fold/iterations=50-pop=50-{id}"), |b| {
            b.iter(|| learn(black_box(train), &paper, 1, &mut |_| {}))
        });
    }
    g.finish();
}

fn paper_hall(c: &mut Criterion) {
    let s = qftr_scenarios::builtin("paper-hall").expect("paper-hall is built in");
    let built =
        qftr_scenarios::build_dataset(&s, s.seed, &mut |_, _| {}).expect("paper-hall simulates");
    let folds = assign_folds(&built.dataset, 5, s.seed).expect("enough scans for 5 folds");
    let train: Vec<&LabeledPattern> = built
        .dataset
        .patterns
        .iter()
        .zip(&folds)
        .filter(|&(_, &f)| f != 0)
        .map(|(p, _)| p)
        .collect();
    let moving = train.iter().filter(|p| p.moving).count();
    let id = format!(
        "seed={}-fold=0-moving={}-static={}",
        s.seed,
        moving,
        train.len() - moving
    );
    bench_data(c, "learner-paper-hall", &id, &train, true);
}

fn synthetic_fold(c: &mut Criterion) {
    let spec = SyntheticSpec::default();
    let data = synthetic(&spec, 1);
    let train: Vec<&LabeledPattern> = data.iter().collect();
    let id = format!(
        "moving={}-static={}-cells={}-instants={}-n_max={}",
        spec.moving, spec.statics, spec.cells, spec.t_before, spec.n_max
    );
    bench_data(c, "learner-synthetic", &id, &train, false);
}

criterion_group!(benches, paper_hall, synthetic_fold);
criterion_main!(benches);
