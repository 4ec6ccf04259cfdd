//! The scalar of the gains, and how gains enter an evaluation.
//!
//! The law is generic over the type `G` of its gains: `f64` for flying, or a dual number
//! (`DualSVec64<N>`, one direction per free gain) so that a whole flight carries the exact
//! derivatives of every recorded quantity with respect to the gains. Inside the law, values
//! are evaluated on a scalar `D` that may nest further dual numbers over `G` (the Lie
//! derivatives θ̇_c and q̇_c use `Dual<G>` and `Dual<Dual<G>>`); [`WithGains`] says how a
//! gain of type `G` enters such a `D`.
//!
//! For `G = f64` every `D` works and a gain multiplies as a plain `f64` (`D * f64`): the
//! `f64` instance does exactly the arithmetic it did before the law became generic.

use num_dual::{Dual, DualNum, DualSVec64};
pub use waverider_interval::{Piecewise, Side};

/// A scalar the gains can be: `f64`, or `DualSVec64<N>` for sensitivities.
pub trait GainScalar: DualNum<Primitive = f64> + Copy + Send + Sync + WithGains<Self> {}

impl GainScalar for f64 {}
impl<const N: usize> GainScalar for DualSVec64<N> {}

/// A scalar a law's generic code evaluates on: `f64`, dual numbers over it (exact
/// derivatives), [`waverider_interval::Interval`] and the interval dual numbers
/// (`DualVec<Interval, N>`, [`waverider_interval::IntervalHessian`]: enclosures of values and
/// derivatives over a box). A law that writes its control map or its Lyapunov function once
/// over `D: LawScalar` — branching through [`Piecewise`] (`waverider_interval::piecewise`,
/// `clamp_sound`) — gets its flights, its exact derivatives and its interval proofs from the
/// same code.
pub trait LawScalar: DualNum<Primitive = f64> + Copy + Piecewise {}

impl<D: DualNum<Primitive = f64> + Copy + Piecewise> LawScalar for D {}

/// An evaluation scalar in which gains of type `G` can appear. [`Piecewise`] lets the
/// law's saturations decide their branch on the innermost real part without asking for it
/// (`f64`, dual numbers), and take the hull of the branches on an interval box that
/// straddles a saturation point (`waverider_interval::Interval` and duals over it).
pub trait WithGains<G>: DualNum<Primitive = f64> + Copy + Piecewise {
    /// The gain as a constant of this scalar.
    fn gain(g: G) -> Self;
    /// `self · g`.
    fn mul_gain(self, g: G) -> Self;
}

impl<D: DualNum<Primitive = f64> + Copy + Piecewise> WithGains<f64> for D {
    #[inline(always)]
    fn gain(g: f64) -> D {
        D::from(g)
    }
    #[inline(always)]
    fn mul_gain(self, g: f64) -> D {
        self * g
    }
}

impl<const N: usize> WithGains<DualSVec64<N>> for DualSVec64<N> {
    #[inline]
    fn gain(g: DualSVec64<N>) -> Self {
        g
    }
    #[inline]
    fn mul_gain(self, g: DualSVec64<N>) -> Self {
        self * g
    }
}

impl<T, const N: usize> WithGains<DualSVec64<N>> for Dual<T>
where
    T: WithGains<DualSVec64<N>>,
    Dual<T>: DualNum<Primitive = f64> + Copy + Piecewise,
{
    #[inline]
    fn gain(g: DualSVec64<N>) -> Self {
        Dual::new(T::gain(g), T::zero())
    }
    #[inline]
    fn mul_gain(self, g: DualSVec64<N>) -> Self {
        Dual::new(self.re.mul_gain(g), self.eps.mul_gain(g))
    }
}

/// Every point of `x` is `< t`: for point types the comparison `x.re() < t` itself (a
/// constant branch on [`Piecewise::POINT`], so the `f64` code is exactly what it was), for
/// intervals decided by [`Piecewise::side`] without asking for a point.
#[inline(always)]
pub fn certainly_below<D: Piecewise + DualNum<Primitive = f64>>(x: &D, t: f64) -> bool {
    if D::POINT {
        x.re() < t
    } else {
        x.side(t) == Side::Below
    }
}

/// Every point of `x` is `> t` (for an interval touching `t` at its lower end the upper
/// branch is taken, which is sound because the branches agree at `t`).
#[inline(always)]
pub fn certainly_above<D: Piecewise + DualNum<Primitive = f64>>(x: &D, t: f64) -> bool {
    if D::POINT {
        x.re() > t
    } else {
        x.side(t) == Side::Above
    }
}

/// The saturation branch of the law's `f64` code — `low()` where `r < lo`, `high()` where
/// `r > hi`, `r` itself on `[lo, hi]`. For point types exactly that comparison of the real
/// part; on an interval box the branch every point takes, or, where the box straddles `lo`
/// or `hi`, the hull of the branches it meets (sound for the value and, the saturation
/// being continuous, for every derivative part: see `waverider_interval::piecewise`).
#[inline(always)]
pub fn sat_with<D: Piecewise + DualNum<Primitive = f64> + Copy>(
    r: D,
    lo: f64,
    hi: f64,
    low: impl Fn() -> D,
    high: impl Fn() -> D,
) -> D {
    if D::POINT {
        let x = r.re();
        return if x < lo {
            low()
        } else if x > hi {
            high()
        } else {
            r
        };
    }
    let at_lo = r.side(lo);
    let at_hi = r.side(hi);
    match (at_lo, at_hi) {
        (Side::Below, _) => low(),
        (_, Side::Above) => high(),
        (Side::At | Side::Above, Side::Below | Side::At) => r,
        _ => {
            waverider_interval::note_straddle(D::NESTING);
            let mut v = r;
            if !matches!(at_lo, Side::At | Side::Above) {
                v = v.hull(&low());
            }
            if !matches!(at_hi, Side::Below | Side::At) {
                v = v.hull(&high());
            }
            v
        }
    }
}

/// `|s|`, sound on boxes straddling 0 (the hull of `−s` and `s` there; num-dual's
/// `Dual::abs` asks `is_positive` of the real part, a point decision).
#[inline(always)]
pub fn abs_sound<D: Piecewise + DualNum<Primitive = f64> + Copy>(s: D) -> D {
    if D::POINT {
        return s.abs();
    }
    waverider_interval::piecewise(&s, 0.0, || -s, || s)
}

/// `sat(r, −c, c)` with a gain as the level: branches on the real parts only; at the level
/// the result is the gain itself (its derivative with respect to the gains is kept).
#[inline]
pub fn sat_gain<G: GainScalar, D: WithGains<G>>(r: D, c: G) -> D {
    sat_with(r, -c.re(), c.re(), || D::gain(-c), || D::gain(c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Derivative, Dual64, DualVec};

    #[test]
    fn gains_enter_nested_duals_as_constants_with_their_own_derivatives() {
        // g = 3 with ∂g/∂p = (1, 0); x = 2 + ε (a Lie direction) carries no gain derivative.
        let g: DualSVec64<2> = DualVec::new(
            3.0,
            num_dual::Derivative::derivative_generic(nalgebra::Const::<2>, nalgebra::Const::<1>, 0),
        );
        let x: Dual<DualSVec64<2>> = Dual::new(DualSVec64::from(2.0), DualSVec64::from(1.0));
        let y = x.mul_gain(g); // y = g x: re = 6 (∂/∂p₀ = 2), eps = g·1 = 3 (∂/∂p₀ = 1)
        assert_eq!(y.re.re, 6.0);
        assert_eq!(y.eps.re, 3.0);
        let d = |v: DualSVec64<2>| {
            v.eps
                .unwrap_generic(nalgebra::Const::<2>, nalgebra::Const::<1>)[0]
        };
        assert_eq!(d(y.re), 2.0);
        assert_eq!(d(y.eps), 1.0);
        let c: Dual<DualSVec64<2>> = WithGains::gain(g);
        assert_eq!((c.re.re, c.eps.re), (3.0, 0.0));
    }

    #[test]
    fn saturating_at_a_gain_keeps_the_gain_derivative() {
        let d = |v: DualSVec64<1>| {
            v.eps
                .unwrap_generic(nalgebra::Const::<1>, nalgebra::Const::<1>)[0]
        };
        // Level c = 0.5 with ∂c/∂p = 1; argument r with ∂r/∂p = 7.
        let c: DualSVec64<1> = DualVec::new(0.5, Derivative::some(nalgebra::SVector::from([1.0])));
        let r = |v: f64| -> DualSVec64<1> {
            DualVec::new(v, Derivative::some(nalgebra::SVector::from([7.0])))
        };
        // Above the level: the result is the level, with the level's derivative.
        let s = sat_gain(r(2.0), c);
        assert_eq!((s.re, d(s)), (0.5, 1.0));
        // Below −c: −c and −∂c/∂p.
        let s = sat_gain(r(-2.0), c);
        assert_eq!((s.re, d(s)), (-0.5, -1.0));
        // Inside: the argument passes through with its own derivative.
        let s = sat_gain(r(0.2), c);
        assert_eq!((s.re, d(s)), (0.2, 7.0));
        // f64 gains: the plain saturation.
        // (num-dual's == compares real parts only: compare both parts explicitly.)
        let s = sat_gain(Dual64::new(2.0, 7.0), 0.5);
        assert_eq!((s.re, s.eps), (0.5, 0.0));
        assert_eq!(sat_gain(-2.0, 0.5), -0.5);
        assert_eq!(sat_gain(0.2, 0.5), 0.2);
    }
}
