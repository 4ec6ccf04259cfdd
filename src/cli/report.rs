//! `waverider report`.

use super::simulate::load_gains;
use super::table::{KeyValues, Table};
use super::{load_vehicle, to_json, Cli};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use waverider_analysis::AnalysisError;
use waverider_report::{build_report, ReportIndex, ReportSettings};

/// The whole design in one run: trim and linearisation along the schedule, the trim
/// manifold, the three scenarios under the three model-error cases with the paper's
/// figures, the Lyapunov verification along every flight and over a region at every
/// schedule point, the tuned gains with their active constraints against the given ones,
/// and a robustness campaign of the unhealthy launch.
///
/// Writes DIR/report.html (one self-contained page, figures embedded: it reads offline
/// and can be mailed), DIR/report.md, DIR/report.json (the index: settings, findings,
/// timings, files) and the CSV/JSON data behind every table and figure, in one
/// subdirectory per section. --quick computes the same sections on a coarser grid with
/// fewer samples, tuning iterations and runs.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Directory of the report (created if missing; files of an earlier report there are
    /// replaced, each whole).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The reduced report (5 Mach points, one mass, 2048 samples per region, 2 tuning
    /// iterations, 200 campaign runs).
    #[arg(long)]
    pub quick: bool,
    /// Gains file (TOML) to report on instead of the default gains.
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// Runs of the robustness campaign [default: 1000, 200 with --quick].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub runs: Option<i64>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub threads: Option<i64>,
    /// Print the index (report.json) instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn bad(name: &str, value: f64, reason: &str) -> anyhow::Error {
    AnalysisError::InvalidInput {
        name: name.into(),
        value,
        reason: reason.into(),
    }
    .into()
}

pub fn run(cli: &Cli, a: &ReportArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let gains = load_gains(&a.gains)?;
    let mut settings = if a.quick {
        ReportSettings::quick(&params)
    } else {
        ReportSettings::full(&params)
    };
    if let Some(n) = a.runs {
        if n <= 0 {
            return Err(bad("runs", n as f64, "must be at least 1"));
        }
        settings.campaign_runs = n as usize;
    }
    if let Some(t) = a.threads {
        if t <= 0 {
            return Err(bad("threads", t as f64, "must be at least 1"));
        }
        settings.threads = Some(t as usize);
    }
    let source = a
        .gains
        .as_ref()
        .map_or("default".to_string(), |p| p.display().to_string());
    let bar = (!a.json || std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(1);
        b.set_style(
            ProgressStyle::with_template("{spinner} report [{bar:40}] {pos}/{len} {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b
    });
    let bar = Mutex::new(bar);
    let index = build_report(&params, &gains, &source, &settings, &a.out, &|p| {
        if let Some(b) = bar.lock().expect("not poisoned").as_ref() {
            b.set_length(p.total as u64);
            b.set_position(p.done as u64);
            b.set_message(p.stage);
        }
    })?;
    if let Some(b) = bar.lock().expect("not poisoned").as_ref() {
        b.finish_and_clear();
    }
    if a.json {
        return to_json(&index);
    }
    Ok(render(&index, &a.out))
}

fn render(index: &ReportIndex, out: &std::path::Path) -> String {
    let f = &index.findings;
    let mut kv = KeyValues::default();
    kv.row("vehicle", &index.vehicle, "")
        .row("gains", &index.gains, "")
        .row(
            "report",
            if index.settings.quick {
                "quick"
            } else {
                "full"
            },
            "",
        )
        .row(
            "schedule points feasible",
            format!("{} of {}", f.schedule_feasible, f.schedule_points),
            "",
        )
        .row(
            "flights completed",
            format!("{} of {}", f.flights_completed, f.flights),
            "",
        )
        .row(
            "flights with an unexplained increase",
            f.flights_unexplained,
            "",
        )
        .row(
            "region checks violated (sampled)",
            format!("{} of {}", f.regions_violated, f.regions),
            "",
        )
        .row("tuning", &f.tune_status, "")
        .row(
            "campaign success",
            format!(
                "{:.1} % ({:.1} .. {:.1} % at 95 %)",
                100.0 * f.campaign_success.0,
                100.0 * f.campaign_success.1,
                100.0 * f.campaign_success.2
            ),
            "",
        );
    let mut s = kv.render("design report");
    let mut t = Table::new(&["section", "time_s"]);
    let mut total = 0.0;
    for (name, secs) in &index.timings_s {
        total += secs;
        t.push(vec![name.clone(), format!("{secs:.2}")]);
    }
    t.push(vec!["total".into(), format!("{total:.2}")]);
    s.push_str(&t.render());
    s.push_str(&format!(
        "wrote {} files; open {}\n",
        index.files.len(),
        out.join("report.html").display()
    ));
    s
}
