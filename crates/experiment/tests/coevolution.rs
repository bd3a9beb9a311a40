//! Cooperative coevolution end to end on a tiny setting: the pairing scheme recomputed
//! from the run folders (every recorded fitness is the score of the member with the
//! partner the documented scheme names), the coevolved pairs post-evaluated as a third
//! kind, thread-count independence, and the configuration's refusals.

use std::path::{Path, PathBuf};

use evo::{EvalKey, Genome};
use experiment::coevolution::PairFitness;
use experiment::run::{best_path, PopulationFile, RunSpec};
use experiment::study::{self, reproduce, LocalEvaluators};
use experiment::{Config, Setup};
use sim::Role;

/// A tiny study with coevolution: 2 runs of `generations` generations of 6, short episodes
/// for the behaviours, in a small arena (3 m × 2 m) where random pairs sometimes score.
fn setup(generations: usize) -> Setup {
    let mut c = Config::default();
    let w = &mut c.world;
    (w.length, w.width, w.nest_end, w.cache_end, w.slope_end) = (3.0, 2.0, 0.8, 1.4, 2.2);
    w.lights = vec![[-0.1, 0.5], [-0.1, 1.5]];
    for b in [&mut c.generalist, &mut c.dropper, &mut c.collector] {
        b.objects = 3;
    }
    c.posteval.objects = 3;
    c.evolution.population = 6;
    c.evolution.generations = generations;
    c.study.runs = 2;
    c.study.seed = 3;
    for b in [&mut c.generalist, &mut c.dropper, &mut c.collector] {
        b.eval_time = 4.0;
    }
    c.posteval.time = 6.0;
    c.posteval.trials = 2;
    c.posteval.selection_trials = 1;
    c.coevolution.enabled = true;
    c.coevolution.eval_time = 120.0;
    c.validate("test", None).unwrap()
}

fn study(setup: &Setup, dir: &Path, threads: usize) -> reproduce::Summary {
    reproduce::run(setup, dir, false, &mut LocalEvaluators { threads }, &()).unwrap()
}

fn population(dir: &Path) -> PopulationFile {
    serde_json::from_str(&std::fs::read_to_string(dir.join("population.json")).unwrap()).unwrap()
}

fn genome_file(path: &Path, setup: &Setup) -> Genome {
    Genome::parse(
        &std::fs::read_to_string(path).unwrap(),
        setup.layout.genome_len(),
    )
    .unwrap()
}

fn folder(dir: &Path, role: Role, run: u64) -> PathBuf {
    study::spec_dir(dir, &RunSpec::coevolved(role, run, 3))
}

/// Every (relative path, bytes) below `dir` but `timing.csv` and `provenance.jsonl`.
fn files_of(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else if e.file_name() != "timing.csv" {
                out.push((
                    p.strip_prefix(dir).unwrap().into(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn generation_zero_pairs_member_i_with_the_other_populations_member_i() {
    let s = setup(1);
    let d = tempfile::tempdir().unwrap();
    study(&s, d.path(), 2);
    let f = PairFitness::new(&s, 3);
    let mut shifted = 0;
    for run in 1..=2 {
        let droppers = population(&folder(d.path(), Role::Dropper, run));
        let collectors = population(&folder(d.path(), Role::Collector, run));
        assert_eq!(droppers.generation, 0);
        for (i, (dm, cm)) in droppers
            .individuals
            .iter()
            .zip(&collectors.individuals)
            .enumerate()
        {
            let key = |r| EvalKey {
                run: r,
                generation: 0,
                individual: i as u64,
                trial: 0,
            };
            let as_dropper = f.score(&dm.genome, &cm.genome, Role::Dropper, key(run));
            let as_collector = f.score(&dm.genome, &cm.genome, Role::Collector, key(run));
            assert_eq!(
                as_dropper.to_bits(),
                dm.fitness.to_bits(),
                "run {run} dropper {i}"
            );
            assert_eq!(
                as_collector.to_bits(),
                cm.fitness.to_bits(),
                "run {run} collector {i}"
            );
        }
        // Not a vacuous check: the two populations' members are different genomes.
        assert_ne!(
            droppers.individuals[0].genome,
            collectors.individuals[0].genome
        );
        // Another pairing (member i with the collector i + 1) would score differently.
        let n = droppers.individuals.len();
        shifted += (0..n)
            .filter(|&i| {
                let key = EvalKey {
                    run,
                    generation: 0,
                    individual: i as u64,
                    trial: 0,
                };
                let (dm, other) = (
                    &droppers.individuals[i],
                    &collectors.individuals[(i + 1) % n],
                );
                f.score(&dm.genome, &other.genome, Role::Dropper, key) != dm.fitness
            })
            .count();
    }
    assert!(
        shifted > 0,
        "every pairing scores alike: the check cannot tell them apart"
    );
}

#[test]
fn later_generations_pair_every_member_with_the_other_populations_previous_best() {
    let s = setup(3);
    let d = tempfile::tempdir().unwrap();
    let summary = study(&s, d.path(), 2);
    let f = PairFitness::new(&s, 3);
    for run in 1..=2 {
        let dirs = [Role::Dropper, Role::Collector].map(|r| folder(d.path(), r, run));
        for (i, role) in [Role::Dropper, Role::Collector].into_iter().enumerate() {
            let last = population(&dirs[i]);
            assert_eq!(last.generation, 2);
            let partner = genome_file(&best_path(&dirs[1 - i], 1), &s);
            for (j, m) in last.individuals.iter().enumerate() {
                let key = EvalKey {
                    run,
                    generation: 2,
                    individual: j as u64,
                    trial: 0,
                };
                let score = match role {
                    Role::Dropper => f.score(&m.genome, &partner, role, key),
                    _ => f.score(&partner, &m.genome, role, key),
                };
                assert_eq!(score.to_bits(), m.fitness.to_bits(), "run {run} {role} {j}");
            }
        }
    }
    // Not vacuous: some member scored, and with another partner (one that never moves) it
    // would have scored differently.
    let still = Genome(vec![0.0; s.layout.genome_len()]);
    let mut discriminating = 0;
    for run in 1..=2 {
        for role in [Role::Dropper, Role::Collector] {
            let dir = folder(d.path(), role, run);
            for (j, m) in population(&dir).individuals.iter().enumerate() {
                let key = EvalKey {
                    run,
                    generation: 2,
                    individual: j as u64,
                    trial: 0,
                };
                let alone = match role {
                    Role::Dropper => f.score(&m.genome, &still, role, key),
                    _ => f.score(&still, &m.genome, role, key),
                };
                discriminating += usize::from(m.fitness > 0.0 && alone != m.fitness);
            }
        }
    }
    assert!(discriminating > 0, "no member scored with its partner");
    // The coevolved pairs are post-evaluated as their own kind, with both comparisons.
    let coevolved: Vec<&str> = summary
        .teams
        .iter()
        .filter(|t| t.kind == "coevolved")
        .map(|t| t.team.as_str())
        .collect();
    assert_eq!(coevolved, ["P1", "P2"]);
    let labels: Vec<&str> = summary
        .comparisons
        .iter()
        .map(|c| c.label.as_str())
        .collect();
    assert!(
        labels.contains(&study::posteval::COEVOLVED_COMPARISON),
        "{labels:?}"
    );
    assert!(labels.contains(&"coevolved pairs vs in-order dropper-collector pairs"));
    // "All combinations" are the separately evolved ones only.
    let all = &summary.comparisons[2];
    assert_eq!(all.b.n, 4);
    let evolution: Vec<(Role, bool)> = summary
        .evolution
        .iter()
        .map(|e| (e.behaviour, e.coevolved))
        .collect();
    assert_eq!(evolution.len(), 5);
    assert_eq!(
        &evolution[3..],
        &[(Role::Dropper, true), (Role::Collector, true)]
    );
    // P1's robots are coevolution run 1's final best dropper and collector.
    let genomes = reproduce::genomes(&s, d.path()).unwrap();
    let finals = [Role::Dropper, Role::Collector]
        .map(|r| genome_file(&best_path(&folder(d.path(), r, 1), 2), &s));
    assert_eq!(genomes.coevolved[0], finals);
}

#[test]
fn a_coevolution_study_gives_the_same_files_on_one_and_two_threads() {
    let s = setup(2);
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("one"), d.path().join("two"));
    study(&s, &a, 1);
    study(&s, &b, 2);
    let (fa, fb) = (files_of(&a), files_of(&b));
    assert!(fa
        .iter()
        .any(|(p, _)| p.starts_with("evolution/coevolved-collector/run-2/best")));
    assert_eq!(fa.len(), fb.len());
    for ((pa, ba), (pb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(pa, pb);
        if pa != Path::new("provenance.jsonl") {
            assert!(ba == bb, "{} differs", pa.display());
        }
    }
}

#[test]
fn coevolved_populations_have_their_own_streams_and_manifest() {
    let s = setup(1);
    let d = tempfile::tempdir().unwrap();
    study(&s, d.path(), 1);
    // The separately evolved dropper run 1 starts from another population.
    let alone = population(&study::run_dir(d.path(), Role::Dropper, 1));
    let coevolved = population(&folder(d.path(), Role::Dropper, 1));
    assert_ne!(alone.individuals[0].genome, coevolved.individuals[0].genome);
    let manifest =
        std::fs::read_to_string(folder(d.path(), Role::Dropper, 1).join("manifest.json")).unwrap();
    assert!(manifest.contains("\"coevolved\": true"), "{manifest}");
    let plain =
        std::fs::read_to_string(study::run_dir(d.path(), Role::Dropper, 1).join("manifest.json"))
            .unwrap();
    assert!(!plain.contains("coevolved"), "{plain}");
    // A coevolved folder is not a separately evolved run (and back).
    let err = experiment::run::verify(
        &folder(d.path(), Role::Dropper, 1),
        &s,
        &RunSpec::new(Role::Dropper, 1, 3),
    )
    .unwrap_err();
    assert!(err.to_string().contains("coevolved-dropper run 1"), "{err}");
}

#[test]
fn coevolution_settings_that_cannot_work_are_refused_naming_the_key() {
    let refused = |edit: &dyn Fn(&mut Config), key: &str| {
        let mut c = Config::default();
        c.coevolution.enabled = true;
        edit(&mut c);
        let err = c.validate("my.toml", None).unwrap_err().to_string();
        assert!(err.contains(key), "{key}: {err}");
    };
    refused(&|c| c.coevolution.eval_time = 0.0, "coevolution.eval_time");
    refused(
        &|c| c.coevolution.eval_time = f64::NAN,
        "coevolution.eval_time",
    );
    refused(&|c| c.coevolution.objects = 5000, "coevolution.objects");
    refused(&|c| c.evolution.team_size = 2, "evolution.team_size");
    refused(&|c| c.posteval.team_size = 4, "posteval.team_size");
    // Off, the same values are nobody's business.
    let mut c = Config::default();
    c.coevolution.eval_time = 0.0;
    assert!(c.validate("my.toml", None).is_ok());
    // The default configuration does not write the section.
    assert!(!Config::default().to_toml().contains("coevolution"));
    let mut on = Config::default();
    on.coevolution.enabled = true;
    assert!(on.to_toml().contains("[coevolution]"));
}

/// Frozen expected values (re-bless only on purpose, saying why in the commit): the seeds
/// of a pair evaluation and the files of a tiny coevolution run. A change made the same
/// way everywhere (a seed path, the pairing, the task encoding) passes every comparison
/// above but not this.
#[test]
fn the_seeds_and_a_tiny_coevolution_run_are_frozen() {
    let key = |trial| EvalKey {
        run: 2,
        generation: 5,
        individual: 3,
        trial,
    };
    let seeds: Vec<(u64, u64)> = [(Role::Dropper, 0), (Role::Collector, 0), (Role::Dropper, 1)]
        .iter()
        .map(|&(r, t)| experiment::coevolution::pair_seeds(7, r, key(t)))
        .collect();
    let hash = |bytes: &[u8]| evo::seed::fnv1a(bytes.iter().copied());
    let mut all = Vec::new();
    for (c, n) in &seeds {
        all.extend(c.to_le_bytes());
        all.extend(n.to_le_bytes());
    }
    assert_eq!(hash(&all), FROZEN_SEEDS, "pair seeds changed: {seeds:?}");
    let s = setup(3);
    let d = tempfile::tempdir().unwrap();
    study(&s, d.path(), 2);
    let mut bytes = Vec::new();
    for run in 1..=2 {
        for role in [Role::Dropper, Role::Collector] {
            let dir = folder(d.path(), role, run);
            for f in ["generations.csv", "population.json", "best/gen-0002.genome"] {
                bytes.extend(std::fs::read(dir.join(f)).unwrap());
            }
        }
    }
    assert_eq!(hash(&bytes), FROZEN_RUN, "the tiny coevolution run changed");
}

const FROZEN_SEEDS: u64 = 0x3283c795efba779c;
const FROZEN_RUN: u64 = 0x620968f80e601d96;

#[test]
fn with_reevaluated_champions_each_population_writes_its_champion_as_the_partner() {
    let mut s = setup(2);
    s.config.evolution.reevaluate = 2;
    s.config.evolution.reevaluate_top = 2;
    let s = s.config.validate("test", None).unwrap();
    let d = tempfile::tempdir().unwrap();
    study(&s, d.path(), 2);
    for role in [Role::Dropper, Role::Collector] {
        let dir = folder(d.path(), role, 1);
        let text = std::fs::read_to_string(best_path(&dir, 1)).unwrap();
        assert!(text.contains("# champion: mean fitness"), "{text}");
        // Each generation counts the population and its candidates' fresh trials.
        let rows = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
        assert!(rows.lines().skip(1).all(|l| l.ends_with(",10")), "{rows}");
    }
}
