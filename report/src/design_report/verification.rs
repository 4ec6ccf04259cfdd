//! The verification section: Lyapunov decrease along every flight of [`super::flights`],
//! the increases attributed to their causes, and the verification figures.

use super::flights::{flight_caption, FlightOutcome};
use crate::document::{Cell, DataTable, Document};
use crate::figures::paths;
use crate::figures::verify::VERIFICATION_STEM;
use std::path::{Path, PathBuf};
use waverider_analysis::verify::FlightVerification;
use waverider_design::LyapunovFunction;

/// Adds the verification section to `doc` and every flight's files to `files`; returns how
/// many flights completed and how many have an increase without a cause.
pub(crate) fn section(
    doc: &mut Document,
    flights: &[FlightOutcome],
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> (usize, usize) {
    doc.heading(2, "verification", "Verification of Lyapunov decrease");
    doc.paragraph(
        "Along each flight, Ẇ₀, Ẇ₁, Ẇ₂ from one dual-number evaluation are split into the 14 terms of the feedback form; an instant increases when Ẇ > 10⁻³ W /s, and each maximal increasing interval is attributed to its largest positive contribution (saturation losses, input hold, attitude or pitch-rate lag, the reduction to point D, the model error of the truth plant). 'unexplained' would be the decomposition's residual: a bug or a term it does not know.",
    );
    let mut t = DataTable::new(
        "Verification along the flights",
        &[
            "scenario",
            "case",
            "outcome",
            "W₀ increasing (% time)",
            "W₁ increasing (% time)",
            "W₂ increasing (% time)",
            "W₂ intervals",
            "W₂ main cause",
            "AD vs ΔW (rel)",
            "decomposition residual",
        ],
    );
    let mut completed = 0;
    let mut unexplained = 0;
    for f in flights {
        let v = &f.verification;
        completed += usize::from(f.summary.completed);
        unexplained += usize::from(v.first_unexplained().is_some());
        let w2_intervals = v
            .increase_intervals
            .iter()
            .filter(|i| i.function == LyapunovFunction::W2)
            .count();
        let outcome = serde_json::to_value(v.outcome)
            .ok()
            .and_then(|x| x.as_str().map(str::to_string))
            .unwrap_or_default();
        t.push(vec![
            Cell::text(&f.scenario),
            Cell::text(&f.case),
            Cell::text(outcome),
            Cell::num(100.0 * v.fraction_of_time_increasing.w0, 1),
            Cell::num(100.0 * v.fraction_of_time_increasing.w1, 1),
            Cell::num(100.0 * v.fraction_of_time_increasing.w2, 1),
            Cell::num(w2_intervals as f64, 0),
            Cell::text(dominant_w2_cause(v)),
            Cell::sci(v.max_ad_fd_rel_error, 2),
            Cell::sci(v.max_decomposition_residual, 2),
        ]);
    }
    doc.table(t);
    for f in flights {
        if f.case == "nominal" || f.scenario == "unhealthy-launch" {
            for w in f.figures.iter().filter(|w| w.stem() == VERIFICATION_STEM) {
                doc.figure(
                    out,
                    w,
                    flight_caption(VERIFICATION_STEM, &f.scenario, &f.case),
                );
            }
        }
        files.extend(f.data.iter().cloned());
        files.extend(paths(&f.figures));
    }
    (completed, unexplained)
}

/// The cause with the largest total rise of W₂ over a flight's increase intervals.
fn dominant_w2_cause(v: &FlightVerification) -> String {
    let mut by: std::collections::BTreeMap<String, f64> = Default::default();
    for i in v
        .increase_intervals
        .iter()
        .filter(|i| i.function == LyapunovFunction::W2)
    {
        *by.entry(i.cause.name().to_string()).or_default() += i.rise;
    }
    by.into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
        .unwrap_or_else(|| "-".into())
}
