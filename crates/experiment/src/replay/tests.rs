//! Tests of replays: genome headers, the streamed page and trajectory against whole
//! ones, the CSV contents, video frames and the page size limit.

use super::*;
use std::path::Path;

use evo::{EvalKey, Genome, Network};
use sim::{Area, Role, World, N_INPUTS};

use super::trajectory::ROBOT_COLUMNS;
use crate::config::Setup;
use crate::files;

/// JSON of the recording, with positions rounded to 0.1 mm and readings to 1e-4 to keep
/// the page small.
fn old_page_json(rec: &Recording) -> String {
    let r4 = |v: f64| (v * 1e4).round() / 1e4;
    let frames: Vec<serde_json::Value> = rec
            .frames
            .iter()
            .map(|f| {
                serde_json::json!({
                    "t": r4(f.t),
                    "r": f.robots.iter().map(|&(x, y, th, c)| serde_json::json!([r4(x), r4(y), r4(th), c])).collect::<Vec<_>>(),
                    "o": f.objects.iter().map(|&(x, y)| [r4(x), r4(y)]).collect::<Vec<_>>(),
                    "n": f.counts,
                    "s": f.sensors.iter().map(|s| s.iter().map(|&v| r4(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
                    "m": f.motors.iter().map(|m| [r4(m[0]), r4(m[1])]).collect::<Vec<_>>(),
                    "h": f.ir_hits.iter().map(|h| h.map(|d| d.map_or(-1.0, r4))).collect::<Vec<_>>(),
                })
            })
            .collect();
    let data = serde_json::json!({
        "title": rec.title,
        "dt": rec.dt,
        "arena": rec.arena,
        "roles": rec.roles,
        "score_area": rec.score_area.index(),
        "score": rec.score,
        "frames": frames,
    });
    // `</` cannot appear inside the inline script element.
    serde_json::to_string(&data)
        .expect("serialisable")
        .replace("</", "<\\/")
}

#[test]
fn the_header_atta_writes_is_read_back() {
    // The header as `run::RunState::absorb` writes it (through `Genome::to_text`).
    let text = Genome(vec![0.5; 3]).to_text(
            "atta genome\ngeneralist run 3, seed 17, generation 99, individual 81, fitness 4\n21-8-2 tanh network",
        );
    assert_eq!(
        GenomeHeader::parse(&text),
        Some(GenomeHeader {
            role: Role::Generalist,
            run: 3,
            seed: 17,
            generation: 99,
            individual: 81,
            fitness: 4.0,
        })
    );
    // Hand-written genomes and other comments have no header.
    assert_eq!(GenomeHeader::parse("0.1\n0.2\n"), None);
    assert_eq!(GenomeHeader::parse("# my favourite dropper\n0.1\n"), None);
    assert_eq!(
        GenomeHeader::parse("# dropper run x, seed 1, generation 0, individual 0, fitness 1\n"),
        None
    );
}

/// A recording of `robots` generalists with seeded random controllers for `steps`
/// steps, with 3 objects per robot in the source.
fn small_recording(robots: usize, steps: u64) -> (Recording, Vec<Genome>, evo::Layout) {
    use rand::SeedableRng;
    let setup = Setup::spec_default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(robots as u64);
    let mut world = World::new(setup.world.clone(), 5);
    world
        .place_objects(Area::Source, 3 * robots, &mut rng)
        .unwrap();
    for i in 0..robots {
        let area = [Area::Nest, Area::Source][i % 2];
        world.place_robot(area, Role::Generalist, &mut rng).unwrap();
    }
    let p = evo::EaParams {
        population: robots,
        ..setup.ea.clone()
    };
    let genomes = evo::ea::initial_population(&p, setup.layout.genome_len(), &mut rng);
    let refs: Vec<&Genome> = genomes.iter().collect();
    let rec = record_world(world, setup.layout, &refs, steps, "test".into(), Area::Nest);
    (rec, genomes, setup.layout)
}

#[test]
fn video_frames_carry_title_legend_scale_bar_downhill_hint_and_whole_lights() {
    let (mut rec, _, _) = small_recording(2, 20);
    rec.title = "team G1: post-evaluation trial 3, seed 7 <x>".into();
    let opts = video::VideoOptions::default();
    let svg = video::frame_svg(&rec, 5, &opts);
    assert!(svg.contains("team G1: post-evaluation trial 3, seed 7 &lt;x&gt; · final score"));
    assert!(svg.contains(">generalist</text>"), "role legend");
    assert!(svg.contains(" m</text></svg>"), "scale bar");
    assert!(svg.contains(">downhill</text>"));
    // Area names are drawn after the objects and robots (on top).
    assert!(svg.rfind(">nest</text>").unwrap() > svg.rfind("#5a3210").unwrap());
    // Every light lies inside the frame.
    let (w, _) = video::video_size(&rec, &opts);
    for c in svg
        .split("<circle")
        .skip(1)
        .filter(|c| c.contains("#ffd400"))
    {
        let attr = |n: &str| -> f64 {
            let a = &c[c.find(&format!(" {n}=\"")).unwrap() + n.len() + 3..];
            a[..a.find('"').unwrap()].parse().unwrap()
        };
        assert!(
            attr("cx") - attr("r") >= 0.0 && attr("cx") + attr("r") <= w as f64,
            "{c}"
        );
    }
    // The frame still renders.
    assert!(crate::figures::rasterize(&svg, 1.0).is_ok());
}

fn csv_of(write: impl FnOnce(&mut Vec<u8>) -> csv::Result<()>) -> (Vec<String>, Vec<Vec<String>>) {
    let mut bytes = Vec::new();
    write(&mut bytes).unwrap();
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|row| row.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn the_streamed_page_is_the_page_of_the_whole_json() {
    let (mut rec, _, _) = small_recording(3, 30);
    rec.title = "a </script> title & <b>".into();
    let page = html(&rec);
    let data = page
        .split("<script type=\"application/json\" id=\"atta-data\">")
        .nth(1)
        .and_then(|r| r.split("</script>").next())
        .unwrap();
    assert_eq!(data, old_page_json(&rec));
    assert!(page.contains("const ATTA_AUTOPLAY = false;"));
    assert!(!data.contains("</"));
}

#[test]
fn the_trajectory_csv_holds_the_recording_and_the_networks_outputs() {
    let (rec, genomes, layout) = small_recording(4, 25);
    let (header, rows) = csv_of(|w| write_trajectory_csv(&rec, w));
    assert_eq!(header.len(), 9 + N_INPUTS + 2);
    assert_eq!(&header[..9], &ROBOT_COLUMNS);
    assert_eq!(&header[9..9 + N_INPUTS], &INPUT_COLUMNS);
    assert_eq!(&header[9 + N_INPUTS..], &["y1", "y2"]);
    assert_eq!(rows.len(), rec.frames.len() * 4);
    let num = |s: &str| s.parse::<f64>().unwrap();
    let mut nets: Vec<Network> = genomes
        .iter()
        .map(|g| Network::new(layout, g).unwrap())
        .collect();
    let mut moved = 0;
    for (k, f) in rec.frames.iter().enumerate() {
        for (i, r) in f.robots.iter().enumerate() {
            let row = &rows[k * 4 + i];
            assert_eq!(num(&row[0]), f.t);
            assert_eq!(row[1], i.to_string());
            assert_eq!(row[2], "generalist");
            // Full precision: the same bits.
            assert_eq!([num(&row[3]), num(&row[4]), num(&row[5])], [r.0, r.1, r.2]);
            assert_eq!([num(&row[6]), num(&row[7])], f.speeds[i]);
            moved += usize::from(f.speeds[i][0] != 0.0);
            assert_eq!(row[8], r.3.to_string());
            if k + 1 == rec.frames.len() {
                assert!(row[9..].iter().all(String::is_empty), "{row:?}");
                continue;
            }
            let inputs: Vec<f64> = row[9..9 + N_INPUTS].iter().map(|v| num(v)).collect();
            assert_eq!(inputs, f.sensors[i]);
            let y = [num(&row[9 + N_INPUTS]), num(&row[10 + N_INPUTS])];
            assert_eq!(y, f.motors[i]);
            // What the robot's network answers to the inputs in the file.
            let mut out = [0.0; 2];
            nets[i].forward(&inputs, &mut out);
            assert_eq!(y, out);
        }
    }
    assert!(moved > 0, "the robots moved");
}

#[test]
fn the_objects_csv_rebuilds_every_frame_with_rows_only_for_changes() {
    let (rec, _, _) = small_recording(6, 300);
    let (header, rows) = csv_of(|w| write_objects_csv(&rec, w));
    assert_eq!(header, OBJECT_COLUMNS);
    let m = rec.frames[0].objects.len();
    let mut state = vec![(f64::NAN, f64::NAN, -2i64); m];
    let mut at = 0;
    let mut held_rows = 0;
    for f in &rec.frames {
        while at < rows.len() && rows[at][0].parse::<f64>().unwrap() == f.t {
            let r = &rows[at];
            let j: usize = r[1].parse().unwrap();
            state[j] = (
                r[2].parse().unwrap(),
                r[3].parse().unwrap(),
                r[4].parse().unwrap(),
            );
            held_rows += usize::from(state[j].2 >= 0);
            at += 1;
        }
        for (j, &(x, y)) in f.objects.iter().enumerate() {
            let holder = f
                .robots
                .iter()
                .position(|r| r.3 == j as i64)
                .map_or(-1, |i| i as i64);
            assert_eq!(state[j], (x, y, holder), "object {j} at {} s", f.t);
        }
    }
    assert_eq!(at, rows.len(), "rows at times that are no frame's");
    // Every object at the start, then far fewer than one row per object and frame.
    assert!(
        rows.len() >= m && rows.len() < m * rec.frames.len() / 4,
        "{}",
        rows.len()
    );
    assert!(held_rows > 0, "some object was carried");
}

#[test]
fn frames_are_handed_over_once_each_and_streamed_files_equal_written_ones() {
    let setup = Setup::spec_default();
    let g = Genome(vec![0.05; setup.layout.genome_len()]);
    let key = EvalKey {
        run: 1,
        generation: 0,
        individual: 0,
        trial: 0,
    };
    let mut ticks = 0u64;
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| ticks += 1,
    };
    let rec = record_evaluation_with(&setup, Role::Dropper, &g, 3, key, sink).unwrap();
    let frames = evaluation_frames(&setup, Role::Dropper);
    assert_eq!(rec.frames.len() as u64, frames);
    assert_eq!(ticks, frames);
    let d = tempfile::tempdir().unwrap();
    let mut written = 0u64;
    let page = d.path().join("p.html");
    write_ticking(&rec, &page, PageOptions::default(), &mut || written += 1).unwrap();
    assert_eq!(written, frames);
    assert_eq!(std::fs::read_to_string(&page).unwrap(), html(&rec));
    let mut csv = Vec::new();
    write_trajectory_csv(&rec, &mut csv).unwrap();
    assert_eq!(std::fs::read(page.with_extension("csv")).unwrap(), csv);
    // Streamed while recording, frames not kept: the same files.
    let streamed = d.path().join("s.html");
    let mut out = ReplayWriter::create(&streamed, PageOptions::default()).unwrap();
    let mut held = 0;
    let sink = FrameSink {
        keep: false,
        each: &mut |r, f| {
            out.frame(r, f);
            held = held.max(r.frames.len());
        },
    };
    let lean = record_evaluation_with(&setup, Role::Dropper, &g, 3, key, sink).unwrap();
    assert!(lean.frames.is_empty() && held == 0);
    assert_eq!(out.frames(), rec.frames.len());
    assert_eq!(lean.score, rec.score);
    let paths = out.finish(&lean).unwrap();
    for (a, b) in trajectory_paths(&page).iter().zip(&paths) {
        assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    }
    assert_eq!(
        std::fs::read(&page).unwrap(),
        std::fs::read(&streamed).unwrap()
    );
    // A writer dropped unfinished leaves nothing behind.
    let gone = d.path().join("gone.html");
    let mut out = ReplayWriter::create(&gone, PageOptions::default()).unwrap();
    out.frame(&rec, &rec.frames[0]);
    drop(out);
    let mut names = files::entries(d.path());
    names.sort();
    assert_eq!(
        names,
        [
            "p.csv",
            "p.html",
            "p.objects.csv",
            "s.csv",
            "s.html",
            "s.objects.csv"
        ]
    );
}

#[test]
fn pages_a_browser_cannot_read_are_named() {
    let p = Path::new("swarm.html");
    assert_eq!(page_size_warning(p, 512_398_296), None);
    assert_eq!(page_size_warning(p, PAGE_LIMIT_BYTES), None);
    let w = page_size_warning(p, 668_541_380).unwrap();
    assert!(
        w.starts_with("swarm.html is 669 MB, more than a browser can read (about 537 MB)"),
        "{w}"
    );
}
