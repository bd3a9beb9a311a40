//! The bodies of the world and what drives them: robots (with their role and pose), objects
//! and motor commands. Plain model state: no speed-up state, no behaviour beyond
//! accessors. Never does IO.

use serde::{Deserialize, Serialize};

use crate::arena::Area;

/// What a robot is evolved for; decides its pick and drop areas.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Carries objects all the way: picks in the source, drops in the nest.
    Generalist,
    /// Picks in the source, drops on the slope.
    Dropper,
    /// Picks in the cache, drops in the nest.
    Collector,
}

impl Role {
    /// All roles.
    pub const ALL: [Role; 3] = [Role::Generalist, Role::Dropper, Role::Collector];

    /// Area in which this role can pick an object up.
    pub fn pick_area(self) -> Area {
        match self {
            Role::Generalist | Role::Dropper => Area::Source,
            Role::Collector => Area::Cache,
        }
    }

    /// Area on entering which this role releases its object.
    pub fn drop_area(self) -> Area {
        match self {
            Role::Generalist | Role::Collector => Area::Nest,
            Role::Dropper => Area::Slope,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Role::Generalist => "generalist",
            Role::Dropper => "dropper",
            Role::Collector => "collector",
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Position and heading: x, y in m, θ in rad (0 = +x, CCW).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
}

/// Motor command of one robot: the two network outputs y₁, y₂ ∈ [−1, 1].
///
/// Values outside [−1, 1] are clamped; a non-finite value counts as 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// y₁: forward speed fraction (negative values mean stop: no reversing).
    pub linear: f64,
    /// y₂: turning rate fraction (positive = CCW).
    pub angular: f64,
}

/// A robot's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Heading, rad, kept in (−π, π].
    pub theta: f64,
    /// Current forward speed, m/s.
    pub v: f64,
    /// Current turning rate, rad/s.
    pub omega: f64,
    /// Role (pick and drop areas).
    pub role: Role,
    /// Index of the held object, if any.
    pub held: Option<usize>,
    /// (cos θ, sin θ), kept in step with `theta`.
    pub(crate) heading: (f64, f64),
}

impl Robot {
    /// (cos θ, sin θ) of the current heading.
    #[inline]
    pub fn heading_vector(&self) -> (f64, f64) {
        self.heading
    }

    /// The robot's pose.
    pub fn pose(&self) -> Pose {
        Pose {
            x: self.x,
            y: self.y,
            theta: self.theta,
        }
    }
}

/// An object's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Downhill (−x) sliding speed, m/s, ≥ 0.
    pub slide_speed: f64,
    /// Index of the robot holding it, if any.
    pub held_by: Option<usize>,
}
