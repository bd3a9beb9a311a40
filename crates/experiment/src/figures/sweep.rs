//! The `sweep` figure: team scores per cell of a sweep.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::*;

/// One cell of a sweep: team scores (one per run) of generalist pairs and of
/// dropper–collector pairs.
pub struct SweepCellScores {
    /// The cell's facet: the values of every swept key but the last (empty with one key);
    /// cells of one facet share a panel.
    pub facet: String,
    /// X label: the value of the last swept key (a number is placed at its value when
    /// every cell's label of the panel is a number).
    pub label: String,
    /// Team score of each generalist pair (mean over its trials).
    pub generalist: Vec<f64>,
    /// Team score of each in-order dropper–collector pair.
    pub specialist: Vec<f64>,
    /// Shown above the cell (e.g. "p=0.03*"); may be empty.
    pub note: String,
}

/// X positions of `labels`: their values when all are numbers (and distinct), else
/// 0, 1, 2, …; and the spacing the dots of a cell spread over.
pub(super) fn sweep_positions(labels: &[&str]) -> (Vec<f64>, f64) {
    let values: Option<Vec<f64>> = labels
        .iter()
        .map(|l| l.trim().parse::<f64>().ok())
        .collect();
    if let Some(v) = values.filter(|v| v.len() > 1 && v.iter().all(|x| x.is_finite())) {
        let mut s = v.clone();
        s.sort_by(f64::total_cmp);
        let gap = s
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        if gap > 0.0 {
            return (v, gap);
        }
    }
    ((0..labels.len()).map(|i| i as f64).collect(), 1.0)
}

pub(super) fn draw_sweep<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cells: &[SweepCellScores],
    title: &str,
    x_desc: &str,
    y_top: f64,
    legend: &[String; 2],
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    let rest = text_block(root, title, FONT_TITLE, None)?;
    let items = vec![
        LegendItem {
            label: legend[0].clone(),
            sample: Sample::Line(SeriesStyle {
                width: 0,
                ..SeriesStyle::nth(0)
            }),
        },
        LegendItem {
            label: legend[1].clone(),
            sample: Sample::Line(SeriesStyle {
                width: 0,
                ..SeriesStyle::nth(1)
            }),
        },
        LegendItem {
            label: "mean of runs".into(),
            sample: Sample::Line(SeriesStyle {
                colour: RGBColor(0, 0, 0),
                marker: None,
                dash: None,
                width: 2 * LINE,
            }),
        },
    ];
    let plot = with_legend(&rest, &items, (MARGIN + Y_LABEL_AREA) as i32)?;
    let mut facets: Vec<&str> = Vec::new();
    for c in cells {
        if !facets.contains(&c.facet.as_str()) {
            facets.push(&c.facet);
        }
    }
    if facets.is_empty() {
        facets.push("");
    }
    // Headroom above the highest score for the cells' notes.
    let y_max = y_top.max(1.0) * 1.18;
    let y_ticks = integer_ticks(y_top.max(1.0).round() as usize, 8);
    let panels = plot.split_evenly((1, facets.len()));
    for (area, facet) in panels.iter().zip(&facets) {
        let cs: Vec<&SweepCellScores> = cells.iter().filter(|c| c.facet == *facet).collect();
        let labels: Vec<&str> = cs.iter().map(|c| c.label.as_str()).collect();
        let (pos, gap) = sweep_positions(&labels);
        let lo = pos.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = pos.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) };
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA);
        if !facet.is_empty() {
            builder.caption(*facet, ("sans-serif", FONT_TICK + 2.0));
        }
        let mut chart = builder.build_cartesian_2d(
            KeyTicks::new((lo - 0.5 * gap)..(hi + 0.5 * gap), pos.clone()),
            0f64..y_max,
        )?;
        let names: Vec<(f64, String)> = pos
            .iter()
            .zip(&labels)
            .map(|(&p, l)| (p, l.to_string()))
            .collect();
        let mut mesh = chart.configure_mesh();
        print_mesh(&mut mesh);
        mesh.x_labels(pos.len().max(1))
            .y_labels(label_count(y_max, &y_ticks))
            .x_label_formatter(&|x| {
                names
                    .iter()
                    .find(|(p, _)| (p - x).abs() < 1e-9 * gap.max(1.0))
                    .map(|(_, l)| l.clone())
                    .unwrap_or_default()
            })
            .y_label_formatter(&|y| {
                if *y <= y_top + 1e-9 {
                    integer_label(y)
                } else {
                    String::new()
                }
            })
            .disable_mesh()
            .x_desc(x_desc)
            .y_desc("team score (objects in the nest)")
            .draw()?;
        let w = 0.14 * gap;
        for (c, &x0) in cs.iter().zip(&pos) {
            for (g, (scores, dx)) in [(&c.generalist, -0.19 * gap), (&c.specialist, 0.19 * gap)]
                .into_iter()
                .enumerate()
            {
                let style = SeriesStyle {
                    width: 0,
                    ..SeriesStyle::nth(g)
                };
                let x = x0 + dx;
                let k = scores.len().max(1) as f64;
                let pts: Vec<(f64, f64)> = scores
                    .iter()
                    .enumerate()
                    .map(|(j, &s)| (x - w + 2.0 * w * (j as f64 + 0.5) / k, s))
                    .collect();
                draw_styled(&mut chart, &pts, style)?;
                if !scores.is_empty() {
                    let mean = scores.iter().sum::<f64>() / scores.len() as f64;
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(x - w - 0.03 * gap, mean), (x + w + 0.03 * gap, mean)],
                        BLACK.stroke_width(2 * LINE),
                    )))?;
                }
            }
            if !c.note.is_empty() {
                chart.draw_series(std::iter::once(Text::new(
                    c.note.clone(),
                    (x0, y_top.max(1.0) * 1.1),
                    tick_font().pos(Pos::new(HPos::Center, VPos::Center)),
                )))?;
            }
        }
    }
    root.present()
}

/// Writes `sweep.{svg,pdf,png}` into `dir` (a page wide): per cell, the team scores of
/// generalist pairs and in-order dropper–collector pairs (dots) and their means (bars),
/// with each cell's `note` above it, one panel per facet; `legend` names the two groups.
pub fn sweep(
    dir: &Path,
    cells: &[SweepCellScores],
    title: &str,
    x_desc: &str,
    y_top: f64,
    legend: &[String; 2],
) -> Result<(), FigureError> {
    write_figure(dir, "sweep", (Width::Page.units(), inches(3.2)), |r| {
        draw_sweep(r, cells, title, x_desc, y_top, legend).map_err(|e| e.to_string())
    })
}
