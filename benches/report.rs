//! The whole `waverider report --quick` (schedule, manifold, 9 flights with their
//! verification, region checks, 2 tuning iterations with validation, 200 launches, figures,
//! report.html) on all cores, into a fresh temporary directory each time.

use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;
use waverider_design::Gains;
use waverider_model::VehicleParams;
use waverider_report::{build_report, ReportSettings};

fn quick_report(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let settings = ReportSettings::quick(&p);
    let mut g = c.benchmark_group("report");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    g.bench_function("report --quick, all cores", |b| {
        b.iter(|| {
            let dir = tempfile::tempdir().unwrap();
            build_report(
                &p,
                &Gains::default(),
                "default",
                &settings,
                dir.path(),
                &|_| {},
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, quick_report);
criterion_main!(benches);
