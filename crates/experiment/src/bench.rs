//! The benchmark workloads behind `atta bench`: simulator throughput on one thread.
//!
//! Episodes use random 21-8-2 controllers (genes uniform in [−0.5, 0.5], from a fixed
//! seed, one of 64 per episode in turn) in the study's setups: a generalist 240 s episode
//! with 7 objects in the source, and a 2-robot 300 s post-evaluation trial. Each case
//! reports wall time and the process's CPU time (user + system, from `getrusage`).
//!
//! `swarm` measures swarms instead: N generalists at constant density, the arena's width
//! growing with N, reported per robot-step.
//!
//! The workloads live here, below the binary, so that anything that links the library
//! (the CLI, a profiler harness, a test) runs the same episodes. This module measures and
//! returns figures; it never prints, parses flags or writes files (the CLI does).

use std::time::Instant;

use crate::post_eval::{self, Team, TeamRobot};
use crate::Setup;
use evo::seed::{self, Purpose};
use evo::{ea, Genome};
use serde_json::json;
use sim::{Area, Role};

/// Why a benchmark case could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The swarm arena (its width grows with the robots) is not a valid arena.
    #[error("--width-per-robot {width_per_robot} m gives an arena {width} m wide for {robots} robots: {source}")]
    Arena {
        width_per_robot: f64,
        width: f64,
        robots: usize,
        source: sim::ConfigError,
    },
    /// Objects or robots did not fit where they start.
    #[error("placing {what}: {source}")]
    Placement {
        what: String,
        source: sim::PlacementError,
    },
    /// The evaluator's thread pool could not be built.
    #[error("thread pool: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// A benchmark genome does not fit the controller.
    #[error(transparent)]
    Genome(#[from] evo::GenomeError),
    /// The timed evolution failed.
    #[error(transparent)]
    Run(#[from] crate::run::RunError),
}

/// Figures of one benchmark case.
pub struct Case {
    pub name: &'static str,
    pub episodes: usize,
    pub sim_seconds_per_episode: f64,
    pub steps_per_episode: u64,
    pub wall_s: f64,
    /// Process CPU time (user + system) spent in the case, s; `None` where the platform
    /// does not report it.
    pub cpu_s: Option<f64>,
}

impl Case {
    pub fn control_steps_per_s(&self) -> f64 {
        (self.episodes as u64 * self.steps_per_episode) as f64 / self.wall_s
    }
    pub fn realtime_factor(&self) -> f64 {
        self.episodes as f64 * self.sim_seconds_per_episode / self.wall_s
    }
    pub fn ms_per_episode(&self) -> f64 {
        1000.0 * self.wall_s / self.episodes as f64
    }
    pub fn json(&self) -> serde_json::Value {
        json!({
            "episodes": self.episodes,
            "realtime_factor": self.realtime_factor(),
            "control_steps_per_s": self.control_steps_per_s(),
            "ms_per_episode": self.ms_per_episode(),
            "wall_s": self.wall_s,
            "cpu_s": self.cpu_s,
            "realtime_factor_cpu": self.cpu_s.map(|c| self.episodes as f64 * self.sim_seconds_per_episode / c),
        })
    }
}

/// CPU time (user + system) this process has used so far, s.
#[cfg(unix)]
pub fn process_cpu_s() -> Option<f64> {
    // SAFETY: `getrusage` only writes the `rusage` struct we pass; all-zero bytes are a
    // valid value of that plain C struct.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return None;
    }
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some(s(u.ru_utime) + s(u.ru_stime))
}

/// CPU time of this process: not reported on this platform.
#[cfg(not(unix))]
pub fn process_cpu_s() -> Option<f64> {
    None
}

/// Wall and CPU clocks started together.
struct Clocks {
    wall: Instant,
    cpu: Option<f64>,
}

impl Clocks {
    fn start() -> Self {
        Clocks {
            cpu: process_cpu_s(),
            wall: Instant::now(),
        }
    }
    /// (wall s, CPU s) since the start.
    fn elapsed(&self) -> (f64, Option<f64>) {
        let wall = self.wall.elapsed().as_secs_f64();
        let cpu = match (self.cpu, process_cpu_s()) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        (wall, cpu)
    }
}

fn genomes(setup: &Setup, n: usize) -> Vec<Genome> {
    let mut rng = seed::rng(12345, Purpose::Init, &[]);
    let p = evo::EaParams {
        population: n,
        ..setup.ea.clone()
    };
    ea::initial_population(&p, setup.layout.genome_len(), &mut rng)
}

/// Whether a case goes on after `episodes` episodes: exactly `fixed` episodes when given,
/// else at least `min` and until `budget_s` seconds of wall time have passed.
fn more(episodes: usize, fixed: Option<usize>, min: usize, start: &Clocks, budget_s: f64) -> bool {
    match fixed {
        Some(n) => episodes < n,
        None => episodes < min || start.wall.elapsed().as_secs_f64() < budget_s,
    }
}

/// Runs the single-robot generalist case: exactly `fixed` episodes, or for about
/// `budget_s` seconds of wall time.
pub fn single(setup: &Setup, budget_s: f64, fixed: Option<usize>) -> Case {
    let b = setup.behaviour(Role::Generalist);
    let pool = genomes(setup, 64);
    let start = Clocks::start();
    let mut episodes = 0usize;
    let mut sink = 0.0;
    while more(episodes, fixed, 5, &start, budget_s) {
        let g = &pool[episodes % pool.len()];
        sink += b
            .evaluate(
                &setup.world,
                &setup.controller(),
                g,
                episodes as u64,
                episodes as u64 + 7,
            )
            .unwrap_or(0.0);
        episodes += 1;
    }
    std::hint::black_box(sink);
    let (wall_s, cpu_s) = start.elapsed();
    Case {
        name: "single_robot_240s",
        episodes,
        sim_seconds_per_episode: b.params.eval_time,
        steps_per_episode: b.steps(&setup.world),
        wall_s,
        cpu_s,
    }
}

/// Runs the 2-robot post-evaluation case: exactly `fixed` trials, or for about `budget_s`
/// seconds of wall time.
pub fn team(setup: &Setup, budget_s: f64, fixed: Option<usize>) -> Case {
    let pool = genomes(setup, 64);
    let start = Clocks::start();
    let mut episodes = 0usize;
    let mut sink = 0.0;
    while more(episodes, fixed, 3, &start, budget_s) {
        let g = &pool[episodes % pool.len()];
        let robot = |start| TeamRobot {
            role: Role::Generalist,
            start,
            genome: g.clone(),
        };
        let t = Team {
            name: format!("bench{episodes}"),
            robots: vec![robot(Area::Nest), robot(Area::Source)],
        };
        let objects = setup.config.posteval.objects;
        if let Ok(s) = post_eval::trial_score(setup, &t, objects, 99, episodes % 10) {
            sink += s.score;
        }
        episodes += 1;
    }
    std::hint::black_box(sink);
    let (wall_s, cpu_s) = start.elapsed();
    let t = setup.config.posteval.time;
    Case {
        name: "two_robots_300s",
        episodes,
        sim_seconds_per_episode: t,
        steps_per_episode: setup.world.steps_for(t),
        wall_s,
        cpu_s,
    }
}

/// Wall time of a full evolution run of `role` (the configured population × generations)
/// with `threads` threads, in a temporary folder that is removed afterwards.
pub fn evolution(setup: &Setup, role: Role, threads: usize) -> Result<f64, BenchError> {
    use crate::run::{evolve, Existing, RunSpec};
    let dir = std::env::temp_dir().join(format!("atta-bench-{}-{threads}", std::process::id()));
    let spec = RunSpec::new(role, 1, setup.config.study.seed);
    let fitness = crate::behaviour::BehaviourFitness::new(setup, role, spec.seed);
    let mut ev = evo::LocalEvaluator::new(fitness, threads)?;
    let start = Instant::now();
    let r = evolve(setup, &spec, &dir, &mut ev, Existing::Overwrite, &mut ());
    let wall = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    r?;
    Ok(wall)
}

/// How a swarm world grows with the number of robots N.
#[derive(Clone, Copy, Debug)]
pub struct Density {
    /// Arena width (along y) per robot, m.
    pub width_per_robot: f64,
    /// Objects per robot (rounded to the nearest whole number of objects).
    pub objects_per_robot: f64,
    /// Broad phase of the simulator.
    pub broad_phase: sim::BroadPhase,
}

/// Figures of one swarm size.
pub struct SwarmCase {
    pub robots: usize,
    pub objects: usize,
    pub width_m: f64,
    pub episodes: usize,
    pub sim_seconds_per_episode: f64,
    pub steps_per_episode: u64,
    /// Wall time of the episodes' control steps (world construction excluded), s.
    pub wall_s: f64,
    /// Process CPU time (user + system) of the same, s.
    pub cpu_s: Option<f64>,
    /// Wall time spent building the start worlds (random placement), s.
    pub build_s: f64,
}

impl SwarmCase {
    fn robot_steps(&self) -> f64 {
        (self.episodes as u64 * self.steps_per_episode) as f64 * self.robots as f64
    }
    /// Wall time per robot per control step (sensors, network, physics), µs.
    pub fn us_per_robot_step(&self) -> f64 {
        1e6 * self.wall_s / self.robot_steps()
    }
    /// CPU time per robot per control step, µs.
    pub fn cpu_us_per_robot_step(&self) -> Option<f64> {
        self.cpu_s.map(|c| 1e6 * c / self.robot_steps())
    }
    /// Simulated seconds of the whole swarm per wall-clock second.
    pub fn realtime_factor(&self) -> f64 {
        self.episodes as f64 * self.sim_seconds_per_episode / self.wall_s
    }
    pub fn json(&self) -> serde_json::Value {
        json!({
            "robots": self.robots,
            "objects": self.objects,
            "arena_width_m": self.width_m,
            "episodes": self.episodes,
            "sim_seconds_per_episode": self.sim_seconds_per_episode,
            "us_per_robot_step": self.us_per_robot_step(),
            "cpu_us_per_robot_step": self.cpu_us_per_robot_step(),
            "realtime_factor": self.realtime_factor(),
            "wall_s": self.wall_s,
            "cpu_s": self.cpu_s,
            "build_s": self.build_s,
        })
    }
}

/// The start world of a swarm of `robots` generalists: the configured arena made
/// `width_per_robot · robots` m wide, the robots alternately in the nest and in the
/// source, `objects_per_robot · robots` objects in the source, all placed at random from
/// `seed` with the usual placement rules.
pub fn swarm_world(
    setup: &Setup,
    robots: usize,
    density: Density,
    seed: u64,
) -> Result<sim::World, BenchError> {
    let width = density.width_per_robot * robots as f64;
    let w = &setup.world;
    let cfg = sim::WorldConfig::new(
        w.arena().clone().with_width(width),
        w.robot().clone(),
        w.sensors().clone(),
    )
    .map_err(|source| BenchError::Arena {
        width_per_robot: density.width_per_robot,
        width,
        robots,
        source,
    })?;
    let mut place = seed::rng(seed, Purpose::Init, &[robots as u64]);
    let mut world = sim::World::new(cfg, seed ^ robots as u64);
    world.set_broad_phase(density.broad_phase);
    let objects = (density.objects_per_robot * robots as f64).round() as usize;
    world
        .place_objects(sim::Area::Source, objects, &mut place)
        .map_err(|source| BenchError::Placement {
            what: format!("{objects} objects for {robots} robots (--objects-per-robot)"),
            source,
        })?;
    for i in 0..robots {
        let area = if i % 2 == 0 {
            sim::Area::Nest
        } else {
            sim::Area::Source
        };
        world
            .place_robot(area, Role::Generalist, &mut place)
            .map_err(|source| BenchError::Placement {
                what: format!("robot {} of {robots}", i + 1),
                source,
            })?;
    }
    Ok(world)
}

/// Runs swarm episodes of `robots` generalists with random controllers, each episode as
/// long as a post-evaluation trial: exactly `fixed` episodes, or at least one and for
/// about `budget_s` seconds of wall time. Only the control steps are timed.
pub fn swarm(
    setup: &Setup,
    robots: usize,
    density: Density,
    budget_s: f64,
    fixed: Option<usize>,
) -> Result<SwarmCase, BenchError> {
    let pool = genomes(setup, 64);
    let t = setup.config.posteval.time;
    let steps = setup.world.steps_for(t);
    let (mut wall_s, mut cpu_s, mut build_s) = (0.0, Some(0.0), 0.0);
    let mut episodes = 0usize;
    let mut objects = 0;
    let mut width_m = 0.0;
    let started = Instant::now();
    let mut sink = 0usize;
    loop {
        let go_on = match fixed {
            Some(n) => episodes < n,
            None => episodes < 1 || started.elapsed().as_secs_f64() < budget_s,
        };
        if !go_on {
            break;
        }
        let b = Instant::now();
        let mut world = swarm_world(setup, robots, density, episodes as u64)?;
        let mut nets = (0..robots)
            .map(|i| {
                setup
                    .controller()
                    .network(&pool[(episodes + i) % pool.len()])
            })
            .collect::<Result<Vec<_>, _>>()?;
        build_s += b.elapsed().as_secs_f64();
        objects = world.objects().len();
        width_m = world.config().arena().width;
        let clocks = Clocks::start();
        crate::episode::run(&mut world, &mut nets, steps, &mut |_, _| {});
        let (w, c) = clocks.elapsed();
        wall_s += w;
        cpu_s = cpu_s.zip(c).map(|(a, b)| a + b);
        sink += world.count_in(sim::Area::Nest);
        episodes += 1;
    }
    std::hint::black_box(sink);
    Ok(SwarmCase {
        robots,
        objects,
        width_m,
        episodes,
        sim_seconds_per_episode: t,
        steps_per_episode: steps,
        wall_s,
        cpu_s,
        build_s,
    })
}
