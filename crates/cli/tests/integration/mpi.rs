//! `--mpi` end to end. Without the `mpi` feature: the flag is refused with how to build
//! it. With it (`cargo test --release --features mpi --test mpi`): real `mpirun` jobs give
//! byte-identical results to single-process runs, a killed rank stops the job and
//! `--resume` finishes it identically, and a rank with another configuration is refused.
//! These tests need Open MPI's `mpirun` and fail (they do not skip) without it.

use crate::common::*;

#[cfg(not(feature = "mpi"))]
#[test]
fn mpi_flag_without_the_feature_says_how_to_build_it() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    for args in [
        vec![
            "evolve",
            "--behaviour",
            "dropper",
            "--out",
            s(&out),
            "--mpi",
        ],
        vec!["reproduce", "--out", s(&out), "--mpi"],
        vec![
            "sweep",
            "--set",
            "robot.grasp_reach=0.02,0.05",
            "--out",
            s(&out),
            "--mpi",
        ],
        vec!["budget", "--out", s(&out), "--mpi"],
    ] {
        let err = fails(&args);
        assert!(err.contains("built without MPI support"), "{err}");
        assert!(err.contains("--features mpi"), "{err}");
        assert!(err.contains("docs/cluster.md"), "{err}");
        assert!(!out.exists(), "nothing may be written");
    }
}

#[cfg(feature = "mpi")]
mod with_mpi {
    use super::*;
    use std::path::Path;
    use std::process::{Child, Command, Output, Stdio};
    use std::time::{Duration, Instant};

    fn mpirun_command(ranks: usize, args: &[&str]) -> Command {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "--oversubscribe", "-n"])
            .arg(ranks.to_string())
            .arg(env!("CARGO_BIN_EXE_atta"))
            .args(args);
        c
    }

    fn no_mpirun(e: std::io::Error) -> ! {
        panic!(
            "cannot start mpirun ({e}); the `mpi` feature's tests need Open MPI: \
             apt-get install openmpi-bin libopenmpi-dev (see docs/cluster.md)"
        )
    }

    /// `mpirun -n ranks atta args…`.
    fn mpirun(ranks: usize, args: &[&str]) -> Output {
        mpirun_command(ranks, args)
            .output()
            .unwrap_or_else(|e| no_mpirun(e))
    }

    /// Runs and asserts success; returns stdout.
    fn mpirun_ok(ranks: usize, args: &[&str]) -> String {
        let o = mpirun(ranks, args);
        assert!(
            o.status.success(),
            "mpirun -n {ranks} atta {args:?} failed: {}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    fn evolve_args<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
        let mut a = vec![
            "evolve",
            "--behaviour",
            "dropper",
            "--seed",
            "7",
            "--population",
            "20",
            "--generations",
            "4",
            "--threads",
            "1",
            "--out",
            s(out),
        ];
        a.extend_from_slice(extra);
        a
    }

    /// The `threads` column of a run's timing.csv (total threads over all ranks).
    fn threads_logged(run: &Path) -> Vec<String> {
        std::fs::read_to_string(run.join("timing.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().to_string())
            .collect()
    }

    #[test]
    fn one_two_and_three_ranks_give_the_single_process_run_folder_byte_for_byte() {
        let d = tempfile::tempdir().unwrap();
        let single = d.path().join("single");
        ok(&evolve_args(&single, &[]));
        for ranks in [1, 2, 3] {
            let out = d.path().join(format!("ranks-{ranks}"));
            let stdout = mpirun_ok(ranks, &evolve_args(&out, &["--mpi"]));
            assert_same_tree(&single, &out, &["timing.csv"]);
            // Only rank 0 prints, and every rank evaluated (1 thread each).
            assert_eq!(stdout.lines().count(), 1, "{stdout}");
            assert!(
                stdout.starts_with("dropper run 1: 4 generations"),
                "{stdout}"
            );
            assert_eq!(threads_logged(&out), vec![ranks.to_string(); 4]);
        }
    }

    #[test]
    fn a_study_over_three_ranks_equals_the_single_process_study() {
        let d = tempfile::tempdir().unwrap();
        let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
        let args = |out: &Path| {
            vec![
                "reproduce".to_string(),
                "--config".into(),
                s(&cfg).into(),
                "--runs".into(),
                "3".into(),
                "--seed".into(),
                "11".into(),
                "--threads".into(),
                "1".into(),
                "--out".into(),
                s(out).into(),
            ]
        };
        let (a, b) = (d.path().join("single"), d.path().join("mpi"));
        let single: Vec<String> = args(&a);
        ok(&single.iter().map(String::as_str).collect::<Vec<_>>());
        let mut m = args(&b);
        m.push("--mpi".into());
        let stdout = mpirun_ok(3, &m.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(stdout.contains("study of 9 runs done"), "{stdout}");
        assert_same_tree(&a, &b, &["timing.csv"]);
        let run = b.join("evolution/collector/run-2");
        assert_eq!(threads_logged(&run), vec!["3"; 3]);
    }

    #[test]
    fn a_coevolution_study_over_two_ranks_equals_the_single_process_study() {
        let d = tempfile::tempdir().unwrap();
        let text = format!(
            "{}\n[coevolution]\nenabled = true\neval_time = 20.0\n",
            tiny_config(2, 20.0)
        );
        let cfg = config_file(d.path(), "coevolution.toml", &text);
        let args = |out: &Path| {
            vec![
                "reproduce".to_string(),
                "--config".into(),
                s(&cfg).into(),
                "--runs".into(),
                "2".into(),
                "--threads".into(),
                "1".into(),
                "--out".into(),
                s(out).into(),
            ]
        };
        let (a, b) = (d.path().join("single"), d.path().join("mpi"));
        ok(&args(&a).iter().map(String::as_str).collect::<Vec<_>>());
        let mut m = args(&b);
        m.push("--mpi".into());
        let stdout = mpirun_ok(2, &m.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(stdout.contains("study of 10 runs done"), "{stdout}");
        assert_same_tree(&a, &b, &["timing.csv"]);
        // The pairs were evaluated over both ranks.
        let run = b.join("evolution/coevolved-collector/run-2");
        assert_eq!(threads_logged(&run), vec!["2"; 2]);
        // A budget study with coevolution runs, over two ranks: the single-process study.
        let budget =
            |out: &Path| crate::coevolution::coevolution_budget(&cfg, out, &["--threads", "1"]);
        let (a, b) = (d.path().join("budget-single"), d.path().join("budget-mpi"));
        ok(&budget(&a).iter().map(String::as_str).collect::<Vec<_>>());
        let mut m = budget(&b);
        m.push("--mpi".into());
        mpirun_ok(2, &m.iter().map(String::as_str).collect::<Vec<_>>());
        assert_same_tree(&a, &b, &["timing.csv"]);
        assert!(b
            .join("evolution/coevolved-dropper/run-2/generations.csv")
            .is_file());
    }

    #[test]
    fn a_sweep_over_two_ranks_equals_the_single_process_sweep() {
        let d = tempfile::tempdir().unwrap();
        let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
        // Two cells with different fitness functions (grasp reach), each in two
        // populations (same fitness functions, other EA): four cells, two function sets.
        let args = |out: &Path| {
            vec![
                "sweep".to_string(),
                "--config".into(),
                s(&cfg).into(),
                "--runs".into(),
                "2".into(),
                "--seed".into(),
                "11".into(),
                "--threads".into(),
                "1".into(),
                "--set".into(),
                "robot.grasp_reach=0.02,0.05".into(),
                "--set".into(),
                "evolution.population=6,8".into(),
                "--out".into(),
                s(out).into(),
            ]
        };
        let (a, b) = (d.path().join("single"), d.path().join("mpi"));
        let single: Vec<String> = args(&a);
        ok(&single.iter().map(String::as_str).collect::<Vec<_>>());
        let mut m = args(&b);
        m.push("--mpi".into());
        let stdout = mpirun_ok(2, &m.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(stdout.contains("sweep of 4 cells done"), "{stdout}");
        assert_same_tree(&a, &b, &["timing.csv"]);
        // The workers evaluated the last cell's runs too.
        let run = b.join("cells/04-grasp_reach=0.05+population=8/evolution/generalist/run-1");
        assert_eq!(threads_logged(&run), vec!["2"; 3]);
    }

    #[test]
    fn a_budget_study_over_two_ranks_equals_the_single_process_study() {
        let d = tempfile::tempdir().unwrap();
        let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
        let args = |out: &Path, extra: &[&str]| -> Vec<String> {
            let base = [
                "budget",
                "--config",
                s(&cfg),
                "--budgets",
                "12,24",
                "--runs",
                "2",
                "--seed",
                "4",
                "--threads",
                "1",
                "--out",
                s(out),
            ];
            base.iter().chain(extra).map(|x| x.to_string()).collect()
        };
        fn refs(v: &[String]) -> Vec<&str> {
            v.iter().map(String::as_str).collect()
        }
        let (a, b) = (d.path().join("single"), d.path().join("mpi"));
        ok(&refs(&args(&a, &[])));
        let stdout = mpirun_ok(2, &refs(&args(&b, &["--mpi"])));
        assert!(
            stdout.contains("budget study of 2 budgets done"),
            "{stdout}"
        );
        assert_same_tree(&a, &b, &["timing.csv"]);
        // Both accountings (the default): the dropper evolves to the sim-seconds share of
        // the largest budget, 24 × 30 s / 2 = 360 s of 20 s episodes = 18 evaluations, i.e.
        // 3 generations of 6, every one spread over both ranks.
        assert_eq!(
            threads_logged(&b.join("evolution/dropper/run-2")),
            vec!["2"; 3]
        );
        // Independent cells too (runs of one behaviour and length advance in lockstep).
        let (c, e) = (d.path().join("single-ind"), d.path().join("mpi-ind"));
        ok(&refs(&args(&c, &["--independent"])));
        mpirun_ok(2, &refs(&args(&e, &["--independent", "--mpi"])));
        assert_same_tree(&c, &e, &["timing.csv"]);
    }

    /// Pids of this test's atta processes whose MPI rank is `rank` (`marker` is an argument
    /// only they have).
    fn pids_of_rank(marker: &str, rank: usize) -> Vec<u32> {
        let want = format!("OMPI_COMM_WORLD_RANK={rank}");
        let mut out = Vec::new();
        for e in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            let (Ok(cmd), Ok(env)) = (
                std::fs::read(e.path().join("cmdline")),
                std::fs::read(e.path().join("environ")),
            ) else {
                continue;
            };
            let has = |bytes: &[u8], s: &str| bytes.split(|&b| b == 0).any(|w| w == s.as_bytes());
            if has(&cmd, marker) && has(&env, &want) && !has(&cmd, "mpirun") {
                out.push(pid);
            }
        }
        out
    }

    fn next_generation(run: &Path) -> usize {
        std::fs::read_to_string(run.join("checkpoint.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["next_generation"].as_u64())
            .unwrap_or(0) as usize
    }

    fn wait_with_deadline(child: &mut Child, what: &str) -> std::process::ExitStatus {
        let deadline = Instant::now() + Duration::from_secs(120);
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                return status;
            }
            assert!(Instant::now() < deadline, "{what} did not end");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    #[test]
    fn a_killed_worker_stops_the_job_and_resume_finishes_it_identically() {
        let d = tempfile::tempdir().unwrap();
        let (run, clean) = (d.path().join("killed"), d.path().join("clean"));
        let args = |out: &Path, extra: &[&str]| {
            let mut a: Vec<String> = [
                "evolve",
                "--behaviour",
                "generalist",
                "--seed",
                "5",
                "--population",
                "40",
                "--generations",
                "100",
                "--threads",
                "1",
                "--out",
                s(out),
                "--mpi",
            ]
            .map(String::from)
            .to_vec();
            a.extend(extra.iter().map(|e| e.to_string()));
            a
        };
        let a = args(&run, &[]);
        let mut child = mpirun_command(2, &a.iter().map(String::as_str).collect::<Vec<_>>())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| no_mpirun(e));
        // Kill rank 1 with SIGKILL once two generations are checkpointed.
        let deadline = Instant::now() + Duration::from_secs(60);
        while next_generation(&run) < 2 {
            assert!(Instant::now() < deadline, "the MPI run did not start");
            assert!(
                child.try_wait().unwrap().is_none(),
                "the MPI run ended early"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        let worker = pids_of_rank(s(&run), 1);
        assert_eq!(worker.len(), 1, "rank 1 not found: {worker:?}");
        let killed = Command::new("kill")
            .args(["-9", &worker[0].to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let status = wait_with_deadline(&mut child, "the job with a dead rank");
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!status.success(), "a job with a dead rank must fail");
        assert!(
            stderr.contains("process rank 1") && stderr.contains("signal 9"),
            "mpirun should name the dead rank: {stderr}"
        );
        let done = next_generation(&run);
        assert!((2..100).contains(&done), "killed after {done} generations");
        // Every result file belongs to a finished generation; resume completes the run.
        let resumed = mpirun_ok(
            2,
            &args(&run, &["--resume"])
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
        );
        assert!(
            resumed.contains(&format!("({} evaluated now)", 100 - done)),
            "{resumed}"
        );
        let c = args(&clean, &[]);
        ok(&c[..c.len() - 1]
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>());
        assert_same_tree(&run, &clean, &["timing.csv"]);
    }

    #[test]
    fn a_rank_with_another_configuration_is_refused_and_named() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("run");
        let atta = env!("CARGO_BIN_EXE_atta");
        // MPMD: rank 0 and rank 1 get different populations.
        let mine = evolve_args(&out, &["--mpi"]);
        let mut other = mine.clone();
        assert_eq!(other[5..7], ["--population", "20"]);
        other[6] = "30";
        let o = Command::new("mpirun")
            .args(["--allow-run-as-root", "--oversubscribe", "-n", "1", atta])
            .args(&mine)
            .args([":", "-n", "1", atta])
            .args(&other)
            .output()
            .unwrap_or_else(|e| no_mpirun(e));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            stderr.contains("error: evaluation worker 1 failed: loaded a different configuration"),
            "{stderr}"
        );
        assert!(!out.exists(), "nothing may be written");
    }
}
