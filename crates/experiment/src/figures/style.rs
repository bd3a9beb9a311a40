//! Print sizes, fonts, the colour-blind-safe palette, markers and dash patterns, and how
//! a styled series is drawn.

use plotters::prelude::*;

/// SVG user units per typographic point (1/72 in): figures are drawn in half points.
pub const UNITS_PER_PT: u32 = 2;
/// Resolution of the PNGs, dots per inch.
pub const PNG_DPI: f32 = 300.0;
/// plotters' SVG backend writes a font of size `s` (whole units: axis labels drop the
/// fraction) as `font-size` `s / 1.24`: the sizes below are what to ask plotters for.
/// (Its text measure at `s` is close to the width the SVG renders.)
pub(super) const PLOTTERS_FONT: f64 = 1.24;
/// Tick labels and legend text: 7.3 pt in the SVG (18 / 1.24 / 2).
pub const FONT_TICK: f64 = 18.0;
/// Axis titles: 8.1 pt in the SVG.
pub const FONT_LABEL: f64 = 20.0;
/// Figure and panel titles: 8.9 pt in the SVG.
pub const FONT_TITLE: f64 = 22.0;
/// Outward tick marks, units (2 pt; plotters puts the labels twice that far off the axis).
pub(super) const TICK: i32 = 2 * UNITS_PER_PT as i32;
/// Lines of series, units (1 pt).
pub(super) const LINE: u32 = UNITS_PER_PT;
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
pub(super) fn inches(inches: f64) -> u32 {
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
/// other combinations (grey), coevolved pairs (bluish green).
pub(super) const GROUP_COLOURS: [RGBColor; 4] = [
    OKABE_ITO[5],
    OKABE_ITO[6],
    RGBColor(136, 136, 136),
    OKABE_ITO[3],
];

/// Grey of every run when there are more runs than [`SERIES_COLOURS`].
pub(super) const MANY_RUNS: RGBColor = RGBColor(140, 140, 140);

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
    pub(super) fn outline(self, r: f64) -> Vec<(i32, i32)> {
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
pub(super) const MARKER_R: f64 = 2.5 * UNITS_PER_PT as f64;

pub(super) type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws the line of `points` in `style` (solid or dashed) and its markers on `chart`.
pub(super) fn draw_styled<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: &[(X::ValueType, Y::ValueType)],
    style: SeriesStyle,
) -> Drawn<DB>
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
