//! [`evolve_lockstep`]: several runs of one master seed advanced together, each step's
//! generations evaluated as one batch (behaviours interleaved and tagged when mixed).
//!
//! It never changes a run's files: each folder ends up byte-identical to [`evolve`]'s
//! (apart from `timing.csv`'s wall times), whatever the batch composition.
//!
//! [`evolve`]: super::evolve

use std::path::PathBuf;
use std::time::Instant;

use evo::{Evaluator, Task};
use rayon::prelude::*;

use super::commit::rebuilt_note;
use super::evolve::overlapped;
use super::state::{GenerationFiles, RunState};
use super::{Existing, Progress, RunError, RunResult, RunSpec};
use crate::config::Setup;

/// Runs (or resumes) several runs of one master seed in lockstep: each step evaluates the
/// next generation of every unfinished run as one batch (runs in the given order,
/// individuals in order; [`EvalKey::run`] tells them apart), then absorbs each run's share.
/// When the runs are of more than one behaviour, every task's key is tagged with its run's
/// behaviour ([`crate::behaviour::tag_key`]) and `evaluator` must evaluate such keys
/// ([`crate::behaviour::StepFitness`]): the three behaviours of a study then take one
/// batch per step instead of three. Each run's folder ends up byte-identical to
/// [`evolve`]'s (apart from `timing.csv`, whose `wall_s` is the wall time of the whole step
/// up to that run's files). Bigger batches balance better over many workers.
///
/// `progress` hears `start` once (with the earliest first generation and the largest
/// generation count) and `run_generation` for every run and generation.
pub fn evolve_lockstep(
    setup: &Setup,
    runs: &[(RunSpec, PathBuf)],
    evaluator: &mut dyn Evaluator,
    existing: Existing,
    progress: &mut dyn Progress,
) -> Result<Vec<RunResult>, RunError> {
    if let Some((first, _)) = runs.first() {
        if let Some((other, _)) = runs.iter().find(|(s, _)| s.seed != first.seed) {
            return Err(RunError::MixedLockstep {
                first: format!("{} with seed {}", first.role, first.seed),
                other: format!("{} with seed {}", other.role, other.seed),
            });
        }
    }
    let mixed = runs.iter().any(|(s, _)| s.role != runs[0].0.role);
    let mut states = runs
        .iter()
        .map(|(spec, dir)| RunState::open(setup, spec, dir, existing))
        .collect::<Result<Vec<_>, _>>()?;
    for state in &states {
        for &d in state.rebuilt() {
            progress.note(&rebuilt_note(state.dir(), d));
        }
    }
    let start = states.iter().map(RunState::generation).min().unwrap_or(0);
    progress.start(start, setup.ea.generations);
    // The files being written while the next step is evaluated, and their runs.
    let mut pending: Vec<GenerationFiles> = Vec::new();
    let mut pending_runs: Vec<RunSpec> = Vec::new();
    loop {
        let t0 = Instant::now();
        let per_run: Vec<Vec<Task>> = states.iter().map(RunState::tasks).collect();
        if per_run.iter().all(Vec::is_empty) {
            break;
        }
        let counts: Vec<usize> = per_run.iter().map(Vec::len).collect();
        // Mixed behaviours are interleaved individual by individual (run r's individual i
        // at `order` position), so a contiguous split over workers gives each a similar
        // mix of cheap and expensive evaluations; one behaviour keeps run order.
        let mut order: Vec<(usize, usize)> = Vec::new();
        let batch: Vec<Task> = if mixed {
            let longest = counts.iter().copied().max().unwrap_or(0);
            let mut slots: Vec<std::vec::IntoIter<Task>> =
                per_run.into_iter().map(Vec::into_iter).collect();
            let mut batch = Vec::with_capacity(counts.iter().sum());
            for i in 0..longest {
                for (r, tasks) in slots.iter_mut().enumerate() {
                    if let Some(t) = tasks.next() {
                        let role = states[r].spec().role;
                        order.push((r, i));
                        batch.push(Task {
                            key: crate::behaviour::tag_key(t.key, role),
                            ..t
                        });
                    }
                }
            }
            batch
        } else {
            per_run.into_iter().flatten().collect()
        };
        let (fitness, written) = overlapped(pending, || evaluator.evaluate(&batch));
        drop(batch);
        for (stats, spec) in written?.iter().zip(&pending_runs) {
            progress.run_generation(spec, stats);
        }
        let fitness = fitness?;
        if fitness.len() != counts.iter().sum::<usize>() {
            return Err(RunError::FitnessCount {
                expected: counts.iter().sum(),
                found: fitness.len(),
            });
        }
        // Each run's share of the batch; the runs absorb (rank statistics, breed) in
        // parallel, which keeps this serial step short when many runs share a batch.
        let shares: Vec<Vec<f64>> = if mixed {
            let mut shares: Vec<Vec<f64>> = counts.iter().map(|&n| vec![0.0; n]).collect();
            for (&(r, i), &f) in order.iter().zip(&fitness) {
                shares[r][i] = f;
            }
            shares
        } else {
            let mut shares = Vec::with_capacity(counts.len());
            let mut at = 0;
            for n in counts {
                shares.push(fitness[at..at + n].to_vec());
                at += n;
            }
            shares
        };
        let parallelism = evaluator.parallelism();
        let absorbed = states
            .par_iter_mut()
            .zip(shares)
            .filter(|(_, share)| !share.is_empty())
            .map(|(state, share)| {
                let spec = *state.spec();
                state.absorb(&share, t0, parallelism).map(|f| (spec, f))
            })
            .collect::<Result<Vec<_>, _>>()?;
        // Runs between a generation's evaluation and its fresh trials write nothing yet.
        (pending_runs, pending) = absorbed
            .into_iter()
            .filter_map(|(spec, f)| f.map(|f| (spec, f)))
            .unzip();
        for note in pending.iter().filter_map(GenerationFiles::note) {
            progress.note(note);
        }
    }
    for (files, spec) in pending.into_iter().zip(&pending_runs) {
        progress.run_generation(spec, &files.write()?);
    }
    states.into_iter().map(RunState::finish).collect()
}
