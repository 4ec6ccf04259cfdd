//! The SCP iteration of the tuner (see the module documentation of [`crate::tune`]).

use super::flights::*;
use super::subproblem::*;
use super::validate::{
    figure_flights_on, region_comparison_of_tunable, validate_law_on, TunedAndValidated,
    Validation, ValidationSet,
};
use crate::error::AnalysisError;
use crate::flight::{IntegralLawDesign, LawChoice, PaperLaw};
use crate::scenario::Scenario;
use crate::tune::qp::QpStatus;
use crate::tune::{
    ActiveConstraint, Family, Iteration, PredictedPeaks, Targets, TunableLaw, TuneResult,
    TuneSettings, TuneStatus,
};
use waverider_design::{Gains, IntegralGains, LawKind, LeverMode};
use waverider_model::{MassStatePlant, TrimSettings, TruthVehicle, VehicleParams};

/// Tunes the gains starting from `start` on the tuning set of `settings`, flown against the
/// built-in truth vehicle of `params` ([`TuningProblem`] for another plant).
pub fn tune(
    params: &VehicleParams,
    start: &Gains,
    targets: &Targets,
    settings: &TuneSettings,
    progress: impl FnMut(&Iteration),
) -> Result<TuneResult, AnalysisError> {
    let plant = TruthVehicle::new(params, params.mass.initial_kg)?;
    TuningProblem::new(params, &plant, *start, targets.clone(), settings.clone())?.tune(progress)
}

/// A tuning problem: the paper's gains from `start`, tuned by sequential convex programming
/// against `plant` (any [`MassStatePlant`], evaluated at each tuning flight's mass) on the
/// tuning set (`scenarios` × `settings.cases` × `settings.masses_kg`) and under the limits of
/// `settings`, with the free variables and ranges of `targets`. The controller is the
/// paper's law on `params`' design model scaled by each flight's case, or the integral law
/// on top of it ([`TuningProblem::with_integral_law`]), whose own gains may then be free.
pub struct TuningProblem<'a, P: MassStatePlant> {
    /// The vehicle file: the controller's design model.
    pub params: &'a VehicleParams,
    /// The simulated ("truth") plant the tuning flights fly.
    pub plant: &'a P,
    /// The starting gains.
    pub start: Gains,
    /// Free variables and their ranges.
    pub targets: Targets,
    /// The limits, the cases and masses of the tuning set, and the SCP settings
    /// (`settings.scenarios` are the names of `scenarios`).
    pub settings: TuneSettings,
    /// The stress scenarios of the tuning set, as values.
    pub scenarios: Vec<Scenario>,
    /// The integral law's starting gains when the integral law is tuned (`None`: the
    /// paper's law).
    pub integral_law: Option<IntegralGains>,
}

impl<'a, P: MassStatePlant> TuningProblem<'a, P> {
    /// The problem with the stress scenarios that `settings.scenarios` names (embedded
    /// names or files); validates the settings, the targets and the gains.
    pub fn new(
        params: &'a VehicleParams,
        plant: &'a P,
        start: Gains,
        targets: Targets,
        settings: TuneSettings,
    ) -> Result<TuningProblem<'a, P>, AnalysisError> {
        settings.validate()?;
        targets.validate_for(LawKind::Paper)?;
        start.validate().map_err(AnalysisError::from)?;
        let scenarios = settings
            .scenarios
            .iter()
            .map(|name| Scenario::load(name, params))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(TuningProblem {
            params,
            plant,
            start,
            targets,
            settings,
            scenarios,
            integral_law: None,
        })
    }

    /// The problem for `law` from its gains: the paper's, or the integral law with its own
    /// gains on top ([`TuningProblem::with_integral_law`]); `targets` may free the law's
    /// variables ([`Targets::for_law`]). The tuning flies the paper's lever l_e(V₀) whatever
    /// `law`'s lever mode.
    pub fn for_law(
        params: &'a VehicleParams,
        plant: &'a P,
        law: &LawChoice,
        targets: Targets,
        settings: TuneSettings,
    ) -> Result<TuningProblem<'a, P>, AnalysisError> {
        match law {
            LawChoice::Paper(p) => TuningProblem::new(params, plant, p.gains, targets, settings),
            LawChoice::Integral(i) => {
                TuningProblem::new(params, plant, i.gains, Targets::default(), settings)?
                    .with_integral_law(i.integral, targets)
            }
        }
    }

    /// The same problem for the integral law with the starting gains `integral` on top of
    /// the paper's, with `targets` (which may free the integral law's gains, e.g.
    /// [`Targets::for_law`]).
    pub fn with_integral_law(
        self,
        integral: IntegralGains,
        targets: Targets,
    ) -> Result<TuningProblem<'a, P>, AnalysisError> {
        integral.validate().map_err(AnalysisError::from)?;
        targets.validate_for(LawKind::Integral)?;
        Ok(TuningProblem {
            integral_law: Some(integral),
            targets,
            ..self
        })
    }

    /// The law tuned.
    pub fn law(&self) -> LawKind {
        if self.integral_law.is_some() {
            LawKind::Integral
        } else {
            LawKind::Paper
        }
    }

    /// The same problem on other stress scenarios (validated against the vehicle file;
    /// `settings.scenarios` becomes their names).
    pub fn with_scenarios(
        self,
        scenarios: Vec<Scenario>,
    ) -> Result<TuningProblem<'a, P>, AnalysisError> {
        for sc in &scenarios {
            sc.validate(self.params)?;
        }
        let mut settings = self.settings;
        settings.scenarios = scenarios.iter().map(|s| s.name.clone()).collect();
        settings.validate()?;
        Ok(TuningProblem {
            settings,
            scenarios,
            ..self
        })
    }

    /// Runs the tuning; `progress` is called after every SCP iteration.
    pub fn tune(&self, progress: impl FnMut(&Iteration)) -> Result<TuneResult, AnalysisError> {
        match self.integral_law {
            None => {
                let (r, tuned) = self.of_law(PaperLaw::new(self.start)).tune(progress)?;
                Ok(self.with_gains(r, tuned.gains, None))
            }
            Some(integral) => {
                let (r, tuned) = self.of_law(self.integral_design(integral)).tune(progress)?;
                Ok(self.with_gains(r, tuned.gains, Some(tuned.integral)))
            }
        }
    }

    /// Tunes, then — when the tuning has gains — validates the starting and the tuned gains
    /// by simulation against the same plant (`validation_scenarios` × the built-in cases
    /// [`crate::tune::VALIDATION_CASES`], with the tuning's recovery window) and compares
    /// their region checks at the tuning scenarios' references.
    pub fn tune_and_validate(
        &self,
        validation_scenarios: &[&str],
        progress: impl FnMut(&Iteration),
    ) -> Result<TunedAndValidated, AnalysisError> {
        let (mut outcome, gains, integral) = match self.integral_law {
            None => {
                let (o, tuned) = self
                    .of_law(PaperLaw::new(self.start))
                    .tune_and_validate(validation_scenarios, progress)?;
                (o, tuned.gains, None)
            }
            Some(integral) => {
                let (o, tuned) = self
                    .of_law(self.integral_design(integral))
                    .tune_and_validate(validation_scenarios, progress)?;
                (o, tuned.gains, Some(tuned.integral))
            }
        };
        outcome.result = self.with_gains(outcome.result, gains, integral);
        Ok(outcome)
    }

    /// The integral law with `integral` on the starting gains, the paper's lever l_e(V₀).
    fn integral_design(&self, integral: IntegralGains) -> IntegralLawDesign {
        IntegralLawDesign {
            gains: self.start,
            integral,
            lever_mode: LeverMode::Reference,
        }
    }

    /// The same problem for the law `law` ([`LawTuningProblem`]).
    fn of_law<L>(&self, law: L) -> LawTuningProblem<'a, P, L> {
        LawTuningProblem {
            params: self.params,
            plant: self.plant,
            law,
            targets: self.targets.clone(),
            settings: self.settings.clone(),
            scenarios: self.scenarios.clone(),
        }
    }

    /// The result with the paper's gains (and the integral law's) filled in.
    fn with_gains(
        &self,
        r: TuneResult,
        tuned: Gains,
        integral: Option<IntegralGains>,
    ) -> TuneResult {
        TuneResult {
            gains: Some(tuned),
            start_gains: Some(self.start),
            integral_gains: integral,
            start_integral_gains: self.integral_law,
            ..r
        }
    }
}

/// A tuning problem for any law with the tuning capability ([`TunableLaw`]): the law's
/// parameters from its starting values, tuned by sequential convex programming against
/// `plant` (any [`MassStatePlant`], evaluated at each tuning flight's mass) on the tuning set
/// (`scenarios` × `settings.cases` × `settings.masses_kg`) under the limits of `settings`,
/// with the free parameters and ranges of `targets`. The controller is the law on
/// `params`' design model scaled by each flight's case.
pub struct LawTuningProblem<'a, P: MassStatePlant, L> {
    /// The vehicle file: the controller's design model.
    pub params: &'a VehicleParams,
    /// The simulated ("truth") plant the tuning flights fly.
    pub plant: &'a P,
    /// The law at its starting parameters.
    pub law: L,
    /// Free parameters and their ranges.
    pub targets: Targets,
    /// The limits, the cases and masses of the tuning set, and the SCP settings
    /// (`settings.scenarios` are the names of `scenarios`).
    pub settings: TuneSettings,
    /// The stress scenarios of the tuning set, as values.
    pub scenarios: Vec<Scenario>,
}

impl<'a, P: MassStatePlant, L> LawTuningProblem<'a, P, L> {
    /// The problem with the stress scenarios that `settings.scenarios` names (embedded
    /// names or files); validates the settings, the targets against the law's parameter
    /// names, and the law's starting values (finite and positive).
    pub fn new<const N: usize>(
        params: &'a VehicleParams,
        plant: &'a P,
        law: L,
        targets: Targets,
        settings: TuneSettings,
    ) -> Result<LawTuningProblem<'a, P, L>, AnalysisError>
    where
        L: TunableLaw<N>,
    {
        settings.validate()?;
        let scenarios = settings
            .scenarios
            .iter()
            .map(|name| Scenario::load(name, params))
            .collect::<Result<Vec<_>, _>>()?;
        let problem = LawTuningProblem {
            params,
            plant,
            law,
            targets,
            settings,
            scenarios,
        };
        problem.validate()?;
        Ok(problem)
    }

    /// The settings, the targets (known names of the law, ranges) and the starting values.
    fn validate<const N: usize>(&self) -> Result<(), AnalysisError>
    where
        L: TunableLaw<N>,
    {
        self.settings.validate()?;
        self.targets.validate_names(&self.law.parameter_names())?;
        for (name, v) in self
            .law
            .parameter_names()
            .iter()
            .zip(self.law.parameter_values())
        {
            if !(v.is_finite() && v > 0.0) {
                return Err(AnalysisError::InvalidInput {
                    name: format!("{} parameter {name}", self.law.law_name()),
                    value: v,
                    reason:
                        "must be finite and positive to be tuned (the tuner works on its logarithm)"
                            .into(),
                });
            }
        }
        Ok(())
    }

    /// The same problem on other stress scenarios (validated against the vehicle file;
    /// `settings.scenarios` becomes their names).
    pub fn with_scenarios(
        self,
        scenarios: Vec<Scenario>,
    ) -> Result<LawTuningProblem<'a, P, L>, AnalysisError> {
        for sc in &scenarios {
            sc.validate(self.params)?;
        }
        let mut settings = self.settings;
        settings.scenarios = scenarios.iter().map(|s| s.name.clone()).collect();
        settings.validate()?;
        Ok(LawTuningProblem {
            settings,
            scenarios,
            ..self
        })
    }

    /// Runs the tuning; `progress` is called after every SCP iteration. Returns the result
    /// and the tuned law (the starting law when the tuning has no gains).
    pub fn tune<const N: usize>(
        &self,
        progress: impl FnMut(&Iteration),
    ) -> Result<(TuneResult, L), AnalysisError>
    where
        L: TunableLaw<N>,
    {
        tune_with::<P, L, N>(self, progress)
    }

    /// Tunes, then — when the tuning has gains — validates the starting and the tuned law
    /// by simulation against the same plant (`validation_scenarios` × the built-in cases
    /// [`crate::tune::VALIDATION_CASES`], with the tuning's recovery window), compares their
    /// region checks at the tuning scenarios' references (for a law with one,
    /// [`TunableLaw::region_check`]) and flies the figures' flights. Returns the outcome and
    /// the tuned law.
    pub fn tune_and_validate<const N: usize>(
        &self,
        validation_scenarios: &[&str],
        progress: impl FnMut(&Iteration),
    ) -> Result<(TunedAndValidated, L), AnalysisError>
    where
        L: TunableLaw<N>,
    {
        let (result, tuned) = self.tune(progress)?;
        let (validation, figure_flights, gains_file) = if result.status.has_gains() {
            let set = ValidationSet {
                scenarios: validation_scenarios,
                cases: &crate::tune::VALIDATION_CASES,
                window_s: self.settings.window_s,
            };
            let on = |law: &L| validate_law_on(self.params, self.plant, law, &set);
            let validation = Validation {
                default: on(&self.law)?,
                tuned: on(&tuned)?,
                region: region_comparison_of_tunable(
                    self.params,
                    &self.law,
                    &tuned,
                    &self.scenarios,
                )?,
            };
            let flights = figure_flights_on(self.params, self.plant, &self.law, &tuned)?;
            (Some(validation), flights, Some(tuned.gains_file()))
        } else {
            (None, Vec::new(), None)
        };
        Ok((
            TunedAndValidated {
                result,
                validation,
                figure_flights,
                tuned_gains_file: gains_file,
            },
            tuned,
        ))
    }
}

/// The flights of the tuning set: every scenario × case × start mass.
fn tuning_set(scenarios: &[Scenario], settings: &TuneSettings) -> Result<Vec<Spec>, AnalysisError> {
    let mut specs = Vec::new();
    for sc in scenarios {
        for case_name in &settings.cases {
            let case = sc.case(case_name)?;
            for &m in &settings.masses_kg {
                let mut s = sc.clone();
                s.start.mass_kg = m;
                specs.push(Spec {
                    scenario: s,
                    case_name: case_name.clone(),
                    case,
                    mass_kg: m,
                });
            }
        }
    }
    Ok(specs)
}

/// Feasibility before any flight: every reference must trim inside the AoA band (limits
/// with the margin) on the plant. The equilibrium is solved even where it needs a value
/// beyond a limit (e.g. η > 1), so that its AoA is known at every reference. `Some` status
/// when a reference cannot be held.
fn infeasible_reference<P: MassStatePlant>(
    params: &VehicleParams,
    plant: &P,
    specs: &[Spec],
    settings: &TuneSettings,
) -> Result<Option<TuneStatus>, AnalysisError> {
    for spec in specs {
        for r in &spec.scenario.references {
            let op = crate::OperatingPoint::new(params, r.altitude_m, r.mach, Some(spec.mass_kg));
            op.validate(params)?;
            let point = waverider_model::solve_equilibrium(
                &plant.at_mass(spec.mass_kg)?,
                op.altitude_m,
                op.speed_mps(params),
                None,
                &TrimSettings::default(),
            )?;
            let alpha = point.alpha_rad.to_degrees();
            let (lo, hi) = (
                settings.alpha_min_deg + settings.margin_deg,
                settings.alpha_max_deg - settings.margin_deg,
            );
            if alpha > hi || alpha < lo {
                let family = if alpha > hi {
                    Family::AlphaMax
                } else {
                    Family::AlphaMin
                };
                return Ok(Some(TuneStatus::Infeasible {
                    family,
                    condition: format!(
                        "{} at {} kg: the truth model trims the reference ({} m, Mach {}) at alpha = {alpha:.3} deg, outside [{lo}, {hi}] deg (limits with the margin): no gains hold the AoA there",
                        spec.scenario.name, spec.mass_kg, r.altitude_m, r.mach
                    ),
                }));
            }
        }
    }
    Ok(None)
}

/// The decision variables at the start: log-gains `x` (free ones clamped into their
/// ranges), which are free, their bounds, preferred values and weights.
struct StartVariables<const N: usize> {
    x: [f64; N],
    free: [bool; N],
    lo: [f64; N],
    hi: [f64; N],
    preferred: [f64; N],
    weight: [f64; N],
}

fn start_variables<L: TunableLaw<N>, const N: usize>(
    law: &L,
    targets: &Targets,
) -> StartVariables<N> {
    let mut free = [false; N];
    let (mut lo, mut hi, mut preferred, mut weight) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
    let values = law.parameter_values();
    let mut x = [0.0; N];
    for (i, name) in law.parameter_names().iter().enumerate() {
        x[i] = values[i].ln();
        if let Some(r) = targets.free.get(*name) {
            free[i] = true;
            lo[i] = r.min.ln();
            hi[i] = r.max.ln();
            preferred[i] = r.preferred.map_or(x[i], f64::ln);
            weight[i] = r.weight;
            x[i] = x[i].clamp(lo[i], hi[i]);
        }
    }
    StartVariables {
        x,
        free,
        lo,
        hi,
        preferred,
        weight,
    }
}

/// The trust-region loop of one iteration: QP subproblems on shrinking radii until a step
/// lowers the simulated merit (accepted, the radius then adapted to the ratio of actual to
/// predicted reduction), the QP fails, or the radius falls below 1e-3.
struct Attempt<const N: usize> {
    accepted: Option<Accepted<N>>,
    rejected: usize,
    qp_status: QpStatus,
    rows: usize,
}

fn trust_region_step<P: MassStatePlant, L: TunableLaw<N>, const N: usize>(
    problem: &Problem<'_, P, L, N>,
    x: &[f64; N],
    lin: &Linearisation<N>,
    current: &Evaluation,
    radius: &mut f64,
) -> Result<Attempt<N>, AnalysisError> {
    let free_idx: Vec<usize> = (0..N).filter(|&i| problem.free[i]).collect();
    let mut attempt = Attempt {
        accepted: None,
        rejected: 0,
        qp_status: QpStatus::Solved,
        rows: 0,
    };
    while *radius >= 1e-3 {
        let (qp, rows) = subproblem(problem, x, lin, *radius);
        attempt.rows = rows.len();
        let sol = qp.solve()?;
        attempt.qp_status = sol.status;
        if !sol.status.solved() {
            break;
        }
        let mut trial = *x;
        for (a, &i) in free_idx.iter().enumerate() {
            trial[i] = (x[i] + sol.x[a]).clamp(problem.lo[i], problem.hi[i]);
        }
        let predicted = -predicted_merit_change(
            &qp,
            &sol.x,
            &rows,
            &free_idx,
            problem.specs.len(),
            violation_of(current),
        );
        let eval = problem.evaluate(&trial)?;
        let actual = current.merit - eval.merit;
        if actual > 0.0 {
            let active: Vec<ActiveConstraint> = rows
                .iter()
                .enumerate()
                .filter(|(s, _)| sol.z[2 * s] > 1e-6)
                .map(|(s, (f, r))| {
                    let spec = &problem.specs[*f];
                    ActiveConstraint {
                        family: r.family,
                        scenario: spec.scenario.name.clone(),
                        case: spec.case_name.clone(),
                        mass_kg: spec.mass_kg,
                        t_s: r.t_s,
                        value: r.value,
                        limit: r.limit,
                        multiplier: sol.z[2 * s],
                    }
                })
                .collect();
            let set: Vec<(usize, Family)> = rows
                .iter()
                .enumerate()
                .filter(|(s, _)| sol.z[2 * s] > 1e-6)
                .map(|(_, (f, r))| (*f, r.family))
                .collect();
            attempt.accepted = Some(Accepted {
                predicted,
                actual,
                trial,
                eval,
                active,
                set,
                status: sol.status,
                rows: attempt.rows,
            });
            let ratio = if predicted > 0.0 {
                actual / predicted
            } else {
                1.0
            };
            if ratio > 0.75 {
                *radius = (*radius * 2.0).min(2.0);
            } else if ratio < 0.25 {
                *radius *= 0.5;
            }
            break;
        }
        attempt.rejected += 1;
        *radius *= 0.25;
    }
    Ok(attempt)
}

/// The summed constraint violation of an evaluation (the merit's penalty term).
fn violation_of(e: &Evaluation) -> f64 {
    e.worst_by_flight.iter().flatten().map(|g| g.max(0.0)).sum()
}

/// A run that ended still violated (beyond 0.05) is infeasible: the status names the flight
/// and the family that is exceeded most.
fn still_violated<P: MassStatePlant, L: TunableLaw<N>, const N: usize>(
    status: TuneStatus,
    problem: &Problem<'_, P, L, N>,
    current: &Evaluation,
) -> TuneStatus {
    if !(matches!(
        status,
        TuneStatus::Converged | TuneStatus::Stalled | TuneStatus::IterationLimit
    ) && current.worst > 0.05)
    {
        return status;
    }
    let (f, k) = current
        .worst_by_flight
        .iter()
        .enumerate()
        .flat_map(|(f, w)| (0..3).map(move |k| (f, k, w[k])))
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(f, k, _)| (f, k))
        .expect("flights");
    let spec = &problem.specs[f];
    TuneStatus::Infeasible {
        family: FAMILIES[k],
        condition: format!(
            "{} / {} / {} kg: exceeded by {:.3} after the window at the best gains found",
            spec.scenario.name, spec.case_name, spec.mass_kg, current.worst_by_flight[f][k]
        ),
    }
}

/// Peaks predicted by the last linearisation (at `x_lin`) at the final log-gains `x`,
/// against the starting gains' and the simulated ones.
fn predicted_peaks<P: MassStatePlant, L: TunableLaw<N>, const N: usize>(
    problem: &Problem<'_, P, L, N>,
    (lin, x_lin): &(Linearisation<N>, [f64; N]),
    x: &[f64; N],
    start_worst: &[[f64; 3]],
    current: &Evaluation,
) -> Vec<PredictedPeaks> {
    lin.iter()
        .enumerate()
        .map(|(f, (t, _))| {
            let spec = &problem.specs[f];
            let pred = |fam: Family| {
                t.rows
                    .iter()
                    .filter(|r| r.family == fam)
                    .map(|r| {
                        r.g.value
                            + (0..N)
                                .filter(|&i| problem.free[i])
                                .map(|i| r.g.grad[i] * (x[i] - x_lin[i]))
                                .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            PredictedPeaks {
                scenario: spec.scenario.name.clone(),
                case: spec.case_name.clone(),
                mass_kg: spec.mass_kg,
                start_alpha_max: start_worst[f][0],
                predicted_alpha_max: pred(Family::AlphaMax),
                simulated_alpha_max: current.worst_by_flight[f][0],
                start_pitch_rate: start_worst[f][2],
                predicted_pitch_rate: pred(Family::PitchRate),
                simulated_pitch_rate: current.worst_by_flight[f][2],
            }
        })
        .collect()
}

/// The SCP loop with `N` dual directions (one per parameter of the law): scale the
/// residuals so that the starting objective is ½, then iterate (linearise every flight,
/// trust-region step) until the step and the active set settle, no step is found, a QP fails
/// or the iteration limit is reached.
fn tune_with<P: MassStatePlant, L: TunableLaw<N>, const N: usize>(
    tp: &LawTuningProblem<'_, P, L>,
    mut progress: impl FnMut(&Iteration),
) -> Result<(TuneResult, L), AnalysisError> {
    let LawTuningProblem {
        params,
        plant,
        ref law,
        ref targets,
        ref settings,
        ..
    } = *tp;
    tp.validate()?;
    let specs = tuning_set(&tp.scenarios, settings)?;
    let names = law.parameter_names();
    let blank = |status: TuneStatus| TuneResult {
        status,
        law: law.law_name().to_string(),
        iterations: 0,
        gains: None,
        start_gains: None,
        integral_gains: None,
        start_integral_gains: None,
        variables: Vec::new(),
        active_constraints: Vec::new(),
        predicted: Vec::new(),
        history: Vec::new(),
        settings: settings.clone(),
    };
    if let Some(status) = infeasible_reference(params, plant, &specs, settings)? {
        return Ok((blank(status), law.clone()));
    }
    let StartVariables {
        mut x,
        free,
        lo,
        hi,
        preferred,
        weight,
    } = start_variables(law, targets);
    let mut problem = Problem {
        residual_scale: 1.0,
        params,
        plant,
        settings,
        specs,
        law,
        free,
        lo,
        hi,
        preferred,
        weight,
    };
    let free_idx: Vec<usize> = (0..N).filter(|&i| free[i]).collect();
    let x_start = x;
    let unscaled = problem.evaluate(&x)?;
    let track0 = unscaled.objective - problem.regulariser(&x);
    if track0 > 0.0 {
        problem.residual_scale = 1.0 / (2.0 * track0).sqrt();
    }
    let mut current = problem.evaluate(&x)?;
    let start_worst = current.worst_by_flight.clone();
    let mut radius = settings.trust_radius;
    let mut history = Vec::new();
    let mut status = TuneStatus::IterationLimit;
    let mut last_active: Vec<ActiveConstraint> = Vec::new();
    let mut last_lin: Option<(Linearisation<N>, [f64; N])> = None;
    let mut previous_active_set: Vec<(usize, Family)> = Vec::new();
    for it in 1..=settings.max_iterations {
        let lin = problem.linearise(&x)?;
        let start_eval = (current.objective, current.merit, current.worst);
        let attempt = trust_region_step(&problem, &x, &lin, &current, &mut radius)?;
        // The iteration's record before any step is taken.
        let without_step = Iteration {
            iteration: it,
            objective: start_eval.0,
            merit: start_eval.1,
            worst_violation: start_eval.2,
            trust_radius: radius,
            qp_status: attempt.qp_status,
            rows: attempt.rows,
            rejected: attempt.rejected,
            step: 0.0,
            predicted_reduction: 0.0,
            actual_reduction: 0.0,
        };
        if !attempt.qp_status.solved() {
            status = TuneStatus::QpFailed {
                status: attempt.qp_status,
            };
            history.push(without_step);
            break;
        }
        match attempt.accepted {
            None => {
                history.push(without_step);
                progress(history.last().expect("pushed"));
                status = if current.worst <= 1e-6 {
                    TuneStatus::Converged
                } else {
                    TuneStatus::Stalled
                };
                if last_lin.is_none() {
                    last_lin = Some((lin, x));
                }
                break;
            }
            Some(Accepted {
                predicted,
                actual,
                trial,
                eval,
                active,
                set,
                status: st,
                rows: rows_n,
            }) => {
                let step = free_idx
                    .iter()
                    .map(|&i| (trial[i] - x[i]).abs())
                    .fold(0.0, f64::max);
                history.push(Iteration {
                    qp_status: st,
                    rows: rows_n,
                    step,
                    predicted_reduction: predicted,
                    actual_reduction: actual,
                    ..without_step
                });
                progress(history.last().expect("pushed"));
                let settled = step < 1e-3 && set == previous_active_set;
                previous_active_set = set;
                last_active = active;
                last_lin = Some((lin, x));
                x = trial;
                current = eval;
                if settled {
                    status = TuneStatus::Converged;
                    break;
                }
            }
        }
    }
    let status = still_violated(status, &problem, &current);
    let tuned = law.with_values(&values_at(&x, &problem.free, |v, _| v));
    let predicted = last_lin
        .as_ref()
        .map(|l| predicted_peaks(&problem, l, &x, &start_worst, &current))
        .unwrap_or_default();
    let result = TuneResult {
        status,
        law: law.law_name().to_string(),
        iterations: history.len(),
        gains: None,
        start_gains: None,
        integral_gains: None,
        start_integral_gains: None,
        variables: free_idx
            .iter()
            .map(|&i| (names[i].to_string(), x_start[i].exp(), x[i].exp()))
            .collect(),
        active_constraints: last_active,
        predicted,
        history,
        settings: settings.clone(),
    };
    Ok((result, tuned))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::FlightSettings;
    use num_dual::Dual;
    use waverider_design::{GainScalar, WithGains};
    use waverider_model::ModelScaling;

    fn params() -> VehicleParams {
        VehicleParams::default_vehicle()
    }

    fn launch(mass_kg: f64) -> Spec {
        let p = params();
        let mut sc = Scenario::load("unhealthy-launch", &p).unwrap();
        sc.start.mass_kg = mass_kg;
        Spec {
            scenario: sc,
            case_name: "nominal".into(),
            case: ModelScaling::default(),
            mass_kg,
        }
    }

    /// [`fly`] without fuel-gauge refresh (it carries the mass's value only).
    fn fly_without_refresh<G: GainScalar, L: TunableLaw<N>, const N: usize>(
        p: &VehicleParams,
        spec: &Spec,
        law: &L,
        values: &[Option<G>; N],
    ) -> Recorder<G>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        let st = FlightSettings {
            mass_refresh_s: 1000.0,
            ..FlightSettings::default()
        };
        let truth = TruthVehicle::new(p, p.mass.initial_kg).unwrap();
        fly(p, &truth, spec, law, values, st).unwrap()
    }

    /// AD against central differences of whole flights, for the variables `which`
    /// (indices), at samples `at` (see the test below).
    fn check_sensitivities<L: TunableLaw<N>, const N: usize>(
        law: &L,
        spec: &Spec,
        which: &[usize],
        at: &[usize],
        must_move: bool,
    ) {
        let p = params();
        let x = law.parameter_values().map(f64::ln);
        let all = [true; N];
        let fly_f64 =
            |x: &[f64; N]| fly_without_refresh(&p, spec, law, &values_at(x, &all, |v, _| v));
        let dual = fly_without_refresh(&p, spec, law, &values_at(&x, &all, seed_dual::<N>));
        let h = 1e-5;
        for &i in which {
            let name = law.parameter_names()[i];
            let (mut xp, mut xm) = (x, x);
            xp[i] += h;
            xm[i] -= h;
            let (fp, fm) = (fly_f64(&xp), fly_f64(&xm));
            let mut largest = 0.0f64;
            for (qty, d, p_, m_) in [
                ("alpha", &dual.alpha, &fp.alpha, &fm.alpha),
                ("q", &dual.q, &fp.q, &fm.q),
                ("h - h0", &dual.h_err, &fp.h_err, &fm.h_err),
            ] {
                let size = d.iter().map(|v| v.re.abs()).fold(0.0, f64::max);
                for &k in at {
                    let ad = d[k].lin().grad[i];
                    largest = largest.max(ad.abs() / size.max(1e-3));
                    let fd = (p_[k] - m_[k]) / (2.0 * h);
                    let tol = 1e-5 * size.max(1e-3);
                    assert!(
                        (ad - fd).abs() <= tol,
                        "{name}: d{qty}/dln at t = {}: AD {ad:e} vs FD {fd:e}",
                        dual.t[k]
                    );
                }
            }
            // The gain moves the flight: the check is not of zeros against zeros (h̄ of the
            // paper's law does not move the launch: its saturation is not reached).
            assert!(
                !must_move || largest > 1e-6,
                "{name}: no sensitivity ({largest:e})"
            );
        }
    }

    #[test]
    fn the_integral_laws_dual_flight_sensitivities_equal_central_differences() {
        // The same check flying the integral law: its four gains (the estimates carry their
        // derivatives through the updates (I5), the projection and the compensation (I3))
        // and two of the paper's underneath, at 0.5 s, 2 s and 30 s of the launch.
        let ig = IntegralGains::default();
        let which: Vec<usize> = [
            crate::tune::TuneVariable::TIntegralS,
            crate::tune::TuneVariable::CAttitude,
            crate::tune::TuneVariable::CSpecificForceS,
            crate::tune::TuneVariable::CPitchS2,
            crate::tune::TuneVariable::KH,
            crate::tune::TuneVariable::KQPerS,
        ]
        .iter()
        .map(|v| v.index())
        .collect();
        let law = IntegralLawDesign {
            gains: Gains::default(),
            integral: ig,
            lever_mode: LeverMode::Reference,
        };
        check_sensitivities(&law, &launch(5000.0), &which, &[10, 40, 600], true);
    }

    #[test]
    fn the_dual_flight_sensitivities_equal_central_differences_of_whole_simulations() {
        // d(α, q, h − h₀)/d ln(gain) at 0.5 s, 2 s and 30 s of the launch, from one flight on
        // DualSVec64<10>, against central differences of f64 flights with ln(gain) ± 1e-5.
        // Agreement to 1e-5 of the scale of each quantity (its largest |value| over the flight;
        // the difference's rounding, ε |h| / 1e-5 ≈ 4e-7 m for the altitude, and truncation
        // are far below). c_theta_over_c_q checks the seeding of c_q = c_θ / ratio. The
        // fuel-gauge refresh carries the mass's value only (see `Flight`): the test flies
        // without one before 30 s (the launch refreshes at 10 s, 20 s): it is set far away.
        let which: Vec<usize> = (0..crate::tune::TuneVariable::PAPER.len()).collect();
        check_sensitivities(
            &PaperLaw::new(Gains::default()),
            &launch(5000.0),
            &which,
            &[10, 40, 600],
            false,
        );
    }

    #[test]
    fn the_first_subproblem_solution_meets_its_kkt_conditions_by_direct_evaluation() {
        // The QP of the first iteration (two launches), solved by Clarabel; then, from the QP
        // data alone: A x ≤ b (primal feasibility), z ≥ 0 (dual feasibility), z_i (b − A x)_i
        // = 0 (complementarity) and P x + q + Aᵀ z = 0 (stationarity), to 1e-6 of the data's
        // size.
        let p = params();
        let settings = TuneSettings::for_vehicle(&p);
        let base = Gains::default();
        const N: usize = 10;
        let law = PaperLaw::new(base);
        let x: [f64; N] = law.parameter_values().map(f64::ln);
        let targets = Targets::default();
        let names = law.parameter_names();
        let truth = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
        let mut problem = Problem {
            residual_scale: 1.0,
            params: &p,
            plant: &truth,
            settings: &settings,
            specs: vec![launch(5000.0), launch(2750.0)],
            law: &law,
            free: [true; N],
            lo: std::array::from_fn(|i| targets.free.get(names[i]).map_or(0.0, |r| r.min.ln())),
            hi: std::array::from_fn(|i| targets.free.get(names[i]).map_or(0.0, |r| r.max.ln())),
            preferred: x,
            weight: [0.1; N],
        };
        let j0 = problem.evaluate(&x).unwrap().objective;
        problem.residual_scale = 1.0 / (2.0 * j0).sqrt();
        let lin = problem.linearise(&x).unwrap();
        let (qp, _) = subproblem(&problem, &x, &lin, 0.5);
        let s = qp.solve().unwrap();
        assert!(s.status.solved(), "{:?}", s.status);
        let n = qp.n();
        let scale =
            qp.p.iter()
                .flatten()
                .chain(&qp.q)
                .chain(qp.a.iter().flatten())
                .fold(1.0f64, |m, v| m.max(v.abs()));
        let tol = 1e-6 * scale;
        for (row, (a, b)) in qp.a.iter().zip(&qp.b).enumerate() {
            let ax: f64 = (0..n).map(|j| a[j] * s.x[j]).sum();
            assert!(ax <= b + tol, "row {row}: {ax} > {b}");
            assert!(s.z[row] >= -tol, "z[{row}] = {}", s.z[row]);
            assert!(
                (s.z[row] * (b - ax)).abs() <= tol,
                "complementarity row {row}: {} · {}",
                s.z[row],
                b - ax
            );
        }
        for j in 0..n {
            let grad: f64 = (0..n).map(|k| qp.p[j][k] * s.x[k]).sum::<f64>()
                + qp.q[j]
                + qp.a.iter().zip(&s.z).map(|(a, z)| a[j] * z).sum::<f64>();
            assert!(grad.abs() <= tol, "stationarity {j}: {grad:e}");
        }
    }
}
