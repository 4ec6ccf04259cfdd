//! The enclosure of one box: the input fixed point (contraction, Krawczyk), the
//! mean-value forms and the second-order form along the fixed point (see the module
//! documentation of [`super`]).

use super::*;
use crate::verify::region::{state_at_offsets, Problem};
use nalgebra::{Const, SVector};
use num_dual::{Derivative, Dual, DualVec};
use serde::{Deserialize, Serialize};
use waverider_design::{KnownOffsets, WithGains};
use waverider_interval::{
    track, track_decisions, Interval, IntervalHessian, IntervalHessian5, IntervalHessian7,
    Piecewise,
};
use waverider_model::{InputVector, Plant, StateVector};

/// The scalar of gradient enclosures over `N` variables.
pub(super) type GradOf<const N: usize> = DualVec<Interval, Const<N>>;

/// The scalar of the gradient enclosures: 5 scaled offsets and 2 inputs.
pub(super) type Grad = GradOf<7>;

/// What is known of W₂ and Ẇ₂ on one box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxEnclosure {
    /// Enclosure of W₂, `[lo, hi]`.
    #[serde(with = "super::boxes::extended_f64::arr")]
    pub w2: [f64; 2],
    /// Enclosure of Ẇ₂.
    #[serde(with = "super::boxes::extended_f64::arr")]
    pub w2_dot: [f64; 2],
    /// Enclosure of the fixed-point inputs `[η, δ]`.
    #[serde(with = "super::boxes::extended_f64::arr2x2")]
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
    #[serde(default, with = "super::boxes::extended_f64::arr")]
    pub w2_dot_width_by_variable: [f64; 7],
    /// The same for W₂'s mean-value enclosure, `mag(∂W₂/∂z_j) · width(z_j)`.
    #[serde(default, with = "super::boxes::extended_f64::arr")]
    pub w2_width_by_variable: [f64; 7],
    /// W₂ at the box's midpoint (inputs at the midpoint of their enclosure): whether the
    /// box's centre lies in the shell, for the choice of the split.
    #[serde(default, with = "super::boxes::extended_f64::scalar")]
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
    pub(super) fn unknown(undecided: usize) -> BoxEnclosure {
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
pub(super) const KRAWCZYK_STEPS: usize = 2;

/// Contractions of the input enclosure at most.
pub(super) const INPUT_CONTRACTIONS: usize = 40;

/// `(W₂, Ẇ₂)` at `z = (s, u)` along the design model's full flow (11), generic over the
/// scalar.
pub(super) fn w2_and_rate<D: WithGains<f64>>(p: &Problem, cross_time_s: f64, z: &[D; 7]) -> (D, D)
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
pub(super) fn shrink_ratio(next: &[Interval; 2], old: &[Interval; 2]) -> f64 {
    (0..2)
        .map(|k| next[k].width() / old[k].width().max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max)
}

/// `a ∩ b`, `None` when empty.
pub(super) fn meet(a: Interval, b: Interval) -> Option<Interval> {
    a.intersect(&b)
}

/// The enclosure of one box (see the module documentation).
pub(super) fn enclose_box(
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

pub(super) fn enclose_inner(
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
pub(super) fn state_widths(by: [f64; 5]) -> [f64; 7] {
    std::array::from_fn(|j| if j < 5 { by[j] } else { 0.0 })
}

/// `Uₖ₊₁ = control(x(O, Uₖ), Uₖ) ∩ Uₖ` from `u0` until it stops shrinking; `None` if it
/// empties (no fixed point in `u0`).
pub(super) fn contract_inputs(
    p: &Problem,
    o: &[Interval; 5],
    u0: [Interval; 2],
) -> Option<[Interval; 2]> {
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
pub(super) fn control_jacobian(p: &Problem, z: &[Grad; 7]) -> Option<[SVector<Interval, 7>; 2]> {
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
pub(super) fn refine_inputs(
    p: &Problem,
    s: &[Interval; 5],
    u: [Interval; 2],
) -> Option<RefinedInputs> {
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
pub(super) struct RefinedInputs {
    u: [Interval; 2],
    at_mid: Option<[Interval; 2]>,
}

/// The total gradients over the box of W₂ and Ẇ₂ with respect to the scaled offsets along
/// the fixed point, `∂g/∂s + ∂g/∂u (I − C_u)⁻¹ C_s`; `None` when `I − C_u` may be singular.
pub(super) fn along_fixed_point(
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

/// `z` seeded for gradients over its `N` variables ([`Grad`] for `(s, u)`, [`WGrad`] for
/// `s` alone): variable `j` is `(Z_j, e_j)`, so that a result's `eps[j]` is `∂/∂z_j`
/// enclosed over the box.
pub(super) fn seeded_gradient<const N: usize>(z: &[Interval; N]) -> [GradOf<N>; N] {
    std::array::from_fn(|j| {
        let mut e = SVector::<Interval, N>::from_element(Interval::ZERO);
        e[j] = Interval::ONE;
        DualVec::new(z[j], Derivative::some(e))
    })
}

/// The scalar of the Hessian enclosures in `z = (s, u)`: value, gradient and the Hessian's
/// upper triangle ([`IntervalHessian`], half the work of a nested dual number).
pub(super) type Hess = IntervalHessian7;

/// `z` seeded for Hessians over its `N` variables ([`Hess`], [`WHess`]): variable `j` is
/// `Z_j` with gradient `e_j`, so that a result's `hessian(j, k)` is `∂²/∂z_j∂z_k` enclosed
/// over the box.
pub(super) fn seeded_hessian<const N: usize, const T: usize>(
    z: &[Interval; N],
) -> [IntervalHessian<N, T>; N] {
    std::array::from_fn(|j| IntervalHessian::variable(z[j], j))
}

/// The gradient and Hessian parts of a [`Hess`] or [`WHess`] result.
pub(super) fn hessian_parts<const N: usize, const T: usize>(
    r: &IntervalHessian<N, T>,
) -> (SVector<Interval, N>, [[Interval; N]; N]) {
    (SVector::from(r.gradient()), r.hessian_matrix())
}

/// The second-order forms of W and Ẇ along the fixed point, with what each scaled offset
/// adds to their widths.
pub(super) struct SecondOrder {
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
pub(super) fn second_order_along_fixed_point(
    p: &Problem,
    tau: f64,
    s: &[Interval; 5],
    u: &[Interval; 2],
    um: &[Interval; 2],
) -> Option<SecondOrder> {
    let t = taylor_parts_along_fixed_point(p, tau, s, u, um)?;
    let mid: [f64; 5] = std::array::from_fn(|i| s[i].mid());
    let d_s: [Interval; 5] = std::array::from_fn(|i| s[i] - mid[i]);
    let (w2, w2_by) = t[0].form(&d_s);
    let (w2_dot, rate_by) = t[1].form(&d_s);
    Some(SecondOrder {
        w2,
        w2_dot,
        w2_width_by_variable: w2_by,
        w2_dot_width_by_variable: rate_by,
    })
}

/// The parts of a second-order form of `g(s) = G(s, u*(s))` over a box `S` with midpoint
/// `m`: `g(m)`, `g_s(m)` (both enclosed at the point) and `g_ss` enclosed over `S`.
pub(super) struct TaylorParts {
    center: Interval,
    gradient: [Interval; 5],
    hessian: [[Interval; 5]; 5],
}

impl TaylorParts {
    /// `g(m) + g_s(m)·d + ½ dᵀ g_ss d` over the offsets `d = S − m`, with the width each
    /// offset adds (the first- and second-order terms of direction i; a cross term's width
    /// shared half and half).
    fn form(&self, d_s: &[Interval; 5]) -> (Interval, [f64; 5]) {
        let mut acc = self.center;
        let mut by: [f64; 5] = [0.0; 5];
        let h = &self.hessian;
        for i in 0..5 {
            acc += self.gradient[i] * d_s[i];
            by[i] += self.gradient[i].mag() * d_s[i].width();
            // ½ H_ii d_i² + Σ_{j>i} H_ij d_i d_j, H_ij enclosed by both H_ij and H_ji.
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
    }
}

/// [`TaylorParts`] of W and Ẇ along the fixed point (see
/// [`second_order_along_fixed_point`]).
pub(super) fn taylor_parts_along_fixed_point(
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

/// The scalar of W's gradient enclosure on a box: the 5 scaled offsets (W takes no input).
pub(super) type WGrad = GradOf<5>;

/// The scalar of W's Hessian enclosure in the 5 scaled offsets.
pub(super) type WHess = IntervalHessian5;

/// `W_τ` at the scaled offsets `s`, generic over the scalar: with the offsets known W is a
/// function of them alone, `W₀(h, V, γ_D) + (c_θ/2) o₃² + (c_q/2) o₄² + τ C`
/// ([`waverider_design::ControlLaw::w_tau_at_errors`]), the value [`w2_and_rate`] gives
/// (to the bit in `f64`) without the inputs and the Lie derivatives.
pub(super) fn w_at_scaled<D: WithGains<f64>>(p: &Problem, tau: f64, s: &[D; 5]) -> D {
    let o: [D; 5] = std::array::from_fn(|i| s[i] * p.half[i] + p.offset[i]);
    p.law.w_tau_at_errors(
        [o[0] + p.center[0], o[1] + p.center[1], o[2]],
        o[3],
        o[4],
        tau,
    )
}

/// An enclosure of W alone on the box `b`, with the width each scaled offset adds to it and
/// W at the box's midpoint, or `None` where a point decision could not be taken soundly.
///
/// The natural extension, met with the mean-value form `W(m) + ∇W(S)·(S − m)` (W is C¹ in
/// the offsets: its saturations, ψ and ψ_e, are C¹). Where `wanted` is not yet decided by
/// that (`wanted(w)` false) and no branch is joined inside the box, also the second-order
/// form `W(m) + ∇W(m)·(S − m) + ½ (S − m)ᵀ ∇²W(S) (S − m)` (Taylor with the integral
/// remainder; the gradient at the point m, the Hessian over the box from one evaluation on
/// [`WHess`]). Far cheaper than the box's whole enclosure ([`enclose_box`]), which also
/// encloses the inputs' fixed point and Ẇ through nested Lie derivatives: what the
/// re-check of the leaves outside the shell and of the faces uses.
pub(super) fn enclose_w(
    p: &Problem,
    tau: f64,
    b: &ScaledBox,
    wanted: impl Fn(Interval) -> bool,
) -> Option<WEnclosure> {
    let (r, undecided) = track_decisions(|| {
        let s = b.intervals();
        let mid: [f64; 5] = std::array::from_fn(|i| s[i].mid());
        let d_s: [Interval; 5] = std::array::from_fn(|i| s[i] - mid[i]);
        let w = w_at_scaled::<WGrad>(p, tau, &seeded_gradient(&s));
        let g = w.eps.unwrap_generic(Const::<5>, Const::<1>);
        let at_mid = w_at_scaled::<Interval>(p, tau, &mid.map(Interval::point));
        let mut mv = at_mid;
        for i in 0..5 {
            mv += g[i] * d_s[i];
        }
        let mut by: [f64; 5] = std::array::from_fn(|i| g[i].mag() * s[i].width());
        let mut enclosure = meet(mv, w.re).unwrap_or(w.re);
        if !wanted(enclosure) {
            if let Some((form, form_by)) = w_second_order(p, tau, &s, &mid, at_mid) {
                if form.width() < enclosure.width() {
                    by = form_by;
                }
                enclosure = meet(enclosure, form).unwrap_or(enclosure);
            }
        }
        WEnclosure {
            w: enclosure,
            w_width_by_variable: by,
            w_mid: at_mid.mid(),
        }
    });
    (undecided == 0).then_some(r)
}

/// W's second-order form on the box `s` with midpoint `mid` (see [`enclose_w`]), with the
/// width each offset adds; `None` where a branch of W is joined inside the box.
fn w_second_order(
    p: &Problem,
    tau: f64,
    s: &[Interval; 5],
    mid: &[f64; 5],
    at_mid: Interval,
) -> Option<(Interval, [f64; 5])> {
    let (wm, tally_m) =
        track(|| w_at_scaled::<WGrad>(p, tau, &seeded_gradient(&mid.map(Interval::point))));
    let (wh, tally) = track(|| w_at_scaled::<WHess>(p, tau, &seeded_hessian(s)));
    if tally.straddles > 0 || tally_m.straddles > 0 {
        return None;
    }
    let g = wm.eps.unwrap_generic(Const::<5>, Const::<1>);
    let parts = TaylorParts {
        center: at_mid,
        gradient: std::array::from_fn(|i| g[i]),
        hessian: hessian_parts(&wh).1,
    };
    let d_s: [Interval; 5] = std::array::from_fn(|i| s[i] - mid[i]);
    Some(parts.form(&d_s))
}

/// What [`enclose_w`] knows of W on a box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WEnclosure {
    /// The enclosure of W.
    pub(super) w: Interval,
    /// `mag(∂W/∂s_i) · width(s_i)` (the second-order form's terms of direction i where it
    /// is the narrower): what makes the enclosure wide, to choose a split.
    pub(super) w_width_by_variable: [f64; 5],
    /// W at the box's midpoint (the midpoint of its point enclosure).
    pub(super) w_mid: f64,
}

impl WEnclosure {
    /// As a [`BoxEnclosure`] that knows nothing of Ẇ (for the face check, which asks W only).
    pub(super) fn as_box_enclosure(&self) -> BoxEnclosure {
        let widths = state_widths(self.w_width_by_variable);
        BoxEnclosure {
            w2: [self.w.lo(), self.w.hi()],
            w2_dot: [f64::NEG_INFINITY, f64::INFINITY],
            inputs: [[f64::NEG_INFINITY, f64::INFINITY]; 2],
            undecided: 0,
            w2_dot_width_by_variable: widths,
            w2_width_by_variable: widths,
            w2_mid: self.w_mid,
            natural_extension_only: true,
            w2_may_jump: false,
        }
    }
}

/// `(J⁻¹, du*/ds = J⁻¹ C_s)` with `J = I − C_u`, from the control map's rows
/// `[∂η/∂z, ∂δ/∂z]`; `None` when `J` may be singular.
#[allow(clippy::type_complexity)]
pub(super) fn implicit_inputs(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::{RegionProblem, RegionSettings};
    use crate::OperatingPoint;
    use waverider_design::Gains;
    use waverider_model::{ModelScaling, VehicleParams};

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

    /// W's own enclosure ([`enclose_w`]), which the re-check of the leaves outside the shell
    /// uses, against W computed the long way: at every sample W in `f64` from the offsets
    /// alone equals, to the bit, the W of the full evaluation with the inputs at their fixed
    /// point ([`CertifyProblem::sample`]); every such sample of a box lies inside the box's
    /// enclosure; and the enclosure is no wider than the whole enclosure's (it has the same
    /// mean-value form, and the second-order form wherever that is asked for).
    #[test]
    fn w_alone_encloses_the_sampled_w_and_is_no_wider_than_the_whole_enclosure() {
        let cp = problem(3.0);
        let p = &cp.problem;
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut boxes = 0;
        for &width in &[1.0, 0.25, 0.05, 0.01] {
            for _ in 0..12 {
                let lo: [f64; 5] = std::array::from_fn(|_| -1.0 + (2.0 - width) * uniform());
                let b = ScaledBox {
                    lo,
                    hi: std::array::from_fn(|i| lo[i] + width),
                };
                let Some(e) = enclose_w(p, 3.0, &b, |_| false) else {
                    continue;
                };
                boxes += 1;
                for _ in 0..20 {
                    let x: [f64; 5] =
                        std::array::from_fn(|i| b.lo[i] + (b.hi[i] - b.lo[i]) * uniform());
                    let long_way = cp.sample(&x).0;
                    assert_eq!(w_at_scaled::<f64>(p, 3.0, &x).to_bits(), long_way.to_bits());
                    assert!(
                        e.w.contains(long_way),
                        "W = {long_way} at {x:?} outside {:?} on {b:?}",
                        e.w
                    );
                }
                let whole = cp.enclose(&b);
                if whole.undecided == 0 {
                    // Rounding apart, the same forms: allow one part in 1e9 of W's size.
                    let slack = 1e-9 * whole.w2[1].abs().max(1.0);
                    assert!(
                        e.w.width() <= (whole.w2[1] - whole.w2[0]) + slack,
                        "W alone {:?} wider than the whole enclosure's {:?} on {b:?}",
                        e.w,
                        whole.w2
                    );
                }
            }
        }
        assert!(boxes >= 40, "only {boxes} boxes decided");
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
