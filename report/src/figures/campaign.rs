//! Figures of a robustness campaign: percentile bands of the runs' traces over time and
//! histograms of the largest pitch rate and of the final altitude error.
//!
//! The bands and the histograms are computed by [`waverider_analysis::montecarlo`]
//! ([`trace_bands`], [`campaign_statistics`](waverider_analysis::montecarlo::campaign_statistics));
//! here they are only drawn.

use super::{write_figure, WrittenFigure};
use crate::error::ReportError;
use std::path::Path;
use waverider_analysis::montecarlo::{trace_bands, CampaignHistograms, Trace};
use waverider_plot::{Figure, LineStyle, Panel, Series};

/// The campaign's figures, written into the existing directory `dir`:
/// `montecarlo_bands` (5–95 % bands and median of h, Mach and α over time, from `traces`;
/// skipped without traces) and `montecarlo_histograms_q`, `montecarlo_histograms_altitude`
/// (histograms of the largest |q| and of the final |h − h₀| of the `runs` runs, as steps).
pub fn write_campaign_figures(
    histograms: &CampaignHistograms,
    runs: usize,
    traces: &[Trace],
    scenario: &str,
    dir: &Path,
) -> Result<Vec<WrittenFigure>, ReportError> {
    let line = |label: &str, x: Vec<f64>, y: Vec<f64>, style: LineStyle| Series {
        label: label.into(),
        x,
        y,
        style,
    };
    let mut paths = Vec::new();
    let bands = trace_bands(traces);
    if !bands.is_empty() {
        let t: Vec<f64> = bands.iter().map(|b| b.0).collect();
        let panel = |label: &str, c: usize| {
            // One dashed series for both band edges (NaN between them), the median solid.
            let mut x = t.clone();
            x.push(f64::NAN);
            x.extend(t.iter().copied());
            let mut y: Vec<f64> = bands.iter().map(|b| b.1[c][0]).collect();
            y.push(f64::NAN);
            y.extend(bands.iter().map(|b| b.1[c][2]));
            Panel::new(
                label,
                vec![
                    line(
                        "median",
                        t.clone(),
                        bands.iter().map(|b| b.1[c][1]).collect(),
                        LineStyle::Solid,
                    ),
                    line("5 % and 95 %", x, y, LineStyle::Dashed),
                ],
            )
        };
        let fig = Figure {
            title: format!("{scenario}: {} runs, percentile bands", traces.len()),
            x_label: "t [s]".into(),
            panels: vec![panel("h [m]", 0), panel("Mach", 1), panel("α [deg]", 2)],
            width_px: 1200,
            height_px: 120 + 3 * 220,
        };
        paths.push(write_figure(&fig, &dir.join("montecarlo_bands"))?);
    }
    for (stem, label, histogram) in [
        (
            "montecarlo_histogram_q",
            "largest |q| of a run [deg/s]",
            &histograms.max_abs_q_deg_s,
        ),
        (
            "montecarlo_histogram_altitude",
            "|final altitude error| [m]",
            &histograms.abs_final_altitude_error_m,
        ),
    ] {
        let (c, n) = (&histogram.centres, &histogram.counts);
        if c.is_empty() {
            continue;
        }
        // Steps: each bin drawn flat across its width.
        let w = if c.len() > 1 { c[1] - c[0] } else { 1.0 };
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for (ci, ni) in c.iter().zip(n) {
            x.extend([ci - w / 2.0, ci + w / 2.0]);
            y.extend([*ni, *ni]);
        }
        let fig = Figure {
            title: format!("{scenario}: {runs} runs"),
            x_label: label.into(),
            panels: vec![Panel::new(
                "runs per bin",
                vec![line("", x, y, LineStyle::Solid)],
            )],
            width_px: 900,
            height_px: 500,
        };
        paths.push(write_figure(&fig, &dir.join(stem))?);
    }
    Ok(paths)
}
