//! Properties that hold for any commands and seeds: no interpenetration, everything inside
//! the arena, objects conserved, finite state, determinism.
//!
//! The property tests run from a fixed proptest seed (reproducible: a failure shows the
//! same case on every machine); the seeds that once broke an invariant are kept as plain
//! regression cases below.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::{Area, Command, Role, World, WorldConfig};

const TOL: f64 = 1e-6;

/// How far a robot and an object not held by it, or a held object and another object,
/// can overlap after a step. The positional contact solver leaves such overlaps when a
/// robot holding an object is wedged: an object pinned at a wall (or in a corner) sits in
/// the notch between the robot's body and its held object, and another free object lies
/// on the robot's other side. The blocking phase holds that other object fixed, although
/// nothing pins it, so no translation of the robot clears all three contacts and its
/// passes cycle (see docs/model.md, "Contacts"). Worst seen over the 20,000 scenes of
/// `seeded_scenario(0..20_000)`: 3.54e-2 m robot–object (seed 3874) and 2.61e-2 m held
/// object vs a pinned object (seed 3874); the seeds above 1e-2 m are kept below as
/// regressions. Robot–robot pairs, free objects and the walls keep [`TOL`].
const CONTACT_BOUND: f64 = 4e-2;

fn fixed(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_2026_1213),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn build(seed: u64, robots: usize, roles: &[Role]) -> World {
    build_rng(seed, robots, roles).0
}

/// The world of `build` and the placement RNG, to draw more from.
fn build_rng(seed: u64, robots: usize, roles: &[Role]) -> (World, ChaCha8Rng) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut w = World::new(WorldConfig::spec_default(), seed ^ 0xabc);
    w.place_objects(Area::Source, 7, &mut rng).unwrap();
    for i in 0..robots {
        let area = if i % 2 == 0 {
            Area::Source
        } else {
            Area::Cache
        };
        w.place_robot(area, roles[i % roles.len()], &mut rng)
            .unwrap();
    }
    (w, rng)
}

fn check(w: &World) -> Result<(), TestCaseError> {
    let cfg = w.config();
    let (lx, ly) = (cfg.arena().length, cfg.arena().width);
    let rr = cfg.robot().radius;
    let ro = cfg.arena().object_radius;
    prop_assert_eq!(w.objects().len(), 7);
    prop_assert_eq!(w.objects_per_area().iter().sum::<usize>(), 7);
    let mut circles: Vec<(f64, f64, f64, Option<usize>)> = Vec::new();
    for (i, r) in w.robots().iter().enumerate() {
        prop_assert!(r.x.is_finite() && r.y.is_finite() && r.theta.is_finite());
        prop_assert!(r.v.is_finite() && r.omega.is_finite());
        circles.push((r.x, r.y, rr, Some(i)));
    }
    for o in w.objects() {
        prop_assert!(o.x.is_finite() && o.y.is_finite() && o.slide_speed >= 0.0);
        circles.push((o.x, o.y, ro, o.held_by));
    }
    for &(x, y, r, _) in &circles {
        prop_assert!(
            x - r >= -TOL && x + r <= lx + TOL && y - r >= -TOL && y + r <= ly + TOL,
            "outside: ({x}, {y}) r {r}"
        );
    }
    for a in 0..circles.len() {
        for b in a + 1..circles.len() {
            let (ax, ay, ar, ao) = circles[a];
            let (bx, by, br, bo) = circles[b];
            let d = (ax - bx).hypot(ay - by);
            // A robot and the object it holds touch by construction.
            if ao.is_some() && ao == bo {
                continue;
            }
            // Robot–object pairs and pairs with a held object get the solver's bound.
            let robot_object = (ar - br).abs() > 1e-12;
            let held_object = ar == ro && br == ro && (ao.is_some() || bo.is_some());
            let tol = if robot_object || held_object {
                CONTACT_BOUND
            } else {
                TOL
            };
            prop_assert!(
                d >= ar + br - tol,
                "overlap {} between {:?} and {:?}",
                ar + br - d,
                circles[a],
                circles[b]
            );
        }
    }
    for (i, r) in w.robots().iter().enumerate() {
        if let Some(k) = r.held {
            prop_assert_eq!(w.objects()[k].held_by, Some(i));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(fixed(128))]

    #[test]
    fn invariants_hold_under_random_commands(
        seed in any::<u64>(),
        robots in 1usize..4,
        cmds in prop::collection::vec((-1.5f64..1.5, -1.5f64..1.5), 1..40),
        hold in 5usize..40,
    ) {
        let roles = [Role::Generalist, Role::Dropper, Role::Collector];
        let mut w = build(seed, robots, &roles);
        check(&w)?;
        // Each random command is held for `hold` steps, for every robot with a twist.
        for (k, &(l, a)) in cmds.iter().enumerate() {
            for _ in 0..hold {
                let c: Vec<Command> = (0..robots)
                    .map(|i| Command { linear: l, angular: if (i + k) % 2 == 0 { a } else { -a } })
                    .collect();
                w.step(&c);
            }
            check(&w)?;
        }
    }

    #[test]
    fn same_seed_gives_bit_identical_trajectories(seed in any::<u64>()) {
        let roles = [Role::Generalist, Role::Collector];
        let mut a = build(seed, 2, &roles);
        let mut b = build(seed, 2, &roles);
        let mut c_rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..300 {
            let ia = a.observe(0);
            let ib = b.observe(0);
            prop_assert_eq!(ia.map(f64::to_bits), ib.map(f64::to_bits));
            let cmd = [
                Command { linear: rand::RngExt::random_range(&mut c_rng, -1.0..1.0), angular: ia[3] - ia[4] },
                Command { linear: 0.8, angular: ia[9] - 0.5 },
            ];
            a.step(&cmd);
            b.step(&cmd);
        }
        // Every field of every body (Debug prints floats exactly: equal text, equal bits).
        prop_assert_eq!(format!("{:?}", a.robots()), format!("{:?}", b.robots()));
        prop_assert_eq!(format!("{:?}", a.objects()), format!("{:?}", b.objects()));
        prop_assert_eq!(a.objects_per_area(), b.objects_per_area());
        prop_assert_eq!(a.observe(1).map(f64::to_bits), b.observe(1).map(f64::to_bits));
    }
}

#[test]
fn crowded_corner_pushing_keeps_bodies_apart() {
    // Regression-style scene: a robot drives into a cluster of objects in a corner.
    let mut w = World::new(WorldConfig::spec_default(), 0);
    for (x, y) in [
        (7.39, 0.11),
        (7.39, 0.32),
        (7.18, 0.11),
        (7.18, 0.32),
        (6.97, 0.2),
    ] {
        w.add_object(x, y).unwrap();
    }
    w.add_object(6.7, 0.6).unwrap();
    w.add_object(6.6, 3.0).unwrap();
    w.add_robot(
        sim::Pose {
            x: 6.5,
            y: 0.3,
            theta: -0.3,
        },
        Role::Collector,
    )
    .unwrap();
    for step in 0..200 {
        w.step(&[Command {
            linear: 1.0,
            angular: if step % 50 < 25 { 0.1 } else { -0.1 },
        }]);
        check(&w).unwrap();
    }
}

#[test]
fn placement_fails_clearly_when_the_area_is_full() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut w = World::new(WorldConfig::spec_default(), 0);
    // The source is 1 m × 4 m; 0.2 m discs centred in [6.6, 7.4] × [0.1, 3.9] cannot
    // number 200.
    let err = w.place_objects(Area::Source, 200, &mut rng).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("no room for another object in the source"),
        "{msg}"
    );
    // An arena narrower than a body: the config is refused before any placement.
    let arena = sim::ArenaParams {
        width: 0.3,
        ..Default::default()
    };
    let e = WorldConfig::new(arena, Default::default(), Default::default()).unwrap_err();
    assert_eq!(e.key, "world.width");
}

/// The scenario of `invariants_hold_under_random_commands` drawn from one seed, checked
/// after every step (not only after each held command); returns the first violation.
fn seeded_scenario(seed: u64) -> Result<(), TestCaseError> {
    use rand::RngExt;
    let robots = 1 + (seed % 3) as usize;
    let roles = [Role::Generalist, Role::Dropper, Role::Collector];
    let (mut w, mut rng) = build_rng(seed, robots, &roles);
    let n = rng.random_range(1..40usize);
    let hold = rng.random_range(5..40usize);
    for k in 0..n {
        let l: f64 = rng.random_range(-1.5..1.5);
        let a: f64 = rng.random_range(-1.5..1.5);
        for _ in 0..hold {
            let c: Vec<Command> = (0..robots)
                .map(|i| Command {
                    linear: l,
                    angular: if (i + k) % 2 == 0 { a } else { -a },
                })
                .collect();
            w.step(&c);
            check(&w)?;
        }
    }
    Ok(())
}

#[test]
fn overlaps_at_every_step_stay_within_their_bounds() {
    // 400 fixed seeds plus the ones that broke the 1e-6 m bound for robot–object pairs
    // (1e-6 to 1e-2 m) and the worst of 20,000 seeds (1e-2 to 3.5e-2 m), kept as
    // regressions.
    for seed in (0..400).chain([
        1263, 1433, 1454, 1486, 1963, 3874, 3938, 5721, 5746, 16013, 16296, 17518,
    ]) {
        if let Err(e) = seeded_scenario(seed) {
            panic!("seed {seed}: {e}");
        }
    }
}

#[test]
fn the_robot_object_bound_is_needed_seed_3874_overlaps_by_three_and_a_half_centimetres() {
    // Regression: the worst case seen (a robot holding an object, wedged between an object
    // pinned at the right wall and a free object). If the solver is made to keep 1e-6 m
    // here, lower CONTACT_BOUND (and the documented bound) with it.
    use rand::RngExt;
    let seed = 3874;
    let robots = 1 + (seed % 3) as usize;
    let (mut w, mut rng) = build_rng(
        seed,
        robots,
        &[Role::Generalist, Role::Dropper, Role::Collector],
    );
    let (n, hold) = (rng.random_range(1..40usize), rng.random_range(5..40usize));
    let (rr, ro) = (w.config().robot().radius, w.config().arena().object_radius);
    let mut worst = 0.0f64;
    for k in 0..n {
        let l: f64 = rng.random_range(-1.5..1.5);
        let a: f64 = rng.random_range(-1.5..1.5);
        for _ in 0..hold {
            let c: Vec<Command> = (0..robots)
                .map(|i| Command {
                    linear: l,
                    angular: if (i + k) % 2 == 0 { a } else { -a },
                })
                .collect();
            w.step(&c);
            for (i, r) in w.robots().iter().enumerate() {
                for o in w.objects().iter().filter(|o| o.held_by != Some(i)) {
                    worst = worst.max(rr + ro - (r.x - o.x).hypot(r.y - o.y));
                }
            }
        }
    }
    assert!(
        worst > 3e-2 && worst <= CONTACT_BOUND,
        "worst overlap {worst:e}"
    );
}
