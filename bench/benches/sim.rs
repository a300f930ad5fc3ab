//! Simulator cost (issue 4): one simulated second of `paper-hall` (physics at 50 Hz, people,
//! both lasers at 10 Hz, noise and ground truth), and one pair of laser casts (front + rear,
//! 722 beams) with the analytic caster and with rapier's query pipeline. Target: >= 500x real
//! time for `paper-hall` on one core, i.e. under 2 ms per simulated second.
//!
//! Run: `cargo bench -p qftr-bench --bench sim -- --warm-up-time 1 --measurement-time 3`.
//!
//! Measured on the 2-vCPU dev machine (shared): one simulated second 0.74 ms still /
//! 0.74 ms moving (about 1350x real time), 1.46 ms with the physical laser model (690x); a
//! laser pair 9.3 us analytic against 157 us through rapier's query pipeline (its legs cast
//! as parry2d balls).

use std::hint::black_box;

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use qftr_sim::{Caster, SimConfig, Simulation};

const SEED: u64 = 2026;

/// `paper-hall` advanced `warm_s` seconds into its moving phase (people spread in the hall).
fn warmed(warm_s: f64) -> Simulation {
    warmed_with(warm_s, false)
}

/// [`warmed`], with the physical laser model (`[artefacts] model = "physical"`) when
/// `artefacts`.
fn warmed_with(warm_s: f64, artefacts: bool) -> Simulation {
    let mut cfg = SimConfig::default();
    if artefacts {
        cfg.artefacts.model = qftr_sim::ArtefactModel::Physical;
    }
    let mut sim = Simulation::new(&cfg, SEED).expect("paper-hall is valid");
    while sim.time() < warm_s {
        if sim.next_frame().is_none() {
            break;
        }
    }
    sim
}

fn one_simulated_second(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim");
    g.sample_size(20);
    for (phase, at, art) in [
        ("still", 10.0, false),
        ("moving", 50.0, false),
        ("moving-artefacts", 50.0, true),
    ] {
        let id = BenchmarkId::new(
            "paper-hall-1s",
            format!("phase={phase}-people=10-lasers=2x10Hz"),
        );
        g.bench_function(id, |b| {
            b.iter_batched(
                || warmed_with(at, art),
                |mut sim| {
                    let end = sim.time() + 1.0;
                    let mut frames = 0;
                    while sim.time() < end - 1e-9 {
                        match sim.next_frame() {
                            Some(f) => frames += black_box(f).scans.len(),
                            None => break,
                        }
                    }
                    // The simulation is returned: criterion drops it after the timing.
                    (frames, sim)
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

fn laser_pair(c: &mut Criterion) {
    let sim = warmed(50.0);
    let mut g = c.benchmark_group("laser-pair");
    for (name, caster) in [("analytic", Caster::Analytic), ("rapier", Caster::Rapier)] {
        let id = BenchmarkId::new(name, "beams=2x361-paper-hall");
        g.bench_function(id, |b| {
            b.iter(|| {
                (
                    black_box(sim.cast(0, caster)),
                    black_box(sim.cast(1, caster)),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, one_simulated_second, laser_pair);
criterion_main!(benches);
