//! `atta budget` end to end on tiny studies: outputs, snapshots = fresh shorter runs,
//! determinism across threads, kill and resume, bad input.

use crate::common::*;
use std::path::Path;

/// The tiny test configuration (population 6; evaluations of 30/20/20 s).
fn tiny(dir: &Path) -> std::path::PathBuf {
    config_file(dir, "tiny.toml", &tiny_config(3, 30.0))
}

fn budget(cfg: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "budget",
        "--config",
        s(cfg),
        "--budgets",
        "12,24,40",
        "--runs",
        "3",
        "--seed",
        "5",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

fn is_png(p: &Path) -> bool {
    let b = std::fs::read(p).unwrap();
    b.len() > 10_000 && b.starts_with(b"\x89PNG\r\n\x1a\n")
}

fn is_svg(p: &Path) -> bool {
    let t = std::fs::read_to_string(p).unwrap();
    t.len() > 5_000 && t.contains("<svg") && t.trim_end().ends_with("</svg>") && t.contains("<text")
}

#[test]
fn tiny_budget_study_writes_every_output_and_they_parse() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let out = d.path().join("b");
    let stdout = budget(&cfg, &out, &["--unit", "evaluations"]);
    // Long notes wrap at 100 columns (continuations indented by four spaces).
    let stdout = stdout.replace("\n    ", " ");
    // 40 evaluations do not make whole generations of 6: said, with what is used.
    assert!(
        stdout.contains("note: budget 40 evaluations: the generalist share of 40 evaluations buys 6 generation(s) of 6 (36 evaluations, rounded down)"),
        "{stdout}"
    );
    // (Long lines are wrapped for the terminal: compare words.)
    let words = stdout.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(words.contains("cannot reach p < 0.05 at all"), "{stdout}");
    // Shared runs evolved to the largest budget: 6 generalist, 3 specialist generations.
    for (role, gens) in [("generalist", 6), ("dropper", 3), ("collector", 3)] {
        for k in 1..=3 {
            let r = out.join(format!("evolution/{role}/run-{k}"));
            let g = std::fs::read_to_string(r.join("generations.csv")).unwrap();
            assert_eq!(g.lines().count(), 1 + gens, "{}", r.display());
        }
    }
    // budget.csv: per budget 9 evolution rows and 3 + 9 team rows.
    let csv = std::fs::read_to_string(out.join("budget.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "budget,unit,record,kind,team,run,generations,evaluations,best_pair,trials,value"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3 * (9 + 12));
    for r in &rows {
        assert_eq!(r.len(), 11, "{r:?}");
        let v: f64 = r[10].parse().unwrap();
        assert!((0.0..=7.0).contains(&v), "{r:?}");
    }
    let teams_12: Vec<&str> = rows
        .iter()
        .filter(|r| r[0] == "12" && r[2] == "team")
        .map(|r| r[4])
        .collect();
    assert_eq!(teams_12.len(), 12);
    assert!(rows.iter().any(|r| r[0] == "24"
        && r[2] == "evolution"
        && r[3] == "dropper"
        && r[6] == "2"
        && r[7] == "12"));
    assert_eq!(
        rows.iter().filter(|r| r[8] == "true").count(),
        3,
        "one best pair per budget"
    );
    // Each cell's post-evaluation, like reproduce's.
    for b in [12, 24, 40] {
        let p = out.join(format!("cells/budget-{b}/posteval"));
        let scores = std::fs::read_to_string(p.join("scores.csv")).unwrap();
        assert_eq!(scores.lines().count(), 1 + 12 * 3);
        let sel = std::fs::read_to_string(p.join("selection.csv")).unwrap();
        assert_eq!(sel.lines().count(), 1 + 6);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["cells"].as_array().unwrap().len(), 3);
    assert_eq!(summary["plan"]["unit"], "evaluations");
    assert_eq!(summary["cells"][2]["allocations"][0]["generations"], 6);
    assert_eq!(summary["cells"][2]["allocations"][0]["rounded"], true);
    let answer = &summary["answer"];
    let main = &answer["cells"][0]["main"];
    assert_eq!(
        (
            main["generalist"]["n"].as_u64(),
            main["in_order"]["n"].as_u64()
        ),
        (Some(3), Some(3))
    );
    let holm = main["p_holm"].as_f64().unwrap();
    assert!(holm >= main["mann_whitney"]["p_value"].as_f64().unwrap());
    assert_eq!(main["mann_whitney"]["method"], "exact");
    // 3 vs 3: exact p ≥ 2 / C(6, 3) = 0.1, the 95 % shift interval reaches only 90 %.
    assert!(main["mann_whitney"]["p_value"].as_f64().unwrap() >= 0.1 - 1e-12);
    assert!((main["shift_ci95"]["level"].as_f64().unwrap() - 0.9).abs() < 1e-12);
    assert_eq!(answer["margin"], 0.5);
    assert_eq!(answer["test_can_reach_significance"], false);
    assert_eq!(answer["break_even"].as_array().unwrap().len(), 3);
    // Combinations: a crossed interval, no p-value.
    let comb = &answer["cells"][0]["combinations"];
    assert_eq!(
        (comb["droppers"].as_u64(), comb["collectors"].as_u64()),
        (Some(3), Some(3))
    );
    assert!(comb.get("p_value").is_none() && comb["ci95"]["lo"].is_number());
    assert!(summary["accounting"]["sim_seconds_ratio"].as_f64().unwrap() > 0.0);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("budget.json")).unwrap()).unwrap();
    assert_eq!(manifest["plan"]["budgets"], serde_json::json!([12, 24, 40]));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("Cells share runs")
            && md.contains("Holm TOST p")
            && md.contains("Break-even budget and cost ratio")
            && md.contains("Budgets count genome evaluations")
            && md.contains("| 40 | dropper | 20 | 3 | 18 | 18 (rounded) |"),
        "{md}"
    );
    for f in ["budget", "budget-fitness"] {
        assert!(is_png(&out.join(format!("figures/{f}.png"))), "{f}.png");
        assert!(is_svg(&out.join(format!("figures/{f}.svg"))), "{f}.svg");
    }
    // The three behaviours' fitness definitions count different things: one panel each,
    // with its own y axis, in behaviour order.
    let svg = std::fs::read_to_string(out.join("figures/budget-fitness.svg")).unwrap();
    let at = |text: &str| {
        svg.find(text)
            .unwrap_or_else(|| panic!("{text:?} not in budget-fitness.svg"))
    };
    assert!(
        at("generalist runs (30 s") < at("dropper runs (20 s")
            && at("dropper runs (20 s") < at("collector runs (20 s")
    );
    assert_eq!(
        svg.matches("best fitness (objects in nest)").count(),
        2,
        "generalist, collector"
    );
    assert_eq!(
        svg.matches("best fitness (objects in cache)").count(),
        1,
        "dropper"
    );
    assert!(tree(&out, &[])
        .keys()
        .all(|k| !k.to_string_lossy().contains(".tmp")));
    // A used folder is refused; resuming with other options is refused and leaves it be.
    let before = tree(&out, &[]);
    let err = fails(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "12,24,40",
        "--runs",
        "3",
        "--seed",
        "5",
        "--out",
        s(&out),
    ]);
    assert!(err.contains("--resume"), "{err}");
    let err = fails(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "12,24",
        "--runs",
        "3",
        "--seed",
        "5",
        "--out",
        s(&out),
        "--resume",
    ]);
    assert!(
        err.contains("--budgets 12,24 but the folder has budgets 12,24,40"),
        "{err}"
    );
    assert_eq!(before, tree(&out, &[]));
    // Bad flags name themselves.
    for (flag, args) in [
        ("--split", vec!["--split", "1.5"]),
        ("--budgets", vec!["--budgets", "20,10"]),
        ("--runs", vec!["--runs", "0"]),
        ("--generations", vec!["--generations", "4"]),
    ] {
        let mut a = vec!["budget", "--config", s(&cfg), "--out"];
        let fresh = d.path().join(format!("bad{flag}"));
        a.push(s(&fresh));
        a.extend(args);
        let err = fails(&a);
        assert!(err.contains(flag), "{flag}: {err}");
        assert!(!fresh.exists());
    }
}

#[test]
fn snapshots_equal_fresh_shorter_runs_and_a_cell_equals_reproduce() {
    let d = tempfile::tempdir().unwrap();
    // Generalist evaluations cost 40 s and specialist ones 20 s: in sim-seconds a budget of
    // 480 gives every behaviour 12 evaluations = 2 generations of 6, like `reproduce
    // --generations 2`.
    let text = tiny_config(3, 30.0).replacen("eval_time = 30.0", "eval_time = 40.0", 1);
    let cfg = config_file(d.path(), "sim.toml", &text);
    let out = d.path().join("b");
    let stdout = ok(&[
        "budget",
        "--config",
        s(&cfg),
        "--unit",
        "sim-seconds",
        "--budgets",
        "480,1440",
        "--runs",
        "2",
        "--seed",
        "9",
        "--out",
        s(&out),
    ]);
    assert!(!stdout.contains("note:"), "{stdout}");
    // Runs went to 1440 s: generalist 36 evaluations = 6 generations, specialists 36 each.
    let long = out.join("evolution/dropper/run-2");
    assert_eq!(
        std::fs::read_to_string(long.join("generations.csv"))
            .unwrap()
            .lines()
            .count(),
        7
    );
    // A fresh 2-generation run with the same seed ends exactly with the snapshot.
    let short = d.path().join("short");
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--seed",
        "9",
        "--run",
        "2",
        "--generations",
        "2",
        "--out",
        s(&short),
    ]);
    for g in 0..2 {
        let f = format!("best/gen-{g:04}.genome");
        assert_eq!(
            std::fs::read(short.join(&f)).unwrap(),
            std::fs::read(long.join(&f)).unwrap(),
            "{f}"
        );
    }
    let lines = |p: &Path, n: usize| -> Vec<String> {
        std::fs::read_to_string(p.join("generations.csv"))
            .unwrap()
            .lines()
            .take(n)
            .map(str::to_string)
            .collect()
    };
    assert_eq!(lines(&short, 3), lines(&long, 3));
    assert_ne!(
        std::fs::read(short.join("best/gen-0001.genome")).unwrap(),
        std::fs::read(long.join("best/gen-0005.genome")).unwrap()
    );
    // The 480 s cell is the post-evaluation `reproduce` gives 2-generation runs.
    let study = d.path().join("study");
    ok(&[
        "reproduce",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--seed",
        "9",
        "--generations",
        "2",
        "--out",
        s(&study),
    ]);
    for f in ["scores.csv", "selection.csv"] {
        assert_eq!(
            std::fs::read(out.join("cells/budget-480/posteval").join(f)).unwrap(),
            std::fs::read(study.join("posteval").join(f)).unwrap(),
            "{f}"
        );
    }
    // With --independent every cell has fresh runs of its own length.
    let ind = d.path().join("ind");
    ok(&[
        "budget",
        "--config",
        s(&cfg),
        "--unit",
        "sim-seconds",
        "--budgets",
        "480,1440",
        "--runs",
        "2",
        "--seed",
        "9",
        "--out",
        s(&ind),
        "--independent",
    ]);
    assert!(!ind.join("evolution").exists());
    let c480 = ind.join("cells/budget-480/evolution/dropper/run-2");
    assert_eq!(
        std::fs::read_to_string(c480.join("generations.csv"))
            .unwrap()
            .lines()
            .count(),
        3
    );
    let c1440 = ind.join("cells/budget-1440/evolution/dropper/run-2");
    assert_eq!(
        std::fs::read_to_string(c1440.join("generations.csv"))
            .unwrap()
            .lines()
            .count(),
        7
    );
    assert_ne!(
        std::fs::read(c480.join("best/gen-0001.genome")).unwrap(),
        std::fs::read(c1440.join("best/gen-0001.genome")).unwrap(),
        "independent cells do not share runs"
    );
    let md = std::fs::read_to_string(ind.join("summary.md")).unwrap();
    assert!(md.contains("own fresh runs"), "{md}");
}

/// The rows of `budget.csv` of one unit.
fn csv_rows(dir: &Path, unit: &str) -> Vec<String> {
    std::fs::read_to_string(dir.join("budget.csv"))
        .unwrap()
        .lines()
        .filter(|l| l.split(',').nth(1) == Some(unit))
        .map(str::to_string)
        .collect()
}

#[test]
fn both_accountings_from_one_study_equal_the_two_single_accounting_studies() {
    // The default (`--unit both`) answers in evaluations and in sim-seconds from the same
    // runs: each accounting's rows must be what a study of that accounting alone gives
    // (same genomes, same trials), at the budgets times the generalist's eval_time (30 s).
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let both = d.path().join("both");
    let stdout = budget(&cfg, &both, &[]);
    assert!(
        stdout.contains("counted in evaluations:") && stdout.contains("counted in sim-seconds:"),
        "{stdout}"
    );
    let evals = d.path().join("evals");
    budget(&cfg, &evals, &["--unit", "evaluations"]);
    let secs = d.path().join("secs");
    ok(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "360,720,1200",
        "--unit",
        "sim-seconds",
        "--runs",
        "3",
        "--seed",
        "5",
        "--out",
        s(&secs),
    ]);
    let e = csv_rows(&both, "evaluations");
    assert_eq!(e.len(), 3 * (9 + 12));
    assert_eq!(e, csv_rows(&evals, "evaluations"));
    let t = csv_rows(&both, "sim-seconds");
    assert_eq!(t.len(), 3 * (9 + 12));
    assert_eq!(t, csv_rows(&secs, "sim-seconds"));
    for b in [360, 720, 1200] {
        for f in ["scores.csv", "selection.csv"] {
            assert_eq!(
                std::fs::read(both.join(format!("cells/sim-seconds/budget-{b}/posteval/{f}")))
                    .unwrap(),
                std::fs::read(secs.join(format!("cells/budget-{b}/posteval/{f}"))).unwrap(),
                "{b} {f}"
            );
        }
    }
    // The runs are shared: no generalist run twice, specialists evolved to what the
    // sim-seconds accounting needs (20 s episodes: 600 s of 1200 buy 30 evaluations = 5
    // generations of 6).
    assert!(!both.join("cells/sim-seconds/budget-360/evolution").exists());
    let g = std::fs::read_to_string(both.join("evolution/dropper/run-1/generations.csv")).unwrap();
    assert_eq!(g.lines().count(), 1 + 5);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(both.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["plan"]["both"], true);
    assert_eq!(summary["plan"]["unit"], "evaluations");
    assert_eq!(summary["sim_seconds"]["plan"]["unit"], "sim-seconds");
    assert_eq!(
        summary["sim_seconds"]["plan"]["budgets"],
        serde_json::json!([360, 720, 1200])
    );
    let single: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(secs.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["sim_seconds"]["answer"], single["answer"]);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(both.join("budget.json")).unwrap()).unwrap();
    assert_eq!(manifest["sim_seconds_cells"].as_array().unwrap().len(), 3);
    let md = std::fs::read_to_string(both.join("summary.md")).unwrap();
    assert!(
        md.contains("## Both accountings side by side")
            && md.contains("# Counted in evaluations")
            && md.contains("# Counted in sim-seconds")
            && md.contains("figures/budget-sim-seconds.png"),
        "{md}"
    );
    for f in [
        "budget",
        "budget-fitness",
        "budget-sim-seconds",
        "budget-fitness-sim-seconds",
    ] {
        assert!(is_png(&both.join(format!("figures/{f}.png"))), "{f}.png");
        assert!(is_svg(&both.join(format!("figures/{f}.svg"))), "{f}.svg");
    }
    // The evaluations figure of a study of both is the single study's but for its title.
    assert!(std::fs::read_to_string(both.join("figures/budget.svg"))
        .unwrap()
        .contains("in evaluations"));
}

#[test]
fn same_budget_study_on_one_and_two_threads() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    budget(&cfg, &a, &["--threads", "1"]);
    budget(&cfg, &b, &["--threads", "2"]);
    // The default candidates re-evaluate pairs in every cell of both accountings: the
    // pair selection is covered too.
    for cell in ["cells/budget-12", "cells/sim-seconds/budget-1200"] {
        let p = a.join(cell).join("posteval/pair-selection.csv");
        assert!(p.is_file(), "{}", p.display());
    }
    assert_same_tree(&a, &b, &["timing.csv"]);
    let c = d.path().join("c");
    ok(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "12,24,40",
        "--runs",
        "3",
        "--seed",
        "6",
        "--out",
        s(&c),
    ]);
    assert_ne!(
        std::fs::read(a.join("budget.csv")).unwrap(),
        std::fs::read(c.join("budget.csv")).unwrap()
    );
}

#[test]
fn killed_budget_study_resumes_to_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let (a, b) = (d.path().join("full"), d.path().join("resumed"));
    budget(&cfg, &a, &[]);
    // Kill (SIGKILL) the study once some generation of a later run is checkpointed.
    let mut child = atta()
        .args([
            "budget",
            "--config",
            s(&cfg),
            "--budgets",
            "12,24,40",
            "--runs",
            "3",
            "--seed",
            "5",
            "--out",
            s(&b),
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mark = b.join("evolution/generalist/run-2/checkpoint.json");
    for _ in 0..20_000 {
        if mark.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_micros(200));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(mark.exists(), "the study got that far");
    assert!(
        !b.join("summary.md").exists(),
        "the study was interrupted before its end"
    );
    let out = budget(&cfg, &b, &["--resume", "--threads", "2"]);
    assert!(out.contains("budget study of 3 budgets done"), "{out}");
    assert_same_tree(&a, &b, &["timing.csv"]);
    // Resuming a finished study redoes nothing: no timing log grows, the same bytes.
    let before = tree(&a, &[]);
    budget(&cfg, &a, &["--resume"]);
    assert_eq!(before, tree(&a, &[]));
}

#[test]
fn resume_takes_the_plan_and_configuration_from_the_folder_and_names_contradictions() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let out = d.path().join("b");
    budget(&cfg, &out, &["--threads", "2"]);
    let before = tree(&out, &["timing.csv"]);
    // No flag but the folder: everything comes from it (its runs, budgets, seed, config).
    ok(&["budget", "--out", s(&out), "--resume", "--threads", "1"]);
    assert_eq!(before, tree(&out, &["timing.csv"]));
    // Flags that agree are fine.
    budget(
        &cfg,
        &out,
        &["--resume", "--split", "0.5", "--unit", "both"],
    );
    // Flags that contradict: one error naming each, nothing written.
    let err = fails(&[
        "budget",
        "--out",
        s(&out),
        "--resume",
        "--runs",
        "4",
        "--split",
        "0.3",
        "--budgets",
        "12,24",
        "--unit",
        "sim-seconds",
        "--independent",
    ]);
    for part in [
        "budget.json",
        "--runs 4 but the folder has runs 3",
        "--split 0.3 but the folder has split 0.5",
        "--budgets 12,24 but the folder has budgets 12,24,40",
        "--unit sim-seconds but the folder has unit both",
        "--independent but the folder's cells share runs",
    ] {
        assert!(err.contains(part), "{part}: {err}");
    }
    let err = fails(&["budget", "--out", s(&out), "--resume", "--seed", "6"]);
    assert!(
        err.contains("--seed 6 but the folder has study.seed = 5"),
        "{err}"
    );
    let other = config_file(d.path(), "other.toml", &tiny_config(3, 20.0));
    let err = fails(&[
        "budget",
        "--out",
        s(&out),
        "--resume",
        "--config",
        s(&other),
    ]);
    assert!(
        err.contains("--config") && err.contains("posteval.time"),
        "{err}"
    );
    assert_eq!(before, tree(&out, &["timing.csv"]));
}

#[test]
fn changed_files_in_a_finished_budget_study_are_never_used_and_are_rebuilt_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let clean = d.path().join("clean");
    budget(&cfg, &clean, &[]);
    let out = d.path().join("b");
    budget(&cfg, &out, &[]);
    let resume = |out: &Path| {
        let o = atta()
            .args(["budget", "--out", s(out), "--resume"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        err
    };
    // A run's generations.csv edited (the snapshot fitness of budget 12 is its row 1): the
    // summary does not use it, the file is rebuilt.
    let g = out.join("evolution/dropper/run-2/generations.csv");
    let text = std::fs::read_to_string(&g).unwrap();
    let edited = text.replacen("\n0,", "\n0,6", 1);
    assert_ne!(edited, text);
    std::fs::write(&g, &edited).unwrap();
    let err = resume(&out);
    assert!(
        err.contains("rebuilt") && err.contains("run-2/generations.csv"),
        "{err}"
    );
    assert_same_tree(&out, &clean, &["timing.csv"]);
    // A cell's scores.csv edited, its selection.csv deleted, its seal deleted: computed
    // again, and said.
    let cell = out.join("cells/budget-24");
    let scores = cell.join("posteval/scores.csv");
    let text = std::fs::read_to_string(&scores).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut row: Vec<String> = lines[1].split(',').map(String::from).collect();
    row[2] = "7".into();
    let edited = text.replacen(lines[1], &row.join(","), 1);
    assert_ne!(edited, text);
    std::fs::write(&scores, edited).unwrap();
    let err = resume(&out);
    assert!(
        err.contains("budget 24") && err.contains("computing it again"),
        "{err}"
    );
    assert_same_tree(&out, &clean, &["timing.csv"]);
    for file in ["posteval/selection.csv", "posteval.json"] {
        std::fs::remove_file(cell.join(file)).unwrap();
        resume(&out);
        assert_same_tree(&out, &clean, &["timing.csv"]);
    }
    // A primary file damaged: refused, naming it.
    std::fs::remove_file(out.join("evolution/collector/run-1/best/gen-0001.genome")).unwrap();
    let err = fails(&["budget", "--out", s(&out), "--resume"]);
    assert!(
        err.contains("collector/run-1/best/gen-0001.genome") && err.contains("cannot be rebuilt"),
        "{err}"
    );
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn candidates_are_reevaluated_as_pairs_and_the_best_of_them_is_the_best_pair() {
    let d = tempfile::tempdir().unwrap();
    // 600 s post-evaluation trials: long enough for some teams to score (with 30 s every
    // tiny team scores 0 and every pick is a tie), and with seed 3 the re-evaluation
    // picks another pair than the first candidates.
    let cfg = config_file(d.path(), "long.toml", &tiny_config(3, 600.0));
    let small = |out: &Path, extra: &[&str]| {
        let mut a = vec![
            "budget",
            "--config",
            s(&cfg),
            "--budgets",
            "12,24,40",
            "--runs",
            "3",
            "--seed",
            "3",
            "--unit",
            "evaluations",
            "--out",
            s(out),
        ];
        a.extend_from_slice(extra);
        ok(&a)
    };
    let mut not_first = 0;
    let two = d.path().join("two");
    small(&two, &["--candidates", "2"]);
    let summary = json(&two.join("summary.json"));
    for (ci, b) in [12, 24, 40].iter().enumerate() {
        // 2 × 2 candidate pairs × 3 selection trials (posteval.trials), plus the header.
        let text = std::fs::read_to_string(
            two.join(format!("cells/budget-{b}/posteval/pair-selection.csv")),
        )
        .unwrap();
        let rows: Vec<Vec<&str>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        assert_eq!(rows.len(), 12, "{text}");
        // The pick is the candidate pair with the best selection mean (first on ties).
        let mut means: Vec<(String, f64)> = Vec::new();
        for r in &rows {
            let v: f64 = r[4].parse().unwrap();
            match means.iter_mut().find(|m| m.0 == r[0]) {
                Some(m) => m.1 += v / 3.0,
                None => means.push((r[0].to_string(), v / 3.0)),
            }
        }
        let best = means
            .iter()
            .fold(&means[0], |a, m| if m.1 > a.1 + 1e-12 { m } else { a });
        let picked: Vec<&str> = rows
            .iter()
            .filter(|r| r[5] == "true")
            .map(|r| r[0])
            .collect();
        assert_eq!(picked, vec![best.0.as_str(); 3]);
        not_first += usize::from(best.0 != rows[0][0]);
        let bp = &summary["answer"]["cells"][ci]["best_pair"];
        assert_eq!(bp["team"], best.0.as_str(), "{bp}");
        assert_eq!(bp["candidates"], serde_json::json!([2, 2]));
        assert!((bp["selection_mean"].as_f64().unwrap() - best.1).abs() < 1e-9);
        let ci95 = &bp["ci95_with_selection"];
        assert!(ci95["lo"].as_f64().unwrap() <= ci95["hi"].as_f64().unwrap());
        // The candidates are the top 2 runs by single-robot selection fitness.
        let sel =
            std::fs::read_to_string(two.join(format!("cells/budget-{b}/posteval/selection.csv")))
                .unwrap();
        let fitness = |role: &str| -> Vec<f64> {
            sel.lines()
                .filter(|l| l.starts_with(role))
                .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
                .collect()
        };
        let top2 = |f: Vec<f64>| {
            let mut i: Vec<usize> = (0..f.len()).collect();
            i.sort_by(|&a, &b| f[b].total_cmp(&f[a]).then(a.cmp(&b)));
            let mut t = vec![i[0] + 1, i[1] + 1];
            t.sort();
            t
        };
        let runs = |col: usize| {
            let mut v: Vec<usize> = rows.iter().map(|r| r[col].parse().unwrap()).collect();
            v.sort();
            v.dedup();
            v
        };
        assert_eq!(runs(1), top2(fitness("dropper")));
        assert_eq!(runs(2), top2(fitness("collector")));
    }
    // Not every pick is the first candidate pair (the single-robot pick): the test sees
    // the re-evaluation decide.
    assert!(not_first > 0, "every cell picked its first candidate pair");
    // summary.md says how the pair was picked and shows its selection mean.
    let md = std::fs::read_to_string(two.join("summary.md")).unwrap();
    let sel_mean = summary["answer"]["cells"][0]["best_pair"]["selection_mean"]
        .as_f64()
        .unwrap();
    assert!(
        md.contains("re-evaluated as 4 pairs on 3 selection trials each")
            && md.contains("| its mean | its selection mean | its rank | [95 % over selection, re-evaluation and trials] |")
            && md.contains(&format!(" | {sel_mean:.2} | ")),
        "{md}"
    );
    // budget.csv marks the re-evaluated pick as the best pair.
    let csv = std::fs::read_to_string(two.join("budget.csv")).unwrap();
    let bp0 = summary["answer"]["cells"][0]["best_pair"]["team"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        csv.lines().any(|l| l.starts_with("12,evaluations,team,")
            && l.contains(&format!(",{bp0},"))
            && l.contains(",true,")),
        "{csv}"
    );
    // One candidate: the single-robot pick, no re-evaluation.
    let one = d.path().join("one");
    small(&one, &["--candidates", "1"]);
    // The pick changes nothing else: the same runs, trials and tests of generalist
    // against in-order pairs, and the same break-even.
    let single = json(&one.join("summary.json"));
    for (ci, _) in [12, 24, 40].iter().enumerate() {
        let cell = |s: &serde_json::Value| s["answer"]["cells"][ci]["main"].clone();
        assert_eq!(cell(&summary), cell(&single));
    }
    assert_eq!(
        summary["answer"]["break_even"],
        single["answer"]["break_even"]
    );
    let picks = |s: &serde_json::Value| -> Vec<serde_json::Value> {
        (0..3)
            .map(|ci| s["answer"]["cells"][ci]["best_pair"]["team"].clone())
            .collect()
    };
    assert_ne!(picks(&summary), picks(&single));
    for f in ["scores.csv", "selection.csv"] {
        let p = format!("cells/budget-24/posteval/{f}");
        assert_eq!(
            std::fs::read(two.join(&p)).unwrap(),
            std::fs::read(one.join(&p)).unwrap(),
            "{f}"
        );
    }
    assert!(!one
        .join("cells/budget-12/posteval/pair-selection.csv")
        .exists());
    assert!(
        json(&one.join("summary.json"))["answer"]["cells"][0]["best_pair"]
            .get("candidates")
            .is_none()
    );
    assert!(!std::fs::read_to_string(one.join("budget.json"))
        .unwrap()
        .contains("candidates"));
    // Resuming keeps the folder's candidates; bad values name the flag.
    let err = fails(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "12,24,40",
        "--unit",
        "evaluations",
        "--runs",
        "3",
        "--seed",
        "3",
        "--out",
        s(&two),
        "--resume",
        "--candidates",
        "3",
    ]);
    assert!(
        err.contains("--candidates 3 but the folder has candidates 2"),
        "{err}"
    );
    let fresh = d.path().join("zero");
    let err = fails(&[
        "budget",
        "--config",
        s(&cfg),
        "--candidates",
        "0",
        "--out",
        s(&fresh),
    ]);
    assert!(err.contains("--candidates"), "{err}");
    assert!(!fresh.exists());
}

#[test]
fn seeds_and_splits_make_a_grid_of_complete_studies_with_their_spread() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let grid = d.path().join("grid");
    let args = |out: &Path, extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = [
            "budget",
            "--config",
            s(&cfg),
            "--budgets",
            "12,24",
            "--runs",
            "3",
            "--unit",
            "evaluations",
            "--candidates",
            "2",
            "--out",
            s(out),
        ]
        .iter()
        .map(|v| v.to_string())
        .collect();
        a.extend(extra.iter().map(|v| v.to_string()));
        a
    };
    let run = |a: Vec<String>| ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let stdout = run(args(&grid, &["--seeds", "5,6", "--split", "0.25,0.5"]));
    assert!(stdout.contains("Spread across seeds"), "{stdout}");
    assert!(stdout.contains("budget grid of 4 studies done"), "{stdout}");
    // Each sub-study is the study of its seed and split made on its own.
    let single = d.path().join("single");
    run(args(&single, &["--seed", "6", "--split", "0.25"]));
    assert_same_tree(&grid.join("split-0.25/seed-6"), &single, &["timing.csv"]);
    let summary = json(&grid.join("summary.json"));
    let studies = summary["studies"].as_array().unwrap();
    assert_eq!(studies.len(), 4);
    let folders: Vec<&str> = studies
        .iter()
        .map(|s| s["folder"].as_str().unwrap())
        .collect();
    assert_eq!(
        folders,
        [
            "split-0.25/seed-5",
            "split-0.25/seed-6",
            "split-0.5/seed-5",
            "split-0.5/seed-6"
        ]
    );
    // Per sub-study its own answer: the verdicts and break-even of its summary.json.
    let own = json(&single.join("summary.json"));
    assert_eq!(
        studies[1]["accountings"][0]["break_even"],
        own["answer"]["break_even"]
    );
    assert_eq!(
        studies[1]["accountings"][0]["verdicts"][1],
        own["answer"]["cells"][1]["main"]["verdict"]
    );
    // The spread: per split and reference budget, min ≤ max of the seeds' cost ratios.
    let spread = summary["spread"].as_array().unwrap();
    assert_eq!(spread.len(), 2 * 2, "2 splits × 2 reference budgets");
    for sp in spread {
        assert_eq!(sp["of"], 2);
        if let (Some(lo), Some(hi)) = (sp["cost_ratio_min"].as_f64(), sp["cost_ratio_max"].as_f64())
        {
            assert!(lo <= hi);
        }
        let n: usize = sp["verdicts"][0]
            .as_str()
            .unwrap()
            .split(", ")
            .map(|v| v.rsplit(' ').next().unwrap().parse::<usize>().unwrap())
            .sum();
        assert_eq!(n, 2, "{sp}");
    }
    assert!(std::fs::read_to_string(grid.join("summary.md"))
        .unwrap()
        .contains("| 0.5 | 6 |"));
    // Resuming the finished grid (its seeds and splits from grid.json) changes nothing.
    let before = tree(&grid, &["timing.csv"]);
    run(args(&grid, &["--resume"]));
    assert_eq!(before, tree(&grid, &["timing.csv"]));
    let err = fails(
        &args(&grid, &["--resume", "--seeds", "5,7"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(
        err.contains("seeds [5, 6]") && err.contains("[5, 7]"),
        "{err}"
    );
    // Bad grids name the flag and the value, and create nothing.
    for (flag, extra) in [
        ("--split", vec!["--split", "0.3,1.2"]),
        ("seed 1 is given twice", vec!["--seeds", "1,2,1"]),
        (
            "--split: share 0.3 is given twice",
            vec!["--split", "0.3,0.3"],
        ),
        ("--seed", vec!["--seeds", "1,2", "--seed", "3"]),
    ] {
        let fresh = d.path().join("bad");
        let err = fails(
            &args(&fresh, &extra)
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
        );
        assert!(err.contains(flag), "{flag}: {err}");
        assert!(!fresh.exists(), "{flag}");
    }
}

/// FNV-1a of every file of a study folder but its figures, `timing.csv` and
/// `provenance.jsonl`: each file's relative path, a NUL, its bytes, a NUL, in path order.
fn results_hash(dir: &Path) -> u64 {
    let mut h = evo::seed::FNV1A_START;
    for (path, bytes) in tree(dir, &["timing.csv"]) {
        if path.starts_with("figures") {
            continue;
        }
        h = evo::seed::fnv1a_extend(h, path.to_string_lossy().bytes());
        h = evo::seed::fnv1a_extend(h, [0]);
        h = evo::seed::fnv1a_extend(h, bytes);
        h = evo::seed::fnv1a_extend(h, [0]);
    }
    h
}

#[test]
fn one_candidate_is_the_single_robot_pick_with_the_files_of_before_candidates() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let one = d.path().join("one");
    budget(&cfg, &one, &["--candidates", "1"]);
    // No re-evaluation anywhere, and nothing in the plan or the answer says candidates.
    assert!(tree(&one, &[])
        .keys()
        .all(|k| !k.ends_with("pair-selection.csv") && !k.ends_with("grid.json")));
    assert!(!std::fs::read_to_string(one.join("budget.json"))
        .unwrap()
        .contains("candidates"));
    let summary = std::fs::read_to_string(one.join("summary.json")).unwrap();
    assert!(
        !summary.contains("\"candidates\"") && !summary.contains("selection_mean"),
        "{summary}"
    );
    // The best pair of every cell of both accountings is the best single-robot dropper
    // with the best single-robot collector (selection.csv's `best` column, computed apart).
    let csv = std::fs::read_to_string(one.join("budget.csv")).unwrap();
    for (unit, cells) in [
        ("evaluations", "cells"),
        ("sim-seconds", "cells/sim-seconds"),
    ] {
        let budgets: &[u64] = if unit == "evaluations" {
            &[12, 24, 40]
        } else {
            &[360, 720, 1200]
        };
        for b in budgets {
            let sel = std::fs::read_to_string(
                one.join(format!("{cells}/budget-{b}/posteval/selection.csv")),
            )
            .unwrap();
            let best = |role: &str| -> usize {
                let (mut run, mut top) = (0, f64::NEG_INFINITY);
                for l in sel.lines().filter(|l| l.starts_with(role)) {
                    let f: Vec<&str> = l.split(',').collect();
                    let v: f64 = f[2].parse().unwrap();
                    if v > top {
                        (run, top) = (f[1].parse().unwrap(), v);
                    }
                }
                run
            };
            let want = format!("D{}+C{}", best("dropper"), best("collector"));
            let marked: Vec<&str> = csv
                .lines()
                .map(|l| l.split(',').collect::<Vec<_>>())
                .filter(|r| {
                    r[0] == b.to_string() && r[1] == unit && r[2] == "team" && r[8] == "true"
                })
                .map(|r| r[4])
                .collect();
            assert_eq!(marked, vec![want.as_str()], "{unit} {b}");
        }
    }
    // Frozen: the files (all but the figures and the timing log) of this study as the
    // build before candidates existed wrote them with the same command without
    // --candidates (re-bless only on purpose: a change here changes every
    // single-robot-pick study).
    assert_eq!(results_hash(&one), FROZEN_SINGLE_ROBOT_PICK);
}

/// [`results_hash`] of `atta budget --config tiny.toml --budgets 12,24,40 --runs 3 --seed 5`
/// (both accountings) made by the build before candidates existed.
const FROZEN_SINGLE_ROBOT_PICK: u64 = 17140652228101372687;

/// `atta budget` of a grid (`--seeds`/`--split` in `extra`) on the tiny configuration:
/// budgets 12 and 24 evaluations, 3 runs.
fn grid_args(cfg: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "budget",
        "--config",
        s(cfg),
        "--budgets",
        "12,24",
        "--runs",
        "3",
        "--unit",
        "evaluations",
        "--out",
        s(out),
    ]
    .iter()
    .map(|v| v.to_string())
    .collect();
    a.extend(extra.iter().map(|v| v.to_string()));
    a
}

fn strs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

#[test]
fn a_seeds_grid_stopped_at_file_operations_resumes_to_the_grid_made_at_once() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let clean = d.path().join("clean");
    let stdout = ok(&strs(&grid_args(
        &cfg,
        &clean,
        &["--seeds", "5,6", "--candidates", "2"],
    )));
    assert!(stdout.contains("Spread across seeds"), "{stdout}");
    assert!(stdout.contains("budget grid of 2 studies done"), "{stdout}");
    // One folder per seed, no split folders; each sub-study has its seed and its own
    // pair selection.
    let mut top: Vec<String> = std::fs::read_dir(&clean)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "provenance.jsonl")
        .collect();
    top.sort();
    assert_eq!(
        top,
        [
            "grid.json",
            "seed-5",
            "seed-6",
            "summary.json",
            "summary.md"
        ]
    );
    for seed in [5, 6] {
        let sub = clean.join(format!("seed-{seed}"));
        let toml = std::fs::read_to_string(sub.join("config.toml")).unwrap();
        assert!(toml.contains(&format!("seed = {seed}")), "{toml}");
        assert!(sub
            .join("cells/budget-24/posteval/pair-selection.csv")
            .is_file());
        assert!(sub.join("summary.md").is_file());
    }
    assert_ne!(
        std::fs::read(clean.join("seed-5/budget.csv")).unwrap(),
        std::fs::read(clean.join("seed-6/budget.csv")).unwrap()
    );
    let summary = json(&clean.join("summary.json"));
    let seeds: Vec<u64> = summary["studies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["master_seed"].as_u64().unwrap())
        .collect();
    assert_eq!(seeds, [5, 6]);
    assert_eq!(summary["grid"]["splits"], serde_json::json!([0.5]));
    let spread = summary["spread"].as_array().unwrap();
    assert_eq!(spread.len(), 2, "one split × 2 reference budgets");
    assert!(spread.iter().all(|sp| sp["of"] == 2 && sp["split"] == 0.5));
    // The same grid stopped (like kill -9) before every 150th file operation of each
    // process and resumed until it finishes: the same files.
    let out = d.path().join("stopped");
    let (mut stops, mut mid_grid) = (0, false);
    loop {
        let mut a = grid_args(
            &cfg,
            &out,
            &["--seeds", "5,6", "--candidates", "2", "--threads", "1"],
        );
        if out.exists() {
            a.push("--resume".into());
        }
        let o = atta()
            .args(&a)
            .env("ATTA_FAILPOINT", "150")
            .env("ATTA_NO_FSYNC", "1")
            .output()
            .unwrap();
        if o.status.success() {
            break;
        }
        assert_eq!(
            o.status.code(),
            Some(86),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        stops += 1;
        assert!(stops < 400, "the grid makes no progress");
        mid_grid |= out.join("seed-5/summary.md").is_file() && !out.join("summary.md").exists();
    }
    assert!(stops > 2 && mid_grid, "{stops} stops, mid-grid {mid_grid}");
    assert_same_tree(&clean, &out, &["timing.csv"]);
    // Resuming the finished grid with its seeds from grid.json changes nothing; another
    // --seeds is refused, naming both.
    let before = tree(&clean, &["timing.csv"]);
    ok(&["budget", "--out", s(&clean), "--resume"]);
    assert_eq!(before, tree(&clean, &["timing.csv"]));
    let err = fails(&strs(&grid_args(
        &cfg,
        &clean,
        &["--resume", "--seeds", "5,7"],
    )));
    assert!(
        err.contains("grid.json") && err.contains("seeds [5, 6]") && err.contains("[5, 7]"),
        "{err}"
    );
    assert_eq!(before, tree(&clean, &["timing.csv"]));
}

#[test]
fn a_split_grid_makes_a_study_per_share_and_refuses_what_a_grid_cannot_do() {
    let d = tempfile::tempdir().unwrap();
    let cfg = tiny(d.path());
    let out = d.path().join("split");
    let stdout = ok(&strs(&grid_args(
        &cfg,
        &out,
        &["--split", "0.3,0.7", "--seed", "5", "--candidates", "2"],
    )));
    assert!(stdout.contains("Spread across splits"), "{stdout}");
    for (f, dropper_gens) in [("0.3", 1), ("0.7", 2)] {
        let sub = out.join(format!("split-{f}"));
        let plan = json(&sub.join("budget.json"));
        assert_eq!(plan["plan"]["split"].as_f64().unwrap().to_string(), f);
        assert_eq!(plan["plan"]["candidates"], 2);
        // 24 evaluations: the dropper gets 0.3 · 24 = 7 (1 generation of 6) or 0.7 · 24 =
        // 16 (2 generations).
        let g =
            std::fs::read_to_string(sub.join("evolution/dropper/run-1/generations.csv")).unwrap();
        assert_eq!(g.lines().count(), 1 + dropper_gens, "{f}: {g}");
        assert!(!sub.join("seed-5").exists());
    }
    let summary = json(&out.join("summary.json"));
    let folders: Vec<&str> = summary["studies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["folder"].as_str().unwrap())
        .collect();
    assert_eq!(folders, ["split-0.3", "split-0.7"]);
    // One seed: the spread is across the splits (both of them).
    let spread = summary["spread"].as_array().unwrap();
    assert_eq!(spread.len(), 2);
    assert!(spread
        .iter()
        .all(|sp| sp["of"] == 2 && sp["split"].is_null()));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("| 0.3 | 5 |") && md.contains("| 0.7 | 5 |"),
        "{md}"
    );
    // Resuming with another --split is refused naming both; the folder stays as it was.
    let before = tree(&out, &[]);
    let err = fails(&strs(&grid_args(
        &cfg,
        &out,
        &["--resume", "--split", "0.3,0.5"],
    )));
    assert!(
        err.contains("splits [0.3, 0.7]") && err.contains("[0.3, 0.5]"),
        "{err}"
    );
    // A grid runs in one process: MPI (said also in a build without it), job-array cells
    // and the merge are refused.
    for extra in [vec!["--mpi"], vec!["--cells", "1-2"], vec!["--array-task"]] {
        let fresh = d.path().join("refused");
        let mut e = vec!["--seeds", "1,2"];
        e.extend(extra.iter().copied());
        let err = fails(&strs(&grid_args(&cfg, &fresh, &e)));
        assert!(
            err.contains("--seeds/--split with several values") && err.contains(extra[0]),
            "{extra:?}: {err}"
        );
        assert!(!fresh.exists(), "{extra:?}");
    }
    let err = fails(&["budget", "--out", s(&out), "--merge"]);
    assert!(err.contains("--merge"), "{err}");
    assert_eq!(before, tree(&out, &[]));
    // A bad plan of a sub-study is refused before the grid folder is made.
    let fresh = d.path().join("bad");
    let err = fails(&strs(&grid_args(
        &cfg,
        &fresh,
        &["--seeds", "1,2", "--candidates", "0"],
    )));
    assert!(err.contains("--candidates must be at least 1"), "{err}");
    assert!(!fresh.exists());
}
