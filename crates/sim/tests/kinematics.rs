//! Differential-drive kinematics: speeds, turning, acceleration limits, no reversing.

mod common;
use common::*;
use sim::{Command, Pose, Role};

const FWD: Command = Command {
    linear: 1.0,
    angular: 0.0,
};

#[test]
fn full_forward_reaches_v_max_after_the_acceleration_ramp() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    // 0.31 m/s at 0.9 m/s² takes 0.344 s: after 4 control steps (0.4 s) at full speed.
    for _ in 0..4 {
        w.step(&[FWD]);
    }
    let r = &w.robots()[0];
    assert!((r.v - 0.31).abs() < 1e-12);
    let x0 = r.x;
    for _ in 0..10 {
        w.step(&[FWD]);
    }
    // 1 s at 0.31 m/s, straight along +x.
    let r = &w.robots()[0];
    assert!((r.x - x0 - 0.31).abs() < 1e-9, "moved {}", r.x - x0);
    assert!((r.y - 2.0).abs() < 1e-12);
}

#[test]
fn acceleration_is_limited_per_sub_step() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.step(&[Command {
        linear: 1.0,
        angular: 1.0,
    }]);
    let r = &w.robots()[0];
    // One control step = 0.1 s: v ≤ 0.9 · 0.1, ω ≤ 7.7 · 0.1.
    assert!((r.v - 0.09).abs() < 1e-12);
    assert!((r.omega - 0.77).abs() < 1e-12);
    // Distance after the first step: two sub-steps of 0.05 s at 0.045 then 0.09 m/s
    // (speed updated before moving): 0.05·(0.045 + 0.09) m, along a slightly curved path.
    let d = (r.x - 3.0).hypot(r.y - 2.0);
    assert!((d - 0.05 * (0.045 + 0.09)).abs() < 1e-4, "d {d}");
}

#[test]
fn turning_rate_is_omega_max_times_y2() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    for _ in 0..3 {
        w.step(&[Command {
            linear: 0.0,
            angular: 0.5,
        }]);
    }
    // 0.95 rad/s reached within 0.124 s; then 1 s more turns 0.95 rad.
    let t0 = w.robots()[0].theta;
    for _ in 0..10 {
        w.step(&[Command {
            linear: 0.0,
            angular: 0.5,
        }]);
    }
    let r = &w.robots()[0];
    let turned = sim::world::Robot::clone(r).theta - t0;
    assert!((turned - 0.95).abs() < 1e-9, "turned {turned}");
    // Turning on the spot does not move the centre.
    assert!((r.x - 3.0).abs() < 1e-12 && (r.y - 2.0).abs() < 1e-12);
}

#[test]
fn negative_linear_command_stops_instead_of_reversing() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    for _ in 0..10 {
        w.step(&[Command {
            linear: -1.0,
            angular: 0.0,
        }]);
    }
    assert_eq!(w.robots()[0].x, 3.0);
    for _ in 0..10 {
        w.step(&[FWD]);
    }
    let x = w.robots()[0].x;
    for _ in 0..20 {
        w.step(&[Command {
            linear: -1.0,
            angular: 0.0,
        }]);
    }
    let r = &w.robots()[0];
    assert_eq!(r.v, 0.0);
    assert!(r.x >= x, "never goes backwards");
}

#[test]
fn out_of_range_and_nan_commands_are_clamped() {
    let mut a = world();
    let mut b = world();
    a.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    b.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    for _ in 0..20 {
        a.step(&[Command {
            linear: 7.0,
            angular: f64::NAN,
        }]);
        b.step(&[Command {
            linear: 1.0,
            angular: 0.0,
        }]);
    }
    assert_eq!(a.robots()[0], b.robots()[0]);
}

#[test]
fn a_robot_driving_into_a_wall_stops_at_it() {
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
    for _ in 0..50 {
        w.step(&[FWD]);
    }
    let r = &w.robots()[0];
    assert!(r.x <= 7.5 - R + 1e-9 && r.x > 7.5 - R - 1e-6, "x {}", r.x);
}

/// Regression (two missed mutants: `>` for `>=` in the east and north wall tests): a body
/// exactly touching a wall (x + r = length, the most `add_robot` accepts) is inside the
/// arena, so nothing shifts it. Four robots at rest, each touching one wall (x = R,
/// x = 7.5 − R, y = R, y = 4 − R; each sum and difference exact in floating point), stay
/// exactly where they were placed.
#[test]
fn a_robot_at_rest_touching_a_wall_is_not_moved() {
    let mut w = world();
    let poses = [(R, 2.0), (7.5 - R, 2.0), (3.0, R), (3.0, 4.0 - R)];
    for (x, y) in poses {
        w.add_robot(Pose { x, y, theta: 0.0 }, Role::Generalist)
            .unwrap();
    }
    assert_eq!(7.5 - R + R, 7.5);
    assert_eq!(4.0 - R + R, 4.0);
    for _ in 0..10 {
        w.step(&[Command::default(); 4]);
    }
    for (r, (x, y)) in w.robots().iter().zip(poses) {
        assert!(
            r.x == x && r.y == y,
            "({}, {}) placed at ({x}, {y})",
            r.x,
            r.y
        );
    }
}

#[test]
fn robots_do_not_pass_through_each_other() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Generalist,
    )
    .unwrap();
    w.add_robot(
        Pose {
            x: 4.0,
            y: 2.0,
            theta: std::f64::consts::PI,
        },
        Role::Generalist,
    )
    .unwrap();
    for _ in 0..60 {
        w.step(&[FWD, FWD]);
        let (a, b) = (&w.robots()[0], &w.robots()[1]);
        assert!((a.x - b.x).hypot(a.y - b.y) >= 2.0 * R - 1e-9);
    }
    // Head on, they meet in the middle and stay there.
    let (a, b) = (&w.robots()[0], &w.robots()[1]);
    assert!((a.x - (3.5 - R)).abs() < 1e-6 && (b.x - (3.5 + R)).abs() < 1e-6);
}

#[test]
fn simulated_time_is_the_steps_times_the_control_period() {
    let mut w = world();
    w.add_robot(
        Pose {
            x: 3.0,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    assert_eq!(w.time(), 0.0);
    for _ in 0..7 {
        w.step(&[FWD]);
    }
    assert_eq!(w.steps(), 7);
    // 7 control periods of 0.1 s.
    assert!((w.time() - 0.7).abs() < 1e-12, "time {}", w.time());
}
