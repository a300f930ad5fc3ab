//! Sweeps as a cluster runs them: the shards of `examples/cluster/run-shard.sh` (the script the
//! Slurm array and the Kubernetes Indexed Job call) as concurrent processes writing one shared
//! folder, then `examples/cluster/merge.sh`. The merge must be the unsharded run's bytes; a
//! shard killed mid-run is rerun alone and the merge is unchanged.

use crate::outputs::{SplitMix, differing, snapshot};
use crate::util::{qftr_in, text};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Instant;

const SHARDS: usize = 3;
/// 3 cells x 2 seeds: 6 jobs, 2 a shard.
const GRID: &str = "--quick --people 2,3,4 --group-size 1 --seeds 2 --max-iterations 5";

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/cluster")
        .join(name)
}

/// `bash examples/cluster/NAME args` with the cluster's environment, one rayon thread (a node).
fn cluster_command(dir: &Path, name: &str, args: &[String]) -> Command {
    let mut c = Command::new("bash");
    c.arg(script(name))
        .args(args)
        .env("QFTR", env!("CARGO_BIN_EXE_qftr"))
        .env("SHARDS", SHARDS.to_string())
        .env("OUT", dir.join("shared"))
        .env("SWEEP_ARGS", GRID)
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn shard(dir: &Path, index: usize) -> Child {
    cluster_command(dir, "run-shard.sh", &[index.to_string()])
        .spawn()
        .expect("bash runs")
}

fn merge(dir: &Path) -> Output {
    cluster_command(dir, "merge.sh", &[]).output().unwrap()
}

/// The unsharded sweep's folder.
fn whole(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut args = vec!["sweep"];
    args.extend(GRID.split(' '));
    args.extend(["--quiet", "--out", "whole"]);
    let o = qftr_in(dir, &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let w = snapshot(&dir.join("whole"));
    assert_eq!(
        w.keys().collect::<Vec<_>>(),
        ["sweep-f1.png", "sweep.csv", "sweep.json"]
    );
    w
}

fn merged(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    snapshot(&dir.join("shared/merged"))
}

#[test]
fn concurrent_shards_merge_into_the_unsharded_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let reference = whole(dir);
    // Every shard at once, as the job array starts them.
    let children: Vec<Child> = (0..SHARDS).map(|i| shard(dir, i)).collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let o = merge(dir);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let m = merged(dir);
    // Byte for byte: sweep files have no wall-time fields.
    assert!(m == reference, "differ: {:?}", differing(&m, &reference));
    // A resubmitted array skips the finished shards.
    let o = shard(dir, 1).wait_with_output().unwrap();
    assert!(text(&o).contains("shard 2/3: already done"), "{}", text(&o));
}

#[test]
fn a_killed_shard_is_rerun_alone_and_the_merge_is_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let reference = whole(dir);
    // How long one shard takes alone.
    let t = Instant::now();
    let o = shard(dir, 0).wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let one = t.elapsed();
    std::fs::remove_dir_all(dir.join("shared")).unwrap();

    let mut rng = SplitMix(15);
    let mut children: Vec<Child> = (0..SHARDS).map(|i| shard(dir, i)).collect();
    // Shard 2 dies (SIGKILL, as at a node failure) within the first half of its run.
    std::thread::sleep(one.mul_f64(0.05 + 0.45 * rng.unit()));
    let victim = &mut children[1];
    let still_running = victim.try_wait().unwrap().is_none();
    let _ = victim.kill();
    for c in children {
        let _ = c.wait_with_output().unwrap();
    }
    if still_running {
        // No half-written part: the folder is absent (its staging folder is hidden).
        assert!(!dir.join("shared/part-2").exists());
        // The merge names the missing shard.
        let o = merge(dir);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("part-2"), "{}", text(&o));
        assert!(!dir.join("shared/merged").exists());
        // Only the shards that exist: refused as incomplete, not merged into a smaller sweep.
        let o = qftr_in(
            dir,
            &[
                "merge",
                "shared/part-1",
                "shared/part-3",
                "--out",
                "partial",
            ],
        );
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("2/3 missing"), "{}", text(&o));
    } else {
        eprintln!("shard 2 had finished before the kill ({one:?} alone): nothing to rerun");
    }
    let parts_before: Vec<_> = [1, 3]
        .iter()
        .map(|k| snapshot(&dir.join(format!("shared/part-{k}"))))
        .collect();
    // Rerun shard 2 alone; the others are not touched.
    let o = shard(dir, 1).wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let parts_after: Vec<_> = [1, 3]
        .iter()
        .map(|k| snapshot(&dir.join(format!("shared/part-{k}"))))
        .collect();
    assert_eq!(parts_before, parts_after);
    let o = merge(dir);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let m = merged(dir);
    assert!(m == reference, "differ: {:?}", differing(&m, &reference));
    // Nothing of the killed run is left in the shared folder.
    assert_eq!(
        crate::outputs::hidden(&dir.join("shared")),
        Vec::<String>::new()
    );
}
