//! `atta reproduce`: the whole study (evolve every behaviour K times, post-evaluate teams,
//! summary and figures).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use experiment::Setup;

use super::{global_threads, validate_blaming_flags, ConfigArgs, RunnerArgs, StudyEvaluators};
use crate::{cluster, progress};

/// Run the whole study: evolve every behaviour K times, post-evaluate teams, write
/// summary tables and figures.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder (default: results/<UTC date-time>; never overwritten).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs per behaviour (overrides `study.runs`).
    #[arg(long)]
    runs: Option<usize>,
    #[command(flatten)]
    cfg: ConfigArgs,
    #[command(flatten)]
    runner: RunnerArgs,
}

pub fn run(a: Args) -> Result<()> {
    a.runner.check()?;
    let resumed = a
        .out
        .as_ref()
        .filter(|d| a.runner.resume && d.join("study.json").is_file());
    let setup = match resumed {
        // A resumed study keeps the configuration of its folder.
        Some(d) => {
            let setup = a.cfg.setup_resumed(&d.join("config.toml"), false)?;
            if let Some(k) = a.runs.filter(|&k| k != setup.config.study.runs) {
                bail!(
                    "a resumed folder keeps its configuration ({}); these contradict it: --runs {k} but the folder has study.runs = {}",
                    d.join("config.toml").display(),
                    setup.config.study.runs
                );
            }
            setup
        }
        None => {
            let mut setup = a.cfg.setup()?;
            if let Some(k) = a.runs {
                let mut cfg = setup.config.clone();
                cfg.study.runs = k;
                setup = validate_blaming_flags(
                    &cfg,
                    "command line",
                    None,
                    &[("study.runs", "--runs", k.to_string())],
                )?;
            }
            setup
        }
    };
    let master = match cluster::join(a.runner.mpi, &setup, a.runner.threads)? {
        cluster::Node::Worker => return Ok(()),
        cluster::Node::Master(m) => Some(m),
        cluster::Node::Alone => None,
    };
    let chosen = a.out.is_none();
    let dir = match a.out {
        Some(d) => d,
        None if a.runner.resume => bail!("--resume needs --out DIR (the study folder to continue)"),
        None => PathBuf::from("results").join(utc_stamp()),
    };
    if chosen {
        crate::interrupt::use_out(&dir);
    }
    super::note_new_folder(a.runner.resume, &dir);
    crate::provenance::folder(&dir);
    global_threads(a.runner.threads)?;
    reproduce(&setup, &dir, a.runner.threads, a.runner.resume, master)
}

/// "YYYYMMDD-HHMMSS" in UTC, for default study folder names.
pub fn utc_stamp() -> String {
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
    dir: &Path,
    threads: usize,
    resume: bool,
    master: Option<cluster::Master>,
) -> Result<()> {
    use experiment::{report, study};
    let start = std::time::Instant::now();
    let bars = progress::StudyBars::new("study");
    let mut evaluators = StudyEvaluators { threads, master };
    let result =
        study::reproduce::run(setup, dir, resume, &mut evaluators, &bars).and_then(|summary| {
            report::reproduce::write(setup, dir, &summary, &bars)?;
            Ok(summary)
        });
    let what = format!("study of {} runs", study::reproduce::runs(setup).len());
    super::finish_study(
        &bars,
        result,
        report::reproduce::summary_table,
        &what,
        start,
        dir,
        "summary.md, summary.json, posteval/, figures/",
    )
}
