//! `qftr gate`: the bars a CI pipeline sets on a run, the `report.json` field it reads, and the
//! verdict per bar (the JUnit report of the verdicts is [`crate::junit`]).
//!
//! A bar is a percentage (test % correct, the paper's arithmetic of Table I): a bar outside
//! 0-100 can never be met or can never fail, so it is bad input, not a gate.

use thiserror::Error;

/// Why a gate could not be evaluated (bad input: `qftr gate` exits 2).
#[derive(Debug, Error, PartialEq)]
pub enum GateError {
    /// The report is not JSON.
    #[error("{file}: line {line}, column {column}: not JSON: {reason}")]
    NotJson {
        /// The report file.
        file: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the JSON parser said.
        reason: String,
    },
    /// The report has no number where the gate reads.
    #[error("{file}: field `test.percent_correct.mean` is missing or not a number")]
    MissingField {
        /// The report file.
        file: String,
    },
    /// A bar given on the command line is not a percentage.
    #[error("{flag} must be a percentage in 0-100, got {value}")]
    BarOutOfRange {
        /// The flag (`--min-accuracy`).
        flag: String,
        /// The value given.
        value: f64,
    },
}

/// Reads `test.percent_correct.mean` from the text of a `report.json` (`file` names it in
/// errors). It may be below 0 (the paper's arithmetic: more false positives than examples);
/// a JSON number is always finite.
pub fn accuracy_from_report(text: &str, file: &str) -> Result<f64, GateError> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| GateError::NotJson {
        file: file.to_owned(),
        line: e.line(),
        column: e.column(),
        reason: e.to_string(),
    })?;
    v.pointer("/test/percent_correct/mean")
        .and_then(serde_json::Value::as_f64)
        .ok_or_else(|| GateError::MissingField {
            file: file.to_owned(),
        })
}

/// Checks that a bar given as `flag` is a percentage in 0-100 (NaN and infinities are not).
pub fn check_bar(flag: &str, value: f64) -> Result<f64, GateError> {
    if (0.0..=100.0).contains(&value) {
        Ok(value)
    } else {
        Err(GateError::BarOutOfRange {
            flag: flag.to_owned(),
            value,
        })
    }
}

/// One bar and what was measured against it.
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    /// What is gated, for people (`report.json: test % correct >= 90`).
    pub name: String,
    /// The figure the bar is on (`test % correct`).
    pub figure: String,
    /// The flag that set the bar (`--min-accuracy`).
    pub flag: String,
    /// The value measured.
    pub measured: f64,
    /// The bar: `measured` must be at least this.
    pub bar: f64,
    /// What was measured on (`report.json:`, `kb.json on `quick` (seed 1):`).
    pub what: String,
}

impl Bar {
    /// The `--min-accuracy` bar on test % correct of `what`.
    pub fn min_accuracy(what: &str, measured: f64, bar: f64) -> Self {
        Self {
            name: format!("{what} test % correct >= {bar}"),
            figure: "test % correct".into(),
            flag: "--min-accuracy".into(),
            measured,
            bar,
            what: what.to_owned(),
        }
    }

    /// Whether the bar is met (`measured >= bar`).
    pub fn passed(&self) -> bool {
        self.measured >= self.bar
    }

    /// The sentence the gate prints: by how much the bar was met or missed.
    pub fn sentence(&self) -> String {
        let (what, figure, m, bar) = (&self.what, &self.figure, self.measured, self.bar);
        if self.passed() {
            format!(
                "gate passed: {what} {figure} {m:.2} meets the bar {bar:.2} (by {:.2} points)",
                m - bar
            )
        } else {
            format!(
                "gate failed: {what} {figure} {m:.2} is {:.2} points below the bar {bar:.2}",
                bar - m
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_outside_0_to_100_are_bad_input() {
        for v in [-0.01, 100.01, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = check_bar("--min-accuracy", v).unwrap_err().to_string();
            assert!(e.contains("--min-accuracy") && e.contains("0-100"), "{e}");
        }
        for v in [0.0, 50.0, 100.0] {
            assert_eq!(check_bar("--min-accuracy", v), Ok(v));
        }
    }

    #[test]
    fn the_report_field_is_read_or_named() {
        let ok = r#"{"test": {"percent_correct": {"mean": 87.5, "sd": 1}}}"#;
        assert_eq!(accuracy_from_report(ok, "r.json"), Ok(87.5));
        // More false positives than examples: below 0, still a figure to gate on.
        let low = r#"{"test": {"percent_correct": {"mean": -12.5}}}"#;
        assert_eq!(accuracy_from_report(low, "r.json"), Ok(-12.5));
        let cases = [
            ("{", "r.json: line 1, column 1: not JSON"),
            (r#"{"test": {}}"#, "`test.percent_correct.mean` is missing"),
            (
                r#"{"test": {"percent_correct": {"mean": "87"}}}"#,
                "is missing or not a number",
            ),
        ];
        for (text, want) in cases {
            let e = accuracy_from_report(text, "r.json")
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("r.json:") && e.contains(want),
                "{text} => {e}"
            );
        }
    }

    #[test]
    fn the_sentence_says_by_how_much() {
        let pass = Bar::min_accuracy("r.json:", 91.25, 90.0);
        assert!(pass.passed());
        assert_eq!(
            pass.sentence(),
            "gate passed: r.json: test % correct 91.25 meets the bar 90.00 (by 1.25 points)"
        );
        let fail = Bar::min_accuracy("r.json:", 88.0, 90.0);
        assert!(!fail.passed());
        assert_eq!(
            fail.sentence(),
            "gate failed: r.json: test % correct 88.00 is 2.00 points below the bar 90.00"
        );
    }
}
