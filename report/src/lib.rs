//! # waverider-report
//!
//! Everything that turns analysis results into pictures and documents. The numbers are
//! computed by `waverider-analysis` (plain serialisable data); this crate arranges them into
//! [`waverider_plot::Figure`]s, renders each once to PNG bytes and an SVG string, and writes
//! the files whole through the analysis crate's atomic writer
//! ([`waverider_analysis::output`]), so that an interrupted run never leaves a truncated
//! file.
//!
//! * [`figures`]: the figures of every command, one file per subject — [`figures::paper`]
//!   (the paper's Figs. 4–7 and the Lyapunov functions along a flight),
//!   [`figures::verify`] (Lyapunov verification along a flight, region slices, certificate
//!   slices), [`figures::tune`], [`figures::campaign`], [`figures::schedule`] and
//!   [`figures::manifold`]; [`figures::write_figure`] is the one writer of figure files;
//! * [`document`]: the report as a document (headings, paragraphs, tables with their CSV,
//!   figures), rendered to Markdown and to one self-contained HTML page;
//! * [`design_report`]: `waverider report`, the whole design in one run, one file per
//!   section of the page ([`build_report`]);
//! * [`error`]: [`ReportError`], wrapping the analysis crate's error and the renderer's.
#![warn(missing_docs)]

pub mod design_report;
pub mod document;
pub mod error;
pub mod figures;
pub mod outputs;

pub use design_report::{
    build_report, Findings, ReportIndex, ReportProgress, ReportSettings, REPORT_SCENARIOS,
};
pub use error::ReportError;
pub use figures::{write_figure, WrittenFigure};
