//! `atta replay` and `atta heatmap`: scores equal to the recorded ones, self-contained
//! pages that work in a real headless Chromium, bad input refused.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// "…: score X; wrote …" → X.
fn printed_score(stdout: &str) -> f64 {
    let after = stdout.split(": score ").nth(1).expect("score in output");
    after.split(';').next().unwrap().trim().parse().unwrap()
}

fn study(dir: &Path) -> PathBuf {
    let cfg = config_file(dir, "tiny.toml", &tiny_config(2, 40.0));
    let out = dir.join("study");
    reproduce_tiny(&cfg, &out, "5", &[]);
    out
}

#[test]
fn replayed_evaluations_score_what_evolution_recorded() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    ok(&[
        "evolve",
        "--behaviour",
        "collector",
        "--seed",
        "9",
        "--population",
        "8",
        "--generations",
        "2",
        "--out",
        s(&run),
    ]);
    let pop: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("population.json")).unwrap())
            .unwrap();
    assert_eq!(pop["generation"], 1);
    for (i, ind) in pop["individuals"].as_array().unwrap().iter().enumerate() {
        let genes: Vec<String> = ind["genome"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap().to_string())
            .collect();
        let gfile = d.path().join(format!("ind{i}.genome"));
        std::fs::write(&gfile, genes.join("\n")).unwrap();
        let page = d.path().join(format!("ind{i}.html"));
        let out = ok(&[
            "replay",
            "--genome",
            s(&gfile),
            "--behaviour",
            "collector",
            "--seed",
            "9",
            "--run",
            "1",
            "--generation",
            "1",
            "--individual",
            &i.to_string(),
            "--out",
            s(&page),
        ]);
        assert_eq!(
            printed_score(&out),
            ind["fitness"].as_f64().unwrap(),
            "individual {i}: {out}"
        );
        assert!(page.is_file() && page.with_extension("csv").is_file());
    }
}

#[test]
fn the_best_genome_of_a_generation_replays_to_its_recorded_fitness() {
    // The header of best/gen-XXXX.genome names the individual and its fitness.
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--seed",
        "4",
        "--population",
        "10",
        "--generations",
        "3",
        "--out",
        s(&run),
    ]);
    for g in 0..3 {
        let file = run.join(format!("best/gen-{g:04}.genome"));
        let text = std::fs::read_to_string(&file).unwrap();
        let info = text.lines().nth(1).unwrap();
        let field = |name: &str| -> String {
            info.split(&format!("{name} "))
                .nth(1)
                .unwrap()
                .split(',')
                .next()
                .unwrap()
                .trim()
                .to_string()
        };
        let (individual, fitness) = (field("individual"), field("fitness"));
        let page = d.path().join(format!("best{g}.html"));
        let out = ok(&[
            "replay",
            "--genome",
            s(&file),
            "--behaviour",
            "dropper",
            "--seed",
            "4",
            "--generation",
            &g.to_string(),
            "--individual",
            &individual,
            "--out",
            s(&page),
        ]);
        assert_eq!(
            printed_score(&out),
            fitness.parse::<f64>().unwrap(),
            "{info}: {out}"
        );
    }
}

#[test]
fn replayed_team_trials_score_what_post_evaluation_recorded() {
    let d = tempfile::tempdir().unwrap();
    let st = study(d.path());
    let scores = std::fs::read_to_string(st.join("posteval/scores.csv")).unwrap();
    for line in scores.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let page = d.path().join("team.html");
        let out = ok(&[
            "replay",
            "--study",
            s(&st),
            "--team",
            f[0],
            "--trial",
            f[1],
            "--out",
            s(&page),
            "--force",
        ]);
        assert_eq!(
            printed_score(&out),
            f[2].parse::<f64>().unwrap(),
            "{line}: {out}"
        );
    }
    // The CSV has one row per (frame, robot): 40 s at 10 Hz plus the start, 2 robots.
    let page = d.path().join("g1.html");
    let heat = d.path().join("g1.png");
    ok(&[
        "replay",
        "--study",
        s(&st),
        "--team",
        "G1",
        "--trial",
        "0",
        "--out",
        s(&page),
        "--heatmap",
        s(&heat),
    ]);
    let csv = std::fs::read_to_string(page.with_extension("csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("time_s,robot,role,x_m,y_m,theta_rad,carrying,object0_x_m,object0_y_m"),
        "{header}"
    );
    assert!(header.ends_with("object6_x_m,object6_y_m"));
    assert_eq!(lines.count(), 401 * 2);
    let png = std::fs::read(&heat).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 5_000);
    // Heatmap over all trials of a team.
    let all = d.path().join("all.png");
    let out = ok(&[
        "heatmap",
        "--study",
        s(&st),
        "--team",
        "D2+C1",
        "--out",
        s(&all),
    ]);
    assert!(out.contains("3 post-evaluation trials"), "{out}");
    assert!(std::fs::read(&all).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn the_page_is_self_contained() {
    let d = tempfile::tempdir().unwrap();
    let g = config_file(d.path(), "z.genome", &"0.1\n".repeat(194));
    let page = d.path().join("p.html");
    ok(&[
        "replay",
        "--genome",
        s(&g),
        "--behaviour",
        "generalist",
        "--out",
        s(&page),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    for remote in [
        "http://", "https://", "//cdn", "<link", " src=", "@import", "url(",
    ] {
        assert!(!html.contains(remote), "page contains {remote}");
    }
    assert!(html.contains("id=\"atta-data\"") && html.contains("function draw()"));
}

/// Headless Chromium: Debian's package (installed by .ci/run), or $ATTA_CHROMIUM.
fn chromium() -> String {
    std::env::var("ATTA_CHROMIUM").unwrap_or_else(|_| "chromium".into())
}

#[test]
fn the_page_plays_in_headless_chromium_without_errors() {
    let d = tempfile::tempdir().unwrap();
    let st = study(d.path());
    let page = d.path().join("team.html");
    ok(&[
        "replay",
        "--study",
        s(&st),
        "--team",
        "D1+C2",
        "--trial",
        "1",
        "--out",
        s(&page),
    ]);
    let profile = d.path().join("chromium-profile");
    let url = format!("file://{}#selftest", page.display());
    let out = std::process::Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--virtual-time-budget=5000",
            &format!("--user-data-dir={}", profile.display()),
            "--dump-dom",
            &url,
        ])
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot start {} (install Debian's chromium; .ci/run does): {e}",
                chromium()
            )
        });
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let report = dom
        .split("<pre id=\"selftest\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .unwrap_or_else(|| {
            panic!("no self-test report in the DOM (script failed?); stderr: {stderr}")
        });
    let r: serde_json::Value = serde_json::from_str(&report.replace("&quot;", "\"")).unwrap();
    assert_eq!(
        r["errors"].as_array().unwrap().len(),
        0,
        "console errors: {r}"
    );
    for line in stderr.lines() {
        assert!(
            !(line.contains("Uncaught") || line.contains("CONSOLE") && line.contains("rror")),
            "console: {line}"
        );
    }
    let (coloured, total) = (
        r["coloured_pixels"].as_f64().unwrap(),
        r["total_pixels"].as_f64().unwrap(),
    );
    assert!(coloured / total > 0.5, "canvas mostly blank: {r}");
    assert!(r["distinct_colours"].as_u64().unwrap() > 10, "{r}");
    assert_eq!(r["frames"], 401);
    assert_eq!(r["t0"], 0.0);
    assert!(
        r["t1"].as_f64().unwrap() > 0.5,
        "time did not advance after play: {r}"
    );
}

#[test]
fn bad_replay_input_is_refused_and_nothing_is_written() {
    let d = tempfile::tempdir().unwrap();
    let page = d.path().join("never.html");
    let check = |args: &[&str], expect: &str| {
        let err = fails(args);
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(
            !page.exists() && !page.with_extension("csv").exists(),
            "{args:?} wrote output"
        );
    };
    let garbage = config_file(d.path(), "garbage.genome", "hello world\n");
    check(
        &[
            "replay",
            "--genome",
            s(&garbage),
            "--behaviour",
            "dropper",
            "--out",
            s(&page),
        ],
        "is not a number",
    );
    let short = config_file(d.path(), "short.genome", "0.1\n0.2\n0.3\n");
    check(
        &[
            "replay",
            "--genome",
            s(&short),
            "--behaviour",
            "dropper",
            "--out",
            s(&page),
        ],
        "expected 194 weights, found 3",
    );
    let st = study(d.path());
    check(
        &[
            "replay",
            "--study",
            s(&st),
            "--team",
            "G7",
            "--trial",
            "0",
            "--out",
            s(&page),
        ],
        "team `G7` is not in this study",
    );
    check(
        &[
            "replay",
            "--study",
            s(&st),
            "--team",
            "D1+C1",
            "--trial",
            "3",
            "--out",
            s(&page),
        ],
        "trial 3 does not exist",
    );
    check(
        &[
            "replay",
            "--study",
            s(&d.path().join("nowhere")),
            "--team",
            "G1",
            "--trial",
            "0",
            "--out",
            s(&page),
        ],
        "is not a study folder",
    );
    check(
        &[
            "heatmap",
            "--study",
            s(&st),
            "--team",
            "C1",
            "--out",
            s(&page),
        ],
        "is not in this study",
    );
    // Missing the behaviour for a genome replay is a usage error (exit 2).
    let g = config_file(d.path(), "ok.genome", &"0.1\n".repeat(194));
    let o = run(&["replay", "--genome", s(&g), "--out", s(&page)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!page.exists());
}
