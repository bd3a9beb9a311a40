//! The model against the values the study states (not against the code's own defaults):
//! default parameters, start conditions shared within a generation, start areas and
//! fitness per behaviour.

use experiment::behaviour::{evolution_seeds, Behaviour};
use experiment::config::BehaviourParams;
use experiment::Config;
use sim::{Area, Role, World, WorldConfig};

#[test]
fn the_defaults_are_the_studys_values() {
    let c = Config::default();
    let e = &c.evolution;
    assert_eq!(
        (e.population, e.generations, e.tournament_size, e.elitism),
        (100, 100, 2, 1)
    );
    assert_eq!(
        (e.init_range, e.mutation_prob, e.mutation_sd),
        (0.5, 0.02, 0.2)
    );
    assert_eq!(c.controller.hidden, 8);
    let b = |r: Role| c.behaviour(r).clone();
    assert_eq!(
        (
            b(Role::Generalist).eval_time,
            b(Role::Dropper).eval_time,
            b(Role::Collector).eval_time
        ),
        (240.0, 60.0, 60.0)
    );
    assert_eq!(
        b(Role::Generalist).robot_start,
        vec![Area::Nest, Area::Cache]
    );
    assert_eq!(b(Role::Dropper).robot_start, vec![Area::Source]);
    assert_eq!(
        b(Role::Collector).robot_start,
        vec![Area::Nest, Area::Cache]
    );
    assert_eq!(
        [Role::Generalist, Role::Dropper, Role::Collector].map(|r| (
            b(r).objects,
            b(r).object_start,
            b(r).fitness_area
        )),
        [
            (7, Area::Source, Area::Nest),
            (7, Area::Source, Area::Cache),
            (7, Area::Cache, Area::Nest)
        ]
    );
    let p = &c.posteval;
    assert_eq!(
        (p.time, p.trials, p.objects, p.selection_trials),
        (300.0, 10, 7, 10)
    );
    let a = &c.world;
    assert_eq!(
        (a.length, a.width, a.nest_end, a.cache_end, a.slope_end),
        (7.5, 4.0, 1.5, 2.5, 6.5)
    );
    assert_eq!(a.area_codes, [0.2, 0.4, 0.6, 0.8]);
    assert_eq!(a.lights, vec![[-0.1, 0.5], [-0.1, 2.0], [-0.1, 3.5]]);
    assert_eq!(
        (a.object_radius, a.object_height, a.object_mass),
        (0.10, 0.06, 1.0)
    );
    let r = &c.robot;
    assert_eq!((r.radius, r.v_max, r.omega_max), (0.171, 0.31, 1.9));
    assert_eq!((r.linear_accel_max, r.angular_accel_max), (0.9, 7.7));
    assert_eq!((r.control_period, r.substeps), (0.1, 2));
    let s = &c.sensors;
    assert_eq!(
        s.ir_angles_deg,
        [-65.5, -38.0, -20.0, -3.0, 14.3, 34.0, 65.3]
    );
    assert_eq!((s.ir_range, s.ir_decay, s.ir_noise_sd), (0.2, 27.2, 0.02));
    assert_eq!((s.lidar_range, s.lidar_noise_sd), (1.0, 0.01));
    assert_eq!(
        s.ground_positions,
        [[0.16, 0.045], [0.16, -0.045], [0.06, 0.145], [0.06, -0.145]]
    );
    assert_eq!(s.ground_correct_prob, 0.85);
    // front, right, left, back
    assert_eq!(s.light_codes, [0.2, 0.4, 0.6, 0.8]);
}

fn key(generation: u64, individual: u64) -> evo::EvalKey {
    evo::EvalKey {
        run: 2,
        generation,
        individual,
        trial: 0,
    }
}

fn start(role: Role, seeds: (u64, u64)) -> World {
    Behaviour::new(role, BehaviourParams::spec(role))
        .build_world(&WorldConfig::spec_default(), seeds.0, seeds.1)
        .unwrap()
}

fn poses(w: &World) -> String {
    format!(
        "{:?} {:?}",
        w.robots()
            .iter()
            .map(|r| (r.x, r.y, r.theta))
            .collect::<Vec<_>>(),
        w.objects().iter().map(|o| (o.x, o.y)).collect::<Vec<_>>()
    )
}

#[test]
fn start_conditions_are_shared_within_a_generation_and_drawn_anew_each_generation() {
    for role in [Role::Generalist, Role::Dropper, Role::Collector] {
        let (a, b) = (
            evolution_seeds(9, role, key(4, 0)),
            evolution_seeds(9, role, key(4, 17)),
        );
        // Same conditions, different noise for two individuals of a generation.
        assert_eq!(a.0, b.0);
        assert_ne!(a.1, b.1);
        assert_eq!(poses(&start(role, a)), poses(&start(role, b)));
        // The next generation starts elsewhere.
        let c = evolution_seeds(9, role, key(5, 0));
        assert_ne!(poses(&start(role, a)), poses(&start(role, c)));
    }
}

#[test]
fn each_behaviour_starts_in_its_areas() {
    let cfg = WorldConfig::spec_default();
    for role in [Role::Generalist, Role::Dropper, Role::Collector] {
        let p = BehaviourParams::spec(role);
        let mut seen = Vec::new();
        for g in 0..200 {
            let w = start(role, evolution_seeds(1, role, key(g, 0)));
            let area = cfg.arena().area_of(w.robots()[0].x);
            assert!(p.robot_start.contains(&area), "{role}: robot in {area:?}");
            assert_eq!(w.count_in(p.object_start), p.objects, "{role}: objects");
            if !seen.contains(&area) {
                seen.push(area);
            }
        }
        // Every start area is used (the generalist and collector: nest and cache).
        assert_eq!(seen.len(), p.robot_start.len(), "{role}: {seen:?}");
    }
}

#[test]
fn fitness_counts_the_objects_in_each_behaviours_area() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut w = World::new(WorldConfig::spec_default(), 1);
    // 1 in the nest, 2 in the cache, 4 in the source.
    w.place_objects(Area::Nest, 1, &mut rng).unwrap();
    w.place_objects(Area::Cache, 2, &mut rng).unwrap();
    w.place_objects(Area::Source, 4, &mut rng).unwrap();
    let fitness = |r: Role| Behaviour::new(r, BehaviourParams::spec(r)).fitness(&w);
    assert_eq!(fitness(Role::Generalist), 1.0);
    assert_eq!(fitness(Role::Dropper), 2.0);
    assert_eq!(fitness(Role::Collector), 1.0);
}
