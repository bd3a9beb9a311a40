//! Teams of any size: `posteval.team_size`, `atta team`, replays of any team,
//! `evolution.team_size`, capacity errors and bad team names, with the real binary.

use crate::common::*;
use std::path::{Path, PathBuf};

fn config_with(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let text = tiny_config(2, 20.0).replace("[posteval]\n", &format!("[posteval]\n{extra}\n"));
    config_file(dir, name, &text)
}

fn csv_rows(p: &Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn printed_mean(stdout: &str) -> f64 {
    let at = stdout.find("mean ").expect("mean printed") + 5;
    stdout[at..].split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn a_tiny_study_with_teams_of_four_and_atta_team_on_its_genomes() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_with(d.path(), "four.toml", "team_size = 4");
    let out = d.path().join("study");
    let stdout = reproduce_tiny(&cfg, &out, "3", &[]);
    assert!(
        stdout.contains("G1x4") && stdout.contains("D2x2+C2x2"),
        "{stdout}"
    );
    let written = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(written.contains("team_size = 4"), "{written}");
    let (header, rows) = csv_rows(&out.join("posteval/scores.csv"));
    assert!(
        header.starts_with("team,trial,score,robot0_x_m,robot0_y_m,robot0_theta_rad,robot1_x_m")
            && header.ends_with("robot3_x_m,robot3_y_m,robot3_theta_rad"),
        "{header}"
    );
    assert_eq!(rows.len(), 6 * 3);
    let teams: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(
        teams.into_iter().collect::<Vec<_>>(),
        [
            "D1x2+C1x2",
            "D1x2+C2x2",
            "D2x2+C1x2",
            "D2x2+C2x2",
            "G1x4",
            "G2x4"
        ]
    );
    for r in &rows {
        assert_eq!(r.len(), 3 + 4 * 3);
        let x = |i: usize| r[3 + 3 * i].parse::<f64>().unwrap();
        // Two robots start in the nest, two in the source (generalists alternate;
        // collectors in the nest, droppers in the source; nest robots first).
        assert!(
            x(0) < 1.5 && x(1) < 1.5 && x(2) >= 6.5 && x(3) >= 6.5,
            "{r:?}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let kinds: Vec<&str> = summary["teams"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "generalist",
            "generalist",
            "in-order",
            "combination",
            "combination",
            "in-order"
        ]
    );
    assert!(summary["best_pair"].as_str().unwrap().contains("x2+C"));
    // The summaries say what the teams are (teams of four, not pairs).
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("| generalist teams (G×4) vs in-order dropper-collector teams (D×2+C×2) |"),
        "{md}"
    );
    assert!(!md.contains("pair"), "{md}");
    assert!(
        stdout.contains(
            "generalist teams (G×4) vs in-order dropper-collector teams (D×2+C×2): 2 vs 2 teams"
        ),
        "{stdout}"
    );
    let svg = std::fs::read_to_string(out.join("figures/posteval.svg")).unwrap();
    assert!(
        svg.contains("per team, 4 robots,") && svg.contains("generalist teams (G×4)"),
        "the figure's title and legend"
    );

    // `atta team` on a study team scores what the post-evaluation scored, trial by trial;
    // the name may be written in any order.
    let csv = d.path().join("team.csv");
    let stdout = ok(&[
        "team",
        "--study",
        s(&out),
        "--team",
        "C1x2+D2x2",
        "--out",
        s(&csv),
    ]);
    let (h, mine) = csv_rows(&csv);
    assert_eq!(h, header);
    let theirs: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "D2x2+C1x2").collect();
    assert_eq!(mine.iter().collect::<Vec<_>>(), theirs);
    let mean = theirs
        .iter()
        .map(|r| r[2].parse::<f64>().unwrap())
        .sum::<f64>()
        / 3.0;
    assert_eq!(printed_mean(&stdout), mean, "{stdout}");
    assert!(stdout.contains("4 robots"), "{stdout}");
    // --out is never overwritten without --force.
    let again = fails(&[
        "team",
        "--study",
        s(&out),
        "--team",
        "G1x4",
        "--out",
        s(&csv),
    ]);
    assert!(again.contains("exists"), "{again}");

    // Any other team: 6 clones, more trials, more objects; replayed exactly.
    let big = d.path().join("big.csv");
    let stdout = ok(&[
        "team",
        "--study",
        s(&out),
        "--team",
        "G2x6",
        "--trials",
        "4",
        "--objects",
        "9",
        "--out",
        s(&big),
    ]);
    assert!(stdout.contains("6 robots, 9 objects, 4 trials"), "{stdout}");
    let (h, big_rows) = csv_rows(&big);
    assert!(h.ends_with("robot5_theta_rad"), "{h}");
    assert_eq!(big_rows.len(), 4);
    let page = d.path().join("g2x6.html");
    let replayed = ok(&[
        "replay",
        "--study",
        s(&out),
        "--team",
        "G2x6",
        "--trial",
        "3",
        "--objects",
        "9",
        "--out",
        s(&page),
    ]);
    let score: f64 = replayed
        .split("): score ")
        .nth(1)
        .and_then(|t| t.split(';').next())
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(score, big_rows[3][2].parse::<f64>().unwrap(), "{replayed}");
    // 20 s at 10 Hz plus the start, 6 robots.
    let traj = std::fs::read_to_string(page.with_extension("csv")).unwrap();
    assert_eq!(traj.lines().count(), 1 + 201 * 6);
    // The heatmap takes the same notation.
    let heat = d.path().join("heat.png");
    let h = ok(&[
        "heatmap",
        "--study",
        s(&out),
        "--team",
        "D1x3+C2",
        "--out",
        s(&heat),
    ]);
    assert!(h.contains("team D1x3+C2, 3 post-evaluation trials"), "{h}");
}

#[test]
fn a_large_team_scores_the_same_on_one_and_two_threads() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_with(d.path(), "tiny.toml", "");
    let out = d.path().join("study");
    reproduce_tiny(&cfg, &out, "4", &[]);
    let run = |threads: &str, name: &str| {
        let csv = d.path().join(name);
        ok(&[
            "team",
            "--study",
            s(&out),
            "--team",
            "D1x12+C2x12",
            "--trials",
            "4",
            "--threads",
            threads,
            "--out",
            s(&csv),
        ]);
        std::fs::read(csv).unwrap()
    };
    let one = run("1", "one.csv");
    assert_eq!(one, run("2", "two.csv"));
    assert_eq!(String::from_utf8(one).unwrap().lines().count(), 5);
}

#[test]
fn bad_teams_are_refused_naming_the_problem_and_nothing_is_written() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_with(d.path(), "tiny.toml", "");
    let out = d.path().join("study");
    reproduce_tiny(&cfg, &out, "4", &[]);
    let csv = d.path().join("never.csv");
    for (team, want) in [
        ("D1x0+C1", "term `D1x0`: zero robots"),
        (
            "D3+C1",
            "the study has no dropper run 3 (it has runs 1 to 2)",
        ),
        ("Q1+C1", "unknown role `Q`"),
        ("D1+", "empty term"),
        ("D1xtwo", "robot count `two` is not a whole number"),
        ("Dx2+Cx2", "needs run numbers"),
        (
            "G1x200",
            "100 robots cannot start in the nest (x 0–1.5 m, 4 m wide: 6.00 m²)",
        ),
        (
            "D1x30+C1",
            "30 robots and 7 objects cannot start in the source",
        ),
    ] {
        let err = fails(&["team", "--study", s(&out), "--team", team, "--out", s(&csv)]);
        assert!(err.contains(want), "{team}: {err}");
        assert!(!csv.exists());
    }
    let err = fails(&[
        "replay",
        "--study",
        s(&out),
        "--team",
        "G1x200",
        "--trial",
        "0",
        "--out",
        s(&d.path().join("p.html")),
    ]);
    assert!(err.contains("cannot start in the nest"), "{err}");
    let err = fails(&[
        "team",
        "--study",
        s(&out),
        "--team",
        "G1",
        "--objects",
        "5000",
    ]);
    assert!(err.contains("--objects 5000"), "{err}");
}

#[test]
fn team_sizes_that_do_not_fit_are_refused_at_the_configuration_check() {
    let d = tempfile::tempdir().unwrap();
    for (extra, evo, want) in [
        (
            "team_size = 64",
            "",
            "posteval.team_size: the study's team G1x64 does not fit: 32 robots and 7 objects cannot start in the source",
        ),
        ("team_size = 4\ndroppers = 4", "", "posteval.droppers: a specialist team needs"),
        ("objects = 300", "", "posteval.objects: the study's team G1 does not fit"),
        ("", "team_size = 80", "evolution.team_size: 80 generalist robots do not fit"),
        ("", "team_size = 0", "evolution.team_size: must be in 1..=1000, got 0"),
    ] {
        let text = tiny_config(2, 20.0)
            .replace("objects = 7\nselection_trials", "selection_trials")
            .replace("[posteval]\n", &format!("[posteval]\n{extra}\n"))
            .replace("[evolution]\n", &format!("[evolution]\n{evo}\n"));
        let cfg = config_file(d.path(), "bad.toml", &text);
        let out = d.path().join("never");
        let err = fails(&["reproduce", "--config", s(&cfg), "--out", s(&out)]);
        assert!(err.contains(want), "{extra} {evo}: {err}");
        assert!(err.contains("bad.toml, line"), "{err}");
        assert!(!out.exists());
    }
    // The same check for a --set value of a sweep.
    let cfg = config_with(d.path(), "tiny.toml", "");
    let err = fails(&[
        "sweep",
        "--config",
        s(&cfg),
        "--set",
        "posteval.team_size=4,64",
        "--out",
        s(&d.path().join("sw")),
    ]);
    assert!(err.contains("team G1x64 does not fit"), "{err}");
    assert!(!d.path().join("sw").exists());
}

#[test]
fn a_tiny_study_evolved_in_pairs_replays_its_genomes_with_two_robots() {
    let d = tempfile::tempdir().unwrap();
    let text = tiny_config(2, 20.0).replace("[evolution]\n", "[evolution]\nteam_size = 2\n");
    let cfg = config_file(d.path(), "pairs.toml", &text);
    let out = d.path().join("study");
    reproduce_tiny(&cfg, &out, "6", &[]);
    let written = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(written.contains("team_size = 2"), "{written}");
    for role in ["generalist", "dropper", "collector"] {
        let genome = out.join(format!("evolution/{role}/run-1/best/gen-0001.genome"));
        let page = d.path().join(format!("{role}.html"));
        let stdout = ok(&["replay", "--genome", s(&genome), "--out", s(&page)]);
        // The replay re-runs the recorded evaluation: same fitness, no warning.
        assert!(!stdout.contains("warning"), "{stdout}");
        let header = std::fs::read_to_string(&genome).unwrap();
        let fitness = header
            .split("fitness ")
            .nth(1)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .trim()
            .to_string();
        assert!(
            stdout.contains(&format!("score {fitness};")),
            "{stdout} vs {fitness}"
        );
        // Two robots per frame.
        let traj = std::fs::read_to_string(page.with_extension("csv")).unwrap();
        let robots: std::collections::BTreeSet<&str> = traj
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap())
            .collect();
        assert_eq!(robots.into_iter().collect::<Vec<_>>(), ["0", "1"], "{role}");
    }
}

#[test]
fn a_study_of_teams_of_clones_reports_its_division_of_labour() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(
        d.path(),
        "clones.toml",
        &tiny_config(2, 20.0).replace("[evolution]\n", "[evolution]\nteam_size = 2\n"),
    );
    let out = d.path().join("study");
    reproduce_tiny(&cfg, &out, "7", &[]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let runs = json["partition"]
        .as_array()
        .expect("partition in summary.json");
    assert_eq!(runs.len(), 2);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r["run"], i + 1);
        assert_eq!(r["robots"].as_array().unwrap().len(), 2);
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("## Division of labour in the evolved teams"),
        "{md}"
    );
    // A study of single robots has no such section.
    let single = d.path().join("single");
    reproduce_tiny(
        &config_file(d.path(), "one.toml", &tiny_config(2, 20.0)),
        &single,
        "7",
        &[],
    );
    let text = std::fs::read_to_string(single.join("summary.json")).unwrap();
    assert!(!text.contains("\"partition\""));
}
