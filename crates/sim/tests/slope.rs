//! Objects on the slope slide down and stop in the cache.

mod common;
use common::*;
use sim::{Area, Command, Pose, Role};

#[test]
fn object_released_mid_slope_comes_to_rest_in_the_cache() {
    let mut w = world();
    w.add_object(4.5, 2.0).unwrap();
    // 2 m of slope: 0.625 m accelerating (2.5 s) to 0.5 m/s, 1.375 m at 0.5 m/s (2.75 s);
    // then 0.5 m of braking in the cache (2 s): at rest after 7.25 s; give it 10 s.
    let mut stopped_at = None;
    for step in 0..100 {
        w.step(&[]);
        let o = &w.objects()[0];
        if o.slide_speed == 0.0 && stopped_at.is_none() {
            stopped_at = Some(step);
        }
    }
    let o = &w.objects()[0];
    assert_eq!(o.slide_speed, 0.0);
    assert_eq!(w.config().arena().area_of(o.x), Area::Cache);
    // Stopping distance v²/(2a) = 0.25/0.5 = 0.5 m past the bottom of the slope, which
    // the object crosses somewhere within one 0.05 s sub-step at 0.5 m/s (0.025 m).
    assert!(
        o.x > 2.0 - 0.025 - 1e-9 && o.x < 2.0 + 1e-9,
        "rest at x = {}",
        o.x
    );
    let t = stopped_at.unwrap() as f64 * 0.1;
    assert!((7.1..7.4).contains(&t), "stopped after {t} s");
    assert_eq!(o.y, 2.0);
}

#[test]
fn sliding_speed_is_capped() {
    let mut w = world();
    w.add_object(6.4, 2.0).unwrap();
    let mut max_speed: f64 = 0.0;
    for _ in 0..80 {
        w.step(&[]);
        max_speed = max_speed.max(w.objects()[0].slide_speed);
    }
    assert!((max_speed - 0.5).abs() < 1e-12);
}

#[test]
fn objects_in_source_nest_and_cache_stay_put() {
    let mut w = world();
    w.add_object(7.0, 1.0).unwrap();
    w.add_object(0.7, 1.0).unwrap();
    w.add_object(2.0, 1.0).unwrap();
    let before: Vec<_> = w.objects().to_vec();
    for _ in 0..100 {
        w.step(&[]);
    }
    assert_eq!(w.objects(), &before[..]);
}

#[test]
fn many_objects_sliding_together_all_end_in_the_cache() {
    let mut w = world();
    for k in 0..7 {
        w.add_object(3.0 + 0.5 * k as f64, 0.4 + 0.5 * k as f64)
            .unwrap();
    }
    // Two more in one lane: the second runs into the first and both stay in the cache.
    w.add_object(3.0, 3.7).unwrap();
    w.add_object(4.0, 3.7).unwrap();
    for _ in 0..300 {
        w.step(&[]);
    }
    assert_eq!(w.count_in(Area::Cache), 9);
    assert!(w.objects().iter().all(|o| o.slide_speed == 0.0));
}

#[test]
fn an_object_pushed_onto_the_slope_slides_back() {
    let mut w = world();
    // A dropper cannot pick in the cache, so it just pushes the object up onto the slope.
    w.add_robot(
        Pose {
            x: 1.8,
            y: 2.0,
            theta: 0.0,
        },
        Role::Dropper,
    )
    .unwrap();
    w.add_object(2.3, 2.0).unwrap();
    for _ in 0..20 {
        w.step(&[Command {
            linear: 1.0,
            angular: 0.0,
        }]);
    }
    assert!(
        w.objects()[0].x > 2.5,
        "pushed onto the slope: x = {}",
        w.objects()[0].x
    );
    // The robot turns left and drives out of the object's way, then waits.
    for _ in 0..9 {
        w.step(&[Command {
            linear: 0.0,
            angular: 1.0,
        }]);
    }
    for _ in 0..20 {
        w.step(&[Command {
            linear: 1.0,
            angular: 0.0,
        }]);
    }
    for _ in 0..100 {
        w.step(&[]);
    }
    let o = &w.objects()[0];
    assert_eq!(w.config().arena().area_of(o.x), Area::Cache, "x = {}", o.x);
}
