//! The file formats' costs: parsing the real CARMEN log, run-length encoding beam labels,
//! writing a whole `quick` dataset folder (simulation included) in each format, and reading
//! recordings (`recordings/*`, in scans per second: the shared ROS 1 bag, the same scans as a
//! ROS 2 CDR MCAP, our own Foxglove JSON export).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use qftr_scenarios::formats::truth;
use qftr_scenarios::recordings::carmen::{ReadOptions, parse_log};
use qftr_scenarios::{Format, builtin, write_dataset_dir};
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

/// ROS 2 `sensor_msgs/msg/LaserScan`, for the `cdr` encoder.
#[derive(serde::Serialize)]
struct Ros2Scan {
    sec: i32,
    nanosec: u32,
    frame_id: String,
    angles: [f32; 3],
    times: [f32; 2],
    range_min: f32,
    range_max: f32,
    ranges: Vec<f32>,
    intensities: Vec<f32>,
}

fn recordings(c: &mut Criterion) {
    use qftr_scenarios::recordings::{LogOptions, read_any};
    let zip = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/real/leigh-moving-1/general_tracking_moving_1.bag.zip");
    let Ok(f) = std::fs::File::open(&zip) else {
        return;
    };
    let tmp = tempfile::tempdir().expect("tmp");
    zip::ZipArchive::new(f)
        .and_then(|mut a| a.extract(tmp.path()))
        .expect("unzip");
    let bag = tmp.path().join("general_tracking_moving_1.bag");
    let opts = LogOptions::default();
    let log = read_any(&bag, &opts).expect("bag");
    // The bag's scans as a ROS 2 MCAP (CDR, chunked with the writer's default compression).
    let mcap_path = tmp.path().join("scans.mcap");
    {
        let out = std::io::BufWriter::new(std::fs::File::create(&mcap_path).expect("mcap"));
        let mut w = mcap::Writer::new(out).expect("writer");
        let sid = w
            .add_schema("sensor_msgs/msg/LaserScan", "ros2msg", b"")
            .expect("schema");
        let ch = w
            .add_channel(sid, "/scan", "cdr", &Default::default())
            .expect("channel");
        for (k, m) in log.lasers.iter().enumerate() {
            let s = &m.scan;
            let t = s.timestamp;
            let msg = Ros2Scan {
                sec: t.floor() as i32,
                nanosec: ((t - t.floor()) * 1e9) as u32,
                frame_id: "laser".into(),
                angles: [
                    s.angle_min as f32,
                    s.angle(s.ranges.len() - 1) as f32,
                    s.angle_increment as f32,
                ],
                times: [0.0, 0.133],
                range_min: s.range_min,
                range_max: s.range_max,
                ranges: s.ranges.clone(),
                intensities: vec![],
            };
            let data = cdr::serialize::<_, _, cdr::CdrLe>(&msg, cdr::Infinite).expect("cdr");
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: k as u32,
                log_time: (t * 1e9) as u64,
                publish_time: (t * 1e9) as u64,
            };
            w.write_to_known_channel(&h, &data).expect("write");
        }
        w.finish().expect("finish");
    }
    let quick = tmp.path().join("quick");
    write_dataset_dir(
        &builtin("quick").expect("quick"),
        1,
        &quick,
        &[Format::Mcap],
        &mut |_, _| {},
    )
    .expect("quick");
    let rig = LogOptions {
        scan_topic: Some("/laser/front,/laser/rear".into()),
        ..LogOptions::default()
    };
    let fox = quick.join("dataset.mcap");
    let fox_scans = read_any(&fox, &rig).expect("export").lasers.len();
    let mut g = c.benchmark_group("recordings");
    g.sample_size(10);
    for (name, path, o, n) in [
        ("bag/leigh-moving-1", &bag, &opts, log.lasers.len()),
        (
            "mcap-ros2-cdr/leigh-moving-1",
            &mcap_path,
            &opts,
            log.lasers.len(),
        ),
        ("mcap-foxglove-json/quick-8s", &fox, &rig, fox_scans),
    ] {
        g.throughput(criterion::Throughput::Elements(n as u64));
        g.bench_function(name, |b| {
            b.iter(|| read_any(black_box(path), o).map(|l| l.lasers.len()))
        });
    }
    g.finish();
}

criterion_group!(benches, carmen, labels, folder, recordings);
criterion_main!(benches);
