//! The properties the fuzz targets check, one function per input the program reads. Each takes
//! the fuzzer's bytes and panics only when a property fails:
//!
//! - the reader never panics, and a rejected input is an error naming the file (and, where
//!   the format has lines, the line);
//! - what the reader accepts, the program's own writer writes back, and that reads back equal
//!   (CARMEN write/read, knowledge-base save/load, scenario show/load, truth files, manifests);
//! - what the reader accepts goes on through the next step the program takes with it
//!   (a recording is assembled into a log, a knowledge base scores patterns, a gate report
//!   becomes a JUnit file that an XML reader parses back).
//!
//! The fuzz targets in `fuzz_targets/` call these with libFuzzer's inputs; `cargo test` replays
//! the committed corpora and regressions through the same functions (tests/fuzz_corpora.rs
//! includes this file), so CI needs no fuzzer.
#![allow(missing_docs)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use qftr_scenarios::formats::carmen::CarmenWriter;
use qftr_scenarios::recordings::LaserLog;
use qftr_scenarios::recordings::carmen::{ReadOptions, parse_log};

/// A folder of this process for inputs that the readers take as files (bags, scenario
/// chains, `truth.jsonl`, `manifest.json`); each target owns a subfolder.
fn scratch(target: &str) -> PathBuf {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    let dir = DIR
        .get_or_init(|| tempfile::tempdir().expect("a scratch folder"))
        .path()
        .join(target);
    std::fs::create_dir_all(&dir).expect("a scratch subfolder");
    dir
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).expect("scratch file written");
}

/// A log's messages as the writer sees them: line numbers, the `ODOM` acceleration (the
/// writer writes 0) and comment counts are not part of what must read back.
fn canonical(log: &LaserLog) -> String {
    let lasers: Vec<_> = log
        .lasers
        .iter()
        .map(|m| {
            let mut m = m.clone();
            m.line = 0;
            m
        })
        .collect();
    let odom: Vec<_> = log
        .odom
        .iter()
        .map(|m| {
            let mut m = m.clone();
            m.line = 0;
            m.accel = 0.0;
            m
        })
        .collect();
    let truepos: Vec<_> = log
        .truepos
        .iter()
        .map(|m| {
            let mut m = m.clone();
            m.line = 0;
            m
        })
        .collect();
    // Debug spells every float exactly (shortest round trip; NaN as NaN), so equal text is
    // equal values, NaN ranges included.
    format!("{lasers:?}\n{odom:?}\n{truepos:?}")
}

/// Writes a log's messages back with [`CarmenWriter`], in the order of their lines.
pub fn write_log(log: &LaserLog) -> String {
    enum Msg<'a> {
        Laser(&'a qftr_scenarios::recordings::LaserMessage),
        Odom(&'a qftr_scenarios::recordings::OdomMessage),
        True(&'a qftr_scenarios::recordings::TruePosMessage),
    }
    let mut msgs: Vec<(usize, Msg<'_>)> = Vec::new();
    msgs.extend(log.lasers.iter().map(|m| (m.line, Msg::Laser(m))));
    msgs.extend(log.odom.iter().map(|m| (m.line, Msg::Odom(m))));
    msgs.extend(log.truepos.iter().map(|m| (m.line, Msg::True(m))));
    msgs.sort_by_key(|(line, _)| *line);
    let mut w = CarmenWriter::new(Vec::new());
    w.comment("rewritten by the fuzz property")
        .expect("in memory");
    for (_, m) in msgs {
        match m {
            Msg::Laser(m) => w.robot_laser(&m.scan, m.robot_pose, m.laser_pose, 0.0, m.tv, m.rv),
            Msg::Odom(m) => w.odom(m.pose, m.tv, m.rv, m.timestamp),
            Msg::True(m) => w.truepos(m.true_pose, m.odom_pose, m.timestamp),
        }
        .expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("the writer writes UTF-8")
}

/// CARMEN logs (`scans.clf`, `--log FILE`): parse; an error names `file:line:`; a log read
/// is written back by [`CarmenWriter`] and reads back to the same messages.
pub fn carmen(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let opts = ReadOptions::default();
    let log = match parse_log(&text, "fuzz.clf", &opts) {
        Ok(log) => log,
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.starts_with("fuzz.clf:"),
                "error does not name the file: {m}"
            );
            return;
        }
    };
    let _ = log.instants();
    let _ = log.skipped_summary();
    let text2 = write_log(&log);
    let back = parse_log(&text2, "rewritten.clf", &opts)
        .unwrap_or_else(|e| panic!("a log the writer wrote does not read back: {e}\n{text2}"));
    assert_eq!(
        canonical(&log),
        canonical(&back),
        "a log read, written and read again changed"
    );
}

/// The files of a scenario chain: the input split at NUL bytes into `s0.toml` (the one loaded),
/// `s1.toml`, ... (which the others may `extends`), at most 4.
fn scenario_files(data: &[u8]) -> (PathBuf, Vec<PathBuf>) {
    let dir = scratch("scenario");
    let parts: Vec<&[u8]> = data.splitn(4, |&b| b == 0).collect();
    let mut written = Vec::new();
    for i in 0..4 {
        let p = dir.join(format!("s{i}.toml"));
        match parts.get(i) {
            Some(bytes) => {
                write(&p, bytes);
                written.push(p);
            }
            None => {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
    (dir.join("s0.toml"), written)
}

/// Scenario TOML (`--scenario FILE`), `extends` chains included: an error is an input error
/// naming a file; a scenario loaded validates, and `qftr scenarios --show` (`to_toml`) of it
/// loads back equal.
pub fn scenario(data: &[u8]) {
    let (first, _) = scenario_files(data);
    let check = |r: Result<qftr_scenarios::Scenario, qftr_scenarios::ScenarioError>, file: &str| {
        let s = match r {
            Ok(s) => s,
            Err(e) => {
                let m = e.to_string();
                assert!(e.is_input(), "not reported as bad input (exit 2): {m}");
                assert!(m.contains(".toml"), "error does not name a file: {m}");
                return;
            }
        };
        if let Err(e) = s.validate() {
            panic!("a scenario loaded from {file} does not validate: {e}");
        }
        let shown = s.to_toml();
        match qftr_scenarios::from_toml_str(&shown, "shown.toml") {
            Ok(back) => assert_eq!(back, s, "`--show` of a scenario loads back different"),
            Err(e) => panic!("`--show` of a scenario does not load back: {e}\n{shown}"),
        }
    };
    check(qftr_scenarios::load_file(&first), "a file chain");
    // The same first file as text, `extends` limited to built-ins.
    if let Ok(text) = std::str::from_utf8(data.split(|&b| b == 0).next().unwrap_or(&[])) {
        check(qftr_scenarios::from_toml_str(text, "text.toml"), "text");
    }
}

/// Patterns to score fuzzed knowledge bases on (made once).
fn patterns() -> &'static [qftr_core::dataset::LabeledPattern] {
    static P: OnceLock<Vec<qftr_core::dataset::LabeledPattern>> = OnceLock::new();
    P.get_or_init(|| {
        use qftr_core::learner::synthetic::{SyntheticSpec, synthetic};
        let spec = SyntheticSpec {
            moving: 8,
            statics: 8,
            ..SyntheticSpec::default()
        };
        synthetic(&spec, 1)
    })
}

/// Knowledge-base JSON (`--kb KB.json`): a knowledge base read scores patterns without
/// panicking, and its JSON (`qftr train --out`) reads back equal.
pub fn kb(data: &[u8]) {
    use qftr_core::method::KnowledgeBase;
    let Ok(text) = std::str::from_utf8(data) else {
        return; // read_to_string refuses it: an I/O error naming the file
    };
    let Ok(kb) = KnowledgeBase::from_json(text) else {
        return;
    };
    let _ = kb.to_string();
    for p in patterns() {
        let (dof, _) = kb.best(&p.pattern);
        assert!(
            (0.0..=1.0).contains(&dof) || dof.is_nan(),
            "a degree of fulfilment outside [0, 1]: {dof}"
        );
        let _ = kb.is_moving(&p.pattern);
    }
    let json = kb.to_json();
    match KnowledgeBase::from_json(&json) {
        Ok(back) => assert_eq!(back, kb, "a knowledge base saved and loaded changed"),
        Err(e) => panic!("a knowledge base saved does not load: {e}\n{json}"),
    }
}

/// Annotated people (`--truth truth.csv`): an error names `file:line:`; what is read, written
/// back as CSV, reads back equal.
pub fn truth_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let people = match qftr_bench::truth::parse_truth_ids(text, "fuzz.csv") {
        Ok(p) => p,
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.starts_with("fuzz.csv:"),
                "error does not name the file: {m}"
            );
            return;
        }
    };
    let _ = qftr_bench::truth::parse_truth(text, "fuzz.csv").expect("the same parser");
    let mut csv = String::from("scan_index,timestamp,person_id,x,y\n");
    for (scan, ps) in &people {
        for p in ps {
            csv.push_str(&format!("{scan},0,{},{},{}\n", p.id, p.xy[0], p.xy[1]));
        }
    }
    let back = qftr_bench::truth::parse_truth_ids(&csv, "rewritten.csv")
        .unwrap_or_else(|e| panic!("annotations written back do not read: {e}"));
    assert_eq!(
        format!("{back:?}"),
        format!("{people:?}"),
        "annotations read, written and read again changed"
    );
}

/// `truth.jsonl` of a `qftr simulate` folder (`--data DIR`): an error names the file; the
/// labels decode within a scan's beams; the lines written back read back equal.
pub fn truth_jsonl(data: &[u8]) {
    let path = scratch("truth_jsonl").join("truth.jsonl");
    write(&path, data);
    let lines = match qftr_scenarios::formats::truth::read_truth(&path) {
        Ok(l) => l,
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.contains("truth.jsonl"),
                "error does not name the file: {m}"
            );
            return;
        }
    };
    for l in &lines {
        let _ = qftr_scenarios::formats::truth::decode_labels(&l.labels, 4096);
    }
    let text: String = lines
        .iter()
        .map(|l| serde_json::to_string(l).expect("a truth line serialises") + "\n")
        .collect();
    write(&path, text.as_bytes());
    let back = qftr_scenarios::formats::truth::read_truth(&path)
        .unwrap_or_else(|e| panic!("truth lines written back do not read: {e}\n{text}"));
    assert_eq!(
        back, lines,
        "truth lines read, written and read again changed"
    );
}

/// `manifest.json` of a `qftr simulate` folder: an error names the file; a manifest read is
/// validated like `dataset_from_dir` does, and written back reads back equal.
pub fn manifest(data: &[u8]) {
    let dir = scratch("manifest");
    let path = dir.join("manifest.json");
    write(&path, data);
    let m = match qftr_scenarios::output::read_manifest(&dir) {
        Ok(m) => m,
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains("manifest.json"),
                "error does not name the file: {msg}"
            );
            return;
        }
    };
    let _ = m.scenario.validate();
    let json = serde_json::to_string_pretty(&m).expect("a manifest serialises");
    write(&path, json.as_bytes());
    match qftr_scenarios::output::read_manifest(&dir) {
        Ok(back) => assert_eq!(back, m, "a manifest read, written and read again changed"),
        Err(e) => panic!("a manifest written back does not read: {e}\n{json}"),
    }
}

/// `report.json` for `qftr gate --report`: the accuracy is a finite number or an error naming
/// the file; the gate's JUnit report of it is XML that a reader parses back to the same case.
pub fn report(data: &[u8]) {
    use qftr_bench::gate;
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let accuracy = match gate::accuracy_from_report(text, "fuzz.json") {
        Ok(a) => a,
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.starts_with("fuzz.json:"),
                "error does not name the file: {m}"
            );
            return;
        }
    };
    assert!(accuracy.is_finite(), "accuracy {accuracy} is not finite");
    // The case is named after the input itself: any text must come out as well-formed XML.
    let name: String = text.chars().take(200).collect();
    let case = gate::Bar::min_accuracy(&name, accuracy, 50.0);
    let xml = qftr_bench::junit::to_xml("qftr gate", std::slice::from_ref(&case));
    let doc = roxmltree::Document::parse(&xml)
        .unwrap_or_else(|e| panic!("the JUnit report is not XML: {e}\n{xml}"));
    let tc = doc
        .descendants()
        .find(|n| n.has_tag_name("testcase"))
        .expect("a testcase");
    assert_eq!(
        tc.attribute("name"),
        Some(qftr_bench::junit::xml_text(&case.name).as_str()),
        "the testcase's name does not read back"
    );
    assert_eq!(
        tc.children().any(|n| n.has_tag_name("failure")),
        !case.passed(),
        "a failure element iff the bar was missed"
    );
}

/// Checks a recording (bag or MCAP) read: an error names the file; a recording read is
/// assembled into a log like every command does, and that log survives the CARMEN round trip.
fn recording(
    r: Result<qftr_scenarios::recordings::Recording, qftr_scenarios::recordings::LogError>,
    file: &str,
) {
    use qftr_scenarios::recordings::{LogOptions, assemble};
    let rec = match r {
        Ok(rec) => rec,
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains(file), "error does not name the file: {m}");
            return;
        }
    };
    for nan_is_no_return in [false, true] {
        let opts = LogOptions {
            nan_is_no_return,
            ..LogOptions::default()
        };
        match assemble(&rec, &opts) {
            Ok(log) => {
                let text = write_log(&log);
                carmen(text.as_bytes());
            }
            Err(e) => {
                let m = e.to_string();
                assert!(m.contains(file), "error does not name the file: {m}");
            }
        }
    }
}

/// ROS 1 bags (`--log x.bag`, `qftr convert`).
pub fn bag(data: &[u8]) {
    let path = scratch("bag").join("fuzz.bag");
    write(&path, data);
    recording(qftr_scenarios::recordings::bag::read_bag(&path), "fuzz.bag");
}

/// MCAP files (`--log x.mcap`, `qftr convert`).
pub fn mcap(data: &[u8]) {
    recording(
        qftr_scenarios::recordings::mcap_in::read_mcap_bytes(data, "fuzz.mcap"),
        "fuzz.mcap",
    );
}

/// The image file name a ROS map YAML names, when it is a plain file name in the YAML's own
/// folder (not a path, not the YAML itself); `None` otherwise.
fn plain_image_name(yaml: &[u8]) -> Option<String> {
    let text = std::str::from_utf8(yaml).ok()?;
    let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).ok()?;
    let name = value.get("image")?.as_str()?;
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && name != "map.yaml"
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c));
    plain.then(|| name.to_string())
}

/// A ROS `map_server` map (`[map] file = "x.yaml"`): the input is the YAML text, a NUL byte,
/// then the image's bytes, written as `map.yaml` and the image file the YAML names (when it
/// names a plain file name; `map.pgm` otherwise). An error names the YAML or the image file
/// and a field; a map read has one cell per pixel of the image (less an unknown border wider
/// than 2 m, cut), and the YAML's resolution and origin within their bounds.
pub fn ros_map(data: &[u8]) {
    let dir = scratch("ros_map");
    // Each input starts from an empty folder: no image of an earlier input is read.
    std::fs::remove_dir_all(&dir).expect("scratch subfolder removed");
    std::fs::create_dir_all(&dir).expect("a scratch subfolder");
    let (yaml, image) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let yaml_path = dir.join("map.yaml");
    let image_path = dir.join(plain_image_name(yaml).unwrap_or_else(|| "map.pgm".into()));
    write(&yaml_path, yaml);
    write(&image_path, image);
    let grid = match qftr_scenarios::scenario::ros_map::read_map(&yaml_path) {
        Ok(g) => g,
        Err(e) => {
            assert!(
                e.file == yaml_path || e.file == image_path,
                "error names neither the YAML nor the image: {e}"
            );
            assert!(!e.field.trim().is_empty(), "error names no field: {e}");
            let msg = e.to_string();
            assert!(
                msg.contains("map.yaml") || msg.contains(&*image_path.to_string_lossy()),
                "error message names no file: {msg}"
            );
            return;
        }
    };
    let (w, h) = image::image_dimensions(&image_path)
        .unwrap_or_else(|e| panic!("a map was read from an image whose size is unknown: {e}"));
    // The grid is the image, or the image with an unknown border wider than 2 m cut.
    assert!(
        grid.width <= w as usize && grid.height <= h as usize,
        "the grid ({} x {}) is larger than the image ({w} x {h})",
        grid.width,
        grid.height
    );
    // What was cut was the whole border: cutting again cuts nothing.
    assert_eq!(
        qftr_scenarios::scenario::ros_map::cut_unknown_border(grid.clone()),
        grid,
        "a second cut changed the grid"
    );
    assert!(grid.width >= 1 && grid.height >= 1, "an empty grid");
    assert_eq!(
        grid.cells.len(),
        grid.width * grid.height,
        "not one cell per pixel"
    );
    assert!(
        grid.resolution.is_finite() && grid.resolution > 0.0,
        "resolution {}",
        grid.resolution
    );
    assert!(
        grid.origin.iter().all(|v| v.is_finite()),
        "origin {:?}",
        grid.origin
    );
}
