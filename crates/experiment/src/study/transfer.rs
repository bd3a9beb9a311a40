//! `atta transfer`: a finished study's champions and post-evaluation teams re-scored at
//! the other fidelity level (docs/model.md, "The dynamic level") on the same trial
//! conditions, to measure how much its results depend on the model.
//!
//! Items: every run's champion (the final best genome) in its own behaviour's setup over
//! the selection trials' conditions, and every post-evaluation team of the study over its
//! post-evaluation trials' conditions — each scored at the study's level and at the other.
//! One cell per item (`cells/ITEM.json`, written atomically, under the folder's lock), so a
//! stopped transfer resumes where it was; the tables (`transfer.csv`, `summary.json`,
//! `summary.md`) and the figure are built from the cells, so they are the same bytes for
//! any thread count and whether resumed or not. Never draws progress bars (reports
//! through [`Progress`]); never writes into the study folder.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sim::Role;

use super::{Progress, StudyError};
use crate::config::Setup;
use crate::files;
use crate::level::Fidelity;
use crate::post_eval::{self, Team};
use crate::stats::{self, mean};

/// Seed of the bootstrap resampling of the summary.
const BOOTSTRAP_SEED: u64 = 21;
/// Bootstrap resamples.
const RESAMPLES: usize = 10_000;

/// What `atta transfer` re-scores, at which levels, over how many trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The study folder.
    pub study: PathBuf,
    /// The study's level.
    pub from: Fidelity,
    /// The other level.
    pub to: Fidelity,
    /// Trials per item.
    pub trials: usize,
}

/// What an item is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// A run's final best genome in its own behaviour's setup.
    Champion(Role),
    /// A generalist team of one run (Gi).
    GeneralistTeam,
    /// A dropper–collector team of the same run (Di+Ci).
    SameRunPair,
    /// A dropper–collector team of two different runs (Di+Cj).
    MixedPair,
    /// A coevolved pair (Pk, with `coevolution.enabled`).
    CoevolvedPair,
}

impl Kind {
    /// The group's name in tables.
    pub fn name(self) -> String {
        match self {
            Kind::Champion(r) => format!("{r} champions"),
            Kind::GeneralistTeam => "generalist teams".into(),
            Kind::SameRunPair => "same-run dropper-collector teams".into(),
            Kind::MixedPair => "other dropper-collector teams".into(),
            Kind::CoevolvedPair => "coevolved dropper-collector teams".into(),
        }
    }
}

/// One item's scores at both levels (a cell).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Item name: `generalist-3` (champion) or the team's name (`G3`, `D1+C2`).
    pub item: String,
    /// What it is.
    pub kind: Kind,
    /// Run (champions, Gi, Di+Ci: the run; other pairs: the dropper's run).
    pub run: usize,
    /// Score of each trial at the study's level.
    pub from: Vec<f64>,
    /// Score of each trial at the other level.
    pub to: Vec<f64>,
}

/// The setup of `study` at `level`.
pub fn at_level(study: &Setup, level: Fidelity) -> Setup {
    let mut s = study.clone();
    s.config.model.fidelity = level;
    s
}

/// An item to score.
enum Job {
    Champion(Role, usize, evo::Genome),
    Team(Kind, usize, Team),
}

impl Job {
    fn name(&self) -> String {
        match self {
            Job::Champion(r, run, _) => format!("{r}-{run}"),
            Job::Team(_, _, t) => t.name.clone(),
        }
    }
}

/// Items in order: champions (generalist, dropper, collector runs), then the study's teams
/// in post-evaluation order.
fn jobs(setup: &Setup, dir: &Path) -> Result<Vec<Job>, StudyError> {
    let genomes = super::genomes(setup, dir)?;
    let mut jobs = Vec::new();
    for (role, list) in [
        (Role::Generalist, &genomes.generalist),
        (Role::Dropper, &genomes.dropper),
        (Role::Collector, &genomes.collector),
    ] {
        for (i, g) in list.iter().enumerate() {
            jobs.push(Job::Champion(role, i + 1, g.clone()));
        }
    }
    let teams = super::posteval::study_teams(setup, &genomes);
    let mut runs = Vec::new();
    for t in &teams {
        let first = |role: Role| t.robots.iter().position(|r| r.role == role);
        let comp = crate::team::Composition::parse(&t.name).ok();
        let run_of = |role: Role| {
            comp.as_ref().and_then(|c| {
                c.members()
                    .iter()
                    .find(|m| m.role == role)
                    .and_then(|m| m.run)
            })
        };
        let kind = if comp.as_ref().is_some_and(|c| c.kind() == "coevolved") {
            (Kind::CoevolvedPair, run_of(Role::Dropper).unwrap_or(0))
        } else if first(Role::Generalist).is_some() {
            (Kind::GeneralistTeam, run_of(Role::Generalist).unwrap_or(0))
        } else {
            let (d, c) = (run_of(Role::Dropper), run_of(Role::Collector));
            if d == c {
                (Kind::SameRunPair, d.unwrap_or(0))
            } else {
                (Kind::MixedPair, d.unwrap_or(0))
            }
        };
        runs.push(kind);
    }
    for (t, (kind, run)) in teams.into_iter().zip(runs) {
        jobs.push(Job::Team(kind, run, t));
    }
    Ok(jobs)
}

/// Scores of `job` over `trials` trials at `setup`'s level.
fn score(
    setup: &Setup,
    job: &Job,
    trials: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<f64>, StudyError> {
    let master = setup.config.study.seed;
    Ok(match job {
        Job::Champion(role, _, g) => {
            let mut s = setup.clone();
            s.config.posteval.selection_trials = trials;
            post_eval::selection_scores_with(&s, *role, std::slice::from_ref(g), master, tick)
                .remove(0)
        }
        Job::Team(_, _, t) => {
            let objects = setup.config.posteval.objects;
            post_eval::evaluate_team(setup, t, objects, trials, master, tick)?
                .into_iter()
                .map(|r| r.score)
                .collect()
        }
    })
}

/// A finished transfer: its summary and its cells in item order (also in
/// `transfer.csv`); the figure is drawn by [`crate::report::transfer::write`].
#[derive(Debug, Clone)]
pub struct Transfer {
    /// The summary (also `summary.json`).
    pub summary: Summary,
    /// Every item's scores at both levels.
    pub cells: Vec<Cell>,
}

/// The transfer folder's manifest.
const MANIFEST: &str = "transfer.json";

/// Runs (or resumes) the transfer of `plan` into `out`; returns its summary and cells (the
/// caller draws the figure, [`crate::report::transfer::write`]).
/// `resume`: continue a folder this plan started; otherwise `out` must be empty or absent.
pub fn run(
    plan: &Plan,
    out: &Path,
    resume: bool,
    progress: &dyn Progress,
) -> Result<Transfer, StudyError> {
    let study = super::load(&plan.study)?;
    if study.config.model.fidelity != plan.from || plan.from == plan.to {
        return Err(StudyError::Invalid(format!(
            "the study runs at the {} level: transfer it to the other level",
            study.config.model.fidelity
        )));
    }
    let from = study.clone();
    // The other level's configuration must be valid too (e.g. the [dynamic] section).
    let to = at_level(&study, plan.to).config.validate(
        &format!("{} at the {} level", plan.study.display(), plan.to),
        None,
    )?;
    let jobs = jobs(&study, &plan.study)?;
    let manifest = out.join(MANIFEST);
    let _lock = files::FolderLock::acquire(out)?;
    let plan_json = serde_json::to_string_pretty(plan).expect("plan serialises") + "\n";
    if manifest.is_file() {
        if !resume {
            return Err(StudyError::NotEmpty(out.into()));
        }
        let text = std::fs::read_to_string(&manifest)
            .map_err(|e| StudyError::Invalid(format!("cannot read {}: {e}", manifest.display())))?;
        if text != plan_json {
            return Err(StudyError::Mismatch(
                out.into(),
                "transfer.json (study, levels or trials)",
            ));
        }
    } else {
        let busy = std::fs::read_dir(out)
            .map(|d| {
                d.filter_map(Result::ok)
                    .any(|e| !e.file_name().to_string_lossy().starts_with('.'))
            })
            .unwrap_or(false);
        if busy {
            return Err(StudyError::NotEmpty(out.into()));
        }
        files::write_atomic(&manifest, plan_json.as_bytes())?;
    }
    let weight = |job: &Job| -> u64 {
        let robots = match job {
            Job::Champion(..) => 1.0,
            Job::Team(_, _, t) => t.robots.len() as f64,
        };
        let t = match job {
            Job::Champion(r, ..) => study.config.behaviour(*r).eval_time,
            Job::Team(..) => study.config.posteval.time,
        };
        (robots * t).max(1.0) as u64
    };
    let total: u64 = jobs
        .iter()
        .map(|j| 2 * plan.trials as u64 * weight(j))
        .sum();
    progress.total(total);
    let mut cells = Vec::new();
    for (k, job) in jobs.iter().enumerate() {
        let name = job.name();
        let path = out.join("cells").join(format!("{name}.json"));
        progress.message(&format!("item {}/{}", k + 1, jobs.len()));
        if path.is_file() {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| StudyError::Invalid(format!("cannot read {}: {e}", path.display())))?;
            let cell: Cell = serde_json::from_str(&text).map_err(|e| {
                StudyError::Invalid(format!("{}: not a transfer cell: {e}", path.display()))
            })?;
            if cell.item != name || cell.from.len() != plan.trials || cell.to.len() != plan.trials {
                return Err(StudyError::Invalid(format!(
                    "{}: holds another item or trial count; delete it to recompute it",
                    path.display()
                )));
            }
            progress.skip(2 * plan.trials as u64 * weight(job));
            cells.push(cell);
            continue;
        }
        let w = weight(job);
        let tick = || progress.advance(1);
        progress.phase(
            &format!("{name} ({})", plan.from),
            "trials",
            plan.trials as u64,
            w,
            0,
        );
        let a = score(&from, job, plan.trials, &tick)?;
        progress.phase(
            &format!("{name} ({})", plan.to),
            "trials",
            plan.trials as u64,
            w,
            0,
        );
        let b = score(&to, job, plan.trials, &tick)?;
        let (kind, run) = match job {
            Job::Champion(r, run, _) => (Kind::Champion(*r), *run),
            Job::Team(kind, run, _) => (*kind, *run),
        };
        let cell = Cell {
            item: name,
            kind,
            run,
            from: a,
            to: b,
        };
        files::write_atomic(&path, &files::pretty_json(&cell))?;
        cells.push(cell);
    }
    let summary = write_tables(plan, out, &cells)?;
    Ok(Transfer { summary, cells })
}

/// A group of items in the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Group {
    /// The group's name.
    pub group: String,
    /// Items (one per run, or per dropper–collector combination).
    pub items: usize,
    /// Mean over items of each item's mean score at the study's level.
    pub mean_from: f64,
    /// Same at the other level.
    pub mean_to: f64,
    /// mean_to − mean_from.
    pub difference: f64,
    /// 95 % percentile-bootstrap interval of the mean paired difference over items.
    pub difference_ci95: [f64; 2],
}

/// The study's comparison (generalist teams against same-run dropper–collector teams) at
/// one level.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The level.
    pub level: Fidelity,
    /// Mean of the generalist teams' means.
    pub generalist_mean: f64,
    /// Mean of the same-run dropper–collector teams' means.
    pub specialist_mean: f64,
    /// Two-sided Mann–Whitney U p-value (team means, one per run).
    pub p_value: f64,
    /// Vargha–Delaney A12 of generalist over specialist teams.
    pub a12: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// What was done.
    pub plan: Plan,
    /// Per group.
    pub groups: Vec<Group>,
    /// The study's comparison at each level.
    pub comparison: [Comparison; 2],
    /// Whether the sign of (generalist − specialist) — positive, negative or zero — is the
    /// same at both levels.
    pub keeps_direction: bool,
    /// Whether p < 0.05 holds at both levels or at neither.
    pub keeps_significance: bool,
}

/// The summary of `cells`.
fn summarise(plan: &Plan, cells: &[Cell]) -> Summary {
    let kinds = [
        Kind::Champion(Role::Generalist),
        Kind::Champion(Role::Dropper),
        Kind::Champion(Role::Collector),
        Kind::GeneralistTeam,
        Kind::SameRunPair,
        Kind::MixedPair,
        Kind::CoevolvedPair,
    ];
    let mut groups = Vec::new();
    for (i, kind) in kinds.into_iter().enumerate() {
        let of: Vec<&Cell> = cells.iter().filter(|c| c.kind == kind).collect();
        if of.is_empty() {
            continue;
        }
        let a: Vec<f64> = of.iter().map(|c| mean(&c.from)).collect();
        let b: Vec<f64> = of.iter().map(|c| mean(&c.to)).collect();
        let d: Vec<f64> = b.iter().zip(&a).map(|(y, x)| y - x).collect();
        groups.push(Group {
            group: kind.name(),
            items: of.len(),
            mean_from: mean(&a),
            mean_to: mean(&b),
            difference: mean(&d),
            difference_ci95: stats::bootstrap_mean_ci(
                &d,
                RESAMPLES,
                0.95,
                BOOTSTRAP_SEED + i as u64,
            ),
        });
    }
    let side = |kind: Kind, to: bool| -> Vec<f64> {
        cells
            .iter()
            .filter(|c| c.kind == kind)
            .map(|c| mean(if to { &c.to } else { &c.from }))
            .collect()
    };
    let compare = |to: bool| {
        let g = side(Kind::GeneralistTeam, to);
        let s = side(Kind::SameRunPair, to);
        Comparison {
            level: if to { plan.to } else { plan.from },
            generalist_mean: mean(&g),
            specialist_mean: mean(&s),
            p_value: stats::mann_whitney(&g, &s).p_value,
            a12: stats::a12(&g, &s),
        }
    };
    let comparison = [compare(false), compare(true)];
    let sign = |c: &Comparison| {
        let d = c.generalist_mean - c.specialist_mean;
        (d > 0.0) as i8 - (d < 0.0) as i8
    };
    let significant = |c: &Comparison| c.p_value < 0.05;
    Summary {
        plan: plan.clone(),
        keeps_direction: sign(&comparison[0]) == sign(&comparison[1]),
        keeps_significance: significant(&comparison[0]) == significant(&comparison[1]),
        groups,
        comparison,
    }
}

/// `transfer.csv`: one row per item and trial with both levels' scores.
pub fn transfer_csv(plan: &Plan, cells: &[Cell]) -> String {
    let mut s = format!(
        "item,group,run,trial,{}_score,{}_score\n",
        plan.from, plan.to
    );
    for c in cells {
        for (t, (a, b)) in c.from.iter().zip(&c.to).enumerate() {
            s.push_str(&format!(
                "{},{},{},{t},{a},{b}\n",
                c.item,
                c.kind.name(),
                c.run
            ));
        }
    }
    s
}

/// `summary.md`.
pub fn summary_md(s: &Summary) -> String {
    let (f, t) = (s.plan.from, s.plan.to);
    let mut md = format!(
        "# Transfer from the {f} to the {t} level\n\nStudy `{}`, {} trials per item (the study's trial conditions). A group's mean is over its items (runs), each item's score its mean over the trials; the difference is {t} − {f} with a 95 % bootstrap interval over items.\n\n| group | items | {f} | {t} | difference | 95 % CI |\n|---|---|---|---|---|---|\n",
        s.plan.study.display(),
        s.plan.trials
    );
    for g in &s.groups {
        md.push_str(&format!(
            "| {} | {} | {:.3} | {:.3} | {:+.3} | [{:+.3}, {:+.3}] |\n",
            g.group,
            g.items,
            g.mean_from,
            g.mean_to,
            g.difference,
            g.difference_ci95[0],
            g.difference_ci95[1]
        ));
    }
    md.push_str("\nThe study's comparison, generalist teams against same-run dropper-collector teams (Mann-Whitney U on team means, A12 of generalist over specialist):\n\n| level | generalist | specialist | p | A12 |\n|---|---|---|---|---|\n");
    for c in &s.comparison {
        md.push_str(&format!(
            "| {} | {:.3} | {:.3} | {:.4} | {:.3} |\n",
            c.level, c.generalist_mean, c.specialist_mean, c.p_value, c.a12
        ));
    }
    md.push_str(&format!(
        "\nDirection kept: {}. Significance (p < 0.05) kept: {}.\n",
        if s.keeps_direction { "yes" } else { "no" },
        if s.keeps_significance { "yes" } else { "no" }
    ));
    md
}

/// Writes `transfer.csv`, `summary.json` and `summary.md` from `cells`; returns the
/// summary.
fn write_tables(plan: &Plan, out: &Path, cells: &[Cell]) -> Result<Summary, StudyError> {
    let summary = summarise(plan, cells);
    files::write_atomic(
        &out.join("transfer.csv"),
        transfer_csv(plan, cells).as_bytes(),
    )?;
    files::write_atomic(&out.join("summary.json"), &files::pretty_json(&summary))?;
    files::write_atomic(&out.join("summary.md"), summary_md(&summary).as_bytes())?;
    Ok(summary)
}
