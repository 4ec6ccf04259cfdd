//! A proof, not a sample: interval branch and bound of Ẇ < 0 over a shell of W
//! (`waverider verify certify`).
//!
//! **The function** is `W_τ = W₂ + τ C`, `C = k_h (h − h₀) V₀ sin γ_D`
//! ([`waverider_design::ControlLaw::strict_cross_term`]); τ = 0 (the default) is the paper's
//! W₂. Along the feedback form Ẇ₂ is only negative *semi*definite (zero on
//! `γ_D = 0, X = 0, θ = θ_c, q = q_c` at every altitude), so no shell of W₂ around the
//! reference can be proven along it, and along the full flow the margin there is the
//! reduction term's, about 1e-4; a small τ > 0 makes the decrease strict.
//!
//! **The box** is `verify region`'s: scaled offsets `s ∈ [−1, 1]⁵` of
//! `(h − h₀, V − V₀, γ_D, θ − θ_c, q − q_c)` around the reference, the design model's full
//! flow (11), the inputs at the law's fixed point `u = control(x, u)`.
//!
//! **One box** `S` is enclosed in these steps, all on the generic model and law code run on
//! [`Interval`]s (outward rounded; every point decision that an interval cannot take soundly
//! is counted by [`track_decisions`] and makes the box *undecided*):
//! 1. *Inputs.* Every fixed point `u*(s)` for `s ∈ S` lies within the input limits `U₀` (the
//!    law's output is saturated), and `u* = control(x(s, u*), u*) ∈ control(x(S, Uₖ), Uₖ)`:
//!    so `Uₖ₊₁ = control(x(S, Uₖ), Uₖ) ∩ Uₖ` encloses every fixed point. It is iterated until
//!    it stops shrinking, then narrowed by Krawczyk steps (mean-value forms of the control
//!    map in s and in u, see `refine_inputs`).
//! 2. *Mean-value form.* With `z = (s, u)` over `Z = S × U` and its midpoint `m`,
//!    `g(z) ∈ g(m) + ∇g(Z)·(Z − m)` for `g = W` and `g = Ẇ`; `∇g(Z)` comes from one
//!    evaluation on `DualVec<Interval, 7>` (exact derivatives enclosed over the box), `g(m)`
//!    from one evaluation on point intervals. The result is intersected with the natural
//!    extension (the value part of the same evaluation). The state is built from the
//!    offsets, which are passed to the law as known ([`KnownOffsets`]): W's value is then
//!    `W₀(h, V, γ_D) + (c_θ/2) o₃² + (c_q/2) o₄² + τ C`, C¹ in z, and its form always holds.
//!    Across a saturation's switch the law takes the hull of its branches
//!    (`waverider_design::scalar::sat_with`): a join of *values* (the input clamps) is a kink,
//!    whose hull of derivative parts encloses the Clarke gradient, and the form holds; a
//!    join of *derivative parts* (θ̇_c, q̇_c: the AoA, altitude and pitch-rate saturations
//!    inside a Lie derivative) may make Ẇ jump, and the box keeps Ẇ's natural extension
//!    alone ([`waverider_interval::Tally::straddles_by_nesting`]).
//!    Then, with the implicit-function gradient of the fixed point, a mean-value form in s
//!    alone along `u*(s)`, intersected with the first.
//! 3. *Second-order form*, where the first-order forms leave Ẇ's sign open (and W may be in
//!    the shell): `g(s) ∈ g(m) + g_s(m)·(s − m) + ½ (s − m)ᵀ g_ss(S) (s − m)` along `u*(s)`,
//!    with the gradient at the midpoint alone and the Hessian (of W, Ẇ and the control map,
//!    chained through the implicit function's second derivatives) enclosed over the box by
//!    one evaluation on `DualVec<DualVec<Interval, 7>, 7>`. The first-order forms are wide
//!    because interval dependency widens the gradient over a box (large terms such as
//!    `c_q e_q (q̇ − q̇_c)`, with δ set to cancel q̇, cancel at a point but not over a box);
//!    here that widening only enters times the squared half-widths. Valid where nothing of
//!    the law or the model switches inside the box (see `second_order_along_fixed_point`).
//! 4. *Classification* against the shell `c₁ ≤ W ≤ c₂`: outside (`W > c₂` or `W < c₁`
//!    on all of `S`), proven (`Ẇ < 0` on all of `S`, and W continuous on it), or split along
//!    the direction that adds most width to the enclosure that failed ([`split_direction`]).
//!    Where θ_c has a kink (the AoA command at a limit, or the altitude saturation of ψ'),
//!    θ̇_c, q_c and W itself jump along a trajectory, so Ẇ < 0 on both sides would prove
//!    nothing: such boxes are never proven ([`BoxEnclosure::w2_may_jump`]). In practice the
//!    certified shell must lie below the first AoA saturation.
use super::region::{
    build_problem, state_at_offsets, Problem, RegionFlow, RegionProblem, RegionSettings,
};
use crate::error::AnalysisError;
use nalgebra::{Const, SVector};
use num_dual::{Derivative, Dual, DualVec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_design::{Gains, KnownOffsets, WithGains};
use waverider_interval::{track, track_decisions, Interval, Piecewise};
use waverider_model::{InputVector, ModelScaling, Plant, StateVector, VehicleParams};

/// The scalar of the gradient enclosures: 5 scaled offsets and 2 inputs.
type Grad = DualVec<Interval, Const<7>>;

/// A box of scaled offsets, `lo[i] ≤ s_i ≤ hi[i]` within `[−1, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScaledBox {
    /// Lower corners.
    pub lo: [f64; 5],
    /// Upper corners.
    pub hi: [f64; 5],
}

impl ScaledBox {
    /// The whole box `[−1, 1]⁵` (directions with zero half-width pinned at 0).
    pub fn whole(half: &[f64; 5]) -> ScaledBox {
        let lo = std::array::from_fn(|i| if half[i] > 0.0 { -1.0 } else { 0.0 });
        let hi = std::array::from_fn(|i| if half[i] > 0.0 { 1.0 } else { 0.0 });
        ScaledBox { lo, hi }
    }

    /// The two halves along direction `i`.
    pub fn split(&self, i: usize) -> [ScaledBox; 2] {
        let m = 0.5 * (self.lo[i] + self.hi[i]);
        let (mut a, mut b) = (*self, *self);
        a.hi[i] = m;
        b.lo[i] = m;
        [a, b]
    }

    /// The direction of largest width.
    pub fn widest(&self) -> usize {
        (0..5)
            .max_by(|&a, &b| (self.hi[a] - self.lo[a]).total_cmp(&(self.hi[b] - self.lo[b])))
            .unwrap_or(0)
    }

    /// Volume relative to the whole box (`2^free` for the whole).
    pub fn volume(&self, half: &[f64; 5]) -> f64 {
        (0..5)
            .filter(|&i| half[i] > 0.0)
            .map(|i| (self.hi[i] - self.lo[i]) / 2.0)
            .product()
    }

    /// The centre.
    pub fn center(&self) -> [f64; 5] {
        std::array::from_fn(|i| 0.5 * (self.lo[i] + self.hi[i]))
    }

    fn intervals(&self) -> [Interval; 5] {
        std::array::from_fn(|i| {
            Interval::try_new(self.lo[i], self.hi[i]).unwrap_or(Interval::ENTIRE)
        })
    }
}

/// JSON for enclosure bounds that may be infinite or NaN (an enclosure that overflowed, a box
/// with no valid enclosure): finite numbers as numbers, the others as the strings `"inf"`,
/// `"-inf"`, `"nan"` (JSON has no such numbers; serde_json would write `null` and could not
/// read it back).
mod extended_f64 {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Ext {
        Num(f64),
        Text(String),
    }

    fn to_ext(x: f64) -> Ext {
        match x {
            x if x.is_finite() => Ext::Num(x),
            x if x.is_nan() => Ext::Text("nan".into()),
            x if x > 0.0 => Ext::Text("inf".into()),
            _ => Ext::Text("-inf".into()),
        }
    }

    fn from_ext<E: Error>(e: Ext) -> Result<f64, E> {
        match e {
            Ext::Num(x) => Ok(x),
            Ext::Text(t) => match t.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                other => Err(E::custom(format!("not a number: {other:?}"))),
            },
        }
    }

    fn array<E: Error, const N: usize>(v: Vec<Ext>) -> Result<[f64; N], E> {
        if v.len() != N {
            return Err(E::custom(format!(
                "{} numbers where {N} were expected",
                v.len()
            )));
        }
        let mut out = [0.0; N];
        for (o, e) in out.iter_mut().zip(v) {
            *o = from_ext(e)?;
        }
        Ok(out)
    }

    /// `[f64; N]`.
    pub mod arr {
        use super::*;
        pub fn serialize<S: Serializer, const N: usize>(
            v: &[f64; N],
            s: S,
        ) -> Result<S::Ok, S::Error> {
            v.map(to_ext).serialize(s)
        }
        pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
            d: D,
        ) -> Result<[f64; N], D::Error> {
            array(Vec::<Ext>::deserialize(d)?)
        }
    }

    /// `[[f64; 2]; 2]`.
    pub mod arr2x2 {
        use super::*;
        pub fn serialize<S: Serializer>(v: &[[f64; 2]; 2], s: S) -> Result<S::Ok, S::Error> {
            v.map(|r| r.map(to_ext)).serialize(s)
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 2]; 2], D::Error> {
            let rows = Vec::<Vec<Ext>>::deserialize(d)?;
            if rows.len() != 2 {
                return Err(D::Error::custom("2 rows expected"));
            }
            let mut it = rows.into_iter();
            let (a, b) = (it.next().unwrap_or_default(), it.next().unwrap_or_default());
            Ok([array(a)?, array(b)?])
        }
    }

    /// `f64`.
    pub mod scalar {
        use super::*;
        pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
            to_ext(*v).serialize(s)
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
            from_ext(Ext::deserialize(d)?)
        }
    }
}

/// What is known of W₂ and Ẇ₂ on one box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxEnclosure {
    /// Enclosure of W₂, `[lo, hi]`.
    #[serde(with = "extended_f64::arr")]
    pub w2: [f64; 2],
    /// Enclosure of Ẇ₂.
    #[serde(with = "extended_f64::arr")]
    pub w2_dot: [f64; 2],
    /// Enclosure of the fixed-point inputs `[η, δ]`.
    #[serde(with = "extended_f64::arr2x2")]
    pub inputs: [[f64; 2]; 2],
    /// Point decisions that could not be taken soundly (0 for a valid enclosure).
    pub undecided: usize,
    /// Width that each variable adds to Ẇ₂'s enclosure, for the five scaled offsets then η
    /// and δ: what makes the enclosure wide. From the form that gave the narrowest
    /// enclosure: `mag(∂Ẇ₂/∂z_j) · width(z_j)` for a mean-value form (along the fixed point
    /// the inputs add none of their own), the first- and second-order terms of direction j
    /// for the second-order form.
    /// (For a box with [`Self::natural_extension_only`], the same product from the
    /// derivative parts, which then only guide the split.)
    #[serde(default, with = "extended_f64::arr")]
    pub w2_dot_width_by_variable: [f64; 7],
    /// The same for W₂'s mean-value enclosure, `mag(∂W₂/∂z_j) · width(z_j)`.
    #[serde(default, with = "extended_f64::arr")]
    pub w2_width_by_variable: [f64; 7],
    /// W₂ at the box's midpoint (inputs at the midpoint of their enclosure): whether the
    /// box's centre lies in the shell, for the choice of the split.
    #[serde(default, with = "extended_f64::scalar")]
    pub w2_mid: f64,
    /// The box straddles a switch of the law where Ẇ₂ may jump (a derivative part joined
    /// across a saturation: θ̇_c, q̇_c inside a Lie derivative, or Ẇ₂ itself): the mean-value
    /// forms of Ẇ₂ do not hold across a jump, so its enclosure is the natural extension alone
    /// (the hull of the branches). W₂'s mean-value form still holds (C¹ in the offsets).
    #[serde(default)]
    pub natural_extension_only: bool,
    /// The box may contain a kink of θ_c (the AoA saturation of (32c) or the altitude
    /// saturation of ψ' switching), where θ̇_c, q_c and W₂ itself jump: Ẇ₂ < 0 on both sides
    /// says nothing of the jump, so such a box is never proven (it can still be outside the
    /// shell). See [`waverider_design::ControlLaw::theta_c_may_kink`].
    #[serde(default)]
    pub w2_may_jump: bool,
}

impl BoxEnclosure {
    /// A box with no valid enclosure (an undecided branch, or no fixed point left).
    fn unknown(undecided: usize) -> BoxEnclosure {
        BoxEnclosure {
            w2: [f64::NEG_INFINITY, f64::INFINITY],
            w2_dot: [f64::NEG_INFINITY, f64::INFINITY],
            inputs: [[f64::NEG_INFINITY, f64::INFINITY]; 2],
            undecided: undecided.max(1),
            w2_dot_width_by_variable: [f64::INFINITY; 7],
            w2_width_by_variable: [f64::INFINITY; 7],
            w2_mid: f64::NAN,
            natural_extension_only: true,
            w2_may_jump: true,
        }
    }
}

/// Krawczyk steps on the input enclosure at most.
const KRAWCZYK_STEPS: usize = 2;

/// Contractions of the input enclosure at most.
const INPUT_CONTRACTIONS: usize = 40;

/// `(W₂, Ẇ₂)` at `z = (s, u)` along the design model's full flow (11), generic over the
/// scalar.
fn w2_and_rate<D: WithGains<f64>>(p: &Problem, cross_time_s: f64, z: &[D; 7]) -> (D, D)
where
    Dual<D>: WithGains<f64>,
    Dual<Dual<D>>: WithGains<f64>,
{
    let o: [D; 5] = std::array::from_fn(|i| z[i] * p.half[i] + p.offset[i]);
    let u = InputVector::from([z[5], z[6]]);
    let x = state_at_offsets(&p.law, p.center, &o, &u);
    let f = p.model.derivatives(&x, &u);
    // γ_D = o₂, θ − θ_c = o₃ and q − q_c = o₄ by construction of the state (q_c does not
    // depend on q along the feedback form, so the state's q_c is W₂'s).
    let known = KnownOffsets {
        gamma_d_rad: o[2],
        theta_error_rad: o[3],
        q_error_rad_s: o[4],
    };
    p.law.w2_along(&x, &f, &u, cross_time_s, Some(&known))
}

/// The largest ratio of new to old width over the two inputs (1: no progress).
fn shrink_ratio(next: &[Interval; 2], old: &[Interval; 2]) -> f64 {
    (0..2)
        .map(|k| next[k].width() / old[k].width().max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max)
}

/// `a ∩ b`, `None` when empty.
fn meet(a: Interval, b: Interval) -> Option<Interval> {
    a.intersect(&b)
}

/// The law, the model, the box and the function of a certificate, for enclosures of single
/// boxes.
pub struct CertifyProblem {
    problem: Problem,
    /// The problem as requested (operating point, case, gains, box).
    spec: RegionProblem,
    /// The vehicle file (for the region check behind the default shell).
    params: VehicleParams,
    /// τ of the function `W_τ = W₂ + τ C` that is certified (0: the paper's W₂), s.
    cross_time_s: f64,
    /// Whether boxes whose first-order forms leave Ẇ's sign open get the second-order form
    /// (on by default; off only to measure what it adds).
    second_order: bool,
}

impl CertifyProblem {
    /// The certificate's problem for `spec` (operating point, case, gains and `verify
    /// region`'s box and model settings) on `params`' design model, for the function
    /// `W₂ + τ C` with τ = `cross_time_s` (s; 0 is the paper's W₂, see
    /// [`DEFAULT_CROSS_TIME_S`]).
    pub fn new(
        params: &VehicleParams,
        spec: &RegionProblem,
        cross_time_s: f64,
    ) -> Result<CertifyProblem, AnalysisError> {
        if spec.region.flow != RegionFlow::Full {
            return Err(AnalysisError::invalid_input(
                "flow",
                f64::NAN,
                "the certificate is along the full flow (11) only",
            ));
        }
        check_cross_time(cross_time_s)?;
        Ok(CertifyProblem {
            problem: build_problem(params, spec)?,
            spec: spec.clone(),
            params: params.clone(),
            cross_time_s,
            second_order: true,
        })
    }

    /// The same problem with the first-order forms alone (no second-order form): for
    /// measuring what the second-order form adds; certificates are computed with it.
    pub fn first_order_only(self) -> CertifyProblem {
        CertifyProblem {
            second_order: false,
            ..self
        }
    }

    /// The problem a certificate was computed on, rebuilt from the file's fields alone.
    pub fn of_certificate(
        params: &VehicleParams,
        c: &Certificate,
    ) -> Result<CertifyProblem, AnalysisError> {
        CertifyProblem::new(params, &c.problem(), c.cross_time_s)
    }

    /// The problem as requested.
    pub fn spec(&self) -> &RegionProblem {
        &self.spec
    }

    /// The shell `c₁ ≤ W ≤ c₂` to certify, and where θ_c first switches.
    ///
    /// The default c₂ (`c2 = None`) is `verify region`'s sampled level set of the box
    /// (`level_set_c`), capped at [`SWITCH_MARGIN`] of the lowest W found where θ_c first
    /// switches along [`SWITCH_RAYS`] rays ([`Self::first_switch_level`]): W jumps there, so
    /// no shell reaching it can be proven. The default c₁ is [`C1_FRACTION`] · c₂. A box
    /// that does not contain the reference has no level set: then c₂ must be given.
    pub fn shell(&self, c1: Option<f64>, c2: Option<f64>) -> Result<Shell, AnalysisError> {
        if let Some(c) = c2 {
            if !(c.is_finite() && c > 0.0) {
                return Err(AnalysisError::invalid_input(
                    "c2",
                    c,
                    "must be finite, positive and above c1",
                ));
            }
        }
        let first_switch_w = self.first_switch_level(SWITCH_RAYS);
        let (c2, level_set_c) = match c2 {
            Some(c) => (c, None),
            None => {
                let (r, _) = super::region::verify_region(&self.params, &self.spec)?;
                let level = r.level_set_c.ok_or_else(|| {
                    AnalysisError::invalid_input(
                        "c2",
                        f64::NAN,
                        "the box does not contain the reference, so verify region gives no level set: give c2",
                    )
                })?;
                let c2 = match first_switch_w {
                    Some(w) => level.min(SWITCH_MARGIN * w),
                    None => level,
                };
                (c2, Some(level))
            }
        };
        let c1 = c1.unwrap_or(C1_FRACTION * c2);
        if !(c1.is_finite() && c1 >= 0.0) {
            return Err(AnalysisError::invalid_input(
                "c1",
                c1,
                "must be finite and at least 0",
            ));
        }
        if c2 <= c1 {
            return Err(AnalysisError::invalid_input(
                "c2",
                c2,
                "must be finite and above c1",
            ));
        }
        Ok(Shell {
            c1,
            c2,
            level_set_c,
            first_switch_w,
        })
    }

    /// Runs the branch and bound over the shell of `bnb`, then the face check when the box
    /// contains the reference: the certificate (whatever its outcome).
    pub fn certify(&self, bnb: &BnbSettings) -> Result<Certificate, AnalysisError> {
        bnb.validate()?;
        let root = self.whole();
        let half = self.problem.half;
        let contains_reference = (0..5).all(|i| self.problem.offset[i].abs() <= half[i]);
        let enclose = |b: &ScaledBox| self.enclose_in_shell(b, bnb.c1, bnb.c2);
        let sample = |x: &[f64; 5]| self.sample(x);
        let (result, faces) = crate::parallel::on_threads(self.spec.region.threads, || {
            let result = branch_and_bound(root, &half, bnb, &enclose, &sample);
            let faces = (contains_reference && result.outcome == CertifyOutcome::Certified)
                .then(|| check_faces(root, &half, bnb, &enclose));
            (result, faces)
        })?;
        let spec = &self.spec;
        Ok(Certificate {
            format: CERTIFICATE_FORMAT.into(),
            altitude_m: spec.altitude_m,
            mach: spec.mach,
            mass_kg: spec.mass_kg,
            case: spec.case.clone(),
            scaling: spec.scaling,
            gains: spec.gains,
            region: spec.region,
            cross_time_s: self.cross_time_s,
            result,
            faces,
        })
    }

    /// The enclosure of one box, with every form that applies.
    pub fn enclose(&self, b: &ScaledBox) -> BoxEnclosure {
        enclose_box(&self.problem, self.cross_time_s, self.second_order, None, b)
    }

    /// The enclosure of one box for the shell `c₁ ≤ W ≤ c₂`: as [`Self::enclose`], except that
    /// the (costly) second-order form is skipped where the first-order forms already put W
    /// outside the shell. What the branch and bound and the re-check of a certificate use.
    pub fn enclose_in_shell(&self, b: &ScaledBox, c1: f64, c2: f64) -> BoxEnclosure {
        enclose_box(
            &self.problem,
            self.cross_time_s,
            self.second_order,
            Some((c1, c2)),
            b,
        )
    }

    /// `(W_τ, Ẇ_τ)` at scaled offsets `s` in `f64`, inputs at the fixed point: for τ = 0
    /// the `(W₂, Ẇ₂)` of `verify region`'s sample there.
    pub fn sample(&self, s: &[f64; 5]) -> (f64, f64) {
        let p = &self.problem;
        let o: [f64; 5] = std::array::from_fn(|i| p.offset[i] + s[i] * p.half[i]);
        let (_, u, _, _) = p.fixed_point(&o);
        let z: [f64; 7] = std::array::from_fn(|j| if j < 5 { s[j] } else { u[j - 5] });
        w2_and_rate(p, self.cross_time_s, &z)
    }

    /// The whole `f64` sample at scaled offsets `s` (`verify region`'s): the state, W₂, Ẇ₂,
    /// the saturations active and whether the input fixed point converged.
    pub fn point(&self, s: &[f64; 5]) -> super::RegionPoint {
        self.problem.at_scaled(s)
    }

    /// Whether θ_c is in its unsaturated range at scaled offsets `s`: the AoA command
    /// `θ_c − γ_D` of (32c) strictly inside its limits and `|k_h (h − h₀)| < h̄` in ψ'
    /// ([`waverider_design::ControlLaw::theta_c_switch_arguments`], whose switch points
    /// [`waverider_design::ControlLaw::theta_c_may_kink`] checks on a box).
    fn theta_c_smooth_at(&self, s: &[f64; 5]) -> bool {
        let p = &self.problem;
        let o: [f64; 5] = std::array::from_fn(|i| p.offset[i] + s[i] * p.half[i]);
        let x = StateVector::from([o[0] + p.center[0], o[1] + p.center[1], o[2], 0.0, 0.0]);
        p.law
            .theta_c_switch_arguments(&x)
            .iter()
            .all(|&(v, (lo, hi))| lo < v && v < hi)
    }

    /// The lowest W found where θ_c first switches (the AoA limit or ψ's altitude
    /// saturation) along `rays` rays from the reference across the box: W jumps there (see
    /// [`BoxEnclosure::w2_may_jump`]), so no shell reaching that level can be certified.
    /// Each ray is marched in 64 steps to the box's edge and the switch located by
    /// bisection; `None` if no ray meets a switch inside the box, or the box does not
    /// contain the reference. A sampled bound: the true lowest level may be lower.
    pub fn first_switch_level(&self, rays: usize) -> Option<f64> {
        let p = &self.problem;
        if (0..5).any(|i| p.offset[i].abs() > p.half[i]) {
            return None;
        }
        // The reference in scaled offsets (pinned directions stay at 0).
        let s_ref: [f64; 5] = std::array::from_fn(|i| {
            if p.half[i] > 0.0 {
                -p.offset[i] / p.half[i]
            } else {
                0.0
            }
        });
        (0..rays)
            .into_par_iter()
            .filter_map(|k| {
                let mut rng = crate::montecarlo::SplitMix64::new(0x5eed ^ k as u64);
                let d: [f64; 5] = std::array::from_fn(|i| {
                    let u = 2.0 * rng.uniform() - 1.0;
                    if p.half[i] > 0.0 {
                        u
                    } else {
                        0.0
                    }
                });
                // The largest t with s_ref + t d in [-1, 1]⁵.
                let t_max = (0..5)
                    .filter(|&i| d[i] != 0.0)
                    .map(|i| ((d[i].signum() - s_ref[i]) / d[i]).max(0.0))
                    .fold(f64::INFINITY, f64::min);
                if !t_max.is_finite() {
                    return None;
                }
                let at = |t: f64| -> [f64; 5] { std::array::from_fn(|i| s_ref[i] + t * d[i]) };
                let steps = 64;
                let mut inside = 0.0;
                for j in 1..=steps {
                    let t = t_max * j as f64 / steps as f64;
                    if self.theta_c_smooth_at(&at(t)) {
                        inside = t;
                        continue;
                    }
                    let (mut lo, mut hi) = (inside, t);
                    for _ in 0..40 {
                        let m = 0.5 * (lo + hi);
                        if self.theta_c_smooth_at(&at(m)) {
                            lo = m;
                        } else {
                            hi = m;
                        }
                    }
                    return Some(self.sample(&at(hi)).0);
                }
                None
            })
            .filter(|w| w.is_finite())
            .reduce_with(f64::min)
    }

    /// The whole box.
    pub fn whole(&self) -> ScaledBox {
        ScaledBox::whole(&self.problem.half)
    }

    /// τ of the certified function `W₂ + τ C`, s.
    pub fn cross_time_s(&self) -> f64 {
        self.cross_time_s
    }

    /// `τ C` at `h − h₀` (m) and γ_D (rad): what the certified function adds to W₂.
    pub fn cross_term(&self, altitude_offset_m: f64, gamma_d_rad: f64) -> f64 {
        if self.cross_time_s == 0.0 {
            return 0.0;
        }
        let law = &self.problem.law;
        let r = law.reference();
        let x = StateVector::from([
            r.altitude_m + altitude_offset_m,
            r.speed_mps,
            gamma_d_rad,
            0.0,
            0.0,
        ]);
        self.cross_time_s * law.strict_cross_term(&x)
    }

    /// Turns `verify region`'s slices of W₂ (through this box's centre) into slices of the
    /// certified function `W₂ + τ C`, for drawing its level sets.
    pub fn certified_function_slices(&self, slices: &mut [super::RegionSlice]) {
        let gamma_center = self.problem.offset[2];
        for sl in slices.iter_mut() {
            for (i, &x) in sl.x.iter().enumerate() {
                for (j, &y) in sl.y.iter().enumerate() {
                    let add = match sl.stem.as_str() {
                        "altitude_speed" => self.cross_term(x, gamma_center),
                        "altitude_gamma" => self.cross_term(x, y.to_radians()),
                        _ => continue,
                    };
                    sl.w2[i][j] += add;
                }
            }
        }
    }
}

/// τ of `W₂ + τ C` must be finite and at least 0.
fn check_cross_time(cross_time_s: f64) -> Result<(), AnalysisError> {
    if cross_time_s.is_finite() && cross_time_s >= 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::invalid_input(
            "cross time (s)",
            cross_time_s,
            "must be finite and at least 0",
        ))
    }
}

/// The enclosure of one box (see the module documentation).
fn enclose_box(
    p: &Problem,
    tau: f64,
    second_order: bool,
    shell: Option<(f64, f64)>,
    b: &ScaledBox,
) -> BoxEnclosure {
    let (r, undecided) = track_decisions(|| enclose_inner(p, tau, second_order, shell, b));
    match r {
        Some(e) if undecided == 0 => e,
        _ => BoxEnclosure::unknown(undecided),
    }
}

fn enclose_inner(
    p: &Problem,
    tau: f64,
    second_order: bool,
    shell: Option<(f64, f64)>,
    b: &ScaledBox,
) -> Option<BoxEnclosure> {
    let s = b.intervals();
    let o: [Interval; 5] = std::array::from_fn(|i| s[i] * p.half[i] + p.offset[i]);
    let lim = p.law.limits();
    let u0 = [
        Interval::try_new(lim.eta.0, lim.eta.1).ok()?,
        Interval::try_new(lim.delta_rad.0, lim.delta_rad.1).ok()?,
    ];
    let u = contract_inputs(p, &o, u0)?;
    let refined = refine_inputs(p, &s, u)?;
    let u = refined.u;
    let w2_may_jump = p.law.theta_c_may_kink(&StateVector::from([
        o[0] + p.center[0],
        o[1] + p.center[1],
        o[2],
        Interval::point(0.0),
        Interval::point(0.0),
    ]));
    let z: [Interval; 7] = std::array::from_fn(|j| if j < 5 { s[j] } else { u[j - 5] });
    let mid: [f64; 7] = std::array::from_fn(|j| z[j].mid());
    let seeded = seeded_gradient(&z);
    let ((w2, w2_dot), tally) = track(|| w2_and_rate::<Grad>(p, tau, &seeded));
    let rate_may_jump = tally.straddles_deeper_than(<Grad as Piecewise>::NESTING) > 0;
    let g_w2 = w2.eps.unwrap_generic(Const::<7>, Const::<1>);
    let g_rate = w2_dot.eps.unwrap_generic(Const::<7>, Const::<1>);

    // (a) Mean-value form in (s, u) over S × U, u treated as free within U. For W₂ it always
    // holds: with the offsets known, W₂(z) = W₀(h, V, γ_D) + (c_θ/2) o₃² + (c_q/2) o₄² + τ C
    // is C¹ in z (the saturations enter only through ψ and ψ_e, which are C¹), and its
    // enclosed gradient contains the true one at every point.
    let at_mid = w2_and_rate::<Interval>(p, tau, &std::array::from_fn(|j| Interval::point(mid[j])));
    let free = |center: Interval, grad: &SVector<Interval, 7>| -> Interval {
        let mut acc = center;
        for j in 0..7 {
            acc += grad[j] * (z[j] - mid[j]);
        }
        acc
    };
    let mut w2e = meet(free(at_mid.0, &g_w2), w2.re).unwrap_or(w2.re);
    let mut w2_width_by_variable: [f64; 7] = std::array::from_fn(|j| g_w2[j].mag() * z[j].width());
    let mut by_variable: [f64; 7] = std::array::from_fn(|j| g_rate[j].mag() * z[j].width());
    let w2_mid = at_mid.0.mid();
    if rate_may_jump {
        // A switch of the law inside the box where a derivative part was joined (θ̇_c, q_c,
        // q̇_c and Ẇ₂ carry the derivatives of the saturations): Ẇ₂ may jump there, so only
        // the value of the branches' hull holds. (Joins of values alone, such as the input
        // clamps, are kinks: the mean-value forms hold across them.)
        return Some(BoxEnclosure {
            w2: [w2e.lo(), w2e.hi()],
            w2_dot: [w2_dot.re.lo(), w2_dot.re.hi()],
            inputs: [[u[0].lo(), u[0].hi()], [u[1].lo(), u[1].hi()]],
            undecided: 0,
            w2_dot_width_by_variable: by_variable,
            w2_width_by_variable,
            w2_mid,
            natural_extension_only: true,
            w2_may_jump,
        });
    }
    let mut w2de = meet(free(at_mid.1, &g_rate), w2_dot.re).unwrap_or(w2_dot.re);

    // (b) Mean-value form in s alone along the fixed point u*(s): by the implicit function
    // theorem du*/ds = (I − ∂C/∂u)⁻¹ ∂C/∂s over S × U (C the control map), so
    // ∇g = ∂g/∂s + ∂g/∂u · du*/ds, and the centre value is taken at s = m with the fixed
    // point enclosed again on that point.
    if let Some(total) = along_fixed_point(p, &seeded, &g_w2, &g_rate) {
        let m: [Interval; 5] = std::array::from_fn(|i| Interval::point(mid[i]));
        let om: [Interval; 5] = std::array::from_fn(|i| m[i] * p.half[i] + p.offset[i]);
        let um = match refined.at_mid {
            Some(v) => Some(v),
            None => contract_inputs(p, &om, u),
        };
        if let Some(um) = um {
            let zm: [Interval; 7] = std::array::from_fn(|j| if j < 5 { m[j] } else { um[j - 5] });
            let (cw, cr) = w2_and_rate::<Interval>(p, tau, &zm);
            let along = |center: Interval, grad: &[Interval; 5]| -> Interval {
                let mut acc = center;
                for i in 0..5 {
                    acc += grad[i] * (s[i] - mid[i]);
                }
                acc
            };
            w2e = meet(w2e, along(cw, &total.0)).unwrap_or(w2e);
            let rate = along(cr, &total.1);
            if rate.width() < w2de.width() {
                by_variable =
                    state_widths(std::array::from_fn(|i| total.1[i].mag() * s[i].width()));
            }
            w2de = meet(w2de, rate).unwrap_or(w2de);
            // (c) Where Ẇ's first-order forms leave its sign open (and W may be in the
            // shell), the second-order form.
            let may_be_in_shell = shell.is_none_or(|(c1, c2)| w2e.lo() <= c2 && w2e.hi() >= c1);
            if second_order && w2de.hi() >= 0.0 && !w2_may_jump && may_be_in_shell {
                if let Some(t) = second_order_along_fixed_point(p, tau, &s, &u, &um) {
                    if t.w2.width() < w2e.width() {
                        w2_width_by_variable = state_widths(t.w2_width_by_variable);
                    }
                    w2e = meet(w2e, t.w2).unwrap_or(w2e);
                    if t.w2_dot.width() < w2de.width() {
                        by_variable = state_widths(t.w2_dot_width_by_variable);
                    }
                    w2de = meet(w2de, t.w2_dot).unwrap_or(w2de);
                }
            }
        }
    }
    Some(BoxEnclosure {
        w2: [w2e.lo(), w2e.hi()],
        w2_dot: [w2de.lo(), w2de.hi()],
        inputs: [[u[0].lo(), u[0].hi()], [u[1].lo(), u[1].hi()]],
        undecided: 0,
        w2_dot_width_by_variable: by_variable,
        w2_width_by_variable,
        w2_mid,
        natural_extension_only: false,
        w2_may_jump,
    })
}

/// Widths added by the five scaled offsets, as the seven of (offsets, inputs) of a
/// [`BoxEnclosure`]: along the fixed point the inputs add none of their own.
fn state_widths(by: [f64; 5]) -> [f64; 7] {
    std::array::from_fn(|j| if j < 5 { by[j] } else { 0.0 })
}

/// `Uₖ₊₁ = control(x(O, Uₖ), Uₖ) ∩ Uₖ` from `u0` until it stops shrinking; `None` if it
/// empties (no fixed point in `u0`).
fn contract_inputs(p: &Problem, o: &[Interval; 5], u0: [Interval; 2]) -> Option<[Interval; 2]> {
    let mut u = u0;
    for _ in 0..INPUT_CONTRACTIONS {
        let uv = InputVector::from(u);
        let x = state_at_offsets(&p.law, p.center, o, &uv);
        let out = p.law.control(&x, &uv);
        let next = [meet(out.eta, u[0])?, meet(out.delta_rad, u[1])?];
        let shrink = shrink_ratio(&next, &u);
        u = next;
        if shrink > 0.99 {
            break;
        }
    }
    Some(u)
}

/// The rows `[∂η/∂z, ∂δ/∂z]` of the control map `C(s, u) = control(x(s, u), u)` enclosed
/// over the box `z = (S, U)` (seeded), or `None` where `C` may jump inside it (a derivative
/// part joined across a switch: q̇_c carries the derivatives of the pitch and AoA
/// saturations). The input clamps are kinks, across which the enclosure of the derivative
/// parts contains Clarke's generalized Jacobian.
fn control_jacobian(p: &Problem, z: &[Grad; 7]) -> Option<[SVector<Interval, 7>; 2]> {
    let o: [Grad; 5] = std::array::from_fn(|i| z[i] * p.half[i] + p.offset[i]);
    let u = InputVector::from([z[5], z[6]]);
    let (out, tally) = track(|| {
        let x = state_at_offsets(&p.law, p.center, &o, &u);
        p.law.control(&x, &u)
    });
    if tally.straddles_deeper_than(<Grad as Piecewise>::NESTING) > 0 {
        return None;
    }
    Some([
        out.eta.eps.unwrap_generic(Const::<7>, Const::<1>),
        out.delta_rad.eps.unwrap_generic(Const::<7>, Const::<1>),
    ])
}

/// Krawczyk steps on the input enclosure `U` over the box `S`. With `F(s, u) = u − C(s, u)`,
/// `ũ` the `f64` fixed point at the midpoint `s_m` and `Y ≈ (I − ∂C/∂u)⁻¹` at the midpoint,
/// every fixed point `u*(s)`, `s ∈ S`, lies in
/// `K = ũ − Y (F(s_m, ũ) − C_s (S − s_m)) + (I − Y (I − C_u)) (U − ũ)`
/// (mean-value forms in s and in u, with `C_s`, `C_u` enclosed over `S × U`), so `U ∩ K`
/// does. Much tighter than the plain contraction, whose natural extension of the law over
/// the box does not shrink with it. Stops when a step no longer shrinks `U`, or where `C`
/// may jump.
///
/// Also returns, when a step ran, the enclosure of the fixed points at `s_m` alone: the same
/// operator without the `S − s_m` term, iterated on `U` (no further evaluation of the law).
fn refine_inputs(p: &Problem, s: &[Interval; 5], u: [Interval; 2]) -> Option<RefinedInputs> {
    let s_m: [f64; 5] = std::array::from_fn(|i| s[i].mid());
    let o_m: [f64; 5] = std::array::from_fn(|i| p.offset[i] + s_m[i] * p.half[i]);
    let (_, u_fixed, _, _) = p.fixed_point(&o_m);
    let mut u = u;
    let mut at_mid = None;
    for _ in 0..KRAWCZYK_STEPS {
        let u_t: [f64; 2] = std::array::from_fn(|k| {
            if u[k].contains(u_fixed[k]) {
                u_fixed[k]
            } else {
                u[k].mid()
            }
        });
        let z = seeded_gradient(&std::array::from_fn(
            |j| if j < 5 { s[j] } else { u[j - 5] },
        ));
        let Some([ce, cd]) = control_jacobian(p, &z) else {
            return Some(RefinedInputs { u, at_mid });
        };
        // C at (s_m, ũ), on point intervals.
        let om: [Interval; 5] = std::array::from_fn(|i| Interval::point(o_m[i]));
        let ut = InputVector::from(u_t.map(Interval::point));
        let (c_m, undecided) = track_decisions(|| {
            let x = state_at_offsets(&p.law, p.center, &om, &ut);
            let out = p.law.control(&x, &ut);
            [out.eta, out.delta_rad]
        });
        if undecided > 0 {
            return Some(RefinedInputs { u, at_mid });
        }
        let rows = [ce, cd];
        // F(S, ũ) ⊂ ũ − C(s_m, ũ) − C_s (S − s_m).
        let f: [Interval; 2] = std::array::from_fn(|k| {
            let mut acc = Interval::point(u_t[k]) - c_m[k];
            for i in 0..5 {
                acc -= rows[k][i] * (s[i] - s_m[i]);
            }
            acc
        });
        // J = I − C_u over S × U; Y = mid(J)⁻¹.
        let j: [[Interval; 2]; 2] = std::array::from_fn(|k| {
            std::array::from_fn(|l| {
                let id = Interval::point(if k == l { 1.0 } else { 0.0 });
                id - rows[k][5 + l]
            })
        });
        let jm: [[f64; 2]; 2] = std::array::from_fn(|k| std::array::from_fn(|l| j[k][l].mid()));
        let det = jm[0][0] * jm[1][1] - jm[0][1] * jm[1][0];
        if !(det.is_finite() && det.abs() > 1e-12) {
            return Some(RefinedInputs { u, at_mid });
        }
        let y = [
            [jm[1][1] / det, -jm[0][1] / det],
            [-jm[1][0] / det, jm[0][0] / det],
        ];
        // K(f, V) = ũ − Y f + (I − Y J)(V − ũ).
        let krawczyk = |f: &[Interval; 2], v: &[Interval; 2]| -> [Interval; 2] {
            std::array::from_fn(|k| {
                let mut acc = Interval::point(u_t[k]);
                for l in 0..2 {
                    acc -= f[l] * y[k][l];
                }
                for l in 0..2 {
                    // (I − Y J)_{kl}
                    let mut m = Interval::point(if k == l { 1.0 } else { 0.0 });
                    for r in 0..2 {
                        m -= j[r][l] * y[k][r];
                    }
                    acc += m * (v[l] - u_t[l]);
                }
                acc
            })
        };
        // At s_m alone: F(s_m, ũ) = ũ − C(s_m, ũ).
        let f_m: [Interval; 2] = std::array::from_fn(|k| Interval::point(u_t[k]) - c_m[k]);
        let mut v = at_mid.unwrap_or(u);
        for _ in 0..KRAWCZYK_STEPS {
            let k_v = krawczyk(&f_m, &v);
            v = [meet(k_v[0], v[0])?, meet(k_v[1], v[1])?];
        }
        at_mid = Some(v);
        let k_box = krawczyk(&f, &u);
        let next = [meet(k_box[0], u[0])?, meet(k_box[1], u[1])?];
        let shrink = shrink_ratio(&next, &u);
        u = next;
        if shrink > 0.9 {
            break;
        }
    }
    Some(RefinedInputs { u, at_mid })
}

/// The input enclosures of [`refine_inputs`]: over the box, and at its midpoint.
struct RefinedInputs {
    u: [Interval; 2],
    at_mid: Option<[Interval; 2]>,
}

/// The total gradients over the box of W₂ and Ẇ₂ with respect to the scaled offsets along
/// the fixed point, `∂g/∂s + ∂g/∂u (I − C_u)⁻¹ C_s`; `None` when `I − C_u` may be singular.
fn along_fixed_point(
    p: &Problem,
    z: &[Grad; 7],
    g_w2: &SVector<Interval, 7>,
    g_rate: &SVector<Interval, 7>,
) -> Option<([Interval; 5], [Interval; 5])> {
    let [ce, cd] = control_jacobian(p, z)?;
    let (_, du) = implicit_inputs(&ce, &cd)?;
    let total = |g: &SVector<Interval, 7>| -> [Interval; 5] {
        std::array::from_fn(|i| g[i] + g[5] * du[0][i] + g[6] * du[1][i])
    };
    Some((total(g_w2), total(g_rate)))
}

/// `z` seeded for [`Grad`]: variable `j` is `(Z_j, e_j)`, so that a result's `eps[j]` is
/// `∂/∂z_j` enclosed over the box.
fn seeded_gradient(z: &[Interval; 7]) -> [Grad; 7] {
    std::array::from_fn(|j| {
        let mut e = SVector::<Interval, 7>::from_element(Interval::ZERO);
        e[j] = Interval::ONE;
        DualVec::new(z[j], Derivative::some(e))
    })
}

/// The scalar of the Hessian enclosures: gradients of gradients in `z = (s, u)`.
type Hess = DualVec<Grad, Const<7>>;

/// `z` seeded for [`Hess`]: the value part of variable `j` is `(Z_j, e_j)` and its outer
/// derivative part `e_j`, so that a result's `eps[j].eps[k]` is `∂²/∂z_j∂z_k` enclosed over
/// the box.
fn seeded_hessian(z: &[Interval; 7]) -> [Hess; 7] {
    let inner = seeded_gradient(z);
    std::array::from_fn(|j| {
        let mut outer =
            SVector::<Grad, 7>::from_element(DualVec::new(Interval::ZERO, Derivative::none()));
        outer[j] = DualVec::new(Interval::ONE, Derivative::none());
        DualVec::new(inner[j], Derivative::some(outer))
    })
}

/// The gradient and Hessian parts of a [`Hess`] result (absent parts are zero).
fn hessian_parts(r: &Hess) -> (SVector<Interval, 7>, [[Interval; 7]; 7]) {
    let g = r.re.eps.unwrap_generic(Const::<7>, Const::<1>);
    let outer = r.eps.unwrap_generic(Const::<7>, Const::<1>);
    let h = std::array::from_fn(|j| {
        let row = outer[j].eps.unwrap_generic(Const::<7>, Const::<1>);
        std::array::from_fn(|k| row[k])
    });
    (g, h)
}

/// The second-order forms of W and Ẇ along the fixed point, with what each scaled offset
/// adds to their widths.
struct SecondOrder {
    w2: Interval,
    w2_dot: Interval,
    w2_width_by_variable: [f64; 5],
    w2_dot_width_by_variable: [f64; 5],
}

/// The second-order (Taylor) form along the fixed point `u*(s)`: for `g(s) = G(s, u*(s))`,
/// `G ∈ {W, Ẇ}`, and every `s ∈ S` with midpoint `m`,
/// `g(s) ∈ g(m) + g_s(m)·(s − m) + ½ (s − m)ᵀ g_ss(S) (s − m)`
/// (Taylor's theorem with the integral remainder, `∫₀¹ (1 − t) dt = ½`). The centre value and
/// gradient are enclosed at the point `m` (its fixed point in `um`), so the interval
/// dependency that widens the gradient over a box enters only through the Hessian, times the
/// squared half-widths. By the implicit function theorem (`u = C(s, u)`, `J = I − C_u`):
/// `u_s = J⁻¹ C_s`, `J u_ss^k… = C_ss + C_su u_s + u_sᵀ C_us + u_sᵀ C_uu u_s` for each input,
/// and `g_ss = G_ss + G_su u_s + u_sᵀ G_us + u_sᵀ G_uu u_s + Σ_k G_{u_k} u*_k,ss`, with every
/// derivative of `G` and `C` enclosed over `S × U` by one evaluation on [`Hess`].
///
/// Valid only where `g` is C¹ with an absolutely continuous gradient along every segment of
/// `S`, which holds when no branch of the law or of the model is joined anywhere in the box
/// (a kink of a value, such as an input clamp, puts a jump into the gradient): `None` when
/// any join is tallied, when `J` may be singular, or when a point decision is undecided.
fn second_order_along_fixed_point(
    p: &Problem,
    tau: f64,
    s: &[Interval; 5],
    u: &[Interval; 2],
    um: &[Interval; 2],
) -> Option<SecondOrder> {
    let t = taylor_parts_along_fixed_point(p, tau, s, u, um)?;
    let mid: [f64; 5] = std::array::from_fn(|i| s[i].mid());
    let d_s: [Interval; 5] = std::array::from_fn(|i| s[i] - mid[i]);
    let form = |part: &TaylorParts| {
        let mut acc = part.center;
        let mut by: [f64; 5] = [0.0; 5];
        for i in 0..5 {
            acc += part.gradient[i] * d_s[i];
            by[i] += part.gradient[i].mag() * d_s[i].width();
            // ½ H_ii d_i² + Σ_{j>i} H_ij d_i d_j, H_ij enclosed by both H_ij and H_ji.
            let h = &part.hessian;
            acc += h[i][i] * d_s[i].sqr() * 0.5;
            by[i] += 0.5 * h[i][i].mag() * d_s[i].sqr().width();
            for j in (i + 1)..5 {
                let hij = meet(h[i][j], h[j][i]).unwrap_or(h[i][j]);
                let t = hij * (d_s[i] * d_s[j]);
                acc += t;
                by[i] += 0.5 * t.width();
                by[j] += 0.5 * t.width();
            }
        }
        (acc, by)
    };
    let (w2, w2_by) = form(&t[0]);
    let (w2_dot, rate_by) = form(&t[1]);
    Some(SecondOrder {
        w2,
        w2_dot,
        w2_width_by_variable: w2_by,
        w2_dot_width_by_variable: rate_by,
    })
}

/// The parts of a second-order form of `g(s) = G(s, u*(s))` over a box `S` with midpoint
/// `m`: `g(m)`, `g_s(m)` (both enclosed at the point) and `g_ss` enclosed over `S`.
struct TaylorParts {
    center: Interval,
    gradient: [Interval; 5],
    hessian: [[Interval; 5]; 5],
}

/// [`TaylorParts`] of W and Ẇ along the fixed point (see
/// [`second_order_along_fixed_point`]).
fn taylor_parts_along_fixed_point(
    p: &Problem,
    tau: f64,
    s: &[Interval; 5],
    u: &[Interval; 2],
    um: &[Interval; 2],
) -> Option<[TaylorParts; 2]> {
    let mid: [f64; 5] = std::array::from_fn(|i| s[i].mid());
    // (1) At the midpoint: g(m) and g_s(m) = G_s + G_u u_s, all on (m, U_m).
    let zm: [Interval; 7] = std::array::from_fn(|j| {
        if j < 5 {
            Interval::point(mid[j])
        } else {
            um[j - 5]
        }
    });
    let seeded_m = seeded_gradient(&zm);
    let ((wm, rm), tally_m) = track(|| w2_and_rate::<Grad>(p, tau, &seeded_m));
    if tally_m.straddles > 0 {
        return None;
    }
    let (cm, tally_cm) = track(|| control_jacobian(p, &seeded_m));
    if tally_cm.straddles > 0 {
        return None;
    }
    let [ce_m, cd_m] = cm?;
    let (_, du_m) = implicit_inputs(&ce_m, &cd_m)?;
    let total_m = |g: &SVector<Interval, 7>| -> [Interval; 5] {
        std::array::from_fn(|i| g[i] + g[5] * du_m[0][i] + g[6] * du_m[1][i])
    };
    let gw_m = total_m(&wm.eps.unwrap_generic(Const::<7>, Const::<1>));
    let gr_m = total_m(&rm.eps.unwrap_generic(Const::<7>, Const::<1>));

    // (2) Over the box S × U: G and C with their Hessians.
    let z: [Interval; 7] = std::array::from_fn(|j| if j < 5 { s[j] } else { u[j - 5] });
    let zh = seeded_hessian(&z);
    let ((w, r), tally) = track(|| w2_and_rate::<Hess>(p, tau, &zh));
    if tally.straddles > 0 {
        return None;
    }
    let (out, tally_c) = track(|| {
        let o: [Hess; 5] = std::array::from_fn(|i| zh[i] * p.half[i] + p.offset[i]);
        let uv = InputVector::from([zh[5], zh[6]]);
        let x = state_at_offsets(&p.law, p.center, &o, &uv);
        p.law.control(&x, &uv)
    });
    if tally_c.straddles > 0 {
        return None;
    }
    let (ce, ce2) = hessian_parts(&out.eta);
    let (cd, cd2) = hessian_parts(&out.delta_rad);
    let c2 = [ce2, cd2];
    let (jinv, us) = implicit_inputs(&ce, &cd)?;
    // The second derivative along the fixed point of a function F of z with Hessian `h`,
    // without the term in u_ss: F_ss + F_su u_s + u_sᵀ F_us + u_sᵀ F_uu u_s.
    let chain = |h: &[[Interval; 7]; 7]| -> [[Interval; 5]; 5] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let mut acc = h[i][j];
                for k in 0..2 {
                    acc += h[i][5 + k] * us[k][j] + us[k][i] * h[5 + k][j];
                    for l in 0..2 {
                        acc += us[k][i] * h[5 + k][5 + l] * us[l][j];
                    }
                }
                acc
            })
        })
    };
    let q = [chain(&c2[0]), chain(&c2[1])];
    let uss: [[[Interval; 5]; 5]; 2] = std::array::from_fn(|k| {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| jinv[k][0] * q[0][i][j] + jinv[k][1] * q[1][i][j])
        })
    });
    let along = |g: &SVector<Interval, 7>, h: &[[Interval; 7]; 7]| -> [[Interval; 5]; 5] {
        let base = chain(h);
        std::array::from_fn(|i| {
            std::array::from_fn(|j| base[i][j] + g[5] * uss[0][i][j] + g[6] * uss[1][i][j])
        })
    };
    let (gw, hw) = hessian_parts(&w);
    let (gr, hr) = hessian_parts(&r);
    Some([
        TaylorParts {
            center: wm.re,
            gradient: gw_m,
            hessian: along(&gw, &hw),
        },
        TaylorParts {
            center: rm.re,
            gradient: gr_m,
            hessian: along(&gr, &hr),
        },
    ])
}

/// `(J⁻¹, du*/ds = J⁻¹ C_s)` with `J = I − C_u`, from the control map's rows
/// `[∂η/∂z, ∂δ/∂z]`; `None` when `J` may be singular.
#[allow(clippy::type_complexity)]
fn implicit_inputs(
    ce: &SVector<Interval, 7>,
    cd: &SVector<Interval, 7>,
) -> Option<([[Interval; 2]; 2], [[Interval; 5]; 2])> {
    let one = Interval::ONE;
    let (a, b, c, d) = (one - ce[5], -ce[6], -cd[5], one - cd[6]);
    let det = a * d - b * c;
    if det.contains(0.0) {
        return None;
    }
    let inv = [[d / det, -b / det], [-c / det, a / det]];
    let du =
        std::array::from_fn(|r| std::array::from_fn(|i| inv[r][0] * ce[i] + inv[r][1] * cd[i]));
    Some((inv, du))
}

/// Settings of the branch and bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BnbSettings {
    /// Inner level of the shell: `W₂ < c₁` is excluded (Ẇ₂ → 0 at the equilibrium).
    pub c1: f64,
    /// Outer level of the shell.
    pub c2: f64,
    /// Boxes evaluated at most.
    pub max_boxes: usize,
    /// Bisections of one box at most.
    pub max_depth: usize,
    /// Wall time at most, s (checked between generations of boxes; `None`: no limit).
    #[serde(default)]
    pub max_seconds: Option<f64>,
}

impl BnbSettings {
    /// Checks the levels and the budget, naming the first bad one.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |name: &str, value: f64, reason: &str| {
            Err(AnalysisError::invalid_input(name, value, reason))
        };
        if !(self.c1.is_finite() && self.c1 >= 0.0) {
            return bad("c1", self.c1, "must be finite and at least 0");
        }
        if !(self.c2.is_finite() && self.c2 > self.c1) {
            return bad("c2", self.c2, "must be finite and above c1");
        }
        if self.max_boxes == 0 {
            return bad("max boxes", 0.0, "must be at least 1");
        }
        if let Some(t) = self.max_seconds {
            if !(t.is_finite() && t > 0.0) {
                return bad("max seconds", t, "must be finite and positive");
            }
        }
        if self.max_depth > 200 {
            return bad("max depth", self.max_depth as f64, "must be at most 200");
        }
        Ok(())
    }
}

/// The outcome of the branch and bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CertifyOutcome {
    /// Ẇ₂ < 0 proven on every box of the shell.
    Certified,
    /// Some boxes at the depth limit could not be proven.
    NotCertified,
    /// The box budget ran out first.
    BudgetExhausted,
}

/// What a leaf of the bisection tree is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LeafKind {
    /// `W₂ > c₂` or `W₂ < c₁` on the whole box.
    Outside,
    /// `Ẇ₂ < 0` on the whole box.
    Proven,
    /// Neither, at the depth limit.
    Failed,
    /// Not evaluated: the budget ran out.
    Open,
}

/// A leaf of the bisection tree with its enclosure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Leaf {
    /// The box.
    pub scaled: ScaledBox,
    /// What it is.
    pub kind: LeafKind,
    /// Its enclosure (`None` for an open leaf).
    pub enclosure: Option<BoxEnclosure>,
}

/// A box that could not be proven, with a sample at its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedBox {
    /// The box.
    pub scaled: ScaledBox,
    /// Its enclosure.
    pub enclosure: BoxEnclosure,
    /// W₂ at the centre (f64 evaluation, inputs at the fixed point).
    #[serde(with = "extended_f64::scalar")]
    pub center_w2: f64,
    /// Ẇ₂ at the centre: positive means a true violation, negative that the enclosure was
    /// too wide (overestimation).
    #[serde(with = "extended_f64::scalar")]
    pub center_w2_dot: f64,
}

/// The result of a branch and bound.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BnbResult {
    /// The outcome.
    pub outcome: CertifyOutcome,
    /// The settings.
    pub settings: BnbSettings,
    /// Boxes evaluated.
    pub boxes: usize,
    /// Deepest bisection reached.
    pub depth: usize,
    /// Leaves of each kind: outside, proven, failed, open.
    pub counts: [usize; 4],
    /// Volume of the proven leaves over the volume of the leaves not outside the shell.
    pub proven_volume_fraction: f64,
    /// Boxes whose evaluation made an undecided point decision.
    pub undecided_boxes: usize,
    /// The failed boxes (at most 20, largest Ẇ₂ at the centre first).
    pub failed: Vec<FailedBox>,
    /// Every leaf (the tree is rebuilt from them by [`check_leaves`]).
    pub leaves: Vec<Leaf>,
}

/// The branch and bound of Ẇ₂ < 0 over the shell `c₁ ≤ W₂ ≤ c₂` within `root`: boxes
/// are evaluated a generation at a time in parallel; a box entirely outside the shell is a
/// leaf, one with `Ẇ₂ < 0` on all of it is a proven leaf, others are bisected along the
/// direction [`split_direction`] chooses, up to `max_depth`. `sample` gives
/// `(W₂, Ẇ₂)` at a point, for the failed boxes' centres.
pub fn branch_and_bound(
    root: ScaledBox,
    half: &[f64; 5],
    s: &BnbSettings,
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
    sample: &(dyn Fn(&[f64; 5]) -> (f64, f64) + Sync),
) -> BnbResult {
    let mut pending = vec![(root, 0usize)];
    let mut boxes = 0;
    let mut depth = 0;
    let mut leaves = Vec::new();
    let mut undecided_boxes = 0;
    let mut exhausted = false;
    let start = std::time::Instant::now();
    let out_of_time = || {
        s.max_seconds
            .is_some_and(|t| start.elapsed().as_secs_f64() > t)
    };
    while !pending.is_empty() {
        if boxes + pending.len() > s.max_boxes || out_of_time() {
            exhausted = true;
            break;
        }
        boxes += pending.len();
        let evaluated = evaluate_generation(&pending, enclose);
        let mut next = Vec::new();
        for (b, d, e) in evaluated {
            depth = depth.max(d);
            undecided_boxes += usize::from(e.undecided > 0);
            let kind = classify(&e, s);
            match kind {
                Some(kind) => leaves.push(Leaf {
                    scaled: b,
                    kind,
                    enclosure: Some(e),
                }),
                None if d < s.max_depth => {
                    next.extend(b.split(split_direction(&b, &e, s)).map(|c| (c, d + 1)));
                }
                None => leaves.push(Leaf {
                    scaled: b,
                    kind: LeafKind::Failed,
                    enclosure: Some(e),
                }),
            }
        }
        pending = next;
    }
    leaves.extend(pending.iter().map(|(b, _)| Leaf {
        scaled: *b,
        kind: LeafKind::Open,
        enclosure: None,
    }));
    let mut counts = [0; 4];
    let (mut v_proven, mut v_open) = (0.0, 0.0);
    for l in &leaves {
        let v = l.scaled.volume(half);
        match l.kind {
            LeafKind::Outside => counts[0] += 1,
            LeafKind::Proven => {
                counts[1] += 1;
                v_proven += v;
            }
            LeafKind::Failed => {
                counts[2] += 1;
                v_open += v;
            }
            LeafKind::Open => {
                counts[3] += 1;
                v_open += v;
            }
        }
    }
    let mut failed: Vec<FailedBox> = leaves
        .iter()
        .filter(|l| l.kind == LeafKind::Failed)
        .map(|l| {
            let (w2, w2_dot) = sample(&l.scaled.center());
            FailedBox {
                scaled: l.scaled,
                enclosure: l.enclosure.unwrap_or(BoxEnclosure::unknown(1)),
                center_w2: w2,
                center_w2_dot: w2_dot,
            }
        })
        .collect();
    failed.sort_by(|a, b| b.center_w2_dot.total_cmp(&a.center_w2_dot));
    failed.truncate(20);
    let outcome = if exhausted {
        CertifyOutcome::BudgetExhausted
    } else if counts[2] > 0 {
        CertifyOutcome::NotCertified
    } else {
        CertifyOutcome::Certified
    };
    BnbResult {
        outcome,
        settings: *s,
        boxes,
        depth,
        counts,
        proven_volume_fraction: if v_proven + v_open > 0.0 {
            v_proven / (v_proven + v_open)
        } else {
            1.0
        },
        undecided_boxes,
        failed,
        leaves,
    }
}

/// One generation of boxes (with their depths) enclosed in parallel, in order.
fn evaluate_generation(
    pending: &[(ScaledBox, usize)],
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
) -> Vec<(ScaledBox, usize, BoxEnclosure)> {
    pending
        .par_iter()
        .map(|(b, d)| (*b, *d, enclose(b)))
        .collect()
}

/// The direction to bisect an unclassified box along: the *smear* rule (the scaled offset
/// that adds most width to the enclosure that failed). If the box's midpoint lies outside
/// the shell, the box is probably outside it and W₂'s enclosure is what is too wide;
/// otherwise Ẇ₂'s. Directions of zero width are never chosen; without usable widths (an
/// undecided box) the widest direction.
pub fn split_direction(b: &ScaledBox, e: &BoxEnclosure, s: &BnbSettings) -> usize {
    let in_shell = e.w2_mid >= s.c1 && e.w2_mid <= s.c2;
    let widths = if in_shell {
        &e.w2_dot_width_by_variable
    } else {
        &e.w2_width_by_variable
    };
    (0..5)
        .filter(|&i| b.hi[i] > b.lo[i] && widths[i].is_finite())
        .max_by(|&i, &j| widths[i].total_cmp(&widths[j]))
        .filter(|&i| widths[i] > 0.0)
        .unwrap_or_else(|| b.widest())
}

/// Outside, proven, or neither (`None`) — never decided from an invalid enclosure.
fn classify(e: &BoxEnclosure, s: &BnbSettings) -> Option<LeafKind> {
    if e.undecided > 0 {
        None
    } else if e.w2[0] > s.c2 || e.w2[1] < s.c1 {
        Some(LeafKind::Outside)
    } else if e.w2_dot[1] < 0.0 && !e.w2_may_jump {
        Some(LeafKind::Proven)
    } else {
        None
    }
}

/// Why a set of leaves is not a valid certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeafCheck {
    /// Leaves re-evaluated.
    pub leaves: usize,
    /// The first problem found, or `None` when every claim holds.
    pub problem: Option<String>,
}

/// Why `leaves` are not exactly the leaves of a bisection tree of `root` of depth at most
/// `max_depth` (`None` when they are), whatever rule chose the split directions.
///
/// The tree is rebuilt top-down: a node equal to a leaf is that leaf (and must contain no
/// other); any other node must be bisected along a direction whose midpoint separates
/// every leaf inside it (each lies in one half), and the halves are rebuilt in turn. When
/// the leaves come from a tree, any separating direction works (restricting that tree to
/// a half gives a tree of the half with the same leaves), so the greedy choice is exact.
pub fn tiling_problem(root: ScaledBox, max_depth: usize, leaves: &[Leaf]) -> Option<String> {
    let mut stack: Vec<(ScaledBox, Vec<usize>, usize)> =
        vec![(root, (0..leaves.len()).collect(), 0)];
    let mut used = 0;
    while let Some((b, inside, d)) = stack.pop() {
        if let Some(&k) = inside.iter().find(|&&k| leaves[k].scaled == b) {
            if inside.len() > 1 {
                return Some(format!(
                    "leaf {:?} overlaps {} other leaves",
                    leaves[k].scaled,
                    inside.len() - 1
                ));
            }
            used += 1;
            continue;
        }
        if inside.is_empty() {
            return Some(format!("no leaf covers the box {b:?}"));
        }
        if d >= max_depth {
            return Some(format!(
                "the box {b:?} at the depth limit is not a leaf ({} leaves inside)",
                inside.len()
            ));
        }
        let separates = |i: usize| {
            let m = 0.5 * (b.lo[i] + b.hi[i]);
            b.hi[i] > b.lo[i]
                && inside
                    .iter()
                    .all(|&k| leaves[k].scaled.hi[i] <= m || leaves[k].scaled.lo[i] >= m)
        };
        let Some(i) = (0..5).find(|&i| separates(i)) else {
            return Some(format!(
                "the {} leaves inside {b:?} are not a bisection of it",
                inside.len()
            ));
        };
        let m = 0.5 * (b.lo[i] + b.hi[i]);
        let [lower, upper] = b.split(i);
        let (below, above): (Vec<usize>, Vec<usize>) = inside
            .into_iter()
            .partition(|&k| leaves[k].scaled.hi[i] <= m);
        stack.push((lower, below, d + 1));
        stack.push((upper, above, d + 1));
    }
    (used != leaves.len()).then(|| {
        format!(
            "{} of {} leaves are not boxes of the bisection tree",
            leaves.len() - used,
            leaves.len()
        )
    })
}

/// Re-checks `leaves` independently of the run that made them: they must be exactly the
/// leaves of a bisection tree of `root` (rebuilt from the leaves alone, see
/// [`tiling_problem`], so that they tile the box without overlap), and every outside or proven leaf must be outside or
/// proven again when its enclosure is recomputed by `enclose`. A certificate (no failed or
/// open leaf) is valid only if this finds no problem.
pub fn check_leaves(
    root: ScaledBox,
    s: &BnbSettings,
    leaves: &[Leaf],
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
) -> LeafCheck {
    if let Some(problem) = tiling_problem(root, s.max_depth, leaves) {
        return LeafCheck {
            leaves: leaves.len(),
            problem: Some(problem),
        };
    }
    let problems: Vec<String> = leaves
        .par_iter()
        .filter(|l| matches!(l.kind, LeafKind::Outside | LeafKind::Proven))
        .filter_map(|l| {
            let e = enclose(&l.scaled);
            let again = classify(&e, s);
            (again != Some(l.kind)).then(|| {
                format!(
                    "leaf {:?} claims {:?} but re-evaluates to W2 {:?}, W2dot {:?} (undecided {})",
                    l.scaled, l.kind, e.w2, e.w2_dot, e.undecided
                )
            })
        })
        .collect();
    LeafCheck {
        leaves: leaves.len(),
        problem: problems.into_iter().next(),
    }
}

/// The check that the sublevel set `{W₂ ≤ c₂}` lies inside the box: `W₂ > c₂` proven on
/// every face (faces bisected like boxes, up to the depth limit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaceCheck {
    /// Every face proven.
    pub proven: bool,
    /// Boxes evaluated on the faces.
    pub boxes: usize,
    /// The first face box where `W₂ > c₂` could not be shown, with its W₂ enclosure.
    pub failed: Option<(ScaledBox, [f64; 2])>,
}

/// [`FaceCheck`] of `root` (every free direction, both sides).
pub fn check_faces(
    root: ScaledBox,
    half: &[f64; 5],
    s: &BnbSettings,
    enclose: &(dyn Fn(&ScaledBox) -> BoxEnclosure + Sync),
) -> FaceCheck {
    let mut boxes = 0;
    let mut pending: Vec<(ScaledBox, usize)> = Vec::new();
    for i in (0..5).filter(|&i| half[i] > 0.0) {
        for side in [root.lo[i], root.hi[i]] {
            let mut f = root;
            f.lo[i] = side;
            f.hi[i] = side;
            pending.push((f, 0));
        }
    }
    while !pending.is_empty() {
        if boxes + pending.len() > s.max_boxes {
            let (b, _) = pending[0];
            return FaceCheck {
                proven: false,
                boxes,
                failed: Some((b, [f64::NEG_INFINITY, f64::INFINITY])),
            };
        }
        boxes += pending.len();
        let evaluated = evaluate_generation(&pending, enclose);
        let mut next = Vec::new();
        for (b, d, e) in evaluated {
            if e.undecided == 0 && e.w2[0] > s.c2 {
                continue;
            }
            if d >= s.max_depth {
                return FaceCheck {
                    proven: false,
                    boxes,
                    failed: Some((b, e.w2)),
                };
            }
            next.extend(b.split(split_direction(&b, &e, s)).map(|c| (c, d + 1)));
        }
        pending = next;
    }
    FaceCheck {
        proven: true,
        boxes,
        failed: None,
    }
}

/// A certificate of Lyapunov decrease (`certificate.json`): the problem, the branch and
/// bound with every leaf, and the face check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// Always `waverider-certificate-1`.
    pub format: String,
    /// h₀, m.
    pub altitude_m: f64,
    /// Mach number.
    pub mach: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Model-error case name.
    pub case: String,
    /// Its factors.
    pub scaling: ModelScaling,
    /// The gains.
    pub gains: Gains,
    /// The box and the model settings.
    pub region: RegionSettings,
    /// τ of the certified function `W_τ = W₂ + τ C` (0: the paper's W₂), s; see
    /// [`waverider_design::ControlLaw::strict_cross_term`].
    #[serde(default)]
    pub cross_time_s: f64,
    /// The branch and bound.
    pub result: BnbResult,
    /// `{W₂ ≤ c₂}` inside the box (only checked when the box contains the reference).
    pub faces: Option<FaceCheck>,
}

/// The certificate format tag.
pub const CERTIFICATE_FORMAT: &str = "waverider-certificate-1";

impl Certificate {
    /// The problem the certificate is about, as a [`RegionProblem`].
    pub fn problem(&self) -> RegionProblem {
        RegionProblem {
            altitude_m: self.altitude_m,
            mach: self.mach,
            mass_kg: self.mass_kg,
            case: self.case.clone(),
            scaling: self.scaling,
            gains: self.gains,
            region: self.region,
        }
    }
}

/// τ of the certified function `W₂ + τ C` by default, s: the strict function. The paper's
/// W₂ (τ = 0) has a rate that vanishes on a curve crossing every one of its shells
/// (`γ_D = 0, X = 0, θ = θ_c, q = q_c`), so no shell of it can be proven along the full
/// flow; with τ = 3 s the default 5-D box at (24 km, Mach 5) is certified.
pub const DEFAULT_CROSS_TIME_S: f64 = 3.0;

/// The default c₁ as a fraction of c₂.
pub const C1_FRACTION: f64 = 0.1;

/// Rays along which the first switch of θ_c is searched (for the default c₂).
pub const SWITCH_RAYS: usize = 65_536;

/// The default c₂ is at most this fraction of the lowest W found at a switch of θ_c.
pub const SWITCH_MARGIN: f64 = 0.75;

/// The shell `c₁ ≤ W ≤ c₂` of a certificate ([`CertifyProblem::shell`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shell {
    /// Inner level c₁.
    pub c1: f64,
    /// Outer level c₂.
    pub c2: f64,
    /// `verify region`'s sampled level set, when c₂ was derived from it.
    pub level_set_c: Option<f64>,
    /// The lowest W found where θ_c first switches (AoA limit or ψ's altitude saturation)
    /// along rays from the reference; `None` if no ray meets a switch inside the box.
    pub first_switch_w: Option<f64>,
}

/// Certifies `spec` on `params`' design model for `W₂ + τ C` (τ = `cross_time_s`, s) over
/// the shell of `bnb`: [`CertifyProblem::new`], then [`CertifyProblem::certify`].
pub fn certify(
    params: &VehicleParams,
    spec: &RegionProblem,
    cross_time_s: f64,
    bnb: &BnbSettings,
) -> Result<Certificate, AnalysisError> {
    bnb.validate()?;
    CertifyProblem::new(params, spec, cross_time_s)?.certify(bnb)
}

/// Re-checks a certificate from its problem alone: rebuilds the problem, the bisection
/// tree from the leaves, and re-evaluates every leaf ([`check_leaves`]).
pub fn check_certificate(
    params: &VehicleParams,
    c: &Certificate,
) -> Result<LeafCheck, AnalysisError> {
    if c.format != CERTIFICATE_FORMAT {
        return Err(AnalysisError::invalid_input(
            format!("certificate format {:?}", c.format),
            f64::NAN,
            format!("this build reads {CERTIFICATE_FORMAT}"),
        ));
    }
    c.result.settings.validate()?;
    let p = CertifyProblem::of_certificate(params, c)?;
    let s = &c.result.settings;
    let enclose = |b: &ScaledBox| p.enclose_in_shell(b, s.c1, s.c2);
    crate::parallel::on_threads(c.region.threads, || {
        check_leaves(p.whole(), &c.result.settings, &c.result.leaves, &enclose)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::OperatingPoint;

    fn problem(tau: f64) -> CertifyProblem {
        CertifyProblem::new(
            &VehicleParams::default_vehicle(),
            &RegionProblem::new(
                OperatingPoint {
                    altitude_m: 24_000.0,
                    mach: 5.0,
                    mass_kg: 5000.0,
                },
                Gains::default(),
            )
            .with_case("nominal", ModelScaling::default())
            .with_settings(RegionSettings::default()),
            tau,
        )
        .unwrap()
    }

    /// The Taylor parts of the second-order form on a tiny box against finite differences
    /// of the `f64` function along the fixed point (solved again at every point): the
    /// gradient at the midpoint (central differences) and the Hessian (second differences),
    /// which checks the seeding of the nested duals and the implicit function's second
    /// derivatives.
    #[test]
    fn taylor_parts_match_finite_differences_along_the_fixed_point() {
        let cp = problem(3.0);
        let p = &cp.problem;
        let g = |s: &[f64; 5]| cp.sample(s);
        for dir in [
            [0.3, -0.5, 0.8, 0.2, -0.4],
            [-0.6, 0.2, -0.3, -0.7, 0.5],
            [0.1, 0.9, 0.4, -0.2, 0.3],
        ] {
            // Scale the direction to W ≈ 1 (inside the certified shell).
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..50 {
                let t = 0.5 * (lo + hi);
                if g(&dir.map(|d| d * t)).0 < 1.0 {
                    lo = t;
                } else {
                    hi = t;
                }
            }
            let c = dir.map(|d| d * lo);
            let r = 1e-7;
            let s: [Interval; 5] =
                std::array::from_fn(|i| Interval::try_new(c[i] - r, c[i] + r).unwrap());
            let o: [Interval; 5] = std::array::from_fn(|i| s[i] * p.half[i] + p.offset[i]);
            let lim = p.law.limits();
            let u0 = [
                Interval::try_new(lim.eta.0, lim.eta.1).unwrap(),
                Interval::try_new(lim.delta_rad.0, lim.delta_rad.1).unwrap(),
            ];
            let u = contract_inputs(p, &o, u0).unwrap();
            let refined = refine_inputs(p, &s, u).unwrap();
            let um = refined.at_mid.unwrap();
            let (parts, undecided) =
                track_decisions(|| taylor_parts_along_fixed_point(p, 3.0, &s, &refined.u, &um));
            assert_eq!(undecided, 0);
            let parts = parts.expect("no switch near a point of W = 1");
            for (k, part) in parts.iter().enumerate() {
                let f = |x: &[f64; 5]| if k == 0 { g(x).0 } else { g(x).1 };
                let at = |steps: &[(usize, f64)]| {
                    let mut x = c;
                    for &(i, h) in steps {
                        x[i] += h;
                    }
                    f(&x)
                };
                let scale = part
                    .hessian
                    .iter()
                    .flatten()
                    .map(|h| h.mag())
                    .fold(1.0, f64::max);
                let mut worst = 0.0f64;
                for i in 0..5 {
                    let h = 1e-5;
                    let fd = (at(&[(i, h)]) - at(&[(i, -h)])) / (2.0 * h);
                    let gi = part.gradient[i].mid();
                    assert!(
                        (fd - gi).abs() <= 1e-5 * scale.max(gi.abs()),
                        "{} gradient {i}: {gi} against the central difference {fd}",
                        ["W", "Wdot"][k]
                    );
                    for j in 0..5 {
                        let h = 1e-3;
                        let fd = (at(&[(i, h), (j, h)])
                            - at(&[(i, h), (j, -h)])
                            - at(&[(i, -h), (j, h)])
                            + at(&[(i, -h), (j, -h)]))
                            / (4.0 * h * h);
                        let hij = part.hessian[i][j].mid();
                        worst = worst.max((fd - hij).abs() / scale);
                        assert!(
                            (fd - hij).abs() <= 1e-6 * scale,
                            "{} Hessian ({i}, {j}): {hij} against the second difference {fd} (scale {scale})",
                            ["W", "Wdot"][k]
                        );
                    }
                }
                eprintln!(
                    "{}: Hessian scale {scale:.3e}, worst second difference off by {worst:.2e} of it",
                    ["W", "Wdot"][k]
                );
            }
        }
    }
}
