//! Video export of a recording: GIF (always) and MP4 (through `ffmpeg`, when it is on the
//! PATH). Each video frame is drawn as SVG (arena, areas, lights, trails, objects, robots
//! with their numbers, time and counts) and rendered with the figures' rasteriser, so the
//! frames of a recording are the same pixels on every machine; the GIF uses a fixed
//! 255-colour palette (the drawing colours first; each frame after the first keeps the
//! previous one and only redraws the pixels that changed), so it is byte-identical too.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};

use rayon::prelude::*;

use super::Recording;
use crate::files::{self, FileError};

/// How a recording becomes a video.
#[derive(Clone, Copy, Debug)]
pub struct VideoOptions {
    /// Playback speed, × real time.
    pub speed: f64,
    /// Video frames per second.
    pub fps: u32,
    /// Width of the video, px (the height follows the arena's aspect ratio).
    pub width: u32,
}

impl Default for VideoOptions {
    fn default() -> Self {
        VideoOptions {
            speed: 10.0,
            fps: 20,
            width: 960,
        }
    }
}

/// Errors of a video export.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// Bad options.
    #[error("{0}")]
    Options(String),
    /// Rendering a frame failed.
    #[error("cannot render video frame {frame}: {message}")]
    Render {
        /// Frame index (recording frame).
        frame: usize,
        /// Message.
        message: String,
    },
    /// GIF encoding failed.
    #[error("cannot encode the GIF: {0}")]
    Gif(String),
    /// ffmpeg is missing or failed.
    #[error("{0}")]
    Ffmpeg(String),
    /// File problem.
    #[error(transparent)]
    File(#[from] FileError),
}

/// The video speeds allowed (× real time): below 0.1 a video shows every control step
/// for longer than it lasted, which only makes huge files.
pub const SPEEDS: (f64, f64) = (0.1, 10_000.0);

impl VideoOptions {
    /// Refuses a speed, frame rate or width that cannot make a video.
    pub fn check(&self) -> Result<(), VideoError> {
        if !(SPEEDS.0..=SPEEDS.1).contains(&self.speed) {
            return Err(VideoError::Options(format!(
                "the video speed must be {} to {} × real time, not {}",
                SPEEDS.0, SPEEDS.1, self.speed
            )));
        }
        if !(1..=100).contains(&self.fps) {
            return Err(VideoError::Options(format!(
                "the video frame rate must be 1 to 100 frames per second, not {}",
                self.fps
            )));
        }
        if !(160..=3840).contains(&self.width) {
            return Err(VideoError::Options(format!(
                "the video width must be 160 to 3840 px, not {}",
                self.width
            )));
        }
        Ok(())
    }
}

/// Recording frames shown in the video: every `step`-th control step, where one video
/// frame covers `speed / fps` seconds, plus the last frame (the final score).
pub fn frame_indices(rec: &Recording, opts: &VideoOptions) -> Vec<usize> {
    let n = rec.frames.len();
    if n == 0 {
        return Vec::new();
    }
    let step = ((opts.speed / opts.fps as f64) / rec.dt).round().max(1.0) as usize;
    let mut v: Vec<usize> = (0..n).step_by(step).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

const AREA_COLOURS: [&str; 4] = ["#dce8fb", "#fbf0d0", "#efe2d6", "#dcf2dc"];
const AREA_NAMES: [&str; 4] = ["nest", "cache", "slope", "source"];
/// Title and counts (two lines) above the arena, legend strip under it, px.
const HEADER: f64 = 40.0;
const FOOTER: f64 = 24.0;
const MARGIN: f64 = 12.0;
const LIGHT_R: f64 = 0.06;

fn role_colour(role: sim::Role) -> &'static str {
    match role {
        sim::Role::Generalist => "#0072B2",
        sim::Role::Dropper => "#D55E00",
        sim::Role::Collector => "#009E73",
    }
}

/// Metres the drawing needs beyond the walls on the left and right: lights stand behind
/// the nest wall, and none may be cut by the frame's edge.
fn extra_x(a: &super::ArenaInfo) -> (f64, f64) {
    a.lights.iter().fold((0.0f64, 0.0f64), |(l, r), p| {
        (l.max(LIGHT_R - p[0]), r.max(p[0] + LIGHT_R - a.length))
    })
}

/// Metres beyond the walls below and above (lights outside the width).
fn extra_y(a: &super::ArenaInfo) -> (f64, f64) {
    a.lights.iter().fold((0.0f64, 0.0f64), |(b, t), p| {
        (b.max(LIGHT_R - p[1]), t.max(p[1] + LIGHT_R - a.width))
    })
}

/// Pixels per metre of the video for `opts`.
fn video_scale(a: &super::ArenaInfo, opts: &VideoOptions) -> f64 {
    let (l, r) = extra_x(a);
    (opts.width as f64 - 2.0 * MARGIN) / (a.length + l + r)
}

/// Pixel size of the video for `opts` (even, as video encoders want).
pub fn video_size(rec: &Recording, opts: &VideoOptions) -> (u32, u32) {
    let a = &rec.arena;
    let scale = video_scale(a, opts);
    let (b, t) = extra_y(a);
    let h = ((a.width + b + t) * scale + 2.0 * MARGIN + HEADER + FOOTER).ceil() as u32;
    (opts.width & !1, (h + 1) & !1)
}

/// XML text: `&`, `<`, `>` escaped.
fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A length for a scale bar of about `target` m: 1, 2 or 5 times a power of ten.
fn nice_length(target: f64) -> f64 {
    let p = 10f64.powf(target.max(1e-9).log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * p)
        .find(|&l| l <= target)
        .unwrap_or(p)
}

/// The SVG of recording frame `k`: a title (team or genome, trial, seed, final score) and
/// the counts above the arena; under it the role legend, a scale bar and where the slope
/// runs down.
pub fn frame_svg(rec: &Recording, k: usize, opts: &VideoOptions) -> String {
    let a = &rec.arena;
    let (w, h) = video_size(rec, opts);
    let scale = video_scale(a, opts);
    let (ex_l, _) = extra_x(a);
    let (_, ex_t) = extra_y(a);
    let px = |x: f64| MARGIN + (x + ex_l) * scale;
    let py = |y: f64| HEADER + MARGIN + (a.width + ex_t - y) * scale;
    let f = &rec.frames[k];
    let mut s = String::with_capacity(8192);
    let _ = write!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif"><rect width="{w}" height="{h}" fill="#ffffff"/>"##
    );
    let xs = [0.0, a.borders[0], a.borders[1], a.borders[2], a.length];
    for i in 0..4 {
        let _ = write!(
            s,
            r##"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}"/>"##,
            px(xs[i]),
            py(a.width),
            (xs[i + 1] - xs[i]) * scale,
            a.width * scale,
            AREA_COLOURS[i],
        );
    }
    let _ = write!(
        s,
        r##"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="#333" stroke-width="3"/>"##,
        px(0.0),
        py(a.width),
        a.length * scale,
        a.width * scale
    );
    for l in &a.lights {
        let _ = write!(
            s,
            r##"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="#ffd400" stroke="#b08d00"/>"##,
            px(l[0]),
            py(l[1]),
            LIGHT_R * scale
        );
    }
    // Trails: the last 20 s of each robot.
    let from = k.saturating_sub((20.0 / rec.dt).round() as usize);
    for (i, role) in rec.roles.iter().enumerate() {
        let pts: String = rec.frames[from..=k]
            .iter()
            .map(|g| format!("{:.1},{:.1} ", px(g.robots[i].0), py(g.robots[i].1)))
            .collect();
        let _ = write!(
            s,
            r#"<polyline points="{pts}" fill="none" stroke="{}" stroke-opacity="0.45" stroke-width="1.5"/>"#,
            role_colour(*role)
        );
    }
    let carried: Vec<i64> = f.robots.iter().map(|r| r.3).collect();
    for (j, &(x, y)) in f.objects.iter().enumerate() {
        let fill = if carried.contains(&(j as i64)) {
            "#8b4513"
        } else {
            "#c48a4a"
        };
        let _ = write!(
            s,
            r##"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="{fill}" stroke="#5a3210" stroke-width="1.5"/>"##,
            px(x),
            py(y),
            a.object_radius * scale
        );
    }
    let font = (a.robot_radius * scale * 0.9).round().max(11.0);
    for (i, &(x, y, th, _)) in f.robots.iter().enumerate() {
        let r = a.robot_radius * scale;
        let _ = write!(
            s,
            r##"<circle cx="{:.2}" cy="{:.2}" r="{r:.2}" fill="{}" stroke="#222" stroke-width="1.5"/><line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#fff" stroke-width="3"/><text x="{:.2}" y="{:.2}" font-size="{font}" font-weight="bold" text-anchor="middle" fill="#fff" stroke="#111" stroke-width="0.8">{i}</text>"##,
            px(x),
            py(y),
            role_colour(rec.roles[i]),
            px(x) + 0.35 * r * th.cos(),
            py(y) - 0.35 * r * th.sin(),
            px(x) + r * th.cos(),
            py(y) - r * th.sin(),
            px(x),
            py(y) + 0.35 * font
        );
    }
    // Area names over everything (a white halo keeps them readable over objects).
    for i in 0..4 {
        let _ = write!(
            s,
            r##"<text x="{:.2}" y="{:.2}" font-size="13" fill="#444" stroke="#fff" stroke-width="3" paint-order="stroke">{}</text>"##,
            px(xs[i]) + 5.0,
            py(a.width) + 16.0,
            AREA_NAMES[i]
        );
    }
    // The slope runs down towards the cache (−x): an arrow along the slope's bottom edge.
    let (s0, s1) = (px(a.borders[1]), px(a.borders[2]));
    let ya = py(0.0) - 10.0;
    let _ = write!(
        s,
        r##"<line x1="{:.2}" y1="{ya:.2}" x2="{:.2}" y2="{ya:.2}" stroke="#8a6d55" stroke-width="2"/><path d="M {:.2} {ya:.2} l 9 -5 l 0 10 z" fill="#8a6d55"/><text x="{:.2}" y="{:.2}" font-size="12" text-anchor="middle" fill="#6b5443" stroke="#fff" stroke-width="3" paint-order="stroke">downhill</text>"##,
        s1 - 8.0,
        s0 + 12.0,
        s0 + 4.0,
        (s0 + s1) / 2.0,
        ya - 5.0
    );
    let counts: String = AREA_NAMES
        .iter()
        .zip(f.counts)
        .map(|(n, c)| format!("{n} {c} · "))
        .collect();
    let _ = write!(
        s,
        r##"<text x="{MARGIN}" y="16" font-size="13" font-weight="bold" fill="#222">{} · final score {}</text><text x="{MARGIN}" y="34" font-size="13" fill="#222">t = {:.1} s · {counts}score {}</text>"##,
        xml(&rec.title),
        rec.score,
        f.t,
        f.counts[rec.score_area.index()],
    );
    // Legend strip: one swatch per role present, then a scale bar.
    let y0 = h as f64 - FOOTER / 2.0;
    let mut x = MARGIN;
    let mut roles: Vec<sim::Role> = Vec::new();
    for r in &rec.roles {
        if !roles.contains(r) {
            roles.push(*r);
        }
    }
    for r in roles {
        let _ = write!(
            s,
            r##"<circle cx="{:.2}" cy="{y0:.2}" r="6" fill="{}" stroke="#222"/><text x="{:.2}" y="{:.2}" font-size="12" fill="#222">{r}</text>"##,
            x + 6.0,
            role_colour(r),
            x + 16.0,
            y0 + 4.0
        );
        x += 26.0 + 7.0 * r.to_string().len() as f64;
    }
    let bar = nice_length(0.15 * a.length);
    let bx = w as f64 - MARGIN - bar * scale;
    let _ = write!(
        s,
        r##"<line x1="{bx:.2}" y1="{y0:.2}" x2="{:.2}" y2="{y0:.2}" stroke="#222" stroke-width="3"/><text x="{:.2}" y="{:.2}" font-size="12" text-anchor="end" fill="#222">{} m</text></svg>"##,
        bx + bar * scale,
        bx - 6.0,
        y0 + 4.0,
        bar
    );
    s
}

/// Renders the video frames as RGB rows (`width × height × 3` bytes each), calling `sink`
/// for each in order.
fn render(
    rec: &Recording,
    opts: &VideoOptions,
    mut sink: impl FnMut(&[u8]) -> Result<(), VideoError>,
) -> Result<usize, VideoError> {
    opts.check()?;
    let idx = frame_indices(rec, opts);
    // Frames are rendered in parallel, a batch at a time, and handed on in order.
    for batch in idx.chunks(32) {
        let frames: Vec<Result<Vec<u8>, VideoError>> = batch
            .par_iter()
            .map(|&k| {
                let pixmap = crate::figures::rasterize(&frame_svg(rec, k, opts), 1.0)
                    .map_err(|message| VideoError::Render { frame: k, message })?;
                // The background is opaque, so premultiplied RGBA is plain RGBA here.
                Ok(pixmap
                    .data()
                    .chunks_exact(4)
                    .flat_map(|p| [p[0], p[1], p[2]])
                    .collect())
            })
            .collect();
        for rgb in frames {
            sink(&rgb?)?;
        }
    }
    Ok(idx.len())
}

/// Colours the frames are drawn with, exactly (areas, walls, lights, objects, robots,
/// text): they go first into the GIF palette so they are shown unchanged.
const DRAWING_COLOURS: [u32; 16] = [
    0xffffff, 0xdce8fb, 0xfbf0d0, 0xefe2d6, 0xdcf2dc, 0x333333, 0x555555, 0x222222, 0x111111,
    0xffd400, 0xb08d00, 0xc48a4a, 0x8b4513, 0x5a3210, 0x0072b2, 0xd55e00,
];

/// The fixed GIF palette: the drawing colours, the collector green, then a 6 × 6 × 6
/// colour cube and greys for the anti-aliased edges (255 colours), and the transparent
/// index.
fn palette() -> Vec<[u8; 3]> {
    let mut p: Vec<[u8; 3]> = DRAWING_COLOURS
        .iter()
        .chain(&[0x009e73])
        .map(|&c| [(c >> 16) as u8, (c >> 8) as u8, c as u8])
        .collect();
    for r in 0..6u32 {
        for g in 0..6u32 {
            for b in 0..6u32 {
                p.push([(r * 51) as u8, (g * 51) as u8, (b * 51) as u8]);
            }
        }
    }
    let mut k = 1u32;
    while p.len() < usize::from(TRANSPARENT) {
        let v = (k * 255 / 24) as u8;
        p.push([v, v, v]);
        k += 1;
    }
    // The last entry is the "unchanged since the previous frame" index.
    p.push([0, 0, 0]);
    p
}

/// Palette index of pixels that did not change since the previous frame (drawn
/// transparent over it, which keeps GIFs small).
const TRANSPARENT: u8 = 255;

/// Maps colours to their nearest palette entry (squared RGB distance, ties to the lower
/// index), remembering each colour seen.
struct Quantizer {
    palette: Vec<[u8; 3]>,
    seen: std::collections::HashMap<[u8; 3], u8>,
}

impl Quantizer {
    fn new() -> Self {
        Quantizer {
            palette: palette(),
            seen: std::collections::HashMap::new(),
        }
    }

    fn index(&mut self, c: [u8; 3]) -> u8 {
        let palette = &self.palette;
        *self.seen.entry(c).or_insert_with(|| {
            let d = |p: &[u8; 3]| {
                (0..3)
                    .map(|i| (p[i] as i32 - c[i] as i32).pow(2))
                    .sum::<i32>()
            };
            let mut best = 0;
            for (i, p) in palette[..usize::from(TRANSPARENT)].iter().enumerate() {
                if d(p) < d(&palette[best]) {
                    best = i;
                }
            }
            best as u8
        })
    }
}

/// Writes the recording as an animated GIF (looping) to `path`, atomically; returns the
/// number of frames.
pub fn write_gif(rec: &Recording, path: &Path, opts: &VideoOptions) -> Result<usize, VideoError> {
    let (w, h) = video_size(rec, opts);
    let (gw, gh) = (
        u16::try_from(w).map_err(|_| VideoError::Options("GIF too wide".into()))?,
        u16::try_from(h).map_err(|_| VideoError::Options("GIF too high".into()))?,
    );
    let mut bytes = Vec::new();
    let gif_err = |e: gif::EncodingError| VideoError::Gif(e.to_string());
    let n = {
        let mut q = Quantizer::new();
        let flat: Vec<u8> = q.palette.iter().flatten().copied().collect();
        let mut enc = gif::Encoder::new(&mut bytes, gw, gh, &flat).map_err(gif_err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        let delay = (100 / opts.fps).max(1) as u16;
        // Each frame after the first is drawn over the previous one: unchanged pixels are
        // transparent, which compresses to almost nothing.
        let mut previous: Vec<u8> = Vec::new();
        render(rec, opts, |rgb| {
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .enumerate()
                .map(|(i, p)| {
                    if previous.get(3 * i..3 * i + 3) == Some(p) {
                        TRANSPARENT
                    } else {
                        q.index([p[0], p[1], p[2]])
                    }
                })
                .collect();
            let first = previous.is_empty();
            let mut frame =
                gif::Frame::from_indexed_pixels(gw, gh, indices, (!first).then_some(TRANSPARENT));
            frame.delay = delay;
            frame.dispose = gif::DisposalMethod::Keep;
            previous.clear();
            previous.extend_from_slice(rgb);
            enc.write_frame(&frame).map_err(gif_err)
        })?
    };
    files::write_atomic(path, &bytes)?;
    Ok(n)
}

/// Writes the recording as an H.264 (or ffmpeg's default MP4 codec) video through
/// `ffmpeg`; a clear error when ffmpeg is not on the PATH. Returns the number of frames.
pub fn write_mp4(rec: &Recording, path: &Path, opts: &VideoOptions) -> Result<usize, VideoError> {
    opts.check()?;
    let (w, h) = video_size(rec, opts);
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "video.mp4".into());
    let tmp = dir.join(format!(".{name}.tmp.mp4"));
    let mut child = Command::new("ffmpeg")
        .args(["-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"])
        .args(["-s", &format!("{w}x{h}"), "-r", &opts.fps.to_string(), "-i", "-"])
        .args(["-an", "-pix_fmt", "yuv420p", "-movflags", "+faststart"])
        .args(["-fflags", "+bitexact", "-flags:v", "+bitexact", "-f", "mp4"])
        .arg(&tmp)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| {
            VideoError::Ffmpeg(format!(
                "--mp4 needs ffmpeg on the PATH ({e}); install it (Debian: apt-get install ffmpeg) or use --gif, which needs nothing"
            ))
        })?;
    let mut stdin = child.stdin.take().expect("piped");
    let result = render(rec, opts, |rgb| {
        stdin
            .write_all(rgb)
            .map_err(|e| VideoError::Ffmpeg(format!("ffmpeg stopped reading frames: {e}")))
    });
    drop(stdin);
    let out = child
        .wait_with_output()
        .map_err(|e| VideoError::Ffmpeg(format!("ffmpeg failed: {e}")))?;
    if !out.status.success() {
        let _ = std::fs::remove_file(&tmp);
        return Err(VideoError::Ffmpeg(format!(
            "ffmpeg failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let n = match result {
        Ok(n) => n,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    std::fs::rename(&tmp, path).map_err(|e| FileError::new("cannot rename into place", path, e))?;
    Ok(n)
}
