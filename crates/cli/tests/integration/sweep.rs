//! `atta sweep` end to end: `--set` validation, every output of a tiny sweep, cells equal
//! to `atta reproduce` studies, determinism across thread counts, kill and resume.

use crate::common::*;
use std::path::Path;

fn sweep(cfg: &Path, out: &Path, extra: &[&str]) -> String {
    ok(&sweep_args(cfg, out, extra))
}

/// Runs a sweep that must fail on its flags: one error line, nothing written.
fn bad_sweep(set: &[&str]) -> String {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let mut args = vec!["sweep", "--out", s(&out)];
    for f in set {
        args.extend(["--set", f]);
    }
    let err = fails(&args);
    assert!(!out.exists(), "nothing may be written on bad input");
    assert_eq!(err.trim_end().lines().count(), 1, "one error line: {err}");
    err
}

#[test]
fn bad_set_flags_are_refused_with_the_configuration_files_messages() {
    let err = bad_sweep(&["robot.grasp_rech=0.01,0.02"]);
    assert!(
        err.contains("--set robot.grasp_rech=0.01,0.02: unknown key `robot.grasp_rech`, did you mean `robot.grasp_reach`?"),
        "{err}"
    );
    let err = bad_sweep(&["robot.grasp_reach=0.01,abc"]);
    assert!(
        err.contains("--set robot.grasp_reach=\"abc\": invalid type: string \"abc\", expected f64"),
        "{err}"
    );
    let err = bad_sweep(&["evolution.population=10", "world.slide_accel=0.2,-1"]);
    assert!(
        err.contains("--set evolution.population=10 world.slide_accel=-1: world.slide_accel:"),
        "{err}"
    );
    let err = bad_sweep(&["robot.v_max=0.2", "robot.v_max=0.3"]);
    assert!(err.contains("--set robot.v_max is given twice"), "{err}");
    let err = bad_sweep(&["robot.v_max=0.2,0.2"]);
    assert!(err.contains("value 0.2 is given twice"), "{err}");
    let err = bad_sweep(&["robot.v_max"]);
    assert!(err.contains("expected KEY=V1,V2"), "{err}");
    // No --set at all is a usage error.
    let o = run(&["sweep"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--set"));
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
fn tiny_sweep_writes_every_output_and_each_cell_is_a_reproduce_study() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let out = d.path().join("sweep");
    let stdout = sweep(&cfg, &out, &["--threads", "2"]);
    assert!(
        stdout.contains("sweep of 2 cells done") && stdout.contains("verdict"),
        "{stdout}"
    );
    let cells = ["01-grasp_reach=0.02", "02-grasp_reach=0.05"];
    for c in cells {
        let cdir = out.join("cells").join(c);
        for f in [
            "config.toml",
            "study.json",
            "summary.md",
            "summary.json",
            "posteval/scores.csv",
            "posteval/selection.csv",
        ] {
            assert!(cdir.join(f).is_file(), "{c}/{f}");
        }
        for f in ["fitness", "posteval"] {
            assert!(
                is_png(&cdir.join(format!("figures/{f}.png"))),
                "{c} {f}.png"
            );
            assert!(
                is_svg(&cdir.join(format!("figures/{f}.svg"))),
                "{c} {f}.svg"
            );
        }
    }
    // The cell's configuration carries its value, and nothing else changed.
    let c2 = std::fs::read_to_string(out.join("cells").join(cells[1]).join("config.toml")).unwrap();
    let base = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert_eq!(
        c2.replace("grasp_reach = 0.05", "grasp_reach = 0.02"),
        base,
        "cell 2 differs from the base by more than its override"
    );
    // sweep.csv: header and one row per cell, every number parses.
    let mut r = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let header = r.headers().unwrap().clone();
    assert_eq!(&header[2], "robot.grasp_reach");
    let rows: Vec<csv::StringRecord> = r.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(&row[0], (i + 1).to_string());
        assert_eq!(&row[1], cells[i]);
        for name in [
            "final_best_generalist_mean",
            "generalist_pairs_mean",
            "dropper_collector_pairs_mean",
            "ci95_low",
            "ci95_high",
            "p_value",
            "p_holm",
            "a12",
        ] {
            let v: f64 = row[col(name)]
                .parse()
                .unwrap_or_else(|_| panic!("{name}: {row:?}"));
            assert!(v.is_finite(), "{name}");
        }
        let (p, holm): (f64, f64) = (
            row[col("p_value")].parse().unwrap(),
            row[col("p_holm")].parse().unwrap(),
        );
        assert!(holm >= p && holm <= 1.0, "Holm p {holm} < p {p}");
        // 2 vs 2 runs: the test cannot reach significance, and the verdict says so.
        assert_eq!(&row[col("verdict")], "too few runs to tell");
    }
    // The cell's generalist-pair mean is the mean of its G teams' trial means.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let cells_json = summary["cells"].as_array().unwrap();
    assert_eq!(cells_json.len(), 2);
    let cell1: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("cells").join(cells[0]).join("summary.json")).unwrap(),
    )
    .unwrap();
    let g_means: Vec<f64> = cell1["teams"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["kind"] == "generalist")
        .map(|t| t["mean"].as_f64().unwrap())
        .collect();
    assert_eq!(g_means.len(), 2);
    let want = (g_means[0] + g_means[1]) / 2.0;
    let got: f64 = rows[0][col("generalist_pairs_mean")].parse().unwrap();
    assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    assert_eq!(
        cells_json[0]["generalist_pairs"].as_array().unwrap().len(),
        2
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("robot.grasp_reach") && md.contains("Holm"),
        "{md}"
    );
    assert!(is_png(&out.join("figures/sweep.png")));
    assert!(is_svg(&out.join("figures/sweep.svg")));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["cells"][1]["folder"], cells[1]);
    // Cell 1 (the default grasp reach) is exactly the study `atta reproduce` makes, plus
    // the seal of its post-evaluation.
    let study = d.path().join("study");
    reproduce_tiny(&cfg, &study, "11", &[]);
    let cell = out.join("cells").join(cells[0]);
    assert_same_tree(&study, &cell, &["timing.csv", "posteval.json"]);
    assert!(cell.join("posteval.json").is_file() && !study.join("posteval.json").exists());
    // An existing sweep folder is refused without --resume.
    let err = fails(&sweep_args(&cfg, &out, &[]));
    assert!(err.contains("--resume"), "{err}");
    // No temporary files are left behind.
    assert!(tree(&out, &[])
        .keys()
        .all(|k| !k.to_string_lossy().contains(".tmp")));
}

#[test]
fn sweep_is_identical_on_one_and_two_threads_and_after_kill_and_resume() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let (a, b, c) = (d.path().join("a"), d.path().join("b"), d.path().join("c"));
    sweep(&cfg, &a, &["--threads", "1"]);
    sweep(&cfg, &b, &["--threads", "2"]);
    assert_same_tree(&a, &b, &["timing.csv"]);
    // Interrupt (SIGKILL) once the second cell's first generalist generation is
    // checkpointed, in the middle of the sweep.
    let mut child = atta()
        .args(sweep_args(&cfg, &c, &["--threads", "1"]))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mid = c.join("cells/02-grasp_reach=0.05/evolution/generalist/run-1/checkpoint.json");
    for _ in 0..60_000 {
        if mid.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(mid.exists(), "the sweep did not reach its second cell");
    assert!(
        !c.join("sweep.csv").exists(),
        "the sweep finished before it was killed"
    );
    let out = sweep(&cfg, &c, &["--resume", "--threads", "2"]);
    assert!(out.contains("sweep of 2 cells done"), "{out}");
    assert_same_tree(&a, &c, &["timing.csv"]);
    // Resuming with another grid is refused.
    let err = fails(&[
        "sweep",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--seed",
        "11",
        "--set",
        "robot.grasp_reach=0.02,0.06",
        "--out",
        s(&c),
        "--resume",
    ]);
    assert!(err.contains("differs"), "{err}");
    // A run's generations.csv edited in a finished cell: never used, rebuilt on resume,
    // and said (naming the cell).
    let g = c.join("cells/01-grasp_reach=0.02/evolution/generalist/run-2/generations.csv");
    let text = std::fs::read_to_string(&g).unwrap();
    let edited = text.replacen("\n2,", "\n2,5", 1);
    assert_ne!(edited, text);
    std::fs::write(&g, edited).unwrap();
    let o = atta()
        .args(sweep_args(&cfg, &c, &["--resume", "--threads", "2"]))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("cell 1/2: rebuilt") && err.contains("run-2/generations.csv"),
        "{err}"
    );
    assert_same_tree(&a, &c, &["timing.csv"]);
}

#[test]
fn a_sweep_over_coevolution_adds_the_coevolved_pairs_to_its_cell_only() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(2, 20.0));
    let out = d.path().join("sweep");
    let stdout = ok(&[
        "sweep",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--threads",
        "2",
        "--set",
        "coevolution.enabled=false,true",
        "--out",
        s(&out),
    ]);
    assert!(stdout.contains("sweep of 2 cells done"), "{stdout}");
    let cells = out.join("cells");
    let (off, on) = (
        cells.join("01-enabled=false"),
        cells.join("02-enabled=true"),
    );
    assert!(on.join("evolution/coevolved-dropper/run-2/best").is_dir());
    assert!(!off.join("evolution/coevolved-dropper").exists());
    let summary = std::fs::read_to_string(on.join("summary.json")).unwrap();
    assert!(summary.contains("\"team\": \"P2\""), "{summary}");
    assert!(summary.contains("generalist pairs vs coevolved dropper-collector pairs"));
    // The cell without coevolution is the plain study: the section is not even written.
    let config = std::fs::read_to_string(off.join("config.toml")).unwrap();
    assert!(!config.contains("coevolution"), "{config}");
    let plain = d.path().join("plain");
    ok(&[
        "reproduce",
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--out",
        s(&plain),
    ]);
    // (A cell also holds the sweep's marker of a finished cell, posteval.json.)
    assert_same_tree(&off, &plain, &["timing.csv", "posteval.json"]);
}
