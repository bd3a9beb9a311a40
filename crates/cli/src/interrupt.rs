//! SIGINT and SIGTERM: a clean stop. The file operation in flight is finished (new ones
//! are held back, see `experiment::files::stop_writes`), the progress bars are cleared,
//! the command to continue is printed, and the process exits with 130 (SIGINT) or 143
//! (SIGTERM). A study command that chose its own folder (no `--out`) adds it to that
//! command ([`use_out`]). What was written stays consistent: runs and studies resume from their last
//! checkpoint; files still being written piece by piece (a replay's page and trajectory)
//! are removed, the targets left as they were.

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// The command that continues the work, printed on a stop (set by [`install`], completed
/// by [`use_out`]).
static RESUME: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Installs the handler. `resume` is the command line that continues the work, if any
/// ([`resume_command`]).
pub fn install(resume: Option<String>) {
    if let Ok(mut r) = RESUME.lock() {
        *r = resume;
    }
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM]) else {
        return; // keep the default behaviour
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            experiment::files::stop_writes(std::time::Duration::from_secs(30));
            experiment::files::remove_open_temp_files();
            crate::progress::clear_all();
            let resume = RESUME.lock().ok().and_then(|r| r.clone());
            match resume {
                Some(cmd) => eprintln!("interrupted; continue with: {cmd}"),
                None => eprintln!("interrupted"),
            }
            std::process::exit(128 + sig);
        }
    });
}

/// Adds `--out DIR` to the command that continues the work, for a study command that
/// chose its folder itself (no `--out` given): resuming needs it.
pub fn use_out(dir: &std::path::Path) {
    if let Ok(mut r) = RESUME.lock() {
        if let Some(cmd) = r.as_mut() {
            // After `atta SUBCOMMAND`.
            let at = cmd.match_indices(' ').nth(1).map_or(cmd.len(), |(i, _)| i);
            cmd.insert_str(
                at,
                &format!(" --out {}", shell_quote(&dir.to_string_lossy())),
            );
        }
    }
}

/// The command line that continues an interrupted command: for `evolve`, `reproduce`,
/// `team-size`, `budget` and `sweep` the same arguments with `--resume` (and without
/// `--force`; a `--merge` is repeated as it is), for `posteval` the same arguments with
/// `--force` (its results may be half written); `None` for other commands.
pub fn resume_command(args: &[String]) -> Option<String> {
    let sub = args.get(1)?;
    let posteval = sub == "posteval";
    if !["evolve", "reproduce", "team-size", "budget", "sweep"].contains(&sub.as_str()) && !posteval
    {
        return None;
    }
    let mut out: Vec<String> = vec!["atta".into()];
    out.extend(
        args[1..]
            .iter()
            .filter(|a| posteval || a.as_str() != "--force")
            .map(|a| shell_quote(a)),
    );
    let has = |flag: &str| args.iter().any(|a| a == flag);
    if posteval {
        if !has("--force") {
            out.push("--force".into());
        }
    } else if !has("--resume") && !has("--merge") {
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
        let post: Vec<String> = ["atta", "posteval", "--study", "s"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            resume_command(&post).unwrap(),
            "atta posteval --study s --force"
        );
        let merge: Vec<String> = ["atta", "sweep", "--set", "a=1,2", "--out", "o", "--merge"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            resume_command(&merge).unwrap(),
            "atta sweep --set a=1,2 --out o --merge"
        );
    }
}
