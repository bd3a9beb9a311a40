//! Emergent specialisation as a measured outcome: whether a homogeneous team (N clones of
//! one genome, `evolution.team_size = N`) partitions the task between its robots.
//!
//! Two subtask events are counted per robot over a genome's trials: a **slope drop** (the
//! robot lets go of an object whose position at the end of that control step is on the
//! slope, where it slides into the cache: the dropper's subtask) and a **cache pick** (the
//! robot grasps an object whose position at the end of that step is in the cache: the
//! collector's subtask). Each robot's share of the team's slope drops and of its cache
//! picks follows, and the **partition index** is the total-variation distance between the
//! two distributions over robots, ½ Σᵢ |dᵢ − pᵢ|: 0 when every robot does both subtasks in
//! the same proportion, 1 when the robots that drop on the slope never pick from the cache
//! and those that pick never drop (a complete division of labour); undefined (`None`) when
//! the team made no event of one kind. Trials run at the kinematic level with their own
//! seeds (tag [`PARTITION_TAG`]), the same start conditions for every run.
//!
//! Pure measurement: it never writes files.

use evo::seed::{self, Purpose};
use evo::Genome;
use serde::Serialize;
use sim::{Area, Role, World};

use crate::config::Setup;

/// Seed tag of the partition trials.
pub const PARTITION_TAG: u64 = 50;

/// One robot's subtask events.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RobotEvents {
    /// Objects it let go of on the slope.
    pub slope_drops: usize,
    /// Objects it picked up in the cache.
    pub cache_picks: usize,
}

/// The partition of the task in a team.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Partition {
    /// Events per robot (robot order of the world), summed over the trials.
    pub robots: Vec<RobotEvents>,
    /// Each robot's share of the slope drops (`None` if there were none).
    pub slope_drop_share: Option<Vec<f64>>,
    /// Each robot's share of the cache picks (`None` if there were none).
    pub cache_pick_share: Option<Vec<f64>>,
    /// ½ Σ |slope share − cache share| (`None` if either kind of event is missing).
    pub index: Option<f64>,
}

impl Partition {
    /// The shares and index of per-robot event counts.
    pub fn of(robots: Vec<RobotEvents>) -> Partition {
        let share = |f: fn(&RobotEvents) -> usize| {
            let total: usize = robots.iter().map(f).sum();
            (total > 0).then(|| {
                robots
                    .iter()
                    .map(|r| f(r) as f64 / total as f64)
                    .collect::<Vec<f64>>()
            })
        };
        let slope_drop_share = share(|r| r.slope_drops);
        let cache_pick_share = share(|r| r.cache_picks);
        let index = match (&slope_drop_share, &cache_pick_share) {
            (Some(d), Some(p)) => {
                Some(d.iter().zip(p).map(|(d, p)| (d - p).abs()).sum::<f64>() / 2.0)
            }
            _ => None,
        };
        Partition {
            robots,
            slope_drop_share,
            cache_pick_share,
            index,
        }
    }
}

/// Counts the subtask events of one control step: `before` and `after` are each robot's
/// held object before and after it, `area` the area of an object's position after it.
pub fn count_step(
    before: &[Option<usize>],
    after: &[Option<usize>],
    area: impl Fn(usize) -> Area,
    events: &mut [RobotEvents],
) {
    for ((b, a), e) in before.iter().zip(after).zip(events.iter_mut()) {
        count_change(*b, *a, &area, e);
    }
}

/// One robot's events in a step where its held object went from `before` to `after`: a
/// release on the slope is a drop, a grasp in the cache a pick.
fn count_change(
    before: Option<usize>,
    after: Option<usize>,
    area: impl Fn(usize) -> Area,
    e: &mut RobotEvents,
) {
    if before == after {
        return;
    }
    if before.is_some_and(|k| area(k) == Area::Slope) {
        e.slope_drops += 1;
    }
    if after.is_some_and(|k| area(k) == Area::Cache) {
        e.cache_picks += 1;
    }
}

/// [`count_step`] between consecutive worlds of one episode: `held` is each robot's held
/// object after the previous call (empty before the first), updated in place.
pub fn count_events(world: &World, held: &mut Vec<Option<usize>>, events: &mut [RobotEvents]) {
    let robots = world.robots();
    if held.is_empty() {
        held.extend(robots.iter().map(|r| r.held));
        return;
    }
    let arena = world.config().arena();
    let area = |k: usize| arena.area_of(world.objects()[k].x);
    for ((h, r), e) in held.iter_mut().zip(robots).zip(events.iter_mut()) {
        count_change(*h, r.held, area, e);
        *h = r.held;
    }
}

/// The partition of `genome`'s team in `role`'s evaluation setup (with
/// `evolution.team_size` clones) over `trials` trials under master seed `master`.
pub fn measure(
    setup: &Setup,
    role: Role,
    genome: &Genome,
    master: u64,
    trials: usize,
) -> Partition {
    let b = setup.behaviour(role);
    let controller = setup.controller();
    let mut events = vec![RobotEvents::default(); b.robots];
    for t in 0..trials as u64 {
        let c = seed::derive(master, Purpose::Conditions, &[PARTITION_TAG, t]);
        let n = seed::derive(master, Purpose::Noise, &[PARTITION_TAG, t]);
        let mut held = Vec::new();
        // A start placement that fails (validation makes it practically impossible)
        // contributes no events.
        let _ = b.evaluate_observed(&setup.world, &controller, genome, c, n, &mut |w, _| {
            count_events(w, &mut held, &mut events)
        });
    }
    Partition::of(events)
}

/// One generalist run's partition ([`runs`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunPartition {
    /// Run number (1-based).
    pub run: usize,
    /// Its final genome's team, in the generalist's evolution setup.
    #[serde(flatten)]
    pub partition: Partition,
}

/// The partition of each generalist run's final genome (`genomes[r]` is run r + 1's)
/// over `posteval.selection_trials` trials when the study evolves teams
/// (`evolution.team_size` > 1); empty otherwise.
pub fn runs(setup: &Setup, genomes: &[Genome]) -> Vec<RunPartition> {
    if setup.config.evolution.team_size < 2 {
        return Vec::new();
    }
    let (master, trials) = (
        setup.config.study.seed,
        setup.config.posteval.selection_trials,
    );
    genomes
        .iter()
        .enumerate()
        .map(|(r, g)| RunPartition {
            run: r + 1,
            partition: measure(setup, Role::Generalist, g, master, trials),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(slope_drops: usize, cache_picks: usize) -> RobotEvents {
        RobotEvents {
            slope_drops,
            cache_picks,
        }
    }

    #[test]
    fn the_index_is_one_for_a_division_of_labour_and_zero_without_one() {
        // Two robots, one drops and one picks: a complete partition.
        let p = Partition::of(vec![ev(4, 0), ev(0, 3)]);
        assert_eq!(p.slope_drop_share, Some(vec![1.0, 0.0]));
        assert_eq!(p.cache_pick_share, Some(vec![0.0, 1.0]));
        assert_eq!(p.index, Some(1.0));
        // Both do both in the same proportion: none.
        assert_eq!(Partition::of(vec![ev(2, 1), ev(2, 1)]).index, Some(0.0));
        // One robot does everything: no division either.
        assert_eq!(Partition::of(vec![ev(5, 5), ev(0, 0)]).index, Some(0.0));
        // Four robots, two of each kind: 1; a partial split: ½(|0.75 − 0.25|·2) = 0.5.
        let four = Partition::of(vec![ev(1, 0), ev(1, 0), ev(0, 2), ev(0, 2)]);
        assert_eq!(four.index, Some(1.0));
        assert_eq!(Partition::of(vec![ev(3, 1), ev(1, 3)]).index, Some(0.5));
        // No cache picks: undefined.
        let none = Partition::of(vec![ev(1, 0), ev(0, 0)]);
        assert_eq!((none.cache_pick_share, none.index), (None, None));
    }

    #[test]
    fn events_are_counted_from_the_held_objects_and_their_areas() {
        // Objects 0 and 1 on the slope, 2 in the cache, 3 in the nest.
        let area = |k: usize| [Area::Slope, Area::Slope, Area::Cache, Area::Nest][k];
        let mut e = vec![RobotEvents::default(); 3];
        // Robot 0 picks 0 on the slope (not a cache pick), robot 1 picks 2 in the cache.
        count_step(&[None, None, None], &[Some(0), Some(2), None], area, &mut e);
        assert_eq!(e, vec![ev(0, 0), ev(0, 1), ev(0, 0)]);
        // Robot 0 lets go of 0 on the slope; robot 1 lets go of 2 in the cache (not a
        // slope drop) and picks 3 in the nest in the same step (neither); robot 2 idle.
        count_step(
            &[Some(0), Some(2), None],
            &[None, Some(3), None],
            area,
            &mut e,
        );
        assert_eq!(e, vec![ev(1, 0), ev(0, 1), ev(0, 0)]);
        // Holding on counts nothing.
        count_step(&[None, Some(3), None], &[None, Some(3), None], area, &mut e);
        assert_eq!(e, vec![ev(1, 0), ev(0, 1), ev(0, 0)]);
        assert_eq!(Partition::of(e).index, Some(1.0));
    }

    #[test]
    fn a_team_of_clones_is_measured_deterministically_with_every_robot_counted() {
        // Two clones of an input-driven genome in the generalist's setup, 30 s trials.
        let mut c = crate::config::Config::default();
        c.evolution.team_size = 2;
        c.generalist.eval_time = 30.0;
        let setup = c.validate("test", None).unwrap();
        let g = crate::post_eval::input_driven_genome();
        let p = measure(&setup, Role::Generalist, &g, 3, 2);
        assert_eq!(p.robots.len(), 2);
        assert_eq!(p, measure(&setup, Role::Generalist, &g, 3, 2));
        // The index is ½ Σ|d − p| of the shares (or undefined without both kinds).
        if let (Some(d), Some(q)) = (&p.slope_drop_share, &p.cache_pick_share) {
            let want = (d[0] - q[0]).abs() / 2.0 + (d[1] - q[1]).abs() / 2.0;
            assert_eq!(p.index, Some(want));
        } else {
            assert_eq!(p.index, None);
        }
    }
}
