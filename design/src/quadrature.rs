//! Gauss–Legendre quadrature with nodes scaled to the limits, so that an integral with a
//! variable limit stays differentiable by dual numbers:
//! `∫_a^b f(s) ds ≈ (b−a)/2 Σ wᵢ f((b−a)/2 xᵢ + (a+b)/2)`.

use num_dual::DualNum;

/// Nodes of the 8-point Gauss–Legendre rule on [−1, 1] (exact for degree ≤ 15).
const NODES: [f64; 8] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
/// Weights of the 8-point rule.
const WEIGHTS: [f64; 8] = [
    0.101_228_536_290_376_3,
    0.222_381_034_453_374_5,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// `∫_a^b f(s) ds` by 8-point Gauss–Legendre with nodes scaled to `[a, b]` (a, b may be duals).
#[inline]
pub fn gauss_legendre<D: DualNum<Primitive = f64> + Copy>(a: D, b: D, f: impl Fn(D) -> D) -> D {
    let half = (b - a) * 0.5;
    let mid = (a + b) * 0.5;
    let mut sum = D::zero();
    for (x, w) in NODES.iter().zip(WEIGHTS.iter()) {
        sum += f(half * *x + mid) * *w;
    }
    sum * half
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{first_derivative, Dual64};

    #[test]
    fn exact_for_polynomials_up_to_degree_15() {
        for k in 0..=15 {
            let exact = (2.0f64.powi(k + 1) - (-1.0f64).powi(k + 1)) / (k + 1) as f64;
            let gl = gauss_legendre(-1.0, 2.0, |s: f64| s.powi(k));
            assert!(
                (gl - exact).abs() < 1e-13 * exact.abs().max(1.0),
                "degree {k}"
            );
        }
    }

    #[test]
    fn derivative_with_respect_to_the_limit_is_the_integrand() {
        // d/db ∫_a^b f = f(b) holds exactly for the rule on polynomials of degree ≤ 14.
        let f = |s: Dual64| s * s * s - s * 2.0 + 1.0;
        let (_, d) = first_derivative(|b| gauss_legendre(Dual64::from(0.3), b, f), 1.7);
        let fb = 1.7f64.powi(3) - 3.4 + 1.0;
        assert!((d - fb).abs() < 1e-13);
    }
}
