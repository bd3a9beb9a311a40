//! Replays: re-simulating one evaluation or post-evaluation trial exactly as it was scored,
//! and writing it as a self-contained HTML player, a trajectory (`PAGE.csv`, robots;
//! `PAGE.objects.csv`, objects) and occupancy heatmaps.
//!
//! The page inlines its data (JSON) and its player (`replay/player.js`, included at build
//! time); it loads nothing from the network and works from `file://`. Videos (GIF, MP4)
//! are drawn from the same recording by [`video`]. Each frame goes to a [`FrameSink`] once
//! complete; a [`ReplayWriter`] writes the page and trajectory frame by frame, so a
//! replay written while it runs keeps no frame (a swarm's long trial needs memory for one
//! frame). The files never depend on whether they were streamed.
//!
//! A recording never changes what it records: the robots' motor outputs are recomputed
//! from the recorded readings with a copy of their networks, and the IR hits are the
//! noise-free geometry ([`sim::World::ir_hits`]), which draws no noise.
//!
//! The module is split by concern, and everything public is re-exported here:
//!
//! | file | concern |
//! |---|---|
//! | `recording.rs` | what a recording holds ([`Recording`], [`Frame`], [`ArenaInfo`]) and the recorder that fills it frame by frame |
//! | `trial.rs` | which trial to re-simulate (genome headers, study teams, trial checks) and re-simulating it into a recording |
//! | `page.rs` | the HTML player page, written frame by frame around its inlined data |
//! | `trajectory.rs` | the trajectory CSV files (robots, objects) |
//! | `writer.rs` | writing a replay's files, whole or while it is recorded ([`ReplayWriter`]), and the page size limit |
//! | `heatmap.rs` | occupancy heatmaps of one or more recordings |
//! | `video.rs` | GIF and MP4 videos of a recording |
//!
//! Nothing here decides a score or draws a random number the scored trial did not draw:
//! a replay re-simulates with the seeds of the evaluation it names, and writing never
//! feeds back into the simulation.

mod heatmap;
mod page;
mod recording;
#[cfg(test)]
mod tests;
mod trajectory;
mod trial;
pub mod video;
mod writer;

use crate::files::FileError;

pub use heatmap::{positions_by_role, write_heatmap, write_team_heatmap};
pub use page::{html, html_with, write_html, PageOptions, PLAYER_JS};
pub use recording::{ArenaInfo, Frame, FrameSink, Recording};
pub use trajectory::{
    trajectory_paths, write_objects_csv, write_trajectory_csv, INPUT_COLUMNS, OBJECT_COLUMNS,
};
pub use trial::{
    check_trial, evaluation_frames, find_team, record_evaluation, record_evaluation_with,
    record_team_trial, record_team_trial_with, record_world, team_trial_frames, GenomeHeader,
};
pub use writer::{
    page_size_warning, write, write_ticking, write_with, ReplayWriter, PAGE_LIMIT_BYTES,
};

/// Errors of a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A team name that is not team notation or names runs the study lacks.
    #[error(transparent)]
    Team(#[from] crate::team::TeamError),
    /// Trial index out of range.
    #[error("trial {trial} does not exist: the study has {trials} trials per team (0..={last})")]
    NoSuchTrial {
        /// Requested trial.
        trial: usize,
        /// Trials per team.
        trials: usize,
        /// Last valid index.
        last: usize,
    },
    /// Placement failed.
    #[error("start placement failed: {0}")]
    Placement(#[from] sim::PlacementError),
    /// File problem.
    #[error(transparent)]
    File(#[from] FileError),
    /// Heatmap drawing problem.
    #[error(transparent)]
    Figure(#[from] crate::figures::FigureError),
    /// Video export problem.
    #[error(transparent)]
    Video(#[from] video::VideoError),
    /// Replays re-simulate the kinematic level only.
    #[error(
        "replays re-simulate the kinematic level; this configuration sets model.fidelity = \"dynamic\" (set it to \"kinematic\" to replay the kinematic level)"
    )]
    DynamicLevel,
}
