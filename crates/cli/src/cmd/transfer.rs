//! `atta transfer`: a finished study's champions and teams re-scored at the other fidelity
//! level (`experiment::study::transfer`).

use std::path::PathBuf;

use anyhow::{bail, Result};
use experiment::level::Fidelity;
use experiment::report;
use experiment::study::transfer::{self, Plan};

use super::global_threads;

/// `--to`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum LevelArg {
    /// The 2D kinematic world.
    Kinematic,
    /// The 3D rigid-body world.
    Dynamic,
}

/// Re-score a finished study's champions (per behaviour and run) and post-evaluation teams
/// at the other fidelity level, on the same trial conditions: transfer.csv, a summary
/// (means at each level, differences with bootstrap intervals over runs, whether the
/// study's comparison keeps its direction and significance) and a figure.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder (reproduce, or a sweep cell; its configuration, seed and final genomes).
    #[arg(long)]
    study: PathBuf,
    /// Level to transfer to (default: the other one than the study's).
    #[arg(long, value_enum)]
    to: Option<LevelArg>,
    /// Trials per champion and team (default: the study's posteval.trials); trial k has
    /// the conditions of the study's selection or post-evaluation trial k.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    trials: Option<u64>,
    /// Output folder (default: STUDY-transfer-LEVEL beside the study).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue a transfer folder this command started (finished items are kept).
    #[arg(long)]
    resume: bool,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

pub fn run(a: Args) -> Result<()> {
    global_threads(a.threads)?;
    let study = experiment::study::load(&a.study)?;
    let from = study.config.model.fidelity;
    let to = match a.to {
        Some(LevelArg::Kinematic) => Fidelity::Kinematic,
        Some(LevelArg::Dynamic) => Fidelity::Dynamic,
        None => match from {
            Fidelity::Kinematic => Fidelity::Dynamic,
            Fidelity::Dynamic => Fidelity::Kinematic,
        },
    };
    if to == from {
        bail!("--to {to}: the study already runs at the {from} level");
    }
    let plan = Plan {
        study: a.study.clone(),
        from,
        to,
        trials: a
            .trials
            .map_or(study.config.posteval.trials, |t| t as usize),
    };
    let out = a.out.unwrap_or_else(|| {
        let name = a
            .study
            .file_name()
            .map_or("study".into(), |n| n.to_string_lossy().into_owned());
        a.study.with_file_name(format!("{name}-transfer-{to}"))
    });
    let start = std::time::Instant::now();
    let bars = crate::progress::StudyBars::new("transfer");
    let result = transfer::run(&plan, &out, a.resume, &bars)
        .map_err(report::ReportError::from)
        .and_then(|t| {
            report::transfer::write(&out, &plan, &t)?;
            Ok(t)
        });
    super::finish_study(
        &bars,
        result,
        |t| transfer::summary_md(&t.summary),
        &format!("transfer to the {to} level"),
        start,
        &out,
        "transfer.csv, summary.md, summary.json, transfer.png",
    )
}
