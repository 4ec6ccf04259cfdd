//! The overview: what the report is, the findings of every section, and the wall time
//! per section.

use super::{Findings, ReportSettings};
use crate::document::{Cell, DataTable, Document};
use waverider_model::VehicleParams;

/// Writes the overview into `doc`.
pub(crate) fn section(
    doc: &mut Document,
    params: &VehicleParams,
    gains_source: &str,
    settings: &ReportSettings,
    f: &Findings,
    timings: &[(String, f64)],
) {
    doc.heading(2, "overview", "Overview");
    doc.paragraph(format!(
        "The paper's controller (Lyapunov guidance (29)–(32), backstepping (33)–(40)) on the vehicle \"{}\" with the {} gains, {} report. Every number below was computed in this run by the same functions as the individual commands; the data behind each table and figure is in the files named beside it.",
        params.name,
        gains_source,
        if settings.quick { "a reduced (--quick)" } else { "the full" }
    ));
    let mut t = DataTable::new("Findings", &["section", "result"]);
    let row = |t: &mut DataTable, a: &str, b: String| t.push(vec![Cell::text(a), Cell::text(b)]);
    row(
        &mut t,
        "trim along the schedule",
        format!(
            "{} of {} points (model × mass × Mach) trim inside every limit",
            f.schedule_feasible, f.schedule_points
        ),
    );
    row(
        &mut t,
        "flights (3 scenarios × 3 cases, truth plant)",
        format!("{} of {} completed", f.flights_completed, f.flights),
    );
    row(
        &mut t,
        "Lyapunov decrease along the flights",
        if f.flights_unexplained == 0 {
            "every increase of W₀, W₁, W₂ has a cause".to_string()
        } else {
            format!(
                "{} flights have an increase without a cause",
                f.flights_unexplained
            )
        },
    );
    row(
        &mut t,
        "Lyapunov decrease over regions (sampled, design model)",
        format!(
            "Ẇ₂ > 0 found at {} of {} schedule points checked ({} without a feasible trim not checked); the integral law's Ẇ_I > 0 at {} (indefinite by design: docs/integral-law.md §9b)",
            f.regions_violated, f.regions, f.regions_not_checked, f.regions_integral_violated
        ),
    );
    row(&mut t, "gain tuning", f.tune_status.clone());
    let (rate, lo, hi) = f.campaign_success;
    row(
        &mut t,
        "robustness campaign (unhealthy launch)",
        format!(
            "success {:.1} % (95 % interval {:.1}–{:.1} %) of {} runs",
            100.0 * rate,
            100.0 * lo,
            100.0 * hi,
            settings.campaign_runs
        ),
    );
    doc.table(t);
    let mut t = DataTable::new("Wall time per section", &["section", "time (s)"]);
    for (name, s) in timings {
        t.push(vec![Cell::text(name), Cell::num(*s, 2)]);
    }
    doc.table(t);
}
