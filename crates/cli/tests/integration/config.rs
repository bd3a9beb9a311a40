//! Bad input gets one clear error line, a non-zero exit and nothing written.

use crate::common::*;

/// Runs `evolve` with a config file holding `text`; returns stderr and checks nothing was
/// written.
fn evolve_with(text: &str) -> String {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "bad.toml", text);
    let out = d.path().join("out");
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
    ]);
    assert!(!out.exists(), "nothing may be written on bad input");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one error line, got: {err}"
    );
    assert!(err.contains("bad.toml"), "names the file: {err}");
    err
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let err = evolve_with("[world]\nlength = 7.5\nslide_acel = 0.2\n");
    assert!(err.contains("unknown field `slide_acel`"), "{err}");
    assert!(err.contains("line 3"), "{err}");
}

#[test]
fn unknown_key_or_section_names_the_closest_valid_one() {
    let err = evolve_with("[world]\nlength = 7.5\nslide_acel = 0.2\n");
    assert!(err.contains("did you mean `slide_accel`?"), "{err}");
    let err = evolve_with("[robot]\ngrasp_rech = 0.02\n");
    assert!(err.contains("did you mean `grasp_reach`?"), "{err}");
    let err = evolve_with("[wrold]\nlength = 7.5\n");
    assert!(err.contains("did you mean `world`?"), "{err}");
    // Nothing close: no guess.
    let err = evolve_with("[robot]\nxyzzy_plugh = 1\n");
    assert!(
        err.contains("xyzzy_plugh") && !err.contains("did you mean"),
        "{err}"
    );
}

#[test]
fn unknown_section_is_an_error() {
    let err = evolve_with("[wrold]\nlength = 7.5\n");
    assert!(err.contains("wrold"), "{err}");
}

#[test]
fn wrong_type_is_named() {
    let err = evolve_with("[evolution]\npopulation = \"many\"\n");
    assert!(
        err.contains("line 2, column 14") && err.contains("invalid type"),
        "{err}"
    );
}

#[test]
fn toml_syntax_error_gives_the_line() {
    let err = evolve_with("[robot]\nradius = = 0.2\n");
    assert!(err.contains("line 2"), "{err}");
}

#[test]
fn out_of_range_values_name_the_key_and_line() {
    let err = evolve_with("[evolution]\npopulation = 1\n");
    assert!(
        err.contains("evolution.population")
            && err.contains("must be in 2..=100000, got 1")
            && err.contains("line 2"),
        "{err}"
    );
    let err = evolve_with("[evolution]\nmutation_prob = 1.5\n");
    assert!(
        err.contains("evolution.mutation_prob") && err.contains("[0, 1]"),
        "{err}"
    );
    let err = evolve_with("[dropper]\neval_time = -3.0\nrobot_start = [\"source\"]\nobjects = 7\nobject_start = \"source\"\nfitness_area = \"cache\"\n");
    assert!(
        err.contains("dropper.eval_time") && err.contains("line 2"),
        "{err}"
    );
    let err = evolve_with("[world]\nslide_accel = -1.0\n");
    assert!(err.contains("world.slide_accel"), "{err}");
    let err = evolve_with("[sensors]\nground_correct_prob = 2.0\n");
    assert!(err.contains("sensors.ground_correct_prob"), "{err}");
}

#[test]
fn areas_that_cannot_hold_the_bodies_are_refused() {
    let err = evolve_with("[collector]\neval_time = 60.0\nrobot_start = [\"nest\"]\nobjects = 200\nobject_start = \"cache\"\nfitness_area = \"nest\"\n");
    assert!(
        err.contains("collector.objects") && err.contains("no room"),
        "{err}"
    );
}

#[test]
fn negative_unsigned_value_is_refused() {
    let err = evolve_with("[evolution]\ngenerations = -5\n");
    assert!(err.contains("line 2"), "{err}");
}

#[test]
fn unknown_area_name_is_refused() {
    let err = evolve_with("[generalist]\neval_time = 240.0\nrobot_start = [\"kitchen\"]\nobjects = 7\nobject_start = \"source\"\nfitness_area = \"nest\"\n");
    assert!(err.contains("kitchen") && err.contains("line 3"), "{err}");
}

#[test]
fn missing_config_file_is_named() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let err = fails(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        "/nonexistent/atta.toml",
        "--out",
        s(&out),
    ]);
    assert!(
        err.contains("/nonexistent/atta.toml") && err.contains("cannot read"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn unknown_behaviour_is_refused_with_the_choices() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let o = run(&["evolve", "--behaviour", "forager", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("forager") && err.contains("generalist") && err.contains("collector"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_genome_files_are_refused_with_the_reason() {
    let d = tempfile::tempdir().unwrap();
    let check = |name: &str, text: &str, expect: &str| {
        let p = config_file(d.path(), name, text);
        let err = fails(&["evaluate", "--behaviour", "dropper", "--genome", s(&p)]);
        assert!(err.contains(expect) && err.contains(name), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    };
    check(
        "garbage.genome",
        "\u{1}\u{2}binary junk\n",
        "is not a number",
    );
    check(
        "short.genome",
        "0.1\n0.2\n",
        "expected 194 weights, found 2",
    );
    let mut nan = "0.5\n".repeat(193);
    nan.push_str("NaN\n");
    check("nan.genome", &nan, "line 194: value NaN is not finite");
    let err = fails(&[
        "evaluate",
        "--behaviour",
        "dropper",
        "--genome",
        "/nonexistent.genome",
    ]);
    assert!(
        err.contains("cannot read genome file /nonexistent.genome"),
        "{err}"
    );
}

#[test]
fn printed_default_config_is_complete_and_loads() {
    let text = ok(&["config"]);
    assert!(text.contains("[world]") && text.contains("slide_accel = 0.2"));
    // Every key has a comment line right above it.
    let lines: Vec<&str> = text.lines().collect();
    let mut keys = 0;
    for (i, l) in lines.iter().enumerate() {
        if l.contains(" = ") && !l.starts_with('#') {
            keys += 1;
            assert!(lines[i - 1].starts_with('#'), "undocumented key: {l}");
        }
    }
    assert!(keys > 50, "{keys} keys");
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "default.toml", &text);
    let a = d.path().join("a");
    let b = d.path().join("b");
    ok(&[
        "evolve",
        "--behaviour",
        "collector",
        "--config",
        s(&cfg),
        "--population",
        "4",
        "--generations",
        "2",
        "--out",
        s(&a),
    ]);
    ok(&[
        "evolve",
        "--behaviour",
        "collector",
        "--population",
        "4",
        "--generations",
        "2",
        "--out",
        s(&b),
    ]);
    assert_same_tree(&a, &b, &["timing.csv"]);
}

/// Runs `evolve` (or the given command) with `args`; checks one error line and nothing
/// written, returns stderr.
fn refused(args: &[&str]) -> String {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let mut v = args.to_vec();
    v.extend_from_slice(&["--out", s(&out)]);
    let err = fails(&v);
    assert!(!out.exists(), "nothing may be written on bad input: {v:?}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one error line, got: {err}"
    );
    err
}

#[test]
fn sizes_and_counts_are_limited_before_anything_is_allocated_or_written() {
    let ev = ["evolve", "--behaviour", "dropper"];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--population", "1000000000000"],
            "--population 1000000000000: must be in 2..=100000",
        ),
        (
            vec!["--population", "10000000"],
            "--population 10000000: must be in 2..=100000",
        ),
        (
            vec!["--generations", "0"],
            "--generations 0: must be in 1..=1000000",
        ),
        (
            vec!["--generations", "100000000"],
            "--generations 100000000: must be in 1..=1000000",
        ),
        (
            vec!["--threads", "100000"],
            "--threads 100000: must be in 0..=1024",
        ),
    ];
    for (extra, want) in &cases {
        let err = refused(&[&ev[..], &extra[..]].concat());
        assert!(err.contains(want), "{extra:?}: {err}");
    }
    let err = refused(&["reproduce", "--runs", "1000000000000"]);
    assert!(
        err.contains("--runs 1000000000000: must be in 1..=10000"),
        "{err}"
    );
    let err = refused(&["reproduce", "--threads", "100000"]);
    assert!(err.contains("--threads 100000"), "{err}");
    // In the file: control steps per evaluation, objects, trials, hidden units, runs.
    for (text, want) in [
        (
            "[robot]\ncontrol_period = 1e-300\n",
            "control steps; at most 10000000",
        ),
        (
            "[dropper]\neval_time = 1e15\n",
            "line 2: dropper.eval_time: 1000000000000000.0 s",
        ),
        ("[posteval]\ntime = 1e12\n", "posteval.time"),
        (
            "[dropper]\nobjects = 100000\n",
            "dropper.objects: must be in 0..=1000",
        ),
        (
            "[posteval]\ntrials = 1000000000\n",
            "posteval.trials: must be in 1..=100000",
        ),
        (
            "[posteval]\nselection_trials = 0\n",
            "posteval.selection_trials: must be in 1..=100000",
        ),
        (
            "[controller]\nhidden = 100000\n",
            "controller.hidden: must be in 1..=1024",
        ),
        (
            "[study]\nruns = 100000\n",
            "line 2: study.runs: must be in 1..=10000",
        ),
    ] {
        let err = evolve_with(text);
        assert!(err.contains(want), "{text:?}: {err}");
    }
}

#[test]
fn a_bad_flag_value_is_blamed_on_the_flag_not_the_file() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "p20.toml", "[evolution]\npopulation = 20\n");
    let err = refused(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--population",
        "1",
    ]);
    assert!(
        err.starts_with("error: --population 1: must be in 2..=100000, got 1"),
        "{err}"
    );
    assert!(!err.contains("p20.toml"), "{err}");
    // The file's own bad value is still the file's.
    let err = evolve_with("[evolution]\npopulation = 1\n");
    assert!(err.contains("bad.toml, line 2"), "{err}");
}

#[test]
fn a_dotted_top_level_key_keeps_its_line_number() {
    let err = evolve_with("# comment\nevolution.population = 1\n");
    assert!(
        err.contains("bad.toml, line 2: evolution.population"),
        "{err}"
    );
}

#[test]
fn a_partial_behaviour_section_keeps_the_defaults_of_its_missing_keys() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "part.toml", "[dropper]\neval_time = 5.0\n");
    let out = d.path().join("run");
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--population",
        "4",
        "--generations",
        "1",
        "--threads",
        "1",
        "--out",
        s(&out),
    ]);
    let resolved = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let dropper = resolved
        .split("[dropper]\n")
        .nth(1)
        .and_then(|r| r.split("\n\n").next())
        .unwrap();
    // eval_time from the file, the rest the dropper's own defaults (not another
    // behaviour's).
    assert_eq!(
        dropper,
        "eval_time = 5.0\nrobot_start = [\"source\"]\nobjects = 7\nobject_start = \"source\"\nfitness_area = \"cache\""
    );
    // A misspelled key in a partial section is still refused.
    let err = evolve_with("[dropper]\neval_tme = 5.0\n");
    assert!(err.contains("eval_tme"), "{err}");
}
