//! The world: robots, objects, and the control step that advances them.
//!
//! `World::step` runs one control period: robot kinematics with acceleration limits and
//! object sliding over `substeps` physics sub-steps, contact resolution after each, then
//! grasping. It never fails and never does IO; all randomness (sensor noise) comes from the
//! world's own explicitly seeded RNG.

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::arena::Area;
use crate::clearance::Clearance;
use crate::grid::{Active, BroadPhase, Grid, Journal, Wake, GRID_MIN_BODIES};
use crate::neighbours::Neighbours;
use crate::noise::NoiseRng;
use crate::params::WorldConfig;

/// What a robot is evolved for; decides its pick and drop areas.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Carries objects all the way: picks in the source, drops in the nest.
    Generalist,
    /// Picks in the source, drops on the slope.
    Dropper,
    /// Picks in the cache, drops in the nest.
    Collector,
}

impl Role {
    /// All roles.
    pub const ALL: [Role; 3] = [Role::Generalist, Role::Dropper, Role::Collector];

    /// Area in which this role can pick an object up.
    pub fn pick_area(self) -> Area {
        match self {
            Role::Generalist | Role::Dropper => Area::Source,
            Role::Collector => Area::Cache,
        }
    }

    /// Area on entering which this role releases its object.
    pub fn drop_area(self) -> Area {
        match self {
            Role::Generalist | Role::Collector => Area::Nest,
            Role::Dropper => Area::Slope,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Role::Generalist => "generalist",
            Role::Dropper => "dropper",
            Role::Collector => "collector",
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Position and heading: x, y in m, θ in rad (0 = +x, CCW).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
}

/// Motor command of one robot: the two network outputs y₁, y₂ ∈ [−1, 1].
///
/// Values outside [−1, 1] are clamped; a non-finite value counts as 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// y₁: forward speed fraction (negative values mean stop: no reversing).
    pub linear: f64,
    /// y₂: turning rate fraction (positive = CCW).
    pub angular: f64,
}

/// A robot's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Heading, rad, kept in (−π, π].
    pub theta: f64,
    /// Current forward speed, m/s.
    pub v: f64,
    /// Current turning rate, rad/s.
    pub omega: f64,
    /// Role (pick and drop areas).
    pub role: Role,
    /// Index of the held object, if any.
    pub held: Option<usize>,
    /// (cos θ, sin θ), kept in step with `theta`.
    pub(crate) heading: (f64, f64),
}

impl Robot {
    /// (cos θ, sin θ) of the current heading.
    #[inline]
    pub fn heading_vector(&self) -> (f64, f64) {
        self.heading
    }

    /// The robot's pose.
    pub fn pose(&self) -> Pose {
        Pose {
            x: self.x,
            y: self.y,
            theta: self.theta,
        }
    }
}

/// An object's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Downhill (−x) sliding speed, m/s, ≥ 0.
    pub slide_speed: f64,
    /// Index of the robot holding it, if any.
    pub held_by: Option<usize>,
}

/// The simulated foraging arena with its robots and objects.
#[derive(Clone, Debug)]
pub struct World {
    pub(crate) cfg: WorldConfig,
    pub(crate) robots: Vec<Robot>,
    pub(crate) objects: Vec<Object>,
    pub(crate) steps: u64,
    pub(crate) rng: NoiseRng,
    /// Per object: moved since contacts were last resolved (only those need checking).
    pub(crate) dirty: Vec<bool>,
    /// Scratch: object abscissae after free sliding, before the sub-step's contacts.
    pub(crate) x_before: Vec<f64>,
    /// Which broad phase to use.
    pub(crate) broad_phase: BroadPhase,
    /// Robots by the grid cell of their centre (kept current while the grid is in use).
    pub(crate) robot_grid: Grid,
    /// Objects, free and held, by the grid cell of their centre.
    pub(crate) object_grid: Grid,
    /// The grids do not reflect the bodies (never built, bodies added, or a step ran
    /// without them): rebuilt before the next use.
    pub(crate) grid_stale: bool,
    /// Robots (and the objects they hold) may have moved away from their grid cells since
    /// they were last linked: the grid code links them (`link_robots`) before it asks the
    /// robot grid, or the object grid about held objects (the neighbour lists serve most
    /// queries, so re-linking every move would be wasted).
    pub(crate) robots_unlinked: bool,
    /// Whether the grids are in use (see `choose_broad_phase`).
    pub(crate) grid_on: bool,
    /// With the grid: which contact checks of the running resolution may find something.
    pub(crate) wake: Wake,
    /// With the grid: the objects that may slide in the next sub-step (a superset of the
    /// free objects on the slope or still moving: every object that moves otherwise is
    /// added by `object_moved`), so sliding does not visit every object.
    pub(crate) may_slide: Active,
    /// With the grid: the objects that slid in this sub-step and their x after sliding.
    pub(crate) slid: Vec<(u32, f64)>,
    /// With the grid: what the running contact pass moved (see `Journal`).
    pub(crate) journal: Journal,
    /// Scratch: the bodies within reach of a robot's IR rays (x, y, radius).
    pub(crate) ir_near: Vec<(f64, f64, f64)>,
    /// All pairs: the certificate that lets contact passes that find nothing be skipped.
    pub(crate) clearance: Clearance,
    /// Grid: per robot, the bodies near it this control step (see `neighbours`).
    pub(crate) neighbours: Neighbours,
    /// The CPU has the x86-64-v3 features: `step` and `observe_into` run their copies
    /// compiled for them (`cpu::has_v3`).
    pub(crate) v3: bool,
    /// Per robot, the last half-turn angle of a sub-step and its (sin, cos): consecutive
    /// sub-steps at a steady turning rate reuse them (the same numbers, not recomputed).
    pub(crate) half_turns: Vec<(f64, f64, f64)>,
}

/// Slack added to every grid query, m: far larger than the rounding of the coordinates,
/// so a body that passes a test of the all-pairs code is always among the candidates.
pub(crate) const QUERY_MARGIN: f64 = 1e-6;

#[inline(always)]
pub(crate) fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > PI {
        a - TAU * ((a + PI) / TAU).floor()
    } else if a <= -PI {
        a + TAU * ((PI - a) / TAU).floor()
    } else {
        a
    }
}

/// (sin a, cos a): Taylor polynomials for the small per-sub-step turns (|a| ≤ 0.25 rad,
/// truncation error below 1e-16), libm otherwise.
#[inline(always)]
pub(crate) fn small_sin_cos(a: f64) -> (f64, f64) {
    if a.abs() > 0.25 {
        return a.sin_cos();
    }
    let a2 = a * a;
    let s = a
        * (1.0
            - a2 / 6.0
                * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0 * (1.0 - a2 / 110.0)))));
    let c = 1.0
        - a2 / 2.0
            * (1.0
                - a2 / 12.0
                    * (1.0
                        - a2 / 30.0 * (1.0 - a2 / 56.0 * (1.0 - a2 / 90.0 * (1.0 - a2 / 132.0)))));
    (s, c)
}

/// One sub-step of sliding for object `o`: on the slope it accelerates downhill (−x) up to
/// the maximum speed, elsewhere a moving object decelerates; it moves by the mean of its
/// speeds before and after. Returns whether it moved (a held or resting object does not).
#[inline(always)]
fn slide(o: &mut Object, a: &crate::params::ArenaParams, dt: f64) -> bool {
    if o.held_by.is_some() {
        return false;
    }
    let before = o.slide_speed;
    if a.area_of(o.x) == Area::Slope {
        o.slide_speed = (o.slide_speed + a.slide_accel * dt).min(a.slide_speed_max);
    } else if o.slide_speed > 0.0 {
        o.slide_speed = (o.slide_speed - a.cache_friction * dt).max(0.0);
    } else {
        return false;
    }
    o.x -= 0.5 * (before + o.slide_speed) * dt;
    true
}

/// After contacts, a sliding object that was at `xb` after sliding keeps no more speed
/// than its actual downhill motion in the sub-step allows.
#[inline(always)]
fn settle(o: &mut Object, xb: f64, dt: f64) {
    if o.held_by.is_some() || o.slide_speed <= 0.0 {
        return;
    }
    let pushed_back = o.x - xb;
    if pushed_back > 1e-12 {
        let kept = 1.0 - pushed_back / (o.slide_speed * dt);
        o.slide_speed *= kept.clamp(0.0, 1.0);
    }
}

#[inline(always)]
fn clean(u: f64) -> f64 {
    if u.is_finite() {
        u.clamp(-1.0, 1.0)
    } else {
        0.0
    }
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
            x_before: Vec::new(),
            dirty: Vec::new(),
            broad_phase: BroadPhase::Auto,
            robot_grid: Grid::default(),
            object_grid: Grid::default(),
            grid_stale: true,
            grid_on: false,
            robots_unlinked: false,
            wake: Wake::default(),
            journal: Journal::default(),
            may_slide: Active::default(),
            slid: Vec::new(),
            ir_near: Vec::with_capacity(crate::sensors::IR_NEAR_MAX),
            clearance: Clearance::default(),
            neighbours: Neighbours::default(),
            v3: cpu::has_v3(),
            half_turns: Vec::new(),
        }
    }

    /// Chooses the broad phase (default [`BroadPhase::Auto`]). Results do not depend on
    /// it, only the speed does.
    pub fn set_broad_phase(&mut self, broad_phase: BroadPhase) {
        self.broad_phase = broad_phase;
        self.grid_stale = true;
        self.choose_broad_phase();
    }

    /// The broad phase chosen with [`World::set_broad_phase`].
    pub fn broad_phase(&self) -> BroadPhase {
        self.broad_phase
    }

    /// Whether contacts, sensors and grasping use the grids now.
    #[inline(always)]
    pub fn uses_grid(&self) -> bool {
        self.grid_on
    }

    /// Decides `grid_on` from the broad phase and the number of bodies (after either
    /// changed).
    pub(crate) fn choose_broad_phase(&mut self) {
        self.clearance.valid = false;
        self.neighbours.void();
        self.grid_on = match self.broad_phase {
            BroadPhase::Auto => self.robots.len() + self.objects.len() >= GRID_MIN_BODIES,
            BroadPhase::AllPairs => false,
            BroadPhase::Grid => true,
        };
    }

    /// Largest distance from a robot's centre to the edge of its shape (with a held
    /// object), m.
    #[inline(always)]
    pub(crate) fn robot_extent(&self) -> f64 {
        self.cfg
            .robot
            .radius
            .max(self.cfg.hold_distance + self.cfg.arena.object_radius)
    }

    /// Builds both grids from the current positions.
    fn rebuild_grids(&mut self) {
        let (lx, ly) = (self.cfg.arena.length, self.cfg.arena.width);
        let ext = self.robot_extent();
        let ro = self.cfg.arena.object_radius;
        // Robot cells fit a robot–robot contact query and a LiDAR query in at most 3 × 3
        // cells; object cells a robot–object one.
        let lidar = self.cfg.sensors.lidar_range + self.cfg.robot.radius;
        self.robot_grid = Grid::new((2.0 * ext).max(lidar), lx, ly);
        self.object_grid = Grid::new(2.0 * (ext + ro), lx, ly);
        self.robot_grid
            .rebuild(self.robots.iter().map(|r| (r.x, r.y)));
        self.object_grid
            .rebuild(self.objects.iter().map(|o| (o.x, o.y)));
        self.wake.all(self.robots.len(), self.objects.len(), true);
        self.may_slide.fill(self.objects.len());
        self.neighbours.void();
        self.robots_unlinked = false;
        self.grid_stale = false;
    }

    /// Makes sure the grids exist and hold every body. While the grid is in use, every
    /// piece of code that moves a body re-links it (`robot_moved`, `object_moved`).
    #[inline(always)]
    pub(crate) fn ensure_grids(&mut self) {
        if self.grid_stale
            || self.robot_grid.len() != self.robots.len()
            || self.object_grid.len() != self.objects.len()
        {
            self.rebuild_grids();
        }
    }

    /// Links every robot and held object into the cell where it is now (see
    /// `robots_unlinked`).
    #[inline]
    pub(crate) fn link_robots(&mut self) {
        if !self.robots_unlinked {
            return;
        }
        for (i, r) in self.robots.iter().enumerate() {
            self.robot_grid.update(i, r.x, r.y);
            if let Some(k) = r.held {
                let o = &self.objects[k];
                self.object_grid.update(k, o.x, o.y);
            }
        }
        self.robots_unlinked = false;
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

    /// Advances one control period. `commands[i]` drives robot `i`; a robot without a
    /// command stops (command 0, 0).
    pub fn step(&mut self, commands: &[Command]) {
        #[cfg(target_arch = "x86_64")]
        if self.v3 {
            // SAFETY: the CPU has the features (`cpu::has_v3`).
            return unsafe { self.step_v3(commands) };
        }
        self.step_any(commands)
    }

    cpu::v3_copy! {
        /// [`World::step`] compiled for x86-64-v3 (same results). Everything `step_any`
        /// reaches on the hot path must be `#[inline(always)]`, or it runs the generic
        /// code (the inline rule, `cpu`).
        ///
        /// # Safety
        /// The CPU must have the features (`cpu::has_v3`).
        unsafe fn step_v3(&mut self, commands: &[Command]) {
            self.step_any(commands)
        }
    }

    #[inline(always)]
    fn step_any(&mut self, commands: &[Command]) {
        // The broad phase is chosen once per step (it changes only when bodies are added
        // or it is set): the all-pairs copy (small worlds) carries no grid code.
        if self.uses_grid() {
            self.step_with::<true>(commands)
        } else {
            self.step_with::<false>(commands)
        }
    }

    #[inline(always)]
    fn step_with<const GRID: bool>(&mut self, commands: &[Command]) {
        let dt = self.cfg.dt;
        let grid = GRID;
        if grid {
            self.ensure_grids();
            if !self.neighbours.fresh {
                self.build_neighbours();
            }
            self.neighbours.fresh = false;
        }
        for _ in 0..self.cfg.robot.substeps {
            self.move_robots(commands, dt);
            if grid {
                let sliding = self.slide_objects_woken(dt);
                self.wake_moved_by_kinematics();
                self.resolve_contacts::<GRID>();
                if sliding {
                    self.settle_slid(dt);
                }
                continue;
            }
            let sliding = self.slide_objects(dt);
            if sliding {
                self.x_before.clear();
                self.x_before.extend(self.objects.iter().map(|o| o.x));
            }
            self.resolve_contacts::<GRID>();
            if sliding {
                self.settle_slide_speeds(dt);
            }
        }
        self.resync_headings();
        if self.update_grasps::<GRID>() {
            self.resolve_contacts::<GRID>();
        }
        if grid {
            // For the sensors' readings before the next step, and that step.
            self.build_neighbours();
        }
        self.steps += 1;
    }

    #[inline(always)]
    fn move_robots(&mut self, commands: &[Command], dt: f64) {
        let rp = &self.cfg.robot;
        let dv = rp.linear_accel_max * dt;
        let dw = rp.angular_accel_max * dt;
        let hold = self.cfg.hold_distance;
        // NaN never equals an angle: a new robot starts without a remembered turn.
        self.half_turns
            .resize(self.robots.len(), (f64::NAN, 0.0, 0.0));
        for ((i, r), memo) in self.robots.iter_mut().enumerate().zip(&mut self.half_turns) {
            let c = commands.get(i).copied().unwrap_or_default();
            let v_target = rp.v_max * clean(c.linear).max(0.0);
            let w_target = rp.omega_max * clean(c.angular);
            r.v += (v_target - r.v).clamp(-dv, dv);
            r.omega += (w_target - r.omega).clamp(-dw, dw);
            if r.omega == 0.0 {
                let (co, s) = r.heading;
                r.x += r.v * co * dt;
                r.y += r.v * s * dt;
            } else {
                // Rotate the heading vector by half the turn to the midpoint, move, rotate
                // by the other half. The exact (cos θ, sin θ) is restored at the end of the
                // control step (`resync_headings`).
                let half = 0.5 * r.omega * dt;
                if half.to_bits() != memo.0.to_bits() {
                    let (hs, hc) = small_sin_cos(half);
                    *memo = (half, hs, hc);
                }
                let (hs, hc) = (memo.1, memo.2);
                let (c0, s0) = r.heading;
                let (cm, sm) = (c0 * hc - s0 * hs, s0 * hc + c0 * hs);
                r.x += r.v * cm * dt;
                r.y += r.v * sm * dt;
                r.heading = (cm * hc - sm * hs, sm * hc + cm * hs);
                r.theta = wrap_angle(r.theta + r.omega * dt);
            }
            if let Some(k) = r.held {
                let (co, s) = r.heading;
                let o = &mut self.objects[k];
                o.x = r.x + hold * co;
                o.y = r.y + hold * s;
            }
        }
    }

    /// With the grid: account for what the kinematic part of a sub-step moved — robots
    /// that drive or turn or carry (a carried object is re-placed from the heading; they
    /// are re-linked in the grids when the grid is next asked, `link_robots`) and sliding
    /// objects (marked dirty; re-linked now) — and wake their checks. Nearly every robot moves in a
    /// sub-step, so every robot's checks are woken at once (a superset, cheaper than a
    /// neighbourhood query per robot); sliding objects wake their neighbours.
    fn wake_moved_by_kinematics(&mut self) {
        for (i, r) in self.robots.iter().enumerate() {
            if r.v != 0.0 || r.omega != 0.0 || r.held.is_some() {
                self.neighbours.robot_moved(i, r.x, r.y);
                self.robots_unlinked = true;
            }
        }
        let n = self.robots.len();
        self.wake.walls.fill(n);
        self.wake.robots.fill(n);
        self.wake.robot_objects.fill(n);
        // The dirty objects now are exactly those that slid (contacts clear the flags,
        // nothing else sets them between resolutions).
        for s in 0..self.slid.len() {
            self.object_moved(self.slid[s].0 as usize);
        }
    }

    /// Sets every turning robot's heading vector to the exact (cos θ, sin θ).
    #[inline(always)]
    fn resync_headings(&mut self) {
        for r in &mut self.robots {
            if r.omega != 0.0 {
                let (s, c) = r.theta.sin_cos();
                r.heading = (c, s);
            }
        }
    }

    /// Moves free objects by their sliding speed; returns whether any moved.
    #[inline(always)]
    fn slide_objects(&mut self, dt: f64) -> bool {
        let a = &self.cfg.arena;
        let mut any = false;
        for (o, dirty) in self.objects.iter_mut().zip(&mut self.dirty) {
            if slide(o, a, dt) {
                *dirty = true;
                any = true;
            }
        }
        if any {
            self.clearance.unfolded = true;
        }
        any
    }

    /// `slide_objects` over the objects that may slide (grid), in index order: the same
    /// objects move by the same numbers. One that neither is on the slope nor moves any
    /// more (or is held) leaves the set until something moves it (`object_moved`).
    #[inline(always)]
    fn slide_objects_woken(&mut self, dt: f64) -> bool {
        let a = &self.cfg.arena;
        self.slid.clear();
        let mut from = 0;
        while let Some(k) = self.may_slide.take_from(from) {
            from = k + 1;
            let o = &mut self.objects[k];
            if slide(o, a, dt) {
                self.dirty[k] = true;
                self.slid.push((k as u32, o.x));
                self.may_slide.insert(k);
            }
        }
        !self.slid.is_empty()
    }

    /// `settle_slide_speeds` over the objects that slid (grid): only they can be moving.
    #[inline(always)]
    fn settle_slid(&mut self, dt: f64) {
        for &(k, xb) in &self.slid {
            settle(&mut self.objects[k as usize], xb, dt);
        }
    }

    /// After contacts, a free object slides no faster than it actually moved downhill in
    /// the sub-step: an obstacle in its way slows or stops it.
    #[inline(always)]
    fn settle_slide_speeds(&mut self, dt: f64) {
        for (o, &xb) in self.objects.iter_mut().zip(&self.x_before) {
            settle(o, xb, dt);
        }
    }

    /// Release then pick, at the end of a control step. Returns whether an object was
    /// picked (it snaps to the front of its robot, so contacts must be resolved again).
    #[inline(always)]
    fn update_grasps<const GRID: bool>(&mut self) -> bool {
        let grid = GRID;
        if grid {
            self.ensure_grids();
        }
        let hold = self.cfg.hold_distance;
        let pick2 = self.cfg.pick_distance * self.cfg.pick_distance;
        let mut picked = false;
        for i in 0..self.robots.len() {
            let role = self.robots[i].role;
            if let Some(k) = self.robots[i].held {
                if self.cfg.arena.area_of(self.robots[i].x) == role.drop_area() {
                    self.robots[i].held = None;
                    self.objects[k].held_by = None;
                    self.objects[k].slide_speed = 0.0;
                    // A free object again: the robot's shape and the free set changed.
                    self.clearance.valid = false;
                    if grid {
                        // A free object no neighbour list knows.
                        self.neighbours.void();
                        // A free body again: its own checks and its neighbours' wake.
                        self.object_moved(k);
                    }
                }
                continue;
            }
            let a = &self.cfg.arena;
            let r = &self.robots[i];
            // The robot's own centre must be in its pick area too: no pick across an area
            // border (a collector in the nest cannot take an object from the cache).
            if a.area_of(r.x) != role.pick_area() {
                continue;
            }
            let (c, s) = r.heading;
            let mut best: Option<(f64, usize)> = None;
            if grid {
                // Among the grid's candidates the nearest pickable object, the lowest index
                // on a tie (what the scan in index order below finds).
                let mut consider = |k: usize| {
                    let o = &self.objects[k];
                    if o.held_by.is_some() || a.area_of(o.x) != role.pick_area() {
                        return;
                    }
                    let dx = o.x - r.x;
                    let dy = o.y - r.y;
                    let d2 = dx * dx + dy * dy;
                    if d2 > pick2 || dx * c + dy * s < 0.0 {
                        return;
                    }
                    if best.is_none_or(|(b, bk)| d2 < b || (d2 == b && k < bk)) {
                        best = Some((d2, k));
                    }
                };
                if self.neighbours.objects_ok && self.neighbours.pick_fits {
                    for &k in self.neighbours.objects_near(i) {
                        consider(k as usize);
                    }
                } else {
                    let half = self.cfg.pick_distance + QUERY_MARGIN;
                    self.object_grid.for_each_near(r.x, r.y, half, consider);
                }
            } else {
                for (k, o) in self.objects.iter().enumerate() {
                    if o.held_by.is_some() || a.area_of(o.x) != role.pick_area() {
                        continue;
                    }
                    let dx = o.x - r.x;
                    let dy = o.y - r.y;
                    let d2 = dx * dx + dy * dy;
                    if d2 > pick2 || dx * c + dy * s < 0.0 {
                        continue;
                    }
                    if best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, k));
                    }
                }
            }
            if let Some((_, k)) = best {
                let (rx, ry) = (r.x, r.y);
                let o = &mut self.objects[k];
                o.x = rx + hold * c;
                o.y = ry + hold * s;
                o.slide_speed = 0.0;
                o.held_by = Some(i);
                self.robots[i].held = Some(k);
                self.clearance.valid = false;
                if grid {
                    // The robot's shape changed (re-links the held object too).
                    self.robot_moved(i);
                }
                picked = true;
            }
        }
        picked
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn small_sin_cos_matches_libm() {
        for i in -2500..=2500 {
            let a = i as f64 * 1e-4;
            let (s, c) = super::small_sin_cos(a);
            assert!(
                (s - a.sin()).abs() < 2e-16 && (c - a.cos()).abs() < 2e-16,
                "{a}"
            );
        }
        assert_eq!(super::small_sin_cos(1.0), 1.0f64.sin_cos());
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_x86_64_v3_copy_gives_the_same_bits_as_the_generic_code() {
        use crate::clearance::tests::{bits, world};
        use crate::Command;
        cpu::require_v3("the_x86_64_v3_copy_gives_the_same_bits_as_the_generic_code");
        // Small worlds (all pairs) and one of 30 robots (the grid and the lists).
        for seed in 0..4 {
            for (robots, steps) in [(1, 1500), (2, 1500), (3, 1000), (30, 150)] {
                let mut v3 = world(seed, robots);
                let mut any = v3.clone();
                any.v3 = false;
                assert!(v3.v3);
                let mut cmds = vec![Command::default(); robots];
                for step in 0..steps {
                    for (i, c) in cmds.iter_mut().enumerate() {
                        let (a, b) = (v3.observe(i), any.observe(i));
                        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "step {step}");
                        *c = Command {
                            linear: 1.0 - a[0].max(a[6]),
                            angular: ((step / 30 + i) % 5) as f64 * 0.4 - 0.8 + a[3] - a[4],
                        };
                    }
                    v3.step(&cmds);
                    any.step(&cmds);
                    assert!(bits(&v3) == bits(&any), "seed {seed}, step {step}");
                }
            }
        }
    }
}
