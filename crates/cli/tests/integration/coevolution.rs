//! Cooperative coevolution from the command line: a `reproduce` study with
//! `coevolution.enabled` (its folders, printed comparisons and figures), the coevolved
//! pairs replayed with the post-evaluation's scores, and the refusals naming the key. The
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
    assert!(err.contains("no coevolution run 3 (it has 2"), "{err}");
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
}

#[test]
fn coevolution_is_refused_where_it_cannot_work_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let cfg = coevolution_config(d.path());
    let out = d.path().join("budget");
    let err = fails(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "12",
        "--out",
        s(&out),
    ]);
    assert!(err.contains("coevolution.enabled"), "{err}");
    assert!(
        !out.exists(),
        "a refused budget study wrote {}",
        out.display()
    );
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
