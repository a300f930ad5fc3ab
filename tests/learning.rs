//! End-to-end tests of learning and the accuracy gates (issue 6).
//!
//! One `qftr paper --quick` run (the `quick` scenario, fixed seed, reduced GA, 5 folds) is
//! shared by the tests of this module: it must keep learning (test % correct and F1 above
//! gates set a few points below what it measured), its report must satisfy the contract, and
//! `qftr gate` must pass and fail on it with a sentence. Input errors must exit 2 naming the
//! file. The main job itself (`paper-hall`, seed 1) must beat the paper's Table I test figure.

use crate::util::{qftr, qftr_in, shared_dir, text};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Seed of the shared quick run.
const SEED: &str = "7";

/// The gates. Measured on seed 7 (see the comments at the asserts): the thresholds sit a few
/// points below, so a change that breaks learning fails, while noise does not.
// Measured on the final simulator and perception (seed 7, 5 folds, --quick GA): test %
// correct 98.49 ± 2.07 over folds, F1 0.9924 (earlier builds: 97.36 and 0.9868; seeds 1-4:
// 97.90-98.54, F1 0.989-0.993). The bar sits about 1.7 fold-sigmas below.
const MIN_TEST_PERCENT_CORRECT: f64 = 95.0;
const MIN_TEST_F1: f64 = 0.97;

/// The paper-hall gate: the paper's own Table I test figure is the bar for the
/// cross-validation (measured 98.84 ± 1.11, F1 0.9942 on seed 1); the fresh-seed test
/// (measured 95.67 %, F1 0.9788) must stay a couple of points below it.
const PAPER_TEST_PERCENT_CORRECT: f64 = 96.10;
const PAPER_MIN_TEST_F1: f64 = 0.98;
const PAPER_MIN_FRESH_PERCENT_CORRECT: f64 = 93.0;
const PAPER_MIN_FRESH_F1: f64 = 0.96;

struct Run {
    _dir: tempfile::TempDir,
    out: PathBuf,
    stdout: String,
    report: serde_json::Value,
}

fn quick_run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let (dir, o) = qftr(&[
            "paper", "--quick", "--seed", SEED, "--out", "out", "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let out = dir.path().join("out");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap())
                .unwrap();
        Run {
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            _dir: dir,
            out,
            report,
        }
    })
}

fn num(v: &serde_json::Value, pointer: &str) -> f64 {
    v.pointer(pointer)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("report.json has no number at {pointer}"))
}

#[test]
fn quick_cross_validation_keeps_learning() {
    let r = &quick_run().report;
    let pc = num(r, "/test/percent_correct/mean");
    let f1 = num(r, "/test_detection/f1");
    assert!(
        pc >= MIN_TEST_PERCENT_CORRECT,
        "test % correct {pc:.2} fell below the gate {MIN_TEST_PERCENT_CORRECT}"
    );
    assert!(
        f1 >= MIN_TEST_F1,
        "test F1 {f1:.4} fell below the gate {MIN_TEST_F1}"
    );
    // Table I arithmetic holds fold by fold.
    for f in r["per_fold"].as_array().unwrap() {
        let (fp, fn_, n) = (num(f, "/test/fp"), num(f, "/test/fn"), num(f, "/test/n_ex"));
        let expect = 100.0 * (1.0 - (fp + fn_) / n);
        assert!((num(f, "/test/percent_correct") - expect).abs() < 1e-9);
    }
}

/// `cargo run --release`'s experiment (paper-hall, seed 1, 5 folds, the paper's GA) beats the
/// paper's test % correct, and the knowledge base learned on all of it generalises to a new
/// simulation.
#[test]
fn paper_hall_beats_the_papers_table_i() {
    let (dir, o) = qftr(&["paper", "--out", "out", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/report.json")).unwrap())
            .unwrap();
    let pc = num(&r, "/test/percent_correct/mean");
    let f1 = num(&r, "/test_detection/f1");
    let fresh_pc = num(&r, "/test_fresh_seed/test/percent_correct");
    let fresh_f1 = num(&r, "/test_fresh_seed/detection/f1");
    assert!(
        pc >= PAPER_TEST_PERCENT_CORRECT,
        "paper-hall test % correct {pc:.2} is below the paper's {PAPER_TEST_PERCENT_CORRECT}"
    );
    assert!(
        f1 >= PAPER_MIN_TEST_F1,
        "paper-hall test F1 {f1:.4} fell below {PAPER_MIN_TEST_F1}"
    );
    assert!(
        fresh_pc >= PAPER_MIN_FRESH_PERCENT_CORRECT,
        "fresh-seed % correct {fresh_pc:.2} fell below {PAPER_MIN_FRESH_PERCENT_CORRECT}"
    );
    assert!(
        fresh_f1 >= PAPER_MIN_FRESH_F1,
        "fresh-seed F1 {fresh_f1:.4} fell below {PAPER_MIN_FRESH_F1}"
    );
}

#[test]
fn quick_report_follows_the_contract() {
    let run = quick_run();
    let r = &run.report;
    assert_eq!(r["scenario"], "quick");
    assert_eq!(r["seed"], 7);
    assert_eq!(r["folds"], 5);
    assert_eq!(r["per_fold"].as_array().unwrap().len(), 5);
    let moving = num(r, "/examples/moving");
    assert!(moving > 0.0);
    // Every moving example is tested exactly once across the folds.
    let tested: f64 = r["per_fold"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| num(f, "/test/n_ex"))
        .sum();
    assert_eq!(tested, moving);
    let d = &r["test_detection"];
    assert_eq!(
        num(d, "/tp") + num(d, "/fn"),
        moving,
        "detection counts every test pattern"
    );
    for k in ["simulate", "examples", "learn", "total"] {
        assert!(num(r, &format!("/timing_s/{k}")) >= 0.0);
    }
    for k in 0..5 {
        let kb = run.out.join(format!("kb-fold-{k}.json"));
        assert!(kb.is_file(), "missing {}", kb.display());
        assert!(run.out.join(format!("rules-fold-{k}.png")).is_file());
    }
    for f in ["report.md", "pr.png", "kb-all.json"] {
        assert!(run.out.join(f).is_file(), "missing {f}");
    }
    let md = std::fs::read_to_string(run.out.join("report.md")).unwrap();
    assert!(
        md.contains("IF gap is"),
        "report.md lists the rules as sentences"
    );
    // Table I beside the paper's row on stdout.
    assert!(run.stdout.contains("96.10 ± 1.74"), "{}", run.stdout);
    assert!(run.stdout.contains("precision"));
}

/// A wall-clock figure as the terminal prints it (`bench/src/table.rs`).
fn printed_seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{s:.3} s")
    } else if s < 10.0 {
        format!("{s:.2} s")
    } else {
        format!("{s:.1} s")
    }
}

#[test]
fn quick_report_has_the_protocols_and_one_total() {
    let run = quick_run();
    let r = &run.report;
    assert_eq!(r["method"], "qftr");
    assert_eq!(r["candidates"], "minima");
    for p in ["shuffled", "blocked", "fresh_scenes"] {
        for k in ["percent_correct", "f1"] {
            let m = num(r, &format!("/protocols/{p}/{k}/mean"));
            let sd = num(r, &format!("/protocols/{p}/{k}/sd"));
            assert!(m > 0.0 && sd >= 0.0, "{p} {k}: {m} {sd}");
        }
        assert_eq!(num(r, &format!("/protocols/{p}/runs")), 5.0, "{p}");
    }
    // Shuffled is Table I: the same mean over the same folds.
    assert_eq!(
        num(r, "/protocols/shuffled/percent_correct/mean"),
        num(r, "/test/percent_correct/mean")
    );
    // Blocked tests every pattern once; fresh scenes are seeds s+1000 ... s+1004.
    let blocked = &r["protocols"]["blocked"]["detection"];
    let patterns = num(r, "/examples/moving") + num(r, "/examples/static");
    assert_eq!(
        num(blocked, "/tp") + num(blocked, "/fp") + num(blocked, "/fn") + num(blocked, "/tn"),
        patterns
    );
    assert_eq!(num(r, "/protocols/blocked/gap_scans"), 10.0);
    let seeds: Vec<u64> = r["protocols"]["fresh_scenes"]["seeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(seeds, vec![1007, 1008, 1009, 1010, 1011]);
    assert_eq!(r["test_fresh_seed"]["seed"], 1007);
    assert!(
        run.stdout.contains("fresh scenes (seeds 1007-1011)"),
        "{}",
        run.stdout
    );
    // One total: report.json's is the one printed.
    let total = printed_seconds(num(r, "/timing_s/total"));
    assert!(
        run.stdout.contains(&format!("total {total}")),
        "report.json's total {total} is not the printed one: {}",
        run.stdout
    );
    let md = std::fs::read_to_string(run.out.join("report.md")).unwrap();
    assert!(md.contains("## Protocols"), "{md}");
}

/// Every method trains, records itself in its model file, and evaluates through it.
#[test]
fn baselines_train_record_their_method_and_evaluate() {
    for method in ["pnew-threshold", "qftr-no-temporal"] {
        let (dir, o) = qftr(&[
            "train",
            "--scenario",
            "quick",
            "--method",
            method,
            "--out",
            "m.json",
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let model: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("m.json")).unwrap())
                .unwrap();
        assert_eq!(model["method"], method);
        let o = qftr_in(
            dir.path(),
            &[
                "eval",
                "--kb",
                "m.json",
                "--scenario",
                "quick",
                "--json",
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["method"], method);
        // Better than calling everything static (a real classifier, not a stub).
        assert!(num(&r, "/test_detection/f1") > 0.8, "{method}: {r}");
    }
    let (_dir, o) = qftr(&[
        "train",
        "--scenario",
        "quick",
        "--method",
        "nope",
        "--out",
        "m.json",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn gate_passes_and_fails_with_a_sentence() {
    let run = quick_run();
    let report = run.out.join("report.json");
    let report = report.to_str().unwrap();
    let pc = num(&run.report, "/test/percent_correct/mean");
    let o = qftr_in(
        Path::new("."),
        &["gate", "--report", report, "--min-accuracy", "50"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let bar = format!("{:.2}", pc + 0.5);
    let o = qftr_in(
        Path::new("."),
        &["gate", "--report", report, "--min-accuracy", &bar],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("0.50 points below the bar"), "{s}");
}

#[test]
fn gate_on_a_report_alone() {
    let dir = tempfile::tempdir().unwrap();
    let r = dir.path().join("report.json");
    std::fs::write(
        &r,
        r#"{"test": {"percent_correct": {"mean": 96.5, "sd": 1.0}}}"#,
    )
    .unwrap();
    let o = qftr_in(
        dir.path(),
        &["gate", "--report", "report.json", "--min-accuracy", "99.9"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("96.50") && s.contains("3.40 points below the bar 99.90"),
        "{s}"
    );
    let o = qftr_in(
        dir.path(),
        &["gate", "--report", "report.json", "--min-accuracy", "50"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

fn assert_input_error(args: &[&str], dir: &Path, names: &str) {
    let o = qftr_in(dir, args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(names),
        "{args:?}: stderr should name {names}: {err}"
    );
}

#[test]
fn bad_input_exits_2_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bad.json"), "{ not json").unwrap();
    std::fs::write(d.join("nofield.json"), r#"{"test": {}}"#).unwrap();
    std::fs::write(d.join("kb.json"), r#"{"rules": 3}"#).unwrap();
    assert_input_error(
        &["gate", "--report", "missing.json", "--min-accuracy", "50"],
        d,
        "missing.json",
    );
    assert_input_error(
        &["gate", "--report", "bad.json", "--min-accuracy", "50"],
        d,
        "bad.json",
    );
    assert_input_error(
        &["gate", "--report", "nofield.json", "--min-accuracy", "50"],
        d,
        "percent_correct",
    );
    assert_input_error(
        &["eval", "--kb", "missing-kb.json", "--scenario", "quick"],
        d,
        "missing-kb.json",
    );
    assert_input_error(
        &["eval", "--kb", "kb.json", "--scenario", "quick"],
        d,
        "kb.json",
    );
    assert_input_error(
        &["detect", "--kb", "kb.json", "--log", "none.clf"],
        d,
        "kb.json",
    );
    assert_input_error(
        &["paper", "--scenario", "no-such-scenario", "--quiet"],
        d,
        "no-such-scenario",
    );
    assert_input_error(
        &["paper", "--quick", "--folds", "1", "--quiet"],
        d,
        "--folds",
    );
    assert_input_error(
        &["train", "--scenario", "nope.toml", "--out", "kb.json"],
        d,
        "nope.toml",
    );
    // A scenario with no moving object has nothing to learn from.
    assert_input_error(
        &[
            "train",
            "--scenario",
            "empty-hall",
            "--out",
            "kb.json",
            "--quiet",
        ],
        d,
        "empty-hall",
    );
    assert_input_error(
        &[
            "eval",
            "--kb",
            "kb.json",
            "--log",
            "a.clf",
            "--truth",
            "missing-truth.csv",
        ],
        d,
        "kb.json",
    );
    // Bad usage is clap's exit 2 too.
    let o = qftr_in(d, &["gate", "--min-accuracy", "50"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn eval_and_detect_use_a_learned_knowledge_base() {
    let run = quick_run();
    let kb = run.out.join("kb-all.json");
    let kb = kb.to_str().unwrap();
    let o = qftr_in(
        &run.out,
        &[
            "eval",
            "--kb",
            kb,
            "--scenario",
            "quick",
            "--seed",
            SEED,
            "--json",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["folds"], 1);
    assert_eq!(num(&r, "/test/percent_correct/sd"), 0.0);
    // The knowledge base learned on all of seed 7 evaluated on seed 7 is its training fit.
    let fresh_train = num(&run.report, "/test_fresh_seed/train/percent_correct");
    assert!((num(&r, "/test/percent_correct/mean") - fresh_train).abs() < 1e-9);

    // A log naming an absurd laser index is bad input, not an allocation.
    std::fs::write(
        run.out.join("bad.clf"),
        "ROBOTLASER70 0 -1.5708 3.14159 1.5708 8.0 0.01 0 3 1.0 1.0 1.0 0 0 0 0 0 0 0 0 0 0 0 0 0 1.0 host 1.0\n",
    )
    .unwrap();
    assert_input_error(
        &["detect", "--kb", kb, "--log", "bad.clf"],
        &run.out,
        "bad.clf",
    );

    let log = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    if !log.is_file() {
        return;
    }
    let o = qftr_in(
        &run.out,
        &[
            "detect",
            "--kb",
            kb,
            "--log",
            log.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() > 100);
    // Person level against the annotations (DROW convention).
    let truth = shared_dir().join("data/real/leigh-moving-1/truth.csv");
    let o = qftr_in(
        &run.out,
        &[
            "eval",
            "--kb",
            kb,
            "--log",
            log.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let p: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(num(&p, "/person_level/scans") as usize, lines.len());
    let ann = &p["person_level"]["annotated"];
    // 153 annotations, some outside the scored window.
    let people = num(ann, "/tp") + num(ann, "/fn");
    assert!(people > 50.0 && people <= 153.0, "{people}");
    assert!(num(&p, "/person_level/all/fp") >= num(ann, "/fp"));
    for (i, l) in lines.iter().enumerate() {
        assert_eq!(
            l["scan"], i,
            "scan counts laser messages from 0 in log order"
        );
        for d in l["detections"].as_array().unwrap() {
            assert!(num(d, "/dof") >= 0.5);
            assert_eq!(d["laser_xy"].as_array().unwrap().len(), 2);
            // A knowledge base of moving objects detects moving objects only.
            assert_eq!(d["moving"], true);
        }
    }
}

#[test]
fn learning_does_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let mut kbs = Vec::new();
    for threads in ["1", "2"] {
        let out = format!("out-{threads}");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_qftr"))
            .args([
                "paper",
                "--quick",
                "--seed",
                "3",
                "--no-fresh-seed",
                "--quiet",
                "--out",
                &out,
            ])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let kb: Vec<String> = (0..5)
            .map(|k| {
                std::fs::read_to_string(dir.path().join(&out).join(format!("kb-fold-{k}.json")))
                    .unwrap()
            })
            .collect();
        kbs.push(kb);
    }
    assert_eq!(
        kbs[0], kbs[1],
        "same seed, different thread counts, different rules"
    );
}

/// `--candidates segments` finds at least the minima's moving examples (every local minimum of
/// plausible width is also a segment) and the model file records it.
#[test]
fn segments_are_recorded_and_find_at_least_the_minima() {
    let moving = |candidates: &str| {
        let (dir, o) = qftr(&[
            "train",
            "--scenario",
            "quick",
            "--candidates",
            candidates,
            "--out",
            "m.json",
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let model: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join("m.json")).unwrap())
                .unwrap();
        let recorded = model["perception"]["candidates"]
            .as_str()
            .map(str::to_owned);
        let out = text(&o);
        // "... on N moving / M static patterns ..."
        let n: usize = out
            .split(" moving / ")
            .next()
            .and_then(|s| s.rsplit(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no moving count in {out}"));
        (n, recorded)
    };
    let (minima, rec_minima) = moving("minima");
    let (segments, rec_segments) = moving("segments");
    assert_eq!(rec_minima, None, "the default is left out of the file");
    assert_eq!(rec_segments.as_deref(), Some("segments"));
    assert!(segments >= minima, "segments {segments} < minima {minima}");
}

/// The random forests train on `quick`, record their method and forest in the model file,
/// give the same model bytes whatever the thread count, and evaluate on a fresh scene (seed 2)
/// better than calling everything static.
#[test]
fn random_forests_train_record_themselves_and_evaluate_on_a_fresh_scene() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for method in ["geometric-rf", "geometric-rf-pnew"] {
        let mut models = Vec::new();
        for threads in ["1", "2"] {
            let out = format!("{method}-{threads}.json");
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_qftr"))
                .args([
                    "train",
                    "--scenario",
                    "quick",
                    "--method",
                    method,
                    "--out",
                    &out,
                    "--quiet",
                ])
                .env("RAYON_NUM_THREADS", threads)
                .current_dir(d)
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(0), "{}", text(&o));
            models.push(std::fs::read_to_string(d.join(&out)).unwrap());
        }
        assert_eq!(
            models[0], models[1],
            "{method}: the thread count changed the model"
        );
        let model: serde_json::Value = serde_json::from_str(&models[0]).unwrap();
        assert_eq!(model["method"], method);
        assert_eq!(model["forest"]["pnew"], method == "geometric-rf-pnew");
        assert!(model["forest"]["trees"].as_array().unwrap().len() >= 10);
        let o = qftr_in(
            d,
            &[
                "eval",
                "--kb",
                &format!("{method}-1.json"),
                "--scenario",
                "quick",
                "--seed",
                "2",
                "--json",
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["method"], method);
        // Better than the majority class by 5 points (calling everything moving gives an F1
        // near 0.9 on `quick`, so F1 alone would not tell).
        let c = |k: &str| num(&r, &format!("/test_detection/{k}"));
        let (pos, neg) = (c("tp") + c("fn"), c("fp") + c("tn"));
        let correct = (c("tp") + c("tn")) / (pos + neg);
        let majority = pos.max(neg) / (pos + neg);
        assert!(
            correct > majority + 0.05,
            "{method}: {correct} vs {majority}: {r}"
        );
        assert!(c("f1") > 0.9, "{method}: {r}");
    }
}
