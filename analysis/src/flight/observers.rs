//! The observers `simulate` is made of: the trajectory recorder, the tracking statistics and
//! the progress reporter.

use super::core::{FlightEnd, Observer, Progress, StepView, DISTANCE};
use super::sample::{Sample, Trajectory};
use super::settings::TrackingCriteria;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use waverider_design::INTEGRAL_STATE_NAMES;
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::MASS;

/// Records one [`Sample`] every `stride` control instants and at the last one, with the
/// Lyapunov functions W₀, W₁, W₂ at the measured state.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    stride: usize,
    trajectory: Trajectory,
}

impl Recorder {
    /// A recorder of a flight of `n_steps` steps of `dt_s`, one sample every `sample_s`
    /// seconds (every step when `None`); the buffer is allocated here, not in the loop.
    pub fn new(sample_s: Option<f64>, dt_s: f64, n_steps: usize) -> Recorder {
        let stride = sample_s
            .map(|s| ((s / dt_s).round() as usize).max(1))
            .unwrap_or(1);
        Recorder {
            stride,
            trajectory: Trajectory::with_capacity(n_steps / stride + 2),
        }
    }

    /// The recorded trajectory.
    pub fn into_trajectory(self) -> Trajectory {
        self.trajectory
    }
}

impl Observer for Recorder {
    #[inline]
    fn step(&mut self, v: &StepView<'_>) {
        if !(v.k.is_multiple_of(self.stride) || v.last) {
            return;
        }
        let x = v.state;
        let out = v.control;
        let [w0, w1, w2] = v.law.lyapunov_values(&v.x5(), out);
        let sat = &out.saturations;
        let estimates = (v.law.state_names() == INTEGRAL_STATE_NAMES).then(|| v.law.states());
        self.trajectory.samples.push(Sample {
            t_s: v.t_s,
            altitude_m: x[H],
            speed_mps: x[V],
            mach: v.mach(),
            gamma_deg: x[GAMMA].to_degrees(),
            theta_deg: x[THETA].to_degrees(),
            alpha_deg: v.alpha_rad().to_degrees(),
            q_deg_s: x[Q].to_degrees(),
            eta: out.eta,
            delta_deg: out.delta_rad.to_degrees(),
            mass_kg: x[MASS],
            w0,
            w1,
            w2,
            distance_km: x[DISTANCE] / 1000.0,
            reference_altitude_m: v.reference.altitude_m,
            reference_mach: v.reference.mach,
            theta_c_deg: out.theta_c_rad.to_degrees(),
            saturation_bits: sat.eta as u8
                | (sat.alpha as u8) << 1
                | (sat.pitch as u8) << 2
                | (sat.delta as u8) << 3,
            b_hat_deg: estimates.map(|e| e[0].to_degrees()),
            d_hat_mps2: estimates.map(|e| e[1]),
            r_hat_deg_s2: estimates.map(|e| e[2].to_degrees()),
            governed_altitude_m: estimates.map(|_| v.law.reference().altitude_m),
        });
    }
}

/// Per-segment accumulators.
#[derive(Debug, Clone, Copy, Default)]
struct SegmentAcc {
    steps: usize,
    full_throttle_steps: usize,
    tail_steps: usize,
    tail_abs_h: f64,
    tail_abs_mach: f64,
    last_h_err: f64,
    last_mach_err: f64,
}

/// Peaks of the AoA and the pitch rate, over the whole run and after the settling time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    /// Control instants seen.
    pub instants: usize,
    /// Largest AoA, deg.
    pub max_alpha_deg: f64,
    /// Smallest AoA, deg.
    pub min_alpha_deg: f64,
    /// Largest AoA from the settling time on, deg.
    pub max_alpha_deg_settled: f64,
    /// Smallest AoA from the settling time on, deg.
    pub min_alpha_deg_settled: f64,
    /// Largest |q|, deg/s.
    pub max_abs_q_deg_s: f64,
    /// Largest |q| from the settling time on, deg/s.
    pub max_abs_q_deg_s_settled: f64,
}

impl Default for Peaks {
    fn default() -> Self {
        Peaks {
            instants: 0,
            max_alpha_deg: f64::NEG_INFINITY,
            min_alpha_deg: f64::INFINITY,
            max_alpha_deg_settled: f64::NEG_INFINITY,
            min_alpha_deg_settled: f64::INFINITY,
            max_abs_q_deg_s: 0.0,
            max_abs_q_deg_s_settled: 0.0,
        }
    }
}

/// Tracking statistics: per-segment final and tail-mean errors and convergence, AoA and
/// pitch-rate peaks (whole run and after the settling time), saturation activity.
#[derive(Debug, Clone)]
pub struct TrackingObserver {
    criteria: TrackingCriteria,
    segments: Vec<SegmentAcc>,
    peaks: Peaks,
    saturated_instants: [usize; 4],
}

impl TrackingObserver {
    /// Statistics of a flight of `scenario` judged by `criteria`.
    pub fn new(criteria: TrackingCriteria, scenario: &Scenario) -> TrackingObserver {
        TrackingObserver {
            criteria,
            segments: vec![SegmentAcc::default(); scenario.references.len()],
            peaks: Peaks::default(),
            saturated_instants: [0; 4],
        }
    }

    /// AoA and pitch-rate peaks.
    pub fn peaks(&self) -> Peaks {
        self.peaks
    }

    /// Fraction of the control instants at which each saturation was active.
    pub fn saturation_fractions(&self) -> SaturationFractions {
        let n = self.peaks.instants.max(1) as f64;
        let s = &self.saturated_instants;
        SaturationFractions {
            eta: s[0] as f64 / n,
            alpha: s[1] as f64 / n,
            pitch: s[2] as f64 / n,
            delta: s[3] as f64 / n,
        }
    }

    /// The segments flown (those with at least one control instant), each ending at the
    /// next reference or at the end of the run `t_end_s`.
    pub fn segments(&self, scenario: &Scenario, t_end_s: f64) -> Vec<SegmentSummary> {
        let c = &self.criteria;
        scenario
            .references
            .iter()
            .enumerate()
            .filter(|(i, _)| self.segments[*i].steps > 0)
            .map(|(i, r)| {
                let a = &self.segments[i];
                let end_s = scenario
                    .references
                    .get(i + 1)
                    .map(|n| n.t_s)
                    .unwrap_or(scenario.duration_s)
                    .min(t_end_s);
                let tail = a.tail_steps.max(1) as f64;
                SegmentSummary {
                    start_s: r.t_s,
                    end_s,
                    reference_altitude_m: r.altitude_m,
                    reference_mach: r.mach,
                    final_altitude_error_m: a.last_h_err,
                    final_mach_error: a.last_mach_err,
                    mean_abs_altitude_error_last_tenth_m: a.tail_abs_h / tail,
                    mean_abs_mach_error_last_tenth: a.tail_abs_mach / tail,
                    full_throttle_fraction: a.full_throttle_steps as f64 / a.steps as f64,
                    converged: a.last_h_err.abs() <= c.altitude_tolerance_m
                        && a.last_mach_err.abs() <= c.mach_tolerance,
                }
            })
            .collect()
    }
}

impl Observer for TrackingObserver {
    #[inline]
    fn step(&mut self, v: &StepView<'_>) {
        let x = v.state;
        let out = v.control;
        let alpha_deg = v.alpha_rad().to_degrees();
        let q_deg = x[Q].to_degrees();
        let p = &mut self.peaks;
        p.instants += 1;
        p.max_alpha_deg = p.max_alpha_deg.max(alpha_deg);
        p.min_alpha_deg = p.min_alpha_deg.min(alpha_deg);
        p.max_abs_q_deg_s = p.max_abs_q_deg_s.max(q_deg.abs());
        if v.t_s >= self.criteria.settling_time_s {
            p.max_alpha_deg_settled = p.max_alpha_deg_settled.max(alpha_deg);
            p.min_alpha_deg_settled = p.min_alpha_deg_settled.min(alpha_deg);
            p.max_abs_q_deg_s_settled = p.max_abs_q_deg_s_settled.max(q_deg.abs());
        }
        let sat = &out.saturations;
        for (n, on) in self
            .saturated_instants
            .iter_mut()
            .zip([sat.eta, sat.alpha, sat.pitch, sat.delta])
        {
            *n += on as usize;
        }
        let (_, eta_max) = v.law.limits().eta;
        let acc = &mut self.segments[v.segment];
        let (seg_start, seg_end) = v.segment_steps;
        acc.steps += 1;
        acc.full_throttle_steps += (out.eta >= eta_max) as usize;
        acc.last_h_err = x[H] - v.reference.altitude_m;
        acc.last_mach_err = v.mach() - v.reference.mach;
        // The last `tail_fraction` of the segment.
        if (v.k - seg_start) as f64
            >= (1.0 - self.criteria.tail_fraction) * (seg_end - seg_start) as f64
        {
            acc.tail_steps += 1;
            acc.tail_abs_h += acc.last_h_err.abs();
            acc.tail_abs_mach += acc.last_mach_err.abs();
        }
    }
}

/// Calls `report` every 4096 control instants and once at the end, with the simulated time.
pub struct ProgressObserver<F: FnMut(Progress)> {
    duration_s: f64,
    report: F,
}

impl<F: FnMut(Progress)> ProgressObserver<F> {
    /// Progress of a flight of `duration_s` seconds.
    pub fn new(duration_s: f64, report: F) -> Self {
        ProgressObserver { duration_s, report }
    }
}

impl<F: FnMut(Progress)> Observer for ProgressObserver<F> {
    #[inline]
    fn step(&mut self, v: &StepView<'_>) {
        if !v.last && v.k.is_multiple_of(4096) {
            (self.report)(Progress {
                t_s: v.t_s,
                duration_s: self.duration_s,
            });
        }
    }

    fn finish(&mut self, end: &FlightEnd) {
        (self.report)(Progress {
            t_s: end.t_s,
            duration_s: self.duration_s,
        });
    }
}

/// Tracking performance over one reference segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentSummary {
    /// Segment start, s.
    pub start_s: f64,
    /// Segment end, s.
    pub end_s: f64,
    /// Reference altitude, m.
    pub reference_altitude_m: f64,
    /// Reference Mach number.
    pub reference_mach: f64,
    /// h − h₀ at the end of the segment, m (the asymptotic error).
    pub final_altitude_error_m: f64,
    /// M − M₀ at the end of the segment.
    pub final_mach_error: f64,
    /// Mean |h − h₀| over the last 10 % of the segment, m.
    pub mean_abs_altitude_error_last_tenth_m: f64,
    /// Mean |M − M₀| over the last 10 % of the segment.
    pub mean_abs_mach_error_last_tenth: f64,
    /// Fraction of the segment flown at full throttle.
    pub full_throttle_fraction: f64,
    /// Within the criteria's tolerances (default 50 m and 0.01 Mach) at the end of the segment.
    pub converged: bool,
}

/// Fractions of the run during which each saturation was active.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct SaturationFractions {
    /// Throttle at a limit.
    pub eta: f64,
    /// Attitude command limited by the AoA bounds.
    pub alpha: f64,
    /// k_θ(θ − θ_c) at ±q̄.
    pub pitch: f64,
    /// Elevator at a limit.
    pub delta: f64,
}
