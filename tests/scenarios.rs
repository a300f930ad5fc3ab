//! End-to-end tests of scenarios, `qftr simulate` and the file formats (issue 5).

use crate::util::{qftr, qftr_in, shared_dir};
use qftr_scenarios::recordings::carmen::{ReadOptions, read_log, read_log_with};
use qftr_scenarios::{Manifest, builtin, dataset_from_dir, effective_laser};
use std::path::Path;
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Every file of a folder (recursively) but `manifest.json`, sorted, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n != "manifest.json") {
                let name = p.strip_prefix(dir).expect("prefix").display().to_string();
                out.push((name, std::fs::read(&p).expect("read")));
            }
        }
    }
    out.sort();
    out
}

fn manifest(dir: &Path) -> Manifest {
    let text = std::fs::read_to_string(dir.join("manifest.json")).expect("manifest.json");
    serde_json::from_str(&text).expect("manifest parses")
}

/// The paper-hall dataset folder: deterministic bytes, MCAP read back, CARMEN round trip against
/// the simulator itself, DROW files, and the folder's data set equal to the in-memory one, with
/// the paper's number of moving examples.
#[test]
fn paper_hall_folder_is_deterministic_and_reads_back() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    let all = "carmen,drow,mcap";
    for (out, seed) in [("a", "1"), ("b", "1"), ("c", "2")] {
        let o = qftr_in(
            dir,
            &[
                "simulate",
                "--scenario",
                "paper-hall",
                "--seed",
                seed,
                "--out",
                out,
                "--format",
                all,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("1340 scans"), "{}", stdout(&o));
    }
    let (a, b, c) = (dir.join("a"), dir.join("b"), dir.join("c"));
    let fa = files(&a);
    assert!(fa.iter().any(|(n, _)| n == "scans.clf") && fa.iter().any(|(n, _)| n == "truth.jsonl"));
    assert_eq!(fa, files(&b), "same seed, different bytes");
    let fc = files(&c);
    for name in ["scans.clf", "truth.jsonl", "dataset.mcap"] {
        let get =
            |v: &[(String, Vec<u8>)]| v.iter().find(|(n, _)| n == name).map(|(_, b)| b.clone());
        assert_ne!(
            get(&fa),
            get(&fc),
            "{name}: another seed gave the same bytes"
        );
    }
    let (ma, mb) = (manifest(&a), manifest(&b));
    assert_eq!(
        Manifest {
            wall_s: 0.0,
            setup_s: 0.0,
            ..ma.clone()
        },
        Manifest {
            wall_s: 0.0,
            setup_s: 0.0,
            ..mb
        }
    );
    assert_eq!(
        (ma.scans, ma.frames, ma.seed, ma.simulated_s),
        (1340, 670, 1, 67.0)
    );
    assert_eq!(ma.scenario, builtin("paper-hall").expect("built-in"));
    // No temporary folder is left beside the outputs.
    assert_eq!(std::fs::read_dir(dir).expect("dir").count(), 3);

    // MCAP: every channel with the expected schema and message count.
    let summary = qftr_scenarios::formats::foxglove::summarize(&a.join("dataset.mcap"))
        .expect("mcap reads back");
    let expected: Vec<(String, String, usize)> = [
        ("/laser/front", "foxglove.LaserScan", 670),
        ("/laser/rear", "foxglove.LaserScan", 670),
        ("/tf", "foxglove.FrameTransforms", 670),
        ("/robot/true_pose", "foxglove.PoseInFrame", 670),
        ("/robot/odom_pose", "foxglove.PoseInFrame", 670),
        ("/people", "foxglove.SceneUpdate", 670),
        ("/scene", "foxglove.SceneUpdate", 1),
    ]
    .iter()
    .map(|&(t, s, n)| (t.to_string(), s.to_string(), n))
    .collect();
    assert_eq!(summary, expected);

    // CARMEN round trip: the log holds exactly the simulator's scans and poses.
    let s = &ma.scenario;
    let opts = ReadOptions {
        range_min: s
            .sim
            .rig
            .iter()
            .map(|r| effective_laser(&s.sim, r).min_range_m as f32)
            .collect(),
        ..ReadOptions::default()
    };
    let log = read_log_with(&a.join("scans.clf"), &opts).expect("scans.clf reads back");
    assert_eq!(
        (
            log.lasers.len(),
            log.odom.len(),
            log.truepos.len(),
            log.skipped_total()
        ),
        (1340, 670, 670, 0)
    );
    let mut sim = qftr_sim::Simulation::new(&s.sim, 1).expect("simulation");
    let rig = sim.rig();
    let mut k = 0;
    let mut f = 0;
    while let Some(frame) = sim.next_frame() {
        assert_eq!(log.odom[f].pose, frame.odom);
        assert_eq!(log.truepos[f].true_pose, frame.true_pose);
        assert_eq!(log.truepos[f].odom_pose, frame.odom);
        for scan in &frame.scans {
            let m = &log.lasers[k];
            assert_eq!(&m.scan, scan, "scan {k}");
            assert_eq!(m.robot_pose, frame.odom);
            assert_eq!(m.laser_pose, frame.odom.compose(&rig[scan.laser].pose()));
            k += 1;
        }
        f += 1;
    }
    assert_eq!((k, f), (1340, 670));

    // DROW: one line per scan of each laser in every file.
    for laser in ["front", "rear"] {
        for ext in ["csv", "wp", "wc", "wa", "odom2"] {
            let p = a.join(format!("drow/paper-hall-s1-{laser}.{ext}"));
            let text = std::fs::read_to_string(&p).expect("drow file");
            assert_eq!(text.lines().count(), 670, "{}", p.display());
        }
        let csv = std::fs::read_to_string(a.join(format!("drow/paper-hall-s1-{laser}.csv")))
            .expect("csv");
        assert_eq!(
            csv.lines().next().expect("line").split(',').count(),
            2 + 361
        );
    }

    // The folder's data set is the in-memory one, and paper-hall has the paper's examples.
    let from_dir = dataset_from_dir(&a, &mut |_, _| {}).expect("dataset from dir");
    let in_memory = qftr_scenarios::build_dataset(s, 1, &mut |_, _| {}).expect("in memory");
    assert_eq!(from_dir, in_memory);
    let moving = in_memory.dataset.moving();
    eprintln!(
        "paper-hall seed 1: {moving} moving examples (paper 1232), {} static patterns, {} sampled of {} scans",
        in_memory.dataset.static_count(),
        in_memory.sampled_scans,
        in_memory.scans
    );
    assert!(
        (moving as f64 - 1232.0).abs() <= 0.15 * 1232.0,
        "{moving} moving examples"
    );
    assert!(in_memory.dataset.static_count() > 0);
}

#[test]
fn the_real_log_loads() {
    let path = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    let log = read_log(&path).expect("real log");
    assert_eq!(log.lasers.len(), 873);
    assert!(
        log.lasers
            .iter()
            .all(|m| m.scan.ranges.len() == 768 && m.laser == 0)
    );
    assert_eq!(log.instants().len(), 873);
    assert!(log.lasers.iter().all(|m| m.scan.range_max == 11.0));
}

/// A scenario file in a fresh folder, run through `qftr simulate`: exit code 2, the message
/// names file:line and the key, and no output folder appears.
fn rejected(text: &str, line: usize, key: &str) {
    let tmp = tempfile::tempdir().expect("tmp");
    std::fs::write(tmp.path().join("bad.toml"), text).expect("write");
    let o = qftr_in(
        tmp.path(),
        &["simulate", "--scenario", "bad.toml", "--out", "d"],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{text:?}: {e}");
    assert!(
        e.contains(&format!("bad.toml:{line}:")),
        "{text:?}: no file:line in {e}"
    );
    assert!(e.contains(&format!("`{key}`")), "{text:?}: no key in {e}");
    assert!(!tmp.path().join("d").exists());
    assert_eq!(std::fs::read_dir(tmp.path()).expect("dir").count(), 1);
}

#[test]
fn bad_scenario_files_exit_2_naming_file_line_and_key() {
    rejected(
        "extends = \"quick\"\n[crowd]\npeple = 3\n",
        3,
        "crowd.peple",
    );
    rejected("[hall]\nlength_m = 20\n[hallway]\nx = 1\n", 3, "hallway");
    rejected("[[rig]]\nname = \"front\"\nfov = 180\n", 3, "rig[0].fov");
    rejected("[crowd]\npeople = \"ten\"\n", 2, "crowd.people");
    rejected("[odometry]\n\ndrift = \"yes\"\n", 3, "odometry.drift");
    rejected(
        "[[phase]]\nduration_s = 10.0\n[[phase]]\nduration_s = -5.0\n",
        4,
        "phase[1].duration_s",
    );
    rejected("[laser]\nresolution_deg = 0.0\n", 2, "laser.resolution_deg");
    rejected(
        "[[rig]]\nname = \"a\"\nresolution_deg = 0\n",
        3,
        "rig[0].resolution_deg",
    );
    rejected("[hall]\nwidth_m = nan\n", 2, "hall.width_m");
    rejected("[laser]\nmax_range_m = inf\n", 2, "laser.max_range_m");
    rejected(
        "[hall]\nlength_m = 5.0\nwidth_m = 4.0\nopening_m = 2.0\n[crowd]\npeople = 40\n",
        6,
        "crowd.people",
    );
    rejected("[hall]\nlength_m = 1e12\n", 2, "hall.length_m");
    rejected("[crowd]\npeople = 100000000\n", 2, "crowd.people");
    rejected(
        "[laser]\nresolution_deg = 0.01\n[[rig]]\nname = \"x\"\nfov_deg = 360\n",
        5,
        "rig[0].resolution_deg",
    );
    rejected(
        "[[phase]]\nduration_s = 900000\n[laser]\nrate_hz = 50.0\n",
        4,
        "laser.rate_hz",
    );
    rejected("[dataset]\nsample_every = 0\n", 2, "dataset.sample_every");
    rejected(
        "[perception]\ncell_size_m = 0.0\n",
        2,
        "perception.cell_size_m",
    );
    rejected("\nextends = \"paper-hal\"\n", 2, "extends");
    // A TOML syntax error names the line too.
    let tmp = tempfile::tempdir().expect("tmp");
    std::fs::write(tmp.path().join("bad.toml"), "[hall]\nlength_m = = 3\n").expect("write");
    let o = qftr_in(
        tmp.path(),
        &["simulate", "--scenario", "bad.toml", "--out", "d"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.toml:2:"), "{}", stderr(&o));
    // An unknown name, a missing file and a bad --format are input errors too.
    for args in [
        &["simulate", "--scenario", "no-such-scenario", "--out", "d"][..],
        &["simulate", "--scenario", "missing.toml", "--out", "d"],
        &[
            "simulate",
            "--scenario",
            "quick",
            "--out",
            "d",
            "--format",
            "carmen,png",
        ],
    ] {
        let (_t, o) = qftr(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
}

/// A quick dataset folder with one laser line of `scans.clf` replaced by `bad`.
fn garbled_folder(bad: &dyn Fn(&str) -> String) -> (tempfile::TempDir, usize) {
    let tmp = tempfile::tempdir().expect("tmp");
    let o = qftr_in(
        tmp.path(),
        &["simulate", "--scenario", "quick", "--out", "d", "--quiet"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let path = tmp.path().join("d/scans.clf");
    let text = std::fs::read_to_string(&path).expect("clf");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("ROBOTLASER2"))
        .expect("a rear scan");
    lines[at] = bad(&lines[at]);
    std::fs::write(&path, lines.join("\n") + "\n").expect("write");
    (tmp, at + 1)
}

#[test]
fn truncated_or_garbled_carmen_lines_name_file_and_line() {
    let truncate = |l: &str| l.split_whitespace().take(40).collect::<Vec<_>>().join(" ");
    let garble = |l: &str| {
        let mut t: Vec<&str> = l.split_whitespace().collect();
        t[20] = "1.2.3";
        t.join(" ")
    };
    for (what, f) in [
        ("truncated", &truncate as &dyn Fn(&str) -> String),
        ("garbled", &garble),
    ] {
        let (tmp, line) = garbled_folder(f);
        let clf = tmp.path().join("d/scans.clf");
        let e = read_log(&clf).expect_err(what).to_string();
        assert!(e.contains(&format!("scans.clf:{line}:")), "{what}: {e}");
        // Through the binary: reading the folder is an input error (exit 2).
        let o = qftr_in(
            tmp.path(),
            &["train", "--data", "d", "--out", "kb.json", "--quiet"],
        );
        assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("scans.clf:{line}:")),
            "{what}: {}",
            stderr(&o)
        );
        assert!(!tmp.path().join("kb.json").exists());
    }
}

#[test]
fn scenarios_lists_builtins_documents_keys_and_shows_files_that_load_back() {
    let (_t, o) = qftr(&["scenarios"]);
    assert!(o.status.success());
    let out = stdout(&o);
    for name in qftr_scenarios::BUILTIN_NAMES {
        assert!(out.contains(name), "{name} missing from {out}");
    }
    let (_t, o) = qftr(&["scenarios", "--keys"]);
    assert!(o.status.success());
    let out = stdout(&o);
    for (k, _) in qftr_scenarios::documented_keys() {
        assert!(out.contains(&k.key), "{} undocumented", k.key);
    }
    for key in [
        "hall.length_m",
        "crowd.people",
        "phase[].duration_s",
        "rig[].fov_deg",
        "dataset.sample_every",
        "perception.t_before",
    ] {
        assert!(out.contains(key), "{key}");
    }
    // `--show` prints a scenario file that resolves to the same scenario.
    let tmp = tempfile::tempdir().expect("tmp");
    let o = qftr_in(tmp.path(), &["scenarios", "--show", "corridor"]);
    assert!(o.status.success());
    let path = tmp.path().join("corridor.toml");
    std::fs::write(&path, &o.stdout).expect("write");
    let back = qftr_scenarios::resolve(path.to_str().expect("utf-8")).expect("shown file loads");
    assert_eq!(back, builtin("corridor").expect("built-in"));
    let (_t, o) = qftr(&["scenarios", "--show", "nope"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_scenario_file_extends_a_builtin_and_simulates() {
    let tmp = tempfile::tempdir().expect("tmp");
    std::fs::write(
        tmp.path().join("wheelchair.toml"),
        "extends = \"quick\"\nseed = 9\n[[phase]]\nduration_s = 2.0\nrobot_speed_mps = 0.9\n\
         [[rig]]\nname = \"hokuyo\"\nx_m = 0.85\ny_m = 0.24\nyaw_deg = 42.1\nfov_deg = 270.0\n\
         resolution_deg = 0.3515625\nrate_hz = 7.5\nmax_range_m = 11.0\n",
    )
    .expect("write");
    let o = qftr_in(
        tmp.path(),
        &[
            "simulate",
            "--scenario",
            "wheelchair.toml",
            "--out",
            "w",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let m: Manifest = serde_json::from_slice(&o.stdout).expect("--json prints the manifest");
    assert_eq!(
        (m.seed, m.scenario.name.as_str(), m.rig.len()),
        (9, "wheelchair", 1)
    );
    assert_eq!(m.scans, 15);
    let log = read_log(&tmp.path().join("w/scans.clf")).expect("log");
    assert!(
        log.lasers
            .iter()
            .all(|l| l.scan.ranges.len() == 769 && l.laser == 0)
    );
}
