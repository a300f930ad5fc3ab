//! End-to-end tests of `qftr render`: a PNG of the scene at an instant, with detections when
//! given a knowledge base, and bad input that exits 2 naming the flag.

use crate::util::{qftr_in, text};

fn is_png(p: &std::path::Path) -> bool {
    std::fs::read(p).is_ok_and(|b| b.len() > 5000 && b.starts_with(b"\x89PNG"))
}

#[test]
fn render_draws_the_scene_and_the_detections() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = qftr_in(
        dir,
        &[
            "render",
            "--scenario",
            "quick",
            "--at",
            "4",
            "--out",
            "a.png",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(is_png(&dir.join("a.png")));
    assert!(
        text(&o).contains("`quick` (seed 1) at 4.00 s:"),
        "{}",
        text(&o)
    );
    let o = qftr_in(
        dir,
        &[
            "train",
            "--scenario",
            "quick",
            "--out",
            "kb.json",
            "--quiet",
            "--max-iterations",
            "10",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = qftr_in(
        dir,
        &[
            "render",
            "--scenario",
            "quick",
            "--at",
            "6",
            "--kb",
            "kb.json",
            "--out",
            "b.png",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(is_png(&dir.join("b.png")));
    assert!(
        text(&o).contains(" detections; wrote b.png"),
        "{}",
        text(&o)
    );
    // Same scenario, seed and time: the same picture.
    let o = qftr_in(
        dir,
        &[
            "render",
            "--scenario",
            "quick",
            "--at",
            "4",
            "--out",
            "c.png",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(
        std::fs::read(dir.join("a.png")).unwrap(),
        std::fs::read(dir.join("c.png")).unwrap()
    );
}

#[test]
fn bad_render_input_exits_2_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    for (args, names) in [
        (
            vec!["--scenario", "quick", "--at", "-1", "--out", "x.png"],
            "--at",
        ),
        (
            vec!["--scenario", "quick", "--at", "1e9", "--out", "x.png"],
            "--at",
        ),
        (
            vec!["--scenario", "quick", "--at", "1", "--out", "x.txt"],
            "--out",
        ),
        (
            vec!["--scenario", "nowhere", "--at", "1", "--out", "x.png"],
            "nowhere",
        ),
        (
            vec![
                "--scenario",
                "quick",
                "--at",
                "1",
                "--out",
                "x.png",
                "--kb",
                "missing.json",
            ],
            "missing.json",
        ),
    ] {
        let all: Vec<&str> = std::iter::once("render")
            .chain(args.iter().copied())
            .collect();
        let o = qftr_in(tmp.path(), &all);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", text(&o));
        assert!(text(&o).contains(names), "{all:?}: {}", text(&o));
    }
    assert!(!tmp.path().join("x.png").exists());
}
