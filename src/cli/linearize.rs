//! `waverider linearize`.

use super::table::{complex, num, KeyValues, Table};
use super::{load_vehicle, to_json, Cli, OperatingPointArgs};
use clap::Args;
use serde::Serialize;
use waverider_analysis::{linearize, Linearization, OperatingPoint};
use waverider_model::{ModelKind, TrimSettings};

/// Linearise about a trim: A, B, eigenvalues, modes and transmission zeros.
///
/// δẋ = A δx + B δu about the level-flight trim, state (h, V, γ, θ, q), inputs (η, δ),
/// SI units, angles in rad (from dual numbers, no finite differences). Reports the eigenvalues of A, the modes
/// (short period, phugoid, height mode; a short period split into two real roots is named
/// as a real pair, a root zero to the model's accuracy as neutral) and the transmission
/// zeros of δ → h (centre of mass) and δ → h_D (point D, h_D = h + l_e sin θ, lever l_e at
/// the same trim), with the throttle held.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub point: OperatingPointArgs,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct LinearizeJson<'a> {
    model: ModelKind,
    altitude_m: f64,
    mach: f64,
    speed_mps: f64,
    mass_kg: f64,
    #[serde(flatten)]
    linearization: &'a Linearization,
}

fn matrix(title: &str, m: &[Vec<f64>], rows: &[String], cols: &[String]) -> String {
    let mut header = vec![""];
    header.extend(cols.iter().map(String::as_str));
    let mut t = Table::new(&header);
    for (name, r) in rows.iter().zip(m) {
        let mut cells = vec![name.clone()];
        cells.extend(r.iter().map(|&x| format!("{x:.5e}")));
        t.push(cells);
    }
    format!("{title}\n{}", t.render())
}

pub fn run(cli: &Cli, a: &LinearizeArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let kind: ModelKind = a.point.model.into();
    let op = OperatingPoint::new(&params, a.point.altitude, a.point.mach, a.point.mass);
    let (vehicle, point) = op.trim(&params, kind, &TrimSettings::default())?;
    let lin = linearize(&vehicle, &point, None)?;
    if a.json {
        return to_json(&LinearizeJson {
            model: kind,
            altitude_m: point.altitude_m,
            mach: a.point.mach,
            speed_mps: point.speed_mps,
            mass_kg: point.mass_kg,
            linearization: &lin,
        });
    }
    let mut s = String::new();
    let mut t = KeyValues::default();
    t.row("altitude", num(point.altitude_m), "m")
        .row("Mach", num(a.point.mach), "")
        .row("mass", num(point.mass_kg), "kg")
        .row(
            "trim alpha",
            format!("{:.4}", point.alpha_rad.to_degrees()),
            "deg",
        )
        .row(
            "trim delta",
            format!("{:.4}", point.delta_rad.to_degrees()),
            "deg",
        )
        .row("trim eta", format!("{:.5}", point.eta), "");
    if let Some(l) = lin.lever_m {
        t.row("lever l_e", format!("{l:.5}"), "m");
    }
    s.push_str(&t.render(&format!("linearisation about the trim ({kind} model)")));
    s.push('\n');
    s.push_str(&matrix(
        "A = df/dx (SI, rad)",
        &lin.a,
        &lin.state_names,
        &lin.state_names,
    ));
    s.push('\n');
    s.push_str(&matrix(
        "B = df/du (SI, rad)",
        &lin.b,
        &lin.state_names,
        &lin.input_names,
    ));
    s.push('\n');
    s.push_str("modes of A\n");
    let mut m = Table::new(&[
        "mode",
        "eigenvalue [1/s]",
        "omega_n [rad/s]",
        "damping",
        "period [s]",
        "time const [s]",
    ]);
    for mode in &lin.modes {
        let pm = if mode.eigenvalue.im > 0.0 {
            format!("{} ± {}i", num(mode.eigenvalue.re), num(mode.eigenvalue.im))
        } else {
            num(mode.eigenvalue.re)
        };
        m.push(vec![
            // `short period (real pair, unstable: pitch divergence)`, `height mode
            // (neutral)`, ...: Mode::label qualifies what the plain names would hide.
            mode.label(),
            pm,
            num(mode.natural_frequency_rad_s),
            // A neutral root (zero to the model's accuracy) has no damping ratio.
            if mode.neutral {
                "-".to_string()
            } else {
                format!("{:.5}", mode.damping_ratio)
            },
            mode.period_s.map(num).unwrap_or_else(|| "-".into()),
            mode.time_constant_s.map(num).unwrap_or_else(|| "-".into()),
        ]);
    }
    s.push_str(&m.render());
    s.push('\n');
    s.push_str("transmission zeros (throttle held)\n");
    for z in &lin.zeros {
        let list: Vec<String> = z.zeros.iter().map(|c| complex(c.re, c.im)).collect();
        let lever = z
            .lever_m
            .map(|l| format!(", l_e = {l:.5} m"))
            .unwrap_or_default();
        s.push_str(&format!(
            "  {}{}: {}\n    {}\n",
            z.channel,
            lever,
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join(", ")
            },
            if z.minimum_phase {
                "minimum phase (no right-half-plane zero)".to_string()
            } else {
                let rhp: Vec<String> = z
                    .right_half_plane
                    .iter()
                    .map(|c| complex(c.re, c.im))
                    .collect();
                format!(
                    "NON-minimum phase: right-half-plane zero(s) {}",
                    rhp.join(", ")
                )
            }
        ));
    }
    Ok(s)
}
