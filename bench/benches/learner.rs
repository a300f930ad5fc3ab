//! criterion bench of the learner (issue 6): the examples population (`Ga::init`), one GA
//! iteration (`Ga::next_iter`: crossover and mutation, evaluation of the offspring, token
//! competition, resize), and one rule's evaluation over a training fold.
//!
//! Data: a synthetic training fold of about `paper-hall`'s size (1000 moving and 5000 static
//! patterns of about 8 cells, 10 instants, n_max 5), built once outside the timed closures,
//! fixed seed. One fold of the paper's GA costs `init + 50 * iteration`; the target is the
//! whole 5-fold CV in <= 20 s, i.e. about 4 s per fold.
//!
//! `cargo bench -p qftr-bench --bench learner -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use qftr_core::dataset::LabeledPattern;
use qftr_core::learner::synthetic::{SyntheticSpec, synthetic};
use qftr_core::learner::{Ga, GaParams};
use std::hint::black_box;

fn learner(c: &mut Criterion) {
    let spec = SyntheticSpec::default();
    let data = synthetic(&spec, 1);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let params = GaParams {
        max_iterations: usize::MAX,
        ..GaParams::default()
    }
    .check()
    .expect("the paper's parameters are valid");
    let id = format!(
        "moving={}-static={}-cells={}-instants={}-n_max={}",
        spec.moving, spec.statics, spec.cells, spec.t_before, spec.n_max
    );
    let mut group = c.benchmark_group("learner");
    group.sample_size(10);
    group.bench_function(format!("init/{id}"), |b| {
        b.iter(|| Ga::init(black_box(&refs), &params, 1).map(|ga| ga.stats()))
    });
    let mut ga = Ga::init(&refs, &params, 1).expect("synthetic data have examples");
    // Leave the start-up transient: measure iterations of a settled population.
    for _ in 0..10 {
        ga.next_iter();
    }
    let table = qftr_core::learner::fitness::PatternTable::new(&refs).expect("valid patterns");
    let rule = ga.population()[0].rule.clone();
    group.bench_function(format!("evaluate-rule/{id}"), |b| {
        b.iter(|| table.evaluate(black_box(&rule)))
    });
    group.bench_function(format!("iteration/pop=50-{id}"), |b| {
        b.iter(|| ga.next_iter())
    });
    group.finish();
}

criterion_group!(benches, learner);
criterion_main!(benches);
