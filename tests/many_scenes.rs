//! Training on many scenes (issue 11): `paper` and `train` with several `--scenario` and
//! `--seeds` learn on the union of the scenes' patterns, in scenario order then seed order,
//! and `report.json` lists the scenes.

use crate::util::{qftr_in, text};

/// A second small scenario beside `quick`: the same front end, another hall.
const OTHER: &str =
    "extends = \"quick\"\nname = \"quick-wide\"\n[hall]\nwidth_m = 8\nclutter_per_100m2 = 6\n";

fn moving_static(stdout: &str) -> (usize, usize) {
    // "... on N moving / M static patterns of ..."
    let after = stdout.split(" on ").nth(1).expect("counts in train's line");
    let mut words = after.split_whitespace();
    let m = words.next().unwrap().parse().unwrap();
    let s = words.nth(2).unwrap().parse().unwrap();
    (m, s)
}

#[test]
fn paper_and_train_learn_on_the_union_of_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("quick-wide.toml"), OTHER).unwrap();
    let o = qftr_in(
        d,
        &[
            "paper",
            "--quick",
            "--scenario",
            "quick",
            "--scenario",
            "quick-wide.toml",
            "--seeds",
            "1..=2",
            "--folds",
            "2",
            "--no-blocked",
            "--fresh-scenes",
            "1",
            "--max-iterations",
            "3",
            "--out",
            "out",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/report.json")).unwrap()).unwrap();
    assert_eq!(r["scenario"], "quick+quick-wide");
    let scenes = r["scenes"].as_array().expect("scenes listed");
    let order: Vec<(String, u64)> = scenes
        .iter()
        .map(|s| {
            (
                s["scenario"].as_str().unwrap().to_owned(),
                s["seed"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        order,
        [
            ("quick", 1),
            ("quick", 2),
            ("quick-wide", 1),
            ("quick-wide", 2)
        ]
        .map(|(a, b)| (a.to_owned(), b))
    );
    let sum = |k: &str| {
        scenes
            .iter()
            .map(|s| s["examples"][k].as_u64().unwrap())
            .sum::<u64>()
    };
    assert_eq!(r["examples"]["moving"].as_u64(), Some(sum("moving")));
    assert_eq!(r["examples"]["static"].as_u64(), Some(sum("static")));
    // Scenes never share a scan index.
    let offsets: Vec<u64> = scenes
        .iter()
        .map(|s| s["scan_offset"].as_u64().unwrap())
        .collect();
    assert!(offsets.windows(2).all(|w| w[1] > w[0]), "{offsets:?}");
    // The fresh scenes test both scenarios.
    let per = r["protocols"]["fresh_scenes_per_scenario"]
        .as_array()
        .expect("fresh scenes per scenario");
    assert_eq!(per.len(), 2);
    assert_eq!(per[1]["scenario"], "quick-wide");
    assert_eq!(r["protocols"]["fresh_scenes"]["runs"].as_u64(), Some(2));

    // Each scene gives what it gives alone: `train` on one scene counts the same patterns.
    let alone = qftr_in(
        d,
        &[
            "train",
            "--scenario",
            "quick-wide.toml",
            "--seed",
            "2",
            "--max-iterations",
            "2",
            "--out",
            "kb1.json",
            "--quiet",
        ],
    );
    assert_eq!(alone.status.code(), Some(0), "{}", text(&alone));
    let (m, s) = moving_static(&String::from_utf8_lossy(&alone.stdout));
    assert_eq!(scenes[3]["examples"]["moving"].as_u64(), Some(m as u64));
    assert_eq!(scenes[3]["examples"]["static"].as_u64(), Some(s as u64));

    // `train` with a comma list learns on the same union as `paper` with a range.
    let many = qftr_in(
        d,
        &[
            "train",
            "--scenario",
            "quick",
            "--scenario",
            "quick-wide.toml",
            "--seeds",
            "1,2",
            "--max-iterations",
            "2",
            "--out",
            "kb.json",
            "--quiet",
        ],
    );
    assert_eq!(many.status.code(), Some(0), "{}", text(&many));
    let out = String::from_utf8_lossy(&many.stdout);
    assert_eq!(
        moving_static(&out),
        (sum("moving") as usize, sum("static") as usize)
    );
    assert!(
        out.contains("4 scenes (quick seeds 1-2, quick-wide seeds 1-2; GA seed 1)"),
        "{out}"
    );

    // The scenes are built in parallel: one thread or two, the same model.
    let mut models = Vec::new();
    for threads in ["1", "2"] {
        let out = format!("kb-{threads}.json");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_qftr"))
            .args([
                "train",
                "--scenario",
                "quick",
                "--scenario",
                "quick-wide.toml",
                "--seeds",
                "1,2",
                "--max-iterations",
                "2",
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
    assert_eq!(models[0], models[1], "the thread count changed the model");
    assert_eq!(
        models[0],
        std::fs::read_to_string(d.join("kb.json")).unwrap()
    );

    // Bad seed lists and repeated scenarios are input errors.
    for args in [
        &[
            "train",
            "--scenario",
            "quick",
            "--seeds",
            "3..=1",
            "--out",
            "k.json",
        ][..],
        &[
            "train",
            "--scenario",
            "quick",
            "--seeds",
            "1,1",
            "--out",
            "k.json",
        ][..],
        &[
            "train",
            "--scenario",
            "quick",
            "--scenario",
            "quick",
            "--out",
            "k.json",
        ][..],
    ] {
        let o = qftr_in(d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    }
}
