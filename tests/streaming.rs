//! `qftr detect` and `qftr track` read a CARMEN log file as a stream (line by line, printing
//! as they go); a log that comes through a pipe is read whole. Both must print the same bytes.

use crate::util::{quick_kb, shared_dir, text};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Runs `qftr <args> --log <log>` in `dir`; with `feed`, `log` is `/dev/stdin` and `feed`
/// goes down the pipe. The command must succeed.
fn run(dir: &Path, args: &[&str], log: &str, feed: Option<Vec<u8>>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_qftr"))
        .args(args)
        .args(["--log", log])
        .current_dir(dir)
        .stdin(if feed.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let feeder = feed.map(|bytes| {
        let mut stdin = child.stdin.take().unwrap();
        std::thread::spawn(move || stdin.write_all(&bytes))
    });
    let out = child.wait_with_output().unwrap();
    if let Some(f) = feeder {
        f.join().unwrap().unwrap();
    }
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    out
}

#[test]
fn a_streamed_log_detects_as_the_same_log_read_whole() {
    let dir = quick_kb();
    let log = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    let args = ["detect", "--kb", "kb.json", "--json"];
    let streamed = run(dir.path(), &args, log.to_str().unwrap(), None);
    // The same bytes through a pipe (`--log /dev/stdin`), read whole.
    let whole = run(
        dir.path(),
        &args,
        "/dev/stdin",
        Some(std::fs::read(&log).unwrap()),
    );
    let lines = String::from_utf8_lossy(&streamed.stdout).lines().count();
    assert_eq!(lines, 873, "one line per laser message");
    assert!(
        streamed.stdout == whole.stdout,
        "the streamed run printed other detections"
    );
    // A pipe whose first line is a message, not a comment: no byte of it may be lost to
    // sniffing the format (a pipe cannot be read twice).
    let messages: String = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .flat_map(|l| [l, "\n"])
        .collect();
    let piped = run(dir.path(), &args, "/dev/stdin", Some(messages.into_bytes()));
    assert!(
        streamed.stdout == piped.stdout,
        "a piped log without comments printed other detections"
    );
}

/// `qftr track` streams a CARMEN log file as `detect` does: the same JSON lines and the same
/// summary as the log read whole through a pipe.
#[test]
fn a_streamed_log_tracks_as_the_same_log_read_whole() {
    let dir = quick_kb();
    let log = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    let bytes = std::fs::read(&log).unwrap();
    for json in [true, false] {
        let mut args = vec!["track", "--kb", "kb.json"];
        if json {
            args.push("--json");
        }
        let streamed = run(dir.path(), &args, log.to_str().unwrap(), None);
        let whole = run(dir.path(), &args, "/dev/stdin", Some(bytes.clone()));
        assert!(!streamed.stdout.is_empty());
        assert!(
            streamed.stdout == whole.stdout,
            "the streamed run printed other tracks (--json {json})"
        );
    }
}
