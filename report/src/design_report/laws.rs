//! The paper's law beside the integral law (`docs/integral-law.md`): every report scenario
//! and case flown again with the integral law on the same truth plant, its tracking at the
//! end of every segment, its peaks, saturation and fuel next to the paper law's, and the
//! two trajectories of the paper's cruise under the high-torque case in one figure; the
//! verification along every flight, the paper's W₂ beside the integral law's W_I
//! (`docs/integral-law.md` §9).

use super::flights::{truth_plant, FlightOutcome};
use super::{subdir, REPORT_SCENARIOS};
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::figures::laws::{laws_figure, laws_stem};
use crate::figures::write_figure;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use waverider_analysis::flight::{
    build_control_law, simulate, FlightSettings, IntegralLawDesign, LawDesign, SimulationResult,
    SimulationSettings, Summary, TrackingCriteria,
};
use waverider_analysis::scenario::{Scenario, BUILTIN_CASES};
use waverider_analysis::verify::flight_rate::{verify_flight_rate, RateVerification};
use waverider_analysis::verify::{
    verify_flight, CheckedFunction, FlightVerification, IncreaseTolerance, VerifyFlightSettings,
};
use waverider_analysis::BuiltinVehicle;
use waverider_design::{Gains, IntegralGains, LeverMode};
use waverider_model::VehicleParams;

/// The scenario and case whose two trajectories the section draws.
const FIGURE_FLIGHT: (&str, &str) = ("paper-cruise", "paper-high-torque");
/// Rows kept of each drawn trajectory.
const FIGURE_ROWS: f64 = 5_000.0;

/// One flight on the report's truth plant with `law`, recorded every `sample_s` (or not).
fn fly<L: waverider_design::FlightLaw<Gain = f64> + Clone>(
    params: &VehicleParams,
    scenario: &Scenario,
    case_name: &str,
    law: L,
    sample_s: Option<f64>,
) -> Result<SimulationResult, ReportError> {
    let settings = SimulationSettings {
        flight: FlightSettings::default(),
        sample_s,
        record: sample_s.is_some(),
        criteria: TrackingCriteria::default(),
    };
    let plant = truth_plant(params, scenario.start.mass_kg)?;
    Ok(simulate(
        &plant,
        law,
        scenario,
        case_name,
        &settings,
        |_| {},
    )?)
}

/// Every job flown with `law` (any [`LawDesign`]) on the report's truth plant, with its
/// summary and what `check` finds along the same flight (the law's verification).
fn fly_and_check<L: LawDesign, V: Send>(
    params: &VehicleParams,
    law: &L,
    jobs: &[(&str, &str)],
    check: impl Fn(
            &BuiltinVehicle,
            L::Law,
            &Scenario,
            &str,
            &VerifyFlightSettings,
        ) -> Result<V, waverider_analysis::AnalysisError>
        + Sync,
) -> Result<Vec<(Summary, V)>, ReportError> {
    jobs.par_iter()
        .map(|(s, c)| -> Result<_, ReportError> {
            let scenario = Scenario::load(s, params)?;
            let built = law.build(params, &scenario, &scenario.case(c)?)?;
            let summary = fly(params, &scenario, c, built.clone(), None)?.summary;
            let plant = truth_plant(params, scenario.start.mass_kg)?;
            let vsettings = VerifyFlightSettings {
                flight: FlightSettings::default(),
                tolerance: IncreaseTolerance::default(),
                record_every: 1_000_000,
            };
            Ok((summary, check(&plant, built, &scenario, c, &vsettings)?))
        })
        .collect()
}

/// Adds the comparison section; `flights` are the paper law's flights of the report, and
/// `third` a third law flown beside the two (its name and design: the report's is the
/// gain-scheduled LQR, `lqr/`).
pub(crate) fn section<L: LawDesign>(
    doc: &mut Document,
    params: &VehicleParams,
    gains: &Gains,
    flights: &[FlightOutcome],
    third: (&str, &L),
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    let (third_name, third_law) = third;
    let design = IntegralLawDesign {
        gains: *gains,
        integral: IntegralGains::default(),
        lever_mode: LeverMode::Reference,
    };
    let jobs: Vec<(&str, &str)> = REPORT_SCENARIOS
        .iter()
        .flat_map(|s| BUILTIN_CASES.iter().map(move |c| (*s, *c)))
        .collect();
    // W₀, W₁, W₂ of the corrected model and W_I along each flight.
    let flown = fly_and_check(params, &design, &jobs, |plant, law, sc, c, vs| {
        Ok(verify_flight(plant, law, sc, c, vs, |_| {})?.0)
    })?;
    let integral: Vec<Summary> = flown.iter().map(|(s, _)| s.clone()).collect();
    // The third law's own W along each flight, with its exact rate.
    let third_flown = fly_and_check(params, third_law, &jobs, |plant, law, sc, c, vs| {
        Ok(verify_flight_rate(plant, law, sc, c, vs, |_| {})?.0)
    })?;

    doc.heading(
        2,
        "laws",
        "Beyond the paper: the integral law and a gain-scheduled LQR beside the paper's",
    );
    doc.paragraph(
        "The same scenarios and cases flown with the integral law (the paper's guidance and backstepping on a corrected model with estimates of the lift, thrust-minus-drag and pitching-moment errors, updated from the gradient of W₂ plus an integral of the altitude term of (32a), with projection and anti-windup, and a climb governor (I10) that defers a climb while the energy is short of the reference's, since full throttle gains energy fastest low: docs/integral-law.md, default [integral] gains). The paper's law keeps an asymptotic error under model error (its open problem (iii)); the integral law's rest point is the reference itself. A segment flown at full throttle throughout is thrust-limited for that law. The third law is the linear baseline a nonlinear design is compared with: a gain-scheduled LQR with integral action on altitude and speed, redesigned at every reference switch and fuel-gauge refresh on the same design model, its inputs saturated and its integrators held while an input saturates or an error is clipped (docs/own-law.md, default [lqr] weights).",
    );
    let mut t = DataTable::new(
        "Tracking at the end of every segment: the paper's law, the integral law and the LQR",
        &[
            "scenario",
            "case",
            "segment end (s)",
            "reference",
            "paper alt err (m)",
            "paper Mach err",
            "integral alt err (m)",
            "integral Mach err",
            "integral full throttle (%)",
            "lqr alt err (m)",
            "lqr Mach err",
        ],
    );
    let pairs: Vec<(&FlightOutcome, &Summary, &Summary)> = jobs
        .iter()
        .zip(&integral)
        .zip(&third_flown)
        .filter_map(|(((s, c), i), (l, _))| {
            flights
                .iter()
                .find(|f| f.scenario == *s && f.case == *c)
                .map(|f| (f, i, l))
        })
        .collect();
    for (f, i, l) in &pairs {
        for ((p, q), r) in f.summary.segments.iter().zip(&i.segments).zip(&l.segments) {
            t.push(vec![
                Cell::text(&f.scenario),
                Cell::text(&f.case),
                Cell::num(p.end_s, 0),
                Cell::text(format!(
                    "{:.0} km, Mach {}",
                    p.reference_altitude_m / 1000.0,
                    p.reference_mach
                )),
                Cell::num(p.final_altitude_error_m, 1),
                Cell::num(p.final_mach_error, 4),
                Cell::num(q.final_altitude_error_m, 1),
                Cell::num(q.final_mach_error, 4),
                Cell::num(100.0 * q.full_throttle_fraction, 0),
                Cell::num(r.final_altitude_error_m, 1),
                Cell::num(r.final_mach_error, 4),
            ]);
        }
    }
    doc.table(t);
    let mut t = DataTable::new(
        "Peaks, saturation and fuel of the three laws",
        &[
            "scenario",
            "case",
            "law",
            "α min after 1 s (deg)",
            "α max after 1 s (deg)",
            "max |q| (deg/s)",
            "max |q| after 1 s (deg/s)",
            "η sat (%)",
            "fuel (kg)",
        ],
    );
    for (f, i, l) in &pairs {
        for (law, s) in [("paper", &f.summary), ("integral", *i), (third_name, *l)] {
            t.push(vec![
                Cell::text(&f.scenario),
                Cell::text(&f.case),
                Cell::text(law),
                Cell::num(s.min_alpha_deg_after_1s, 2),
                Cell::num(s.max_alpha_deg_after_1s, 2),
                Cell::num(s.max_abs_q_deg_s, 2),
                Cell::num(s.max_abs_q_deg_s_after_1s, 2),
                Cell::num(100.0 * s.saturation_fractions.eta, 1),
                Cell::num(s.fuel_used_kg, 1),
            ]);
        }
    }
    doc.table(t);
    verification_table(doc, &jobs, flights, &flown);
    third_verification_table(doc, third_name, &jobs, &third_flown);

    // The two trajectories of one flight, drawn together.
    let (s, c) = FIGURE_FLIGHT;
    let scenario = Scenario::load(s, params)?;
    let case = scenario.case(c)?;
    let sample_s = Some((scenario.duration_s / FIGURE_ROWS).max(FlightSettings::default().dt_s));
    let paper_law = build_control_law(params, &scenario, &case, *gains, LeverMode::Reference)?;
    let paper = fly(params, &scenario, c, paper_law, sample_s)?;
    let integral = fly(
        params,
        &scenario,
        c,
        design.build(params, &scenario, &case)?,
        sample_s,
    )?;
    let third_run = fly(
        params,
        &scenario,
        c,
        third_law.build(params, &scenario, &case)?,
        sample_s,
    )?;
    if let Some(fig) = laws_figure(&paper, &integral, &[(third_name, &third_run)]) {
        let dir = subdir(out, "laws")?;
        let written = write_figure(&fig, &dir.join(laws_stem(s, c)))?;
        files.push(written.png.clone());
        files.push(written.svg.clone());
        doc.figure(
            out,
            &written,
            format!("The paper's law (solid), the integral law (dashed) and the {third_name} law (solid, third colour): altitude and Mach errors, AoA, and the integral law's estimates; {s}, {c}."),
        );
    }
    Ok(())
}

/// The cause of a function's increase intervals with the largest summed rise, with the
/// number of intervals (`-` without any).
fn main_cause(v: &FlightVerification, function: CheckedFunction) -> (usize, String) {
    let mut by_cause: std::collections::BTreeMap<&'static str, f64> = Default::default();
    let mut n = 0;
    for i in v
        .increase_intervals
        .iter()
        .filter(|i| i.function == function)
    {
        *by_cause.entry(i.cause.name()).or_default() += i.rise;
        n += 1;
    }
    let main = by_cause
        .iter()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or("-".to_string(), |(c, _)| c.to_string());
    (n, main)
}

/// The verification along every flight: the paper's W₂ beside the integral law's W_I.
fn verification_table(
    doc: &mut Document,
    jobs: &[(&str, &str)],
    flights: &[FlightOutcome],
    flown: &[(Summary, FlightVerification)],
) {
    doc.paragraph(
        "Verification along the same flights (truth plant): the paper's W₂ as in the verification section, and the integral law's extended function W_I = W₂ + Σ c_i/2 (β̂_i − β_i)² (I4) with the plant's equivalent error β, its rate split into the paper's terms on the corrected model plus the estimate hold, the altitude integral, the anti-windup, the projection, the Euler step and the drift of β (docs/integral-law.md §9). 'W_I check' is the AD rate against the change of W_I over each hold interval; 'unexplained or model-error' counts the W_I increases that no part of the split explains.",
    );
    let mut t = DataTable::new(
        "Lyapunov decrease along the flights: the paper's W₂ and the integral law's W_I",
        &[
            "scenario",
            "case",
            "paper: W₂ increasing (% time)",
            "paper: W₂ intervals",
            "paper: main cause",
            "integral: W_I increasing (% time)",
            "integral: W_I intervals",
            "integral: main cause",
            "integral: W_I check (rel)",
            "integral: unexplained or model-error",
        ],
    );
    for ((s, c), (_, vi)) in jobs.iter().zip(flown) {
        let Some(f) = flights.iter().find(|f| f.scenario == *s && f.case == *c) else {
            continue;
        };
        let vp = &f.verification;
        let (np, cp) = main_cause(vp, CheckedFunction::W2);
        let (ni, ci) = main_cause(vi, CheckedFunction::WI);
        let wi = vi
            .functions
            .iter()
            .find(|x| x.function == CheckedFunction::WI);
        let bad = vi
            .increase_intervals
            .iter()
            .filter(|i| {
                i.function == CheckedFunction::WI
                    && matches!(
                        i.cause,
                        waverider_analysis::verify::Cause::Unexplained
                            | waverider_analysis::verify::Cause::ModelError
                    )
            })
            .count();
        t.push(vec![
            Cell::text(*s),
            Cell::text(*c),
            Cell::num(100.0 * vp.fraction_of_time_increasing.w2, 1),
            Cell::num(np as f64, 0),
            Cell::text(cp),
            Cell::opt(wi.map(|w| 100.0 * w.fraction_of_time_increasing), 1),
            Cell::num(ni as f64, 0),
            Cell::text(ci),
            Cell::opt(wi.map(|w| w.max_ad_fd_rel_error), 6),
            Cell::num(bad as f64, 0),
        ]);
    }
    doc.table(t);
}

/// The third law's own W along the same flights: the share of time it increases, its
/// increase intervals, and its exact rate against the change of W between instants.
fn third_verification_table(
    doc: &mut Document,
    name: &str,
    jobs: &[(&str, &str)],
    flown: &[(Summary, RateVerification)],
) {
    let mut t = DataTable::new(
        format!("Lyapunov decrease along the flights: the {name} law's own W"),
        &[
            "scenario",
            "case",
            "function",
            "W increasing (% time)",
            "intervals",
            "largest rise",
            "W check (rel)",
        ],
    );
    for ((s, c), (_, v)) in jobs.iter().zip(flown) {
        t.push(vec![
            Cell::text(*s),
            Cell::text(*c),
            Cell::text(&v.function),
            Cell::num(100.0 * v.fraction_of_time_increasing, 1),
            Cell::num(v.increase_intervals.len() as f64, 0),
            Cell::num(v.largest_rise, 4),
            Cell::num(v.max_ad_fd_rel_error, 6),
        ]);
    }
    doc.table(t);
}
