//! `atta man --out DIR`: man pages generated from the CLI definition (clap_mangen):
//! `atta.1` and one `atta-COMMAND.1` per subcommand, written atomically into DIR.

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Write man pages (atta.1, atta-COMMAND.1) into a folder (install: see the README).
#[derive(clap::Args)]
pub struct Args {
    /// Folder for the pages, e.g. ~/.local/share/man/man1 (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

fn page(cmd: clap::Command) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut buf)
        .context("cannot render a man page")?;
    Ok(buf)
}

pub fn run(a: Args, cli: clap::Command) -> Result<()> {
    experiment::files::ensure_dir(&a.out)?;
    let mut cli = cli;
    cli.build();
    let mut written = vec!["atta.1".to_string()];
    experiment::files::write_atomic(&a.out.join("atta.1"), &page(cli.clone())?)?;
    for sub in cli.get_subcommands().filter(|s| s.get_name() != "help") {
        let name = format!("atta-{}", sub.get_name());
        let sub = sub.clone().name(name.clone());
        experiment::files::write_atomic(&a.out.join(format!("{name}.1")), &page(sub)?)?;
        written.push(format!("{name}.1"));
    }
    outln!("wrote {} man pages into {}", written.len(), a.out.display());
    Ok(())
}
