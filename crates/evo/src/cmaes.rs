//! CMA-ES (Hansen 2016, "The CMA Evolution Strategy: A Tutorial") and its separable
//! variant sep-CMA-ES (Ros & Hansen 2008), as an ask/tell pair over a plain,
//! serialisable state, for `evolution.algorithm = "cmaes"` (docs/optimisers.md).
//!
//! The update is that of Hansen's reference implementation `purecma` (shipped with pycma,
//! `cma.purecma`), term for term: log-linear positive recombination weights over the best
//! μ = ⌊λ/2⌋ samples; cumulation constants cc = (4 + μeff/n)/(n + 4 + 2μeff/n),
//! cσ = (μeff + 2)/(n + μeff + 5); learning rates c1 = 2/((n + 1.3)² + μeff),
//! cμ = min(1 − c1, 2(μeff − 2 + 1/μeff)/((n + 2)² + μeff)); damping
//! dσ = 2μeff/λ + 0.3 + cσ; the stall of the rank-one path (h_σ) with its variance
//! correction; and the step-size rule σ ← σ·exp(min(1, (cσ/dσ)(‖pσ‖²/n − 1)/2)). Two
//! differences, neither of which changes an update: the eigendecomposition is redone after
//! every update (purecma postpones it for speed), and fitness is maximised (the ranking
//! is by decreasing fitness, ties by index). sep-CMA-ES keeps only the diagonal of C and
//! scales c1 and cμ by (n + 2)/3 (cμ capped at 1 − c1), so for n = 1 the two coincide.
//!
//! Restarts (`evolution.cmaes_restarts`, off by default): after each update
//! [`CmaState::stagnation`] checks Hansen's termination criteria ([`Criterion`]: TolX,
//! TolFun, TolHistFun, ConditionCov, NoEffectAxis, NoEffectCoord, with the values of
//! the IPOP/BIPOP papers) and [`CmaState::restart`] starts a new distribution with the
//! same λ: a new mean, σ₀, C = I, paths 0, update counter 0. The bookkeeping the criteria
//! need ([`Restarts`]: the generation bests of the current distribution, the restart
//! count) is part of the state; a state without restarts serialises as before.
//!
//! Everything is a pure function of the state, the fitnesses and the caller's RNG: no
//! clock, no global state, no threads, no IO. The eigendecomposition is a cache rebuilt
//! from C when needed (it is not serialised), so a state read back from a checkpoint
//! samples the same bits.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::ea::ranking;
use crate::eigen::symmetric_eigen;

/// The strategy parameters of CMA-ES for a dimension and a population size (the
/// defaults of the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct CmaParams {
    /// Dimension n.
    pub n: usize,
    /// Samples per generation λ.
    pub lambda: usize,
    /// Parents μ = ⌊λ/2⌋.
    pub mu: usize,
    /// Recombination weights of the μ best (positive, summing to 1).
    pub weights: Vec<f64>,
    /// Variance-effective selection mass μeff = 1/Σw².
    pub mueff: f64,
    /// Cumulation constant of the rank-one path.
    pub cc: f64,
    /// Cumulation constant of the step-size path.
    pub cs: f64,
    /// Rank-one learning rate.
    pub c1: f64,
    /// Rank-μ learning rate.
    pub cmu: f64,
    /// Step-size damping.
    pub damps: f64,
    /// sep-CMA-ES (diagonal covariance).
    pub separable: bool,
}

impl CmaParams {
    /// The default strategy parameters for dimension `n` ≥ 1 and `lambda` ≥ 2 samples.
    pub fn new(n: usize, lambda: usize, separable: bool) -> CmaParams {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| (lambda as f64 / 2.0 + 0.5).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff =
            weights.iter().sum::<f64>().powi(2) / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let mut c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let mut cmu =
            (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        if separable {
            let scale = (nf + 2.0) / 3.0;
            c1 *= scale;
            cmu = (1.0 - c1).min(cmu * scale);
        }
        let damps = 2.0 * mueff / lambda as f64 + 0.3 + cs;
        CmaParams {
            n,
            lambda,
            mu,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            separable,
        }
    }
}

/// The dynamic state of CMA-ES: what a checkpoint holds.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmaState {
    /// Distribution mean m.
    pub mean: Vec<f64>,
    /// Step size σ.
    pub sigma: f64,
    /// Covariance C: row-major `n × n`, or its diagonal (`n` values) for sep-CMA-ES.
    pub cov: Vec<f64>,
    /// Evolution path of C.
    pub pc: Vec<f64>,
    /// Evolution path of σ.
    pub ps: Vec<f64>,
    /// Updates done so far (since the last restart).
    pub updates: u64,
    /// With `evolution.cmaes_restarts`: what the restart criteria need and the restarts
    /// so far; `None` (not written) without restarts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restarts: Option<Restarts>,
    /// Cache: eigenvectors B (row-major, columns are vectors) and the square roots of the
    /// eigenvalues D of C, rebuilt from `cov` when missing.
    #[serde(skip)]
    eigen: Option<(Vec<f64>, Vec<f64>)>,
}

impl PartialEq for CmaState {
    fn eq(&self, o: &Self) -> bool {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        bits(&self.mean) == bits(&o.mean)
            && self.sigma.to_bits() == o.sigma.to_bits()
            && bits(&self.cov) == bits(&o.cov)
            && bits(&self.pc) == bits(&o.pc)
            && bits(&self.ps) == bits(&o.ps)
            && self.updates == o.updates
            && self.restarts == o.restarts
    }
}

/// Why a distribution is restarted: Hansen's termination criteria (Auger & Hansen 2005,
/// Hansen 2009; pycma's names), checked in this order after each update, the first that
/// holds being recorded. `H` = 10 + ⌈30n/λ⌉ generations; "range" = max − min; fitness is
/// maximised, and the criteria are symmetric in its sign.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Criterion {
    /// σ·|p_c,i| < 10⁻¹²·σ₀ and σ·√C_ii < 10⁻¹²·σ₀ for every coordinate i: the
    /// distribution has collapsed to a point.
    TolX,
    /// At least 10 generations of this distribution, and the range of the generation
    /// bests of its last ≤ H generations together with every fitness of the current
    /// generation is < 10⁻¹²: the whole generation scores what the bests scored (with an
    /// integer fitness: the same count, e.g. every sample 0).
    TolFun,
    /// At least H generations of this distribution, and the range of the bests of the last
    /// H generations is < 10⁻¹²: the best did not change.
    TolHistFun,
    /// The condition number of C (largest / smallest eigenvalue) is > 10¹⁴.
    ConditionCov,
    /// Adding 0.2σ√C_ii to coordinate i leaves m_i unchanged (floating point), for
    /// some i.
    NoEffectCoord,
    /// Adding 0.1σ√e_k b_k (eigenvalue e_k and unit eigenvector b_k of C; axis
    /// k = updates mod n, one axis per generation, cycling) leaves the mean unchanged in
    /// every coordinate.
    NoEffectAxis,
}

impl Criterion {
    /// The name used in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::TolX => "tolx",
            Criterion::TolFun => "tolfun",
            Criterion::TolHistFun => "tolhistfun",
            Criterion::ConditionCov => "conditioncov",
            Criterion::NoEffectCoord => "noeffectcoord",
            Criterion::NoEffectAxis => "noeffectaxis",
        }
    }
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// TolX, relative to σ₀.
pub const TOL_X: f64 = 1e-12;
/// TolFun and TolHistFun (absolute, in fitness units).
pub const TOL_FUN: f64 = 1e-12;
/// Generations a distribution runs before TolFun is checked.
pub const TOL_FUN_MIN_GENERATIONS: usize = 10;
/// ConditionCov's bound on the condition number of C.
pub const CONDITION_COV: f64 = 1e14;

/// The history window H = 10 + ⌈30n/λ⌉ of TolFun and TolHistFun.
pub fn history_len(p: &CmaParams) -> usize {
    10 + (30 * p.n).div_ceil(p.lambda)
}

/// A restart: the criterion that fired and the first generation sampled by the new
/// distribution (generations counted from 0 over the whole run).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restart {
    /// The first generation of the new distribution.
    pub generation: u64,
    /// Why.
    pub criterion: Criterion,
}

/// The restart bookkeeping of a state with `evolution.cmaes_restarts`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restarts {
    /// Restarts so far.
    pub count: u64,
    /// The last restart (none yet: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last: Option<Restart>,
    /// Generations told over the whole run (every distribution).
    pub generations: u64,
    /// The best fitness of each of the last ≤ H generations of the current distribution,
    /// oldest first.
    pub best: Vec<f64>,
}

fn range(v: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    hi - lo
}

/// Smallest eigenvalue of C used in sampling and in C^{-1/2} (rounding can make a
/// nearly singular C slightly indefinite; the state's C itself is never changed).
const MIN_EIGENVALUE: f64 = 1e-300;

impl CmaState {
    /// The start: mean `mean`, step size `sigma`, C = I, paths zero.
    pub fn new(mean: Vec<f64>, sigma: f64, separable: bool) -> CmaState {
        let n = mean.len();
        let cov = if separable {
            vec![1.0; n]
        } else {
            let mut c = vec![0.0; n * n];
            for i in 0..n {
                c[i * n + i] = 1.0;
            }
            c
        };
        CmaState {
            mean,
            sigma,
            cov,
            pc: vec![0.0; n],
            ps: vec![0.0; n],
            updates: 0,
            restarts: None,
            eigen: None,
        }
    }

    /// Whether the state fits `p` (sizes), for states read from files.
    pub fn fits(&self, p: &CmaParams) -> bool {
        let n = p.n;
        let cov = if p.separable { n } else { n * n };
        self.mean.len() == n
            && self.pc.len() == n
            && self.ps.len() == n
            && self.cov.len() == cov
            && self
                .restarts
                .as_ref()
                .is_none_or(|r| r.best.len() <= history_len(p))
    }

    /// A state with restarts on (no restart yet).
    pub fn with_restarts(mut self) -> CmaState {
        self.restarts = Some(Restarts::default());
        self
    }

    /// With restarts on, after [`CmaState::tell`] of a generation with these `fitness`
    /// values: records the generation's best and returns the first [`Criterion`] that
    /// holds (`sigma0`: the σ₀ of TolX). Without restarts: `None`, nothing recorded.
    pub fn stagnation(&mut self, p: &CmaParams, sigma0: f64, fitness: &[f64]) -> Option<Criterion> {
        let h = history_len(p);
        let r = self.restarts.as_mut()?;
        r.generations += 1;
        r.best
            .push(fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        if r.best.len() > h {
            r.best.remove(0);
        }
        let bests = r.best.len();
        let flat_bests = range(r.best.iter().copied()) < TOL_FUN;
        let flat_all = range(r.best.iter().chain(fitness).copied()) < TOL_FUN;
        // The eigendecomposition of the updated C (the next `ask` samples with it).
        self.eigen(p);
        let (b, d) = self.eigen.as_ref().expect("built by eigen");
        let n = p.n;
        let cov = &self.cov;
        let diag = |i: usize| if p.separable { cov[i] } else { cov[i * n + i] };
        let (sigma, tolx) = (self.sigma, TOL_X * sigma0);
        if (0..n).all(|i| sigma * self.pc[i].abs() < tolx && sigma * diag(i).sqrt() < tolx) {
            return Some(Criterion::TolX);
        }
        if bests >= TOL_FUN_MIN_GENERATIONS && flat_all {
            return Some(Criterion::TolFun);
        }
        if bests >= h && flat_bests {
            return Some(Criterion::TolHistFun);
        }
        let (dmin, dmax) = d
            .iter()
            .fold((f64::INFINITY, 0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        if (dmax / dmin).powi(2) > CONDITION_COV {
            return Some(Criterion::ConditionCov);
        }
        let mean = &self.mean;
        let coord = |i: usize| mean[i] + 0.2 * sigma * diag(i).sqrt() == mean[i];
        if (0..n).any(coord) {
            return Some(Criterion::NoEffectCoord);
        }
        let axis = (self.updates % n as u64) as usize;
        let step = 0.1 * sigma * d[axis];
        let component = |j: usize| match (p.separable, j == axis) {
            (true, true) => 1.0,
            (true, false) => 0.0,
            (false, _) => b[j * n + axis],
        };
        if (0..n).all(|j| mean[j] + step * component(j) == mean[j]) {
            return Some(Criterion::NoEffectAxis);
        }
        None
    }

    /// Restarts the distribution after `criterion` fired: mean `mean`, step size
    /// `sigma0`, C = I, paths 0, update counter 0, the generation bests cleared; the
    /// restart is counted and recorded (the next generation is the new distribution's
    /// first). A state without restarts is not changed.
    pub fn restart(&mut self, p: &CmaParams, mean: Vec<f64>, sigma0: f64, criterion: Criterion) {
        let Some(mut r) = self.restarts.take() else {
            return;
        };
        r.count += 1;
        r.last = Some(Restart {
            generation: r.generations,
            criterion,
        });
        r.best.clear();
        *self = CmaState::new(mean, sigma0, p.separable);
        self.restarts = Some(r);
    }

    fn eigen(&mut self, p: &CmaParams) -> &(Vec<f64>, Vec<f64>) {
        if self.eigen.is_none() {
            let n = p.n;
            let (b, ev) = if p.separable {
                (Vec::new(), self.cov.clone())
            } else {
                let e = symmetric_eigen(&self.cov, n);
                (e.vectors, e.values)
            };
            let d = ev.iter().map(|&v| v.max(MIN_EIGENVALUE).sqrt()).collect();
            self.eigen = Some((b, d));
        }
        self.eigen.as_ref().expect("just built")
    }

    /// λ samples m + σ B D z, z ~ N(0, I), drawn from `rng` sample by sample, coordinate
    /// by coordinate.
    pub fn ask(&mut self, p: &CmaParams, rng: &mut impl Rng) -> Vec<Vec<f64>> {
        let n = p.n;
        let sigma = self.sigma;
        self.eigen(p);
        let (b, d) = self.eigen.as_ref().expect("built by eigen");
        let mean = &self.mean;
        (0..p.lambda)
            .map(|_| {
                let z: Vec<f64> = d
                    .iter()
                    .map(|&di| {
                        let z: f64 = StandardNormal.sample(rng);
                        sigma * di * z
                    })
                    .collect();
                if p.separable {
                    mean.iter().zip(&z).map(|(m, y)| m + y).collect()
                } else {
                    (0..n)
                        .map(|i| {
                            let row = &b[i * n..(i + 1) * n];
                            mean[i] + row.iter().zip(&z).map(|(bij, zj)| bij * zj).sum::<f64>()
                        })
                        .collect()
                }
            })
            .collect()
    }

    /// C^{-1/2} y = B D⁻¹ Bᵀ y.
    fn invsqrt_times(&mut self, p: &CmaParams, y: &[f64]) -> Vec<f64> {
        let n = p.n;
        let (b, d) = self.eigen(p);
        if p.separable {
            return y.iter().zip(d).map(|(yi, di)| yi / di).collect();
        }
        let t: Vec<f64> = (0..n)
            .map(|k| (0..n).map(|i| b[i * n + k] * y[i]).sum::<f64>() / d[k])
            .collect();
        (0..n)
            .map(|i| {
                b[i * n..(i + 1) * n]
                    .iter()
                    .zip(&t)
                    .map(|(bik, tk)| bik * tk)
                    .sum()
            })
            .collect()
    }

    /// The update from the samples `x` (any order) and their fitnesses (maximised).
    ///
    /// # Panics
    /// If `x` and `fitness` do not hold λ entries of length n.
    pub fn tell(&mut self, p: &CmaParams, x: &[&[f64]], fitness: &[f64]) {
        let n = p.n;
        let nf = n as f64;
        assert!(x.len() == p.lambda && fitness.len() == p.lambda);
        assert!(x.iter().all(|xi| xi.len() == n));
        self.updates += 1;
        let order = ranking(fitness);
        let best: Vec<&[f64]> = order.iter().take(p.mu).map(|&k| x[k]).collect();
        let xold = self.mean.clone();
        let mean: Vec<f64> = (0..n)
            .map(|i| best.iter().zip(&p.weights).map(|(xk, w)| xk[i] * w).sum())
            .collect();
        let y: Vec<f64> = mean.iter().zip(&xold).map(|(a, b)| a - b).collect();
        let z = self.invsqrt_times(p, &y);
        let csn = (p.cs * (2.0 - p.cs) * p.mueff).sqrt() / self.sigma;
        for (ps, zi) in self.ps.iter_mut().zip(&z) {
            *ps = (1.0 - p.cs) * *ps + csn * zi;
        }
        let ccn = (p.cc * (2.0 - p.cc) * p.mueff).sqrt() / self.sigma;
        let ps2: f64 = self.ps.iter().map(|v| v * v).sum();
        let hsig = ps2 / nf / (1.0 - (1.0 - p.cs).powf(2.0 * self.updates as f64))
            < 2.0 + 4.0 / (nf + 1.0);
        let h = if hsig { 1.0 } else { 0.0 };
        for (pc, yi) in self.pc.iter_mut().zip(&y) {
            *pc = (1.0 - p.cc) * *pc + ccn * h * yi;
        }
        let c1a = p.c1 * (1.0 - (1.0 - h * h) * p.cc * (2.0 - p.cc));
        let wsum: f64 = p.weights.iter().sum();
        let keep = 1.0 - c1a - p.cmu * wsum;
        let dx: Vec<Vec<f64>> = best
            .iter()
            .map(|xk| xk.iter().zip(&xold).map(|(a, b)| a - b).collect())
            .collect();
        let rank_mu: Vec<f64> = p
            .weights
            .iter()
            .map(|w| w * p.cmu / (self.sigma * self.sigma))
            .collect();
        if p.separable {
            for i in 0..n {
                let mut c = self.cov[i] * keep + p.c1 * self.pc[i] * self.pc[i];
                for (d, f) in dx.iter().zip(&rank_mu) {
                    c += f * d[i] * d[i];
                }
                self.cov[i] = c;
            }
        } else {
            for i in 0..n {
                for j in 0..=i {
                    let mut c = self.cov[i * n + j] * keep + p.c1 * self.pc[i] * self.pc[j];
                    for (d, f) in dx.iter().zip(&rank_mu) {
                        c += f * d[i] * d[j];
                    }
                    self.cov[i * n + j] = c;
                    self.cov[j * n + i] = c;
                }
            }
        }
        self.sigma *= (1f64).min(p.cs / p.damps * (ps2 / nf - 1.0) / 2.0).exp();
        self.mean = mean;
        self.eigen = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_parameters_are_hansens() {
        // n = 10, λ = 10 (pycma's 4 + ⌊3 ln 10⌋): μ = 5. Reference values from pycma 4.5.0:
        //   from cma.more_algorithms.purecma import CMAESParameters
        //   p = CMAESParameters(10, 10); print(p.mueff, p.cc, p.cs, p.c1, p.cmu, p.damps)
        let p = CmaParams::new(10, 10, false);
        assert_eq!(p.mu, 5);
        assert!((p.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
        for (got, want) in [
            (p.mueff, 3.1672992814107035),
            (p.cc, 0.29499038303562225),
            (p.cs, 0.2844285879463675),
            (p.c1, 0.015283824524751714),
            (p.cmu, 0.02015428276120839),
            (p.damps, 1.2178884442285083),
        ] {
            assert!((got - want).abs() < 1e-14 * want, "{got} vs {want}");
        }
        // sep-CMA-ES: learning rates × (n + 2)/3 = 4.
        let s = CmaParams::new(10, 10, true);
        assert!((s.c1 - 4.0 * p.c1).abs() < 1e-15 && (s.cmu - 4.0 * p.cmu).abs() < 1e-15);
    }

    /// One update from a given state and given samples, against purecma (pycma 4.5.0) on
    /// the same numbers. The reference values were computed once with:
    ///
    /// ```python
    /// import math
    /// from cma.more_algorithms.purecma import CMAES
    /// def case(n, lam, ps_scale, counteval):
    ///     es = CMAES([0.0]*n, 1.0, popsize=lam)
    ///     es.xmean = [math.sin(i + 1.0) for i in range(n)]
    ///     es.sigma = 0.3
    ///     for i in range(n):
    ///         for j in range(n):
    ///             es.C[i][j] = (1.0 if i == j else 0.0) + 0.2 * math.cos(i + j) / (1 + abs(i - j))
    ///     es.pc = [0.1 * math.cos(2.0 * i) for i in range(n)]
    ///     es.ps = [ps_scale * math.sin(3.0 * i + 0.5) for i in range(n)]
    ///     es.counteval = counteval
    ///     es.C.updated_eval = -10**9
    ///     es.C.update_eigensystem(0, 0)
    ///     arx = [[es.xmean[i] + 0.3 * math.sin(7.0 * k + 3.0 * i + 1.0) for i in range(n)]
    ///            for k in range(lam)]
    ///     f = [math.cos(5.0 * k) + 0.01 * k for k in range(lam)]
    ///     es.tell(arx, f)  # minimised: atta maximises -f
    ///     print(es.xmean, es.sigma, es.pc, es.ps, es.C)
    /// case(4, 8, 0.5, 16)   # h_sigma = 1
    /// case(4, 8, 10.0, 0)   # h_sigma = 0 (a long step-size path on the first update)
    /// ```
    #[test]
    fn one_update_equals_purecma() {
        struct Want {
            ps_scale: f64,
            updates: u64,
            mean: [f64; 4],
            sigma: f64,
            pc: [f64; 4],
            ps: [f64; 4],
            cov: [f64; 16],
        }
        let cases = [
            Want {
                ps_scale: 0.5,
                updates: 2,
                mean: [
                    0.8447633012837434,
                    0.9134255084287338,
                    0.1296541519592683,
                    -0.7382283538975936,
                ],
                sigma: 0.25926523211649216,
                pc: [
                    0.06532542619825484,
                    -0.0015915068940905337,
                    -0.08605467204112927,
                    0.1344694106249398,
                ],
                ps: [
                    0.15803484594009684,
                    -0.08895613390849433,
                    0.012170065988600785,
                    0.051514487993705546,
                ],
                cov: [
                    1.0703400584869163,
                    0.03623763514072754,
                    -0.011592017658502238,
                    -0.057989564092725106,
                    0.03623763514072754,
                    0.8245599794231365,
                    -0.10431321346205287,
                    -0.019522333553647346,
                    -0.011592017658502238,
                    -0.10431321346205287,
                    0.7887728011641664,
                    0.0015010689608080936,
                    -0.0579895640927251,
                    -0.019522333553647346,
                    0.0015010689608080936,
                    1.0808772418246095,
                ],
            },
            Want {
                ps_scale: 10.0,
                updates: 0,
                mean: [
                    0.8447633012837434,
                    0.9134255084287338,
                    0.1296541519592683,
                    -0.7382283538975936,
                ],
                sigma: 0.4423939334636421,
                pc: [
                    0.05,
                    -0.02080734182735712,
                    -0.032682181043180596,
                    0.0480085143325183,
                ],
                ps: [
                    2.906423366073109,
                    -2.09988070593734,
                    1.245382020931627,
                    -0.37930210420057403,
                ],
                cov: [
                    1.128875565482903,
                    0.038817370628043364,
                    -0.012688126798001086,
                    -0.060824905308044006,
                    0.038817370628043364,
                    0.8693957160277244,
                    -0.10911646762057946,
                    -0.021703298467999108,
                    -0.012688126798001086,
                    -0.10911646762057946,
                    0.8308459463814732,
                    0.003539334176584084,
                    -0.060824905308044006,
                    -0.021703298467999108,
                    0.003539334176584084,
                    1.1381104266182334,
                ],
            },
        ];
        let (n, lambda) = (4usize, 8usize);
        let p = CmaParams::new(n, lambda, false);
        for w in cases {
            let mut s = CmaState::new((0..n).map(|i| (i as f64 + 1.0).sin()).collect(), 0.3, false);
            for i in 0..n {
                for j in 0..n {
                    let d = if i == j { 1.0 } else { 0.0 };
                    s.cov[i * n + j] =
                        d + 0.2 * ((i + j) as f64).cos() / (1.0 + (i as f64 - j as f64).abs());
                }
            }
            s.pc = (0..n).map(|i| 0.1 * (2.0 * i as f64).cos()).collect();
            s.ps = (0..n)
                .map(|i| w.ps_scale * (3.0 * i as f64 + 0.5).sin())
                .collect();
            s.updates = w.updates;
            let x: Vec<Vec<f64>> = (0..lambda)
                .map(|k| {
                    (0..n)
                        .map(|i| s.mean[i] + 0.3 * (7.0 * k as f64 + 3.0 * i as f64 + 1.0).sin())
                        .collect()
                })
                .collect();
            let fitness: Vec<f64> = (0..lambda)
                .map(|k| -((5.0 * k as f64).cos() + 0.01 * k as f64))
                .collect();
            let refs: Vec<&[f64]> = x.iter().map(Vec::as_slice).collect();
            s.tell(&p, &refs, &fitness);
            let close = |a: &[f64], b: &[f64], what: &str| {
                for (x, y) in a.iter().zip(b) {
                    assert!(
                        (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                        "{what}: {a:?} vs {b:?}"
                    );
                }
            };
            close(&s.mean, &w.mean, "mean");
            close(&[s.sigma], &[w.sigma], "sigma");
            close(&s.pc, &w.pc, "pc");
            close(&s.ps, &w.ps, "ps");
            close(&s.cov, &w.cov, "C");
            assert_eq!(s.updates, w.updates + 1);
        }
    }

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }
    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }
    #[test]
    fn one_dimension_sep_equals_full() {
        use rand::SeedableRng;
        let (pf, ps) = (CmaParams::new(1, 6, false), CmaParams::new(1, 6, true));
        assert_eq!((pf.c1, pf.cmu), (ps.c1, ps.cmu));
        let mut full = CmaState::new(vec![3.0], 0.7, false);
        let mut sep = CmaState::new(vec![3.0], 0.7, true);
        let mut r1 = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut r2 = r1.clone();
        for _ in 0..30 {
            let (a, b) = (full.ask(&pf, &mut r1), sep.ask(&ps, &mut r2));
            assert_eq!(a, b);
            let fit: Vec<f64> = a.iter().map(|x| -sphere(x)).collect();
            let refs: Vec<&[f64]> = a.iter().map(Vec::as_slice).collect();
            full.tell(&pf, &refs, &fit);
            sep.tell(&ps, &refs, &fit);
        }
        assert_eq!(full, sep);
    }

    #[test]
    fn a_state_read_back_samples_the_same_bits() {
        use rand::SeedableRng;
        let p = CmaParams::new(6, 8, false);
        let mut s = CmaState::new(vec![0.5; 6], 0.4, false);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..5 {
            let x = s.ask(&p, &mut rng);
            let fit: Vec<f64> = x.iter().map(|x| -rosenbrock(x)).collect();
            let refs: Vec<&[f64]> = x.iter().map(Vec::as_slice).collect();
            s.tell(&p, &refs, &fit);
        }
        let text = serde_json::to_string(&s).unwrap();
        let mut back: CmaState = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        let mut r2 = rng.clone();
        assert_eq!(back.ask(&p, &mut r2), s.ask(&p, &mut rng));
    }
    /// A state with restarts on and the bests `bests` recorded, for the criteria tests.
    fn watched(mean: Vec<f64>, separable: bool, bests: &[f64]) -> CmaState {
        let mut s = CmaState::new(mean, 0.5, separable).with_restarts();
        s.restarts.as_mut().unwrap().best = bests.to_vec();
        s
    }

    /// Each criterion of [`Criterion`] fires on a state built to meet it (and only it),
    /// and just short of its bound it does not (docs/optimisers.md, "Restarts").
    #[test]
    fn each_restart_criterion_fires_at_its_documented_bound() {
        let p = CmaParams::new(4, 8, false);
        assert_eq!(history_len(&p), 10 + 15);
        let varied: Vec<f64> = (0..8).map(f64::from).collect();
        let check = |mut s: CmaState, fitness: &[f64]| s.stagnation(&p, 0.5, fitness);
        // A healthy state: nothing.
        assert_eq!(check(watched(vec![0.3; 4], false, &[]), &varied), None);
        // TolX: σ·√C_ii and σ·|p_c,i| below 1e-12·σ₀ = 5e-13 in every coordinate.
        let mut s = watched(vec![0.3; 4], false, &[]);
        s.sigma = 4e-13;
        assert_eq!(check(s.clone(), &varied), Some(Criterion::TolX));
        s.pc[2] = 2.0; // σ·|p_c| = 8e-13
        assert_eq!(check(s.clone(), &varied), None);
        s.pc[2] = 0.0;
        s.sigma = 6e-13;
        assert_eq!(check(s, &varied), None);
        // Strictly below: σ·√C_ii or σ·|p_c,i| exactly at 1e-12·σ₀ is not TolX.
        let mut s = watched(vec![0.3; 4], false, &[]);
        s.sigma = TOL_X * 0.5;
        assert_eq!(check(s.clone(), &varied), None);
        s.cov = vec![0.0; 16];
        for i in 0..4 {
            s.cov[i * 4 + i] = 0.25;
        }
        s.pc[1] = 1.0;
        assert_eq!(check(s.clone(), &varied), None);
        s.pc[1] = 0.5;
        assert_eq!(check(s, &varied), Some(Criterion::TolX));
        // TolFun: 10 generations whose bests and the whole current generation are equal.
        let flat = [2.0; 8];
        assert_eq!(
            check(watched(vec![0.3; 4], false, &[2.0; 9]), &flat),
            Some(Criterion::TolFun)
        );
        assert_eq!(check(watched(vec![0.3; 4], false, &[2.0; 8]), &flat), None);
        let mut nearly = flat;
        nearly[5] = 2.0 - 1e-11;
        assert_eq!(
            check(watched(vec![0.3; 4], false, &[2.0; 9]), &nearly),
            None
        );
        // Strictly below: a range of exactly 1e-12 is not flat.
        let mut edge = [0.0; 8];
        edge[2] = TOL_FUN;
        assert_eq!(check(watched(vec![0.3; 4], false, &[0.0; 9]), &edge), None);
        let mut hist = [TOL_FUN; 24];
        hist[3] = 0.0;
        let below: Vec<f64> = varied.iter().map(|v| -v).collect(); // best 0
        assert_eq!(check(watched(vec![0.3; 4], false, &hist), &below), None);
        assert_eq!(
            check(watched(vec![0.3; 4], false, &[0.0; 24]), &below),
            Some(Criterion::TolHistFun)
        );
        // TolHistFun: H = 25 equal bests, the current generation varied.
        let best7 = [7.0; 24];
        assert_eq!(
            check(watched(vec![0.3; 4], false, &best7), &varied),
            Some(Criterion::TolHistFun)
        );
        assert_eq!(
            check(watched(vec![0.3; 4], false, &best7[1..]), &varied),
            None
        );
        let mut one_off = best7;
        one_off[0] = 6.0;
        assert_eq!(check(watched(vec![0.3; 4], false, &one_off), &varied), None);
        // The window keeps the last H bests: the old 6 drops out a generation later.
        let mut s = watched(vec![0.3; 4], false, &one_off);
        assert_eq!(s.stagnation(&p, 0.5, &varied), None);
        assert_eq!(s.restarts.as_ref().unwrap().best.len(), 25);
        assert_eq!(s.stagnation(&p, 0.5, &varied), Some(Criterion::TolHistFun));
        assert_eq!(s.restarts.as_ref().unwrap().generations, 2);
        // ConditionCov: eigenvalues 1 and 1e-15 (condition 1e15 > 1e14); 1e-13 is not.
        for (small, want) in [(1e-15, Some(Criterion::ConditionCov)), (1e-13, None)] {
            let mut s = watched(vec![0.3; 4], false, &[]);
            s.cov[5] = small;
            assert_eq!(check(s, &varied), want, "{small}");
        }
        // Strictly above: a condition number of exactly 1e14 (sep: C_00 = 1e14, the
        // others 1) is not ConditionCov.
        let ps = CmaParams::new(4, 8, true);
        let mut s = watched(vec![0.3; 4], true, &[]);
        s.cov[0] = 1e14;
        assert_eq!(s.stagnation(&ps, 0.5, &varied), None);
        // NoEffectCoord: 0.2σ√C_ii = 0.1 is lost on m_i = 1e17 (ulp 16), not on 1e15
        // (ulp 0.125); on 2^50 (ulp 0.25 above, 0.125 below) adding it is lost
        // (subtracting it would not be: the criterion adds, as Hansen's).
        for (m, want) in [
            (1e17, Some(Criterion::NoEffectCoord)),
            (1e15, None),
            (2f64.powi(50), Some(Criterion::NoEffectCoord)),
        ] {
            let mut mean = vec![0.3; 4];
            mean[1] = m;
            assert_eq!(check(watched(mean, false, &[]), &varied), want, "{m}");
        }
        // With C_11 = 4 (sep) the step on 2^50 is 0.2σ·2 = 0.2: not lost.
        let mut mean = vec![0.3; 4];
        mean[1] = 2f64.powi(50);
        let mut s = watched(mean, true, &[]);
        s.cov[1] = 4.0;
        assert_eq!(s.stagnation(&ps, 0.5, &varied), None);
        // NoEffectAxis: C = [[1, 0, 0], [0, 1, ρ], [0, ρ, 1]], ρ = 1 − 2e-10, around
        // m = (0.3, 1e10, 1e10) (ulp 1.9e-6 in the last two): along the short axis
        // (0, 1, ∓1)/√2 (√e = 1.4e-5) 0.1σ√e b moves m by 5e-7 in the last two
        // coordinates, lost, and not at all in the first; along the other two axes it
        // moves m. Checked on axis `updates` mod n.
        let p3 = CmaParams::new(3, 8, false);
        let mut s = watched(vec![0.3, 1e10, 1e10], false, &[]);
        let rho = 1.0 - 2e-10;
        s.cov = vec![1.0, 0.0, 0.0, 0.0, 1.0, rho, 0.0, rho, 1.0];
        s.eigen(&p3);
        let d = s.eigen.as_ref().unwrap().1.clone();
        for (axis, &di) in d.iter().enumerate() {
            let want = (di < 1e-3).then_some(Criterion::NoEffectAxis);
            let mut s = s.clone();
            s.updates = axis as u64 + 3; // the cycle wraps
            assert_eq!(s.stagnation(&p3, 0.5, &varied), want, "axis {axis}");
        }
        assert_eq!(d.iter().filter(|&&di| di < 1e-3).count(), 1);
        // sep-CMA-ES: the axes are the coordinates; 0.1σ = 0.05 is lost on 1e15 (half an
        // ulp: 0.0625) where NoEffectCoord's 0.2σ is not.
        let ps = CmaParams::new(4, 8, true);
        let mut mean = vec![0.3; 4];
        mean[3] = 1e15;
        for (updates, want) in [(3, Some(Criterion::NoEffectAxis)), (4 + 2, None)] {
            let mut s = watched(mean.clone(), true, &[]);
            s.updates = updates;
            assert_eq!(s.stagnation(&ps, 0.5, &varied), want, "updates {updates}");
        }
        // Without restarts nothing is checked or recorded.
        let mut off = CmaState::new(vec![0.3; 4], 4e-13, false);
        assert_eq!(off.stagnation(&p, 0.5, &flat), None);
        assert_eq!(off.restarts, None);
    }

    #[test]
    fn a_criterion_is_named_as_checkpoints_spell_it() {
        use Criterion::*;
        let all = [
            TolX,
            TolFun,
            TolHistFun,
            ConditionCov,
            NoEffectCoord,
            NoEffectAxis,
        ];
        let names: Vec<String> = all.iter().map(|c| c.to_string()).collect();
        assert_eq!(
            names,
            [
                "tolx",
                "tolfun",
                "tolhistfun",
                "conditioncov",
                "noeffectcoord",
                "noeffectaxis"
            ]
        );
        for c in all {
            assert_eq!(serde_json::to_string(&c).unwrap(), format!("\"{c}\""));
        }
    }

    #[test]
    fn a_state_with_one_wrong_size_does_not_fit() {
        let p = CmaParams::new(3, 6, false);
        let good = CmaState::new(vec![0.0; 3], 0.5, false).with_restarts();
        assert!(good.fits(&p));
        assert!(!good.fits(&CmaParams::new(3, 6, true)));
        let damaged: [fn(&mut CmaState); 5] = [
            |s| s.mean.push(0.0),
            |s| s.cov.pop().map(drop).unwrap_or(()),
            |s| s.pc.push(0.0),
            |s| s.ps.pop().map(drop).unwrap_or(()),
            |s| s.restarts.as_mut().unwrap().best = vec![0.0; 10 + 90 / 6 + 1], // H + 1
        ];
        for (i, damage) in damaged.iter().enumerate() {
            let mut s = good.clone();
            damage(&mut s);
            assert!(!s.fits(&p), "damage {i}");
        }
    }

    #[test]
    fn a_restart_resets_the_distribution_and_counts() {
        let p = CmaParams::new(3, 6, false);
        let mut s = watched(vec![0.1, 0.2, 0.3], false, &[1.0, 2.0]);
        s.sigma = 1e-9;
        s.cov[1] = 0.5;
        s.pc = vec![1.0; 3];
        s.ps = vec![2.0; 3];
        s.updates = 40;
        s.restarts.as_mut().unwrap().generations = 41;
        s.restart(&p, vec![0.4, -0.4, 0.0], 0.5, Criterion::TolX);
        let mut want = CmaState::new(vec![0.4, -0.4, 0.0], 0.5, false);
        want.restarts = Some(Restarts {
            count: 1,
            last: Some(Restart {
                generation: 41,
                criterion: Criterion::TolX,
            }),
            generations: 41,
            best: Vec::new(),
        });
        assert_eq!(s, want);
        // Without restarts, `restart` changes nothing.
        let mut off = CmaState::new(vec![0.1; 3], 0.2, false);
        off.restart(&p, vec![0.0; 3], 0.5, Criterion::TolX);
        assert_eq!(off, CmaState::new(vec![0.1; 3], 0.2, false));
    }

    #[test]
    fn a_state_without_restarts_serialises_as_before() {
        // The fields of a checkpoint written before restarts existed, and nothing more.
        let s = CmaState::new(vec![0.5, -0.25], 0.5, true);
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(
            text,
            r#"{"mean":[0.5,-0.25],"sigma":0.5,"cov":[1.0,1.0],"pc":[0.0,0.0],"ps":[0.0,0.0],"updates":0}"#
        );
        let back: CmaState = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        assert!(back.restarts.is_none());
        // With restarts: one more field, read back.
        let mut on = s.with_restarts();
        on.restart(
            &CmaParams::new(2, 4, true),
            vec![0.0; 2],
            0.5,
            Criterion::TolFun,
        );
        let text = serde_json::to_string(&on).unwrap();
        assert!(
            text.ends_with(
                r#""updates":0,"restarts":{"count":1,"last":{"generation":0,"criterion":"tolfun"},"generations":0,"best":[]}}"#
            ),
            "{text}"
        );
        assert_eq!(serde_json::from_str::<CmaState>(&text).unwrap(), on);
    }
}
