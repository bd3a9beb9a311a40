//! `atta bench`: simulator throughput on one thread.
//!
//! Episodes use random 21-8-2 controllers (genes uniform in [−0.5, 0.5], from a fixed
//! seed, one of 64 per episode in turn) in the study's setups: a generalist 240 s episode
//! with 7 objects in the source, and a 2-robot 300 s post-evaluation trial. Each case
//! reports wall time and the process's CPU time (user + system, from `getrusage`).

use std::time::Instant;

use evo::seed::{self, Purpose};
use evo::{ea, Genome};
use experiment::post_eval::{self, Team};
use experiment::Setup;
use serde_json::json;
use sim::Role;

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
                setup.layout,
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
        let t = Team {
            name: format!("bench{episodes}"),
            nest: (Role::Generalist, g.clone()),
            source: (Role::Generalist, g.clone()),
        };
        if let Ok((s, _)) = post_eval::run_trial(setup, &t, 99, episodes % 10, &mut |_, _| {}) {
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
pub fn evolution(setup: &Setup, role: Role, threads: usize) -> anyhow::Result<f64> {
    use experiment::run::{evolve, Existing, RunSpec};
    let dir = std::env::temp_dir().join(format!("atta-bench-{}-{threads}", std::process::id()));
    let spec = RunSpec {
        role,
        run: 1,
        seed: setup.config.study.seed,
    };
    let fitness = experiment::behaviour::BehaviourFitness::new(setup, role, spec.seed);
    let mut ev = evo::LocalEvaluator::new(fitness, threads)?;
    let start = Instant::now();
    let r = evolve(setup, &spec, &dir, &mut ev, Existing::Overwrite, &mut ());
    let wall = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    r?;
    Ok(wall)
}
