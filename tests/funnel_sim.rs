//! The funnel on a simulation (`qftr eval --scenario S --funnel`, and on a `qftr simulate`
//! folder with `--data`): the stages hold together as on a log, every loss has exactly one
//! cause, the last stage is the person-level scoring's true positives, and a folder gives the
//! funnel of the scenario and seed its manifest records.

use crate::util::{qftr_in, quick_kb, text};
use serde_json::Value;

const CAUSES: [&str; 6] = [
    "out_of_view",
    "occluded",
    "too_far",
    "no_echo",
    "merged",
    "detector",
];

fn count(v: &Value, key: &str) -> usize {
    v[key].as_u64().unwrap_or_else(|| panic!("{key} in {v}")) as usize
}

fn eval_json(dir: &std::path::Path, input: &[&str]) -> Value {
    let mut args = vec!["eval", "--kb", "kb.json", "--funnel", "--json", "--quiet"];
    args.extend_from_slice(input);
    let o = qftr_in(dir, &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    serde_json::from_slice(&o.stdout).expect("report.json with a funnel")
}

#[test]
fn the_simulated_funnel_gives_each_loss_one_cause() {
    let tmp = quick_kb();
    let r = eval_json(tmp.path(), &["--scenario", "quick", "--seed", "7"]);
    let f = &r["funnel"];
    assert_eq!(f["unit"], "person");
    let stages = f["stages"].as_array().expect("stages");
    assert_eq!(stages.len(), 6);
    let annotations = count(f, "annotations");
    assert!(annotations > 20, "{f}");
    // The whole circle is the window: every scored person is in it.
    assert_eq!(count(&stages[0], "reached"), annotations, "{f}");
    assert!(stages[0].get("lost_because").is_none(), "{f}");
    let mut before = annotations;
    for s in stages {
        let (reached, lost) = (count(s, "reached"), count(s, "lost"));
        assert!(reached <= before, "{f}");
        assert_eq!(lost, before - reached, "{f}");
        before = reached;
        if s["name"] == "in_window" {
            continue;
        }
        let because = &s["lost_because"];
        let sum: usize = CAUSES.iter().map(|c| count(because, c)).sum();
        assert_eq!(sum, lost, "{}: {because}", s["name"]);
    }
    // Losses before a candidate are the laser's; none of them is the detector's.
    assert_eq!(count(&stages[1]["lost_because"], "detector"), 0, "{f}");
    assert!(count(&stages[1], "lost") > 0, "{f}");
    // `matched` is the person-level scoring's true positives.
    assert_eq!(
        count(&stages[5], "reached"),
        count(&r["person"]["all"], "tp")
    );

    // A folder of the same scenario and seed gives the same funnel.
    let o = qftr_in(
        tmp.path(),
        &[
            "simulate",
            "--scenario",
            "quick",
            "--seed",
            "7",
            "--out",
            "d",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let from_dir = eval_json(tmp.path(), &["--data", "d"]);
    assert_eq!(from_dir["funnel"], *f);

    // The terminal: the table with the causes.
    let o = qftr_in(
        tmp.path(),
        &[
            "eval",
            "--kb",
            "kb.json",
            "--scenario",
            "quick",
            "--seed",
            "7",
            "--funnel",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("lost because:"), "{out}");
    for c in CAUSES {
        assert!(out.contains(c), "{c}: {out}");
    }
}
