//! The `transfer` figure: every item's mean score at two fidelity levels.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

/// One panel of a [`transfer`] figure: a group's items, each `[score at the first level,
/// score at the second]`.
pub struct TransferGroup {
    /// Panel title.
    pub name: String,
    /// Per item (run), its mean score at each level.
    pub items: Vec<[f64; 2]>,
}

pub(super) fn draw_transfer<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[TransferGroup],
    levels: &[&str; 2],
) -> Drawn<DB> {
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
