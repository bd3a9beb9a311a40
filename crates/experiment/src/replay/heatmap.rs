//! Occupancy heatmaps: the robots' positions of one or more recordings by role, drawn
//! with the figure module.
//!
//! It only reads recordings; it never re-simulates.

use std::path::Path;

use sim::Role;

use super::recording::{ArenaInfo, Recording};
use super::trial::record_team_trial;
use super::ReplayError;
use crate::config::Setup;
use crate::post_eval::Team;

/// Robot positions per role over one or more recordings, for heatmaps.
pub fn positions_by_role(recs: &[Recording]) -> Vec<(Role, Vec<(f64, f64)>)> {
    let mut out = Vec::new();
    for rec in recs {
        add_positions(&mut out, rec);
    }
    out
}

/// Appends the robot positions of `rec` to `acc`, per role (roles in order of appearance).
pub(super) fn add_positions(acc: &mut Vec<(Role, Vec<(f64, f64)>)>, rec: &Recording) {
    for (i, &role) in rec.roles.iter().enumerate() {
        if !acc.iter().any(|(r, _)| *r == role) {
            acc.push((role, Vec::new()));
        }
        let at = acc
            .iter()
            .position(|(r, _)| *r == role)
            .expect("just added");
        acc[at]
            .1
            .extend(rec.frames.iter().map(|f| (f.robots[i].0, f.robots[i].1)));
    }
}

/// Writes the occupancy heatmap of the robots in `recs` (one panel per role) to `path`.
pub fn write_heatmap(recs: &[Recording], path: &Path, what: &str) -> Result<(), ReplayError> {
    let Some(first) = recs.first() else {
        return Ok(());
    };
    heatmap_of(&first.arena, positions_by_role(recs), path, what)
}

/// Writes the occupancy heatmap of `team` over all post-evaluation trials of the study to
/// `path`, recording one trial at a time and keeping only the robots' positions (so a big
/// team's trials need not fit in memory as recordings). Returns the number of trials.
pub fn write_team_heatmap(
    setup: &Setup,
    team: &Team,
    objects: Option<usize>,
    path: &Path,
) -> Result<usize, ReplayError> {
    let trials = setup.config.posteval.trials;
    let mut acc = Vec::new();
    let mut arena = None;
    for k in 0..trials {
        let rec = record_team_trial(setup, team, k, objects)?;
        add_positions(&mut acc, &rec);
        arena.get_or_insert(rec.arena);
    }
    let what = format!("team {}, {trials} post-evaluation trials", team.name);
    if let Some(a) = arena {
        heatmap_of(&a, acc, path, &what)?;
    }
    Ok(trials)
}

pub(super) fn heatmap_of(
    a: &ArenaInfo,
    positions: Vec<(Role, Vec<(f64, f64)>)>,
    path: &Path,
    what: &str,
) -> Result<(), ReplayError> {
    let outline = crate::figures::ArenaOutline {
        length: a.length,
        width: a.width,
        borders: a.borders,
    };
    let panels: Vec<crate::figures::Occupancy> = positions
        .into_iter()
        .map(|(role, positions)| crate::figures::Occupancy {
            title: format!("{role} ({what})"),
            positions,
        })
        .collect();
    crate::figures::heatmap(path, &outline, &panels)?;
    Ok(())
}
