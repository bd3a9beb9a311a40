//! Reporting: summary files, printed tables and figures of studies. A layer above the
//! study protocols ([`crate::study`]): it reads their results and never the other way
//! round.

pub mod budget;
pub mod reproduce;
pub mod sweep;
pub mod team_size;

use crate::study::posteval::Comparison;

/// A p-value: four decimals, or scientific notation below 1e-4.
pub fn p_value(p: f64) -> String {
    if p.is_nan() {
        "n/a".into()
    } else if p < 1e-4 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

/// A number: integers without decimals, others with two.
pub fn num(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e9 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// How the team-level test is done, for summaries.
pub const TEST_METHOD: &str = "The unit of replication is the evolutionary run: each team's value is its mean score over its trials, and groups of teams are compared on those team means — two-sided Mann–Whitney U test (normal approximation, tie- and continuity-corrected), Vargha–Delaney A12 = P(a generalist pair's mean is higher), ties ½, and a seeded percentile-bootstrap 95 % confidence interval (10 000 resamples) of the difference in means. Trial scores pooled over teams are given as description only.";

/// One comparison as a markdown table row: label, n, mean, n, mean, difference [CI], U,
/// p, (Holm p,) A12.
pub fn comparison_row(c: &Comparison, holm: bool) -> String {
    let holm_cell = if holm {
        format!(" {} |", p_value(c.p_holm))
    } else {
        String::new()
    };
    format!(
        "| {} | {} | {:.2} | {} | {:.2} | {:+.2} [{:+.2}, {:+.2}] | {} | {}{} |{} {:.3} ({}) |\n",
        c.label,
        c.a.n,
        c.a.mean,
        c.b.n,
        c.b.mean,
        c.mean_difference,
        c.ci95[0],
        c.ci95[1],
        num(c.mann_whitney.u_x),
        p_value(c.mann_whitney.p_value),
        if c.can_reach_significance { "" } else { " †" },
        holm_cell,
        c.a12,
        c.a12_magnitude
    )
}

/// The note for comparisons whose group sizes cannot reach p < 0.05.
pub fn unreachable_note(comparisons: &[&Comparison]) -> Option<String> {
    let too_few: Vec<String> = comparisons
        .iter()
        .filter(|c| !c.can_reach_significance)
        .map(|c| {
            format!(
                "{} vs {} teams (smallest possible p = {:.3})",
                c.a.n, c.b.n, c.min_p
            )
        })
        .collect();
    if too_few.is_empty() {
        return None;
    }
    let mut v: Vec<String> = Vec::new();
    for t in too_few {
        if !v.contains(&t) {
            v.push(t);
        }
    }
    Some(format!(
        "† Too few runs for this test to reach p < 0.05 at all, whatever the scores: {}. Use more runs (e.g. `--runs 10`).",
        v.join("; ")
    ))
}
