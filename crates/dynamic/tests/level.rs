//! The dynamic level against the kinematic level's geometry and rules: sensors in static
//! scenes, the slope, the grasp, the drive, determinism.

use dynamic::{DynamicParams, World};
use sim::{Area, ArenaParams, Command, Pose, RobotParams, Role, SensorParams, WorldConfig};

fn config(noise: bool) -> WorldConfig {
    let sensors = if noise {
        SensorParams::default()
    } else {
        SensorParams::default().noiseless()
    };
    WorldConfig::new(ArenaParams::default(), RobotParams::default(), sensors).unwrap()
}

fn kinematic(noise: bool, robots: &[(f64, f64, f64)], objects: &[(f64, f64)]) -> sim::World {
    let mut w = sim::World::new(config(noise), 99);
    for &(x, y) in objects {
        w.add_object(x, y).unwrap();
    }
    for &(x, y, theta) in robots {
        w.add_robot(Pose { x, y, theta }, Role::Generalist).unwrap();
    }
    w
}

/// Robot poses (x, y, θ) and object centres of a scene.
type Scene = (Vec<(f64, f64, f64)>, Vec<(f64, f64)>);

/// Static scenes: walls near, robots near, objects in front of IR rays, on flat ground.
fn scenes() -> Vec<Scene> {
    vec![
        // Facing the nest wall 0.3 m away, an object to its right.
        (vec![(0.471, 2.0, std::f64::consts::PI)], vec![(0.6, 1.65)]),
        // In a corner, turned 30°.
        (vec![(0.25, 0.3, 0.52)], vec![]),
        // Two robots face to face, 0.15 m apart, an object beside them.
        (
            vec![(1.0, 2.0, 0.0), (1.492, 2.0, std::f64::consts::PI)],
            vec![(1.25, 2.4)],
        ),
        // Three robots around one in the cache, objects all around it.
        (
            vec![
                (2.0, 2.0, 1.0),
                (2.0, 2.6, -2.0),
                (1.6, 1.7, 0.3),
                (2.25, 1.3, 2.9),
            ],
            vec![(2.35, 2.05), (1.75, 2.25), (2.2, 1.75)],
        ),
        // Near the side wall in the cache.
        (vec![(1.9, 3.7, 1.2)], vec![(2.2, 3.6), (1.7, 3.3)]),
    ]
}

#[test]
fn ir_and_lidar_in_static_scenes_equal_the_kinematic_readings() {
    let params = DynamicParams::default();
    let mut hits = 0;
    for noise in [false, true] {
        for (robots, objects) in scenes() {
            let mut k = kinematic(noise, &robots, &objects);
            let mut d = World::from_kinematic(&k, &params, 99);
            for i in 0..robots.len() {
                let a = k.observe(i);
                let b = d.observe(i);
                for (j, (x, y)) in a.iter().zip(&b).enumerate() {
                    assert!(
                        (x - y).abs() <= 1e-9,
                        "robot {i} input {j}: kinematic {x}, dynamic {y} ({robots:?})"
                    );
                    if j < 15 && *x > 0.0 && *x < 1.0 {
                        hits += 1;
                    }
                }
                // Noise-free hit distances too.
                for (p, q) in k.ir_hits(i).iter().zip(d.ir_hits(i)) {
                    match (p, q) {
                        (Some(p), Some(q)) => assert!((p - q).abs() <= 1e-9, "{p} {q}"),
                        (None, None) => {}
                        _ => panic!("robot {i}: IR hit {p:?} vs {q:?}"),
                    }
                }
            }
        }
    }
    // The scenes exercise many readings strictly between the extremes.
    assert!(hits > 60, "{hits}");
}

#[test]
fn a_wall_half_a_metre_ahead_reads_half_in_the_front_lidar_sector() {
    let k = kinematic(false, &[(7.0, 2.0, 0.0)], &[]);
    let d = World::from_kinematic(&k, &DynamicParams::default(), 1);
    let r = d.lidar_ranges(0);
    assert!((r[0] - 0.5).abs() < 1e-12, "{r:?}");
    // Objects are invisible to the LiDAR, visible to the IR.
    let k = kinematic(false, &[(5.0, 2.0, 0.0)], &[(5.35, 2.0)]);
    let mut d = World::from_kinematic(&k, &DynamicParams::default(), 1);
    assert_eq!(d.lidar_ranges(0), [1.0; 8]);
    assert!(d.ir_hits(0)[3].is_some(), "{:?}", d.ir_hits(0));
    assert!(d.observe(0)[3] > 0.0);
}

/// Runs `seconds` of world time, robot 0 obeying `command`.
fn run(w: &mut World, seconds: f64, command: impl Fn(&World) -> Command) {
    let steps = (seconds / w.config().robot().control_period).round() as u64;
    for _ in 0..steps {
        let c = command(w);
        w.step(&[c]);
    }
}

#[test]
fn a_released_object_on_the_slope_reaches_the_cache() {
    let params = DynamicParams::default();
    // Free objects at rest, from the top to the bottom of the slope.
    for x in [6.35, 5.0, 3.5] {
        let k = kinematic(false, &[], &[(x, 2.0)]);
        let mut d = World::from_kinematic(&k, &params, 1);
        let steps = (30.0 / 0.1) as u64;
        for _ in 0..steps {
            d.step(&[]);
        }
        let [ox, oy, _] = d.object_position(0);
        assert_eq!(
            d.count_in(Area::Cache),
            1,
            "object from x = {x} ended at ({ox}, {oy})"
        );
        assert!((oy - 2.0).abs() < 0.05, "it slid straight down: y = {oy}");
    }
    // A dropper picks an object in the source, drives down, releases it on the slope
    // (its drop area) and stops: the object slides into the cache.
    let mut k = sim::World::new(config(false), 3);
    k.add_object(6.75, 2.0).unwrap();
    k.add_robot(
        Pose {
            x: 7.03,
            y: 2.0,
            theta: std::f64::consts::PI,
        },
        Role::Dropper,
    )
    .unwrap();
    let mut d = World::from_kinematic(&k, &params, 3);
    d.step(&[Command {
        linear: 0.0,
        angular: 0.0,
    }]);
    assert_eq!(d.held(0), Some(0), "picked at the end of the first step");
    run(&mut d, 40.0, |w| {
        if w.held(0).is_some() {
            Command {
                linear: 1.0,
                angular: 0.0,
            }
        } else {
            Command::default()
        }
    });
    assert_eq!(d.held(0), None);
    assert_eq!(d.count_in(Area::Cache), 1, "{:?}", d.object_position(0));
    let x = d.robot_pose(0).x;
    assert!(
        x < 6.5 && x > 5.5,
        "the dropper stopped on the slope after releasing: {x}"
    );
}

#[test]
fn a_robot_reaches_top_speed_on_flat_ground_and_climbs_the_slope_slower() {
    let params = DynamicParams::default();
    // Flat: from rest, full speed ahead for 2 s along the cache.
    let k = kinematic(false, &[(1.7, 1.0, std::f64::consts::FRAC_PI_2)], &[]);
    let mut d = World::from_kinematic(&k, &params, 1);
    let go = |_: &World| Command {
        linear: 1.0,
        angular: 0.0,
    };
    run(&mut d, 2.0, go);
    let v = d.robot_speed(0);
    assert!((v - 0.31).abs() < 0.01, "flat speed {v}");
    let moved_flat = d.robot_pose(0).y - 1.0;
    // Uphill from the cache onto the slope: it gains height and covers less ground in the
    // same time than on the flat (its motors need torque against gravity).
    let k = kinematic(false, &[(2.8, 2.0, 0.0)], &[]);
    let mut d = World::from_kinematic(&k, &params, 1);
    run(&mut d, 2.0, go);
    let moved_up = d.robot_pose(0).x - 2.8;
    assert!(d.robot_base_z(0) > 0.03, "{}", d.robot_base_z(0));
    assert!(
        moved_up < moved_flat,
        "uphill {moved_up} vs flat {moved_flat}"
    );
    assert!(
        moved_up > 0.5 * moved_flat,
        "uphill {moved_up} vs flat {moved_flat}"
    );
    // Turning on the spot at full rate: about ω_max.
    let k = kinematic(false, &[(1.0, 2.0, 0.0)], &[]);
    let mut d = World::from_kinematic(&k, &params, 1);
    run(&mut d, 1.0, |_| Command {
        linear: 0.0,
        angular: 1.0,
    });
    let theta = d.robot_pose(0).theta;
    assert!(theta > 1.5 && theta < 1.9, "turned {theta} rad in 1 s");
}

/// The bits of an episode from placement seed `seed`: every reading, robot pose and
/// object position of 300 control steps of two robots driven by their readings.
fn episode_trace(seed: u64) -> Vec<u64> {
    let params = DynamicParams::default();
    let mut k = sim::World::new(config(true), seed);
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
    k.place_objects(Area::Source, 7, &mut rng).unwrap();
    k.place_robot(Area::Nest, Role::Generalist, &mut rng)
        .unwrap();
    k.place_robot(Area::Source, Role::Generalist, &mut rng)
        .unwrap();
    let mut d = World::from_kinematic(&k, &params, seed);
    let mut trace = Vec::new();
    for t in 0..300 {
        let mut cmds = Vec::new();
        for i in 0..2 {
            let obs = d.observe(i);
            trace.extend(obs.iter().map(|v| v.to_bits()));
            cmds.push(Command {
                linear: 1.0 - obs[3] - obs[4],
                angular: (t as f64 * 0.07 + i as f64).sin(),
            });
        }
        d.step(&cmds);
        for i in 0..2 {
            let p = d.robot_pose(i);
            trace.extend([p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]);
        }
        for k in 0..d.object_count() {
            trace.extend(d.object_position(k).map(f64::to_bits));
        }
    }
    trace
}

/// FNV-1a over a trace's words.
fn fnv(trace: &[u64]) -> u64 {
    trace.iter().fold(0xcbf29ce484222325, |h, w| {
        w.to_le_bytes()
            .iter()
            .fold(h, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x100000001b3))
    })
}

/// The frozen hash of `episode_trace(8)`: every reading, pose and object position of a
/// 300-step two-robot episode at the dynamic level. A change that moves any bit of the
/// dynamic level fails here; re-bless only on purpose (put the printed value here and say
/// so in the commit).
const EPISODE_8_HASH: u64 = 0x7eab2aae28df6b4e;

#[test]
fn an_episode_keeps_its_frozen_hash() {
    let h = fnv(&episode_trace(8));
    assert_eq!(h, EPISODE_8_HASH, "dynamic episode hash is now {h:#018x}");
}

#[test]
fn an_episode_is_identical_when_re_run_and_on_any_thread() {
    let a = episode_trace(8);
    assert!(a.len() > 300 * 40);
    assert_eq!(a, episode_trace(8));
    assert_ne!(a, episode_trace(9));
    // Worlds stepped at once on 1 and on 2 threads give the same bits as alone.
    let run = |threads: usize| {
        use rayon::prelude::*;
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                (5..9)
                    .into_par_iter()
                    .map(episode_trace)
                    .collect::<Vec<_>>()
            })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one[3], a);
    // Frozen: a change of the dynamic level's results shows here (re-bless on purpose).
    assert_eq!(fnv(&a), 9127435997294848846, "trace hash");
}

/// A kinematic world of `cfg` with these robots (generalists) and objects.
fn kinematic_with(
    cfg: WorldConfig,
    robots: &[(f64, f64, f64)],
    objects: &[(f64, f64)],
) -> sim::World {
    let mut w = sim::World::new(cfg, 99);
    for &(x, y) in objects {
        w.add_object(x, y).unwrap();
    }
    for &(x, y, theta) in robots {
        w.add_robot(Pose { x, y, theta }, Role::Generalist).unwrap();
    }
    w
}

#[test]
fn light_noise_and_occlusion_give_the_kinematic_readings_draw_for_draw() {
    // The default lights at (−0.1, 0.5), (−0.1, 2.0), (−0.1, 3.5). Robot 0 at (1.2, 0.5)
    // facing +y sees the nearest light to its left (bearing +90°: code 0.6) and the others
    // ahead-left; robot 1 at (0.55, 0.5) sits on its line of sight to the nearest light,
    // so with occlusion the farther lights (ahead) decide: front (0.2). Robot 1 faces +x
    // with every light behind it (0.8).
    let robots = [
        (1.2, 0.5, std::f64::consts::FRAC_PI_2),
        (0.55, 0.5, 0.0),
        (2.2, 3.2, 1.0),
    ];
    for (noise_deg, occlusion) in [(0.0, false), (0.0, true), (40.0, false), (40.0, true)] {
        let sensors = SensorParams {
            light_noise_deg: noise_deg,
            light_occlusion: occlusion,
            ..SensorParams::default()
        };
        let cfg =
            WorldConfig::new(ArenaParams::default(), RobotParams::default(), sensors).unwrap();
        let mut k = kinematic_with(cfg.clone(), &robots, &[]);
        let mut d = World::from_kinematic(&k, &DynamicParams::default(), 99);
        if noise_deg == 0.0 {
            let light = |w: &mut World, i| w.observe(i)[sim::sensors::LIGHT];
            assert_eq!(light(&mut d, 0), if occlusion { 0.2 } else { 0.6 });
            assert_eq!(light(&mut d, 1), 0.8);
            d = World::from_kinematic(&k, &DynamicParams::default(), 99);
        }
        let mut codes = std::collections::BTreeSet::new();
        // Many readings: the noise draws stay in step (IR, LiDAR, ground, light).
        for _ in 0..40 {
            for i in 0..robots.len() {
                let a = k.observe(i);
                let b = d.observe(i);
                for (j, (x, y)) in a.iter().zip(&b).enumerate() {
                    assert!(
                        (x - y).abs() <= 1e-9,
                        "{noise_deg}° {occlusion}: robot {i} input {j}: kinematic {x}, dynamic {y}"
                    );
                }
                codes.insert((i, (b[sim::sensors::LIGHT] * 10.0).round() as i64));
            }
        }
        // Without noise each robot always reads one code; 40° of noise moves robot 0's
        // bearing (near a quantisation border) across it.
        let robot0 = codes.iter().filter(|(i, _)| *i == 0).count();
        assert_eq!(robot0 > 1, noise_deg > 0.0, "{codes:?}");
    }
}

#[test]
fn the_grasp_cone_is_the_kinematic_levels() {
    // A generalist in the source, an object at 60° to its left within reach: picked with
    // the default ±90° cone and with 75°, not with 45° (the kinematic level agrees).
    let (rx, ry) = (7.0, 2.0);
    let d0 = 0.171 + 0.1 + 0.01;
    let bearing = 60f64.to_radians();
    let object = (rx + d0 * bearing.cos(), ry + d0 * bearing.sin());
    for (half, picks) in [(90.0, true), (75.0, true), (45.0, false)] {
        let robot = RobotParams {
            grasp_half_angle_deg: half,
            ..RobotParams::default()
        };
        let cfg = WorldConfig::new(
            ArenaParams::default(),
            robot,
            SensorParams::default().noiseless(),
        )
        .unwrap();
        let mut k = kinematic_with(cfg, &[(rx, ry, 0.0)], &[object]);
        let mut d = World::from_kinematic(&k, &DynamicParams::default(), 1);
        let stop = [Command {
            linear: 0.0,
            angular: 0.0,
        }];
        d.step(&stop);
        k.step(&stop);
        assert_eq!(d.held(0).is_some(), picks, "dynamic, half-angle {half}°");
        assert_eq!(
            k.robots()[0].held.is_some(),
            picks,
            "kinematic, half-angle {half}°"
        );
    }
}
