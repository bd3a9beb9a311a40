//! SIGINT and SIGTERM stop `evolve` cleanly: exit 130/143, the command to continue is
//! printed, and that command finishes the run exactly as an uninterrupted one. A replay
//! stopped while it writes its files leaves none behind.

use crate::common::*;

use std::path::Path;

fn interrupt(out: &Path, signal: &str) -> (i32, String) {
    let child = atta()
        .args([
            "evolve",
            "--behaviour",
            "dropper",
            "--seed",
            "4",
            "--population",
            "8",
            "--generations",
            "400",
            "--threads",
            "1",
            "--out",
            s(out),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let first = out.join("checkpoint.json");
    for _ in 0..20_000 {
        if first.exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let sent = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = child.wait_with_output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn sigint_and_sigterm_stop_cleanly_and_say_how_to_continue() {
    let d = tempfile::tempdir().unwrap();
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let out = d.path().join(format!("run{signal}"));
        let (status, err) = interrupt(&out, signal);
        assert_eq!(status, code, "{signal}: {err}");
        let cmd = err
            .lines()
            .find_map(|l| l.strip_prefix("interrupted; continue with: "))
            .unwrap_or_else(|| panic!("no resume hint: {err}"));
        assert!(
            cmd.starts_with("atta evolve ") && cmd.ends_with(" --resume"),
            "{cmd}"
        );
        assert!(!out.join("summary.json").exists());
        let done = std::fs::read_to_string(out.join("generations.csv"))
            .unwrap()
            .lines()
            .count()
            - 1;
        assert!(done < 400, "{signal}: the run was not interrupted");
        // No temporary file is left by the interrupted write.
        let leftovers: Vec<_> = tree(&out, &[])
            .into_keys()
            .filter(|k| k.to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        // The printed command, shortened to 12 generations, continues the run.
        let mut args: Vec<&str> = cmd.split(' ').skip(1).collect();
        let g = args.iter().position(|a| *a == "--generations").unwrap();
        let shorter = done.max(12).to_string();
        args[g + 1] = &shorter;
        ok(&args);
        let clean = d.path().join(format!("clean{signal}"));
        ok(&[
            "evolve",
            "--behaviour",
            "dropper",
            "--seed",
            "4",
            "--population",
            "8",
            "--generations",
            &shorter,
            "--threads",
            "1",
            "--out",
            s(&clean),
        ]);
        assert_same_tree(&out, &clean, &["timing.csv"]);
    }
}

#[test]
fn a_replay_stopped_while_it_writes_leaves_no_file_behind() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(1, 20.0));
    let study = d.path().join("study");
    reproduce_tiny(&cfg, &study, "3", &[]);
    let out = d.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let page = out.join("swarm.html");
    // 200 robots for 300 s in a wide arena: seconds of writing while it runs.
    let child = atta()
        .args([
            "replay",
            "--study",
            s(&study),
            "--team",
            "G1x200",
            "--trial",
            "0",
            "--set",
            "world.width=400",
            "--set",
            "posteval.time=300",
            "--out",
            s(&page),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let temp = out.join(".swarm.html.tmp");
    for _ in 0..60_000 {
        if std::fs::metadata(&temp).is_ok_and(|m| m.len() > 0) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert!(temp.exists(), "the replay did not start writing");
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{left:?}");
}
