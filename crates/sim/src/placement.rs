//! Adding bodies to a world, at given or random positions.
//!
//! Random placements are uniform over an area (centre in the area, at least the body's
//! radius from the walls), with headings uniform in [0, 2π), and never overlap other
//! bodies. They draw from an RNG the caller passes, so initial conditions can be shared by
//! many evaluations while sensor noise differs.

use std::f64::consts::TAU;

use rand::{Rng, RngExt};

use crate::arena::Area;
use crate::world::{Object, Pose, Robot, Role, World};

/// Rejection-sampling attempts before a placement gives up.
pub const MAX_ATTEMPTS: usize = 10_000;

/// Why bodies could not be placed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// The area is too small for the body at all.
    #[error("the {area} is too small for a {what} of radius {radius} m")]
    TooSmall {
        /// Area asked for.
        area: Area,
        /// Kind of body.
        what: &'static str,
        /// Its radius, m.
        radius: f64,
    },
    /// No free spot was found.
    #[error(
        "no room for another {what} in the {area} after {attempts} random tries ({placed} placed)"
    )]
    NoRoom {
        /// Area asked for.
        area: Area,
        /// Kind of body.
        what: &'static str,
        /// Tries made.
        attempts: usize,
        /// Bodies of this request already placed.
        placed: usize,
    },
    /// An explicit position is outside the arena or overlaps another body.
    #[error("a {what} at ({x}, {y}) is outside the arena or overlaps another body")]
    Blocked {
        /// Kind of body.
        what: &'static str,
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
}

/// Whether robots keep a margin to area borders that are not walls (objects do: they start
/// fully inside their area, robots only with their centre inside).
#[derive(Clone, Copy)]
struct Margins {
    radius: f64,
    inner: bool,
}

impl World {
    fn is_free(&self, x: f64, y: f64, r: f64) -> bool {
        let a = &self.cfg.arena;
        if x - r < 0.0 || x + r > a.length || y - r < 0.0 || y + r > a.width {
            return false;
        }
        let rr = self.cfg.robot.radius;
        let ro = a.object_radius;
        self.robots
            .iter()
            .all(|b| (b.x - x).hypot(b.y - y) >= rr + r)
            && self
                .objects
                .iter()
                .all(|o| (o.x - x).hypot(o.y - y) >= ro + r)
    }

    fn sample_in(&self, area: Area, m: Margins, rng: &mut impl Rng) -> Option<(f64, f64)> {
        let a = &self.cfg.arena;
        let (x0, x1) = a.x_range(area);
        let lo = if m.inner || x0 <= 0.0 {
            x0 + m.radius
        } else {
            x0
        };
        let hi = if m.inner || x1 >= a.length {
            x1 - m.radius
        } else {
            x1
        };
        let (ylo, yhi) = (m.radius, a.width - m.radius);
        if lo >= hi || ylo >= yhi {
            return None;
        }
        Some((rng.random_range(lo..hi), rng.random_range(ylo..yhi)))
    }

    /// Adds a robot at `pose`; fails if it would be outside the arena or overlap a body.
    pub fn add_robot(&mut self, pose: Pose, role: Role) -> Result<usize, PlacementError> {
        if !pose.x.is_finite() || !pose.y.is_finite() || !pose.theta.is_finite() {
            return Err(PlacementError::Blocked {
                what: "robot",
                x: pose.x,
                y: pose.y,
            });
        }
        if !self.is_free(pose.x, pose.y, self.cfg.robot.radius) {
            return Err(PlacementError::Blocked {
                what: "robot",
                x: pose.x,
                y: pose.y,
            });
        }
        let theta = crate::arena::wrap_angle(pose.theta);
        self.robots.push(Robot {
            x: pose.x,
            y: pose.y,
            theta,
            heading: (theta.cos(), theta.sin()),
            v: 0.0,
            omega: 0.0,
            role,
            held: None,
        });
        self.bodies_added();
        Ok(self.robots.len() - 1)
    }

    /// Adds a free object at rest at (x, y); fails if it would be outside the arena or
    /// overlap a body.
    pub fn add_object(&mut self, x: f64, y: f64) -> Result<usize, PlacementError> {
        if !x.is_finite() || !y.is_finite() || !self.is_free(x, y, self.cfg.arena.object_radius) {
            return Err(PlacementError::Blocked {
                what: "object",
                x,
                y,
            });
        }
        self.objects.push(Object {
            x,
            y,
            slide_speed: 0.0,
            held_by: None,
        });
        self.dirty.push(false);
        self.bodies_added();
        Ok(self.objects.len() - 1)
    }

    /// Adds a robot at a uniformly random free pose with its centre in `area`.
    pub fn place_robot(
        &mut self,
        area: Area,
        role: Role,
        rng: &mut impl Rng,
    ) -> Result<usize, PlacementError> {
        let radius = self.cfg.robot.radius;
        let m = Margins {
            radius,
            inner: false,
        };
        for _ in 0..MAX_ATTEMPTS {
            let Some((x, y)) = self.sample_in(area, m, rng) else {
                return Err(PlacementError::TooSmall {
                    area,
                    what: "robot",
                    radius,
                });
            };
            let theta = rng.random_range(0.0..TAU);
            if self.is_free(x, y, radius) {
                return self.add_robot(Pose { x, y, theta }, role);
            }
        }
        Err(PlacementError::NoRoom {
            area,
            what: "robot",
            attempts: MAX_ATTEMPTS,
            placed: 0,
        })
    }

    /// Adds `count` robots of `role`, one after another as [`World::place_robot`] does
    /// (the same draws); on failure `NoRoom::placed` says how many of them were placed.
    pub fn place_robots(
        &mut self,
        area: Area,
        role: Role,
        count: usize,
        rng: &mut impl Rng,
    ) -> Result<(), PlacementError> {
        for placed in 0..count {
            match self.place_robot(area, role, rng) {
                Err(PlacementError::NoRoom {
                    area,
                    what,
                    attempts,
                    ..
                }) => {
                    return Err(PlacementError::NoRoom {
                        area,
                        what,
                        attempts,
                        placed,
                    })
                }
                r => {
                    r?;
                }
            }
        }
        Ok(())
    }

    /// Adds `count` objects at uniformly random free positions, each entirely inside `area`.
    pub fn place_objects(
        &mut self,
        area: Area,
        count: usize,
        rng: &mut impl Rng,
    ) -> Result<(), PlacementError> {
        let radius = self.cfg.arena.object_radius;
        let m = Margins {
            radius,
            inner: true,
        };
        for placed in 0..count {
            let mut done = false;
            for _ in 0..MAX_ATTEMPTS {
                let Some((x, y)) = self.sample_in(area, m, rng) else {
                    return Err(PlacementError::TooSmall {
                        area,
                        what: "object",
                        radius,
                    });
                };
                if self.is_free(x, y, radius) {
                    self.add_object(x, y)?;
                    done = true;
                    break;
                }
            }
            if !done {
                return Err(PlacementError::NoRoom {
                    area,
                    what: "object",
                    attempts: MAX_ATTEMPTS,
                    placed,
                });
            }
        }
        Ok(())
    }
}
