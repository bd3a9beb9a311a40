//! `atta bench`: `--episodes N` runs exactly N episodes of every case and reports CPU time
//! next to wall time (never asserts on how fast anything is).

use crate::common::*;

#[test]
fn episodes_flag_runs_exactly_that_many_of_every_case() {
    let out = ok(&["bench", "--episodes", "4", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("bench --json prints JSON");
    for case in [&v, &v["two_robots_300s"]] {
        assert_eq!(case["episodes"], 4, "{case}");
        let wall = case["wall_s"].as_f64().expect("wall_s");
        let cpu = case["cpu_s"].as_f64().expect("cpu_s is reported on Linux");
        assert!(wall > 0.0 && wall.is_finite(), "{case}");
        assert!(cpu >= 0.0 && cpu.is_finite(), "{case}");
        let ms = case["ms_per_episode"].as_f64().unwrap();
        assert!(
            (ms - 1000.0 * wall / 4.0).abs() < 1e-9 * ms.max(1.0),
            "{case}"
        );
    }
}

#[test]
fn table_shows_wall_and_cpu_time() {
    let out = ok(&["bench", "--episodes", "1"]);
    let mut lines = out.lines();
    let header = lines.next().unwrap();
    assert!(
        header.contains("wall s") && header.contains("CPU s"),
        "{out}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2, "{out}");
    for row in rows {
        assert_eq!(row.split_whitespace().nth(1), Some("1"), "{row}");
    }
}

#[test]
fn zero_episodes_is_refused() {
    let err = fails(&["bench", "--episodes", "0"]);
    assert!(err.contains("--episodes"), "{err}");
}

#[test]
fn robots_flag_reports_one_row_per_swarm_size_at_constant_density() {
    // Short episodes keep this fast; 1 and 12 robots (12 uses the grid).
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("short.toml");
    std::fs::write(&cfg, "[posteval]\ntime = 2.0\n").unwrap();
    let cfg = cfg.to_str().unwrap();
    let out = ok(&[
        "bench",
        "--config",
        cfg,
        "--robots",
        "1,2,12",
        "--episodes",
        "2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("bench --json prints JSON");
    let rows = v["swarms"].as_array().expect("swarms");
    assert_eq!(rows.len(), 3, "{out}");
    for (row, n) in rows.iter().zip([1u64, 2, 12]) {
        assert_eq!(row["robots"], n, "{row}");
        assert_eq!(row["episodes"], 2, "{row}");
        // 2 m of width and 3.5 objects per robot (rounded).
        assert_eq!(row["arena_width_m"].as_f64(), Some(2.0 * n as f64), "{row}");
        assert_eq!(row["objects"], (3.5 * n as f64).round() as u64, "{row}");
        let us = row["us_per_robot_step"].as_f64().unwrap();
        let wall = row["wall_s"].as_f64().unwrap();
        assert!(
            (us - 1e6 * wall / (2.0 * 20.0 * n as f64)).abs() < 1e-6 * us,
            "{row}"
        );
        let rtf = row["realtime_factor"].as_f64().unwrap();
        assert!((rtf - 2.0 * 2.0 / wall).abs() < 1e-6 * rtf, "{row}");
    }
    assert_eq!(rows[1]["ratio_to_2_robots"].as_f64(), Some(1.0), "{out}");
    // The table: a header and one row per size.
    let table = ok(&[
        "bench",
        "--config",
        cfg,
        "--robots",
        "3",
        "--episodes",
        "1",
        "--width-per-robot",
        "0.8",
    ]);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 2, "{table}");
    assert!(
        lines[0].contains("µs/robot-step") && lines[1].contains("7.5 × 2.4 "),
        "{table}"
    );
}

#[test]
fn bad_swarm_sizes_and_densities_are_refused() {
    let err = fails(&["bench", "--robots", "0"]);
    assert!(err.contains("--robots"), "{err}");
    let err = fails(&["bench", "--robots", "2", "--width-per-robot=-1"]);
    assert!(err.contains("--width-per-robot"), "{err}");
    // One robot in a 0.5 m wide arena cannot hold a robot with an object.
    let err = fails(&["bench", "--robots", "1", "--width-per-robot", "0.5"]);
    assert!(
        err.contains("--width-per-robot") && err.contains("world.width"),
        "{err}"
    );
    let err = fails(&["bench", "--width-per-robot", "1.0"]);
    assert!(err.contains("--robots"), "{err}");
}
