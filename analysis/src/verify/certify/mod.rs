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
//!    one evaluation on [`waverider_interval::IntervalHessian7`] (value, gradient and the
//!    Hessian's upper triangle in the 7 variables). The first-order forms are wide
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
//!
//! The jobs live in their own files: `boxes` (boxes of scaled offsets), `enclosure` (one
//! box's enclosures), `problem` ([`CertifyProblem`] and the default [`Shell`]), `bnb` (the
//! branch and bound), `check` (the re-check of leaves and the face check) and `certificate`
//! (the file, [`certify`] and [`check_certificate`]).

mod bnb;
mod boxes;
mod certificate;
mod check;
mod enclosure;
mod obstruction;
mod problem;
pub mod shell;

pub use bnb::*;
pub use boxes::*;
pub use certificate::*;
pub use check::*;
pub use enclosure::*;
pub use obstruction::*;
pub use problem::*;
