//! `verify flight`: Lyapunov decrease along a flight, with the cause of every increase.
//!
//! The flight is flown on the flight core with a [`LyapunovObserver`]: at every control
//! instant W₀, W₁, W₂ and their rates along the simulated plant (one dual evaluation each),
//! along the controller's model (11) and along its feedback form (15), whose rate is split
//! into the terms of the proof. At every instant and for each function, exactly,
//!
//! ```text
//! Ẇ(plant) = definite terms (≤ 0) + Σ_causes contribution
//! contributions: eta-, alpha-, pitch-, delta-saturation, atmosphere, input-hold,
//!                attitude-lag (W₀), pitch-rate-lag (W₁)              (terms of (15))
//!                reduction   = Ẇ(model (11)) − Ẇ(feedback form (15))
//!                model-error = Ẇ(plant) − Ẇ(model)
//!                unexplained = Ẇ(15, dual number) − Σ terms          (round-off)
//! ```
//!
//! **Increase intervals.** An instant is *increasing* for W when `Ẇ > τ W` (τ =
//! [`IncreaseTolerance::relative_rate_per_s`], default 1e-3 /s: W grows by more than 0.1 % per
//! second; W ≥ 0 vanishes only at the reference). A maximal run of increasing instants is an
//! interval, from its first increasing instant to the next instant that is not (or a
//! reference switch, which closes it; a fuel-gauge refresh does not: its small jump is not
//! part of ∫Ẇ). Its `rise` is ∫Ẇ dt over it (trapezoid on the instants) and
//! equals ∫(definite terms) + Σ ∫contributions; an interval whose rise is below
//! [`IncreaseTolerance::min_relative_rise`] of W at its start is dropped (flicker of Ẇ around
//! zero at an offset equilibrium). Its `cause` is the contribution with the largest positive
//! integral; `unexplained` when that is the residual (or nothing is positive).
//!
//! **Jumps.** Where the law changes (a reference switch, a fuel-gauge refresh) W is a new
//! function; the change at that instant is a [`Jump`], not an increase. Reference-switch
//! jumps are listed; refresh jumps (one per refresh period) are counted, with the largest.
//!
//! **Outcome.** `decreasing` (no interval), `explained-increases` (every interval has a cause
//! other than `unexplained`), `unexplained-increases` (some interval has none: a bug in the
//! decomposition, or a term this analysis does not know; the interval's state says where).

use super::Cause;
use crate::error::AnalysisError;
use crate::flight::{
    EstimateJumps, Event, Flight, FlightSettings, Jump, JumpKind, LyapunovObserver, LyapunovSample,
    Progress, ProgressObserver,
};
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use waverider_design::{FlightLaw, LyapunovFunction, Saturations, Term, N_TERMS};
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::MassStatePlant;

/// When W counts as increasing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IncreaseTolerance {
    /// An instant is increasing when `Ẇ > τ W`, τ in 1/s (default 1e-3).
    pub relative_rate_per_s: f64,
    /// An interval is reported when its rise exceeds this fraction of W at its start
    /// (default 1e-6).
    pub min_relative_rise: f64,
}

impl Default for IncreaseTolerance {
    fn default() -> Self {
        IncreaseTolerance {
            relative_rate_per_s: 1e-3,
            min_relative_rise: 1e-6,
        }
    }
}

impl IncreaseTolerance {
    /// Both tolerances finite and ≥ 0.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        for (name, v) in [
            ("relative_rate_per_s", self.relative_rate_per_s),
            ("min_relative_rise", self.min_relative_rise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(AnalysisError::InvalidInput {
                    name: format!("increase tolerance {name}"),
                    value: v,
                    reason: "must be finite and ≥ 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// Settings of `verify flight`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyFlightSettings {
    /// The flight (step, integrator, fuel-gauge period, lever).
    pub flight: FlightSettings,
    /// When W counts as increasing.
    pub tolerance: IncreaseTolerance,
    /// Keep one sample in this many for the CSV and the figure (≥ 1; the intervals use
    /// every instant).
    pub record_every: usize,
}

impl Default for VerifyFlightSettings {
    /// The default flight, the default tolerance, every instant kept.
    fn default() -> Self {
        VerifyFlightSettings {
            flight: FlightSettings::default(),
            tolerance: IncreaseTolerance::default(),
            record_every: 1,
        }
    }
}

/// The state at an instant, in user units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StateAt {
    /// Time, s.
    pub t_s: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Flight-path angle (centre of mass), deg.
    pub gamma_deg: f64,
    /// Pitch attitude, deg.
    pub theta_deg: f64,
    /// Pitch rate, deg/s.
    pub q_deg_s: f64,
    /// Angle of attack, deg.
    pub alpha_deg: f64,
    /// Saturations active.
    pub saturations: Saturations,
}

impl StateAt {
    fn of(s: &LyapunovSample) -> StateAt {
        let x = &s.state;
        StateAt {
            t_s: s.t_s,
            altitude_m: x[H],
            speed_mps: x[V],
            gamma_deg: x[GAMMA].to_degrees(),
            theta_deg: x[THETA].to_degrees(),
            q_deg_s: x[Q].to_degrees(),
            alpha_deg: (x[THETA] - x[GAMMA]).to_degrees(),
            saturations: s.saturations,
        }
    }
}

/// A maximal interval where a Lyapunov function increases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IncreaseInterval {
    /// `w0`, `w1` or `w2`.
    pub function: LyapunovFunction,
    /// First increasing instant, s.
    pub start_s: f64,
    /// First instant after it that is not increasing (or the jump that closed it), s.
    pub end_s: f64,
    /// `end_s − start_s`, s.
    pub duration_s: f64,
    /// ∫Ẇ dt over the interval (units of W).
    pub rise: f64,
    /// W at the start.
    pub w_start: f64,
    /// The dominant positive contribution.
    pub cause: Cause,
    /// ∫ of each cause's contribution over the interval, by cause name (zeros left out).
    pub contributions: BTreeMap<String, f64>,
    /// ∫ of the definite terms (≤ 0): `rise = definite + Σ contributions`.
    pub definite: f64,
    /// Largest Ẇ in the interval.
    pub peak_rate: f64,
    /// The state where Ẇ peaks.
    pub at_peak: StateAt,
}

/// Per function: how often and how much it increases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FunctionSummary {
    /// `w0`, `w1` or `w2`.
    pub function: LyapunovFunction,
    /// Fraction of the instants that are increasing.
    pub fraction_of_time_increasing: f64,
    /// Number of increase intervals reported.
    pub intervals: usize,
    /// Largest rise of an interval (0 if none).
    pub largest_rise: f64,
    /// Largest |AD − FD| / max|Ẇ| of the independent check.
    pub max_ad_fd_rel_error: f64,
    /// Largest |residual| of the decomposition over the flight, relative to the largest
    /// Σ|terms| of the flight.
    pub max_decomposition_residual: f64,
}

/// The outcome of the check along a flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// No W increases beyond the tolerance.
    Decreasing,
    /// Every increase has a cause other than `unexplained`.
    ExplainedIncreases,
    /// Some increase has no cause: a bug or a new finding.
    UnexplainedIncreases,
}

/// Per function values, as JSON `{w0, w1, w2}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PerFunction {
    /// For W₀.
    pub w0: f64,
    /// For W₁.
    pub w1: f64,
    /// For W₂.
    pub w2: f64,
}

impl From<[f64; 3]> for PerFunction {
    fn from(a: [f64; 3]) -> Self {
        PerFunction {
            w0: a[0],
            w1: a[1],
            w2: a[2],
        }
    }
}

/// The result of `verify flight`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightVerification {
    /// Scenario name.
    pub scenario: String,
    /// Model-error case.
    pub case: String,
    /// Simulated plant.
    pub plant: String,
    /// Control period, s.
    pub dt_s: f64,
    /// Instants checked.
    pub instants: usize,
    /// Simulated time reached, s.
    pub duration_s: f64,
    /// The flight reached the scenario's end.
    pub completed: bool,
    /// The outcome.
    pub outcome: Outcome,
    /// Largest relative disagreement of the AD Ẇ with the change of W over a hold interval
    /// (trapezoid), over the three functions; the scale is each function's largest |Ẇ|.
    pub max_ad_fd_rel_error: f64,
    /// Hold intervals in that check (those without a law change or branch switch).
    pub ad_fd_intervals_checked: usize,
    /// Largest relative residual of the decomposition (round-off when it is complete).
    pub max_decomposition_residual: f64,
    /// The tolerance used.
    pub tolerance: IncreaseTolerance,
    /// Per function.
    pub functions: Vec<FunctionSummary>,
    /// Fraction of the instants increasing, per function.
    pub fraction_of_time_increasing: PerFunction,
    /// The increase intervals, in time order per function.
    pub increase_intervals: Vec<IncreaseInterval>,
    /// The jumps of W at reference switches.
    pub jumps: Vec<Jump>,
    /// Number of fuel-gauge refreshes (each a small jump of W, not listed).
    pub mass_refresh_jumps: usize,
    /// Largest |jump| of W₂ at a fuel-gauge refresh, relative to W₂ after it.
    pub largest_mass_refresh_jump_w2: f64,
    /// Events of the flight.
    pub events: Vec<Event>,
    /// The law verified ([`FlightLaw::name`]; left out of the JSON for the paper's).
    #[serde(
        default = "crate::flight::paper_law_name",
        skip_serializing_if = "crate::flight::is_paper_law"
    )]
    pub law: String,
    /// For a law with states of its own (the integral law): the jumps of W where they moved
    /// (left out for the paper's law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_jumps: Option<EstimateJumps>,
}

impl FlightVerification {
    /// The first interval without a cause, if any.
    pub fn first_unexplained(&self) -> Option<&IncreaseInterval> {
        self.increase_intervals
            .iter()
            .find(|i| i.cause == Cause::Unexplained)
    }
}

/// Contributions per cause (index in [`Cause::ALL`]) and the definite part, for `f` at `s`.
fn contributions(s: &LyapunovSample, f: LyapunovFunction) -> ([f64; 11], f64) {
    super::contributions(&s.decomposition, f, s.reduction(f), s.model_error(f))
}

#[derive(Debug, Clone)]
struct Open {
    start_s: f64,
    w_start: f64,
    rise: f64,
    contributions: [f64; 11],
    definite: f64,
    peak_rate: f64,
    at_peak: StateAt,
}

#[derive(Debug, Clone, Copy)]
struct Instant {
    t_s: f64,
    rate: f64,
    contributions: [f64; 11],
    definite: f64,
}

/// Finds the increase intervals from the samples, one at a time.
struct Tracker {
    tolerance: IncreaseTolerance,
    previous: [Option<Instant>; 3],
    open: [Option<Open>; 3],
    intervals: Vec<IncreaseInterval>,
    increasing: [usize; 3],
    instants: usize,
    /// Largest |residual| and largest Σ|terms| seen, per function.
    worst_residual: [f64; 3],
    largest_terms: [f64; 3],
}

impl Tracker {
    fn new(tolerance: IncreaseTolerance) -> Self {
        Tracker {
            tolerance,
            previous: [None; 3],
            open: [None, None, None],
            intervals: Vec::new(),
            increasing: [0; 3],
            instants: 0,
            worst_residual: [0.0; 3],
            largest_terms: [0.0; 3],
        }
    }

    fn close(&mut self, i: usize, end_s: f64) {
        if let Some(o) = self.open[i].take() {
            if o.rise <= self.tolerance.min_relative_rise * o.w_start.abs() || o.rise <= 0.0 {
                return;
            }
            let cause = super::dominant_cause(&o.contributions);
            self.intervals.push(IncreaseInterval {
                function: LyapunovFunction::ALL[i],
                start_s: o.start_s,
                end_s,
                duration_s: end_s - o.start_s,
                rise: o.rise,
                w_start: o.w_start,
                cause,
                contributions: Cause::ALL
                    .iter()
                    .zip(o.contributions)
                    .filter(|(_, v)| *v != 0.0)
                    .map(|(c, v)| (c.name().to_string(), v))
                    .collect(),
                definite: o.definite,
                peak_rate: o.peak_rate,
                at_peak: o.at_peak,
            });
        }
    }

    fn sample(&mut self, s: &LyapunovSample) {
        self.instants += 1;
        for f in LyapunovFunction::ALL {
            let i = f.index();
            let rate = f.rate(&s.along_plant);
            let w = f.value(&s.along_plant);
            let (c, definite) = contributions(s, f);
            let scale: f64 = s
                .decomposition
                .terms
                .values
                .iter()
                .zip(Term::ALL)
                .filter(|(_, t)| t.enters(f))
                .map(|(v, _)| v.abs())
                .sum();
            self.largest_terms[i] = self.largest_terms[i].max(scale);
            self.worst_residual[i] = self.worst_residual[i].max(s.decomposition.residual(f).abs());
            let now = Instant {
                t_s: s.t_s,
                rate,
                contributions: c,
                definite,
            };
            // Integrate the open interval over [t_prev, t].
            if let (Some(o), Some(p)) = (self.open[i].as_mut(), self.previous[i]) {
                let dt = s.t_s - p.t_s;
                // Across a reference switch only the old law's rate at the start is known.
                let (wa, wb) = if s.reference_switched {
                    (1.0, 0.0)
                } else {
                    (0.5, 0.5)
                };
                o.rise += dt * (wa * p.rate + wb * now.rate);
                o.definite += dt * (wa * p.definite + wb * now.definite);
                for k in 0..11 {
                    o.contributions[k] +=
                        dt * (wa * p.contributions[k] + wb * now.contributions[k]);
                }
            }
            let increasing = rate > self.tolerance.relative_rate_per_s * w;
            if increasing {
                self.increasing[i] += 1;
            }
            if self.open[i].is_some() && (s.reference_switched || !increasing) {
                self.close(i, s.t_s);
            }
            if increasing {
                match self.open[i].as_mut() {
                    Some(o) => {
                        if rate > o.peak_rate {
                            o.peak_rate = rate;
                            o.at_peak = StateAt::of(s);
                        }
                    }
                    None => {
                        self.open[i] = Some(Open {
                            start_s: s.t_s,
                            w_start: w,
                            rise: 0.0,
                            contributions: [0.0; 11],
                            definite: 0.0,
                            peak_rate: rate,
                            at_peak: StateAt::of(s),
                        })
                    }
                }
            }
            self.previous[i] = Some(now);
        }
    }

    fn relative_residual(&self, i: usize) -> f64 {
        self.worst_residual[i] / self.largest_terms[i].max(f64::MIN_POSITIVE)
    }

    fn finish(&mut self, end_s: f64) {
        for i in 0..3 {
            self.close(i, end_s);
        }
        self.intervals.sort_by(|a, b| {
            (a.function.index(), a.start_s)
                .partial_cmp(&(b.function.index(), b.start_s))
                .expect("finite times")
        });
    }
}

/// Flies `scenario` with `law` against `plant` and checks W₀, W₁, W₂ along it. Returns the
/// verification and the samples kept (one every `settings.record_every` instants).
///
/// The functions, their rates and the decomposition of Ẇ₂ into the proof's terms are the
/// paper's: the law must have [`FlightLaw::paper_structure`], or the request is refused
/// (`AnalysisError::Design(DesignError::MissingCapability)`) before anything is flown.
pub fn verify_flight<P: MassStatePlant, L: FlightLaw<Gain = f64> + Clone>(
    plant: &P,
    law: L,
    scenario: &Scenario,
    case_name: &str,
    settings: &VerifyFlightSettings,
    progress: impl FnMut(Progress),
) -> Result<(FlightVerification, Vec<LyapunovSample>), AnalysisError> {
    settings.tolerance.validate()?;
    law.require_paper_structure("verify flight")?;
    let law_name = law.name().to_string();
    let has_states = !law.states().is_empty();
    let flight = Flight::new(plant, law, scenario, settings.flight)?;
    let mut tracker = Tracker::new(settings.tolerance);
    let mut sink = |s: &LyapunovSample| tracker.sample(s);
    let mut observer = LyapunovObserver::with_sink(
        plant,
        flight.n_steps(),
        settings.record_every,
        Some(&mut sink),
    );
    let mut progress = ProgressObserver::new(scenario.duration_s, progress);
    let end = flight.run(&mut (&mut observer, &mut progress))?;
    let (ad_fd, checked) = observer.max_ad_fd_rel_error();
    let jumps = observer.jumps().to_vec();
    let estimate_jumps = has_states.then(|| observer.estimate_jumps());
    let samples = observer.into_samples();
    tracker.finish(end.t_s);

    let n = tracker.instants.max(1) as f64;
    let fractions: [f64; 3] = std::array::from_fn(|i| tracker.increasing[i] as f64 / n);
    let functions = LyapunovFunction::ALL
        .iter()
        .map(|&f| {
            let mine = tracker.intervals.iter().filter(|i| i.function == f);
            FunctionSummary {
                function: f,
                fraction_of_time_increasing: fractions[f.index()],
                intervals: mine.clone().count(),
                largest_rise: mine.map(|i| i.rise).fold(0.0, f64::max),
                max_ad_fd_rel_error: ad_fd[f.index()],
                max_decomposition_residual: tracker.relative_residual(f.index()),
            }
        })
        .collect();
    let outcome = if tracker.intervals.is_empty() {
        Outcome::Decreasing
    } else if tracker
        .intervals
        .iter()
        .any(|i| i.cause == Cause::Unexplained)
    {
        Outcome::UnexplainedIncreases
    } else {
        Outcome::ExplainedIncreases
    };
    let (refresh, switches): (Vec<Jump>, Vec<Jump>) = jumps
        .into_iter()
        .partition(|j| j.kind == JumpKind::MassRefresh);
    let largest_refresh = refresh
        .iter()
        .map(|j| (j.jump[2] / j.after[2].abs().max(f64::MIN_POSITIVE)).abs())
        .fold(0.0, f64::max);
    Ok((
        FlightVerification {
            scenario: scenario.name.clone(),
            case: case_name.to_string(),
            plant: plant.name().to_string(),
            dt_s: settings.flight.dt_s,
            instants: tracker.instants,
            duration_s: end.t_s,
            completed: end.completed,
            outcome,
            max_ad_fd_rel_error: ad_fd.iter().copied().fold(0.0, f64::max),
            ad_fd_intervals_checked: checked,
            max_decomposition_residual: (0..3)
                .map(|i| tracker.relative_residual(i))
                .fold(0.0, f64::max),
            tolerance: settings.tolerance,
            functions,
            fraction_of_time_increasing: fractions.into(),
            increase_intervals: tracker.intervals,
            jumps: switches,
            mass_refresh_jumps: refresh.len(),
            largest_mass_refresh_jump_w2: largest_refresh,
            events: end.events,
            law: law_name,
            estimate_jumps,
        },
        samples,
    ))
}

/// The columns of `lyapunov_terms.csv`.
pub fn lyapunov_terms_csv_header() -> String {
    let mut cols: Vec<String> = ["t_s", "segment"].iter().map(|s| s.to_string()).collect();
    for f in LyapunovFunction::ALL {
        cols.push(f.name().to_string());
    }
    for flow in ["plant", "model", "feedback_form"] {
        for f in LyapunovFunction::ALL {
            cols.push(format!("{}_dot_{flow}", f.name()));
        }
    }
    for t in Term::ALL {
        cols.push(t.name().replace('-', "_"));
    }
    for part in ["reduction", "model_error", "residual"] {
        for f in LyapunovFunction::ALL {
            cols.push(format!("{part}_{}", f.name()));
        }
    }
    cols.extend(
        ["sat_eta", "sat_alpha", "sat_pitch", "sat_delta"]
            .iter()
            .map(|s| s.to_string()),
    );
    cols.join(",")
}

/// Writes the samples as `lyapunov_terms.csv` (header [`lyapunov_terms_csv_header`]; the
/// terms are those of Ẇ along (15), see [`waverider_design::decomposition`]), atomically.
pub fn write_lyapunov_terms_csv(
    samples: &[LyapunovSample],
    path: &Path,
) -> Result<(), AnalysisError> {
    use crate::output::Plain;
    /// One row of `lyapunov_terms.csv`: numbers in `Display` form, flags as 0/1, the
    /// columns of [`lyapunov_terms_csv_header`] in order.
    #[derive(serde::Serialize)]
    struct Row {
        t_s: Plain,
        segment: usize,
        /// W₀, W₁, W₂, then their rates along the plant, the model and (15), the terms, the
        /// reduction, model-error and residual parts.
        values: Vec<Plain>,
        saturations: [u8; 4],
    }
    let header = lyapunov_terms_csv_header();
    let header: Vec<&str> = header.split(',').collect();
    let rows = samples.iter().map(|s| {
        let mut values = Vec::with_capacity(header.len());
        values.extend(LyapunovFunction::ALL.map(|f| Plain(f.value(&s.along_plant))));
        for r in [
            &s.along_plant,
            &s.along_model,
            &s.decomposition.feedback_form,
        ] {
            values.extend(LyapunovFunction::ALL.map(|f| Plain(f.rate(r))));
        }
        values.extend(
            s.decomposition
                .terms
                .values
                .iter()
                .take(N_TERMS)
                .map(|v| Plain(*v)),
        );
        values.extend(LyapunovFunction::ALL.map(|f| Plain(s.reduction(f))));
        values.extend(LyapunovFunction::ALL.map(|f| Plain(s.model_error(f))));
        values.extend(LyapunovFunction::ALL.map(|f| Plain(s.decomposition.residual(f))));
        let sat = s.saturations;
        Row {
            t_s: Plain(s.t_s),
            segment: s.segment,
            values,
            saturations: [sat.eta, sat.alpha, sat.pitch, sat.delta].map(u8::from),
        }
    });
    crate::output::write_csv(path, &header, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use waverider_design::{LyapunovDecomposition, LyapunovRates, LyapunovTerms};
    use waverider_model::StateVector;

    /// A synthetic instant: W₂ = w, Ẇ₂ = rate along the plant, the model and (15); the terms
    /// are `terms` (so the residual is `rate − Σ terms`).
    fn sample(t_s: f64, w: f64, rate: f64, terms: [f64; N_TERMS]) -> LyapunovSample {
        let r = LyapunovRates {
            w2: w,
            w2_dot: rate,
            ..LyapunovRates::default()
        };
        LyapunovSample {
            t_s,
            along_plant: r,
            along_model: r,
            decomposition: LyapunovDecomposition {
                feedback_form: r,
                terms: LyapunovTerms { values: terms },
            },
            saturations: Saturations::default(),
            segment: 0,
            state: StateVector::from([20_000.0, 1200.0, 0.0, 0.05, 0.0]),
            law_changed: false,
            reference_switched: false,
        }
    }

    fn intervals(samples: &[LyapunovSample]) -> Vec<IncreaseInterval> {
        let mut t = Tracker::new(IncreaseTolerance::default());
        for s in samples {
            t.sample(s);
        }
        t.finish(samples.last().unwrap().t_s);
        t.intervals
            .into_iter()
            .filter(|i| i.function == LyapunovFunction::W2)
            .collect()
    }

    #[test]
    fn an_increase_the_terms_do_not_account_for_is_unexplained_and_one_they_do_is_theirs() {
        // W₂ rises at 1/s from 0.1 s to 0.3 s. First with no term: the whole rate is the
        // residual of the decomposition, hence `unexplained`. Then with the rate carried by
        // the atmosphere term plus a definite term: `atmosphere`, with rise = definite + Σ.
        let rising = |terms: [f64; N_TERMS]| -> Vec<LyapunovSample> {
            (0..=5)
                .map(|k| {
                    let t = 0.1 * k as f64;
                    let rate = if (1..=3).contains(&k) { 1.0 } else { -1.0 };
                    sample(
                        t,
                        10.0,
                        rate,
                        if rate > 0.0 { terms } else { [0.0; N_TERMS] },
                    )
                })
                .collect()
        };
        let none = intervals(&rising([0.0; N_TERMS]));
        assert_eq!(none.len(), 1);
        assert_eq!(none[0].cause, Cause::Unexplained);
        assert_eq!((none[0].start_s, none[0].end_s), (0.1, 0.4));
        let mut terms = [0.0; N_TERMS];
        terms[Term::Atmosphere as usize] = 1.5;
        terms[Term::Phugoid as usize] = -0.5;
        let atmosphere = intervals(&rising(terms));
        assert_eq!(atmosphere[0].cause, Cause::Atmosphere);
        let i = &atmosphere[0];
        let sum: f64 = i.definite + i.contributions.values().sum::<f64>();
        assert!((sum - i.rise).abs() < 1e-12, "{i:?}");
        // Trapezoid over [0.1, 0.4]: rates 1, 1, 1, −1 → 0.1 (1 + 1 + 0) = 0.2.
        assert!((i.rise - 0.2).abs() < 1e-12, "{}", i.rise);
    }

    #[test]
    fn rates_below_the_tolerance_are_not_increases() {
        // Ẇ = 0.5e-3 W is below τ W (τ = 1e-3 /s): no interval.
        let s: Vec<_> = (0..10)
            .map(|k| sample(0.1 * k as f64, 10.0, 0.5e-2, [0.0; N_TERMS]))
            .collect();
        assert!(intervals(&s).is_empty());
    }
}
