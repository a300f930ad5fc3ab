//! `qftr realism` on the real recording, and logs without odometry (issue 10).

use crate::util::{qftr_in, shared_dir};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[derive(serde::Deserialize)]
struct Row {
    name: String,
    real: f64,
    sim: f64,
    distance: f64,
}

#[derive(serde::Deserialize)]
struct Report {
    summary: f64,
    inputs: f64,
    stats: Vec<Row>,
}

/// `qftr realism --log <the shared recording> --scenario wheelchair --json` with `extra`
/// arguments, run in `dir`: the report (the command must succeed).
fn realism_json(dir: &std::path::Path, extra: &[&str]) -> Report {
    let log = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    let mut args = vec![
        "realism",
        "--log",
        log.to_str().expect("utf-8 path"),
        "--scenario",
        "wheelchair",
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = qftr_in(dir, &args);
    assert!(o.status.success(), "realism {extra:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("--json")
}

/// The recording's raw-scan statistics against the built-in `wheelchair`: the contract's
/// JSON, the files, and real values that are the recording's (measured: no-returns 0.460,
/// invalid readings 0.047, the first 36 beams blocked by the wheelchair).
#[test]
fn realism_compares_the_recording_with_the_wheelchair_scenario() {
    let tmp = tempfile::tempdir().expect("tmp");
    let r = realism_json(tmp.path(), &["--out", "r"]);
    assert!(tmp.path().join("r/realism.json").is_file());
    assert!(tmp.path().join("r/realism.png").is_file());
    assert_eq!(r.stats.len(), 20);
    let get = |n: &str| r.stats.iter().find(|s| s.name == n).expect(n);
    let nr = get("no_return");
    assert!((nr.real - 0.460).abs() < 0.005, "{}", nr.real);
    let inv = get("invalid");
    assert!((inv.real - 0.047).abs() < 0.002, "{}", inv.real);
    // The scenario blocks the same sector: the simulated share is within a point.
    assert!(
        (inv.sim - inv.real).abs() < 0.01,
        "{} vs {}",
        inv.sim,
        inv.real
    );
    assert!(r.stats.iter().all(|s| (0.0..=1.0).contains(&s.distance)));
    // The recording's chair turns (median 2.4 deg/s, mean 5.6); the simulated one weaves and
    // turns too (a chair driving straight turns at 0 deg/s outside its end turns).
    let turn = get("turn_rate_dps");
    assert!((turn.real - 5.65).abs() < 0.05, "{}", turn.real);
    assert!(
        turn.sim > 2.0,
        "the simulated chair hardly turns: {}",
        turn.sim
    );
    // The walkers' speeds (measured: real 1.16 m/s, simulated 1.14, KS 0.130).
    let walk = get("mover_speed_mps");
    assert!((walk.real - 1.158).abs() < 0.01, "{}", walk.real);
    assert!(walk.distance < 0.16, "mover speeds KS {}", walk.distance);
    // The scanner drops whole patches, not single beams inside a surface (measured: 0.54 runs
    // of 1-5 beams per scan real, 0.65 simulated, KS 0.073; a per-beam share of the dropout
    // signal of 3 % made 8.2 and KS 0.84).
    let gaps = get("surface_gaps");
    assert!((gaps.real - 0.541).abs() < 0.01, "{}", gaps.real);
    assert!(gaps.distance < 0.15, "surface gaps KS {}", gaps.distance);
    // The recording's error values are its blocked sector only (the first 36 beams, which
    // reach the end of the field of view): no run inside the field of view.
    let errors = get("error_runs");
    assert_eq!(errors.real, 0.0, "error runs per scan in the recording");
    assert!(errors.distance < 0.1, "error runs KS {}", errors.distance);
    // Calibrated: measured 0.137, the detector's inputs 0.107 (the values of before this
    // calibration measure 0.215 and 0.111 over the same 17 statistics, seeds 1-3; the
    // clean-laser wheelchair.toml of before issue 10 0.403 and 0.239 over 16).
    assert!(r.summary < 0.17, "summary distance {}", r.summary);
    assert!(r.inputs < 0.14, "inputs distance {}", r.inputs);

    // With the paper's perception (`--perception paper-hall`) the same scans feed a front end
    // whose inputs look less alike (measured 0.146 against 0.107); the raw-scan rows, which no
    // perception setting touches, stay the same.
    let p = realism_json(tmp.path(), &["--perception", "paper-hall", "--out", "p"]);
    assert!(
        p.inputs > r.inputs + 0.02,
        "inputs {} with the paper's perception, {} with the scenario's",
        p.inputs,
        r.inputs
    );
    for (a, b) in r.stats.iter().zip(&p.stats) {
        if !["minimum_gap_m", "pattern_pnew", "structure_pnew"].contains(&a.name.as_str()) {
            assert_eq!((a.real, a.sim), (b.real, b.sim), "{}", a.name);
        }
    }
}

/// A log whose poses are all the same (no odometry) is read with scan matching, which says
/// so, and a moving robot's walls then look new less often than with the fixed pose.
#[test]
fn a_log_without_odometry_is_read_with_scan_matching() {
    let real = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    let text = std::fs::read_to_string(real).expect("scans.clf");
    let mut lasers = 0;
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with("ODOM ") {
            continue;
        }
        if line.starts_with("ROBOTLASER1 ") {
            lasers += 1;
            if lasers > 400 {
                break;
            }
            let mut f: Vec<String> = line.split_whitespace().map(str::to_owned).collect();
            let n: usize = f[8].parse().expect("count");
            let rem: usize = f[9 + n].parse().expect("remissions");
            let j = 10 + n + rem;
            let v: Vec<f64> = f[j..j + 6]
                .iter()
                .map(|s| s.parse().expect("pose"))
                .collect();
            // The laser's pose relative to the robot's, the robot at the origin.
            let (s, c) = v[5].sin_cos();
            let (dx, dy) = (v[0] - v[3], v[1] - v[4]);
            let rel = [c * dx + s * dy, -s * dx + c * dy, v[2] - v[5]];
            for (k, x) in rel.iter().chain([0.0, 0.0, 0.0].iter()).enumerate() {
                f[j + k] = format!("{x}");
            }
            out.push_str(&f.join(" "));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    let tmp = tempfile::tempdir().expect("tmp");
    std::fs::write(tmp.path().join("fixed.clf"), out).expect("write");
    crate::util::wheelchair_kb(tmp.path());
    let count = |extra: &[&str]| {
        let mut args = vec!["detect", "--kb", "kb.json", "--log", "fixed.clf", "--json"];
        args.extend_from_slice(extra);
        let o = qftr_in(tmp.path(), &args);
        assert!(o.status.success(), "detect: {}", stderr(&o));
        let n: usize = String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).expect("json line");
                v["detections"].as_array().map_or(0, Vec::len)
            })
            .sum();
        (n, stderr(&o))
    };
    let (matched, err) = count(&[]);
    assert!(
        err.contains("the log has no odometry (the pose is fixed): estimating ego-motion by scan matching alone"),
        "{err}"
    );
    let (fixed, err) = count(&["--odometry", "log"]);
    assert!(!err.contains("scan matching"), "{err}");
    assert!(
        matched < fixed,
        "scan matching {matched} detections, fixed pose {fixed}"
    );
}
