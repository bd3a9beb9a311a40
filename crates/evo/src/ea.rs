//! The evolutionary algorithm of the study (docs/model.md): uniform initialisation, tournament selection,
//! elitism, Gaussian per-gene mutation, no crossover; and the `[evolution]` parameters of
//! every optimiser (`EaParams`, `Algorithm`: which optimiser, dispatched by
//! `crate::optimiser`).
//!
//! The EA is a pure function of (population, fitnesses, RNG): IO and evaluation live
//! elsewhere, so any evaluator (threads, MPI) gives the same next generation.

use rand::seq::index;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Normal};

use crate::genome::Genome;

/// `evolution.algorithm`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// The study's EA: tournament selection, elitism, Gaussian per-gene mutation.
    #[default]
    Ga,
    /// CMA-ES (or sep-CMA-ES with `cmaes_separable`).
    Cmaes,
    /// (μ+λ)-ES with re-evaluation and the GA's mutation.
    MuPlusLambda,
    /// OpenAI-ES: antithetic sampling, centred-rank fitness shaping, Adam.
    OpenaiEs,
}

impl Algorithm {
    /// The name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Ga => "ga",
            Algorithm::Cmaes => "cmaes",
            Algorithm::MuPlusLambda => "mu-plus-lambda",
            Algorithm::OpenaiEs => "openai-es",
        }
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Parameters of the EA: the `[evolution]` section of a configuration file (validated by
/// the caller's configuration layer).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EaParams {
    /// Individuals per generation (≥ 2).
    pub population: usize,
    /// Generations to run (≥ 1).
    pub generations: usize,
    /// Genes are initialised uniformly in [−init_range, init_range].
    pub init_range: f64,
    /// Tournament size (1 ≤ k ≤ population).
    pub tournament_size: usize,
    /// Best individuals copied unchanged into the next generation (< population).
    pub elitism: usize,
    /// Per-gene mutation probability.
    pub mutation_prob: f64,
    /// Standard deviation of the Gaussian mutation.
    pub mutation_sd: f64,
    /// Robots per evaluation: the genome is evaluated as this many clones (used by the
    /// caller's fitness function, not by the EA). Written only when it is not 1.
    #[serde(skip_serializing_if = "is_one")]
    pub team_size: usize,
    /// The optimiser (`crate::optimiser`): `ga` (this module's EA), `cmaes`,
    /// `mu-plus-lambda` or `openai-es`. This and the keys below are written only when
    /// they differ from their defaults.
    #[serde(skip_serializing_if = "is_default")]
    pub algorithm: Algorithm,
    /// `mu-plus-lambda`: parents μ kept each generation (1 ≤ μ < population).
    #[serde(skip_serializing_if = "is_default_parents")]
    pub parents: usize,
    /// `cmaes`: initial step size σ₀.
    #[serde(skip_serializing_if = "is_default_sigma0")]
    pub cmaes_sigma0: f64,
    /// `cmaes`: sep-CMA-ES (diagonal covariance) instead of the full covariance.
    #[serde(skip_serializing_if = "is_default")]
    pub cmaes_separable: bool,
    /// `cmaes`: restart the distribution (same λ, new mean uniform in ±`init_range`,
    /// σ₀, C = I) when it stagnates (`crate::cmaes::Criterion`).
    #[serde(skip_serializing_if = "is_default")]
    pub cmaes_restarts: bool,
    /// `openai-es`: noise standard deviation σ.
    #[serde(skip_serializing_if = "is_default_es_sigma")]
    pub es_sigma: f64,
    /// `openai-es`: Adam learning rate.
    #[serde(skip_serializing_if = "is_default_es_lr")]
    pub es_learning_rate: f64,
    /// `openai-es`: L2 weight-decay coefficient.
    #[serde(skip_serializing_if = "is_default_es_decay")]
    pub es_weight_decay: f64,
    /// Fresh trials on which each generation's `reevaluate_top` best candidates are
    /// re-evaluated to pick its champion (the best mean); 0 = off (the best single
    /// evaluation is the champion).
    #[serde(skip_serializing_if = "is_default")]
    pub reevaluate: usize,
    /// Candidates re-evaluated per generation with `reevaluate` > 0.
    #[serde(skip_serializing_if = "is_default_top")]
    pub reevaluate_top: usize,
    /// Multi-level evolution: generations `0..G` are evaluated at the kinematic level and
    /// the same run (population and optimiser state) continues at the configured level
    /// from generation `G` on. Read by the caller's fitness function, never by the
    /// optimiser; `None` (the default, written only when set) = one level throughout.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fidelity_switch: Option<usize>,
}

impl EaParams {
    /// Evaluations per generation: the population, plus the fresh trials of its
    /// re-evaluated candidates.
    pub fn evaluations_per_generation(&self) -> usize {
        if self.reevaluate == 0 {
            self.population
        } else {
            self.population + self.reevaluate_top.clamp(1, self.population) * self.reevaluate
        }
    }
}

/// Default `reevaluate_top`.
pub const DEFAULT_REEVALUATE_TOP: usize = 5;

fn is_default_top(v: &usize) -> bool {
    *v == DEFAULT_REEVALUATE_TOP
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

/// Defaults of the optimiser keys (docs/optimisers.md).
pub const DEFAULT_PARENTS: usize = 20;
/// Default CMA-ES σ₀.
pub const DEFAULT_CMAES_SIGMA0: f64 = 0.5;
/// Default OpenAI-ES σ (Salimans et al. 2017).
pub const DEFAULT_ES_SIGMA: f64 = 0.02;
/// Default OpenAI-ES Adam learning rate (Salimans et al. 2017).
pub const DEFAULT_ES_LEARNING_RATE: f64 = 0.01;
/// Default OpenAI-ES L2 coefficient (Salimans et al. 2017).
pub const DEFAULT_ES_WEIGHT_DECAY: f64 = 0.005;

fn is_default_parents(v: &usize) -> bool {
    *v == DEFAULT_PARENTS
}
fn is_default_sigma0(v: &f64) -> bool {
    *v == DEFAULT_CMAES_SIGMA0
}
fn is_default_es_sigma(v: &f64) -> bool {
    *v == DEFAULT_ES_SIGMA
}
fn is_default_es_lr(v: &f64) -> bool {
    *v == DEFAULT_ES_LEARNING_RATE
}
fn is_default_es_decay(v: &f64) -> bool {
    *v == DEFAULT_ES_WEIGHT_DECAY
}

impl Default for EaParams {
    fn default() -> Self {
        EaParams {
            population: 100,
            generations: 100,
            init_range: 0.5,
            tournament_size: 2,
            elitism: 1,
            mutation_prob: 0.02,
            mutation_sd: 0.2,
            team_size: 1,
            algorithm: Algorithm::Ga,
            parents: DEFAULT_PARENTS,
            cmaes_sigma0: DEFAULT_CMAES_SIGMA0,
            cmaes_separable: false,
            cmaes_restarts: false,
            es_sigma: DEFAULT_ES_SIGMA,
            es_learning_rate: DEFAULT_ES_LEARNING_RATE,
            es_weight_decay: DEFAULT_ES_WEIGHT_DECAY,
            reevaluate: 0,
            reevaluate_top: DEFAULT_REEVALUATE_TOP,
            fidelity_switch: None,
        }
    }
}

/// A random initial population of genomes of length `len`.
pub fn initial_population(p: &EaParams, len: usize, rng: &mut impl Rng) -> Vec<Genome> {
    (0..p.population)
        .map(|_| uniform_genome(p.init_range, len, rng))
        .collect()
}

/// A genome of `len` genes drawn uniformly in ±`range`, gene by gene (the draws of
/// generation 0, of an ES's first mean and of `atta fidelity`'s random genomes).
pub fn uniform_genome(range: f64, len: usize, rng: &mut impl Rng) -> Genome {
    Genome((0..len).map(|_| rng.random_range(-range..=range)).collect())
}

/// Indices sorted by decreasing fitness, ties by increasing index.
pub fn ranking(fitness: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..fitness.len()).collect();
    idx.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
    idx
}

/// Tournament selection: the fittest of `k` distinct random individuals, ties at random.
pub fn tournament(fitness: &[f64], k: usize, rng: &mut impl Rng) -> usize {
    let k = k.clamp(1, fitness.len());
    let picks = index::sample(rng, fitness.len(), k).into_vec();
    let best = picks
        .iter()
        .map(|&i| fitness[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let tied: Vec<usize> = picks.into_iter().filter(|&i| fitness[i] == best).collect();
    if tied.len() == 1 {
        tied[0]
    } else {
        tied[rng.random_range(0..tied.len())]
    }
}

/// Adds N(0, sd) to each gene with probability `prob`; returns how many genes changed.
pub fn mutate(g: &mut Genome, prob: f64, sd: f64, rng: &mut impl Rng) -> usize {
    let normal = Normal::new(0.0, sd).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("sd 0"));
    let mut n = 0;
    for v in &mut g.0 {
        if rng.random_bool(prob) {
            *v += normal.sample(rng);
            n += 1;
        }
    }
    n
}

/// The next generation: the `elitism` best unchanged (first), then mutated tournament
/// winners.
pub fn breed(pop: &[Genome], fitness: &[f64], p: &EaParams, rng: &mut impl Rng) -> Vec<Genome> {
    assert_eq!(pop.len(), fitness.len());
    let mut next = Vec::with_capacity(p.population);
    for &i in ranking(fitness).iter().take(p.elitism) {
        next.push(pop[i].clone());
    }
    while next.len() < p.population {
        let w = tournament(fitness, p.tournament_size, rng);
        let mut child = pop[w].clone();
        mutate(&mut child, p.mutation_prob, p.mutation_sd, rng);
        next.push(child);
    }
    next
}

/// Summary of one generation's fitnesses.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GenerationStats {
    /// Generation index (0-based).
    pub generation: usize,
    /// Highest fitness.
    pub best: f64,
    /// Mean fitness.
    pub mean: f64,
    /// Median fitness (mean of the two middle values for even sizes).
    pub median: f64,
    /// Lowest fitness.
    pub worst: f64,
    /// Evaluations done in this generation.
    pub evaluations: usize,
}

impl GenerationStats {
    /// Statistics of `fitness` for generation `generation`.
    pub fn of(generation: usize, fitness: &[f64]) -> GenerationStats {
        let mut s = fitness.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n == 0 {
            f64::NAN
        } else if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        GenerationStats {
            generation,
            best: s.last().copied().unwrap_or(f64::NAN),
            mean: s.iter().sum::<f64>() / n.max(1) as f64,
            median,
            worst: s.first().copied().unwrap_or(f64::NAN),
            evaluations: n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn only_keys_away_from_their_defaults_are_written() {
        // The study's configuration files list the optional keys only when set, so a
        // default configuration reads as the documented one (and its bytes stay put).
        let keys = |p: &EaParams| -> Vec<String> {
            let v = serde_json::to_value(p).unwrap();
            let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            k.sort();
            k
        };
        let d = EaParams::default();
        let base = [
            "elitism",
            "generations",
            "init_range",
            "mutation_prob",
            "mutation_sd",
            "population",
            "tournament_size",
        ];
        assert_eq!(keys(&d), base);
        let set = EaParams {
            team_size: 2,
            algorithm: Algorithm::Cmaes,
            parents: DEFAULT_PARENTS + 1,
            cmaes_sigma0: 0.25,
            cmaes_separable: true,
            cmaes_restarts: true,
            es_sigma: 0.1,
            es_learning_rate: 0.1,
            es_weight_decay: 0.1,
            reevaluate: 2,
            reevaluate_top: DEFAULT_REEVALUATE_TOP + 1,
            fidelity_switch: Some(3),
            ..d
        };
        let extra = keys(&set).len() - base.len();
        assert_eq!(extra, 12, "{:?}", keys(&set));
    }

    #[test]
    fn generation_statistics_by_hand() {
        let odd = GenerationStats::of(4, &[3.0, 1.0, 2.0]);
        assert_eq!(
            (
                odd.generation,
                odd.best,
                odd.mean,
                odd.median,
                odd.worst,
                odd.evaluations
            ),
            (4, 3.0, 2.0, 2.0, 1.0, 3)
        );
        let even = GenerationStats::of(0, &[4.0, 1.0, 3.0, 2.0]);
        assert_eq!((even.median, even.mean), (2.5, 2.5));
        assert!(GenerationStats::of(0, &[]).median.is_nan());
    }

    /// FNV-1a over the bits of a population's genes.
    fn population_hash(pop: &[Genome]) -> u64 {
        pop.iter()
            .flat_map(|g| g.0.iter())
            .fold(0xcbf29ce484222325, |h, v| {
                v.to_bits()
                    .to_le_bytes()
                    .iter()
                    .fold(h, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x100000001b3))
            })
    }

    #[test]
    fn ten_generations_of_the_study_ea_keep_their_frozen_bits() {
        // The study's operators (uniform start, tournament, elitism, Gaussian mutation) on
        // a toy fitness, from a fixed seed: any change to what they draw or how moves the
        // hash. Re-bless only on purpose (put the printed value here; say so in the
        // commit).
        let p = EaParams {
            population: 12,
            elitism: 2,
            ..EaParams::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut pop = initial_population(&p, 5, &mut rng);
        for _ in 0..10 {
            let fitness: Vec<f64> = pop
                .iter()
                .map(|g| g.0.iter().sum::<f64>().round())
                .collect();
            pop = breed(&pop, &fitness, &p, &mut rng);
        }
        let h = population_hash(&pop);
        assert_eq!(h, FROZEN_EA_HASH, "the EA's hash is now {h:#018x}");
    }

    const FROZEN_EA_HASH: u64 = 0x965a_d083_3edf_68fb;

    #[test]
    fn evaluations_per_generation_count_the_re_evaluations() {
        let p = EaParams {
            population: 12,
            ..EaParams::default()
        };
        assert_eq!(p.evaluations_per_generation(), 12);
        // 3 fresh trials of the 5 best candidates on top of the population...
        let r = EaParams {
            reevaluate: 3,
            reevaluate_top: 5,
            ..p.clone()
        };
        assert_eq!(r.evaluations_per_generation(), 12 + 15);
        // ...at least one candidate, at most the whole population.
        let none = EaParams {
            reevaluate_top: 0,
            ..r.clone()
        };
        assert_eq!(none.evaluations_per_generation(), 12 + 3);
        let all = EaParams {
            reevaluate_top: 40,
            ..r
        };
        assert_eq!(all.evaluations_per_generation(), 12 + 36);
    }

    #[test]
    fn tournament_of_two_picks_the_better_of_the_two() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        // With two individuals, every tournament sees both and must pick the better.
        for _ in 0..100 {
            assert_eq!(tournament(&[1.0, 3.0], 2, &mut rng), 1);
        }
        // In a larger population the winner is never the worst, and selection pressure
        // shows: P(pick best of 4) = 1 − (3/4 · 2/3) = 1/2 for distinct pairs.
        let f = [0.0, 1.0, 2.0, 3.0];
        let mut wins = [0usize; 4];
        for _ in 0..20_000 {
            wins[tournament(&f, 2, &mut rng)] += 1;
        }
        assert_eq!(wins[0], 0);
        assert!((wins[3] as f64 / 20_000.0 - 0.5).abs() < 0.02, "{wins:?}");
    }

    #[test]
    fn tournament_ties_are_broken_at_random() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut wins = [0usize; 2];
        for _ in 0..10_000 {
            wins[tournament(&[2.0, 2.0], 2, &mut rng)] += 1;
        }
        assert!((wins[0] as f64 / 10_000.0 - 0.5).abs() < 0.03, "{wins:?}");
    }

    #[test]
    fn elitism_keeps_the_best_unchanged_in_first_place() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let p = EaParams {
            population: 10,
            mutation_prob: 1.0,
            ..EaParams::default()
        };
        let pop = initial_population(&p, 194, &mut rng);
        let fit: Vec<f64> = (0..10).map(|i| ((i * 7) % 10) as f64).collect();
        let best = ranking(&fit)[0];
        let next = breed(&pop, &fit, &p, &mut rng);
        assert_eq!(next.len(), 10);
        assert_eq!(next[0], pop[best]);
        // With mutation probability 1, nobody else is an exact copy of a parent.
        for child in &next[1..] {
            assert!(pop.iter().all(|g| g != child));
        }
    }

    #[test]
    fn mutation_rate_is_two_percent() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut g = Genome(vec![0.0; 100_000]);
        let n = mutate(&mut g, 0.02, 0.2, &mut rng);
        assert!(
            (n as f64 / 100_000.0 - 0.02).abs() < 0.002,
            "rate {}",
            n as f64 / 1e5
        );
        let changed: Vec<f64> = g.0.iter().copied().filter(|v| *v != 0.0).collect();
        assert_eq!(changed.len(), n);
        let sd = (changed.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        assert!((sd - 0.2).abs() < 0.01, "sd {sd}");
    }

    #[test]
    fn initial_genes_are_uniform_in_range() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let p = EaParams::default();
        let pop = initial_population(&p, 194, &mut rng);
        assert_eq!(pop.len(), 100);
        let all: Vec<f64> = pop.iter().flat_map(|g| g.0.iter().copied()).collect();
        assert!(all.iter().all(|v| (-0.5..=0.5).contains(v)));
        let mean = all.iter().sum::<f64>() / all.len() as f64;
        let var = all.iter().map(|v| v * v).sum::<f64>() / all.len() as f64;
        assert!(mean.abs() < 0.01 && (var - 1.0 / 12.0).abs() < 0.003);
    }

    #[test]
    fn stats_of_a_generation() {
        let s = GenerationStats::of(3, &[4.0, 1.0, 3.0, 2.0]);
        assert_eq!(
            (s.best, s.mean, s.median, s.worst, s.evaluations),
            (4.0, 2.5, 2.5, 1.0, 4)
        );
    }
}
