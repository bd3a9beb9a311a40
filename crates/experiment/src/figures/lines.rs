//! The `lines` figures: series of means with a shaded band against a logarithmic x axis
//! (the `budget` study's figures).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::*;

/// One series of a [`lines`] figure.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points `[x, mean, band low, band high]`, in x order.
    pub points: Vec<[f64; 4]>,
}

/// What a [`lines`] figure shows.
pub struct LineChart<'a> {
    /// File stem (`NAME.png`, `NAME.svg`, `NAME.pdf`).
    pub name: &'a str,
    /// Title.
    pub title: &'a str,
    /// X-axis label (the axis is logarithmic).
    pub x_label: &'a str,
    /// Y-axis label.
    pub y_label: &'a str,
    /// Highest value the y axis may need (e.g. the objects in the arena): the axis ends
    /// a little above the highest value of the data, at most here.
    pub y_max: f64,
    /// Text marks `(x, y, text)` drawn centred above data coordinates (per-budget verdicts).
    pub marks: &'a [(f64, f64, String)],
    /// A horizontal interval `(y, estimate, lo, hi, label)` in x (a break-even budget and
    /// its confidence interval), black, with its label in the legend; a bound that is not
    /// finite runs to the axis' end, an estimate that is not finite is not marked.
    pub interval: Option<(f64, f64, f64, f64, &'a str)>,
}

/// The x positions of every point of `series`, sorted, without repeats.
pub(super) fn xs_of(series: &[Series]) -> Vec<f64> {
    let mut xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p[0]))
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    xs
}

/// A tick label of a value: an integer without decimals, else up to three significant
/// decimals.
pub(super) fn value_label(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

pub(super) fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &LineChart,
    series: &[Series],
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    draw_line_chart(root, c, series)?;
    root.present()
}

/// Draws one line chart into `root` (filled white by the caller; not presented).
pub(super) fn draw_line_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &LineChart,
    series: &[Series],
) -> Drawn<DB> {
    let xs = xs_of(series);
    let (lo, hi) = match (xs.first(), xs.last()) {
        (Some(&a), Some(&b)) => (a / 1.25, b * 1.25),
        _ => (1.0, 10.0),
    };
    let top = series
        .iter()
        .flat_map(|s| s.points.iter().flat_map(|p| [p[1], p[3]]))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let y_hi = if top > 0.0 {
        (top * 1.1).min(c.y_max.max(top))
    } else {
        c.y_max.max(1.0)
    };
    let rest = text_block(root, c.title, FONT_TITLE, None)?;
    let items: Vec<LegendItem> = series
        .iter()
        .enumerate()
        .map(|(k, s)| LegendItem {
            label: s.name.clone(),
            sample: Sample::Line(SeriesStyle::nth(k)),
        })
        .chain(c.interval.map(|i| LegendItem {
            label: i.4.to_string(),
            sample: Sample::Line(interval_style()),
        }))
        .collect();
    let plot = with_legend(&rest, &items, (MARGIN + Y_LABEL_AREA) as i32)?;
    let (plot, y_label) = y_title(&plot, c.y_label)?;
    let mut chart = ChartBuilder::on(&plot)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d((lo..hi).log_scale().with_key_points(xs.clone()), 0f64..y_hi)?;
    let mut mesh = chart.configure_mesh();
    print_mesh(&mut mesh);
    mesh.x_desc(c.x_label)
        .y_desc(y_label)
        .x_labels(xs.len().max(1))
        .y_labels(6)
        .x_label_formatter(&|x| value_label(*x))
        .disable_mesh()
        .draw()?;
    for (k, s) in series.iter().enumerate() {
        let style = SeriesStyle::nth(k);
        let band: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p[2].is_finite() && p[3].is_finite())
            .map(|p| (p[0], p[2]))
            .chain(
                s.points
                    .iter()
                    .rev()
                    .filter(|p| p[2].is_finite() && p[3].is_finite())
                    .map(|p| (p[0], p[3])),
            )
            .collect();
        if band.len() >= 4 {
            chart.draw_series(std::iter::once(Polygon::new(
                band,
                style.colour.mix(0.15).filled(),
            )))?;
        }
    }
    for (k, s) in series.iter().enumerate() {
        let line: Vec<(f64, f64)> = s.points.iter().map(|p| (p[0], p[1])).collect();
        draw_styled(&mut chart, &line, SeriesStyle::nth(k))?;
    }
    if let Some((y, est, a, b, _)) = c.interval {
        let clamp = |x: f64, end: f64| if x.is_finite() { x.clamp(lo, hi) } else { end };
        let (a, b) = (clamp(a, lo), clamp(b, hi));
        let style = interval_style();
        draw_styled(
            &mut chart,
            &[(a, y), (b, y)],
            SeriesStyle {
                marker: None,
                ..style
            },
        )?;
        let whisker = 0.03 * y_hi;
        for x in [a, b] {
            draw_styled(
                &mut chart,
                &[(x, y - whisker), (x, y + whisker)],
                SeriesStyle {
                    marker: None,
                    ..style
                },
            )?;
        }
        if est.is_finite() {
            draw_styled(&mut chart, &[(est.clamp(lo, hi), y)], style)?;
        }
    }
    for (x, y, text) in c.marks {
        chart.draw_series(std::iter::once(Text::new(
            text.clone(),
            (*x, y.min(y_hi)),
            ("sans-serif", FONT_TICK)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Bottom)),
        )))?;
    }
    Ok(())
}

/// The style of a [`LineChart::interval`]: black, solid, a diamond at the estimate.
pub(super) fn interval_style() -> SeriesStyle {
    SeriesStyle {
        colour: BLACK,
        marker: Some(Marker::Diamond),
        dash: None,
        width: SeriesStyle::nth(0).width,
    }
}

/// Writes `NAME.{svg,pdf,png}` into `dir` (a column wide): each series as a line of means
/// with markers and a shaded band, against a logarithmic x axis with a tick at every x of
/// the data.
pub fn lines(dir: &Path, chart: &LineChart, series: &[Series]) -> Result<(), FigureError> {
    write_figure(dir, chart.name, (Width::Column.units(), inches(3.0)), |r| {
        draw_lines(r, chart, series).map_err(|e| e.to_string())
    })
}

/// Writes `NAME.{svg,pdf,png}` into `dir` (a column wide): one [`lines`] chart per
/// panel, stacked, each with its own title, y axis and legend (for quantities that do
/// not share a unit, e.g. the three behaviours' fitness definitions). `name` is the file
/// stem; the panels' own `name`s are not used.
pub fn line_panels(
    dir: &Path,
    name: &str,
    panels: &[(LineChart, Vec<Series>)],
) -> Result<(), FigureError> {
    let height = inches(2.4) * panels.len().max(1) as u32;
    write_figure(dir, name, (Width::Column.units(), height), |root| {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, (chart, series)) in areas.iter().zip(panels) {
            draw_line_chart(area, chart, series).map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())
    })
}
