//! `atta fidelity`: what each modelling choice does (docs/fidelity.md). For each fidelity
//! level and each structural setting at a second value (docs/model.md, "Structural
//! rules"), (a) how many random genomes score without evolution and (b) from which
//! generation the mean best fitness of short evolutions stays above zero, per behaviour;
//! plus (c) a default study's transfer gaps (read from an `atta transfer` folder) and
//! (d) the CPU cost of an episode per level.
//!
//! Units: one per (level, setting) for the random genomes (`random/LEVEL-SETTING.csv`, its
//! CPU cost beside it in `.cost.json`), and ordinary run folders for the evolutions
//! (`evolution/LEVEL-SETTING/BEHAVIOUR/run-K`, resumed as any study's runs). Every file is
//! written atomically under the folder's lock, so a stopped command resumes where it was;
//! the tables and the page are built from the unit files, so they are the same bytes for
//! any thread count and whether resumed or not (apart from the cost section, a
//! measurement). Never draws progress bars (reports through [`Progress`]); never reads a
//! clock (the caller passes the CPU-time reading).

use std::path::{Path, PathBuf};

use evo::seed::{self, Purpose};
use evo::Genome;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::Role;

use super::{Progress, RunJob, StudyError};
use crate::behaviour::role_index;
use crate::config::{Config, Setup};
use crate::files;
use crate::level::Fidelity;
use crate::overrides::Grid;
use crate::run::RunSpec;

/// File name of the command's manifest.
pub const MANIFEST: &str = "fidelity.json";

/// The structural settings at their second values (key, value), in page order; the
/// default (no override) comes first.
pub const SETTINGS: [(&str, &str); 6] = [
    ("robot.wall_friction", "1"),
    ("robot.slope_effect", "1"),
    ("world.object_inertia", "1"),
    ("sensors.light_noise_deg", "20"),
    ("sensors.light_occlusion", "true"),
    ("robot.grasp_half_angle_deg", "30"),
];

/// Whether setting `key` is a rule the dynamic level shares (the others are physics
/// there, their keys ignored: docs/model.md, "Structural rules at the dynamic level").
pub fn shared_at_dynamic(key: &str) -> bool {
    matches!(
        key,
        "sensors.light_noise_deg" | "sensors.light_occlusion" | "robot.grasp_half_angle_deg"
    )
}

/// What the command measures and how much.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Master seed (genomes, trial conditions, evolutions).
    pub seed: u64,
    /// Random genomes N (genes uniform in ±`evolution.init_range`).
    pub genomes: usize,
    /// Trials per random genome T.
    pub trials: usize,
    /// Evolution runs per behaviour R.
    pub runs: usize,
    /// Generation cap of the evolutions.
    pub generations: usize,
    /// Population of the evolutions.
    pub population: usize,
    /// Evolve at the dynamic level too (the default setting only).
    pub dynamic_evolution: bool,
}

/// A (level, setting) cell: `setting` is `None` for the default, else an index into
/// [`SETTINGS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cell {
    /// The level.
    pub level: Fidelity,
    /// The setting.
    pub setting: Option<usize>,
}

impl Cell {
    /// `default` or `key=value`.
    pub fn setting_name(self) -> String {
        match self.setting {
            None => "default".into(),
            Some(i) => format!("{}={}", SETTINGS[i].0, SETTINGS[i].1),
        }
    }

    /// File-name stem: `kinematic-default`, `dynamic-robot.grasp_half_angle_deg=30`.
    pub fn stem(self) -> String {
        format!("{}-{}", self.level, self.setting_name())
    }

    /// The cell's setup: `base` at this level with this setting.
    pub fn setup(self, base: &Config) -> Result<Setup, StudyError> {
        let mut flags = vec![format!("model.fidelity={}", self.level)];
        if let Some(i) = self.setting {
            flags.push(format!("{}={}", SETTINGS[i].0, SETTINGS[i].1));
        }
        let grid = Grid::parse(&flags).map_err(|e| StudyError::Invalid(e.to_string()))?;
        grid.setup(base, &grid.cells()[0])
            .map_err(|e| StudyError::Invalid(e.to_string()))
    }
}

/// The cells of the random-genome measurement: every setting at the kinematic level, the
/// default and the shared rules at the dynamic level.
pub fn cells() -> Vec<Cell> {
    let mut v = vec![Cell {
        level: Fidelity::Kinematic,
        setting: None,
    }];
    v.extend((0..SETTINGS.len()).map(|i| Cell {
        level: Fidelity::Kinematic,
        setting: Some(i),
    }));
    v.push(Cell {
        level: Fidelity::Dynamic,
        setting: None,
    });
    v.extend(
        (0..SETTINGS.len())
            .filter(|&i| shared_at_dynamic(SETTINGS[i].0))
            .map(|i| Cell {
                level: Fidelity::Dynamic,
                setting: Some(i),
            }),
    );
    v
}

/// The cells evolved: every kinematic cell, and the dynamic default with
/// [`Plan::dynamic_evolution`].
pub fn evolution_cells(plan: &Plan) -> Vec<Cell> {
    cells()
        .into_iter()
        .filter(|c| {
            c.level == Fidelity::Kinematic || (plan.dynamic_evolution && c.setting.is_none())
        })
        .collect()
}

/// The N random genomes (the same for every cell): genes uniform in ±`init_range`.
pub fn random_genomes(plan: &Plan, setup: &Setup) -> Vec<Genome> {
    let mut rng = seed::rng(plan.seed, Purpose::Init, &[u64::MAX, 21]);
    let len = setup.layout.genome_len();
    (0..plan.genomes)
        .map(|_| evo::ea::uniform_genome(setup.ea.init_range, len, &mut rng))
        .collect()
}

/// Scores of the random genomes in one cell: `scores[b][g][t]`, behaviours in
/// [`Role::ALL`] order. Trial t's start conditions depend only on (seed, behaviour, t),
/// so every genome and every cell faces the same trials; the noise on (genome, t) too.
pub fn random_scores(
    plan: &Plan,
    setup: &Setup,
    genomes: &[Genome],
    tick: &(dyn Fn() + Sync),
) -> Vec<Vec<Vec<f64>>> {
    Role::ALL
        .iter()
        .map(|&role| {
            let b = setup.behaviour(role);
            let controller = setup.controller();
            let r = role_index(role);
            let pairs: Vec<(usize, usize)> = (0..genomes.len())
                .flat_map(|g| (0..plan.trials).map(move |t| (g, t)))
                .collect();
            let flat: Vec<f64> = pairs
                .par_iter()
                .map(|&(g, t)| {
                    let c = seed::derive(plan.seed, Purpose::Conditions, &[r, u64::MAX, t as u64]);
                    let n = seed::derive(
                        plan.seed,
                        Purpose::Noise,
                        &[r, u64::MAX, g as u64, t as u64],
                    );
                    let s = b
                        .evaluate(&setup.world, &controller, &genomes[g], c, n)
                        .unwrap_or(0.0);
                    tick();
                    s
                })
                .collect();
            flat.chunks(plan.trials.max(1))
                .map(<[f64]>::to_vec)
                .collect()
        })
        .collect()
}

/// Scoring shares of one behaviour in one cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shares {
    /// Trials (of N × T) with a score > 0.
    pub trials_scoring: usize,
    /// Genomes (of N) with a score > 0 in at least one trial.
    pub genomes_scoring: usize,
}

/// [`Shares`] of `scores[g][t]`.
pub fn shares(scores: &[Vec<f64>]) -> Shares {
    Shares {
        trials_scoring: scores.iter().flatten().filter(|&&s| s > 0.0).count(),
        genomes_scoring: scores.iter().filter(|g| g.iter().any(|&s| s > 0.0)).count(),
    }
}

/// The CPU cost of a cell's random-genome episodes (a measurement: not deterministic).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// Episodes run.
    pub episodes: usize,
    /// Simulated robot-seconds of those episodes.
    pub sim_seconds: f64,
    /// CPU seconds (all threads) they took.
    pub cpu_s: f64,
}

impl Cost {
    /// `episodes_per_behaviour` episodes of each behaviour of `setup` (each at its own
    /// `eval_time`) that took `cpu_s` CPU seconds.
    fn measured(setup: &Setup, episodes_per_behaviour: usize, cpu_s: f64) -> Cost {
        let eval_times: f64 = Role::ALL
            .iter()
            .map(|&r| setup.behaviour(r).params.eval_time)
            .sum();
        Cost {
            episodes: Role::ALL.len() * episodes_per_behaviour,
            sim_seconds: episodes_per_behaviour as f64 * eval_times,
            cpu_s,
        }
    }
}

/// One row of `random.csv` per (cell, behaviour, genome, trial) is too much for a page;
/// the unit file holds the scores per genome and trial, one line per (behaviour, genome).
fn random_csv(scores: &[Vec<Vec<f64>>]) -> String {
    let mut s = String::from("behaviour,genome,scores\n");
    for (b, per_genome) in scores.iter().enumerate() {
        for (g, t) in per_genome.iter().enumerate() {
            let v: Vec<String> = t.iter().map(|x| x.to_string()).collect();
            s.push_str(&format!("{},{g},{}\n", Role::ALL[b].name(), v.join(" ")));
        }
    }
    s
}

fn parse_random_csv(
    path: &Path,
    text: &str,
    plan: &Plan,
) -> Result<Vec<Vec<Vec<f64>>>, StudyError> {
    let bad = || {
        StudyError::BadResult(
            path.into(),
            "not the random-genome scores of this plan; delete it to recompute it".into(),
        )
    };
    let mut out = vec![Vec::new(); Role::ALL.len()];
    for line in text.lines().skip(1) {
        let mut f = line.split(',');
        let (Some(b), Some(_), Some(v)) = (f.next(), f.next(), f.next()) else {
            return Err(bad());
        };
        let b = Role::ALL
            .iter()
            .position(|r| r.name() == b)
            .ok_or_else(bad)?;
        let t: Vec<f64> = v
            .split(' ')
            .map(|x| x.parse::<f64>().map_err(|_| bad()))
            .collect::<Result<_, _>>()?;
        if t.len() != plan.trials {
            return Err(bad());
        }
        out[b].push(t);
    }
    if out.iter().any(|g| g.len() != plan.genomes) {
        return Err(bad());
    }
    Ok(out)
}

/// The evolution run folder of run `k` of `role` in `cell`.
pub fn run_dir(out: &Path, cell: Cell, role: Role, k: u64) -> PathBuf {
    out.join("evolution")
        .join(cell.stem())
        .join(role.name())
        .join(format!("run-{k}"))
}

/// First generation g such that the mean best fitness over runs is > 0 at g and at every
/// later generation of `mean_best`; `None` if there is none.
pub fn first_scoring_generation(mean_best: &[f64]) -> Option<usize> {
    let mut first = None;
    for (g, &m) in mean_best.iter().enumerate() {
        if m > 0.0 {
            first.get_or_insert(g);
        } else {
            first = None;
        }
    }
    first
}

/// One behaviour's evolutions in one cell: the mean best fitness per generation and the
/// first generation from which it stays above zero.
pub type Curve = (Vec<f64>, Option<usize>);

/// A line of transfer's summary with the study it names (`Study `PATH`, …`) named by
/// its folder's name only: the page is read on other machines than the one that made it.
fn study_by_name(line: &str) -> String {
    let Some(rest) = line.strip_prefix("Study `") else {
        return line.to_string();
    };
    let Some((path, tail)) = rest.split_once('`') else {
        return line.to_string();
    };
    let name = Path::new(path)
        .file_name()
        .map_or_else(|| path.to_string(), |n| n.to_string_lossy().into_owned());
    format!("Study `{name}`{tail}")
}

/// How [`run`] runs: an `atta transfer` folder of a default study (its summary goes on
/// the page), the process's CPU-time reading (for the cost) and the worker threads.
pub struct Inputs<'a> {
    /// The transfer folder, if any.
    pub transfer: Option<&'a Path>,
    /// Reads the process's CPU time, s.
    pub cpu_s: &'a dyn Fn() -> f64,
    /// Worker threads (0 = all cores).
    pub threads: usize,
}

/// Everything the page shows, from the unit files.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Results {
    /// The plan.
    pub plan: Plan,
    /// Per random-genome cell: its stem, level, setting and shares per behaviour.
    pub random: Vec<(String, Fidelity, String, Vec<Shares>)>,
    /// Per evolved cell: stem, level, setting, per behaviour the mean best fitness per
    /// generation and the first generation it stays above zero.
    pub evolution: Vec<(String, Fidelity, String, Vec<Curve>)>,
    /// Per level: the summed cost of its random-genome cells.
    pub cost: Vec<(Fidelity, Cost)>,
    /// Per evolved cell (its level): the CPU cost of its evolutions, where measured.
    pub evolution_cost: Vec<(Fidelity, Cost)>,
    /// `summary.md` of the transfer folder, if one was given.
    pub transfer: Option<(String, String)>,
}

/// Runs (or resumes) the measurement into `out`.
pub fn run(
    plan: &Plan,
    base: &Config,
    out: &Path,
    resume: bool,
    inputs: &Inputs,
    progress: &dyn Progress,
) -> Result<Results, StudyError> {
    let (transfer, cpu_s, threads) = (inputs.transfer, inputs.cpu_s, inputs.threads);
    if plan.genomes == 0 || plan.trials == 0 || plan.runs == 0 || plan.generations == 0 {
        return Err(StudyError::Invalid(
            "--genomes, --trials, --runs and --generations must be ≥ 1".into(),
        ));
    }
    if plan.population < 2 {
        return Err(StudyError::Invalid("--population must be ≥ 2".into()));
    }
    // Every cell's configuration is valid before anything runs.
    let all: Vec<(Cell, Setup)> = cells()
        .into_iter()
        .map(|c| c.setup(base).map(|s| (c, s)))
        .collect::<Result<_, _>>()?;
    let transfer_md = match transfer {
        Some(dir) => {
            let p = dir.join("summary.md");
            let text = std::fs::read_to_string(&p).map_err(|e| {
                StudyError::BadResult(p.clone(), format!("{e} (give an `atta transfer` folder)"))
            })?;
            Some((dir.display().to_string(), text))
        }
        None => None,
    };
    std::fs::create_dir_all(out).map_err(|e| files::FileError::new("cannot create", out, e))?;
    let _lock = files::FolderLock::acquire(out)?;
    let plan_json = serde_json::to_string_pretty(plan).expect("plan serialises") + "\n";
    let manifest = out.join(MANIFEST);
    let config_text = base.to_toml();
    if manifest.is_file() {
        if !resume {
            return Err(StudyError::NotEmpty(out.into()));
        }
        let found = std::fs::read_to_string(&manifest).unwrap_or_default();
        if found != plan_json {
            return Err(StudyError::Mismatch(out.into(), "fidelity.json (the plan)"));
        }
        let found = std::fs::read_to_string(out.join("config.toml")).unwrap_or_default();
        if found != config_text {
            return Err(StudyError::Mismatch(out.into(), "config.toml"));
        }
    } else {
        let busy = files::entries(out)
            .iter()
            .any(|n| !n.starts_with('.') && !files::is_temp_name(n));
        if busy {
            return Err(StudyError::NotEmpty(out.into()));
        }
        files::write_atomic(&out.join("config.toml"), config_text.as_bytes())?;
        files::write_atomic(&manifest, plan_json.as_bytes())?;
    }
    let evolved: Vec<(Cell, Setup, Vec<RunJob>)> = evolution_cells(plan)
        .into_iter()
        .map(|cell| evolution_jobs(out, plan, &all, cell))
        .collect::<Result<_, _>>()?;
    // A random-genome episode counts its cell's mean evaluation time, an evolution its
    // runs' units (evaluations × evaluation time, re-evaluations included).
    let random_units =
        |s: &Setup| (Role::ALL.len() * plan.genomes * plan.trials) as u64 * episode_weight(s);
    let total: u64 = all.iter().map(|(_, s)| random_units(s)).sum::<u64>()
        + evolved
            .iter()
            .map(|(_, _, jobs)| super::evolution_units(jobs))
            .sum::<u64>();
    progress.total(total);
    let genomes = random_genomes(plan, &all[0].1);
    let mut results = Results {
        plan: plan.clone(),
        random: Vec::new(),
        evolution: Vec::new(),
        cost: Vec::new(),
        evolution_cost: Vec::new(),
        transfer: transfer_md,
    };
    let mut costs: Vec<(Fidelity, Cost)> = Vec::new();
    for (k, (cell, setup)) in all.iter().enumerate() {
        progress.message(&format!("random genomes {}/{}", k + 1, all.len()));
        let path = out.join("random").join(format!("{}.csv", cell.stem()));
        let cost_path = out
            .join("random")
            .join(format!("{}.cost.json", cell.stem()));
        let scores = if path.is_file() {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| files::FileError::new("cannot read", &path, e))?;
            progress.skip(random_units(setup));
            parse_random_csv(&path, &text, plan)?
        } else {
            progress.phase(
                &format!("random genomes, {}", cell.stem()),
                "episodes",
                (Role::ALL.len() * plan.genomes * plan.trials) as u64,
                episode_weight(setup),
                0,
            );
            let c0 = cpu_s();
            let tick = || progress.advance(1);
            let s = random_scores(plan, setup, &genomes, &tick);
            let cost = Cost::measured(setup, plan.genomes * plan.trials, cpu_s() - c0);
            files::write_atomic(&cost_path, &files::pretty_json(&cost))?;
            files::write_atomic(&path, random_csv(&s).as_bytes())?;
            s
        };
        if let Ok(text) = std::fs::read_to_string(&cost_path) {
            if let Ok(c) = serde_json::from_str::<Cost>(&text) {
                match costs.iter_mut().find(|(l, _)| *l == cell.level) {
                    Some((_, t)) => {
                        t.episodes += c.episodes;
                        t.sim_seconds += c.sim_seconds;
                        t.cpu_s += c.cpu_s;
                    }
                    None => costs.push((cell.level, c)),
                }
            }
        }
        results.random.push((
            cell.stem(),
            cell.level,
            cell.setting_name(),
            scores.iter().map(|s| shares(s)).collect(),
        ));
    }
    results.cost = costs;
    // Evolutions: ordinary runs, resumed as a study's.
    for (k, (cell, setup, jobs)) in evolved.iter().enumerate() {
        progress.message(&format!("evolution {}/{}", k + 1, evolved.len()));
        let cost_path = out
            .join("evolution")
            .join(format!("{}.cost.json", cell.stem()));
        let started_done = jobs
            .iter()
            .all(|j| crate::run::is_complete(&j.dir, &j.setup));
        let c0 = cpu_s();
        super::evolve_runs(jobs, &mut super::LocalEvaluators { threads }, progress)?;
        if !started_done {
            // Measured by the invocation that evolved them (runs resumed from an earlier
            // invocation count only what this one did).
            let per_behaviour =
                plan.runs * plan.generations * setup.ea.evaluations_per_generation();
            let cost = Cost::measured(setup, per_behaviour, cpu_s() - c0);
            files::write_atomic(&cost_path, &files::pretty_json(&cost))?;
        }
        if let Some(c) = std::fs::read_to_string(&cost_path)
            .ok()
            .and_then(|t| serde_json::from_str::<Cost>(&t).ok())
        {
            results.evolution_cost.push((cell.level, c));
        }
        let mut per_behaviour = Vec::new();
        for &role in &Role::ALL {
            let mut mean = vec![0.0; plan.generations];
            for run in 1..=plan.runs as u64 {
                let spec = RunSpec::new(role, run, plan.seed);
                let f = crate::run::verify(&run_dir(out, *cell, role, run), setup, &spec)?;
                for (m, h) in mean.iter_mut().zip(&f.history) {
                    *m += h.best / plan.runs as f64;
                }
            }
            let first = first_scoring_generation(&mean);
            per_behaviour.push((mean, first));
        }
        results
            .evolution
            .push((cell.stem(), cell.level, cell.setting_name(), per_behaviour));
    }
    write_tables(out, &results)?;
    Ok(results)
}

/// Progress units of one random-genome episode of `setup`: the mean evaluation time of
/// its behaviours (whole seconds, at least 1).
fn episode_weight(setup: &Setup) -> u64 {
    let sum: f64 = Role::ALL
        .iter()
        .map(|&r| setup.behaviour(r).params.eval_time)
        .sum();
    ((sum / Role::ALL.len() as f64) as u64).max(1)
}

/// The evolution setup of `cell` (the cell's, at the plan's population and generations)
/// and its runs, one per behaviour and run.
fn evolution_jobs(
    out: &Path,
    plan: &Plan,
    all: &[(Cell, Setup)],
    cell: Cell,
) -> Result<(Cell, Setup, Vec<RunJob>), StudyError> {
    let mut setup = all
        .iter()
        .find(|(c, _)| *c == cell)
        .map(|(_, s)| s.clone())
        .expect("evolved cells are cells");
    setup.config.evolution.generations = plan.generations;
    setup.config.evolution.population = plan.population;
    setup.config.evolution.elitism = setup.config.evolution.elitism.min(plan.population - 1);
    setup.config.evolution.tournament_size =
        setup.config.evolution.tournament_size.min(plan.population);
    let setup = setup
        .config
        .validate(&format!("{} evolution", cell.stem()), None)?;
    let jobs = Role::ALL
        .iter()
        .flat_map(|&role| {
            let setup = &setup;
            (1..=plan.runs as u64).map(move |run| RunJob {
                spec: RunSpec::new(role, run, plan.seed),
                dir: run_dir(out, cell, role, run),
                setup: setup.clone(),
            })
        })
        .collect();
    Ok((cell, setup, jobs))
}

/// `random.csv` and `evolution.csv` (deterministic) and `cost.csv` (a measurement).
fn write_tables(out: &Path, r: &Results) -> Result<(), StudyError> {
    let n = r.plan.genomes;
    let t = r.plan.trials;
    let mut s = String::from(
        "level,setting,behaviour,genomes,trials,trials_scoring,trial_fraction,genomes_scoring,genome_fraction\n",
    );
    for (_, level, setting, shares) in &r.random {
        for (b, sh) in shares.iter().enumerate() {
            s.push_str(&format!(
                "{level},{setting},{},{n},{t},{},{},{},{}\n",
                Role::ALL[b],
                sh.trials_scoring,
                sh.trials_scoring as f64 / (n * t) as f64,
                sh.genomes_scoring,
                sh.genomes_scoring as f64 / n as f64
            ));
        }
    }
    files::write_atomic(&out.join("random.csv"), s.as_bytes())?;
    let mut s = String::from("level,setting,behaviour,generation,mean_best\n");
    for (_, level, setting, per) in &r.evolution {
        for (b, (mean, _)) in per.iter().enumerate() {
            for (g, m) in mean.iter().enumerate() {
                s.push_str(&format!("{level},{setting},{},{g},{m}\n", Role::ALL[b]));
            }
        }
    }
    files::write_atomic(&out.join("evolution.csv"), s.as_bytes())?;
    let mut s =
        String::from("level,episodes,sim_seconds,cpu_s,cpu_s_per_episode,realtime_factor_cpu\n");
    for (level, c) in &r.cost {
        s.push_str(&format!(
            "{level},{},{},{:.3},{:.6},{:.0}\n",
            c.episodes,
            c.sim_seconds,
            c.cpu_s,
            c.cpu_s / c.episodes.max(1) as f64,
            c.sim_seconds / c.cpu_s.max(1e-9)
        ));
    }
    files::write_atomic(&out.join("cost.csv"), s.as_bytes())?;
    Ok(())
}

/// Heading of the page's cost section (a measurement; everything above it is the same
/// bytes for any thread count).
pub const COST_HEADING: &str = "## Cost per level";

/// The page `fidelity.md`: `command` is the command line that made it, `machine` and
/// `date` say where and when the cost was measured.
pub fn page(r: &Results, command: &str, machine: &str, date: &str) -> String {
    let p = &r.plan;
    let mut s = String::new();
    s.push_str("# What each modelling choice does\n\n");
    s.push_str(&format!(
        "Generated by `{command}` (see \"How this page is made\" at the end), not written by hand. \
         The default model is the one docs/model.md describes; the settings below are its \
         structural rules at a second value (docs/model.md, \"Structural rules\"), one at a \
         time. Nothing here is tuned to a target: the page states what each choice does.\n\n"
    ));
    s.push_str("Settings (second values): ");
    let names: Vec<String> = SETTINGS
        .iter()
        .map(|(k, v)| format!("`{k} = {v}`"))
        .collect();
    s.push_str(&names.join(", "));
    s.push_str(". At the dynamic level only the shared rules are varied (grasp cone, light noise, light occlusion): wall friction, object mass and the slope are physics there and their keys are ignored (docs/model.md, \"Structural rules at the dynamic level\").\n\n");
    s.push_str("## Random genomes that score\n\n");
    s.push_str(&format!(
        "N = {} random genomes (genes uniform in ±0.5, the same genomes for every row), T = {} \
         trials each (trial t has the same start conditions for every genome and row), at the \
         behaviours' evolution setups (docs/model.md). A trial scores when it ends with at \
         least one object in the fitness area; a genome scores when one of its trials does. \
         Percentages of N × T trials and of N genomes.\n\n",
        p.genomes, p.trials
    ));
    s.push_str("| level | setting | generalist trials | generalist genomes | dropper trials | dropper genomes | collector trials | collector genomes |\n|---|---|---|---|---|---|---|---|\n");
    for (_, level, setting, shares) in &r.random {
        s.push_str(&format!("| {level} | `{setting}` |"));
        for sh in shares {
            s.push_str(&format!(
                " {:.1} % | {:.1} % |",
                100.0 * sh.trials_scoring as f64 / (p.genomes * p.trials) as f64,
                100.0 * sh.genomes_scoring as f64 / p.genomes as f64
            ));
        }
        s.push('\n');
    }
    s.push_str("\n## First generation that scores\n\n");
    s.push_str(&format!(
        "{} runs per behaviour and row, population {}, at most {} generations (the EA of \
         docs/model.md with these two numbers changed). The entry is the first generation \
         from which the mean over runs of the generation's best fitness stays above zero up \
         to the cap; \"not within {}\" when it never does (or drops back to zero at the \
         end). {}\n\n",
        p.runs,
        p.population,
        p.generations,
        p.generations,
        if p.dynamic_evolution {
            "Evolved: every kinematic row, and the default at the dynamic level."
        } else {
            "Evolved: the kinematic rows only."
        }
    ));
    s.push_str("| level | setting | generalist | dropper | collector | mean best at the cap (G / D / C) |\n|---|---|---|---|---|---|\n");
    for (_, level, setting, per) in &r.evolution {
        s.push_str(&format!("| {level} | `{setting}` |"));
        for (_, first) in per {
            match first {
                Some(g) => s.push_str(&format!(" {g} |")),
                None => s.push_str(&format!(" not within {} |", p.generations)),
            }
        }
        let last: Vec<String> = per
            .iter()
            .map(|(m, _)| format!("{:.2}", m.last().copied().unwrap_or(0.0)))
            .collect();
        s.push_str(&format!(" {} |\n", last.join(" / ")));
    }
    s.push_str("\n## Transfer gaps of the default study\n\n");
    match &r.transfer {
        Some((dir, md)) => {
            s.push_str(&format!(
                "From `atta transfer` on a default `atta reproduce` study (folder `{dir}` when this page was made), as it reports them:\n\n"
            ));
            for line in md.lines() {
                if let Some(rest) = line.strip_prefix("# ") {
                    s.push_str(&format!("### {rest}\n"));
                } else {
                    s.push_str(&study_by_name(line));
                    s.push('\n');
                }
            }
            s.push('\n');
        }
        None => s.push_str("Not measured in this run (no `--transfer` folder was given).\n\n"),
    }
    s.push_str(COST_HEADING);
    s.push_str("\n\n");
    s.push_str(&format!(
        "CPU time of the random-genome episodes above (all three behaviours; the process's \
         user + system time over its threads), {machine}, {date}. A measurement: it varies \
         with the machine and its load, unlike everything above.\n\n"
    ));
    s.push_str("| level | episodes | simulated s | CPU s | CPU ms per episode | real-time factor per CPU s |\n|---|---|---|---|---|---|\n");
    for (level, c) in &r.cost {
        s.push_str(&format!(
            "| {level} | {} | {:.0} | {:.1} | {:.2} | {:.0}× |\n",
            c.episodes,
            c.sim_seconds,
            c.cpu_s,
            1e3 * c.cpu_s / c.episodes.max(1) as f64,
            c.sim_seconds / c.cpu_s.max(1e-9)
        ));
    }
    let random_cpu: f64 = r.cost.iter().map(|(_, c)| c.cpu_s).sum();
    let evolution_cpu: f64 = r.evolution_cost.iter().map(|(_, c)| c.cpu_s).sum();
    s.push_str("\n## How this page is made\n\n");
    s.push_str(&format!(
        "1. `atta reproduce --out default-study` (the default study) and `atta transfer --study \
         default-study --out default-transfer` (its champions and teams at the dynamic level);\n\
         2. `{command}` — N = {}, T = {}, {} runs × at most {} generations × population {} \
         (`--genomes`, `--trials`, `--runs`, `--cap`, `--evolution-population`; `--quick` is a \
         tiny check of everything), into a folder of `random.csv` (shares per level, setting \
         and behaviour), `evolution.csv` (mean best fitness per generation), `cost.csv`, the \
         unit files and the evolutions' run folders; `--resume` continues a stopped run;\n\
         3. the folder's `fidelity.md` copied to docs/fidelity.md (or `--markdown PATH`).\n\n\
         Cost of step 2 as measured by its units: random genomes {random_cpu:.0} CPU-s, \
         evolutions {evolution_cpu:.0} CPU-s (by the invocations that ran them), \
         {:.0} CPU-s in all.\n",
        p.genomes,
        p.trials,
        p.runs,
        p.generations,
        p.population,
        random_cpu + evolution_cpu
    ));
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_embedded_transfer_summary_names_the_study_by_its_folder_name() {
        assert_eq!(
            super::study_by_name("Study `/work/x/default-study`, 10 trials per item."),
            "Study `default-study`, 10 trials per item."
        );
        assert_eq!(super::study_by_name("Study `s`, 3"), "Study `s`, 3");
        assert_eq!(super::study_by_name("| a | b |"), "| a | b |");
    }

    use super::*;

    #[test]
    fn the_first_scoring_generation_is_where_the_mean_stays_above_zero() {
        assert_eq!(
            first_scoring_generation(&[0.0, 0.5, 0.0, 0.2, 1.0]),
            Some(3)
        );
        assert_eq!(first_scoring_generation(&[0.1, 0.2]), Some(0));
        assert_eq!(first_scoring_generation(&[0.0, 0.0]), None);
        // Dropping back to zero at the cap: never stays above zero.
        assert_eq!(first_scoring_generation(&[0.0, 1.0, 0.0]), None);
        assert_eq!(first_scoring_generation(&[]), None);
    }

    #[test]
    fn cells_vary_every_setting_kinematically_and_the_shared_rules_dynamically() {
        let c = cells();
        assert_eq!(c.len(), 1 + SETTINGS.len() + 1 + 3);
        assert_eq!(c[0].stem(), "kinematic-default");
        let dynamic: Vec<String> = c
            .iter()
            .filter(|c| c.level == Fidelity::Dynamic)
            .map(|c| c.setting_name())
            .collect();
        assert_eq!(
            dynamic,
            [
                "default",
                "sensors.light_noise_deg=20",
                "sensors.light_occlusion=true",
                "robot.grasp_half_angle_deg=30"
            ]
        );
        // Each cell's setup has its setting and level, and nothing else changed.
        let base = Config::default();
        for cell in c {
            let s = cell.setup(&base).unwrap();
            assert_eq!(s.config.model.fidelity, cell.level);
            let diffs = crate::config::differences(&base, &s.config);
            let want =
                usize::from(cell.level == Fidelity::Dynamic) + usize::from(cell.setting.is_some());
            assert_eq!(diffs.len(), want, "{}: {diffs:?}", cell.stem());
        }
        // The random genomes are the plan's, within ±init_range.
        let plan = Plan {
            seed: 1,
            genomes: 3,
            trials: 1,
            runs: 1,
            generations: 1,
            population: 2,
            dynamic_evolution: false,
        };
        let s = Setup::spec_default();
        let g = random_genomes(&plan, &s);
        assert_eq!(g, random_genomes(&plan, &s));
        assert_eq!(g.len(), 3);
        assert!(g.iter().flat_map(|g| &g.0).all(|x| x.abs() <= 0.5));
        assert_eq!(evolution_cells(&plan).len(), 1 + SETTINGS.len());
    }
}
