//! Emulated grasping: pick areas, reach, front half, release in the drop area.

mod common;
use common::*;
use sim::{Area, Command, Pose, Role};
use std::f64::consts::PI;

const FWD: Command = Command {
    linear: 1.0,
    angular: 0.0,
};

#[test]
fn picks_an_object_within_reach_in_front_and_holds_it_at_the_front() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Generalist,
    )
    .unwrap();
    // Edge gap 0.015 m < 0.02 m reach, 30° to the left.
    let d = R + RO + 0.015;
    let a = 30f64.to_radians();
    w.add_object(7.0 + d * a.cos(), 2.0 + d * a.sin()).unwrap();
    w.step(&[]);
    let r = &w.robots()[0];
    assert_eq!(r.held, Some(0));
    let o = &w.objects()[0];
    assert_eq!(o.held_by, Some(0));
    assert!((o.x - (r.x + 0.271)).abs() < 1e-12 && (o.y - r.y).abs() < 1e-12);
}

#[test]
fn does_not_pick_beyond_reach_or_behind() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: PI / 2.0,
        },
        Role::Generalist,
    )
    .unwrap();
    // Edge gap 0.03 m > reach, straight ahead (+y).
    w.add_object(7.0, 2.0 + R + RO + 0.03).unwrap();
    // Within reach but behind (−y).
    w.add_object(7.0, 2.0 - R - RO - 0.01).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, None);
}

#[test]
fn picks_only_in_its_pick_area() {
    // A collector in the source touching an object: no pick (its pick area is the cache).
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    w.add_object(7.0 + R + RO + 0.01, 2.0).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, None);
    // The same in the cache: picked.
    let mut w = world();
    w.add_robot(
        Pose {
            x: 1.8,
            y: 2.0,
            theta: 0.0,
        },
        Role::Collector,
    )
    .unwrap();
    w.add_object(1.8 + R + RO + 0.01, 2.0).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, Some(0));
    // A dropper cannot pick in the cache.
    let mut w = world();
    w.add_robot(
        Pose {
            x: 1.8,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_object(1.8 + R + RO + 0.01, 2.0).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, None);
}

/// One robot of `role` at `x` facing +x, one object just within reach ahead at
/// `x + R + RO + 0.01` (its centre across the border, in the robot's pick area); after one
/// step, what the robot holds.
fn held_after_reaching_across(role: Role, x: f64) -> Option<usize> {
    let mut w = world();
    w.add_robot(
        Pose {
            x,
            y: 2.0,
            theta: 0.0,
        },
        role,
    )
    .unwrap();
    w.add_object(x + R + RO + 0.01, 2.0).unwrap();
    w.step(&[]);
    w.robots()[0].held
}

#[test]
fn collector_in_the_nest_does_not_pick_from_the_cache() {
    // Robot centre in the nest (x < 1.5), object centre in the cache (x = 1.7 ≥ 1.5).
    let x = 1.5 - 0.08;
    assert!(x + R + RO + 0.01 >= 1.5);
    assert_eq!(held_after_reaching_across(Role::Collector, x), None);
    // Both centres in the cache: picked.
    assert_eq!(held_after_reaching_across(Role::Collector, 1.6), Some(0));
}

#[test]
fn dropper_on_the_slope_does_not_pick_from_the_source() {
    // Robot centre on the slope (x < 6.5), object centre in the source.
    let x = 6.5 - 0.08;
    assert!(x + R + RO + 0.01 >= 6.5);
    assert_eq!(held_after_reaching_across(Role::Dropper, x), None);
    assert_eq!(held_after_reaching_across(Role::Dropper, 6.6), Some(0));
}

#[test]
fn generalist_on_the_slope_does_not_pick_from_the_source() {
    let x = 6.5 - 0.08;
    assert_eq!(held_after_reaching_across(Role::Generalist, x), None);
    assert_eq!(held_after_reaching_across(Role::Generalist, 6.6), Some(0));
}

#[test]
fn picks_the_nearest_and_never_two() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Generalist,
    )
    .unwrap();
    w.add_object(7.0 + R + RO + 0.015, 2.0).unwrap();
    let a = 70f64.to_radians();
    let d = R + RO + 0.005;
    w.add_object(7.0 + d * a.cos(), 2.0 + d * a.sin()).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, Some(1));
    for _ in 0..5 {
        w.step(&[]);
    }
    let held = w.objects().iter().filter(|o| o.held_by.is_some()).count();
    assert_eq!(held, 1);
}

/// Regression (a missed mutant: the tie rule `d2 < b || (d2 == b && k < bk)` with `||`
/// for `&&`, so a lower index won over a nearer object, and a later one an exact tie):
/// two objects in front, 0.25 m ahead and 0.125 m to either side (the same squared
/// distance to the bit), give the lower index; with the second 0.11 m to the side
/// instead, the nearer one wins whichever index it has; on every broad phase (the grid
/// hands candidates in its own order).
#[test]
fn an_exact_tie_picks_the_lower_index_and_otherwise_the_nearest_wins() {
    use sim::{BroadPhase, SpeedUps};
    let no_lists = SpeedUps {
        neighbour_lists: false,
        ..SpeedUps::ALL
    };
    let setups = [
        (BroadPhase::AllPairs, SpeedUps::ALL),
        (BroadPhase::Grid, SpeedUps::ALL),
        (BroadPhase::Grid, no_lists),
    ];
    // Object centres in the order added, and the index that must be picked.
    let cases = [
        ([(7.25, 2.125), (7.25, 1.875)], 0),
        ([(7.25, 1.875), (7.25, 2.125)], 0),
        ([(7.25, 2.125), (7.25, 1.89)], 1),
        ([(7.25, 1.89), (7.25, 2.125)], 0),
    ];
    for (bp, speed_ups) in setups {
        for (objects, picked) in cases {
            let mut w = world();
            w.set_broad_phase(bp);
            w.set_speed_ups(speed_ups);
            w.add_robot(
                Pose {
                    x: 7.0,
                    y: 2.0,
                    theta: 0.0,
                },
                Role::Generalist,
            )
            .unwrap();
            for (x, y) in objects {
                w.add_object(x, y).unwrap();
            }
            w.step(&[]);
            assert_eq!(
                w.robots()[0].held,
                Some(picked),
                "{bp:?}, lists {}: {objects:?}",
                speed_ups.neighbour_lists
            );
        }
    }
}

/// Regression (a missed mutant: the neighbour lists' `pick_fits` as `pick_distance >
/// contact`, so picks asked the lists even when the pick distance outreaches them): with a
/// 0.5 m grasp reach (pick distance 0.771 m) a generalist picks the object 0.65 m ahead,
/// beyond the object lists' 0.59 m, on every broad phase.
#[test]
fn a_grasp_reach_beyond_the_neighbour_lists_still_picks() {
    use sim::{ArenaParams, BroadPhase, RobotParams, SensorParams, World, WorldConfig};
    let robot = RobotParams {
        grasp_reach: 0.5,
        ..RobotParams::default()
    };
    let cfg = WorldConfig::new(
        ArenaParams::default(),
        robot,
        SensorParams::default().noiseless(),
    )
    .unwrap();
    for bp in [BroadPhase::AllPairs, BroadPhase::Grid] {
        let mut w = World::new(cfg.clone(), 1);
        w.set_broad_phase(bp);
        w.add_robot(
            Pose {
                x: 7.0,
                y: 1.0,
                theta: PI / 2.0,
            },
            Role::Generalist,
        )
        .unwrap();
        w.add_object(7.0, 1.65).unwrap();
        w.step(&[]);
        assert_eq!(w.robots()[0].held, Some(0), "{bp:?}");
    }
}

#[test]
fn dropper_releases_on_entering_the_slope_and_the_object_slides_to_the_cache() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 7.0,
            y: 2.0,
            theta: PI,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_object(7.0 - R - RO - 0.01, 2.0).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, Some(0));
    // Drive towards −x; it lets go at the end of the first step its centre is on the slope.
    let mut released_at = None;
    for _ in 0..40 {
        w.step(&[FWD]);
        if w.robots()[0].held.is_none() {
            released_at = Some(w.robots()[0].x);
            break;
        }
    }
    let x = released_at.expect("released");
    assert!(x < 6.5 && x > 6.5 - 0.04, "released at robot x = {x}");
    for _ in 0..3 {
        w.step(&[]);
    }
    assert!(w.objects()[0].slide_speed > 0.0);
    for _ in 0..200 {
        w.step(&[]);
    }
    assert_eq!(w.count_in(Area::Cache), 1);
}

#[test]
fn generalist_carries_through_the_slope_and_releases_in_the_nest() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 6.9,
            y: 2.0,
            theta: PI,
        },
        Role::Generalist,
    )
    .unwrap();
    w.add_object(6.9 - R - RO - 0.01, 2.0).unwrap();
    let mut crossed_slope_carrying = false;
    for _ in 0..300 {
        w.step(&[FWD]);
        let r = &w.robots()[0];
        if w.config().arena().area_of(r.x) == Area::Slope && r.held.is_some() {
            crossed_slope_carrying = true;
        }
        if r.x < 1.5 {
            break;
        }
    }
    assert!(crossed_slope_carrying);
    assert_eq!(w.robots()[0].held, None);
    assert_eq!(w.count_in(Area::Nest), 1);
}

#[test]
fn a_held_object_is_part_of_the_robot_shape() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 6.9,
            y: 2.0,
            theta: 0.0,
        },
        Role::Generalist,
    )
    .unwrap();
    w.add_object(6.9 + R + RO + 0.01, 2.0).unwrap();
    w.step(&[]);
    assert_eq!(w.robots()[0].held, Some(0));
    // Drive into the wall: the object stops at the wall, the robot behind it.
    for _ in 0..30 {
        w.step(&[FWD]);
    }
    let o = &w.objects()[0];
    assert!(
        o.x <= 7.5 - RO + 1e-9 && o.x > 7.5 - RO - 1e-6,
        "object x {}",
        o.x
    );
    assert!((w.robots()[0].x - (o.x - 0.271)).abs() < 1e-9);
}
