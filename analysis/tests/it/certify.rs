//! The interval certificate: enclosures contain the `f64` values, the branch and bound
//! proves what is true and refuses what is false.

use proptest::prelude::*;
use waverider_analysis::verify::certify::{CertifyProblem, ScaledBox};
use waverider_analysis::verify::{RegionProblem, RegionSettings};
use waverider_analysis::OperatingPoint;
use waverider_design::Gains;
use waverider_model::VehicleParams;

/// `verify region`'s problem at (24 km, Mach 5, 5000 kg), nominal, default gains, on `region`.
fn at_24km_mach5(region: RegionSettings) -> RegionProblem {
    let point = OperatingPoint {
        altitude_m: 24_000.0,
        mach: 5.0,
        mass_kg: 5000.0,
    };
    RegionProblem::new(point, Gains::default()).with_settings(region)
}

fn problem(samples_box: RegionSettings) -> CertifyProblem {
    CertifyProblem::new(
        &VehicleParams::default_vehicle(),
        &at_24km_mach5(samples_box),
        0.0,
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A random sub-box of `verify region`'s default box (widths from 1e-3 to the whole,
    /// so that many straddle the AoA, pitch-rate and throttle saturation points), and random
    /// points inside: W₂ and Ẇ₂ of the `f64` sample at the point lie in the box's enclosure
    /// whenever that enclosure is valid (no undecided point decision).
    #[test]
    fn enclosures_contain_the_f64_values(
        c in prop::array::uniform5(-1.0f64..1.0),
        w in prop::array::uniform5(-3.0f64..0.3),
        t in prop::collection::vec(prop::array::uniform5(0.0f64..1.0), 4),
    ) {
        let p = problem(RegionSettings::default());
        let width: [f64; 5] = std::array::from_fn(|i| 10f64.powf(w[i]).min(2.0));
        let lo: [f64; 5] = std::array::from_fn(|i| (c[i] - width[i] / 2.0).clamp(-1.0, 1.0));
        let hi: [f64; 5] = std::array::from_fn(|i| (c[i] + width[i] / 2.0).clamp(-1.0, 1.0));
        let b = ScaledBox { lo, hi };
        let e = p.enclose(&b);
        prop_assume!(e.undecided == 0);
        for ti in &t {
            let s: [f64; 5] = std::array::from_fn(|i| lo[i] + ti[i] * (hi[i] - lo[i]));
            // `verify region`'s evaluation (W₂ recomputed from the state, no known offsets).
            let pt = p.point(&s);
            let (w2, w2_dot) = (pt.w2, pt.w2_dot);
            prop_assert!(e.w2[0] <= w2 && w2 <= e.w2[1], "W2 {w2} outside {:?} on {b:?}", e.w2);
            prop_assert!(
                e.w2_dot[0] <= w2_dot && w2_dot <= e.w2_dot[1],
                "W2dot {w2_dot} outside {:?} on {b:?}",
                e.w2_dot
            );
        }
    }
}

/// The certificate's `f64` function (the state built from known offsets, W₂'s value
/// `W₀ + (c_θ/2) o₃² + (c_q/2) o₄²`) against `verify region`'s (θ_c, q_c and W₂ recomputed
/// from the state through the change of coordinates): the identities behind the known
/// offsets hold (q_c does not depend on q, the round trip to D coordinates is exact).
#[test]
fn known_offsets_give_the_recomputed_w2_and_rate() {
    let p = problem(RegionSettings::default());
    let mut worst = [0.0f64; 2];
    for k in 0..400 {
        let s: [f64; 5] =
            std::array::from_fn(|i| ((k * 7 + i * 13) as f64 * 0.618_034).fract() * 2.0 - 1.0);
        let (w, wd) = p.sample(&s);
        let pt = p.point(&s);
        worst[0] = worst[0].max((w - pt.w2).abs() / pt.w2.abs().max(1.0));
        worst[1] = worst[1].max((wd - pt.w2_dot).abs() / pt.w2_dot.abs().max(1.0));
    }
    assert!(
        worst[0] < 1e-11 && worst[1] < 1e-9,
        "relative differences {worst:?}"
    );
}

#[test]
fn enclosures_narrow_with_the_box() {
    // The mean-value form: the width of Ẇ₂'s enclosure falls about quadratically... at
    // least linearly with the box (printed for the note).
    let p = problem(RegionSettings::default());
    let c = [0.3, -0.2, 0.4, 0.1, -0.1];
    let mut last = f64::INFINITY;
    for k in 1..=6 {
        let r = 0.5f64.powi(k + 2);
        let b = ScaledBox {
            lo: std::array::from_fn(|i| c[i] - r),
            hi: std::array::from_fn(|i| c[i] + r),
        };
        let e = p.enclose(&b);
        let wd = e.w2_dot[1] - e.w2_dot[0];
        let w = e.w2[1] - e.w2[0];
        eprintln!(
            "half-width {r:.2e}: W2 width {w:.3e}, W2dot width {wd:.3e}, by variable (h V gamma theta q eta delta) {}, inputs {:?}",
            e.w2_dot_width_by_variable.iter().map(|x| format!("{x:.2e}")).collect::<Vec<_>>().join(" "), e.inputs
        );
        assert_eq!(e.undecided, 0);
        assert!(wd < last, "{wd} after {last}");
        last = wd;
    }
}

use waverider_analysis::verify::certify::{
    branch_and_bound, certify, check_certificate, check_faces, BnbSettings, BoxEnclosure,
    Certificate, CertifyOutcome, LeafKind,
};
use waverider_analysis::verify::{verify_region, RegionBox, RegionCenter};
use waverider_interval::Interval;

/// The homogeneous-atmosphere phugoid (18)–(19) with φ(V) = φ₀ (V/V₀)² on a box of
/// (V, γ): W = ρ₀ ∫_{V₀}^{V} (Λ(v) − Λ₀) dv + g V (1 − cos γ), Ẇ = −g ρ₀ φ(V) γ sin γ,
/// enclosed by the natural interval extension (scaled directions 0 and 1; the rest pinned).
struct Phugoid {
    v0: f64,
    half: [f64; 5],
    gamma_c: f64,
}

impl Phugoid {
    const G: f64 = 9.81;
    const RHO0: f64 = 0.045;
    const PHI0: f64 = 3.0e4;
    const A: f64 = 0.07;

    fn at<T>(&self, v: T, gamma: T) -> (T, T)
    where
        T: Copy
            + std::ops::Mul<f64, Output = T>
            + std::ops::Mul<T, Output = T>
            + std::ops::Sub<T, Output = T>
            + std::ops::Add<f64, Output = T>
            + std::ops::Sub<f64, Output = T>
            + std::ops::Neg<Output = T>
            + num_dual::DualNum<Primitive = f64>,
    {
        let (a, phi0, v0) = (Self::A, Self::PHI0, self.v0);
        let lam0 = a * phi0;
        let integral = (v * v * v - v0 * v0 * v0) * (lam0 / (3.0 * v0 * v0)) - (v - v0) * lam0;
        let w = integral * Self::RHO0 + v * (-gamma.cos() + 1.0) * Self::G;
        let phi = v * v * (phi0 / (v0 * v0));
        let w_dot = -(phi * gamma * gamma.sin()) * (Self::G * Self::RHO0);
        (w, w_dot)
    }

    fn coords<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<f64, Output = T>>(
        &self,
        s: [T; 5],
    ) -> (T, T) {
        (
            s[0] * self.half[0] + self.v0,
            s[1] * self.half[1] + self.gamma_c,
        )
    }

    fn enclose(&self, b: &ScaledBox) -> BoxEnclosure {
        let s: [Interval; 5] =
            std::array::from_fn(|i| Interval::try_new(b.lo[i], b.hi[i]).unwrap());
        let ((w, wd), undecided) = waverider_interval::track_decisions(|| {
            let (v, g) = self.coords(s);
            self.at(v, g)
        });
        BoxEnclosure {
            w2: [w.lo(), w.hi()],
            w2_dot: [wd.lo(), wd.hi()],
            inputs: [[0.0; 2]; 2],
            undecided,
            w2_dot_width_by_variable: [0.0; 7],
            w2_width_by_variable: [0.0; 7],
            w2_mid: 0.5 * (w.lo() + w.hi()),
            natural_extension_only: false,
            w2_may_jump: false,
        }
    }

    fn sample(&self, s: &[f64; 5]) -> (f64, f64) {
        let (v, g) = self.coords(*s);
        self.at(v, g)
    }
}

fn run_phugoid(gamma_c_deg: f64) -> waverider_analysis::verify::certify::BnbResult {
    let p = Phugoid {
        v0: 1500.0,
        half: [20.0, 0.75f64.to_radians(), 0.0, 0.0, 0.0],
        gamma_c: gamma_c_deg.to_radians(),
    };
    let root = ScaledBox::whole(&p.half);
    let s = BnbSettings {
        c1: 0.0,
        c2: 1e12,
        max_boxes: 20_000,
        max_depth: 14,
        max_seconds: None,
    };
    branch_and_bound(root, &p.half, &s, &|b| p.enclose(b), &|x| p.sample(x))
}

#[test]
fn the_phugoid_is_certified_where_its_rate_is_negative_and_not_across_its_zero() {
    // γ ∈ [0.25°, 1.75°]: Ẇ = −gρ₀φγ sin γ < 0 on the whole box — certified.
    let away = run_phugoid(1.0);
    assert_eq!(away.outcome, CertifyOutcome::Certified, "{:?}", away.counts);
    assert_eq!(away.proven_volume_fraction, 1.0);
    assert_eq!(away.undecided_boxes, 0);
    // γ ∈ [−0.75°, 0.75°]: Ẇ = 0 on γ = 0, so no box touching it can be proven: the
    // boxes at the depth limit fail, and their centres show Ẇ ≤ 0 (overestimation at a
    // zero of Ẇ, not a violation).
    let across = run_phugoid(0.0);
    assert_eq!(across.outcome, CertifyOutcome::NotCertified);
    assert!(!across.failed.is_empty());
    assert!(across.failed.iter().all(|f| f.center_w2_dot <= 0.0));
    assert!(
        across.proven_volume_fraction > 0.9,
        "{}",
        across.proven_volume_fraction
    );
}

#[test]
fn a_shell_that_sampling_shows_violated_is_not_certified() {
    // verify region finds Ẇ₂ > 0 on the default box at (24 km, Mach 5) (the AoA-limit
    // block below the reference); a small box around the worst sample is refused, and a
    // failed box's centre shows the true violation.
    let params = VehicleParams::default_vehicle();
    let (r, _) = verify_region(&params, &at_24km_mach5(RegionSettings::default())).unwrap();
    let w = &r.worst;
    assert!(w.w2_dot > 0.0, "the sampled violation");
    let region = RegionSettings {
        center: RegionCenter {
            altitude_m: w.altitude_m - 24_000.0,
            speed_mps: w.speed_mps - 1500.0,
            gamma_deg: w.gamma_d_deg,
            theta_deg: w.theta_offset_deg,
            q_deg_s: w.q_offset_deg_s,
        },
        half_widths: RegionBox {
            altitude_m: 20.0,
            speed_mps: 1.5,
            gamma_deg: 0.02,
            theta_deg: 0.02,
            q_deg_s: 0.05,
        },
        ..RegionSettings::default()
    };
    let bnb = BnbSettings {
        c1: 0.0,
        c2: 1e9,
        max_boxes: 4000,
        max_depth: 6,
        max_seconds: None,
    };
    let c = certify(&params, &at_24km_mach5(region), 0.0, &bnb).unwrap();
    assert_ne!(c.result.outcome, CertifyOutcome::Certified);
    assert!(
        c.result.failed.iter().any(|f| f.center_w2_dot > 0.0),
        "a failed box shows the violation: {:?}",
        c.result.failed.first()
    );
}

#[test]
fn check_certificate_accepts_the_leaves_and_rejects_an_altered_one() {
    let params = VehicleParams::default_vehicle();
    let bnb = BnbSettings {
        c1: 3.6,
        c2: 7.3,
        max_boxes: 6000,
        max_depth: 30,
        max_seconds: None,
    };
    let c = certify(
        &params,
        &at_24km_mach5(RegionSettings::default()),
        0.0,
        &bnb,
    )
    .unwrap();
    assert!(c.result.counts[0] > 0, "some leaves are outside the shell");
    let ok = check_certificate(&params, &c).unwrap();
    assert_eq!(ok.problem, None);
    // A leaf moved: the leaves no longer tile the box.
    let mut moved = c.clone();
    let i = moved
        .result
        .leaves
        .iter()
        .position(|l| l.kind == LeafKind::Outside)
        .unwrap();
    moved.result.leaves[i].scaled.lo[0] += 1e-3;
    assert!(check_certificate(&params, &moved)
        .unwrap()
        .problem
        .is_some());
    // A leaf's claim changed: its re-evaluation contradicts it.
    let mut lied = c.clone();
    lied.result.leaves[i].kind = LeafKind::Proven;
    let why = check_certificate(&params, &lied).unwrap().problem.unwrap();
    assert!(why.contains("re-evaluates"), "{why}");

    // The file holds the bisection tree: read back, it rebuilds every leaf's box bit for
    // bit and the same claims (in preorder instead of the branch and bound's order), and
    // the re-check holds.
    let key = |l: &waverider_analysis::verify::certify::Leaf| {
        (
            l.scaled.lo.map(f64::to_bits),
            l.scaled.hi.map(f64::to_bits),
            l.kind as u8,
        )
    };
    let mut made: Vec<_> = c.result.leaves.iter().map(key).collect();
    made.sort();
    let text = serde_json::to_string(&c).unwrap();
    let back: waverider_analysis::verify::certify::Certificate =
        serde_json::from_str(&text).unwrap();
    let mut read: Vec<_> = back.result.leaves.iter().map(key).collect();
    read.sort();
    assert_eq!(read, made);
    assert_eq!(check_certificate(&params, &back).unwrap().problem, None);
    let nodes = &back.result.tree.as_ref().unwrap().nodes;
    assert_eq!(nodes.len(), 2 * c.result.leaves.len() - 1, "a binary tree");
    // About one byte a node, against the first format's box and enclosure per leaf.
    let mut v1: serde_json::Value = serde_json::from_str(&text).unwrap();
    v1["format"] = "waverider-certificate-1".into();
    v1["result"].as_object_mut().unwrap().remove("tree");
    v1["result"]["leaves"] = serde_json::to_value(&c.result.leaves).unwrap();
    let v1_text = serde_json::to_string(&v1).unwrap();
    assert!(
        text.len() * 20 < v1_text.len(),
        "{} vs {} bytes",
        text.len(),
        v1_text.len()
    );
    // The first format is still read and re-checked.
    let old: waverider_analysis::verify::certify::Certificate =
        serde_json::from_str(&v1_text).unwrap();
    assert_eq!(old.result.leaves, c.result.leaves);
    assert_eq!(check_certificate(&params, &old).unwrap().problem, None);
}

#[test]
fn the_face_check_proves_the_sublevel_set_inside_the_box_only_when_it_is() {
    // The phugoid's W (18) on V₀ ± 20 m/s, γ ± 0.75°: on the faces V = V₀ ± 20 it is
    // about ρ₀ Λ₀ ΔV²/V₀ = 0.045 · 2100 · 400 / 1500 ≈ 25 (plus a γ term ≥ 0), on the faces
    // γ = ±0.75° at least g V (1 − cos 0.75°) ≈ 9.81 · 1480 · 8.6e-5 ≈ 1.24: so W > 1 on
    // every face (the sublevel set {W ≤ 1} lies inside the box) and not W > 100.
    let p = Phugoid {
        v0: 1500.0,
        half: [20.0, 0.75f64.to_radians(), 0.0, 0.0, 0.0],
        gamma_c: 0.0,
    };
    let root = ScaledBox::whole(&p.half);
    let (w_face_gamma, _) = p.sample(&[0.0, 1.0, 0.0, 0.0, 0.0]);
    assert!(w_face_gamma > 1.0 && w_face_gamma < 100.0, "{w_face_gamma}");
    let s = |c2: f64| BnbSettings {
        c1: 0.0,
        c2,
        max_boxes: 20_000,
        max_depth: 16,
        max_seconds: None,
    };
    let inside = check_faces(root, &p.half, &s(1.0), &|b| p.enclose(b));
    assert!(inside.proven, "{inside:?}");
    let beyond = check_faces(root, &p.half, &s(100.0), &|b| p.enclose(b));
    assert!(!beyond.proven);
    let (b, w) = beyond.failed.unwrap();
    assert!(
        w[0] <= 100.0,
        "the failed face box {b:?} really reaches below c2: {w:?}"
    );
}

/// The saturations as a bit set (η, AoA, pitch, δ).
fn saturation_bits(s: &waverider_design::Saturations) -> u8 {
    u8::from(s.eta) | u8::from(s.alpha) << 1 | u8::from(s.pitch) << 2 | u8::from(s.delta) << 3
}

#[test]
fn enclosures_hold_on_boxes_aimed_at_every_switch_of_the_law() {
    // Along random segments of the default box, the points where a saturation of the law
    // switches (η, the AoA bound on θ_c, k_θ(θ − θ_c) at ±q̄, δ) are found by bisection of
    // the f64 flags; a small box around each switch straddles it, and its enclosure must
    // contain W₂ and Ẇ₂ at points on both sides. Every saturation that switches inside the
    // box is hit; the test says which (δ never saturates in this box: the law keeps the
    // elevator within its limits there).
    // The default box, and one with wide attitude and pitch-rate offsets, where the pitch
    // saturation (k_θ |θ − θ_c| > q̄) and the elevator limits are reached too.
    let wide = RegionSettings {
        half_widths: RegionBox {
            theta_deg: 8.0,
            q_deg_s: 40.0,
            ..RegionBox::default()
        },
        ..RegionSettings::default()
    };
    let mut rng = waverider_analysis::montecarlo::SplitMix64::new(17);
    let mut uniform = || 2.0 * rng.uniform() - 1.0;
    let mut hit = [0usize; 4];
    let mut checked = 0;
    let problems = [problem(RegionSettings::default()), problem(wide)];
    for p in problems.iter().flat_map(|p| std::iter::repeat_n(p, 300)) {
        let a: [f64; 5] = std::array::from_fn(|_| uniform());
        let b: [f64; 5] = std::array::from_fn(|_| uniform());
        let at = |t: f64| -> [f64; 5] { std::array::from_fn(|i| a[i] + t * (b[i] - a[i])) };
        let (fa, fb) = (
            saturation_bits(&p.point(&a).saturations),
            saturation_bits(&p.point(&b).saturations),
        );
        if fa == fb {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..40 {
            let m = 0.5 * (lo + hi);
            if saturation_bits(&p.point(&at(m)).saturations) == fa {
                lo = m;
            } else {
                hi = m;
            }
        }
        let switched = fa ^ saturation_bits(&p.point(&at(hi)).saturations);
        let c = at(0.5 * (lo + hi));
        let w = 10f64.powf(-4.0 + 2.0 * (0.5 + 0.5 * uniform()));
        let bx = ScaledBox {
            lo: std::array::from_fn(|i| (c[i] - w).max(-1.0)),
            hi: std::array::from_fn(|i| (c[i] + w).min(1.0)),
        };
        let e = p.enclose(&bx);
        assert_eq!(e.undecided, 0, "an undecided branch on a switch box {bx:?}");
        // Points on both sides of the switch, along the segment, and random ones.
        let mut points = vec![at(lo), at(hi)];
        for _ in 0..4 {
            points.push(std::array::from_fn(|i| c[i] + w * uniform()));
        }
        for s in points
            .iter()
            .map(|s| -> [f64; 5] { std::array::from_fn(|i| s[i].clamp(bx.lo[i], bx.hi[i])) })
        {
            let pt = p.point(&s);
            let (w2, w2_dot) = (pt.w2, pt.w2_dot);
            assert!(
                e.w2[0] <= w2 && w2 <= e.w2[1],
                "W2 {w2} outside {:?} on {bx:?}",
                e.w2
            );
            assert!(
                e.w2_dot[0] <= w2_dot && w2_dot <= e.w2_dot[1],
                "W2dot {w2_dot} outside {:?} on {bx:?} (inputs converged: {}, saturations {:?}, inputs enclosure {:?})",
                e.w2_dot, pt.inputs_converged, pt.saturations, e.inputs
            );
        }
        for (k, h) in hit.iter_mut().enumerate() {
            *h += usize::from(switched & (1 << k) != 0);
        }
        checked += 1;
    }
    eprintln!("switch boxes checked: {checked}; switches of eta, alpha, pitch, delta: {hit:?}");
    assert!(
        hit.iter().all(|&h| h > 0),
        "every saturation's switch was straddled: {hit:?}"
    );
}

/// The tiling check rebuilds a bisection tree from its leaves whatever rule chose the
/// directions: random trees (random directions and depths) pass; a missing, duplicated,
/// moved or overlapping leaf is named.
#[test]
fn tiling_is_checked_for_any_split_rule() {
    use waverider_analysis::verify::certify::{tiling_problem, Leaf};
    let half = [1.0, 1.0, 1.0, 0.0, 1.0];
    let root = ScaledBox::whole(&half);
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for _ in 0..20 {
        let mut leaves = Vec::new();
        let mut stack = vec![(root, 0usize)];
        while let Some((b, d)) = stack.pop() {
            if d >= 2 && (next() % 3 == 0 || d >= 9) {
                leaves.push(Leaf {
                    scaled: b,
                    kind: LeafKind::Outside,
                    enclosure: None,
                });
            } else {
                let free = [0usize, 1, 2, 4];
                let i = free[(next() % 4) as usize];
                stack.extend(b.split(i).map(|c| (c, d + 1)));
            }
        }
        assert_eq!(
            tiling_problem(root, 30, &leaves),
            None,
            "{} leaves",
            leaves.len()
        );
        assert!(tiling_problem(root, 5, &leaves).is_some(), "depth limit");
        let k = (next() as usize) % leaves.len();
        let mut missing = leaves.clone();
        missing.remove(k);
        assert!(tiling_problem(root, 30, &missing).is_some(), "missing leaf");
        let mut twice = leaves.clone();
        twice.push(leaves[k]);
        assert!(
            tiling_problem(root, 30, &twice).is_some(),
            "duplicated leaf"
        );
        let mut moved = leaves.clone();
        moved[k].scaled.lo[0] += 1e-3;
        assert!(tiling_problem(root, 30, &moved).is_some(), "moved leaf");
        let mut overlap = leaves.clone();
        overlap.push(Leaf {
            scaled: ScaledBox {
                lo: [-0.1, -0.1, -0.1, 0.0, -0.1],
                hi: [0.1, 0.1, 0.1, 0.0, 0.1],
            },
            kind: LeafKind::Outside,
            enclosure: None,
        });
        assert!(
            tiling_problem(root, 30, &overlap).is_some(),
            "overlapping leaf"
        );
    }
}

/// A small box across the AoA saturation's switch (at h = h₀, V = V₀ the AoA command
/// θ₀ − (1 + k_γ) γ_D reaches 8° at γ_D* = (θ₀ − 8°)/3): Ẇ₂ < 0 on both sides, but W₂ jumps
/// there (q_c carries θ̇_c), so the box is never proven; the same box moved off the switch is.
#[test]
fn a_box_across_the_aoa_switch_is_not_proven_even_where_the_rate_is_negative() {
    let params = VehicleParams::default_vehicle();
    let theta0_deg = problem(RegionSettings::default()).point(&[0.0; 5]).state[3].to_degrees();
    let gamma_switch_deg = (theta0_deg - 8.0) / 3.0;
    let at = |gamma_deg: f64| RegionSettings {
        center: RegionCenter {
            gamma_deg,
            ..RegionCenter::default()
        },
        half_widths: RegionBox {
            altitude_m: 5.0,
            speed_mps: 0.5,
            gamma_deg: 0.01,
            theta_deg: 0.01,
            q_deg_s: 0.02,
        },
        ..RegionSettings::default()
    };
    let bnb = BnbSettings {
        c1: 0.0,
        c2: 1e9,
        max_boxes: 2000,
        max_depth: 5,
        max_seconds: None,
    };
    let run =
        |region: &RegionSettings| certify(&params, &at_24km_mach5(*region), 0.0, &bnb).unwrap();
    let across = at(gamma_switch_deg);
    let p = problem(across);
    let sides = [
        p.point(&[0.0, 0.0, -1.0, 0.0, 0.0]),
        p.point(&[0.0, 0.0, 1.0, 0.0, 0.0]),
    ];
    assert!(
        sides[0].saturations.alpha && !sides[1].saturations.alpha,
        "the box spans the switch"
    );
    assert!(sides.iter().all(|s| s.w2_dot < 0.0), "Ẇ₂ < 0 on both sides");
    let c = run(&across);
    assert_eq!(c.result.outcome, CertifyOutcome::NotCertified);
    assert!(!c.result.failed.is_empty());
    assert!(c
        .result
        .failed
        .iter()
        .all(|f| f.enclosure.w2_may_jump && f.center_w2_dot < 0.0));
    let off = run(&at(gamma_switch_deg + 0.05));
    assert_eq!(off.result.outcome, CertifyOutcome::Certified);
}

/// Enclosures that overflowed (±∞) or have no value (NaN) survive a JSON round trip, which
/// has no such numbers: a certificate with them can be read back and re-checked.
#[test]
fn non_finite_enclosure_bounds_round_trip_through_json() {
    let e = BoxEnclosure {
        w2: [74.1, 656.5],
        w2_dot: [f64::NEG_INFINITY, f64::INFINITY],
        inputs: [[0.0, 1.0], [f64::NAN, 0.4]],
        undecided: 0,
        w2_dot_width_by_variable: [f64::INFINITY, 1.0, 0.0, 2.0, 3.0, 0.0, 0.0],
        w2_width_by_variable: [0.5; 7],
        w2_mid: f64::NAN,
        natural_extension_only: true,
        w2_may_jump: false,
    };
    let text = serde_json::to_string(&e).unwrap();
    assert!(
        text.contains("\"-inf\"") && text.contains("\"inf\"") && text.contains("\"nan\""),
        "{text}"
    );
    let back: BoxEnclosure = serde_json::from_str(&text).unwrap();
    assert_eq!(back.w2, e.w2);
    assert_eq!(back.w2_dot, e.w2_dot);
    assert!(back.inputs[1][0].is_nan() && back.inputs[1][1] == 0.4 && back.w2_mid.is_nan());
    assert_eq!(back.w2_dot_width_by_variable, e.w2_dot_width_by_variable);
    assert!(serde_json::from_str::<BoxEnclosure>(&text.replace("\"-inf\"", "\"minus\"")).is_err());
}

/// The smear rule: the direction that adds most width to the enclosure that failed — W's
/// when the box's midpoint lies outside the shell, Ẇ's when inside — never a pinned
/// direction; the widest one when no width is usable.
#[test]
fn the_split_follows_the_enclosure_that_failed() {
    use waverider_analysis::verify::certify::split_direction;
    let b = ScaledBox {
        lo: [-1.0, -1.0, -1.0, 0.0, -1.0],
        hi: [1.0, 1.0, 1.0, 0.0, 0.5],
    };
    let s = BnbSettings {
        c1: 1.0,
        c2: 2.0,
        max_boxes: 1,
        max_depth: 1,
        max_seconds: None,
    };
    let mut e = BoxEnclosure {
        w2: [0.5, 3.0],
        w2_dot: [-1.0, 1.0],
        inputs: [[0.0, 1.0], [0.0, 0.1]],
        undecided: 0,
        w2_dot_width_by_variable: [0.1, 0.2, 5.0, 0.0, 0.3, 9.0, 9.0],
        w2_width_by_variable: [0.1, 4.0, 0.2, 7.0, 0.3, 9.0, 9.0],
        w2_mid: 1.5,
        natural_extension_only: false,
        w2_may_jump: false,
    };
    // Midpoint in the shell: Ẇ's widths; the inputs (5, 6) are not box directions.
    assert_eq!(split_direction(&b, &e, &s), 2);
    // Midpoint outside: W's widths, but direction 3 is pinned (zero width).
    e.w2_mid = 2.5;
    assert_eq!(split_direction(&b, &e, &s), 1);
    // No usable widths (an undecided box): the widest direction.
    e.w2_width_by_variable = [f64::INFINITY; 7];
    assert_eq!(split_direction(&b, &e, &s), b.widest());
}

/// The second-order form on boxes of the 5-D shell of the strict function (τ = 3 s): boxes
/// around points where W = 1, of half-widths 1/80 and 1/40 of the box, where the
/// first-order forms leave Ẇ's sign open. The enclosure contains the `f64` values (inputs
/// at the fixed point solved at each point; that function is checked against
/// `verify region`'s above) at the corners and at random points, and proves Ẇ < 0 on boxes that the first-order forms alone cannot (the
/// sampled Ẇ is negative all over them).
#[test]
fn the_second_order_form_proves_shell_boxes_the_first_order_forms_leave_open() {
    let mk = || {
        CertifyProblem::new(
            &VehicleParams::default_vehicle(),
            &at_24km_mach5(RegionSettings::default()),
            3.0,
        )
        .unwrap()
    };
    let (p2, p1) = (mk(), mk().first_order_only());
    let mut rng = waverider_analysis::montecarlo::SplitMix64::new(29);
    let mut uniform = || 2.0 * rng.uniform() - 1.0;
    let (mut open_first, mut proven_second, mut boxes) = (0, 0, 0);
    let mut worst_ratio = 0.0f64;
    for _ in 0..6 {
        let dir: [f64; 5] = std::array::from_fn(|_| uniform());
        let (mut lo, mut hi) = (0.0, 1.0);
        if p2.sample(&dir).0 < 1.0 {
            continue;
        }
        for _ in 0..40 {
            let t = 0.5 * (lo + hi);
            if p2.sample(&dir.map(|d| d * t)).0 < 1.0 {
                lo = t;
            } else {
                hi = t;
            }
        }
        let c = dir.map(|d| d * lo);
        for r in [1.0 / 80.0, 1.0 / 40.0] {
            let b = ScaledBox {
                lo: std::array::from_fn(|i| (c[i] - r).max(-1.0)),
                hi: std::array::from_fn(|i| (c[i] + r).min(1.0)),
            };
            let (e1, e2) = (p1.enclose(&b), p2.enclose(&b));
            assert_eq!(e2.undecided, 0);
            boxes += 1;
            let mut points: Vec<[f64; 5]> = (0..32)
                .map(|k| std::array::from_fn(|i| if k >> i & 1 == 0 { b.lo[i] } else { b.hi[i] }))
                .collect();
            points.extend((0..16).map(|_| {
                std::array::from_fn(|i| b.lo[i] + 0.5 * (uniform() + 1.0) * (b.hi[i] - b.lo[i]))
            }));
            let mut rate_max = f64::NEG_INFINITY;
            for s in &points {
                let (w, wd) = p2.sample(s);
                rate_max = rate_max.max(wd);
                assert!(
                    e2.w2[0] <= w && w <= e2.w2[1],
                    "W {w} outside {:?} on {b:?}",
                    e2.w2
                );
                assert!(
                    e2.w2_dot[0] <= wd && wd <= e2.w2_dot[1],
                    "Wdot {wd} outside {:?} on {b:?}",
                    e2.w2_dot
                );
            }
            let width = |e: &BoxEnclosure| e.w2_dot[1] - e.w2_dot[0];
            worst_ratio = worst_ratio.max(width(&e2) / width(&e1));
            if e1.w2_dot[1] >= 0.0 {
                open_first += 1;
                if e2.w2_dot[1] < 0.0 {
                    proven_second += 1;
                    assert!(rate_max < 0.0);
                }
            }
            eprintln!(
                "half-width {r:.4}: first-order Wdot {:?}, second-order {:?}, sampled max {rate_max:.3}",
                e1.w2_dot, e2.w2_dot
            );
        }
    }
    eprintln!("{boxes} boxes: {open_first} left open by the first-order forms, {proven_second} of them proven by the second-order form");
    assert!(boxes >= 6, "{boxes}");
    assert!(proven_second >= 3, "{proven_second} of {open_first}");
    assert!(
        worst_ratio < 0.4,
        "second-order width / first-order width up to {worst_ratio}"
    );
}

/// The strict function W₂ + τ k_h (h − h₀) V₀ sin γ_D (τ = 3 s) on the default box with
/// θ = θ_c and q = q_c pinned (h, V, γ_D free), the shell 0.18 ≤ W ≤ 1.8 below the first AoA
/// saturation: certified, {W ≤ 1.8} inside the box (faces proven), and re-checked from the
/// certificate alone. The same leaves read as a certificate of the paper's W₂ (τ = 0) are a
/// different claim and must fail the re-check. (Moved here from the CLI's tests: the physics
/// is the library's.)
#[test]
fn the_strict_function_is_certified_on_the_altitude_speed_gamma_box() {
    let params = VehicleParams::default_vehicle();
    let point = OperatingPoint::new(&params, 24_000.0, 5.0, None);
    let region = RegionSettings {
        half_widths: RegionBox {
            theta_deg: 0.0,
            q_deg_s: 0.0,
            ..RegionBox::default()
        },
        ..RegionSettings::default()
    };
    let spec = RegionProblem::new(point, Gains::default()).with_settings(region);
    let p = CertifyProblem::new(&params, &spec, 3.0).unwrap();
    let shell = p.shell(None, Some(1.8)).unwrap();
    // c₁ defaults to c₂/10; no level set is computed when c₂ is given.
    assert_eq!(
        (shell.c1, shell.c2, shell.level_set_c),
        (0.1 * 1.8, 1.8, None)
    );
    let bnb = BnbSettings {
        c1: shell.c1,
        c2: shell.c2,
        max_boxes: 1_000_000,
        max_depth: 60,
        max_seconds: None,
    };
    let cert = p.certify(&bnb).unwrap();
    assert_eq!(cert.result.outcome, CertifyOutcome::Certified);
    assert!(
        cert.faces.as_ref().is_some_and(|f| f.proven),
        "{:?}",
        cert.faces
    );
    // No proven box contains a switch of θ_c, so the switches found along rays (in the same
    // box) lie outside the shell: W there above c₂ (the inner shell W < c₁ is far from the
    // AoA limits and h̄).
    let switch = shell
        .first_switch_w
        .expect("a switch of theta_c inside the box");
    assert!(switch > 1.8, "first switch of theta_c at W = {switch}");
    assert_eq!(check_certificate(&params, &cert).unwrap().problem, None);
    // The re-check's face check (W's own enclosure first, `enclose_face`) proves what the
    // certification's did, and not a sublevel set that leaves the box: at the centre of the
    // face h = h₀ + 2000 m, W takes a value below c₂ = twice that value.
    let root = p.whole();
    let half = p.spec().region.half_widths.si();
    let again = check_faces(root, &half, &bnb, &|b| p.enclose_face(b, bnb.c1, bnb.c2));
    assert!(again.proven, "{again:?}");
    let (w_face, _) = p.sample(&[1.0, 0.0, 0.0, 0.0, 0.0]);
    let far = BnbSettings {
        c2: 2.0 * w_face,
        max_depth: 8,
        ..bnb
    };
    let beyond = check_faces(root, &half, &far, &|b| p.enclose_face(b, far.c1, far.c2));
    assert!(!beyond.proven, "{beyond:?}");
    let as_w2 = Certificate {
        cross_time_s: 0.0,
        ..cert
    };
    let bad = check_certificate(&params, &as_w2).unwrap();
    assert!(bad.problem.is_some(), "the leaves do not certify W2 itself");
}

/// The default shell on `verify region`'s default box: c₂ is the region check's level set,
/// capped at 0.75 of the lowest W at a switch of θ_c, and c₁ = c₂/10 (the policy the CLI's
/// plain `verify certify` uses), recomputed here from its parts.
#[test]
fn the_default_shell_is_the_level_set_below_the_first_switch() {
    let params = VehicleParams::default_vehicle();
    let point = OperatingPoint::new(&params, 24_000.0, 5.0, None);
    let spec = RegionProblem::new(point, Gains::default());
    let p = CertifyProblem::new(&params, &spec, 3.0).unwrap();
    let shell = p.shell(None, None).unwrap();
    let (region, _) = verify_region(&params, &spec).unwrap();
    let level = region.level_set_c.expect("the box contains the reference");
    assert_eq!(shell.level_set_c, Some(level));
    let switch = p.first_switch_level(waverider_analysis::verify::certify::SWITCH_RAYS);
    assert_eq!(shell.first_switch_w, switch);
    let want = switch.map_or(level, |w| level.min(0.75 * w));
    assert_eq!(shell.c2, want);
    assert_eq!(shell.c1, 0.1 * want);
    // The README's figures for this box: c₂ = 1.82862 below the first switch at W = 2.43817
    // (0.75 × 2.43817 = 1.82863, so the cap is what sets c₂).
    assert!((shell.c2 - 1.82862).abs() < 1e-4, "{shell:?}");
    // A box that does not contain the reference has no level set: c₂ must be given.
    let away = spec.with_settings(RegionSettings {
        center: RegionCenter {
            altitude_m: 5000.0,
            ..RegionCenter::default()
        },
        ..RegionSettings::default()
    });
    let e = CertifyProblem::new(&params, &away, 3.0)
        .unwrap()
        .shell(None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("c2") && e.contains("give c2"), "{e}");
}
