//! Linear analysis of the longitudinal state-space model: eigenvalues,
//! classification of the longitudinal modes and transmission zeros.
//!
//! The state order used throughout is `(h, V, γ, θ, q)` in SI units
//! (m, m/s, rad, rad, rad/s). Models of this kind have entries spanning
//! roughly `1e-6` to `1e3`, so every decomposition here is preceded by an
//! exact (power-of-two) diagonal balancing of the matrix it works on; the
//! balancing is a state similarity transform and does not change the
//! eigenvalues or the zeros, only how accurately they are computed.
//!
//! All dense decompositions are done with `faer` (real Schur / QZ); the public
//! interface takes and returns `nalgebra` matrices and plain serialisable
//! types.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// A complex number with `f64` parts, as returned by the spectral routines.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// Builds `re + i·im`.
    pub fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    /// Modulus `|z|`, computed without intermediate overflow (`hypot`).
    pub fn abs(&self) -> f64 {
        self.re.hypot(self.im)
    }

    /// Complex conjugate `re − i·im`.
    pub fn conj(&self) -> Self {
        Self {
            re: self.re,
            im: -self.im,
        }
    }
}

/// Errors raised by the linear-analysis routines.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearError {
    /// An input matrix contains a NaN or an infinity; `what` names the matrix
    /// and the first offending entry.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which matrix and entry, e.g. `"A[(2, 3)] = NaN"`.
        what: String,
    },
    /// An input matrix has the wrong shape. Shapes are `(rows, cols)`.
    #[error(
        "dimension mismatch in {what}: expected {}x{}, found {}x{}",
        .expected.0, .expected.1, .found.0, .found.1
    )]
    Dimension {
        /// Which matrix, and the rule it breaks.
        what: String,
        /// The shape that was required, `(rows, cols)`.
        expected: (usize, usize),
        /// The shape that was given, `(rows, cols)`.
        found: (usize, usize),
    },
    /// The numerical decomposition failed (no convergence) or the problem is
    /// degenerate (e.g. a singular system pencil).
    #[error("decomposition failed: {0}")]
    Decomposition(String),
}

/// Name of a longitudinal mode, as assigned by [`classify_modes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// The fast oscillatory pitch mode, dominated by `(θ, q)`.
    ShortPeriod,
    /// The slow oscillatory speed / flight-path mode, dominated by `(V, γ)`.
    Phugoid,
    /// The slowest real mode dominated by altitude `h` (density gradient).
    Height,
    /// Anything else: real roots that are not the height mode (a short period
    /// split into two real roots, a pitch divergence, a spiral-like speed
    /// root), and any oscillatory pair left over after the short period and
    /// phugoid have been assigned.
    Real,
}

/// One longitudinal mode: a real eigenvalue or a complex-conjugate pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// Classification of the mode.
    pub name: ModeKind,
    /// The eigenvalue (for a pair, the member with `im >= 0`), in 1/s.
    pub eigenvalue: Complex,
    /// Natural frequency `ωn = |λ|`, rad/s.
    pub natural_frequency_rad_s: f64,
    /// Damping ratio: `−re/|λ|` for a pair; `−sign(λ)` (±1, and 0 for
    /// `λ = 0`) for a real root.
    pub damping_ratio: f64,
    /// Period of oscillation `2π/|im|`, s; only for oscillatory pairs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    /// Time constant `1/|λ|`, s; only for real roots with `λ != 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant_s: Option<f64>,
    /// `true` when the real part is strictly negative.
    pub stable: bool,
}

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

/// Scaling applied to the eigenvector components `(h, V, γ, θ, q)` before the
/// participation shares are computed in [`classify_modes`]: `h` per 1000 m,
/// `V` per 100 m/s, angles in rad and `q` in rad/s as they are.
pub const MODE_STATE_SCALE: [f64; 5] = [1.0 / 1000.0, 1.0 / 100.0, 1.0, 1.0, 1.0];

const H: usize = 0;
const V: usize = 1;
const GAMMA: usize = 2;
const THETA: usize = 3;
const Q: usize = 4;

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

/// Eigenvalues of a 5×5 longitudinal model `a` (state order `(h, V, γ, θ,
/// q)`, SI units), grouped into modes and named.
///
/// For an oscillatory pair `λ = σ ± iω`: `ωn = |λ|`, `ζ = −σ/|λ|`,
/// period `2π/|ω|`. For a real root: `ωn = |λ|`, `ζ = −sign(λ)` (0 if
/// `λ = 0`), time constant `1/|λ|` (`None` if `λ = 0` exactly).
///
/// Classification rule (participation of the right eigenvector): the
/// eigenvector is scaled component-wise by [`MODE_STATE_SCALE`] (`h` per
/// km, `V` per 100 m/s, angles and rate as they are) and the share of each
/// component is `|v_i|² / Σ|v_j|²`.
///
/// * Oscillatory pairs are judged on `(V, γ, θ, q)` only — `h` is left out
///   because it is the integral of `V·γ`, so in a fast vehicle's phugoid its
///   scaled amplitude (`≈ V₀/ωn` per rad of γ) swamps everything else. A
///   pair is *pitch dominated* if the `(θ, q)` share exceeds the `(V, γ)`
///   share, otherwise *path dominated*. The pitch-dominated pair with the
///   highest `ωn` is the [`ModeKind::ShortPeriod`]; the path-dominated pair
///   with the lowest `ωn` (and below the short period, if there is one) is
///   the [`ModeKind::Phugoid`].
/// * Real roots: among those slower than the phugoid (or the short period
///   when there is no phugoid) whose `(h, V)` share exceeds both the `(θ, q)`
///   and the `γ` share, the one with the smallest `|λ|` is the
///   [`ModeKind::Height`] mode. It couples altitude and speed through the
///   density gradient (about 0.1 m/s of speed per metre of altitude on the
///   default vehicle), so h and V count together.
/// * Everything else is [`ModeKind::Real`].
///
/// Modes are returned sorted by natural frequency, descending (ties broken
/// as in [`eigenvalues`]).
///
/// Errors: [`LinearError::Dimension`] unless `a` is 5×5,
/// [`LinearError::NonFinite`], [`LinearError::Decomposition`].
pub fn classify_modes(a: &DMatrix<f64>) -> Result<Vec<Mode>, LinearError> {
    if a.shape() != (5, 5) {
        return Err(LinearError::Dimension {
            what: "A (longitudinal model, state order h, V, gamma, theta, q)".into(),
            expected: (5, 5),
            found: a.shape(),
        });
    }
    check_finite(a, "A")?;

    let mut balanced = a.clone();
    let scale = balance(&mut balanced);
    let eig = to_faer(&balanced)
        .eigen()
        .map_err(|e| LinearError::Decomposition(format!("eigendecomposition of A: {e:?}")))?;
    let n = a.nrows();
    let mut values: Vec<Complex> = (0..n)
        .map(|k| Complex::new(eig.S()[k].re, eig.S()[k].im))
        .collect();
    let partner = symmetrise_conjugates(&mut values);

    // One representative per mode: real roots, and the im > 0 member of each
    // pair (an unpaired complex value, impossible for real input, stands for
    // itself with its sign of im normalised).
    struct Candidate {
        value: Complex,
        /// Squared magnitudes of the scaled eigenvector components.
        weight: [f64; 5],
    }
    let mut candidates = Vec::new();
    for k in 0..n {
        let value = values[k];
        if value.im < 0.0 && partner[k].is_some() {
            continue;
        }
        let mut weight = [0.0; 5];
        for (i, w) in weight.iter_mut().enumerate() {
            let u = eig.U()[(i, k)];
            // Undo the balancing (v = D·w), then apply the physical scaling.
            let m = u.re.hypot(u.im) * scale[i] * MODE_STATE_SCALE[i];
            *w = m * m;
        }
        let value = Complex::new(value.re, value.im.abs());
        candidates.push(Candidate { value, weight });
    }
    candidates.sort_by(|x, y| spectrum_order(&x.value, &y.value));

    let mut names = vec![ModeKind::Real; candidates.len()];

    // Oscillatory pairs: short period, then phugoid.
    let pitch_dominated = |w: &[f64; 5]| w[THETA] + w[Q] > w[V] + w[GAMMA];
    let short_period = candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.value.im != 0.0 && pitch_dominated(&c.weight))
        .max_by(|(_, x), (_, y)| x.value.abs().total_cmp(&y.value.abs()))
        .map(|(k, _)| k);
    if let Some(k) = short_period {
        names[k] = ModeKind::ShortPeriod;
    }
    let sp_freq = short_period.map_or(f64::INFINITY, |k| candidates[k].value.abs());
    let phugoid = candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            c.value.im != 0.0 && !pitch_dominated(&c.weight) && c.value.abs() < sp_freq
        })
        .min_by(|(_, x), (_, y)| x.value.abs().total_cmp(&y.value.abs()))
        .map(|(k, _)| k);
    if let Some(k) = phugoid {
        names[k] = ModeKind::Phugoid;
    }

    // Real roots: the height mode is the slowest real root below the phugoid frequency
    // whose eigenvector lies in the flight-path states (h, V) rather than in pitch. It
    // couples altitude and speed through the density gradient, so with the physical scaling
    // (h per km, V per 100 m/s) its V share can exceed its h share: both count.
    let ph_freq = phugoid.map_or(sp_freq, |k| candidates[k].value.abs());
    let height = candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            let w = &c.weight;
            c.value.im == 0.0
                && c.value.abs() < ph_freq
                && w[H] + w[V] > w[THETA] + w[Q]
                && w[H] + w[V] > w[GAMMA]
        })
        .min_by(|(_, x), (_, y)| x.value.abs().total_cmp(&y.value.abs()))
        .map(|(k, _)| k);
    if let Some(k) = height {
        names[k] = ModeKind::Height;
    }

    let mut modes: Vec<Mode> = candidates
        .iter()
        .zip(names)
        .map(|(c, name)| mode_from_eigenvalue(name, c.value))
        .collect();
    // Candidates are already in spectrum order; a stable sort on ωn keeps
    // that as the tie-break.
    modes.sort_by(|x, y| {
        y.natural_frequency_rad_s
            .total_cmp(&x.natural_frequency_rad_s)
    });
    Ok(modes)
}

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
/// [`eigenvalues`].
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

/// Builds the [`Mode`] record for one eigenvalue (pair member with `im >= 0`).
fn mode_from_eigenvalue(name: ModeKind, value: Complex) -> Mode {
    let wn = value.abs();
    if value.im != 0.0 {
        Mode {
            name,
            eigenvalue: value,
            natural_frequency_rad_s: wn,
            damping_ratio: -value.re / wn,
            period_s: Some(2.0 * std::f64::consts::PI / value.im.abs()),
            time_constant_s: None,
            stable: value.re < 0.0,
        }
    } else {
        let lambda = value.re;
        let damping_ratio = if lambda > 0.0 {
            -1.0
        } else if lambda < 0.0 {
            1.0
        } else {
            0.0
        };
        Mode {
            name,
            eigenvalue: Complex::new(lambda, 0.0),
            natural_frequency_rad_s: wn,
            damping_ratio,
            period_s: None,
            time_constant_s: (lambda != 0.0).then(|| 1.0 / wn),
            stable: lambda < 0.0,
        }
    }
}

fn check_square(a: &DMatrix<f64>, name: &str) -> Result<(), LinearError> {
    if a.nrows() != a.ncols() {
        return Err(LinearError::Dimension {
            what: format!("{name} (must be square)"),
            expected: (a.nrows(), a.nrows()),
            found: a.shape(),
        });
    }
    Ok(())
}

fn check_finite(a: &DMatrix<f64>, name: &str) -> Result<(), LinearError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let v = a[(i, j)];
            if !v.is_finite() {
                return Err(LinearError::NonFinite {
                    what: format!("{name}[({i}, {j})] = {v}"),
                });
            }
        }
    }
    Ok(())
}

fn to_faer(a: &DMatrix<f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// Balances `a` in place by a diagonal similarity with power-of-two entries
/// (so no rounding error is introduced), following LAPACK `dgebal`
/// (version ≥ 3.5, 2-norms, without the permutation step): afterwards
/// `a_new = D⁻¹·a_old·D` with `D = diag(returned scales)`. Eigenvectors of
/// the original matrix are `D·w` for eigenvectors `w` of the balanced one.
fn balance(a: &mut DMatrix<f64>) -> Vec<f64> {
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

/// Total order used for every returned spectrum: `|λ|` descending, then
/// `im` descending, then `re` descending.
fn spectrum_order(x: &Complex, y: &Complex) -> std::cmp::Ordering {
    y.abs()
        .total_cmp(&x.abs())
        .then(y.im.total_cmp(&x.im))
        .then(y.re.total_cmp(&x.re))
}

fn sort_spectrum(values: &mut [Complex]) {
    values.sort_by(spectrum_order);
}

/// Pairs each value having `im > 0` with the closest unused value having
/// `im < 0` (if it is within a relative `√ε`-sized distance of the
/// conjugate) and replaces both by the exact conjugate pair of their mean.
/// Returns, per index, the index of its partner.
fn symmetrise_conjugates(values: &mut [Complex]) -> Vec<Option<usize>> {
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
    use std::f64::consts::PI;

    type C64 = nalgebra::Complex<f64>;

    /// Monic polynomial with the given roots, coefficients from the
    /// constant term up: `p(s) = Σ coef[k] s^k`, `coef[n] = 1`.
    fn poly_from_roots(roots: &[Complex]) -> Vec<f64> {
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

    fn pair(wn: f64, zeta: f64) -> [Complex; 2] {
        let re = -zeta * wn;
        let im = wn * (1.0 - zeta * zeta).sqrt();
        [Complex::new(re, im), Complex::new(re, -im)]
    }

    fn real(x: f64) -> Complex {
        Complex::new(x, 0.0)
    }

    /// Controllable canonical form of `num(s)/den(s)` (`den` monic, degree n,
    /// `num` degree < n), coefficients from the constant term up.
    fn canonical(num: &[f64], den: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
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
    fn assert_spectrum(got: &[Complex], expected: &[Complex], tol: f64) {
        assert_spectrum_floor(got, expected, tol, 0.0);
    }

    /// As [`assert_spectrum`], with the error allowed to reach `tol·floor`
    /// for values much smaller than `floor`.
    fn assert_spectrum_floor(got: &[Complex], expected: &[Complex], tol: f64, floor: f64) {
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

    fn assert_exact_pairs(values: &[Complex]) {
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

    /// A = T·J·T⁻¹ with J = blkdiag(short period, phugoid, height) and the
    /// columns of T chosen so that each block lives in known states.
    /// Returns `(A, T, J)`.
    fn synthetic_longitudinal(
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

    #[test]
    fn classify_synthetic_longitudinal_model() {
        let sp = pair(3.0, 0.05);
        let ph = pair(0.03, 0.01);
        let (a, _, _) = synthetic_longitudinal(sp, ph, -1e-4);
        let modes = classify_modes(&a).unwrap();
        assert_eq!(modes.len(), 3, "{modes:?}");

        let m = &modes[0];
        assert_eq!(m.name, ModeKind::ShortPeriod);
        assert!((m.natural_frequency_rad_s - 3.0).abs() < 1e-9 * 3.0);
        assert!((m.damping_ratio - 0.05).abs() < 1e-9);
        let period = 2.0 * PI / (3.0 * (1.0 - 0.05f64.powi(2)).sqrt());
        assert!((m.period_s.unwrap() - period).abs() < 1e-9 * period);
        assert!(m.time_constant_s.is_none() && m.stable && m.eigenvalue.im > 0.0);

        let m = &modes[1];
        assert_eq!(m.name, ModeKind::Phugoid);
        assert!((m.natural_frequency_rad_s - 0.03).abs() < 1e-8 * 0.03);
        assert!((m.damping_ratio - 0.01).abs() < 1e-7);
        let period = 2.0 * PI / (0.03 * (1.0 - 0.01f64.powi(2)).sqrt());
        assert!((m.period_s.unwrap() - period).abs() < 1e-8 * period);
        assert!(m.stable);

        let m = &modes[2];
        assert_eq!(m.name, ModeKind::Height);
        assert!((m.eigenvalue.re + 1e-4).abs() < 1e-6 * 1e-4);
        assert_eq!(m.eigenvalue.im, 0.0);
        assert!((m.natural_frequency_rad_s - 1e-4).abs() < 1e-6 * 1e-4);
        assert_eq!(m.damping_ratio, 1.0);
        assert!((m.time_constant_s.unwrap() - 1e4).abs() < 1e-6 * 1e4);
        assert!(m.period_s.is_none() && m.stable);

        let json = serde_json::to_value(&modes).unwrap();
        assert_eq!(json[0]["name"], "short_period");
        assert_eq!(json[1]["name"], "phugoid");
        assert_eq!(json[2]["name"], "height");
        assert!(json[0].get("time_constant_s").is_none());
        assert!(json[2].get("period_s").is_none());
        let back: Vec<Mode> = serde_json::from_value(json).unwrap();
        assert_eq!(back, modes);
    }

    #[test]
    fn classify_split_short_period_and_unstable_phugoid() {
        // Short period split into two real roots (pitch divergence +0.4 and
        // −2.5) in θ,q; an unstable phugoid; height mode at +2e-4.
        let mut j = DMatrix::zeros(5, 5);
        j[(0, 0)] = -2.5;
        j[(1, 1)] = 0.4;
        let ph = [Complex::new(0.001, 0.04), Complex::new(0.001, -0.04)];
        j[(2, 2)] = ph[0].re;
        j[(2, 3)] = ph[0].im;
        j[(3, 2)] = -ph[0].im;
        j[(3, 3)] = ph[0].re;
        j[(4, 4)] = 2e-4;
        #[rustfmt::skip]
        let t = DMatrix::from_row_slice(5, 5, &[
            2.0,  1.0,   1.0e4, 5.0e3, 1000.0,
            0.5,  0.2,   250.0, 10.0,  1.0,
            0.1,  0.05,  1.0,   0.0,   0.0,
            1.0,  1.0,   1.0,   0.1,   0.0,
            -2.5, 0.4,   0.001, 0.04,  0.0,
        ]);
        let a = &t * j * t.clone().try_inverse().unwrap();
        let modes = classify_modes(&a).unwrap();
        let names: Vec<_> = modes.iter().map(|m| m.name).collect();
        assert_eq!(
            names,
            [
                ModeKind::Real,
                ModeKind::Real,
                ModeKind::Phugoid,
                ModeKind::Height
            ]
        );
        assert!((modes[0].eigenvalue.re + 2.5).abs() < 1e-9);
        assert!(modes[0].stable && modes[0].damping_ratio == 1.0);
        assert!((modes[1].eigenvalue.re - 0.4).abs() < 1e-9);
        assert!(!modes[1].stable && modes[1].damping_ratio == -1.0);
        assert!((modes[1].time_constant_s.unwrap() - 2.5).abs() < 1e-8);
        assert!(!modes[2].stable && modes[2].damping_ratio < 0.0);
        assert!(!modes[3].stable && (modes[3].eigenvalue.re - 2e-4).abs() < 1e-9);
    }

    #[test]
    fn mode_record_for_zero_root() {
        let m = mode_from_eigenvalue(ModeKind::Height, real(0.0));
        assert_eq!(m.time_constant_s, None);
        assert_eq!(m.damping_ratio, 0.0);
        assert!(!m.stable);
    }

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
    fn dimension_errors_name_the_shapes() {
        let a = DMatrix::<f64>::identity(3, 3);
        let b = DMatrix::<f64>::zeros(3, 1);
        let c = DMatrix::<f64>::zeros(1, 3);
        let d = DMatrix::<f64>::zeros(1, 1);
        let err = eigenvalues(&DMatrix::zeros(3, 4)).unwrap_err();
        assert!(matches!(
            err,
            LinearError::Dimension {
                expected: (3, 3),
                found: (3, 4),
                ..
            }
        ));
        assert!(err.to_string().contains("expected 3x3, found 3x4"), "{err}");
        let err = classify_modes(&a).unwrap_err();
        assert!(matches!(
            err,
            LinearError::Dimension {
                expected: (5, 5),
                found: (3, 3),
                ..
            }
        ));
        let err = transmission_zeros(&a, &DMatrix::zeros(2, 1), &c, &d).unwrap_err();
        assert!(matches!(
            err,
            LinearError::Dimension {
                expected: (3, 1),
                found: (2, 1),
                ..
            }
        ));
        // Non-square system: two outputs, one input.
        let err = transmission_zeros(&a, &b, &DMatrix::zeros(2, 3), &d).unwrap_err();
        assert!(matches!(
            err,
            LinearError::Dimension {
                expected: (1, 3),
                found: (2, 3),
                ..
            }
        ));
        let err = transmission_zeros(&a, &b, &c, &DMatrix::zeros(1, 2)).unwrap_err();
        assert!(matches!(
            err,
            LinearError::Dimension {
                expected: (1, 1),
                found: (1, 2),
                ..
            }
        ));
        let err = transmission_zeros(&DMatrix::zeros(3, 2), &b, &c, &d).unwrap_err();
        assert!(matches!(err, LinearError::Dimension { .. }));
        let err = transmission_zeros(&a, &DMatrix::zeros(3, 0), &c, &d).unwrap_err();
        assert!(matches!(err, LinearError::Dimension { .. }));
    }

    #[test]
    fn non_finite_input_is_refused() {
        let mut a = DMatrix::<f64>::identity(5, 5);
        a[(2, 3)] = f64::NAN;
        let err = eigenvalues(&a).unwrap_err();
        assert_eq!(
            err,
            LinearError::NonFinite {
                what: "A[(2, 3)] = NaN".into()
            }
        );
        assert!(matches!(
            classify_modes(&a),
            Err(LinearError::NonFinite { .. })
        ));
        let a = DMatrix::<f64>::identity(2, 2);
        let mut b = DMatrix::<f64>::zeros(2, 1);
        b[(1, 0)] = f64::INFINITY;
        let err =
            transmission_zeros(&a, &b, &DMatrix::zeros(1, 2), &DMatrix::zeros(1, 1)).unwrap_err();
        assert!(matches!(err, LinearError::NonFinite { ref what } if what.starts_with("B[")));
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
