//! `atta replay`: re-simulate an evaluation or a post-evaluation trial as an HTML player,
//! a GIF or an MP4.
//!
//! With `--genome`, the evaluation to replay comes from the genome file's header
//! (behaviour, seed, run, generation, individual) and, for a genome inside a run folder's
//! `best/`, the configuration from that run's `config.toml`; flags override both, with a
//! warning when they contradict the header.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use experiment::replay::{self, video::VideoOptions, GenomeHeader, PageOptions};
use sim::Role;

use super::{check_output_file, load_genome, Behaviour, EvalConfigArgs};

/// Re-simulate an evaluation or a post-evaluation trial and write a self-contained HTML
/// player (plus the trajectory as CSV files next to it), and/or a GIF or MP4 video.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["genome", "study"])))]
#[command(group(clap::ArgGroup::new("output").required(true).multiple(true).args(["out", "gif", "mp4"])))]
#[command(group(clap::ArgGroup::new("video").multiple(true).args(["gif", "mp4"])))]
pub struct Args {
    /// Genome file: replay one single-robot evaluation in its behaviour's setup. The
    /// evaluation (behaviour, seed, run, generation, individual) is read from the file's
    /// header, as atta writes it in best/gen-XXXX.genome; the flags below override it.
    #[arg(long)]
    genome: Option<PathBuf>,
    /// Behaviour whose setup to use (with --genome; default: the genome header's).
    #[arg(long, value_enum)]
    behaviour: Option<Behaviour>,
    /// Run number of the evaluation to replay (with --genome; default: the header's, else 1).
    #[arg(long, requires = "genome")]
    run: Option<u64>,
    /// Generation of the evaluation to replay (with --genome; default: the header's, else 0).
    #[arg(long, requires = "genome")]
    generation: Option<u64>,
    /// Individual index of the evaluation to replay (with --genome; default: the header's,
    /// else 0).
    #[arg(long, requires = "genome")]
    individual: Option<u64>,
    #[command(flatten)]
    cfg: EvalConfigArgs,
    /// Study folder: replay a post-evaluation trial exactly as it was scored (the study's
    /// own configuration and seed).
    #[arg(long, requires_all = ["team", "trial"], conflicts_with_all = ["genome", "config", "seed", "behaviour", "run", "generation", "individual"])]
    study: Option<PathBuf>,
    /// Team in team notation, built from the study's final genomes: a team it
    /// post-evaluated (G1, D1+C2, …; P2, a coevolved pair) or any other (G1x4, D2x3+C1x5;
    /// see `atta team`).
    #[arg(long, requires = "study")]
    team: Option<String>,
    /// Objects in the source at the start (with --study; default: the study's
    /// posteval.objects), to replay a trial of `atta team --objects M`.
    #[arg(long, requires = "study")]
    objects: Option<usize>,
    /// With --study: evaluate in a changed world, as `atta team --set KEY=VALUE`.
    #[arg(long, requires = "study", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Trial index (0-based).
    #[arg(long, requires = "study")]
    trial: Option<usize>,
    /// Output page (must end in .html); the trajectory goes next to it: PAGE.csv (robots)
    /// and PAGE.objects.csv (objects).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Start playing when the page opens (also: add #play to the page's address).
    #[arg(long, requires = "out")]
    autoplay: bool,
    /// Also write an occupancy heatmap of the robots (H.png and H.svg).
    #[arg(long)]
    heatmap: Option<PathBuf>,
    /// Write the replay as an animated GIF (must end in .gif).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Write the replay as an MP4 video (must end in .mp4; needs ffmpeg on the PATH).
    #[arg(long)]
    mp4: Option<PathBuf>,
    /// Video playback speed, × real time (with --gif/--mp4; default 10).
    #[arg(long, requires = "video")]
    video_speed: Option<f64>,
    /// Video frames per second (with --gif/--mp4; default 20).
    #[arg(long, requires = "video")]
    fps: Option<u32>,
    /// Video width in pixels (with --gif/--mp4; default 960).
    #[arg(long, requires = "video")]
    video_width: Option<u32>,
    /// Overwrite existing output files.
    #[arg(long)]
    force: bool,
}

/// Refuses an output path whose extension is not `ext` (so `--out x.png` does not write
/// HTML into a PNG).
pub fn require_extension(flag: &str, path: &Path, ext: &[&str]) -> Result<()> {
    let got = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !got.as_deref().is_some_and(|g| ext.contains(&g)) {
        bail!(
            "{flag} {}: the file name must end in .{} (it is written as {})",
            path.display(),
            ext.join(" or ."),
            ext[0].to_uppercase()
        );
    }
    Ok(())
}

/// Prints a warning (stderr) when a flag overrides a different value from the header.
fn overridden<T: PartialEq + std::fmt::Display>(
    flag: &str,
    given: Option<T>,
    header: Option<T>,
    fallback: T,
) -> T {
    match (given, header) {
        (Some(g), Some(h)) => {
            if g != h {
                eprintln!(
                    "warning: {flag} {g} overrides the genome header's {h}; the replay is not the recorded evaluation"
                );
            }
            g
        }
        (Some(g), None) => g,
        (None, Some(h)) => h,
        (None, None) => fallback,
    }
}

/// The run folder's configuration for a genome in `<run>/best/`, if there is one.
pub fn run_config_of(genome: &Path) -> Option<PathBuf> {
    let best = genome.parent()?;
    if best.file_name()? != "best" {
        return None;
    }
    let cfg = best.parent()?.join("config.toml");
    cfg.is_file().then_some(cfg)
}

/// The page and trajectory written while the replay runs.
struct Stream<'a> {
    out: &'a Path,
    opts: PageOptions,
    writer: Option<replay::ReplayWriter>,
}

/// Runs `recording` (a replay of `frames` frames) with a progress bar; with `stream`, its
/// frames are written as they come (created here, once every input was checked) and not
/// kept.
fn record(
    frames: u64,
    mut stream: Option<&mut Stream>,
    recording: impl FnOnce(replay::FrameSink) -> Result<replay::Recording, replay::ReplayError>,
) -> Result<replay::Recording> {
    if let Some(s) = stream.as_mut() {
        s.writer = Some(replay::ReplayWriter::create(s.out, s.opts)?);
    }
    let mut writer = stream.and_then(|s| s.writer.as_mut());
    let keep = writer.is_none();
    let bar = crate::progress::steps_bar("replay", "frames", frames);
    let mut each = |r: &replay::Recording, f: &replay::Frame| {
        if let Some(w) = writer.as_mut() {
            w.frame(r, f);
        }
        bar.inc(1);
    };
    let rec = recording(replay::FrameSink {
        keep,
        each: &mut each,
    });
    bar.finish_and_clear();
    Ok(rec?)
}

pub fn run(a: Args) -> Result<()> {
    if let Some(out) = &a.out {
        require_extension("--out", out, &["html", "htm"])?;
    }
    if let Some(h) = &a.heatmap {
        require_extension("--heatmap", h, &["png", "svg"])?;
    }
    if let Some(g) = &a.gif {
        require_extension("--gif", g, &["gif"])?;
    }
    if let Some(m) = &a.mp4 {
        require_extension("--mp4", m, &["mp4"])?;
    }
    // Existing files (and folders) are refused before any work, unless --force.
    if let Some(out) = &a.out {
        check_output_file(out, "--out", a.force)?;
        for csv in replay::trajectory_paths(out) {
            check_output_file(&csv, "--out (its trajectory CSV)", a.force)?;
        }
    }
    if let Some(h) = &a.heatmap {
        check_output_file(&h.with_extension("png"), "--heatmap", a.force)?;
        check_output_file(&h.with_extension("svg"), "--heatmap", a.force)?;
    }
    for (flag, p) in [("--gif", &a.gif), ("--mp4", &a.mp4)] {
        if let Some(p) = p {
            check_output_file(p, flag, a.force)?;
        }
    }
    let d = VideoOptions::default();
    let video = VideoOptions {
        speed: a.video_speed.unwrap_or(d.speed),
        fps: a.fps.unwrap_or(d.fps),
        width: a.video_width.unwrap_or(d.width),
    };
    video.check()?;
    let opts = PageOptions {
        autoplay: a.autoplay,
    };
    // With only the page and trajectory to write, they are written while the replay runs
    // and no frame is kept (so a swarm's long trial needs memory for one frame); videos
    // and heatmaps need the whole recording.
    let keep = a.gif.is_some() || a.mp4.is_some() || a.heatmap.is_some();
    let mut stream = match &a.out {
        Some(out) if !keep => Some(out.as_path()),
        _ => None,
    }
    .map(|out| Stream {
        out,
        opts,
        writer: None,
    });
    let rec = match (a.genome, a.study) {
        (Some(path), None) => {
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read genome file {}", path.display()))?;
            let header = GenomeHeader::parse(&text);
            let mut cfg = a.cfg.clone();
            if cfg.config.is_none() {
                if let Some(c) = run_config_of(&path) {
                    eprintln!("using the run's configuration {}", c.display());
                    cfg.config = Some(c);
                }
            }
            let setup = cfg.setup()?;
            let g = load_genome(&path, &setup)?;
            let h = header.as_ref();
            let role: Role = match (a.behaviour.map(Role::from), h.map(|h| h.role)) {
                (Some(b), Some(hr)) => {
                    if b != hr {
                        eprintln!(
                            "warning: --behaviour {b} overrides the genome header's {hr}; the replay is not the recorded evaluation"
                        );
                    }
                    b
                }
                (Some(b), None) => b,
                (None, Some(hr)) => hr,
                (None, None) => bail!(
                    "--genome {}: the file has no atta header naming its behaviour; give --behaviour",
                    path.display()
                ),
            };
            let seed = overridden(
                "--seed",
                a.cfg.seed,
                h.map(|h| h.seed),
                setup.config.study.seed,
            );
            let key = evo::EvalKey {
                run: overridden("--run", a.run, h.map(|h| h.run), 1),
                generation: overridden("--generation", a.generation, h.map(|h| h.generation), 0),
                individual: overridden("--individual", a.individual, h.map(|h| h.individual), 0),
                trial: 0,
            };
            let frames = replay::evaluation_frames(&setup, role);
            let rec = record(frames, stream.as_mut(), |sink| {
                replay::record_evaluation_with(&setup, role, &g, seed, key, sink)
            })?;
            if let Some(h) = h {
                let same = h.role == role
                    && h.seed == seed
                    && (h.run, h.generation, h.individual)
                        == (key.run, key.generation, key.individual);
                if same && rec.score != h.fitness {
                    eprintln!(
                        "warning: the replay scored {} but the genome header records fitness {}; was the run made with another configuration? (give it with --config)",
                        rec.score, h.fitness
                    );
                }
            }
            rec
        }
        (None, Some(dir)) => {
            let study = experiment::study::load(&dir)?;
            let setup = super::team::evaluation_setup(&study, &a.set)?;
            let name = a.team.context("--study needs --team")?;
            let trial = a.trial.context("--study needs --trial")?;
            let name = super::team::team_name(&name)?;
            super::team::check_objects(a.objects)?;
            let t = replay::find_team(&experiment::study::genomes(&study, &dir)?, &name)?;
            let objects = a.objects.unwrap_or(setup.config.posteval.objects);
            super::team::check_fits(&setup, &t, objects)?;
            let frames = replay::team_trial_frames(&setup);
            record(frames, stream.as_mut(), |sink| {
                replay::record_team_trial_with(&setup, &t, trial, Some(objects), sink)
            })?
        }
        _ => bail!("give either --genome or --study (with --team and --trial)"),
    };
    let mut wrote = Vec::new();
    if let Some(out) = &a.out {
        let (frames, [robots, objects]) = match stream.and_then(|s| s.writer) {
            Some(w) => (w.frames(), w.finish(&rec)?),
            None => {
                let bar = crate::progress::steps_bar("writing", "frames", rec.frames.len() as u64);
                let paths = replay::write_ticking(&rec, out, opts, &mut || bar.inc(1))?;
                bar.finish_and_clear();
                (rec.frames.len(), paths)
            }
        };
        wrote.push(format!("{} ({frames} frames)", out.display()));
        let bytes = std::fs::metadata(out).map_or(0, |m| m.len());
        if let Some(w) = replay::page_size_warning(out, bytes) {
            eprintln!("warning: {w}");
        }
        wrote.push(format!(
            "{} (robots) and {} (objects)",
            robots.display(),
            objects.display()
        ));
    }
    if let Some(h) = &a.heatmap {
        replay::write_heatmap(std::slice::from_ref(&rec), h, "this trial")?;
        wrote.push(format!(
            "{} and {}",
            h.with_extension("png").display(),
            h.with_extension("svg").display()
        ));
    }
    if let Some(g) = &a.gif {
        let n = replay::video::write_gif(&rec, g, &video)?;
        wrote.push(format!("{} ({n} frames)", g.display()));
    }
    if let Some(m) = &a.mp4 {
        let n = replay::video::write_mp4(&rec, m, &video)?;
        wrote.push(format!("{} ({n} frames)", m.display()));
    }
    outln!(
        "{}: score {}; wrote {}",
        rec.title,
        rec.score,
        wrote.join(", ")
    );
    Ok(())
}
