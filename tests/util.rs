//! The shared harness of the end-to-end tests.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs the `qftr` binary with `args` in `dir` (stdin closed) and returns its output.
pub fn qftr_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("qftr binary runs")
}

/// Runs the `qftr` binary with `args` in a fresh temporary folder.
pub fn qftr(args: &[&str]) -> (tempfile::TempDir, Output) {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = qftr_in(dir.path(), args);
    (dir, out)
}

/// A fresh temporary folder holding `kb.json`, learned on the built-in `quick` (a second of
/// training: for tests that need some knowledge base, not a good one).
pub fn quick_kb() -> tempfile::TempDir {
    let (dir, o) = qftr(&[
        "train",
        "--scenario",
        "quick",
        "--out",
        "kb.json",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    dir
}

/// Path of the shared folder (`../shared` beside the checkout).
pub fn shared_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared")
}

/// A command's exit status, stdout and stderr, for assertion messages (and to search in).
pub fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The shared ROS bag (`leigh-moving-1`), unzipped once per test run with the zip crate into a
/// temporary folder that lives as long as the test binary.
pub fn shared_bag() -> &'static Path {
    static BAG: std::sync::OnceLock<(tempfile::TempDir, std::path::PathBuf)> =
        std::sync::OnceLock::new();
    let (_, p) = BAG.get_or_init(|| {
        let zip = shared_dir().join("data/real/leigh-moving-1/general_tracking_moving_1.bag.zip");
        let dir = tempfile::tempdir().expect("tmp");
        let f = std::fs::File::open(&zip).expect("the shared bag's zip");
        zip::ZipArchive::new(f)
            .and_then(|mut a| a.extract(dir.path()))
            .expect("unzip the shared bag");
        let p = dir.path().join("general_tracking_moving_1.bag");
        (dir, p)
    });
    p
}

/// GA seeds of the real-log gates: their figures are means over these knowledge bases of the
/// built-in `wheelchair` (one seed alone swings by 0.03 in F1 and 15 points of MOTA).
pub const GATE_SEEDS: [u64; 3] = [1, 2, 3];

/// Knowledge bases learned on `scenarios` (each `--scenario`, a built-in name or a file of
/// the repository) for [`GATE_SEEDS`], trained once per test run into `cache` and copied to
/// `dir/kb1.json`, `dir/kb2.json`, ...; GA seed 1's also to `dir/kb.json`. Returns the file
/// names, in seed order.
fn trained_kbs(
    cache: &'static std::sync::OnceLock<tempfile::TempDir>,
    scenarios: &[&str],
    dir: &Path,
) -> Vec<String> {
    let keep = cache.get_or_init(|| {
        let tmp = tempfile::tempdir().expect("temp dir");
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for seed in GATE_SEEDS {
            let (out, seed) = (format!("kb{seed}.json"), seed.to_string());
            let mut args = vec!["train".to_owned()];
            for s in scenarios {
                let file = root.join(s);
                let s = if file.is_file() {
                    file.display().to_string()
                } else {
                    s.to_string()
                };
                args.extend(["--scenario".to_owned(), s]);
            }
            args.extend(["--seed", &seed, "--out", &out, "--quiet"].map(str::to_owned));
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = qftr_in(tmp.path(), &args);
            assert!(o.status.success(), "train: {}", text(&o));
        }
        tmp
    });
    let names: Vec<String> = GATE_SEEDS.iter().map(|s| format!("kb{s}.json")).collect();
    for n in &names {
        std::fs::copy(keep.path().join(n), dir.join(n)).expect("copy a knowledge base");
    }
    std::fs::copy(keep.path().join(&names[0]), dir.join("kb.json")).expect("copy kb.json");
    names
}

/// The knowledge bases of the built-in `wheelchair` scenario for [`GATE_SEEDS`] (see
/// [`trained_kbs`]).
pub fn wheelchair_kbs(dir: &Path) -> Vec<String> {
    static KBS: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    trained_kbs(&KBS, &["wheelchair"], dir)
}

/// The wheelchair as one robot that drives and stands: knowledge bases learned on
/// `scenarios/files/wheelchair-robot.toml` and `wheelchair-robot-still.toml` together, with a
/// model for the still robot (see [`trained_kbs`]).
pub fn wheelchair_robot_kbs(dir: &Path) -> Vec<String> {
    static KBS: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    trained_kbs(
        &KBS,
        &[
            "scenarios/files/wheelchair-robot.toml",
            "scenarios/files/wheelchair-robot-still.toml",
        ],
        dir,
    )
}

/// The knowledge base of the built-in `wheelchair` scenario, GA seed 1, trained once per test
/// run (with [`wheelchair_kbs`]) and copied to `dir/kb.json`.
pub fn wheelchair_kb(dir: &Path) {
    wheelchair_kbs(dir);
}
