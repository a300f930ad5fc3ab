//! Leg-level scoring of a still-scanner log and the funnel (`qftr eval --legs --funnel`) on the
//! shared recording leigh-still-7, scored as its README says (bearings -15 to +15 degrees,
//! below 5 m, the standing operator "don't care"). Only the output's structure and its
//! invariants are checked: stage counts never grow, the funnel's first stage holds the legs
//! inside the wedge, its last stage is the scoring's true positives, and the figures follow
//! from the counts. No accuracy figure is asserted on the recording's annotations (they are
//! test data).

use crate::util::{qftr_in, shared_dir, text};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const STAGES: [&str; 6] = [
    "in_window",
    "visible",
    "candidate",
    "p_new",
    "rule_fires",
    "matched",
];

pub(crate) fn still() -> PathBuf {
    let d = shared_dir().join("data/real/leigh-still-7");
    assert!(
        d.join("scans.clf").is_file()
            && d.join("truth.csv").is_file()
            && d.join("standing-operator.csv").is_file(),
        "the still recording is missing from {}",
        d.display()
    );
    d
}

/// The rows of a `truth.csv`-like file as `(scan, x bits, y bits)` (exact, for set operations).
fn rows(path: &Path) -> Vec<(usize, u64, u64)> {
    let text = std::fs::read_to_string(path).expect("read the rows");
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |s: &str| s.trim().parse::<f64>().expect("a number").to_bits();
            (f[0].trim().parse().expect("a scan"), n(f[3]), n(f[4]))
        })
        .collect()
}

/// The README's wedge: bearing -15..=15 degrees, range below 5 m (compared in radians, as the
/// program does, so that a label on the edge falls on the same side).
fn in_wedge(&(_, x, y): &(usize, u64, u64)) -> bool {
    let (x, y) = (f64::from_bits(x), f64::from_bits(y));
    let b = y.atan2(x);
    b >= (-15.0f64).to_radians() && b <= 15.0f64.to_radians() && x.hypot(y) < 5.0
}

fn train(dir: &Path) {
    let o = qftr_in(
        dir,
        &[
            "train",
            "--scenario",
            "quick",
            "--seed",
            "1",
            "--out",
            "kb.json",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

pub(crate) fn eval_args(d: &Path, dont_care: &Path) -> Vec<String> {
    let s = |p: PathBuf| p.display().to_string();
    [
        "eval",
        "--kb",
        "kb.json",
        "--log",
        &s(d.join("scans.clf")),
        "--truth",
        &s(d.join("truth.csv")),
        "--legs",
        "--window",
        "-15,15",
        "--max-range",
        "5",
        "--dont-care",
        &s(dont_care.to_path_buf()),
        "--funnel",
    ]
    .map(str::to_owned)
    .to_vec()
}

fn count(v: &Value, key: &str) -> usize {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("`{key}` is not a count in {v}")) as usize
}

#[test]
fn legs_and_funnel_of_the_still_log_hold_together() {
    let d = still();
    let tmp = tempfile::tempdir().expect("tmp");
    train(tmp.path());
    let mut args = eval_args(&d, &d.join("standing-operator.csv"));
    args.push("--json".into());
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = qftr_in(tmp.path(), &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let r: Value = serde_json::from_slice(&o.stdout).expect("one JSON document");

    // What the files say: the legs to find are the rows inside the wedge that are not the
    // operator's.
    let truth = rows(&d.join("truth.csv"));
    let operator = rows(&d.join("standing-operator.csv"));
    assert_eq!(operator.len(), 104, "the README's 104 operator legs");
    let op: BTreeSet<_> = operator.iter().copied().collect();
    let op_in_wedge = operator.iter().filter(|r| in_wedge(r)).count();
    let followed: Vec<_> = truth.iter().filter(|r| !op.contains(r)).collect();
    let to_find = followed.iter().filter(|r| in_wedge(r)).count();

    // leg_level: its fields, and the figures from the counts.
    let l = &r["leg_level"];
    let keys: BTreeSet<&str> = l
        .as_object()
        .expect("leg_level")
        .keys()
        .map(String::as_str)
        .collect();
    let want: BTreeSet<&str> = [
        "scans",
        "legs",
        "dont_care",
        "ignored",
        "tp",
        "fp",
        "fn",
        "precision",
        "recall",
        "f1",
    ]
    .into();
    assert_eq!(keys, want, "{l}");
    let (tp, fp, fn_) = (count(l, "tp"), count(l, "fp"), count(l, "fn"));
    assert_eq!(count(l, "scans"), count(&r, "laser_messages"));
    assert_eq!(count(l, "legs"), to_find, "{l}");
    assert_eq!(tp + fn_, count(l, "legs"), "{l}");
    assert_eq!(count(l, "dont_care"), op_in_wedge, "{l}");
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let (p, rc) = (ratio(tp, tp + fp), ratio(tp, tp + fn_));
    let f1 = if p + rc == 0.0 {
        0.0
    } else {
        2.0 * p * rc / (p + rc)
    };
    for (key, want) in [("precision", p), ("recall", rc), ("f1", f1)] {
        let got = l[key].as_f64().expect("a ratio");
        assert!((got - want).abs() < 1e-9, "{key}: {got} vs {want}");
    }
    assert_eq!(r["max_range_m"].as_f64(), Some(5.0));
    assert_eq!(r["window_deg"], serde_json::json!([-15.0, 15.0]));

    // funnel: the stages in order, never growing, lost = the step down, the first holding
    // the legs inside the wedge and the last the scoring's true positives.
    let f = &r["funnel"];
    assert_eq!(f["unit"], "leg");
    assert_eq!(count(f, "annotations"), followed.len(), "{f}");
    let stages = f["stages"].as_array().expect("stages");
    let names: Vec<&str> = stages.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, STAGES);
    let mut before = count(f, "annotations");
    let mut most = (0, "");
    for s in stages {
        let (reached, lost) = (count(s, "reached"), count(s, "lost"));
        assert!(reached <= before, "{f}");
        assert_eq!(lost, before - reached, "{f}");
        if lost > most.0 {
            most = (lost, s["name"].as_str().unwrap());
        }
        before = reached;
    }
    assert_eq!(count(&stages[0], "reached"), to_find, "{f}");
    assert_eq!(count(&stages[5], "reached"), tp, "{f}");
    if most.0 > 0 {
        assert_eq!(f["most_lost_at"], most.1, "{f}");
    }

    // The terminal: the leg-level line and the funnel's table.
    let args = eval_args(&d, &d.join("standing-operator.csv"));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = qftr_in(tmp.path(), &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("leg level (") && out.contains(&format!("tp {tp} fp {fp} fn {fn_}")),
        "{out}"
    );
    for name in STAGES {
        assert!(out.contains(name), "{out}");
    }
    assert!(out.contains("most lost at: "), "{out}");
}

#[test]
fn a_bad_dont_care_file_names_its_file_and_line() {
    let d = still();
    let tmp = tempfile::tempdir().expect("tmp");
    train(tmp.path());
    let bad = tmp.path().join("operator.csv");
    std::fs::write(
        &bad,
        "scan_index,timestamp,person_id,x,y\n0,1.0,0,0.6,0.1\n3,1.0,0,0.6\n",
    )
    .expect("write");
    let args = eval_args(&d, &bad);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = qftr_in(tmp.path(), &args);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--dont-care") && err.contains("operator.csv:3"),
        "{err}"
    );
}
