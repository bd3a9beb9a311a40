//! `atta`: the command line. Parses arguments and dispatches to one module per subcommand
//! (`cmd/`); the work is done by the `sim`, `evo` and `experiment` crates.

#[macro_use]
mod out;
mod cluster;
mod cmd;
mod interrupt;
mod progress;
mod provenance;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// Fast, deterministic evolutionary swarm-robotics foraging studies.
#[derive(Parser)]
#[command(name = "atta", version = provenance::VERSION, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evolve controllers for one behaviour (one run) into a run folder.
    Evolve(cmd::evolve::Args),
    /// Evaluate a genome file in its behaviour's single-robot setup over fresh trials.
    Evaluate(cmd::evaluate::Args),
    /// Run the whole study: evolve every behaviour K times, post-evaluate teams, write
    /// summary tables and figures.
    Reproduce(cmd::reproduce::Args),
    /// Run the whole study for every cell of a grid of configuration values
    /// (`--set KEY=V1,V2,...`), one study folder per cell, plus a table and a figure.
    Sweep(cmd::sweep::Args),
    /// Team performance against evaluation budget (generalists get the whole budget,
    /// droppers and collectors F and 1 − F of it); tests on team means, figures.
    Budget(cmd::budget::Args),
    /// Post-evaluate the teams of a study whose runs are finished (and redo its summary
    /// and figures).
    Posteval(cmd::posteval::Args),
    /// Re-simulate an evaluation or a post-evaluation trial and write a self-contained
    /// HTML player (plus the trajectory as CSV next to it), a GIF or an MP4 video.
    Replay(cmd::replay::Args),
    /// Occupancy heatmap of a study team's robots over all its post-evaluation trials.
    Heatmap(cmd::heatmap::Args),
    /// Score any team built from a study's final genomes (G1x4, D2x3+C1x5, …) over
    /// post-evaluation trials: the trials as CSV, the mean.
    Team(cmd::team::Args),
    /// Score per robot against team size over a study's genomes: generalist teams GixN
    /// and specialist teams Dix(N/2)+Cix(N/2) of every run, in the study's arena and at
    /// constant density; a table, the tests and a figure.
    TeamSize(cmd::team_size::Args),
    /// Re-score a finished study's champions and teams at the other fidelity level
    /// (`model.fidelity`): transfer.csv, summary, figure.
    Transfer(cmd::transfer::Args),
    /// What each modelling choice does: per fidelity level and structural setting, the
    /// random genomes that score, the first generation that scores, the default study's
    /// transfer gaps and the cost per level (the page docs/fidelity.md).
    Fidelity(cmd::fidelity::Args),
    /// Print the complete default configuration as commented TOML.
    Config(cmd::config::Args),
    /// Measure simulator throughput (one thread; `--evolution` also times evaluation on
    /// two).
    Bench(cmd::bench::Args),
    /// Print shell completions (bash, zsh, fish, …) generated from this CLI.
    Completions(cmd::completions::Args),
    /// Write man pages (atta.1, atta-COMMAND.1) into a folder.
    Man(cmd::man::Args),
}

fn main() -> ExitCode {
    let started = std::time::SystemTime::now();
    let cli = Cli::parse();
    let args: Vec<String> = std::env::args().collect();
    interrupt::install(interrupt::resume_command(&args));
    let result = match cli.command {
        Command::Evolve(a) => cmd::evolve::run(a),
        Command::Evaluate(a) => cmd::evaluate::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Budget(a) => cmd::budget::run(a),
        Command::Posteval(a) => cmd::posteval::run(a),
        Command::Replay(a) => cmd::replay::run(a),
        Command::Heatmap(a) => cmd::heatmap::run(a),
        Command::Team(a) => cmd::team::run(a),
        Command::TeamSize(a) => cmd::team_size::run(a),
        Command::Transfer(a) => cmd::transfer::run(a),
        Command::Fidelity(a) => cmd::fidelity::run(a),
        Command::Config(a) => cmd::config::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Completions(a) => cmd::completions::run(a, Cli::command()),
        Command::Man(a) => cmd::man::run(a, Cli::command()),
    };
    match result {
        Ok(()) => {
            provenance::record(&args, started);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
