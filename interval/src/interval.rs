//! The interval type, its set operations and its outward-rounded arithmetic.

use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// A closed interval `[lo, hi]` of real numbers with `f64` end points, `lo <= hi`, neither NaN.
///
/// End points may be infinite (`ENTIRE = [-inf, inf]`; `[x, inf]` after an overflow). Every
/// operation returns an interval that contains the exact real result for every choice of points
/// in the operands (and the `f64` result of the same operation on those points, see the crate
/// documentation). The fields are private so that the invariant holds; read them with
/// [`lo`](Self::lo) and [`hi`](Self::hi).
#[derive(Clone, Copy, Debug)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

/// Why [`Interval::try_new`] refused its end points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntervalError {
    /// An end point was NaN.
    NaN,
    /// `lo > hi`.
    Reversed {
        /// The lower end point given.
        lo: f64,
        /// The upper end point given.
        hi: f64,
    },
}

impl fmt::Display for IntervalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IntervalError::NaN => write!(f, "interval end point is NaN"),
            IntervalError::Reversed { lo, hi } => {
                write!(f, "interval lower end {lo} is above the upper end {hi}")
            }
        }
    }
}

impl std::error::Error for IntervalError {}

/// The largest lower bound of `x` one step below: `x.next_down()` (NaN stays NaN).
#[inline]
pub(crate) fn dn(x: f64) -> f64 {
    x.next_down()
}

/// `x.next_up()` (NaN stays NaN).
#[inline]
pub(crate) fn up(x: f64) -> f64 {
    x.next_up()
}

/// One step away from zero's side given: `next_down(x)` when `down`, else `next_up(x)`, for a
/// finite nonzero `x` (the caller checks), by one step of the bit pattern: towards larger
/// magnitude on the outward side, smaller on the inward (`f64::MAX` steps up to infinity,
/// the smallest subnormal down to zero, as `next_up`/`next_down` do).
#[inline(always)]
pub(crate) fn step_outward(x: f64, down: bool) -> f64 {
    let b = x.to_bits();
    // Moving down a positive or up a negative number shrinks its magnitude.
    f64::from_bits(if (x > 0.0) == down { b - 1 } else { b + 1 })
}

/// `n` steps of `next_down`.
#[inline]
pub(crate) fn dn_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = x.next_down();
    }
    x
}

/// `n` steps of `next_up`.
#[inline]
pub(crate) fn up_n(mut x: f64, n: u32) -> f64 {
    for _ in 0..n {
        x = x.next_up();
    }
    x
}

/// Lower bound of an exact sum from its rounded value: a zero sum is exact.
#[inline]
fn dn_sum(s: f64) -> f64 {
    if s == 0.0 {
        0.0
    } else {
        dn(s)
    }
}

/// Upper bound of an exact sum from its rounded value: a zero sum is exact.
#[inline]
fn up_sum(s: f64) -> f64 {
    if s == 0.0 {
        0.0
    } else {
        up(s)
    }
}

/// Outward bounds of the exact values of four rounded products/quotients `(value,
/// inexact_zero)`, NaN values ignored. A nonzero value is moved one step outward. A zero
/// value is exact unless flagged inexact (underflow), in which case its sign bit gives the
/// side of the exact value: a `-0.0` underflow forces the lower bound below 0, a `+0.0` one
/// the upper bound above 0.
#[inline]
fn bounds_of(ps: [(f64, bool); 4]) -> Interval {
    let mut lo = f64::NAN;
    let mut hi = f64::NAN;
    for &(v, _) in &ps {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let lo = if lo == 0.0 {
        if ps
            .iter()
            .any(|&(v, inexact)| inexact && v.is_sign_negative())
        {
            dn(0.0)
        } else {
            0.0
        }
    } else {
        dn(lo)
    };
    let hi = if hi == 0.0 {
        if ps
            .iter()
            .any(|&(v, inexact)| inexact && v.is_sign_positive())
        {
            up(0.0)
        } else {
            0.0
        }
    } else {
        up(hi)
    };
    Interval::from_bounds(lo, hi)
}

impl Interval {
    /// The whole real line `[-inf, inf]`: the enclosure that says nothing.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[0, 0]`.
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };

    /// `[1, 1]`.
    pub const ONE: Interval = Interval { lo: 1.0, hi: 1.0 };

    /// The degenerate interval `[x, x]`. A NaN `x` gives [`ENTIRE`](Self::ENTIRE) (NaN carries no
    /// information; `ENTIRE` claims none), so that this never fails on user data.
    #[inline]
    pub const fn point(x: f64) -> Interval {
        if x.is_nan() {
            Interval::ENTIRE
        } else {
            Interval { lo: x, hi: x }
        }
    }

    /// `[lo, hi]`, or an error if an end point is NaN or `lo > hi`.
    pub fn try_new(lo: f64, hi: f64) -> Result<Interval, IntervalError> {
        if lo.is_nan() || hi.is_nan() {
            Err(IntervalError::NaN)
        } else if lo > hi {
            Err(IntervalError::Reversed { lo, hi })
        } else {
            Ok(Interval { lo, hi })
        }
    }

    /// Internal constructor from computed bounds: a NaN lower bound becomes `-inf`, a NaN upper
    /// bound `inf` (no information is the sound reading of an undefined bound), and a reversed
    /// pair (which the arithmetic never produces) becomes its hull instead of a panic.
    #[inline]
    pub(crate) fn from_bounds(lo: f64, hi: f64) -> Interval {
        let lo = if lo.is_nan() { f64::NEG_INFINITY } else { lo };
        let hi = if hi.is_nan() { f64::INFINITY } else { hi };
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval { lo: hi, hi: lo }
        }
    }

    /// `[dn(lo), up(hi)]`: the bounds of a correctly rounded operation widened by one step.
    #[inline]
    pub(crate) fn rounded(lo: f64, hi: f64) -> Interval {
        Interval::from_bounds(dn(lo), up(hi))
    }

    /// Lower end point.
    #[inline]
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// Upper end point.
    #[inline]
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// A point of the interval near its centre: `0` for `ENTIRE`, `±f64::MAX` for half-infinite
    /// intervals, the end point itself for a point. Always inside the interval. Does not count
    /// as a decision (unlike `DualStruct::re`, which returns this value).
    pub fn mid(&self) -> f64 {
        let (lo, hi) = (self.lo, self.hi);
        if lo == hi {
            return lo;
        }
        match (lo == f64::NEG_INFINITY, hi == f64::INFINITY) {
            (true, true) => 0.0,
            (true, false) => f64::MIN,
            (false, true) => f64::MAX,
            (false, false) => {
                let m = (lo + hi) * 0.5;
                let m = if m.is_finite() {
                    m
                } else {
                    lo * 0.5 + hi * 0.5
                };
                m.clamp(lo, hi)
            }
        }
    }

    /// `hi - lo` rounded up (`inf` for unbounded intervals, `0` for points).
    pub fn width(&self) -> f64 {
        if self.lo == self.hi {
            0.0
        } else {
            up(self.hi - self.lo)
        }
    }

    /// An upper bound `r` such that `[mid - r, mid + r]` contains the interval.
    pub fn radius(&self) -> f64 {
        let m = self.mid();
        if self.lo == self.hi {
            0.0
        } else {
            up((m - self.lo).max(self.hi - m))
        }
    }

    /// `lo <= x <= hi` (false for NaN).
    #[inline]
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether `other` is a subset of `self`.
    #[inline]
    pub fn contains_interval(&self, other: &Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// `lo == hi`.
    #[inline]
    pub fn is_point(&self) -> bool {
        self.lo == self.hi
    }

    /// Whether both end points are finite.
    #[inline]
    pub fn is_bounded(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// Same end points (structural equality; `==` on intervals is "certainly equal" and counts
    /// undecided comparisons, see the crate documentation).
    #[inline]
    pub fn identical(&self, other: &Interval) -> bool {
        self.lo == other.lo && self.hi == other.hi
    }

    /// The smallest interval containing both.
    #[inline]
    pub fn hull(&self, other: &Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The common part, `None` if disjoint.
    #[inline]
    pub fn intersect(&self, other: &Interval) -> Option<Interval> {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// `([lo, mid], [mid, hi])`; a point gives two copies of itself.
    pub fn bisect(&self) -> (Interval, Interval) {
        let m = self.mid();
        (
            Interval { lo: self.lo, hi: m },
            Interval { lo: m, hi: self.hi },
        )
    }

    /// `max |x|` over the interval.
    #[inline]
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// `min |x|` over the interval (0 if it contains 0).
    #[inline]
    pub fn mig(&self) -> f64 {
        if self.lo <= 0.0 && 0.0 <= self.hi {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        }
    }

    /// Whether `0` is in the interval.
    #[inline]
    pub fn contains_zero(&self) -> bool {
        self.lo <= 0.0 && 0.0 <= self.hi
    }

    /// `[x, x]` for x = 0.
    #[inline]
    fn is_point_zero(&self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }

    /// Pointwise maximum `{max(x, y)}`: `[max(lo), max(hi)]`. A function, not a decision.
    #[inline]
    pub fn max(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.max(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// Pointwise minimum `{min(x, y)}`: `[min(lo), min(hi)]`. A function, not a decision.
    #[inline]
    pub fn min(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    /// `x + y`, outward rounded; exact when one operand is the point 0. A bound that comes
    /// out as 0 is kept: an `f64` sum that rounds to zero is exact (sums in the subnormal
    /// range are exact).
    #[inline]
    pub fn add_interval(self, o: Interval) -> Interval {
        if o.is_point_zero() {
            self
        } else if self.is_point_zero() {
            o
        } else {
            Interval::outward(self.lo + o.lo, self.hi + o.hi)
        }
    }

    /// The enclosure of an exact result from its rounded ends `lo <= hi`: each end one step
    /// outward, a zero end kept ([`dn_sum`], [`up_sum`]: exact for a sum or difference; the
    /// product, whose zero ends need more care, calls this with nonzero ends only), NaN ends
    /// infinite. Finite nonzero ends take the bit step ([`step_outward`]: the bits of
    /// `next_down`/`next_up`, without their NaN, infinity and zero cases and without
    /// reordering, `lo <= hi` holding already, rounding being monotone).
    #[inline(always)]
    fn outward(lo: f64, hi: f64) -> Interval {
        if lo.is_finite() && hi.is_finite() && lo != 0.0 && hi != 0.0 {
            Interval {
                lo: step_outward(lo, true),
                hi: step_outward(hi, false),
            }
        } else {
            Interval::from_bounds(dn_sum(lo), up_sum(hi))
        }
    }

    /// `x - y`, outward rounded; exact when `y` is the point 0 (and `-y` when `x` is); zero
    /// bounds are exact as for [`add_interval`](Self::add_interval).
    #[inline]
    pub fn sub_interval(self, o: Interval) -> Interval {
        if o.is_point_zero() {
            self
        } else if self.is_point_zero() {
            -o
        } else {
            Interval::outward(self.lo - o.hi, self.hi - o.lo)
        }
    }

    /// `x * y` from the minimum and maximum of the four end-point products, outward rounded.
    /// Exact when one operand is the point 0 (result `[0, 0]`, also against unbounded
    /// intervals: `0 * x = 0` for every real `x`) or the point ±1. A bound that is a zero
    /// product of a zero factor is exact (so `[0, 1] * [0, 1] = [0, 1+]`); a zero from
    /// underflow is moved outward only on the side its sign says the exact product is on.
    #[inline(always)]
    pub fn mul_interval(self, o: Interval) -> Interval {
        if self.is_point_zero() || o.is_point_zero() {
            return Interval::ZERO;
        }
        let (o_point, self_point) = (o.lo == o.hi, self.lo == self.hi);
        if o_point {
            if o.lo == 1.0 {
                return self;
            }
            if o.lo == -1.0 {
                return -self;
            }
        }
        if self_point {
            if self.lo == 1.0 {
                return o;
            }
            if self.lo == -1.0 {
                return -o;
            }
            if let Some(r) = o.times_point(self.lo) {
                return r;
            }
        }
        if o_point {
            if let Some(r) = self.times_point(o.lo) {
                return r;
            }
        }
        // A product 0 * inf is NaN and ignored by min/max: the same bound is reached by the
        // product of that 0 with the other (finite or same-signed) end point.
        let (a, b, c, d) = (
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        );
        let lo = a.min(b).min(c.min(d));
        let hi = a.max(b).max(c.max(d));
        if lo != 0.0 && hi != 0.0 {
            // The common case: no zero bound, so no underflow to tell from an exact zero
            // (NaN bounds, from all four products NaN, become infinite).
            return Interval::outward(lo, hi);
        }
        self.mul_with_a_zero_bound(o)
    }

    /// `self · [c, c]` by two end-point products where the operands are finite and the
    /// products nonzero: the four products of [`Self::mul_interval`] are then two pairs, and
    /// rounding being monotone, `lo·c` and `hi·c` (in the order of c's sign) are their
    /// minimum and maximum, so the result has the same bits. `None` (the general path)
    /// otherwise.
    #[inline(always)]
    fn times_point(self, c: f64) -> Option<Interval> {
        if !(c.is_finite() && self.lo.is_finite() && self.hi.is_finite()) {
            return None;
        }
        let (lo, hi) = if c > 0.0 {
            (self.lo * c, self.hi * c)
        } else {
            (self.hi * c, self.lo * c)
        };
        (lo != 0.0 && hi != 0.0).then(|| Interval::outward(lo, hi))
    }

    /// [`Self::mul_interval`] where the minimum or the maximum of the end-point products is
    /// zero: an exact zero (a zero factor) or an underflow.
    #[cold]
    #[inline(never)]
    fn mul_with_a_zero_bound(self, o: Interval) -> Interval {
        let p = |a: f64, b: f64| {
            let v = a * b;
            // Inexact zero: underflow of a product of two nonzero factors.
            (v, v == 0.0 && a != 0.0 && b != 0.0)
        };
        bounds_of([
            p(self.lo, o.lo),
            p(self.lo, o.hi),
            p(self.hi, o.lo),
            p(self.hi, o.hi),
        ])
    }

    /// `x / y` from the four end-point quotients, outward rounded. A divisor that contains 0
    /// (at an end point or inside) gives [`ENTIRE`](Self::ENTIRE): sound, but it forgets that
    /// e.g. `1 / [0, 1] = [1, inf]`. Exact for `y = [1, 1]` and for `x = [0, 0]`; zero bounds
    /// as for [`mul_interval`](Self::mul_interval).
    #[inline]
    pub fn div_interval(self, o: Interval) -> Interval {
        if o.contains_zero() {
            return Interval::ENTIRE;
        }
        if self.is_point_zero() {
            return Interval::ZERO;
        }
        if o.lo == 1.0 && o.hi == 1.0 {
            return self;
        }
        let q = |a: f64, b: f64| {
            let v = a / b;
            // Inexact zero: underflow of a nonzero numerator over a finite divisor (over an
            // infinite end point, 0 is the exact limit and a valid bound).
            (v, v == 0.0 && a != 0.0 && b.is_finite())
        };
        bounds_of([
            q(self.lo, o.lo),
            q(self.lo, o.hi),
            q(self.hi, o.lo),
            q(self.hi, o.hi),
        ])
    }

    /// `1 / x`: `[1/hi, 1/lo]` outward rounded, `ENTIRE` if `x` contains 0.
    #[inline]
    pub fn recip_interval(self) -> Interval {
        if self.contains_zero() {
            return Interval::ENTIRE;
        }
        if self.lo == self.hi && (self.lo == 1.0 || self.lo == -1.0) {
            return self;
        }
        Interval::rounded(1.0 / self.hi, 1.0 / self.lo)
    }

    /// `x * x` (tighter than `x * x` for intervals that straddle 0: `[0, mag²]`).
    #[inline]
    pub fn sqr(self) -> Interval {
        let m = self.mig();
        let n = self.mag();
        if m == 0.0 && n == 0.0 {
            return Interval::ZERO;
        }
        Interval::from_bounds(dn(m * m).max(0.0), up(n * n))
    }

    /// An enclosure of `{fmod(x, y)}` (Rust's `%`): the result has the sign of `x` and
    /// `|r| <= min(|x|, |y|)`. Loose but sound; `%` is not used by the model.
    pub fn rem_interval(self, o: Interval) -> Interval {
        let m = o.mag();
        Interval::from_bounds(self.lo.max(-m).min(0.0), self.hi.min(m).max(0.0))
    }
}

impl fmt::Display for Interval {
    /// `[lo, hi]` with the shortest round-trip representation of each end point (as `f64`'s
    /// `Debug`, which switches to exponent notation for very large and small magnitudes); a
    /// requested precision is applied to both end points by ordinary rounding (display only).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match f.precision() {
            Some(p) => write!(f, "[{:.*}, {:.*}]", p, self.lo, p, self.hi),
            None => write!(f, "[{:?}, {:?}]", self.lo, self.hi),
        }
    }
}

impl Neg for Interval {
    type Output = Interval;
    /// Exact: `[-hi, -lo]`.
    #[inline]
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Neg for &Interval {
    type Output = Interval;
    #[inline]
    fn neg(self) -> Interval {
        -*self
    }
}

macro_rules! binop {
    ($trt:ident, $mth:ident, $imp:ident, $atrt:ident, $amth:ident) => {
        impl $trt<Interval> for Interval {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: Interval) -> Interval {
                self.$imp(o)
            }
        }
        impl $trt<&Interval> for Interval {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: &Interval) -> Interval {
                self.$imp(*o)
            }
        }
        impl $trt<Interval> for &Interval {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: Interval) -> Interval {
                (*self).$imp(o)
            }
        }
        impl $trt<&Interval> for &Interval {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: &Interval) -> Interval {
                (*self).$imp(*o)
            }
        }
        /// The `f64` operand is the point interval `[c, c]` (NaN: `ENTIRE`).
        impl $trt<f64> for Interval {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: f64) -> Interval {
                self.$imp(Interval::point(o))
            }
        }
        impl $trt<f64> for &Interval {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: f64) -> Interval {
                (*self).$imp(Interval::point(o))
            }
        }
        /// The `f64` operand is the point interval `[c, c]` (NaN: `ENTIRE`).
        impl $trt<Interval> for f64 {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: Interval) -> Interval {
                Interval::point(self).$imp(o)
            }
        }
        impl $trt<&Interval> for f64 {
            type Output = Interval;
            #[inline]
            fn $mth(self, o: &Interval) -> Interval {
                Interval::point(self).$imp(*o)
            }
        }
        impl $atrt<Interval> for Interval {
            #[inline]
            fn $amth(&mut self, o: Interval) {
                *self = self.$imp(o);
            }
        }
        impl $atrt<&Interval> for Interval {
            #[inline]
            fn $amth(&mut self, o: &Interval) {
                *self = self.$imp(*o);
            }
        }
        impl $atrt<f64> for Interval {
            #[inline]
            fn $amth(&mut self, o: f64) {
                *self = self.$imp(Interval::point(o));
            }
        }
    };
}

binop!(Add, add, add_interval, AddAssign, add_assign);
binop!(Sub, sub, sub_interval, SubAssign, sub_assign);
binop!(Mul, mul, mul_interval, MulAssign, mul_assign);
binop!(Div, div, div_interval, DivAssign, div_assign);
binop!(Rem, rem, rem_interval, RemAssign, rem_assign);

impl Sum for Interval {
    fn sum<I: Iterator<Item = Interval>>(iter: I) -> Interval {
        iter.fold(Interval::ZERO, |a, b| a + b)
    }
}

impl<'a> Sum<&'a Interval> for Interval {
    fn sum<I: Iterator<Item = &'a Interval>>(iter: I) -> Interval {
        iter.fold(Interval::ZERO, |a, b| a + b)
    }
}

impl Product for Interval {
    fn product<I: Iterator<Item = Interval>>(iter: I) -> Interval {
        iter.fold(Interval::ONE, |a, b| a * b)
    }
}

impl<'a> Product<&'a Interval> for Interval {
    fn product<I: Iterator<Item = &'a Interval>>(iter: I) -> Interval {
        iter.fold(Interval::ONE, |a, b| a * b)
    }
}

impl From<f64> for Interval {
    /// [`Interval::point`].
    #[inline]
    fn from(x: f64) -> Interval {
        Interval::point(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bit step of the product's fast path is `next_down`/`next_up` on every finite
    /// nonzero value, including the ends of the range (the largest finite values step to
    /// infinity, the smallest subnormals to zero).
    #[test]
    fn the_bit_step_is_next_down_and_next_up() {
        let mut values = vec![
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 8.0,
            f64::from_bits(1),
            1.0,
            0.1,
            3.0e300,
            1.0e-310,
        ];
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..10_000 {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let x = f64::from_bits(rng);
            if x.is_finite() && x != 0.0 {
                values.push(x.abs());
            }
        }
        for v in values {
            for x in [v, -v] {
                assert_eq!(
                    step_outward(x, true).to_bits(),
                    x.next_down().to_bits(),
                    "{x:e}"
                );
                assert_eq!(
                    step_outward(x, false).to_bits(),
                    x.next_up().to_bits(),
                    "{x:e}"
                );
            }
        }
    }

    /// The product's definition, written out without its fast paths: the minimum and the
    /// maximum of the four end-point products (NaN ignored), one step outward, zero bounds
    /// and the points 0 and ±1 as documented on [`Interval::mul_interval`].
    fn four_products(x: Interval, y: Interval) -> Interval {
        if x.is_point_zero() || y.is_point_zero() {
            return Interval::ZERO;
        }
        for (p, q) in [(y, x), (x, y)] {
            if p.lo == p.hi && p.lo == 1.0 {
                return q;
            }
            if p.lo == p.hi && p.lo == -1.0 {
                return -q;
            }
        }
        let (a, b, c, d) = (x.lo * y.lo, x.lo * y.hi, x.hi * y.lo, x.hi * y.hi);
        let lo = a.min(b).min(c.min(d));
        let hi = a.max(b).max(c.max(d));
        if lo != 0.0 && hi != 0.0 {
            return Interval::from_bounds(lo.next_down(), hi.next_up());
        }
        x.mul_with_a_zero_bound(y)
    }

    /// The sum (or difference) by its definition: exact against the point 0, otherwise the
    /// rounded ends one step outward unless zero.
    fn end_sums(x: Interval, y: Interval, subtract: bool) -> Interval {
        if y.is_point_zero() {
            return x;
        }
        if x.is_point_zero() {
            return if subtract { -y } else { y };
        }
        let (lo, hi) = if subtract {
            (x.lo - y.hi, x.hi - y.lo)
        } else {
            (x.lo + y.lo, x.hi + y.hi)
        };
        let dn = |s: f64| if s == 0.0 { 0.0 } else { s.next_down() };
        let up = |s: f64| if s == 0.0 { 0.0 } else { s.next_up() };
        Interval::from_bounds(dn(lo), up(hi))
    }

    /// The fast paths (a point operand, finite nonzero bounds) give the same bits as the four
    /// products, over points, sign-definite and straddling intervals, infinite and tiny ends.
    #[test]
    fn the_product_is_the_four_products_to_the_bit() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng
        };
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::from_bits(1),
            1e-200,
            -3.5,
            2.0,
        ];
        let value = |r: u64, bits: u64| match r % 4 {
            0 => special[(r >> 8) as usize % special.len()],
            1 => f64::from_bits(bits).clamp(-1e300, 1e300),
            _ => ((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 20.0,
        };
        let mut cases = 0;
        for _ in 0..200_000 {
            let v: [f64; 4] = std::array::from_fn(|_| value(next(), next()));
            if v.iter().any(|x| x.is_nan()) {
                continue;
            }
            let x = Interval::from_bounds(v[0].min(v[1]), v[0].max(v[1]));
            // Half the second operands are points.
            let y = if next() % 2 == 0 {
                Interval::point(v[2])
            } else {
                Interval::from_bounds(v[2].min(v[3]), v[2].max(v[3]))
            };
            for (p, q) in [(x, y), (y, x)] {
                let same = |a: Interval, b: Interval| {
                    a.lo.to_bits() == b.lo.to_bits() && a.hi.to_bits() == b.hi.to_bits()
                };
                let (fast, slow) = (p.mul_interval(q), four_products(p, q));
                assert!(same(fast, slow), "{p:?} * {q:?}: {fast:?} against {slow:?}");
                // The sum and the difference against theirs: [dn_sum, up_sum] of the ends.
                let (fast, slow) = (p.add_interval(q), end_sums(p, q, false));
                assert!(same(fast, slow), "{p:?} + {q:?}: {fast:?} against {slow:?}");
                let (fast, slow) = (p.sub_interval(q), end_sums(p, q, true));
                assert!(same(fast, slow), "{p:?} - {q:?}: {fast:?} against {slow:?}");
                cases += 1;
            }
        }
        assert!(cases > 300_000, "{cases}");
    }
}
