//! `qftr gate --junit FILE` (issue 15): the verdict as a JUnit XML report that CI systems
//! display, read back with a real XML reader against the JUnit schema's shape; a bar outside
//! 0-100 is bad input (exit 2, naming the flag) and writes nothing.

use crate::util::{qftr_in, text};

/// A report holding just the field the gate reads.
fn report(dir: &std::path::Path, percent: f64) {
    std::fs::write(
        dir.join("report.json"),
        format!(r#"{{"test": {{"percent_correct": {{"mean": {percent}, "sd": 1.0}}}}}}"#),
    )
    .unwrap();
}

/// Parses a JUnit file and checks the schema's shape: `<testsuites>` of one `<testsuite>`
/// whose `tests` / `failures` / `errors` / `skipped` counts match its `<testcase>`s, each
/// with `classname`, `name` and `time`. Returns each case's `(name, failure message, text)`.
fn junit_cases(xml: &str) -> Vec<(String, Option<(String, String)>)> {
    let doc = roxmltree::Document::parse(xml).expect("the JUnit report is XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    let suites: Vec<_> = root.children().filter(|n| n.is_element()).collect();
    assert_eq!(suites.len(), 1);
    let suite = suites[0];
    assert_eq!(suite.tag_name().name(), "testsuite");
    let cases: Vec<_> = suite.children().filter(|n| n.is_element()).collect();
    let count = |a: &str| -> usize { suite.attribute(a).unwrap().parse().unwrap() };
    assert_eq!(count("tests"), cases.len());
    assert_eq!(count("errors"), 0);
    assert_eq!(count("skipped"), 0);
    assert!(suite.attribute("name").is_some() && suite.attribute("time").is_some());
    let mut failures = 0;
    let out: Vec<_> = cases
        .iter()
        .map(|c| {
            assert_eq!(c.tag_name().name(), "testcase");
            for a in ["classname", "name", "time"] {
                assert!(c.attribute(a).is_some(), "testcase without `{a}`");
            }
            let failure = c.children().find(|n| n.has_tag_name("failure")).map(|f| {
                failures += 1;
                (
                    f.attribute("message").unwrap().to_string(),
                    f.text().unwrap_or("").to_string(),
                )
            });
            (c.attribute("name").unwrap().to_string(), failure)
        })
        .collect();
    assert_eq!(count("failures"), failures);
    assert_eq!(root.attribute("failures").unwrap(), failures.to_string());
    out
}

#[test]
fn gate_writes_a_junit_report_with_a_testcase_per_bar() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    report(d, 96.5);
    let args = |bar: &'static str, out: &'static str| {
        [
            "gate",
            "--report",
            "report.json",
            "--min-accuracy",
            bar,
            "--junit",
            out,
        ]
    };
    // Missed: exit 1, and the failure carries the measured value and the bar.
    let o = qftr_in(d, &args("99.9", "ci/junit-fail.xml"));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let xml = std::fs::read_to_string(d.join("ci/junit-fail.xml")).expect("written on failure");
    let cases = junit_cases(&xml);
    assert_eq!(cases.len(), 1);
    assert!(cases[0].0.contains("report.json") && cases[0].0.contains(">= 99.9"));
    let (message, body) = cases[0].1.clone().expect("a failure");
    assert!(message.contains("96.50") && message.contains("3.40 points below the bar 99.90"));
    assert!(body.contains("measured test % correct: 96.5") && body.contains("99.9"));
    // Met: exit 0, a case without failure.
    let o = qftr_in(d, &args("50", "ci/junit-pass.xml"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let cases = junit_cases(&std::fs::read_to_string(d.join("ci/junit-pass.xml")).unwrap());
    assert_eq!(cases.len(), 1);
    assert!(cases[0].1.is_none());
    // Written by temp file and rename: nothing else is left in the folder.
    let mut left: Vec<_> = std::fs::read_dir(d.join("ci"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(left, ["junit-fail.xml", "junit-pass.xml"]);
}

#[test]
fn a_bar_outside_0_to_100_is_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    report(d, 96.5);
    for bar in ["-1", "100.5", "1e9", "NaN", "inf"] {
        let o = qftr_in(
            d,
            &[
                "gate",
                "--report",
                "report.json",
                "--min-accuracy",
                bar,
                "--junit",
                "j.xml",
            ],
        );
        assert_eq!(o.status.code(), Some(2), "{bar}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--min-accuracy") && err.contains("0-100"),
            "{bar}: {err}"
        );
        assert!(!d.join("j.xml").exists(), "{bar}: a report was written");
    }
    for bar in ["0", "100"] {
        let o = qftr_in(
            d,
            &["gate", "--report", "report.json", "--min-accuracy", bar],
        );
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{bar}: {}",
            text(&o)
        );
    }
}

#[test]
fn an_unwritable_junit_path_is_an_error_not_a_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    report(d, 96.5);
    std::fs::create_dir(d.join("taken.xml")).unwrap();
    let o = qftr_in(
        d,
        &[
            "gate",
            "--report",
            "report.json",
            "--min-accuracy",
            "50",
            "--junit",
            "taken.xml",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot write") && err.contains("taken.xml"),
        "{err}"
    );
}
