//! The files of a `qftr paper` run: the models (`kb-fold-K.json`, `kb-all.json`, each with
//! the perception settings of its patterns), the figures (`rules-fold-K.png`, `pr.png`),
//! `report.json` and `report.md`, and the removal of what an earlier run left.

use crate::atomic::write_atomic;
use crate::cv::CvResult;
use crate::markdown::report_md;
use crate::membership::{domains, rule_labels};
use crate::paper::PaperError;
use crate::plots::{membership_png, pr_png};
use crate::report::Report;
use qftr_core::dataset::Dataset;
use qftr_core::method::KnowledgeBase;
use qftr_core::perception::PerceptionParams;
use qftr_core::target::Target;
use std::path::Path;

/// Writes the run's models and figures into `out`: `kb-fold-K.json` (and `kb-all.json` from
/// the fresh-scenes protocol, each recording `target`), `rules-fold-K.png`, `pr.png`; returns
/// the figures' names.
pub fn write_figures(
    out: &Path,
    report: &Report,
    cv: &CvResult,
    kb_all: Option<&KnowledgeBase>,
    data: &Dataset,
    perception: &PerceptionParams,
    target: Target,
) -> Result<Vec<String>, PaperError> {
    // Each knowledge base records the perception settings of its patterns (eval and detect
    // use them) and the target it was learned for.
    let with_perception = |kb: &KnowledgeBase| {
        KnowledgeBase {
            target,
            ..kb.clone().with_perception(perception.clone())
        }
        .to_json()
    };
    std::fs::create_dir_all(out).map_err(|e| PaperError::CreateDir {
        path: out.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut figures = Vec::new();
    let dom = domains(data);
    for f in &cv.folds {
        write_atomic(
            &out.join(format!("kb-fold-{}.json", f.fold)),
            with_perception(&f.kb).as_bytes(),
        )?;
        let name = format!("rules-fold-{}.png", f.fold);
        let labels: Vec<_> = f.kb.rules.iter().map(rule_labels).collect();
        membership_png(
            &out.join(&name),
            &format!(
                "Membership functions of the {} rule{} learned in fold {} ({})",
                labels.len(),
                if labels.len() == 1 { "" } else { "s" },
                f.fold,
                report.scenario
            ),
            &labels,
            dom,
        )?;
        figures.push(name);
    }
    if let Some(kb) = kb_all {
        write_atomic(&out.join("kb-all.json"), with_perception(kb).as_bytes())?;
    }
    let threshold = cv.folds.first().map(|f| f.kb.threshold).unwrap_or(0.5);
    pr_png(
        &out.join("pr.png"),
        &format!(
            "Precision-recall over the threshold, test folds ({})",
            report.scenario
        ),
        &report.pr_curve,
        threshold,
    )?;
    figures.insert(0, "pr.png".into());
    Ok(figures)
}

/// Writes `report.json` and `report.md` (listing `figures`) into `out`, and removes what an
/// earlier run left there.
pub fn write_report(
    out: &Path,
    report: &Report,
    figures: &[String],
    folds: usize,
    wrote_kb_all: bool,
) -> Result<(), PaperError> {
    let names: Vec<&str> = figures.iter().map(String::as_str).collect();
    write_atomic(&out.join("report.md"), report_md(report, &names).as_bytes())?;
    write_atomic(&out.join("report.json"), report.to_json().as_bytes())?;
    remove_stale_outputs(out, folds, wrote_kb_all)
}

/// Removes what an earlier run with more folds (or with the fresh-seed test) left in `out`,
/// so the folder holds one run's files only.
pub fn remove_stale_outputs(
    out: &Path,
    folds: usize,
    wrote_kb_all: bool,
) -> Result<(), PaperError> {
    let entries = std::fs::read_dir(out).map_err(|e| PaperError::ReadDir {
        path: out.display().to_string(),
        reason: e.to_string(),
    })?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let fold = name
            .strip_prefix("kb-fold-")
            .and_then(|r| r.strip_suffix(".json"))
            .or_else(|| {
                name.strip_prefix("rules-fold-")
                    .and_then(|r| r.strip_suffix(".png"))
            })
            .and_then(|k| k.parse::<usize>().ok());
        let stale = match fold {
            Some(k) => k >= folds,
            None => name == "kb-all.json" && !wrote_kb_all,
        };
        if stale {
            std::fs::remove_file(entry.path())?;
        }
    }
    Ok(())
}
