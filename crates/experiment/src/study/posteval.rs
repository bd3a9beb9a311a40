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
/// `in-order` (Di+Ci, Dixa+Cixb), `combination` (other dropper–collector teams) or
/// `mixed`; `unknown` for a name that is not team notation.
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
        |r| of(r).len(),
        |r, run| of(r)[run - 1].clone(),
    )
}

/// The study's teams of `genomes` under `setup` (`posteval.team_size`,
/// `posteval.droppers`; see [`post_eval::study_teams`]).
pub fn study_teams(setup: &Setup, genomes: &Genomes) -> Vec<post_eval::Team> {
    let p = &setup.config.posteval;
    post_eval::study_teams(
        &genomes.generalist,
        &genomes.dropper,
        &genomes.collector,
        p.team_size,
        p.droppers.of(p.team_size),
    )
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
    let teams = (k + k * k) as u64;
    (sel, teams, teams * setup.config.posteval.trials as u64)
}

fn selection_weight(setup: &Setup) -> u64 {
    let b = setup.behaviour(Role::Dropper);
    (b.robots as f64 * b.params.eval_time).max(1.0) as u64
}

fn team_weight(setup: &Setup) -> u64 {
    (setup.config.posteval.team_size as f64 * setup.config.posteval.time).max(1.0) as u64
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
    let k = genomes.generalist.len();
    let (sel, _, trials) = phase_sizes(setup, k);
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
    let d_sel =
        post_eval::selection_means_with(setup, Role::Dropper, &genomes.dropper, master, &tick);
    let c_sel =
        post_eval::selection_means_with(setup, Role::Collector, &genomes.collector, master, &tick);
    let (bd, bc) = (post_eval::argmax(&d_sel), post_eval::argmax(&c_sel));
    let best_pair = post_eval::specialist_name(setup, bd + 1, bc + 1);
    let teams = study_teams(setup, genomes);
    progress.phase(
        &format!("{prefix}teams"),
        "trials",
        trials,
        team_weight(setup),
        0,
    );
    let rows = post_eval::evaluate_teams_with(setup, &teams, master, &tick)?;
    let n = setup.config.posteval.trials;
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
    /// Team means of the first group (generalist pairs).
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
/// first), vs the best pair, vs all dropper–collector combinations.
pub fn comparisons(cell: &Cell, master: u64) -> Vec<Comparison> {
    let g = |t: &TeamSummary| t.kind == "generalist";
    let groups: [(&str, &TeamFilter); 3] = [
        (MAIN_COMPARISON, &|t| t.kind == "in-order"),
        ("generalist pairs vs best dropper + best collector", &|t| {
            t.best_pair
        }),
        (
            "generalist pairs vs all dropper-collector combinations",
            &|t| t.kind != "generalist",
        ),
    ];
    groups
        .iter()
        .map(|(label, f)| {
            Comparison::of(
                label,
                &team_means(cell, g),
                &team_means(cell, f),
                &pooled_scores(cell, g),
                &pooled_scores(cell, f),
                master,
            )
        })
        .collect()
}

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
