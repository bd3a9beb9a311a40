//! Replays: re-simulating one evaluation or post-evaluation trial exactly as it was scored,
//! and writing it as a self-contained HTML player, a trajectory CSV and occupancy heatmaps.
//!
//! The page inlines its data (JSON) and its player (`replay/player.js`, included at build
//! time); it loads nothing from the network and works from `file://`.

use std::path::Path;

use evo::{EvalKey, Genome};
use serde::Serialize;
use sim::{Area, Role, World};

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
    /// The team is not in the study.
    #[error("team `{team}` is not in this study; its teams are: {available}")]
    NoSuchTeam {
        /// Requested name.
        team: String,
        /// Comma-separated list.
        available: String,
    },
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
    /// Per object: x, y (m).
    pub objects: Vec<(f64, f64)>,
    /// Objects per area (nest, cache, slope, source).
    pub counts: [usize; 4],
    /// Per robot, the 21 readings it acts on in this frame (empty in the last frame).
    pub sensors: Vec<Vec<f64>>,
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

impl Recording {
    fn new(setup: &Setup, title: String, score_area: Area) -> Self {
        let a = setup.world.arena();
        let s = setup.world.sensors();
        Recording {
            title,
            dt: setup.world.robot().control_period,
            arena: ArenaInfo {
                length: a.length,
                width: a.width,
                borders: [a.nest_end, a.cache_end, a.slope_end],
                lights: a.lights.clone(),
                robot_radius: setup.world.robot().radius,
                object_radius: a.object_radius,
                ir_angles_deg: s.ir_angles_deg,
                ir_range: s.ir_range,
                ir_decay: s.ir_decay,
                lidar_range: s.lidar_range,
            },
            roles: Vec::new(),
            score_area,
            frames: Vec::new(),
            score: 0.0,
        }
    }

    /// Adds the state of `w`; `readings` are what the robots acted on in the step that led
    /// here, so they belong to the previous frame.
    fn push(&mut self, w: &World, readings: &Readings) {
        if self.roles.is_empty() {
            self.roles = w.robots().iter().map(|r| r.role).collect();
        }
        if let Some(last) = self.frames.last_mut() {
            last.sensors = readings.iter().map(|r| r.to_vec()).collect();
        }
        self.frames.push(Frame {
            // Rounded to the nanosecond: steps × period in floating point is not exact.
            t: (w.time() * 1e9).round() / 1e9,
            robots: w
                .robots()
                .iter()
                .map(|r| (r.x, r.y, r.theta, r.held.map_or(-1, |k| k as i64)))
                .collect(),
            objects: w.objects().iter().map(|o| (o.x, o.y)).collect(),
            counts: w.objects_per_area(),
            sensors: Vec::new(),
        });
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
    let b = setup.behaviour(role);
    let (c, n) = evolution_seeds(master, role, key);
    let title = format!(
        "{role}: seed {master}, run {}, generation {}, individual {} ({} s, fitness = objects in the {})",
        key.run, key.generation, key.individual, b.params.eval_time, b.params.fitness_area
    );
    let mut rec = Recording::new(setup, title, b.params.fitness_area);
    let score = b.evaluate_observed(&setup.world, setup.layout, genome, c, n, &mut |w, r| {
        rec.push(w, r)
    })?;
    rec.score = score;
    Ok(rec)
}

/// Finds a team of a study by name.
pub fn find_team(teams: Vec<Team>, name: &str) -> Result<Team, ReplayError> {
    let available = teams
        .iter()
        .map(|t| t.name.clone())
        .collect::<Vec<_>>()
        .join(", ");
    teams
        .into_iter()
        .find(|t| t.name == name)
        .ok_or_else(|| ReplayError::NoSuchTeam {
            team: name.into(),
            available,
        })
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

/// Re-simulates post-evaluation trial `trial` of `team` exactly as it was scored.
pub fn record_team_trial(
    setup: &Setup,
    team: &Team,
    trial: usize,
) -> Result<Recording, ReplayError> {
    check_trial(setup, trial)?;
    let master = setup.config.study.seed;
    let title = format!(
        "team {}: post-evaluation trial {trial}, seed {master} ({} s, score = objects in the nest)",
        team.name, setup.config.posteval.time
    );
    let mut rec = Recording::new(setup, title, Area::Nest);
    let (score, _) = post_eval::run_trial(setup, team, master, trial, &mut |w, r| rec.push(w, r))?;
    rec.score = score.score;
    Ok(rec)
}

/// JSON of the recording, with positions rounded to 0.1 mm and readings to 1e-4 to keep
/// the page small.
fn page_json(rec: &Recording) -> String {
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

/// The self-contained HTML page of a recording.
pub fn html(rec: &Recording) -> String {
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
<title>atta replay: {esc}</title>
<style>
body {{ font-family: sans-serif; margin: 12px; background: #fafafa; color: #222; }}
#arena {{ border: 1px solid #888; background: #fff; display: block; }}
#controls {{ margin: 8px 0; display: flex; gap: 10px; align-items: center; flex-wrap: wrap; }}
#slider {{ width: 480px; }}
#counts span {{ margin-right: 14px; }}
.mono {{ font-family: monospace; }}
</style>
</head>
<body>
<h3>{esc}</h3>
<canvas id="arena" width="1125" height="600"></canvas>
<div id="controls">
<button id="play">play</button>
<input id="slider" type="range" min="0" max="0" value="0">
<span>t = <span id="time" class="mono">0.0</span> s</span>
<label>speed <select id="speed"><option>0.5</option><option selected>1</option><option>2</option><option>5</option><option>10</option><option>30</option></select>×</label>
<label><input id="rays" type="checkbox" checked> sensor rays</label>
</div>
<div id="counts"></div>
<script type="application/json" id="atta-data">{data}</script>
<script>
{js}
</script>
</body>
</html>
"#,
        data = page_json(rec),
        js = PLAYER_JS
    )
}

/// Trajectory CSV: one row per (time, robot), with every object's position.
pub fn csv(rec: &Recording) -> String {
    let m = rec.frames.first().map_or(0, |f| f.objects.len());
    let mut s = String::from("time_s,robot,role,x_m,y_m,theta_rad,carrying");
    for k in 0..m {
        s.push_str(&format!(",object{k}_x_m,object{k}_y_m"));
    }
    s.push('\n');
    for f in &rec.frames {
        let objects: String = f.objects.iter().map(|(x, y)| format!(",{x},{y}")).collect();
        for (i, &(x, y, th, c)) in f.robots.iter().enumerate() {
            s.push_str(&format!(
                "{},{i},{},{x},{y},{th},{c}{objects}\n",
                f.t, rec.roles[i]
            ));
        }
    }
    s
}

/// Writes the page and, next to it, the CSV (same name, `.csv`).
pub fn write(rec: &Recording, html_path: &Path) -> Result<std::path::PathBuf, ReplayError> {
    let csv_path = html_path.with_extension("csv");
    files::write_atomic(&csv_path, csv(rec).as_bytes())?;
    files::write_atomic(html_path, html(rec).as_bytes())?;
    Ok(csv_path)
}

/// Robot positions per role over one or more recordings, for heatmaps.
pub fn positions_by_role(recs: &[Recording]) -> Vec<(Role, Vec<(f64, f64)>)> {
    let mut out: Vec<(Role, Vec<(f64, f64)>)> = Vec::new();
    for rec in recs {
        for f in &rec.frames {
            for (i, &(x, y, _, _)) in f.robots.iter().enumerate() {
                let role = rec.roles[i];
                match out.iter_mut().find(|(r, _)| *r == role) {
                    Some((_, v)) => v.push((x, y)),
                    None => out.push((role, vec![(x, y)])),
                }
            }
        }
    }
    out
}

/// Writes the occupancy heatmap of the robots in `recs` (one panel per role) to `path`.
pub fn write_heatmap(recs: &[Recording], path: &Path, what: &str) -> Result<(), ReplayError> {
    let Some(first) = recs.first() else {
        return Ok(());
    };
    let a = &first.arena;
    let outline = crate::figures::ArenaOutline {
        length: a.length,
        width: a.width,
        borders: a.borders,
    };
    let panels: Vec<crate::figures::Occupancy> = positions_by_role(recs)
        .into_iter()
        .map(|(role, positions)| crate::figures::Occupancy {
            title: format!("{role} ({what})"),
            positions,
        })
        .collect();
    crate::figures::heatmap(path, &outline, &panels)?;
    Ok(())
}
