//! Bounded fuzzing of the readers of user-controlled files: the TOML configuration (parse
//! and validation), genome files, a run folder's `checkpoint.json` and `manifest.json`
//! (through the checks a study applies to a finished run; a checkpoint that still reads
//! but holds other values is refused by its seal), its two copies of the history
//! (`generations.csv`, `history.bin`: a mutated one is never used and is rebuilt), and the
//! seals of budget and sweep cells (`posteval.json`) and of team-size cells. A seeded
//! byte-mutation loop over valid files (flip, insert, delete, duplicate, truncate, splice
//! in tokens); every reader must return a value or an error, never panic. Deterministic:
//! the same mutations on every run.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use experiment::run::{self, Existing, RunSpec};
use experiment::Config;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::Role;

/// Interesting tokens to splice in.
const TOKENS: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "18446744073709551616",
    "\"",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    ".",
    "\n",
    "[dropper]\n",
    "eval_time = ",
    "population = ",
    "\u{0}",
    "é",
    "null",
    "true",
    "\"next_generation\": ",
    "99999999999",
];

fn mutate(rng: &mut ChaCha8Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..6) {
        let at = if b.is_empty() {
            0
        } else {
            rng.random_range(0..b.len())
        };
        match rng.random_range(0..6) {
            0 if !b.is_empty() => b[at] ^= 1 << rng.random_range(0..8),
            1 => b.insert(at, rng.next_u64() as u8),
            2 if !b.is_empty() => {
                let end = (at + rng.random_range(1..16)).min(b.len());
                b.drain(at..end);
            }
            3 if !b.is_empty() => {
                let end = (at + rng.random_range(1..64)).min(b.len());
                let piece = b[at..end].to_vec();
                let to = rng.random_range(0..=b.len());
                b.splice(to..to, piece);
            }
            4 => b.truncate(at),
            _ => {
                let t = TOKENS[rng.random_range(0..TOKENS.len())].as_bytes();
                b.splice(at..at, t.iter().copied());
            }
        }
    }
    b
}

/// Runs `read` on `iterations` mutations of `seed`; fails on the first panic, naming the
/// input.
fn fuzz(name: &str, seed: &[u8], iterations: usize, mut read: impl FnMut(&[u8])) {
    let mut rng = ChaCha8Rng::seed_from_u64(0xf022 ^ seed.len() as u64);
    for i in 0..iterations {
        let input = mutate(&mut rng, seed);
        if catch_unwind(AssertUnwindSafe(|| read(&input))).is_err() {
            panic!(
                "{name}: iteration {i} panicked on input {:?}",
                String::from_utf8_lossy(&input)
            );
        }
    }
}

#[test]
fn the_config_reader_never_panics() {
    let seeds = [
        experiment::DEFAULT_TOML.to_string(),
        Config::default().to_toml(),
        "[evolution]\npopulation = 20\n[dropper]\neval_time = 5.0\n".to_string(),
    ];
    for (k, text) in seeds.iter().enumerate() {
        fuzz(&format!("config {k}"), text.as_bytes(), 1000, |bytes| {
            let text = String::from_utf8_lossy(bytes);
            if let Ok(c) = Config::from_toml(&text, "fuzz.toml") {
                let _ = c.validate("fuzz.toml", Some(&text));
            }
        });
    }
}

fn tiny_run(dir: &Path) -> experiment::Setup {
    let mut c = Config::default();
    c.evolution.population = 4;
    c.evolution.generations = 2;
    c.dropper.eval_time = 1.0;
    let setup = c.validate("test", None).unwrap();
    let f = experiment::behaviour::BehaviourFitness::new(&setup, Role::Dropper, 1);
    let mut ev = evo::LocalEvaluator::new(f, 1).unwrap();
    run::evolve(&setup, &spec(), dir, &mut ev, Existing::Refuse, &mut ()).unwrap();
    setup
}

fn spec() -> RunSpec {
    RunSpec::new(Role::Dropper, 1, 1)
}

#[test]
fn the_genome_reader_never_panics() {
    let d = tempfile::tempdir().unwrap();
    let setup = tiny_run(d.path());
    let text = std::fs::read(d.path().join("best/gen-0001.genome")).unwrap();
    let len = setup.layout.genome_len();
    let mut parsed = 0;
    fuzz("genome", &text, 3000, |bytes| {
        if evo::Genome::parse(&String::from_utf8_lossy(bytes), len).is_ok() {
            parsed += 1;
        }
    });
    // The loop reaches both outcomes (the mutations are not all fatal).
    assert!(parsed > 0, "no mutated genome parsed");
}

#[test]
fn the_checkpoint_and_manifest_readers_never_panic() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    let setup = tiny_run(&dir);
    assert!(run::verify(&dir, &setup, &spec()).is_ok());
    for (name, iterations) in [("checkpoint.json", 400), ("manifest.json", 400)] {
        let path = dir.join(name);
        let valid = std::fs::read(&path).unwrap();
        let mut refused = 0;
        fuzz(name, &valid, iterations, |bytes| {
            std::fs::write(&path, bytes).unwrap();
            if run::verify(&dir, &setup, &spec()).is_err() {
                refused += 1;
            }
        });
        std::fs::write(&path, &valid).unwrap();
        assert!(
            refused > iterations / 2,
            "{name}: only {refused} mutations refused"
        );
    }
    // The untouched folder still checks out.
    assert!(run::verify(&dir, &setup, &spec()).is_ok());
}

#[test]
fn a_mutated_copy_of_the_history_is_never_used_and_is_rebuilt_from_the_other() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    let setup = tiny_run(&dir);
    let truth = run::verify(&dir, &setup, &spec()).unwrap().history;
    for (name, other) in [
        ("generations.csv", run::HISTORY),
        (run::HISTORY, "generations.csv"),
    ] {
        let path = dir.join(name);
        let valid = std::fs::read(&path).unwrap();
        let other_valid = std::fs::read(dir.join(other)).unwrap();
        let mut rebuilt = 0;
        fuzz(name, &valid, 400, |bytes| {
            std::fs::write(&path, bytes).unwrap();
            // Read-only: the sealed history, whatever the mutation.
            let f = run::verify(&dir, &setup, &spec()).unwrap();
            assert_eq!(f.history, truth, "{name}: the mutated values were used");
            // Locked: the mutated file is rebuilt byte for byte, the other left alone.
            let f = run::verify_locked(&dir, &setup, &spec()).unwrap();
            rebuilt += f.rebuilt.len();
            assert_eq!(std::fs::read(&path).unwrap(), valid, "{name} not rebuilt");
            assert_eq!(std::fs::read(dir.join(other)).unwrap(), other_valid);
        });
        // Nearly every mutation changes the file (a few restore it by chance).
        assert!(rebuilt > 350, "{name}: only {rebuilt} rebuilds");
    }
}

#[test]
fn a_checkpoint_that_still_reads_but_holds_other_values_is_always_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    let setup = tiny_run(&dir);
    let path = dir.join("checkpoint.json");
    let valid = std::fs::read(&path).unwrap();
    let original: run::Checkpoint = serde_json::from_slice(&valid).unwrap();
    assert!(original.seal.is_some());
    let same_values = |c: &run::Checkpoint| {
        let mut c = c.clone();
        c.seal = original.seal;
        c == original
    };
    let (mut refused, mut other_values, mut same_accepted) = (0, 0, 0);
    fuzz("checkpoint values", &valid, 600, |bytes| {
        std::fs::write(&path, bytes).unwrap();
        let parsed = serde_json::from_slice::<run::Checkpoint>(bytes).ok();
        let changed = parsed.as_ref().is_some_and(|c| !same_values(c));
        other_values += usize::from(changed);
        match run::verify(&dir, &setup, &spec()) {
            Err(_) => refused += 1,
            Ok(_) => {
                assert!(!changed, "a checkpoint with changed values was accepted");
                same_accepted += 1;
            }
        }
    });
    std::fs::write(&path, &valid).unwrap();
    eprintln!(
        "checkpoint.json: {refused} of 600 mutations refused ({other_values} read as a checkpoint with other values), {same_accepted} accepted (same values)"
    );
    assert!(other_values > 0, "no mutation kept the file readable");
    assert!(run::verify(&dir, &setup, &spec()).is_ok());
}

#[test]
fn a_budget_or_sweep_cell_counts_only_while_its_files_are_what_its_seal_says() {
    use experiment::study::budget;
    let d = tempfile::tempdir().unwrap();
    let setup = tiny_run(&d.path().join("run"));
    let g = run::final_best(&d.path().join("run"), &setup).unwrap();
    let genomes = experiment::study::posteval::Genomes {
        generalist: vec![g.clone()],
        dropper: vec![g.clone()],
        collector: vec![g],
        coevolved: Vec::new(),
    };
    let cell = d.path().join("cell");
    std::fs::create_dir_all(cell.join("posteval")).unwrap();
    let scores = b"team,trial,score\nG1,0,2\nG1,1,3\nD1+C1,0,1\nD1+C1,1,4\n".to_vec();
    std::fs::write(cell.join("posteval/scores.csv"), &scores).unwrap();
    std::fs::write(cell.join("posteval/selection.csv"), b"behaviour,run,mean\n").unwrap();
    budget::commit_cell(&cell, &genomes).unwrap();
    assert!(budget::cell_is_committed(&cell, &genomes));
    for name in ["posteval/scores.csv", "posteval.json"] {
        let path = cell.join(name);
        let valid = std::fs::read(&path).unwrap();
        let (mut refused, mut accepted) = (0, 0);
        fuzz(name, &valid, 400, |bytes| {
            std::fs::write(&path, bytes).unwrap();
            if budget::cell_is_committed(&cell, &genomes) {
                accepted += 1;
                // Only an unchanged file, or a seal that reads as the same seal.
                if name.ends_with(".csv") {
                    assert_eq!(bytes, valid, "a changed {name} was accepted");
                }
            } else {
                refused += 1;
            }
        });
        std::fs::write(&path, &valid).unwrap();
        eprintln!("cell {name}: {refused} of 400 mutations refused, {accepted} accepted");
        assert!(refused > 350, "{name}: only {refused} refused");
    }
    // Other genomes than the sealed ones: not this cell's post-evaluation.
    let mut other = genomes.clone();
    other.generalist.clear();
    assert!(!budget::cell_is_committed(&cell, &other));
}

#[test]
fn a_team_size_cell_counts_only_while_its_csv_is_what_its_seal_says() {
    use experiment::study::team_size::{self, Arena, CellSeal};
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let csv = team_size::cell_path(dir, Arena::Fixed, 2, 1);
    std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
    let valid = b"team,trial,score\nG1x2,0,2\nD1x1+C1x1,0,3\n".to_vec();
    std::fs::write(&csv, &valid).unwrap();
    let seal = CellSeal {
        scores_csv: experiment::files::Seal::of(&valid),
    };
    let seal_path = team_size::cell_seal_path(dir, Arena::Fixed, 2, 1);
    std::fs::write(&seal_path, experiment::files::pretty_json(&seal)).unwrap();
    assert_eq!(
        team_size::cell_committed(dir, Arena::Fixed, 2, 1),
        Some(true)
    );
    for path in [csv.clone(), seal_path.clone()] {
        let original = std::fs::read(&path).unwrap();
        let (mut refused, mut accepted) = (0, 0);
        fuzz("team-size cell", &original, 400, |bytes| {
            std::fs::write(&path, bytes).unwrap();
            if team_size::cell_committed(dir, Arena::Fixed, 2, 1) == Some(true) {
                accepted += 1;
                if path == csv {
                    assert_eq!(bytes, original, "a changed cell was accepted");
                }
            } else {
                refused += 1;
            }
        });
        std::fs::write(&path, &original).unwrap();
        eprintln!(
            "team-size {}: {refused} of 400 mutations refused, {accepted} accepted",
            path.file_name().unwrap().to_string_lossy()
        );
        assert!(refused > 350, "only {refused} refused");
    }
}
