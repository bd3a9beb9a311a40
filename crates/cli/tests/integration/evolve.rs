//! `atta evolve` end to end: determinism, resume, kill -9, refusal, bad input, progress.

use crate::common::*;

const SMALL: [&str; 4] = ["--population", "20", "--generations", "4"];

fn evolve(out: &std::path::Path, extra: &[&str]) -> String {
    let mut args = vec![
        "evolve",
        "--behaviour",
        "dropper",
        "--seed",
        "7",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn one_and_two_threads_give_byte_identical_run_folders() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("t1"), d.path().join("t2"));
    evolve(&a, &[&SMALL[..], &["--threads", "1"]].concat());
    evolve(&b, &[&SMALL[..], &["--threads", "2"]].concat());
    assert_same_tree(&a, &b, &["timing.csv"]);
    // The folder has everything the docs promise.
    for f in [
        "config.toml",
        "manifest.json",
        "history.bin",
        "generations.csv",
        "population.json",
        "checkpoint.json",
        "timing.csv",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    for g in 0..4 {
        assert!(a.join(format!("best/gen-{g:04}.genome")).is_file());
    }
    let csv = std::fs::read_to_string(a.join("generations.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "generation,best,mean,median,worst,evaluations"
    );
    assert_eq!(csv.lines().count(), 5);
    // timing.csv records the thread counts that differ.
    let t1 = std::fs::read_to_string(a.join("timing.csv")).unwrap();
    let t2 = std::fs::read_to_string(b.join("timing.csv")).unwrap();
    assert!(t1.lines().nth(1).unwrap().contains(",20,1,"), "{t1}");
    assert!(t2.lines().nth(1).unwrap().contains(",20,2,"), "{t2}");
}

#[test]
fn two_generations_resumed_to_four_equal_four_straight() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("resumed"), d.path().join("straight"));
    evolve(&a, &["--population", "20", "--generations", "2"]);
    let out = evolve(
        &a,
        &["--population", "20", "--generations", "4", "--resume"],
    );
    assert!(out.contains("(2 evaluated now)"), "{out}");
    evolve(&b, &SMALL);
    // This also guards the JSON float round trip of the checkpoint (a regression: without
    // serde_json's float_roundtrip, resumed genomes differed in the last digit).
    assert_same_tree(&a, &b, &["timing.csv"]);
    // Resuming a finished run does nothing and changes nothing.
    let before = tree(&a, &["timing.csv"]);
    let out = evolve(&a, &[&SMALL[..], &["--resume"]].concat());
    assert!(out.contains("(0 evaluated now)"), "{out}");
    assert_eq!(before, tree(&a, &["timing.csv"]));
    // The folder records its behaviour and run: --resume needs neither flag.
    let out = ok(&["evolve", "--out", s(&a), "--resume"]);
    assert!(
        out.starts_with("dropper run 1: 4 generations (0 evaluated now)"),
        "{out}"
    );
    assert_eq!(before, tree(&a, &["timing.csv"]));
    // Without --resume the behaviour is required.
    let err = fails(&["evolve", "--out", s(&d.path().join("new"))]);
    assert!(err.contains("--behaviour"), "{err}");
}

#[test]
fn killed_with_sigkill_then_resumed_equals_uninterrupted() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("killed"), d.path().join("clean"));
    let args = [
        "--population",
        "24",
        "--generations",
        "30",
        "--threads",
        "1",
    ];
    let mut interrupted = false;
    for attempt in 0..3 {
        let _ = std::fs::remove_dir_all(&a);
        let mut child = atta()
            .args([
                "evolve",
                "--behaviour",
                "generalist",
                "--seed",
                "3",
                "--out",
                s(&a),
            ])
            .args(args)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Kill it once a few generations are on disk (or after a while, whatever comes first).
        let kill_after = 3 + 4 * attempt;
        for _ in 0..2000 {
            let rows = std::fs::read_to_string(a.join("generations.csv"))
                .map(|t| t.lines().count())
                .unwrap_or(0);
            if rows > kill_after {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        child.kill().unwrap(); // SIGKILL on Unix
        let status = child.wait().unwrap();
        if !status.success() {
            interrupted = true;
            break;
        }
    }
    assert!(interrupted, "the run finished before it could be killed");
    let done = std::fs::read_to_string(a.join("generations.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0);
    assert!(done < 30, "killed after all {done} generations");
    ok(&[
        &[
            "evolve",
            "--behaviour",
            "generalist",
            "--seed",
            "3",
            "--out",
            s(&a),
            "--resume",
        ][..],
        &args,
    ]
    .concat());
    ok(&[
        &[
            "evolve",
            "--behaviour",
            "generalist",
            "--seed",
            "3",
            "--out",
            s(&b),
        ][..],
        &args,
    ]
    .concat());
    assert_same_tree(&a, &b, &["timing.csv"]);
}

#[test]
fn a_non_empty_output_folder_is_refused_and_left_untouched() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("precious.txt"), "keep me").unwrap();
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--out",
        s(&out),
        "--population",
        "4",
        "--generations",
        "1",
    ]);
    assert!(err.contains("exists and is not empty"), "{err}");
    assert!(err.contains("--resume") && err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("precious.txt")).unwrap(),
        "keep me"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    // --force refuses it too: it is not an atta folder.
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--out",
        s(&out),
        "--population",
        "4",
        "--generations",
        "1",
        "--force",
    ]);
    assert!(err.contains("not an atta run or study folder"), "{err}");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    // An atta run folder is replaced by --force.
    std::fs::remove_file(out.join("precious.txt")).unwrap();
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--out",
        s(&out),
        "--population",
        "4",
        "--generations",
        "2",
    ]);
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--out",
        s(&out),
        "--population",
        "4",
        "--generations",
        "1",
        "--force",
    ]);
    assert!(!out.join("best/gen-0001.genome").exists());
    assert!(out.join("best/gen-0000.genome").exists());
}

#[test]
fn resume_refuses_a_folder_of_another_run() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    evolve(&out, &["--population", "6", "--generations", "1"]);
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--seed",
        "8",
        "--out",
        s(&out),
        "--population",
        "6",
        "--generations",
        "2",
        "--resume",
    ]);
    assert!(
        err.contains("--seed 8") && err.contains("study.seed = 7"),
        "{err}"
    );
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--seed",
        "7",
        "--out",
        s(&out),
        "--population",
        "7",
        "--generations",
        "2",
        "--resume",
    ]);
    assert!(
        err.contains("--population 7") && err.contains("evolution.population = 6"),
        "{err}"
    );
    // A --config that differs from the folder's: the key and both values are named.
    let cfg = config_file(d.path(), "other.toml", "[dropper]\neval_time = 5.0\n");
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--seed",
        "7",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
        "--resume",
    ]);
    assert!(
        err.contains("dropper.eval_time = 60.0 in the folder, 5.0 now"),
        "{err}"
    );
}

#[test]
fn short_dropper_evolution_improves_on_generation_zero() {
    // Seen with seed 1, population 30, 15 generations: best 1 in generation 0, 4 in
    // generation 14; mean 0.13 → 0.33.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("d");
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--seed",
        "1",
        "--population",
        "30",
        "--generations",
        "15",
        "--out",
        s(&out),
    ]);
    let csv = std::fs::read_to_string(out.join("generations.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    assert!(last[1] > first[1], "best {} → {}", first[1], last[1]);
    assert!(last[2] > first[2], "mean {} → {}", first[2], last[2]);
    // Fitness is a count of objects: 0 ≤ worst ≤ median ≤ best ≤ 7.
    for r in &rows {
        assert!(
            0.0 <= r[4] && r[4] <= r[3] && r[3] <= r[1] && r[1] <= 7.0,
            "{r:?}"
        );
    }
}

#[test]
fn the_saved_best_genome_scores_what_evolution_recorded() {
    // The best genome of a generation re-evaluated with that generation's seeds gives the
    // recorded best fitness (the file round-trips exactly).
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("d");
    ok(&[
        "evolve",
        "--behaviour",
        "collector",
        "--seed",
        "2",
        "--population",
        "12",
        "--generations",
        "3",
        "--out",
        s(&out),
    ]);
    let pop: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("population.json")).unwrap())
            .unwrap();
    let best_f = pop["individuals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["fitness"].as_f64().unwrap())
        .fold(f64::MIN, f64::max);
    let text = std::fs::read_to_string(out.join("best/gen-0002.genome")).unwrap();
    assert!(text.contains(&format!("fitness {best_f}")), "{text}");
    // Re-evaluate the saved genome (replay runs the evaluation's code path) with the
    // evaluation's key, read from the file's header.
    let individual = text
        .split("individual ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .expect("individual in header")
        .to_string();
    let page = d.path().join("best.html");
    let printed = ok(&[
        "replay",
        "--genome",
        s(&out.join("best/gen-0002.genome")),
        "--behaviour",
        "collector",
        "--seed",
        "2",
        "--run",
        "1",
        "--generation",
        "2",
        "--individual",
        &individual,
        "--out",
        s(&page),
    ]);
    let score: f64 = printed
        .split(": score ")
        .nth(1)
        .and_then(|r| r.split(';').next())
        .expect("score printed")
        .parse()
        .unwrap();
    assert_eq!(score, best_f, "{printed}");
}
