//! The Lyapunov functions along a flight, as an observer: W₀, W₁, W₂ and their time
//! derivatives at every control instant, by one dual-number evaluation each, along the
//! simulated plant's flow, along the controller's own model flow (11) and along its feedback
//! form (15), with the latter split into the terms of the proof
//! ([`waverider_design::decomposition`]). So, exactly at every instant,
//!
//! ```text
//! Ẇ(plant) = Σ terms + residual (round-off) + reduction (model (11) − (15)) + model error (plant − model)
//! ```
//!
//! Where the law changes (a reference switch, a fuel-gauge refresh) W jumps; the observer
//! records each [`Jump`] (new law minus old law at the same state). A law with states of its
//! own (the integral law's estimates) changes at every instant: the check of an interval
//! uses the law as it was over that interval, and the jumps are summed ([`EstimateJumps`]).
//!
//! The law's W₂ contains q_c, hence θ̇_c, computed with the inputs held over the hold
//! interval: W along the path is smooth inside an interval and is evaluated with that
//! interval's input. The independent check ([`LyapunovObserver::max_ad_fd_rel_error`])
//! compares, over each interval `[t_k, t_k+1]` with input `u_k`,
//!
//! ```text
//! (W(x_k+1; u_k) − W(x_k; u_k)) / dt   against   (Ẇ(x_k; u_k) + Ẇ(x_k+1; u_k)) / 2
//! ```
//!
//! (the trapezoid rule, error O(dt² Ẅ)), skipping intervals across which the law changed
//! (a reference switch or a fuel-gauge refresh) or a branch of the law switched (a
//! saturation, or the altitude and energy saturations ψ', ψ_e': W₁ and W₂ kink or jump
//! there). The disagreement is relative to the largest
//! |Ẇ| of that function over the flight, so that it means something where Ẇ crosses zero.

use super::core::{Observer, StepView};
use serde::{Deserialize, Serialize};
use waverider_design::{
    ControlLaw, IntegralLaw, LyapunovDecomposition, LyapunovFunction, LyapunovRates, Saturations,
    TrimCorrection,
};
use waverider_model::{InputVector, MassStatePlant, MassStateVector, Plant, StateVector};

/// W and Ẇ at one control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovSample {
    /// Time, s.
    pub t_s: f64,
    /// Along the simulated plant's vector field, with the input applied from this instant.
    pub along_plant: LyapunovRates,
    /// Along the controller's own model (what the controller believes happens).
    pub along_model: LyapunovRates,
    /// Along the feedback form (15) the proof assumes, with Ẇ split into the proof's terms.
    pub decomposition: LyapunovDecomposition,
    /// Saturations active in this control computation.
    pub saturations: Saturations,
    /// Index of the reference segment.
    pub segment: usize,
    /// The measured state `(h, V, γ, θ, q)` (centre of mass, SI).
    pub state: StateVector<f64>,
    /// The law changed since the previous instant (a [`Jump`] was recorded here).
    pub law_changed: bool,
    /// The reference (h₀, V₀) switched since the previous instant.
    pub reference_switched: bool,
    /// For a law with estimates ([`FlightLaw::estimate_structure`]): the extended function
    /// W_I (I4) and its rate by part.
    pub extended: Option<ExtendedSample>,
}

/// The extended function `W_I = W₂ + Σ (c_i/2)(β̂_i − β_i)²` (I4) of a law with estimates
/// at one control instant, with β the plant's equivalent error there
/// ([`ControlLaw::equivalent_error`]), and its rate over the hold interval that follows:
///
/// ```text
/// Ẇ_I = Ẇ₂(plant) + (J + ΔQ + D) / dt
/// J  = W₂(x; β̂ₖ₊₁) − W₂(x; β̂ₖ)                      the estimates move inside θ_c, q_c
/// ΔQ = Q(β̂ₖ₊₁; β) − Q(β̂ₖ; β),  Q(β̂; β) = Σ (c_i/2)(β̂_i − β_i)²
/// D  = Q(β̂ₖ; βₖ) − Q(β̂ₖ; βₖ₋₁)                       the plant's error drifts
/// ```
///
/// split, with the gradient parts g_i of the updates (I5) and the rates applied
/// `a_i = (β̂ₖ₊₁,i − β̂ₖ,i)/dt`, into
///
/// ```text
/// Ẇ₂(plant) = Ẇ₂(corrected model) + Σ c_i g_i (β_i − β̂_i) + outside      (I8)
/// Ẇ_I = Ẇ₂(corrected model) + outside + Σ c_i (β_i − β̂_i)(g_i − a_i) + J/dt + Σ c_i a_i² dt/2 + D/dt
/// ```
///
/// where `Σ c_i (β_i − β̂_i)(g_i − a_i)` is the anti-windup (updates held), the projection
/// and the altitude integral `c_b (b̂ − b) a_h / T_I` (I9): the model error along the
/// directions of (I2) is cancelled wherever no update is held. `outside` is the model error
/// outside those directions (the h and θ rows, kinematic in every plant: round-off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExtendedSample {
    /// W_I at the instant.
    pub w: f64,
    /// Ẇ_I over the interval that follows (see the type's documentation).
    pub rate: f64,
    /// The estimates β̂ₖ `[b̂ rad, d̂ m/s², r̂ rad/s²]`.
    pub estimates: [f64; 3],
    /// The plant's equivalent error β `[b rad, d m/s², r rad/s²]`.
    pub equivalent_error: [f64; 3],
    /// Ẇ₂ along the plant minus along the corrected model: the model error of W₂.
    pub model_error_w2: f64,
    /// `Σ c_i g_i (β_i − β̂_i)`: the part of it along the directions of (I2), which the
    /// gradient updates cancel.
    pub along_directions: f64,
    /// The parts of Ẇ_I that W₂ does not have.
    pub parts: ExtendedParts,
}

/// The parts of Ẇ_I (I9) beyond Ẇ₂'s terms, W per second ([`ExtendedSample`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExtendedParts {
    /// `J / dt`: W₂ moving with the estimates.
    pub estimate_hold: f64,
    /// `c_b (b̂ − b) a_h / T_I` while b̂ is not held.
    pub altitude_integral: f64,
    /// `Σ_held c_i (β_i − β̂_i) g_i`: the model error of the updates the anti-windup held.
    pub anti_windup: f64,
    /// `Σ_moving c_i (β_i − β̂_i)(g_i + [a_h/T_I] − a_i)`: the projection (round-off when
    /// no estimate is at a bound).
    pub projection: f64,
    /// `Σ c_i a_i² dt / 2`: the forward-Euler step.
    pub estimate_step: f64,
    /// `D / dt`: the drift of the plant's equivalent error.
    pub error_drift: f64,
    /// The model error outside the directions of (I2).
    pub outside: f64,
}

/// `Q(β̂; β) = Σ (c_i/2)(β̂_i − β_i)²`, the estimates' part of W_I (I4).
fn estimate_part(weights: &[f64; 3], estimates: &[f64; 3], error: &[f64; 3]) -> f64 {
    (0..3)
        .map(|i| 0.5 * weights[i] * (estimates[i] - error[i]).powi(2))
        .sum()
}

impl LyapunovSample {
    /// What the reduction to point D neglects: `Ẇ` along the controller's full model (11)
    /// minus `Ẇ` along its feedback form (15), for `f`.
    pub fn reduction(&self, f: LyapunovFunction) -> f64 {
        f.rate(&self.along_model) - f.rate(&self.decomposition.feedback_form)
    }

    /// The model error: `Ẇ` along the simulated plant minus `Ẇ` along the controller's
    /// model, for `f`.
    pub fn model_error(&self, f: LyapunovFunction) -> f64 {
        f.rate(&self.along_plant) - f.rate(&self.along_model)
    }
}

/// Why the law changed between two control instants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JumpKind {
    /// The reference (h₀, V₀) switched.
    ReferenceSwitch,
    /// The fuel-gauge refresh handed the controller a new mass (θ₀, Λ₀ and l_e move).
    MassRefresh,
}

/// A jump of W₀, W₁, W₂ where the law changed: the new law's W at the state minus the old
/// law's, both with the inputs each held there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Jump {
    /// Time, s.
    pub t_s: f64,
    /// What changed.
    pub kind: JumpKind,
    /// Jump of W₀, W₁, W₂.
    pub jump: [f64; 3],
    /// W₀, W₁, W₂ after the jump.
    pub after: [f64; 3],
}

/// What the check keeps of the previous instant: its input, W and Ẇ along the plant with
/// that input, the law's fingerprint (reference altitude and speed, fuel-gauge mass) and
/// the branches of the law.
#[derive(Debug, Clone, Copy)]
struct Previous {
    t_s: f64,
    input: InputVector<f64>,
    rates: LyapunovRates,
    law: (f64, f64, f64),
    branches: Branches,
    /// For a law with estimates: what the next instant needs of this one's W_I.
    extended: Option<ExtendedStart>,
}

/// What the check of W_I over an interval keeps of the instant that starts it.
#[derive(Debug, Clone, Copy)]
struct ExtendedStart {
    /// The estimate jump J predicted there.
    jump: f64,
    /// The plant's equivalent error there (for the next instant's drift).
    error: [f64; 3],
    /// The move of the estimates switched a saturation there.
    switches: bool,
}

/// Something that receives every [`LyapunovSample`] as it is made (e.g. the increase-interval
/// tracker of `verify flight`), whatever the observer keeps.
pub type LyapunovSink<'s> = &'s mut dyn FnMut(&LyapunovSample);

/// Records [`LyapunovSample`]s and checks the dual-number Ẇ against the recorded W.
pub struct LyapunovObserver<'p, 's, P: MassStatePlant> {
    plant: &'p P,
    samples: Vec<LyapunovSample>,
    /// Keep one sample every this many instants (1: all).
    record_every: usize,
    sink: Option<LyapunovSink<'s>>,
    /// The previous instant.
    previous: Option<Previous>,
    /// Per function (W₀, W₁, W₂): largest |AD − FD| and largest |Ẇ| seen.
    worst_gap: [f64; 3],
    largest_rate: [f64; 3],
    /// Where each worst gap was found (end of the interval), s.
    worst_at_s: [f64; 3],
    intervals_checked: usize,
    /// The law of the previous instant, kept from its last change (for the jumps).
    previous_law: Option<ControlLaw>,
    jumps: Vec<Jump>,
    /// For a law with states of its own (the integral law's estimates): the law as it was
    /// over the interval just flown, and the jumps of W where the states moved.
    interval_law: Option<ControlLaw>,
    estimate_jumps: EstimateJumps,
    /// For a law with estimates: the law with the next estimates (for J), and the check of
    /// W_I's change over each interval against its rate.
    next_law: Option<ControlLaw>,
    extended_check: ExtendedCheck,
}

/// The check of W_I along a flight: over each hold interval checked (as W₀, W₁, W₂'s),
/// its change `W_I(x_k+1; β̂_k+1, β_k+1) − W_I(x_k; β̂_k, β_k)` against the trapezoid of Ẇ₂
/// plus the jump J and the change of the estimates' part Q predicted at the interval's
/// start; and the completeness of the split of Ẇ_I into its parts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ExtendedCheck {
    /// Largest |change/dt − predicted rate| over the intervals checked, relative to
    /// `largest_rate`.
    pub max_rel_error: f64,
    /// Largest of |Ẇ_I| and |Ẇ₂| (along the plant) over the flight: the change compared is
    /// W₂'s plus J, and where the updates cancel the model error |Ẇ_I| is much smaller than
    /// the |Ẇ₂| whose trapezoid error the check carries.
    pub largest_rate: f64,
    /// Where the largest disagreement was found (end of its interval), s.
    pub worst_at_s: f64,
    /// Largest |Ẇ₂ model error − Σ c_i g_i (β_i − β̂_i)| (the model error outside the
    /// directions of (I2)), relative to the largest |Ẇ₂ model error|.
    pub max_outside_rel: f64,
    /// Largest |Ẇ₂ model error|.
    pub largest_model_error_w2: f64,
    #[serde(skip)]
    worst_gap: f64,
    #[serde(skip)]
    worst_outside: f64,
}

/// The jumps of W₀, W₁, W₂ where a law's own states moved between two control instants
/// (the integral law's estimates, advanced once per control period: the integrated
/// estimate-hold term of `docs/integral-law.md`, (I9)), at the same state and input.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EstimateJumps {
    /// Control instants where the states moved.
    pub count: usize,
    /// Sum of the jumps, per function.
    pub total: [f64; 3],
    /// Largest |jump|, per function.
    pub largest: [f64; 3],
}

impl<'p, 's, P: MassStatePlant> LyapunovObserver<'p, 's, P> {
    /// An observer of a flight against `plant` that keeps every sample (room for
    /// `n_steps + 1`).
    pub fn new(plant: &'p P, n_steps: usize) -> Self {
        Self::with_sink(plant, n_steps, 1, None)
    }

    /// An observer that hands every sample to `sink` and keeps one every `record_every`
    /// instants (the first and the last always), for long flights.
    pub fn with_sink(
        plant: &'p P,
        n_steps: usize,
        record_every: usize,
        sink: Option<LyapunovSink<'s>>,
    ) -> Self {
        let record_every = record_every.max(1);
        LyapunovObserver {
            plant,
            samples: Vec::with_capacity(n_steps / record_every + 2),
            record_every,
            sink,
            previous: None,
            worst_gap: [0.0; 3],
            largest_rate: [0.0; 3],
            worst_at_s: [0.0; 3],
            intervals_checked: 0,
            previous_law: None,
            jumps: Vec::new(),
            interval_law: None,
            estimate_jumps: EstimateJumps::default(),
            next_law: None,
            extended_check: ExtendedCheck::default(),
        }
    }

    /// The check of the extended function W_I (all zero for a law without estimates).
    pub fn extended_check(&self) -> ExtendedCheck {
        let mut c = self.extended_check;
        c.max_rel_error = c.worst_gap / c.largest_rate.max(f64::MIN_POSITIVE);
        c.max_outside_rel = c.worst_outside / c.largest_model_error_w2.max(f64::MIN_POSITIVE);
        c
    }

    /// The jumps of W where the law's own states moved (all zero for the paper's law).
    pub fn estimate_jumps(&self) -> EstimateJumps {
        self.estimate_jumps
    }

    /// The samples kept (every control instant unless built with `record_every` > 1).
    pub fn samples(&self) -> &[LyapunovSample] {
        &self.samples
    }

    /// The samples kept, by value.
    pub fn into_samples(self) -> Vec<LyapunovSample> {
        self.samples
    }

    /// The jumps of W where the law changed (reference switches, fuel-gauge refreshes).
    pub fn jumps(&self) -> &[Jump] {
        &self.jumps
    }

    /// Largest disagreement between the dual-number Ẇ and the trapezoid check over the
    /// intervals checked, per function (W₀, W₁, W₂), relative to that function's largest
    /// |Ẇ| over the flight; and the number of intervals checked.
    pub fn max_ad_fd_rel_error(&self) -> ([f64; 3], usize) {
        let rel = std::array::from_fn(|i| {
            self.worst_gap[i] / self.largest_rate[i].max(f64::MIN_POSITIVE)
        });
        (rel, self.intervals_checked)
    }

    /// Where the worst disagreement of each function was found (end of its interval), s.
    pub fn worst_at_s(&self) -> [f64; 3] {
        self.worst_at_s
    }

    /// The plant's flow `(ḣ, V̇, γ̇, θ̇, q̇)` at `x` with `u`.
    fn plant_flow(&self, x: &MassStateVector<f64>, u: &InputVector<f64>) -> StateVector<f64> {
        let (d, _) = self.plant.mass_state_derivatives(x, u);
        d.fixed_rows::<5>(0).into_owned()
    }

    /// W_I and its rate at instant `v` for the integral law `il` (whose compensated law is
    /// `law`), with the plant's flow `flow`, the rates along the plant and the corrected
    /// model, and the equivalent error of the previous instant (`None` after a change of
    /// the law): see [`ExtendedSample`]. Also J, for the check.
    fn extended(
        &mut self,
        il: &IntegralLaw,
        v: &StepView<'_>,
        flow: &StateVector<f64>,
        along_plant: &LyapunovRates,
        along_model: &LyapunovRates,
        previous_error: Option<[f64; 3]>,
    ) -> (ExtendedSample, f64, bool) {
        let law = il.paper_law();
        let x5 = v.x5();
        let u = v.input();
        let dt = v.dt_s;
        let error = law.equivalent_error(&x5, flow, &u);
        let estimates = il.estimates();
        let parts = il.update_parts(&x5, v.control);
        let (next, hold) = il.next_estimates_from(&x5, v.control, &parts, dt);
        let c = il.weights();
        // J: W₂ at the same state and input with the next estimates.
        let next_law = match &mut self.next_law {
            Some(l) => {
                l.clone_from(law);
                l
            }
            None => self.next_law.insert(law.clone()),
        };
        next_law.set_correction(Some(TrimCorrection {
            attitude_rad: next[0],
            specific_force_mps2: next[1],
            pitch_acceleration_rad_s2: next[2],
        }));
        let x_d = law.to_feedback_coordinates(&x5);
        let jump = next_law.w2(&x_d, &u) - law.w2(&x_d, &u);
        // The move of the estimates switches a saturation at this state: J is then a jump
        // of W₂ across a kink, not the smooth estimate hold.
        let switches = next_law.control(&x5, &v.held_input).saturations != v.control.saturations;
        let q_now = estimate_part(&c, &estimates, &error);
        let q_next = estimate_part(&c, &next, &error);
        let drift = previous_error.map_or(0.0, |p| q_now - estimate_part(&c, &estimates, &p));
        let rate = along_plant.w2_dot + (jump + (q_next - q_now) + drift) / dt;

        let model_error_w2 = along_plant.w2_dot - along_model.w2_dot;
        let along_directions: f64 = (0..3)
            .map(|i| c[i] * parts.gradient[i] * (error[i] - estimates[i]))
            .sum();
        let frozen = hold.frozen();
        let mut p = ExtendedParts {
            estimate_hold: jump / dt,
            error_drift: drift / dt,
            outside: model_error_w2 - along_directions,
            ..ExtendedParts::default()
        };
        for i in 0..3 {
            let applied = (next[i] - estimates[i]) / dt;
            let weight = c[i] * (error[i] - estimates[i]);
            p.estimate_step += 0.5 * c[i] * applied * applied * dt;
            if frozen[i] {
                p.anti_windup += weight * parts.gradient[i];
            } else {
                let integral = if i == 0 {
                    parts.altitude_integral_rad_s
                } else {
                    0.0
                };
                p.altitude_integral -= weight * integral;
                p.projection += weight * (parts.gradient[i] + integral - applied);
            }
        }
        let check = &mut self.extended_check;
        check.largest_rate = check
            .largest_rate
            .max(rate.abs())
            .max(along_plant.w2_dot.abs());
        check.largest_model_error_w2 = check.largest_model_error_w2.max(model_error_w2.abs());
        check.worst_outside = check.worst_outside.max(p.outside.abs());
        (
            ExtendedSample {
                w: along_plant.w2 + q_now,
                rate,
                estimates,
                equivalent_error: error,
                model_error_w2,
                along_directions,
                parts: p,
            },
            jump,
            switches,
        )
    }

    fn rates(
        &self,
        law: &ControlLaw,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> LyapunovRates {
        let x5: StateVector<f64> = x.fixed_rows::<5>(0).into_owned();
        law.lyapunov_along(&x5, &self.plant_flow(x, u), u)
    }
}

/// Which side of every branch point of the law a state is on: the saturations of the
/// control computation, and those of ψ'(h − h₀) = sat(k_h (h − h₀), ±h̄) and
/// ψ_e'(ΔE) = sat(k_e ΔE, ±Ē) inside θ_c and X (h and V are the same in D coordinates).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Branches {
    saturations: Saturations,
    altitude_saturated: bool,
    energy_saturated: bool,
}

fn branches(law: &ControlLaw, v: &StepView<'_>) -> Branches {
    let (altitude_saturated, energy_saturated) = law.guidance_saturations(v.state[0], v.state[1]);
    Branches {
        saturations: v.control.saturations,
        altitude_saturated,
        energy_saturated,
    }
}

fn values(r: &LyapunovRates) -> [f64; 3] {
    [r.w0, r.w1, r.w2]
}

fn rates_of(r: &LyapunovRates) -> [f64; 3] {
    [r.w0_dot, r.w1_dot, r.w2_dot]
}

impl<P: MassStatePlant> Observer for LyapunovObserver<'_, '_, P> {
    fn step(&mut self, v: &StepView<'_>) {
        // The functions and the decomposition are the paper's: a law without its structure
        // is refused before the flight (`verify_flight`), and observes nothing here.
        let Some(law) = v.law.paper_structure() else {
            return;
        };
        let x: MassStateVector<f64> = v.state.fixed_rows::<6>(0).into_owned();
        let u = v.input();
        let x5 = v.x5();
        // The plant's flow at this instant, for Ẇ along it and for W_I's equivalent error.
        let flow = self.plant_flow(&x, &u);
        let along_plant = law.lyapunov_along(&x5, &flow, &u);
        let along_model = law.lyapunov_along(&x5, &law.model_derivatives(&x5, &u), &u);
        let has_states = !v.law.states().is_empty();
        let r = law.reference();
        let fingerprint = (r.altitude_m, r.speed_mps, law.model().mass_kg());
        let decomposition = law.decompose(&x5, &v.held_input, &u);
        let fingerprint_changed = self.previous.as_ref().is_some_and(|p| p.law != fingerprint);
        let extended = v.law.estimate_structure().map(|il| {
            let previous_error = self
                .previous
                .as_ref()
                .filter(|_| !fingerprint_changed)
                .and_then(|p| p.extended.map(|e| e.error));
            self.extended(il, v, &flow, &along_plant, &along_model, previous_error)
        });
        let mut law_changed = false;
        let mut reference_switched = false;
        if let (Some(p), Some(old_law)) = (&self.previous, &self.previous_law) {
            if fingerprint_changed {
                law_changed = true;
                let kind = if (p.law.0, p.law.1) != (fingerprint.0, fingerprint.1) {
                    reference_switched = true;
                    JumpKind::ReferenceSwitch
                } else {
                    JumpKind::MassRefresh
                };
                let before = old_law.lyapunov_along(&x5, &StateVector::zeros(), &v.held_input);
                let jump = std::array::from_fn(|i| values(&along_plant)[i] - values(&before)[i]);
                self.jumps.push(Jump {
                    t_s: v.t_s,
                    kind,
                    jump,
                    after: values(&along_plant),
                });
            }
        }
        if self.previous.is_none() || fingerprint_changed {
            self.previous_law = Some(law.clone());
        }
        if let Some(Previous {
            t_s: t_prev,
            input: up,
            rates: start,
            law: fp,
            branches: sat,
            extended: extended_start,
        }) = self.previous
        {
            // A branch of the law switching inside the interval makes θ_c, q_c (and W₁, W₂)
            // kink or jump there: such intervals are not smooth and are not checked.
            if fp == fingerprint && sat == branches(law, v) {
                // The interval just flown, with its own input u_k and the law as it was over
                // it (a law's own states moved at its end): W and Ẇ at its end.
                let flown = match (&self.interval_law, has_states) {
                    (Some(l), true) => l,
                    _ => law,
                };
                let end = self.rates(flown, &x, &up);
                if has_states {
                    let moved = self.rates(law, &x, &up);
                    let jump: [f64; 3] =
                        std::array::from_fn(|i| values(&moved)[i] - values(&end)[i]);
                    // W_I: its change over the interval (at its end with the input held over
                    // it and the moved estimates) against the trapezoid of Ẇ₂ plus the jump
                    // J predicted at its start. The estimates' part Q changes exactly by the
                    // ΔQ + D of its rate (both are differences of Q), which cancels.
                    // Intervals where the move of the estimates switches a saturation at either
                    // end are not smooth in the estimates and are not checked.
                    let smooth_move = |start_switch: bool| {
                        !start_switch
                            && flown.control(&v.x5(), &up).saturations == v.control.saturations
                    };
                    if let Some(ExtendedStart {
                        jump: predicted_jump,
                        ..
                    }) = extended_start.filter(|e| smooth_move(e.switches))
                    {
                        let dt = v.t_s - t_prev;
                        let change = moved.w2 - start.w2;
                        let predicted = 0.5 * dt * (start.w2_dot + end.w2_dot) + predicted_jump;
                        let check = &mut self.extended_check;
                        let gap = (change - predicted).abs() / dt;
                        if gap > check.worst_gap {
                            check.worst_gap = gap;
                            check.worst_at_s = v.t_s;
                        }
                    }
                    let j = &mut self.estimate_jumps;
                    j.count += 1;
                    for ((total, largest), jump) in j.total.iter_mut().zip(&mut j.largest).zip(jump)
                    {
                        *total += jump;
                        *largest = largest.max(jump.abs());
                    }
                }
                let dt = v.t_s - t_prev;
                let (w_start, rate_start) = (values(&start), rates_of(&start));
                let (w_end, rate_end) = (values(&end), rates_of(&end));
                for i in 0..3 {
                    let fd = (w_end[i] - w_start[i]) / dt;
                    let trapezoid = 0.5 * (rate_start[i] + rate_end[i]);
                    let gap = (fd - trapezoid).abs();
                    if gap > self.worst_gap[i] {
                        self.worst_gap[i] = gap;
                        self.worst_at_s[i] = v.t_s;
                    }
                }
                self.intervals_checked += 1;
            }
        }
        for (m, r) in self.largest_rate.iter_mut().zip(rates_of(&along_plant)) {
            *m = m.max(r.abs());
        }
        if has_states {
            match &mut self.interval_law {
                Some(l) => l.clone_from(law),
                None => self.interval_law = Some(law.clone()),
            }
        }
        self.previous = Some(Previous {
            t_s: v.t_s,
            input: u,
            rates: along_plant,
            law: fingerprint,
            branches: branches(law, v),
            extended: extended.map(|(e, jump, switches)| ExtendedStart {
                jump,
                error: e.equivalent_error,
                switches,
            }),
        });
        let sample = LyapunovSample {
            t_s: v.t_s,
            along_plant,
            along_model,
            decomposition,
            saturations: v.control.saturations,
            segment: v.segment,
            state: x5,
            law_changed,
            reference_switched,
            extended: extended.map(|(e, _, _)| e),
        };
        if let Some(sink) = self.sink.as_mut() {
            sink(&sample);
        }
        if v.k.is_multiple_of(self.record_every) || v.last {
            self.samples.push(sample);
        }
    }
}
