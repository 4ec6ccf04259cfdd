//! The flight problem and its stepping loop.

use super::settings::{FlightSettings, Integrator};
use super::start::initial_conditions;
use crate::error::AnalysisError;
use crate::integrate::{rk4_step, AdaptiveSettings, Dopri5};
use crate::scenario::{ReferencePoint, Scenario};
use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};
use waverider_design::{ControlLaw, ControlOutput, FlightLaw, GainScalar};
use waverider_model::plant::{GAMMA, THETA, V};
use waverider_model::{InputVector, MassStatePlant, MassStateVector, StateVector, MASS};

/// Index of the ground distance flown (m) in the flight state `(h, V, γ, θ, q, m, x)`.
pub const DISTANCE: usize = 6;

/// What happened during a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The propellant is gone: thrust is zero from here on.
    PropellantExhausted,
    /// The state left the model's domain; the run stopped.
    DomainExit,
    /// A state became NaN or infinite; the run stopped.
    NonFinite,
    /// The integrator failed; the run stopped.
    IntegratorFailure,
    /// The controller refused a reference; the run stopped.
    ReferenceRefused,
    /// The controller's model cannot trim at the reference inside the AoA limits (the
    /// AoA saturation holds the command at the limit); the run goes on.
    ReferenceBeyondAlphaLimits,
}

/// An event with its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Time, s.
    pub t_s: f64,
    /// What happened.
    pub kind: EventKind,
    /// Details, naming the quantity and the limit.
    pub message: String,
}

/// Progress of a run, for progress bars.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time, s.
    pub t_s: f64,
    /// Scenario duration, s.
    pub duration_s: f64,
}

/// One control instant as the observers see it: the measured state, the control just
/// computed from it (applied over the next hold interval), the law that computed it. On the
/// scalar `G` of the gains (`f64`, or dual numbers carrying sensitivities to the gains).
#[derive(Clone, Copy)]
pub struct StepView<'a, G: GainScalar = f64> {
    /// Step index k (t = k dt).
    pub k: usize,
    /// Time, s.
    pub t_s: f64,
    /// The hold interval (control period) that follows this instant, s.
    pub dt_s: f64,
    /// `(h, V, γ, θ, q, m, distance)` in SI (m, m/s, rad, rad, rad/s, kg, m).
    pub state: &'a SVector<G, 7>,
    /// The control computed at this state.
    pub control: &'a ControlOutput<G>,
    /// The inputs the law held in that computation (inside θ̇_c, q̇_c and η_bal): those
    /// applied over the previous hold interval (at k = 0 the scenario's initial inputs).
    pub held_input: InputVector<G>,
    /// The control law, with its current reference and fuel-gauge mass (analyses that need
    /// the paper's structure ask for [`FlightLaw::paper_structure`]).
    pub law: &'a dyn FlightLaw<Gain = G>,
    /// Index of the current reference segment.
    pub segment: usize,
    /// The current reference.
    pub reference: ReferencePoint,
    /// Steps of the current segment: its first step and the step where it ends.
    pub segment_steps: (usize, usize),
    /// Number of hold intervals of the whole scenario.
    pub n_steps: usize,
    /// Speed of sound of the Mach number, m/s.
    pub speed_of_sound_mps: f64,
    /// This is the scenario's last instant: no step follows.
    pub last: bool,
}

impl<G: GainScalar> std::fmt::Debug for StepView<'_, G> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StepView")
            .field("k", &self.k)
            .field("t_s", &self.t_s)
            .field("state", self.state)
            .field("control", self.control)
            .field("held_input", &self.held_input)
            .field("law", &self.law.name())
            .field("segment", &self.segment)
            .field("reference", &self.reference)
            .field("last", &self.last)
            .finish_non_exhaustive()
    }
}

impl<G: GainScalar> StepView<'_, G> {
    /// The longitudinal state `(h, V, γ, θ, q)`.
    #[inline]
    pub fn x5(&self) -> StateVector<G> {
        let x = self.state;
        SVector::from([x[0], x[1], x[2], x[3], x[4]])
    }

    /// The inputs applied over the next hold interval `(η, δ rad)`.
    #[inline]
    pub fn input(&self) -> InputVector<G> {
        SVector::from([self.control.eta, self.control.delta_rad])
    }

    /// Angle of attack θ − γ, rad.
    #[inline]
    pub fn alpha_rad(&self) -> G {
        self.state[THETA] - self.state[GAMMA]
    }

    /// Mach number.
    #[inline]
    pub fn mach(&self) -> G {
        self.state[V] / self.speed_of_sound_mps
    }
}

/// How a flight ended.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightEnd<G = f64> {
    /// Hold intervals integrated.
    pub steps: usize,
    /// Time reached, s.
    pub t_s: f64,
    /// The final state `(h, V, γ, θ, q, m, distance)`.
    pub state: SVector<G, 7>,
    /// The initial mass, kg.
    pub initial_mass_kg: f64,
    /// The run reached the scenario's end.
    pub completed: bool,
    /// Events in the order they happened.
    pub events: Vec<Event>,
}

/// Something that watches a flight. Every method but [`Observer::step`] has an empty
/// default; a tuple of observers is an observer that calls each in order.
pub trait Observer<G: GainScalar = f64> {
    /// Called at every control instant, after the control is computed and before the step.
    fn step(&mut self, view: &StepView<'_, G>);
    /// Called when an event happens (also collected in [`FlightEnd::events`]).
    fn event(&mut self, _event: &Event) {}
    /// Called once at the end.
    fn finish(&mut self, _end: &FlightEnd<G>) {}
}

impl<G: GainScalar, O: Observer<G> + ?Sized> Observer<G> for &mut O {
    #[inline]
    fn step(&mut self, view: &StepView<'_, G>) {
        (**self).step(view)
    }
    fn event(&mut self, event: &Event) {
        (**self).event(event)
    }
    fn finish(&mut self, end: &FlightEnd<G>) {
        (**self).finish(end)
    }
}

macro_rules! tuple_observer {
    ($($name:ident . $i:tt),+) => {
        impl<G: GainScalar, $($name: Observer<G>),+> Observer<G> for ($($name,)+) {
            #[inline]
            fn step(&mut self, view: &StepView<'_, G>) {
                $(self.$i.step(view);)+
            }
            fn event(&mut self, event: &Event) {
                $(self.$i.event(event);)+
            }
            fn finish(&mut self, end: &FlightEnd<G>) {
                $(self.$i.finish(end);)+
            }
        }
    };
}
tuple_observer!(A.0);
tuple_observer!(A.0, B.1);
tuple_observer!(A.0, B.1, C.2);
tuple_observer!(A.0, B.1, C.2, D.3);
tuple_observer!(A.0, B.1, C.2, D.3, E.4);

/// A flight: the simulated plant, the control law, the scenario and the settings, with the
/// initial state and held inputs. Built once ([`Flight::new`]), then flown ([`Flight::run`]).
///
/// The plant is any [`MassStatePlant`] (the built-in truth or design vehicle, or a user's
/// own), the law any [`FlightLaw`] (the paper's [`ControlLaw`] by default). Generic over
/// the scalar of the law's gains `G = L::Gain`: with `f64` it is the simulator; with
/// `DualSVec64<N>` gains every state, control and observed quantity carries its exact
/// derivative with respect to the N seeded gains (forward mode through the whole flight,
/// RK4 only). The fuel-gauge refresh hands the controller the measured mass's value: the
/// sensitivity through the controller's mass estimate is not carried (the plant's mass
/// itself is).
#[derive(Debug, Clone)]
pub struct Flight<'a, P: MassStatePlant, L: FlightLaw + Clone = ControlLaw> {
    plant: &'a P,
    law: L,
    scenario: &'a Scenario,
    settings: FlightSettings,
    speed_of_sound_mps: f64,
    x0: MassStateVector<f64>,
    u0: InputVector<f64>,
}

impl<'a, P: MassStatePlant, G: GainScalar, L: FlightLaw<Gain = G> + Clone> Flight<'a, P, L> {
    /// The flight of `scenario` with `law` against `plant`: validates the settings and sets
    /// the initial state (a trimmed start is the plant's trim; a free start holds the
    /// plant's trim inputs at the first reference). The scenario's Mach numbers are turned
    /// into speeds with the law's speed of sound ([`FlightLaw::speed_of_sound_mps`]).
    pub fn new(
        plant: &'a P,
        law: L,
        scenario: &'a Scenario,
        settings: FlightSettings,
    ) -> Result<Self, AnalysisError> {
        settings.validate(scenario.duration_s)?;
        let speed_of_sound_mps = law.speed_of_sound_mps();
        if G::NDERIV > 0 && settings.integrator != Integrator::Rk4 {
            return Err(AnalysisError::refused(
                "integrator",
                "a flight on dual-number gains integrates with RK4 only",
            ));
        }
        let (x0, u0) = initial_conditions(plant, speed_of_sound_mps, scenario)?;
        Ok(Flight {
            plant,
            law,
            scenario,
            settings,
            speed_of_sound_mps,
            x0,
            u0,
        })
    }

    /// The initial state `(h, V, γ, θ, q, m)` and held inputs.
    pub fn initial_state(&self) -> (MassStateVector<f64>, InputVector<f64>) {
        (self.x0, self.u0)
    }

    /// Number of hold intervals of the scenario.
    pub fn n_steps(&self) -> usize {
        (self.scenario.duration_s / self.settings.dt_s).round() as usize
    }

    /// The settings.
    pub fn settings(&self) -> &FlightSettings {
        &self.settings
    }

    /// The law as built (before the flight changes its reference or mass).
    pub fn law(&self) -> &L {
        &self.law
    }

    /// Speed of sound of the scenario's Mach numbers (the law's), m/s.
    pub fn speed_of_sound_mps(&self) -> f64 {
        self.speed_of_sound_mps
    }

    /// Flies the scenario, reporting every control instant to `observers`.
    pub fn run<O: Observer<G>>(&self, observers: &mut O) -> Result<FlightEnd<G>, AnalysisError> {
        let mut law = self.law.clone();
        let scenario = self.scenario;
        let plant = self.plant;
        let dt = self.settings.dt_s;
        let sos = self.speed_of_sound_mps;
        let n_steps = self.n_steps();
        let refresh_steps = ((self.settings.mass_refresh_s / dt).round() as usize).max(1);
        let switch_steps: Vec<usize> = scenario
            .references
            .iter()
            .map(|r| (r.t_s / dt).round() as usize)
            .collect();
        let x0 = self.x0;
        let mut u: InputVector<G> = self.u0.map(G::from);
        let mut x: SVector<G, 7> =
            SVector::from([x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], 0.0]).map(G::from);
        let dry = plant.dry_mass_kg();
        let mut events = Vec::new();
        let push = |events: &mut Vec<Event>, observers: &mut O, e: Event| {
            observers.event(&e);
            events.push(e);
        };
        let mut seg = 0usize;
        let mut dopri = match self.settings.integrator {
            Integrator::Dopri5 { rtol, atol } => Some(Dopri5::<7>::new(AdaptiveSettings {
                rtol,
                atol,
                ..AdaptiveSettings::default()
            })?),
            Integrator::Rk4 => None,
        };
        let mut propellant_flagged = x[MASS].re() <= dry;
        let mut steps_done = 0usize;
        let mut completed = true;
        if let Some(e) = reference_beyond_alpha_limits(&law, 0.0) {
            push(&mut events, observers, e);
        }

        for k in 0..=n_steps {
            // A stop asked for (Ctrl-C, SIGTERM, Python) ends the flight without a result.
            crate::interrupt::check()?;
            let t = k as f64 * dt;
            // Reference schedule.
            while seg + 1 < switch_steps.len() && k >= switch_steps[seg + 1] {
                seg += 1;
                let r = scenario.references[seg];
                match law.set_reference(r.altitude_m, r.mach * sos) {
                    Err(e) => {
                        let e = Event {
                            t_s: t,
                            kind: EventKind::ReferenceRefused,
                            message: e.to_string(),
                        };
                        push(&mut events, observers, e);
                        completed = false;
                    }
                    Ok(()) => {
                        if let Some(e) = reference_beyond_alpha_limits(&law, t) {
                            push(&mut events, observers, e);
                        }
                    }
                }
            }
            if !completed {
                break;
            }
            if k > 0 && k % refresh_steps == 0 {
                law.set_mass(x[MASS].re());
            }
            let x5: StateVector<G> = SVector::from([x[0], x[1], x[2], x[3], x[4]]);
            let held_input = u;
            let out = law.control(&x5, &held_input);
            u = SVector::from([out.eta, out.delta_rad]);
            let last = k == n_steps;
            observers.step(&StepView {
                k,
                t_s: t,
                dt_s: dt,
                state: &x,
                control: &out,
                held_input,
                law: &law,
                segment: seg,
                reference: scenario.references[seg],
                segment_steps: (
                    switch_steps[seg],
                    switch_steps.get(seg + 1).copied().unwrap_or(n_steps),
                ),
                n_steps,
                speed_of_sound_mps: sos,
                last,
            });
            if last {
                break;
            }
            // The law's own states (integrators, estimates) over the coming interval.
            law.advance(&x5, &out, dt);

            // Advance one hold interval.
            let next = match dopri.as_mut() {
                None => Ok(rk4_step(&mut |_t, z| flight_rhs(plant, z, &u), t, &x, dt)),
                // Only for f64 gains (refused in `new` otherwise), where `re` and `G::from`
                // are the identity.
                Some(d) => {
                    let uf = u.map(|v| v.re());
                    d.integrate(
                        &mut |_t, z: &SVector<f64, 7>| flight_rhs(plant, z, &uf),
                        t,
                        t + dt,
                        &x.map(|v| v.re()),
                    )
                    .map(|(z, _)| z.map(G::from))
                }
            };
            steps_done = k + 1;
            let t_next = t + dt;
            match next {
                Ok(z) => x = z,
                Err(e) => {
                    let e = Event {
                        t_s: t_next,
                        kind: EventKind::IntegratorFailure,
                        message: e.to_string(),
                    };
                    push(&mut events, observers, e);
                    completed = false;
                    break;
                }
            }
            if x[MASS].re() <= dry {
                x[MASS] = G::from(dry);
                if !propellant_flagged {
                    propellant_flagged = true;
                    let e = Event {
                        t_s: t_next,
                        kind: EventKind::PropellantExhausted,
                        message: format!("propellant exhausted: mass reached the dry mass {dry} kg; thrust is zero from here on"),
                    };
                    push(&mut events, observers, e);
                }
            }
            let xm: MassStateVector<f64> =
                SVector::from([x[0], x[1], x[2], x[3], x[4], x[5]]).map(|v| v.re());
            if let Err(e) = plant.check_domain(&xm, &u.map(|v| v.re())) {
                let kind = if xm.iter().all(|v| v.is_finite()) {
                    EventKind::DomainExit
                } else {
                    EventKind::NonFinite
                };
                let e = Event {
                    t_s: t_next,
                    kind,
                    message: format!("the state left the model's domain: {e}"),
                };
                push(&mut events, observers, e);
                completed = false;
                break;
            }
        }
        let end = FlightEnd {
            steps: steps_done,
            t_s: steps_done as f64 * dt,
            state: x,
            initial_mass_kg: x0[MASS],
            completed,
            events,
        };
        observers.finish(&end);
        Ok(end)
    }
}

/// The vector field of the flight state `(h, V, γ, θ, q, m, distance)` with inputs `u` held.
#[inline]
fn flight_rhs<P: MassStatePlant, S: DualNum<Primitive = f64> + Copy>(
    plant: &P,
    z: &SVector<S, 7>,
    u: &InputVector<S>,
) -> SVector<S, 7> {
    let xm: MassStateVector<S> = SVector::from([z[0], z[1], z[2], z[3], z[4], z[5]]);
    let (d, ground_speed) = plant.mass_state_derivatives(&xm, u);
    SVector::from([d[0], d[1], d[2], d[3], d[4], d[5], ground_speed])
}

/// The event of a reference whose trim AoA lies outside the AoA limits, if it does.
fn reference_beyond_alpha_limits<L: FlightLaw>(law: &L, t_s: f64) -> Option<Event> {
    let r = law.reference();
    if r.trim_within_alpha_limits {
        return None;
    }
    let (lo, hi) = law.limits().alpha_rad;
    Some(Event {
        t_s,
        kind: EventKind::ReferenceBeyondAlphaLimits,
        message: format!(
            "the controller's model trims the reference ({} m, {:.0} m/s) at alpha = {:.2} deg, outside [{:.1}, {:.1}] deg: the AoA saturation holds the command",
            r.altitude_m,
            r.speed_mps,
            r.theta0_rad.to_degrees(),
            lo.to_degrees(),
            hi.to_degrees()
        ),
    })
}
