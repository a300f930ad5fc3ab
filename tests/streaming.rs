//! `qftr detect` reads a CARMEN log file as a stream (line by line, printing as it goes); a
//! log that comes through a pipe is read whole. Both must print the same bytes.

use crate::util::{qftr, shared_dir, text};
use std::io::Write;
use std::process::{Command, Stdio};

#[test]
fn a_streamed_log_detects_as_the_same_log_read_whole() {
    let (dir, o) = qftr(&[
        "train",
        "--scenario",
        "quick",
        "--out",
        "kb.json",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let log = shared_dir().join("data/real/leigh-moving-1/scans.clf");
    let detect = |path: &str, stdin: Stdio| {
        Command::new(env!("CARGO_BIN_EXE_qftr"))
            .args(["detect", "--kb", "kb.json", "--json", "--log", path])
            .current_dir(dir.path())
            .stdin(stdin)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let streamed = detect(log.to_str().unwrap(), Stdio::null())
        .wait_with_output()
        .unwrap();
    assert_eq!(streamed.status.code(), Some(0), "{}", text(&streamed));
    // The same bytes through a pipe (`--log /dev/stdin`), read whole.
    let mut child = detect("/dev/stdin", Stdio::piped());
    let bytes = std::fs::read(&log).unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || stdin.write_all(&bytes));
    let whole = child.wait_with_output().unwrap();
    feeder.join().unwrap().unwrap();
    assert_eq!(whole.status.code(), Some(0), "{}", text(&whole));
    let lines = String::from_utf8_lossy(&streamed.stdout).lines().count();
    assert_eq!(lines, 873, "one line per laser message");
    assert!(
        streamed.stdout == whole.stdout,
        "the streamed run printed other detections"
    );
    // A pipe whose first line is a message, not a comment: no byte of it may be lost to
    // sniffing the format (a pipe cannot be read twice).
    let mut child = detect("/dev/stdin", Stdio::piped());
    let messages: String = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .flat_map(|l| [l, "\n"])
        .collect();
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || stdin.write_all(messages.as_bytes()));
    let piped = child.wait_with_output().unwrap();
    feeder.join().unwrap().unwrap();
    assert_eq!(piped.status.code(), Some(0), "{}", text(&piped));
    assert!(
        streamed.stdout == piped.stdout,
        "a piped log without comments printed other detections"
    );
}
