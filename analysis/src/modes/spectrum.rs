//! Eigenvalues of a real matrix (faer's real Schur form after an exact balancing), the
//! order every returned spectrum is sorted in, and the exact pairing of complex conjugates.

use super::balance::balance;
use super::{check_finite, check_square, to_faer, Complex, LinearError};
use nalgebra::DMatrix;

/// Eigenvalues of the square real matrix `a`.
///
/// The matrix is balanced by an exact power-of-two diagonal similarity
/// (LAPACK `gebal`-style scaling, no permutation) and then handed to faer's
/// real Schur eigenvalue solver. Complex eigenvalues come in exact conjugate
/// pairs (any tiny asymmetry between partners is averaged away). The result
/// is sorted by `|λ|` descending, then `im` descending, then `re`
/// descending, so a pair is listed as `λ`, `conj(λ)` with `im > 0` first.
///
/// Errors: [`LinearError::Dimension`] if `a` is not square,
/// [`LinearError::NonFinite`] for NaN/inf entries,
/// [`LinearError::Decomposition`] if the QR iteration does not converge.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex>, LinearError> {
    check_square(a, "A")?;
    check_finite(a, "A")?;
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    let mut balanced = a.clone();
    balance(&mut balanced);
    let values = to_faer(&balanced)
        .eigenvalues()
        .map_err(|e| LinearError::Decomposition(format!("eigenvalues of A: {e:?}")))?;
    let mut values: Vec<Complex> = values.iter().map(|z| Complex::new(z.re, z.im)).collect();
    symmetrise_conjugates(&mut values);
    sort_spectrum(&mut values);
    Ok(values)
}

/// Total order used for every returned spectrum: `|λ|` descending, then
/// `im` descending, then `re` descending.
pub(super) fn spectrum_order(x: &Complex, y: &Complex) -> std::cmp::Ordering {
    y.abs()
        .total_cmp(&x.abs())
        .then(y.im.total_cmp(&x.im))
        .then(y.re.total_cmp(&x.re))
}

pub(super) fn sort_spectrum(values: &mut [Complex]) {
    values.sort_by(spectrum_order);
}

/// Pairs each value having `im > 0` with the closest unused value having
/// `im < 0` (if it is within a relative `√ε`-sized distance of the
/// conjugate) and replaces both by the exact conjugate pair of their mean.
/// Returns, per index, the index of its partner.
pub(super) fn symmetrise_conjugates(values: &mut [Complex]) -> Vec<Option<usize>> {
    let n = values.len();
    let mut partner = vec![None; n];
    let tol = 64.0 * f64::EPSILON.sqrt();
    for i in 0..n {
        if values[i].im <= 0.0 || partner[i].is_some() {
            continue;
        }
        let target = values[i].conj();
        let dist = |z: &Complex| (z.re - target.re).hypot(z.im - target.im);
        let best = (0..n)
            .filter(|&j| partner[j].is_none() && values[j].im < 0.0)
            .min_by(|&j, &k| dist(&values[j]).total_cmp(&dist(&values[k])));
        if let Some(j) = best {
            if dist(&values[j]) <= tol * values[i].abs() {
                let re = 0.5 * (values[i].re + values[j].re);
                let im = 0.5 * (values[i].im - values[j].im);
                values[i] = Complex::new(re, im);
                values[j] = Complex::new(re, -im);
                partner[i] = Some(j);
                partner[j] = Some(i);
            }
        }
    }
    partner
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::test_support::*;

    #[test]
    fn companion_matrix_eigenvalues_spread_magnitudes() {
        let mut roots = Vec::new();
        roots.extend(pair(3.0, 0.05));
        roots.extend(pair(0.02, 0.1));
        roots.push(real(-1e-4));
        roots.push(real(0.4));
        let coef = poly_from_roots(&roots);
        let (a, _, _) = canonical(&[], &coef);
        let got = eigenvalues(&a).unwrap();
        assert_spectrum(&got, &roots, 1e-7);
        assert_exact_pairs(&got);
        // Ordering: |λ| descending, the im > 0 member of a pair first.
        assert!(got[0].im > 0.0 && (got[0].abs() - 3.0).abs() < 1e-9);
        assert!((got[5].re + 1e-4).abs() < 1e-10);
    }

    #[test]
    fn block_diagonal_eigenvalues() {
        let mut a = DMatrix::zeros(7, 7);
        // [[σ, ω], [−ω, σ]] has eigenvalues σ ± iω.
        a[(0, 0)] = -0.5;
        a[(0, 1)] = 2.0;
        a[(1, 0)] = -2.0;
        a[(1, 1)] = -0.5;
        a[(2, 2)] = 1e-3;
        a[(2, 3)] = 0.02;
        a[(3, 2)] = -0.02;
        a[(3, 3)] = 1e-3;
        // Upper-triangular 3×3 block: eigenvalues on its diagonal.
        a[(4, 4)] = -7.0;
        a[(4, 5)] = 100.0;
        a[(4, 6)] = -3.0;
        a[(5, 5)] = 2.0;
        a[(5, 6)] = 40.0;
        a[(6, 6)] = -2e-5;
        let expected = [
            Complex::new(-0.5, 2.0),
            Complex::new(-0.5, -2.0),
            Complex::new(1e-3, 0.02),
            Complex::new(1e-3, -0.02),
            real(-7.0),
            real(2.0),
            real(-2e-5),
        ];
        let got = eigenvalues(&a).unwrap();
        assert_spectrum(&got, &expected, 1e-10);
        assert_exact_pairs(&got);
        assert_eq!(got[0], real(-7.0));
        assert!(got[1].im > 0.0);
    }

    #[test]
    fn eigenvalue_order_is_deterministic_for_ties() {
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-1.0, 1.0, 0.5]));
        let got = eigenvalues(&a).unwrap();
        assert_eq!(got, vec![real(1.0), real(-1.0), real(0.5)]);
        assert!(eigenvalues(&DMatrix::zeros(0, 0)).unwrap().is_empty());
    }
}
