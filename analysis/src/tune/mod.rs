//! Gain tuning by sequential convex programming under the AoA and pitch-rate limits
//! (`waverider tune`).
//!
//! **Variables.** The natural logarithms of the free parameters of the law tuned — any law
//! with the capability [`TunableLaw`]; for the paper's law [`VARIABLES`]: the saturation
//! levels and slopes of the guidance, the pitch-loop gains and the ratio c_θ/c_q, which sets
//! c_q = c_θ / ratio; for the integral law also its four gains; for the LQR of
//! `waverider-lqr` its weights): they span decades. Which are free, their bounds, preferred values and
//! regularisation weights come from a targets file ([`Targets`]); every variable has a
//! documented default range ([`default_range`]).
//!
//! **Flights.** The tuning set is every stress scenario (default: the unhealthy launch and the
//! altitude step) × model-error case (default: nominal and the paper's two) × mass (default:
//! full and near-dry), flown against the truth model. One flight on `DualSVec64<N>` gains
//! gives every recorded quantity with its exact derivative with respect to the N log-gains
//! (forward mode through the whole flight; the fuel-gauge refresh hands the controller the
//! mass's value only, see `Flight`).
//!
//! **Subproblem.** At the current gains x, with residuals r (tracking errors every second,
//! h − h₀ per 100 m and M − M₀ per 0.01, each flight weighted by one over the square root of
//! its count; the pitch-rate excess over the limit inside the recovery window per 1°/s; all
//! scaled so that the starting gains' objective is ½) and
//! constraints g ≤ 0 after the window (α − (α_max − margin), (α_min + margin) − α,
//! |q| − (q_max − margin), in degrees), the QP in the step d and slacks s ≥ 0 is
//!
//! ```text
//! min ½ ‖r + J d‖² + ½ Σ wᵢ (xᵢ + dᵢ − ln pᵢ)² + μ Σ s
//! s.t. g_j + ∇g_j·d ≤ s_j,   ln minᵢ ≤ xᵢ + dᵢ ≤ ln maxᵢ,   |dᵢ| ≤ Δ
//! ```
//!
//! (Gauss–Newton; elastic constraints with μ = [`SLACK_COST`] per degree so that the QP is
//! always feasible, the slacks saying what cannot be met). The constraint rows are the
//! near-active ones of the last flights: per flight and family the local maxima of g over
//! time with g > −1° (AoA) or −2°/s (q), the [`ROWS_PER_FAMILY`] largest.
//!
//! **Acceptance.** The step is accepted when it lowers the merit function evaluated by
//! simulation, φ = objective + μ Σ (worst violation per flight and family), not by the linear
//! model; the trust radius Δ grows when the actual reduction is at least ¾ of the predicted
//! one, shrinks when it is below ¼, and is quartered on a rejected step. The iteration stops
//! when the step is below 1e-3 in every log-gain and the active set is unchanged, when Δ falls
//! below 1e-3, or at the iteration limit.

/// Scenarios of the default-versus-tuned validation table (`tune`, `report`).
pub const VALIDATION_SCENARIOS: [&str; 3] = ["unhealthy-launch", "altitude-step", "paper-cruise"];
/// Model-error cases of the validation table.
pub const VALIDATION_CASES: [&str; 3] = ["nominal", "paper-low-torque", "paper-high-torque"];

mod flights;
mod law;
pub mod qp;
mod run;
mod subproblem;
mod validate;

pub use law::{RegionCheck, TunableLaw};
pub use run::{tune, LawTuningProblem, TuningProblem};
pub use validate::{
    figure_flights_on, law_of, region_comparison, region_comparison_of, region_comparison_of_laws,
    validate_gains, validate_gains_on, validate_law_on, FigureFlight, RegionComparison,
    TunedAndValidated, Validation, ValidationRow, ValidationSet, FIGURE_SCENARIOS,
};

use crate::error::AnalysisError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use waverider_design::{Gains, IntegralGains, LawKind};

/// A tunable variable: a gain of the paper's law, the ratio c_θ / c_q (c_θ held, so that the
/// ratio moves c_q), or (tuning the integral law) one of the integral law's gains
/// (`docs/integral-law.md` §7). The decision variable is its natural logarithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TuneVariable {
    /// k_h of ψ'(h − h₀) = sat(k_h (h − h₀), ±h̄) (32a), 1/m.
    KH,
    /// h̄, the altitude saturation of ψ' (32a).
    HBar,
    /// k_γ of the guidance (32a).
    KGamma,
    /// k_η of the throttle law (32b).
    KEta,
    /// k_e of ψ_e'(ΔE) = sat(k_e ΔE, ±Ē) (32b).
    KE,
    /// Ē, the energy saturation of ψ_e' (32b).
    EBar,
    /// k_θ of the attitude loop (37), 1/s.
    #[serde(rename = "k_theta_per_s")]
    KThetaPerS,
    /// q̄, the saturation of k_θ (θ − θ_c) in q_c (37), deg/s.
    #[serde(rename = "q_bar_deg_s")]
    QBarDegS,
    /// k_q of the pitch-rate loop (40), 1/s.
    #[serde(rename = "k_q_per_s")]
    KQPerS,
    /// c_θ / c_q, the weights of W₁ (35) and W₂ (38).
    #[serde(rename = "c_theta_over_c_q")]
    CThetaOverCQ,
    /// The integral law: T_I, the integral time of the altitude term in ḃ̂ (I5), s.
    #[serde(rename = "t_integral_s")]
    TIntegralS,
    /// The integral law: c_b, the weight of b̃² in W_I (I4).
    #[serde(rename = "c_attitude")]
    CAttitude,
    /// The integral law: c_d, the weight of d̃² in W_I, s.
    #[serde(rename = "c_specific_force_s")]
    CSpecificForceS,
    /// The integral law: c_r, the weight of r̃² in W_I, s².
    #[serde(rename = "c_pitch_s2")]
    CPitchS2,
}

impl TuneVariable {
    /// Every variable, in the order of the dual-number directions.
    pub const ALL: [TuneVariable; 14] = [
        TuneVariable::KH,
        TuneVariable::HBar,
        TuneVariable::KGamma,
        TuneVariable::KEta,
        TuneVariable::KE,
        TuneVariable::EBar,
        TuneVariable::KThetaPerS,
        TuneVariable::QBarDegS,
        TuneVariable::KQPerS,
        TuneVariable::CThetaOverCQ,
        TuneVariable::TIntegralS,
        TuneVariable::CAttitude,
        TuneVariable::CSpecificForceS,
        TuneVariable::CPitchS2,
    ];

    /// The variables of the paper's law (the first ten of [`TuneVariable::ALL`]).
    pub const PAPER: [TuneVariable; 10] = {
        let mut v = [TuneVariable::KH; 10];
        let mut i = 0;
        while i < v.len() {
            v[i] = TuneVariable::ALL[i];
            i += 1;
        }
        v
    };

    /// A gain of the integral law (`[integral]` of a gains file), not of the paper's.
    pub fn of_integral_law(self) -> bool {
        self.index() >= TuneVariable::PAPER.len()
    }

    /// The name in targets files and results (the gains file's key, or `c_theta_over_c_q`).
    pub fn name(self) -> &'static str {
        VARIABLES[self.index()]
    }

    /// The index of its dual-number direction.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The variable named `name`, if there is one.
    pub fn from_name(name: &str) -> Option<TuneVariable> {
        VARIABLES
            .iter()
            .position(|v| *v == name)
            .map(|i| TuneVariable::ALL[i])
    }

    /// Its value in `gains` (NaN for a gain of the integral law: see
    /// [`TuneVariable::value_in`]).
    pub fn value(self, gains: &Gains) -> f64 {
        variable_value(gains, self.name())
    }

    /// Its value in the paper's `gains` and the integral law's `integral` (NaN for a gain of
    /// the integral law when `integral` is `None`).
    pub fn value_in(self, gains: &Gains, integral: Option<&IntegralGains>) -> f64 {
        if self.of_integral_law() {
            let mut out = f64::NAN;
            if let Some(ig) = integral {
                ig.map(|n, v| {
                    if n == self.name() {
                        out = v;
                    }
                });
            }
            out
        } else {
            self.value(gains)
        }
    }
}

/// The names of the decision variables ([`TuneVariable::ALL`]), in the order of the
/// dual-number directions: the paper's ten, then the integral law's four.
pub const VARIABLES: [&str; 14] = [
    "k_h",
    "h_bar",
    "k_gamma",
    "k_eta",
    "k_e",
    "e_bar",
    "k_theta_per_s",
    "q_bar_deg_s",
    "k_q_per_s",
    "c_theta_over_c_q",
    "t_integral_s",
    "c_attitude",
    "c_specific_force_s",
    "c_pitch_s2",
];

/// Constraint rows kept per flight and family.
pub const ROWS_PER_FAMILY: usize = 8;
/// Cost of one degree (or °/s) of constraint violation, in objective units.
pub const SLACK_COST: f64 = 10.0;

/// A variable's bounds, preferred value and regularisation weight (in (ln)²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainRange {
    /// Lower bound (> 0).
    pub min: f64,
    /// Upper bound (> min).
    pub max: f64,
    /// Preferred value (default: the default gain).
    #[serde(default)]
    pub preferred: Option<f64>,
    /// Weight of ½ (ln x − ln preferred)² (default 0.1: against the starting gains'
    /// objective ½, a factor e on a gain must buy 10 % of it).
    #[serde(default = "default_weight")]
    pub weight: f64,
}

fn default_weight() -> f64 {
    0.1
}

/// The documented default range of a variable: a decade or more around the default gain.
/// The integral law's: T_I from 5 s (the Routh bound of its altitude loop is 3.7 s at
/// 24 km, Mach 5, `docs/integral-law.md` §7) to 300 s, the weights a decade either way.
pub fn default_range(name: &str) -> Option<GainRange> {
    let (min, max) = match name {
        "k_h" => (1e-5, 1e-3),
        "h_bar" => (0.005, 0.2),
        "k_gamma" => (0.5, 8.0),
        "k_eta" => (0.2, 5.0),
        "k_e" => (2e-9, 2e-7),
        "e_bar" => (2e-4, 2e-2),
        "k_theta_per_s" => (0.2, 5.0),
        "q_bar_deg_s" => (1.0, 10.0),
        "k_q_per_s" => (1.0, 20.0),
        "c_theta_over_c_q" => (0.1, 10.0),
        "t_integral_s" => (5.0, 300.0),
        "c_attitude" => (1e4, 1e6),
        "c_specific_force_s" => (5.0, 500.0),
        "c_pitch_s2" => (100.0, 1e4),
        _ => return None,
    };
    Some(GainRange {
        min,
        max,
        preferred: None,
        weight: default_weight(),
    })
}

/// The targets file: which variables are free (`[free.NAME]` tables), with their ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Targets {
    /// Free variables by name; the others stay at the starting gains.
    pub free: BTreeMap<String, GainRange>,
}

impl Default for Targets {
    /// Every variable of the paper's law free on its default range.
    fn default() -> Self {
        Targets::for_law(LawKind::Paper)
    }
}

impl Targets {
    /// Every variable of the law `law` free on its default range: the paper's ten, and for
    /// the integral law also its four gains.
    pub fn for_law(law: LawKind) -> Targets {
        Targets {
            free: TuneVariable::ALL
                .iter()
                .filter(|v| law == LawKind::Integral || !v.of_integral_law())
                .map(|v| {
                    (
                        v.name().to_string(),
                        default_range(v.name()).expect("known"),
                    )
                })
                .collect(),
        }
    }

    /// [`Targets::validate`], and no gain of the integral law free unless the law tuned is
    /// the integral law.
    pub fn validate_for(&self, law: LawKind) -> Result<(), AnalysisError> {
        self.validate()?;
        if law == LawKind::Paper {
            if let Some(name) = self
                .free
                .keys()
                .find(|n| TuneVariable::from_name(n).is_some_and(TuneVariable::of_integral_law))
            {
                return Err(AnalysisError::invalid_text(
                    "targets: free gain",
                    name.as_str(),
                    "a gain of the integral law: tune the integral law (tune --law integral, or law = \"integral\" in the gains file)",
                ));
            }
        }
        Ok(())
    }

    /// Parses a targets file (unknown keys refused, ranges checked; the names are checked
    /// against the law tuned when the problem is made, [`Targets::validate_names`]).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Targets, AnalysisError> {
        let t: Targets = toml::from_str(text)
            .map_err(|e| AnalysisError::refused(format!("targets file {source}"), e.message()))?;
        t.validate_ranges()?;
        Ok(t)
    }

    /// Every parameter of `law` free on its default range ([`TunableLaw::default_range`];
    /// a parameter without one stays held).
    pub fn all_free<L: TunableLaw<N>, const N: usize>(law: &L) -> Targets {
        Targets {
            free: law
                .parameter_names()
                .iter()
                .filter_map(|n| law.default_range(n).map(|r| (n.to_string(), r)))
                .collect(),
        }
    }

    /// Reads and parses a targets file.
    pub fn from_file(path: &std::path::Path) -> Result<Targets, AnalysisError> {
        let text = crate::read_config(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Names of the paper's or the integral law's variables ([`VARIABLES`]), and
    /// [`Targets::validate_ranges`].
    pub fn validate(&self) -> Result<(), AnalysisError> {
        self.validate_names(&VARIABLES)
    }

    /// Every name among `known` (a law's [`TunableLaw::parameter_names`]), and
    /// [`Targets::validate_ranges`].
    pub fn validate_names(&self, known: &[&str]) -> Result<(), AnalysisError> {
        self.validate_ranges()?;
        if let Some(name) = self.free.keys().find(|n| !known.contains(&n.as_str())) {
            return Err(AnalysisError::invalid_text(
                "targets: free gain",
                name.as_str(),
                format!("unknown; known: {}", known.join(", ")),
            ));
        }
        Ok(())
    }

    /// At least one free variable; 0 < min < max, finite, preferred inside, weight ≥ 0.
    pub fn validate_ranges(&self) -> Result<(), AnalysisError> {
        if self.free.is_empty() {
            return Err(AnalysisError::InvalidInput {
                name: "targets: free variables".into(),
                value: 0.0,
                reason: "at least one variable must be free".into(),
            });
        }
        for (name, r) in &self.free {
            let bad = |what: &str, v: f64, why: &str| AnalysisError::InvalidInput {
                name: format!("targets: {name}.{what}"),
                value: v,
                reason: why.into(),
            };
            if !(r.min.is_finite() && r.min > 0.0) {
                return Err(bad("min", r.min, "must be finite and > 0"));
            }
            if !(r.max.is_finite() && r.max > r.min) {
                return Err(bad(
                    "max",
                    r.max,
                    &format!("must be finite and > min = {}", r.min),
                ));
            }
            if let Some(p) = r.preferred {
                if !(p >= r.min && p <= r.max) {
                    return Err(bad(
                        "preferred",
                        p,
                        &format!("must lie in [{}, {}]", r.min, r.max),
                    ));
                }
            }
            if !(r.weight.is_finite() && r.weight >= 0.0) {
                return Err(bad("weight", r.weight, "must be finite and ≥ 0"));
            }
        }
        Ok(())
    }
}

/// The value of variable `name` in `gains` (`c_theta_over_c_q` = c_θ / c_q).
pub fn variable_value(gains: &Gains, name: &str) -> f64 {
    match name {
        "c_theta_over_c_q" => gains.c_theta / gains.c_q,
        _ => {
            let mut out = f64::NAN;
            gains.map(|n, v| {
                if n == name {
                    out = v;
                }
            });
            out
        }
    }
}

/// The largest |α| limit a tuning accepts, deg: an angle of attack.
pub const MAX_ABS_ALPHA_LIMIT_DEG: f64 = 90.0;

/// The largest pitch-rate limit a tuning accepts, deg/s (the default vehicle's is 10).
pub const MAX_PITCH_RATE_LIMIT_DEG_S: f64 = 360.0;

/// The longest recovery window a tuning accepts, s: an hour, longer than any tuning flight.
pub const MAX_WINDOW_S: f64 = 3600.0;

/// Settings of a tuning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSettings {
    /// Lower AoA limit, deg (default: the vehicle's, −2).
    pub alpha_min_deg: f64,
    /// Upper AoA limit, deg (default: the vehicle's, 8).
    pub alpha_max_deg: f64,
    /// Pitch-rate limit, deg/s (default: the vehicle's, 10).
    pub q_max_deg_s: f64,
    /// Margin inside each limit, deg or deg/s (default 0.5).
    pub margin_deg: f64,
    /// Recovery window from the start of each flight, s (default 1).
    pub window_s: f64,
    /// Model-error cases of the tuning set.
    pub cases: Vec<String>,
    /// Start masses of the tuning set, kg (default: full and near-dry).
    pub masses_kg: Vec<f64>,
    /// Stress scenarios (embedded names or files).
    pub scenarios: Vec<String>,
    /// Iterations at most (default 12).
    pub max_iterations: usize,
    /// Initial trust radius in every log-gain (default 0.5).
    pub trust_radius: f64,
}

impl TuneSettings {
    /// The defaults for `params`: its limits, full and near-dry (dry + 10 % of the
    /// propellant) masses.
    pub fn for_vehicle(params: &waverider_model::VehicleParams) -> TuneSettings {
        let m = &params.mass;
        let l = &params.limits;
        TuneSettings {
            alpha_min_deg: l.alpha_min_deg,
            alpha_max_deg: l.alpha_max_deg,
            q_max_deg_s: l.pitch_rate_max_deg_s,
            margin_deg: 0.5,
            window_s: 1.0,
            cases: vec![
                "nominal".into(),
                "paper-low-torque".into(),
                "paper-high-torque".into(),
            ],
            masses_kg: vec![m.initial_kg, m.dry_kg + 0.1 * (m.initial_kg - m.dry_kg)],
            scenarios: vec!["unhealthy-launch".into(), "altitude-step".into()],
            max_iterations: 12,
            trust_radius: 0.5,
        }
    }

    /// Finite limits in order, a margin smaller than half of each range, a positive window
    /// and trust radius, at least one case, mass and scenario.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        for c in &self.cases {
            if crate::scenario::builtin_case(c).is_none() {
                return Err(AnalysisError::UnknownCase {
                    name: c.clone(),
                    known: VALIDATION_CASES.iter().map(|s| s.to_string()).collect(),
                });
            }
        }
        let bad = |name: &str, v: f64, why: String| AnalysisError::InvalidInput {
            name: name.into(),
            value: v,
            reason: why,
        };
        for (n, v) in [
            ("alpha_min_deg", self.alpha_min_deg),
            ("alpha_max_deg", self.alpha_max_deg),
            ("q_max_deg_s", self.q_max_deg_s),
            ("margin_deg", self.margin_deg),
            ("window_s", self.window_s),
            ("trust_radius", self.trust_radius),
        ] {
            if !v.is_finite() {
                return Err(bad(n, v, "must be finite".into()));
            }
        }
        for (n, v) in [
            ("alpha_min_deg", self.alpha_min_deg),
            ("alpha_max_deg", self.alpha_max_deg),
        ] {
            if v.abs() > MAX_ABS_ALPHA_LIMIT_DEG {
                return Err(bad(
                    n,
                    v,
                    format!("must be within ±{MAX_ABS_ALPHA_LIMIT_DEG} deg (an angle of attack)"),
                ));
            }
        }
        if !(self.q_max_deg_s > 0.0 && self.q_max_deg_s <= MAX_PITCH_RATE_LIMIT_DEG_S) {
            return Err(bad(
                "q_max_deg_s",
                self.q_max_deg_s,
                format!("must be in (0, {MAX_PITCH_RATE_LIMIT_DEG_S}] deg/s"),
            ));
        }
        if !(0.0..=MAX_WINDOW_S).contains(&self.window_s) {
            return Err(bad(
                "window_s",
                self.window_s,
                format!("must be in [0, {MAX_WINDOW_S}] s"),
            ));
        }
        if self.alpha_min_deg >= self.alpha_max_deg {
            return Err(bad(
                "alpha_min_deg",
                self.alpha_min_deg,
                format!("must be below alpha_max_deg = {}", self.alpha_max_deg),
            ));
        }
        if self.q_max_deg_s <= 0.0 {
            return Err(bad("q_max_deg_s", self.q_max_deg_s, "must be > 0".into()));
        }
        let range = self.alpha_max_deg - self.alpha_min_deg;
        if self.margin_deg < 0.0 || 2.0 * self.margin_deg >= range.min(2.0 * self.q_max_deg_s) {
            return Err(bad(
                "margin_deg",
                self.margin_deg,
                format!(
                    "must be ≥ 0 and leave room inside the limits (alpha_min_deg = {} … alpha_max_deg = {} deg, q_max_deg_s = {})",
                    self.alpha_min_deg, self.alpha_max_deg, self.q_max_deg_s
                ),
            ));
        }
        if self.window_s < 0.0 {
            return Err(bad("window_s", self.window_s, "must be ≥ 0".into()));
        }
        if self.trust_radius <= 0.0 {
            return Err(bad("trust_radius", self.trust_radius, "must be > 0".into()));
        }
        if self.max_iterations == 0 {
            return Err(bad("max_iterations", 0.0, "must be ≥ 1".into()));
        }
        for (n, len) in [
            ("cases", self.cases.len()),
            ("masses_kg", self.masses_kg.len()),
            ("scenarios", self.scenarios.len()),
        ] {
            if len == 0 {
                return Err(bad(n, 0.0, "the list is empty".into()));
            }
        }
        Ok(())
    }
}

/// A constraint family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// α ≤ α_max − margin.
    AlphaMax,
    /// α ≥ α_min + margin.
    AlphaMin,
    /// |q| ≤ q_max − margin.
    PitchRate,
}

impl Family {
    /// `alpha-max`, `alpha-min`, `pitch-rate`.
    pub fn name(self) -> &'static str {
        match self {
            Family::AlphaMax => "alpha-max",
            Family::AlphaMin => "alpha-min",
            Family::PitchRate => "pitch-rate",
        }
    }
}

/// A constraint row of the last QP with a positive multiplier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveConstraint {
    /// Which limit.
    pub family: Family,
    /// Scenario of the flight.
    pub scenario: String,
    /// Model-error case of the flight.
    pub case: String,
    /// Start mass of the flight, kg.
    pub mass_kg: f64,
    /// Time of the sample, s.
    pub t_s: f64,
    /// The quantity there at the gains the QP was built at (deg or deg/s).
    pub value: f64,
    /// The limit it is held to (with the margin).
    pub limit: f64,
    /// The QP's multiplier: objective cost of one more degree of the limit.
    pub multiplier: f64,
}

/// One iteration of the tuner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// 1, 2, …
    pub iteration: usize,
    /// Objective (simulated) at the start of the iteration.
    pub objective: f64,
    /// Merit (simulated) at the start.
    pub merit: f64,
    /// Worst constraint value over the tuning set at the start (deg or deg/s; ≤ 0: met).
    pub worst_violation: f64,
    /// Trust radius of the accepted QP (or of the last tried).
    pub trust_radius: f64,
    /// Status of the QP.
    pub qp_status: qp::QpStatus,
    /// Constraint rows of the QP.
    pub rows: usize,
    /// Trial steps rejected by simulation before one was accepted (or the radius collapsed).
    pub rejected: usize,
    /// Largest |step| in a log-gain.
    pub step: f64,
    /// Predicted merit reduction of the accepted step, and the simulated one.
    pub predicted_reduction: f64,
    /// Simulated merit reduction.
    pub actual_reduction: f64,
}

/// How the tuner ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum TuneStatus {
    /// Step and active set settled; every constraint met.
    Converged,
    /// The iteration limit was reached; the gains are the best found.
    IterationLimit,
    /// The trust radius collapsed before convergence (no descent step found).
    Stalled,
    /// A constraint cannot be met.
    Infeasible {
        /// The family.
        family: Family,
        /// Where.
        condition: String,
    },
    /// Clarabel could not solve a subproblem.
    QpFailed {
        /// Its status.
        status: qp::QpStatus,
    },
}

impl TuneStatus {
    /// The status's name, as in JSON (`kind`) and tables: `converged`, `iteration-limit`,
    /// `stalled`, `infeasible`, `qp-failed`.
    pub fn name(&self) -> &'static str {
        match self {
            TuneStatus::Converged => "converged",
            TuneStatus::IterationLimit => "iteration-limit",
            TuneStatus::Stalled => "stalled",
            TuneStatus::Infeasible { .. } => "infeasible",
            TuneStatus::QpFailed { .. } => "qp-failed",
        }
    }

    /// The tuning produced gains worth validating and writing: every status but an
    /// infeasible problem and a failed QP.
    pub fn has_gains(&self) -> bool {
        !matches!(
            self,
            TuneStatus::Infeasible { .. } | TuneStatus::QpFailed { .. }
        )
    }
}

/// Peaks of one flight: at the starting gains, predicted (linearised) at the tuned gains, and
/// simulated there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictedPeaks {
    /// Scenario, case, mass.
    pub scenario: String,
    /// Case.
    pub case: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Largest α − (α_max − margin) after the window at the starting gains, deg.
    pub start_alpha_max: f64,
    /// The same, predicted at the tuned gains by the last linearisation.
    pub predicted_alpha_max: f64,
    /// The same, simulated at the tuned gains.
    pub simulated_alpha_max: f64,
    /// Largest |q| − (q_max − margin) after the window, deg/s, at the starting gains.
    pub start_pitch_rate: f64,
    /// Predicted.
    pub predicted_pitch_rate: f64,
    /// Simulated.
    pub simulated_pitch_rate: f64,
}

fn paper_law_name() -> String {
    LawKind::Paper.name().to_string()
}

/// The result of a tuning run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TuneResult {
    /// How it ended.
    pub status: TuneStatus,
    /// The law tuned (`paper`, `integral`, or a user's law's name).
    #[serde(default = "paper_law_name")]
    pub law: String,
    /// Iterations run.
    pub iterations: usize,
    /// The paper's tuned gains, when the law tuned is the paper's or the integral law (a
    /// complete gains file); another law's are its `variables`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gains: Option<Gains>,
    /// The paper's starting gains (the paper's law and the integral law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_gains: Option<Gains>,
    /// Tuning the integral law: its tuned gains (`None`: the paper's law was tuned).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral_gains: Option<IntegralGains>,
    /// Tuning the integral law: its starting gains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_integral_gains: Option<IntegralGains>,
    /// The free variables with their start and tuned values.
    pub variables: Vec<(String, f64, f64)>,
    /// The active constraints of the last QP.
    pub active_constraints: Vec<ActiveConstraint>,
    /// Peaks predicted by the last linearisation against simulation.
    pub predicted: Vec<PredictedPeaks>,
    /// The iteration history.
    pub history: Vec<Iteration>,
    /// The settings used.
    pub settings: TuneSettings,
}

#[cfg(test)]
mod variable_tests {
    use super::*;

    #[test]
    fn the_variables_are_the_gains_file_keys_and_serialise_by_name() {
        // Each variable but the ratio is a key of the gains file (GAIN_NAMES), in the
        // order of VARIABLES; serde writes the same name; from_name inverts name.
        for v in TuneVariable::ALL {
            let name = v.name();
            assert_eq!(TuneVariable::from_name(name), Some(v));
            assert_eq!(serde_json::to_value(v).unwrap(), name);
            if v.of_integral_law() {
                assert!(
                    waverider_design::INTEGRAL_GAIN_NAMES.contains(&name),
                    "{name}"
                );
            } else if v != TuneVariable::CThetaOverCQ {
                assert!(waverider_design::GAIN_NAMES.contains(&name), "{name}");
            }
        }
        assert_eq!(TuneVariable::PAPER, TuneVariable::ALL[..10]);
        let ig = IntegralGains::default();
        assert_eq!(
            TuneVariable::TIntegralS.value_in(&Gains::default(), Some(&ig)),
            ig.t_integral_s
        );
        assert!(TuneVariable::TIntegralS.value(&Gains::default()).is_nan());
        let g = Gains::default();
        assert_eq!(TuneVariable::CThetaOverCQ.value(&g), g.c_theta / g.c_q);
        assert_eq!(TuneVariable::KH.value(&g), g.k_h);
        assert_eq!(TuneVariable::from_name("k_zeta"), None);
    }

    #[test]
    fn status_names_are_the_json_kinds() {
        // The table's name and serde's `kind` tag are written separately: they must agree.
        for s in [
            TuneStatus::Converged,
            TuneStatus::IterationLimit,
            TuneStatus::Stalled,
            TuneStatus::Infeasible {
                family: Family::AlphaMax,
                condition: String::new(),
            },
            TuneStatus::QpFailed {
                status: qp::QpStatus::NumericalFailure,
            },
        ] {
            assert_eq!(serde_json::to_value(&s).unwrap()["kind"], s.name());
        }
    }
}
