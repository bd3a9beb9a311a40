// Shared helpers for the simulator's integration tests.
#![allow(dead_code)]

use sim::{ArenaParams, RobotParams, SensorParams, World, WorldConfig};

/// The study's defaults with all noise switched off.
pub fn noiseless() -> WorldConfig {
    WorldConfig::new(
        ArenaParams::default(),
        RobotParams::default(),
        SensorParams::default().noiseless(),
    )
    .unwrap()
}

pub fn world() -> World {
    World::new(noiseless(), 1)
}

pub const R: f64 = 0.171;
pub const RO: f64 = 0.10;
