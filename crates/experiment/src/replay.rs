//! Replays: re-simulating one evaluation or post-evaluation trial exactly as it was scored,
//! and writing it as a self-contained HTML player, a trajectory (`PAGE.csv`, robots;
//! `PAGE.objects.csv`, objects) and occupancy heatmaps.
//!
//! The page inlines its data (JSON) and its player (`replay/player.js`, included at build
//! time); it loads nothing from the network and works from `file://`. Videos (GIF, MP4)
//! are drawn from the same recording by [`video`]. Each frame goes to a [`FrameSink`] once
//! complete; a [`ReplayWriter`] writes the page and trajectory frame by frame, so a
//! replay written while it runs keeps no frame (a swarm's long trial needs memory for one
//! frame). The files never depend on whether they were streamed.
//!
//! A recording never changes what it records: the robots' motor outputs are recomputed
//! from the recorded readings with a copy of their networks, and the IR hits are the
//! noise-free geometry ([`sim::World::ir_hits`]), which draws no noise.

pub mod video;

use std::io::Write;
use std::path::{Path, PathBuf};

use evo::{Controller, EvalKey, Genome, Network};
use serde::Serialize;
use sim::{Area, Role, World, N_INPUTS};

use crate::behaviour::evolution_seeds;
use crate::config::Setup;
use crate::episode::Readings;
use crate::files::{self, FileError};
use crate::post_eval::{self, Team};

/// The player script.
pub const PLAYER_JS: &str = include_str!("replay/player.js");

/// Errors of a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A team name that is not team notation or names runs the study lacks.
    #[error(transparent)]
    Team(#[from] crate::team::TeamError),
    /// Trial index out of range.
    #[error("trial {trial} does not exist: the study has {trials} trials per team (0..={last})")]
    NoSuchTrial {
        /// Requested trial.
        trial: usize,
        /// Trials per team.
        trials: usize,
        /// Last valid index.
        last: usize,
    },
    /// Placement failed.
    #[error("start placement failed: {0}")]
    Placement(#[from] sim::PlacementError),
    /// File problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// Heatmap drawing problem.
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
    /// Video export problem.
    #[error(transparent)]
    Video(#[from] video::VideoError),
    /// Replays re-simulate the kinematic level only.
    #[error(
        "replays re-simulate the kinematic level; this configuration sets model.fidelity = \"dynamic\" (set it to \"kinematic\" to replay the kinematic level)"
    )]
    DynamicLevel,
}

/// Refuses a setup at the dynamic level (replays record kinematic worlds).
fn kinematic_only(setup: &Setup) -> Result<(), ReplayError> {
    match setup.level() {
        crate::level::Level::Kinematic => Ok(()),
        crate::level::Level::Dynamic(_) => Err(ReplayError::DynamicLevel),
    }
}

/// What atta writes in the header of a `best/gen-XXXX.genome` file: which evaluation
/// produced the genome and the fitness it got there.
#[derive(Clone, Debug, PartialEq)]
pub struct GenomeHeader {
    /// Behaviour the genome was evolved for.
    pub role: Role,
    /// Run number.
    pub run: u64,
    /// Master seed.
    pub seed: u64,
    /// Generation.
    pub generation: u64,
    /// Individual index in that generation.
    pub individual: u64,
    /// Recorded fitness.
    pub fitness: f64,
}

impl GenomeHeader {
    /// Reads the header from genome text: the `#` line
    /// `<behaviour> run R, seed S, generation G, individual I, fitness F`; `None` if the
    /// text has no such line (a hand-written genome).
    pub fn parse(text: &str) -> Option<GenomeHeader> {
        text.lines()
            .filter_map(|l| l.trim().strip_prefix('#'))
            .find_map(|l| Self::parse_line(l.trim()))
    }

    fn parse_line(line: &str) -> Option<GenomeHeader> {
        let (role, rest) = line.split_once(' ')?;
        let role = Role::ALL.into_iter().find(|r| r.name() == role)?;
        let mut fields = rest.split(", ");
        let mut field =
            |name: &str| -> Option<&str> { fields.next()?.strip_prefix(name)?.strip_prefix(' ') };
        let run = field("run")?.parse().ok()?;
        let seed = field("seed")?.parse().ok()?;
        let generation = field("generation")?.parse().ok()?;
        let individual = field("individual")?.parse().ok()?;
        let fitness = field("fitness")?.parse().ok()?;
        Some(GenomeHeader {
            role,
            run,
            seed,
            generation,
            individual,
            fitness,
        })
    }
}

/// Static description of the arena for the player.
#[derive(Clone, Debug, Serialize)]
pub struct ArenaInfo {
    /// Length (x), m.
    pub length: f64,
    /// Width (y), m.
    pub width: f64,
    /// Area borders along x, m: nest_end, cache_end, slope_end.
    pub borders: [f64; 3],
    /// Light positions, m.
    pub lights: Vec<[f64; 2]>,
    /// Robot radius, m.
    pub robot_radius: f64,
    /// Object radius, m.
    pub object_radius: f64,
    /// IR ray directions, degrees.
    pub ir_angles_deg: [f64; 7],
    /// IR range, m.
    pub ir_range: f64,
    /// IR decay, 1/m.
    pub ir_decay: f64,
    /// LiDAR range cap, m.
    pub lidar_range: f64,
}

/// One recorded control step.
#[derive(Clone, Debug, Serialize)]
pub struct Frame {
    /// Time, s.
    pub t: f64,
    /// Per robot: x, y (m), θ (rad), index of the carried object or −1.
    pub robots: Vec<(f64, f64, f64, i64)>,
    /// Per robot: forward speed v (m/s) and turning rate ω (rad/s) after the step that
    /// led to this frame (0 at the start).
    pub speeds: Vec<[f64; 2]>,
    /// Per object: x, y (m).
    pub objects: Vec<(f64, f64)>,
    /// Objects per area (nest, cache, slope, source).
    pub counts: [usize; 4],
    /// Per robot, the 21 readings it acts on in this frame (empty in the last frame).
    pub sensors: Vec<[f64; N_INPUTS]>,
    /// Per robot, the network outputs (y₁ linear, y₂ angular) computed from `sensors`
    /// (empty in the last frame).
    pub motors: Vec<[f64; 2]>,
    /// Per robot and IR ray, the noise-free hit distance from the body edge, m, or `None`
    /// when nothing is within range.
    pub ir_hits: Vec<[Option<f64>; 7]>,
}

/// A recorded trial.
#[derive(Clone, Debug, Serialize)]
pub struct Recording {
    /// Title shown on the page.
    pub title: String,
    /// Control period, s.
    pub dt: f64,
    /// Arena.
    pub arena: ArenaInfo,
    /// Robot roles, in robot order.
    pub roles: Vec<Role>,
    /// Area whose object count is the score.
    pub score_area: Area,
    /// Frames: the start, then one per control step.
    pub frames: Vec<Frame>,
    /// Final score.
    pub score: f64,
}

impl ArenaInfo {
    /// The arena of a world configuration.
    pub fn of(cfg: &sim::WorldConfig) -> Self {
        let a = cfg.arena();
        let s = cfg.sensors();
        ArenaInfo {
            length: a.length,
            width: a.width,
            borders: [a.nest_end, a.cache_end, a.slope_end],
            lights: a.lights.clone(),
            robot_radius: cfg.robot().radius,
            object_radius: a.object_radius,
            ir_angles_deg: s.ir_angles_deg,
            ir_range: s.ir_range,
            ir_decay: s.ir_decay,
            lidar_range: s.lidar_range,
        }
    }
}

impl Recording {
    fn new(cfg: &sim::WorldConfig, title: String, score_area: Area) -> Self {
        Recording {
            title,
            dt: cfg.robot().control_period,
            arena: ArenaInfo::of(cfg),
            roles: Vec::new(),
            score_area,
            frames: Vec::new(),
            score: 0.0,
        }
    }
}

/// Builds a [`Recording`] from the observer calls of an episode, handing each frame to a
/// [`FrameSink`] once it is complete.
struct Recorder<'a> {
    rec: Recording,
    /// Copies of the robots' networks, to recompute their motor outputs.
    nets: Vec<Network>,
    /// The last frame, waiting for the readings of the step from it.
    pending: Option<Frame>,
    sink: FrameSink<'a>,
}

impl<'a> Recorder<'a> {
    fn new(
        rec: Recording,
        controller: &Controller,
        genomes: &[&Genome],
        sink: FrameSink<'a>,
    ) -> Self {
        let nets = genomes
            .iter()
            .map(|g| {
                controller
                    .network(g)
                    .expect("genome length checked when loaded")
            })
            .collect();
        Recorder {
            rec,
            nets,
            pending: None,
            sink,
        }
    }

    /// Adds the state of `w`; `readings` are what the robots acted on in the step that led
    /// here, so they (and the motor outputs computed from them) belong to the previous
    /// frame, which is then complete.
    fn push(&mut self, w: &World, readings: &Readings) {
        if self.rec.roles.is_empty() {
            self.rec.roles = w.robots().iter().map(|r| r.role).collect();
        }
        if let Some(mut last) = self.pending.take() {
            last.sensors = readings.to_vec();
            last.motors = readings
                .iter()
                .zip(&mut self.nets)
                .map(|(r, net)| {
                    let mut out = [0.0; 2];
                    net.forward(r, &mut out);
                    out
                })
                .collect();
            self.complete(last);
        }
        self.pending = Some(Frame {
            // Rounded to the nanosecond: steps × period in floating point is not exact.
            t: (w.time() * 1e9).round() / 1e9,
            robots: w
                .robots()
                .iter()
                .map(|r| (r.x, r.y, r.theta, r.held.map_or(-1, |k| k as i64)))
                .collect(),
            speeds: w.robots().iter().map(|r| [r.v, r.omega]).collect(),
            objects: w.objects().iter().map(|o| (o.x, o.y)).collect(),
            counts: w.objects_per_area(),
            sensors: Vec::new(),
            motors: Vec::new(),
            ir_hits: (0..w.robots().len()).map(|i| w.ir_hits(i)).collect(),
        });
    }

    fn complete(&mut self, f: Frame) {
        (self.sink.each)(&self.rec, &f);
        if self.sink.keep {
            self.rec.frames.push(f);
        }
    }

    /// The recording with its last frame (no step follows it: no readings) and `score`.
    fn finish(mut self, score: f64) -> Recording {
        self.rec.score = score;
        if let Some(last) = self.pending.take() {
            self.complete(last);
        }
        self.rec
    }
}

/// Re-simulates the single-robot evaluation `key` of `genome` for `role` under master
/// seed `master`: the same start conditions and noise as evolution used, so the score
/// equals the fitness evolution recorded for that individual.
pub fn record_evaluation(
    setup: &Setup,
    role: Role,
    genome: &Genome,
    master: u64,
    key: EvalKey,
) -> Result<Recording, ReplayError> {
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| {},
    };
    record_evaluation_with(setup, role, genome, master, key, sink)
}

/// As [`record_evaluation`], handing each frame (of [`evaluation_frames`]) to `sink`.
pub fn record_evaluation_with(
    setup: &Setup,
    role: Role,
    genome: &Genome,
    master: u64,
    key: EvalKey,
    sink: FrameSink,
) -> Result<Recording, ReplayError> {
    kinematic_only(setup)?;
    let b = setup.behaviour(role);
    let (c, n) = evolution_seeds(master, role, key);
    let title = format!(
        "{role}: seed {master}, run {}, generation {}, individual {} ({} s, fitness = objects in the {})",
        key.run, key.generation, key.individual, b.params.eval_time, b.params.fitness_area
    );
    let rec = Recording::new(&setup.world, title, b.params.fitness_area);
    let controller = setup.controller();
    let mut r = Recorder::new(rec, &controller, &[genome], sink);
    let score = b.evaluate_observed(&setup.world, &controller, genome, c, n, &mut |w, x| {
        r.push(w, x)
    })?;
    Ok(r.finish(score))
}

/// The team `name` (team notation: `G1`, `D1+C2`, `G1x4`, `D2x3+C1x5`) built from a
/// study's final genomes; the name need not be one of the teams the study post-evaluated.
pub fn find_team(
    genomes: &crate::study::posteval::Genomes,
    name: &str,
) -> Result<Team, ReplayError> {
    let comp = crate::team::Composition::parse(name)?;
    Ok(crate::study::posteval::team(genomes, &comp)?)
}

/// Frames of a recorded evaluation of `role` (the start and one per control step).
pub fn evaluation_frames(setup: &Setup, role: Role) -> u64 {
    setup
        .world
        .steps_for(setup.behaviour(role).params.eval_time)
        + 1
}

/// Frames of a recorded post-evaluation trial (the start and one per control step).
pub fn team_trial_frames(setup: &Setup) -> u64 {
    setup.world.steps_for(setup.config.posteval.time) + 1
}

/// Checks a trial index against the study's post-evaluation.
pub fn check_trial(setup: &Setup, trial: usize) -> Result<(), ReplayError> {
    let trials = setup.config.posteval.trials;
    if trial >= trials {
        return Err(ReplayError::NoSuchTrial {
            trial,
            trials,
            last: trials - 1,
        });
    }
    Ok(())
}

/// Re-simulates post-evaluation trial `trial` of `team` exactly as it was scored (by the
/// study, or by `atta team` with `objects` objects in the source; `None`:
/// `posteval.objects`). A study's own team with its own objects has only its
/// `posteval.trials` trials.
pub fn record_team_trial(
    setup: &Setup,
    team: &Team,
    trial: usize,
    objects: Option<usize>,
) -> Result<Recording, ReplayError> {
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| {},
    };
    record_team_trial_with(setup, team, trial, objects, sink)
}

/// As [`record_team_trial`], handing each frame (of [`team_trial_frames`]) to `sink`.
pub fn record_team_trial_with(
    setup: &Setup,
    team: &Team,
    trial: usize,
    objects: Option<usize>,
    sink: FrameSink,
) -> Result<Recording, ReplayError> {
    kinematic_only(setup)?;
    let p = &setup.config.posteval;
    let objects = objects.unwrap_or(p.objects);
    let study_team = objects == p.objects && is_study_team(setup, &team.name);
    if study_team {
        check_trial(setup, trial)?;
    } else if trial >= crate::config::limits::TRIALS.1 {
        return Err(ReplayError::NoSuchTrial {
            trial,
            trials: crate::config::limits::TRIALS.1,
            last: crate::config::limits::TRIALS.1 - 1,
        });
    }
    let master = setup.config.study.seed;
    let with = if objects == p.objects {
        String::new()
    } else {
        format!(", {objects} objects")
    };
    let title = format!(
        "team {}: post-evaluation trial {trial}, seed {master} ({} s{with}, score = objects in the nest)",
        team.name, p.time
    );
    let rec = Recording::new(&setup.world, title, Area::Nest);
    let genomes: Vec<&Genome> = team.robots.iter().map(|r| &r.genome).collect();
    let mut r = Recorder::new(rec, &setup.controller(), &genomes, sink);
    let (score, _) =
        post_eval::run_trial_with(setup, team, objects, master, trial, &mut |w, x| {
            r.push(w, x)
        })?;
    Ok(r.finish(score.score))
}

/// Whether `name` has the form of a team the study post-evaluates (its size and, for
/// specialists, its number of droppers).
fn is_study_team(setup: &Setup, name: &str) -> bool {
    let p = &setup.config.posteval;
    let Ok(c) = crate::team::Composition::parse(name) else {
        return false;
    };
    let (g, d, k) = c.counts();
    let droppers = p.droppers.of(p.team_size);
    c.size() == p.team_size
        && match c.kind() {
            "generalist" => c.terms().len() == 1 && g == p.team_size,
            "in-order" | "combination" => {
                c.terms().len() == 2 && d == droppers && k + d == p.team_size
            }
            _ => false,
        }
}

/// Records `steps` control steps of any `world` (its robots driven by `genomes`, robot i
/// by `genomes[i]`), from its current state: for worlds built outside a study, such as a
/// swarm of hundreds of robots. The score is the final object count in `score_area`.
///
/// # Panics
/// If `genomes` has fewer entries than the world has robots, or a genome does not fit
/// `controller` (an [`evo::Layout`] or a [`Controller`]).
pub fn record_world(
    mut world: World,
    controller: impl Into<Controller>,
    genomes: &[&Genome],
    steps: u64,
    title: String,
    score_area: Area,
) -> Recording {
    let n = world.robots().len();
    assert!(genomes.len() >= n, "one genome per robot");
    let rec = Recording::new(world.config(), title, score_area);
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| {},
    };
    let controller = controller.into();
    let mut r = Recorder::new(rec, &controller, &genomes[..n], sink);
    r.push(&world, &[]);
    let mut nets: Vec<Network> = genomes[..n]
        .iter()
        .map(|g| controller.network(g).expect("genome fits the layout"))
        .collect();
    crate::episode::run(&mut world, &mut nets, steps, &mut |w, x| r.push(w, x));
    r.finish(world.count_in(score_area) as f64)
}

/// Rounds to 1e-4 (positions to 0.1 mm, readings and outputs to 1e-4) in the page.
fn r4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// One frame as the page holds it (keys in this order: the JSON is written sorted).
#[derive(Serialize)]
struct PageFrame {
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
fn script_safe<T: Serialize + ?Sized>(v: &T) -> serde_json::Result<String> {
    Ok(serde_json::to_string(v)?.replace("</", "<\\/"))
}

/// The page, written frame by frame ([`PageWriter::start`], [`PageWriter::frame`] for
/// each frame, [`PageWriter::finish`]): the template around the data, the JSON of the
/// recording with its keys sorted, positions rounded to 0.1 mm, readings and outputs to
/// 1e-4 to keep the page small.
struct PageWriter<W: Write> {
    w: W,
    tail: String,
    frames: usize,
}

impl<W: Write> PageWriter<W> {
    /// Writes the page up to its first frame (`rec`'s frames are not used).
    fn start(rec: &Recording, opts: PageOptions, mut w: W) -> std::io::Result<Self> {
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

    fn frame(&mut self, f: &Frame) -> std::io::Result<()> {
        if self.frames > 0 {
            self.w.write_all(b",")?;
        }
        self.frames += 1;
        serde_json::to_writer(&mut self.w, &PageFrame::of(f))?;
        Ok(())
    }

    /// Writes the rest of the page (`rec`'s roles, score and title) and returns the writer.
    fn finish(mut self, rec: &Recording) -> std::io::Result<W> {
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
const DATA_MARK: &str = "\u{0}atta-data\u{0}";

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
fn page_template(rec: &Recording, opts: PageOptions) -> String {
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

/// Column names of the 21 inputs in the trajectory CSV, in input order (the names of
/// the Python observation, `atta.OBSERVATION_NAMES`).
pub const INPUT_COLUMNS: [&str; N_INPUTS] = [
    "ir_1",
    "ir_2",
    "ir_3",
    "ir_4",
    "ir_5",
    "ir_6",
    "ir_7",
    "lidar_front",
    "lidar_front_left",
    "lidar_left",
    "lidar_back_left",
    "lidar_back",
    "lidar_back_right",
    "lidar_right",
    "lidar_front_right",
    "ground_front_left",
    "ground_front_right",
    "ground_side_left",
    "ground_side_right",
    "light_direction",
    "carrying",
];

/// Columns of the trajectory CSV before the inputs.
const ROBOT_COLUMNS: [&str; 9] = [
    "time_s",
    "robot",
    "role",
    "x_m",
    "y_m",
    "theta_rad",
    "v_m_s",
    "omega_rad_s",
    "held_object",
];

/// Columns of the objects CSV.
pub const OBJECT_COLUMNS: [&str; 5] = ["time_s", "object", "x_m", "y_m", "held_by"];

/// Writes `v` (Rust's shortest round-trip decimal form) as the next field of `out`.
fn field<W: Write>(
    out: &mut csv::Writer<W>,
    buf: &mut String,
    v: impl std::fmt::Display,
) -> csv::Result<()> {
    use std::fmt::Write;
    buf.clear();
    write!(buf, "{v}").expect("writing to a string");
    out.write_field(buf.as_bytes())
}

/// The robots' trajectory CSV, written frame by frame.
struct RobotRows<W: Write> {
    out: csv::Writer<W>,
    buf: String,
}

impl<W: Write> RobotRows<W> {
    fn start(w: W) -> csv::Result<Self> {
        let mut out = csv::Writer::from_writer(w);
        let header = ROBOT_COLUMNS
            .iter()
            .chain(&INPUT_COLUMNS)
            .chain(&["y1", "y2"]);
        out.write_record(header)?;
        Ok(RobotRows {
            out,
            buf: String::new(),
        })
    }

    fn frame(&mut self, roles: &[Role], f: &Frame) -> csv::Result<()> {
        let (out, buf) = (&mut self.out, &mut self.buf);
        for (i, &(x, y, th, held)) in f.robots.iter().enumerate() {
            field(out, buf, f.t)?;
            field(out, buf, i)?;
            field(out, buf, roles[i])?;
            for v in [x, y, th, f.speeds[i][0], f.speeds[i][1]] {
                field(out, buf, v)?;
            }
            field(out, buf, held)?;
            match (f.sensors.get(i), f.motors.get(i)) {
                (Some(s), Some(m)) => {
                    for &v in s.iter().chain(m) {
                        field(out, buf, v)?;
                    }
                }
                _ => {
                    for _ in 0..N_INPUTS + 2 {
                        out.write_field([])?;
                    }
                }
            }
            out.write_record(None::<&[u8]>)?;
        }
        Ok(())
    }

    fn finish(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes the robots' trajectory CSV of `rec` to `w`, row by row: one row per (time,
/// robot) with the pose, speeds, held object, the 21 inputs it acted on and the motor
/// outputs its network computed from them (both empty in the last frame, after which no
/// step follows).
pub fn write_trajectory_csv<W: Write>(rec: &Recording, w: W) -> csv::Result<()> {
    let mut rows = RobotRows::start(w)?;
    for f in &rec.frames {
        rows.frame(&rec.roles, f)?;
    }
    rows.finish()?;
    Ok(())
}

/// The objects CSV, written frame by frame: a row for an object when it differs from its
/// previous row.
struct ObjectRows<W: Write> {
    out: csv::Writer<W>,
    buf: String,
    /// Each object's last row: x, y, holder.
    last: Vec<Option<(f64, f64, i64)>>,
    held_by: Vec<i64>,
}

impl<W: Write> ObjectRows<W> {
    fn start(w: W) -> csv::Result<Self> {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(OBJECT_COLUMNS)?;
        Ok(ObjectRows {
            out,
            buf: String::new(),
            last: Vec::new(),
            held_by: Vec::new(),
        })
    }

    fn frame(&mut self, f: &Frame) -> csv::Result<()> {
        let m = f.objects.len();
        self.last.resize(m, None);
        self.held_by.clear();
        self.held_by.resize(m, -1);
        for (i, r) in f.robots.iter().enumerate() {
            if let Some(h) = usize::try_from(r.3)
                .ok()
                .and_then(|k| self.held_by.get_mut(k))
            {
                *h = i as i64;
            }
        }
        let (out, buf) = (&mut self.out, &mut self.buf);
        for (j, &(x, y)) in f.objects.iter().enumerate() {
            let now = (x, y, self.held_by[j]);
            if self.last[j] == Some(now) {
                continue;
            }
            self.last[j] = Some(now);
            field(out, buf, f.t)?;
            field(out, buf, j)?;
            field(out, buf, x)?;
            field(out, buf, y)?;
            field(out, buf, now.2)?;
            out.write_record(None::<&[u8]>)?;
        }
        Ok(())
    }

    fn finish(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes the objects CSV of `rec` to `w`, row by row: every object at the start, then a
/// row for an object at each time its position or holder differs from its previous row
/// (objects that lie still cost nothing).
pub fn write_objects_csv<W: Write>(rec: &Recording, w: W) -> csv::Result<()> {
    let mut rows = ObjectRows::start(w)?;
    for f in &rec.frames {
        rows.frame(f)?;
    }
    rows.finish()?;
    Ok(())
}

/// The trajectory files written next to page `html_path`: `PAGE.csv` (robots) and
/// `PAGE.objects.csv` (objects).
pub fn trajectory_paths(html_path: &Path) -> [PathBuf; 2] {
    [
        html_path.with_extension("csv"),
        html_path.with_extension("objects.csv"),
    ]
}

/// Writes the page and, next to it, the trajectory ([`trajectory_paths`]); returns the
/// trajectory's paths.
pub fn write(rec: &Recording, html_path: &Path) -> Result<[PathBuf; 2], ReplayError> {
    write_with(rec, html_path, PageOptions::default())
}

/// As [`write`], with page options: the files of [`ReplayWriter`], from a whole recording.
pub fn write_with(
    rec: &Recording,
    html_path: &Path,
    opts: PageOptions,
) -> Result<[PathBuf; 2], ReplayError> {
    write_ticking(rec, html_path, opts, &mut || {})
}

/// As [`write_with`], calling `tick` after each frame written.
pub fn write_ticking(
    rec: &Recording,
    html_path: &Path,
    opts: PageOptions,
    tick: &mut dyn FnMut(),
) -> Result<[PathBuf; 2], ReplayError> {
    let mut out = ReplayWriter::create(html_path, opts)?;
    for f in &rec.frames {
        out.frame(rec, f);
        tick();
    }
    out.finish(rec)
}

/// What a recording does with each frame once it is complete (its inputs and outputs
/// known, i.e. once the next step is done): hands it to `each`, and keeps it in the
/// [`Recording`] if `keep`.
pub struct FrameSink<'a> {
    /// Keep the frames in the recording (for videos and heatmaps); without, the recording
    /// holds one frame at a time.
    pub keep: bool,
    /// Called with the recording (its title, arena and roles set) and each complete frame,
    /// in order.
    pub each: &'a mut dyn FnMut(&Recording, &Frame),
}

/// A replay's page and trajectory files written frame by frame, while the replay is
/// recorded ([`FrameSink`] with `keep: false`) or from a whole recording: temporary files
/// next to the targets, renamed into place by [`ReplayWriter::finish`] (dropped before, it
/// leaves the targets as they were). Only one frame is in memory at a time; the files are
/// the same bytes either way.
pub struct ReplayWriter {
    opts: PageOptions,
    files: [(files::AtomicFile, PathBuf); 3],
    writers: Option<(
        RobotRows<files::FileWriter>,
        ObjectRows<files::FileWriter>,
        PageWriter<files::FileWriter>,
    )>,
    /// Writers before the first frame.
    unstarted: Option<[files::FileWriter; 3]>,
    /// The first write error, with the index of its file.
    error: Option<(usize, std::io::Error)>,
    frames: usize,
}

impl ReplayWriter {
    /// Creates the temporary files of page `html_path` and its trajectory.
    pub fn create(html_path: &Path, opts: PageOptions) -> Result<ReplayWriter, ReplayError> {
        let [robots, objects] = trajectory_paths(html_path);
        let (fr, wr) = files::AtomicFile::create(&robots)?;
        let (fo, wo) = files::AtomicFile::create(&objects)?;
        let (fp, wp) = files::AtomicFile::create(html_path)?;
        Ok(ReplayWriter {
            opts,
            files: [(fr, robots), (fo, objects), (fp, html_path.to_path_buf())],
            writers: None,
            unstarted: Some([wr, wo, wp]),
            error: None,
            frames: 0,
        })
    }

    fn start(&mut self, rec: &Recording) {
        let Some([wr, wo, wp]) = self.unstarted.take() else {
            return;
        };
        let started = (|| {
            let r = RobotRows::start(wr).map_err(|e| (0, e.into()))?;
            let o = ObjectRows::start(wo).map_err(|e| (1, e.into()))?;
            let p = PageWriter::start(rec, self.opts, wp).map_err(|e| (2, e))?;
            Ok::<_, (usize, std::io::Error)>((r, o, p))
        })();
        match started {
            Ok(w) => self.writers = Some(w),
            Err(e) => self.error = Some(e),
        }
    }

    /// Writes frame `f` of `rec` to the three files (a write error is kept for
    /// [`ReplayWriter::finish`], and nothing more is written).
    pub fn frame(&mut self, rec: &Recording, f: &Frame) {
        self.start(rec);
        if self.error.is_some() {
            return;
        }
        let Some((r, o, p)) = self.writers.as_mut() else {
            return;
        };
        let written = r
            .frame(&rec.roles, f)
            .map_err(|e| (0, e.into()))
            .and_then(|()| o.frame(f).map_err(|e| (1, e.into())))
            .and_then(|()| p.frame(f).map_err(|e| (2, e)));
        match written {
            Ok(()) => self.frames += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Finishes the files (`rec`: the finished recording, for the page's roles, score and
    /// title) and renames them into place; returns the trajectory's paths, or the first
    /// write error (the targets left as they were).
    pub fn finish(mut self, rec: &Recording) -> Result<[PathBuf; 2], ReplayError> {
        self.start(rec);
        let [(fr, robots), (fo, objects), (fp, _)] = self.files;
        let files = [fr, fo, fp];
        let fail = |files: [files::AtomicFile; 3], (k, e): (usize, std::io::Error)| {
            let f = files.into_iter().nth(k).expect("three files");
            ReplayError::from(f.fail(e))
        };
        if let Some(e) = self.error {
            return Err(fail(files, e));
        }
        let (r, o, p) = self.writers.expect("started above");
        let finished = (|| {
            Ok::<_, (usize, std::io::Error)>([
                r.finish().map_err(|e| (0, e))?,
                o.finish().map_err(|e| (1, e))?,
                p.finish(rec).map_err(|e| (2, e))?,
            ])
        })();
        let writers = match finished {
            Ok(w) => w,
            Err(e) => return Err(fail(files, e)),
        };
        for (f, w) in files.into_iter().zip(writers) {
            f.commit(w)?;
        }
        Ok([robots, objects])
    }
}

/// The largest page a browser reads: V8 (Chromium) strings hold at most 2²⁹ − 24
/// characters, and the page's data is one string (a 512 MB page of 1000 robots × 230 s
/// plays in headless Chromium, a 669 MB one of 300 s does not load).
pub const PAGE_LIMIT_BYTES: u64 = (1 << 29) - 24;

/// A warning for a page of `bytes` bytes at `path` too big for a browser to open, if it is.
pub fn page_size_warning(path: &Path, bytes: u64) -> Option<String> {
    (bytes > PAGE_LIMIT_BYTES).then(|| {
        format!(
            "{} is {:.0} MB, more than a browser can read (about {:.0} MB): it will not play. \
             The trajectory CSVs hold the whole replay; for a page, replay a shorter trial \
             (--set posteval.time=SECONDS) or fewer robots",
            path.display(),
            bytes as f64 / 1e6,
            PAGE_LIMIT_BYTES as f64 / 1e6
        )
    })
}

/// Robot positions per role over one or more recordings, for heatmaps.
pub fn positions_by_role(recs: &[Recording]) -> Vec<(Role, Vec<(f64, f64)>)> {
    let mut out = Vec::new();
    for rec in recs {
        add_positions(&mut out, rec);
    }
    out
}

/// Appends the robot positions of `rec` to `acc`, per role (roles in order of appearance).
fn add_positions(acc: &mut Vec<(Role, Vec<(f64, f64)>)>, rec: &Recording) {
    for (i, &role) in rec.roles.iter().enumerate() {
        if !acc.iter().any(|(r, _)| *r == role) {
            acc.push((role, Vec::new()));
        }
        let at = acc
            .iter()
            .position(|(r, _)| *r == role)
            .expect("just added");
        acc[at]
            .1
            .extend(rec.frames.iter().map(|f| (f.robots[i].0, f.robots[i].1)));
    }
}

/// Writes the occupancy heatmap of the robots in `recs` (one panel per role) to `path`.
pub fn write_heatmap(recs: &[Recording], path: &Path, what: &str) -> Result<(), ReplayError> {
    let Some(first) = recs.first() else {
        return Ok(());
    };
    heatmap_of(&first.arena, positions_by_role(recs), path, what)
}

/// Writes the occupancy heatmap of `team` over all post-evaluation trials of the study to
/// `path`, recording one trial at a time and keeping only the robots' positions (so a big
/// team's trials need not fit in memory as recordings). Returns the number of trials.
pub fn write_team_heatmap(
    setup: &Setup,
    team: &Team,
    objects: Option<usize>,
    path: &Path,
) -> Result<usize, ReplayError> {
    let trials = setup.config.posteval.trials;
    let mut acc = Vec::new();
    let mut arena = None;
    for k in 0..trials {
        let rec = record_team_trial(setup, team, k, objects)?;
        add_positions(&mut acc, &rec);
        arena.get_or_insert(rec.arena);
    }
    let what = format!("team {}, {trials} post-evaluation trials", team.name);
    if let Some(a) = arena {
        heatmap_of(&a, acc, path, &what)?;
    }
    Ok(trials)
}

fn heatmap_of(
    a: &ArenaInfo,
    positions: Vec<(Role, Vec<(f64, f64)>)>,
    path: &Path,
    what: &str,
) -> Result<(), ReplayError> {
    let outline = crate::figures::ArenaOutline {
        length: a.length,
        width: a.width,
        borders: a.borders,
    };
    let panels: Vec<crate::figures::Occupancy> = positions
        .into_iter()
        .map(|(role, positions)| crate::figures::Occupancy {
            title: format!("{role} ({what})"),
            positions,
        })
        .collect();
    crate::figures::heatmap(path, &outline, &panels)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// JSON of the recording, with positions rounded to 0.1 mm and readings to 1e-4 to keep
    /// the page small.
    fn old_page_json(rec: &Recording) -> String {
        let r4 = |v: f64| (v * 1e4).round() / 1e4;
        let frames: Vec<serde_json::Value> = rec
            .frames
            .iter()
            .map(|f| {
                serde_json::json!({
                    "t": r4(f.t),
                    "r": f.robots.iter().map(|&(x, y, th, c)| serde_json::json!([r4(x), r4(y), r4(th), c])).collect::<Vec<_>>(),
                    "o": f.objects.iter().map(|&(x, y)| [r4(x), r4(y)]).collect::<Vec<_>>(),
                    "n": f.counts,
                    "s": f.sensors.iter().map(|s| s.iter().map(|&v| r4(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
                    "m": f.motors.iter().map(|m| [r4(m[0]), r4(m[1])]).collect::<Vec<_>>(),
                    "h": f.ir_hits.iter().map(|h| h.map(|d| d.map_or(-1.0, r4))).collect::<Vec<_>>(),
                })
            })
            .collect();
        let data = serde_json::json!({
            "title": rec.title,
            "dt": rec.dt,
            "arena": rec.arena,
            "roles": rec.roles,
            "score_area": rec.score_area.index(),
            "score": rec.score,
            "frames": frames,
        });
        // `</` cannot appear inside the inline script element.
        serde_json::to_string(&data)
            .expect("serialisable")
            .replace("</", "<\\/")
    }

    #[test]
    fn the_header_atta_writes_is_read_back() {
        // The header as `run::RunState::absorb` writes it (through `Genome::to_text`).
        let text = Genome(vec![0.5; 3]).to_text(
            "atta genome\ngeneralist run 3, seed 17, generation 99, individual 81, fitness 4\n21-8-2 tanh network",
        );
        assert_eq!(
            GenomeHeader::parse(&text),
            Some(GenomeHeader {
                role: Role::Generalist,
                run: 3,
                seed: 17,
                generation: 99,
                individual: 81,
                fitness: 4.0,
            })
        );
        // Hand-written genomes and other comments have no header.
        assert_eq!(GenomeHeader::parse("0.1\n0.2\n"), None);
        assert_eq!(GenomeHeader::parse("# my favourite dropper\n0.1\n"), None);
        assert_eq!(
            GenomeHeader::parse("# dropper run x, seed 1, generation 0, individual 0, fitness 1\n"),
            None
        );
    }

    /// A recording of `robots` generalists with seeded random controllers for `steps`
    /// steps, with 3 objects per robot in the source.
    fn small_recording(robots: usize, steps: u64) -> (Recording, Vec<Genome>, evo::Layout) {
        use rand::SeedableRng;
        let setup = Setup::spec_default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(robots as u64);
        let mut world = World::new(setup.world.clone(), 5);
        world
            .place_objects(Area::Source, 3 * robots, &mut rng)
            .unwrap();
        for i in 0..robots {
            let area = [Area::Nest, Area::Source][i % 2];
            world.place_robot(area, Role::Generalist, &mut rng).unwrap();
        }
        let p = evo::EaParams {
            population: robots,
            ..setup.ea.clone()
        };
        let genomes = evo::ea::initial_population(&p, setup.layout.genome_len(), &mut rng);
        let refs: Vec<&Genome> = genomes.iter().collect();
        let rec = record_world(world, setup.layout, &refs, steps, "test".into(), Area::Nest);
        (rec, genomes, setup.layout)
    }

    #[test]
    fn video_frames_carry_title_legend_scale_bar_downhill_hint_and_whole_lights() {
        let (mut rec, _, _) = small_recording(2, 20);
        rec.title = "team G1: post-evaluation trial 3, seed 7 <x>".into();
        let opts = video::VideoOptions::default();
        let svg = video::frame_svg(&rec, 5, &opts);
        assert!(svg.contains("team G1: post-evaluation trial 3, seed 7 &lt;x&gt; · final score"));
        assert!(svg.contains(">generalist</text>"), "role legend");
        assert!(svg.contains(" m</text></svg>"), "scale bar");
        assert!(svg.contains(">downhill</text>"));
        // Area names are drawn after the objects and robots (on top).
        assert!(svg.rfind(">nest</text>").unwrap() > svg.rfind("#5a3210").unwrap());
        // Every light lies inside the frame.
        let (w, _) = video::video_size(&rec, &opts);
        for c in svg
            .split("<circle")
            .skip(1)
            .filter(|c| c.contains("#ffd400"))
        {
            let attr = |n: &str| -> f64 {
                let a = &c[c.find(&format!(" {n}=\"")).unwrap() + n.len() + 3..];
                a[..a.find('"').unwrap()].parse().unwrap()
            };
            assert!(
                attr("cx") - attr("r") >= 0.0 && attr("cx") + attr("r") <= w as f64,
                "{c}"
            );
        }
        // The frame still renders.
        assert!(crate::figures::rasterize(&svg, 1.0).is_ok());
    }

    fn csv_of(
        write: impl FnOnce(&mut Vec<u8>) -> csv::Result<()>,
    ) -> (Vec<String>, Vec<Vec<String>>) {
        let mut bytes = Vec::new();
        write(&mut bytes).unwrap();
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        let header = r.headers().unwrap().iter().map(String::from).collect();
        let rows = r
            .records()
            .map(|row| row.unwrap().iter().map(String::from).collect())
            .collect();
        (header, rows)
    }

    #[test]
    fn the_streamed_page_is_the_page_of_the_whole_json() {
        let (mut rec, _, _) = small_recording(3, 30);
        rec.title = "a </script> title & <b>".into();
        let page = html(&rec);
        let data = page
            .split("<script type=\"application/json\" id=\"atta-data\">")
            .nth(1)
            .and_then(|r| r.split("</script>").next())
            .unwrap();
        assert_eq!(data, old_page_json(&rec));
        assert!(page.contains("const ATTA_AUTOPLAY = false;"));
        assert!(!data.contains("</"));
    }

    #[test]
    fn the_trajectory_csv_holds_the_recording_and_the_networks_outputs() {
        let (rec, genomes, layout) = small_recording(4, 25);
        let (header, rows) = csv_of(|w| write_trajectory_csv(&rec, w));
        assert_eq!(header.len(), 9 + N_INPUTS + 2);
        assert_eq!(&header[..9], &ROBOT_COLUMNS);
        assert_eq!(&header[9..9 + N_INPUTS], &INPUT_COLUMNS);
        assert_eq!(&header[9 + N_INPUTS..], &["y1", "y2"]);
        assert_eq!(rows.len(), rec.frames.len() * 4);
        let num = |s: &str| s.parse::<f64>().unwrap();
        let mut nets: Vec<Network> = genomes
            .iter()
            .map(|g| Network::new(layout, g).unwrap())
            .collect();
        let mut moved = 0;
        for (k, f) in rec.frames.iter().enumerate() {
            for (i, r) in f.robots.iter().enumerate() {
                let row = &rows[k * 4 + i];
                assert_eq!(num(&row[0]), f.t);
                assert_eq!(row[1], i.to_string());
                assert_eq!(row[2], "generalist");
                // Full precision: the same bits.
                assert_eq!([num(&row[3]), num(&row[4]), num(&row[5])], [r.0, r.1, r.2]);
                assert_eq!([num(&row[6]), num(&row[7])], f.speeds[i]);
                moved += usize::from(f.speeds[i][0] != 0.0);
                assert_eq!(row[8], r.3.to_string());
                if k + 1 == rec.frames.len() {
                    assert!(row[9..].iter().all(String::is_empty), "{row:?}");
                    continue;
                }
                let inputs: Vec<f64> = row[9..9 + N_INPUTS].iter().map(|v| num(v)).collect();
                assert_eq!(inputs, f.sensors[i]);
                let y = [num(&row[9 + N_INPUTS]), num(&row[10 + N_INPUTS])];
                assert_eq!(y, f.motors[i]);
                // What the robot's network answers to the inputs in the file.
                let mut out = [0.0; 2];
                nets[i].forward(&inputs, &mut out);
                assert_eq!(y, out);
            }
        }
        assert!(moved > 0, "the robots moved");
    }

    #[test]
    fn the_objects_csv_rebuilds_every_frame_with_rows_only_for_changes() {
        let (rec, _, _) = small_recording(6, 300);
        let (header, rows) = csv_of(|w| write_objects_csv(&rec, w));
        assert_eq!(header, OBJECT_COLUMNS);
        let m = rec.frames[0].objects.len();
        let mut state = vec![(f64::NAN, f64::NAN, -2i64); m];
        let mut at = 0;
        let mut held_rows = 0;
        for f in &rec.frames {
            while at < rows.len() && rows[at][0].parse::<f64>().unwrap() == f.t {
                let r = &rows[at];
                let j: usize = r[1].parse().unwrap();
                state[j] = (
                    r[2].parse().unwrap(),
                    r[3].parse().unwrap(),
                    r[4].parse().unwrap(),
                );
                held_rows += usize::from(state[j].2 >= 0);
                at += 1;
            }
            for (j, &(x, y)) in f.objects.iter().enumerate() {
                let holder = f
                    .robots
                    .iter()
                    .position(|r| r.3 == j as i64)
                    .map_or(-1, |i| i as i64);
                assert_eq!(state[j], (x, y, holder), "object {j} at {} s", f.t);
            }
        }
        assert_eq!(at, rows.len(), "rows at times that are no frame's");
        // Every object at the start, then far fewer than one row per object and frame.
        assert!(
            rows.len() >= m && rows.len() < m * rec.frames.len() / 4,
            "{}",
            rows.len()
        );
        assert!(held_rows > 0, "some object was carried");
    }

    #[test]
    fn frames_are_handed_over_once_each_and_streamed_files_equal_written_ones() {
        let setup = Setup::spec_default();
        let g = Genome(vec![0.05; setup.layout.genome_len()]);
        let key = EvalKey {
            run: 1,
            generation: 0,
            individual: 0,
            trial: 0,
        };
        let mut ticks = 0u64;
        let sink = FrameSink {
            keep: true,
            each: &mut |_, _| ticks += 1,
        };
        let rec = record_evaluation_with(&setup, Role::Dropper, &g, 3, key, sink).unwrap();
        let frames = evaluation_frames(&setup, Role::Dropper);
        assert_eq!(rec.frames.len() as u64, frames);
        assert_eq!(ticks, frames);
        let d = tempfile::tempdir().unwrap();
        let mut written = 0u64;
        let page = d.path().join("p.html");
        write_ticking(&rec, &page, PageOptions::default(), &mut || written += 1).unwrap();
        assert_eq!(written, frames);
        assert_eq!(std::fs::read_to_string(&page).unwrap(), html(&rec));
        let mut csv = Vec::new();
        write_trajectory_csv(&rec, &mut csv).unwrap();
        assert_eq!(std::fs::read(page.with_extension("csv")).unwrap(), csv);
        // Streamed while recording, frames not kept: the same files.
        let streamed = d.path().join("s.html");
        let mut out = ReplayWriter::create(&streamed, PageOptions::default()).unwrap();
        let mut held = 0;
        let sink = FrameSink {
            keep: false,
            each: &mut |r, f| {
                out.frame(r, f);
                held = held.max(r.frames.len());
            },
        };
        let lean = record_evaluation_with(&setup, Role::Dropper, &g, 3, key, sink).unwrap();
        assert!(lean.frames.is_empty() && held == 0);
        assert_eq!(out.frames(), rec.frames.len());
        assert_eq!(lean.score, rec.score);
        let paths = out.finish(&lean).unwrap();
        for (a, b) in trajectory_paths(&page).iter().zip(&paths) {
            assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
        }
        assert_eq!(
            std::fs::read(&page).unwrap(),
            std::fs::read(&streamed).unwrap()
        );
        // A writer dropped unfinished leaves nothing behind.
        let gone = d.path().join("gone.html");
        let mut out = ReplayWriter::create(&gone, PageOptions::default()).unwrap();
        out.frame(&rec, &rec.frames[0]);
        drop(out);
        let mut names = files::entries(d.path());
        names.sort();
        assert_eq!(
            names,
            [
                "p.csv",
                "p.html",
                "p.objects.csv",
                "s.csv",
                "s.html",
                "s.objects.csv"
            ]
        );
    }

    #[test]
    fn pages_a_browser_cannot_read_are_named() {
        let p = Path::new("swarm.html");
        assert_eq!(page_size_warning(p, 512_398_296), None);
        assert_eq!(page_size_warning(p, PAGE_LIMIT_BYTES), None);
        let w = page_size_warning(p, 668_541_380).unwrap();
        assert!(
            w.starts_with("swarm.html is 669 MB, more than a browser can read (about 537 MB)"),
            "{w}"
        );
    }
}
