//! Figures of a study, drawn with plotters as PNG and SVG with an embedded font (DejaVu
//! Sans), so they render on machines without system fonts.
//!
//! - `fitness`: best fitness per generation, one panel per behaviour, each run dashed and
//!   the mean over runs bold.
//! - `posteval`: post-evaluation score distribution per team (box: quartiles, line: median,
//!   whiskers: min–max, dots: trials).
//! - `sweep`: team score per cell of a sweep, generalist pairs vs same-run
//!   dropper–collector pairs (one dot per run, bar: mean).
//! - `lines`: series of means with a shaded band (e.g. a 95 % confidence interval)
//!   against a logarithmic x axis (the `budget` study's figures).

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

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

fn draw_fitness<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[FitnessPanel],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, p) in areas.iter().zip(panels) {
        let gens = p.runs.iter().map(Vec::len).max().unwrap_or(1).max(2);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..(gens - 1) as f64, 0f64..p.y_max)?;
        chart
            .configure_mesh()
            .x_desc("generation")
            .y_desc(p.y_label.as_str())
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| {
                if *y <= p.y_top + 1e-9 {
                    format!("{y:.0}")
                } else {
                    String::new()
                }
            })
            .y_labels(p.y_max.ceil() as usize + 1)
            .light_line_style(WHITE)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()?;
        // One legend entry per run for a few runs; one for all of them beyond that.
        let many = p.runs.len() > RUN_COLOURS.len();
        for (k, run) in p.runs.iter().enumerate() {
            let c = RUN_COLOURS[k % RUN_COLOURS.len()];
            let series = chart.draw_series(DashedLineSeries::new(
                run.iter().enumerate().map(|(g, &f)| (g as f64, f)),
                6,
                4,
                c.stroke_width(1),
            ))?;
            if !many || k == 0 {
                let label = if many {
                    format!("each of {} runs", p.runs.len())
                } else {
                    format!("run {}", k + 1)
                };
                series.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(1))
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
            .label("mean of runs")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(3)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    root.present()
}

fn draw_posteval<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
) -> DrawResult<DB> {
    let y_max = y_top + 2.0;
    root.fill(&WHITE)?;
    let n = teams.len().max(1);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, 0f64..y_max)?;
    let names: Vec<String> = teams.iter().map(|t| t.name.clone()).collect();
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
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
        .x_desc("team")
        .y_desc("objects in the nest after the trial")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()?;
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
        if t.scores.len() > 200 {
            continue;
        }
        let k = t.scores.len().max(1) as f64;
        chart.draw_series(t.scores.iter().enumerate().map(|(j, &s)| {
            let off = -w + 2.0 * w * (j as f64 + 0.5) / k;
            Circle::new((x + off, s), 3, BLACK.mix(0.6).filled())
        }))?;
    }
    for (g, label) in [
        "generalist pairs",
        "dropper–collector (same run)",
        "dropper–collector (other combinations)",
    ]
    .iter()
    .enumerate()
    {
        if teams.iter().any(|t| t.group == g) {
            let c = GROUP_COLOURS[g];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(-10.0, -10.0), (-9.0, -9.0)],
                    c.mix(0.35).filled(),
                )))?
                .label(*label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.mix(0.6).filled())
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 13))
        .draw()?;
    root.present()
}

/// Draws with `draw` into `dir/name.png` and `dir/name.svg` (each written atomically).
fn both(
    dir: &Path,
    name: &str,
    size: (u32, u32),
    draw_png: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    draw_svg: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|e| FileError::new("cannot create folder", dir, e))?;
    let err = |message: String| FigureError::Draw {
        name: name.to_string(),
        message,
    };
    let tmp_png = dir.join(format!(".{name}.tmp.png"));
    {
        let root = BitMapBackend::new(&tmp_png, size).into_drawing_area();
        draw_png(&root).map_err(err)?;
    }
    let png = dir.join(format!("{name}.png"));
    std::fs::rename(&tmp_png, &png)
        .map_err(|e| FileError::new("cannot rename into place", &png, e))?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_svg(&root).map_err(err)?;
    }
    files::write_atomic(&dir.join(format!("{name}.svg")), svg.as_bytes())?;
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
) -> Result<(), FigureError> {
    let size = ((90 * teams.len() as u32).max(1000) + 100, 520);
    both(
        dir,
        "posteval",
        size,
        |r| draw_posteval(r, teams, title, y_top).map_err(|e| e.to_string()),
        |r| draw_posteval(r, teams, title, y_top).map_err(|e| e.to_string()),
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
        .x_label_formatter(&|x| format!("{x:.0}"))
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
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 13))
        .draw()?;
    root.present()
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

/// Heatmap cell size, m.
const CELL: f64 = 0.1;

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    arena: &ArenaOutline,
    panels: &[Occupancy],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    let (nx, ny) = (
        (arena.length / CELL).ceil() as usize,
        (arena.width / CELL).ceil() as usize,
    );
    for (area, p) in areas.iter().zip(panels) {
        let mut grid = vec![0usize; nx * ny];
        for &(x, y) in &p.positions {
            let i = ((x / CELL) as usize).min(nx - 1);
            let j = ((y / CELL) as usize).min(ny - 1);
            grid[j * nx + i] += 1;
        }
        let total = p.positions.len().max(1) as f64;
        let max = grid.iter().copied().max().unwrap_or(0).max(1) as f64;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!(
                    "{} — share of time per {:.0} cm cell (darkest = {:.2} %)",
                    p.title,
                    CELL * 100.0,
                    100.0 * max / total
                ),
                ("sans-serif", 17),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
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
                    let v = (c as f64 / max).sqrt();
                    let colour = RGBColor(
                        255,
                        (255.0 * (1.0 - 0.85 * v)) as u8,
                        (255.0 * (1.0 - v)) as u8,
                    );
                    Rectangle::new(
                        [(i * CELL, j * CELL), ((i + 1.0) * CELL, (j + 1.0) * CELL)],
                        colour.filled(),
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
    }
    root.present()
}

/// Writes an occupancy heatmap PNG (one panel per role) to `path`, atomically.
pub fn heatmap(path: &Path, arena: &ArenaOutline, panels: &[Occupancy]) -> Result<(), FigureError> {
    register_font();
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| FileError::new("cannot create folder", dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "heatmap".into());
    let tmp = dir.join(format!(".{name}.tmp.png"));
    let h = 330 * panels.len().max(1) as u32;
    {
        let root = BitMapBackend::new(&tmp, (800, h)).into_drawing_area();
        draw_heatmap(&root, arena, panels).map_err(|e| FigureError::Draw {
            name: name.clone(),
            message: e.to_string(),
        })?;
    }
    std::fs::rename(&tmp, path).map_err(|e| FileError::new("cannot rename into place", path, e))?;
    Ok(())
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
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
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
    for (g, label) in [
        "generalist pairs (one dot per run)",
        "dropper–collector pairs, same run",
    ]
    .iter()
    .enumerate()
    {
        let c = GROUP_COLOURS[g];
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(*label)
            .legend(move |(x, y)| Circle::new((x + 7, y), 4, c.filled()));
    }
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
        .label("mean of runs")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(3)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 13))
        .draw()?;
    root.present()
}

/// Writes `sweep.png` and `sweep.svg` into `dir`: per cell, the team scores of generalist
/// pairs and same-run dropper–collector pairs (dots) and their means (bars), with each
/// cell's `note` above it.
pub fn sweep(
    dir: &Path,
    cells: &[SweepCellScores],
    title: &str,
    x_desc: &str,
    y_top: f64,
) -> Result<(), FigureError> {
    let size = ((110 * cells.len() as u32).max(900) + 100, 520);
    both(
        dir,
        "sweep",
        size,
        |r| draw_sweep(r, cells, title, x_desc, y_top).map_err(|e| e.to_string()),
        |r| draw_sweep(r, cells, title, x_desc, y_top).map_err(|e| e.to_string()),
    )
}
