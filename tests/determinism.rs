//! Same inputs, same bytes, whatever the number of threads: `qftr paper`, `qftr sweep` and
//! `qftr simulate` with 1, 2 and 4 rayon threads (`RAYON_NUM_THREADS`) write the same files,
//! apart from the documented wall-time fields (`tests/outputs.rs`).

use crate::outputs::{differing, snapshot, stripped};
use crate::util::text;
use std::path::Path;
use std::process::Command;

/// Runs `qftr args --out out-T` with `T` threads for T = 1, 2, 4 and checks the three folders
/// hold the same files with the same bytes (apart from wall times).
fn same_bytes_on_1_2_4_threads(what: &str, args: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let mut first: Option<(String, std::collections::BTreeMap<String, Vec<u8>>)> = None;
    for threads in ["1", "2", "4"] {
        let out = format!("out-{threads}");
        let o = Command::new(env!("CARGO_BIN_EXE_qftr"))
            .args(args)
            .args(["--out", &out])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(tmp.path())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{what}: {}", text(&o));
        let snap = stripped(&snapshot(&Path::new(tmp.path()).join(&out)));
        assert!(snap.len() >= 3, "{what}: {:?}", snap.keys());
        match &first {
            None => first = Some((out, snap)),
            Some((name, reference)) => assert!(
                &snap == reference,
                "{what}: {out} differs from {name} in {:?}",
                differing(&snap, reference)
            ),
        }
    }
}

#[test]
fn paper_writes_the_same_bytes_on_1_2_and_4_threads() {
    // Every protocol: shuffled and blocked folds, fresh scenes.
    same_bytes_on_1_2_4_threads(
        "paper",
        &[
            "paper",
            "--quick",
            "--seed",
            "4",
            "--fresh-scenes",
            "2",
            "--quiet",
        ],
    );
}

#[test]
fn sweep_writes_the_same_bytes_on_1_2_and_4_threads() {
    same_bytes_on_1_2_4_threads(
        "sweep",
        &[
            "sweep",
            "--quick",
            "--people",
            "2,4",
            "--group-size",
            "1",
            "--seeds",
            "2",
            "--max-iterations",
            "5",
            "--quiet",
        ],
    );
}

#[test]
fn simulate_writes_the_same_bytes_on_1_2_and_4_threads() {
    same_bytes_on_1_2_4_threads(
        "simulate",
        &[
            "simulate",
            "--scenario",
            "quick",
            "--seed",
            "5",
            "--format",
            "carmen,drow,drow-450,mcap",
            "--quiet",
        ],
    );
}
