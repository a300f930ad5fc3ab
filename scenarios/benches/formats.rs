//! The file formats' costs: parsing the real CARMEN log, run-length encoding beam labels, and
//! writing a whole `quick` dataset folder (simulation included) in each format.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use qftr_scenarios::carmen::{ReadOptions, parse_log};
use qftr_scenarios::{Format, builtin, truth, write_dataset_dir};
use qftr_sim::BeamLabel;
use std::hint::black_box;
use std::path::Path;

fn carmen(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/real/leigh-moving-1/scans.clf");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return;
    };
    c.bench_function("carmen/parse/real-log-873x768", |b| {
        b.iter(|| {
            parse_log(black_box(&text), "scans.clf", &ReadOptions::default())
                .map(|l| l.lasers.len())
        })
    });
}

fn labels(c: &mut Criterion) {
    // A 361-beam scan: walls with a few legs and objects.
    let scan: Vec<BeamLabel> = (0..361)
        .map(|i| match i % 60 {
            0..=3 => BeamLabel::Leg {
                person: i / 60,
                leg: 0,
            },
            10..=13 => BeamLabel::Static(3),
            50..=59 => BeamLabel::Nothing,
            _ => BeamLabel::Wall,
        })
        .collect();
    c.bench_function("truth/rle/beams=361", |b| {
        b.iter(|| truth::encode_labels(black_box(&scan)).len())
    });
}

fn folder(c: &mut Criterion) {
    let s = builtin("quick").expect("quick");
    let tmp = tempfile::tempdir().expect("tmp");
    let mut g = c.benchmark_group("simulate-folder");
    g.sample_size(10);
    for (name, formats) in [
        ("carmen", vec![Format::Carmen]),
        ("all", vec![Format::Carmen, Format::Drow, Format::Mcap]),
    ] {
        g.bench_with_input(BenchmarkId::new("quick-8s", name), &formats, |b, f| {
            b.iter(|| {
                write_dataset_dir(&s, 1, &tmp.path().join(name), f, &mut |_, _| {}).map(|m| m.scans)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, carmen, labels, folder);
criterion_main!(benches);
