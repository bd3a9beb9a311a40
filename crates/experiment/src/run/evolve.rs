//! [`evolve`]: one run's loop over [`RunState`], and the writer shared with the lockstep
//! loop, which writes a step's [`GenerationFiles`] on other threads while the next step
//! is evaluated.
//!
//! The overlap is only a schedule: the files written never depend on it (they are made
//! before the next evaluation starts and do not influence it).

use std::path::Path;
use std::time::Instant;

use evo::{Evaluator, GenerationStats};

use super::commit::rebuilt_note;
use super::state::{GenerationFiles, RunState};
use super::{Existing, Progress, RunError, RunResult, RunSpec};
use crate::config::Setup;

/// Runs `evaluate` on this thread while `pending` files are written on another one (so a
/// generation's serial file work overlaps the next generation's evaluation); returns
/// both outcomes.
pub(super) fn overlapped<R>(
    pending: Vec<GenerationFiles>,
    evaluate: impl FnOnce() -> R,
) -> (R, Result<Vec<GenerationStats>, RunError>) {
    if pending.is_empty() {
        return (evaluate(), Ok(Vec::new()));
    }
    std::thread::scope(|s| {
        let writer = s.spawn(move || write_all(pending));
        let r = evaluate();
        let written = writer
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (r, written)
    })
}

/// Writes the files of several runs, runs in parallel (up to one thread per core; each
/// run's files in their order), and returns their statistics in the given order. The
/// first error in that order wins.
pub(super) fn write_all(pending: Vec<GenerationFiles>) -> Result<Vec<GenerationStats>, RunError> {
    let n = pending.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .min(n);
    if threads <= 1 {
        return pending.into_iter().map(GenerationFiles::write).collect();
    }
    let mut groups: Vec<Vec<(usize, GenerationFiles)>> = (0..threads).map(|_| Vec::new()).collect();
    for (i, files) in pending.into_iter().enumerate() {
        groups[i % threads].push((i, files));
    }
    let mut results: Vec<Option<Result<GenerationStats, RunError>>> =
        (0..n).map(|_| None).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = groups
            .into_iter()
            .map(|group| {
                s.spawn(move || {
                    group
                        .into_iter()
                        .map(|(i, files)| (i, files.write()))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            let done = h
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            for (i, r) in done {
                results[i] = Some(r);
            }
        }
    });
    results.into_iter().flatten().collect()
}

/// Runs (or resumes) the evolution `spec` in folder `dir`.
pub fn evolve(
    setup: &Setup,
    spec: &RunSpec,
    dir: &Path,
    evaluator: &mut dyn Evaluator,
    existing: Existing,
    progress: &mut dyn Progress,
) -> Result<RunResult, RunError> {
    let mut state = RunState::open(setup, spec, dir, existing)?;
    for &d in state.rebuilt() {
        progress.note(&rebuilt_note(dir, d));
    }
    progress.start(state.generation(), setup.ea.generations);
    let mut pending = Vec::new();
    while !state.is_done() {
        let t0 = Instant::now();
        let tasks = state.tasks();
        let (fitness, written) = overlapped(pending, || evaluator.evaluate(&tasks));
        drop(tasks);
        for stats in written? {
            progress.generation(&stats);
        }
        pending = state
            .absorb(&fitness?, t0, evaluator.parallelism())?
            .into_iter()
            .collect();
        for note in pending.iter().filter_map(GenerationFiles::note) {
            progress.note(note);
        }
    }
    for files in pending {
        progress.generation(&files.write()?);
    }
    state.finish()
}
