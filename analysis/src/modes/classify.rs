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

/// Relative size below which [`classify_modes`] calls a root *neutral*:
/// `|λ| <= NEUTRAL_REL_TOL · ρ(A)`, with `ρ(A)` the spectral radius (the
/// largest `|λ|`).
///
/// A root that is zero in exact arithmetic — e.g. the altitude root of a
/// vehicle whose forces all scale with the dynamic pressure under constant
/// gravity, where the trims at constant `q̄` form a continuous family — comes
/// out of a linearisation at the size of the trim residual divided by a
/// length scale and of rounding (`−4e-19` 1/s on the Winged-Cone of
/// `examples/unstable_vehicle.rs`), with an arbitrary sign. Reported as a real
/// root, it would be "stable, ζ = 1, time constant 1e18 s" or "unstable" by
/// chance. Below this threshold it is neither: no time constant, `ζ = 0`,
/// [`Mode::neutral`] set. At `1e-9` the threshold lies far above such residue
/// (trims converge to `‖f‖ <= 1e-11` by default, which leaves roots of order
/// `‖f‖/H ≈ 1e-15` 1/s with a density scale height `H` of a few km) and far
/// below any physical mode: with a 1 rad/s short period it is a time constant
/// of 30 years.
pub const NEUTRAL_REL_TOL: f64 = 1e-9;

/// Eigenvalues of a 5×5 longitudinal model `a` (state order `(h, V, γ, θ,
/// q)`, SI units), grouped into modes and named.
///
/// For an oscillatory pair `λ = σ ± iω`: `ωn = |λ|`, `ζ = −σ/|λ|`,
/// period `2π/|ω|`. For a real root: `ωn = |λ|`, `ζ = −sign(λ)`, time
/// constant `1/|λ|`. A root with `|λ| <= NEUTRAL_REL_TOL · ρ(A)` is
/// [neutral](Mode::neutral) instead (see [`NEUTRAL_REL_TOL`]): `ζ = 0`, no
/// period, no time constant, not stable.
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
/// * If no pair is pitch dominated, the short period may have split into two
///   real roots (static instability: one of them positive, a pitch
///   divergence). The two fastest pitch-dominated real roots (same test,
///   `(θ, q)` share above the `(V, γ)` share) are then the
///   [`ModeKind::ShortPeriod`], each with [`Mode::real_pair`] set, and the
///   phugoid must be slower than the slower of the two.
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
    // No oscillatory short period: look for it split into two real roots.
    let mut real_pair = vec![false; candidates.len()];
    let mut sp_freq = short_period.map_or(f64::INFINITY, |k| candidates[k].value.abs());
    if short_period.is_none() {
        // Candidates are sorted by |λ| descending: the first two are the fastest.
        let pitch_roots: Vec<usize> = (0..candidates.len())
            .filter(|&k| candidates[k].value.im == 0.0 && pitch_dominated(&candidates[k].weight))
            .take(2)
            .collect();
        if let [fast, slow] = pitch_roots[..] {
            for k in [fast, slow] {
                names[k] = ModeKind::ShortPeriod;
                real_pair[k] = true;
            }
            sp_freq = candidates[slow].value.abs();
        }
    }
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

    // The spectral radius, for the neutral threshold.
    let radius = candidates.iter().fold(0.0_f64, |r, c| r.max(c.value.abs()));
    let neutral_below = NEUTRAL_REL_TOL * radius;
    let mut modes: Vec<Mode> = candidates
        .iter()
        .zip(names)
        .zip(real_pair)
        .map(|((c, name), pair)| Mode {
            real_pair: pair,
            ..mode_from_eigenvalue(name, c.value, neutral_below)
        })
        .collect();
    // Candidates are already in spectrum order; a stable sort on ωn keeps
    // that as the tie-break.
    modes.sort_by(|x, y| {
        y.natural_frequency_rad_s
            .total_cmp(&x.natural_frequency_rad_s)
    });
    Ok(modes)
}

/// Builds the [`Mode`] record for one eigenvalue (pair member with `im >= 0`);
/// `neutral_below` is the `|λ|` at or below which the root is neutral
/// (`NEUTRAL_REL_TOL · ρ(A)`). [`Mode::real_pair`] is left `false`.
fn mode_from_eigenvalue(name: ModeKind, value: Complex, neutral_below: f64) -> Mode {
    let wn = value.abs();
    if wn <= neutral_below {
        Mode {
            name,
            eigenvalue: value,
            natural_frequency_rad_s: wn,
            damping_ratio: 0.0,
            period_s: None,
            time_constant_s: None,
            stable: false,
            neutral: true,
            real_pair: false,
        }
    } else if value.im != 0.0 {
        Mode {
            name,
            eigenvalue: value,
            natural_frequency_rad_s: wn,
            damping_ratio: -value.re / wn,
            period_s: Some(2.0 * std::f64::consts::PI / value.im.abs()),
            time_constant_s: None,
            stable: value.re < 0.0,
            neutral: false,
            real_pair: false,
        }
    } else {
        // wn > neutral_below >= 0, so λ != 0 here.
        let lambda = value.re;
        Mode {
            name,
            eigenvalue: Complex::new(lambda, 0.0),
            natural_frequency_rad_s: wn,
            damping_ratio: if lambda > 0.0 { -1.0 } else { 1.0 },
            period_s: None,
            time_constant_s: Some(1.0 / wn),
            stable: lambda < 0.0,
            neutral: false,
            real_pair: false,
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
        // The two real pitch roots are the short period, split (issue 6, item 7a).
        assert_eq!(
            names,
            [
                ModeKind::ShortPeriod,
                ModeKind::ShortPeriod,
                ModeKind::Phugoid,
                ModeKind::Height
            ]
        );
        let pair: Vec<bool> = modes.iter().map(|m| m.real_pair).collect();
        assert_eq!(pair, [true, true, false, false]);
        assert!((modes[0].eigenvalue.re + 2.5).abs() < 1e-9);
        assert!(modes[0].stable && modes[0].damping_ratio == 1.0);
        assert_eq!(modes[0].label(), "short period (real pair)");
        assert!((modes[1].eigenvalue.re - 0.4).abs() < 1e-9);
        assert!(!modes[1].stable && modes[1].damping_ratio == -1.0);
        assert!((modes[1].time_constant_s.unwrap() - 2.5).abs() < 1e-8);
        assert_eq!(
            modes[1].label(),
            "short period (real pair, unstable: pitch divergence)"
        );
        assert!(!modes[2].stable && modes[2].damping_ratio < 0.0);
        assert_eq!(modes[2].label(), "phugoid");
        assert!(!modes[3].stable && (modes[3].eigenvalue.re - 2e-4).abs() < 1e-9);
        assert!(modes.iter().all(|m| !m.neutral));
        let json = serde_json::to_value(&modes).unwrap();
        assert_eq!(json[1]["name"], "short_period");
        assert_eq!(json[1]["real_pair"], true);
        assert_eq!(json[1]["stable"], false);
        assert!(json[1]["time_constant_s"].is_f64());
    }

    #[test]
    fn one_real_pitch_root_is_not_a_short_period_pair() {
        // Same structure, but the fast pitch root −2.5 is moved into the flight path
        // (V, γ): a single pitch-dominated real root is no pair and stays `Real`.
        let mut j = DMatrix::zeros(5, 5);
        j[(0, 0)] = -2.5;
        j[(1, 1)] = 0.4;
        j[(2, 2)] = 0.001;
        j[(2, 3)] = 0.04;
        j[(3, 2)] = -0.04;
        j[(3, 3)] = 0.001;
        j[(4, 4)] = 2e-4;
        #[rustfmt::skip]
        let t = DMatrix::from_row_slice(5, 5, &[
            2.0,  1.0,   1.0e4, 5.0e3, 1000.0,
            300.0, 0.2,  250.0, 10.0,  1.0,
            1.0,  0.05,  1.0,   0.0,   0.0,
            0.01, 1.0,   1.0,   0.1,   0.0,
            0.0,  0.4,   0.001, 0.04,  0.0,
        ]);
        let a = &t * j * t.clone().try_inverse().unwrap();
        let modes = classify_modes(&a).unwrap();
        assert!(
            modes
                .iter()
                .all(|m| m.name != ModeKind::ShortPeriod && !m.real_pair),
            "{modes:?}"
        );
        let divergence = modes.iter().find(|m| (m.eigenvalue.re - 0.4).abs() < 1e-9);
        assert_eq!(divergence.unwrap().name, ModeKind::Real);
    }

    #[test]
    fn a_root_at_round_off_is_neutral() {
        // The synthetic model with its height root replaced by values around the
        // threshold NEUTRAL_REL_TOL · ρ(A) = 1e-9 · 3 rad/s: ±1e-17 (the residue the
        // Winged-Cone example gives) and ±2e-9 are neutral; 1e-8 is a real, slow root.
        let (sp, ph) = (pair(3.0, 0.05), pair(0.03, 0.01));
        for (root, neutral) in [
            (-1e-17, true),
            (1e-17, true),
            (0.0, true),
            (-2e-9, true),
            (2e-9, true),
            (-1e-8, false),
            (1e-8, false),
        ] {
            let (a, _, _) = synthetic_longitudinal(sp, ph, root);
            let modes = classify_modes(&a).unwrap();
            let m = &modes[2];
            assert_eq!(m.name, ModeKind::Height, "{root}: {modes:?}");
            assert_eq!(m.neutral, neutral, "{root}: {m:?}");
            if neutral {
                assert!(!m.stable && m.damping_ratio == 0.0, "{m:?}");
                assert!(m.time_constant_s.is_none() && m.period_s.is_none());
                assert_eq!(m.label(), "height mode (neutral)");
            } else {
                assert_eq!(m.stable, root < 0.0);
                assert_eq!(m.damping_ratio, -root.signum());
                // 1/|λ| to the accuracy of the computed root (a few 1e-16 · ‖A‖ in λ).
                let tc = m.time_constant_s.unwrap();
                assert!((tc * root.abs() - 1.0).abs() < 1e-6, "{tc}");
                assert_eq!(m.label(), "height mode");
            }
            // The other modes are untouched by the threshold.
            assert!(modes[..2].iter().all(|m| !m.neutral && m.stable));
        }
    }

    #[test]
    fn mode_record_for_zero_root() {
        // λ = 0 exactly is neutral even with a zero threshold (ρ(A) = 0).
        let m = mode_from_eigenvalue(ModeKind::Height, real(0.0), 0.0);
        assert_eq!(m.time_constant_s, None);
        assert_eq!(m.damping_ratio, 0.0);
        assert!(!m.stable && m.neutral);
        // Just above the threshold: an ordinary real root.
        let m = mode_from_eigenvalue(ModeKind::Real, real(-2e-9), 1e-9);
        assert!(m.stable && !m.neutral && m.damping_ratio == 1.0);
        assert!((m.time_constant_s.unwrap() - 5e8).abs() < 1e-15 * 5e8);
        // A pair below the threshold is neutral too: no period.
        let m = mode_from_eigenvalue(ModeKind::Real, Complex::new(1e-12, 1e-11), 1e-9);
        assert!(m.neutral && m.period_s.is_none() && !m.stable);
    }
}
