//! Kill-point harness: `atta evolve`, `atta reproduce` and `atta team-size` are stopped
//! before each of their file operations in turn, `atta budget` before every third one and
//! a sweep's array task before every fifth (each create, write, fsync, rename, truncate
//! and unlink; the `ATTA_FAILPOINT` hook of `experiment::files`,
//! which exits like `kill -9`: no clean-up), then resumed (some resumes are stopped
//! again), and every file is compared with an uninterrupted run.

use crate::common::*;

use std::path::Path;

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Exit code of a process stopped at a kill point (`experiment::files::FAILPOINT_EXIT`).
const KILLED: i32 = 86;

/// Runs atta with `args`, stopped before file operation `n` (none if `n` is 0); returns
/// whether it was stopped (it must otherwise succeed).
fn run_until(args: &[&str], n: usize) -> bool {
    let mut cmd = atta();
    cmd.args(args).env("ATTA_NO_FSYNC", "1");
    if n > 0 {
        cmd.env("ATTA_FAILPOINT", n.to_string());
    }
    let o = cmd.output().expect("atta starts");
    match o.status.code() {
        Some(KILLED) => true,
        Some(0) => false,
        other => panic!(
            "atta {args:?} with kill point {n}: exit {other:?}: {}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    }
}

/// Every kill point of `start` in turn: stop it there, resume (every third resume is
/// itself stopped at the same kill point and resumed again), and compare `out` with
/// `clean`. Returns the number of kill points.
fn every_kill_point(start: &[&str], resume: &[&str], out: &Path, clean: &Path) -> usize {
    kill_points(start, resume, out, clean, 1).0
}

/// Kill points 1, 1 + `stride`, 1 + 2 `stride`, … of `start` as in [`every_kill_point`];
/// returns (operations of a whole run, kill points tried).
fn kill_points(
    start: &[&str],
    resume: &[&str],
    out: &Path,
    clean: &Path,
    stride: usize,
) -> (usize, usize) {
    let (mut n, mut tried) = (1, 0);
    while run_until(start, n) {
        if tried % 3 == 2 {
            run_until(resume, n);
        }
        assert!(!run_until(resume, 0));
        assert_same_tree(out, clean, &["timing.csv"]);
        std::fs::remove_dir_all(out).unwrap();
        tried += 1;
        n += stride;
    }
    // The last `n` was beyond the run's operations: it ran to the end, like `clean`.
    assert_same_tree(out, clean, &["timing.csv"]);
    std::fs::remove_dir_all(out).unwrap();
    (n - 1, tried)
}

#[test]
fn evolve_stopped_at_every_file_operation_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(
        d.path(),
        "tiny.toml",
        r#"
[evolution]
population = 4
generations = 3

[dropper]
eval_time = 5.0
"#,
    );
    let (out, clean) = (d.path().join("run"), d.path().join("clean-run"));
    let base = [
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--threads",
        "1",
        "--out",
    ];
    let with = |dir: &Path, extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = base.iter().map(|x| x.to_string()).collect();
        v.push(s(dir).to_string());
        v.extend(extra.iter().map(|x| x.to_string()));
        v
    };
    assert!(!run_until(&refs(&with(&clean, &[])), 0));
    let points = every_kill_point(
        &refs(&with(&out, &[])),
        &refs(&with(&out, &["--resume"])),
        &out,
        &clean,
    );
    eprintln!("evolve: {points} kill points");
    // 3 generations of 4 individuals: start-up, 3 × (genome, row, population,
    // checkpoint, timing), the lock.
    assert!(points >= 80, "evolve: only {points} kill points");
}

#[test]
fn reproduce_stopped_at_every_file_operation_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();

    let study_cfg = config_file(
        d.path(),
        "study.toml",
        r#"
[evolution]
population = 4
generations = 2

[study]
runs = 1

[generalist]
eval_time = 5.0

[dropper]
eval_time = 5.0

[collector]
eval_time = 5.0

[posteval]
time = 5.0
trials = 2
selection_trials = 1
"#,
    );
    let (sout, sclean) = (d.path().join("study"), d.path().join("clean-study"));
    let study = |dir: &Path, resume: bool| -> Vec<String> {
        let mut v: Vec<String> = ["reproduce", "--config", s(&study_cfg), "--threads", "1"]
            .iter()
            .map(|x| x.to_string())
            .collect();
        v.extend(["--out".to_string(), s(dir).to_string()]);
        if resume {
            v.push("--resume".into());
        }
        v
    };
    assert!(!run_until(&refs(&study(&sclean, false)), 0));
    let study_points = every_kill_point(
        &refs(&study(&sout, false)),
        &refs(&study(&sout, true)),
        &sout,
        &sclean,
    );
    eprintln!("reproduce: {study_points} kill points");
    // Three runs of 2 generations, post-evaluation, summary and figures.
    assert!(
        study_points >= 220,
        "reproduce: only {study_points} kill points"
    );
}

/// The tiny study of the sweep and team-size harnesses: 1 run per behaviour of 2
/// generations of 4, 2 post-evaluation trials of 5 s.
const STUDY: &str = r#"
[evolution]
population = 4
generations = 2

[study]
runs = 1

[generalist]
eval_time = 5.0

[dropper]
eval_time = 5.0

[collector]
eval_time = 5.0

[posteval]
time = 5.0
trials = 2
selection_trials = 1
"#;

#[test]
fn a_sweep_task_stopped_at_every_fifth_file_operation_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "study.toml", STUDY);
    let (out, clean) = (d.path().join("sweep"), d.path().join("clean-sweep"));
    let args = |dir: &Path, resume: bool| -> Vec<String> {
        let mut v: Vec<String> = [
            "sweep",
            "--config",
            s(&cfg),
            "--threads",
            "1",
            "--set",
            "robot.grasp_reach=0.02",
            "--cells",
            "1",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        v.extend(["--out".to_string(), s(dir).to_string()]);
        if resume {
            v.push("--resume".into());
        }
        v
    };
    assert!(!run_until(&refs(&args(&clean, false)), 0));
    // The cell's seal is its last file: the cell counts once it is in place.
    assert!(clean
        .join("cells/01-grasp_reach=0.02/posteval.json")
        .is_file());
    let (ops, tried) = kill_points(
        &refs(&args(&out, false)),
        &refs(&args(&out, true)),
        &out,
        &clean,
        5,
    );
    eprintln!("sweep task: {tried} kill points of {ops} operations");
    assert!(tried >= 50, "sweep task: only {tried} kill points");
}

#[test]
fn team_size_stopped_at_every_file_operation_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "study.toml", STUDY);
    let study = d.path().join("study");
    assert!(!run_until(
        &[
            "reproduce",
            "--config",
            s(&cfg),
            "--threads",
            "1",
            "--out",
            s(&study)
        ],
        0
    ));
    let (out, clean) = (d.path().join("sizes"), d.path().join("clean-sizes"));
    let args = |dir: &Path, resume: bool| -> Vec<String> {
        let mut v: Vec<String> = [
            "team-size",
            "--study",
            s(&study),
            "--sizes",
            "2,4",
            "--arena",
            "fixed",
            "--trials",
            "1",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        v.extend(["--out".to_string(), s(dir).to_string()]);
        if resume {
            v.push("--resume".into());
        }
        v
    };
    assert!(!run_until(&refs(&args(&clean, false)), 0));
    let points = every_kill_point(
        &refs(&args(&out, false)),
        &refs(&args(&out, true)),
        &out,
        &clean,
    );
    eprintln!("team-size: {points} kill points");
    // The manifest, two cells and their seals, the tables and the figure.
    assert!(points >= 40, "team-size: only {points} kill points");
}

#[test]
fn budget_stopped_at_every_third_file_operation_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(
        d.path(),
        "budget.toml",
        r#"
[evolution]
population = 4

[generalist]
eval_time = 5.0

[dropper]
eval_time = 5.0

[collector]
eval_time = 5.0

[posteval]
time = 5.0
trials = 2
selection_trials = 1
"#,
    );
    let (out, clean) = (d.path().join("budget"), d.path().join("clean-budget"));
    let args = |dir: &Path, resume: bool| -> Vec<String> {
        let mut v: Vec<String> = [
            "budget",
            "--config",
            s(&cfg),
            "--budgets",
            "8,16",
            "--runs",
            "1",
            "--threads",
            "1",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        v.extend(["--out".to_string(), s(dir).to_string()]);
        if resume {
            v.push("--resume".into());
        }
        v
    };
    assert!(!run_until(&refs(&args(&clean, false)), 0));
    // Every third operation (to keep the suite fast): an atomic replacement is five
    // operations (create, write, fsync, rename, fsync of the folder) and an append three
    // or four, so every one of them is still stopped at least once.
    let (ops, tried) = kill_points(
        &refs(&args(&out, false)),
        &refs(&args(&out, true)),
        &out,
        &clean,
        3,
    );
    eprintln!("budget: {tried} kill points of {ops} operations");
    // Three runs of 1–4 generations, two cells' post-evaluations and seals, the report.
    assert!(tried >= 100, "budget: only {tried} kill points");
}

#[test]
fn force_stopped_at_every_file_operation_never_loses_the_old_folder_half_way() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(
        d.path(),
        "tiny.toml",
        "[evolution]\npopulation = 4\ngenerations = 2\n\n[dropper]\neval_time = 5.0\n",
    );
    let args = |out: &Path, seed: &str, force: bool| -> Vec<String> {
        let mut v: Vec<String> = ["evolve", "--behaviour", "dropper", "--threads", "1"]
            .iter()
            .map(|x| x.to_string())
            .collect();
        v.extend(["--config", s(&cfg), "--seed", seed, "--out", s(out)].map(String::from));
        if force {
            v.push("--force".into());
        }
        v
    };
    let (old, new) = (d.path().join("old"), d.path().join("new"));
    assert!(!run_until(&refs(&args(&old, "1", false)), 0));
    assert!(!run_until(&refs(&args(&new, "2", false)), 0));
    let run = d.path().join("run");
    let aside = d.path().join(".run.atta-old");
    let skip = ["timing.csv", ".atta.lock"];
    let mut n = 1;
    loop {
        let _ = std::fs::remove_dir_all(&run);
        let _ = std::fs::remove_dir_all(&aside);
        assert!(!run_until(&refs(&args(&run, "1", false)), 0));
        // Replace it by a run of another seed, stopped before operation n.
        if !run_until(&refs(&args(&run, "2", true)), n) {
            break;
        }
        // The old run is whole, in place or moved aside, or already deleted (then the
        // new run has started in its place).
        let whole = |p: &Path| p.is_dir() && tree(p, &skip) == tree(&old, &skip);
        assert!(
            whole(&run) || whole(&aside) || !aside.exists(),
            "kill point {n}: the old run is damaged"
        );
        // Forcing again finishes the replacement; nothing is left beside it.
        assert!(!run_until(&refs(&args(&run, "2", true)), 0));
        assert_same_tree(&run, &new, &["timing.csv"]);
        assert!(!aside.exists(), "kill point {n}: {} left", aside.display());
        n += 1;
        if n > 40 {
            break; // well into the new run, covered by the evolve harness
        }
    }
    eprintln!("--force: {} kill points", n - 1);
    assert!(n > 10, "only {n} kill points");
}

#[test]
fn a_coevolution_study_stopped_at_every_file_operation_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(
        d.path(),
        "coevolution.toml",
        &format!("{STUDY}\n[coevolution]\nenabled = true\neval_time = 5.0\n"),
    );
    let args = |dir: &Path, resume: bool| -> Vec<String> {
        let mut v: Vec<String> = ["reproduce", "--config", s(&cfg), "--threads", "1", "--out"]
            .iter()
            .map(|x| x.to_string())
            .collect();
        v.push(s(dir).to_string());
        if resume {
            v.push("--resume".into());
        }
        v
    };
    let (out, clean) = (d.path().join("study"), d.path().join("clean"));
    assert!(!run_until(&refs(&args(&clean, false)), 0));
    let rows = |role: &str| {
        let p = out.join(format!("evolution/coevolved-{role}/run-1/generations.csv"));
        std::fs::read_to_string(p).map_or(0, |t| t.lines().count())
    };
    let (mut n, mut lagging, mut tried) = (1, 0, 0);
    while run_until(&refs(&args(&out, false)), n) {
        // Killed between the two populations' commits: the dropper is a generation ahead.
        lagging += usize::from(rows("dropper") > rows("collector"));
        assert!(!run_until(&refs(&args(&out, true)), 0));
        assert_same_tree(&out, &clean, &["timing.csv"]);
        std::fs::remove_dir_all(&out).unwrap();
        n += 1;
        tried += 1;
    }
    eprintln!("coevolution study: {tried} kill points, {lagging} with the populations apart");
    assert!(
        lagging > 0,
        "no kill point left the populations a generation apart"
    );
    assert!(tried >= 250, "only {tried} kill points");
}
