//! Cooperative coevolution (`[coevolution]`, docs/model.md "Cooperative coevolution"): a
//! dropper population and a collector population evolved together, each member scored
//! as one robot of a dropper–collector pair in the post-evaluation's start layout (the
//! collector in the nest, the dropper in the source, [`PAIR_STARTS`]); the fitness is the
//! pair's score, the objects in the nest at the end of `coevolution.eval_time`.
//!
//! The pairing scheme (Potter & De Jong's best-of-previous-generation collaborator): in
//! generation 0 member i of each population is paired with member i of the other; from
//! generation 1 on every member is paired with the other population's best genome of the
//! previous generation (its champion, i.e. the best genome that generation wrote — with
//! `evolution.reevaluate`, the best mean over fresh trials). Each population's fitness is
//! its own evaluation: a dropper and its partner are scored on the dropper population's
//! trial streams, a collector and its partner on the collector population's.
//!
//! What a pair evaluation is travels in its task, so that any evaluator — threads, or
//! every MPI rank — runs it: the genome holds the dropper's genes, then the collector's
//! ([`pair_genome`]), the key is tagged with the population it scores ([`pair_key`]).
//! [`crate::behaviour::StepFitness`] dispatches such tasks to [`PairFitness`].
//!
//! Never does IO; the loop that advances the two populations is [`crate::run::coevolve`].

use evo::seed::{self, Purpose};
use evo::{Controller, EvalKey, FitnessFn, Genome};
use sim::{Area, Role, WorldConfig};

use crate::config::Setup;
use crate::level::Level;
use crate::starts::TeamStart;
pub use crate::starts::PAIR_STARTS;

/// Seed-derivation tag of the pair evaluations of coevolution.
const COEVOLUTION_TAG: u64 = 60;

/// Bit position of the tag in [`EvalKey::run`] (as [`crate::behaviour::tag_key`]'s).
const TAG_SHIFT: u32 = 56;
/// Tag of a pair task scoring the dropper population (+ 1: the collector population);
/// the behaviours' tags are 1–3.
const PAIR_TAG: u64 = 4;

/// The genome of a pair task: the dropper's genes, then the collector's.
pub fn pair_genome(dropper: &Genome, collector: &Genome) -> Genome {
    Genome(
        dropper
            .0
            .iter()
            .chain(collector.0.iter())
            .copied()
            .collect(),
    )
}

/// `key` (of a member of `role`'s population, dropper or collector) tagged as a pair task.
pub fn pair_key(key: EvalKey, role: Role) -> EvalKey {
    let population = u64::from(role == Role::Collector);
    EvalKey {
        run: key.run | ((PAIR_TAG + population) << TAG_SHIFT),
        ..key
    }
}

/// The population a [`pair_key`]-tagged key scores and the key without its tag (`None`:
/// not a pair task).
pub fn untag_pair(key: EvalKey) -> Option<(Role, EvalKey)> {
    let role = match key.run >> TAG_SHIFT {
        PAIR_TAG => Role::Dropper,
        t if t == PAIR_TAG + 1 => Role::Collector,
        _ => return None,
    };
    let run = key.run & ((1 << TAG_SHIFT) - 1);
    Some((role, EvalKey { run, ..key }))
}

/// Seeds (conditions, noise) of a pair evaluation of `role`'s population under `master`:
/// as a behaviour's evolution seeds, a generation's evaluations (trial 0) share their
/// start conditions, the fresh trials of `evolution.reevaluate` draw their own; the noise
/// is the member's own.
pub fn pair_seeds(master: u64, role: Role, key: EvalKey) -> (u64, u64) {
    let population = crate::behaviour::role_index(role);
    let mut path = vec![COEVOLUTION_TAG, population, key.run, key.generation];
    if key.trial > 0 {
        path.push(key.trial);
    }
    let conditions = seed::derive(master, Purpose::Conditions, &path);
    let noise = seed::derive(
        master,
        Purpose::Noise,
        &[
            COEVOLUTION_TAG,
            population,
            key.run,
            key.generation,
            key.individual,
            key.trial,
        ],
    );
    (conditions, noise)
}

/// The fitness function of coevolution's pair tasks ([`pair_genome`], [`pair_key`]) under
/// one setup and master seed.
#[derive(Clone, Debug)]
pub struct PairFitness {
    world: WorldConfig,
    controller: Controller,
    objects: usize,
    steps: u64,
    /// The level of generations from `evolution.fidelity_switch` on (the setup's level).
    level: Level,
    fidelity_switch: Option<u64>,
    master: u64,
}

impl PairFitness {
    /// The pair evaluations of `setup` under master seed `master`.
    pub fn new(setup: &Setup, master: u64) -> Self {
        let c = &setup.config.coevolution;
        PairFitness {
            world: setup.world.clone(),
            controller: setup.controller(),
            objects: c.objects,
            steps: setup.world.steps_for(c.eval_time),
            level: setup.level(),
            fidelity_switch: setup.config.evolution.fidelity_switch.map(|g| g as u64),
            master,
        }
    }

    /// The score of `dropper` and `collector` as a pair in the evaluation `key` (untagged)
    /// of `role`'s population: the objects in the nest at the end.
    pub fn score(&self, dropper: &Genome, collector: &Genome, role: Role, key: EvalKey) -> f64 {
        let (conditions, noise) = pair_seeds(self.master, role, key);
        let Ok(start) = TeamStart::build(
            &self.world,
            self.objects,
            &PAIR_STARTS,
            conditions,
            0,
            noise,
        ) else {
            return 0.0;
        };
        let (Ok(c), Ok(d)) = (
            self.controller.network(collector),
            self.controller.network(dropper),
        ) else {
            return 0.0;
        };
        // World order: the collector (nest) first, then the dropper (source).
        let mut nets = [c, d];
        let level = match self.fidelity_switch {
            Some(g) if key.generation < g => &Level::Kinematic,
            _ => &self.level,
        };
        level.run(start, noise, &mut nets, self.steps, Area::Nest) as f64
    }
}

impl FitnessFn for PairFitness {
    /// A pair task's score; NaN (which no genome can earn) for a task that is not one.
    fn fitness(&self, genome: &Genome, key: EvalKey) -> f64 {
        let Some((role, key)) = untag_pair(key) else {
            return f64::NAN;
        };
        let half = genome.0.len() / 2;
        if !genome.0.len().is_multiple_of(2) {
            return f64::NAN;
        }
        let dropper = Genome(genome.0[..half].to_vec());
        let collector = Genome(genome.0[half..].to_vec());
        self.score(&dropper, &collector, role, key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(run: u64, generation: u64, individual: u64, trial: u64) -> EvalKey {
        EvalKey {
            run,
            generation,
            individual,
            trial,
        }
    }

    #[test]
    fn pair_tags_round_trip_and_differ_from_the_behaviours_tags() {
        let k = key(3, 7, 11, 0);
        for role in [Role::Dropper, Role::Collector] {
            let t = pair_key(k, role);
            assert_ne!(t, k);
            assert_eq!(untag_pair(t), Some((role, k)));
            assert_eq!(crate::behaviour::untag_key(t), None, "{role}");
        }
        assert_ne!(pair_key(k, Role::Dropper), pair_key(k, Role::Collector));
        assert_eq!(untag_pair(k), None);
        for role in Role::ALL {
            assert_eq!(untag_pair(crate::behaviour::tag_key(k, role)), None);
        }
    }

    #[test]
    fn a_pair_genome_is_the_droppers_genes_then_the_collectors() {
        let g = pair_genome(&Genome(vec![1.0, 2.0]), &Genome(vec![3.0, 4.0]));
        assert_eq!(g.0, vec![1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn generations_share_start_conditions_and_members_have_their_own_noise() {
        let (c0, n0) = pair_seeds(1, Role::Dropper, key(1, 2, 0, 0));
        let (c1, n1) = pair_seeds(1, Role::Dropper, key(1, 2, 1, 0));
        assert_eq!(c0, c1);
        assert_ne!(n0, n1);
        let (c2, _) = pair_seeds(1, Role::Collector, key(1, 2, 0, 0));
        let (c3, _) = pair_seeds(1, Role::Dropper, key(1, 3, 0, 0));
        let (c4, _) = pair_seeds(1, Role::Dropper, key(1, 2, 0, 1));
        assert!(c2 != c0 && c3 != c0 && c4 != c0);
    }

    #[test]
    fn the_pair_is_scored_in_the_post_evaluation_layout_with_the_collector_first() {
        let mut c = crate::Config::default();
        c.coevolution.enabled = true;
        c.coevolution.eval_time = 3.0;
        let setup = c.validate("test", None).unwrap();
        let f = PairFitness::new(&setup, 5);
        let k = key(1, 0, 0, 0);
        let (conditions, noise) = pair_seeds(5, Role::Dropper, k);
        let w = TeamStart::build(&setup.world, 7, &PAIR_STARTS, conditions, 0, noise).unwrap();
        assert_eq!(w.robots()[0].role, Role::Collector);
        assert!(w.robots()[0].x < setup.world.arena().nest_end);
        assert_eq!(w.robots()[1].role, Role::Dropper);
        // The same pair through the task path and directly; a malformed task is NaN.
        let g = crate::post_eval::input_driven_genome();
        let task = f.fitness(&pair_genome(&g, &g), pair_key(k, Role::Dropper));
        assert_eq!(task.to_bits(), f.score(&g, &g, Role::Dropper, k).to_bits());
        assert!(f.fitness(&pair_genome(&g, &g), k).is_nan());
        assert!(f
            .fitness(&Genome(vec![0.0; 3]), pair_key(k, Role::Dropper))
            .is_nan());
    }
}
