//! Output folders compared apart from their documented wall-time fields (the kill,
//! determinism and cluster tests).
//!
//! The wall-time fields (they measure the run, not its results, and are the only bytes that
//! differ between two runs with the same inputs):
//! - `manifest.json` (`qftr simulate`): `wall_s` and `setup_s`;
//! - `report.json` (`qftr paper`): `timing_s` (every stage) and `per_fold[].learn_s`
//!   (and `measure[].seconds` with `--measure`);
//! - `report.md`: the `## Timing` table and the `learn s` column of the `## Folds` table.
//!
//! `sweep.json`, `sweep.csv`, every PNG figure and every other file have none.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;

/// Every visible file under `dir` (names starting with `.` are skipped: the temporaries),
/// by path relative to `dir`.
pub fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("readable folder") {
            let e = e.unwrap();
            if e.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// The names in `dir` that start with `.` (temporaries, leftovers of killed runs).
pub fn hidden(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

fn strip_json(bytes: &[u8], strip: impl Fn(&mut serde_json::Value)) -> Vec<u8> {
    let mut v: serde_json::Value = serde_json::from_slice(bytes).expect("a complete JSON file");
    strip(&mut v);
    serde_json::to_vec_pretty(&v).unwrap()
}

fn strip_md(text: &str) -> String {
    let mut out = String::new();
    let mut section = "";
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            section = if h.starts_with("Timing") {
                "timing"
            } else if h.starts_with("Folds") {
                "folds"
            } else {
                ""
            };
        }
        if section == "timing" && !line.starts_with("## ") {
            continue;
        }
        if section == "folds" && line.starts_with('|') {
            // Drop the last cell (`learn s`).
            let cut = line
                .trim_end()
                .trim_end_matches('|')
                .rfind('|')
                .unwrap_or(line.len());
            out.push_str(&line[..cut]);
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// A file's bytes without its wall-time fields (see the module's list).
pub fn strip_wall(name: &str, bytes: &[u8]) -> Vec<u8> {
    let file = Path::new(name)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match file.as_str() {
        "manifest.json" => strip_json(bytes, |v| {
            let o = v.as_object_mut().unwrap();
            o.remove("wall_s");
            o.remove("setup_s");
        }),
        "report.json" => strip_json(bytes, |v| {
            let o = v.as_object_mut().unwrap();
            o.remove("timing_s");
            for key in ["per_fold", "measure"] {
                if let Some(list) = o.get_mut(key).and_then(|l| l.as_array_mut()) {
                    for item in list {
                        if let Some(item) = item.as_object_mut() {
                            item.remove("learn_s");
                            item.remove("seconds");
                        }
                    }
                }
            }
        }),
        "report.md" => strip_md(&String::from_utf8_lossy(bytes)).into_bytes(),
        _ => bytes.to_vec(),
    }
}

/// A snapshot without its wall-time fields.
pub fn stripped(snap: &BTreeMap<String, Vec<u8>>) -> BTreeMap<String, Vec<u8>> {
    snap.iter()
        .map(|(k, v)| (k.clone(), strip_wall(k, v)))
        .collect()
}

/// The names of the files that differ between two snapshots (for assertion messages).
pub fn differing(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>) -> Vec<String> {
    let mut names: Vec<&String> = a.keys().chain(b.keys()).collect();
    names.sort();
    names.dedup();
    names
        .into_iter()
        .filter(|n| a.get(*n) != b.get(*n))
        .cloned()
        .collect()
}

/// A small seeded generator (splitmix64) for the tests' random moments.
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next value in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn stripping_removes_only_the_wall_time_fields() {
    let a = br#"{"seed": 1, "wall_s": 0.5, "setup_s": 0.1, "scans": 3}"#;
    let b = br#"{"seed": 1, "wall_s": 0.7, "setup_s": 0.2, "scans": 3}"#;
    let c = br#"{"seed": 1, "wall_s": 0.7, "setup_s": 0.2, "scans": 4}"#;
    assert_eq!(
        strip_wall("d/manifest.json", a),
        strip_wall("d/manifest.json", b)
    );
    assert_ne!(
        strip_wall("d/manifest.json", a),
        strip_wall("d/manifest.json", c)
    );
    let r1 = br#"{"timing_s": {"total": 1.0}, "per_fold": [{"learn_s": 0.1, "rules": 2}]}"#;
    let r2 = br#"{"timing_s": {"total": 2.0}, "per_fold": [{"learn_s": 0.2, "rules": 2}]}"#;
    let r3 = br#"{"timing_s": {"total": 2.0}, "per_fold": [{"learn_s": 0.2, "rules": 3}]}"#;
    assert_eq!(strip_wall("report.json", r1), strip_wall("report.json", r2));
    assert_ne!(strip_wall("report.json", r1), strip_wall("report.json", r3));
    let md = |total: &str, learn: &str, rules: &str| {
        format!(
            "# r\n\n## Timing\n\n| stage | s |\n|---|---|\n| total | {total} |\n\n## Folds\n\n\
             | fold | rules | learn s |\n|---|---|---|\n| 0 | {rules} | {learn} |\n"
        )
    };
    let strip = |t: String| strip_wall("report.md", t.as_bytes());
    assert_eq!(strip(md("1.00", "0.1", "2")), strip(md("9.00", "0.3", "2")));
    assert_ne!(strip(md("1.00", "0.1", "2")), strip(md("1.00", "0.1", "3")));
}
