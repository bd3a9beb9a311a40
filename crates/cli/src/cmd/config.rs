//! `atta config`: print the complete default configuration.

use anyhow::Result;

/// Print the complete default configuration as commented TOML.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_: Args) -> Result<()> {
    out!("{}", experiment::DEFAULT_TOML);
    Ok(())
}
