//! `report.md`: the run in prose and tables, with the learned rules as sentences.

use crate::report::{Report, Stat};
use crate::table::PAPER_TABLE_I;
use std::fmt::Write;

fn c(s: Stat) -> String {
    format!("{:.2} ± {:.2}", s.mean, s.sd)
}

/// The Markdown report of a run; `figures` are the PNG files written beside it.
pub fn report_md(r: &Report, figures: &[&str]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# qftr: {}-fold cross-validation on `{}`\n",
        r.folds, r.scenario
    );
    let _ = writeln!(
        s,
        "Seed {}, {:.1} s simulated ({} scans, {} sampled), {} moving-object examples and {} \
         static patterns. qftr {}.\n",
        r.seed,
        r.simulated_s,
        r.scans.total,
        r.scans.sampled,
        r.examples.moving,
        r.examples.static_,
        r.version
    );
    let _ = writeln!(s, "## Table I\n");
    let _ = writeln!(
        s,
        "`% correct` = 100 (1 - (fp + fn) / n_ex), n_ex the moving examples of the set; mean ± \
         sample σ over folds.\n"
    );
    let _ = writeln!(
        s,
        "| | rules | train fp | train fn | train % correct | test fp | test fn | test % correct |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (label, train, test) in [
        ("paper (real hall)", &PAPER_TABLE_I.0, &PAPER_TABLE_I.1),
        ("ours", &r.train, &r.test),
    ] {
        let _ = writeln!(
            s,
            "| {label} | {} | {} | {} | {} | {} | {} | {} |",
            c(train.rules),
            c(train.fp),
            c(train.fn_),
            c(train.percent_correct),
            c(test.fp),
            c(test.fn_),
            c(test.percent_correct)
        );
    }
    let rows = crate::table::protocol_rows(r);
    if !rows.is_empty() {
        let _ = writeln!(
            s,
            "\n## Protocols\n\nMethod `{}`, candidates `{}`. Test % correct and pattern F1, mean ± \
             sample σ over runs; `fresh scenes` (learn on this seed, test on new simulations) is the \
             figure to quote.\n\n| protocol | test % correct | test F1 | runs |\n|---|---|---|---|",
            r.method, r.candidates
        );
        for (label, f, runs) in rows {
            let _ = writeln!(
                s,
                "| {label} | {} | {:.3} ± {:.3} | {runs} |",
                c(f.percent_correct),
                f.f1.mean,
                f.f1.sd
            );
        }
        if let Some(p) = r.protocols.fresh_scenes.as_ref().and_then(|f| f.person) {
            let _ = writeln!(
                s,
                "\nPerson level on the fresh scenes (walking people in range matched within 0.5 m): \
                 precision {}, recall {} over all people, {} over visible people (a leg hit by at \
                 least 3 beams), F1 {}.",
                c(p.precision),
                c(p.recall_all),
                c(p.recall_visible),
                c(p.f1)
            );
        }
    }
    let d = &r.test_detection;
    let _ = writeln!(
        s,
        "\n## Detection on the test folds\n\nEvery local minimum of the test scans is a pattern \
         with a ground-truth label.\n\n| tp | fp | fn | tn | precision | recall | F1 |\n\
         |---|---|---|---|---|---|---|\n| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} |",
        d.tp, d.fp, d.fn_, d.tn, d.precision, d.recall, d.f1
    );
    if let Some(f) = &r.test_fresh_seed {
        let _ = writeln!(
            s,
            "\n## Fresh-seed test\n\nTrained on all {} examples of seed {} ({} rule(s); training \
             % correct {:.2}), tested on a new simulation with seed {} ({} moving, {} static): \
             % correct {:.2} (fp {}, fn {}); precision {:.4}, recall {:.4}, F1 {:.4}.",
            f.train.n_ex,
            r.seed,
            f.train.rules,
            f.train.percent_correct,
            f.seed,
            f.examples.moving,
            f.examples.static_,
            f.test.percent_correct,
            f.test.fp,
            f.test.fn_,
            f.detection.precision,
            f.detection.recall,
            f.detection.f1
        );
    }
    if !r.measure.is_empty() {
        let _ = writeln!(
            s,
            "\n## Measured choices\n\n| scenario | choice | variant | test % correct | rules | F1 | s |\n\
             |---|---|---|---|---|---|---|"
        );
        for m in &r.measure {
            let _ = writeln!(
                s,
                "| {} | {} | {}{} | {} | {} | {:.4} | {:.1} |",
                m.scenario,
                m.choice,
                m.variant,
                if m.default { " (default)" } else { "" },
                c(m.test_percent_correct),
                c(m.rules),
                m.test_detection.f1,
                m.seconds
            );
        }
    }
    let t = &r.timing_s;
    let _ = writeln!(
        s,
        "\n## Timing\n\n| stage | s |\n|---|---|\n| simulate | {:.2} |\n| examples | {:.2} |\n\
         | learn | {:.2} |\n| blocked | {:.2} |\n| fresh scenes | {:.2} |\n| total | {:.2} |",
        t.simulate, t.examples, t.learn, t.blocked, t.fresh_seed, t.total
    );
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{f}]({f})\n");
        }
    }
    if !r.per_fold.is_empty() {
        let _ = writeln!(s, "## Folds\n");
        let _ = writeln!(
            s,
            "| fold | rules | train fp | train fn | train n_ex | train % | test fp | test fn | \
             test n_ex | test % | F1 | learn s |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for f in &r.per_fold {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.2} | {} | {} | {} | {:.2} | {:.4} | {:.1} |",
                f.fold,
                f.train.rules,
                f.train.fp,
                f.train.fn_,
                f.train.n_ex,
                f.train.percent_correct,
                f.test.fp,
                f.test.fn_,
                f.test.n_ex,
                f.test.percent_correct,
                f.test_detection.f1,
                f.learn_s
            );
        }
        for f in &r.per_fold {
            let _ = writeln!(
                s,
                "\n### Rules of fold {} (`kb-fold-{}.json`)\n",
                f.fold, f.fold
            );
            for (i, rule) in f.rules.iter().enumerate() {
                let _ = writeln!(s, "{}. {rule}", i);
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{Figures, FoldReport};

    #[test]
    fn lists_rules_and_figures() {
        let mut r = Report {
            scenario: "quick".into(),
            ..Default::default()
        };
        r.per_fold = vec![FoldReport {
            train: Figures::from_counts(1, 0, 1, 10),
            test: Figures::from_counts(1, 0, 0, 3),
            rules: vec!["IF gap is >= 0.31 m THEN moving object".into()],
            ..Default::default()
        }];
        r.summarise_folds();
        let md = report_md(&r, &["membership.png"]);
        assert!(
            md.contains("0. IF gap is >= 0.31 m THEN moving object"),
            "{md}"
        );
        assert!(md.contains("![membership.png](membership.png)"));
        assert!(md.contains("| paper (real hall) | 25.60 ± 5.32"));
        assert!(md.contains("| 0 | 1 | 0 | 1 | 10 | 90.00 |"), "{md}");
    }
}
