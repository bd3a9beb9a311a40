//! A study: evolution runs of every behaviour, then team post-evaluation, statistics,
//! figures and a summary, all in one folder.
//!
//! ```text
//! DIR/config.toml                          resolved configuration of the study
//! DIR/study.json                           seed, runs per behaviour, atta version
//! DIR/evolution/<behaviour>/run-<k>/       run folders (see `run`)
//! DIR/posteval/selection.csv               mean single-robot fitness of droppers/collectors
//! DIR/posteval/scores.csv                  one row per (team, trial), with start poses
//! DIR/summary.md, DIR/summary.json         tables and the generalist vs specialist test
//! DIR/figures/fitness.{png,svg}            best fitness per generation
//! DIR/figures/posteval.{png,svg}           score distribution per team
//! ```

use std::path::{Path, PathBuf};

use evo::Genome;
use serde::{Deserialize, Serialize};
use sim::Role;

use crate::config::{Config, ConfigFileError, Setup};
use crate::figures::{self, FigureError, FitnessPanel, TeamScores};
use crate::files::{self, FileError, FolderLock};
use crate::post_eval::{self, Team, TrialScore};
use crate::run::{self, RunError, RunSpec};
use crate::stats::{self, Describe, MannWhitney};

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// File problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// A run failed or is missing.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The study's configuration is unusable.
    #[error(transparent)]
    Config(#[from] ConfigFileError),
    /// Figure problem.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// Folder already in use.
    #[error("study folder {0} exists and is not empty; pass --resume to continue it")]
    NotEmpty(PathBuf),
    /// Resume with another configuration.
    #[error("cannot resume study {0}: its config.toml differs from the current configuration: {1} (a resumed study keeps its configuration)")]
    Mismatch(PathBuf, String),
    /// The folder is locked by another process.
    #[error(transparent)]
    Folder(#[from] files::FolderError),
    /// Not a study folder.
    #[error("{0} is not a study folder (no config.toml and study.json); create one with `atta reproduce`")]
    NotAStudy(PathBuf),
    /// A placement failed (cannot happen after validation).
    #[error("post-evaluation start placement failed: {0}")]
    Placement(#[from] sim::PlacementError),
    /// Post-evaluation results already exist.
    #[error("{0} already exists; pass --force to recompute the post-evaluation")]
    PostEvalExists(PathBuf),
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyManifest {
    /// atta version.
    pub atta_version: String,
    /// Master seed.
    pub seed: u64,
    /// Runs per behaviour.
    pub runs: usize,
}

/// Path of run `k` (1-based) of `role` in study `dir`.
pub fn run_dir(dir: &Path, role: Role, k: u64) -> PathBuf {
    dir.join("evolution")
        .join(role.name())
        .join(format!("run-{k}"))
}

/// All runs of a study, in the order they are evolved.
pub fn runs(setup: &Setup) -> Vec<RunSpec> {
    let seed = setup.config.study.seed;
    Role::ALL
        .iter()
        .flat_map(|&role| {
            (1..=setup.config.study.runs as u64).map(move |run| RunSpec { role, run, seed })
        })
        .collect()
}

/// Names a study folder may hold before its `study.json` is in place (the start-up
/// window): such a folder counts as empty.
fn only_startup_leftovers(names: &[String]) -> bool {
    names
        .iter()
        .all(|n| n == "config.toml" || files::is_temp_name(n))
}

/// Locks the study folder `dir`, creates it (or checks it, on resume) and writes its
/// config and `study.json` (last: a folder without it counts as empty). The returned lock
/// must be held while the study is written; a second writer gets an error naming the
/// holder.
pub fn prepare(setup: &Setup, dir: &Path, resume: bool) -> Result<FolderLock, StudyError> {
    let text = setup.config.to_toml();
    let lock = FolderLock::acquire(dir)?;
    let names = files::entries(dir);
    if dir.join("study.json").is_file() {
        if !resume {
            return Err(StudyError::NotEmpty(dir.into()));
        }
        let path = dir.join("config.toml");
        let found =
            std::fs::read_to_string(&path).map_err(|e| FileError::new("cannot read", &path, e))?;
        let found = Config::from_toml(&found, &path.display().to_string())?;
        let diffs = crate::config::differences(&found, &setup.config);
        if !diffs.is_empty() {
            return Err(StudyError::Mismatch(dir.into(), diffs.join("; ")));
        }
        files::remove_temp_files(dir)?;
    } else if !names.is_empty() {
        if !only_startup_leftovers(&names) {
            return Err(if resume {
                StudyError::NotAStudy(dir.into())
            } else {
                StudyError::NotEmpty(dir.into())
            });
        }
        // An interrupted start-up: the folder counts as empty.
        for n in &names {
            files::remove_file(&dir.join(n))?;
        }
    }
    let m = StudyManifest {
        atta_version: env!("CARGO_PKG_VERSION").into(),
        seed: setup.config.study.seed,
        runs: setup.config.study.runs,
    };
    for (name, bytes) in [
        ("config.toml", text.into_bytes()),
        ("study.json", files::pretty_json(&m)),
    ] {
        let path = dir.join(name);
        if std::fs::read(&path).ok().as_ref() != Some(&bytes) {
            files::write_atomic(&path, &bytes)?;
        }
    }
    Ok(lock)
}

/// Locks an existing study folder for writing (post-evaluation).
pub fn lock(dir: &Path) -> Result<FolderLock, StudyError> {
    if !dir.join("config.toml").is_file() {
        return Err(StudyError::NotAStudy(dir.into()));
    }
    Ok(FolderLock::acquire(dir)?)
}

/// Loads the setup of an existing study folder.
pub fn load(dir: &Path) -> Result<Setup, StudyError> {
    let path = dir.join("config.toml");
    if !path.is_file() {
        return Err(StudyError::NotAStudy(dir.into()));
    }
    let (cfg, text) = Config::load(&path)?;
    Ok(cfg.validate(&path.display().to_string(), Some(&text))?)
}

/// Per-behaviour evolution summary.
#[derive(Clone, Debug, Serialize)]
pub struct EvolutionSummary {
    /// Behaviour.
    pub behaviour: Role,
    /// Per generation: mean, min and max over runs of the best fitness.
    pub per_generation: Vec<GenerationSpread>,
    /// Final best fitness of each run.
    pub final_best: Vec<f64>,
    /// Mean / min / max of `final_best`.
    pub final_mean: f64,
    /// Minimum of `final_best`.
    pub final_min: f64,
    /// Maximum of `final_best`.
    pub final_max: f64,
}

/// Spread over runs of one generation's best fitness.
#[derive(Clone, Debug, Serialize)]
pub struct GenerationSpread {
    /// Generation.
    pub generation: usize,
    /// Mean over runs.
    pub mean: f64,
    /// Minimum over runs.
    pub min: f64,
    /// Maximum over runs.
    pub max: f64,
}

/// A team's post-evaluation summary.
#[derive(Clone, Debug, Serialize)]
pub struct TeamSummary {
    /// Team name.
    pub team: String,
    /// `generalist`, `in-order` (Di+Ci), or `combination` (Di+Cj, i ≠ j).
    pub kind: String,
    /// Whether this is the best dropper with the best collector.
    pub best_pair: bool,
    /// Score statistics.
    #[serde(flatten)]
    pub stats: Describe,
    /// Scores per trial.
    pub scores: Vec<f64>,
}

/// A two-group comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// What is compared.
    pub label: String,
    /// First group (generalist pairs).
    pub a: Describe,
    /// Second group.
    pub b: Describe,
    /// Mann–Whitney U test of a vs b.
    pub mann_whitney: MannWhitney,
    /// Vargha–Delaney A12 of a over b.
    pub a12: f64,
    /// Conventional size of the effect.
    pub a12_magnitude: String,
}

impl Comparison {
    fn of(label: &str, a: &[f64], b: &[f64]) -> Comparison {
        let a12 = stats::a12(a, b);
        Comparison {
            label: label.into(),
            a: Describe::of(a),
            b: Describe::of(b),
            mann_whitney: stats::mann_whitney(a, b),
            a12,
            a12_magnitude: stats::a12_magnitude(a12).into(),
        }
    }
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Master seed.
    pub seed: u64,
    /// Runs per behaviour.
    pub runs: usize,
    /// Evolution, per behaviour.
    pub evolution: Vec<EvolutionSummary>,
    /// Mean single-robot fitness of each dropper run over the selection trials.
    pub dropper_selection: Vec<f64>,
    /// Same for collectors.
    pub collector_selection: Vec<f64>,
    /// Name of the best-dropper + best-collector team.
    pub best_pair: String,
    /// Teams in evaluation order.
    pub teams: Vec<TeamSummary>,
    /// Generalist pairs vs in-order dropper–collector pairs (the study's question), then
    /// vs the best pair and vs all combinations.
    pub comparisons: Vec<Comparison>,
}

/// The finished runs of `role`, each checked ([`run::verify`]: its manifest, its
/// configuration and the files its checkpoint committed).
pub fn finished_runs(
    setup: &Setup,
    dir: &Path,
    role: Role,
) -> Result<Vec<run::Finished>, StudyError> {
    let seed = setup.config.study.seed;
    (1..=setup.config.study.runs as u64)
        .map(|k| {
            let spec = RunSpec { role, run: k, seed };
            Ok(run::verify(&run_dir(dir, role, k), setup, &spec)?)
        })
        .collect()
}

fn final_genomes(setup: &Setup, dir: &Path, role: Role) -> Result<Vec<Genome>, StudyError> {
    Ok(finished_runs(setup, dir, role)?
        .into_iter()
        .map(|f| f.best)
        .collect())
}

fn scores_csv(rows: &[TrialScore]) -> String {
    let mut s = String::from(
        "team,trial,score,nest_robot_x_m,nest_robot_y_m,nest_robot_theta_rad,source_robot_x_m,source_robot_y_m,source_robot_theta_rad\n",
    );
    for r in rows {
        let (a, b) = (r.start_nest, r.start_source);
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            r.team, r.trial, r.score, a.x, a.y, a.theta, b.x, b.y, b.theta
        ));
    }
    s
}

/// The teams of a study (needs its finished runs).
pub fn teams(setup: &Setup, dir: &Path) -> Result<Vec<Team>, StudyError> {
    let g = final_genomes(setup, dir, Role::Generalist)?;
    let d = final_genomes(setup, dir, Role::Dropper)?;
    let c = final_genomes(setup, dir, Role::Collector)?;
    Ok(post_eval::study_teams(&g, &d, &c))
}

/// Post-evaluates a study whose runs are finished, writes `posteval/`, the summary and the
/// figures, and returns the summary.
pub fn post_evaluate(setup: &Setup, dir: &Path, force: bool) -> Result<Summary, StudyError> {
    let scores_path = dir.join("posteval").join("scores.csv");
    if scores_path.exists() && !force {
        return Err(StudyError::PostEvalExists(scores_path));
    }
    let seed = setup.config.study.seed;
    let k = setup.config.study.runs;
    let d = final_genomes(setup, dir, Role::Dropper)?;
    let c = final_genomes(setup, dir, Role::Collector)?;
    let d_sel = post_eval::selection_means(setup, Role::Dropper, &d, seed);
    let c_sel = post_eval::selection_means(setup, Role::Collector, &c, seed);
    let (bd, bc) = (post_eval::argmax(&d_sel), post_eval::argmax(&c_sel));
    let best_pair = format!("D{}+C{}", bd + 1, bc + 1);
    let teams = teams(setup, dir)?;
    let rows = post_eval::evaluate_teams(setup, &teams, seed)?;

    let mut sel = String::from("behaviour,run,mean_fitness,best\n");
    for (role, means, best) in [(Role::Dropper, &d_sel, bd), (Role::Collector, &c_sel, bc)] {
        for (i, m) in means.iter().enumerate() {
            sel.push_str(&format!("{role},{},{m},{}\n", i + 1, i == best));
        }
    }
    files::write_atomic(&dir.join("posteval").join("selection.csv"), sel.as_bytes())?;
    files::write_atomic(&scores_path, scores_csv(&rows).as_bytes())?;

    let team_summaries: Vec<TeamSummary> = teams
        .iter()
        .map(|t| {
            let scores: Vec<f64> = rows
                .iter()
                .filter(|r| r.team == t.name)
                .map(|r| r.score)
                .collect();
            let kind = if t.nest.0 == Role::Generalist {
                "generalist"
            } else {
                let (di, ci) = t
                    .name
                    .trim_start_matches('D')
                    .split_once("+C")
                    .unwrap_or(("", "-"));
                if di == ci {
                    "in-order"
                } else {
                    "combination"
                }
            };
            TeamSummary {
                team: t.name.clone(),
                kind: kind.into(),
                best_pair: t.name == best_pair,
                stats: Describe::of(&scores),
                scores,
            }
        })
        .collect();
    let pool = |f: &dyn Fn(&TeamSummary) -> bool| -> Vec<f64> {
        team_summaries
            .iter()
            .filter(|t| f(t))
            .flat_map(|t| t.scores.iter().copied())
            .collect()
    };
    let g_scores = pool(&|t| t.kind == "generalist");
    let comparisons = vec![
        Comparison::of(
            "generalist pairs vs in-order dropper-collector pairs",
            &g_scores,
            &pool(&|t| t.kind == "in-order"),
        ),
        Comparison::of(
            "generalist pairs vs best dropper + best collector",
            &g_scores,
            &pool(&|t| t.best_pair),
        ),
        Comparison::of(
            "generalist pairs vs all dropper-collector combinations",
            &g_scores,
            &pool(&|t| t.kind != "generalist"),
        ),
    ];
    let mut evolution = Vec::new();
    let mut panels = Vec::new();
    for role in Role::ALL {
        let histories: Vec<Vec<f64>> = finished_runs(setup, dir, role)?
            .iter()
            .map(|f| f.history.iter().map(|s| s.best).collect())
            .collect();
        let gens = histories.iter().map(Vec::len).min().unwrap_or(0);
        let per_generation = (0..gens)
            .map(|g| {
                let v: Vec<f64> = histories.iter().map(|h| h[g]).collect();
                GenerationSpread {
                    generation: g,
                    mean: v.iter().sum::<f64>() / v.len() as f64,
                    min: v.iter().copied().fold(f64::INFINITY, f64::min),
                    max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                }
            })
            .collect();
        let final_best: Vec<f64> = histories.iter().filter_map(|h| h.last().copied()).collect();
        let b = setup.behaviour(role);
        panels.push(FitnessPanel {
            title: format!(
                "{role} ({} s, {} objects)",
                b.params.eval_time, b.params.objects
            ),
            y_label: format!("best fitness (objects in {})", b.params.fitness_area),
            runs: histories,
            y_max: b.params.objects as f64 + 1.6,
            y_top: b.params.objects as f64,
        });
        evolution.push(EvolutionSummary {
            behaviour: role,
            per_generation,
            final_mean: final_best.iter().sum::<f64>() / final_best.len().max(1) as f64,
            final_min: final_best.iter().copied().fold(f64::INFINITY, f64::min),
            final_max: final_best.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            final_best,
        });
    }
    let summary = Summary {
        seed,
        runs: k,
        evolution,
        dropper_selection: d_sel,
        collector_selection: c_sel,
        best_pair,
        teams: team_summaries,
        comparisons,
    };
    files::write_atomic(&dir.join("summary.json"), &files::pretty_json(&summary))?;
    files::write_atomic(
        &dir.join("summary.md"),
        summary_markdown(setup, &summary).as_bytes(),
    )?;
    let fig_dir = dir.join("figures");
    figures::fitness(&fig_dir, &panels)?;
    let team_scores: Vec<TeamScores> = if summary.teams.len() <= MAX_TEAMS_SHOWN {
        summary
            .teams
            .iter()
            .map(|t| TeamScores {
                name: if t.best_pair {
                    format!("{}*", t.team)
                } else {
                    t.team.clone()
                },
                scores: t.scores.clone(),
                group: kind_group(&t.kind),
            })
            .collect()
    } else {
        pooled_groups(&summary)
            .into_iter()
            .map(|(name, group, scores)| TeamScores {
                name,
                scores,
                group,
            })
            .collect()
    };
    figures::posteval(
        &fig_dir,
        &team_scores,
        &format!(
            "Post-evaluation: {} trials of {} s per team, 2 robots, {} objects (* = best dropper + best collector)",
            setup.config.posteval.trials, setup.config.posteval.time, setup.config.posteval.objects
        ),
        setup.config.posteval.objects as f64,
    )?;
    Ok(summary)
}

/// Studies with more teams than this show pooled groups in the figure and the printed
/// table (every team stays in `summary.md` and `summary.json`).
const MAX_TEAMS_SHOWN: usize = 24;

/// Colour group of a team kind in the post-evaluation figure.
fn kind_group(kind: &str) -> usize {
    match kind {
        "generalist" => 0,
        "in-order" => 1,
        _ => 2,
    }
}

/// Pooled trial scores of the generalist pairs, the in-order pairs, the best pair and the
/// other combinations (without the best pair): (label, colour group, scores).
fn pooled_groups(s: &Summary) -> Vec<(String, usize, Vec<f64>)> {
    let pool = |f: &dyn Fn(&TeamSummary) -> bool| -> (usize, Vec<f64>) {
        let teams: Vec<&TeamSummary> = s.teams.iter().filter(|t| f(t)).collect();
        (
            teams.len(),
            teams
                .iter()
                .flat_map(|t| t.scores.iter().copied())
                .collect(),
        )
    };
    let mut out = Vec::new();
    for (label, kind) in [("G pairs", "generalist"), ("Di+Ci", "in-order")] {
        let (n, scores) = pool(&|t| t.kind == kind);
        out.push((format!("{label} ({n} teams)"), kind_group(kind), scores));
    }
    // The best pair in the colour of what it is (a same-run pair or another combination),
    // and not counted again among the other combinations.
    let (_, best) = pool(&|t| t.best_pair);
    let best_group = s
        .teams
        .iter()
        .find(|t| t.best_pair)
        .map_or(2, |t| kind_group(&t.kind));
    out.push((format!("{}*", s.best_pair), best_group, best));
    let (n, other) = pool(&|t| t.kind == "combination" && !t.best_pair);
    if n > 0 {
        out.push((format!("other Di+Cj ({n} teams)"), 2, other));
    }
    out
}

/// A p-value: four decimals, or scientific notation below 1e-4.
fn p_value(p: f64) -> String {
    if p < 1e-4 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

fn num(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e9 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// A team's row: name (the best pair wrapped in `before`/`after`), kind, mean, median,
/// IQR, min, max.
fn team_cells(t: &TeamSummary, before: &str, after: &str) -> [String; 7] {
    let name = if t.best_pair {
        format!("{before}{}{after}", t.team)
    } else {
        t.team.clone()
    };
    [
        name,
        t.kind.clone(),
        format!("{:.2}", t.stats.mean),
        num(t.stats.median),
        num(t.stats.iqr),
        num(t.stats.min),
        num(t.stats.max),
    ]
}

/// The team and comparison tables, as printed at the end of `atta reproduce`.
pub fn summary_table(s: &Summary) -> String {
    let mut out = String::new();
    if s.teams.len() <= MAX_TEAMS_SHOWN {
        out.push_str(&format!(
            "{:<10} {:<12} {:>6} {:>7} {:>6} {:>5} {:>5}\n",
            "team", "kind", "mean", "median", "IQR", "min", "max"
        ));
        for t in &s.teams {
            let c = team_cells(t, "", "*");
            out.push_str(&format!(
                "{:<10} {:<12} {:>6} {:>7} {:>6} {:>5} {:>5}\n",
                c[0], c[1], c[2], c[3], c[4], c[5], c[6]
            ));
        }
    } else {
        out.push_str(&format!(
            "{:<24} {:>6} {:>7} {:>6} {:>5} {:>5}\n",
            "teams (trials pooled)", "mean", "median", "IQR", "min", "max"
        ));
        for (label, _, scores) in pooled_groups(s) {
            let d = Describe::of(&scores);
            out.push_str(&format!(
                "{:<24} {:>6.2} {:>7} {:>6} {:>5} {:>5}\n",
                label,
                d.mean,
                num(d.median),
                num(d.iqr),
                num(d.min),
                num(d.max)
            ));
        }
        out.push_str(&format!(
            "({} teams, pooled here; every team in summary.md)\n",
            s.teams.len()
        ));
    }
    out.push_str("(* best dropper + best collector)\n\n");
    for c in &s.comparisons {
        out.push_str(&format!(
            "{}: mean {:.2} vs {:.2}, U = {}, p = {}, A12 = {:.3} ({})\n",
            c.label,
            c.a.mean,
            c.b.mean,
            c.mann_whitney.u_x,
            p_value(c.mann_whitney.p_value),
            c.a12,
            c.a12_magnitude
        ));
    }
    out
}

fn summary_markdown(setup: &Setup, s: &Summary) -> String {
    let mut md = String::new();
    md.push_str("# atta study summary\n\n");
    md.push_str(&format!(
        "Seed {}, {} runs per behaviour, population {}, {} generations; post-evaluation: {} trials of {} s per team.\n\n",
        s.seed, s.runs, setup.ea.population, setup.ea.generations, setup.config.posteval.trials, setup.config.posteval.time
    ));
    md.push_str("## Evolution: best fitness of the last generation\n\n| behaviour | runs | mean | min | max |\n|---|---|---|---|---|\n");
    for e in &s.evolution {
        let runs: Vec<String> = e.final_best.iter().map(|v| num(*v)).collect();
        md.push_str(&format!(
            "| {} | {} | {:.2} | {} | {} |\n",
            e.behaviour,
            runs.join(", "),
            e.final_mean,
            num(e.final_min),
            num(e.final_max)
        ));
    }
    md.push_str(&format!(
        "\n## Selection of the best dropper and collector\n\nMean single-robot fitness over {} fresh trials of their own setup.\n\n| run | dropper | collector |\n|---|---|---|\n",
        setup.config.posteval.selection_trials
    ));
    for i in 0..s.runs {
        md.push_str(&format!(
            "| {} | {:.2} | {:.2} |\n",
            i + 1,
            s.dropper_selection.get(i).copied().unwrap_or(f64::NAN),
            s.collector_selection.get(i).copied().unwrap_or(f64::NAN)
        ));
    }
    md.push_str(&format!(
        "\nBest pair: **{}**.\n\n## Post-evaluation (objects in the nest)\n\n",
        s.best_pair
    ));
    md.push_str(
        "| team | kind | mean | median | IQR | min | max |\n|---|---|---|---|---|---|---|\n",
    );
    for t in &s.teams {
        md.push_str(&format!("| {} |\n", team_cells(t, "**", "**").join(" | ")));
    }
    md.push_str("\n## Generalists vs specialists\n\nTwo-sided Mann–Whitney U test (normal approximation, tie- and continuity-corrected) on all trial scores; A12 = P(generalist pair scores higher), ties ½.\n\n| comparison | n | mean | n | mean | U | p | A12 |\n|---|---|---|---|---|---|---|---|\n");
    for c in &s.comparisons {
        md.push_str(&format!(
            "| {} | {} | {:.2} | {} | {:.2} | {} | {} | {:.3} ({}) |\n",
            c.label,
            c.a.n,
            c.a.mean,
            c.b.n,
            c.b.mean,
            c.mann_whitney.u_x,
            p_value(c.mann_whitney.p_value),
            c.a12,
            c.a12_magnitude
        ));
    }
    md.push_str("\n![fitness](figures/fitness.png)\n\n![post-evaluation](figures/posteval.png)\n");
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn team(name: &str, kind: &str, scores: Vec<f64>) -> TeamSummary {
        TeamSummary {
            team: name.into(),
            kind: kind.into(),
            best_pair: name == "D2+C1",
            stats: Describe::of(&scores),
            scores,
        }
    }

    fn summary(k: usize) -> Summary {
        let mut teams = Vec::new();
        for i in 1..=k {
            teams.push(team(&format!("G{i}"), "generalist", vec![4.0, 5.0]));
        }
        for i in 1..=k {
            for j in 1..=k {
                let kind = if i == j { "in-order" } else { "combination" };
                teams.push(team(
                    &format!("D{i}+C{j}"),
                    kind,
                    vec![(i + j) as f64 % 7.0],
                ));
            }
        }
        Summary {
            seed: 1,
            runs: k,
            evolution: Vec::new(),
            dropper_selection: vec![0.0; k],
            collector_selection: vec![0.0; k],
            best_pair: "D2+C1".into(),
            teams,
            comparisons: Vec::new(),
        }
    }

    #[test]
    fn small_studies_list_every_team_and_large_ones_pool_them() {
        let small = summary_table(&summary(3));
        assert!(
            small.contains("D3+C3") && small.contains("D2+C1*"),
            "{small}"
        );
        assert_eq!(
            small
                .lines()
                .filter(|l| l.starts_with('G') || l.starts_with('D'))
                .count(),
            12
        );
        let s = summary(10);
        let large = summary_table(&s);
        assert!(
            large.contains("G pairs (10 teams)") && large.contains("Di+Ci (10 teams)"),
            "{large}"
        );
        assert!(
            large.contains("other Di+Cj (89 teams)") && large.contains("D2+C1*"),
            "{large}"
        );
        assert!(large.lines().count() < 12, "{large}");
        // The best pair (D2+C1, another combination) is coloured as one and not counted
        // again among the other combinations.
        let groups = pooled_groups(&s);
        assert_eq!(
            groups.iter().map(|g| g.2.len()).collect::<Vec<_>>(),
            [20, 10, 1, 89]
        );
        assert_eq!(groups.iter().map(|g| g.1).collect::<Vec<_>>(), [0, 1, 2, 2]);
    }

    #[test]
    fn tiny_p_values_are_shown_in_scientific_notation() {
        assert_eq!(p_value(3.9e-8), "3.90e-8");
        assert_eq!(p_value(0.21634), "0.2163");
    }
}
