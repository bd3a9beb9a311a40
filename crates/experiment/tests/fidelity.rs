//! The fidelity levels behind one world interface: `model.fidelity` selects the level,
//! the dynamic level faces the same trials and is deterministic across threads and re-runs,
//! and the kinematic default is untouched.

use evo::{EvalKey, Evaluator, FitnessFn, Genome, LocalEvaluator, Task};
use experiment::behaviour::BehaviourFitness;
use experiment::level::{Fidelity, Level};
use experiment::overrides::Grid;
use experiment::post_eval::{self, Team, TeamRobot};
use experiment::{Config, Setup};
use rand::{RngExt, SeedableRng};
use sim::{Area, Role};

/// Short episodes so the rigid-body level stays quick in tests.
fn short(fidelity: &str) -> Setup {
    let mut c = Config::default();
    for b in [&mut c.generalist, &mut c.dropper, &mut c.collector] {
        b.eval_time = 30.0;
    }
    c.posteval.time = 30.0;
    c.posteval.trials = 3;
    let grid = Grid::parse(&[format!("model.fidelity={fidelity}")]).unwrap();
    grid.setup(&c, &grid.cells()[0]).unwrap()
}

fn genomes(n: usize) -> Vec<Genome> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    (0..n)
        .map(|_| {
            Genome(
                (0..evo::Layout::SPEC.genome_len())
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect(),
            )
        })
        .collect()
}

#[test]
fn model_fidelity_selects_the_level_and_the_default_writes_nothing_new() {
    let k = Setup::spec_default();
    assert_eq!(k.level(), Level::Kinematic);
    let text = k.config.to_toml();
    assert!(
        !text.contains("[model]") && !text.contains("[dynamic]"),
        "{text}"
    );
    let d = short("dynamic");
    assert_eq!(d.level().fidelity(), Fidelity::Dynamic);
    assert_eq!(d.level(), Level::Dynamic(dynamic::DynamicParams::default()));
    assert!(d.config.to_toml().contains("fidelity = \"dynamic\""));
    assert_eq!(d.behaviour(Role::Dropper).level, d.level());
    // A file says the same.
    let c = Config::from_toml("[model]\nfidelity = \"dynamic\"\n", "f.toml").unwrap();
    assert_eq!(c.model.fidelity, Fidelity::Dynamic);
    // Bad values are refused with the key.
    let e = Config::from_toml("[model]\nfidelity = \"gazebo\"\n", "f.toml").unwrap_err();
    assert!(e.to_string().contains("gazebo"), "{e}");
    let mut c = Config::default();
    c.model.fidelity = Fidelity::Dynamic;
    c.world.slope_deg = 0.5;
    let e = c.validate("f.toml", None).unwrap_err().to_string();
    assert!(e.contains("world.slope_deg"), "{e}");
    // At the kinematic level the [dynamic] section is not checked.
    c.model.fidelity = Fidelity::Kinematic;
    assert!(c.validate("f.toml", None).is_ok());
}

#[test]
fn dynamic_evolution_fitness_is_the_same_on_one_and_two_threads_and_when_re_run() {
    let setup = short("dynamic");
    let pool = genomes(6);
    for role in [Role::Generalist, Role::Collector] {
        let f = BehaviourFitness::new(&setup, role, 3);
        let tasks: Vec<Task> = pool
            .iter()
            .enumerate()
            .map(|(i, g)| Task {
                genome: g,
                key: EvalKey {
                    run: 1,
                    generation: 0,
                    individual: i as u64,
                    trial: 0,
                },
            })
            .collect();
        let one = LocalEvaluator::new(f.clone(), 1)
            .unwrap()
            .evaluate(&tasks)
            .unwrap();
        let two = LocalEvaluator::new(f.clone(), 2)
            .unwrap()
            .evaluate(&tasks)
            .unwrap();
        let serial: Vec<f64> = tasks.iter().map(|t| f.fitness(t.genome, t.key)).collect();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one), bits(&two), "{role}");
        assert_eq!(bits(&one), bits(&serial), "{role}");
    }
}

#[test]
fn dynamic_team_trials_face_the_kinematic_trials_and_do_not_depend_on_threads() {
    let dynamic = short("dynamic");
    let kinematic = short("kinematic");
    let g = genomes(2);
    let team = |name: &str, a: &Genome, b: &Genome| Team {
        name: name.into(),
        robots: vec![
            TeamRobot {
                role: Role::Generalist,
                start: Area::Nest,
                genome: a.clone(),
            },
            TeamRobot {
                role: Role::Generalist,
                start: Area::Source,
                genome: b.clone(),
            },
        ],
    };
    let teams = [team("G1", &g[0], &g[0]), team("G2", &g[1], &g[1])];
    let run = |setup: &Setup, threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| post_eval::evaluate_teams(setup, &teams, 7).unwrap())
    };
    let d1 = run(&dynamic, 1);
    let d2 = run(&dynamic, 2);
    assert_eq!(d1, d2);
    assert_eq!(d1, run(&dynamic, 1));
    let k = run(&kinematic, 2);
    assert_eq!(d1.len(), k.len());
    for (a, b) in d1.iter().zip(&k) {
        assert_eq!((&a.team, a.trial, &a.starts), (&b.team, b.trial, &b.starts));
    }
}

#[test]
fn replays_refuse_the_dynamic_level() {
    let setup = short("dynamic");
    let g = genomes(1).remove(0);
    let key = EvalKey {
        run: 1,
        generation: 0,
        individual: 0,
        trial: 0,
    };
    let e = experiment::replay::record_evaluation(&setup, Role::Dropper, &g, 1, key)
        .expect_err("refused");
    assert!(e.to_string().contains("model.fidelity"), "{e}");
}

/// `short` with `evolution.fidelity_switch = g` (at the dynamic level after it).
fn switched(g: usize) -> Setup {
    let mut c = short("dynamic").config;
    c.evolution.fidelity_switch = Some(g);
    c.validate("test", None).unwrap()
}

#[test]
fn a_fidelity_switch_evaluates_earlier_generations_kinematically_and_later_ones_dynamically() {
    let setup = switched(2);
    let kinematic = short("kinematic");
    let dynamic = short("dynamic");
    assert!(setup.config.to_toml().contains("fidelity_switch = 2"));
    assert!(!Setup::spec_default()
        .config
        .to_toml()
        .contains("fidelity_switch"));
    for g in 0..4 {
        let want = if g < 2 {
            Fidelity::Kinematic
        } else {
            Fidelity::Dynamic
        };
        assert_eq!(setup.level_at(g).fidelity(), want, "generation {g}");
        assert_eq!(dynamic.level_at(g).fidelity(), Fidelity::Dynamic);
        assert_eq!(kinematic.level_at(g).fidelity(), Fidelity::Kinematic);
    }
    // Everything after evolution runs at the level after the switch.
    assert_eq!(setup.level().fidelity(), Fidelity::Dynamic);
    let pool = genomes(4);
    for role in [Role::Dropper, Role::Collector] {
        let f = BehaviourFitness::new(&setup, role, 3);
        let fk = BehaviourFitness::new(&kinematic, role, 3);
        let fd = BehaviourFitness::new(&dynamic, role, 3);
        for generation in 0..4u64 {
            assert_eq!(
                f.behaviour_at(generation).level.fidelity(),
                if generation < 2 {
                    Fidelity::Kinematic
                } else {
                    Fidelity::Dynamic
                }
            );
            for (i, genome) in pool.iter().enumerate() {
                let key = EvalKey {
                    run: 1,
                    generation,
                    individual: i as u64,
                    trial: 0,
                };
                let own = if generation < 2 { &fk } else { &fd };
                assert_eq!(
                    f.fitness(genome, key).to_bits(),
                    own.fitness(genome, key).to_bits(),
                    "{role} generation {generation} individual {i}"
                );
            }
        }
    }
}

#[test]
fn a_sim_seconds_budget_counts_both_levels_episodes_alike() {
    use experiment::study::budget::{allocate, Plan, Unit};
    // An episode costs its eval_time whatever level runs it: a switch changes no
    // allocation (the generations a budget buys, its evaluations and sim-seconds used).
    for unit in [Unit::SimSeconds, Unit::Evaluations] {
        let plan = Plan {
            budgets: vec![3000, 9000],
            unit,
            split: 0.5,
            runs: 2,
            independent: false,
            both: false,
            candidates: 1,
        };
        let one = short("dynamic");
        let two = switched(3);
        for &b in &plan.budgets {
            assert_eq!(allocate(&one, &plan, b), allocate(&two, &plan, b), "{b}");
            assert_eq!(
                allocate(&short("kinematic"), &plan, b),
                allocate(&two, &plan, b)
            );
        }
        // Generalist: 30 s episodes, 100 per generation: 9000 sim-seconds buy 3 generations.
        if unit == Unit::SimSeconds {
            assert_eq!(allocate(&two, &plan, 9000)[0].generations, 3);
        }
    }
}
