//! `waverider schedule`: trim and linearisation along the reference schedule.

use super::table::{num, Table};
use super::{load_vehicle, to_json, Cli, ModelArg};
use clap::Args;
use std::path::PathBuf;
use waverider_analysis::closed_loop::closed_loop_along;
use waverider_analysis::modes::ModeKind;
use waverider_analysis::schedule::{schedule, ScheduleSettings};
use waverider_report::outputs::ScheduleDocument;

/// Trim, lever, modes and zeros along the reference schedule h(M) = 20000 + 2500 (M − 4) m
/// (clamped to [20 km, 30 km] and the envelope), for each mass, for the design and the truth
/// model side by side.
///
/// Per point: the equilibrium (solved even where it needs a value beyond a limit, which is
/// named), α, δ, η, L/D, the lever l_e (14), the short period (ω_n, ζ), the phugoid (period,
/// ζ), the height mode (time constant) and the right-half-plane zeros of δ → h and δ → h_D.
/// With --out DIR: schedule.csv, schedule.json and the figures schedule_trim,
/// schedule_eigenvalues, schedule_zeros (PNG and SVG).
///
/// With --closed-loop --law lqr, the LQR's closed loop too (7 states), linearised by one
/// dual-number evaluation of the law's generic closed loop.
///
/// With --closed-loop, also the closed loop of the paper's law and of the integral law
/// (gains of --gains; its [integral] for the integral law, whose estimates are then states of
/// the loop) linearised at its rest point at every design-model point with a feasible trim:
/// continuous time, the inputs at the law's fixed point, exact Jacobian by dual numbers; the
/// spectral abscissa and the slowest time constant of each law.
#[derive(Debug, Args)]
pub struct ScheduleArgs {
    /// Lowest Mach number.
    #[arg(
        long,
        default_value_t = 4.0,
        value_name = "X",
        allow_hyphen_values = true
    )]
    pub mach_min: f64,
    /// Highest Mach number.
    #[arg(
        long,
        default_value_t = 8.0,
        value_name = "X",
        allow_hyphen_values = true
    )]
    pub mach_max: f64,
    /// Grid points (2 … 1000).
    #[arg(
        long,
        default_value_t = 17,
        value_name = "N",
        allow_hyphen_values = true
    )]
    pub points: i64,
    /// Masses, kg, comma-separated [default: full and dry + 10 % of the propellant].
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "LIST",
        allow_hyphen_values = true
    )]
    pub masses: Option<Vec<f64>>,
    /// One model only [default: design and truth].
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Also the closed loops of both laws at their rest points (design model).
    #[arg(long)]
    pub closed_loop: bool,
    /// With --closed-loop and `lqr`: the LQR's closed loop too (its weights from the gains
    /// file's [lqr] table), the three laws side by side; `paper` and `integral` are shown
    /// anyway.
    #[arg(long, value_enum, requires = "closed_loop")]
    pub law: Option<crate::cli::law::LawArg>,
    /// Gains file of the closed loops (TOML; the paper's gains and [integral]) [default: the
    /// embedded gains].
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// Directory for schedule.csv, schedule.json and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cli: &Cli, a: &ScheduleArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let mut settings = ScheduleSettings::for_vehicle(&params);
    settings.mach_min = a.mach_min;
    settings.mach_max = a.mach_max;
    if a.points < 2 {
        return Err(waverider_analysis::AnalysisError::InvalidInput {
            name: "points".into(),
            value: a.points as f64,
            reason: "must be between 2 and 1000".into(),
        }
        .into());
    }
    settings.points = a.points as usize;
    if let Some(m) = &a.masses {
        settings.masses_kg = m.clone();
    }
    if let Some(m) = a.model {
        settings.models = vec![m.into()];
    }
    settings.validate(&params)?;
    // A gains file given is read and checked even without --closed-loop: bad input is refused.
    let file = match &a.gains {
        Some(path) => waverider_design::GainsFile::from_file(path)
            .map_err(waverider_analysis::AnalysisError::from)?,
        None => waverider_design::GainsFile::default(),
    };
    let lqr = match a.law {
        Some(crate::cli::law::LawArg::Lqr) => {
            match crate::cli::law::load_law(
                &a.gains,
                Some(waverider_design::LawKind::Lqr),
                waverider_design::LeverMode::Reference,
            )? {
                crate::cli::law::FlownLaw::Lqr(design) => Some(design.weights),
                _ => None,
            }
        }
        _ => None,
    };
    let points = schedule(&params, &settings)?;
    let closed_loop = if a.closed_loop {
        Some(closed_loop_along(&params, &points, &file)?)
    } else {
        None
    };
    let closed_loop_lqr = match (&closed_loop, lqr) {
        (Some(rows), Some(weights)) => Some(lqr_closed_loops(&params, rows, weights)?),
        _ => None,
    };
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        waverider_report::outputs::create_out_dir(dir)?;
        let mut written = Vec::new();
        waverider_report::outputs::schedule_files(&params, &settings, &points, dir, &mut written)?;
        files.extend(crate::cli::file_names(&written));
    }
    if a.json {
        return to_json(&ScheduleJson {
            document: ScheduleDocument {
                settings: &settings,
                points: &points,
                files,
                closed_loop: closed_loop.as_deref(),
            },
            closed_loop_lqr: closed_loop_lqr.as_deref(),
        });
    }
    let mut t = Table::new(&[
        "model",
        "mass_kg",
        "Mach",
        "h_m",
        "alpha_deg",
        "delta_deg",
        "eta",
        "L/D",
        "l_e_m",
        "SP_wn",
        "SP_zeta",
        "ph_period_s",
        "ph_zeta",
        "height_tau_s",
        "rhp_h",
        "rhp_hD",
        "trim",
    ]);
    let f = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |x| format!("{x:.p$}"));
    for p in &points {
        let sp = p.mode(ModeKind::ShortPeriod);
        let ph = p.mode(ModeKind::Phugoid);
        let hm = p.mode(ModeKind::Height);
        t.push(vec![
            p.model.to_string(),
            num(p.mass_kg),
            format!("{:.2}", p.mach),
            format!("{:.0}", p.altitude_m),
            format!("{:.3}", p.alpha_deg),
            format!("{:.3}", p.delta_deg),
            format!("{:.4}", p.eta),
            format!("{:.2}", p.lift_to_drag),
            format!("{:.3}", p.lever_m),
            f(sp.map(|m| m.natural_frequency_rad_s), 3),
            f(sp.map(|m| m.damping_ratio), 3),
            f(ph.and_then(|m| m.period_s), 1),
            f(ph.map(|m| m.damping_ratio), 4),
            f(hm.and_then(|m| m.time_constant_s), 0),
            f(p.rhp_zero_h(), 3),
            f(p.rhp_zero_h_d(), 3),
            if p.feasible {
                "ok".into()
            } else {
                p.violations.join("; ")
            },
        ]);
    }
    let mut out = String::from(
        "trim and linearisation along the reference schedule (SP: short period, ph: phugoid; rhp: largest right-half-plane zero, 1/s)\n",
    );
    out.push_str(&t.render());
    if let Some(rows) = &closed_loop {
        out.push_str(
            "\nclosed loop at the rest point (design model, continuous time; abscissa: largest real part of the eigenvalues, 1/s; tau: slowest time constant, s)\n",
        );
        let mut t = Table::new(&[
            "mass_kg",
            "Mach",
            "h_m",
            "paper_abscissa",
            "paper_tau_s",
            "integral_abscissa",
            "integral_tau_s",
            "stable",
        ]);
        for r in rows {
            t.push(vec![
                num(r.mass_kg),
                format!("{:.2}", r.mach),
                format!("{:.0}", r.altitude_m),
                format!("{:.4e}", r.paper.spectral_abscissa_per_s),
                format!("{:.1}", r.paper.slowest_time_constant_s()),
                format!("{:.4e}", r.integral.spectral_abscissa_per_s),
                format!("{:.1}", r.integral.slowest_time_constant_s()),
                match (r.paper.stable, r.integral.stable) {
                    (true, true) => "both".into(),
                    (true, false) => "paper only".into(),
                    (false, true) => "integral only".into(),
                    (false, false) => "neither".into(),
                },
            ]);
        }
        out.push_str(&t.render());
        if let Some(lqr) = &closed_loop_lqr {
            out.push_str("\nthe LQR's closed loop at its rest point (7 states: the vehicle's and the two integrators)\n");
            let mut t = Table::new(&[
                "mass_kg",
                "Mach",
                "h_m",
                "lqr_abscissa",
                "lqr_tau_s",
                "stable",
            ]);
            for r in lqr {
                t.push(vec![
                    num(r.mass_kg),
                    format!("{:.2}", r.mach),
                    format!("{:.0}", r.altitude_m),
                    format!("{:.4e}", r.lqr.spectral_abscissa_per_s),
                    format!("{:.1}", r.lqr.slowest_time_constant_s()),
                    if r.lqr.stable { "yes" } else { "no" }.into(),
                ]);
            }
            out.push_str(&t.render());
        }
    }
    for f in files {
        out.push_str(&format!("wrote {f}\n"));
    }
    Ok(out)
}

/// The LQR's closed loop at one schedule point (`schedule --closed-loop --law lqr`).
#[derive(Debug, serde::Serialize)]
struct LqrClosedLoopPoint {
    mass_kg: f64,
    mach: f64,
    altitude_m: f64,
    lqr: waverider_analysis::closed_loop::ClosedLoopModes,
}

#[derive(Debug, serde::Serialize)]
struct ScheduleJson<'a> {
    #[serde(flatten)]
    document: ScheduleDocument<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    closed_loop_lqr: Option<&'a [LqrClosedLoopPoint]>,
}

/// The LQR designed at each point of the paper's closed-loop rows (nominal design model),
/// its closed loop linearised by one dual-number evaluation of its generic code.
fn lqr_closed_loops(
    params: &waverider_model::VehicleParams,
    rows: &[waverider_analysis::closed_loop::ClosedLoopPoint],
    weights: waverider_lqr::LqrWeights,
) -> anyhow::Result<Vec<LqrClosedLoopPoint>> {
    rows.iter()
        .map(|r| {
            let model = waverider_model::DesignVehicle::new(params, r.mass_kg)?;
            let v0 = r.mach * params.environment.speed_of_sound_mps;
            let law = waverider_lqr::LqrLaw::new(model, weights, r.altitude_m, v0)
                .map_err(waverider_analysis::AnalysisError::from)?;
            Ok(LqrClosedLoopPoint {
                mass_kg: r.mass_kg,
                mach: r.mach,
                altitude_m: r.altitude_m,
                lqr: waverider_analysis::closed_loop::linearised_closed_loop(&law)?,
            })
        })
        .collect()
}
