//! Table I as a terminal table, our row beside the paper's, and the other summaries printed
//! by `qftr paper` and `qftr eval`.

use crate::report::{DetectionFigures, ProtocolFigures, Report, Stat, TableStats, Timing};
use std::fmt::Write;

/// The paper's Table I (Sec. V): five-fold cross-validation on its hall data.
pub const PAPER_TABLE_I: (TableStats, TableStats) = (
    TableStats {
        rules: Stat {
            mean: 25.60,
            sd: 5.32,
        },
        fp: Stat {
            mean: 11.40,
            sd: 5.73,
        },
        fn_: Stat {
            mean: 19.60,
            sd: 7.57,
        },
        percent_correct: Stat {
            mean: 96.85,
            sd: 0.61,
        },
    },
    TableStats {
        rules: Stat {
            mean: 25.60,
            sd: 5.32,
        },
        fp: Stat {
            mean: 2.20,
            sd: 2.95,
        },
        fn_: Stat {
            mean: 7.40,
            sd: 3.21,
        },
        percent_correct: Stat {
            mean: 96.10,
            sd: 1.74,
        },
    },
);

fn cell(s: Stat) -> String {
    format!("{:.2} ± {:.2}", s.mean, s.sd)
}

fn row(label: &str, train: &TableStats, test: &TableStats) -> String {
    format!(
        "{:<24} {:>14} | {:>14} {:>14} {:>14} | {:>14} {:>14} {:>14}\n",
        label,
        cell(train.rules),
        cell(train.fp),
        cell(train.fn_),
        cell(train.percent_correct),
        cell(test.fp),
        cell(test.fn_),
        cell(test.percent_correct),
    )
}

/// Table I (mean ± σ over folds) with the paper's row first, then ours.
pub fn table_i(report: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Table I: {}-fold cross-validation on `{}` (seed {}), {} moving / {} static patterns",
        report.folds, report.scenario, report.seed, report.examples.moving, report.examples.static_
    );
    let _ = writeln!(
        s,
        "{:<24} {:>14} | {:^44} | {:^44}",
        "", "", "training", "test"
    );
    let _ = writeln!(
        s,
        "{:<24} {:>14} | {:>14} {:>14} {:>14} | {:>14} {:>14} {:>14}",
        "", "rules", "fp", "fn", "% correct", "fp", "fn", "% correct"
    );
    let _ = writeln!(s, "{}", "-".repeat(24 + 15 + 3 + 45 + 2 + 45));
    s.push_str(&row(
        "paper (real hall)",
        &PAPER_TABLE_I.0,
        &PAPER_TABLE_I.1,
    ));
    s.push_str(&row(
        &format!("ours ({})", report.scenario),
        &report.train,
        &report.test,
    ));
    let diff = report.test.percent_correct.mean - PAPER_TABLE_I.1.percent_correct.mean;
    let _ = writeln!(
        s,
        "test % correct {:.2} is {:.2} points {} the paper's {:.2}",
        report.test.percent_correct.mean,
        diff.abs(),
        if diff >= 0.0 { "above" } else { "below" },
        PAPER_TABLE_I.1.percent_correct.mean
    );
    s
}

/// The detection metrics with true negatives, one line.
pub fn detection_line(label: &str, d: &DetectionFigures) -> String {
    format!(
        "{label}: tp {} fp {} fn {} tn {}  precision {:.4} recall {:.4} F1 {:.4}",
        d.tp, d.fp, d.fn_, d.tn, d.precision, d.recall, d.f1
    )
}

/// The timing of each stage, one line; `frames` (the instants of scans the examples were
/// built from) gives the front end's rate.
pub fn timing_line(t: &Timing, simulated_s: f64, frames: usize) -> String {
    let mut s = format!(
        "time: simulate {} ({:.0} s simulated, {}), examples {}{}, learn {}",
        seconds(t.simulate),
        simulated_s,
        real_time_ratio(simulated_s, t.simulate),
        seconds(t.examples),
        if frames > 0 && t.examples > 0.0 {
            format!(" ({:.0} frames/s)", frames as f64 / t.examples)
        } else {
            String::new()
        },
        seconds(t.learn)
    );
    if t.blocked > 0.0 {
        let _ = write!(s, ", blocked {}", seconds(t.blocked));
    }
    if t.fresh_seed > 0.0 {
        let _ = write!(s, ", fresh scenes {}", seconds(t.fresh_seed));
    }
    let _ = write!(s, ", total {}", seconds(t.total));
    s
}

/// A wall-clock duration with the precision it deserves: `0.042 s`, `3.81 s`, `75.2 s`.
fn seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{s:.3} s")
    } else if s < 10.0 {
        format!("{s:.2} s")
    } else {
        format!("{s:.1} s")
    }
}

/// Simulated time over wall time, e.g. `1200x real time`.
fn real_time_ratio(simulated_s: f64, wall_s: f64) -> String {
    if wall_s > 0.0 {
        format!("{:.0}x real time", simulated_s / wall_s)
    } else {
        "instant".to_string()
    }
}

/// The protocols of a run, one labelled row each: `(label, figures, runs)`, in the order
/// `shuffled`, `blocked`, `fresh_scenes` (those that ran).
pub fn protocol_rows(report: &Report) -> Vec<(String, &ProtocolFigures, String)> {
    let p = &report.protocols;
    let mut rows = Vec::new();
    if let Some(f) = &p.shuffled {
        rows.push((
            "shuffled (the paper's folds, Table I)".to_owned(),
            f,
            format!("{} folds", f.runs),
        ));
    }
    if let Some(f) = &p.blocked {
        rows.push((
            format!(
                "blocked (time blocks, gap {} scans)",
                f.gap_scans.unwrap_or(0)
            ),
            f,
            format!("{} folds", f.runs),
        ));
    }
    if let Some(f) = &p.fresh_scenes {
        let seeds = match (f.seeds.first(), f.seeds.last()) {
            (Some(a), Some(b)) if a != b => format!("seeds {a}-{b}"),
            (Some(a), _) => format!("seed {a}"),
            _ => String::new(),
        };
        rows.push((
            format!("fresh scenes ({seeds}), headline"),
            f,
            format!("{} scenes", f.runs),
        ));
    }
    rows
}

/// The protocols as a terminal table: test % correct and pattern F1, mean ± σ over runs.
pub fn protocols_table(report: &Report) -> String {
    let mut s = String::new();
    let rows = protocol_rows(report);
    if rows.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "Protocols: method `{}`, candidates `{}`",
        report.method, report.candidates
    );
    let _ = writeln!(
        s,
        "{:<44} {:>15} {:>15} {:>10}",
        "", "test % correct", "test F1", "runs"
    );
    for (label, f, runs) in rows {
        let _ = writeln!(
            s,
            "{:<44} {:>15} {:>15} {:>10}",
            label,
            cell(f.percent_correct),
            format!("{:.3} ± {:.3}", f.f1.mean, f.f1.sd),
            runs
        );
    }
    if let Some(p) = report
        .protocols
        .fresh_scenes
        .as_ref()
        .and_then(|f| f.person)
    {
        let _ = writeln!(
            s,
            "person level on the fresh scenes: precision {:.3}, recall {:.3} over all people in range, {:.3} over visible people (a leg of >= 3 beams), F1 {:.3}",
            p.precision.mean, p.recall_all.mean, p.recall_visible.mean, p.f1.mean
        );
    }
    s
}

/// Everything `qftr paper` prints on stdout after the run.
pub fn summary(report: &Report) -> String {
    let mut s = table_i(report);
    s.push('\n');
    s.push_str(&protocols_table(report));
    if report.protocols.shuffled.is_some() {
        s.push('\n');
    }
    s.push_str(&detection_line(
        "detection on the test folds (all patterns)",
        &report.test_detection,
    ));
    s.push('\n');
    if let Some(f) = &report.test_fresh_seed {
        let _ = writeln!(
            s,
            "fresh seed {}: trained on all {} examples ({} rule{}), test % correct {:.2} (fp {}, fn {}, {} examples)",
            f.seed,
            f.train.n_ex,
            f.test.rules,
            if f.test.rules == 1 { "" } else { "s" },
            f.test.percent_correct,
            f.test.fp,
            f.test.fn_,
            f.test.n_ex
        );
        s.push_str(&detection_line("detection on the fresh seed", &f.detection));
        s.push('\n');
    }
    if !report.measure.is_empty() {
        s.push('\n');
        s.push_str(&measure_table(report));
    }
    s.push_str(&timing_line(
        &report.timing_s,
        report.simulated_s,
        report.scans.total,
    ));
    s.push('\n');
    s
}

/// The *measure* table as text.
pub fn measure_table(report: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<12} {:<16} {:<26} {:>16} {:>14} {:>8}",
        "scenario", "choice", "variant", "test % correct", "rules", "F1"
    );
    for m in &report.measure {
        let _ = writeln!(
            s,
            "{:<12} {:<16} {:<26} {:>16} {:>14} {:>8.4}",
            m.scenario,
            m.choice,
            format!("{}{}", m.variant, if m.default { " (default)" } else { "" }),
            cell(m.test_percent_correct),
            cell(m.rules),
            m.test_detection.f1
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_line_gives_the_front_end_rate() {
        let t = Timing {
            simulate: 0.05,
            examples: 0.1,
            learn: 0.8,
            fresh_seed: 0.0,
            blocked: 0.0,
            total: 1.0,
        };
        let line = timing_line(&t, 67.0, 670);
        assert!(line.contains("examples 0.100 s (6700 frames/s)"), "{line}");
        assert!(line.contains("1340x real time"), "{line}");
        // No frames (or no time): no rate.
        assert!(!timing_line(&t, 67.0, 0).contains("frames/s"));
    }

    #[test]
    fn paper_row_is_printed_beside_ours() {
        let mut r = Report {
            scenario: "quick".into(),
            folds: 5,
            ..Default::default()
        };
        r.test.percent_correct = Stat {
            mean: 97.5,
            sd: 1.0,
        };
        let t = table_i(&r);
        assert!(t.contains("25.60 ± 5.32"), "{t}");
        assert!(t.contains("96.85 ± 0.61"));
        assert!(t.contains("2.20 ± 2.95"));
        assert!(t.contains("7.40 ± 3.21"));
        assert!(t.contains("96.10 ± 1.74"));
        assert!(t.contains("97.50 ± 1.00"));
        assert!(t.contains("1.40 points above"), "{t}");
    }

    #[test]
    fn paper_row_obeys_its_own_arithmetic() {
        // 100 * (1 - (fp + fn) / n_ex) with n_ex = 1232 / 5 (test) and 4 * 1232 / 5 (train).
        let (train, test) = PAPER_TABLE_I;
        let pc = |t: &TableStats, n: f64| 100.0 * (1.0 - (t.fp.mean + t.fn_.mean) / n);
        assert!((pc(&test, 246.4) - test.percent_correct.mean).abs() < 0.01);
        assert!((pc(&train, 985.6) - train.percent_correct.mean).abs() < 0.01);
    }
}
