//! Speed-up state: everything that makes the world fast and nothing that makes it what it
//! is. Removing any part of it (see [`SpeedUps`]) changes no bit of any state or reading,
//! only the speed; the tests run every combination against frozen hashes.
//!
//! - `near`: the positional index, the one boundary for "which bodies are near here" —
//!   all pairs, the uniform grids (`grid`) or the per-robot neighbour lists
//!   (`neighbours`). Nothing outside `near` names the grid or the lists.
//! - `wake`: per kind of contact check, the bodies whose check may find something, and the
//!   journal that ends a contact phase once a pass changed nothing (grid).
//! - `clearance`: the certificate that skips robot passes which provably find nothing (all
//!   pairs).
//! - scratch and memos of the step and the sensors.
//!
//! This module never moves a body and never draws noise. Its caches are invalidated by
//! events, each in one function of `world` (a body added, a pick, a release, the broad
//! phase set); the step's stages report what they moved through the move functions of
//! `world`, which keep every cache here current.

pub(crate) mod clearance;
pub(crate) mod grid;
pub(crate) mod near;
pub(crate) mod neighbours;
pub(crate) mod wake;

use crate::bodies::{Object, Robot};
use crate::params::WorldConfig;
use clearance::Clearance;
use near::Index;
use wake::{Active, Journal, Wake};

/// Which broad phase a world uses for contacts, sensors and grasping.
///
/// Both give bit-identical results (tested); they differ only in speed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BroadPhase {
    /// The grid once a world holds at least [`GRID_MIN_BODIES`] bodies (robots and
    /// objects), all pairs below.
    #[default]
    Auto,
    /// Test every pair of bodies: cheapest for a few bodies, cost per robot grows with N.
    AllPairs,
    /// Uniform grids over the arena: cost per robot stays flat as N grows.
    Grid,
}

/// Number of bodies (robots + objects) from which [`BroadPhase::Auto`] uses the grid.
pub const GRID_MIN_BODIES: usize = 24;

/// Slack added to every grid query, m: far larger than the rounding of the coordinates,
/// so a body that passes a test of the all-pairs code is always among the candidates.
pub(crate) const QUERY_MARGIN: f64 = 1e-6;

/// Bodies gathered as IR candidates before a scene counts as crowded (then every body
/// within reach is tested against every ray).
pub(crate) const IR_NEAR_MAX: usize = 16;

/// The speed-ups that can be switched off, one by one (all on by default). None changes a
/// result: they exist so that tests can run every combination against the same frozen
/// outputs, and benchmarks can measure what each is worth. The broad phase is chosen
/// separately ([`crate::World::set_broad_phase`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SpeedUps {
    /// Run `step` and `observe_into` in their copies compiled for x86-64-v3 when the CPU
    /// has the features (`cpu::has_v3`).
    pub v3: bool,
    /// All pairs: skip robot passes the clearance certificate proves find nothing.
    pub clearance: bool,
    /// All pairs: skip an objects pass when the last one found nothing and no free object
    /// moved since (it would find nothing again).
    pub settled_objects: bool,
    /// Grid: per-robot neighbour lists built once per control step.
    pub neighbour_lists: bool,
    /// Grid: visit only the contact checks that may find something (off: every check of
    /// every pass, every object in sliding).
    pub woken_sets: bool,
    /// Grid: end a contact phase after a pass that changed nothing.
    pub pass_journal: bool,
    /// IR: gather the bodies within reach once per reading (off: every ray tests every
    /// candidate body).
    pub ir_prefilter: bool,
    /// LiDAR: a robot 1.5 radii away or more is tested only against the three sectors
    /// nearest its bearing (off: all eight).
    pub lidar_near_bearing: bool,
    /// Kinematics: reuse a sub-step's half-turn sine and cosine at a steady turning rate.
    pub turn_memo: bool,
}

impl SpeedUps {
    /// Every speed-up on (the default).
    pub const ALL: SpeedUps = SpeedUps {
        v3: true,
        clearance: true,
        settled_objects: true,
        neighbour_lists: true,
        woken_sets: true,
        pass_journal: true,
        ir_prefilter: true,
        lidar_near_bearing: true,
        turn_memo: true,
    };

    /// Every speed-up off.
    pub const NONE: SpeedUps = SpeedUps {
        v3: false,
        clearance: false,
        settled_objects: false,
        neighbour_lists: false,
        woken_sets: false,
        pass_journal: false,
        ir_prefilter: false,
        lidar_near_bearing: false,
        turn_memo: false,
    };
}

impl Default for SpeedUps {
    fn default() -> SpeedUps {
        SpeedUps::ALL
    }
}

/// The speed-up state of one world (see the module docs).
#[derive(Clone, Debug)]
pub(crate) struct Accel {
    /// Which speed-ups are on.
    pub(crate) speed_ups: SpeedUps,
    /// The broad phase asked for.
    pub(crate) broad_phase: BroadPhase,
    /// Whether the grid answers queries now (`World::choose_broad_phase`).
    pub(crate) grid_on: bool,
    /// `step` and `observe_into` run their x86-64-v3 copies.
    pub(crate) v3: bool,
    /// The positional index: grids and neighbour lists.
    pub(crate) index: Index,
    /// Grid: which contact checks of the running resolution may find something.
    pub(crate) wake: Wake,
    /// Grid: the objects that may slide in the next sub-step (a superset of the free
    /// objects on the slope or still moving: every object that moves otherwise is added
    /// by `World::object_moved`), so sliding does not visit every object.
    pub(crate) may_slide: Active,
    /// Grid: the objects that slid in this sub-step and their x after sliding.
    pub(crate) slid: Vec<(u32, f64)>,
    /// Grid: what the running contact pass moved.
    pub(crate) journal: Journal,
    /// All pairs: the certificate that lets contact passes that find nothing be skipped.
    pub(crate) clearance: Clearance,
    /// Per robot, the last half-turn angle of a sub-step and its (sin, cos): consecutive
    /// sub-steps at a steady turning rate reuse them (the same numbers, not recomputed).
    pub(crate) half_turns: Vec<(f64, f64, f64)>,
    /// Scratch: object abscissae after free sliding, before the sub-step's contacts.
    pub(crate) x_before: Vec<f64>,
    /// Scratch: the bodies within reach of a robot's IR rays (x, y, radius).
    pub(crate) ir_near: Vec<(f64, f64, f64)>,
}

impl Accel {
    pub(crate) fn new() -> Accel {
        Accel {
            speed_ups: SpeedUps::ALL,
            broad_phase: BroadPhase::Auto,
            grid_on: false,
            v3: cpu::has_v3(),
            index: Index::default(),
            wake: Wake::default(),
            may_slide: Active::default(),
            slid: Vec::new(),
            journal: Journal::default(),
            clearance: Clearance::default(),
            half_turns: Vec::new(),
            x_before: Vec::new(),
            ir_near: Vec::with_capacity(IR_NEAR_MAX),
        }
    }

    /// After bodies were added, the broad phase or the speed-ups were set: decides
    /// `grid_on` and voids what described the old bodies (the certificate, the lists).
    pub(crate) fn bodies_changed(&mut self, bodies: usize) {
        self.clearance.valid = false;
        self.index.void_lists(self.speed_ups.neighbour_lists);
        self.grid_on = match self.broad_phase {
            BroadPhase::Auto => bodies >= GRID_MIN_BODIES,
            BroadPhase::AllPairs => false,
            BroadPhase::Grid => true,
        };
        self.v3 = self.speed_ups.v3 && cpu::has_v3();
    }

    /// Makes sure the grids exist and hold every body; a rebuild wakes every check and
    /// every object's sliding.
    #[inline(always)]
    pub(crate) fn ensure_grids(&mut self, cfg: &WorldConfig, robots: &[Robot], objects: &[Object]) {
        if self.index.rebuild_if_stale(cfg, robots, objects) {
            self.wake.all(robots.len(), objects.len(), true);
            self.may_slide.fill(objects.len());
        }
    }
}
