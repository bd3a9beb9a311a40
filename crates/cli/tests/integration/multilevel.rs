//! Multi-level evolution end to end (`evolution.fidelity_switch`): the history records
//! each generation's level, the first generations are those of a kinematic run, a run
//! resumed across the switch equals an uninterrupted one (with the optimiser's state), and
//! the thread count changes no byte.

use crate::common::*;

/// A dropper evolved for `generations` generations, 6 genomes, 20 s evaluations, at the
/// dynamic level from generation 2 (`switch`: `evolution.fidelity_switch`; `None`: the
/// kinematic level throughout), with `algorithm`.
fn config(generations: usize, switch: Option<usize>, algorithm: &str) -> String {
    let (model, key) = match switch {
        Some(g) => (
            "[model]\nfidelity = \"dynamic\"\n".to_string(),
            format!("fidelity_switch = {g}\n"),
        ),
        None => (String::new(), String::new()),
    };
    format!(
        "[evolution]\npopulation = 6\ngenerations = {generations}\nalgorithm = \"{algorithm}\"\n{key}\n[dropper]\neval_time = 20.0\n\n{model}"
    )
}

fn evolve(dir: &std::path::Path, name: &str, text: &str, out: &std::path::Path, extra: &[&str]) {
    let cfg = config_file(dir, name, text);
    let mut args = vec![
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--seed",
        "5",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    if !extra.contains(&"--threads") {
        args.extend_from_slice(&["--threads", "1"]);
    }
    ok(&args);
}

fn rows(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("generations.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn generations_before_the_switch_are_kinematic_and_the_history_says_which_level() {
    let d = tempfile::tempdir().unwrap();
    let (switched, kinematic) = (d.path().join("switched"), d.path().join("kinematic"));
    evolve(
        d.path(),
        "s.toml",
        &config(4, Some(2), "ga"),
        &switched,
        &[],
    );
    evolve(d.path(), "k.toml", &config(4, None, "ga"), &kinematic, &[]);
    let s = rows(&switched);
    let k = rows(&kinematic);
    assert_eq!(s[0], "generation,best,mean,median,worst,evaluations,level");
    assert_eq!(k[0], "generation,best,mean,median,worst,evaluations");
    assert_eq!(s.len(), 5);
    for g in 0..4 {
        let level = if g < 2 { "kinematic" } else { "dynamic" };
        assert!(s[g + 1].ends_with(&format!(",{level}")), "{}", s[g + 1]);
        assert!(s[g + 1].starts_with(&format!("{g},")), "{}", s[g + 1]);
    }
    // Generations 0 and 1 are the kinematic run's, statistics and champions alike.
    for g in 0..2 {
        assert_eq!(
            s[g + 1].trim_end_matches(",kinematic"),
            k[g + 1],
            "generation {g}"
        );
        let best = format!("best/gen-{g:04}.genome");
        assert_eq!(
            std::fs::read(switched.join(&best)).unwrap(),
            std::fs::read(kinematic.join(&best)).unwrap(),
            "{best}"
        );
    }
    // The configuration the run folder keeps names the switch; the kinematic one does not.
    let cfg = std::fs::read_to_string(switched.join("config.toml")).unwrap();
    assert!(cfg.contains("fidelity_switch = 2"), "{cfg}");
    let cfg = std::fs::read_to_string(kinematic.join("config.toml")).unwrap();
    assert!(!cfg.contains("fidelity_switch"), "{cfg}");
}

#[test]
fn a_run_resumed_across_the_switch_equals_one_run_straight_on_any_thread_count() {
    let d = tempfile::tempdir().unwrap();
    for algorithm in ["ga", "cmaes"] {
        let straight = d.path().join(format!("{algorithm}-straight"));
        let two = d.path().join(format!("{algorithm}-two-threads"));
        let resumed = d.path().join(format!("{algorithm}-resumed"));
        let full = config(4, Some(2), algorithm);
        evolve(d.path(), "full.toml", &full, &straight, &[]);
        evolve(d.path(), "full.toml", &full, &two, &["--threads", "2"]);
        assert_same_tree(&straight, &two, &["timing.csv"]);
        // Stopped at the switch (2 kinematic generations), then resumed to 4: the
        // population and the optimiser's state continue at the dynamic level.
        evolve(
            d.path(),
            "half.toml",
            &config(2, Some(2), algorithm),
            &resumed,
            &[],
        );
        assert_eq!(rows(&resumed).len(), 3);
        evolve(
            d.path(),
            "full.toml",
            &full,
            &resumed,
            &["--generations", "4", "--resume"],
        );
        assert_same_tree(&straight, &resumed, &["timing.csv"]);
        // Resumed again inside the dynamic part (3 → 4).
        let again = d.path().join(format!("{algorithm}-again"));
        evolve(
            d.path(),
            "three.toml",
            &config(3, Some(2), algorithm),
            &again,
            &[],
        );
        evolve(
            d.path(),
            "full.toml",
            &full,
            &again,
            &["--generations", "4", "--resume"],
        );
        assert_same_tree(&straight, &again, &["timing.csv"]);
    }
}

#[test]
fn a_switch_without_the_dynamic_level_or_at_zero_is_refused_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    for (text, says) in [
        (
            "[evolution]\nfidelity_switch = 3\n".to_string(),
            "model.fidelity",
        ),
        (
            "[evolution]\nfidelity_switch = 0\n[model]\nfidelity = \"dynamic\"\n".to_string(),
            "≥ 1",
        ),
    ] {
        let cfg = config_file(d.path(), "bad.toml", &text);
        let out = d.path().join("out");
        let err = fails(&evolve_args(&cfg, &out, &[]));
        assert!(
            err.contains("evolution.fidelity_switch") && err.contains(says),
            "{err}"
        );
        assert!(!out.join("generations.csv").exists());
    }
}
