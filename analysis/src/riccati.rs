//! The continuous algebraic Riccati equation and the linear-quadratic regulator.
//!
//! ```text
//! Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0,     K = R⁻¹ Bᵀ P,     u = −K x
//! ```
//!
//! minimises `∫ (xᵀ Q x + uᵀ R u) dt` along `ẋ = A x + B u` (`Q = Qᵀ ⪰ 0`, `R = Rᵀ ≻ 0`,
//! (A, B) stabilisable and (Q, A) detectable). [`solve_care`] returns the unique symmetric
//! stabilising solution `P ⪰ 0`, for which `A − B K` is Hurwitz.
//!
//! **Method.** The matrix sign function of the Hamiltonian
//! `H = [[A, −G], [−Q, −Aᵀ]]`, `G = B R⁻¹ Bᵀ`, by Newton's iteration with determinant
//! scaling, `Z ← (Z/c + c Z⁻¹)/2`, `c = |det Z|^{1/2n}` (Roberts 1971, Byers 1987): with
//! `W = sign(H)`, `P` solves `[W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]` (least squares). Then
//! Newton–Kleinman steps (Kleinman 1968) refine it to the residual of double precision:
//! each solves the Lyapunov equation `A_kᵀ P + P A_k = −(Q + P_k G P_k)`,
//! `A_k = A − G P_k`, by its Kronecker form. Both work on the balanced problem: the states
//! are scaled by powers of two (exact in floating point) so that the weights and the input
//! coupling of each state have comparable sizes (flight states mix metres with radians per
//! second); P is scaled back at the end.
//!
//! The sizes here are those of flight control (n ≤ 20): dense `nalgebra` matrices.

use crate::modes::{eigenvalues, Complex, LinearError};
use crate::AnalysisError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The solution of a continuous algebraic Riccati equation ([`solve_care`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// The stabilising solution P (n×n, symmetric, positive semidefinite).
    pub p: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹ Bᵀ P` (m×n): `u = −K x`.
    pub k: DMatrix<f64>,
    /// The eigenvalues of the closed loop `A − B K` (all with negative real part).
    pub closed_loop_eigenvalues: Vec<Complex>,
    /// The relative residual `‖Aᵀ P + P A − P G P + Q‖_F / (‖Q‖_F + 2‖A‖_F‖P‖_F + ‖G‖_F‖P‖²_F)`.
    pub relative_residual: f64,
}

/// What a user reads of a [`CareSolution`]: its size, its residual and its slowest pole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CareSummary {
    /// The number of states n.
    pub states: usize,
    /// The number of inputs m.
    pub inputs: usize,
    /// [`CareSolution::relative_residual`].
    pub relative_residual: f64,
    /// The closed loop's spectral abscissa (largest real part of an eigenvalue), 1/s.
    pub spectral_abscissa_per_s: f64,
}

impl CareSolution {
    /// The dimensions, the residual and the spectral abscissa.
    pub fn summary(&self) -> CareSummary {
        CareSummary {
            states: self.p.nrows(),
            inputs: self.k.nrows(),
            relative_residual: self.relative_residual,
            spectral_abscissa_per_s: self
                .closed_loop_eigenvalues
                .iter()
                .map(|e| e.re)
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

fn decomposition(what: impl Into<String>) -> AnalysisError {
    AnalysisError::Linear(LinearError::Decomposition(what.into()))
}

fn check_shape(
    what: &str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), AnalysisError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(AnalysisError::Linear(LinearError::Dimension {
            what: what.to_string(),
            expected: (rows, cols),
            found: (m.nrows(), m.ncols()),
        }));
    }
    if let Some((i, v)) = m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(AnalysisError::Linear(LinearError::NonFinite {
            what: format!("{what}[({}, {})] = {v}", i % rows, i / rows),
        }));
    }
    Ok(())
}

fn check_symmetric(what: &str, m: &DMatrix<f64>) -> Result<(), AnalysisError> {
    let scale = m
        .iter()
        .fold(0.0_f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for i in 0..m.nrows() {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-12 * scale {
                return Err(AnalysisError::invalid_input(
                    format!("{what}[({i}, {j})] - {what}[({j}, {i})]"),
                    m[(i, j)] - m[(j, i)],
                    "the weight must be symmetric",
                ));
            }
        }
    }
    Ok(())
}

/// The power of two nearest to `v > 0`.
fn pow2(v: f64) -> f64 {
    if v > 0.0 && v.is_finite() {
        2f64.powi(v.log2().round() as i32)
    } else {
        1.0
    }
}

/// The stabilising solution of `Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0` and the LQR gain
/// `K = R⁻¹ Bᵀ P` (module docs).
///
/// Errors: wrong shapes or non-finite entries ([`LinearError`]); `Q` or `R` not symmetric,
/// `R` not positive definite, `Q` not positive semidefinite (named entry or eigenvalue);
/// a Hamiltonian with eigenvalues on the imaginary axis (the pair is not stabilisable or
/// not detectable there), named by the sign iteration's failure to converge.
///
/// ```
/// use nalgebra::DMatrix;
/// use waverider_analysis::riccati::solve_care;
/// // ẋ = u, cost ∫ x² + u²: P = 1, K = 1 (the scalar closed form √(a² + b²q/r) + a over b²/r).
/// let one = DMatrix::from_element(1, 1, 1.0);
/// let s = solve_care(&DMatrix::zeros(1, 1), &one, &one, &one).unwrap();
/// assert!((s.p[(0, 0)] - 1.0).abs() < 1e-14 && (s.k[(0, 0)] - 1.0).abs() < 1e-14);
/// ```
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, AnalysisError> {
    let n = a.nrows();
    let m = b.ncols();
    if n == 0 || m == 0 {
        return Err(AnalysisError::Linear(LinearError::Dimension {
            what: "A (n x n) and B (n x m) need n, m >= 1".into(),
            expected: (1, 1),
            found: (n, m),
        }));
    }
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    check_symmetric("Q", q)?;
    check_symmetric("R", r)?;
    let r_chol = nalgebra::Cholesky::new(r.clone()).ok_or_else(|| {
        AnalysisError::invalid_input(
            "R (smallest eigenvalue)",
            r.clone().symmetric_eigenvalues().min(),
            "the input weight must be positive definite",
        )
    })?;
    let q_min = q.clone().symmetric_eigenvalues().min();
    let q_scale = q.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
    if q_min < -1e-12 * q_scale.max(f64::MIN_POSITIVE) {
        return Err(AnalysisError::invalid_input(
            "Q (smallest eigenvalue)",
            q_min,
            "the state weight must be positive semidefinite",
        ));
    }

    // Balance: x = S x̂ with S = diag(s_i), powers of two, so that Â = S⁻¹ A S,
    // B̂ = S⁻¹ B, Q̂ = S Q S and P = S⁻¹ P̂ S⁻¹ (exact scalings).
    let g_full = b * r_chol.solve(&b.transpose());
    let s: Vec<f64> = (0..n)
        .map(|i| {
            // Row i of G and of Q: Ĝ_ii = G_ii / s_i², Q̂_ii = Q_ii s_i²; equalise them.
            let gi = g_full.row(i).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            let qi = q.row(i).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            if gi > 0.0 && qi > 0.0 {
                pow2((gi / qi).powf(0.25))
            } else {
                1.0
            }
        })
        .collect();
    let a_h = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * s[j] / s[i]);
    let g_h = DMatrix::from_fn(n, n, |i, j| g_full[(i, j)] / (s[i] * s[j]));
    let q_h = DMatrix::from_fn(n, n, |i, j| q[(i, j)] * s[i] * s[j]);

    let p_h = sign_function_solution(&a_h, &g_h, &q_h)?;
    let p_h = newton_kleinman(&a_h, &g_h, &q_h, p_h)?;
    let mut p = DMatrix::from_fn(n, n, |i, j| p_h[(i, j)] / (s[i] * s[j]));
    p = (&p + p.transpose()) * 0.5;

    let k = r_chol.solve(&(b.transpose() * &p));
    let closed = a - b * &k;
    let closed_loop_eigenvalues = eigenvalues(&closed)?;
    if let Some(e) = closed_loop_eigenvalues.iter().find(|e| e.re >= 0.0) {
        return Err(decomposition(format!(
            "the Riccati solution does not stabilise A - BK (eigenvalue {} {:+}i): \
             (A, B) is not stabilisable or (Q, A) not detectable",
            e.re, e.im
        )));
    }
    let relative_residual = care_relative_residual(a, &g_full, q, &p);
    Ok(CareSolution {
        p,
        k,
        closed_loop_eigenvalues,
        relative_residual,
    })
}

/// The solution P of the Lyapunov equation `Aᵀ P + P A + Q = 0` (P symmetric), by the
/// Kronecker form `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q` solved by LU (N² unknowns: for the
/// small loops of a control law). For a Hurwitz A and a positive definite Q, P is positive
/// definite and `W = eᵀPe` decreases along `ė = A e` at the rate `−eᵀQe`. Refused, naming
/// it, when A has eigenvalues `λ_i + λ_j = 0` (the system is singular) or the input is not
/// finite.
pub fn solve_lyapunov_equation<const N: usize>(
    a: &nalgebra::SMatrix<f64, N, N>,
    q: &nalgebra::SMatrix<f64, N, N>,
) -> Result<nalgebra::SMatrix<f64, N, N>, AnalysisError> {
    let refuse = |reason: &str| {
        AnalysisError::invalid_input("Lyapunov equation", f64::NAN, reason.to_string())
    };
    if a.iter().chain(q.iter()).any(|x| !x.is_finite()) {
        return Err(refuse("A and Q must be finite"));
    }
    let da = DMatrix::from_column_slice(N, N, a.as_slice());
    let dq = DMatrix::from_column_slice(N, N, q.as_slice());
    let p = solve_lyapunov(&da, &(-dq))
        .ok_or_else(|| refuse("singular: A has eigenvalues with λ_i + λ_j = 0 (not Hurwitz)"))?;
    let p = nalgebra::SMatrix::<f64, N, N>::from_column_slice(p.as_slice());
    Ok(0.5 * (p + p.transpose()))
}

/// `‖Aᵀ P + P A − P G P + Q‖_F` over the sum of the norms of its terms.
pub fn care_relative_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let res = a.transpose() * p + p * a - p * g * p + q;
    let scale = q.norm() + 2.0 * a.norm() * p.norm() + g.norm() * p.norm() * p.norm();
    res.norm() / scale.max(f64::MIN_POSITIVE)
}

/// P from the sign function of the Hamiltonian (module docs).
fn sign_function_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    let mut z = DMatrix::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    const MAX_ITER: usize = 100;
    let mut converged = false;
    for _ in 0..MAX_ITER {
        let lu = z.clone().lu();
        let det = lu.determinant();
        let inv = lu.try_inverse().ok_or_else(|| {
            decomposition(
                "the Hamiltonian of the Riccati equation is singular: it has an eigenvalue \
                 at 0 ((A, B) not stabilisable or (Q, A) not detectable)",
            )
        })?;
        let c = if det.is_finite() && det != 0.0 {
            det.abs().powf(1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let next = (&z / c + inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if !change.is_finite() {
            break;
        }
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(decomposition(format!(
            "the sign iteration of the Hamiltonian did not converge in {MAX_ITER} steps: \
             eigenvalues on or near the imaginary axis ((A, B) not stabilisable or (Q, A) \
             not detectable)"
        )));
    }
    // [W12; W22 + I] P = −[W11 + I; W21]
    let mut lhs = DMatrix::zeros(2 * n, n);
    let mut rhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + DMatrix::identity(n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let qr = lhs.qr();
    let r = qr.r();
    let qt_rhs = qr.q().transpose() * rhs;
    let p = r.solve_upper_triangular(&qt_rhs).ok_or_else(|| {
        decomposition(
            "the sign function's solution is rank deficient: (A, B) is not stabilisable or (Q, A) \
             not detectable",
        )
    })?;
    Ok((&p + p.transpose()) * 0.5)
}

/// Newton–Kleinman refinement from a stabilising `p`: until the step stops decreasing.
fn newton_kleinman(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut p: DMatrix<f64>,
) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    let mut best = care_relative_residual(a, g, q, &p);
    for _ in 0..8 {
        let ak = a - g * &p;
        let rhs = -(q + &p * g * &p);
        let Some(next) = solve_lyapunov(&ak, &rhs) else {
            break;
        };
        let next = (&next + next.transpose()) * 0.5;
        let res = care_relative_residual(a, g, q, &next);
        // Stop when the step no longer lowers the residual (or it is NaN).
        if res.is_nan() || res >= best {
            break;
        }
        best = res;
        p = next;
        if best < 1e-15 * n as f64 {
            break;
        }
    }
    Ok(p)
}

/// X with `Fᵀ X + X F = C` (Kronecker form: `(I ⊗ Fᵀ + Fᵀ ⊗ I) vec X = vec C`), `None`
/// when singular (F has eigenvalues λ_i + λ_j = 0).
fn solve_lyapunov(f: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = f.nrows();
    let ft = f.transpose();
    // vec is column-major: vec(Fᵀ X)[i + n j] = Σ_k Fᵀ[i,k] X[k,j];
    // vec(X F)[i + n j] = Σ_k X[i,k] F[k,j].
    let big = DMatrix::from_fn(n * n, n * n, |row, col| {
        let (i, j) = (row % n, row / n);
        let (k, l) = (col % n, col / n);
        let mut v = 0.0;
        if l == j {
            v += ft[(i, k)];
        }
        if k == i {
            v += f[(l, j)];
        }
        v
    });
    let vec_c = DMatrix::from_column_slice(n * n, 1, c.as_slice());
    let x = big.lu().solve(&vec_c)?;
    Some(DMatrix::from_column_slice(n, n, x.as_slice()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lyapunov_solution_has_zero_residual_and_the_scalar_closed_form() {
        // Scalar: 2 a p + q = 0, p = −q / (2a).
        let p = solve_lyapunov_equation(
            &nalgebra::SMatrix::<f64, 1, 1>::new(-3.0),
            &nalgebra::SMatrix::<f64, 1, 1>::new(2.0),
        )
        .unwrap();
        assert!((p[(0, 0)] - 1.0 / 3.0).abs() < 1e-15);
        // A non-normal 3×3 Hurwitz matrix (characteristic polynomial λ³ + 7λ² + 14λ + 6,
        // Hurwitz by Routh: 7 · 14 > 6): the residual vanishes to rounding and P is positive
        // definite.
        let a = nalgebra::SMatrix::<f64, 3, 3>::new(-1.0, 2.0, 0.0, 0.0, -2.0, 1.0, 1.0, 0.0, -4.0);
        let q = nalgebra::SMatrix::<f64, 3, 3>::identity();
        let p = solve_lyapunov_equation(&a, &q).unwrap();
        let residual = a.transpose() * p + p * a + q;
        assert!(residual.norm() < 1e-12 * p.norm(), "{residual}");
        assert!(p.cholesky().is_some());
        // Not Hurwitz with λ_i + λ_j = 0: refused by name.
        let marginal = nalgebra::SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0);
        let e = solve_lyapunov_equation(&marginal, &nalgebra::SMatrix::identity()).unwrap_err();
        assert!(e.to_string().contains("Lyapunov"), "{e}");
    }

    fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }

    /// Scalar closed form: a p² b²/r − 2 a p − q = 0 → p = (a + √(a² + b² q / r)) r / b².
    #[test]
    fn scalar_riccati_matches_its_closed_form() {
        for &(a, b, q, r) in &[
            (0.0, 1.0, 1.0, 1.0),
            (2.0, 0.5, 3.0, 0.1),
            (-4.0, 3.0, 0.0, 2.0),
            (1e3, 1e-2, 1e4, 1e-3),
        ] {
            let s = solve_care(
                &m(1, 1, &[a]),
                &m(1, 1, &[b]),
                &m(1, 1, &[q]),
                &m(1, 1, &[r]),
            )
            .unwrap();
            let p = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
            assert!(
                (s.p[(0, 0)] - p).abs() <= 1e-12 * p.abs().max(1.0),
                "{a} {b} {q} {r}: {} vs {p}",
                s.p[(0, 0)]
            );
            assert!((s.k[(0, 0)] - b * p / r).abs() <= 1e-12 * (b * p / r).abs().max(1.0));
            // Closed loop a − b k = −√(a² + b² q / r).
            let pole = -(a * a + b * b * q / r).sqrt();
            assert!((s.closed_loop_eigenvalues[0].re - pole).abs() <= 1e-10 * pole.abs());
        }
    }

    /// The double integrator ẍ = u with Q = I, R = 1 has the closed form
    /// P = [[√3, 1], [1, √3]], K = [1, √3] (poles at (−√3 ± i)/2).
    #[test]
    fn double_integrator_matches_its_closed_form() {
        let s = solve_care(
            &m(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
            &DMatrix::identity(2, 2),
            &m(1, 1, &[1.0]),
        )
        .unwrap();
        let r3 = 3f64.sqrt();
        let expected = m(2, 2, &[r3, 1.0, 1.0, r3]);
        assert!((&s.p - expected).norm() < 1e-13, "{}", s.p);
        assert!((s.k[(0, 0)] - 1.0).abs() < 1e-13 && (s.k[(0, 1)] - r3).abs() < 1e-13);
        for e in &s.closed_loop_eigenvalues {
            assert!((e.re + r3 / 2.0).abs() < 1e-12 && (e.im.abs() - 0.5).abs() < 1e-12);
        }
    }

    /// A badly scaled, open-loop unstable 4-state system (metres beside radians per
    /// second): residual at the level of rounding, P symmetric positive definite, the
    /// closed loop stable, and P the value of the cost: for the closed loop, P solves the
    /// Lyapunov equation (A−BK)ᵀP + P(A−BK) = −(Q + KᵀRK), checked independently by
    /// integrating the cost along a trajectory.
    #[test]
    fn badly_scaled_unstable_system_has_small_residual_and_p_is_the_cost() {
        let a = m(
            4,
            4,
            &[
                0.0, 1.0e3, 0.0, 0.0, //
                0.0, -0.01, 9.8, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                0.0, 2e-4, 4.0, -0.5,
            ],
        );
        let b = m(4, 2, &[0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, -20.0]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e-4, 1e-2, 1e2, 10.0]));
        let r = m(2, 2, &[1.0, 0.0, 0.0, 100.0]);
        let s = solve_care(&a, &b, &q, &r).unwrap();
        assert!(s.relative_residual < 1e-13, "{}", s.relative_residual);
        assert!(s.p.clone().symmetric_eigenvalues().min() > 0.0);
        assert!(s.closed_loop_eigenvalues.iter().all(|e| e.re < 0.0));
        // Cost of x(0) = x0 along ẋ = (A − BK) x, by RK4 over 200 s: x0ᵀ P x0.
        let acl = &a - &b * &s.k;
        let w = &q + s.k.transpose() * &r * &s.k;
        let x0 = nalgebra::DVector::from_vec(vec![10.0, 1.0, 0.01, 0.0]);
        // The cost integral as a fifth state: ċ = xᵀ W x, integrated with x by RK4.
        let acl = nalgebra::SMatrix::<f64, 4, 4>::from_column_slice(acl.as_slice());
        let w = nalgebra::SMatrix::<f64, 4, 4>::from_column_slice(w.as_slice());
        let mut f = |_: f64, z: &nalgebra::SVector<f64, 5>| {
            let x = z.fixed_rows::<4>(0).into_owned();
            let dx = acl * x;
            nalgebra::SVector::<f64, 5>::from([dx[0], dx[1], dx[2], dx[3], x.dot(&(w * x))])
        };
        let mut z = nalgebra::SVector::<f64, 5>::from([x0[0], x0[1], x0[2], x0[3], 0.0]);
        for _ in 0..200_000 {
            z = crate::integrate::rk4_step(&mut f, 0.0, &z, 1e-3);
        }
        let cost = z[4];
        let expected = (x0.transpose() * &s.p * &x0)[(0, 0)];
        assert!(
            (cost - expected).abs() < 1e-5 * expected,
            "{cost} vs {expected}"
        );
    }

    #[test]
    fn bad_weights_and_unstabilisable_pairs_are_named() {
        let a = m(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let b = m(2, 1, &[1.0, 0.0]); // the second state (unstable) is not reachable
        let q = DMatrix::identity(2, 2);
        let r = m(1, 1, &[1.0]);
        let e = solve_care(&a, &b, &q, &r).unwrap_err().to_string();
        assert!(e.contains("stabilisable"), "{e}");
        let e = solve_care(&a, &m(2, 1, &[1.0, 1.0]), &q, &m(1, 1, &[-1.0]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("R") && e.contains("positive definite"), "{e}");
        let e = solve_care(&a, &b, &m(2, 2, &[1.0, 0.5, 0.0, 1.0]), &r)
            .unwrap_err()
            .to_string();
        assert!(e.contains("symmetric"), "{e}");
        let e = solve_care(&a, &b, &m(2, 2, &[1.0, f64::NAN, f64::NAN, 1.0]), &r)
            .unwrap_err()
            .to_string();
        assert!(e.contains("NaN"), "{e}");
        let e = solve_care(&a, &m(3, 1, &[1.0, 1.0, 1.0]), &q, &r)
            .unwrap_err()
            .to_string();
        assert!(e.contains("B"), "{e}");
    }
}
