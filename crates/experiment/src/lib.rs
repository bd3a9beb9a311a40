//! `experiment`: everything between the simulator and the command line — configuration,
//! behaviours and fitness, evolution runs with checkpoints, post-evaluation, studies,
//! statistics, figures and replays. All of atta's file IO lives here or in the binary.

pub mod behaviour;
pub mod bench;
pub mod coevolution;
pub mod config;
pub mod env;
pub mod episode;
pub mod figures;
pub mod files;
pub mod frame;
pub mod inference;
pub mod level;
pub mod limits;
pub mod overrides;
pub mod partition;
pub mod post_eval;
pub mod replay;
pub mod report;
pub mod run;
pub mod spelling;
pub mod starts;
pub mod stats;
pub mod study;
pub mod subtasks;
pub mod team;

pub use config::{load_setup, Config, ConfigFileError, Setup, DEFAULT_TOML};
