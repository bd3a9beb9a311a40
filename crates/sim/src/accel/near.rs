//! The positional index: the one boundary for "which bodies are near here", after ARGoS's
//! `CPositionalIndex`. Contacts, sensors and grasping ask it for the robots or objects
//! near a robot, an object or a point; it answers from every body (all pairs), from the
//! uniform grids (`grid`) or from the per-robot neighbour lists (`neighbours`). Nothing
//! outside this module names the grid or the lists.
//!
//! Which of the three answers is chosen once per step and once per reading, by the const
//! parameter `GRID` of the step's and the sensors' copies (`false`: all pairs, so small
//! worlds carry no grid code), and, with the grid, per query by whether the lists can
//! tell (they hold every body within the query's [`Reach`] while the measured
//! displacements since their build leave room).
//!
//! Invariants (what makes every answer give the same bits):
//! - A query hands over *candidates*: a superset of the bodies within `half` of the point
//!   along both axes (all pairs: every body; may include the asking robot itself). Callers
//!   apply exactly the test of the all-pairs code to each and combine the results in an
//!   order-independent way (minimum, lowest index); the `first_*` queries do that
//!   combination themselves: the lowest index from `from` on that passes the test.
//! - The index never moves a body and never decides a contact; it is told of every move
//!   (`robot_moved`, `object_moved`, `robots_moved`) and of every change of the set of
//!   bodies (`World`'s events), and links robots into the robot grid lazily, only when a
//!   query walks it.
//! - Free objects are always linked where they are; a held object may be linked where it
//!   was picked until robots are linked again (every query skips held objects or reads
//!   their position from the bodies).

use crate::accel::grid::Grid;
use crate::accel::neighbours::Neighbours;
use crate::bodies::{Object, Robot};
use crate::params::WorldConfig;

/// What a query is for, which decides when the neighbour lists can answer it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Reach {
    /// Contact checks during a step: the lists hold every body that can touch a robot
    /// while the measured displacements stay within their skin.
    Contact,
    /// Sensor readings between steps: the lists were built at the end of the last step
    /// and nothing moved since (they reach the sensors' range).
    Sense,
    /// Grasping: contact reach, and only if the lists reach the grasp distance.
    Pick,
}

/// The grids and the neighbour lists, and whether they describe the bodies.
#[derive(Clone, Debug)]
pub(crate) struct Index {
    /// Robots by the grid cell of their centre (linked lazily, `robots_unlinked`).
    robot_grid: Grid,
    /// Objects, free and held, by the grid cell of their centre.
    object_grid: Grid,
    /// Per robot, the bodies near it this control step.
    pub(crate) lists: Neighbours,
    /// The grids do not reflect the bodies (never built, or a step ran without them):
    /// rebuilt before the next use.
    stale: bool,
    /// Robots (and the objects they hold) may have moved away from their grid cells since
    /// they were last linked: a query that walks the robot grid links them first.
    robots_unlinked: bool,
}

impl Default for Index {
    fn default() -> Index {
        Index {
            robot_grid: Grid::default(),
            object_grid: Grid::default(),
            lists: Neighbours::default(),
            stale: true,
            robots_unlinked: false,
        }
    }
}

impl Index {
    /// Rebuilds both grids from the current positions if they do not describe the bodies;
    /// returns whether it did (the lists are then void).
    #[inline(always)]
    pub(crate) fn rebuild_if_stale(
        &mut self,
        cfg: &WorldConfig,
        robots: &[Robot],
        objects: &[Object],
    ) -> bool {
        if !self.stale
            && self.robot_grid.len() == robots.len()
            && self.object_grid.len() == objects.len()
        {
            return false;
        }
        self.rebuild(cfg, robots, objects);
        true
    }

    fn rebuild(&mut self, cfg: &WorldConfig, robots: &[Robot], objects: &[Object]) {
        let (lx, ly) = (cfg.arena.length, cfg.arena.width);
        let ext = cfg.robot_extent();
        let ro = cfg.arena.object_radius;
        // Robot cells fit a robot–robot contact query and a LiDAR query in at most 3 × 3
        // cells; object cells a robot–object one.
        let lidar = cfg.sensors.lidar_range + cfg.robot.radius;
        self.robot_grid = Grid::new((2.0 * ext).max(lidar), lx, ly);
        self.object_grid = Grid::new(2.0 * (ext + ro), lx, ly);
        self.robot_grid.rebuild(robots.iter().map(|r| (r.x, r.y)));
        self.object_grid.rebuild(objects.iter().map(|o| (o.x, o.y)));
        self.lists.void();
        self.robots_unlinked = false;
        self.stale = false;
    }

    /// The bodies moved without the index being told (a step on all pairs).
    #[inline(always)]
    pub(crate) fn mark_stale(&mut self) {
        self.stale = true;
    }

    /// The bodies changed (added, the broad phase or the speed-ups set) or an object was
    /// released: the lists no longer describe them; `lists_on` says whether to build
    /// lists at all.
    #[inline(always)]
    pub(crate) fn void_lists(&mut self, lists_on: bool) {
        self.lists.void();
        self.lists.off = !lists_on;
    }

    /// At the start of a control step (grid): builds the lists unless those built at the
    /// end of the last step still describe the bodies; from now on bodies move, so the
    /// lists no longer serve readings.
    #[inline(always)]
    pub(crate) fn begin_step(&mut self, cfg: &WorldConfig, robots: &[Robot], objects: &[Object]) {
        if !self.lists.fresh {
            self.lists.build(cfg, robots, objects);
        }
        self.lists.fresh = false;
    }

    /// Builds the neighbour lists from the current positions (grids current).
    pub(crate) fn build_lists(&mut self, cfg: &WorldConfig, robots: &[Robot], objects: &[Object]) {
        self.lists.build(cfg, robots, objects);
    }

    /// Robot `i` (and its held object) is now at (x, y).
    #[inline(always)]
    pub(crate) fn robot_moved(&mut self, i: usize, x: f64, y: f64) {
        self.lists.robot_moved(i, x, y);
        self.robots_unlinked = true;
    }

    /// Free object `k` is now at (x, y).
    #[inline(always)]
    pub(crate) fn object_moved(&mut self, k: usize, x: f64, y: f64) {
        self.object_grid.update(k, x, y);
        self.lists.object_moved(k, x, y);
    }

    /// Links every robot and held object into the cell where it is now.
    #[inline]
    fn link_robots(&mut self, robots: &[Robot], objects: &[Object]) {
        if !self.robots_unlinked {
            return;
        }
        for (i, r) in robots.iter().enumerate() {
            self.robot_grid.update(i, r.x, r.y);
            if let Some(k) = r.held {
                let o = &objects[k];
                self.object_grid.update(k, o.x, o.y);
            }
        }
        self.robots_unlinked = false;
    }

    /// Whether the lists hold every robot a query of this reach can find.
    #[inline(always)]
    fn lists_hold_robots(&self, reach: Reach) -> bool {
        match reach {
            Reach::Contact | Reach::Pick => self.lists.robots_ok,
            Reach::Sense => self.lists.fresh,
        }
    }

    /// Whether the lists hold every free object a query of this reach can find.
    #[inline(always)]
    fn lists_hold_objects(&self, reach: Reach) -> bool {
        match reach {
            Reach::Contact => self.lists.objects_ok,
            Reach::Sense => self.lists.fresh,
            Reach::Pick => self.lists.objects_ok && self.lists.pick_fits,
        }
    }

    /// Whether `ir_hits` (which cannot link robots) may ask with the grid: the lists can
    /// tell, or the grids hold every body where it is.
    #[inline]
    pub(crate) fn can_sense_unlinked(&self, robots: usize, objects: usize) -> bool {
        self.lists.fresh
            || (!self.stale
                && !self.robots_unlinked
                && self.robot_grid.len() == robots
                && self.object_grid.len() == objects)
    }

    /// Candidates for the robots within `half` of robot `i` (which may be among them).
    #[inline(always)]
    pub(crate) fn robots_near_robot<const GRID: bool>(
        &mut self,
        robots: &[Robot],
        objects: &[Object],
        i: usize,
        half: f64,
        reach: Reach,
        f: impl FnMut(usize, &Robot),
    ) {
        if GRID && !self.lists_hold_robots(reach) {
            self.link_robots(robots, objects);
        }
        self.robots_near_robot_linked::<GRID>(robots, i, half, reach, f);
    }

    /// `robots_near_robot` when the robots are linked or the lists can tell.
    #[inline(always)]
    pub(crate) fn robots_near_robot_linked<const GRID: bool>(
        &self,
        robots: &[Robot],
        i: usize,
        half: f64,
        reach: Reach,
        mut f: impl FnMut(usize, &Robot),
    ) {
        if !GRID {
            for (j, r) in robots.iter().enumerate() {
                f(j, r);
            }
        } else if self.lists_hold_robots(reach) {
            for &j in self.lists.robots_near(i) {
                f(j as usize, &robots[j as usize]);
            }
        } else {
            let r = &robots[i];
            self.robot_grid
                .for_each_near(r.x, r.y, half, |j| f(j, &robots[j]));
        }
    }

    /// Candidates for the robots within `half` of free object `k` (contact reach).
    #[inline(always)]
    pub(crate) fn robots_near_object<const GRID: bool>(
        &mut self,
        robots: &[Robot],
        objects: &[Object],
        k: usize,
        half: f64,
        mut f: impl FnMut(usize),
    ) {
        if !GRID {
            (0..robots.len()).for_each(f);
        } else if self.lists.objects_ok {
            for &i in self.lists.robots_near_object(k) {
                f(i as usize);
            }
        } else {
            self.link_robots(robots, objects);
            let o = &objects[k];
            self.robot_grid.for_each_near(o.x, o.y, half, f);
        }
    }

    /// Candidates for the free objects within `half` of robot `i` (held objects may be
    /// among them).
    #[inline(always)]
    pub(crate) fn objects_near_robot<const GRID: bool>(
        &self,
        robots: &[Robot],
        objects: &[Object],
        i: usize,
        half: f64,
        reach: Reach,
        mut f: impl FnMut(usize, &Object),
    ) {
        if !GRID {
            for (k, o) in objects.iter().enumerate() {
                f(k, o);
            }
        } else if self.lists_hold_objects(reach) {
            for &k in self.lists.objects_near(i) {
                f(k as usize, &objects[k as usize]);
            }
        } else {
            let r = &robots[i];
            self.object_grid
                .for_each_near(r.x, r.y, half, |k| f(k, &objects[k]));
        }
    }

    /// Candidates for the free objects within `half` of (x, y) (held objects may be among
    /// them): from the lists' strips while they can tell, else from the grid.
    #[inline(always)]
    pub(crate) fn objects_near<const GRID: bool>(
        &self,
        objects: usize,
        x: f64,
        y: f64,
        half: f64,
        f: impl FnMut(usize),
    ) {
        if !GRID {
            (0..objects).for_each(f);
        } else {
            self.lists
                .for_each_object_near(&self.object_grid, x, y, half, f);
        }
    }

    /// The lowest robot index from `from` on among the candidates near robot `i` (contact
    /// reach) that passes `test`.
    #[inline(always)]
    pub(crate) fn first_robot_near_robot<const GRID: bool>(
        &mut self,
        robots: &[Robot],
        objects: &[Object],
        i: usize,
        half: f64,
        from: usize,
        mut test: impl FnMut(usize) -> bool,
    ) -> Option<usize> {
        if !GRID {
            // Plain loops on all pairs: with `find` or `position` the robot–object scan ran
            // as an out-of-line `try_fold`, outside the x86-64-v3 copy (the inline rule;
            // measured). The compiler still calls this `test` out of line for robots.
            for j in from..robots.len() {
                if test(j) {
                    return Some(j);
                }
            }
            return None;
        }
        let mut best: Option<usize> = None;
        self.robots_near_robot::<GRID>(robots, objects, i, half, Reach::Contact, |j, _| {
            if j >= from && best.is_none_or(|b| j < b) && test(j) {
                best = Some(j);
            }
        });
        best
    }

    /// The lowest object index from `from` on among the candidates near robot `i`
    /// (contact reach) that passes `test`.
    #[inline(always)]
    pub(crate) fn first_object_near_robot<const GRID: bool>(
        &self,
        robots: &[Robot],
        objects: &[Object],
        i: usize,
        half: f64,
        from: usize,
        mut test: impl FnMut(usize, &Object) -> bool,
    ) -> Option<usize> {
        if !GRID {
            // A plain loop (see `first_robot_near_robot`).
            for (k, o) in objects.get(from..)?.iter().enumerate() {
                if test(from + k, o) {
                    return Some(from + k);
                }
            }
            return None;
        }
        let mut best: Option<usize> = None;
        self.objects_near_robot::<GRID>(robots, objects, i, half, Reach::Contact, |k, o| {
            if k >= from && best.is_none_or(|b| k < b) && test(k, o) {
                best = Some(k);
            }
        });
        best
    }

    /// The lowest object index from `from` on among the candidates near (x, y) whose
    /// object and flag (`flags[k]`, one per object, such as the dirty flags) pass `test`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn first_object_near<const GRID: bool>(
        &self,
        objects: &[Object],
        flags: &[bool],
        x: f64,
        y: f64,
        half: f64,
        from: usize,
        mut test: impl FnMut(&Object, bool) -> bool,
    ) -> Option<usize> {
        if !GRID {
            // A plain loop (see `first_robot_near_robot`).
            let rest = objects.get(from..)?.iter().zip(flags.get(from..)?);
            for (k, (o, &f)) in rest.enumerate() {
                if test(o, f) {
                    return Some(from + k);
                }
            }
            return None;
        }
        let mut best: Option<usize> = None;
        self.objects_near::<GRID>(objects.len(), x, y, half, |k| {
            if k >= from && best.is_none_or(|b| k < b) && test(&objects[k], flags[k]) {
                best = Some(k);
            }
        });
        best
    }
}
