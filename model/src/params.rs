//! Vehicle parameters: the TOML vehicle file, its embedded default and its validation.
//!
//! Every key is required and unknown keys are refused (`deny_unknown_fields`), so a typo
//! never silently falls back to a default. [`VehicleParams::validate`] then refuses NaN or
//! infinite values, non-positive masses and lengths, inverted limits and non-monotone table
//! grids, naming the key and the value.

use crate::atmosphere::Environment;
use crate::error::ModelError;
use serde::{Deserialize, Serialize};

/// The embedded default vehicle file (every key: `docs/model.md` §10).
pub const DEFAULT_VEHICLE_TOML: &str = include_str!("../data/default-vehicle.toml");

/// Mass properties (`[mass]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassParams {
    /// Initial mass m₀, kg (default 5000).
    pub initial_kg: f64,
    /// Mass with no propellant left, kg (default 2500).
    pub dry_kg: f64,
    /// Pitch inertia J₀ at the initial mass, kg·m² (default 2e4); `J = J₀ m/m₀`.
    pub pitch_inertia_kg_m2: f64,
}

impl MassParams {
    /// Pitch inertia at mass `m`: `J = J₀ m / m₀`, kg·m².
    #[inline]
    pub fn pitch_inertia_at(&self, mass_kg: f64) -> f64 {
        self.pitch_inertia_kg_m2 * mass_kg / self.initial_kg
    }
}

/// Reference geometry (`[geometry]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Reference length l_ref, m (default 6.9).
    pub reference_length_m: f64,
    /// Wing area S_ref, m² (default 7).
    pub reference_area_m2: f64,
}

/// Control-oriented aerodynamic coefficients (`[aero]`), per rad.
///
/// `C_L = C_L0 + C_Lα α + C_Lδ δ`, `C_D = C_D0 + C_Dl C_L²`,
/// `C_m = C_m00 + C_mα α + C_mδ δ + C_mq q l_ref/(2V)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroParams {
    /// C_L0 (default 0.005).
    pub cl0: f64,
    /// C_Lα, 1/rad (default 1.2).
    pub cl_alpha: f64,
    /// C_Lδ, 1/rad (default 0.12).
    pub cl_delta: f64,
    /// C_D0 (default 0.012).
    pub cd0: f64,
    /// C_Dl in `C_D = C_D0 + C_Dl C_L²` (default 1.5).
    pub cd_lift: f64,
    /// C_m00 (default 0.025).
    pub cm0: f64,
    /// C_mα, 1/rad (default −0.06).
    pub cm_alpha: f64,
    /// C_mδ, 1/rad (default −0.12).
    pub cm_delta: f64,
    /// C_mq, multiplies `q l_ref/(2V)` (default −1.0).
    pub cm_q: f64,
}

/// Factors by which a model's coefficients are multiplied (the controller's model error).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelScaling {
    /// Factor on every lift coefficient (C_L0, C_Lα, C_Lδ).
    pub lift: f64,
    /// Factor on the drag force (C_D0 × k, and C_Dl × k/k_L² so that drag scales by k).
    pub drag: f64,
    /// Factor on every moment coefficient (C_m00, C_mα, C_mδ, C_mq).
    pub moment: f64,
    /// Factor on the maximal thrust Φ.
    pub thrust: f64,
}

impl Default for ModelScaling {
    fn default() -> Self {
        ModelScaling {
            lift: 1.0,
            drag: 1.0,
            moment: 1.0,
            thrust: 1.0,
        }
    }
}

impl ModelScaling {
    /// Refuses non-finite or non-positive factors, naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ModelError> {
        for (name, v) in [
            ("lift", self.lift),
            ("drag", self.drag),
            ("moment", self.moment),
            ("thrust", self.thrust),
        ] {
            positive(&format!("{prefix}.{name}"), v)?;
        }
        Ok(())
    }
}

impl AeroParams {
    /// The coefficients multiplied by a model-error case. Drag scales as a force:
    /// `C_D0 → k_D C_D0`, `C_Dl → k_D C_Dl / k_L²`, so `D' = k_D D` at the same α, δ.
    pub fn scaled(&self, k: &ModelScaling) -> AeroParams {
        AeroParams {
            cl0: self.cl0 * k.lift,
            cl_alpha: self.cl_alpha * k.lift,
            cl_delta: self.cl_delta * k.lift,
            cd0: self.cd0 * k.drag,
            cd_lift: self.cd_lift * k.drag / (k.lift * k.lift),
            cm0: self.cm0 * k.moment,
            cm_alpha: self.cm_alpha * k.moment,
            cm_delta: self.cm_delta * k.moment,
            cm_q: self.cm_q * k.moment,
        }
    }
}

/// Control-oriented propulsion (`[propulsion]`): maximal thrust `ρ(h) Φ(α)`,
/// `Φ(α) = Φ₀ + Φ_α α`, N per (kg/m³).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropulsionParams {
    /// Φ₀, N·m³/kg (default 3.9e5).
    pub thrust_base_n_m3_per_kg: f64,
    /// Φ_α, N·m³/(kg·rad) (default 1.1e6).
    pub thrust_alpha_n_m3_per_kg_rad: f64,
}

/// Operating limits (`[limits]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitParams {
    /// Lowest angle of attack, deg (default −2).
    pub alpha_min_deg: f64,
    /// Highest angle of attack, deg (default 8).
    pub alpha_max_deg: f64,
    /// Lowest elevator deflection, deg (default −15).
    pub delta_min_deg: f64,
    /// Highest elevator deflection, deg (default 25).
    pub delta_max_deg: f64,
    /// Lowest throttle (default 0).
    pub eta_min: f64,
    /// Highest throttle (default 1).
    pub eta_max: f64,
    /// Pitch-rate limit, deg/s (default 10).
    pub pitch_rate_max_deg_s: f64,
}

/// Where requests are accepted (`[envelope]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeParams {
    /// Lowest altitude, m (default 10 000).
    pub altitude_min_m: f64,
    /// Highest altitude, m (default 40 000).
    pub altitude_max_m: f64,
    /// Lowest Mach number (default 3).
    pub mach_min: f64,
    /// Highest Mach number (default 9).
    pub mach_max: f64,
}

/// Grid of the truth model's aerodynamic tables (`[truth.table_grid]`), strictly increasing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableGrid {
    /// Angle-of-attack nodes, deg (default −12 … 16 every 1).
    pub alpha_deg: Vec<f64>,
    /// Elevator nodes, deg (default −20 … 30 every 2.5).
    pub delta_deg: Vec<f64>,
    /// Mach nodes (default 3 … 9 every 0.5).
    pub mach: Vec<f64>,
}

/// The simulation ("truth") model's extra terms (`[truth]`). See `truth` module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthParams {
    /// k in `C_L = S(V)(C_L,lin + k α|α|)` (default 1.0).
    pub lift_alpha_abs_alpha: f64,
    /// k in `C_D = S(V)(C_D0 + C_Dl C_L,lin² + k δ²)` (default 0.05).
    pub drag_delta_sq: f64,
    /// k multiplying α|α| in C_m (default −0.5).
    pub moment_alpha_abs_alpha: f64,
    /// k multiplying δ² in C_m (default 0.05).
    pub moment_delta_sq: f64,
    /// a₁ in `Φ_t = Φ₀(1 + a₁ α + a₂ α²)(1 + c (M − M_ref))` (default 2.8205).
    pub inlet_alpha: f64,
    /// a₂ in Φ_t (default −6).
    pub inlet_alpha_sq: f64,
    /// c in Φ_t (default −0.03).
    pub inlet_mach_slope: f64,
    /// M_ref in Φ_t (default 6).
    pub inlet_mach_ref: f64,
    /// z_T in the thrust pitching moment `M_T = z_T T`, m (default −0.05).
    pub thrust_offset_m: f64,
    /// I₀ in `I_sp = I₀ (1 + k_M (M − M_I)²)(e₀ + e₁ η)`, s (default 2600).
    pub isp_ref_s: f64,
    /// k_M in I_sp (default −0.04).
    pub isp_mach_sq: f64,
    /// M_I in I_sp (default 6).
    pub isp_mach_ref: f64,
    /// e₀ in I_sp (default 1.1).
    pub isp_eta_offset: f64,
    /// e₁ in I_sp (default −0.2).
    pub isp_eta_slope: f64,
    /// The grid on which the aerodynamic tables are generated.
    pub table_grid: TableGrid,
}

/// A complete vehicle: everything a vehicle file holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// A human name for reports.
    pub name: String,
    /// `[mass]`.
    pub mass: MassParams,
    /// `[geometry]`.
    pub geometry: Geometry,
    /// `[environment]`.
    pub environment: Environment,
    /// `[aero]`.
    pub aero: AeroParams,
    /// `[propulsion]`.
    pub propulsion: PropulsionParams,
    /// `[limits]`.
    pub limits: LimitParams,
    /// `[envelope]`.
    pub envelope: EnvelopeParams,
    /// `[truth]`.
    pub truth: TruthParams,
}

fn finite(name: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: name.into(),
            value: v,
            reason: "must be a finite number".into(),
        })
    }
}

fn positive(name: &str, v: f64) -> Result<(), ModelError> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: name.into(),
            value: v,
            reason: "must be positive".into(),
        })
    }
}

fn nonzero(name: &str, v: f64) -> Result<(), ModelError> {
    finite(name, v)?;
    if v != 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: name.into(),
            value: v,
            reason: "must not be zero".into(),
        })
    }
}

fn nonnegative(name: &str, v: f64) -> Result<(), ModelError> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: name.into(),
            value: v,
            reason: "must not be negative".into(),
        })
    }
}

fn ordered(min_name: &str, min: f64, max_name: &str, max: f64) -> Result<(), ModelError> {
    finite(min_name, min)?;
    finite(max_name, max)?;
    if min < max {
        Ok(())
    } else {
        Err(ModelError::InvalidParameter {
            name: min_name.into(),
            value: min,
            reason: format!("must be below {max_name} = {max}"),
        })
    }
}

fn increasing_grid(name: &str, grid: &[f64]) -> Result<(), ModelError> {
    if grid.len() < 2 {
        return Err(ModelError::InvalidParameter {
            name: name.into(),
            value: grid.len() as f64,
            reason: "a table grid needs at least 2 nodes".into(),
        });
    }
    for (i, &v) in grid.iter().enumerate() {
        finite(&format!("{name}[{i}]"), v)?;
        if i > 0 && v <= grid[i - 1] {
            return Err(ModelError::InvalidParameter {
                name: format!("{name}[{i}]"),
                value: v,
                reason: format!(
                    "table grid must be strictly increasing (previous node {})",
                    grid[i - 1]
                ),
            });
        }
    }
    Ok(())
}

impl VehicleParams {
    /// The embedded default vehicle (parsed and validated; it is a bug if this fails).
    pub fn default_vehicle() -> VehicleParams {
        VehicleParams::from_toml_str(DEFAULT_VEHICLE_TOML, "embedded default")
            .expect("the embedded default vehicle file is valid")
    }

    /// Parses and validates a vehicle file. `source_name` names the file in messages.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<VehicleParams, ModelError> {
        let params: VehicleParams = toml::from_str(text).map_err(|e| ModelError::Parse {
            source_name: source_name.to_string(),
            message: e.message().to_string()
                + &e.span()
                    .map(|s| format!(" (at byte {})", s.start))
                    .unwrap_or_default(),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// Reads, parses and validates a vehicle file from disk.
    pub fn from_file(path: &std::path::Path) -> Result<VehicleParams, ModelError> {
        let text = crate::input::read_text(path, crate::input::MAX_CONFIG_BYTES).map_err(|e| {
            ModelError::Parse {
                source_name: path.display().to_string(),
                message: format!("cannot read the file: {e}"),
            }
        })?;
        VehicleParams::from_toml_str(&text, &path.display().to_string())
    }

    /// The vehicle file text of these parameters.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("vehicle parameters serialise")
    }

    /// Checks every value: finite, positive where physical, limits ordered, grids increasing.
    pub fn validate(&self) -> Result<(), ModelError> {
        let m = &self.mass;
        positive("mass.initial_kg", m.initial_kg)?;
        positive("mass.dry_kg", m.dry_kg)?;
        if m.dry_kg >= m.initial_kg {
            return Err(ModelError::InvalidParameter {
                name: "mass.dry_kg".into(),
                value: m.dry_kg,
                reason: format!("must be below mass.initial_kg = {}", m.initial_kg),
            });
        }
        positive("mass.pitch_inertia_kg_m2", m.pitch_inertia_kg_m2)?;
        positive(
            "geometry.reference_length_m",
            self.geometry.reference_length_m,
        )?;
        positive(
            "geometry.reference_area_m2",
            self.geometry.reference_area_m2,
        )?;

        let e = &self.environment;
        finite("environment.density_log_offset", e.density_log_offset)?;
        positive("environment.density_decay_per_m", e.density_decay_per_m)?;
        positive("environment.gravity_mps2", e.gravity_mps2)?;
        positive("environment.speed_of_sound_mps", e.speed_of_sound_mps)?;
        finite("environment.similitude_offset", e.similitude_offset)?;
        finite("environment.similitude_mach_slope", e.similitude_mach_slope)?;

        let a = &self.aero;
        finite("aero.cl0", a.cl0)?;
        positive("aero.cl_alpha", a.cl_alpha)?;
        finite("aero.cl_delta", a.cl_delta)?;
        nonnegative("aero.cd0", a.cd0)?;
        nonnegative("aero.cd_lift", a.cd_lift)?;
        finite("aero.cm0", a.cm0)?;
        finite("aero.cm_alpha", a.cm_alpha)?;
        nonzero("aero.cm_delta", a.cm_delta)?;
        finite("aero.cm_q", a.cm_q)?;
        let cl_alpha_eff = a.cl_alpha - a.cl_delta * a.cm_alpha / a.cm_delta;
        if cl_alpha_eff.is_nan() || cl_alpha_eff <= 0.0 {
            return Err(ModelError::InvalidParameter {
                name: "aero.cl_alpha".into(),
                value: a.cl_alpha,
                reason: format!(
                    "the effective lift slope C_Lα − C_Lδ C_mα/C_mδ = {cl_alpha_eff} must be positive"
                ),
            });
        }

        positive(
            "propulsion.thrust_base_n_m3_per_kg",
            self.propulsion.thrust_base_n_m3_per_kg,
        )?;
        finite(
            "propulsion.thrust_alpha_n_m3_per_kg_rad",
            self.propulsion.thrust_alpha_n_m3_per_kg_rad,
        )?;

        let l = &self.limits;
        ordered(
            "limits.alpha_min_deg",
            l.alpha_min_deg,
            "limits.alpha_max_deg",
            l.alpha_max_deg,
        )?;
        ordered(
            "limits.delta_min_deg",
            l.delta_min_deg,
            "limits.delta_max_deg",
            l.delta_max_deg,
        )?;
        ordered("limits.eta_min", l.eta_min, "limits.eta_max", l.eta_max)?;
        nonnegative("limits.eta_min", l.eta_min)?;
        positive("limits.pitch_rate_max_deg_s", l.pitch_rate_max_deg_s)?;

        let v = &self.envelope;
        ordered(
            "envelope.altitude_min_m",
            v.altitude_min_m,
            "envelope.altitude_max_m",
            v.altitude_max_m,
        )?;
        positive("envelope.mach_min", v.mach_min)?;
        ordered(
            "envelope.mach_min",
            v.mach_min,
            "envelope.mach_max",
            v.mach_max,
        )?;
        let s_low = e.similitude_offset + e.similitude_mach_slope * v.mach_min;
        let s_high = e.similitude_offset + e.similitude_mach_slope * v.mach_max;
        if !(s_low > 0.0 && s_high > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "environment.similitude_offset".into(),
                value: e.similitude_offset,
                reason: "the similitude factor 1/(s0 + s1 M) must stay positive over the envelope"
                    .into(),
            });
        }

        let t = &self.truth;
        for (name, val) in [
            ("truth.lift_alpha_abs_alpha", t.lift_alpha_abs_alpha),
            ("truth.drag_delta_sq", t.drag_delta_sq),
            ("truth.moment_alpha_abs_alpha", t.moment_alpha_abs_alpha),
            ("truth.moment_delta_sq", t.moment_delta_sq),
            ("truth.inlet_alpha", t.inlet_alpha),
            ("truth.inlet_alpha_sq", t.inlet_alpha_sq),
            ("truth.inlet_mach_slope", t.inlet_mach_slope),
            ("truth.inlet_mach_ref", t.inlet_mach_ref),
            ("truth.thrust_offset_m", t.thrust_offset_m),
            ("truth.isp_mach_sq", t.isp_mach_sq),
            ("truth.isp_mach_ref", t.isp_mach_ref),
            ("truth.isp_eta_offset", t.isp_eta_offset),
            ("truth.isp_eta_slope", t.isp_eta_slope),
        ] {
            finite(name, val)?;
        }
        nonnegative("truth.drag_delta_sq", t.drag_delta_sq)?;
        positive("truth.isp_ref_s", t.isp_ref_s)?;
        let g = &t.table_grid;
        increasing_grid("truth.table_grid.alpha_deg", &g.alpha_deg)?;
        increasing_grid("truth.table_grid.delta_deg", &g.delta_deg)?;
        increasing_grid("truth.table_grid.mach", &g.mach)?;
        let (mlo, mhi) = (g.mach[0], g.mach[g.mach.len() - 1]);
        if v.mach_min < mlo || v.mach_max > mhi {
            return Err(ModelError::InvalidParameter {
                name: "truth.table_grid.mach".into(),
                value: if v.mach_min < mlo { mlo } else { mhi },
                reason: format!(
                    "the table must cover the envelope Mach range [{}, {}]",
                    v.mach_min, v.mach_max
                ),
            });
        }
        let check_cover = |name: &str, grid: &[f64], lo: f64, hi: f64| {
            if grid[0] > lo || grid[grid.len() - 1] < hi {
                Err(ModelError::InvalidParameter {
                    name: name.into(),
                    value: if grid[0] > lo {
                        grid[0]
                    } else {
                        grid[grid.len() - 1]
                    },
                    reason: format!("the table must cover the limits [{lo}, {hi}] deg"),
                })
            } else {
                Ok(())
            }
        };
        check_cover(
            "truth.table_grid.alpha_deg",
            &g.alpha_deg,
            l.alpha_min_deg,
            l.alpha_max_deg,
        )?;
        check_cover(
            "truth.table_grid.delta_deg",
            &g.delta_deg,
            l.delta_min_deg,
            l.delta_max_deg,
        )?;
        // Isp must stay positive over the envelope and throttle range.
        for mach in [
            v.mach_min,
            v.mach_max,
            t.isp_mach_ref.clamp(v.mach_min, v.mach_max),
        ] {
            for eta in [l.eta_min, l.eta_max] {
                let isp = t.isp_ref_s
                    * (1.0 + t.isp_mach_sq * (mach - t.isp_mach_ref).powi(2))
                    * (t.isp_eta_offset + t.isp_eta_slope * eta);
                if isp.is_nan() || isp <= 0.0 {
                    return Err(ModelError::InvalidParameter {
                        name: "truth.isp_ref_s".into(),
                        value: t.isp_ref_s,
                        reason: format!(
                            "specific impulse {isp} s at Mach {mach}, eta {eta} must be positive"
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_vehicle_has_the_documented_numbers() {
        // Every number of docs/model.md §10.2, as the page writes it.
        let p = VehicleParams::default_vehicle();
        let m = p.mass;
        assert_eq!(
            (m.initial_kg, m.dry_kg, m.pitch_inertia_kg_m2),
            (5000.0, 2500.0, 2.0e4)
        );
        let g = p.geometry;
        assert_eq!((g.reference_length_m, g.reference_area_m2), (6.9, 7.0));
        let e = p.environment;
        assert_eq!(
            (e.density_log_offset, e.density_decay_per_m),
            (0.63, 1.54e-4)
        );
        assert_eq!((e.gravity_mps2, e.speed_of_sound_mps), (9.8, 300.0));
        assert_eq!((e.similitude_offset, e.similitude_mach_slope), (0.3, 0.13));
        let a = p.aero;
        assert_eq!((a.cl0, a.cl_alpha, a.cl_delta), (0.005, 1.2, 0.12));
        assert_eq!((a.cd0, a.cd_lift), (0.012, 1.5));
        assert_eq!(
            (a.cm0, a.cm_alpha, a.cm_delta, a.cm_q),
            (0.025, -0.06, -0.12, -1.0)
        );
        let pr = p.propulsion;
        assert_eq!(
            (pr.thrust_base_n_m3_per_kg, pr.thrust_alpha_n_m3_per_kg_rad),
            (3.9e5, 1.1e6)
        );
        let l = p.limits;
        assert_eq!((l.alpha_min_deg, l.alpha_max_deg), (-2.0, 8.0));
        assert_eq!((l.delta_min_deg, l.delta_max_deg), (-15.0, 25.0));
        assert_eq!(
            (l.eta_min, l.eta_max, l.pitch_rate_max_deg_s),
            (0.0, 1.0, 10.0)
        );
        let t = &p.truth;
        assert_eq!(
            (
                t.lift_alpha_abs_alpha,
                t.drag_delta_sq,
                t.moment_alpha_abs_alpha,
                t.moment_delta_sq
            ),
            (1.0, 0.05, -0.5, 0.05)
        );
        assert_eq!(
            (
                t.inlet_alpha,
                t.inlet_alpha_sq,
                t.inlet_mach_slope,
                t.inlet_mach_ref
            ),
            (2.8205, -6.0, -0.03, 6.0)
        );
        assert_eq!(t.thrust_offset_m, -0.05);
        assert_eq!(
            (t.isp_ref_s, t.isp_mach_sq, t.isp_mach_ref),
            (2600.0, -0.04, 6.0)
        );
        assert_eq!((t.isp_eta_offset, t.isp_eta_slope), (1.1, -0.2));
        // Grids: α from −12° to 16° every 1°, δ from −20° to 30° every 2.5°, Mach from 3 to 9
        // every 0.5.
        let grid = |lo: f64, step: f64, n: usize| -> Vec<f64> {
            (0..n).map(|i| lo + step * i as f64).collect()
        };
        let tg = &t.table_grid;
        assert_eq!(tg.alpha_deg, grid(-12.0, 1.0, 29));
        assert_eq!(tg.delta_deg, grid(-20.0, 2.5, 21));
        assert_eq!(tg.mach, grid(3.0, 0.5, 13));
    }

    #[test]
    fn round_trip_through_toml() {
        let p = VehicleParams::default_vehicle();
        let q = VehicleParams::from_toml_str(&p.to_toml_string(), "round trip").unwrap();
        assert_eq!(p, q);
    }

    fn with_replaced(from: &str, to: &str) -> Result<VehicleParams, ModelError> {
        assert!(
            DEFAULT_VEHICLE_TOML.contains(from),
            "fixture text {from:?} not found"
        );
        VehicleParams::from_toml_str(&DEFAULT_VEHICLE_TOML.replacen(from, to, 1), "test")
    }

    #[test]
    fn unknown_key_is_refused_with_its_name() {
        let e = with_replaced("cl0 = 0.005", "cl0 = 0.005\ncl_typo = 1.0").unwrap_err();
        assert!(e.to_string().contains("cl_typo"), "{e}");
        let e = with_replaced("[mass]", "[warp]\nx = 1\n[mass]").unwrap_err();
        assert!(e.to_string().contains("warp"), "{e}");
    }

    #[test]
    fn missing_key_is_refused_with_its_name() {
        let e = with_replaced("cm_q = -1.0", "").unwrap_err();
        assert!(e.to_string().contains("cm_q"), "{e}");
    }

    #[test]
    fn nan_and_inf_are_refused() {
        let e = with_replaced("cl_alpha = 1.2", "cl_alpha = nan").unwrap_err();
        assert!(e.to_string().contains("aero.cl_alpha"), "{e}");
        let e = with_replaced("cd0 = 0.012", "cd0 = inf").unwrap_err();
        assert!(e.to_string().contains("aero.cd0"), "{e}");
    }

    #[test]
    fn non_positive_masses_and_lengths_are_refused() {
        let e = with_replaced("initial_kg = 5000.0", "initial_kg = 0.0").unwrap_err();
        assert!(e.to_string().contains("mass.initial_kg = 0"), "{e}");
        let e = with_replaced("reference_length_m = 6.9", "reference_length_m = -6.9").unwrap_err();
        assert!(
            e.to_string().contains("geometry.reference_length_m = -6.9"),
            "{e}"
        );
        let e = with_replaced("dry_kg = 2500.0", "dry_kg = 6000.0").unwrap_err();
        assert!(e.to_string().contains("mass.dry_kg"), "{e}");
    }

    #[test]
    fn inverted_limits_are_refused() {
        let e = with_replaced("alpha_max_deg = 8.0", "alpha_max_deg = -5.0").unwrap_err();
        assert!(e.to_string().contains("limits.alpha_min_deg"), "{e}");
        assert!(e.to_string().contains("alpha_max_deg = -5"), "{e}");
    }

    #[test]
    fn non_monotone_grid_is_refused() {
        let e = with_replaced("mach = [3, 3.5, 4,", "mach = [3, 3.5, 3.2,").unwrap_err();
        assert!(
            e.to_string().contains("truth.table_grid.mach[2] = 3.2"),
            "{e}"
        );
    }
}
