//! An outward-rounded interval scalar for num-dual's generic code, with a tally of the point
//! decisions that are unsound on intervals, and a trait for sound branching.
//!
//! [`Interval`] implements [`num_dual::DualNum`] (with `Primitive = f64`), so the model code
//! that is generic over dual numbers runs on `Interval`, `Dual<Interval>`,
//! `Dual<Dual<Interval>>` and `DualVec<Interval, Const<N>>`: the value and every derivative
//! part come out as intervals that enclose the true value and derivatives at every point of
//! the input box — provided no undecided point decision was made ([`track_decisions`]).
//!
//! ```
//! use num_dual::{Dual, DualNum};
//! use waverider_interval::{track_decisions, Interval};
//!
//! let x = Dual::new(Interval::try_new(0.5, 0.6).unwrap(), Interval::point(1.0));
//! let (y, undecided) = track_decisions(|| x.sin() * x.exp());
//! assert_eq!(undecided, 0);
//! // d/dx (sin x · e^x) = (sin x + cos x) e^x encloses the derivative at 0.55:
//! let x0 = 0.55_f64;
//! assert!(y.eps.contains((x0.sin() + x0.cos()) * x0.exp()));
//! ```
//!
//! # Rounding model
//! The arithmetic runs in the default IEEE 754 round-to-nearest mode (Rust offers no other).
//! `+ - × ÷` of two `f64` are correctly rounded, so the exact result lies between
//! `r.next_down()` and `r.next_up()` of the computed `r`: every lower bound is moved down
//! one step and every upper bound up one step. Multiplication and division take the minimum
//! and maximum of the four end-point products/quotients (a `0·∞` product is ignored; the same
//! bound comes from another product). Results stay exact only where that is provable:
//! negation, adding/subtracting the point 0, multiplying by the point 0 or ±1, dividing by the
//! point 1, `0 / y`. A divisor containing 0 gives [`Interval::ENTIRE`].
//! Because rounding to nearest is monotone, an interval result also contains the `f64` result
//! of the same operation applied to any points of the operands; by induction, evaluating the
//! same generic code on intervals encloses both the exact real value and the `f64` value at
//! every point of the box.
//!
//! # Elementary functions and their margins
//! Functions are evaluated by `std` (the platform libm) at the end points, using monotonicity
//! (and, for `sin`/`cos`/`tan`, a conservative test for extrema and poles inside the interval),
//! then widened by [`LIBM_STEPS`]` = 8` steps of `next_down`/`next_up` ([`CBRT_STEPS`]` = 16`
//! for `cbrt`, one step for the correctly rounded `sqrt`) and clamped to the function's range
//! where known (`exp >= 0`, `|sin| <= 1`, …). glibc documents at most 1–2 ulp for the
//! functions used (up to 4 for `cbrt` on some targets); `4e` steps cover an error of `e` ulp
//! both for the true value and for the computed `f64` value at an inner point, including a
//! factor 2 for binade boundaries. The tests check the enclosures against 50-digit `mpmath`
//! values at hard points. A libm worse than glibc's documented bounds would void the
//! margins. (Measured: with 0 steps 211 of the 326 reference values fall outside, with 1 step
//! none do; 8 is the documented bound with its safety factors.) `powi` does not use libm: it
//! is compiler-rt's square-and-multiply loop (what `f64::powi` runs) on outward-rounded
//! intervals. `asinh`, `acosh`, `atanh` are not libm calls in Rust's `std` but `f64` formulas
//! that lose accuracy near ±1 (std's `atanh(-0.9999999999999999)` is 2 % off); they are
//! enclosed by interval arithmetic on stable formulas and hulled with `std`'s value, so that
//! the `f64` result stays inside too.
//!
//! Out-of-domain arguments (`sqrt`, `ln`, `powf` of negative points, `asin` beyond ±1, …)
//! follow IEEE 1788: the result encloses the function on the part of the interval inside the
//! domain, and a *domain event* is counted; nothing left gives `ENTIRE`.
//!
//! # Decision tracking
//! Generic code branches on point values. On intervals these questions are answered
//! "certainly", and whenever the answer is not the same at every point of the interval the
//! thread-local tally is incremented ([`track_decisions`], [`track`], [`undecided_count`],
//! [`reset_undecided`]):
//! * `DualStruct::re()` of a non-degenerate interval (it returns the midpoint, which generic
//!   code compares: `x.re() < c`);
//! * `partial_cmp`, `<`, `<=`, `>`, `>=`, `==`, `!=` against an interval or an `f64`: `a < b`
//!   is "certainly less" (`a.hi < b.lo`), `<=` is `a.hi <= b.lo`, etc.; `partial_cmp` is `Less`
//!   / `Greater` when certain, `Equal` only for equal points, `None` (counted) otherwise; an
//!   undecided operator counts and returns `false`;
//! * `is_positive` (certainly `>= 0`, with `f64`'s convention that zero is `+0.0`, positive)
//!   and `is_negative` (certainly `< 0`) of an interval with points on both sides — so
//!   `[0, 1]` is decided positive while `[-1, 0]` is undecided (its point 0 is "positive");
//!   `is_zero`/`is_one` of an interval that contains 0 (1) but is not that point;
//! * domain events of elementary functions (the `f64` function's own decision between a
//!   number and NaN).
//!
//! `signum`, `abs`, `abs_sub`, `max`, `min` of an `Interval` are interval functions (sound
//! hulls), not decisions, and do not count. num-dual's `Dual` methods that branch on the inner
//! value are caught through the inner calls: `Dual::abs` and `Dual::signum` ask
//! `is_positive` (and `is_zero`), `Dual::abs_sub` and `sph_j*` ask `re()`, `Dual`'s
//! comparisons compare the inner intervals — each counts on a straddling box. Its other
//! methods (`recip`, `powi`, `powf`, `sqrt`, `exp`, `ln`, `sin_cos`, …) only use the inner
//! type's arithmetic and functions and are sound.
//!
//! A computation's interval result encloses what the `f64` program computes at every point
//! of the box only if its count is zero. To make a branch sound instead of counted, write it
//! with [`piecewise`] ([`Piecewise`], [`Side`], [`clamp_sound`]).
//!
//! Comparisons are by certainty, not by the midpoint: `partial_cmp` may be `None` where
//! `<=` is `true` (e.g. `[1, 2]` and `[2, 3]`), which departs from std's consistency rule
//! for `PartialOrd`; use [`Interval::identical`] for structural equality. The count is
//! thread-local: work sent to other threads is not seen by [`track_decisions`].
//!
//! # Known looseness (sound, but wider than necessary)
//! * The dependency problem of interval arithmetic: `x * x` on `[-1, 1]` is `[-1, 1]`
//!   ([`Interval::sqr`] and `powi(2)` of an `Interval` give `[0, 1]`, but num-dual's
//!   `Dual::powi(2)` is `self * self`, so the value part of `Dual<Interval>::powi(2)` is
//!   `[-1, 1]` there).
//! * Division by, and `recip` of, an interval containing 0 is `ENTIRE`, also when 0 is only an
//!   end point; so `powi(-n)` of such an interval is `ENTIRE`, and so is `recip` of an
//!   overflowed power's `[MAX, inf]` lower end (`2^-1074` as `1/2^1074` is `[-5e-324, 5.6e-309]`).
//! * Products are rounded outward even when exact (only zero factors and ±1 are recognised):
//!   `[0, 1]·[0, 1] = [0, 1 + 2⁻⁵²]`; `powi(n)` widens like `|n|` ulps.
//! * `atan2` with a first argument not certainly positive is `[-π, π]`; `sph_j0/1/2` are
//!   `[-1, 1]`; `%` is bounded only by sign and magnitude; `sin`/`cos` of intervals beyond
//!   about `2⁵²` are `[-1, 1]`, `tan` there `ENTIRE`.
//! * num-dual's `ndarray` feature (off in this workspace) would require `ScalarOperand`, which
//!   is not implemented here.

mod decisions;
mod dualnum;
mod elementary;
mod hessian;
mod interval;
mod piecewise;

pub use decisions::{
    joined_smoothly, note_straddle, reset_undecided, track, track_decisions, undecided_count,
    undecided_tally, Tally,
};
pub use elementary::{CBRT_STEPS, LIBM_STEPS};
pub use hessian::{IntervalHessian, IntervalHessian5, IntervalHessian7};
pub use interval::{Interval, IntervalError};
pub use piecewise::{clamp_sound, piecewise, Piecewise, Side};
