//! The model's structural rules as settings (docs/model.md, "Structural rules"): wall
//! friction, the slope's effect on robots, object mass, light noise and occlusion, the
//! grasp cone. At their defaults they change no bit (the frozen hashes of `golden.rs` run
//! on the defaults); at other values each does what it claims, checked here against the
//! geometry and the formulas docs/model.md states.

mod common;
use common::*;
use sim::{ArenaParams, Command, Pose, RobotParams, Role, SensorParams, World, WorldConfig};
use std::f64::consts::PI;

const FWD: Command = Command {
    linear: 1.0,
    angular: 0.0,
};

fn world_with(arena: ArenaParams, robot: RobotParams, sensors: SensorParams) -> World {
    World::new(
        WorldConfig::new(arena, robot, sensors.noiseless()).unwrap(),
        1,
    )
}

fn robot_with(f: impl FnOnce(&mut RobotParams)) -> World {
    let mut r = RobotParams::default();
    f(&mut r);
    world_with(ArenaParams::default(), r, SensorParams::default())
}

fn drive(w: &mut World, seconds: f64, cmd: Command) {
    let n = w.robots().len();
    for _ in 0..w.config().steps_for(seconds) {
        w.step(&vec![cmd; n]);
    }
}

fn pose(x: f64, y: f64, theta: f64) -> Pose {
    Pose { x, y, theta }
}

/// A robot touching the y = 0 wall in the nest, driving along +x and `into` radians into
/// the wall; returns how far it got along the wall in `seconds`.
fn along_wall(friction: f64, into: f64, seconds: f64) -> f64 {
    let mut w = robot_with(|r| r.wall_friction = friction);
    w.add_robot(pose(0.3, R + 1e-4, -into), Role::Generalist)
        .unwrap();
    drive(&mut w, seconds, FWD);
    w.robots()[0].x - 0.3
}

#[test]
fn a_robot_pressing_into_a_wall_with_friction_1_stops_along_it() {
    for into in [10f64, 30.0, 60.0] {
        let into = into.to_radians();
        let slides = along_wall(0.0, into, 3.0);
        let half = along_wall(0.5, into, 3.0);
        let stops = along_wall(1.0, into, 3.0);
        // Without friction the robot slides on at about v cos(angle) (after its 0.34 s
        // of acceleration); with friction 1 it loses all of its motion along the wall.
        assert!(slides > 0.7 * 0.31 * into.cos() * 3.0, "{slides}");
        assert!(stops.abs() < 1e-3, "moved {stops} m along the wall");
        assert!(
            half > 0.3 * slides && half < 0.7 * slides,
            "{half} vs {slides}"
        );
    }
}

/// Regression (a missed mutant: `==` for `>` in the body's test against the x = length
/// wall): friction acts at every wall, not only at y = 0. A robot touching each of the other
/// three walls (1e-4 m away), driving 30° into it, slides along it without friction and
/// stops along it with friction 1.
#[test]
fn wall_friction_acts_at_every_wall() {
    let into = 30f64.to_radians();
    // Start (x, y), heading, and the direction along the wall (unit vector).
    let walls = [
        // y = 4 (nest): along +x, turned towards +y.
        ((0.3, 4.0 - R - 1e-4), into, (1.0, 0.0)),
        // x = 0 (nest): along +y, turned towards −x.
        ((R + 1e-4, 0.5), PI / 2.0 + into, (0.0, 1.0)),
        // x = 7.5 (source): along +y, turned towards +x.
        ((7.5 - R - 1e-4, 0.5), PI / 2.0 - into, (0.0, 1.0)),
    ];
    for ((x, y), theta, (ux, uy)) in walls {
        let along = |friction| {
            let mut w = robot_with(|r| r.wall_friction = friction);
            w.add_robot(pose(x, y, theta), Role::Generalist).unwrap();
            drive(&mut w, 3.0, FWD);
            let r = &w.robots()[0];
            (r.x - x) * ux + (r.y - y) * uy
        };
        let (slides, stops) = (along(0.0), along(1.0));
        assert!(
            slides > 0.7 * 0.31 * into.cos() * 3.0,
            "({x}, {y}): {slides}"
        );
        assert!(
            stops.abs() < 1e-3,
            "({x}, {y}): moved {stops} m along the wall"
        );
    }
}

/// Regression (missed mutants: the carried object's y taken as `y − hold · sin θ`; its
/// test against the y = 0 wall as `oy + ro < 0`): friction acts when the carried object,
/// not the body, presses into a wall. A generalist in the source picks the object touching
/// its front (held 0.271 m ahead), heading 60° from the x = 7.5 wall or 30° from the y = 4
/// or the y = 0 wall with the object's edge 0.0645 m from it, and drives on: the object
/// reaches the wall with the body still 0.0645 m from it.
/// Without friction the robot then slides on along the wall; with friction 1 it stops
/// there, about 0.11 m (0.0645 · tan 60°) along the wall from where it started.
#[test]
fn wall_friction_acts_when_the_carried_object_presses_into_the_wall() {
    let (h60, h30) = (60f64.to_radians(), 30f64.to_radians());
    // Start (x, y) (the object's edge 0.271 · cos 60° + 0.10 = 0.271 · sin 30° + 0.10 =
    // 0.2355 m from the centre towards the wall), heading, the direction along the wall.
    let walls = [
        ((7.2, 2.0), h60, (0.0, 1.0)),
        ((6.6, 3.7), h30, (1.0, 0.0)),
        ((6.6, 0.3), -h30, (1.0, 0.0)),
    ];
    for ((x, y), theta, (ux, uy)) in walls {
        let along = |friction| {
            let mut w = robot_with(|r| r.wall_friction = friction);
            w.add_robot(pose(x, y, theta), Role::Generalist).unwrap();
            let d = R + RO + 0.01;
            w.add_object(x + d * theta.cos(), y + d * theta.sin())
                .unwrap();
            w.step(&[Command::default()]);
            assert_eq!(w.robots()[0].held, Some(0));
            drive(&mut w, 3.0, FWD);
            let r = &w.robots()[0];
            let gap = (7.5 - r.x).min(4.0 - r.y).min(r.y) - R;
            assert!(gap > 0.05, "the body reached the wall: ({}, {})", r.x, r.y);
            (r.x - x) * ux + (r.y - y) * uy
        };
        let (slides, stops) = (along(0.0), along(1.0));
        assert!(slides > 0.3, "({x}, {y}): {slides}");
        assert!((0.1..0.13).contains(&stops), "({x}, {y}): {stops}");
    }
}

/// Regression (a missed mutant: the carried object's test against the x = 0 wall as
/// `ox + ro < 0`): the test above at the x = 0 wall, mirrored, which needs a nest narrower
/// than a carrying robot's reach (here 0.1 m; a collector carrying its object into the
/// nest releases it): a collector in the cache at x = 0.3 heading 120° picks the object
/// touching its front, 0.0645 m from the wall, and drives on. Without friction it slides
/// along +y; with friction 1 it stops about 0.11 m along.
#[test]
fn wall_friction_acts_when_the_carried_object_presses_into_the_x_0_wall() {
    let theta = 120f64.to_radians();
    let (x, y) = (0.3, 2.0);
    let along = |friction| {
        let arena = ArenaParams {
            nest_end: 0.1,
            ..ArenaParams::default()
        };
        let robot = RobotParams {
            wall_friction: friction,
            ..RobotParams::default()
        };
        let mut w = world_with(arena, robot, SensorParams::default());
        w.add_robot(pose(x, y, theta), Role::Collector).unwrap();
        let d = R + RO + 0.01;
        w.add_object(x + d * theta.cos(), y + d * theta.sin())
            .unwrap();
        w.step(&[Command::default()]);
        assert_eq!(w.robots()[0].held, Some(0));
        drive(&mut w, 3.0, FWD);
        let r = &w.robots()[0];
        assert_eq!(r.held, Some(0));
        assert!(
            r.x - R > 0.05,
            "the body reached the wall: ({}, {})",
            r.x,
            r.y
        );
        r.y - y
    };
    let (slides, stops) = (along(0.0), along(1.0));
    assert!(slides > 0.3, "{slides}");
    assert!((0.1..0.13).contains(&stops), "{stops}");
}

#[test]
fn wall_friction_does_not_touch_a_robot_away_from_walls() {
    let run = |friction| {
        let mut w = robot_with(|r| r.wall_friction = friction);
        w.add_robot(pose(1.0, 2.0, 0.3), Role::Generalist).unwrap();
        drive(
            &mut w,
            2.0,
            Command {
                linear: 1.0,
                angular: 0.2,
            },
        );
        let r = &w.robots()[0];
        (r.x.to_bits(), r.y.to_bits(), r.theta.to_bits())
    };
    assert_eq!(run(0.0), run(1.0));
}

/// A robot in the nest driving for `seconds`, with an object touching its front if
/// `object`; returns the distance it drove.
fn push(inertia: f64, object: bool, seconds: f64) -> f64 {
    let a = ArenaParams {
        object_inertia: inertia,
        ..Default::default()
    };
    let mut w = world_with(a, RobotParams::default(), SensorParams::default());
    // A dropper: the nest is neither its pick nor its drop area.
    w.add_robot(pose(0.3, 2.0, 0.0), Role::Dropper).unwrap();
    if object {
        w.add_object(0.3 + R + RO + 1e-3, 2.0).unwrap();
    }
    drive(&mut w, seconds, FWD);
    w.robots()[0].x - 0.3
}

#[test]
fn pushing_a_1_kg_object_is_slower_than_pushing_none() {
    let free = push(1.0, false, 3.0);
    let massless = push(0.0, true, 3.0);
    let heavy = push(1.0, true, 3.0);
    let half = push(0.5, true, 3.0);
    // Massless objects do not slow the robot; no object, no effect of the setting.
    assert_eq!(free.to_bits(), push(0.0, false, 3.0).to_bits());
    assert!((massless - free).abs() < 2e-3, "{massless} vs {free}");
    // With mass, the overlap is shared in inverse proportion to the masses: while
    // pushing the robot advances m / (m + M) of what it would alone (3.945 / 4.945).
    let ratio = 3.945 / (3.945 + 1.0);
    assert!(
        (heavy / massless - ratio).abs() < 0.03,
        "pushed {heavy} m against {massless} m: ratio {} not {ratio}",
        heavy / massless
    );
    assert!(
        heavy < half && half < massless,
        "{heavy} < {half} < {massless}"
    );
}

/// A robot starting at (x, 2.0) with heading `theta`: the distance it covers in 3 s.
fn climb(effect: f64, x: f64, theta: f64) -> f64 {
    let mut w = robot_with(|r| r.slope_effect = effect);
    w.add_robot(pose(x, 2.0, theta), Role::Generalist).unwrap();
    drive(&mut w, 3.0, FWD);
    let r = &w.robots()[0];
    (r.x - x).hypot(r.y - 2.0)
}

#[test]
fn a_robot_climbs_the_slope_slower_than_it_drives_on_flat_ground() {
    let flat = climb(1.0, 0.3, 0.0);
    let up = climb(1.0, 3.0, 0.0);
    let down = climb(1.0, 6.0, PI);
    // Full effect: the target speed uphill is scaled by 1 − g sin 4° / 0.9 m/s² = 0.2396,
    // reached within a fraction of the acceleration ramp.
    let factor = 1.0 - 9.81 * 4f64.to_radians().sin() / 0.9;
    let v = 0.31 * factor;
    let expected = v * 3.0 - v * v / (2.0 * 0.9);
    assert!((up - expected).abs() < 0.01, "{up} vs {expected}");
    assert!(up < 0.3 * flat, "{up} vs {flat}");
    // Downhill, velocity-controlled wheels hold the commanded speed.
    assert!((down - flat).abs() < 1e-9, "{down} vs {flat}");
    // Without the effect the slope is flat ground for robots.
    assert!((climb(0.0, 3.0, 0.0) - flat).abs() < 1e-9);
    // Driving across the slope (heading ⟂ uphill) is not slowed.
    assert!((climb(1.0, 3.0, PI / 2.0) - flat).abs() < 1e-9);
}

/// One light at (−0.1, 2.0) only, so the bearing is known exactly.
fn one_light(sensors: SensorParams) -> World {
    let a = ArenaParams {
        lights: vec![[-0.1, 2.0]],
        ..Default::default()
    };
    let mut w = World::new(
        WorldConfig::new(a, RobotParams::default(), sensors).unwrap(),
        7,
    );
    // Its light at 40° to the left (the light lies in direction π from the robot).
    w.add_robot(pose(1.0, 2.0, PI - 40f64.to_radians()), Role::Generalist)
        .unwrap();
    w
}

const LIGHT: usize = 19;

#[test]
fn light_noise_moves_a_bearing_of_40_degrees_across_the_45_degree_border_as_a_normal_law_says() {
    let mut exact = one_light(SensorParams::default());
    assert_eq!(exact.observe(0)[LIGHT], 0.2, "front, noise-free");
    let s = SensorParams {
        light_noise_deg: 10.0,
        ..Default::default()
    };
    let mut w = one_light(s);
    let n = 4000;
    let mut left = 0;
    for _ in 0..n {
        let v = w.observe(0)[LIGHT];
        assert!(v == 0.2 || v == 0.6, "{v}");
        left += usize::from(v == 0.6);
    }
    // P(40° + N(0, 10°) > 45°) = P(Z > 0.5) = 0.3085; 4000 draws: sd 0.0073.
    let p = left as f64 / n as f64;
    assert!((p - 0.3085).abs() < 0.03, "{p}");
}

#[test]
fn a_robot_between_a_robot_and_the_light_blocks_it_with_occlusion_on() {
    for occlusion in [false, true] {
        let s = SensorParams {
            light_occlusion: occlusion,
            ..Default::default()
        };
        let mut w = one_light(s);
        // Another robot on the line of sight, and a third far off it.
        w.add_robot(pose(0.4, 2.0, 0.0), Role::Generalist).unwrap();
        w.add_robot(pose(0.5, 3.5, 0.0), Role::Generalist).unwrap();
        let blocked = w.observe(0)[LIGHT];
        assert_eq!(blocked, if occlusion { 0.0 } else { 0.2 });
        // The blocking robot itself sees the light behind it (it faces +x).
        assert_eq!(w.observe(1)[LIGHT], 0.8);
        assert_eq!(w.observe(2)[LIGHT], 0.4);
    }
}

#[test]
fn occlusion_blocks_only_the_lights_whose_line_of_sight_is_crossed() {
    // The default three lights at y = 0.5, 2.0, 3.5; a robot at (1.2, 0.5) facing +y sees
    // the light at y = 0.5 to its left (bearing +90°) and the others ahead-left. With a
    // robot at (0.55, 0.5) blocking the nearest light, the weight of the others (ahead)
    // decides: front instead of left.
    for occlusion in [false, true] {
        let mut s = SensorParams::default().noiseless();
        s.light_occlusion = occlusion;
        let mut w = World::new(
            WorldConfig::new(ArenaParams::default(), RobotParams::default(), s).unwrap(),
            1,
        );
        w.add_robot(pose(1.2, 0.5, PI / 2.0), Role::Generalist)
            .unwrap();
        w.add_robot(pose(0.55, 0.5, 0.0), Role::Generalist).unwrap();
        assert_eq!(w.observe(0)[LIGHT], if occlusion { 0.2 } else { 0.6 });
    }
}

/// Whether a generalist in the source picks an object within reach at `angle_deg` from
/// its heading, with grasp cone half-angle `half_deg`.
fn picks_at(half_deg: f64, angle_deg: f64) -> bool {
    let mut w = robot_with(|r| r.grasp_half_angle_deg = half_deg);
    w.add_robot(pose(7.0, 2.0, 0.0), Role::Generalist).unwrap();
    let d = R + RO + 0.015;
    let a = angle_deg.to_radians();
    w.add_object(7.0 + d * a.cos(), 2.0 + d * a.sin()).unwrap();
    w.step(&[]);
    w.robots()[0].held == Some(0)
}

#[test]
fn the_grasp_cone_half_angle_bounds_the_bearing_of_pickable_objects() {
    // Default 90°: the front half-plane.
    assert!(picks_at(90.0, 40.0) && picks_at(90.0, -85.0) && !picks_at(90.0, 95.0));
    // 30°: only objects within ±30° of the heading.
    assert!(picks_at(30.0, 20.0) && picks_at(30.0, -25.0));
    assert!(!picks_at(30.0, 40.0) && !picks_at(30.0, -35.0));
    // 180°: any direction, behind too.
    assert!(picks_at(180.0, 170.0) && picks_at(180.0, -120.0));
}

/// Sets one parameter of a world's three parameter sets.
type Setter = Box<dyn Fn(&mut ArenaParams, &mut RobotParams, &mut SensorParams)>;

#[test]
fn structural_settings_out_of_range_are_refused_by_key() {
    let cases: [(&str, Setter); 7] = [
        (
            "robot.wall_friction",
            Box::new(|_, r, _| r.wall_friction = 1.5),
        ),
        (
            "robot.slope_effect",
            Box::new(|_, r, _| r.slope_effect = -0.1),
        ),
        ("robot.mass", Box::new(|_, r, _| r.mass = 0.0)),
        (
            "robot.grasp_half_angle_deg",
            Box::new(|_, r, _| r.grasp_half_angle_deg = 0.0),
        ),
        (
            "world.object_inertia",
            Box::new(|a, _, _| a.object_inertia = f64::NAN),
        ),
        ("world.slope_deg", Box::new(|a, _, _| a.slope_deg = 50.0)),
        (
            "sensors.light_noise_deg",
            Box::new(|_, _, s| s.light_noise_deg = -1.0),
        ),
    ];
    for (key, set) in cases {
        let (mut a, mut r, mut s) = Default::default();
        set(&mut a, &mut r, &mut s);
        let e = WorldConfig::new(a, r, s).unwrap_err();
        assert_eq!(e.key, key, "{e}");
    }
}

/// Every structural setting away from its default, in a crowded world of `robots`
/// robots (every role, objects in source, slope and cache).
fn crowded(robots: usize) -> World {
    use rand::SeedableRng;
    let mut a = ArenaParams::default().with_width((0.5 * robots as f64).max(4.0));
    a.object_inertia = 1.0;
    let r = RobotParams {
        wall_friction: 0.7,
        slope_effect: 1.0,
        grasp_half_angle_deg: 60.0,
        ..Default::default()
    };
    let s = SensorParams {
        light_noise_deg: 5.0,
        light_occlusion: true,
        ..Default::default()
    };
    let mut w = World::new(WorldConfig::new(a, r, s).unwrap(), 11);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let areas = [sim::Area::Source, sim::Area::Slope, sim::Area::Cache];
    for k in 0..2 * robots {
        w.place_objects(areas[k % 3], 1, &mut rng).unwrap();
    }
    let roles = [Role::Generalist, Role::Dropper, Role::Collector];
    for i in 0..robots {
        w.place_robot(sim::Area::ALL[i % 4], roles[i % 3], &mut rng)
            .unwrap();
    }
    w
}

fn state_bits(w: &World) -> Vec<u64> {
    let mut v = Vec::new();
    for r in w.robots() {
        v.extend([r.x, r.y, r.theta, r.v, r.omega].map(f64::to_bits));
        v.push(r.held.map_or(u64::MAX, |k| k as u64));
    }
    for o in w.objects() {
        v.extend([o.x, o.y, o.slide_speed].map(f64::to_bits));
    }
    v
}

#[test]
fn with_every_structural_setting_on_all_pairs_and_the_grid_give_the_same_bits() {
    let none = sim::SpeedUps {
        v3: false,
        clearance: false,
        settled_objects: false,
        neighbour_lists: false,
        woken_sets: false,
        pass_journal: false,
        ir_prefilter: false,
        lidar_near_bearing: false,
        turn_memo: false,
    };
    let mut picks = 0;
    for robots in [3, 40] {
        let mut plain = crowded(robots);
        plain.set_broad_phase(sim::BroadPhase::AllPairs);
        plain.set_speed_ups(none);
        let mut fast = crowded(robots);
        fast.set_broad_phase(sim::BroadPhase::Grid);
        let mut pairs = crowded(robots);
        pairs.set_broad_phase(sim::BroadPhase::AllPairs);
        for step in 0..600 {
            let mut cmds = Vec::new();
            for i in 0..robots {
                let a = plain.observe(i);
                assert_eq!(a.map(f64::to_bits), fast.observe(i).map(f64::to_bits));
                assert_eq!(a.map(f64::to_bits), pairs.observe(i).map(f64::to_bits));
                let phase = ((i * 7 + step / 20) % 5) as f64 - 2.0;
                cmds.push(Command {
                    linear: 1.0 - 0.5 * a[0].max(a[6]),
                    angular: 0.3 * phase + a[3] - a[4],
                });
            }
            plain.step(&cmds);
            fast.step(&cmds);
            pairs.step(&cmds);
            let b = state_bits(&plain);
            assert!(
                b == state_bits(&fast),
                "{robots} robots, step {step}: grid differs"
            );
            assert!(
                b == state_bits(&pairs),
                "{robots} robots, step {step}: all pairs differ"
            );
            picks += plain.robots().iter().filter(|r| r.held.is_some()).count();
        }
    }
    // The settings are exercised: robots carry objects, some of the time.
    assert!(picks > 0, "no robot ever carried anything");
}

#[test]
fn occlusion_on_a_slanted_line_of_sight_blocks_within_a_body_radius_of_it() {
    // Robot 0 at (1.5, 1.0) sees the one light at (−0.1, 2.0) along d = (−1.6, 1.0). A
    // robot centred 0.8 radii from the middle of that segment blocks it; one 1.2 radii
    // away does not.
    let (dx, dy) = (-1.6f64, 1.0f64);
    let len = dx.hypot(dy);
    let (nx, ny) = (-dy / len, dx / len);
    for (offset, blocked) in [(0.8, true), (1.2, false), (-0.8, true), (-1.2, false)] {
        let s = SensorParams {
            light_occlusion: true,
            ..Default::default()
        };
        let a = ArenaParams {
            lights: vec![[-0.1, 2.0]],
            ..Default::default()
        };
        let mut w = World::new(WorldConfig::new(a, RobotParams::default(), s).unwrap(), 1);
        w.add_robot(pose(1.5, 1.0, PI), Role::Generalist).unwrap();
        let (mx, my) = (1.5 + dx / 2.0, 1.0 + dy / 2.0);
        let k = offset * R;
        w.add_robot(pose(mx + k * nx, my + k * ny, 0.0), Role::Generalist)
            .unwrap();
        let v = w.observe(0)[LIGHT];
        assert_eq!(v == 0.0, blocked, "offset {offset} R: reading {v}");
    }
}
