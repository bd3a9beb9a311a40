//! What a replay records: the arena ([`ArenaInfo`]), one [`Frame`] per control step
//! (poses, readings, motor outputs, objects), the whole [`Recording`], and the recorder
//! that fills it from a running world and hands each complete frame to a [`FrameSink`].
//!
//! Recording only reads the world: motor outputs are recomputed with copies of the
//! networks and IR hits are the noise-free geometry, so recording never changes what the
//! world does next.

use evo::{Controller, Genome, Network};
use serde::Serialize;
use sim::{Area, Role, World, N_INPUTS};

use crate::episode::Readings;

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
    pub(super) fn new(cfg: &sim::WorldConfig, title: String, score_area: Area) -> Self {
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
pub(super) struct Recorder<'a> {
    rec: Recording,
    /// Copies of the robots' networks, to recompute their motor outputs.
    nets: Vec<Network>,
    /// The last frame, waiting for the readings of the step from it.
    pending: Option<Frame>,
    sink: FrameSink<'a>,
}

impl<'a> Recorder<'a> {
    pub(super) fn new(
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
    pub(super) fn push(&mut self, w: &World, readings: &Readings) {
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

    pub(super) fn complete(&mut self, f: Frame) {
        (self.sink.each)(&self.rec, &f);
        if self.sink.keep {
            self.rec.frames.push(f);
        }
    }

    /// The recording with its last frame (no step follows it: no readings) and `score`.
    pub(super) fn finish(mut self, score: f64) -> Recording {
        self.rec.score = score;
        if let Some(last) = self.pending.take() {
            self.complete(last);
        }
        self.rec
    }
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
