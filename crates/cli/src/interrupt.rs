//! SIGINT and SIGTERM: a clean stop. The file operation in flight is finished (new ones
//! are held back, see `experiment::files::stop_writes`), the progress bars are cleared,
//! the command to continue is printed, and the process exits with 130 (SIGINT) or 143
//! (SIGTERM). What was written stays consistent: runs and studies resume from their last
//! checkpoint; files still being written piece by piece (a replay's page and trajectory)
//! are removed, the targets left as they were.

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Installs the handler. `resume` is the command line that continues the work (for
/// `evolve`, `reproduce` and `team-size`), if any.
pub fn install(resume: Option<String>) {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM]) else {
        return; // keep the default behaviour
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            experiment::files::stop_writes(std::time::Duration::from_secs(30));
            experiment::files::remove_open_temp_files();
            crate::progress::clear_all();
            match &resume {
                Some(cmd) => eprintln!("interrupted; continue with: {cmd}"),
                None => eprintln!("interrupted"),
            }
            std::process::exit(128 + sig);
        }
    });
}

/// The command line that continues an interrupted `evolve`, `reproduce` or `team-size`: the same
/// arguments with `--resume` (and without `--force`); `None` for other commands.
pub fn resume_command(args: &[String]) -> Option<String> {
    let sub = args.get(1)?;
    if !["evolve", "reproduce", "team-size"].contains(&sub.as_str()) {
        return None;
    }
    let mut out: Vec<String> = vec!["atta".into()];
    out.extend(
        args[1..]
            .iter()
            .filter(|a| a.as_str() != "--force")
            .map(|a| shell_quote(a)),
    );
    if !args.iter().any(|a| a == "--resume") {
        out.push("--resume".into());
    }
    Some(out.join(" "))
}

/// `a` quoted for a POSIX shell when it needs to be.
fn shell_quote(a: &str) -> String {
    if !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_command_repeats_the_arguments_with_resume_and_without_force() {
        let args: Vec<String> = ["atta", "evolve", "--out", "my run", "--force"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            resume_command(&args).unwrap(),
            "atta evolve --out 'my run' --resume"
        );
        let again: Vec<String> = ["atta", "reproduce", "--out", "s", "--resume"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            resume_command(&again).unwrap(),
            "atta reproduce --out s --resume"
        );
        let sizes: Vec<String> = ["atta", "team-size", "--study", "s", "--out", "t", "--force"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            resume_command(&sizes).unwrap(),
            "atta team-size --study s --out t --resume"
        );
        assert!(resume_command(&["atta".into(), "replay".into()]).is_none());
    }
}
