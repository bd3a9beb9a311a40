//! Team post-evaluation (docs/model.md): teams of evolved robots foraging together.
//!
//! A team is built from a [`Composition`] (the team notation of [`crate::team`]): in every
//! trial the objects start in the source, then the robots are placed in world order at
//! random poses in their start areas (generalists alternately in the nest and the source,
//! collectors in the nest, droppers in the source; with two robots: robot 0 in the nest,
//! robot 1 in the source). Start conditions depend only on the trial index and how many
//! robots start in each area, so every team of a study faces the same trials; sensor
//! noise depends on the team's name and the trial.

use evo::seed::{self, Purpose};
use evo::{Genome, Network};
use rayon::prelude::*;
use sim::{Area, PlacementError, Pose, Role, World};

use crate::behaviour::role_index;
use crate::config::Setup;
use crate::episode;
use crate::starts::POSTEVAL_TAG;
use crate::team::{Composition, Member, TeamError, Term};

pub use crate::starts::{
    check_capacity, member_starts, CapacityError, TeamStart, CAPACITY_CHECK_TRIALS,
};

/// Seed-derivation tag of the single-robot selection trials (plus the role index).
const SELECTION_TAG: u64 = 20;

/// One robot of a team.
#[derive(Clone, Debug, PartialEq)]
pub struct TeamRobot {
    /// Its role.
    pub role: Role,
    /// Where it starts.
    pub start: Area,
    /// Its controller's genes.
    pub genome: Genome,
}

/// A team: its normalised name (`G1`, `D2+C3`, `D2x3+C1x5`) and its robots in world order
/// (nest robots first).
#[derive(Clone, Debug)]
pub struct Team {
    /// Normalised name (seeds the team's sensor noise).
    pub name: String,
    /// The robots, in world order.
    pub robots: Vec<TeamRobot>,
}

impl Team {
    /// The team of `composition` with each robot's genome from `genome(member)`; the
    /// composition must name runs, and every run must exist (`runs(term)`: the runs of
    /// the term's role, of coevolution runs for a coevolved term).
    pub fn new(
        composition: &Composition,
        runs: impl Fn(&Term) -> usize,
        genome: impl Fn(&Member) -> Genome,
    ) -> Result<Team, TeamError> {
        composition.check_runs(runs)?;
        let robots = composition
            .members()
            .iter()
            .map(|m| TeamRobot {
                role: m.role,
                start: m.start,
                genome: genome(m),
            })
            .collect();
        Ok(Team {
            name: composition.name(),
            robots,
        })
    }

    /// (role, start area) of each robot, in world order.
    pub fn starts(&self) -> Vec<(Role, Area)> {
        self.robots.iter().map(|r| (r.role, r.start)).collect()
    }
}

/// Stable 64-bit FNV-1a hash of a team name (seeds the team's sensor noise).
pub fn name_hash(name: &str) -> u64 {
    seed::fnv1a(name.bytes())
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
    /// Start pose of each robot, in world order.
    pub starts: Vec<Pose>,
}

/// Runs one team trial; returns the final world too (for replays).
pub fn run_trial(
    setup: &Setup,
    team: &Team,
    master: u64,
    trial: usize,
    observe: &mut impl FnMut(&World, &episode::Readings),
) -> Result<(TrialScore, World), PlacementError> {
    run_trial_with(
        setup,
        team,
        setup.config.posteval.objects,
        master,
        trial,
        observe,
    )
}

/// [`run_trial`] with `objects` objects in the source instead of `posteval.objects`.
pub fn run_trial_with(
    setup: &Setup,
    team: &Team,
    objects: usize,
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
    let mut w = TeamStart::build(cfg, objects, &team.starts(), master, trial as u64, noise)?;
    let starts = w.robots().iter().map(|r| r.pose()).collect();
    observe(&w, &[]);
    let controller = setup.controller();
    let mut nets: Vec<Network> = team
        .robots
        .iter()
        .map(|r| {
            controller
                .network(&r.genome)
                .expect("genome length checked when loaded")
        })
        .collect();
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
            starts,
        },
        w,
    ))
}

/// The score of one team trial at the setup's level ([`Setup::level`]) with `objects`
/// objects in the source: at the kinematic level exactly [`run_trial_with`]'s; at the
/// dynamic level the same start world, noise seed and score, simulated by the rigid-body
/// world.
pub fn trial_score(
    setup: &Setup,
    team: &Team,
    objects: usize,
    master: u64,
    trial: usize,
) -> Result<TrialScore, PlacementError> {
    let level = setup.level();
    if level == crate::level::Level::Kinematic {
        return run_trial_with(setup, team, objects, master, trial, &mut |_, _| {}).map(|r| r.0);
    }
    let cfg = &setup.world;
    let noise = seed::derive(
        master,
        Purpose::Noise,
        &[POSTEVAL_TAG, name_hash(&team.name), trial as u64],
    );
    let w = TeamStart::build(cfg, objects, &team.starts(), master, trial as u64, noise)?;
    let starts = w.robots().iter().map(|r| r.pose()).collect();
    let mut nets: Vec<Network> = team
        .robots
        .iter()
        .map(|r| {
            setup
                .controller()
                .network(&r.genome)
                .expect("genome length checked when loaded")
        })
        .collect();
    let steps = cfg.steps_for(setup.config.posteval.time);
    let score = level.run(w, noise, &mut nets, steps, Area::Nest) as f64;
    Ok(TrialScore {
        team: team.name.clone(),
        trial,
        score,
        starts,
    })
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
            let objects = setup.config.posteval.objects;
            let r = trial_score(setup, &teams[t], objects, master, k);
            tick();
            r
        })
        .collect()
}

/// Trials 0..`trials` of one `team` with `objects` objects in the source (`atta team`),
/// in trial order, evaluated in parallel, calling `tick` after each trial. Trial `k` is
/// the post-evaluation's trial `k` when `objects` is `posteval.objects`.
pub fn evaluate_team(
    setup: &Setup,
    team: &Team,
    objects: usize,
    trials: usize,
    master: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<TrialScore>, PlacementError> {
    (0..trials)
        .into_par_iter()
        .with_max_len(1)
        .map(|k| {
            let r = trial_score(setup, team, objects, master, k);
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
    let controller = setup.controller();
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
                .evaluate(&setup.world, &controller, &genomes[g], c, noise)
                .unwrap_or(0.0);
            tick();
            f
        })
        .collect();
    scores.chunks(n).map(<[f64]>::to_vec).collect()
}

/// The teams of a study with `k` runs per behaviour and teams of `size` robots, `droppers`
/// of them droppers in a specialist team: G1..Gk (each `size` clones), then every Di+Cj
/// (i, j in 1..=k, i-major; `droppers` clones of Di, `size − droppers` of Cj). `g`, `d`,
/// `c` are the final best genomes of the runs, in run order. With the study's pairs the
/// names are `G1` and `D1+C2`.
pub fn study_teams(
    g: &[Genome],
    d: &[Genome],
    c: &[Genome],
    size: usize,
    droppers: usize,
) -> Vec<Team> {
    let runs = |t: &Term| match t.role {
        Role::Generalist => g.len(),
        Role::Dropper => d.len(),
        Role::Collector => c.len(),
    };
    let genome = |m: &Member| {
        let run = m.run.unwrap_or(1);
        match m.role {
            Role::Generalist => &g[run - 1],
            Role::Dropper => &d[run - 1],
            Role::Collector => &c[run - 1],
        }
        .clone()
    };
    let team = |comp: Composition| Team::new(&comp, runs, genome).expect("runs exist");
    let mut teams: Vec<Team> = (1..=g.len())
        .map(|i| team(Composition::generalists(i, size)))
        .collect();
    for i in 1..=d.len() {
        for j in 1..=c.len() {
            teams.push(team(Composition::specialists(
                i,
                droppers,
                j,
                size - droppers,
            )));
        }
    }
    teams
}

/// Name of the study's specialist team of dropper run `d` with collector run `c`.
pub fn specialist_name(setup: &Setup, d: usize, c: usize) -> String {
    let size = setup.config.posteval.team_size;
    let droppers = setup.config.posteval.droppers.of(size);
    Composition::specialists(d, droppers, c, size - droppers).name()
}

/// Index of the highest mean (first on ties).
pub fn argmax(v: &[f64]) -> usize {
    evo::ea::ranking(v).first().copied().unwrap_or(0)
}

/// Test genes that make the outputs depend on the (noisy) inputs, with a forward bias.
#[cfg(test)]
pub(crate) fn input_driven_genome() -> Genome {
    let mut g = Genome(
        (0..evo::Layout::SPEC.genome_len())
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
    use sim::WorldConfig;

    fn genome(v: f64) -> Genome {
        Genome(vec![v; evo::Layout::SPEC.genome_len()])
    }

    fn tiny_setup() -> Setup {
        let mut c = crate::Config::default();
        c.posteval.time = 20.0;
        c.posteval.trials = 3;
        c.posteval.selection_trials = 3;
        c.dropper.eval_time = 10.0;
        c.validate("test", None).unwrap()
    }

    fn pair(g: &Genome, name: &str) -> Team {
        Team::new(&Composition::parse(name).unwrap(), |_| 9, |_| g.clone()).unwrap()
    }

    #[test]
    fn study_teams_are_generalist_pairs_then_every_dropper_collector_combination() {
        let g = [genome(0.1), genome(0.2), genome(0.3)];
        let d = [genome(1.1), genome(1.2), genome(1.3)];
        let c = [genome(2.1), genome(2.2), genome(2.3)];
        let teams = study_teams(&g, &d, &c, 2, 1);
        let names: Vec<&str> = teams.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "G1", "G2", "G3", "D1+C1", "D1+C2", "D1+C3", "D2+C1", "D2+C2", "D2+C3", "D3+C1",
                "D3+C2", "D3+C3"
            ]
        );
        let robot = |role, start, g: &Genome| TeamRobot {
            role,
            start,
            genome: g.clone(),
        };
        // Generalist pairs share weights; robot 0 (nest) is the collector, robot 1 the dropper.
        assert_eq!(
            teams[1].robots,
            [
                robot(Role::Generalist, Area::Nest, &g[1]),
                robot(Role::Generalist, Area::Source, &g[1])
            ]
        );
        assert_eq!(
            teams[8].robots,
            [
                robot(Role::Collector, Area::Nest, &c[2]),
                robot(Role::Dropper, Area::Source, &d[1])
            ]
        );
    }

    #[test]
    fn larger_study_teams_have_the_configured_size_and_droppers() {
        let g = [genome(0.1), genome(0.2)];
        let d = [genome(1.1), genome(1.2)];
        let c = [genome(2.1), genome(2.2)];
        let teams = study_teams(&g, &d, &c, 8, 3);
        let names: Vec<&str> = teams.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "G1x8",
                "G2x8",
                "D1x3+C1x5",
                "D1x3+C2x5",
                "D2x3+C1x5",
                "D2x3+C2x5"
            ]
        );
        assert!(teams.iter().all(|t| t.robots.len() == 8));
        let t = &teams[3];
        let count = |role, area, g: &Genome| {
            t.robots
                .iter()
                .filter(|r| r.role == role && r.start == area && &r.genome == g)
                .count()
        };
        assert_eq!(count(Role::Collector, Area::Nest, &c[1]), 5);
        assert_eq!(count(Role::Dropper, Area::Source, &d[0]), 3);
        let nest = teams[0]
            .starts()
            .iter()
            .filter(|s| s.1 == Area::Nest)
            .count();
        assert_eq!(nest, 4);
    }

    #[test]
    fn every_team_faces_the_same_start_conditions_per_trial() {
        let cfg = WorldConfig::spec_default();
        let poses = |starts: &[(Role, Area)], trial, noise| {
            let w = TeamStart::build(&cfg, 7, starts, 5, trial, noise).unwrap();
            let r: Vec<Pose> = w.robots().iter().map(|r| r.pose()).collect();
            let o: Vec<(f64, f64)> = w.objects().iter().map(|o| (o.x, o.y)).collect();
            (r, o)
        };
        let gg = [
            (Role::Generalist, Area::Nest),
            (Role::Generalist, Area::Source),
        ];
        let cd = [(Role::Collector, Area::Nest), (Role::Dropper, Area::Source)];
        let a = poses(&gg, 2, 1);
        let b = poses(&cd, 2, 99);
        assert_eq!(a, b);
        assert_ne!(a, poses(&gg, 3, 1));
        let (robots, objects) = a;
        assert!(robots[0].x < 1.5 && robots[1].x >= 6.5);
        assert!(objects.iter().all(|o| o.0 >= 6.5));
        // A team of 8 (5 in the nest, 3 in the source) starts each robot in its area.
        let m = Composition::parse("D1x3+C1x5").unwrap().members();
        let (robots, _) = poses(&member_starts(&m), 0, 0);
        assert_eq!(robots.len(), 8);
        assert!(robots[..5].iter().all(|p| p.x < 1.5));
        assert!(robots[5..].iter().all(|p| p.x >= 6.5));
    }

    #[test]
    fn capacity_errors_name_the_area_its_size_and_the_robots() {
        let cfg = WorldConfig::spec_default();
        let team = |s: &str| member_starts(&Composition::parse(s).unwrap().members());
        assert!(check_capacity(&cfg, 7, &team("G1x16"), 10).is_ok());
        // 60 robots in the 1 m source: more than any packing holds.
        let e = check_capacity(&cfg, 7, &team("D1x60+C1"), 10).unwrap_err();
        assert_eq!((e.area, e.robots), (Area::Source, 60));
        let msg = e.to_string();
        assert!(
            msg.starts_with("60 robots and 7 objects cannot start in the source (x 6.5–7.5 m, 4 m wide: 4.00 m²)"),
            "{msg}"
        );
        assert!(msg.contains("densest packing"), "{msg}");
        // 40 robots fit by area but not by random placement.
        let e = check_capacity(&cfg, 0, &team("D1+C1x40"), 10).unwrap_err();
        assert_eq!((e.area, e.robots), (Area::Nest, 40));
        let msg = e.to_string();
        assert!(msg.contains("the nest (x 0–1.5 m"), "{msg}");
        assert!(
            msg.contains("no free spot for robot") && msg.contains("of 40"),
            "{msg}"
        );
    }

    #[test]
    fn a_trial_is_a_pure_function_of_team_name_and_trial() {
        let setup = tiny_setup();
        let g = input_driven_genome();
        let (s1, w1) = run_trial(&setup, &pair(&g, "G1"), 4, 1, &mut |_, _| {}).unwrap();
        let (s2, w2) = run_trial(&setup, &pair(&g, "G1"), 4, 1, &mut |_, _| {}).unwrap();
        assert_eq!(s1, s2);
        assert_eq!(w1.robots(), w2.robots());
        // Another name: the same start, another noise stream.
        let (s3, w3) = run_trial(&setup, &pair(&g, "G2"), 4, 1, &mut |_, _| {}).unwrap();
        assert_eq!(s1.starts, s3.starts);
        assert_ne!(w1.robots(), w3.robots());
    }

    #[test]
    fn a_large_team_trial_does_not_depend_on_the_thread_count() {
        let setup = tiny_setup();
        let g = input_driven_genome();
        let teams = [pair(&g, "G1x16"), pair(&g, "D1x8+C2x8")];
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| evaluate_teams(&setup, &teams, 3).unwrap())
        };
        let one = run(1);
        assert_eq!(one.len(), 6);
        assert!(one.iter().all(|r| r.starts.len() == 16));
        assert_eq!(one, run(2));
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
