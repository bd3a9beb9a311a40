//! Reporting: summary files, printed tables and figures of studies. A layer above the
//! study protocols ([`crate::study`]): it reads their results and never the other way
//! round.

pub mod budget;
pub mod budget_grid;
pub mod reproduce;
pub mod sweep;
pub mod team_size;
pub mod transfer;

use crate::figures::FigureError;
use crate::files::FileError;
use crate::study::posteval::Comparison;
use crate::study::StudyError;

/// Errors of writing a report: its files, its figures, or the study results it reads.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// File problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// Figure problem.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// Reading the study's results failed.
    #[error(transparent)]
    Study(#[from] StudyError),
}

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

/// One comparison as a markdown table row: label (in `words`), n, mean, n, mean,
/// difference [CI], U, p, (Holm p,) A12.
pub fn comparison_row(c: &Comparison, holm: bool, words: &TeamWords) -> String {
    let holm_cell = if holm {
        format!(" {} |", p_value(c.p_holm))
    } else {
        String::new()
    };
    format!(
        "| {} | {} | {:.2} | {} | {:.2} | {:+.2} [{:+.2}, {:+.2}] | {} | {}{} |{} {:.3} ({}) |\n",
        words.say(&c.label),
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

/// How the summaries name the study's teams: with pairs (the default
/// `posteval.team_size = 2`) the words they always used ("generalist pairs", "G pairs",
/// "Di+Ci"), with larger teams what the teams are ("generalist teams (G×4)", "D+C teams
/// (D×2+C×2)", "Di×2+Ci×2"), and plain "teams" when the size differs between cells (a
/// sweep over `posteval.team_size`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TeamWords {
    /// (robots, droppers) of the teams; `None`: they differ between cells.
    sizes: Option<(usize, usize)>,
}

impl TeamWords {
    /// Teams of `robots` robots, `droppers` of them droppers in specialist teams.
    pub fn new(robots: usize, droppers: usize) -> TeamWords {
        TeamWords {
            sizes: Some((robots, droppers)),
        }
    }

    /// The words of `setup`'s teams (`posteval.team_size`, `posteval.droppers`).
    pub fn of_setup(setup: &crate::config::Setup) -> TeamWords {
        let p = &setup.config.posteval;
        TeamWords::new(p.team_size, p.droppers.of(p.team_size))
    }

    /// The words of post-evaluated teams, from their names (pairs when there are none).
    pub fn of_teams(teams: &[crate::study::posteval::TeamSummary]) -> TeamWords {
        let counts = |kind: &str| {
            teams
                .iter()
                .filter(|t| t.kind == kind)
                .find_map(|t| crate::team::Composition::parse(&t.team).ok())
                .map(|c| c.counts())
        };
        let robots = counts("generalist").map(|(g, _, _)| g);
        let droppers = counts("in-order").map(|(_, d, _)| d);
        match (robots, droppers) {
            (Some(n), Some(d)) => TeamWords::new(n, d),
            (Some(n), None) => TeamWords::new(n, n / 2),
            _ => TeamWords::new(2, 1),
        }
    }

    /// The words of several cells: theirs when they agree, plain "teams" otherwise.
    pub fn common(words: impl IntoIterator<Item = TeamWords>) -> TeamWords {
        let mut it = words.into_iter();
        let Some(first) = it.next() else {
            return TeamWords::new(2, 1);
        };
        if it.all(|w| w == first) {
            first
        } else {
            TeamWords { sizes: None }
        }
    }

    /// Whether the teams are pairs (the words of the study).
    pub fn pairs(&self) -> bool {
        self.sizes.is_some_and(|(n, _)| n == 2)
    }

    fn specialist_counts(&self) -> Option<String> {
        self.sizes.map(|(n, d)| format!("D×{d}+C×{}", n - d))
    }

    /// "generalist pairs", "generalist teams (G×4)" or "generalist teams".
    pub fn generalists(&self) -> String {
        match self.sizes {
            _ if self.pairs() => "generalist pairs".into(),
            Some((n, _)) => format!("generalist teams (G×{n})"),
            None => "generalist teams".into(),
        }
    }

    /// "G pairs", "G teams (G×4)" or "G teams".
    pub fn g(&self) -> String {
        match self.sizes {
            _ if self.pairs() => "G pairs".into(),
            Some((n, _)) => format!("G teams (G×{n})"),
            None => "G teams".into(),
        }
    }

    /// "D+C pairs", "D+C teams (D×2+C×2)" or "D+C teams".
    pub fn dc(&self) -> String {
        match self.specialist_counts() {
            _ if self.pairs() => "D+C pairs".into(),
            Some(c) => format!("D+C teams ({c})"),
            None => "D+C teams".into(),
        }
    }

    /// Same-run specialist teams: "Di+Ci", "Di×2+Ci×2" or "Di+Ci teams".
    pub fn in_order(&self) -> String {
        match self.sizes {
            _ if self.pairs() => "Di+Ci".into(),
            Some((n, d)) => format!("Di×{d}+Ci×{}", n - d),
            None => "Di+Ci teams".into(),
        }
    }

    /// Other specialist teams: "Di+Cj", "Di×2+Cj×2" or "Di+Cj teams".
    pub fn combinations(&self) -> String {
        match self.sizes {
            _ if self.pairs() => "Di+Cj".into(),
            Some((n, d)) => format!("Di×{d}+Cj×{}", n - d),
            None => "Di+Cj teams".into(),
        }
    }

    /// The post-evaluation figure's legend: generalist teams, in-order specialist teams,
    /// other specialist teams, coevolved pairs.
    pub fn posteval_legend(&self) -> [String; 4] {
        let same = match self.specialist_counts() {
            _ if self.pairs() => "in-order dropper–collector (Di+Ci)".to_string(),
            Some(c) => format!("in-order dropper–collector ({c})"),
            None => "in-order dropper–collector".to_string(),
        };
        [
            self.generalists(),
            same,
            "dropper–collector (other combinations)".into(),
            "coevolved dropper–collector (Pi)".into(),
        ]
    }

    /// "2 robots", "4 robots" or "robots as configured per cell".
    pub fn robots(&self) -> String {
        match self.sizes {
            Some((n, _)) => format!("{n} robots"),
            None => "robots as configured per cell".into(),
        }
    }

    /// `text` (a comparison label, a sentence) with the words for pairs replaced by those
    /// for these teams; unchanged for pairs.
    pub fn say(&self, text: &str) -> String {
        if self.pairs() {
            return text.to_string();
        }
        let specialists = match self.specialist_counts() {
            Some(c) => format!("teams ({c})"),
            None => "teams".into(),
        };
        text.replace(
            "dropper–collector pairs (Di+Ci)",
            &format!("dropper–collector teams ({})", self.in_order()),
        )
        .replace("generalist pairs", &self.generalists())
        .replace(
            "dropper-collector pairs",
            &format!("dropper-collector {specialists}"),
        )
        .replace(
            "dropper–collector pairs",
            &format!("dropper–collector {specialists}"),
        )
        .replace("a generalist pair's", "a generalist team's")
        .replace("(Di+Ci)", &format!("({})", self.in_order()))
    }
}

/// Terminal text with every line longer than `width` characters broken at spaces into
/// lines of at most `width`, each continuation indented 4 spaces more than its line (a
/// unit longer than the width stays whole). A line is never broken inside a number or
/// a word, inside a bracketed interval such as `[95% CI -0.10, +0.00]`, or around a
/// lone operator (`U = 3`, `p < 0.05` stay together). Lines that fit, and table rows
/// (lines with two spaces in a row after their indent), are unchanged: tables keep
/// their columns.
pub fn wrap_long_lines(text: &str, width: usize) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 16);
    for (i, line) in text.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let body = line.trim_start_matches(' ');
        if line.chars().count() <= width || body.contains("  ") {
            out.push_str(line);
            continue;
        }
        let indent = &line[..line.len() - body.len()];
        let continuation = format!("{indent}    ");
        let mut current = indent.to_string();
        let mut current_len = indent.len();
        let mut fresh = true;
        for unit in wrap_units(body) {
            let len = unit.chars().count();
            if !fresh && current_len + 1 + len > width {
                out.push_str(&current);
                out.push('\n');
                current = continuation.clone();
                current_len = continuation.len();
                fresh = true;
            }
            if !fresh {
                current.push(' ');
                current_len += 1;
            }
            current.push_str(&unit);
            current_len += len;
            fresh = false;
        }
        out.push_str(&current);
    }
    out
}

/// The unbreakable units of a line for [`wrap_long_lines`]: words, with a bracketed
/// group kept whole and a lone operator glued to the words on both sides.
fn wrap_units(body: &str) -> Vec<String> {
    const OPERATORS: [&str; 7] = ["=", "<", ">", "≤", "≥", "±", "−"];
    let mut units: Vec<String> = Vec::new();
    let mut depth = 0usize;
    let mut glue_next = false;
    for word in body.split(' ').filter(|w| !w.is_empty()) {
        let operator = OPERATORS.contains(&word);
        match units.last_mut() {
            Some(last) if depth > 0 || glue_next || operator => {
                last.push(' ');
                last.push_str(word);
            }
            _ => units.push(word.to_string()),
        }
        depth = (depth + word.matches('[').count()).saturating_sub(word.matches(']').count());
        glue_next = operator;
    }
    units
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_keep_the_words_of_the_study_and_larger_teams_say_what_they_are() {
        let pairs = TeamWords::new(2, 1);
        assert_eq!(
            (pairs.generalists(), pairs.g(), pairs.dc(), pairs.in_order()),
            (
                "generalist pairs".into(),
                "G pairs".into(),
                "D+C pairs".into(),
                "Di+Ci".into()
            )
        );
        let label = "generalist pairs vs in-order dropper-collector pairs";
        assert_eq!(pairs.say(label), label);
        assert_eq!(pairs.say(TEST_METHOD), TEST_METHOD);
        let four = TeamWords::new(4, 1);
        assert_eq!(
            four.say(label),
            "generalist teams (G×4) vs in-order dropper-collector teams (D×1+C×3)"
        );
        assert_eq!(
            (four.g(), four.in_order()),
            ("G teams (G×4)".into(), "Di×1+Ci×3".into())
        );
        assert!(four
            .say(TEST_METHOD)
            .contains("P(a generalist team's mean is higher)"));
        assert_eq!(
            four.say("the in-order dropper–collector pairs (Di+Ci)"),
            "the in-order dropper–collector teams (Di×1+Ci×3)"
        );
        // Cells of several sizes: plain "teams".
        let mixed = TeamWords::common([pairs, four]);
        assert_eq!(
            mixed.say(label),
            "generalist teams vs in-order dropper-collector teams"
        );
        assert_eq!(TeamWords::common([four, four]), four);
    }

    #[test]
    fn the_words_of_post_evaluated_teams_come_from_their_names() {
        let team = |name: &str| crate::study::posteval::TeamSummary {
            team: name.into(),
            kind: crate::study::posteval::team_kind(name).into(),
            best_pair: false,
            stats: crate::stats::Describe::of(&[1.0]),
            scores: vec![1.0],
        };
        let words = |names: &[&str]| {
            TeamWords::of_teams(&names.iter().map(|n| team(n)).collect::<Vec<_>>())
        };
        assert_eq!(words(&["G1", "D1+C1", "D1+C2"]), TeamWords::new(2, 1));
        assert_eq!(
            words(&["G1x8", "D1x3+C2x5", "D1x3+C1x5"]),
            TeamWords::new(8, 3)
        );
    }

    #[test]
    fn long_lines_wrap_at_spaces_outside_intervals_and_operators() {
        let line = "generalist pairs vs in-order dropper-collector pairs: 3 vs 3 teams, mean 0.00 vs 0.03, difference -0.03 [95% CI -0.10, +0.00], U = 3, p = 0.5050, A12 = 0.333 (medium)";
        let wrapped = wrap_long_lines(line, 60);
        let lines: Vec<&str> = wrapped.lines().collect();
        assert!(lines.len() >= 3, "{wrapped}");
        for l in &lines {
            assert!(l.chars().count() <= 60, "too long: {l:?}");
        }
        for l in &lines[1..] {
            assert!(
                l.starts_with("    ") && !l.starts_with("     "),
                "indent: {l:?}"
            );
        }
        // Nothing lost or reordered, and the kept-together groups are on one line.
        let words: Vec<&str> = wrapped.split_whitespace().collect();
        assert_eq!(words, line.split_whitespace().collect::<Vec<_>>());
        for group in [
            "[95% CI -0.10, +0.00],",
            "U = 3,",
            "p = 0.5050,",
            "A12 = 0.333",
        ] {
            assert!(
                lines.iter().any(|l| l.contains(group)),
                "{group} split: {wrapped}"
            );
        }
    }

    #[test]
    fn lines_that_fit_and_table_rows_are_unchanged() {
        let table = "  evaluations  G pairs\n         1000     3.50\n";
        assert_eq!(wrap_long_lines(table, 30), table);
        assert_eq!(wrap_long_lines(table, 10), table);
        // A unit longer than the width stays whole on its own line.
        let long = format!("a {} b", "x".repeat(40));
        assert_eq!(
            wrap_long_lines(&long, 20),
            format!("a\n    {}\n    b", "x".repeat(40))
        );
        // An indented line keeps its indent and continues 4 further in.
        assert_eq!(
            wrap_long_lines("  one two three", 9),
            "  one two\n      three"
        );
    }
}
