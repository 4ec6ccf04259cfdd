//! The closed loop linearised at its rest point: the controller's design model (scaled by a
//! model-error case, so that the plant is the law's own model and the rest point is the
//! reference's trim) with the paper's law, or with the integral law whose estimates
//! (b̂, d̂, r̂) are then states of the loop (`docs/integral-law.md` (I5), §7).
//!
//! **The loop.** Continuous time, as the Lyapunov arguments analyse it: the inputs are the
//! law's fixed point `u = c(x, β̂, u)` (the law holds its inputs inside θ̇_c, q̇_c and η_bal,
//! so the fixed point is the inputs it would hold), the estimates move at their rates (I5)
//! with the anti-windup (I7), the mass is held (the fuel flow is a slow parameter, not a
//! state of the loop). With `z = (x, β̂)`:
//!
//! ```text
//! ż = F(z, u*(z)),    F = (f(x, u), a(x, β̂, u)),    u*(z) = c(z, u*(z))
//! J = F_z + F_u (I − c_u)⁻¹ c_z                     (implicit function theorem)
//! ```
//!
//! Every partial derivative comes from one evaluation of the same generic law and plant on
//! dual numbers with ten directions (x: 5, β̂: 3, u: 2). The eigenvalues of J are the closed
//! loop's modes; the spectral abscissa (largest real part) says whether the rest point is
//! locally exponentially stable. [`closed_loop_along`] does it at every design-model point of
//! the schedule with a feasible trim, for both laws (`schedule --closed-loop`, the report's
//! schedule section).

use crate::error::AnalysisError;
use crate::flight::LawChoice;
use crate::modes::{eigenvalues, Complex};
use nalgebra::{Const, DMatrix, SVector};
use num_dual::{Derivative, DualSVec64, DualVec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_design::{ControlLaw, GainsFile, IntegralLaw, LawKind, LeverMode};
use waverider_model::{
    trim, DesignVehicle, InputVector, ModelScaling, Plant, StateVector, TrimSettings, VehicleParams,
};

/// Dual directions: the state (5), the estimates (3), the inputs (2).
const DIRS: usize = 10;
type D = DualSVec64<DIRS>;

/// The names of the loop's states, in the order of the Jacobian's rows.
pub const CLOSED_LOOP_STATES: [&str; 8] = [
    "altitude_m",
    "speed_mps",
    "gamma_rad",
    "theta_rad",
    "q_rad_s",
    "b_hat_rad",
    "d_hat_mps2",
    "r_hat_rad_s2",
];

/// The closed loop linearised at its rest point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopModes {
    /// The law (`paper` or `integral`).
    pub law: String,
    /// The loop's states (five for the paper's law, eight for the integral law).
    pub states: Vec<String>,
    /// ż = J z about the rest point, rows and columns in the order of `states`.
    pub jacobian: Vec<Vec<f64>>,
    /// The eigenvalues of J, 1/s.
    pub eigenvalues: Vec<Complex>,
    /// The largest real part, 1/s.
    pub spectral_abscissa_per_s: f64,
    /// Every eigenvalue in the open left half-plane.
    pub stable: bool,
    /// How far the linearisation point is from a rest point: the largest of |ẋ| (SI per
    /// second), |u − c(x, u)| and |β̂̇| there.
    pub rest_residual: f64,
}

/// The rest point of the loop: the trim of the model at (h₀ m, V₀ m/s), the estimates at zero.
fn rest_point(
    model: &DesignVehicle,
    altitude_m: f64,
    speed_mps: f64,
) -> Result<(StateVector<f64>, InputVector<f64>), AnalysisError> {
    let t = trim(model, altitude_m, speed_mps, &TrimSettings::default())?;
    Ok((t.state(), t.input()))
}

fn seeded(value: f64, direction: usize) -> D {
    DualVec::new(
        value,
        Derivative::some(SVector::from_fn(
            |j, _| {
                if j == direction {
                    1.0
                } else {
                    0.0
                }
            },
        )),
    )
}

fn grad(d: &D) -> [f64; DIRS] {
    let e = d.eps.unwrap_generic(Const::<DIRS>, Const::<1>);
    std::array::from_fn(|i| e[i])
}

/// The closed loop of `law` on `params`' design model scaled by `case` at the operating
/// point (h₀ m, Mach, mass kg), linearised at its rest point.
pub fn closed_loop_modes(
    params: &VehicleParams,
    point: crate::OperatingPoint,
    case: &ModelScaling,
    law: &LawChoice,
) -> Result<ClosedLoopModes, AnalysisError> {
    point.validate(params)?;
    let v0 = point.speed_mps(params);
    let model = DesignVehicle::with_scaling(params, point.mass_kg, case)?;
    let (x0, u0) = rest_point(&model, point.altitude_m, v0)?;
    let paper = ControlLaw::new(
        model.clone(),
        *law.gains(),
        LeverMode::Reference,
        point.altitude_m,
        v0,
    )?;
    let x: StateVector<D> = StateVector::from_fn(|i, _| seeded(x0[i], i));
    let u: InputVector<D> = InputVector::from([seeded(u0[0], 8), seeded(u0[1], 9)]);
    let lifted = paper.lifted::<DIRS>();
    // c(z, u) and, for the integral law, the estimates' rates a(z, u).
    let (out, rates) = match law {
        LawChoice::Paper(_) => (lifted.control(&x, &u), None),
        LawChoice::Integral(i) => {
            let mut il = IntegralLaw::new(lifted, i.integral.map(|_, v| D::from_re(v)))?;
            il.set_estimates(std::array::from_fn(|k| seeded(0.0, 5 + k)));
            let out = il.paper_law().control(&x, &u);
            let (_, applied, _) = il.applied_rates(&x, &out);
            (out, Some(applied))
        }
    };
    let f = model.derivatives(&x, &u);
    let nz = if rates.is_some() { 8 } else { 5 };
    // du*/dz = (I − c_u)⁻¹ c_z.
    let c = [grad(&out.eta), grad(&out.delta_rad)];
    let c_u = nalgebra::Matrix2::new(1.0 - c[0][8], -c[0][9], -c[1][8], 1.0 - c[1][9]);
    let inverse = c_u.try_inverse().ok_or_else(|| AnalysisError::Refused {
        what: "closed-loop linearisation".into(),
        reason: "the law's input fixed point is singular (I − ∂c/∂u has no inverse)".into(),
    })?;
    let du: Vec<[f64; 2]> = (0..nz)
        .map(|j| {
            let v = inverse * nalgebra::Vector2::new(c[0][j], c[1][j]);
            [v[0], v[1]]
        })
        .collect();
    let mut rows: Vec<[f64; DIRS]> = (0..5).map(|i| grad(&f[i])).collect();
    let mut residual = (0..5).map(|i| f[i].re.abs()).fold(0.0, f64::max);
    residual = residual
        .max((out.eta.re - u0[0]).abs())
        .max((out.delta_rad.re - u0[1]).abs());
    if let Some(a) = &rates {
        for r in a {
            rows.push(grad(r));
            residual = residual.max(r.re.abs());
        }
    }
    let jacobian: Vec<Vec<f64>> = rows
        .iter()
        .map(|g| {
            (0..nz)
                .map(|j| g[j] + g[8] * du[j][0] + g[9] * du[j][1])
                .collect()
        })
        .collect();
    modes_of(
        law.kind().name(),
        CLOSED_LOOP_STATES[..nz].iter().copied(),
        jacobian,
        residual,
    )
}

/// The modes of the square Jacobian `jacobian` (rows and columns in the order of `states`):
/// its eigenvalues, spectral abscissa and stability.
fn modes_of<'a>(
    law: &str,
    states: impl IntoIterator<Item = &'a str>,
    jacobian: Vec<Vec<f64>>,
    rest_residual: f64,
) -> Result<ClosedLoopModes, AnalysisError> {
    let n = jacobian.len();
    let a = DMatrix::from_fn(n, n, |i, j| jacobian[i][j]);
    let eigenvalues = eigenvalues(&a)?;
    let abscissa = eigenvalues
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(ClosedLoopModes {
        law: law.to_string(),
        states: states.into_iter().map(str::to_string).collect(),
        jacobian,
        eigenvalues,
        spectral_abscissa_per_s: abscissa,
        stable: abscissa < 0.0,
        rest_residual,
    })
}

/// The capability `schedule --closed-loop` asks of a law of one's own: its closed loop on its
/// own model as a function of the offsets of its N states from the loop's rest point,
/// written once over any scalar (the Jacobian then comes from one dual-number evaluation).
pub trait LinearisableLaw<const N: usize> {
    /// The law's name.
    fn law_name(&self) -> &'static str;
    /// The names (with units) of the loop's states.
    fn loop_state_names(&self) -> [&'static str; N];
    /// `ė = F(e)`: the closed loop at the offsets `e` from its rest point.
    fn closed_loop<D: waverider_design::LawScalar>(&self, e: &[D; N]) -> [D; N];
}

/// The closed loop of any [`LinearisableLaw`] linearised at its rest point: the Jacobian
/// `∂F/∂e` at `e = 0` from one evaluation on `DualSVec64<N>`, its eigenvalues, and the rest
/// residual `max |F(0)|`.
pub fn linearised_closed_loop<L: LinearisableLaw<N>, const N: usize>(
    law: &L,
) -> Result<ClosedLoopModes, AnalysisError> {
    let e: [num_dual::DualSVec64<N>; N] =
        std::array::from_fn(|i| num_dual::DualSVec64::<N>::from_re(0.0).derivative(i));
    let f = law.closed_loop(&e);
    let jacobian: Vec<Vec<f64>> = f
        .iter()
        .map(|fi| {
            (0..N)
                .map(|j| fi.eps.0.as_ref().map_or(0.0, |g| g[j]))
                .collect()
        })
        .collect();
    let residual = f.iter().map(|fi| fi.re.abs()).fold(0.0, f64::max);
    modes_of(law.law_name(), law.loop_state_names(), jacobian, residual)
}

/// Both laws' closed loops at one schedule point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopPoint {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Mach number.
    pub mach: f64,
    /// h₀, m.
    pub altitude_m: f64,
    /// The paper's law.
    pub paper: ClosedLoopModes,
    /// The integral law.
    pub integral: ClosedLoopModes,
}

impl ClosedLoopModes {
    /// The slowest mode's time constant 1/|Re λ|, s (the least |Re λ|).
    pub fn slowest_time_constant_s(&self) -> f64 {
        1.0 / self
            .eigenvalues
            .iter()
            .map(|e| e.re.abs())
            .fold(f64::INFINITY, f64::min)
    }
}

/// The closed loops of the paper's law and of the integral law (gains of `file`, nominal
/// design model) at every design-model point of `points` with a feasible trim, in order.
pub fn closed_loop_along(
    params: &VehicleParams,
    points: &[crate::schedule::SchedulePoint],
    file: &GainsFile,
) -> Result<Vec<ClosedLoopPoint>, AnalysisError> {
    let paper = LawChoice::new(LawKind::Paper, file, LeverMode::Reference)?;
    let integral = LawChoice::new(LawKind::Integral, file, LeverMode::Reference)?;
    let case = ModelScaling::default();
    points
        .par_iter()
        .filter(|p| p.model == waverider_model::ModelKind::Design && p.feasible)
        .map(|p| {
            let point = crate::OperatingPoint {
                altitude_m: p.altitude_m,
                mach: p.mach,
                mass_kg: p.mass_kg,
            };
            Ok(ClosedLoopPoint {
                mass_kg: p.mass_kg,
                mach: p.mach,
                altitude_m: p.altitude_m,
                paper: closed_loop_modes(params, point, &case, &paper)?,
                integral: closed_loop_modes(params, point, &case, &integral)?,
            })
        })
        .collect()
}
