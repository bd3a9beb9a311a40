//! Job arrays without a scheduler: `atta sweep`/`atta budget` with `--cells` and
//! `--array-task` (SLURM_ARRAY_TASK_ID set by hand) run some cells into one folder —
//! concurrently, killed and resumed — and `--merge` gives the folder a single-process
//! run writes, byte for byte; bad selections are refused naming the problem. (The same
//! under a real Slurm `sbatch --array`: `slurm.rs`.)

use crate::common::*;

use std::path::Path;
use std::process::{Child, Stdio};

/// [`sweep_args`] on one thread, then `extra`.
fn sweep_args1<'a>(cfg: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = sweep_args(cfg, out, &["--threads", "1"]);
    args.extend_from_slice(extra);
    args
}

fn budget_args<'a>(cfg: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "budget",
        "--config",
        s(cfg),
        "--runs",
        "2",
        "--seed",
        "5",
        "--budgets",
        "12,24",
        "--out",
        s(out),
        "--threads",
        "1",
    ];
    args.extend_from_slice(extra);
    args
}

fn spawn(args: &[&str], task: Option<&str>) -> Child {
    let mut c = atta();
    c.args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    match task {
        Some(t) => c.env("SLURM_ARRAY_TASK_ID", t),
        None => c.env_remove("SLURM_ARRAY_TASK_ID"),
    };
    c.spawn().unwrap()
}

fn succeeds(child: Child) -> String {
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Starts `args`, kills it (SIGKILL) once `file` exists.
fn kill_when(args: &[&str], file: &Path) {
    let mut child = spawn(args, None);
    for _ in 0..60_000 {
        if file.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(file.exists(), "{} was not written", file.display());
}

#[test]
fn sweep_cells_run_apart_and_concurrently_and_merge_into_the_single_process_sweep() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let (whole, cells) = (d.path().join("whole"), d.path().join("cells"));
    ok(&sweep_args1(&cfg, &whole, &[]));

    let out = ok(&sweep_args1(&cfg, &cells, &["--cells", "2"]));
    assert!(out.contains("sweep cell(s) 2 of 2 done"), "{out}");
    assert!(
        !cells.join("sweep.csv").exists(),
        "a task writes no sweep table"
    );
    let err = fails(&sweep_args1(&cfg, &cells, &["--merge"]));
    assert!(
        err.contains("1 of 2 cells are not finished")
            && err.contains("cell 1: cells/01-grasp_reach=0.02 (not started)")
            && err.contains("--cells 1 --resume"),
        "{err}"
    );
    assert!(!cells.join("sweep.csv").exists());
    // A cell with files needs --resume.
    let err = fails(&sweep_args1(&cfg, &cells, &["--cells", "2"]));
    assert!(
        err.contains("02-grasp_reach=0.05 exists and is not empty; pass --resume"),
        "{err}"
    );
    // A task never touches another cell's files: a temporary file of cell 1 (as a task
    // writing it at this moment has) survives cell 2's task and a refused merge.
    let in_flight = cells.join("cells/01-grasp_reach=0.02/.config.toml.tmp");
    std::fs::create_dir_all(in_flight.parent().unwrap()).unwrap();
    std::fs::write(&in_flight, "being written").unwrap();
    let scores = cells.join("cells/02-grasp_reach=0.05/posteval/scores.csv");
    let written = std::fs::metadata(&scores).unwrap().modified().unwrap();
    ok(&sweep_args1(&cfg, &cells, &["--cells", "2", "--resume"]));
    assert_eq!(
        std::fs::metadata(&scores).unwrap().modified().unwrap(),
        written,
        "a finished cell is left as it is on --resume"
    );
    fails(&sweep_args1(&cfg, &cells, &["--merge"]));
    assert!(
        in_flight.exists(),
        "a task removed another cell's temporary file"
    );
    std::fs::remove_file(&in_flight).unwrap();
    // Cell 1 killed mid-evolution: the merge names what is missing.
    let first = cells.join("cells/01-grasp_reach=0.02/evolution/generalist/run-1/checkpoint.json");
    kill_when(&sweep_args1(&cfg, &cells, &["--cells", "1"]), &first);
    let err = fails(&sweep_args1(&cfg, &cells, &["--merge"]));
    assert!(
        err.contains("cell 1: cells/01-grasp_reach=0.02 (generalist run 1 not finished)")
            || err.contains("cell 1: cells/01-grasp_reach=0.02 (generalist run 2 not finished)"),
        "{err}"
    );
    // Two tasks at once into the one folder: cell 1 resumed, cell 2 again (as the array
    // task with SLURM_ARRAY_TASK_ID=2).
    let a = spawn(
        &sweep_args1(&cfg, &cells, &["--cells", "1", "--resume"]),
        None,
    );
    let b = spawn(
        &sweep_args1(&cfg, &cells, &["--array-task", "--resume"]),
        Some("2"),
    );
    assert!(succeeds(a).contains("sweep cell(s) 1 of 2 done"));
    assert!(succeeds(b).contains("sweep cell(s) 2 of 2 done"));
    let out = ok(&sweep_args1(&cfg, &cells, &["--merge"]));
    assert!(out.contains("sweep of 2 cells merged"), "{out}");
    assert_same_tree(&whole, &cells, &["timing.csv"]);
    // Merging again gives the same bytes; a merge with another grid is refused.
    ok(&sweep_args1(&cfg, &cells, &["--merge"]));
    assert_same_tree(&whole, &cells, &["timing.csv"]);
    let mut other = sweep_args1(&cfg, &cells, &["--merge"]);
    other[8] = "robot.grasp_reach=0.02,0.06";
    assert!(fails(&other).contains("differs"));
}

#[test]
fn budget_runs_are_array_cells_and_the_merge_post_evaluates_like_one_process() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let (whole, cells) = (d.path().join("whole"), d.path().join("cells"));
    ok(&budget_args(&cfg, &whole, &[]));

    let err = fails(&budget_args(&cfg, &cells, &["--cells", "7"]));
    assert!(
        err.contains("--cells 7: cell 7 is out of range: the budget study has 6 array cells, one per evolutionary run: 1-2 generalist, 3-4 dropper, 5-6 collector"),
        "{err}"
    );
    assert!(!cells.exists(), "nothing written on a bad selection");
    ok(&budget_args(&cfg, &cells, &["--cells", "1-2,5"]));
    let err = fails(&budget_args(&cfg, &cells, &["--merge"]));
    assert!(
        err.contains("3 of 6 cells are not finished")
            && err.contains("cell 3: evolution/dropper/run-1 (not started)")
            && err.contains("cell 6: evolution/collector/run-2 (not started)")
            && err.contains("--cells 3,4,6 --resume"),
        "{err}"
    );
    assert!(!cells.join("budget.csv").exists() && !cells.join("cells").exists());
    let err = fails(&budget_args(&cfg, &cells, &["--cells", "5"]));
    assert!(
        err.contains("collector/run-1 exists and is not empty; pass --resume"),
        "{err}"
    );
    let a = spawn(&budget_args(&cfg, &cells, &["--cells", "3-4"]), None);
    let b = spawn(&budget_args(&cfg, &cells, &["--array-task"]), Some("6"));
    succeeds(a);
    succeeds(b);
    // The merge reads the configuration and the plan from the folder: --out is enough.
    let out = ok(&["budget", "--out", s(&cells), "--merge", "--threads", "1"]);
    assert!(out.contains("budget study of 2 budgets done"), "{out}");
    assert_same_tree(&whole, &cells, &["timing.csv"]);
}

#[test]
fn bad_array_flags_are_refused_naming_the_problem() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let base = |extra: &[&str]| {
        let mut a = vec!["sweep", "--set", GRID, "--out", s(&out)];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let refuse = |args: Vec<String>, task: Option<&str>, want: &str| {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = spawn(&args, task).wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(want), "want {want:?} in {err}");
        assert!(!out.exists(), "nothing may be written on bad input");
    };
    refuse(
        base(&["--cells", "3"]),
        None,
        "--cells 3: cell 3 is out of range: the sweep has 2 cells (1-2)",
    );
    refuse(
        base(&["--cells", "1-"]),
        None,
        "--cells 1-: `` is not a cell number",
    );
    refuse(base(&["--cells", "2-1"]), None, "the range 2-1 is empty");
    refuse(
        base(&["--array-task"]),
        None,
        "--array-task: SLURM_ARRAY_TASK_ID is not set",
    );
    refuse(
        base(&["--array-task"]),
        Some("3"),
        "SLURM_ARRAY_TASK_ID=3 is out of range: the sweep has 2 cells (1-2); submit with --array=1-2",
    );
    refuse(
        base(&["--merge"]),
        None,
        "not a sweep folder (no sweep.json)",
    );
    refuse(
        vec![
            "sweep".into(),
            "--set".into(),
            GRID.into(),
            "--cells".into(),
            "1".into(),
        ],
        None,
        "--cells and --array-task need --out DIR",
    );
    // Flags that contradict each other are usage errors.
    for extra in [
        &["--cells", "1", "--merge"][..],
        &["--cells", "1", "--array-task"],
        &["--merge", "--resume"],
    ] {
        let args = base(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("cannot be used with"));
    }
}
