//! PNG figures with the shipped font (DejaVu Sans, `bench/assets/`), so figures look the same
//! on every host: the learned rules' membership functions, the precision-recall curve over
//! the classification threshold, a sweep's F1 against crowd size, and a scene at one instant.

use crate::atomic::{AtomicProduceError, produce_atomic};
use crate::membership::{Domains, RuleLabels};
use crate::report::PrPoint;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::OnceLock;
use thiserror::Error;

/// DejaVu Sans (Bitstream Vera licence, see `bench/assets/`).
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// A figure could not be drawn or written.
#[derive(Debug, Error)]
pub enum PlotError {
    /// plotters failed.
    #[error("cannot draw {path}: {reason}")]
    Draw {
        /// The figure.
        path: String,
        /// What plotters said.
        reason: String,
    },
    /// The shipped font did not load.
    #[error("the shipped font does not load")]
    Font,
    /// Writing the file failed.
    #[error(transparent)]
    Write(#[from] crate::atomic::WriteError),
}

/// Registers the shipped font once (every figure calls it first).
pub(crate) fn font() -> Result<(), PlotError> {
    static OK: OnceLock<bool> = OnceLock::new();
    if *OK.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok()) {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// A panel: title, domain, and which label of a rule it shows.
type Panel = (&'static str, f32, f32, fn(&RuleLabels) -> [f32; 4]);

/// Polyline of a trapezoid over `[lo, hi]`; a label whose plateau reaches `hi` (a right
/// shoulder) stays at 1 to the edge.
fn trapezoid_points(t: [f32; 4], lo: f32, hi: f32) -> Vec<(f32, f32)> {
    let [a, b, c, d] = t.map(|v| v.clamp(lo, hi));
    let end = if t[2] >= hi { 1.0 } else { 0.0 };
    vec![(lo, 0.0), (a, 0.0), (b, 1.0), (c, 1.0), (d, end), (hi, end)]
}

/// plotters' error `e` while drawing `path`.
pub(crate) fn draw_err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// The error of an atomic write of a figure: the drawing's, or the file's.
pub(crate) fn flatten(e: AtomicProduceError<PlotError>) -> PlotError {
    match e {
        AtomicProduceError::Produce(p) => p,
        AtomicProduceError::Io(w) => PlotError::Write(w),
    }
}

/// Draws the membership functions of `rules` (one colour per rule, six panels) to `path`.
pub fn membership_png(
    path: &Path,
    title: &str,
    rules: &[RuleLabels],
    dom: Domains,
) -> Result<(), PlotError> {
    font()?;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1500, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let root = root
            .titled(title, (FAMILY, 26))
            .map_err(|e| draw_err(path, e))?;
        let panels: [Panel; 6] = [
            ("big gap (m)", 0.0, dom.max_gap.max(0.01), |r| r.big_gap),
            ("high new (P_new)", 0.0, 1.0, |r| r.high_new),
            ("Q_s (fraction of cells)", 0.0, 1.0, |r| r.q_s),
            (
                "S_t (scans before now)",
                0.0,
                dom.t_before.max(1.0) + 1.0,
                |r| r.s_t,
            ),
            ("Q_t (fraction of instants)", 0.0, 1.0, |r| r.q_t),
            ("high beams (beams)", 0.0, dom.max_beams.max(1.0), |r| {
                r.high_beams
            }),
        ];
        for (area, (name, lo, hi, get)) in root.split_evenly((2, 3)).iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(name, (FAMILY, 20))
                .margin(12)
                .x_label_area_size(30)
                .y_label_area_size(40)
                .build_cartesian_2d(lo..hi, 0f32..1.05f32)
                .map_err(|e| draw_err(path, e))?;
            chart
                .configure_mesh()
                .light_line_style(TRANSPARENT)
                .label_style((FAMILY, 14))
                .draw()
                .map_err(|e| draw_err(path, e))?;
            for (i, r) in rules.iter().enumerate() {
                let colour = Palette99::pick(i).mix(0.8);
                chart
                    .draw_series(LineSeries::new(
                        trapezoid_points(get(r), lo, hi),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
        root.present().map_err(|e| draw_err(path, e))
    })
    .map_err(flatten)
}

/// Draws the precision-recall curve over the classification threshold to `path`; the
/// point at `marked` (the knowledge base's threshold) is circled.
pub fn pr_png(path: &Path, title: &str, curve: &[PrPoint], marked: f32) -> Result<(), PlotError> {
    font()?;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (900, 750)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let lo = curve
            .iter()
            .flat_map(|p| [p.precision, p.recall])
            .fold(1.0f64, f64::min)
            .clamp(0.0, 0.95);
        let lo = (lo * 20.0).floor() / 20.0;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 22))
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(lo..1.001f64, lo..1.001f64)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc("recall")
            .y_desc("precision")
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 18))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(LineSeries::new(
                curve.iter().map(|p| (p.recall, p.precision)),
                BLUE.stroke_width(2),
            ))
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(
                curve
                    .iter()
                    .map(|p| Circle::new((p.recall, p.precision), 3, BLUE.filled())),
            )
            .map_err(|e| draw_err(path, e))?;
        if let Some(p) = curve.iter().min_by(|a, b| {
            (a.threshold - marked)
                .abs()
                .total_cmp(&(b.threshold - marked).abs())
        }) {
            chart
                .draw_series([Circle::new((p.recall, p.precision), 8, RED.stroke_width(2))])
                .map_err(|e| draw_err(path, e))?
                .label(format!("threshold {:.2}", p.threshold))
                .legend(|(x, y)| Circle::new((x, y), 6, RED.stroke_width(2)));
            chart
                .configure_series_labels()
                .label_font((FAMILY, 16))
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .draw()
                .map_err(|e| draw_err(path, e))?;
        }
        root.present().map_err(|e| draw_err(path, e))
    })
    .map_err(flatten)
}

/// The sweep's figure: mean person-level F1 (with one-sigma bars over seeds, solid) and
/// pattern-level F1 (dashed) against people, one colour per group size and robot speed, and
/// the breaking point's bar as a black dashed line.
pub fn sweep_png(path: &Path, report: &crate::sweep::SweepReport) -> Result<(), PlotError> {
    font()?;
    let mut series: Vec<(u32, f64)> = report
        .summary
        .iter()
        .map(|s| (s.group_size, s.robot_speed_mps))
        .collect();
    series.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    series.dedup();
    let max_people = report.summary.iter().map(|s| s.people).max().unwrap_or(1) as f64;
    let min_people = report.summary.iter().map(|s| s.people).min().unwrap_or(0) as f64;
    let lo = report
        .summary
        .iter()
        .flat_map(|s| [s.f1.mean - s.f1.sd, s.person_f1.mean - s.person_f1.sd])
        .fold(report.min_f1, f64::min)
        .clamp(0.0, 0.95);
    let lo = (lo * 10.0).floor() / 10.0;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1000, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let pad = ((max_people - min_people) * 0.05).max(0.5);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Fresh-seed test F1 against crowd size ({}): person level solid, pattern level dashed",
                    report.scenario
                ),
                (FAMILY, 22),
            )
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(min_people - pad..max_people + pad, lo..1.001f64)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc("people in the hall")
            .y_desc("test F1")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 18))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(DashedLineSeries::new(
                [
                    (min_people - pad, report.min_f1),
                    (max_people + pad, report.min_f1),
                ],
                8,
                5,
                BLACK.stroke_width(1),
            ))
            .map_err(|e| draw_err(path, e))?
            .label(format!("breaking bar F1 {:.2}", report.min_f1))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        for (k, &(g, v)) in series.iter().enumerate() {
            // Dark, distinct colours (the palette's light ones vanish on white).
            let colour = [
                BLUE,
                RED,
                RGBColor(0, 150, 0),
                MAGENTA,
                RGBColor(0, 150, 150),
                BLACK,
            ]
            .get(k)
            .map(|c| c.to_rgba())
            .unwrap_or_else(|| Palette99::pick(k).to_rgba());
            let mut cells: Vec<_> = report
                .summary
                .iter()
                .filter(|s| s.group_size == g && s.robot_speed_mps == v)
                .collect();
            cells.sort_by_key(|s| s.people);
            let points: Vec<(f64, f64)> =
                cells.iter().map(|s| (s.people as f64, s.person_f1.mean)).collect();
            let patterns: Vec<(f64, f64)> =
                cells.iter().map(|s| (s.people as f64, s.f1.mean)).collect();
            chart
                .draw_series(DashedLineSeries::new(patterns, 6, 4, colour.stroke_width(1)))
                .map_err(|e| draw_err(path, e))?;
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(format!("groups up to {g}, robot {v} m/s"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour));
            chart
                .draw_series(cells.iter().map(|s| {
                    let x = s.people as f64;
                    PathElement::new(
                        [
                            (x, s.person_f1.mean - s.person_f1.sd),
                            (x, s.person_f1.mean + s.person_f1.sd),
                        ],
                        colour.stroke_width(2),
                    )
                }))
                .map_err(|e| draw_err(path, e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .label_font((FAMILY, 16))
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))
    })
    .map_err(flatten)
}

/// A person in [`SceneFigure`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PersonFigure {
    /// Body centre, metres.
    pub position: [f64; 2],
    /// Standing still (a static object by the paper's definition).
    pub standing: bool,
    /// Leg cross-sections: centre and radius, metres.
    pub legs: Vec<([f64; 2], f64)>,
}

/// A laser beam in [`SceneFigure`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeamFigure {
    /// The laser's position, metres.
    pub origin: [f64; 2],
    /// The end point (at the maximum range for a no return), metres.
    pub end: [f64; 2],
    /// Rig index of the laser.
    pub laser: usize,
    /// Whether the beam hit something.
    pub hit: bool,
}

/// What [`scene_png`] draws, in the world frame (metres).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneFigure {
    /// The caption.
    pub title: String,
    /// Hall length (x) and width (y).
    pub size: [f64; 2],
    /// Lower-left corner of the area drawn (a floor plan's may be negative; a hall's is 0).
    pub origin: [f64; 2],
    /// Wall faces.
    pub walls: Vec<[[f64; 2]; 2]>,
    /// Static clutter: outlines (a circle as a polygon too).
    pub objects: Vec<Vec<[f64; 2]>>,
    /// People.
    pub people: Vec<PersonFigure>,
    /// The robot's true pose: x, y, heading (radians).
    pub robot: [f64; 3],
    /// Every beam of the instant.
    pub beams: Vec<BeamFigure>,
    /// Detections (moving objects), world frame.
    pub detections: Vec<[f64; 2]>,
}

/// Draws the scene at one instant: hall, clutter, people and their legs, the robot, each
/// laser's beams (one colour per laser, no-returns fainter) and the detections.
pub fn scene_png(path: &Path, fig: &SceneFigure) -> Result<(), PlotError> {
    font()?;
    let [len, wid] = fig
        .size
        .map(|v| if v.is_finite() && v > 0.0 { v } else { 1.0 });
    let [ox, oy] = fig.origin.map(|v| if v.is_finite() { v } else { 0.0 });
    let (x0, x1, y0, y1) = (ox - 1.0, ox + len + 1.0, oy - 1.0, oy + wid + 1.0);
    let width = 1400u32;
    let height =
        ((width as f64 - 60.0) * (y1 - y0) / (x1 - x0) + 110.0).clamp(300.0, 2000.0) as u32;
    produce_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&fig.title, (FAMILY, 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(40)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| draw_err(path, e))?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 15))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let laser_colour = |l: usize| [BLUE, RGBColor(0, 140, 0), MAGENTA, CYAN][l % 4];
        // Beams first, under everything else.
        chart
            .draw_series(fig.beams.iter().map(|b| {
                let c = laser_colour(b.laser).mix(if b.hit { 0.18 } else { 0.06 });
                PathElement::new([(b.origin[0], b.origin[1]), (b.end[0], b.end[1])], c)
            }))
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(
                fig.beams
                    .iter()
                    .filter(|b| b.hit)
                    .map(|b| Circle::new((b.end[0], b.end[1]), 1, laser_colour(b.laser).filled())),
            )
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(fig.walls.iter().map(|w| {
                PathElement::new(
                    [(w[0][0], w[0][1]), (w[1][0], w[1][1])],
                    BLACK.stroke_width(3),
                )
            }))
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(fig.objects.iter().map(|o| {
                Polygon::new(
                    o.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
                    RGBColor(120, 120, 120).mix(0.6).filled(),
                )
            }))
            .map_err(|e| draw_err(path, e))?;
        // People: a faint body disc and the legs (orange walking, grey standing).
        let px_per_m = (width as f64 - 60.0) / (x1 - x0);
        let radius_px = |r: f64| ((r * px_per_m).round() as i32).max(2);
        for p in &fig.people {
            let colour = if p.standing {
                RGBColor(110, 110, 110)
            } else {
                RGBColor(230, 120, 0)
            };
            chart
                .draw_series([Circle::new(
                    (p.position[0], p.position[1]),
                    radius_px(0.22),
                    colour.mix(0.15).filled(),
                )])
                .map_err(|e| draw_err(path, e))?;
            chart
                .draw_series(
                    p.legs
                        .iter()
                        .map(|&(c, r)| Circle::new((c[0], c[1]), radius_px(r), colour.filled())),
                )
                .map_err(|e| draw_err(path, e))?;
        }
        // The robot: a 0.5 m disc with a heading line.
        let [rx, ry, th] = fig.robot;
        chart
            .draw_series([Circle::new(
                (rx, ry),
                radius_px(0.25),
                BLACK.stroke_width(2),
            )])
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series([PathElement::new(
                [(rx, ry), (rx + 0.4 * th.cos(), ry + 0.4 * th.sin())],
                BLACK.stroke_width(2),
            )])
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(
                fig.detections
                    .iter()
                    .map(|d| Circle::new((d[0], d[1]), radius_px(0.2), RED.stroke_width(2))),
            )
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))
    })
    .map_err(flatten)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_png(p: &Path) -> bool {
        std::fs::read(p).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG"))
    }

    #[test]
    fn trapezoid_polyline_by_hand() {
        let pts = trapezoid_points([0.2, 0.3, 0.9, 0.9], 0.0, 1.0);
        assert_eq!(pts[1], (0.2, 0.0));
        assert_eq!(pts[2], (0.3, 1.0));
        assert_eq!(pts[4], (0.9, 0.0));
        // A right shoulder past the domain stays at 1.
        let pts = trapezoid_points([1.0, 2.0, 9.0, 9.0], 0.0, 5.0);
        assert_eq!(pts[5], (5.0, 1.0));
    }

    #[test]
    fn figures_are_pngs_with_the_shipped_font() {
        let dir = tempfile::tempdir().unwrap();
        let r = RuleLabels {
            big_gap: [0.2, 0.3, 1.5, 1.5],
            high_new: [0.5, 0.6, 1.0, 1.0],
            q_s: [0.6, 0.7, 1.0, 1.0],
            s_t: [1.0, 2.0, 4.0, 5.0],
            q_t: [0.4, 0.5, 1.0, 1.0],
            high_beams: [2.0, 3.0, 40.0, 40.0],
        };
        let m = dir.path().join("membership.png");
        let dom = Domains {
            max_gap: 1.5,
            max_beams: 40.0,
            t_before: 10.0,
        };
        membership_png(&m, "rules of fold 0", &[r, r], dom).unwrap();
        assert!(is_png(&m));
        let curve: Vec<PrPoint> = (0..=10)
            .map(|i| PrPoint {
                threshold: i as f32 / 10.0,
                precision: 0.8 + 0.02 * i as f64,
                recall: 1.0 - 0.03 * i as f64,
            })
            .collect();
        let p = dir.path().join("pr.png");
        pr_png(&p, "test folds", &curve, 0.5).unwrap();
        assert!(is_png(&p));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
