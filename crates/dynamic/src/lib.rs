//! `dynamic`: the atta foraging world as a 3D rigid-body simulation on rapier3d, the
//! *dynamic* fidelity level beside the kinematic one (`sim`).
//!
//! The same arena, areas, lights, objects, robots, sensors and grasp rules as `sim` (its
//! `WorldConfig` is the one source of truth for everything both levels share), with
//! physics where `sim` has rules: robots are rigid bodies driven by two velocity-controlled
//! wheels with torque and friction limits, they climb and descend a real inclined slope,
//! push 1 kg objects with friction against walls and each other; objects slide down the
//! slope by gravity against their friction. The physical parameters and their sources are
//! in [`DynamicParams`] and docs/model.md ("The dynamic level").
//!
//! A dynamic world starts from a kinematic start world ([`World::from_kinematic`]), so both
//! levels face the same start conditions. Like `sim`, this crate is pure: no IO, no
//! threads, no globals, no clock; a step cannot fail; the sensor noise is drawn from a
//! generator seeded by the caller.

pub mod params;
pub mod sensors;
pub mod world;

pub use params::DynamicParams;
pub use world::World;
