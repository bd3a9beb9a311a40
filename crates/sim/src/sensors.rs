//! The 21 sensor inputs of a robot, in the documented order, with their noise models.
//!
//! | index | inputs | sensor |
//! |---|---|---|
//! | 0–6 | s1–s7 | infrared rays at the configured angles (default −65.5° … +65.3°) |
//! | 7–14 | s8–s15 | LiDAR sectors centred at 0°, 45°, …, 315° (CCW from the heading) |
//! | 15–18 | s16–s19 | ground sensors at the configured robot-frame positions |
//! | 19 | s20 | quantised light direction |
//! | 20 | s21 | grasp flag |
//!
//! Reading the sensors draws noise from the world's RNG, so it takes `&mut World`; it
//! never changes the physical state. The bodies a ray or a sector can see come from the
//! positional index (`accel::near`, reach `Sense`); the all-pairs or the grid copy of a
//! reading is chosen once, in `observe_any`. The inline rule (`cpu`): everything
//! `observe_any` reaches is `#[inline(always)]`.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_8, PI};

use crate::accel::near::Reach;
use crate::accel::{IR_NEAR_MAX, QUERY_MARGIN};
use crate::arena::{ray_to_circle, ray_to_walls_within, wrap_angle};
use crate::noise;
use crate::world::World;

/// Number of network inputs.
pub const N_INPUTS: usize = 21;
/// Index of the first IR input.
pub const IR: usize = 0;
/// Index of the first LiDAR input.
pub const LIDAR: usize = 7;
/// Index of the first ground-sensor input.
pub const GROUND: usize = 15;
/// Index of the light-direction input.
pub const LIGHT: usize = 19;
/// Index of the grasp-flag input.
pub const GRASP: usize = 20;
/// Number of LiDAR sectors (45° each).
pub const LIDAR_SECTORS: usize = 8;

/// Half-width of a LiDAR sector, rad (22.5°).
const SECTOR_HALF: f64 = FRAC_PI_8;

/// (sin, cos) of the LiDAR sector edges relative to the heading: (k − ½) · 45°.
const EDGE_SIN_COS: [(f64, f64); LIDAR_SECTORS + 1] = {
    // sin/cos of 22.5° and 67.5°.
    const S1: f64 = 0.382_683_432_365_089_8;
    const C1: f64 = 0.923_879_532_511_286_7;
    [
        (-S1, C1),
        (S1, C1),
        (C1, S1),
        (C1, -S1),
        (S1, -C1),
        (-S1, -C1),
        (-C1, -S1),
        (-C1, S1),
        (-S1, C1),
    ]
};

/// Minimum range over a sector's directions to a circle at distance `dist`, angular offset
/// `delta` from the sector centre, radius `r`.
#[inline(always)]
fn sector_circle(dist: f64, delta: f64, r: f64) -> f64 {
    if dist <= r {
        return 0.0;
    }
    let off = delta.abs() - SECTOR_HALF;
    if off <= 0.0 {
        return dist - r;
    }
    if off >= FRAC_PI_2 {
        return f64::INFINITY;
    }
    // sin(off) ≥ off − off³/6 for off ≥ 0: when even that bound puts the circle's centre
    // clearly (by 1e-9 of r, far above rounding) beyond r from the sector edge, the exact
    // test below would find `perp >= r` too, so skip the `sin_cos`.
    if dist * off * (1.0 - off * off / 6.0) >= r * (1.0 + 1e-9) {
        return f64::INFINITY;
    }
    let (s, c) = off.sin_cos();
    let perp = dist * s;
    if perp >= r {
        f64::INFINITY
    } else {
        dist * c - (r * r - perp * perp).sqrt()
    }
}

/// Lowers each sector's range `best` to a wall at perpendicular distance `d` (see
/// `read_lidar`): `along[k]` and `across[k]` are sector edge k's components along the
/// wall's outward normal and across it.
#[inline(always)]
fn lidar_wall(
    best: &mut [f64; LIDAR_SECTORS],
    d: f64,
    along: &[f64; LIDAR_SECTORS + 1],
    across: &[f64; LIDAR_SECTORS + 1],
) {
    for (k, b) in best.iter_mut().enumerate() {
        let r = if across[k] <= 0.0 && across[k + 1] >= 0.0 {
            d
        } else {
            let dot = along[k].max(along[k + 1]);
            if dot > 0.0 {
                d / dot
            } else {
                f64::INFINITY
            }
        };
        *b = b.min(r);
    }
}

impl World {
    /// The 21 sensor readings of robot `robot`, in the documented order (see the module docs).
    ///
    /// # Panics
    /// If `robot` is not a robot index of this world.
    #[inline]
    pub fn observe(&mut self, robot: usize) -> [f64; N_INPUTS] {
        let mut out = [0.0; N_INPUTS];
        self.observe_into(robot, &mut out);
        out
    }

    /// As [`World::observe`], writing all 21 readings into `out` (no copy of the array).
    ///
    /// # Panics
    /// If `robot` is not a robot index of this world.
    pub fn observe_into(&mut self, robot: usize, out: &mut [f64; N_INPUTS]) {
        #[cfg(target_arch = "x86_64")]
        if self.accel.v3 {
            // SAFETY: the CPU has the features (`cpu::has_v3`).
            return unsafe { self.observe_v3(robot, out) };
        }
        self.observe_any(robot, out)
    }

    cpu::v3_copy! {
        /// [`World::observe_into`] compiled for x86-64-v3 (same results). Everything
        /// `observe_any` reaches must be `#[inline(always)]` (the inline rule, `cpu`).
        ///
        /// # Safety
        /// The CPU must have the features (`cpu::has_v3`).
        unsafe fn observe_v3(&mut self, robot: usize, out: &mut [f64; N_INPUTS]) {
            self.observe_any(robot, out)
        }
    }

    #[inline(always)]
    fn observe_any(&mut self, robot: usize, out: &mut [f64; N_INPUTS]) {
        // The broad phase is chosen once per reading: the all-pairs copy (small worlds)
        // carries no grid code.
        if self.uses_grid() {
            self.read_ir::<true>(robot, out);
            self.read_lidar::<true>(robot, out);
        } else {
            self.read_ir::<false>(robot, out);
            self.read_lidar::<false>(robot, out);
        }
        self.read_ground(robot, out);
        out[LIGHT] = self.read_light(robot);
        out[GRASP] = if self.robots[robot].held.is_some() {
            1.0
        } else {
            0.0
        };
    }

    /// Noise-free IR hit distances of robot `robot`: per ray, the distance from the body
    /// edge to the first wall, robot or object it hits within `ir_range`, or `None`.
    /// Exactly what the IR readings are computed from before noise (for replays; it does
    /// not touch the noise stream).
    ///
    /// # Panics
    /// If `robot` is not a robot index of this world.
    pub fn ir_hits(&self, robot: usize) -> [Option<f64>; 7] {
        // The index's candidates when it can tell without linking robots, else every body.
        if self.uses_grid()
            && self
                .accel
                .index
                .can_sense_unlinked(self.robots.len(), self.objects.len())
        {
            self.ir_hits_with::<true>(robot)
        } else {
            self.ir_hits_with::<false>(robot)
        }
    }

    fn ir_hits_with<const GRID: bool>(&self, robot: usize) -> [Option<f64>; 7] {
        let cfg = &self.cfg;
        let me = &self.robots[robot];
        let (c, s) = me.heading;
        let rr = cfg.robot.radius;
        let ro = cfg.arena.object_radius;
        let (lx, ly) = (cfg.arena.length, cfg.arena.width);
        let range = cfg.sensors.ir_range;
        // The bodies a ray can hit within range: the index's candidates (a superset of
        // the bodies within reach). A body out of reach can only give a hit beyond the
        // range, which reads as no hit either way, and the minimum does not depend on the
        // order: the same result.
        let mut bodies: Vec<(f64, f64, f64)> = Vec::new();
        let reach = rr + range + QUERY_MARGIN;
        let index = &self.accel.index;
        index.robots_near_robot_linked::<GRID>(
            &self.robots,
            robot,
            reach + rr,
            Reach::Sense,
            |j, other| {
                if j != robot {
                    bodies.push((other.x, other.y, rr));
                }
            },
        );
        index.objects_near_robot::<GRID>(
            &self.robots,
            &self.objects,
            robot,
            reach + ro,
            Reach::Sense,
            |_, o| {
                if o.held_by != Some(robot) {
                    bodies.push((o.x, o.y, ro));
                }
            },
        );
        let mut hits = [None; 7];
        for (k, d) in cfg.ir_dirs.iter().enumerate() {
            let ux = c * d[0] - s * d[1];
            let uy = s * d[0] + c * d[1];
            let ox = me.x + rr * ux;
            let oy = me.y + rr * uy;
            let mut best = ray_to_walls_within(ox, oy, ux, uy, lx, ly, range);
            for &(x, y, r) in &bodies {
                if let Some(t) = ray_to_circle(ox, oy, ux, uy, x, y, r) {
                    best = best.min(t);
                }
            }
            hits[k] = (best <= range).then_some(best);
        }
        hits
    }

    #[inline(always)]
    fn read_ir<const GRID: bool>(&mut self, robot: usize, out: &mut [f64; N_INPUTS]) {
        if GRID {
            self.accel
                .ensure_grids(&self.cfg, &self.robots, &self.objects);
        }
        let World {
            cfg,
            robots,
            objects,
            accel,
            ..
        } = self;
        let me = &robots[robot];
        let (c, s) = me.heading;
        let rr = cfg.robot.radius;
        let ro = cfg.arena.object_radius;
        let range = cfg.sensors.ir_range;
        let (lx, ly) = (cfg.arena.length, cfg.arena.width);
        let index = &mut accel.index;
        let near = &mut accel.ir_near;
        // Only bodies within reach of some ray can be hit: gather them once (up to
        // IR_NEAR_MAX of them; beyond that, or with the prefilter off, every candidate is
        // tested against every ray).
        let reach = rr + range;
        let (robot_half, object_half) = (reach + rr + QUERY_MARGIN, reach + ro + QUERY_MARGIN);
        near.clear();
        let mut n_near = 0;
        let mut consider = |x: f64, y: f64, r: f64| {
            let (dx, dy) = (x - me.x, y - me.y);
            let lim = reach + r;
            if dx * dx + dy * dy < lim * lim {
                if n_near < IR_NEAR_MAX {
                    near.push((x, y, r));
                }
                n_near += 1;
            }
        };
        index.robots_near_robot::<GRID>(
            robots,
            objects,
            robot,
            robot_half,
            Reach::Sense,
            |j, other| {
                if j != robot {
                    consider(other.x, other.y, rr);
                }
            },
        );
        let index = &*index;
        index.objects_near_robot::<GRID>(
            robots,
            objects,
            robot,
            object_half,
            Reach::Sense,
            |_, o| {
                if o.held_by != Some(robot) {
                    consider(o.x, o.y, ro);
                }
            },
        );
        let overflow = n_near > IR_NEAR_MAX || !accel.speed_ups.ir_prefilter;
        let near_walls = me.x < reach || me.y < reach || lx - me.x < reach || ly - me.y < reach;
        // Nothing within reach of any ray: every ray's distance is infinite, so every
        // noise-free reading is 0 (what the loop below would compute).
        let rays = if near_walls || n_near > 0 {
            cfg.ir_dirs.len()
        } else {
            out[IR..IR + 7].fill(0.0);
            0
        };
        for (k, d) in cfg.ir_dirs.iter().enumerate().take(rays) {
            let ux = c * d[0] - s * d[1];
            let uy = s * d[0] + c * d[1];
            let ox = me.x + rr * ux;
            let oy = me.y + rr * uy;
            let mut best = if near_walls {
                ray_to_walls_within(ox, oy, ux, uy, lx, ly, range)
            } else {
                f64::INFINITY
            };
            let mut ray = |x: f64, y: f64, r: f64| {
                if let Some(t) = ray_to_circle(ox, oy, ux, uy, x, y, r) {
                    best = best.min(t);
                }
            };
            if overflow {
                // Crowded scene: test every candidate (one out of reach can only be hit
                // beyond the range, which reads as no hit either way).
                index.robots_near_robot_linked::<GRID>(
                    robots,
                    robot,
                    robot_half,
                    Reach::Sense,
                    |j, other| {
                        if j != robot {
                            ray(other.x, other.y, rr);
                        }
                    },
                );
                index.objects_near_robot::<GRID>(
                    robots,
                    objects,
                    robot,
                    object_half,
                    Reach::Sense,
                    |_, o| {
                        if o.held_by != Some(robot) {
                            ray(o.x, o.y, ro);
                        }
                    },
                );
            } else {
                for &(x, y, r) in near.iter() {
                    ray(x, y, r);
                }
            }
            out[IR + k] = if best <= range {
                (-cfg.sensors.ir_decay * best).exp()
            } else {
                0.0
            };
        }
        let sd = self.cfg.sensors.ir_noise_sd;
        if sd > 0.0 {
            // A local copy of the generator, so its state stays in registers.
            let mut rng = self.rng.clone();
            for v in &mut out[IR..IR + 7] {
                *v = (*v + sd * noise::standard_normal(&mut rng)).clamp(0.0, 1.0);
            }
            self.rng = rng;
        }
    }

    #[inline(always)]
    fn read_lidar<const GRID: bool>(&mut self, robot: usize, out: &mut [f64; N_INPUTS]) {
        if GRID {
            self.accel
                .ensure_grids(&self.cfg, &self.robots, &self.objects);
        }
        let cfg = &self.cfg;
        let me = &self.robots[robot];
        let near_bearing = self.accel.speed_ups.lidar_near_bearing;
        let cap = cfg.sensors.lidar_range;
        let (lx, ly) = (cfg.arena.length, cfg.arena.width);
        let (c, s) = me.heading;
        // World-frame unit vectors of the sector edges: edge k is at (k − ½)·45° from the
        // heading, so sector k spans edges k and k + 1.
        let mut ex = [0.0; LIDAR_SECTORS + 1];
        let mut ey = [0.0; LIDAR_SECTORS + 1];
        for (k, &(es, ec)) in EDGE_SIN_COS.iter().enumerate() {
            ex[k] = c * ec - s * es;
            ey[k] = s * ec + c * es;
        }
        let mut best = [cap; LIDAR_SECTORS];
        // A wall at perpendicular distance d with outward normal n: along a direction u the
        // wall line is at d / (u·n); the minimum over a sector is d if n lies inside it,
        // else at the edge with the larger u·n. `along[k]` = edge k · n and `across[k]` =
        // edge k · (n turned +90°); the walls are axis-aligned, so these are edge components
        // (exactly the dot products with a unit axis).
        let mut wall =
            |d: f64, along: [f64; LIDAR_SECTORS + 1], across: [f64; LIDAR_SECTORS + 1]| {
                lidar_wall(&mut best, d, &along, &across)
            };
        let neg = |v: [f64; LIDAR_SECTORS + 1]| v.map(|x| -x);
        if lx - me.x < cap {
            wall(lx - me.x, ex, ey); // n = +x
        }
        if me.x < cap {
            wall(me.x, neg(ex), neg(ey)); // n = −x
        }
        if ly - me.y < cap {
            wall(ly - me.y, ey, neg(ex)); // n = +y
        }
        if me.y < cap {
            wall(me.y, neg(ey), ex); // n = −y
        }
        // Other robots within range: per sector the minimum, so their order does not
        // matter (all robots, or the grid's candidates).
        let rr = cfg.robot.radius;
        let far2 = ((cap + rr) * (1.0 + 1e-6)).powi(2);
        let robot_in_sectors = |j: usize, other: &crate::bodies::Robot| {
            if j == robot {
                return;
            }
            let dx = other.x - me.x;
            let dy = other.y - me.y;
            // Clearly out of range (a margin far above rounding): skip the square root.
            if dx * dx + dy * dy > far2 {
                return;
            }
            let dist = dx.hypot(dy);
            if dist - rr >= cap {
                return;
            }
            let bearing = dy.atan2(dx) - me.theta;
            // A robot 1.5 radii away or more can only be seen by the sector nearest its
            // bearing and that one's two neighbours: in any other the bearing is at least
            // 3π/8 off the centre, so `off` ≥ π/4, where the sine bound of
            // `sector_circle` already gives infinity (dist · off · (1 − off²/6) ≥
            // 1.5 r · 0.704 > r), the value that leaves the minimum as it is.
            let (first, count) = if dist >= 1.5 * rr && near_bearing {
                ((wrap_angle(bearing) / (PI / 4.0)).round() as i64 - 1, 3)
            } else {
                (0, LIDAR_SECTORS as i64)
            };
            for sector in (first..first + count).map(|k| k.rem_euclid(LIDAR_SECTORS as i64)) {
                let centre = sector as f64 * (PI / 4.0);
                let b = &mut best[sector as usize];
                *b = b.min(sector_circle(dist, wrap_angle(bearing - centre), rr));
            }
        };
        let half = cap + rr + QUERY_MARGIN;
        self.accel.index.robots_near_robot::<GRID>(
            &self.robots,
            &self.objects,
            robot,
            half,
            Reach::Sense,
            robot_in_sectors,
        );
        // b / cap; for a power-of-two range (the default 1 m) the product with its exact
        // reciprocal is the same number, without the division.
        let pow2 = cap.to_bits() & ((1 << 52) - 1) == 0 && cap.is_normal();
        let inv = 1.0 / cap;
        for (k, b) in best.iter().enumerate() {
            out[LIDAR + k] = if pow2 {
                b.min(cap) * inv
            } else {
                b.min(cap) / cap
            };
        }
        let sd = self.cfg.sensors.lidar_noise_sd;
        if sd > 0.0 {
            let mut rng = self.rng.clone();
            for v in &mut out[LIDAR..LIDAR + LIDAR_SECTORS] {
                *v = (*v + sd * noise::standard_normal(&mut rng)).clamp(0.0, 1.0);
            }
            self.rng = rng;
        }
    }

    #[inline(always)]
    fn read_ground(&mut self, robot: usize, out: &mut [f64; N_INPUTS]) {
        let me = &self.robots[robot];
        let (c, s) = me.heading;
        let x = me.x;
        let p = self.cfg.sensors.ground_correct_prob;
        for k in 0..4 {
            // The areas are bands along x: a sensor's area needs only its x.
            let [f, l] = self.cfg.sensors.ground_positions[k];
            let gx = x + c * f - s * l;
            let truth = self.cfg.arena.area_of(gx).index();
            let area = if p >= 1.0 || noise::uniform(&mut self.rng) < p {
                truth
            } else {
                let u = noise::uniform(&mut self.rng);
                let cdf = &self.cfg.ground_misread_cdf[truth];
                cdf.iter().position(|&c| u < c).unwrap_or(3)
            };
            out[GROUND + k] = self.cfg.arena.area_codes[area];
        }
    }

    /// The light direction (s20): the intensity-weighted direction to the lights
    /// (intensity ∝ 1/distance²), with `light_occlusion` only through lights whose line
    /// of sight no other robot's body crosses (0 when every light is blocked), quantised
    /// into front, right, left, back; with `light_noise_deg` > 0 the bearing gets
    /// Gaussian noise before quantisation (one draw per reading).
    #[inline(always)]
    fn read_light(&mut self, robot: usize) -> f64 {
        let me = &self.robots[robot];
        let occlusion = self.cfg.sensors.light_occlusion;
        let (mut fx, mut fy) = (0.0, 0.0);
        let mut seen = false;
        for l in &self.cfg.arena.lights {
            if occlusion && self.light_blocked(robot, l) {
                continue;
            }
            seen = true;
            let dx = l[0] - me.x;
            let dy = l[1] - me.y;
            let d2 = dx * dx + dy * dy;
            let w = 1.0 / (d2 * d2.sqrt());
            fx += dx * w;
            fy += dy * w;
        }
        let (c, s) = me.heading;
        // Into the robot frame: forward, left.
        let (mut f, mut l) = (c * fx + s * fy, -s * fx + c * fy);
        let sd = self.cfg.sensors.light_noise_deg;
        if sd > 0.0 {
            (f, l) = noisy_bearing(f, l, sd, noise::standard_normal(&mut self.rng));
        }
        if !seen {
            return 0.0;
        }
        light_code(f, l, &self.cfg.sensors.light_codes)
    }

    /// Whether another robot's body crosses the segment from robot `robot`'s centre to
    /// light `l` (the light sensors sit on top of the robot, above objects). Every robot
    /// is tested: occlusion is off by default and costs O(robots) per light.
    #[inline(always)]
    fn light_blocked(&self, robot: usize, l: &[f64; 2]) -> bool {
        let me = &self.robots[robot];
        let r2 = self.cfg.robot.radius * self.cfg.robot.radius;
        self.robots
            .iter()
            .enumerate()
            .any(|(j, o)| j != robot && disc_crosses_segment([me.x, me.y], *l, [o.x, o.y], r2))
    }
}

/// The light direction (forward `f`, left `l`, robot frame) after Gaussian bearing noise:
/// the bearing moved by `sd_deg` degrees × `standard_normal`, as a unit vector. Both
/// fidelity levels read the light through this and [`light_code`].
#[inline(always)]
pub fn noisy_bearing(f: f64, l: f64, sd_deg: f64, standard_normal: f64) -> (f64, f64) {
    let (sin, cos) = (l.atan2(f) + sd_deg.to_radians() * standard_normal).sin_cos();
    (cos, sin)
}

/// The light reading of a direction (forward `f`, left `l`, robot frame) quantised into
/// front, right, left, back: `codes` in that order of quadrants (front and back take the
/// diagonals).
#[inline(always)]
pub fn light_code(f: f64, l: f64, codes: &[f64; 4]) -> f64 {
    if f >= l.abs() {
        codes[0]
    } else if -f >= l.abs() {
        codes[3]
    } else if l > 0.0 {
        codes[2]
    } else {
        codes[1]
    }
}

/// Whether a disc of squared radius `r2` around `centre` comes closer than its radius to
/// the segment `from`–`to` (the floor-plan line of sight of a light sensor): the light
/// occlusion rule of both fidelity levels.
#[inline(always)]
pub fn disc_crosses_segment(from: [f64; 2], to: [f64; 2], centre: [f64; 2], r2: f64) -> bool {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let len2 = dx * dx + dy * dy;
    let (px, py) = (centre[0] - from[0], centre[1] - from[1]);
    let t = ((px * dx + py * dy) / len2).clamp(0.0, 1.0);
    let (qx, qy) = (px - t * dx, py - t * dy);
    qx * qx + qy * qy < r2
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    /// `sector_circle` without the shortcut before `sin_cos`.
    fn sector_circle_full(dist: f64, delta: f64, r: f64) -> f64 {
        if dist <= r {
            return 0.0;
        }
        let off = delta.abs() - super::SECTOR_HALF;
        if off <= 0.0 {
            return dist - r;
        }
        if off >= std::f64::consts::FRAC_PI_2 {
            return f64::INFINITY;
        }
        let (s, c) = off.sin_cos();
        let perp = dist * s;
        if perp >= r {
            f64::INFINITY
        } else {
            dist * c - (r * r - perp * perp).sqrt()
        }
    }

    #[test]
    fn sector_shortcut_changes_no_range() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let (mut near, mut far) = (0, 0);
        for _ in 0..1_000_000 {
            let r = 0.171;
            let dist = rng.random_range(0.0..1.5);
            let delta = rng.random_range(-3.2..3.2);
            let full = sector_circle_full(dist, delta, r);
            assert_eq!(
                super::sector_circle(dist, delta, r).to_bits(),
                full.to_bits()
            );
            let off = f64::abs(delta) - super::SECTOR_HALF;
            if off > 0.0 && off < 1.5 {
                if full.is_finite() {
                    near += 1;
                } else {
                    far += 1;
                }
            }
        }
        // Both sides of the edge were exercised, the grazing ones included.
        assert!(near > 10_000 && far > 10_000, "{near} {far}");
        for (dist, off) in [(0.5, 0.171f64 / 0.5), (1.0, 0.171), (0.2, 1.0)] {
            let delta = off.asin() + super::SECTOR_HALF;
            for d in [delta, delta.next_up(), delta.next_down()] {
                assert_eq!(
                    super::sector_circle(dist, d, 0.171).to_bits(),
                    sector_circle_full(dist, d, 0.171).to_bits()
                );
            }
        }
    }

    #[test]
    fn lidar_sectors_far_from_a_robots_bearing_cannot_see_it() {
        use super::{sector_circle, LIDAR_SECTORS};
        use crate::arena::wrap_angle;
        use std::f64::consts::PI;
        // What `read_lidar` skips: for a robot at least 1.5 radii away, every sector but
        // the nearest to its bearing and that one's two neighbours gives infinity.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let r = 0.171;
        let mut bearings: Vec<f64> = (0..400_000).map(|_| rng.random_range(-7.0..7.0)).collect();
        // Bearings on and around the half-way lines between sector centres, in both
        // directions of the wrap.
        for k in -16..=16 {
            let b = (k as f64 + 0.5) * (PI / 4.0);
            bearings.extend([b, b.next_up(), b.next_down(), b + 1e-12, b - 1e-12]);
        }
        let mut finite_neighbours = 0;
        for (n, &bearing) in bearings.iter().enumerate() {
            let dist = if n % 4 == 0 {
                1.5 * r
            } else {
                rng.random_range(1.5 * r..1.3)
            };
            let k0 = (wrap_angle(bearing) / (PI / 4.0)).round() as i64;
            let kept: Vec<usize> = [-1, 0, 1]
                .iter()
                .map(|d| (k0 + d).rem_euclid(LIDAR_SECTORS as i64) as usize)
                .collect();
            for sector in 0..LIDAR_SECTORS {
                let centre = sector as f64 * (PI / 4.0);
                let v = sector_circle(dist, wrap_angle(bearing - centre), r);
                if !kept.contains(&sector) {
                    assert_eq!(
                        v,
                        f64::INFINITY,
                        "bearing {bearing}, dist {dist}, sector {sector}"
                    );
                } else if sector != k0.rem_euclid(8) as usize && v.is_finite() {
                    finite_neighbours += 1;
                }
            }
        }
        // The neighbours kept do see robots (the shortcut keeps what matters).
        assert!(finite_neighbours > 10_000, "{finite_neighbours}");
    }

    #[test]
    fn ir_queries_reach_a_body_at_the_range_edge_just_past_a_grid_cell_boundary() {
        use crate::{BroadPhase, Pose, Role, SensorParams, World, WorldConfig};
        // A body whose centre is range + both radii − 0.5 µm ahead along a 0° ray is hit
        // 0.5 µm inside the range. Put that centre just past a cell boundary of its grid
        // (`Index::rebuild`: object cells 2 × (extent + object radius), robot cells
        // max(2 × extent, LiDAR range + radius)): the grid's square must reach over the
        // boundary, which only the query margin does, and read what all pairs read.
        let mut sensors = SensorParams::default().noiseless();
        sensors.ir_angles_deg[3] = 0.0;
        let cfg = WorldConfig::new(Default::default(), Default::default(), sensors).unwrap();
        let (rr, ro, range) = (
            cfg.robot.radius,
            cfg.arena.object_radius,
            cfg.sensors.ir_range,
        );
        let ext = cfg.robot_extent();
        let object_cell = 2.0 * (ext + ro);
        let robot_cell = (2.0 * ext).max(cfg.sensors.lidar_range + rr);
        for (is_robot, cell, r) in [(false, object_cell, ro), (true, robot_cell, rr)] {
            let far = 4.0 * cell + 1e-9;
            let me = Pose {
                x: far - (rr + range + r - 5e-7),
                y: 2.0,
                theta: 0.0,
            };
            let mut seen = Vec::new();
            for bp in [BroadPhase::AllPairs, BroadPhase::Grid] {
                let mut w = World::new(cfg.clone(), 1);
                w.set_broad_phase(bp);
                w.add_robot(me, Role::Dropper).unwrap();
                if is_robot {
                    let at = Pose {
                        x: far,
                        y: 2.0,
                        theta: 0.0,
                    };
                    w.add_robot(at, Role::Collector).unwrap();
                } else {
                    w.add_object(far, 2.0).unwrap();
                }
                let s = w.observe(0);
                let hit = w.ir_hits(0)[3];
                seen.push((s[super::IR + 3], hit));
            }
            let (all_pairs, grid) = (seen[0], seen[1]);
            assert!(
                all_pairs.0 > 0.0 && all_pairs.1.is_some_and(|t| t < range),
                "robot {is_robot}: {all_pairs:?}"
            );
            assert_eq!(
                grid.0.to_bits(),
                all_pairs.0.to_bits(),
                "robot {is_robot}: grid {grid:?}, all pairs {all_pairs:?}"
            );
            assert_eq!(grid.1, all_pairs.1, "robot {is_robot}");
        }
    }

    #[test]
    fn the_shared_light_rules_by_hand() {
        use super::{disc_crosses_segment, light_code, noisy_bearing};
        let codes = [0.2, 0.4, 0.6, 0.8];
        // Front and back take the diagonals; left is positive l.
        assert_eq!(light_code(1.0, 0.0, &codes), 0.2);
        assert_eq!(light_code(1.0, 1.0, &codes), 0.2);
        assert_eq!(light_code(0.0, -1.0, &codes), 0.4);
        assert_eq!(light_code(0.0, 1.0, &codes), 0.6);
        assert_eq!(light_code(-1.0, -1.0, &codes), 0.8);
        assert_eq!(light_code(-1.0, 0.5, &codes), 0.8);
        // Noise turns the bearing: straight ahead moved by 90° is straight left.
        let (f, l) = noisy_bearing(2.0, 0.0, 45.0, 2.0);
        assert!(f.abs() < 1e-15 && (l - 1.0).abs() < 1e-15, "{f} {l}");
        let (f, l) = noisy_bearing(0.0, -3.0, 30.0, 0.0);
        assert!(f.abs() < 1e-15 && (l + 1.0).abs() < 1e-15, "{f} {l}");
        // A disc of radius 0.2 on the segment, 0.19 and 0.21 off it, and beyond its end.
        let (a, b) = ([0.0, 0.0], [4.0, 0.0]);
        assert!(disc_crosses_segment(a, b, [2.0, 0.0], 0.04));
        assert!(disc_crosses_segment(a, b, [2.0, 0.19], 0.04));
        assert!(!disc_crosses_segment(a, b, [2.0, -0.21], 0.04));
        assert!(!disc_crosses_segment(a, b, [4.3, 0.0], 0.04));
        assert!(disc_crosses_segment(a, b, [4.1, 0.1], 0.04));
        assert!(!disc_crosses_segment(a, b, [-0.15, 0.15], 0.04));
    }

    #[test]
    fn the_pick_rule_by_hand() {
        use crate::pick_d2;
        // Heading +x; pick distance 0.5 (squared 0.25).
        assert_eq!(pick_d2(0.3, 0.4, 1.0, 0.0, 0.0, 0.25), Some(0.25));
        assert_eq!(pick_d2(0.3, 0.41, 1.0, 0.0, 0.0, 0.25), None);
        // The front half-plane at 90° (cone 0): beside is in, just behind is out.
        assert_eq!(pick_d2(0.0, 0.3, 1.0, 0.0, 0.0, 0.25), Some(0.09));
        assert_eq!(pick_d2(-0.01, 0.3, 1.0, 0.0, 0.0, 0.25), None);
        // A 60° cone (cos 0.5): 59° off the heading is in, 61° out.
        let at = |deg: f64| {
            let t = deg.to_radians();
            pick_d2(0.4 * t.cos(), 0.4 * t.sin(), 1.0, 0.0, 0.5, 0.25)
        };
        assert!(at(59.0).is_some() && at(-59.0).is_some());
        assert!(at(61.0).is_none() && at(-61.0).is_none());
        // Heading +y: the same object straight ahead.
        assert_eq!(
            pick_d2(0.0, 0.4, 0.0, 1.0, 0.9, 0.25).map(|d| (d * 1e6).round()),
            Some(160000.0)
        );
    }
}
