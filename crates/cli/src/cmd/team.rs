//! `atta team`: score any team built from a study's final genomes (team notation:
//! `G1x4`, `D2x3+C1x5`, …) over post-evaluation trials; the trials as CSV, the mean on
//! stdout. The same team's trials replay with `atta replay --study DIR --team T --trial K`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use experiment::config::limits;
use experiment::post_eval::{self, Team};
use experiment::team::Composition;
use experiment::Setup;

use super::global_threads;

/// Score a team built from a study's final genomes over post-evaluation trials.
#[derive(clap::Args)]
pub struct Args {
    /// Study folder (its configuration, seed and final genomes are used).
    #[arg(long)]
    study: PathBuf,
    /// Team in team notation: G1x4 (four clones of generalist run 1), D2x3+C1x5 (three
    /// of dropper run 2, five of collector run 1), G1 (the generalist pair), D1+C2; or P2
    /// (coevolution run 2's pair, in a study with `coevolution.enabled`).
    #[arg(long)]
    team: String,
    /// Trials (default: the study's posteval.trials); trial k starts as the study's
    /// post-evaluation trial k.
    #[arg(long)]
    trials: Option<usize>,
    /// Objects in the source at the start (default: the study's posteval.objects).
    #[arg(long)]
    objects: Option<usize>,
    /// Write the trials as CSV (team, trial, score, start poses) to this file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite an existing --out file.
    #[arg(long)]
    force: bool,
    /// Evaluate in a changed world: `--set KEY=VALUE` for a `world.`, `robot.`,
    /// `sensors.`, `posteval.`, `model.` or `dynamic.` key (repeatable; one value each),
    /// e.g. `--set world.width=16` for a wider arena, `--set model.fidelity=dynamic` for
    /// the rigid-body level. The genomes stay the study's.
    #[arg(long, value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

/// The study's setup with `--set KEY=VALUE` overrides of evaluation keys applied.
pub fn evaluation_setup(study: &Setup, sets: &[String]) -> Result<Setup> {
    if sets.is_empty() {
        return Ok(study.clone());
    }
    let grid = experiment::overrides::Grid::parse(sets)?;
    for axis in &grid.axes {
        let section = axis.key.split('.').next().unwrap_or("");
        if !["world", "robot", "sensors", "posteval", "model", "dynamic"].contains(&section) {
            bail!(
                "--set {}: only world., robot., sensors., posteval., model. and dynamic. keys change how a team is evaluated",
                axis.key
            );
        }
        if axis.values.len() != 1 {
            bail!("--set {}: give one value", axis.key);
        }
    }
    let cell = grid.cells().remove(0);
    Ok(grid.setup(&study.config, &cell)?)
}

/// Checks an `--objects` value against the limits.
pub fn check_objects(objects: Option<usize>) -> Result<()> {
    let (lo, hi) = limits::OBJECTS;
    match objects {
        Some(n) if !(lo..=hi).contains(&n) => bail!("--objects {n}: must be in {lo}..={hi}"),
        _ => Ok(()),
    }
}

/// Checks that `team` fits its start areas with `objects` objects (before any work).
pub fn check_fits(setup: &Setup, team: &Team, objects: usize) -> Result<()> {
    post_eval::check_capacity(
        &setup.world,
        objects,
        &team.starts(),
        setup.config.posteval.trials,
    )
    .with_context(|| format!("--team {}: the team does not fit", team.name))
}

/// A `--team` value's normalised name (`C1+D2` → `D2+C1`, `P2x2` → `P2`); malformed
/// notation is an error naming the flag.
pub fn team_name(text: &str) -> Result<String> {
    Ok(Composition::parse(text).context("--team")?.name())
}

pub fn run(a: Args) -> Result<()> {
    global_threads(a.threads)?;
    check_objects(a.objects)?;
    if let Some(t) = a.trials {
        let (lo, hi) = limits::TRIALS;
        if !(lo..=hi).contains(&t) {
            bail!("--trials {t}: must be in {lo}..={hi}");
        }
    }
    if let Some(out) = &a.out {
        super::check_output_file(out, "--out", a.force)?;
    }
    let name = team_name(&a.team)?;
    let study = experiment::study::load(&a.study)?;
    let genomes = experiment::study::genomes(&study, &a.study)?;
    let setup = evaluation_setup(&study, &a.set)?;
    let team = experiment::replay::find_team(&genomes, &name).context("--team")?;
    let objects = a.objects.unwrap_or(setup.config.posteval.objects);
    let trials = a.trials.unwrap_or(setup.config.posteval.trials);
    check_fits(&setup, &team, objects)?;
    let bars = crate::progress::StudyBars::new("team");
    let weight = (team.robots.len() as f64 * setup.config.posteval.time).max(1.0) as u64;
    {
        use experiment::study::Progress;
        bars.total(trials as u64 * weight);
        bars.phase(
            &format!("team {}", team.name),
            "trials",
            trials as u64,
            weight,
            0,
        );
    }
    let tick = || experiment::study::Progress::advance(&bars, 1);
    let result = post_eval::evaluate_team(
        &setup,
        &team,
        objects,
        trials,
        setup.config.study.seed,
        &tick,
    );
    bars.finish();
    let rows = result?;
    let scores: Vec<f64> = rows.iter().map(|r| r.score).collect();
    let mean = scores.iter().sum::<f64>() / scores.len() as f64;
    if let Some(out) = &a.out {
        experiment::files::write_atomic(
            out,
            experiment::study::posteval::scores_csv(&rows).as_bytes(),
        )?;
    }
    let n = team.robots.len();
    outln!(
        "team {} ({n} robots, {objects} objects, {trials} trials of {} s, seed {}): mean {} objects in the nest, {} per robot",
        team.name,
        setup.config.posteval.time,
        setup.config.study.seed,
        short(mean),
        short(mean / n as f64)
    );
    outln!(
        "scores: {}",
        scores
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(" ")
    );
    if let Some(out) = &a.out {
        outln!("wrote {}", out.display());
    }
    Ok(())
}

/// `x` with at most three decimals, trailing zeros dropped ("1.667", "2", "0.5"): what a
/// reader needs of a mean over a few trials (the CSV keeps every digit).
fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn means_print_with_at_most_three_decimals() {
        assert_eq!(super::short(5.0 / 3.0), "1.667");
        assert_eq!(super::short(2.0), "2");
        assert_eq!(super::short(0.5), "0.5");
        assert_eq!(super::short(-0.0001), "0");
    }
}
