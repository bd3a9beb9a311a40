//! The optimisers of `evolution.algorithm` behind one interface: [`initial`] makes
//! generation 0 and [`next`] makes generation g + 1 from generation g (its genomes and
//! fitnesses) and the optimiser's state, with that step's random stream
//! (docs/optimisers.md).
//!
//! - `ga`: the study's EA ([`crate::ea`]); no state beyond the population.
//! - `mu-plus-lambda`: a (μ+λ) evolution strategy with re-evaluation: the μ best of a
//!   generation survive unchanged (first, best first) and λ = population − μ offspring,
//!   each a copy of a uniformly drawn survivor, are mutated with the GA's operator
//!   (`mutation_prob`, `mutation_sd`); every member of a generation is evaluated afresh,
//!   so a lucky evaluation does not survive on its old score. No state either.
//! - `cmaes`: CMA-ES or sep-CMA-ES ([`crate::cmaes`]) with λ = population; state: mean,
//!   step size, covariance and paths. With `cmaes_restarts`, a distribution that meets a
//!   stagnation criterion is restarted (same λ) around a new mean drawn uniformly in
//!   ±`init_range` from the step's stream, before the next generation is sampled; the
//!   state then also holds the restart count and the recent generation bests.
//! - `openai-es`: OpenAI-ES ([`crate::es`]) with λ = population (even); state: centre and
//!   Adam's moments.
//!
//! Every optimiser is a pure function of (state, population, fitnesses, RNG), like the
//! EA: any evaluator (threads, MPI, lockstep batches) gives the same next generation, and
//! a state written to a checkpoint and read back continues with the same bits. With
//! `ga`, [`initial`] and [`next`] draw exactly what [`crate::ea`] draws (the default
//! study's outputs do not change). No IO, no clock.

use rand::{Rng, RngExt};

use crate::cmaes::{CmaParams, CmaState, Restarts};
use crate::ea::{self, EaParams};
use crate::es::{EsParams, EsState};
use crate::genome::Genome;

pub use crate::ea::Algorithm;

/// The state an optimiser carries from one generation to the next beyond the
/// population (none for `ga` and `mu-plus-lambda`): the state that sampled a generation,
/// kept with it in the checkpoint.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum OptimiserState {
    /// CMA-ES.
    Cmaes(CmaState),
    /// OpenAI-ES.
    OpenaiEs(EsState),
}

impl OptimiserState {
    /// CMA-ES's restart bookkeeping (`evolution.cmaes_restarts`); `None` for other
    /// optimisers and without restarts.
    pub fn cmaes_restarts(&self) -> Option<&Restarts> {
        match self {
            OptimiserState::Cmaes(s) => s.restarts.as_ref(),
            OptimiserState::OpenaiEs(_) => None,
        }
    }
}

/// A state that does not belong to the configured optimiser (e.g. a checkpoint of another
/// configuration).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "the optimiser state does not fit evolution.algorithm = \"{algorithm}\" with {genes} genes"
)]
pub struct StateMismatch {
    /// The configured algorithm.
    pub algorithm: Algorithm,
    /// The genome length.
    pub genes: usize,
}

fn cma_params(p: &EaParams, len: usize) -> CmaParams {
    CmaParams::new(len, p.population, p.cmaes_separable)
}

fn es_params(p: &EaParams) -> EsParams {
    EsParams {
        lambda: p.population,
        sigma: p.es_sigma,
        learning_rate: p.es_learning_rate,
        weight_decay: p.es_weight_decay,
    }
}

fn genomes(x: Vec<Vec<f64>>) -> Vec<Genome> {
    x.into_iter().map(Genome).collect()
}

fn uniform(p: &EaParams, len: usize, rng: &mut impl Rng) -> Vec<f64> {
    ea::uniform_genome(p.init_range, len, rng).0
}

/// Generation 0 of a run with genomes of `len` genes, and the optimiser's state that
/// sampled it. `ga`, `mu-plus-lambda`: genes uniform in ±`init_range`
/// ([`ea::initial_population`]); `cmaes`, `openai-es`: the mean (centre) uniform in
/// ±`init_range`, then the first samples around it.
pub fn initial(
    p: &EaParams,
    len: usize,
    rng: &mut impl Rng,
) -> (Vec<Genome>, Option<OptimiserState>) {
    match p.algorithm {
        Algorithm::Ga | Algorithm::MuPlusLambda => (ea::initial_population(p, len, rng), None),
        Algorithm::Cmaes => {
            let mut s = CmaState::new(uniform(p, len, rng), p.cmaes_sigma0, p.cmaes_separable);
            if p.cmaes_restarts {
                s = s.with_restarts();
            }
            let x = s.ask(&cma_params(p, len), rng);
            (genomes(x), Some(OptimiserState::Cmaes(s)))
        }
        Algorithm::OpenaiEs => {
            let s = EsState::new(uniform(p, len, rng));
            let x = s.ask(&es_params(p), rng);
            (genomes(x), Some(OptimiserState::OpenaiEs(s)))
        }
    }
}

/// Whether `state` is one the configured optimiser can continue from (for states read
/// from files).
pub fn check_state(
    p: &EaParams,
    len: usize,
    state: Option<&OptimiserState>,
) -> Result<(), StateMismatch> {
    let ok = match (p.algorithm, state) {
        (Algorithm::Ga | Algorithm::MuPlusLambda, None) => true,
        (Algorithm::Cmaes, Some(OptimiserState::Cmaes(s))) => {
            s.fits(&cma_params(p, len))
                && s.sigma.is_finite()
                && s.restarts.is_some() == p.cmaes_restarts
        }
        (Algorithm::OpenaiEs, Some(OptimiserState::OpenaiEs(s))) => s.fits(len),
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(StateMismatch {
            algorithm: p.algorithm,
            genes: len,
        })
    }
}

/// Generation g + 1 and its state, from generation g (`population`, `fitness`, maximised)
/// and the state that sampled it, drawing from `rng` (the step's own stream).
///
/// # Panics
/// If `fitness` and `population` differ in length.
pub fn next(
    p: &EaParams,
    state: Option<&OptimiserState>,
    population: &[Genome],
    fitness: &[f64],
    rng: &mut impl Rng,
) -> Result<(Vec<Genome>, Option<OptimiserState>), StateMismatch> {
    assert_eq!(population.len(), fitness.len());
    let len = population.first().map_or(0, Genome::len);
    check_state(p, len, state)?;
    let x: Vec<&[f64]> = population.iter().map(|g| g.0.as_slice()).collect();
    Ok(match (p.algorithm, state) {
        (Algorithm::Ga, _) => (ea::breed(population, fitness, p, rng), None),
        (Algorithm::MuPlusLambda, _) => (plus_selection(population, fitness, p, rng), None),
        (Algorithm::Cmaes, Some(OptimiserState::Cmaes(s))) => {
            let cp = cma_params(p, len);
            let mut s = s.clone();
            s.tell(&cp, &x, fitness);
            if let Some(criterion) = s.stagnation(&cp, p.cmaes_sigma0, fitness) {
                s.restart(&cp, uniform(p, len, rng), p.cmaes_sigma0, criterion);
            }
            let next = s.ask(&cp, rng);
            (genomes(next), Some(OptimiserState::Cmaes(s)))
        }
        (Algorithm::OpenaiEs, Some(OptimiserState::OpenaiEs(s))) => {
            let ep = es_params(p);
            let mut s = s.clone();
            s.tell(&ep, &x, fitness);
            let next = s.ask(&ep, rng);
            (genomes(next), Some(OptimiserState::OpenaiEs(s)))
        }
        _ => unreachable!("check_state accepted the state"),
    })
}

/// (μ+λ) with re-evaluation: the μ best (ties by index) unchanged, best first, then
/// mutated copies of uniformly drawn survivors.
fn plus_selection(
    population: &[Genome],
    fitness: &[f64],
    p: &EaParams,
    rng: &mut impl Rng,
) -> Vec<Genome> {
    let order = ea::ranking(fitness);
    let mu = p.parents.clamp(1, population.len());
    let mut next: Vec<Genome> = order[..mu].iter().map(|&i| population[i].clone()).collect();
    while next.len() < p.population {
        let parent = order[rng.random_range(0..mu)];
        let mut child = population[parent].clone();
        ea::mutate(&mut child, p.mutation_prob, p.mutation_sd, rng);
        next.push(child);
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }
    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }
    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
                .sum::<f64>()
    }

    /// Runs `p` on `f` (minimised: fitness −f) through [`initial`] and [`next`], one
    /// stream per step as a run derives them; the lowest f seen.
    fn run(p: &EaParams, f: fn(&[f64]) -> f64, len: usize, seed: u64) -> f64 {
        run_state(p, f, len, seed).0
    }

    fn params(algorithm: Algorithm, population: usize, generations: usize) -> EaParams {
        EaParams {
            algorithm,
            population,
            generations,
            ..EaParams::default()
        }
    }

    /// The documented targets (docs/optimisers.md, "Standard functions"): each optimiser
    /// reaches f below the target within population × generations evaluations.
    #[test]
    fn every_optimiser_finds_the_optimum_of_standard_functions() {
        // GA and (μ+λ) with a mutation suited to 10 genes: every gene with p = 0.2, sd 0.1.
        let mutation = |mut p: EaParams| {
            p.mutation_prob = 0.2;
            p.mutation_sd = 0.1;
            p.init_range = 2.0;
            p.parents = 10;
            p
        };
        // (name, parameters, function, dimension, target)
        type Case = (&'static str, EaParams, fn(&[f64]) -> f64, usize, f64);
        let cases: Vec<Case> = vec![
            (
                "ga sphere",
                mutation(params(Algorithm::Ga, 50, 400)),
                sphere,
                10,
                1e-2,
            ),
            (
                "ga rastrigin",
                EaParams {
                    mutation_sd: 0.5,
                    ..mutation(params(Algorithm::Ga, 50, 400))
                },
                rastrigin,
                2,
                1e-2,
            ),
            (
                "ga rosenbrock",
                mutation(params(Algorithm::Ga, 50, 400)),
                rosenbrock,
                2,
                1e-2,
            ),
            (
                "mu+lambda sphere",
                mutation(params(Algorithm::MuPlusLambda, 50, 400)),
                sphere,
                10,
                1e-2,
            ),
            (
                "mu+lambda rastrigin",
                EaParams {
                    mutation_sd: 0.5,
                    ..mutation(params(Algorithm::MuPlusLambda, 50, 400))
                },
                rastrigin,
                2,
                1e-2,
            ),
            (
                "mu+lambda rosenbrock",
                mutation(params(Algorithm::MuPlusLambda, 50, 400)),
                rosenbrock,
                2,
                1e-2,
            ),
            (
                "cmaes sphere",
                params(Algorithm::Cmaes, 10, 300),
                sphere,
                10,
                1e-8,
            ),
            (
                "cmaes rosenbrock",
                params(Algorithm::Cmaes, 10, 1000),
                rosenbrock,
                10,
                1e-8,
            ),
            (
                "sep-cmaes sphere",
                EaParams {
                    cmaes_separable: true,
                    ..params(Algorithm::Cmaes, 10, 300)
                },
                sphere,
                10,
                1e-8,
            ),
            (
                "cmaes rastrigin",
                EaParams {
                    cmaes_sigma0: 2.0,
                    init_range: 2.0,
                    ..params(Algorithm::Cmaes, 200, 200)
                },
                rastrigin,
                5,
                1e-6,
            ),
            (
                "openai-es sphere",
                EaParams {
                    es_learning_rate: 0.02,
                    es_weight_decay: 0.0,
                    ..params(Algorithm::OpenaiEs, 50, 400)
                },
                sphere,
                10,
                1e-2,
            ),
            (
                "openai-es rosenbrock",
                EaParams {
                    es_sigma: 0.05,
                    es_learning_rate: 0.02,
                    es_weight_decay: 0.0,
                    ..params(Algorithm::OpenaiEs, 50, 2000)
                },
                rosenbrock,
                2,
                1e-2,
            ),
            (
                "openai-es rastrigin",
                EaParams {
                    es_sigma: 0.5,
                    es_learning_rate: 0.05,
                    es_weight_decay: 0.0,
                    init_range: 2.0,
                    ..params(Algorithm::OpenaiEs, 100, 300)
                },
                rastrigin,
                2,
                1e-2,
            ),
        ];
        for (name, p, f, len, target) in cases {
            let best = run(&p, f, len, 11);
            assert!(best < target, "{name}: best {best} ≥ {target}");
        }
    }

    #[test]
    fn ga_draws_exactly_what_the_ea_draws() {
        let p = EaParams {
            population: 12,
            ..EaParams::default()
        };
        let mut a = ChaCha8Rng::seed_from_u64(5);
        let mut b = a.clone();
        let (pop, state) = initial(&p, 30, &mut a);
        assert!(state.is_none());
        assert_eq!(pop, ea::initial_population(&p, 30, &mut b));
        let fit: Vec<f64> = (0..12).map(|i| ((i * 5) % 7) as f64).collect();
        let (next_pop, _) = next(&p, None, &pop, &fit, &mut a).unwrap();
        assert_eq!(next_pop, ea::breed(&pop, &fit, &p, &mut b));
    }

    #[test]
    fn plus_selection_keeps_the_mu_best_first() {
        let p = EaParams {
            algorithm: Algorithm::MuPlusLambda,
            population: 8,
            parents: 3,
            mutation_prob: 1.0,
            ..EaParams::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let (pop, _) = initial(&p, 5, &mut rng);
        let fit = [0.0, 7.0, 1.0, 7.0, 3.0, 2.0, 5.0, 0.5];
        let (next_pop, _) = next(&p, None, &pop, &fit, &mut rng).unwrap();
        assert_eq!(next_pop.len(), 8);
        assert_eq!(
            &next_pop[..3],
            &[pop[1].clone(), pop[3].clone(), pop[6].clone()]
        );
        for child in &next_pop[3..] {
            assert!(pop.iter().all(|g| g != child));
        }
    }

    #[test]
    fn a_state_of_another_algorithm_is_refused() {
        let p = params(Algorithm::Cmaes, 6, 2);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (pop, state) = initial(&p, 4, &mut rng);
        let fit = vec![0.0; 6];
        assert!(next(&p, None, &pop, &fit, &mut rng).is_err());
        let es = params(Algorithm::OpenaiEs, 6, 2);
        assert!(next(&es, state.as_ref(), &pop, &fit, &mut rng).is_err());
        let wider = initial(&p, 5, &mut rng).1;
        assert!(next(&p, wider.as_ref(), &pop, &fit, &mut rng).is_err());
        assert!(next(&p, state.as_ref(), &pop, &fit, &mut rng).is_ok());
    }

    #[test]
    fn states_round_trip_through_json_and_continue_identically() {
        for algorithm in [Algorithm::Cmaes, Algorithm::OpenaiEs] {
            let p = params(algorithm, 6, 4);
            let mut rng = ChaCha8Rng::seed_from_u64(8);
            let (mut pop, mut state) = initial(&p, 7, &mut rng);
            for _ in 0..3 {
                let fit: Vec<f64> = pop.iter().map(|g| -rosenbrock(&g.0)).collect();
                (pop, state) = next(&p, state.as_ref(), &pop, &fit, &mut rng).unwrap();
            }
            let text = serde_json::to_string(&state).unwrap();
            let back: Option<OptimiserState> = serde_json::from_str(&text).unwrap();
            assert_eq!(back, state);
            let fit: Vec<f64> = pop.iter().map(|g| -sphere(&g.0)).collect();
            let mut r2 = rng.clone();
            assert_eq!(
                next(&p, back.as_ref(), &pop, &fit, &mut r2).unwrap(),
                next(&p, state.as_ref(), &pop, &fit, &mut rng).unwrap()
            );
        }
    }

    /// Like [`run`], also returning the final state.
    fn run_state(
        p: &EaParams,
        f: fn(&[f64]) -> f64,
        len: usize,
        seed: u64,
    ) -> (f64, Option<OptimiserState>) {
        let (mut pop, mut state) = initial(p, len, &mut ChaCha8Rng::seed_from_u64(seed));
        let mut best = f64::INFINITY;
        for g in 0..p.generations {
            let fit: Vec<f64> = pop.iter().map(|x| -f(&x.0)).collect();
            best = fit.iter().map(|v| -v).fold(best, f64::min);
            if g + 1 == p.generations {
                break;
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (g as u64 + 1) << 20);
            (pop, state) = next(p, state.as_ref(), &pop, &fit, &mut rng).unwrap();
        }
        (best, state)
    }

    fn restarts(state: &Option<OptimiserState>) -> &crate::cmaes::Restarts {
        state.as_ref().unwrap().cmaes_restarts().unwrap()
    }

    /// The documented Rastrigin case (docs/optimisers.md, "Restarts"): n = 5, λ = 10,
    /// σ₀ = 1, mean in ±5.12, 20 000 evaluations. Without restarts CMA-ES settles in a
    /// local optimum; with them it tries about ten and keeps the best.
    #[test]
    fn restarts_find_better_optima_of_rastrigin_with_a_small_population() {
        let p = EaParams {
            init_range: 5.12,
            cmaes_sigma0: 1.0,
            ..params(Algorithm::Cmaes, 10, 2000)
        };
        let with = EaParams {
            cmaes_restarts: true,
            ..p.clone()
        };
        let (mut sum_off, mut sum_on) = (0.0, 0.0);
        for seed in 1..=10 {
            let (off, _) = run_state(&p, rastrigin, 5, seed);
            let (on, state) = run_state(&with, rastrigin, 5, seed);
            let r = restarts(&state);
            assert!(r.count >= 9, "seed {seed}: {r:?}");
            assert!(
                on <= off + 1e-9,
                "seed {seed}: {on} with restarts, {off} without"
            );
            (sum_off, sum_on) = (sum_off + off, sum_on + on);
        }
        // Mean best f over the 10 seeds: 4.08 without restarts, 1.49 with.
        assert!(sum_on < 0.5 * sum_off, "{sum_on} vs {sum_off}");
    }

    /// On a plateau (every fitness 0) TolFun fires after each distribution's 10th
    /// generation: restarts come after generations 9, 19, 29, … and each new
    /// distribution starts at σ₀ around a mean uniform in ±`init_range`.
    #[test]
    fn restarts_on_a_plateau_come_every_ten_generations() {
        let p = EaParams {
            cmaes_restarts: true,
            ..params(Algorithm::Cmaes, 10, 35)
        };
        let (mut pop, mut state) = initial(&p, 5, &mut ChaCha8Rng::seed_from_u64(3));
        let mut seen = Vec::new();
        for g in 0..34u64 {
            let fit = vec![0.0; 10];
            let mut rng = ChaCha8Rng::seed_from_u64(g + 1);
            let before = restarts(&state).count;
            (pop, state) = next(&p, state.as_ref(), &pop, &fit, &mut rng).unwrap();
            let r = restarts(&state);
            if r.count > before {
                let last = r.last.unwrap();
                assert_eq!(last.criterion, crate::cmaes::Criterion::TolFun);
                assert_eq!(last.generation, g + 1);
                seen.push(last.generation);
                let Some(OptimiserState::Cmaes(s)) = &state else {
                    unreachable!()
                };
                assert_eq!((s.sigma, s.updates), (p.cmaes_sigma0, 0));
                assert!(s.mean.iter().all(|m| m.abs() <= p.init_range));
                assert!(s.pc.iter().chain(&s.ps).all(|&v| v == 0.0));
            }
        }
        assert_eq!(seen, [10, 20, 30]);
        assert_eq!(restarts(&state).count, 3);
        assert_eq!(pop.len(), 10);
    }

    /// Until a criterion fires, a run with restarts samples exactly the genomes of one
    /// without (the criteria draw nothing).
    #[test]
    fn restarts_change_nothing_before_the_first_restart() {
        let p = params(Algorithm::Cmaes, 10, 40);
        let with = EaParams {
            cmaes_restarts: true,
            ..p.clone()
        };
        let mut a = ChaCha8Rng::seed_from_u64(12);
        let mut b = a.clone();
        let (mut x, mut sx) = initial(&p, 6, &mut a);
        let (mut y, mut sy) = initial(&with, 6, &mut b);
        for _ in 0..40 {
            assert_eq!(x, y);
            let fit: Vec<f64> = x.iter().map(|g| -sphere(&g.0)).collect();
            (x, sx) = next(&p, sx.as_ref(), &x, &fit, &mut a).unwrap();
            (y, sy) = next(&with, sy.as_ref(), &y, &fit, &mut b).unwrap();
        }
        assert_eq!(restarts(&sy).count, 0);
        assert_eq!(restarts(&sy).generations, 40);
        assert!(sx.unwrap().cmaes_restarts().is_none());
    }

    /// A state with restarts written mid-run (after a restart, with a partial history of
    /// bests) and read back continues with the same bits, through the next restarts.
    #[test]
    fn a_state_with_restarts_round_trips_mid_run() {
        let p = EaParams {
            cmaes_restarts: true,
            ..params(Algorithm::Cmaes, 8, 40)
        };
        let plateau = |g: &Genome| if g.0[0] > 3.0 { 1.0 } else { 0.0 };
        let (mut pop, mut state) = initial(&p, 4, &mut ChaCha8Rng::seed_from_u64(21));
        let step = |g: u64| ChaCha8Rng::seed_from_u64(1000 + g);
        for g in 0..14 {
            let fit: Vec<f64> = pop.iter().map(plateau).collect();
            (pop, state) = next(&p, state.as_ref(), &pop, &fit, &mut step(g)).unwrap();
        }
        assert_eq!(restarts(&state).count, 1);
        assert_eq!(restarts(&state).best.len(), 4);
        let text = serde_json::to_string_pretty(&state).unwrap();
        let mut back: Option<OptimiserState> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, state);
        let mut pop2 = pop.clone();
        for g in 14..40 {
            let fit: Vec<f64> = pop.iter().map(plateau).collect();
            (pop, state) = next(&p, state.as_ref(), &pop, &fit, &mut step(g)).unwrap();
            let fit2: Vec<f64> = pop2.iter().map(plateau).collect();
            (pop2, back) = next(&p, back.as_ref(), &pop2, &fit2, &mut step(g)).unwrap();
            assert_eq!(pop, pop2);
        }
        assert_eq!(back, state);
        assert_eq!(restarts(&state).count, 4);
        // A state of a run without restarts is refused by a configuration with them, and
        // the other way round.
        let off = EaParams {
            cmaes_restarts: false,
            ..p.clone()
        };
        assert!(check_state(&off, 4, state.as_ref()).is_err());
        let plain = initial(&off, 4, &mut ChaCha8Rng::seed_from_u64(1)).1;
        assert!(check_state(&p, 4, plain.as_ref()).is_err());
        assert!(check_state(&off, 4, plain.as_ref()).is_ok());
        // More bests than the criteria keep (H = 25 here): a damaged state.
        let h = crate::cmaes::history_len(&CmaParams::new(4, 8, false));
        for (len, fits) in [(h, true), (h + 1, false)] {
            let mut s = state.clone();
            if let Some(OptimiserState::Cmaes(c)) = &mut s {
                c.restarts.as_mut().unwrap().best = vec![0.0; len];
            }
            assert_eq!(check_state(&p, 4, s.as_ref()).is_ok(), fits, "{len}");
        }
    }
}
