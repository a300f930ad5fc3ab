//! JUnit XML reports of `qftr gate` (`--junit FILE`), the format CI systems (GitLab, Jenkins,
//! GitHub test reporters, Azure Pipelines) display as test results.
//!
//! The shape follows the JUnit schema as Ant's `junitreport` and Maven Surefire write it:
//! `<testsuites>` holding one `<testsuite name tests failures errors skipped time>`, one
//! `<testcase classname name time>` per bar, and in a case whose bar was missed a
//! `<failure message type>` whose message is the gate's sentence and whose text gives the
//! measured value and the bar. Passing cases carry the same two figures in `<system-out>`.
//! No timestamp or host name: the same verdicts give the same bytes.
//!
//! Text is escaped for XML 1.0: markup characters become entities, line breaks and tabs in
//! attributes become character references (so a reader gives them back), and characters XML
//! cannot hold at all (control characters other than tab and line breaks) become U+FFFD.

use crate::gate::Bar;
use std::fmt::Write as _;

/// `s` as XML 1.0 can hold it: characters XML forbids (C0 controls other than tab, line feed
/// and carriage return) replaced by U+FFFD. A reader of [`to_xml`]'s output gives this back.
pub fn xml_text(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '\t' | '\n' | '\r' => c,
            c if (c as u32) < 0x20 => '\u{FFFD}',
            '\u{FFFE}' | '\u{FFFF}' => '\u{FFFD}',
            c => c,
        })
        .collect()
}

/// Escapes `s` for an attribute value or element text.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in xml_text(s).chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // References, not the characters: a reader normalises raw line breaks in
            // attributes to spaces and a raw CR in text to LF.
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML of one suite named `suite` with a test case per bar.
pub fn to_xml(suite: &str, bars: &[Bar]) -> String {
    let failures = bars.iter().filter(|b| !b.passed()).count();
    let suite = escape(suite);
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let counts = format!(
        "tests=\"{}\" failures=\"{failures}\" errors=\"0\"",
        bars.len()
    );
    let _ = writeln!(x, "<testsuites name=\"{suite}\" {counts} time=\"0\">");
    let _ = writeln!(
        x,
        "  <testsuite name=\"{suite}\" {counts} skipped=\"0\" time=\"0\">"
    );
    for b in bars {
        let figures = format!(
            "measured {}: {}\nbar ({}): {}\n",
            b.figure, b.measured, b.flag, b.bar
        );
        let _ = write!(
            x,
            "    <testcase classname=\"qftr.gate\" name=\"{}\" time=\"0\"",
            escape(&b.name)
        );
        if b.passed() {
            let _ = writeln!(x, ">\n      <system-out>{}</system-out>", escape(&figures));
        } else {
            let _ = writeln!(
                x,
                ">\n      <failure message=\"{}\" type=\"gate not met\">{}</failure>",
                escape(&b.sentence()),
                escape(&figures)
            );
        }
        let _ = writeln!(x, "    </testcase>");
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

/// Writes [`to_xml`] to `path` atomically (temporary file in the same folder, then rename).
pub fn write(
    path: &std::path::Path,
    suite: &str,
    bars: &[Bar],
) -> Result<(), crate::atomic::WriteError> {
    crate::atomic::write_atomic(path, to_xml(suite, bars).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn case<'a>(doc: &'a roxmltree::Document<'a>) -> roxmltree::Node<'a, 'a> {
        doc.descendants()
            .find(|n| n.has_tag_name("testcase"))
            .unwrap()
    }

    #[test]
    fn a_missed_bar_is_a_failure_with_the_measured_value_and_the_bar() {
        let bars = [
            Bar::min_accuracy("r.json:", 88.0, 90.0),
            Bar::min_accuracy("s.json:", 95.5, 90.0),
        ];
        let xml = to_xml("qftr gate", &bars);
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "testsuites");
        let suite = root.children().find(|n| n.is_element()).unwrap();
        assert_eq!(suite.tag_name().name(), "testsuite");
        assert_eq!(suite.attribute("tests"), Some("2"));
        assert_eq!(suite.attribute("failures"), Some("1"));
        let cases: Vec<_> = suite.children().filter(|n| n.is_element()).collect();
        assert_eq!(cases.len(), 2);
        let failure = cases[0]
            .children()
            .find(|n| n.has_tag_name("failure"))
            .unwrap();
        assert_eq!(
            failure.attribute("message"),
            Some("gate failed: r.json: test % correct 88.00 is 2.00 points below the bar 90.00")
        );
        let text = failure.text().unwrap();
        assert!(text.contains("measured test % correct: 88") && text.contains("): 90"));
        assert!(!cases[1].children().any(|n| n.has_tag_name("failure")));
        assert!(
            cases[1]
                .children()
                .find(|n| n.has_tag_name("system-out"))
                .unwrap()
                .text()
                .unwrap()
                .contains("95.5")
        );
    }

    proptest! {
        #[test]
        fn any_name_reads_back_from_the_xml(name in "\\PC{0,40}|[\\x00-\\x1f&<>\"' ]{0,20}") {
            let bar = Bar::min_accuracy(&name, 10.0, 20.0);
            let xml = to_xml(&name, std::slice::from_ref(&bar));
            let doc = roxmltree::Document::parse(&xml).map_err(|e| TestCaseError::fail(format!("{e}: {xml}")))?;
            let (want_case, want_suite) = (xml_text(&bar.name), xml_text(&name));
            prop_assert_eq!(case(&doc).attribute("name"), Some(want_case.as_str()));
            prop_assert_eq!(doc.root_element().attribute("name"), Some(want_suite.as_str()));
        }
    }
}
