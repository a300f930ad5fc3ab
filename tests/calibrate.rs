//! `qftr calibrate` (issue 27) end to end on a short slice of leigh-still-demo: the search
//! keeps the best point seen, the written scenario extends the base and reproduces the
//! reported summary under `qftr realism`, the bytes do not depend on the number of threads,
//! and bad input is an error naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::util::{qftr_in, shared_dir};

/// The first `scans` laser lines of leigh-still-demo (with its comments), written to `dir`.
fn demo_slice(dir: &Path, scans: usize) -> PathBuf {
    let text = std::fs::read_to_string(shared_dir().join("data/real/leigh-still-demo/scans.clf"))
        .expect("leigh-still-demo");
    let mut out = String::new();
    let mut n = 0;
    for line in text.lines() {
        if line.starts_with("ROBOTLASER") {
            if n == scans {
                continue;
            }
            n += 1;
        }
        out.push_str(line);
        out.push('\n');
    }
    let p = dir.join("demo.clf");
    std::fs::write(&p, out).expect("slice");
    p
}

fn calibrate(dir: &Path, log: &Path, threads: &str, out: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qftr"))
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", threads)
        .args([
            "calibrate",
            "--log",
            log.to_str().expect("utf-8"),
            "--base",
            "paper-hall",
            "--params",
            "crowd.people,artefacts.reach_scale",
            "--budget",
            "4",
            "--rounds",
            "1",
            "--seeds",
            "2",
            "--seed",
            "3",
            "--out",
            out,
            "--json",
        ])
        .output()
        .expect("run qftr")
}

/// `qftr calibrate --json` of `log` from `still-lobby` with one seed, writing `fit.toml` in
/// `dir`: `--params` and then `extra`.
fn calibrate_still_lobby(dir: &Path, log: &Path, extra: &[&str]) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_qftr"))
        .current_dir(dir)
        .args(["calibrate", "--log", log.to_str().expect("utf-8")])
        .args(["--base", "still-lobby", "--seeds", "1", "--out", "fit.toml"])
        .args(["--json", "--params"])
        .args(extra)
        .output()
        .expect("run qftr");
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("--json")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn calibrate_writes_a_scenario_that_realism_reproduces() {
    let tmp = tempfile::tempdir().expect("tmp");
    let log = demo_slice(tmp.path(), 150);
    let o = calibrate(tmp.path(), &log, "2", "a/fit.toml");
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("--json");
    let history = r["history"].as_array().expect("history");
    assert_eq!(history.len(), 4);
    assert_eq!(r["seeds"], serde_json::json!([3, 4]));
    // The best seen never rises, and is the least objective so far; the objective is the
    // summary plus the separations, never below it.
    let mut least = f64::INFINITY;
    let mut best_summary = f64::NAN;
    for e in history {
        let s = e["summary"].as_f64().expect("summary");
        let o = e["objective"].as_f64().expect("objective");
        assert!(o >= s && o < s + 1.0, "{e}");
        if o < least {
            least = o;
            best_summary = s;
        }
        assert_eq!(e["best_so_far"].as_f64(), Some(least), "{e}");
        let seeds = e["per_seed"].as_array().expect("per_seed");
        let mean = seeds.iter().map(|v| v.as_f64().expect("f64")).sum::<f64>() / 2.0;
        assert!((mean - s).abs() < 1e-12);
    }
    // The start, then the sweep of the key whose statistic is farthest (each of its other
    // values from the start), the budget spent before Nelder-Mead.
    assert_eq!(history[0]["stage"], "start");
    for e in &history[1..] {
        assert_eq!(e["stage"], "sweep", "{e}");
        assert_eq!(e["swept"], history[1]["swept"], "{e}");
    }
    assert_eq!(r["sweep_evaluations"], 4);
    let after = r["after"]["objective"].as_f64().expect("after");
    assert_eq!(after, least);
    assert_eq!(r["after"]["summary"].as_f64(), Some(best_summary));
    assert!(after <= r["before"]["objective"].as_f64().expect("before"));
    // A still recording: no odometry or motion key is fitted, and the report says why.
    let kept = r["kept"].as_array().expect("kept");
    let why = |k: &str| {
        kept.iter()
            .find(|x| x["key"] == k)
            .map(|x| x["why"].as_str().unwrap_or("").to_string())
    };
    assert!(
        why("odometry.slip_turn")
            .expect("kept")
            .contains("does not move")
    );
    assert!(why("hall.width_m").expect("kept").contains("--params"));
    assert_eq!(r["facts"]["moving"], false);

    let toml = std::fs::read_to_string(tmp.path().join("a/fit.toml")).expect("fit.toml");
    assert!(toml.contains("extends = \"paper-hall\""), "{toml}");
    assert!(toml.contains("# fitted: crowd.people = ") && toml.contains("blobs_per_scan KS"));
    assert!(
        toml.contains("# fitted: artefacts.reach_scale = ")
            && toml.contains("model = \"physical\"")
    );
    // Fitted floats are written short (4 significant digits), as they were searched.
    for line in toml.lines().filter(|l| l.starts_with("reach_scale = ")) {
        let v = line.trim_start_matches("reach_scale = ");
        let digits = v.chars().filter(char::is_ascii_digit).collect::<String>();
        assert!(digits.trim_start_matches('0').len() <= 4, "{line}");
    }
    assert!(tmp.path().join("a/calibrate.json").is_file());
    assert!(tmp.path().join("a/calibrate.png").is_file());

    // `qftr realism` on the written scenario (its seed is the first one) gives the first
    // seed's summary of the best evaluation, bit for bit.
    let realism = |seed: &[&str], out: &str| -> serde_json::Value {
        let mut args = vec![
            "realism",
            "--log",
            log.to_str().expect("utf-8"),
            "--scenario",
            "a/fit.toml",
            "--out",
            out,
            "--json",
        ];
        args.extend_from_slice(seed);
        let o = qftr_in(tmp.path(), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&o.stdout).expect("realism --json")
    };
    assert_eq!(realism(&[], "r")["summary"], r["after"]["per_seed"][0]);

    // The best is scored again on as many seeds the search never saw (5 and 6 after 3 and 4):
    // `qftr realism --seed 5` gives the first of them.
    assert_eq!(r["held_out_seeds"], serde_json::json!([5, 6]));
    let held = &r["held_out"]["after"];
    assert_eq!(held["per_seed"].as_array().map(Vec::len), Some(2));
    assert_eq!(
        realism(&["--seed", "5"], "r5")["summary"],
        held["per_seed"][0]
    );
    assert!(
        toml.contains("# On seeds the search never saw (5, 6): "),
        "{toml}"
    );

    // One thread: the same bytes.
    let o = calibrate(tmp.path(), &log, "1", "b/fit.toml");
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |p: &str| std::fs::read(tmp.path().join(p)).expect(p);
    let a = String::from_utf8(read("a/calibrate.json")).expect("utf-8");
    let b = String::from_utf8(read("b/calibrate.json")).expect("utf-8");
    assert_eq!(a.replace("a/fit.toml", "b/fit.toml"), b);
    assert_eq!(read("a/fit.toml"), read("b/fit.toml"));
}

#[test]
fn the_place_is_swept_last_and_nelder_mead_leaves_it() {
    let tmp = tempfile::tempdir().expect("tmp");
    let log = demo_slice(tmp.path(), 100);
    let r = calibrate_still_lobby(
        tmp.path(),
        &log,
        &[
            "hall.layout_seed,artefacts.reach_scale",
            "--budget",
            "16",
            "--rounds",
            "1",
        ],
    );
    let history = r["history"].as_array().expect("history");
    assert_eq!(history.len(), 16);
    // The keys in report order: reach_scale, then the place. The start is place 1 (the
    // first seed); the place's sweep comes after reach_scale's and tries the other seven.
    let place = |e: &serde_json::Value| e["values"][1].as_i64().expect("a seed");
    assert_eq!(place(&history[0]), 1);
    let swept: Vec<&str> = history.iter().filter_map(|e| e["swept"].as_str()).collect();
    let reach = swept
        .iter()
        .take_while(|k| **k == "artefacts.reach_scale")
        .count();
    assert!((3..=4).contains(&reach), "{swept:?}");
    assert_eq!(swept.len(), reach + 7, "{swept:?}");
    assert!(swept[reach..].iter().all(|k| *k == "hall.layout_seed"));
    let nm = 1 + reach + 7;
    let tried: Vec<i64> = history[1 + reach..nm].iter().map(place).collect();
    assert_eq!(tried, (2..=8).collect::<Vec<_>>());
    // Nelder-Mead moves reach_scale only.
    let chosen = place(&history[nm]);
    for e in &history[nm..] {
        assert_eq!(e["stage"], "nelder-mead", "{e}");
        assert_eq!(place(e), chosen, "{e}");
    }
    // The written scenario names its place.
    let best = &history[r["best_evaluation"].as_u64().expect("best") as usize];
    let toml = std::fs::read_to_string(tmp.path().join("fit.toml")).expect("fit.toml");
    assert!(
        toml.contains(&format!("\nlayout_seed = {}\n", place(best))),
        "{toml}"
    );
}

#[test]
fn each_round_sweeps_again_from_the_best_so_far() {
    let tmp = tempfile::tempdir().expect("tmp");
    let log = demo_slice(tmp.path(), 100);
    // Without --rounds: two rounds, the default.
    let r = calibrate_still_lobby(
        tmp.path(),
        &log,
        &["artefacts.reach_scale,crowd.people", "--budget", "40"],
    );
    let history = r["history"].as_array().expect("history");
    assert_eq!(history.len(), 40);
    // Two rounds of 20: each a sweep, then Nelder-Mead.
    assert_eq!(r["round_starts"], serde_json::json!([0, 20]));
    let stage = |e: &serde_json::Value| e["stage"].as_str().expect("stage").to_string();
    let swept = r["sweep_evaluations"].as_u64().expect("sweep") as usize;
    assert!(history[1..swept].iter().all(|e| stage(e) == "sweep"));
    assert!(history[swept..20].iter().all(|e| stage(e) == "nelder-mead"));
    assert_eq!(stage(&history[20]), "sweep");
    // The second round's first key is swept from the first round's best: its points differ
    // from the best in that key alone.
    let objective = |e: &serde_json::Value| e["objective"].as_f64().expect("objective");
    let best = history[..20]
        .iter()
        .min_by(|a, b| objective(a).total_cmp(&objective(b)))
        .expect("a best");
    let key = history[20]["swept"].clone();
    let k = if key == "artefacts.reach_scale" { 0 } else { 1 };
    for e in history[20..].iter().take_while(|e| e["swept"] == key) {
        assert_eq!(e["values"][1 - k], best["values"][1 - k], "{e}");
        assert_ne!(e["values"][k], best["values"][k], "{e}");
    }
    assert_eq!(stage(&history[39]), "nelder-mead");
    let toml = std::fs::read_to_string(tmp.path().join("fit.toml")).expect("fit.toml");
    assert!(toml.contains("in 2 rounds of a sweep"), "{toml}");
}

#[test]
fn a_driving_robots_corridor_starts_the_hall_as_wide_as_the_simulated_one() {
    // `wheelchair` drives its chair along a 5 m hall's centre line, its laser seeing the left
    // side only (the right is the chair's blocked sector). Its simulated log's corridor is
    // 2.5 m to the left, so the search over the width starts at 5 m, not at the base's 10 m.
    let tmp = tempfile::tempdir().expect("tmp");
    let o = qftr_in(
        tmp.path(),
        &[
            "simulate",
            "--scenario",
            "wheelchair",
            "--out",
            "sim",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = qftr_in(
        tmp.path(),
        &[
            "calibrate",
            "--log",
            "sim/scans.clf",
            "--base",
            "paper-hall",
            "--params",
            "hall.width_m",
            "--budget",
            "1",
            "--seeds",
            "1",
            "--out",
            "fit/f.toml",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("--json");
    // Without --rounds a budget of one evaluation is still accepted: the default of two
    // rounds is capped by the budget (here the start alone).
    assert_eq!(r["facts"]["moving"], true);
    let room = &r["facts"]["room"];
    let left = room["left_m"].as_f64().expect("a wall to the left");
    assert!((left - 2.5).abs() < 0.1, "{room}");
    assert!(
        room["right_m"].is_null() && room["ahead_m"].is_null(),
        "{room}"
    );
    let width = &r["fitted"][0];
    assert_eq!(width["key"], "hall.width_m");
    let start = width["before"].as_f64().expect("the start");
    assert!((start - 2.0 * left).abs() < 1e-9, "{width}");
}

#[test]
fn calibrate_rejects_bad_input_by_name() {
    let tmp = tempfile::tempdir().expect("tmp");
    let log = shared_dir().join("data/real/leigh-still-demo/scans.clf");
    let log = log.to_str().expect("utf-8");
    let bad = tmp.path().join("bad.clf");
    std::fs::write(&bad, "ROBOTLASER1 0 -1.57 3.14 oops\n").expect("bad");
    // (base, out, extra arguments, what the error names)
    let cases: [(&str, &str, &[&str], &str); 7] = [
        (
            "paper-hall",
            "fit.toml",
            &["--params", "crowd.peple"],
            "crowd.peple",
        ),
        ("paper-hall", "fit.toml", &["--budget", "0"], "--budget"),
        ("paper-hall", "fit.toml", &["--seeds", "0"], "--seeds"),
        ("paper-hall", "fit.toml", &["--rounds", "0"], "--rounds"),
        (
            "paper-hall",
            "fit.toml",
            &["--budget", "3", "--rounds", "4"],
            "--rounds 4",
        ),
        ("no-such-hall", "fit.toml", &[], "no-such-hall"),
        ("paper-hall", "fit.txt", &[], ".toml"),
    ];
    for (base, out, extra, what) in cases {
        let mut args = vec!["calibrate", "--log", log, "--base", base, "--out", out];
        args.extend_from_slice(extra);
        let o = qftr_in(tmp.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(what), "{extra:?}: {}", stderr(&o));
    }
    let o = qftr_in(
        tmp.path(),
        &[
            "calibrate",
            "--log",
            bad.to_str().expect("utf-8"),
            "--base",
            "paper-hall",
            "--out",
            "fit.toml",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.clf"), "{}", stderr(&o));
    assert!(!tmp.path().join("fit.toml").exists());
}
