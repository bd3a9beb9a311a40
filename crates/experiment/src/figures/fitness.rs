//! The `fitness` and `posteval` figures of a study.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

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
pub(super) fn run_style(k: usize, runs: usize) -> SeriesStyle {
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
pub(super) const BEST_MEAN: SeriesStyle = SeriesStyle {
    colour: RGBColor(0, 0, 0),
    marker: None,
    dash: None,
    width: 3 * UNITS_PER_PT / 2,
};

/// The mean over runs of the population's mean fitness: bold, dotted, black.
pub(super) const POPULATION_MEAN: SeriesStyle = SeriesStyle {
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
pub(super) fn mean_over_runs(runs: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let gens = runs.iter().map(Vec::len).max().unwrap_or(0);
    (0..gens)
        .filter_map(|g| {
            let v: Vec<f64> = runs.iter().filter_map(|r| r.get(g).copied()).collect();
            (!v.is_empty()).then(|| (g as f64, v.iter().sum::<f64>() / v.len() as f64))
        })
        .collect()
}

pub(super) fn draw_fitness<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[FitnessPanel],
) -> Drawn<DB> {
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
    let (rows, columns) = grid(panels.len());
    let areas = plots.split_evenly((rows, columns));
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
pub(super) const BOX_NOTE: &str =
    "Box: quartiles Q1–Q3 · line: median · diamond: mean · whiskers: min–max · dots: trials.";

pub(super) fn draw_posteval<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
    legend: &[String; 4],
) -> Drawn<DB> {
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
        let c = GROUP_COLOURS[t.group.min(3)];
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

/// Rows and columns of the fitness figure's panels: one row of up to three, then rows of
/// three (a study with coevolution has five panels).
fn grid(panels: usize) -> (usize, usize) {
    let columns = panels.clamp(1, 3);
    (panels.max(1).div_ceil(columns), columns)
}

/// Writes `fitness.{svg,pdf,png}` into `dir` (a page wide; 3 in high per row of panels
/// after the first, 2.5 in more).
pub fn fitness(dir: &Path, panels: &[FitnessPanel]) -> Result<(), FigureError> {
    let rows = grid(panels.len()).0;
    let height = inches(3.0 + 2.5 * (rows - 1) as f64);
    write_figure(dir, "fitness", (Width::Page.units(), height), |r| {
        draw_fitness(r, panels).map_err(|e| e.to_string())
    })
}

/// Writes `posteval.{svg,pdf,png}` into `dir` (a page wide).
pub fn posteval(
    dir: &Path,
    teams: &[TeamScores],
    title: &str,
    y_top: f64,
    legend: &[String; 4],
) -> Result<(), FigureError> {
    write_figure(dir, "posteval", (Width::Page.units(), inches(3.2)), |r| {
        draw_posteval(r, teams, title, y_top, legend).map_err(|e| e.to_string())
    })
}
