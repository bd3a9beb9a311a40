//! `atta replay` and `atta heatmap`: scores equal to the recorded ones, self-contained
//! pages that work in a real headless Chromium, bad input refused.

use crate::common::*;
use std::path::{Path, PathBuf};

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

/// "…, fitness F" (or another field) from the header line of a best/gen-XXXX.genome.
fn header_field(text: &str, name: &str) -> String {
    let info = text.lines().nth(1).unwrap();
    info.split(&format!("{name} "))
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .trim()
        .to_string()
}

#[test]
fn the_best_genome_of_a_generation_replays_to_its_recorded_fitness() {
    // The header of best/gen-XXXX.genome names the behaviour, seed, run, generation and
    // individual: with no flags at all the replay is that evaluation (with the run's own
    // configuration, here 20 s dropper evaluations instead of the default 60 s).
    let d = tempfile::tempdir().unwrap();
    let cfg = config_file(d.path(), "tiny.toml", &tiny_config(3, 40.0));
    let run_dir = d.path().join("run");
    ok(&[
        "evolve",
        "--behaviour",
        "dropper",
        "--config",
        s(&cfg),
        "--seed",
        "4",
        "--run",
        "2",
        "--population",
        "10",
        "--generations",
        "3",
        "--out",
        s(&run_dir),
    ]);
    for g in 0..3 {
        let file = run_dir.join(format!("best/gen-{g:04}.genome"));
        let text = std::fs::read_to_string(&file).unwrap();
        let page = d.path().join(format!("best{g}.html"));
        let o = run(&["replay", "--genome", s(&file), "--out", s(&page)]);
        let out = String::from_utf8_lossy(&o.stdout);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(!err.contains("warning"), "{err}");
        assert_eq!(
            printed_score(&out),
            header_field(&text, "fitness").parse::<f64>().unwrap(),
            "{text}: {out}"
        );
        assert!(
            out.contains(&format!(
                "dropper: seed 4, run 2, generation {g}, individual {}",
                header_field(&text, "individual")
            )),
            "{out}"
        );
    }
    // A flag that contradicts the header wins, with a warning.
    let file = run_dir.join("best/gen-0002.genome");
    let page = d.path().join("other.html");
    let o = run(&[
        "replay",
        "--genome",
        s(&file),
        "--seed",
        "7",
        "--out",
        s(&page),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("warning: --seed 7 overrides the genome header's 4"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("dropper: seed 7, run 2, generation 2"));
    // `evaluate` takes the behaviour from the header, and warns when told another one.
    let o = run(&[
        "evaluate",
        "--genome",
        s(&file),
        "--config",
        s(&cfg),
        "--trials",
        "2",
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("# dropper mean fitness over 2 trials"));
    let o = run(&[
        "evaluate",
        "--genome",
        s(&file),
        "--behaviour",
        "collector",
        "--trials",
        "2",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("was evolved as a dropper (its header says so); evaluating it as a collector"),
        "{err}"
    );
    assert!(err.contains("using the run's configuration"), "{err}");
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
        header
            .starts_with("time_s,robot,role,x_m,y_m,theta_rad,v_m_s,omega_rad_s,held_object,ir_1,"),
        "{header}"
    );
    assert!(
        header.ends_with(",light_direction,carrying,y1,y2"),
        "{header}"
    );
    assert_eq!(lines.count(), 401 * 2);
    // The objects: all 7 at the start, then only their changes.
    let objects = std::fs::read_to_string(page.with_extension("objects.csv")).unwrap();
    let mut lines = objects.lines();
    assert_eq!(lines.next(), Some("time_s,object,x_m,y_m,held_by"));
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() >= 7, "{}", rows.len());
    assert!(rows[..7].iter().all(|r| r.starts_with("0,")), "{rows:?}");
    // With only --out the files are written while the replay runs (no frame kept): the
    // same bytes as from the whole recording (kept here for the heatmap).
    let streamed = d.path().join("g1-streamed.html");
    ok(&[
        "replay",
        "--study",
        s(&st),
        "--team",
        "G1",
        "--trial",
        "0",
        "--out",
        s(&streamed),
    ]);
    for ext in ["html", "csv", "objects.csv"] {
        assert_eq!(
            std::fs::read(page.with_extension(ext)).unwrap(),
            std::fs::read(streamed.with_extension(ext)).unwrap(),
            "{ext}"
        );
    }
    let png = std::fs::read(&heat).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 5_000);
    let svg = std::fs::read_to_string(heat.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("share of time"));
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
    assert!(all.with_extension("svg").is_file());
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

/// Opens `url` in headless Chromium with an 800×600 window and returns the self-test
/// report the page appends to its DOM.
fn chromium_report(url: &str, profile: &Path) -> serde_json::Value {
    chromium_report_at(url, profile, (800, 600))
}

/// [`chromium_report`] in a window of `size` CSS pixels.
fn chromium_report_at(url: &str, profile: &Path, size: (u32, u32)) -> serde_json::Value {
    let window = format!("--window-size={},{}", size.0, size.1);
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
            &window,
            "--virtual-time-budget=8000",
            &format!("--user-data-dir={}", profile.display()),
            "--dump-dom",
            url,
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
    for line in stderr.lines() {
        assert!(
            !(line.contains("Uncaught") || line.contains("CONSOLE") && line.contains("rror")),
            "console: {line}"
        );
    }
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
    r
}

#[test]
fn arena_controls_and_panel_stay_together_from_800x600_to_2560x1440() {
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
        "0",
        "--out",
        s(&page),
    ]);
    let url = format!("file://{}#selftest", page.display());
    let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap();
    for size in [
        (800, 600),
        (1280, 800),
        (1920, 1080),
        (2560, 1440),
        (800, 1400),
    ] {
        let r = chromium_report_at(&url, &d.path().join(format!("p{}", size.0 * size.1)), size);
        let (w, h) = (f(&r["window"], 0), f(&r["window"], 1));
        let (canvas, controls, panel) = (&r["canvas"], &r["controls"], &r["panel_box"]);
        let at = format!("{size:?}: {r}");
        // The arena inside the window and using it (most of its width or height).
        assert!(f(canvas, 0) >= 0.0 && f(canvas, 2) <= w + 0.5, "{at}");
        assert!(
            f(canvas, 2) - f(canvas, 0) > 0.55 * w || f(canvas, 3) - f(canvas, 1) > 0.45 * h,
            "arena too small: {at}"
        );
        // The controls right under the arena (not a screen away) and in view.
        let gap = f(controls, 1) - f(canvas, 3);
        assert!(
            (-1.0..=24.0).contains(&gap),
            "controls {gap} px below the arena: {at}"
        );
        assert!(
            f(&r["play_button"], 3) <= h,
            "play button out of view: {at}"
        );
        // The panel beside the arena (wide windows) or right under the counts (narrow),
        // starting in view.
        if w >= 900.0 {
            assert!(
                f(panel, 0) >= f(canvas, 2) - 1.0 && f(panel, 2) <= w + 0.5,
                "{at}"
            );
            assert!(f(panel, 1) < f(canvas, 3), "{at}");
        } else {
            assert!(f(panel, 1) >= f(controls, 3) - 1.0, "{at}");
            if h >= 1000.0 {
                assert!(f(panel, 1) < h, "panel out of view: {at}");
            }
        }
        // Without `#speed=` the page plays at the smallest offered speed at which the
        // whole trial takes at most 30 s: this 40 s trial at 2× (a 300 s one at 10×).
        assert_eq!(r["trial_seconds"], 40.0, "{at}");
        assert_eq!(r["speed_at_load"], 2.0, "{at}");
        let offered: Vec<f64> = r["speeds_offered"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let smallest = |seconds: f64| offered.iter().copied().find(|x| seconds / x <= 30.0);
        assert_eq!(smallest(40.0), Some(2.0), "{at}");
        assert_eq!(smallest(300.0), Some(10.0), "{at}");
        // The lights (just behind the nest wall) inside the canvas.
        for l in r["lights_px"].as_array().unwrap() {
            let cw = f(canvas, 2) - f(canvas, 0);
            assert!(f(l, 0) >= 0.0 && f(l, 2) <= cw, "a light is cut: {at}");
        }
    }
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
    // A speed in the address is the speed at load (0.75× is not offered: it is added).
    let r = chromium_report(
        &format!("file://{}#selftest&speed=0.75", page.display()),
        &d.path().join("chromium-profile"),
    );
    let (coloured, total) = (
        r["coloured_pixels"].as_f64().unwrap(),
        r["total_pixels"].as_f64().unwrap(),
    );
    assert!(coloured / total > 0.5, "canvas mostly blank: {r}");
    assert!(r["distinct_colours"].as_u64().unwrap() > 10, "{r}");
    assert_eq!(r["frames"], 401);
    // Both robots drawn, with their numbers (a small team in a small arena).
    assert_eq!(r["drawn_at_load"]["robots"], 2, "{r}");
    assert_eq!(r["drawn_at_load"]["labels"], 2, "{r}");
    assert_eq!(r["drawn_at_load"]["ir_rays"], 14, "{r}");
    // The page fits the small window: the canvas inside it, the controls visible below
    // the canvas (not cropped or pushed out of view).
    let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap();
    let (win_w, win_h) = (f(&r["window"], 0), f(&r["window"], 1));
    assert!(win_w <= 800.0, "{r}");
    assert!(
        f(&r["canvas"], 2) <= win_w && f(&r["canvas"], 3) <= win_h,
        "{r}"
    );
    assert!(
        f(&r["canvas"], 2) - f(&r["canvas"], 0) > 0.6 * win_w,
        "canvas too small: {r}"
    );
    assert!(f(&r["controls"], 1) >= f(&r["canvas"], 3) - 1.0, "{r}");
    assert!(f(&r["play_button"], 3) <= win_h, "play button hidden: {r}");
    // Keyboard: space plays (the clock advances) and pauses, arrows step one frame, +/−
    // change the speed.
    assert_eq!(r["playing_at_load"], false, "{r}");
    assert_eq!(r["t0"], 0.0);
    assert_eq!(r["playing_after_space"], true, "{r}");
    assert_eq!(r["playing_after_second_space"], false, "{r}");
    assert!(
        r["t1"].as_f64().unwrap() > 0.5,
        "time did not advance after space: {r}"
    );
    assert_eq!(r["step_right"], 1, "{r}");
    assert_eq!(r["step_left"], -1, "{r}");
    assert_eq!(r["speed_at_load"], 0.75, "{r}");
    assert_eq!(f(&r["speed_up"], 0), 0.75, "{r}");
    assert_eq!(f(&r["speed_up"], 1), 1.0, "{r}");
    assert_eq!(r["speed_down"], 0.5, "{r}");
    // The changed speed is written back into the address (a shared link plays at it).
    assert!(r["address"].as_str().unwrap().contains("speed=0.5"), "{r}");
    // The sensor panel of the clicked robot shows its 2 motor outputs and 21 inputs of
    // the current frame.
    assert_eq!(r["selected"], 1, "{r}");
    let panel = r["panel"].as_array().unwrap();
    assert_eq!(panel.len(), 23, "{r}");
    assert_eq!(r["panel"], r["expected_panel"], "{r}");
    // Every input has a bar and its meaning: ground codes as areas, the light code as a
    // direction, the grasp flag in words, ranges in metres.
    assert_eq!(r["bars"], 21, "{r}");
    let decoded: Vec<&str> = r["decoded"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(decoded.len(), 21, "{r}");
    for d in &decoded[15..19] {
        assert!(["nest", "cache", "slope", "source"].contains(d), "{r}");
    }
    assert!(
        ["lights front", "lights right", "lights left", "lights back"].contains(&decoded[19]),
        "{r}"
    );
    assert!(["carrying", "empty"].contains(&decoded[20]), "{r}");
    assert!(decoded[7].ends_with(" m"), "{r}");
    assert!(
        panel
            .iter()
            .all(|v| v.as_str().unwrap().parse::<f64>().is_ok()),
        "{r}"
    );
}

#[test]
fn the_page_autoplays_with_the_flag_and_with_hash_play() {
    let d = tempfile::tempdir().unwrap();
    let g = config_file(d.path(), "z.genome", &"0.1\n".repeat(194));
    let page = d.path().join("auto.html");
    let plain = d.path().join("plain.html");
    for (p, extra) in [(&page, Some("--autoplay")), (&plain, None)] {
        let mut args = vec![
            "replay",
            "--genome",
            s(&g),
            "--behaviour",
            "collector",
            "--out",
            s(p),
        ];
        args.extend(extra);
        ok(&args);
    }
    let profile = d.path().join("chromium-profile");
    for url in [
        format!("file://{}#selftest", page.display()),
        format!("file://{}#selftest&play", plain.display()),
    ] {
        let r = chromium_report(&url, &profile);
        assert_eq!(r["playing_at_load"], true, "{url}: {r}");
        assert!(r["t_autoplay"].as_f64().unwrap() > 0.5, "{url}: {r}");
    }
}

#[test]
fn the_gif_has_one_frame_per_half_second_and_is_deterministic() {
    let d = tempfile::tempdir().unwrap();
    let st = study(d.path());
    let gif_a = d.path().join("a.gif");
    let gif_b = d.path().join("b.gif");
    for gif in [&gif_a, &gif_b] {
        let out = ok(&[
            "replay",
            "--study",
            s(&st),
            "--team",
            "G1",
            "--trial",
            "2",
            "--gif",
            s(gif),
            "--video-width",
            "480",
        ]);
        assert!(out.contains("(81 frames)"), "{out}");
    }
    // 40 s at 10× real time and 20 frames/s: one frame per 0.5 s of simulation, 80
    // intervals, 81 frames; 5 cs each; 480 px wide with the arena's 7.5 : 4 aspect (plus
    // the lights 0.16 m behind the nest wall), a 40 px title above and a 24 px legend
    // strip below: (480 − 24) / 7.66 × 4 + 24 + 64 ≈ 326.
    let bytes = std::fs::read(&gif_a).unwrap();
    assert_eq!(
        bytes,
        std::fs::read(&gif_b).unwrap(),
        "GIF not deterministic"
    );
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(bytes.as_slice()).unwrap();
    assert_eq!(dec.width(), 480);
    let h = dec.height();
    assert!((320..=332).contains(&h), "height {h}");
    let mut frames = 0;
    let mut first: Option<Vec<u8>> = None;
    let mut changed = false;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.delay, 5);
        match &first {
            None => first = Some(f.buffer.to_vec()),
            Some(b) => changed |= b.as_slice() != &*f.buffer,
        }
        frames += 1;
    }
    assert_eq!(frames, 81);
    assert!(changed, "all frames look the same");
}

#[test]
fn mp4_export_uses_ffmpeg_and_says_so_when_it_is_missing() {
    let d = tempfile::tempdir().unwrap();
    let g = config_file(d.path(), "z.genome", &"0.1\n".repeat(194));
    let mp4 = d.path().join("v.mp4");
    let args = [
        "replay",
        "--genome",
        s(&g),
        "--behaviour",
        "collector",
        "--mp4",
        s(&mp4),
        "--video-speed",
        "20",
    ];
    let out = ok(&args);
    assert!(out.contains("(61 frames)"), "{out}");
    let bytes = std::fs::read(&mp4).unwrap();
    assert_eq!(&bytes[4..8], b"ftyp", "not an MP4");
    // Without ffmpeg on the PATH: a clear error, nothing written.
    std::fs::remove_file(&mp4).unwrap();
    let o = atta()
        .args(args)
        .env("PATH", d.path().join("empty"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--mp4 needs ffmpeg on the PATH"), "{err}");
    assert!(!mp4.exists());
}

#[test]
fn an_existing_objects_csv_is_not_overwritten_without_force() {
    let d = tempfile::tempdir().unwrap();
    let g = config_file(d.path(), "z.genome", &"0.05\n".repeat(194));
    let page = d.path().join("p.html");
    let objects = d.path().join("p.objects.csv");
    std::fs::write(&objects, "precious").unwrap();
    let args = [
        "replay",
        "--genome",
        s(&g),
        "--behaviour",
        "dropper",
        "--out",
        s(&page),
    ];
    let err = fails(&args);
    assert!(
        err.contains("p.objects.csv: the file exists; pass --force"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&objects).unwrap(), "precious");
    assert!(!page.exists() && !page.with_extension("csv").exists());
    let mut forced = args.to_vec();
    forced.push("--force");
    let out = ok(&forced);
    assert!(out.contains("p.objects.csv (objects)"), "{out}");
    let text = std::fs::read_to_string(&objects).unwrap();
    assert!(
        text.starts_with("time_s,object,x_m,y_m,held_by\n"),
        "{text}"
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
            !page.exists()
                && !page.with_extension("csv").exists()
                && !page.with_extension("objects.csv").exists(),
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
        "the study has no generalist run 7 (it has runs 1 to 2)",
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
            "E1",
            "--out",
            s(&d.path().join("never.png")),
        ],
        "unknown role `E`",
    );
    // A genome without an atta header needs --behaviour.
    let g = config_file(d.path(), "ok.genome", &"0.1\n".repeat(194));
    check(
        &["replay", "--genome", s(&g), "--out", s(&page)],
        "has no atta header naming its behaviour; give --behaviour",
    );
    // Output names must say what they hold.
    let png = d.path().join("x.png");
    for (flag, path, expect) in [
        ("--out", &png, "must end in .html"),
        ("--gif", &page, "must end in .gif"),
        ("--mp4", &page, "must end in .mp4"),
    ] {
        let err = fails(&[
            "replay",
            "--genome",
            s(&g),
            "--behaviour",
            "dropper",
            flag,
            s(path),
        ]);
        assert!(err.contains(expect), "{flag}: {err}");
    }
    assert!(!png.exists() && !page.exists());
    check(
        &[
            "heatmap",
            "--study",
            s(&st),
            "--team",
            "G1",
            "--out",
            s(&page),
        ],
        "must end in .png or .svg",
    );
    // Flags that would be ignored are usage errors (exit 2), naming the flag.
    for args in [
        vec![
            "replay",
            "--study",
            s(&st),
            "--team",
            "G1",
            "--trial",
            "0",
            "--seed",
            "7",
            "--out",
        ],
        vec![
            "replay",
            "--study",
            s(&st),
            "--team",
            "G1",
            "--trial",
            "0",
            "--generation",
            "3",
            "--out",
        ],
        vec![
            "replay",
            "--genome",
            s(&g),
            "--behaviour",
            "dropper",
            "--population",
            "5",
            "--out",
        ],
        vec![
            "replay",
            "--genome",
            s(&g),
            "--behaviour",
            "dropper",
            "--fps",
            "5",
            "--out",
        ],
        vec![
            "evaluate",
            "--genome",
            s(&g),
            "--behaviour",
            "dropper",
            "--generations",
            "5",
            "--out",
        ],
    ] {
        let mut args = args.clone();
        args.push(s(&page));
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        let flag = args
            .iter()
            .rev()
            .find(|a| a.starts_with("--") && **a != "--out")
            .unwrap();
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(!page.exists());
    }
}

#[test]
fn replay_outputs_are_byte_identical_between_runs() {
    let d = tempfile::tempdir().unwrap();
    let g = config_file(d.path(), "z.genome", &"0.05\n".repeat(194));
    let mut outputs = Vec::new();
    for k in 0..2 {
        let dir = d.path().join(format!("o{k}"));
        std::fs::create_dir(&dir).unwrap();
        ok(&[
            "replay",
            "--genome",
            s(&g),
            "--behaviour",
            "dropper",
            "--seed",
            "3",
            "--out",
            s(&dir.join("p.html")),
            "--heatmap",
            s(&dir.join("h.png")),
        ]);
        outputs.push(dir);
    }
    assert_same_tree(&outputs[0], &outputs[1], &[]);
    let names: Vec<_> = tree(&outputs[0], &[]).into_keys().collect();
    assert_eq!(names.len(), 6, "{names:?}");
}

/// A recording of `robots` generalists with random controllers (genes uniform in
/// [−0.5, 0.5]) for `steps` control steps, at the density of `atta bench --robots`: the
/// default arena 2 m wider per robot, 3.5 objects per robot in the source, robots
/// alternately in the nest and the source.
fn swarm_recording(robots: usize, steps: u64) -> experiment::replay::Recording {
    use rand::SeedableRng;
    let setup = experiment::Setup::spec_default();
    let w = &setup.world;
    let cfg = sim::WorldConfig::new(
        w.arena().clone().with_width(2.0 * robots as f64),
        w.robot().clone(),
        w.sensors().clone(),
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(robots as u64);
    let mut world = sim::World::new(cfg, 7);
    world
        .place_objects(sim::Area::Source, robots * 7 / 2, &mut rng)
        .unwrap();
    for i in 0..robots {
        let area = [sim::Area::Nest, sim::Area::Source][i % 2];
        world
            .place_robot(area, sim::Role::Generalist, &mut rng)
            .unwrap();
    }
    let p = evo::EaParams {
        population: robots,
        ..setup.ea.clone()
    };
    let genomes = evo::ea::initial_population(&p, setup.layout.genome_len(), &mut rng);
    let refs: Vec<&evo::Genome> = genomes.iter().collect();
    experiment::replay::record_world(
        world,
        setup.layout,
        &refs,
        steps,
        format!("{robots} generalists, random controllers"),
        sim::Area::Nest,
    )
}

/// `chromium --headless --dump-dom` of `url` without virtual time, so the page's
/// `#bench` pass measures real drawing time; returns its JSON.
fn chromium_bench(url: &str, profile: &Path) -> serde_json::Value {
    let out = std::process::Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1280,800",
            &format!("--user-data-dir={}", profile.display()),
            "--dump-dom",
            url,
        ])
        .output()
        .expect("chromium starts");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dom = String::from_utf8_lossy(&out.stdout);
    let json = dom
        .rsplit("<pre id=\"bench\">")
        .next()
        .and_then(|r| r.split("</pre>").next())
        .expect("bench report in the DOM");
    serde_json::from_str(&json.replace("&quot;", "\"")).unwrap()
}

#[test]
fn a_thousand_robot_page_draws_every_robot_in_headless_chromium() {
    let d = tempfile::tempdir().unwrap();
    let rec = swarm_recording(1000, 100);
    assert_eq!(rec.frames.len(), 101);
    let page = d.path().join("swarm.html");
    let [robots, objects] = experiment::replay::write(&rec, &page).unwrap();
    // The trajectory: one row per robot and frame, objects only when they change.
    let lines = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count();
    assert_eq!(lines(&robots), 1 + 101 * 1000);
    let object_rows = lines(&objects) - 1;
    assert!(
        (3500..101 * 3500 / 2).contains(&object_rows),
        "{object_rows} object rows"
    );
    let r = chromium_report(
        &format!("file://{}#selftest", page.display()),
        &d.path().join("profile"),
    );
    // Every robot and object is drawn, in one path per layer, with the sensors (8 LiDAR
    // wedges and 7 IR rays) of the selected robot only (a team's rays would wash the
    // arena); numbers are left out (too small to read).
    let drawn = &r["drawn_at_load"];
    assert_eq!(r["robots"], 1000, "{r}");
    assert_eq!(drawn["robots"], 1000, "{r}");
    assert_eq!(drawn["objects"], 3500, "{r}");
    assert_eq!(drawn["lidar_wedges"], 8, "{r}");
    assert_eq!(drawn["ir_rays"], 7, "{r}");
    assert_eq!(drawn["labels"], 0, "{r}");
    assert!(r["coloured_pixels"].as_f64().unwrap() > 0.0, "{r}");
    // It played: space started the clock.
    assert!(r["t1"].as_f64().unwrap() > 0.0, "{r}");
    // Frame time of drawing 100 frames with rays and trails (printed, never asserted).
    let b = chromium_bench(
        &format!("file://{}#bench", page.display()),
        &d.path().join("profile-bench"),
    );
    assert_eq!(b["frames_drawn"], 100, "{b}");
    assert_eq!(b["robots"], 1000, "{b}");
    eprintln!("1000-robot replay page, headless Chromium: {b}");
}

#[test]
fn heatmap_of_a_120_robot_swarm_stays_a_bounded_figure() {
    let d = tempfile::tempdir().unwrap();
    // 120 robots in a 7.5 m × 240 m arena: at the small-arena scale (100 px/m, 10 cm
    // cells) this would be a 24,000 px tall figure of 180,000 cells.
    let rec = swarm_recording(120, 60);
    assert_eq!(rec.roles.len(), 120);
    let path = d.path().join("swarm.png");
    experiment::replay::write_heatmap(std::slice::from_ref(&rec), &path, "120 robots").unwrap();
    let png = std::fs::read(&path).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let (w, h) = (be(&png[16..20]), be(&png[20..24]));
    // The PNG is rendered at twice the SVG's size: a plot of at most 2400 px along the
    // arena, plus title and axes.
    assert!(h <= 2 * 2600 && w <= 2 * 500, "{w} × {h} px");
    assert!(h > w, "the arena is drawn at equal scale: {w} × {h} px");
    let svg = std::fs::read_to_string(path.with_extension("svg")).unwrap();
    // One panel (all generalists), its cells at most 400 along the arena.
    assert_eq!(svg.matches("generalist (120 robots)").count(), 1);
    let cells = svg.matches("<rect").count();
    assert!(cells > 120 && cells < 400 * 13, "{cells} rectangles");
    assert!(svg.contains("per 60 cm cell"), "cell size in the title");
}
