//! Frozen expected outputs: for fixed seeds, a hash of every state bit and every reading
//! of every step of worlds of 1, 2, 30 and 300 robots and of a jam, compared with the
//! values written in `tests/golden/expected.txt`.
//!
//! The path-equality tests (all pairs against the grid, each speed-up on against off)
//! cannot see a change made the same way on every path; these hashes can. They are
//! re-blessed only on purpose, when the model is meant to change: run
//! `ATTA_BLESS=1 cargo test --release -p atta-sim --test golden`, which rewrites the file,
//! and say why in the commit (docs/testing.md).
//!
//! Every scenario runs under every combination of the speed-ups (`SpeedUps`) and both
//! broad phases; every combination must give the frozen hash.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::{
    Area, ArenaParams, BroadPhase, Command, RobotParams, Role, SensorParams, SpeedUps, World,
    WorldConfig,
};

/// One frozen world: its name in the expected file, how it is built and how long it runs.
struct Scenario {
    name: &'static str,
    seed: u64,
    robots: usize,
    /// Arena width per robot, m (at least 1 m in all).
    width_per_robot: f64,
    objects_per_robot: f64,
    steps: usize,
}

const SCENARIOS: [Scenario; 5] = [
    Scenario {
        name: "robots_1",
        seed: 101,
        robots: 1,
        width_per_robot: 4.0,
        objects_per_robot: 7.0,
        steps: 600,
    },
    Scenario {
        name: "robots_2",
        seed: 102,
        robots: 2,
        width_per_robot: 2.0,
        objects_per_robot: 3.5,
        steps: 600,
    },
    Scenario {
        name: "robots_30",
        seed: 130,
        robots: 30,
        width_per_robot: 0.8,
        objects_per_robot: 2.0,
        steps: 200,
    },
    Scenario {
        name: "robots_300",
        seed: 1300,
        robots: 300,
        width_per_robot: 0.8,
        objects_per_robot: 2.0,
        steps: 40,
    },
    // Dense: robots carry, drop, jam and push objects into each other and the walls.
    Scenario {
        name: "jam_60",
        seed: 160,
        robots: 60,
        width_per_robot: 0.4,
        objects_per_robot: 4.0,
        steps: 150,
    },
];

/// 64-bit FNV-1a, fed 64-bit words (little-endian bytes): a fixed, documented hash.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn build(s: &Scenario) -> World {
    let width = (s.width_per_robot * s.robots as f64).max(1.0);
    let cfg = WorldConfig::new(
        ArenaParams::default().with_width(width),
        RobotParams::default(),
        SensorParams::default(),
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let mut w = World::new(cfg, s.seed ^ 0x90_1de7);
    let objects = (s.objects_per_robot * s.robots as f64).round() as usize;
    let areas = [Area::Source, Area::Source, Area::Slope, Area::Cache];
    for k in 0..objects {
        w.place_objects(areas[k % 4], 1, &mut rng).unwrap();
    }
    let roles = [Role::Generalist, Role::Dropper, Role::Collector];
    for i in 0..s.robots {
        w.place_robot(Area::ALL[i % 4], roles[i % 3], &mut rng)
            .unwrap();
    }
    w
}

/// Commands that depend on the readings, the robot and the step: mostly forward, so robots
/// meet, push, pick, carry and jam.
fn command(inputs: &[f64; sim::N_INPUTS], robot: usize, step: usize) -> Command {
    let turn = inputs[3] - inputs[4] + inputs[8] - inputs[14] + 0.2 * inputs[19];
    let phase = ((robot * 7 + step / 15) % 5) as f64 - 2.0;
    Command {
        linear: 1.0 - 0.5 * inputs[0].max(inputs[6]),
        angular: 0.3 * phase + turn,
    }
}

/// Runs the scenario on `w`: the hash of every reading, noise-free IR hit and state bit of
/// every step.
fn run(s: &Scenario, mut w: World) -> u64 {
    let mut h = Fnv::new();
    let mut cmds = vec![Command::default(); s.robots];
    for step in 0..s.steps {
        for (i, c) in cmds.iter_mut().enumerate() {
            let inputs = w.observe(i);
            inputs.iter().for_each(|v| h.word(v.to_bits()));
            *c = command(&inputs, i, step);
        }
        w.step(&cmds);
        for r in w.robots() {
            let (c, s) = r.heading_vector();
            for v in [r.x, r.y, r.theta, r.v, r.omega, c, s] {
                h.word(v.to_bits());
            }
            h.word(r.held.map_or(u64::MAX, |k| k as u64));
        }
        for o in w.objects() {
            for v in [o.x, o.y, o.slide_speed] {
                h.word(v.to_bits());
            }
            h.word(o.held_by.map_or(u64::MAX, |i| i as u64));
        }
        for i in 0..s.robots {
            for d in w.ir_hits(i) {
                h.word(d.map_or(u64::MAX, f64::to_bits));
            }
        }
    }
    h.0
}

/// The configurations a scenario runs under. Small worlds (`every`): every combination of
/// the speed-ups each broad phase uses (the others stay on): all pairs 2^6, the grid 2^7.
/// Large worlds: all on, each one off alone, and all off (the random worlds of
/// `broad_phase.rs` draw further combinations).
fn configurations(every: bool) -> Vec<(BroadPhase, SpeedUps)> {
    let mut out = Vec::new();
    for bp in [BroadPhase::AllPairs, BroadPhase::Grid] {
        let switches = if bp == BroadPhase::Grid { 7 } else { 6 };
        let all = (1u32 << switches) - 1;
        let combinations: Vec<u32> = if every {
            (0..=all).collect()
        } else {
            std::iter::once(0)
                .chain((0..switches).map(|k| 1 << k))
                .chain([all])
                .collect()
        };
        for bits in combinations {
            let on = |k: u32| bits & (1 << k) == 0;
            let mut s = SpeedUps {
                v3: on(0),
                ir_prefilter: on(1),
                lidar_near_bearing: on(2),
                turn_memo: on(3),
                ..SpeedUps::ALL
            };
            if bp == BroadPhase::Grid {
                s.neighbour_lists = on(4);
                s.woken_sets = on(5);
                s.pass_journal = on(6);
            } else {
                s.clearance = on(4);
                s.settled_objects = on(5);
            }
            out.push((bp, s));
        }
    }
    out
}

/// The hash of each scenario under every configuration of the speed-ups; every one must
/// agree, and (unless blessing) equal the frozen value.
#[test]
fn frozen_hashes_of_state_and_readings() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/expected.txt");
    let bless = std::env::var_os("ATTA_BLESS").is_some_and(|v| v == "1");
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    let expected: Vec<(&str, &str)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.split_once(' '))
        .collect();
    let mut got = Vec::new();
    for s in &SCENARIOS {
        let base = build(s);
        let mut hashes = Vec::new();
        for (bp, speed_ups) in configurations(s.robots <= 2) {
            let mut w = base.clone();
            w.set_broad_phase(bp);
            w.set_speed_ups(speed_ups);
            hashes.push((format!("{bp:?} {speed_ups:?}"), run(s, w)));
        }
        let (first_name, first) = hashes[0].clone();
        for (what, hash) in &hashes {
            assert_eq!(
                *hash, first,
                "{}: {what} gives {hash:016x}, {first_name} {first:016x}",
                s.name
            );
        }
        let hex = format!("{first:016x}");
        if !bless {
            let want = expected.iter().find(|(n, _)| *n == s.name).map(|e| e.1);
            assert_eq!(
                want,
                Some(hex.as_str()),
                "{}: the frozen hash in {} differs from this run's. If the model is meant \
                 to change, re-bless on purpose: ATTA_BLESS=1 cargo test --release -p \
                 atta-sim --test golden (docs/testing.md)",
                s.name,
                path.display()
            );
        }
        got.push(format!("{} {hex}", s.name));
    }
    if bless {
        let body = format!(
            "# Frozen hashes of tests/golden.rs (FNV-1a of every reading and state bit of\n\
             # every step). Rewritten only by ATTA_BLESS=1, on purpose (docs/testing.md).\n{}\n",
            got.join("\n")
        );
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, body).unwrap();
    }
}
