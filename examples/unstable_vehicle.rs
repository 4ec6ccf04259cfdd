//! A published, statically unstable hypersonic vehicle of one's own, through the public
//! traits only: the Winged-Cone "generic hypersonic vehicle" (GHV) at Mach 15, 110 000 ft.
//!
//! Source of the model: the longitudinal Winged-Cone model of Q. Wang and R. F. Stengel,
//! "Robust Nonlinear Control of a Hypersonic Aircraft", *Journal of Guidance, Control, and
//! Dynamics* 23(4), 2000, pp. 577–585, in the form used by H. Xu, M. D. Mirmirani and
//! P. A. Ioannou, "Adaptive Sliding Mode Control Design for a Hypersonic Flight Vehicle",
//! *Journal of Guidance, Control, and Dynamics* 27(5), 2004, pp. 829–838 (after
//! J. D. Shaughnessy et al., NASA TM-102610, 1990). In their US customary units:
//!
//! ```text
//! m = 9375 slug, S = 3603 ft², c̄ = 80 ft, I_yy = 7·10⁶ slug·ft²,
//! L = q̄ S C_L, D = q̄ S C_D, T = q̄ S C_T (along the body axis), M_yy = q̄ S c̄ C_M,
//! C_L = 0.6203 α,   C_D = 0.6450 α² + 0.0043378 α + 0.003772,
//! C_T = 0.02576 β (β < 1),   0.0224 + 0.00336 β (β ≥ 1),
//! C_M = C_M(α) + C_M(q) + C_M(δ_e),
//! C_M(α) = −0.035 α² + 0.036617 α + 5.3261·10⁻⁶,
//! C_M(q) = (c̄ / 2V) q (−6.796 α² + 0.3015 α − 0.2289),
//! C_M(δ_e) = 0.0292 (δ_e − α),
//! ρ = 0.00238 exp(−h / 24 000 ft) slug/ft³,   μ = 1.39·10¹⁶ ft³/s², R_E = 20 903 500 ft.
//! ```
//!
//! Written here in SI units (exact conversion factors: 1 ft = 0.3048 m,
//! 1 slug = 14.593 902 937 206 364 kg), with the throttle setting β as the input `η` and the
//! elevator `δ_e` as `δ`. The engine's second-order dynamics of the source are left out (β
//! acts directly). The statically unstable pitch stiffness is the point of the example:
//! `∂C_M/∂α = 0.036617 − 0.07 α − 0.0292 > 0` near the trim, so the short period splits
//! into two real roots, one of them positive (a pitch divergence).
//!
//! Two modelling choices make it fit the flat-Earth rigid body (11) of `waverider_model`:
//!
//! * The thrust acts along the body axis: it goes into [`Forces::thrust_body_n`], and the
//!   rigid body resolves it into `T cos α` along and `T sin α` across the velocity.
//! * The source's spherical, non-rotating Earth (gravity `μ/r²`, centripetal term
//!   `V cos γ / r`) is replaced by a constant gravity `g = μ/r₀² − V₀²/r₀` of the design
//!   point (`r₀ = R_E + 110 000 ft`, `V₀ = 15 060 ft/s`): level flight there then has the
//!   source's trim exactly, while the linearisation drops the gravity gradient and the
//!   centripetal derivatives. With every force ∝ q̄ and constant gravity, the trims at
//!   constant q̄ form a family, so the altitude root of A is zero: it is reported neutral.
//!
//! For the Mach number (reports only; the coefficients do not depend on it) the speed of
//! sound is that of the US Standard Atmosphere 1976 between 32 and 47 km,
//! `T = 228.65 K + 2.8 K/km · (h − 32 km)` (geopotential altitude taken equal to the
//! geometric one), `a = √(1.4 · 287.05287 J/(kg K) · T)`.
//!
//! The vehicle implements [`Plant`] and [`ForceMoment`] (including the air data for the
//! [`TrimReport`]), and is trimmed with `waverider_model::trim` and linearised with
//! `waverider_analysis::linearize`, as the CLI does for the built-in vehicles.
//!
//! Run: `cargo run --release --features examples --example unstable_vehicle`

use num_dual::DualNum;
use waverider_analysis::{linearize, Linearization, TrimReport};
use waverider_model::plant::{
    rigid_body, AirData, CoefficientScales, Forces, InputLimits, TrimGuess, GAMMA, H, Q, THETA, V,
};
use waverider_model::{
    trim, ForceMoment, InputVector, ModelError, Plant, StateVector, TrimPoint, TrimSettings,
};

/// Metres per foot (exact).
pub const FT: f64 = 0.3048;
/// Kilograms per slug (exact: 1 lbf·s²/ft = 0.45359237 kg · 9.80665 m/s² / 0.3048 m/s²).
pub const SLUG: f64 = 14.593_902_937_206_364;

/// Design altitude, 110 000 ft, m.
pub const DESIGN_ALTITUDE_M: f64 = 110_000.0 * FT;
/// Design speed, 15 060 ft/s (Mach 15), m/s.
pub const DESIGN_SPEED_MPS: f64 = 15_060.0 * FT;

/// The Winged-Cone generic hypersonic vehicle (Wang & Stengel 2000), SI units.
#[derive(Debug, Clone)]
pub struct WingedCone {
    /// Mass, kg (9375 slug).
    pub mass_kg: f64,
    /// Pitch inertia, kg m² (7·10⁶ slug ft²).
    pub pitch_inertia_kg_m2: f64,
    /// Reference area S, m² (3603 ft²).
    pub reference_area_m2: f64,
    /// Mean aerodynamic chord c̄, m (80 ft).
    pub chord_m: f64,
    /// Sea-level density of the exponential atmosphere, kg/m³ (0.00238 slug/ft³).
    pub density_sea_level_kg_m3: f64,
    /// Density scale height, m (24 000 ft).
    pub scale_height_m: f64,
    /// Constant gravity `μ/r₀² − V₀²/r₀` of the design point, m/s².
    pub gravity_mps2: f64,
}

impl Default for WingedCone {
    fn default() -> Self {
        // Gravity and centripetal acceleration of the source's spherical Earth at the design
        // point, in its units (ft, s), then converted.
        let mu_ft3_s2 = 1.39e16;
        let r0_ft = 20_903_500.0 + 110_000.0;
        let v0_ft_s = 15_060.0;
        let g_ft_s2 = mu_ft3_s2 / (r0_ft * r0_ft) - v0_ft_s * v0_ft_s / r0_ft;
        WingedCone {
            mass_kg: 9375.0 * SLUG,
            pitch_inertia_kg_m2: 7.0e6 * SLUG * FT * FT,
            reference_area_m2: 3603.0 * FT * FT,
            chord_m: 80.0 * FT,
            density_sea_level_kg_m3: 0.00238 * SLUG / (FT * FT * FT),
            scale_height_m: 24_000.0 * FT,
            gravity_mps2: g_ft_s2 * FT,
        }
    }
}

impl WingedCone {
    /// Density `ρ₀ exp(−h/H)`, kg/m³.
    pub fn density<D: DualNum<Primitive = f64> + Copy>(&self, altitude_m: D) -> D {
        (altitude_m * (-1.0 / self.scale_height_m)).exp() * self.density_sea_level_kg_m3
    }

    /// Speed of sound of the US Standard Atmosphere 1976 between 32 and 47 km, m/s.
    pub fn speed_of_sound_mps(altitude_m: f64) -> f64 {
        let temperature_k = 228.65 + 2.8e-3 * (altitude_m - 32_000.0);
        (1.4 * 287.052_87 * temperature_k).sqrt()
    }

    /// Thrust coefficient `C_T(β)` of the source (continuous at β = 1).
    fn thrust_coefficient<D: DualNum<Primitive = f64> + Copy>(beta: D) -> D {
        if beta.re() < 1.0 {
            beta * 0.02576
        } else {
            beta * 0.00336 + 0.0224
        }
    }

    /// Forces from altitude, speed, α (rad), q (rad/s), throttle β and elevator δ_e (rad).
    pub fn forces_from<D: DualNum<Primitive = f64> + Copy>(
        &self,
        altitude_m: D,
        speed_mps: D,
        alpha: D,
        q: D,
        beta: D,
        delta: D,
    ) -> Forces<D> {
        let qbar_s =
            self.density(altitude_m) * speed_mps * speed_mps * (0.5 * self.reference_area_m2);
        let cl = alpha * 0.6203;
        let cd = alpha * alpha * 0.6450 + alpha * 0.0043378 + 0.003772;
        let cm_alpha = alpha * alpha * (-0.035) + alpha * 0.036617 + 5.3261e-6;
        let cm_q = q * self.chord_m / (speed_mps * 2.0)
            * (alpha * alpha * (-6.796) + alpha * 0.3015 - 0.2289);
        let cm_delta = (delta - alpha) * 0.0292;
        // No thrust along the velocity: all of it acts along the body axis.
        Forces::new(
            qbar_s * cl,
            qbar_s * cd,
            D::zero(),
            qbar_s * (cm_alpha + cm_q + cm_delta) * self.chord_m,
        )
        .with_body_thrust(qbar_s * Self::thrust_coefficient(beta))
    }
}

impl Plant for WingedCone {
    fn derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D> {
        let f = self.forces(x, u);
        rigid_body(
            x,
            &f,
            D::from(self.mass_kg),
            D::from(self.pitch_inertia_kg_m2),
            self.gravity_mps2,
        )
    }

    fn limits(&self) -> InputLimits {
        InputLimits::new(
            ((-5.0_f64).to_radians(), 10.0_f64.to_radians()),
            ((-20.0_f64).to_radians(), 20.0_f64.to_radians()),
            (0.0, 1.5),
        )
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    fn check_operating_point(&self, altitude_m: f64, speed_mps: f64) -> Result<(), ModelError> {
        // The speed-of-sound formula holds in the 32–47 km layer; the coefficients are those
        // of the Mach 15 cruise, used here around it (Mach 10–20).
        ModelError::check_range("altitude_m", altitude_m, 32_000.0, 47_000.0)?;
        ModelError::check_range("speed_mps", speed_mps, 3_000.0, 6_200.0)
    }

    fn trim_guess(&self, _altitude_m: f64, _speed_mps: f64) -> TrimGuess {
        TrimGuess::new(0.03, 0.2, 0.0)
    }
}

impl ForceMoment for WingedCone {
    fn forces<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> Forces<D> {
        self.forces_from(x[H], x[V], x[THETA] - x[GAMMA], x[Q], u[0], u[1])
    }

    fn pitch_inertia_kg_m2(&self) -> f64 {
        self.pitch_inertia_kg_m2
    }

    fn coefficient_scales(&self, altitude_m: f64, speed_mps: f64) -> Option<CoefficientScales> {
        let qbar_s =
            self.density(altitude_m) * speed_mps * speed_mps * 0.5 * self.reference_area_m2;
        Some(CoefficientScales {
            force_n: qbar_s,
            moment_nm: qbar_s * self.chord_m,
        })
    }

    fn air_data(&self, altitude_m: f64, speed_mps: f64) -> Option<AirData> {
        Some(AirData {
            speed_of_sound_mps: Self::speed_of_sound_mps(altitude_m),
            dynamic_pressure_pa: 0.5 * self.density(altitude_m) * speed_mps * speed_mps,
        })
    }
}

/// What the example computes: the trim, its report and the linearisation.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The level-flight trim at the design point.
    pub trim: TrimPoint,
    /// Forces, Mach number and dynamic pressure at the trim, from the traits alone.
    pub report: TrimReport,
    /// A, B, C, D, the named modes and the transmission zeros.
    pub linearization: Linearization,
}

/// Trims the Winged-Cone at Mach 15, 110 000 ft, and linearises it.
pub fn run() -> Result<Analysis, Box<dyn std::error::Error>> {
    let vehicle = WingedCone::default();
    let point = trim(
        &vehicle,
        DESIGN_ALTITUDE_M,
        DESIGN_SPEED_MPS,
        &TrimSettings::default(),
    )?;
    let report = TrimReport::new(&vehicle, &point);
    let linearization = linearize(&vehicle, &point, None)?;
    Ok(Analysis {
        trim: point,
        report,
        linearization,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Analysis {
        trim: t,
        report: r,
        linearization: lin,
    } = run()?;
    let or_dash = |x: Option<f64>, digits: usize| {
        x.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
    };
    println!(
        "Winged-Cone trimmed at {:.0} m, {:.1} m/s (Mach {}): alpha {:.4} deg, elevator {:.4} deg, \
         throttle beta {:.5}, residual {:.1e}",
        t.altitude_m,
        t.speed_mps,
        or_dash(r.mach, 3),
        t.alpha_rad.to_degrees(),
        t.delta_rad.to_degrees(),
        t.eta,
        t.residual_norm
    );
    println!(
        "  dynamic pressure {} Pa, L/D {:.3}, lift {:.4e} N, drag {:.4e} N, body-axis thrust {} N",
        or_dash(r.dynamic_pressure_pa, 1),
        r.lift_to_drag,
        r.lift_n,
        r.drag_n,
        r.thrust_body_n
            .map_or_else(|| "-".to_string(), |v| format!("{v:.4e}"))
    );
    for m in &lin.modes {
        let detail = match (m.period_s, m.time_constant_s) {
            (Some(p), _) => format!("zeta {:.4}  period {p:.2} s", m.damping_ratio),
            (_, Some(tc)) => format!("zeta {:.4}  time constant {tc:.2} s", m.damping_ratio),
            // Zero to the model's accuracy: neither a damping ratio nor a time constant.
            _ => "zero to the model's accuracy".to_string(),
        };
        println!(
            "  {:<52} {:>11.4e} {:+.5}i  omega_n {:.4e} rad/s  {detail}",
            m.label(),
            m.eigenvalue.re,
            m.eigenvalue.im,
            m.natural_frequency_rad_s,
        );
    }
    for z in &lin.zeros {
        let list: Vec<String> = z
            .zeros
            .iter()
            .map(|c| format!("{:.4}{:+.4}i", c.re, c.im))
            .collect();
        println!(
            "  zeros of {}: {} ({})",
            z.channel,
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join(", ")
            },
            if z.minimum_phase {
                "minimum phase"
            } else {
                "non-minimum phase"
            }
        );
    }
    Ok(())
}
