//! The flight core: the paper's controller flying a simulated vehicle, as a problem that is
//! built, then stepped, reporting every step to observers.
//!
//! The state is `(h, V, γ, θ, q, m)` plus the ground distance `ẋ = V cos γ`. At the start of
//! each step the controls are computed from the measured state (perfect measurements) and
//! held through the step (zero-order hold). Fixed-step RK4 (default dt = 0.01 s) or, as the
//! accuracy reference, Dormand–Prince 5(4) with error control over each hold interval. The
//! run stops with an error event on a non-finite state or when the state leaves the model's
//! domain.
//!
//! ```text
//! Flight::new(plant, law, scenario, settings)      the problem (validated, initial state)
//!    └─ run(&mut observers) ─ for each control instant k:
//!         reference switch → events     fuel-gauge refresh     u = law(x, u_held)
//!         observers.step(StepView { k, t, x, control, law, reference, … })
//!         integrate one hold interval → propellant / domain / integrator events
//!       observers.finish(&FlightEnd)  →  FlightEnd (final state, events, completed)
//! ```
//!
//! Everything that watches a flight is an [`Observer`]: the trajectory [`Recorder`], the
//! [`TrackingObserver`] (segment errors, AoA and pitch-rate peaks, saturation activity),
//! [`ProgressObserver`]; [`simulate`] is the composition of those. A new command adds its own
//! observer (a tuple of observers is an observer) and never copies the loop. Buffers are
//! allocated before the loop: no allocation per step.

mod core;
mod law;
mod lyapunov;
mod observers;
mod sample;
mod settings;
mod simulate;
mod start;

pub use self::core::{Event, EventKind, Flight, FlightEnd, Observer, Progress, StepView};
pub use law::{IntegralLawDesign, LawChoice, LawDesign, PaperLaw};
pub use lyapunov::{
    EstimateJumps, ExtendedCheck, ExtendedParts, ExtendedSample, Jump, JumpKind, LyapunovObserver,
    LyapunovSample,
};
pub use observers::{
    Peaks, ProgressObserver, Recorder, SaturationFractions, SegmentSummary, TrackingObserver,
};
pub use sample::{Sample, Trajectory};
pub use settings::{
    FlightSettings, Integrator, SimulationSettings, TrackingCriteria, MAX_PERIOD_S,
};
pub(crate) use simulate::{is_paper_law, paper_law_name};
pub use simulate::{simulate, FinalState, SimulationResult, Summary};
pub use start::{build_control_law, initial_conditions, StartDesign};
