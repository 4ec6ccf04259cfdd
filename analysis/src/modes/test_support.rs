//! Fixtures shared by the unit tests of the `modes` files: polynomials from their roots,
//! canonical realisations, a synthetic longitudinal model with known modes, and spectrum
//! comparisons.

use super::spectrum::sort_spectrum;
use super::Complex;
use nalgebra::DMatrix;

/// nalgebra's complex number, for the residual checks.
pub(crate) type C64 = nalgebra::Complex<f64>;

/// Monic polynomial with the given roots, coefficients from the
/// constant term up: `p(s) = Σ coef[k] s^k`, `coef[n] = 1`.
pub(crate) fn poly_from_roots(roots: &[Complex]) -> Vec<f64> {
    let mut coef = vec![C64::new(1.0, 0.0)];
    for r in roots {
        let r = C64::new(r.re, r.im);
        let mut next = vec![C64::new(0.0, 0.0); coef.len() + 1];
        for (k, &ck) in coef.iter().enumerate() {
            next[k + 1] += ck;
            next[k] -= r * ck;
        }
        coef = next;
    }
    coef.iter()
        .map(|c| {
            assert!(c.im.abs() <= 1e-12 * (1.0 + c.re.abs()));
            c.re
        })
        .collect()
}

pub(crate) fn pair(wn: f64, zeta: f64) -> [Complex; 2] {
    let re = -zeta * wn;
    let im = wn * (1.0 - zeta * zeta).sqrt();
    [Complex::new(re, im), Complex::new(re, -im)]
}

pub(crate) fn real(x: f64) -> Complex {
    Complex::new(x, 0.0)
}

/// Controllable canonical form of `num(s)/den(s)` (`den` monic, degree n,
/// `num` degree < n), coefficients from the constant term up.
pub(crate) fn canonical(num: &[f64], den: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = den.len() - 1;
    assert!(den[n] == 1.0 && num.len() <= n);
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -den[j];
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    let mut c = DMatrix::zeros(1, n);
    for (j, &v) in num.iter().enumerate() {
        c[(0, j)] = v;
    }
    (a, b, c)
}

/// Sorts the expected values with the module's own order and compares
/// them one-to-one with relative tolerance `tol` (relative to `|λ|`).
pub(crate) fn assert_spectrum(got: &[Complex], expected: &[Complex], tol: f64) {
    assert_spectrum_floor(got, expected, tol, 0.0);
}

/// As [`assert_spectrum`], with the error allowed to reach `tol·floor`
/// for values much smaller than `floor`.
pub(crate) fn assert_spectrum_floor(got: &[Complex], expected: &[Complex], tol: f64, floor: f64) {
    let mut expected = expected.to_vec();
    sort_spectrum(&mut expected);
    assert_eq!(
        got.len(),
        expected.len(),
        "got {got:?}, expected {expected:?}"
    );
    for (g, e) in got.iter().zip(&expected) {
        let err = (g.re - e.re).hypot(g.im - e.im);
        assert!(
            err <= tol * e.abs().max(floor).max(f64::MIN_POSITIVE),
            "got {g:?}, expected {e:?} (rel err {:e}); all: {got:?}",
            err / e.abs()
        );
    }
}

pub(crate) fn assert_exact_pairs(values: &[Complex]) {
    let mut k = 0;
    while k < values.len() {
        if values[k].im != 0.0 {
            assert!(values[k].im > 0.0, "{values:?}");
            assert_eq!(values[k + 1], values[k].conj(), "{values:?}");
            k += 2;
        } else {
            k += 1;
        }
    }
}

/// A = T·J·T⁻¹ with J = blkdiag(short period, phugoid, height) and the
/// columns of T chosen so that each block lives in known states.
/// Returns `(A, T, J)`.
pub(crate) fn synthetic_longitudinal(
    sp: [Complex; 2],
    ph: [Complex; 2],
    height: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut j = DMatrix::zeros(5, 5);
    j[(0, 0)] = sp[0].re;
    j[(0, 1)] = sp[0].im;
    j[(1, 0)] = -sp[0].im;
    j[(1, 1)] = sp[0].re;
    j[(2, 2)] = ph[0].re;
    j[(2, 3)] = ph[0].im;
    j[(3, 2)] = -ph[0].im;
    j[(3, 3)] = ph[0].re;
    j[(4, 4)] = height;
    // Eigenvector of σ+iω is t1 + i·t2 (columns 0,1); rows (h, V, γ, θ, q).
    // Short period: θ = 1, q = λθ, a little V, γ and h.
    // Phugoid: γ = θ = 1, V ≈ g/ω per rad (≈ 300), h ≈ 3e4 m per rad,
    // so h would dominate if it were not excluded for pairs.
    // Height: h = 1000 m with a small V and γ.
    #[rustfmt::skip]
    let t = DMatrix::from_row_slice(5, 5, &[
        // sp re,       sp im,       ph re,  ph im,  height
        5.0,            -3.0,        3.0e4,  -2.0e4, 1000.0,
        0.8,            0.3,         300.0,  40.0,   2.0,
        0.05,           0.02,        1.0,    0.1,    -2e-3,
        1.0,            0.0,         0.9,    0.2,    1e-3,
        sp[0].re,       sp[0].im,    ph[0].re * 0.9 - ph[0].im * 0.2,
                                             ph[0].re * 0.2 + ph[0].im * 0.9,
                                                     height * 1e-3,
    ]);
    let t_inv = t.clone().try_inverse().unwrap();
    (&t * &j * t_inv, t, j)
}
