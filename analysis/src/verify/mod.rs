//! Verification of Lyapunov decrease: where the paper's certificate holds, where it fails
//! and why.
//!
//! * [`flight`]: along a flight (`waverider verify flight`): W₀, W₁, W₂ and their rates
//!   along the simulated plant, the controller's model and the feedback form, the
//!   decomposition of the rates into the terms of the proof, the intervals where a W
//!   increases with the term that causes it, the jumps at reference switches;
//! * [`region`]: over a box of states around a reference (`waverider verify region`):
//!   quasi-random samples of Ẇ₂ on the controller's model, refined, with the largest
//!   sublevel set of W₂ on which no increase was found (sampling evidence, not a proof).
//!
//! The causes an increase is attributed to ([`Cause`]) are the indefinite parts of Ẇ
//! ([`waverider_design::decomposition`]) and the differences between the flows.

pub mod certify;
pub mod flight;
pub mod flight_rate;
pub mod region;

pub use flight::{
    lyapunov_terms_csv_header, verify_flight, write_lyapunov_terms_csv, CheckedFunction,
    ExtendedVerification, FlightVerification, FunctionSummary, IncreaseInterval, IncreaseTolerance,
    Outcome, PerFunction, StateAt, VerifyFlightSettings,
};
pub use region::{
    region_slices, verify_region, write_samples_csv, AtmosphereModel, EstimateBox, ExtendedPoint,
    RegionBox, RegionCenter, RegionFlow, RegionOutcome, RegionPoint, RegionProblem, RegionResult,
    RegionSettings, RegionSlice, WorstEstimates,
};

use serde::{Deserialize, Serialize};
use waverider_design::{LyapunovDecomposition, LyapunovFunction, Term};

/// Ẇ of `f` split by cause (index in [`Cause::ALL`]) and its definite part (the sum of the
/// definite terms, ≤ 0): the terms of the decomposition, the reduction and model-error
/// differences of the flows, and the decomposition's residual as `unexplained`. The
/// contributions and the definite part add up to Ẇ along the flow of `model_error`'s minuend.
pub fn contributions(
    d: &LyapunovDecomposition,
    f: LyapunovFunction,
    reduction: f64,
    model_error: f64,
) -> ([f64; N_CAUSES], f64) {
    let mut c = [0.0; N_CAUSES];
    let mut definite = 0.0;
    for t in Term::ALL.iter().filter(|t| t.enters(f)) {
        match Cause::of_term(*t) {
            Some(cause) => c[cause as usize] += d.terms.get(*t),
            None => definite += d.terms.get(*t),
        }
    }
    c[Cause::Reduction as usize] = reduction;
    c[Cause::ModelError as usize] = model_error;
    c[Cause::Unexplained as usize] = d.residual(f);
    (c, definite)
}

/// The cause with the largest positive contribution; `unexplained` if none is positive.
pub fn dominant_cause(c: &[f64; N_CAUSES]) -> Cause {
    (0..N_CAUSES)
        .filter(|&i| c[i] > 0.0)
        .max_by(|&a, &b| c[a].total_cmp(&c[b]))
        .map_or(Cause::Unexplained, |i| Cause::ALL[i])
}

/// Why a Lyapunov function increases: the indefinite term of its rate that dominates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Cause {
    /// The throttle at a limit (32c): e ≠ −k_η X.
    EtaSaturation,
    /// The attitude command held by the AoA bound (32c).
    AlphaSaturation,
    /// k_θ(θ − θ_c) at ±q̄ in q_c (37).
    PitchSaturation,
    /// The elevator at a limit (40).
    DeltaSaturation,
    /// The heterogeneous atmosphere: the indefinite term of (23).
    Atmosphere,
    /// The law holds the previous step's inputs inside θ̇_c, q̇_c and η_bal; the inputs
    /// applied differ.
    InputHold,
    /// W₀ only: θ ≠ θ_c (the cross term that W₁'s backstepping cancels).
    AttitudeLag,
    /// W₁ only: q ≠ q_c (the cross term that W₂'s backstepping cancels).
    PitchRateLag,
    /// What the reduction to point D neglects: the controller's full model (11) against
    /// its feedback form (15).
    Reduction,
    /// The simulated plant against the controller's model (a model-error case, the truth
    /// model's extra physics, the fuel gauge's stale mass).
    ModelError,
    /// None of the above: the dual-number rate and the sum of the terms disagree. A bug or a
    /// new finding.
    Unexplained,
    /// W_I only (a law with estimates, `docs/integral-law.md` (I9)): W₂ moves with the
    /// estimates through θ_c and q_c, `(∂W₂/∂β̂)·β̂̇`; the estimates are held inside the Lie
    /// derivatives like the inputs (the estimates' input hold).
    EstimateHold,
    /// W_I only: the altitude integral of ḃ̂, `c_b (b̂ − b) a_h / T_I` (I9), indefinite,
    /// zero at h = h₀.
    AltitudeIntegral,
    /// W_I only: an update held by the anti-windup (I7) under a saturation, so that its
    /// share of the model error, `c_i (β_i − β̂_i) ∇W₂·B_i / c_i`, is not cancelled.
    AntiWindup,
    /// W_I only: an estimate stopped at its bound (I6); ≤ 0 when the plant's error is
    /// inside the bounds.
    Projection,
    /// W_I only: the forward-Euler step of the updates, `Σ c_i β̂̇_i² dt / 2 ≥ 0`.
    EstimateStep,
    /// W_I only: the plant's equivalent error β (I2) is not constant (the factor cases and
    /// the truth plant are in the class (I2) only to first order): `−Σ c_i (β̂_i − β_i) β̇_i`.
    ErrorDrift,
}

/// Number of [`Cause`]s.
pub const N_CAUSES: usize = 17;

impl Cause {
    /// Every cause, in a fixed order (also the colour order of the figures).
    pub const ALL: [Cause; N_CAUSES] = [
        Cause::EtaSaturation,
        Cause::AlphaSaturation,
        Cause::PitchSaturation,
        Cause::DeltaSaturation,
        Cause::Atmosphere,
        Cause::InputHold,
        Cause::AttitudeLag,
        Cause::PitchRateLag,
        Cause::Reduction,
        Cause::ModelError,
        Cause::Unexplained,
        Cause::EstimateHold,
        Cause::AltitudeIntegral,
        Cause::AntiWindup,
        Cause::Projection,
        Cause::EstimateStep,
        Cause::ErrorDrift,
    ];

    /// Kebab-case name, as in JSON and files.
    pub fn name(self) -> &'static str {
        match self {
            Cause::EtaSaturation => "eta-saturation",
            Cause::AlphaSaturation => "alpha-saturation",
            Cause::PitchSaturation => "pitch-saturation",
            Cause::DeltaSaturation => "delta-saturation",
            Cause::Atmosphere => "atmosphere",
            Cause::InputHold => "input-hold",
            Cause::AttitudeLag => "attitude-lag",
            Cause::PitchRateLag => "pitch-rate-lag",
            Cause::Reduction => "reduction",
            Cause::ModelError => "model-error",
            Cause::Unexplained => "unexplained",
            Cause::EstimateHold => "estimate-hold",
            Cause::AltitudeIntegral => "altitude-integral",
            Cause::AntiWindup => "anti-windup",
            Cause::Projection => "projection",
            Cause::EstimateStep => "estimate-step",
            Cause::ErrorDrift => "error-drift",
        }
    }

    /// The cause a term of the decomposition belongs to; `None` for the definite terms.
    pub fn of_term(t: Term) -> Option<Cause> {
        match t {
            Term::Atmosphere => Some(Cause::Atmosphere),
            Term::AlphaSaturation => Some(Cause::AlphaSaturation),
            Term::AttitudeLag => Some(Cause::AttitudeLag),
            Term::EtaSaturation => Some(Cause::EtaSaturation),
            Term::ThrottleHold | Term::PitchRateHold => Some(Cause::InputHold),
            Term::PitchSaturation => Some(Cause::PitchSaturation),
            Term::PitchRateLag => Some(Cause::PitchRateLag),
            Term::DeltaSaturation => Some(Cause::DeltaSaturation),
            Term::Phugoid
            | Term::FlightPathDamping
            | Term::Throttle
            | Term::Attitude
            | Term::PitchRate => None,
        }
    }
}
