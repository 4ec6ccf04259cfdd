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
//!
//! The work is split along its jobs:
//!
//! * `spectrum`: eigenvalues ([`eigenvalues`]), their order and conjugate pairing;
//! * `classify`: the named longitudinal modes ([`classify_modes`]);
//! * `zeros`: transmission zeros ([`transmission_zeros`]: Rosenbrock pencil, balancing,
//!   Emami-Naeini–Van Dooren reduction, QZ);
//! * `balance`: the exact power-of-two balancing all three use.
//!
//! The balancing and the zero reduction are written here because no crate offers them:
//! faer has eigenvalues and generalised eigenvalues (QZ) but no system-zero reduction and
//! no pencil balancing, and nalgebra has no generalised eigensolver (see the `zeros` and
//! `balance` sources for the details).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

mod balance;
mod classify;
mod spectrum;
#[cfg(test)]
mod test_support;
mod zeros;

pub use classify::{classify_modes, MODE_STATE_SCALE, NEUTRAL_REL_TOL};
pub use spectrum::eigenvalues;
pub use zeros::{transmission_zeros, INFINITE_ZERO_REL_TOL, ZERO_RANK_REL_TOL};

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
    /// The fast pitch mode, dominated by `(θ, q)`: normally an oscillatory pair; on a
    /// statically unstable (or very heavily damped) vehicle a pair of real roots, each
    /// listed as a mode of its own with [`Mode::real_pair`] set — a positive one is a
    /// pitch divergence.
    ShortPeriod,
    /// The slow oscillatory speed / flight-path mode, dominated by `(V, γ)`.
    Phugoid,
    /// The slowest real mode dominated by altitude `h` (density gradient).
    Height,
    /// Anything else: real roots that are neither the height mode nor a
    /// short-period real pair (e.g. a spiral-like speed root), and any
    /// oscillatory pair left over after the short period and phugoid have been
    /// assigned.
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
    /// Damping ratio: `−re/|λ|` for a pair; `−sign(λ)` (±1) for a real root;
    /// 0 for a [neutral](Mode::neutral) root.
    pub damping_ratio: f64,
    /// Period of oscillation `2π/|im|`, s; only for oscillatory pairs that are
    /// not neutral.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    /// Time constant `1/|λ|`, s; only for real roots that are not neutral.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_constant_s: Option<f64>,
    /// `true` when the real part is strictly negative and the root is not
    /// neutral.
    pub stable: bool,
    /// `true` when the root is zero to the accuracy of the model: `|λ| <=`
    /// [`NEUTRAL_REL_TOL`] times the spectral radius of `A` (see there). Such a
    /// root is neither stable nor unstable, and has no time constant or period.
    #[serde(default)]
    pub neutral: bool,
    /// `true` when this real root is one of the two real roots into which a
    /// normally oscillatory mode (the short period) has split; the other root is
    /// listed separately under the same name.
    #[serde(default)]
    pub real_pair: bool,
}

impl Mode {
    /// A name for people: `short period`, `phugoid`, `height mode` or `real`, qualified
    /// for a short-period real pair (`short period (real pair, unstable: pitch
    /// divergence)` for its positive root, `short period (real pair)` for a negative one)
    /// and for a neutral root (`height mode (neutral)`).
    ///
    /// ```
    /// use waverider_analysis::modes::{Complex, Mode, ModeKind};
    /// let m = Mode {
    ///     name: ModeKind::ShortPeriod,
    ///     eigenvalue: Complex::new(0.74, 0.0),
    ///     natural_frequency_rad_s: 0.74,
    ///     damping_ratio: -1.0,
    ///     period_s: None,
    ///     time_constant_s: Some(1.0 / 0.74),
    ///     stable: false,
    ///     neutral: false,
    ///     real_pair: true,
    /// };
    /// assert_eq!(m.label(), "short period (real pair, unstable: pitch divergence)");
    /// ```
    pub fn label(&self) -> String {
        let base = match self.name {
            ModeKind::ShortPeriod => "short period",
            ModeKind::Phugoid => "phugoid",
            ModeKind::Height => "height mode",
            ModeKind::Real => "real",
        };
        let mut qualifiers = Vec::new();
        if self.real_pair {
            qualifiers.push("real pair");
        }
        if self.neutral {
            qualifiers.push("neutral");
        } else if self.real_pair && self.eigenvalue.re > 0.0 {
            qualifiers.push(if self.name == ModeKind::ShortPeriod {
                "unstable: pitch divergence"
            } else {
                "unstable"
            });
        }
        if qualifiers.is_empty() {
            base.to_string()
        } else {
            format!("{base} ({})", qualifiers.join(", "))
        }
    }
}

const H: usize = 0;
const V: usize = 1;
const GAMMA: usize = 2;
const THETA: usize = 3;
const Q: usize = 4;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
