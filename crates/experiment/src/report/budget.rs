//! The report of a `budget` study: `budget.csv`, `summary.json`, `summary.md` and the
//! figures `budget` (team score against budget) and `budget-fitness` (best fitness against
//! evaluations used).

use std::path::Path;

use evo::seed::{self, Purpose};
use sim::Role;

use super::{comparison_row, num, p_value, unreachable_note, TeamWords, TEST_METHOD};
use crate::config::Setup;
use crate::figures::{self, LineChart, Series};
use crate::files;
use crate::stats::{self, Describe};
use crate::study::budget::{self, BudgetResults};
use crate::study::posteval::{TeamSummary, BOOTSTRAP_RESAMPLES, MAIN_COMPARISON};
use crate::study::{Progress, StudyError};

/// Seed-derivation tag of the figure bands' bootstrap streams.
const BAND_TAG: u64 = 31;

/// Writes `budget.csv`, `summary.json`, `summary.md` and `figures/`.
pub fn write(
    setup: &Setup,
    dir: &Path,
    r: &BudgetResults,
    progress: &dyn Progress,
) -> Result<(), StudyError> {
    progress.message("report");
    progress.phase("figures", "files", 2, 0, 0);
    files::write_atomic(&dir.join("budget.csv"), budget_csv(r).as_bytes())?;
    files::write_atomic(&dir.join("summary.json"), &files::pretty_json(r))?;
    files::write_atomic(
        &dir.join("summary.md"),
        summary_markdown(setup, r).as_bytes(),
    )?;
    let fig = dir.join("figures");
    figures::lines(
        &fig,
        &LineChart {
            name: "budget",
            title: &format!(
                "Team score against budget ({} runs per behaviour; mean, 95 % bootstrap band)",
                r.plan.runs
            ),
            x_label: &format!("budget ({}; log scale)", r.plan.unit.name()),
            y_label: "objects in the nest (team mean over its trials)",
            y_max: setup.config.posteval.objects as f64 + 1.0,
        },
        &team_series(r),
    )?;
    progress.advance(1);
    figures::lines(
        &fig,
        &LineChart {
            name: "budget-fitness",
            title: "Best fitness of the runs against evaluations used (mean, 95 % bootstrap band)",
            x_label: "evaluations used (log scale)",
            y_label: "best fitness (objects)",
            y_max: Role::ALL
                .iter()
                .map(|&role| setup.behaviour(role).params.objects)
                .max()
                .unwrap_or(1) as f64
                + 1.0,
        },
        &fitness_series(r),
    )?;
    progress.advance(1);
    Ok(())
}

fn band(values: &[f64], master: u64, indices: &[u64]) -> [f64; 2] {
    let s = seed::derive(
        master,
        Purpose::Conditions,
        &[&[BAND_TAG][..], indices].concat(),
    );
    stats::bootstrap_mean_ci(values, BOOTSTRAP_RESAMPLES, 0.95, s)
}

/// The four team groups of the budget figure: label and selector.
type Group = (&'static str, fn(&TeamSummary) -> bool);
const GROUPS: [Group; 4] = [
    ("generalist pairs", |t| t.kind == "generalist"),
    ("in-order dropper-collector pairs", |t| t.kind == "in-order"),
    ("best dropper + best collector", |t| t.best_pair),
    ("all dropper-collector combinations", |t| {
        t.kind != "generalist"
    }),
];

/// How the summaries name the teams of a budget study (every budget has the same teams).
fn words(r: &BudgetResults) -> TeamWords {
    TeamWords::common(r.cells.iter().map(|c| TeamWords::of_teams(&c.teams)))
}

fn team_series(r: &BudgetResults) -> Vec<Series> {
    let words = words(r);
    GROUPS
        .iter()
        .enumerate()
        .map(|(gi, (name, f))| Series {
            name: words.say(name),
            points: r
                .cells
                .iter()
                .enumerate()
                .map(|(ci, c)| {
                    let teams: Vec<&TeamSummary> = c.teams.iter().filter(|t| f(t)).collect();
                    // One team (the best pair): the band is over its trials.
                    let values: Vec<f64> = if teams.len() == 1 {
                        teams[0].scores.clone()
                    } else {
                        teams.iter().map(|t| t.stats.mean).collect()
                    };
                    let ci95 = band(&values, r.seed, &[ci as u64, gi as u64]);
                    [
                        c.budget as f64,
                        Describe::of(&values).mean,
                        ci95[0],
                        ci95[1],
                    ]
                })
                .collect(),
        })
        .collect()
}

fn fitness_series(r: &BudgetResults) -> Vec<Series> {
    Role::ALL
        .iter()
        .enumerate()
        .map(|(ri, role)| Series {
            name: format!("{role}"),
            points: r
                .cells
                .iter()
                .enumerate()
                .map(|(ci, c)| {
                    let v = &c.snapshot_fitness[ri];
                    let ci95 = band(v, r.seed, &[100 + ci as u64, ri as u64]);
                    [
                        c.allocations[ri].evaluations as f64,
                        Describe::of(v).mean,
                        ci95[0],
                        ci95[1],
                    ]
                })
                .collect(),
        })
        .collect()
}

/// `budget.csv`: per budget, one `team` row per team (value: its mean score over its
/// trials) and one `evolution` row per run (value: the best fitness of its snapshot).
pub fn budget_csv(r: &BudgetResults) -> String {
    let unit = r.plan.unit.name();
    let mut s = String::from(
        "budget,unit,record,kind,team,run,generations,evaluations,best_pair,trials,value\n",
    );
    for c in &r.cells {
        for (ri, a) in c.allocations.iter().enumerate() {
            for (k, v) in c.snapshot_fitness[ri].iter().enumerate() {
                s.push_str(&format!(
                    "{},{unit},evolution,{},,{},{},{},,,{v}\n",
                    c.budget,
                    a.behaviour,
                    k + 1,
                    a.generations,
                    a.evaluations
                ));
            }
        }
        for t in &c.teams {
            let run = t.team.trim_start_matches(['G', 'D']).replace("+C", "+");
            s.push_str(&format!(
                "{},{unit},team,{},{},{run},,,{},{},{}\n",
                c.budget, t.kind, t.team, t.best_pair, t.stats.n, t.stats.mean
            ));
        }
    }
    s
}

/// The conclusion sentence of a budget study.
pub fn conclusion_text(r: &BudgetResults) -> String {
    words(r).say(&conclusion_pairs(r))
}

/// [`conclusion_text`] in the words for pairs.
fn conclusion_pairs(r: &BudgetResults) -> String {
    let unit = r.plan.unit.name();
    let c = &r.conclusion;
    let mut text = match c.smallest_budget_not_worse {
        Some(b) if b == r.plan.budgets[0] && !c.significantly_worse.iter().any(|&w| w) => format!(
            "In-order dropper–collector pairs are not significantly worse than generalist pairs at any budget in the range ({}–{} {unit}; Holm-corrected Mann–Whitney on team means, α = 0.05).",
            r.plan.budgets[0],
            r.plan.budgets.last().copied().unwrap_or(0)
        ),
        Some(b) => format!(
            "From {b} {unit} on, in-order dropper–collector pairs are no longer significantly worse than generalist pairs (Holm-corrected Mann–Whitney on team means, α = 0.05); below that they are."
        ),
        None => format!(
            "In-order dropper–collector pairs are significantly worse than generalist pairs up to the largest budget ({} {unit}): there is no budget in the range at which they catch up.",
            r.plan.budgets.last().copied().unwrap_or(0)
        ),
    };
    if !c.test_can_reach_significance {
        text.push_str(&format!(
            " With {} runs per behaviour the test cannot reach p < 0.05 at all, so \"not significantly worse\" says nothing here: use more runs (e.g. `--runs 10`).",
            r.plan.runs
        ));
    }
    text
}

fn summary_markdown(setup: &Setup, r: &BudgetResults) -> String {
    let unit = r.plan.unit.name();
    let mut md = String::from("# atta budget study\n\n");
    md.push_str(&format!(
        "Seed {}, {} runs per behaviour and budget, population {}, budgets in {unit}: {}; dropper share F = {}, collector 1 − F. {}\nPost-evaluation per budget: {} trials of {} s per team (every team faces the same trials at every budget).\n\n",
        r.seed,
        r.plan.runs,
        r.population,
        r.plan.budgets.iter().map(u64::to_string).collect::<Vec<_>>().join(", "),
        r.plan.split,
        if r.plan.independent {
            "Every budget cell has its own fresh runs (`--independent`)."
        } else {
            "Cells share runs: each run was evolved once to the largest budget, and each cell post-evaluates its snapshot at the cell's generation count (exactly what a shorter run with the same seed ends with)."
        },
        setup.config.posteval.trials,
        setup.config.posteval.time
    ));
    md.push_str(&format!("**{}**\n\n", conclusion_text(r)));
    md.push_str(&format!("## Allocations\n\n| budget | behaviour | share ({unit}) | generations | evaluations | used ({unit}) |\n|---|---|---|---|---|---|\n"));
    for c in &r.cells {
        for a in &c.allocations {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {}{} |\n",
                c.budget,
                a.behaviour,
                num(a.share),
                a.generations,
                a.evaluations,
                num(a.used),
                if a.rounded { " (rounded)" } else { "" }
            ));
        }
    }
    let notes = budget::rounding_notes(setup, &r.plan);
    if !notes.is_empty() {
        md.push('\n');
        for n in notes {
            md.push_str(&format!("- {n}\n"));
        }
    }
    let words = words(r);
    md.push_str(&format!("\n## Generalists vs specialists per budget\n\n{} Holm's correction is across the {} budgets, per comparison.\n\n", words.say(TEST_METHOD), r.cells.len()));
    md.push_str("| budget | comparison | teams | mean | teams | mean | difference [95 % CI] | U | p | Holm p | A12 |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    let mut all = Vec::new();
    for c in &r.cells {
        for x in &c.comparisons {
            md.push_str(&format!(
                "| {} {}",
                c.budget,
                comparison_row(x, true, &words)
            ));
            all.push(x);
        }
    }
    if let Some(note) = unreachable_note(&all) {
        md.push_str(&format!("\n{note}\n"));
    }
    md.push_str("\n## Evolution: best fitness of the snapshots\n\n| budget | behaviour | generations | mean | min | max |\n|---|---|---|---|---|---|\n");
    for c in &r.cells {
        for (ri, a) in c.allocations.iter().enumerate() {
            let d = Describe::of(&c.snapshot_fitness[ri]);
            md.push_str(&format!(
                "| {} | {} | {} | {:.2} | {} | {} |\n",
                c.budget,
                a.behaviour,
                a.generations,
                d.mean,
                num(d.min),
                num(d.max)
            ));
        }
    }
    md.push_str("\n![team score against budget](figures/budget.png)\n\n![best fitness against evaluations](figures/budget-fitness.png)\n");
    md
}

/// The table printed at the end of `atta budget`.
pub fn summary_table(r: &BudgetResults) -> String {
    let words = words(r);
    let mut out = format!(
        "{:>8} {:>8} {:>8} {:>8} {:>8} {:>22} {:>9} {:>9}\n",
        r.plan.unit.name(),
        words.g(),
        words.in_order(),
        "best",
        "all D+C",
        format!("G − {} [95% CI]", words.in_order()),
        "p",
        "Holm p"
    );
    for c in &r.cells {
        let m = |f: fn(&TeamSummary) -> bool| {
            let v: Vec<f64> = c
                .teams
                .iter()
                .filter(|t| f(t))
                .map(|t| t.stats.mean)
                .collect();
            Describe::of(&v).mean
        };
        let main = c.comparisons.iter().find(|x| x.label == MAIN_COMPARISON);
        let (diff, p, h) = main.map_or((String::new(), f64::NAN, f64::NAN), |x| {
            (
                format!(
                    "{:+.2} [{:+.2}, {:+.2}]",
                    x.mean_difference, x.ci95[0], x.ci95[1]
                ),
                x.mann_whitney.p_value,
                x.p_holm,
            )
        });
        out.push_str(&format!(
            "{:>8} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>22} {:>9} {:>9}\n",
            c.budget,
            m(GROUPS[0].1),
            m(GROUPS[1].1),
            m(GROUPS[2].1),
            m(GROUPS[3].1),
            diff,
            p_value(p),
            p_value(h)
        ));
    }
    out.push_str("(team means, objects in the nest; tests on team means, Holm across budgets)\n");
    out.push_str(&conclusion_text(r));
    out.push('\n');
    out
}
