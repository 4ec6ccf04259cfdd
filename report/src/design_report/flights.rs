//! Flying every report scenario under every model-error case on the truth plant, with its
//! recorded trajectory, the paper's figures and the Lyapunov verification; and the flights
//! section of the page.

use super::{subdir, Tracker, REPORT_SCENARIOS};
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::figures::paper::write_paper_figures;
use crate::figures::verify::{write_verification_figure, VERIFICATION_STEM};
use crate::figures::WrittenFigure;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use waverider_analysis::flight::{
    build_control_law, simulate, FlightSettings, SimulationSettings, Summary, TrackingCriteria,
};
use waverider_analysis::output::write_json;
use waverider_analysis::scenario::{Scenario, BUILTIN_CASES};
use waverider_analysis::verify::{
    verify_flight, write_lyapunov_terms_csv, FlightVerification, IncreaseTolerance,
    VerifyFlightSettings,
};
use waverider_analysis::{AnalysisError, BuiltinVehicle};
use waverider_design::{Gains, LeverMode};
use waverider_model::{ModelKind, TruthAeroSource, VehicleParams};

/// One flight of the report with its verification.
pub(crate) struct FlightOutcome {
    pub(crate) scenario: String,
    pub(crate) case: String,
    pub(crate) summary: Summary,
    pub(crate) verification: FlightVerification,
    /// Figures, paper figures then the verification figure.
    pub(crate) figures: Vec<WrittenFigure>,
    /// Data files.
    pub(crate) data: Vec<PathBuf>,
}

/// Flies every scenario × case on the truth plant (tables), records it and verifies it.
pub(crate) fn fly_all(
    params: &VehicleParams,
    gains: &Gains,
    out: &Path,
    tracker: &Tracker,
) -> Result<Vec<FlightOutcome>, ReportError> {
    let jobs: Vec<(&str, &str)> = REPORT_SCENARIOS
        .iter()
        .flat_map(|s| BUILTIN_CASES.iter().map(move |c| (*s, *c)))
        .collect();
    jobs.par_iter()
        .map(|(s, c)| {
            let r = fly_one(params, gains, s, c, out);
            tracker.tick("flights");
            r
        })
        .collect()
}

/// Rows kept of a recorded trajectory (its sample period is the scenario's duration over
/// this, at least the step).
const TRAJECTORY_ROWS: f64 = 10_000.0;
/// Rows kept of the Lyapunov terms along a flight.
const LYAPUNOV_ROWS: f64 = 4_000.0;

fn fly_one(
    params: &VehicleParams,
    gains: &Gains,
    scenario_name: &str,
    case_name: &str,
    out: &Path,
) -> Result<FlightOutcome, ReportError> {
    let scenario = Scenario::load(scenario_name, params)?;
    let case = scenario.case(case_name)?;
    let flight = FlightSettings::default();
    let settings = SimulationSettings {
        flight,
        sample_s: Some((scenario.duration_s / TRAJECTORY_ROWS).max(flight.dt_s)),
        record: true,
        criteria: TrackingCriteria::default(),
    };
    settings.validate(scenario.duration_s)?;
    let plant = truth_plant(params, scenario.start.mass_kg)?;
    let dir = subdir(out, &format!("flights/{scenario_name}/{case_name}"))?;
    let law = build_control_law(params, &scenario, &case, *gains, flight.lever_mode)?;
    let result = simulate(&plant, law, &scenario, case_name, &settings, |_| {})?;
    let mut data = vec![dir.join("trajectory.csv"), dir.join("summary.json")];
    result.trajectory.write_csv(&data[0])?;
    write_json(&result.summary, &data[1])?;
    let mut figures = write_paper_figures(&result, &scenario, params, &dir)?;

    let n_steps = (scenario.duration_s / flight.dt_s).round().max(1.0);
    let vsettings = VerifyFlightSettings {
        flight,
        tolerance: IncreaseTolerance::default(),
        record_every: (n_steps / LYAPUNOV_ROWS).ceil().max(1.0) as usize,
    };
    let law = build_control_law(params, &scenario, &case, *gains, LeverMode::Reference)?;
    let (verification, samples) =
        verify_flight(&plant, law, &scenario, case_name, &vsettings, |_| {})?;
    let terms = dir.join("lyapunov_terms.csv");
    write_lyapunov_terms_csv(&samples, &terms)?;
    let vjson = dir.join("verification.json");
    write_json(&verification, &vjson)?;
    data.extend([terms, vjson]);
    figures.push(write_verification_figure(&verification, &samples, &dir)?);
    Ok(FlightOutcome {
        scenario: scenario_name.into(),
        case: case_name.into(),
        summary: result.summary,
        verification,
        figures,
        data,
    })
}

/// The report's simulated plant: the truth model with its table aerodynamics, at `mass_kg`.
pub(crate) fn truth_plant(
    params: &VehicleParams,
    mass_kg: f64,
) -> Result<BuiltinVehicle, ReportError> {
    Ok(BuiltinVehicle::new(params, ModelKind::Truth, mass_kg)
        .map_err(AnalysisError::from)?
        .with_truth_aero(TruthAeroSource::Tables))
}

/// Caption of a figure file of a flight.
pub(crate) fn flight_caption(stem: &str, scenario: &str, case: &str) -> String {
    let what = match stem {
        "fig4_altitude_vs_distance" => "Fig. 4 — altitude against distance flown",
        "fig5_altitude_mach_throttle" => "Fig. 5 — altitude, Mach and throttle against time",
        "fig6_step_zoom" => "Fig. 6 — zoom on a reference step: altitude, Mach, AoA, elevator",
        "fig7_launch" => "Fig. 7 — the unhealthy launch: AoA, pitch rate, elevator, altitude",
        "lyapunov" => "W₀, W₁, W₂ along the flight (log axes)",
        "lyapunov_verification" => {
            "Lyapunov verification: W on log axes with the increase intervals coloured by cause, the terms of Ẇ₂/W₂ stacked by cause, and the net rate"
        }
        other => other,
    };
    format!("{what}; {scenario}, {case}.")
}

/// Adds the flights section to `doc`: the table of every flight and, per scenario, the
/// paper's figures of each case with its data files.
pub(crate) fn section(doc: &mut Document, flights: &[FlightOutcome], out: &Path) {
    doc.heading(
        2,
        "flights",
        "Flights: three scenarios under three model-error cases",
    );
    doc.paragraph(
        "Each scenario flown against the truth model (table-lookup aerodynamics, nonlinear inlet, thrust moment, fuel burn) with the controller's model scaled by the case: nominal, the paper's low-torque and high-torque errors. RK4 at the 0.01 s control period, lever frozen at the reference speed.",
    );
    let mut t = DataTable::new(
        "Flights: completion, tracking at the end, AoA and pitch-rate peaks, fuel",
        &[
            "scenario",
            "case",
            "completed",
            "alt err (m)",
            "Mach err",
            "α min after 1 s (deg)",
            "α max after 1 s (deg)",
            "max |q| after 1 s (deg/s)",
            "fuel (kg)",
            "η sat (%)",
            "AoA sat (%)",
        ],
    );
    for f in flights {
        let s = &f.summary;
        let last = s.segments.last();
        t.push(vec![
            Cell::text(&f.scenario),
            Cell::text(&f.case),
            Cell::text(if s.completed { "yes" } else { "no" }),
            Cell::opt(last.map(|g| g.final_altitude_error_m), 1),
            Cell::opt(last.map(|g| g.final_mach_error), 4),
            Cell::num(s.min_alpha_deg_after_1s, 2),
            Cell::num(s.max_alpha_deg_after_1s, 2),
            Cell::num(s.max_abs_q_deg_s_after_1s, 2),
            Cell::num(s.fuel_used_kg, 1),
            Cell::num(100.0 * s.saturation_fractions.eta, 1),
            Cell::num(100.0 * s.saturation_fractions.alpha, 1),
        ]);
    }
    doc.table(t);
    for scenario in REPORT_SCENARIOS {
        doc.heading(3, &format!("flights-{scenario}"), scenario.to_string());
        for f in flights.iter().filter(|f| f.scenario == scenario) {
            for w in &f.figures {
                let stem = w.stem();
                if stem != VERIFICATION_STEM {
                    doc.figure(out, w, flight_caption(&stem, &f.scenario, &f.case));
                }
            }
            doc.files(out, &f.data[..2]);
        }
    }
}
