//! `--target moving|people`: a model file records its target (and leaves the paper's out, so
//! older files read the same), `people` labels the legs of people standing as positives, learns
//! rules that also read the width and scores the people standing, and a data folder labelled
//! for one target is not scored for the other.

use crate::util::{qftr_in, text};
use serde_json::Value;

/// `quick` with people standing among the walkers.
const STANDING: &str = "extends = \"quick\"\nname = \"quick-standing\"\n[crowd]\nstanding = 3\n";

fn eval_json(dir: &std::path::Path, args: &[&str]) -> Value {
    let o = qftr_in(dir, args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    serde_json::from_slice(&o.stdout).expect("report.json")
}

fn count(v: &Value, pointer: &str) -> u64 {
    v.pointer(pointer)
        .and_then(Value::as_u64)
        .unwrap_or_else(|| panic!("{pointer} in {v}"))
}

#[test]
fn the_people_target_labels_and_scores_people_standing() {
    let tmp = tempfile::tempdir().expect("tmp");
    let d = tmp.path();
    std::fs::write(d.join("s.toml"), STANDING).expect("scenario");
    for (target, out) in [("people", "people.json"), ("moving", "moving.json")] {
        let o = qftr_in(
            d,
            &[
                "train",
                "--scenario",
                "s.toml",
                "--target",
                target,
                "--out",
                out,
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let said = String::from_utf8_lossy(&o.stdout).contains("target people");
        assert_eq!(said, target == "people", "{}", text(&o));
    }
    let people: Value =
        serde_json::from_slice(&std::fs::read(d.join("people.json")).expect("kb")).expect("json");
    assert_eq!(people["target"], "people");
    // Its rules also read the width; the paper's do not.
    let rules = people["rules"].as_array().expect("rules");
    assert!(!rules.is_empty(), "{people}");
    assert!(
        rules.iter().all(|r| r.get("leg_width").is_some()),
        "{people}"
    );
    let moving: Value =
        serde_json::from_slice(&std::fs::read(d.join("moving.json")).expect("kb")).expect("json");
    assert!(moving.get("target").is_none(), "{moving}");
    let rules = moving["rules"].as_array().expect("rules");
    assert!(
        rules.iter().all(|r| r.get("leg_width").is_none()),
        "{moving}"
    );

    // The same patterns, labelled for each target: the people standing add positives, and
    // person level counts them (the knowledge base's target is the default).
    let run = |kb: &str, extra: &[&str]| {
        let mut a = vec![
            "eval",
            "--kb",
            kb,
            "--scenario",
            "s.toml",
            "--json",
            "--quiet",
        ];
        a.extend_from_slice(extra);
        eval_json(d, &a)
    };
    let p = run("people.json", &[]);
    let m = run("people.json", &["--target", "moving"]);
    let total = |v: &Value| count(v, "/examples/moving") + count(v, "/examples/static");
    assert_eq!(total(&p), total(&m));
    assert!(
        count(&p, "/examples/moving") > count(&m, "/examples/moving"),
        "{p}\n{m}"
    );
    let people_scored = |v: &Value| count(v, "/person/all/tp") + count(v, "/person/all/fn");
    assert!(people_scored(&p) > people_scored(&m));
    // Under `people` the visible people are also split into walking and standing.
    let split = &p["person"]["visible_split"];
    assert!(count(split, "/standing") > 0, "{split}");
    assert!(count(split, "/moving") > 0, "{split}");
    let recall = split["standing_recall"].as_f64().expect("standing_recall");
    assert!((0.0..=1.0).contains(&recall), "{split}");
    assert!(m["person"].get("visible_split").is_none(), "{m}");
    assert_eq!(run("moving.json", &[])["examples"], m["examples"]);

    // A folder labelled for `moving` is not scored for `people`: exit 2, naming the target.
    let o = qftr_in(
        d,
        &[
            "simulate",
            "--scenario",
            "s.toml",
            "--out",
            "dir",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = qftr_in(
        d,
        &["eval", "--kb", "people.json", "--data", "dir", "--quiet"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("labelled for `moving`"), "{}", text(&o));
    let o = qftr_in(
        d,
        &[
            "eval",
            "--kb",
            "people.json",
            "--data",
            "dir",
            "--target",
            "moving",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}
