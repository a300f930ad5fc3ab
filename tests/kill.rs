//! Crash consistency: `qftr simulate`, `qftr paper` and `qftr sweep` killed with SIGKILL at
//! seeded-random moments. After every kill the output folder holds the old complete output
//! (exactly its bytes) or, where there was none, nothing; or the new complete output (the
//! reference run's bytes apart from wall-time fields) when the kill came after the commit.
//! Never a partial file, never a mix of old and new files, never a visible temporary; and the
//! rerun succeeds with the reference's bytes and removes the killed runs' hidden leftovers.

use crate::outputs::{SplitMix, differing, hidden, snapshot, stripped};
use crate::util::text;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `qftr args` in `dir` to its end; returns how long it took.
fn run(dir: &Path, args: &[String]) -> Duration {
    let t = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("qftr runs");
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o));
    t.elapsed()
}

/// What a killed run left.
#[derive(Debug, Default)]
struct Outcomes {
    old: usize,
    nothing: usize,
    new: usize,
}

/// `old_args` and `new_args` write the folder `out` (their last two arguments are
/// `--out out`) with different results. Kills `new_args` `kills` times at random moments
/// within the duration of a run and checks the folder after each.
fn kill_at_random_moments(
    what: &str,
    old_args: &[&str],
    new_args: &[&str],
    kills: usize,
    seed: u64,
) -> Outcomes {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let with_out = |args: &[&str], out: &str| -> Vec<String> {
        args.iter()
            .map(|s| s.to_string())
            .chain(["--out".to_string(), out.to_string()])
            .collect()
    };
    let new = with_out(new_args, "out");
    // The reference: the new run, complete.
    let mut took = run(dir, &with_out(new_args, "reference"));
    let reference = stripped(&snapshot(&dir.join("reference")));
    assert!(!reference.is_empty());
    let mut rng = SplitMix(seed);
    let mut seen = Outcomes::default();
    for i in 0..kills {
        // Half the kills find the old output in place, half find no folder.
        let had_old = i % 2 == 0;
        let _ = std::fs::remove_dir_all(dir.join("out"));
        if had_old {
            // The old run takes about as long as the new one, under today's load.
            took = run(dir, &with_out(old_args, "out"));
        }
        let before = had_old.then(|| snapshot(&dir.join("out")));
        assert!(
            before.as_ref().is_none_or(|b| stripped(b) != reference),
            "{what}: the old and new runs must differ for the test to mean anything"
        );
        // Half the moments anywhere in the run, half in its last 30 % (and a little past
        // it), where the files are written and put in place.
        let u = rng.unit();
        let at = took.mul_f64(if i % 4 < 2 { u } else { 0.7 + 0.35 * u });
        let mut child = Command::new(env!("CARGO_BIN_EXE_qftr"))
            .args(&new)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("qftr starts");
        std::thread::sleep(at);
        // SIGKILL: no destructor, no handler runs.
        let _ = child.kill();
        child.wait().unwrap();
        let visible: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect();
        assert!(
            visible.iter().all(|n| n == "out" || n == "reference"),
            "{what}: kill {i} at {at:?} left a visible temporary: {visible:?}"
        );
        // Hidden leftovers are the killed run's staging folder or temporaries, by name.
        for h in hidden(dir) {
            assert!(
                h.starts_with(".out.partial-") || h.starts_with(".out.tmp-"),
                "{what}: unexpected {h}"
            );
        }
        let out = dir.join("out");
        if !out.exists() {
            assert!(
                !had_old,
                "{what}: kill {i} at {at:?} removed the old output"
            );
            seen.nothing += 1;
            continue;
        }
        let now = snapshot(&out);
        if before.as_ref() == Some(&now) {
            seen.old += 1;
            continue;
        }
        let now = stripped(&now);
        assert!(
            now == reference,
            "{what}: kill {i} at {at:?} (old output before: {had_old}) left neither the old \
             output nor the new one; files differing from the new: {:?}",
            differing(&now, &reference)
        );
        seen.new += 1;
    }
    // A rerun succeeds with the reference's bytes and clears the leftovers.
    run(dir, &new);
    let now = stripped(&snapshot(&dir.join("out")));
    assert!(
        now == reference,
        "{what}: the rerun differs: {:?}",
        differing(&now, &reference)
    );
    assert_eq!(hidden(dir), Vec::<String>::new(), "{what}: leftovers stay");
    eprintln!(
        "{what}: {kills} kills within {took:?}: {} left the old output, {} nothing, {} the complete new output",
        seen.old, seen.nothing, seen.new
    );
    seen
}

#[test]
fn a_killed_simulate_leaves_the_old_dataset_or_nothing() {
    let args = |seed: &'static str| {
        vec![
            "simulate",
            "--scenario",
            "quick",
            "--seed",
            seed,
            "--format",
            "carmen,drow,mcap",
            "--quiet",
        ]
    };
    kill_at_random_moments("simulate", &args("1"), &args("2"), 8, 11);
}

#[test]
fn a_killed_paper_leaves_the_old_report_or_nothing() {
    let args = |seed: &'static str| {
        vec![
            "paper",
            "--quick",
            "--seed",
            seed,
            "--no-fresh-seed",
            "--quiet",
        ]
    };
    kill_at_random_moments("paper", &args("1"), &args("2"), 8, 12);
}

#[test]
fn a_killed_sweep_leaves_the_old_sweep_or_nothing() {
    let args = |people: &'static str| {
        vec![
            "sweep",
            "--quick",
            "--people",
            people,
            "--group-size",
            "1",
            "--seeds",
            "1",
            "--max-iterations",
            "5",
            "--quiet",
        ]
    };
    kill_at_random_moments("sweep", &args("2"), &args("3"), 8, 13);
}
