//! The tuner's flights, its subproblems and the iteration (see the module documentation of
//! [`crate::tune`]), and the validation of gains by simulation.

use super::qp::{Qp, QpStatus};
use super::{
    ActiveConstraint, Family, Iteration, PredictedPeaks, Targets, TuneResult, TuneSettings,
    TuneStatus, TuneVariable, ROWS_PER_FAMILY, SLACK_COST, VARIABLES,
};
use crate::error::AnalysisError;
use crate::flight::{
    build_control_law, simulate, Flight, FlightSettings, Observer, SimulationSettings, StepView,
    TrackingCriteria,
};
use crate::scenario::{builtin_case, Scenario};
use nalgebra::Const;
use num_dual::{Derivative, Dual, DualSVec64};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_design::{GainScalar, Gains, LeverMode, WithGains};
use waverider_model::{MassStatePlant, ModelScaling, TrimSettings, TruthVehicle, VehicleParams};

/// Number of dual directions (one per variable).
const N: usize = TuneVariable::ALL.len();
type D = DualSVec64<N>;

/// A value with its gradient with respect to the ten log-gains.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lin {
    value: f64,
    grad: [f64; N],
}

trait AsLin: GainScalar {
    fn lin(self) -> Lin;
}

impl AsLin for f64 {
    fn lin(self) -> Lin {
        Lin {
            value: self,
            grad: [0.0; N],
        }
    }
}

impl AsLin for D {
    fn lin(self) -> Lin {
        let e = self.eps.unwrap_generic(Const::<N>, Const::<1>);
        Lin {
            value: self.re,
            grad: std::array::from_fn(|i| e[i]),
        }
    }
}

/// One flight of the tuning set.
#[derive(Debug, Clone)]
struct Spec {
    scenario: Scenario,
    case_name: String,
    case: ModelScaling,
    mass_kg: f64,
}

/// What a flight records: every [`STRIDE`] steps, t, α, q, h − h₀, M − M₀.
struct Recorder<G> {
    stride: usize,
    t: Vec<f64>,
    alpha: Vec<G>,
    q: Vec<G>,
    h_err: Vec<G>,
    mach_err: Vec<G>,
}

/// Steps between recorded samples (0.05 s at the default step).
const STRIDE: usize = 5;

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

/// The gains at log-values `x` (free variables) over `base`; with `D` the free variables are
/// seeded so that derivatives are with respect to their logarithms.
fn gains_at<G: GainScalar>(
    base: &Gains,
    x: &[f64; N],
    free: &[bool; N],
    seed: impl Fn(f64, usize) -> G,
) -> Gains<G> {
    let index = |name: &str| VARIABLES.iter().position(|v| *v == name);
    let mut g = base.map(|name, v| match index(name) {
        Some(i) if free[i] => seed(x[i].exp(), i),
        _ => G::from(v),
    });
    let r = TuneVariable::CThetaOverCQ.index();
    if free[r] {
        // c_q = c_θ / ratio: d c_q / d ln ratio = −c_q.
        let ratio = seed(x[r].exp(), r);
        g.c_q = G::from(base.c_theta) / ratio;
    }
    g
}

fn seed_dual(value: f64, i: usize) -> D {
    let mut d = D::from(value);
    d.eps = Derivative::derivative_generic(Const::<N>, Const::<1>, i) * value;
    d
}

fn fly<G: GainScalar, P: MassStatePlant>(
    params: &VehicleParams,
    plant: &P,
    spec: &Spec,
    gains: Gains<G>,
    settings: FlightSettings,
) -> Result<Recorder<G>, AnalysisError>
where
    Dual<G>: WithGains<G>,
    Dual<Dual<G>>: WithGains<G>,
{
    let plant = plant.at_mass(spec.mass_kg)?;
    let law = build_control_law(
        params,
        &spec.scenario,
        &spec.case,
        gains,
        LeverMode::Reference,
    )?;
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
struct Row {
    family: Family,
    t_s: f64,
    /// The quantity (deg or deg/s) and the limit it is held to.
    value: f64,
    limit: f64,
    g: Lin,
}

/// Residuals and constraints of one flight.
struct Terms {
    residuals: Vec<Lin>,
    rows: Vec<Row>,
}

/// Weight of the pitch-rate excess inside the recovery window against the tracking errors.
const WINDOW_WEIGHT: f64 = 10.0;

/// Tracking residuals every this many recorded samples (1 s).
const RESIDUAL_EVERY: usize = 20;

fn terms<G: AsLin>(rec: &Recorder<G>, s: &TuneSettings) -> Terms {
    let deg = 180.0 / std::f64::consts::PI;
    let scale = |l: Lin, k: f64| Lin {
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
        let shift = |l: Lin, c: f64, sign: f64| Lin {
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
fn worst(rows: &[Row], f: Family) -> f64 {
    rows.iter()
        .filter(|r| r.family == f)
        .map(|r| r.g.value)
        .fold(f64::NEG_INFINITY, f64::max)
}

const FAMILIES: [Family; 3] = [Family::AlphaMax, Family::AlphaMin, Family::PitchRate];

/// The near-active rows of a flight: per family the local maxima over time of g with
/// g > −1° (AoA) or −2°/s (q), the [`ROWS_PER_FAMILY`] largest.
fn near_active(rows: &[Row]) -> Vec<Row> {
    let mut out = Vec::new();
    for f in FAMILIES {
        let fam: Vec<&Row> = rows.iter().filter(|r| r.family == f).collect();
        let band = if f == Family::PitchRate { 2.0 } else { 1.0 };
        let mut peaks: Vec<&Row> = (0..fam.len())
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

/// The simulated objective and merit at log-gains x.
struct Evaluation {
    objective: f64,
    merit: f64,
    worst: f64,
    /// Per flight, per family: worst g.
    worst_by_flight: Vec<[f64; 3]>,
}

struct Problem<'a, P: MassStatePlant> {
    /// Residuals are multiplied by this (1/√(2 J₀), J₀ the starting gains' objective), so
    /// that the starting gains' tracking objective is ½.
    residual_scale: f64,
    params: &'a VehicleParams,
    plant: &'a P,
    settings: &'a TuneSettings,
    specs: Vec<Spec>,
    base: Gains,
    free: [bool; N],
    lo: [f64; N],
    hi: [f64; N],
    preferred: [f64; N],
    weight: [f64; N],
}

impl<P: MassStatePlant> Problem<'_, P> {
    fn regulariser(&self, x: &[f64; N]) -> f64 {
        (0..N)
            .filter(|&i| self.free[i])
            .map(|i| 0.5 * self.weight[i] * (x[i] - self.preferred[i]).powi(2))
            .sum()
    }

    fn evaluate(&self, x: &[f64; N]) -> Result<Evaluation, AnalysisError> {
        let per: Vec<(f64, [f64; 3])> = self
            .specs
            .par_iter()
            .map(|spec| {
                let g = gains_at(&self.base, x, &self.free, |v, _| v);
                let rec = fly(self.params, self.plant, spec, g, FlightSettings::default())?;
                let t = terms(&rec, self.settings);
                let k = self.residual_scale;
                let obj = 0.5
                    * t.residuals
                        .iter()
                        .map(|r| (k * r.value).powi(2))
                        .sum::<f64>();
                Ok((obj, FAMILIES.map(|f| worst(&t.rows, f))))
            })
            .collect::<Result<_, AnalysisError>>()?;
        let objective = per.iter().map(|p| p.0).sum::<f64>() + self.regulariser(x);
        let violation: f64 = per.iter().flat_map(|p| p.1).map(|g| g.max(0.0)).sum();
        Ok(Evaluation {
            objective,
            merit: objective + SLACK_COST * violation,
            worst: per
                .iter()
                .flat_map(|p| p.1)
                .fold(f64::NEG_INFINITY, f64::max),
            worst_by_flight: per.iter().map(|p| p.1).collect(),
        })
    }

    /// The dual flights at x: residuals with their Jacobian, and the near-active rows.
    fn linearise(&self, x: &[f64; N]) -> Result<Linearisation, AnalysisError> {
        self.specs
            .par_iter()
            .map(|spec| {
                let g = gains_at(&self.base, x, &self.free, seed_dual);
                let rec = fly(self.params, self.plant, spec, g, FlightSettings::default())?;
                let mut t = terms(&rec, self.settings);
                let k = self.residual_scale;
                for r in &mut t.residuals {
                    r.value *= k;
                    r.grad = r.grad.map(|v| v * k);
                }
                let rows = near_active(&t.rows);
                Ok((t, rows))
            })
            .collect()
    }
}

/// The QP at x with trust radius Δ; returns it and the row metadata (flight index, row).
fn subproblem(
    p: &Problem<'_, impl MassStatePlant>,
    x: &[f64; N],
    lin: &[(Terms, Vec<Row>)],
    radius: f64,
) -> (Qp, Vec<(usize, Row)>) {
    let free: Vec<usize> = (0..N).filter(|&i| p.free[i]).collect();
    let nf = free.len();
    let rows: Vec<(usize, Row)> = lin
        .iter()
        .enumerate()
        .flat_map(|(f, (_, rows))| rows.iter().map(move |r| (f, *r)))
        .collect();
    let ns = rows.len();
    let n = nf + ns;
    let mut pm = vec![vec![0.0; n]; n];
    let mut q = vec![0.0; n];
    // Gauss–Newton: JᵀJ and Jᵀr over every residual of every flight.
    for (t, _) in lin {
        for r in &t.residuals {
            for (a, &i) in free.iter().enumerate() {
                q[a] += r.grad[i] * r.value;
                for (b, &j) in free.iter().enumerate() {
                    pm[a][b] += r.grad[i] * r.grad[j];
                }
            }
        }
    }
    for (a, &i) in free.iter().enumerate() {
        pm[a][a] += p.weight[i];
        q[a] += p.weight[i] * (x[i] - p.preferred[i]);
    }
    for s in 0..ns {
        q[nf + s] = SLACK_COST;
    }
    let mut am = Vec::new();
    let mut b = Vec::new();
    for (s, (_, r)) in rows.iter().enumerate() {
        // g + ∇g·d − s ≤ 0
        let mut row = vec![0.0; n];
        for (a, &i) in free.iter().enumerate() {
            row[a] = r.g.grad[i];
        }
        row[nf + s] = -1.0;
        am.push(row);
        b.push(-r.g.value);
        // s ≥ 0
        let mut row = vec![0.0; n];
        row[nf + s] = -1.0;
        am.push(row);
        b.push(0.0);
    }
    for (a, &i) in free.iter().enumerate() {
        let mut up = vec![0.0; n];
        up[a] = 1.0;
        let mut down = vec![0.0; n];
        down[a] = -1.0;
        // Bounds and trust region.
        am.push(up.clone());
        b.push((p.hi[i] - x[i]).min(radius).max(0.0));
        am.push(down);
        b.push((x[i] - p.lo[i]).min(radius).max(0.0));
    }
    (Qp { p: pm, q, a: am, b }, rows)
}

/// The linear model's merit change at step d (over the selected rows).
fn predicted_merit_change(
    qp: &Qp,
    sol: &[f64],
    rows: &[(usize, Row)],
    free: &[usize],
    flights: usize,
    current_violation: f64,
) -> f64 {
    // Objective part: the QP objective without the slack costs (½dᵀPd + qᵀd over d only).
    let nf = free.len();
    let mut obj = 0.0;
    for a in 0..nf {
        obj += qp.q[a] * sol[a];
        for b in 0..nf {
            obj += 0.5 * sol[a] * qp.p[a][b] * sol[b];
        }
    }
    let mut worst = vec![[f64::NEG_INFINITY; 3]; flights];
    for (f, r) in rows {
        let g = r.g.value
            + free
                .iter()
                .enumerate()
                .map(|(a, &i)| r.g.grad[i] * sol[a])
                .sum::<f64>();
        let k = FAMILIES
            .iter()
            .position(|x| *x == r.family)
            .expect("family");
        worst[*f][k] = worst[*f][k].max(g);
    }
    let new_violation: f64 = worst.iter().flatten().map(|g| g.max(0.0)).sum();
    obj + SLACK_COST * (new_violation - current_violation)
}

/// The dual flights of one iteration: per flight its terms and near-active rows.
type Linearisation = Vec<(Terms, Vec<Row>)>;

/// A step accepted by simulation.
struct Accepted {
    predicted: f64,
    actual: f64,
    trial: [f64; N],
    eval: Evaluation,
    active: Vec<ActiveConstraint>,
    set: Vec<(usize, Family)>,
    status: QpStatus,
    rows: usize,
}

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
    TuningProblem {
        params,
        plant: &plant,
        start: *start,
        targets,
        settings,
    }
    .tune(progress)
}

/// A tuning problem: the paper's gains from `start`, tuned by sequential convex programming
/// against `plant` (any [`MassStatePlant`], evaluated at each tuning flight's mass) on the
/// tuning set and under the limits of `settings`, with the free variables and ranges of
/// `targets`. The controller is the paper's law on `params`' design model.
pub struct TuningProblem<'a, P: MassStatePlant> {
    /// The vehicle file: the controller's design model.
    pub params: &'a VehicleParams,
    /// The simulated ("truth") plant the tuning flights fly.
    pub plant: &'a P,
    /// The starting gains.
    pub start: Gains,
    /// Free variables and their ranges.
    pub targets: &'a Targets,
    /// The tuning set, the limits and the SCP settings.
    pub settings: &'a TuneSettings,
}

impl<P: MassStatePlant> TuningProblem<'_, P> {
    /// Runs the tuning; `progress` is called after every SCP iteration.
    pub fn tune(&self, progress: impl FnMut(&Iteration)) -> Result<TuneResult, AnalysisError> {
        tune_on(self, progress)
    }
}

fn tune_on<P: MassStatePlant>(
    tp: &TuningProblem<'_, P>,
    mut progress: impl FnMut(&Iteration),
) -> Result<TuneResult, AnalysisError> {
    let TuningProblem {
        params,
        plant,
        targets,
        settings,
        ..
    } = *tp;
    let start = &tp.start;
    settings.validate()?;
    targets.validate()?;
    start.validate().map_err(AnalysisError::from)?;
    let mut specs = Vec::new();
    for name in &settings.scenarios {
        let sc = Scenario::load(name, params)?;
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
    let blank = |status: TuneStatus| TuneResult {
        status,
        iterations: 0,
        gains: *start,
        start_gains: *start,
        variables: Vec::new(),
        active_constraints: Vec::new(),
        predicted: Vec::new(),
        history: Vec::new(),
        settings: settings.clone(),
    };
    // Feasibility before any flight: every reference must trim inside the AoA band.
    // The equilibrium is solved even where it needs a value beyond a limit (e.g. η > 1), so
    // that its AoA is known at every reference.
    for spec in &specs {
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
                return Ok(blank(TuneStatus::Infeasible {
                    family,
                    condition: format!(
                        "{} at {} kg: the truth model trims the reference ({} m, Mach {}) at alpha = {alpha:.3} deg, outside [{lo}, {hi}] deg (limits with the margin): no gains hold the AoA there",
                        spec.scenario.name, spec.mass_kg, r.altitude_m, r.mach
                    ),
                }));
            }
        }
    }
    let mut free = [false; N];
    let (mut lo, mut hi, mut preferred, mut weight) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
    let mut x = [0.0; N];
    for (i, name) in VARIABLES.iter().enumerate() {
        x[i] = super::variable_value(start, name).ln();
        if let Some(r) = targets.free.get(*name) {
            free[i] = true;
            lo[i] = r.min.ln();
            hi[i] = r.max.ln();
            preferred[i] = r.preferred.map_or(x[i], f64::ln);
            weight[i] = r.weight;
            x[i] = x[i].clamp(lo[i], hi[i]);
        }
    }
    let mut problem = Problem {
        residual_scale: 1.0,
        params,
        plant,
        settings,
        specs,
        base: *start,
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
    let mut last_lin: Option<(Linearisation, [f64; N])> = None;
    let mut previous_active_set: Vec<(usize, Family)> = Vec::new();
    let violation_of =
        |e: &Evaluation| -> f64 { e.worst_by_flight.iter().flatten().map(|g| g.max(0.0)).sum() };
    for it in 1..=settings.max_iterations {
        let lin = problem.linearise(&x)?;
        let start_eval = (current.objective, current.merit, current.worst);
        let mut rejected = 0;
        let mut accepted: Option<Accepted> = None;
        let mut qp_status = QpStatus::Solved;
        let mut rows_n = 0;
        while radius >= 1e-3 {
            let (qp, rows) = subproblem(&problem, &x, &lin, radius);
            rows_n = rows.len();
            let sol = qp.solve()?;
            qp_status = sol.status;
            if !sol.status.solved() {
                break;
            }
            let mut trial = x;
            for (a, &i) in free_idx.iter().enumerate() {
                trial[i] = (x[i] + sol.x[a]).clamp(problem.lo[i], problem.hi[i]);
            }
            let predicted = -predicted_merit_change(
                &qp,
                &sol.x,
                &rows,
                &free_idx,
                problem.specs.len(),
                violation_of(&current),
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
                accepted = Some(Accepted {
                    predicted,
                    actual,
                    trial,
                    eval,
                    active,
                    set,
                    status: sol.status,
                    rows: rows_n,
                });
                let ratio = if predicted > 0.0 {
                    actual / predicted
                } else {
                    1.0
                };
                if ratio > 0.75 {
                    radius = (radius * 2.0).min(2.0);
                } else if ratio < 0.25 {
                    radius *= 0.5;
                }
                break;
            }
            rejected += 1;
            radius *= 0.25;
        }
        // The iteration's record before any step is taken.
        let without_step = Iteration {
            iteration: it,
            objective: start_eval.0,
            merit: start_eval.1,
            worst_violation: start_eval.2,
            trust_radius: radius,
            qp_status,
            rows: rows_n,
            rejected,
            step: 0.0,
            predicted_reduction: 0.0,
            actual_reduction: 0.0,
        };
        if !qp_status.solved() {
            status = TuneStatus::QpFailed { status: qp_status };
            history.push(without_step);
            break;
        }
        match accepted {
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
    // Still violated at the end: say where.
    if matches!(
        status,
        TuneStatus::Converged | TuneStatus::Stalled | TuneStatus::IterationLimit
    ) && current.worst > 0.05
    {
        let (f, k) = current
            .worst_by_flight
            .iter()
            .enumerate()
            .flat_map(|(f, w)| (0..3).map(move |k| (f, k, w[k])))
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .map(|(f, k, _)| (f, k))
            .expect("flights");
        let spec = &problem.specs[f];
        status = TuneStatus::Infeasible {
            family: FAMILIES[k],
            condition: format!(
                "{} / {} / {} kg: exceeded by {:.3} after the window at the best gains found",
                spec.scenario.name, spec.case_name, spec.mass_kg, current.worst_by_flight[f][k]
            ),
        };
    }
    let gains = gains_at(&problem.base, &x, &problem.free, |v, _| v);
    // Predicted peaks from the last linearisation against simulation at the final gains.
    let mut predicted = Vec::new();
    if let Some((lin, x_lin)) = &last_lin {
        for (f, (t, _)) in lin.iter().enumerate() {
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
            predicted.push(PredictedPeaks {
                scenario: spec.scenario.name.clone(),
                case: spec.case_name.clone(),
                mass_kg: spec.mass_kg,
                start_alpha_max: start_worst[f][0],
                predicted_alpha_max: pred(Family::AlphaMax),
                simulated_alpha_max: current.worst_by_flight[f][0],
                start_pitch_rate: start_worst[f][2],
                predicted_pitch_rate: pred(Family::PitchRate),
                simulated_pitch_rate: current.worst_by_flight[f][2],
            });
        }
    }
    Ok(TuneResult {
        status,
        iterations: history.len(),
        gains,
        start_gains: *start,
        variables: free_idx
            .iter()
            .map(|&i| (VARIABLES[i].to_string(), x_start[i].exp(), x[i].exp()))
            .collect(),
        active_constraints: last_active,
        predicted,
        history,
        settings: settings.clone(),
    })
}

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
    use crate::verify::{verify_region, RegionProblem};
    let mut refs: Vec<(f64, f64)> = Vec::new();
    for name in scenarios {
        for r in &Scenario::load(name, params)?.references {
            if !refs.contains(&(r.altitude_m, r.mach)) {
                refs.push((r.altitude_m, r.mach));
            }
        }
    }
    refs.iter()
        .map(|&(h, mach)| {
            let point = crate::OperatingPoint::new(params, h, mach, None);
            let (d, _) = verify_region(params, &RegionProblem::new(point, *start))?;
            let (t, _) = verify_region(params, &RegionProblem::new(point, *tuned))?;
            Ok(RegionComparison {
                altitude_m: h,
                mach,
                default_violation_fraction: d.violation_fraction,
                tuned_violation_fraction: t.violation_fraction,
                default_level_set_c: d.level_set_c,
                tuned_level_set_c: t.level_set_c,
            })
        })
        .collect()
}

struct Watch {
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
            let plant = TruthVehicle::new(params, sc.start.mass_kg)?;
            let law = build_control_law(params, &sc, &case, *gains, LeverMode::Reference)?;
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn fly_without_refresh<G: GainScalar>(
        p: &VehicleParams,
        spec: &Spec,
        g: Gains<G>,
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
        fly(p, &truth, spec, g, st).unwrap()
    }

    fn log_gains(g: &Gains) -> [f64; N] {
        std::array::from_fn(|i| super::super::variable_value(g, VARIABLES[i]).ln())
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
        let p = params();
        let base = Gains::default();
        let x = log_gains(&base);
        let all = [true; N];
        let spec = launch(5000.0);
        let fly_f64 =
            |x: &[f64; N]| fly_without_refresh(&p, &spec, gains_at(&base, x, &all, |v, _| v));
        let dual = fly_without_refresh(&p, &spec, gains_at(&base, &x, &all, seed_dual));
        let at = [10usize, 40, 600]; // samples at 0.5 s, 2 s, 30 s
        let h = 1e-5;
        for (i, name) in VARIABLES.iter().enumerate() {
            let (mut xp, mut xm) = (x, x);
            xp[i] += h;
            xm[i] -= h;
            let (fp, fm) = (fly_f64(&xp), fly_f64(&xm));
            for (qty, d, p_, m_) in [
                ("alpha", &dual.alpha, &fp.alpha, &fm.alpha),
                ("q", &dual.q, &fp.q, &fm.q),
                ("h - h0", &dual.h_err, &fp.h_err, &fm.h_err),
            ] {
                let size = d.iter().map(|v| v.re.abs()).fold(0.0, f64::max);
                for &k in &at {
                    let ad = d[k].lin().grad[i];
                    let fd = (p_[k] - m_[k]) / (2.0 * h);
                    let tol = 1e-5 * size.max(1e-3);
                    assert!(
                        (ad - fd).abs() <= tol,
                        "{name}: d{qty}/dln at t = {}: AD {ad:e} vs FD {fd:e}",
                        dual.t[k]
                    );
                }
            }
        }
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
        let x = log_gains(&base);
        let targets = Targets::default();
        let truth = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
        let mut problem = Problem {
            residual_scale: 1.0,
            params: &p,
            plant: &truth,
            settings: &settings,
            specs: vec![launch(5000.0), launch(2750.0)],
            base,
            free: [true; N],
            lo: std::array::from_fn(|i| targets.free[VARIABLES[i]].min.ln()),
            hi: std::array::from_fn(|i| targets.free[VARIABLES[i]].max.ln()),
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
