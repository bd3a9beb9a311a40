//! `atta team-size` on a tiny study: the teams' trials are `atta team`'s (same rows, start
//! poses and scores, in both arenas), the table and figure are written, the folder is
//! the same on one and two threads and after a kill and `--resume`, and bad input is
//! refused before anything is written.

use std::path::Path;

use crate::common::*;

/// A tiny 2-run study (post-evaluation: 3 trials of 20 s) in `dir/study`.
fn tiny_study(dir: &Path) -> std::path::PathBuf {
    let cfg = config_file(dir, "tiny.toml", &tiny_config(2, 20.0));
    let out = dir.join("study");
    reproduce_tiny(&cfg, &out, "4", &[]);
    out
}

fn team_size<'a>(study: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["team-size", "--study", s(study), "--out", s(out)];
    args.extend_from_slice(extra);
    args
}

/// 64-bit FNV-1a, the hash of atta's seals (`experiment::files::Seal`).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100000001b3)
    })
}

/// Rows of a CSV file (header first).
fn rows(p: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn team_size_scores_the_teams_of_atta_team_in_both_arenas_on_any_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let study = tiny_study(d.path());
    let one = d.path().join("one");
    let stdout = ok(&team_size(
        &study,
        &one,
        &["--sizes", "4,2", "--threads", "1"],
    ));
    assert!(
        stdout.contains("team-size study of 2 sizes in 2 arena(s) done"),
        "{stdout}"
    );
    for f in [
        "team_size.json",
        "team_size.csv",
        "team_size.md",
        "team_size.svg",
        "team_size.png",
    ] {
        assert!(one.join(f).is_file(), "{f} missing");
    }
    let csv = rows(&one.join("team_size.csv"));
    assert_eq!(
        csv[0].join(","),
        "arena,size,kind,run,team,objects,trials,score,score_per_robot"
    );
    // 2 arenas x 2 sizes x 2 runs x 2 kinds, arenas outer, sizes increasing.
    assert_eq!(csv.len(), 1 + 16);
    let keys: Vec<String> = csv[1..]
        .iter()
        .map(|r| format!("{} {} {} {} {} {}", r[0], r[1], r[2], r[3], r[4], r[5]))
        .collect();
    assert_eq!(
        keys[..4],
        [
            "fixed 2 generalist 1 G1 7",
            "fixed 2 in-order 1 D1+C1 7",
            "fixed 2 generalist 2 G2 7",
            "fixed 2 in-order 2 D2+C2 7",
        ]
    );
    assert_eq!(keys[4], "fixed 4 generalist 1 G1x4 7");
    assert_eq!(keys[13], "density 4 in-order 1 D1x2+C1x2 14");
    for r in &csv[1..] {
        let (size, score, per): (f64, f64, f64) = (
            r[1].parse().unwrap(),
            r[7].parse().unwrap(),
            r[8].parse().unwrap(),
        );
        assert_eq!(r[6], "3", "the study's trials");
        assert_eq!(per, score / size, "{r:?}");
    }

    // Each cell holds both teams' trials exactly as `atta team` scores them (start poses
    // included): in the fixed arena, and in the density arena through `--set`.
    let cases: [(&str, &str, &[&str]); 3] = [
        ("fixed-n4-run1.csv", "G1x4", &[]),
        ("fixed-n2-run2.csv", "D2+C2", &[]),
        (
            "density-n4-run2.csv",
            "D2x2+C2x2",
            &[
                "--objects",
                "14",
                "--set",
                "world.width=8.0",
                "--set",
                "world.lights=[[-0.1,1.0],[-0.1,4.0],[-0.1,7.0]]",
            ],
        ),
    ];
    for (cell, team, extra) in cases {
        let file = d.path().join(format!("{team}.csv"));
        let mut args = vec![
            "team",
            "--study",
            s(&study),
            "--team",
            team,
            "--out",
            s(&file),
        ];
        args.extend_from_slice(extra);
        let printed = ok(&args);
        let theirs = rows(&file);
        let cell_rows = rows(&one.join("cells").join(cell));
        assert_eq!(cell_rows[0], theirs[0], "header");
        let mine: Vec<&Vec<String>> = cell_rows.iter().filter(|r| r[0] == team).collect();
        assert_eq!(mine.len(), 3, "{cell}: three trials of {team}");
        assert_eq!(
            mine,
            theirs[1..].iter().collect::<Vec<_>>(),
            "{cell} vs atta team"
        );
        // The team's score in team_size.csv is the mean `atta team` prints.
        let (arena, size) = (
            cell.split('-').next().unwrap(),
            &cell.split('-').nth(1).unwrap()[1..],
        );
        let row = csv[1..]
            .iter()
            .find(|r| r[0] == arena && r[1] == size && r[4] == team)
            .unwrap();
        assert!(
            printed.contains(&format!("mean {} objects", row[7])),
            "{printed} vs {row:?}"
        );
    }

    // The fixed arena's pairs are the study's own teams: their trials are the study's.
    let study_rows = rows(&study.join("posteval/scores.csv"));
    let cell_rows = rows(&one.join("cells/fixed-n2-run1.csv"));
    for team in ["G1", "D1+C1"] {
        let a: Vec<&Vec<String>> = study_rows.iter().filter(|r| r[0] == team).collect();
        let b: Vec<&Vec<String>> = cell_rows.iter().filter(|r| r[0] == team).collect();
        assert_eq!(a, b, "{team}");
    }

    let md = std::fs::read_to_string(one.join("team_size.md")).unwrap();
    assert!(
        md.contains("| arena | N | objects |") && md.contains("| p Holm | A12 |"),
        "{md}"
    );
    assert!(md.contains("| density | 4 | 14 |"), "{md}");
    let svg = std::fs::read_to_string(one.join("team_size.svg")).unwrap();
    assert!(svg.contains("G, density arena") && svg.contains("D+C, fixed arena"));

    let two = d.path().join("two");
    ok(&team_size(
        &study,
        &two,
        &["--sizes", "2,4", "--threads", "2"],
    ));
    assert_same_tree(&one, &two, &[]);
}

#[test]
fn a_killed_team_size_study_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let study = tiny_study(d.path());
    let whole = d.path().join("whole");
    ok(&team_size(
        &study,
        &whole,
        &["--sizes", "2,4", "--arena", "fixed"],
    ));

    // Killed before its 12th file operation (like kill -9: no clean-up), then resumed:
    // the flags not given again are the folder's.
    let killed = d.path().join("killed");
    let o = atta()
        .args(team_size(
            &study,
            &killed,
            &["--sizes", "2,4", "--arena", "fixed"],
        ))
        .env("ATTA_FAILPOINT", "12")
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(86),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        killed.join("team_size.json").is_file(),
        "killed after the start"
    );
    let cells = std::fs::read_dir(killed.join("cells")).unwrap().count();
    assert!(cells < 4, "killed before every cell was written ({cells})");
    ok(&team_size(&study, &killed, &["--resume"]));
    assert_same_tree(&whole, &killed, &[]);

    // Killed at other points (before the manifest, between cells, while writing the
    // tables), resumed with the same flags: the same files each time.
    for point in [2, 5, 20, 28, 36, 48] {
        let dir = d.path().join(format!("killed-{point}"));
        let args = team_size(&study, &dir, &["--sizes", "2,4", "--arena", "fixed"]);
        let o = atta()
            .args(&args)
            .env("ATTA_FAILPOINT", point.to_string())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(86), "point {point} is reached");
        let mut again = args.clone();
        again.push("--resume");
        ok(&again);
        assert_same_tree(&whole, &dir, &[]);
    }

    // A lost cell and a lost table are scored and written again, the rest is read back.
    std::fs::remove_file(killed.join("cells/fixed-n4-run2.csv")).unwrap();
    std::fs::remove_file(killed.join("team_size.md")).unwrap();
    ok(&team_size(&study, &killed, &["--resume", "--sizes", "2,4"]));
    assert_same_tree(&whole, &killed, &[]);

    // An edited cell is not what its seal committed: scored again.
    let bad = "team,trial,score\nG1,0,1\n";
    std::fs::write(killed.join("cells/fixed-n2-run1.csv"), bad).unwrap();
    ok(&team_size(&study, &killed, &["--resume"]));
    assert_same_tree(&whole, &killed, &[]);
    // A sealed cell that is not what the folder's teams and trials give is refused by name.
    std::fs::write(killed.join("cells/fixed-n2-run1.csv"), bad).unwrap();
    let seal = format!(
        "{{\n  \"scores_csv\": {{\n    \"bytes\": {},\n    \"fnv1a\": \"{:016x}\"\n  }}\n}}\n",
        bad.len(),
        fnv1a(bad.as_bytes())
    );
    std::fs::write(killed.join("cells/fixed-n2-run1.json"), seal).unwrap();
    let e = fails(&team_size(&study, &killed, &["--resume"]));
    assert!(
        e.contains("fixed-n2-run1.csv") && e.contains("delete it to score the cell again"),
        "{e}"
    );
}

#[test]
fn team_size_refuses_bad_sizes_used_folders_and_contradicting_resumes() {
    let d = tempfile::tempdir().unwrap();
    let study = tiny_study(d.path());
    let out = d.path().join("out");

    // Bad sizes, before anything is written.
    for (sizes, want) in [
        ("3", "--sizes 3: team sizes must be even"),
        ("2,0", "--sizes 0: a team needs at least 2 robots"),
        ("2,x", "invalid value 'x' for '--sizes"),
        (
            "2,64",
            "--sizes 64: the team G1x64 does not fit in the fixed arena: 32 robots and 7 objects cannot start in the source",
        ),
    ] {
        let e = fails(&team_size(&study, &out, &["--sizes", sizes]));
        assert!(e.contains(want), "{sizes}: {e}");
        assert!(!out.exists(), "{sizes}: nothing written");
    }

    ok(&team_size(
        &study,
        &out,
        &["--sizes", "2,4", "--arena", "fixed"],
    ));
    let before = tree(&out, &[]);
    // An existing folder: refused without --resume or --force, untouched.
    let e = fails(&team_size(
        &study,
        &out,
        &["--sizes", "2,4", "--arena", "fixed"],
    ));
    assert!(
        e.contains("pass --resume to continue it or --force to replace it"),
        "{e}"
    );
    // A resume contradicting the folder: both values named.
    let e = fails(&team_size(&study, &out, &["--resume", "--sizes", "2,4,8"]));
    assert!(
        e.contains("--sizes 2,4,8 but the folder has sizes 2,4"),
        "{e}"
    );
    let e = fails(&team_size(
        &study,
        &out,
        &["--resume", "--arena", "both", "--trials", "2"],
    ));
    assert!(
        e.contains("--arena fixed,density but the folder has arenas fixed")
            && e.contains("--trials 2 but the folder has 3 trials"),
        "{e}"
    );
    let other = d.path().join("other");
    let cfg = config_file(d.path(), "other.toml", &tiny_config(2, 20.0));
    reproduce_tiny(&cfg, &other, "5", &[]);
    let e = fails(&team_size(&other, &out, &["--resume"]));
    assert!(
        e.contains("is not the study the folder was made from"),
        "{e}"
    );
    // A folder another process writes is refused, naming the holder.
    {
        let _held = experiment::files::FolderLock::acquire(&out).unwrap();
        let e = fails(&team_size(&study, &out, &["--resume"]));
        assert!(
            e.contains("in use by another atta process")
                && e.contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
    }
    assert_eq!(tree(&out, &[]), before, "refusals change nothing");

    // --force replaces a team-size folder, and only such a folder.
    ok(&team_size(
        &study,
        &out,
        &["--sizes", "2", "--arena", "fixed", "--force"],
    ));
    assert_eq!(rows(&out.join("team_size.csv")).len(), 1 + 4);
    let e = fails(&team_size(&study, &study, &["--force"]));
    assert!(
        e.contains("refusing to delete") || e.contains("not an atta"),
        "{e}"
    );
    assert!(study.join("study.json").is_file(), "the study is untouched");
    let e = fails(&team_size(&study, &other, &["--sizes", "2"]));
    assert!(e.contains("is not empty"), "{e}");
}
