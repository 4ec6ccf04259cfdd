//! Naming the longitudinal modes: short period, phugoid, height mode, from the eigenvalues
//! and the participation of the scaled right eigenvectors.

use super::balance::balance;
use super::spectrum::{spectrum_order, symmetrise_conjugates};
use super::{check_finite, to_faer, Complex, LinearError, Mode, ModeKind};
use super::{GAMMA, H, Q, THETA, V};
use nalgebra::DMatrix;

/// Scaling applied to the eigenvector components `(h, V, γ, θ, q)` before the
/// participation shares are computed in [`classify_modes`]: `h` per 1000 m,
/// `V` per 100 m/s, angles in rad and `q` in rad/s as they are.
pub const MODE_STATE_SCALE: [f64; 5] = [1.0 / 1000.0, 1.0 / 100.0, 1.0, 1.0, 1.0];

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
/// as in [`eigenvalues`](super::eigenvalues)).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::test_support::*;
    use std::f64::consts::PI;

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
}
