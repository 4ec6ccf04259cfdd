//! The tuner's flights with exact sensitivities (the gains as dual numbers), and the
//! constraint rows and residuals read off them.

use crate::error::AnalysisError;
use crate::flight::{Flight, FlightSettings, Observer, StepView};
use crate::scenario::Scenario;
use crate::tune::TunableLaw;
use crate::tune::{Family, TuneSettings, ROWS_PER_FAMILY};
use nalgebra::Const;
use num_dual::{Derivative, Dual, DualSVec64};
use waverider_design::{GainScalar, WithGains};
use waverider_model::{MassStatePlant, ModelScaling, VehicleParams};

/// A value with its gradient with respect to the log-parameters: one direction per
/// parameter of the law tuned ([`TunableLaw::parameter_names`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Lin<const N: usize> {
    pub(super) value: f64,
    pub(super) grad: [f64; N],
}

pub(super) trait AsLin<const N: usize>: GainScalar {
    fn lin(self) -> Lin<N>;
}

impl<const N: usize> AsLin<N> for f64 {
    fn lin(self) -> Lin<N> {
        Lin {
            value: self,
            grad: [0.0; N],
        }
    }
}

impl<const N: usize> AsLin<N> for DualSVec64<N> {
    fn lin(self) -> Lin<N> {
        let e = self.eps.unwrap_generic(Const::<N>, Const::<1>);
        Lin {
            value: self.re,
            grad: std::array::from_fn(|i| e[i]),
        }
    }
}

/// One flight of the tuning set.
#[derive(Debug, Clone)]
pub(super) struct Spec {
    pub(super) scenario: Scenario,
    pub(super) case_name: String,
    pub(super) case: ModelScaling,
    pub(super) mass_kg: f64,
}

/// What a flight records: every [`STRIDE`] steps, t, α, q, h − h₀, M − M₀.
pub(super) struct Recorder<G> {
    pub(super) stride: usize,
    pub(super) t: Vec<f64>,
    pub(super) alpha: Vec<G>,
    pub(super) q: Vec<G>,
    pub(super) h_err: Vec<G>,
    pub(super) mach_err: Vec<G>,
}

/// Steps between recorded samples (0.05 s at the default step).
pub(super) const STRIDE: usize = 5;

impl<G: GainScalar> Observer<G> for Recorder<G> {
    fn step(&mut self, v: &StepView<'_, G>) {
        if v.k.is_multiple_of(self.stride) || v.last {
            self.t.push(v.t_s);
            self.alpha.push(v.alpha_rad());
            self.q.push(v.state[4]);
            self.h_err.push(v.state[0] - v.reference.altitude_m);
            self.mach_err.push(v.mach() - v.reference.mach);
        }
    }
}

/// The parameters at log-values `x`: a free one (`free[i]`) as `Some(seed(eˣ, i))` — with
/// `D` seeded so that derivatives are with respect to its logarithm —, a held one `None`
/// (the law keeps its own value exactly).
pub(super) fn values_at<G, const N: usize>(
    x: &[f64; N],
    free: &[bool; N],
    seed: impl Fn(f64, usize) -> G,
) -> [Option<G>; N] {
    std::array::from_fn(|i| free[i].then(|| seed(x[i].exp(), i)))
}

pub(super) fn seed_dual<const N: usize>(value: f64, i: usize) -> DualSVec64<N> {
    let mut d = DualSVec64::<N>::from(value);
    d.eps = Derivative::derivative_generic(Const::<N>, Const::<1>, i) * value;
    d
}

pub(super) fn fly<G: GainScalar, P: MassStatePlant, L: TunableLaw<N>, const N: usize>(
    params: &VehicleParams,
    plant: &P,
    spec: &Spec,
    law: &L,
    values: &[Option<G>; N],
    settings: FlightSettings,
) -> Result<Recorder<G>, AnalysisError>
where
    Dual<G>: WithGains<G>,
    Dual<Dual<G>>: WithGains<G>,
{
    let plant = plant.at_mass(spec.mass_kg)?;
    let law = law.flight_law(params, &spec.scenario, &spec.case, values)?;
    let flight = Flight::new(&plant, law, &spec.scenario, settings)?;
    let mut rec = Recorder {
        stride: STRIDE,
        t: Vec::new(),
        alpha: Vec::new(),
        q: Vec::new(),
        h_err: Vec::new(),
        mach_err: Vec::new(),
    };
    let end = flight.run(&mut rec)?;
    if !end.completed {
        let why = end
            .events
            .last()
            .map(|e| e.message.clone())
            .unwrap_or_default();
        return Err(AnalysisError::InvalidInput {
            name: format!(
                "tuning flight {} / {} / {} kg",
                spec.scenario.name, spec.case_name, spec.mass_kg
            ),
            value: end.t_s,
            reason: format!("the flight stopped early: {why}"),
        });
    }
    Ok(rec)
}

/// A constraint value g ≤ 0 at one sample.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row<const N: usize> {
    pub(super) family: Family,
    pub(super) t_s: f64,
    /// The quantity (deg or deg/s) and the limit it is held to.
    pub(super) value: f64,
    pub(super) limit: f64,
    pub(super) g: Lin<N>,
}

/// Residuals and constraints of one flight.
pub(super) struct Terms<const N: usize> {
    pub(super) residuals: Vec<Lin<N>>,
    pub(super) rows: Vec<Row<N>>,
}

/// Weight of the pitch-rate excess inside the recovery window against the tracking errors.
pub(super) const WINDOW_WEIGHT: f64 = 10.0;

/// Tracking residuals every this many recorded samples (1 s).
pub(super) const RESIDUAL_EVERY: usize = 20;

pub(super) fn terms<G: AsLin<N>, const N: usize>(rec: &Recorder<G>, s: &TuneSettings) -> Terms<N> {
    let deg = 180.0 / std::f64::consts::PI;
    let scale = |l: Lin<N>, k: f64| Lin {
        value: l.value * k,
        grad: l.grad.map(|v| v * k),
    };
    let n_track = rec.t.len().div_ceil(RESIDUAL_EVERY) as f64;
    let w_track = 1.0 / n_track.sqrt();
    let mut residuals = Vec::new();
    for k in (0..rec.t.len()).step_by(RESIDUAL_EVERY) {
        residuals.push(scale(rec.h_err[k].lin(), w_track / 100.0));
        residuals.push(scale(rec.mach_err[k].lin(), w_track / 0.01));
    }
    let in_window: Vec<usize> = (0..rec.t.len())
        .filter(|&k| rec.t[k] < s.window_s)
        .collect();
    let w_window = WINDOW_WEIGHT / (in_window.len().max(1) as f64).sqrt();
    for &k in &in_window {
        let q = rec.q[k].lin();
        let excess = q.value.abs() * deg - s.q_max_deg_s;
        if excess > 0.0 {
            let sign = q.value.signum();
            residuals.push(Lin {
                value: w_window * excess,
                grad: q.grad.map(|v| w_window * sign * v * deg),
            });
        }
    }
    let mut rows = Vec::new();
    for k in (0..rec.t.len()).filter(|&k| rec.t[k] >= s.window_s) {
        let a = scale(rec.alpha[k].lin(), deg);
        let q = scale(rec.q[k].lin(), deg);
        let hi = s.alpha_max_deg - s.margin_deg;
        let lo = s.alpha_min_deg + s.margin_deg;
        let qmax = s.q_max_deg_s - s.margin_deg;
        let shift = |l: Lin<N>, c: f64, sign: f64| Lin {
            value: sign * l.value - c,
            grad: l.grad.map(|v| sign * v),
        };
        rows.push(Row {
            family: Family::AlphaMax,
            t_s: rec.t[k],
            value: a.value,
            limit: hi,
            g: shift(a, hi, 1.0),
        });
        rows.push(Row {
            family: Family::AlphaMin,
            t_s: rec.t[k],
            value: a.value,
            limit: lo,
            g: shift(a, -lo, -1.0),
        });
        let sign = if q.value >= 0.0 { 1.0 } else { -1.0 };
        rows.push(Row {
            family: Family::PitchRate,
            t_s: rec.t[k],
            value: q.value,
            limit: qmax,
            g: shift(q, qmax, sign),
        });
    }
    Terms { residuals, rows }
}

/// Per family the worst g of a flight.
pub(super) fn worst<const N: usize>(rows: &[Row<N>], f: Family) -> f64 {
    rows.iter()
        .filter(|r| r.family == f)
        .map(|r| r.g.value)
        .fold(f64::NEG_INFINITY, f64::max)
}

pub(super) const FAMILIES: [Family; 3] = [Family::AlphaMax, Family::AlphaMin, Family::PitchRate];

/// The near-active rows of a flight: per family the local maxima over time of g with
/// g > −1° (AoA) or −2°/s (q), the [`ROWS_PER_FAMILY`] largest.
pub(super) fn near_active<const N: usize>(rows: &[Row<N>]) -> Vec<Row<N>> {
    let mut out = Vec::new();
    for f in FAMILIES {
        let fam: Vec<&Row<N>> = rows.iter().filter(|r| r.family == f).collect();
        let band = if f == Family::PitchRate { 2.0 } else { 1.0 };
        let mut peaks: Vec<&Row<N>> = (0..fam.len())
            .filter(|&k| {
                let g = fam[k].g.value;
                g > -band
                    && (k == 0 || fam[k - 1].g.value <= g)
                    && (k + 1 == fam.len() || fam[k + 1].g.value < g)
            })
            .map(|k| fam[k])
            .collect();
        peaks.sort_by(|a, b| b.g.value.total_cmp(&a.g.value));
        out.extend(peaks.into_iter().take(ROWS_PER_FAMILY).copied());
    }
    out
}
