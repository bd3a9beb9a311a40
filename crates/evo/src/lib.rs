//! `evo`: genomes, the neural controller, the evolutionary algorithm (docs/model.md) and the
//! [`Evaluator`] abstraction that hides whether fitness is computed on local threads or on
//! a cluster ([`distributed`]: batching and the worker loop over any message transport).
//!
//! Nothing here knows about the arena: a fitness function is anything implementing
//! [`FitnessFn`]. No IO apart from parsing and formatting genome text held in memory.

pub mod cmaes;
pub mod distributed;
pub mod ea;
pub mod eigen;
pub mod es;
pub mod evaluator;
pub mod genome;
pub mod network;
pub mod optimiser;
pub mod seed;

pub use ea::{EaParams, GenerationStats};
pub use evaluator::{EvalError, EvalKey, Evaluator, FitnessFn, LocalEvaluator, Task};
pub use genome::{Genome, GenomeError};
pub use network::{Controller, Layout, Network, Subtasks};
pub use optimiser::{Algorithm, OptimiserState};
