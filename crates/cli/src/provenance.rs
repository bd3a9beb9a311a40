//! Provenance: which atta wrote a folder, how and when. Every study or run folder a
//! command finishes gets one JSON line appended to its `provenance.jsonl`: atta's version,
//! commit and build features, the command line, start and end time (UTC) and the host.
//! These are the only volatile bytes of a study folder besides `timing.csv`: results files
//! stay byte-identical across machines and reruns, and comparisons of folders leave these
//! two files out (docs/folders.md).
//!
//! Never fails a command: a folder that cannot take the line gets a warning on stderr.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::SystemTime;

/// `atta --version`: version, commit, build features.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("ATTA_COMMIT"),
    ", features: ",
    env!("ATTA_FEATURES"),
    ")"
);

/// The provenance file of a folder.
pub const FILE: &str = "provenance.jsonl";

static FOLDERS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Marks `dir` as a folder this command writes: it gets its provenance line when the
/// command succeeds.
pub fn folder(dir: &Path) {
    if let Ok(mut f) = FOLDERS.lock() {
        if !f.iter().any(|d| d == dir) {
            f.push(dir.to_path_buf());
        }
    }
}

/// "2026-12-22T01:02:03Z" of `t`.
pub fn utc(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The provenance line of a command that ran `args` from `started` until now.
pub fn line(args: &[String], started: SystemTime) -> String {
    let v = serde_json::json!({
        "atta": env!("CARGO_PKG_VERSION"),
        "commit": env!("ATTA_COMMIT"),
        "features": env!("ATTA_FEATURES"),
        "command": args,
        "started": utc(started),
        "finished": utc(SystemTime::now()),
        "host": experiment::files::host_name(),
    });
    format!("{v}\n")
}

/// Appends the provenance line of this command to every folder it marked (those that
/// exist).
pub fn record(args: &[String], started: SystemTime) {
    let folders = FOLDERS.lock().map(|f| f.clone()).unwrap_or_default();
    let text = line(args, started);
    for dir in folders.iter().filter(|d| d.is_dir()) {
        let path = dir.join(FILE);
        let r = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .and_then(|mut f| f.write_all(text.as_bytes()));
        if let Err(e) = r {
            eprintln!("warning: cannot write {}: {e}", path.display());
        }
    }
}

/// "20261222-010203" of `t`: [`utc`] without its separators, for default study folder
/// names.
pub fn stamp(t: SystemTime) -> String {
    utc(t)
        .chars()
        .filter(|c| !matches!(c, '-' | ':' | 'Z'))
        .map(|c| if c == 'T' { '-' } else { c })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn utc_dates_match_the_calendar() {
        let at = |s: u64| utc(SystemTime::UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day) 12:34:56 UTC = 951827696.
        assert_eq!(at(951_827_696), "2000-02-29T12:34:56Z");
        // 2026-12-22 00:00:00 UTC = 1797897600.
        assert_eq!(at(1_797_897_600), "2026-12-22T00:00:00Z");
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(951_827_696);
        assert_eq!(stamp(t), "20000229-123456");
    }

    #[test]
    fn a_line_is_one_json_object_naming_the_build_and_the_command() {
        let l = line(&["atta".into(), "reproduce".into()], SystemTime::now());
        assert!(l.ends_with('\n') && l.matches('\n').count() == 1);
        let v: serde_json::Value = serde_json::from_str(&l).unwrap();
        assert_eq!(v["atta"], env!("CARGO_PKG_VERSION"));
        assert_eq!(v["commit"], env!("ATTA_COMMIT"));
        assert_eq!(v["command"][1], "reproduce");
        assert!(v["started"].as_str().unwrap().ends_with('Z'));
        assert!(VERSION.contains(env!("ATTA_COMMIT")) && VERSION.contains("features: "));
    }
}
