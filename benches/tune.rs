//! Tuning benchmarks: a whole `tune` run on the default vehicle (12 flights per iteration on
//! DualSVec64<10> gains, acceptance by f64 simulation), on all cores. One dual flight of the
//! 60 s launch over ten gains is in `benches/closed_loop.rs`.

use criterion::{criterion_group, criterion_main, Criterion};
use waverider_analysis::tune::{tune, Targets, TuneSettings};
use waverider_design::Gains;
use waverider_model::VehicleParams;

fn whole_run(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let s = TuneSettings::for_vehicle(&p);
    let mut g = c.benchmark_group("tune");
    g.sample_size(10);
    g.bench_function(
        "default tuning set (2 scenarios x 3 cases x 2 masses), all cores",
        |b| b.iter(|| tune(&p, &Gains::default(), &Targets::default(), &s, |_| {}).unwrap()),
    );
    g.finish();
}

criterion_group!(benches, whole_run);
criterion_main!(benches);
