//! Property tests: for random boxes (around 0, multiples of π/2, 1, and at several scales and
//! widths, including points) and random points inside them, the interval result contains
//! the f64 result of the same expression at the point. The expected value is the f64
//! evaluation itself (std/libm and num-dual's f64 types); the argument for why it must be
//! inside is the monotonicity of rounding to nearest plus the libm margins (crate docs).

use num_dual::{Dual, Dual64, DualNum};
use num_traits::Signed;
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;
use waverider_interval::{piecewise, track_decisions, Interval, Piecewise};

fn centre() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1.0),
        Just(-1.0),
        (-40i32..40).prop_map(|k| k as f64 * FRAC_PI_2),
        -10.0..10.0f64,
        -1e3..1e3f64,
        -1e-3..1e-3f64,
        -1.0..1.0f64,
    ]
}

fn width() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        0.0..1e-12f64,
        0.0..1e-3f64,
        0.0..1.0f64,
        0.0..10.0f64,
    ]
}

/// A box `[c − s·w, c − s·w + w]` (so the centre is inside) and a fraction `t` for a point.
fn boxed() -> impl Strategy<Value = (Interval, f64)> {
    (
        centre(),
        width(),
        0.0..=1.0f64,
        prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64],
    )
        .prop_map(|(c, w, s, t)| {
            let lo = c - s * w;
            let hi = lo + w;
            (Interval::try_new(lo, hi.max(lo)).unwrap(), t)
        })
}

/// The point of `b` at fraction `t` (end points exactly for t = 0, 1).
fn at(b: Interval, t: f64) -> f64 {
    if t == 0.0 {
        b.lo()
    } else if t == 1.0 {
        b.hi()
    } else {
        (b.lo() + t * (b.hi() - b.lo())).clamp(b.lo(), b.hi())
    }
}

type Unary = (&'static str, fn(Interval) -> Interval, fn(f64) -> f64);

const UNARY: &[Unary] = &[
    ("exp", |x| x.exp(), f64::exp),
    ("exp2", |x| x.exp2(), f64::exp2),
    ("exp_m1", |x| x.exp_m1(), f64::exp_m1),
    ("ln", |x| x.ln(), f64::ln),
    ("ln_1p", |x| x.ln_1p(), f64::ln_1p),
    ("log2", |x| x.log2(), f64::log2),
    ("log10", |x| x.log10(), f64::log10),
    ("sqrt", |x| x.sqrt(), f64::sqrt),
    ("cbrt", |x| x.cbrt(), f64::cbrt),
    ("recip", |x| x.recip(), f64::recip),
    ("sin", |x| x.sin(), f64::sin),
    ("cos", |x| x.cos(), f64::cos),
    ("sin_cos.0", |x| x.sin_cos().0, |x| x.sin_cos().0),
    ("sin_cos.1", |x| x.sin_cos().1, |x| x.sin_cos().1),
    ("tan", |x| x.tan(), f64::tan),
    ("tanh", |x| x.tanh(), f64::tanh),
    ("atan", |x| x.atan(), f64::atan),
    ("asin", |x| x.asin(), f64::asin),
    ("acos", |x| x.acos(), f64::acos),
    ("sinh", |x| x.sinh(), f64::sinh),
    ("cosh", |x| x.cosh(), f64::cosh),
    ("asinh", |x| x.asinh(), f64::asinh),
    ("acosh", |x| x.acosh(), f64::acosh),
    ("atanh", |x| x.atanh(), f64::atanh),
    ("abs", |x| x.abs(), f64::abs),
    ("signum", |x| x.signum(), f64::signum),
    ("neg", |x| -x, |x| -x),
    ("sqr", |x| x.sqr(), |x| x * x),
    ("powi(-3)", |x| x.powi(-3), |x| x.powi(-3)),
    ("powi(-2)", |x| x.powi(-2), |x| x.powi(-2)),
    ("powi(2)", |x| x.powi(2), |x| x.powi(2)),
    ("powi(3)", |x| x.powi(3), |x| x.powi(3)),
    ("powi(4)", |x| x.powi(4), |x| x.powi(4)),
    ("powi(7)", |x| x.powi(7), |x| x.powi(7)),
    ("powf(0.5)", |x| x.powf(0.5), |x| x.powf(0.5)),
    ("powf(1.5)", |x| x.powf(1.5), |x| x.powf(1.5)),
    ("powf(-0.7)", |x| x.powf(-0.7), |x| x.powf(-0.7)),
    ("powf(3)", |x| x.powf(3.0), |x| x.powf(3.0)),
];

type Binary = (
    &'static str,
    fn(Interval, Interval) -> Interval,
    fn(f64, f64) -> f64,
);

const BINARY: &[Binary] = &[
    ("add", |x, y| x + y, |x, y| x + y),
    ("sub", |x, y| x - y, |x, y| x - y),
    ("mul", |x, y| x * y, |x, y| x * y),
    ("div", |x, y| x / y, |x, y| x / y),
    ("rem", |x, y| x % y, |x, y| x % y),
    ("max", |x, y| x.max(y), f64::max),
    ("min", |x, y| x.min(y), f64::min),
    ("powd", |x, y| x.abs().powd(y), |x, y| x.abs().powf(y)),
    ("atan2", |x, y| x.atan2(y), f64::atan2),
    ("mul_f64", |x, y| x * y.mid(), |x, y| x * y),
    ("f64_sub", |x, y| x.mid() - y, |x, y| x - y),
];

/// f64 NaN (outside the domain) is not a real value to enclose.
fn encloses(e: Interval, v: f64) -> bool {
    v.is_nan() || e.contains(v)
}

fn expr<D: DualNum<Primitive = f64> + Copy>(x: D, y: D, z: D) -> D {
    x.sin() * y.exp() / (z * z + 1.0)
}

fn expr2<D: DualNum<Primitive = f64> + Copy>(x: D, y: D, z: D) -> D {
    let (s, c) = (x * y).sin_cos();
    (s + c.powi(2)) * (z.tanh() + y.atan()) - x.powi(3) * (y * y + 2.0).sqrt().recip() + z.cbrt()
}

/// An unguarded branch and num-dual's abs: sound only when no decision is undecided.
fn branchy<D: DualNum<Primitive = f64> + Copy>(x: D, y: D) -> D {
    let a = if x.re() < 0.5 { x.sin() } else { x.cos() * 2.0 };
    a * y.abs() + (x - y).abs()
}

/// The same with `piecewise` at the branch and the kinks.
fn guarded<D: DualNum<Primitive = f64> + Copy + Piecewise>(x: D, y: D) -> D {
    let a = piecewise(&x, 0.5, || x.sin(), || x.cos() * 2.0);
    let ay = piecewise(&y, 0.0, || -y, || y);
    let d = x - y;
    let ad = piecewise(&d, 0.0, || -d, || d);
    a * ay + ad
}

proptest! {
    #[test]
    fn unary_functions_enclose_the_f64_value((b, t) in boxed()) {
        let p = at(b, t);
        for (name, fi, ff) in UNARY {
            let e = fi(b);
            prop_assert!(encloses(e, ff(p)), "{name}({b}) = {e} misses {name}({p}) = {}", ff(p));
        }
    }

    #[test]
    fn binary_operations_enclose_the_f64_value((a, s) in boxed(), (b, t) in boxed()) {
        let (p, q) = (at(a, s), at(b, t));
        for (name, fi, ff) in BINARY {
            let (a, b, q) = if *name == "mul_f64" || *name == "f64_sub" {
                // The f64 operand is the midpoint of its box.
                if *name == "mul_f64" { (a, b, b.mid()) } else { (a, b, q) }
            } else {
                (a, b, q)
            };
            let p = if *name == "f64_sub" { a.mid() } else { p };
            let e = fi(a, b);
            prop_assert!(encloses(e, ff(p, q)), "{name}({a}, {b}) = {e} misses {name}({p}, {q}) = {}", ff(p, q));
        }
    }

    #[test]
    fn composite_expressions_and_their_derivatives_are_enclosed(
        (bx, s) in boxed(), (by, t) in boxed(), (bz, u) in boxed()
    ) {
        let (x, y, z) = (at(bx, s), at(by, t), at(bz, u));
        let (e, n) = track_decisions(|| expr(bx, by, bz));
        prop_assert_eq!(n, 0);
        prop_assert!(encloses(e, expr(x, y, z)));
        // d/dx and d/dz through Dual<Interval> against Dual64 at the point.
        let one = Interval::ONE;
        let dx = expr(Dual::new(bx, one), Dual::from_re(by), Dual::from_re(bz));
        let fx = expr(Dual64::new(x, 1.0), Dual64::from_re(y), Dual64::from_re(z));
        prop_assert!(encloses(dx.re, fx.re) && encloses(dx.eps, fx.eps), "{} {}", dx.eps, fx.eps);
        let dz = expr(Dual::from_re(bx), Dual::from_re(by), Dual::new(bz, one));
        let fz = expr(Dual64::from_re(x), Dual64::from_re(y), Dual64::new(z, 1.0));
        prop_assert!(encloses(dz.eps, fz.eps), "{} {}", dz.eps, fz.eps);
        let (e2, _) = track_decisions(|| expr2(bx, by, bz));
        prop_assert!(encloses(e2, expr2(x, y, z)));
        let d2 = expr2(Dual::new(bx, one), Dual::from_re(by), Dual::new(bz, one));
        let f2 = expr2(Dual64::new(x, 1.0), Dual64::from_re(y), Dual64::new(z, 1.0));
        prop_assert!(encloses(d2.re, f2.re) && encloses(d2.eps, f2.eps), "{} {}", d2.eps, f2.eps);
        // Second derivative in x through Dual<Dual<Interval>>.
        let xx = Dual::new(Dual::new(bx, one), Dual::from_re(one));
        let c = |v: Interval| Dual::from_re(Dual::from_re(v));
        let h = expr(xx, c(by), c(bz));
        let xf = Dual::new(Dual64::new(x, 1.0), Dual64::from_re(1.0));
        let cf = |v: f64| Dual::from_re(Dual64::from_re(v));
        let hf = expr(xf, cf(y), cf(z));
        prop_assert!(encloses(h.eps.eps, hf.eps.eps), "{} {}", h.eps.eps, hf.eps.eps);
    }

    #[test]
    fn undecided_count_zero_means_the_result_is_sound((bx, s) in boxed(), (by, t) in boxed()) {
        let (x, y) = (at(bx, s), at(by, t));
        let (e, n) = track_decisions(|| branchy(Dual::new(bx, Interval::ONE), Dual::from_re(by)));
        let f = branchy(Dual64::new(x, 1.0), Dual64::from_re(y));
        if n == 0 {
            prop_assert!(encloses(e.re, f.re) && encloses(e.eps, f.eps));
        }
        // Point boxes decide everything.
        if bx.is_point() && by.is_point() {
            prop_assert_eq!(n, 0);
        }
    }

    #[test]
    fn piecewise_guarded_code_is_always_sound((bx, s) in boxed(), (by, t) in boxed()) {
        let (x, y) = (at(bx, s), at(by, t));
        let (e, n) = track_decisions(|| guarded(Dual::new(bx, Interval::ONE), Dual::new(by, Interval::ZERO)));
        prop_assert_eq!(n, 0);
        let f = guarded(Dual64::new(x, 1.0), Dual64::new(y, 0.0));
        prop_assert!(encloses(e.re, f.re), "{} {}", e.re, f.re);
        prop_assert!(encloses(e.eps, f.eps), "{} {}", e.eps, f.eps);
        // On f64 the guarded code is the branchy code.
        prop_assert_eq!(guarded(x, y).to_bits(), {
            let a = if x < 0.5 { x.sin() } else { x.cos() * 2.0 };
            let ay = if y < 0.0 { -y } else { y };
            let d = x - y;
            let ad = if d < 0.0 { -d } else { d };
            (a * ay + ad).to_bits()
        });
    }

    #[test]
    fn decided_comparisons_hold_at_every_point((a, s) in boxed(), (b, t) in boxed()) {
        let (p, q) = (at(a, s), at(b, t));
        let checks: [(bool, usize, bool); 4] = [
            { let (r, n) = track_decisions(|| a < b); (r, n, p < q) },
            { let (r, n) = track_decisions(|| a <= b); (r, n, p <= q) },
            { let (r, n) = track_decisions(|| a > b); (r, n, p > q) },
            { let (r, n) = track_decisions(|| a >= b); (r, n, p >= q) },
        ];
        for (i, (r, n, truth)) in checks.into_iter().enumerate() {
            if n == 0 {
                prop_assert_eq!(r, truth, "comparison {} of {} and {}", i, a, b);
            }
        }
        let (pos, n) = track_decisions(|| a.is_positive());
        if n == 0 {
            prop_assert_eq!(pos, p >= 0.0);
        }
    }

    #[test]
    fn mean_value_form_encloses_f((b, t) in boxed()) {
        // f(x) = sin(x)·e^(x/4) − x²/3, MVF on the box (f' from Dual<Interval>).
        fn f<D: DualNum<Primitive = f64> + Copy>(x: D) -> D {
            x.sin() * (x * 0.25).exp() - x * x / 3.0
        }
        prop_assume!(b.width() < 20.0);
        let m = b.mid();
        let mvf = f(Interval::point(m)) + f(Dual::new(b, Interval::ONE)).eps * (b - m);
        let p = at(b, t);
        prop_assert!(mvf.contains(f(p)), "{} misses {}", mvf, f(p));
    }

    #[test]
    fn set_operations((a, s) in boxed(), (b, _t) in boxed()) {
        let p = at(a, s);
        prop_assert!(a.contains(a.mid()));
        prop_assert!(a.hull(&b).contains_interval(&a) && a.hull(&b).contains_interval(&b));
        let (l, r) = a.bisect();
        prop_assert!(l.contains(p) || r.contains(p));
        prop_assert!(l.hi() == r.lo() && l.lo() == a.lo() && r.hi() == a.hi());
        prop_assert!(p.abs() <= a.mag());
        prop_assert!(a.mid() - a.radius() <= a.lo() && a.hi() <= a.mid() + a.radius());
        match a.intersect(&b) {
            Some(i) => prop_assert!(a.contains_interval(&i) && b.contains_interval(&i)),
            None => prop_assert!(a.hi() < b.lo() || b.hi() < a.lo()),
        }
        prop_assert!(a.width() >= a.hi() - a.lo());
    }
}
