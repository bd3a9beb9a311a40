//! The report of a sweep: `summary.md`, the printed table and `figures/sweep.{png,svg}`
//! (the data files `sweep.csv` and `summary.json` are written by the protocol,
//! [`crate::study::sweep`]).

use std::path::Path;

use super::ReportError;
use super::{num, p_value, TeamWords, TEST_METHOD};
use crate::figures::{self, SweepCellScores};
use crate::files;
use crate::study::sweep::{CellSummary, SweepSummary};
use crate::study::Progress;

fn gen(v: Option<f64>) -> String {
    v.map(num).unwrap_or_else(|| "never".into())
}

fn gen_all(v: Option<usize>) -> String {
    v.map(|g| g.to_string()).unwrap_or_else(|| "never".into())
}

fn final_best(c: &CellSummary) -> String {
    c.final_best
        .iter()
        .map(|f| format!("{:.2}", f.mean))
        .collect::<Vec<_>>()
        .join(" / ")
}

/// The values of a cell, for tables: `0.02` for one axis, `key=v, key=v` for several.
fn values(c: &CellSummary) -> String {
    match c.values.as_slice() {
        [(_, v)] => v.clone(),
        vs => vs
            .iter()
            .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The facet of a cell in the sweep figure: every swept key but the last, `key=value`.
fn facet(c: &CellSummary) -> String {
    let n = c.values.len().saturating_sub(1);
    c.values[..n]
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `key (unit)` with the unit its comment in the printed defaults states (`, m`, `, s`,
/// `, m/s^2`, …), or `key` alone.
fn with_unit(key: &str) -> String {
    match crate::config::key_unit(key) {
        Some(u) => format!("{key} ({u})"),
        None => key.to_string(),
    }
}

/// "seed 1 in every cell" or, when an axis sets `key`, "seed per cell (`study.seed`)";
/// for runs: "5 runs per behaviour".
fn seeds_and_runs(s: &SweepSummary, what: &str, key: &str, base: u64, every: &str) -> String {
    if s.sweep.axes.iter().any(|a| a.key == key) {
        format!("{what} per cell (`{key}`)")
    } else if what == "seed" {
        format!("seed {base}{every}")
    } else {
        format!("{base} {what}")
    }
}

/// How the summaries name the sweep's teams (plain "teams" when cells differ in size).
fn words(s: &SweepSummary) -> TeamWords {
    TeamWords::common(
        s.cells
            .iter()
            .map(|c| TeamWords::new(c.team_size, c.droppers)),
    )
}

/// The sweep's table, as printed at the end of `atta sweep`.
pub fn summary_table(s: &SweepSummary) -> String {
    let keys: Vec<&str> = s.sweep.axes.iter().map(|a| a.key.as_str()).collect();
    let mut out = format!(
        "{:>4}  {:<24} {:>7} {:>7} {:>18} {:>6} {:>6} {:>8} {:>8}  verdict\n",
        "cell", "values", "G from", "all G", "final G / D / C", "G", "D+C", "p", "p Holm"
    );
    for c in &s.cells {
        out.push_str(&format!(
            "{:>4}  {:<24} {:>7} {:>7} {:>18} {:>6.2} {:>6.2} {:>8} {:>8}  {}\n",
            c.cell,
            values(c),
            gen(c.generalist_first_scoring_median),
            gen_all(c.generalist_first_scoring_all),
            final_best(c),
            c.comparison.a.mean,
            c.comparison.b.mean,
            p_value(c.comparison.mann_whitney.p_value),
            p_value(c.comparison.p_holm),
            c.verdict
        ));
    }
    out.push_str(&words(s).say(&format!(
        "(keys: {}; G from: median first generation from which a generalist run scores in every later one; G, D+C: mean team score of generalist pairs and in-order dropper-collector pairs Di+Ci)\n",
        keys.join(", ")
    )));
    out
}

/// `summary.md` of a sweep.
pub fn summary_markdown(s: &SweepSummary) -> String {
    let mut md = String::from("# atta sweep summary\n\n");
    md.push_str(&format!(
        "{} cells, {}, {}. Each cell is a full study folder under `cells/` (as `atta reproduce` writes it).\n\n",
        s.cells.len(),
        seeds_and_runs(s, "seed", "study.seed", s.sweep.seed, " in every cell"),
        seeds_and_runs(s, "runs per behaviour", "study.runs", s.sweep.runs as u64, ""),
    ));
    md.push_str("| axis | values |\n|---|---|\n");
    for a in &s.sweep.axes {
        md.push_str(&format!("| `{}` | {} |\n", a.key, a.values.join(", ")));
    }
    md.push_str("\n## Per cell\n\n");
    md.push_str("- **G from**: the first generation from which a generalist run's best fitness is above zero in every later generation — median over runs (\"never\" when most runs do not score by the last generation), and the first generation from which every run does (**all G**).\n");
    md.push_str("- **final best**: mean over runs of the best fitness of the last generation, generalist / dropper / collector.\n");
    let words = words(s);
    md.push_str(&format!(
        "- **{}, {}**: mean team score of the {} and of the in-order {}; **verdict** from the Holm-adjusted p (across the {} cells of this sweep) at α = {}.\n\n",
        words.g(),
        words.dc(),
        words.say("generalist pairs"),
        words.say("dropper–collector pairs (Di+Ci)"),
        s.cells.len(),
        s.alpha
    ));
    md.push_str(&format!("| cell | values | generations | G from | all G | final best G / D / C | {} | {} | difference [95 % CI] | U | p | p Holm | A12 | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n", words.g(), words.dc()));
    for c in &s.cells {
        let cmp = &c.comparison;
        md.push_str(&format!(
            "| [{}](cells/{}/summary.md) | {} | {} | {} | {} | {} | {:.2} | {:.2} | {:+.2} [{:+.2}, {:+.2}] | {} | {} | {} | {:.3} | {} |\n",
            c.cell,
            c.folder,
            values(c),
            c.generations,
            gen(c.generalist_first_scoring_median),
            gen_all(c.generalist_first_scoring_all),
            final_best(c),
            cmp.a.mean,
            cmp.b.mean,
            cmp.mean_difference,
            cmp.ci95[0],
            cmp.ci95[1],
            num(cmp.mann_whitney.u_x),
            p_value(cmp.mann_whitney.p_value),
            p_value(cmp.p_holm),
            cmp.a12,
            c.verdict
        ));
    }
    if let Some(c) = s
        .cells
        .iter()
        .find(|c| !c.comparison.can_reach_significance)
    {
        md.push_str(&format!(
            "\nWith {} vs {} teams the test cannot reach p < 0.05 whatever the scores (smallest possible p = {:.3}); use more runs (`--runs 5` or more).\n",
            c.comparison.a.n, c.comparison.b.n, c.comparison.min_p
        ));
    }
    md.push_str(&format!("\n{} Holm's correction is applied across the cells of the sweep.\n\n![team score per cell](figures/sweep.png)\n", words.say(TEST_METHOD)));
    md
}

/// Writes `summary.md` and `figures/sweep.{png,svg}` of a sweep, with a progress phase.
pub fn write(
    dir: &Path,
    s: &SweepSummary,
    y_top: f64,
    progress: &dyn Progress,
) -> Result<(), ReportError> {
    progress.message("sweep summary");
    progress.phase("sweep figures", "files", 2, 1, 0);
    files::write_atomic(&dir.join("summary.md"), summary_markdown(s).as_bytes())?;
    progress.advance(1);
    let cells: Vec<SweepCellScores> = s
        .cells
        .iter()
        .map(|c| SweepCellScores {
            facet: facet(c),
            label: c.values.last().map(|(_, v)| v.clone()).unwrap_or_default(),
            generalist: c.generalist_pairs.clone(),
            specialist: c.dropper_collector_pairs.clone(),
            note: format!(
                "p Holm {}{}",
                p_value(c.comparison.p_holm),
                if c.comparison.p_holm < s.alpha {
                    " *"
                } else {
                    ""
                }
            ),
        })
        .collect();
    let x_desc = s
        .sweep
        .axes
        .last()
        .map(|a| with_unit(&a.key))
        .unwrap_or_default();
    let words = words(s);
    figures::sweep(
        &dir.join("figures"),
        &cells,
        &words.say(&format!(
            "Team score per cell: generalist pairs vs in-order dropper–collector pairs ({}, {})",
            seeds_and_runs(s, "runs", "study.runs", s.sweep.runs as u64, ""),
            seeds_and_runs(s, "seed", "study.seed", s.sweep.seed, "")
        )),
        &x_desc,
        y_top,
        &[
            words.say("generalist pairs (one dot per run)"),
            words.say("in-order dropper–collector pairs (Di+Ci)"),
        ],
    )?;
    progress.advance(1);
    Ok(())
}
