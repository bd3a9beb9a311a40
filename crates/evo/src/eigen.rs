//! Eigendecomposition of a real symmetric matrix, for CMA-ES (`crate::cmaes`).
//!
//! Householder reduction to tridiagonal form and the implicit QL algorithm (the EISPACK
//! routines `tred2` and `tql2`, in the public-domain form of JAMA). Plain `f64` loops in a
//! fixed order: the result is a pure function of the matrix (no threads, no randomness),
//! so a run that recomputes it after a resume gets the same bits. Never does IO.

/// Eigenvalues and eigenvectors of a symmetric `n × n` matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricEigen {
    /// Eigenvalues (in the order the algorithm leaves them; not sorted).
    pub values: Vec<f64>,
    /// Eigenvectors as columns, row-major: `vectors[i * n + k]` is component `i` of
    /// eigenvector `k`.
    pub vectors: Vec<f64>,
}

/// The eigendecomposition of the symmetric matrix `a` (`n × n`, row-major; only its
/// lower triangle is read).
///
/// # Panics
/// If `a.len() != n * n`.
pub fn symmetric_eigen(a: &[f64], n: usize) -> SymmetricEigen {
    assert_eq!(a.len(), n * n, "a square matrix");
    if n == 0 {
        return SymmetricEigen {
            values: Vec::new(),
            vectors: Vec::new(),
        };
    }
    let mut v: Vec<f64> = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            v[i * n + j] = a[i * n + j];
            v[j * n + i] = a[i * n + j];
        }
    }
    let mut d = vec![0.0; n];
    let mut e = vec![0.0; n];
    tred2(n, &mut v, &mut d, &mut e);
    tql2(n, &mut v, &mut d, &mut e);
    SymmetricEigen {
        values: d,
        vectors: v,
    }
}

/// Householder tridiagonalisation: `v` holds the matrix on entry and the orthogonal
/// transformation on exit; `d`, `e` the diagonal and sub-diagonal.
fn tred2(n: usize, v: &mut [f64], d: &mut [f64], e: &mut [f64]) {
    let at = |i: usize, j: usize| i * n + j;
    for j in 0..n {
        d[j] = v[at(n - 1, j)];
    }
    for i in (1..n).rev() {
        let mut scale = 0.0;
        let mut h = 0.0;
        for dk in d.iter().take(i) {
            scale += dk.abs();
        }
        if scale == 0.0 {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = v[at(i - 1, j)];
                v[at(i, j)] = 0.0;
                v[at(j, i)] = 0.0;
            }
        } else {
            for dk in d.iter_mut().take(i) {
                *dk /= scale;
                h += *dk * *dk;
            }
            let mut f = d[i - 1];
            let mut g = h.sqrt();
            if f > 0.0 {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for ej in e.iter_mut().take(i) {
                *ej = 0.0;
            }
            for j in 0..i {
                f = d[j];
                v[at(j, i)] = f;
                g = e[j] + v[at(j, j)] * f;
                for k in j + 1..i {
                    g += v[at(k, j)] * d[k];
                    e[k] += v[at(k, j)] * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for j in 0..i {
                e[j] /= h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                for k in j..i {
                    v[at(k, j)] -= f * e[k] + g * d[k];
                }
                d[j] = v[at(i - 1, j)];
                v[at(i, j)] = 0.0;
            }
        }
        d[i] = h;
    }
    for i in 0..n - 1 {
        v[at(n - 1, i)] = v[at(i, i)];
        v[at(i, i)] = 1.0;
        let h = d[i + 1];
        if h != 0.0 {
            for k in 0..=i {
                d[k] = v[at(k, i + 1)] / h;
            }
            for j in 0..=i {
                let mut g = 0.0;
                for k in 0..=i {
                    g += v[at(k, i + 1)] * v[at(k, j)];
                }
                for k in 0..=i {
                    v[at(k, j)] -= g * d[k];
                }
            }
        }
        for k in 0..=i {
            v[at(k, i + 1)] = 0.0;
        }
    }
    for j in 0..n {
        d[j] = v[at(n - 1, j)];
        v[at(n - 1, j)] = 0.0;
    }
    v[at(n - 1, n - 1)] = 1.0;
    e[0] = 0.0;
}

/// Implicit QL iterations on the tridiagonal matrix (`d`, `e`), accumulating the
/// rotations into `v`.
fn tql2(n: usize, v: &mut [f64], d: &mut [f64], e: &mut [f64]) {
    let at = |i: usize, j: usize| i * n + j;
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    let mut f = 0.0;
    let mut tst1: f64 = 0.0;
    let eps = f64::EPSILON;
    for l in 0..n {
        tst1 = tst1.max(d[l].abs() + e[l].abs());
        let mut m = l;
        while m < n - 1 && e[m].abs() > eps * tst1 {
            m += 1;
        }
        if m > l {
            // At most 30 n sweeps (the algorithm needs about 2 per eigenvalue); a matrix
            // with non-finite entries leaves the loop at once.
            for _ in 0..30 * n {
                let mut g = d[l];
                let mut p = (d[l + 1] - g) / (2.0 * e[l]);
                let mut r = p.hypot(1.0);
                if p < 0.0 {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for di in d.iter_mut().skip(l + 2) {
                    *di -= h;
                }
                f += h;
                p = d[m];
                let mut c = 1.0;
                let mut c2 = c;
                let mut c3 = c;
                let el1 = e[l + 1];
                let mut s = 0.0;
                let mut s2 = 0.0;
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = p.hypot(e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    for k in 0..n {
                        h = v[at(k, i + 1)];
                        v[at(k, i + 1)] = s * v[at(k, i)] + c * h;
                        v[at(k, i)] = c * v[at(k, i)] - s * h;
                    }
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                // Converged (or not a number: stop rather than iterate on NaN).
                if e[l].abs().partial_cmp(&(eps * tst1)) != Some(std::cmp::Ordering::Greater) {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// ‖A V − V Λ‖ and ‖VᵀV − I‖ over every entry.
    fn residuals(a: &[f64], n: usize, e: &SymmetricEigen) -> (f64, f64) {
        let (mut av, mut orth) = (0.0f64, 0.0f64);
        for i in 0..n {
            for k in 0..n {
                let s: f64 = (0..n).map(|j| a[i * n + j] * e.vectors[j * n + k]).sum();
                av = av.max((s - e.values[k] * e.vectors[i * n + k]).abs());
                let o: f64 = (0..n)
                    .map(|j| e.vectors[j * n + i] * e.vectors[j * n + k])
                    .sum();
                orth = orth.max((o - if i == k { 1.0 } else { 0.0 }).abs());
            }
        }
        (av, orth)
    }

    #[test]
    fn a_two_by_two_matrix_by_hand() {
        // [[2, 1], [1, 2]] has eigenvalues 1 and 3 with eigenvectors (1, −1)/√2, (1, 1)/√2.
        let e = symmetric_eigen(&[2.0, 1.0, 1.0, 2.0], 2);
        let mut vals = e.values.clone();
        vals.sort_by(f64::total_cmp);
        assert!((vals[0] - 1.0).abs() < 1e-14 && (vals[1] - 3.0).abs() < 1e-14);
        let (av, orth) = residuals(&[2.0, 1.0, 1.0, 2.0], 2, &e);
        assert!(av < 1e-14 && orth < 1e-14);
    }

    #[test]
    fn random_covariances_decompose_exactly_and_deterministically() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in [1, 3, 10, 60] {
            // A = G Gᵀ / n + diag: symmetric positive definite, like a covariance.
            let g: Vec<f64> = (0..n * n)
                .map(|_| StandardNormal.sample(&mut rng))
                .collect();
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] = (0..n).map(|k| g[i * n + k] * g[j * n + k]).sum::<f64>()
                        / n as f64
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            let e = symmetric_eigen(&a, n);
            let (av, orth) = residuals(&a, n, &e);
            assert!(av < 1e-11 && orth < 1e-12, "n {n}: {av} {orth}");
            assert!(e.values.iter().all(|&v| v > 0.0));
            // Trace = sum of eigenvalues.
            let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
            assert!((tr - e.values.iter().sum::<f64>()).abs() < 1e-10 * tr);
            assert_eq!(symmetric_eigen(&a, n), e);
        }
    }

    #[test]
    fn diagonal_and_degenerate_matrices() {
        let e = symmetric_eigen(&[4.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 3);
        let mut vals = e.values.clone();
        vals.sort_by(f64::total_cmp);
        assert_eq!(vals, vec![1.0, 1.0, 4.0]);
        // A NaN entry ends the iteration instead of looping.
        let e = symmetric_eigen(&[f64::NAN, 1.0, 1.0, 2.0], 2);
        assert_eq!(e.values.len(), 2);
    }
}
