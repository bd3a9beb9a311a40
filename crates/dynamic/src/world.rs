//! The rigid-body world: the arena as static colliders (floor, a real inclined slope, the
//! raised source, walls), robots as single rigid bodies driven by two velocity-controlled
//! wheels with torque and friction limits, objects as 1 kg cylinders, the emulated grasp as
//! a fixed joint. One [`World::step`] is one control step of the kinematic level.
//!
//! Never does IO, never reads a clock; the only randomness is the sensor noise, drawn from
//! the world's own generator seeded by the caller.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rapier3d_f64::prelude::*;
use sim::{Area, Command, Role, WorldConfig};

use crate::params::DynamicParams;

/// Collision group of the floor, slope and source floor.
pub(crate) const GROUND: Group = Group::GROUP_1;
/// Collision group of the walls.
pub(crate) const WALL: Group = Group::GROUP_2;
/// Collision group of the robots' shells.
pub(crate) const ROBOT: Group = Group::GROUP_3;
/// Collision group of the objects.
pub(crate) const OBJECT: Group = Group::GROUP_4;
/// Collision group of the robots' frictionless supports (wheels and casters touch the floor
/// through them; traction is the wheel model's).
pub(crate) const SUPPORT: Group = Group::GROUP_5;

/// Radius of a support sphere under the robot, m.
const SUPPORT_RADIUS: f64 = 0.01;
/// Thickness of the floor and wall slabs, m.
const SLAB: f64 = 0.2;
/// How far a freshly placed body starts above the floor under it, m.
const DROP: f64 = 1e-3;

/// A robot of the dynamic world.
#[derive(Clone, Debug)]
pub(crate) struct Robot {
    pub(crate) body: RigidBodyHandle,
    pub(crate) role: Role,
    pub(crate) held: Option<usize>,
    pub(crate) joint: Option<ImpulseJointHandle>,
    /// Wheel speed set-points (left, right), m/s.
    pub(crate) wheel_targets: [f64; 2],
}

/// An object of the dynamic world.
#[derive(Clone, Debug)]
pub(crate) struct Object {
    pub(crate) body: RigidBodyHandle,
    pub(crate) collider: ColliderHandle,
    pub(crate) held_by: Option<usize>,
}

/// The foraging world as a 3D rigid-body simulation (x along the arena, y across, z up).
pub struct World {
    pub(crate) cfg: WorldConfig,
    pub(crate) params: DynamicParams,
    pub(crate) physics: PhysicsWorld,
    pub(crate) robots: Vec<Robot>,
    pub(crate) objects: Vec<Object>,
    pub(crate) rng: Xoshiro256PlusPlus,
    steps: u64,
}

/// A body rotation of `theta` about the vertical.
fn yaw(theta: f64) -> Rotation {
    Rotation::from_rotation_z(theta)
}

impl World {
    /// The dynamic world with the same bodies, poses and roles as the kinematic `start`
    /// (built by the kinematic level's placement, so both levels face the same start
    /// conditions), at rest, sensor noise seeded with `noise_seed`. Held objects of `start`
    /// are held here too.
    pub fn from_kinematic(start: &sim::World, params: &DynamicParams, noise_seed: u64) -> World {
        let cfg = start.config().clone();
        let mut w = World::empty(cfg, params.clone(), noise_seed);
        for o in start.objects() {
            w.add_object(o.x, o.y);
        }
        for r in start.robots() {
            w.add_robot(r.pose(), r.role);
        }
        for (i, r) in start.robots().iter().enumerate() {
            if let Some(k) = r.held {
                w.attach(i, k);
            }
        }
        w.refresh_queries();
        w
    }

    /// The arena alone: floor, slope, raised source and walls.
    pub(crate) fn empty(cfg: WorldConfig, params: DynamicParams, noise_seed: u64) -> World {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -params.gravity);
        let ip = &mut physics.integration_parameters;
        ip.dt = cfg.robot().control_period / f64::from(params.physics_steps);
        ip.num_solver_iterations = params.solver_iterations;
        // No continuous collision detection: nothing moves more than a few centimetres
        // per step (0.5 m/s at most, 0.05 s), far less than any body's size.
        ip.max_ccd_substeps = 0;
        // Penetrations are corrected within the velocity iterations (soft contacts), with no
        // separate stabilisation pass: about an eighth of the step's cost (measured), and the
        // convergence check (docs/model.md) holds.
        ip.num_internal_stabilization_iterations = 0;
        let ground_mu = params.wheel_friction.max(1.0);
        let a = cfg.arena().clone();
        let slope = cfg.arena().slope_deg.to_radians();
        let static_part = |shape: ColliderBuilder, group: Group, filter: Group, mu: f64| {
            shape
                .friction(mu)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    group,
                    filter,
                    InteractionTestMode::And,
                ))
        };
        let ground_filter = OBJECT | SUPPORT;
        let wall_filter = ROBOT | OBJECT;
        let (w, m) = (a.width, 1.0);
        // The floor as one surface: nest and cache at z = 0, the slope rising to `top` at
        // the source, the raised source; reaching under the walls. One triangle mesh whose
        // internal edges are fixed (parry's pseudo-normals), so bodies cross the slope's
        // foot and crest smoothly instead of catching on the edges of separate boxes.
        let top = (a.slope_end - a.cache_end) * slope.tan();
        let xs = [-m, a.cache_end, a.slope_end, a.length + m];
        let zs = [0.0, 0.0, top, top];
        let mut vertices = Vec::new();
        for (x, z) in xs.iter().zip(zs) {
            vertices.push(Vector::new(*x, -m, z));
            vertices.push(Vector::new(*x, w + m, z));
        }
        let mut indices = Vec::new();
        for i in 0..xs.len() as u32 - 1 {
            let (a0, a1, b0, b1) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            indices.push([a0, b0, b1]);
            indices.push([a0, b1, a1]);
        }
        let floor = ColliderBuilder::trimesh_with_flags(
            vertices,
            indices,
            TriMeshFlags::FIX_INTERNAL_EDGES | TriMeshFlags::ORIENTED,
        )
        .expect("the floor mesh is valid");
        physics.insert_collider(static_part(floor, GROUND, ground_filter, ground_mu), None);
        // Walls: inner faces at x = 0, x = length, y = 0, y = width; as tall as needed.
        let z0 = -SLAB;
        let z1 = top + params.robot_height + 1.0;
        let hz = (z1 - z0) / 2.0;
        let zc = (z1 + z0) / 2.0;
        let t = SLAB / 2.0;
        let walls = [
            (
                Vector::new(-t, w / 2.0, zc),
                Vector::new(t, w / 2.0 + 2.0 * t, hz),
            ),
            (
                Vector::new(a.length + t, w / 2.0, zc),
                Vector::new(t, w / 2.0 + 2.0 * t, hz),
            ),
            (
                Vector::new(a.length / 2.0, -t, zc),
                Vector::new(a.length / 2.0 + 2.0 * t, t, hz),
            ),
            (
                Vector::new(a.length / 2.0, w + t, zc),
                Vector::new(a.length / 2.0 + 2.0 * t, t, hz),
            ),
        ];
        for (centre, half) in walls {
            physics.insert_collider(
                static_part(
                    ColliderBuilder::cuboid(half.x, half.y, half.z).translation(centre),
                    WALL,
                    wall_filter,
                    // The pair's friction is the other body's (combine rule: minimum).
                    params.wheel_friction.max(params.robot_friction).max(1.0),
                ),
                None,
            );
        }
        World {
            cfg,
            params,
            physics,
            robots: Vec::new(),
            objects: Vec::new(),
            rng: Xoshiro256PlusPlus::seed_from_u64(noise_seed),
            steps: 0,
        }
    }

    /// Puts every collider's current box into the broad phase, so scene queries (the
    /// sensors) see bodies added since the last physics step (a step does this itself).
    fn refresh_queries(&mut self) {
        let p = &mut self.physics;
        for (h, co) in p.colliders.iter() {
            let aabb = co.compute_broad_phase_aabb(&p.integration_parameters, &p.bodies);
            p.broad_phase.set_aabb(&p.integration_parameters, h, aabb);
        }
    }

    /// Height of the floor at abscissa `x`, m.
    pub fn floor_height(&self, x: f64) -> f64 {
        let a = self.cfg.arena();
        let t = self.params.slope_tan(&self.cfg);
        if x < a.cache_end {
            0.0
        } else if x < a.slope_end {
            (x - a.cache_end) * t
        } else {
            (a.slope_end - a.cache_end) * t
        }
    }

    /// Highest floor under a disc of radius `r` centred at abscissa `x`, m.
    fn floor_under(&self, x: f64, r: f64) -> f64 {
        self.floor_height(x - r)
            .max(self.floor_height(x))
            .max(self.floor_height(x + r))
    }

    /// Adds an object at rest, standing on the floor at (x, y); returns its index.
    pub(crate) fn add_object(&mut self, x: f64, y: f64) -> usize {
        let a = self.cfg.arena();
        let (r, h, m) = (a.object_radius, a.object_height, a.object_mass);
        let z = self.floor_under(x, r) + h / 2.0 + DROP;
        let body = self.physics.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x, y, z))
                .linear_damping(self.params.object_damping(&self.cfg))
                .angular_damping(1.0),
        );
        let collider = self.physics.insert_collider(
            ColliderBuilder::cylinder(h / 2.0, r)
                .rotation(Vector::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0))
                .mass(m)
                .friction(self.params.object_friction(&self.cfg))
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    OBJECT,
                    GROUND | WALL | ROBOT | OBJECT,
                    InteractionTestMode::And,
                )),
            Some(body),
        );
        self.objects.push(Object {
            body,
            collider,
            held_by: None,
        });
        self.objects.len() - 1
    }

    /// Adds a robot at rest at `pose` (standing on the floor, upright); returns its index.
    pub(crate) fn add_robot(&mut self, pose: sim::Pose, role: Role) -> usize {
        let p = &self.params;
        let rr = self.cfg.robot().radius;
        let m = self.cfg.robot().mass;
        let z = self.floor_under(pose.x, rr) + DROP;
        let body = self.physics.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose3::from_parts(
                    Vector::new(pose.x, pose.y, z),
                    yaw(pose.theta),
                ))
                .can_sleep(false),
        );
        let hh = p.robot_height / 2.0;
        // A solid cylinder's inertia, its mass centre lowered to the battery's height.
        let iz = m * rr * rr / 2.0;
        let ixy = m * (3.0 * rr * rr + p.robot_height * p.robot_height) / 12.0;
        let shell = ColliderBuilder::cylinder(hh, rr)
            .position(Pose3::from_parts(
                Vector::new(0.0, 0.0, hh),
                Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2),
            ))
            .mass_properties(MassProperties::new(
                // In the collider's frame (its axis is y there): the centre of mass lies
                // `robot_com_height` above the floor, `robot_com_ahead` ahead of the axle.
                Vector::new(p.robot_com_ahead, p.robot_com_height - hh, 0.0),
                m,
                Vector::new(ixy, iz, ixy),
            ))
            .friction(p.robot_friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .collision_groups(InteractionGroups::new(
                ROBOT,
                WALL | ROBOT | OBJECT,
                InteractionTestMode::And,
            ));
        self.physics.insert_collider(shell, Some(body));
        // Supports: the two wheels and the caster in front, frictionless (the wheels'
        // traction and side grip are the wheel model's forces).
        let half_base = p.wheel_base / 2.0;
        let caster = rr - 2.0 * SUPPORT_RADIUS;
        for (sx, sy) in [(0.0, half_base), (0.0, -half_base), (caster, 0.0)] {
            self.physics.insert_collider(
                ColliderBuilder::ball(SUPPORT_RADIUS)
                    .translation(Vector::new(sx, sy, SUPPORT_RADIUS))
                    .density(0.0)
                    .friction(0.0)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        SUPPORT,
                        GROUND,
                        InteractionTestMode::And,
                    )),
                Some(body),
            );
        }
        self.robots.push(Robot {
            body,
            role,
            held: None,
            joint: None,
            wheel_targets: [0.0; 2],
        });
        self.robots.len() - 1
    }

    /// The shared world parameters.
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// The dynamic level's own parameters.
    pub fn params(&self) -> &DynamicParams {
        &self.params
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Number of objects.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// Control steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.cfg.robot().control_period
    }

    /// Role of robot `i`.
    pub fn role(&self, i: usize) -> Role {
        self.robots[i].role
    }

    /// The object robot `i` holds, if any.
    pub fn held(&self, i: usize) -> Option<usize> {
        self.robots[i].held
    }

    /// Pose of robot `i` projected on the floor plan: centre (x, y) and heading (the
    /// direction of its forward axis projected on the horizontal), θ in (−π, π].
    pub fn robot_pose(&self, i: usize) -> sim::Pose {
        let b = &self.physics.bodies[self.robots[i].body];
        let t = b.translation();
        let f = b.rotation() * Vector::X;
        sim::Pose {
            x: t.x,
            y: t.y,
            theta: f.y.atan2(f.x),
        }
    }

    /// Height of robot `i`'s base above z = 0, m.
    pub fn robot_base_z(&self, i: usize) -> f64 {
        self.physics.bodies[self.robots[i].body].translation().z
    }

    /// Forward speed of robot `i` along its heading, m/s.
    pub fn robot_speed(&self, i: usize) -> f64 {
        let b = &self.physics.bodies[self.robots[i].body];
        b.linvel().dot(b.rotation() * Vector::X)
    }

    /// Centre of object `k`, m (x, y, z).
    pub fn object_position(&self, k: usize) -> [f64; 3] {
        let t = self.physics.bodies[self.objects[k].body].translation();
        [t.x, t.y, t.z]
    }

    /// The robot holding object `k`, if any.
    pub fn object_holder(&self, k: usize) -> Option<usize> {
        self.objects[k].held_by
    }

    /// Number of objects whose centre is in each area (nest, cache, slope, source).
    pub fn objects_per_area(&self) -> [usize; 4] {
        let mut n = [0; 4];
        for k in 0..self.objects.len() {
            n[self.cfg.arena().area_of(self.object_position(k)[0]).index()] += 1;
        }
        n
    }

    /// Number of objects whose centre is in `area`.
    pub fn count_in(&self, area: Area) -> usize {
        self.objects_per_area()[area.index()]
    }

    /// One control step: the robots' wheel set-points from `commands` (robot `i` obeys
    /// `commands[i]`; a missing command stops it; commands are clamped to [−1, 1], NaN → 0),
    /// `physics_steps` physics steps, then releases and picks. Cannot fail.
    pub fn step(&mut self, commands: &[Command]) {
        let rp = self.cfg.robot();
        let half_base = self.params.wheel_base / 2.0;
        for (i, r) in self.robots.iter_mut().enumerate() {
            let c = commands.get(i).copied().unwrap_or_default();
            let v = rp.v_max * clean(c.linear).max(0.0);
            let w = rp.omega_max * clean(c.angular);
            r.wheel_targets = [v - w * half_base, v + w * half_base];
        }
        for _ in 0..self.params.physics_steps {
            for i in 0..self.robots.len() {
                self.drive(i);
            }
            self.physics.step();
        }
        self.grasp();
        self.keep_sliding();
        self.steps += 1;
    }

    /// The wheel model of robot `i` for one physics step: each wheel's motor drives the
    /// wheel's ground speed towards its set-point within the step (a velocity controller
    /// with the slope's pull fed forward), its force limited by the motor torque and by the
    /// friction of the wheel on the floor; the wheels' side grip cancels sideways slip up
    /// to the same friction. Applied as forces at the wheels' contact points for the whole
    /// step (integrated with gravity, so a robot told to stop on the slope stays put).
    fn drive(&mut self, i: usize) {
        let p = &self.params;
        let dt = self.physics.integration_parameters.dt;
        let g = self.physics.gravity;
        let m = self.cfg.robot().mass;
        let rr = self.cfg.robot().radius;
        let iz = m * rr * rr / 2.0;
        let half_base = p.wheel_base / 2.0;
        let motor = p.wheel_force_max(&self.cfg);
        let targets = self.robots[i].wheel_targets;
        let body = &mut self.physics.bodies[self.robots[i].body];
        let rot = *body.rotation();
        let fwd = rot * Vector::X;
        let left = rot * Vector::Y;
        let up = rot * Vector::Z;
        let base = body.translation();
        let grip = p.wheel_friction * m * (-g.dot(up)).max(0.0) / 2.0;
        let wheels = [base + left * half_base, base - left * half_base];
        // Wheel ground speeds (left, right).
        let speed_l = body.velocity_at_point(wheels[0]).dot(fwd);
        let speed_r = body.velocity_at_point(wheels[1]).dot(fwd);
        let dv = (targets[0] + targets[1] - speed_l - speed_r) / 2.0;
        let dw = (targets[1] - targets[0] - (speed_r - speed_l)) / p.wheel_base;
        // Forces of the common and differential modes, shared by the wheels: what reaches
        // the set-points in one step against the slope's pull.
        let common = (m * dv / dt - m * g.dot(fwd)) / 2.0;
        let diff = iz * dw / dt / p.wheel_base;
        let lateral = -(m * body.velocity_at_point(base).dot(left) / dt + m * g.dot(left)) / 2.0;
        body.reset_forces(false);
        body.reset_torques(false);
        for (k, point) in wheels.into_iter().enumerate() {
            let sign = if k == 0 { -1.0 } else { 1.0 };
            let along = (common + sign * diff).clamp(-motor, motor);
            let (mut fa, mut fl) = (along, lateral);
            let total = fa.hypot(fl);
            if total > grip {
                fa *= grip / total;
                fl *= grip / total;
            }
            body.add_force_at_point(fwd * fa + left * fl, point, true);
        }
    }

    /// Keeps the free objects on the slope awake (their sleep timers restart every control
    /// step): rapier puts a body to sleep after it has moved slowly for a while, and an
    /// object starting to slide from rest is slow at first. Objects elsewhere sleep when at
    /// rest (they cost almost nothing then).
    fn keep_sliding(&mut self) {
        let a = self.cfg.arena();
        for o in &self.objects {
            if o.held_by.is_none() {
                let b = &self.physics.bodies[o.body];
                if a.area_of(b.translation().x) == Area::Slope {
                    self.physics.wake_up(o.body, true);
                }
            }
        }
    }

    /// Releases and picks at the end of a control step, robots in index order, by the
    /// kinematic level's rules (docs/model.md, Grasping).
    fn grasp(&mut self) {
        let pick2 = self.cfg.pick_distance() * self.cfg.pick_distance();
        let cone = self.cfg.grasp_cos();
        for i in 0..self.robots.len() {
            let pose = self.robot_pose(i);
            let a = self.cfg.arena();
            let here = a.area_of(pose.x);
            let role = self.robots[i].role;
            if self.robots[i].held.is_some() {
                if here == role.drop_area() {
                    self.detach(i);
                }
                continue;
            }
            if here != role.pick_area() {
                continue;
            }
            let (c, s) = (pose.theta.cos(), pose.theta.sin());
            // The nearest pickable object by the kinematic level's rule (`sim::pick_d2`),
            // the lowest index on a tie.
            let mut best: Option<(f64, usize)> = None;
            for k in 0..self.objects.len() {
                if self.objects[k].held_by.is_some() {
                    continue;
                }
                let [ox, oy, _] = self.object_position(k);
                if a.area_of(ox) != role.pick_area() {
                    continue;
                }
                let Some(d2) = sim::pick_d2(ox - pose.x, oy - pose.y, c, s, cone, pick2) else {
                    continue;
                };
                if best.is_none_or(|(bd, _)| d2 < bd) {
                    best = Some((d2, k));
                }
            }
            if let Some((_, k)) = best {
                self.attach(i, k);
            }
        }
    }

    /// Robot `i` takes object `k`: the object is moved to the hold position in front of
    /// the robot, given the robot's velocity there, and fixed to it by a joint (the two do
    /// not collide while it lasts).
    pub(crate) fn attach(&mut self, i: usize, k: usize) {
        let h = self.cfg.arena().object_height;
        let hold = Vector::new(self.cfg.hold_distance(), 0.0, h / 2.0 + DROP);
        let robot = &self.physics.bodies[self.robots[i].body];
        let robot_pose = *robot.position();
        let at = robot_pose.transform_point(hold);
        let (linvel, angvel) = (robot.velocity_at_point(at), robot.angvel());
        let target = Pose3::from_parts(at, robot_pose.rotation);
        let o = &self.objects[k];
        let body = &mut self.physics.bodies[o.body];
        body.set_position(target, true);
        body.set_linvel(linvel, true);
        body.set_angvel(angvel, true);
        // Queries before the next step see the object where it now is.
        let collider = &mut self.physics.colliders[o.collider];
        let local = *collider.position_wrt_parent().expect("objects have a body");
        collider.set_position(target * local);
        let aabb = collider
            .compute_broad_phase_aabb(&self.physics.integration_parameters, &self.physics.bodies);
        self.physics
            .broad_phase
            .set_aabb(&self.physics.integration_parameters, o.collider, aabb);
        let joint = FixedJointBuilder::new()
            .local_frame1(Pose3::from_translation(hold))
            .local_frame2(Pose3::identity())
            .contacts_enabled(false);
        let handle = self
            .physics
            .insert_impulse_joint(self.robots[i].body, o.body, joint);
        self.robots[i].held = Some(k);
        self.robots[i].joint = Some(handle);
        self.objects[k].held_by = Some(i);
    }

    /// Robot `i` lets go of its object (which keeps its motion: on the slope it slides).
    fn detach(&mut self, i: usize) {
        if let (Some(k), Some(j)) = (self.robots[i].held.take(), self.robots[i].joint.take()) {
            self.physics.remove_impulse_joint(j);
            self.objects[k].held_by = None;
            self.physics.wake_up(self.objects[k].body, true);
        }
    }
}

/// A command component as the kinematic level reads it: clamped to [−1, 1], NaN and
/// infinities → 0.
fn clean(u: f64) -> f64 {
    if u.is_finite() {
        u.clamp(-1.0, 1.0)
    } else {
        0.0
    }
}
