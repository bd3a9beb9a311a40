//! The world: the model state (configuration, robots, objects, the step count, the noise
//! RNG) and, kept apart in one field, the speed-up state (`accel`). Here the two meet: the
//! few functions that move a body or change the set of bodies, each doing all the
//! bookkeeping the speed-ups need, so no other code keeps a cache valid by hand.
//!
//! - Moves: `move_robot` (a robot and its held object, by a displacement),
//!   `move_object` (a free object), `separate_objects` (two free objects, half each),
//!   `hold` (an object snapped to the front of the robot that picks it). Kinematics and
//!   sliding integrate positions in place and report what moved in one batch
//!   (`moved_by_kinematics`, the sliding loops).
//! - Events: `bodies_added` (placement), `picked`, `released`, `set_broad_phase`,
//!   `set_speed_ups`. Each invalidates what it makes stale, in one place.
//!
//! The control step is in `step`, the readings in `sensors`, placement in `placement`.
//! This module never does IO, never draws noise, and never decides a contact.

use rand::SeedableRng;

use crate::accel::near::Reach;
use crate::accel::{Accel, BroadPhase, SpeedUps, QUERY_MARGIN};
use crate::arena::Area;
use crate::noise::NoiseRng;
use crate::params::WorldConfig;

pub use crate::bodies::{Command, Object, Pose, Robot, Role};

/// The simulated foraging arena with its robots and objects.
#[derive(Clone, Debug)]
pub struct World {
    pub(crate) cfg: WorldConfig,
    pub(crate) robots: Vec<Robot>,
    pub(crate) objects: Vec<Object>,
    pub(crate) steps: u64,
    pub(crate) rng: NoiseRng,
    /// Per object: moved since contacts were last resolved. Part of the model: a contact
    /// resolution checks a pair of objects only if one of the two moved.
    pub(crate) dirty: Vec<bool>,
    /// Speed-up state (changes no result).
    pub(crate) accel: Accel,
}

impl World {
    /// An empty world; `noise_seed` seeds the sensor-noise RNG.
    pub fn new(cfg: WorldConfig, noise_seed: u64) -> World {
        World {
            cfg,
            robots: Vec::new(),
            objects: Vec::new(),
            steps: 0,
            rng: NoiseRng::seed_from_u64(noise_seed),
            dirty: Vec::new(),
            accel: Accel::new(),
        }
    }

    /// Chooses the broad phase (default [`BroadPhase::Auto`]). Results do not depend on
    /// it, only the speed does.
    pub fn set_broad_phase(&mut self, broad_phase: BroadPhase) {
        self.accel.broad_phase = broad_phase;
        self.accel.index.mark_stale();
        self.bodies_added();
    }

    /// The broad phase chosen with [`World::set_broad_phase`].
    pub fn broad_phase(&self) -> BroadPhase {
        self.accel.broad_phase
    }

    /// Switches speed-ups on or off (default [`SpeedUps::ALL`]). Results do not depend on
    /// it, only the speed does (for tests and benchmarks).
    pub fn set_speed_ups(&mut self, speed_ups: SpeedUps) {
        self.accel.speed_ups = speed_ups;
        self.accel.index.mark_stale();
        self.bodies_added();
    }

    /// The speed-ups set with [`World::set_speed_ups`].
    pub fn speed_ups(&self) -> SpeedUps {
        self.accel.speed_ups
    }

    /// Whether contacts, sensors and grasping use the grids now.
    #[inline(always)]
    pub fn uses_grid(&self) -> bool {
        self.accel.grid_on
    }

    /// The validated configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// The robots, in the order they were added.
    pub fn robots(&self) -> &[Robot] {
        &self.robots
    }

    /// The objects, in the order they were added.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// Control steps done so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.cfg.robot.control_period
    }

    /// Number of objects whose centre is in each area, indexed by [`Area::index`]
    /// (held objects count where they are).
    pub fn objects_per_area(&self) -> [usize; 4] {
        let mut n = [0; 4];
        for o in &self.objects {
            n[self.cfg.arena.area_of(o.x).index()] += 1;
        }
        n
    }

    /// Number of objects whose centre is in `area`.
    pub fn count_in(&self, area: Area) -> usize {
        self.objects_per_area()[area.index()]
    }

    // --- Events: each invalidates what it makes stale. ---

    /// Bodies were added (or the broad phase or the speed-ups set): decides whether the
    /// grid is used and voids the certificate and the lists.
    pub(crate) fn bodies_added(&mut self) {
        let bodies = self.robots.len() + self.objects.len();
        self.accel.bodies_changed(bodies);
    }

    /// Robot `i` picked an object (already `hold`): its shape changed.
    #[inline(always)]
    pub(crate) fn picked<const GRID: bool>(&mut self, i: usize) {
        self.accel.clearance.valid = false;
        if GRID {
            // Re-links the held object too.
            self.robot_moved(i);
        }
    }

    /// Object `k` was released: a free object again, which no neighbour list knows.
    #[inline(always)]
    pub(crate) fn released<const GRID: bool>(&mut self, k: usize) {
        self.accel.clearance.valid = false;
        if GRID {
            let lists_on = self.accel.speed_ups.neighbour_lists;
            self.accel.index.void_lists(lists_on);
            // A free body again: its own checks and its neighbours' wake.
            self.object_moved(k);
        }
    }

    // --- Moves: every position change outside kinematics and sliding. ---

    /// Moves robot `i` and its held object by (dx, dy).
    #[inline(always)]
    pub(crate) fn move_robot<const GRID: bool>(&mut self, i: usize, dx: f64, dy: f64) {
        if GRID {
            self.accel
                .journal
                .note_robot(i, &self.robots, &self.objects);
        }
        let r = &mut self.robots[i];
        r.x += dx;
        r.y += dy;
        if let Some(k) = r.held {
            self.objects[k].x += dx;
            self.objects[k].y += dy;
        }
        if GRID {
            self.robot_moved(i);
        }
    }

    /// Moves free object `k` by (dx, dy) and marks it dirty.
    #[inline(always)]
    pub(crate) fn move_object<const GRID: bool>(&mut self, k: usize, dx: f64, dy: f64) {
        if GRID {
            self.accel
                .journal
                .note_object(k, &self.objects[k], self.dirty[k]);
        }
        let o = &mut self.objects[k];
        o.x += dx;
        o.y += dy;
        self.dirty[k] = true;
        if GRID {
            self.object_moved(k);
        } else {
            self.accel.clearance.unfolded = true;
        }
    }

    /// Moves free objects `a` by −(dx, dy) and `b` by +(dx, dy) and marks both dirty.
    #[inline(always)]
    pub(crate) fn separate_objects<const GRID: bool>(
        &mut self,
        a: usize,
        b: usize,
        dx: f64,
        dy: f64,
    ) {
        if GRID {
            let j = &mut self.accel.journal;
            j.note_object(a, &self.objects[a], self.dirty[a]);
            j.note_object(b, &self.objects[b], self.dirty[b]);
        }
        self.objects[a].x -= dx;
        self.objects[a].y -= dy;
        self.objects[b].x += dx;
        self.objects[b].y += dy;
        self.dirty[a] = true;
        self.dirty[b] = true;
        if GRID {
            self.object_moved(a);
            self.object_moved(b);
        } else {
            self.accel.clearance.unfolded = true;
        }
    }

    /// Robot `i` takes object `k`: the object snaps to the front of the robot and stops.
    #[inline(always)]
    pub(crate) fn hold<const GRID: bool>(&mut self, i: usize, k: usize) {
        let hold = self.cfg.hold_distance;
        let r = &self.robots[i];
        let (c, s) = r.heading;
        let (rx, ry) = (r.x, r.y);
        let o = &mut self.objects[k];
        o.x = rx + hold * c;
        o.y = ry + hold * s;
        o.slide_speed = 0.0;
        o.held_by = Some(i);
        self.robots[i].held = Some(k);
        self.picked::<GRID>(i);
    }

    /// Robot `i` lets go of its object `k`, which comes to rest where it is.
    #[inline(always)]
    pub(crate) fn let_go<const GRID: bool>(&mut self, i: usize, k: usize) {
        self.robots[i].held = None;
        self.objects[k].held_by = None;
        self.objects[k].slide_speed = 0.0;
        self.released::<GRID>(k);
    }

    /// Grid: robot `i` (and its held object) moved: tell the index, and wake the checks it
    /// can affect — its own walls and robot–object checks, and the robot–robot checks of
    /// every robot near where it is now.
    pub(crate) fn robot_moved(&mut self, i: usize) {
        let r = &self.robots[i];
        self.accel.index.robot_moved(i, r.x, r.y);
        let wake = &mut self.accel.wake;
        wake.walls.insert(i);
        wake.robot_objects.insert(i);
        wake.robots.insert(i);
        let half = 2.0 * self.cfg.robot_extent() + QUERY_MARGIN;
        let wake = &mut wake.robots;
        self.accel.index.robots_near_robot::<true>(
            &self.robots,
            &self.objects,
            i,
            half,
            Reach::Contact,
            |j, _| wake.insert(j),
        );
    }

    /// Grid: free object `k` moved: tell the index, and wake its walls check, the
    /// object–object checks of the objects near it (itself included), the robot–object
    /// checks of the robots near it, and its sliding.
    pub(crate) fn object_moved(&mut self, k: usize) {
        let o = &self.objects[k];
        let (x, y) = (o.x, o.y);
        let a = &mut self.accel;
        a.index.object_moved(k, x, y);
        a.may_slide.insert(k);
        a.wake.object_walls.insert(k);
        a.wake.any_dirty = true;
        let ro = self.cfg.arena.object_radius;
        let half = self.cfg.robot_extent() + ro + QUERY_MARGIN;
        let wake = &mut a.wake.robot_objects;
        a.index
            .robots_near_object::<true>(&self.robots, &self.objects, k, half, |i| wake.insert(i));
        let wake = &mut a.wake.pairs;
        let half = 2.0 * ro + QUERY_MARGIN;
        a.index
            .objects_near::<true>(self.objects.len(), x, y, half, |b| wake.insert(b));
    }

    /// Grid: account for what the kinematic part of a sub-step moved — robots that drive
    /// or turn or carry (a carried object is re-placed from the heading) and sliding
    /// objects (marked dirty by sliding) — and wake their checks. Nearly every robot moves
    /// in a sub-step, so every robot's checks are woken at once (a superset, cheaper than
    /// a neighbourhood query per robot); sliding objects wake their neighbours.
    pub(crate) fn moved_by_kinematics(&mut self) {
        for (i, r) in self.robots.iter().enumerate() {
            if r.v != 0.0 || r.omega != 0.0 || r.held.is_some() {
                self.accel.index.robot_moved(i, r.x, r.y);
            }
        }
        let n = self.robots.len();
        let wake = &mut self.accel.wake;
        wake.walls.fill(n);
        wake.robots.fill(n);
        wake.robot_objects.fill(n);
        // The dirty objects now are exactly those that slid (contacts clear the flags,
        // nothing else sets them between resolutions).
        for s in 0..self.accel.slid.len() {
            self.object_moved(self.accel.slid[s].0 as usize);
        }
    }
}
