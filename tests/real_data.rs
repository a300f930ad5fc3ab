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
struct MovingPeople {
    all: Figures,
    moving: usize,
    standing: usize,
}

#[derive(serde::Deserialize)]
struct PersonReport {
    person_level: PersonLevel,
    moving_people: MovingPeople,
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `qftr eval --kb KB --log --truth --json` of leigh-moving-1 in `dir`, which must run
/// without a warning.
fn eval_on_moving(dir: &std::path::Path, kb: &str) -> PersonReport {
    let real = shared_dir().join("data/real/leigh-moving-1");
    let (log, truth) = (real.join("scans.clf"), real.join("truth.csv"));
    let o = qftr_in(
        dir,
        &[
            "eval",
            "--kb",
            kb,
            "--log",
            log.to_str().expect("utf-8 path"),
            "--truth",
            truth.to_str().expect("utf-8 path"),
            "--json",
        ],
    );
    assert!(o.status.success(), "eval: {}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("eval --json")
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The real recording scored with knowledge bases learned on the built-in `wheelchair` only
/// (GA seeds 1-3, means). Measured: precision 0.493, recall 0.236, F1 0.300 over all scans,
/// F1 0.335 over the annotated scans; on the people walking (54 of the 133 annotations in the
/// window; the other 79 are of people standing, whom a moving-object detector leaves alone by
/// definition) precision 0.385, recall 0.364, F1 0.347. The thresholds sit slightly below.
/// (Before scanners' error values were read as `perception.error_values = "auto"`, precision
/// was 0.567, recall 0.215, F1 0.292, walking F1 0.361. The recording's own error values are
/// its blocked sector only and read as before; the simulated `wheelchair` scans hold a few
/// error values between hits, which now read as no return, and the GA learns other rules from
/// them. The precision gate moved from 0.53 to 0.46 on that measurement; the setting was chosen
/// on simulated scenes, not on this recording.)
/// (Measured with the calibration before the scanner's dropouts were recalibrated on raw
/// scans as whole 4 m patches, F1 was 0.378 and walking recall 0.469: the more realistic simulation scores lower here, and the gates
/// were re-based on it rather than the calibration reverted on this recording's score.)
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
    let kbs = crate::util::wheelchair_kbs(tmp.path());
    let kb = std::fs::read_to_string(tmp.path().join("kb.json")).expect("kb.json");
    assert!(
        kb.contains("\"perception\"") && kb.contains("\"unseen_not_free\": true"),
        "{kb}"
    );
    let mut f = [(); 7].map(|_| Vec::new());
    let mut msgs = Vec::new();
    for name in &kbs {
        let r = eval_on_moving(tmp.path(), name);
        let p = &r.person_level;
        let (a, n, w) = (&p.all, &p.annotated, &r.moving_people.all);
        let msg = format!(
            "{name}: all: tp {} fp {} fn {} P {:.3} R {:.3} F1 {:.3}; annotated: tp {} fp {} fn {} F1 {:.3}; walking: tp {} fp {} fn {} P {:.3} R {:.3} F1 {:.3}",
            a.tp,
            a.fp,
            a.fn_,
            a.precision,
            a.recall,
            a.f1,
            n.tp,
            n.fp,
            n.fn_,
            n.f1,
            w.tp,
            w.fp,
            w.fn_,
            w.precision,
            w.recall,
            w.f1
        );
        assert_eq!((p.scans, p.annotated_scans), (873, 109), "{msg}");
        assert_eq!((a.tp, a.fn_), (n.tp, n.fn_), "{msg}");
        assert_eq!(a.tp + a.fn_, 133, "{msg}");
        // The annotations' motion classes are the recording's, whatever the detector.
        assert_eq!(
            (r.moving_people.moving, r.moving_people.standing),
            (54, 79),
            "{msg}"
        );
        assert_eq!(w.tp + w.fn_, 54, "{msg}");
        assert!(w.tp <= a.tp && w.fp == a.fp, "{msg}");
        for (v, x) in f.iter_mut().zip([
            a.precision,
            a.recall,
            a.f1,
            n.f1,
            w.precision,
            w.recall,
            w.f1,
        ]) {
            v.push(x);
        }
        msgs.push(msg);
    }
    let m: Vec<f64> = f.iter().map(|v| mean(v)).collect();
    let msg = msgs.join("\n");
    assert!(
        m[2] >= 0.27,
        "mean F1 over all scans fell below 0.27 (measured 0.300):\n{msg}"
    );
    assert!(
        m[3] >= 0.29,
        "mean F1 over annotated scans fell below 0.29 (measured 0.335):\n{msg}"
    );
    assert!(
        m[1] >= 0.19,
        "mean recall fell below 0.19 (measured 0.236):\n{msg}"
    );
    assert!(
        m[0] >= 0.46,
        "mean precision fell below 0.46 (measured 0.493):\n{msg}"
    );
    assert!(
        m[6] >= 0.33,
        "mean F1 on people walking fell below 0.33 (measured 0.347):\n{msg}"
    );
    assert!(
        m[5] >= 0.31,
        "mean recall of people walking fell below 0.31 (measured 0.364):\n{msg}"
    );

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

#[derive(serde::Deserialize)]
struct LegReport {
    leg_level: Figures,
}

/// One knowledge base for the wheelchair that drives and stands (`wheelchair-robot.toml` with
/// `wheelchair-robot-still.toml`, GA seeds 1-3), scored on both shared recordings of its
/// scanner: the still one at leg level as its README says (bearings -15..15 degrees, below
/// 5 m, within 0.3 m, the standing operator "don't care") and the driving one on its people
/// walking. Measured (means): leigh-still-7 precision 0.872, recall 0.775 (the `wheelchair`
/// knowledge bases: 0.859, 0.478 over GA seeds 1-5); leigh-moving-1 walkers precision 0.391,
/// recall 0.389. The thresholds sit a few points below. On the still log, which has no
/// odometry, scan matching finds the robot still and the still model scores nearly every
/// detection.
#[test]
fn one_knowledge_base_for_the_wheelchair_finds_legs_still_and_walkers_driving() {
    let still = crate::legs::still();
    let tmp = tempfile::tempdir().expect("tmp");
    let kbs = crate::util::wheelchair_robot_kbs(tmp.path());
    let (mut legs, mut walkers, mut msgs) = (Vec::new(), Vec::new(), Vec::new());
    for name in &kbs {
        let kb = std::fs::read_to_string(tmp.path().join(name)).expect("kb");
        assert!(kb.contains("\"still\": {"), "{name} has no still model");
        let mut args = crate::legs::eval_args(&still, &still.join("standing-operator.csv"));
        args[2] = name.clone();
        args.push("--json".into());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = qftr_in(tmp.path(), &args);
        assert!(o.status.success(), "eval: {}", stderr(&o));
        let l = serde_json::from_slice::<LegReport>(&o.stdout)
            .expect("eval --legs --json")
            .leg_level;
        let w = eval_on_moving(tmp.path(), name).moving_people.all;
        msgs.push(format!(
            "{name}: still legs tp {} fp {} fn {} P {:.3} R {:.3}; walkers tp {} fp {} fn {} P {:.3} R {:.3}",
            l.tp, l.fp, l.fn_, l.precision, l.recall, w.tp, w.fp, w.fn_, w.precision, w.recall
        ));
        legs.push((l.precision, l.recall));
        walkers.push((w.precision, w.recall));
    }
    let msg = msgs.join("\n");
    let m = |v: &[(f64, f64)], i: usize| mean(&v.iter().map(|p| [p.0, p.1][i]).collect::<Vec<_>>());
    for (figures, i, min, measured, what) in [
        (&legs, 1, 0.75, 0.775, "still log: mean leg recall"),
        (&legs, 0, 0.84, 0.872, "still log: mean leg precision"),
        (&walkers, 1, 0.33, 0.389, "driving log: mean walker recall"),
        (
            &walkers,
            0,
            0.34,
            0.391,
            "driving log: mean walker precision",
        ),
    ] {
        assert!(
            m(figures, i) >= min,
            "{what} fell below {min} (measured {measured}):\n{msg}"
        );
    }

    // The still log has no odometry: scan matching finds the robot still, and the still
    // model (rules numbered after the driving ones) gives nearly every detection.
    let kb: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("kb.json")).expect("kb"))
            .expect("json");
    let driving_rules = kb["rules"].as_array().expect("rules").len() as u64;
    let o = qftr_in(
        tmp.path(),
        &[
            "detect",
            "--kb",
            "kb.json",
            "--log",
            still.join("scans.clf").to_str().expect("utf-8 path"),
            "--json",
        ],
    );
    assert!(o.status.success(), "detect: {}", stderr(&o));
    let (mut by_still, mut all) = (0, 0);
    for line in String::from_utf8_lossy(&o.stdout).lines() {
        let scan: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
        for d in scan["detections"].as_array().expect("detections") {
            all += 1;
            by_still += (d["rule"].as_u64().expect("a rule") >= driving_rules) as usize;
        }
    }
    assert!(
        all > 0 && by_still * 10 >= all * 9,
        "{by_still} of {all} detections by the still model"
    );
}

/// `log` as a still scanner's driver without odometry writes it: no `ODOM` or `TRUEPOS` line,
/// every `ROBOTLASER1` laser and robot pose 0.
fn without_odometry(log: &str) -> String {
    let mut out = String::new();
    for line in log.lines() {
        let mut f: Vec<&str> = line.split_whitespace().collect();
        match f.first() {
            Some(&"ODOM") | Some(&"TRUEPOS") => continue,
            Some(&"ROBOTLASER1") => {
                // ROBOTLASER1 type start fov resolution max_range accuracy remission_mode n
                // ranges... n_remissions remissions... laser_pose(3) robot_pose(3) ...
                let n: usize = f[8].parse().expect("num_readings");
                let rem: usize = f[9 + n].parse().expect("num_remissions");
                let poses = 10 + n + rem;
                f[poses..poses + 6].iter_mut().for_each(|v| *v = "0");
                out.push_str(&f.join(" "));
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

/// Detections per scan of each knowledge base of `kbs` on scenario `toml` (written to
/// `name.toml` in `dir`), simulated with seed 1001: `detect --json` over the whole log, which
/// must have more than `min_scans` laser messages.
fn people_free_rates(
    dir: &std::path::Path,
    kbs: &[String],
    name: &str,
    toml: &str,
    min_scans: usize,
) -> Vec<f64> {
    let file = format!("{name}.toml");
    std::fs::write(dir.join(&file), toml).expect("write");
    let out = format!("sim-{name}");
    let o = qftr_in(
        dir,
        &[
            "simulate",
            "--scenario",
            &file,
            "--seed",
            "1001",
            "--out",
            &out,
            "--format",
            "carmen",
        ],
    );
    assert!(o.status.success(), "simulate {name}: {}", stderr(&o));
    let log = format!("{out}/scans.clf");
    kbs.iter()
        .map(|kb| {
            let o = qftr_in(dir, &["detect", "--kb", kb, "--log", &log, "--json"]);
            assert!(o.status.success(), "detect {name} {kb}: {}", stderr(&o));
            let (scans, detections) = scans_and_detections(&o.stdout);
            assert!(scans > min_scans, "{name}: {scans} scans");
            detections as f64 / scans as f64
        })
        .collect()
}

/// The laser messages and the detections in them of `qftr detect --json`'s output.
fn scans_and_detections(stdout: &[u8]) -> (usize, usize) {
    let (mut scans, mut detections) = (0usize, 0usize);
    for line in String::from_utf8_lossy(stdout).lines() {
        let scan: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
        scans += 1;
        detections += scan["detections"].as_array().expect("detections").len();
    }
    (scans, detections)
}

/// The robot's knowledge base on a people-free lobby seen by the still chair through a driver
/// without odometry (the simulated log with its poses taken out, so `detect` reads it with
/// scan matching, as a real still recording): at most 0.3 detections per scan on average over
/// seeds 1001-1003 (measured with GA seed 1: 0.16, 0.09, 0.01; 0.30, 0.11, 0.01 before the
/// dwell filter, 1.12, 0.22, 0.22 when every scan was matched, before `icp_unmoved_share`).
#[test]
fn the_still_robot_without_odometry_sees_few_people_in_an_empty_lobby() {
    let tmp = tempfile::tempdir().expect("tmp");
    crate::util::wheelchair_robot_kbs(tmp.path());
    let still = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/files/wheelchair-robot-still.toml");
    std::fs::write(
        tmp.path().join("empty.toml"),
        format!(
            "extends = {:?}\nname = \"empty-lobby\"\n[crowd]\npeople = 0\n",
            still.display().to_string()
        ),
    )
    .expect("write");
    let mut per_scan = Vec::new();
    for seed in ["1001", "1002", "1003"] {
        let dir = format!("sim-{seed}");
        let o = qftr_in(
            tmp.path(),
            &[
                "simulate",
                "--scenario",
                "empty.toml",
                "--seed",
                seed,
                "--out",
                &dir,
                "--format",
                "carmen",
            ],
        );
        assert!(o.status.success(), "simulate: {}", stderr(&o));
        let log = std::fs::read_to_string(tmp.path().join(&dir).join("scans.clf")).expect("log");
        let fixed = format!("{dir}.clf");
        std::fs::write(tmp.path().join(&fixed), without_odometry(&log)).expect("write");
        let o = qftr_in(
            tmp.path(),
            &["detect", "--kb", "kb.json", "--log", &fixed, "--json"],
        );
        assert!(o.status.success(), "detect: {}", stderr(&o));
        assert!(stderr(&o).contains("scan matching"), "{}", stderr(&o));
        let (scans, detections) = scans_and_detections(&o.stdout);
        assert!(scans > 500, "{scans} scans");
        per_scan.push(detections as f64 / scans as f64);
    }
    assert!(
        mean(&per_scan) <= 0.3,
        "people-free still lobby: {per_scan:?} detections per scan (measured 0.30, 0.11, 0.01)"
    );
}

/// The robot's knowledge bases (GA seeds 1-3) standing still where nobody is: the three still
/// built-ins with `crowd.people = 0`, seed 1001, read with the log's fixed poses. Furniture
/// stays in view scan after scan and a rule that fires on it fires again and again at one
/// place; the dwell filter (`perception.dwell_s`) drops such a place after 3 s. At most 0.25
/// detections per scan for every knowledge base in every place (measured: lobby 0.178, 0.059,
/// 0.127; doorway 0.045, 0.089, 0.076; open 0, 0, 0; without the filter GA seed 1 gives 0.309
/// in the lobby and 0.295 in the doorway).
#[test]
fn the_still_robot_sees_few_people_where_nobody_is_in_three_still_places() {
    let tmp = tempfile::tempdir().expect("tmp");
    let kbs = crate::util::wheelchair_robot_kbs(tmp.path());
    let mut msgs = Vec::new();
    let mut worst = (0.0f64, String::new());
    for place in ["still-lobby", "still-doorway", "still-open"] {
        let toml =
            format!("extends = \"{place}\"\nname = \"empty-{place}\"\n[crowd]\npeople = 0\n");
        let per_scan = people_free_rates(tmp.path(), &kbs, &format!("empty-{place}"), &toml, 800);
        for (kb, &d) in kbs.iter().zip(&per_scan) {
            if d > worst.0 {
                worst = (d, format!("{place} with {kb}"));
            }
        }
        msgs.push(format!("{place}: {per_scan:.3?} detections per scan"));
    }
    assert!(
        worst.0 <= 0.25,
        "people-free still scene, {}: {:.3} detections per scan (measured at most 0.178):\n{}",
        worst.1,
        worst.0,
        msgs.join("\n")
    );
    // Simulated and scored in one go (`eval --scenario`, person level on the sampled frames),
    // the filter applies too: GA seed 1's false positives in the lobby over seeds 1001-1003,
    // with its recorded setting and with `dwell_s = 0` (measured 21 against 29).
    let mut kb: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("kb1.json")).expect("kb"))
            .expect("kb json");
    assert_eq!(
        kb["perception"]["dwell_s"], 3.0,
        "the robot's scenarios set dwell_s"
    );
    kb["perception"]["dwell_s"] = 0.0.into();
    std::fs::write(tmp.path().join("off.json"), kb.to_string()).expect("write");
    let fp = |kb: &str| -> u64 {
        ["1001", "1002", "1003"]
            .iter()
            .map(|seed| {
                let o = qftr_in(
                    tmp.path(),
                    &[
                        "eval",
                        "--kb",
                        kb,
                        "--scenario",
                        "empty-still-lobby.toml",
                        "--seed",
                        seed,
                        "--json",
                    ],
                );
                assert!(o.status.success(), "eval {kb} {seed}: {}", stderr(&o));
                let r: serde_json::Value = serde_json::from_slice(&o.stdout).expect("eval --json");
                r["person"]["all"]["fp"].as_u64().expect("fp")
            })
            .sum()
    };
    let (with, without) = (fp("kb1.json"), fp("off.json"));
    assert!(
        with as f64 <= 0.85 * without as f64,
        "eval --scenario in the people-free lobby: {with} false positives with the dwell filter, \
         {without} without (measured 21 against 29)"
    );
}

/// The robot's knowledge bases (GA seeds 1-3) driving through places with nobody in them,
/// places they were never trained in: its own hall and the four generated buildings, each
/// drawn for the chair (its laser, artefacts, odometry and weave) with `crowd.people = 0`,
/// seed 1001. At most 0.3 detections per scan in each place, on average over the knowledge
/// bases (measured: hall 0.083, office-floor 0.143, hospital-ward 0.183, atrium 0.150,
/// station-concourse 0.100; the largest single figure 0.237, GA seed 1 in the ward; 0.095 to
/// 0.185 before the dwell filter).
#[test]
fn the_driving_robot_sees_few_people_where_nobody_is_in_five_places() {
    let tmp = tempfile::tempdir().expect("tmp");
    let kbs = crate::util::wheelchair_robot_kbs(tmp.path());
    let robot = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/files/wheelchair-robot.toml");
    let mut msgs = Vec::new();
    let mut worst = (0.0f64, String::new());
    for (place, building) in [
        ("hall", ""),
        ("office-floor", "length_m = 36.0\nwidth_m = 14.0"),
        ("hospital-ward", "length_m = 40.0\nwidth_m = 16.0"),
        ("atrium", "length_m = 30.0\nwidth_m = 24.0"),
        ("station-concourse", "length_m = 48.0\nwidth_m = 30.0"),
    ] {
        let mut toml = format!(
            "extends = {:?}\nname = \"empty-{place}\"\n[crowd]\npeople = 0\nstanding = 0\n",
            robot.display().to_string()
        );
        if !building.is_empty() {
            toml.push_str(&format!(
                "[hall]\n{building}\n[building]\nkind = \"{place}\"\n[route]\nthen = \"back\"\n"
            ));
        }
        let per_scan = people_free_rates(tmp.path(), &kbs, &format!("empty-{place}"), &toml, 1000);
        let m = mean(&per_scan);
        if m > worst.0 {
            worst = (m, place.to_string());
        }
        msgs.push(format!("{place}: {per_scan:.3?} detections per scan"));
    }
    assert!(
        worst.0 <= 0.3,
        "people-free drive through {}: {:.3} detections per scan on average (measured at most \
         0.183):\n{}",
        worst.1,
        worst.0,
        msgs.join("\n")
    );
}
