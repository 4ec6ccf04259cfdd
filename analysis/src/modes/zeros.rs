//! Transmission zeros of a square system: the Rosenbrock pencil, its balancing, the
//! Emami-Naeini–Van Dooren reduction that removes the infinite zeros, and QZ.
//!
//! Why this is written here: no crate on the stack computes system zeros. faer 0.24 has
//! the generalised eigenvalue problem (QZ, `generalized_eigen`) but neither the
//! system-zero reduction (Emami-Naeini & Van Dooren, *Automatica* 18, 1982, the algorithm
//! behind SLICOT's `AB08ND` and MATLAB's `tzero`) nor pencil balancing; nalgebra has no
//! generalised eigensolver at all; and there is no maintained Rust binding of SLICOT.
//! Handing the raw pencil to QZ is not enough: an output of relative degree ≥ 2 makes the
//! infinite eigenvalue defective, and it comes back as a spurious large finite "zero".

use super::balance::balance;
use super::spectrum::{sort_spectrum, symmetrise_conjugates};
use super::{check_finite, check_square, to_faer, Complex, LinearError};
use nalgebra::DMatrix;

/// Relative threshold for infinite generalised eigenvalues in
/// [`transmission_zeros`] (a safety net: the reduction there normally
/// removes them all before QZ). The pair `(α, β)` is discarded as infinite
/// when `|β|·‖M‖_F <= INFINITE_ZERO_REL_TOL·|α|`, i.e. when the would-be zero
/// `|α/β|` exceeds `‖M‖_F / INFINITE_ZERO_REL_TOL`, where `M` is the balanced
/// Rosenbrock matrix `[A B; C D]`. A finite zero that large is numerically
/// indistinguishable from infinity.
pub const INFINITE_ZERO_REL_TOL: f64 = 1e-8;

/// Relative rank tolerance used by [`transmission_zeros`] when it removes
/// the infinite zeros: singular values `<= ZERO_RANK_REL_TOL·‖M‖_F` (with `M`
/// the balanced Rosenbrock matrix) count as zero.
pub const ZERO_RANK_REL_TOL: f64 = 1e-12;

/// Transmission (invariant) zeros of the square system `(A, B, C, D)`:
/// `A` n×n, `B` n×m, `C` m×n, `D` m×m (as many outputs as inputs, m ≥ 1).
///
/// The zeros are the finite generalised eigenvalues of the Rosenbrock pencil
/// `M − sN`, `M = [A B; C D]`, `N = [I 0; 0 0]`. They are computed in three
/// steps:
///
/// 1. *Balancing.* `M` is balanced by an exact power-of-two diagonal
///    similarity `diag(T, S)⁻¹·M·diag(T, S)`: a state similarity
///    (`A → T⁻¹AT`, `B → T⁻¹B·S`, `C → S⁻¹·C·T`) combined with a reciprocal
///    input/output scaling. It leaves `N` and the zeros unchanged and evens
///    out states in metres next to states in radians.
/// 2. *Removal of the infinite zeros* (Emami-Naeini & Van Dooren, 1982):
///    orthogonal (SVD-based) reductions of the system and of its dual
///    shrink it to one with the same finite zeros and an invertible `D`.
///    Rank decisions treat singular values `<= ZERO_RANK_REL_TOL·‖M‖_F` as
///    zero. Without this step, an output of relative degree ≥ 2 gives the QZ
///    algorithm a defective infinite eigenvalue, which after any dense state
///    transformation comes back as a spurious large finite "zero" and spoils
///    the accuracy of the true ones.
/// 3. *QZ.* With `[C D]·W = [0 D̂]` (orthogonal `W`), the zeros are the
///    generalised eigenvalues of the regular `n_f×n_f` pencil
///    `([A B]·W₁, [I 0]·W₁)`, computed with faer's `generalized_eigen`.
///    As a safety net, any infinite eigenvalue left there is dropped by the
///    relative test described at [`INFINITE_ZERO_REL_TOL`].
///
/// For a minimal realisation these are exactly the transmission zeros (for
/// SISO, the roots of the transfer-function numerator); for a non-minimal
/// one the result also contains the input/output decoupling zeros
/// (uncontrollable or unobservable modes). Sorted and conjugate-paired as in
/// [`eigenvalues`](super::eigenvalues).
///
/// Errors: [`LinearError::Dimension`] naming the offending matrix and its
/// shape; [`LinearError::NonFinite`]; [`LinearError::Decomposition`] if an
/// SVD or the QZ iteration does not converge, or if the system's transfer
/// matrix is rank deficient (`det G(s) ≡ 0`, e.g. `B = 0`: the pencil is
/// singular and every `s` would be a zero).
pub fn transmission_zeros(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> Result<Vec<Complex>, LinearError> {
    check_square(a, "A")?;
    let n = a.nrows();
    let m = b.ncols();
    if b.nrows() != n || m == 0 {
        return Err(LinearError::Dimension {
            what: "B (n rows, at least one input column)".into(),
            expected: (n, m.max(1)),
            found: b.shape(),
        });
    }
    if c.shape() != (m, n) {
        return Err(LinearError::Dimension {
            what: "C (square system: as many outputs as inputs, n columns)".into(),
            expected: (m, n),
            found: c.shape(),
        });
    }
    if d.shape() != (m, m) {
        return Err(LinearError::Dimension {
            what: "D (outputs x inputs)".into(),
            expected: (m, m),
            found: d.shape(),
        });
    }
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    check_finite(c, "C")?;
    check_finite(d, "D")?;

    // 1. Balance the whole Rosenbrock matrix (structure-preserving).
    let size = n + m;
    let mut pencil = DMatrix::<f64>::zeros(size, size);
    pencil.view_mut((0, 0), (n, n)).copy_from(a);
    pencil.view_mut((0, n), (n, m)).copy_from(b);
    pencil.view_mut((n, 0), (m, n)).copy_from(c);
    pencil.view_mut((n, n), (m, m)).copy_from(d);
    balance(&mut pencil);
    let norm_m = pencil.norm();
    if norm_m == 0.0 {
        return Err(singular_pencil());
    }
    let tol = ZERO_RANK_REL_TOL * norm_m;
    let system = StateSpace {
        a: pencil.view((0, 0), (n, n)).into_owned(),
        b: pencil.view((0, n), (n, m)).into_owned(),
        c: pencil.view((n, 0), (m, n)).into_owned(),
        d: pencil.view((n, n), (m, m)).into_owned(),
    };

    // 2. Strip the infinite zeros: D of full row rank, then (on the dual)
    //    of full column rank. A square system of full normal rank keeps m
    //    outputs and m inputs throughout.
    let system = reduce_to_full_row_rank_d(system, tol)?;
    if system.d.nrows() != m {
        return Err(singular_pencil());
    }
    let system = reduce_to_full_row_rank_d(system.dual(), tol)?.dual();
    if system.d.ncols() != m {
        return Err(singular_pencil());
    }
    let nf = system.a.nrows();
    if nf == 0 {
        return Ok(Vec::new());
    }

    // 3. Compress the columns of [C D] and solve the regular n_f×n_f pencil.
    let mut cd = DMatrix::zeros(m, nf + m);
    cd.columns_mut(0, nf).copy_from(&system.c);
    cd.columns_mut(nf, m).copy_from(&system.d);
    let FullSvd { s: sv, v: w, .. } = full_svd(&cd)?;
    if sv.len() < m || sv[m - 1] <= tol {
        return Err(singular_pencil());
    }
    let w_null = w.columns(m, nf);
    let mut ab = DMatrix::zeros(nf, nf + m);
    ab.columns_mut(0, nf).copy_from(&system.a);
    ab.columns_mut(nf, m).copy_from(&system.b);
    let a_z = &ab * w_null;
    let b_z = w_null.rows(0, nf).into_owned();
    // faer 0.24's generalized_eigen panics on 1×1 input (scratch sizing), and
    // a 1×1 pencil needs no QZ anyway.
    let (s_a, s_b): (Vec<faer::c64>, Vec<faer::c64>) = if nf == 1 {
        (
            vec![faer::c64::new(a_z[(0, 0)], 0.0)],
            vec![faer::c64::new(b_z[(0, 0)], 0.0)],
        )
    } else {
        let gevd = to_faer(&a_z)
            .generalized_eigen(to_faer(&b_z))
            .map_err(|e| LinearError::Decomposition(format!("QZ of the reduced pencil: {e:?}")))?;
        (
            (0..nf).map(|k| gevd.S_a()[k]).collect(),
            (0..nf).map(|k| gevd.S_b()[k]).collect(),
        )
    };

    let singular_tol = 1e3 * size as f64 * f64::EPSILON;
    let mut zeros = Vec::new();
    for (&alpha, &beta) in s_a.iter().zip(&s_b) {
        let abs_alpha = alpha.re.hypot(alpha.im);
        let abs_beta = beta.re.hypot(beta.im);
        if abs_beta <= singular_tol && abs_alpha <= singular_tol * norm_m {
            return Err(singular_pencil());
        }
        if abs_beta * norm_m <= INFINITE_ZERO_REL_TOL * abs_alpha {
            continue;
        }
        let z = alpha / beta;
        zeros.push(Complex::new(z.re, z.im));
    }
    symmetrise_conjugates(&mut zeros);
    sort_spectrum(&mut zeros);
    Ok(zeros)
}

fn singular_pencil() -> LinearError {
    LinearError::Decomposition(
        "the Rosenbrock pencil [A B; C D] - s[I 0; 0 0] is singular (det G(s) is \
         identically zero), so the zeros are undefined"
            .into(),
    )
}

/// A state-space system `(A, B, C, D)` used internally by the zero
/// computation; inputs and outputs need not match in number.
struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl StateSpace {
    /// The dual system `(Aᵀ, Cᵀ, Bᵀ, Dᵀ)`; it has the same zeros.
    fn dual(self) -> Self {
        Self {
            a: self.a.transpose(),
            b: self.c.transpose(),
            c: self.b.transpose(),
            d: self.d.transpose(),
        }
    }
}

/// Emami-Naeini & Van Dooren's `Reduce`: returns a system with the same
/// finite zeros (and normal rank) whose `D` has full row rank.
///
/// Each pass row-compresses `D` (`UᵀD = [D̄; 0]`, `UᵀC = [C̄; Ĉ]`). The
/// outputs `Ĉx` have no feedthrough, so on the zero dynamics they force the
/// part `x₂` of the state seen by `Ĉ` (`ĈV = [0 C̃]`, `C̃` of full column
/// rank) to vanish, and hence also `ẋ₂ = A₂₁x₁ + B₂u`. The system is
/// replaced by `(A₁₁, B₁, [A₂₁; C̄₁], [B₂; D̄])`, which has fewer states, or
/// (if `Ĉ = 0`) the identically-zero outputs are dropped.
fn reduce_to_full_row_rank_d(mut s: StateSpace, tol: f64) -> Result<StateSpace, LinearError> {
    loop {
        let n = s.a.nrows();
        let m = s.d.ncols();
        let p = s.d.nrows();
        if p == 0 {
            return Ok(s);
        }
        let FullSvd { u, s: sv, .. } = full_svd(&s.d)?;
        let sigma = sv.iter().filter(|&&x| x > tol).count();
        let tau = p - sigma;
        if tau == 0 {
            return Ok(s);
        }
        let ut = u.transpose();
        let d_bar = (&ut * &s.d).rows(0, sigma).into_owned();
        let c_rot = &ut * &s.c;
        let c_bar = c_rot.rows(0, sigma).into_owned();
        let c_hat = c_rot.rows(sigma, tau).into_owned();
        let FullSvd { s: sv_c, v: w, .. } = full_svd(&c_hat)?;
        let rho = sv_c.iter().filter(|&&x| x > tol).count();
        if rho == 0 {
            s = StateSpace {
                a: s.a,
                b: s.b,
                c: c_bar,
                d: d_bar,
            };
            continue;
        }
        // V = [null space of Ĉ | its row space], so that ĈV = [0 C̃].
        let k = n - rho;
        let mut v = DMatrix::zeros(n, n);
        v.columns_mut(0, k).copy_from(&w.columns(rho, k));
        v.columns_mut(k, rho).copy_from(&w.columns(0, rho));
        let vt = v.transpose();
        let a_t = &vt * &s.a * &v;
        let b_t = &vt * &s.b;
        let c_bar_t = &c_bar * &v;
        let mut c_new = DMatrix::zeros(rho + sigma, k);
        c_new
            .rows_mut(0, rho)
            .copy_from(&a_t.view((k, 0), (rho, k)));
        c_new.rows_mut(rho, sigma).copy_from(&c_bar_t.columns(0, k));
        let mut d_new = DMatrix::zeros(rho + sigma, m);
        d_new.rows_mut(0, rho).copy_from(&b_t.rows(k, rho));
        d_new.rows_mut(rho, sigma).copy_from(&d_bar);
        s = StateSpace {
            a: a_t.view((0, 0), (k, k)).into_owned(),
            b: b_t.rows(0, k).into_owned(),
            c: c_new,
            d: d_new,
        };
    }
}

/// Full SVD `X = U·diag(s)·Vᵀ` with square orthogonal `U` (r×r) and `V`
/// (c×c), singular values non-increasing.
struct FullSvd {
    u: DMatrix<f64>,
    s: Vec<f64>,
    v: DMatrix<f64>,
}

/// Computes the [`FullSvd`] of `x` with faer (empty matrices allowed).
fn full_svd(x: &DMatrix<f64>) -> Result<FullSvd, LinearError> {
    let (r, c) = x.shape();
    if r == 0 || c == 0 {
        return Ok(FullSvd {
            u: DMatrix::identity(r, r),
            s: Vec::new(),
            v: DMatrix::identity(c, c),
        });
    }
    let svd = to_faer(x)
        .svd()
        .map_err(|e| LinearError::Decomposition(format!("SVD: {e:?}")))?;
    let u = DMatrix::from_fn(r, r, |i, j| svd.U()[(i, j)]);
    let v = DMatrix::from_fn(c, c, |i, j| svd.V()[(i, j)]);
    let s = (0..r.min(c)).map(|k| svd.S()[k]).collect();
    Ok(FullSvd { u, s, v })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::test_support::*;
    use crate::modes::{H, Q};

    #[test]
    fn zeros_of_canonical_form_with_rhp_zero() {
        let poles = [pair(3.0, 0.3), pair(0.5, 0.2)].concat();
        let den = poly_from_roots(&[poles, vec![real(-0.05)]].concat());
        let zs = [real(2.5), real(-0.7)];
        let num: Vec<f64> = poly_from_roots(&zs).iter().map(|c| 4.0 * c).collect();
        let (a, b, c) = canonical(&num, &den);
        let d = DMatrix::zeros(1, 1);
        let got = transmission_zeros(&a, &b, &c, &d).unwrap();
        assert_spectrum(&got, &zs, 1e-8);

        // Relative degree 4: no finite zeros at all.
        let (a, b, c) = canonical(&[3.0], &den);
        assert!(transmission_zeros(&a, &b, &c, &d).unwrap().is_empty());
    }

    #[test]
    fn zeros_invariant_under_badly_scaled_similarity() {
        let den = poly_from_roots(
            &[
                pair(3.0, 0.05).to_vec(),
                pair(0.03, 0.01).to_vec(),
                vec![real(-1e-4)],
            ]
            .concat(),
        );
        let zs = [pair(1.2, -0.1).to_vec(), vec![real(-0.7)]].concat();
        let num = poly_from_roots(&zs);
        let (a, b, c) = canonical(&num, &den);
        let d = DMatrix::zeros(1, 1);
        let reference = transmission_zeros(&a, &b, &c, &d).unwrap();
        assert_spectrum(&reference, &zs, 1e-8);

        let transformed = |t: &DMatrix<f64>| {
            let t_inv = t.clone().try_inverse().unwrap();
            transmission_zeros(&(&t_inv * &a * t), &(&t_inv * &b), &(&c * t), &d).unwrap()
        };
        // Badly scaled diagonal transform (units changed by 1e-3 ... 1e3).
        let diag = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            1e3, 1.0, 1e-2, 1e2, 1e-3,
        ]));
        let got = transformed(&diag);
        assert_spectrum(&got, &reference, 1e-8);
        assert_exact_pairs(&got);
        // Dense, well-conditioned transform: the system loses its sparsity
        // (CB is no longer exactly zero) but the zeros must not move.
        let mix = DMatrix::from_fn(5, 5, |i, j| {
            if i == j {
                2.0
            } else {
                0.3 * ((i + 2 * j) as f64).sin()
            }
        });
        let got = transformed(&mix);
        assert_spectrum(&got, &reference, 1e-8);
        // Both at once (cond(T) ≈ 1e6): forming T⁻¹AT itself perturbs the
        // data by ~ε·cond(T) (the poles move by ~1e-7 too), so only 1e-5 is
        // asked for; the point is that the relative-degree-2 infinite zero
        // does not come back as a spurious huge finite one.
        let got = transformed(&(&diag * &mix));
        assert_spectrum(&got, &reference, 1e-5);
    }

    #[test]
    fn zeros_with_feedthrough() {
        // G(s) = d + N(s)/Den(s) has zeros at the roots of d·Den(s) + N(s).
        let den =
            poly_from_roots(&[pair(2.0, 0.4).to_vec(), vec![real(-0.3), real(-5.0)]].concat());
        let dval = 0.5;
        let zs = [pair(1.5, -0.2).to_vec(), vec![real(-0.8), real(4.0)]].concat();
        let target = poly_from_roots(&zs);
        let num: Vec<f64> = (0..4).map(|k| dval * target[k] - dval * den[k]).collect();
        let (a, b, c) = canonical(&num, &den);
        let d = DMatrix::from_element(1, 1, dval);
        let got = transmission_zeros(&a, &b, &c, &d).unwrap();
        assert_spectrum(&got, &zs, 1e-8);
        assert_exact_pairs(&got);
    }

    #[test]
    fn zeros_of_mixed_mimo_system() {
        // Two decoupled SISO channels (the zeros are the union): channel 1
        // strictly proper with relative degree 2, channel 2 with feedthrough
        // 0.5; then dense input and output mixing, which leaves the zeros of
        // a square system unchanged but makes D a dense rank-1 matrix.
        let den1 = poly_from_roots(&[pair(2.0, 0.5).to_vec(), vec![real(-1.0)]].concat());
        let z1 = [real(3.0)];
        let (a1, b1, c1) = canonical(&poly_from_roots(&z1), &den1);
        let den2 = poly_from_roots(&[real(-0.2), real(-4.0)]);
        let z2 = [real(-0.6), real(1.5)];
        let target2 = poly_from_roots(&z2);
        let num2: Vec<f64> = (0..2).map(|k| 0.5 * (target2[k] - den2[k])).collect();
        let (a2, b2, c2) = canonical(&num2, &den2);
        let mut a = DMatrix::zeros(5, 5);
        a.view_mut((0, 0), (3, 3)).copy_from(&a1);
        a.view_mut((3, 3), (2, 2)).copy_from(&a2);
        let mut b = DMatrix::zeros(5, 2);
        b.view_mut((0, 0), (3, 1)).copy_from(&b1);
        b.view_mut((3, 1), (2, 1)).copy_from(&b2);
        let mut c = DMatrix::zeros(2, 5);
        c.view_mut((0, 0), (1, 3)).copy_from(&c1);
        c.view_mut((1, 3), (1, 2)).copy_from(&c2);
        let d = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 0.5]);
        let expected = [z1[0], z2[0], z2[1]];
        let got = transmission_zeros(&a, &b, &c, &d).unwrap();
        assert_spectrum(&got, &expected, 1e-9);

        let s_out = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, -0.2, 1.0]);
        let s_in = DMatrix::from_row_slice(2, 2, &[0.7, 0.4, 0.1, 1.2]);
        let got =
            transmission_zeros(&a, &(&b * &s_in), &(&s_out * &c), &(&s_out * &d * &s_in)).unwrap();
        assert_spectrum(&got, &expected, 1e-9);
    }

    /// Relative residual of a SISO zero computed from the modal form
    /// `G(z) = Cₘ(zI − J)⁻¹Bₘ` (`Cₘ = CT`, `Bₘ = T⁻¹B`): `|G(z)|` over the
    /// sum of the magnitudes of the terms that cancel in it.
    fn modal_residual(
        t: &DMatrix<f64>,
        j: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        z: Complex,
    ) -> f64 {
        let n = j.nrows();
        let t_inv = t.clone().try_inverse().unwrap();
        let bm = (&t_inv * b).map(|x| C64::new(x, 0.0));
        let cm = (c * t).map(|x| C64::new(x, 0.0));
        let mut shifted = j.map(|x| C64::new(-x, 0.0));
        for i in 0..n {
            shifted[(i, i)] += C64::new(z.re, z.im);
        }
        let x = shifted.lu().solve(&bm).unwrap();
        let g: C64 = (0..n).map(|k| cm[(0, k)] * x[(k, 0)]).sum();
        let scale: f64 = (0..n).map(|k| (cm[(0, k)] * x[(k, 0)]).norm()).sum();
        g.norm() / scale
    }

    #[test]
    fn zeros_of_si_scaled_longitudinal_model() {
        // Synthetic longitudinal model in SI units (h in m, V in m/s) with
        // an elevator input and pitch-rate / altitude outputs. Each zero is
        // checked independently against the modal form of the transfer
        // function, the count against the relative degree (CB != 0 for q;
        // CB = 0, CAB != 0 for h), and the whole set against the same model
        // with h in km and V in units of 100 m/s.
        let (a, t, j) = synthetic_longitudinal(pair(3.0, 0.05), pair(0.03, 0.01), -1e-4);
        let b = DMatrix::from_column_slice(5, 1, &[0.0, -0.4, 0.02, 0.0, -8.0]);
        let d = DMatrix::zeros(1, 1);
        let units =
            DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e3, 1e2, 1.0, 1.0, 1.0]));
        let units_inv = units.clone().try_inverse().unwrap();
        for (output, count) in [(Q, 4), (H, 3)] {
            let mut c = DMatrix::zeros(1, 5);
            c[(0, output)] = 1.0;
            let zeros = transmission_zeros(&a, &b, &c, &d).unwrap();
            assert_eq!(zeros.len(), count, "{zeros:?}");
            for z in &zeros {
                let residual = modal_residual(&t, &j, &b, &c, *z);
                assert!(residual < 1e-8, "zero {z:?}: residual {residual:e}");
                // Teeth: slightly off the zero the residual is not small.
                let off = Complex::new(z.re + 1e-3 * z.abs().max(1e-3), z.im);
                assert!(modal_residual(&t, &j, &b, &c, off) > 1e-6);
            }
            let scaled = transmission_zeros(
                &(&units_inv * &a * &units),
                &(&units_inv * &b),
                &(&c * &units),
                &d,
            )
            .unwrap();
            assert_spectrum_floor(&scaled, &zeros, 1e-8, 1e-6);
        }
    }

    #[test]
    fn non_minimal_system_reports_decoupling_zero() {
        // G(s) = 1/(s+1) has no transmission zero, but the uncontrollable
        // mode −3 is an input-decoupling (invariant) zero:
        // det [A − sI, B; C, D] = s + 3.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -3.0]);
        let b = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let got = transmission_zeros(&a, &b, &c, &DMatrix::zeros(1, 1)).unwrap();
        assert_spectrum(&got, &[real(-3.0)], 1e-12);
    }

    #[test]
    fn singular_pencil_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -2.0]);
        let b = DMatrix::zeros(2, 1);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let err = transmission_zeros(&a, &b, &c, &DMatrix::zeros(1, 1)).unwrap_err();
        assert!(matches!(err, LinearError::Decomposition(_)), "{err:?}");
    }
}
