//! The user-defined vehicle of `examples/custom_vehicle.rs`, compiled into this test and
//! run through the same public API (trim, linearisation, modes, zeros).

#[allow(dead_code)]
#[path = "../examples/custom_vehicle.rs"]
mod custom_vehicle;

use waverider_analysis::ModeKind;

#[test]
fn custom_vehicle_trims_and_linearises() {
    let (t, lin) = custom_vehicle::run().expect("the example trims and linearises");
    // Newton converged; a transport cruises at a few degrees AoA and part throttle.
    assert!(t.residual_norm < 1e-9, "{}", t.residual_norm);
    let alpha = t.alpha_rad.to_degrees();
    assert!(alpha > 0.0 && alpha < 6.0, "alpha {alpha}");
    assert!(t.eta > 0.2 && t.eta < 1.0, "eta {}", t.eta);
    // A classical aircraft: a short period of a few rad/s, damped, and a phugoid of about
    // a minute (Lanchester: T ≈ π √2 V / g ≈ 75 s at 230 m/s).
    let sp = lin
        .modes
        .iter()
        .find(|m| m.name == ModeKind::ShortPeriod)
        .expect("short period");
    assert!(sp.natural_frequency_rad_s > 0.8 && sp.natural_frequency_rad_s < 6.0);
    assert!(sp.damping_ratio > 0.1 && sp.damping_ratio < 1.0);
    let ph = lin
        .modes
        .iter()
        .find(|m| m.name == ModeKind::Phugoid)
        .expect("phugoid");
    let period = ph.period_s.unwrap();
    assert!(period > 40.0 && period < 150.0, "phugoid {period} s");
    // The elevator's lift gives δ → h a right-half-plane zero on this aircraft too.
    assert!(!lin.zeros_of("h").unwrap().minimum_phase);
}
