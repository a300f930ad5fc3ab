//! criterion bench of tracking alone (issue 13): one `Tracker::update` (leg pairing,
//! prediction, gated Hungarian association, updates, confirmation, deletion, new tracks) per
//! scan, with the default settings. Target: >= 10,000 scans per second per core (100 us).
//!
//! Data: 512 scans at 7.5 Hz built outside the timed closure and cycled: eight people walking
//! on circles around the origin, each seen as two legs 0.2 m apart (one leg alone on one scan
//! in four, nothing on one in ten), plus four false detections per scan scattered over a
//! 16 x 16 m square (from a fixed ChaCha seed). A second case has 30 people and 12 false
//! detections per scan (a crowded hall).
//!
//! Measured 2026-12-15 on the shared 2-core machine under load (load average 6-8 from other
//! builds; criterion means): 14 us per scan with 8 people (~71,000 scans/s per core), 99 us
//! with 30 people (~10,100 scans/s). Splitting the assignment into connected components
//! first took the crowded case from 237 us to 113 us (the same load).
//!
//! `cargo bench -p qftr-bench --bench track -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use qftr_core::track::{LegDetection, Tracker, TrackerParams};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SCANS: usize = 512;
const DT: f64 = 1.0 / 7.5;

fn stream(people: usize, clutter: usize) -> Vec<Vec<LegDetection>> {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let det = |xy: [f64; 2]| LegDetection {
        odom_xy: xy,
        static_cell: false,
    };
    (0..SCANS)
        .map(|k| {
            let mut legs = Vec::new();
            for p in 0..people {
                if (k + p) % 10 == 0 {
                    continue;
                }
                let radius = 1.5 + 0.25 * p as f64;
                let phase = p as f64 * 0.7 + k as f64 * DT * 1.0 / radius;
                let c = [radius * phase.cos(), radius * phase.sin()];
                let n = [phase.cos(), phase.sin()];
                legs.push(det([c[0] + 0.1 * n[0], c[1] + 0.1 * n[1]]));
                if (k + p) % 4 != 0 {
                    legs.push(det([c[0] - 0.1 * n[0], c[1] - 0.1 * n[1]]));
                }
            }
            for _ in 0..clutter {
                legs.push(det([
                    rng.random_range(-8.0..8.0),
                    rng.random_range(-8.0..8.0),
                ]));
            }
            legs
        })
        .collect()
}

fn bench_track(c: &mut Criterion) {
    let mut g = c.benchmark_group("track");
    g.throughput(Throughput::Elements(1));
    for (name, people, clutter) in [("8 people", 8, 4), ("30 people", 30, 12)] {
        let scans = stream(people, clutter);
        let mut tracker = Tracker::new(TrackerParams::default()).expect("defaults check");
        let mut k = 0usize;
        g.bench_function(format!("update, {name}"), |b| {
            b.iter(|| {
                let legs = &scans[k % SCANS];
                tracker.update(k as f64 * DT, black_box(legs));
                k += 1;
                black_box(tracker.reported().len())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_track);
criterion_main!(benches);
