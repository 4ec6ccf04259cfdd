//! The paper's figures (AIAA 2009-7290, Figs. 4–7, and the Lyapunov functions) arranged from
//! a recorded run.
//!
//! Nothing is computed here: every curve is a recorded column of the [`Trajectory`] (the
//! references are the ones the controller tracked at each sample), possibly restricted to a
//! time window, and the only other numbers are the vehicle's AoA limits. Which figures apply
//! is decided from the scenario's content, not its name ([`paper_figures`]):
//!
//! | figure | stem | when |
//! |---|---|---|
//! | Fig. 4, altitude vs distance | [`FIG4_STEM`] | always |
//! | Fig. 5, h, Mach, η over time | [`FIG5_STEM`] | always |
//! | Fig. 6, zoom on a reference step | [`FIG6_STEM`] | the run reaches a reference step |
//! | Fig. 7, the first 50 s of a launch | [`FIG7_STEM`] | free (untrimmed) start |
//! | W₀, W₁, W₂ over time | [`LYAPUNOV_STEM`] | always |
//! | b̂, d̂, r̂ over time | [`ESTIMATES_STEM`] | the integral law |

use super::{write_figure, WrittenFigure};
use crate::error::ReportError;
use std::ops::Range;
use std::path::Path;
use waverider_analysis::flight::{Sample, SimulationResult, Trajectory};
use waverider_analysis::scenario::{Scenario, StartKind};
use waverider_analysis::AnalysisError;
use waverider_model::VehicleParams;
use waverider_plot::{Figure, LineStyle, Panel, Series, YScale};

/// File stem of Fig. 4 (altitude vs distance).
pub const FIG4_STEM: &str = "fig4_altitude_vs_distance";
/// File stem of Fig. 5 (altitude, Mach and throttle over time).
pub const FIG5_STEM: &str = "fig5_altitude_mach_throttle";
/// File stem of Fig. 6 (zoom on a reference step).
pub const FIG6_STEM: &str = "fig6_step_zoom";
/// File stem of Fig. 7 (the first seconds after a free start).
pub const FIG7_STEM: &str = "fig7_launch";
/// File stem of the Lyapunov-function figure.
pub const LYAPUNOV_STEM: &str = "lyapunov";
/// The integral law's estimates over time.
pub const ESTIMATES_STEM: &str = "estimates";

/// Time of the step the paper zooms on in Fig. 6, s: preferred when the scenario has a step
/// there.
pub const PAPER_ZOOM_STEP_S: f64 = 2000.0;
/// Fig. 6 window starts this long before the step, s.
pub const ZOOM_BEFORE_S: f64 = 50.0;
/// Fig. 6 window ends this long after the step, s.
pub const ZOOM_AFTER_S: f64 = 450.0;
/// Fig. 7 shows this long from the start of the run, s.
pub const LAUNCH_WINDOW_S: f64 = 50.0;

/// Width of every figure, px.
const WIDTH_PX: u32 = 1200;
/// Height per stacked panel, px (plus a fixed part for title and x axis).
const PANEL_PX: u32 = 190;
/// Fixed part of the height, px.
const FRAME_PX: u32 = 120;

/// Indices of the samples with `t0 ≤ t ≤ t1`, by binary search on the (increasing) times.
///
/// ```
/// use waverider_report::figures::paper::time_window;
/// let t = [0.0, 1.0, 2.0, 3.0, 4.0];
/// assert_eq!(time_window(&t, 0.5, 3.0), 1..4);
/// assert_eq!(time_window(&t, 5.0, 6.0), 5..5);
/// ```
pub fn time_window(t_s: &[f64], t0: f64, t1: f64) -> Range<usize> {
    let start = t_s.partition_point(|&t| t < t0);
    let end = t_s.partition_point(|&t| t <= t1).max(start);
    start..end
}

/// The reference steps of a scenario, s: the times (after 0) at which the reference
/// altitude or Mach number changes.
pub fn reference_steps(scenario: &Scenario) -> Vec<f64> {
    scenario
        .references
        .windows(2)
        .filter(|w| w[1].altitude_m != w[0].altitude_m || w[1].mach != w[0].mach)
        .map(|w| w[1].t_s)
        .filter(|&t| t > 0.0)
        .collect()
}

/// The step Fig. 6 zooms on: [`PAPER_ZOOM_STEP_S`] if the scenario has a step there and the
/// run reached it, else the first step the run reached; `None` without one.
pub fn zoom_step(result: &SimulationResult, scenario: &Scenario) -> Option<f64> {
    let t_end = result.trajectory.samples.last()?.t_s;
    let steps: Vec<f64> = reference_steps(scenario)
        .into_iter()
        .filter(|&t| t <= t_end)
        .collect();
    steps
        .iter()
        .copied()
        .find(|&t| (t - PAPER_ZOOM_STEP_S).abs() < 1e-9)
        .or_else(|| steps.first().copied())
}

/// "scenario, case, plant" (and where the run stopped, if it did not complete).
fn run_label(result: &SimulationResult) -> String {
    let s = &result.summary;
    let mut label = format!("{}, case {}, {} plant", s.scenario, s.case, s.plant);
    if !s.completed {
        label.push_str(&format!(", stopped at {:.2} s", s.duration_s));
    }
    label
}

fn solid(label: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: LineStyle::Solid,
    }
}

fn dashed(label: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: LineStyle::Dashed,
    }
}

fn panel(y_label: &str, series: Vec<Series>) -> Panel {
    Panel::new(y_label, series)
}

fn figure(title: String, x_label: &str, panels: Vec<Panel>) -> Figure {
    let n = panels.len() as u32;
    Figure {
        title,
        x_label: x_label.into(),
        height_px: FRAME_PX + PANEL_PX * n.max(2),
        width_px: WIDTH_PX,
        panels,
    }
}

/// A time window of the trajectory's columns.
struct Window<'a> {
    traj: &'a Trajectory,
    range: Range<usize>,
}

impl<'a> Window<'a> {
    fn new(traj: &'a Trajectory, range: Range<usize>) -> Self {
        Window { traj, range }
    }

    fn all(traj: &'a Trajectory) -> Self {
        Window {
            traj,
            range: 0..traj.len(),
        }
    }

    /// One column over the window, e.g. `w.col(|s| s.alpha_deg)`.
    fn col(&self, c: fn(&Sample) -> f64) -> Vec<f64> {
        self.traj.samples[self.range.clone()]
            .iter()
            .map(c)
            .collect()
    }

    fn col_scaled(&self, c: fn(&Sample) -> f64, k: f64) -> Vec<f64> {
        self.traj.samples[self.range.clone()]
            .iter()
            .map(|s| c(s) * k)
            .collect()
    }

    fn t(&self) -> Vec<f64> {
        self.col(|s| s.t_s)
    }

    /// First and last time of the window.
    fn ends(&self) -> Vec<f64> {
        vec![
            self.traj.samples[self.range.start].t_s,
            self.traj.samples[self.range.end - 1].t_s,
        ]
    }

    fn is_empty(&self) -> bool {
        self.range.is_empty()
    }

    /// The AoA panel: α, and the AoA limits dashed across the window (one series, one
    /// legend entry: the two lines are separated by a NaN break).
    fn alpha_panel(&self, vehicle: &VehicleParams) -> Panel {
        let (lo, hi) = (vehicle.limits.alpha_min_deg, vehicle.limits.alpha_max_deg);
        let ends = self.ends();
        panel(
            "α [deg]",
            vec![
                solid("α", self.t(), self.col(|s| s.alpha_deg)),
                dashed(
                    &format!("AoA limits ({lo}, {hi} deg)"),
                    vec![ends[0], ends[1], f64::NAN, ends[0], ends[1]],
                    vec![hi, hi, f64::NAN, lo, lo],
                ),
            ],
        )
    }

    /// h with its reference h₀ dashed, and, where the integral law's climb governor
    /// deferred a climb (I10), the altitude it steered to, dashed too.
    fn altitude_panel(&self) -> Panel {
        let reference = self.col(|s| s.reference_altitude_m);
        let governed = self.col(|s| s.governed_altitude_m.unwrap_or(s.reference_altitude_m));
        let governor_acted = governed.iter().zip(&reference).any(|(g, r)| g != r);
        let mut lines = vec![
            solid("h", self.t(), self.col(|s| s.altitude_m)),
            dashed("h₀ (reference)", self.t(), reference),
        ];
        if governor_acted {
            lines.push(dashed("h_g (climb governor)", self.t(), governed));
        }
        panel("h [m]", lines)
    }

    fn mach_panel(&self) -> Panel {
        panel(
            "Mach [-]",
            vec![
                solid("M", self.t(), self.col(|s| s.mach)),
                dashed("M₀ (reference)", self.t(), self.col(|s| s.reference_mach)),
            ],
        )
    }

    fn single(&self, y_label: &str, label: &str, c: fn(&Sample) -> f64) -> Panel {
        panel(y_label, vec![solid(label, self.t(), self.col(c))])
    }
}

/// Fig. 4: altitude (km) against ground distance (km), the reference altitude dashed.
/// `None` when nothing was recorded.
pub fn fig4_altitude_vs_distance(result: &SimulationResult) -> Option<Figure> {
    let tr = &result.trajectory;
    let w = Window::all(tr);
    if w.is_empty() {
        return None;
    }
    let x = w.col(|s| s.distance_km);
    let mut fig = figure(
        format!("Fig. 4, altitude vs distance — {}", run_label(result)),
        "distance [km]",
        vec![panel(
            "h [km]",
            vec![
                solid("h", x.clone(), w.col_scaled(|s| s.altitude_m, 1e-3)),
                dashed(
                    "h₀ (reference)",
                    x,
                    w.col_scaled(|s| s.reference_altitude_m, 1e-3),
                ),
            ],
        )],
    );
    fig.height_px = 650;
    Some(fig)
}

/// Fig. 5: altitude and Mach number with their references dashed, and the throttle, over
/// the whole run. `None` when nothing was recorded.
pub fn fig5_altitude_mach_throttle(result: &SimulationResult) -> Option<Figure> {
    let tr = &result.trajectory;
    let w = Window::all(tr);
    if w.is_empty() {
        return None;
    }
    Some(figure(
        format!("Fig. 5, altitude, Mach, throttle — {}", run_label(result)),
        "t [s]",
        vec![
            w.altitude_panel(),
            w.mach_panel(),
            w.single("η [-]", "η", |s| s.eta),
        ],
    ))
}

/// Fig. 6: zoom on the reference step at `t_step_s`, over
/// `[t_step − ZOOM_BEFORE_S, t_step + ZOOM_AFTER_S]` clipped to the run: h and Mach with
/// their references, γ, α with the AoA limits, δ. `None` if the window holds no sample.
pub fn fig6_step_zoom(
    result: &SimulationResult,
    vehicle: &VehicleParams,
    t_step_s: f64,
) -> Option<Figure> {
    let tr = &result.trajectory;
    let w = Window::new(
        tr,
        time_window(
            &tr.column(|s| s.t_s),
            t_step_s - ZOOM_BEFORE_S,
            t_step_s + ZOOM_AFTER_S,
        ),
    );
    if w.is_empty() {
        return None;
    }
    Some(figure(
        format!("Fig. 6, step at {t_step_s} s — {}", run_label(result)),
        "t [s]",
        vec![
            w.altitude_panel(),
            w.mach_panel(),
            w.single("γ [deg]", "γ", |s| s.gamma_deg),
            w.alpha_panel(vehicle),
            w.single("δ [deg]", "δ", |s| s.delta_deg),
        ],
    ))
}

/// Fig. 7: the first [`LAUNCH_WINDOW_S`] of the run: θ with the attitude command θ_c
/// dashed, q, α with the AoA limits, γ, δ. `None` if nothing was recorded.
pub fn fig7_launch(result: &SimulationResult, vehicle: &VehicleParams) -> Option<Figure> {
    let tr = &result.trajectory;
    let t0 = tr.samples.first()?.t_s;
    let w = Window::new(
        tr,
        time_window(&tr.column(|s| s.t_s), t0, t0 + LAUNCH_WINDOW_S),
    );
    if w.is_empty() {
        return None;
    }
    Some(figure(
        format!("Fig. 7, launch — {}", run_label(result)),
        "t [s]",
        vec![
            panel(
                "θ [deg]",
                vec![
                    solid("θ", w.t(), w.col(|s| s.theta_deg)),
                    dashed("θ_c (command)", w.t(), w.col(|s| s.theta_c_deg)),
                ],
            ),
            w.single("q [deg/s]", "q", |s| s.q_deg_s),
            w.alpha_panel(vehicle),
            w.single("γ [deg]", "γ", |s| s.gamma_deg),
            w.single("δ [deg]", "δ", |s| s.delta_deg),
        ],
    ))
}

/// The Lyapunov functions W₀ (29), W₁ (35), W₂ (38) over the run, one panel each (their
/// scales differ by orders of magnitude). `None` when nothing was recorded.
pub fn lyapunov_figure(result: &SimulationResult) -> Option<Figure> {
    let tr = &result.trajectory;
    let w = Window::all(tr);
    if w.is_empty() {
        return None;
    }
    // W ≥ 0 spans decades (a launch from 1e3 to 1e-1, a trimmed start from 1e-13): log axes,
    // unless a function is nowhere positive (then there is nothing to draw on a log axis).
    let log = |mut p: Panel| {
        if p.series.iter().any(|s| s.y.iter().any(|v| *v > 0.0)) {
            p.y_scale = YScale::Log10;
        }
        p
    };
    // One panel per function the law labels (the paper's three; one for a law with one).
    let columns: [fn(&Sample) -> f64; 3] = [|s| s.w0, |s| s.w1, |s| s.w2];
    let panels = result
        .summary
        .lyapunov_labels
        .iter()
        .zip(columns)
        .filter(|(label, _)| !label.is_empty())
        .map(|(label, col)| {
            let name = label.split(" [").next().unwrap_or(label);
            log(w.single(label, name, col))
        })
        .collect();
    Some(figure(
        format!("Lyapunov functions — {}", run_label(result)),
        "t [s]",
        panels,
    ))
}

/// The integral law's estimates b̂, d̂, r̂ (`docs/integral-law.md`, (I1)) over the run, one
/// panel each; `None` for a law without estimates or when nothing was recorded.
pub fn estimates_figure(result: &SimulationResult) -> Option<Figure> {
    let tr = &result.trajectory;
    let w = Window::all(tr);
    if w.is_empty() || !tr.samples[0].has_estimates() {
        return None;
    }
    Some(figure(
        format!(
            "Integral law: model-error estimates — {}",
            run_label(result)
        ),
        "t [s]",
        vec![
            w.single("b̂ [deg]", "b̂ (lift, as attitude)", |s| {
                s.b_hat_deg.unwrap_or(f64::NAN)
            }),
            w.single("d̂ [m/s²]", "d̂ (thrust − drag)", |s| {
                s.d_hat_mps2.unwrap_or(f64::NAN)
            }),
            w.single("r̂ [deg/s²]", "r̂ (pitching moment)", |s| {
                s.r_hat_deg_s2.unwrap_or(f64::NAN)
            }),
        ],
    ))
}

/// The paper's figures that apply to this run, as (file stem, figure), in the order Fig. 4,
/// Fig. 5, Fig. 6, Fig. 7, Lyapunov.
///
/// Fig. 4, Fig. 5 and the Lyapunov figure are always produced; Fig. 6 when the run reached a
/// reference step ([`zoom_step`]: the one at 2000 s if there is one, else the first); Fig. 7
/// when the scenario starts free (untrimmed). Nothing is returned when the trajectory was
/// not recorded.
pub fn paper_figures(
    result: &SimulationResult,
    scenario: &Scenario,
    vehicle: &VehicleParams,
) -> Vec<(String, Figure)> {
    let mut out = Vec::new();
    let mut push = |stem: &str, fig: Option<Figure>| {
        if let Some(f) = fig {
            out.push((stem.to_string(), f));
        }
    };
    push(FIG4_STEM, fig4_altitude_vs_distance(result));
    push(FIG5_STEM, fig5_altitude_mach_throttle(result));
    if let Some(t_step) = zoom_step(result, scenario) {
        push(FIG6_STEM, fig6_step_zoom(result, vehicle, t_step));
    }
    if scenario.start.kind == StartKind::Free {
        push(FIG7_STEM, fig7_launch(result, vehicle));
    }
    push(LYAPUNOV_STEM, lyapunov_figure(result));
    push(ESTIMATES_STEM, estimates_figure(result));
    out
}

/// Writes [`paper_figures`] into the existing directory `dir` as `<stem>.png` and
/// `<stem>.svg` (each atomically) and returns the figures written.
/// Refuses a run whose trajectory was not recorded.
pub fn write_paper_figures(
    result: &SimulationResult,
    scenario: &Scenario,
    vehicle: &VehicleParams,
    dir: &Path,
) -> Result<Vec<WrittenFigure>, ReportError> {
    if result.trajectory.is_empty() {
        return Err(AnalysisError::NothingRecorded {
            run: run_label(result),
        }
        .into());
    }
    let mut written = Vec::new();
    for (stem, fig) in paper_figures(result, scenario, vehicle) {
        written.push(write_figure(&fig, &dir.join(stem))?);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use waverider_analysis::flight::{FinalState, Integrator, SaturationFractions, Summary};
    use waverider_analysis::scenario::EMBEDDED_SCENARIOS;

    fn vehicle() -> VehicleParams {
        VehicleParams::default_vehicle()
    }

    fn scenario(name: &str) -> Scenario {
        assert!(EMBEDDED_SCENARIOS.iter().any(|(n, _)| *n == name));
        Scenario::load(name, &vehicle()).unwrap()
    }

    /// A synthetic run of `scenario` sampled every `dt` s up to `t_end`: the recorded
    /// references follow the schedule, the state is made up (figures compute nothing).
    fn fake_run(scenario: &Scenario, dt: f64, t_end: f64) -> SimulationResult {
        let n = (t_end / dt).round() as usize + 1;
        let mut tr = Trajectory::default();
        for k in 0..n {
            let t = k as f64 * dt;
            let r = scenario
                .references
                .iter()
                .rev()
                .find(|r| r.t_s <= t)
                .unwrap();
            tr.samples.push(Sample {
                t_s: t,
                altitude_m: r.altitude_m - 100.0 * (-t / 50.0).exp(),
                speed_mps: r.mach * 295.0,
                mach: r.mach - 0.01,
                gamma_deg: (t / 10.0).sin(),
                theta_deg: 2.0 + (t / 10.0).sin(),
                alpha_deg: 2.0,
                q_deg_s: (t / 10.0).cos() * 0.1,
                eta: 0.5,
                delta_deg: 1.0,
                mass_kg: 5000.0 - t * 0.1,
                w0: (-t).exp(),
                w1: (-t).exp() * 10.0,
                w2: (-t).exp() * 100.0,
                distance_km: t * 1.5,
                reference_altitude_m: r.altitude_m,
                reference_mach: r.mach,
                theta_c_deg: 2.0,
                saturation_bits: 0,
                b_hat_deg: None,
                d_hat_mps2: None,
                r_hat_deg_s2: None,
                governed_altitude_m: None,
            });
        }
        let summary = Summary {
            scenario: scenario.name.clone(),
            case: "nominal".into(),
            plant: "truth".into(),
            integrator: Integrator::Rk4,
            dt_s: dt,
            steps: n - 1,
            duration_s: t_end,
            completed: (t_end - scenario.duration_s).abs() < 1e-9,
            r#final: FinalState {
                t_s: t_end,
                altitude_m: 0.0,
                mach: 0.0,
                gamma_deg: 0.0,
                alpha_deg: 0.0,
                q_deg_s: 0.0,
                mass_kg: 0.0,
                distance_km: 0.0,
            },
            max_alpha_deg: 2.0,
            min_alpha_deg: 2.0,
            settling_time_s: 1.0,
            max_alpha_deg_after_1s: 2.0,
            min_alpha_deg_after_1s: 2.0,
            max_abs_q_deg_s: 0.1,
            max_abs_q_deg_s_after_1s: 0.1,
            fuel_used_kg: 0.0,
            saturation_fractions: SaturationFractions::default(),
            segments: vec![],
            events: vec![],
            law: "paper".into(),
            final_law_states: vec![],
            lyapunov_labels: waverider_design::PAPER_LYAPUNOV_LABELS.map(String::from),
        };
        SimulationResult {
            summary,
            trajectory: tr,
        }
    }

    fn stems(figs: &[(String, Figure)]) -> Vec<&str> {
        figs.iter().map(|(s, _)| s.as_str()).collect()
    }

    fn x_of(fig: &Figure, panel: usize) -> &[f64] {
        &fig.panels[panel].series[0].x
    }

    #[test]
    fn time_window_by_binary_search() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.5).collect();
        assert_eq!(time_window(&t, 10.0, 20.0), 20..41);
        assert_eq!(time_window(&t, -5.0, 1.0), 0..3);
        assert_eq!(time_window(&t, 45.2, 1e9), 91..101);
        assert_eq!(time_window(&t, 60.0, 70.0), 101..101);
        assert_eq!(time_window(&t, 20.0, 10.0), 40..40);
        assert_eq!(time_window(&[], 0.0, 1.0), 0..0);
    }

    #[test]
    fn stems_per_scenario_kind() {
        let v = vehicle();
        let cruise = scenario("paper-cruise");
        let r = fake_run(&cruise, 1.0, cruise.duration_s);
        assert_eq!(
            stems(&paper_figures(&r, &cruise, &v)),
            [FIG4_STEM, FIG5_STEM, FIG6_STEM, LYAPUNOV_STEM]
        );
        let step = scenario("altitude-step");
        let r = fake_run(&step, 0.1, step.duration_s);
        assert_eq!(
            stems(&paper_figures(&r, &step, &v)),
            [FIG4_STEM, FIG5_STEM, FIG6_STEM, LYAPUNOV_STEM]
        );
        let launch = scenario("unhealthy-launch");
        let r = fake_run(&launch, 0.01, launch.duration_s);
        assert_eq!(
            stems(&paper_figures(&r, &launch, &v)),
            [FIG4_STEM, FIG5_STEM, FIG7_STEM, LYAPUNOV_STEM]
        );
        // Nothing recorded, nothing drawn.
        let mut empty = r.clone();
        empty.trajectory = Trajectory::default();
        assert!(paper_figures(&empty, &launch, &v).is_empty());
        let dir = tempfile::tempdir().unwrap();
        let err = write_paper_figures(&empty, &launch, &v, dir.path()).unwrap_err();
        assert!(err.to_string().contains("not recorded"), "{err}");
    }

    #[test]
    fn zoom_picks_the_paper_step_else_the_first_reached() {
        let cruise = scenario("paper-cruise");
        assert_eq!(reference_steps(&cruise), [1000.0, 2000.0, 3000.0, 4000.0]);
        let r = fake_run(&cruise, 1.0, cruise.duration_s);
        assert_eq!(zoom_step(&r, &cruise), Some(2000.0));
        // A run that stopped at 1500 s never reached the 2000 s step.
        let r = fake_run(&cruise, 1.0, 1500.0);
        assert_eq!(zoom_step(&r, &cruise), Some(1000.0));
        let r = fake_run(&cruise, 1.0, 900.0);
        assert_eq!(zoom_step(&r, &cruise), None);
        assert_eq!(
            stems(&paper_figures(&r, &cruise, &vehicle())),
            [FIG4_STEM, FIG5_STEM, LYAPUNOV_STEM]
        );
        let step = scenario("altitude-step");
        let r = fake_run(&step, 0.1, step.duration_s);
        assert_eq!(zoom_step(&r, &step), Some(10.0));
        // A repeated reference is no step.
        let mut flat = step.clone();
        flat.references[1].altitude_m = flat.references[0].altitude_m;
        flat.references[1].mach = flat.references[0].mach;
        assert!(reference_steps(&flat).is_empty());
    }

    #[test]
    fn windows_are_sliced() {
        let v = vehicle();
        let cruise = scenario("paper-cruise");
        let r = fake_run(&cruise, 0.5, cruise.duration_s);
        let f6 = fig6_step_zoom(&r, &v, 2000.0).unwrap();
        assert_eq!(f6.panels.len(), 5);
        for p in 0..5 {
            let x = x_of(&f6, p);
            assert_eq!(x.first(), Some(&1950.0));
            assert_eq!(x.last(), Some(&2450.0));
            assert_eq!(x.len(), 1001);
        }
        // The limits span the window, at the vehicle's values.
        let alpha = &f6.panels[3];
        let limits = &alpha.series[1];
        let (lo, hi) = (v.limits.alpha_min_deg, v.limits.alpha_max_deg);
        let finite =
            |v: &[f64]| -> Vec<f64> { v.iter().copied().filter(|x| x.is_finite()).collect() };
        assert_eq!(finite(&limits.x), [1950.0, 2450.0, 1950.0, 2450.0]);
        assert_eq!(finite(&limits.y), [hi, hi, lo, lo]);
        assert!(
            limits.y[2].is_nan(),
            "the two limit lines are separate segments"
        );
        assert_eq!(limits.style, LineStyle::Dashed);
        // The recorded values, not recomputed ones: h at 2000 s is sample 4000.
        let h = &f6.panels[0].series[0];
        let i = h.x.iter().position(|&t| t == 2000.0).unwrap();
        assert_eq!(h.y[i], r.trajectory.samples[4000].altitude_m);
        assert_eq!(f6.panels[0].series[1].style, LineStyle::Dashed);

        // Clipped to the run: the altitude step at 10 s starts at 0 s, ends at 400 s.
        let step = scenario("altitude-step");
        let r = fake_run(&step, 0.1, step.duration_s);
        let f6 = fig6_step_zoom(&r, &v, 10.0).unwrap();
        assert_eq!(x_of(&f6, 0).first(), Some(&0.0));
        assert_eq!(x_of(&f6, 0).last(), Some(&400.0));

        // Fig. 7: the first 50 s of a 60 s launch.
        let launch = scenario("unhealthy-launch");
        let r = fake_run(&launch, 0.01, launch.duration_s);
        let f7 = fig7_launch(&r, &v).unwrap();
        assert_eq!(f7.panels.len(), 5);
        let x = x_of(&f7, 0);
        assert_eq!(x.len(), 5001);
        assert_eq!(*x.last().unwrap(), r.trajectory.samples[5000].t_s);
        assert_eq!(
            f7.panels[0].series[1].y[..],
            r.trajectory.column(|s| s.theta_c_deg)[..5001]
        );

        // Fig. 4 in km against km.
        let f4 = fig4_altitude_vs_distance(&r).unwrap();
        assert_eq!(
            f4.panels[0].series[0].x,
            r.trajectory.column(|s| s.distance_km)
        );
        assert_eq!(
            f4.panels[0].series[0].y[0],
            r.trajectory.samples[0].altitude_m * 1e-3
        );
    }

    #[test]
    fn titles_name_scenario_case_plant() {
        let v = vehicle();
        let cruise = scenario("paper-cruise");
        let r = fake_run(&cruise, 1.0, 1500.0);
        for (_, f) in paper_figures(&r, &cruise, &v) {
            assert!(
                f.title
                    .contains("paper-cruise, case nominal, truth plant, stopped at 1500.00 s"),
                "{}",
                f.title
            );
            assert!(f.x_label.contains('['));
            assert!(f.panels.iter().all(|p| p.y_label.contains('[')));
        }
    }

    #[test]
    fn figures_are_written() {
        let v = vehicle();
        let launch = scenario("unhealthy-launch");
        let r = fake_run(&launch, 0.01, launch.duration_s);
        let dir = tempfile::tempdir().unwrap();
        let written = write_paper_figures(&r, &launch, &v, dir.path()).unwrap();
        let paths = crate::figures::paths(&written);
        assert_eq!(paths.len(), 8);
        for stem in [FIG4_STEM, FIG5_STEM, FIG7_STEM, LYAPUNOV_STEM] {
            for ext in ["png", "svg"] {
                let p = dir.path().join(format!("{stem}.{ext}"));
                assert!(paths.contains(&p), "{}", p.display());
                assert!(std::fs::metadata(&p).unwrap().len() > 1000);
            }
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 8);
        // A missing directory is an error naming it.
        let missing = dir.path().join("nope");
        let err = write_paper_figures(&r, &launch, &v, &missing).unwrap_err();
        assert!(err.to_string().contains("nope"), "{err}");
    }
}
