//! `atta completions SHELL`: shell completions generated from the CLI definition
//! (clap_complete), on stdout. Installing them is documented in the README.

use anyhow::Result;

/// Print shell completions for atta (install: see the README).
#[derive(clap::Args)]
pub struct Args {
    /// The shell: bash, zsh, fish, elvish or powershell.
    pub shell: clap_complete::Shell,
}

pub fn run(a: Args, mut cli: clap::Command) -> Result<()> {
    // Into memory first: written to stdout, a closed pipe or a full disk would panic in
    // clap_complete; `out!` ends cleanly instead.
    let mut text = Vec::new();
    clap_complete::generate(a.shell, &mut cli, "atta", &mut text);
    out!("{}", String::from_utf8_lossy(&text));
    Ok(())
}
