//! Synthetic datasets for learned detectors (issue 28). A user put the `drow-450` sequences of
//! several `simulate` runs into one folder and had to rename them by hand (every run named its
//! files after the laser only), wrote DR-SPAAM's `train/val/test` layout themselves, and lost
//! the outer beams of a 270-degree laser to DROW's 225. Here `qftr dataset` writes the split
//! layout of two scenarios and several seeds in one go, and the files are read back by
//! `tests/python/read_drow_dataset.py`, which follows DR-SPAAM's `DROWDataset` loading steps
//! with numpy (`pip install -r tests/python/requirements.txt`); and the full field of view
//! (`drow`) is read back with every beam at the CARMEN log's bearings.

use crate::util::{qftr_in, text};
use qftr_scenarios::formats::drow::{DROW_LAYOUT, NO_RETURN};
use qftr_scenarios::output::split_dataset::SplitManifest;
use qftr_scenarios::recordings::carmen::read_log;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// What `read_drow_dataset.py` prints.
#[derive(Deserialize)]
struct Read {
    splits: std::collections::BTreeMap<String, SplitRead>,
    errors: Vec<String>,
}

#[derive(Deserialize)]
struct SplitRead {
    sequences: Vec<String>,
    scans: usize,
    samples: usize,
    people: usize,
    people_with_target: usize,
}

/// `read_drow_dataset.py DIR`, parsed.
fn read_as_dr_spaam(dir: &Path) -> Read {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/read_drow_dataset.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(dir)
        .output()
        .expect("python3 runs (pip install -r tests/python/requirements.txt)");
    assert!(
        o.status.success(),
        "the DR-SPAAM-style reader failed (numpy: pip install -r \
         tests/python/requirements.txt):\n{}",
        text(&o)
    );
    serde_json::from_slice(&o.stdout).expect("the reader's JSON")
}

#[test]
fn a_split_dataset_of_two_scenarios_reads_as_dr_spaam_reads_it() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    std::fs::write(
        dir.join("b.toml"),
        "extends = \"quick\"\nname = \"quick-b\"\n[crowd]\npeople = 8\n",
    )
    .expect("scenario file");
    let args = [
        "dataset",
        "--scenario",
        "quick",
        "--scenario",
        "b.toml",
        "--seeds",
        "1..=3",
        "--val-seeds",
        "4",
        "--test-seeds",
        "5",
        "--every",
        "2",
        "--out",
        "ds",
        "--quiet",
    ];
    let o = qftr_in(dir, &args);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("timing:"), "{}", text(&o));
    let ds = dir.join("ds");
    let m: SplitManifest =
        serde_json::from_str(&std::fs::read_to_string(ds.join("manifest.json")).expect("manifest"))
            .expect("manifest parses");
    assert_eq!(m.runs.len(), 2 * 5);
    let read = read_as_dr_spaam(&ds);
    assert!(read.errors.is_empty(), "{:?}", read.errors);
    // Two scenarios x three seeds x two lasers in `train/`, no name twice, every file listed.
    let expected = |split: &str, n: usize| {
        let r = &read.splits[split];
        let names: BTreeSet<&String> = r.sequences.iter().collect();
        assert_eq!(
            (r.sequences.len(), names.len()),
            (n, n),
            "{split}: {names:?}"
        );
        let seqs: Vec<_> = m
            .runs
            .iter()
            .filter(|run| run.split.name() == split)
            .flat_map(|run| &run.sequences)
            .collect();
        let listed: BTreeSet<&String> = seqs.iter().map(|s| &s.stem).collect();
        assert_eq!(names, listed, "{split}");
        assert_eq!(r.scans, seqs.iter().map(|s| s.scans).sum::<usize>());
        assert_eq!(
            r.samples,
            seqs.iter().map(|s| s.annotated_scans).sum::<usize>()
        );
        assert_eq!(r.people, seqs.iter().map(|s| s.people).sum::<usize>());
        assert!(seqs.iter().all(|s| s.layout == DROW_LAYOUT && s.centred));
        // DR-SPAAM's training targets: the beams within 0.35 m of a person.
        assert!(
            r.people > 0 && r.people_with_target * 100 >= r.people * 98,
            "{split}: {} of {} people have a beam within 0.35 m",
            r.people_with_target,
            r.people
        );
        r.samples
    };
    let samples = expected("train", 12) + expected("val", 4) + expected("test", 4);
    // `--every 2`: half the scans (rounded up per sequence) are samples; all stay as context.
    assert_eq!(samples, m.annotated_scans);
    assert!(2 * m.annotated_scans >= m.scans && 2 * m.annotated_scans <= m.scans + 20);
    assert!(
        read.splits["train"]
            .sequences
            .contains(&"train/quick-b-s3-rear".to_string())
    );

    // A run's scans are those `qftr simulate` writes for the same scenario and seed.
    let o = qftr_in(
        dir,
        &[
            "simulate",
            "--scenario",
            "quick",
            "--seed",
            "2",
            "--format",
            "drow-450",
            "--out",
            "sim",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    for ext in ["csv", "odom2"] {
        assert_eq!(
            std::fs::read(dir.join(format!("sim/drow-450/quick-s2-front.{ext}"))).expect("sim"),
            std::fs::read(ds.join(format!("train/quick-s2-front.{ext}"))).expect("dataset"),
            "{ext}"
        );
    }

    // A seed in two splits is refused, and the dataset is left as it was.
    let before = std::fs::read(ds.join("manifest.json")).expect("manifest");
    let mut leak = args.to_vec();
    leak[10] = "3";
    let o = qftr_in(dir, &leak);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("in train and in test"), "{}", text(&o));
    assert_eq!(
        std::fs::read(ds.join("manifest.json")).expect("manifest"),
        before
    );
    // `qftr train --data` on it says what it is.
    let o = qftr_in(dir, &["train", "--data", "ds", "--out", "kb.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("split DROW dataset"), "{}", text(&o));
}

#[test]
fn the_full_field_of_view_keeps_every_beam_at_the_logs_bearings() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    // `quick` with the 270-degree scanner of the shared recordings.
    std::fs::write(
        dir.join("wide.toml"),
        "extends = \"quick\"\nname = \"quick-wide\"\n[[rig]]\nname = \"hokuyo\"\n\
         fov_deg = 269.6484375\nresolution_deg = 0.3515625\nmax_range_m = 11.0\n",
    )
    .expect("scenario file");
    let o = qftr_in(
        dir,
        &[
            "simulate",
            "--scenario",
            "wide.toml",
            "--seed",
            "4",
            "--format",
            "carmen,drow,drow-450",
            "--out",
            "d",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let d = dir.join("d");
    let m: qftr_scenarios::Manifest =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).expect("manifest"))
            .expect("manifest");
    let log = read_log(&d.join("scans.clf")).expect("scans.clf");
    let full = m.drow.iter().find(|s| !s.resampled).expect("drow");
    assert_eq!(full.stem, "drow/quick-wide-s4-hokuyo");
    assert!((full.fov_deg - 269.6484375).abs() < 1e-6 && full.centred);
    let csv = std::fs::read_to_string(d.join(&full.stem).with_extension("csv")).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), log.lasers.len());
    let mut outer = 0;
    for (line, l) in lines.iter().zip(&log.lasers) {
        let sc = &l.scan;
        // Every beam of the log, at the log's bearings.
        assert_eq!(full.layout.beams, sc.ranges.len());
        assert!((full.layout.angle_min - sc.angle_min).abs() < 1e-6);
        assert!((full.layout.angle_increment - sc.angle_increment).abs() < 1e-9);
        let v: Vec<f32> = line
            .split(',')
            .skip(2)
            .map(|x| x.parse().expect("number"))
            .collect();
        assert_eq!(v.len(), sc.ranges.len());
        for (i, (&x, &r)) in v.iter().zip(&sc.ranges).enumerate() {
            if r > 0.0 && r < sc.range_max {
                assert!((x - r).abs() < 1e-3, "beam {i}: {x} vs {r}");
                outer += usize::from(full.layout.angle(i).abs() > DROW_LAYOUT.angle(449) + 1e-9);
            } else {
                assert_eq!(x, NO_RETURN);
            }
        }
    }
    // Returns beyond DROW's 225 degrees: what `drow-450` drops and `drow` keeps.
    assert!(outer > 1000, "{outer} returns beyond 112.25 degrees");
    let small = m.drow.iter().find(|s| s.resampled).expect("drow-450");
    assert_eq!(small.stem, "drow-450/quick-wide-s4-hokuyo");
    assert!((small.fov_deg - 224.5).abs() < 1e-9);
}
