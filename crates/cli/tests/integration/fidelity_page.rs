//! `atta fidelity` end to end on tiny settings: the folder's tables say what the page
//! says, one and two threads give the same bytes (apart from the cost, a measurement), a
//! stopped run resumes to the same bytes, and a used folder is refused untouched.

use crate::common::*;
use std::path::Path;

/// Short episodes so the dynamic level stays quick.
const CFG: &str = "[generalist]\neval_time = 12.0\n\n[dropper]\neval_time = 8.0\n\n[collector]\neval_time = 8.0\n";

fn fidelity(cfg: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["fidelity", "--config", s(cfg), "--quick", "--out", s(out)];
    args.extend_from_slice(extra);
    ok(&args)
}

/// The files that must not depend on threads or resumption.
const MEASURED: [&str; 3] = ["cost.csv", "timing.csv", "fidelity.md"];

fn deterministic(dir: &Path) -> std::collections::BTreeMap<std::path::PathBuf, Vec<u8>> {
    let mut t = tree(dir, &MEASURED);
    t.retain(|p, _| !p.to_string_lossy().ends_with(".cost.json"));
    t
}

/// The page between its first table and the cost section (the command line and the
/// cost are not the same for every run).
fn page_body(dir: &Path) -> String {
    let page = std::fs::read_to_string(dir.join("fidelity.md")).unwrap();
    let a = page.find("## Random genomes").unwrap();
    let b = page.find("## Cost per level").unwrap();
    page[a..b].to_string()
}

#[test]
fn the_tables_and_the_page_agree_and_do_not_depend_on_threads_or_resumption() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "c.toml", CFG);
    let (one, two, resumed) = (
        d.path().join("one"),
        d.path().join("two"),
        d.path().join("r"),
    );
    let md = d.path().join("page.md");
    fidelity(&cfg, &one, &["--threads", "1", "--markdown", s(&md)]);
    fidelity(&cfg, &two, &["--threads", "2"]);
    assert_eq!(deterministic(&one), deterministic(&two));
    assert_eq!(page_body(&one), page_body(&two));
    assert_eq!(
        std::fs::read(&md).unwrap(),
        std::fs::read(one.join("fidelity.md")).unwrap()
    );

    // random.csv: 7 kinematic cells (default + 6 settings) and 4 dynamic ones (default +
    // the 3 shared rules), 3 behaviours each, 6 genomes × 2 trials.
    let random = std::fs::read_to_string(one.join("random.csv")).unwrap();
    let rows: Vec<Vec<&str>> = random
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 11 * 3, "{random}");
    let dynamic: Vec<&str> = rows
        .iter()
        .filter(|r| r[0] == "dynamic")
        .map(|r| r[1])
        .collect();
    assert_eq!(dynamic.len(), 4 * 3);
    assert!(dynamic.iter().all(|s| !s.starts_with("robot.wall_friction")
        && !s.starts_with("robot.slope_effect")
        && !s.starts_with("world.object_inertia")));
    let page = std::fs::read_to_string(one.join("fidelity.md")).unwrap();
    assert!(
        page.contains("N = 6 random genomes") && page.contains("T = 2 trials"),
        "{page}"
    );
    for r in &rows {
        assert_eq!((r[3], r[4]), ("6", "2"));
        let trials: usize = r[5].parse().unwrap();
        let genomes: usize = r[7].parse().unwrap();
        assert!(
            trials <= 12 && genomes <= 6 && genomes <= trials && (trials == 0) == (genomes == 0)
        );
        assert_eq!(r[6].parse::<f64>().unwrap(), trials as f64 / 12.0);
        // The page shows the same shares.
        let b = ["generalist", "dropper", "collector"]
            .iter()
            .position(|&b| b == r[2])
            .unwrap();
        let line = page
            .lines()
            .find(|l| l.starts_with(&format!("| {} | `{}` |", r[0], r[1])))
            .unwrap_or_else(|| panic!("no page row for {r:?}"));
        let cols: Vec<&str> = line.split('|').map(str::trim).collect();
        assert_eq!(
            cols[3 + 2 * b],
            format!("{:.1} %", 100.0 * trials as f64 / 12.0),
            "{line}"
        );
    }
    // evolution.csv: every kinematic cell and the dynamic default, 3 behaviours, 3
    // generations; each value the mean best of the 2 runs' generations.csv.
    let evolution = std::fs::read_to_string(one.join("evolution.csv")).unwrap();
    assert_eq!(evolution.lines().count(), 1 + 8 * 3 * 3, "{evolution}");
    let best = |cell: &str, b: &str, run: usize, g: usize| -> f64 {
        let p = one.join(format!("evolution/{cell}/{b}/run-{run}/generations.csv"));
        let text = std::fs::read_to_string(&p).unwrap();
        text.lines()
            .nth(g + 1)
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap()
    };
    for line in evolution.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let cell = format!("{}-{}", f[0], f[1]);
        let g: usize = f[3].parse().unwrap();
        let want = (best(&cell, f[2], 1, g) + best(&cell, f[2], 2, g)) / 2.0;
        assert_eq!(f[4].parse::<f64>().unwrap(), want, "{line}");
    }
    // The dynamic default's runs record their level.
    let h = std::fs::read_to_string(
        one.join("evolution/dynamic-default/dropper/run-1/generations.csv"),
    )
    .unwrap();
    assert!(h.lines().skip(1).all(|l| l.ends_with(",dynamic")), "{h}");
    // cost.csv: one row per level, every random-genome episode counted.
    let cost = std::fs::read_to_string(one.join("cost.csv")).unwrap();
    let levels: Vec<(&str, &str)> = cost
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0], f[1])
        })
        .collect();
    assert_eq!(levels, [("kinematic", "252"), ("dynamic", "144")]);

    // Stopped: a random-genome unit and an evolution run lost; resumed to the same bytes.
    fidelity(&cfg, &resumed, &["--threads", "2"]);
    std::fs::remove_file(resumed.join("random/dynamic-sensors.light_occlusion=true.csv")).unwrap();
    std::fs::remove_dir_all(
        resumed.join("evolution/kinematic-robot.slope_effect=1/collector/run-2"),
    )
    .unwrap();
    std::fs::remove_file(resumed.join("random.csv")).unwrap();
    fidelity(&cfg, &resumed, &["--threads", "2", "--resume"]);
    assert_eq!(deterministic(&one), deterministic(&resumed));
    assert_eq!(page_body(&one), page_body(&resumed));

    // A used folder is refused without --resume and left as it was; so is a bad transfer
    // folder.
    let before = tree(&one, &[]);
    let err = fails(&["fidelity", "--config", s(&cfg), "--quick", "--out", s(&one)]);
    assert!(err.contains("--resume"), "{err}");
    let err = fails(&[
        "fidelity",
        "--config",
        s(&cfg),
        "--quick",
        "--out",
        s(&d.path().join("new")),
        "--transfer",
        s(d.path()),
    ]);
    assert!(err.contains("summary.md"), "{err}");
    assert_eq!(before, tree(&one, &[]));
}
