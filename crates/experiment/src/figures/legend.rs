//! Legends under a plot (laid out in rows, labels wider than the figure wrapped) and
//! wrapped text blocks and notes.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::*;

/// One entry of a legend under a plot.
#[derive(Clone, Debug)]
pub struct LegendItem {
    /// Text.
    pub label: String,
    /// The sample drawn before the text.
    pub sample: Sample,
}

/// What a legend entry shows.
#[derive(Clone, Copy, Debug)]
pub enum Sample {
    /// A line (with its marker) in a series style.
    Line(SeriesStyle),
    /// A filled box (with an outline in the same colour).
    Patch(RGBColor),
    /// A dot.
    Dot(RGBColor),
}

/// Sample width, gap after the sample and between entries, row height; units.
pub(super) const SAMPLE_W: i32 = 16 * UNITS_PER_PT as i32;
pub(super) const SAMPLE_GAP: i32 = 3 * UNITS_PER_PT as i32;
pub(super) const ITEM_GAP: i32 = 9 * UNITS_PER_PT as i32;
pub(super) const ROW_H: i32 = 10 * UNITS_PER_PT as i32;

pub(super) fn tick_font() -> TextStyle<'static> {
    ("sans-serif", FONT_TICK).into_font().color(&BLACK)
}

/// Where a legend entry goes: its x and first row, and its label's lines (one unless the
/// label is wider than the legend, when it is wrapped and the entry has rows of its own).
pub(super) struct LegendSlot {
    x: i32,
    row: i32,
    lines: Vec<String>,
}

/// Positions of legend entries laid out in rows across `width` units.
pub(super) fn legend_layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[LegendItem],
    width: i32,
) -> Vec<LegendSlot> {
    let font = tick_font();
    let text_room = (width - SAMPLE_W - SAMPLE_GAP).max(1);
    let (mut x, mut row) = (0, 0);
    items
        .iter()
        .map(|it| {
            let w = area
                .estimate_text_size(&it.label, &font)
                .map_or(it.label.len() as i32 * 8, |(w, _)| w as i32);
            if w > text_room {
                // A label wider than the legend: rows of its own, wrapped.
                if x > 0 {
                    row += 1;
                }
                let lines = wrap(area, &it.label, &font, text_room as u32);
                let slot = LegendSlot { x: 0, row, lines };
                row += slot.lines.len() as i32;
                x = 0;
                return slot;
            }
            let need = SAMPLE_W + SAMPLE_GAP + w;
            if x > 0 && x + need > width {
                x = 0;
                row += 1;
            }
            let slot = LegendSlot {
                x,
                row,
                lines: vec![it.label.clone()],
            };
            x += need + ITEM_GAP;
            slot
        })
        .collect()
}

/// Height, units, of the legend of `items` across `width` units (0 without items).
pub(super) fn legend_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[LegendItem],
    width: i32,
) -> u32 {
    legend_layout(area, items, width).last().map_or(0, |s| {
        ((s.row + s.lines.len() as i32) * ROW_H) as u32 + UNITS_PER_PT * 4
    })
}

/// Draws `items` in rows across `area` (from its top left, indented by `left` units).
pub(super) fn draw_legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[LegendItem],
    left: i32,
) -> Drawn<DB> {
    let width = area.dim_in_pixel().0 as i32 - left;
    let font = tick_font().pos(Pos::new(HPos::Left, VPos::Center));
    for (it, slot) in items.iter().zip(legend_layout(area, items, width)) {
        let x = slot.x + left;
        let y = slot.row * ROW_H + ROW_H / 2 + UNITS_PER_PT as i32 * 2;
        match it.sample {
            Sample::Line(s) => {
                if s.width > 0 {
                    let st = s.colour.stroke_width(s.width);
                    match s.dash {
                        None => {
                            area.draw(&PathElement::new(vec![(x, y), (x + SAMPLE_W, y)], st))?
                        }
                        Some((dash, gap)) => {
                            let mut a = x;
                            while a < x + SAMPLE_W {
                                let b = (a + dash as i32).min(x + SAMPLE_W);
                                area.draw(&PathElement::new(vec![(a, y), (b, y)], st))?;
                                a = b + gap as i32;
                            }
                        }
                    }
                }
                if let Some(m) = s.marker {
                    let c = (x + SAMPLE_W / 2, y);
                    let pts: Vec<(i32, i32)> = m
                        .outline(MARKER_R)
                        .into_iter()
                        .map(|(dx, dy)| (c.0 + dx, c.1 + dy))
                        .collect();
                    area.draw(&Polygon::new(pts.clone(), s.colour.filled()))?;
                }
            }
            Sample::Patch(c) => {
                let h = ROW_H / 3;
                area.draw(&Rectangle::new(
                    [(x + 2, y - h), (x + SAMPLE_W - 2, y + h)],
                    c.mix(0.35).filled(),
                ))?;
                area.draw(&Rectangle::new(
                    [(x + 2, y - h), (x + SAMPLE_W - 2, y + h)],
                    c.stroke_width(LINE),
                ))?;
            }
            Sample::Dot(c) => {
                area.draw(&Circle::new(
                    (x + SAMPLE_W / 2, y),
                    MARKER_R as i32,
                    c.filled(),
                ))?;
            }
        }
        for (i, line) in slot.lines.iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (x + SAMPLE_W + SAMPLE_GAP, y + i as i32 * ROW_H),
                font.clone(),
            ))?;
        }
    }
    Ok(())
}

/// `text` broken at spaces into lines of at most `width` units in `font` (never before a
/// `%`, so "95 %" stays on one line).
pub(super) fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle,
    width: u32,
) -> Vec<String> {
    let fits = |s: &str| {
        area.estimate_text_size(s, font)
            .map_or(s.len() as u32 * 9 <= width, |(w, _)| w <= width)
    };
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if word.starts_with('%') || fits(&format!("{l} {word}")) => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Draws `text` wrapped to the width of `area` at its top (centred, or from `left` units
/// when given) in `size` units, and returns the area below it.
pub(super) fn text_block<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
    left: Option<i32>,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    if text.is_empty() {
        return Ok(area.clone());
    }
    let (w, _) = area.dim_in_pixel();
    let font = ("sans-serif", size).into_font().color(&BLACK);
    let margin = 6 * UNITS_PER_PT;
    let lines = wrap(area, text, &font, w.saturating_sub(2 * margin));
    let lh = (size / PLOTTERS_FONT * 1.25).round() as i32;
    let h = lh * lines.len() as i32 + UNITS_PER_PT as i32 * 3;
    let (top, rest) = area.split_vertically(h);
    let (x, hpos) = match left {
        Some(l) => (l, HPos::Left),
        None => (w as i32 / 2, HPos::Center),
    };
    for (i, l) in lines.iter().enumerate() {
        top.draw(&Text::new(
            l.clone(),
            (x, UNITS_PER_PT as i32 * 2 + i as i32 * lh),
            font.clone().pos(Pos::new(hpos, VPos::Top)),
        ))?;
    }
    Ok(rest)
}

/// Splits `area` into the plot above and the legend of `items` under it (drawn), with the
/// legend's entries starting at `left` units.
pub(super) fn with_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[LegendItem],
    left: i32,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let lh = legend_height(area, items, w as i32 - left);
    if lh == 0 {
        return Ok(area.clone());
    }
    let (plot, legend) = area.split_vertically(h.saturating_sub(lh));
    draw_legend_row(&legend, items, left)?;
    Ok(plot)
}

/// What drawing into an area gives: `T`, or the backend's error.
pub(super) type AreaResult<DB, T> =
    Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Height, units, of `text` wrapped across `area` in `size` units (0 when empty).
pub(super) fn text_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> u32 {
    if text.is_empty() {
        return 0;
    }
    let (w, _) = area.dim_in_pixel();
    let font = ("sans-serif", size).into_font().color(&BLACK);
    let lines = wrap(area, text, &font, w.saturating_sub(12 * UNITS_PER_PT)).len();
    (size / PLOTTERS_FONT * 1.25).round() as u32 * lines as u32 + UNITS_PER_PT * 3
}

/// Splits `area` into the part above and `text` drawn wrapped at its bottom.
pub(super) fn with_note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let h = text_height(area, text, FONT_TICK);
    if h == 0 {
        return Ok(area.clone());
    }
    let (_, total) = area.dim_in_pixel();
    let (main, note) = area.split_vertically(total.saturating_sub(h));
    text_block(&note, text, FONT_TICK, Some(MARGIN as i32))?;
    Ok(main)
}
