//! Steppable episodes: a behaviour's single-robot setup or a post-evaluation team, driven
//! one control step at a time by an outside controller (the Python bindings' environments)
//! instead of evolved networks.
//!
//! An episode uses the same start conditions, world and score as an evaluation; only the
//! commands come from outside. Its reward is the change of the score (objects in the
//! behaviour's fitness area, or in the nest for a team), so an episode's return is the
//! fitness the evolved controller would have got. Episode `k` under master seed `s` draws
//! its start conditions and sensor noise from streams of (`s`, `k`) alone, so a batch of
//! episodes is the same whatever the thread count or the order it is stepped in.
//!
//! Never does IO.

use evo::seed::{self, Purpose};
use rayon::prelude::*;
use sim::{Area, Command, PlacementError, Role, World, WorldConfig, N_INPUTS};

use crate::behaviour::{role_index, Behaviour};
use crate::config::Setup;
use crate::post_eval::{member_starts, TeamStart};
use crate::team::Composition;

/// Seed-derivation tag of a behaviour episode (plus the role index).
const BEHAVIOUR_EPISODE_TAG: u64 = 30;
/// Seed-derivation tag of the sensor noise of a team episode (its start conditions are
/// those of the post-evaluation trial with the same index).
const TEAM_EPISODE_TAG: u64 = 40;

/// Seeds (conditions, noise) of episode `episode` of `role`'s setup under `master`.
pub fn behaviour_episode_seeds(master: u64, role: Role, episode: u64) -> (u64, u64) {
    let tag = BEHAVIOUR_EPISODE_TAG + role_index(role);
    (
        seed::derive(master, Purpose::Conditions, &[tag, episode]),
        seed::derive(master, Purpose::Noise, &[tag, episode]),
    )
}

/// What an episode simulates.
#[derive(Clone, Debug)]
enum Scene {
    /// A behaviour's evolution setup (`evolution.team_size` clones).
    Behaviour(Behaviour),
    /// A post-evaluation team: (role, start area) per robot in world order.
    Team {
        starts: Vec<(Role, Area)>,
        objects: usize,
    },
}

/// What one step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Change of the score in this step (objects gained in the score area; negative when
    /// one leaves it).
    pub reward: f64,
    /// The episode reached its duration (the behaviour's `eval_time`, or `posteval.time`).
    pub truncated: bool,
}

/// One episode at a time of a behaviour or a team, stepped from outside.
#[derive(Clone, Debug)]
pub struct Episode {
    cfg: WorldConfig,
    scene: Scene,
    score_area: Area,
    max_steps: u64,
    world: World,
    master: u64,
    episode: u64,
    score: usize,
    commands: Vec<Command>,
}

impl Episode {
    /// Episodes of `role`'s single-robot setup (its start conditions, `eval_time`, fitness
    /// area). Call [`Episode::reset`] before stepping.
    pub fn behaviour(setup: &Setup, role: Role) -> Episode {
        let b = setup.behaviour(role);
        let max_steps = b.steps(&setup.world);
        let score_area = b.params.fitness_area;
        let robots = b.robots;
        Episode::with_scene(setup, Scene::Behaviour(b), score_area, max_steps, robots)
    }

    /// Episodes of a post-evaluation team of `composition` (team notation, e.g. `G` or
    /// `Dx3+Cx5`; run numbers do not matter): the robots in its world order and start
    /// areas (nest robots first), `posteval.objects` objects in the source, for
    /// `posteval.time`; score = objects in the nest. Call [`Episode::reset`] before
    /// stepping.
    pub fn team(setup: &Setup, composition: &Composition) -> Episode {
        let starts = member_starts(&composition.members());
        let robots = starts.len();
        let scene = Scene::Team {
            starts,
            objects: setup.config.posteval.objects,
        };
        let max_steps = setup.world.steps_for(setup.config.posteval.time);
        Episode::with_scene(setup, scene, Area::Nest, max_steps, robots)
    }

    fn with_scene(
        setup: &Setup,
        scene: Scene,
        score_area: Area,
        max_steps: u64,
        robots: usize,
    ) -> Episode {
        Episode {
            cfg: setup.world.clone(),
            scene,
            score_area,
            max_steps,
            world: World::new(setup.world.clone(), 0),
            master: 0,
            episode: 0,
            score: 0,
            commands: vec![Command::default(); robots],
        }
    }

    /// Starts episode `episode` under master seed `master`: a behaviour episode draws its
    /// start from [`behaviour_episode_seeds`]; a team episode starts as post-evaluation
    /// trial `episode` of a study with seed `master`, with its own noise stream.
    pub fn reset(&mut self, master: u64, episode: u64) -> Result<(), PlacementError> {
        let world = match &self.scene {
            Scene::Behaviour(b) => {
                let (c, n) = behaviour_episode_seeds(master, b.role, episode);
                b.build_world(&self.cfg, c, n)?
            }
            Scene::Team { starts, objects } => {
                let noise = seed::derive(master, Purpose::Noise, &[TEAM_EPISODE_TAG, episode]);
                TeamStart::build(&self.cfg, *objects, starts, master, episode, noise)?
            }
        };
        self.world = world;
        self.master = master;
        self.episode = episode;
        self.score = self.world.count_in(self.score_area);
        Ok(())
    }

    /// Starts the next episode under the same master seed.
    pub fn reset_next(&mut self) -> Result<(), PlacementError> {
        self.reset(self.master, self.episode + 1)
    }

    /// Number of robots (`evolution.team_size` for a behaviour, the team's size).
    pub fn robots(&self) -> usize {
        self.commands.len()
    }

    /// The robots' roles, in robot order.
    pub fn roles(&self) -> Vec<Role> {
        match &self.scene {
            Scene::Behaviour(b) => vec![b.role; b.robots],
            Scene::Team { starts, .. } => starts.iter().map(|s| s.0).collect(),
        }
    }

    /// Control steps of a full episode.
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// The area whose object count is the score.
    pub fn score_area(&self) -> Area {
        self.score_area
    }

    /// Objects in the score area now (the return so far plus the objects there at the
    /// start).
    pub fn score(&self) -> usize {
        self.score
    }

    /// (master seed, episode index) of the current episode.
    pub fn seed(&self) -> (u64, u64) {
        (self.master, self.episode)
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Reads every robot's 21 sensor inputs (robot-major) into `out`, converted by `conv`.
    /// Reading draws sensor noise: read once per step, before choosing the commands, as
    /// an evaluation does.
    ///
    /// # Panics
    /// If `out` is shorter than `robots() * 21`.
    pub fn observe_into<T>(&mut self, out: &mut [T], conv: impl Fn(f64) -> T) {
        for r in 0..self.robots() {
            let o = self.world.observe(r);
            for (d, v) in out[r * N_INPUTS..(r + 1) * N_INPUTS].iter_mut().zip(o) {
                *d = conv(v);
            }
        }
    }

    /// Advances one control step with `actions` = (y₁, y₂) per robot, robot-major
    /// (sanitised by the world: clamped to [−1, 1], non-finite → 0).
    ///
    /// # Panics
    /// If `actions` is shorter than `robots() * 2`.
    pub fn step(&mut self, actions: &[f64]) -> Transition {
        for (c, a) in self.commands.iter_mut().zip(actions.chunks_exact(2)) {
            *c = Command {
                linear: a[0],
                angular: a[1],
            };
        }
        self.world.step(&self.commands);
        let score = self.world.count_in(self.score_area);
        let reward = score as f64 - self.score as f64;
        self.score = score;
        Transition {
            reward,
            truncated: self.world.steps() >= self.max_steps,
        }
    }
}

/// `n` episodes stepped together, in parallel, each resetting itself when it ends.
///
/// Episode `i` of a batch reset with seed `s` is episode 0 of master seed `s + i`
/// (wrapping), as gymnasium seeds the environments of a vector; when it ends the next one
/// (episode 1, 2, …) starts in the same step.
#[derive(Clone, Debug)]
pub struct EpisodeBatch {
    episodes: Vec<Episode>,
}

/// Output buffers of [`EpisodeBatch::step`], one row per episode.
pub struct BatchOutput<'a, T> {
    /// Observations after the step (robot-major, `robots × 21` per episode); for an
    /// episode that ended, the first observation of the next one.
    pub observations: &'a mut [T],
    /// Last observation of the episodes that ended in this step (rows of the others are
    /// left untouched).
    pub final_observations: &'a mut [T],
    /// Rewards.
    pub rewards: &'a mut [f64],
    /// Whether the episode ended (truncated) in this step.
    pub truncated: &'a mut [bool],
}

impl EpisodeBatch {
    /// `n` copies of `episode` (not reset yet).
    pub fn new(episode: &Episode, n: usize) -> EpisodeBatch {
        EpisodeBatch {
            episodes: vec![episode.clone(); n],
        }
    }

    /// The episodes.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// Values per episode in an observation row.
    pub fn observation_len(&self) -> usize {
        self.episodes.first().map_or(0, |e| e.robots() * N_INPUTS)
    }

    /// Values per episode in an action row.
    pub fn action_len(&self) -> usize {
        self.episodes.first().map_or(0, |e| e.robots() * 2)
    }

    /// Resets episode `i` to episode 0 of master seed `seed + i` and writes the first
    /// observations.
    pub fn reset<T: Send>(
        &mut self,
        seed: u64,
        observations: &mut [T],
        conv: impl Fn(f64) -> T + Sync,
    ) -> Result<(), PlacementError> {
        let len = self.observation_len();
        self.episodes
            .par_iter_mut()
            .zip(observations.par_chunks_mut(len.max(1)))
            .enumerate()
            .try_for_each(|(i, (e, obs))| {
                e.reset(seed.wrapping_add(i as u64), 0)?;
                e.observe_into(obs, &conv);
                Ok(())
            })
    }

    /// Steps every episode with its row of `actions`; an episode that ends writes its last
    /// observation to `final_observations` and starts its next episode. Runs on the
    /// current rayon pool; the result does not depend on its thread count.
    pub fn step<T: Send>(
        &mut self,
        actions: &[f64],
        out: BatchOutput<'_, T>,
        conv: impl Fn(f64) -> T + Sync,
    ) -> Result<(), PlacementError> {
        let (ol, al) = (self.observation_len().max(1), self.action_len().max(1));
        self.episodes
            .par_iter_mut()
            .zip(actions.par_chunks(al))
            .zip(out.observations.par_chunks_mut(ol))
            .zip(out.final_observations.par_chunks_mut(ol))
            .zip(out.rewards.par_iter_mut())
            .zip(out.truncated.par_iter_mut())
            .with_min_len(16)
            .try_for_each(|(((((e, a), obs), fin), rew), done)| {
                step_one(e, a, obs, fin, rew, done, &conv)
            })
    }

    /// As [`EpisodeBatch::step`], on the calling thread only (cheaper for a few episodes:
    /// no hand-over to a thread pool). Same results.
    pub fn step_serial<T>(
        &mut self,
        actions: &[f64],
        out: BatchOutput<'_, T>,
        conv: impl Fn(f64) -> T,
    ) -> Result<(), PlacementError> {
        let (ol, al) = (self.observation_len().max(1), self.action_len().max(1));
        self.episodes
            .iter_mut()
            .zip(actions.chunks(al))
            .zip(out.observations.chunks_mut(ol))
            .zip(out.final_observations.chunks_mut(ol))
            .zip(out.rewards.iter_mut())
            .zip(out.truncated.iter_mut())
            .try_for_each(|(((((e, a), obs), fin), rew), done)| {
                step_one(e, a, obs, fin, rew, done, &conv)
            })
    }
}

/// One episode's step in a batch (see [`EpisodeBatch::step`]).
fn step_one<T>(
    e: &mut Episode,
    actions: &[f64],
    obs: &mut [T],
    fin: &mut [T],
    reward: &mut f64,
    done: &mut bool,
    conv: &impl Fn(f64) -> T,
) -> Result<(), PlacementError> {
    let t = e.step(actions);
    *reward = t.reward;
    *done = t.truncated;
    if t.truncated {
        e.observe_into(fin, conv);
        e.reset_next()?;
    }
    e.observe_into(obs, conv);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use evo::{Genome, Network};

    fn short_setup() -> Setup {
        let mut c = crate::Config::default();
        c.generalist.eval_time = 3.0;
        c.dropper.eval_time = 20.0;
        c.posteval.time = 2.0;
        c.validate("test", None).unwrap()
    }

    /// Genes that make the outputs depend on the (noisy) inputs, with a forward bias.
    fn genome() -> Genome {
        crate::post_eval::input_driven_genome()
    }

    #[test]
    fn a_network_driven_episode_returns_the_evaluation_fitness() {
        let setup = short_setup();
        for role in Role::ALL {
            let b = setup.behaviour(role);
            let mut e = Episode::behaviour(&setup, role);
            let mut net = Network::new(setup.layout, &genome()).unwrap();
            for k in 0..3 {
                e.reset(7, k).unwrap();
                let mut ret = e.score() as f64;
                let (mut obs, mut out) = ([0.0; N_INPUTS], [0.0; 2]);
                let mut steps = 0;
                loop {
                    e.observe_into(&mut obs, |v| v);
                    net.forward(&obs, &mut out);
                    let t = e.step(&out);
                    ret += t.reward;
                    steps += 1;
                    if t.truncated {
                        break;
                    }
                }
                assert_eq!(steps, b.steps(&setup.world));
                let (c, n) = behaviour_episode_seeds(7, role, k);
                let fitness = b
                    .evaluate(&setup.world, &setup.controller(), &genome(), c, n)
                    .unwrap();
                assert_eq!(ret, fitness, "{role} episode {k}");
                assert_eq!(e.score() as f64, fitness);
            }
        }
    }

    #[test]
    fn a_team_episode_starts_as_the_post_evaluation_trial() {
        let setup = short_setup();
        let mut e = Episode::team(&setup, &Composition::parse("D+C").unwrap());
        e.reset(5, 2).unwrap();
        let cd = [(Role::Collector, Area::Nest), (Role::Dropper, Area::Source)];
        let w = TeamStart::build(&setup.world, 7, &cd, 5, 2, 0).unwrap();
        assert_eq!(e.world().robots(), w.robots());
        assert_eq!(e.world().objects(), w.objects());
        assert_eq!(e.roles(), [Role::Collector, Role::Dropper]);
        assert_eq!(e.max_steps(), 20);
        // Larger teams in the same notation.
        let mut e = Episode::team(&setup, &Composition::parse("Dx3+Cx5").unwrap());
        e.reset(5, 2).unwrap();
        assert_eq!(e.robots(), 8);
        assert_eq!(e.roles()[..5], [Role::Collector; 5]);
        assert_eq!(e.roles()[5..], [Role::Dropper; 3]);
        assert!(e.world().robots()[..5].iter().all(|r| r.x < 1.5));
    }

    /// `threads == 0`: the serial path.
    fn run_batch(threads: usize, n: usize, steps: usize) -> (Vec<f32>, Vec<f32>, Vec<f64>) {
        let setup = short_setup();
        let mut b = EpisodeBatch::new(&Episode::team(&setup, &Composition::parse("G").unwrap()), n);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .unwrap();
        let ol = b.observation_len();
        let (mut obs, mut fin) = (vec![0f32; n * ol], vec![0f32; n * ol]);
        let (mut rew, mut done) = (vec![0.0; n], vec![false; n]);
        let (mut all_obs, mut all_rew) = (Vec::new(), Vec::new());
        pool.install(|| b.reset(11, &mut obs, |v| v as f32))
            .unwrap();
        for s in 0..steps {
            let actions: Vec<f64> = (0..n * 4)
                .map(|i| ((i * 7 + s) % 5) as f64 / 2.0 - 1.0)
                .collect();
            let out = BatchOutput {
                observations: &mut obs,
                final_observations: &mut fin,
                rewards: &mut rew,
                truncated: &mut done,
            };
            pool.install(|| b.step(&actions, out, |v| v as f32))
                .unwrap();
            all_obs.extend_from_slice(&obs);
            all_rew.extend_from_slice(&rew);
        }
        (all_obs, fin, all_rew)
    }

    #[test]
    fn a_batch_does_not_depend_on_the_thread_count_or_the_serial_path() {
        let one = run_batch(1, 37, 45);
        assert_eq!(one, run_batch(3, 37, 45));
        assert_eq!(one, run_batch(0, 37, 45));
        // The 2 s (20-step) team episodes ended twice: final observations were written.
        assert!(one.1.iter().any(|&v| v != 0.0));
    }

    #[test]
    fn a_batch_equals_single_episodes_and_resets_itself() {
        let setup = short_setup();
        let n = 3;
        let proto = Episode::behaviour(&setup, Role::Generalist);
        let mut b = EpisodeBatch::new(&proto, n);
        let mut singles: Vec<Episode> = (0..n)
            .map(|i| {
                let mut e = proto.clone();
                e.reset(40 + i as u64, 0).unwrap();
                e
            })
            .collect();
        let (mut obs, mut fin) = (vec![0.0; n * N_INPUTS], vec![0.0; n * N_INPUTS]);
        let (mut rew, mut done) = (vec![0.0; n], vec![false; n]);
        b.reset(40, &mut obs, |v| v).unwrap();
        let mut single_obs = vec![0.0; N_INPUTS];
        for (i, e) in singles.iter_mut().enumerate() {
            e.observe_into(&mut single_obs, |v| v);
            assert_eq!(single_obs, obs[i * N_INPUTS..(i + 1) * N_INPUTS]);
        }
        let mut ends = 0;
        for s in 0..75 {
            let actions: Vec<f64> = (0..n * 2)
                .map(|i| {
                    if i % 2 == 0 {
                        1.0
                    } else {
                        (s % 3) as f64 - 1.0
                    }
                })
                .collect();
            let out = BatchOutput {
                observations: &mut obs,
                final_observations: &mut fin,
                rewards: &mut rew,
                truncated: &mut done,
            };
            b.step(&actions, out, |v| v).unwrap();
            for (i, e) in singles.iter_mut().enumerate() {
                let t = e.step(&actions[i * 2..i * 2 + 2]);
                assert_eq!((t.reward, t.truncated), (rew[i], done[i]));
                let row = i * N_INPUTS..(i + 1) * N_INPUTS;
                if t.truncated {
                    ends += 1;
                    e.observe_into(&mut single_obs, |v| v);
                    assert_eq!(single_obs, fin[row.clone()]);
                    e.reset_next().unwrap();
                }
                e.observe_into(&mut single_obs, |v| v);
                assert_eq!(single_obs, obs[row]);
            }
        }
        // 3 s episodes: 30 steps each, so every episode ended twice in 75 steps.
        assert_eq!(ends, 2 * n);
        assert_eq!(b.episodes()[0].seed(), (40, 2));
    }
}
