//! The report of a `reproduce` study: `summary.json`, `summary.md`, the printed table and
//! the figures (`fitness`, `posteval`).

use std::path::Path;

use super::ReportError;
use super::{comparison_row, num, p_value, unreachable_note, TeamWords, TEST_METHOD};
use crate::config::Setup;
use crate::figures::{self, FitnessPanel, TeamScores};
use crate::files;
use crate::stats::Describe;
use crate::study::posteval::TeamSummary;
use crate::study::reproduce::Summary;
use crate::study::Progress;

/// The files [`write`] writes into a study folder, in order (the last one last).
pub const FILES: &[&str] = &[
    "summary.json",
    "summary.md",
    "figures/fitness.svg",
    "figures/fitness.pdf",
    "figures/fitness.png",
    "figures/posteval.svg",
    "figures/posteval.pdf",
    "figures/posteval.png",
];

/// Writes `summary.json`, `summary.md` and `figures/` of a study, with a progress phase.
pub fn write(
    setup: &Setup,
    dir: &Path,
    summary: &Summary,
    progress: &dyn Progress,
) -> Result<(), ReportError> {
    progress.message("report");
    progress.phase("figures", "files", 2, 0, 0);
    let words = TeamWords::of_teams(&summary.teams);
    files::write_atomic(&dir.join("summary.json"), &files::pretty_json(summary))?;
    files::write_atomic(
        &dir.join("summary.md"),
        summary_markdown(setup, summary).as_bytes(),
    )?;
    let fig_dir = dir.join("figures");
    let panels: Vec<FitnessPanel> = summary
        .evolution
        .iter()
        .map(|e| {
            let mut p = if e.coevolved {
                coevolved_panel(setup, e.behaviour, e.histories.clone())
            } else {
                fitness_panel(setup, e.behaviour, e.histories.clone())
            };
            p.population = e.population_means.clone();
            p
        })
        .collect();
    figures::fitness(&fig_dir, &panels)?;
    progress.advance(1);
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
        pooled_groups(summary)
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
            "Post-evaluation: {} trials of {} s per team, {}, {} objects (* = best dropper + best collector)",
            setup.config.posteval.trials,
            setup.config.posteval.time,
            words.robots(),
            setup.config.posteval.objects
        ),
        setup.config.posteval.objects as f64,
        &words.posteval_legend(),
    )?;
    progress.advance(1);
    Ok(())
}

/// The fitness-figure panel of `role`'s runs.
pub fn fitness_panel(setup: &Setup, role: sim::Role, runs: Vec<Vec<f64>>) -> FitnessPanel {
    let b = setup.behaviour(role);
    FitnessPanel {
        title: format!(
            "{role} ({} s, {} objects)",
            b.params.eval_time, b.params.objects
        ),
        y_label: format!("best fitness (objects in {})", b.params.fitness_area),
        runs,
        population: Vec::new(),
        y_top: b.params.objects as f64,
    }
}

/// The fitness-figure panel of the coevolved populations of `role` (their fitness is the
/// pair's score).
pub fn coevolved_panel(setup: &Setup, role: sim::Role, runs: Vec<Vec<f64>>) -> FitnessPanel {
    let c = &setup.config.coevolution;
    FitnessPanel {
        title: format!(
            "coevolved {role} (pairs, {} s, {} obj.)",
            c.eval_time, c.objects
        ),
        y_label: "best fitness (pair's objects in nest)".into(),
        runs,
        population: Vec::new(),
        y_top: c.objects as f64,
    }
}

/// Studies with more teams than this show pooled groups in the figure and the printed
/// table (every team stays in `summary.md` and `summary.json`).
const MAX_TEAMS_SHOWN: usize = 24;

/// Colour group of a team kind in the post-evaluation figure.
fn kind_group(kind: &str) -> usize {
    match kind {
        "generalist" => 0,
        "in-order" => 1,
        "coevolved" => 3,
        _ => 2,
    }
}

/// Pooled trial scores of the generalist pairs, the in-order pairs, the best pair and the
/// other combinations (without the best pair): (label, colour group, scores).
fn pooled_groups(s: &Summary) -> Vec<(String, usize, Vec<f64>)> {
    let words = TeamWords::of_teams(&s.teams);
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
    for (label, kind) in [(words.g(), "generalist"), (words.in_order(), "in-order")] {
        let (n, scores) = pool(&|t| t.kind == kind);
        out.push((format!("{label} ({n} teams)"), kind_group(kind), scores));
    }
    // The best pair in the colour of what it is (a in-order pair or another combination),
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
        out.push((
            format!("other {} ({n} teams)", words.combinations()),
            2,
            other,
        ));
    }
    let (n, coevolved) = pool(&|t| t.kind == "coevolved");
    if n > 0 {
        out.push((format!("coevolved Pi ({n} teams)"), 3, coevolved));
    }
    out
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
    out.push_str("(* best dropper + best collector)\n\non team means (one per team):\n");
    let words = TeamWords::of_teams(&s.teams);
    for c in &s.comparisons {
        out.push_str(&format!(
            "{}: {} vs {} teams\n    mean {:.2} vs {:.2}, difference {:+.2} [95% CI {:+.2}, {:+.2}]\n    U = {}, p = {}{}, A12 = {:.3} ({})\n",
            words.say(&c.label),
            c.a.n,
            c.b.n,
            c.a.mean,
            c.b.mean,
            c.mean_difference,
            c.ci95[0],
            c.ci95[1],
            num(c.mann_whitney.u_x),
            p_value(c.mann_whitney.p_value),
            if c.can_reach_significance { "" } else { " (p < 0.05 unreachable with so few runs)" },
            c.a12,
            c.a12_magnitude
        ));
    }
    out
}

fn summary_markdown(setup: &Setup, s: &Summary) -> String {
    let words = TeamWords::of_teams(&s.teams);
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
            "| {}{} | {} | {:.2} | {} | {} |\n",
            if e.coevolved { "coevolved " } else { "" },
            e.behaviour,
            runs.join(", "),
            e.final_mean,
            num(e.final_min),
            num(e.final_max)
        ));
    }
    if !s.partition.is_empty() {
        md.push_str(&format!(
            "\n## Division of labour in the evolved teams\n\nEach generalist run's final genome as its team of {} clones, {} trials of the generalist's setup: objects each robot let go of on the slope and picked up in the cache, and the partition index ½ Σ|slope share − cache share| (1: the robots that drop never pick and vice versa; 0: no division; docs/model.md).\n\n| run | slope drops per robot | cache picks per robot | index |\n|---|---|---|---|\n",
            setup.config.evolution.team_size, setup.config.posteval.selection_trials
        ));
        for r in &s.partition {
            let per = |f: fn(&crate::partition::RobotEvents) -> usize| {
                let v: Vec<String> = r
                    .partition
                    .robots
                    .iter()
                    .map(|e| f(e).to_string())
                    .collect();
                v.join(", ")
            };
            md.push_str(&format!(
                "| {} | {} | {} | {} |\n",
                r.run,
                per(|e| e.slope_drops),
                per(|e| e.cache_picks),
                r.partition
                    .index
                    .map_or("undefined".to_string(), |i| format!("{i:.2}"))
            ));
        }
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
        "\n{}: **{}**.\n\n## Post-evaluation (objects in the nest)\n\n",
        if words.pairs() {
            "Best pair"
        } else {
            "Best dropper with best collector"
        },
        s.best_pair
    ));
    md.push_str(
        "| team | kind | mean | median | IQR | min | max |\n|---|---|---|---|---|---|---|\n",
    );
    for t in &s.teams {
        md.push_str(&format!("| {} |\n", team_cells(t, "**", "**").join(" | ")));
    }
    md.push_str(&format!("\n## Generalists vs specialists\n\n{}\n\n| comparison | teams | mean | teams | mean | difference [95 % CI] | U | p | A12 |\n|---|---|---|---|---|---|---|---|---|\n", words.say(TEST_METHOD)));
    for c in &s.comparisons {
        md.push_str(&comparison_row(c, false, &words));
    }
    let refs: Vec<_> = s.comparisons.iter().collect();
    if let Some(note) = unreachable_note(&refs) {
        md.push_str(&format!("\n{note}\n"));
    }
    md.push_str("\nDescription only (trial scores pooled over the teams of each group, not a test):\n\n| comparison | trials | mean | trials | mean |\n|---|---|---|---|---|\n");
    for c in &s.comparisons {
        md.push_str(&format!(
            "| {} | {} | {:.2} | {} | {:.2} |\n",
            words.say(&c.label),
            c.a_trials_pooled.n,
            c.a_trials_pooled.mean,
            c.b_trials_pooled.n,
            c.b_trials_pooled.mean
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
            partition: Vec::new(),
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
