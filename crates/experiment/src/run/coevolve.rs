//! [`coevolve`]: one coevolution run — a dropper population and a collector population,
//! each an ordinary run folder ([`RunState`]), advanced together one generation at a
//! time and evaluated as pairs ([`crate::coevolution`]: the pairing scheme and the pair
//! tasks).
//!
//! Both populations' evaluations of a generation are one batch. A generation of a
//! population needs the other population's previous generation only (its best genome,
//! read back from that folder's `best/`), so a run killed between the two populations'
//! commits resumes by evaluating the lagging population's generation alone, and every
//! file is the same as in an uninterrupted run.

use std::path::Path;
use std::time::Instant;

use evo::{EvalKey, Evaluator, Genome, Task};
use sim::Role;

use super::commit::{fresh, rebuilt_note};
use super::folder::best_path;
use super::state::{GenerationFiles, RunState};
use super::{Existing, Progress, RunError, RunResult, RunSpec};
use crate::coevolution::{pair_genome, pair_key};
use crate::config::Setup;

/// The two populations of coevolution run `run` under master seed `seed`: the dropper's,
/// then the collector's.
pub fn coevolved_specs(run: u64, seed: u64) -> [RunSpec; 2] {
    [
        RunSpec::coevolved(Role::Dropper, run, seed),
        RunSpec::coevolved(Role::Collector, run, seed),
    ]
}

/// Runs (or resumes) coevolution run `run` under master seed `seed`: the dropper
/// population in folder `dirs[0]`, the collector population in `dirs[1]`, their pair
/// tasks evaluated by `evaluator` (a [`crate::behaviour::StepFitness`] evaluator);
/// returns both runs' outcomes (dropper, collector). Reports each population's
/// generations through [`Progress::run_generation`].
pub fn coevolve(
    setup: &Setup,
    run: u64,
    seed: u64,
    dirs: [&Path; 2],
    evaluator: &mut dyn Evaluator,
    existing: Existing,
    progress: &mut dyn Progress,
) -> Result<[RunResult; 2], RunError> {
    let specs = coevolved_specs(run, seed);
    let mut states = [
        RunState::open(setup, &specs[0], dirs[0], existing)?,
        RunState::open(setup, &specs[1], dirs[1], existing)?,
    ];
    for s in &states {
        for &d in s.rebuilt() {
            progress.note(&rebuilt_note(s.dir(), d));
        }
    }
    let lowest = |states: &[RunState; 2]| states[0].generation().min(states[1].generation());
    progress.start(lowest(&states), setup.ea.generations);
    while !(states[0].is_done() && states[1].is_done()) {
        let g = lowest(&states);
        let ahead = states[0].generation().max(states[1].generation());
        if ahead > g + 1 {
            return Err(RunError::Mismatch {
                dir: dirs[0].into(),
                why: format!(
                    "its coevolving populations are {} and {} generations in ({} and {}); they can be one apart at most",
                    states[0].generation(),
                    states[1].generation(),
                    dirs[0].display(),
                    dirs[1].display()
                ),
            });
        }
        let stepping: Vec<usize> = (0..2).filter(|&i| states[i].generation() == g).collect();
        let partners: Vec<Vec<Genome>> = stepping
            .iter()
            .map(|&i| partners(setup, &specs[1 - i], states[1 - i].dir(), g))
            .collect::<Result<_, _>>()?;
        let t0 = Instant::now();
        // The files of each stepping population's finished generation (by `stepping` index).
        let mut done: Vec<Option<GenerationFiles>> = stepping.iter().map(|_| None).collect();
        // One batch per evaluation phase (two with `evolution.reevaluate`) of the populations
        // whose generation is not finished yet.
        while done.iter().any(Option::is_none) {
            let open: Vec<usize> = (0..stepping.len()).filter(|&k| done[k].is_none()).collect();
            let mut genomes: Vec<Genome> = Vec::new();
            let mut keys: Vec<EvalKey> = Vec::new();
            let mut counts = Vec::new();
            for &k in &open {
                let (i, partners) = (stepping[k], &partners[k]);
                let tasks = states[i].tasks();
                counts.push(tasks.len());
                for t in tasks {
                    // Generation 0: member j with the other's member j; then the other's best.
                    let partner = if g == 0 {
                        &partners[t.key.individual as usize]
                    } else {
                        &partners[0]
                    };
                    let role = specs[i].role;
                    genomes.push(if role == Role::Dropper {
                        pair_genome(t.genome, partner)
                    } else {
                        pair_genome(partner, t.genome)
                    });
                    keys.push(pair_key(t.key, role));
                }
            }
            let tasks: Vec<Task<'_>> = genomes
                .iter()
                .zip(&keys)
                .map(|(genome, &key)| Task { genome, key })
                .collect();
            let fitness = evaluator.evaluate(&tasks)?;
            let mut rest = fitness.as_slice();
            for (&k, n) in open.iter().zip(counts) {
                if rest.len() < n {
                    return Err(RunError::FitnessCount {
                        expected: n,
                        found: rest.len(),
                    });
                }
                let (mine, others) = rest.split_at(n);
                rest = others;
                done[k] = states[stepping[k]].absorb(mine, t0, evaluator.parallelism())?;
            }
        }
        for (files, &i) in done.into_iter().flatten().zip(&stepping) {
            if let Some(note) = files.note() {
                progress.note(note);
            }
            let stats = files.write()?;
            progress.run_generation(&specs[i], &stats);
        }
    }
    let [d, c] = states;
    Ok([d.finish()?, c.finish()?])
}

/// The partners of the members of one population in generation `g`, from the other
/// population (`other`, folder `dir`): in generation 0 the other's generation-0 members
/// (member j with member j), later the other's best genome of generation g − 1.
fn partners(setup: &Setup, other: &RunSpec, dir: &Path, g: usize) -> Result<Vec<Genome>, RunError> {
    if g == 0 {
        return Ok(fresh(setup, other).population);
    }
    let path = best_path(dir, g - 1);
    let text = std::fs::read_to_string(&path).map_err(|e| RunError::Damaged {
        path: path.clone(),
        why: e.to_string(),
    })?;
    let genome =
        Genome::parse(&text, setup.layout.genome_len()).map_err(|e| RunError::Damaged {
            path,
            why: e.to_string(),
        })?;
    Ok(vec![genome])
}
