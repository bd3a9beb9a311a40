//! The physical parameters of the rigid-body level that the kinematic level does not have
//! (masses, friction, the slope's angle, the wheels, sensor heights, the physics step),
//! with their sources (docs/model.md, "The dynamic level"), and their validation.
//!
//! Everything the two levels share (arena, areas, lights, object size, robot radius and
//! speeds, sensors) comes from `sim::WorldConfig`, the one source of truth. Never does IO.

use serde::{Deserialize, Serialize};
use sim::params::{non_negative, positive};
use sim::ConfigError;

/// Physical parameters of the dynamic level (defaults: a TurtleBot 4 in the study's arena);
/// the `[dynamic]` section of a configuration file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamicParams {
    /// Physics steps per control step (the step is `robot.control_period / physics_steps`).
    pub physics_steps: u32,
    /// Velocity iterations of rapier's constraint solver per physics step.
    pub solver_iterations: usize,
    /// Gravity, m/s².
    pub gravity: f64,
    /// Robot height, m (TurtleBot 4: 0.342 m); its collision cylinder.
    pub robot_height: f64,
    /// Height of the robot's centre of mass above the floor, m.
    pub robot_com_height: f64,
    /// How far the centre of mass lies ahead of the wheel axle, m (the front caster carries
    /// the rest of the weight).
    pub robot_com_ahead: f64,
    /// Distance between the two drive wheels, m (iRobot Create 3: 0.233 m).
    pub wheel_base: f64,
    /// Drive wheel radius, m (Create 3: 0.036 m).
    pub wheel_radius: f64,
    /// Friction of a drive wheel on the floor (rubber on a painted floor).
    pub wheel_friction: f64,
    /// Friction of the robot's shell against walls and other robots.
    pub robot_friction: f64,
    /// Height of the IR rays above the floor, m (below the objects' 0.06 m).
    pub ir_height: f64,
    /// Height of the LiDAR plane above the floor, m (above the objects).
    pub lidar_height: f64,
}

impl Default for DynamicParams {
    fn default() -> Self {
        DynamicParams {
            physics_steps: 2,
            solver_iterations: 2,
            gravity: 9.81,
            robot_height: 0.342,
            robot_com_height: 0.05,
            robot_com_ahead: 0.03,
            wheel_base: 0.233,
            wheel_radius: 0.036,
            wheel_friction: 0.8,
            robot_friction: 0.5,
            ir_height: 0.03,
            lidar_height: 0.19,
        }
    }
}

impl DynamicParams {
    /// Checks the parameters against each other and against the shared world; the error
    /// names the first offending key (`dynamic.*`).
    pub fn validate(&self, world: &sim::WorldConfig) -> Result<(), ConfigError> {
        if self.physics_steps == 0 || self.physics_steps > 1000 {
            return Err(ConfigError::new(
                "dynamic.physics_steps",
                format!("must be between 1 and 1000, got {}", self.physics_steps),
            ));
        }
        if self.solver_iterations == 0 || self.solver_iterations > 100 {
            return Err(ConfigError::new(
                "dynamic.solver_iterations",
                format!("must be between 1 and 100, got {}", self.solver_iterations),
            ));
        }
        positive("dynamic.gravity", self.gravity)?;
        positive("dynamic.robot_height", self.robot_height)?;
        positive("dynamic.robot_com_height", self.robot_com_height)?;
        let caster = world.robot().radius - 0.02;
        if !(self.robot_com_ahead > 0.0 && self.robot_com_ahead < caster) {
            return Err(ConfigError::new(
                "dynamic.robot_com_ahead",
                format!(
                    "must lie between the axle and the front caster (0 < d < {caster} m), or the robot tips over; got {}",
                    self.robot_com_ahead
                ),
            ));
        }
        positive("dynamic.wheel_radius", self.wheel_radius)?;
        positive("dynamic.wheel_base", self.wheel_base)?;
        if self.wheel_base >= 2.0 * world.robot().radius {
            return Err(ConfigError::new(
                "dynamic.wheel_base",
                format!(
                    "the wheels must lie under the body (< 2 × robot.radius = {} m), got {}",
                    2.0 * world.robot().radius,
                    self.wheel_base
                ),
            ));
        }
        non_negative("dynamic.wheel_friction", self.wheel_friction)?;
        non_negative("dynamic.robot_friction", self.robot_friction)?;
        let a = world.arena();
        let pull = a.slope_deg.to_radians().sin() * self.gravity;
        if pull <= a.slide_accel || a.slide_speed_max <= 0.0 {
            return Err(ConfigError::new(
                "world.slope_deg",
                format!(
                    "at the dynamic level a slope of {}° pulls objects at {pull:.3} m/s², not more than world.slide_accel = {} m/s² (with world.slide_speed_max = {} m/s > 0): objects could not slide as the kinematic level's do",
                    a.slope_deg, a.slide_accel, a.slide_speed_max
                ),
            ));
        }
        let h = world.arena().object_height;
        if !(self.ir_height > 0.0 && self.ir_height < h) {
            return Err(ConfigError::new(
                "dynamic.ir_height",
                format!(
                    "must lie between the floor and the objects' top (0 < h < {h} m), got {}",
                    self.ir_height
                ),
            ));
        }
        if !(self.lidar_height > h && self.lidar_height < self.robot_height) {
            return Err(ConfigError::new(
                "dynamic.lidar_height",
                format!(
                    "must lie above the objects ({h} m) and below the robots' top ({} m), got {}",
                    self.robot_height, self.lidar_height
                ),
            ));
        }
        Ok(())
    }

    /// Friction of an object against the floor (and anything else it touches): the one that
    /// makes a free object start sliding down the slope with the kinematic level's
    /// acceleration, g · (sin α − μ cos α) = `world.slide_accel`.
    pub fn object_friction(&self, world: &sim::WorldConfig) -> f64 {
        let (s, c) = world.arena().slope_deg.to_radians().sin_cos();
        ((s - world.arena().slide_accel / self.gravity) / c).max(0.0)
    }

    /// Linear damping of an object, 1/s (rapier's velocity damping, a sliding resistance
    /// proportional to speed): the one that makes the kinematic level's top sliding speed
    /// the terminal speed on the slope, `slide_accel / slide_speed_max`.
    pub fn object_damping(&self, world: &sim::WorldConfig) -> f64 {
        let a = world.arena();
        a.slide_accel / a.slide_speed_max
    }

    /// Tangent of the slope angle (`world.slope_deg`).
    pub fn slope_tan(&self, world: &sim::WorldConfig) -> f64 {
        world.arena().slope_deg.to_radians().tan()
    }

    /// The largest traction force of one wheel's motor, N: the torque limit over the
    /// wheel radius. The torque limit is the one that gives the kinematic level's linear
    /// acceleration limit on flat ground: τ = m · a_max · r / 2 per wheel.
    pub fn wheel_force_max(&self, world: &sim::WorldConfig) -> f64 {
        self.wheel_torque_max(world) / self.wheel_radius
    }

    /// Torque limit of one wheel motor, N·m (see [`DynamicParams::wheel_force_max`]).
    pub fn wheel_torque_max(&self, world: &sim::WorldConfig) -> f64 {
        world.robot().mass * world.robot().linear_accel_max * self.wheel_radius / 2.0
    }
}
