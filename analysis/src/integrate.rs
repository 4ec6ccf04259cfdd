//! Fixed-step and adaptive explicit Runge–Kutta integrators for small,
//! statically sized ODE systems `x' = f(t, x)` with `x: SVector<f64, N>`.
//!
//! * [`rk4_step`] — one step of the classic fourth-order Runge–Kutta method.
//! * [`Dopri5`] — Dormand–Prince 5(4) with embedded error estimate, FSAL,
//!   a PI step-size controller and step-size memory across calls, intended for
//!   integrating one zero-order-hold interval at a time.
//!
//! All stepping paths are allocation-free (stack-allocated `SVector`s only)
//! and monomorphised over the right-hand side type `F`.

use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Advances `x' = f(t, x)` by one step of the classic fourth-order
/// Runge–Kutta method and returns the state at `t + dt`.
///
/// Butcher tableau:
///
/// ```text
///   0   |
///  1/2  | 1/2
///  1/2  |  0   1/2
///   1   |  0    0    1
/// ------+---------------------
///       | 1/6  1/3  1/3  1/6
/// ```
///
/// Exactly four evaluations of `f` are made. `dt` may be negative
/// (integration backwards in time). No finiteness checks are performed: a
/// non-finite derivative propagates into the returned state.
#[must_use]
pub fn rk4_step<S, const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &SVector<S, N>,
    dt: f64,
) -> SVector<S, N>
where
    S: DualNum<Primitive = f64> + Copy,
    F: FnMut(f64, &SVector<S, N>) -> SVector<S, N>,
{
    // For S = f64, S::from is the identity: the same arithmetic as an f64-only RK4.
    let half = S::from(0.5 * dt);
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * dt, &(x + k1 * half));
    let k3 = f(t + 0.5 * dt, &(x + k2 * half));
    let k4 = f(t + dt, &(x + k3 * S::from(dt)));
    x + (k1 + (k2 + k3) * S::from(2.0) + k4) * S::from(dt / 6.0)
}

/// Errors reported by the integrators in this module.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum IntegrateError {
    /// A state component or a derivative component returned by the
    /// right-hand side is NaN or infinite.
    #[error("non-finite value in component {index} at t = {t}")]
    NonFinite {
        /// Time at which the non-finite value was produced or observed \[s\].
        t: f64,
        /// Index of the offending state/derivative component.
        index: usize,
    },
    /// The error controller asked for a step smaller than `h_min`.
    #[error("step size {h} fell below h_min = {h_min} at t = {t}")]
    StepTooSmall {
        /// Time reached when the step was rejected \[s\].
        t: f64,
        /// Magnitude of the step size the controller asked for \[s\].
        h: f64,
        /// Configured minimum step size \[s\].
        h_min: f64,
    },
    /// More than `max_steps` step attempts in one call.
    #[error("exceeded max_steps = {max_steps} at t = {t}")]
    TooManySteps {
        /// Time reached when the budget ran out \[s\].
        t: f64,
        /// Configured step budget per call.
        max_steps: usize,
    },
    /// A setting (or an integration bound) is out of range.
    #[error("invalid setting {name} = {}: {reason}", waverider_model::error::DisplayNumber(*.value))]
    InvalidSettings {
        /// Name of the offending field or argument.
        name: &'static str,
        /// Offending value (converted to `f64`).
        value: f64,
        /// Why the value is rejected.
        reason: &'static str,
    },
}

/// Settings of the adaptive [`Dopri5`] integrator.
///
/// Missing fields take their [`Default`] value when deserialised. Note that
/// the default `h_max` is `f64::INFINITY`, which some serde formats (e.g.
/// JSON) cannot represent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AdaptiveSettings {
    /// Relative tolerance per component (dimensionless, finite, > 0).
    /// Default `1e-10`.
    pub rtol: f64,
    /// Absolute tolerance per component, in units of the state
    /// (finite, > 0). Default `1e-12`.
    pub atol: f64,
    /// Initial step size \[s\] used on the first call (or after
    /// [`Dopri5::reset`]); `None` selects Hairer's starting-step heuristic.
    /// Clamped to `[h_min, h_max]`. Default `None`.
    pub h_initial: Option<f64>,
    /// Minimum step size \[s\] (finite, >= 0): a rejected step that would
    /// shrink below it yields [`IntegrateError::StepTooSmall`]. The final
    /// step clipped to land on `t1` may be shorter. Default `1e-12`.
    pub h_min: f64,
    /// Maximum step size \[s\] (> 0, may be infinite, >= `h_min`).
    /// Default `f64::INFINITY`.
    pub h_max: f64,
    /// Maximum number of step attempts (accepted + rejected) per call to
    /// [`Dopri5::integrate`] (>= 1). Default `1_000_000`.
    pub max_steps: usize,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            h_initial: None,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

impl AdaptiveSettings {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`IntegrateError::InvalidSettings`] naming the first offending field:
    /// `rtol`/`atol` not finite and positive, `h_initial` given but not
    /// finite and positive, `h_min` NaN/infinite/negative, `h_max` NaN or
    /// non-positive, `h_min > h_max`, or `max_steps == 0`.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        let invalid = |name, value, reason| {
            Err(IntegrateError::InvalidSettings {
                name,
                value,
                reason,
            })
        };
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return invalid("rtol", self.rtol, "must be finite and > 0");
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return invalid("atol", self.atol, "must be finite and > 0");
        }
        if let Some(h) = self.h_initial {
            if !(h.is_finite() && h > 0.0) {
                return invalid("h_initial", h, "must be finite and > 0");
            }
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return invalid("h_min", self.h_min, "must be finite and >= 0");
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return invalid("h_max", self.h_max, "must be > 0 (may be infinite)");
        }
        if self.h_min > self.h_max {
            return invalid("h_min", self.h_min, "must not exceed h_max");
        }
        if self.max_steps == 0 {
            return invalid("max_steps", 0.0, "must be >= 1");
        }
        Ok(())
    }
}

/// Work counters of the adaptive integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepStats {
    /// Number of accepted steps.
    pub accepted: usize,
    /// Number of rejected step attempts.
    pub rejected: usize,
    /// Number of right-hand-side evaluations.
    pub evaluations: usize,
}

impl std::ops::AddAssign for StepStats {
    /// Adds the counters of `rhs` component-wise.
    fn add_assign(&mut self, rhs: Self) {
        self.accepted += rhs.accepted;
        self.rejected += rhs.rejected;
        self.evaluations += rhs.evaluations;
    }
}

// Dormand–Prince 5(4) coefficients (Dormand & Prince 1980; Hairer, Nørsett &
// Wanner, "Solving ODEs I", Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19_372.0 / 6561.0;
const A52: f64 = -25_360.0 / 2187.0;
const A53: f64 = 64_448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46_732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18_656.0;
// Fifth-order weights (= last row of A, which makes the method FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights E = B(5th) - B*(4th).
const E1: f64 = 71.0 / 57_600.0;
const E3: f64 = -71.0 / 16_695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17_253.0 / 339_200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Step-size controller (PI controller of Hairer's DOPRI5 code).
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const ERR_OLD_FLOOR: f64 = 1e-4;

/// Dormand–Prince 5(4) adaptive integrator with step-size memory.
///
/// The fifth-order solution is propagated (local extrapolation); the
/// embedded fourth-order solution only drives the error estimate
///
/// `err = sqrt( (1/N) Σ_i ( e_i / (atol + rtol·max(|x_i|, |x_new_i|)) )² )`,
///
/// and a step is accepted when `err <= 1`. The next step is
/// `h·clamp(0.9·err^(-0.17)·err_prev^(0.04), 0.2, 5)` (PI controller), with
/// no growth right after a rejection.
///
/// Each call to [`integrate`](Self::integrate) starts by evaluating the
/// right-hand side at `t0` (the FSAL stage is not carried across calls, since
/// the right-hand side — e.g. a held input — may change between intervals),
/// but the step size and controller memory are kept, so that consecutive
/// intervals do not restart the step-size search. When the last step of an
/// interval is clipped to land on `t1`, the remembered step is the smaller of
/// the unclipped step and the controller's proposal.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    settings: AdaptiveSettings,
    h_memory: Option<f64>,
    err_old: f64,
    totals: StepStats,
}

impl<const N: usize> Default for Dopri5<N> {
    /// Integrator with [`AdaptiveSettings::default`].
    fn default() -> Self {
        Self {
            settings: AdaptiveSettings::default(),
            h_memory: None,
            err_old: ERR_OLD_FLOOR,
            totals: StepStats::default(),
        }
    }
}

impl<const N: usize> Dopri5<N> {
    /// Creates an integrator after [`validating`](AdaptiveSettings::validate)
    /// `settings`.
    ///
    /// # Errors
    ///
    /// [`IntegrateError::InvalidSettings`] if `settings` fails validation.
    pub fn new(settings: AdaptiveSettings) -> Result<Self, IntegrateError> {
        settings.validate()?;
        Ok(Self {
            settings,
            ..Self::default()
        })
    }

    /// The settings in use.
    #[must_use]
    pub fn settings(&self) -> &AdaptiveSettings {
        &self.settings
    }

    /// Magnitude of the step size \[s\] that the next call will try first, or
    /// `None` before the first successful call (or after [`reset`](Self::reset)).
    #[must_use]
    pub fn last_step(&self) -> Option<f64> {
        self.h_memory
    }

    /// Work counters accumulated over all calls since construction or the
    /// last [`reset`](Self::reset), including work done in failed calls.
    #[must_use]
    pub fn totals(&self) -> StepStats {
        self.totals
    }

    /// Forgets the step-size and controller memory and zeroes the totals.
    pub fn reset(&mut self) {
        self.h_memory = None;
        self.err_old = ERR_OLD_FLOOR;
        self.totals = StepStats::default();
    }

    /// Integrates `x' = f(t, x)` from `(t0, x0)` to exactly `t1` (the last
    /// step is clipped) and returns the state at `t1` with the work done in
    /// this call. `t1 < t0` integrates backwards; `t1 == t0` returns `x0`
    /// without evaluating `f`.
    ///
    /// # Errors
    ///
    /// [`IntegrateError::NonFinite`] as soon as the initial state, an
    /// evaluated derivative or an accepted state has a NaN/infinite
    /// component (not treated as a step rejection);
    /// [`IntegrateError::StepTooSmall`]; [`IntegrateError::TooManySteps`];
    /// [`IntegrateError::InvalidSettings`] for non-finite `t0`/`t1`. On error
    /// the step-size memory is left unchanged; the work is still added to
    /// [`totals`](Self::totals).
    pub fn integrate<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x0: &SVector<f64, N>,
    ) -> Result<(SVector<f64, N>, StepStats), IntegrateError>
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let mut stats = StepStats::default();
        let result = self.run(f, t0, t1, x0, &mut stats);
        self.totals += stats;
        result.map(|x| (x, stats))
    }

    fn run<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x0: &SVector<f64, N>,
        stats: &mut StepStats,
    ) -> Result<SVector<f64, N>, IntegrateError>
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let s = self.settings;
        for (name, value) in [("t0", t0), ("t1", t1)] {
            if !value.is_finite() {
                return Err(IntegrateError::InvalidSettings {
                    name,
                    value,
                    reason: "integration bound must be finite",
                });
            }
        }
        check_finite(t0, x0)?;
        if t1 == t0 {
            return Ok(*x0);
        }
        let dir = (t1 - t0).signum();

        let mut k1 = eval(f, t0, x0, stats)?;
        let mut h = match (self.h_memory, s.h_initial) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => self.initial_step(f, (t0, t1), x0, &k1, stats)?,
        };
        h = h.clamp(s.h_min, s.h_max);

        let mut t = t0;
        let mut x = *x0;
        let mut err_old = self.err_old;
        let mut reject_last = false;
        let mut attempts = 0usize;
        loop {
            if attempts >= s.max_steps {
                return Err(IntegrateError::TooManySteps {
                    t,
                    max_steps: s.max_steps,
                });
            }
            attempts += 1;

            let remaining = (t1 - t) * dir;
            let last = 1.01 * h >= remaining;
            let h_try = if last { remaining } else { h };
            let hs = dir * h_try;
            let t_new = if last { t1 } else { t + hs };
            if t_new == t {
                return Err(IntegrateError::StepTooSmall {
                    t,
                    h: h_try,
                    h_min: s.h_min,
                });
            }

            let k2 = eval(f, t + C2 * hs, &(x + k1 * (hs * A21)), stats)?;
            let k3 = eval(f, t + C3 * hs, &(x + (k1 * A31 + k2 * A32) * hs), stats)?;
            let k4 = eval(
                f,
                t + C4 * hs,
                &(x + (k1 * A41 + k2 * A42 + k3 * A43) * hs),
                stats,
            )?;
            let k5 = eval(
                f,
                t + C5 * hs,
                &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * hs),
                stats,
            )?;
            let k6 = eval(
                f,
                t_new,
                &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * hs),
                stats,
            )?;
            let x_new = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * hs;
            let k7 = eval(f, t_new, &x_new, stats)?;
            let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * hs;
            let err = error_norm(&e, &x, &x_new, s.atol, s.rtol);

            if err <= 1.0 {
                check_finite(t_new, &x_new)?;
                stats.accepted += 1;
                let mut fac =
                    (SAFETY * err.powf(-EXPO1) * err_old.powf(BETA)).clamp(FAC_MIN, FAC_MAX);
                if reject_last {
                    fac = fac.min(1.0);
                }
                err_old = err.max(ERR_OLD_FLOOR);
                let mut h_next = (h_try * fac).min(s.h_max);
                t = t_new;
                x = x_new;
                k1 = k7;
                reject_last = false;
                if last {
                    if h_try < h {
                        h_next = h_next.min(h);
                    }
                    self.h_memory = Some(h_next.max(s.h_min));
                    self.err_old = err_old;
                    return Ok(x);
                }
                h = h_next.max(s.h_min);
            } else {
                stats.rejected += 1;
                let fac = if err.is_finite() {
                    (SAFETY * err.powf(-EXPO1)).clamp(FAC_MIN, 1.0)
                } else {
                    FAC_MIN
                };
                h = h_try * fac;
                reject_last = true;
                if h < s.h_min {
                    return Err(IntegrateError::StepTooSmall {
                        t,
                        h,
                        h_min: s.h_min,
                    });
                }
            }
        }
    }

    /// Hairer's starting-step heuristic (Hairer, Nørsett & Wanner, II.4),
    /// limited to the interval length and `h_max`. One extra evaluation.
    fn initial_step<F>(
        &self,
        f: &mut F,
        (t0, t1): (f64, f64),
        x0: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        stats: &mut StepStats,
    ) -> Result<f64, IntegrateError>
    where
        F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    {
        let (dir, span) = ((t1 - t0).signum(), (t1 - t0).abs());
        let s = &self.settings;
        let scale = x0.map(|v| s.atol + s.rtol * v.abs());
        let d0 = rms(&x0.component_div(&scale));
        let d1 = rms(&f0.component_div(&scale));
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(s.h_max).min(span);
        let x1 = x0 + f0 * (dir * h0);
        let f1 = eval(f, t0 + dir * h0, &x1, stats)?;
        let d2 = rms(&(f1 - f0).component_div(&scale)) / h0;
        let dmax = d1.max(d2);
        let h1 = if dmax <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dmax).powf(0.2)
        };
        Ok((100.0 * h0).min(h1).min(s.h_max).min(span))
    }
}

/// Evaluates `f` once, counting it, and checks the derivative is finite.
fn eval<const N: usize, F>(
    f: &mut F,
    t: f64,
    x: &SVector<f64, N>,
    stats: &mut StepStats,
) -> Result<SVector<f64, N>, IntegrateError>
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    stats.evaluations += 1;
    let d = f(t, x);
    check_finite(t, &d)?;
    Ok(d)
}

fn check_finite<const N: usize>(t: f64, v: &SVector<f64, N>) -> Result<(), IntegrateError> {
    match v.iter().position(|c| !c.is_finite()) {
        Some(index) => Err(IntegrateError::NonFinite { t, index }),
        None => Ok(()),
    }
}

fn rms<const N: usize>(v: &SVector<f64, N>) -> f64 {
    if N == 0 {
        0.0
    } else {
        (v.norm_squared() / N as f64).sqrt()
    }
}

fn error_norm<const N: usize>(
    e: &SVector<f64, N>,
    x: &SVector<f64, N>,
    x_new: &SVector<f64, N>,
    atol: f64,
    rtol: f64,
) -> f64 {
    if N == 0 {
        return 0.0;
    }
    let sum: f64 = e
        .iter()
        .zip(x.iter().zip(x_new.iter()))
        .map(|(ei, (a, b))| {
            let r = ei / (atol + rtol * a.abs().max(b.abs()));
            r * r
        })
        .sum();
    (sum / N as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector1, Vector2, Vector4};
    use std::f64::consts::PI;

    fn oscillator(_t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], -x[0])
    }

    fn kepler(_t: f64, s: &Vector4<f64>) -> Vector4<f64> {
        let r3 = (s[0] * s[0] + s[1] * s[1]).powf(1.5);
        Vector4::new(s[2], s[3], -s[0] / r3, -s[1] / r3)
    }

    fn settings(rtol: f64, atol: f64) -> AdaptiveSettings {
        AdaptiveSettings {
            rtol,
            atol,
            ..AdaptiveSettings::default()
        }
    }

    #[test]
    fn rk4_exponential_decay() {
        let k = 1.7;
        let mut f = |_t: f64, x: &Vector1<f64>| -k * x;
        let (n, dt) = (200, 0.01);
        let mut x = Vector1::new(2.0);
        for i in 0..n {
            x = rk4_step(&mut f, i as f64 * dt, &x, dt);
        }
        let exact = 2.0 * (-k * n as f64 * dt).exp();
        // global error ~ n (k dt)^5 / 120 = 2.4e-9 relative
        assert!((x[0] - exact).abs() < 5e-9 * exact, "{} vs {}", x[0], exact);
    }

    #[test]
    fn rk4_oscillator_fourth_order_convergence() {
        // 100 periods; final-state error vs cos/sin for n and 2n steps per period.
        let run = |per_period: usize| {
            let dt = 2.0 * PI / per_period as f64;
            let mut x = Vector2::new(1.0, 0.0);
            for i in 0..100 * per_period {
                x = rk4_step(&mut oscillator, i as f64 * dt, &x, dt);
            }
            let t = 100.0 * 2.0 * PI;
            (x - Vector2::new(t.cos(), -t.sin())).norm()
        };
        let e1 = run(100);
        let e2 = run(200);
        let ratio = e1 / e2;
        assert!(e1 < 1e-3 && e2 > 1e-10, "e1 = {e1}, e2 = {e2}");
        assert!(
            (ratio - 16.0).abs() < 0.5,
            "ratio = {ratio} (e1 = {e1}, e2 = {e2})"
        );
    }

    #[test]
    fn dopri5_exponential_decay() {
        let k = 3.0;
        let mut f = |_t: f64, x: &Vector1<f64>| -k * x;
        // atol far below |x| so that the relative tolerance governs throughout
        let mut dp = Dopri5::new(settings(1e-10, 1e-20)).unwrap();
        let (x, stats) = dp.integrate(&mut f, 0.0, 4.0, &Vector1::new(1.0)).unwrap();
        let exact = (-12.0f64).exp();
        assert!((x[0] - exact).abs() < 1e-9 * exact, "{} vs {}", x[0], exact);
        assert!(stats.accepted > 0);
        assert_eq!(dp.totals(), stats);
    }

    #[test]
    fn dopri5_oscillator_100_periods() {
        let mut dp = Dopri5::new(settings(1e-10, 1e-12)).unwrap();
        let t1 = 100.0 * 2.0 * PI;
        let (x, stats) = dp
            .integrate(&mut oscillator, 0.0, t1, &Vector2::new(1.0, 0.0))
            .unwrap();
        let err = (x - Vector2::new(t1.cos(), -t1.sin())).norm();
        // amplitude is 1, so this is the relative error after 100 periods
        assert!(err < 1e-8, "err = {err}, stats = {stats:?}");
        // and per period it is ~1e-10 or better
        let mut dp = Dopri5::new(settings(1e-10, 1e-12)).unwrap();
        let (x, _) = dp
            .integrate(&mut oscillator, 0.0, 2.0 * PI, &Vector2::new(1.0, 0.0))
            .unwrap();
        let err1 = (x - Vector2::new(1.0, 0.0)).norm();
        assert!(err1 < 1e-9, "one-period err = {err1}");
    }

    /// Position/velocity on a Kepler orbit (mu = 1, a = 1, periapsis on +x at
    /// t = 0) from Kepler's equation solved by Newton iteration.
    fn kepler_reference(e: f64, t: f64) -> Vector4<f64> {
        let m = t; // mean motion n = 1
        let mut ea = if e > 0.8 { PI } else { m };
        for _ in 0..50 {
            ea -= (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
        }
        let b = (1.0 - e * e).sqrt();
        let den = 1.0 - e * ea.cos();
        Vector4::new(
            ea.cos() - e,
            b * ea.sin(),
            -ea.sin() / den,
            b * ea.cos() / den,
        )
    }

    #[test]
    fn dopri5_kepler_orbit_e05() {
        let e = 0.5;
        let x0 = kepler_reference(e, 0.0);
        assert!((x0 - Vector4::new(0.5, 0.0, 0.0, 3f64.sqrt())).norm() < 1e-15);
        let energy = |s: &Vector4<f64>| {
            0.5 * (s[2] * s[2] + s[3] * s[3]) - 1.0 / (s[0] * s[0] + s[1] * s[1]).sqrt()
        };
        let ang_mom = |s: &Vector4<f64>| s[0] * s[3] - s[1] * s[2];
        let (e0, l0) = (energy(&x0), ang_mom(&x0));
        assert!((e0 + 0.5).abs() < 1e-15 && (l0 - 0.75f64.sqrt()).abs() < 1e-15);

        let rtol = 1e-10;
        let mut dp = Dopri5::new(settings(rtol, 1e-12)).unwrap();
        let period = 2.0 * PI;
        let mut x = x0;
        for p in 0..5 {
            let (t_a, t_b) = (p as f64 * period, (p + 1) as f64 * period);
            x = dp.integrate(&mut kepler, t_a, t_b, &x).unwrap().0;
            let n = (p + 1) as f64;
            // invariants drift by at most a few rtol per period
            assert!(
                (energy(&x) - e0).abs() < 10.0 * rtol * n,
                "energy drift {}",
                energy(&x) - e0
            );
            assert!(
                (ang_mom(&x) - l0).abs() < 10.0 * rtol * n,
                "L drift {}",
                ang_mom(&x) - l0
            );
            // returns to periapsis after each period; the energy error shifts
            // the period, so the phase (position) error grows ~ n^2
            assert!(
                (x - x0).norm() < 200.0 * rtol * n * n,
                "return error {}",
                (x - x0).norm()
            );
        }
        // intermediate point against Kepler's equation
        let t = period / 3.0;
        let mut dp = Dopri5::new(settings(rtol, 1e-12)).unwrap();
        let (x, _) = dp.integrate(&mut kepler, 0.0, t, &x0).unwrap();
        let err = (x - kepler_reference(e, t)).norm();
        assert!(err < 100.0 * rtol, "err vs Kepler equation = {err}");
    }

    #[test]
    fn dopri5_split_interval_matches_single_call() {
        let mut f = |t: f64, x: &Vector2<f64>| Vector2::new(x[1], -x[0] + 0.3 * t.sin() * x[1]);
        let x0 = Vector2::new(0.7, -0.2);
        let mut one = Dopri5::new(AdaptiveSettings::default()).unwrap();
        let (xa, _) = one.integrate(&mut f, 0.0, 1.0, &x0).unwrap();
        let mut two = Dopri5::new(AdaptiveSettings::default()).unwrap();
        let (xm, s1) = two.integrate(&mut f, 0.0, 0.5, &x0).unwrap();
        let h_mem = two.last_step().unwrap();
        assert!(h_mem > 0.0);
        let (xb, s2) = two.integrate(&mut f, 0.5, 1.0, &xm).unwrap();
        assert!((xa - xb).norm() < 1e-9, "diff = {}", (xa - xb).norm());
        let mut sum = s1;
        sum += s2;
        assert_eq!(two.totals(), sum);
    }

    #[test]
    fn dopri5_zoh_intervals_against_closed_form() {
        // x' = -a x + u_k held over each 0.01 s interval:
        // x_{k+1} = u_k/a + (x_k - u_k/a) e^{-a dt}
        let (a, dt) = (4.0, 0.01);
        let mut dp = Dopri5::<1>::new(AdaptiveSettings::default()).unwrap();
        let (mut x, mut x_ref) = (Vector1::new(1.0), 1.0f64);
        let mut t_seen_max = f64::NEG_INFINITY;
        for k in 0..1000 {
            let u = (0.37 * k as f64).sin();
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            let mut f = |t: f64, x: &Vector1<f64>| {
                t_seen_max = t_seen_max.max(t);
                Vector1::new(-a * x[0] + u)
            };
            x = dp.integrate(&mut f, t0, t1, &x).unwrap().0;
            assert_eq!(t_seen_max, t1, "must land exactly on t1");
            x_ref = u / a + (x_ref - u / a) * (-a * dt).exp();
        }
        assert!((x[0] - x_ref).abs() < 1e-9, "{} vs {}", x[0], x_ref);
    }

    #[test]
    fn dopri5_step_memory_saves_work() {
        // Fast oscillator: natural step well below the 0.01 s interval.
        let w = 200.0;
        let mut f = |_t: f64, x: &Vector2<f64>| Vector2::new(x[1], -w * w * x[0]);
        let x0 = Vector2::new(1.0, 0.0);
        let (dt, n) = (0.01, 200);
        let mut kept = Dopri5::new(AdaptiveSettings::default()).unwrap();
        let mut fresh_totals = StepStats::default();
        let (mut xk, mut xf) = (x0, x0);
        for k in 0..n {
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            xk = kept.integrate(&mut f, t0, t1, &xk).unwrap().0;
            let mut fresh = Dopri5::new(AdaptiveSettings::default()).unwrap();
            xf = fresh.integrate(&mut f, t0, t1, &xf).unwrap().0;
            fresh_totals += fresh.totals();
        }
        let t = n as f64 * dt;
        let exact = Vector2::new((w * t).cos(), -w * (w * t).sin());
        assert!(
            (xk - exact).norm() < 1e-6 * w,
            "err = {}",
            (xk - exact).norm()
        );
        let kept_totals = kept.totals();
        assert!(
            kept_totals.evaluations < fresh_totals.evaluations,
            "kept {kept_totals:?} vs fresh {fresh_totals:?}"
        );
        assert!(
            kept_totals.rejected * 10 <= kept_totals.accepted,
            "{kept_totals:?}"
        );
    }

    #[test]
    fn dopri5_error_decreases_with_rtol() {
        // x' = x cos t, x(t) = exp(sin t)
        let mut f = |t: f64, x: &Vector1<f64>| x * t.cos();
        let t1: f64 = 10.0;
        let exact = t1.sin().exp();
        let mut prev = f64::INFINITY;
        for rtol in [1e-3, 1e-5, 1e-7, 1e-9, 1e-11] {
            let mut dp = Dopri5::new(settings(rtol, rtol * 1e-2)).unwrap();
            let (x, _) = dp.integrate(&mut f, 0.0, t1, &Vector1::new(1.0)).unwrap();
            let err = (x[0] - exact).abs();
            assert!(err < prev, "rtol {rtol}: err {err} not below {prev}");
            assert!(err < 1e3 * rtol, "rtol {rtol}: err {err}");
            prev = err;
        }
        assert!(prev < 1e-9);
    }

    #[test]
    fn dopri5_backward_and_empty_interval() {
        let mut f = |_t: f64, x: &Vector1<f64>| -x;
        let mut dp = Dopri5::new(AdaptiveSettings::default()).unwrap();
        let (x, _) = dp.integrate(&mut f, 2.0, 0.0, &Vector1::new(1.0)).unwrap();
        assert!((x[0] - 2f64.exp()).abs() < 1e-9 * 2f64.exp());
        let (x, s) = dp.integrate(&mut f, 1.0, 1.0, &Vector1::new(3.0)).unwrap();
        assert_eq!((x[0], s), (3.0, StepStats::default()));
    }

    #[test]
    fn dopri5_nan_rhs_reports_component_and_time() {
        let mut f = |t: f64, x: &Vector2<f64>| {
            let v = if t > 0.3 { f64::NAN } else { -x[1] };
            Vector2::new(-x[0], v)
        };
        let mut dp = Dopri5::new(AdaptiveSettings::default()).unwrap();
        match dp.integrate(&mut f, 0.0, 1.0, &Vector2::new(1.0, 1.0)) {
            Err(IntegrateError::NonFinite { t, index }) => {
                assert_eq!(index, 1);
                assert!(t > 0.3 && t <= 1.0, "t = {t}");
            }
            other => panic!("expected NonFinite, got {other:?}"),
        }
        assert!(dp.last_step().is_none());
        let x0 = Vector4::new(0.0, 1.0, f64::INFINITY, 0.0);
        let mut dp4 = Dopri5::<4>::default();
        assert_eq!(
            dp4.integrate(&mut kepler, 0.5, 1.0, &x0).unwrap_err(),
            IntegrateError::NonFinite { t: 0.5, index: 2 }
        );
    }

    #[test]
    fn dopri5_stiff_with_large_h_min_fails() {
        let lambda = 1e6;
        let mut f = |t: f64, x: &Vector1<f64>| Vector1::new(-lambda * (x[0] - t.cos()));
        let s = AdaptiveSettings {
            rtol: 1e-6,
            atol: 1e-9,
            h_min: 1e-3,
            ..AdaptiveSettings::default()
        };
        let mut dp = Dopri5::new(s).unwrap();
        match dp.integrate(&mut f, 0.0, 1.0, &Vector1::new(0.0)) {
            Err(IntegrateError::StepTooSmall { h, h_min, .. }) => {
                assert!(h < h_min && h_min == 1e-3);
            }
            other => panic!("expected StepTooSmall, got {other:?}"),
        }
        // with a small h_min it gets through (stability-limited steps)
        let mut dp = Dopri5::new(AdaptiveSettings { h_min: 1e-12, ..s }).unwrap();
        let (x, st) = dp.integrate(&mut f, 0.0, 0.01, &Vector1::new(0.0)).unwrap();
        assert!((x[0] - 0.01f64.cos()).abs() < 1e-5, "{}", x[0]);
        assert!(st.accepted > 1000, "{st:?}");
    }

    #[test]
    fn dopri5_too_many_steps() {
        let s = AdaptiveSettings {
            max_steps: 50,
            ..AdaptiveSettings::default()
        };
        let mut dp = Dopri5::new(s).unwrap();
        match dp.integrate(&mut oscillator, 0.0, 200.0 * PI, &Vector2::new(1.0, 0.0)) {
            Err(IntegrateError::TooManySteps { t, max_steps }) => {
                assert_eq!(max_steps, 50);
                assert!(t > 0.0 && t < 200.0 * PI);
            }
            other => panic!("expected TooManySteps, got {other:?}"),
        }
        assert_eq!(dp.totals().accepted + dp.totals().rejected, 50);
    }

    #[test]
    fn invalid_settings_rejected() {
        let d = AdaptiveSettings::default();
        assert!(d.validate().is_ok());
        let cases: [(AdaptiveSettings, &str); 10] = [
            (AdaptiveSettings { rtol: 0.0, ..d }, "rtol"),
            (AdaptiveSettings { rtol: -1e-6, ..d }, "rtol"),
            (
                AdaptiveSettings {
                    rtol: f64::NAN,
                    ..d
                },
                "rtol",
            ),
            (AdaptiveSettings { atol: 0.0, ..d }, "atol"),
            (
                AdaptiveSettings {
                    atol: f64::NAN,
                    ..d
                },
                "atol",
            ),
            (
                AdaptiveSettings {
                    h_initial: Some(-0.1),
                    ..d
                },
                "h_initial",
            ),
            (
                AdaptiveSettings {
                    h_min: f64::NAN,
                    ..d
                },
                "h_min",
            ),
            (
                AdaptiveSettings {
                    h_max: f64::NAN,
                    ..d
                },
                "h_max",
            ),
            (
                AdaptiveSettings {
                    h_min: 1.0,
                    h_max: 0.1,
                    ..d
                },
                "h_min",
            ),
            (AdaptiveSettings { max_steps: 0, ..d }, "max_steps"),
        ];
        for (s, field) in cases {
            match s.validate() {
                Err(IntegrateError::InvalidSettings { name, .. }) => assert_eq!(name, field),
                other => panic!("{s:?}: expected InvalidSettings, got {other:?}"),
            }
            assert!(Dopri5::<1>::new(s).is_err());
        }
        let mut dp = Dopri5::<1>::default();
        let mut f = |_t: f64, x: &Vector1<f64>| -x;
        assert!(matches!(
            dp.integrate(&mut f, 0.0, f64::NAN, &Vector1::new(1.0)),
            Err(IntegrateError::InvalidSettings { name: "t1", .. })
        ));
    }

    #[test]
    fn given_initial_step_is_used() {
        let s = AdaptiveSettings {
            h_initial: Some(1e-3),
            ..AdaptiveSettings::default()
        };
        let mut dp = Dopri5::new(s).unwrap();
        let mut f = |_t: f64, x: &Vector1<f64>| -x;
        let (x, st) = dp.integrate(&mut f, 0.0, 1.0, &Vector1::new(1.0)).unwrap();
        assert!((x[0] - (-1f64).exp()).abs() < 1e-10);
        // no heuristic evaluation: 1 initial + 6 per attempt
        assert_eq!(st.evaluations, 1 + 6 * (st.accepted + st.rejected));
        dp.reset();
        assert_eq!(dp.totals(), StepStats::default());
        assert!(dp.last_step().is_none());
    }
}
