//! Hot paths: one evaluation of f (design and truth), one 5×5 Jacobian from dual numbers,
//! one trim, one linearisation with eigen-analysis and zeros.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use num_dual::{jacobian, DualSVec64};
use waverider_analysis::linearize::{jacobians, linearize};
use waverider_analysis::OperatingPoint;
use waverider_model::ModelKind;
use waverider_model::{trim, DesignVehicle, Plant, TrimSettings, TruthVehicle, VehicleParams};

fn benches(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let design = DesignVehicle::new(&p, 5000.0).unwrap();
    let truth = TruthVehicle::new(&p, 5000.0).unwrap();
    let settings = TrimSettings::default();
    let t = trim(&design, 20_000.0, 1200.0, &settings).unwrap();
    let (x, u) = (t.state(), t.input());

    c.bench_function("f design (f64)", |b| {
        b.iter(|| design.derivatives(black_box(&x), black_box(&u)))
    });
    c.bench_function("f truth (f64, table lookup)", |b| {
        b.iter(|| truth.derivatives(black_box(&x), black_box(&u)))
    });
    c.bench_function("jacobian 5x5 design (DualSVec64<5>)", |b| {
        b.iter(|| {
            jacobian(
                |xd: SVector<DualSVec64<5>, 5>| design.derivatives(&xd, &u.map(DualSVec64::from)),
                black_box(&x),
            )
        })
    });
    c.bench_function("jacobian 5x7 (A, B) truth (DualSVec64<7>)", |b| {
        b.iter(|| jacobians(&truth, black_box(&x), black_box(&u), &[]))
    });
    c.bench_function("trim design (20 km, Mach 4)", |b| {
        b.iter(|| trim(&design, black_box(20_000.0), 1200.0, &settings).unwrap())
    });
    // What Python's `waverider.trim` calls, for its overhead (README "From Python"): the
    // request in user units, the vehicle built, the trim, its report with air data.
    c.bench_function(
        "trim design as a request (OperatingPoint::trim_report)",
        |b| {
            b.iter(|| {
                OperatingPoint::new(&p, black_box(20_000.0), 4.0, None)
                    .trim_report(&p, ModelKind::Design, &settings)
                    .unwrap()
            })
        },
    );
    c.bench_function("trim truth (20 km, Mach 4)", |b| {
        b.iter(|| trim(&truth, black_box(20_000.0), 1200.0, &settings).unwrap())
    });
    c.bench_function("linearize + eigen + modes + zeros (design)", |b| {
        b.iter(|| linearize(&design, black_box(&t), None).unwrap())
    });
}

criterion_group!(model, benches);
criterion_main!(model);
