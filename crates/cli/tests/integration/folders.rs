//! Run and study folders you can trust: locks, the start-up window, checked resumes of
//! damaged folders, stopping early, `--force` safety, output refusal of `replay` and
//! `heatmap`, and resumed folders keeping their configuration.

use crate::common::*;

use std::path::Path;

#[test]
fn a_folder_killed_before_its_manifest_counts_as_empty() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let clean = d.path().join("clean");
    ok(&evolve_args(&cfg, &clean, &[]));
    // The reproduction of the issue: a temp file only, then --resume.
    let w = d.path().join("w");
    std::fs::create_dir_all(&w).unwrap();
    std::fs::write(w.join(".config.toml.tmp"), "partial").unwrap();
    ok(&evolve_args(&cfg, &w, &["--resume"]));
    assert_same_tree(&w, &clean, &["timing.csv"]);
    // config.toml and the generations header written, no manifest: also empty, with or
    // without --resume.
    let v = d.path().join("v");
    std::fs::create_dir_all(&v).unwrap();
    std::fs::copy(clean.join("config.toml"), v.join("config.toml")).unwrap();
    std::fs::write(v.join("generations.csv"), "generation,best\n").unwrap();
    ok(&evolve_args(&cfg, &v, &[]));
    assert_same_tree(&v, &clean, &["timing.csv"]);
    // A study folder holding only its config.toml: a fresh study, not "config differs".
    let st = d.path().join("st");
    std::fs::create_dir_all(&st).unwrap();
    std::fs::write(st.join("config.toml"), "garbage from a killed start").unwrap();
    let scfg = config_file(d.path(), "study.toml", &tiny_config(1, 5.0));
    ok(&[
        "reproduce",
        "--config",
        s(&scfg),
        "--runs",
        "1",
        "--threads",
        "1",
        "--out",
        s(&st),
        "--resume",
    ]);
    assert!(st.join("summary.json").is_file());
    // A folder with other files and no manifest is not taken for a run.
    let other = d.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let err = fails(&evolve_args(&cfg, &other, &["--resume"]));
    assert!(
        err.contains("not an atta run folder") && err.contains("notes.txt"),
        "{err}"
    );
}

#[test]
fn a_second_writer_is_refused_naming_the_holder() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let mut child = atta()
        .args([
            "evolve",
            "--behaviour",
            "generalist",
            "--seed",
            "3",
            "--population",
            "4",
            "--generations",
            "100000",
            "--threads",
            "1",
            "--out",
            s(&out),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lock = out.join(".atta.lock");
    let holder = format!("pid {}", child.id());
    for _ in 0..10_000 {
        if std::fs::read_to_string(&lock).is_ok_and(|t| t.contains(&holder)) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let err = fails(&[
        "evolve",
        "--behaviour",
        "generalist",
        "--seed",
        "3",
        "--population",
        "4",
        "--generations",
        "100000",
        "--threads",
        "1",
        "--out",
        s(&out),
        "--resume",
    ]);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(
        !status.success(),
        "the first writer was meant to be still running"
    );
    assert!(
        err.contains("in use by another atta process") && err.contains(&holder),
        "{err}"
    );
    // The killed holder left its lock file, but the kernel released the lock: the next
    // writer gets in (here it stops at once: asking for 1 generation finishes the run or
    // finds more done already).
    let o = run(&[
        "evolve",
        "--behaviour",
        "generalist",
        "--seed",
        "3",
        "--population",
        "4",
        "--generations",
        "1",
        "--threads",
        "1",
        "--out",
        s(&out),
        "--resume",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("in use"), "{err}");
    assert!(
        o.status.success() || err.contains("more than the 1 asked for"),
        "{err}"
    );
}

#[test]
fn resume_checks_what_the_checkpoint_committed() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let clean = d.path().join("clean");
    ok(&evolve_args(&cfg, &clean, &[]));
    let copy = |name: &str| {
        let to = d.path().join(name);
        let _ = std::fs::remove_dir_all(&to);
        ok(&evolve_args(&cfg, &to, &[]));
        to
    };
    // An earlier best genome deleted or garbled: refused, naming the file.
    let r = copy("deleted");
    std::fs::remove_file(r.join("best/gen-0001.genome")).unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(err.contains("gen-0001.genome"), "{err}");
    // A primary file: not rebuildable, and the message says what to do.
    assert!(
        err.contains("cannot be rebuilt") && err.contains("restore it"),
        "{err}"
    );
    let r = copy("garbled");
    std::fs::write(r.join("best/gen-0000.genome"), "atta genome\nnot numbers\n").unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(err.contains("gen-0000.genome"), "{err}");
    // A valid genome of another generation put in its place: the seal tells.
    let r = copy("swapped");
    std::fs::copy(
        r.join("best/gen-0002.genome"),
        r.join("best/gen-0000.genome"),
    )
    .unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(
        err.contains("is not the file checkpoint.json committed"),
        "{err}"
    );
    // generations.csv edited or deleted: rebuilt from history.bin, and said.
    let r = copy("edited");
    let text = std::fs::read_to_string(r.join("generations.csv")).unwrap();
    let edited = text.replacen("\n1,", "\n1,9", 1);
    assert_ne!(edited, text);
    std::fs::write(r.join("generations.csv"), &edited).unwrap();
    let o = atta()
        .args(evolve_args(&cfg, &r, &["--resume"]))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("rebuilt") && err.contains("generations.csv from history.bin"),
        "{err}"
    );
    assert_same_tree(&r, &clean, &["timing.csv"]);
    std::fs::remove_file(r.join("generations.csv")).unwrap();
    ok(&evolve_args(&cfg, &r, &["--resume"]));
    assert_same_tree(&r, &clean, &["timing.csv"]);
    // history.bin deleted (as in folders of older versions) or a byte of it changed:
    // rebuilt from generations.csv.
    std::fs::remove_file(r.join("history.bin")).unwrap();
    let o = atta()
        .args(evolve_args(&cfg, &r, &["--resume"]))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("history.bin from generations.csv"), "{err}");
    assert_same_tree(&r, &clean, &["timing.csv"]);
    let mut bin = std::fs::read(r.join("history.bin")).unwrap();
    bin[16 + 48 + 9] ^= 1; // generation 1's best
    std::fs::write(r.join("history.bin"), &bin).unwrap();
    ok(&evolve_args(&cfg, &r, &["--resume"]));
    assert_same_tree(&r, &clean, &["timing.csv"]);
    // Both copies of the history changed: refused, naming both.
    std::fs::write(r.join("generations.csv"), &edited).unwrap();
    std::fs::write(r.join("history.bin"), &bin).unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(
        err.contains("generations.csv") && err.contains("history.bin"),
        "{err}"
    );
    // population.json deleted or garbled: rebuilt from the checkpoint.
    let r = copy("population");
    std::fs::write(r.join("population.json"), "{ garbled").unwrap();
    ok(&evolve_args(&cfg, &r, &["--resume"]));
    assert_same_tree(&r, &clean, &["timing.csv"]);
    std::fs::remove_file(r.join("population.json")).unwrap();
    ok(&evolve_args(&cfg, &r, &["--resume"]));
    assert_same_tree(&r, &clean, &["timing.csv"]);
    // A garbled checkpoint is an error naming it, not a restart.
    std::fs::write(r.join("checkpoint.json"), "{").unwrap();
    let err = fails(&evolve_args(&cfg, &r, &["--resume"]));
    assert!(err.contains("checkpoint.json"), "{err}");
}

#[test]
fn stopping_early_after_a_kill_leaves_exactly_the_files_of_a_clean_run() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let (three, four) = (d.path().join("three"), d.path().join("four"));
    ok(&evolve_args(&cfg, &three, &[]));
    ok(&evolve_args(&cfg, &four, &["--generations", "4"]));
    // As if killed between generation 3's first files and its checkpoint: its genome, its
    // row and its population.json are there, the checkpoint is generation 2's.
    let k = d.path().join("killed");
    ok(&evolve_args(&cfg, &k, &[]));
    std::fs::copy(
        four.join("best/gen-0003.genome"),
        k.join("best/gen-0003.genome"),
    )
    .unwrap();
    std::fs::copy(four.join("population.json"), k.join("population.json")).unwrap();
    let rows = std::fs::read_to_string(four.join("generations.csv")).unwrap();
    let last = rows.lines().last().unwrap();
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(k.join("generations.csv"))
        .unwrap();
    std::io::Write::write_all(&mut f, format!("{last}\n").as_bytes()).unwrap();
    drop(f);
    // Resume with exactly the generations done.
    let out = ok(&evolve_args(&cfg, &k, &["--resume", "--generations", "3"]));
    assert!(out.contains("(0 evaluated now)"), "{out}");
    assert_same_tree(&k, &three, &["timing.csv"]);
}

#[test]
fn force_deletes_only_atta_folders() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let thesis = d.path().join("thesis");
    std::fs::create_dir_all(&thesis).unwrap();
    std::fs::write(thesis.join("chapter1.tex"), "\\chapter{One}").unwrap();
    let err = fails(&evolve_args(&cfg, &thesis, &["--force"]));
    assert!(
        err.contains("not an atta run or study folder") && err.contains("chapter1.tex"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(thesis.join("chapter1.tex")).unwrap(),
        "\\chapter{One}"
    );
    // `--out .. --force` from inside a run folder: the parent is not an atta folder.
    let run = d.path().join("run");
    ok(&evolve_args(&cfg, &run, &[]));
    let o = atta()
        .current_dir(&run)
        .args([
            "evolve",
            "--behaviour",
            "dropper",
            "--config",
            s(&cfg),
            "--out",
            "..",
            "--force",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an atta run or study folder"));
    assert!(thesis.join("chapter1.tex").is_file() && run.join("manifest.json").is_file());
    // An atta run folder is replaced, and nothing is left beside it.
    std::fs::write(run.join("best/gen-0009.genome"), "stale").unwrap();
    ok(&evolve_args(&cfg, &run, &["--force"]));
    assert!(!run.join("best/gen-0009.genome").exists());
    let mut names: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["run", "thesis", "tiny.toml"]);
}

#[test]
fn replay_and_heatmap_refuse_to_overwrite_files_and_folders() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", TINY);
    let run = d.path().join("run");
    ok(&evolve_args(&cfg, &run, &[]));
    let genome = run.join("best/gen-0000.genome");
    let replay = |out: &Path, extra: &[&str]| {
        let mut v = vec![
            "replay",
            "--genome",
            s(&genome),
            "--behaviour",
            "dropper",
            "--config",
            s(&cfg),
            "--out",
            s(out),
        ];
        v.extend_from_slice(extra);
        run_atta(&v)
    };
    // Onto a run's config.toml: refused, the file unchanged.
    let before = std::fs::read(run.join("config.toml")).unwrap();
    let (okay, _) = replay(&run.join("config.toml"), &[]);
    assert!(!okay);
    assert_eq!(std::fs::read(run.join("config.toml")).unwrap(), before);
    // Onto an existing page (or its CSV): refused without --force, the files unchanged.
    let mine = d.path().join("mine.html");
    std::fs::write(&mine, "my page").unwrap();
    let (okay, err) = replay(&mine, &[]);
    assert!(
        !okay && err.contains("exists") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(&mine).unwrap(), b"my page");
    std::fs::remove_file(&mine).unwrap();
    std::fs::write(d.path().join("mine.csv"), "my data").unwrap();
    let (okay, err) = replay(&mine, &[]);
    assert!(!okay && err.contains("trajectory CSV"), "{err}");
    assert!(!mine.exists());
    // A folder: refused even with --force.
    let folder = d.path().join("folder.html");
    std::fs::create_dir_all(&folder).unwrap();
    let (okay, err) = replay(&folder, &["--force"]);
    assert!(!okay && err.contains("is a folder"), "{err}");
    // A new file is fine; writing it again needs --force.
    let page = d.path().join("page.html");
    assert!(replay(&page, &[]).0);
    let (okay, err) = replay(&page, &[]);
    assert!(!okay && err.contains("exists"), "{err}");
    assert!(replay(&page, &["--force"]).0);
    // heatmap: the same refusals.
    let st = d.path().join("st");
    let scfg = config_file(d.path(), "study.toml", &tiny_config(1, 5.0));
    ok(&[
        "reproduce",
        "--config",
        s(&scfg),
        "--runs",
        "1",
        "--threads",
        "1",
        "--out",
        s(&st),
    ]);
    let fig = st.join("figures/fitness.png");
    let before = std::fs::read(&fig).unwrap();
    let err = fails(&[
        "heatmap",
        "--study",
        s(&st),
        "--team",
        "G1",
        "--out",
        s(&fig),
    ]);
    assert!(err.contains("exists"), "{err}");
    assert_eq!(std::fs::read(&fig).unwrap(), before);
    let folder = d.path().join("folder.png");
    std::fs::create_dir_all(&folder).unwrap();
    let err = fails(&[
        "heatmap",
        "--study",
        s(&st),
        "--team",
        "G1",
        "--out",
        s(&folder),
        "--force",
    ]);
    assert!(err.contains("is a folder"), "{err}");
}

fn run_atta(args: &[&str]) -> (bool, String) {
    let o = run(args);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_resumed_run_keeps_its_configuration_and_names_contradicting_flags() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let base = [
        "evolve",
        "--behaviour",
        "dropper",
        "--threads",
        "1",
        "--out",
        s(&out),
    ];
    let with = |extra: &[&'static str]| [&base[..], extra].concat();
    ok(&with(&["--population", "4", "--generations", "2"]));
    // --population that contradicts the folder: named, with both values.
    let err = fails(&with(&["--resume", "--population", "20"]));
    assert!(
        err.contains("--population 20") && err.contains("evolution.population = 4"),
        "{err}"
    );
    // No --generations: the folder's 2, not the default 100.
    let o = ok(&with(&["--resume"]));
    assert!(o.contains("2 generations (0 evaluated now)"), "{o}");
    // --generations may grow a run.
    let o = ok(&with(&["--resume", "--generations", "3"]));
    assert!(o.contains("3 generations (1 evaluated now)"), "{o}");
    // A study: --runs, --seed that contradict it are named.
    let st = d.path().join("st");
    let scfg = config_file(d.path(), "study.toml", &tiny_config(1, 5.0));
    let study = |extra: &[&'static str]| {
        [
            &[
                "reproduce",
                "--config",
                s(&scfg),
                "--threads",
                "1",
                "--out",
                s(&st),
            ][..],
            extra,
        ]
        .concat()
    };
    ok(&study(&["--runs", "1"]));
    let err = fails(&study(&["--resume", "--runs", "2"]));
    assert!(
        err.contains("--runs 2") && err.contains("study.runs = 1"),
        "{err}"
    );
    let err = fails(&study(&["--resume", "--seed", "9"]));
    assert!(
        err.contains("--seed 9") && err.contains("study.seed = 1"),
        "{err}"
    );
    let other = config_file(d.path(), "other.toml", &tiny_config(1, 6.0));
    let err = fails(&[
        "reproduce",
        "--config",
        s(&other),
        "--out",
        s(&st),
        "--resume",
    ]);
    assert!(
        err.contains("posteval.time = 5.0 in the folder, 6.0 now"),
        "{err}"
    );
    ok(&study(&["--resume"]));
}

#[test]
fn a_finished_study_checks_its_runs_before_post_evaluating_them() {
    let d = tempfile::tempdir().unwrap();
    let scfg = config_file(d.path(), "study.toml", &tiny_config(1, 5.0));
    let make = |name: &str, seed: &str| {
        let st = d.path().join(name);
        ok(&[
            "reproduce",
            "--config",
            s(&scfg),
            "--runs",
            "1",
            "--seed",
            seed,
            "--threads",
            "1",
            "--out",
            s(&st),
        ]);
        st
    };
    let resume = |st: &Path| {
        fails(&[
            "reproduce",
            "--config",
            s(&scfg),
            "--out",
            s(st),
            "--resume",
            "--threads",
            "1",
        ])
    };
    let (a, b) = (make("a", "1"), make("b", "2"));
    let run = |st: &Path| st.join("evolution/dropper/run-1");
    // A run of another seed copied in.
    std::fs::remove_dir_all(run(&a)).unwrap();
    copy_dir(&run(&b), &run(&a));
    let err = resume(&a);
    assert!(err.contains("seed 2") && err.contains("seed 1"), "{err}");
    // A run's manifest.json or config.toml deleted or garbled.
    for (file, text) in [
        ("manifest.json", None),
        ("config.toml", None),
        ("config.toml", Some("[evolution]\npopulation = 5\n")),
    ] {
        let st = make("c", "1");
        match text {
            None => std::fs::remove_file(run(&st).join(file)).unwrap(),
            Some(t) => std::fs::write(run(&st).join(file), t).unwrap(),
        }
        let err = resume(&st);
        assert!(
            err.contains(file) || err.contains("not a finished run") || err.contains("differs"),
            "{file}: {err}"
        );
        let err = fails(&["posteval", "--study", s(&st), "--force"]);
        assert!(err.contains("run-1"), "{err}");
        std::fs::remove_dir_all(&st).unwrap();
    }
    // generations.csv edited: the summary does not use the edited values (a read-only
    // post-evaluation reads the sealed history), and a resume rebuilds the file.
    let clean = make("clean", "1");
    let st = make("e", "1");
    let g = run(&st).join("generations.csv");
    let text = std::fs::read_to_string(&g).unwrap();
    let edited = text.replacen("\n0,", "\n0,6", 1);
    assert_ne!(edited, text);
    std::fs::write(&g, &edited).unwrap();
    ok(&["posteval", "--study", s(&st), "--force"]);
    assert_eq!(
        std::fs::read(st.join("summary.json")).unwrap(),
        std::fs::read(clean.join("summary.json")).unwrap()
    );
    assert_eq!(std::fs::read_to_string(&g).unwrap(), edited);
    let o = atta()
        .args([
            "reproduce",
            "--config",
            s(&scfg),
            "--out",
            s(&st),
            "--resume",
            "--threads",
            "1",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("rebuilt") && err.contains("dropper/run-1/generations.csv"),
        "{err}"
    );
    assert_same_tree(&st, &clean, &["timing.csv"]);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let t = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}
