//! Contact resolution: no body ends a sub-step inside another or outside the arena.
//!
//! Contacts are kinematic (positional projection, Gauss–Seidel): walls never move; a robot
//! and the object it holds form one rigid shape; robots push free objects out of their
//! way (fully when objects are massless, the default; with `world.object_inertia` > 0 the
//! overlap is shared in inverse proportion to the masses, so a pushing robot is slowed); robot–robot and object–object overlaps are shared half and half. A second phase then
//! treats free objects as fixed and moves robots back, so an object pinned against a wall
//! or another object blocks the robot instead of being driven into it.
//!
//! Every pass visits the pairs in index order and only overlapping pairs change anything,
//! so a pass is "for each body in order, resolve the next overlapping partner with a
//! higher index, until there is none". The partner is the lowest index among the
//! positional index's candidates (`accel::near`) that passes the read-only overlap test:
//! all pairs scan every body, the grid and the lists only the bodies near — the same
//! partner, the same arithmetic, the same bits. With the grid a pass visits only the
//! bodies whose check may find something (`accel::wake`); all pairs visit every body.
//! Bodies move only through `World::move_robot`, `move_object` and `separate_objects`.

use crate::accel::QUERY_MARGIN;
use crate::bodies::{Object, Robot};
use crate::params::WorldConfig;
use crate::world::World;

/// Iterations of each phase (early exit once no overlap is found).
const ITERATIONS: usize = 12;
/// Iterations of the blocking phase, which converges more slowly in jammed scenes.
const BLOCK_ITERATIONS: usize = 100;
/// Bodies are separated to this gap, m, so rounding never leaves them touching-overlapping.
const SKIN: f64 = 1e-9;

/// A circle of a robot's compound shape: centre offset from the robot centre and radius.
#[derive(Clone, Copy)]
struct Part {
    dx: f64,
    dy: f64,
    r: f64,
}

/// The circles of robot `i`'s shape: its body, and its held object if any.
#[inline(always)]
fn parts(cfg: &WorldConfig, robots: &[Robot], objects: &[Object], i: usize) -> ([Part; 2], usize) {
    let r = &robots[i];
    let body = Part {
        dx: 0.0,
        dy: 0.0,
        r: cfg.robot.radius,
    };
    match r.held {
        Some(k) => {
            let o = &objects[k];
            (
                [
                    body,
                    Part {
                        dx: o.x - r.x,
                        dy: o.y - r.y,
                        r: cfg.arena.object_radius,
                    },
                ],
                2,
            )
        }
        None => ([body, body], 1),
    }
}

/// Whether `robot_robot(i, j)` would move anything: some circle of one overlaps some
/// circle of the other (the test of `overlap`, on the same numbers).
#[inline(always)]
fn robots_overlap(
    cfg: &WorldConfig,
    robots: &[Robot],
    objects: &[Object],
    i: usize,
    j: usize,
) -> bool {
    let (pi, ni) = parts(cfg, robots, objects, i);
    let (pj, nj) = parts(cfg, robots, objects, j);
    let (ri, rj) = (&robots[i], &robots[j]);
    pi[..ni].iter().any(|a| {
        pj[..nj].iter().any(|b| {
            overlap(ri.x + a.dx, ri.y + a.dy, a.r, rj.x + b.dx, rj.y + b.dy, b.r).is_some()
        })
    })
}

/// Shift that keeps the circle (x, y, r) inside [0, lx] × [0, ly].
#[inline(always)]
fn wall_shift(x: f64, y: f64, r: f64, lx: f64, ly: f64) -> (f64, f64) {
    let sx = if x - r < 0.0 {
        r - x + SKIN
    } else if x + r > lx {
        lx - r - x - SKIN
    } else {
        0.0
    };
    let sy = if y - r < 0.0 {
        r - y + SKIN
    } else if y + r > ly {
        ly - r - y - SKIN
    } else {
        0.0
    };
    (sx, sy)
}

/// Whether `overlap` would not reject circles at squared distance `d2` with squared contact
/// distance `rr2`: it rejects exactly `d2 >= rr2`, so a NaN distance is not rejected.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // deliberate: the negation keeps NaN in
fn not_apart(d2: f64, rr2: f64) -> bool {
    !(d2 >= rr2)
}

/// If circles overlap, the unit normal from a to b and the penetration depth.
#[inline(always)]
fn overlap(ax: f64, ay: f64, ar: f64, bx: f64, by: f64, br: f64) -> Option<(f64, f64, f64)> {
    let dx = bx - ax;
    let dy = by - ay;
    let rr = ar + br;
    let d2 = dx * dx + dy * dy;
    if d2 >= rr * rr {
        return None;
    }
    let d = d2.sqrt();
    if d < 1e-12 {
        Some((1.0, 0.0, rr + SKIN))
    } else {
        Some((dx / d, dy / d, rr - d + SKIN))
    }
}

/// Runs `$body` for each body whose check a pass visits: with the grid (`GRID`) the members
/// of woken set `$set`, in index order, each taken out as it is visited (one woken again
/// ahead of the cursor is visited in this pass); with all pairs every body `0..$n`.
macro_rules! for_each_woken {
    ($self:ident, $set:ident, $n:expr, |$i:ident| $body:block) => {
        if GRID {
            let mut from = 0;
            while let Some($i) = $self.accel.wake.$set.take_from(from) {
                from = $i + 1;
                $body
            }
        } else {
            for $i in 0..$n $body
        }
    };
}

impl World {
    /// Keeps robot `i` (with its held object) inside the walls; returns whether it moved.
    ///
    /// The shape's circles (`parts`) written out: the body's shift is the first candidate
    /// (the larger of it and 0 in magnitude is itself), then the held object's, on the
    /// same numbers as `parts` gives.
    #[inline(always)]
    fn robot_walls<const GRID: bool>(&mut self, i: usize) -> bool {
        let (lx, ly) = (self.cfg.arena.length, self.cfg.arena.width);
        let r = &self.robots[i];
        let (rx, ry) = (r.x, r.y);
        let (mut sx, mut sy) = wall_shift(rx, ry, self.cfg.robot.radius, lx, ly);
        if let Some(k) = r.held {
            let o = &self.objects[k];
            let (dx, dy) = (o.x - rx, o.y - ry);
            let (px, py) = wall_shift(rx + dx, ry + dy, self.cfg.arena.object_radius, lx, ly);
            if px.abs() > sx.abs() {
                sx = px;
            }
            if py.abs() > sy.abs() {
                sy = py;
            }
        }
        if sx != 0.0 || sy != 0.0 {
            self.move_robot::<GRID>(i, sx, sy);
            true
        } else {
            false
        }
    }

    /// Separates robots `i` and `j`, half each; returns whether they overlapped.
    #[inline(always)]
    fn robot_robot<const GRID: bool>(&mut self, i: usize, j: usize) -> bool {
        let (pi, ni) = parts(&self.cfg, &self.robots, &self.objects, i);
        let (pj, nj) = parts(&self.cfg, &self.robots, &self.objects, j);
        let mut any = false;
        for a in &pi[..ni] {
            for b in &pj[..nj] {
                let (ri, rj) = (&self.robots[i], &self.robots[j]);
                if let Some((nx, ny, depth)) =
                    overlap(ri.x + a.dx, ri.y + a.dy, a.r, rj.x + b.dx, rj.y + b.dy, b.r)
                {
                    let h = 0.5 * depth;
                    self.move_robot::<GRID>(i, -nx * h, -ny * h);
                    self.move_robot::<GRID>(j, nx * h, ny * h);
                    any = true;
                }
            }
        }
        any
    }

    /// The lowest robot index from `from` on whose shape overlaps robot `i`'s.
    #[inline(always)]
    fn next_overlapping_robot<const GRID: bool>(&mut self, i: usize, from: usize) -> Option<usize> {
        let half = 2.0 * self.cfg.robot_extent() + QUERY_MARGIN;
        let (cfg, robots, objects) = (&self.cfg, &self.robots, &self.objects);
        self.accel
            .index
            .first_robot_near_robot::<GRID>(robots, objects, i, half, from, |j| {
                robots_overlap(cfg, robots, objects, i, j)
            })
    }

    /// Free objects against robot `i`, in index order: each object moves (`push`) or the
    /// robot does. A read-only scan finds the next free object that overlaps one of the
    /// robot's circles (the same distance test as `overlap`, so it skips exactly the
    /// objects `overlap` would reject); that object is then resolved part by part. The
    /// robot's shape is recomputed only after the robot moved (it is a function of the
    /// robot's and its held object's positions), so every test sees the numbers a fresh
    /// computation would.
    #[inline(always)]
    fn robot_objects<const GRID: bool>(&mut self, i: usize, push: bool) -> bool {
        let ro = self.cfg.arena.object_radius;
        let share = self.cfg.push_share;
        let mut any = false;
        let mut k = 0;
        while let Some(hit) = self.next_overlapping_object::<GRID>(i, k) {
            let (parts, n) = parts(&self.cfg, &self.robots, &self.objects, i);
            for p in &parts[..n] {
                let (rx, ry) = (self.robots[i].x + p.dx, self.robots[i].y + p.dy);
                let o = &self.objects[hit];
                if let Some((nx, ny, depth)) = overlap(rx, ry, p.r, o.x, o.y, ro) {
                    if push && share > 0.0 {
                        // Objects with mass (`world.object_inertia`): the overlap is
                        // shared in inverse proportion to the masses.
                        let (o, r) = (depth * (1.0 - share), depth * share);
                        self.move_object::<GRID>(hit, nx * o, ny * o);
                        self.move_robot::<GRID>(i, -nx * r, -ny * r);
                    } else if push {
                        self.move_object::<GRID>(hit, nx * depth, ny * depth);
                    } else {
                        self.move_robot::<GRID>(i, -nx * depth, -ny * depth);
                    }
                    any = true;
                }
            }
            k = hit + 1;
        }
        any
    }

    /// The first free object from index `from` on that overlaps a circle of robot `i`.
    #[inline(always)]
    fn next_overlapping_object<const GRID: bool>(&self, i: usize, from: usize) -> Option<usize> {
        let ro = self.cfg.arena.object_radius;
        let (parts, n) = parts(&self.cfg, &self.robots, &self.objects, i);
        let (x, y) = (self.robots[i].x, self.robots[i].y);
        // Absolute circle centres and squared contact distances, as `overlap` computes them.
        let mut circles = [(0.0, 0.0, 0.0); 2];
        for (c, p) in circles.iter_mut().zip(&parts[..n]) {
            let rr = p.r + ro;
            *c = (x + p.dx, y + p.dy, rr * rr);
        }
        let circles = &circles[..n];
        let objects = &self.objects;
        let half = self.cfg.robot_extent() + ro + QUERY_MARGIN;
        self.accel.index.first_object_near_robot::<GRID>(
            &self.robots,
            objects,
            i,
            half,
            from,
            |_, o| {
                o.held_by.is_none()
                    && circles.iter().any(|&(cx, cy, rr2)| {
                        let (dx, dy) = (o.x - cx, o.y - cy);
                        not_apart(dx * dx + dy * dy, rr2)
                    })
            },
        )
    }

    /// The lowest free object index from `from` on that overlaps free object `a`, where
    /// one of the two moved (the test of `objects_pass`).
    #[inline(always)]
    fn next_overlapping_pair<const GRID: bool>(
        &self,
        a: usize,
        from: usize,
        rr2: f64,
    ) -> Option<usize> {
        let (objects, dirty) = (&self.objects, &self.dirty);
        let (oa, da) = (&objects[a], dirty[a]);
        let half = 2.0 * self.cfg.arena.object_radius + QUERY_MARGIN;
        self.accel.index.first_object_near::<GRID>(
            objects,
            dirty,
            oa.x,
            oa.y,
            half,
            from,
            |ob, db| {
                let (dx, dy) = (ob.x - oa.x, ob.y - oa.y);
                ob.held_by.is_none() && (da || db) && not_apart(dx * dx + dy * dy, rr2)
            },
        )
    }

    /// Object pairs where one of the two moved, then objects against the walls; returns
    /// whether anything moved.
    #[inline(always)]
    fn objects_pass<const GRID: bool>(&mut self) -> bool {
        let any_dirty = if GRID {
            self.accel.wake.any_dirty
        } else {
            self.dirty.contains(&true)
        };
        if !any_dirty {
            return false;
        }
        let ro = self.cfg.arena.object_radius;
        let (lx, ly) = (self.cfg.arena.length, self.cfg.arena.width);
        let rr2 = (ro + ro) * (ro + ro);
        let m = self.objects.len();
        let mut any = false;
        for_each_woken!(self, pairs, m, |a| {
            if self.objects[a].held_by.is_some() {
                continue;
            }
            let mut next = a + 1;
            while let Some(b) = self.next_overlapping_pair::<GRID>(a, next, rr2) {
                let (oa, ob) = (&self.objects[a], &self.objects[b]);
                if let Some((nx, ny, depth)) = overlap(oa.x, oa.y, ro, ob.x, ob.y, ro) {
                    let h = 0.5 * depth;
                    self.separate_objects::<GRID>(a, b, nx * h, ny * h);
                    any = true;
                }
                next = b + 1;
            }
        });
        for_each_woken!(self, object_walls, m, |k| {
            let o = &self.objects[k];
            if !self.dirty[k] || o.held_by.is_some() {
                continue;
            }
            let (sx, sy) = wall_shift(o.x, o.y, ro, lx, ly);
            if sx != 0.0 || sy != 0.0 {
                self.move_object::<GRID>(k, sx, sy);
                any = true;
            }
        });
        any
    }

    /// Robots against the walls, robots against robots, robots against free objects
    /// (pushing them, or, with `push` false, being pushed back), then the walls again if
    /// anything was pushed; returns whether anything moved.
    #[inline(always)]
    fn robots_pass<const GRID: bool>(&mut self, push_objects: bool) -> bool {
        let n = self.robots.len();
        let mut any = false;
        for_each_woken!(self, walls, n, |i| {
            any |= self.robot_walls::<GRID>(i);
        });
        if !GRID
            && self.accel.speed_ups.clearance
            && self.accel.clearance.robots_clear(
                &self.cfg,
                &self.robots,
                &self.objects,
                &self.dirty,
            )
        {
            // Provably no robot overlaps a robot or a free object: the rest of the pass
            // would find nothing (see `clearance`).
            return any;
        }
        let mut pushed = false;
        for_each_woken!(self, robots, n, |i| {
            let mut partner = i + 1;
            while let Some(j) = self.next_overlapping_robot::<GRID>(i, partner) {
                pushed |= self.robot_robot::<GRID>(i, j);
                partner = j + 1;
            }
        });
        for_each_woken!(self, robot_objects, n, |i| {
            pushed |= self.robot_objects::<GRID>(i, push_objects);
        });
        if pushed {
            for_each_woken!(self, walls, n, |i| {
                self.robot_walls::<GRID>(i);
            });
        }
        any | pushed
    }

    /// Resolves all overlaps (see the module docs). Object pairs are checked only when one
    /// of the two moved since the last resolution.
    #[inline(always)]
    pub(super) fn resolve_contacts<const GRID: bool>(&mut self) {
        if GRID {
            self.accel
                .ensure_grids(&self.cfg, &self.robots, &self.objects);
            self.accel.wake.any_dirty = self.dirty.contains(&true);
            self.resolve_phases::<true>();
        } else {
            self.accel.index.mark_stale();
            self.resolve_phases::<false>();
            self.accel
                .clearance
                .fold_object_moves(&self.objects, &self.dirty);
        }
        if self.dirty.contains(&true) {
            self.dirty.fill(false);
        }
    }

    /// The passes of both phases. With the grid, a pass that moved bodies only to put
    /// them back exactly where they were, changed no dirty flag and left the woken sets as
    /// it found them (a jam that has come to rest in a loop, see `Journal`) would be
    /// repeated identically by every pass left in its phase, so the phase ends there.
    ///
    /// All pairs: an objects pass reads only the free objects and the dirty flags, which
    /// only moving a free object changes; so after an objects pass that found nothing,
    /// another finds nothing again until a free object moves (`settled`). A robots pass
    /// that moved nothing moved no free object, and the robots passes of the blocking
    /// phase never move one (they push the robots back).
    #[inline(always)]
    fn resolve_phases<const GRID: bool>(&mut self) {
        let skip = !GRID && self.accel.speed_ups.settled_objects;
        let mut settled = false;
        for _ in 0..ITERATIONS {
            self.begin_pass::<GRID>();
            let robots = self.robots_pass_of::<GRID>(true);
            let objects = !(skip && settled && !robots) && self.objects_pass_of::<GRID>();
            if !robots && !objects {
                return;
            }
            settled = !objects;
            if self.pass_changed_nothing::<GRID>() {
                break;
            }
        }
        for _ in 0..BLOCK_ITERATIONS {
            self.begin_pass::<GRID>();
            let objects = !(skip && settled) && self.objects_pass_of::<GRID>();
            settled = !objects;
            let robots = self.robots_pass_of::<GRID>(false);
            if !robots && !objects {
                return;
            }
            if self.pass_changed_nothing::<GRID>() {
                return;
            }
        }
    }

    /// `robots_pass`; with the grid out of line (the grid copy's passes are large, and
    /// inlined into the step they make the all-pairs copy slower; measured). Being out
    /// of line, the grid passes are an exception to the inline rule (`cpu`): they run
    /// the generic code even from the x86-64-v3 copy of the step (same results; the
    /// instruction counts in docs/performance.md are of this layout).
    #[inline(always)]
    fn robots_pass_of<const GRID: bool>(&mut self, push_objects: bool) -> bool {
        if GRID {
            self.robots_pass_grid(push_objects)
        } else {
            self.robots_pass::<false>(push_objects)
        }
    }

    fn robots_pass_grid(&mut self, push_objects: bool) -> bool {
        self.robots_pass::<true>(push_objects)
    }

    /// `objects_pass`; with the grid out of line (see `robots_pass_of`).
    #[inline(always)]
    fn objects_pass_of<const GRID: bool>(&mut self) -> bool {
        if GRID {
            self.objects_pass_grid()
        } else {
            self.objects_pass::<false>()
        }
    }

    fn objects_pass_grid(&mut self) -> bool {
        self.objects_pass::<true>()
    }

    /// Grid: starts the journal of a pass (and, with the woken sets off, wakes every
    /// check).
    #[inline(always)]
    fn begin_pass<const GRID: bool>(&mut self) {
        if GRID {
            let (n, m) = (self.robots.len(), self.objects.len());
            let a = &mut self.accel;
            if !a.speed_ups.woken_sets {
                let any_dirty = a.wake.any_dirty;
                a.wake.all(n, m, any_dirty);
            }
            a.journal.begin_pass(&a.wake, n, m);
        }
    }

    /// Grid: whether the pass just run changed nothing (see `Journal`).
    #[inline(always)]
    fn pass_changed_nothing<const GRID: bool>(&mut self) -> bool {
        let a = &mut self.accel;
        GRID && a.speed_ups.pass_journal
            && a.journal
                .pass_changed_nothing(&a.wake, &self.robots, &self.objects)
    }
}

#[cfg(test)]
mod tests {
    use super::{overlap, SKIN};

    /// Regression (a missed mutant: a depth of `rr · SKIN` for `rr + SKIN`): circles with
    /// (nearly) the same centre, closer than 1e-12 m, have no normal of their own; they are
    /// separated along +x by their whole contact distance plus the skin (radii 0.171 m
    /// and 0.10 m: 0.271 m + 1e-9 m). Bodies are never placed so, but the model must not
    /// divide by a zero distance if they meet so.
    #[test]
    fn coincident_circles_are_separated_along_x_by_their_contact_distance() {
        let rr = 0.171 + 0.10;
        for dx in [0.0, 1e-13, -1e-13] {
            assert_eq!(
                overlap(1.0, 2.0, 0.171, 1.0 + dx, 2.0, 0.10),
                Some((1.0, 0.0, rr + SKIN)),
                "{dx}"
            );
        }
    }
}
