//! Axes: y titles that never get cut, print mesh style, integer and category ticks, and
//! horizontal grid lines.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

/// The y-axis title for a plot in `area`: `label` beside the axis when it fits along the
/// plot's height, else `""` and the label as a line above the plot (returned area below
/// it), so a long label is never cut.
pub(super) fn y_title<'l, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &'l str,
) -> AreaResult<DB, (DrawingArea<DB, Shift>, &'l str)> {
    let (_, h) = area.dim_in_pixel();
    let font = ("sans-serif", FONT_LABEL).into_font().color(&BLACK);
    let w = area.estimate_text_size(label, &font).map_or(0, |(w, _)| w);
    if w + 2 * MARGIN + X_LABEL_AREA <= h {
        Ok((area.clone(), label))
    } else {
        Ok((
            text_block(area, label, FONT_LABEL, Some(MARGIN as i32))?,
            "",
        ))
    }
}

/// The shared style of every axis: outward tick marks, labels off the axis line, print
/// fonts, a thin black axis line.
pub(super) fn print_mesh<X, Y, DB>(mesh: &mut plotters::chart::MeshStyle<'_, '_, X, Y, DB>)
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
    DB: DrawingBackend,
{
    mesh.set_all_tick_mark_size(TICK)
        .axis_style(BLACK.stroke_width(1))
        .label_style(("sans-serif", FONT_TICK))
        .axis_desc_style(("sans-serif", FONT_LABEL));
}

/// Label areas around a plot, units: under the x axis (tick, labels, title) and left of
/// the y axis.
pub(super) const X_LABEL_AREA: u32 = 27 * UNITS_PER_PT;
pub(super) const Y_LABEL_AREA: u32 = 30 * UNITS_PER_PT;
/// Margin around a plot, units.
pub(super) const MARGIN: u32 = 5 * UNITS_PER_PT;

/// Integer tick positions from 0 to `max` (inclusive): a step of 1, 2, 5, 10, 20, 50,
/// 100, … (the steps plotters chooses) giving at most `most` + 1 ticks.
pub fn integer_ticks(max: usize, most: usize) -> Vec<f64> {
    let most = most.max(1);
    let step = (0..19u32)
        .flat_map(|e| {
            let p = 10usize.pow(e);
            [p, 2 * p, 5 * p]
        })
        .find(|&step| max / step <= most)
        .unwrap_or(max.max(1));
    (0..=max).step_by(step).map(|t| t as f64).collect()
}

/// The label of a category axis (one category per integer position): the name at `x`, or
/// nothing between positions.
pub(super) fn category_label(names: &[String], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() < 1e-6 && i >= 0.0 {
        names.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// An integer axis label: the number, or nothing between integers.
pub(super) fn integer_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        String::new()
    }
}

/// How many labels to ask plotters for on an axis from 0 to `max` so that it picks the
/// step of `ticks` (it takes the smallest 1-2-5 step with at most that many labels).
pub(super) fn label_count(max: f64, ticks: &[f64]) -> usize {
    let step = ticks.get(1).map_or(1.0, |t| t - ticks[0]);
    (max / step).floor() as usize + 1
}

/// A linear axis over `range` with ticks (and labels) exactly at `keys`.
pub(super) struct KeyTicks {
    range: std::ops::Range<f64>,
    keys: Vec<f64>,
}

impl KeyTicks {
    pub(super) fn new(range: std::ops::Range<f64>, keys: Vec<f64>) -> Self {
        KeyTicks { range, keys }
    }
}

impl plotters::coord::ranged1d::Ranged for KeyTicks {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.range.end - self.range.start;
        let r = if span > 0.0 {
            (value - self.range.start) / span
        } else {
            0.5
        };
        limit.0 + (r * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.keys.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.clone()
    }
}

/// Light horizontal grid lines at `ticks` across the chart's x range.
pub(super) fn y_grid<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ticks: &[f64],
) -> Drawn<DB> {
    let (x0, x1) = (chart.x_range().start, chart.x_range().end);
    chart.draw_series(
        ticks
            .iter()
            .map(|&y| PathElement::new(vec![(x0, y), (x1, y)], BLACK.mix(0.12).stroke_width(1))),
    )?;
    Ok(())
}
