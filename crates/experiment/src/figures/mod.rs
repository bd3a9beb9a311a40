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

mod axes;
mod fitness;
mod heatmap;
mod legend;
mod lines;
mod render;
mod style;
mod sweep;
mod team_size;
#[cfg(test)]
mod tests;
mod transfer;

pub use axes::*;
pub use fitness::*;
pub use heatmap::*;
pub use legend::*;
pub use lines::*;
pub use render::*;
pub use style::*;
pub use sweep::*;
pub use team_size::*;
pub use transfer::*;
