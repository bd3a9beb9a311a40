//! What a hostile but realistic user tries on run and study folders, and what atta must do:
//! `--force` through a symbolic link, from inside the folder, or while job-array tasks
//! write inside it; edited sweep and team-size cells; a changed or deleted
//! `checkpoint.json`; too long arrays in a configuration file; full or closed standard
//! output; inputs without a limit; resume hints; messages that name the real cause.
//! (docs/folders.md states the rules.)

use crate::common::*;

use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `args`, which must fail; a process still running after a generous guard (it
/// would run without bound) is killed and reported.
fn fails_without_hanging(args: &[&str]) -> String {
    let mut child = atta()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("atta {args:?} was still running after 120 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success(), "atta {args:?} should fail");
    stderr(&o)
}

/// Whether a file named `name` exists below `dir` (a folder being written: entries may
/// vanish while it is walked).
fn has_file(dir: &Path, name: &str) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|e| {
        let p = e.path();
        e.file_name() == name || (p.is_dir() && has_file(&p, name))
    })
}

/// Waits until a file named `name` exists below `dir`.
fn wait_for(dir: &Path, name: &str) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while Instant::now() < deadline {
        if has_file(dir, name) {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("no {name} below {} after 120 s", dir.display());
}

fn spawn(args: &[&str], dir: Option<&Path>) -> Child {
    let mut c = atta();
    c.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    if let Some(d) = dir {
        c.current_dir(d);
    }
    c.spawn().unwrap()
}

fn signal(child: &Child, sig: &str) {
    let sent = std::process::Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn force_replaces_the_folder_a_link_points_to_and_refuses_the_working_directory() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let real = d.path().join("real");
    ok(&evolve_args(&cfg, &real, &["--seed", "1"]));
    let link = d.path().join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    // Through the link: the folder it points to is replaced, the link kept.
    ok(&evolve_args(&cfg, &link, &["--seed", "2", "--force"]));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(read(&real.join("manifest.json")).contains("\"seed\": 2"));
    let beside: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(beside.is_empty(), "left beside: {beside:?}");
    // `--out .` from inside the run folder: refused, nothing deleted.
    let o = atta()
        .current_dir(&real)
        .args(evolve_args(
            &cfg,
            Path::new("."),
            &["--seed", "3", "--force"],
        ))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("working directory"), "{}", stderr(&o));
    assert!(read(&real.join("manifest.json")).contains("\"seed\": 2"));
    assert!(real.join("checkpoint.json").is_file());
}

#[test]
fn force_refuses_a_study_while_a_job_array_task_writes_inside_it() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(2, 5.0));
    let study = d.path().join("budget");
    // One task of a budget job array: a long run (cell 1) inside the study folder.
    let task = [
        "budget",
        "--config",
        s(&cfg),
        "--runs",
        "1",
        "--budgets",
        "60000",
        "--threads",
        "1",
        "--out",
        s(&study),
        "--cells",
        "1",
    ];
    let mut child = spawn(&task, None);
    wait_for(&study, "checkpoint.json");
    let err = fails(&evolve_args(&cfg, &study, &["--force"]));
    let still_running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(still_running, "the task ended before --force was tried");
    assert!(err.contains("in use") && err.contains("job-array"), "{err}");
    assert!(study.join("budget.json").is_file());
    // Once no task runs, --force replaces it.
    ok(&evolve_args(&cfg, &study, &["--force"]));
    assert!(!study.join("budget.json").exists());
}

/// Changes the score of the first data row of a scores CSV (team,trial,score,…).
fn edit_first_score(p: &Path) {
    let text = read(p);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cols: Vec<String> = lines[1].split(',').map(String::from).collect();
    cols[2] = "99".into();
    lines[1] = cols.join(",");
    let edited = lines.join("\n") + "\n";
    assert_ne!(edited, text);
    std::fs::write(p, edited).unwrap();
}

#[test]
fn an_edited_sweep_cell_is_never_merged_and_is_recomputed_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(1, 5.0));
    let out = d.path().join("sweep");
    let args = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = sweep_args(&cfg, &out, &["--threads", "1"])
            .iter()
            .map(|a| a.to_string())
            .collect();
        v.extend(extra.iter().map(|a| a.to_string()));
        v
    };
    let run = |extra: &[&str]| ok(&args(extra).iter().map(String::as_str).collect::<Vec<_>>());
    run(&["--cells", "1-2"]);
    run(&["--merge"]);
    let good = read(&out.join("sweep.csv"));
    let cell = out.join("cells/01-grasp_reach=0.02");
    let scores = cell.join("posteval/scores.csv");
    let original = read(&scores);
    assert!(cell.join("posteval.json").is_file());
    edit_first_score(&scores);
    let a = args(&["--merge"]);
    let err = fails(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        err.contains("01-grasp_reach=0.02") && err.contains("posteval.json"),
        "{err}"
    );
    // Resumed: the cell's post-evaluation is computed again, and said.
    let o = atta()
        .args(args(&["--cells", "1", "--resume"]))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("computing its post-evaluation again"),
        "{}",
        stderr(&o)
    );
    assert_eq!(read(&scores), original);
    run(&["--merge"]);
    assert_eq!(read(&out.join("sweep.csv")), good);
    // A sweep folder is an atta folder for --force.
    ok(&evolve_args(
        &config_file(d.path(), "t.toml", TINY),
        &out,
        &["--force"],
    ));
}

#[test]
fn an_edited_team_size_cell_is_scored_again_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(1, 5.0));
    let study = d.path().join("study");
    reproduce_tiny(&cfg, &study, "4", &["--threads", "1"]);
    let out = d.path().join("sizes");
    let args = |extra: &[&'static str]| -> Vec<String> {
        let mut v = vec![
            "team-size",
            "--study",
            s(&study),
            "--out",
            s(&out),
            "--sizes",
            "2",
            "--arena",
            "fixed",
        ];
        v.extend_from_slice(extra);
        v.iter().map(|a| a.to_string()).collect()
    };
    let o = atta().args(args(&[])).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let table = read(&out.join("team_size.csv"));
    let cell = out.join("cells/fixed-n2-run1.csv");
    let original = read(&cell);
    assert!(out.join("cells/fixed-n2-run1.json").is_file());
    edit_first_score(&cell);
    let o = atta().args(args(&["--resume"])).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("scoring the cell again"),
        "{}",
        stderr(&o)
    );
    assert_eq!(read(&cell), original);
    assert_eq!(read(&out.join("team_size.csv")), table);
}

/// A copy of run folder `from` at `to`.
fn copy_run(from: &Path, to: &Path) {
    for (rel, bytes) in tree(from, &[]) {
        let p = to.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

#[test]
fn a_changed_or_deleted_checkpoint_or_last_genome_is_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let clean = d.path().join("clean");
    ok(&evolve_args(&cfg, &clean, &[]));
    // A fitness changed, still valid JSON.
    let r = d.path().join("fitness");
    copy_run(&clean, &r);
    let text = read(&r.join("checkpoint.json"));
    let at = text.find("\"fitness\": ").unwrap() + "\"fitness\": ".len();
    let end = at + text[at..].find([',', '\n']).unwrap();
    let value: f64 = text[at..end].trim().parse().unwrap();
    let edited = format!("{}{:?}{}", &text[..at], value + 1.0, &text[end..]);
    std::fs::write(r.join("checkpoint.json"), edited).unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume", "--generations", "4"]));
    assert!(
        err.contains("checkpoint.json") && err.contains("a value was changed"),
        "{err}"
    );
    // Deleted: refused, naming it; the committed genomes stay.
    let r = d.path().join("deleted");
    copy_run(&clean, &r);
    std::fs::remove_file(r.join("checkpoint.json")).unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(
        err.contains("checkpoint.json") && err.contains("missing"),
        "{err}"
    );
    assert!(r.join("best/gen-0002.genome").is_file());
    // The last best genome replaced by another valid one: named by its file.
    let r = d.path().join("genome");
    copy_run(&clean, &r);
    std::fs::copy(
        r.join("best/gen-0001.genome"),
        r.join("best/gen-0002.genome"),
    )
    .unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(err.contains("gen-0002.genome"), "{err}");
}

#[test]
fn too_long_fixed_length_arrays_are_refused_naming_key_and_line() {
    let d = tempfile::tempdir().unwrap();
    for (name, text, key, found, takes) in [
        (
            "codes",
            "[world]\narea_codes = [0.2, 0.4, 0.6, 0.8, 0.9]\n",
            "world.area_codes",
            5,
            4,
        ),
        (
            "ir",
            "[sensors]\nir_angles_deg = [-65.5, -38.0, -20.0, -3.0, 14.3, 34.0, 65.3, 80.0]\n",
            "sensors.ir_angles_deg",
            8,
            7,
        ),
        (
            "light",
            "[world]\nlights = [[-0.1, 0.5, 7.0], [-0.1, 2.0]]\n",
            "world.lights[0]",
            3,
            2,
        ),
    ] {
        let cfg = config_file(d.path(), &format!("{name}.toml"), text);
        let err = fails(&evolve_args(
            &cfg,
            &d.path().join(name),
            &["--generations", "0"],
        ));
        assert!(
            err.contains(key)
                && err.contains("line 2")
                && err.contains(&format!("has {found} values; it takes {takes}")),
            "{name}: {err}"
        );
        assert!(!d.path().join(name).exists());
    }
}

/// Runs `args` with standard output on /dev/full, then `again` with standard output a
/// pipe whose reader is already gone: the first is an error message (exit 1), the second
/// ends quietly (exit 141), neither panics.
fn full_then_closed(args: &[&str], again: &[&str], dir: &Path) {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = atta()
        .args(args)
        .current_dir(dir)
        .stdout(full)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?} on /dev/full: {err}");
    assert!(
        err.contains("cannot write to standard output") && !err.contains("panicked"),
        "{args:?}: {err}"
    );
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = atta()
        .args(again)
        .current_dir(dir)
        .stdout(writer)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(141),
        "{again:?} on a closed pipe: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("error"),
        "{again:?}: {err}"
    );
}

#[test]
fn every_printing_command_ends_cleanly_on_full_or_closed_standard_output() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let cfg = config_file(dir, "tiny.toml", &tiny_config(1, 5.0));
    let c = s(&cfg);
    full_then_closed(&["config"], &["config"], dir);
    let st = ["reproduce", "--config", c, "--runs", "2", "--threads", "1"];
    let study_args = [&st[..], &["--out", "st"]].concat();
    let resumed = [&study_args[..], &["--resume"]].concat();
    full_then_closed(&study_args, &resumed, dir);
    assert!(dir.join("st/summary.json").is_file());
    let ev = evolve_args(&cfg, Path::new("run"), &[]);
    let ev_again = evolve_args(&cfg, Path::new("run"), &["--resume"]);
    full_then_closed(&ev, &ev_again, dir);
    let genome = "st/evolution/dropper/run-1/best/gen-0000.genome";
    let eval = ["evaluate", "--genome", genome, "--trials", "1"];
    full_then_closed(&eval, &eval, dir);
    let post = ["posteval", "--study", "st", "--force", "--threads", "1"];
    full_then_closed(&post, &post, dir);
    let team = ["team", "--study", "st", "--team", "G1x2", "--trials", "1"];
    full_then_closed(&team, &team, dir);
    let sizes = [
        "team-size",
        "--study",
        "st",
        "--out",
        "ts",
        "--sizes",
        "2",
        "--arena",
        "fixed",
    ];
    let sizes_again = [&sizes[..], &["--resume"]].concat();
    full_then_closed(&sizes, &sizes_again, dir);
    let replay = ["replay", "--genome", genome, "--out", "p.html", "--force"];
    full_then_closed(&replay, &replay, dir);
    let heat = [
        "heatmap", "--study", "st", "--team", "G1x2", "--out", "h.png", "--force",
    ];
    full_then_closed(&heat, &heat, dir);
    let sweep = [
        "sweep",
        "--config",
        c,
        "--runs",
        "2",
        "--threads",
        "1",
        "--set",
        "robot.grasp_reach=0.02",
        "--out",
        "sw",
    ];
    let sweep_again = [&sweep[..], &["--resume"]].concat();
    full_then_closed(&sweep, &sweep_again, dir);
    let budget = [
        "budget",
        "--config",
        c,
        "--runs",
        "2",
        "--threads",
        "1",
        "--budgets",
        "12",
        "--out",
        "bu",
    ];
    let budget_again = [&budget[..], &["--resume"]].concat();
    full_then_closed(&budget, &budget_again, dir);
    let bench = ["bench", "--episodes", "1", "--config", c];
    full_then_closed(&bench, &bench, dir);
}

#[test]
fn inputs_without_a_natural_bound_are_refused_before_any_work() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x");
    // A configuration file without end.
    let err = fails_without_hanging(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        "/dev/zero",
        "--out",
        s(&out),
    ]);
    assert!(
        err.contains("/dev/zero") && err.contains("larger than"),
        "{err}"
    );
    // A grid of 2000 × 2000 cells.
    let values = |scale: f64| -> String {
        (1..=2000)
            .map(|i| format!("{:?}", i as f64 * scale))
            .collect::<Vec<_>>()
            .join(",")
    };
    let a = format!("robot.grasp_reach={}", values(1e-5));
    let b = format!("world.slide_accel={}", values(1e-3));
    let err = fails_without_hanging(&["sweep", "--set", &a, "--set", &b, "--out", s(&out)]);
    assert!(
        err.contains("4000000 cells") && err.contains("at most"),
        "{err}"
    );
    // 1001 lights.
    let lights: Vec<String> = (0..1001)
        .map(|i| format!("[-0.1, {:?}]", 0.001 * i as f64))
        .collect();
    let cfg = config_file(
        d.path(),
        "lights.toml",
        &format!("[world]\nlights = [{}]\n", lights.join(", ")),
    );
    let err = fails_without_hanging(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
    ]);
    assert!(
        err.contains("world.lights") && err.contains("at most 1000"),
        "{err}"
    );
    // Trials, bench seconds, video speed.
    let tiny = config_file(d.path(), "tiny.toml", TINY);
    ok(&evolve_args(&tiny, &out, &[]));
    let genome = out.join("best/gen-0002.genome");
    let err = fails_without_hanging(&["evaluate", "--genome", s(&genome), "--trials", "100001"]);
    assert!(
        err.contains("--trials 100001") && err.contains("100000"),
        "{err}"
    );
    for secs in ["inf", "NaN", "0"] {
        let err = fails_without_hanging(&["bench", "--seconds", secs]);
        assert!(err.contains("--seconds"), "{secs}: {err}");
    }
    let gif = d.path().join("v.gif");
    let err = fails_without_hanging(&[
        "replay",
        "--genome",
        s(&genome),
        "--gif",
        s(&gif),
        "--video-speed",
        "0.001",
    ]);
    assert!(err.contains("video speed"), "{err}");
    assert!(!gif.exists());
}

#[test]
fn interrupted_studies_print_a_command_that_continues_them() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(400, 5.0));
    // budget with --out.
    let out = d.path().join("bu");
    let child = spawn(
        &[
            "budget",
            "--config",
            s(&cfg),
            "--runs",
            "1",
            "--budgets",
            "60000",
            "--threads",
            "1",
            "--out",
            s(&out),
        ],
        None,
    );
    wait_for(&out, "checkpoint.json");
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = stderr(&o);
    let hint = err
        .lines()
        .find_map(|l| l.strip_prefix("interrupted; continue with: "))
        .unwrap_or_else(|| panic!("no hint: {err}"));
    assert!(
        hint.starts_with("atta budget ") && hint.ends_with(" --resume"),
        "{hint}"
    );
    // sweep.
    let out = d.path().join("sw");
    let child = spawn(
        &[
            "sweep",
            "--config",
            s(&cfg),
            "--runs",
            "1",
            "--threads",
            "1",
            "--set",
            "robot.grasp_reach=0.02",
            "--out",
            s(&out),
        ],
        None,
    );
    wait_for(&out, "checkpoint.json");
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let err = stderr(&o);
    let hint = err
        .lines()
        .find_map(|l| l.strip_prefix("interrupted; continue with: "))
        .unwrap_or_else(|| panic!("no hint: {err}"));
    assert!(
        hint.starts_with("atta sweep ") && hint.ends_with(" --resume"),
        "{hint}"
    );
    // reproduce without --out: the hint names the folder it chose.
    let child = spawn(
        &[
            "reproduce",
            "--config",
            s(&cfg),
            "--runs",
            "1",
            "--threads",
            "1",
        ],
        Some(d.path()),
    );
    wait_for(&d.path().join("results"), "checkpoint.json");
    signal(&child, "-TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143));
    let err = stderr(&o);
    let hint = err
        .lines()
        .find_map(|l| l.strip_prefix("interrupted; continue with: "))
        .unwrap_or_else(|| panic!("no hint: {err}"))
        .to_string();
    assert!(
        hint.starts_with("atta reproduce --out results/") && hint.ends_with(" --resume"),
        "{hint}"
    );
    // The hint is a command that works: its folder exists and is this study.
    let folder: PathBuf = hint
        .split(" --out ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .map(|f| d.path().join(f))
        .unwrap();
    assert!(folder.join("study.json").is_file(), "{}", folder.display());
    // --resume on a folder that does not exist says so.
    let tiny = config_file(d.path(), "t.toml", TINY);
    let o = atta()
        .args(evolve_args(&tiny, &d.path().join("typo"), &["--resume"]))
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
}

#[test]
fn messages_name_the_real_cause() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(1, 5.0));
    let st = d.path().join("st");
    let args = |out: &Path, extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "reproduce",
            "--config",
            s(&cfg),
            "--runs",
            "1",
            "--threads",
            "1",
            "--out",
        ]
        .iter()
        .map(|a| a.to_string())
        .collect();
        v.push(s(out).into());
        v.extend(extra.iter().map(|a| a.to_string()));
        v
    };
    let o = atta().args(args(&st, &[])).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // A garbled study.json is said to be garbled.
    let good = read(&st.join("study.json"));
    std::fs::write(st.join("study.json"), "{ garbled").unwrap();
    let o = atta().args(args(&st, &["--resume"])).output().unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("study.json cannot be read"),
        "{}",
        stderr(&o)
    );
    std::fs::write(st.join("study.json"), &good).unwrap();
    // A folder with a config.toml that is not a study: the missing file is named.
    let other = d.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("config.toml"), "").unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let o = atta().args(args(&other, &["--resume"])).output().unwrap();
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("no study.json") && !err.contains("no config.toml"),
        "{err}"
    );
    // posteval: a folder without study.json is refused; an edited generations.csv is
    // read around, and said.
    let err = fails(&["posteval", "--study", s(&other)]);
    assert!(err.contains("no study.json"), "{err}");
    let g = st.join("evolution/generalist/run-1/generations.csv");
    let text = read(&g);
    std::fs::write(&g, text.replacen("\n0,", "\n0,9", 1)).unwrap();
    let o = atta()
        .args(["posteval", "--study", s(&st), "--force", "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("generations.csv was changed after the run wrote it"),
        "{}",
        stderr(&o)
    );
    // Sweep tasks with other --set values: the differing key is named.
    let sw = d.path().join("sw");
    let sweep = |set: &str, cells: &str| -> Vec<String> {
        [
            "sweep",
            "--config",
            s(&cfg),
            "--runs",
            "1",
            "--threads",
            "1",
            "--set",
            set,
            "--out",
            s(&sw),
            "--cells",
            cells,
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    let o = atta()
        .args(sweep("robot.grasp_reach=0.02,0.05", "1"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = atta()
        .args(sweep("robot.grasp_reach=0.02,0.06", "2"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("axes") && err.contains("0.06"), "{err}");
    // A budget too large is blamed on --budgets.
    let err = fails(&[
        "budget",
        "--config",
        s(&cfg),
        "--budgets",
        "99999999999",
        "--out",
        s(&d.path().join("b")),
    ]);
    assert!(
        err.contains("--budgets") && !err.contains("evolution.generations"),
        "{err}"
    );
    // Runs are numbered from 1; a --set value cannot span lines.
    let tiny = config_file(d.path(), "t.toml", TINY);
    let err = fails(&evolve_args(&tiny, &d.path().join("r0"), &["--run", "0"]));
    assert!(err.contains("--run"), "{err}");
    let err = fails_without_hanging(&[
        "sweep",
        "--set",
        "robot.v_max=0.2\n[world]\nwidth = 9",
        "--out",
        s(&d.path().join("nl")),
    ]);
    assert!(
        err.contains("--set") && err.contains("is not a value"),
        "{err}"
    );
}
