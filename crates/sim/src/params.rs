//! Parameters of the world, the robots and their sensors, and their validation.
//!
//! The `*Params` structs are plain data with the study's defaults; they are what a
//! configuration file deserialises into. [`WorldConfig::new`] validates them once and
//! precomputes the derived quantities the simulator needs, so the simulator never sees an
//! unvalidated number. This module never does IO.

use serde::{Deserialize, Serialize};

/// The arena, its areas, lights and objects, and how objects feel the slope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArenaParams {
    /// Arena length along x, m (walls at x = 0 and x = length).
    pub length: f64,
    /// Arena width along y, m (walls at y = 0 and y = width).
    pub width: f64,
    /// End of the nest along x, m: nest is x ∈ [0, nest_end).
    pub nest_end: f64,
    /// End of the cache along x, m: cache is x ∈ [nest_end, cache_end).
    pub cache_end: f64,
    /// End of the slope along x, m: slope is x ∈ [cache_end, slope_end), source beyond.
    pub slope_end: f64,
    /// Ground-sensor code of nest, cache, slope and source (dimensionless).
    pub area_codes: [f64; 4],
    /// Positions of the point lights, m, as [x, y] pairs.
    pub lights: Vec<[f64; 2]>,
    /// Radius of the cylindrical objects, m.
    pub object_radius: f64,
    /// Height of the objects, m (informational: objects are below the LiDAR plane).
    pub object_height: f64,
    /// Mass of an object, kg (felt by a pushing robot in proportion to
    /// `object_inertia`).
    pub object_mass: f64,
    /// How much of `object_mass` a robot feels when it pushes objects (dimensionless,
    /// 0 ..= 1): a pushing robot's progress is scaled by m / (m + object_inertia · M)
    /// (0: massless objects, robots push them at full speed).
    pub object_inertia: f64,
    /// Angle of the slope, degrees (it rises towards the source). Robots feel it only
    /// through `robot.slope_effect`; objects slide by `slide_accel`.
    pub slope_deg: f64,
    /// Downhill acceleration of a free object on the slope, m/s².
    pub slide_accel: f64,
    /// Maximum sliding speed of a free object on the slope, m/s.
    pub slide_speed_max: f64,
    /// Deceleration of a moving object on flat ground (cache, nest, source), m/s².
    pub cache_friction: f64,
}

impl Default for ArenaParams {
    fn default() -> Self {
        ArenaParams {
            length: 7.5,
            width: 4.0,
            nest_end: 1.5,
            cache_end: 2.5,
            slope_end: 6.5,
            area_codes: [0.2, 0.4, 0.6, 0.8],
            lights: vec![[-0.1, 0.5], [-0.1, 2.0], [-0.1, 3.5]],
            object_radius: 0.10,
            object_height: 0.06,
            object_mass: 1.0,
            object_inertia: 0.0,
            slope_deg: 4.0,
            slide_accel: 0.2,
            slide_speed_max: 0.5,
            cache_friction: 0.25,
        }
    }
}

impl ArenaParams {
    /// The same arena `width` m wide (along y): areas unchanged, the lights' y
    /// coordinates scaled with the width, so they stay spread over the nest wall the same
    /// way. Used to keep the density constant when the number of robots grows.
    pub fn with_width(mut self, width: f64) -> Self {
        let scale = width / self.width;
        for l in &mut self.lights {
            l[1] *= scale;
        }
        self.width = width;
        self
    }
}

/// The TurtleBot-4-like differential-drive robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotParams {
    /// Body radius, m.
    pub radius: f64,
    /// Maximum forward speed, m/s (v = v_max · max(0, y₁); no reversing).
    pub v_max: f64,
    /// Maximum turning rate, rad/s (ω = ω_max · y₂).
    pub omega_max: f64,
    /// Linear acceleration limit, m/s².
    pub linear_accel_max: f64,
    /// Angular acceleration limit, rad/s².
    pub angular_accel_max: f64,
    /// Control period, s (one network update and one `World::step`).
    pub control_period: f64,
    /// Physics sub-steps per control step.
    pub substeps: u32,
    /// Grasp reach, m: an object is pickable when its edge is within this of the body.
    pub grasp_reach: f64,
    /// Grasp cone half-angle, degrees: an object is pickable when its centre lies within
    /// this angle of the heading (90: the front half-plane).
    pub grasp_half_angle_deg: f64,
    /// Mass of the robot, kg (TurtleBot 4: 3.945 kg); against it a pushing robot feels
    /// the objects' mass (`world.object_inertia`).
    pub mass: f64,
    /// Tangential friction against walls (dimensionless, 0 ..= 1): the share of its own
    /// motion along a wall that a robot pressing into the wall loses (0: it slides).
    pub wall_friction: f64,
    /// How much the slope slows a robot driving uphill (dimensionless, 0 ..= 1): its
    /// target speed is scaled by 1 − slope_effect · g·sin(world.slope_deg)·cos φ /
    /// linear_accel_max (φ: heading against the uphill direction), at least 0
    /// (0: robots drive on the slope as on flat ground).
    pub slope_effect: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            radius: 0.171,
            v_max: 0.31,
            omega_max: 1.9,
            linear_accel_max: 0.9,
            angular_accel_max: 7.7,
            control_period: 0.1,
            substeps: 2,
            grasp_reach: 0.02,
            grasp_half_angle_deg: 90.0,
            mass: 3.945,
            wall_friction: 0.0,
            slope_effect: 0.0,
        }
    }
}

/// The robot's sensors (21 network inputs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorParams {
    /// Directions of the 7 infrared rays relative to the heading, degrees (CCW positive).
    pub ir_angles_deg: [f64; 7],
    /// Infrared range, m, measured from the body edge.
    pub ir_range: f64,
    /// Infrared response decay, 1/m: reading = exp(−ir_decay · d).
    pub ir_decay: f64,
    /// Standard deviation of the additive Gaussian infrared noise (reading units).
    pub ir_noise_sd: f64,
    /// LiDAR range cap, m (readings are range / lidar_range).
    pub lidar_range: f64,
    /// Standard deviation of the additive Gaussian LiDAR noise (reading units).
    pub lidar_noise_sd: f64,
    /// Ground sensor positions in the robot frame, m, as [forward, left] pairs.
    pub ground_positions: [[f64; 2]; 4],
    /// Probability that a ground sensor reads the true area code.
    pub ground_correct_prob: f64,
    /// Light-direction codes for front, right, left and back.
    pub light_codes: [f64; 4],
    /// Standard deviation of the Gaussian noise on the light bearing, degrees (added
    /// before quantisation; 0: noise-free).
    pub light_noise_deg: f64,
    /// Whether other robots' bodies block the light: a light whose line of sight from
    /// the robot's centre crosses another robot contributes nothing; with every light
    /// blocked the reading is 0 (false: lights are never blocked).
    pub light_occlusion: bool,
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            ir_angles_deg: [-65.5, -38.0, -20.0, -3.0, 14.3, 34.0, 65.3],
            ir_range: 0.2,
            ir_decay: 27.2,
            ir_noise_sd: 0.02,
            lidar_range: 1.0,
            lidar_noise_sd: 0.01,
            ground_positions: [[0.16, 0.045], [0.16, -0.045], [0.06, 0.145], [0.06, -0.145]],
            ground_correct_prob: 0.85,
            light_codes: [0.2, 0.4, 0.6, 0.8],
            light_noise_deg: 0.0,
            light_occlusion: false,
        }
    }
}

impl SensorParams {
    /// The same sensors with every noise source switched off (exact readings).
    pub fn noiseless(mut self) -> Self {
        self.ir_noise_sd = 0.0;
        self.lidar_noise_sd = 0.0;
        self.ground_correct_prob = 1.0;
        self.light_noise_deg = 0.0;
        self
    }
}

/// A parameter that failed validation: the dotted key (e.g. `world.slide_accel`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct ConfigError {
    /// Dotted key of the offending parameter, as in the configuration file.
    pub key: String,
    /// What is wrong with it.
    pub message: String,
}

impl ConfigError {
    /// A new error for `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Validated world parameters plus the quantities derived from them.
///
/// Only [`WorldConfig::new`] makes one, so every `World` runs on checked numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldConfig {
    pub(crate) arena: ArenaParams,
    pub(crate) robot: RobotParams,
    pub(crate) sensors: SensorParams,
    /// Physics sub-step, s.
    pub(crate) dt: f64,
    /// Unit vectors (cos, sin) of the IR ray directions in the robot frame.
    pub(crate) ir_dirs: [[f64; 2]; 7],
    /// Distance from robot centre to held object centre, m.
    pub(crate) hold_distance: f64,
    /// Maximum robot-object centre distance for a pick, m.
    pub(crate) pick_distance: f64,
    /// Per true area, the cumulative misreading weights over the 4 areas.
    pub(crate) ground_misread_cdf: [[f64; 4]; 4],
    /// cos of the grasp cone half-angle (exactly 0 at 90°).
    pub(crate) grasp_cos: f64,
    /// A pushing robot's share of a robot–object overlap, M / (m + M) with
    /// M = object_inertia · object_mass (0: the object takes all of it).
    pub(crate) push_share: f64,
    /// The uphill slow-down per unit of the heading's uphill component:
    /// slope_effect · g · sin(slope) / linear_accel_max (0: none).
    pub(crate) slope_drag: f64,
}

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// `Ok` when `v` is finite and > 0, else an error naming `key`.
pub fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

/// `Ok` when `v` is finite and ≥ 0, else an error naming `key`.
pub fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a finite number ≥ 0, got {v}"),
        ))
    }
}

fn finite(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(key, format!("must be finite, got {v}")))
    }
}

fn unit_interval(key: &str, v: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a number in [0, 1], got {v}"),
        ))
    }
}

fn probability(key: &str, v: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a probability in [0, 1], got {v}"),
        ))
    }
}

impl WorldConfig {
    /// Validates the parameters; the error names the first offending key
    /// (`world.*`, `robot.*` or `sensors.*`).
    pub fn new(
        arena: ArenaParams,
        robot: RobotParams,
        sensors: SensorParams,
    ) -> Result<Self, ConfigError> {
        let a = &arena;
        positive("world.length", a.length)?;
        positive("world.width", a.width)?;
        positive("world.nest_end", a.nest_end)?;
        if !(a.nest_end < a.cache_end && a.cache_end < a.slope_end && a.slope_end < a.length) {
            return Err(ConfigError::new(
                "world.nest_end",
                format!(
                    "areas must satisfy 0 < nest_end < cache_end < slope_end < length, got {} < {} < {} < {}",
                    a.nest_end, a.cache_end, a.slope_end, a.length
                ),
            ));
        }
        for (i, c) in a.area_codes.iter().enumerate() {
            finite(&format!("world.area_codes[{i}]"), *c)?;
        }
        if a.lights.is_empty() {
            return Err(ConfigError::new(
                "world.lights",
                "at least one light is needed",
            ));
        }
        for (i, l) in a.lights.iter().enumerate() {
            finite(&format!("world.lights[{i}]"), l[0])?;
            finite(&format!("world.lights[{i}]"), l[1])?;
        }
        positive("world.object_radius", a.object_radius)?;
        positive("world.object_height", a.object_height)?;
        positive("world.object_mass", a.object_mass)?;
        non_negative("world.slide_accel", a.slide_accel)?;
        non_negative("world.slide_speed_max", a.slide_speed_max)?;
        non_negative("world.cache_friction", a.cache_friction)?;
        unit_interval("world.object_inertia", a.object_inertia)?;
        if !(a.slope_deg.is_finite() && (0.0..45.0).contains(&a.slope_deg)) {
            return Err(ConfigError::new(
                "world.slope_deg",
                format!("must be in [0, 45) degrees, got {}", a.slope_deg),
            ));
        }

        let r = &robot;
        positive("robot.radius", r.radius)?;
        non_negative("robot.v_max", r.v_max)?;
        non_negative("robot.omega_max", r.omega_max)?;
        positive("robot.linear_accel_max", r.linear_accel_max)?;
        positive("robot.angular_accel_max", r.angular_accel_max)?;
        positive("robot.control_period", r.control_period)?;
        non_negative("robot.grasp_reach", r.grasp_reach)?;
        if !(r.grasp_half_angle_deg > 0.0 && r.grasp_half_angle_deg <= 180.0) {
            return Err(ConfigError::new(
                "robot.grasp_half_angle_deg",
                format!(
                    "must be in (0, 180] degrees, got {}",
                    r.grasp_half_angle_deg
                ),
            ));
        }
        positive("robot.mass", r.mass)?;
        unit_interval("robot.wall_friction", r.wall_friction)?;
        unit_interval("robot.slope_effect", r.slope_effect)?;
        if r.substeps == 0 || r.substeps > 1000 {
            return Err(ConfigError::new(
                "robot.substeps",
                format!("must be between 1 and 1000, got {}", r.substeps),
            ));
        }
        let hold_distance = r.radius + a.object_radius;
        let span = 2.0 * (hold_distance + a.object_radius);
        if a.width < span || a.length < span {
            return Err(ConfigError::new(
                "world.width",
                format!(
                    "the arena ({} m × {} m) must be at least {span} m in each direction to hold a robot carrying an object",
                    a.length, a.width
                ),
            ));
        }

        let s = &sensors;
        for (i, d) in s.ir_angles_deg.iter().enumerate() {
            finite(&format!("sensors.ir_angles_deg[{i}]"), *d)?;
        }
        positive("sensors.ir_range", s.ir_range)?;
        non_negative("sensors.ir_decay", s.ir_decay)?;
        non_negative("sensors.ir_noise_sd", s.ir_noise_sd)?;
        positive("sensors.lidar_range", s.lidar_range)?;
        non_negative("sensors.lidar_noise_sd", s.lidar_noise_sd)?;
        for (i, p) in s.ground_positions.iter().enumerate() {
            let key = format!("sensors.ground_positions[{i}]");
            finite(&key, p[0])?;
            finite(&key, p[1])?;
            if p[0].hypot(p[1]) > r.radius {
                return Err(ConfigError::new(
                    key,
                    format!(
                        "must lie under the body (within robot.radius = {} m of its centre)",
                        r.radius
                    ),
                ));
            }
        }
        probability("sensors.ground_correct_prob", s.ground_correct_prob)?;
        for (i, c) in s.light_codes.iter().enumerate() {
            finite(&format!("sensors.light_codes[{i}]"), *c)?;
        }
        non_negative("sensors.light_noise_deg", s.light_noise_deg)?;

        let dt = r.control_period / f64::from(r.substeps);
        let ir_dirs = s.ir_angles_deg.map(|d| {
            let t = d.to_radians();
            [t.cos(), t.sin()]
        });
        let mut ground_misread_cdf = [[0.0; 4]; 4];
        for (truth, cdf) in ground_misread_cdf.iter_mut().enumerate() {
            let mut acc = 0.0;
            let mut w = [0.0; 4];
            for (other, wo) in w.iter_mut().enumerate() {
                if other != truth {
                    let dist = truth.abs_diff(other) as i32;
                    *wo = 2f64.powi(-(dist - 1));
                }
            }
            let total: f64 = w.iter().sum();
            for (k, c) in cdf.iter_mut().enumerate() {
                acc += w[k] / total;
                *c = acc;
            }
            cdf[3] = 1.0;
        }
        Ok(WorldConfig {
            dt,
            ir_dirs,
            hold_distance,
            pick_distance: hold_distance + r.grasp_reach,
            ground_misread_cdf,
            grasp_cos: if r.grasp_half_angle_deg == 90.0 {
                0.0
            } else {
                r.grasp_half_angle_deg.to_radians().cos()
            },
            push_share: {
                let m = a.object_inertia * a.object_mass;
                m / (r.mass + m)
            },
            slope_drag: r.slope_effect * GRAVITY * a.slope_deg.to_radians().sin()
                / r.linear_accel_max,
            arena,
            robot,
            sensors,
        })
    }

    /// The study's defaults, validated.
    pub fn spec_default() -> Self {
        Self::new(
            ArenaParams::default(),
            RobotParams::default(),
            SensorParams::default(),
        )
        .expect("the study's defaults are valid")
    }

    /// Arena parameters.
    pub fn arena(&self) -> &ArenaParams {
        &self.arena
    }
    /// Robot parameters.
    pub fn robot(&self) -> &RobotParams {
        &self.robot
    }
    /// Sensor parameters.
    pub fn sensors(&self) -> &SensorParams {
        &self.sensors
    }
    /// Physics sub-step, s.
    pub fn substep(&self) -> f64 {
        self.dt
    }
    /// Unit vectors (cos, sin) of the IR ray directions in the robot frame.
    pub fn ir_dirs(&self) -> &[[f64; 2]; 7] {
        &self.ir_dirs
    }
    /// Maximum robot–object centre distance for a pick, m.
    pub fn pick_distance(&self) -> f64 {
        self.pick_distance
    }
    /// cos of the grasp cone's half-angle (exactly 0 at 90°: the front half-plane).
    pub fn grasp_cos(&self) -> f64 {
        self.grasp_cos
    }
    /// Per true area, the cumulative misreading weights over the 4 areas (a misread
    /// ground sensor reports another area at distance d with weight 2^−(d−1)).
    pub fn ground_misread_cdf(&self) -> &[[f64; 4]; 4] {
        &self.ground_misread_cdf
    }
    /// Largest distance from a robot's centre to the edge of its shape (with a held
    /// object), m.
    #[inline(always)]
    pub(crate) fn robot_extent(&self) -> f64 {
        self.robot
            .radius
            .max(self.hold_distance + self.arena.object_radius)
    }
    /// Distance from a robot's centre to the centre of the object it holds, m.
    pub fn hold_distance(&self) -> f64 {
        self.hold_distance
    }
    /// Number of control steps in `seconds` (rounded to the nearest step).
    pub fn steps_for(&self, seconds: f64) -> u64 {
        (seconds / self.robot.control_period).round().max(0.0) as u64
    }
}
