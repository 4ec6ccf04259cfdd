//! Exact (power-of-two) diagonal balancing, LAPACK `dgebal`-style.
//!
//! Written here because no crate on the stack offers it: faer 0.24 computes eigenvalues
//! (real Schur) and generalised eigenvalues (QZ) of the matrix it is given, without
//! balancing it first, and nalgebra has neither a balancing routine nor a generalised
//! eigensolver. The longitudinal models mix metres, m/s and radians (entries from ~1e-6
//! to ~1e3), so unbalanced they lose digits in the slow modes and zeros.

use nalgebra::DMatrix;

/// Balances `a` in place by a diagonal similarity with power-of-two entries
/// (so no rounding error is introduced), following LAPACK `dgebal`
/// (version ≥ 3.5, 2-norms, without the permutation step): afterwards
/// `a_new = D⁻¹·a_old·D` with `D = diag(returned scales)`. Eigenvectors of
/// the original matrix are `D·w` for eigenvectors `w` of the balanced one.
pub(super) fn balance(a: &mut DMatrix<f64>) -> Vec<f64> {
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    const MAX_SWEEPS: usize = 100;
    let n = a.nrows();
    let mut scale = vec![1.0; n];
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;

    for _ in 0..MAX_SWEEPS {
        let mut converged = true;
        for (i, scale_i) in scale.iter_mut().enumerate() {
            let mut c = a.column(i).norm();
            let mut r = a.row(i).norm();
            let mut ca = a.column(i).amax();
            let mut ra = a.row(i).amax();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f: f64 = 1.0;
            let mut g = r / RADIX;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= RADIX;
                c *= RADIX;
                ca *= RADIX;
                r /= RADIX;
                g /= RADIX;
                ra /= RADIX;
            }
            g = c / RADIX;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= RADIX;
                c /= RADIX;
                g /= RADIX;
                ca /= RADIX;
                r *= RADIX;
                ra *= RADIX;
            }
            if c + r >= FACTOR * s {
                continue;
            }
            if f < 1.0 && *scale_i < 1.0 && f * *scale_i <= sfmin1 {
                continue;
            }
            if f > 1.0 && *scale_i > 1.0 && *scale_i >= sfmax1 / f {
                continue;
            }
            converged = false;
            *scale_i *= f;
            a.row_mut(i).scale_mut(1.0 / f);
            a.column_mut(i).scale_mut(f);
        }
        if converged {
            break;
        }
    }
    scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balancing_is_an_exact_similarity() {
        let mut a =
            DMatrix::from_row_slice(3, 3, &[1.0, 1e6, 0.0, 1e-6, 2.0, 3e4, 0.0, 1e-5, -1.0]);
        let original = a.clone();
        let scale = balance(&mut a);
        for i in 0..3 {
            assert_eq!(scale[i].log2().fract(), 0.0);
            for j in 0..3 {
                assert_eq!(a[(i, j)], original[(i, j)] * scale[j] / scale[i]);
            }
        }
        assert!(a.amax() < 1e4);
    }
}
