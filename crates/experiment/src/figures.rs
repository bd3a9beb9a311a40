//! Figures of a study, sized for print, drawn with plotters as SVG; the PDF (a vector
//! file a LaTeX user includes) is converted from that SVG with svg2pdf, and the PNG
//! rendered from it with resvg at 300 dpi, both with the embedded DejaVu Sans font, so the
//! three look the same and render on machines without system fonts. Every figure goes
//! through [`write_figure`], so a new figure gets that for free.
//!
//! Print conventions, shared by every figure:
//! - a figure is one journal column ([`Width::Column`], 3.5 in) or a page ([`Width::Page`],
//!   7 in) wide; SVG user units are half points ([`UNITS_PER_PT`]) and the SVG states its
//!   physical size, so text is 7–9 pt at that width ([`FONT_TICK`], [`FONT_LABEL`],
//!   [`FONT_TITLE`]);
//! - axes have outward tick marks with the labels off the axis line; axes that count things
//!   (generations, objects, budgets) get integer ticks with integer labels
//!   ([`integer_ticks`]);
//! - series take the Okabe–Ito colour-blind-safe palette ([`SERIES_COLOURS`]) and differ by
//!   marker ([`Marker`]) and dash pattern ([`DASHES`]) as well, so they stay apart in grey
//!   print and under colour-vision deficiencies (tested through a deuteranopia simulation);
//! - legends sit under the plot, never over the data.
//!
//! - `fitness`: best fitness per generation, one panel per behaviour, each run dashed and
//!   the mean over runs bold, beside the population's mean fitness (mean over runs).
//! - `posteval`: post-evaluation score distribution per team (box: quartiles, line: median,
//!   diamond: mean, whiskers: min–max, dots: trials).
//! - `sweep`: team score per cell of a sweep, generalist pairs vs in-order
//!   dropper–collector pairs (one dot per run, bar: mean); one key: its values at their
//!   positions; several keys: one panel (facet) per value of all keys but the last.
//! - `heatmap`: occupancy of the arena per role, at equal scale in x and y, every panel on
//!   one colour scale, with a colour bar.
//! - `team_size`: score per robot against team size (log2 axis labelled with the
//!   sizes), a colour and marker per team kind, solid for the fixed arena and dashed for
//!   the density arena.
//! - `lines`: series of means with a shaded band (e.g. a 95 % confidence interval)
//!   against a logarithmic x axis with a tick at every x of the data (the `budget` study's
//!   figures).
//!
//! This module only draws: it never reads results files.

use std::path::Path;
use std::sync::{Arc, Once, OnceLock};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;
use resvg::{tiny_skia, usvg};

use crate::files::{self, FileError};

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid by construction; a failure would show as missing text.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// SVG user units per typographic point (1/72 in): figures are drawn in half points.
pub const UNITS_PER_PT: u32 = 2;
/// Resolution of the PNGs, dots per inch.
pub const PNG_DPI: f32 = 300.0;
/// plotters' SVG backend writes a font of size `s` (whole units: axis labels drop the
/// fraction) as `font-size` `s / 1.24`: the sizes below are what to ask plotters for.
/// (Its text measure at `s` is close to the width the SVG renders.)
const PLOTTERS_FONT: f64 = 1.24;
/// Tick labels and legend text: 7.3 pt in the SVG (18 / 1.24 / 2).
pub const FONT_TICK: f64 = 18.0;
/// Axis titles: 8.1 pt in the SVG.
pub const FONT_LABEL: f64 = 20.0;
/// Figure and panel titles: 8.9 pt in the SVG.
pub const FONT_TITLE: f64 = 22.0;
/// Outward tick marks, units (2 pt; plotters puts the labels twice that far off the axis).
const TICK: i32 = 2 * UNITS_PER_PT as i32;
/// Lines of series, units (1 pt).
const LINE: u32 = UNITS_PER_PT;
/// Pixel scale of the PNGs relative to the SVG's CSS pixels (96 per inch).
pub const PNG_ZOOM: f32 = PNG_DPI / 96.0;

/// Width of a figure on a journal page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    /// One column: 3.5 in.
    Column,
    /// Two columns (a page's text width): 7 in.
    Page,
}

impl Width {
    /// Width, inches.
    pub const fn inches(self) -> f64 {
        match self {
            Width::Column => 3.5,
            Width::Page => 7.0,
        }
    }

    /// Width, SVG units.
    pub const fn units(self) -> u32 {
        match self {
            Width::Column => 252 * UNITS_PER_PT,
            Width::Page => 504 * UNITS_PER_PT,
        }
    }
}

/// Units of `inches`.
fn inches(inches: f64) -> u32 {
    (inches * 72.0 * UNITS_PER_PT as f64).round() as u32
}

/// The colour-blind-safe palette of Okabe and Ito (2008): black, orange, sky blue, bluish
/// green, yellow, blue, vermillion, reddish purple.
pub const OKABE_ITO: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(240, 228, 66),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
];

/// Colours of series in order (Okabe–Ito without black and yellow, the two that vanish on
/// the white paper or against the black mean lines).
pub const SERIES_COLOURS: [RGBColor; 6] = [
    OKABE_ITO[5],
    OKABE_ITO[6],
    OKABE_ITO[3],
    OKABE_ITO[7],
    OKABE_ITO[1],
    OKABE_ITO[2],
];

/// Team groups: generalist pairs (blue), in-order dropper–collector pairs (vermillion),
/// other combinations (grey).
const GROUP_COLOURS: [RGBColor; 3] = [OKABE_ITO[5], OKABE_ITO[6], RGBColor(136, 136, 136)];

/// Grey of every run when there are more runs than [`SERIES_COLOURS`].
const MANY_RUNS: RGBColor = RGBColor(140, 140, 140);

/// Marker shapes, one per series (in the order of [`SERIES_COLOURS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// A disc.
    Circle,
    /// A square.
    Square,
    /// A triangle pointing up.
    TriangleUp,
    /// A diamond.
    Diamond,
    /// A triangle pointing down.
    TriangleDown,
    /// A hexagon.
    Hexagon,
}

/// Markers of series `0, 1, …` (cycling).
pub const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Square,
    Marker::TriangleUp,
    Marker::Diamond,
    Marker::TriangleDown,
    Marker::Hexagon,
];

impl Marker {
    /// The outline of the marker of radius `r` around (0, 0), backend units (y down).
    fn outline(self, r: f64) -> Vec<(i32, i32)> {
        let poly = |n: usize, start: f64, k: f64| -> Vec<(i32, i32)> {
            (0..n)
                .map(|i| {
                    let a = start + std::f64::consts::TAU * i as f64 / n as f64;
                    (
                        (k * r * a.cos()).round() as i32,
                        (-k * r * a.sin()).round() as i32,
                    )
                })
                .collect()
        };
        use std::f64::consts::FRAC_PI_2;
        match self {
            Marker::Circle => poly(16, 0.0, 1.0),
            Marker::Square => poly(4, FRAC_PI_2 / 2.0, 1.15),
            Marker::TriangleUp => poly(3, FRAC_PI_2, 1.3),
            Marker::Diamond => poly(4, 0.0, 1.3),
            Marker::TriangleDown => poly(3, -FRAC_PI_2, 1.3),
            Marker::Hexagon => poly(6, 0.0, 1.1),
        }
    }
}

/// Dash patterns of series `0, 1, …` (cycling): (dash, gap), units; `None` is solid.
pub const DASHES: [Option<(u32, u32)>; 6] = [
    None,
    Some((10, 5)),
    Some((3, 4)),
    Some((16, 5)),
    Some((6, 3)),
    Some((2, 7)),
];

/// How series number `k` is drawn: colour, marker and dash pattern.
#[derive(Clone, Copy, Debug)]
pub struct SeriesStyle {
    /// Colour.
    pub colour: RGBColor,
    /// Marker at the data points (`None`: no markers).
    pub marker: Option<Marker>,
    /// Dash pattern (`None`: solid).
    pub dash: Option<(u32, u32)>,
    /// Line width, units (0: no line).
    pub width: u32,
}

impl SeriesStyle {
    /// The `k`-th series' style: [`SERIES_COLOURS`], [`MARKERS`] and [`DASHES`] in step.
    pub fn nth(k: usize) -> Self {
        SeriesStyle {
            colour: SERIES_COLOURS[k % SERIES_COLOURS.len()],
            marker: Some(MARKERS[k % MARKERS.len()]),
            dash: DASHES[k % DASHES.len()],
            width: LINE,
        }
    }
}

/// Marker radius, units (2.5 pt).
const MARKER_R: f64 = 2.5 * UNITS_PER_PT as f64;

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws the line of `points` in `style` (solid or dashed) and its markers on `chart`.
fn draw_styled<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: &[(X::ValueType, Y::ValueType)],
    style: SeriesStyle,
) -> DrawResult<DB>
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
    X::ValueType: Clone + 'static,
    Y::ValueType: Clone + 'static,
{
    if style.width > 0 {
        let s = style.colour.stroke_width(style.width);
        match style.dash {
            None => {
                chart.draw_series(LineSeries::new(points.iter().cloned(), s))?;
            }
            Some((dash, gap)) => {
                chart.draw_series(DashedLineSeries::new(points.iter().cloned(), dash, gap, s))?;
            }
        }
    }
    if let Some(m) = style.marker {
        let outline = m.outline(MARKER_R);
        let c = style.colour;
        chart.draw_series(points.iter().cloned().map(|p| {
            EmptyElement::at(p)
                + Polygon::new(outline.clone(), c.filled())
                + PathElement::new(
                    outline
                        .iter()
                        .chain(&outline[..1])
                        .copied()
                        .collect::<Vec<_>>(),
                    WHITE.stroke_width(1),
                )
        }))?;
    }
    Ok(())
}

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
const SAMPLE_W: i32 = 16 * UNITS_PER_PT as i32;
const SAMPLE_GAP: i32 = 3 * UNITS_PER_PT as i32;
const ITEM_GAP: i32 = 9 * UNITS_PER_PT as i32;
const ROW_H: i32 = 10 * UNITS_PER_PT as i32;

fn tick_font() -> TextStyle<'static> {
    ("sans-serif", FONT_TICK).into_font().color(&BLACK)
}

/// Where a legend entry goes: its x and first row, and its label's lines (one unless the
/// label is wider than the legend, when it is wrapped and the entry has rows of its own).
struct LegendSlot {
    x: i32,
    row: i32,
    lines: Vec<String>,
}

/// Positions of legend entries laid out in rows across `width` units.
fn legend_layout<DB: DrawingBackend>(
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
fn legend_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[LegendItem],
    width: i32,
) -> u32 {
    legend_layout(area, items, width).last().map_or(0, |s| {
        ((s.row + s.lines.len() as i32) * ROW_H) as u32 + UNITS_PER_PT * 4
    })
}

/// Draws `items` in rows across `area` (from its top left, indented by `left` units).
fn draw_legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[LegendItem],
    left: i32,
) -> DrawResult<DB> {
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
fn wrap<DB: DrawingBackend>(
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
fn text_block<DB: DrawingBackend>(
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
fn with_legend<DB: DrawingBackend>(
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
type AreaResult<DB, T> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The y-axis title for a plot in `area`: `label` beside the axis when it fits along the
/// plot's height, else `""` and the label as a line above the plot (returned area below
/// it), so a long label is never cut.
fn y_title<'l, DB: DrawingBackend>(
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
fn print_mesh<X, Y, DB>(mesh: &mut plotters::chart::MeshStyle<'_, '_, X, Y, DB>)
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
const X_LABEL_AREA: u32 = 27 * UNITS_PER_PT;
const Y_LABEL_AREA: u32 = 30 * UNITS_PER_PT;
/// Margin around a plot, units.
const MARGIN: u32 = 5 * UNITS_PER_PT;

/// SVG parsing options with the embedded DejaVu Sans as every sans-serif font.
fn svg_options() -> &'static usvg::Options<'static> {
    static OPTIONS: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut o = usvg::Options::default();
        let db = o.fontdb_mut();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.load_font_data(dejavu::sans::bold().to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        o.font_family = "DejaVu Sans".into();
        o
    })
}

/// Renders SVG text to pixels at `zoom` × its size in CSS pixels (deterministic: same SVG,
/// same pixels).
pub fn rasterize(svg: &str, zoom: f32) -> Result<tiny_skia::Pixmap, String> {
    let tree = usvg::Tree::from_str(svg, svg_options()).map_err(|e| e.to_string())?;
    render(&tree, zoom)
}

fn render(tree: &usvg::Tree, zoom: f32) -> Result<tiny_skia::Pixmap, String> {
    let size = tree
        .size()
        .to_int_size()
        .scale_by(zoom)
        .ok_or("empty figure")?;
    let mut pixmap =
        tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("figure too large")?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        tree,
        tiny_skia::Transform::from_scale(zoom, zoom),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap)
}

/// The PDF of an SVG tree: its physical size, text embedded (subset DejaVu Sans).
fn to_pdf(tree: &usvg::Tree) -> Result<Vec<u8>, String> {
    let mut pdf = svg2pdf::to_pdf(
        tree,
        svg2pdf::ConversionOptions::default(),
        // usvg measures in CSS pixels (96 per inch).
        svg2pdf::PageOptions { dpi: 96.0 },
    )
    .map_err(|e| e.to_string())?;
    sort_resource_entries(&mut pdf);
    Ok(pdf)
}

/// svg2pdf lists a page's resources (`/XObject << /xo3 14 0 R … >>`) from a hash map, in
/// an order that changes from run to run. Sorts the entries of every such dictionary
/// outside the streams: the same lines in another order, so the file keeps its length and
/// its cross-reference offsets stay valid, and the same figure gives the same bytes.
fn sort_resource_entries(pdf: &mut [u8]) {
    fn find(h: &[u8], needle: &[u8], from: usize) -> Option<usize> {
        h.get(from..)?
            .windows(needle.len())
            .position(|w| w == needle)
            .map(|p| p + from)
    }
    let mut at = 0;
    while let Some(open) = find(pdf, b" <<\n", at) {
        // Skip streams (compressed bytes).
        if let Some(s) = find(pdf, b"stream\n", at).filter(|&s| s < open) {
            at = find(pdf, b"endstream", s).map_or(pdf.len(), |e| e + 9);
            continue;
        }
        let start = open + 4;
        let Some(close) = find(pdf, b">>", start) else {
            break;
        };
        // The block's lines, up to the line holding `>>`.
        let end = pdf[..close]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(start, |p| p + 1);
        if end > start {
            let block = &pdf[start..end];
            let mut lines: Vec<&[u8]> = block.split_inclusive(|&b| b == b'\n').collect();
            let entries = lines.iter().all(|l| {
                let t = l.trim_ascii_start();
                t.starts_with(b"/") && !t.windows(2).any(|w| w == b"<<")
            });
            if entries && lines.len() > 1 {
                let key = |l: &[u8]| {
                    let name: Vec<u8> = l
                        .trim_ascii_start()
                        .iter()
                        .take_while(|b| !b.is_ascii_whitespace())
                        .copied()
                        .collect();
                    (name.len(), name)
                };
                lines.sort_by_key(|l| key(l));
                let sorted: Vec<u8> = lines.concat();
                pdf[start..end].copy_from_slice(&sorted);
            }
        }
        at = start;
    }
}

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
fn category_label(names: &[String], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() < 1e-6 && i >= 0.0 {
        names.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// An integer axis label: the number, or nothing between integers.
fn integer_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        String::new()
    }
}

/// How many labels to ask plotters for on an axis from 0 to `max` so that it picks the
/// step of `ticks` (it takes the smallest 1-2-5 step with at most that many labels).
fn label_count(max: f64, ticks: &[f64]) -> usize {
    let step = ticks.get(1).map_or(1.0, |t| t - ticks[0]);
    (max / step).floor() as usize + 1
}

/// A linear axis over `range` with ticks (and labels) exactly at `keys`.
struct KeyTicks {
    range: std::ops::Range<f64>,
    keys: Vec<f64>,
}

impl KeyTicks {
    fn new(range: std::ops::Range<f64>, keys: Vec<f64>) -> Self {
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
fn y_grid<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ticks: &[f64],
) -> DrawResult<DB> {
    let (x0, x1) = (chart.x_range().start, chart.x_range().end);
    chart.draw_series(
        ticks
            .iter()
            .map(|&y| PathElement::new(vec![(x0, y), (x1, y)], BLACK.mix(0.12).stroke_width(1))),
    )?;
    Ok(())
}

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Drawing failed.
    #[error("cannot draw figure {name}: {message}")]
    Draw {
        /// Figure name.
        name: String,
        /// Backend message.
        message: String,
    },
    /// Writing failed.
    #[error(transparent)]
    File(#[from] FileError),
}

/// The SVG text of a figure of `size` units drawn by `draw`, stating its physical size
/// (width and height in points; the view box in units).
pub fn svg_of(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<String, String> {
    register_font();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(&root)?;
    }
    let plain = format!("<svg width=\"{}\" height=\"{}\" ", size.0, size.1);
    let physical = format!(
        "<svg width=\"{}pt\" height=\"{}pt\" ",
        size.0 as f64 / UNITS_PER_PT as f64,
        size.1 as f64 / UNITS_PER_PT as f64
    );
    Ok(svg.replacen(&plain, &physical, 1))
}

/// Draws with `draw` into `dir/name.svg` (`size` in units, [`UNITS_PER_PT`]), converts it
/// into `dir/name.pdf` and renders it at [`PNG_DPI`] into `dir/name.png`; each written
/// atomically.
pub fn write_figure(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    svg_pdf_png(&dir.join(format!("{name}.svg")), size, draw)
}

/// Draws with `draw` into the SVG file `svg_path` and writes the PDF and the PNG next to
/// it (same name, `.pdf`, `.png`); all written atomically.
fn svg_pdf_png(
    svg_path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    let dir = svg_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| FileError::new("cannot create folder", dir, e))?;
    let name = svg_path
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "figure".into());
    let err = |message: String| FigureError::Draw {
        name: name.clone(),
        message,
    };
    let svg = svg_of(size, draw).map_err(err)?;
    let tree = Arc::new(usvg::Tree::from_str(&svg, svg_options()).map_err(|e| err(e.to_string()))?);
    let png = render(&tree, PNG_ZOOM)
        .map_err(err)?
        .encode_png()
        .map_err(|e| err(e.to_string()))?;
    let pdf = to_pdf(&tree).map_err(err)?;
    files::write_atomic(&svg_path.with_extension("png"), &png)?;
    files::write_atomic(&svg_path.with_extension("pdf"), &pdf)?;
    files::write_atomic(svg_path, svg.as_bytes())?;
    Ok(())
}

/// Height, units, of `text` wrapped across `area` in `size` units (0 when empty).
fn text_height<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> u32 {
    if text.is_empty() {
        return 0;
    }
    let (w, _) = area.dim_in_pixel();
    let font = ("sans-serif", size).into_font().color(&BLACK);
    let lines = wrap(area, text, &font, w.saturating_sub(12 * UNITS_PER_PT)).len();
    (size / PLOTTERS_FONT * 1.25).round() as u32 * lines as u32 + UNITS_PER_PT * 3
}

/// Splits `area` into the part above and `text` drawn wrapped at its bottom.
fn with_note<DB: DrawingBackend>(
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

/// One behaviour's panel: title, y-axis label, fitness per generation per run.
pub struct FitnessPanel {
    /// Panel title.
    pub title: String,
    /// Y-axis label (with unit).
    pub y_label: String,
    /// Per run, the best fitness of each generation.
    pub runs: Vec<Vec<f64>>,
    /// Per run, the population's mean fitness of each generation (may be empty: then the
    /// panel has no population line).
    pub population: Vec<Vec<f64>>,
    /// Highest possible fitness (top labelled tick).
    pub y_top: f64,
}

/// One team's scores.
pub struct TeamScores {
    /// Team name (x label).
    pub name: String,
    /// One score per trial.
    pub scores: Vec<f64>,
    /// Colour group: 0 generalist pairs, 1 in-order dropper–collector pairs, 2 other
    /// dropper–collector combinations.
    pub group: usize,
}

/// Style of run `k` of `runs`: a thin dashed line in the series colours for up to six
/// runs, one grey for more (the legend then has one entry, in that grey).
fn run_style(k: usize, runs: usize) -> SeriesStyle {
    SeriesStyle {
        colour: if runs > SERIES_COLOURS.len() {
            MANY_RUNS
        } else {
            SERIES_COLOURS[k % SERIES_COLOURS.len()]
        },
        marker: None,
        dash: Some((6, 4)),
        width: 1,
    }
}

/// The mean over runs of the best of each generation: bold, solid, black.
const BEST_MEAN: SeriesStyle = SeriesStyle {
    colour: RGBColor(0, 0, 0),
    marker: None,
    dash: None,
    width: 3 * UNITS_PER_PT / 2,
};

/// The mean over runs of the population's mean fitness: bold, dotted, black.
const POPULATION_MEAN: SeriesStyle = SeriesStyle {
    colour: RGBColor(0, 0, 0),
    marker: None,
    dash: Some((3, 3)),
    width: 3 * UNITS_PER_PT / 2,
};

/// Why the best of a generation can fall although the best individual is kept.
pub const BEST_CAN_DROP: &str = "Best of generation: the highest of one evaluation per \
individual on random trials. The best individual is kept unchanged (elitism) but evaluated \
again on new trials every generation, so the best of a generation can drop.";

/// Mean over runs of each generation of `runs` (as far as any run has it).
fn mean_over_runs(runs: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let gens = runs.iter().map(Vec::len).max().unwrap_or(0);
    (0..gens)
        .filter_map(|g| {
            let v: Vec<f64> = runs.iter().filter_map(|r| r.get(g).copied()).collect();
            (!v.is_empty()).then(|| (g as f64, v.iter().sum::<f64>() / v.len() as f64))
        })
        .collect()
}

fn draw_fitness<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[FitnessPanel],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let n = panels.iter().map(|p| p.runs.len()).max().unwrap_or(0);
    let many = n > SERIES_COLOURS.len();
    let mut items: Vec<LegendItem> = if many {
        vec![LegendItem {
            label: format!("each of {n} runs"),
            sample: Sample::Line(run_style(0, n)),
        }]
    } else {
        (0..n)
            .map(|k| LegendItem {
                label: format!("run {}", k + 1),
                sample: Sample::Line(run_style(k, n)),
            })
            .collect()
    };
    items.push(LegendItem {
        label: format!("best of generation, mean of {n} runs"),
        sample: Sample::Line(BEST_MEAN),
    });
    let population = panels.iter().any(|p| !p.population.is_empty());
    if population {
        items.push(LegendItem {
            label: format!("population mean, mean of {n} runs"),
            sample: Sample::Line(POPULATION_MEAN),
        });
    }
    let main = with_note(root, BEST_CAN_DROP)?;
    let plots = with_legend(&main, &items, (MARGIN + Y_LABEL_AREA) as i32)?;
    let areas = plots.split_evenly((1, panels.len().max(1)));
    for (area, p) in areas.iter().zip(panels) {
        let gens = p.runs.iter().map(Vec::len).max().unwrap_or(1).max(2);
        let x_ticks = integer_ticks(gens - 1, 8);
        let top = p.y_top.max(1.0);
        let y_ticks = integer_ticks(top.round() as usize, 8);
        let y_max = top * 1.04;
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", FONT_TITLE))
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(0f64..(gens - 1) as f64, 0f64..y_max)?;
        let mut mesh = chart.configure_mesh();
        print_mesh(&mut mesh);
        mesh.x_desc("generation")
            .y_desc(p.y_label.as_str())
            .x_labels(x_ticks.len())
            .y_labels(label_count(y_max, &y_ticks))
            .x_label_formatter(&integer_label)
            .y_label_formatter(&integer_label)
            .disable_mesh()
            .draw()?;
        y_grid(&mut chart, &y_ticks)?;
        for (k, run) in p.runs.iter().enumerate() {
            let pts: Vec<(f64, f64)> = run
                .iter()
                .enumerate()
                .map(|(g, &f)| (g as f64, f))
                .collect();
            draw_styled(&mut chart, &pts, run_style(k, n))?;
        }
        if !p.population.is_empty() {
            draw_styled(&mut chart, &mean_over_runs(&p.population), POPULATION_MEAN)?;
        }
        draw_styled(&mut chart, &mean_over_runs(&p.runs), BEST_MEAN)?;
    }
    root.present()
}

/// What the marks of the post-evaluation figure mean.
const BOX_NOTE: &str =
    "Box: quartiles Q1–Q3 · line: median · diamond: mean · whiskers: min–max · dots: trials.";

fn draw_posteval<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
    legend: &[String; 3],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let n = teams.len().max(1);
    let rest = text_block(root, title, FONT_TITLE, None)?;
    let rest = with_note(&rest, BOX_NOTE)?;
    let items: Vec<LegendItem> = legend
        .iter()
        .enumerate()
        .filter(|(g, _)| teams.iter().any(|t| t.group == *g))
        .map(|(g, label)| LegendItem {
            label: label.clone(),
            sample: Sample::Patch(GROUP_COLOURS[g]),
        })
        .collect();
    let plot = with_legend(&rest, &items, (MARGIN + Y_LABEL_AREA) as i32)?;
    let top = y_top.max(1.0);
    let y_max = top * 1.04;
    let y_ticks = integer_ticks(top.round() as usize, 8);
    let mut chart = ChartBuilder::on(&plot)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..y_max)?;
    let names: Vec<String> = teams.iter().map(|t| t.name.clone()).collect();
    let mut mesh = chart.configure_mesh();
    print_mesh(&mut mesh);
    mesh.x_labels(n)
        .y_labels(label_count(y_max, &y_ticks))
        .x_label_formatter(&|x| category_label(&names, *x))
        .y_label_formatter(&integer_label)
        .disable_mesh()
        .x_desc("team")
        .y_desc("objects in the nest after the trial")
        .draw()?;
    y_grid(&mut chart, &y_ticks)?;
    for (i, t) in teams.iter().enumerate() {
        let c = GROUP_COLOURS[t.group.min(2)];
        let d = crate::stats::Describe::of(&t.scores);
        let x = i as f64;
        let w = 0.3;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x - w, d.q1), (x + w, d.q3)],
            c.mix(0.35).filled(),
        )))?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x - w, d.q1), (x + w, d.q3)],
            c.stroke_width(LINE),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x - w, d.median), (x + w, d.median)],
            BLACK.stroke_width(2 * LINE),
        )))?;
        for (a, b) in [(d.min, d.q1), (d.q3, d.max)] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, a), (x, b)],
                c.stroke_width(LINE),
            )))?;
        }
        for (a, b) in [(d.min, d.min), (d.max, d.max)] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x - w / 2.0, a), (x + w / 2.0, b)],
                c.stroke_width(LINE),
            )))?;
        }
        // Trials as dots, spread deterministically across the box width (not for pooled
        // groups of hundreds of trials).
        if t.scores.len() <= 200 {
            let k = t.scores.len().max(1) as f64;
            chart.draw_series(t.scores.iter().enumerate().map(|(j, &s)| {
                let off = -w + 2.0 * w * (j as f64 + 0.5) / k;
                Circle::new((x + off, s), UNITS_PER_PT, BLACK.mix(0.6).filled())
            }))?;
        }
        // The mean (the summary compares means): a white diamond outlined in black.
        let mean = t.scores.iter().sum::<f64>() / t.scores.len().max(1) as f64;
        let r = 3 * UNITS_PER_PT as i32;
        let diamond = vec![(0, -r), (r, 0), (0, r), (-r, 0)];
        chart.draw_series(std::iter::once(
            EmptyElement::at((x, mean))
                + Polygon::new(diamond.clone(), WHITE.filled())
                + PathElement::new(
                    diamond
                        .iter()
                        .chain(&diamond[..1])
                        .copied()
                        .collect::<Vec<_>>(),
                    BLACK.stroke_width(LINE),
                ),
        ))?;
    }
    root.present()
}

/// Writes `fitness.{svg,pdf,png}` into `dir` (a page wide).
pub fn fitness(dir: &Path, panels: &[FitnessPanel]) -> Result<(), FigureError> {
    write_figure(dir, "fitness", (Width::Page.units(), inches(3.0)), |r| {
        draw_fitness(r, panels).map_err(|e| e.to_string())
    })
}

/// Writes `posteval.{svg,pdf,png}` into `dir` (a page wide).
pub fn posteval(
    dir: &Path,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
    legend: &[String; 3],
) -> Result<(), FigureError> {
    write_figure(dir, "posteval", (Width::Page.units(), inches(3.2)), |r| {
        draw_posteval(r, teams, title, y_top, legend).map_err(|e| e.to_string())
    })
}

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
fn xs_of(series: &[Series]) -> Vec<f64> {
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
fn value_label(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &LineChart,
    series: &[Series],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    draw_line_chart(root, c, series)?;
    root.present()
}

/// Draws one line chart into `root` (filled white by the caller; not presented).
fn draw_line_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &LineChart,
    series: &[Series],
) -> DrawResult<DB> {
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
fn interval_style() -> SeriesStyle {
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

/// Occupancy of one role over the arena.
pub struct Occupancy {
    /// Panel title (names the team, the trials and the role).
    pub title: String,
    /// Robot centre positions (x, y), m, one per recorded step.
    pub positions: Vec<(f64, f64)>,
}

/// Arena geometry for heatmaps: length, width and the area borders along x, m.
pub struct ArenaOutline {
    /// Length, m.
    pub length: f64,
    /// Width, m.
    pub width: f64,
    /// nest_end, cache_end, slope_end, m.
    pub borders: [f64; 3],
}

/// Heatmap cell size, m (in arenas up to `HEATMAP_MAX_CELLS` cells long).
const CELL: f64 = 0.1;
/// Most heatmap cells along the arena's longer side: a larger arena (a swarm's) gets
/// larger cells, so the figure's element count stays bounded.
const HEATMAP_MAX_CELLS: f64 = 400.0;
/// Heatmap layout, units: axis label areas, title height (two lines), colour-bar column.
const HM_X_LABELS: u32 = X_LABEL_AREA;
const HM_Y_LABELS: u32 = Y_LABEL_AREA;
const HM_TITLE: u32 = 22 * UNITS_PER_PT;
const HM_BAR: u32 = 48 * UNITS_PER_PT;
/// Highest plot of one heatmap panel, units.
const HM_MAX_PLOT_H: u32 = 216 * UNITS_PER_PT;

/// Heatmap cell size of an arena, m: 10 cm, or larger so that the longer side has at most
/// `HEATMAP_MAX_CELLS` cells.
fn heatmap_cell(arena: &ArenaOutline) -> f64 {
    CELL.max(arena.length.max(arena.width) / HEATMAP_MAX_CELLS)
}

/// Heatmap plot scale of an arena, units per m (equal in x and y): as large as fits a
/// page wide (and one panel at most [`HM_MAX_PLOT_H`] high) with a whole number of units
/// per cell.
fn heatmap_px_per_m(arena: &ArenaOutline) -> f64 {
    let cell = heatmap_cell(arena);
    let avail_w = (Width::Page.units() - 2 * MARGIN - HM_Y_LABELS - HM_BAR) as f64;
    let per_cell = (avail_w * cell / arena.length.max(1e-9))
        .min(HM_MAX_PLOT_H as f64 * cell / arena.width.max(1e-9))
        .floor()
        .max(1.0);
    per_cell / cell
}

/// Plot size of a heatmap panel, units: the arena at [`heatmap_px_per_m`] both ways.
fn heatmap_plot_px(arena: &ArenaOutline) -> (u32, u32) {
    let k = heatmap_px_per_m(arena);
    (
        ((arena.length * k).round() as u32).max(1),
        ((arena.width * k).round() as u32).max(1),
    )
}

/// Heatmap colour of a cell at `v` ∈ [0, 1] of the colour scale (white → orange → dark
/// red: lightness falls monotonically, so the scale reads in grey and for every colour
/// vision).
fn heat_colour(v: f64) -> RGBColor {
    let v = v.clamp(0.0, 1.0);
    RGBColor(
        (255.0 * (1.0 - 0.45 * v * v)) as u8,
        (255.0 * (1.0 - 0.85 * v)) as u8,
        (255.0 * (1.0 - v)) as u8,
    )
}

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    arena: &ArenaOutline,
    panels: &[Occupancy],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    let cell = heatmap_cell(arena);
    let (nx, ny) = (
        ((arena.length / cell).ceil() as usize).max(1),
        ((arena.width / cell).ceil() as usize).max(1),
    );
    let (plot_w, _) = heatmap_plot_px(arena);
    let grids: Vec<Vec<usize>> = panels
        .iter()
        .map(|p| {
            let mut grid = vec![0usize; nx * ny];
            for &(x, y) in &p.positions {
                let i = ((x / cell) as usize).min(nx - 1);
                let j = ((y / cell) as usize).min(ny - 1);
                grid[j * nx + i] += 1;
            }
            grid
        })
        .collect();
    // One colour scale for every panel: the highest share of time of any cell of any panel.
    let share = |grid: &[usize], total: usize, k: usize| grid[k] as f64 / total.max(1) as f64;
    let max_share = grids
        .iter()
        .zip(panels)
        .flat_map(|(g, p)| (0..g.len()).map(move |k| share(g, p.positions.len(), k)))
        .fold(0.0f64, f64::max);
    let max_share = if max_share > 0.0 { max_share } else { 1.0 };
    let cell_name = if cell < 1.0 {
        format!("{:.0} cm", cell * 100.0)
    } else {
        format!("{cell:.3} m")
    };
    for (n, ((area, p), grid)) in areas.iter().zip(panels).zip(&grids).enumerate() {
        let (title, rest) = area.split_vertically(HM_TITLE);
        let x0 = (MARGIN + HM_Y_LABELS) as i32;
        title.draw(&Text::new(
            p.title.clone(),
            (x0, UNITS_PER_PT as i32 * 2),
            ("sans-serif", FONT_TITLE).into_font(),
        ))?;
        title.draw(&Text::new(
            format!(
                "share of time per {cell_name} cell; square-root colour scale{}",
                if panels.len() > 1 {
                    ", one for all panels"
                } else {
                    ""
                }
            ),
            (x0, UNITS_PER_PT as i32 * 13),
            tick_font(),
        ))?;
        let (plot_area, bar_area) = rest.split_horizontally(plot_w + 2 * MARGIN + HM_Y_LABELS);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(MARGIN)
            .x_label_area_size(HM_X_LABELS)
            .y_label_area_size(HM_Y_LABELS)
            .build_cartesian_2d(0f64..arena.length, 0f64..arena.width)?;
        let mut mesh = chart.configure_mesh();
        print_mesh(&mut mesh);
        mesh.disable_mesh().x_desc("x (m)").y_desc("y (m)").draw()?;
        let total = p.positions.len();
        chart.draw_series(
            grid.iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .map(|(k, _)| {
                    let (i, j) = ((k % nx) as f64, (k / nx) as f64);
                    // Square-root scale so rarely visited cells stay visible.
                    Rectangle::new(
                        [(i * cell, j * cell), ((i + 1.0) * cell, (j + 1.0) * cell)],
                        heat_colour((share(grid, total, k) / max_share).sqrt()).filled(),
                    )
                }),
        )?;
        let label = ("sans-serif", FONT_TICK).into_font();
        for (b, name) in arena.borders.iter().zip(["cache", "slope", "source"]) {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(*b, 0.0), (*b, arena.width)],
                BLACK.mix(0.5).stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                name.to_string(),
                (*b + 0.05, arena.width - 0.05),
                label.clone(),
            )))?;
        }
        chart.draw_series(std::iter::once(Text::new(
            "nest".to_string(),
            (0.05, arena.width - 0.05),
            label.clone(),
        )))?;
        if n > 0 {
            continue;
        }
        // Colour bar (once: the scale is shared): the square-root scale, in % of the time.
        let pct = |v: f64| 100.0 * max_share * v * v;
        let mut bar = ChartBuilder::on(&bar_area)
            .margin(MARGIN)
            .margin_left(UNITS_PER_PT * 2)
            .x_label_area_size(HM_X_LABELS)
            .y_label_area_size(0)
            .right_y_label_area_size(HM_BAR - 16 * UNITS_PER_PT)
            .build_cartesian_2d(0f64..1.0, 0f64..1.0)?
            .set_secondary_coord(0f64..1.0, 0f64..1.0);
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .disable_y_axis()
            .draw()?;
        bar.configure_secondary_axes()
            .y_labels(6)
            .y_label_formatter(&|v| format!("{:.2} %", pct(*v)))
            .set_all_tick_mark_size(TICK)
            .label_style(("sans-serif", FONT_TICK))
            .draw()?;
        let steps = 100;
        bar.draw_series((0..steps).map(|k| {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], heat_colour((a + b) / 2.0).filled())
        }))?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, 0.0), (1.0, 1.0)],
            BLACK.mix(0.5).stroke_width(1),
        )))?;
    }
    root.present()
}

/// Size of a heatmap figure with `panels` panels, units: equal units per m in x and y,
/// at most a page wide.
pub fn heatmap_size(arena: &ArenaOutline, panels: usize) -> (u32, u32) {
    let (pw, ph) = heatmap_plot_px(arena);
    (
        pw + 2 * MARGIN + HM_Y_LABELS + HM_BAR,
        (ph + 2 * MARGIN + HM_X_LABELS + HM_TITLE) * panels.max(1) as u32,
    )
}

/// Writes an occupancy heatmap (one panel per role) as SVG, PDF and PNG: `path` names one
/// of them (`.png` or `.svg`), the others go next to it with their extensions. All
/// atomically.
pub fn heatmap(path: &Path, arena: &ArenaOutline, panels: &[Occupancy]) -> Result<(), FigureError> {
    let size = heatmap_size(arena, panels.len());
    svg_pdf_png(&path.with_extension("svg"), size, |r| {
        draw_heatmap(r, arena, panels).map_err(|e| e.to_string())
    })
}

/// One line of a [`team_size`] figure: a team kind in an arena.
pub struct TeamSizeLine {
    /// Legend label.
    pub name: String,
    /// Colour group: 0 generalist teams, 1 in-order specialist teams (the colours of the
    /// post-evaluation figure).
    pub group: usize,
    /// Dashed (the density arena) or solid (the fixed arena).
    pub dashed: bool,
    /// Points (team size, mean over runs of the score per robot), in size order.
    pub points: Vec<(usize, f64)>,
}

/// A log2 axis label: the team size at integer positions (2, 4, 8, …), nothing between.
fn power_of_two_label(x: f64) -> String {
    if (x - x.round()).abs() < 1e-6 && x >= 0.0 {
        format!("{}", 1u64 << (x.round() as u32).min(62))
    } else {
        String::new()
    }
}

/// Style of a team-size line: the group's colour and marker, solid or dashed.
fn team_size_style(l: &TeamSizeLine) -> SeriesStyle {
    let g = l.group.min(GROUP_COLOURS.len() - 1);
    SeriesStyle {
        colour: GROUP_COLOURS[g],
        marker: Some(MARKERS[g % MARKERS.len()]),
        dash: l.dashed.then_some((10, 5)),
        width: LINE,
    }
}

fn draw_team_size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lines: &[TeamSizeLine],
    title: &str,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let log2 = |n: usize| (n.max(1) as f64).log2();
    let mut sizes: Vec<usize> = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.0))
        .collect();
    sizes.sort_unstable();
    sizes.dedup();
    let (lo, hi) = match (sizes.first(), sizes.last()) {
        (Some(&a), Some(&b)) => (log2(a), log2(b)),
        _ => (1.0, 1.0),
    };
    let top = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let y_max = (top * 1.1).max(0.5);
    let rest = text_block(root, title, FONT_TITLE, None)?;
    let items: Vec<LegendItem> = lines
        .iter()
        .map(|l| LegendItem {
            label: l.name.clone(),
            sample: Sample::Line(team_size_style(l)),
        })
        .collect();
    let plot = with_legend(&rest, &items, (MARGIN + Y_LABEL_AREA) as i32)?;
    let (plot, y_label) = y_title(&plot, "objects in the nest per robot")?;
    let ticks: Vec<f64> = sizes.iter().map(|&n| log2(n)).collect();
    let mut chart = ChartBuilder::on(&plot)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(KeyTicks::new((lo - 0.3)..(hi + 0.3), ticks), 0f64..y_max)?;
    let mut mesh = chart.configure_mesh();
    print_mesh(&mut mesh);
    mesh.x_desc("team size (robots, logarithmic)")
        .y_desc(y_label)
        .x_labels(sizes.len().max(1))
        .y_labels(6)
        .x_label_formatter(&|x| power_of_two_label(*x))
        .disable_mesh()
        .draw()?;
    for l in lines {
        let pts: Vec<(f64, f64)> = l.points.iter().map(|&(n, v)| (log2(n), v)).collect();
        draw_styled(&mut chart, &pts, team_size_style(l))?;
    }
    root.present()
}

/// Writes `team_size.{svg,pdf,png}` into `dir` (a column wide): per line, the mean score
/// per robot against team size (logarithmic x axis labelled with the sizes).
pub fn team_size(dir: &Path, lines: &[TeamSizeLine], title: &str) -> Result<(), FigureError> {
    write_figure(
        dir,
        "team_size",
        (Width::Column.units(), inches(3.2)),
        |r| draw_team_size(r, lines, title).map_err(|e| e.to_string()),
    )
}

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
fn sweep_positions(labels: &[&str]) -> (Vec<f64>, f64) {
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

fn draw_sweep<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cells: &[SweepCellScores],
    title: &str,
    x_desc: &str,
    y_top: f64,
    legend: &[String; 2],
) -> DrawResult<DB> {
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

/// One panel of a [`transfer`] figure: a group's items, each `[score at the first level,
/// score at the second]`.
pub struct TransferGroup {
    /// Panel title.
    pub name: String,
    /// Per item (run), its mean score at each level.
    pub items: Vec<[f64; 2]>,
}

fn draw_transfer<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[TransferGroup],
    levels: &[&str; 2],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, groups.len().max(1)));
    let top = groups
        .iter()
        .flat_map(|g| g.items.iter().flatten())
        .fold(1.0f64, |m, v| m.max(*v))
        .ceil();
    for (g, area) in groups.iter().zip(&panels) {
        let mut chart = ChartBuilder::on(area)
            .caption(g.name.as_str(), ("sans-serif", 15))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(-0.4f64..1.4f64, 0f64..top)?;
        chart
            .configure_mesh()
            .x_labels(2)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-9 && (0.0..=1.0).contains(&i) {
                    levels[i as usize].to_string()
                } else {
                    String::new()
                }
            })
            .y_desc("score (objects)")
            .light_line_style(WHITE)
            .label_style(("sans-serif", 13))
            .draw()?;
        for item in &g.items {
            let line = vec![(0.0, item[0]), (1.0, item[1])];
            chart.draw_series(LineSeries::new(
                line.clone(),
                BLACK.mix(0.35).stroke_width(1),
            ))?;
            chart.draw_series(
                line.into_iter()
                    .map(|p| Circle::new(p, 3, BLACK.mix(0.5).filled())),
            )?;
        }
        if !g.items.is_empty() {
            let n = g.items.len() as f64;
            let m = [0, 1].map(|k| g.items.iter().map(|i| i[k]).sum::<f64>() / n);
            let col = GROUP_COLOURS[0];
            chart.draw_series(LineSeries::new(
                vec![(0.0, m[0]), (1.0, m[1])],
                col.stroke_width(3),
            ))?;
            chart
                .draw_series([(0.0, m[0]), (1.0, m[1])].map(|p| Circle::new(p, 6, col.filled())))?;
        }
    }
    root.present()
}

/// Writes `transfer.png` and `transfer.svg` into `dir`: one panel per group, each item's
/// mean score at the two `levels` joined by a line, the group's mean in colour.
pub fn transfer(
    dir: &Path,
    groups: &[TransferGroup],
    levels: &[&str; 2],
) -> Result<(), FigureError> {
    write_figure(dir, "transfer", (Width::Page.units(), inches(3.2)), |r| {
        draw_transfer(r, groups, levels).map_err(|e| e.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text of every `<text>` element of an SVG, in order.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .map(|t| {
                let body = &t[t.find('>').unwrap() + 1..];
                body[..body.find("</text>").unwrap()].trim().to_string()
            })
            .collect()
    }

    /// (width, height) of a PNG from its IHDR chunk.
    fn png_size(png: &[u8]) -> (u32, u32) {
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        (be(&png[16..20]), be(&png[20..24]))
    }

    fn panel(runs: usize, gens: usize) -> FitnessPanel {
        FitnessPanel {
            title: "dropper".into(),
            y_label: "best fitness (objects in cache)".into(),
            runs: (0..runs)
                .map(|r| (0..gens).map(|g| ((g + r) % 8) as f64).collect())
                .collect(),
            population: (0..runs)
                .map(|r| (0..gens).map(|g| ((g + r) % 8) as f64 / 2.0).collect())
                .collect(),
            y_top: 7.0,
        }
    }

    #[test]
    fn integer_ticks_use_whole_steps() {
        assert_eq!(integer_ticks(2, 10), [0.0, 1.0, 2.0]);
        assert_eq!(
            integer_ticks(7, 10),
            (0..=7).map(f64::from).collect::<Vec<_>>()
        );
        assert_eq!(
            integer_ticks(99, 10),
            (0..=9).map(|k| 10.0 * k as f64).collect::<Vec<_>>()
        );
        assert_eq!(
            integer_ticks(30, 10),
            [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
        );
        assert_eq!(integer_ticks(0, 10), [0.0]);
    }

    #[test]
    fn three_generations_are_labelled_0_1_2_and_objects_0_to_7() {
        // Regression: `--generations 3` gave x labels "0 0 0 1 1 1 1 2 2 2 2 2".
        let d = tempfile::tempdir().unwrap();
        fitness(d.path(), &[panel(3, 3)]).unwrap();
        let svg = std::fs::read_to_string(d.path().join("fitness.svg")).unwrap();
        let t = texts(&svg);
        let numbers: Vec<&str> = t
            .iter()
            .map(String::as_str)
            .filter(|s| s.parse::<f64>().is_ok())
            .collect();
        // y: 0..=7 (nothing in the legend's headroom above 7), then x: 0, 1, 2.
        assert_eq!(
            numbers,
            ["0", "1", "2", "3", "4", "5", "6", "7", "0", "1", "2"],
            "{t:?}"
        );
        for label in [
            "run 1",
            "run 2",
            "run 3",
            "best of generation, mean of 3 runs",
            "generation",
        ] {
            assert!(t.iter().any(|s| s == label), "{label} missing: {t:?}");
        }
    }

    #[test]
    fn the_png_and_the_pdf_are_made_from_the_svg_deterministically() {
        let d = tempfile::tempdir().unwrap();
        fitness(d.path(), &[panel(2, 5), panel(2, 5)]).unwrap();
        let png = std::fs::read(d.path().join("fitness.png")).unwrap();
        // 7 in × 3 in at 300 dpi.
        assert_eq!(png_size(&png), (2100, 900));
        let pdf = std::fs::read(d.path().join("fitness.pdf")).unwrap();
        // Deterministic: the same figure gives the same bytes.
        let e = tempfile::tempdir().unwrap();
        fitness(e.path(), &[panel(2, 5), panel(2, 5)]).unwrap();
        assert!(png == std::fs::read(e.path().join("fitness.png")).unwrap());
        let again = std::fs::read(e.path().join("fitness.pdf")).unwrap();
        if pdf != again {
            std::fs::write("/tmp/pdf1", &pdf).unwrap();
            std::fs::write("/tmp/pdf2", &again).unwrap();
        }
        assert!(pdf == again, "the PDF differs between two writes");
        // The PDF embeds its font (text stays text, in DejaVu Sans).
        assert!(String::from_utf8_lossy(&pdf).contains("DejaVu"));
        // Text is drawn: the PNG is not just lines (a font failure would leave no text).
        let with_text = rasterize(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="60" height="20"><text x="2" y="15" font-family="sans-serif" font-size="14">mean</text></svg>"#,
            1.0,
        )
        .unwrap();
        assert!(
            with_text.data().chunks(4).filter(|p| p[0] < 128).count() > 30,
            "no text rendered"
        );
    }

    #[test]
    fn legend_and_runs_share_colours_beyond_six_runs() {
        let d = tempfile::tempdir().unwrap();
        fitness(d.path(), &[panel(8, 4)]).unwrap();
        let svg = std::fs::read_to_string(d.path().join("fitness.svg")).unwrap();
        let t = texts(&svg);
        assert!(t.iter().any(|s| s == "each of 8 runs"), "{t:?}");
        assert!(!t.iter().any(|s| s == "run 1"));
        // None of the cycling colours: every run (and its legend entry) is grey.
        for c in &SERIES_COLOURS {
            let hex = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert!(!svg.contains(&hex), "{hex} drawn with 8 runs");
        }
        assert!(svg.contains("#8C8C8C"));
    }

    #[test]
    fn post_evaluation_boxes_show_the_mean_and_say_what_they_are() {
        let d = tempfile::tempdir().unwrap();
        let teams: Vec<TeamScores> = (0..4)
            .map(|i| TeamScores {
                name: format!("G{i}"),
                scores: vec![1.0, 2.0, 6.0],
                group: i % 3,
            })
            .collect();
        let legend = ["G teams".into(), "in-order".into(), "others".into()];
        posteval(d.path(), &teams, "title", 7.0, &legend).unwrap();
        let svg = std::fs::read_to_string(d.path().join("posteval.svg")).unwrap();
        // One diamond (a polygon) per team, at the mean 3, not the median 2.
        assert_eq!(svg.matches("<polygon").count(), 4);
        let t = texts(&svg);
        assert!(
            t.iter()
                .any(|s| s.contains("whiskers: min–max") && s.contains("diamond: mean")),
            "{t:?}"
        );
        // The legend says what the groups are, as given.
        for l in &legend {
            assert!(t.iter().any(|s| s == l), "{l}: {t:?}");
        }
    }

    #[test]
    fn heatmap_cells_are_square_and_svg_comes_with_the_png() {
        let d = tempfile::tempdir().unwrap();
        let arena = ArenaOutline {
            length: 7.5,
            width: 4.0,
            borders: [1.5, 2.5, 6.5],
        };
        let positions: Vec<(f64, f64)> = (0..500)
            .map(|k| {
                (
                    0.1 + 7.3 * (k as f64 / 500.0),
                    0.2 + 3.5 * ((k * 7 % 500) as f64 / 500.0),
                )
            })
            .collect();
        let panels = [Occupancy {
            title: "generalist".into(),
            positions,
        }];
        let path = d.path().join("h.png");
        heatmap(&path, &arena, &panels).unwrap();
        let svg = std::fs::read_to_string(d.path().join("h.svg")).unwrap();
        let cells: Vec<(f64, f64)> = svg
            .split("<rect")
            .skip(1)
            .filter(|r| r.contains("stroke=\"none\"") && !r.contains("#FFFFFF"))
            .map(|r| {
                let attr = |name: &str| -> f64 {
                    let a = &r[r.find(&format!(" {name}=\"")).unwrap() + name.len() + 3..];
                    a[..a.find('"').unwrap()].parse().unwrap()
                };
                (attr("width"), attr("height"))
            })
            .collect();
        // 10 cm cells of a whole number of units (the colour bar's slices are wider than
        // high).
        let side = (heatmap_px_per_m(&arena) * 0.1).round();
        assert_eq!(side, heatmap_px_per_m(&arena) * 0.1);
        let square = cells.iter().filter(|(w, h)| w == h).count();
        assert!(square > 100, "{} of {} cells square", square, cells.len());
        assert!(cells
            .iter()
            .filter(|(w, _)| *w == side)
            .all(|(_, h)| *h == side));
        let png = std::fs::read(&path).unwrap();
        let (w, h) = heatmap_size(&arena, 1);
        // 300 dpi, within the rounding to whole CSS pixels.
        let px = |u: u32| u as f64 / UNITS_PER_PT as f64 / 72.0 * 300.0;
        let (pw, ph) = png_size(&png);
        assert!((pw as f64 - px(w)).abs() < 4.0 && (ph as f64 - px(h)).abs() < 4.0);
        assert!(
            texts(&svg).iter().any(|s| s.ends_with('%')),
            "colour bar has no scale"
        );
    }

    /// Every `font-size` of an SVG, in units.
    fn font_sizes(svg: &str) -> Vec<f64> {
        svg.split("font-size=\"")
            .skip(1)
            .map(|s| {
                s[..s.find('"').unwrap()]
                    .trim_end_matches("px")
                    .parse()
                    .unwrap()
            })
            .collect()
    }

    /// The SVG's stated (width, height), pt.
    fn svg_size_pt(svg: &str) -> (f64, f64) {
        let attr = |name: &str| -> f64 {
            let a = &svg[svg.find(&format!("{name}=\"")).unwrap() + name.len() + 2..];
            a[..a.find("pt\"").unwrap()].parse().unwrap()
        };
        (attr("width"), attr("height"))
    }

    /// (x, y) of every `<text>` whose content is `label`.
    /// The opening tag of the first `<text>` element whose content is `label`.
    fn text_element<'s>(svg: &'s str, label: &str) -> &'s str {
        svg.split("<text")
            .skip(1)
            .find(|t| {
                let body = &t[t.find('>').unwrap() + 1..];
                body[..body.find("</text>").unwrap()].trim() == label
            })
            .map(|t| &t[..t.find('>').unwrap()])
            .unwrap_or_else(|| panic!("no text {label:?}"))
    }

    fn text_at(svg: &str, label: &str) -> Vec<(f64, f64)> {
        svg.split("<text")
            .skip(1)
            .filter(|t| {
                let body = &t[t.find('>').unwrap() + 1..];
                body[..body.find("</text>").unwrap()].trim() == label
            })
            .map(|t| {
                let attr = |name: &str| -> f64 {
                    let a = &t[t.find(&format!(" {name}=\"")).unwrap() + name.len() + 3..];
                    a[..a.find('"').unwrap()].parse().unwrap()
                };
                (attr("x"), attr("y"))
            })
            .collect()
    }

    fn budget_series(k: usize) -> Vec<Series> {
        (0..k)
            .map(|s| Series {
                name: format!("series {s}"),
                points: [100.0, 200.0, 400.0, 800.0]
                    .iter()
                    .enumerate()
                    .map(|(i, &x)| {
                        let m = 0.5 + i as f64 * 0.3 + s as f64 * 0.4;
                        [x, m, m - 0.2, m + 0.2]
                    })
                    .collect(),
            })
            .collect()
    }

    fn chart() -> LineChart<'static> {
        LineChart {
            name: "budget",
            title: "Team score against the evaluation budget, with 95 % confidence intervals",
            x_label: "budget (evaluations per run)",
            y_label: "team score (objects)",
            y_max: 8.0,
            marks: &[],
            interval: None,
        }
    }

    fn sweep_cell(facet: &str, label: &str) -> SweepCellScores {
        SweepCellScores {
            facet: facet.into(),
            label: label.into(),
            generalist: vec![1.0, 2.0, 3.0],
            specialist: vec![2.0, 3.0, 4.0],
            note: "p Holm 0.5".into(),
        }
    }

    fn outline() -> ArenaOutline {
        ArenaOutline {
            length: 7.5,
            width: 4.0,
            borders: [1.5, 2.5, 6.5],
        }
    }

    /// Writes one of each figure into `dir`; returns their names.
    fn every_figure(dir: &Path) -> Vec<&'static str> {
        fitness(dir, &[panel(3, 5), panel(3, 5), panel(3, 5)]).unwrap();
        let teams: Vec<TeamScores> = (0..12)
            .map(|i| TeamScores {
                name: format!("D{}+C{}", i / 3 + 1, i % 3 + 1),
                scores: vec![1.0, 2.0, 6.0],
                group: i % 3,
            })
            .collect();
        let legend = [
            "generalist pairs".into(),
            "in-order".into(),
            "others".into(),
        ];
        posteval(dir, &teams, "Post-evaluation: 10 trials of 300 s per team, 2 robots, 8 objects (* = best dropper + best collector)", 8.0, &legend).unwrap();
        lines(dir, &chart(), &budget_series(3)).unwrap();
        team_size(
            dir,
            &[TeamSizeLine {
                name: "generalists, fixed arena".into(),
                group: 0,
                dashed: false,
                points: vec![(2, 1.0), (4, 0.8), (8, 0.5)],
            }],
            "Score per robot against team size",
        )
        .unwrap();
        let legend2 = ["generalist pairs".into(), "in-order pairs".into()];
        let cells = [
            sweep_cell("", "0.1"),
            sweep_cell("", "0.2"),
            sweep_cell("", "0.4"),
        ];
        sweep(
            dir,
            &cells,
            "Sweep",
            "world.slide_accel (m/s^2)",
            8.0,
            &legend2,
        )
        .unwrap();
        let occ = Occupancy {
            title: "generalist (team G1, trial 1)".into(),
            positions: vec![(1.0, 1.0), (3.0, 2.0)],
        };
        heatmap(&dir.join("heatmap.png"), &outline(), &[occ]).unwrap();
        vec![
            "fitness",
            "posteval",
            "budget",
            "team_size",
            "sweep",
            "heatmap",
        ]
    }

    #[test]
    fn every_figure_is_a_column_or_a_page_wide_with_7_to_9_pt_text_and_a_pdf() {
        let d = tempfile::tempdir().unwrap();
        for name in every_figure(d.path()) {
            let svg = std::fs::read_to_string(d.path().join(format!("{name}.svg"))).unwrap();
            let (w, h) = svg_size_pt(&svg);
            if name == "heatmap" {
                assert!(w <= 504.0 && w > 400.0, "{name}: {w} pt wide");
            } else {
                assert!(w == 252.0 || w == 504.0, "{name}: {w} pt wide");
            }
            let sizes = font_sizes(&svg);
            assert!(!sizes.is_empty(), "{name} has no text");
            for s in sizes {
                let pt = s / UNITS_PER_PT as f64;
                assert!(
                    (7.0 - 1e-9..=9.0 + 1e-9).contains(&pt),
                    "{name}: a {pt} pt font"
                );
            }
            let pdf = std::fs::read(d.path().join(format!("{name}.pdf"))).unwrap();
            assert!(pdf.starts_with(b"%PDF-"), "{name}.pdf");
            let text = String::from_utf8_lossy(&pdf);
            let media = format!("/MediaBox [0 0 {} {}]", w, h);
            assert!(text.contains(&media), "{name}.pdf has no {media}");
            let png = std::fs::read(d.path().join(format!("{name}.png"))).unwrap();
            let (pw, _) = png_size(&png);
            // 300 dpi (within the rounding to whole CSS pixels).
            assert!(
                (pw as f64 - w / 72.0 * 300.0).abs() < 4.0,
                "{name}.png: {pw} px"
            );
        }
    }

    #[test]
    fn a_legend_label_wider_than_the_figure_is_wrapped_inside_it_and_95_percent_stays_whole() {
        // Regression: the break-even entry of a column-wide budget figure ran past the
        // figure's right edge, and a wrapped title split "95 %" into "95" and "%".
        let label = "in-order pairs reach G at 240000: 947802 [595357, 1516182] \
                     (cost ratio 3.95 [2.48, 6.32])";
        let mut c = chart();
        c.title = "Team score vs budget in sim-seconds (30 runs, 95 % bands; marks on \
                   in-order: worse, ≈ within ±0.50, ? unclear)";
        c.interval = Some((2.0, 300.0, 150.0, f64::INFINITY, label));
        let d = tempfile::tempdir().unwrap();
        lines(d.path(), &c, &budget_series(3)).unwrap();
        let svg = std::fs::read_to_string(d.path().join("budget.svg")).unwrap();
        let all = texts(&svg);
        assert!(all
            .iter()
            .all(|t| !t.starts_with('%') && !t.ends_with(" 95")));
        // The label is on several lines that read back as the label, each inside the
        // figure (its width estimated with the font the figure uses).
        let first = all
            .iter()
            .position(|t| t.starts_with("in-order pairs reach"))
            .unwrap();
        let mut joined = String::new();
        let mut parts = 0;
        for t in &all[first..] {
            if joined.len() >= label.len() {
                break;
            }
            if !joined.is_empty() {
                joined.push(' ');
            }
            joined.push_str(t);
            parts += 1;
        }
        assert_eq!(joined, label);
        assert!(parts >= 2, "not wrapped: {parts} line");
        let (w_pt, _) = svg_size_pt(&svg);
        let mut buf = String::new();
        let width = (w_pt * UNITS_PER_PT as f64) as u32;
        let area = SVGBackend::with_string(&mut buf, (width, 1000)).into_drawing_area();
        for (i, t) in all[first..first + parts].iter().enumerate() {
            let (x, _) = text_at(&svg, t)[0];
            let (tw, _) = area.estimate_text_size(t, &tick_font()).unwrap();
            assert!(
                x + tw as f64 <= width as f64,
                "line {i} ({t:?}) ends at {} of {width}",
                x + tw as f64
            );
        }
    }

    #[test]
    fn tick_marks_point_out_and_labels_stand_off_the_axis() {
        let d = tempfile::tempdir().unwrap();
        lines(d.path(), &chart(), &budget_series(1)).unwrap();
        let svg = std::fs::read_to_string(d.path().join("budget.svg")).unwrap();
        // The x tick labels all sit on one line below the axis, with a gap of at least
        // the tick mark: every label's top is more than TICK units below the lowest
        // tick mark line start.
        let ys: Vec<f64> = ["100", "200", "400", "800"]
            .iter()
            .flat_map(|l| text_at(&svg, l))
            .map(|p| p.1)
            .collect();
        assert_eq!(ys.len(), 4, "x labels at the budgets");
        assert!(ys.windows(2).all(|w| w[0] == w[1]));
        // Tick marks: short black vertical lines of TICK units, one per x label, between
        // the axis and the labels.
        let ticks: Vec<(i32, i32, i32)> = svg
            .split("<polyline")
            .skip(1)
            .filter(|l| l.contains("stroke=\"#000000\""))
            .filter_map(|l| {
                let pts = &l[l.find("points=\"").unwrap() + 8..];
                let xy: Vec<i32> = pts[..pts.find('"').unwrap()]
                    .split([' ', ','])
                    .filter(|s| !s.is_empty())
                    .map(|s| s.parse().unwrap())
                    .collect();
                (xy.len() == 4 && xy[0] == xy[2] && (xy[3] - xy[1]).abs() == TICK)
                    .then(|| (xy[0], xy[1].min(xy[3]), xy[1].max(xy[3])))
            })
            .collect();
        let below: Vec<_> = ticks.iter().filter(|t| (t.2 as f64) < ys[0]).collect();
        assert!(below.len() >= 4, "{ticks:?}");
        // The labels' tops are off the tick marks' ends (labels hang from their y).
        let label_top = ys[0];
        assert!(
            below.iter().all(|t| label_top - t.2 as f64 >= TICK as f64),
            "{ticks:?} {ys:?}"
        );
    }

    #[test]
    fn a_y_label_longer_than_the_plot_is_high_goes_above_it_whole() {
        let d = tempfile::tempdir().unwrap();
        let long = "objects in the nest (team mean over its trials)";
        let c = LineChart {
            y_label: long,
            ..chart()
        };
        lines(d.path(), &c, &budget_series(2)).unwrap();
        let svg = std::fs::read_to_string(d.path().join("budget.svg")).unwrap();
        // One line, unrotated, inside the figure.
        let (x, _) = text_at(&svg, long)[0];
        assert!(x >= 0.0, "{x}");
        assert!(
            !text_element(&svg, long).contains("rotate"),
            "the long label is drawn rotated"
        );
        // A short one stays beside the axis (rotated).
        lines(d.path(), &chart(), &budget_series(2)).unwrap();
        let svg = std::fs::read_to_string(d.path().join("budget.svg")).unwrap();
        assert!(text_element(&svg, chart().y_label).contains("rotate"));
    }

    #[test]
    fn budget_ticks_are_at_the_budgets_and_the_y_axis_fits_the_data() {
        let d = tempfile::tempdir().unwrap();
        lines(d.path(), &chart(), &budget_series(1)).unwrap();
        let svg = std::fs::read_to_string(d.path().join("budget.svg")).unwrap();
        let t = texts(&svg);
        for b in ["100", "200", "400", "800"] {
            assert_eq!(text_at(&svg, b).len(), 1, "no tick label {b}: {t:?}");
        }
        // Data up to 1.6 on an axis allowed up to 8: the axis stops near the data.
        assert!(!t.iter().any(|s| s == "8" || s == "5"), "{t:?}");
    }

    /// sRGB component → linear light.
    fn linear(c: u8) -> f64 {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }

    /// Deuteranopia (severity 1) of Machado, Oliveira and Fernandes (2009), on linear RGB.
    fn deuteranopia(rgb: [u8; 3]) -> [f64; 3] {
        const M: [[f64; 3]; 3] = [
            [0.367322, 0.860646, -0.227968],
            [0.280085, 0.672501, 0.047413],
            [-0.011820, 0.042940, 0.968881],
        ];
        let l = rgb.map(linear);
        M.map(|row| (row[0] * l[0] + row[1] * l[1] + row[2] * l[2]).clamp(0.0, 1.0))
    }

    /// CIELAB (D65) of linear RGB.
    fn lab(l: [f64; 3]) -> [f64; 3] {
        let x = (0.4124 * l[0] + 0.3576 * l[1] + 0.1805 * l[2]) / 0.95047;
        let y = 0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2];
        let z = (0.0193 * l[0] + 0.1192 * l[1] + 0.9505 * l[2]) / 1.08883;
        let f = |t: f64| {
            if t > 216.0 / 24389.0 {
                t.cbrt()
            } else {
                (24389.0 / 27.0 * t + 16.0) / 116.0
            }
        };
        let (fx, fy, fz) = (f(x), f(y), f(z));
        [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
    }

    fn delta_e(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }

    /// The smallest colour difference (ΔE*ab) under deuteranopia between the colours of
    /// `series` as they are drawn in the PNG of `svg` (each must cover some pixels).
    fn closest_under_deuteranopia(svg: &str, series: &[RGBColor]) -> f64 {
        let png = rasterize(svg, PNG_ZOOM).unwrap();
        let seen: Vec<[f64; 3]> = series
            .iter()
            .map(|c| {
                let px: Vec<[f64; 3]> = png
                    .pixels()
                    .iter()
                    .filter(|p| {
                        p.alpha() == 255 && [p.red(), p.green(), p.blue()] == [c.0, c.1, c.2]
                    })
                    .map(|p| lab(deuteranopia([p.red(), p.green(), p.blue()])))
                    .collect();
                assert!(px.len() > 50, "{c:?} covers {} pixels", px.len());
                px[0]
            })
            .collect();
        let mut min = f64::INFINITY;
        for i in 0..seen.len() {
            for j in i + 1..seen.len() {
                min = min.min(delta_e(seen[i], seen[j]));
            }
        }
        min
    }

    #[test]
    fn three_budget_series_stay_apart_under_deuteranopia() {
        register_font();
        let draw = |series: &[Series]| {
            svg_of((Width::Column.units(), inches(3.0)), |r| {
                draw_lines(r, &chart(), series).map_err(|e| e.to_string())
            })
            .unwrap()
        };
        let svg = draw(&budget_series(3));
        let ours = closest_under_deuteranopia(&svg, &SERIES_COLOURS[..3]);
        assert!(ours > 20.0, "closest pair ΔE {ours}");
        // The check can fail: red, green and orange (the earlier palette's budget colours)
        // nearly coincide for a deuteranope.
        let old = [
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
            RGBColor(255, 127, 14),
        ];
        let recoloured = old.iter().zip(&SERIES_COLOURS[..3]).fold(svg, |s, (o, n)| {
            s.replace(
                &format!("#{:02X}{:02X}{:02X}", n.0, n.1, n.2),
                &format!("#{:02X}{:02X}{:02X}", o.0, o.1, o.2),
            )
        });
        let theirs = closest_under_deuteranopia(&recoloured, &old);
        assert!(theirs < 10.0, "closest pair ΔE {theirs}");
    }

    #[test]
    fn series_differ_by_marker_and_dash_too() {
        let d = tempfile::tempdir().unwrap();
        lines(d.path(), &chart(), &budget_series(3)).unwrap();
        let svg = std::fs::read_to_string(d.path().join("budget.svg")).unwrap();
        // Markers: filled polygons in each series colour, with different corner counts.
        let corners: Vec<usize> = SERIES_COLOURS[..3]
            .iter()
            .map(|c| {
                let hex = format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
                let p = svg
                    .split("<polygon")
                    .skip(1)
                    .find(|p| {
                        let tag = &p[..p.find('>').unwrap()];
                        tag.contains(&hex) && tag.contains("opacity=\"1\"")
                    })
                    .unwrap_or_else(|| panic!("no marker {hex}"));
                let pts = &p[p.find("points=\"").unwrap() + 8..];
                pts[..pts.find('"').unwrap()].split_whitespace().count()
            })
            .collect();
        assert_eq!(corners, [16, 4, 3]);
        // Dashes: the first series is one polyline, the others many short segments.
        let segments: Vec<usize> = SERIES_COLOURS[..3]
            .iter()
            .map(|c| {
                let hex = format!("stroke=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
                svg.split('<')
                    .filter(|e| {
                        (e.starts_with("polyline") || e.starts_with("line")) && e.contains(&hex)
                    })
                    .count()
            })
            .collect();
        assert!(
            segments[0] <= 2 && segments[1] > 5 && segments[2] > segments[1],
            "{segments:?}"
        );
    }

    #[test]
    fn one_numeric_sweep_key_is_placed_at_its_values_and_several_keys_get_facets() {
        let d = tempfile::tempdir().unwrap();
        let legend = ["generalist pairs".into(), "in-order pairs".into()];
        let cells = [
            sweep_cell("", "0.1"),
            sweep_cell("", "0.2"),
            sweep_cell("", "0.4"),
        ];
        sweep(
            d.path(),
            &cells,
            "Sweep",
            "world.slide_accel (m/s^2)",
            8.0,
            &legend,
        )
        .unwrap();
        let svg = std::fs::read_to_string(d.path().join("sweep.svg")).unwrap();
        let x = |l: &str| text_at(&svg, l)[0].0;
        let (a, b, c) = (x("0.1"), x("0.2"), x("0.4"));
        assert!(((c - b) - 2.0 * (b - a)).abs() < 2.0, "{a} {b} {c}");
        assert!(texts(&svg).iter().any(|s| s == "world.slide_accel (m/s^2)"));
        // Two keys: a panel per value of the first, the second's values on each x axis.
        let cells: Vec<SweepCellScores> = ["robot.v_max=0.2", "robot.v_max=0.3"]
            .iter()
            .flat_map(|f| ["16", "32"].map(|v| sweep_cell(f, v)))
            .collect();
        sweep(d.path(), &cells, "Sweep", "world.objects", 8.0, &legend).unwrap();
        let svg = std::fs::read_to_string(d.path().join("sweep.svg")).unwrap();
        let t = texts(&svg);
        for f in ["robot.v_max=0.2", "robot.v_max=0.3"] {
            assert!(t.iter().any(|s| s == f), "facet {f}: {t:?}");
        }
        assert_eq!(text_at(&svg, "16").len(), 2, "{t:?}");
        assert!(!t.iter().any(|s| s.starts_with("cell")), "{t:?}");
    }

    #[test]
    fn fitness_shows_the_population_mean_and_why_the_best_can_drop() {
        let d = tempfile::tempdir().unwrap();
        fitness(d.path(), &[panel(3, 4)]).unwrap();
        let svg = std::fs::read_to_string(d.path().join("fitness.svg")).unwrap();
        let t = texts(&svg);
        assert!(
            t.iter().any(|s| s == "population mean, mean of 3 runs"),
            "{t:?}"
        );
        assert!(t.iter().any(|s| s.contains("elitism")), "{t:?}");
        // Without population data there is no such legend entry.
        let mut p = panel(3, 4);
        p.population.clear();
        fitness(d.path(), &[p]).unwrap();
        let svg = std::fs::read_to_string(d.path().join("fitness.svg")).unwrap();
        assert!(!texts(&svg).iter().any(|s| s.starts_with("population")));
    }

    #[test]
    fn heatmap_panels_share_one_colour_scale() {
        let d = tempfile::tempdir().unwrap();
        // Panel A: all its time in one cell (share 1); panel B: half in each of two
        // cells (share 0.5 each). On one scale B's cells are lighter than A's.
        let panels = [
            Occupancy {
                title: "dropper (team D1+C1, trial 1)".into(),
                positions: vec![(1.05, 1.05); 10],
            },
            Occupancy {
                title: "collector (team D1+C1, trial 1)".into(),
                positions: [(3.05, 1.05), (5.05, 2.05)].repeat(5),
            },
        ];
        heatmap(&d.path().join("h.svg"), &outline(), &panels).unwrap();
        let svg = std::fs::read_to_string(d.path().join("h.svg")).unwrap();
        let hex = |c: RGBColor| format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
        let cells_of = |c: RGBColor| {
            svg.split("<rect")
                .skip(1)
                .filter(|r| r.contains(&hex(c)))
                .count()
        };
        assert_eq!(cells_of(heat_colour(1.0)), 1);
        assert_eq!(cells_of(heat_colour(0.5f64.sqrt())), 2);
        // One colour bar, with its labels up to A's 100 %.
        let t = texts(&svg);
        assert_eq!(t.iter().filter(|s| s.ends_with('%')).count(), 6, "{t:?}");
        assert!(t.iter().any(|s| s == "100.00 %"), "{t:?}");
        assert!(t.iter().any(|s| s.contains("one for all panels")), "{t:?}");
    }
}
