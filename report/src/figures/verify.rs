//! Figures of the verification: W₀, W₁, W₂ along a flight on log axes with the increase
//! intervals shaded by cause and the terms of Ẇ₂ stacked (`lyapunov_verification`; for a law
//! with estimates also W_I and the terms of Ẇ_I), and the slices of a region check
//! (`region_slices`).
//!
//! Nothing is computed here but the grouping of recorded numbers: every curve is a column of
//! `lyapunov_terms.csv` (terms summed by cause) or of the region's slice grids.

use super::{write_figure, WrittenFigure};
use crate::error::ReportError;
use std::path::Path;
use waverider_analysis::flight::LyapunovSample;
use waverider_analysis::verify::certify::{Certificate, Leaf, LeafKind};
use waverider_analysis::verify::flight::{
    extended_contributions, CheckedFunction, FlightVerification, IncreaseInterval,
};
use waverider_analysis::verify::region::{RegionResult, RegionSlice};
use waverider_analysis::verify::{self as analysis_verify, Cause};
use waverider_analysis::AnalysisError;
use waverider_design::LyapunovFunction;
use waverider_plot::{Band, Figure, LineStyle, Panel, Rgb, Series, YScale, PALETTE};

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

/// The groups stacked in the Ẇ_I panel of a law with estimates, in palette order: the
/// definite terms, the saturations together, then W₂'s other causes and the extended
/// function's own (`docs/integral-law.md` §9); the small ones together as `other` (the Euler
/// step, the model error outside the directions of (I2), the residual).
const EXTENDED_STACK: [&str; 10] = [
    "definite terms",
    "saturations",
    "atmosphere",
    "input-hold",
    "reduction",
    "estimate-hold",
    "altitude-integral",
    "anti-windup, projection",
    "error-drift",
    "other",
];

/// The group of [`EXTENDED_STACK`] a cause of Ẇ_I belongs to (the definite terms are 0).
fn extended_group(c: Cause) -> usize {
    match c {
        Cause::EtaSaturation
        | Cause::AlphaSaturation
        | Cause::PitchSaturation
        | Cause::DeltaSaturation => 1,
        Cause::Atmosphere => 2,
        Cause::InputHold => 3,
        Cause::Reduction => 4,
        Cause::EstimateHold => 5,
        Cause::AltitudeIntegral => 6,
        Cause::AntiWindup | Cause::Projection => 7,
        Cause::ErrorDrift => 8,
        Cause::AttitudeLag
        | Cause::PitchRateLag
        | Cause::ModelError
        | Cause::Unexplained
        | Cause::EstimateStep => 9,
    }
}

/// For a law with estimates: W₂ and W_I on a log panel (W_I's increase intervals shaded by
/// cause), and the contributions to Ẇ_I / W_I stacked by group with the total.
fn extended_panels(v: &FlightVerification, samples: &[LyapunovSample]) -> Vec<Panel> {
    let with: Vec<(&LyapunovSample, _)> = samples
        .iter()
        .filter_map(|s| s.extended.as_ref().map(|e| (s, e)))
        .collect();
    if with.is_empty() {
        return Vec::new();
    }
    let t: Vec<f64> = with.iter().map(|(s, _)| s.t_s).collect();
    let bands = v
        .increase_intervals
        .iter()
        .filter(|i| i.function == CheckedFunction::WI)
        .map(|i| Band {
            x_start: i.start_s,
            x_end: i.end_s,
            label: format!("W_I increase: {}", i.cause.name()),
            color: PALETTE[extended_group(i.cause)],
        })
        .collect();
    let values = Panel {
        y_label: "W_I [m²/s³]".into(),
        series: vec![
            Series {
                label: "W₂ (corrected model)".into(),
                x: t.clone(),
                y: with.iter().map(|(s, _)| s.along_plant.w2).collect(),
                style: LineStyle::Dashed,
            },
            Series {
                label: "W_I (W₂ + estimate errors)".into(),
                x: t.clone(),
                y: with.iter().map(|(_, e)| e.w).collect(),
                style: LineStyle::Solid,
            },
        ],
        y_scale: YScale::Log10,
        bands,
    };
    let w_max = with.iter().map(|(_, e)| e.w).fold(0.0, f64::max);
    let relative = |w: f64, x: f64| {
        if w > RELATIVE_FLOOR * w_max {
            x / w
        } else {
            f64::NAN
        }
    };
    let grouped: Vec<[f64; 10]> = with
        .iter()
        .map(|(s, e)| {
            let (c, definite) = extended_contributions(s, e);
            let mut g = [0.0; 10];
            g[0] = definite;
            for cause in Cause::ALL {
                g[extended_group(cause)] += c[cause as usize];
            }
            g.map(|x| relative(e.w, x))
        })
        .collect();
    let mut stacked: Vec<Series> = EXTENDED_STACK
        .iter()
        .enumerate()
        .map(|(k, label)| Series {
            label: label.to_string(),
            x: t.clone(),
            y: grouped.iter().map(|g| g[k]).collect(),
            style: LineStyle::StackedArea,
        })
        .collect();
    hide_small(&mut stacked);
    let total = Panel::new(
        "dW_I/dt / W_I [1/s]",
        vec![Series {
            label: "dW_I/dt / W_I along the plant".into(),
            x: t,
            y: with.iter().map(|(_, e)| relative(e.w, e.rate)).collect(),
            style: LineStyle::Solid,
        }],
    );
    vec![values, Panel::new("terms / W_I [1/s]", stacked), total]
}

/// A stacked group too small to see (below 1e-3 of the largest group's peak: round-off, or
/// a saturation that never acts) keeps its colour but gets no legend entry.
fn hide_small(stacked: &mut [Series]) {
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
                    let (c, definite) = analysis_verify::contributions(
                        &s.decomposition,
                        f,
                        s.reduction(f),
                        s.model_error(f),
                    );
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
    hide_small(&mut stacked);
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
    panels.extend(extended_panels(v, samples));
    let n = panels.len() as u32;
    // The extended function's stacked panel lists up to seven groups: taller panels.
    let per_panel = if n > 5 { 250 } else { 210 };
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
        height_px: 120 + per_panel * n,
    })
}

/// Writes [`verification_figure`] into the existing directory `dir` (PNG and SVG, each
/// atomically) and returns the figure written.
pub fn write_verification_figure(
    v: &FlightVerification,
    samples: &[LyapunovSample],
    dir: &Path,
) -> Result<WrittenFigure, ReportError> {
    match verification_figure(v, samples) {
        Some(fig) => write_figure(&fig, &dir.join(VERIFICATION_STEM)),
        None => Err(AnalysisError::NothingRecorded {
            run: format!("verify flight of {}", v.scenario),
        }
        .into()),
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

/// The contour W₂ = `level` of a slice as a solid line, or nothing when the slice does not
/// cross it.
fn contour_series(s: &RegionSlice, level: f64, label: &str) -> Option<Series> {
    let (x, y) = contour(&s.x, &s.y, &s.w2, level);
    (!x.is_empty()).then(|| Series {
        label: label.into(),
        x,
        y,
        style: LineStyle::Solid,
    })
}

/// One slice as a figure: the grid points coloured by the decay class of Ẇ₂/W₂, violations
/// in red, the level set {W₂ = level_set_c} drawn (when the box has one).
fn slice_figure(r: &RegionResult, s: &RegionSlice) -> Figure {
    // The integral law's W_I (estimates at the box centre on the slice) or the paper's W₂.
    let (w, law) = if r.estimate_half_widths.is_some() {
        ("W_I", ", integral law")
    } else {
        ("W₂", "")
    };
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
            label: CLASSES[k].replace("W₂", w),
            x,
            y,
            style: LineStyle::Markers,
        });
    }
    if let Some(c) = r.level_set_c {
        series.extend(contour_series(
            s,
            c,
            &format!("{w} = level_set_c = {c:.3e}"),
        ));
    }
    Figure {
        title: format!(
            "d{w}/dt at {} m, Mach {}{law}: {} flow, {} atmosphere",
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
/// directory `dir`; returns the figures written.
pub fn write_region_figures(
    r: &RegionResult,
    slices: &[RegionSlice],
    dir: &Path,
) -> Result<Vec<WrittenFigure>, ReportError> {
    let mut written = Vec::new();
    for s in slices {
        let stem = format!("{REGION_STEM}_{}", s.stem);
        written.push(write_figure(&slice_figure(r, s), &dir.join(stem))?);
    }
    Ok(written)
}

/// Stem of the certificate slices.
pub const CERTIFICATE_STEM: &str = "certificate_slices";

/// One slice of a certificate: each grid point of `s` (scaled offsets along the slice's two
/// directions, the others at the box centre) coloured by the kind of the leaf that contains
/// it — outside the shell, proven (Ẇ₂ < 0), failed, or left open by the budget — with the
/// shell's boundaries W₂ = c₁ and W₂ = c₂ (sampled W₂ of `s`).
fn certificate_slice_figure(
    c: &Certificate,
    s: &RegionSlice,
    dirs: (usize, usize),
    zoom: &CertificateZoom,
) -> Figure {
    let n = s.x.len();
    let unit = |k: usize| -1.0 + 2.0 * k as f64 / (n.max(2) - 1) as f64;
    // Grid point k of direction d in the certificate's scaled coordinates.
    let grid = |d: usize, k: usize| zoom.center[d] + zoom.half[d] * unit(k);
    // The leaves that meet the slice's plane.
    let leaves: Vec<&Leaf> = c
        .result
        .leaves
        .iter()
        .filter(|l| {
            (0..5)
                .filter(|&i| i != dirs.0 && i != dirs.1)
                .all(|i| l.scaled.lo[i] <= 0.0 && 0.0 <= l.scaled.hi[i])
        })
        .collect();
    let w = if c.cross_time_s == 0.0 {
        "W₂".to_string()
    } else {
        format!("W₂ + {} s·C", c.cross_time_s)
    };
    let proven = format!("proven: d({w})/dt < 0");
    let kinds = [
        (LeafKind::Outside, "outside the shell"),
        (LeafKind::Proven, proven.as_str()),
        (LeafKind::Failed, "failed at the depth limit"),
        (LeafKind::Open, "open: budget exhausted"),
    ];
    let mut by_kind: [(Vec<f64>, Vec<f64>); 4] = Default::default();
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (grid(dirs.0, i), grid(dirs.1, j));
            let leaf = leaves.iter().find(|l| {
                l.scaled.lo[dirs.0] <= a
                    && a <= l.scaled.hi[dirs.0]
                    && l.scaled.lo[dirs.1] <= b
                    && b <= l.scaled.hi[dirs.1]
            });
            if let Some(l) = leaf {
                let k = kinds
                    .iter()
                    .position(|(kind, _)| *kind == l.kind)
                    .unwrap_or(3);
                by_kind[k].0.push(s.x[i]);
                by_kind[k].1.push(s.y[j]);
            }
        }
    }
    let mut series: Vec<Series> = by_kind
        .into_iter()
        .zip(kinds)
        .map(|((x, y), (_, label))| {
            let (x, y) = if x.is_empty() {
                (vec![f64::NAN], vec![f64::NAN])
            } else {
                (x, y)
            };
            Series {
                label: label.into(),
                x,
                y,
                style: LineStyle::Markers,
            }
        })
        .collect();
    for (name, level) in [("c₁", c.result.settings.c1), ("c₂", c.result.settings.c2)] {
        series.extend(contour_series(
            s,
            level,
            &format!("{w} = {name} = {level:.3e}"),
        ));
    }
    Figure {
        title: format!(
            "certificate, {} m, M {}: {}, {} boxes, {:.1} % proven",
            c.altitude_m,
            c.mach,
            serde_plain(&c.result.outcome),
            c.result.boxes,
            100.0 * c.result.proven_volume_fraction
        ),
        x_label: format!("{} (other offsets at the box centre)", s.x_label),
        panels: vec![Panel::new(&s.y_label, series)],
        width_px: 1000,
        height_px: 760,
    }
}

/// The part of the certificate's box a slice figure shows, in its scaled coordinates
/// (centre and half-width per direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertificateZoom {
    /// Centre, scaled.
    pub center: [f64; 5],
    /// Half-width, scaled.
    pub half: [f64; 5],
}

impl CertificateZoom {
    /// The smallest box centred on the certificate's box centre (so that the slices pass
    /// through it) that holds every leaf not outside the shell, with a 10 % margin, within
    /// the box; the whole box when every leaf is outside.
    pub fn of(c: &Certificate) -> CertificateZoom {
        let mut reach = [0.0f64; 5];
        for l in c
            .result
            .leaves
            .iter()
            .filter(|l| l.kind != LeafKind::Outside)
        {
            for (i, r) in reach.iter_mut().enumerate() {
                *r = r.max(l.scaled.lo[i].abs()).max(l.scaled.hi[i].abs());
            }
        }
        CertificateZoom {
            center: [0.0; 5],
            half: reach.map(|r| if r > 0.0 { (1.1 * r).min(1.0) } else { 1.0 }),
        }
    }

    /// `verify region` settings whose box is this zoom of `region`'s (for the slices).
    pub fn region(
        &self,
        region: &analysis_verify::RegionSettings,
    ) -> analysis_verify::RegionSettings {
        let h = region.half_widths;
        let o = region.center;
        let half = [
            h.altitude_m,
            h.speed_mps,
            h.gamma_deg,
            h.theta_deg,
            h.q_deg_s,
        ];
        let off = [
            o.altitude_m,
            o.speed_mps,
            o.gamma_deg,
            o.theta_deg,
            o.q_deg_s,
        ];
        let c: [f64; 5] = std::array::from_fn(|i| off[i] + self.center[i] * half[i]);
        let w: [f64; 5] = std::array::from_fn(|i| self.half[i] * half[i]);
        analysis_verify::RegionSettings {
            half_widths: analysis_verify::RegionBox {
                altitude_m: w[0],
                speed_mps: w[1],
                gamma_deg: w[2],
                theta_deg: w[3],
                q_deg_s: w[4],
            },
            center: analysis_verify::RegionCenter {
                altitude_m: c[0],
                speed_mps: c[1],
                gamma_deg: c[2],
                theta_deg: c[3],
                q_deg_s: c[4],
            },
            ..*region
        }
    }
}

/// Writes one figure per slice of `slices` (from [`waverider_analysis::verify::region_slices`] on
/// `zoom.region(..)` of the certificate's box: the slices' grid is the zoom's),
/// `certificate_slices_<x>_<y>.png/.svg`, into `dir`.
pub fn write_certificate_figures(
    c: &Certificate,
    slices: &[RegionSlice],
    zoom: &CertificateZoom,
    dir: &Path,
) -> Result<Vec<WrittenFigure>, ReportError> {
    let mut written = Vec::new();
    for s in slices {
        let dirs = match s.stem.as_str() {
            "altitude_speed" => (0, 1),
            "altitude_gamma" => (0, 2),
            _ => continue,
        };
        let stem = format!("{CERTIFICATE_STEM}_{}", s.stem);
        written.push(write_figure(
            &certificate_slice_figure(c, s, dirs, zoom),
            &dir.join(stem),
        )?);
    }
    Ok(written)
}
