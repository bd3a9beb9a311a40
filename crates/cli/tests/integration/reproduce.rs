//! `atta reproduce` and `atta posteval` end to end on a tiny study.

use crate::common::*;
use std::path::Path;

fn reproduce(cfg: &Path, out: &Path, extra: &[&str]) -> String {
    reproduce_tiny(cfg, out, "11", extra)
}

fn is_png(p: &Path) -> bool {
    let b = std::fs::read(p).unwrap();
    b.len() > 10_000 && b.starts_with(b"\x89PNG\r\n\x1a\n")
}

fn is_svg(p: &Path) -> bool {
    let t = std::fs::read_to_string(p).unwrap();
    t.len() > 10_000
        && t.contains("<svg")
        && t.trim_end().ends_with("</svg>")
        && t.contains("<text")
}

#[test]
fn tiny_study_writes_every_output_and_they_parse() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let out = d.path().join("study");
    let stdout = reproduce(&cfg, &out, &[]);
    // The one-screen summary.
    assert!(
        stdout.contains("G1") && stdout.contains("D2+C2") && stdout.contains("A12"),
        "{stdout}"
    );
    for role in ["generalist", "dropper", "collector"] {
        for k in 1..=2 {
            let r = out.join(format!("evolution/{role}/run-{k}"));
            assert!(r.join("generations.csv").is_file(), "{}", r.display());
            assert!(r.join("best/gen-0002.genome").is_file());
            assert!(r.join("checkpoint.json").is_file());
        }
    }
    // scores.csv: header, 2 generalist + 4 dropper-collector teams × 3 trials.
    let scores = std::fs::read_to_string(out.join("posteval/scores.csv")).unwrap();
    let mut lines = scores.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("team,trial,score,nest_robot_x_m"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6 * 3);
    let teams: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(
        teams.into_iter().collect::<Vec<_>>(),
        ["D1+C1", "D1+C2", "D2+C1", "D2+C2", "G1", "G2"]
    );
    for r in &rows {
        let score: f64 = r[2].parse().unwrap();
        assert!((0.0..=7.0).contains(&score));
        // The nest robot starts in the nest, the source robot in the source.
        assert!(
            r[3].parse::<f64>().unwrap() < 1.5 && r[6].parse::<f64>().unwrap() >= 6.5,
            "{r:?}"
        );
    }
    // Every team faces the same start conditions in trial k.
    for k in 0..3 {
        let starts: std::collections::BTreeSet<String> = rows
            .iter()
            .filter(|r| r[1] == k.to_string())
            .map(|r| r[3..].join(","))
            .collect();
        assert_eq!(starts.len(), 1, "trial {k}: {starts:?}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"], 2);
    assert_eq!(summary["teams"].as_array().unwrap().len(), 6);
    assert_eq!(summary["evolution"].as_array().unwrap().len(), 3);
    assert_eq!(
        summary["evolution"][0]["per_generation"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    let p = summary["comparisons"][0]["mann_whitney"]["p_value"]
        .as_f64()
        .unwrap();
    assert!((0.0..=1.0).contains(&p));
    // The test is on team means: 2 generalist pairs vs 2 in-order pairs, which cannot
    // reach p < 0.05 whatever the scores — and the summary says so.
    let main = &summary["comparisons"][0];
    assert_eq!(
        (main["a"]["n"].as_u64(), main["b"]["n"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(main["a_trials_pooled"]["n"], 6);
    assert_eq!(main["can_reach_significance"], false);
    let ci = main["ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= ci[1].as_f64().unwrap());
    assert!(stdout.contains("unreachable with so few runs"), "{stdout}");
    let sel = std::fs::read_to_string(out.join("posteval/selection.csv")).unwrap();
    assert_eq!(sel.lines().count(), 1 + 4);
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| G1 |") && md.contains("Mann–Whitney"));
    assert!(
        md.contains("Too few runs for this test to reach p < 0.05"),
        "{md}"
    );
    assert!(md.contains("Description only"), "{md}");
    for f in ["fitness", "posteval"] {
        assert!(is_png(&out.join(format!("figures/{f}.png"))), "{f}.png");
        assert!(is_svg(&out.join(format!("figures/{f}.svg"))), "{f}.svg");
        let pdf = std::fs::read(out.join(format!("figures/{f}.pdf"))).unwrap();
        assert!(pdf.starts_with(b"%PDF-"), "{f}.pdf");
    }
    // The folder says which atta wrote it, how and when: one line per finished command.
    let version = ok(&["--version"]);
    let prov = std::fs::read_to_string(out.join("provenance.jsonl")).unwrap();
    assert_eq!(prov.lines().count(), 1, "{prov}");
    let p: serde_json::Value = serde_json::from_str(prov.trim()).unwrap();
    let commit = p["commit"].as_str().unwrap();
    assert!(
        version.contains(commit) && version.contains("features: "),
        "{version}"
    );
    assert_eq!(p["command"][1], "reproduce");
    assert!(p["command"].as_array().unwrap().iter().any(|a| a == "11"));
    assert!(p["started"].as_str().unwrap() <= p["finished"].as_str().unwrap());
    assert!(!p["host"].as_str().unwrap().is_empty());
    // No temporary files are left behind.
    assert!(tree(&out, &[])
        .keys()
        .all(|k| !k.to_string_lossy().contains(".tmp")));
    // An existing study folder is refused, and post-evaluation refuses to recompute
    // without --force.
    let err = fails(&[
        "reproduce",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--seed",
        "11",
        "--out",
        s(&out),
    ]);
    assert!(err.contains("--resume"), "{err}");
    let err = fails(&["posteval", "--study", s(&out)]);
    assert!(err.contains("--force"), "{err}");
    let again = ok(&["posteval", "--study", s(&out), "--force"]);
    assert!(again.contains("G1"));
    let prov = std::fs::read_to_string(out.join("provenance.jsonl")).unwrap();
    assert_eq!(
        prov.lines().count(),
        2,
        "the posteval adds its line: {prov}"
    );
    assert!(
        prov.lines().nth(1).unwrap().contains("\"posteval\""),
        "{prov}"
    );
}

#[test]
fn same_seed_gives_identical_study_on_one_and_two_threads() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    reproduce(&cfg, &a, &["--threads", "1"]);
    reproduce(&cfg, &b, &["--threads", "2"]);
    for f in [
        "posteval/scores.csv",
        "summary.json",
        "summary.md",
        "posteval/selection.csv",
        "figures/fitness.svg",
        "figures/posteval.svg",
        "figures/posteval.png",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_same_tree(&a, &b, &["timing.csv"]);
    // A different seed gives a different study.
    let c = d.path().join("c");
    reproduce_tiny(&cfg, &c, "12", &[]);
    assert_ne!(
        std::fs::read(a.join("posteval/scores.csv")).unwrap(),
        std::fs::read(c.join("posteval/scores.csv")).unwrap()
    );
}

#[test]
fn interrupted_study_resumes_without_redoing_finished_runs() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let (a, b) = (d.path().join("full"), d.path().join("resumed"));
    reproduce(&cfg, &a, &[]);
    // Interrupt the study (SIGKILL) once its first generation is checkpointed.
    let mut child = atta()
        .args([
            "reproduce",
            "--config",
            s(&cfg),
            "--runs",
            "2",
            "--seed",
            "11",
            "--out",
            s(&b),
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = b.join("evolution/generalist/run-1/checkpoint.json");
    for _ in 0..5000 {
        if first.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    assert!(
        !child.wait().unwrap().success(),
        "the study was meant to be killed"
    );
    assert!(first.exists() && !b.join("summary.json").exists());
    let out = reproduce(&cfg, &b, &["--resume"]);
    assert!(out.contains("study of 6 runs done"), "{out}");
    assert_same_tree(&a, &b, &["timing.csv"]);
    // Resuming a finished study redoes no run: no timing log grows.
    let timings = |dir: &Path| -> Vec<Vec<u8>> {
        tree(dir, &[])
            .into_iter()
            .filter(|(k, _)| k.ends_with("timing.csv"))
            .map(|(_, v)| v)
            .collect()
    };
    let before = timings(&a);
    assert_eq!(before.len(), 6);
    reproduce(&cfg, &a, &["--resume"]);
    assert_eq!(before, timings(&a));
    // Resuming with another configuration is refused.
    let err = fails(&[
        "reproduce",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--seed",
        "12",
        "--out",
        s(&b),
        "--resume",
    ]);
    assert!(
        err.contains("--seed 12 but the folder has study.seed = 11"),
        "{err}"
    );
}
