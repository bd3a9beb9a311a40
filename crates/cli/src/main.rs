//! `atta`: the command line. Parses arguments, reports progress and errors; the work is
//! done by the `sim`, `evo` and `experiment` crates.

mod bench;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

/// Fast, deterministic evolutionary swarm-robotics foraging studies.
#[derive(Parser)]
#[command(name = "atta", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the complete default configuration as commented TOML.
    Config,
    /// Measure simulator throughput on one thread.
    Bench {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Wall-clock seconds to spend on each case.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Run exactly this many episodes per case instead of a time budget.
        #[arg(long)]
        episodes: Option<usize>,
        /// Configuration file (default: the embedded SPEC defaults).
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Config => {
            print!("{}", experiment::DEFAULT_TOML);
            Ok(())
        }
        Command::Bench {
            json,
            seconds,
            episodes,
            config,
        } => {
            let setup = experiment::load_setup(config.as_deref())?;
            let cases = [
                bench::single(&setup, seconds, episodes),
                bench::team(&setup, seconds, episodes.map(|n| n.div_ceil(3))),
            ];
            if json {
                let mut obj = cases[0].json();
                obj["two_robots_300s"] = cases[1].json();
                println!("{}", serde_json::to_string_pretty(&obj).context("json")?);
            } else {
                println!(
                    "case                 episodes  control steps/s  real-time factor  ms/episode"
                );
                for c in &cases {
                    println!(
                        "{:<20} {:>8}  {:>15.0}  {:>16.0}  {:>10.3}",
                        c.name,
                        c.episodes,
                        c.control_steps_per_s(),
                        c.realtime_factor(),
                        c.ms_per_episode()
                    );
                }
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
