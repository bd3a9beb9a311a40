//! Tests of the figures: sizes, fonts, legends, colours and the reproducibility of
//! every output format.

use std::path::Path;

use plotters::prelude::*;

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
fn coevolved_pairs_get_their_own_colour_and_legend_entry() {
    let d = tempfile::tempdir().unwrap();
    let teams: Vec<TeamScores> = [("G1", 0), ("D1+C1", 1), ("P1", 3)]
        .iter()
        .map(|&(name, group)| TeamScores {
            name: name.into(),
            scores: vec![1.0, 2.0, 6.0],
            group,
        })
        .collect();
    let legend = [
        "G".into(),
        "in-order".into(),
        "others".into(),
        "coevolved".into(),
    ];
    posteval(d.path(), &teams, "title", 7.0, &legend).unwrap();
    let svg = std::fs::read_to_string(d.path().join("posteval.svg")).unwrap();
    let t = texts(&svg);
    assert!(t.iter().any(|s| s == "coevolved"), "{t:?}");
    assert!(!t.iter().any(|s| s == "others"), "{t:?}");
    // Bluish green (Okabe–Ito), which no other group uses.
    assert!(svg.contains("#009E73"), "coevolved colour missing");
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
    let legend = [
        "G teams".into(),
        "in-order".into(),
        "others".into(),
        "coevolved".into(),
    ];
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
    // The legend says what the groups present are, as given (no coevolved team here).
    for l in &legend[..3] {
        assert!(t.iter().any(|s| s == l), "{l}: {t:?}");
    }
    assert!(!t.iter().any(|s| s == &legend[3]), "{t:?}");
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
        "coevolved".into(),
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
                .filter(|p| p.alpha() == 255 && [p.red(), p.green(), p.blue()] == [c.0, c.1, c.2])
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
