//! The simulated objective and merit, the linearisation of every flight, and the QP
//! subproblem of one SCP iteration (Clarabel).

use super::flights::*;
use crate::error::AnalysisError;
use crate::flight::FlightSettings;
use crate::tune::qp::{Qp, QpStatus};
use crate::tune::TunableLaw;
use crate::tune::{ActiveConstraint, Family, TuneSettings, SLACK_COST};
use rayon::prelude::*;
use waverider_model::{MassStatePlant, VehicleParams};

/// The simulated objective and merit at log-gains x.
pub(super) struct Evaluation {
    pub(super) objective: f64,
    pub(super) merit: f64,
    pub(super) worst: f64,
    /// Per flight, per family: worst g.
    pub(super) worst_by_flight: Vec<[f64; 3]>,
}

pub(super) struct Problem<'a, P: MassStatePlant, L: TunableLaw<N>, const N: usize> {
    /// Residuals are multiplied by this (1/√(2 J₀), J₀ the starting gains' objective), so
    /// that the starting gains' tracking objective is ½.
    pub(super) residual_scale: f64,
    pub(super) params: &'a VehicleParams,
    pub(super) plant: &'a P,
    pub(super) settings: &'a TuneSettings,
    pub(super) specs: Vec<Spec>,
    /// The law tuned, at its starting parameters (the held ones stay there).
    pub(super) law: &'a L,
    pub(super) free: [bool; N],
    pub(super) lo: [f64; N],
    pub(super) hi: [f64; N],
    pub(super) preferred: [f64; N],
    pub(super) weight: [f64; N],
}

impl<P: MassStatePlant, L: TunableLaw<N>, const N: usize> Problem<'_, P, L, N> {
    pub(super) fn regulariser(&self, x: &[f64; N]) -> f64 {
        (0..N)
            .filter(|&i| self.free[i])
            .map(|i| 0.5 * self.weight[i] * (x[i] - self.preferred[i]).powi(2))
            .sum()
    }

    /// One tuning flight of `spec` with the parameters at `values`.
    fn fly<G: waverider_design::GainScalar>(
        &self,
        spec: &Spec,
        values: &[Option<G>; N],
    ) -> Result<Recorder<G>, AnalysisError>
    where
        num_dual::Dual<G>: waverider_design::WithGains<G>,
        num_dual::Dual<num_dual::Dual<G>>: waverider_design::WithGains<G>,
    {
        fly(
            self.params,
            self.plant,
            spec,
            self.law,
            values,
            FlightSettings::default(),
        )
    }

    pub(super) fn evaluate(&self, x: &[f64; N]) -> Result<Evaluation, AnalysisError> {
        let per: Vec<(f64, [f64; 3])> = self
            .specs
            .par_iter()
            .map(|spec| {
                let rec = self.fly(spec, &values_at(x, &self.free, |v, _| v))?;
                let t: Terms<N> = terms(&rec, self.settings);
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
    pub(super) fn linearise(&self, x: &[f64; N]) -> Result<Linearisation<N>, AnalysisError> {
        self.specs
            .par_iter()
            .map(|spec| {
                let rec = self.fly(spec, &values_at(x, &self.free, seed_dual))?;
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
pub(super) fn subproblem<const N: usize>(
    p: &Problem<'_, impl MassStatePlant, impl TunableLaw<N>, N>,
    x: &[f64; N],
    lin: &[(Terms<N>, Vec<Row<N>>)],
    radius: f64,
) -> (Qp, Vec<(usize, Row<N>)>) {
    let free: Vec<usize> = (0..N).filter(|&i| p.free[i]).collect();
    let nf = free.len();
    let rows: Vec<(usize, Row<N>)> = lin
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
pub(super) fn predicted_merit_change<const N: usize>(
    qp: &Qp,
    sol: &[f64],
    rows: &[(usize, Row<N>)],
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
pub(super) type Linearisation<const N: usize> = Vec<(Terms<N>, Vec<Row<N>>)>;

/// A step accepted by simulation.
pub(super) struct Accepted<const N: usize> {
    pub(super) predicted: f64,
    pub(super) actual: f64,
    pub(super) trial: [f64; N],
    pub(super) eval: Evaluation,
    pub(super) active: Vec<ActiveConstraint>,
    pub(super) set: Vec<(usize, Family)>,
    pub(super) status: QpStatus,
    pub(super) rows: usize,
}
