//! The post-evaluation every study design shares: given the best genomes of K runs per
//! behaviour, pick the best dropper and collector by selection trials, run every team's
//! trials (generalist pairs G1..GK, every dropper–collector pair Di+Cj), summarise each
//! team, and compare generalist pairs with dropper–collector pairs on team means — the
//! evolutionary run, not the trial, is the unit of replication.

use std::path::Path;

use evo::seed::{self, Purpose};
use evo::Genome;
use serde::Serialize;
use sim::Role;

use super::{Progress, StudyError};
use crate::config::Setup;
use crate::files;
use crate::post_eval::{self, TrialScore};
use crate::stats::{self, Describe, MannWhitney};

/// Bootstrap resamples of the confidence interval of a difference in means.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;
/// Seed-derivation tag of the bootstrap streams.
const BOOTSTRAP_TAG: u64 = 30;

/// The best genome of each run, per behaviour, in run order.
#[derive(Clone, Debug, Default)]
pub struct Genomes {
    /// Generalist runs.
    pub generalist: Vec<Genome>,
    /// Dropper runs.
    pub dropper: Vec<Genome>,
    /// Collector runs.
    pub collector: Vec<Genome>,
    /// Coevolution runs: (dropper, collector) of each (empty without coevolution).
    pub coevolved: Vec<[Genome; 2]>,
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
    /// Score statistics over the team's trials (`mean` is the team's value in the tests).
    #[serde(flatten)]
    pub stats: Describe,
    /// Scores per trial.
    pub scores: Vec<f64>,
}

/// Kind of a team name ([`crate::team::Composition::kind`]): `generalist` (Gi, Gixn),
/// `in-order` (Di+Ci, Dixa+Cixb), `combination` (other dropper–collector teams),
/// `coevolved` (Pi, Pixn) or `mixed`; `unknown` for a name that is not team notation.
pub fn team_kind(name: &str) -> &'static str {
    crate::team::Composition::parse(name).map_or("unknown", |c| c.kind())
}

/// The team of `composition` built from `genomes` (an error names a run they lack).
pub fn team(
    genomes: &Genomes,
    composition: &crate::team::Composition,
) -> Result<post_eval::Team, crate::team::TeamError> {
    let of = |r: Role| match r {
        Role::Generalist => &genomes.generalist,
        Role::Dropper => &genomes.dropper,
        Role::Collector => &genomes.collector,
    };
    post_eval::Team::new(
        composition,
        |t| {
            if t.coevolved {
                genomes.coevolved.len()
            } else {
                of(t.role).len()
            }
        },
        |m| {
            let run = m.run.unwrap_or(1) - 1;
            if m.coevolved {
                genomes.coevolved[run][usize::from(m.role == Role::Collector)].clone()
            } else {
                of(m.role)[run].clone()
            }
        },
    )
}

/// The study's teams of `genomes` under `setup` (`posteval.team_size`,
/// `posteval.droppers`; see [`post_eval::study_teams`]), then the coevolved pairs
/// `P1..PK` when the study has coevolution runs.
pub fn study_teams(setup: &Setup, genomes: &Genomes) -> Vec<post_eval::Team> {
    let p = &setup.config.posteval;
    let mut teams = post_eval::study_teams(
        &genomes.generalist,
        &genomes.dropper,
        &genomes.collector,
        p.team_size,
        p.droppers.of(p.team_size),
    );
    for k in 1..=genomes.coevolved.len() {
        let pair = crate::team::Composition::coevolved(k, 2);
        teams.push(team(genomes, &pair).expect("the study has run k"));
    }
    teams
}

/// The post-evaluation of one set of genomes.
#[derive(Clone, Debug)]
pub struct Cell {
    /// Mean single-robot fitness of each dropper run over the selection trials.
    pub dropper_selection: Vec<f64>,
    /// Same for collectors.
    pub collector_selection: Vec<f64>,
    /// Name of the best-dropper + best-collector team.
    pub best_pair: String,
    /// Teams in evaluation order.
    pub teams: Vec<TeamSummary>,
    /// Every (team, trial) score, in that order.
    pub rows: Vec<TrialScore>,
}

/// Work units of post-evaluating K runs per behaviour: selection trials of the K droppers
/// and K collectors, then every team's trials (`posteval.team_size` robots each).
pub fn units(setup: &Setup, k: usize) -> u64 {
    let (sel, _, teams) = phase_sizes(setup, k);
    let sel_w = selection_weight(setup);
    let team_w = team_weight(setup);
    sel * sel_w + teams * team_w
}

fn phase_sizes(setup: &Setup, k: usize) -> (u64, u64, u64) {
    let sel = (2 * k * setup.config.posteval.selection_trials) as u64;
    let coevolved = if setup.config.coevolution.enabled {
        k
    } else {
        0
    };
    let teams = (k + k * k + coevolved) as u64;
    (sel, teams, teams * setup.config.posteval.trials as u64)
}

fn selection_weight(setup: &Setup) -> u64 {
    let b = setup.behaviour(Role::Dropper);
    (b.robots as f64 * b.params.eval_time).max(1.0) as u64
}

fn team_weight(setup: &Setup) -> u64 {
    (setup.config.posteval.team_size as f64 * setup.config.posteval.time).max(1.0) as u64
}

/// Post-evaluation trials as evaluation tasks ([`evo::FitnessFn`]), so the evaluators of
/// the evolution — threads, or every MPI rank — can run them: a task's fitness is a
/// dropper's or collector's mean selection score, or one team trial's score. What a task
/// is travels in its genome and key (see [`selection_task`], [`team_task`]); the results
/// are the bits the local post-evaluation computes.
#[derive(Clone, Debug)]
pub struct TrialFitness {
    setup: Setup,
    master: u64,
}

/// [`evo::EvalKey::run`] of a selection task of the dropper (+ 1: of the collector).
const SELECTION_TASK: u64 = 1;
/// [`evo::EvalKey::run`] of a team-trial task.
const TEAM_TASK: u64 = 3;

impl TrialFitness {
    /// The trials of `setup`'s post-evaluation under master seed `master`.
    pub fn new(setup: &Setup, master: u64) -> TrialFitness {
        TrialFitness {
            setup: setup.clone(),
            master,
        }
    }
}

/// The task of `genome`'s selection trials as `role` (its fitness: the mean score).
pub fn selection_task(role: Role, genome: &Genome, index: usize) -> (Genome, evo::EvalKey) {
    let run = if role == Role::Dropper {
        SELECTION_TASK
    } else {
        SELECTION_TASK + 1
    };
    let key = evo::EvalKey {
        run,
        generation: 0,
        individual: index as u64,
        trial: 0,
    };
    (genome.clone(), key)
}

/// The task of trial `trial` of `team` (team number `index`): the genome carries both
/// robots' genes, then the team's name (one byte per gene; the name seeds the noise), the
/// key the robots' roles.
pub fn team_task(team: &post_eval::Team, index: usize, trial: usize) -> (Genome, evo::EvalKey) {
    // Every robot's genes in world order, then the team's name (its roles and start areas
    // follow from the name); `generation` holds the number of robots.
    let mut genes: Vec<f64> = team
        .robots
        .iter()
        .flat_map(|r| r.genome.0.iter().copied())
        .collect();
    genes.extend(team.name.bytes().map(f64::from));
    let key = evo::EvalKey {
        run: TEAM_TASK,
        generation: team.robots.len() as u64,
        individual: index as u64,
        trial: trial as u64,
    };
    (Genome(genes), key)
}

impl evo::FitnessFn for TrialFitness {
    fn fitness(&self, genome: &Genome, key: evo::EvalKey) -> f64 {
        let len = self.setup.layout.genome_len();
        match key.run {
            SELECTION_TASK | 2 => {
                let role = if key.run == SELECTION_TASK {
                    Role::Dropper
                } else {
                    Role::Collector
                };
                post_eval::selection_means(
                    &self.setup,
                    role,
                    std::slice::from_ref(genome),
                    self.master,
                )[0]
            }
            _ => {
                let Some(team) = team_of(genome, key, len) else {
                    return f64::NAN;
                };
                post_eval::trial_score(
                    &self.setup,
                    &team,
                    self.setup.config.posteval.objects,
                    self.master,
                    key.trial as usize,
                )
                .map_or(f64::NAN, |r| r.score)
            }
        }
    }
}

/// The team of a [`team_task`] (`len`: genes per robot).
fn team_of(genome: &Genome, key: evo::EvalKey, len: usize) -> Option<post_eval::Team> {
    let robots = usize::try_from(key.generation).ok()?;
    let g = &genome.0;
    if g.len() < robots.checked_mul(len)? {
        return None;
    }
    let name: String = g[robots * len..].iter().map(|&b| b as u8 as char).collect();
    let members = crate::team::Composition::parse(&name).ok()?.members();
    if members.len() != robots {
        return None;
    }
    Some(post_eval::Team {
        name,
        robots: members
            .iter()
            .enumerate()
            .map(|(i, m)| post_eval::TeamRobot {
                role: m.role,
                start: m.start,
                genome: Genome(g[i * len..(i + 1) * len].to_vec()),
            })
            .collect(),
    })
}

/// Evaluates `tasks` on `evaluator` in one batch.
fn evaluate_tasks(
    evaluator: &mut dyn evo::Evaluator,
    tasks: &[(Genome, evo::EvalKey)],
) -> Result<Vec<f64>, StudyError> {
    let refs: Vec<evo::Task<'_>> = tasks
        .iter()
        .map(|(genome, key)| evo::Task { genome, key: *key })
        .collect();
    evaluator
        .evaluate(&refs)
        .map_err(|e| StudyError::Evaluator(e.to_string()))
}

/// Post-evaluates `genomes` (K runs each): selection trials, then all team trials, with
/// a progress phase each. `label` prefixes the phase names (e.g. "budget 5000").
pub fn post_evaluate(
    setup: &Setup,
    genomes: &Genomes,
    master: u64,
    label: &str,
    progress: &dyn Progress,
) -> Result<Cell, StudyError> {
    post_evaluate_on(setup, genomes, master, label, progress, None)
}

/// [`post_evaluate`] with the trials evaluated by `trials` (a [`TrialFitness`]
/// evaluator, e.g. over every MPI rank: selection trials as one batch, team trials as
/// another) instead of this process's threads; the same results either way.
pub fn post_evaluate_on(
    setup: &Setup,
    genomes: &Genomes,
    master: u64,
    label: &str,
    progress: &dyn Progress,
    trials: Option<&mut dyn evo::Evaluator>,
) -> Result<Cell, StudyError> {
    let k = genomes.generalist.len();
    let (sel, _, trials_count) = phase_sizes(setup, k);
    let prefix = if label.is_empty() {
        String::new()
    } else {
        format!("{label} ")
    };
    let tick = || progress.advance(1);
    progress.phase(
        &format!("{prefix}selection"),
        "trials",
        sel,
        selection_weight(setup),
        0,
    );
    let mut trials = trials;
    let (d_sel, c_sel) = match trials.as_deref_mut() {
        None => (
            post_eval::selection_means_with(setup, Role::Dropper, &genomes.dropper, master, &tick),
            post_eval::selection_means_with(
                setup,
                Role::Collector,
                &genomes.collector,
                master,
                &tick,
            ),
        ),
        Some(e) => {
            let tasks: Vec<(Genome, evo::EvalKey)> =
                (genomes.dropper.iter().map(|g| (Role::Dropper, g)))
                    .chain(genomes.collector.iter().map(|g| (Role::Collector, g)))
                    .enumerate()
                    .map(|(i, (role, g))| selection_task(role, g, i))
                    .collect();
            let mut means = evaluate_tasks(e, &tasks)?;
            progress.advance(sel);
            let c = means.split_off(genomes.dropper.len());
            (means, c)
        }
    };
    let (bd, bc) = (post_eval::argmax(&d_sel), post_eval::argmax(&c_sel));
    let best_pair = post_eval::specialist_name(setup, bd + 1, bc + 1);
    let teams = study_teams(setup, genomes);
    progress.phase(
        &format!("{prefix}teams"),
        "trials",
        trials_count,
        team_weight(setup),
        0,
    );
    let n = setup.config.posteval.trials;
    let rows = match trials {
        None => post_eval::evaluate_teams_with(setup, &teams, master, &tick)?,
        Some(e) => {
            let tasks: Vec<(Genome, evo::EvalKey)> = teams
                .iter()
                .enumerate()
                .flat_map(|(i, team)| (0..n).map(move |k| team_task(team, i, k)))
                .collect();
            let scores = evaluate_tasks(e, &tasks)?;
            progress.advance(trials_count);
            let mut rows = Vec::with_capacity(scores.len());
            for (i, team) in teams.iter().enumerate() {
                for k in 0..n {
                    // The start poses depend on the trial and the roles only (not on the
                    // noise seed): rebuilt here, as the trial placed them.
                    let w = post_eval::TeamStart::build(
                        &setup.world,
                        setup.config.posteval.objects,
                        &team.starts(),
                        master,
                        k as u64,
                        0,
                    )?;
                    rows.push(TrialScore {
                        team: team.name.clone(),
                        trial: k,
                        score: scores[i * n + k],
                        starts: w.robots().iter().map(|r| r.pose()).collect(),
                    });
                }
            }
            rows
        }
    };
    let summaries = teams
        .iter()
        .zip(rows.chunks(n.max(1)))
        .map(|(t, chunk)| {
            let scores: Vec<f64> = chunk.iter().map(|r| r.score).collect();
            TeamSummary {
                team: t.name.clone(),
                kind: team_kind(&t.name).into(),
                best_pair: t.name == best_pair,
                stats: Describe::of(&scores),
                scores,
            }
        })
        .collect();
    Ok(Cell {
        dropper_selection: d_sel,
        collector_selection: c_sel,
        best_pair,
        teams: summaries,
        rows,
    })
}

/// Trial index of the first pair-selection trial: the re-evaluation of candidate pairs
/// ([`reevaluate_pairs`]) runs trials `PAIR_SELECTION_TRIAL0 + k` of the post-evaluation's
/// trial streams, never one of its test trials `0..posteval.trials`.
pub const PAIR_SELECTION_TRIAL0: usize = 1 << 30;

/// The re-evaluation of the best pair's candidates: the top dropper and collector runs by
/// single-robot selection fitness, every pair of them evaluated as a team on its own
/// selection trials (disjoint from the test trials). The pick is the pair with the best
/// mean ([`crate::inference::best_reevaluated`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Reevaluation {
    /// Candidate dropper runs (0-based), best single-robot fitness first.
    pub droppers: Vec<usize>,
    /// Candidate collector runs (0-based), best first.
    pub collectors: Vec<usize>,
    /// `scores[a][b]`: selection-trial scores of candidate dropper `a` with candidate
    /// collector `b`, in trial order.
    pub scores: Vec<Vec<Vec<f64>>>,
}

impl Reevaluation {
    /// Mean of each candidate pair's selection trials, `[a][b]`.
    pub fn means(&self) -> Vec<Vec<f64>> {
        self.scores
            .iter()
            .map(|row| row.iter().map(|t| Describe::of(t).mean).collect())
            .collect()
    }

    /// The picked pair as (dropper run, collector run), 0-based.
    pub fn pick(&self) -> Option<(usize, usize)> {
        crate::inference::best_reevaluated(&self.means())
            .map(|(a, b)| (self.droppers[a], self.collectors[b]))
    }
}

/// Work units of re-evaluating `candidates` × `candidates` pairs (at most K runs a role) on
/// `trials` selection trials each.
pub fn reevaluation_units(setup: &Setup, k: usize, candidates: usize, trials: usize) -> u64 {
    let c = candidates.min(k) as u64;
    c * c * trials as u64 * team_weight(setup)
}

/// Re-evaluates the pairs of the top `candidates` dropper and collector runs by their
/// single-robot selection fitness (`dropper_selection`, `collector_selection`) as teams
/// on `trials` pair-selection trials each ([`PAIR_SELECTION_TRIAL0`]), with a progress
/// phase; on `evaluator` (a [`TrialFitness`] evaluator) when given, else on this
/// process's threads, with the same results.
#[allow(clippy::too_many_arguments)]
pub fn reevaluate_pairs(
    setup: &Setup,
    genomes: &Genomes,
    (dropper_selection, collector_selection): (&[f64], &[f64]),
    candidates: usize,
    trials: usize,
    master: u64,
    label: &str,
    progress: &dyn Progress,
    evaluator: Option<&mut dyn evo::Evaluator>,
) -> Result<Reevaluation, StudyError> {
    let droppers = crate::inference::top_candidates(dropper_selection, candidates);
    let collectors = crate::inference::top_candidates(collector_selection, candidates);
    let size = setup.config.posteval.team_size;
    let nd = setup.config.posteval.droppers.of(size);
    let mut teams = Vec::new();
    for &d in &droppers {
        for &c in &collectors {
            let comp = crate::team::Composition::specialists(d + 1, nd, c + 1, size - nd);
            teams.push(team(genomes, &comp).map_err(|e| StudyError::Invalid(e.to_string()))?);
        }
    }
    let steps = (teams.len() * trials) as u64;
    let prefix = if label.is_empty() {
        String::new()
    } else {
        format!("{label} ")
    };
    progress.phase(
        &format!("{prefix}pair selection"),
        "trials",
        steps,
        team_weight(setup),
        0,
    );
    let jobs: Vec<(usize, usize)> = (0..teams.len())
        .flat_map(|t| (0..trials).map(move |k| (t, k)))
        .collect();
    let flat: Vec<f64> = match evaluator {
        None => {
            use rayon::prelude::*;
            let objects = setup.config.posteval.objects;
            jobs.par_iter()
                .with_max_len(1)
                .map(|&(t, k)| {
                    let r = post_eval::trial_score(
                        setup,
                        &teams[t],
                        objects,
                        master,
                        PAIR_SELECTION_TRIAL0 + k,
                    );
                    progress.advance(1);
                    r.map(|r| r.score)
                })
                .collect::<Result<_, _>>()?
        }
        Some(e) => {
            let tasks: Vec<(Genome, evo::EvalKey)> = jobs
                .iter()
                .map(|&(t, k)| team_task(&teams[t], t, PAIR_SELECTION_TRIAL0 + k))
                .collect();
            let v = evaluate_tasks(e, &tasks)?;
            progress.advance(steps);
            v
        }
    };
    let nc = collectors.len();
    let scores = (0..droppers.len())
        .map(|a| {
            (0..nc)
                .map(|b| flat[(a * nc + b) * trials..(a * nc + b + 1) * trials].to_vec())
                .collect()
        })
        .collect();
    Ok(Reevaluation {
        droppers,
        collectors,
        scores,
    })
}

/// `pair-selection.csv`: one row per (candidate pair, selection trial), candidate pairs in
/// the order of [`Reevaluation`] (dropper-major, best single-robot fitness first); `picked`
/// marks the pair chosen.
pub fn reevaluation_csv(setup: &Setup, r: &Reevaluation) -> String {
    let pick = r.pick();
    let mut s = String::from("team,dropper_run,collector_run,trial,score,picked\n");
    for (a, &d) in r.droppers.iter().enumerate() {
        for (b, &c) in r.collectors.iter().enumerate() {
            let name = post_eval::specialist_name(setup, d + 1, c + 1);
            let picked = pick == Some((d, c));
            for (k, v) in r.scores[a][b].iter().enumerate() {
                s.push_str(&format!("{name},{},{},{k},{v},{picked}\n", d + 1, c + 1));
            }
        }
    }
    s
}

/// Reads `pair-selection.csv` back ([`reevaluation_csv`]; numbers parse back to the same
/// bits). `None` when the file is not there.
pub fn read_reevaluation(path: &Path) -> Result<Option<Reevaluation>, StudyError> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(None);
    };
    let bad = |m: &str| StudyError::BadResult(path.into(), m.into());
    let (mut droppers, mut collectors) = (Vec::<usize>::new(), Vec::<usize>::new());
    let mut cells: Vec<((usize, usize), Vec<f64>)> = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 {
            return Err(bad("expected 6 columns"));
        }
        let run = |v: &str| -> Result<usize, StudyError> {
            v.parse::<usize>()
                .ok()
                .filter(|&r| r >= 1)
                .map(|r| r - 1)
                .ok_or_else(|| bad("bad run number"))
        };
        let (d, c) = (run(f[1])?, run(f[2])?);
        let v: f64 = f[4].parse().map_err(|_| bad("bad score"))?;
        if !droppers.contains(&d) {
            droppers.push(d);
        }
        if !collectors.contains(&c) {
            collectors.push(c);
        }
        match cells.last_mut() {
            Some((key, t)) if *key == (d, c) => t.push(v),
            _ => cells.push(((d, c), vec![v])),
        }
    }
    let nc = collectors.len();
    if cells.len() != droppers.len() * nc || cells.is_empty() {
        return Err(bad("not every candidate pair"));
    }
    let mut scores = vec![vec![Vec::new(); nc]; droppers.len()];
    for (i, ((d, c), t)) in cells.into_iter().enumerate() {
        let (a, b) = (i / nc, i % nc);
        if droppers[a] != d || collectors[b] != c {
            return Err(bad("candidate pairs out of order"));
        }
        scores[a][b] = t;
    }
    Ok(Some(Reevaluation {
        droppers,
        collectors,
        scores,
    }))
}

/// `selection.csv` of a cell.
pub fn selection_csv(cell: &Cell) -> String {
    let mut sel = String::from("behaviour,run,mean_fitness,best\n");
    let (bd, bc) = (
        post_eval::argmax(&cell.dropper_selection),
        post_eval::argmax(&cell.collector_selection),
    );
    for (role, means, best) in [
        (Role::Dropper, &cell.dropper_selection, bd),
        (Role::Collector, &cell.collector_selection, bc),
    ] {
        for (i, m) in means.iter().enumerate() {
            sel.push_str(&format!("{role},{},{m},{}\n", i + 1, i == best));
        }
    }
    sel
}

/// `scores.csv`: one row per (team, trial), with each robot's start pose. Teams of two
/// (robot 0 in the nest, robot 1 in the source) name the columns `nest_robot_*`,
/// `source_robot_*`; larger teams `robot<i>_*` in world order (nest robots first).
pub fn scores_csv(rows: &[TrialScore]) -> String {
    let robots = rows.iter().map(|r| r.starts.len()).max().unwrap_or(2);
    let names: Vec<String> = if robots == 2 {
        vec!["nest_robot".into(), "source_robot".into()]
    } else {
        (0..robots).map(|i| format!("robot{i}")).collect()
    };
    let mut s = String::from("team,trial,score");
    for n in &names {
        s.push_str(&format!(",{n}_x_m,{n}_y_m,{n}_theta_rad"));
    }
    s.push('\n');
    for r in rows {
        s.push_str(&format!("{},{},{}", r.team, r.trial, r.score));
        for i in 0..robots {
            match r.starts.get(i) {
                Some(p) => s.push_str(&format!(",{},{},{}", p.x, p.y, p.theta)),
                None => s.push_str(",,,"),
            }
        }
        s.push('\n');
    }
    s
}

/// Writes a cell's `selection.csv` and then `scores.csv` into `dir` (each atomically).
pub fn write_cell(dir: &Path, cell: &Cell) -> Result<(), StudyError> {
    files::write_atomic(&dir.join("selection.csv"), selection_csv(cell).as_bytes())?;
    files::write_atomic(&dir.join("scores.csv"), scores_csv(&cell.rows).as_bytes())?;
    Ok(())
}

/// The team means of the teams `f` selects, in team order.
pub fn team_means(cell: &Cell, f: impl Fn(&TeamSummary) -> bool) -> Vec<f64> {
    cell.teams
        .iter()
        .filter(|t| f(t))
        .map(|t| t.stats.mean)
        .collect()
}

/// The trial scores of the teams `f` selects, pooled (for description only).
pub fn pooled_scores(cell: &Cell, f: impl Fn(&TeamSummary) -> bool) -> Vec<f64> {
    cell.teams
        .iter()
        .filter(|t| f(t))
        .flat_map(|t| t.scores.iter().copied())
        .collect()
}

/// A comparison of two groups of teams on their team means (one value per team: the
/// mean over its trials), with the trial-pooled scores as description.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// What is compared.
    pub label: String,
    /// Team means of the first group (generalist pairs; coevolved pairs in the last
    /// comparison of a study with coevolution).
    pub a: Describe,
    /// Team means of the second group.
    pub b: Describe,
    /// mean(a) − mean(b).
    pub mean_difference: f64,
    /// Seeded percentile-bootstrap 95 % confidence interval of `mean_difference`.
    pub ci95: [f64; 2],
    /// Two-sided Mann–Whitney U test of the team means.
    pub mann_whitney: MannWhitney,
    /// Vargha–Delaney A12 of a over b (team means).
    pub a12: f64,
    /// Conventional size of the effect.
    pub a12_magnitude: String,
    /// The smallest p the test can reach with these group sizes.
    pub min_p: f64,
    /// Whether p < 0.05 is reachable at all with these group sizes.
    pub can_reach_significance: bool,
    /// Holm-adjusted p across the cells of a multi-cell study (= p in a single cell).
    pub p_holm: f64,
    /// Trial scores of group a, pooled (description only, not the test).
    pub a_trials_pooled: Describe,
    /// Trial scores of group b, pooled (description only, not the test).
    pub b_trials_pooled: Describe,
}

impl Comparison {
    /// Compares team means `a` and `b` (the test), describing the pooled trial scores
    /// `a_trials` and `b_trials`. The bootstrap stream derives from `master` and the label.
    pub fn of(
        label: &str,
        a: &[f64],
        b: &[f64],
        a_trials: &[f64],
        b_trials: &[f64],
        master: u64,
    ) -> Comparison {
        let a12 = stats::a12(a, b);
        let mw = stats::mann_whitney(a, b);
        let boot = seed::derive(
            master,
            Purpose::Conditions,
            &[BOOTSTRAP_TAG, seed::fnv1a(label.bytes())],
        );
        let (da, db) = (Describe::of(a), Describe::of(b));
        let min_p = stats::min_mann_whitney_p(a.len(), b.len());
        Comparison {
            label: label.into(),
            mean_difference: da.mean - db.mean,
            a: da,
            b: db,
            ci95: stats::bootstrap_mean_difference_ci(a, b, BOOTSTRAP_RESAMPLES, 0.95, boot),
            p_holm: mw.p_value,
            mann_whitney: mw,
            a12,
            a12_magnitude: stats::a12_magnitude(a12).into(),
            min_p,
            can_reach_significance: min_p < 0.05,
            a_trials_pooled: Describe::of(a_trials),
            b_trials_pooled: Describe::of(b_trials),
        }
    }
}

/// Label of the study's main question.
pub const MAIN_COMPARISON: &str = "generalist pairs vs in-order dropper-collector pairs";

/// Selects teams.
type TeamFilter = dyn Fn(&TeamSummary) -> bool;

/// The comparisons of a cell: generalist pairs vs in-order pairs (the study's question,
/// first), vs the best pair, vs all separately evolved dropper–collector combinations;
/// with coevolved pairs also generalist pairs vs coevolved pairs and coevolved pairs vs
/// in-order pairs.
pub fn comparisons(cell: &Cell, master: u64) -> Vec<Comparison> {
    let g = |t: &TeamSummary| t.kind == "generalist";
    let groups: [(&str, &TeamFilter); 3] = [
        (MAIN_COMPARISON, &|t| t.kind == "in-order"),
        ("generalist pairs vs best dropper + best collector", &|t| {
            t.best_pair
        }),
        (
            "generalist pairs vs all dropper-collector combinations",
            &|t| t.kind == "in-order" || t.kind == "combination",
        ),
    ];
    let compare = |label: &str, a: &TeamFilter, b: &TeamFilter| {
        Comparison::of(
            label,
            &team_means(cell, a),
            &team_means(cell, b),
            &pooled_scores(cell, a),
            &pooled_scores(cell, b),
            master,
        )
    };
    let mut out: Vec<Comparison> = groups
        .iter()
        .map(|(label, f)| compare(label, &g, f))
        .collect();
    // With coevolution: the coevolved pairs against both other kinds.
    if cell.teams.iter().any(|t| t.kind == "coevolved") {
        let coevolved = |t: &TeamSummary| t.kind == "coevolved";
        let in_order = |t: &TeamSummary| t.kind == "in-order";
        out.push(compare(COEVOLVED_COMPARISON, &g, &coevolved));
        out.push(compare(
            "coevolved pairs vs in-order dropper-collector pairs",
            &coevolved,
            &in_order,
        ));
    }
    out
}

/// Label of the comparison of generalist pairs with coevolved pairs.
pub const COEVOLVED_COMPARISON: &str = "generalist pairs vs coevolved dropper-collector pairs";

/// Sets `p_holm` of the comparisons with `label` across cells (Holm over those p-values).
pub fn holm_across<'a>(cells: impl IntoIterator<Item = &'a mut Vec<Comparison>>, label: &str) {
    let mut found: Vec<&mut Comparison> = cells
        .into_iter()
        .flat_map(|c| c.iter_mut().filter(|c| c.label == label))
        .collect();
    let p: Vec<f64> = found.iter().map(|c| c.mann_whitney.p_value).collect();
    for (c, h) in found.iter_mut().zip(stats::holm(&p)) {
        c.p_holm = h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(g: &[f64], inorder: &[f64]) -> Cell {
        let team = |name: String, mean: f64| TeamSummary {
            kind: team_kind(&name).into(),
            best_pair: name == "D1+C1",
            team: name,
            stats: Describe::of(&[mean - 1.0, mean + 1.0]),
            scores: vec![mean - 1.0, mean + 1.0],
        };
        let mut teams: Vec<TeamSummary> = g
            .iter()
            .enumerate()
            .map(|(i, &m)| team(format!("G{}", i + 1), m))
            .collect();
        for (i, &m) in inorder.iter().enumerate() {
            for j in 0..inorder.len() {
                let v = if i == j { m } else { 0.0 };
                teams.push(team(format!("D{}+C{}", i + 1, j + 1), v));
            }
        }
        Cell {
            dropper_selection: vec![0.0; g.len()],
            collector_selection: vec![0.0; g.len()],
            best_pair: "D1+C1".into(),
            teams,
            rows: Vec::new(),
        }
    }

    /// Records what a study reports.
    #[derive(Default)]
    struct Recorder(std::sync::Mutex<Vec<(String, u64, u64)>>);

    impl Progress for Recorder {
        fn phase(&self, label: &str, _: &str, steps: u64, weight: u64, _: u64) {
            self.0.lock().unwrap().push((label.into(), steps, weight));
        }
        fn advance(&self, n: u64) {
            let mut v = self.0.lock().unwrap();
            let last = v.len() - 1;
            v.push((format!("advance {last}"), n, 0));
        }
    }

    #[test]
    fn post_evaluation_reports_a_phase_per_step_and_every_trial() {
        let mut c = crate::Config::default();
        c.posteval.time = 5.0;
        c.posteval.trials = 2;
        c.posteval.selection_trials = 3;
        c.dropper.eval_time = 5.0;
        c.collector.eval_time = 5.0;
        let setup = c.validate("test", None).unwrap();
        let g = |v: f64| Genome(vec![v; setup.layout.genome_len()]);
        let genomes = Genomes {
            generalist: vec![g(0.1), g(0.2)],
            dropper: vec![g(0.3), g(0.4)],
            collector: vec![g(0.5), g(0.6)],
            coevolved: Vec::new(),
        };
        let rec = Recorder::default();
        let cell = post_evaluate(&setup, &genomes, 1, "budget 7", &rec).unwrap();
        assert_eq!(cell.teams.len(), 6);
        let log = rec.0.into_inner().unwrap();
        let phases: Vec<&(String, u64, u64)> =
            log.iter().filter(|e| !e.0.starts_with("advance")).collect();
        // 2 × 2 genomes × 3 selection trials, then 6 teams × 2 trials of 2 robots × 5 s.
        assert_eq!(
            phases,
            [
                &("budget 7 selection".to_string(), 12, 5),
                &("budget 7 teams".to_string(), 12, 10)
            ]
        );
        let advanced = |k: usize| -> u64 {
            let mut phase = 0;
            let mut sum = 0;
            for e in &log {
                if !e.0.starts_with("advance") {
                    phase += 1;
                } else if phase == k {
                    sum += e.1;
                }
            }
            sum
        };
        assert_eq!((advanced(1), advanced(2)), (12, 12));
        assert_eq!(units(&setup, 2), 12 * 5 + 12 * 10);
    }

    #[test]
    fn trials_as_evaluation_tasks_give_the_local_post_evaluation_bit_for_bit() {
        let mut c = crate::Config::default();
        c.posteval.time = 20.0;
        c.posteval.trials = 3;
        c.posteval.selection_trials = 2;
        c.dropper.eval_time = 10.0;
        c.collector.eval_time = 10.0;
        let setup = c.validate("test", None).unwrap();
        let base = post_eval::input_driven_genome();
        let g = |k: usize| {
            Genome(
                base.0
                    .iter()
                    .enumerate()
                    .map(|(i, v)| v + 0.05 * ((i * 7 + k * 13) % 5) as f64 - 0.1)
                    .collect(),
            )
        };
        let genomes = Genomes {
            generalist: vec![g(0), g(1)],
            dropper: vec![g(2), g(3)],
            collector: vec![g(4), g(5)],
            coevolved: Vec::new(),
        };
        // A team task carries the team: names (they seed the noise), roles, genes.
        let len = setup.layout.genome_len();
        let mut teams = study_teams(&setup, &genomes);
        // Larger teams travel the same way (every robot's genes, roles and start areas).
        teams.extend(post_eval::study_teams(
            &genomes.generalist,
            &genomes.dropper,
            &genomes.collector,
            5,
            2,
        ));
        for (i, team) in teams.iter().enumerate() {
            let (genome, key) = team_task(team, i, 2);
            let back = team_of(&genome, key, len).unwrap();
            assert_eq!(back.name, team.name);
            assert_eq!(back.robots, team.robots);
            assert_eq!(key.trial, 2);
        }
        // The results are the local post-evaluation's (scores, start poses, selection).
        let local = post_evaluate(&setup, &genomes, 9, "", &()).unwrap();
        for threads in [1, 2] {
            let mut e = evo::LocalEvaluator::new(TrialFitness::new(&setup, 9), threads).unwrap();
            let tasks = post_evaluate_on(&setup, &genomes, 9, "", &(), Some(&mut e)).unwrap();
            assert_eq!(tasks.rows, local.rows, "{threads} threads");
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&tasks.dropper_selection),
                bits(&local.dropper_selection)
            );
            assert_eq!(
                bits(&tasks.collector_selection),
                bits(&local.collector_selection)
            );
            assert_eq!(tasks.best_pair, local.best_pair);
            assert_eq!(
                tasks
                    .teams
                    .iter()
                    .map(|t| bits(&t.scores))
                    .collect::<Vec<_>>(),
                local
                    .teams
                    .iter()
                    .map(|t| bits(&t.scores))
                    .collect::<Vec<_>>()
            );
        }
        // Another master seed gives other trials: the seed travels with the function.
        let mut e = evo::LocalEvaluator::new(TrialFitness::new(&setup, 10), 1).unwrap();
        let other = post_evaluate_on(&setup, &genomes, 10, "", &(), Some(&mut e)).unwrap();
        assert_ne!(other.rows, local.rows);
    }

    #[test]
    fn reevaluating_the_top_candidates_picks_better_pairs_when_single_robot_fitness_is_uninformative(
    ) {
        use rand::{RngExt, SeedableRng};
        // 300 synthetic cells of 10 droppers and 10 collectors: a pair's true score is the
        // sum of its dropper's and collector's qualities (uniform in [0, 1)); single-robot
        // fitness is drawn independently of them (it tells nothing); every selection trial
        // of a pair is its true score plus uniform noise in [−0.5, 0.5). Picking the best
        // single-robot dropper and collector is a random pair (expected score 1.0); the best
        // of the 9 re-evaluated pairs of 3 random candidates a role is better (about 1.4:
        // the best of 3 qualities a role is 0.75 in expectation, less what noise costs).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut single, mut twostage, mut better) = (0.0, 0.0, 0);
        let cells = 300;
        for _ in 0..cells {
            let u: Vec<f64> = (0..10).map(|_| rng.random()).collect();
            let v: Vec<f64> = (0..10).map(|_| rng.random()).collect();
            let sd: Vec<f64> = (0..10).map(|_| rng.random()).collect();
            let sc: Vec<f64> = (0..10).map(|_| rng.random()).collect();
            let droppers = crate::inference::top_candidates(&sd, 3);
            let collectors = crate::inference::top_candidates(&sc, 3);
            let scores = droppers
                .iter()
                .map(|&i| {
                    collectors
                        .iter()
                        .map(|&j| {
                            (0..10)
                                .map(|_| u[i] + v[j] + rng.random::<f64>() - 0.5)
                                .collect()
                        })
                        .collect()
                })
                .collect();
            let r = Reevaluation {
                droppers,
                collectors,
                scores,
            };
            let (d, c) = r.pick().unwrap();
            let (d1, c1) = (post_eval::argmax(&sd), post_eval::argmax(&sc));
            // One candidate each is the single-robot pick.
            assert_eq!((r.droppers[0], r.collectors[0]), (d1, c1));
            single += u[d1] + v[c1];
            twostage += u[d] + v[c];
            better += usize::from(u[d] + v[c] >= u[d1] + v[c1]);
        }
        let (single, twostage) = (single / cells as f64, twostage / cells as f64);
        assert!((single - 1.0).abs() < 0.1, "single-robot pick {single}");
        assert!(twostage > single + 0.25, "{twostage} vs {single}");
        assert!(better > cells * 3 / 4, "{better} of {cells}");
    }

    #[test]
    fn pair_selection_trials_are_not_test_trials_and_the_file_reads_back() {
        let mut c = crate::Config::default();
        c.posteval.time = 5.0;
        c.posteval.trials = 2;
        c.posteval.selection_trials = 1;
        c.dropper.eval_time = 5.0;
        c.collector.eval_time = 5.0;
        let setup = c.validate("test", None).unwrap();
        let base = post_eval::input_driven_genome();
        let g = |k: usize| {
            Genome(
                base.0
                    .iter()
                    .enumerate()
                    .map(|(i, v)| v + 0.05 * ((i * 7 + k * 13) % 5) as f64 - 0.1)
                    .collect(),
            )
        };
        let genomes = Genomes {
            generalist: vec![g(0), g(1), g(2)],
            dropper: vec![g(3), g(4), g(5)],
            collector: vec![g(6), g(7), g(8)],
            coevolved: Vec::new(),
        };
        let sel = ([0.0, 2.0, 1.0], [5.0, 3.0, 4.0]);
        let rec = Recorder::default();
        let r =
            reevaluate_pairs(&setup, &genomes, (&sel.0, &sel.1), 2, 2, 9, "b", &rec, None).unwrap();
        assert_eq!(
            (r.droppers.clone(), r.collectors.clone()),
            (vec![1, 2], vec![0, 2])
        );
        assert_eq!(r.scores.len(), 2);
        assert!(r
            .scores
            .iter()
            .all(|row| row.len() == 2 && row.iter().all(|t| t.len() == 2)));
        let log = rec.0.into_inner().unwrap();
        assert_eq!(log[0], ("b pair selection".to_string(), 8, 10));
        assert_eq!(log.iter().skip(1).map(|e| e.1).sum::<u64>(), 8);
        assert_eq!(reevaluation_units(&setup, 3, 2, 2), 8 * 10);
        // Trial k of the pair selection is trial 2^30 + k of the team's streams.
        let team = team(&genomes, &crate::team::Composition::parse("D2+C1").unwrap()).unwrap();
        let own = post_eval::trial_score(&setup, &team, 7, 9, PAIR_SELECTION_TRIAL0 + 1).unwrap();
        assert_eq!(r.scores[0][0][1].to_bits(), own.score.to_bits());
        // The same on an evaluator of tasks (as over MPI ranks), on two threads.
        let mut e = evo::LocalEvaluator::new(TrialFitness::new(&setup, 9), 2).unwrap();
        let tasks = reevaluate_pairs(
            &setup,
            &genomes,
            (&sel.0, &sel.1),
            2,
            2,
            9,
            "",
            &(),
            Some(&mut e),
        )
        .unwrap();
        assert_eq!(tasks, r);
        // pair-selection.csv reads back to the same bits and marks the pick.
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("pair-selection.csv");
        let text = reevaluation_csv(&setup, &r);
        std::fs::write(&path, &text).unwrap();
        assert_eq!(read_reevaluation(&path).unwrap(), Some(r.clone()));
        let (pd, pc) = r.pick().unwrap();
        let picked = post_eval::specialist_name(&setup, pd + 1, pc + 1);
        assert!(text
            .lines()
            .filter(|l| l.ends_with(",true"))
            .all(|l| l.starts_with(&format!("{picked},"))));
        assert_eq!(text.lines().count(), 1 + 8);
        assert_eq!(read_reevaluation(&d.path().join("none.csv")).unwrap(), None);
        std::fs::write(
            &path,
            "team,dropper_run,collector_run,trial,score,picked\nD1+C1,1,1,0,x,true\n",
        )
        .unwrap();
        assert!(read_reevaluation(&path).is_err());
    }

    #[test]
    fn team_kinds_follow_the_names() {
        assert_eq!(team_kind("G3x4"), "generalist");
        assert_eq!(team_kind("D2x2+C2x2"), "in-order");
        assert_eq!(team_kind("D2x2+C1x2"), "combination");
        assert_eq!(team_kind("not a team"), "unknown");
        assert_eq!(team_kind("G3"), "generalist");
        assert_eq!(team_kind("D2+C2"), "in-order");
        assert_eq!(team_kind("D12+C1"), "combination");
        assert_eq!(team_kind("D1+C12"), "combination");
    }

    #[test]
    fn comparisons_use_one_value_per_team_and_say_when_p_is_unreachable() {
        let c = comparisons(&cell(&[5.0, 6.0, 7.0], &[1.0, 2.0, 3.0]), 1);
        let main = &c[0];
        assert_eq!(main.label, MAIN_COMPARISON);
        assert_eq!((main.a.n, main.b.n), (3, 3));
        assert_eq!((main.a_trials_pooled.n, main.b_trials_pooled.n), (6, 6));
        assert_eq!(main.mean_difference, 4.0);
        assert_eq!(main.a12, 1.0);
        // Complete separation of 3 vs 3 teams still gives p = 0.081 (asymptotic).
        assert!(!main.can_reach_significance && main.mann_whitney.p_value > 0.05);
        assert!(main.ci95[0] > 0.0 && main.ci95[1] <= 6.0, "{:?}", main.ci95);
        assert_eq!((c[1].b.n, c[2].b.n), (1, 9));
        let c10 = comparisons(&cell(&[5.0; 10], &[1.0; 10]), 1);
        assert!(c10[0].can_reach_significance && c10[0].mann_whitney.p_value < 0.001);
    }

    #[test]
    fn holm_across_cells_adjusts_only_the_labelled_comparison() {
        let mut cells = [
            comparisons(&cell(&[5.0; 10], &[1.0; 10]), 1),
            comparisons(&cell(&[5.0, 6.0, 7.0], &[1.0, 2.0, 3.0]), 1),
        ];
        let raw: Vec<f64> = cells.iter().map(|c| c[0].mann_whitney.p_value).collect();
        holm_across(cells.iter_mut(), MAIN_COMPARISON);
        let want = stats::holm(&raw);
        assert_eq!(cells[0][0].p_holm, want[0]);
        assert_eq!(cells[1][0].p_holm, want[1]);
        assert!(cells[0][0].p_holm > raw[0]);
        assert_eq!(cells[0][1].p_holm, cells[0][1].mann_whitney.p_value);
    }
}
