//! `sim`: the atta foraging world (docs/model.md).
//!
//! A 2D, kinematic, deterministic simulation of the leafcutter-ant foraging arena: four
//! areas along x (nest, cache, slope, source), lights behind the nest wall, cylindrical
//! objects that slide down the slope, and TurtleBot-4-like differential-drive robots with
//! acceleration limits, emulated role-dependent grasping and 21 sensor inputs.
//!
//! This crate is pure: no IO, no threads, no global state, no clock. A step cannot fail.
//! All randomness is drawn from RNGs seeded explicitly by the caller.
//!
//! ```
//! use sim::{Area, Command, Role, World, WorldConfig};
//! use rand::SeedableRng;
//! let mut place = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let mut world = World::new(WorldConfig::spec_default(), 7);
//! world.place_robot(Area::Source, Role::Dropper, &mut place).unwrap();
//! world.place_objects(Area::Source, 7, &mut place).unwrap();
//! for _ in 0..10 {
//!     let inputs = world.observe(0);
//!     assert_eq!(inputs.len(), 21);
//!     world.step(&[Command { linear: 1.0, angular: 0.0 }]);
//! }
//! assert_eq!(world.objects_per_area().iter().sum::<usize>(), 7);
//! ```

mod accel;
pub mod arena;
mod bodies;
mod noise;
pub mod params;
pub mod placement;
pub mod sensors;
mod step;
pub mod world;

pub use accel::{BroadPhase, SpeedUps, GRID_MIN_BODIES};
pub use arena::Area;
pub use params::{ArenaParams, ConfigError, RobotParams, SensorParams, WorldConfig};
pub use placement::PlacementError;
pub use sensors::N_INPUTS;
pub use step::grasp::pick_d2;
pub use world::{Command, Object, Pose, Robot, Role, World};
