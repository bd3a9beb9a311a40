//! SVG, PDF and PNG output of a figure: the embedded font, the SVG parsing options, the
//! PDF conversion (with its resource entries sorted, so the bytes are reproducible) and
//! the PNG rendering; [`write_figure`] writes all three.

use std::path::Path;
use std::sync::{Arc, Once, OnceLock};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use resvg::{tiny_skia, usvg};

use crate::files::{self, FileError};

use super::*;

pub(super) static FONT: Once = Once::new();

pub(super) fn register_font() {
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

/// SVG parsing options with the embedded DejaVu Sans as every sans-serif font.
pub(super) fn svg_options() -> &'static usvg::Options<'static> {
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

pub(super) fn render(tree: &usvg::Tree, zoom: f32) -> Result<tiny_skia::Pixmap, String> {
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
pub(super) fn to_pdf(tree: &usvg::Tree) -> Result<Vec<u8>, String> {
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
pub(super) fn sort_resource_entries(pdf: &mut [u8]) {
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
pub(super) fn svg_pdf_png(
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
