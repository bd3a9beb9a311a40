//! Running atta under MPI (`--mpi`, cargo feature `mpi`): rank 0 runs the EA exactly as a
//! single process does and is the only rank that writes files or prints; every other rank
//! is a worker that evaluates the batches rank 0 sends until it is told to stop.
//!
//! The batching, the message format and the worker loop are transport-agnostic and tested
//! in `evo::distributed`; this module only moves their words with rsmpi (Open MPI) and maps
//! a batch's [`evo::distributed::FitnessId`] (behaviour index, master seed) back to the
//! behaviour's fitness function, which every rank builds from the same `Setup` (same argv,
//! same configuration file — checked by a fingerprint in the workers' hello). A sweep has
//! one setup per cell: every rank builds all of them, and the function id is
//! `3 × (index of the cell's world and behaviours) + behaviour index`; cells that differ
//! only in evolution, study or post-evaluation keys share their fitness functions.
//!
//! Without `--mpi` nothing here touches MPI ([`join`] returns [`Node::Alone`]); without the
//! feature [`Master`] cannot exist and [`join`] refuses `--mpi`.
//!
//! Waiting never blocks inside MPI: Open MPI's blocking receive busy-polls a core, which
//! would take CPU from rank 0 while it writes files or post-evaluates on a shared node.
//! Messages are polled with `MPI_Improbe` and short sleeps ([`evo::distributed::idle_pause`]).

use anyhow::Result;
use experiment::Setup;

pub use imp::Master;

/// What this process is in the job.
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
pub enum Node {
    /// No `--mpi`: a single process, MPI untouched.
    Alone,
    /// Rank 0 of an MPI job: runs the command, evaluates with every rank.
    Master(Master),
    /// A worker rank whose work is done (it was told to stop); the command must return
    /// without doing anything else.
    Worker,
}

/// Joins the MPI job when `mpi` is set: on rank 0 waits for every worker's hello and
/// returns the [`Master`]; on other ranks serves batches until rank 0 stops them and
/// returns [`Node::Worker`] (a worker that fails prints its error and aborts the job).
pub fn join(mpi: bool, setup: &Setup, threads: usize) -> Result<Node> {
    join_cells(mpi, std::slice::from_ref(setup), threads)
}

/// [`join`] for a job whose runs use any of several setups (the cells of a sweep).
pub fn join_cells(mpi: bool, setups: &[Setup], threads: usize) -> Result<Node> {
    if !mpi {
        return Ok(Node::Alone);
    }
    imp::join(setups, threads)
}

/// The configuration fingerprint every rank must share (of one setup: its configuration;
/// of several: all of them, in order).
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
fn fingerprint(setups: &[Setup]) -> u64 {
    let text: String = setups.iter().map(|s| s.config.to_toml()).collect();
    evo::distributed::fingerprint(text.as_bytes())
}

/// What a run's fitness functions depend on: the configuration without the evolution,
/// study and post-evaluation keys (the master seed travels in the batch).
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
fn fitness_key(setup: &Setup) -> String {
    let mut c = setup.config.clone();
    c.evolution = Default::default();
    c.study = Default::default();
    c.posteval = Default::default();
    c.to_toml()
}

/// What a post-evaluation's trials depend on: the configuration without the evolution
/// and study keys (the master seed travels in the batch).
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
fn trial_key(setup: &Setup) -> String {
    let mut c = setup.config.clone();
    c.evolution = Default::default();
    c.study = Default::default();
    c.to_toml()
}

/// The distinct fitness keys of `setups`, in first-seen order: a cell's index in the
/// function id is the position of its key here.
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
fn fitness_keys(setups: &[Setup]) -> Vec<String> {
    distinct(setups, fitness_key)
}

/// The distinct values of `key` over `setups`, in first-seen order.
#[cfg_attr(not(feature = "mpi"), allow(dead_code))]
fn distinct(setups: &[Setup], key: fn(&Setup) -> String) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for s in setups {
        let k = key(s);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys
}

#[cfg(not(feature = "mpi"))]
mod imp {
    use anyhow::{bail, Result};
    use experiment::behaviour::BehaviourFitness;
    use experiment::run::RunSpec;
    use experiment::Setup;

    /// Rank 0 of an MPI job; cannot exist in a build without the `mpi` feature.
    pub enum Master {}

    impl Master {
        /// See the `mpi` build.
        pub fn evaluator<'a>(
            &'a mut self,
            _local: evo::LocalEvaluator<BehaviourFitness>,
            _spec: &RunSpec,
            _setup: &Setup,
        ) -> Result<Box<dyn evo::Evaluator + 'a>> {
            match *self {}
        }

        /// See the `mpi` build.
        pub fn trial_evaluator<'a>(
            &'a mut self,
            _local: evo::LocalEvaluator<experiment::study::posteval::TrialFitness>,
            _setup: &Setup,
            _master: u64,
        ) -> Result<Box<dyn evo::Evaluator + 'a>> {
            match *self {}
        }

        /// See the `mpi` build.
        pub fn step_evaluator<'a>(
            &'a mut self,
            _local: evo::LocalEvaluator<experiment::behaviour::StepFitness>,
            _setup: &Setup,
            _master: u64,
        ) -> Result<Box<dyn evo::Evaluator + 'a>> {
            match *self {}
        }

        /// See the `mpi` build.
        pub fn finish(self) {
            match self {}
        }
    }

    pub fn join(_setups: &[Setup], _threads: usize) -> Result<super::Node> {
        bail!("this atta was built without MPI support (see docs/cluster.md)")
    }
}

#[cfg(feature = "mpi")]
mod imp {
    use std::time::Instant;

    use anyhow::{Context, Result};
    use evo::distributed::{
        idle_pause, serve, FitnessId, Transport, TransportError, WorkerTransport, Workers,
    };
    use experiment::behaviour::{role_index, BehaviourFitness, StepFitness};
    use experiment::run::RunSpec;
    use experiment::study::posteval::TrialFitness;
    use experiment::Setup;
    use mpi::environment::Universe;
    use mpi::point_to_point::MatchedReceiveVec;
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::*;
    use sim::Role;

    use super::Node;

    /// Tag of master → worker messages (batches, stop).
    const TO_WORKER: mpi::Tag = 1;
    /// Tag of worker → master messages (hello, fitnesses).
    const TO_MASTER: mpi::Tag = 2;

    /// Polls `f` until it gives a value, sleeping [`idle_pause`] in between.
    fn poll<T>(mut f: impl FnMut() -> Option<T>) -> T {
        let start = Instant::now();
        loop {
            if let Some(x) = f() {
                return x;
            }
            std::thread::sleep(idle_pause(start.elapsed()));
        }
    }

    fn rank_of(k: usize) -> Result<mpi::Rank, TransportError> {
        mpi::Rank::try_from(k).map_err(|_| TransportError(format!("no MPI rank {k}")))
    }

    /// Rank 0's side: worker `k` is MPI rank `k`.
    pub struct MasterTransport {
        world: SimpleCommunicator,
    }

    impl Transport for MasterTransport {
        fn workers(&self) -> usize {
            usize::try_from(self.world.size()).map_or(0, |n| n.saturating_sub(1))
        }

        fn send(&mut self, messages: &[(usize, Vec<u64>)]) -> Result<(), TransportError> {
            let ranks = messages
                .iter()
                .map(|(k, _)| rank_of(*k))
                .collect::<Result<Vec<_>, _>>()?;
            let world = &self.world;
            mpi::request::scope(|scope| {
                // All sends are started before any is waited for, so the workers receive
                // their batches concurrently.
                let requests: Vec<_> = ranks
                    .iter()
                    .zip(messages)
                    .map(|(&r, (_, m))| {
                        world
                            .process_at_rank(r)
                            .immediate_send_with_tag(scope, &m[..], TO_WORKER)
                    })
                    .collect();
                for request in requests {
                    let mut pending = Some(request);
                    poll(|| match pending.take().map(|r| r.test()) {
                        Some(Err(r)) => {
                            pending = Some(r);
                            None
                        }
                        Some(Ok(_)) | None => Some(()),
                    });
                }
            });
            Ok(())
        }

        fn receive(&mut self) -> Result<(usize, Vec<u64>), TransportError> {
            let any = self.world.any_process();
            let probed = poll(|| any.immediate_matched_probe_with_tag(TO_MASTER));
            let (words, status) = probed.matched_receive_vec::<u64>();
            let from = usize::try_from(status.source_rank())
                .map_err(|_| TransportError("message from a negative rank".into()))?;
            Ok((from, words))
        }
    }

    /// A worker's side: talks to rank 0.
    struct WorkerEnd<'a> {
        world: &'a SimpleCommunicator,
    }

    impl WorkerTransport for WorkerEnd<'_> {
        fn receive(&mut self) -> Result<Vec<u64>, TransportError> {
            let root = self.world.process_at_rank(0);
            let probed = poll(|| root.immediate_matched_probe_with_tag(TO_WORKER));
            Ok(probed.matched_receive_vec::<u64>().0)
        }

        fn send(&mut self, message: &[u64]) -> Result<(), TransportError> {
            self.world
                .process_at_rank(0)
                .send_with_tag(message, TO_MASTER);
            Ok(())
        }
    }

    /// Function ids with this bit are post-evaluation trials of the cell numbered by the
    /// rest ([`super::trial_key`] order).
    const TRIALS: u64 = 1 << 32;

    /// Function ids with this bit are lockstep steps mixing the behaviours of the cell
    /// numbered by the rest ([`super::fitness_keys`] order; keys tagged with their behaviour,
    /// [`experiment::behaviour::StepFitness`]).
    const STEP: u64 = 1 << 33;

    /// What a worker evaluates: a behaviour's evolution fitness or post-evaluation trials.
    /// (One value per worker, rebuilt only when a batch's function changes: its size does
    /// not matter.)
    #[allow(clippy::large_enum_variant)]
    enum Fitness {
        Evolution(BehaviourFitness),
        Step(StepFitness),
        Trials(TrialFitness),
    }

    impl evo::FitnessFn for Fitness {
        fn fitness(&self, genome: &evo::Genome, key: evo::EvalKey) -> f64 {
            match self {
                Fitness::Evolution(f) => f.fitness(genome, key),
                Fitness::Step(f) => f.fitness(genome, key),
                Fitness::Trials(f) => f.fitness(genome, key),
            }
        }
    }

    /// The fitness id of a run's evaluations: (cell index, behaviour index) and master
    /// seed.
    fn fitness_id(cell: usize, spec: &RunSpec) -> FitnessId {
        FitnessId {
            function: 3 * cell as u64 + role_index(spec.role),
            seed: spec.seed,
        }
    }

    /// Rank 0 of an MPI job: the connected workers. Dropping it stops the workers and
    /// finalises MPI.
    pub struct Master {
        // Field order matters: the workers are stopped (in `Drop`) before MPI is
        // finalised (when `_universe` drops).
        workers: Workers<MasterTransport>,
        /// [`super::fitness_keys`] of the job's setups.
        keys: Vec<String>,
        /// [`super::trial_key`]s of the job's setups, distinct, in order.
        trial_keys: Vec<String>,
        _universe: Universe,
    }

    /// The index of `key` among the job's keys, or `missing` as the error.
    fn cell_of(keys: &[String], key: &str, missing: &'static str) -> Result<usize> {
        keys.iter().position(|k| k == key).context(missing)
    }

    impl Master {
        /// An evaluator for `spec`'s evaluations: `local` (this rank's threads, same
        /// fitness function) takes this rank's share, the workers the rest.
        pub fn evaluator<'a>(
            &'a mut self,
            local: evo::LocalEvaluator<BehaviourFitness>,
            spec: &RunSpec,
            setup: &Setup,
        ) -> Result<Box<dyn evo::Evaluator + 'a>> {
            let key = super::fitness_key(setup);
            let cell = cell_of(
                &self.keys,
                &key,
                "a run's setup is not one the MPI job started with",
            )?;
            Ok(Box::new(
                self.workers.evaluator(local, fitness_id(cell, spec)),
            ))
        }

        /// An evaluator of a lockstep step mixing the behaviours of `setup` under master
        /// seed `master` (tasks tagged with their behaviour): `local` takes this rank's
        /// share, the workers the rest.
        pub fn step_evaluator<'a>(
            &'a mut self,
            local: evo::LocalEvaluator<StepFitness>,
            setup: &Setup,
            master: u64,
        ) -> Result<Box<dyn evo::Evaluator + 'a>> {
            let key = super::fitness_key(setup);
            let cell = cell_of(
                &self.keys,
                &key,
                "a run's setup is not one the MPI job started with",
            )?;
            Ok(self.tagged(local, STEP | cell as u64, master))
        }

        /// An evaluator of the post-evaluation trials of `setup` under master seed
        /// `master`: `local` takes this rank's share, the workers the rest.
        pub fn trial_evaluator<'a>(
            &'a mut self,
            local: evo::LocalEvaluator<TrialFitness>,
            setup: &Setup,
            master: u64,
        ) -> Result<Box<dyn evo::Evaluator + 'a>> {
            let key = super::trial_key(setup);
            let cell = cell_of(
                &self.trial_keys,
                &key,
                "a post-evaluation's setup is not one the MPI job started with",
            )?;
            Ok(self.tagged(local, TRIALS | cell as u64, master))
        }

        /// `local` and the workers evaluating batch function `function` under `seed`.
        fn tagged<'a, F: evo::FitnessFn + 'a>(
            &'a mut self,
            local: evo::LocalEvaluator<F>,
            function: u64,
            seed: u64,
        ) -> Box<dyn evo::Evaluator + 'a> {
            Box::new(self.workers.evaluator(local, FitnessId { function, seed }))
        }

        /// Stops the workers (they exit) and finalises MPI; this process goes on alone.
        /// Dropping a `Master` does the same.
        pub fn finish(self) {
            drop(self);
        }
    }

    impl Drop for Master {
        fn drop(&mut self) {
            if let Err(e) = self.workers.stop() {
                eprintln!("error: cannot stop the MPI workers: {e}");
            }
        }
    }

    pub fn join(setups: &[Setup], threads: usize) -> Result<Node> {
        let (universe, _level) = mpi::initialize_with_threading(mpi::Threading::Funneled)
            .context("MPI was already initialised")?;
        let world = universe.world();
        let rank = world.rank();
        let fp = super::fingerprint(setups);
        if rank == 0 {
            let workers = Workers::connect(MasterTransport { world }, fp)?;
            return Ok(Node::Master(Master {
                workers,
                keys: super::fitness_keys(setups),
                trial_keys: super::distinct(setups, super::trial_key),
                _universe: universe,
            }));
        }
        if let Err(e) = work(setups, threads, fp, &world) {
            eprintln!("error: MPI rank {rank}: {e:#}");
            world.abort(1);
        }
        drop(universe);
        Ok(Node::Worker)
    }

    /// A worker rank's life: hello, batches, stop.
    fn work(setups: &[Setup], threads: usize, fp: u64, world: &SimpleCommunicator) -> Result<()> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("thread pool")?;
        let mut end = WorkerEnd { world };
        // One setup per distinct fitness key, in the master's order.
        let keys = super::fitness_keys(setups);
        let cells: Vec<&Setup> = keys
            .iter()
            .filter_map(|k| setups.iter().find(|s| super::fitness_key(s) == *k))
            .collect();
        let trial_keys = super::distinct(setups, super::trial_key);
        let trial_cells: Vec<&Setup> = trial_keys
            .iter()
            .filter_map(|k| setups.iter().find(|s| super::trial_key(s) == *k))
            .collect();
        serve(&mut end, fp, &pool, |id| {
            worker_fitness(&cells, &trial_cells, id)
        })?;
        Ok(())
    }

    /// What a worker evaluates for a batch's id: post-evaluation trials of a cell (`id`
    /// with [`TRIALS`]; `trial_cells` in [`super::trial_key`] order) or a behaviour's
    /// fitness ([`fitness_for`]).
    fn worker_fitness(
        cells: &[&Setup],
        trial_cells: &[&Setup],
        id: FitnessId,
    ) -> Result<Fitness, String> {
        if id.function & STEP != 0 {
            let setup = usize::try_from(id.function & !STEP)
                .ok()
                .and_then(|c| cells.get(c))
                .ok_or_else(|| format!("no cell with index {}", id.function & !STEP))?;
            return Ok(Fitness::Step(StepFitness::new(setup, id.seed)));
        }
        if id.function & TRIALS == 0 {
            return fitness_for(cells, id).map(Fitness::Evolution);
        }
        let setup = usize::try_from(id.function & !TRIALS)
            .ok()
            .and_then(|c| trial_cells.get(c))
            .ok_or_else(|| format!("no post-evaluation cell {}", id.function & !TRIALS))?;
        Ok(Fitness::Trials(TrialFitness::new(setup, id.seed)))
    }

    /// The fitness function a worker builds for a batch's id: the one the master's
    /// evaluator for that cell, behaviour and seed uses.
    fn fitness_for(cells: &[&Setup], id: FitnessId) -> Result<BehaviourFitness, String> {
        let role = Role::ALL
            .into_iter()
            .find(|&r| role_index(r) == id.function % 3)
            .ok_or_else(|| format!("no behaviour with index {}", id.function % 3))?;
        let setup = usize::try_from(id.function / 3)
            .ok()
            .and_then(|c| cells.get(c))
            .ok_or_else(|| format!("no cell with index {}", id.function / 3))?;
        Ok(BehaviourFitness::new(setup, role, id.seed))
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use evo::{EvalKey, FitnessFn, Genome};

        #[test]
        fn workers_build_the_masters_fitness_function_for_every_behaviour() {
            let setup = Setup::spec_default();
            let genome = Genome(
                (0..setup.layout.genome_len())
                    .map(|i| (i as f64 * 0.7).sin())
                    .collect(),
            );
            let key = EvalKey {
                run: 2,
                generation: 3,
                individual: 4,
                trial: 0,
            };
            for role in Role::ALL {
                let spec = RunSpec::new(role, 2, 9);
                let worker = fitness_for(&[&setup], fitness_id(0, &spec)).unwrap();
                assert_eq!(worker.behaviour().role, role);
                let master = BehaviourFitness::new(&setup, role, 9);
                assert_eq!(
                    worker.fitness(&genome, key).to_bits(),
                    master.fitness(&genome, key).to_bits()
                );
            }
            let bad = FitnessId {
                function: 3,
                seed: 9,
            };
            assert_eq!(
                fitness_for(&[&setup], bad).err().unwrap(),
                "no cell with index 1"
            );
        }

        #[test]
        fn workers_build_the_masters_mixed_step_fitness_per_cell_and_seed() {
            let a = Setup::spec_default();
            let mut c = a.config.clone();
            c.world.slide_accel *= 2.0;
            let b = c.validate("test", None).unwrap();
            let genome = Genome(
                (0..a.layout.genome_len())
                    .map(|i| (i as f64 * 0.7).sin())
                    .collect(),
            );
            let key = EvalKey {
                run: 2,
                generation: 3,
                individual: 4,
                trial: 0,
            };
            for (cell, setup) in [&a, &b].into_iter().enumerate() {
                let id = FitnessId {
                    function: STEP | cell as u64,
                    seed: 9,
                };
                let Ok(Fitness::Step(worker)) = worker_fitness(&[&a, &b], &[], id) else {
                    panic!("cell {cell}: not a step fitness");
                };
                let master = StepFitness::new(setup, 9);
                for role in Role::ALL {
                    let k = experiment::behaviour::tag_key(key, role);
                    let own = BehaviourFitness::new(setup, role, 9).fitness(&genome, key);
                    assert_eq!(worker.fitness(&genome, k).to_bits(), own.to_bits());
                    assert_eq!(
                        worker.fitness(&genome, k).to_bits(),
                        master.fitness(&genome, k).to_bits()
                    );
                }
            }
            let bad = FitnessId {
                function: STEP | 2,
                seed: 9,
            };
            assert_eq!(
                worker_fitness(&[&a, &b], &[], bad).err().unwrap(),
                "no cell with index 2"
            );
        }

        #[test]
        fn workers_build_the_masters_post_evaluation_trials_per_cell_and_seed() {
            use experiment::post_eval::study_teams;
            use experiment::study::posteval::{selection_task, team_task};
            let a = Setup::spec_default();
            let mut c = a.config.clone();
            c.posteval.trials = 4;
            c.posteval.time = 20.0;
            let b = c.validate("test", None).unwrap();
            let g = |k: f64| {
                Genome(
                    (0..a.layout.genome_len())
                        .map(|i| (i as f64 * k).sin())
                        .collect(),
                )
            };
            let teams = study_teams(&[g(0.3)], &[g(0.5)], &[g(0.7)], 2, 1);
            for (cell, setup) in [(0u64, &a), (1, &b)] {
                for seed in [3, 4] {
                    let id = FitnessId {
                        function: TRIALS | cell,
                        seed,
                    };
                    let Fitness::Trials(worker) = worker_fitness(&[&a], &[&a, &b], id).unwrap()
                    else {
                        panic!("trial id {id:?} gave an evolution fitness");
                    };
                    let master = TrialFitness::new(setup, seed);
                    let tasks = [
                        team_task(&teams[1], 1, 2),
                        selection_task(Role::Collector, &g(0.7), 1),
                    ];
                    for (genome, key) in &tasks {
                        assert_eq!(
                            worker.fitness(genome, *key).to_bits(),
                            master.fitness(genome, *key).to_bits()
                        );
                    }
                }
            }
            // Without the bit, the id is a behaviour's; a cell out of range is named.
            let evolution = FitnessId {
                function: 1,
                seed: 3,
            };
            assert!(matches!(
                worker_fitness(&[&a], &[&a], evolution),
                Ok(Fitness::Evolution(_))
            ));
            let bad = FitnessId {
                function: TRIALS | 2,
                seed: 3,
            };
            assert_eq!(
                worker_fitness(&[&a], &[&a, &b], bad).err().unwrap(),
                "no post-evaluation cell 2"
            );
        }

        #[test]
        fn sweep_cells_get_their_own_fitness_functions() {
            let a = Setup::spec_default();
            let mut c = a.config.clone();
            c.robot.grasp_reach = 0.05;
            let b = c.validate("test", None).unwrap();
            // Another population only: same fitness functions, no new index.
            let mut c = a.config.clone();
            c.evolution.population = 10;
            let a2 = c.validate("test", None).unwrap();
            let setups = [a.clone(), a2, b.clone()];
            let keys = super::super::fitness_keys(&setups);
            assert_eq!(keys.len(), 2);
            let cells: Vec<&Setup> = vec![&a, &b];
            let genome = Genome(
                (0..a.layout.genome_len())
                    .map(|i| (i as f64 * 0.3).cos())
                    .collect(),
            );
            let spec = RunSpec::new(Role::Collector, 1, 4);
            let key = EvalKey {
                run: 1,
                generation: 0,
                individual: 1,
                trial: 0,
            };
            let worker = fitness_for(&cells, fitness_id(1, &spec)).unwrap();
            let master = BehaviourFitness::new(&b, Role::Collector, 4);
            assert_eq!(
                worker.fitness(&genome, key).to_bits(),
                master.fitness(&genome, key).to_bits()
            );
        }

        #[test]
        fn the_fingerprint_tells_configurations_apart() {
            let a = Setup::spec_default();
            let mut c = a.config.clone();
            let fp = |s: &Setup| super::super::fingerprint(std::slice::from_ref(s));
            assert_eq!(fp(&a), fp(&a.clone()));
            c.evolution.population += 1;
            let b = c.validate("test", None).unwrap();
            assert_ne!(fp(&a), fp(&b));
            assert_ne!(
                super::super::fingerprint(&[a.clone(), b.clone()]),
                super::super::fingerprint(&[b, a])
            );
        }
    }
}
