//! `qftr eval --log --truth` with `--legs`, `--max-range` and `--dont-care`: the wedge
//! scored and the leg-level figures of a still-scanner log ([`qftr_bench::legs`], the
//! `leigh-still-7` protocol of its README).

use super::super::InputError;
use qftr_bench::legs::{LegLevel, Wedge};
use qftr_bench::person::Window;
use qftr_bench::truth::parse_truth;
use std::collections::BTreeMap;
use std::path::Path;

/// Annotated points per scan, from a file with `truth.csv`'s columns; `flag` names the option
/// that gave it in a read error (a parse error names the file and line).
pub fn read_rows(path: &Path, flag: &str) -> Result<BTreeMap<usize, Vec<[f64; 2]>>, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("{flag}: cannot read {}: {e}", path.display())))?;
    parse_truth(&text, &path.display().to_string()).map_err(|e| InputError(format!("{flag}: {e}")))
}

/// `--max-range` checked: a positive number of metres, or none.
pub fn max_range(m: Option<f64>) -> Result<Option<f64>, InputError> {
    match m {
        Some(m) if m.is_nan() || m <= 0.0 => Err(InputError(format!(
            "--max-range needs a positive number of metres, got {m}"
        ))),
        m => Ok(m),
    }
}

/// The scored wedge: the bearing window and `--max-range` (none: no limit).
pub fn wedge(window: Window, max_range_m: Option<f64>) -> Wedge {
    Wedge {
        window,
        max_range_m: max_range_m.unwrap_or(f64::INFINITY),
    }
}

/// Drops the points at or beyond `max_range_m` (laser frame).
pub fn in_range(points: &mut Vec<[f64; 2]>, max_range_m: f64) {
    points.retain(|p| p[0].hypot(p[1]) < max_range_m);
}

/// The terminal line of the leg-level figures.
pub fn line(l: &LegLevel) -> String {
    let f = &l.figures;
    format!(
        "leg level ({} legs in the wedge over {} scans; {} \"don't care\", {} detections on them \
         ignored): tp {} fp {} fn {}  precision {:.4} recall {:.4} F1 {:.4}",
        l.legs, l.scans, l.dont_care, l.ignored, f.tp, f.fp, f.fn_, f.precision, f.recall, f.f1
    )
}
