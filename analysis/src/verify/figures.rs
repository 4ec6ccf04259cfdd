//! Figures of the verification: W₀, W₁, W₂ along a flight on log axes with the increase
//! intervals shaded by cause and the terms of Ẇ₂ stacked (`lyapunov_verification`), and the
//! slices of a region check (`region_slices`).
//!
//! Nothing is computed here but the grouping of recorded numbers: every curve is a column of
//! `lyapunov_terms.csv` (terms summed by cause) or of the region's slice grids.

use super::flight::{FlightVerification, IncreaseInterval};
use super::region::{RegionResult, RegionSlice};
use super::Cause;
use crate::error::AnalysisError;
use crate::flight::LyapunovSample;
use crate::plot::{write_figure, Band, Figure, LineStyle, Panel, Rgb, Series, YScale, PALETTE};
use std::path::{Path, PathBuf};
use waverider_design::LyapunovFunction;

/// File stem of the flight-verification figure.
pub const VERIFICATION_STEM: &str = "lyapunov_verification";
/// File stem of the region slices.
pub const REGION_STEM: &str = "region_slices";

/// The groups stacked in the Ẇ₂ panel, in palette order: the definite terms, then the causes
/// that can enter Ẇ₂. A band of an interval has its cause's colour from the same list.
const STACK: [Option<Cause>; 10] = [
    None,
    Some(Cause::EtaSaturation),
    Some(Cause::AlphaSaturation),
    Some(Cause::PitchSaturation),
    Some(Cause::DeltaSaturation),
    Some(Cause::Atmosphere),
    Some(Cause::InputHold),
    Some(Cause::Reduction),
    Some(Cause::ModelError),
    Some(Cause::Unexplained),
];

/// The colour of a cause: its place in [`STACK`], or a grey for the two lags (W₀, W₁ only).
pub fn cause_color(c: Cause) -> Rgb {
    match STACK.iter().position(|s| *s == Some(c)) {
        Some(i) => PALETTE[i],
        None if c == Cause::AttitudeLag => Rgb(90, 90, 90),
        None => Rgb(160, 160, 160),
    }
}

fn bands(intervals: &[IncreaseInterval], f: LyapunovFunction) -> Vec<Band> {
    intervals
        .iter()
        .filter(|i| i.function == f)
        .map(|i| Band {
            x_start: i.start_s,
            x_end: i.end_s,
            label: format!("increase: {}", i.cause.name()),
            color: cause_color(i.cause),
        })
        .collect()
}

/// W above this fraction of its largest value counts for the relative rate; below it Ẇ/W is
/// dominated by rounding (the trimmed start sits at W ≈ 1e-13) and is left out (gap).
const RELATIVE_FLOOR: f64 = 1e-9;

/// The flight-verification figure: three log panels (W₀, W₁, W₂, increase intervals shaded
/// by cause) and the contributions to Ẇ₂/W₂ (1/s) stacked by cause with the total on top.
pub fn verification_figure(v: &FlightVerification, samples: &[LyapunovSample]) -> Option<Figure> {
    if samples.is_empty() {
        return None;
    }
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let mut panels = Vec::new();
    let names = ["W₀ [m²/s³]", "W₁ [m²/s³]", "W₂ [m²/s³]"];
    for f in LyapunovFunction::ALL {
        let y: Vec<f64> = samples.iter().map(|s| f.value(&s.along_plant)).collect();
        panels.push(Panel {
            y_label: names[f.index()].into(),
            series: vec![Series {
                label: f.name().replace('w', "W"),
                x: t.clone(),
                y,
                style: LineStyle::Solid,
            }],
            y_scale: YScale::Log10,
            bands: bands(&v.increase_intervals, f),
        });
    }
    let f = LyapunovFunction::W2;
    let w_max = samples.iter().map(|s| s.along_plant.w2).fold(0.0, f64::max);
    let relative = |s: &LyapunovSample, x: f64| {
        if s.along_plant.w2 > RELATIVE_FLOOR * w_max {
            x / s.along_plant.w2
        } else {
            f64::NAN
        }
    };
    let mut stacked: Vec<Series> = STACK
        .iter()
        .map(|group| {
            let y = samples
                .iter()
                .map(|s| {
                    let (c, definite) =
                        super::contributions(&s.decomposition, f, s.reduction(f), s.model_error(f));
                    relative(s, group.map_or(definite, |g| c[g as usize]))
                })
                .collect();
            Series {
                label: group.map_or("definite terms".into(), |g| g.name().to_string()),
                x: t.clone(),
                y,
                style: LineStyle::StackedArea,
            }
        })
        .collect();
    // A group too small to see (below 1e-3 of the largest group's peak: round-off, or a
    // saturation that never acts) keeps its colour but gets no legend entry.
    let peak = |s: &Series| {
        s.y.iter()
            .filter(|v| v.is_finite())
            .fold(0.0, |m: f64, v| m.max(v.abs()))
    };
    let largest = stacked.iter().map(peak).fold(0.0, f64::max);
    for s in stacked.iter_mut() {
        if peak(s) <= 1e-3 * largest {
            s.label.clear();
        }
    }
    panels.push(Panel::new("terms / W₂ [1/s]", std::mem::take(&mut stacked)));
    panels.push(Panel::new(
        "dW₂/dt / W₂ [1/s]",
        vec![Series {
            label: "dW₂/dt / W₂ along the plant".into(),
            x: t.clone(),
            y: samples
                .iter()
                .map(|s| relative(s, s.along_plant.w2_dot))
                .collect(),
            style: LineStyle::Solid,
        }],
    ));
    let n = panels.len() as u32;
    Some(Figure {
        title: format!(
            "{}, {}, {} plant: {}",
            v.scenario,
            v.case,
            v.plant,
            serde_json::to_value(v.outcome)
                .ok()
                .and_then(|j| j.as_str().map(str::to_string))
                .unwrap_or_default()
        ),
        x_label: "t [s]".into(),
        panels,
        width_px: 1200,
        height_px: 120 + 210 * n,
    })
}

/// Writes [`verification_figure`] into the existing directory `dir` (PNG and SVG, each
/// atomically) and returns the paths written.
pub fn write_verification_figure(
    v: &FlightVerification,
    samples: &[LyapunovSample],
    dir: &Path,
) -> Result<Vec<PathBuf>, AnalysisError> {
    match verification_figure(v, samples) {
        Some(fig) => Ok(write_figure(&fig, &dir.join(VERIFICATION_STEM))?),
        None => Err(AnalysisError::NothingRecorded {
            run: format!("verify flight of {}", v.scenario),
        }),
    }
}

/// Decay classes of the slice plots, in palette order (blue, orange, green, red).
const CLASSES: [&str; 4] = [
    "dW₂/dt / W₂ ≤ −0.1 /s",
    "−0.1 < dW₂/dt / W₂ ≤ −0.01 /s",
    "−0.01 /s < dW₂/dt / W₂, not increasing",
    "dW₂/dt > 0 (violation)",
];

fn class(rate_per_s: f64, violates: bool) -> usize {
    if violates {
        3
    } else if rate_per_s <= -0.1 {
        0
    } else if rate_per_s <= -0.01 {
        1
    } else {
        2
    }
}

/// The segments of the contour `z = level` of a grid (marching squares, `z[i][j]` at
/// `(x[i], y[j])`), as one polyline with NaN between segments.
fn contour(x: &[f64], y: &[f64], z: &[Vec<f64>], level: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut cx, mut cy) = (Vec::new(), Vec::new());
    let lerp = |a: (f64, f64, f64), b: (f64, f64, f64)| {
        let t = (level - a.2) / (b.2 - a.2);
        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
    };
    for i in 0..x.len().saturating_sub(1) {
        for j in 0..y.len().saturating_sub(1) {
            // Corners counter-clockwise.
            let c = [
                (x[i], y[j], z[i][j]),
                (x[i + 1], y[j], z[i + 1][j]),
                (x[i + 1], y[j + 1], z[i + 1][j + 1]),
                (x[i], y[j + 1], z[i][j + 1]),
            ];
            let mut crossings = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                if (a.2 < level) != (b.2 < level) && a.2.is_finite() && b.2.is_finite() {
                    crossings.push(lerp(a, b));
                }
            }
            for pair in crossings.chunks(2) {
                if let [p, q] = pair {
                    cx.extend([p.0, q.0, f64::NAN]);
                    cy.extend([p.1, q.1, f64::NAN]);
                }
            }
        }
    }
    (cx, cy)
}

/// One slice as a figure: the grid points coloured by the decay class of Ẇ₂/W₂, violations
/// in red, the level set {W₂ = level_set_c} drawn (when the box has one).
fn slice_figure(r: &RegionResult, s: &RegionSlice) -> Figure {
    let mut by_class: [(Vec<f64>, Vec<f64>); 4] = Default::default();
    for (i, &x) in s.x.iter().enumerate() {
        for (j, &y) in s.y.iter().enumerate() {
            let k = class(s.relative_rate[i][j], s.violates[i][j]);
            by_class[k].0.push(x);
            by_class[k].1.push(y);
        }
    }
    let mut series: Vec<Series> = Vec::new();
    for (k, (x, y)) in by_class.into_iter().enumerate() {
        // An empty class keeps its palette slot with a non-finite point (drawn as nothing).
        let (x, y) = if x.is_empty() {
            (vec![f64::NAN], vec![f64::NAN])
        } else {
            (x, y)
        };
        series.push(Series {
            label: CLASSES[k].into(),
            x,
            y,
            style: LineStyle::Markers,
        });
    }
    if let Some(c) = r.level_set_c {
        let (cx, cy) = contour(&s.x, &s.y, &s.w2, c);
        if !cx.is_empty() {
            series.push(Series {
                label: format!("W₂ = level_set_c = {c:.3e}"),
                x: cx,
                y: cy,
                style: LineStyle::Solid,
            });
        }
    }
    Figure {
        title: format!(
            "dW₂/dt at {} m, Mach {}: {} flow, {} atmosphere",
            r.reference.altitude_m,
            r.reference.mach,
            serde_plain(&r.flow),
            serde_plain(&r.atmosphere)
        ),
        x_label: format!("{} (other offsets at the box centre)", s.x_label),
        panels: vec![Panel::new(&s.y_label, series)],
        width_px: 1000,
        height_px: 760,
    }
}

fn serde_plain<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|j| j.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Writes one figure per slice, `region_slices_<x>_<y>.png/.svg`, into the existing
/// directory `dir`; returns the paths written.
pub fn write_region_figures(
    r: &RegionResult,
    slices: &[RegionSlice],
    dir: &Path,
) -> Result<Vec<PathBuf>, AnalysisError> {
    let mut paths = Vec::new();
    for s in slices {
        let stem = format!("{REGION_STEM}_{}", s.stem);
        paths.extend(write_figure(&slice_figure(r, s), &dir.join(stem))?);
    }
    Ok(paths)
}
