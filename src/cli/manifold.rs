//! `waverider manifold`.

use super::table::{num, Table};
use super::{load_vehicle, to_json, Cli};
use anyhow::Context;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use waverider_analysis::manifold::{manifold_stem, write_manifold_csv};
use waverider_analysis::AnalysisError;
use waverider_model::{trim_manifold, DesignVehicle, ManifoldCurve};
use waverider_report::figures::manifold::write_manifold_figure;

/// Trace trim manifolds ρ(h₀) φ(V₀) ᾱ₀ = g of the design model.
///
/// For each body-axis trim AoA α₀, the curve
/// ρ(h₀) φ(V₀) ᾱ₀ = g in (Mach, altitude), with the full-model elevator and throttle at
/// every point and their feasibility.
///
/// With --out DIR, writes one CSV per curve (manifold_alpha_<α₀>deg.csv) and a figure
/// (manifolds.png, manifolds.svg).
#[derive(Debug, Args)]
pub struct ManifoldArgs {
    /// Body-axis trim angles of attack α₀, deg, comma-separated (e.g. 2,4,6).
    #[arg(
        long,
        value_name = "DEG,...",
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub alpha_deg: Vec<f64>,
    /// Lowest Mach number.
    #[arg(long, default_value_t = 4.0, allow_hyphen_values = true)]
    pub mach_min: f64,
    /// Highest Mach number.
    #[arg(long, default_value_t = 8.0, allow_hyphen_values = true)]
    pub mach_max: f64,
    /// Points per curve (2 to 10000).
    #[arg(long, default_value_t = 17)]
    pub points: usize,
    /// Mass, kg [default: the vehicle file's initial mass].
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Directory for the CSV files and the figure (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct ManifoldJson<'a> {
    mass_kg: f64,
    curves: &'a [ManifoldCurve],
    files: Vec<String>,
}

pub fn run(cli: &Cli, a: &ManifoldArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let mass = a.mass.unwrap_or(params.mass.initial_kg);
    let vehicle = DesignVehicle::new(&params, mass).map_err(AnalysisError::from)?;
    let curves = a
        .alpha_deg
        .iter()
        .map(|&alpha| {
            trim_manifold(&vehicle, alpha, a.mach_min, a.mach_max, a.points)
                .map_err(AnalysisError::from)
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
        for c in &curves {
            let path = dir.join(format!("{}.csv", manifold_stem(c)));
            write_manifold_csv(c, &path)?;
            files.push(path.display().to_string());
        }
        let written = write_manifold_figure(&curves, dir)?;
        files.extend(written.paths().map(|p| p.display().to_string()));
    }

    if a.json {
        return to_json(&ManifoldJson {
            mass_kg: mass,
            curves: &curves,
            files,
        });
    }
    let mut s = String::new();
    for c in &curves {
        s.push_str(&format!(
            "trim manifold alpha0 = {} deg (alpha_bar0 = {:.4} deg), mass {} kg\n",
            c.alpha_deg,
            c.alpha_bar_deg,
            num(c.mass_kg)
        ));
        let mut t = Table::new(&["Mach", "altitude_m", "delta_deg", "eta", "feasible"]);
        for p in &c.points {
            let opt = |v: Option<f64>, d: usize| {
                v.map(|x| format!("{x:.d$}")).unwrap_or_else(|| "-".into())
            };
            let feasible = if !p.in_envelope {
                "outside envelope".to_string()
            } else if p.delta_feasible && p.eta_feasible {
                "yes".into()
            } else {
                let mut why = Vec::new();
                if !p.eta_feasible {
                    why.push("eta");
                }
                if !p.delta_feasible {
                    why.push("delta");
                }
                format!("no ({})", why.join(", "))
            };
            t.push(vec![
                format!("{:.3}", p.mach),
                format!("{:.1}", p.altitude_m),
                opt(p.delta_deg, 3),
                opt(p.eta, 4),
                feasible,
            ]);
        }
        s.push_str(&t.render());
    }
    for f in &files {
        s.push_str(&format!("wrote {f}\n"));
    }
    Ok(s)
}
