//! Scenarios: where a flight starts, which references it follows, for how long, and the
//! model-error cases it may be flown with. TOML files with the same validation standard as
//! vehicle files (every key checked, unknown keys refused).

use crate::error::AnalysisError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use waverider_model::{ModelScaling, VehicleParams};

/// The embedded scenarios, by name.
pub const EMBEDDED_SCENARIOS: [(&str, &str); 3] = [
    (
        "paper-cruise",
        include_str!("../data/scenarios/paper-cruise.toml"),
    ),
    (
        "altitude-step",
        include_str!("../data/scenarios/altitude-step.toml"),
    ),
    (
        "unhealthy-launch",
        include_str!("../data/scenarios/unhealthy-launch.toml"),
    ),
];

/// How the flight starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartKind {
    /// Trimmed on the simulated plant at (altitude, Mach, mass): γ = q = 0.
    Trimmed,
    /// Given γ, θ, q (deg, deg, deg/s).
    Free,
}

/// The `[start]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// `trimmed` or `free`.
    pub kind: StartKind,
    /// Initial altitude, m.
    pub altitude_m: f64,
    /// Initial Mach number.
    pub mach: f64,
    /// Initial mass, kg.
    pub mass_kg: f64,
    /// Initial flight-path angle, deg (free starts only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_deg: Option<f64>,
    /// Initial pitch attitude, deg (free starts only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<f64>,
    /// Initial pitch rate, deg/s (free starts only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_deg_s: Option<f64>,
}

/// One `[[references]]` entry: from `t_s` on, track (altitude, Mach).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferencePoint {
    /// Time from which this reference holds, s.
    pub t_s: f64,
    /// Reference altitude h₀, m.
    pub altitude_m: f64,
    /// Reference Mach number M₀.
    pub mach: f64,
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// One line for reports.
    #[serde(default)]
    pub description: String,
    /// Flight duration, s.
    pub duration_s: f64,
    /// The start.
    pub start: Start,
    /// The reference schedule (first at t = 0, times increasing).
    pub references: Vec<ReferencePoint>,
    /// User-defined model-error cases, by name (`[cases.NAME]` with lift, drag, moment, thrust).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub cases: BTreeMap<String, ModelScaling>,
}

/// The built-in model-error cases (`docs/model.md` §9).
pub fn builtin_case(name: &str) -> Option<ModelScaling> {
    match name {
        "nominal" => Some(ModelScaling::default()),
        "paper-low-torque" => Some(ModelScaling {
            lift: 0.68,
            drag: 0.76,
            moment: 0.8,
            thrust: 0.5,
        }),
        "paper-high-torque" => Some(ModelScaling {
            lift: 0.68,
            drag: 0.76,
            moment: 1.5,
            thrust: 1.5,
        }),
        _ => None,
    }
}

/// Names of the built-in cases.
pub const BUILTIN_CASES: [&str; 3] = ["nominal", "paper-low-torque", "paper-high-torque"];

impl Scenario {
    /// An embedded scenario by name, or a file path.
    pub fn load(name_or_path: &str, vehicle: &VehicleParams) -> Result<Scenario, AnalysisError> {
        if let Some((_, text)) = EMBEDDED_SCENARIOS.iter().find(|(n, _)| *n == name_or_path) {
            return Scenario::from_toml_str(text, name_or_path, vehicle);
        }
        let path = std::path::Path::new(name_or_path);
        if !path.exists() {
            return Err(AnalysisError::UnknownScenario {
                name: name_or_path.to_string(),
                embedded: EMBEDDED_SCENARIOS
                    .iter()
                    .map(|(n, _)| n.to_string())
                    .collect(),
            });
        }
        let text =
            waverider_model::input::read_text(path, waverider_model::input::MAX_CONFIG_BYTES)
                .map_err(|e| AnalysisError::ScenarioFile {
                    source_name: path.display().to_string(),
                    message: format!("cannot read: {e}"),
                })?;
        Scenario::from_toml_str(&text, &path.display().to_string(), vehicle)
    }

    /// Parses and validates a scenario against the vehicle's envelope.
    pub fn from_toml_str(
        text: &str,
        source_name: &str,
        vehicle: &VehicleParams,
    ) -> Result<Scenario, AnalysisError> {
        let s: Scenario = toml::from_str(text).map_err(|e| AnalysisError::ScenarioFile {
            source_name: source_name.to_string(),
            message: e.message().to_string(),
        })?;
        s.validate(vehicle)?;
        Ok(s)
    }

    /// Checks durations, the start, the reference schedule and user cases.
    pub fn validate(&self, vehicle: &VehicleParams) -> Result<(), AnalysisError> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(AnalysisError::invalid_input(
                "duration_s",
                self.duration_s,
                "must be finite and positive",
            ));
        }
        let env = &vehicle.envelope;
        let st = &self.start;
        let in_range = |name: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(AnalysisError::invalid_input(
                    name,
                    v,
                    format!("must lie in [{lo}, {hi}]"),
                ))
            }
        };
        in_range(
            "start.altitude_m",
            st.altitude_m,
            env.altitude_min_m,
            env.altitude_max_m,
        )?;
        in_range("start.mach", st.mach, env.mach_min, env.mach_max)?;
        in_range(
            "start.mass_kg",
            st.mass_kg,
            vehicle.mass.dry_kg,
            vehicle.mass.initial_kg,
        )?;
        let free_fields = [
            ("start.gamma_deg", st.gamma_deg, 30.0),
            ("start.theta_deg", st.theta_deg, 30.0),
            ("start.q_deg_s", st.q_deg_s, 60.0),
        ];
        for (name, v, bound) in free_fields {
            match (st.kind, v) {
                (StartKind::Trimmed, Some(x)) => {
                    return Err(AnalysisError::invalid_input(
                        name,
                        x,
                        "only a free start takes gamma/theta/q",
                    ))
                }
                (StartKind::Free, None) => {
                    return Err(AnalysisError::InvalidScenario {
                        scenario: self.name.clone(),
                        message: format!(
                            "missing {name} (a free start needs gamma_deg, theta_deg, q_deg_s)"
                        ),
                    })
                }
                (StartKind::Free, Some(x)) => in_range(name, x, -bound, bound)?,
                _ => {}
            }
        }
        if self.references.is_empty() {
            return Err(AnalysisError::InvalidScenario {
                scenario: self.name.clone(),
                message: "at least one [[references]] entry is needed".into(),
            });
        }
        for (i, r) in self.references.iter().enumerate() {
            let n = |k: &str| format!("references[{i}].{k}");
            in_range(
                &n("altitude_m"),
                r.altitude_m,
                env.altitude_min_m,
                env.altitude_max_m,
            )?;
            in_range(&n("mach"), r.mach, env.mach_min, env.mach_max)?;
            if i == 0 {
                if r.t_s != 0.0 {
                    return Err(AnalysisError::invalid_input(
                        n("t_s"),
                        r.t_s,
                        "the first reference must start at 0",
                    ));
                }
            } else if !(r.t_s > self.references[i - 1].t_s && r.t_s < self.duration_s) {
                return Err(AnalysisError::invalid_input(
                    n("t_s"),
                    r.t_s,
                    format!(
                        "reference times must increase and stay below duration_s = {}",
                        self.duration_s
                    ),
                ));
            }
        }
        for (name, case) in &self.cases {
            if builtin_case(name).is_some() {
                return Err(AnalysisError::InvalidScenario {
                    scenario: self.name.clone(),
                    message: format!("case {name:?} is built in and cannot be redefined"),
                });
            }
            case.validate(&format!("cases.{name}"))
                .map_err(AnalysisError::Model)?;
        }
        Ok(())
    }

    /// The model-error case `name`: built in, or defined in this scenario.
    pub fn case(&self, name: &str) -> Result<ModelScaling, AnalysisError> {
        builtin_case(name)
            .or_else(|| self.cases.get(name).copied())
            .ok_or_else(|| {
                let mut names: Vec<String> = BUILTIN_CASES.iter().map(|s| s.to_string()).collect();
                names.extend(self.cases.keys().cloned());
                AnalysisError::UnknownCase {
                    name: name.to_string(),
                    known: names,
                }
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vehicle() -> VehicleParams {
        VehicleParams::default_vehicle()
    }

    #[test]
    fn embedded_scenarios_parse_and_match_the_design_table() {
        let v = vehicle();
        let c = Scenario::load("paper-cruise", &v).unwrap();
        assert_eq!(c.references.len(), 5);
        assert_eq!(c.references[4].altitude_m, 30_000.0);
        assert_eq!(c.duration_s, 5000.0);
        let u = Scenario::load("unhealthy-launch", &v).unwrap();
        assert_eq!(u.start.theta_deg, Some(-10.0));
        assert_eq!(u.start.q_deg_s, Some(-10.0));
        let s = Scenario::load("altitude-step", &v).unwrap();
        assert_eq!(s.references[1].t_s, 10.0);
    }

    #[test]
    fn bad_scenarios_are_refused_by_name() {
        let v = vehicle();
        let base = EMBEDDED_SCENARIOS[0].1;
        let e = Scenario::from_toml_str(
            &base.replace("duration_s = 5000.0", "duration_s = -1.0"),
            "t",
            &v,
        )
        .unwrap_err();
        assert!(e.to_string().contains("duration_s = -1"), "{e}");
        let e = Scenario::from_toml_str(&format!("{base}\nwind = 3\n"), "t", &v).unwrap_err();
        assert!(e.to_string().contains("wind"), "{e}");
        let e = Scenario::from_toml_str(&base.replace("mach = 8.0", "mach = 12.0"), "t", &v)
            .unwrap_err();
        assert!(e.to_string().contains("references[4].mach = 12"), "{e}");
        let e = Scenario::from_toml_str(
            &base
                .replace("t_s = 3000.0", "t_s = 1500.0")
                .replace("t_s = 2000.0", "t_s = 2500.0"),
            "t",
            &v,
        )
        .unwrap_err();
        assert!(e.to_string().contains("references[3].t_s"), "{e}");
        assert!(Scenario::load("no-such-scenario", &v).is_err());
    }

    #[test]
    fn user_cases_are_validated_and_found() {
        let v = vehicle();
        let text = format!(
            "{}\n[cases.heavy-drag]\nlift = 1.0\ndrag = 1.3\nmoment = 1.0\nthrust = 1.0\n",
            EMBEDDED_SCENARIOS[2].1
        );
        let s = Scenario::from_toml_str(&text, "t", &v).unwrap();
        assert_eq!(s.case("heavy-drag").unwrap().drag, 1.3);
        assert_eq!(s.case("paper-low-torque").unwrap().thrust, 0.5);
        assert!(s
            .case("nope")
            .unwrap_err()
            .to_string()
            .contains("heavy-drag"));
        let bad = text.replace("drag = 1.3", "drag = 0");
        assert!(Scenario::from_toml_str(&bad, "t", &v)
            .unwrap_err()
            .to_string()
            .contains("cases.heavy-drag.drag"));
    }
}
