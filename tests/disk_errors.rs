//! Outputs that cannot be written: a full disk (a tiny tmpfs, mounted in a private user and
//! mount namespace with `unshare`, where the system allows it) and an unwritable folder give a
//! clear error (exit 1, naming the file and saying why) and leave nothing half-written: the
//! old output stays whole, and no partial file or staging folder remains.

use crate::util::text;
use std::process::Command;

/// Runs `script` in bash inside a new user and mount namespace (root there, so it may mount a
/// tmpfs), with `QFTR` set; `None` where the system forbids such namespaces.
fn in_namespace(dir: &std::path::Path, script: &str) -> Option<String> {
    let probe = Command::new("unshare").args(["-rm", "true"]).output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: this system does not let a test mount a tmpfs (unshare -rm)");
        return None;
    }
    let o = Command::new("unshare")
        .args(["-rm", "bash", "-c", script])
        .env("QFTR", env!("CARGO_BIN_EXE_qftr"))
        .current_dir(dir)
        .output()
        .unwrap();
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "the script failed: {out}");
    Some(out)
}

#[test]
fn a_full_disk_is_a_clear_error_and_leaves_the_old_output_whole() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("disk")).unwrap();
    // On an 8 MB disk: an old dataset and an old sweep, then the disk is filled and both are
    // written again; then a paper report into the full disk.
    let script = r#"
set -u
mount -t tmpfs -o size=8m none disk || exit 3
sum() { find "$1" -type f | sort | xargs cat | cksum; }
"$QFTR" simulate --scenario quick --seed 1 --out disk/d --quiet > /dev/null || exit 4
"$QFTR" sweep --quick --people 2 --group-size 1 --seeds 1 --max-iterations 2 --quiet --out disk/s > /dev/null || exit 5
before_d=$(sum disk/d); before_s=$(sum disk/s)
dd if=/dev/zero of=disk/filler bs=4k 2> /dev/null
"$QFTR" simulate --scenario quick --seed 2 --out disk/d --quiet; echo "simulate exit $?"
"$QFTR" sweep --quick --people 3 --group-size 1 --seeds 1 --max-iterations 2 --quiet --out disk/s; echo "sweep exit $?"
"$QFTR" paper --quick --no-fresh-seed --no-blocked --quiet --out disk/p; echo "paper exit $?"
[ "$before_d" = "$(sum disk/d)" ] && echo "old dataset whole"
[ "$before_s" = "$(sum disk/s)" ] && echo "old sweep whole"
echo "left: $(ls -A disk | tr '\n' ' ')"
"#;
    let Some(out) = in_namespace(tmp.path(), script) else {
        return;
    };
    for what in ["simulate", "sweep", "paper"] {
        assert!(out.contains(&format!("{what} exit 1")), "{what}: {out}");
    }
    assert!(out.contains("No space left on device"), "{out}");
    // The error names what the user asked for, not the hidden staging folder.
    assert!(out.contains("writing disk/d/"), "{out}");
    assert!(out.contains("old dataset whole"), "{out}");
    assert!(out.contains("old sweep whole"), "{out}");
    // Only the old outputs and the filler: no staging folder, no temporary, no `p`.
    assert!(out.contains("left: d filler s \n"), "{out}");
    assert!(!out.contains("panicked"), "{out}");
}

#[test]
fn an_unwritable_folder_is_a_clear_error_and_nothing_is_written() {
    // A folder under a regular file can never be created (for root too).
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plain"), "x").unwrap();
    let run = |args: &[&str]| {
        let o = crate::util::qftr_in(dir.path(), args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(text(&o).contains("plain/out"), "{args:?}: {}", text(&o));
        assert!(!text(&o).contains("panicked"), "{}", text(&o));
    };
    run(&[
        "simulate",
        "--scenario",
        "quick",
        "--out",
        "plain/out",
        "--quiet",
    ]);
    run(&[
        "paper",
        "--quick",
        "--no-fresh-seed",
        "--out",
        "plain/out",
        "--quiet",
    ]);
    run(&[
        "sweep",
        "--quick",
        "--people",
        "2",
        "--group-size",
        "1",
        "--seeds",
        "1",
        "--out",
        "plain/out",
        "--quiet",
    ]);
    // `/proc` takes no new folders, even from root.
    if cfg!(target_os = "linux") {
        let o = crate::util::qftr_in(
            dir.path(),
            &[
                "simulate",
                "--scenario",
                "quick",
                "--out",
                "/proc/qftr-out",
                "--quiet",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains("/proc"), "{}", text(&o));
    }
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["plain"]);
}

#[test]
fn detections_to_a_full_stdout_are_an_error() {
    let dir = crate::util::quick_kb();
    let log = crate::util::shared_dir().join("data/real/leigh-moving-1/scans.clf");
    // Opened, never created: where there is no /dev/full the test has nothing to say.
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return;
    };
    let o = Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args(["detect", "--kb", "kb.json", "--json", "--log"])
        .arg(&log)
        .current_dir(dir.path())
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("No space left on device"), "{}", text(&o));
}

#[test]
fn any_output_to_a_full_stdout_is_an_error_not_a_panic() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    for args in [
        &["scenarios"][..],
        &["scenarios", "--keys"],
        &[
            "simulate",
            "--scenario",
            "quick",
            "--out",
            "d",
            "--quiet",
            "--json",
        ],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_qftr"))
            .args(args)
            .current_dir(tmp.path())
            .stdout(full.try_clone().unwrap())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        let t = text(&o);
        assert!(
            t.contains("cannot write the output to stdout: No space left"),
            "{t}"
        );
        assert!(!t.contains("panicked"), "{t}");
    }
}
