//! The replay page: a self-contained HTML player (`player.js` inlined at build time) with
//! its data inlined as JSON, written frame by frame around a template.
//!
//! The page loads nothing from the network; its bytes never depend on whether it was
//! written whole or streamed.

use std::io::Write;

use serde::Serialize;
use sim::N_INPUTS;

use super::recording::{Frame, Recording};

/// The player script.
pub const PLAYER_JS: &str = include_str!("player.js");

/// Rounds to 1e-4 (positions to 0.1 mm, readings and outputs to 1e-4) in the page.
pub(super) fn r4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// One frame as the page holds it (keys in this order: the JSON is written sorted).
#[derive(Serialize)]
pub(super) struct PageFrame {
    h: Vec<[f64; 7]>,
    m: Vec<[f64; 2]>,
    n: [usize; 4],
    o: Vec<[f64; 2]>,
    r: Vec<(f64, f64, f64, i64)>,
    s: Vec<[f64; N_INPUTS]>,
    t: f64,
}

impl PageFrame {
    fn of(f: &Frame) -> Self {
        PageFrame {
            h: f.ir_hits
                .iter()
                .map(|h| h.map(|d| d.map_or(-1.0, r4)))
                .collect(),
            m: f.motors.iter().map(|m| m.map(r4)).collect(),
            n: f.counts,
            o: f.objects.iter().map(|&(x, y)| [r4(x), r4(y)]).collect(),
            r: f.robots
                .iter()
                .map(|&(x, y, th, c)| (r4(x), r4(y), r4(th), c))
                .collect(),
            s: f.sensors.iter().map(|s| s.map(r4)).collect(),
            t: r4(f.t),
        }
    }
}

/// JSON text that may sit inside an inline script element (`</` cannot appear there).
pub(super) fn script_safe<T: Serialize + ?Sized>(v: &T) -> serde_json::Result<String> {
    Ok(serde_json::to_string(v)?.replace("</", "<\\/"))
}

/// The page, written frame by frame ([`PageWriter::start`], [`PageWriter::frame`] for
/// each frame, [`PageWriter::finish`]): the template around the data, the JSON of the
/// recording with its keys sorted, positions rounded to 0.1 mm, readings and outputs to
/// 1e-4 to keep the page small.
pub(super) struct PageWriter<W: Write> {
    w: W,
    tail: String,
    frames: usize,
}

impl<W: Write> PageWriter<W> {
    /// Writes the page up to its first frame (`rec`'s frames are not used).
    pub(super) fn start(rec: &Recording, opts: PageOptions, mut w: W) -> std::io::Result<Self> {
        let template = page_template(rec, opts);
        let (head, tail) = template
            .split_once(DATA_MARK)
            .expect("the template has the data mark");
        w.write_all(head.as_bytes())?;
        w.write_all(b"{\"arena\":")?;
        serde_json::to_writer(&mut w, &serde_json::to_value(&rec.arena)?)?;
        w.write_all(b",\"dt\":")?;
        serde_json::to_writer(&mut w, &rec.dt)?;
        w.write_all(b",\"frames\":[")?;
        Ok(PageWriter {
            w,
            tail: tail.to_string(),
            frames: 0,
        })
    }

    pub(super) fn frame(&mut self, f: &Frame) -> std::io::Result<()> {
        if self.frames > 0 {
            self.w.write_all(b",")?;
        }
        self.frames += 1;
        serde_json::to_writer(&mut self.w, &PageFrame::of(f))?;
        Ok(())
    }

    /// Writes the rest of the page (`rec`'s roles, score and title) and returns the writer.
    pub(super) fn finish(mut self, rec: &Recording) -> std::io::Result<W> {
        let w = &mut self.w;
        w.write_all(b"],\"roles\":")?;
        w.write_all(script_safe(&rec.roles)?.as_bytes())?;
        w.write_all(b",\"score\":")?;
        serde_json::to_writer(&mut *w, &rec.score)?;
        w.write_all(b",\"score_area\":")?;
        serde_json::to_writer(&mut *w, &rec.score_area.index())?;
        w.write_all(b",\"title\":")?;
        w.write_all(script_safe(&rec.title)?.as_bytes())?;
        w.write_all(b"}")?;
        w.write_all(self.tail.as_bytes())?;
        Ok(self.w)
    }
}

/// Options of the replay page.
#[derive(Clone, Copy, Debug, Default)]
pub struct PageOptions {
    /// Start playing when the page opens (also with `#play` in the address).
    pub autoplay: bool,
}

/// The self-contained HTML page of a recording.
pub fn html(rec: &Recording) -> String {
    html_with(rec, PageOptions::default())
}

/// The self-contained HTML page of a recording, with options.
pub fn html_with(rec: &Recording, opts: PageOptions) -> String {
    let mut page = Vec::new();
    write_html(rec, opts, &mut page).expect("writing to memory");
    String::from_utf8(page).expect("the page is UTF-8")
}

/// Stands for the data in the page template.
pub(super) const DATA_MARK: &str = "\u{0}atta-data\u{0}";

/// Writes the self-contained HTML page of a recording to `w`, its data one frame at a
/// time.
pub fn write_html<W: Write>(rec: &Recording, opts: PageOptions, w: W) -> std::io::Result<()> {
    let mut page = PageWriter::start(rec, opts, w)?;
    for f in &rec.frames {
        page.frame(f)?;
    }
    page.finish(rec)?;
    Ok(())
}

/// The page around its data ([`DATA_MARK`] where the data goes).
pub(super) fn page_template(rec: &Recording, opts: PageOptions) -> String {
    let esc = rec
        .title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>atta replay: {esc}</title>
<style>
html, body {{ margin: 0; height: 100%; }}
body {{ font-family: sans-serif; background: #fafafa; color: #222; font-size: 14px; }}
#page {{ display: flex; flex-direction: column; height: 100%; box-sizing: border-box; padding: 6px 10px; }}
h1 {{ font-size: 15px; margin: 0 0 4px 0; font-weight: 600; }}
#main {{ display: flex; flex: 1 1 auto; min-height: 0; gap: 10px; }}
#view {{ flex: 1 1 auto; min-width: 0; min-height: 0; display: flex; flex-direction: column; }}
#stage {{ flex: 1 1 auto; min-height: 120px; position: relative; }}
#arena {{ position: absolute; left: 0; top: 0; border: 1px solid #888; background: #fff; cursor: crosshair; }}
#controls {{ margin: 6px 0 2px 0; display: flex; gap: 10px; align-items: center; flex-wrap: wrap; }}
#slider {{ flex: 1 1 200px; min-width: 120px; }}
#counts {{ min-height: 2.8em; }}
#counts span {{ margin-right: 12px; }}
#counts span.swatch {{ display: inline-block; width: 0.8em; height: 0.8em; border-radius: 50%; margin: 0 0.3em 0 0.6em; vertical-align: -0.1em; }}
#panel {{ flex: 0 0 250px; overflow-y: auto; font-size: 12px; }}
#panel table {{ border-collapse: collapse; width: 100%; }}
#panel td {{ padding: 1px 4px; border-bottom: 1px solid #eee; }}
#panel td.v {{ text-align: right; font-family: monospace; }}
#panel small {{ color: #555; margin-left: 6px; }}
#panel .bar {{ display: inline-block; width: 40px; height: 7px; margin-left: 6px; background: #e4e4e4; vertical-align: middle; }}
#panel .bar span {{ display: block; height: 100%; background: #56B4E9; }}
#panel th {{ text-align: left; padding: 4px 4px 2px 4px; }}
.mono {{ font-family: monospace; }}
.keys {{ color: #666; font-size: 12px; }}
@media (max-width: 899px) {{
  #page {{ height: auto; }}
  #main {{ flex-direction: column; }}
  #view {{ flex: none; }}
  #panel {{ flex: none; }}
}}
</style>
</head>
<body>
<div id="page">
<h1>{esc}</h1>
<div id="main">
<div id="view">
<div id="stage"><canvas id="arena" width="900" height="480"></canvas></div>
<div id="controls">
<button id="play" title="space">play</button>
<input id="slider" type="range" min="0" max="0" value="0" aria-label="time">
<span>t = <span id="time" class="mono">0.0</span> s</span>
<label>speed <select id="speed"><option>0.5</option><option selected>1</option><option>2</option><option>5</option><option>10</option><option>30</option><option>60</option></select>×</label>
<label><input id="rays" type="checkbox" checked> sensor rays</label>
<label><input id="rays-all" type="checkbox"> of all robots</label>
<label><input id="trails" type="checkbox" checked> trails</label>
<span class="keys">space play/pause · ←/→ one step · +/− speed · click a robot</span>
</div>
<div id="counts"></div>
</div>
<div id="panel"></div>
</div>
</div>
<script type="application/json" id="atta-data">{data}</script>
<script>
const ATTA_AUTOPLAY = {autoplay};
{js}
</script>
</body>
</html>
"#,
        data = DATA_MARK,
        autoplay = opts.autoplay,
        js = PLAYER_JS
    )
}
