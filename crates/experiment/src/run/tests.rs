//! Tests of run folders: lockstep equals runs one after another, the history's two forms,
//! checked reads around edited files, and re-evaluated champions.

use super::*;
use std::collections::BTreeMap;
use std::path::Path;

use evo::{EvalKey, Evaluator, GenerationStats, Task};

use super::folder::{read_best, read_json};
use crate::config::{Config, Setup};

fn setup(generations: usize) -> Setup {
    let mut c = Config::default();
    c.evolution.population = 6;
    c.evolution.generations = generations;
    c.dropper.eval_time = 5.0;
    c.validate("test", None).unwrap()
}

fn evaluator(setup: &Setup, threads: usize) -> impl Evaluator {
    let f = crate::behaviour::BehaviourFitness::new(setup, Role::Dropper, 5);
    evo::LocalEvaluator::new(f, threads).unwrap()
}

fn spec(run: u64) -> RunSpec {
    RunSpec::new(Role::Dropper, run, 5)
}

/// Every file below `dir` but `timing.csv`, by relative path.
fn files_of(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else if e.file_name() != "timing.csv" {
                let rel = p.strip_prefix(base).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn lockstep_runs_write_the_same_files_as_runs_one_after_another() {
    let d = tempfile::tempdir().unwrap();
    let s3 = setup(3);
    let mut ev = evaluator(&s3, 2);
    for k in 1..=3 {
        let dir = d.path().join(format!("seq/run-{k}"));
        evolve(&s3, &spec(k), &dir, &mut ev, Existing::Refuse, &mut ()).unwrap();
    }
    // Run 2 is one generation ahead when the lockstep starts (as after a kill).
    let s1 = setup(1);
    let runs: Vec<(RunSpec, PathBuf)> = (1..=3)
        .map(|k| (spec(k), d.path().join(format!("lock/run-{k}"))))
        .collect();
    evolve(
        &s1,
        &runs[1].0,
        &runs[1].1,
        &mut ev,
        Existing::Refuse,
        &mut (),
    )
    .unwrap();

    struct Count(Vec<(u64, usize)>);
    impl Progress for Count {
        fn start(&mut self, first: usize, total: usize) {
            self.0.push((first as u64, total));
        }
        fn generation(&mut self, s: &GenerationStats) {
            self.0.push((u64::MAX, s.generation));
        }
    }
    let mut seen = Count(Vec::new());
    let results = evolve_lockstep(&s3, &runs, &mut ev, Existing::Resume, &mut seen).unwrap();
    assert_eq!(
        results.iter().map(|r| r.evaluated_now).collect::<Vec<_>>(),
        vec![3, 2, 3]
    );
    // start once, then 3 + 2 + 3 generations.
    assert_eq!(seen.0[0], (0, 3));
    assert_eq!(seen.0.len(), 1 + 8);
    for k in 1..=3 {
        let (a, b) = (
            d.path().join(format!("seq/run-{k}")),
            d.path().join(format!("lock/run-{k}")),
        );
        let (fa, fb) = (files_of(&a), files_of(&b));
        assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
        for (name, bytes) in &fa {
            assert!(bytes == &fb[name], "run {k}: {} differs", name.display());
        }
    }
    // The runs are really different runs (the keys carry the run number).
    let best = |k: u64| std::fs::read(d.path().join(format!("seq/run-{k}/population.json")));
    assert_ne!(best(1).unwrap(), best(2).unwrap());
    // Finished runs in lockstep: nothing to do, nothing changes.
    let before = files_of(&d.path().join("lock"));
    let again = evolve_lockstep(&s3, &runs, &mut ev, Existing::Resume, &mut ()).unwrap();
    assert!(again.iter().all(|r| r.evaluated_now == 0));
    assert_eq!(before, files_of(&d.path().join("lock")));
}

#[test]
fn history_bin_holds_the_exact_statistics_and_renders_to_generations_csv() {
    let h: Vec<GenerationStats> = [0.1 + 0.2, -0.0, 1e-300, f64::MAX]
        .iter()
        .enumerate()
        .map(|(g, &v)| GenerationStats {
            generation: g,
            best: v,
            mean: v / 3.0,
            median: -v,
            worst: 0.0,
            evaluations: 7 + g,
        })
        .collect();
    let bin = history_bin(&h);
    assert_eq!(bin.len(), 16 + 4 * HISTORY_RECORD);
    let back = parse_history(&bin, 4).unwrap();
    for (a, b) in h.iter().zip(&back) {
        assert_eq!(a.best.to_bits(), b.best.to_bits());
        assert_eq!(a.median.to_bits(), b.median.to_bits());
        assert_eq!(a.mean.to_bits(), b.mean.to_bits());
    }
    assert_eq!(
        generations_csv(&back, Levels::kinematic()),
        generations_csv(&h, Levels::kinematic())
    );
    // A prefix: the first records only; too few, a wrong magic or a record out of
    // place: none.
    assert_eq!(parse_history(&bin, 2).unwrap(), h[..2].to_vec());
    assert!(parse_history(&bin[..bin.len() - 1], 4).is_none());
    assert!(parse_history(&bin[1..], 1).is_none());
    let mut swapped = bin.clone();
    swapped[16] = 1;
    assert!(parse_history(&swapped, 1).is_none());
}

#[test]
fn lockstep_refuses_runs_of_different_seeds() {
    let d = tempfile::tempdir().unwrap();
    let s = setup(1);
    let mut ev = evaluator(&s, 1);
    let other = RunSpec { seed: 6, ..spec(2) };
    let runs = vec![(spec(1), d.path().join("a")), (other, d.path().join("b"))];
    let err = evolve_lockstep(&s, &runs, &mut ev, Existing::Refuse, &mut ()).unwrap_err();
    assert!(matches!(err, RunError::MixedLockstep { .. }), "{err}");
    assert!(err.to_string().contains("seed 6"), "{err}");
    assert!(!d.path().join("a").exists());
}

/// A cheap fitness that depends on the genome, the run, the generation and the
/// behaviour: of `Some(role)`, or (`None`) of the behaviour a tagged key names.
struct Synthetic(Option<Role>);

impl evo::FitnessFn for Synthetic {
    fn fitness(&self, genome: &Genome, key: EvalKey) -> f64 {
        let (role, key) = match self.0 {
            Some(r) => (r, key),
            None => crate::behaviour::untag_key(key).expect("a tagged key"),
        };
        let sum: f64 = genome.0.iter().take(5).sum();
        sum * (1.0 + crate::behaviour::role_index(role) as f64)
            + key.run as f64 * 0.01
            + key.generation as f64 * 0.001
    }
}

#[test]
fn a_lockstep_of_all_behaviours_writes_the_files_of_each_behaviour_alone() {
    let d = tempfile::tempdir().unwrap();
    let mut c = Config::default();
    c.evolution.population = 5;
    c.evolution.generations = 3;
    let s3 = c.validate("test", None).unwrap();
    let run = |role, run| RunSpec::new(role, run, 5);
    let specs = [
        run(Role::Generalist, 1),
        run(Role::Dropper, 1),
        run(Role::Dropper, 2),
        run(Role::Collector, 1),
    ];
    let name = |sp: &RunSpec| format!("{}-{}", sp.role, sp.run);
    for sp in &specs {
        let mut ev = evo::LocalEvaluator::new(Synthetic(Some(sp.role)), 1).unwrap();
        let dir = d.path().join("seq").join(name(sp));
        evolve(&s3, sp, &dir, &mut ev, Existing::Refuse, &mut ()).unwrap();
    }
    let runs: Vec<(RunSpec, PathBuf)> = specs
        .iter()
        .map(|sp| (*sp, d.path().join("lock").join(name(sp))))
        .collect();
    // The second dropper run is one generation ahead (as after a kill).
    let mut c1 = c.clone();
    c1.evolution.generations = 1;
    let s1 = c1.validate("test", None).unwrap();
    let mut ev = evo::LocalEvaluator::new(Synthetic(Some(Role::Dropper)), 1).unwrap();
    evolve(
        &s1,
        &runs[2].0,
        &runs[2].1,
        &mut ev,
        Existing::Refuse,
        &mut (),
    )
    .unwrap();

    struct Count(Vec<(Role, usize)>);
    impl Progress for Count {
        fn run_generation(&mut self, spec: &RunSpec, s: &GenerationStats) {
            self.0.push((spec.role, s.generation));
        }
    }
    let mut seen = Count(Vec::new());
    let mut ev = evo::LocalEvaluator::new(Synthetic(None), 2).unwrap();
    let results = evolve_lockstep(&s3, &runs, &mut ev, Existing::Resume, &mut seen).unwrap();
    assert_eq!(
        results.iter().map(|r| r.evaluated_now).collect::<Vec<_>>(),
        vec![3, 3, 2, 3]
    );
    assert_eq!(seen.0.len(), 11);
    let droppers = seen.0.iter().filter(|(r, _)| *r == Role::Dropper).count();
    assert_eq!(droppers, 5);
    for sp in &specs {
        let (a, b) = (
            files_of(&d.path().join("seq").join(name(sp))),
            files_of(&d.path().join("lock").join(name(sp))),
        );
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
        for (k, v) in &a {
            assert!(b[k] == *v, "{}: {} differs", name(sp), k.display());
        }
    }
    // The behaviours' statistics differ: each task reached its own behaviour's fitness.
    let csv = |n: &str| std::fs::read(d.path().join("lock").join(n).join("generations.csv"));
    assert_ne!(csv("generalist-1").unwrap(), csv("collector-1").unwrap());
}

#[test]
fn a_wrong_fitness_count_is_an_error_not_a_panic() {
    struct Short;
    impl Evaluator for Short {
        fn evaluate(&mut self, tasks: &[Task<'_>]) -> Result<Vec<f64>, evo::EvalError> {
            Ok(vec![0.0; tasks.len() - 1])
        }
        fn parallelism(&self) -> usize {
            1
        }
    }
    let d = tempfile::tempdir().unwrap();
    let s = setup(2);
    let err = evolve(
        &s,
        &spec(1),
        d.path(),
        &mut Short,
        Existing::Refuse,
        &mut (),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "evaluation returned 5 fitnesses for 6 tasks"
    );
}

#[test]
fn a_checked_history_reads_around_an_edited_generations_csv_and_names_it() {
    let d = tempfile::tempdir().unwrap();
    let s = setup(2);
    let dir = d.path().join("run-1");
    assert!(checked_history(&dir, &s, &spec(1)).unwrap().is_none());
    evolve(
        &s,
        &spec(1),
        &dir,
        &mut evaluator(&s, 1),
        Existing::Refuse,
        &mut (),
    )
    .unwrap();
    let h = checked_history(&dir, &s, &spec(1)).unwrap().unwrap();
    assert!(h.finished && h.stale.is_empty());
    assert_eq!(h.history, verify(&dir, &s, &spec(1)).unwrap().history);
    assert_eq!(h.history.len(), 2);
    // Edited: the sealed copy is read, and the edited file named.
    let csv = dir.join("generations.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, text.replacen("\n1,", "\n1,99", 1)).unwrap();
    let edited = checked_history(&dir, &s, &spec(1)).unwrap().unwrap();
    assert_eq!(edited.history, h.history);
    assert_eq!(edited.stale, vec![Derived::GenerationsCsv]);
    let note = stale_note(&dir, Derived::GenerationsCsv);
    assert!(
        note.contains("run-1/generations.csv was changed") && note.contains("history.bin"),
        "{note}"
    );
    // Nothing left to trust: an error naming the file.
    std::fs::write(dir.join(HISTORY), b"atta history v1\n").unwrap();
    let err = checked_history(&dir, &s, &spec(1)).unwrap_err().to_string();
    assert!(
        err.contains("run-1/generations.csv was changed after the run wrote it"),
        "{err}"
    );
    // Another run's folder is refused.
    assert!(checked_history(&dir, &s, &spec(2)).is_err());
}

#[test]
fn reevaluated_champions_are_the_best_mean_over_fresh_trials() {
    let d = tempfile::tempdir().unwrap();
    let setup_of = |generations: usize| {
        let mut c = Config::default();
        c.evolution.population = 6;
        c.evolution.generations = generations;
        c.evolution.reevaluate = 3;
        c.evolution.reevaluate_top = 3;
        c.collector.eval_time = 40.0;
        c.validate("test", None).unwrap()
    };
    let s3 = setup_of(3);
    let f = crate::behaviour::BehaviourFitness::new(&s3, Role::Collector, 5);
    let mut ev = evo::LocalEvaluator::new(f.clone(), 2).unwrap();
    let spec = |run| RunSpec::new(Role::Collector, run, 5);
    let a = d.path().join("a");
    evolve(&s3, &spec(1), &a, &mut ev, Existing::Refuse, &mut ()).unwrap();
    // Each generation counts its population and the candidates' fresh trials.
    let csv = std::fs::read_to_string(a.join("generations.csv")).unwrap();
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",15")), "{csv}");
    // The final champion, recomputed: the 3 best of the last generation, each on
    // trials 1..=3 of its own key; the best mean (first on ties) is the best genome.
    let cp: Checkpoint = read_json(&a.join("checkpoint.json")).unwrap();
    let fitness: Vec<f64> = cp.evaluated.individuals.iter().map(|i| i.fitness).collect();
    let mut order: Vec<usize> = (0..6).collect();
    order.sort_by(|&x, &y| fitness[y].total_cmp(&fitness[x]).then(x.cmp(&y)));
    let means: Vec<(usize, f64)> = order[..3]
        .iter()
        .map(|&i| {
            let g = &cp.evaluated.individuals[i].genome;
            let sum: f64 = (1..=3)
                .map(|trial| {
                    let key = EvalKey {
                        run: 1,
                        generation: 2,
                        individual: i as u64,
                        trial,
                    };
                    evo::FitnessFn::fitness(&f, g, key)
                })
                .sum();
            (i, sum / 3.0)
        })
        .collect();
    let (champion, mean) = means
        .iter()
        .fold((usize::MAX, f64::NEG_INFINITY), |b, &(i, m)| {
            if m > b.1 {
                (i, m)
            } else {
                b
            }
        });
    // With this seed the re-evaluation changes the champion (not the first ranked).
    assert_ne!(champion, order[0], "{means:?}");
    let (best, text) = read_best(&a, 2, s3.layout.genome_len()).unwrap();
    assert_eq!(best, cp.evaluated.individuals[champion].genome);
    let text = String::from_utf8(text).unwrap();
    assert!(
        text.contains(&format!(
            "individual {champion}, fitness {}",
            fitness[champion]
        )) && text.contains(&format!(
            "champion: mean fitness {mean} over 3 fresh trials"
        )),
        "{text}"
    );
    // Fresh trials draw their own initial conditions.
    let key = |trial| EvalKey {
        run: 1,
        generation: 2,
        individual: 0,
        trial,
    };
    let seeds = |t| crate::behaviour::evolution_seeds(5, Role::Collector, key(t));
    assert_ne!(seeds(0).0, seeds(1).0);
    assert_ne!(seeds(1).0, seeds(2).0);
    // One thread, lockstep with another run, and a resume give the same files.
    let mut one = evo::LocalEvaluator::new(f.clone(), 1).unwrap();
    let runs: Vec<(RunSpec, PathBuf)> =
        vec![(spec(1), d.path().join("b")), (spec(2), d.path().join("c"))];
    evolve(
        &setup_of(1),
        &spec(1),
        &runs[0].1,
        &mut one,
        Existing::Refuse,
        &mut (),
    )
    .unwrap();
    evolve_lockstep(&s3, &runs, &mut one, Existing::Resume, &mut ()).unwrap();
    assert_eq!(files_of(&a), files_of(&runs[0].1));
    assert_ne!(files_of(&a), files_of(&runs[1].1));
    // Without re-evaluation the best is the best single evaluation, as before.
    let mut c = setup_of(3).config;
    c.evolution.reevaluate = 0;
    let plain = c.validate("test", None).unwrap();
    let p = d.path().join("plain");
    evolve(&plain, &spec(1), &p, &mut ev, Existing::Refuse, &mut ()).unwrap();
    let csv = std::fs::read_to_string(p.join("generations.csv")).unwrap();
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",6")), "{csv}");
    let text = std::fs::read_to_string(p.join("best/gen-0000.genome")).unwrap();
    assert!(!text.contains("champion"));
}
