//! Cooperative coevolution from the command line: a `reproduce` study with
//! `coevolution.enabled` (its folders, printed comparisons and figures), the coevolved
//! pairs replayed with the post-evaluation's scores, `atta team-size` and `atta budget`
//! with coevolved pairs, and the refusals naming the key. The
//! pairing scheme itself is tested in `experiment/tests/coevolution.rs`, kill and resume in
//! `killpoints`, MPI in `mpi`, sweeps in `sweep`.

use crate::common::*;
use std::path::Path;

fn coevolution_config(dir: &Path) -> std::path::PathBuf {
    let text = format!(
        "{}\n[coevolution]\nenabled = true\neval_time = 30.0\n",
        tiny_config(2, 40.0)
    );
    config_file(dir, "coevolution.toml", &text)
}

#[test]
fn a_coevolution_study_reports_the_coevolved_pairs_and_replays_them_with_their_scores() {
    let d = tempfile::tempdir().unwrap();
    let cfg = coevolution_config(d.path());
    let st = d.path().join("study");
    let stdout = ok(&[
        "reproduce",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--out",
        s(&st),
    ]);
    assert!(stdout.contains("study of 10 runs done"), "{stdout}");
    assert!(
        stdout.contains("generalist pairs vs coevolved dropper-collector pairs: 2 vs 2 teams"),
        "{stdout}"
    );
    assert!(stdout.contains("\nP2 "), "{stdout}");
    for role in ["dropper", "collector"] {
        let run = st.join(format!("evolution/coevolved-{role}/run-2"));
        let header = std::fs::read_to_string(run.join("best/gen-0001.genome")).unwrap();
        assert!(
            header.contains(&format!("coevolved-{role} run 2, seed 1,")),
            "{header}"
        );
    }
    let md = std::fs::read_to_string(st.join("summary.md")).unwrap();
    assert!(md.contains("| coevolved dropper |"), "{md}");
    // Every trial of the coevolved pairs replays to the score post-evaluation recorded.
    let scores = std::fs::read_to_string(st.join("posteval/scores.csv")).unwrap();
    let rows: Vec<&str> = scores.lines().filter(|l| l.starts_with('P')).collect();
    assert_eq!(rows.len(), 2 * 3, "{scores}");
    for line in rows {
        let f: Vec<&str> = line.split(',').collect();
        let page = d.path().join("pair.html");
        let out = ok(&[
            "replay",
            "--study",
            s(&st),
            "--team",
            f[0],
            "--trial",
            f[1],
            "--out",
            s(&page),
            "--force",
        ]);
        assert_eq!(
            printed_score(&out),
            f[2].parse::<f64>().unwrap(),
            "{line}: {out}"
        );
    }
    // `atta team` scores the pair as post-evaluation did (same trials, same scores).
    let out = ok(&["team", "--study", s(&st), "--team", "P1"]);
    let p1: Vec<&str> = scores
        .lines()
        .filter(|l| l.starts_with("P1,"))
        .map(|l| l.split(',').nth(2).unwrap())
        .collect();
    assert!(
        out.contains(&format!("scores: {}", p1.join(" "))),
        "{out}\n{p1:?}"
    );
    // A pair the study does not have is named.
    let err = fails(&[
        "replay",
        "--study",
        s(&st),
        "--team",
        "P3",
        "--trial",
        "0",
        "--out",
        s(&d.path().join("x.html")),
    ]);
    assert!(
        err.contains("no coevolution run 3 (it has runs 1 to 2"),
        "{err}"
    );
    // The transfer to the dynamic level keeps the pairs as a group of their own.
    let tr = d.path().join("transfer");
    ok(&[
        "transfer",
        "--study",
        s(&st),
        "--trials",
        "1",
        "--out",
        s(&tr),
    ]);
    let csv = std::fs::read_to_string(tr.join("transfer.csv")).unwrap();
    let pairs = csv
        .lines()
        .filter(|l| l.contains(",coevolved dropper-collector teams,"));
    assert_eq!(pairs.count(), 2, "{csv}");

    // `atta team-size` scores the coevolved teams PkxN beside the other two kinds: at N = 2
    // they are the study's pairs (its trials), at N = 4 what `atta team --team P1x4` scores.
    let ts = d.path().join("team-size");
    let printed = ok(&[
        "team-size",
        "--study",
        s(&st),
        "--sizes",
        "2,4",
        "--arena",
        "fixed",
        "--out",
        s(&ts),
    ]);
    assert!(
        printed.contains("coevolved, fixed arena, N = 4: P team"),
        "{printed}"
    );
    let table = std::fs::read_to_string(ts.join("team_size.csv")).unwrap();
    let coevolved: Vec<&str> = table
        .lines()
        .filter(|l| l.contains(",coevolved,"))
        .collect();
    assert_eq!(coevolved.len(), 4, "{table}");
    assert!(
        coevolved[0].starts_with("fixed,2,coevolved,1,P1,7,3,"),
        "{table}"
    );
    assert!(
        coevolved[3].starts_with("fixed,4,coevolved,2,P2x4,7,3,"),
        "{table}"
    );
    let cell = std::fs::read_to_string(ts.join("cells/fixed-n2-run1.csv")).unwrap();
    let of = |text: &str, team: &str| -> Vec<String> {
        text.lines()
            .filter(|l| l.starts_with(&format!("{team},")))
            .map(String::from)
            .collect()
    };
    assert_eq!(of(&cell, "P1"), of(&scores, "P1"), "{cell}");
    let file = d.path().join("p1x4.csv");
    ok(&[
        "team",
        "--study",
        s(&st),
        "--team",
        "P1x4",
        "--out",
        s(&file),
    ]);
    let cell = std::fs::read_to_string(ts.join("cells/fixed-n4-run1.csv")).unwrap();
    let theirs = std::fs::read_to_string(&file).unwrap();
    assert_eq!(of(&cell, "P1x4"), of(&theirs, "P1x4"));
    assert_eq!(of(&theirs, "P1x4").len(), 3, "{theirs}");
    let md = std::fs::read_to_string(ts.join("team_size.md")).unwrap();
    assert!(
        md.contains("## Coevolved teams") && md.contains("| P slope (mean) |"),
        "{md}"
    );
    let svg = std::fs::read_to_string(ts.join("team_size.svg")).unwrap();
    assert!(svg.contains("P, fixed arena"));
}

#[test]
fn coevolution_with_other_team_sizes_is_refused_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let bad = config_file(
        d.path(),
        "bad.toml",
        "[coevolution]\nenabled = true\n\n[posteval]\nteam_size = 4\n",
    );
    let err = fails(&[
        "reproduce",
        "--config",
        s(&bad),
        "--out",
        s(&d.path().join("x")),
    ]);
    assert!(
        err.contains("posteval.team_size") && err.contains("coevolution"),
        "{err}"
    );
    assert!(!d.path().join("x").exists());
}

/// `atta budget` on `cfg` with budgets 12 and 24, 2 runs, 1 candidate, into `out`, then
/// `extra` (the coevolution budget study of this file and of `mpi`).
pub fn coevolution_budget(cfg: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "budget",
        "--config",
        s(cfg),
        "--budgets",
        "12,24",
        "--runs",
        "2",
        "--candidates",
        "1",
        "--out",
        s(out),
    ]
    .iter()
    .map(|a| a.to_string())
    .collect();
    v.extend(extra.iter().map(|e| e.to_string()));
    v
}

fn run_ok(args: &[String]) -> String {
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

#[test]
fn a_budget_study_gives_coevolution_runs_the_whole_budget_and_tests_their_pairs() {
    let d = tempfile::tempdir().unwrap();
    let cfg = coevolution_config(d.path());
    let out = d.path().join("budget");
    // Population 6: a coevolution generation is 2 x 6 member evaluations, so budgets 12
    // and 24 evaluations buy 1 and 2 generations (the generalist 2 and 4).
    let printed = run_ok(&coevolution_budget(&cfg, &out, &["--threads", "1"]));
    assert!(printed.contains("  coevolved "), "{printed}");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("budget.json")).unwrap()).unwrap();
    let gens = |cells: &serde_json::Value, i: usize| cells[i]["coevolution"]["generations"].clone();
    assert_eq!(
        (gens(&plan["cells"], 0), gens(&plan["cells"], 1)),
        (1.into(), 2.into())
    );
    // In sim-seconds (the same budgets x 30 s) a member evaluation is two robots for 30 s.
    assert_eq!(plan["sim_seconds_cells"][1]["coevolution"]["used"], 720.0);
    for role in ["dropper", "collector"] {
        let run = out.join(format!("evolution/coevolved-{role}/run-2"));
        let rows = std::fs::read_to_string(run.join("generations.csv")).unwrap();
        assert_eq!(rows.lines().count(), 1 + 2, "{rows}");
    }
    // A cell's coevolved pairs are the snapshots at its generations: exactly the pairs of a
    // `reproduce` study of that many generations (whose later generations do not exist).
    let once = d.path().join("once");
    ok(&[
        "reproduce",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--generations",
        "1",
        "--out",
        s(&once),
    ]);
    let pairs = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with('P'))
            .map(String::from)
            .collect()
    };
    let cell = pairs(&out.join("cells/budget-12/posteval/scores.csv"));
    assert_eq!(cell.len(), 2 * 3);
    assert_eq!(cell, pairs(&once.join("posteval/scores.csv")));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("## Generalist pairs vs coevolved pairs per budget")
            && md.contains("| 24 | coevolution (both populations) | 24 | 2 | 24 | 24 |")
            && md.contains("| 12 | coevolved dropper | 1 |"),
        "{md}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let test = &summary["answer"]["cells"][1]["coevolved"];
    assert_eq!(test["coevolved"]["n"], 2, "{test}");
    assert!(summary["answer"]["coevolved"]["break_even"].is_array());
    assert!(summary["sim_seconds"]["answer"]["coevolved"].is_object());
    let csv = std::fs::read_to_string(out.join("budget.csv")).unwrap();
    assert!(
        csv.contains("\n24,evaluations,evolution,coevolved-collector,,2,2,12,,,")
            && csv.contains("\n12,evaluations,team,coevolved,P2,2,,,false,3,"),
        "{csv}"
    );
    let svg = std::fs::read_to_string(out.join("figures/budget.svg")).unwrap();
    assert!(svg.contains("coevolved dropper-collector pairs"));
    // The same study again from its folder: nothing to do, the same files.
    ok(&["budget", "--out", s(&out), "--resume"]);
    assert_eq!(md, std::fs::read_to_string(out.join("summary.md")).unwrap());
    // On two threads: the same bytes.
    let two = d.path().join("two");
    run_ok(&coevolution_budget(&cfg, &two, &["--threads", "2"]));
    assert_same_tree(&out, &two, &["timing.csv"]);
    // As a job array: a coevolution run's two populations are one array cell, and the
    // merge gives the one-process study.
    let array = d.path().join("array");
    let cells = |extra: &[&str]| {
        let mut v = coevolution_budget(&cfg, &array, &["--threads", "1"]);
        v.extend(extra.iter().map(|e| e.to_string()));
        v
    };
    let run = |v: Vec<String>| run_ok(&v);
    let err = fails(
        &cells(&["--cells", "9"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(
        err.contains("the budget study has 8 array cells, one per evolutionary run: 1-2 generalist, 3-4 dropper, 5-6 collector, 7-8 coevolution"),
        "{err}"
    );
    run(cells(&["--cells", "1-6"]));
    run(cells(&["--cells", "7"]));
    run(cells(&["--cells", "8"]));
    run(cells(&["--merge"]));
    assert_same_tree(&out, &array, &["timing.csv"]);
}
