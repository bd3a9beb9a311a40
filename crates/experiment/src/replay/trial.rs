//! Which trial a replay re-simulates and re-simulating it: the header of a best-genome
//! file ([`GenomeHeader`]), evaluations and post-evaluation team trials by their seeds,
//! the checks of a requested team and trial, and recording any prepared world.
//!
//! It uses exactly the seeds and start conditions the scored trial used and never
//! re-scores with other ones; it writes no file.

use evo::{Controller, EvalKey, Genome, Network};
use sim::{Area, Role, World};

use super::recording::{FrameSink, Recorder, Recording};
use super::ReplayError;
use crate::behaviour::evolution_seeds;
use crate::config::Setup;
use crate::post_eval::{self, Team};

/// Refuses a setup at the dynamic level (replays record kinematic worlds).
pub(super) fn kinematic_only(setup: &Setup) -> Result<(), ReplayError> {
    match setup.level() {
        crate::level::Level::Kinematic => Ok(()),
        crate::level::Level::Dynamic(_) => Err(ReplayError::DynamicLevel),
    }
}

/// What atta writes in the header of a `best/gen-XXXX.genome` file: which evaluation
/// produced the genome and the fitness it got there.
#[derive(Clone, Debug, PartialEq)]
pub struct GenomeHeader {
    /// Behaviour the genome was evolved for.
    pub role: Role,
    /// Run number.
    pub run: u64,
    /// Master seed.
    pub seed: u64,
    /// Generation.
    pub generation: u64,
    /// Individual index in that generation.
    pub individual: u64,
    /// Recorded fitness.
    pub fitness: f64,
}

impl GenomeHeader {
    /// Reads the header from genome text: the `#` line
    /// `<behaviour> run R, seed S, generation G, individual I, fitness F`; `None` if the
    /// text has no such line (a hand-written genome).
    pub fn parse(text: &str) -> Option<GenomeHeader> {
        text.lines()
            .filter_map(|l| l.trim().strip_prefix('#'))
            .find_map(|l| Self::parse_line(l.trim()))
    }

    fn parse_line(line: &str) -> Option<GenomeHeader> {
        let (role, rest) = line.split_once(' ')?;
        let role = Role::ALL.into_iter().find(|r| r.name() == role)?;
        let mut fields = rest.split(", ");
        let mut field =
            |name: &str| -> Option<&str> { fields.next()?.strip_prefix(name)?.strip_prefix(' ') };
        let run = field("run")?.parse().ok()?;
        let seed = field("seed")?.parse().ok()?;
        let generation = field("generation")?.parse().ok()?;
        let individual = field("individual")?.parse().ok()?;
        let fitness = field("fitness")?.parse().ok()?;
        Some(GenomeHeader {
            role,
            run,
            seed,
            generation,
            individual,
            fitness,
        })
    }
}

/// Re-simulates the single-robot evaluation `key` of `genome` for `role` under master
/// seed `master`: the same start conditions and noise as evolution used, so the score
/// equals the fitness evolution recorded for that individual.
pub fn record_evaluation(
    setup: &Setup,
    role: Role,
    genome: &Genome,
    master: u64,
    key: EvalKey,
) -> Result<Recording, ReplayError> {
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| {},
    };
    record_evaluation_with(setup, role, genome, master, key, sink)
}

/// As [`record_evaluation`], handing each frame (of [`evaluation_frames`]) to `sink`.
pub fn record_evaluation_with(
    setup: &Setup,
    role: Role,
    genome: &Genome,
    master: u64,
    key: EvalKey,
    sink: FrameSink,
) -> Result<Recording, ReplayError> {
    kinematic_only(setup)?;
    let b = setup.behaviour(role);
    let (c, n) = evolution_seeds(master, role, key);
    let title = format!(
        "{role}: seed {master}, run {}, generation {}, individual {} ({} s, fitness = objects in the {})",
        key.run, key.generation, key.individual, b.params.eval_time, b.params.fitness_area
    );
    let rec = Recording::new(&setup.world, title, b.params.fitness_area);
    let controller = setup.controller();
    let mut r = Recorder::new(rec, &controller, &[genome], sink);
    let score = b.evaluate_observed(&setup.world, &controller, genome, c, n, &mut |w, x| {
        r.push(w, x)
    })?;
    Ok(r.finish(score))
}

/// The team `name` (team notation: `G1`, `D1+C2`, `G1x4`, `D2x3+C1x5`) built from a
/// study's final genomes (or `Pk`, coevolution run k's pair); the name need not be one of
/// the teams the study post-evaluated.
pub fn find_team(
    genomes: &crate::study::posteval::Genomes,
    name: &str,
) -> Result<Team, ReplayError> {
    let comp = crate::team::Composition::parse(name)?;
    Ok(crate::study::posteval::team(genomes, &comp)?)
}

/// Frames of a recorded evaluation of `role` (the start and one per control step).
pub fn evaluation_frames(setup: &Setup, role: Role) -> u64 {
    setup
        .world
        .steps_for(setup.behaviour(role).params.eval_time)
        + 1
}

/// Frames of a recorded post-evaluation trial (the start and one per control step).
pub fn team_trial_frames(setup: &Setup) -> u64 {
    setup.world.steps_for(setup.config.posteval.time) + 1
}

/// Checks a trial index against the study's post-evaluation.
pub fn check_trial(setup: &Setup, trial: usize) -> Result<(), ReplayError> {
    let trials = setup.config.posteval.trials;
    if trial >= trials {
        return Err(ReplayError::NoSuchTrial {
            trial,
            trials,
            last: trials - 1,
        });
    }
    Ok(())
}

/// Re-simulates post-evaluation trial `trial` of `team` exactly as it was scored (by the
/// study, or by `atta team` with `objects` objects in the source; `None`:
/// `posteval.objects`). A study's own team with its own objects has only its
/// `posteval.trials` trials.
pub fn record_team_trial(
    setup: &Setup,
    team: &Team,
    trial: usize,
    objects: Option<usize>,
) -> Result<Recording, ReplayError> {
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| {},
    };
    record_team_trial_with(setup, team, trial, objects, sink)
}

/// As [`record_team_trial`], handing each frame (of [`team_trial_frames`]) to `sink`.
pub fn record_team_trial_with(
    setup: &Setup,
    team: &Team,
    trial: usize,
    objects: Option<usize>,
    sink: FrameSink,
) -> Result<Recording, ReplayError> {
    kinematic_only(setup)?;
    let p = &setup.config.posteval;
    let objects = objects.unwrap_or(p.objects);
    let study_team = objects == p.objects && is_study_team(setup, &team.name);
    if study_team {
        check_trial(setup, trial)?;
    } else if trial >= crate::config::limits::TRIALS.1 {
        return Err(ReplayError::NoSuchTrial {
            trial,
            trials: crate::config::limits::TRIALS.1,
            last: crate::config::limits::TRIALS.1 - 1,
        });
    }
    let master = setup.config.study.seed;
    let with = if objects == p.objects {
        String::new()
    } else {
        format!(", {objects} objects")
    };
    let title = format!(
        "team {}: post-evaluation trial {trial}, seed {master} ({} s{with}, score = objects in the nest)",
        team.name, p.time
    );
    let rec = Recording::new(&setup.world, title, Area::Nest);
    let genomes: Vec<&Genome> = team.robots.iter().map(|r| &r.genome).collect();
    let mut r = Recorder::new(rec, &setup.controller(), &genomes, sink);
    let (score, _) =
        post_eval::run_trial_with(setup, team, objects, master, trial, &mut |w, x| {
            r.push(w, x)
        })?;
    Ok(r.finish(score.score))
}

/// Whether `name` has the form of a team the study post-evaluates (its size and, for
/// specialists, its number of droppers).
pub(super) fn is_study_team(setup: &Setup, name: &str) -> bool {
    let p = &setup.config.posteval;
    let Ok(c) = crate::team::Composition::parse(name) else {
        return false;
    };
    let (g, d, k) = c.counts();
    let droppers = p.droppers.of(p.team_size);
    c.size() == p.team_size
        && match c.kind() {
            "generalist" => c.terms().len() == 1 && g == p.team_size,
            "in-order" | "combination" => {
                c.terms().len() == 2 && d == droppers && k + d == p.team_size
            }
            "coevolved" => setup.config.coevolution.enabled && c.size() == 2,
            _ => false,
        }
}

/// Records `steps` control steps of any `world` (its robots driven by `genomes`, robot i
/// by `genomes[i]`), from its current state: for worlds built outside a study, such as a
/// swarm of hundreds of robots. The score is the final object count in `score_area`.
///
/// # Panics
/// If `genomes` has fewer entries than the world has robots, or a genome does not fit
/// `controller` (an [`evo::Layout`] or a [`Controller`]).
pub fn record_world(
    mut world: World,
    controller: impl Into<Controller>,
    genomes: &[&Genome],
    steps: u64,
    title: String,
    score_area: Area,
) -> Recording {
    let n = world.robots().len();
    assert!(genomes.len() >= n, "one genome per robot");
    let rec = Recording::new(world.config(), title, score_area);
    let sink = FrameSink {
        keep: true,
        each: &mut |_, _| {},
    };
    let controller = controller.into();
    let mut r = Recorder::new(rec, &controller, &genomes[..n], sink);
    r.push(&world, &[]);
    let mut nets: Vec<Network> = genomes[..n]
        .iter()
        .map(|g| controller.network(g).expect("genome fits the layout"))
        .collect();
    crate::episode::run(&mut world, &mut nets, steps, &mut |w, x| r.push(w, x));
    r.finish(world.count_in(score_area) as f64)
}
