//! Sensor readings against values computed from geometry (noise off unless stated).

mod common;
use common::*;
use rand::SeedableRng;
use sim::sensors::{GRASP, GROUND, IR, LIDAR, LIGHT};
use sim::{Pose, Role, SensorParams, World, WorldConfig};
use std::f64::consts::PI;

#[test]
fn wall_half_a_metre_ahead_reads_half_in_front_lidar_sector_and_ir_sees_nothing() {
    let mut w = world();
    // Facing +x, 0.5 m from the far wall x = 7.5, mid-width.
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    let s = w.observe(0);
    assert!((s[LIDAR] - 0.5).abs() < 1e-12, "front sector {}", s[LIDAR]);
    // ±45° sectors: the wall's nearest point inside the sector is at 22.5° off the normal.
    let diag = 0.5 / (22.5f64.to_radians()).cos();
    assert!((s[LIDAR + 1] - diag).abs() < 1e-12);
    assert!((s[LIDAR + 7] - diag).abs() < 1e-12);
    // Sideways and behind: nothing within 1 m (walls 2 m away, back wall 7 m).
    assert_eq!(s[LIDAR + 2], 1.0);
    assert_eq!(s[LIDAR + 4], 1.0);
    assert_eq!(s[LIDAR + 6], 1.0);
    // The wall is 0.5 − 0.171 = 0.329 m from the body edge, beyond the 0.2 m IR range.
    for k in 0..7 {
        assert_eq!(s[IR + k], 0.0, "ray {k}");
    }
}

#[test]
fn a_lidar_range_that_is_not_a_power_of_two_scales_readings_by_it() {
    // The default 1 m range divides by multiplying with its exact reciprocal; any other
    // range takes the division. The scene of the test above with a 1.5 m range.
    let cfg = WorldConfig::new(
        sim::ArenaParams::default(),
        sim::RobotParams::default(),
        SensorParams {
            lidar_range: 1.5,
            ..SensorParams::default().noiseless()
        },
    )
    .unwrap();
    let mut w = World::new(cfg, 1);
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    let s = w.observe(0);
    assert!(
        (s[LIDAR] - 0.5 / 1.5).abs() < 1e-12,
        "front sector {}",
        s[LIDAR]
    );
    let diag = 0.5 / (22.5f64.to_radians()).cos();
    assert!((s[LIDAR + 1] - diag / 1.5).abs() < 1e-12);
    // Sideways the side walls are 2 m away, but the far wall is within 1.5 m at the
    // sectors' 67.5° edges; behind, 7 m: the cap.
    let edge = 0.5 / (67.5f64.to_radians()).cos();
    assert!(
        (s[LIDAR + 2] - edge / 1.5).abs() < 1e-12,
        "side {}",
        s[LIDAR + 2]
    );
    assert!((s[LIDAR + 6] - edge / 1.5).abs() < 1e-12);
    assert_eq!(s[LIDAR + 4], 1.0);
}

#[test]
fn object_a_tenth_of_a_metre_before_the_front_ray_reads_exp_minus_2_72() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 5.0,
            y: 2.0,
            theta: 0.3,
        },
        Role::Dropper,
    )
    .unwrap();
    // Put the object on the −3° ray (s4), its edge 0.1 m from the body edge.
    let a = 0.3 + (-3.0f64).to_radians();
    let d = R + 0.1 + RO;
    w.add_object(5.0 + d * a.cos(), 2.0 + d * a.sin()).unwrap();
    let s = w.observe(0);
    assert!(
        (s[IR + 3] - (-2.72f64).exp()).abs() < 1e-9,
        "got {}",
        s[IR + 3]
    );
    assert_eq!(s[IR], 0.0);
    assert_eq!(s[IR + 6], 0.0);
}

#[test]
fn wall_within_ir_range_is_seen_by_the_facing_ray() {
    let mut w = world();
    // Facing −y with the body edge 0.05 m from the wall y = 0: ray s4 (−3°) hits at
    // 0.05 / cos 3° from its origin on the edge.
    w.add_robot(
        Pose {
            x: 4.0,
            y: R + 0.05,
            theta: -PI / 2.0,
        },
        Role::Dropper,
    )
    .unwrap();
    let s = w.observe(0);
    let a = 3f64.to_radians();
    let origin_y = R + 0.05 - R * a.cos();
    let d = origin_y / a.cos();
    assert!((s[IR + 3] - (-27.2 * d).exp()).abs() < 1e-9);
}

#[test]
fn objects_are_invisible_to_the_lidar_but_robots_are_not() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 4.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_object(4.5, 2.0).unwrap();
    let s = w.observe(0);
    assert_eq!(s[LIDAR], 1.0);
    // A robot 0.6 m ahead: its near edge is 0.6 − 0.171 from our centre.
    let mut w = world();
    w.add_robot(
        Pose {
            x: 4.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 4.6,
            y: 2.0,
            theta: 1.0,
        },
        Role::Dropper,
    )
    .unwrap();
    let s = w.observe(0);
    assert!((s[LIDAR] - (0.6 - R)).abs() < 1e-12);
    // Behind us for the other robot: its sector 4 (180°).
    let s1 = w.observe(1);
    // The other robot faces 1 rad; we are at bearing π − 1 relative to it, which lies in
    // the 135° sector (3): [112.5°, 157.5°].
    assert!(
        (s1[LIDAR + 3] - (0.6 - R)).abs() < 1e-12,
        "{:?}",
        &s1[LIDAR..LIDAR + 8]
    );
}

#[test]
fn light_reads_front_facing_minus_x_and_back_facing_plus_x() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 4.0,
            y: 2.0,
            theta: PI,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 5.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 6.0,
            y: 2.0,
            theta: PI / 2.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: -PI / 2.0,
        },
        Role::Dropper,
    )
    .unwrap();
    assert_eq!(w.observe(0)[LIGHT], 0.2);
    assert_eq!(w.observe(1)[LIGHT], 0.8);
    // The left of a robot facing +y is −x, where the lights are: left (0.6); facing −y,
    // right (0.4).
    assert_eq!(w.observe(2)[LIGHT], 0.6);
    assert_eq!(w.observe(3)[LIGHT], 0.4);
}

#[test]
fn ground_sensors_read_the_area_under_them() {
    let mut w = world();
    // Centre at x = 1.55 facing +x: front sensors (x + 0.16) in the cache, the side
    // sensors (x + 0.06) too; facing −x: front sensors at 1.39 (nest), side at 1.49 (nest).
    w.add_robot(
        Pose {
            x: 1.55,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 1.55,
            y: 1.0,
            theta: PI,
        },
        Role::Collector,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 2.45,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    let a = w.observe(0);
    assert_eq!(&a[GROUND..GROUND + 4], &[0.4, 0.4, 0.4, 0.4]);
    let b = w.observe(1);
    assert_eq!(&b[GROUND..GROUND + 4], &[0.2, 0.2, 0.2, 0.2]);
    // x = 2.45: front sensors at 2.61 are on the slope, side sensors at 2.51 too.
    let c = w.observe(2);
    assert_eq!(&c[GROUND..GROUND + 4], &[0.6, 0.6, 0.6, 0.6]);
    let mut w = world();
    w.add_robot(
        Pose {
            x: 2.42,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    let d = w.observe(0);
    // Front at 2.58 (slope), side at 2.48 (cache).
    assert_eq!(&d[GROUND..GROUND + 4], &[0.6, 0.6, 0.4, 0.4]);
}

#[test]
fn ground_sensors_misread_fifteen_percent_with_distance_weights() {
    let mut w = World::new(WorldConfig::spec_default(), 99);
    // In the nest: wrong readings are cache : slope : source = 1 : 1/2 : 1/4.
    w.add_robot(
        Pose {
            x: 0.5,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    let mut counts = [0usize; 4];
    let n = 50_000;
    for _ in 0..n {
        let s = w.observe(0);
        for v in &s[GROUND..GROUND + 4] {
            let k = ((v / 0.2).round() as usize) - 1;
            counts[k] += 1;
        }
    }
    let total = (4 * n) as f64;
    let wrong = 1.0 - counts[0] as f64 / total;
    assert!((wrong - 0.15).abs() < 0.005, "misread rate {wrong}");
    let p = |k: usize| counts[k] as f64 / total;
    let norm = 1.0 + 0.5 + 0.25;
    assert!((p(1) - 0.15 / norm).abs() < 0.004, "cache {}", p(1));
    assert!((p(2) - 0.15 * 0.5 / norm).abs() < 0.003, "slope {}", p(2));
    assert!((p(3) - 0.15 * 0.25 / norm).abs() < 0.002, "source {}", p(3));
}

#[test]
fn noise_has_the_configured_spread() {
    let mut w = World::new(WorldConfig::spec_default(), 5);
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    let n = 20_000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..n {
        let v = w.observe(0)[LIDAR];
        sum += v;
        sum2 += v * v;
    }
    let mean = sum / n as f64;
    let sd = (sum2 / n as f64 - mean * mean).sqrt();
    assert!((mean - 0.5).abs() < 0.001, "mean {mean}");
    assert!((sd - 0.01).abs() < 0.0005, "sd {sd}");
}

#[test]
fn grasp_flag_is_one_while_carrying() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_object(7.0 + R + RO + 0.01, 2.0).unwrap();
    assert_eq!(w.observe(0)[GRASP], 0.0);
    w.step(&[]);
    assert_eq!(w.observe(0)[GRASP], 1.0);
}

#[test]
fn another_noise_seed_changes_the_readings_but_not_the_physics() {
    // Two noisy worlds, same placement and commands, different noise seeds.
    let make = |noise_seed: u64| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut w = World::new(WorldConfig::spec_default(), noise_seed);
        w.place_objects(sim::Area::Source, 7, &mut rng).unwrap();
        w.place_robot(sim::Area::Source, Role::Dropper, &mut rng)
            .unwrap();
        w
    };
    let (mut a, mut b) = (make(1), make(2));
    let mut readings_differ = 0;
    for k in 0..300 {
        let (ra, rb) = (a.observe(0), b.observe(0));
        if ra.iter().zip(&rb).any(|(x, y)| x.to_bits() != y.to_bits()) {
            readings_differ += 1;
        }
        // Commands that do not depend on the readings, so the physics may be compared.
        let cmd = [sim::Command {
            linear: 0.8,
            angular: if k % 60 < 30 { 0.6 } else { -0.4 },
        }];
        a.step(&cmd);
        b.step(&cmd);
    }
    assert!(
        readings_differ > 250,
        "only {readings_differ} of 300 readings differ"
    );
    assert_eq!(format!("{:?}", a.robots()), format!("{:?}", b.robots()));
    assert_eq!(format!("{:?}", a.objects()), format!("{:?}", b.objects()));
}

#[test]
fn light_quantisation_switches_at_45_and_135_degrees() {
    // At y = 2 the three lights (x = −0.1, y = 0.5, 2, 3.5) pull straight towards −x, so the
    // bearing is β = π − θ. Just inside and just outside each boundary.
    let eps = 1e-3;
    let q = PI / 4.0;
    let cases = [
        (q - eps, 0.2), // front, |β| ≤ 45°
        (-(q - eps), 0.2),
        (q + eps, 0.6),          // left
        (-(q + eps), 0.4),       // right
        (3.0 * q - eps, 0.6),    // still left
        (-(3.0 * q - eps), 0.4), // still right
        (3.0 * q + eps, 0.8),    // back, |β| ≥ 135°
        (-(3.0 * q + eps), 0.8),
    ];
    let mut w = world();
    for (i, (beta, _)) in cases.iter().enumerate() {
        w.add_robot(
            Pose {
                x: 1.0 + 0.5 * i as f64,
                y: 2.0,
                theta: PI - beta,
            },
            Role::Dropper,
        )
        .unwrap();
    }
    for (i, (beta, code)) in cases.iter().enumerate() {
        assert_eq!(w.observe(i)[LIGHT], *code, "β = {}°", beta.to_degrees());
    }
}

#[test]
fn ir_ignores_the_robots_own_held_object_and_sees_another_robots() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.2,
            y: 2.0,
            theta: PI,
        },
        Role::Dropper,
    )
    .unwrap();
    // In the source (where a dropper picks up), just ahead of it.
    w.add_object(7.2 - (R + RO + 0.01), 2.0).unwrap();
    // Free, just ahead: the front rays see it.
    assert!(w.observe(0)[IR + 3] > 0.5);
    w.step(&[]);
    assert_eq!(w.observe(0)[GRASP], 1.0);
    // Held: invisible to its own robot.
    assert_eq!(&w.observe(0)[IR..IR + 7], &[0.0; 7]);
    // Another robot facing the held object 0.05 m from its edge sees it (a physical body).
    let held_x = w.objects()[0].x;
    w.add_robot(
        Pose {
            x: held_x - RO - 0.05 - R,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    let front = w.observe(1)[IR + 3];
    assert!(
        (front - (-27.2f64 * 0.05).exp()).abs() < 0.02,
        "front IR of the other robot {front}"
    );
}

#[test]
fn ir_hits_are_the_distances_behind_noiseless_ir_readings() {
    // Geometry: the object on the −3° ray with its edge 0.1 m from the body edge.
    let mut w = world();
    w.add_robot(
        Pose {
            x: 5.0,
            y: 2.0,
            theta: 0.3,
        },
        Role::Dropper,
    )
    .unwrap();
    let a = 0.3 + (-3.0f64).to_radians();
    let d = R + 0.1 + RO;
    w.add_object(5.0 + d * a.cos(), 2.0 + d * a.sin()).unwrap();
    let hits = w.ir_hits(0);
    assert!((hits[3].unwrap() - 0.1).abs() < 1e-9, "{hits:?}");
    assert_eq!(hits[0], None);
    // Crowded random scenes: every ray's reading is exp(−decay·d) of its hit, or 0.
    let decay = SensorParams::default().ir_decay;
    let mut seen = 0;
    for seed in 0..20u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut w = world();
        w.place_objects(sim::Area::Cache, 7, &mut rng).unwrap();
        for _ in 0..3 {
            w.place_robot(sim::Area::Cache, Role::Collector, &mut rng)
                .unwrap();
        }
        for i in 0..3 {
            let hits = w.ir_hits(i);
            let s = w.observe(i);
            seen += hits.iter().flatten().count();
            for k in 0..7 {
                let expect = hits[k].map_or(0.0, |d| (-decay * d).exp());
                assert!(
                    (s[IR + k] - expect).abs() < 1e-12,
                    "seed {seed} robot {i} ray {k}"
                );
            }
        }
    }
    assert!(seen > 20, "the scenes should have IR hits ({seen})");
}

/// The range from a LiDAR at the origin, over directions at angle `off` or more from the
/// bearing of a robot `d` away, to that robot's body (`off` ≤ asin(r/d)): the ray at `off`
/// meets the circle at d·cos(off) − √(r² − d²·sin²(off)).
fn ray_at_offset(d: f64, off: f64) -> f64 {
    let perp = d * off.sin();
    d * off.cos() - (R * R - perp * perp).sqrt()
}

#[test]
fn a_robot_straddling_two_lidar_sectors_is_seen_by_both() {
    // docs/model.md: each sector reads the minimum range over *all* its directions, so a
    // robot whose body crosses a sector edge is seen by both sectors (a reading of only
    // the sector nearest its bearing would leave the other at 1).
    for bp in [sim::BroadPhase::AllPairs, sim::BroadPhase::Grid] {
        let mut w = world();
        w.set_broad_phase(bp);
        let me = Pose {
            x: 4.0,
            y: 2.0,
            theta: 0.3,
        };
        w.add_robot(me, Role::Dropper).unwrap();
        // 0.6 m away at 30° from the heading: in sector 1 (22.5°–67.5°), 7.5° past the
        // edge with sector 0; its body (half-width asin(r/d) = 16.6°) crosses that edge.
        let (d, bearing) = (0.6, 30f64.to_radians());
        let at = |b: f64, d: f64| Pose {
            x: me.x + d * (me.theta + b).cos(),
            y: me.y + d * (me.theta + b).sin(),
            theta: 0.0,
        };
        w.add_robot(at(bearing, d), Role::Dropper).unwrap();
        let s = w.observe(0);
        assert!((s[LIDAR + 1] - (d - R)).abs() < 1e-12, "{:?}", &s[LIDAR..]);
        let edge = ray_at_offset(d, 7.5f64.to_radians());
        assert!(
            (s[LIDAR] - edge).abs() < 1e-12,
            "sector 0 reads {} (expected {edge})",
            s[LIDAR]
        );
        // Every other sector's directions stay more than 16.6° from the bearing: 1.
        for k in 2..8 {
            assert_eq!(s[LIDAR + k], 1.0, "sector {k}: {:?}", &s[LIDAR..]);
        }
        // Exactly on the edge (22.5°): both sectors see the nearest point, d − r.
        let mut w = world();
        w.set_broad_phase(bp);
        w.add_robot(me, Role::Dropper).unwrap();
        w.add_robot(at(22.5f64.to_radians(), d), Role::Dropper)
            .unwrap();
        let s = w.observe(0);
        assert!((s[LIDAR] - (d - R)).abs() < 1e-12 && (s[LIDAR + 1] - (d - R)).abs() < 1e-12);
        // A robot close beside (0.35 m at 90°, body half-width asin(r/d) = 29.2°) spans
        // three sectors: 90° reads d − r, 45° and 135° its edge at 22.5° from the bearing.
        let mut w = world();
        w.set_broad_phase(bp);
        w.add_robot(me, Role::Dropper).unwrap();
        let d = 0.35;
        w.add_robot(at(90f64.to_radians(), d), Role::Dropper)
            .unwrap();
        let s = w.observe(0);
        assert!((s[LIDAR + 2] - (d - R)).abs() < 1e-12, "{:?}", &s[LIDAR..]);
        let edge = ray_at_offset(d, 22.5f64.to_radians());
        for k in [1, 3] {
            assert!(
                (s[LIDAR + k] - edge).abs() < 1e-12,
                "sector {k}: {:?}",
                &s[LIDAR..]
            );
        }
        for k in [0, 4, 5, 6, 7] {
            assert_eq!(s[LIDAR + k], 1.0, "sector {k}: {:?}", &s[LIDAR..]);
        }
    }
}

#[test]
fn a_long_ir_range_sees_bodies_more_than_a_metre_away() {
    // The readings' prefilter keeps a body whose centre is within range + both radii of
    // the robot's centre; beyond 1 m that limit's square is larger than the limit (an
    // IR range of 1.5 m, a decay of 2/m so the readings are far from 0). Mid-arena, every
    // wall more than range + radius away, so only the bodies can be seen.
    let cfg = WorldConfig::new(
        sim::ArenaParams::default(),
        sim::RobotParams::default(),
        SensorParams {
            ir_range: 1.5,
            ir_decay: 2.0,
            ..SensorParams::default().noiseless()
        },
    )
    .unwrap();
    for bp in [sim::BroadPhase::AllPairs, sim::BroadPhase::Grid] {
        let mut w = World::new(cfg.clone(), 1);
        w.set_broad_phase(bp);
        let me = Pose {
            x: 3.75,
            y: 2.0,
            theta: 0.0,
        };
        w.add_robot(me, Role::Dropper).unwrap();
        // An object on the −3° ray (s4), its edge 1.2 m from the body edge, and a robot on
        // the 34° ray (s6), its edge 1.1 m from the body edge.
        let on_ray = |deg: f64, d: f64| {
            let a = me.theta + deg.to_radians();
            (me.x + d * a.cos(), me.y + d * a.sin())
        };
        let (ox, oy) = on_ray(-3.0, R + 1.2 + RO);
        w.add_object(ox, oy).unwrap();
        let (rx, ry) = on_ray(34.0, R + 1.1 + R);
        w.add_robot(
            Pose {
                x: rx,
                y: ry,
                theta: 0.0,
            },
            Role::Collector,
        )
        .unwrap();
        let s = w.observe(0);
        assert!(
            (s[IR + 3] - (-2.0f64 * 1.2).exp()).abs() < 1e-9,
            "{bp:?}: s4 reads {}",
            s[IR + 3]
        );
        assert!(
            (s[IR + 5] - (-2.0f64 * 1.1).exp()).abs() < 1e-9,
            "{bp:?}: s6 reads {}",
            s[IR + 5]
        );
        let hits = w.ir_hits(0);
        for k in 0..7 {
            let expect = hits[k].map_or(0.0, |d| (-2.0 * d).exp());
            assert!((s[IR + k] - expect).abs() < 1e-12, "{bp:?}: ray {k}");
        }
    }
}

#[test]
fn a_robot_just_inside_the_lidar_range_is_seen() {
    // The LiDAR's square-root-free prefilter skips robots clearly beyond range + radius;
    // a robot whose edge is half a micrometre inside the 1 m range still reads below 1.
    for bp in [sim::BroadPhase::AllPairs, sim::BroadPhase::Grid] {
        let mut w = world();
        w.set_broad_phase(bp);
        let me = Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        };
        w.add_robot(me, Role::Dropper).unwrap();
        let d = 1.0 + R - 5e-7;
        w.add_robot(
            Pose {
                x: me.x + d,
                y: me.y,
                theta: 0.0,
            },
            Role::Collector,
        )
        .unwrap();
        let s = w.observe(0);
        assert!(s[LIDAR] < 1.0, "{bp:?}: front sector {}", s[LIDAR]);
        assert!(
            (s[LIDAR] - (d - R)).abs() < 1e-12,
            "{bp:?}: front sector {}",
            s[LIDAR]
        );
        for k in 1..8 {
            assert_eq!(s[LIDAR + k], 1.0, "{bp:?}: sector {k}");
        }
    }
}

#[test]
fn ir_hits_after_a_switch_back_to_the_grid_see_where_the_robots_are_now() {
    // The grid is built, then the world steps on all pairs (the grid goes stale, still
    // holding as many bodies) while a robot drives 1.1 m towards another and into its IR
    // range, then the grid is chosen again: `ir_hits` must not ask the stale grid (which
    // has the mover in a cell the other's query does not visit).
    let mut w = world();
    w.set_broad_phase(sim::BroadPhase::Grid);
    let still = Pose {
        x: 3.6,
        y: 2.0,
        theta: 0.0,
    };
    w.add_robot(still, Role::Dropper).unwrap();
    w.add_robot(
        Pose {
            x: 5.2,
            y: 2.0,
            theta: PI,
        },
        Role::Dropper,
    )
    .unwrap();
    assert_eq!(w.ir_hits(0)[3], None);
    let _ = w.observe(0);
    w.set_broad_phase(sim::BroadPhase::AllPairs);
    let cmds = [
        sim::Command::default(),
        sim::Command {
            linear: 1.0,
            angular: 0.0,
        },
    ];
    for _ in 0..36 {
        w.step(&cmds);
    }
    let gap = w.robots()[1].x - still.x - 2.0 * R;
    assert!(gap > 0.05 && gap < 0.2, "gap {gap}");
    w.set_broad_phase(sim::BroadPhase::Grid);
    let hits = w.ir_hits(0);
    let front = hits[3].expect("the front ray sees the robot ahead");
    assert!(
        front > gap && front < gap + 0.01,
        "front hit {front}, gap {gap}"
    );
    let decay = SensorParams::default().ir_decay;
    let s = w.observe(0);
    for k in 0..7 {
        let expect = hits[k].map_or(0.0, |d| (-decay * d).exp());
        assert!((s[IR + k] - expect).abs() < 1e-12, "ray {k}");
    }
}

#[test]
fn a_lidar_range_that_is_not_a_power_of_two_divides_to_the_bit() {
    // Only a power-of-two range may multiply by its reciprocal (the same number then); a
    // 3 m range, whose mantissa is not zero but whose lowest exponent bit is clear (the
    // 1 m default's is set), divides. The far wall 2.45 m ahead: 2.45 / 3 and
    // 2.45 · (1/3) differ in the last bit.
    let cfg = WorldConfig::new(
        sim::ArenaParams::default(),
        sim::RobotParams::default(),
        SensorParams {
            lidar_range: 3.0,
            ..SensorParams::default().noiseless()
        },
    )
    .unwrap();
    let mut w = World::new(cfg, 1);
    let x = 5.05;
    w.add_robot(
        Pose {
            x,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    let d: f64 = 7.5 - x;
    assert_ne!((d / 3.0).to_bits(), (d * (1.0 / 3.0)).to_bits());
    assert_eq!(w.observe(0)[LIDAR].to_bits(), (d / 3.0).to_bits());
}
