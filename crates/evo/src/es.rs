//! OpenAI-ES (Salimans et al. 2017, "Evolution Strategies as a Scalable Alternative to
//! Reinforcement Learning"), for `evolution.algorithm = "openai-es"` (docs/optimisers.md).
//!
//! A search distribution N(θ, σ²I) with fixed σ. Each generation samples λ/2 directions
//! ε ~ N(0, I) and evaluates the antithetic pairs θ + σε, θ − σε (in that order, pair by
//! pair). Fitness shaping: centred ranks in [−0.5, 0.5] (rank / (λ − 1) − 0.5, ties
//! sharing their mean rank, so a pair whose two members tie contributes nothing). The
//! gradient estimate g = Σ_pairs (s⁺ − s⁻) ε / λ − ℓ₂ θ (as the reference code: the
//! factor 1/σ folded into the learning rate, L2 weight decay ℓ₂) drives an Adam ascent
//! step (β₁ = 0.9, β₂ = 0.999, ε = 1e-8).
//!
//! A pure function of the state, the fitnesses and the caller's RNG (no clock, no IO).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Adam's constants.
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const ADAM_EPS: f64 = 1e-8;

/// The parameters of OpenAI-ES.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsParams {
    /// Samples per generation λ (even).
    pub lambda: usize,
    /// Noise standard deviation σ.
    pub sigma: f64,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// L2 weight-decay coefficient.
    pub weight_decay: f64,
}

/// The dynamic state: what a checkpoint holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EsState {
    /// The centre θ.
    pub theta: Vec<f64>,
    /// Adam's first moment.
    pub m: Vec<f64>,
    /// Adam's second moment.
    pub v: Vec<f64>,
    /// Adam steps done.
    pub steps: u64,
}

/// Centred ranks in [−0.5, 0.5]: rank 0 for the lowest fitness, tied values share their
/// mean rank.
pub fn centred_ranks(fitness: &[f64]) -> Vec<f64> {
    let n = fitness.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| fitness[a].total_cmp(&fitness[b]).then(a.cmp(&b)));
    let mut ranks = vec![0.0; n];
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && fitness[idx[j + 1]] == fitness[idx[i]] {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0;
        for &k in &idx[i..=j] {
            ranks[k] = r / (n - 1) as f64 - 0.5;
        }
        i = j + 1;
    }
    ranks
}

impl EsState {
    /// The start at `theta`.
    pub fn new(theta: Vec<f64>) -> EsState {
        let n = theta.len();
        EsState {
            theta,
            m: vec![0.0; n],
            v: vec![0.0; n],
            steps: 0,
        }
    }

    /// Whether the state has `n` genes (for states read from files).
    pub fn fits(&self, n: usize) -> bool {
        self.theta.len() == n && self.m.len() == n && self.v.len() == n
    }

    /// The antithetic samples θ + σε, θ − σε, pair by pair (λ/2 directions from `rng`).
    pub fn ask(&self, p: &EsParams, rng: &mut impl Rng) -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(p.lambda);
        for _ in 0..p.lambda / 2 {
            let eps: Vec<f64> = self
                .theta
                .iter()
                .map(|_| StandardNormal.sample(rng))
                .collect();
            out.push(
                self.theta
                    .iter()
                    .zip(&eps)
                    .map(|(t, e)| t + p.sigma * e)
                    .collect(),
            );
            out.push(
                self.theta
                    .iter()
                    .zip(&eps)
                    .map(|(t, e)| t - p.sigma * e)
                    .collect(),
            );
        }
        out
    }

    /// The Adam step from the evaluated samples (in [`EsState::ask`]'s order) and their
    /// fitnesses (maximised). Each direction is recovered from its pair as
    /// (x⁺ − x⁻)/(2σ).
    ///
    /// # Panics
    /// If `x` and `fitness` do not hold λ entries of the state's length.
    pub fn tell(&mut self, p: &EsParams, x: &[&[f64]], fitness: &[f64]) {
        let n = self.theta.len();
        assert!(x.len() == p.lambda && fitness.len() == p.lambda && p.lambda.is_multiple_of(2));
        let shaped = centred_ranks(fitness);
        let mut g = vec![0.0; n];
        for k in 0..p.lambda / 2 {
            let (plus, minus) = (x[2 * k], x[2 * k + 1]);
            let w = shaped[2 * k] - shaped[2 * k + 1];
            if w == 0.0 {
                continue;
            }
            for ((gi, a), b) in g.iter_mut().zip(plus).zip(minus) {
                *gi += w * ((a - b) / (2.0 * p.sigma));
            }
        }
        self.steps += 1;
        let t = self.steps as f64;
        let a = p.learning_rate * (1.0 - BETA2.powf(t)).sqrt() / (1.0 - BETA1.powf(t));
        for (((gi, theta), m), v) in g
            .iter()
            .zip(self.theta.iter_mut())
            .zip(self.m.iter_mut())
            .zip(self.v.iter_mut())
        {
            let gi = gi / p.lambda as f64 - p.weight_decay * *theta;
            *m = BETA1 * *m + (1.0 - BETA1) * gi;
            *v = BETA2 * *v + (1.0 - BETA2) * gi * gi;
            *theta += a * *m / (v.sqrt() + ADAM_EPS);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centred_ranks_by_hand() {
        assert_eq!(centred_ranks(&[3.0, 1.0, 2.0]), vec![0.5, -0.5, 0.0]);
        // Ties share the mean rank: ranks 0, 1.5, 1.5, 3 of 3.
        assert_eq!(
            centred_ranks(&[0.0, 5.0, 5.0, 7.0]),
            vec![-0.5, 0.0, 0.0, 0.5]
        );
        assert_eq!(centred_ranks(&[2.0, 2.0]), vec![0.0, 0.0]);
    }

    #[test]
    fn one_step_by_hand() {
        // θ = (0, 0), σ = 0.5, one pair: x⁺ = (0.5, −0.5), x⁻ = (−0.5, 0.5), f⁺ > f⁻.
        // Ranks +0.5, −0.5 → w = 1, ε = (1, −1), g = (1, −1)/2 (λ = 2), no weight decay.
        // Adam's first step moves each gene by lr · sign(g) (up to ε): (+lr, −lr).
        let p = EsParams {
            lambda: 2,
            sigma: 0.5,
            learning_rate: 0.01,
            weight_decay: 0.0,
        };
        let mut s = EsState::new(vec![0.0, 0.0]);
        let x = [vec![0.5, -0.5], vec![-0.5, 0.5]];
        s.tell(&p, &[&x[0], &x[1]], &[1.0, 0.0]);
        assert!((s.theta[0] - 0.01).abs() < 1e-8 && (s.theta[1] + 0.01).abs() < 1e-8);
        assert_eq!(s.steps, 1);
        // A tied pair does not move θ (only weight decay would).
        let mut t = EsState::new(vec![0.0, 0.0]);
        t.tell(&p, &[&x[0], &x[1]], &[1.0, 1.0]);
        assert_eq!(t.theta, vec![0.0, 0.0]);
    }
}
