//! Floor plans (issue 11): the cost of a laser scan must not grow with the size of the plan
//! (the caster visits only the static targets in a grid around the laser, within its range),
//! and a 60 m x 50 m plan with 30 people must simulate at >= 100x real time on one core.
//!
//! - `plan_scan/<L>x<W>`: one front-laser scan (361 beams, 8 m) in a `station-concourse` of
//!   L x W metres, nobody in it: 24 x 15, 48 x 30 and 96 x 60 (16 times the floor area and
//!   about 16 times the static targets).
//! - `plan_second/60x50`: one simulated second of the 60 m x 50 m concourse with 30 walking
//!   people (physics at 50 Hz, both lasers at 10 Hz): under 10 ms is >= 100x real time.
//!
//! - `map_scan/office-60x60`, `map_second/office-60x60`: the same on a SLAM-like ROS map of a
//!   whole office floor (`scenarios/files/office-60x60-map.toml`: 60 x 60 m at 0.05 m, 63,550
//!   occupied pixels with rough edges, gaps and every speck kept) with 30 people: one
//!   front-laser scan, and one simulated second (physics at 50 Hz, both lasers at 10 Hz).
//!   Under 3.3 ms a second is >= 300x real time.
//!
//! Run: `cargo bench -p qftr-bench --bench plan -- --warm-up-time 1 --measurement-time 3`.
//!
//! Measured on the 2-vCPU dev machine (shared, loaded): a scan 12.6 us / 5.6 us / 7.5 us in
//! the 24 x 15, 48 x 30 and 96 x 60 plans (what the laser sees nearby sets the cost, not the
//! plan); one simulated second of the 60 x 50 plan with 30 people 1.67 ms (about 600x real
//! time), of the 60 x 60 m office map with 30 people 3.10 ms (323x).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use qftr_sim::{Caster, Simulation};

const SEED: u64 = 2026;

fn concourse(l: f64, w: f64, people: u32) -> Simulation {
    let mut s = qftr_scenarios::builtin("station-concourse").expect("built-in");
    s.sim.hall.length_m = l;
    s.sim.hall.width_m = w;
    s.sim.crowd.people = people;
    s.sim.crowd.standing = 0;
    let mut sim = Simulation::new(&s.sim, SEED).expect("valid");
    // Into the moving phase.
    while sim.time() < 8.0 && sim.next_frame().is_some() {}
    sim
}

/// The SLAM-like office map with its 30 people, into the driving phase.
fn office_map() -> Simulation {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/files/office-60x60-map.toml"
    );
    let s = qftr_scenarios::resolve(file).expect("the shipped map scenario");
    let mut sim = Simulation::new(&s.sim, SEED).expect("valid");
    while sim.time() < 8.0 && sim.next_frame().is_some() {}
    sim
}

fn map_scan(c: &mut Criterion) {
    let mut g = c.benchmark_group("map_scan");
    let sim = office_map();
    g.bench_function("office-60x60", |b| {
        b.iter(|| black_box(sim.cast(0, Caster::Analytic)))
    });
    g.finish();
}

fn map_second(c: &mut Criterion) {
    one_second(c, "map_second", "office-60x60", office_map);
}

/// One simulated second of the simulation `setup` makes, as benchmark `group/name`.
fn one_second(c: &mut Criterion, group: &str, name: &str, setup: impl Fn() -> Simulation) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    g.bench_function(name, |b| {
        b.iter_batched(
            &setup,
            |mut sim| {
                let end = sim.time() + 1.0;
                while sim.time() < end && sim.next_frame().is_some() {}
                black_box(sim.time());
                // Returned: criterion drops it after the timing (dropping a whole building's
                // world, ~2.6 ms, is not part of a simulated second).
                sim
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn plan_scan(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan_scan");
    for (l, w) in [(24.0, 15.0), (48.0, 30.0), (96.0, 60.0)] {
        let sim = concourse(l, w, 0);
        g.bench_with_input(
            BenchmarkId::from_parameter(format!("{l}x{w}")),
            &sim,
            |b, sim| b.iter(|| black_box(sim.cast(0, Caster::Analytic))),
        );
    }
    g.finish();
}

fn plan_second(c: &mut Criterion) {
    one_second(c, "plan_second", "60x50", || concourse(60.0, 50.0, 30));
}

criterion_group!(benches, plan_scan, plan_second, map_scan, map_second);
criterion_main!(benches);
