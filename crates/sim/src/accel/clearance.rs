//! The clearance certificate: lets the all-pairs contact code skip the robot–robot and
//! robot–object part of a robots pass when it provably finds nothing, without changing a
//! single bit.
//!
//! That part of a pass changes nothing and reports nothing when no robot's shape overlaps
//! another robot or a free object. Measuring that costs about as much as the scan itself,
//! so it is measured once and carried forward: at *certification* the certificate stores
//! every body's position and, per robot, its clearance — the smallest gap from the robot's
//! reach (the circle around its centre that holds its body and any held object) to another
//! robot's reach or to a free object. A gap shrinks at most by how far the two bodies moved
//! since, so while for every robot
//! `moved(robot) + max(moved(any robot), moved(any free object)) < clearance − margin`
//! no such overlap can exist and the scan is skipped. Walls are tested directly every pass
//! (cheap; a robot pressed against a wall would otherwise void the certificate).
//!
//! "Moved" is measured, never predicted: a robot's displacement is its distance (L1, an
//! upper bound of the Euclidean one) from where it was at certification, whatever moved it;
//! every free object that moves is marked dirty by the code that moves it (sliding,
//! pushing, separation, walls), and the displacement of the dirty objects is folded into
//! the objects' maximum before the dirty flags are cleared. Events that change the shapes
//! or the set of free objects (a pick or a release, an added body, another broad phase)
//! void the certificate. The margin (`MARGIN_M`, scaled with the arena) is far above the
//! rounding of the positions, so the contact tests, which compare rounded squared
//! distances, agree with the real geometry wherever the certificate claims a gap.
//!
//! When a fresh certificate still shows a robot touching something, certification pauses
//! for a few passes (`RETRY_AFTER`), twice as many after each further failure in a row
//! (up to `MAX_DOUBLINGS` times), so scenes in lasting contact pay little for it.
//! Only the all-pairs path (small worlds) uses it; the grid has its own woken sets. It
//! never moves a body; it reads positions and the dirty flags.

use crate::bodies::{Object, Robot};
use crate::params::WorldConfig;

/// Safety margin of every certified gap, m per m of arena size (length + width), and at
/// least this many metres: rounding errors of the positions are ~1e-16 of their size.
const MARGIN_M: f64 = 1e-6;
/// After a fresh certificate failed (something touches), passes to wait before trying again;
/// doubled after each further failure in a row, up to `RETRY_AFTER << MAX_DOUBLINGS`.
const RETRY_AFTER: u32 = 4;
/// Doublings of the wait after failures in a row.
const MAX_DOUBLINGS: u32 = 4;

/// Positions and clearances at the last certification (see the module docs).
#[derive(Clone, Debug, Default)]
pub(crate) struct Clearance {
    /// Whether the stored positions and clearances describe the current shapes and the
    /// current set of free objects.
    pub(crate) valid: bool,
    /// Passes left before certification is tried again after a failure.
    wait: u32,
    /// Fresh certificates that failed in a row.
    failures: u32,
    /// Robot centres at certification.
    robot_at: Vec<(f64, f64)>,
    /// Per robot, its clearance at certification, m, less the margin.
    robot_gap: Vec<f64>,
    /// Object centres at certification.
    object_at: Vec<(f64, f64)>,
    /// Upper bound on how far any free object moved since certification (L1), m.
    object_moved: f64,
    /// Some free object may have moved (and be marked dirty) since the last fold.
    pub(crate) unfolded: bool,
    /// Tests: robots passes the certificate skipped.
    #[cfg(test)]
    pub(crate) skipped: u64,
}

impl Clearance {
    /// Measures the clearances now (see the module docs); returns whether they certify, that
    /// is whether every robot's clearance is positive.
    ///
    /// It stops at the first gap within the margin: that robot's clearance (the smallest of
    /// its gaps, less the margin) is then not positive whatever its other gaps are, so the
    /// certificate fails as the full measurement would, and the caller marks it not valid
    /// (nothing stored here is read until a measurement certifies). Robot pairs are
    /// measured first (robots in lasting contact fail there), each pair's distance once
    /// for both robots (`hypot` is symmetric: the two differences are exact negatives),
    /// each robot's gap with its own order of subtraction; the positions are stored only
    /// when the certificate holds.
    fn certify(&mut self, cfg: &WorldConfig, robots: &[Robot], objects: &[Object]) -> bool {
        let (lx, ly) = (cfg.arena.length, cfg.arena.width);
        let margin = MARGIN_M * (lx + ly).max(1.0);
        let ro = cfg.arena.object_radius;
        let rr = cfg.robot.radius;
        let ext = cfg.robot_extent();
        // The radius around a robot's centre that holds its shape (with a held object).
        let reach_of = |held: Option<usize>| if held.is_some() { ext } else { rr };
        // Whether a gap alone fails the certificate: `gap - margin` is monotonic in `gap`,
        // and a robot's clearance is the smallest of its gaps less the margin.
        let touches = |gap: f64| gap - margin <= 0.0;
        let c = self;
        c.robot_gap.clear();
        c.robot_gap.resize(robots.len(), f64::INFINITY);
        for (i, r) in robots.iter().enumerate() {
            let reach = reach_of(r.held);
            for (j, other) in robots.iter().enumerate().skip(i + 1) {
                let other_reach = reach_of(other.held);
                let d = (other.x - r.x).hypot(other.y - r.y);
                let (gi, gj) = (d - reach - other_reach, d - other_reach - reach);
                if touches(gi) || touches(gj) {
                    return false;
                }
                c.robot_gap[i] = c.robot_gap[i].min(gi);
                c.robot_gap[j] = c.robot_gap[j].min(gj);
            }
        }
        for (r, gap) in robots.iter().zip(&mut c.robot_gap) {
            // Every free object has the same radius: the nearest centre gives the gap.
            let mut d2 = f64::INFINITY;
            for o in objects.iter().filter(|o| o.held_by.is_none()) {
                let (dx, dy) = (o.x - r.x, o.y - r.y);
                d2 = d2.min(dx * dx + dy * dy);
            }
            let object_gap = d2.sqrt() - reach_of(r.held) - ro;
            if touches(object_gap) {
                return false;
            }
            *gap = gap.min(object_gap);
        }
        // A body at a non-finite position (never produced by the model) never certifies:
        // `min` would drop its NaN distances.
        let robot_at = robots.iter().map(|r| (r.x, r.y));
        let object_at = objects.iter().map(|o| (o.x, o.y));
        if !robot_at
            .clone()
            .chain(object_at.clone())
            .all(|(x, y)| (x + y).is_finite())
        {
            return false;
        }
        // `min` dropped any NaN gap: none is NaN.
        for gap in &mut c.robot_gap {
            *gap -= margin;
        }
        c.robot_at.clear();
        c.robot_at.extend(robot_at);
        c.object_at.clear();
        c.object_at.extend(object_at);
        c.object_moved = 0.0;
        c.valid = true;
        true
    }

    /// Folds the displacement of the dirty (moved) free objects into the objects' maximum,
    /// if objects moved since the last fold; must run before the dirty flags are cleared.
    #[inline(always)]
    pub(crate) fn fold_object_moves(&mut self, objects: &[Object], dirty: &[bool]) {
        let c = self;
        if !c.unfolded {
            return;
        }
        c.unfolded = false;
        if !c.valid {
            return;
        }
        for ((o, &d), &(x0, y0)) in objects.iter().zip(dirty).zip(&c.object_at) {
            if d {
                let moved = (o.x - x0).abs() + (o.y - y0).abs();
                // A NaN displacement counts as infinite (`max` would drop it).
                c.object_moved =
                    c.object_moved
                        .max(if moved >= 0.0 { moved } else { f64::INFINITY });
            }
        }
    }

    /// Whether the certificate proves that no robot overlaps another robot or a free object
    /// now, so the robot–robot and robot–object part of a robots pass would change nothing
    /// and find nothing.
    #[inline(always)]
    pub(crate) fn robots_clear(
        &mut self,
        cfg: &WorldConfig,
        robots: &[Robot],
        objects: &[Object],
        dirty: &[bool],
    ) -> bool {
        if self.valid {
            if self.certified_clear(robots, objects, dirty) {
                #[cfg(test)]
                {
                    self.skipped += 1;
                }
                return true;
            }
        } else if self.wait > 0 {
            self.wait -= 1;
            return false;
        }
        if self.certify(cfg, robots, objects) && self.certified_clear(robots, objects, dirty) {
            self.failures = 0;
            #[cfg(test)]
            {
                self.skipped += 1;
            }
            return true;
        }
        // Not valid; nothing moved since the measurement (as if folded).
        self.valid = false;
        self.unfolded = false;
        self.wait = RETRY_AFTER << self.failures.min(MAX_DOUBLINGS);
        self.failures += 1;
        false
    }

    /// The test of the module docs on the stored certificate.
    #[inline(always)]
    fn certified_clear(&mut self, robots: &[Robot], objects: &[Object], dirty: &[bool]) -> bool {
        self.fold_object_moves(objects, dirty);
        let c = &*self;
        let mut robot_moved = 0.0f64;
        let mut tightest = f64::INFINITY;
        for ((r, &(x0, y0)), &gap) in robots.iter().zip(&c.robot_at).zip(&c.robot_gap) {
            let moved = (r.x - x0).abs() + (r.y - y0).abs();
            let moved = if moved >= 0.0 { moved } else { f64::INFINITY };
            robot_moved = robot_moved.max(moved);
            tightest = tightest.min(gap - moved);
        }
        robot_moved.max(c.object_moved) < tightest
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::{Area, Command, Role, SpeedUps, World, WorldConfig};

    /// A study-sized world: `robots` robots of every role spread over the areas, 7 objects
    /// in the source, the slope and the cache (so they slide, get pushed, picked, dropped).
    pub(crate) fn world(seed: u64, robots: usize) -> World {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut w = World::new(WorldConfig::spec_default(), seed);
        let areas = [Area::Source, Area::Source, Area::Slope, Area::Cache];
        for k in 0..7 {
            w.place_objects(areas[k % 4], 1, &mut rng).unwrap();
        }
        let roles = [Role::Generalist, Role::Dropper, Role::Collector];
        for i in 0..robots {
            w.place_robot(Area::ALL[(i + seed as usize) % 4], roles[i % 3], &mut rng)
                .unwrap();
        }
        w
    }

    pub(crate) fn bits(w: &World) -> Vec<u64> {
        let mut v = Vec::new();
        for r in &w.robots {
            v.extend([r.x, r.y, r.theta, r.v, r.omega, r.heading.0, r.heading.1].map(f64::to_bits));
            v.push(r.held.map_or(u64::MAX, |k| k as u64));
        }
        for o in &w.objects {
            v.extend([o.x, o.y, o.slide_speed].map(f64::to_bits));
            v.push(o.held_by.map_or(u64::MAX, |i| i as u64));
        }
        v
    }

    /// Steps a world with the certificate and a copy without it side by side, driven by
    /// the readings (so any difference shows up in the motion) with random bursts of
    /// turning; every reading and state bit must agree. Returns the passes skipped.
    fn same_bits(seed: u64, robots: usize, steps: usize) -> u64 {
        let mut on = world(seed, robots);
        let mut off = on.clone();
        off.set_speed_ups(SpeedUps {
            clearance: false,
            ..SpeedUps::ALL
        });
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 77);
        let mut cmds = vec![Command::default(); robots];
        for step in 0..steps {
            for (i, c) in cmds.iter_mut().enumerate() {
                let (a, b) = (on.observe(i), off.observe(i));
                assert_eq!(
                    a.map(f64::to_bits),
                    b.map(f64::to_bits),
                    "seed {seed} step {step}"
                );
                if step % 20 == 0 {
                    *c = Command {
                        linear: rng.random_range(-0.3..1.0),
                        angular: rng.random_range(-1.0..1.0),
                    };
                }
                c.angular += 0.5 * (a[3] - a[4]) - 0.2 * (a[8] - a[14]);
                c.angular = c.angular.clamp(-1.0, 1.0);
            }
            on.step(&cmds);
            off.step(&cmds);
            assert!(
                bits(&on) == bits(&off),
                "seed {seed}, {robots} robots, step {step}"
            );
        }
        assert_eq!(off.accel.clearance.skipped, 0);
        on.accel.clearance.skipped
    }

    #[test]
    fn a_moved_free_object_counts_its_l1_displacement() {
        use crate::Pose;
        // One robot, one free object 2 m away: the certificate holds; the object then
        // moves 0.01 m along x and 0.02 m along −y (marked dirty): the fold records 0.03 m
        // (not more, so the certificate still holds), and a NaN position counts as
        // infinitely far.
        let mut w = World::new(WorldConfig::spec_default(), 1);
        let me = Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        };
        w.add_robot(me, Role::Dropper).unwrap();
        w.add_object(5.0, 2.0).unwrap();
        let c = &mut w.accel.clearance;
        assert!(c.certify(&w.cfg, &w.robots, &w.objects));
        assert_eq!(c.object_moved, 0.0);
        w.objects[0].x += 0.01;
        w.objects[0].y -= 0.02;
        c.unfolded = true;
        assert!(c.certified_clear(&w.robots, &w.objects, &[true]));
        assert!(
            (c.object_moved - 0.03).abs() < 1e-12,
            "moved {}",
            c.object_moved
        );
        w.objects[0].x = f64::NAN;
        c.unfolded = true;
        assert!(!c.certified_clear(&w.robots, &w.objects, &[true]));
        assert_eq!(c.object_moved, f64::INFINITY);
    }

    #[test]
    fn skipping_certified_passes_changes_no_bit() {
        let mut skipped = 0;
        for seed in 0..12 {
            for robots in 1..=3 {
                skipped += same_bits(seed, robots, 1500);
            }
        }
        // 36 episodes of 1500 steps, 2 sub-steps each: most passes find nothing.
        assert!(skipped > 36 * 1500, "only {skipped} passes were skipped");
    }
}
