//! Contact resolution: no body ends a sub-step inside another or outside the arena.
//!
//! Contacts are kinematic (positional projection, Gauss–Seidel): walls never move; a robot
//! and the object it holds form one rigid shape; robots push free objects fully out of their
//! way; robot–robot and object–object overlaps are shared half and half. A second phase then
//! treats free objects as fixed and moves robots back, so an object pinned against a wall
//! or another object blocks the robot instead of being driven into it.
//!
//! Every pass visits the pairs in index order and only overlapping pairs change anything,
//! so a pass is "for each body in order, resolve the next overlapping partner with a
//! higher index, until there is none". The all-pairs code finds that partner by scanning
//! every body; with the grid (`GRID = true`) the same read-only test runs only on the
//! bodies the grid returns near the body, and the lowest index wins: the same partner, the
//! same arithmetic, the same bits. Every body a pass moves is re-linked in the grid at once.

use crate::world::{World, QUERY_MARGIN};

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

impl World {
    #[inline(always)]
    fn parts(&self, i: usize) -> ([Part; 2], usize) {
        let r = &self.robots[i];
        let body = Part {
            dx: 0.0,
            dy: 0.0,
            r: self.cfg.robot.radius,
        };
        match r.held {
            Some(k) => {
                let o = &self.objects[k];
                (
                    [
                        body,
                        Part {
                            dx: o.x - r.x,
                            dy: o.y - r.y,
                            r: self.cfg.arena.object_radius,
                        },
                    ],
                    2,
                )
            }
            None => ([body, body], 1),
        }
    }

    #[inline(always)]
    fn shift_robot<const GRID: bool>(&mut self, i: usize, sx: f64, sy: f64) {
        if GRID {
            self.note_robot(i);
        }
        let r = &mut self.robots[i];
        r.x += sx;
        r.y += sy;
        if let Some(k) = r.held {
            self.objects[k].x += sx;
            self.objects[k].y += sy;
        }
        if GRID {
            self.robot_moved(i);
        }
    }

    /// Robot `i` (and its held object) moved: note its displacement for the neighbour
    /// lists, leave re-linking it in the grids for when the grid is asked
    /// (`robots_unlinked`), and wake the checks it can affect — its own walls and
    /// robot–object checks, and the robot–robot checks of every robot near where it is now.
    pub(crate) fn robot_moved(&mut self, i: usize) {
        let r = &self.robots[i];
        self.neighbours.robot_moved(i, r.x, r.y);
        self.robots_unlinked = true;
        self.wake.walls.insert(i);
        self.wake.robot_objects.insert(i);
        let half = 2.0 * self.robot_extent() + QUERY_MARGIN;
        let wake = &mut self.wake.robots;
        if self.neighbours.robots_ok {
            wake.insert(i);
            for &j in self.neighbours.robots_near(i) {
                wake.insert(j as usize);
            }
            return;
        }
        self.link_robots();
        let (r, wake) = (&self.robots[i], &mut self.wake.robots);
        self.robot_grid
            .for_each_near(r.x, r.y, half, |j| wake.insert(j));
    }

    /// Free object `k` moved: re-link it and wake its walls check, the object–object
    /// checks of the objects near it (itself included) and the robot–object checks of the
    /// robots near it.
    pub(crate) fn object_moved(&mut self, k: usize) {
        let o = &self.objects[k];
        let (x, y) = (o.x, o.y);
        self.object_grid.update(k, x, y);
        self.neighbours.object_moved(k, x, y);
        self.may_slide.insert(k);
        self.wake.object_walls.insert(k);
        self.wake.any_dirty = true;
        let ro = self.cfg.arena.object_radius;
        let half = self.robot_extent() + ro + QUERY_MARGIN;
        let wake = &mut self.wake.robot_objects;
        if self.neighbours.objects_ok {
            for &i in self.neighbours.robots_near_object(k) {
                wake.insert(i as usize);
            }
        } else {
            self.link_robots();
            let wake = &mut self.wake.robot_objects;
            self.robot_grid
                .for_each_near(x, y, half, |i| wake.insert(i));
        }
        let wake = &mut self.wake.pairs;
        let half = 2.0 * ro + QUERY_MARGIN;
        self.neighbours
            .for_each_object_near(&self.object_grid, x, y, half, |b| wake.insert(b));
    }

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
            self.shift_robot::<GRID>(i, sx, sy);
            true
        } else {
            false
        }
    }

    /// Separates robots `i` and `j`, half each; returns whether they overlapped.
    #[inline(always)]
    fn robot_robot<const GRID: bool>(&mut self, i: usize, j: usize) -> bool {
        let (pi, ni) = self.parts(i);
        let (pj, nj) = self.parts(j);
        let mut any = false;
        for a in &pi[..ni] {
            for b in &pj[..nj] {
                let (ri, rj) = (&self.robots[i], &self.robots[j]);
                if let Some((nx, ny, depth)) =
                    overlap(ri.x + a.dx, ri.y + a.dy, a.r, rj.x + b.dx, rj.y + b.dy, b.r)
                {
                    let h = 0.5 * depth;
                    self.shift_robot::<GRID>(i, -nx * h, -ny * h);
                    self.shift_robot::<GRID>(j, nx * h, ny * h);
                    any = true;
                }
            }
        }
        any
    }

    /// Whether `robot_robot(i, j)` would move anything: some circle of one overlaps some
    /// circle of the other (the test of `overlap`, on the same numbers).
    #[inline(always)]
    fn robots_overlap(&self, i: usize, j: usize) -> bool {
        let (pi, ni) = self.parts(i);
        let (pj, nj) = self.parts(j);
        let (ri, rj) = (&self.robots[i], &self.robots[j]);
        pi[..ni].iter().any(|a| {
            pj[..nj].iter().any(|b| {
                overlap(ri.x + a.dx, ri.y + a.dy, a.r, rj.x + b.dx, rj.y + b.dy, b.r).is_some()
            })
        })
    }

    /// The lowest robot index from `from` on whose shape overlaps robot `i`'s (grid).
    #[inline]
    fn next_overlapping_robot(&mut self, i: usize, from: usize) -> Option<usize> {
        if !self.neighbours.robots_ok {
            self.link_robots();
        }
        let mut best: Option<usize> = None;
        let mut consider = |j: usize| {
            if j >= from && best.is_none_or(|b| j < b) && self.robots_overlap(i, j) {
                best = Some(j);
            }
        };
        if self.neighbours.robots_ok {
            for &j in self.neighbours.robots_near(i) {
                consider(j as usize);
            }
        } else {
            let r = &self.robots[i];
            let half = 2.0 * self.robot_extent() + QUERY_MARGIN;
            self.robot_grid.for_each_near(r.x, r.y, half, consider);
        }
        best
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
        let mut any = false;
        let mut k = 0;
        while let Some(hit) = self.next_overlapping_object::<GRID>(i, k) {
            let (parts, n) = self.parts(i);
            for p in &parts[..n] {
                let (rx, ry) = (self.robots[i].x + p.dx, self.robots[i].y + p.dy);
                let o = &self.objects[hit];
                if let Some((nx, ny, depth)) = overlap(rx, ry, p.r, o.x, o.y, ro) {
                    if push {
                        if GRID {
                            self.note_object(hit);
                        }
                        let o = &mut self.objects[hit];
                        o.x += nx * depth;
                        o.y += ny * depth;
                        self.dirty[hit] = true;
                        if GRID {
                            self.object_moved(hit);
                        }
                    } else {
                        self.shift_robot::<GRID>(i, -nx * depth, -ny * depth);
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
        let (parts, n) = self.parts(i);
        let (x, y) = (self.robots[i].x, self.robots[i].y);
        // Absolute circle centres and squared contact distances, as `overlap` computes them.
        let mut circles = [(0.0, 0.0, 0.0); 2];
        for (c, p) in circles.iter_mut().zip(&parts[..n]) {
            let rr = p.r + ro;
            *c = (x + p.dx, y + p.dy, rr * rr);
        }
        let circles = &circles[..n];
        if GRID {
            let mut best: Option<usize> = None;
            let mut consider = |k: usize| {
                if k >= from && best.is_none_or(|b| k < b) {
                    let o = &self.objects[k];
                    if o.held_by.is_none()
                        && circles.iter().any(|&(cx, cy, rr2)| {
                            let (dx, dy) = (o.x - cx, o.y - cy);
                            not_apart(dx * dx + dy * dy, rr2)
                        })
                    {
                        best = Some(k);
                    }
                }
            };
            if self.neighbours.objects_ok {
                for &k in self.neighbours.objects_near(i) {
                    consider(k as usize);
                }
            } else {
                let half = self.robot_extent() + ro + QUERY_MARGIN;
                self.object_grid.for_each_near(x, y, half, consider);
            }
            return best;
        }
        self.objects
            .get(from..)?
            .iter()
            .position(|o| {
                o.held_by.is_none()
                    && circles.iter().any(|&(cx, cy, rr2)| {
                        let (dx, dy) = (o.x - cx, o.y - cy);
                        not_apart(dx * dx + dy * dy, rr2)
                    })
            })
            .map(|j| from + j)
    }

    /// The lowest free object index from `from` on that overlaps free object `a`, where
    /// one of the two moved (grid; the test of `objects_pass`).
    #[inline]
    fn next_overlapping_pair(&self, a: usize, from: usize, rr2: f64) -> Option<usize> {
        let (oa, da) = (&self.objects[a], self.dirty[a]);
        let half = 2.0 * self.cfg.arena.object_radius + QUERY_MARGIN;
        let mut best: Option<usize> = None;
        let consider = |b: usize| {
            if b >= from && best.is_none_or(|k| b < k) {
                let ob = &self.objects[b];
                let (dx, dy) = (ob.x - oa.x, ob.y - oa.y);
                if ob.held_by.is_none()
                    && (da || self.dirty[b])
                    && not_apart(dx * dx + dy * dy, rr2)
                {
                    best = Some(b);
                }
            }
        };
        self.neighbours
            .for_each_object_near(&self.object_grid, oa.x, oa.y, half, consider);
        best
    }

    /// `objects_pass` over the woken objects only (grid).
    fn objects_pass_woken(&mut self) -> bool {
        if !self.wake.any_dirty {
            return false;
        }
        let ro = self.cfg.arena.object_radius;
        let (lx, ly) = (self.cfg.arena.length, self.cfg.arena.width);
        let rr2 = (ro + ro) * (ro + ro);
        let mut any = false;
        let mut from = 0;
        while let Some(a) = self.wake.pairs.take_from(from) {
            from = a + 1;
            if self.objects[a].held_by.is_some() {
                continue;
            }
            let mut next = a + 1;
            while let Some(b) = self.next_overlapping_pair(a, next, rr2) {
                let (oa, ob) = (&self.objects[a], &self.objects[b]);
                if let Some((nx, ny, depth)) = overlap(oa.x, oa.y, ro, ob.x, ob.y, ro) {
                    let h = 0.5 * depth;
                    self.note_object(a);
                    self.note_object(b);
                    self.objects[a].x -= nx * h;
                    self.objects[a].y -= ny * h;
                    self.objects[b].x += nx * h;
                    self.objects[b].y += ny * h;
                    self.dirty[a] = true;
                    self.dirty[b] = true;
                    self.object_moved(a);
                    self.object_moved(b);
                    any = true;
                }
                next = b + 1;
            }
        }
        let mut from = 0;
        while let Some(k) = self.wake.object_walls.take_from(from) {
            from = k + 1;
            let o = &self.objects[k];
            if !self.dirty[k] || o.held_by.is_some() {
                continue;
            }
            let (sx, sy) = wall_shift(o.x, o.y, ro, lx, ly);
            if sx != 0.0 || sy != 0.0 {
                self.note_object(k);
                let o = &mut self.objects[k];
                o.x += sx;
                o.y += sy;
                self.object_moved(k);
                any = true;
            }
        }
        any
    }

    #[inline(always)]
    fn objects_pass<const GRID: bool>(&mut self) -> bool {
        if GRID {
            return self.objects_pass_woken();
        }
        if !self.dirty.contains(&true) {
            return false;
        }
        let ro = self.cfg.arena.object_radius;
        let (lx, ly) = (self.cfg.arena.length, self.cfg.arena.width);
        let mut any = false;
        let m = self.objects.len();
        let rr2 = (ro + ro) * (ro + ro);
        for a in 0..m {
            if self.objects[a].held_by.is_some() {
                continue;
            }
            let mut from = a + 1;
            // Read-only scan for the next pair to separate (the test of `overlap`).
            while let Some(b) = {
                let (oa, da) = (&self.objects[a], self.dirty[a]);
                self.objects[from..]
                    .iter()
                    .zip(&self.dirty[from..])
                    .position(|(ob, &db)| {
                        let (dx, dy) = (ob.x - oa.x, ob.y - oa.y);
                        ob.held_by.is_none() && (da || db) && not_apart(dx * dx + dy * dy, rr2)
                    })
                    .map(|j| from + j)
            } {
                let (oa, ob) = (&self.objects[a], &self.objects[b]);
                if let Some((nx, ny, depth)) = overlap(oa.x, oa.y, ro, ob.x, ob.y, ro) {
                    let h = 0.5 * depth;
                    self.objects[a].x -= nx * h;
                    self.objects[a].y -= ny * h;
                    self.objects[b].x += nx * h;
                    self.objects[b].y += ny * h;
                    self.dirty[a] = true;
                    self.dirty[b] = true;
                    any = true;
                }
                from = b + 1;
            }
        }
        for (o, _) in self
            .objects
            .iter_mut()
            .zip(&self.dirty)
            .filter(|(o, d)| **d && o.held_by.is_none())
        {
            let (sx, sy) = wall_shift(o.x, o.y, ro, lx, ly);
            if sx != 0.0 || sy != 0.0 {
                o.x += sx;
                o.y += sy;
                any = true;
            }
        }
        if any {
            self.clearance.unfolded = true;
        }
        any
    }

    /// `robots_pass` over the woken robots only (grid).
    fn robots_pass_woken(&mut self, push_objects: bool) -> bool {
        let mut any = false;
        let mut from = 0;
        while let Some(i) = self.wake.walls.take_from(from) {
            any |= self.robot_walls::<true>(i);
            from = i + 1;
        }
        let mut pushed = false;
        let mut from = 0;
        while let Some(i) = self.wake.robots.take_from(from) {
            let mut next = i + 1;
            while let Some(j) = self.next_overlapping_robot(i, next) {
                pushed |= self.robot_robot::<true>(i, j);
                next = j + 1;
            }
            from = i + 1;
        }
        let mut from = 0;
        while let Some(i) = self.wake.robot_objects.take_from(from) {
            pushed |= self.robot_objects::<true>(i, push_objects);
            from = i + 1;
        }
        if pushed {
            let mut from = 0;
            while let Some(i) = self.wake.walls.take_from(from) {
                self.robot_walls::<true>(i);
                from = i + 1;
            }
        }
        any | pushed
    }

    #[inline(always)]
    fn robots_pass<const GRID: bool>(&mut self, push_objects: bool) -> bool {
        if GRID {
            return self.robots_pass_woken(push_objects);
        }
        let mut any = false;
        let n = self.robots.len();
        for i in 0..n {
            any |= self.robot_walls::<GRID>(i);
        }
        if self.robots_clear() {
            // Provably no robot overlaps a robot or a free object: the rest of the pass
            // would find nothing (see `clearance`).
            return any;
        }
        let mut pushed = false;
        for i in 0..n {
            for j in i + 1..n {
                pushed |= self.robot_robot::<GRID>(i, j);
            }
        }
        for i in 0..n {
            pushed |= self.robot_objects::<GRID>(i, push_objects);
        }
        if pushed {
            // Objects may have been pushed.
            self.clearance.unfolded = true;
            for i in 0..n {
                self.robot_walls::<GRID>(i);
            }
        }
        any | pushed
    }

    /// Resolves all overlaps (see the module docs). Object pairs are checked only when one
    /// of the two moved since the last resolution.
    #[inline(always)]
    pub(crate) fn resolve_contacts<const GRID: bool>(&mut self) {
        if GRID {
            self.ensure_grids();
            self.wake.any_dirty = self.dirty.contains(&true);
            self.resolve_phases::<true>();
        } else {
            self.grid_stale = true;
            self.resolve_phases::<false>();
            self.fold_object_moves();
        }
        if self.dirty.contains(&true) {
            self.dirty.fill(false);
        }
    }

    /// The passes of both phases. With the grid, a pass that moved bodies only to put
    /// them back exactly where they were, changed no dirty flag and left the woken sets as
    /// it found them (a jam that has come to rest in a loop, see `Journal`) would be
    /// repeated identically by every pass left in its phase, so the phase ends there.
    #[inline(always)]
    fn resolve_phases<const GRID: bool>(&mut self) {
        for _ in 0..ITERATIONS {
            if GRID {
                self.begin_pass();
            }
            let robots = self.robots_pass::<GRID>(true);
            let objects = self.objects_pass::<GRID>();
            if !robots && !objects {
                return;
            }
            if GRID && self.pass_changed_nothing() {
                break;
            }
        }
        for _ in 0..BLOCK_ITERATIONS {
            if GRID {
                self.begin_pass();
            }
            let objects = self.objects_pass::<GRID>();
            let robots = self.robots_pass::<GRID>(false);
            if !robots && !objects {
                return;
            }
            if GRID && self.pass_changed_nothing() {
                return;
            }
        }
    }

    /// Starts the journal of a pass (grid): the woken sets now, no body noted.
    #[inline]
    fn begin_pass(&mut self) {
        let j = &mut self.journal;
        j.wake.copy_from(&self.wake);
        for &(i, _, _) in &j.robots {
            j.robot_seen[i as usize] = false;
        }
        for &(k, _, _) in &j.objects {
            j.object_seen[k as usize] = false;
        }
        j.robots.clear();
        j.objects.clear();
        j.robot_seen.resize(self.robots.len(), false);
        j.object_seen.resize(self.objects.len(), false);
        j.dirtied = false;
    }

    /// Robot `i` (and its held object) is about to move: note where it is, the first time
    /// in this pass.
    #[inline(always)]
    fn note_robot(&mut self, i: usize) {
        let j = &mut self.journal;
        if !j.robot_seen[i] {
            j.robot_seen[i] = true;
            let r = &self.robots[i];
            j.robots.push((i as u32, r.x.to_bits(), r.y.to_bits()));
            if let Some(k) = r.held {
                if !j.object_seen[k] {
                    j.object_seen[k] = true;
                    let o = &self.objects[k];
                    j.objects.push((k as u32, o.x.to_bits(), o.y.to_bits()));
                }
            }
        }
    }

    /// Free object `k` is about to move (and be marked dirty): note where it is, the first
    /// time in this pass, and whether it was clean.
    #[inline(always)]
    fn note_object(&mut self, k: usize) {
        let j = &mut self.journal;
        j.dirtied |= !self.dirty[k];
        if !j.object_seen[k] {
            j.object_seen[k] = true;
            let o = &self.objects[k];
            j.objects.push((k as u32, o.x.to_bits(), o.y.to_bits()));
        }
    }

    /// Whether the pass just run left every body, dirty flag and woken set as it found them.
    #[inline]
    fn pass_changed_nothing(&mut self) -> bool {
        let j = &self.journal;
        let same = !j.dirtied
            && j.robots.iter().all(|&(i, x, y)| {
                let r = &self.robots[i as usize];
                r.x.to_bits() == x && r.y.to_bits() == y
            })
            && j.objects.iter().all(|&(k, x, y)| {
                let o = &self.objects[k as usize];
                o.x.to_bits() == x && o.y.to_bits() == y
            })
            && j.wake == self.wake;
        #[cfg(test)]
        {
            self.journal.ended += u64::from(same);
        }
        same
    }
}
