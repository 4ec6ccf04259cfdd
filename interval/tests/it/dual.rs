//! `Interval` inside num-dual's types: compile-time checks, derivative enclosures, the
//! mean-value form, decision tracking of num-dual's branching methods, and `piecewise`.
//!
//! Expected values are either closed forms (stated at each test, evaluated in f64 at a point
//! inside the box, where containment is what is asserted) or the same generic code run on
//! num-dual's f64 types.

use nalgebra::{Const, SVector, U1};
use num_dual::{Derivative, Dual, Dual64, DualNum, DualNumCopy, DualSVec, DualStruct, DualVec};
use num_traits::{Signed, Zero};
use waverider_interval::{
    clamp_sound, joined_smoothly, piecewise, reset_undecided, track, track_decisions,
    undecided_count, Interval, Piecewise, Side,
};

fn iv(lo: f64, hi: f64) -> Interval {
    Interval::try_new(lo, hi).unwrap()
}

fn is_dual_num_copy<D: DualNumCopy + DualNum<Primitive = f64>>() {}

#[test]
fn the_num_dual_types_over_interval_are_dual_numbers() {
    // Compile-time: these instantiate num-dual's blanket impls with Interval as the scalar.
    is_dual_num_copy::<Interval>();
    is_dual_num_copy::<Dual<Interval>>();
    is_dual_num_copy::<Dual<Dual<Interval>>>();
    is_dual_num_copy::<DualSVec<Interval, 5>>();
    is_dual_num_copy::<DualVec<Interval, Const<5>>>();
}

/// The model's kind of expression, generic like the model code.
fn model_like<D: DualNum<Primitive = f64> + Copy>(x: D) -> D {
    let (s, c) = x.sin_cos();
    s * x.exp() + c.powi(2) * (x * x + 1.0).recip() + (x * x + 2.0).sqrt()
}

#[test]
fn dual_interval_encloses_dual64_at_points_of_the_box() {
    let b = iv(0.3, 0.4);
    let (y, n) = track_decisions(|| model_like(Dual::new(b, Interval::ONE)));
    assert_eq!(n, 0);
    for k in 0..=20 {
        let x = 0.3 + 0.005 * k as f64;
        let f = model_like(Dual64::new(x, 1.0));
        assert!(y.re.contains(f.re), "{} not in {}", f.re, y.re);
        assert!(y.eps.contains(f.eps), "{} not in {}", f.eps, y.eps);
    }
}

#[test]
fn nested_dual_interval_encloses_second_derivatives() {
    // d²/dx² of model_like from Dual<Dual<f64>> at points; the interval version on the box.
    let b = iv(-0.2, 0.1);
    let x = Dual::new(
        Dual::new(b, Interval::ONE),
        Dual::new(Interval::ONE, Interval::ZERO),
    );
    let (y, n) = track_decisions(|| model_like(x));
    assert_eq!(n, 0);
    for k in 0..=30 {
        let p = -0.2 + 0.01 * k as f64;
        let xp = Dual::new(Dual64::new(p, 1.0), Dual64::new(1.0, 0.0));
        let f = model_like(xp);
        assert!(y.re.re.contains(f.re.re));
        assert!(y.re.eps.contains(f.re.eps));
        assert!(y.eps.re.contains(f.eps.re));
        assert!(
            y.eps.eps.contains(f.eps.eps),
            "f'' {} not in {}",
            f.eps.eps,
            y.eps.eps
        );
    }
}

fn five<D: DualNum<Primitive = f64> + Copy>(v: [D; 5]) -> D {
    let [a, b, c, d, e] = v;
    (a * b).sin() + c.exp() * d.recip() - e.powi(3) + (a * a + e * e + 1.0).sqrt()
}

#[test]
fn dual_vec_interval_encloses_gradients() {
    let boxes = [
        iv(0.1, 0.2),
        iv(-1.0, -0.9),
        iv(0.0, 0.05),
        iv(2.0, 2.1),
        iv(-0.3, 0.3),
    ];
    let xs: [DualSVec<Interval, 5>; 5] = std::array::from_fn(|i| {
        DualVec::new(boxes[i], Derivative::derivative_generic(Const::<5>, U1, i))
    });
    let (y, n) = track_decisions(|| five(xs));
    assert_eq!(n, 0);
    let g = y.eps.unwrap_generic(Const::<5>, U1);
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        let p: [f64; 5] = std::array::from_fn(|i| boxes[i].lo() + t * boxes[i].width() * 0.999);
        let ps: [DualSVec<f64, 5>; 5] = std::array::from_fn(|i| {
            DualVec::new(p[i], Derivative::derivative_generic(Const::<5>, U1, i))
        });
        let f = five(ps);
        assert!(y.re.contains(f.re));
        let gf = f.eps.unwrap_generic(Const::<5>, U1);
        for i in 0..5 {
            assert!(g[i].contains(gf[i]), "d/dx{i}: {} not in {}", gf[i], g[i]);
        }
    }
    // A DualVec constant (Derivative None) works too and stays exact zero derivative.
    let c: DualSVec<Interval, 5> = DualVec::from_re(iv(1.0, 2.0));
    let z = c.exp() * 2.0;
    assert!(z.eps.0.is_none());
}

#[test]
fn the_methods_named_in_the_brief_compute_on_dual_interval() {
    // sin_cos, exp, recip, powi(2), sqrt at x in [0.5, 0.6], derivative seed 1. Closed forms of
    // the derivatives: cos, -sin, exp, -1/x², 2x, 1/(2√x), checked at x = 0.55.
    let x = Dual::new(iv(0.5, 0.6), Interval::ONE);
    let p = 0.55_f64;
    let ((s, c), n) = track_decisions(|| x.sin_cos());
    assert_eq!(n, 0);
    assert!(s.re.contains(p.sin()) && s.eps.contains(p.cos()));
    assert!(c.re.contains(p.cos()) && c.eps.contains(-p.sin()));
    let e = x.exp();
    assert!(e.re.contains(p.exp()) && e.eps.contains(p.exp()));
    let r = x.recip();
    assert!(r.re.contains(1.0 / p) && r.eps.contains(-1.0 / (p * p)));
    let q = x.powi(2);
    assert!(q.re.contains(p * p) && q.eps.contains(2.0 * p));
    let w = x.sqrt();
    assert!(w.re.contains(p.sqrt()) && w.eps.contains(0.5 / p.sqrt()));
}

/// f(x) = e^x − 2x: f'(ln 2) = 0, so near ln 2 the natural interval extension overestimates
/// by the dependency between the two terms and the mean-value form does not.
fn f_mv<D: DualNum<Primitive = f64> + Copy>(x: D) -> D {
    x.exp() - x * 2.0
}

fn mean_value_form(b: Interval) -> Interval {
    let m = b.mid();
    let fm = f_mv(Interval::point(m));
    let d = f_mv(Dual::new(b, Interval::ONE)).eps;
    fm + d * (b - m)
}

#[test]
fn mean_value_form_is_narrower_than_the_natural_extension_on_a_small_box() {
    let b = iv(0.69, 0.70);
    let natural = f_mv(b);
    let (mvf, n) = track_decisions(|| mean_value_form(b));
    assert_eq!(n, 0);
    println!(
        "f = e^x - 2x on {b}: natural {natural} (width {:e}), mean-value {mvf} (width {:e})",
        natural.width(),
        mvf.width()
    );
    // Natural width ≈ 0.01·(e^0.7 + 2) ≈ 0.040; mean-value width ≈ 0.01·max|f'| ≈ 1e-4.
    assert!(natural.width() > 0.03);
    assert!(mvf.width() < 2e-4, "{}", mvf.width());
    assert!(mvf.width() * 100.0 < natural.width());
    for k in 0..=100 {
        let x = 0.69 + 0.0001 * k as f64;
        assert!(mvf.contains(f_mv(x)), "f({x}) = {} not in {mvf}", f_mv(x));
    }
}

#[test]
fn decisions_on_re_and_comparisons_are_counted() {
    let b = iv(1.0, 3.0);
    let p = Interval::point(2.0);
    assert_eq!(track_decisions(|| p.re()).1, 0);
    let (m, n) = track_decisions(|| b.re());
    assert_eq!((m, n), (2.0, 1));
    // Certain comparisons count nothing, undecided ones count one each.
    assert_eq!(track_decisions(|| b < iv(3.5, 4.0)), (true, 0));
    assert_eq!(track_decisions(|| b < iv(0.0, 0.5)), (false, 0));
    assert_eq!(track_decisions(|| b < iv(2.0, 4.0)), (false, 1));
    assert_eq!(track_decisions(|| b <= iv(3.0, 4.0)), (true, 0));
    assert_eq!(track_decisions(|| b < 3.0), (false, 1));
    assert_eq!(track_decisions(|| b > 0.5), (true, 0));
    assert_eq!(track_decisions(|| b >= 3.0), (false, 1));
    assert_eq!(track_decisions(|| b.partial_cmp(&iv(2.0, 2.5))), (None, 1));
    assert_eq!(
        track_decisions(|| p.partial_cmp(&Interval::point(2.0))),
        (Some(std::cmp::Ordering::Equal), 0)
    );
    assert_eq!(track_decisions(|| b == p), (false, 1));
    assert_eq!(track_decisions(|| b == 7.0), (false, 0));
    assert_eq!(track_decisions(|| p == 2.0), (true, 0));
    let nan = f64::NAN;
    assert_eq!(track_decisions(|| b < nan), (false, 0));
    // Sign and zero tests.
    let s = iv(-1.0, 1.0);
    assert_eq!(track_decisions(|| s.is_positive()), (false, 1));
    assert_eq!(track_decisions(|| s.is_negative()), (false, 1));
    assert_eq!(track_decisions(|| s.is_zero()), (false, 1));
    assert_eq!(track_decisions(|| iv(0.0, 1.0).is_positive()), (true, 0));
    assert_eq!(track_decisions(|| iv(-1.0, 0.0).is_negative()), (false, 1));
    assert_eq!(track_decisions(|| Interval::ZERO.is_zero()), (true, 0));
    // Functions of intervals are not decisions.
    assert_eq!(track_decisions(|| s.abs()).1, 0);
    assert!(s.abs().identical(&iv(0.0, 1.0)));
    assert_eq!(track_decisions(|| s.signum()).1, 0);
    assert!(s.signum().identical(&iv(-1.0, 1.0)));
}

#[test]
fn tracking_nests_and_reset_is_scoped() {
    let b = iv(1.0, 3.0);
    let (((), inner), outer) = track_decisions(|| {
        let _ = b.re();
        let r = track_decisions(|| {
            let _ = b.re();
            let _ = b.re();
        });
        let _ = b.re();
        r
    });
    assert_eq!((inner, outer), (2, 4));
    let (_, n) = track_decisions(|| {
        let _ = b.re();
        reset_undecided();
        let _ = b.re();
    });
    assert_eq!(n, 1);
    // The free-running counter.
    reset_undecided();
    let _ = b.re();
    assert_eq!(undecided_count(), 1);
    reset_undecided();
    assert_eq!(undecided_count(), 0);
}

#[test]
fn domain_excursions_are_counted_separately() {
    let (r, t) = track(|| iv(-1.0, 4.0).sqrt());
    assert_eq!((t.branches, t.domain), (0, 1));
    // sqrt on the domain part [0, 4]: [0, 2] (one step of rounding at 2).
    assert!(r.lo() == 0.0 && r.contains(2.0) && r.hi() < 2.000_000_000_001);
    let (r, n) = track_decisions(|| iv(-2.0, -1.0).ln());
    assert!(r.identical(&Interval::ENTIRE) && n == 1);
    assert_eq!(track_decisions(|| iv(0.0, 4.0).sqrt()).1, 0);
    assert_eq!(track_decisions(|| iv(-0.5, 0.5).asin()).1, 0);
    assert_eq!(track_decisions(|| iv(0.5, 1.5).asin()).1, 1);
}

#[test]
fn num_dual_branching_methods_raise_the_counter_on_straddling_boxes() {
    // Dual::abs is `if self.is_positive() { self } else { -self }` on the inner value.
    let x = Dual::new(iv(-1.0, 2.0), Interval::ONE);
    let (a, n) = track_decisions(|| x.abs());
    assert!(n >= 1);
    // …and the branch it took is wrong for part of the box: |x| ≥ 0 but re is -x = [-2, 1].
    assert!(a.re.lo() < 0.0);
    // Decided boxes: no count and correct values/derivatives (|x|' = ±1).
    let (a, n) = track_decisions(|| Dual::new(iv(0.5, 2.0), Interval::ONE).abs());
    assert!(n == 0 && a.re.identical(&iv(0.5, 2.0)) && a.eps.identical(&Interval::ONE));
    let (a, n) = track_decisions(|| Dual::new(iv(-2.0, -0.5), Interval::ONE).abs());
    assert!(n == 0 && a.re.identical(&iv(0.5, 2.0)) && a.eps.identical(&-Interval::ONE));
    // The other num-dual methods that branch on the inner value.
    assert!(track_decisions(|| x.signum()).1 >= 1);
    assert!(track_decisions(|| x.abs_sub(&Dual::from_re(Interval::point(0.5)))).1 >= 1);
    assert!(track_decisions(|| x.sph_j0()).1 >= 1);
    assert!(track_decisions(|| x < Dual::from_re(Interval::point(0.5))).1 >= 1);
    assert!(track_decisions(|| x.re() < 0.5).1 >= 1);
    assert!(track_decisions(|| x.is_positive()).1 >= 1);
    assert!(track_decisions(|| x.is_zero()).1 >= 1);
    let v: DualSVec<Interval, 2> = DualVec::new(
        iv(-1.0, 2.0),
        Derivative::derivative_generic(Const::<2>, U1, 0),
    );
    assert!(track_decisions(|| v.abs()).1 >= 1);
    let xx = Dual::new(x, Dual::from_re(Interval::ONE));
    assert!(track_decisions(|| xx.abs()).1 >= 1);
    // num-dual's methods that only compute stay sound and count nothing on the same box
    // (powi and powf branch on the f64/i32 exponent only).
    let (_, n) = track_decisions(|| {
        let _ = x.powi(3);
        let _ = x.powi(-2);
        let _ = x.sin_cos();
        let _ = x.exp();
        let _ = x.tanh();
        let _ = x.atan();
        let _ = x.recip();
        let _ = x.cbrt();
        let _ = x * x + x / 3.0 - 1.0;
    });
    assert_eq!(n, 0);
    // powf with a non-integer exponent evaluates the inner x^(n-3) on [-1, 2]: negative bases
    // are outside its domain, which is counted (f64 gives NaN there).
    assert_eq!(track(|| x.powf(2.5)).1.domain, 1);
}

#[test]
fn dual_powi_2_is_sound_but_loose_across_zero() {
    // num-dual's Dual::powi(2) is `self * self`: value [-1, 1]·[-1, 1] = [-1, 1] ⊇ [0, 1].
    let x = Dual::new(iv(-1.0, 1.0), Interval::ONE);
    let q = x.powi(2);
    assert!(q.re.contains_interval(&iv(0.0, 1.0)));
    // Interval's own powi(2) works on [mig, mag] = [0, 1]: exactly 0 below, 1 rounded up one
    // step (1·1 is not recognised as exact).
    let p = iv(-1.0, 1.0).powi(2);
    assert!(p.lo() == 0.0 && p.hi() == 1.0_f64.next_up());
}

#[test]
fn side_semantics() {
    assert_eq!(1.0_f64.side(2.0), Side::Below);
    assert_eq!(2.0_f64.side(2.0), Side::At);
    assert_eq!(3.0_f64.side(2.0), Side::Above);
    assert_eq!(f64::NAN.side(2.0), Side::Straddles);
    assert_eq!(iv(0.0, 1.0).side(2.0), Side::Below);
    assert_eq!(iv(0.0, 2.0).side(2.0), Side::Straddles);
    assert_eq!(iv(2.0, 2.0).side(2.0), Side::At);
    assert_eq!(iv(2.0, 3.0).side(2.0), Side::Above);
    assert_eq!(iv(1.0, 3.0).side(2.0), Side::Straddles);
    let d = Dual::new(Dual::new(iv(1.0, 3.0), Interval::ONE), Dual::zero());
    assert_eq!(d.side(2.0), Side::Straddles);
    assert_eq!(d.side(0.5), Side::Above);
    // side never counts.
    assert_eq!(track_decisions(|| iv(1.0, 3.0).side(2.0)).1, 0);
    assert!(f64::hull(&1.0, &2.0).is_nan());
    assert_eq!(f64::hull(&1.0, &1.0), 1.0);
}

/// A kink: |x| written with `piecewise` (continuous, derivative −1 | +1).
fn abs_pw<D: DualNum<Primitive = f64> + Copy + Piecewise>(x: D) -> D {
    piecewise(&x, 0.0, || -x, || x)
}

#[test]
fn piecewise_hull_contains_both_branches_and_the_f64_values() {
    let b = iv(-1.0, 2.0);
    let (y, n) = track_decisions(|| abs_pw(Dual::new(b, Interval::ONE)));
    assert_eq!(n, 0);
    // Both branches on the whole box: -x = [-2, 1] and x = [-1, 2]; hull [-2, 2]; derivative
    // hull [-1, 1] (the Clarke gradient of |x| at 0).
    assert!(y.re.identical(&iv(-2.0, 2.0)));
    assert!(y.eps.identical(&iv(-1.0, 1.0)));
    for k in 0..=30 {
        let p = -1.0 + 0.1 * k as f64;
        let f = abs_pw(Dual64::new(p, 1.0));
        assert!(y.re.contains(f.re) && y.eps.contains(f.eps));
        assert_eq!(f.re, p.abs());
    }
    // Decided sides evaluate only one branch: exact results.
    let y = abs_pw(Dual::new(iv(0.0, 2.0), Interval::ONE));
    assert!(y.re.identical(&iv(0.0, 2.0)) && y.eps.identical(&Interval::ONE));
    let y = abs_pw(Dual::new(iv(-2.0, -1.0), Interval::ONE));
    assert!(y.re.identical(&iv(1.0, 2.0)) && y.eps.identical(&-Interval::ONE));
    // DualVec: a branch with no derivative (constant, Derivative None) hulls with zeros.
    let v: DualSVec<Interval, 2> = DualVec::new(
        iv(-1.0, 1.0),
        Derivative::derivative_generic(Const::<2>, U1, 1),
    );
    let h = piecewise(
        &v,
        0.0,
        || DualVec::from_re(Interval::point(5.0)),
        || v * 3.0,
    );
    let g = h.eps.unwrap_generic(Const::<2>, U1);
    assert!(g[0].identical(&Interval::ZERO));
    assert!(g[1].identical(&iv(0.0, 3.0)));
    assert!(h.re.contains_interval(&iv(-3.0, 5.0)));
}

/// Straddles are tallied by the nesting of the joined type: |x| of an interval is a kink of
/// the value (nesting 0); |x| of the time-derivative layer `Dual<Interval>` joins derivative
/// parts (nesting 1), so a computation on `Interval` that uses that derivative as a value
/// (a Lie derivative) may jump: `straddles_deeper_than(0)` sees it, not a kink of the value.
#[test]
fn straddles_are_tallied_by_nesting_and_smooth_joins_are_dropped() {
    assert_eq!(<f64 as Piecewise>::NESTING, 0);
    assert_eq!(<Interval as Piecewise>::NESTING, 0);
    assert_eq!(<Dual<Interval> as Piecewise>::NESTING, 1);
    assert_eq!(<Dual<Dual<Interval>> as Piecewise>::NESTING, 2);
    assert_eq!(<DualSVec<Interval, 3> as Piecewise>::NESTING, 1);
    let b = iv(-1.0, 2.0);
    let (_, t) = track(|| abs_pw(b));
    assert_eq!((t.straddles, t.straddles_by_nesting), (1, [1, 0, 0, 0]));
    assert_eq!(t.straddles_deeper_than(0), 0);
    // d/dt |x(t)| along ẋ = 1 with x ∈ b: the derivative jumps from −1 to +1.
    let (rate, t) = track(|| abs_pw(Dual::new(b, Interval::ONE)).eps);
    assert!(rate.identical(&iv(-1.0, 1.0)));
    assert_eq!(t.straddles_by_nesting, [0, 1, 0, 0]);
    assert_eq!(t.straddles_deeper_than(0), 1);
    assert_eq!(t.straddles_deeper_than(1), 0);
    // Deeper levels accumulate in the last entry.
    let d1 = Dual::new(b, Interval::ONE);
    let d2 = Dual::new(d1, Dual::zero());
    let d3 = Dual::new(d2, Dual::zero());
    let d4 = Dual::new(d3, Dual::zero());
    let (_, t) = track(|| abs_pw(d4));
    assert_eq!(t.straddles_by_nesting, [0, 0, 0, 1]);
    // A join vouched smooth keeps its undecided decisions but not its straddles.
    let (_, t) = track(|| {
        joined_smoothly(|| {
            let _ = abs_pw(b);
            let _ = b.re() < 0.5; // an undecided point decision
        })
    });
    assert_eq!(
        (t.straddles, t.straddles_by_nesting, t.branches),
        (0, [0; 4], 1)
    );
    // Nested tracks add up.
    let (_, t) = track(|| {
        let _ = abs_pw(b);
        let (_, inner) = track(|| abs_pw(Dual::new(b, Interval::ONE)));
        assert_eq!(inner.straddles_by_nesting, [0, 1, 0, 0]);
    });
    assert_eq!(t.straddles_by_nesting, [1, 1, 0, 0]);
}

#[test]
fn clamp_sound_saturates_with_derivative_hulls_at_the_corners() {
    let x = |lo: f64, hi: f64| Dual::new(iv(lo, hi), Interval::ONE);
    // Inside: identity, derivative 1.
    let y = clamp_sound(&x(0.2, 0.3), 0.0, 1.0);
    assert!(y.re.identical(&iv(0.2, 0.3)) && y.eps.identical(&Interval::ONE));
    // Below and above: constants, derivative 0.
    let y = clamp_sound(&x(-3.0, -2.0), 0.0, 1.0);
    assert!(y.re.identical(&Interval::ZERO) && y.eps.identical(&Interval::ZERO));
    let y = clamp_sound(&x(1.0, 2.0), 0.0, 1.0);
    assert!(y.re.identical(&Interval::ONE) && y.eps.identical(&Interval::ZERO));
    // Straddling a corner: values hull, derivative [0, 1].
    let (y, n) = track_decisions(|| clamp_sound(&x(0.9, 1.2), 0.0, 1.0));
    assert_eq!(n, 0);
    assert!(y.eps.identical(&iv(0.0, 1.0)));
    for k in 0..=30 {
        let p = 0.9 + 0.01 * k as f64;
        let f = clamp_sound(&Dual64::new(p, 1.0), 0.0, 1.0);
        assert_eq!(f.re, p.clamp(0.0, 1.0));
        assert!(y.re.contains(f.re) && y.eps.contains(f.eps));
    }
    // f64 itself: plain clamp.
    assert_eq!(clamp_sound(&1.5_f64, 0.0, 1.0), 1.0);
    assert_eq!(clamp_sound(&0.5_f64, 0.0, 1.0), 0.5);
}

#[test]
fn vector_helpers_compile_with_nalgebra() {
    // SVector<Interval, N> arithmetic goes through nalgebra's generic Scalar bounds.
    let v = SVector::<Interval, 3>::from([iv(1.0, 2.0), iv(-1.0, 0.0), Interval::point(0.5)]);
    let d = v.dot(&v);
    assert!(d.contains(1.0 + 0.0 + 0.25) && d.contains(4.0 + 1.0 + 0.25));
}
