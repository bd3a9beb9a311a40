//! The files of a team-size study ([`crate::study::team_size`]): `team_size.csv` (one row
//! per team and arena), `team_size.md` (per arena and size: team scores, per robot, the
//! Mann–Whitney test with Holm across the arena's sizes, A12; in a study with coevolution
//! runs a section comparing generalist with coevolved teams the same way) and the figure
//! `team_size.{svg,png}`; and the table printed at the end.

use std::path::Path;

use super::p_value;
use super::ReportError;
use crate::figures::{self, TeamSizeLine};
use crate::files;
use crate::study::team_size::{
    Arena, Interaction, Results, SizeComparison, ALPHA, INTERACTION_FAMILY, KINDS,
};
use crate::study::Progress;

/// The files [`write`] writes.
pub const FILES: &str =
    "team_size.csv, team_size.md, team_size.svg, team_size.pdf, team_size.png, cells/";

/// `team_size.csv`: one row per team and arena.
pub fn csv(r: &Results) -> String {
    let mut s = String::from("arena,size,kind,run,team,objects,trials,score,score_per_robot\n");
    for t in &r.rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            t.arena.name(),
            t.size,
            t.kind,
            t.run,
            t.team,
            t.objects,
            t.trials,
            t.score,
            t.score_per_robot
        ));
    }
    s
}

/// `G`, `D+C` or `P` for a kind.
fn short(kind: &str) -> &'static str {
    if kind == KINDS[0] {
        "G"
    } else if kind == KINDS[2] {
        "P"
    } else {
        "D+C"
    }
}

/// The kinds of `r`'s rows, in [`KINDS`] order.
fn kinds_of(r: &Results) -> Vec<&'static str> {
    KINDS
        .iter()
        .copied()
        .filter(|k| r.rows.iter().any(|t| t.kind == *k))
        .collect()
}

fn verdict(c: &SizeComparison) -> &'static str {
    if c.min_p >= ALPHA {
        "too few runs to tell"
    } else if c.p_holm >= ALPHA {
        "no significant difference"
    } else if c.generalist.mean > c.specialist.mean {
        "generalists better"
    } else {
        "specialists better"
    }
}

fn row(c: &SizeComparison) -> String {
    let n = c.size as f64;
    format!(
        "| {} | {} | {} | {:.2} ({:.1}–{:.1}) | {:.3} | {:.2} ({:.1}–{:.1}) | {:.3} | {} | {} | {} | {:.2} | {} |\n",
        c.arena.name(),
        c.size,
        c.objects,
        c.generalist.mean,
        c.generalist.min,
        c.generalist.max,
        c.generalist.mean / n,
        c.specialist.mean,
        c.specialist.min,
        c.specialist.max,
        c.specialist.mean / n,
        super::num(c.mann_whitney.u_x),
        p_value(c.mann_whitney.p_value),
        p_value(c.p_holm),
        c.a12,
        verdict(c)
    )
}

/// `team_size.md`.
pub fn markdown(r: &Results) -> String {
    let m = &r.manifest;
    let mut md = format!(
        "# Team size\n\nStudy `{}` (seed {}, {} runs per behaviour), {} trials per team. For every team size N and run i: the generalist team Gi×N and the in-order specialist team Di×N/2 + Ci×N/2. Arenas: **fixed** = the study's arena and objects; **density** = the arena N/2 times as wide (lights spread over the nest wall the same way) with N/2 times the objects.\n\n",
        m.study, m.seed, m.runs, m.trials
    );
    md.push_str(&format!(
        "Team score = mean objects in the nest over the team's trials (one value per evolutionary run); per robot = team score / N. Each row compares the {} generalist teams with the {} specialist teams on team scores: two-sided Mann–Whitney U (U of the generalist teams; normal approximation, tie- and continuity-corrected), p Holm-adjusted across the sizes of the arena, Vargha–Delaney A12 = P(a generalist team scores higher), verdict at α = {ALPHA} on the Holm-adjusted p.\n\n",
        m.runs, m.runs
    ));
    md.push_str("| arena | N | objects | G teams: mean (min–max) | G per robot | D+C teams: mean (min–max) | D+C per robot | U | p | p Holm | A12 | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for c in &r.comparisons {
        md.push_str(&row(c));
    }
    md.push_str(&interaction_markdown(r));
    md.push_str(&coevolved_markdown(r));
    if let Some(c) = r.comparisons.iter().find(|c| c.min_p >= ALPHA) {
        md.push_str(&format!(
            "\nWith {} runs per kind the test cannot reach p < {ALPHA} whatever the scores (smallest possible p = {:.3}); use a study with more runs.\n",
            c.generalist.n, c.min_p
        ));
    }
    md
}

/// The size × kind interaction section of `team_size.md`.
fn interaction_markdown(r: &Results) -> String {
    let mut md = format!(
        "\n## Do specialists degrade less as teams grow? (size × kind interaction)\n\nPer run and kind, the least-squares slope of the score per robot against log2 N (objects per robot per doubling of the team, over the sizes of the study); specialist slopes against generalist slopes on runs: Hodges–Lehmann shift (specialist − generalist; positive = specialists lose less) with its exact interval, exact two-sided Mann–Whitney test, Holm over a fixed family of {INTERACTION_FAMILY} tests (one per arena kind, fixed and density, whatever `--sizes` and `--arena` are). The per-size rows above are description: their p-values are Holm-adjusted within the arena's sizes only. At N = 2 both arenas are the same arena: that row is one cell, listed under each arena for the slopes.\n\n| arena | G slope (mean) | D+C slope (mean) | shift [exact CI, level] | p (exact) | p Holm | verdict |\n|---|---|---|---|---|---|---|\n"
    );
    md.push_str(&interaction_rows(r, KINDS[1]));
    md
}

/// The interaction table's rows of the specialist kind `kind` (a placeholder row without
/// slopes).
fn interaction_rows(r: &Results, kind: &str) -> String {
    let rows: String = r
        .interactions
        .iter()
        .filter(|i| i.kind == kind)
        .map(interaction_row)
        .collect();
    if rows.is_empty() {
        "| (fewer than two sizes: no slope) | | | | | | |\n".to_string()
    } else {
        rows
    }
}

fn interaction_row(i: &Interaction) -> String {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let verdict = if i.p_holm >= ALPHA {
        "no significant interaction"
    } else if i.shift > 0.0 {
        "specialists degrade less"
    } else {
        "specialists degrade more"
    };
    format!(
        "| {} | {:+.3} | {:+.3} | {:+.3} [{:+.3}, {:+.3}, {:.1} %] | {} | {} | {} |\n",
        i.arena.name(),
        mean(&i.generalist_slopes),
        mean(&i.specialist_slopes),
        i.shift,
        i.shift_ci95.lo,
        i.shift_ci95.hi,
        100.0 * i.shift_ci95.level,
        p_value(i.mann_whitney.p_value),
        p_value(i.p_holm),
        verdict
    )
}

/// The coevolved teams' section of `team_size.md` (empty without coevolution runs).
fn coevolved_markdown(r: &Results) -> String {
    if !r.comparisons.iter().any(|c| c.coevolved.is_some()) {
        return String::new();
    }
    let mut md = format!(
        "\n## Coevolved teams\n\nFor every N and coevolution run i the coevolved team Pi×N: N/2 clones of the dropper and N/2 of the collector that run i evolved together, on the same trials. Generalist teams against coevolved teams on team scores, as above (two-sided Mann–Whitney U of the generalist teams, p Holm-adjusted across the sizes of the arena in a family of its own, A12 = P(a generalist team scores higher)); then the size × kind interaction of the coevolved teams (P slope against G slope, Holm over its own family of {INTERACTION_FAMILY} arena kinds).\n\n| arena | N | objects | G teams: mean (min–max) | P teams: mean (min–max) | P per robot | U | p | p Holm | A12 | verdict |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for c in &r.comparisons {
        let Some(p) = &c.coevolved else { continue };
        let verdict = if c.min_p >= ALPHA {
            "too few runs to tell"
        } else if p.p_holm >= ALPHA {
            "no significant difference"
        } else if c.generalist.mean > p.coevolved.mean {
            "generalists better"
        } else {
            "coevolved teams better"
        };
        md.push_str(&format!(
            "| {} | {} | {} | {:.2} ({:.1}–{:.1}) | {:.2} ({:.1}–{:.1}) | {:.3} | {} | {} | {} | {:.2} | {} |\n",
            c.arena.name(),
            c.size,
            c.objects,
            c.generalist.mean,
            c.generalist.min,
            c.generalist.max,
            p.coevolved.mean,
            p.coevolved.min,
            p.coevolved.max,
            p.coevolved.mean / c.size as f64,
            super::num(p.mann_whitney.u_x),
            p_value(p.mann_whitney.p_value),
            p_value(p.p_holm),
            p.a12,
            verdict
        ));
    }
    md.push_str("\n| arena | G slope (mean) | P slope (mean) | shift [exact CI, level] | p (exact) | p Holm | verdict |\n|---|---|---|---|---|---|---|\n");
    md.push_str(&interaction_rows(r, KINDS[2]));
    md
}

/// The figure's lines: per arena and kind, the mean score per robot at each size.
pub fn lines(r: &Results) -> Vec<TeamSizeLine> {
    let mut out = Vec::new();
    for arena in &r.manifest.arenas {
        for (k, kind) in kinds_of(r).into_iter().enumerate() {
            let points = r
                .comparisons
                .iter()
                .filter(|c| c.arena == *arena)
                .filter_map(|c| {
                    let d = match k {
                        0 => &c.generalist,
                        1 => &c.specialist,
                        _ => &c.coevolved.as_ref()?.coevolved,
                    };
                    Some((c.size, d.mean / c.size as f64))
                })
                .collect();
            out.push(TeamSizeLine {
                name: format!("{}, {} arena", short(kind), arena.name()),
                // The post-evaluation figure's colours: coevolved pairs are its group 3.
                group: if k == 2 { 3 } else { k },
                dashed: *arena == Arena::Density,
                points,
            });
        }
    }
    out
}

/// Writes `team_size.csv`, `team_size.md` and the figure into `dir`, with a progress phase.
pub fn write(dir: &Path, r: &Results, progress: &dyn Progress) -> Result<(), ReportError> {
    progress.message("team-size tables");
    progress.phase("team-size files", "files", 3, 1, 0);
    files::write_atomic(&dir.join("team_size.csv"), csv(r).as_bytes())?;
    progress.advance(1);
    files::write_atomic(&dir.join("team_size.md"), markdown(r).as_bytes())?;
    progress.advance(1);
    let title = format!(
        "Score per robot against team size (seed {}, {} runs, {} trials per team)",
        r.manifest.seed, r.manifest.runs, r.manifest.trials
    );
    figures::team_size(dir, &lines(r), &title)?;
    progress.advance(1);
    Ok(())
}

/// The table printed at the end.
pub fn summary_table(r: &Results) -> String {
    let mut s = format!(
        "{:<8} {:>4} {:>7} {:>10} {:>12} {:>10} {:>12} {:>8} {:>8} {:>6}\n",
        "arena",
        "N",
        "objects",
        "G team",
        "G per robot",
        "D+C team",
        "D+C /robot",
        "p",
        "p Holm",
        "A12"
    );
    for c in &r.comparisons {
        let n = c.size as f64;
        s.push_str(&format!(
            "{:<8} {:>4} {:>7} {:>10.2} {:>12.3} {:>10.2} {:>12.3} {:>8} {:>8} {:>6.2}\n",
            c.arena.name(),
            c.size,
            c.objects,
            c.generalist.mean,
            c.generalist.mean / n,
            c.specialist.mean,
            c.specialist.mean / n,
            p_value(c.mann_whitney.p_value),
            p_value(c.p_holm),
            c.a12
        ));
    }
    for c in &r.comparisons {
        let Some(p) = &c.coevolved else { continue };
        s.push_str(&format!(
            "coevolved, {} arena, N = {}: P team {:.2} ({:.3} per robot) vs G team {:.2}, p {}, Holm p {}, A12 {:.2}\n",
            c.arena.name(),
            c.size,
            p.coevolved.mean,
            p.coevolved.mean / c.size as f64,
            c.generalist.mean,
            p_value(p.mann_whitney.p_value),
            p_value(p.p_holm),
            p.a12
        ));
    }
    for i in &r.interactions {
        let who = if i.kind == KINDS[2] {
            "coevolved"
        } else {
            "specialist"
        };
        s.push_str(&format!(
            "size × kind, {} arena: {who} − generalist slope of score per robot per doubling {:+.3} [{:+.3}, {:+.3}], exact p {}, Holm p {} (family: {INTERACTION_FAMILY} arena kinds)\n",
            i.arena.name(),
            i.shift,
            i.shift_ci95.lo,
            i.shift_ci95.hi,
            p_value(i.mann_whitney.p_value),
            p_value(i.p_holm)
        ));
    }
    s
}
