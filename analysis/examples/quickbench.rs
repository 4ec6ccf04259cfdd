use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;
use waverider_analysis::integrate::rk4_step;
use waverider_analysis::sim::SimulatedPlant;
use waverider_model::*;
fn main() {
    let p = VehicleParams::default_vehicle();
    let truth = TruthVehicle::new(&p, 5000.0).unwrap();
    let t = trim(&truth, 24_000.0, 1500.0, &TrimSettings::default()).unwrap();
    let x5 = t.state();
    let u = t.input();
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000_000);
    for gamma in [0.0, 0.01] {
        let x6 = SVector::from([x5[0], x5[1], gamma, x5[3] + gamma, 0.002, 5000.0]);
        let t0 = Instant::now();
        let mut acc = 0.0;
        for _ in 0..n {
            let (d, g) = SimulatedPlant::derivatives(&truth, black_box(&x6), black_box(&u));
            acc += d[1] + g;
        }
        println!(
            "f at gamma {gamma}: {:.1} ns ({acc})",
            t0.elapsed().as_nanos() as f64 / n as f64
        );
        let x7: SVector<f64, 7> = SVector::from([x6[0], x6[1], x6[2], x6[3], x6[4], x6[5], 0.0]);
        let t0 = Instant::now();
        for _ in 0..n {
            let mut rhs = |_t: f64, z: &SVector<f64, 7>| -> SVector<f64, 7> {
                let xm = SVector::from([z[0], z[1], z[2], z[3], z[4], z[5]]);
                let (d, g) = SimulatedPlant::derivatives(&truth, &xm, &u);
                SVector::from([d[0], d[1], d[2], d[3], d[4], d[5], g])
            };
            let y = rk4_step(&mut rhs, 0.0, black_box(&x7), 0.01);
            acc += y[0];
        }
        println!(
            "rk4 at gamma {gamma}: {:.1} ns ({acc})",
            t0.elapsed().as_nanos() as f64 / n as f64
        );
    }
}
