//! Descriptive statistics and the two-sample comparison used in study summaries:
//! quartiles (linear interpolation, as numpy's default), the Mann–Whitney U test (two-sided,
//! normal approximation with tie and continuity corrections, as SciPy's
//! `mannwhitneyu(method="asymptotic")`), the Vargha–Delaney A12 effect size, a seeded
//! percentile-bootstrap confidence interval of a difference in means, the Holm step-down
//! correction, and the smallest p-value a test of given group sizes can reach at all.
//!
//! Study summaries apply these to the unit of replication (one value per team, its mean
//! over its trials), never to pooled trials.

use serde::Serialize;

/// The q-quantile (0 ≤ q ≤ 1) of sorted data by linear interpolation between order
/// statistics (Hyndman–Fan type 7).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Summary of a sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Describe {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// First quartile.
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// Interquartile range q3 − q1.
    pub iqr: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

impl Describe {
    /// Describes `data`.
    pub fn of(data: &[f64]) -> Describe {
        let mut s = data.to_vec();
        s.sort_by(f64::total_cmp);
        let (q1, q3) = (quantile(&s, 0.25), quantile(&s, 0.75));
        Describe {
            n: s.len(),
            mean: s.iter().sum::<f64>() / s.len().max(1) as f64,
            median: quantile(&s, 0.5),
            q1,
            q3,
            iqr: q3 - q1,
            min: s.first().copied().unwrap_or(f64::NAN),
            max: s.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// Result of a two-sided Mann–Whitney U test of samples x and y.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MannWhitney {
    /// U statistic of x (number of (x, y) pairs with x > y, ties counting ½).
    pub u_x: f64,
    /// U statistic of y (= m·n − u_x).
    pub u_y: f64,
    /// Standardised statistic (tie- and continuity-corrected).
    pub z: f64,
    /// Two-sided p-value from the normal approximation.
    pub p_value: f64,
}

/// Mid-ranks (1-based) of the pooled sample, and the tie-correction term Σ(t³ − t).
fn ranks(pooled: &[f64]) -> (Vec<f64>, f64) {
    let mut idx: Vec<usize> = (0..pooled.len()).collect();
    idx.sort_by(|&a, &b| pooled[a].total_cmp(&pooled[b]));
    let mut r = vec![0.0; pooled.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && pooled[idx[j + 1]] == pooled[idx[i]] {
            j += 1;
        }
        let mid = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = mid;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        i = j + 1;
    }
    (r, ties)
}

/// Two-sided Mann–Whitney U test (normal approximation with tie correction and continuity
/// correction). Empty samples give NaN; samples with no spread give p = 1.
pub fn mann_whitney(x: &[f64], y: &[f64]) -> MannWhitney {
    let (m, n) = (x.len() as f64, y.len() as f64);
    if x.is_empty() || y.is_empty() {
        return MannWhitney {
            u_x: f64::NAN,
            u_y: f64::NAN,
            z: f64::NAN,
            p_value: f64::NAN,
        };
    }
    let pooled: Vec<f64> = x.iter().chain(y).copied().collect();
    let (r, ties) = ranks(&pooled);
    let rx: f64 = r[..x.len()].iter().sum();
    let u_x = rx - m * (m + 1.0) / 2.0;
    let u_y = m * n - u_x;
    let total = m + n;
    let mu = m * n / 2.0;
    let var = m * n / 12.0 * ((total + 1.0) - ties / (total * (total - 1.0)));
    if var <= 0.0 {
        return MannWhitney {
            u_x,
            u_y,
            z: 0.0,
            p_value: 1.0,
        };
    }
    let u = u_x.max(u_y);
    let z = ((u - mu - 0.5) / var.sqrt()).max(0.0);
    let p = (libm::erfc(z / std::f64::consts::SQRT_2)).min(1.0);
    let signed = if u_x >= u_y { z } else { -z };
    MannWhitney {
        u_x,
        u_y,
        z: signed,
        p_value: p,
    }
}

/// Vargha–Delaney A12: the probability that a random x exceeds a random y, ties counting ½
/// (0.5 = no effect; 0.56 / 0.64 / 0.71 are the conventional small / medium / large).
pub fn a12(x: &[f64], y: &[f64]) -> f64 {
    if x.is_empty() || y.is_empty() {
        return f64::NAN;
    }
    let mut wins = 0.0;
    for a in x {
        for b in y {
            wins += if a > b {
                1.0
            } else if a == b {
                0.5
            } else {
                0.0
            };
        }
    }
    wins / (x.len() * y.len()) as f64
}

/// Conventional label of an A12 effect size.
pub fn a12_magnitude(a: f64) -> &'static str {
    let d = (a - 0.5).abs();
    if d < 0.06 {
        "negligible"
    } else if d < 0.14 {
        "small"
    } else if d < 0.21 {
        "medium"
    } else {
        "large"
    }
}

/// The mean of `v`: its sum over its length (NaN when empty).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Percentile-bootstrap confidence interval (`level`, e.g. 0.95) of mean(x) − mean(y):
/// `resamples` times, both samples are resampled with replacement (independently) and the
/// difference of their means is taken; the interval is the (1 ± level)/2 quantiles
/// (linear interpolation) of those differences. Deterministic: the resampling stream is
/// ChaCha8 seeded with `seed`, indices drawn by a fixed multiply-shift of `next_u64` (so
/// the interval does not change with the `rand` version). Empty samples give NaN.
pub fn bootstrap_mean_difference_ci(
    x: &[f64],
    y: &[f64],
    resamples: usize,
    level: f64,
    seed: u64,
) -> [f64; 2] {
    use rand::{Rng, SeedableRng};
    if x.is_empty() || y.is_empty() || resamples == 0 {
        return [f64::NAN, f64::NAN];
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut pick = |n: usize| ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize;
    let mut mean_of =
        |v: &[f64]| (0..v.len()).map(|_| v[pick(v.len())]).sum::<f64>() / v.len() as f64;
    let mut diffs: Vec<f64> = (0..resamples).map(|_| mean_of(x) - mean_of(y)).collect();
    diffs.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    [quantile(&diffs, tail), quantile(&diffs, 1.0 - tail)]
}

/// Percentile-bootstrap confidence interval (`level`) of mean(x), resampled as in
/// [`bootstrap_mean_difference_ci`] (same seeded stream and index draw). A single value
/// gives the degenerate interval [x, x]; an empty sample NaN.
pub fn bootstrap_mean_ci(x: &[f64], resamples: usize, level: f64, seed: u64) -> [f64; 2] {
    use rand::{Rng, SeedableRng};
    if x.is_empty() || resamples == 0 {
        return [f64::NAN, f64::NAN];
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = x.len();
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| {
            (0..n)
                .map(|_| x[((u128::from(rng.next_u64()) * n as u128) >> 64) as usize])
                .sum::<f64>()
                / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let tail = (1.0 - level) / 2.0;
    [quantile(&means, tail), quantile(&means, 1.0 - tail)]
}

/// Holm's step-down adjusted p-values, in the input order: sort ascending, multiply the
/// i-th smallest (0-based) by (m − i), carry the running maximum, cap at 1. NaN p-values
/// (comparisons that could not be made) stay NaN and do not count in m.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    idx.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let m = idx.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (rank, &i) in idx.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The smallest two-sided p-value [`mann_whitney`] can give for groups of `m` and `n`
/// values (complete separation, no ties). When it is ≥ 0.05 the test cannot find a
/// significant difference whatever the data (3 vs 3 runs: 0.081).
pub fn min_mann_whitney_p(m: usize, n: usize) -> f64 {
    let x: Vec<f64> = (0..m).map(|i| i as f64).collect();
    let y: Vec<f64> = (0..n).map(|i| (m + i) as f64).collect();
    mann_whitney(&x, &y).p_value
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference values from SciPy 1.x:
    // scipy.stats.mannwhitneyu(x, y, alternative="two-sided", method="asymptotic",
    // use_continuity=True) and numpy.percentile (linear).

    #[test]
    fn mann_whitney_matches_scipy_without_ties() {
        let t = mann_whitney(&[1., 2., 3., 4., 5.], &[6., 7., 8., 9., 10.]);
        assert_eq!(t.u_x, 0.0);
        assert_eq!(t.u_y, 25.0);
        assert!(
            (t.p_value - 0.012185780355344813).abs() < 1e-12,
            "{}",
            t.p_value
        );
        assert!(t.z < 0.0);
    }

    #[test]
    fn mann_whitney_matches_scipy_with_ties() {
        let t = mann_whitney(&[3., 4., 2., 6., 2., 5.], &[9., 7., 5., 10., 6., 8.]);
        assert_eq!(t.u_x, 2.0);
        assert!(
            (t.p_value - 0.012591911490379705).abs() < 1e-12,
            "{}",
            t.p_value
        );
        let x = [2., 2., 3., 3., 3., 4., 4., 5., 6., 6.];
        let y = [3., 4., 4., 5., 5., 5., 6., 6., 7., 7.];
        let t = mann_whitney(&x, &y);
        assert_eq!(t.u_x, 24.0);
        assert!(
            (t.p_value - 0.05013676858855358).abs() < 1e-12,
            "{}",
            t.p_value
        );
        // Symmetry: swapping the samples swaps U and keeps p.
        let s = mann_whitney(&y, &x);
        assert_eq!(s.u_x, 76.0);
        assert_eq!(s.p_value, t.p_value);
    }

    #[test]
    fn identical_constant_samples_give_p_one() {
        let t = mann_whitney(&[1., 1., 1.], &[1., 1., 1.]);
        assert_eq!((t.u_x, t.p_value), (4.5, 1.0));
    }

    #[test]
    fn a12_known_values() {
        assert_eq!(a12(&[6., 7.], &[1., 2.]), 1.0);
        assert_eq!(a12(&[1., 2.], &[6., 7.]), 0.0);
        assert_eq!(a12(&[1., 1.], &[1., 1.]), 0.5);
        // U_x / (m n) = 2 / 36 for the SciPy example above.
        assert!(
            (a12(&[3., 4., 2., 6., 2., 5.], &[9., 7., 5., 10., 6., 8.]) - 2.0 / 36.0).abs() < 1e-15
        );
        assert_eq!(a12_magnitude(0.5), "negligible");
        assert_eq!(a12_magnitude(0.8), "large");
        assert_eq!(a12_magnitude(0.38), "small");
    }

    #[test]
    fn quartiles_match_numpy_linear() {
        let d = Describe::of(&[1., 2., 3., 4., 5., 6., 7., 8., 9., 10.]);
        assert_eq!((d.q1, d.median, d.q3), (3.25, 5.5, 7.75));
        let d = Describe::of(&[3., 1., 4., 1., 5., 9., 2., 6.]);
        assert_eq!((d.q1, d.median, d.q3, d.iqr), (1.75, 3.5, 5.25, 3.5));
        assert_eq!((d.min, d.max, d.mean, d.n), (1.0, 9.0, 31.0 / 8.0, 8));
    }

    // Team means of two groups of ten runs (the unit of replication of a study).
    const TEAMS_A: [f64; 10] = [4.2, 3.9, 5.1, 4.4, 4.8, 3.6, 4.0, 4.7, 5.3, 4.1];
    const TEAMS_B: [f64; 10] = [3.1, 4.0, 2.8, 3.5, 4.6, 2.9, 3.3, 3.9, 3.0, 3.7];

    #[test]
    fn team_level_mann_whitney_and_a12_match_scipy() {
        // scipy.stats.mannwhitneyu(TEAMS_A, TEAMS_B, alternative="two-sided",
        // method="asymptotic", use_continuity=True) -> statistic 89.0, p 0.0035852853678737984
        let t = mann_whitney(&TEAMS_A, &TEAMS_B);
        assert_eq!(t.u_x, 89.0);
        assert!(
            (t.p_value - 0.0035852853678737984).abs() < 1e-12,
            "{}",
            t.p_value
        );
        assert_eq!(a12(&TEAMS_A, &TEAMS_B), 89.0 / 100.0);
    }

    #[test]
    fn bootstrap_ci_matches_scipy_within_monte_carlo_error_and_is_seeded() {
        // scipy.stats.bootstrap((TEAMS_A, TEAMS_B), lambda x, y, axis=-1: np.mean(x, axis=axis)
        // - np.mean(y, axis=axis), n_resamples=100000, method="percentile",
        // confidence_level=0.95, paired=False, random_state=1) -> (0.46, 1.39); the point
        // estimate is 0.93. Different random streams: agreement within Monte Carlo error.
        let ci = bootstrap_mean_difference_ci(&TEAMS_A, &TEAMS_B, 10_000, 0.95, 7);
        assert!(
            (ci[0] - 0.46).abs() < 0.04 && (ci[1] - 1.39).abs() < 0.04,
            "{ci:?}"
        );
        assert_eq!(
            ci,
            bootstrap_mean_difference_ci(&TEAMS_A, &TEAMS_B, 10_000, 0.95, 7)
        );
        assert_ne!(
            ci,
            bootstrap_mean_difference_ci(&TEAMS_A, &TEAMS_B, 10_000, 0.95, 8)
        );
        // Swapping the groups mirrors the interval (up to resampling noise).
        let m = bootstrap_mean_difference_ci(&TEAMS_B, &TEAMS_A, 10_000, 0.95, 7);
        assert!(
            (m[0] + 1.39).abs() < 0.04 && (m[1] + 0.46).abs() < 0.04,
            "{m:?}"
        );
        assert!(bootstrap_mean_difference_ci(&[], &TEAMS_A, 10, 0.95, 1)[0].is_nan());
    }

    #[test]
    fn bootstrap_ci_of_a_mean_matches_scipy_within_monte_carlo_error() {
        // scipy.stats.bootstrap((TEAMS_A,), np.mean, n_resamples=100000,
        // method="percentile", confidence_level=0.95, random_state=1) -> (4.09, 4.74)
        let ci = bootstrap_mean_ci(&TEAMS_A, 10_000, 0.95, 3);
        assert!(
            (ci[0] - 4.09).abs() < 0.04 && (ci[1] - 4.74).abs() < 0.04,
            "{ci:?}"
        );
        assert_eq!(bootstrap_mean_ci(&[2.5], 100, 0.95, 3), [2.5, 2.5]);
    }

    #[test]
    fn holm_adjusts_step_down_in_input_order() {
        // By hand: sorted 0.005·4 = 0.02, 0.01·3 = 0.03, 0.03·2 = 0.06, max(0.04·1, 0.06).
        let h = holm(&[0.01, 0.04, 0.03, 0.005]);
        let want = [0.03, 0.06, 0.06, 0.02];
        for (a, b) in h.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{h:?}");
        }
        assert_eq!(holm(&[0.6, 0.7]), [1.0, 1.0]);
        let n = holm(&[f64::NAN, 0.02]);
        assert!(n[0].is_nan() && n[1] == 0.02);
    }

    #[test]
    fn smallest_reachable_p_matches_scipy() {
        // scipy.stats.mannwhitneyu(range(m), range(m, m + n), alternative="two-sided",
        // method="asymptotic").pvalue
        for (m, n, p) in [
            (3, 3, 0.08085559837005224),
            (4, 4, 0.03038282197657749),
            (10, 10, 0.00018267179110955002),
            (3, 9, 0.016230048574613354),
        ] {
            let got = min_mann_whitney_p(m, n);
            assert!((got - p).abs() < 1e-12, "{m} vs {n}: {got}");
        }
    }
}
