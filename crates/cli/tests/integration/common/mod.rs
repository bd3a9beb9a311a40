//! Helpers for the command-line integration tests: run the real `atta` binary.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `atta` binary under test (`ATTA_TEST_BIN` runs the tests against another build,
/// e.g. an older one, to see which of them it fails).
pub fn atta() -> Command {
    match std::env::var_os("ATTA_TEST_BIN") {
        Some(bin) => Command::new(bin),
        None => Command::new(env!("CARGO_BIN_EXE_atta")),
    }
}

/// Runs atta with `args`, returning the output.
pub fn run(args: &[&str]) -> Output {
    atta().args(args).output().expect("atta starts")
}

/// Runs atta and asserts success.
pub fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "atta {args:?} failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs atta, asserts failure, returns stderr.
pub fn fails(args: &[&str]) -> String {
    let o = run(args);
    assert!(!o.status.success(), "atta {args:?} should fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// All files below `dir` (relative path → bytes), skipping names in `skip` and every
/// `provenance.jsonl` (it records times and the host: docs/folders.md).
pub fn tree(dir: &Path, skip: &[&str]) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    fn walk(base: &Path, d: &Path, skip: &[&str], out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if skip.contains(&name.as_str()) || name == "provenance.jsonl" {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, skip, out);
            } else {
                out.insert(
                    p.strip_prefix(base).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    walk(dir, dir, skip, &mut out);
    out
}

/// Asserts two folders hold the same files with the same bytes (apart from `skip`).
pub fn assert_same_tree(a: &Path, b: &Path, skip: &[&str]) {
    let (ta, tb) = (tree(a, skip), tree(b, skip));
    let names_a: Vec<_> = ta.keys().collect();
    let names_b: Vec<_> = tb.keys().collect();
    assert_eq!(names_a, names_b, "file lists differ");
    for (k, v) in &ta {
        assert!(
            v == &tb[k],
            "{} differs between {} and {}",
            k.display(),
            a.display(),
            b.display()
        );
    }
}

/// Writes a config file into `dir` and returns its path.
pub fn config_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A study small enough for a test: 6 individuals, `generations` generations, 20–30 s
/// evaluations, 3 post-evaluation trials of `posteval_time` s, 2 selection trials.
pub fn tiny_config(generations: usize, posteval_time: f64) -> String {
    format!(
        r#"
[evolution]
population = 6
generations = {generations}

[generalist]
eval_time = 30.0
robot_start = ["nest", "cache"]
objects = 7
object_start = "source"
fitness_area = "nest"

[dropper]
eval_time = 20.0
robot_start = ["source"]
objects = 7
object_start = "source"
fitness_area = "cache"

[collector]
eval_time = 20.0
robot_start = ["nest", "cache"]
objects = 7
object_start = "cache"
fitness_area = "nest"

[posteval]
time = {posteval_time:?}
trials = 3
objects = 7
selection_trials = 2
"#
    )
}

/// `atta reproduce --config CFG --runs 2 --seed SEED --out OUT EXTRA…`, asserting success.
pub fn reproduce_tiny(cfg: &Path, out: &Path, seed: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "reproduce",
        "--config",
        s(cfg),
        "--runs",
        "2",
        "--seed",
        seed,
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

/// The tiny sweep grid of the sweep and job-array tests.
pub const GRID: &str = "robot.grasp_reach=0.02,0.05";

/// `atta sweep` of a 2-run study over [`GRID`] into `out`, then `extra`.
pub fn sweep_args<'a>(cfg: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "sweep",
        "--config",
        s(cfg),
        "--runs",
        "2",
        "--seed",
        "11",
        "--set",
        GRID,
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    args
}

/// A tiny dropper run: 4 genomes, 3 generations, 5 s evaluations (the folder tests).
pub const TINY: &str = r#"
[evolution]
population = 4
generations = 3

[dropper]
eval_time = 5.0
"#;

/// `atta evolve` of a dropper with `cfg` into `out` on one thread, then `extra`.
pub fn evolve_args<'a>(cfg: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(cfg),
        "--threads",
        "1",
        "--out",
        s(out),
    ];
    v.extend_from_slice(extra);
    v
}

/// The score `atta replay` prints ("…: score X; wrote …" → X).
pub fn printed_score(stdout: &str) -> f64 {
    let after = stdout.split(": score ").nth(1).expect("score in output");
    after.split(';').next().unwrap().trim().parse().unwrap()
}
