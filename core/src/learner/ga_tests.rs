//! Tests of the evolutionary algorithm: fitness by hand, token competition and final
//! selection on the GA's state, determinism, and learning a synthetic data set.

use super::*;
use crate::fuzzy::Trapezoid;
use crate::learner::synthetic::{SyntheticSpec, synthetic};
use crate::learner::{Confidence, GaParams, InitialPopulation};
use crate::pattern::Pattern;
use crate::qftp::{Persistence, Qftp};
use proptest::prelude::*;

/// A pattern of 2 cells, 2 instants, n_max 0, every P_new value `v`.
fn flat(gap: f32, beams: u32, v: f32, moving: bool) -> LabeledPattern {
    LabeledPattern {
        pattern: Pattern {
            still: false,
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
            shape: Default::default(),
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
        leg_width: None,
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
    let mut skipped = 0;
    for ind in ga
        .population()
        .iter()
        .chain(ga.examples_population().iter().take(20))
    {
        for persistence in [
            Persistence::PartialPersistence,
            Persistence::NonPersistence,
            Persistence::Persistence,
        ] {
            let mut rule = ind.rule.clone();
            rule.qftp.persistence = persistence;
            skipped += usize::from(fitness::LowPnewBound::of(&rule).is_some());
            for (i, p) in rows.iter().enumerate() {
                assert_eq!(ga.table.dof(&rule, i), rule.dof(&p.pattern));
            }
        }
    }
    // The shortcut was exercised.
    assert!(skipped > 0);
}

/// The invariants of a GA state: population size, valid genes, Eq. (14), and every covered
/// example's token seized by exactly one individual.
fn check_state(ga: &Ga<'_>, pop_size: usize) -> Result<(), TestCaseError> {
    let pop = ga.population();
    prop_assert!(pop.len() <= pop_size);
    let mut covered = vec![false; ga.table.n_ex()];
    for i in pop {
        prop_assert!(i.chromosome.is_valid(ga.ranges()));
        for &e in i.covered.iter() {
            covered[e as usize] = true;
        }
        let f = i.fitness_raw * i.seized as f64 / i.covered().max(1) as f64;
        prop_assert!((i.fitness - f).abs() < 1e-12);
        prop_assert!(i.seized <= i.covered());
        prop_assert!((0.0..=1.0).contains(&i.fitness_raw));
    }
    let n_covered = covered.iter().filter(|&&c| c).count();
    prop_assert_eq!(pop.iter().map(|i| i.seized).sum::<usize>(), n_covered);
    prop_assert_eq!(ga.stats().covered, n_covered);
    // The population is never empty while the examples population is not.
    prop_assert_eq!(pop.is_empty(), ga.examples_population().is_empty());
    Ok(())
}

#[test]
fn token_competition_holds_after_every_step() {
    let data = small_data(5);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let p = params(5);
    let mut ga = Ga::init(&refs, &p, 11).unwrap();
    assert!(!ga.examples_population().is_empty());
    assert!(ga.examples_population().iter().all(|i| i.fitness > 0.0));
    check_state(&ga, p.pop_size).unwrap();
    while !ga.is_done() {
        let s = ga.next_iter();
        assert_eq!(s.population, p.pop_size);
        assert_eq!(s.iteration, ga.iteration());
        check_state(&ga, p.pop_size).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn invariants_hold_for_any_settings(
        seed in any::<u64>(),
        pop_size in 1usize..12,
        p_c in 0.0f64..=1.0,
        p_m in 0.0f64..=1.0,
        p_rm in 0.0f64..=1.0,
        fp_reading in any::<bool>(),
        best_values in any::<bool>(),
        evolve_persistence in any::<bool>(),
        first in any::<bool>(),
    ) {
        let spec = SyntheticSpec {
            moving: 40,
            statics: 120,
            occluded: 0.1,
            ..SyntheticSpec::default()
        };
        let data = synthetic(&spec, seed);
        let refs: Vec<&LabeledPattern> = data.iter().collect();
        let p = GaParams {
            max_iterations: 4,
            pop_size,
            p_c,
            p_m,
            p_rm,
            confidence: if fp_reading { Confidence::Fp } else { Confidence::FpOverTp },
            example_values: if best_values {
                ExampleValues::BestAveragePnew
            } else {
                ExampleValues::Random
            },
            evolve_persistence,
            initial_population: if first {
                InitialPopulation::First
            } else {
                InitialPopulation::Fittest
            },
            ..GaParams::default()
        }
        .check()
        .unwrap();
        let mut ga = Ga::init(&refs, &p, seed).unwrap();
        check_state(&ga, pop_size)?;
        while !ga.is_done() {
            ga.next_iter();
            check_state(&ga, pop_size)?;
        }
        let selected: Vec<Rule> =
            ga.population().iter().filter(|i| i.is_selected()).map(|i| i.rule.clone()).collect();
        let kb = ga.finish();
        prop_assert_eq!(kb.rules, selected);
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
    let seized: Vec<usize> = ga.selected().iter().map(|i| i.seized).collect();
    assert_eq!(seized, vec![3, 2]);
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
            .install(|| serde_json::to_string(&learn(&refs, &p, 42, &mut |_| {}).unwrap()).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    let json = |seed| serde_json::to_string(&learn(&refs, &p, seed, &mut |_| {}).unwrap()).unwrap();
    assert_eq!(one, json(42));
    assert_ne!(one, json(43));
}

#[test]
fn one_example_gives_one_rule_that_detects_it() {
    // One moving example and nothing else: its own rule covers it and seizes its token.
    let data = [flat(0.5, 4, 1.0, true)];
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    for pop_size in [1, 2, 5] {
        let p = GaParams {
            max_iterations: 3,
            pop_size,
            ..GaParams::default()
        }
        .check()
        .unwrap();
        let kb = learn(&refs, &p, 1, &mut |_| {}).unwrap();
        assert!(!kb.rules.is_empty(), "pop_size {pop_size}");
        assert!(kb.is_positive(&data[0].pattern));
    }
}

#[test]
fn zero_iterations_keep_the_initial_population() {
    let data = small_data(13);
    let refs: Vec<&LabeledPattern> = data.iter().collect();
    let ga = Ga::init(&refs, &params(0), 13).unwrap();
    assert!(ga.is_done());
    let expected: Vec<Rule> = ga
        .population()
        .iter()
        .filter(|i| i.is_selected())
        .map(|i| i.rule.clone())
        .collect();
    assert!(!expected.is_empty());
    let kb = learn(&refs, &params(0), 13, &mut |_| panic!("no iteration")).unwrap();
    assert_eq!(kb.rules, expected);
}
