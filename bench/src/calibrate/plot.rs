//! `calibrate.png`: the search's objective over the evaluations (each evaluation a dot, the
//! best seen a line; the objective is the summary distance wherever every statistic overlaps
//! the recording's), and each statistic's histograms: the recording (blue), the scenario
//! before fitting (grey) and after (orange).

use std::path::Path;

use plotters::prelude::*;

use super::search::{Evaluation, PointReport};
use crate::atomic::produce_atomic;
use crate::plots::{PlotError, draw_err, flatten, font};
use crate::realism::{SIM_COLOR, Samples, histogram_panels};

/// The grey of the scenario before fitting.
pub const BEFORE_COLOR: RGBColor = RGBColor(140, 140, 140);

/// Writes `calibrate.png` to `path`.
pub fn calibrate_png(
    path: &Path,
    history: &[Evaluation],
    before: (&PointReport, &Samples),
    after: (&PointReport, &Samples),
    real: &Samples,
) -> Result<(), PlotError> {
    font()?;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1500, 1700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let (top, bottom) = root.split_vertically(400);
        let n = history.len().max(2) as f64;
        let hi = history
            .iter()
            .map(|e| e.objective)
            .fold(0.0f64, f64::max)
            .max(0.05)
            * 1.05;
        let mut chart = ChartBuilder::on(&top)
            .caption(
                format!(
                    "objective over {} evaluations (the summary plus separations); summary {:.3} -> {:.3}",
                    history.len(),
                    before.0.summary,
                    after.0.summary
                ),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..n - 1.0, 0.0..hi)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("evaluation")
            .y_desc("objective (mean over seeds)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(history.iter().map(|e| {
                Circle::new(
                    (e.evaluation as f64, e.objective),
                    3,
                    BEFORE_COLOR.mix(0.8).filled(),
                )
            }))
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(LineSeries::new(
                history.iter().map(|e| (e.evaluation as f64, e.best_so_far)),
                SIM_COLOR.stroke_width(2),
            ))
            .map_err(|e| draw_err(path, e))?;
        let panels = bottom.split_evenly((4, 5));
        let before_ks = |name: &str| {
            before
                .0
                .stats
                .iter()
                .find(|s| s.name == name)
                .map_or(1.0, |s| s.distance)
        };
        histogram_panels(
            path,
            &panels,
            &after.0.stats,
            real,
            &[(before.1, BEFORE_COLOR), (after.1, SIM_COLOR)],
            &|row| {
                format!(
                    "{} (KS {:.2} -> {:.2})",
                    row.name,
                    before_ks(&row.name),
                    row.distance
                )
            },
        )?;
        if let Some(area) = panels.get(after.0.stats.len()) {
            let style = ("sans-serif", 18).into_font();
            for (i, line) in [
                "blue: recording".to_string(),
                "grey: before (first seed)".to_string(),
                "orange: calibrated (first seed)".to_string(),
                "KS: means over the seeds".to_string(),
            ]
            .iter()
            .enumerate()
            {
                area.draw(&Text::new(
                    line.clone(),
                    (20, 30 + 28 * i as i32),
                    style.clone(),
                ))
                .map_err(|e| draw_err(path, e))?;
            }
        }
        root.present().map_err(|e| draw_err(path, e))
    })
    .map_err(flatten)
}
