//! [`IntervalHessian`] against independent computations: num-dual's own `f64` Hessians
//! (`Dual2Vec`) at points, sampled over boxes (every sampled Hessian must lie inside the
//! box's enclosure), and num-dual's nested dual number of intervals
//! `DualVec<DualVec<Interval, N>, N>` (the scalar the certificate used before), whose
//! enclosures must meet these and be no narrower.

#![allow(clippy::needless_range_loop)] // (j, k) index the gradient, the Hessian and the reference alike

use nalgebra::{Const, SVector};
use num_dual::{hessian, Derivative, Dual2SVec64, DualNum, DualVec};
use waverider_interval::{Interval, IntervalHessian};

type H3 = IntervalHessian<3, 6>;
type Nested3 = DualVec<DualVec<Interval, Const<3>>, Const<3>>;

/// A function of three variables through every operation the vehicle and the law use
/// (products, quotients, reciprocals, integer and real powers, roots, exp/ln, the
/// trigonometric functions and their inverses), and the rest of num-dual's elementary
/// functions, each on arguments kept inside its domain over the boxes below
/// (x ∈ [0.6, 1.4], y ∈ [0.3, 0.9], z ∈ [−0.5, 0.4]).
fn f<D: DualNum<Primitive = f64> + Copy>(v: [D; 3]) -> D {
    let [x, y, z] = v;
    let a = x * y / (z * z + 1.0) + x.recip() * 0.3;
    let b = x.powi(3) * 0.1 - y.powi(-2) * 0.05 + x.powf(1.5) * y.sqrt();
    let c = (z * 0.7).exp() * y.ln() + (x * z).sin() - (y - z).cos() * 0.5;
    let (s, co) = (x * 0.4 + z).sin_cos();
    let d = s * co + (z * 0.3).tan() + (y * 0.5).asin() + (y * 0.5).acos() * 0.2;
    let e = (x - y).atan() + y.atan2(x) * 0.3 + (z * 0.6).tanh() + (z * 0.4).sinh() * x;
    let g = (y * 0.9).cosh() + (z * 0.8).asinh() + (x + 0.5).acosh() * 0.1 + (z * 0.5).atanh();
    let h = x.cbrt() + (y * 0.3).exp2() + (z * 0.2).exp_m1() + y.ln_1p() + x.log10() + y.log2();
    let k = x.log(3.0) * z + (y / x).sqrt() * (z - x).abs();
    a + b + c + d + e + g + h + k
}

fn box3(x: (f64, f64), y: (f64, f64), z: (f64, f64)) -> [Interval; 3] {
    [
        Interval::try_new(x.0, x.1).unwrap(),
        Interval::try_new(y.0, y.1).unwrap(),
        Interval::try_new(z.0, z.1).unwrap(),
    ]
}

fn seeded(b: &[Interval; 3]) -> [H3; 3] {
    std::array::from_fn(|j| H3::variable(b[j], j))
}

fn nested(b: &[Interval; 3]) -> [Nested3; 3] {
    std::array::from_fn(|j| {
        let mut inner = SVector::<Interval, 3>::from_element(Interval::ZERO);
        inner[j] = Interval::ONE;
        let mut outer = SVector::<DualVec<Interval, Const<3>>, 3>::from_element(DualVec::new(
            Interval::ZERO,
            Derivative::none(),
        ));
        outer[j] = DualVec::new(Interval::ONE, Derivative::none());
        DualVec::new(
            DualVec::new(b[j], Derivative::some(inner)),
            Derivative::some(outer),
        )
    })
}

/// num-dual's `f64` value, gradient and Hessian at `p`.
fn f64_parts(p: [f64; 3]) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let (v, g, h) = hessian(
        |x: SVector<Dual2SVec64<3>, 3>| f([x[0], x[1], x[2]]),
        &SVector::from(p),
    );
    (
        v,
        std::array::from_fn(|j| g[j]),
        std::array::from_fn(|j| std::array::from_fn(|k| h[(j, k)])),
    )
}

/// `x` lies in `i`, allowing `tol` relative to the size of `x` for the rounding of the
/// `f64` reference (which is not an enclosure).
fn within(i: Interval, x: f64, tol: f64) -> bool {
    let slack = tol * x.abs().max(1.0);
    i.lo() - slack <= x && x <= i.hi() + slack
}

#[test]
fn the_triangle_index_is_a_bijection_onto_the_stored_entries() {
    let mut seen = [false; 28];
    for j in 0..7 {
        for k in j..7 {
            let i = IntervalHessian::<7, 28>::index(j, k);
            assert_eq!(i, IntervalHessian::<7, 28>::index(k, j));
            assert!(!seen[i], "({j}, {k}) maps to the used index {i}");
            seen[i] = true;
        }
    }
    assert!(seen.iter().all(|&s| s));
}

#[test]
fn on_points_it_is_num_duals_f64_hessian() {
    for p in [[1.0, 0.5, 0.1], [0.7, 0.85, -0.4], [1.3, 0.35, 0.3]] {
        let b = p.map(Interval::point);
        let r = f(seeded(&b));
        let (v, g, h) = f64_parts(p);
        // Point evaluation: each part a tight enclosure of the exact value, within a few
        // rounding steps of num-dual's f64 result.
        assert!(within(r.value(), v, 1e-13), "{:?} vs {v}", r.value());
        assert!(r.value().width() < 1e-12 * v.abs().max(1.0));
        for j in 0..3 {
            assert!(within(r.gradient()[j], g[j], 1e-12), "g{j}");
            assert!(r.gradient()[j].width() < 1e-11 * g[j].abs().max(1.0));
            for k in 0..3 {
                assert!(
                    within(r.hessian(j, k), h[j][k], 1e-11),
                    "H{j}{k}: {:?} against {}",
                    r.hessian(j, k),
                    h[j][k]
                );
                assert!(r.hessian(j, k).width() < 1e-10 * h[j][k].abs().max(1.0));
            }
        }
    }
}

#[test]
fn over_a_box_it_encloses_every_sampled_hessian() {
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let boxes = [
        box3((0.6, 1.4), (0.3, 0.9), (-0.5, 0.4)),
        box3((0.9, 1.0), (0.5, 0.55), (0.1, 0.12)),
        box3((1.2, 1.4), (0.3, 0.4), (-0.5, -0.3)),
    ];
    for b in &boxes {
        let r = f(seeded(b));
        for _ in 0..300 {
            let p: [f64; 3] = std::array::from_fn(|i| b[i].lo() + b[i].width() * uniform());
            let (v, g, h) = f64_parts(p);
            assert!(
                within(r.value(), v, 1e-12),
                "value {v} outside {:?}",
                r.value()
            );
            for j in 0..3 {
                assert!(within(r.gradient()[j], g[j], 1e-12), "g{j} at {p:?}");
                for k in 0..3 {
                    assert!(
                        within(r.hessian(j, k), h[j][k], 1e-12),
                        "H{j}{k} = {} at {p:?} outside {:?}",
                        h[j][k],
                        r.hessian(j, k)
                    );
                }
            }
        }
    }
}

#[test]
fn it_meets_the_nested_duals_enclosures_and_is_no_wider() {
    for b in [
        box3((0.6, 1.4), (0.3, 0.9), (-0.5, 0.4)),
        box3((0.9, 1.0), (0.5, 0.55), (0.1, 0.12)),
        box3((1.2, 1.4), (0.3, 0.4), (-0.5, -0.3)),
    ] {
        let r = f(seeded(&b));
        let n = f(nested(&b));
        // Both enclose the same exact parts, so they intersect; the nested one applies each
        // rule to values that carry their own derivatives (x^(n−3)·x·x·x as a product of
        // four dual numbers, for one), which widens it.
        assert!(r.value().intersect(&n.re.re).is_some());
        let g = n.re.eps.unwrap_generic(Const::<3>, Const::<1>);
        let outer = n.eps.unwrap_generic(Const::<3>, Const::<1>);
        let (mut ours, mut theirs) = (r.value().width(), n.re.re.width());
        for j in 0..3 {
            assert!(r.gradient()[j].intersect(&g[j]).is_some(), "g{j}");
            ours += r.gradient()[j].width();
            theirs += g[j].width();
            for k in j..3 {
                let jk = outer[j].eps.unwrap_generic(Const::<3>, Const::<1>)[k];
                let kj = outer[k].eps.unwrap_generic(Const::<3>, Const::<1>)[j];
                let nested_h = jk.intersect(&kj).expect("both triangles enclose H");
                assert!(
                    r.hessian(j, k).intersect(&nested_h).is_some(),
                    "H{j}{k}: {:?} and {nested_h:?} are disjoint",
                    r.hessian(j, k)
                );
                ours += r.hessian(j, k).width();
                theirs += nested_h.width();
            }
        }
        eprintln!("total width: {ours:.4e} against the nested {theirs:.4e}");
        assert!(
            ours <= theirs,
            "wider than the nested dual: {ours} > {theirs}"
        );
    }
}

#[test]
fn constants_and_variables_skip_no_term() {
    // A constant times a variable, a sum with a constant, and a product of two variables:
    // the parts known to be zero stay the point 0, the others are what the rules give.
    let b = box3((1.0, 2.0), (3.0, 4.0), (0.0, 0.0));
    let [x, y, _] = seeded(&b);
    let c = H3::constant(Interval::point(2.0));
    let p = c * x + y * x;
    let near = |i: Interval, lo: f64, hi: f64| {
        i.contains_interval(&Interval::try_new(lo, hi).unwrap())
            && i.width() <= (hi - lo) + 1e-12 * hi.abs().max(1.0)
    };
    assert!(near(p.gradient()[0], 5.0, 6.0), "{:?}", p.gradient()[0]);
    assert!(near(p.gradient()[1], 1.0, 2.0));
    assert!(p.gradient()[2].identical(&Interval::ZERO));
    assert!(p.hessian(0, 1).identical(&Interval::ONE));
    assert!(p.hessian(0, 0).identical(&Interval::ZERO));
    assert!(p.hessian(2, 2).identical(&Interval::ZERO));
    let q = x / c;
    assert!(near(q.gradient()[0], 0.5, 0.5), "{:?}", q.gradient()[0]);
    assert!(q.hessian(0, 0).identical(&Interval::ZERO));
}
