//! `waverider simulate`.

use super::error::FailedRun;
use super::law::FlownLaw;
use super::law::{load_law, LawArg};
use super::table::{num, KeyValues, Table};
use super::{load_vehicle, to_json, Cli};
use anyhow::Context;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;
use waverider_analysis::flight::{
    simulate, EventKind, FlightSettings, Integrator, LawDesign, Progress, SimulationSettings,
    Summary, TrackingCriteria,
};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::{AnalysisError, BuiltinVehicle};
use waverider_design::{Gains, LawKind, LeverMode};
use waverider_model::{ModelKind, TruthAeroSource};

/// Fly the paper's controller in closed loop against a simulated vehicle.
///
/// The controller (guidance (29)–(32), backstepping (33)–(40)) knows only the design model,
/// scaled by the model-error case; the simulated vehicle is the truth model (tables,
/// nonlinear inlet, thrust moment, fuel burn) or, with --plant design, the design model
/// itself. Embedded scenarios: paper-cruise (Figs. 4–6), altitude-step, unhealthy-launch
/// (Fig. 7). Without --out only the summary is printed; with --out DIR the trajectory
/// (trajectory.csv), the summary (summary.json) and the figures (PNG and SVG) are written.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub flight: FlightOptions,
    /// Record one trajectory sample every S seconds [default: every step].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub sample: Option<f64>,
    /// Integrator of each hold interval: rk4 (fixed step) or dopri5 (adaptive reference).
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    pub integrator: IntegratorArg,
    /// Relative and absolute tolerance of dopri5, in (0, 1e-2) (ignored by rk4).
    #[arg(
        long,
        default_value_t = 1e-10,
        value_name = "TOL",
        allow_hyphen_values = true
    )]
    pub tolerance: f64,
    /// Directory for trajectory.csv, summary.json and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The flight options shared by `simulate` and `verify flight`: what flies, against what,
/// with which gains and step.
#[derive(Debug, Args)]
pub struct FlightOptions {
    /// Embedded scenario name (paper-cruise, altitude-step, unhealthy-launch) or a scenario
    /// TOML file.
    #[arg(long, value_name = "NAME|FILE")]
    pub scenario: String,
    /// Model-error case: nominal, paper-low-torque, paper-high-torque, or one defined in the
    /// scenario file's [cases.NAME] tables.
    #[arg(long, default_value = "nominal")]
    pub case: String,
    /// Simulated vehicle.
    #[arg(long, value_enum, default_value_t = PlantArg::Truth)]
    pub plant: PlantArg,
    /// Aerodynamics of the truth plant: the generated tables (interpolated) or their
    /// generating formulas evaluated directly (an analytic truth model).
    #[arg(long, value_enum, default_value_t = TruthAeroArg::Tables)]
    pub truth_aero: TruthAeroArg,
    /// Gains file (TOML; every key of the default gains, see README; its `law` key picks
    /// the law unless --law is given).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// The law that flies: the paper's, or the integral law with model-error estimates
    /// (docs/integral-law.md) [default: the gains file's `law`, else paper].
    #[arg(long, value_enum)]
    pub law: Option<LawArg>,
    /// Control period and RK4 step, s.
    #[arg(
        long,
        default_value_t = 0.01,
        value_name = "S",
        allow_hyphen_values = true
    )]
    pub dt: f64,
    /// Lever of point D: frozen at the reference speed (the paper's choice) or following V.
    #[arg(long, value_enum, default_value_t = LeverArg::Reference)]
    pub lever: LeverArg,
    /// Period of the controller's mass (fuel-gauge) refresh, s.
    #[arg(
        long,
        default_value_t = 10.0,
        value_name = "S",
        allow_hyphen_values = true
    )]
    pub mass_refresh: f64,
}

impl FlightOptions {
    /// The flight settings of these options with `integrator` (not yet validated).
    pub(super) fn settings(&self, integrator: Integrator) -> FlightSettings {
        FlightSettings {
            dt_s: self.dt,
            integrator,
            mass_refresh_s: self.mass_refresh,
            lever_mode: self.lever.into(),
        }
    }
}

/// The simulated vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantArg {
    /// The truth model: table-lookup aerodynamics, nonlinear inlet, thrust moment.
    Truth,
    /// The design model the controller is built on (with fuel burn).
    Design,
}

/// The truth plant's aerodynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TruthAeroArg {
    /// Trilinear interpolation of the tables.
    Tables,
    /// The generating formulas.
    Formulas,
}

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorArg {
    /// Classic RK4, one step per control period.
    Rk4,
    /// Dormand–Prince 5(4) with error control inside each control period.
    Dopri5,
}

/// The lever of point D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LeverArg {
    /// l_e(V₀), frozen at the reference speed.
    Reference,
    /// l_e(V), following the measured speed.
    Speed,
}

impl From<LeverArg> for LeverMode {
    fn from(l: LeverArg) -> LeverMode {
        match l {
            LeverArg::Reference => LeverMode::Reference,
            LeverArg::Speed => LeverMode::Speed,
        }
    }
}

/// The gains of `--gains FILE`, or the default.
pub(super) fn load_gains(path: &Option<PathBuf>) -> anyhow::Result<Gains> {
    Ok(match path {
        Some(path) => Gains::from_file(path).map_err(AnalysisError::from)?,
        None => Gains::default(),
    })
}

/// The simulated vehicle of `--plant` and `--truth-aero` at `mass_kg`.
pub(super) fn build_plant(
    params: &waverider_model::VehicleParams,
    plant: PlantArg,
    truth_aero: TruthAeroArg,
    mass_kg: f64,
) -> anyhow::Result<BuiltinVehicle> {
    Ok(match plant {
        PlantArg::Design => BuiltinVehicle::new(params, ModelKind::Design, mass_kg),
        PlantArg::Truth => BuiltinVehicle::new(params, ModelKind::Truth, mass_kg).map(|v| {
            v.with_truth_aero(match truth_aero {
                TruthAeroArg::Tables => TruthAeroSource::Tables,
                TruthAeroArg::Formulas => TruthAeroSource::Formulas,
            })
        }),
    }
    .map_err(AnalysisError::from)?)
}

#[derive(Debug, Serialize)]
struct SimulateJson<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    files: Vec<String>,
}

/// A progress bar on stderr, shown once a run has lasted a second (and never in --json
/// mode when stderr is not a terminal).
pub(super) struct ProgressReporter {
    start: Instant,
    enabled: bool,
    bar: Option<ProgressBar>,
    verb: &'static str,
}

impl ProgressReporter {
    /// A reporter whose bar reads `{verb} [====>   ] 12/60 s`.
    pub(super) fn new(json: bool, verb: &'static str) -> ProgressReporter {
        ProgressReporter {
            start: Instant::now(),
            enabled: !json || std::io::stderr().is_terminal(),
            bar: None,
            verb,
        }
    }

    pub(super) fn update(&mut self, p: Progress) {
        if !self.enabled {
            return;
        }
        if self.bar.is_none() && self.start.elapsed().as_secs_f64() > 1.0 {
            let bar = ProgressBar::new(p.duration_s.ceil() as u64);
            bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{{spinner}} {} [{{bar:40}}] {{pos}}/{{len}} s ({{eta}} left)",
                    self.verb
                ))
                .expect("valid template")
                .progress_chars("=> "),
            );
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(p.t_s as u64);
        }
    }

    pub(super) fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

pub fn run(cli: &Cli, a: &SimulateArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let scenario = Scenario::load(&a.flight.scenario, &params)?;
    let case = scenario.case(&a.flight.case)?;
    let settings = SimulationSettings {
        flight: a.flight.settings(Integrator::named(
            match a.integrator {
                IntegratorArg::Rk4 => "rk4",
                IntegratorArg::Dopri5 => "dopri5",
            },
            a.tolerance,
        )?),
        sample_s: a.sample,
        record: a.out.is_some(),
        criteria: TrackingCriteria::default(),
    };
    settings.validate(scenario.duration_s)?;
    let law = load_law(
        &a.flight.gains,
        a.flight.law.map(LawKind::from),
        settings.flight.lever_mode,
    )?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
    }

    let mut progress = ProgressReporter::new(a.json, "simulating");
    let plant = build_plant(
        &params,
        a.flight.plant,
        a.flight.truth_aero,
        scenario.start.mass_kg,
    )?;
    // One flight loop per law (monomorphised), the law chosen once here.
    macro_rules! fly {
        ($law:expr) => {
            simulate(
                &plant,
                $law.build(&params, &scenario, &case)?,
                &scenario,
                &a.flight.case,
                &settings,
                |p| progress.update(p),
            )
        };
    }
    let result = match &law {
        FlownLaw::Paper(p) => fly!(p),
        FlownLaw::Integral(i) => fly!(i),
        FlownLaw::Lqr(l) => fly!(l),
    }?;
    progress.finish();

    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        let mut written = Vec::new();
        waverider_report::outputs::simulation_files(
            &result,
            &scenario,
            &params,
            dir,
            &mut written,
        )?;
        files.extend(crate::cli::file_names(&written));
    }

    let text = if a.json {
        to_json(&SimulateJson {
            summary: &result.summary,
            files,
        })?
    } else {
        render(&result.summary, &files)
    };
    if result.summary.completed {
        Ok(text)
    } else {
        let why = result
            .summary
            .events
            .iter()
            .rev()
            .find(|e| e.kind != EventKind::PropellantExhausted)
            .map(|e| format!("at t = {:.2} s: {}", e.t_s, e.message))
            .unwrap_or_else(|| "the run stopped early".into());
        Err(FailedRun {
            output: text,
            message: format!("simulation of {} stopped {why}", result.summary.scenario),
        }
        .into())
    }
}

fn render(s: &Summary, files: &[String]) -> String {
    let mut kv = KeyValues::default();
    let f = &s.r#final;
    kv.row("scenario", &s.scenario, "")
        .row("case", &s.case, "")
        .row("plant", &s.plant, "");
    if s.law != "paper" {
        kv.row("law", &s.law, "");
        for (name, value) in &s.final_law_states {
            kv.row(&format!("final {name}"), num(*value), "");
        }
    }
    kv.row("steps", s.steps, "")
        .row("duration", num(s.duration_s), "s")
        .row("completed", s.completed, "")
        .row("final altitude", num(f.altitude_m), "m")
        .row("final Mach", num(f.mach), "")
        .row("final alpha", num(f.alpha_deg), "deg")
        .row("final mass", num(f.mass_kg), "kg")
        .row("distance flown", num(f.distance_km), "km")
        .row(
            "alpha range after 1 s",
            format!(
                "{} .. {}",
                num(s.min_alpha_deg_after_1s),
                num(s.max_alpha_deg_after_1s)
            ),
            "deg",
        )
        .row(
            "alpha range (all)",
            format!("{} .. {}", num(s.min_alpha_deg), num(s.max_alpha_deg)),
            "deg",
        )
        .row("max |q|", num(s.max_abs_q_deg_s), "deg/s")
        .row("fuel used", num(s.fuel_used_kg), "kg")
        .row(
            "saturated (eta, AoA, k_theta, delta)",
            format!(
                "{:.1} %, {:.1} %, {:.1} %, {:.1} %",
                100.0 * s.saturation_fractions.eta,
                100.0 * s.saturation_fractions.alpha,
                100.0 * s.saturation_fractions.pitch,
                100.0 * s.saturation_fractions.delta
            ),
            "of steps",
        );
    let mut out = kv.render("closed-loop simulation");
    out.push_str("\ntracking per reference (errors at the end of each segment)\n");
    let mut t = Table::new(&[
        "from_s",
        "to_s",
        "ref_alt_m",
        "ref_Mach",
        "alt_err_m",
        "Mach_err",
        "full_thrust",
        "within 50 m/0.01",
    ]);
    for seg in &s.segments {
        t.push(vec![
            num(seg.start_s),
            num(seg.end_s),
            num(seg.reference_altitude_m),
            num(seg.reference_mach),
            format!("{:.1}", seg.final_altitude_error_m),
            format!("{:.4}", seg.final_mach_error),
            format!("{:.0} %", 100.0 * seg.full_throttle_fraction),
            if seg.converged { "yes" } else { "no" }.into(),
        ]);
    }
    out.push_str(&t.render());
    if !s.events.is_empty() {
        out.push_str("\nevents\n");
        for e in &s.events {
            out.push_str(&format!(
                "  t = {:.2} s  {:?}: {}\n",
                e.t_s, e.kind, e.message
            ));
        }
    }
    for f in files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}
