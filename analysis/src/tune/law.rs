//! The capability a law needs to be tuned ([`TunableLaw`]): `N` named positive parameters
//! that lift to dual numbers, so that one flight on `DualSVec64<N>` gives every recorded
//! quantity with its exact derivative with respect to their logarithms. The paper's law
//! (ten variables) and the integral law (fourteen) implement it here; a user's law
//! implements it in its own crate (the gain-scheduled LQR of `waverider-lqr` does).

use crate::error::AnalysisError;
use crate::flight::{build_control_law, IntegralLawDesign, LawChoice, LawDesign, PaperLaw};
use crate::scenario::Scenario;
use crate::tune::{default_range, GainRange, TuneVariable, VARIABLES};
use num_dual::Dual;
use serde::{Deserialize, Serialize};
use waverider_design::{
    FlightLaw, GainScalar, Gains, GainsFile, IntegralGains, IntegralLaw, LawKind, LeverMode,
    WithGains,
};
use waverider_model::{ModelScaling, VehicleParams};

/// A region check at one reference, as the tuner's validation compares it for the starting
/// and the tuned law: the fraction of sampled states where the law's Lyapunov function
/// does not decrease, and the largest sublevel set the sampling found free of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegionCheck {
    /// Fraction of the samples where Ẇ ≥ 0.
    pub violation_fraction: f64,
    /// The largest level c with Ẇ < 0 at every sample of {W ≤ c} (None: no sample).
    pub level_set_c: Option<f64>,
}

/// A law the tuner can tune (`waverider tune`, [`crate::tune::LawTuningProblem`]): `N`
/// positive parameters with names and documented ranges, and the law of a tuning flight
/// built over any [`GainScalar`] from their values, so that the same code flies on `f64`
/// and on dual numbers. The decision variables are the parameters' natural logarithms.
///
/// A held parameter is passed as `None` and keeps the law's own value exactly; a free one
/// as `Some(value)` (seeded when `G` is a dual number).
pub trait TunableLaw<const N: usize>: LawDesign + Clone + Send + Sync {
    /// The law a tuning flight flies with `G`-valued parameters (`f64` or
    /// `DualSVec64<N>`; the bounds are the paper's law's, whose Lie derivatives nest duals).
    type Flown<G: GainScalar>: FlightLaw<Gain = G> + Clone
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>;

    /// The law's name (`--law`), for results and messages.
    fn law_name(&self) -> &'static str;

    /// The parameters' names, as a targets file's `[free.NAME]` keys, in the order of the
    /// dual-number directions.
    fn parameter_names(&self) -> [&'static str; N];

    /// The parameters' values (finite and positive: the tuner works on their logarithms).
    fn parameter_values(&self) -> [f64; N];

    /// The documented default range of the parameter `name` (the range a targets file that
    /// frees every parameter uses).
    fn default_range(&self, name: &str) -> Option<GainRange>;

    /// The law of one tuning flight: `scenario` on `params`' design model scaled by `case`
    /// (as [`LawDesign::build`]), with the free parameters at `values`.
    fn flight_law<G: GainScalar>(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
        values: &[Option<G>; N],
    ) -> Result<Self::Flown<G>, AnalysisError>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>;

    /// The same law with the free parameters at `values` (the tuned law).
    fn with_values(&self, values: &[Option<f64>; N]) -> Self;

    /// The law as a complete gains file that selects it (TOML): what `tune --write`
    /// writes for the tuned law.
    fn gains_file(&self) -> String;

    /// The region check the validation compares, at the reference (h₀ m, Mach), initial
    /// mass, nominal case; `None` for a law without one.
    fn region_check(
        &self,
        _params: &VehicleParams,
        _altitude_m: f64,
        _mach: f64,
    ) -> Result<Option<RegionCheck>, AnalysisError> {
        Ok(None)
    }
}

/// The paper's gains at `values` (the first ten of [`TuneVariable::ALL`]) over `base`: a
/// free ratio c_θ / c_q moves c_q = c_θ / ratio (c_θ held).
fn paper_gains_at<G: GainScalar>(base: &Gains, values: &[Option<G>]) -> Gains<G> {
    let mut g = base.map(|name, v| value_at(values, name, v));
    if let Some(ratio) = values[TuneVariable::CThetaOverCQ.index()] {
        g.c_q = G::from(base.c_theta) / ratio;
    }
    g
}

/// The integral law's gains at `values` (directions 10–13 of [`TuneVariable::ALL`]).
fn integral_gains_at<G: GainScalar>(
    base: &IntegralGains,
    values: &[Option<G>],
) -> IntegralGains<G> {
    base.map(|name, v| value_at(values, name, v))
}

/// The gain `name` (held value `v`) at `values`, indexed as [`VARIABLES`]: the given value
/// when the variable is free, else `v` (a gain that is no variable is always held).
fn value_at<G: GainScalar>(values: &[Option<G>], name: &str, v: f64) -> G {
    VARIABLES
        .iter()
        .position(|n| *n == name)
        .and_then(|i| values.get(i).copied().flatten())
        .unwrap_or_else(|| G::from(v))
}

fn paper_values(gains: &Gains) -> [f64; 10] {
    std::array::from_fn(|i| TuneVariable::PAPER[i].value(gains))
}

fn builtin_region_check(
    params: &VehicleParams,
    law: &LawChoice,
    altitude_m: f64,
    mach: f64,
) -> Result<Option<RegionCheck>, AnalysisError> {
    use crate::verify::{verify_region, RegionProblem};
    let point = crate::OperatingPoint::new(params, altitude_m, mach, None);
    let (r, _) = verify_region(params, &RegionProblem::for_law(point, law))?;
    Ok(Some(RegionCheck {
        violation_fraction: r.violation_fraction,
        level_set_c: r.level_set_c,
    }))
}

/// The paper's law: the ten variables of [`TuneVariable::PAPER`]; its tuning flights fly
/// the paper's lever l_e(V₀) (whatever `lever_mode`).
impl TunableLaw<10> for PaperLaw {
    type Flown<G: GainScalar>
        = waverider_design::ControlLaw<G>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>;

    fn law_name(&self) -> &'static str {
        LawKind::Paper.name()
    }

    fn parameter_names(&self) -> [&'static str; 10] {
        std::array::from_fn(|i| VARIABLES[i])
    }

    fn parameter_values(&self) -> [f64; 10] {
        paper_values(&self.gains)
    }

    fn default_range(&self, name: &str) -> Option<GainRange> {
        TuneVariable::from_name(name)
            .filter(|v| !v.of_integral_law())
            .and_then(|v| default_range(v.name()))
    }

    fn flight_law<G: GainScalar>(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
        values: &[Option<G>; 10],
    ) -> Result<waverider_design::ControlLaw<G>, AnalysisError>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        let gains = paper_gains_at(&self.gains, values);
        build_control_law(params, scenario, case, gains, LeverMode::Reference)
    }

    fn with_values(&self, values: &[Option<f64>; 10]) -> PaperLaw {
        PaperLaw {
            gains: paper_gains_at(&self.gains, values),
            ..*self
        }
    }

    fn gains_file(&self) -> String {
        self.gains.to_toml_string()
    }

    fn region_check(
        &self,
        params: &VehicleParams,
        altitude_m: f64,
        mach: f64,
    ) -> Result<Option<RegionCheck>, AnalysisError> {
        builtin_region_check(params, &LawChoice::Paper(*self), altitude_m, mach)
    }
}

/// The integral law: the paper's ten variables and its own four gains (T_I, c_b, c_d, c_r).
impl TunableLaw<14> for IntegralLawDesign {
    type Flown<G: GainScalar>
        = IntegralLaw<G>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>;

    fn law_name(&self) -> &'static str {
        LawKind::Integral.name()
    }

    fn parameter_names(&self) -> [&'static str; 14] {
        VARIABLES
    }

    fn parameter_values(&self) -> [f64; 14] {
        std::array::from_fn(|i| TuneVariable::ALL[i].value_in(&self.gains, Some(&self.integral)))
    }

    fn default_range(&self, name: &str) -> Option<GainRange> {
        default_range(name)
    }

    fn flight_law<G: GainScalar>(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
        values: &[Option<G>; 14],
    ) -> Result<IntegralLaw<G>, AnalysisError>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        let gains = paper_gains_at(&self.gains, values);
        let paper = build_control_law(params, scenario, case, gains, LeverMode::Reference)?;
        Ok(IntegralLaw::new(
            paper,
            integral_gains_at(&self.integral, values),
        )?)
    }

    fn with_values(&self, values: &[Option<f64>; 14]) -> IntegralLawDesign {
        IntegralLawDesign {
            gains: paper_gains_at(&self.gains, values),
            integral: integral_gains_at(&self.integral, values),
            ..*self
        }
    }

    fn gains_file(&self) -> String {
        GainsFile {
            law: LawKind::Integral,
            gains: self.gains,
            integral: self.integral,
        }
        .to_toml_string()
    }

    fn region_check(
        &self,
        params: &VehicleParams,
        altitude_m: f64,
        mach: f64,
    ) -> Result<Option<RegionCheck>, AnalysisError> {
        builtin_region_check(params, &LawChoice::Integral(*self), altitude_m, mach)
    }
}
