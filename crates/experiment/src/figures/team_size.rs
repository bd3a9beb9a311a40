//! The `team_size` figure: score per robot against team size.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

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
pub(super) fn power_of_two_label(x: f64) -> String {
    if (x - x.round()).abs() < 1e-6 && x >= 0.0 {
        format!("{}", 1u64 << (x.round() as u32).min(62))
    } else {
        String::new()
    }
}

/// Style of a team-size line: the group's colour and marker, solid or dashed.
pub(super) fn team_size_style(l: &TeamSizeLine) -> SeriesStyle {
    let g = l.group.min(GROUP_COLOURS.len() - 1);
    SeriesStyle {
        colour: GROUP_COLOURS[g],
        marker: Some(MARKERS[g % MARKERS.len()]),
        dash: l.dashed.then_some((10, 5)),
        width: LINE,
    }
}

pub(super) fn draw_team_size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lines: &[TeamSizeLine],
    title: &str,
) -> Drawn<DB> {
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
