//! Figures of a study, drawn with plotters as SVG; the PNG is rendered from that SVG with
//! resvg (at twice the size) and the embedded DejaVu Sans font, so both look the same and
//! render on machines without system fonts. Every figure goes through [`both`], so a new
//! figure gets that for free. Axes that count things (generations, objects) get integer
//! ticks only ([`integer_ticks`]).
//!
//! - `fitness`: best fitness per generation, one panel per behaviour, each run dashed and
//!   the mean over runs bold.
//! - `posteval`: post-evaluation score distribution per team (box: quartiles, line: median,
//!   diamond: mean, whiskers: min–max, dots: trials).
//! - `sweep`: team score per cell of a sweep, generalist pairs vs same-run
//!   dropper–collector pairs (one dot per run, bar: mean).
//! - `heatmap`: occupancy of the arena per role, at equal scale in x and y, with a colour
//!   bar.
//! - `team_size`: score per robot against team size (log2 axis labelled with the
//!   sizes), a colour per team kind, solid for the fixed arena and dashed for the
//!   density arena.
//! - `lines`: series of means with a shaded band (e.g. a 95 % confidence interval)
//!   against a logarithmic x axis (the `budget` study's figures).
//!
//! This module only draws: it never reads results files.

use std::path::Path;
use std::sync::{Once, OnceLock};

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

/// Pixel scale of PNGs relative to the SVG's size.
pub const PNG_ZOOM: f32 = 2.0;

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

/// Renders SVG text to pixels at `zoom` × its size (deterministic: same SVG, same pixels).
pub fn rasterize(svg: &str, zoom: f32) -> Result<tiny_skia::Pixmap, String> {
    let tree = usvg::Tree::from_str(svg, svg_options()).map_err(|e| e.to_string())?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(zoom)
        .ok_or("empty figure")?;
    let mut pixmap =
        tiny_skia::Pixmap::new(size.width(), size.height()).ok_or("figure too large")?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(zoom, zoom),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap)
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

/// One behaviour's panel: title, y-axis label, best fitness per generation per run.
pub struct FitnessPanel {
    /// Panel title.
    pub title: String,
    /// Y-axis label (with unit).
    pub y_label: String,
    /// Per run, the best fitness of each generation.
    pub runs: Vec<Vec<f64>>,
    /// Upper end of the y axis (headroom above `y_top` holds the legend).
    pub y_max: f64,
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

const RUN_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const GROUP_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(150, 150, 150),
];

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Colour of run `k` of `runs`: the cycling palette for up to six runs, one grey for more
/// (the legend then has one entry, in that grey).
fn run_colour(k: usize, runs: usize) -> RGBColor {
    if runs > RUN_COLOURS.len() {
        RGBColor(140, 140, 140)
    } else {
        RUN_COLOURS[k % RUN_COLOURS.len()]
    }
}

fn draw_fitness<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[FitnessPanel],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, p) in areas.iter().zip(panels) {
        let gens = p.runs.iter().map(Vec::len).max().unwrap_or(1).max(2);
        let x_ticks = integer_ticks(gens - 1, 10);
        let y_ticks = integer_ticks(p.y_top.max(0.0).round() as usize, 10);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..(gens - 1) as f64, 0f64..p.y_max)?;
        let y_top = p.y_top;
        chart
            .configure_mesh()
            .x_desc("generation")
            .y_desc(p.y_label.as_str())
            .x_labels(x_ticks.len())
            .y_labels(label_count(p.y_max, &y_ticks))
            .x_label_formatter(&integer_label)
            .y_label_formatter(&|y| {
                if *y <= y_top + 1e-9 {
                    integer_label(y)
                } else {
                    String::new()
                }
            })
            .disable_y_mesh()
            .set_tick_mark_size(LabelAreaPosition::Left, 0)
            .light_line_style(TRANSPARENT)
            .bold_line_style(BLACK.mix(0.12))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()?;
        // Grid lines only where there are labels (none in the legend's headroom).
        y_grid(&mut chart, &y_ticks)?;
        // One legend entry per run for a few runs; one (grey, like the runs) beyond that.
        let n = p.runs.len();
        let many = n > RUN_COLOURS.len();
        for (k, run) in p.runs.iter().enumerate() {
            let c = run_colour(k, n);
            let series = chart.draw_series(DashedLineSeries::new(
                run.iter().enumerate().map(|(g, &f)| (g as f64, f)),
                6,
                4,
                c.stroke_width(1),
            ))?;
            if !many || k == 0 {
                let label = if many {
                    format!("each of {n} runs")
                } else {
                    format!("run {}", k + 1)
                };
                // Dashed in the legend too: 6 px dashes, 4 px gaps.
                series.label(label).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (6, 0)], c.stroke_width(1))
                        + PathElement::new(vec![(10, 0), (16, 0)], c.stroke_width(1))
                        + PathElement::new(vec![(20, 0), (24, 0)], c.stroke_width(1))
                });
            }
        }
        let mean: Vec<(f64, f64)> = (0..gens)
            .filter_map(|g| {
                let v: Vec<f64> = p.runs.iter().filter_map(|r| r.get(g).copied()).collect();
                (!v.is_empty()).then(|| (g as f64, v.iter().sum::<f64>() / v.len() as f64))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(mean, BLACK.stroke_width(3)))?
            .label(format!("mean of {n} runs"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.9, Some(30))?;
    }
    root.present()
}

fn draw_posteval<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
    legend: &[String; 3],
) -> DrawResult<DB> {
    let y_max = y_top + 2.0;
    root.fill(&WHITE)?;
    let n = teams.len().max(1);
    let (w, h) = root.dim_in_pixel();
    // What the marks mean, under the plot.
    root.draw(&Text::new(
        "box: quartiles Q1–Q3 · line: median · diamond: mean · whiskers: min–max · dots: trials",
        (w as i32 - 15, h as i32 - 8),
        ("sans-serif", 13)
            .into_font()
            .color(&BLACK.mix(0.75))
            .pos(Pos::new(HPos::Right, VPos::Bottom)),
    ))?;
    let y_ticks = integer_ticks(y_top.max(0.0).round() as usize, 10);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .margin_bottom(28)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..y_max)?;
    let names: Vec<String> = teams.iter().map(|t| t.name.clone()).collect();
    chart
        .configure_mesh()
        .x_labels(n)
        .y_labels(label_count(y_max, &y_ticks))
        .x_label_formatter(&|x| category_label(&names, *x))
        .disable_x_mesh()
        .disable_y_mesh()
        .set_tick_mark_size(LabelAreaPosition::Left, 0)
        .y_label_formatter(&|y| {
            if *y <= y_top + 1e-9 {
                integer_label(y)
            } else {
                String::new()
            }
        })
        .light_line_style(TRANSPARENT)
        .x_desc("team")
        .y_desc("objects in the nest after the trial")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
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
            c.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x - w, d.median), (x + w, d.median)],
            BLACK.stroke_width(3),
        )))?;
        for (a, b) in [(d.min, d.q1), (d.q3, d.max)] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, a), (x, b)],
                c.stroke_width(1),
            )))?;
        }
        for (a, b) in [(d.min, d.min), (d.max, d.max)] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x - w / 2.0, a), (x + w / 2.0, b)],
                c.stroke_width(1),
            )))?;
        }
        // Trials as dots, spread deterministically across the box width (not for pooled
        // groups of hundreds of trials).
        if t.scores.len() <= 200 {
            let k = t.scores.len().max(1) as f64;
            chart.draw_series(t.scores.iter().enumerate().map(|(j, &s)| {
                let off = -w + 2.0 * w * (j as f64 + 0.5) / k;
                Circle::new((x + off, s), 3, BLACK.mix(0.6).filled())
            }))?;
        }
        // The mean (the summary compares means): a white diamond outlined in black.
        let mean = t.scores.iter().sum::<f64>() / t.scores.len().max(1) as f64;
        let diamond = vec![(0, -7), (7, 0), (0, 7), (-7, 0)];
        chart.draw_series(std::iter::once(
            EmptyElement::at((x, mean))
                + Polygon::new(diamond.clone(), WHITE.filled())
                + PathElement::new(
                    diamond
                        .iter()
                        .chain(&diamond[..1])
                        .copied()
                        .collect::<Vec<_>>(),
                    BLACK.stroke_width(2),
                ),
        ))?;
    }
    for (g, label) in legend.iter().enumerate() {
        if teams.iter().any(|t| t.group == g) {
            let c = GROUP_COLOURS[g];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(-10.0, -10.0), (-9.0, -9.0)],
                    c.mix(0.35).filled(),
                )))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.mix(0.6).filled())
                });
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.9, None)?;
    root.present()
}

/// Draws with `draw_svg` into `dir/name.svg`, and renders that SVG (at [`PNG_ZOOM`] × the
/// size) into `dir/name.png`; each written atomically. `_draw_png` is not called: it is
/// kept so figures written against the earlier two-backend helper still compile.
fn both(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    _draw_png: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    draw_svg: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    svg_and_png(&dir.join(format!("{name}.svg")), size, draw_svg)
}

/// Draws with `draw` into the SVG file `svg_path` and renders it into the PNG next to it
/// (same name, `.png`); both written atomically.
fn svg_and_png(
    svg_path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    register_font();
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
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(&root).map_err(err)?;
    }
    let png = rasterize(&svg, PNG_ZOOM)
        .map_err(err)?
        .encode_png()
        .map_err(|e| err(e.to_string()))?;
    files::write_atomic(&svg_path.with_extension("png"), &png)?;
    files::write_atomic(svg_path, svg.as_bytes())?;
    Ok(())
}

/// Writes `fitness.png` and `fitness.svg` into `dir`.
pub fn fitness(dir: &Path, panels: &[FitnessPanel]) -> Result<(), FigureError> {
    let size = (520 * panels.len().max(1) as u32, 460);
    both(
        dir,
        "fitness",
        size,
        |r| draw_fitness(r, panels).map_err(|e| e.to_string()),
        |r| draw_fitness(r, panels).map_err(|e| e.to_string()),
    )
}

/// Writes `posteval.png` and `posteval.svg` into `dir`.
pub fn posteval(
    dir: &Path,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
    legend: &[String; 3],
) -> Result<(), FigureError> {
    let size = ((90 * teams.len() as u32).max(1000) + 100, 520);
    both(
        dir,
        "posteval",
        size,
        |r| draw_posteval(r, teams, title, y_top, legend).map_err(|e| e.to_string()),
        |r| draw_posteval(r, teams, title, y_top, legend).map_err(|e| e.to_string()),
    )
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
    /// File stem (`NAME.png`, `NAME.svg`).
    pub name: &'a str,
    /// Title.
    pub title: &'a str,
    /// X-axis label (the axis is logarithmic).
    pub x_label: &'a str,
    /// Y-axis label.
    pub y_label: &'a str,
    /// Upper end of the y axis.
    pub y_max: f64,
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &LineChart,
    series: &[Series],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p[0]));
    let (lo, hi) = xs.fold((f64::INFINITY, 0f64), |(a, b), x| (a.min(x), b.max(x)));
    let (lo, hi) = if lo.is_finite() && lo > 0.0 {
        (lo / 1.25, hi * 1.25)
    } else {
        (1.0, 10.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(c.title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d((lo..hi).log_scale(), 0f64..c.y_max)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .x_label_formatter(&|x| one_two_five(*x))
        .light_line_style(WHITE)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    for (k, s) in series.iter().enumerate() {
        let col = RUN_COLOURS[k % RUN_COLOURS.len()];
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
            chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.18).filled())))?;
        }
        let line: Vec<(f64, f64)> = s.points.iter().map(|p| (p[0], p[1])).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), col.stroke_width(2)))?
            .label(s.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
        chart.draw_series(line.into_iter().map(|p| Circle::new(p, 4, col.filled())))?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.85, None)?;
    root.present()
}

/// The legend box of every figure: at `position`, on white of opacity `fill`, with a
/// thin border; `area` sets the width of the legend's sample lines, px.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    fill: f64,
    area: Option<u32>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut style = chart.configure_series_labels();
    style
        .position(position)
        .background_style(WHITE.mix(fill))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 13));
    if let Some(px) = area {
        style.legend_area_size(px);
    }
    style.draw()
}

/// A log-axis tick label: only 1, 2 and 5 times a power of ten are labelled (so labels
/// do not crowd between decades).
fn one_two_five(x: f64) -> String {
    if x <= 0.0 {
        return String::new();
    }
    let m = x / 10f64.powf(x.log10().floor());
    if [1.0, 2.0, 5.0, 10.0].iter().any(|k| (m - k).abs() < 1e-6) {
        format!("{x:.0}")
    } else {
        String::new()
    }
}

/// Writes `NAME.png` and `NAME.svg` into `dir`: each series as a line of means with
/// markers and a shaded band, against a logarithmic x axis.
pub fn lines(dir: &Path, chart: &LineChart, series: &[Series]) -> Result<(), FigureError> {
    both(
        dir,
        chart.name,
        (1000, 560),
        |r| draw_lines(r, chart, series).map_err(|e| e.to_string()),
        |r| draw_lines(r, chart, series).map_err(|e| e.to_string()),
    )
}

/// Occupancy of one role over the arena.
pub struct Occupancy {
    /// Panel title.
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

/// Heatmap plot scale, px per m (equal in x and y), for arenas up to
/// `HEATMAP_MAX_PLOT_PX` / 100 m long.
const HEATMAP_PX_PER_M: f64 = 100.0;
/// Most plot pixels along the arena's longer side: a larger arena is drawn at fewer px
/// per m (still equal in x and y).
const HEATMAP_MAX_PLOT_PX: f64 = 2400.0;

/// Heatmap cell size of an arena, m: 10 cm, or larger so that the longer side has at most
/// `HEATMAP_MAX_CELLS` cells.
fn heatmap_cell(arena: &ArenaOutline) -> f64 {
    CELL.max(arena.length.max(arena.width) / HEATMAP_MAX_CELLS)
}

/// Heatmap plot scale of an arena, px per m.
fn heatmap_px_per_m(arena: &ArenaOutline) -> f64 {
    HEATMAP_PX_PER_M.min(HEATMAP_MAX_PLOT_PX / arena.length.max(arena.width))
}
/// Heatmap layout, px: margin, axis label areas, title height, colour-bar column width.
const HM_MARGIN: u32 = 10;
const HM_X_LABELS: u32 = 35;
const HM_Y_LABELS: u32 = 45;
const HM_TITLE: u32 = 30;
const HM_BAR: u32 = 150;

/// Plot size of a heatmap panel, px: the arena at [`HEATMAP_PX_PER_M`] in both directions.
fn heatmap_plot_px(arena: &ArenaOutline) -> (u32, u32) {
    let k = heatmap_px_per_m(arena);
    (
        ((arena.length * k).round() as u32).max(1),
        ((arena.width * k).round() as u32).max(1),
    )
}

/// Heatmap colour of a cell at `v` ∈ [0, 1] of the colour scale (white → orange → dark red).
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
    for (area, p) in areas.iter().zip(panels) {
        let mut grid = vec![0usize; nx * ny];
        for &(x, y) in &p.positions {
            let i = ((x / cell) as usize).min(nx - 1);
            let j = ((y / cell) as usize).min(ny - 1);
            grid[j * nx + i] += 1;
        }
        let total = p.positions.len().max(1) as f64;
        let max = grid.iter().copied().max().unwrap_or(0).max(1) as f64;
        let (title, rest) = area.split_vertically(HM_TITLE);
        title.draw(&Text::new(
            format!(
                "{} — share of time per {} cell (square-root colour scale)",
                p.title,
                if cell < 1.0 {
                    format!("{:.0} cm", cell * 100.0)
                } else {
                    format!("{cell:.3} m")
                }
            ),
            (HM_MARGIN as i32 + HM_Y_LABELS as i32, 8),
            ("sans-serif", 17),
        ))?;
        let (plot_area, bar_area) = rest.split_horizontally(plot_w + 2 * HM_MARGIN + HM_Y_LABELS);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(HM_MARGIN)
            .x_label_area_size(HM_X_LABELS)
            .y_label_area_size(HM_Y_LABELS)
            .build_cartesian_2d(0f64..arena.length, 0f64..arena.width)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 13))
            .draw()?;
        chart.draw_series(
            grid.iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .map(|(k, &c)| {
                    let (i, j) = ((k % nx) as f64, (k / nx) as f64);
                    // Square-root scale so rarely visited cells stay visible.
                    Rectangle::new(
                        [(i * cell, j * cell), ((i + 1.0) * cell, (j + 1.0) * cell)],
                        heat_colour((c as f64 / max).sqrt()).filled(),
                    )
                }),
        )?;
        for (b, name) in arena.borders.iter().zip(["cache", "slope", "source"]) {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(*b, 0.0), (*b, arena.width)],
                BLACK.mix(0.5).stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                name.to_string(),
                (*b + 0.05, arena.width - 0.05),
                ("sans-serif", 13),
            )))?;
        }
        chart.draw_series(std::iter::once(Text::new(
            "nest".to_string(),
            (0.05, arena.width - 0.05),
            ("sans-serif", 13),
        )))?;
        // Colour bar: the square-root scale, labelled in % of the time.
        let share = |v: f64| 100.0 * max * v * v / total;
        let mut bar = ChartBuilder::on(&bar_area)
            .margin(HM_MARGIN)
            .margin_left(5)
            .x_label_area_size(HM_X_LABELS)
            .y_label_area_size(0)
            .right_y_label_area_size(60)
            .build_cartesian_2d(0f64..1.0, 0f64..1.0)?
            .set_secondary_coord(0f64..1.0, 0f64..1.0);
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .disable_y_axis()
            .draw()?;
        bar.configure_secondary_axes()
            .y_labels(6)
            .y_label_formatter(&|v| format!("{:.2} %", share(*v)))
            .label_style(("sans-serif", 12))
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

/// Pixel size of a heatmap figure with `panels` panels: equal px per m in x and y.
pub fn heatmap_size(arena: &ArenaOutline, panels: usize) -> (u32, u32) {
    let (pw, ph) = heatmap_plot_px(arena);
    (
        pw + 2 * HM_MARGIN + HM_Y_LABELS + HM_BAR,
        (ph + 2 * HM_MARGIN + HM_X_LABELS + HM_TITLE) * panels.max(1) as u32,
    )
}

/// Writes an occupancy heatmap (one panel per role) as SVG and PNG: `path` names either
/// (`.png` or `.svg`), the other goes next to it with the other extension. Both atomically.
pub fn heatmap(path: &Path, arena: &ArenaOutline, panels: &[Occupancy]) -> Result<(), FigureError> {
    let size = heatmap_size(arena, panels.len());
    svg_and_png(&path.with_extension("svg"), size, |r| {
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

fn draw_team_size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lines: &[TeamSizeLine],
    title: &str,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let log2 = |n: usize| (n.max(1) as f64).log2();
    let xs = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| log2(p.0)));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (1.0, 1.0) };
    let top = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    // Headroom above the highest point holds the legend.
    let y_max = (top * 1.35).max(0.5);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 19))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((lo - 0.3)..(hi + 0.3), 0f64..y_max)?;
    chart
        .configure_mesh()
        .x_desc("team size (robots, logarithmic)")
        .y_desc("objects in the nest per robot (mean over runs)")
        .x_labels(20)
        .x_label_formatter(&|x| power_of_two_label(*x))
        .disable_x_mesh()
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.12))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    for l in lines {
        let c = GROUP_COLOURS[l.group.min(GROUP_COLOURS.len() - 1)];
        let pts: Vec<(f64, f64)> = l.points.iter().map(|&(n, v)| (log2(n), v)).collect();
        let style = c.stroke_width(2);
        let series = if l.dashed {
            chart.draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))?
        } else {
            chart.draw_series(LineSeries::new(pts.clone(), style))?
        };
        let dashed = l.dashed;
        series.label(l.name.as_str()).legend(move |(x, y)| {
            // Two segments: apart when dashed, touching when solid.
            let gap = if dashed { (8, 13) } else { (11, 11) };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (gap.0, 0)], c.stroke_width(2))
                + PathElement::new(vec![(gap.1, 0), (21, 0)], c.stroke_width(2))
        });
        chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 4, c.filled())))?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85, None)?;
    root.present()
}

/// Writes `team_size.svg` and `team_size.png` into `dir`: per line, the mean score per
/// robot against team size (logarithmic x axis labelled with the sizes).
pub fn team_size(dir: &Path, lines: &[TeamSizeLine], title: &str) -> Result<(), FigureError> {
    both(
        dir,
        "team_size",
        (900, 520),
        |r| draw_team_size(r, lines, title).map_err(|e| e.to_string()),
        |r| draw_team_size(r, lines, title).map_err(|e| e.to_string()),
    )
}

/// One cell of a sweep: team scores (one per run) of generalist pairs and of
/// dropper–collector pairs.
pub struct SweepCellScores {
    /// X label (the cell's values, or its number).
    pub label: String,
    /// Team score of each generalist pair (mean over its trials).
    pub generalist: Vec<f64>,
    /// Team score of each same-run dropper–collector pair.
    pub specialist: Vec<f64>,
    /// Shown above the cell (e.g. "p=0.03*"); may be empty.
    pub note: String,
}

fn draw_sweep<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cells: &[SweepCellScores],
    title: &str,
    x_desc: &str,
    y_top: f64,
    legend: &[String; 2],
) -> DrawResult<DB> {
    // Headroom above the highest score: the cells' notes, then the legend.
    let y_max = y_top + 2.8;
    root.fill(&WHITE)?;
    let n = cells.len().max(1);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 19))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..y_max)?;
    let names: Vec<String> = cells.iter().map(|c| c.label.clone()).collect();
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| category_label(&names, *x))
        .disable_x_mesh()
        .y_label_formatter(&|y| {
            if *y <= y_top + 1e-9 {
                format!("{y:.0}")
            } else {
                String::new()
            }
        })
        .y_labels(y_max.ceil() as usize + 1)
        .light_line_style(WHITE)
        .x_desc(x_desc)
        .y_desc("team score (mean objects in the nest per trial)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
    let w = 0.14;
    for (i, c) in cells.iter().enumerate() {
        for (g, (scores, dx)) in [(&c.generalist, -0.19), (&c.specialist, 0.19)]
            .into_iter()
            .enumerate()
        {
            let colour = GROUP_COLOURS[g];
            let x = i as f64 + dx;
            let k = scores.len().max(1) as f64;
            chart.draw_series(scores.iter().enumerate().map(|(j, &s)| {
                let off = -w + 2.0 * w * (j as f64 + 0.5) / k;
                Circle::new((x + off, s), 4, colour.mix(0.8).filled())
            }))?;
            if !scores.is_empty() {
                let mean = scores.iter().sum::<f64>() / scores.len() as f64;
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x - w - 0.03, mean), (x + w + 0.03, mean)],
                    BLACK.stroke_width(3),
                )))?;
            }
        }
        if !c.note.is_empty() {
            chart.draw_series(std::iter::once(Text::new(
                c.note.clone(),
                (i as f64 - 0.3, y_top + 0.6),
                ("sans-serif", 13),
            )))?;
        }
    }
    for (g, label) in legend.iter().enumerate() {
        let c = GROUP_COLOURS[g];
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(label.as_str())
            .legend(move |(x, y)| Circle::new((x + 7, y), 4, c.filled()));
    }
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
        .label("mean of runs")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(3)));
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85, None)?;
    root.present()
}

/// Writes `sweep.png` and `sweep.svg` into `dir`: per cell, the team scores of generalist
/// pairs and same-run dropper–collector pairs (dots) and their means (bars), with each
/// cell's `note` above it; `legend` names the two groups.
pub fn sweep(
    dir: &Path,
    cells: &[SweepCellScores],
    title: &str,
    x_desc: &str,
    y_top: f64,
    legend: &[String; 2],
) -> Result<(), FigureError> {
    let size = ((110 * cells.len() as u32).max(900) + 100, 520);
    both(
        dir,
        "sweep",
        size,
        |r| draw_sweep(r, cells, title, x_desc, y_top, legend).map_err(|e| e.to_string()),
        |r| draw_sweep(r, cells, title, x_desc, y_top, legend).map_err(|e| e.to_string()),
    )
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
            y_max: 9.0,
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
        for label in ["run 1", "run 2", "run 3", "mean of 3 runs", "generation"] {
            assert!(t.iter().any(|s| s == label), "{label} missing: {t:?}");
        }
    }

    #[test]
    fn the_png_is_rendered_from_the_svg_at_twice_its_size() {
        let d = tempfile::tempdir().unwrap();
        fitness(d.path(), &[panel(2, 5), panel(2, 5)]).unwrap();
        let png = std::fs::read(d.path().join("fitness.png")).unwrap();
        assert_eq!(png_size(&png), (2 * 2 * 520, 2 * 460));
        // Deterministic: the same figure gives the same bytes.
        let e = tempfile::tempdir().unwrap();
        fitness(e.path(), &[panel(2, 5), panel(2, 5)]).unwrap();
        assert_eq!(png, std::fs::read(e.path().join("fitness.png")).unwrap());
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
        for c in &RUN_COLOURS[1..] {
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
        let legend = ["G teams".into(), "same run".into(), "others".into()];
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
        // 10 cm cells at 100 px/m (the colour bar's slices are wider than high).
        let square = cells.iter().filter(|(w, h)| w == h).count();
        assert!(square > 100, "{} of {} cells square", square, cells.len());
        assert!(cells
            .iter()
            .filter(|(w, _)| *w == 10.0)
            .all(|(_, h)| *h == 10.0));
        let png = std::fs::read(&path).unwrap();
        let (w, h) = heatmap_size(&arena, 1);
        assert_eq!(png_size(&png), (2 * w, 2 * h));
        assert!(
            texts(&svg).iter().any(|s| s.ends_with('%')),
            "colour bar has no scale"
        );
    }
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
            let col = RUN_COLOURS[0];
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
    let size = (260 * groups.len().max(1) as u32, 420);
    both(
        dir,
        "transfer",
        size,
        |r| draw_transfer(r, groups, levels).map_err(|e| e.to_string()),
        |r| draw_transfer(r, groups, levels).map_err(|e| e.to_string()),
    )
}
