//! `atta bench`: `--episodes N` runs exactly N episodes of every case and reports CPU time
//! next to wall time (never asserts on how fast anything is).

mod common;
use common::*;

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
