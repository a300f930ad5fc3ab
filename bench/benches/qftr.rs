//! Rule evaluation cost (issue 2): the DOF of one QFTR on one pattern of 10 instants x 8 cells,
//! for each persistence (Eq. 7, 8, 9), a rule whose gap label rejects the pattern (the early
//! exit), and a knowledge base of 20 rules. Target: under 100 ns per rule evaluation.
//! Before timing, a counting allocator checks that evaluating rules allocates nothing.
//!
//! Run: `cargo bench -p qftr-bench --bench qftr -- --warm-up-time 1 --measurement-time 3`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use qftr_core::chromosome::{Chromosome, GeneRanges};
use qftr_core::method::KnowledgeBase;
use qftr_core::pattern::Pattern;
use qftr_core::qftp::Persistence;
use qftr_core::rule::Rule;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The system allocator, counting allocations.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Panics if evaluating `f` 1000 times allocates.
fn assert_no_allocation(what: &str, mut f: impl FnMut() -> f32) {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut acc = 0.0;
    for _ in 0..1000 {
        acc += f();
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after, before, "{what} allocated ({acc})");
}

const SEED: u64 = 2026;
const N_MAX: usize = 5;

/// A pattern with `instants` of history over `cells` cells, random `P_new` in `[0, 1]`.
fn pattern(instants: usize, cells: usize, rng: &mut ChaCha8Rng) -> Pattern {
    let p_new = (0..(N_MAX + 1) * instants * cells)
        .map(|_| rng.random_range(0.0f32..=1.0))
        .collect();
    Pattern {
        still: false,
        gap: 0.6,
        beams: 9,
        beam_ids: vec![],
        n_cells: cells,
        t_before: instants,
        n_max: N_MAX,
        instants,
        p_new,
        laser: 0,
        laser_xy: [0.0; 2],
        odom_xy: [0.0; 2],
        shape: Default::default(),
    }
}

fn ranges(instants: usize) -> GeneRanges {
    GeneRanges {
        max_gap: 2.0,
        prec_gap: 0.01,
        max_beams: 40,
        t_before: instants,
        n_max: N_MAX,
        evolve_persistence: true,
        max_width: None,
    }
}

/// A rule whose gap and beams labels accept the pattern, with `S_t` over scans 2-9, so the
/// QFTP is evaluated in full.
fn rule(persistence: Persistence, r: &GeneRanges) -> Rule {
    Chromosome {
        b_gap: 0.3,
        n_neighbors: 3,
        b_new: 0.4,
        b_qs: 0.5,
        s_t: [1.0, 2.0, 9.0, 10.0],
        b_qt: 0.4,
        b_beams: 3,
        persistence,
        width: None,
    }
    .decode(r)
}

fn dof(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let (instants, cells) = (10, 8);
    let p = pattern(instants, cells, &mut rng);
    let r = ranges(instants);
    let id = format!("instants={instants}-cells={cells}");

    let partial = rule(Persistence::PartialPersistence, &r);
    for persistence in [
        Persistence::NonPersistence,
        Persistence::Persistence,
        Persistence::PartialPersistence,
    ] {
        let rule = rule(persistence, &r);
        assert_no_allocation("Rule::dof", || rule.dof(black_box(&p)));
    }

    let mut g = c.benchmark_group("dof");
    g.bench_function(&id, |b| b.iter(|| black_box(&partial).dof(black_box(&p))));
    for (name, persistence) in [
        ("non-persistence", Persistence::NonPersistence),
        ("persistence", Persistence::Persistence),
    ] {
        let rule = rule(persistence, &r);
        g.bench_function(BenchmarkId::new(name, &id), |b| {
            b.iter(|| black_box(&rule).dof(black_box(&p)))
        });
    }
    let mut rejecting = partial.clone();
    rejecting.big_gap =
        qftr_core::fuzzy::Trapezoid::right_shoulder(1.5, 0.01, 2.0).expect("a valid shoulder");
    g.bench_function(BenchmarkId::new("gap-rejects", &id), |b| {
        b.iter(|| black_box(&rejecting).dof(black_box(&p)))
    });
    g.finish();

    // A knowledge base of 20 random rules (decoded from mutated chromosomes).
    let n_rules = 20;
    let base = Chromosome {
        persistence: Persistence::PartialPersistence,
        ..Chromosome::from_example(&p.summary(3, 4), &r)
    };
    let rules = (0..n_rules)
        .map(|_| {
            let mut ch = base.clone();
            for _ in 0..5 {
                ch.mutate(0.25, &r, &mut rng);
            }
            ch.decode(&r)
        })
        .collect();
    let kb = KnowledgeBase::new(rules);
    assert_no_allocation("KnowledgeBase::best", || kb.best(black_box(&p)).0);
    let mut g = c.benchmark_group("kb-best");
    g.bench_function(format!("rules={n_rules}-{id}"), |b| {
        b.iter(|| black_box(&kb).best(black_box(&p)))
    });
    g.finish();
}

criterion_group!(benches, dof);
criterion_main!(benches);
