//! The grid broad phase gives the same bits as the all-pairs code: random worlds of 1–300
//! robots (fixed seeds, so every run tests the same worlds), each copy with a random
//! combination of the speed-ups, stepped side by side with the sensors read every step; and a large grid world keeps the invariants and is
//! deterministic.

mod common;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::{
    Area, ArenaParams, BroadPhase, Command, RobotParams, Role, SensorParams, SpeedUps, World,
    WorldConfig,
};

/// The speed-ups whose bits are set in `bits` (bit 0: v3, 1: clearance, 2: neighbour
/// lists, 3: woken sets, 4: pass journal, 5: IR prefilter, 6: LiDAR near bearing, 7: turn
/// memo, 8: settled objects).
fn speed_ups(bits: u16) -> SpeedUps {
    let on = |k: u32| bits & (1 << k) != 0;
    SpeedUps {
        v3: on(0),
        clearance: on(1),
        neighbour_lists: on(2),
        woken_sets: on(3),
        pass_journal: on(4),
        ir_prefilter: on(5),
        lidar_near_bearing: on(6),
        turn_memo: on(7),
        settled_objects: on(8),
    }
}

/// A world `width_per_robot` m wide per robot with `objects_per_robot` objects per robot,
/// robots spread over all four areas with every role, objects in the source, the slope
/// and the cache (so they slide, get pushed and picked).
fn swarm(seed: u64, robots: usize, width_per_robot: f64, objects_per_robot: f64) -> World {
    let width = (width_per_robot * robots as f64).max(1.0);
    let cfg = WorldConfig::new(
        ArenaParams::default().with_width(width),
        RobotParams::default(),
        SensorParams::default(),
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut w = World::new(cfg, seed ^ 0x5eed);
    let objects = (objects_per_robot * robots as f64).round() as usize;
    let areas = [Area::Source, Area::Source, Area::Slope, Area::Cache];
    for k in 0..objects {
        w.place_objects(areas[k % 4], 1, &mut rng).unwrap();
    }
    let roles = [Role::Generalist, Role::Dropper, Role::Collector];
    for i in 0..robots {
        w.place_robot(Area::ALL[i % 4], roles[i % 3], &mut rng)
            .unwrap();
    }
    w
}

/// Commands that depend on the readings (so a sensor difference shows up in the motion)
/// and on the robot and step, mostly forward so that robots meet, push and jam.
fn command(inputs: &[f64; sim::N_INPUTS], robot: usize, step: usize) -> Command {
    let turn = inputs[3] - inputs[4] + inputs[8] - inputs[14];
    let phase = ((robot * 7 + step / 15) % 5) as f64 - 2.0;
    Command {
        linear: 1.0 - 0.5 * inputs[0].max(inputs[6]),
        angular: 0.3 * phase + turn,
    }
}

fn bits_of(w: &World) -> Vec<u64> {
    let mut v = Vec::new();
    for r in w.robots() {
        v.extend([r.x, r.y, r.theta, r.v, r.omega].map(f64::to_bits));
        let (c, s) = r.heading_vector();
        v.extend([
            c.to_bits(),
            s.to_bits(),
            r.held.map_or(u64::MAX, |k| k as u64),
        ]);
    }
    for o in w.objects() {
        v.extend([o.x, o.y, o.slide_speed].map(f64::to_bits));
        v.push(o.held_by.map_or(u64::MAX, |i| i as u64));
    }
    v
}

/// Steps an all-pairs and a grid copy of the same world side by side, each with the
/// speed-ups of `switches` (all pairs, grid); every reading and every state bit must agree.
fn same_bits_with(
    seed: u64,
    robots: usize,
    width_per_robot: f64,
    objects: f64,
    steps: usize,
    switches: (u16, u16),
) {
    let mut a = swarm(seed, robots, width_per_robot, objects);
    let mut g = a.clone();
    a.set_broad_phase(BroadPhase::AllPairs);
    g.set_broad_phase(BroadPhase::Grid);
    a.set_speed_ups(speed_ups(switches.0));
    g.set_speed_ups(speed_ups(switches.1));
    assert!(!a.uses_grid() && g.uses_grid());
    let mut cmds = vec![Command::default(); robots];
    for step in 0..steps {
        for (i, c) in cmds.iter_mut().enumerate() {
            let (ia, ig) = (a.observe(i), g.observe(i));
            assert_eq!(
                ia.map(f64::to_bits),
                ig.map(f64::to_bits),
                "readings of robot {i} at step {step} (seed {seed}, {robots} robots)"
            );
            *c = command(&ia, i, step);
        }
        a.step(&cmds);
        g.step(&cmds);
        assert!(
            bits_of(&a) == bits_of(&g),
            "state after step {step} (seed {seed}, {robots} robots, {width_per_robot} m per robot)"
        );
        // The noise-free IR hits replays draw: the grid's candidates give the same ones.
        for i in 0..robots {
            let bits = |h: [Option<f64>; 7]| h.map(|d| d.map(f64::to_bits));
            assert_eq!(
                bits(a.ir_hits(i)),
                bits(g.ir_hits(i)),
                "IR hits of robot {i} after step {step} (seed {seed}, {robots} robots)"
            );
        }
    }
}

/// `same_bits_with` every speed-up on.
fn same_bits(seed: u64, robots: usize, width_per_robot: f64, objects: f64, steps: usize) {
    same_bits_with(
        seed,
        robots,
        width_per_robot,
        objects,
        steps,
        (u16::MAX, u16::MAX),
    );
}

#[test]
fn grid_equals_all_pairs_bit_for_bit_in_random_worlds() {
    // Each world runs with its own random combination of speed-ups on each copy.
    // A fixed-seed runner: the same 48 worlds on every run.
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 48,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    let strategy = (
        any::<u64>(),
        1usize..=300,
        0.5f64..2.5,
        0.5f64..4.0,
        20usize..60,
        any::<(u16, u16)>(),
    );
    runner
        .run(
            &strategy,
            |(seed, robots, width, objects, steps, switches)| {
                same_bits_with(seed, robots, width, objects, steps, switches);
                Ok(())
            },
        )
        .unwrap();
}

/// Steps the worlds side by side; every reading and state bit must agree with `a`'s.
fn step_alike(worlds: &mut [World], steps: usize, what: &str) {
    let robots = worlds[0].robots().len();
    let mut cmds = vec![Command::default(); robots];
    for step in 0..steps {
        for (i, c) in cmds.iter_mut().enumerate() {
            let first = worlds[0].observe(i);
            for w in &mut worlds[1..] {
                assert_eq!(
                    first.map(f64::to_bits),
                    w.observe(i).map(f64::to_bits),
                    "readings of robot {i} at step {step} ({what})"
                );
            }
            *c = command(&first, i, step);
        }
        for w in worlds.iter_mut() {
            w.step(&cmds);
        }
        for w in &worlds[1..] {
            assert!(
                bits_of(&worlds[0]) == bits_of(w),
                "state after step {step} ({what})"
            );
        }
    }
}

#[test]
fn auto_switches_from_all_pairs_to_the_grid_mid_episode_with_the_same_bits() {
    // `Auto` picks the all-pairs or the grid copy of the step and the sensors once per
    // call; a world that grows past the threshold between steps must switch copies and
    // still agree with both fixed broad phases.
    let start = swarm(21, 2, 2.0, 3.5);
    assert!(start.robots().len() + start.objects().len() < sim::GRID_MIN_BODIES);
    let mut worlds = [start.clone(), start.clone(), start];
    worlds[1].set_broad_phase(BroadPhase::AllPairs);
    worlds[2].set_broad_phase(BroadPhase::Grid);
    assert!(!worlds[0].uses_grid() && !worlds[1].uses_grid() && worlds[2].uses_grid());
    step_alike(&mut worlds, 150, "2 robots, before growing");
    for w in &mut worlds {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        w.place_objects(Area::Source, 12, &mut rng).unwrap();
        w.place_objects(Area::Cache, 4, &mut rng).unwrap();
    }
    assert!(worlds[0].robots().len() + worlds[0].objects().len() >= sim::GRID_MIN_BODIES);
    assert!(worlds[0].uses_grid() && !worlds[1].uses_grid() && worlds[2].uses_grid());
    step_alike(&mut worlds, 300, "2 robots, after growing");
}

#[test]
fn grid_equals_all_pairs_in_a_crowded_jam() {
    // Dense: 0.4 m of width per robot and 4 objects per robot, long enough for robots to
    // carry, drop, jam and push objects into each other and the walls.
    same_bits(11, 60, 0.4, 4.0, 250);
    same_bits(12, 2, 2.0, 3.5, 300);
    same_bits(13, 1, 2.0, 7.0, 300);
}

fn check_invariants(w: &World, objects: usize) {
    let cfg = w.config();
    let (lx, ly) = (cfg.arena().length, cfg.arena().width);
    let (rr, ro) = (cfg.robot().radius, cfg.arena().object_radius);
    const TOL: f64 = 1e-6;
    assert_eq!(w.objects().len(), objects);
    assert_eq!(w.objects_per_area().iter().sum::<usize>(), objects);
    let mut circles: Vec<(f64, f64, f64, Option<usize>)> = Vec::new();
    for (i, r) in w.robots().iter().enumerate() {
        circles.push((r.x, r.y, rr, Some(i)));
        if let Some(k) = r.held {
            assert_eq!(w.objects()[k].held_by, Some(i));
        }
    }
    circles.extend(w.objects().iter().map(|o| (o.x, o.y, ro, o.held_by)));
    for &(x, y, r, _) in &circles {
        assert!(
            x.is_finite() && y.is_finite(),
            "non-finite position ({x}, {y})"
        );
        assert!(
            x - r >= -TOL && x + r <= lx + TOL && y - r >= -TOL && y + r <= ly + TOL,
            "outside the arena: ({x}, {y}) r {r}"
        );
    }
    // Sorted by y, so only nearby pairs are compared.
    circles.sort_by(|a, b| a.1.total_cmp(&b.1));
    for a in 0..circles.len() {
        for b in a + 1..circles.len() {
            let (ax, ay, ar, ao) = circles[a];
            let (bx, by, br, bo) = circles[b];
            if by - ay > ar + br {
                break;
            }
            if ao.is_some() && ao == bo {
                continue;
            }
            let d = (ax - bx).hypot(ay - by);
            // The documented bounds (docs/model.md): 1e-6 m between two robots or two
            // free objects; a robot and an object (or a held and another object) up to
            // the contact solver's 1.5e-2 m.
            let same_kind = ar == br && (ar == rr || (ao.is_none() && bo.is_none()));
            let tol = if same_kind { TOL } else { 1.5e-2 };
            assert!(
                d >= ar + br - tol,
                "overlap {} at ({ax}, {ay})",
                ar + br - d
            );
        }
    }
}

#[test]
fn large_grid_world_keeps_the_invariants_and_is_deterministic() {
    let robots = 1000;
    let run = || {
        let mut w = swarm(99, robots, 0.5, 3.5);
        assert!(w.uses_grid(), "a 1000-robot world uses the grid by default");
        let objects = w.objects().len();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut cmds = vec![Command::default(); robots];
        let mut readings = Vec::new();
        for step in 0..60 {
            for (i, c) in cmds.iter_mut().enumerate() {
                let r = w.observe(i);
                readings.extend(r.map(f64::to_bits));
                *c = if step % 40 < 30 {
                    command(&r, i, step)
                } else {
                    Command {
                        linear: rng.random_range(-1.0..1.0),
                        angular: rng.random_range(-1.0..1.0),
                    }
                };
            }
            w.step(&cmds);
            if step % 20 == 19 {
                check_invariants(&w, objects);
            }
        }
        (bits_of(&w), readings)
    };
    let (first, r1) = run();
    let (second, r2) = run();
    assert!(first == second, "same seed, different final state");
    assert!(r1 == r2, "same seed, different readings");
}

#[test]
fn switching_the_broad_phase_back_and_forth_keeps_the_bits() {
    // Grid, then all pairs (the grid goes stale while bodies move without it), then the
    // grid again with the same bodies: the grid must be rebuilt, not reused.
    let start = swarm(31, 30, 0.8, 2.0);
    let mut worlds = [start.clone(), start];
    worlds[0].set_broad_phase(BroadPhase::AllPairs);
    worlds[1].set_broad_phase(BroadPhase::Grid);
    step_alike(&mut worlds, 40, "grid");
    worlds[1].set_broad_phase(BroadPhase::AllPairs);
    step_alike(&mut worlds, 40, "grid set to all pairs");
    worlds[1].set_broad_phase(BroadPhase::Grid);
    assert!(worlds[1].uses_grid());
    step_alike(&mut worlds, 60, "all pairs set back to the grid");
}
