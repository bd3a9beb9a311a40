//! The configuration file: parsing, defaults, validation.
//!
//! A TOML file is parsed with `deny_unknown_fields` into plain structs whose missing keys
//! take the study's defaults ([`DEFAULT_TOML`], printed by `atta config`), then validated once
//! into a [`Setup`], the only thing the rest of atta runs on. Every error names the file,
//! the key and, where it can, the line.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sim::{Area, ArenaParams, RobotParams, Role, SensorParams, WorldConfig};

use crate::starts::{self, BehaviourStart};
use crate::team::Composition;

pub use crate::limits;

/// The default configuration, with a comment for every key.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// `[controller]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerParams {
    /// Hidden units.
    pub hidden: usize,
    /// `ffnn` (feed-forward, the study's), `elman` or `ctrnn` (`evo::network`; written
    /// only when it is not `ffnn`).
    #[serde(skip_serializing_if = "is_ffnn")]
    pub kind: evo::network::Kind,
    /// `arbitrated`: the dropper subtask controller's genome file ("" = none; written
    /// only when set; [`crate::subtasks`]).
    #[serde(skip_serializing_if = "String::is_empty")]
    pub dropper: String,
    /// `arbitrated`: the collector subtask controller's genome file.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub collector: String,
}

fn is_ffnn(k: &evo::network::Kind) -> bool {
    *k == evo::network::Kind::Ffnn
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams {
            hidden: 8,
            kind: evo::network::Kind::Ffnn,
            dropper: String::new(),
            collector: String::new(),
        }
    }
}

impl ControllerParams {
    /// The network layout: 21 sensor inputs, `hidden` units of `kind`, 2 motor outputs.
    pub fn layout(&self) -> evo::Layout {
        evo::Layout {
            inputs: sim::N_INPUTS,
            hidden: self.hidden,
            outputs: 2,
            kind: self.kind,
        }
    }
}

/// `[study]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudyParams {
    /// Master seed.
    pub seed: u64,
    /// Runs per behaviour.
    pub runs: usize,
}

impl Default for StudyParams {
    fn default() -> Self {
        StudyParams { seed: 1, runs: 3 }
    }
}

/// `[generalist]`, `[dropper]`, `[collector]`: one behaviour's evolution setup (docs/model.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BehaviourParams {
    /// Evaluation time, s.
    pub eval_time: f64,
    /// Candidate start areas of the robot (one drawn uniformly per generation).
    pub robot_start: Vec<Area>,
    /// Objects placed at the start.
    pub objects: usize,
    /// Where the objects start.
    pub object_start: Area,
    /// Fitness = objects in this area at the end.
    pub fitness_area: Area,
}

impl BehaviourParams {
    /// The study's defaults for `role`.
    pub fn spec(role: Role) -> Self {
        match role {
            Role::Generalist => BehaviourParams {
                eval_time: 240.0,
                robot_start: vec![Area::Nest, Area::Cache],
                objects: 7,
                object_start: Area::Source,
                fitness_area: Area::Nest,
            },
            Role::Dropper => BehaviourParams {
                eval_time: 60.0,
                robot_start: vec![Area::Source],
                objects: 7,
                object_start: Area::Source,
                fitness_area: Area::Cache,
            },
            Role::Collector => BehaviourParams {
                eval_time: 60.0,
                robot_start: vec![Area::Nest, Area::Cache],
                objects: 7,
                object_start: Area::Cache,
                fitness_area: Area::Nest,
            },
        }
    }

    /// Where an evaluation of `robots` robots of `role` with these parameters starts.
    pub fn start(&self, role: Role, robots: usize) -> BehaviourStart<'_> {
        BehaviourStart {
            role,
            robot_start: &self.robot_start,
            object_start: self.object_start,
            objects: self.objects,
            robots,
        }
    }
}

/// Per-section defaults for serde (a missing `[dropper]` table takes the dropper's
/// defaults; a partial one fills its missing keys from them).
fn generalist_default() -> BehaviourParams {
    BehaviourParams::spec(Role::Generalist)
}
fn dropper_default() -> BehaviourParams {
    BehaviourParams::spec(Role::Dropper)
}
fn collector_default() -> BehaviourParams {
    BehaviourParams::spec(Role::Collector)
}

/// A behaviour section as written: every key optional.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BehaviourSection {
    eval_time: Option<f64>,
    robot_start: Option<Vec<Area>>,
    objects: Option<usize>,
    object_start: Option<Area>,
    fitness_area: Option<Area>,
}

impl BehaviourSection {
    fn over(self, d: BehaviourParams) -> BehaviourParams {
        BehaviourParams {
            eval_time: self.eval_time.unwrap_or(d.eval_time),
            robot_start: self.robot_start.unwrap_or(d.robot_start),
            objects: self.objects.unwrap_or(d.objects),
            object_start: self.object_start.unwrap_or(d.object_start),
            fitness_area: self.fitness_area.unwrap_or(d.fitness_area),
        }
    }
}

fn generalist_section<'de, D: serde::Deserializer<'de>>(d: D) -> Result<BehaviourParams, D::Error> {
    Ok(BehaviourSection::deserialize(d)?.over(generalist_default()))
}
fn dropper_section<'de, D: serde::Deserializer<'de>>(d: D) -> Result<BehaviourParams, D::Error> {
    Ok(BehaviourSection::deserialize(d)?.over(dropper_default()))
}
fn collector_section<'de, D: serde::Deserializer<'de>>(d: D) -> Result<BehaviourParams, D::Error> {
    Ok(BehaviourSection::deserialize(d)?.over(collector_default()))
}

/// `[posteval]` (docs/model.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PostEvalParams {
    /// Trial duration, s.
    pub time: f64,
    /// Trials per team.
    pub trials: usize,
    /// Objects in the source at the start.
    pub objects: usize,
    /// Single-robot trials to rank droppers and collectors.
    pub selection_trials: usize,
    /// Robots per team (written only when it is not 2).
    #[serde(skip_serializing_if = "is_two")]
    pub team_size: usize,
    /// Droppers in a specialist team: a number, or `"half"` (rounded down; written only
    /// when it is not `"half"`).
    #[serde(skip_serializing_if = "is_half")]
    pub droppers: crate::team::Droppers,
}

fn is_two(n: &usize) -> bool {
    *n == 2
}

fn is_half(d: &crate::team::Droppers) -> bool {
    *d == crate::team::Droppers::Half
}

impl Default for PostEvalParams {
    fn default() -> Self {
        PostEvalParams {
            time: 300.0,
            trials: 10,
            objects: 7,
            selection_trials: 10,
            team_size: 2,
            droppers: crate::team::Droppers::Half,
        }
    }
}

/// `[coevolution]`: cooperative coevolution of a dropper and a collector population
/// evaluated as pairs (docs/model.md, "Cooperative coevolution"); off by default, and
/// then the section is not written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoevolutionParams {
    /// Whether a study also evolves `study.runs` coevolution runs (a third kind of team).
    pub enabled: bool,
    /// Duration of one pair evaluation, s.
    pub eval_time: f64,
    /// Objects in the source at the start of a pair evaluation.
    pub objects: usize,
}

impl Default for CoevolutionParams {
    fn default() -> Self {
        CoevolutionParams {
            enabled: false,
            eval_time: 240.0,
            objects: 7,
        }
    }
}

/// The whole configuration file, as written (unvalidated).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `[world]`.
    #[serde(default)]
    pub world: ArenaParams,
    /// `[robot]`.
    #[serde(default)]
    pub robot: RobotParams,
    /// `[sensors]`.
    #[serde(default)]
    pub sensors: SensorParams,
    /// `[controller]`.
    #[serde(default)]
    pub controller: ControllerParams,
    /// `[evolution]`.
    #[serde(default)]
    pub evolution: evo::EaParams,
    /// `[study]`.
    #[serde(default)]
    pub study: StudyParams,
    /// `[generalist]`.
    #[serde(
        default = "generalist_default",
        deserialize_with = "generalist_section"
    )]
    pub generalist: BehaviourParams,
    /// `[dropper]`.
    #[serde(default = "dropper_default", deserialize_with = "dropper_section")]
    pub dropper: BehaviourParams,
    /// `[collector]`.
    #[serde(default = "collector_default", deserialize_with = "collector_section")]
    pub collector: BehaviourParams,
    /// `[posteval]`.
    #[serde(default)]
    pub posteval: PostEvalParams,
    /// `[model]`: the fidelity level (written only when not the default).
    #[serde(default, skip_serializing_if = "is_default")]
    pub model: crate::level::ModelParams,
    /// `[dynamic]`: the dynamic level's physical parameters (written only when not the
    /// defaults).
    #[serde(default, skip_serializing_if = "is_default")]
    pub dynamic: dynamic::DynamicParams,
    /// `[coevolution]` (written only when not the defaults).
    #[serde(default, skip_serializing_if = "is_default")]
    pub coevolution: CoevolutionParams,
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

impl Default for Config {
    fn default() -> Self {
        Config {
            world: ArenaParams::default(),
            robot: RobotParams::default(),
            sensors: SensorParams::default(),
            controller: ControllerParams::default(),
            evolution: evo::EaParams::default(),
            study: StudyParams::default(),
            generalist: generalist_default(),
            dropper: dropper_default(),
            collector: collector_default(),
            posteval: PostEvalParams::default(),
            model: crate::level::ModelParams::default(),
            dynamic: dynamic::DynamicParams::default(),
            coevolution: CoevolutionParams::default(),
        }
    }
}

/// The keys whose values differ between two configurations, as `section.key: A in the
/// first, B in the second` lines (sorted by key), for messages about a folder's
/// configuration against the current one.
pub fn differences(folder: &Config, now: &Config) -> Vec<String> {
    fn walk(prefix: &str, a: &toml::Value, b: &toml::Value, out: &mut Vec<String>) {
        match (a, b) {
            (toml::Value::Table(ta), toml::Value::Table(tb)) => {
                let mut keys: Vec<&String> = ta.keys().chain(tb.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let name = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    match (ta.get(k), tb.get(k)) {
                        (Some(x), Some(y)) => walk(&name, x, y, out),
                        (x, y) => out.push(format!(
                            "{name} = {} in the folder, {} now",
                            x.map_or("(unset)".into(), ToString::to_string),
                            y.map_or("(unset)".into(), ToString::to_string)
                        )),
                    }
                }
            }
            _ if a != b => out.push(format!("{prefix} = {a} in the folder, {b} now")),
            _ => {}
        }
    }
    let (Ok(a), Ok(b)) = (toml::Value::try_from(folder), toml::Value::try_from(now)) else {
        return vec!["(cannot compare)".into()];
    };
    let mut out = Vec::new();
    walk("", &a, &b, &mut out);
    out
}

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// Syntax error, unknown key or wrong type (the message has line and column).
    #[error("{origin}: {message}")]
    Parse {
        /// File name or "embedded defaults".
        origin: String,
        /// The TOML error, with its position.
        message: String,
    },
    /// A value out of range.
    #[error("{origin}{line}: {key}: {message}")]
    Invalid {
        /// File name or "embedded defaults".
        origin: String,
        /// ", line N" when the key's line is known, else empty.
        line: String,
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// The unit of `dotted` as its comment in [`crate::DEFAULT_TOML`] states it (`length`:
/// "Arena length along x, m (…)" → `m`), or `None` for a dimensionless key or one the
/// defaults do not list.
pub fn key_unit(dotted: &str) -> Option<String> {
    const UNITS: &[&str] = &[
        "m", "s", "kg", "rad", "m/s", "m/s^2", "rad/s", "rad/s^2", "1/m", "degrees", "Hz",
    ];
    let line = locate_key(crate::DEFAULT_TOML, dotted)?;
    let lines: Vec<&str> = crate::DEFAULT_TOML.lines().collect();
    // The comment block right above the key; its first sentence names the unit.
    let mut k = line - 1;
    while k > 0 && lines[k - 1].trim_start().starts_with('#') {
        k -= 1;
    }
    let comment = lines.get(k)?.trim_start().trim_start_matches('#');
    comment.split(", ").skip(1).find_map(|part| {
        let unit = part
            .split(|c: char| c.is_whitespace() || c == ':' || c == ')' || c == '(')
            .next()?
            .trim_end_matches(['.', ';', ',']);
        UNITS.contains(&unit).then(|| unit.to_string())
    })
}

/// The line (1-based) at which `section.key` is set in TOML `text`, if it is.
pub fn locate_key(text: &str, dotted: &str) -> Option<usize> {
    let (section, key) = dotted.split_once('.')?;
    let key = key.split('[').next()?;
    let mut in_section = false;
    let mut top_level = true;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            in_section = line.trim_start_matches('[').trim_end_matches(']').trim() == section;
            top_level = false;
            continue;
        }
        // `section.key = …` before any table header.
        if top_level {
            if let Some(rest) = line.strip_prefix(dotted.split('[').next()?) {
                if rest.trim_start().starts_with('=') {
                    return Some(i + 1);
                }
            }
        }
        if in_section {
            if let Some(rest) = line.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return Some(i + 1);
                }
            }
        }
    }
    None
}

/// Refuses an array in `text` longer than the value it was read into (a fixed-length
/// value such as `world.area_codes` or a light's coordinates: the deserialiser takes the
/// first values and would drop the rest without a word). Too short is refused by the
/// deserialiser itself.
/// The dotted key set on line `line` (1-based) of TOML `text` (`section.key = …` under
/// its `[section]`), if the line sets one: names the key of a type error.
pub fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut section = String::new();
    for raw in text.lines().take(line.checked_sub(1)?) {
        let l = raw.trim();
        if l.starts_with('[') {
            section = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
    }
    let (key, _) = text.lines().nth(line - 1)?.split_once('=')?;
    let key = key.trim();
    let bare = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
    if key.is_empty() || !key.chars().all(bare) {
        return None;
    }
    Some(if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    })
}

fn check_array_lengths(cfg: &Config, text: &str, origin: &str) -> Result<(), ConfigFileError> {
    fn walk(key: &str, given: &toml::Value, read: &toml::Value) -> Option<(String, usize, usize)> {
        match (given, read) {
            (toml::Value::Table(g), toml::Value::Table(r)) => g.iter().find_map(|(k, v)| {
                let sub = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                r.get(k).and_then(|rv| walk(&sub, v, rv))
            }),
            (toml::Value::Array(g), toml::Value::Array(r)) => {
                if g.len() > r.len() {
                    return Some((key.to_string(), g.len(), r.len()));
                }
                g.iter()
                    .zip(r)
                    .enumerate()
                    .find_map(|(i, (gv, rv))| walk(&format!("{key}[{i}]"), gv, rv))
            }
            _ => None,
        }
    }
    let (Ok(given), Ok(read)) = (text.parse::<toml::Table>(), toml::Value::try_from(cfg)) else {
        return Ok(());
    };
    match walk("", &toml::Value::Table(given), &read) {
        None => Ok(()),
        Some((key, found, takes)) => Err(ConfigFileError::Invalid {
            origin: origin.to_string(),
            line: locate_key(text, &key)
                .map(|l| format!(", line {l}"))
                .unwrap_or_default(),
            message: format!("has {found} values; it takes {takes}"),
            key,
        }),
    }
}

impl Config {
    /// Parses TOML `text` coming from `origin` (a file name, used in errors).
    pub fn from_toml(text: &str, origin: &str) -> Result<Config, ConfigFileError> {
        let cfg: Config = toml::from_str(text).map_err(|e: toml::de::Error| {
            // One line: "line L, column C: message" (toml's own text has a code snippet).
            let at = e
                .span()
                .map(|sp| {
                    let before = &text[..sp.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                    // The key of a wrong value (not of a syntax error on the line).
                    let key = key_at_line(text, line)
                        .filter(|_| {
                            let m = e.message();
                            m.starts_with("invalid") || m.starts_with("unknown variant")
                        })
                        .map(|k| format!("{k}: "))
                        .unwrap_or_default();
                    format!("line {line}, column {col}: {key}")
                })
                .unwrap_or_default();
            let message = e.message().trim_end().replace('\n', "; ");
            let hint = crate::spelling::unknown_field_hint(&message);
            ConfigFileError::Parse {
                origin: origin.to_string(),
                message: format!("{at}{message}{hint}"),
            }
        })?;
        check_array_lengths(&cfg, text, origin)?;
        Ok(cfg)
    }

    /// Reads and parses a file (at most [`limits::CONFIG_BYTES`]).
    pub fn load(path: &Path) -> Result<(Config, String), ConfigFileError> {
        use std::io::Read;
        let read = |error| ConfigFileError::Read {
            path: path.to_path_buf(),
            error,
        };
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(limits::CONFIG_BYTES + 1).read_to_end(&mut bytes))
            .map_err(read)?;
        if bytes.len() as u64 > limits::CONFIG_BYTES {
            return Err(read(std::io::Error::other(format!(
                "it is larger than {} bytes, the limit of a configuration file",
                limits::CONFIG_BYTES
            ))));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            read(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("it is not UTF-8 text ({e})"),
            ))
        })?;
        let mut cfg = Config::from_toml(&text, &path.display().to_string())?;
        let c = &mut cfg.controller;
        crate::subtasks::resolve_paths([&mut c.dropper, &mut c.collector], path.parent());
        Ok((cfg, text))
    }

    /// The resolved configuration as TOML (every key, no comments).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises")
    }

    /// The parameters of a behaviour.
    pub fn behaviour(&self, role: Role) -> &BehaviourParams {
        match role {
            Role::Generalist => &self.generalist,
            Role::Dropper => &self.dropper,
            Role::Collector => &self.collector,
        }
    }

    /// Validates into a [`Setup`]; `origin` and `text` (the file's contents, if any) are
    /// used to name the file and line in errors. The sections are checked in this order,
    /// each by its own function, and the first error wins; the subtask controllers' files
    /// are read last, once everything else is valid.
    pub fn validate(&self, origin: &str, text: Option<&str>) -> Result<Setup, ConfigFileError> {
        let blame = Blame { origin, text };
        let world = self.validate_world(&blame)?;
        self.validate_dynamic(&blame, &world)?;
        self.validate_controller(&blame)?;
        self.validate_evolution(&blame)?;
        self.validate_optimiser(&blame)?;
        self.validate_study(&blame)?;
        for role in Role::ALL {
            self.validate_behaviour(&blame, &world, role)?;
        }
        self.validate_posteval(&blame, &world)?;
        self.validate_coevolution(&blame, &world)?;
        let mut config = self.clone();
        let c = &mut config.controller;
        crate::subtasks::resolve_paths([&mut c.dropper, &mut c.collector], None);
        let subtasks = crate::subtasks::load(c.kind, &c.dropper, &c.collector)
            .map_err(|(k, m)| blame.invalid(k, m))?;
        Ok(Setup {
            config,
            world,
            layout: self.controller.layout(),
            ea: self.evolution.clone(),
            subtasks,
        })
    }
}

/// Names the file, the key and (when the text is known) the line of a validation error.
struct Blame<'a> {
    /// The file's name (or "defaults", "embedded defaults").
    origin: &'a str,
    /// The file's contents, if any.
    text: Option<&'a str>,
}

impl Blame<'_> {
    /// The error of `key`.
    fn invalid(&self, key: &str, message: String) -> ConfigFileError {
        let line = self
            .text
            .and_then(|t| locate_key(t, key))
            .map(|l| format!(", line {l}"))
            .unwrap_or_default();
        ConfigFileError::Invalid {
            origin: self.origin.to_string(),
            line,
            key: key.to_string(),
            message,
        }
    }

    /// The simulator's error, blamed on its key.
    fn sim(&self, e: sim::ConfigError) -> ConfigFileError {
        self.invalid(&e.key, e.message)
    }

    /// Refuses `v` outside the inclusive range `lo..=hi`.
    fn within(&self, key: &str, v: usize, (lo, hi): (usize, usize)) -> Result<(), ConfigFileError> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.invalid(key, format!("must be in {lo}..={hi}, got {v}")))
        }
    }

    /// Refuses a duration of more than [`limits::STEPS`] control steps (checked before
    /// any is simulated).
    fn steps(&self, world: &WorldConfig, key: &str, seconds: f64) -> Result<(), ConfigFileError> {
        let steps = seconds / world.robot().control_period;
        if steps.is_finite() && steps <= limits::STEPS as f64 {
            Ok(())
        } else {
            Err(self.invalid(
                key,
                format!(
                    "{seconds:?} s at robot.control_period = {:?} s is {steps:.3e} control steps; at most {} are allowed per evaluation",
                    world.robot().control_period,
                    limits::STEPS
                ),
            ))
        }
    }
}

impl Config {
    /// `[world]`, `[robot]` and `[sensors]`: the simulator's sections, validated by the
    /// simulator into the world's parameters (after the count of lights).
    fn validate_world(&self, blame: &Blame) -> Result<WorldConfig, ConfigFileError> {
        if self.world.lights.len() > limits::LIGHTS {
            return Err(blame.invalid(
                "world.lights",
                format!(
                    "at most {} lights are allowed, got {}",
                    limits::LIGHTS,
                    self.world.lights.len()
                ),
            ));
        }
        WorldConfig::new(self.world.clone(), self.robot.clone(), self.sensors.clone())
            .map_err(|e| blame.sim(e))
    }

    /// `[dynamic]`, when `model.fidelity = "dynamic"` (otherwise it is not used).
    fn validate_dynamic(&self, blame: &Blame, world: &WorldConfig) -> Result<(), ConfigFileError> {
        if self.model.fidelity == crate::level::Fidelity::Dynamic {
            self.dynamic.validate(world).map_err(|e| blame.sim(e))?;
        }
        Ok(())
    }

    /// `[controller]` (its subtask files are read by [`Config::validate`] last).
    fn validate_controller(&self, blame: &Blame) -> Result<(), ConfigFileError> {
        let c = &self.controller;
        if !(limits::HIDDEN.0..=limits::HIDDEN.1).contains(&c.hidden) {
            return Err(blame.invalid(
                "controller.hidden",
                format!(
                    "must be in {}..={}, got {}",
                    limits::HIDDEN.0,
                    limits::HIDDEN.1,
                    c.hidden
                ),
            ));
        }
        Ok(())
    }

    /// `[evolution]`: sizes and the genetic operators (the optimiser's keys are
    /// [`Config::validate_optimiser`]'s).
    fn validate_evolution(&self, blame: &Blame) -> Result<(), ConfigFileError> {
        let e = &self.evolution;
        blame.within("evolution.population", e.population, limits::POPULATION)?;
        blame.within("evolution.generations", e.generations, limits::GENERATIONS)?;
        blame.within("evolution.team_size", e.team_size, limits::TEAM_SIZE)?;
        if !(e.init_range.is_finite() && e.init_range >= 0.0) {
            return Err(blame.invalid(
                "evolution.init_range",
                format!("must be finite and ≥ 0, got {}", e.init_range),
            ));
        }
        if e.tournament_size == 0 || e.tournament_size > e.population {
            return Err(blame.invalid(
                "evolution.tournament_size",
                format!(
                    "must be in 1..=population ({}), got {}",
                    e.population, e.tournament_size
                ),
            ));
        }
        if e.elitism >= e.population {
            return Err(blame.invalid(
                "evolution.elitism",
                format!(
                    "must be less than the population ({}), got {}",
                    e.population, e.elitism
                ),
            ));
        }
        if !(0.0..=1.0).contains(&e.mutation_prob) {
            return Err(blame.invalid(
                "evolution.mutation_prob",
                format!("must be a probability in [0, 1], got {}", e.mutation_prob),
            ));
        }
        if !(e.mutation_sd.is_finite() && e.mutation_sd >= 0.0) {
            return Err(blame.invalid(
                "evolution.mutation_sd",
                format!("must be finite and ≥ 0, got {}", e.mutation_sd),
            ));
        }
        Ok(())
    }

    /// `[study]`.
    fn validate_study(&self, blame: &Blame) -> Result<(), ConfigFileError> {
        blame.within("study.runs", self.study.runs, limits::RUNS)
    }

    /// `[generalist]`, `[dropper]` or `[collector]`: episode length, objects, and that the
    /// start areas hold the bodies, alone and as a team of `evolution.team_size`
    /// ([`crate::starts::BehaviourStart`]).
    fn validate_behaviour(
        &self,
        blame: &Blame,
        world: &WorldConfig,
        role: Role,
    ) -> Result<(), ConfigFileError> {
        let b = self.behaviour(role);
        let team_size = self.evolution.team_size;
        let key = |k: &str| format!("{}.{k}", role.name());
        if !(b.eval_time.is_finite() && b.eval_time > 0.0) {
            return Err(blame.invalid(
                &key("eval_time"),
                format!("must be a finite time > 0 s, got {}", b.eval_time),
            ));
        }
        if world.steps_for(b.eval_time) == 0 {
            return Err(blame.invalid(
                &key("eval_time"),
                "is shorter than one control period".into(),
            ));
        }
        blame.steps(world, &key("eval_time"), b.eval_time)?;
        blame.within(&key("objects"), b.objects, limits::OBJECTS)?;
        if b.robot_start.is_empty() {
            return Err(blame.invalid(&key("robot_start"), "needs at least one area".into()));
        }
        // The areas must fit the bodies: try a placement.
        let alone = b.start(role, 1);
        if let Err(err) = alone.try_every_area(world) {
            return Err(blame.invalid(
                &key("objects"),
                format!("the start areas cannot hold the bodies: {err}"),
            ));
        }
        let team = b.start(role, team_size);
        if let Err(err) = team.try_every_area(world) {
            return Err(blame.invalid(
                "evolution.team_size",
                format!(
                    "{} {} robots do not fit each of their start areas ({}) with {} objects: {err}",
                    team_size,
                    role.name(),
                    b.robot_start
                        .iter()
                        .map(|a| a.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    b.objects
                ),
            ));
        }
        Ok(())
    }

    /// `[posteval]`: trial length and counts, and that the study's teams (generalist and
    /// specialist) fit their start areas ([`crate::starts::check_capacity`]).
    fn validate_posteval(&self, blame: &Blame, world: &WorldConfig) -> Result<(), ConfigFileError> {
        let p = &self.posteval;
        if !(p.time.is_finite() && p.time > 0.0) {
            return Err(blame.invalid(
                "posteval.time",
                format!("must be a finite time > 0 s, got {}", p.time),
            ));
        }
        blame.steps(world, "posteval.time", p.time)?;
        blame.within("posteval.trials", p.trials, limits::TRIALS)?;
        blame.within(
            "posteval.selection_trials",
            p.selection_trials,
            limits::TRIALS,
        )?;
        blame.within("posteval.objects", p.objects, limits::OBJECTS)?;
        blame.within("posteval.team_size", p.team_size, (2, limits::TEAM_SIZE.1))?;
        let droppers = p.droppers.of(p.team_size);
        if !(1..p.team_size).contains(&droppers) {
            return Err(blame.invalid(
                "posteval.droppers",
                format!(
                    "a specialist team needs at least one dropper and one collector: must be in 1..={} (posteval.team_size − 1) or \"half\", got {droppers}",
                    p.team_size - 1
                ),
            ));
        }
        // The study's teams must fit their start areas: generalist teams and specialist teams.
        let n = p.team_size;
        for comp in [
            Composition::generalists(1, n),
            Composition::specialists(1, droppers, 1, n - droppers),
        ] {
            let starts = starts::member_starts(&comp.members());
            if let Err(err) = starts::check_capacity(world, p.objects, &starts, p.trials) {
                // Blame the objects when the robots alone would fit.
                let key = if starts::check_capacity(world, 0, &starts, p.trials).is_ok() {
                    "posteval.objects"
                } else {
                    "posteval.team_size"
                };
                return Err(blame.invalid(
                    key,
                    format!("the study's team {} does not fit: {err}", comp.name()),
                ));
            }
        }
        Ok(())
    }

    /// `[coevolution]` (when enabled): the pair evaluation's length and objects, that the
    /// pair fits its start areas, and the settings coevolution evolves pairs under (one
    /// robot per population member in evolution, pairs in post-evaluation).
    fn validate_coevolution(
        &self,
        blame: &Blame,
        world: &WorldConfig,
    ) -> Result<(), ConfigFileError> {
        let c = &self.coevolution;
        if !c.enabled {
            return Ok(());
        }
        if !(c.eval_time.is_finite() && c.eval_time > 0.0) || world.steps_for(c.eval_time) == 0 {
            return Err(blame.invalid(
                "coevolution.eval_time",
                format!(
                    "must be a finite time of at least one control period, got {}",
                    c.eval_time
                ),
            ));
        }
        blame.steps(world, "coevolution.eval_time", c.eval_time)?;
        blame.within("coevolution.objects", c.objects, limits::OBJECTS)?;
        if self.evolution.team_size != 1 {
            return Err(blame.invalid(
                "evolution.team_size",
                format!(
                    "coevolution evaluates each member as one robot of a dropper-collector pair: must be 1 with coevolution.enabled, got {}",
                    self.evolution.team_size
                ),
            ));
        }
        if self.posteval.team_size != 2 {
            return Err(blame.invalid(
                "posteval.team_size",
                format!(
                    "coevolution evolves pairs, post-evaluated as pairs: must be 2 with coevolution.enabled, got {}",
                    self.posteval.team_size
                ),
            ));
        }
        let pair = starts::PAIR_STARTS;
        let trials = starts::CAPACITY_CHECK_TRIALS;
        if let Err(err) = starts::check_capacity(world, c.objects, &pair, trials) {
            return Err(blame.invalid(
                "coevolution.objects",
                format!("the coevolved pair's start areas cannot hold the bodies: {err}"),
            ));
        }
        Ok(())
    }
}

impl Config {
    /// `[evolution]`: the optimiser's keys (`evolution.algorithm` and its parameters).
    fn validate_optimiser(&self, blame: &Blame) -> Result<(), ConfigFileError> {
        use evo::Algorithm;
        let e = &self.evolution;
        // The simulator's rules for numbers, reported with the file and line.
        let positive = |key: &str, v: f64| sim::params::positive(key, v).map_err(|e| blame.sim(e));
        let non_negative =
            |key: &str, v: f64| sim::params::non_negative(key, v).map_err(|e| blame.sim(e));
        if e.reevaluate > limits::TRIALS.1 {
            return Err(blame.invalid(
                "evolution.reevaluate",
                format!("must be in 0..={}, got {}", limits::TRIALS.1, e.reevaluate),
            ));
        }
        if e.reevaluate > 0 && (e.reevaluate_top == 0 || e.reevaluate_top > e.population) {
            return Err(blame.invalid(
                "evolution.reevaluate_top",
                format!(
                    "must be in 1..=population ({}), got {}",
                    e.population, e.reevaluate_top
                ),
            ));
        }
        if let Some(g) = e.fidelity_switch {
            if g == 0 {
                return Err(blame.invalid(
                    "evolution.fidelity_switch",
                    "must be ≥ 1 (the generations evolved at the kinematic level); omit it to evolve at model.fidelity throughout".into(),
                ));
            }
            if self.model.fidelity != crate::level::Fidelity::Dynamic {
                return Err(blame.invalid(
                    "evolution.fidelity_switch",
                    format!("= {g} continues evolution at the dynamic level from generation {g}: it needs model.fidelity = \"dynamic\" (the level after the switch and of everything evaluated after evolution)"),
                ));
            }
        }
        positive("evolution.cmaes_sigma0", e.cmaes_sigma0)?;
        positive("evolution.es_sigma", e.es_sigma)?;
        non_negative("evolution.es_learning_rate", e.es_learning_rate)?;
        non_negative("evolution.es_weight_decay", e.es_weight_decay)?;
        match e.algorithm {
            Algorithm::Ga => {}
            Algorithm::MuPlusLambda => {
                if e.parents == 0 || e.parents >= e.population {
                    return Err(blame.invalid(
                        "evolution.parents",
                        format!(
                            "mu-plus-lambda keeps 1..population−1 parents (population {}), got {}",
                            e.population, e.parents
                        ),
                    ));
                }
            }
            Algorithm::Cmaes => {
                if e.population < 4 {
                    return Err(blame.invalid(
                        "evolution.population",
                        format!(
                            "cmaes needs at least 4 samples per generation, got {}",
                            e.population
                        ),
                    ));
                }
                let genes = self.controller.layout().genome_len();
                if !e.cmaes_separable && genes > limits::CMAES_FULL_GENES {
                    return Err(blame.invalid(
                        "evolution.cmaes_separable",
                        format!(
                            "full CMA-ES keeps a {genes}×{genes} covariance; above {} genes set evolution.cmaes_separable = true (sep-CMA-ES)",
                            limits::CMAES_FULL_GENES
                        ),
                    ));
                }
            }
            Algorithm::OpenaiEs => {
                if !e.population.is_multiple_of(2) {
                    return Err(blame.invalid(
                        "evolution.population",
                        format!(
                            "openai-es evaluates antithetic pairs: the population must be even, got {}",
                            e.population
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A validated configuration: what runs, evaluations and studies are built from.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The configuration it came from (resolved: every key).
    pub config: Config,
    /// The validated world.
    pub world: WorldConfig,
    /// Controller layout.
    pub layout: evo::Layout,
    /// EA parameters.
    pub ea: evo::EaParams,
    /// `controller.kind = "arbitrated"`: the subtask controllers, loaded from
    /// `controller.dropper` and `controller.collector` (`None` for other kinds).
    pub subtasks: Option<crate::subtasks::Loaded>,
}

impl Setup {
    /// The study's defaults.
    pub fn spec_default() -> Setup {
        Config::default()
            .validate("defaults", None)
            .expect("defaults are valid")
    }

    /// What builds the evolved controller from a genome (with the subtask controllers
    /// of an `arbitrated` kind).
    pub fn controller(&self) -> evo::Controller {
        evo::Controller {
            layout: self.layout,
            subtasks: self.subtasks.as_ref().map(|s| s.nets.clone()),
        }
    }

    /// The layout lines of a genome file's header: [`evo::Layout::describe`], and for
    /// `arbitrated` the line naming the subtask controllers ([`crate::subtasks::Loaded::note`]).
    pub fn genome_layout(&self) -> String {
        match &self.subtasks {
            Some(s) => format!("{}\n{}", self.layout.describe(), s.note),
            None => self.layout.describe(),
        }
    }

    /// The level generation `generation` of an evolution is evaluated at: the kinematic
    /// level before `evolution.fidelity_switch`, [`Setup::level`] from it on (and always
    /// without a switch).
    pub fn level_at(&self, generation: usize) -> crate::level::Level {
        match self.config.evolution.fidelity_switch {
            Some(g) if generation < g => crate::level::Level::Kinematic,
            _ => self.level(),
        }
    }

    /// The fidelity level evaluations run at (`model.fidelity`, with `[dynamic]`): after
    /// evolution (post-evaluation, teams, transfer) and in evolution from
    /// `evolution.fidelity_switch` on.
    pub fn level(&self) -> crate::level::Level {
        match self.config.model.fidelity {
            crate::level::Fidelity::Kinematic => crate::level::Level::Kinematic,
            crate::level::Fidelity::Dynamic => {
                crate::level::Level::Dynamic(self.config.dynamic.clone())
            }
        }
    }
}

/// Loads a config file (or the defaults when `path` is `None`) and validates it.
pub fn load_setup(path: Option<&Path>) -> Result<Setup, ConfigFileError> {
    match path {
        None => Config::default().validate("embedded defaults", None),
        Some(p) => {
            let (cfg, text) = Config::load(p)?;
            cfg.validate(&p.display().to_string(), Some(&text))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_comments_of_the_printed_defaults() {
        for (key, unit) in [
            ("world.length", Some("m")),
            ("world.object_mass", Some("kg")),
            ("world.slide_accel", Some("m/s^2")),
            ("robot.v_max", Some("m/s")),
            ("robot.control_period", Some("s")),
            ("robot.substeps", None),
            ("world.area_codes", None),
        ] {
            assert_eq!(key_unit(key).as_deref(), unit, "{key}");
        }
    }

    #[test]
    fn embedded_default_toml_is_the_default_config_with_every_key() {
        let parsed = Config::from_toml(DEFAULT_TOML, "default.toml").unwrap();
        assert_eq!(parsed, Config::default());
        // Every key is written out: the parsed TOML tree equals the serialised defaults,
        // plus the keys a resolved configuration writes only when they differ from their
        // defaults (so folders from before those keys existed stay byte-identical).
        let mut written: toml::Value = toml::from_str(DEFAULT_TOML).unwrap();
        let full: toml::Value = toml::from_str(&Config::default().to_toml()).unwrap();
        for (section, key) in [
            ("controller", "kind"),
            ("controller", "dropper"),
            ("controller", "collector"),
            ("evolution", "team_size"),
            ("evolution", "algorithm"),
            ("evolution", "parents"),
            ("evolution", "cmaes_sigma0"),
            ("evolution", "cmaes_separable"),
            ("evolution", "cmaes_restarts"),
            ("evolution", "es_sigma"),
            ("evolution", "es_learning_rate"),
            ("evolution", "es_weight_decay"),
            ("evolution", "reevaluate"),
            ("evolution", "reevaluate_top"),
            ("posteval", "team_size"),
            ("posteval", "droppers"),
        ] {
            let t = written[section].as_table_mut().unwrap();
            assert!(t.remove(key).is_some(), "{section}.{key} is documented");
            assert!(full[section].get(key).is_none());
        }
        // Whole sections written only when not at their defaults.
        for section in ["model", "dynamic", "coevolution"] {
            let t = written.as_table_mut().unwrap();
            assert!(t.remove(section).is_some(), "[{section}] is documented");
            assert!(full.get(section).is_none());
        }
        assert_eq!(written, full);
        // Set to other values, they are written and read back.
        let mut c = Config::default();
        c.posteval.team_size = 8;
        c.posteval.droppers = crate::team::Droppers::Count(3);
        c.evolution.team_size = 2;
        let text = c.to_toml();
        assert!(
            text.contains("droppers = 3") && text.contains("team_size = 8"),
            "{text}"
        );
        assert_eq!(Config::from_toml(&text, "x").unwrap(), c);
    }

    #[test]
    fn a_value_of_the_wrong_type_names_its_key() {
        let t = "[world]\nlength = 3\n\n[evolution]\ncmaes_restarts = \"yes\"\n";
        assert_eq!(
            key_at_line(t, 5).as_deref(),
            Some("evolution.cmaes_restarts")
        );
        assert_eq!(key_at_line(t, 2).as_deref(), Some("world.length"));
        assert_eq!(key_at_line(t, 3), None);
        assert_eq!(key_at_line(t, 0), None);
        let err = Config::from_toml(t, "x.toml").unwrap_err().to_string();
        assert!(
            err.contains("line 5, column 18: evolution.cmaes_restarts: invalid type")
                && err.contains("expected a boolean"),
            "{err}"
        );
        // A key that exists with a good value is read.
        let ok = Config::from_toml("[evolution]\ncmaes_restarts = true\n", "x").unwrap();
        assert!(ok.evolution.cmaes_restarts);
        assert!(ok.to_toml().contains("cmaes_restarts = true"));
        assert!(!Config::default().to_toml().contains("cmaes_restarts"));
    }

    #[test]
    fn locate_key_finds_the_line_in_its_section() {
        let t = "[world]\nlength = 3\n\n[robot]\nradius = 0.2\nv_max=1\n";
        assert_eq!(locate_key(t, "robot.v_max"), Some(6));
        assert_eq!(locate_key(t, "world.length"), Some(2));
        assert_eq!(locate_key(t, "robot.length"), None);
    }
}
