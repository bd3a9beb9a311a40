//! The 21 sensor inputs at the dynamic level, in the kinematic level's order and with its
//! angles, reaches and noise: IR rays and the LiDAR's sectors as ray casts and point
//! projections through rapier's query pipeline (horizontal, at their heights above the
//! robot's base; objects are below the LiDAR plane and invisible to it), ground and light
//! sensors on the floor plan as at the kinematic level.
//!
//! Reading the sensors draws noise from the world's generator (the same generator and draw
//! order as the kinematic level); it never changes the physical state.

use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::parry::bounding_volume::Aabb;
use rapier3d_f64::prelude::*;
use sim::sensors::{
    disc_crosses_segment, light_code, noisy_bearing, GRASP, GROUND, IR, LIDAR, LIDAR_SECTORS,
    LIGHT, N_INPUTS,
};

use crate::world::{World, OBJECT, ROBOT, WALL};

/// Angle between two LiDAR sector centres, rad.
const SECTOR: f64 = std::f64::consts::FRAC_PI_4;

impl World {
    /// The horizontal heading (cos θ, sin θ) of robot `i`.
    fn heading(&self, i: usize) -> (f64, f64) {
        let b = &self.physics.bodies[self.robots[i].body];
        let f = b.rotation() * Vector::X;
        let n = f.x.hypot(f.y);
        (f.x / n, f.y / n)
    }

    /// A query filter for robot `i`'s sensors: colliders in `groups`, never its own body
    /// or the object it holds.
    fn sensor_filter(&self, i: usize, groups: Group) -> QueryFilter<'static> {
        let mut f = QueryFilter::new()
            .groups(InteractionGroups::new(
                Group::ALL,
                groups,
                InteractionTestMode::And,
            ))
            .exclude_rigid_body(self.robots[i].body);
        if let Some(k) = self.robots[i].held {
            f = f.exclude_collider(self.objects[k].collider);
        }
        f
    }

    /// The colliders in `groups` whose boxes in rapier's broad phase meet `aabb` (one query
    /// of the query pipeline per sensor; a superset of what the sensor can see), never robot
    /// `i`'s own body or the object it holds, in the broad phase's order.
    fn near(&self, i: usize, groups: Group, aabb: Aabb) -> Vec<&Collider> {
        let query = self
            .physics
            .query_pipeline_with_filter(self.sensor_filter(i, groups));
        query
            .intersect_aabb_conservative(aabb)
            .map(|(h, _)| &self.physics.colliders[h])
            .collect()
    }

    /// Noise-free IR hit distances of robot `i`: per ray, the distance from the body edge
    /// to the first wall, robot or object it hits within `ir_range`, or `None`.
    pub fn ir_hits(&self, i: usize) -> [Option<f64>; 7] {
        let pose = self.robot_pose(i);
        let (c, s) = self.heading(i);
        let rr = self.cfg.robot().radius;
        let range = self.cfg.sensors().ir_range;
        let z = self.robot_base_z(i) + self.params.ir_height;
        let reach = Vector::splat(rr + range);
        let centre = Vector::new(pose.x, pose.y, z);
        let near = self.near(
            i,
            WALL | ROBOT | OBJECT,
            Aabb::new(centre - reach, centre + reach),
        );
        let mut hits = [None; 7];
        for (k, &[dc, ds]) in self.cfg.ir_dirs().iter().enumerate() {
            let ux = c * dc - s * ds;
            let uy = s * dc + c * ds;
            let ray = Ray::new(
                Vector::new(pose.x + rr * ux, pose.y + rr * uy, z),
                Vector::new(ux, uy, 0.0),
            );
            hits[k] = first_hit(&near, &ray, range);
        }
        hits
    }

    /// Noise-free LiDAR ranges of robot `i`, m: per sector (0 = front, counter-clockwise),
    /// the minimum range from the robot's centre over the sector's directions to walls and
    /// other robots, capped at `lidar_range`. Exact: the minimum over a sector of the range
    /// to a convex body is either its nearest point (when that lies in the sector) or
    /// where a sector edge ray meets it.
    pub fn lidar_ranges(&self, i: usize) -> [f64; LIDAR_SECTORS] {
        let pose = self.robot_pose(i);
        let (c, s) = self.heading(i);
        let cap = self.cfg.sensors().lidar_range;
        let o = Vector::new(
            pose.x,
            pose.y,
            self.robot_base_z(i) + self.params.lidar_height,
        );
        let reach = Vector::splat(cap + self.cfg.robot().radius);
        let near = self.near(i, WALL | ROBOT, Aabb::new(o - reach, o + reach));
        let mut best = [cap; LIDAR_SECTORS];
        // Sector edge rays: edge e lies at (e − ½) · 45° and bounds sectors e − 1 and e.
        for e in 0..LIDAR_SECTORS {
            let (es, ec) = ((e as f64 - 0.5) * SECTOR).sin_cos();
            let dir = Vector::new(c * ec - s * es, s * ec + c * es, 0.0);
            if let Some(toi) = first_hit(&near, &Ray::new(o, dir), cap) {
                let before = (e + LIDAR_SECTORS - 1) % LIDAR_SECTORS;
                best[e] = best[e].min(toi);
                best[before] = best[before].min(toi);
            }
        }
        // Nearest points of the walls and robots within reach.
        for co in &near {
            let p = co.shape().project_point(co.position(), o, true);
            if p.is_inside {
                best = [0.0; LIDAR_SECTORS];
                continue;
            }
            let d = p.point - o;
            let dist = d.length();
            if dist >= cap {
                continue;
            }
            // Bearing of the nearest point relative to the heading, in [0, 2π).
            let (fx, fy) = (c * d.x + s * d.y, -s * d.x + c * d.y);
            let bearing = fy.atan2(fx).rem_euclid(std::f64::consts::TAU);
            let k = ((bearing / SECTOR).round() as usize) % LIDAR_SECTORS;
            best[k] = best[k].min(dist);
        }
        best
    }

    /// The 21 sensor readings of robot `i`, in the documented order (docs/model.md).
    ///
    /// # Panics
    /// If `i` is not a robot index of this world.
    pub fn observe_into(&mut self, i: usize, out: &mut [f64; N_INPUTS]) {
        let sp = self.cfg.sensors();
        for (k, hit) in self.ir_hits(i).into_iter().enumerate() {
            out[IR + k] = match hit {
                Some(d) => (-sp.ir_decay * d).exp(),
                None => 0.0,
            };
        }
        if sp.ir_noise_sd > 0.0 {
            for v in &mut out[IR..IR + 7] {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                *v = (*v + sp.ir_noise_sd * n).clamp(0.0, 1.0);
            }
        }
        let cap = sp.lidar_range;
        for (k, r) in self.lidar_ranges(i).into_iter().enumerate() {
            out[LIDAR + k] = r.min(cap) / cap;
        }
        if sp.lidar_noise_sd > 0.0 {
            for v in &mut out[LIDAR..LIDAR + LIDAR_SECTORS] {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                *v = (*v + sp.lidar_noise_sd * n).clamp(0.0, 1.0);
            }
        }
        let pose = self.robot_pose(i);
        let (c, s) = self.heading(i);
        let p = sp.ground_correct_prob;
        let arena = self.cfg.arena();
        for k in 0..4 {
            let [f, l] = sp.ground_positions[k];
            let gx = pose.x + c * f - s * l;
            let truth = arena.area_of(gx).index();
            let area = if p >= 1.0 || self.rng.random::<f64>() < p {
                truth
            } else {
                let u: f64 = self.rng.random();
                let cdf = &self.cfg.ground_misread_cdf()[truth];
                cdf.iter().position(|&c| u < c).unwrap_or(3)
            };
            out[GROUND + k] = arena.area_codes[area];
        }
        out[LIGHT] = self.light(i, pose.x, pose.y, c, s);
        out[GRASP] = if self.robots[i].held.is_some() {
            1.0
        } else {
            0.0
        };
    }

    /// The 21 readings of robot `i` (see [`World::observe_into`]).
    pub fn observe(&mut self, i: usize) -> [f64; N_INPUTS] {
        let mut out = [0.0; N_INPUTS];
        self.observe_into(i, &mut out);
        out
    }

    /// Quantised direction of the intensity-weighted light vector of robot `i` at
    /// (`x`, `y`) heading (`c`, `s`), by the kinematic level's rules: with
    /// `sensors.light_occlusion` only through lights whose line of sight (in the floor
    /// plan, from the robot's centre) no other robot's body crosses (0 when every light is
    /// blocked); with `sensors.light_noise_deg` > 0 one Gaussian draw on the bearing before
    /// quantisation, drawn even when every light is blocked, as at the kinematic level.
    fn light(&mut self, i: usize, x: f64, y: f64, c: f64, s: f64) -> f64 {
        let sp = self.cfg.sensors();
        let occlusion = sp.light_occlusion;
        let sd = sp.light_noise_deg;
        let (mut fx, mut fy) = (0.0, 0.0);
        let mut seen = false;
        for l in &self.cfg.arena().lights {
            if occlusion && self.light_blocked(i, x, y, l) {
                continue;
            }
            seen = true;
            let dx = l[0] - x;
            let dy = l[1] - y;
            let d2 = dx * dx + dy * dy;
            let w = 1.0 / (d2 * d2.sqrt());
            fx += dx * w;
            fy += dy * w;
        }
        let (mut f, mut l) = (c * fx + s * fy, -s * fx + c * fy);
        if sd > 0.0 {
            (f, l) = noisy_bearing(f, l, sd, StandardNormal.sample(&mut self.rng));
        }
        if !seen {
            return 0.0;
        }
        light_code(f, l, &self.cfg.sensors().light_codes)
    }

    /// Whether another robot's body (its footprint, a disc of the robot radius around its
    /// centre) crosses the floor-plan segment from robot `i`'s centre (`x`, `y`) to light
    /// `l`: the kinematic level's occlusion rule.
    fn light_blocked(&self, i: usize, x: f64, y: f64, l: &[f64; 2]) -> bool {
        let r = self.cfg.robot().radius;
        (0..self.robots.len()).any(|j| {
            let t = self.physics.bodies[self.robots[j].body].translation();
            j != i && disc_crosses_segment([x, y], *l, [t.x, t.y], r * r)
        })
    }
}

/// The nearest hit of `ray` within `max` among `near`, if any.
fn first_hit(near: &[&Collider], ray: &Ray, max: f64) -> Option<f64> {
    near.iter()
        .filter_map(|co| ray_toi(co, ray, max))
        .min_by(f64::total_cmp)
}

/// Where `ray` (horizontal, unit direction) meets collider `co` within `max`. Boxes (walls)
/// by parry's exact ray cast; cylinders (robots, objects) standing upright, met on their
/// side, as the ray–circle intersection they are (the kinematic level's formula: parry
/// casts rays on cylinders by an iterative support-map method good to about 1e-9 m).
fn ray_toi(co: &Collider, ray: &Ray, max: f64) -> Option<f64> {
    let exact = |toi: Option<f64>| toi.filter(|&t| t <= max);
    let Some(cyl) = co.shape().as_cylinder() else {
        return exact(co.shape().cast_ray(co.position(), ray, max, true));
    };
    let toi = || co.shape().cast_ray(co.position(), ray, max, true);
    // In the collider's frame the cylinder's axis is y; the ray stays (nearly) horizontal.
    let pos = co.position();
    let o = pos.inverse_transform_point(ray.origin);
    let d = pos.inverse_transform_vector(ray.dir);
    if o.y.abs() > cyl.half_height || d.y.abs() > 1e-9 {
        return exact(toi());
    }
    // The kinematic level's ray-to-circle rule, in the floor plane of the collider.
    exact(sim::arena::ray_to_circle(
        o.x, o.z, d.x, d.z, 0.0, 0.0, cyl.radius,
    ))
}

/// Objects are not in the LiDAR's groups (they are lower than its plane).
const _: () = assert!(OBJECT.bits() & (WALL.bits() | ROBOT.bits()) == 0);
