//! `atta fidelity`: what each modelling choice does, per fidelity level and structural
//! setting (`experiment::study::fidelity`), written as a folder of CSVs and the page
//! `fidelity.md` (copied to `--markdown PATH`, e.g. docs/fidelity.md).

use std::path::PathBuf;

use anyhow::{Context, Result};
use experiment::study::fidelity::{self, Plan};

use super::{global_threads, EvalConfigArgs};

/// Per fidelity level and structural setting (docs/model.md, "Structural rules"): the share
/// of random genomes that score per behaviour, the first generation from which short
/// evolutions' mean best fitness stays above zero, the default study's transfer gaps (from
/// an `atta transfer` folder) and the CPU cost per level. Writes random.csv,
/// evolution.csv, cost.csv and fidelity.md into --out.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    cfg: EvalConfigArgs,
    /// Output folder (must be new or empty, unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Random genomes N (the same for every setting).
    #[arg(long, default_value_t = 100)]
    genomes: usize,
    /// Trials per random genome T.
    #[arg(long, default_value_t = 5)]
    trials: usize,
    /// Evolution runs per behaviour and setting.
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Generation cap of the evolutions (overrides --generations of the configuration).
    #[arg(long = "cap", default_value_t = 20)]
    cap: usize,
    /// Population of the evolutions.
    #[arg(long = "evolution-population", default_value_t = 20)]
    evolution_population: usize,
    /// Evolve at the kinematic level only (the default also evolves the default setting
    /// at the dynamic level).
    #[arg(long)]
    no_dynamic_evolution: bool,
    /// A small everything-once check: 6 genomes, 2 trials, 2 runs, 3 generations,
    /// population 4 (overrides the five options above).
    #[arg(long)]
    quick: bool,
    /// An `atta transfer` folder of a default study: its summary goes on the page.
    #[arg(long)]
    transfer: Option<PathBuf>,
    /// Also write the page to this path (e.g. docs/fidelity.md).
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Continue a folder this command started (finished units are kept).
    #[arg(long)]
    resume: bool,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

/// "AMD EPYC …, 2 logical CPUs" from /proc/cpuinfo (or "an unknown machine").
fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find_map(|l| {
            l.strip_prefix("model name")
                .and_then(|r| r.split(':').nth(1))
        })
        .map(str::trim);
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    match model {
        Some(m) => format!("{m}, {cpus} logical CPUs"),
        None => "an unknown machine".into(),
    }
}

pub fn run(a: Args) -> Result<()> {
    global_threads(a.threads)?;
    let setup = a.cfg.setup()?;
    let mut plan = Plan {
        seed: setup.config.study.seed,
        genomes: a.genomes,
        trials: a.trials,
        runs: a.runs,
        generations: a.cap,
        population: a.evolution_population,
        dynamic_evolution: !a.no_dynamic_evolution,
    };
    if a.quick {
        (
            plan.genomes,
            plan.trials,
            plan.runs,
            plan.generations,
            plan.population,
        ) = (6, 2, 2, 3, 4);
    }
    let start = std::time::Instant::now();
    let started = std::time::SystemTime::now();
    crate::provenance::folder(&a.out);
    let bars = crate::progress::StudyBars::new("fidelity");
    let cpu = || experiment::bench::process_cpu_s().unwrap_or(0.0);
    let result = fidelity::run(
        &plan,
        &setup.config,
        &a.out,
        a.resume,
        &fidelity::Inputs {
            transfer: a.transfer.as_deref(),
            cpu_s: &cpu,
            threads: a.threads,
        },
        &bars,
    );
    bars.finish();
    let results = result?;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = format!("atta {}", args.join(" "));
    let page = fidelity::page(
        &results,
        &command,
        &machine(),
        &crate::provenance::utc(started)[..10],
    );
    let path = a.out.join("fidelity.md");
    experiment::files::write_atomic(&path, page.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    if let Some(m) = &a.markdown {
        experiment::files::write_atomic(m, page.as_bytes())
            .with_context(|| format!("writing {}", m.display()))?;
    }
    outln!(
        "fidelity done in {:.1} s; results in {} (random.csv, evolution.csv, cost.csv, fidelity.md)",
        start.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
