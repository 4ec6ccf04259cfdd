//! Aerodynamic coefficients: the control-oriented model (4)–(6) and the truth model's tables.
//!
//! Design (control-oriented) model, per rad:
//!
//! ```text
//! C_L = C_L0 + C_Lα α + C_Lδ δ
//! C_D = C_D0 + C_Dl C_L²
//! C_m = C_m00 + C_mα α + C_mδ δ + C_mq q l_ref/(2V)
//! L = q̄ S_ref S(V) C_L,   D = q̄ S_ref S(V) C_D,   M_y = q̄ S_ref l_ref C_m
//! ```
//!
//! Truth model: tables of `C_L(α,δ,M)`, `C_D(α,δ,M)` (similitude factor included) and the
//! static moment `C_m,s(α,δ,M)` generated on a grid from
//!
//! ```text
//! C_L,lin = C_L0 + C_Lα α + C_Lδ δ
//! C_L  = S(V) (C_L,lin + k_L α|α|)
//! C_D  = S(V) (C_D0 + C_Dl C_L,lin² + k_D δ²)
//! C_m,s = C_m00 + C_mα α + k_m α|α| + C_mδ δ + k_mδ δ²
//! ```
//!
//! and interpolated trilinearly on dual numbers: the cell is located from `.re()`, the weights
//! are computed as `D`, so the derivative of the interpolant is exact. Outside the grid the
//! boundary cell is extrapolated linearly (the domain check is the caller's job).

use crate::atmosphere::Environment;
use crate::params::{AeroParams, TableGrid, TruthParams};
use num_dual::DualNum;

/// Design-model lift coefficient `C_L = C_L0 + C_Lα α + C_Lδ δ`.
#[inline]
pub fn design_lift_coefficient<D: DualNum<Primitive = f64> + Copy>(
    a: &AeroParams,
    alpha: D,
    delta: D,
) -> D {
    alpha * a.cl_alpha + delta * a.cl_delta + a.cl0
}

/// Design-model drag coefficient `C_D = C_D0 + C_Dl C_L²`.
#[inline]
pub fn design_drag_coefficient<D: DualNum<Primitive = f64> + Copy>(
    a: &AeroParams,
    alpha: D,
    delta: D,
) -> D {
    let cl = design_lift_coefficient(a, alpha, delta);
    cl * cl * a.cd_lift + a.cd0
}

/// Design-model static moment `C_m0(α) + C_mδ δ` (without pitch damping).
#[inline]
pub fn design_static_moment_coefficient<D: DualNum<Primitive = f64> + Copy>(
    a: &AeroParams,
    alpha: D,
    delta: D,
) -> D {
    alpha * a.cm_alpha + delta * a.cm_delta + a.cm0
}

/// Pitch-damping part of the moment coefficient, `C_mq q l_ref / (2V)`, from `1/V` (the hot
/// paths share the reciprocal with the rigid body).
#[inline]
pub fn pitch_damping_coefficient<D: DualNum<Primitive = f64> + Copy>(
    cm_q: f64,
    q: D,
    inv_speed: D,
    reference_length_m: f64,
) -> D {
    q * inv_speed * (cm_q * reference_length_m * 0.5)
}

/// The truth model's generating formulas: `[C_L, C_D, C_m,s]` at (α, δ, M).
/// Used to fill the tables; the simulator itself only reads the tables.
pub fn truth_coefficient_formulas<D: DualNum<Primitive = f64> + Copy>(
    a: &AeroParams,
    t: &TruthParams,
    env: &Environment,
    alpha: D,
    delta: D,
    mach: D,
) -> [D; 3] {
    let s = (mach * env.similitude_mach_slope + env.similitude_offset).recip();
    let cl_lin = design_lift_coefficient(a, alpha, delta);
    let a_abs_a = alpha * alpha.abs();
    let cl = s * (cl_lin + a_abs_a * t.lift_alpha_abs_alpha);
    let cd = s * (cl_lin * cl_lin * a.cd_lift + delta * delta * t.drag_delta_sq + a.cd0);
    let cm = alpha * a.cm_alpha
        + a_abs_a * t.moment_alpha_abs_alpha
        + delta * a.cm_delta
        + delta * delta * t.moment_delta_sq
        + a.cm0;
    [cl, cd, cm]
}

/// One axis of a table: its nodes, the inverse spacing of each cell, and a fast path when
/// the nodes are evenly spaced.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    nodes: Vec<f64>,
    inv_spacing: Vec<f64>,
    /// `(x₀, 1/h)` when the grid is uniform (to 1e-9 of a cell).
    uniform: Option<(f64, f64)>,
}

impl Axis {
    fn new(nodes: Vec<f64>) -> Axis {
        let inv_spacing: Vec<f64> = nodes.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let n = nodes.len();
        let h = (nodes[n - 1] - nodes[0]) / (n - 1) as f64;
        let uniform = nodes
            .iter()
            .enumerate()
            .all(|(i, &x)| (x - (nodes[0] + i as f64 * h)).abs() <= 1e-9 * h)
            .then_some((nodes[0], 1.0 / h));
        Axis {
            nodes,
            inv_spacing,
            uniform,
        }
    }

    /// Index of the cell `[x_i, x_{i+1}]` containing `x` (boundary cells outside the grid).
    #[inline(always)]
    fn locate(&self, x: f64) -> usize {
        let last = self.nodes.len() - 2;
        match self.uniform {
            Some((x0, inv_h)) => {
                // Truncation is the floor for non-negative values (and avoids a libm call).
                let guess = (x - x0) * inv_h;
                let mut i = if guess >= 0.0 {
                    (guess as usize).min(last)
                } else {
                    0
                };
                // Rounding at a node: settle on the cell whose lower node is <= x.
                if i > 0 && x < self.nodes[i] {
                    i -= 1;
                } else if i < last && x >= self.nodes[i + 1] {
                    i += 1;
                }
                i
            }
            None => self.nodes.partition_point(|&g| g <= x).clamp(1, last + 1) - 1,
        }
    }

    /// Cell index and the local coordinate `t = (x − x_i)/(x_{i+1} − x_i)` as `D`.
    #[inline(always)]
    fn weight<D: DualNum<Primitive = f64> + Copy>(&self, x: D) -> (usize, D) {
        let i = self.locate(x.re());
        (i, (x - self.nodes[i]) * self.inv_spacing[i])
    }
}

/// Trilinear tables of `[C_L, C_D, C_m,s]` over (α rad, δ rad, M), node-major.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroTables {
    alpha: Axis,
    delta: Axis,
    mach: Axis,
    /// `values[(i·n_δ + j)·n_M + k] = [C_L, C_D, C_m,s]` at (α_i, δ_j, M_k).
    values: Vec<[f64; 3]>,
}

impl AeroTables {
    /// Generates the tables from the truth formulas on `grid` (degrees converted to rad).
    pub fn generate(
        aero: &AeroParams,
        truth: &TruthParams,
        env: &Environment,
        grid: &TableGrid,
    ) -> AeroTables {
        let alpha_rad: Vec<f64> = grid.alpha_deg.iter().map(|d| d.to_radians()).collect();
        let delta_rad: Vec<f64> = grid.delta_deg.iter().map(|d| d.to_radians()).collect();
        let mach = grid.mach.clone();
        let mut values = Vec::with_capacity(alpha_rad.len() * delta_rad.len() * mach.len());
        for &a in &alpha_rad {
            for &d in &delta_rad {
                for &m in &mach {
                    values.push(truth_coefficient_formulas(aero, truth, env, a, d, m));
                }
            }
        }
        AeroTables {
            alpha: Axis::new(alpha_rad),
            delta: Axis::new(delta_rad),
            mach: Axis::new(mach),
            values,
        }
    }

    /// Grid nodes: (α rad, δ rad, Mach).
    pub fn grid(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.alpha.nodes, &self.delta.nodes, &self.mach.nodes)
    }

    /// Range covered by the tables: ((α_min, α_max) rad, (δ_min, δ_max) rad, (M_min, M_max)).
    pub fn domain(&self) -> [(f64, f64); 3] {
        let r = |g: &[f64]| (g[0], g[g.len() - 1]);
        [
            r(&self.alpha.nodes),
            r(&self.delta.nodes),
            r(&self.mach.nodes),
        ]
    }

    /// Trilinear interpolation of `[C_L, C_D, C_m,s]` at (α rad, δ rad, M), exact derivative
    /// of the interpolant for dual arguments.
    #[inline]
    pub fn lookup<D: DualNum<Primitive = f64> + Copy>(
        &self,
        alpha: D,
        delta: D,
        mach: D,
    ) -> [D; 3] {
        let (i, ta) = self.alpha.weight(alpha);
        let (j, td) = self.delta.weight(delta);
        let (k, tm) = self.mach.weight(mach);
        let nm = self.mach.nodes.len();
        let nd = self.delta.nodes.len();
        // Interpolate along Mach between f64 node pairs, then along δ, then α, all in D.
        let mut along_alpha = [[D::zero(); 3]; 2];
        for (ia, slot) in along_alpha.iter_mut().enumerate() {
            let base = ((i + ia) * nd + j) * nm + k;
            // One bounds check for the four corners (δ_j, δ_j+1) × (M_k, M_k+1).
            let cell = &self.values[base..base + nm + 2];
            let (c00, c01) = (&cell[0], &cell[1]);
            let (c10, c11) = (&cell[nm], &cell[nm + 1]);
            for c in 0..3 {
                let lo = tm * (c01[c] - c00[c]) + c00[c];
                let hi = tm * (c11[c] - c10[c]) + c10[c];
                slot[c] = td * (hi - lo) + lo;
            }
        }
        let mut out = [D::zero(); 3];
        for c in 0..3 {
            out[c] = ta * (along_alpha[1][c] - along_alpha[0][c]) + along_alpha[0][c];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VehicleParams;
    use num_dual::{first_derivative, Dual64};
    use proptest::prelude::*;

    fn fixture() -> (VehicleParams, AeroTables) {
        let p = VehicleParams::default_vehicle();
        let t = AeroTables::generate(&p.aero, &p.truth, &p.environment, &p.truth.table_grid);
        (p, t)
    }

    #[test]
    fn tables_reproduce_the_formulas_exactly_at_every_node() {
        let (p, t) = fixture();
        let (ga, gd, gm) = t.grid();
        for &a in ga {
            for &d in gd {
                for &m in gm {
                    let f = truth_coefficient_formulas(&p.aero, &p.truth, &p.environment, a, d, m);
                    let l = t.lookup(a, d, m);
                    for c in 0..3 {
                        assert!(
                            (f[c] - l[c]).abs() <= 1e-15 * f[c].abs().max(1.0),
                            "{a} {d} {m}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn cell_location_on_uniform_and_nonuniform_grids() {
        // Uniform fast path and binary search must agree, including exactly at nodes.
        let uni = Axis::new((0..=10).map(|i| -0.2 + 0.05 * i as f64).collect());
        let non = Axis::new(vec![-0.2, -0.1, -0.05, 0.0, 0.2, 0.3]);
        assert!(uni.uniform.is_some() && non.uniform.is_none());
        for ax in [&uni, &non] {
            let n = ax.nodes.len();
            for (i, &x) in ax.nodes.iter().enumerate() {
                assert_eq!(ax.locate(x), i.min(n - 2), "node {i}");
                if i + 1 < n {
                    let mid = 0.5 * (x + ax.nodes[i + 1]);
                    assert_eq!(ax.locate(mid), i);
                }
            }
            assert_eq!(ax.locate(-5.0), 0);
            assert_eq!(ax.locate(5.0), n - 2);
        }
    }

    #[test]
    fn interpolant_is_affine_in_each_direction_inside_a_cell() {
        // C_L is affine in δ (no δ² term), so trilinear interpolation along δ reproduces the
        // formula's δ-slope S(M_k)·C_Lδ exactly at a Mach node.
        let (p, t) = fixture();
        let m = 6.0;
        let s = 1.0 / (0.3 + 0.13 * m);
        let (_, dcl) = first_derivative(
            |d: Dual64| t.lookup(Dual64::from(0.0314), d, Dual64::from(m))[0],
            0.11,
        );
        assert!((dcl - s * p.aero.cl_delta).abs() < 1e-13);
    }

    proptest! {
        #[test]
        fn dual_derivative_equals_finite_difference_of_the_interpolant(
            a in -0.2f64..0.27, d in -0.34f64..0.5, m in 3.05f64..8.95,
            which in 0usize..3, dir in 0usize..3,
        ) {
            let (_, t) = fixture();
            // Stay away from nodes so that the central difference sees one cell.
            let (ga, gd, gm) = t.grid();
            let away = |g: &[f64], x: f64, h: f64| g.iter().all(|&n| (n - x).abs() > 2.0 * h);
            let h = 1e-6;
            prop_assume!(away(ga, a, h) && away(gd, d, h) && away(gm, m, h));
            let eval = |x: [Dual64; 3]| t.lookup(x[0], x[1], x[2])[which];
            let mut xs = [Dual64::from(a), Dual64::from(d), Dual64::from(m)];
            xs[dir].eps = 1.0;
            let exact = eval(xs).eps;
            let mut p = [a, d, m];
            let mut q = [a, d, m];
            p[dir] += h;
            q[dir] -= h;
            let fd = (t.lookup(p[0], p[1], p[2])[which] - t.lookup(q[0], q[1], q[2])[which]) / (2.0 * h);
            // The interpolant is multilinear inside a cell: along one axis it is affine, so the
            // central difference has no truncation error, only rounding: ≈ 2 ε |f| / (2h) with
            // |f| < 0.5 here, i.e. ≈ 1e-10; bound 1e-9 absolute.
            prop_assert!((exact - fd).abs() < 1e-9, "{exact} vs {fd}");
        }
    }
}
