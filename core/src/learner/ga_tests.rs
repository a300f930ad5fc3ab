//! Tests of the evolutionary algorithm: fitness by hand, token competition and final
//! selection on the GA's state, determinism, and learning a synthetic data set.

use super::*;
use crate::fuzzy::Trapezoid;
use crate::learner::synthetic::{SyntheticSpec, synthetic};
use crate::learner::{Confidence, GaParams};
use crate::metrics::{detection, table_figures};
use crate::pattern::Pattern;
use crate::qftp::{Persistence, Qftp};

/// A pattern of 2 cells, 2 instants, n_max 0, every P_new value `v`.
fn flat(gap: f32, beams: u32, v: f32, moving: bool) -> LabeledPattern {
    LabeledPattern {
        pattern: Pattern {
            gap,
            beams,
            beam_ids: Vec::new(),
            n_cells: 2,
            t_before: 2,
            n_max: 0,
            instants: 2,
            p_new: vec![v; 4],
            laser: 0,
            laser_xy: [0.0, 0.0],
            odom_xy: [0.0, 0.0],
        },
        moving,
        scan: 0,
    }
}

fn shoulder(b: f32, prec: f32, max: f32) -> Trapezoid {
    Trapezoid::right_shoulder(b, prec, max).unwrap()
}

/// gap >= 0.3 (from 0.2), P_new >= 0.5 in >= 50 % of the cells in >= 50 % of instants 1-2,
/// beams >= 2 (from 1).
fn hand_rule() -> Rule {
    Rule {
        big_gap: shoulder(0.3, 0.1, 1.0),
        n_neighbors: 0,
        qftp: Qftp {
            high_new: shoulder(0.5, 0.01, 1.0),
            q_s: shoulder(0.5, 0.01, 1.0),
            s_t: Trapezoid::new(0.0, 1.0, 2.0, 3.0).unwrap(),
            q_t: shoulder(0.5, 0.01, 1.0),
            persistence: Persistence::PartialPersistence,
        },
        high_beams: shoulder(2.0, 1.0, 30.0),
    }
}

fn tiny() -> Vec<LabeledPattern> {
    vec![
        flat(0.5, 4, 1.0, true),   // DOF 1
        flat(0.25, 4, 1.0, true),  // DOF mu_gap(0.25) = 0.5
        flat(0.5, 4, 0.0, true),   // DOF 0: P_new low everywhere
        flat(0.5, 1, 1.0, false),  // DOF 0: one beam
        flat(0.28, 4, 1.0, false), // DOF mu_gap(0.28) = 0.8
        flat(0.6, 5, 0.2, false),  // DOF 0
    ]
}

#[test]
fn fitness_by_hand_on_a_tiny_data_set() {
    let data = tiny();
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let table = PatternTable::new(&refs).unwrap();
    let rule = hand_rule();
    let expected = [1.0, 0.5, 0.0, 0.0, 0.8, 0.0];
    for (i, e) in expected.iter().enumerate() {
        // Table rows: the three examples, then the three static patterns (same order here).
        assert!((table.dof(&rule, i) - e).abs() < 1e-5, "row {i}");
        assert!((rule.dof(&data[i].pattern) - e).abs() < 1e-5, "pattern {i}");
    }
    let ev = table.evaluate(&rule);
    assert!((ev.tp - 1.5).abs() < 1e-5);
    assert!((ev.fp - 0.8).abs() < 1e-5);
    assert_eq!(ev.covered, vec![0, 1]);
    // support = 1.5 / 3 = 0.5; confidence 1 / (1 + 10 * 0.8 / 1.5) = 3 / 19 => raw 3 / 38.
    let raw =
        fitness::support(ev.tp, table.n_ex()) * Confidence::FpOverTp.value(ev.tp, ev.fp, 10.0);
    assert!((raw - 3.0 / 38.0).abs() < 1e-6, "{raw}");
    // The other reading: 1 / (1 + 10 * 0.8) = 1 / 9 => raw 1 / 18.
    let raw = fitness::support(ev.tp, table.n_ex()) * Confidence::Fp.value(ev.tp, ev.fp, 10.0);
    assert!((raw - 1.0 / 18.0).abs() < 1e-6, "{raw}");
}

fn small_data(seed: u64) -> Vec<LabeledPattern> {
    let spec = SyntheticSpec {
        moving: 150,
        statics: 600,
        ..SyntheticSpec::default()
    };
    synthetic(&spec, seed)
}

fn params(iterations: usize) -> ValidGaParams {
    GaParams {
        max_iterations: iterations,
        ..GaParams::default()
    }
    .check()
    .unwrap()
}

#[test]
fn table_dof_is_rule_dof() {
    let data = small_data(3);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let mut ga = Ga::init(&refs, &params(3), 3).unwrap();
    for _ in 0..3 {
        ga.next_iter();
    }
    let rows: Vec<&LabeledPattern> = refs
        .iter()
        .filter(|p| p.moving)
        .chain(refs.iter().filter(|p| !p.moving))
        .copied()
        .collect();
    for ind in ga
        .population()
        .iter()
        .chain(ga.examples_population().iter().take(20))
    {
        for (i, p) in rows.iter().enumerate() {
            assert_eq!(ga.table.dof(&ind.rule, i), ind.rule.dof(&p.pattern));
        }
    }
}

#[test]
fn token_competition_holds_after_every_step() {
    let data = small_data(5);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let p = params(5);
    let mut ga = Ga::init(&refs, &p, 11).unwrap();
    assert!(!ga.examples_population().is_empty());
    assert!(ga.examples_population().iter().all(|i| i.fitness > 0.0));
    loop {
        let pop = ga.population();
        assert!(pop.len() <= p.pop_size);
        let mut covered = vec![false; ga.table.n_ex()];
        for i in pop {
            assert!(i.chromosome.is_valid(ga.ranges()));
            for &e in i.covered.iter() {
                covered[e as usize] = true;
            }
            let f = i.fitness_raw * i.seized as f64 / i.covered().max(1) as f64;
            assert!((i.fitness - f).abs() < 1e-12);
            assert!(i.seized <= i.covered());
        }
        // Every covered example's token is seized by exactly one individual.
        let n_covered = covered.iter().filter(|&&c| c).count();
        assert_eq!(pop.iter().map(|i| i.seized).sum::<usize>(), n_covered);
        assert_eq!(ga.stats().covered, n_covered);
        if ga.is_done() {
            break;
        }
        let s = ga.next_iter();
        assert_eq!(s.population, p.pop_size);
        assert_eq!(s.iteration, ga.iteration());
    }
}

#[test]
fn final_selection_keeps_rules_with_seized_ex_at_least_fp() {
    let data = small_data(7);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let mut ga = Ga::init(&refs, &params(0), 7).unwrap();
    ga.population.truncate(4);
    assert_eq!(ga.population.len(), 4);
    // (seized, fp) => selected?
    let cases = [
        (3, 2.5, true),
        (2, 2.5, false),
        (0, 0.0, false),
        (2, 2.0, true),
    ];
    for (ind, &(seized, fp, _)) in ga.population.iter_mut().zip(&cases) {
        ind.seized = seized;
        ind.fp = fp;
        ind.rule.n_neighbors = seized; // marks the rule so the test can find it
    }
    let kb = ga.finish();
    let kept: Vec<usize> = kb.rules.iter().map(|r| r.n_neighbors).collect();
    assert_eq!(kept, vec![3, 2]);
    assert_eq!(kb.threshold, 0.5);
}

#[test]
fn no_examples_is_an_error() {
    let data: Vec<LabeledPattern> = small_data(1).into_iter().filter(|p| !p.moving).collect();
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    assert!(matches!(
        Ga::init(&refs, &params(1), 1),
        Err(LearnerError::NoExamples { .. })
    ));
    let mut data = small_data(1);
    data[3].pattern.n_max = 2;
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    assert!(matches!(
        Ga::init(&refs, &params(1), 1),
        Err(LearnerError::InconsistentPatterns { .. })
    ));
    let mut data = small_data(1);
    data[4].pattern.p_new.truncate(3);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    assert!(matches!(
        Ga::init(&refs, &params(1), 1),
        Err(LearnerError::MalformedPattern { .. })
    ));
}

#[test]
fn same_seed_same_knowledge_base_whatever_the_thread_count() {
    let data = small_data(9);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let p = params(8);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| learn(&refs, &p, 42, &mut |_| {}).unwrap().to_json())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    assert_eq!(one, learn(&refs, &p, 42, &mut |_| {}).unwrap().to_json());
    assert_ne!(one, learn(&refs, &p, 43, &mut |_| {}).unwrap().to_json());
}

#[test]
fn learns_a_synthetic_data_set() {
    let spec = SyntheticSpec {
        moving: 300,
        statics: 1200,
        ..SyntheticSpec::default()
    };
    let train = synthetic(&spec, 1);
    let test = synthetic(&spec, 2);
    let train: Vec<&LabeledPattern> = train.iter().collect();
    let test: Vec<&LabeledPattern> = test.iter().collect();
    let mut seen = Vec::new();
    let kb = learn(&train, &params(30), 5, &mut |s| seen.push(s.iteration)).unwrap();
    assert_eq!(seen, (1..=30).collect::<Vec<_>>());
    assert!(!kb.rules.is_empty());
    for data in [&train, &test] {
        let t = table_figures(&kb, data);
        let d = detection(&kb, data);
        let accuracy = (d.tp + d.tn) as f64 / data.len() as f64;
        assert!(t.percent_correct > 95.0, "{t:?} {d:?}");
        assert!(accuracy > 0.95, "{d:?}");
    }
}
