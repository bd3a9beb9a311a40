//! Inference that fits the sample sizes of evolutionary studies (3 to 30 runs per group):
//! the exact Mann–Whitney test (the permutation distribution of U, conditional on the
//! observed ties), the Hodges–Lehmann shift with its exact distribution-free interval,
//! a rank-based TOST equivalence test with a margin, the BCa bootstrap interval of a
//! difference in means, a crossed bootstrap for designs whose values share their members
//! (every dropper run with every collector run), and the first crossing of a performance
//! curve interpolated in log budget (break-even budgets).
//!
//! Everything here is a pure function of its inputs (bootstrap streams are ChaCha8
//! seeded by the caller, indices drawn by a fixed multiply-shift): it must never read
//! files, clocks or global state. The values are the unit of replication (one value per
//! run or team), never pooled trials.
//!
//! Choices, stated once:
//! - Ties: the exact test uses mid-ranks and the permutation distribution of the rank sum
//!   *conditional on the observed tie pattern* (every split of the pooled values into
//!   groups of m and n equally likely). Without ties it is the classical exact test
//!   (SciPy's `mannwhitneyu(method="exact")`); with ties it is what
//!   `scipy.stats.permutation_test` gives with all permutations. Above
//!   [`EXACT_LIMIT`] values the normal approximation is used ([`crate::stats::mann_whitney`]).
//! - Two-sided p = P(|U − mn/2| ≥ |u − mn/2|) under that distribution (it is symmetric,
//!   so this is twice the smaller tail, capped at 1).
//! - Intervals report the confidence level they reach: with 3 vs 3 values no
//!   distribution-free interval reaches 95 % (the widest reaches 90 %), and the level says so.

use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::stats::{self, mean, quantile};

/// Largest m + n for which p-values are computed from the exact distribution.
pub const EXACT_LIMIT: usize = 100;

/// Mid-ranks of `pooled`, doubled so that they are integers.
fn doubled_ranks(pooled: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..pooled.len()).collect();
    idx.sort_by(|&a, &b| pooled[a].total_cmp(&pooled[b]));
    let mut r = vec![0; pooled.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && pooled[idx[j + 1]] == pooled[idx[i]] {
            j += 1;
        }
        // Mid-rank (i + j)/2 + 1 (1-based), doubled.
        for &k in &idx[i..=j] {
            r[k] = i + j + 2;
        }
        i = j + 1;
    }
    r
}

/// The permutation distribution of the doubled rank sum of a group of `m` drawn from the
/// doubled ranks `ranks`: `out[s]` = P(sum = s).
fn rank_sum_distribution(ranks: &[usize], m: usize) -> Vec<f64> {
    let total: usize = ranks.iter().sum();
    // ways[j][s]: number of subsets of j of the ranks seen so far with sum s.
    let mut ways = vec![vec![0.0f64; total + 1]; m + 1];
    ways[0][0] = 1.0;
    let mut reach = 0;
    for &r in ranks {
        reach += r;
        for j in (1..=m).rev() {
            let (lower, upper) = ways.split_at_mut(j);
            let (from, to) = (&lower[j - 1], &mut upper[0]);
            for s in (r..=reach).rev() {
                to[s] += from[s - r];
            }
        }
    }
    let all: f64 = ways[m].iter().sum();
    ways.swap_remove(m).into_iter().map(|w| w / all).collect()
}

/// Which alternative a test has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alternative {
    /// x and y differ.
    TwoSided,
    /// x tends to be larger than y.
    Greater,
    /// x tends to be smaller than y.
    Less,
}

/// A Mann–Whitney test of x against y.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RankTest {
    /// U statistic of x (pairs with x > y, ties ½).
    pub u_x: f64,
    /// p-value.
    pub p_value: f64,
    /// `exact` (permutation distribution, conditional on ties) or `asymptotic`.
    pub method: &'static str,
    /// Whether the pooled values have ties.
    pub ties: bool,
}

/// Mann–Whitney test of x against y with the given alternative: exact (conditional on
/// ties) when m + n ≤ [`EXACT_LIMIT`], else the normal approximation with tie and
/// continuity corrections. Empty samples give NaN.
pub fn mann_whitney(x: &[f64], y: &[f64], alternative: Alternative) -> RankTest {
    let (m, n) = (x.len(), y.len());
    if m == 0 || n == 0 {
        return RankTest {
            u_x: f64::NAN,
            p_value: f64::NAN,
            method: "exact",
            ties: false,
        };
    }
    let pooled: Vec<f64> = x.iter().chain(y).copied().collect();
    let ranks = doubled_ranks(&pooled);
    let mut sorted = pooled.clone();
    sorted.sort_by(f64::total_cmp);
    let ties = sorted.windows(2).any(|w| w[0] == w[1]);
    let sum_x: usize = ranks[..m].iter().sum();
    // Doubled U: 2·R_x − m(m + 1).
    let u2 = sum_x as i64 - (m * (m + 1)) as i64;
    let u_x = u2 as f64 / 2.0;
    if m + n > EXACT_LIMIT {
        let a = stats::mann_whitney(x, y);
        let p = match alternative {
            Alternative::TwoSided => a.p_value,
            _ => one_sided_asymptotic(x, y, u_x, alternative),
        };
        return RankTest {
            u_x,
            p_value: p,
            method: "asymptotic",
            ties,
        };
    }
    let dist = rank_sum_distribution(&ranks, m);
    let offset = (m * (m + 1)) as i64;
    // P over doubled rank sums s, i.e. doubled U = s − offset.
    let tail = |keep: &dyn Fn(i64) -> bool| -> f64 {
        dist.iter()
            .enumerate()
            .filter(|(s, p)| **p > 0.0 && keep(*s as i64 - offset))
            .map(|(_, p)| p)
            .sum::<f64>()
    };
    let mn = (m * n) as i64; // doubled mean of U is m·n
    let p = match alternative {
        Alternative::Greater => tail(&|v| v >= u2),
        Alternative::Less => tail(&|v| v <= u2),
        Alternative::TwoSided => {
            let d = (u2 - mn).abs();
            tail(&|v| (v - mn).abs() >= d)
        }
    };
    RankTest {
        u_x,
        p_value: p.min(1.0),
        method: "exact",
        ties,
    }
}

/// One-sided normal approximation (tie and continuity corrected) for large samples.
fn one_sided_asymptotic(x: &[f64], y: &[f64], u_x: f64, alternative: Alternative) -> f64 {
    let (m, n) = (x.len() as f64, y.len() as f64);
    let pooled: Vec<f64> = x.iter().chain(y).copied().collect();
    let mut s = pooled.clone();
    s.sort_by(f64::total_cmp);
    let mut ties = 0.0;
    let mut i = 0;
    while i < s.len() {
        let mut j = i;
        while j + 1 < s.len() && s[j + 1] == s[i] {
            j += 1;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        i = j + 1;
    }
    let total = m + n;
    let var = m * n / 12.0 * ((total + 1.0) - ties / (total * (total - 1.0)));
    if var <= 0.0 {
        return 1.0;
    }
    let z = match alternative {
        Alternative::Greater => (u_x - m * n / 2.0 - 0.5) / var.sqrt(),
        _ => (m * n / 2.0 - u_x - 0.5) / var.sqrt(),
    };
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// The smallest two-sided p-value of the exact test with groups of m and n (complete
/// separation, no ties): 2 / C(m + n, m), capped at 1 (3 vs 3: 0.1).
pub fn min_exact_p(m: usize, n: usize) -> f64 {
    if m == 0 || n == 0 {
        return 1.0;
    }
    if m + n > EXACT_LIMIT {
        return stats::min_mann_whitney_p(m, n);
    }
    let mut c = 1.0f64;
    for i in 0..m.min(n) {
        c = c * (m + n - i) as f64 / (i + 1) as f64;
    }
    (2.0 / c).min(1.0)
}

/// A confidence interval with the level it reaches.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Confidence level the interval reaches (may exceed the nominal one for exact
    /// intervals, or fall short of it when the samples are too small to reach it).
    pub level: f64,
}

/// The m·n differences x_i − y_j, sorted.
fn pairwise_differences(x: &[f64], y: &[f64]) -> Vec<f64> {
    let mut d: Vec<f64> = x
        .iter()
        .flat_map(|a| y.iter().map(move |b| a - b))
        .collect();
    d.sort_by(f64::total_cmp);
    d
}

/// Hodges–Lehmann estimate of the shift of x against y: the median of the m·n
/// differences x_i − y_j. NaN for an empty sample.
pub fn hodges_lehmann(x: &[f64], y: &[f64]) -> f64 {
    let d = pairwise_differences(x, y);
    if d.is_empty() {
        return f64::NAN;
    }
    quantile(&d, 0.5)
}

/// The exact distribution-free confidence interval of the Hodges–Lehmann shift at
/// (at least) `level`: [D(k), D(mn + 1 − k)] of the sorted differences, with k the
/// largest integer such that P(U ≤ k − 1) ≤ (1 − level)/2 under the exact null
/// distribution without ties (Lehmann 1975; R's `wilcox.test(conf.int = TRUE,
/// exact = TRUE)`). Its coverage is 1 − 2·P(U ≤ k − 1) for continuous data under a shift
/// model, reported as `level`; when even the widest interval [D(1), D(mn)] does not
/// reach `level` (3 vs 3 at 95 %), that interval is returned with the level it has.
pub fn hodges_lehmann_ci(x: &[f64], y: &[f64], level: f64) -> Interval {
    let (m, n) = (x.len(), y.len());
    let d = pairwise_differences(x, y);
    if d.is_empty() {
        return Interval {
            lo: f64::NAN,
            hi: f64::NAN,
            level: f64::NAN,
        };
    }
    let cdf = u_cdf_without_ties(m, n);
    let alpha2 = (1.0 - level) / 2.0;
    // k (1-based) with P(U ≤ k − 1) ≤ α/2, the largest; at least 1.
    let mut k = 1;
    while k < d.len() / 2 && cdf[k] <= alpha2 + 1e-12 {
        k += 1;
    }
    // cdf[k] is P(U ≤ k); the interval [D(k), D(mn+1−k)] misses with P(U ≤ k − 1) per side.
    let reached = 1.0 - 2.0 * cdf[k - 1];
    Interval {
        lo: d[k - 1],
        hi: d[d.len() - k],
        level: reached,
    }
}

/// P(U ≤ u) for u = 0..=mn, exact null distribution without ties.
fn u_cdf_without_ties(m: usize, n: usize) -> Vec<f64> {
    if m + n > EXACT_LIMIT {
        // Normal approximation with continuity correction.
        let (mf, nf) = (m as f64, n as f64);
        let sd = (mf * nf * (mf + nf + 1.0) / 12.0).sqrt();
        return (0..=m * n)
            .map(|u| {
                0.5 * libm::erfc(
                    -((u as f64 + 0.5 - mf * nf / 2.0) / sd) / std::f64::consts::SQRT_2,
                )
            })
            .collect();
    }
    let ranks: Vec<usize> = (1..=m + n).map(|r| 2 * r).collect();
    let dist = rank_sum_distribution(&ranks, m);
    let offset = m * (m + 1);
    let mut cdf = vec![0.0; m * n + 1];
    let mut acc = 0.0;
    for (u, c) in cdf.iter_mut().enumerate() {
        acc += dist.get(offset + 2 * u).copied().unwrap_or(0.0);
        *c = acc;
    }
    cdf
}

/// A two one-sided tests (TOST) equivalence test of the shift of x against y within
/// ±`margin`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tost {
    /// Equivalence margin (in the values' unit).
    pub margin: f64,
    /// p of H0: shift ≥ +margin (exact one-sided Mann–Whitney of x − margin < y).
    pub p_upper: f64,
    /// p of H0: shift ≤ −margin (exact one-sided Mann–Whitney of x + margin > y).
    pub p_lower: f64,
    /// max(p_upper, p_lower): equivalence is shown at level α when p < α.
    pub p_value: f64,
}

/// TOST equivalence of x and y within ±`margin` on ranks: the shift is shown to lie in
/// (−margin, +margin) when both one-sided Mann–Whitney tests of the shifted samples
/// reject (exact, conditional on ties; [`mann_whitney`]). At level α this is the same
/// decision as the 1 − 2α Hodges–Lehmann interval lying inside the margin.
pub fn tost(x: &[f64], y: &[f64], margin: f64) -> Tost {
    let shifted = |d: f64| x.iter().map(|v| v + d).collect::<Vec<f64>>();
    let p_upper = mann_whitney(&shifted(-margin), y, Alternative::Less).p_value;
    let p_lower = mann_whitney(&shifted(margin), y, Alternative::Greater).p_value;
    Tost {
        margin,
        p_upper,
        p_lower,
        p_value: p_upper.max(p_lower),
    }
}

/// Inverse of the standard normal distribution function (Acklam's rational
/// approximation refined by one Halley step on `erfc`: about 1e-15 relative).
pub fn normal_quantile(p: f64) -> f64 {
    if p.is_nan() || p <= 0.0 {
        return if p == 0.0 {
            f64::NEG_INFINITY
        } else {
            f64::NAN
        };
    }
    if p >= 1.0 {
        return if p == 1.0 { f64::INFINITY } else { f64::NAN };
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let low = 0.02425;
    let x = if p < low {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - low {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // One Halley step.
    let e = 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

/// Standard normal distribution function.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// A seeded index stream: uniform indices below n by multiply-shift of `next_u64`.
struct Draw(rand_chacha::ChaCha8Rng);

impl Draw {
    fn new(seed: u64) -> Draw {
        Draw(rand_chacha::ChaCha8Rng::seed_from_u64(seed))
    }
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.0.next_u64()) * n as u128) >> 64) as usize
    }
    fn resample(&mut self, v: &[f64]) -> Vec<f64> {
        (0..v.len()).map(|_| v[self.below(v.len())]).collect()
    }
}

/// Percentile bootstrap interval at `level` of the score of the pair a study *picks*,
/// over its selection and its trials: each resample draws K_d dropper runs and K_c
/// collector runs with replacement, picks among the drawn runs the dropper and the
/// collector with the best selection fitness (`dropper_selection`, `collector_selection`;
/// ties to the lower run number, as the study's pick), and takes the mean of a resample
/// (with replacement) of that pair's trial scores (`trials[i][j]`: dropper run i with
/// collector run j). An interval over the picked pair's trials alone ignores that
/// another sample of runs would have picked another pair.
pub fn selected_pair_ci(
    dropper_selection: &[f64],
    collector_selection: &[f64],
    trials: &[Vec<Vec<f64>>],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Interval {
    let (kd, kc) = (dropper_selection.len(), collector_selection.len());
    let shaped = trials.len() == kd
        && trials
            .iter()
            .all(|row| row.len() == kc && row.iter().all(|t| !t.is_empty()));
    if kd == 0 || kc == 0 || resamples == 0 || !shaped {
        return Interval {
            lo: f64::NAN,
            hi: f64::NAN,
            level,
        };
    }
    let pick = |draw: &mut Draw, fitness: &[f64]| {
        let mut best: Option<usize> = None;
        for _ in 0..fitness.len() {
            let i = draw.below(fitness.len());
            best = match best {
                Some(b) if fitness[b] > fitness[i] || (fitness[b] == fitness[i] && b <= i) => {
                    Some(b)
                }
                _ => Some(i),
            };
        }
        best.unwrap_or(0)
    };
    let mut draw = Draw::new(seed);
    let mut stats: Vec<f64> = (0..resamples)
        .map(|_| {
            let d = pick(&mut draw, dropper_selection);
            let c = pick(&mut draw, collector_selection);
            mean(&draw.resample(&trials[d][c]))
        })
        .collect();
    stats.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    Interval {
        lo: quantile(&stats, tail),
        hi: quantile(&stats, 1.0 - tail),
        level,
    }
}

/// The `k` runs with the best single-robot selection fitness, best first (ties to the
/// lower run number, as [`evo::ea::ranking`]): the candidates of a re-evaluated pick.
pub fn top_candidates(fitness: &[f64], k: usize) -> Vec<usize> {
    let mut idx = evo::ea::ranking(fitness);
    idx.truncate(k);
    idx
}

/// The candidate pair with the best mean over its re-evaluation trials:
/// `means[a][b]` is the mean of candidate dropper `a` with candidate collector `b`
/// (candidates in [`top_candidates`] order). Ties go to the first in that order (the
/// better dropper by single-robot fitness, then the better collector). `None` when there
/// is no candidate.
pub fn best_reevaluated(means: &[Vec<f64>]) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for (a, row) in means.iter().enumerate() {
        for (b, &m) in row.iter().enumerate() {
            if best.is_none_or(|(_, _, v)| m > v) {
                best = Some((a, b, m));
            }
        }
    }
    best.map(|(a, b, _)| (a, b))
}

/// What a two-stage pick of the best pair saw: single-robot selection fitness of every
/// dropper and collector run, the candidates re-evaluated as pairs, and their trials.
pub struct TwoStagePick<'a> {
    /// Single-robot selection fitness of the dropper runs (run order).
    pub dropper_selection: &'a [f64],
    /// Same for the collector runs.
    pub collector_selection: &'a [f64],
    /// The dropper runs re-evaluated ([`top_candidates`] of `dropper_selection`).
    pub droppers: &'a [usize],
    /// The collector runs re-evaluated.
    pub collectors: &'a [usize],
    /// `reevaluation[a][b]`: the selection-trial scores of the pair of candidate dropper
    /// `droppers[a]` with candidate collector `collectors[b]`.
    pub reevaluation: &'a [Vec<Vec<f64>>],
}

/// Percentile bootstrap interval at `level` of the test score of the pair a study picks
/// in two stages — the top runs by single-robot fitness become candidates, every
/// candidate pair is re-evaluated as a team on its own selection trials, and the pair
/// with the best re-evaluation mean is picked ([`best_reevaluated`]) — over the
/// selection, the re-evaluation and the test trials (`trials[i][j]`: dropper run i with
/// collector run j). Each resample: draws K_d dropper runs and K_c collector runs with
/// replacement; its candidates are its own top runs by single-robot fitness (as many as
/// the study's), less those that rank below every study candidate (their pairs were not
/// re-evaluated; they only enter a resample that missed study candidates), and a
/// resample that draws no candidate of a role is drawn again; resamples each candidate
/// pair's re-evaluation trials and picks by their means, as the study does; then averages
/// a resample of the picked pair's test trials. What it does not cover: pairs of runs that
/// were never candidates are never picked.
pub fn reevaluated_pair_ci(
    pick: &TwoStagePick<'_>,
    trials: &[Vec<Vec<f64>>],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Interval {
    let nan = Interval {
        lo: f64::NAN,
        hi: f64::NAN,
        level,
    };
    let (kd, kc) = (pick.dropper_selection.len(), pick.collector_selection.len());
    let (nd, nc) = (pick.droppers.len(), pick.collectors.len());
    let shaped = trials.len() == kd
        && trials
            .iter()
            .all(|row| row.len() == kc && row.iter().all(|t| !t.is_empty()))
        && pick.reevaluation.len() == nd
        && pick
            .reevaluation
            .iter()
            .all(|row| row.len() == nc && row.iter().all(|t| !t.is_empty()))
        && pick.droppers.iter().all(|&i| i < kd)
        && pick.collectors.iter().all(|&j| j < kc);
    if nd == 0 || nc == 0 || resamples == 0 || !shaped {
        return nan;
    }
    // The candidates a resample keeps: its drawn runs that are study candidates, in the
    // study's candidate order (= their single-robot rank among the drawn runs).
    let drawn_candidates = |draw: &mut Draw, k: usize, candidates: &[usize]| loop {
        let mut seen = vec![false; k];
        for _ in 0..k {
            seen[draw.below(k)] = true;
        }
        let kept: Vec<usize> = (0..candidates.len())
            .filter(|&a| seen[candidates[a]])
            .collect();
        if !kept.is_empty() {
            break kept;
        }
    };
    let mut draw = Draw::new(seed);
    let mut stats: Vec<f64> = (0..resamples)
        .map(|_| {
            let ds = drawn_candidates(&mut draw, kd, pick.droppers);
            let cs = drawn_candidates(&mut draw, kc, pick.collectors);
            let means: Vec<Vec<f64>> = ds
                .iter()
                .map(|&a| {
                    cs.iter()
                        .map(|&b| mean(&draw.resample(&pick.reevaluation[a][b])))
                        .collect()
                })
                .collect();
            let (a, b) = best_reevaluated(&means).unwrap_or((0, 0));
            let (i, j) = (pick.droppers[ds[a]], pick.collectors[cs[b]]);
            mean(&draw.resample(&trials[i][j]))
        })
        .collect();
    stats.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    Interval {
        lo: quantile(&stats, tail),
        hi: quantile(&stats, 1.0 - tail),
        level,
    }
}

/// BCa (bias-corrected and accelerated) bootstrap interval of mean(x) − mean(y) at
/// `level`: `resamples` independent resamples of each group, the bias correction from
/// the share of resampled differences below the estimate (ties counting ½) and the
/// acceleration from the jackknife of each group (as SciPy's
/// `bootstrap(method="BCa")` for two samples). Percentiles by linear interpolation.
/// `level` of the result is the nominal one (a bootstrap interval is approximate).
pub fn bca_mean_difference(
    x: &[f64],
    y: &[f64],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Interval {
    let nan = Interval {
        lo: f64::NAN,
        hi: f64::NAN,
        level,
    };
    if x.is_empty() || y.is_empty() || resamples == 0 {
        return nan;
    }
    let theta = mean(x) - mean(y);
    let mut draw = Draw::new(seed);
    let mut boot: Vec<f64> = (0..resamples)
        .map(|_| mean(&draw.resample(x)) - mean(&draw.resample(y)))
        .collect();
    boot.sort_by(f64::total_cmp);
    let below = boot.iter().filter(|&&b| b < theta).count() as f64;
    let at_or_below = boot.iter().filter(|&&b| b <= theta).count() as f64;
    let z0 = normal_quantile((below + at_or_below) / (2.0 * resamples as f64));
    // Jackknife per group (the other group whole), as SciPy does for several samples.
    let mut num = 0.0;
    let mut den = 0.0;
    for (g, sign) in [(x, 1.0), (y, -1.0)] {
        let n = g.len() as f64;
        if g.len() < 2 {
            continue;
        }
        let total: f64 = g.iter().sum();
        let other = if sign > 0.0 { mean(y) } else { mean(x) };
        let jack: Vec<f64> = g
            .iter()
            .map(|v| {
                let m = (total - v) / (n - 1.0);
                if sign > 0.0 {
                    m - other
                } else {
                    other - m
                }
            })
            .collect();
        let jm = mean(&jack);
        let u: Vec<f64> = jack.iter().map(|j| (n - 1.0) * (jm - j)).collect();
        num += u.iter().map(|u| u.powi(3)).sum::<f64>() / n.powi(3);
        den += u.iter().map(|u| u * u).sum::<f64>() / n.powi(2);
    }
    let a = if den > 0.0 {
        num / (6.0 * den.powf(1.5))
    } else {
        0.0
    };
    let adjusted = |alpha: f64| {
        let z = normal_quantile(alpha);
        normal_cdf(z0 + (z0 + z) / (1.0 - a * (z0 + z)))
    };
    let tail = (1.0 - level) / 2.0;
    if !z0.is_finite() {
        // Every resample on one side of the estimate (no spread): the percentile interval.
        return Interval {
            lo: quantile(&boot, tail),
            hi: quantile(&boot, 1.0 - tail),
            level,
        };
    }
    Interval {
        lo: quantile(&boot, adjusted(tail)),
        hi: quantile(&boot, adjusted(1.0 - tail)),
        level,
    }
}

/// Crossed bootstrap interval of mean(g) − mean(Y) for a K_d × K_c table Y whose cell
/// (i, j) is the team of dropper run i and collector run j (every combination): each
/// resample draws K_d dropper runs and K_c collector runs with replacement (and, if `g`
/// is not empty, |g| values of g) and takes the mean of the resampled table's cells, so
/// the interval carries the dependence of the K_d·K_c values on their K_d + K_c runs.
/// Percentile interval at `level` (linear interpolation). An empty table gives NaN.
pub fn crossed_bootstrap_ci(
    g: &[f64],
    table: &[Vec<f64>],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Interval {
    let kd = table.len();
    let kc = table.first().map_or(0, Vec::len);
    if kd == 0 || kc == 0 || resamples == 0 {
        return Interval {
            lo: f64::NAN,
            hi: f64::NAN,
            level,
        };
    }
    let mut draw = Draw::new(seed);
    let mut stats: Vec<f64> = (0..resamples)
        .map(|_| {
            let rows: Vec<usize> = (0..kd).map(|_| draw.below(kd)).collect();
            let cols: Vec<usize> = (0..kc).map(|_| draw.below(kc)).collect();
            let mut s = 0.0;
            for &i in &rows {
                for &j in &cols {
                    s += table[i][j];
                }
            }
            let m = s / (kd * kc) as f64;
            if g.is_empty() {
                m
            } else {
                mean(&draw.resample(g)) - m
            }
        })
        .collect();
    stats.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    Interval {
        lo: quantile(&stats, tail),
        hi: quantile(&stats, 1.0 - tail),
        level,
    }
}

/// Where a performance curve first reaches a score.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "reached", content = "budget", rename_all = "kebab-case")]
pub enum Reach {
    /// Already at the smallest budget of the range (the crossing is at or below it).
    AtOrBelow(f64),
    /// At this budget (interpolated in log budget between two budgets of the range).
    At(f64),
    /// Not reached in the range.
    NotReached,
}

impl Reach {
    /// A sortable key: AtOrBelow → −∞, NotReached → +∞.
    fn key(self) -> f64 {
        match self {
            Reach::AtOrBelow(_) => f64::NEG_INFINITY,
            Reach::At(b) => b,
            Reach::NotReached => f64::INFINITY,
        }
    }

    /// The budget, if reached.
    pub fn budget(self) -> Option<f64> {
        match self {
            Reach::AtOrBelow(b) | Reach::At(b) => Some(b),
            Reach::NotReached => None,
        }
    }
}

/// The first budget at which `curve` (values at increasing `budgets`, linear in log
/// budget between them) reaches `level`.
pub fn first_reach(budgets: &[f64], curve: &[f64], level: f64) -> Reach {
    for i in 0..curve.len().min(budgets.len()) {
        if curve[i] >= level {
            if i == 0 {
                return Reach::AtOrBelow(budgets[0]);
            }
            let (c0, c1) = (curve[i - 1], curve[i]);
            let t = (level - c0) / (c1 - c0);
            let (l0, l1) = (budgets[i - 1].ln(), budgets[i].ln());
            return Reach::At((l0 + t * (l1 - l0)).exp());
        }
    }
    Reach::NotReached
}

/// A break-even estimate with its bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BreakEven {
    /// The score to reach: the mean of the reference group at the reference budget.
    pub target: f64,
    /// Where the mean curve of the other group first reaches it.
    pub estimate: Reach,
    /// Lower bound of the percentile interval over runs.
    pub lo: Reach,
    /// Upper bound.
    pub hi: Reach,
    /// Nominal level.
    pub level: f64,
    /// Share of bootstrap resamples in which the curve does not reach the target.
    pub share_not_reached: f64,
}

/// Break-even budget: where the mean over runs of the per-run curves `runs` (each the
/// run's value at every budget of `budgets`; the mean of curves that are linear in log
/// budget is the curve of the means) first reaches the mean of `reference` (one value per
/// reference run at the reference budget), with a percentile bootstrap interval over
/// runs: each resample draws the curves (whole, keeping a run's budgets together; or, with
/// `independent_cells`, each budget's values on their own) and the reference runs with
/// replacement. Bounds are order statistics (no interpolation between "not reached" and a
/// budget).
pub fn break_even(
    budgets: &[f64],
    runs: &[Vec<f64>],
    reference: &[f64],
    independent_cells: bool,
    resamples: usize,
    level: f64,
    seed: u64,
) -> BreakEven {
    let curve_of = |rs: &[&Vec<f64>]| -> Vec<f64> {
        (0..budgets.len())
            .map(|b| rs.iter().map(|r| r[b]).sum::<f64>() / rs.len() as f64)
            .collect()
    };
    let all: Vec<&Vec<f64>> = runs.iter().collect();
    let target = mean(reference);
    let estimate = first_reach(budgets, &curve_of(&all), target);
    let mut draw = Draw::new(seed);
    let k = runs.len();
    let mut keyed: Vec<(f64, Reach)> = (0..resamples)
        .map(|_| {
            let curve: Vec<f64> = if independent_cells {
                (0..budgets.len())
                    .map(|b| (0..k).map(|_| runs[draw.below(k)][b]).sum::<f64>() / k as f64)
                    .collect()
            } else {
                let pick: Vec<&Vec<f64>> = (0..k).map(|_| &runs[draw.below(k)]).collect();
                curve_of(&pick)
            };
            let t = mean(&draw.resample(reference));
            let r = first_reach(budgets, &curve, t);
            (r.key(), r)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let tail = (1.0 - level) / 2.0;
    let n = keyed.len();
    let lo_i = ((tail * n as f64).floor() as usize).min(n.saturating_sub(1));
    let hi_i = (((1.0 - tail) * n as f64).ceil() as usize)
        .saturating_sub(1)
        .min(n.saturating_sub(1));
    let not_reached = keyed.iter().filter(|k| k.1 == Reach::NotReached).count() as f64;
    BreakEven {
        target,
        estimate,
        lo: keyed.get(lo_i).map_or(Reach::NotReached, |k| k.1),
        hi: keyed.get(hi_i).map_or(Reach::NotReached, |k| k.1),
        level,
        share_not_reached: not_reached / n.max(1) as f64,
    }
}

/// Ordinary least-squares slope of y on x (NaN with fewer than two distinct x).
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let (mx, my) = (mean(x), mean(y));
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    if sxx > 0.0 {
        sxy / sxx
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-300)
    }

    #[test]
    fn exact_mann_whitney_matches_scipy_without_ties() {
        // scipy 1.17.1: mannwhitneyu(x, y, alternative=..., method="exact").pvalue
        let x = [1.2, 3.4, 0.5, 2.2, 4.1];
        let y = [2.9, 5.5, 4.8, 6.1, 3.9, 5.2];
        let cases = [
            (Alternative::TwoSided, 0.030303030303030304),
            (Alternative::Less, 0.015151515151515152),
            (Alternative::Greater, 0.9913419913419913),
        ];
        for (alt, want) in cases {
            let t = mann_whitney(&x, &y, alt);
            assert_eq!((t.method, t.ties, t.u_x), ("exact", false, 3.0));
            assert!(close(t.p_value, want, 1e-12), "{alt:?}: {}", t.p_value);
        }
        // 3 vs 3 complete separation: 2 / C(6, 3) = 0.1 (scipy: 0.1).
        let t = mann_whitney(&[1., 2., 3.], &[4., 5., 6.], Alternative::TwoSided);
        assert!(close(t.p_value, 0.1, 1e-12));
        assert!(close(min_exact_p(3, 3), 0.1, 1e-12));
        // 10 vs 10 complete separation: 2 / C(20, 10) (scipy: 1.0825088224469026e-05).
        assert!(close(min_exact_p(10, 10), 1.0825088224469026e-05, 1e-12));
        let a: Vec<f64> = (0..10).map(f64::from).collect();
        let b: Vec<f64> = (10..20).map(f64::from).collect();
        let t = mann_whitney(&a, &b, Alternative::TwoSided);
        assert!(close(t.p_value, 1.0825088224469026e-05, 1e-10));
    }

    #[test]
    fn exact_mann_whitney_with_ties_is_the_full_permutation_test() {
        // scipy 1.17.1: permutation_test((x, y), lambda x, y: mannwhitneyu(x, y).statistic,
        // permutation_type="independent", n_resamples=np.inf, alternative=...).pvalue
        // (every split of the pooled values; ties keep their mid-ranks)
        let x = [2.0, 2.0, 3.0, 5.0, 5.0];
        let y = [3.0, 5.0, 6.0, 6.0, 7.0, 7.0];
        for (alt, want) in [
            (Alternative::TwoSided, 0.047619047619047616),
            (Alternative::Less, 0.023809523809523808),
            (Alternative::Greater, 0.9935064935064936),
        ] {
            let t = mann_whitney(&x, &y, alt);
            assert!(t.ties);
            assert!(close(t.p_value, want, 1e-12), "{alt:?}: {}", t.p_value);
        }
        // Constant samples: p = 1.
        let t = mann_whitney(&[1., 1.], &[1., 1., 1.], Alternative::TwoSided);
        assert_eq!(t.p_value, 1.0);
    }

    #[test]
    fn large_samples_fall_back_to_the_normal_approximation() {
        let x: Vec<f64> = (0..60).map(|i| f64::from(i) * 0.7 % 11.0).collect();
        let y: Vec<f64> = (0..60).map(|i| f64::from(i) * 0.3 % 7.0 + 1.0).collect();
        let t = mann_whitney(&x, &y, Alternative::TwoSided);
        assert_eq!(t.method, "asymptotic");
        assert_eq!(t.p_value, stats::mann_whitney(&x, &y).p_value);
    }

    #[test]
    fn hodges_lehmann_and_its_exact_interval_match_the_test_inversion() {
        // Reference by inverting scipy 1.17.1's exact test: the shifts d for which
        // mannwhitneyu(x - d, y, method="exact").pvalue > 0.05 form [lo, hi]; HL =
        // np.median(np.subtract.outer(x, y)).
        let x = [4.2, 3.9, 5.1, 4.4, 4.8, 3.6, 4.0, 4.7];
        let y = [3.1, 4.05, 2.8, 3.5, 4.6, 2.95, 3.3];
        assert!(close(hodges_lehmann(&x, &y), 0.9, 1e-12));
        let ci = hodges_lehmann_ci(&x, &y, 0.95);
        assert!(
            close(ci.lo, 0.15, 1e-12) && close(ci.hi, 1.6, 1e-12),
            "{ci:?}"
        );
        // 1 − 2 P(U ≤ 10) for 8 vs 7, P(U ≤ 10) = 0.020046620046620046 (enumerating all
        // C(15, 8) splits in Python).
        assert!(
            close(ci.level, 1.0 - 2.0 * 0.020046620046620046, 1e-12),
            "{}",
            ci.level
        );
        // 3 vs 3 cannot reach 95 %: the widest interval, 90 %.
        let s = hodges_lehmann_ci(&[1., 2., 3.], &[4., 6., 8.], 0.95);
        assert_eq!((s.lo, s.hi), (-7.0, -1.0));
        assert!(close(s.level, 0.9, 1e-12));
    }

    #[test]
    fn tost_matches_scipy_one_sided_tests_on_shifted_samples() {
        // scipy 1.17.1: mannwhitneyu(x - d, y, alternative="less", method="exact") and
        // mannwhitneyu(x + d, y, alternative="greater", method="exact"), d = 1 and 0.12
        let x = [3.1, 3.4, 2.9, 3.3, 3.0, 3.25];
        let y = [3.05, 3.2, 3.35, 2.95, 3.15, 3.45];
        let t = tost(&x, &y, 1.0);
        assert!(close(t.p_upper, 0.0010822510822510823, 1e-12), "{t:?}");
        assert!(close(t.p_lower, 0.0010822510822510823, 1e-12), "{t:?}");
        // A margin too small to show equivalence (0.12: no shifted value ties with y).
        let t = tost(&x, &y, 0.12);
        assert!(close(t.p_upper, 0.12012987012987013, 1e-12), "{t:?}");
        assert!(close(t.p_lower, 0.24242424242424243, 1e-12), "{t:?}");
        assert_eq!(t.p_value, t.p_lower);
        // Far apart: never equivalent.
        assert!(tost(&[1., 2., 3.], &[7., 8., 9.], 0.5).p_value > 0.9);
    }

    #[test]
    fn normal_quantile_inverts_the_distribution_function() {
        // scipy.special.ndtri
        for (p, z) in [
            (0.975, 1.959963984540054),
            (0.025, -1.959963984540054),
            (0.5, 0.0),
            (1e-10, -6.361340902404056),
            (0.9999, 3.719016485455709),
        ] {
            assert!((normal_quantile(p) - z).abs() < 1e-12, "{p}");
        }
    }

    // Team means of two groups of ten runs.
    const A: [f64; 10] = [4.2, 3.9, 5.1, 4.4, 4.8, 3.6, 4.0, 4.7, 5.3, 4.1];
    const B: [f64; 10] = [3.1, 4.0, 2.8, 3.5, 4.6, 2.9, 3.3, 3.9, 3.0, 3.7];

    #[test]
    fn bca_interval_matches_scipy_within_monte_carlo_error() {
        // scipy 1.17.1: bootstrap((A, B), lambda x, y, axis=-1: x.mean(axis) - y.mean(axis),
        // n_resamples=200000, method="BCa", confidence_level=0.95, random_state=1)
        // -> (0.4500, 1.3900) (two-digit agreement expected: other random streams)
        let ci = bca_mean_difference(&A, &B, 20_000, 0.95, 5);
        assert!(
            (ci.lo - 0.450).abs() < 0.03 && (ci.hi - 1.390).abs() < 0.03,
            "{ci:?}"
        );
        assert_eq!(ci, bca_mean_difference(&A, &B, 20_000, 0.95, 5));
        // A skewed sample: BCa moves the interval against the percentile one.
        let x = [0.1, 0.2, 0.15, 0.3, 2.5, 0.25];
        let c = bca_mean_difference(&x, &[0.0, 0.0], 20_000, 0.95, 2);
        // scipy: bootstrap((x, [0, 0]), ..., method="BCa") -> (0.175, 1.75); percentile
        // (0.158, 1.358)
        assert!(
            (c.lo - 0.175).abs() < 0.03 && (c.hi - 1.75).abs() < 0.1,
            "{c:?}"
        );
    }

    /// Coverage of the 95 % intervals of the shift at K = 3..10 runs per group, by
    /// simulation (seeded, small): normal and skewed (exponential) values.
    #[test]
    fn intervals_cover_at_small_numbers_of_runs() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut unif = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let reps = 400;
        for k in [3usize, 5, 10] {
            for skewed in [false, true] {
                let mut hl_in = 0;
                let mut hl_level = 0.0;
                let mut bca_in = 0;
                for r in 0..reps {
                    let mut draw = |shift: f64| -> Vec<f64> {
                        (0..k)
                            .map(|_| {
                                let u = unif().max(1e-300);
                                let v = if skewed { -u.ln() } else { normal_quantile(u) };
                                v + shift
                            })
                            .collect()
                    };
                    let (x, y) = (draw(1.0), draw(0.0));
                    let hl = hodges_lehmann_ci(&x, &y, 0.95);
                    hl_level = hl.level;
                    hl_in += usize::from(hl.lo <= 1.0 && 1.0 <= hl.hi);
                    let b = bca_mean_difference(&x, &y, 999, 0.95, r as u64);
                    bca_in += usize::from(b.lo <= 1.0 && 1.0 <= b.hi);
                }
                let hl_cov = hl_in as f64 / reps as f64;
                let bca_cov = bca_in as f64 / reps as f64;
                // Exact: covers at the level it reports (3 SE of 400 draws: 0.045).
                assert!(
                    hl_cov >= hl_level - 0.045,
                    "K = {k}, skewed {skewed}: HL {hl_cov} < {hl_level}"
                );
                // BCa is approximate: it under-covers at 3 vs 3 (said in the docs).
                // BCa is approximate and under-covers at these sizes (measured with this
                // seed: 0.82-0.86 at K = 3, 0.83-0.87 at K = 5, 0.88-0.90 at K = 10);
                // the summaries use the exact interval for their verdicts.
                let floor = if k >= 10 { 0.85 } else { 0.78 };
                assert!(bca_cov >= floor, "K = {k}: BCa {bca_cov}");
                assert!(bca_cov < 0.95 || k >= 10, "K = {k}: BCa {bca_cov}");
                eprintln!(
                    "K = {k} skewed {skewed}: HL {hl_cov} (level {hl_level:.3}), BCa {bca_cov}"
                );
            }
        }
    }

    #[test]
    fn crossed_bootstrap_carries_the_dependence_of_combinations() {
        // Y_ij = a_i + b_j + e_ij with sd(a) = sd(b) = sd(e) = 1: the mean of the K² cells
        // has variance 1/K + 1/K + 1/K² (0.21 at K = 10), not 3/K² (0.03) as if the cells
        // were independent. The crossed interval covers the true mean 0; the naive one,
        // which resamples the K² cells, does not.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut unif = move || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let k = 10;
        let reps = 200;
        let (mut crossed, mut naive, mut width) = (0, 0, 0.0);
        for r in 0..reps {
            let mut n = || normal_quantile(unif());
            let a: Vec<f64> = (0..k).map(|_| n()).collect();
            let b: Vec<f64> = (0..k).map(|_| n()).collect();
            let table: Vec<Vec<f64>> = (0..k)
                .map(|i| (0..k).map(|j| a[i] + b[j] + n()).collect())
                .collect();
            let c = crossed_bootstrap_ci(&[], &table, 999, 0.95, r);
            crossed += usize::from(c.lo <= 0.0 && 0.0 <= c.hi);
            width += (c.hi - c.lo) / reps as f64;
            let cells: Vec<f64> = table.iter().flatten().copied().collect();
            let nv = stats::bootstrap_mean_ci(&cells, 999, 0.95, r);
            naive += usize::from(nv[0] <= 0.0 && 0.0 <= nv[1]);
        }
        let (cc, nc) = (crossed as f64 / reps as f64, naive as f64 / reps as f64);
        assert!(cc >= 0.85, "crossed coverage {cc}");
        assert!(nc <= 0.6, "naive coverage {nc}");
        // Mean width ≈ 2 · 1.96 · sqrt(0.21 · (K−1)/K) ≈ 1.7.
        assert!((1.3..2.0).contains(&width), "width {width}");
        // With a reference group, the interval is of mean(g) − mean(Y).
        let t = vec![vec![1.0, 1.0], vec![1.0, 1.0]];
        let d = crossed_bootstrap_ci(&[3.0, 3.0], &t, 100, 0.95, 1);
        assert_eq!((d.lo, d.hi), (2.0, 2.0));
    }

    #[test]
    fn break_even_finds_a_known_crossing_in_log_budget_and_says_when_there_is_none() {
        let budgets = [1000.0, 2000.0, 5000.0, 10000.0, 20000.0];
        // Every run's curve: 1 + log10(B / 1000) · 2; mean = same. Target 3 at
        // log10(B/1000) = 1: B = 10000 exactly; target 2: B = 1000·10^0.5 = 3162.3.
        let curve: Vec<f64> = budgets
            .iter()
            .map(|b: &f64| 1.0 + 2.0 * (b / 1000.0).log10())
            .collect();
        let runs: Vec<Vec<f64>> = (0..6)
            .map(|k| curve.iter().map(|c| c + 0.1 * (k as f64 - 2.5)).collect())
            .collect();
        // Linear in log budget between 5000 and 10000: 2 is reached at 10^(3.5) between
        // 2000 (1.602) and 5000 (2.398).
        let be = break_even(&budgets, &runs, &[1.9, 2.1], false, 2000, 0.95, 1);
        assert_eq!(be.target, 2.0);
        match be.estimate {
            Reach::At(b) => assert!((b - 10f64.powf(3.5)).abs() < 1e-6, "{b}"),
            r => panic!("{r:?}"),
        }
        let (lo, hi) = (be.lo.budget().unwrap(), be.hi.budget().unwrap());
        assert!(lo < 10f64.powf(3.5) && 10f64.powf(3.5) < hi, "{be:?}");
        assert_eq!(be.share_not_reached, 0.0);
        // Never reached: the curve tops out below the target.
        let never = break_even(&budgets, &runs, &[9.0, 9.5], false, 500, 0.95, 1);
        assert_eq!(
            (never.estimate, never.hi, never.share_not_reached),
            (Reach::NotReached, Reach::NotReached, 1.0)
        );
        // Already there at the smallest budget.
        let below = first_reach(&budgets, &curve, 0.5);
        assert_eq!(below, Reach::AtOrBelow(1000.0));
        // Near the top of the range: some resamples reach it, some do not; the upper
        // bound is then "not reached".
        let edge = break_even(&budgets, &runs, &[3.6, 4.6], true, 2000, 0.95, 2);
        assert!(edge.share_not_reached > 0.025, "{edge:?}");
        assert_eq!(edge.hi, Reach::NotReached);
    }

    #[test]
    fn slope_of_a_line() {
        assert!(close(slope(&[1., 2., 3.], &[2., 4., 6.]), 2.0, 1e-15));
        assert!(slope(&[1., 1.], &[2., 3.]).is_nan());
    }

    #[test]
    fn the_selected_pairs_interval_repeats_the_selection() {
        // Two droppers and two collectors; selection picks D1 and C2 (0-based 0 and 1).
        // Only that pair scores (5 objects in every trial), the others 0: a resample picks
        // D1 when it draws it (probability 1 − (1/2)² = 3/4), C2 likewise, so the picked
        // pair scores 5 with probability 9/16 and 0 with 7/16 — by hand, not from the code.
        let sel_d = [1.0, 0.0];
        let sel_c = [0.0, 1.0];
        let t = |v: f64| vec![v; 10];
        let trials = vec![vec![t(0.0), t(5.0)], vec![t(0.0), t(0.0)]];
        // Quantiles 0.40 and 0.60 (level 0.2): below and above 7/16 = 0.4375.
        let wide = selected_pair_ci(&sel_d, &sel_c, &trials, 10_000, 0.2, 7);
        assert_eq!((wide.lo, wide.hi), (0.0, 5.0));
        // Quantiles 0.47 and 0.53 (level 0.06): both above 7/16 (6 standard errors).
        let narrow = selected_pair_ci(&sel_d, &sel_c, &trials, 10_000, 0.06, 7);
        assert_eq!((narrow.lo, narrow.hi), (5.0, 5.0));
        // The interval over the picked pair's trials alone is a point: it ignores the pick.
        let trials_only = crate::stats::bootstrap_mean_ci(&t(5.0), 10_000, 0.95, 7);
        assert_eq!(trials_only, [5.0, 5.0]);
        // Ties in selection fitness go to the lower run number, as the study's pick: with
        // equal fitness, D1 is picked whenever drawn, and D2 only when drawn twice.
        let tie = selected_pair_ci(&[1.0, 1.0], &[1.0, 0.0], &trials, 10_000, 0.2, 7);
        // C1 picked with probability 3/4, and every pair with C1 scores 0: the 0.6
        // quantile is 0 (P(5) = P(D1) · P(C2) = 3/4 · 1/4 = 3/16).
        assert_eq!((tie.lo, tie.hi), (0.0, 0.0));
        // Trial noise widens it: one pair, selection certain, normal-ish trial scores.
        let noisy = vec![vec![vec![1.0, 2.0, 3.0, 4.0, 5.0]]];
        let n = selected_pair_ci(&[0.0], &[0.0], &noisy, 10_000, 0.95, 3);
        assert!(
            n.lo < 3.0 && n.hi > 3.0 && n.lo >= 1.0 && n.hi <= 5.0,
            "{n:?}"
        );
        // Bad shapes give no interval.
        assert!(selected_pair_ci(&sel_d, &sel_c, &[], 100, 0.95, 1)
            .lo
            .is_nan());
    }

    #[test]
    fn the_reevaluated_pairs_interval_repeats_the_selection_and_the_reevaluation() {
        // Single-robot fitness favours D2 and C1, but the re-evaluation of the four
        // candidate pairs shows D1+C2 best (5 objects in every selection and test trial,
        // the others 0). Both runs of each role are candidates, so a resample picks D1+C2
        // exactly when it draws D1 and C2: probability 3/4 · 3/4 = 9/16, by hand.
        let sel_d = [0.0, 1.0];
        let sel_c = [1.0, 0.0];
        let t = |v: f64| vec![v; 10];
        let table = vec![vec![t(0.0), t(5.0)], vec![t(0.0), t(0.0)]];
        // Candidates in single-robot order (D2, D1) and (C1, C2): re-evaluation [a][b].
        let (droppers, collectors) = (top_candidates(&sel_d, 2), top_candidates(&sel_c, 2));
        assert_eq!(
            (droppers.clone(), collectors.clone()),
            (vec![1, 0], vec![0, 1])
        );
        let reevaluation: Vec<Vec<Vec<f64>>> = droppers
            .iter()
            .map(|&i| collectors.iter().map(|&j| table[i][j].clone()).collect())
            .collect();
        let pick = TwoStagePick {
            dropper_selection: &sel_d,
            collector_selection: &sel_c,
            droppers: &droppers,
            collectors: &collectors,
            reevaluation: &reevaluation,
        };
        let wide = reevaluated_pair_ci(&pick, &table, 10_000, 0.2, 7);
        assert_eq!((wide.lo, wide.hi), (0.0, 5.0));
        let narrow = reevaluated_pair_ci(&pick, &table, 10_000, 0.06, 7);
        assert_eq!((narrow.lo, narrow.hi), (5.0, 5.0));
        // The single-robot pick's interval sees D2 or C1 picked whenever drawn (P(D1+C2)
        // = 1/4 · 1/4): its 0.97 quantile is still 0.
        let single = selected_pair_ci(&sel_d, &sel_c, &table, 10_000, 0.06, 7);
        assert_eq!((single.lo, single.hi), (0.0, 0.0));
        // One candidate each (D2, C1): every resample keeps them (one that misses a
        // candidate is drawn again), so only the picked pair's trials vary.
        let one = TwoStagePick {
            droppers: &[1],
            collectors: &[0],
            reevaluation: &[vec![t(0.0)]],
            ..pick
        };
        let i = reevaluated_pair_ci(&one, &table, 1000, 0.95, 7);
        assert_eq!((i.lo, i.hi), (0.0, 0.0));
        // Bad shapes give no interval.
        let bad = TwoStagePick {
            reevaluation: &[],
            ..pick
        };
        assert!(reevaluated_pair_ci(&bad, &table, 100, 0.95, 1).lo.is_nan());
        // Ties of re-evaluation means go to the first candidate pair.
        assert_eq!(
            best_reevaluated(&[vec![1.0, 2.0], vec![2.0, 0.0]]),
            Some((0, 1))
        );
        assert_eq!(best_reevaluated(&[]), None);
    }
}
