//! Conventions a user's tools expect: `--version` naming the build, shell completions and
//! man pages generated from the CLI definition, and plain progress lines when stderr is a
//! log file rather than a terminal.

use crate::common::*;

#[test]
fn version_names_the_commit_and_the_build_features() {
    let v = ok(&["--version"]);
    assert!(
        v.starts_with(&format!("atta {}", env!("CARGO_PKG_VERSION"))),
        "{v}"
    );
    assert!(v.contains("(commit ") && v.contains(", features: "), "{v}");
}

#[test]
fn completions_are_generated_for_bash_zsh_and_fish() {
    for (shell, marker) in [
        ("bash", "complete -F _atta"),
        ("zsh", "#compdef atta"),
        ("fish", "complete -c atta"),
    ] {
        let out = ok(&["completions", shell]);
        assert!(out.contains(marker), "{shell}: no `{marker}`");
        // Subcommands and their flags are in the completions.
        for word in ["reproduce", "team-size", "--resume"] {
            assert!(out.contains(word), "{shell} completions lack {word}");
        }
    }
    let err = fails(&["completions", "tcsh"]);
    assert!(err.contains("invalid value 'tcsh'"), "{err}");
}

#[test]
fn man_pages_cover_atta_and_every_subcommand() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("man1");
    let out = ok(&["man", "--out", s(&dir)]);
    assert!(out.contains("man pages"), "{out}");
    let top = std::fs::read_to_string(dir.join("atta.1")).unwrap();
    assert!(
        top.starts_with(".ie") || top.contains(".TH atta"),
        "{}",
        &top[..200.min(top.len())]
    );
    assert!(top.contains("reproduce"));
    let page = std::fs::read_to_string(dir.join("atta-reproduce.1")).unwrap();
    assert!(page.contains(".TH atta-reproduce") && page.contains("resume"));
    assert!(dir.join("atta-team-size.1").is_file() && dir.join("atta-man.1").is_file());
}

#[test]
fn without_a_terminal_long_commands_print_progress_lines() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let out = d.path().join("run");
    // Output captured: stderr is a pipe. An interval of 0 s prints a line per update.
    let o = atta()
        .env("ATTA_PROGRESS_SECS", "0")
        .args([
            "evolve",
            "--behaviour",
            "dropper",
            "--config",
            s(&cfg),
            "--threads",
            "1",
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert_eq!(lines.len(), 3, "one per generation: {err}");
    assert!(lines[2].contains("dropper run 1 3/3 (100 %)"), "{err}");
    // The default interval (60 s) prints nothing in a run this short.
    let o = atta()
        .args([
            "evolve",
            "--behaviour",
            "dropper",
            "--config",
            s(&cfg),
            "--threads",
            "1",
            "--out",
            s(&d.path().join("run2")),
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("progress: "));
}

/// The lines of `stdout` from the one starting with `header_start` to the line before the
/// first one starting with `until`.
fn table<'a>(stdout: &'a str, header_start: &str, until: &str) -> Vec<&'a str> {
    let lines: Vec<&str> = stdout.lines().collect();
    let first = lines
        .iter()
        .position(|l| l.trim_start().starts_with(header_start))
        .unwrap_or_else(|| panic!("no table starting {header_start:?} in {stdout}"));
    let end = lines[first..]
        .iter()
        .position(|l| l.trim_start().starts_with(until))
        .map_or(lines.len(), |e| first + e);
    lines[first..end].to_vec()
}

/// Asserts that every right-aligned column named in `columns` ends, in every row of
/// `rows[1..]`, where its name ends in the header `rows[0]`.
fn assert_right_aligned(rows: &[&str], columns: &[&str]) {
    let header: Vec<char> = rows[0].chars().collect();
    let mut from = 0;
    let mut ends = Vec::new();
    for name in columns {
        let name: Vec<char> = name.chars().collect();
        let at = (from..header.len())
            .find(|&i| header[i..].starts_with(&name))
            .unwrap_or_else(|| panic!("{:?} not in header {:?}", name, rows[0]));
        from = at + name.len();
        ends.push(from);
    }
    assert!(rows.len() > 1, "a table without rows: {rows:?}");
    for row in &rows[1..] {
        let c: Vec<char> = row.chars().collect();
        for (name, &end) in columns.iter().zip(&ends) {
            let last = c.get(end - 1).copied().unwrap_or(' ');
            let next = c.get(end).copied().unwrap_or(' ');
            assert!(
                last != ' ' && next == ' ',
                "column {name:?} does not end at character {end} in {row:?} (header {:?})",
                rows[0]
            );
        }
    }
}

#[test]
fn printed_summaries_fit_in_100_columns_and_their_tables_line_up() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config_file(tmp.path(), "tiny.toml", &tiny_config(2, 20.0));
    let study = tmp.path().join("study");
    let reproduce = ok(&["reproduce", "--config", s(&cfg), "--out", s(&study)]);
    let budget = ok(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "12,24",
        "--runs",
        "3",
        "--unit",
        "evaluations",
        "--out",
        s(&tmp.path().join("budget")),
    ]);
    let sizes = ok(&[
        "team-size",
        "--study",
        s(&study),
        "--sizes",
        "2,4",
        "--trials",
        "2",
        "--out",
        s(&tmp.path().join("sizes")),
    ]);
    for out in [&reproduce, &budget, &sizes] {
        // Every line but table rows and the last ("… done in … s; results in FOLDER
        // (files)") fits in 100 columns; table rows in 120.
        let lines: Vec<&str> = out.lines().collect();
        assert!(lines.len() > 5, "{out}");
        for l in &lines[..lines.len() - 1] {
            let width = if l.trim_start().contains("  ") {
                120
            } else {
                100
            };
            assert!(
                l.chars().count() <= width,
                "{} characters: {l:?}",
                l.chars().count()
            );
        }
        // No line is broken inside an interval.
        for l in &lines {
            assert_eq!(l.matches('[').count(), l.matches(']').count(), "{l:?}");
        }
    }
    // The comparisons' lines: label and team counts, then means, then the test.
    assert!(
        reproduce.contains(
            "generalist pairs vs in-order dropper-collector pairs: 3 vs 3 teams\n    mean "
        ),
        "{reproduce}"
    );
    assert_right_aligned(
        &table(&reproduce, "team ", "("),
        &["mean", "median", "IQR", "min", "max"],
    );
    assert_right_aligned(
        &table(&budget, "evaluations", "("),
        &[
            "evaluations",
            "G pairs",
            "Di+Ci",
            "all D+C",
            "shift G − Di+Ci [CI]",
            "p exact",
            "Holm p",
            "TOST p",
        ],
    );
    assert_right_aligned(
        &table(&budget, "reference", "Budgets count"),
        &[
            "reference",
            "G pairs",
            "break-even [95% CI]",
            "cost ratio [95% CI]",
        ],
    );
    assert_right_aligned(
        &table(&sizes, "arena", "size × kind"),
        &[
            "N",
            "objects",
            "G team",
            "G per robot",
            "D+C team",
            "D+C /robot",
            "p",
            "p Holm",
            "A12",
        ],
    );
}
