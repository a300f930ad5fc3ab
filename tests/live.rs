//! `qftr live --ros2` against a DDS implementation that is not ours (issue 25): Eclipse Cyclone
//! DDS's Python binding (`tests/python/cyclone_ros2.py`; `pip install -r
//! tests/python/requirements.txt`) publishes `sensor_msgs/msg/LaserScan` and
//! `nav_msgs/msg/Odometry` as a ROS 2 node does (topics `rt/<name>`, types
//! `<pkg>::msg::dds_::<Type>_`, sensor-data QoS), qftr's node detects and tracks, and the
//! Cyclone subscriber receives the `geometry_msgs/msg/PoseArray` detections: the same values
//! as `qftr detect` on the same log. Bad scans (a wrong number of ranges, a NaN angle, a zero
//! increment, a stamp out of order) are counted and skipped, and SIGINT stops the node
//! cleanly. Loopback only; the domain is the test's own; bounded in time.

use crate::util::{qftr_in, quick_kb, text};
use qftr_scenarios::recordings::carmen::read_log;
use serde::Deserialize;
use serde_json::json;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `qftr simulate --scenario S --seed N --out d` in `dir`.
fn simulate(dir: &Path, scenario: &str, seed: &str) {
    let o = qftr_in(
        dir,
        &[
            "simulate",
            "--scenario",
            scenario,
            "--seed",
            seed,
            "--out",
            "d",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
}

#[derive(Deserialize)]
struct ScanOut {
    timestamp: f64,
    detections: Vec<Detection>,
}

#[derive(Deserialize)]
struct Detection {
    laser_xy: [f64; 2],
}

#[derive(Deserialize)]
struct Heard {
    detections: Vec<HeardPoses>,
    tracks: Vec<HeardTrack>,
}

#[derive(Deserialize)]
struct HeardPoses {
    stamp: f64,
    frame: String,
    poses: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct HeardTrack {
    frame: String,
    id: String,
    speed: f64,
}

#[derive(Deserialize)]
struct Summary {
    received: u64,
    processed: u64,
    dropped: u64,
    bad: std::collections::BTreeMap<String, u64>,
}

/// Starts `qftr ARGS` in `dir` in the background (stdin and stdout closed, stderr piped), as
/// a node runs beside its peers.
fn spawn_live(dir: &Path, args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("qftr live")
}

#[test]
fn a_cyclone_dds_peer_gets_the_detections_qftr_detect_finds() {
    let kb = quick_kb();
    let dir = kb.path();
    // `quick` with its front laser only, 0.2 m ahead of the base: `--mount` must say so.
    std::fs::write(
        dir.join("front.toml"),
        "extends = \"quick\"\nname = \"quick-front\"\n[[rig]]\nname = \"front\"\nx_m = 0.2\n\
         fov_deg = 180.0\n",
    )
    .expect("scenario");
    simulate(dir, "front.toml", "3");
    let o = qftr_in(
        dir,
        &[
            "detect",
            "--kb",
            "kb.json",
            "--log",
            "d/scans.clf",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let expected: Vec<ScanOut> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("detect --json"))
        .collect();
    assert!(expected.iter().any(|s| !s.detections.is_empty()));

    let log = read_log(&dir.join("d/scans.clf")).expect("log");
    let msg = |m: &qftr_scenarios::recordings::LaserMessage, stamp: f64| {
        let s = &m.scan;
        json!({
            "stamp": stamp,
            "frame": "front_laser",
            "angle_min": s.angle_min,
            "angle_max": s.angle_min + (s.ranges.len() - 1) as f64 * s.angle_increment,
            "angle_increment": s.angle_increment,
            "range_min": s.range_min,
            "range_max": s.range_max,
            "ranges": s.ranges,
            "odom": [m.robot_pose.x, m.robot_pose.y, m.robot_pose.theta],
        })
    };
    let scans: Vec<_> = log
        .lasers
        .iter()
        .map(|m| msg(m, m.scan.timestamp))
        .collect();
    let last = log.lasers.last().expect("scans");
    let t = last.scan.timestamp;
    let mut wrong_beams = msg(last, t + 0.1);
    wrong_beams["ranges"] = json!(vec![3.0; 10]);
    let mut nan = msg(last, t + 0.2);
    nan["angle_min"] = json!("nan");
    let mut zero = msg(last, t + 0.3);
    zero["angle_increment"] = json!(0.0);
    let late = msg(last, t - 1.0);
    let bad = vec![wrong_beams, nan, zero, late];
    std::fs::write(
        dir.join("scans.json"),
        serde_json::to_vec(&json!({ "scans": scans, "bad": bad })).expect("json"),
    )
    .expect("scans.json");

    let domain = (std::process::id() % 200 + 10).to_string();
    // The peer first: qftr's node then finds it with its first announcement.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/cyclone_ros2.py");
    let mut peer = Command::new("python3")
        .arg(&script)
        .args(["peer", &domain, "scans.json", "heard.json"])
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs (pip install -r tests/python/requirements.txt)");
    let mut ready = String::new();
    use std::io::BufRead;
    std::io::BufReader::new(peer.stdout.take().expect("stdout"))
        .read_line(&mut ready)
        .expect("the peer's first line");
    assert_eq!(ready.trim(), "ready");
    let mut node = spawn_live(
        dir,
        &[
            "live",
            "--kb",
            "kb.json",
            "--ros2",
            "--scan-topic",
            "/scan",
            "--odom-topic",
            "/odom",
            "--mount",
            "0.2,0,0",
            "--domain-id",
            &domain,
            "--duration",
            "120",
            "--stats-json",
            "stats.json",
        ],
    );
    let peer = peer.wait_with_output().expect("the peer");
    // SIGINT: the node stops cleanly and reports.
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(node.id() as libc::pid_t, libc::SIGINT);
    }
    let start = Instant::now();
    let status = loop {
        if let Some(s) = node.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > Duration::from_secs(20) {
            let _ = node.kill();
            let mut err = String::new();
            use std::io::Read;
            let _ = node.stderr.take().expect("stderr").read_to_string(&mut err);
            panic!(
                "qftr live did not stop on SIGINT; its stderr:\n{err}\nthe peer ({}): {}{}",
                peer.status,
                String::from_utf8_lossy(&peer.stdout),
                String::from_utf8_lossy(&peer.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    use std::io::Read;
    node.stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .expect("stderr");
    assert!(
        peer.status.success(),
        "the Cyclone peer: {}\nqftr live's stderr:\n{err}",
        text(&peer)
    );
    assert!(status.success(), "qftr live: {status:?}\n{err}");
    assert!(err.contains("live: "), "{err}");

    let summary: Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).expect("stats"))
            .expect("stats.json");
    let n = expected.len() as u64;
    // Best effort over loopback may lose a sample; a bad one is counted, never processed.
    assert!(
        summary.received >= (n + 4) * 98 / 100,
        "{}",
        summary.received
    );
    let bad = |k: &str| summary.bad.get(k).copied().unwrap_or(0);
    assert_eq!(
        [
            bad("wrong_beams"),
            bad("non_finite_angles"),
            bad("bad_increment"),
            bad("out_of_order")
        ],
        [1, 1, 1, 1],
        "{:?}",
        summary.bad
    );
    assert_eq!(summary.processed + 4, summary.received);
    assert_eq!(summary.dropped, 0);

    let heard: Heard =
        serde_json::from_str(&std::fs::read_to_string(dir.join("heard.json")).expect("heard"))
            .expect("heard.json");
    assert!(heard.detections.len() as u64 >= n * 98 / 100);
    let mut matched = 0;
    for h in &heard.detections {
        assert_eq!(h.frame, "front_laser");
        let e = expected
            .iter()
            .find(|e| (e.timestamp - h.stamp).abs() < 1e-6)
            .unwrap_or_else(|| panic!("a PoseArray at {} that detect has no scan for", h.stamp));
        let want: Vec<[f64; 2]> = e.detections.iter().map(|d| d.laser_xy).collect();
        assert_eq!(want.len(), h.poses.len(), "at {}", h.stamp);
        for (a, b) in want.iter().zip(&h.poses) {
            assert!(
                (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9,
                "at {}: {a:?} vs {b:?}",
                h.stamp
            );
        }
        matched += h.poses.len();
    }
    assert!(matched > 0);
    assert!(!heard.tracks.is_empty(), "no track was published");
    assert!(
        heard
            .tracks
            .iter()
            .all(|t| t.frame == "odom" && t.id.starts_with("person_") && t.speed.is_finite())
    );
}

#[test]
fn live_on_a_log_at_its_own_timing_detects_what_detect_does() {
    let kb = quick_kb();
    let dir = kb.path();
    simulate(dir, "quick", "2");
    let detect = qftr_in(
        dir,
        &[
            "detect",
            "--kb",
            "kb.json",
            "--log",
            "d/scans.clf",
            "--json",
        ],
    );
    assert!(detect.status.success(), "{}", text(&detect));
    // Real time (8 simulated seconds): nothing is dropped, and the lines are detect's.
    let live = qftr_in(
        dir,
        &[
            "live",
            "--kb",
            "kb.json",
            "--log",
            "d/scans.clf",
            "--rate",
            "1",
            "--json",
            "--stats-json",
            "s.json",
        ],
    );
    assert!(live.status.success(), "{}", text(&live));
    assert_eq!(
        String::from_utf8_lossy(&live.stdout),
        String::from_utf8_lossy(&detect.stdout)
    );
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).expect("stats"))
            .expect("stats.json");
    assert_eq!((s.dropped, s.processed), (0, s.received));
    // Bad usage is an error naming it, not a panic.
    let o = qftr_in(dir, &["live", "--kb", "kb.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = qftr_in(
        dir,
        &["live", "--kb", "kb.json", "--ros2", "--mount", "1,2"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("X,Y,YAW_DEG"), "{}", text(&o));
}

#[test]
fn replay_publishes_a_log_that_cyclone_dds_reads() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    simulate(dir, "quick", "5");
    let domain = (std::process::id() % 200 + 11).to_string();
    let mut listener = {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/cyclone_ros2.py");
        Command::new("python3")
            .arg(script)
            .args(["listen", &domain, "45", "heard.json"])
            .current_dir(dir)
            .stdout(Stdio::piped())
            .spawn()
            .expect("python3")
    };
    // Once the listener's participant exists, so that qftr's first announcement finds it
    // (RustDDS announces itself every 10 s after that).
    let mut ready = String::new();
    use std::io::BufRead;
    std::io::BufReader::new(listener.stdout.take().expect("stdout"))
        .read_line(&mut ready)
        .expect("the listener's first line");
    assert_eq!(ready.trim(), "ready");
    // Half the log's speed (16 s), once it is matched: a Cyclone participant learns of a
    // RustDDS one from its announcements, every 10 s, so the first seconds may be lost (best
    // effort); from the first scan heard on, every one must come.
    let o = qftr_in(
        dir,
        &[
            "replay",
            "d/scans.clf",
            "--ros2",
            "--rate",
            "0.5",
            "--scan-topic",
            "/scan",
            "--scan-topic",
            "/rear_scan",
            "--domain-id",
            &domain,
            "--wait-s",
            "15",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = listener.wait_with_output().expect("listener");
    assert!(out.status.success());
    #[derive(Deserialize)]
    struct Listened {
        scans: Vec<ListenedScan>,
        odom: Vec<serde_json::Value>,
    }
    #[derive(Deserialize)]
    struct ListenedScan {
        stamp: f64,
        frame: String,
        angle_min: f64,
        ranges: Vec<f32>,
    }
    let heard: Listened =
        serde_json::from_str(&std::fs::read_to_string(dir.join("heard.json")).expect("heard"))
            .expect("heard.json");
    let log = read_log(&dir.join("d/scans.clf")).expect("log");
    let front: Vec<_> = log.lasers.iter().filter(|m| m.laser == 0).collect();
    let first = heard
        .scans
        .first()
        .map(|h| h.stamp)
        .expect("no scan heard in 16 s");
    let due = front
        .iter()
        .filter(|m| m.scan.timestamp >= first - 1e-9)
        .count();
    assert!(
        heard.scans.len() * 100 >= due * 98 && due * 4 >= front.len(),
        "{} heard of {due} sent from {first} s on",
        heard.scans.len()
    );
    // The odometry's reader is matched on its own, perhaps a moment after the scans'; from
    // the first odometry heard on, one comes with every scan of either laser.
    let first_odom = heard
        .odom
        .first()
        .and_then(|o| o.get("stamp"))
        .and_then(|s| s.as_f64())
        .expect("no odometry heard");
    let odom_due = log
        .lasers
        .iter()
        .filter(|m| m.scan.timestamp >= first_odom - 1e-9)
        .count();
    assert!(
        heard.odom.len() * 100 >= odom_due * 98 && odom_due * 4 >= log.lasers.len(),
        "{} odometry messages heard of {odom_due} sent from {first_odom} s on",
        heard.odom.len()
    );
    for h in &heard.scans {
        let m = front
            .iter()
            .find(|m| (m.scan.timestamp - h.stamp).abs() < 1e-6)
            .expect("a scan of the log");
        assert_eq!(h.frame, "laser");
        assert!((h.angle_min - m.scan.angle_min).abs() < 1e-6);
        assert_eq!(h.ranges, m.scan.ranges);
    }
}

#[test]
fn the_live_foxglove_view_serves_scans_and_tracks_to_a_foreign_client() {
    let kb = quick_kb();
    let dir = kb.path();
    simulate(dir, "quick", "3");
    let mut live = spawn_live(
        dir,
        &[
            "live",
            "--kb",
            "kb.json",
            "--log",
            "d/scans.clf",
            "--rate",
            "1",
            "--foxglove",
            "0",
        ],
    );
    let mut err = std::io::BufReader::new(live.stderr.take().expect("stderr"));
    let mut line = String::new();
    use std::io::BufRead;
    err.read_line(&mut line).expect("the server's line");
    let url = line
        .trim()
        .strip_prefix("foxglove: ")
        .unwrap_or_else(|| panic!("no server address: {line}"))
        .to_string();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/foxglove_client.py");
    let client = Command::new("python3")
        .arg(script)
        .args([&url, "20", "fox.json"])
        .current_dir(dir)
        .output()
        .expect("python3 (pip install -r tests/python/requirements.txt)");
    assert!(client.status.success(), "the client: {}", text(&client));
    let status = live.wait().expect("live ends with the log");
    assert!(status.success());
    #[derive(Deserialize)]
    struct Seen {
        channels: std::collections::BTreeMap<String, String>,
        scan: Option<SeenScan>,
        tracks: Option<serde_json::Value>,
    }
    #[derive(Deserialize)]
    struct SeenScan {
        topic: String,
        frame_id: String,
        stamp: f64,
        ranges: Vec<Option<f64>>,
    }
    let seen: Seen =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fox.json")).expect("fox.json"))
            .expect("the client's JSON");
    assert_eq!(seen.channels["/laser/0"], "foxglove.LaserScan");
    assert_eq!(seen.channels["/tf"], "foxglove.FrameTransforms");
    assert_eq!(seen.channels["/tracks"], "foxglove.SceneUpdate");
    // A scan as the log has it: every beam, a return at its range, no return not drawn.
    let scan = seen.scan.expect("a scan decoded");
    let laser: usize = scan.topic["/laser/".len()..].parse().expect("laser index");
    assert_eq!(scan.frame_id, format!("laser_{laser}"));
    let log = read_log(&dir.join("d/scans.clf")).expect("log");
    let m = log
        .lasers
        .iter()
        .find(|m| m.laser == laser && (m.scan.timestamp - scan.stamp).abs() < 1e-6)
        .expect("the scan in the log");
    assert_eq!(scan.ranges.len(), m.scan.ranges.len());
    for (seen, &r) in scan.ranges.iter().zip(&m.scan.ranges) {
        match seen {
            Some(x) => assert!((x - f64::from(r)).abs() < 1e-6 && r < m.scan.range_max),
            None => assert!(r >= m.scan.range_max || r < m.scan.range_min || r.is_nan()),
        }
    }
    // A track: an entity per person in the odometry frame, its identity and whether it walks.
    let tracks = seen.tracks.expect("a SceneUpdate with a track");
    let e = &tracks["entities"][0];
    assert_eq!(e["frameId"], "odom");
    assert!(e["id"].as_str().is_some_and(|id| id.starts_with("track-")));
    assert_eq!(e["metadata"][0]["key"], "moving");
    assert!(e["cylinders"][0]["pose"]["position"]["x"].is_number());
}
