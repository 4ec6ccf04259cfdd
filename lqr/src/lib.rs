//! # waverider-lqr
//!
//! A gain-scheduled linear-quadratic regulator with integral action on altitude and speed:
//! the linear baseline a nonlinear design is compared with. It is written **only through
//! the workbench's public API**, as a user's own crate would write a law: the controller's
//! model ([`DesignVehicle`]), its trim ([`trim`]), its Jacobians by dual numbers
//! ([`jacobians`]), the Riccati solver ([`solve_care`]), and the traits the workflows fly
//! a law through ([`FlightLaw`], [`LawDesign`]). Nothing here is private to the crates it
//! uses.
//!
//! ## The law
//!
//! At the reference (h₀, V₀) the controller's model is trimmed in level flight,
//! `x₀ = (h₀, V₀, 0, α₀, 0)`, `u₀ = (η₀, δ₀)`, and linearised there:
//! `ẋ ≈ A (x − x₀) + B (u − u₀)`. Two integrators are appended,
//! `ż = (h − h₀, V − V₀)`, so that the regulated state is
//!
//! ```text
//! e = (h − h₀, V − V₀, γ, θ − α₀, q, z_h, z_V)        (7 states)
//! A_e = [[A, 0], [C_I, 0]],  B_e = [B; 0],  C_I = rows h and V of the identity
//! ```
//!
//! and the gain `K = R⁻¹ B_eᵀ P` solves the Riccati equation
//! `A_eᵀ P + P A_e − P B_e R⁻¹ B_eᵀ P + Q = 0`, with the weights of Bryson's rule:
//! `Q = diag(1/e_max²)`, `R = diag(1/u_max²)` ([`LqrWeights`]). The control is
//!
//! ```text
//! u = sat(u₀ − K ê),    ê = e with h − h₀ and V − V₀ clipped to ±(h_clip, V_clip)
//! ```
//!
//! saturated to the vehicle's throttle and elevator limits. The clipping bounds what a
//! large reference step asks of the linear law (a climb at bounded error instead of a
//! command far outside the linearisation), as the paper's guidance bounds its errors.
//!
//! An equilibrium beyond the limits (a model-error case whose drag the throttle cannot
//! hold) is still designed on: the commands saturate there and the flight reports it.
//!
//! **Scheduling.** The trim, the linearisation and the gain are recomputed at every
//! reference switch and at every fuel-gauge refresh (the model's mass changes the trim);
//! the integrators restart at zero at a reference switch.
//!
//! **Anti-windup and the AoA limits.** The LQR has no attitude command to bound, so it
//! holds the AoA limits by conditional integration: the integrators stop while an input
//! is saturated, an error is clipped, or the angle of attack is outside its limits; the
//! flight reports the AoA excursions as for any law.
//!
//! **Lyapunov function.** `W = eᵀ P e` (unclipped e), the cost-to-go of the linearised loop:
//! along the linear closed loop, `Ẇ = −eᵀ (Q + Kᵀ R K) e`. With Bryson's weights (Q in
//! 1/e², R in 1/u²) the cost rate is dimensionless and W is in seconds. It fills all three
//! of the flight's Lyapunov columns (`w0`, `w1`, `w2`) and is labelled on the last: the law
//! has one function, not the paper's nested three.

#![warn(missing_docs)]

pub mod certificate;

use nalgebra::{DMatrix, SMatrix, SVector};
use num_dual::{Dual, DualNum};
use serde::{Deserialize, Serialize};
use std::path::Path;
use waverider_analysis::flight::{LawDesign, StartDesign};
use waverider_analysis::linearize::jacobians;
use waverider_analysis::riccati::{solve_care, CareSolution};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::tune::{GainRange, RegionCheck, TunableLaw};
use waverider_analysis::verify::certify::shell::LawRegionSettings;
use waverider_analysis::{AnalysisError, Complex};
use waverider_design::{
    ControlOutput, DesignError, FlightLaw, GainScalar, GainsFile, Reference, Saturations, WithGains,
};
use waverider_model::{
    trim, DesignVehicle, InputLimits, InputVector, ModelScaling, Plant, StateVector, TrimError,
    TrimPoint, TrimSettings, VehicleParams,
};

/// The law's name (`--law lqr`, `law = "lqr"`).
pub const NAME: &str = "lqr";

/// Regulated states: the five of the vehicle and the two integrators.
pub const N_E: usize = 7;

/// The names of the regulated states, with units.
pub const STATE_NAMES: [&str; N_E] = [
    "h_err_m",
    "v_err_mps",
    "gamma_rad",
    "theta_err_rad",
    "q_rad_s",
    "h_int_m_s",
    "v_int_m",
];

/// The law's own states (the integrators), with units.
pub const INTEGRATOR_NAMES: [&str; 2] = ["h_int_m_s", "v_int_m"];

/// The LQR's weights by Bryson's rule — the largest deviation of each regulated state and
/// input that is acceptable, `Q = diag(1/e_max²)`, `R = diag(1/u_max²)` — and the error
/// clipping of the law (a gains file's `[lqr]` table; every key is required to be
/// positive and finite, unknown keys are refused).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LqrWeights {
    /// Altitude deviation, m.
    pub altitude_m: f64,
    /// Speed deviation, m/s.
    pub speed_mps: f64,
    /// Flight-path angle, deg.
    pub gamma_deg: f64,
    /// Attitude deviation from the trim, deg.
    pub theta_deg: f64,
    /// Pitch rate, deg/s.
    pub q_deg_s: f64,
    /// Altitude integral, m·s.
    pub altitude_integral_m_s: f64,
    /// Speed integral, m.
    pub speed_integral_m: f64,
    /// Throttle deviation (throttle is dimensionless).
    pub eta: f64,
    /// Elevator deviation, deg.
    pub delta_deg: f64,
    /// The altitude error the law acts on is clipped to ±this, m.
    pub altitude_clip_m: f64,
    /// The speed error the law acts on is clipped to ±this, m/s.
    pub speed_clip_mps: f64,
}

impl Default for LqrWeights {
    fn default() -> LqrWeights {
        LqrWeights {
            altitude_m: 10.0,
            speed_mps: 2.0,
            gamma_deg: 0.5,
            theta_deg: 2.0,
            q_deg_s: 2.0,
            altitude_integral_m_s: 100.0,
            speed_integral_m: 20.0,
            eta: 0.1,
            delta_deg: 2.0,
            altitude_clip_m: 100.0,
            speed_clip_mps: 10.0,
        }
    }
}

/// The weights' names as in the `[lqr]` table, in the order of [`LqrWeights::values`].
pub const WEIGHT_NAMES: [&str; 11] = [
    "altitude_m",
    "speed_mps",
    "gamma_deg",
    "theta_deg",
    "q_deg_s",
    "altitude_integral_m_s",
    "speed_integral_m",
    "eta",
    "delta_deg",
    "altitude_clip_m",
    "speed_clip_mps",
];

impl LqrWeights {
    /// The values in the order of [`WEIGHT_NAMES`].
    pub fn values(&self) -> [f64; 11] {
        [
            self.altitude_m,
            self.speed_mps,
            self.gamma_deg,
            self.theta_deg,
            self.q_deg_s,
            self.altitude_integral_m_s,
            self.speed_integral_m,
            self.eta,
            self.delta_deg,
            self.altitude_clip_m,
            self.speed_clip_mps,
        ]
    }

    /// Refuses a weight that is not finite and positive, by name.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (name, v) in WEIGHT_NAMES.iter().zip(self.values()) {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::InvalidSetting {
                    name: format!("lqr.{name}"),
                    value: v,
                    reason: "must be finite and positive (the largest acceptable deviation)".into(),
                });
            }
        }
        Ok(())
    }

    /// The weights of a gains file's `[lqr]` table (`text` is the whole file; the other
    /// tables are not read here). Missing keys take their defaults; unknown keys are
    /// refused by name.
    pub fn from_gains_toml(text: &str, source_name: &str) -> Result<LqrWeights, DesignError> {
        let parse = |message: String| DesignError::Parse {
            source_name: source_name.to_string(),
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse(e.to_string()))?;
        let weights = match table.get("lqr") {
            None => LqrWeights::default(),
            Some(v) => v
                .clone()
                .try_into::<LqrWeights>()
                .map_err(|e| parse(format!("[lqr]: {e}")))?,
        };
        weights.validate()?;
        Ok(weights)
    }

    /// A gains file read once: its [`GainsFile`] and its `[lqr]` weights (defaults when the
    /// table is absent), each validated, errors naming the file.
    pub fn read_gains_file(path: &Path) -> Result<(GainsFile, LqrWeights), DesignError> {
        let text = GainsFile::read_text(path)?;
        let source = path.display().to_string();
        Ok((
            GainsFile::from_toml_str(&text, &source)?,
            LqrWeights::from_gains_toml(&text, &source)?,
        ))
    }

    /// `Q = diag(1/e_max²)` (angles in rad) of the regulated state [`STATE_NAMES`].
    pub fn state_weight(&self) -> SVector<f64, N_E> {
        let max = [
            self.altitude_m,
            self.speed_mps,
            self.gamma_deg.to_radians(),
            self.theta_deg.to_radians(),
            self.q_deg_s.to_radians(),
            self.altitude_integral_m_s,
            self.speed_integral_m,
        ];
        SVector::from_fn(|i, _| 1.0 / (max[i] * max[i]))
    }

    /// `R = diag(1/u_max²)` of the inputs (η, δ rad).
    pub fn input_weight(&self) -> SVector<f64, 2> {
        let max = [self.eta, self.delta_deg.to_radians()];
        SVector::from_fn(|i, _| 1.0 / (max[i] * max[i]))
    }
}

/// The design at one reference: the trim, the augmented linearisation and its LQR.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrDesignPoint {
    /// The controller's model trimmed at the reference (level flight).
    pub trim: TrimPoint,
    /// The trim respects the input and AoA limits; when it does not (the equilibrium needs
    /// more throttle than there is, say), the design is made at the equilibrium all the
    /// same, and the saturated commands hold the nearest they can.
    pub trim_within_limits: bool,
    /// The augmented state matrix `A_e` (7×7).
    pub a: SMatrix<f64, N_E, N_E>,
    /// The augmented input matrix `B_e` (7×2).
    pub b: SMatrix<f64, N_E, 2>,
    /// The gain K (2×7): `u = u₀ − K e`.
    pub k: SMatrix<f64, 2, N_E>,
    /// The Riccati solution P (7×7): `W = eᵀ P e`.
    pub p: SMatrix<f64, N_E, N_E>,
    /// The eigenvalues of `A_e − B_e K`, 1/s.
    pub closed_loop_eigenvalues: Vec<Complex>,
    /// The Riccati equation's relative residual.
    pub relative_residual: f64,
}

impl LqrDesignPoint {
    /// Trims `model` at (h₀ m, V₀ m/s), linearises it there (one dual-number evaluation)
    /// and solves the Riccati equation of the augmented system with `weights`.
    pub fn design(
        model: &DesignVehicle,
        weights: &LqrWeights,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<LqrDesignPoint, DesignError> {
        weights.validate()?;
        model.check_operating_point(altitude_m, speed_mps)?;
        let law_error = |message: String| DesignError::Law { law: NAME, message };
        // An equilibrium beyond a limit (a model-error case whose drag the throttle cannot
        // hold) is still the point to linearise at: the commands then saturate there.
        let (t, trim_within_limits) =
            match trim(model, altitude_m, speed_mps, &TrimSettings::default()) {
                Ok(t) => (t, true),
                Err(TrimError::LimitViolated { point, .. }) => (*point, false),
                Err(e) => {
                    return Err(law_error(format!(
                        "no equilibrium of the controller's model at the reference \
                         ({altitude_m} m, {speed_mps} m/s) to design on: {e}"
                    )))
                }
            };
        let j = jacobians(model, &t.state(), &t.input(), &[]);
        let mut a = SMatrix::<f64, N_E, N_E>::zeros();
        let mut b = SMatrix::<f64, N_E, 2>::zeros();
        a.fixed_view_mut::<5, 5>(0, 0).copy_from(&j.a);
        b.fixed_view_mut::<5, 2>(0, 0).copy_from(&j.b);
        a[(5, 0)] = 1.0; // ż_h = h − h₀
        a[(6, 1)] = 1.0; // ż_V = V − V₀
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
            weights.state_weight().as_slice(),
        ));
        let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
            weights.input_weight().as_slice(),
        ));
        let da = DMatrix::from_column_slice(N_E, N_E, a.as_slice());
        let db = DMatrix::from_column_slice(N_E, 2, b.as_slice());
        let CareSolution {
            p,
            k,
            closed_loop_eigenvalues,
            relative_residual,
        } = solve_care(&da, &db, &q, &r).map_err(|e: AnalysisError| {
            law_error(format!(
                "no LQR gain at the reference ({altitude_m} m, {speed_mps} m/s): {e}"
            ))
        })?;
        Ok(LqrDesignPoint {
            trim: t,
            trim_within_limits,
            a,
            b,
            k: SMatrix::from_column_slice(k.as_slice()),
            p: SMatrix::from_column_slice(p.as_slice()),
            closed_loop_eigenvalues,
            relative_residual,
        })
    }
}

/// The gain-scheduled LQR with integral action (crate docs), over a scalar `G`: `f64` for
/// flights, or a dual number whose directions are (functions of) the weights, so that a
/// tuning flight carries the exact derivatives of its gain with respect to them
/// ([`LiftedGains`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrLaw<G = f64> {
    model: DesignVehicle,
    weights: LqrWeights,
    /// The weights as `G` (the values of [`WEIGHT_NAMES`]; `G::from` of `weights` unless
    /// lifted by a tuning).
    lifted: [G; N_WEIGHTS],
    limits: InputLimits,
    reference: Reference,
    point: LqrDesignPoint,
    gains: LiftedGains<G>,
    /// (z_h m·s, z_V m).
    integrals: [G; 2],
}

/// The number of weights ([`WEIGHT_NAMES`]).
pub const N_WEIGHTS: usize = WEIGHT_NAMES.len();

/// The gain and the Riccati solution of a design point over `G`: their values are the
/// design's K and P exactly, and their derivatives with respect to the weights are the
/// implicit derivatives of the Riccati equation — with `A_cl = A_e − B_e K`,
///
/// ```text
/// A_clᵀ dP + dP A_cl + dQ + Kᵀ dR K = 0,     dK = R⁻¹ (B_eᵀ dP − dR K)
/// ```
///
/// (one Lyapunov equation, solved once per design for every direction together).
#[derive(Debug, Clone, PartialEq)]
pub struct LiftedGains<G> {
    /// K (2×7), by rows.
    pub k: [[G; N_E]; 2],
    /// P (7×7), by rows.
    pub p: [[G; N_E]; N_E],
}

impl<G: GainScalar> LiftedGains<G> {
    /// K and P of `point` with the derivatives of the weights `lifted` (the values of
    /// [`WEIGHT_NAMES`] as `G`, whose real parts are `weights`').
    pub fn of(
        point: &LqrDesignPoint,
        lifted: &[G; N_WEIGHTS],
    ) -> Result<LiftedGains<G>, DesignError> {
        let k0 = point.k;
        let p0 = point.p;
        // The weights' variations: dQ, dR as G values with zero real part.
        let rad = G::from(std::f64::consts::PI / 180.0);
        let state_max = [
            lifted[0],
            lifted[1],
            lifted[2] * rad,
            lifted[3] * rad,
            lifted[4] * rad,
            lifted[5],
            lifted[6],
        ];
        let input_max = [lifted[7], lifted[8] * rad];
        let variation = |m: G| {
            let w = (m * m).recip();
            w - G::from(w.re())
        };
        let dq = state_max.map(variation);
        let dr = input_max.map(variation);
        if G::NDERIV == 0 {
            // f64: no derivative to carry; K and P as designed.
            return Ok(LiftedGains {
                k: lift_matrix(&k0),
                p: lift_matrix(&p0),
            });
        }
        // C = dQ + Kᵀ dR K (symmetric), then A_clᵀ X + X A_cl = −C by the Kronecker form
        // (I ⊗ A_clᵀ + A_clᵀ ⊗ I) vec X = −vec C (column-major vec).
        let a_cl = point.a - point.b * k0;
        let mut c: [[G; N_E]; N_E] = std::array::from_fn(|_| [G::from(0.0); N_E]);
        for i in 0..N_E {
            for j in 0..N_E {
                let mut v = G::from(0.0);
                for (r, d) in dr.iter().enumerate() {
                    v += *d * (k0[(r, i)] * k0[(r, j)]);
                }
                if i == j {
                    v += dq[i];
                }
                c[i][j] = v;
            }
        }
        const M: usize = N_E * N_E;
        let mut kron = DMatrix::<f64>::zeros(M, M);
        for col in 0..N_E {
            for row in 0..N_E {
                let at = col * N_E + row; // X[row, col]
                for k in 0..N_E {
                    // (A_clᵀ X)[row, col] = Σ_k A_cl[k, row] X[k, col]
                    kron[(at, col * N_E + k)] += a_cl[(k, row)];
                    // (X A_cl)[row, col] = Σ_k X[row, k] A_cl[k, col]
                    kron[(at, k * N_E + row)] += a_cl[(k, col)];
                }
            }
        }
        let inverse = kron.try_inverse().ok_or_else(|| DesignError::Law {
            law: NAME,
            message: "the Lyapunov equation of the gain's derivatives is singular \
                      (a closed-loop eigenvalue pair sums to zero)"
                .into(),
        })?;
        let x: [[G; N_E]; N_E] = std::array::from_fn(|row| {
            std::array::from_fn(|col| {
                let at = col * N_E + row;
                let mut v = G::from(0.0);
                for cc in 0..N_E {
                    for (rr, c_row) in c.iter().enumerate() {
                        let m = inverse[(at, cc * N_E + rr)];
                        if m != 0.0 {
                            v -= c_row[cc] * m;
                        }
                    }
                }
                v
            })
        });
        // P + X (symmetrised), and K = R⁻¹ B_eᵀ P to first order, its value K exactly.
        let mut p = lift_matrix(&p0);
        for i in 0..N_E {
            for j in 0..N_E {
                p[i][j] += (x[i][j] + x[j][i]) * 0.5;
            }
        }
        let r_inv = input_max.map(|m| m * m);
        let mut k = lift_matrix(&k0);
        for r in 0..2 {
            for j in 0..N_E {
                let mut bp = G::from(0.0);
                for (i, row) in p.iter().enumerate() {
                    bp += row[j] * point.b[(i, r)];
                }
                let kc = r_inv[r] * bp;
                k[r][j] += kc - G::from(kc.re());
            }
        }
        Ok(LiftedGains { k, p })
    }
}

/// A matrix as rows of `G` values.
fn lift_matrix<G: GainScalar, const R: usize, const C: usize>(
    m: &SMatrix<f64, R, C>,
) -> [[G; C]; R] {
    std::array::from_fn(|i| std::array::from_fn(|j| G::from(m[(i, j)])))
}

/// `eᵀ P e` over a scalar `T` that `lift` makes of P's entries (`G` itself, or a dual
/// number over it whose derivative is the rate).
fn quadratic_form<G: GainScalar, T: DualNum<Primitive = f64> + Copy>(
    e: &[T; N_E],
    p: &[[G; N_E]; N_E],
    lift: impl Fn(G) -> T,
) -> T {
    let mut w = T::from(0.0);
    for (i, row) in p.iter().enumerate() {
        for (j, pij) in row.iter().enumerate() {
            w += e[i] * lift(*pij) * e[j];
        }
    }
    w
}

impl LqrLaw<f64> {
    /// The LQR on `model` with `weights`, designed at the reference (h₀ m, V₀ m/s).
    pub fn new(
        model: DesignVehicle,
        weights: LqrWeights,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<LqrLaw, DesignError> {
        LqrLaw::lifted(model, weights.values(), altitude_m, speed_mps)
    }

    /// The regulated state e at the measured `x` (unclipped), with the integrators.
    pub fn regulated_state(&self, x: &StateVector<f64>) -> SVector<f64, N_E> {
        SVector::from(self.regulated(x))
    }
}

impl<G: GainScalar> LqrLaw<G> {
    /// The LQR on `model` with the weights `lifted` (the values of [`WEIGHT_NAMES`] as `G`:
    /// dual numbers carry the gain's derivatives with respect to them), designed at the
    /// reference (h₀ m, V₀ m/s).
    pub fn lifted(
        model: DesignVehicle,
        lifted: [G; N_WEIGHTS],
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<LqrLaw<G>, DesignError> {
        let weights = LqrWeights::from_values(lifted.map(|v| v.re()));
        let point = LqrDesignPoint::design(&model, &weights, altitude_m, speed_mps)?;
        let gains = LiftedGains::of(&point, &lifted)?;
        let limits = model.limits();
        let reference = Reference::at_trim(&model, &point.trim);
        Ok(LqrLaw {
            model,
            weights,
            lifted,
            limits,
            reference,
            point,
            gains,
            integrals: [G::from(0.0); 2],
        })
    }

    /// The design at the current reference and mass.
    pub fn design_point(&self) -> &LqrDesignPoint {
        &self.point
    }

    /// The weights.
    pub fn weights(&self) -> &LqrWeights {
        &self.weights
    }

    /// The gain and the Riccati solution over `G`.
    pub fn lifted_gains(&self) -> &LiftedGains<G> {
        &self.gains
    }

    /// The controller's model.
    pub fn model(&self) -> &DesignVehicle {
        &self.model
    }

    /// e at `x` (unclipped), with the integrators.
    fn regulated(&self, x: &StateVector<G>) -> [G; N_E] {
        let t = &self.point.trim;
        [
            x[0] - G::from(t.altitude_m),
            x[1] - G::from(t.speed_mps),
            x[2],
            x[3] - G::from(t.alpha_rad),
            x[4],
            self.integrals[0],
            self.integrals[1],
        ]
    }

    /// e with h − h₀ and V − V₀ clipped to ±(h_clip, V_clip), and whether a clip acts.
    fn clipped(&self, e: &[G; N_E]) -> ([G; N_E], bool) {
        let clip = |v: G, c: G| {
            if v.re() > c.re() {
                (c, true)
            } else if v.re() < -c.re() {
                (-c, true)
            } else {
                (v, false)
            }
        };
        let mut out = *e;
        let (h, ch) = clip(e[0], self.lifted[9]);
        let (v, cv) = clip(e[1], self.lifted[10]);
        out[0] = h;
        out[1] = v;
        (out, ch || cv)
    }

    /// Redesigns at (h₀ m, V₀ m/s) on the model as it is.
    fn redesign(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        let point = LqrDesignPoint::design(&self.model, &self.weights, altitude_m, speed_mps)?;
        self.gains = LiftedGains::of(&point, &self.lifted)?;
        self.point = point;
        self.reference = Reference::at_trim(&self.model, &self.point.trim);
        Ok(())
    }
}

/// `v` clamped to [lo, hi] on its value (the derivative of a clamped value is zero).
fn saturate<G: GainScalar>(v: G, (lo, hi): (f64, f64)) -> G {
    if v.re() > hi {
        G::from(hi)
    } else if v.re() < lo {
        G::from(lo)
    } else {
        v
    }
}

impl<G: GainScalar> FlightLaw for LqrLaw<G> {
    type Gain = G;

    fn name(&self) -> &'static str {
        NAME
    }

    #[inline]
    fn control(&self, x: &StateVector<G>, _u_held: &InputVector<G>) -> ControlOutput<G> {
        let (ec, _) = self.clipped(&self.regulated(x));
        let t = &self.point.trim;
        let mut du = [G::from(0.0); 2];
        for (r, d) in du.iter_mut().enumerate() {
            for (k, e) in self.gains.k[r].iter().zip(&ec) {
                *d += *k * *e;
            }
        }
        let eta_command = G::from(t.eta) - du[0];
        let delta_command_rad = G::from(t.delta_rad) - du[1];
        let eta = saturate(eta_command, self.limits.eta);
        let delta_rad = saturate(delta_command_rad, self.limits.delta_rad);
        let alpha = (x[3] - x[2]).re();
        let (al, ah) = self.limits.alpha_rad;
        let saturations = Saturations {
            eta: eta != eta_command,
            alpha: !(al..=ah).contains(&alpha),
            pitch: false,
            delta: delta_rad != delta_command_rad,
        };
        ControlOutput {
            eta,
            delta_rad,
            eta_command,
            delta_command_rad,
            theta_c_rad: G::from(t.alpha_rad),
            theta_c_dot_rad_s: G::from(0.0),
            q_c_rad_s: G::from(0.0),
            q_c_dot_rad_s2: G::from(0.0),
            gamma_d_rad: x[2],
            saturations,
        }
    }

    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        self.redesign(altitude_m, speed_mps)?;
        self.integrals = [G::from(0.0); 2];
        Ok(())
    }

    fn set_mass(&mut self, mass_kg: f64) {
        self.model.set_mass(mass_kg);
        // The trim moves with the mass; a reference the lighter model cannot trim keeps
        // the design it has (the flight goes on with the last gain).
        let (h, v) = (self.reference.altitude_m, self.reference.speed_mps);
        let _ = self.redesign(h, v);
    }

    fn reference(&self) -> &Reference {
        &self.reference
    }

    fn limits(&self) -> &InputLimits {
        &self.limits
    }

    fn speed_of_sound_mps(&self) -> f64 {
        self.model.environment.speed_of_sound_mps
    }

    fn lyapunov_values(&self, x: &StateVector<G>, _out: &ControlOutput<G>) -> [G; 3] {
        [quadratic_form(&self.regulated(x), &self.gains.p, |p| p); 3]
    }

    fn lyapunov_labels(&self) -> [&'static str; 3] {
        ["", "", "W = eᵀPe [s]"]
    }

    /// `Ẇ = 2 ėᵀPe` with `ė = (ẋ, ż)`, `ż` the integrators' rate in [`FlightLaw::advance`]
    /// (zero while it holds them), from one evaluation of W on a dual number in that
    /// direction.
    fn lyapunov_rate(
        &self,
        x: &StateVector<G>,
        xdot: &StateVector<G>,
        out: &ControlOutput<G>,
    ) -> Option<G> {
        let e = self.regulated(x);
        let (_, clipped) = self.clipped(&e);
        let running = !(out.saturations.any() || clipped);
        let zero = G::from(0.0);
        let z_rate = if running { [e[0], e[1]] } else { [zero; 2] };
        let edot = [
            xdot[0], xdot[1], xdot[2], xdot[3], xdot[4], z_rate[0], z_rate[1],
        ];
        let ed: [Dual<G>; N_E] = std::array::from_fn(|i| Dual::new(e[i], edot[i]));
        Some(quadratic_form(&ed, &self.gains.p, Dual::from_re).eps)
    }

    fn advance(&mut self, x: &StateVector<G>, out: &ControlOutput<G>, dt_s: f64) {
        // Conditional integration (crate docs).
        let (_, clipped) = self.clipped(&self.regulated(x));
        if !(out.saturations.any() || clipped) {
            let t = &self.point.trim;
            self.integrals[0] += (x[0] - G::from(t.altitude_m)) * dt_s;
            self.integrals[1] += (x[1] - G::from(t.speed_mps)) * dt_s;
        }
    }

    fn state_names(&self) -> &'static [&'static str] {
        &INTEGRATOR_NAMES
    }

    fn states(&self) -> &[G] {
        &self.integrals
    }
}

/// The recipe of a flight's LQR ([`LawDesign`]): the controller's model scaled by the
/// flight's model-error case, at the scenario's start mass, designed at its first
/// reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LqrDesign {
    /// The weights.
    pub weights: LqrWeights,
}

impl LawDesign for LqrDesign {
    type Law = LqrLaw;

    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<LqrLaw, AnalysisError> {
        let s = StartDesign::of(params, scenario, case)?;
        Ok(LqrLaw::new(
            s.model,
            self.weights,
            s.altitude_m,
            s.speed_mps,
        )?)
    }
}

impl LqrDesign {
    /// The values of [`WEIGHT_NAMES`] as `T`: the tuned ones at `values` where given, the
    /// others (and the held speed clip) `lift` of the design's.
    fn weights_at<T: Copy>(
        &self,
        values: &[Option<T>; TUNED_WEIGHTS],
        lift: impl Fn(f64) -> T,
    ) -> [T; N_WEIGHTS] {
        let base = self.weights.values();
        std::array::from_fn(|i| {
            values
                .get(i)
                .copied()
                .flatten()
                .unwrap_or_else(|| lift(base[i]))
        })
    }
}

/// The weights the tuner moves (`tune --law lqr`): Bryson's nine maxima and the altitude
/// clip, the first ten of [`WEIGHT_NAMES`]. The speed clip is held: the tuning set's
/// stresses (the unhealthy launch, the altitude step) are driven by altitude and attitude.
pub const TUNED_WEIGHTS: usize = 10;

impl LqrWeights {
    /// The weights from their values in the order of [`WEIGHT_NAMES`].
    pub fn from_values(v: [f64; N_WEIGHTS]) -> LqrWeights {
        LqrWeights {
            altitude_m: v[0],
            speed_mps: v[1],
            gamma_deg: v[2],
            theta_deg: v[3],
            q_deg_s: v[4],
            altitude_integral_m_s: v[5],
            speed_integral_m: v[6],
            eta: v[7],
            delta_deg: v[8],
            altitude_clip_m: v[9],
            speed_clip_mps: v[10],
        }
    }

    /// The `[lqr]` table of a gains file (TOML), every weight written.
    pub fn to_toml_table(&self) -> String {
        let mut out = String::from("[lqr]\n");
        for (name, v) in WEIGHT_NAMES.iter().zip(self.values()) {
            out.push_str(&format!("{name} = {v:?}\n"));
        }
        out
    }
}

impl TunableLaw<TUNED_WEIGHTS> for LqrDesign {
    type Flown<G: GainScalar>
        = LqrLaw<G>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>;

    fn law_name(&self) -> &'static str {
        NAME
    }

    fn parameter_names(&self) -> [&'static str; TUNED_WEIGHTS] {
        std::array::from_fn(|i| WEIGHT_NAMES[i])
    }

    fn parameter_values(&self) -> [f64; TUNED_WEIGHTS] {
        let v = self.weights.values();
        std::array::from_fn(|i| v[i])
    }

    /// A decade either way of the default weight (Bryson's maxima are orders of magnitude).
    fn default_range(&self, name: &str) -> Option<GainRange> {
        let i = WEIGHT_NAMES[..TUNED_WEIGHTS]
            .iter()
            .position(|n| *n == name)?;
        let d = LqrWeights::default().values()[i];
        Some(GainRange {
            min: d / 10.0,
            max: d * 10.0,
            preferred: None,
            weight: 0.1,
        })
    }

    fn flight_law<G: GainScalar>(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
        values: &[Option<G>; TUNED_WEIGHTS],
    ) -> Result<LqrLaw<G>, AnalysisError>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        let s = StartDesign::of(params, scenario, case)?;
        let lifted = self.weights_at(values, G::from);
        Ok(LqrLaw::lifted(s.model, lifted, s.altitude_m, s.speed_mps)?)
    }

    fn with_values(&self, values: &[Option<f64>; TUNED_WEIGHTS]) -> LqrDesign {
        LqrDesign {
            weights: LqrWeights::from_values(self.weights_at(values, |v| v)),
        }
    }

    fn gains_file(&self) -> String {
        format!("law = \"{NAME}\"\n\n{}", self.weights.to_toml_table())
    }

    /// [`certificate::LqrCertifyProblem::sample_region`] at the reference, initial mass,
    /// nominal case, 4096 samples (seed 0), as `verify region --law lqr` by default.
    fn region_check(
        &self,
        params: &VehicleParams,
        altitude_m: f64,
        mach: f64,
    ) -> Result<Option<RegionCheck>, AnalysisError> {
        let problem = certificate::LqrCertifyProblem {
            altitude_m,
            mach,
            mass_kg: params.mass.initial_kg,
            case: "nominal".into(),
            scaling: ModelScaling::default(),
            weights: self.weights,
        };
        let settings = LawRegionSettings {
            samples: 4096,
            seed: 0,
            threads: None,
        };
        let r = problem.sample_region(params, &settings)?.result;
        Ok(Some(RegionCheck {
            violation_fraction: r.violation_fraction,
            level_set_c: Some(r.level_set_c),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use waverider_analysis::flight::{simulate, SimulationSettings};
    use waverider_analysis::integrate::rk4_step;
    use waverider_model::TruthVehicle;

    fn at_24km_mach5() -> (DesignVehicle, LqrLaw) {
        let params = VehicleParams::default_vehicle();
        let model = DesignVehicle::new(&params, 5000.0).unwrap();
        let law = LqrLaw::new(model.clone(), LqrWeights::default(), 24_000.0, 1500.0).unwrap();
        (model, law)
    }

    /// The augmented A and B equal a central finite-difference Jacobian of the model's
    /// vector field at the trim (the design reads them off one dual evaluation), the
    /// Riccati residual is at rounding level, the closed loop is stable, and K = R⁻¹BᵀP.
    #[test]
    fn design_point_is_the_lqr_of_the_finite_difference_linearisation() {
        let (model, law) = at_24km_mach5();
        let d = law.design_point();
        assert!(d.relative_residual < 1e-12, "{}", d.relative_residual);
        assert!(d.closed_loop_eigenvalues.iter().all(|e| e.re < 0.0));
        let (x0, u0) = (d.trim.state(), d.trim.input());
        let steps = [1e-2, 1.0, 1e-6, 1e-6, 1e-6];
        for j in 0..5 {
            let mut xp = x0;
            let mut xm = x0;
            xp[j] += steps[j];
            xm[j] -= steps[j];
            let fd = (model.derivatives(&xp, &u0) - model.derivatives(&xm, &u0)) / (2.0 * steps[j]);
            for i in 0..5 {
                let scale = fd[i].abs().max(d.a[(i, j)].abs()).max(1e-9);
                assert!(
                    (fd[i] - d.a[(i, j)]).abs() < 1e-5 * scale + 1e-12,
                    "A[{i},{j}] {} vs fd {}",
                    d.a[(i, j)],
                    fd[i]
                );
            }
        }
        for j in 0..2 {
            let (mut up, mut um) = (u0, u0);
            up[j] += 1e-6;
            um[j] -= 1e-6;
            let fd = (model.derivatives(&x0, &up) - model.derivatives(&x0, &um)) / 2e-6;
            for i in 0..5 {
                let scale = fd[i].abs().max(d.b[(i, j)].abs()).max(1e-9);
                assert!((fd[i] - d.b[(i, j)]).abs() < 1e-5 * scale, "B[{i},{j}]");
            }
        }
        assert_eq!((d.a[(5, 0)], d.a[(6, 1)]), (1.0, 1.0));
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&law.weights().input_weight());
        let k = r.try_inverse().unwrap() * d.b.transpose() * d.p;
        assert!((k - d.k).norm() < 1e-10 * d.k.norm());
    }

    /// At the trim of its own model, with the integrators at zero, the law commands the trim
    /// inputs back and W = 0; W is positive away from it (P ≻ 0).
    #[test]
    fn at_the_trim_the_law_commands_the_trim_and_w_vanishes() {
        let (_, law) = at_24km_mach5();
        let t = law.design_point().trim;
        let out = law.control(&t.state(), &t.input());
        assert!((out.eta - t.eta).abs() < 1e-15 && (out.delta_rad - t.delta_rad).abs() < 1e-15);
        assert_eq!(law.lyapunov_values(&t.state(), &out), [0.0; 3]);
        let mut x = t.state();
        x[0] += 5.0;
        assert!(law.lyapunov_values(&x, &out)[2] > 0.0);
        assert!(law.design_point().p.symmetric_eigenvalues().min() > 0.0);
    }

    /// Near the trim the flight is the linear loop: along a flight on the controller's own
    /// model from a 5 m, 1 m/s offset, the rate of W (a finite difference of the recorded W)
    /// matches −eᵀ(Q + KᵀRK)e of the linear design to a few per cent, and W decays.
    #[test]
    fn near_the_trim_w_decreases_at_the_rate_of_the_linear_design() {
        let (model, law) = at_24km_mach5();
        let d = law.design_point().clone();
        let mut x = d.trim.state();
        x[0] += 5.0;
        x[1] += 1.0;
        let q = SMatrix::<f64, N_E, N_E>::from_diagonal(&law.weights().state_weight());
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&law.weights().input_weight());
        let m = q + d.k.transpose() * r * d.k;
        // Fly by hand on the design model (RK4 at the law's 0.01 s hold), mass held.
        let mut law = law;
        let (dt, mut w_prev, mut e_prev) = (0.01, f64::NAN, SVector::<f64, N_E>::zeros());
        let mut compared = 0;
        for k in 0..2000 {
            let out = law.control(&x, &d.trim.input());
            let u = SVector::from([out.eta, out.delta_rad]);
            let w = law.lyapunov_values(&x, &out)[2];
            let e = law.regulated_state(&x);
            if k > 0 && k % 100 == 0 {
                let rate = (w - w_prev) / dt;
                let em = (e + e_prev) * 0.5;
                let expected = -(em.transpose() * m * em)[(0, 0)];
                assert!(
                    (rate - expected).abs() < 0.05 * expected.abs(),
                    "t = {} s: dW/dt {rate} vs {expected}",
                    k as f64 * dt
                );
                compared += 1;
            }
            assert!(!out.saturations.any());
            w_prev = w;
            e_prev = e;
            law.advance(&x, &out, dt);
            x = rk4_step(
                &mut |_, x: &StateVector<f64>| model.derivatives(x, &u),
                0.0,
                &x,
                dt,
            );
        }
        assert!(compared >= 19);
    }

    /// The LQR flies the paper's cruise (five 1000-s segments, 20 km Mach 4 → 30 km Mach 8)
    /// on the truth plant, whose tables, inlet and thrust moment its design model does not
    /// know: its integral action removes the steady error of every segment the throttle
    /// can hold (the first four end within 1 m and 1e-4 Mach; the paper's law, without
    /// integral action, leaves tens to hundreds of metres there), and the last, where
    /// the throttle saturates at Mach 8, still ends within 10 m.
    #[test]
    fn integral_action_removes_the_truth_plants_steady_errors_in_the_paper_cruise() {
        let params = VehicleParams::default_vehicle();
        let sc = Scenario::load("paper-cruise", &params).unwrap();
        let case = sc.case("nominal").unwrap();
        let law = LqrDesign::default().build(&params, &sc, &case).unwrap();
        let plant = TruthVehicle::new(&params, sc.start.mass_kg).unwrap();
        let settings = SimulationSettings {
            record: false,
            ..SimulationSettings::default()
        };
        let r = simulate(&plant, law, &sc, "nominal", &settings, |_| {}).unwrap();
        let s = &r.summary;
        assert!(s.completed, "{s:?}");
        assert_eq!(s.segments.len(), 5);
        for seg in &s.segments[..4] {
            assert!(seg.final_altitude_error_m.abs() < 1.0, "{seg:?}");
            assert!(seg.final_mach_error.abs() < 1e-4, "{seg:?}");
        }
        assert!(s.segments[4].final_altitude_error_m.abs() < 10.0);
        assert_eq!(s.law, NAME);
    }

    /// dK/d ln w and dP/d ln w of the lifted gains (one Lyapunov solve over
    /// `DualSVec64<10>`, every tuned weight seeded) against central differences of whole
    /// Riccati designs at w·e^(±1e-5), to 1e-6 of the matrices' size; the values are the
    /// design's to the last bit.
    #[test]
    fn the_lifted_gains_derivatives_equal_central_differences_of_the_riccati_design() {
        use nalgebra::Const;
        use num_dual::{Derivative, DualSVec64};
        const N: usize = TUNED_WEIGHTS;
        let (model, law) = at_24km_mach5();
        let w = *law.weights();
        let values = w.values();
        let lifted: [DualSVec64<N>; N_WEIGHTS] = std::array::from_fn(|i| {
            let mut d = DualSVec64::<N>::from(values[i]);
            if i < N {
                d.eps = Derivative::derivative_generic(Const::<N>, Const::<1>, i) * values[i];
            }
            d
        });
        let lifted_law = LqrLaw::lifted(model.clone(), lifted, 24_000.0, 1500.0).unwrap();
        let g = lifted_law.lifted_gains();
        let d = law.design_point();
        for r in 0..2 {
            for j in 0..N_E {
                assert_eq!(g.k[r][j].re, d.k[(r, j)]);
            }
        }
        let (k_size, p_size) = (d.k.abs().max(), d.p.abs().max());
        let h: f64 = 1e-5;
        let mut moved = 0;
        for i in 0..9 {
            let at = |f: f64| {
                let mut v = values;
                v[i] *= f;
                LqrDesignPoint::design(&model, &LqrWeights::from_values(v), 24_000.0, 1500.0)
                    .unwrap()
            };
            let (up, down) = (at(h.exp()), at((-h).exp()));
            for r in 0..2 {
                for j in 0..N_E {
                    let fd = (up.k[(r, j)] - down.k[(r, j)]) / (2.0 * h);
                    let ad = g.k[r][j].eps.unwrap_generic(Const::<N>, Const::<1>)[i];
                    assert!(
                        (ad - fd).abs() < 1e-6 * k_size,
                        "dK[{r},{j}]/dln {}: AD {ad:e} vs FD {fd:e}",
                        WEIGHT_NAMES[i]
                    );
                    moved += usize::from(ad.abs() > 1e-3 * k_size);
                }
            }
            for a in 0..N_E {
                for b in 0..N_E {
                    let fd = (up.p[(a, b)] - down.p[(a, b)]) / (2.0 * h);
                    let ad = g.p[a][b].eps.unwrap_generic(Const::<N>, Const::<1>)[i];
                    assert!(
                        (ad - fd).abs() < 1e-6 * p_size,
                        "dP[{a},{b}]/dln {}: AD {ad:e} vs FD {fd:e}",
                        WEIGHT_NAMES[i]
                    );
                }
            }
        }
        // Not zeros against zeros: the weights move the gain.
        assert!(moved > 20, "{moved}");
    }

    /// A tuning flight of the LQR on `DualSVec64<10>` (every tuned weight free: the gains'
    /// derivatives through the Riccati equation, the clip's through the clipped error)
    /// against central differences of f64 flights with ln w ± 1e-5: α, q and h − h₀ of the
    /// altitude step at 2 s, 10 s and 30 s on the truth plant, to 1e-5 of each quantity's
    /// scale. The fuel-gauge refresh (it carries the mass's value only) is set beyond 30 s.
    #[test]
    fn the_lqr_tuning_flights_sensitivities_equal_central_differences() {
        use nalgebra::Const;
        use num_dual::{Derivative, DualSVec64};
        use waverider_analysis::flight::{Flight, FlightSettings, Observer, StepView};
        const N: usize = TUNED_WEIGHTS;
        struct Rec<G> {
            at: Vec<usize>,
            out: Vec<[G; 3]>,
        }
        impl<G: GainScalar> Observer<G> for Rec<G> {
            fn step(&mut self, v: &StepView<'_, G>) {
                if self.at.contains(&v.k) {
                    self.out.push([
                        v.alpha_rad(),
                        v.state[4],
                        v.state[0] - v.reference.altitude_m,
                    ]);
                }
            }
        }
        let params = VehicleParams::default_vehicle();
        let mut sc = Scenario::load("altitude-step", &params).unwrap();
        sc.duration_s = 31.0;
        let case = sc.case("nominal").unwrap();
        let plant = TruthVehicle::new(&params, sc.start.mass_kg).unwrap();
        let settings = FlightSettings {
            mass_refresh_s: 1000.0,
            ..FlightSettings::default()
        };
        let at = [200, 1000, 3000];
        let design = LqrDesign::default();
        let x = design.parameter_values().map(f64::ln);
        fn fly<G: GainScalar>(
            design: &LqrDesign,
            values: &[Option<G>; N],
            (params, sc, case, plant, settings, at): (
                &VehicleParams,
                &Scenario,
                &ModelScaling,
                &TruthVehicle,
                FlightSettings,
                &[usize],
            ),
        ) -> Vec<[G; 3]>
        where
            Dual<G>: WithGains<G>,
            Dual<Dual<G>>: WithGains<G>,
        {
            let law = design.flight_law(params, sc, case, values).unwrap();
            let mut rec = Rec {
                at: at.to_vec(),
                out: Vec::new(),
            };
            Flight::new(plant, law, sc, settings)
                .unwrap()
                .run(&mut rec)
                .unwrap();
            rec.out
        }
        let ctx = (&params, &sc, &case, &plant, settings, &at[..]);
        let dual = fly(
            &design,
            &std::array::from_fn(|i| {
                let v = x[i].exp();
                let mut d = DualSVec64::<N>::from(v);
                d.eps = Derivative::derivative_generic(Const::<N>, Const::<1>, i) * v;
                Some(d)
            }),
            ctx,
        );
        let f64_at = |x: [f64; N]| fly(&design, &x.map(|v| Some(v.exp())), ctx);
        let scale: [f64; 3] =
            std::array::from_fn(|q| dual.iter().map(|s| s[q].re.abs()).fold(1e-3, f64::max));
        let h = 1e-5;
        let mut moved = 0;
        for i in 0..N {
            let (mut xp, mut xm) = (x, x);
            xp[i] += h;
            xm[i] -= h;
            let (fp, fm) = (f64_at(xp), f64_at(xm));
            for (k, d) in dual.iter().enumerate() {
                for q in 0..3 {
                    let fd = (fp[k][q] - fm[k][q]) / (2.0 * h);
                    let ad = d[q].eps.unwrap_generic(Const::<N>, Const::<1>)[i];
                    assert!(
                        (ad - fd).abs() <= 1e-5 * scale[q],
                        "{}: quantity {q} at sample {k}: AD {ad:e} vs FD {fd:e}",
                        WEIGHT_NAMES[i]
                    );
                    moved += usize::from(ad.abs() > 1e-4 * scale[q]);
                }
            }
        }
        assert!(moved > 30, "{moved}");
    }

    #[test]
    fn bad_weights_and_unknown_keys_are_named() {
        let e = LqrWeights::from_gains_toml("law = \"lqr\"\n[lqr]\naltitude_m = -1.0\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lqr.altitude_m") && e.contains("-1"), "{e}");
        let e = LqrWeights::from_gains_toml("[lqr]\naltitud_m = 1.0\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("altitud_m") && e.contains("g.toml"), "{e}");
        let w = LqrWeights::from_gains_toml("[lqr]\nspeed_mps = 3.0\n", "g.toml").unwrap();
        assert_eq!(w.speed_mps, 3.0);
        assert_eq!(w.altitude_m, LqrWeights::default().altitude_m);
    }
}
