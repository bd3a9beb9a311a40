//! `atta posteval`: post-evaluate a finished study's teams and redo its summary.

use std::path::PathBuf;

use anyhow::Result;

use super::global_threads;

/// Post-evaluate the teams of a study whose runs are finished (and redo its summary and
/// figures).
#[derive(clap::Args)]
pub struct Args {
    /// Study folder made by `atta reproduce`.
    #[arg(long)]
    study: PathBuf,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Recompute even if post-evaluation results exist.
    #[arg(long)]
    force: bool,
}

pub fn run(a: Args) -> Result<()> {
    global_threads(a.threads)?;
    let lock = experiment::study::lock(&a.study)?;
    crate::provenance::folder(&a.study);
    use experiment::{report, study};
    let setup = study::load(&a.study)?;
    if !a.study.join("study.json").is_file() {
        return Err(study::StudyError::NotAStudy(
            a.study.clone(),
            "no study.json; `atta posteval` post-evaluates a folder made by `atta reproduce`"
                .into(),
        )
        .into());
    }
    let bars = crate::progress::StudyBars::new("posteval");
    // A changed derived file of a run is read around (the sealed copy is used), and said.
    for job in study::reproduce::jobs(&setup, &a.study) {
        if let Ok(f) = experiment::run::verify(&job.dir, &setup, &job.spec) {
            let history = |d: &experiment::run::Derived| *d != experiment::run::Derived::Population;
            for d in f.stale.into_iter().filter(history) {
                study::Progress::note(&bars, &experiment::run::stale_note(&job.dir, d));
            }
        }
    }
    let k = setup.config.study.runs;
    study::Progress::total(&bars, study::posteval::units(&setup, k));
    let result = study::reproduce::post_evaluate(&setup, &a.study, a.force, &bars)
        .map_err(report::ReportError::from)
        .and_then(|summary| {
            report::reproduce::write(&setup, &a.study, &summary, &bars)?;
            Ok(summary)
        });
    bars.finish();
    drop(lock);
    let summary = result?;
    out!(
        "{}",
        report::wrap_long_lines(
            &report::reproduce::summary_table(&summary),
            super::SUMMARY_WIDTH
        )
    );
    outln!(
        "wrote {}/posteval, summary.md, summary.json and figures/",
        a.study.display()
    );
    Ok(())
}
