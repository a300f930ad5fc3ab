//! ROS 1 bags and MCAP files as inputs (issue 14): the shared bag gives the detections and the
//! `eval` figures of its CARMEN conversion, `qftr convert` rebuilds that conversion's truth.csv,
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
