//! The paper's law and the integral law (`docs/integral-law.md`) flown on the same scenario
//! and case: the tracking errors, the AoA and the integral law's estimates, every curve a
//! recorded column of the two trajectories.

use waverider_analysis::flight::{Sample, SimulationResult};
use waverider_plot::{Figure, LineStyle, Panel, Series};

/// File stem of the comparison figure of a scenario and case: `laws_<scenario>_<case>`.
pub fn laws_stem(scenario: &str, case: &str) -> String {
    format!("laws_{scenario}_{case}")
}

fn series(label: &str, r: &SimulationResult, y: fn(&Sample) -> f64, style: LineStyle) -> Series {
    let s = &r.trajectory.samples;
    Series {
        label: label.into(),
        x: s.iter().map(|s| s.t_s).collect(),
        y: s.iter().map(y).collect(),
        style,
    }
}

/// h − h₀, M − M₀ and α of the paper's law, the integral law and the `others` (name, run:
/// another law flown on the same scenario and case) against time, and the integral law's
/// b̂; `None` when a run was not recorded or the integral law's has no estimates.
pub fn laws_figure(
    paper: &SimulationResult,
    integral: &SimulationResult,
    others: &[(&str, &SimulationResult)],
) -> Option<Figure> {
    let first = integral.trajectory.samples.first()?;
    if paper.trajectory.is_empty()
        || !first.has_estimates()
        || others.iter().any(|(_, r)| r.trajectory.is_empty())
    {
        return None;
    }
    let both = |y_label: &str, y: fn(&Sample) -> f64| {
        let mut lines = vec![
            series("paper's law", paper, y, LineStyle::Solid),
            series("integral law", integral, y, LineStyle::Dashed),
        ];
        for (name, r) in others {
            lines.push(series(&format!("{name} law"), r, y, LineStyle::Solid));
        }
        Panel::new(y_label, lines)
    };
    let panels = vec![
        both("h − h₀ [m]", |s| s.altitude_m - s.reference_altitude_m),
        both("M − M₀", |s| s.mach - s.reference_mach),
        both("α [deg]", |s| s.alpha_deg),
        Panel::new(
            "b̂ [deg], d̂ [m/s²]",
            vec![
                series(
                    "b̂ (lift, as attitude)",
                    integral,
                    |s| s.b_hat_deg.unwrap_or(f64::NAN),
                    LineStyle::Solid,
                ),
                series(
                    "d̂ (thrust − drag)",
                    integral,
                    |s| s.d_hat_mps2.unwrap_or(f64::NAN),
                    LineStyle::Dashed,
                ),
            ],
        ),
    ];
    let s = &integral.summary;
    Some(Figure {
        title: if others.is_empty() {
            format!(
                "The paper's law and the integral law — {}, case {}, {} plant",
                s.scenario, s.case, s.plant
            )
        } else {
            // Three or more laws: a shorter title that fits the figure's width.
            let names: Vec<&str> = others.iter().map(|(n, _)| *n).collect();
            format!(
                "Paper's, integral and {} laws — {}, {}, {} plant",
                names.join(", "),
                s.scenario,
                s.case,
                s.plant
            )
        },
        x_label: "t [s]".into(),
        height_px: 120 + 190 * panels.len() as u32,
        width_px: 1200,
        panels,
    })
}
