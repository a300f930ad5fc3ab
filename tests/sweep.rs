//! End-to-end tests of `qftr sweep` and `qftr merge` on the `quick` scenario with the reduced
//! GA: the files a sweep writes, the same bytes whatever the thread count, shards that merge
//! into the whole, and bad input that exits 2 naming the flag.

use crate::util::{qftr_in, text};
use std::path::Path;
use std::process::{Command, Output};

/// `qftr sweep --quick` over 2 x 2 cells and 2 seeds into `out`, with `threads` rayon threads
/// and optionally a shard.
fn sweep(dir: &Path, out: &str, threads: &str, shard: Option<&str>) -> Output {
    let mut args = vec![
        "sweep",
        "--quick",
        "--people",
        "2,4",
        "--group-size",
        "1..=2",
        "--seeds",
        "2",
        "--quiet",
        "--out",
        out,
    ];
    if let Some(s) = shard {
        args.extend(["--shard", s]);
    }
    Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args(&args)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(dir)
        .output()
        .expect("qftr runs")
}

#[test]
fn a_sweep_writes_its_table_and_figure_and_merges_its_shards_into_the_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = sweep(dir, "whole", "2", None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("breaking point (groups up to 1"), "{out}");
    assert!(out.contains("8 jobs on `quick`"), "{out}");
    let json = std::fs::read_to_string(dir.join("whole/sweep.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 8);
    assert_eq!(v["summary"].as_array().unwrap().len(), 4);
    assert_eq!(v["breaking_points"].as_array().unwrap().len(), 2);
    // The tracker's CLEAR-MOT per job, and a breaking point on it per series (issue 13).
    assert_eq!(v["mota_breaking_points"].as_array().unwrap().len(), 2);
    for r in v["rows"].as_array().unwrap() {
        assert!(r["tracking"]["objects"].as_u64().is_some(), "{r}");
    }
    for r in v["rows"].as_array().unwrap() {
        let f1 = r["test"]["f1"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f1), "{r}");
        // Learned on one simulation, tested on another with true negatives.
        assert!(r["test_moving"].as_u64().unwrap() > 0 && r["test"]["tn"].as_u64().is_some());
        // Person level: walking people in range were there to find, and some were found.
        let p = &r["person"];
        let people = p["tp"].as_u64().unwrap() + p["fn"].as_u64().unwrap();
        assert!(people > 0 && p["tp"].as_u64().unwrap() > 0, "{r}");
        assert!((0.0..=1.0).contains(&p["recall"].as_f64().unwrap()), "{r}");
    }
    let csv = std::fs::read_to_string(dir.join("whole/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 9, "{csv}");
    assert!(csv.starts_with("people,group_size,robot_speed_mps,seed,"));
    let png = std::fs::read(dir.join("whole/sweep-f1.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 1000);

    // One thread: the same bytes.
    let o = sweep(dir, "one-thread", "1", None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("one-thread/sweep.json")).unwrap(),
        json,
        "the thread count changed a sweep's results"
    );

    // Three shards, merged: the whole sweep's rows, summaries and breaking points.
    for k in 1..=3 {
        let o = sweep(dir, &format!("part-{k}"), "2", Some(&format!("{k}/3")));
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let part: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("part-2/sweep.json")).unwrap())
            .unwrap();
    assert_eq!(part["rows"].as_array().unwrap().len(), 3);
    let o = qftr_in(
        dir,
        &["merge", "part-1", "part-2", "part-3", "--out", "merged"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("merged/sweep.json")).unwrap(),
        json,
        "merged shards differ from the whole sweep"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("merged/sweep.csv")).unwrap(),
        csv
    );
    // Merging parts of different sweeps is refused.
    let o = Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args([
            "sweep",
            "--quick",
            "--people",
            "2",
            "--group-size",
            "1",
            "--seeds",
            "1",
            "--min-f1",
            "0.5",
            "--quiet",
            "--out",
            "other",
        ])
        .current_dir(dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = qftr_in(dir, &["merge", "part-1", "other", "--out", "bad"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("cannot merge"), "{}", text(&o));
}

#[test]
fn bad_sweep_input_exits_2_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let base = ["sweep", "--quick", "--seeds", "1", "--quiet", "--out", "o"];
    for (extra, names) in [
        (vec!["--people", "0,2", "--group-size", "1"], "--people"),
        (vec!["--people", "2..=1", "--group-size", "1"], "--people"),
        (vec!["--people", "two", "--group-size", "1"], "--people"),
        (vec!["--people", "2", "--group-size", "0"], "--group-size"),
        (
            vec!["--people", "2", "--group-size", "1", "--robot-speed", "-1"],
            "--robot-speed",
        ),
        (
            vec!["--people", "2", "--group-size", "1", "--shard", "3/2"],
            "--shard",
        ),
        (
            vec!["--people", "2", "--group-size", "1", "--min-f1", "2"],
            "--min-f1",
        ),
        (
            vec!["--people", "2000", "--group-size", "1"],
            "crowd.people",
        ),
    ] {
        let args: Vec<&str> = base.iter().copied().chain(extra.iter().copied()).collect();
        let o = qftr_in(tmp.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(names), "{args:?}: {}", text(&o));
        assert!(!text(&o).contains("panicked"), "{}", text(&o));
    }
    // Nothing was written by a refused sweep.
    assert!(!tmp.path().join("o").exists());
    let o = qftr_in(tmp.path(), &["merge", "nowhere", "--out", "m"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("nowhere/sweep.json"), "{}", text(&o));
}
