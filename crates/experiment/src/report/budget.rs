//! The report of a `budget` study: `budget.csv`, `summary.json`, `summary.md` and the
//! figures `budget` (team score against budget) and `budget-fitness` (best fitness against
//! evaluations used).

use std::path::Path;

use evo::seed::{self, Purpose};
use sim::Role;

use super::ReportError;
use super::{num, p_value, TeamWords};
use crate::config::Setup;
use crate::figures::{self, LineChart, Series};
use crate::files;
use crate::inference::Reach;
use crate::stats::{self, Describe};
use crate::study::budget::Unit;
use crate::study::budget::{self, BudgetResults};
use crate::study::budget_answer::{self, BreakEvenRow};
use crate::study::posteval::{TeamSummary, BOOTSTRAP_RESAMPLES};
use crate::study::Progress;

/// Seed-derivation tag of the figure bands' bootstrap streams.
const BAND_TAG: u64 = 31;

/// Writes `budget.csv`, `summary.json`, `summary.md` and `figures/`.
pub fn write(
    setup: &Setup,
    dir: &Path,
    r: &BudgetResults,
    progress: &dyn Progress,
) -> Result<(), ReportError> {
    progress.message("report");
    progress.phase("figures", "files", r.accountings().len() as u64, 0, 0);
    files::write_atomic(&dir.join("budget.csv"), budget_csv(r).as_bytes())?;
    files::write_atomic(&dir.join("summary.json"), &files::pretty_json(r))?;
    files::write_atomic(
        &dir.join("summary.md"),
        summary_markdown(setup, r).as_bytes(),
    )?;
    for acc in r.accountings() {
        // The study's own accounting keeps the figures' names; the sim-seconds twin of a
        // study of both gets a suffix.
        let (suffix, unit) = if std::ptr::eq(acc, r) {
            (String::new(), r.sim_seconds.is_some())
        } else {
            (format!("-{}", acc.plan.unit.name()), true)
        };
        figures_of(setup, &dir.join("figures"), acc, &suffix, unit)?;
        progress.advance(1);
    }
    Ok(())
}

/// The two figures of one accounting: `budget{suffix}` and `budget-fitness{suffix}`.
fn figures_of(
    setup: &Setup,
    fig: &Path,
    r: &BudgetResults,
    suffix: &str,
    say_unit: bool,
) -> Result<(), ReportError> {
    let unit = if say_unit {
        format!(" in {}", r.plan.unit.name())
    } else {
        String::new()
    };
    let series = team_series(r);
    let marks = verdict_marks(r, &series);
    let label = break_even_label(r);
    figures::lines(
        fig,
        &LineChart {
            name: &format!("budget{suffix}"),
            title: &format!(
                "Team score vs budget{unit} ({} runs, 95 % bands; marks on in-order: worse, ≈ within ±{}, ? unclear)",
                r.plan.runs,
                num(r.answer.margin)
            ),
            x_label: &format!("budget ({}; log scale)", r.plan.unit.name()),
            y_label: "objects in the nest (team mean over its trials)",
            y_max: setup.config.posteval.objects as f64 + 1.0,
            marks: &marks,
            interval: r.answer.break_even.first().map(|row| {
                let key = |x: Reach, missing: f64| match x {
                    Reach::At(b) => b,
                    Reach::AtOrBelow(_) => f64::NEG_INFINITY,
                    Reach::NotReached => missing,
                };
                let be = &row.break_even;
                (
                    be.target,
                    key(be.estimate, f64::NAN),
                    key(be.lo, f64::INFINITY),
                    key(be.hi, f64::INFINITY),
                    label.as_str(),
                )
            }),
        },
        &series,
    )?;
    // One panel per behaviour: their fitness definitions count different things.
    let titles: Vec<(String, String)> = Role::ALL
        .iter()
        .map(|&role| {
            let b = setup.behaviour(role);
            (
                format!(
                    "{role} runs{unit} ({} s, {} objects)",
                    b.params.eval_time, b.params.objects
                ),
                format!("best fitness (objects in {})", b.params.fitness_area),
            )
        })
        .collect();
    let name = format!("budget-fitness{suffix}");
    let panels: Vec<(LineChart, Vec<Series>)> = fitness_series(r)
        .into_iter()
        .zip(Role::ALL.iter().zip(&titles))
        .map(|(series, (&role, (title, y_label)))| {
            let chart = LineChart {
                name: &name,
                title,
                x_label: "evaluations used (log scale)",
                y_label,
                y_max: setup.behaviour(role).params.objects as f64 + 1.0,
                marks: &[],
                interval: None,
            };
            let series = Series {
                name: format!("{role}: mean of runs, 95 % bootstrap band"),
                ..series
            };
            (chart, vec![series])
        })
        .collect();
    figures::line_panels(fig, &name, &panels)?;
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

/// The team groups of the budget figure: label and selector (the coevolved pairs' last,
/// drawn only in a study with coevolution runs).
type Group = (&'static str, fn(&TeamSummary) -> bool);
const GROUPS: [Group; 5] = [
    ("generalist pairs", |t| t.kind == "generalist"),
    ("in-order dropper-collector pairs", |t| t.kind == "in-order"),
    (
        "best dropper + best collector (band over its selection and trials)",
        |t| t.best_pair,
    ),
    ("all dropper-collector combinations", |t| {
        t.kind == "in-order" || t.kind == "combination"
    }),
    ("coevolved dropper-collector pairs", |t| {
        t.kind == "coevolved"
    }),
];

/// Whether the cells of `r` have coevolved pairs.
fn has_coevolved(r: &BudgetResults) -> bool {
    r.answer.coevolved.is_some()
}

/// How the summaries name the teams of a budget study (every budget has the same teams).
fn words(r: &BudgetResults) -> TeamWords {
    TeamWords::common(r.cells.iter().map(|c| TeamWords::of_teams(&c.teams)))
}

fn team_series(r: &BudgetResults) -> Vec<Series> {
    let words = words(r);
    let groups = if has_coevolved(r) { 5 } else { 4 };
    GROUPS[..groups]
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
                    // The best pair: over its selection and its trials (the pick repeated
                    // in every resample), when the selection is known.
                    let picked = r.answer.cells[ci]
                        .best_pair
                        .as_ref()
                        .and_then(|b| b.ci95_with_selection)
                        .filter(|_| gi == 2);
                    // All combinations: the crossed interval (they share their runs).
                    let ci95 = if let Some(x) = picked {
                        [x.lo, x.hi]
                    } else if gi == 3 {
                        let table = crossed_table(&c.teams);
                        let x = crate::inference::crossed_bootstrap_ci(
                            &[],
                            &table,
                            BOOTSTRAP_RESAMPLES,
                            0.95,
                            seed::derive(r.seed, Purpose::Conditions, &[BAND_TAG, ci as u64, 3]),
                        );
                        [x.lo, x.hi]
                    } else {
                        band(&values, r.seed, &[ci as u64, gi as u64])
                    };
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

/// The dropper × collector table of a cell's team means (row = dropper run).
fn crossed_table(teams: &[TeamSummary]) -> Vec<Vec<f64>> {
    let spec: Vec<f64> = teams
        .iter()
        .filter(|t| t.kind == "in-order" || t.kind == "combination")
        .map(|t| t.stats.mean)
        .collect();
    let k = teams.iter().filter(|t| t.kind == "in-order").count().max(1);
    spec.chunks(spec.len().div_ceil(k).max(1))
        .map(<[f64]>::to_vec)
        .collect()
}

/// Per budget, the verdict on in-order pairs above their point: "worse", "≈" (equivalent
/// within the margin), "better", "?" (inconclusive).
fn verdict_marks(r: &BudgetResults, series: &[Series]) -> Vec<(f64, f64, String)> {
    r.answer
        .cells
        .iter()
        .zip(series.get(1).map_or(&[][..], |s| &s.points[..]))
        .map(|(c, p)| {
            let text = match c.main.verdict {
                "equivalent" => "≈",
                "worse" => "worse",
                "better" => "better",
                _ => "?",
            };
            (p[0], p[3].max(p[1]) + 0.1, text.to_string())
        })
        .collect()
}

/// The legend label of the break-even interval.
fn break_even_label(r: &BudgetResults) -> String {
    r.answer.break_even.first().map_or(String::new(), |row| {
        let (b, ratio) = break_even_cells(row);
        format!(
            "in-order pairs reach G at {}: {b} (cost ratio {ratio})",
            row.reference
        )
    })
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
    let mut s = String::from(
        "budget,unit,record,kind,team,run,generations,evaluations,best_pair,trials,value\n",
    );
    for acc in r.accountings() {
        accounting_csv(acc, &mut s);
    }
    s
}

/// The rows of one accounting of [`budget_csv`].
fn accounting_csv(r: &BudgetResults, s: &mut String) {
    let unit = r.plan.unit.name();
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
        if let Some(a) = &c.coevolution {
            for (name, fitness) in ["coevolved-dropper", "coevolved-collector"]
                .iter()
                .zip(&c.coevolved_fitness)
            {
                for (k, v) in fitness.iter().enumerate() {
                    s.push_str(&format!(
                        "{},{unit},evolution,{name},,{},{},{},,,{v}\n",
                        c.budget,
                        k + 1,
                        a.generations,
                        a.evaluations / 2
                    ));
                }
            }
        }
        for t in &c.teams {
            let run = t
                .team
                .trim_start_matches(['G', 'D', 'P'])
                .replace("+C", "+");
            s.push_str(&format!(
                "{},{unit},team,{},{},{run},,,{},{},{}\n",
                c.budget, t.kind, t.team, t.best_pair, t.stats.n, t.stats.mean
            ));
        }
    }
}

/// How a break-even or a bound reads: "4000", "≤ 1000" (reached at or below the
/// smallest budget), "not reached".
fn reach(r: Reach) -> String {
    match r {
        Reach::AtOrBelow(b) => format!("≤ {}", num(b.round())),
        Reach::At(b) => format!("{:.0}", b),
        Reach::NotReached => "not reached".into(),
    }
}

/// A cost ratio or its bound.
fn ratio(r: Option<f64>, missing: &str) -> String {
    r.map_or(missing.into(), |v| format!("{v:.2}"))
}

/// The break-even of one reference budget in words: "4000 [2500, 9000]" (budgets) and
/// "4.00 [2.50, 9.00]" (cost ratio).
pub(crate) fn break_even_cells(row: &BreakEvenRow) -> (String, String) {
    let be = &row.break_even;
    let lo_ratio = match be.lo {
        Reach::AtOrBelow(_) => {
            "≤ ".to_string()
                + &ratio(
                    Some(be.lo.budget().unwrap_or(0.0) / row.reference as f64),
                    "",
                )
        }
        _ => ratio(row.cost_ratio_ci95[0], "not reached"),
    };
    let est_ratio = match be.estimate {
        Reach::AtOrBelow(_) => format!("≤ {}", ratio(row.cost_ratio, "")),
        _ => ratio(row.cost_ratio, "not reached"),
    };
    (
        format!(
            "{} [{}, {}]",
            reach(be.estimate),
            reach(be.lo),
            reach(be.hi)
        ),
        format!(
            "{} [{}, {}]",
            est_ratio,
            lo_ratio,
            ratio(row.cost_ratio_ci95[1], "not reached")
        ),
    )
}

/// What the study's accounting means, and the other one a flag away.
pub fn accounting_text(r: &BudgetResults) -> String {
    let a = &r.accounting;
    match r.plan.unit {
        Unit::Evaluations => format!(
            "Budgets count genome evaluations (`--unit evaluations`): the dropper and the collector together get as many evaluations as the generalist, which at their shorter episodes is {:.2}× the generalist's simulated time. Counted in simulated robot-seconds (`--unit sim-seconds`, the cost of compute) they get the generalist's simulated time, i.e. {:.2}× its evaluations; the answer can differ (docs/budget.md shows both).",
            a.sim_seconds_ratio, 1.0 / a.sim_seconds_ratio.max(1e-300)
        ),
        Unit::SimSeconds => format!(
            "Budgets count simulated robot-seconds (`--unit sim-seconds`): the dropper and the collector together get the generalist's simulated time, which at their shorter episodes is {:.2}× its evaluations. Counted in genome evaluations (`--unit evaluations`, the original study's accounting) they get as many evaluations as the generalist, i.e. {:.2}× its simulated time; the answer can differ (docs/budget.md shows both).",
            a.evaluations_ratio, 1.0 / a.evaluations_ratio.max(1e-300)
        ),
    }
}

/// The conclusion sentence of a budget study.
pub fn conclusion_text(r: &BudgetResults) -> String {
    words(r).say(&conclusion_pairs(r))
}

/// [`conclusion_text`] in the words for pairs.
fn conclusion_pairs(r: &BudgetResults) -> String {
    let unit = r.plan.unit.name();
    let a = &r.answer;
    let first = r.plan.budgets[0];
    let last = r.plan.budgets.last().copied().unwrap_or(0);
    let worse: Vec<String> = a
        .cells
        .iter()
        .filter(|c| c.main.verdict == "worse")
        .map(|c| c.budget.to_string())
        .collect();
    let rule = format!(
        "catching up = equivalent within ±{} objects (TOST on team means, Holm across budgets, α = 0.05) or significantly better",
        num(a.margin)
    );
    let mut text = match a.catches_up_from {
        Some(b) if b == first => format!(
            "In-order dropper–collector pairs match generalist pairs at every budget in the range ({first}–{last} {unit}; {rule})."
        ),
        Some(b) => format!(
            "In-order dropper–collector pairs catch up with generalist pairs from {b} {unit} on ({rule}); below that they do not."
        ),
        None => format!(
            "In-order dropper–collector pairs do not catch up with generalist pairs in the range ({first}–{last} {unit}; {rule})."
        ),
    };
    if !worse.is_empty() {
        text.push_str(&format!(
            " They are significantly worse (exact Mann–Whitney, Holm) at {} {unit}.",
            worse.join(", ")
        ));
    }
    if let Some(row) = a.break_even.first() {
        let (b, ratio) = break_even_cells(row);
        text.push_str(&format!(
            " To reach what generalist pairs score at {} {unit} ({:.2} objects) they need {b} {unit} (95 % CI over runs): a cost ratio of {ratio}.",
            row.reference, row.break_even.target
        ));
    }
    if let Some(p) = &a.coevolved {
        let range = format!("{first}–{last} {unit}");
        text.push_str(&match p.catches_up_from {
            Some(b) if b == first => format!(
                " Coevolved dropper–collector pairs match generalist pairs at every budget in the range ({range})."
            ),
            Some(b) => format!(
                " Coevolved dropper–collector pairs catch up with generalist pairs from {b} {unit} on."
            ),
            None => format!(
                " Coevolved dropper–collector pairs do not catch up with generalist pairs in the range ({range})."
            ),
        });
    }
    if !a.test_can_reach_significance {
        text.push_str(&format!(
            " With {} runs per behaviour the exact test cannot reach p < 0.05 at all (smallest possible p = {:.3}), so neither \"worse\" nor \"equivalent\" can be shown: use more runs (e.g. `--runs 10`).",
            r.plan.runs,
            a.cells.first().map_or(1.0, |c| c.main.min_p)
        ));
    }
    text
}

/// The method paragraph of the summary.
const METHOD: &str = "The unit of replication is the evolutionary run: each team's value is its mean score over its trials. Generalist pairs (G1..GK) are compared with in-order pairs (Di+Ci) on those K vs K team means: the exact two-sided Mann–Whitney test (the permutation distribution of U conditional on ties; normal approximation above 100 values), the Hodges–Lehmann shift with its exact distribution-free interval (the level it reaches is given: 3 vs 3 cannot reach 95 %), the mean difference with a BCa bootstrap interval (approximate: it under-covers below about 10 runs), Vargha–Delaney A12, and a TOST equivalence test (two one-sided exact Mann–Whitney tests of the shift against ±margin). Holm's correction is across the budgets, one family for the test of difference and one for the TOST. All Di+Cj combinations share K droppers and K collectors: they get a crossed-bootstrap interval (resampling generalist, dropper and collector runs) and no p-value.";

fn summary_markdown(setup: &Setup, r: &BudgetResults) -> String {
    let mut md = String::from("# atta budget study\n\n");
    let Some(twin) = r.sim_seconds.as_deref() else {
        md.push_str(&accounting_markdown(setup, r, None));
        return md;
    };
    md.push_str(&format!(
        "Both accountings from the same runs (`--unit both`, the default): budgets counted in genome evaluations ({}) and in simulated robot-seconds ({}: the same budgets times the generalist's evaluation time, so the generalist gets the same evaluations, runs and snapshots in both, and each specialist four times as many evaluations in sim-seconds as in evaluations at the default episode lengths). Each accounting has its own cells, tests, Holm families (across its budgets) and break-even.\n\n",
        join(&r.plan.budgets),
        join(&twin.plan.budgets)
    ));
    for acc in [r, twin] {
        md.push_str(&format!(
            "**Counted in {}:** {}\n\n",
            acc.plan.unit.name(),
            conclusion_text(acc)
        ));
    }
    md.push_str(&side_by_side_markdown(r, twin));
    for (acc, suffix) in [(r, ""), (twin, "-sim-seconds")] {
        md.push_str(&format!("\n# Counted in {}\n\n", acc.plan.unit.name()));
        md.push_str(&accounting_markdown(setup, acc, Some(suffix)));
    }
    md
}

fn join(budgets: &[u64]) -> String {
    budgets
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The two accountings' verdicts and break-even per budget, side by side.
fn side_by_side_markdown(e: &BudgetResults, s: &BudgetResults) -> String {
    let words = words(e);
    let mut md = words.say("## Both accountings side by side\n\n| evaluations | shift G − Di+Ci [exact CI] | Holm p | Holm TOST p | verdict | cost ratio [95 % CI] | sim-seconds | shift G − Di+Ci [exact CI] | Holm p | Holm TOST p | verdict | cost ratio [95 % CI] |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let cell = |r: &BudgetResults, i: usize| {
        let c = &r.answer.cells[i];
        let m = &c.main;
        let ratio = r
            .answer
            .break_even
            .get(i)
            .map_or("n/a".to_string(), |row| break_even_cells(row).1);
        format!(
            "{} | {:+.2} [{:+.2}, {:+.2}] | {} | {} | {} | {ratio}",
            c.budget,
            m.shift,
            m.shift_ci95.lo,
            m.shift_ci95.hi,
            p_value(m.p_holm),
            p_value(m.tost_p_holm),
            m.verdict
        )
    };
    for i in 0..e.answer.cells.len().min(s.answer.cells.len()) {
        md.push_str(&format!("| {} | {} |\n", cell(e, i), cell(s, i)));
    }
    md.push_str("\n(The cost ratio is that of the row's budget as the reference: the specialists' budget that matches the generalist pairs' score there, over that budget, in the row's accounting.)\n");
    md
}

/// The summary of one accounting (without the title); `figures` is the figures' suffix
/// in a study of both accountings (`None`: a single-accounting study).
fn accounting_markdown(setup: &Setup, r: &BudgetResults, figures: Option<&str>) -> String {
    let unit = r.plan.unit.name();
    let a = &r.answer;
    let mut md = String::new();
    let accounting = match figures {
        None => accounting_text(r),
        Some(_) => format!(
            "This part counts budgets in {unit}; the other accounting, from the same runs, has its own part."
        ),
    };
    md.push_str(&format!(
        "Seed {}, {} runs per behaviour and budget, population {}, budgets in {unit}: {}; dropper share F = {}, collector 1 − F. {}\nPost-evaluation per budget: {} trials of {} s per team (every team faces the same trials at every budget).\n\n{}\n\n",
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
        setup.config.posteval.time,
        accounting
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
    for c in &r.cells {
        if let Some(a) = &c.coevolution {
            md.push_str(&format!(
                "| {} | coevolution (both populations) | {} | {} | {} | {}{} |\n",
                c.budget,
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
    md.push_str(&format!(
        "\n## Generalist pairs vs in-order pairs per budget\n\n{} Equivalence margin ±{} objects (`--margin`).\n\n",
        words.say(METHOD),
        num(a.margin)
    ));
    md.push_str(&words.say("| budget | G pairs | mean | Di+Ci | mean | mean difference [BCa 95 %] | shift [exact CI, level] | U | p (exact) | Holm p | TOST p | Holm TOST p | A12 | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"));
    for c in &a.cells {
        let m = &c.main;
        md.push_str(&test_row(c.budget, m));
    }
    if !a.test_can_reach_significance {
        md.push_str(&format!(
            "\nWith {} vs {} runs the exact test cannot reach p < 0.05 whatever the scores (smallest possible p = {:.3}).\n",
            r.plan.runs,
            r.plan.runs,
            a.cells.first().map_or(1.0, |c| c.main.min_p)
        ));
    }
    md.push_str(&words.say(&format!(
        "\n## Break-even budget and cost ratio\n\nFrom the per-run curves of in-order pairs (run k's Dk+Ck at every budget, linear in log budget between budgets), the budget at which their mean first reaches the generalist pairs' mean at a reference budget, and the cost ratio (that budget / the reference budget, both in {unit}). 95 % percentile bootstrap intervals over runs ({} resamples of the generalist runs and the curves{}); \"not reached\" when it is not reached in the range, \"≤\" when already reached at the smallest budget.\n\n| reference ({unit}) | G pairs' score | break-even ({unit}) [95 % CI] | cost ratio [95 % CI] | resamples not reached |\n|---|---|---|---|---|\n",
        budget_answer::RESAMPLES,
        if r.plan.independent { ", each budget's runs on their own with --independent" } else { ", whole" }
    )));
    for row in &a.break_even {
        md.push_str(&break_even_row(row));
    }
    md.push_str(&coevolved_markdown(r));
    let pick = if r.plan.candidates > 1 {
        let k = r.plan.candidates.min(r.plan.runs);
        format!("The best pair is picked in two stages: the top {k} dropper and top {k} collector runs by single-robot selection fitness are re-evaluated as {} pairs on {} selection trials each (trial streams of their own, never the test trials; `posteval/pair-selection.csv`), and the pair with the best mean is the best pair. Its rank among the combinations (by team mean over the test trials) shows how well that pick works, and its interval is over its selection, its re-evaluation and its test trials (each bootstrap resample draws the dropper and the collector runs again, keeps the drawn candidates, resamples every candidate pair's selection trials and repeats the pick, then resamples the picked pair's test trials; pairs of runs that were never candidates are never picked).", k * k, setup.config.posteval.trials)
    } else {
        "The best pair is picked by single-robot selection trials; its rank among the combinations (by team mean) shows how well that pick works, and its interval is over its selection and its trials (each bootstrap resample draws the dropper and the collector runs again, repeats the pick among them and resamples the picked pair's trials).".to_string()
    };
    // With candidates the table also has the pick's re-evaluation (selection) mean.
    let reevaluated = r.plan.candidates > 1;
    let (sel_head, sel_rule, over) = if reevaluated {
        (
            " its selection mean |",
            "---|",
            "selection, re-evaluation and trials",
        )
    } else {
        ("", "", "selection and trials")
    };
    md.push_str(&words.say(&format!("\n## All combinations and the best pair\n\nThe K² combinations Di+Cj are not K² independent values: their interval is a crossed bootstrap over dropper and collector runs (and generalist runs), and they get no p-value. {pick}\n\n| budget | all Di+Cj | mean | G − all [crossed 95 %] | best pair | its mean |{sel_head} its rank | [95 % over {over}] |\n|---|---|---|---|---|---|{sel_rule}---|---|\n")));
    for c in &a.cells {
        let k = &c.combinations;
        let (bp, bm, rank, sel) = c.best_pair.as_ref().map_or(
            (
                "n/a".to_string(),
                "n/a".to_string(),
                "n/a".to_string(),
                "n/a".to_string(),
            ),
            |b| {
                (
                    b.team.clone(),
                    format!("{:.2}", b.mean),
                    format!("{} of {}", b.rank, b.of),
                    b.ci95_with_selection
                        .map_or("n/a".into(), |x| format!("[{:.2}, {:.2}]", x.lo, x.hi)),
                )
            },
        );
        let sel_mean = if reevaluated {
            let m = c.best_pair.as_ref().and_then(|b| b.selection_mean);
            format!(" {} |", m.map_or("n/a".into(), |m| format!("{m:.2}")))
        } else {
            String::new()
        };
        md.push_str(&format!(
            "| {} | {} × {} | {:.2} | {:+.2} [{:+.2}, {:+.2}] | {bp} | {bm} |{sel_mean} {rank} | {sel} |\n",
            c.budget, k.droppers, k.collectors, k.mean, k.mean_difference, k.ci95.lo, k.ci95.hi
        ));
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
    for c in &r.cells {
        if let Some(a) = &c.coevolution {
            for (name, f) in ["coevolved dropper", "coevolved collector"]
                .iter()
                .zip(&c.coevolved_fitness)
            {
                let d = Describe::of(f);
                md.push_str(&format!(
                    "| {} | {name} | {} | {:.2} | {} | {} |\n",
                    c.budget,
                    a.generations,
                    d.mean,
                    num(d.min),
                    num(d.max)
                ));
            }
        }
    }
    let suffix = figures.unwrap_or("");
    md.push_str(&format!("\n![team score against budget](figures/budget{suffix}.png)\n\n![best fitness against evaluations](figures/budget-fitness{suffix}.png)\n"));
    md
}

/// A row of a per-budget test table of `summary.md`: generalist pairs against the
/// specialist kind of `m`.
fn test_row(budget: u64, m: &budget_answer::MainTest) -> String {
    format!(
        "| {} | {} | {:.2} | {} | {:.2} | {:+.2} [{:+.2}, {:+.2}] | {:+.2} [{:+.2}, {:+.2}, {:.1} %] | {} | {} | {} | {} | {} | {:.3} | {} |\n",
        budget,
        m.generalist.n,
        m.generalist.mean,
        m.in_order.n,
        m.in_order.mean,
        m.mean_difference,
        m.mean_difference_bca95.lo,
        m.mean_difference_bca95.hi,
        m.shift,
        m.shift_ci95.lo,
        m.shift_ci95.hi,
        100.0 * m.shift_ci95.level,
        num(m.mann_whitney.u_x),
        p_value(m.mann_whitney.p_value),
        p_value(m.p_holm),
        p_value(m.tost.p_value),
        p_value(m.tost_p_holm),
        m.a12,
        m.verdict
    )
}

/// A row of a break-even table of `summary.md`.
fn break_even_row(row: &BreakEvenRow) -> String {
    let (b, ratio) = break_even_cells(row);
    format!(
        "| {} | {:.2} | {b} | {ratio} | {:.1} % |\n",
        row.reference,
        row.break_even.target,
        100.0 * row.break_even.share_not_reached
    )
}

/// The coevolved pairs' section of one accounting's summary (empty without them): per
/// budget the tests of generalist pairs against coevolved pairs, then their break-even.
fn coevolved_markdown(r: &BudgetResults) -> String {
    let Some(p) = &r.answer.coevolved else {
        return String::new();
    };
    let unit = r.plan.unit.name();
    let mut md = format!(
        "\n## Generalist pairs vs coevolved pairs per budget\n\nThe coevolution runs (a dropper population and a collector population evolved together, scored as pairs) get the whole budget, as the generalist does and as the dropper and the collector together do: a generation of both populations costs 2 × population member evaluations, each one pair episode (in sim-seconds two robots for `coevolution.eval_time`). The K coevolved pairs Pk are tested against the K generalist pairs as the in-order pairs are, with Holm families of their own across the budgets. Coevolved pairs catch up {}.\n\n| budget | G pairs | mean | Pk | mean | mean difference [BCa 95 %] | shift [exact CI, level] | U | p (exact) | Holm p | TOST p | Holm TOST p | A12 | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        p.catches_up_from
            .map_or("nowhere in the range".to_string(), |b| format!("from {b} {unit} on"))
    );
    for c in &r.answer.cells {
        let Some(m) = c.coevolved.as_ref().map(|t| &t.0) else {
            continue;
        };
        md.push_str(&test_row(c.budget, m));
    }
    md.push_str(&format!("\nBreak-even of the coevolved pairs (run k's Pk at every budget as its curve, as for the in-order pairs):\n\n| reference ({unit}) | G pairs' score | break-even ({unit}) [95 % CI] | cost ratio [95 % CI] | resamples not reached |\n|---|---|---|---|---|\n"));
    for row in &p.break_even {
        md.push_str(&break_even_row(row));
    }
    md
}

/// The table printed at the end of `atta budget` (one per accounting).
pub fn summary_table(r: &BudgetResults) -> String {
    let Some(twin) = r.sim_seconds.as_deref() else {
        return accounting_table(r, true);
    };
    let mut out = String::new();
    for acc in [r, twin] {
        out.push_str(&format!("counted in {}:\n", acc.plan.unit.name()));
        out.push_str(&accounting_table(acc, false));
        out.push_str(&format!("{}\n\n", conclusion_text(acc)));
    }
    out.push_str("Both accountings come from the same runs (summary.md has them side by side).\n");
    out
}

/// [`summary_table`] of one accounting; `alone` adds its accounting text and conclusion.
fn accounting_table(r: &BudgetResults, alone: bool) -> String {
    let words = words(r);
    let a = &r.answer;
    let mut out = format!(
        "{:>11} {:>8} {:>8} {:>8} {:>24} {:>9} {:>9} {:>9}  {}\n",
        r.plan.unit.name(),
        words.g(),
        words.in_order(),
        "all D+C",
        format!("shift G − {} [CI]", words.in_order()),
        "p exact",
        "Holm p",
        "TOST p",
        "verdict"
    );
    for c in &a.cells {
        let m = &c.main;
        out.push_str(&format!(
            "{:>11} {:>8.2} {:>8.2} {:>8.2} {:>24} {:>9} {:>9} {:>9}  {}\n",
            c.budget,
            m.generalist.mean,
            m.in_order.mean,
            c.combinations.mean,
            format!(
                "{:+.2} [{:+.2}, {:+.2}]",
                m.shift, m.shift_ci95.lo, m.shift_ci95.hi
            ),
            p_value(m.mann_whitney.p_value),
            p_value(m.p_holm),
            p_value(m.tost_p_holm),
            m.verdict
        ));
    }
    out.push_str(&format!(
        "(team means, objects in the nest; exact tests on team means, Holm across budgets; TOST within ±{} objects)\n",
        num(a.margin)
    ));
    out.push_str(&format!(
        "{:>11} {:>8} {:>30} {:>30}\n",
        "reference",
        words.g(),
        "break-even [95% CI]",
        "cost ratio [95% CI]"
    ));
    for row in &a.break_even {
        let (b, ratio) = break_even_cells(row);
        out.push_str(&format!(
            "{:>11} {:>8.2} {:>30} {:>30}\n",
            row.reference, row.break_even.target, b, ratio
        ));
    }
    if a.coevolved.is_some() {
        out.push_str(&format!(
            "{:>11} {:>8} {:>8} {:>24} {:>9} {:>9} {:>9}  {}\n",
            "coevolved",
            words.g(),
            "Pk",
            "shift G − Pk [CI]",
            "p exact",
            "Holm p",
            "TOST p",
            "verdict"
        ));
        for c in &a.cells {
            let Some(m) = c.coevolved.as_ref().map(|t| &t.0) else {
                continue;
            };
            out.push_str(&format!(
                "{:>11} {:>8.2} {:>8.2} {:>24} {:>9} {:>9} {:>9}  {}\n",
                c.budget,
                m.generalist.mean,
                m.in_order.mean,
                format!(
                    "{:+.2} [{:+.2}, {:+.2}]",
                    m.shift, m.shift_ci95.lo, m.shift_ci95.hi
                ),
                p_value(m.mann_whitney.p_value),
                p_value(m.p_holm),
                p_value(m.tost_p_holm),
                m.verdict
            ));
        }
    }
    if alone {
        out.push_str(&accounting_text(r));
        out.push('\n');
        out.push_str(&conclusion_text(r));
        out.push('\n');
    }
    out
}
