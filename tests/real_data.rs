//! End-to-end test of the detector on the real recording (sim-to-real): train in simulation
//! on the shipped wheelchair scenario (the recording's laser geometry, rate and speed, and its
//! perception settings), then score the real log leigh-moving-1 at person level (DROW
//! convention, see the data set's README).

use crate::util::{qftr_in, shared_dir};
use std::path::Path;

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

/// Trains on `scenarios/files/wheelchair.toml` with seed 1 (50 simulated seconds, the paper's
/// GA) and scores `leigh-moving-1` with the scenario's perception settings. Measured (seed 1):
/// all scans precision 0.300, recall 0.579, F1 0.395 (tp 77, fp 180, fn 56); annotated scans
/// precision 0.583, F1 0.581. The knowledge base of `paper-hall` with the default perception
/// scored F1 0.167 / 0.419. The thresholds sit a few points below the measured figures.
#[test]
fn trained_in_simulation_the_detector_finds_people_in_the_real_log() {
    let real = shared_dir().join("data/real/leigh-moving-1");
    let (log, truth) = (real.join("scans.clf"), real.join("truth.csv"));
    assert!(
        log.is_file() && truth.is_file(),
        "the real recording is missing from {}",
        real.display()
    );
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/files/wheelchair.toml");
    let scenario = scenario.to_str().expect("utf-8 path");
    let tmp = tempfile::tempdir().expect("tmp");
    let o = qftr_in(
        tmp.path(),
        &[
            "train",
            "--scenario",
            scenario,
            "--seed",
            "1",
            "--out",
            "kb.json",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "train: {}", stderr(&o));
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
            "--perception",
            scenario,
            "--json",
        ],
    );
    assert!(o.status.success(), "eval: {}", stderr(&o));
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
        a.f1 >= 0.35,
        "F1 over all scans fell below 0.35 (measured 0.395): {msg}"
    );
    assert!(
        n.f1 >= 0.53,
        "F1 over annotated scans fell below 0.53 (measured 0.581): {msg}"
    );
    assert!(
        a.recall >= 0.5,
        "recall fell below 0.5 (measured 0.579): {msg}"
    );
}
