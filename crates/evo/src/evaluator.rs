//! Evaluating genomes: the [`FitnessFn`] (what an evaluation is) and the [`Evaluator`]
//! (where it runs: local threads here, remote workers in [`crate::distributed`]).
//!
//! An evaluation is fully identified by its [`EvalKey`]; the fitness function derives all
//! its randomness from the key, so an evaluator may run tasks in any order, on any thread
//! or process, and the results are bit-identical.

use crate::genome::Genome;

/// Identity of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct EvalKey {
    /// Run index within the study.
    pub run: u64,
    /// Generation index.
    pub generation: u64,
    /// Individual index within the generation.
    pub individual: u64,
    /// Trial index (0 during evolution: one evaluation per individual).
    pub trial: u64,
}

/// One evaluation to do.
#[derive(Clone, Copy, Debug)]
pub struct Task<'a> {
    /// The genome.
    pub genome: &'a Genome,
    /// Its evaluation's identity.
    pub key: EvalKey,
}

/// Computes the fitness of a genome for an evaluation key. Must be a pure function of its
/// inputs (and of the fitness function's own configuration).
pub trait FitnessFn: Sync {
    /// The fitness.
    fn fitness(&self, genome: &Genome, key: EvalKey) -> f64;
}

/// Why a batch of evaluations failed (never for local evaluation).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A remote worker failed or disappeared.
    #[error("evaluation worker {worker} failed: {message}")]
    Worker {
        /// Which worker (e.g. MPI rank).
        worker: usize,
        /// What happened.
        message: String,
    },
}

/// Evaluates batches of tasks, returning fitnesses in task order.
pub trait Evaluator {
    /// Fitness of every task, in order.
    fn evaluate(&mut self, tasks: &[Task<'_>]) -> Result<Vec<f64>, EvalError>;
    /// Worker threads (or processes × threads) in use, for reports.
    fn parallelism(&self) -> usize;
}

/// Evaluation on this machine's threads with rayon.
pub struct LocalEvaluator<F> {
    fitness: F,
    pool: rayon::ThreadPool,
}

impl<F: FitnessFn> LocalEvaluator<F> {
    /// An evaluator using `threads` threads (0 = all cores).
    pub fn new(fitness: F, threads: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        Ok(LocalEvaluator { fitness, pool })
    }

    /// The fitness function.
    pub fn fitness_fn(&self) -> &F {
        &self.fitness
    }
}

/// Fitness of every task on `pool`'s threads, in task order (one task per rayon job, so
/// uneven evaluation costs balance across threads).
pub fn evaluate_on<F: FitnessFn>(
    pool: &rayon::ThreadPool,
    fitness: &F,
    tasks: &[Task<'_>],
) -> Vec<f64> {
    use rayon::prelude::*;
    pool.install(|| {
        tasks
            .par_iter()
            .with_max_len(1)
            .map(|t| fitness.fitness(t.genome, t.key))
            .collect()
    })
}

impl<F: FitnessFn> Evaluator for LocalEvaluator<F> {
    fn evaluate(&mut self, tasks: &[Task<'_>]) -> Result<Vec<f64>, EvalError> {
        Ok(evaluate_on(&self.pool, &self.fitness, tasks))
    }

    fn parallelism(&self) -> usize {
        self.pool.current_num_threads()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Sum;
    impl FitnessFn for Sum {
        fn fitness(&self, g: &Genome, key: EvalKey) -> f64 {
            g.0.iter().sum::<f64>() + key.individual as f64
        }
    }

    #[test]
    fn results_come_back_in_task_order_for_any_thread_count() {
        let genomes: Vec<Genome> = (0..50).map(|i| Genome(vec![i as f64 * 0.5])).collect();
        let tasks: Vec<Task> = genomes
            .iter()
            .enumerate()
            .map(|(i, g)| Task {
                genome: g,
                key: EvalKey {
                    run: 0,
                    generation: 0,
                    individual: i as u64,
                    trial: 0,
                },
            })
            .collect();
        let want: Vec<f64> = (0..50).map(|i| i as f64 * 1.5).collect();
        for threads in [1, 2, 3] {
            let mut e = LocalEvaluator::new(Sum, threads).unwrap();
            assert_eq!(e.evaluate(&tasks).unwrap(), want);
            assert_eq!(e.parallelism(), threads);
        }
    }
}
