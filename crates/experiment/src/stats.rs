//! Descriptive statistics and the two-sample comparison used in study summaries:
//! quartiles (linear interpolation, as numpy's default), the Mann–Whitney U test (two-sided,
//! normal approximation with tie and continuity corrections, as SciPy's
//! `mannwhitneyu(method="asymptotic")`) and the Vargha–Delaney A12 effect size.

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
}
