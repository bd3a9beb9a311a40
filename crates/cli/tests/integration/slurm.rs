//! The documented Slurm job scripts (`scripts/slurm/*.sbatch`, shown in docs/cluster.md)
//! under a real Slurm: the test starts a single-node cluster on this machine with
//! `scripts/slurm-local.sh` (munged, slurmctld, slurmd as background processes, a
//! generated slurm.conf for this host), submits the scripts with `sbatch --wait` (the MPI
//! jobs, and a sweep and a budget study as job arrays followed by `--merge`), compares
//! their folders byte for byte with single-process runs, and stops the daemons. It needs
//! Debian's slurmctld, slurmd, slurm-client and munge (`.ci/run` installs them) and the
//! `mpi` feature (`cargo test --release --features mpi --test slurm`); it fails, never
//! skips, when Slurm cannot start.

use crate::common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One local cluster at a time (its daemons listen on fixed ports): held by the
/// [`Cluster`] of the test running.
static ONE_CLUSTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A running local cluster; stopped when dropped (also when a test fails).
struct Cluster {
    dir: PathBuf,
    conf: String,
    _one: std::sync::MutexGuard<'static, ()>,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let one = ONE_CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
        let o = Command::new("bash")
            .arg(repo().join("scripts/slurm-local.sh"))
            .arg("start")
            .arg(dir)
            .output()
            .unwrap_or_else(|e| panic!("cannot run scripts/slurm-local.sh: {e}"));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "the local Slurm cluster did not start (apt-get install slurmctld slurmd slurm-client munge):\n{stdout}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let conf = stdout
            .lines()
            .find_map(|l| l.strip_prefix("export SLURM_CONF="))
            .expect("slurm-local.sh prints SLURM_CONF")
            .to_string();
        Cluster {
            dir: dir.to_path_buf(),
            conf,
            _one: one,
        }
    }

    /// `sbatch --wait [options] SCRIPT args…` in `cwd`, with `ATTA` set to this build's
    /// binary; asserts the job succeeded and returns its log.
    fn sbatch(&self, cwd: &Path, options: &[&str], script: &str, args: &[&str]) -> String {
        self.sbatch_logged(cwd, options, script, args, "job.log")
    }

    /// [`Cluster::sbatch`] with the log file named `log` (`%a`: the array task), whose
    /// text is returned (all the array tasks' logs, for `%a`).
    fn sbatch_logged(
        &self,
        cwd: &Path,
        options: &[&str],
        script: &str,
        args: &[&str],
        log: &str,
    ) -> String {
        let logs: Vec<PathBuf> = if log.contains("%a") {
            (1..=16)
                .map(|i| cwd.join(log.replace("%a", &i.to_string())))
                .collect()
        } else {
            vec![cwd.join(log)]
        };
        let log = cwd.join(log);
        let mut child = Command::new("sbatch")
            .current_dir(cwd)
            .env("SLURM_CONF", &self.conf)
            .env("ATTA", env!("CARGO_BIN_EXE_atta"))
            .arg("--wait")
            .arg(format!("--output={}", log.display()))
            .args(options)
            .arg(repo().join("scripts/slurm").join(script))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("sbatch starts");
        let deadline = Instant::now() + Duration::from_secs(300);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = Command::new("scancel")
                    .env("SLURM_CONF", &self.conf)
                    .arg("--user=root")
                    .status();
                panic!("{script} did not finish within 300 s");
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        let out = child.wait_with_output().unwrap();
        let text: String = logs
            .iter()
            .map(|l| std::fs::read_to_string(l).unwrap_or_default())
            .collect();
        assert!(
            status.success(),
            "sbatch {script} failed ({status}): {}{}\njob log:\n{text}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        text
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(repo().join("scripts/slurm-local.sh"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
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

/// The local cluster has one node with the machine's CPUs; two tasks of one CPU each
/// give two MPI ranks.
const TWO_RANKS: [&str; 4] = [
    "--nodes=1",
    "--ntasks=2",
    "--ntasks-per-node=2",
    "--cpus-per-task=1",
];

#[test]
fn the_documented_job_scripts_run_under_slurm_and_equal_single_process_runs() {
    let d = tempfile::tempdir().unwrap();
    let cluster = Cluster::start(&d.path().join("cluster"));

    // One MPI evolution run (evolve.sbatch) against the same run in one process.
    let run_flags = [
        "--behaviour",
        "dropper",
        "--seed",
        "7",
        "--population",
        "20",
        "--generations",
        "4",
    ];
    let single = d.path().join("single-run");
    let mut args = vec!["evolve", "--threads", "1", "--out", s(&single)];
    args.extend_from_slice(&run_flags);
    ok(&args);
    let slurm_run = d.path().join("slurm-run");
    let mut job_args = vec![s(&slurm_run)];
    job_args.extend_from_slice(&run_flags);
    let log = cluster.sbatch(d.path(), &TWO_RANKS, "evolve.sbatch", &job_args);
    assert!(log.contains("dropper run 1: 4 generations"), "{log}");
    assert_same_tree(&single, &slurm_run, &["timing.csv"]);
    assert_eq!(
        threads_logged(&slurm_run),
        vec!["2"; 4],
        "two ranks evaluated"
    );

    // A small study (reproduce.sbatch) against the same study in one process.
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    let study_flags = ["--config", s(&cfg), "--runs", "2", "--seed", "11"];
    let single = d.path().join("single-study");
    let mut args = vec!["reproduce", "--threads", "1", "--out", s(&single)];
    args.extend_from_slice(&study_flags);
    ok(&args);
    let slurm_study = d.path().join("slurm-study");
    let mut job_args = vec![s(&slurm_study)];
    job_args.extend_from_slice(&study_flags);
    let log = cluster.sbatch(d.path(), &TWO_RANKS, "reproduce.sbatch", &job_args);
    assert!(log.contains("study of 6 runs done"), "{log}");
    assert_same_tree(&single, &slurm_study, &["timing.csv"]);
    assert_eq!(
        threads_logged(&slurm_study.join("evolution/generalist/run-2")),
        vec!["2"; 3]
    );
}

#[test]
fn a_sweep_and_a_budget_study_as_job_arrays_merge_into_the_single_process_folders() {
    let d = tempfile::tempdir().unwrap();
    let cluster = Cluster::start(&d.path().join("cluster"));
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 30.0));
    // One CPU per task: the two tasks run at the same time on the 2-CPU node.
    let array = |n: &str| [format!("--array=1-{n}"), "--cpus-per-task=1".into()];

    // A sweep of 3 cells: three array tasks into one folder, then --merge.
    let sweep = [
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--seed",
        "11",
        "--set",
        "robot.grasp_reach=0.02,0.035,0.05",
    ];
    let single = d.path().join("single-sweep");
    let mut args = vec!["sweep", "--threads", "1", "--out", s(&single)];
    args.extend_from_slice(&sweep);
    ok(&args);
    let slurm = d.path().join("slurm-sweep");
    let mut job_args = vec!["sweep", s(&slurm)];
    job_args.extend_from_slice(&sweep);
    let opts = array("3");
    let opts: Vec<&str> = opts.iter().map(String::as_str).collect();
    let log = cluster.sbatch_logged(d.path(), &opts, "array.sbatch", &job_args, "sweep-%a.log");
    for c in 1..=3 {
        assert!(
            log.contains(&format!("sweep cell(s) {c} of 3 done")),
            "{log}"
        );
    }
    let mut merge = vec!["sweep", "--out", s(&slurm), "--merge"];
    merge.extend_from_slice(&sweep);
    assert!(ok(&merge).contains("sweep of 3 cells merged"));
    assert_same_tree(&single, &slurm, &["timing.csv"]);

    // A budget study: one array task per evolutionary run (6), then --merge.
    let budget = [
        "--config",
        s(&cfg),
        "--runs",
        "2",
        "--seed",
        "5",
        "--budgets",
        "12,24",
    ];
    let single = d.path().join("single-budget");
    let mut args = vec!["budget", "--threads", "1", "--out", s(&single)];
    args.extend_from_slice(&budget);
    ok(&args);
    let slurm = d.path().join("slurm-budget");
    let mut job_args = vec!["budget", s(&slurm)];
    job_args.extend_from_slice(&budget);
    let opts = array("6");
    let opts: Vec<&str> = opts.iter().map(String::as_str).collect();
    let log = cluster.sbatch_logged(d.path(), &opts, "array.sbatch", &job_args, "budget-%a.log");
    assert_eq!(log.matches("budget run(s) ").count(), 6, "{log}");
    let mut merge = vec!["budget", "--threads", "1", "--out", s(&slurm), "--merge"];
    merge.extend_from_slice(&budget);
    assert!(ok(&merge).contains("budget study of 2 budgets done"));
    assert_same_tree(&single, &slurm, &["timing.csv"]);
}

#[test]
fn the_job_scripts_in_the_docs_are_the_tested_ones() {
    let doc = std::fs::read_to_string(repo().join("docs/cluster.md")).unwrap();
    for script in ["evolve.sbatch", "reproduce.sbatch", "array.sbatch"] {
        let text = std::fs::read_to_string(repo().join("scripts/slurm").join(script)).unwrap();
        assert!(
            doc.contains(text.trim_end()),
            "docs/cluster.md must show scripts/slurm/{script} verbatim"
        );
    }
}
