//! `atta`: the command line. Parses arguments, reports progress and errors; the work is
//! done by the `sim`, `evo` and `experiment` crates.

mod bench;
mod cluster;
mod progress;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use experiment::run::{Existing, RunSpec};
use experiment::{Config, Setup};
use sim::Role;

/// Fast, deterministic evolutionary swarm-robotics foraging studies.
#[derive(Parser)]
#[command(name = "atta", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// A behaviour to evolve.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Behaviour {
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
struct ConfigArgs {
    /// Configuration file (TOML; default: the embedded SPEC defaults, see `atta config`).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Master seed (overrides `study.seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Population size (overrides `evolution.population`).
    #[arg(long)]
    population: Option<usize>,
    /// Generations (overrides `evolution.generations`).
    #[arg(long)]
    generations: Option<usize>,
}

impl ConfigArgs {
    /// Loads the file (or defaults), applies the flags, validates once.
    fn setup(&self) -> Result<Setup> {
        let (mut cfg, text, origin) = match &self.config {
            Some(p) => {
                let (c, t) = Config::load(p)?;
                (c, Some(t), p.display().to_string())
            }
            None => (Config::default(), None, "embedded defaults".to_string()),
        };
        if let Some(s) = self.seed {
            cfg.study.seed = s;
        }
        if let Some(p) = self.population {
            cfg.evolution.population = p;
        }
        if let Some(g) = self.generations {
            cfg.evolution.generations = g;
        }
        Ok(cfg.validate(&origin, text.as_deref())?)
    }
}

/// Refuses `--mpi` in a build without the `mpi` feature.
fn check_mpi_flag(mpi: bool) -> Result<()> {
    if mpi && !cfg!(feature = "mpi") {
        bail!(
            "this atta was built without MPI support; rebuild with `cargo build --release --features mpi` \
             (needs Open MPI and libclang, see docs/cluster.md)"
        );
    }
    Ok(())
}

#[derive(Subcommand)]
enum Command {
    /// Evolve controllers for one behaviour (one run) into a run folder.
    Evolve {
        /// Behaviour to evolve.
        #[arg(long, value_enum)]
        behaviour: Behaviour,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// Run number (1-based); a study's run k is reproduced by `--run k`.
        #[arg(long, default_value_t = 1)]
        run: u64,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Continue an interrupted run from its last checkpoint.
        #[arg(long, conflicts_with = "force")]
        resume: bool,
        /// Delete an existing output folder and start over.
        #[arg(long)]
        force: bool,
        /// Distribute evaluations over MPI ranks (needs the `mpi` build feature).
        #[arg(long)]
        mpi: bool,
    },
    /// Evaluate a genome file in its behaviour's single-robot setup over fresh trials.
    Evaluate {
        /// Genome file (text, one weight per line; see docs/formats.md).
        #[arg(long)]
        genome: PathBuf,
        /// Behaviour whose setup to use.
        #[arg(long, value_enum)]
        behaviour: Behaviour,
        /// Number of trials (default: `posteval.selection_trials`).
        #[arg(long)]
        trials: Option<usize>,
        #[command(flatten)]
        cfg: ConfigArgs,
    },
    /// Run the whole study: evolve every behaviour K times, post-evaluate teams, write
    /// summary tables and figures.
    Reproduce {
        /// Study folder (default: results/<UTC date-time>; never overwritten).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs per behaviour (overrides `study.runs`).
        #[arg(long)]
        runs: Option<usize>,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Continue an interrupted study (needs --out); finished runs are not redone.
        #[arg(long)]
        resume: bool,
        /// Distribute evaluations over MPI ranks (needs the `mpi` build feature).
        #[arg(long)]
        mpi: bool,
    },
    /// Post-evaluate the teams of a study whose runs are finished (and redo its summary
    /// and figures).
    Posteval {
        /// Study folder made by `atta reproduce`.
        #[arg(long)]
        study: PathBuf,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Recompute even if post-evaluation results exist.
        #[arg(long)]
        force: bool,
    },
    /// Re-simulate an evaluation or a post-evaluation trial and write a self-contained
    /// HTML player (plus the trajectory as CSV next to it).
    #[command(group(clap::ArgGroup::new("source").required(true).args(["genome", "study"])))]
    Replay {
        /// Genome file: replay one single-robot evaluation in its behaviour's setup.
        #[arg(long, requires = "behaviour")]
        genome: Option<PathBuf>,
        /// Behaviour whose setup to use (with --genome).
        #[arg(long, value_enum)]
        behaviour: Option<Behaviour>,
        /// Run number of the evaluation to replay (with --genome).
        #[arg(long, default_value_t = 1)]
        run: u64,
        /// Generation of the evaluation to replay (with --genome).
        #[arg(long, default_value_t = 0)]
        generation: u64,
        /// Individual index of the evaluation to replay (with --genome).
        #[arg(long, default_value_t = 0)]
        individual: u64,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// Study folder: replay a post-evaluation trial exactly as it was scored.
        #[arg(long, requires_all = ["team", "trial"], conflicts_with_all = ["genome", "config"])]
        study: Option<PathBuf>,
        /// Team name in the study (G1, D1+C2, …).
        #[arg(long)]
        team: Option<String>,
        /// Trial index (0-based).
        #[arg(long)]
        trial: Option<usize>,
        /// Output page (HTML); the trajectory CSV goes next to it with `.csv`.
        #[arg(long)]
        out: PathBuf,
        /// Also write an occupancy heatmap of the robots (PNG).
        #[arg(long)]
        heatmap: Option<PathBuf>,
    },
    /// Occupancy heatmap of a study team's robots over all its post-evaluation trials.
    Heatmap {
        /// Study folder.
        #[arg(long)]
        study: PathBuf,
        /// Team name (G1, D1+C2, …).
        #[arg(long)]
        team: String,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the complete default configuration as commented TOML.
    Config,
    /// Measure simulator throughput on one thread.
    Bench {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Wall-clock seconds to spend on each case.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Also time a full default generalist evolution run on 1 and on 2 threads.
        #[arg(long)]
        evolution: bool,
        /// Run exactly this many episodes per case instead of a time budget.
        #[arg(long)]
        episodes: Option<usize>,
        /// Configuration file (default: the embedded SPEC defaults).
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Evolve {
            behaviour,
            cfg,
            run,
            threads,
            out,
            resume,
            force,
            mpi,
        } => {
            check_mpi_flag(mpi)?;
            let setup = cfg.setup()?;
            let mut master = match cluster::join(mpi, &setup, threads)? {
                cluster::Node::Worker => return Ok(()),
                cluster::Node::Master(m) => Some(m),
                cluster::Node::Alone => None,
            };
            let role: Role = behaviour.into();
            let spec = RunSpec {
                role,
                run,
                seed: setup.config.study.seed,
            };
            let existing = if resume {
                Existing::Resume
            } else if force {
                Existing::Overwrite
            } else {
                Existing::Refuse
            };
            let mut evaluator = evaluator(&setup, &spec, threads, master.as_mut())?;
            let mut bar = progress::GenerationBar::new(format!("{role} run {run}"));
            let result = experiment::run::evolve(
                &setup,
                &spec,
                &out,
                evaluator.as_mut(),
                existing,
                &mut bar,
            );
            bar.finish();
            let result = result?;
            let last = result.history.last().context("no generation")?;
            println!(
                "{role} run {run}: {} generations ({} evaluated now), final best fitness {}, mean {:.3}; results in {}",
                result.history.len(),
                result.evaluated_now,
                last.best,
                last.mean,
                out.display()
            );
            Ok(())
        }
        Command::Evaluate {
            genome,
            behaviour,
            trials,
            cfg,
        } => {
            let mut setup = cfg.setup()?;
            if let Some(t) = trials {
                if t == 0 {
                    bail!("--trials must be at least 1");
                }
                setup.config.posteval.selection_trials = t;
            }
            let g = load_genome(&genome, &setup)?;
            let role: Role = behaviour.into();
            let scores = experiment::post_eval::selection_scores(
                &setup,
                role,
                &[g],
                setup.config.study.seed,
            );
            let scores = &scores[0];
            println!("trial,fitness");
            for (t, f) in scores.iter().enumerate() {
                println!("{t},{f}");
            }
            let mean = scores.iter().sum::<f64>() / scores.len() as f64;
            println!("# {role} mean fitness over {} trials: {mean}", scores.len());
            Ok(())
        }
        Command::Reproduce {
            out,
            runs,
            cfg,
            threads,
            resume,
            mpi,
        } => {
            check_mpi_flag(mpi)?;
            let mut setup = cfg.setup()?;
            if let Some(k) = runs {
                if k == 0 {
                    bail!("--runs must be at least 1");
                }
                setup.config.study.runs = k;
                setup = setup.config.validate("command line", None)?;
            }
            let master = match cluster::join(mpi, &setup, threads)? {
                cluster::Node::Worker => return Ok(()),
                cluster::Node::Master(m) => Some(m),
                cluster::Node::Alone => None,
            };
            let dir = match out {
                Some(d) => d,
                None if resume => bail!("--resume needs --out DIR (the study folder to continue)"),
                None => PathBuf::from("results").join(utc_stamp()),
            };
            global_threads(threads)?;
            reproduce(&setup, &dir, threads, resume, master)
        }
        Command::Posteval {
            study,
            threads,
            force,
        } => {
            global_threads(threads)?;
            let setup = experiment::study::load(&study)?;
            let summary = experiment::study::post_evaluate(&setup, &study, force)?;
            print!("{}", experiment::study::summary_table(&summary));
            println!(
                "wrote {}/posteval, summary.md, summary.json and figures/",
                study.display()
            );
            Ok(())
        }
        Command::Replay {
            genome,
            behaviour,
            run,
            generation,
            individual,
            cfg,
            study,
            team,
            trial,
            out,
            heatmap,
        } => {
            use experiment::replay;
            let rec = match (genome, study) {
                (Some(path), None) => {
                    let setup = cfg.setup()?;
                    let g = load_genome(&path, &setup)?;
                    let role: Role = behaviour.context("--genome needs --behaviour")?.into();
                    let key = evo::EvalKey {
                        run,
                        generation,
                        individual,
                        trial: 0,
                    };
                    replay::record_evaluation(&setup, role, &g, setup.config.study.seed, key)?
                }
                (None, Some(dir)) => {
                    let setup = experiment::study::load(&dir)?;
                    let name = team.context("--study needs --team")?;
                    let trial = trial.context("--study needs --trial")?;
                    replay::check_trial(&setup, trial)?;
                    let t = replay::find_team(experiment::study::teams(&setup, &dir)?, &name)?;
                    replay::record_team_trial(&setup, &t, trial)?
                }
                _ => bail!(
                    "give either --genome (with --behaviour) or --study (with --team and --trial)"
                ),
            };
            let csv = replay::write(&rec, &out)?;
            if let Some(h) = &heatmap {
                replay::write_heatmap(std::slice::from_ref(&rec), h, "this trial")?;
            }
            println!(
                "{}: score {}; wrote {} ({} frames) and {}{}",
                rec.title,
                rec.score,
                out.display(),
                rec.frames.len(),
                csv.display(),
                heatmap
                    .map(|h| format!(" and {}", h.display()))
                    .unwrap_or_default()
            );
            Ok(())
        }
        Command::Heatmap { study, team, out } => {
            use experiment::replay;
            let setup = experiment::study::load(&study)?;
            let t = replay::find_team(experiment::study::teams(&setup, &study)?, &team)?;
            let recs = (0..setup.config.posteval.trials)
                .map(|k| replay::record_team_trial(&setup, &t, k))
                .collect::<Result<Vec<_>, _>>()?;
            let what = format!("team {team}, {} post-evaluation trials", recs.len());
            replay::write_heatmap(&recs, &out, &what)?;
            println!("wrote {} ({what})", out.display());
            Ok(())
        }
        Command::Config => {
            print!("{}", experiment::DEFAULT_TOML);
            Ok(())
        }
        Command::Bench {
            json,
            seconds,
            evolution,
            episodes,
            config,
        } => {
            let setup = experiment::load_setup(config.as_deref())?;
            let cases = [
                bench::single(&setup, seconds, episodes),
                bench::team(&setup, seconds, episodes.map(|n| n.div_ceil(3))),
            ];
            let evo_times = if evolution {
                let two = bench::evolution(&setup, Role::Generalist, 2)?;
                let one = bench::evolution(&setup, Role::Generalist, 1)?;
                Some((one, two))
            } else {
                None
            };
            if json {
                let mut obj = cases[0].json();
                obj["two_robots_300s"] = cases[1].json();
                if let Some((one, two)) = evo_times {
                    obj["generalist_run"] = serde_json::json!({
                        "population": setup.ea.population,
                        "generations": setup.ea.generations,
                        "wall_s_1_thread": one,
                        "wall_s_2_threads": two,
                        "parallel_efficiency": one / (2.0 * two),
                    });
                }
                println!("{}", serde_json::to_string_pretty(&obj).context("json")?);
            } else {
                println!(
                    "case                 episodes  control steps/s  real-time factor  ms/episode"
                );
                for c in &cases {
                    println!(
                        "{:<20} {:>8}  {:>15.0}  {:>16.0}  {:>10.3}",
                        c.name,
                        c.episodes,
                        c.control_steps_per_s(),
                        c.realtime_factor(),
                        c.ms_per_episode()
                    );
                }
                if let Some((one, two)) = evo_times {
                    println!(
                        "generalist run {}x{}: {one:.2} s on 1 thread, {two:.2} s on 2 threads, parallel efficiency {:.1} %",
                        setup.ea.population,
                        setup.ea.generations,
                        100.0 * one / (2.0 * two)
                    );
                }
            }
            Ok(())
        }
    }
}

/// The evaluator of one run: local threads (0 = all cores), and with `--mpi` (`master`)
/// the other ranks too.
fn evaluator<'a>(
    setup: &Setup,
    spec: &RunSpec,
    threads: usize,
    master: Option<&'a mut cluster::Master>,
) -> Result<Box<dyn evo::Evaluator + 'a>> {
    let fitness = experiment::behaviour::BehaviourFitness::new(setup, spec.role, spec.seed);
    let local = evo::LocalEvaluator::new(fitness, threads).context("thread pool")?;
    Ok(match master {
        Some(m) => m.evaluator(local, spec),
        None => Box::new(local),
    })
}

/// Sizes rayon's global pool (used by post-evaluation).
fn global_threads(threads: usize) -> Result<()> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .context("thread pool")
}

/// "YYYYMMDD-HHMMSS" in UTC, for default study folder names.
fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// The whole study into `dir` (with `--mpi`, `master` lends the other ranks).
fn reproduce(
    setup: &Setup,
    dir: &std::path::Path,
    threads: usize,
    resume: bool,
    mut master: Option<cluster::Master>,
) -> Result<()> {
    use experiment::study;
    let start = std::time::Instant::now();
    study::prepare(setup, dir, resume)?;
    let runs = study::runs(setup);
    let multi = indicatif::MultiProgress::new();
    let weight = |r: &RunSpec| {
        (setup.ea.population as f64 * setup.behaviour(r.role).params.eval_time) as u64
    };
    let total: u64 = runs
        .iter()
        .map(|r| weight(r) * setup.ea.generations as u64)
        .sum();
    let overall = progress::StudyBar::new(&multi, total);
    // Alone, the runs go one after another. With MPI the runs of a behaviour advance in
    // lockstep, one batch per generation for all of them, so many ranks have work; the
    // files are the same either way.
    let groups: Vec<Vec<RunSpec>> = match master {
        None => runs.iter().map(|&r| vec![r]).collect(),
        Some(_) => Role::ALL
            .iter()
            .map(|&role| runs.iter().filter(|r| r.role == role).copied().collect())
            .collect(),
    };
    let mut started = 0;
    for group in groups {
        overall.message(format!("runs {started}/{}", runs.len()));
        started += group.len();
        let mut todo = Vec::new();
        for spec in group {
            let rdir = study::run_dir(dir, spec.role, spec.run);
            if experiment::run::is_complete(&rdir, setup) {
                overall.skip(weight(&spec) * setup.ea.generations as u64);
                continue;
            }
            let done_before = experiment::run::read_generations(&rdir)
                .map(|h| h.len())
                .unwrap_or(0);
            overall.skip(weight(&spec) * done_before as u64);
            todo.push((spec, rdir));
        }
        let Some((first, _)) = todo.first() else {
            continue;
        };
        let label = match todo.len() {
            1 => format!("{} run {}", first.role, first.run),
            n => format!("{} {n} runs", first.role),
        };
        let mut evaluator = evaluator(setup, first, threads, master.as_mut())?;
        let mut bar = progress::GenerationBar::in_multi(label, &multi, &overall, weight(first));
        let r = experiment::run::evolve_lockstep(
            setup,
            &todo,
            evaluator.as_mut(),
            Existing::Resume,
            &mut bar,
        );
        bar.finish();
        r?;
    }
    // Post-evaluation runs on this rank alone: let the workers go.
    if let Some(m) = master.take() {
        m.finish();
    }
    overall.message("post-evaluation".into());
    let summary = study::post_evaluate(setup, dir, true)?;
    overall.finish();
    print!("{}", study::summary_table(&summary));
    println!(
        "study of {} runs done in {:.1} s; results in {} (summary.md, summary.json, posteval/, figures/)",
        runs.len(),
        start.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}

/// Reads and checks a genome file for `setup`'s controller.
fn load_genome(path: &std::path::Path, setup: &Setup) -> Result<evo::Genome> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read genome file {}", path.display()))?;
    evo::Genome::parse(&text, setup.layout.genome_len()).with_context(|| {
        format!(
            "genome file {} is not a valid {}-gene genome",
            path.display(),
            setup.layout.genome_len()
        )
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
