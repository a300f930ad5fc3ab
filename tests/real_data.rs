//! End-to-end test of the detector on the real recording (sim-to-real): train in simulation
//! on the built-in `wheelchair` scenario (the recording's laser geometry, rate and speed, the
//! physical laser model calibrated with `qftr realism` on raw scans, and its perception
//! settings), then score the real log leigh-moving-1 at person level (DROW
//! convention, see the data set's README).

use crate::util::{qftr_in, shared_dir};

/// Person-level precision, recall and F1 of one set of scans.
#[derive(serde::Deserialize)]
struct Figures {
    tp: usize,
    fp: usize,
    #[serde(rename = "fn")]
    fn_: usize,
    precision: f64,
    recall: f64,
    f1: f64,
}

#[derive(serde::Deserialize)]
struct PersonLevel {
    scans: usize,
    annotated_scans: usize,
    all: Figures,
    annotated: Figures,
}

#[derive(serde::Deserialize)]
struct PersonReport {
    person_level: PersonLevel,
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Trains on the built-in `wheelchair` with seed 1 (160 simulated seconds, the paper's GA)
/// and scores `leigh-moving-1` with the perception settings the knowledge base records (the
/// scenario's: no `--perception` needed). Measured (seed 1): all scans precision 0.449,
/// recall 0.361, F1 0.400 (tp 48, fp 59, fn 85); annotated scans precision 0.649, F1 0.464.
/// (The clean-laser `wheelchair.toml` of before issue 10 gave 0.295 / 0.571 / 0.389 and
/// 0.580 / 0.576.) The knowledge base of `paper-hall` with the default perception scored F1
/// 0.167 / 0.419.
/// The thresholds sit a few points below the measured figures. Asking for other settings
/// (`--perception paper-hall`) warns that the rules were learned on other patterns.
#[test]
fn trained_in_simulation_the_detector_finds_people_in_the_real_log() {
    let real = shared_dir().join("data/real/leigh-moving-1");
    let (log, truth) = (real.join("scans.clf"), real.join("truth.csv"));
    assert!(
        log.is_file() && truth.is_file(),
        "the real recording is missing from {}",
        real.display()
    );
    let tmp = tempfile::tempdir().expect("tmp");
    crate::util::wheelchair_kb(tmp.path());
    let o = qftr_in(
        tmp.path(),
        &[
            "eval",
            "--kb",
            "kb.json",
            "--log",
            log.to_str().expect("utf-8 path"),
            "--truth",
            truth.to_str().expect("utf-8 path"),
            "--json",
        ],
    );
    assert!(o.status.success(), "eval: {}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let kb = std::fs::read_to_string(tmp.path().join("kb.json")).expect("kb.json");
    assert!(
        kb.contains("\"perception\"") && kb.contains("\"unseen_not_free\": true"),
        "{kb}"
    );
    let r: PersonReport = serde_json::from_slice(&o.stdout).expect("eval --json");
    let p = &r.person_level;
    let (a, n) = (&p.all, &p.annotated);
    let msg = format!(
        "all: tp {} fp {} fn {} P {:.3} R {:.3} F1 {:.3}; annotated: tp {} fp {} fn {} P {:.3} R {:.3} F1 {:.3}",
        a.tp,
        a.fp,
        a.fn_,
        a.precision,
        a.recall,
        a.f1,
        n.tp,
        n.fp,
        n.fn_,
        n.precision,
        n.recall,
        n.f1
    );
    assert_eq!((p.scans, p.annotated_scans), (873, 109), "{msg}");
    // The same people are matched on both sets; the annotated scans only drop false positives.
    assert_eq!((a.tp, a.fn_), (n.tp, n.fn_), "{msg}");
    assert!(a.tp + a.fn_ > 100, "{msg}");
    assert!(
        a.f1 >= 0.37,
        "F1 over all scans fell below 0.37 (measured 0.400): {msg}"
    );
    assert!(
        n.f1 >= 0.43,
        "F1 over annotated scans fell below 0.43 (measured 0.464): {msg}"
    );
    assert!(
        a.recall >= 0.33,
        "recall fell below 0.33 (measured 0.361): {msg}"
    );
    assert!(
        a.precision >= 0.42,
        "precision over all scans fell below 0.42 (measured 0.449): {msg}"
    );
    // Other perception settings than the knowledge base's: a warning naming what differs.
    let o = qftr_in(
        tmp.path(),
        &[
            "detect",
            "--kb",
            "kb.json",
            "--log",
            log.to_str().expect("utf-8 path"),
            "--perception",
            "paper-hall",
        ],
    );
    assert!(o.status.success(), "detect: {}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: the perception settings of `paper-hall` differ")
            && err.contains("cell_size_m 0.05 vs 0.1"),
        "{err}"
    );
}

/// A truth file with annotations past the end of the log (here: the log cut after its first
/// 300 laser scans) is scored on the scans there are, with a warning counting the others.
#[test]
fn annotations_past_the_end_of_the_log_are_counted_in_a_warning() {
    let real = shared_dir().join("data/real/leigh-moving-1");
    let text = std::fs::read_to_string(real.join("scans.clf")).expect("scans.clf");
    let mut lasers = 0;
    let cut: String = text
        .lines()
        .take_while(|l| {
            lasers += l.starts_with("ROBOTLASER1 ") as usize;
            lasers <= 300
        })
        .map(|l| format!("{l}\n"))
        .collect();
    let tmp = tempfile::tempdir().expect("tmp");
    std::fs::write(tmp.path().join("cut.clf"), cut).expect("write");
    let truth = real.join("truth.csv");
    let past = std::fs::read_to_string(&truth)
        .expect("truth.csv")
        .lines()
        .skip(1)
        .filter(|l| l.split(',').next().and_then(|s| s.parse::<usize>().ok()) >= Some(300))
        .count();
    assert!(past > 0);
    // A knowledge base with no rule: nothing is detected, the scoring still runs.
    std::fs::write(tmp.path().join("kb.json"), r#"{"rules": []}"#).expect("write");
    let o = qftr_in(
        tmp.path(),
        &[
            "eval",
            "--kb",
            "kb.json",
            "--log",
            "cut.clf",
            "--truth",
            truth.to_str().expect("utf-8 path"),
        ],
    );
    assert!(o.status.success(), "eval: {}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(&format!("warning: {past} annotations of"))
            && err.contains("(300 laser scans); they are not scored"),
        "{err}"
    );
}
