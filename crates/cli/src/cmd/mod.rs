//! One module per subcommand: each defines its `Args` (clap) and `run`. What several
//! commands share (behaviour names, configuration flags, the evaluator, genome loading)
//! lives here.

pub mod bench;
pub mod budget;
pub mod completions;
pub mod config;
pub mod evaluate;
pub mod evolve;
pub mod fidelity;
pub mod heatmap;
pub mod man;
pub mod posteval;
pub mod replay;
pub mod reproduce;
pub mod sweep;
pub mod team;
pub mod team_size;
pub mod transfer;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use experiment::run::RunSpec;
use experiment::{Config, Setup};
use sim::Role;

use crate::cluster;

/// A behaviour to evolve.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Behaviour {
    Generalist,
    Dropper,
    Collector,
}

impl From<Behaviour> for Role {
    fn from(b: Behaviour) -> Role {
        match b {
            Behaviour::Generalist => Role::Generalist,
            Behaviour::Dropper => Role::Dropper,
            Behaviour::Collector => Role::Collector,
        }
    }
}

/// Options shared by the commands that load a configuration.
#[derive(Args, Clone, Debug)]
pub struct ConfigArgs {
    /// Configuration file (TOML; default: the embedded defaults, see `atta config`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Master seed (overrides `study.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Population size (overrides `evolution.population`).
    #[arg(long)]
    pub population: Option<usize>,
    /// Generations (overrides `evolution.generations`).
    #[arg(long)]
    pub generations: Option<usize>,
}

/// Options of the commands that evaluate a given genome (`evaluate`, `replay --genome`):
/// a configuration and a seed, but no population or generation count (they would be
/// ignored).
#[derive(Args, Clone, Debug)]
pub struct EvalConfigArgs {
    /// Configuration file (TOML; default: the embedded defaults, see `atta config`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Master seed (overrides `study.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

impl EvalConfigArgs {
    /// Loads the file (or defaults), applies the seed, validates once.
    pub fn setup(&self) -> Result<Setup> {
        ConfigArgs {
            config: self.config.clone(),
            seed: self.seed,
            population: None,
            generations: None,
        }
        .setup()
    }
}

impl ConfigArgs {
    /// Loads the file (or defaults), applies the flags, validates once. A bad value given
    /// by a flag is blamed on the flag, not on the file.
    pub fn setup(&self) -> Result<Setup> {
        let (cfg, text, origin) = match &self.config {
            Some(p) => {
                let (c, t) = Config::load(p)?;
                (c, Some(t), p.display().to_string())
            }
            None => (Config::default(), None, "embedded defaults".to_string()),
        };
        self.finish(cfg, &origin, text.as_deref())
    }

    /// The setup of a run or study being resumed: its configuration comes from the
    /// folder (`folder_config`, the folder's `config.toml`); `--config`, `--seed` and
    /// `--population` must agree with it, and `--generations` too unless `extendable` (a
    /// run may be extended, by the flag only). A contradiction is an error naming the keys
    /// and both values. Keys a flag sets are compared only when the flag is given (the
    /// folder may have been made with it).
    pub fn setup_resumed(&self, folder_config: &Path, extendable: bool) -> Result<Setup> {
        let (folder, text) = Config::load(folder_config)?;
        let cfg = folder.clone();
        let mut conflicts = Vec::new();
        if let Some(p) = &self.config {
            // Keys that flags set (and may have set when the folder was made) are compared
            // only through the flags.
            let (mut given, _) = Config::load(p)?;
            given.study.seed = folder.study.seed;
            given.study.runs = folder.study.runs;
            given.evolution.population = folder.evolution.population;
            given.evolution.generations = folder.evolution.generations;
            for d in experiment::config::differences(&folder, &given) {
                conflicts.push(format!("--config {}: {d}", p.display()));
            }
        }
        let mut flag = |name: &str, key: &str, given: Option<String>, found: String| {
            if let Some(v) = given {
                if v != found {
                    conflicts.push(format!("{name} {v} but the folder has {key} = {found}"));
                }
            }
        };
        flag(
            "--seed",
            "study.seed",
            self.seed.map(|v| v.to_string()),
            folder.study.seed.to_string(),
        );
        flag(
            "--population",
            "evolution.population",
            self.population.map(|v| v.to_string()),
            folder.evolution.population.to_string(),
        );
        if !extendable {
            flag(
                "--generations",
                "evolution.generations",
                self.generations.map(|v| v.to_string()),
                folder.evolution.generations.to_string(),
            );
        }
        if !conflicts.is_empty() {
            bail!(
                "a resumed folder keeps its configuration ({}); these contradict it: {}",
                folder_config.display(),
                conflicts.join("; ")
            );
        }
        let mut args = self.clone();
        args.seed = None;
        args.population = None;
        if !extendable {
            args.generations = None;
        }
        args.finish(cfg, &folder_config.display().to_string(), Some(&text))
    }

    /// Applies the flags to `cfg` (from `origin`) and validates.
    fn finish(&self, mut cfg: Config, origin: &str, text: Option<&str>) -> Result<Setup> {
        let mut flags: Vec<(&str, &str, String)> = Vec::new();
        if let Some(s) = self.seed {
            cfg.study.seed = s;
            flags.push(("study.seed", "--seed", s.to_string()));
        }
        if let Some(p) = self.population {
            cfg.evolution.population = p;
            flags.push(("evolution.population", "--population", p.to_string()));
        }
        if let Some(g) = self.generations {
            cfg.evolution.generations = g;
            flags.push(("evolution.generations", "--generations", g.to_string()));
        }
        validate_blaming_flags(&cfg, origin, text, &flags)
    }
}

/// Validates `cfg`; an invalid key that a flag set is reported as that flag's error
/// (`flags`: key, flag, value).
pub fn validate_blaming_flags(
    cfg: &Config,
    origin: &str,
    text: Option<&str>,
    flags: &[(&str, &str, String)],
) -> Result<Setup> {
    match cfg.validate(origin, text) {
        Ok(s) => Ok(s),
        Err(experiment::config::ConfigFileError::Invalid { key, message, .. })
            if flags.iter().any(|(k, _, _)| *k == key) =>
        {
            let (_, flag, value) = flags.iter().find(|(k, _, _)| *k == key).expect("found");
            bail!("{flag} {value}: {message}")
        }
        Err(e) => Err(e.into()),
    }
}

/// Says so when `--resume` names a folder that does not exist: there is nothing to
/// continue and a new run or study starts there (how job scripts that always pass
/// `--resume` start; a mistyped path shows here).
pub fn note_new_folder(resume: bool, dir: &Path) {
    if resume && std::fs::symlink_metadata(dir).is_err() {
        eprintln!(
            "note: {} does not exist, so --resume has nothing to continue: starting anew there",
            dir.display()
        );
    }
}

/// Refuses a `--threads` value above [`experiment::config::limits::THREADS`].
pub fn check_threads(threads: usize) -> Result<()> {
    let max = experiment::config::limits::THREADS;
    if threads > max {
        bail!("--threads {threads}: must be in 0..={max} (0 = all cores)");
    }
    Ok(())
}

/// Refuses to write `out` when it is a folder, or an existing file unless `force`.
pub fn check_output_file(out: &Path, flag: &str, force: bool) -> Result<()> {
    if out.is_dir() {
        bail!("{flag} {}: is a folder; give a file name", out.display());
    }
    if out.exists() && !force {
        bail!(
            "{flag} {}: the file exists; pass --force to overwrite it",
            out.display()
        );
    }
    Ok(())
}

/// How a study command runs (shared by `reproduce`, `budget` and `sweep`).
#[derive(Args, Clone, Debug)]
pub struct RunnerArgs {
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Continue an interrupted study (needs --out); finished work is not redone.
    #[arg(long)]
    pub resume: bool,
    /// Distribute evaluations over MPI ranks (needs the `mpi` build feature).
    #[arg(long)]
    pub mpi: bool,
}

impl RunnerArgs {
    /// Refuses `--mpi` without the feature and a thread count out of range.
    pub fn check(&self) -> Result<()> {
        check_mpi_flag(self.mpi)?;
        check_threads(self.threads)
    }

    /// The start every study command shares once its configuration is read: `node` is
    /// where this process stands in the cluster (`cluster::join`/`join_cells`); the study
    /// folder is `out`, or `results/<prefix><UTC date-time>` (the interrupt note then
    /// names it, since resuming needs it; `--resume` needs `out`); a `--resume` of a
    /// folder that does not exist is noted, the folder's provenance line is registered
    /// and the global thread pool is built. `None` on an MPI worker: its work is done and
    /// the command returns.
    pub fn start(
        &self,
        node: cluster::Node,
        out: Option<PathBuf>,
        prefix: &str,
        what: &str,
    ) -> Result<Option<(Option<cluster::Master>, PathBuf)>> {
        let master = match node {
            cluster::Node::Worker => return Ok(None),
            cluster::Node::Master(m) => Some(m),
            cluster::Node::Alone => None,
        };
        let dir = match out {
            Some(d) => d,
            None if self.resume => {
                bail!("--resume needs --out DIR (the {what} folder to continue)")
            }
            None => {
                let dir = PathBuf::from("results").join(format!(
                    "{prefix}{}",
                    crate::provenance::stamp(std::time::SystemTime::now())
                ));
                crate::interrupt::use_out(&dir);
                dir
            }
        };
        note_new_folder(self.resume, &dir);
        crate::provenance::folder(&dir);
        global_threads(self.threads)?;
        Ok(Some((master, dir)))
    }
}

/// Refuses `--mpi` in a build without the `mpi` feature.
pub fn check_mpi_flag(mpi: bool) -> Result<()> {
    if mpi && !cfg!(feature = "mpi") {
        bail!(
            "this atta was built without MPI support; rebuild with `cargo build --release --features mpi` \
             (needs Open MPI and libclang, see docs/cluster.md)"
        );
    }
    Ok(())
}

/// The evaluator of one run: local threads (0 = all cores), and with `--mpi` (`master`)
/// the other ranks too.
pub fn evaluator<'a>(
    setup: &Setup,
    spec: &RunSpec,
    threads: usize,
    master: Option<&'a mut cluster::Master>,
) -> Result<Box<dyn evo::Evaluator + 'a>> {
    let fitness = experiment::behaviour::BehaviourFitness::new(setup, spec.role, spec.seed);
    let local = evo::LocalEvaluator::new(fitness, threads).context("thread pool")?;
    Ok(match master {
        Some(m) => m.evaluator(local, spec, setup)?,
        None => Box::new(local),
    })
}

/// Rank 0's evaluator of `fitness` on `threads` threads joined to the workers by `connect`
/// (one of [`cluster::Master`]'s evaluators), or `None` without MPI (the study then
/// evaluates locally).
fn on_master<'s, F: evo::FitnessFn>(
    master: Option<&'s mut cluster::Master>,
    threads: usize,
    fitness: impl FnOnce() -> F,
    connect: impl FnOnce(
        &'s mut cluster::Master,
        evo::LocalEvaluator<F>,
    ) -> anyhow::Result<Box<dyn evo::Evaluator + 's>>,
) -> Result<Option<Box<dyn evo::Evaluator + 's>>, experiment::study::StudyError> {
    use experiment::study::StudyError;
    let Some(m) = master else {
        return Ok(None);
    };
    let local = evo::LocalEvaluator::new(fitness(), threads)
        .map_err(|e| StudyError::Evaluator(e.to_string()))?;
    connect(m, local)
        .map(Some)
        .map_err(|e| StudyError::Evaluator(format!("{e:#}")))
}

/// Width at which the printed summaries' long lines wrap (tables are narrower).
pub const SUMMARY_WIDTH: usize = 100;

/// The end of a study command: stops the progress bars, then on success prints the
/// summary table (long lines wrapped at [`SUMMARY_WIDTH`]) and "`what` done in … s;
/// results in `dir` (`files`)".
pub fn finish_study<T, E>(
    bars: &crate::progress::StudyBars,
    result: std::result::Result<T, E>,
    table: impl FnOnce(&T) -> String,
    what: &str,
    start: std::time::Instant,
    dir: &std::path::Path,
    files: &str,
) -> anyhow::Result<()>
where
    anyhow::Error: From<E>,
{
    bars.finish();
    let done = result?;
    out!(
        "{}",
        experiment::report::wrap_long_lines(&table(&done), SUMMARY_WIDTH)
    );
    outln!(
        "{what} done in {:.1} s; results in {} ({files})",
        start.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}

/// The evaluators of a study's runs: local threads, plus the other MPI ranks with
/// `--mpi` (then a study's runs advance in lockstep, all behaviours in one batch per step).
pub struct StudyEvaluators {
    /// Threads per process (0 = all cores).
    pub threads: usize,
    /// Rank 0 of an MPI job.
    pub master: Option<cluster::Master>,
}

impl experiment::study::Evaluators for StudyEvaluators {
    fn lockstep(&self) -> bool {
        self.master.is_some()
    }

    fn mixed_steps(&self) -> bool {
        self.master.is_some()
    }

    fn evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        spec: &RunSpec,
    ) -> Result<Box<dyn evo::Evaluator + 's>, experiment::study::StudyError> {
        evaluator(setup, spec, self.threads, self.master.as_mut())
            .map_err(|e| experiment::study::StudyError::Evaluator(format!("{e:#}")))
    }

    fn step_evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, experiment::study::StudyError> {
        let fitness = || experiment::behaviour::StepFitness::new(setup, master);
        on_master(self.master.as_mut(), self.threads, fitness, |m, local| {
            m.step_evaluator(local, setup, master)
        })
    }

    fn pair_evaluator<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Box<dyn evo::Evaluator + 's>, experiment::study::StudyError> {
        let threads = self.threads;
        match self.step_evaluator(setup, master)? {
            Some(e) => Ok(e),
            None => experiment::study::local_step_evaluator(setup, master, threads),
        }
    }

    fn trials<'s>(
        &'s mut self,
        setup: &Setup,
        master: u64,
    ) -> Result<Option<Box<dyn evo::Evaluator + 's>>, experiment::study::StudyError> {
        let fitness = || experiment::study::posteval::TrialFitness::new(setup, master);
        on_master(self.master.as_mut(), self.threads, fitness, |m, local| {
            m.trial_evaluator(local, setup, master)
        })
    }

    fn finish(&mut self) {
        if let Some(m) = self.master.take() {
            m.finish();
        }
    }
}

/// Sizes rayon's global pool (used by post-evaluation).
pub fn global_threads(threads: usize) -> Result<()> {
    check_threads(threads)?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .context("thread pool")
}

/// Reads and checks a genome file for `setup`'s controller.
pub fn load_genome(path: &Path, setup: &Setup) -> Result<evo::Genome> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read genome file {}", path.display()))?;
    // A header atta wrote names the network the genome was evolved for.
    let header = |l: &str| {
        l.trim()
            .strip_prefix('#')
            .and_then(evo::Layout::from_description)
    };
    if let Some(found) = text.lines().find_map(header) {
        if found != setup.layout {
            let shape = |l: evo::Layout| {
                let d = l.describe();
                d.split(',').next().unwrap_or(&d).to_string()
            };
            bail!(
                "genome file {} was evolved for a {}; the configuration's controller is a {} (set controller.kind and controller.hidden to match)",
                path.display(),
                shape(found),
                shape(setup.layout)
            );
        }
    }
    // An arbitrator's genome names the subtask controllers it was evolved with.
    let note = |t: &str| {
        t.lines()
            .filter_map(|l| l.trim().strip_prefix('#'))
            .map(str::trim)
            .find(|l| l.starts_with(experiment::subtasks::NOTE_PREFIX))
            .map(str::to_string)
    };
    let hashes = |n: &str| -> Vec<String> {
        n.split("genome hash ")
            .skip(1)
            .map(|h| h.chars().take_while(char::is_ascii_hexdigit).collect())
            .collect()
    };
    if let (Some(found), Some(s)) = (note(&text), &setup.subtasks) {
        if hashes(&found) != hashes(&s.note) {
            bail!(
                "genome file {} was evolved with other subtask controllers than the configuration's:\n  file:          {found}\n  configuration: {}",
                path.display(),
                s.note
            );
        }
    }
    evo::Genome::parse(&text, setup.layout.genome_len()).with_context(|| {
        format!(
            "genome file {} is not a valid {}-gene genome",
            path.display(),
            setup.layout.genome_len()
        )
    })
}

/// The job-array flags of `sweep` and `budget`: run only some cells, or merge finished
/// cells (docs/cluster.md, "Job arrays").
#[derive(Args, Clone, Debug)]
pub struct ArrayArgs {
    /// Run only these cells, e.g. `3`, `2-5`, `1,4-6` (sweep: grid cells; budget: its
    /// evolutionary runs); several processes may run different cells into one --out at
    /// once. `--merge` then writes the tables and figures.
    #[arg(long, value_name = "I-J", conflicts_with_all = ["array_task", "merge"])]
    pub cells: Option<String>,
    /// Run the cell numbered by the job-array task: `SLURM_ARRAY_TASK_ID` (submit with
    /// `sbatch --array=1-N`).
    #[arg(long, conflicts_with = "merge")]
    pub array_task: bool,
    /// Build the tables, summary and figures from the finished cells in --out (refused,
    /// with the list, while cells are missing).
    #[arg(long, conflicts_with_all = ["resume", "mpi"])]
    pub merge: bool,
}

/// What a study command does with its cells.
pub enum CellMode {
    /// The whole study in this process.
    All,
    /// Only these cells (1-based).
    Some(Vec<usize>),
    /// Merge finished cells.
    Merge,
}

impl ArrayArgs {
    /// The mode for a study of `n` cells (`what`: "the sweep has 6 cells", for messages);
    /// `out` must be given for anything but [`CellMode::All`].
    pub fn mode(&self, n: usize, what: &str, out: Option<&Path>) -> Result<CellMode> {
        use experiment::study::array;
        let mode = if self.merge {
            CellMode::Merge
        } else if let Some(c) = &self.cells {
            CellMode::Some(array::parse_cells(c, n, what)?)
        } else if self.array_task {
            let id = std::env::var("SLURM_ARRAY_TASK_ID").ok();
            CellMode::Some(vec![array::array_task_cell(id.as_deref(), n, what)?])
        } else {
            CellMode::All
        };
        if out.is_none() {
            match mode {
                CellMode::All => {}
                CellMode::Merge => bail!("--merge needs --out DIR (the folder the cells were run into)"),
                CellMode::Some(_) => bail!(
                    "--cells and --array-task need --out DIR (every task of an array writes into the same folder)"
                ),
            }
        }
        Ok(mode)
    }
}
