//! Bounded fuzzing of the readers of user-controlled files: the TOML configuration (parse
//! and validation), genome files, a run folder's `checkpoint.json` and `manifest.json`
//! (through the checks a study applies to a finished run), and its two copies of the
//! history (`generations.csv`, `history.bin`: a mutated one is never used and is rebuilt). A seeded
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
    RunSpec {
        role: Role::Dropper,
        run: 1,
        seed: 1,
    }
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
