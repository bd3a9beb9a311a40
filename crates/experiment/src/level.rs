//! Fidelity levels: which world an evaluation runs in. The *kinematic* level is `sim`
//! (the default, the model of docs/model.md); the *dynamic* level is the rigid-body world
//! of the `dynamic` crate (docs/model.md, "The dynamic level"). Both sit behind one world
//! interface, [`Foraging`], that episodes drive: the same genome, the same 21 inputs in the
//! same order, the same start conditions (a dynamic world starts from the kinematic start
//! world the usual placement builds) and the same score (objects in an area at the end).
//!
//! Never does IO.

use serde::{Deserialize, Serialize};
use sim::{Area, Command, N_INPUTS};

pub use crate::episode::Foraging;

/// Which world simulates evaluations (`model.fidelity`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// The 2D kinematic world (`sim`).
    #[default]
    Kinematic,
    /// The 3D rigid-body world (`dynamic`, on rapier3d).
    Dynamic,
}

impl Fidelity {
    /// The level's name, as in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Kinematic => "kinematic",
            Fidelity::Dynamic => "dynamic",
        }
    }
}

impl std::fmt::Display for Fidelity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The `[model]` section: the fidelity level (written only when not the default).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// `"kinematic"` (default) or `"dynamic"`.
    pub fidelity: Fidelity,
}

/// The level an evaluation runs at, with its parameters.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Level {
    /// The kinematic world.
    #[default]
    Kinematic,
    /// The rigid-body world with these physical parameters.
    Dynamic(dynamic::DynamicParams),
}

impl Level {
    /// Which level this is.
    pub fn fidelity(&self) -> Fidelity {
        match self {
            Level::Kinematic => Fidelity::Kinematic,
            Level::Dynamic(_) => Fidelity::Dynamic,
        }
    }

    /// Runs an episode from the kinematic start world `start` (its sensor noise seeded
    /// with `noise_seed`) at this level: `controllers[i]` drives robot `i` for `steps`
    /// control steps; returns the objects in `area` at the end.
    pub fn run(
        &self,
        start: sim::World,
        noise_seed: u64,
        controllers: &mut [evo::Network],
        steps: u64,
        area: Area,
    ) -> usize {
        match self {
            Level::Kinematic => {
                let mut w = start;
                crate::episode::run(&mut w, controllers, steps, &mut |_, _| {});
                w.count_in(area)
            }
            Level::Dynamic(p) => {
                let mut w = dynamic::World::from_kinematic(&start, p, noise_seed);
                crate::episode::run(&mut w, controllers, steps, &mut |_, _| {});
                w.count_in(area)
            }
        }
    }
}

impl Foraging for sim::World {
    fn robot_count(&self) -> usize {
        self.robots().len()
    }
    fn observe_into(&mut self, i: usize, out: &mut [f64; N_INPUTS]) {
        sim::World::observe_into(self, i, out)
    }
    fn step(&mut self, commands: &[Command]) {
        sim::World::step(self, commands)
    }
    fn count_in(&self, area: Area) -> usize {
        sim::World::count_in(self, area)
    }
}

impl Foraging for dynamic::World {
    fn robot_count(&self) -> usize {
        dynamic::World::robot_count(self)
    }
    fn observe_into(&mut self, i: usize, out: &mut [f64; N_INPUTS]) {
        dynamic::World::observe_into(self, i, out)
    }
    fn step(&mut self, commands: &[Command]) {
        dynamic::World::step(self, commands)
    }
    fn count_in(&self, area: Area) -> usize {
        dynamic::World::count_in(self, area)
    }
}
