//! Conventions a user's tools expect: `--version` naming the build, shell completions and
//! man pages generated from the CLI definition, and plain progress lines when stderr is a
//! log file rather than a terminal.

mod common;

use common::*;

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
