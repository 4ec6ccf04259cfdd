//! [`IntervalHessian`]: value, gradient and Hessian enclosures over `N` variables in one
//! scalar, the Hessian stored once per pair (its upper triangle).
//!
//! The nested dual number `DualVec<DualVec<Interval, N>, N>` computes the same second-order
//! parts, but carries the Hessian twice (`∂²/∂z_j∂z_k` and `∂²/∂z_k∂z_j`), the gradient twice
//! (in the inner and the outer layer) and every part behind an `Option` of a heap-free but
//! iterator-driven `nalgebra` vector: for `N = 7` it holds 64 intervals and multiplies with
//! 225 interval products, where this type holds `1 + N + N(N+1)/2 = 36` and needs
//! `1 + 2N + 4·N(N+1)/2 = 127`. The rules are the second-order chain and product rules:
//!
//! * product: `(ab)'' = a'' b + a' b'ᵀ + b' a'ᵀ + a b''`;
//! * quotient: `a/b = a · (1/b)`, the product rule with `1/b`'s chain rule;
//! * a function of one argument: `f(x)'' = f'(x) x'' + f''(x) x' x'ᵀ`,
//!
//! each product of parts an outward-rounded interval product, so every part encloses the
//! corresponding derivative at every point of the box the variables range over (where the
//! evaluation takes no branch it cannot decide, see [`crate::track_decisions`]).
//!
//! Point decisions (comparisons, `is_zero`, `is_positive`, `re()`) are those of the value
//! part, as in num-dual's own types, and count as undecided where the value part does not
//! decide them.

use crate::interval::Interval;
use crate::piecewise::{Piecewise, Side};
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::cmp::Ordering;
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// Enclosures of a value, its gradient and its Hessian over `N` variables; `T = N(N+1)/2`
/// (checked when a value is made), the Hessian's upper triangle row by row.
///
/// Which parts may be nonzero is tracked (a constant has neither, a variable a gradient
/// only), so that operations skip the parts known to be exactly zero, as num-dual's absent
/// derivatives do: the result is the same, term for term, as with the zeros multiplied out
/// (an interval product with the point 0 is the point 0, a sum with it the other operand).
#[derive(Clone, Copy, Debug)]
pub struct IntervalHessian<const N: usize, const T: usize> {
    re: Interval,
    grad: [Interval; N],
    hess: [Interval; T],
    /// Some gradient part may be nonzero (`false`: every one is the point 0).
    has_grad: bool,
    /// Some Hessian part may be nonzero (`false`: every one is the point 0).
    has_hess: bool,
}

/// Value, gradient and Hessian over 5 variables.
pub type IntervalHessian5 = IntervalHessian<5, 15>;

/// Value, gradient and Hessian over 7 variables.
pub type IntervalHessian7 = IntervalHessian<7, 28>;

impl<const N: usize, const T: usize> IntervalHessian<N, T> {
    const TRIANGLE: () = assert!(T == N * (N + 1) / 2, "T must be N(N+1)/2");

    /// A value with the given parts: the value, `∂/∂z_j`, and `∂²/∂z_j∂z_k` for `j ≤ k` in
    /// the order `(0,0), (0,1), …, (0,N−1), (1,1), …` (see [`Self::index`]).
    #[inline]
    pub fn new(re: Interval, grad: [Interval; N], hess: [Interval; T]) -> Self {
        Self::with_flags(re, grad, hess, true, true)
    }

    #[inline(always)]
    fn with_flags(
        re: Interval,
        grad: [Interval; N],
        hess: [Interval; T],
        has_grad: bool,
        has_hess: bool,
    ) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::TRIANGLE;
        IntervalHessian {
            re,
            grad,
            hess,
            has_grad,
            has_hess,
        }
    }

    /// A constant: zero gradient and Hessian.
    #[inline]
    pub fn constant(re: Interval) -> Self {
        Self::with_flags(re, [Interval::ZERO; N], [Interval::ZERO; T], false, false)
    }

    /// Variable `j` ranging over `re`: gradient `e_j`, zero Hessian.
    #[inline]
    pub fn variable(re: Interval, j: usize) -> Self {
        let mut v = Self::constant(re);
        v.grad[j] = Interval::ONE;
        v.has_grad = true;
        v
    }

    /// The index of `(j, k)` (either order) in the Hessian's triangle: row `j` starts after
    /// rows `0..j`, which hold `N, N − 1, …, N − j + 1` entries, `j N − j (j − 1)/2` in all.
    #[inline]
    pub fn index(j: usize, k: usize) -> usize {
        let (j, k) = if j <= k { (j, k) } else { (k, j) };
        j * N - j * j.saturating_sub(1) / 2 + (k - j)
    }

    /// The value.
    #[inline]
    pub fn value(&self) -> Interval {
        self.re
    }

    /// `∂/∂z_j` for every `j`.
    #[inline]
    pub fn gradient(&self) -> [Interval; N] {
        self.grad
    }

    /// `∂²/∂z_j∂z_k`.
    #[inline]
    pub fn hessian(&self, j: usize, k: usize) -> Interval {
        self.hess[Self::index(j, k)]
    }

    /// The whole Hessian, both triangles.
    pub fn hessian_matrix(&self) -> [[Interval; N]; N] {
        std::array::from_fn(|j| std::array::from_fn(|k| self.hessian(j, k)))
    }

    /// `op` applied to the value and to every part that may be nonzero (a part known to be
    /// zero stays zero: `op` must map the point 0 to itself, as `x·f`, `x/c` and `−x` do).
    #[inline(always)]
    fn map_parts(&self, op: impl Fn(Interval) -> Interval) -> Self {
        let mut r = *self;
        r.re = op(self.re);
        if self.has_grad {
            for g in r.grad.iter_mut() {
                *g = op(*g);
            }
        }
        if self.has_hess {
            for h in r.hess.iter_mut() {
                *h = op(*h);
            }
        }
        r
    }

    /// Every part times `f`.
    #[inline]
    fn scaled(&self, f: Interval) -> Self {
        self.map_parts(|x| x * f)
    }

    /// `f(self)` from `f0 = f(x)`, `f1 = f'(x)`, `f2 = f''(x)` enclosed over the value part:
    /// gradient `f1 x'`, Hessian `f1 x'' + f2 x' x'ᵀ`.
    #[inline]
    fn chain(&self, f0: Interval, f1: Interval, f2: Interval) -> Self {
        if self.is_constant() {
            return Self::constant(f0);
        }
        let mut grad = self.grad;
        if self.has_grad {
            for g in grad.iter_mut() {
                *g *= f1;
            }
        }
        let mut hess = [Interval::ZERO; T];
        if self.has_grad {
            let mut i = 0;
            for j in 0..N {
                for k in j..N {
                    let outer = (self.grad[j] * self.grad[k]) * f2;
                    hess[i] = if self.has_hess {
                        self.hess[i] * f1 + outer
                    } else {
                        outer
                    };
                    i += 1;
                }
            }
        } else {
            hess = self.hess;
            for h in hess.iter_mut() {
                *h *= f1;
            }
        }
        Self::with_flags(f0, grad, hess, self.has_grad, true)
    }

    /// `a' b'ᵀ + b' a'ᵀ` at `(j, k)`.
    #[inline(always)]
    fn cross(a: &[Interval; N], b: &[Interval; N], j: usize, k: usize) -> Interval {
        a[j] * b[k] + b[j] * a[k]
    }

    /// Whether both the gradient and the Hessian are exactly zero.
    #[inline(always)]
    fn is_constant(&self) -> bool {
        !self.has_grad && !self.has_hess
    }
}

impl<const N: usize, const T: usize> Default for IntervalHessian<N, T> {
    fn default() -> Self {
        Self::constant(Interval::ZERO)
    }
}

/* arithmetic between two values */

impl<const N: usize, const T: usize> IntervalHessian<N, T> {
    /// `self + o`, or `self − o` when `subtract`, part by part, skipping the parts `o` lacks
    /// (`self`'s stay as they are, the sum with the point 0 being exact).
    #[inline(always)]
    fn add_or_sub(self, o: Self, subtract: bool) -> Self {
        let op = |a: Interval, b: Interval| if subtract { a - b } else { a + b };
        let mut r = self;
        r.re = op(self.re, o.re);
        if o.has_grad {
            for j in 0..N {
                r.grad[j] = op(self.grad[j], o.grad[j]);
            }
            r.has_grad = true;
        }
        if o.has_hess {
            for i in 0..T {
                r.hess[i] = op(self.hess[i], o.hess[i]);
            }
            r.has_hess = true;
        }
        r
    }
}

impl<const N: usize, const T: usize> Add for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        self.add_or_sub(o, false)
    }
}

impl<const N: usize, const T: usize> Sub for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self.add_or_sub(o, true)
    }
}

impl<const N: usize, const T: usize> Mul for IntervalHessian<N, T> {
    type Output = Self;
    /// `(ab)' = b' a + a' b`, `(ab)'' = b'' a + a' b'ᵀ + b' a'ᵀ + a'' b`.
    #[inline]
    fn mul(self, o: Self) -> Self {
        if o.is_constant() {
            return self.scaled(o.re);
        }
        if self.is_constant() {
            return o.scaled(self.re);
        }
        let has_grad = self.has_grad || o.has_grad;
        let mut grad = [Interval::ZERO; N];
        if has_grad {
            for (g, (a, b)) in grad.iter_mut().zip(self.grad.iter().zip(&o.grad)) {
                *g = *b * self.re + *a * o.re;
            }
        }
        let both_grad = self.has_grad && o.has_grad;
        let has_hess = self.has_hess || o.has_hess || both_grad;
        let mut hess = [Interval::ZERO; T];
        if has_hess {
            let mut i = 0;
            for j in 0..N {
                for k in j..N {
                    let mut h = if o.has_hess {
                        o.hess[i] * self.re
                    } else {
                        Interval::ZERO
                    };
                    if both_grad {
                        h += Self::cross(&self.grad, &o.grad, j, k);
                    }
                    if self.has_hess {
                        h += self.hess[i] * o.re;
                    }
                    hess[i] = h;
                    i += 1;
                }
            }
        }
        Self::with_flags(self.re * o.re, grad, hess, has_grad, has_hess)
    }
}

impl<const N: usize, const T: usize> Div for IntervalHessian<N, T> {
    type Output = Self;
    /// `a · (1/b)` by the product rule, `1/b` by the chain rule
    /// (`(1/b)' = −b'/b²`, `(1/b)'' = −b''/b² + 2 b' b'ᵀ/b³`), and by a constant `b` every part
    /// times `1/b`. The gradient is then that of num-dual's `DualVec` quotient in the value
    /// part of the nested dual number (`a·inv`, `a' inv + a (−inv²) b'`); the quotient rule
    /// `(a' b − b' a)/b²` would be wider on intervals (`b` appears twice: `b/b²` for
    /// `∂(a/b)/∂a`).
    #[inline]
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Self) -> Self {
        if o.is_constant() {
            return self.scaled(o.re.recip_interval());
        }
        self * DualNum::recip(&o)
    }
}

impl<const N: usize, const T: usize> Rem for IntervalHessian<N, T> {
    type Output = Self;
    /// `a − b·q` with `q` the quotient's integer part held constant: the value is
    /// [`Interval::rem_interval`] and the parts those of `a` (num-dual's convention; no
    /// evaluation of the law uses it).
    #[inline]
    fn rem(mut self, o: Self) -> Self {
        self.re %= o.re;
        self
    }
}

impl<const N: usize, const T: usize> Neg for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map_parts(|x| -x)
    }
}

impl<const N: usize, const T: usize> Neg for &IntervalHessian<N, T> {
    type Output = IntervalHessian<N, T>;
    #[inline]
    fn neg(self) -> IntervalHessian<N, T> {
        -*self
    }
}

macro_rules! by_reference_and_assign {
    ($trt:ident, $mth:ident, $atrt:ident, $amth:ident) => {
        impl<const N: usize, const T: usize> $trt<&IntervalHessian<N, T>>
            for IntervalHessian<N, T>
        {
            type Output = Self;
            #[inline]
            fn $mth(self, o: &Self) -> Self {
                $trt::$mth(self, *o)
            }
        }
        impl<const N: usize, const T: usize> $trt<IntervalHessian<N, T>>
            for &IntervalHessian<N, T>
        {
            type Output = IntervalHessian<N, T>;
            #[inline]
            fn $mth(self, o: IntervalHessian<N, T>) -> IntervalHessian<N, T> {
                $trt::$mth(*self, o)
            }
        }
        impl<const N: usize, const T: usize> $trt<&IntervalHessian<N, T>>
            for &IntervalHessian<N, T>
        {
            type Output = IntervalHessian<N, T>;
            #[inline]
            fn $mth(self, o: &IntervalHessian<N, T>) -> IntervalHessian<N, T> {
                $trt::$mth(*self, *o)
            }
        }
        impl<const N: usize, const T: usize> $atrt for IntervalHessian<N, T> {
            #[inline]
            fn $amth(&mut self, o: Self) {
                *self = $trt::$mth(*self, o);
            }
        }
        impl<const N: usize, const T: usize> $atrt<&IntervalHessian<N, T>>
            for IntervalHessian<N, T>
        {
            #[inline]
            fn $amth(&mut self, o: &Self) {
                *self = $trt::$mth(*self, *o);
            }
        }
    };
}

by_reference_and_assign!(Add, add, AddAssign, add_assign);
by_reference_and_assign!(Sub, sub, SubAssign, sub_assign);
by_reference_and_assign!(Mul, mul, MulAssign, mul_assign);
by_reference_and_assign!(Div, div, DivAssign, div_assign);
by_reference_and_assign!(Rem, rem, RemAssign, rem_assign);

/* arithmetic with an f64 (the point interval [c, c]) */

impl<const N: usize, const T: usize> Add<f64> for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn add(mut self, c: f64) -> Self {
        self.re += c;
        self
    }
}

impl<const N: usize, const T: usize> Sub<f64> for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn sub(mut self, c: f64) -> Self {
        self.re -= c;
        self
    }
}

impl<const N: usize, const T: usize> Mul<f64> for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        self.scaled(Interval::point(c))
    }
}

impl<const N: usize, const T: usize> Div<f64> for IntervalHessian<N, T> {
    type Output = Self;
    /// Every part divided by `[c, c]` (num-dual's convention for a primitive divisor).
    #[inline]
    fn div(self, c: f64) -> Self {
        let c = Interval::point(c);
        self.map_parts(|x| x / c)
    }
}

impl<const N: usize, const T: usize> Rem<f64> for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn rem(mut self, c: f64) -> Self {
        self.re %= c;
        self
    }
}

macro_rules! assign_f64 {
    ($trt:ident, $mth:ident, $atrt:ident, $amth:ident) => {
        impl<const N: usize, const T: usize> $atrt<f64> for IntervalHessian<N, T> {
            #[inline]
            fn $amth(&mut self, c: f64) {
                *self = $trt::$mth(*self, c);
            }
        }
    };
}

assign_f64!(Add, add, AddAssign, add_assign);
assign_f64!(Sub, sub, SubAssign, sub_assign);
assign_f64!(Mul, mul, MulAssign, mul_assign);
assign_f64!(Div, div, DivAssign, div_assign);
assign_f64!(Rem, rem, RemAssign, rem_assign);

/* num-traits */

impl<const N: usize, const T: usize> Zero for IntervalHessian<N, T> {
    #[inline]
    fn zero() -> Self {
        Self::constant(Interval::ZERO)
    }
    /// The value part's decision (num-dual's convention).
    #[inline]
    fn is_zero(&self) -> bool {
        self.re.is_zero()
    }
}

impl<const N: usize, const T: usize> One for IntervalHessian<N, T> {
    #[inline]
    fn one() -> Self {
        Self::constant(Interval::ONE)
    }
    #[inline]
    fn is_one(&self) -> bool {
        self.re.is_one()
    }
}

impl<const N: usize, const T: usize> Num for IntervalHessian<N, T> {
    type FromStrRadixErr = <Interval as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        Interval::from_str_radix(s, radix).map(Self::constant)
    }
}

impl<const N: usize, const T: usize> Signed for IntervalHessian<N, T> {
    /// `self` or `−self` on the value part's sign (num-dual's convention: a point decision,
    /// counted where the value straddles 0; use `abs_sound` in generic code).
    #[inline]
    fn abs(&self) -> Self {
        if self.is_positive() {
            *self
        } else {
            -*self
        }
    }
    #[inline]
    fn abs_sub(&self, other: &Self) -> Self {
        if self.re() > other.re() {
            *self - *other
        } else {
            Self::zero()
        }
    }
    #[inline]
    fn signum(&self) -> Self {
        if self.is_positive() {
            Self::one()
        } else if self.is_zero() {
            Self::zero()
        } else {
            -Self::one()
        }
    }
    #[inline]
    fn is_positive(&self) -> bool {
        self.re.is_positive()
    }
    #[inline]
    fn is_negative(&self) -> bool {
        self.re.is_negative()
    }
}

impl<const N: usize, const T: usize> Inv for IntervalHessian<N, T> {
    type Output = Self;
    #[inline]
    fn inv(self) -> Self {
        DualNum::recip(&self)
    }
}

impl<const N: usize, const T: usize> Sum for IntervalHessian<N, T> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::zero(), |a, b| a + b)
    }
}

impl<'a, const N: usize, const T: usize> Sum<&'a IntervalHessian<N, T>> for IntervalHessian<N, T> {
    fn sum<I: Iterator<Item = &'a Self>>(iter: I) -> Self {
        iter.fold(Self::zero(), |a, b| a + *b)
    }
}

impl<const N: usize, const T: usize> Product for IntervalHessian<N, T> {
    fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::one(), |a, b| a * b)
    }
}

impl<'a, const N: usize, const T: usize> Product<&'a IntervalHessian<N, T>>
    for IntervalHessian<N, T>
{
    fn product<I: Iterator<Item = &'a Self>>(iter: I) -> Self {
        iter.fold(Self::one(), |a, b| a * *b)
    }
}

impl<const N: usize, const T: usize> FromPrimitive for IntervalHessian<N, T> {
    fn from_i64(n: i64) -> Option<Self> {
        Interval::from_i64(n).map(Self::constant)
    }
    fn from_u64(n: u64) -> Option<Self> {
        Interval::from_u64(n).map(Self::constant)
    }
    fn from_f64(n: f64) -> Option<Self> {
        Interval::from_f64(n).map(Self::constant)
    }
}

impl<const N: usize, const T: usize> From<f64> for IntervalHessian<N, T> {
    #[inline]
    fn from(c: f64) -> Self {
        Self::constant(Interval::from(c))
    }
}

impl<const N: usize, const T: usize> PartialEq for IntervalHessian<N, T> {
    /// The value parts' decision (num-dual's convention).
    #[inline]
    fn eq(&self, o: &Self) -> bool {
        self.re == o.re
    }
}

impl<const N: usize, const T: usize> PartialEq<f64> for IntervalHessian<N, T> {
    #[inline]
    fn eq(&self, c: &f64) -> bool {
        self.re == *c
    }
}

impl<const N: usize, const T: usize> PartialOrd for IntervalHessian<N, T> {
    /// The value parts' decision (num-dual's convention).
    #[inline]
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        self.re.partial_cmp(&o.re)
    }
}

impl<const N: usize, const T: usize> PartialOrd<f64> for IntervalHessian<N, T> {
    #[inline]
    fn partial_cmp(&self, c: &f64) -> Option<Ordering> {
        self.re.partial_cmp(c)
    }
}

impl<const N: usize, const T: usize> fmt::Display for IntervalHessian<N, T> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} + ∇{:?} + ∇²{:?}", self.re, self.grad, self.hess)
    }
}

/* num-dual */

impl<const N: usize, const T: usize> DualStruct for IntervalHessian<N, T> {
    type Real = f64;
    type Inner = Interval;
    /// The value part's midpoint, counted as undecided when it is not a point.
    #[inline]
    fn re(&self) -> f64 {
        self.re.re()
    }
    #[inline]
    fn from_inner(inner: &Interval) -> Self {
        Self::constant(*inner)
    }
}

impl<const N: usize, const T: usize> Mappable<Self> for IntervalHessian<N, T> {
    type Output<O> = O;
    #[inline]
    fn map_dual<M: Fn(Self) -> O, O>(self, f: M) -> O {
        f(self)
    }
}

impl<const N: usize, const T: usize> DualNum for IntervalHessian<N, T> {
    type Primitive = f64;
    const NDERIV: usize = 2;
    type InnerDual = Interval;

    #[inline]
    fn from_re(re: Interval) -> Self {
        Self::constant(re)
    }

    #[inline]
    fn scale(self, factor: &Interval) -> Self {
        self.scaled(*factor)
    }

    #[inline]
    fn recip(&self) -> Self {
        let rec = self.re.recip_interval();
        let f1 = -rec * rec;
        let f2 = -f1 * rec * 2.0;
        self.chain(rec, f1, f2)
    }

    #[inline]
    fn powi(&self, n: i32) -> Self {
        match n {
            0 => Self::one(),
            1 => *self,
            2 => *self * *self,
            _ => {
                let x = self.re;
                let pow3 = x.powi(n - 3);
                let f0 = pow3 * x * x * x;
                let f1 = pow3 * x * x * Interval::point(n as f64);
                let f2 = pow3 * x * Interval::point((n as f64) * (n as f64 - 1.0));
                self.chain(f0, f1, f2)
            }
        }
    }

    #[inline]
    fn powf(&self, n: f64) -> Self {
        if n == 0.0 {
            Self::one()
        } else if n == 1.0 {
            *self
        } else if (n - 2.0).abs() < f64::EPSILON {
            *self * *self
        } else {
            let x = self.re;
            let pow3 = x.powf(n - 3.0);
            let f0 = pow3 * x * x * x;
            let f1 = pow3 * x * x * n;
            let f2 = pow3 * x * n * (n - 1.0);
            self.chain(f0, f1, f2)
        }
    }

    #[inline]
    fn sqrt(&self) -> Self {
        let rec = self.re.recip_interval();
        let f0 = self.re.sqrt();
        let f1 = f0 * rec * 0.5;
        let f2 = -f1 * rec * 0.5;
        self.chain(f0, f1, f2)
    }

    #[inline]
    fn cbrt(&self) -> Self {
        let rec = self.re.recip_interval();
        let third = Interval::point(1.0) / Interval::point(3.0);
        let f0 = self.re.cbrt();
        let f1 = f0 * rec * third;
        let f2 = f1 * rec * (third - 1.0);
        self.chain(f0, f1, f2)
    }

    #[inline]
    fn exp(&self) -> Self {
        let f = self.re.exp();
        self.chain(f, f, f)
    }

    #[inline]
    fn exp2(&self) -> Self {
        let ln2 = Interval::point(2.0).ln();
        let f0 = self.re.exp2();
        let f1 = f0 * ln2;
        let f2 = f1 * ln2;
        self.chain(f0, f1, f2)
    }

    #[inline]
    fn exp_m1(&self) -> Self {
        let f0 = self.re.exp_m1();
        let f1 = self.re.exp();
        self.chain(f0, f1, f1)
    }

    #[inline]
    fn ln(&self) -> Self {
        let rec = self.re.recip_interval();
        self.chain(self.re.ln(), rec, -rec * rec)
    }

    #[inline]
    fn log(&self, base: f64) -> Self {
        let rec = self.re.recip_interval();
        let f1 = rec / Interval::point(base).ln();
        self.chain(self.re.log_base(base), f1, -f1 * rec)
    }

    #[inline]
    fn log2(&self) -> Self {
        let rec = self.re.recip_interval();
        let f1 = rec / Interval::point(2.0).ln();
        self.chain(self.re.log2(), f1, -f1 * rec)
    }

    #[inline]
    fn log10(&self) -> Self {
        let rec = self.re.recip_interval();
        let f1 = rec / Interval::point(10.0).ln();
        self.chain(self.re.log10(), f1, -f1 * rec)
    }

    #[inline]
    fn ln_1p(&self) -> Self {
        let rec = (self.re + 1.0).recip_interval();
        self.chain(self.re.ln_1p(), rec, -rec * rec)
    }

    #[inline]
    fn sin(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c, -s)
    }

    #[inline]
    fn cos(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s, -c)
    }

    #[inline]
    fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }

    #[inline]
    fn tan(&self) -> Self {
        let (s, c) = self.sin_cos();
        s / c
    }

    #[inline]
    fn asin(&self) -> Self {
        let x = self.re;
        let rec = (Interval::ONE - x * x).recip_interval();
        let f1 = rec.sqrt();
        self.chain(x.asin(), f1, x * f1 * rec)
    }

    #[inline]
    fn acos(&self) -> Self {
        let x = self.re;
        let rec = (Interval::ONE - x * x).recip_interval();
        let f1 = -rec.sqrt();
        self.chain(x.acos(), f1, x * f1 * rec)
    }

    #[inline]
    fn atan(&self) -> Self {
        let x = self.re;
        let rec = (Interval::ONE + x * x).recip_interval();
        self.chain(x.atan(), rec, -x * rec * rec * 2.0)
    }

    /// The parts of `atan(y/x)` (which are atan2's wherever `x ≠ 0`; a divisor straddling 0
    /// gives unbounded parts), the value [`Interval::atan2`] (num-dual's convention).
    #[inline]
    fn atan2(&self, other: Self) -> Self {
        let mut r = (*self / other).atan();
        r.re = self.re.atan2(other.re);
        r
    }

    #[inline]
    fn sinh(&self) -> Self {
        let s = self.re.sinh();
        let c = self.re.cosh();
        self.chain(s, c, s)
    }

    #[inline]
    fn cosh(&self) -> Self {
        let s = self.re.sinh();
        let c = self.re.cosh();
        self.chain(c, s, c)
    }

    #[inline]
    fn tanh(&self) -> Self {
        self.sinh() / self.cosh()
    }

    #[inline]
    fn asinh(&self) -> Self {
        let x = self.re;
        let rec = (Interval::ONE + x * x).recip_interval();
        let f1 = rec.sqrt();
        self.chain(x.asinh(), f1, -x * f1 * rec)
    }

    #[inline]
    fn acosh(&self) -> Self {
        let x = self.re;
        let rec = (x * x - 1.0).recip_interval();
        let f1 = rec.sqrt();
        self.chain(x.acosh(), f1, -x * f1 * rec)
    }

    #[inline]
    fn atanh(&self) -> Self {
        let x = self.re;
        let rec = (Interval::ONE - x * x).recip_interval();
        self.chain(x.atanh(), rec, x * rec * rec * 2.0)
    }

    /// `sin(x)/x` (num-dual's form away from 0; a box containing 0 gives unbounded parts).
    #[inline]
    fn sph_j0(&self) -> Self {
        self.sin() / *self
    }

    /// `(sin x − x cos x)/x²`.
    #[inline]
    fn sph_j1(&self) -> Self {
        let (s, c) = self.sin_cos();
        (s - *self * c) / (*self * *self)
    }

    /// `(3 (sin x − x cos x) − x² sin x)/x³`.
    #[inline]
    fn sph_j2(&self) -> Self {
        let (s, c) = self.sin_cos();
        let s2 = *self * *self;
        ((s - *self * c) * 3.0 - s2 * s) / (s2 * *self)
    }
}

impl<const N: usize, const T: usize> Piecewise for IntervalHessian<N, T> {
    const POINT: bool = false;
    /// Two derivative layers, like the nested `DualVec<DualVec<Interval, N>, N>`.
    const NESTING: u8 = 2;

    #[inline]
    fn side(&self, at: f64) -> Side {
        self.re.side(at)
    }

    #[inline]
    fn hull(&self, other: &Self) -> Self {
        Self::with_flags(
            self.re.hull(&other.re),
            std::array::from_fn(|j| self.grad[j].hull(&other.grad[j])),
            std::array::from_fn(|i| self.hess[i].hull(&other.hess[i])),
            self.has_grad || other.has_grad,
            self.has_hess || other.has_hess,
        )
    }
}
