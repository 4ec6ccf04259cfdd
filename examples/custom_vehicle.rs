//! A vehicle of your own, through the public API only: a generic twin-engine transport at
//! Mach 0.78 and 10 km, with an ISA troposphere, a Mach drag rise and a lapse-rate thrust
//! model — nothing in common with the waverider but the longitudinal state (h, V, γ, θ, q)
//! and the inputs (η, δ).
//!
//! It implements [`Plant`] (the vector field, generic over dual numbers) and
//! [`ForceMoment`] (forces and moment, for the lever), then trims it with
//! `waverider_model::trim` and linearises it with `waverider_analysis::linearize`, exactly
//! as the CLI does for the built-in vehicles.
//!
//! Run: `cargo run --release --features examples --example custom_vehicle`

use num_dual::DualNum;
use waverider_analysis::{linearize, Linearization};
use waverider_model::plant::{rigid_body, Forces, InputLimits, TrimGuess, GAMMA, Q, THETA, V};
use waverider_model::{
    trim, ForceMoment, InputVector, ModelError, Plant, StateVector, TrimPoint, TrimSettings,
};

/// A generic transport aircraft (numbers of the order of an A320 / B737 class airliner).
#[derive(Debug, Clone)]
pub struct Transport {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Pitch inertia, kg m².
    pub pitch_inertia_kg_m2: f64,
    /// Wing area, m².
    pub wing_area_m2: f64,
    /// Mean aerodynamic chord, m.
    pub chord_m: f64,
    /// Sea-level static thrust of both engines, N.
    pub max_thrust_n: f64,
}

impl Default for Transport {
    fn default() -> Self {
        Transport {
            mass_kg: 60_000.0,
            pitch_inertia_kg_m2: 4.0e6,
            wing_area_m2: 122.6,
            chord_m: 4.19,
            max_thrust_n: 240_000.0,
        }
    }
}

const G: f64 = 9.81;
const RHO0: f64 = 1.225;

impl Transport {
    /// ISA troposphere: temperature ratio `1 − 2.2558e-5 h`, density `ρ₀ θ^4.2559`.
    fn temperature_ratio<D: DualNum<Primitive = f64> + Copy>(h: D) -> D {
        -(h * 2.2558e-5) + 1.0
    }

    fn density<D: DualNum<Primitive = f64> + Copy>(h: D) -> D {
        Self::temperature_ratio(h).powf(4.2559) * RHO0
    }

    fn speed_of_sound<D: DualNum<Primitive = f64> + Copy>(h: D) -> D {
        Self::temperature_ratio(h).sqrt() * 340.29
    }

    /// Forces from the aerodynamic variables (α, δ rad, q rad/s).
    fn aero<D: DualNum<Primitive = f64> + Copy>(
        &self,
        h: D,
        v: D,
        alpha: D,
        q: D,
        eta: D,
        delta: D,
    ) -> Forces<D> {
        let rho = Self::density(h);
        let mach = v / Self::speed_of_sound(h);
        let qbar_s = rho * v * v * (0.5 * self.wing_area_m2);
        // Lift with a gentle loss of slope (stall onset) and the elevator's lift.
        let cl = alpha * 5.5 - alpha * alpha * 8.0 + delta * 0.35 + 0.25;
        // Parabolic polar plus a Mach drag rise beyond the critical Mach 0.75.
        let dm = mach - 0.75;
        let wave = if dm.re() > 0.0 {
            dm.powi(3) * 40.0
        } else {
            D::zero()
        };
        let cd = cl * cl * 0.045 + wave + 0.022;
        // Static stability, elevator power and pitch damping (C_mq q c / 2V).
        let cm = -alpha * 1.2 - delta * 1.5 + q * self.chord_m / (v * 2.0) * (-25.0) + 0.05;
        // Thrust lapse (ρ/ρ₀)^0.75, along the velocity.
        Forces::new(
            qbar_s * cl,
            qbar_s * cd,
            (rho / RHO0).powf(0.75) * eta * self.max_thrust_n,
            qbar_s * cm * self.chord_m,
        )
    }
}

impl Plant for Transport {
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
            G,
        )
    }

    fn limits(&self) -> InputLimits {
        InputLimits::new(
            ((-4.0_f64).to_radians(), 12.0_f64.to_radians()),
            ((-25.0_f64).to_radians(), 20.0_f64.to_radians()),
            (0.0, 1.0),
        )
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    fn check_operating_point(&self, altitude_m: f64, speed_mps: f64) -> Result<(), ModelError> {
        // The ISA formula above holds in the troposphere only.
        ModelError::check_range("altitude_m", altitude_m, 0.0, 11_000.0)?;
        ModelError::check_range("speed_mps", speed_mps, 50.0, 300.0)
    }

    fn trim_guess(&self, _altitude_m: f64, _speed_mps: f64) -> TrimGuess {
        TrimGuess::new(0.04, 0.5, 0.0)
    }
}

impl ForceMoment for Transport {
    fn forces<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> Forces<D> {
        self.aero(x[0], x[V], x[THETA] - x[GAMMA], x[Q], u[0], u[1])
    }

    fn pitch_inertia_kg_m2(&self) -> f64 {
        self.pitch_inertia_kg_m2
    }
}

/// Trims the transport at 10 km, Mach 0.78, and linearises it.
pub fn run() -> Result<(TrimPoint, Linearization), Box<dyn std::error::Error>> {
    let aircraft = Transport::default();
    let altitude_m = 10_000.0;
    let speed_mps = 0.78 * Transport::speed_of_sound(altitude_m);
    let point = trim(&aircraft, altitude_m, speed_mps, &TrimSettings::default())?;
    let lin = linearize(&aircraft, &point, None)?;
    Ok((point, lin))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (t, lin) = run()?;
    println!(
        "generic transport trimmed at {:.0} m, {:.1} m/s: alpha {:.3} deg, elevator {:.3} deg, \
         throttle {:.4}, residual {:.1e}",
        t.altitude_m,
        t.speed_mps,
        t.alpha_rad.to_degrees(),
        t.delta_rad.to_degrees(),
        t.eta,
        t.residual_norm
    );
    for m in &lin.modes {
        let name = m.label();
        let detail = match (m.period_s, m.time_constant_s) {
            (Some(p), _) => format!("period {p:.2} s"),
            (_, Some(tc)) => format!("time constant {tc:.1} s"),
            _ => String::new(),
        };
        println!(
            "  {name:<13} {:>10.5} {:+.5}i  omega_n {:.4} rad/s  zeta {:.4}  {detail}",
            m.eigenvalue.re, m.eigenvalue.im, m.natural_frequency_rad_s, m.damping_ratio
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
            list.join(", "),
            if z.minimum_phase {
                "minimum phase"
            } else {
                "non-minimum phase"
            }
        );
    }
    Ok(())
}
