//! `verify flight` for a law without the paper's structure: its own Lyapunov function W and
//! the law's exact rate Ẇ along the flight ([`FlightLaw::lyapunov_rate`]), checked against
//! the change of W from one instant to the next, and the intervals where W increases.
//!
//! At each control instant `t_k` the flight gives the measured state `x_k`, the control and
//! the plant's vector field `ẋ_k = f(x_k, u_k)`; the law answers `W_k` and `Ẇ_k` (one dual
//! evaluation of W in the direction `(ẋ, ż)`). Between two instants of one reference and one
//! fuel-gauge mass, W is one function, so `(W_{k+1} − W_k)/dt` must equal the trapezoid
//! `½(Ẇ_k + Ẇ⁻_{k+1})` to `O(dt)` (`Ẇ⁻_{k+1}`: the rate at `x_{k+1}` with the inputs held
//! over the interval, the path's own derivative under the zero-order hold; the law's own
//! states move in steps at the instants, which the trapezoid follows to first order): the largest gap, relative to the largest |Ẇ| of the
//! flight, is `max_ad_fd_rel_error`. Where the reference or the mass changes, the law's W is
//! redefined (its trim moves) and the step is counted as a jump, not checked; nor is a step
//! across which a saturation switches (a law's conditional integration switches its states'
//! rate there, a kink the trapezoid does not follow). An instant is
//! increasing when `Ẇ > τ W` ([`IncreaseTolerance`]); consecutive increasing instants form
//! an interval, reported when its rise exceeds the tolerance's fraction of W at its start.

use super::flight::{IncreaseTolerance, VerifyFlightSettings};
use crate::error::AnalysisError;
use crate::flight::{Event, Flight, FlightEnd, Observer, Progress, ProgressObserver, StepView};
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use waverider_design::{FlightLaw, Reference};
use waverider_model::{MassStatePlant, MassStateVector, StateVector};

/// One instant of W along the flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RateSample {
    /// Time, s.
    pub t_s: f64,
    /// Reference segment.
    pub segment: usize,
    /// W.
    pub w: f64,
    /// Ẇ, the law's exact rate along the plant.
    pub w_dot: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Mach number.
    pub mach: f64,
    /// Any input or AoA saturation at this instant.
    pub saturated: bool,
}

/// An interval where W increases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RateInterval {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// W at its start.
    pub w_start: f64,
    /// ∫ Ẇ dt over it.
    pub rise: f64,
    /// The largest Ẇ in it.
    pub peak_rate: f64,
    /// Time of the peak, s.
    pub peak_s: f64,
    /// Fraction of its instants with a saturation active.
    pub saturated_fraction: f64,
}

/// The outcome of [`verify_flight_rate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RateOutcome {
    /// No reported interval of increase.
    Decreasing,
    /// Some intervals of increase (listed).
    Increases,
}

/// What [`verify_flight_rate`] found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RateVerification {
    /// The scenario.
    pub scenario: String,
    /// The model-error case of the law's model.
    pub case: String,
    /// The plant flown.
    pub plant: String,
    /// The law.
    pub law: String,
    /// The function checked, as the law labels it.
    pub function: String,
    /// Control period, s.
    pub dt_s: f64,
    /// Control instants seen.
    pub instants: usize,
    /// Time flown, s.
    pub duration_s: f64,
    /// The scenario's end was reached.
    pub completed: bool,
    /// Decreasing, or increases (listed).
    pub outcome: RateOutcome,
    /// Fraction of the instants with `Ẇ > τ W`.
    pub fraction_of_time_increasing: f64,
    /// The reported intervals of increase, in time order.
    pub increase_intervals: Vec<RateInterval>,
    /// The largest rise of an interval.
    pub largest_rise: f64,
    /// The largest `|(W_{k+1} − W_k)/dt − ½(Ẇ_k + Ẇ_{k+1})|` over the flight's largest |Ẇ|.
    pub max_ad_fd_rel_error: f64,
    /// The steps that check counted.
    pub ad_fd_intervals_checked: usize,
    /// Steps across which the law's W was redefined (reference switches, fuel refreshes).
    pub redefinitions: usize,
    /// The tolerance.
    pub tolerance: IncreaseTolerance,
    /// The flight's events.
    pub events: Vec<Event>,
}

struct RateObserver<'p, P> {
    plant: &'p P,
    record_every: usize,
    tolerance: IncreaseTolerance,
    samples: Vec<RateSample>,
    previous: Option<(RateSample, Reference)>,
    missing: bool,
    instants: usize,
    increasing: usize,
    worst_gap: f64,
    largest_rate: f64,
    checked: usize,
    redefinitions: usize,
    open: Option<(RateInterval, usize, usize)>,
    intervals: Vec<RateInterval>,
    dt_s: f64,
}

impl<P> RateObserver<'_, P> {
    fn close(&mut self) {
        if let Some((mut i, saturated, n)) = self.open.take() {
            i.saturated_fraction = saturated as f64 / n.max(1) as f64;
            if i.rise > self.tolerance.min_relative_rise * i.w_start.abs() {
                self.intervals.push(i);
            }
        }
    }
}

impl<P: MassStatePlant> Observer for RateObserver<'_, P> {
    fn step(&mut self, v: &StepView<'_>) {
        let x = v.x5();
        let u = v.input();
        let xm = MassStateVector::from_fn(|i, _| v.state[i]);
        let (d, _) = self.plant.mass_state_derivatives(&xm, &u);
        let xdot = StateVector::from_fn(|i, _| d[i]);
        let Some(w_dot) = v.law.lyapunov_rate(&x, &xdot, v.control) else {
            self.missing = true;
            return;
        };
        // The rate at the end of the hold interval that led here, with the inputs that were
        // held over it (zero-order hold: the path's own derivative there).
        let (d_held, _) = self.plant.mass_state_derivatives(&xm, &v.held_input);
        let xdot_held = StateVector::from_fn(|i, _| d_held[i]);
        let w_dot_held = v
            .law
            .lyapunov_rate(&x, &xdot_held, v.control)
            .unwrap_or(w_dot);
        let w = v.law.lyapunov_values(&x, v.control)[2];
        let s = RateSample {
            t_s: v.t_s,
            segment: v.segment,
            w,
            w_dot,
            altitude_m: x[0],
            mach: v.mach(),
            saturated: v.control.saturations.any(),
        };
        self.instants += 1;
        self.dt_s = v.dt_s;
        self.largest_rate = self.largest_rate.max(w_dot.abs());
        let reference = *v.law.reference();
        let same = self
            .previous
            .as_ref()
            .map(|(p, r)| p.segment == s.segment && *r == reference);
        match (same, &self.previous) {
            (Some(true), Some((p, _))) => {
                let dt = s.t_s - p.t_s;
                // Where a saturation switches on or off between the two instants, a law's
                // conditional integration switches its states' rate: the trapezoid does not
                // hold across that kink, and the step is not checked.
                if dt > 0.0 && s.saturated == p.saturated {
                    let gap = ((s.w - p.w) / dt - 0.5 * (w_dot_held + p.w_dot)).abs();
                    self.worst_gap = self.worst_gap.max(gap);
                    self.checked += 1;
                    if let Some((o, _, _)) = self.open.as_mut() {
                        o.rise += 0.5 * dt * (w_dot_held + p.w_dot);
                    }
                }
            }
            (Some(false), _) => {
                self.redefinitions += 1;
                self.close();
            }
            _ => {}
        }
        let increasing = s.w_dot > self.tolerance.relative_rate_per_s * s.w;
        if increasing {
            self.increasing += 1;
            match self.open.as_mut() {
                Some((o, saturated, n)) => {
                    if s.w_dot > o.peak_rate {
                        o.peak_rate = s.w_dot;
                        o.peak_s = s.t_s;
                    }
                    o.end_s = s.t_s;
                    *saturated += usize::from(s.saturated);
                    *n += 1;
                }
                None => {
                    self.open = Some((
                        RateInterval {
                            start_s: s.t_s,
                            end_s: s.t_s,
                            w_start: s.w,
                            rise: 0.0,
                            peak_rate: s.w_dot,
                            peak_s: s.t_s,
                            saturated_fraction: 0.0,
                        },
                        usize::from(s.saturated),
                        1,
                    ))
                }
            }
        } else {
            self.close();
        }
        if (self.instants - 1).is_multiple_of(self.record_every) || v.last {
            self.samples.push(s);
        }
        self.previous = Some((s, reference));
    }

    fn finish(&mut self, _end: &FlightEnd) {
        self.close();
    }
}

/// Flies `scenario` with `law` against `plant` and checks the law's own W along it with the
/// law's exact rate (module docs). Refused before anything is flown when the law has no
/// rate ([`FlightLaw::lyapunov_rate`]).
pub fn verify_flight_rate<P: MassStatePlant, L: FlightLaw<Gain = f64> + Clone>(
    plant: &P,
    law: L,
    scenario: &Scenario,
    case_name: &str,
    settings: &VerifyFlightSettings,
    progress: impl FnMut(Progress),
) -> Result<(RateVerification, Vec<RateSample>), AnalysisError> {
    settings.tolerance.validate()?;
    let name: &'static str = law.name();
    let refused = move || waverider_design::DesignError::MissingCapability {
        law: name,
        capability: "the rate of its Lyapunov function along a flight (lyapunov_rate)",
        workflow: "verify flight",
    };
    // Asked once at the law's own reference (level, at its trim attitude): whether a law
    // has a rate is a property of the law, not of the state.
    let r = *law.reference();
    let at_reference = StateVector::from([r.altitude_m, r.speed_mps, 0.0, r.theta0_rad, 0.0]);
    let probe = law.control(&at_reference, &Default::default());
    if law
        .lyapunov_rate(&at_reference, &StateVector::zeros(), &probe)
        .is_none()
    {
        return Err(refused().into());
    }
    let law_name = law.name().to_string();
    let function = law.lyapunov_labels()[2].to_string();
    let flight = Flight::new(plant, law, scenario, settings.flight)?;
    let mut observer = RateObserver {
        plant,
        record_every: settings.record_every.max(1),
        tolerance: settings.tolerance,
        samples: Vec::new(),
        previous: None,
        missing: false,
        instants: 0,
        increasing: 0,
        worst_gap: 0.0,
        largest_rate: 0.0,
        checked: 0,
        redefinitions: 0,
        open: None,
        intervals: Vec::new(),
        dt_s: settings.flight.dt_s,
    };
    let mut progress = ProgressObserver::new(scenario.duration_s, progress);
    let end = flight.run(&mut (&mut observer, &mut progress))?;
    if observer.missing {
        return Err(refused().into());
    }
    let o = observer;
    let largest_rise = o.intervals.iter().map(|i| i.rise).fold(0.0, f64::max);
    Ok((
        RateVerification {
            scenario: scenario.name.clone(),
            case: case_name.to_string(),
            plant: plant.name().to_string(),
            law: law_name,
            function,
            dt_s: o.dt_s,
            instants: o.instants,
            duration_s: end.t_s,
            completed: end.completed,
            outcome: if o.intervals.is_empty() {
                RateOutcome::Decreasing
            } else {
                RateOutcome::Increases
            },
            fraction_of_time_increasing: o.increasing as f64 / o.instants.max(1) as f64,
            increase_intervals: o.intervals,
            largest_rise,
            max_ad_fd_rel_error: o.worst_gap / o.largest_rate.max(f64::MIN_POSITIVE),
            ad_fd_intervals_checked: o.checked,
            redefinitions: o.redefinitions,
            tolerance: settings.tolerance,
            events: end.events,
        },
        o.samples,
    ))
}
