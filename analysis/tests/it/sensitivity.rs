//! Exact sensitivities of a whole flight with respect to the gains: the flight core run on
//! `DualSVec64<2>` gains against central finite differences of whole `f64` simulations.

use nalgebra::Const;
use num_dual::{Derivative, DualSVec64};
use waverider_analysis::flight::{build_control_law, Flight, FlightSettings, Observer, StepView};
use waverider_analysis::scenario::Scenario;
use waverider_design::{Gains, LeverMode};
use waverider_model::{MassStatePlant, TruthVehicle, VehicleParams};

/// The two gains differentiated: k_q and k_θ (the pitch loop that shapes the pull-up).
const SEEDED: [&str; 2] = ["k_q_per_s", "k_theta_per_s"];

/// Records (h, V, θ, q, α, δ) at chosen instants.
struct Probe<G> {
    at_steps: Vec<usize>,
    values: Vec<[G; 6]>,
}

impl<G: waverider_design::GainScalar> Observer<G> for Probe<G> {
    fn step(&mut self, v: &StepView<'_, G>) {
        if self.at_steps.contains(&v.k) {
            let x = v.state;
            self.values
                .push([x[0], x[1], x[3], x[4], v.alpha_rad(), v.control.delta_rad]);
        }
    }
}

fn fly<G: waverider_design::GainScalar>(
    plant: &impl MassStatePlant,
    gains: Gains<G>,
    steps: &[usize],
) -> Vec<[G; 6]>
where
    num_dual::Dual<G>: waverider_design::WithGains<G>,
    num_dual::Dual<num_dual::Dual<G>>: waverider_design::WithGains<G>,
{
    let p = VehicleParams::default_vehicle();
    let sc = Scenario::load("unhealthy-launch", &p).unwrap();
    let case = sc.case("nominal").unwrap();
    let law = build_control_law(&p, &sc, &case, gains, LeverMode::Reference).unwrap();
    // No fuel-gauge refresh inside the window (the refresh hands the controller the mass's
    // value only; see `Flight`): the sensitivities are then exact.
    let settings = FlightSettings {
        mass_refresh_s: 100.0,
        ..FlightSettings::default()
    };
    let flight = Flight::new(plant, law, &sc, settings).unwrap();
    let mut probe = Probe {
        at_steps: steps.to_vec(),
        values: Vec::new(),
    };
    let end = flight.run(&mut probe).unwrap();
    assert!(end.completed);
    probe.values
}

#[test]
fn dual_flight_sensitivities_equal_central_differences_of_whole_simulations() {
    let p = VehicleParams::default_vehicle();
    let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    // During the pull-up (0.3 s, 1 s), after it (5 s) and at the end (60 s).
    let steps = [30, 100, 500, 6000];
    let base = Gains::default();
    let seeded = base.map(|name, v| {
        let mut d = DualSVec64::<2>::from(v);
        if let Some(i) = SEEDED.iter().position(|n| *n == name) {
            d.eps = Derivative::derivative_generic(Const::<2>, Const::<1>, i) * v;
        }
        d
    });
    // d/d ln(gain): the seeded direction is v · e_i.
    let dual = fly(&plant, seeded, &steps);
    for (i, name) in SEEDED.iter().enumerate() {
        let fd_at = |rel: f64| {
            let g = base.map(|n, v| if n == *name { v * (1.0 + rel) } else { v });
            fly(&plant, g, &steps)
        };
        let rel = 1e-5;
        let (plus, minus) = (fd_at(rel), fd_at(-rel));
        for (s, ((d, a), b)) in dual.iter().zip(&plus).zip(&minus).enumerate() {
            for q in 0..6 {
                let ad = d[q].eps.unwrap_generic(Const::<2>, Const::<1>)[i];
                let fd = (a[q] - b[q]) / (2.0 * rel);
                // Relative to the sensitivity itself, plus the finite difference's rounding
                // (≈ 10 ε |value| / rel) as the floor.
                let scale = ad.abs().max(fd.abs());
                let rounding = 10.0 * f64::EPSILON * a[q].abs() / rel;
                println!("{name} step {} q{q}: AD {ad:.6e} FD {fd:.6e}", steps[s]);
                assert!(
                    (ad - fd).abs() <= 1e-5 * scale + rounding,
                    "{name}, step {}, quantity {q}: AD {ad} vs FD {fd} (scale {scale})",
                    steps[s]
                );
            }
        }
    }
}
