//! Start layouts and whether bodies fit them: the start world of a behaviour's
//! evaluation ([`BehaviourStart`]) and of a team trial ([`TeamStart`]), and the checks that
//! the start areas hold the robots and objects ([`BehaviourStart::try_every_area`],
//! [`check_capacity`]).
//!
//! This module sits below the configuration: it takes the world's parameters
//! (`sim::WorldConfig`) and plain counts and areas, so that validating a configuration
//! can check its start layouts without knowing behaviours, post-evaluation or studies. It
//! never reads a file and never decides a score; the worlds it builds are exactly the
//! ones evaluations and trials start from (same seeds, same draws).

use evo::seed::{self, Purpose};
use rand::{RngExt, SeedableRng};
use sim::{Area, PlacementError, Role, World, WorldConfig};

use crate::team::Member;

/// Seed-derivation tag of post-evaluation trials.
pub(crate) const POSTEVAL_TAG: u64 = 10;
/// The robots of a dropper–collector pair in world order, as the study places them: the
/// collector in the nest (robot 0), the dropper in the source (robot 1) — the start
/// layout of the team `D1+C1` and of a coevolved pair.
pub const PAIR_STARTS: [(Role, Area); 2] =
    [(Role::Collector, Area::Nest), (Role::Dropper, Area::Source)];
/// Start worlds [`check_capacity`] builds at most (the first trials).
pub const CAPACITY_CHECK_TRIALS: usize = 32;

/// Where a behaviour's evaluation starts: its robots' candidate start areas (one drawn
/// per robot), its objects and where they start, and how many robots (clones) it has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BehaviourStart<'a> {
    /// The role of every robot.
    pub role: Role,
    /// Candidate start areas of each robot.
    pub robot_start: &'a [Area],
    /// Where the objects start.
    pub object_start: Area,
    /// Objects placed at the start.
    pub objects: usize,
    /// Robots per evaluation.
    pub robots: usize,
}

impl BehaviourStart<'_> {
    /// The start world for initial conditions `conditions_seed`, with sensor noise from
    /// `noise_seed`: each robot's start area drawn uniformly from its start areas (robot
    /// by robot), then the objects, then the robots, never overlapping.
    pub fn build_world(
        &self,
        cfg: &WorldConfig,
        conditions_seed: u64,
        noise_seed: u64,
    ) -> Result<World, PlacementError> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(conditions_seed);
        let mut world = World::new(cfg.clone(), noise_seed);
        let starts = self.robot_start;
        let areas: Vec<_> = (0..self.robots)
            .map(|_| starts[rng.random_range(0..starts.len())])
            .collect();
        world.place_objects(self.object_start, self.objects, &mut rng)?;
        for area in areas {
            world.place_robot(area, self.role, &mut rng)?;
        }
        Ok(world)
    }

    /// Checks that every start area alone holds the bodies: builds the start worlds of 8
    /// seeds with each area as the only candidate.
    pub fn try_every_area(&self, cfg: &WorldConfig) -> Result<(), PlacementError> {
        for area in self.robot_start {
            let one = BehaviourStart {
                robot_start: std::slice::from_ref(area),
                ..*self
            };
            for s in 0..8 {
                one.build_world(cfg, s, 0)?;
            }
        }
        Ok(())
    }
}

/// (role, start area) of each member, in world order.
pub fn member_starts(members: &[Member]) -> Vec<(Role, Area)> {
    members.iter().map(|m| (m.role, m.start)).collect()
}

/// Start conditions of a team trial.
pub struct TeamStart;

impl TeamStart {
    /// The start world of trial `trial` for robots `starts` (role, start area) in world
    /// order: `objects` objects in the source, then each robot at a random free pose in
    /// its area.
    pub fn build(
        cfg: &WorldConfig,
        objects: usize,
        starts: &[(Role, Area)],
        master: u64,
        trial: u64,
        noise_seed: u64,
    ) -> Result<World, PlacementError> {
        Self::build_counted(cfg, objects, starts, master, trial, noise_seed).map_err(|e| e.0)
    }

    /// [`TeamStart::build`]; a failure also says how many robots were already placed in
    /// the area that failed.
    fn build_counted(
        cfg: &WorldConfig,
        objects: usize,
        starts: &[(Role, Area)],
        master: u64,
        trial: u64,
        noise_seed: u64,
    ) -> Result<World, (PlacementError, usize)> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed::derive(
            master,
            Purpose::Conditions,
            &[POSTEVAL_TAG, trial],
        ));
        let mut w = World::new(cfg.clone(), noise_seed);
        w.place_objects(Area::Source, objects, &mut rng)
            .map_err(|e| (e, 0))?;
        for (i, &(role, area)) in starts.iter().enumerate() {
            if let Err(e) = w.place_robot(area, role, &mut rng) {
                let placed = starts[..i].iter().filter(|s| s.1 == area).count();
                return Err((e, placed));
            }
        }
        Ok(w)
    }
}

/// A team that does not fit its start areas.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{robots} robots{with} cannot start in the {area} (x {x0}–{x1} m, {width} m wide: {square_m:.2} m²): {reason}; use a smaller team, fewer objects or a wider arena (world.width)"
)]
pub struct CapacityError {
    /// The area that is too small.
    pub area: Area,
    /// Robots that start there.
    pub robots: usize,
    /// " and N objects" when objects start there too, else empty.
    pub with: String,
    /// Its extent along x, m.
    pub x0: f64,
    /// End along x, m.
    pub x1: f64,
    /// Its width, m.
    pub width: f64,
    /// Its surface, m².
    pub square_m: f64,
    /// Why.
    pub reason: String,
}

/// Checks that robots `starts` (with `objects` objects in the source) fit their start
/// areas: first that their bodies' footprints could be packed at all (densest packing of
/// discs), then by building the start worlds of the first `trials` trials (at most
/// [`CAPACITY_CHECK_TRIALS`]) exactly as post-evaluation does.
pub fn check_capacity(
    cfg: &WorldConfig,
    objects: usize,
    starts: &[(Role, Area)],
    trials: usize,
) -> Result<(), CapacityError> {
    let arena = cfg.arena();
    let rr = cfg.robot().radius;
    let ro = arena.object_radius;
    let error = |area: Area, reason: String| {
        let (x0, x1) = arena.x_range(area);
        let robots = starts.iter().filter(|s| s.1 == area).count();
        CapacityError {
            area,
            robots,
            with: if area == Area::Source && objects > 0 {
                format!(" and {objects} objects")
            } else {
                String::new()
            },
            x0,
            x1,
            width: arena.width,
            square_m: (x1 - x0) * arena.width,
            reason,
        }
    };
    for area in [Area::Nest, Area::Source] {
        let robots = starts.iter().filter(|s| s.1 == area).count();
        let objs = if area == Area::Source { objects } else { 0 };
        if robots == 0 {
            continue;
        }
        // Robot centres lie in the area, so their bodies reach up to a radius beyond it.
        let (x0, x1) = arena.x_range(area);
        let room = (x1 - x0 + rr) * arena.width;
        let footprint = std::f64::consts::PI * (robots as f64 * rr * rr + objs as f64 * ro * ro);
        let densest = std::f64::consts::PI / (2.0 * 3f64.sqrt());
        if footprint > densest * room {
            return Err(error(
                area,
                format!(
                    "their bodies cover {footprint:.2} m², more than even the densest packing fits ({:.2} m²)",
                    densest * room
                ),
            ));
        }
    }
    for t in 0..trials.min(CAPACITY_CHECK_TRIALS) {
        let Err((e, placed)) = TeamStart::build_counted(cfg, objects, starts, 0, t as u64, 0)
        else {
            continue;
        };
        return Err(match e {
            PlacementError::NoRoom {
                area, what: "robot", ..
            } => error(
                area,
                format!(
                    "random placement found no free spot for robot {} of {} there in {} tries (trial {t})",
                    placed + 1,
                    starts.iter().filter(|s| s.1 == area).count(),
                    sim::placement::MAX_ATTEMPTS
                ),
            ),
            PlacementError::NoRoom { area, .. } | PlacementError::TooSmall { area, .. } => {
                error(area, format!("{e} (trial {t})"))
            }
            PlacementError::Blocked { .. } => error(Area::Source, e.to_string()),
        });
    }
    Ok(())
}
