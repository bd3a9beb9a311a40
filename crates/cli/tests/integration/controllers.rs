//! `controller.kind` end to end (docs/model.md, "Controller"): recurrent controllers
//! evolve deterministically across threads, their genome files name the kind and shape,
//! a best genome replays to its recorded fitness and evaluates, and a genome of another
//! kind is refused by name.

use crate::common::*;
use std::path::Path;

/// `atta evolve` of `behaviour` (seed 4) with `cfg` into `a` on one thread and into `b`
/// on two; asserts the two folders are the same bytes (timings aside).
fn evolve_on_one_and_two_threads(behaviour: &str, cfg: &Path, a: &Path, b: &Path) {
    for (out, threads) in [(a, "1"), (b, "2")] {
        ok(&[
            "evolve",
            "--behaviour",
            behaviour,
            "--seed",
            "4",
            "--config",
            s(cfg),
            "--out",
            s(out),
            "--threads",
            threads,
        ]);
    }
    assert_same_tree(a, b, &["timing.csv"]);
}

#[test]
fn recurrent_controllers_evolve_replay_and_evaluate() {
    let d = tempfile::tempdir().unwrap();
    for (kind, genes) in [("elman", 258), ("ctrnn", 266)] {
        let cfg = config_file(
            d.path(),
            &format!("{kind}.toml"),
            &format!(
                "[controller]\nkind = \"{kind}\"\n\n[evolution]\npopulation = 8\ngenerations = 3\n"
            ),
        );
        let (a, b) = (
            d.path().join(format!("{kind}-1")),
            d.path().join(format!("{kind}-2")),
        );
        evolve_on_one_and_two_threads("collector", &cfg, &a, &b);
        assert!(std::fs::read_to_string(a.join("config.toml"))
            .unwrap()
            .contains(&format!("kind = \"{kind}\"")));
        let manifest = std::fs::read_to_string(a.join("manifest.json")).unwrap();
        assert!(
            manifest.contains(&format!("21-8-2 {kind} network, {genes} genes")),
            "{manifest}"
        );
        // Every generation's best replays to the fitness evolution recorded.
        for g in 0..3 {
            let genome = a.join(format!("best/gen-{g:04}.genome"));
            let text = std::fs::read_to_string(&genome).unwrap();
            assert!(text.contains(&format!("# 21-8-2 {kind} network, {genes} genes")));
            assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), genes);
            let fitness: f64 = text
                .lines()
                .find_map(|l| l.split(", fitness ").nth(1))
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            let page = d.path().join(format!("{kind}-{g}.html"));
            let out = ok(&["replay", "--genome", s(&genome), "--out", s(&page)]);
            assert_eq!(printed_score(&out), fitness, "{kind} generation {g}");
            // The trajectory's motor outputs are those of the recurrent network run
            // along the replay (the page's sensor panel shows them).
            let csv = std::fs::read_to_string(d.path().join(format!("{kind}-{g}.csv"))).unwrap();
            assert!(csv.lines().count() > 100);
        }
        // evaluate reads the run's configuration for a genome in a run folder.
        let best = a.join("best/gen-0002.genome");
        let out = ok(&["evaluate", "--genome", s(&best), "--trials", "2"]);
        assert!(
            out.contains("# collector mean fitness over 2 trials"),
            "{out}"
        );
        // Outside the run folder, with the default (ffnn) configuration: refused by kind.
        let loose = d.path().join(format!("{kind}.genome"));
        std::fs::copy(&best, &loose).unwrap();
        let err = fails(&["evaluate", "--genome", s(&loose), "--trials", "2"]);
        assert!(
            err.contains(&format!("evolved for a 21-8-2 {kind} network"))
                && err.contains("21-8-2 tanh network")
                && err.contains("controller.kind"),
            "{err}"
        );
        let out = ok(&[
            "evaluate",
            "--genome",
            s(&loose),
            "--trials",
            "2",
            "--config",
            s(&cfg),
        ]);
        assert!(out.contains("mean fitness over 2 trials"), "{out}");
    }
}

#[test]
fn a_bad_controller_kind_is_refused_with_the_line() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "bad.toml", "[controller]\nkind = \"lstm\"\n");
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
    assert!(
        err.contains("line 2") && err.contains("`ffnn`, `elman`, `ctrnn`"),
        "{err}"
    );
    assert!(!out.exists());
}

/// The genes of a genome file (its non-comment lines).
fn genes(text: &str) -> Vec<&str> {
    text.lines().filter(|l| !l.starts_with('#')).collect()
}

#[test]
fn an_arbitrated_controller_evolves_over_a_finished_studys_specialists() {
    let d = tempfile::tempdir().unwrap();
    // The finished study whose dropper and collector become the subtask controllers.
    let base = config_file(d.path(), "base.toml", &tiny_config(2, 20.0));
    let study = d.path().join("study");
    reproduce_tiny(&base, &study, "3", &[]);
    let sub =
        |role: &str, run: usize| format!("study/evolution/{role}/run-{run}/best/gen-0001.genome");
    let arb = |dropper: &str, collector: &str| {
        format!(
            "{}\n[controller]\nkind = \"arbitrated\"\ndropper = \"{dropper}\"\ncollector = \"{collector}\"\n",
            tiny_config(2, 20.0)
        )
    };
    // Relative paths are relative to the configuration file's folder.
    let cfg = config_file(
        d.path(),
        "arb.toml",
        &arb(&sub("dropper", 1), &sub("collector", 1)),
    );
    let (a, b) = (d.path().join("arb-1"), d.path().join("arb-2"));
    evolve_on_one_and_two_threads("generalist", &cfg, &a, &b);
    // The run's configuration holds the resolved (absolute) paths, so it works anywhere.
    let run_cfg = std::fs::read_to_string(a.join("config.toml")).unwrap();
    let abs = d.path().join(sub("dropper", 1));
    assert!(
        run_cfg.contains("kind = \"arbitrated\"") && run_cfg.contains(s(&abs)),
        "{run_cfg}"
    );
    let manifest = std::fs::read_to_string(a.join("manifest.json")).unwrap();
    assert!(
        manifest.contains("21-8-2 arbitrator network, 194 genes"),
        "{manifest}"
    );
    for g in 0..2 {
        let genome = a.join(format!("best/gen-{g:04}.genome"));
        let text = std::fs::read_to_string(&genome).unwrap();
        assert!(
            text.contains("# 21-8-2 arbitrator network, 194 genes"),
            "{text}"
        );
        assert!(text.contains("# subtask controllers: dropper "), "{text}");
        assert_eq!(genes(&text).len(), 194);
        let fitness: f64 = text
            .lines()
            .find_map(|l| l.split(", fitness ").nth(1))
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        let page = d.path().join(format!("arb-{g}.html"));
        let out = ok(&["replay", "--genome", s(&genome), "--out", s(&page)]);
        assert_eq!(printed_score(&out), fitness, "generation {g}");
    }
    let best = a.join("best/gen-0001.genome");
    let out = ok(&["evaluate", "--genome", s(&best), "--trials", "2"]);
    assert!(
        out.contains("# generalist mean fitness over 2 trials"),
        "{out}"
    );
    // Frozen: the run's fitness history (the hash of generations.csv; re-blessed only
    // when the arbitrated controller or the evaluation changes on purpose).
    let history = std::fs::read(a.join("generations.csv")).unwrap();
    assert_eq!(
        evo::seed::fnv1a(history),
        11731761728596054153,
        "generations.csv"
    );
    // Another dropper: the arbitrator's genome is refused, naming both hash lines.
    let other = config_file(
        d.path(),
        "other.toml",
        &arb(&sub("dropper", 2), &sub("collector", 1)),
    );
    let err = fails(&[
        "evaluate",
        "--genome",
        s(&best),
        "--trials",
        "2",
        "--config",
        s(&other),
    ]);
    assert!(err.contains("other subtask controllers"), "{err}");
    // A missing subtask controller is named by key; a missing file by its path.
    let half = config_file(
        d.path(),
        "half.toml",
        "[controller]\nkind = \"arbitrated\"\ndropper = \"study/evolution/dropper/run-1/best/gen-0001.genome\"\n",
    );
    let err = fails(&["evaluate", "--genome", s(&best), "--config", s(&half)]);
    assert!(err.contains("controller.collector"), "{err}");
    let gone = config_file(
        d.path(),
        "gone.toml",
        &arb("nowhere.genome", &sub("collector", 1)),
    );
    let err = fails(&["evaluate", "--genome", s(&best), "--config", s(&gone)]);
    assert!(
        err.contains("controller.dropper") && err.contains("nowhere.genome"),
        "{err}"
    );
    // A whole study with arbitrated controllers runs and post-evaluates.
    let arb_study = d.path().join("arb-study");
    reproduce_tiny(&cfg, &arb_study, "5", &[]);
    assert!(arb_study.join("summary.json").exists());
}
