//! `atta bench`: simulator throughput (the measurements are in `crate::bench`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use sim::Role;

use crate::bench;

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
}

pub fn run(a: Args) -> Result<()> {
    let setup = experiment::load_setup(a.config.as_deref())?;
    let episodes = a.episodes.map(|n| n as usize);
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
        println!("{}", serde_json::to_string_pretty(&obj).context("json")?);
    } else {
        println!(
            "case                 episodes  control steps/s  real-time factor  ms/episode  wall s   CPU s"
        );
        for c in &cases {
            let cpu = c.cpu_s.map_or("-".to_string(), |s| format!("{s:.3}"));
            println!(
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
            println!(
                "generalist run {}x{}: {one:.2} s on 1 thread, {two:.2} s on 2 threads, parallel efficiency {:.1} %",
                setup.ea.population,
                setup.ea.generations,
                100.0 * one / (2.0 * two)
            );
        }
    }
    Ok(())
}
