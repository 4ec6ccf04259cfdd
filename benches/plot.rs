//! Figure benchmarks: the 500,000-point series the simulation records for a 5000 s flight
//! at 0.01 s (one panel, 1200 × 500 px, one single-sample spike), rendered in memory to
//! PNG and SVG, and written to disk as both files (render + two atomic writes); and the
//! same length as four stacked areas with their total line (the terms of a Lyapunov rate).
//!
//! This replaces a wall-clock assertion in the plot unit tests: how fast the render is
//! depends on the machine, so it is measured here, not asserted.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use waverider_plot::{render, Figure, LineStyle, Panel, Series};
use waverider_report::figures::write_figure;

/// Four layers sin(k t) / k, k = 1 … 4, over the 500,000 samples of [`large_figure`] as
/// stacked areas, with their sum as a solid line.
fn stacked_figure() -> Figure {
    let n = 500_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let mut series: Vec<Series> = (1..=4)
        .map(|k| Series {
            label: format!("term {k}"),
            x: t.clone(),
            y: t.iter()
                .map(|t| (t * f64::from(k)).sin() / f64::from(k))
                .collect(),
            style: LineStyle::StackedArea,
        })
        .collect();
    let total = (0..n)
        .map(|i| series.iter().map(|s| s.y[i]).sum())
        .collect();
    series.push(Series {
        label: "total".into(),
        x: t,
        y: total,
        style: LineStyle::Solid,
    });
    Figure {
        title: "500k points, 4 stacked areas".into(),
        x_label: "t [s]".into(),
        panels: vec![Panel::new("dW/dt", series)],
        width_px: 1200,
        height_px: 500,
    }
}

/// y = sin(0.7 t) over t = 0 … 499.999 s every 1 ms, with a spike of 5 at t = 250 s (the
/// figure of the plot module's `large_series_keeps_its_spike_and_a_small_svg` test).
fn large_figure() -> Figure {
    let n = 500_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let mut y: Vec<f64> = t.iter().map(|t| (t * 0.7).sin()).collect();
    y[250_000] = 5.0;
    Figure {
        title: "500k points".into(),
        x_label: "t [s]".into(),
        panels: vec![Panel {
            y_label: "y [-]".into(),
            series: vec![Series {
                label: "y".into(),
                x: t,
                y,
                style: LineStyle::Solid,
            }],
            ..Panel::default()
        }],
        width_px: 1200,
        height_px: 500,
    }
}

fn plot(c: &mut Criterion) {
    let fig = large_figure();
    let mut group = c.benchmark_group("plot");
    group.sample_size(20);
    group.measurement_time(std::time::Duration::from_secs(8));
    group.bench_function("render 500k-point figure (PNG + SVG in memory)", |b| {
        b.iter(|| render(black_box(&fig)).unwrap())
    });
    let stacked = stacked_figure();
    group.bench_function(
        "render 500k-point figure of 4 stacked areas and a line (PNG + SVG in memory)",
        |b| b.iter(|| render(black_box(&stacked)).unwrap()),
    );
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("big");
    group.bench_function(
        "write_figure 500k-point figure (render + 2 atomic files)",
        |b| b.iter(|| write_figure(black_box(&fig), &stem).unwrap()),
    );
    group.finish();
}

criterion_group!(benches, plot);
criterion_main!(benches);
