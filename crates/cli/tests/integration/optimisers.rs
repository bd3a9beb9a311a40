//! `evolution.algorithm` end to end (docs/optimisers.md): every optimiser's run folder is
//! byte-identical on 1 and 2 threads, resumed or not, and after being stopped at its file
//! operations (`ATTA_FAILPOINT`); its checkpoint carries the optimiser's state; each
//! generation counts `population` evaluations; frozen hashes guard the results.

use crate::common::*;

use std::path::Path;

/// A run small enough for a test: 8 individuals, 4 generations of (default, 60 s)
/// collector evaluations, with the optimiser keys `extra`.
fn config(dir: &Path, name: &str, extra: &str) -> std::path::PathBuf {
    config_file(
        dir,
        name,
        &format!("[evolution]\npopulation = 8\ngenerations = 4\nparents = 3\n{extra}\n"),
    )
}

const ALGORITHMS: [(&str, &str); 4] = [
    ("cmaes", "algorithm = \"cmaes\""),
    ("sep-cmaes", "algorithm = \"cmaes\"\ncmaes_separable = true"),
    ("mu-plus-lambda", "algorithm = \"mu-plus-lambda\""),
    ("openai-es", "algorithm = \"openai-es\"\nes_sigma = 0.1"),
];

fn evolve(cfg: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "evolve",
        "--behaviour",
        "collector",
        "--seed",
        "5",
        "--config",
        s(cfg),
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

/// FNV-1a of the files that hold a run's results.
fn results_hash(dir: &Path) -> u64 {
    let mut bytes = std::fs::read(dir.join("generations.csv")).unwrap();
    bytes.extend(std::fs::read(dir.join("best/gen-0003.genome")).unwrap());
    bytes.extend(std::fs::read(dir.join("checkpoint.json")).unwrap());
    evo::seed::fnv1a(bytes)
}

#[test]
fn every_optimiser_is_deterministic_across_threads_and_resumes() {
    let d = tempfile::tempdir().unwrap();
    let mut hashes = Vec::new();
    for (name, keys) in ALGORITHMS {
        let cfg = config(d.path(), &format!("{name}.toml"), keys);
        let (a, b, c) = (
            d.path().join(format!("{name}-t1")),
            d.path().join(format!("{name}-t2")),
            d.path().join(format!("{name}-resumed")),
        );
        evolve(&cfg, &a, &["--threads", "1"]);
        evolve(&cfg, &b, &["--threads", "2"]);
        assert_same_tree(&a, &b, &["timing.csv"]);
        evolve(&cfg, &c, &["--threads", "2", "--generations", "2"]);
        let out = evolve(
            &cfg,
            &c,
            &["--threads", "1", "--generations", "4", "--resume"],
        );
        assert!(out.contains("(2 evaluated now)"), "{name}: {out}");
        assert_same_tree(&a, &c, &["timing.csv"]);
        // Every generation counts `population` evaluations.
        let csv = std::fs::read_to_string(a.join("generations.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5, "{name}");
        for row in csv.lines().skip(1) {
            assert!(row.ends_with(",8"), "{name}: {row}");
        }
        // The configuration records the algorithm; the checkpoint its state (CMA-ES and
        // OpenAI-ES) or none.
        let toml = std::fs::read_to_string(a.join("config.toml")).unwrap();
        assert!(toml.contains("algorithm = "), "{name}: {toml}");
        let cp = std::fs::read_to_string(a.join("checkpoint.json")).unwrap();
        let state = match name {
            "cmaes" | "sep-cmaes" => Some("\"cmaes\""),
            "openai-es" => Some("\"openai-es\""),
            _ => None,
        };
        match state {
            Some(tag) => assert!(cp.contains("\"optimiser\"") && cp.contains(tag), "{name}"),
            None => assert!(!cp.contains("\"optimiser\""), "{name}"),
        }
        if name == "sep-cmaes" {
            // A diagonal covariance: 194 numbers, not 194².
            let v: serde_json::Value = serde_json::from_str(&cp).unwrap();
            assert_eq!(
                v["optimiser"]["cmaes"]["cov"].as_array().unwrap().len(),
                194
            );
        }
        hashes.push((name, results_hash(&a)));
    }
    // Frozen results (re-bless only on purpose: a change here changes every run of that
    // optimiser).
    let want: [(&str, u64); 4] = [
        ("cmaes", 16985002903919821043),
        ("sep-cmaes", 17716946942826117750),
        ("mu-plus-lambda", 9562671547931553680),
        ("openai-es", 15867812715735513716),
    ];
    assert_eq!(hashes, want);
}

/// Exit code of a process stopped at a kill point (`experiment::files::FAILPOINT_EXIT`).
const KILLED: i32 = 86;

#[test]
fn stopped_at_file_operations_and_resumed_equals_uninterrupted() {
    let d = tempfile::tempdir().unwrap();
    for (name, keys) in [ALGORITHMS[0], ALGORITHMS[3]] {
        let cfg = config(d.path(), &format!("{name}.toml"), keys);
        let clean = d.path().join(format!("{name}-clean"));
        evolve(&cfg, &clean, &["--threads", "1"]);
        let out = d.path().join(format!("{name}-killed"));
        let args = [
            "evolve",
            "--behaviour",
            "collector",
            "--seed",
            "5",
            "--config",
            s(&cfg),
            "--out",
            s(&out),
            "--threads",
            "1",
        ];
        // Every fifth file operation of the whole run (config, manifest, each
        // generation's genome, history, rows, population, checkpoint, timing).
        let mut stopped = 0;
        for n in (1..200).step_by(5) {
            let _ = std::fs::remove_dir_all(&out);
            let o = atta()
                .args(args)
                .env("ATTA_NO_FSYNC", "1")
                .env("ATTA_FAILPOINT", n.to_string())
                .output()
                .unwrap();
            match o.status.code() {
                Some(KILLED) => stopped += 1,
                Some(0) => break,
                other => panic!("{name} kill point {n}: exit {other:?}"),
            }
            ok(&[&args[..], &["--resume"]].concat());
            assert_same_tree(&clean, &out, &["timing.csv"]);
        }
        assert!(stopped >= 5, "{name}: only {stopped} kill points");
    }
}

/// `evolution.cmaes_restarts` (docs/optimisers.md, "Restarts"): a generalist run of 8
/// CMA-ES samples whose every evaluation scores 0 meets TolFun after its 10th generation
/// and restarts; the restart is reported and counted in the checkpoint, the run folder is
/// the same on 1 and 2 threads and after being stopped at every third file operation and
/// resumed, and up to the restart it is the run without restarts.
#[test]
fn cmaes_restarts_are_reported_and_resume_byte_identically() {
    let d = tempfile::tempdir().unwrap();
    let keys = "algorithm = \"cmaes\"\n";
    let tail = "\n[generalist]\neval_time = 60.0\n";
    let cfg = config(
        d.path(),
        "restarts.toml",
        &format!("{keys}cmaes_restarts = true{tail}"),
    );
    let plain = config(d.path(), "plain.toml", &format!("{keys}{tail}"));
    let args = |cfg: &Path, out: &Path, threads: &str| -> Vec<String> {
        [
            "evolve",
            "--behaviour",
            "generalist",
            "--seed",
            "1",
            "--config",
            s(cfg),
            "--out",
            s(out),
            "--threads",
            threads,
            "--generations",
            "12",
        ]
        .map(String::from)
        .to_vec()
    };
    let run = |a: &[String]| {
        let o = atta().args(a).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let clean = d.path().join("clean");
    let err = run(&args(&cfg, &clean, "1"));
    assert!(
        err.contains(
            "note: generalist run 1: CMA-ES restart 1 (tolfun) after generation 9: generation 10 is sampled around a new mean"
        ),
        "{err}"
    );
    let cp: serde_json::Value =
        serde_json::from_slice(&std::fs::read(clean.join("checkpoint.json")).unwrap()).unwrap();
    let r = &cp["optimiser"]["cmaes"]["restarts"];
    assert_eq!(r["count"], 1, "{r}");
    assert_eq!(r["last"]["generation"], 10);
    assert_eq!(r["last"]["criterion"], "tolfun");
    let csv = std::fs::read_to_string(clean.join("generations.csv")).unwrap();
    assert!(csv.starts_with("generation,best,mean,median,worst,evaluations\n"));
    assert!(csv
        .lines()
        .skip(1)
        .all(|l| l.starts_with(|c: char| c.is_ascii_digit()) && l.contains(",0,0,0,0,")));
    let toml = std::fs::read_to_string(clean.join("config.toml")).unwrap();
    assert!(toml.contains("cmaes_restarts = true"), "{toml}");
    // 2 threads: the same folder.
    let two = d.path().join("two");
    run(&args(&cfg, &two, "2"));
    assert_same_tree(&clean, &two, &["timing.csv"]);
    // Without restarts: the same generations 0–10 (the restart's new mean is drawn from
    // the step's stream after generation 9), no restart state, no key in config.toml.
    let off = d.path().join("off");
    run(&args(&plain, &off, "1"));
    for g in 0..=10 {
        let f = format!("best/gen-{g:04}.genome");
        let same = std::fs::read(clean.join(&f)).unwrap() == std::fs::read(off.join(&f)).unwrap();
        assert_eq!(same, g < 10, "{f}");
    }
    assert!(!std::fs::read_to_string(off.join("checkpoint.json"))
        .unwrap()
        .contains("restarts"));
    assert!(!std::fs::read_to_string(off.join("config.toml"))
        .unwrap()
        .contains("cmaes_restarts"));
    // Stopped at every third file operation and resumed: the uninterrupted folder.
    let out = d.path().join("killed");
    let a = args(&cfg, &out, "1");
    let mut stopped = 0;
    for n in (1..400).step_by(3) {
        let _ = std::fs::remove_dir_all(&out);
        let o = atta()
            .args(&a)
            .env("ATTA_NO_FSYNC", "1")
            .env("ATTA_FAILPOINT", n.to_string())
            .output()
            .unwrap();
        match o.status.code() {
            Some(KILLED) => stopped += 1,
            Some(0) => break,
            other => panic!("kill point {n}: exit {other:?}"),
        }
        let mut resume = a.clone();
        resume.push("--resume".into());
        run(&resume);
        assert_same_tree(&clean, &out, &["timing.csv"]);
    }
    assert!(stopped >= 20, "only {stopped} kill points");
}

#[test]
fn bad_optimiser_keys_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    for (keys, key, words) in [
        (
            "algorithm = \"cma\"",
            "line 3",
            "expected one of `ga`, `cmaes`",
        ),
        (
            "algorithm = \"openai-es\"\npopulation = 7",
            "evolution.population",
            "even",
        ),
        (
            "algorithm = \"mu-plus-lambda\"\nparents = 8",
            "evolution.parents",
            "1..population",
        ),
        ("cmaes_sigma0 = 0.0", "evolution.cmaes_sigma0", "> 0"),
        ("es_sigma = -1.0", "evolution.es_sigma", "> 0"),
        (
            "cmaes_restarts = \"yes\"",
            "evolution.cmaes_restarts",
            "expected a boolean",
        ),
    ] {
        let size = if keys.contains("population") {
            ""
        } else {
            "population = 8\n"
        };
        let text = format!("[evolution]\n{size}{keys}\n");
        let cfg = config_file(d.path(), "bad.toml", &text);
        let out = d.path().join("never");
        let err = fails(&[
            "evolve",
            "--behaviour",
            "collector",
            "--config",
            s(&cfg),
            "--out",
            s(&out),
        ]);
        assert!(err.contains(key) && err.contains(words), "{keys}: {err}");
        assert!(!out.exists());
    }
    // A checkpoint whose optimiser state was removed is refused by name.
    let cfg = config(d.path(), "cma.toml", ALGORITHMS[0].1);
    let run = d.path().join("run");
    evolve(&cfg, &run, &["--generations", "2"]);
    let cp = run.join("checkpoint.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&cp).unwrap()).unwrap();
    let resume = [
        "evolve",
        "--behaviour",
        "collector",
        "--seed",
        "5",
        "--config",
        s(&cfg),
        "--out",
        s(&run),
        "--resume",
    ];
    // The checkpoint's own seal covers the state: a changed state is refused.
    let mut changed = v.clone();
    changed["optimiser"]["cmaes"]["sigma"] = serde_json::json!(0.25);
    std::fs::write(&cp, serde_json::to_vec_pretty(&changed).unwrap()).unwrap();
    let err = fails(&resume);
    assert!(
        err.contains("checkpoint.json") && err.contains("seal"),
        "{err}"
    );
    // Without its seal (an older checkpoint) and without its state: refused by name.
    v.as_object_mut().unwrap().remove("optimiser");
    v.as_object_mut().unwrap().remove("seal");
    std::fs::write(&cp, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    let err = fails(&resume);
    assert!(
        err.contains("checkpoint.json") && err.contains("optimiser state"),
        "{err}"
    );
}
