//! `atta._atta`: the native half of the Python package — a thin shell over the Rust crates.
//!
//! It converts between Python/NumPy values and `experiment`'s types and releases the GIL
//! around simulation; every model, seeding and protocol rule lives in `experiment`
//! (`env`, `post_eval`, `study`, `frame`). The Gymnasium/PettingZoo classes are written in
//! Python on top of these (`atta/__init__.py`).

use std::path::PathBuf;

use evo::Genome;
use experiment::env::{BatchOutput, Episode, EpisodeBatch};
use experiment::team::{Composition, Term};
use experiment::{post_eval, study, Setup};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim::{Role, N_INPUTS};

/// Loads the configuration file at `config`, or the embedded defaults.
fn setup(config: Option<PathBuf>) -> PyResult<Setup> {
    experiment::load_setup(config.as_deref()).map_err(|e| PyValueError::new_err(format!("{e:#}")))
}

fn role(name: &str) -> PyResult<Role> {
    Role::ALL
        .into_iter()
        .find(|r| r.name() == name)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown behaviour {name:?}: expected \"generalist\", \"dropper\" or \"collector\""
            ))
        })
}

/// A team kind in team notation (`G`, `Gx4`, `D+C`, `Dx3+Cx5`; post-evaluation names such
/// as `G1x4` or `D2+C1` are accepted, their run numbers do not matter without genomes) or
/// a list of role names (one per robot), checked to fit its start areas.
fn team_roles(
    setup: &Setup,
    name: Option<&str>,
    roles: Option<Vec<String>>,
) -> PyResult<Composition> {
    let comp = match roles {
        Some(list) => {
            if list.is_empty() {
                return Err(PyValueError::new_err(
                    "a team needs at least one role (robot order: nest robots first)",
                ));
            }
            let terms = list
                .iter()
                .map(|r| {
                    Ok(Term {
                        role: role(r)?,
                        run: None,
                        count: 1,
                        coevolved: false,
                    })
                })
                .collect::<PyResult<Vec<Term>>>()?;
            Composition::from_terms(terms)
        }
        None => Composition::parse(name.unwrap_or("G")).map_err(|e| {
            PyValueError::new_err(format!(
                "unknown team: {e} (team notation: \"G\", \"Gx4\", \"D+C\", \"Dx3+Cx5\", or a list of role names)"
            ))
        })?,
    };
    let starts = post_eval::member_starts(&comp.members());
    let p = &setup.config.posteval;
    post_eval::check_capacity(&setup.world, p.objects, &starts, p.trials)
        .map_err(|e| PyValueError::new_err(format!("team {}: {e}", comp.name())))?;
    Ok(comp)
}

fn episode(setup: &Setup, behaviour: Option<&str>, team: Option<Composition>) -> PyResult<Episode> {
    match (behaviour, team) {
        (Some(b), None) => Ok(Episode::behaviour(setup, role(b)?)),
        (None, Some(t)) => Ok(Episode::team(setup, &t)),
        _ => Err(PyValueError::new_err("give either a behaviour or a team")),
    }
}

fn placement_error(e: sim::PlacementError) -> PyErr {
    PyRuntimeError::new_err(format!("start placement failed: {e}"))
}

fn thread_pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        b = b.num_threads(t);
    }
    b.build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start threads: {e}")))
}

/// One episode at a time of a behaviour or a team, stepped from Python.
#[pyclass(module = "atta._atta")]
struct Env {
    episode: Episode,
    obs: Vec<f64>,
    started: bool,
}

fn not_started() -> PyErr {
    PyRuntimeError::new_err("call reset() before step()")
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (behaviour=None, team=None, roles=None, config=None))]
    fn new(
        behaviour: Option<&str>,
        team: Option<&str>,
        roles: Option<Vec<String>>,
        config: Option<PathBuf>,
    ) -> PyResult<Env> {
        let s = setup(config)?;
        let t = if team.is_some() || roles.is_some() {
            Some(team_roles(&s, team, roles)?)
        } else {
            None
        };
        let episode = episode(&s, behaviour, t)?;
        let obs = vec![0.0; episode.robots() * N_INPUTS];
        Ok(Env {
            episode,
            obs,
            started: false,
        })
    }

    /// Starts episode `episode` of master seed `seed`; returns the first observation
    /// (robots × 21).
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
        episode: u64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.episode.reset(seed, episode).map_err(placement_error)?;
        self.started = true;
        self.observation(py)
    }

    /// Advances one control step with actions (robots × 2, flattened); returns
    /// (observation, reward, truncated).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64, bool)> {
        if !self.started {
            return Err(not_started());
        }
        let a = actions.as_slice()?;
        if a.len() != self.episode.robots() * 2 {
            return Err(PyValueError::new_err(format!(
                "expected {} action values (y1, y2 per robot), got {}",
                self.episode.robots() * 2,
                a.len()
            )));
        }
        let t = self.episode.step(a);
        Ok((self.observation(py)?, t.reward, t.truncated))
    }

    /// Top-down RGB frame, `width` pixels wide (height × width × 3, uint8).
    fn render<'py>(&self, py: Python<'py>, width: u32) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let w = width.max(1);
        let h = experiment::frame::frame_height(self.episode.world(), w);
        let px = experiment::frame::rgb(self.episode.world(), w);
        PyArray1::from_vec(py, px).reshape([h as usize, w as usize, 3])
    }

    /// Role names, in robot order.
    #[getter]
    fn roles(&self) -> Vec<&'static str> {
        self.episode.roles().into_iter().map(Role::name).collect()
    }

    /// Control steps of a full episode.
    #[getter]
    fn max_steps(&self) -> u64 {
        self.episode.max_steps()
    }

    /// Control steps done in this episode.
    #[getter]
    fn steps(&self) -> u64 {
        self.episode.world().steps()
    }

    /// Objects in the score area now.
    #[getter]
    fn score(&self) -> usize {
        self.episode.score()
    }

    /// Name of the score area.
    #[getter]
    fn score_area(&self) -> &'static str {
        self.episode.score_area().name()
    }

    /// Objects per area (nest, cache, slope, source).
    #[getter]
    fn objects_per_area(&self) -> [usize; 4] {
        self.episode.world().objects_per_area()
    }

    /// Robot poses (x m, y m, θ rad), one row per robot.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = self
            .episode
            .world()
            .robots()
            .iter()
            .flat_map(|r| [r.x, r.y, r.theta])
            .collect();
        PyArray1::from_vec(py, v).reshape([self.episode.robots(), 3])
    }

    /// (master seed, episode index) of the current episode.
    #[getter]
    fn seed(&self) -> (u64, u64) {
        self.episode.seed()
    }
}

impl Env {
    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.episode.observe_into(&mut self.obs, |v| v);
        PyArray1::from_slice(py, &self.obs).reshape([self.episode.robots(), N_INPUTS])
    }
}

/// Batches smaller than this are stepped on the calling thread (handing a few worlds to a
/// thread pool costs more than stepping them).
const SERIAL_BELOW: usize = 32;

/// `n` episodes stepped together in Rust (GIL released), self-resetting.
#[pyclass(module = "atta._atta")]
struct Batch {
    batch: EpisodeBatch,
    pool: rayon::ThreadPool,
    n: usize,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rewards: Vec<f64>,
    truncated: Vec<bool>,
    started: bool,
}

#[pymethods]
impl Batch {
    #[new]
    #[pyo3(signature = (n, behaviour=None, team=None, roles=None, config=None, threads=None))]
    fn new(
        n: usize,
        behaviour: Option<&str>,
        team: Option<&str>,
        roles: Option<Vec<String>>,
        config: Option<PathBuf>,
        threads: Option<usize>,
    ) -> PyResult<Batch> {
        if n == 0 {
            return Err(PyValueError::new_err("n must be at least 1"));
        }
        let s = setup(config)?;
        let t = if team.is_some() || roles.is_some() {
            Some(team_roles(&s, team, roles)?)
        } else {
            None
        };
        let batch = EpisodeBatch::new(&episode(&s, behaviour, t)?, n);
        let ol = batch.observation_len();
        Ok(Batch {
            batch,
            pool: thread_pool(threads)?,
            n,
            obs: vec![0.0; n * ol],
            final_obs: vec![0.0; n * ol],
            rewards: vec![0.0; n],
            truncated: vec![false; n],
            started: false,
        })
    }

    /// Resets world `i` to episode 0 of master seed `seed + i`; returns the observations
    /// (n × robots·21, float32).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let Batch {
            batch, pool, obs, ..
        } = self;
        py.detach(|| pool.install(|| batch.reset(seed, obs, |v| v as f32)))
            .map_err(placement_error)?;
        self.started = true;
        self.observations(py)
    }

    /// Steps every world with its row of `actions` (n × robots·2); returns (observations,
    /// rewards, truncated, final observations or None when no world ended).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Option<Bound<'py, PyArray2<f32>>>,
    )> {
        if !self.started {
            return Err(not_started());
        }
        let al = self.batch.action_len();
        let shape = actions.shape();
        if shape != [self.n, al] {
            return Err(PyValueError::new_err(format!(
                "expected actions of shape ({}, {al}), got {shape:?}",
                self.n
            )));
        }
        let a: Vec<f64> = match actions.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => actions.as_array().iter().copied().collect(),
        };
        let Batch {
            batch,
            pool,
            obs,
            final_obs,
            rewards,
            truncated,
            ..
        } = self;
        let serial = self.n < SERIAL_BELOW || pool.current_num_threads() == 1;
        py.detach(|| {
            let out = BatchOutput {
                observations: obs,
                final_observations: final_obs,
                rewards,
                truncated,
            };
            if serial {
                batch.step_serial(&a, out, |v| v as f32)
            } else {
                pool.install(|| batch.step(&a, out, |v| v as f32))
            }
        })
        .map_err(placement_error)?;
        let fin = if self.truncated.iter().any(|&d| d) {
            let ol = self.batch.observation_len();
            Some(PyArray1::from_slice(py, &self.final_obs).reshape([self.n, ol])?)
        } else {
            None
        };
        Ok((
            self.observations(py)?,
            PyArray1::from_slice(py, &self.rewards),
            PyArray1::from_slice(py, &self.truncated),
            fin,
        ))
    }

    /// Number of worlds.
    #[getter]
    fn n(&self) -> usize {
        self.n
    }

    /// Role names, in robot order.
    #[getter]
    fn roles(&self) -> Vec<&'static str> {
        self.batch.episodes()[0]
            .roles()
            .into_iter()
            .map(Role::name)
            .collect()
    }

    /// Control steps of a full episode.
    #[getter]
    fn max_steps(&self) -> u64 {
        self.batch.episodes()[0].max_steps()
    }

    /// Threads stepping the worlds.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
}

impl Batch {
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        PyArray1::from_slice(py, &self.obs).reshape([self.n, self.batch.observation_len()])
    }
}

/// A genome's controller network (21-8-2 tanh by default), for driving the environments.
/// Row i of a batch of inputs is robot i: recurrent kinds (`controller.kind`) keep one
/// state per row across calls, from zero until `reset`.
#[pyclass(module = "atta._atta")]
struct Controller {
    net: evo::Network,
    rows: Vec<evo::Network>,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (genes, config=None))]
    fn new(genes: PyReadonlyArray1<'_, f64>, config: Option<PathBuf>) -> PyResult<Controller> {
        let s = setup(config)?;
        let len = s.layout.genome_len();
        let g = genes.as_array().to_vec();
        if g.len() != len {
            return Err(PyValueError::new_err(format!(
                "genome has {} genes; this controller ({}) needs {len}",
                g.len(),
                s.layout.describe()
            )));
        }
        let mut g = genomes_from_rows(&g, len)?;
        let net = s
            .controller()
            .network(&g.remove(0))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Controller {
            net,
            rows: Vec::new(),
        })
    }

    /// Starts every row's recurrent state from zero again.
    fn reset(&mut self) {
        self.rows.clear();
    }

    /// Outputs (y1, y2) for each row of inputs (rows × 21 → rows × 2).
    fn forward<'py>(
        &mut self,
        py: Python<'py>,
        inputs: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let layout = self.net.layout();
        let rows = inputs.shape()[0];
        if inputs.shape()[1] != layout.inputs {
            return Err(PyValueError::new_err(format!(
                "expected {} inputs per row, got {}",
                layout.inputs,
                inputs.shape()[1]
            )));
        }
        let x: Vec<f64> = inputs.as_array().iter().copied().collect();
        let mut out = vec![0.0; rows * layout.outputs];
        while self.rows.len() < rows {
            self.rows.push(self.net.clone());
        }
        for ((i, o), net) in x
            .chunks(layout.inputs)
            .zip(out.chunks_mut(layout.outputs))
            .zip(&mut self.rows)
        {
            net.forward(i, o);
        }
        PyArray1::from_vec(py, out).reshape([rows, layout.outputs])
    }
}

fn genomes_from_rows(rows: &[f64], len: usize) -> PyResult<Vec<Genome>> {
    if let Some(i) = rows.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "gene {} of genome {} is not finite ({})",
            i % len,
            i / len,
            rows[i]
        )));
    }
    Ok(rows.chunks(len).map(|c| Genome(c.to_vec())).collect())
}

/// Scores of each genome (rows of `genomes`) in `trials` selection trials of its
/// behaviour's setup, seeded as `atta evaluate` (returns genomes × trials).
#[pyfunction]
#[pyo3(signature = (genomes, behaviour, trials=None, seed=None, config=None, threads=None))]
fn evaluate_batch<'py>(
    py: Python<'py>,
    genomes: PyReadonlyArray2<'py, f64>,
    behaviour: &str,
    trials: Option<usize>,
    seed: Option<u64>,
    config: Option<PathBuf>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut s = setup(config)?;
    let r = role(behaviour)?;
    if let Some(t) = trials {
        if t == 0 {
            return Err(PyValueError::new_err("trials must be at least 1"));
        }
        s.config.posteval.selection_trials = t;
    }
    let len = s.layout.genome_len();
    let [m, cols] = [genomes.shape()[0], genomes.shape()[1]];
    if cols != len {
        return Err(PyValueError::new_err(format!(
            "genomes have {cols} genes; this controller ({}) needs {len}",
            s.layout.describe()
        )));
    }
    let rows: Vec<f64> = genomes.as_array().iter().copied().collect();
    let g = genomes_from_rows(&rows, len)?;
    let master = seed.unwrap_or(s.config.study.seed);
    let pool = thread_pool(threads)?;
    let n = s.config.posteval.selection_trials;
    let scores = py.detach(|| pool.install(|| post_eval::selection_scores(&s, r, &g, master)));
    let flat: Vec<f64> = scores.into_iter().flatten().collect();
    PyArray1::from_vec(py, flat).reshape([m, n])
}

/// Fitness of a genome's network in episode `episode` of master seed `seed` of the
/// behaviour's environment (what a `ForagingEnv` episode driven by that network returns).
#[pyfunction]
#[pyo3(signature = (genes, behaviour, seed, episode=0, config=None))]
fn evaluate_episode(
    genes: PyReadonlyArray1<'_, f64>,
    behaviour: &str,
    seed: u64,
    episode: u64,
    config: Option<PathBuf>,
) -> PyResult<f64> {
    let s = setup(config)?;
    let r = role(behaviour)?;
    let len = s.layout.genome_len();
    let g = genes.as_array().to_vec();
    if g.len() != len {
        return Err(PyValueError::new_err(format!(
            "genome has {} genes; this controller ({}) needs {len}",
            g.len(),
            s.layout.describe()
        )));
    }
    let g = genomes_from_rows(&g, len)?.remove(0);
    let (c, n) = experiment::env::behaviour_episode_seeds(seed, r, episode);
    s.behaviour(r)
        .evaluate(&s.world, &s.controller(), &g, c, n)
        .ok_or_else(|| PyRuntimeError::new_err("start placement failed"))
}

/// Genes of the configured controller.
#[pyfunction]
#[pyo3(signature = (config=None))]
fn genome_length(config: Option<PathBuf>) -> PyResult<usize> {
    Ok(setup(config)?.layout.genome_len())
}

/// Parses genome text (`origin` names it in errors) as `atta evaluate` reads a genome file.
#[pyfunction]
#[pyo3(signature = (text, origin, config=None))]
fn parse_genome(text: &str, origin: &str, config: Option<PathBuf>) -> PyResult<Vec<f64>> {
    let len = setup(config)?.layout.genome_len();
    Genome::parse(text, len).map(|g| g.0).map_err(|e| {
        PyValueError::new_err(format!("{origin} is not a valid {len}-gene genome: {e}"))
    })
}

/// The embedded default configuration (commented TOML, as `atta config` prints it).
#[pyfunction]
fn default_config() -> &'static str {
    experiment::DEFAULT_TOML
}

/// One run's committed history: (generation, best, mean, median, worst, evaluations)
/// per generation.
type HistoryRows = Vec<(usize, f64, f64, f64, f64, usize)>;

/// A study folder's tables: {"runs": [(behaviour, run, rows, notes)], "scores":
/// posteval/scores.csv, "selection": posteval/selection.csv, "seed": seed}. Each started
/// run's history is read and checked by `study::run_histories` (as a resume checks it:
/// manifest, configuration and the checkpoint's seals; from `history.bin` when
/// `generations.csv` was changed, with a note naming the file in `notes`); a run whose
/// history cannot be trusted is a `ValueError` naming the file.
#[pyfunction]
fn study_files<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let value_error = |e: &dyn std::fmt::Display| PyValueError::new_err(format!("{e:#}"));
    let s = study::load(&dir).map_err(|e| value_error(&e))?;
    let histories = py
        .detach(|| study::run_histories(&s, &dir))
        .map_err(|e| value_error(&e))?;
    let runs: Vec<(String, u64, HistoryRows, Vec<String>)> = histories
        .into_iter()
        .filter_map(|(spec, h)| Some((spec, h?)))
        .map(|(spec, h)| {
            let rows = h
                .history
                .iter()
                .map(|g| {
                    (
                        g.generation,
                        g.best,
                        g.mean,
                        g.median,
                        g.worst,
                        g.evaluations,
                    )
                })
                .collect();
            let d = study::spec_dir(&dir, &spec);
            let notes = h
                .stale
                .iter()
                .map(|&x| experiment::run::stale_note(&d, x))
                .collect();
            (spec.kind_name(), spec.run, rows, notes)
        })
        .collect();
    let d = PyDict::new(py);
    d.set_item("runs", runs)?;
    d.set_item("scores", dir.join("posteval").join("scores.csv"))?;
    d.set_item("selection", dir.join("posteval").join("selection.csv"))?;
    d.set_item("seed", s.config.study.seed)?;
    Ok(d)
}

#[pymodule]
fn _atta(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<Batch>()?;
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(evaluate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(genome_length, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_episode, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(parse_genome, m)?)?;
    m.add_function(wrap_pyfunction!(study_files, m)?)?;
    m.add("N_INPUTS", N_INPUTS)?;
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
