//! `atta bench`: simulator throughput (the workloads are in `experiment::bench`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use sim::Role;

use experiment::bench;

/// Measure simulator throughput on one thread.
#[derive(clap::Args)]
pub struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Wall-clock seconds to spend on each case.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Also time a full default generalist evolution run on 1 and on 2 threads.
    #[arg(long)]
    evolution: bool,
    /// Run exactly this many episodes of every case instead of a time budget.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: Option<u64>,
    /// Configuration file (default: the embedded defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Change a configuration key: `--set KEY=VALUE` (repeatable; one value each), e.g.
    /// `--set model.fidelity=dynamic` to measure the rigid-body level.
    #[arg(long, value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Measure swarms of these sizes instead (comma-separated robot counts, e.g.
    /// 1,2,10,100,1000): µs per robot-step and real-time factor at constant density.
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u64).range(1..=100_000))]
    robots: Vec<u64>,
    /// With --robots: arena width per robot, m (2.0 makes 2 robots the default 4 m arena).
    #[arg(long, default_value_t = 2.0, requires = "robots")]
    width_per_robot: f64,
    /// With --robots: objects in the source per robot (3.5: 7 for 2 robots).
    #[arg(long, default_value_t = 3.5, requires = "robots")]
    objects_per_robot: f64,
    /// With --robots: the simulator's broad phase.
    #[arg(long, value_enum, default_value_t = BroadPhaseArg::Auto, requires = "robots")]
    broad_phase: BroadPhaseArg,
}

/// The most `--seconds` a case may take (an hour).
const MAX_SECONDS: f64 = 3600.0;

/// `--broad-phase`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum BroadPhaseArg {
    /// The grid from a few dozen bodies on, all pairs below.
    Auto,
    /// Every pair of bodies.
    AllPairs,
    /// Always the grid.
    Grid,
}

pub fn run(a: Args) -> Result<()> {
    if !(a.seconds.is_finite() && a.seconds > 0.0 && a.seconds <= MAX_SECONDS) {
        anyhow::bail!(
            "--seconds {}: must be a number of seconds above 0 and at most {MAX_SECONDS}",
            a.seconds
        );
    }
    let mut setup = experiment::load_setup(a.config.as_deref())?;
    if !a.set.is_empty() {
        let grid = experiment::overrides::Grid::parse(&a.set)?;
        if let Some(axis) = grid.axes.iter().find(|x| x.values.len() != 1) {
            anyhow::bail!("--set {}: give one value", axis.key);
        }
        let cell = grid.cells().remove(0);
        setup = grid.setup(&setup.config, &cell)?;
    }
    let episodes = a.episodes.map(|n| n as usize);
    if !a.robots.is_empty() {
        return swarms(&a, &setup, episodes);
    }
    let cases = [
        bench::single(&setup, a.seconds, episodes),
        bench::team(&setup, a.seconds, episodes),
    ];
    let evo_times = if a.evolution {
        let two = bench::evolution(&setup, Role::Generalist, 2)?;
        let one = bench::evolution(&setup, Role::Generalist, 1)?;
        Some((one, two))
    } else {
        None
    };
    if a.json {
        let mut obj = cases[0].json();
        obj["two_robots_300s"] = cases[1].json();
        if let Some((one, two)) = evo_times {
            obj["generalist_run"] = serde_json::json!({
                "population": setup.ea.population,
                "generations": setup.ea.generations,
                "wall_s_1_thread": one,
                "wall_s_2_threads": two,
                "parallel_efficiency": one / (2.0 * two),
            });
        }
        outln!("{}", serde_json::to_string_pretty(&obj).context("json")?);
    } else {
        outln!(
            "case                 episodes  control steps/s  real-time factor  ms/episode  wall s   CPU s"
        );
        for c in &cases {
            let cpu = c.cpu_s.map_or("-".to_string(), |s| format!("{s:.3}"));
            outln!(
                "{:<20} {:>8}  {:>15.0}  {:>16.0}  {:>10.3}  {:>6.3}  {cpu:>6}",
                c.name,
                c.episodes,
                c.control_steps_per_s(),
                c.realtime_factor(),
                c.ms_per_episode(),
                c.wall_s,
            );
        }
        if let Some((one, two)) = evo_times {
            outln!(
                "generalist run {}x{}: {one:.2} s on 1 thread, {two:.2} s on 2 threads, parallel efficiency {:.1} %",
                setup.ea.population,
                setup.ea.generations,
                100.0 * one / (2.0 * two)
            );
        }
    }
    Ok(())
}

/// `--robots`: one line (or JSON object) per swarm size.
fn swarms(a: &Args, setup: &experiment::Setup, episodes: Option<usize>) -> Result<()> {
    for (flag, v) in [
        ("--width-per-robot", a.width_per_robot),
        ("--objects-per-robot", a.objects_per_robot),
    ] {
        if !(v.is_finite() && v >= 0.0) || (flag == "--width-per-robot" && v <= 0.0) {
            anyhow::bail!("{flag} must be a finite number > 0 (objects: ≥ 0), got {v}");
        }
    }
    let density = bench::Density {
        width_per_robot: a.width_per_robot,
        objects_per_robot: a.objects_per_robot,
        broad_phase: match a.broad_phase {
            BroadPhaseArg::Auto => sim::BroadPhase::Auto,
            BroadPhaseArg::AllPairs => sim::BroadPhase::AllPairs,
            BroadPhaseArg::Grid => sim::BroadPhase::Grid,
        },
    };
    // Weighted by robots (the work grows with N); hidden when stderr is not a terminal.
    let bar = indicatif::ProgressBar::new(a.robots.iter().sum());
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix:>16} [{bar:30.cyan/blue}] {msg} [{elapsed_precise}]",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix("bench swarms");
    let mut cases = Vec::new();
    for &n in &a.robots {
        bar.set_message(format!("{n} robots"));
        cases.push(bench::swarm(
            setup, n as usize, density, a.seconds, episodes,
        )?);
        bar.inc(n);
    }
    bar.finish_and_clear();
    let base = cases
        .iter()
        .find(|c| c.robots == 2)
        .map(|c| c.us_per_robot_step());
    if a.json {
        let list: Vec<_> = cases
            .iter()
            .map(|c| {
                let mut v = c.json();
                v["ratio_to_2_robots"] = base.map(|b| c.us_per_robot_step() / b).into();
                v
            })
            .collect();
        let obj = serde_json::json!({
            "width_per_robot_m": a.width_per_robot,
            "objects_per_robot": a.objects_per_robot,
            "swarms": list,
        });
        outln!("{}", serde_json::to_string_pretty(&obj).context("json")?);
    } else {
        outln!(
            "robots  objects  arena m        episodes  µs/robot-step  CPU µs/robot-step  real-time factor  ratio to N=2"
        );
        for c in &cases {
            let cpu = c
                .cpu_us_per_robot_step()
                .map_or("-".to_string(), |s| format!("{s:.3}"));
            let ratio = base.map_or("-".to_string(), |b| {
                format!("{:.2}", c.us_per_robot_step() / b)
            });
            outln!(
                "{:>6}  {:>7}  {:>13}  {:>8}  {:>13.3}  {cpu:>17}  {:>16.0}  {ratio:>12}",
                c.robots,
                c.objects,
                format!("{:.1} × {:.1}", setup.world.arena().length, c.width_m),
                c.episodes,
                c.us_per_robot_step(),
                c.realtime_factor(),
            );
        }
    }
    Ok(())
}
