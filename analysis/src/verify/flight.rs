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

use super::{Cause, N_CAUSES};
use crate::error::AnalysisError;
use crate::flight::{
    EstimateJumps, Event, ExtendedCheck, ExtendedSample, Flight, FlightSettings, Jump, JumpKind,
    LyapunovObserver, LyapunovSample, Progress, ProgressObserver, MAX_PERIOD_S,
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
        // τ = 10 /s: W grows tenfold per second; a rise of 1000 W is no longer a tolerance.
        for (name, v, limit) in [
            ("relative_rate_per_s", self.relative_rate_per_s, 10.0),
            ("min_relative_rise", self.min_relative_rise, 1e3),
        ] {
            if !(v.is_finite() && (0.0..=limit).contains(&v)) {
                return Err(AnalysisError::InvalidInput {
                    name: format!("increase tolerance {name}"),
                    value: v,
                    reason: format!("must lie in [0, {limit}]"),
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

impl VerifyFlightSettings {
    /// Rows of the CSV and the figure kept by default at most.
    pub const DEFAULT_MAX_ROWS: f64 = 20_000.0;

    /// How many instants make one recorded sample: one every `sample_s` seconds (in
    /// [`dt_s`, [`MAX_PERIOD_S`]]), or by default as many as keep at most
    /// [`Self::DEFAULT_MAX_ROWS`] rows over `duration_s`.
    pub fn record_every_for(
        sample_s: Option<f64>,
        dt_s: f64,
        duration_s: f64,
    ) -> Result<usize, AnalysisError> {
        let n_steps = (duration_s / dt_s).round().max(1.0);
        match sample_s {
            Some(s) => {
                if !(s.is_finite() && s >= dt_s && s <= MAX_PERIOD_S) {
                    return Err(AnalysisError::InvalidInput {
                        name: "sample period (--sample), s".into(),
                        value: s,
                        reason: format!("must lie in [--dt = {dt_s} s, {MAX_PERIOD_S:e} s]"),
                    });
                }
                Ok((s / dt_s).round() as usize)
            }
            None => Ok((n_steps / Self::DEFAULT_MAX_ROWS).ceil().max(1.0) as usize),
        }
    }
}

/// A function checked along a flight: the paper's W₀, W₁, W₂, or the extended function
/// W_I (I4) of a law with estimates (`docs/integral-law.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CheckedFunction {
    /// W₀ (29).
    #[serde(rename = "w0")]
    W0,
    /// W₁ (35).
    #[serde(rename = "w1")]
    W1,
    /// W₂ (38).
    #[serde(rename = "w2")]
    W2,
    /// W_I (I4) = W₂ + Σ (c_i/2)(β̂_i − β_i)², with the plant's equivalent error β.
    #[serde(rename = "w_i")]
    WI,
}

impl CheckedFunction {
    /// Every function, in the order of the slots of the check.
    pub const ALL: [CheckedFunction; 4] = [
        CheckedFunction::W0,
        CheckedFunction::W1,
        CheckedFunction::W2,
        CheckedFunction::WI,
    ];

    /// `w0`, `w1`, `w2`, `w_i`.
    pub fn name(self) -> &'static str {
        match self {
            CheckedFunction::W0 => "w0",
            CheckedFunction::W1 => "w1",
            CheckedFunction::W2 => "w2",
            CheckedFunction::WI => "w_i",
        }
    }

    /// Index 0, 1, 2, 3.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl From<LyapunovFunction> for CheckedFunction {
    fn from(f: LyapunovFunction) -> Self {
        CheckedFunction::ALL[f.index()]
    }
}

impl PartialEq<LyapunovFunction> for CheckedFunction {
    fn eq(&self, other: &LyapunovFunction) -> bool {
        *self == CheckedFunction::from(*other)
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
    /// `w0`, `w1`, `w2` or `w_i`.
    pub function: CheckedFunction,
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
    /// `w0`, `w1`, `w2` or `w_i`.
    pub function: CheckedFunction,
    /// Fraction of the instants that are increasing.
    pub fraction_of_time_increasing: f64,
    /// Number of increase intervals reported.
    pub intervals: usize,
    /// Largest rise of an interval (0 if none).
    pub largest_rise: f64,
    /// Largest |AD − FD| / max|Ẇ| of the independent check (for W_I: its change over each
    /// interval against the trapezoid of Ẇ₂ plus the estimate jump J predicted at the
    /// interval's start, [`ExtendedCheck`]).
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
    /// (trapezoid), over the functions checked; the scale is each function's largest |Ẇ|.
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
    /// For a law with estimates: the extended function W_I (left out for the paper's law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extended: Option<ExtendedVerification>,
}

/// What `verify flight` found of the extended function W_I (I4) of a law with estimates
/// ([`ExtendedSample`]): its checks, and the integrals of its parts over the flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExtendedVerification {
    /// The change of W_I against its rate, and the model error outside the directions of
    /// (I2) relative to the largest model error of Ẇ₂.
    pub check: ExtendedCheck,
    /// ∫ over the flight of the model error of Ẇ₂ (plant − corrected model).
    pub model_error_w2: f64,
    /// ∫ of its part along the directions of (I2), `Σ c_i g_i (β_i − β̂_i)`: what the
    /// gradient updates cancel where no update is held.
    pub along_directions: f64,
    /// ∫ of each part of Ẇ_I that W₂ has not, by cause name (`estimate-hold`,
    /// `altitude-integral`, `anti-windup`, `projection`, `estimate-step`, `error-drift`,
    /// `model-error`: the part outside the directions).
    pub parts: BTreeMap<String, f64>,
    /// Range of the plant's equivalent error over the flight, `[min, max]` of b (deg),
    /// d (m/s²), r (deg/s²).
    pub equivalent_error_range: [[f64; 2]; 3],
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
fn contributions(s: &LyapunovSample, f: LyapunovFunction) -> ([f64; N_CAUSES], f64) {
    super::contributions(&s.decomposition, f, s.reduction(f), s.model_error(f))
}

/// The parts of Ẇ_I that W₂ has not, by cause ([`ExtendedSample`]).
fn extended_parts(e: &ExtendedSample) -> [(Cause, f64); 7] {
    let p = &e.parts;
    [
        (Cause::EstimateHold, p.estimate_hold),
        (Cause::AltitudeIntegral, p.altitude_integral),
        (Cause::AntiWindup, p.anti_windup),
        (Cause::Projection, p.projection),
        (Cause::EstimateStep, p.estimate_step),
        (Cause::ErrorDrift, p.error_drift),
        (Cause::ModelError, p.outside),
    ]
}

/// Contributions to Ẇ_I and its definite part at `s`: W₂'s, with its model error replaced
/// by the parts of [`ExtendedSample`]; what they leave of Ẇ_I (round-off) is added to
/// `unexplained`.
pub fn extended_contributions(s: &LyapunovSample, e: &ExtendedSample) -> ([f64; N_CAUSES], f64) {
    let f = LyapunovFunction::W2;
    let (mut c, definite) = super::contributions(&s.decomposition, f, s.reduction(f), 0.0);
    for (cause, v) in extended_parts(e) {
        c[cause as usize] = v;
    }
    let gap = e.rate - definite - c.iter().sum::<f64>();
    c[Cause::Unexplained as usize] += gap;
    (c, definite)
}

/// One function at one instant, as the tracker integrates it.
#[derive(Debug, Clone, Copy)]
struct Reading {
    rate: f64,
    w: f64,
    contributions: [f64; N_CAUSES],
    definite: f64,
    /// Σ |terms| of the rate (the scale of its residual).
    scale: f64,
}

#[derive(Debug, Clone)]
struct Open {
    start_s: f64,
    w_start: f64,
    rise: f64,
    contributions: [f64; N_CAUSES],
    definite: f64,
    peak_rate: f64,
    at_peak: StateAt,
}

#[derive(Debug, Clone, Copy)]
struct Instant {
    t_s: f64,
    rate: f64,
    contributions: [f64; N_CAUSES],
    definite: f64,
}

/// Finds the increase intervals from the samples, one at a time.
/// Four slots, in the order of [`CheckedFunction::ALL`]; W_I's only for a law with
/// estimates.
struct Tracker {
    tolerance: IncreaseTolerance,
    previous: [Option<Instant>; 4],
    open: [Option<Open>; 4],
    intervals: Vec<IncreaseInterval>,
    increasing: [usize; 4],
    /// Instants seen per function.
    instants: [usize; 4],
    /// Largest |residual| and largest Σ|terms| seen, per function.
    worst_residual: [f64; 4],
    largest_terms: [f64; 4],
    /// W_I's parts integrated over the flight (trapezoid), by cause; ∫ Ẇ₂'s model error
    /// and its part along the directions of (I2); the range of β.
    extended_integrals: [f64; N_CAUSES],
    model_error_w2: f64,
    along_directions: f64,
    previous_extended: Option<(f64, ExtendedSample)>,
    error_range: [[f64; 2]; 3],
}

impl Tracker {
    fn new(tolerance: IncreaseTolerance) -> Self {
        Tracker {
            tolerance,
            previous: [None; 4],
            open: [None, None, None, None],
            intervals: Vec::new(),
            increasing: [0; 4],
            instants: [0; 4],
            worst_residual: [0.0; 4],
            largest_terms: [0.0; 4],
            extended_integrals: [0.0; N_CAUSES],
            model_error_w2: 0.0,
            along_directions: 0.0,
            previous_extended: None,
            error_range: [[f64::INFINITY, f64::NEG_INFINITY]; 3],
        }
    }

    fn close(&mut self, i: usize, end_s: f64) {
        if let Some(o) = self.open[i].take() {
            if o.rise <= self.tolerance.min_relative_rise * o.w_start.abs() || o.rise <= 0.0 {
                return;
            }
            let cause = super::dominant_cause(&o.contributions);
            self.intervals.push(IncreaseInterval {
                function: CheckedFunction::ALL[i],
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
        for f in LyapunovFunction::ALL {
            let (contributions, definite) = contributions(s, f);
            let scale = s
                .decomposition
                .terms
                .values
                .iter()
                .zip(Term::ALL)
                .filter(|(_, t)| t.enters(f))
                .map(|(v, _)| v.abs())
                .sum();
            let reading = Reading {
                rate: f.rate(&s.along_plant),
                w: f.value(&s.along_plant),
                contributions,
                definite,
                scale,
            };
            self.read(f.index(), s, &reading);
        }
        if let Some(e) = &s.extended {
            let (contributions, definite) = extended_contributions(s, e);
            let scale = s
                .decomposition
                .terms
                .values
                .iter()
                .map(|v| v.abs())
                .sum::<f64>()
                + extended_parts(e).iter().map(|(_, v)| v.abs()).sum::<f64>();
            let reading = Reading {
                rate: e.rate,
                w: e.w,
                contributions,
                definite,
                scale,
            };
            self.read(CheckedFunction::WI.index(), s, &reading);
            if let Some((t_prev, p)) = self.previous_extended {
                let dt = s.t_s - t_prev;
                let (now, before) = (extended_parts(e), extended_parts(&p));
                for k in 0..now.len() {
                    self.extended_integrals[now[k].0 as usize] +=
                        0.5 * dt * (now[k].1 + before[k].1);
                }
                self.model_error_w2 += 0.5 * dt * (e.model_error_w2 + p.model_error_w2);
                self.along_directions += 0.5 * dt * (e.along_directions + p.along_directions);
            }
            for (range, v) in self.error_range.iter_mut().zip(e.equivalent_error) {
                range[0] = range[0].min(v);
                range[1] = range[1].max(v);
            }
            self.previous_extended = Some((s.t_s, *e));
        }
    }

    /// One reading of function slot `i` at sample `s`: integrates the open interval, opens
    /// or closes intervals.
    fn read(&mut self, i: usize, s: &LyapunovSample, r: &Reading) {
        self.instants[i] += 1;
        self.largest_terms[i] = self.largest_terms[i].max(r.scale);
        self.worst_residual[i] =
            self.worst_residual[i].max(r.contributions[Cause::Unexplained as usize].abs());
        let now = Instant {
            t_s: s.t_s,
            rate: r.rate,
            contributions: r.contributions,
            definite: r.definite,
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
            for k in 0..N_CAUSES {
                o.contributions[k] += dt * (wa * p.contributions[k] + wb * now.contributions[k]);
            }
        }
        let increasing = r.rate > self.tolerance.relative_rate_per_s * r.w;
        if increasing {
            self.increasing[i] += 1;
        }
        if self.open[i].is_some() && (s.reference_switched || !increasing) {
            self.close(i, s.t_s);
        }
        if increasing {
            match self.open[i].as_mut() {
                Some(o) => {
                    if r.rate > o.peak_rate {
                        o.peak_rate = r.rate;
                        o.at_peak = StateAt::of(s);
                    }
                }
                None => {
                    self.open[i] = Some(Open {
                        start_s: s.t_s,
                        w_start: r.w,
                        rise: 0.0,
                        contributions: [0.0; N_CAUSES],
                        definite: 0.0,
                        peak_rate: r.rate,
                        at_peak: StateAt::of(s),
                    })
                }
            }
        }
        self.previous[i] = Some(now);
    }

    fn relative_residual(&self, i: usize) -> f64 {
        self.worst_residual[i] / self.largest_terms[i].max(f64::MIN_POSITIVE)
    }

    fn finish(&mut self, end_s: f64) {
        for i in 0..4 {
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
    let extended_check = observer.extended_check();
    let jumps = observer.jumps().to_vec();
    let estimate_jumps = has_states.then(|| observer.estimate_jumps());
    let samples = observer.into_samples();
    tracker.finish(end.t_s);

    let checked_functions = CheckedFunction::ALL
        .into_iter()
        .filter(|f| tracker.instants[f.index()] > 0);
    let ad_fd_of = |f: CheckedFunction| match f {
        CheckedFunction::WI => extended_check.max_rel_error,
        f => ad_fd[f.index()],
    };
    let fraction = |f: CheckedFunction| {
        tracker.increasing[f.index()] as f64 / tracker.instants[f.index()].max(1) as f64
    };
    let functions: Vec<FunctionSummary> = checked_functions
        .map(|f| {
            let mine = tracker.intervals.iter().filter(|i| i.function == f);
            FunctionSummary {
                function: f,
                fraction_of_time_increasing: fraction(f),
                intervals: mine.clone().count(),
                largest_rise: mine.map(|i| i.rise).fold(0.0, f64::max),
                max_ad_fd_rel_error: ad_fd_of(f),
                max_decomposition_residual: tracker.relative_residual(f.index()),
            }
        })
        .collect();
    let fractions: [f64; 3] = std::array::from_fn(|i| fraction(CheckedFunction::ALL[i]));
    let extended = (tracker.instants[CheckedFunction::WI.index()] > 0).then(|| {
        let [b, d, r] = tracker.error_range;
        ExtendedVerification {
            check: extended_check,
            model_error_w2: tracker.model_error_w2,
            along_directions: tracker.along_directions,
            parts: Cause::ALL
                .iter()
                .zip(tracker.extended_integrals)
                .filter(|(c, v)| *v != 0.0 || **c == Cause::ModelError)
                .map(|(c, v)| (c.name().to_string(), v))
                .collect(),
            equivalent_error_range: [b.map(f64::to_degrees), d, r.map(f64::to_degrees)],
        }
    });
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
            instants: tracker.instants[0],
            duration_s: end.t_s,
            completed: end.completed,
            outcome,
            max_ad_fd_rel_error: functions
                .iter()
                .map(|f| f.max_ad_fd_rel_error)
                .fold(0.0, f64::max),
            ad_fd_intervals_checked: checked,
            max_decomposition_residual: functions
                .iter()
                .map(|f| f.max_decomposition_residual)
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
            extended,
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

/// The columns `lyapunov_terms.csv` inserts before [`lyapunov_terms_csv_header`]'s four
/// saturation flags for a law with estimates ([`ExtendedSample`]): W_I and its rate, the estimates and the plant's
/// equivalent error (deg, m/s², deg/s²), the part of Ẇ₂'s model error (`model_error_w2`)
/// along the directions of (I2), and the parts of Ẇ_I.
pub const EXTENDED_CSV_COLUMNS: [&str; 16] = [
    "w_i",
    "w_i_dot",
    "b_hat_deg",
    "d_hat_mps2",
    "r_hat_deg_s2",
    "b_eq_deg",
    "d_eq_mps2",
    "r_eq_deg_s2",
    "along_directions_w2",
    "estimate_hold",
    "altitude_integral",
    "anti_windup",
    "projection",
    "estimate_step",
    "error_drift",
    "outside_directions",
];

/// The values of [`EXTENDED_CSV_COLUMNS`] of one sample.
fn extended_values(e: &ExtendedSample) -> [f64; 16] {
    let p = &e.parts;
    let units = |v: [f64; 3]| [v[0].to_degrees(), v[1], v[2].to_degrees()];
    let [bh, dh, rh] = units(e.estimates);
    let [be, de, re] = units(e.equivalent_error);
    [
        e.w,
        e.rate,
        bh,
        dh,
        rh,
        be,
        de,
        re,
        e.along_directions,
        p.estimate_hold,
        p.altitude_integral,
        p.anti_windup,
        p.projection,
        p.estimate_step,
        p.error_drift,
        p.outside,
    ]
}

/// The header of `lyapunov_terms.csv` for `samples`: [`lyapunov_terms_csv_header`], with
/// [`EXTENDED_CSV_COLUMNS`] before the four saturation flags when every sample carries the
/// extended function (and there is one).
pub fn lyapunov_terms_columns(samples: &[LyapunovSample]) -> Vec<&'static str> {
    let header: &'static str = LYAPUNOV_TERMS_HEADER.get_or_init(lyapunov_terms_csv_header);
    let mut header: Vec<&'static str> = header.split(',').collect();
    if has_extended_columns(samples) {
        // After the numbers, before the four saturation flags (the row's order).
        let at = header.len() - 4;
        header.splice(at..at, EXTENDED_CSV_COLUMNS);
    }
    header
}

static LYAPUNOV_TERMS_HEADER: std::sync::OnceLock<String> = std::sync::OnceLock::new();

fn has_extended_columns(samples: &[LyapunovSample]) -> bool {
    samples.iter().all(|s| s.extended.is_some()) && !samples.is_empty()
}

/// One row of `lyapunov_terms.csv` as numbers, the columns of [`lyapunov_terms_columns`] in
/// order: t, the segment, W₀, W₁, W₂, their rates along the plant, the model and (15), the
/// terms of (15) (see [`waverider_design::decomposition`]), the reduction, model-error and
/// residual parts, the extended function's columns when `extended`, then the saturation
/// flags (η, AoA, k_θ, δ) as 0 or 1.
pub fn lyapunov_terms_row(s: &LyapunovSample, extended: bool) -> Vec<f64> {
    let mut values = Vec::with_capacity(96);
    values.push(s.t_s);
    values.push(s.segment as f64);
    values.extend(LyapunovFunction::ALL.map(|f| f.value(&s.along_plant)));
    for r in [
        &s.along_plant,
        &s.along_model,
        &s.decomposition.feedback_form,
    ] {
        values.extend(LyapunovFunction::ALL.map(|f| f.rate(r)));
    }
    values.extend(s.decomposition.terms.values.iter().take(N_TERMS).copied());
    values.extend(LyapunovFunction::ALL.map(|f| s.reduction(f)));
    values.extend(LyapunovFunction::ALL.map(|f| s.model_error(f)));
    values.extend(LyapunovFunction::ALL.map(|f| s.decomposition.residual(f)));
    if let Some(e) = s.extended.as_ref().filter(|_| extended) {
        values.extend(extended_values(e));
    }
    let sat = s.saturations;
    values.extend([sat.eta, sat.alpha, sat.pitch, sat.delta].map(|b| f64::from(u8::from(b))));
    values
}

/// The samples by column (the names and numbers of `lyapunov_terms.csv`): what the Python
/// package hands NumPy.
pub fn lyapunov_terms_by_column(samples: &[LyapunovSample]) -> Vec<(&'static str, Vec<f64>)> {
    let names = lyapunov_terms_columns(samples);
    let extended = has_extended_columns(samples);
    let mut columns: Vec<(&'static str, Vec<f64>)> = names
        .iter()
        .map(|&n| (n, Vec::with_capacity(samples.len())))
        .collect();
    for s in samples {
        for (c, v) in columns.iter_mut().zip(lyapunov_terms_row(s, extended)) {
            c.1.push(v);
        }
    }
    columns
}

/// Writes the samples as `lyapunov_terms.csv` (header [`lyapunov_terms_columns`], rows
/// [`lyapunov_terms_row`]; numbers in `Display` form, so the segment and the flags print
/// as integers), atomically.
pub fn write_lyapunov_terms_csv(
    samples: &[LyapunovSample],
    path: &Path,
) -> Result<(), AnalysisError> {
    use crate::output::Plain;
    let header = lyapunov_terms_columns(samples);
    let extended = has_extended_columns(samples);
    let rows = samples.iter().map(|s| {
        lyapunov_terms_row(s, extended)
            .into_iter()
            .map(Plain)
            .collect::<Vec<_>>()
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
            extended: None,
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
