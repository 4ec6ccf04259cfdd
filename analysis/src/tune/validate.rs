//! The validation of gains by simulation (flights of the validation set against the truth
//! plant) and the region comparison of the starting and tuned gains.

use crate::error::AnalysisError;
use crate::flight::{
    simulate, Flight, FlightSettings, IntegralLawDesign, LawChoice, LawDesign, Observer, PaperLaw,
    SimulationSettings, StepView, TrackingCriteria, Trajectory,
};
use crate::scenario::{builtin_case, Scenario};
use crate::tune::TunableLaw;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_design::{Gains, IntegralGains, LeverMode};
use waverider_model::{MassStatePlant, TruthVehicle, VehicleParams};

/// One row of the validation table: a scenario and case flown with a set of gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidationRow {
    /// Scenario.
    pub scenario: String,
    /// Case.
    pub case: String,
    /// Peak |q| inside the recovery window, deg/s.
    pub max_abs_q_window_deg_s: f64,
    /// Peak |q| after it, deg/s.
    pub max_abs_q_after_deg_s: f64,
    /// Smallest and largest α after the window, deg.
    pub alpha_range_after_deg: (f64, f64),
    /// Last time α was outside its limits, s (0 if never).
    pub alpha_recovery_s: f64,
    /// For a scenario with a reference step: time after the last step until |h − h₀| < 100 m
    /// and |M − M₀| < 0.01 first hold, s (NaN: never).
    pub step_settling_s: Option<f64>,
    /// Final altitude error, m, and Mach error.
    pub final_errors: (f64, f64),
    /// Fraction of steps with η, AoA, k_θ, δ saturated.
    pub saturation_fractions: [f64; 4],
    /// Fuel used, kg.
    pub fuel_kg: f64,
}

/// Default against tuned gains, side by side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// With the starting (default) gains.
    pub default: Vec<ValidationRow>,
    /// With the tuned gains.
    pub tuned: Vec<ValidationRow>,
    /// `verify region` at the tuning references, with both.
    pub region: Vec<RegionComparison>,
}

/// The region check (default box and sampling, nominal case, initial mass) at one reference,
/// with the starting and the tuned gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionComparison {
    /// Reference altitude, m.
    pub altitude_m: f64,
    /// Reference Mach number.
    pub mach: f64,
    /// Violation fraction with the starting gains.
    pub default_violation_fraction: f64,
    /// With the tuned gains.
    pub tuned_violation_fraction: f64,
    /// Level set with the starting gains.
    pub default_level_set_c: Option<f64>,
    /// With the tuned gains.
    pub tuned_level_set_c: Option<f64>,
}

/// [`RegionComparison`] at every distinct reference of `scenarios`.
pub fn region_comparison(
    params: &VehicleParams,
    start: &Gains,
    tuned: &Gains,
    scenarios: &[String],
) -> Result<Vec<RegionComparison>, AnalysisError> {
    let scenarios = scenarios
        .iter()
        .map(|name| Scenario::load(name, params))
        .collect::<Result<Vec<_>, _>>()?;
    region_comparison_of(params, start, tuned, &scenarios)
}

/// [`RegionComparison`] at every distinct reference of `scenarios` (values).
pub fn region_comparison_of(
    params: &VehicleParams,
    start: &Gains,
    tuned: &Gains,
    scenarios: &[Scenario],
) -> Result<Vec<RegionComparison>, AnalysisError> {
    region_comparison_of_tunable(
        params,
        &PaperLaw::new(*start),
        &PaperLaw::new(*tuned),
        scenarios,
    )
}

/// The law of a tuning's gains: the paper's with `gains`, or the integral law with
/// `integral` on top (the paper's lever l_e(V₀)).
pub fn law_of(gains: &Gains, integral: Option<&IntegralGains>) -> LawChoice {
    match integral {
        None => LawChoice::Paper(PaperLaw::new(*gains)),
        Some(ig) => LawChoice::Integral(IntegralLawDesign {
            gains: *gains,
            integral: *ig,
            lever_mode: LeverMode::Reference,
        }),
    }
}

/// [`RegionComparison`] of two laws at every distinct reference of `scenarios`: the
/// paper's W₂, or the integral law's W_I over the box extended by its estimates
/// (`docs/integral-law.md` §9b).
pub fn region_comparison_of_laws(
    params: &VehicleParams,
    start: &LawChoice,
    tuned: &LawChoice,
    scenarios: &[Scenario],
) -> Result<Vec<RegionComparison>, AnalysisError> {
    match (start, tuned) {
        (LawChoice::Paper(s), LawChoice::Paper(t)) => {
            region_comparison_of_tunable(params, s, t, scenarios)
        }
        (LawChoice::Integral(s), LawChoice::Integral(t)) => {
            region_comparison_of_tunable(params, s, t, scenarios)
        }
        _ => Err(AnalysisError::refused(
            "region comparison",
            "the starting and the tuned law must be the same law",
        )),
    }
}

/// [`RegionComparison`] of a law's starting and tuned parameters at every distinct
/// reference of `scenarios`, by the law's own region check ([`TunableLaw::region_check`]);
/// empty for a law without one.
pub fn region_comparison_of_tunable<L: TunableLaw<N>, const N: usize>(
    params: &VehicleParams,
    start: &L,
    tuned: &L,
    scenarios: &[Scenario],
) -> Result<Vec<RegionComparison>, AnalysisError> {
    let mut refs: Vec<(f64, f64)> = Vec::new();
    for sc in scenarios {
        for r in &sc.references {
            if !refs.contains(&(r.altitude_m, r.mach)) {
                refs.push((r.altitude_m, r.mach));
            }
        }
    }
    let mut out = Vec::new();
    for (h, mach) in refs {
        let d = start.region_check(params, h, mach)?;
        let t = tuned.region_check(params, h, mach)?;
        if let (Some(d), Some(t)) = (d, t) {
            out.push(RegionComparison {
                altitude_m: h,
                mach,
                default_violation_fraction: d.violation_fraction,
                tuned_violation_fraction: t.violation_fraction,
                default_level_set_c: d.level_set_c,
                tuned_level_set_c: t.level_set_c,
            });
        }
    }
    Ok(out)
}

pub(super) struct Watch {
    window_s: f64,
    limits: (f64, f64),
    q_window: f64,
    q_after: f64,
    alpha: (f64, f64),
    recovery: f64,
    last_switch: f64,
    settled_since: Option<f64>,
}

impl Observer for Watch {
    fn step(&mut self, v: &StepView<'_>) {
        let q = v.state[4].to_degrees().abs();
        let a = v.alpha_rad().to_degrees();
        if v.t_s < self.window_s {
            self.q_window = self.q_window.max(q);
        } else {
            self.q_after = self.q_after.max(q);
            self.alpha = (self.alpha.0.min(a), self.alpha.1.max(a));
        }
        if a < self.limits.0 || a > self.limits.1 {
            self.recovery = v.t_s;
        }
        if v.segment_steps.0 == v.k && v.k > 0 {
            self.last_switch = v.t_s;
            self.settled_since = None;
        }
        let within = (v.state[0] - v.reference.altitude_m).abs() < 100.0
            && (v.mach() - v.reference.mach).abs() < 0.01;
        if within && v.t_s > self.last_switch {
            self.settled_since.get_or_insert(v.t_s);
        }
    }
}

/// Flies `scenarios` × `cases` on the truth model with `gains` and measures what the tuner
/// is about (peaks inside and after the window, AoA range and recovery, step settling, final
/// errors, saturations, fuel).
pub fn validate_gains(
    params: &VehicleParams,
    gains: &Gains,
    scenarios: &[&str],
    cases: &[&str],
    window_s: f64,
) -> Result<Vec<ValidationRow>, AnalysisError> {
    let truth = TruthVehicle::new(params, params.mass.initial_kg)?;
    let set = ValidationSet {
        scenarios,
        cases,
        window_s,
    };
    validate_gains_on(params, &truth, gains, &set)
}

/// The flights of a validation: every scenario × case, with the recovery window.
#[derive(Debug, Clone, Copy)]
pub struct ValidationSet<'a> {
    /// Scenarios (embedded names or files).
    pub scenarios: &'a [&'a str],
    /// Model-error cases of the controller's model (built-in names or the scenario's own).
    pub cases: &'a [&'a str],
    /// Recovery window from the start of each flight, s.
    pub window_s: f64,
}

/// [`validate_gains`] against `plant` (any [`MassStatePlant`], at each scenario's start
/// mass).
pub fn validate_gains_on<P: MassStatePlant>(
    params: &VehicleParams,
    plant: &P,
    gains: &Gains,
    set: &ValidationSet<'_>,
) -> Result<Vec<ValidationRow>, AnalysisError> {
    validate_law_on(params, plant, &LawChoice::Paper(PaperLaw::new(*gains)), set)
}

/// [`validate_gains_on`] for any law ([`LawDesign`]).
pub fn validate_law_on<P: MassStatePlant, L: LawDesign>(
    params: &VehicleParams,
    plant: &P,
    law: &L,
    set: &ValidationSet<'_>,
) -> Result<Vec<ValidationRow>, AnalysisError> {
    let ValidationSet {
        scenarios,
        cases,
        window_s,
    } = *set;
    let mut jobs = Vec::new();
    for s in scenarios {
        for c in cases {
            jobs.push((s.to_string(), c.to_string()));
        }
    }
    jobs.par_iter()
        .map(|(name, case_name)| {
            let sc = Scenario::load(name, params)?;
            let case = match builtin_case(case_name) {
                Some(c) => c,
                None => sc.case(case_name)?,
            };
            let plant = plant.at_mass(sc.start.mass_kg)?;
            let law = law.build(params, &sc, &case)?;
            let settings = SimulationSettings {
                flight: FlightSettings::default(),
                sample_s: None,
                record: false,
                criteria: TrackingCriteria::default(),
            };
            let l = &params.limits;
            let mut watch = Watch {
                window_s,
                limits: (l.alpha_min_deg, l.alpha_max_deg),
                q_window: 0.0,
                q_after: 0.0,
                alpha: (f64::INFINITY, f64::NEG_INFINITY),
                recovery: 0.0,
                last_switch: 0.0,
                settled_since: None,
            };
            let flight = Flight::new(&plant, law.clone(), &sc, settings.flight)?;
            flight.run(&mut watch)?;
            let sim = simulate(&plant, law, &sc, case_name, &settings, |_| {})?;
            let s = &sim.summary;
            let last = s.segments.last().expect("a segment");
            let sat = s.saturation_fractions;
            Ok(ValidationRow {
                scenario: name.clone(),
                case: case_name.clone(),
                max_abs_q_window_deg_s: watch.q_window,
                max_abs_q_after_deg_s: watch.q_after,
                alpha_range_after_deg: watch.alpha,
                alpha_recovery_s: watch.recovery,
                step_settling_s: (sc.references.len() > 1).then(|| {
                    watch
                        .settled_since
                        .map_or(f64::NAN, |t| t - watch.last_switch)
                }),
                final_errors: (last.final_altitude_error_m, last.final_mach_error),
                saturation_fractions: [sat.eta, sat.alpha, sat.pitch, sat.delta],
                fuel_kg: s.fuel_used_kg,
            })
        })
        .collect()
}

/// The scenarios a tuning's figures show, with the time shown (s): the launch's recovery
/// and the altitude step.
pub const FIGURE_SCENARIOS: [(&str, f64); 2] =
    [("unhealthy-launch", 10.0), ("altitude-step", 400.0)];

/// One scenario of a tuning's figures, flown whole (nominal case, sampled every 0.05 s) with
/// the starting and with the tuned law, on the plant of the tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FigureFlight {
    /// The scenario's name.
    pub scenario: String,
    /// The time a figure shows from the start, s.
    pub shown_s: f64,
    /// The flight with the starting law.
    pub start: Trajectory,
    /// The flight with the tuned law.
    pub tuned: Trajectory,
}

/// The flights of a tuning's figures ([`FIGURE_SCENARIOS`]): `start` and `tuned` — the law
/// that was tuned, with its starting and its tuned gains — flown against `plant` (at each
/// scenario's start mass), the controller's model `params`' design model, nominal case.
pub fn figure_flights_on<P: MassStatePlant, L: LawDesign>(
    params: &VehicleParams,
    plant: &P,
    start: &L,
    tuned: &L,
) -> Result<Vec<FigureFlight>, AnalysisError> {
    let settings = SimulationSettings {
        sample_s: Some(0.05),
        ..SimulationSettings::default()
    };
    let fly = |name: &str, law: &L| -> Result<Trajectory, AnalysisError> {
        let sc = Scenario::load(name, params)?;
        let case = sc.case("nominal")?;
        let plant = plant.at_mass(sc.start.mass_kg)?;
        let law = law.build(params, &sc, &case)?;
        Ok(simulate(&plant, law, &sc, "nominal", &settings, |_| {})?.trajectory)
    };
    FIGURE_SCENARIOS
        .par_iter()
        .map(|&(name, shown_s)| {
            let (start, tuned) = rayon::join(|| fly(name, start), || fly(name, tuned));
            Ok(FigureFlight {
                scenario: name.to_string(),
                shown_s,
                start: start?,
                tuned: tuned?,
            })
        })
        .collect()
}

/// A tuning and its validation ([`crate::tune::TuningProblem::tune_and_validate`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TunedAndValidated {
    /// The tuning.
    pub result: crate::tune::TuneResult,
    /// The validation flights and the region comparison, when the tuning has gains
    /// ([`crate::tune::TuneStatus::has_gains`]).
    pub validation: Option<Validation>,
    /// The flights of the tuning's figures ([`figure_flights_on`]), when the tuning has
    /// gains: the law tuned, on the plant tuned against (not in `tune.json`).
    #[serde(skip)]
    pub figure_flights: Vec<FigureFlight>,
    /// The tuned law as a complete gains file that selects it ([`TunableLaw::gains_file`]),
    /// when the tuning has gains (not in `tune.json`: [`TunedAndValidated::gains_file`]
    /// writes it with a header).
    #[serde(skip)]
    pub tuned_gains_file: Option<String>,
}

impl TunedAndValidated {
    /// The tuned gains as a gains file (TOML with a header naming `tool`, the iterations
    /// and the status), when the tuning has gains.
    pub fn gains_file(&self, tool: &str) -> Option<String> {
        let r = &self.result;
        let text = self.tuned_gains_file.as_ref()?;
        r.status.has_gains().then(|| {
            format!(
                "# Gains tuned by `{tool}` ({} iterations, status {}).\n{text}",
                r.iterations,
                r.status.name(),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use waverider_model::DesignVehicle;

    fn integral(k_h: f64) -> LawChoice {
        let gains = Gains {
            k_h,
            ..Gains::default()
        };
        law_of(&gains, Some(&IntegralGains::default()))
    }

    /// The figures of an integral-law tuning fly the integral law (its estimates recorded,
    /// its flight differs from the paper's law with the same gains) on the tuning's plant
    /// (the truth plant's flights differ from the design model's). The figure code flew
    /// the paper's law on a truth plant of its own before, whatever had been tuned.
    #[test]
    fn figure_flights_fly_the_law_tuned_on_the_plant_tuned_against() {
        let params = VehicleParams::default_vehicle();
        let truth = TruthVehicle::new(&params, params.mass.initial_kg).unwrap();
        let k_h = Gains::default().k_h;
        let (start, tuned) = (integral(k_h), integral(1.5 * k_h));
        let flights = figure_flights_on(&params, &truth, &start, &tuned).unwrap();
        assert_eq!(flights.len(), FIGURE_SCENARIOS.len());
        let paper = law_of(tuned.gains(), None);
        let paper_flights = figure_flights_on(&params, &truth, &paper, &paper).unwrap();
        let design = DesignVehicle::new(&params, params.mass.initial_kg).unwrap();
        let on_design = figure_flights_on(&params, &design, &start, &tuned).unwrap();
        for ((f, p), d) in flights.iter().zip(&paper_flights).zip(&on_design) {
            assert!(
                f.tuned.samples.iter().all(|s| s.has_estimates()),
                "{}",
                f.scenario
            );
            assert!(!p.tuned.samples.iter().any(|s| s.has_estimates()));
            assert_ne!(f.tuned, p.tuned, "{}: the paper's law flew", f.scenario);
            assert_ne!(
                f.tuned, f.start,
                "{}: the tuned gains were not used",
                f.scenario
            );
            assert_ne!(f.tuned, d.tuned, "{}: the plant was not used", f.scenario);
            // Sampled every 0.05 s over the whole scenario.
            let sc = Scenario::load(&f.scenario, &params).unwrap();
            let last = f.tuned.samples.last().unwrap().t_s;
            assert!((last - sc.duration_s).abs() < 0.051, "{last}");
        }
    }
}
