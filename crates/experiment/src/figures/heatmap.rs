//! The `heatmap` figure: occupancy of the arena per role on one colour scale.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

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
pub(super) const CELL: f64 = 0.1;
/// Most heatmap cells along the arena's longer side: a larger arena (a swarm's) gets
/// larger cells, so the figure's element count stays bounded.
pub(super) const HEATMAP_MAX_CELLS: f64 = 400.0;
/// Heatmap layout, units: axis label areas, title height (two lines), colour-bar column.
pub(super) const HM_X_LABELS: u32 = X_LABEL_AREA;
pub(super) const HM_Y_LABELS: u32 = Y_LABEL_AREA;
pub(super) const HM_TITLE: u32 = 22 * UNITS_PER_PT;
pub(super) const HM_BAR: u32 = 48 * UNITS_PER_PT;
/// Highest plot of one heatmap panel, units.
pub(super) const HM_MAX_PLOT_H: u32 = 216 * UNITS_PER_PT;

/// Heatmap cell size of an arena, m: 10 cm, or larger so that the longer side has at most
/// `HEATMAP_MAX_CELLS` cells.
pub(super) fn heatmap_cell(arena: &ArenaOutline) -> f64 {
    CELL.max(arena.length.max(arena.width) / HEATMAP_MAX_CELLS)
}

/// Heatmap plot scale of an arena, units per m (equal in x and y): as large as fits a
/// page wide (and one panel at most [`HM_MAX_PLOT_H`] high) with a whole number of units
/// per cell.
pub(super) fn heatmap_px_per_m(arena: &ArenaOutline) -> f64 {
    let cell = heatmap_cell(arena);
    let avail_w = (Width::Page.units() - 2 * MARGIN - HM_Y_LABELS - HM_BAR) as f64;
    let per_cell = (avail_w * cell / arena.length.max(1e-9))
        .min(HM_MAX_PLOT_H as f64 * cell / arena.width.max(1e-9))
        .floor()
        .max(1.0);
    per_cell / cell
}

/// Plot size of a heatmap panel, units: the arena at [`heatmap_px_per_m`] both ways.
pub(super) fn heatmap_plot_px(arena: &ArenaOutline) -> (u32, u32) {
    let k = heatmap_px_per_m(arena);
    (
        ((arena.length * k).round() as u32).max(1),
        ((arena.width * k).round() as u32).max(1),
    )
}

/// Heatmap colour of a cell at `v` ∈ [0, 1] of the colour scale (white → orange → dark
/// red: lightness falls monotonically, so the scale reads in grey and for every colour
/// vision).
pub(super) fn heat_colour(v: f64) -> RGBColor {
    let v = v.clamp(0.0, 1.0);
    RGBColor(
        (255.0 * (1.0 - 0.45 * v * v)) as u8,
        (255.0 * (1.0 - 0.85 * v)) as u8,
        (255.0 * (1.0 - v)) as u8,
    )
}

pub(super) fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    arena: &ArenaOutline,
    panels: &[Occupancy],
) -> Drawn<DB> {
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
