//! Sound branching: [`Piecewise`], [`piecewise`] and [`clamp_sound`].
//!
//! Generic model code branches like `if x.re() < at { below(x) } else { at_or_above(x) }`.
//! For `f64` and dual numbers over `f64` that is exact; for a box of intervals it is a point
//! decision that is wrong for part of the box (and is counted as undecided, see
//! [`track_decisions`](crate::track_decisions)). [`piecewise`] replaces such a branch: it
//! evaluates the one branch that every point of the box takes when that is decided, and the
//! hull of both branches when the box straddles the switch.
//!
//! See [`piecewise`] for why the hull is sound.

use crate::interval::Interval;
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim};
use num_dual::{Derivative, Dual, DualNum, DualVec};

/// Where a value lies relative to a switch point `at`, in the sense of the branch
/// `if x < at { below } else { at_or_above }`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Every point is `< at`.
    Below,
    /// Every point is `== at`.
    At,
    /// Every point is `>= at`, and not all are `== at`.
    Above,
    /// Some points are `< at` and some `>= at` (or `at`/the value is NaN).
    Straddles,
}

/// A value on which a branch can be decided soundly, and whose branches can be joined.
pub trait Piecewise: Sized {
    /// `true` for point types (`f64` and dual numbers over it), whose branches generic code
    /// may decide on the real part directly; `false` for intervals and duals over them. A
    /// constant, so that a branch on it costs nothing.
    const POINT: bool;
    /// How many dual-number layers wrap the innermost real type: 0 for `f64` and
    /// [`Interval`], one more for each `Dual`/`DualVec` around it. Straddles are tallied by
    /// it (see [`crate::Tally::straddles_by_nesting`]).
    const NESTING: u8;
    /// Where the (innermost real part of the) value lies relative to `at`. Never counts as an
    /// undecided decision.
    fn side(&self, at: f64) -> Side;
    /// A value enclosing both `self` and `other` componentwise (value and every derivative
    /// part).
    fn hull(&self, other: &Self) -> Self;
}

impl Piecewise for f64 {
    const POINT: bool = true;
    const NESTING: u8 = 0;

    /// `Below` if `x < at`, `At` if `x == at`, `Above` if `x > at`; `Straddles` only when
    /// `x` or `at` is NaN.
    #[inline]
    fn side(&self, at: f64) -> Side {
        if *self < at {
            Side::Below
        } else if *self == at {
            Side::At
        } else if *self > at {
            Side::Above
        } else {
            Side::Straddles
        }
    }

    /// A point cannot enclose two different numbers: returns `self` when the two are equal
    /// (or both NaN) and NaN otherwise. [`piecewise`] never calls it for an `f64` whose side
    /// is decided, i.e. for any non-NaN `f64`.
    #[inline]
    fn hull(&self, other: &f64) -> f64 {
        if *self == *other || (self.is_nan() && other.is_nan()) {
            *self
        } else {
            f64::NAN
        }
    }
}

impl Piecewise for Interval {
    const POINT: bool = false;
    const NESTING: u8 = 0;

    /// `Below` if `hi < at`; `At` if the interval is the point `at`; `Above` if `lo >= at`
    /// (otherwise); `Straddles` if `lo < at <= hi` or `at` is NaN.
    #[inline]
    fn side(&self, at: f64) -> Side {
        if at.is_nan() {
            Side::Straddles
        } else if self.hi() < at {
            Side::Below
        } else if self.lo() == at && self.hi() == at {
            Side::At
        } else if self.lo() >= at {
            Side::Above
        } else {
            Side::Straddles
        }
    }

    #[inline]
    fn hull(&self, other: &Interval) -> Interval {
        Interval::hull(self, other)
    }
}

impl<T: Piecewise + DualNum> Piecewise for Dual<T> {
    const POINT: bool = T::POINT;
    const NESTING: u8 = T::NESTING + 1;

    /// The side of the real part (recursively down to the innermost real part).
    #[inline]
    fn side(&self, at: f64) -> Side {
        self.re.side(at)
    }

    #[inline]
    fn hull(&self, other: &Self) -> Self {
        Dual::new(self.re.hull(&other.re), self.eps.hull(&other.eps))
    }
}

impl<T: Piecewise + DualNum, D: Dim> Piecewise for DualVec<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    const POINT: bool = T::POINT;
    const NESTING: u8 = T::NESTING + 1;

    /// The side of the real part.
    #[inline]
    fn side(&self, at: f64) -> Side {
        self.re.side(at)
    }

    /// Componentwise; an absent derivative (`Derivative(None)`) is zero, so against a present
    /// one each component is hulled with zero.
    #[inline]
    fn hull(&self, other: &Self) -> Self {
        let eps = match (&self.eps.0, &other.eps.0) {
            (None, None) => Derivative::none(),
            (Some(a), None) => Derivative::some(a.map(|x| x.hull(&T::zero()))),
            (None, Some(b)) => Derivative::some(b.map(|y| T::zero().hull(&y))),
            (Some(a), Some(b)) => Derivative::some(a.zip_map(b, |x, y| x.hull(&y))),
        };
        DualVec::new(self.re.hull(&other.re), eps)
    }
}

/// `if x < at { below() } else { at_or_above() }`, sound on boxes: the single branch when
/// [`Piecewise::side`] is decided (`Below`; `At`/`Above`), the [`Piecewise::hull`] of both
/// branches when it `Straddles`.
///
/// # Why the hull is sound
/// Let `f(p) = below(p)` for `p < at` and `f(p) = at_or_above(p)` for `p >= at`, and let
/// `B` be a box whose switch coordinate straddles `at`. Both branches are evaluated on the
/// whole of `B` in interval arithmetic, so `below(B)` encloses `below(p)` and
/// `at_or_above(B)` encloses `at_or_above(p)` for every `p ∈ B`.
/// * **Values.** At each `p ∈ B` the `f64` program returns one branch's value, which is in
///   that branch's enclosure, hence in the hull.
/// * **Derivative parts.** Where `p` is not on the switch, `f` equals one branch near `p`, so
///   its derivatives (all orders, all directions carried by the dual number) are that
///   branch's and lie in its enclosure. On the switch `p = at` the `f64` dual program returns
///   the `at_or_above` derivatives, also in the hull. If `f` is continuous and piecewise
///   smooth, its Clarke generalized gradient at a kink is the convex hull of the one-sided
///   branch gradients; the interval hull is convex and contains both, so it contains the
///   Clarke gradient, and Lebourg's mean-value theorem (`f(b) - f(a) ∈ ∂f(ξ)·(b - a)`) makes
///   mean-value forms built from the hull's derivative parts valid across the kink.
///
/// For a *discontinuous* `f` the values are still enclosed, but derivative-based forms
/// (mean value, Taylor) across the jump are not valid: use them only on boxes where
/// [`Piecewise::side`] is decided.
///
/// When both branches are evaluated on the whole box, a branch that is only meaningful on its
/// own side (e.g. `sqrt(x)` for `x >= 0`) may reach outside its domain; that is counted as a
/// domain event.
#[inline]
pub fn piecewise<D: Piecewise>(
    x: &D,
    at: f64,
    below: impl FnOnce() -> D,
    at_or_above: impl FnOnce() -> D,
) -> D {
    match x.side(at) {
        Side::Below => below(),
        Side::At | Side::Above => at_or_above(),
        Side::Straddles => {
            crate::note_straddle(D::NESTING);
            let b = below();
            let a = at_or_above();
            b.hull(&a)
        }
    }
}

/// Saturation `x.clamp(lo, hi)` (for `lo <= hi`) built on [`piecewise`]: `lo` below `lo`,
/// `x` on `[lo, hi)`, `hi` from `hi` on (constants carry zero derivatives). A box straddling
/// a corner gets the hull, e.g. derivative `[0, 1]`. For `lo > hi` it returns `lo` below `lo`
/// and `hi` elsewhere (no panic, unlike `f64::clamp`).
#[inline]
pub fn clamp_sound<D: Piecewise + Clone + From<f64>>(x: &D, lo: f64, hi: f64) -> D {
    piecewise(
        x,
        lo,
        || D::from(lo),
        || piecewise(x, hi, || x.clone(), || D::from(hi)),
    )
}
