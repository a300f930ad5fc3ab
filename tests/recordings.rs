//! ROS 1 bags and MCAP files as inputs (issue 14): the shared bag gives the detections and the
//! `eval` figures of its CARMEN conversion and the two still bags without odometry the
//! detections of theirs, `qftr convert` rebuilds the shared conversions (truth.csv, readings),
//! our own MCAP export detects as its CARMEN log does, and broken files exit 2.

use crate::util::{qftr_in, shared_bag, shared_dir, text};
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `detect --json` lines.
fn detections(dir: &Path, args: &[&str]) -> Vec<serde_json::Value> {
    let mut a = vec!["detect", "--kb", "kb.json", "--json"];
    a.extend_from_slice(args);
    let o = qftr_in(dir, &a);
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// How many scans have as many detections in both runs, at positions within `tol` metres.
fn same_detections(a: &[serde_json::Value], b: &[serde_json::Value], tol: f64) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .filter(|(x, y)| {
            let (dx, dy) = (
                x["detections"].as_array().expect("detections"),
                y["detections"].as_array().expect("detections"),
            );
            dx.len() == dy.len()
                && dx.iter().zip(dy).all(|(p, q)| {
                    ["laser_xy", "odom_xy"].iter().all(|k| {
                        (0..2).all(|i| {
                            (p[k][i].as_f64().unwrap_or(f64::NAN)
                                - q[k][i].as_f64().unwrap_or(f64::NAN))
                            .abs()
                                <= tol
                        })
                    }) && p["rule"] == q["rule"]
                })
        })
        .count()
}

fn person_level(dir: &Path, log: &Path, extra: &[&str]) -> serde_json::Value {
    let truth = shared_dir().join("data/real/leigh-moving-1/truth.csv");
    let mut a = vec![
        "eval",
        "--kb",
        "kb.json",
        "--log",
        s(log),
        "--truth",
        s(&truth),
        "--json",
    ];
    a.extend_from_slice(extra);
    let o = qftr_in(dir, &a);
    assert!(o.status.success(), "{}", text(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("eval --json");
    r["person_level"].clone()
}

/// The shared bag against its CARMEN conversion (`scans.clf`), with a knowledge base trained
/// in simulation (wheelchair scenario, seed 1). The conversion wrote the bag's NaN readings as
/// no return; read so (`--nan-is-no-return`), the bag gives the same person-level figures and
/// the same detections on all but 5 of 873 scans (measured; the conversion rounded poses to
/// 0.1 mm, which moves a pattern across a threshold there; 866 are asserted), every position
/// within 1 mm (detections are printed to the millimetre). Read by REP 117 (NaN is invalid, the default),
/// 40048 NaN readings change meaning and the figures differ: they are printed, not gated.
#[test]
fn the_shared_bag_detects_as_its_carmen_conversion() {
    let real = shared_dir().join("data/real/leigh-moving-1");
    let bag = shared_bag();
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/files/wheelchair.toml");
    let o = qftr_in(
        dir,
        &[
            "train",
            "--scenario",
            s(&scenario),
            "--seed",
            "1",
            "--out",
            "kb.json",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "train: {}", text(&o));
    let clf = detections(dir, &["--log", s(&real.join("scans.clf"))]);
    let from_bag = detections(dir, &["--log", s(bag), "--nan-is-no-return"]);
    assert_eq!(clf.len(), 873);
    let same = same_detections(&clf, &from_bag, 0.0011);
    assert!(same >= 866, "{same} of 873 scans with the same detections");
    let a = person_level(dir, &real.join("scans.clf"), &[]);
    let b = person_level(dir, bag, &["--nan-is-no-return"]);
    for set in ["all", "annotated"] {
        for k in ["tp", "fp", "fn"] {
            assert_eq!(a[set][k], b[set][k], "{set} {k}: {a} vs {b}");
        }
        for k in ["precision", "recall", "f1"] {
            let (x, y) = (a[set][k].as_f64().unwrap(), b[set][k].as_f64().unwrap());
            assert!((x - y).abs() < 1e-9, "{set} {k}: {x} vs {y}");
        }
    }
    // REP 117 (the default): the same people are found; NaN beams no longer clear the grid.
    let rep117 = person_level(dir, bag, &[]);
    println!(
        "scans.clf: all {} / annotated {}; bag (REP 117): all {} / annotated {}",
        a["all"], a["annotated"], rep117["all"], rep117["annotated"]
    );
    assert_eq!(rep117["all"]["tp"].as_u64().map(|t| t > 0), Some(true));
}

/// The fields of a CARMEN log's `ROBOTLASER1` lines: per line, its readings and the six pose
/// values after them (laser x y theta, robot x y theta).
fn laser_lines(clf: &str) -> Vec<(Vec<f64>, Vec<f64>)> {
    clf.lines()
        .filter(|l| l.starts_with("ROBOTLASER1 "))
        .map(|l| {
            let f: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .take_while(|w| w.parse::<f64>().is_ok())
                .map(|w| w.parse().expect("a number"))
                .collect();
            let n = f[7] as usize;
            (f[8..8 + n].to_vec(), f[9 + n..15 + n].to_vec())
        })
        .collect()
}

/// The two still recordings of leg_tracker (`leigh-still-7`, `leigh-still-demo`) have no
/// odometry and no tf: `qftr convert` writes their scans with the fixed pose 0 0 0 and no
/// `ODOM` lines, and `qftr detect` finds on the CARMEN log what it finds on the bag, message by
/// message, every position within 1e-9 m: the writer prints each range as the shortest text that
/// reads back as the same f32 and the angles and timestamps in full, so nothing is rounded
/// (measured: the two `--json` outputs are byte for byte the same; 510 messages with 273
/// detections, 1265 with 5143, knowledge base of `quick`). The readings are the shared
/// `scans.clf`'s: equal within its 3 decimals, or invalid in both (below 0.03 m: the shared log
/// keeps the driver's error values 0.006-0.015 m, convert writes 0). Only NaN differs: the
/// demo bag holds 4413 NaN readings, which convert writes as invalid (REP 117, the default) and
/// the shared log as no return (5.600), so the shared log is matched by
/// `convert --nan-is-no-return`, and the default differs from that exactly at those readings.
#[test]
fn a_bag_without_odometry_detects_as_its_carmen_conversion() {
    let real = shared_dir().join("data/real");
    let tmp = crate::util::quick_kb();
    let dir = tmp.path();
    for (folder, bag, scans, nans) in [
        ("leigh-still-7", "positive_7.bag", 510, 0),
        (
            "leigh-still-demo",
            "demo_stationary_simple_environment.bag",
            1265,
            4413,
        ),
    ] {
        let bag = real.join(folder).join(bag);
        let o = qftr_in(dir, &["convert", s(&bag), "--out", "x.clf"]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(
            text(&o).contains(&format!("{scans} scans, 0 odometry messages")),
            "{}",
            text(&o)
        );
        let clf = std::fs::read_to_string(dir.join("x.clf")).expect("x.clf");
        assert_eq!(clf.lines().filter(|l| l.starts_with("ODOM ")).count(), 0);
        let ours = laser_lines(&clf);
        assert_eq!(ours.len(), scans, "{folder}");
        assert!(ours.iter().all(|(_, pose)| pose == &[0.0; 6]), "{folder}");

        let from_bag = detections(dir, &["--log", s(&bag)]);
        let from_clf = detections(dir, &["--log", "x.clf"]);
        assert_eq!(from_bag.len(), scans, "{folder}");
        assert_eq!(
            same_detections(&from_bag, &from_clf, 1e-9),
            scans,
            "{folder}"
        );
        for (a, b) in from_bag.iter().zip(&from_clf) {
            assert_eq!(
                (&a["scan"], &a["laser"], a["timestamp"].as_f64()),
                (&b["scan"], &b["laser"], b["timestamp"].as_f64()),
                "{folder}"
            );
        }
        let found: usize = from_bag
            .iter()
            .map(|m| m["detections"].as_array().expect("detections").len())
            .sum();
        println!("{folder}: {scans} messages, {found} detections from the bag and from x.clf");
        assert!(found > 0, "{folder}: no detection, so nothing was compared");

        // Against the shared conversion: NaN as no return, as it was made.
        let o = qftr_in(
            dir,
            &["convert", s(&bag), "--out", "n.clf", "--nan-is-no-return"],
        );
        assert!(o.status.success(), "{}", text(&o));
        let nan_as_no_return =
            laser_lines(&std::fs::read_to_string(dir.join("n.clf")).expect("n.clf"));
        let shared = laser_lines(
            &std::fs::read_to_string(real.join(folder).join("scans.clf")).expect("scans.clf"),
        );
        assert_eq!(shared.len(), scans, "{folder}");
        let mut nan = 0;
        for (k, ((a, _), ((b, _), (c, _)))) in ours
            .iter()
            .zip(nan_as_no_return.iter().zip(&shared))
            .enumerate()
        {
            assert_eq!((a.len(), b.len()), (c.len(), c.len()), "{folder} scan {k}");
            for (i, ((&x, &y), &z)) in a.iter().zip(b).zip(c).enumerate() {
                assert!(
                    (y - z).abs() <= 0.0005 || (y < 0.03 && z < 0.03),
                    "{folder} scan {k} beam {i}: {y} converted, {z} in scans.clf"
                );
                if x != y {
                    // A NaN is written -1 (invalid), apart from the error values' 0.
                    assert!(x == -1.0 && y > 0.0, "{folder} scan {k} beam {i}: {x}, {y}");
                    nan += 1;
                }
            }
        }
        assert_eq!(nan, nans, "{folder}: NaN readings");
    }
}

/// `qftr convert --truth-topic` rebuilds the shared truth.csv from the bag's annotations, and
/// the CARMEN log it writes reads back with the bag's scans.
#[test]
fn convert_rebuilds_the_shared_conversion() {
    let tmp = tempfile::tempdir().expect("tmp");
    let o = qftr_in(
        tmp.path(),
        &[
            "convert",
            s(shared_bag()),
            "--out",
            "out/scans.clf",
            "--truth-topic",
            "/ground_truth_people_tracks",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("873 scans, 11561 odometry messages"),
        "{}",
        text(&o)
    );
    let ours = std::fs::read_to_string(tmp.path().join("out/truth.csv")).expect("truth.csv");
    let shared = std::fs::read_to_string(shared_dir().join("data/real/leigh-moving-1/truth.csv"))
        .expect("shared truth.csv");
    assert_eq!(ours, shared.replace("\r\n", "\n"));
    let clf = std::fs::read_to_string(tmp.path().join("out/scans.clf")).expect("scans.clf");
    assert_eq!(
        clf.lines()
            .filter(|l| l.starts_with("ROBOTLASER1 "))
            .count(),
        873
    );
    assert_eq!(
        clf.lines().filter(|l| l.starts_with("ODOM ")).count(),
        11561
    );
    // Nothing but the two files: written through temporary files renamed into place.
    let names = std::fs::read_dir(tmp.path().join("out"))
        .expect("out")
        .count();
    assert_eq!(names, 2);
    // A topic that is not there: exit 2, the topics listed.
    let o = qftr_in(
        tmp.path(),
        &[
            "convert",
            s(shared_bag()),
            "--out",
            "x.clf",
            "--truth-topic",
            "/people",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("/ground_truth_people_tracks (leg_tracker/Person)"),
        "{}",
        text(&o)
    );
}

/// Our own MCAP export (`qftr simulate --format carmen,mcap`) detects as its CARMEN log does;
/// truncated bags and MCAP files and unknown topics exit 2 with the file named.
#[test]
fn our_mcap_export_detects_as_its_carmen_log_and_broken_files_exit_2() {
    let tmp = crate::util::quick_kb();
    let dir = tmp.path();
    let o = qftr_in(
        dir,
        &[
            "simulate",
            "--scenario",
            "quick",
            "--format",
            "carmen,mcap",
            "--out",
            "d",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "simulate: {}", text(&o));
    let clf = detections(dir, &["--log", "d/scans.clf"]);
    let mcap = detections(
        dir,
        &[
            "--log",
            "d/dataset.mcap",
            "--scan-topic",
            "/laser/front,/laser/rear",
        ],
    );
    assert!(
        clf.iter()
            .any(|m| !m["detections"].as_array().unwrap().is_empty())
    );
    assert_eq!(same_detections(&clf, &mcap, 1e-9), clf.len());

    let bytes = std::fs::read(dir.join("d/dataset.mcap")).expect("mcap");
    std::fs::write(dir.join("cut.mcap"), &bytes[..bytes.len() / 2]).expect("write");
    let bag = std::fs::read(shared_bag()).expect("bag");
    std::fs::write(dir.join("cut.bag"), &bag[..bag.len() / 3]).expect("write");
    for (file, says) in [
        ("cut.mcap", "cut.mcap: the record after message"),
        (
            "cut.bag",
            "cut.bag: bag header record: the index should start",
        ),
    ] {
        let o = qftr_in(dir, &["detect", "--kb", "kb.json", "--log", file]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(says), "{}", text(&o));
    }
    let o = qftr_in(
        dir,
        &[
            "detect",
            "--kb",
            "kb.json",
            "--log",
            s(shared_bag()),
            "--scan-topic",
            "/front",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("no LaserScan topic `/front` (the file has: /scan)"),
        "{}",
        text(&o)
    );
}
