//! `verify region`: does Ẇ₂ < 0 hold over a box of states around a reference? Sampling
//! evidence, not a proof.
//!
//! **The closed loop.** The controller's design model (scaled by the model-error case) at the
//! reference (h₀, V₀) and mass, with the law of the paper on it. The flow is the model's full
//! dynamics (11) (`full`, default), so that what the reduction to point D neglects shows up,
//! or its feedback form (15) that the proof assumes (`feedback-form`). With the homogeneous
//! atmosphere ρ(h) ≡ ρ₀ replaces the exponential one in the model, the law and the flow (the
//! paper's case (19)).
//!
//! **A sample** is a point of the box of offsets `(h − h₀, V − V₀, γ_D, θ − θ_c, q − q_c)`
//! (half-widths [`RegionBox`] about a centre [`RegionCenter`], by default the reference), in
//! the D coordinates of the proof (γ_D = γ + l_e(V₀) q/V).
//! θ_c is taken at the sampled (h, V, γ_D), then q_c at the resulting θ (q_c does not depend
//! on q); a zero half-width pins that offset. The inputs: the law holds its previous inputs
//! inside θ̇_c, q̇_c and η_bal; at a sample there is no previous step, so the inputs are the
//! fixed point `u = control(x, u)` of the law, reached by iteration from the model's trim at
//! the reference (the continuous-time law the proof analyses; the input-hold terms vanish).
//!
//! **Sampling.** An Owen-scrambled Sobol sequence (`sobol_burley`, seeded): at most 2¹⁶
//! points per scramble, so sample i uses scramble ⌊i/2¹⁶⌋ of the seed. Each sample is
//! evaluated on its own (rayon), the results kept in index order: identical for a given seed
//! whatever the number of threads.
//!
//! **Violation.** Ẇ₂ > 1e-9 · Σ|terms| at the sample (beyond the rounding of the dual-number
//! rate, which is a sum of products of that size; near the equilibrium Ẇ₂ → 0 and stays
//! inside this round-off neighbourhood).
//!
//! **Refinement.** The samples with the largest Ẇ₂ are each the start of a compass (pattern)
//! search that maximises Ẇ₂ inside the box (derivative-free: Ẇ₂ has kinks where a saturation
//! switches); the refined worst state is reported with its dominant term.
//!
//! **The integral law** (`RegionProblem::with_integral_law`, `docs/integral-law.md` §9b): the
//! box is extended by the three estimates (b̂, d̂, r̂) ([`EstimateBox`]), the function checked
//! is W_I (I4) and its rate (I11), with the estimates moving at their continuous-time rates
//! ([`ExtendedPoint`]); the violation, the refinement and the level set are of W_I.
//!
//! **Level set.** `level_set_c` is the largest c such that {W₂ < c} holds no violation found
//! and lies inside the box as sampled: the smaller of the least W₂ of a violating point and
//! the least W₂ on the box's surface (every sample projected radially onto it, in scaled
//! offsets). With pinned offsets it is the level set of the slice.

use super::{contributions, dominant_cause, Cause};
use crate::error::AnalysisError;
use num_dual::Dual;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_design::{
    ControlLaw, Gains, IntegralGains, IntegralLaw, LeverMode, LyapunovFunction, Saturations, Term,
    WithGains,
};
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::{
    trim, DesignVehicle, InputVector, ModelScaling, Plant, StateVector, TrimSettings, VehicleParams,
};

/// The flow Ẇ₂ is taken along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RegionFlow {
    /// The design model's full dynamics (11).
    #[default]
    Full,
    /// The feedback form (15) the proof assumes.
    FeedbackForm,
}

impl RegionFlow {
    /// `full` or `feedback-form`, as in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            RegionFlow::Full => "full",
            RegionFlow::FeedbackForm => "feedback-form",
        }
    }
}

/// The atmosphere of the model, the law and the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AtmosphereModel {
    /// ρ(h) = exp(a − b h), the vehicle's.
    #[default]
    Exponential,
    /// ρ(h) ≡ ρ(h₀), the paper's (17)–(19).
    Homogeneous,
}

/// Half-widths of the box of offsets (a zero pins the offset).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionBox {
    /// h − h₀, m (default 2000).
    pub altitude_m: f64,
    /// V − V₀, m/s (default 150, half a Mach at 300 m/s).
    pub speed_mps: f64,
    /// γ_D, deg (default 2).
    pub gamma_deg: f64,
    /// θ − θ_c, deg (default 2, a fifth of the default AoA range −2 … 8°).
    pub theta_deg: f64,
    /// q − q_c, deg/s (default 5, half the pitch-rate limit of 10°/s).
    pub q_deg_s: f64,
}

impl Default for RegionBox {
    fn default() -> Self {
        RegionBox {
            altitude_m: 2000.0,
            speed_mps: 150.0,
            gamma_deg: 2.0,
            theta_deg: 2.0,
            q_deg_s: 5.0,
        }
    }
}

impl RegionBox {
    /// The half-widths in SI (m, m/s, rad, rad, rad/s).
    pub fn si(&self) -> [f64; 5] {
        [
            self.altitude_m,
            self.speed_mps,
            self.gamma_deg.to_radians(),
            self.theta_deg.to_radians(),
            self.q_deg_s.to_radians(),
        ]
    }

    fn named(&self) -> [(&'static str, f64); 5] {
        [
            ("box half-width altitude_m", self.altitude_m),
            ("box half-width speed_mps", self.speed_mps),
            ("box half-width gamma_deg", self.gamma_deg),
            ("box half-width theta_deg", self.theta_deg),
            ("box half-width q_deg_s", self.q_deg_s),
        ]
    }
}

/// The centre of the box, as offsets from the reference (default: the reference itself).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RegionCenter {
    /// h − h₀ at the centre, m.
    pub altitude_m: f64,
    /// V − V₀ at the centre, m/s.
    pub speed_mps: f64,
    /// γ_D at the centre, deg.
    pub gamma_deg: f64,
    /// θ − θ_c at the centre, deg.
    pub theta_deg: f64,
    /// q − q_c at the centre, deg/s.
    pub q_deg_s: f64,
}

impl RegionCenter {
    fn si(&self) -> [f64; 5] {
        RegionBox {
            altitude_m: self.altitude_m,
            speed_mps: self.speed_mps,
            gamma_deg: self.gamma_deg,
            theta_deg: self.theta_deg,
            q_deg_s: self.q_deg_s,
        }
        .si()
    }
}

/// Half-widths of the box of the integral law's estimates `β̂ = (b̂, d̂, r̂)`
/// (`docs/integral-law.md` (I4)), about the model's own error β = 0: in a region check the
/// plant is the controller's model itself (scaled by the case), so β̂ is the estimates' error.
/// A zero pins the estimate at zero. Defaults: the largest estimates of the nine flights of
/// `docs/integral-law.md` §7 (3.2°, 3.3 m/s², 116 °/s²), rounded up, inside the projection
/// bounds (I6) of the default gains (6°, 5 m/s², 300 °/s²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateBox {
    /// b̂, deg (default 4).
    pub attitude_deg: f64,
    /// d̂, m/s² (default 4).
    pub specific_force_mps2: f64,
    /// r̂, deg/s² (default 120).
    pub pitch_acceleration_deg_s2: f64,
}

impl Default for EstimateBox {
    fn default() -> Self {
        EstimateBox {
            attitude_deg: 4.0,
            specific_force_mps2: 4.0,
            pitch_acceleration_deg_s2: 120.0,
        }
    }
}

impl EstimateBox {
    /// The half-widths in SI (rad, m/s², rad/s²).
    pub fn si(&self) -> [f64; 3] {
        [
            self.attitude_deg.to_radians(),
            self.specific_force_mps2,
            self.pitch_acceleration_deg_s2.to_radians(),
        ]
    }

    fn is_default(&self) -> bool {
        *self == EstimateBox::default()
    }

    fn named(&self) -> [(&'static str, f64); 3] {
        [
            ("estimate box half-width attitude_deg", self.attitude_deg),
            (
                "estimate box half-width specific_force_mps2",
                self.specific_force_mps2,
            ),
            (
                "estimate box half-width pitch_acceleration_deg_s2",
                self.pitch_acceleration_deg_s2,
            ),
        ]
    }

    /// Each half-width finite, ≥ 0 and strictly inside the law's projection bound (I6) of
    /// `gains`, so that the projection never acts in the box.
    pub fn validate(&self, gains: &IntegralGains) -> Result<(), AnalysisError> {
        let bounds = [
            (gains.attitude_bound_deg, "attitude_bound_deg"),
            (gains.specific_force_bound_mps2, "specific_force_bound_mps2"),
            (
                gains.pitch_acceleration_bound_deg_s2,
                "pitch_acceleration_bound_deg_s2",
            ),
        ];
        for ((name, v), (bound, key)) in self.named().into_iter().zip(bounds) {
            if !(v.is_finite() && v >= 0.0 && v < bound) {
                return Err(AnalysisError::InvalidInput {
                    name: name.into(),
                    value: v,
                    reason: format!(
                        "must lie in [0, {bound}) (below the projection bound integral.{key})"
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Settings of `verify region`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSettings {
    /// Number of quasi-random samples (default 4096).
    pub samples: usize,
    /// Seed of the scrambled Sobol sequence (default 0).
    pub seed: u32,
    /// The box.
    pub half_widths: RegionBox,
    /// Its centre (default: the reference).
    pub center: RegionCenter,
    /// The flow (default full).
    pub flow: RegionFlow,
    /// The atmosphere (default exponential).
    pub atmosphere: AtmosphereModel,
    /// Samples with the largest Ẇ₂ refined by local maximisation (default 8).
    pub refine: usize,
    /// Evaluations allowed per refinement (default 400).
    pub refine_evaluations: usize,
    /// Worker threads; `None`: rayon's default (all cores).
    pub threads: Option<usize>,
    /// The box of the integral law's estimates (used only for the integral law).
    #[serde(default, skip_serializing_if = "EstimateBox::is_default")]
    pub estimates: EstimateBox,
}

impl Default for RegionSettings {
    fn default() -> Self {
        RegionSettings {
            samples: 4096,
            seed: 0,
            half_widths: RegionBox::default(),
            center: RegionCenter::default(),
            flow: RegionFlow::Full,
            atmosphere: AtmosphereModel::Exponential,
            refine: 8,
            refine_evaluations: 400,
            threads: None,
            estimates: EstimateBox::default(),
        }
    }
}

/// At most this many samples (16 scrambles of 2¹⁶).
pub const MAX_SAMPLES: usize = 1 << 24;

/// The largest half-width or centre offset of a region box, per axis (altitude m, speed m/s,
/// γ deg, θ deg, q deg/s): the whole envelope's span (10–40 km, Mach 4–8), a quarter turn of
/// the angles, a turn per second of the pitch rate.
pub const OFFSET_LIMITS: [f64; 5] = [30_000.0, 3_000.0, 90.0, 90.0, 360.0];

/// The largest half-width of an estimate of the integral law, whatever the law checked
/// (b̂ deg, d̂ m/s², r̂ deg/s²): a quarter turn, ten g, ten turns per second squared. The
/// integral law's projection bounds (I6) are tighter ([`EstimateBox::validate`]).
pub const ESTIMATE_LIMITS: [f64; 3] = [90.0, 100.0, 3600.0];

impl RegionSettings {
    /// The same settings with the box (offsets and estimates) shrunk by `factor` about the
    /// reference (the centre reset to it).
    pub fn shrunk(&self, factor: f64) -> RegionSettings {
        let h = &self.half_widths;
        let e = &self.estimates;
        RegionSettings {
            half_widths: RegionBox {
                altitude_m: h.altitude_m / factor,
                speed_mps: h.speed_mps / factor,
                gamma_deg: h.gamma_deg / factor,
                theta_deg: h.theta_deg / factor,
                q_deg_s: h.q_deg_s / factor,
            },
            estimates: EstimateBox {
                attitude_deg: e.attitude_deg / factor,
                specific_force_mps2: e.specific_force_mps2 / factor,
                pitch_acceleration_deg_s2: e.pitch_acceleration_deg_s2 / factor,
            },
            center: RegionCenter::default(),
            ..*self
        }
    }

    /// Positive sample count (≤ [`MAX_SAMPLES`]), finite non-negative half-widths, positive
    /// thread count.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(AnalysisError::InvalidInput {
                name: "samples".into(),
                value: self.samples as f64,
                reason: format!("must be between 1 and {MAX_SAMPLES}"),
            });
        }
        for ((name, v), limit) in self.half_widths.named().into_iter().zip(OFFSET_LIMITS) {
            if !(v.is_finite() && (0.0..=limit).contains(&v)) {
                return Err(AnalysisError::InvalidInput {
                    name: name.into(),
                    value: v,
                    reason: format!("must lie in [0, {limit}] (0 pins the offset)"),
                });
            }
        }
        let c = &self.center;
        for ((name, v), limit) in [
            ("box centre altitude_m", c.altitude_m),
            ("box centre speed_mps", c.speed_mps),
            ("box centre gamma_deg", c.gamma_deg),
            ("box centre theta_deg", c.theta_deg),
            ("box centre q_deg_s", c.q_deg_s),
        ]
        .into_iter()
        .zip(OFFSET_LIMITS)
        {
            if !(v.is_finite() && v.abs() <= limit) {
                return Err(AnalysisError::InvalidInput {
                    name: name.into(),
                    value: v,
                    reason: format!("must lie in [−{limit}, {limit}]"),
                });
            }
        }
        for ((name, v), limit) in self.estimates.named().into_iter().zip(ESTIMATE_LIMITS) {
            if !(v.is_finite() && (0.0..=limit).contains(&v)) {
                return Err(AnalysisError::InvalidInput {
                    name: name.into(),
                    value: v,
                    reason: format!("must lie in [0, {limit}] (0 pins the estimate at zero)"),
                });
            }
        }
        if self.threads == Some(0) {
            return Err(AnalysisError::InvalidInput {
                name: "threads".into(),
                value: 0.0,
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// What a region check (and a certificate) is about: the paper's law on the controller's
/// design model, scaled by a model-error case, at an operating point (h₀ m, Mach, mass kg),
/// and the box of states around it ([`RegionSettings`]). Built, then checked:
///
/// ```no_run
/// use waverider_analysis::verify::RegionProblem;
/// use waverider_analysis::OperatingPoint;
/// use waverider_design::Gains;
/// use waverider_model::VehicleParams;
/// let params = VehicleParams::default_vehicle();
/// let point = OperatingPoint::new(&params, 24_000.0, 5.0, None);
/// let problem = RegionProblem::new(point, Gains::default());
/// let (result, _samples) = problem.check(&params).unwrap();
/// assert_eq!(result.samples, 4096);
/// ```
///
/// The field names are those of a certificate's problem (`certificate.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionProblem {
    /// h₀, m.
    pub altitude_m: f64,
    /// Mach number (V₀ = Mach × the vehicle file's speed of sound).
    pub mach: f64,
    /// Mass of the controller's model, kg.
    pub mass_kg: f64,
    /// Name of the model-error case (for reports).
    pub case: String,
    /// The case's factors on the controller's model.
    pub scaling: ModelScaling,
    /// The paper's gains.
    pub gains: Gains,
    /// The box and the model settings.
    pub region: RegionSettings,
    /// The integral law's gains when the check is about the integral law
    /// (`docs/integral-law.md`): W_I (I4) over the box extended by the estimates
    /// ([`RegionSettings::estimates`]). `None`: the paper's law and its W₂.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral_law: Option<IntegralGains>,
}

impl RegionProblem {
    /// The problem at `point` with `gains`, the nominal model and `verify region`'s default
    /// box and settings.
    pub fn new(point: crate::OperatingPoint, gains: Gains) -> RegionProblem {
        RegionProblem {
            altitude_m: point.altitude_m,
            mach: point.mach,
            mass_kg: point.mass_kg,
            case: "nominal".into(),
            scaling: ModelScaling::default(),
            gains,
            region: RegionSettings::default(),
            integral_law: None,
        }
    }

    /// The problem at `point` for `law`: the paper's with its gains, or the integral law with
    /// its gains on top of the paper's ([`RegionProblem::with_integral_law`]).
    pub fn for_law(point: crate::OperatingPoint, law: &crate::flight::LawChoice) -> RegionProblem {
        let problem = RegionProblem::new(point, *law.gains());
        match law {
            crate::flight::LawChoice::Paper(_) => problem,
            crate::flight::LawChoice::Integral(i) => problem.with_integral_law(i.integral),
        }
    }

    /// The same problem for the integral law with `integral` gains on top of the paper's:
    /// W_I (I4) and its rate (I9) over the box extended by the estimates.
    pub fn with_integral_law(self, integral: IntegralGains) -> RegionProblem {
        RegionProblem {
            integral_law: Some(integral),
            ..self
        }
    }

    /// The name of the law checked: `paper` or `integral`.
    pub fn law_name(&self) -> &'static str {
        if self.integral_law.is_some() {
            "integral"
        } else {
            "paper"
        }
    }

    /// The same problem for the controller's model scaled by the case `name` (`scaling`).
    pub fn with_case(self, name: impl Into<String>, scaling: ModelScaling) -> RegionProblem {
        RegionProblem {
            case: name.into(),
            scaling,
            ..self
        }
    }

    /// The same problem for the built-in case `name` (nominal, paper-low-torque,
    /// paper-high-torque); another name is refused with the known ones.
    pub fn with_builtin_case(self, name: &str) -> Result<RegionProblem, AnalysisError> {
        let scaling =
            crate::scenario::builtin_case(name).ok_or_else(|| AnalysisError::UnknownCase {
                name: name.into(),
                known: crate::scenario::BUILTIN_CASES
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            })?;
        Ok(self.with_case(name, scaling))
    }

    /// The same problem with other settings (box, flow, atmosphere, samples, …).
    pub fn with_settings(self, region: RegionSettings) -> RegionProblem {
        RegionProblem { region, ..self }
    }

    /// The same problem with other gains.
    pub fn with_gains(self, gains: Gains) -> RegionProblem {
        RegionProblem { gains, ..self }
    }

    /// The operating point.
    pub fn point(&self) -> crate::OperatingPoint {
        crate::OperatingPoint {
            altitude_m: self.altitude_m,
            mach: self.mach,
            mass_kg: self.mass_kg,
        }
    }

    /// `verify region` on `params`' design model: [`verify_region`].
    pub fn check(
        &self,
        params: &VehicleParams,
    ) -> Result<(RegionResult, Vec<RegionPoint>), AnalysisError> {
        verify_region(params, self)
    }

    /// The slices of the check on an `n × n` grid: [`region_slices`].
    pub fn slices(
        &self,
        params: &VehicleParams,
        n: usize,
    ) -> Result<Vec<RegionSlice>, AnalysisError> {
        region_slices(params, self, n)
    }
}

/// One evaluated state of the box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegionPoint {
    /// Offsets (h − h₀ m, V − V₀ m/s, γ_D rad, θ − θ_c rad, q − q_c rad/s).
    pub offsets: [f64; 5],
    /// The state (h, V, γ, θ, q) at the centre of mass, SI.
    pub state: [f64; 5],
    /// W₂.
    pub w2: f64,
    /// Ẇ₂ along the flow.
    pub w2_dot: f64,
    /// Round-off scale of Ẇ₂: Σ|terms|.
    pub scale: f64,
    /// Contributions to Ẇ₂ by cause (order of [`Cause::ALL`]).
    pub contributions: [f64; super::N_CAUSES],
    /// The definite part of Ẇ₂ (≤ 0).
    pub definite: f64,
    /// Saturations active at the fixed-point inputs.
    pub saturations: Saturations,
    /// The fixed-point iteration of the inputs converged.
    pub inputs_converged: bool,
    /// The inputs at the fixed point `(η, δ rad)`.
    pub inputs: [f64; 2],
    /// The integral law: the estimates and W_I; `None` for the paper's law.
    pub extended: Option<ExtendedPoint>,
}

/// The integral law's part of a sample: the estimates, `W_I = W₂ + Σ (c_i/2) β̂_i²` (I4)
/// (the plant is the law's own model, β = 0) and its rate along the flow with the estimates
/// moving at their continuous-time rates (I5), (I7), split as (I11) of
/// `docs/integral-law.md` §9b:
///
/// ```text
/// Ẇ_I = Ẇ₂(flow) + J + Σ c_i β̂_i a_i,     J = (∂W₂/∂β̂)·a
///     = Ẇ₂(corrected model) + J + c_b b̂ a_h / T_I [b̂ moving] − Σ_held c_i β̂_i g_i
/// ```
///
/// The gradient parts g_i of the updates cancel the model error along the directions of
/// (I2) that the estimates' errors make, exactly where no update is held; what remains is
/// the estimate hold J, the altitude integral and the anti-windup (the causes
/// `estimate-hold`, `altitude-integral`, `anti-windup` in the sample's contributions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExtendedPoint {
    /// The estimates `[b̂ rad, d̂ m/s², r̂ rad/s²]`.
    pub estimates: [f64; 3],
    /// The rates applied `a = [ḃ̂ rad/s, ḋ̂ m/s³, ṙ̂ rad/s³]` (zero where held).
    pub rates: [f64; 3],
    /// Which updates the anti-windup (I7) holds.
    pub held: [bool; 3],
    /// W_I.
    pub w_i: f64,
    /// Ẇ_I.
    pub w_i_dot: f64,
}

impl RegionPoint {
    /// The function checked: W₂ for the paper's law, W_I for the integral law.
    pub fn value(&self) -> f64 {
        self.extended.map_or(self.w2, |e| e.w_i)
    }

    /// Its rate along the flow: Ẇ₂, or Ẇ_I.
    pub fn rate(&self) -> f64 {
        self.extended.map_or(self.w2_dot, |e| e.w_i_dot)
    }

    /// The checked function's rate beyond its round-off.
    pub fn violates(&self) -> bool {
        self.rate() > VIOLATION_ROUNDING * self.scale
    }

    /// Ẇ/W (1/s) of the checked function, the decay rate's opposite; −∞ where W ≤ `w_floor`
    /// (the round-off neighbourhood of the equilibrium, excluded).
    pub fn relative_rate(&self, w_floor: f64) -> f64 {
        if self.value() > w_floor {
            self.rate() / self.value()
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// The round-off neighbourhood of the equilibrium: W₂ below this fraction of the largest W₂
/// of the samples.
pub const EQUILIBRIUM_NEIGHBOURHOOD: f64 = 1e-9;

/// Ẇ₂ is a violation when it exceeds this fraction of Σ|terms|.
pub const VIOLATION_ROUNDING: f64 = 1e-9;

/// A state in user units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorstState {
    /// Altitude, m.
    pub altitude_m: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Flight-path angle of the centre of mass, deg.
    pub gamma_deg: f64,
    /// Flight-path angle of point D (the sampled coordinate), deg.
    pub gamma_d_deg: f64,
    /// Pitch attitude, deg.
    pub theta_deg: f64,
    /// Pitch rate, deg/s.
    pub q_deg_s: f64,
    /// θ − θ_c, deg.
    pub theta_offset_deg: f64,
    /// q − q_c, deg/s.
    pub q_offset_deg_s: f64,
    /// W₂.
    pub w2: f64,
    /// Ẇ₂.
    pub w2_dot: f64,
    /// Ẇ₂ > 0 beyond round-off here.
    pub violates: bool,
    /// For a violation, its cause: the dominant positive term (`None` when the worst state
    /// still decreases).
    pub cause: Option<Cause>,
    /// Contributions to Ẇ₂ by cause name (zeros left out).
    pub contributions: std::collections::BTreeMap<String, f64>,
    /// Saturations active.
    pub saturations: Saturations,
    /// The integral law: the estimates there and W_I, Ẇ_I.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extended: Option<WorstEstimates>,
}

/// The estimates and W_I of the worst state (the integral law).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorstEstimates {
    /// b̂, deg.
    pub b_hat_deg: f64,
    /// d̂, m/s².
    pub d_hat_mps2: f64,
    /// r̂, deg/s².
    pub r_hat_deg_s2: f64,
    /// W_I.
    pub w_i: f64,
    /// Ẇ_I.
    pub w_i_dot: f64,
}

impl WorstState {
    fn of(p: &RegionPoint) -> WorstState {
        WorstState {
            altitude_m: p.state[H],
            speed_mps: p.state[V],
            gamma_deg: p.state[GAMMA].to_degrees(),
            gamma_d_deg: p.offsets[2].to_degrees(),
            theta_deg: p.state[THETA].to_degrees(),
            q_deg_s: p.state[Q].to_degrees(),
            theta_offset_deg: p.offsets[3].to_degrees(),
            q_offset_deg_s: p.offsets[4].to_degrees(),
            w2: p.w2,
            w2_dot: p.w2_dot,
            violates: p.violates(),
            cause: p.violates().then(|| dominant_cause(&p.contributions)),
            contributions: Cause::ALL
                .iter()
                .zip(p.contributions)
                .filter(|(_, v)| *v != 0.0)
                .map(|(c, v)| (c.name().to_string(), v))
                .collect(),
            saturations: p.saturations,
            extended: p.extended.map(|e| WorstEstimates {
                b_hat_deg: e.estimates[0].to_degrees(),
                d_hat_mps2: e.estimates[1],
                r_hat_deg_s2: e.estimates[2].to_degrees(),
                w_i: e.w_i,
                w_i_dot: e.w_i_dot,
            }),
        }
    }
}

/// The outcome of a region check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RegionOutcome {
    /// A state with Ẇ₂ > 0 was found.
    Violated,
    /// None found: sampling evidence, not a proof.
    NoViolationFound,
}

/// The reference of the check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegionReference {
    /// h₀, m.
    pub altitude_m: f64,
    /// Mach number.
    pub mach: f64,
    /// V₀, m/s.
    pub speed_mps: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Trim attitude θ₀ of the controller's model, deg.
    pub theta0_deg: f64,
}

/// The result of `verify region`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionResult {
    /// The reference.
    pub reference: RegionReference,
    /// Model-error case of the controller's model.
    pub case: String,
    /// The flow.
    pub flow: RegionFlow,
    /// The atmosphere.
    pub atmosphere: AtmosphereModel,
    /// The box.
    pub half_widths: RegionBox,
    /// Its centre.
    pub center: RegionCenter,
    /// The seed.
    pub seed: u32,
    /// Number of samples.
    pub samples: usize,
    /// Samples with Ẇ₂ > 0 (beyond round-off).
    pub violations: usize,
    /// `violations / samples`.
    pub violation_fraction: f64,
    /// Refinements run.
    pub refined: usize,
    /// The worst state found (largest Ẇ₂, after refinement).
    pub worst: WorstState,
    /// Largest c with no violation in {W₂ < c} inside the box (sampled); `None` when the box
    /// does not contain the reference (a sublevel set of W₂ surrounds the equilibrium).
    pub level_set_c: Option<f64>,
    /// What bounds it: `violation` or `box` (`none` without a level set).
    pub level_set_bound: String,
    /// Fraction of the samples with W₂ < level_set_c.
    pub level_set_fraction: f64,
    /// Samples whose input fixed point did not converge (their hold terms are not zero).
    pub inputs_unconverged: usize,
    /// The outcome.
    pub outcome: RegionOutcome,
    /// Always `sampling`: what the outcome rests on.
    pub evidence: String,
    /// The law checked (`integral`; left out for the paper's law).
    #[serde(default, skip_serializing_if = "is_paper")]
    pub law: String,
    /// The estimates' box (the integral law only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_half_widths: Option<EstimateBox>,
}

fn is_paper(law: &str) -> bool {
    law.is_empty() || law == "paper"
}

/// The problem: the law on the controller's model at the reference, and the box.
pub(crate) struct Problem {
    pub(crate) law: ControlLaw,
    pub(crate) model: DesignVehicle,
    pub(crate) flow: RegionFlow,
    pub(crate) center: [f64; 2],
    /// Offsets of the box's centre, SI.
    pub(crate) offset: [f64; 5],
    pub(crate) half: [f64; 5],
    pub(crate) u_trim: InputVector<f64>,
    /// The integral law at the reference (estimates zero) and the half-widths of its
    /// estimates (SI); `None` for the paper's law.
    pub(crate) integral: Option<(IntegralLaw, [f64; 3])>,
}

/// The round-off scale of Ẇ₂ at a sample: Σ|terms of W₂| + |reduction|.
fn round_off_scale(d: &waverider_design::LyapunovDecomposition, reduction: f64) -> f64 {
    let f = LyapunovFunction::W2;
    Term::ALL
        .iter()
        .filter(|t| t.enters(f))
        .map(|&t| d.terms.get(t).abs())
        .sum::<f64>()
        + reduction.abs()
}

/// Dimensions of a sample: the five offsets and the three estimates.
const SAMPLE_DIMS: usize = 8;

/// The centre-of-mass state at the D-coordinate offsets `o = (h − h₀, V − V₀, γ_D,
/// θ − θ_c, q − q_c)` with the inputs `u` held (θ_c from (h, V, γ_D), q_c with `u`), generic
/// over the scalar: `f64` for the samples, intervals for the certificate.
pub(crate) fn state_at_offsets<D: WithGains<f64>>(
    law: &ControlLaw,
    center: [f64; 2],
    o: &[D; 5],
    u: &InputVector<D>,
) -> StateVector<D>
where
    Dual<D>: WithGains<f64>,
    Dual<Dual<D>>: WithGains<f64>,
{
    let (h, v, gamma_d) = (o[0] + center[0], o[1] + center[1], o[2]);
    let lever = law.reference().lever_m;
    let zero = D::zero();
    let partial = StateVector::from([h, v, gamma_d, zero, zero]);
    let theta = law.theta_c(&partial).0 + o[3];
    let xd = StateVector::from([h, v, gamma_d, theta, zero]);
    let q = law.virtual_controls_with(&xd, u, |_| o[3]).q_c + o[4];
    StateVector::from([h, v, gamma_d - q * lever / v, theta, q])
}

/// Iterations of the input fixed point at most, and its tolerance.
const INPUT_ITERATIONS: usize = 60;
const INPUT_TOLERANCE: f64 = 1e-13;

impl Problem {
    /// Evaluates the state at scaled offsets `s ∈ [−1, 1]⁵`.
    pub(crate) fn at_scaled(&self, s: &[f64; 5]) -> RegionPoint {
        let o: [f64; 5] = std::array::from_fn(|i| self.offset[i] + s[i] * self.half[i]);
        self.at(o)
    }

    /// The state at the SI offsets `o` with the inputs at the law's fixed point
    /// `u = control(x(o, u), u)` (iterated from the trim inputs), the saturations active there
    /// and whether the iteration converged.
    pub(crate) fn fixed_point(
        &self,
        o: &[f64; 5],
    ) -> (StateVector<f64>, InputVector<f64>, Saturations, bool) {
        self.fixed_point_of(&self.law, o)
    }

    /// [`Problem::fixed_point`] for `law` (the integral law's compensated law underneath).
    fn fixed_point_of(
        &self,
        law: &ControlLaw,
        o: &[f64; 5],
    ) -> (StateVector<f64>, InputVector<f64>, Saturations, bool) {
        let mut u = self.u_trim;
        let mut x_cm = StateVector::zeros();
        let mut saturations = Saturations::default();
        for _ in 0..INPUT_ITERATIONS {
            x_cm = state_at_offsets(law, self.center, o, &u);
            let out = law.control(&x_cm, &u);
            saturations = out.saturations;
            let next = InputVector::from([out.eta, out.delta_rad]);
            let change = (next - u).abs().max();
            u = next;
            if change <= INPUT_TOLERANCE {
                return (x_cm, u, saturations, true);
            }
        }
        (x_cm, u, saturations, false)
    }

    fn at(&self, o: [f64; 5]) -> RegionPoint {
        let law = &self.law;
        let (x_cm, u, saturations, converged) = self.fixed_point(&o);
        let d = law.decompose(&x_cm, &u, &u);
        let f = LyapunovFunction::W2;
        let (w2_dot, reduction) = match self.flow {
            RegionFlow::FeedbackForm => (d.feedback_form.w2_dot, 0.0),
            RegionFlow::Full => {
                let full = law.lyapunov_along(&x_cm, &self.model.derivatives(&x_cm, &u), &u);
                (full.w2_dot, full.w2_dot - d.feedback_form.w2_dot)
            }
        };
        let (c, definite) = contributions(&d, f, reduction, 0.0);
        let scale = round_off_scale(&d, reduction);
        RegionPoint {
            offsets: o,
            state: [x_cm[0], x_cm[1], x_cm[2], x_cm[3], x_cm[4]],
            w2: d.feedback_form.w2,
            w2_dot,
            scale,
            contributions: c,
            definite,
            saturations,
            inputs_converged: converged,
            inputs: [u[0], u[1]],
            extended: None,
        }
    }

    /// A sample at scaled coordinates `s ∈ [−1, 1]⁸` (the five offsets, then the three
    /// estimates): the paper's at the offsets, or the integral law's ([`ExtendedPoint`]).
    fn at_sample(&self, s: &[f64; SAMPLE_DIMS]) -> RegionPoint {
        let o: [f64; 5] = std::array::from_fn(|i| self.offset[i] + s[i] * self.half[i]);
        match &self.integral {
            None => self.at(o),
            Some((law, half)) => {
                self.at_estimates(law, o, std::array::from_fn(|i| s[5 + i] * half[i]))
            }
        }
    }

    /// The integral law's sample at the offsets `o` (in the coordinates of its compensated
    /// law: θ − θ_c and q − q_c with the estimates' θ_c, q_c) and the estimates `beta`, the
    /// inputs at that law's fixed point: W_I and Ẇ_I (I9) with their parts (see
    /// [`ExtendedPoint`]).
    fn at_estimates(&self, il: &IntegralLaw, o: [f64; 5], beta: [f64; 3]) -> RegionPoint {
        let mut il = il.clone();
        il.set_estimates(beta);
        let law = il.paper_law();
        let (x_cm, u, saturations, converged) = self.fixed_point_of(law, &o);
        let out = law.control(&x_cm, &u);
        // Along the corrected model (I1): the paper's terms (the decomposition is of the
        // compensated law, along its corrected feedback form).
        let d = law.decompose(&x_cm, &u, &u);
        let f = LyapunovFunction::W2;
        let (parts, applied, held) = il.applied_rates(&x_cm, &out);
        let weights = il.weights();
        // ∇W₂·B β̂ = Σ c_i g_i β̂_i: what the estimates' errors add along the directions of (I2).
        let along: f64 = (0..3)
            .map(|i| weights[i] * parts.gradient[i] * beta[i])
            .sum();
        // Ẇ₂ along the plant (the model itself, uncorrected) and the reduction (11) − (15) of
        // the corrected model.
        let (w2_dot, reduction, round_off) = match self.flow {
            RegionFlow::FeedbackForm => (d.feedback_form.w2_dot - along, 0.0, 0.0),
            RegionFlow::Full => {
                let plant = law.lyapunov_along(&x_cm, &self.model.derivatives(&x_cm, &u), &u);
                let corrected = law.lyapunov_along(&x_cm, &law.model_derivatives(&x_cm, &u), &u);
                (
                    plant.w2_dot,
                    corrected.w2_dot - d.feedback_form.w2_dot,
                    plant.w2_dot - corrected.w2_dot + along,
                )
            }
        };
        let (mut c, definite) = contributions(&d, f, reduction, 0.0);
        let estimate_hold = il.estimate_hold_rate(&x_cm, &u, &applied);
        let altitude_integral = if held[0] {
            0.0
        } else {
            weights[0] * beta[0] * parts.altitude_integral_rad_s
        };
        let anti_windup: f64 = (0..3)
            .filter(|&i| held[i])
            .map(|i| -weights[i] * beta[i] * parts.gradient[i])
            .sum();
        c[super::Cause::EstimateHold as usize] = estimate_hold;
        c[super::Cause::AltitudeIntegral as usize] = altitude_integral;
        c[super::Cause::AntiWindup as usize] = anti_windup;
        c[super::Cause::Unexplained as usize] += round_off;
        let q_dot: f64 = (0..3).map(|i| weights[i] * beta[i] * applied[i]).sum();
        let w_i_dot = w2_dot + estimate_hold + q_dot;
        let w_i = d.feedback_form.w2 + il.estimate_weights();
        let scale: f64 = round_off_scale(&d, reduction)
            + estimate_hold.abs()
            + (0..3)
                .map(|i| (weights[i] * beta[i] * parts.gradient[i]).abs())
                .sum::<f64>()
            + altitude_integral.abs();
        RegionPoint {
            offsets: o,
            state: [x_cm[0], x_cm[1], x_cm[2], x_cm[3], x_cm[4]],
            w2: d.feedback_form.w2,
            w2_dot,
            scale,
            contributions: c,
            definite,
            saturations,
            inputs_converged: converged,
            inputs: [u[0], u[1]],
            extended: Some(ExtendedPoint {
                estimates: beta,
                rates: applied,
                held,
                w_i,
                w_i_dot,
            }),
        }
    }

    /// The half-widths of the eight sample coordinates (zero: pinned), SI.
    fn half_widths(&self) -> [f64; SAMPLE_DIMS] {
        let estimates = self.integral.as_ref().map_or([0.0; 3], |(_, h)| *h);
        std::array::from_fn(|i| {
            if i < 5 {
                self.half[i]
            } else {
                estimates[i - 5]
            }
        })
    }

    /// Compass search maximising the relative rate Ẇ/W from scaled coordinates `s0` inside
    /// [−1, 1]⁸ (pinned directions stay put): try ± step along each free direction, move to
    /// the best improvement, halve the step when none improves; stop below 1e-6 or after
    /// `budget` evaluations. Points with W below `w2_floor` do not count.
    fn refine(
        &self,
        s0: [f64; SAMPLE_DIMS],
        first: RegionPoint,
        budget: usize,
        w2_floor: f64,
    ) -> RegionPoint {
        let half = self.half_widths();
        let free: Vec<usize> = (0..SAMPLE_DIMS).filter(|&i| half[i] > 0.0).collect();
        let (mut s, mut best) = (s0, first);
        let mut step = 0.25;
        let mut used = 0;
        while step >= 1e-6 && used < budget {
            let mut improved: Option<([f64; SAMPLE_DIMS], RegionPoint)> = None;
            for &i in &free {
                for sign in [1.0, -1.0] {
                    let mut t = s;
                    t[i] = (t[i] + sign * step).clamp(-1.0, 1.0);
                    if t[i] == s[i] {
                        continue;
                    }
                    let p = self.at_sample(&t);
                    used += 1;
                    let target = improved
                        .as_ref()
                        .map_or(best.relative_rate(w2_floor), |(_, q)| {
                            q.relative_rate(w2_floor)
                        });
                    if p.relative_rate(w2_floor) > target {
                        improved = Some((t, p));
                    }
                }
            }
            match improved {
                Some((t, p)) => {
                    s = t;
                    best = p;
                }
                None => step *= 0.5,
            }
        }
        best
    }
}

/// Scaled coordinates of sample `i` (Owen-scrambled Sobol in [−1, 1)⁸; scramble ⌊i/2¹⁶⌋).
/// Each dimension is drawn on its own: the first five are those of a 5-D sequence, so the
/// paper's law (which ignores the last three) samples exactly the points it always did.
fn sobol_point(i: usize, seed: u32) -> [f64; SAMPLE_DIMS] {
    let block = (i >> 16) as u32;
    let index = (i & 0xffff) as u32;
    let seed = seed ^ block.wrapping_mul(0x9e37_79b9);
    std::array::from_fn(|d| 2.0 * f64::from(sobol_burley::sample(index, d as u32, seed)) - 1.0)
}

/// The radial projection of scaled coordinates onto the surface of the box (largest free
/// |s_i| = 1); `None` at the centre.
fn to_surface(s: &[f64; SAMPLE_DIMS], half: &[f64; SAMPLE_DIMS]) -> Option<[f64; SAMPLE_DIMS]> {
    let m = (0..SAMPLE_DIMS)
        .filter(|&i| half[i] > 0.0)
        .map(|i| s[i].abs())
        .fold(0.0, f64::max);
    (m > 0.0).then(|| std::array::from_fn(|i| s[i] / m))
}

/// A 2-D slice of the box through its centre: a grid of scaled offsets along two free
/// directions, the others at the centre.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionSlice {
    /// File-name part, e.g. `altitude_speed`.
    pub stem: String,
    /// Axis label with unit.
    pub x_label: String,
    /// Axis label with unit.
    pub y_label: String,
    /// Offsets along x, in the label's unit.
    pub x: Vec<f64>,
    /// Offsets along y, in the label's unit.
    pub y: Vec<f64>,
    /// W₂ at `(x[i], y[j])`.
    pub w2: Vec<Vec<f64>>,
    /// Ẇ₂/W₂, 1/s.
    pub relative_rate: Vec<Vec<f64>>,
    /// Ẇ₂ > 0 beyond round-off.
    pub violates: Vec<Vec<bool>>,
}

/// The slices (h − h₀, V − V₀) and (h − h₀, γ_D) of the region check on an `n × n` grid
/// (a slice along a pinned direction is left out), evaluated like the samples.
pub fn region_slices(
    params: &VehicleParams,
    spec: &RegionProblem,
    n: usize,
) -> Result<Vec<RegionSlice>, AnalysisError> {
    let settings = &spec.region;
    let problem = build_problem(params, spec)?;
    let axes = [
        ("altitude", "h − h₀ [m]", 1.0),
        ("speed", "V − V₀ [m/s]", 1.0),
        ("gamma", "γ_D [deg]", 180.0 / std::f64::consts::PI),
    ];
    let n = n.max(2);
    let grid: Vec<f64> = (0..n)
        .map(|k| -1.0 + 2.0 * k as f64 / (n - 1) as f64)
        .collect();
    let run = || {
        let mut slices = Vec::new();
        for (a, b) in [(0usize, 1usize), (0, 2)] {
            if problem.half[a] == 0.0 || problem.half[b] == 0.0 {
                continue;
            }
            let cells: Vec<RegionPoint> = (0..n * n)
                .into_par_iter()
                .map(|k| {
                    let mut s = [0.0; SAMPLE_DIMS];
                    s[a] = grid[k / n];
                    s[b] = grid[k % n];
                    problem.at_sample(&s)
                })
                .collect();
            let to_user = |i: usize, g: f64| (problem.offset[i] + g * problem.half[i]) * axes[i].2;
            let table = |f: &dyn Fn(&RegionPoint) -> f64| -> Vec<Vec<f64>> {
                (0..n)
                    .map(|i| (0..n).map(|j| f(&cells[i * n + j])).collect())
                    .collect()
            };
            slices.push(RegionSlice {
                stem: format!("{}_{}", axes[a].0, axes[b].0),
                x_label: axes[a].1.into(),
                y_label: axes[b].1.into(),
                x: grid.iter().map(|&g| to_user(a, g)).collect(),
                y: grid.iter().map(|&g| to_user(b, g)).collect(),
                w2: table(&|p| p.value()),
                relative_rate: table(&|p| p.relative_rate(0.0)),
                violates: (0..n)
                    .map(|i| (0..n).map(|j| cells[i * n + j].violates()).collect())
                    .collect(),
            });
        }
        slices
    };
    crate::parallel::on_threads(settings.threads, run)
}

/// The law on the controller's model at the reference, and the box, after every check.
pub(crate) fn build_problem(
    params: &VehicleParams,
    spec: &RegionProblem,
) -> Result<Problem, AnalysisError> {
    let RegionProblem {
        altitude_m,
        mach,
        mass_kg,
        scaling: ref case,
        gains,
        region: ref settings,
        ..
    } = *spec;
    settings.validate()?;
    crate::OperatingPoint {
        altitude_m,
        mach,
        mass_kg,
    }
    .validate(params)?;
    let speed = mach * params.environment.speed_of_sound_mps;
    let mut p = params.clone();
    if settings.atmosphere == AtmosphereModel::Homogeneous {
        p.environment = params.environment.homogeneous_at(altitude_m);
    }
    let model = DesignVehicle::with_scaling(&p, mass_kg, case)?;
    let half = settings.half_widths.si();
    let offset = settings.center.si();
    // The box must lie inside the model's envelope.
    let env = &params.envelope;
    for (name, lo, hi, min, max) in [
        (
            "box altitude_m",
            altitude_m + offset[0] - half[0],
            altitude_m + offset[0] + half[0],
            env.altitude_min_m,
            env.altitude_max_m,
        ),
        (
            "box mach",
            (speed + offset[1] - half[1]) / params.environment.speed_of_sound_mps,
            (speed + offset[1] + half[1]) / params.environment.speed_of_sound_mps,
            env.mach_min,
            env.mach_max,
        ),
    ] {
        if lo < min || hi > max {
            let value = if lo < min { lo } else { hi };
            return Err(AnalysisError::InvalidInput {
                name: name.into(),
                value,
                reason: format!("the box reaches outside the envelope [{min}, {max}]"),
            });
        }
    }
    let law = ControlLaw::new(
        model.clone(),
        gains,
        LeverMode::Reference,
        altitude_m,
        speed,
    )?;
    let t = trim(&model, altitude_m, speed, &TrimSettings::default())?;
    let integral = match &spec.integral_law {
        None => None,
        Some(gains) => {
            settings.estimates.validate(gains)?;
            Some((
                IntegralLaw::new(law.clone(), *gains)?,
                settings.estimates.si(),
            ))
        }
    };
    Ok(Problem {
        law,
        model,
        flow: settings.flow,
        center: [altitude_m, speed],
        offset,
        half,
        u_trim: t.input(),
        integral,
    })
}

/// The region check of `spec` (the paper's law on `params`' design model at its operating
/// point and case, over its box). Returns the result and every sample (index order).
pub fn verify_region(
    params: &VehicleParams,
    spec: &RegionProblem,
) -> Result<(RegionResult, Vec<RegionPoint>), AnalysisError> {
    let settings = &spec.region;
    let (altitude_m, mach, mass_kg, case_name) =
        (spec.altitude_m, spec.mach, spec.mass_kg, spec.case.as_str());
    let problem = build_problem(params, spec)?;
    let (half, offset, speed) = (problem.half_widths(), problem.offset, problem.center[1]);
    let run = || -> (Vec<RegionPoint>, Vec<RegionPoint>, f64, f64) {
        let n = settings.samples;
        let points: Vec<RegionPoint> = (0..n)
            .into_par_iter()
            .map(|i| problem.at_sample(&sobol_point(i, settings.seed)))
            .collect();
        // The least W on the box's surface.
        let surface = (0..n)
            .into_par_iter()
            .filter_map(|i| to_surface(&sobol_point(i, settings.seed), &half))
            .map(|s| problem.at_sample(&s).value())
            .reduce(|| f64::INFINITY, f64::min);
        // Refine the samples with the largest Ẇ/W (ties by index).
        let floor =
            EQUILIBRIUM_NEIGHBOURHOOD * points.iter().map(|p| p.value()).fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            points[b]
                .relative_rate(floor)
                .total_cmp(&points[a].relative_rate(floor))
                .then(a.cmp(&b))
        });
        let starts: Vec<usize> = order.into_iter().take(settings.refine).collect();
        let refined: Vec<RegionPoint> = starts
            .par_iter()
            .map(|&i| {
                let s = sobol_point(i, settings.seed);
                problem.refine(s, points[i], settings.refine_evaluations, floor)
            })
            .collect();
        (points, refined, surface, floor)
    };
    let (points, refined, surface_min, floor) = crate::parallel::on_threads(settings.threads, run)?;
    crate::interrupt::check()?;
    let violations = points.iter().filter(|p| p.violates()).count();
    // The worst state: the largest Ẇ₂ of a violation if there is one, else the weakest
    // decrease relative to W₂ (where the certificate is closest to failing).
    let worst = points
        .iter()
        .chain(&refined)
        .filter(|p| p.violates())
        .max_by(|a, b| a.rate().total_cmp(&b.rate()))
        .or_else(|| {
            points
                .iter()
                .chain(&refined)
                .max_by(|a, b| a.relative_rate(floor).total_cmp(&b.relative_rate(floor)))
        })
        .copied()
        .expect("at least one sample");
    let violating_min = points
        .iter()
        .chain(&refined)
        .filter(|p| p.violates())
        .map(|p| p.value())
        .fold(f64::INFINITY, f64::min);
    let contains_reference = (0..5).all(|i| offset[i].abs() <= half[i]);
    let (level_set_c, bound) = if !contains_reference {
        (None, "none")
    } else if violating_min < surface_min {
        (Some(violating_min), "violation")
    } else {
        (Some(surface_min), "box")
    };
    let inside = level_set_c.map_or(0, |c| points.iter().filter(|p| p.value() < c).count());
    let any_violation = violations > 0 || refined.iter().any(|p| p.violates());
    let r = problem.law.reference();
    let result = RegionResult {
        reference: RegionReference {
            altitude_m,
            mach,
            speed_mps: speed,
            mass_kg,
            theta0_deg: r.theta0_rad.to_degrees(),
        },
        case: case_name.to_string(),
        flow: settings.flow,
        atmosphere: settings.atmosphere,
        half_widths: settings.half_widths,
        center: settings.center,
        seed: settings.seed,
        samples: points.len(),
        violations,
        violation_fraction: violations as f64 / points.len() as f64,
        refined: refined.len(),
        worst: WorstState::of(&worst),
        level_set_c,
        level_set_bound: bound.into(),
        level_set_fraction: inside as f64 / points.len() as f64,
        inputs_unconverged: points.iter().filter(|p| !p.inputs_converged).count(),
        outcome: if any_violation {
            RegionOutcome::Violated
        } else {
            RegionOutcome::NoViolationFound
        },
        evidence: "sampling".into(),
        law: spec.law_name().into(),
        estimate_half_widths: spec.integral_law.map(|_| settings.estimates),
    };
    Ok((result, points))
}

/// The columns of `samples.csv`.
pub const SAMPLES_CSV_HEADER: &str =
    "index,d_altitude_m,d_speed_mps,gamma_d_deg,d_theta_deg,d_q_deg_s,\
altitude_m,speed_mps,gamma_deg,theta_deg,q_deg_s,w2,w2_dot,relative_rate_per_s,violation,cause,\
sat_eta,sat_alpha,sat_pitch,sat_delta,inputs_converged";

/// The columns `samples.csv` adds for the integral law: the estimates, W_I and Ẇ_I (then
/// `relative_rate_per_s`, `violation` and `cause` are those of W_I).
pub const SAMPLES_CSV_EXTENDED_COLUMNS: &str = "b_hat_deg,d_hat_mps2,r_hat_deg_s2,w_i,w_i_dot";

/// Writes the samples as `samples.csv` (header [`SAMPLES_CSV_HEADER`]; offsets from the
/// reference, the centre-of-mass state, W₂, Ẇ₂, Ẇ/W, the violation flag and the dominant
/// positive term; for the integral law also [`SAMPLES_CSV_EXTENDED_COLUMNS`]), atomically.
pub fn write_samples_csv(
    points: &[RegionPoint],
    path: &std::path::Path,
) -> Result<(), AnalysisError> {
    use crate::output::Plain;
    /// One row of `samples.csv`: numbers in `Display` form, flags as 0/1.
    #[derive(serde::Serialize)]
    struct Row {
        index: usize,
        offsets: [Plain; 5],
        state: [Plain; 5],
        w2: Plain,
        w2_dot: Plain,
        relative_rate_per_s: Plain,
        violation: u8,
        cause: &'static str,
        saturations: [u8; 4],
        inputs_converged: u8,
        extended: Vec<Plain>,
    }
    let extended = points.first().is_some_and(|p| p.extended.is_some());
    let mut header: Vec<&str> = SAMPLES_CSV_HEADER.split(',').collect();
    if extended {
        header.extend(SAMPLES_CSV_EXTENDED_COLUMNS.split(','));
    }
    let rows = points.iter().enumerate().map(|(i, p)| {
        let o = &p.offsets;
        let x = &p.state;
        let sat = p.saturations;
        Row {
            index: i,
            offsets: [
                Plain(o[0]),
                Plain(o[1]),
                Plain(o[2].to_degrees()),
                Plain(o[3].to_degrees()),
                Plain(o[4].to_degrees()),
            ],
            state: [
                Plain(x[H]),
                Plain(x[V]),
                Plain(x[GAMMA].to_degrees()),
                Plain(x[THETA].to_degrees()),
                Plain(x[Q].to_degrees()),
            ],
            w2: Plain(p.w2),
            w2_dot: Plain(p.w2_dot),
            relative_rate_per_s: Plain(p.relative_rate(0.0)),
            violation: u8::from(p.violates()),
            cause: dominant_cause(&p.contributions).name(),
            saturations: [sat.eta, sat.alpha, sat.pitch, sat.delta].map(u8::from),
            inputs_converged: u8::from(p.inputs_converged),
            extended: p.extended.map_or(Vec::new(), |e| {
                vec![
                    Plain(e.estimates[0].to_degrees()),
                    Plain(e.estimates[1]),
                    Plain(e.estimates[2].to_degrees()),
                    Plain(e.w_i),
                    Plain(e.w_i_dot),
                ]
            }),
        }
    });
    crate::output::write_csv(path, &header, rows)
}
