//! Limits on sizes and counts, checked when a configuration is validated
//! (`config::Config::validate`) and by the commands before anything is allocated or
//! written (inclusive ranges). They keep every run within memory and time a workstation or
//! a cluster job can give, far above the study's values.
//!
//! Plain numbers below every other module: this module never depends on the
//! configuration, and a limit is never raised to admit a value without a measurement of
//! what it costs.

/// `evolution.population`.
pub const POPULATION: (usize, usize) = (2, 100_000);
/// `evolution.generations`.
pub const GENERATIONS: (usize, usize) = (1, 1_000_000);
/// `study.runs` (per behaviour).
pub const RUNS: (usize, usize) = (1, 10_000);
/// `posteval.trials`, `posteval.selection_trials`.
pub const TRIALS: (usize, usize) = (1, 100_000);
/// Objects of a behaviour and of the post-evaluation.
pub const OBJECTS: (usize, usize) = (0, 1_000);
/// `controller.hidden`.
pub const HIDDEN: (usize, usize) = (1, 1024);
/// Control steps of one evaluation or trial (time / control period).
pub const STEPS: u64 = 10_000_000;
/// Robots in a team (`posteval.team_size`, `evolution.team_size`, `atta team`).
pub const TEAM_SIZE: (usize, usize) = (1, 1_000);
/// Worker threads (`--threads`; 0 = all cores).
pub const THREADS: usize = 1024;
/// Genes of a full-covariance CMA-ES (its covariance holds the square of this many
/// numbers, and every generation decomposes it); larger genomes use sep-CMA-ES.
pub const CMAES_FULL_GENES: usize = 2_000;
/// Point lights of the arena (`world.lights`).
pub const LIGHTS: usize = 1_000;
/// Bytes of a configuration file (a study's file is a few kilobytes).
pub const CONFIG_BYTES: u64 = 1 << 20;
