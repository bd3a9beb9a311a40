//! Team post-evaluation (docs/model.md): pairs of evolved robots foraging together.
//!
//! Every trial starts one robot (generalist or collector) at a random pose in the nest and
//! the other (generalist or dropper) in the source, with the objects in the source. Start
//! conditions depend only on the trial index, so every team faces the same trials; sensor
//! noise depends on the team's name and the trial.

use evo::seed::{self, Purpose};
use evo::{Genome, Layout, Network};
use rand::SeedableRng;
use rayon::prelude::*;
use sim::{Area, PlacementError, Pose, Role, World, WorldConfig};

use crate::behaviour::role_index;
use crate::config::Setup;
use crate::episode;

/// Seed-derivation tag of post-evaluation trials.
const POSTEVAL_TAG: u64 = 10;
/// Seed-derivation tag of the single-robot selection trials (plus the role index).
const SELECTION_TAG: u64 = 20;

/// A team: a name like `G1` or `D2+C3`, and the two robots' (role, genome); robot 0 starts
/// in the nest, robot 1 in the source.
#[derive(Clone, Debug)]
pub struct Team {
    /// Display name.
    pub name: String,
    /// Robot 0 (generalist or collector; starts in the nest).
    pub nest: (Role, Genome),
    /// Robot 1 (generalist or dropper; starts in the source).
    pub source: (Role, Genome),
}

/// Stable 64-bit FNV-1a hash of a team name (seeds the team's sensor noise).
pub fn name_hash(name: &str) -> u64 {
    seed::fnv1a(name.bytes())
}

/// Start conditions of a team trial.
pub struct TeamStart;

impl TeamStart {
    /// The start world of trial `trial` for roles (`nest_role`, `source_role`).
    pub fn build(
        cfg: &WorldConfig,
        objects: usize,
        roles: (Role, Role),
        master: u64,
        trial: u64,
        noise_seed: u64,
    ) -> Result<World, PlacementError> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed::derive(
            master,
            Purpose::Conditions,
            &[POSTEVAL_TAG, trial],
        ));
        let mut w = World::new(cfg.clone(), noise_seed);
        w.place_objects(Area::Source, objects, &mut rng)?;
        w.place_robot(Area::Nest, roles.0, &mut rng)?;
        w.place_robot(Area::Source, roles.1, &mut rng)?;
        Ok(w)
    }

    /// Checks that the team start fits (validation).
    pub fn probe(cfg: &WorldConfig, objects: usize) -> Result<(), PlacementError> {
        for t in 0..8 {
            Self::build(cfg, objects, (Role::Collector, Role::Dropper), 0, t, 0)?;
        }
        Ok(())
    }
}

/// The score of one team trial.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TrialScore {
    /// Team name.
    pub team: String,
    /// Trial index (0-based).
    pub trial: usize,
    /// Objects in the nest at the end.
    pub score: f64,
    /// Start pose of robot 0 (nest).
    pub start_nest: Pose,
    /// Start pose of robot 1 (source).
    pub start_source: Pose,
}

/// Runs one team trial; returns the final world too (for replays).
pub fn run_trial(
    setup: &Setup,
    team: &Team,
    master: u64,
    trial: usize,
    observe: &mut impl FnMut(&World, &episode::Readings),
) -> Result<(TrialScore, World), PlacementError> {
    let cfg = &setup.world;
    let noise = seed::derive(
        master,
        Purpose::Noise,
        &[POSTEVAL_TAG, name_hash(&team.name), trial as u64],
    );
    let mut w = TeamStart::build(
        cfg,
        setup.config.posteval.objects,
        (team.nest.0, team.source.0),
        master,
        trial as u64,
        noise,
    )?;
    let starts = (w.robots()[0].pose(), w.robots()[1].pose());
    observe(&w, &[]);
    let layout = setup.layout;
    let net = |g: &Genome| Network::new(layout, g).expect("genome length checked when loaded");
    let mut nets = [net(&team.nest.1), net(&team.source.1)];
    episode::run(
        &mut w,
        &mut nets,
        cfg.steps_for(setup.config.posteval.time),
        observe,
    );
    let score = w.count_in(Area::Nest) as f64;
    Ok((
        TrialScore {
            team: team.name.clone(),
            trial,
            score,
            start_nest: starts.0,
            start_source: starts.1,
        },
        w,
    ))
}

/// All trials of all teams, in (team, trial) order, evaluated in parallel.
pub fn evaluate_teams(
    setup: &Setup,
    teams: &[Team],
    master: u64,
) -> Result<Vec<TrialScore>, PlacementError> {
    evaluate_teams_with(setup, teams, master, &|| {})
}

/// [`evaluate_teams`], calling `tick` after each trial (from the worker threads).
pub fn evaluate_teams_with(
    setup: &Setup,
    teams: &[Team],
    master: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<TrialScore>, PlacementError> {
    let trials = setup.config.posteval.trials;
    let jobs: Vec<(usize, usize)> = (0..teams.len())
        .flat_map(|t| (0..trials).map(move |k| (t, k)))
        .collect();
    jobs.par_iter()
        .with_max_len(1)
        .map(|&(t, k)| {
            let r = run_trial(setup, &teams[t], master, k, &mut |_, _| {}).map(|r| r.0);
            tick();
            r
        })
        .collect()
}

/// Mean single-robot fitness of each genome over `selection_trials` fresh trials of its
/// own evolution setup (all candidates of a role face the same trials).
pub fn selection_means(setup: &Setup, role: Role, genomes: &[Genome], master: u64) -> Vec<f64> {
    selection_means_with(setup, role, genomes, master, &|| {})
}

/// [`selection_means`], calling `tick` after each trial (from the worker threads).
pub fn selection_means_with(
    setup: &Setup,
    role: Role,
    genomes: &[Genome],
    master: u64,
    tick: &(dyn Fn() + Sync),
) -> Vec<f64> {
    selection_scores_with(setup, role, genomes, master, tick)
        .iter()
        .map(|s| s.iter().sum::<f64>() / s.len() as f64)
        .collect()
}

/// Stable 64-bit FNV-1a hash of a genome's bits (seeds its selection-trial noise, so a
/// genome scores the same whichever list it is evaluated in).
pub fn genome_hash(g: &Genome) -> u64 {
    seed::fnv1a(g.0.iter().flat_map(|v| v.to_bits().to_le_bytes()))
}

/// Per genome, its single-robot fitness in each of `selection_trials` fresh trials of its
/// role's evolution setup: start conditions depend on the trial only, noise on the genome
/// and the trial.
pub fn selection_scores(
    setup: &Setup,
    role: Role,
    genomes: &[Genome],
    master: u64,
) -> Vec<Vec<f64>> {
    selection_scores_with(setup, role, genomes, master, &|| {})
}

/// [`selection_scores`], calling `tick` after each trial (from the worker threads).
pub fn selection_scores_with(
    setup: &Setup,
    role: Role,
    genomes: &[Genome],
    master: u64,
    tick: &(dyn Fn() + Sync),
) -> Vec<Vec<f64>> {
    let layout: Layout = setup.layout;
    let b = setup.behaviour(role);
    let n = setup.config.posteval.selection_trials;
    let tag = SELECTION_TAG + role_index(role);
    let jobs: Vec<(usize, usize)> = (0..genomes.len())
        .flat_map(|g| (0..n).map(move |t| (g, t)))
        .collect();
    let scores: Vec<f64> = jobs
        .par_iter()
        .with_max_len(1)
        .map(|&(g, t)| {
            let c = seed::derive(master, Purpose::Conditions, &[tag, t as u64]);
            let noise = seed::derive(
                master,
                Purpose::Noise,
                &[tag, genome_hash(&genomes[g]), t as u64],
            );
            let f = b
                .evaluate(&setup.world, layout, &genomes[g], c, noise)
                .unwrap_or(0.0);
            tick();
            f
        })
        .collect();
    scores.chunks(n).map(<[f64]>::to_vec).collect()
}

/// The teams of a study with `k` runs per behaviour: G1..Gk, then every Di+Cj (i, j in
/// 1..=k, i-major). `g`, `d`, `c` are the final best genomes of the runs, in run order.
pub fn study_teams(g: &[Genome], d: &[Genome], c: &[Genome]) -> Vec<Team> {
    let mut teams: Vec<Team> = g
        .iter()
        .enumerate()
        .map(|(i, x)| Team {
            name: format!("G{}", i + 1),
            nest: (Role::Generalist, x.clone()),
            source: (Role::Generalist, x.clone()),
        })
        .collect();
    for (i, dg) in d.iter().enumerate() {
        for (j, cg) in c.iter().enumerate() {
            teams.push(Team {
                name: format!("D{}+C{}", i + 1, j + 1),
                nest: (Role::Collector, cg.clone()),
                source: (Role::Dropper, dg.clone()),
            });
        }
    }
    teams
}

/// Index of the highest mean (first on ties).
pub fn argmax(v: &[f64]) -> usize {
    evo::ea::ranking(v).first().copied().unwrap_or(0)
}

/// Test genes that make the outputs depend on the (noisy) inputs, with a forward bias.
#[cfg(test)]
pub(crate) fn input_driven_genome() -> Genome {
    let mut g = Genome(
        (0..Layout::SPEC.genome_len())
            .map(|i| ((i * 37 % 11) as f64 - 5.0) / 10.0)
            .collect(),
    );
    let n = g.len();
    g.0[n - 2] = 1.0;
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn genome(v: f64) -> Genome {
        Genome(vec![v; Layout::SPEC.genome_len()])
    }

    fn tiny_setup() -> Setup {
        let mut c = crate::Config::default();
        c.posteval.time = 20.0;
        c.posteval.trials = 3;
        c.posteval.selection_trials = 3;
        c.dropper.eval_time = 10.0;
        c.validate("test", None).unwrap()
    }

    #[test]
    fn study_teams_are_generalist_pairs_then_every_dropper_collector_combination() {
        let g = [genome(0.1), genome(0.2), genome(0.3)];
        let d = [genome(1.1), genome(1.2), genome(1.3)];
        let c = [genome(2.1), genome(2.2), genome(2.3)];
        let teams = study_teams(&g, &d, &c);
        let names: Vec<&str> = teams.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "G1", "G2", "G3", "D1+C1", "D1+C2", "D1+C3", "D2+C1", "D2+C2", "D2+C3", "D3+C1",
                "D3+C2", "D3+C3"
            ]
        );
        // Generalist pairs share weights; robot 0 (nest) is the collector, robot 1 the dropper.
        assert_eq!(teams[1].nest, (Role::Generalist, g[1].clone()));
        assert_eq!(teams[1].source, (Role::Generalist, g[1].clone()));
        let d2c3 = &teams[8];
        assert_eq!(d2c3.nest, (Role::Collector, c[2].clone()));
        assert_eq!(d2c3.source, (Role::Dropper, d[1].clone()));
    }

    #[test]
    fn every_team_faces_the_same_start_conditions_per_trial() {
        let cfg = WorldConfig::spec_default();
        let poses = |roles, trial, noise| {
            let w = TeamStart::build(&cfg, 7, roles, 5, trial, noise).unwrap();
            let r: Vec<Pose> = w.robots().iter().map(|r| r.pose()).collect();
            let o: Vec<(f64, f64)> = w.objects().iter().map(|o| (o.x, o.y)).collect();
            (r, o)
        };
        let a = poses((Role::Generalist, Role::Generalist), 2, 1);
        let b = poses((Role::Collector, Role::Dropper), 2, 99);
        assert_eq!(a, b);
        assert_ne!(a, poses((Role::Generalist, Role::Generalist), 3, 1));
        let (robots, objects) = a;
        assert!(robots[0].x < 1.5 && robots[1].x >= 6.5);
        assert!(objects.iter().all(|o| o.0 >= 6.5));
    }

    #[test]
    fn a_trial_is_a_pure_function_of_team_name_and_trial() {
        let setup = tiny_setup();
        let g = input_driven_genome();
        let team = |name: &str| Team {
            name: name.into(),
            nest: (Role::Generalist, g.clone()),
            source: (Role::Generalist, g.clone()),
        };
        let (s1, w1) = run_trial(&setup, &team("G1"), 4, 1, &mut |_, _| {}).unwrap();
        let (s2, w2) = run_trial(&setup, &team("G1"), 4, 1, &mut |_, _| {}).unwrap();
        assert_eq!(s1, s2);
        assert_eq!(w1.robots(), w2.robots());
        // Another name: the same start, another noise stream.
        let (s3, w3) = run_trial(&setup, &team("G2"), 4, 1, &mut |_, _| {}).unwrap();
        assert_eq!(
            (s1.start_nest, s1.start_source),
            (s3.start_nest, s3.start_source)
        );
        assert_ne!(w1.robots(), w3.robots());
    }

    #[test]
    fn selection_scores_do_not_depend_on_the_genome_position() {
        let setup = tiny_setup();
        let (a, b) = (genome(0.05), genome(-0.2));
        let one = selection_scores(&setup, Role::Dropper, &[a.clone(), b.clone()], 3);
        let two = selection_scores(&setup, Role::Dropper, &[b, a], 3);
        assert_eq!(one[0], two[1]);
        assert_eq!(one[1], two[0]);
        assert_eq!(one[0].len(), 3);
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
    }
}
