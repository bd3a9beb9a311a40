//! Neighbour lists (grid path only; asked only through `near`): per robot, the robots and the free objects that can
//! touch it during one control step, so the contact passes of that step scan a short list
//! instead of walking the grid, without changing a single bit.
//!
//! At the start of every control step that uses the grid, each robot gets two lists, found
//! with the grid: the other robots whose centre is within `2·extent + SKIN` of its centre,
//! and the free objects within `extent + radius + SKIN` (`extent`: the largest distance
//! from a robot's centre to the edge of its shape with a held object). The object lists
//! are also stored transposed (per object, the robots that list it). Bodies then move, and
//! how far is *measured*, never predicted: every move of a body is reported to the index
//! (`World::robot_moved`, `World::object_moved`, the kinematic update), and there the
//! body's distance from where it was at the build is folded into the
//! largest displacement of its kind. While the two largest displacements of the kinds of
//! a pair sum to at most `SKIN`, two bodies that can touch now were within the list
//! distance at the build, so the lists hold every partner a contact check can find — a
//! superset, like the grid's candidates; the callers apply exactly the same tests and
//! combine them the same order-independent way (lowest index), hence the same bits.
//! When the displacements grow past the skin (a jam pushes something far) the lists are
//! set aside and the queries walk the grid again until the next build.
//!
//! Releasing an object makes a free object that no list was built for, so it voids the
//! lists for the rest of the step; a pick only turns a free object into a held one, which
//! every check skips. Adding bodies or changing the broad phase also voids them.
//!
//! Why: in a swarm each robot is checked against its neighbourhood several times per
//! control step (every sub-step, every contact pass that woke it, every wake of its
//! neighbours); each grid query visits 4–9 cells, mostly empty, while a list holds the few
//! bodies actually around. Measurements: docs/performance.md.

use crate::accel::grid::Grid;
use crate::accel::QUERY_MARGIN;
use crate::bodies::{Object, Robot};
use crate::params::WorldConfig;

/// How much farther than contact distance the lists reach, m: more than robots (0.031 m
/// per control step at full speed) and sliding objects (0.05 m at 0.5 m/s) move in a
/// control step, with room for the pushes of contact resolution.
pub(crate) const SKIN: f64 = 0.12;

/// Per robot, the robots and free objects near it (see the module docs).
#[derive(Clone, Debug, Default)]
pub(crate) struct Neighbours {
    /// The lists describe the current bodies (built this step; no body added, no object
    /// released since).
    valid: bool,
    /// The robot lists hold every robot that can touch a robot now.
    pub(crate) robots_ok: bool,
    /// The object lists (and their transpose) hold every free object that can touch a
    /// robot now.
    pub(crate) objects_ok: bool,
    /// Built since the last step began: the lists hold every body within the sensors'
    /// reach, where it is (`observe` may use them).
    pub(crate) fresh: bool,
    /// The object lists reach the grasp distance.
    pub(crate) pick_fits: bool,
    /// How far a robot / a free object may have moved, summed over a pair, before the lists
    /// miss a contact, m (at least `SKIN`).
    skin_robots: f64,
    skin_objects: f64,
    /// Robot and object centres at the build.
    robot_at: Vec<(f64, f64)>,
    object_at: Vec<(f64, f64)>,
    /// Largest squared displacement since the build of a robot / a free object, m².
    moved2_robot: f64,
    moved2_object: f64,
    /// Its square root, m.
    moved_object: f64,
    /// The strips of the last build.
    strips: Strips,
    /// Robots near robot i: `robot_list[robot_start[i]..robot_start[i + 1]]`.
    robot_start: Vec<u32>,
    robot_list: Vec<u32>,
    /// Free objects near robot i.
    object_start: Vec<u32>,
    object_list: Vec<u32>,
    /// Robots near object k (the transpose of the object lists).
    near_start: Vec<u32>,
    near_list: Vec<u32>,
    /// Scratch of the transposition.
    fill: Vec<u32>,
    /// Robots and objects sorted by strip, for the build.
    robot_strips: Sorted,
    object_strips: Sorted,
    /// Tests: the room the lists are judged by instead of what they have (a small one
    /// makes them unusable mid-step, so the grid fallbacks run).
    #[cfg(test)]
    pub(crate) test_skin: Option<f64>,
    /// Switched off (`SpeedUps::neighbour_lists`): never build lists (every query walks
    /// the grid).
    pub(crate) off: bool,
    /// Tests: builds, and lists that became unusable after a build.
    #[cfg(test)]
    pub(crate) builds: u64,
    #[cfg(test)]
    pub(crate) set_aside: u64,
}

/// Strips of equal width across the arena's longer side.
#[derive(Clone, Copy, Debug, Default)]
struct Strips {
    /// The strips run along x (they cut y) when the arena is at least as wide as long.
    across_y: bool,
    /// 1 / strip width, 1/m.
    inv: f64,
    count: usize,
}

impl Strips {
    fn layout(lx: f64, ly: f64, width: f64) -> Strips {
        let across_y = ly >= lx;
        let long = if across_y { ly } else { lx };
        // At most 2^20 strips (a larger arena gets wider strips).
        let width = width.max(long / f64::from(1u32 << 20));
        Strips {
            across_y,
            inv: 1.0 / width,
            count: ((long / width).ceil() as usize).max(1),
        }
    }

    /// The strip of a coordinate along the long side: monotone, clamped to the strips
    /// (`as` truncates and saturates; NaN gives 0).
    #[inline(always)]
    fn of(&self, x: f64, y: f64) -> usize {
        let v = if self.across_y { y } else { x };
        ((v * self.inv) as i64).clamp(0, self.count as i64 - 1) as usize
    }
}

/// A body's centre and index.
pub(crate) type Placed = (f64, f64, u32);

/// Bodies (centre and index) sorted by strip, counted into place.
#[derive(Clone, Debug, Default)]
struct Sorted {
    /// Bodies of strip s: `bodies[start[s]..start[s + 1]]`.
    start: Vec<u32>,
    bodies: Vec<Placed>,
    /// Scratch: each body's strip.
    strip: Vec<u32>,
}

impl Sorted {
    fn fill(&mut self, strips: &Strips, centres: impl Iterator<Item = (f64, f64)> + Clone) {
        self.start.clear();
        self.start.resize(strips.count + 1, 0);
        self.strip.clear();
        for (x, y) in centres.clone() {
            let s = strips.of(x, y);
            self.strip.push(s as u32);
            self.start[s + 1] += 1;
        }
        for s in 0..strips.count {
            self.start[s + 1] += self.start[s];
        }
        self.bodies.clear();
        self.bodies.resize(self.strip.len(), (0.0, 0.0, 0));
        // `start[s]` advances through strip s while it is filled, ending at the start of
        // strip s + 1; shifted back afterwards.
        for (i, (x, y)) in centres.enumerate() {
            let slot = &mut self.start[self.strip[i] as usize];
            self.bodies[*slot as usize] = (x, y, i as u32);
            *slot += 1;
        }
        for s in (1..=strips.count).rev() {
            self.start[s] = self.start[s - 1];
        }
        self.start[0] = 0;
    }

    /// Every body whose coordinate along the strips' axis is within `reach` of the
    /// point's (and some more).
    #[inline(always)]
    fn near(&self, strips: &Strips, x: f64, y: f64, reach: f64) -> &[Placed] {
        let (a, b) = if strips.across_y {
            (strips.of(x, y - reach), strips.of(x, y + reach))
        } else {
            (strips.of(x - reach, y), strips.of(x + reach, y))
        };
        &self.bodies[self.start[a] as usize..self.start[b + 1] as usize]
    }
}

/// Whether the squared displacement `d2` is above the largest so far; a NaN displacement
/// (never produced by the model) is, and is then stored as infinite, which voids the lists.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // deliberate: the negation keeps NaN in
fn exceeds(d2: f64, largest: f64) -> bool {
    !(d2 <= largest)
}

/// Raises `largest` to the squared displacement from `at` to (x, y) if that is larger (a
/// NaN one counts as infinite); returns whether it did.
#[inline(always)]
fn fold(at: (f64, f64), x: f64, y: f64, largest: &mut f64) -> bool {
    let (x0, y0) = at;
    let d2 = (x - x0) * (x - x0) + (y - y0) * (y - y0);
    if exceeds(d2, *largest) {
        *largest = if d2 >= 0.0 { d2 } else { f64::INFINITY };
        return true;
    }
    false
}

impl Neighbours {
    /// The lists no longer describe the bodies.
    #[inline(always)]
    pub(crate) fn void(&mut self) {
        self.valid = false;
        self.robots_ok = false;
        self.objects_ok = false;
        self.fresh = false;
    }

    /// Robots near robot `i` (usable while `robots_ok`).
    #[inline(always)]
    pub(crate) fn robots_near(&self, i: usize) -> &[u32] {
        &self.robot_list[self.robot_start[i] as usize..self.robot_start[i + 1] as usize]
    }

    /// Free objects near robot `i` (usable while `objects_ok`).
    #[inline(always)]
    pub(crate) fn objects_near(&self, i: usize) -> &[u32] {
        &self.object_list[self.object_start[i] as usize..self.object_start[i + 1] as usize]
    }

    /// Objects that may now lie within `half` of (x, y) along both axes, with their centres
    /// at the build and how far from (x, y) along each axis a centre at the build can be
    /// for the object to be that near now (`half` plus the largest displacement of a free
    /// object since the build); `None` when the lists are void or free objects moved far
    /// (then the grid is asked). An object free now was free at the build (a release
    /// voids the lists), so its displacement is measured.
    #[inline(always)]
    fn objects_around(&self, x: f64, y: f64, half: f64) -> Option<(&[Placed], f64)> {
        if !self.valid || exceeds(self.moved_object, SKIN) || !(x + y).is_finite() {
            return None;
        }
        let reach = half + self.moved_object;
        Some((self.object_strips.near(&self.strips, x, y, reach), reach))
    }

    /// Calls `f` with every object whose centre may be within `half` of (x, y) along both
    /// axes (and some more), like `Grid::for_each_near` on `grid`, the object grid: from
    /// the strips while they can tell (`objects_around`), else from the grid.
    #[inline(always)]
    pub(crate) fn for_each_object_near(
        &self,
        grid: &Grid,
        x: f64,
        y: f64,
        half: f64,
        mut f: impl FnMut(usize),
    ) {
        match self.objects_around(x, y, half) {
            Some((near, reach)) => {
                for &(bx, by, b) in near {
                    if (bx - x).abs() <= reach && (by - y).abs() <= reach {
                        f(b as usize);
                    }
                }
            }
            None => grid.for_each_near(x, y, half, f),
        }
    }

    /// Robots near object `k` (usable while `objects_ok`).
    #[inline(always)]
    pub(crate) fn robots_near_object(&self, k: usize) -> &[u32] {
        &self.near_list[self.near_start[k] as usize..self.near_start[k + 1] as usize]
    }

    /// Robot `i` is now at (x, y): fold its displacement in.
    #[inline(always)]
    pub(crate) fn robot_moved(&mut self, i: usize, x: f64, y: f64) {
        if self.valid && fold(self.robot_at[i], x, y, &mut self.moved2_robot) {
            self.judge();
        }
    }

    /// Free object `k` is now at (x, y): fold its displacement in.
    #[inline(always)]
    pub(crate) fn object_moved(&mut self, k: usize, x: f64, y: f64) {
        if self.valid && fold(self.object_at[k], x, y, &mut self.moved2_object) {
            self.judge();
        }
    }

    /// Decides which lists still hold every possible partner.
    #[cold]
    fn judge(&mut self) {
        let (r, o) = (self.moved2_robot.sqrt(), self.moved2_object.sqrt());
        self.moved_object = o;
        #[cfg(test)]
        let was = (self.robots_ok, self.objects_ok);
        self.robots_ok = self.valid && r + r <= self.skin_robots;
        self.objects_ok = self.valid && r + o <= self.skin_objects;
        #[cfg(test)]
        {
            self.set_aside += u64::from(was.0 && !self.robots_ok);
            self.set_aside += u64::from(was.1 && !self.objects_ok);
        }
    }
}

impl Neighbours {
    /// Builds every robot's lists from the current positions.
    pub(crate) fn build(&mut self, cfg: &WorldConfig, robots: &[Robot], objects: &[Object]) {
        let ext = cfg.robot_extent();
        let ro = cfg.arena.object_radius;
        let rr = cfg.robot.radius;
        let (ir, lidar) = (cfg.sensors.ir_range, cfg.sensors.lidar_range);
        // Contact distance plus the skin, and at least the sensors' reach: a LiDAR sees
        // robots whose centre is within its range plus a radius; an IR ray starts on the
        // body's edge.
        let contact_robot = 2.0 * ext;
        let contact_object = ext + ro;
        let near_robot = (contact_robot + SKIN).max(lidar + rr).max(rr + ir + rr);
        let near_object = (contact_object + SKIN).max(rr + ir + ro);
        self.skin_robots = near_robot - contact_robot;
        self.skin_objects = near_object - contact_object;
        #[cfg(test)]
        if let Some(skin) = self.test_skin {
            // Less room than the lists have: set aside sooner, never wrong.
            self.skin_robots = skin;
            self.skin_objects = skin;
        }
        self.pick_fits = cfg.pick_distance <= contact_object;
        let near_robot = near_robot + QUERY_MARGIN;
        let near_object = near_object + QUERY_MARGIN;
        let (lx, ly) = (cfg.arena.length, cfg.arena.width);
        let nb = self;
        let (rr2, ro2) = (near_robot * near_robot, near_object * near_object);
        // Strips across the arena's longer side, as wide as the robot lists reach: the
        // bodies within reach of a point lie in the strips of [y − reach, y + reach], one
        // contiguous run of the sorted bodies.
        let strips = Strips::layout(lx, ly, near_robot);
        nb.robot_strips
            .fill(&strips, robots.iter().map(|r| (r.x, r.y)));
        nb.object_strips
            .fill(&strips, objects.iter().map(|o| (o.x, o.y)));
        nb.robot_at.clear();
        nb.robot_at.extend(robots.iter().map(|r| (r.x, r.y)));
        nb.object_at.clear();
        nb.object_at.extend(objects.iter().map(|o| (o.x, o.y)));
        nb.robot_start.clear();
        nb.robot_list.clear();
        nb.object_start.clear();
        nb.object_list.clear();
        for (i, r) in robots.iter().enumerate() {
            nb.robot_start.push(nb.robot_list.len() as u32);
            nb.object_start.push(nb.object_list.len() as u32);
            for &(x, y, j) in nb.robot_strips.near(&strips, r.x, r.y, near_robot) {
                let (dx, dy) = (x - r.x, y - r.y);
                // `<=` is false for NaN: such a body is never a neighbour, and a NaN
                // position never certifies (below).
                if j as usize != i && dx * dx + dy * dy <= rr2 {
                    nb.robot_list.push(j);
                }
            }
            for &(x, y, k) in nb.object_strips.near(&strips, r.x, r.y, near_object) {
                let (dx, dy) = (x - r.x, y - r.y);
                if dx * dx + dy * dy <= ro2 {
                    nb.object_list.push(k);
                }
            }
        }
        nb.robot_start.push(nb.robot_list.len() as u32);
        nb.object_start.push(nb.object_list.len() as u32);
        // The transpose, by counting.
        nb.near_start.clear();
        nb.near_start.resize(objects.len() + 1, 0);
        for &k in &nb.object_list {
            nb.near_start[k as usize + 1] += 1;
        }
        for k in 0..objects.len() {
            nb.near_start[k + 1] += nb.near_start[k];
        }
        nb.near_list.clear();
        nb.near_list.resize(nb.object_list.len(), 0);
        nb.fill.clear();
        nb.fill.extend_from_slice(&nb.near_start);
        for i in 0..robots.len() {
            for &k in &nb.object_list[nb.object_start[i] as usize..nb.object_start[i + 1] as usize]
            {
                let slot = &mut nb.fill[k as usize];
                nb.near_list[*slot as usize] = i as u32;
                *slot += 1;
            }
        }
        // A body at a non-finite position (never produced by the model) gives no lists.
        let usable = nb
            .robot_at
            .iter()
            .chain(&nb.object_at)
            .all(|&(x, y)| (x + y).is_finite());
        #[cfg(test)]
        let usable = {
            nb.builds += 1;
            usable
        };
        let usable = usable && !nb.off;
        nb.valid = usable;
        nb.moved2_robot = 0.0;
        nb.moved2_object = 0.0;
        nb.moved_object = 0.0;
        nb.strips = strips;
        nb.robots_ok = usable;
        nb.objects_ok = usable;
        nb.fresh = usable;
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::accel::clearance::tests::bits;
    use crate::{Area, ArenaParams, BroadPhase, Command, Pose, RobotParams, Role, SensorParams};
    use crate::{SpeedUps, World, WorldConfig};

    /// A crowded grid world: 24 robots of every role over all areas of a 7.5 m × 12 m
    /// arena, 90 objects in the source, the slope and the cache (they slide, get pushed,
    /// picked and dropped, and jam).
    fn crowded(seed: u64) -> World {
        let cfg = WorldConfig::new(
            ArenaParams::default().with_width(12.0),
            RobotParams::default(),
            SensorParams::default(),
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut w = World::new(cfg, seed);
        let areas = [Area::Source, Area::Source, Area::Slope, Area::Cache];
        for k in 0..90 {
            w.place_objects(areas[k % 4], 1, &mut rng).unwrap();
        }
        let roles = [Role::Generalist, Role::Dropper, Role::Collector];
        for i in 0..24 {
            w.place_robot(Area::ALL[i % 4], roles[i % 3], &mut rng)
                .unwrap();
        }
        w.set_broad_phase(BroadPhase::Grid);
        w
    }

    /// Steps copies of one world side by side — the lists as built, lists never built,
    /// lists with a skin so thin they are set aside in most steps, and all pairs —
    /// driven by the readings with bursts of random commands; every reading and every
    /// state bit must agree. Returns the first three copies.
    fn side_by_side(seed: u64, steps: usize) -> [World; 3] {
        let lists = crowded(seed);
        let mut worlds = [lists.clone(), lists.clone(), lists.clone(), lists];
        worlds[1].set_speed_ups(SpeedUps {
            neighbour_lists: false,
            ..SpeedUps::ALL
        });
        worlds[2].accel.index.lists.test_skin = Some(0.004);
        worlds[3].set_broad_phase(BroadPhase::AllPairs);
        let n = worlds[0].robots().len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 31);
        let mut cmds = vec![Command::default(); n];
        for step in 0..steps {
            for (i, c) in cmds.iter_mut().enumerate() {
                let first = worlds[0].observe(i);
                for (k, w) in worlds.iter_mut().enumerate().skip(1) {
                    assert_eq!(
                        w.observe(i).map(f64::to_bits),
                        first.map(f64::to_bits),
                        "seed {seed}, step {step}, robot {i}, copy {k}"
                    );
                }
                if step % 25 == 0 {
                    *c = Command {
                        linear: rng.random_range(0.2..1.0),
                        angular: rng.random_range(-1.0..1.0),
                    };
                }
                c.angular = (c.angular + 0.3 * (first[3] - first[4])).clamp(-1.0, 1.0);
            }
            for w in &mut worlds {
                w.step(&cmds);
            }
            let b = bits(&worlds[0]);
            for (k, w) in worlds.iter().enumerate().skip(1) {
                assert!(bits(w) == b, "seed {seed}, step {step}, copy {k}");
            }
        }
        let [a, b, c, _] = worlds;
        [a, b, c]
    }

    #[test]
    fn neighbour_lists_and_their_grid_fallbacks_change_no_bit() {
        let (mut built, mut thin_set_aside, mut thin_builds) = (0, 0, 0);
        let (mut picks, mut ended) = (0, 0);
        for seed in 0..4 {
            let [lists, off, thin] = side_by_side(seed, 600);
            assert!(lists.uses_grid() && lists.robots().len() + lists.objects().len() > 100);
            assert!(!off.accel.index.lists.valid && off.accel.index.lists.set_aside == 0);
            built += lists.accel.index.lists.builds;
            thin_set_aside += thin.accel.index.lists.set_aside;
            thin_builds += thin.accel.index.lists.builds;
            picks += lists.robots().iter().filter(|r| r.held.is_some()).count();
            ended += lists.accel.journal.ended;
        }
        // Jams came to rest in a loop and their phases ended early (`Journal`), with the
        // same bits as the all-pairs copy, which runs every pass.
        assert!(ended > 0, "no phase ended early");
        // Lists were built every step (and once more for the first readings) ...
        assert!(built >= 4 * 600, "{built}");
        // ... the thin skin set them aside mid-step in most steps, so the fallbacks ran ...
        assert!(
            thin_set_aside > thin_builds / 2,
            "{thin_set_aside} of {thin_builds}"
        );
        // ... and robots carried objects (picks and drops happened with lists in use).
        assert!(picks > 0);
    }

    /// Regression (a missed mutant: the squared displacement `dx² + 2·dy`, negative for a
    /// move towards −y, so the lists were never set aside): a robot that drives farther
    /// than the skin in one control step — a 2 s control period, 40 sub-steps, so it covers
    /// about 0.56 m — towards a free object 0.7 m ahead, beyond the lists' reach of 0.59 m
    /// at the build, along each of +x, −x, +y and −y. It stops at the object: centres
    /// never closer than the radii's sum 0.271 m (0.171 + 0.10), the object pushed or
    /// picked, and the same bits as all pairs, with the lists set aside mid-step.
    #[test]
    fn a_robot_driving_past_the_skin_in_one_step_meets_the_object_the_lists_lack() {
        use std::f64::consts::{FRAC_PI_2, PI};
        let robot = RobotParams {
            control_period: 2.0,
            substeps: 40,
            ..RobotParams::default()
        };
        let cfg = WorldConfig::new(ArenaParams::default(), robot, SensorParams::default()).unwrap();
        // Robot centre, heading; the object 0.7 m ahead (the nest: no slope, no friction).
        let runs = [
            (0.3, 2.0, 0.0),
            (1.3, 2.0, PI),
            (1.0, 1.4, FRAC_PI_2),
            (1.0, 2.6, -FRAC_PI_2),
        ];
        for (x, y, theta) in runs {
            let (ox, oy) = (x + 0.7 * theta.cos(), y + 0.7 * theta.sin());
            let mut lists = World::new(cfg.clone(), 3);
            lists
                .add_robot(Pose { x, y, theta }, Role::Generalist)
                .unwrap();
            lists.add_object(ox, oy).unwrap();
            lists.set_broad_phase(BroadPhase::Grid);
            let mut all_pairs = lists.clone();
            all_pairs.set_broad_phase(BroadPhase::AllPairs);
            let go = [Command {
                linear: 1.0,
                angular: 0.0,
            }];
            for step in 0..3 {
                lists.step(&go);
                all_pairs.step(&go);
                let (r, o) = (&lists.robots()[0], &lists.objects()[0]);
                let gap = (o.x - r.x).hypot(o.y - r.y);
                assert!(gap >= 0.271 - 1e-9, "heading {theta}, step {step}: {gap}");
                assert!(
                    bits(&lists) == bits(&all_pairs),
                    "heading {theta}, step {step}"
                );
            }
            let (r, o) = (&lists.robots()[0], &lists.objects()[0]);
            assert!(o.held_by.is_some() || (o.x - ox).hypot(o.y - oy) > 0.1);
            assert!((r.x - x).hypot(r.y - y) > 0.45, "heading {theta}");
            assert!(lists.uses_grid() && lists.accel.index.lists.set_aside > 0);
        }
    }

    /// Regression (a missed mutant: the object lists reaching `contact − SKIN` instead of
    /// `contact + SKIN`): with an IR range of 0.05 m the sensors no longer stretch the
    /// object lists, so they reach the contact distance of a carried object (0.171 +
    /// 2 · 0.10 + 0.10 = 0.471 m) plus the skin because of the skin alone. A generalist in
    /// the source picks the object touching its front, then turns on the spot (its centre
    /// never moves, so nothing sets the lists aside) towards a free object 0.42 m to its
    /// left: the carried object, 0.271 m ahead of the centre, sweeps into it and pushes it,
    /// with the same bits as all pairs.
    #[test]
    fn with_a_short_ir_range_the_object_lists_still_reach_a_carried_objects_contacts() {
        let sensors = SensorParams {
            ir_range: 0.05,
            ..SensorParams::default()
        };
        let cfg =
            WorldConfig::new(ArenaParams::default(), RobotParams::default(), sensors).unwrap();
        let mut lists = World::new(cfg, 5);
        let pose = Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        };
        lists.add_robot(pose, Role::Generalist).unwrap();
        lists.add_object(7.0 + 0.171 + 0.10 + 0.01, 2.0).unwrap();
        lists.add_object(7.0, 2.42).unwrap();
        lists.set_broad_phase(BroadPhase::Grid);
        let mut all_pairs = lists.clone();
        all_pairs.set_broad_phase(BroadPhase::AllPairs);
        for step in 0..30 {
            let turn = [Command {
                linear: 0.0,
                angular: if step == 0 { 0.0 } else { 1.0 },
            }];
            lists.step(&turn);
            all_pairs.step(&turn);
            assert!(bits(&lists) == bits(&all_pairs), "step {step}");
        }
        let (r, free) = (&lists.robots()[0], &lists.objects()[1]);
        assert_eq!(r.held, Some(0));
        assert!((r.x, r.y) == (7.0, 2.0), "{} {}", r.x, r.y);
        assert!(
            (free.x - 7.0).hypot(free.y - 2.42) > 0.05,
            "{} {}",
            free.x,
            free.y
        );
        assert!(lists.uses_grid() && lists.accel.index.lists.builds > 0);
    }

    /// `for_each_object_near` reaches `half` plus, not less, the free objects' largest
    /// displacement since the build (a mutant of `objects_around`): an object built at
    /// (3.0, 2.0) that then moved 0.05 m along +x is within 0.2 m of (3.24, 2.0) now,
    /// 0.24 m from its centre at the build, and must be among the candidates there.
    #[test]
    fn an_object_moved_since_the_build_is_found_where_it_is_now() {
        use crate::accel::grid::Grid;
        let cfg = WorldConfig::spec_default();
        let mut w = World::new(cfg.clone(), 1);
        let me = Pose {
            x: 6.5,
            y: 3.0,
            theta: 0.0,
        };
        w.add_robot(me, Role::Dropper).unwrap();
        w.add_object(3.0, 2.0).unwrap();
        w.add_object(3.0, 1.0).unwrap();
        let mut nb = super::Neighbours::default();
        nb.build(&cfg, &w.robots, &w.objects);
        assert!(nb.valid);
        w.objects[0].x += 0.05;
        nb.object_moved(0, w.objects[0].x, w.objects[0].y);
        assert!((nb.moved_object - 0.05).abs() < 1e-12);
        // The lists can tell (the grid is asked only when they cannot).
        assert!(nb.objects_around(3.24, 2.0, 0.2).is_some());
        let mut grid = Grid::new(1.0, cfg.arena.length, cfg.arena.width);
        grid.rebuild(w.objects.iter().map(|o| (o.x, o.y)));
        let mut found = Vec::new();
        nb.for_each_object_near(&grid, 3.24, 2.0, 0.2, |k| found.push(k));
        assert!(found.contains(&0), "{found:?}");
    }

    /// Regression (a missed mutant: the robot lists' contact distance `2 / extent` for
    /// `2 · extent`, smaller only for an extent above 1 m, and the skin then measured from
    /// it): robots of radius 1 m (extent 1.2 m, lists reaching 2.52 m) start 2.3 m apart and
    /// drive at each other for 0.8 s control steps, each covering about 0.19 m a step:
    /// they stop at contact (centres 2 m apart) with the same bits as all pairs.
    #[test]
    fn robots_a_metre_in_radius_meet_through_the_lists() {
        use std::f64::consts::PI;
        let robot = RobotParams {
            radius: 1.0,
            control_period: 0.8,
            substeps: 16,
            ..RobotParams::default()
        };
        let cfg = WorldConfig::new(ArenaParams::default(), robot, SensorParams::default()).unwrap();
        let mut lists = World::new(cfg, 7);
        for (x, theta) in [(2.6, 0.0), (4.9, PI)] {
            lists
                .add_robot(Pose { x, y: 2.0, theta }, Role::Collector)
                .unwrap();
        }
        lists.set_broad_phase(BroadPhase::Grid);
        let mut all_pairs = lists.clone();
        all_pairs.set_broad_phase(BroadPhase::AllPairs);
        let go = [Command {
            linear: 1.0,
            angular: 0.0,
        }; 2];
        for step in 0..4 {
            lists.step(&go);
            all_pairs.step(&go);
            let (a, b) = (&lists.robots()[0], &lists.robots()[1]);
            let gap = (b.x - a.x).hypot(b.y - a.y);
            assert!(gap >= 2.0 - 1e-9, "step {step}: centres {gap} apart");
            assert!(bits(&lists) == bits(&all_pairs), "step {step}");
        }
        let (a, b) = (&lists.robots()[0], &lists.robots()[1]);
        assert!(a.x > 2.7 && b.x < 4.8, "{} {}", a.x, b.x);
        assert!((b.x - a.x).hypot(b.y - a.y) < 2.0 + 1e-6, "not in contact");
        assert!(lists.uses_grid() && lists.accel.index.lists.builds > 0);
    }
}
