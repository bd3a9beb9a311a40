//! Behaviours (generalist, dropper, collector): their start conditions, episode length and
//! fitness (docs/model.md), and the fitness functions evolution uses: one behaviour's
//! ([`BehaviourFitness`]) and all three at once ([`StepFitness`], for a lockstep step that
//! evaluates runs of several behaviours as one batch, each task's key tagged with its
//! behaviour by [`tag_key`]).

use evo::seed::{self, Purpose};
use evo::{Controller, EvalKey, FitnessFn, Genome};
use sim::{PlacementError, Role, World, WorldConfig};

use crate::config::{BehaviourParams, Setup};
use crate::episode;
use crate::level::Level;
use crate::starts::BehaviourStart;

/// Stable index of a role in seed derivations and file layouts.
pub fn role_index(role: Role) -> u64 {
    match role {
        Role::Generalist => 0,
        Role::Dropper => 1,
        Role::Collector => 2,
    }
}

/// A behaviour's evolution setup.
#[derive(Clone, Debug, PartialEq)]
pub struct Behaviour {
    /// The role being evolved.
    pub role: Role,
    /// Its start conditions, duration and fitness.
    pub params: BehaviourParams,
    /// Robots per evaluation (`evolution.team_size`): clones of the evaluated genome.
    pub robots: usize,
    /// The fidelity level its evaluations run at.
    pub level: Level,
}

impl Behaviour {
    /// A behaviour from its parameters, one robot per evaluation.
    pub fn new(role: Role, params: BehaviourParams) -> Self {
        Behaviour {
            role,
            params,
            robots: 1,
            level: Level::Kinematic,
        }
    }

    /// The same behaviour evaluated at `level`.
    pub fn at_level(mut self, level: Level) -> Self {
        self.level = level;
        self
    }

    /// The same behaviour evaluated as `robots` clones.
    pub fn with_robots(mut self, robots: usize) -> Self {
        self.robots = robots;
        self
    }

    /// Control steps of one evaluation.
    pub fn steps(&self, cfg: &WorldConfig) -> u64 {
        cfg.steps_for(self.params.eval_time)
    }

    /// The start world for initial conditions `conditions_seed`, with sensor noise from
    /// `noise_seed` ([`BehaviourStart::build_world`]).
    pub fn build_world(
        &self,
        cfg: &WorldConfig,
        conditions_seed: u64,
        noise_seed: u64,
    ) -> Result<World, PlacementError> {
        self.start().build_world(cfg, conditions_seed, noise_seed)
    }

    /// Checks that each start area alone holds the bodies
    /// ([`BehaviourStart::try_every_area`]).
    pub fn try_all_starts(&self, cfg: &WorldConfig) -> Result<(), PlacementError> {
        self.start().try_every_area(cfg)
    }

    /// Where its evaluations start.
    pub fn start(&self) -> BehaviourStart<'_> {
        self.params.start(self.role, self.robots)
    }

    /// Fitness of the final world: objects in the fitness area.
    pub fn fitness(&self, world: &World) -> f64 {
        world.count_in(self.params.fitness_area) as f64
    }

    /// One evaluation of `genome` with the given seeds, at the behaviour's level; `None`
    /// if the start placement failed (validation makes this practically impossible).
    pub fn evaluate(
        &self,
        cfg: &WorldConfig,
        controller: &Controller,
        genome: &Genome,
        conditions_seed: u64,
        noise_seed: u64,
    ) -> Option<f64> {
        if let Level::Dynamic(_) = self.level {
            let start = self.build_world(cfg, conditions_seed, noise_seed).ok()?;
            let Ok(net) = controller.network(genome) else {
                return Some(0.0);
            };
            let mut nets = vec![net; self.robots];
            let steps = self.steps(cfg);
            let area = self.params.fitness_area;
            return Some(self.level.run(start, noise_seed, &mut nets, steps, area) as f64);
        }
        self.evaluate_observed(
            cfg,
            controller,
            genome,
            conditions_seed,
            noise_seed,
            &mut |_, _| {},
        )
        .ok()
    }

    /// As [`Behaviour::evaluate`] at the kinematic level (whatever the behaviour's level),
    /// calling `observe` with the start world (no readings) and after every step (see
    /// [`episode::run`]); placement errors are returned.
    pub fn evaluate_observed(
        &self,
        cfg: &WorldConfig,
        controller: &Controller,
        genome: &Genome,
        conditions_seed: u64,
        noise_seed: u64,
        observe: &mut impl FnMut(&World, &episode::Readings),
    ) -> Result<f64, PlacementError> {
        let mut world = self.build_world(cfg, conditions_seed, noise_seed)?;
        // The caller checked the genome length against the layout.
        let Ok(net) = controller.network(genome) else {
            return Ok(0.0);
        };
        observe(&world, &[]);
        let mut nets = vec![net; self.robots];
        episode::run(&mut world, &mut nets, self.steps(cfg), observe);
        Ok(self.fitness(&world))
    }
}

impl Setup {
    /// The behaviour of `role`.
    pub fn behaviour(&self, role: Role) -> Behaviour {
        Behaviour::new(role, self.config.behaviour(role).clone())
            .with_robots(self.config.evolution.team_size)
            .at_level(self.level())
    }
}

/// Seeds (conditions, noise) of an evolution evaluation under `master`: a generation's
/// evaluations (trial 0) share their initial conditions; the fresh trials of
/// `evolution.reevaluate` (trial t ≥ 1) draw their own, the same for every candidate.
pub fn evolution_seeds(master: u64, role: Role, key: EvalKey) -> (u64, u64) {
    let r = role_index(role);
    let conditions = if key.trial == 0 {
        seed::derive(master, Purpose::Conditions, &[r, key.run, key.generation])
    } else {
        seed::derive(
            master,
            Purpose::Conditions,
            &[r, key.run, key.generation, key.trial],
        )
    };
    (
        conditions,
        seed::derive(
            master,
            Purpose::Noise,
            &[r, key.run, key.generation, key.individual, key.trial],
        ),
    )
}

/// The fitness function of evolution for one behaviour: one evaluation in its setup,
/// initial conditions shared by the generation, noise per individual. With
/// `evolution.fidelity_switch = G` the generations before `G` are evaluated at the
/// kinematic level and the later ones at the setup's level (the key's generation decides,
/// so any evaluator, thread count or resume gives the same fitness).
#[derive(Clone, Debug)]
pub struct BehaviourFitness {
    world: WorldConfig,
    controller: Controller,
    behaviour: Behaviour,
    /// With a fidelity switch at generation `G`: `G` and the behaviour at the kinematic
    /// level, for the generations before it.
    before_switch: Option<(u64, Behaviour)>,
    master: u64,
}

impl BehaviourFitness {
    /// The fitness function of `role` under `setup` with master seed `master`.
    pub fn new(setup: &Setup, role: Role, master: u64) -> Self {
        let behaviour = setup.behaviour(role);
        let before_switch = setup
            .config
            .evolution
            .fidelity_switch
            .map(|g| (g as u64, behaviour.clone().at_level(Level::Kinematic)));
        BehaviourFitness {
            world: setup.world.clone(),
            controller: setup.controller(),
            behaviour,
            before_switch,
            master,
        }
    }

    /// The behaviour (at the level of the generations after any fidelity switch).
    pub fn behaviour(&self) -> &Behaviour {
        &self.behaviour
    }

    /// The behaviour generation `generation` is evaluated as (its level:
    /// [`Setup::level_at`]).
    pub fn behaviour_at(&self, generation: u64) -> &Behaviour {
        match &self.before_switch {
            Some((g, kinematic)) if generation < *g => kinematic,
            _ => &self.behaviour,
        }
    }
}

impl FitnessFn for BehaviourFitness {
    fn fitness(&self, genome: &Genome, key: EvalKey) -> f64 {
        let (c, n) = evolution_seeds(self.master, self.behaviour.role, key);
        self.behaviour_at(key.generation)
            .evaluate(&self.world, &self.controller, genome, c, n)
            .unwrap_or(0.0)
    }
}

/// Bit position of the behaviour tag in [`EvalKey::run`] of a task of a mixed batch
/// ([`tag_key`]); run numbers stay far below it.
const ROLE_TAG_SHIFT: u32 = 56;

/// `key` tagged with `role` (1 + its [`role_index`] in the top byte of `run`), so that a
/// batch mixing several behaviours' evaluations says which each is for. [`StepFitness`]
/// removes the tag before evaluating: results are those of the untagged key.
pub fn tag_key(key: EvalKey, role: Role) -> EvalKey {
    EvalKey {
        run: key.run | ((1 + role_index(role)) << ROLE_TAG_SHIFT),
        ..key
    }
}

/// The behaviour a [`tag_key`]-tagged key names and the key without its tag (`None`: no
/// or an unknown tag).
pub fn untag_key(key: EvalKey) -> Option<(Role, EvalKey)> {
    let tag = key.run >> ROLE_TAG_SHIFT;
    let role = Role::ALL.into_iter().find(|&r| 1 + role_index(r) == tag)?;
    let run = key.run & ((1 << ROLE_TAG_SHIFT) - 1);
    Some((role, EvalKey { run, ..key }))
}

/// The fitness functions of all three behaviours under one setup and master seed, for a
/// batch whose keys are tagged with their behaviour ([`tag_key`]): a task is evaluated by
/// its behaviour's [`BehaviourFitness`] with the untagged key, so its fitness is bit-for-bit
/// the one a batch of that behaviour alone gives; a pair task of coevolution
/// ([`crate::coevolution::pair_key`]) by [`crate::coevolution::PairFitness`]. An untagged
/// key evaluates to NaN (a bug: the caller did not tag it), which no genome can earn.
#[derive(Clone, Debug)]
pub struct StepFitness {
    by_role: Vec<BehaviourFitness>,
    /// Coevolution's pair tasks ([`crate::coevolution::pair_key`]).
    pairs: crate::coevolution::PairFitness,
}

impl StepFitness {
    /// The fitness functions of every behaviour of `setup` under master seed `master`.
    pub fn new(setup: &Setup, master: u64) -> Self {
        StepFitness {
            by_role: Role::ALL
                .into_iter()
                .map(|r| BehaviourFitness::new(setup, r, master))
                .collect(),
            pairs: crate::coevolution::PairFitness::new(setup, master),
        }
    }
}

impl FitnessFn for StepFitness {
    fn fitness(&self, genome: &Genome, key: EvalKey) -> f64 {
        match untag_key(key) {
            Some((role, key)) => self.by_role[role_index(role) as usize].fitness(genome, key),
            // A pair task of coevolution, or NaN.
            None => self.pairs.fitness(genome, key),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Setup;

    #[test]
    fn a_behaviour_with_a_team_size_places_that_many_clones_in_its_start_areas() {
        let setup = Setup::spec_default();
        let cfg = &setup.world;
        for role in Role::ALL {
            let b = setup.behaviour(role).with_robots(5);
            for seed in 0..4 {
                let w = b.build_world(cfg, seed, 0).unwrap();
                assert_eq!(w.robots().len(), 5);
                assert_eq!(w.objects().len(), b.params.objects);
                for r in w.robots() {
                    assert_eq!(r.role, role);
                    let area = cfg.arena().area_of(r.x);
                    assert!(b.params.robot_start.contains(&area), "{role}: {area}");
                }
            }
        }
        // The generalist's robots draw their areas one by one: both areas occur.
        let b = setup.behaviour(Role::Generalist).with_robots(8);
        let w = b.build_world(cfg, 1, 0).unwrap();
        let nest = w.robots().iter().filter(|r| r.x < 1.5).count();
        assert!(nest > 0 && nest < 8, "{nest}");
        assert_eq!(setup.behaviour(Role::Dropper).robots, 1);
    }

    #[test]
    fn tags_round_trip_and_step_fitness_is_each_behaviours_own() {
        let mut c = crate::Config::default();
        for b in [&mut c.generalist, &mut c.dropper, &mut c.collector] {
            b.eval_time = 20.0;
        }
        let setup = c.validate("test", None).unwrap();
        let step = StepFitness::new(&setup, 9);
        let genome = crate::post_eval::input_driven_genome();
        let mut own_values = Vec::new();
        for individual in 0..3 {
            let key = EvalKey {
                run: 4,
                generation: 2,
                individual,
                trial: 0,
            };
            assert_eq!(untag_key(key), None);
            assert!(step.fitness(&genome, key).is_nan());
            for role in Role::ALL {
                let tagged = tag_key(key, role);
                assert_ne!(tagged, key);
                assert_eq!(untag_key(tagged), Some((role, key)));
                let own = BehaviourFitness::new(&setup, role, 9).fitness(&genome, key);
                let mixed = step.fitness(&genome, tagged);
                assert_eq!(mixed.to_bits(), own.to_bits(), "{role} {individual}");
                own_values.push(own.to_bits());
            }
        }
        // Each tag reaches its own behaviour's function (with these short episodes the
        // fitnesses above are all 0, so check where the dispatch goes).
        for role in Role::ALL {
            let key = EvalKey {
                run: 1,
                generation: 0,
                individual: 0,
                trial: 0,
            };
            let (r, _) = untag_key(tag_key(key, role)).unwrap();
            assert_eq!(step.by_role[role_index(r) as usize].behaviour().role, role);
        }
        assert!(!own_values.is_empty());
    }
}
