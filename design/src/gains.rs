//! Controller gains: a settings struct with units and defaults, loadable from TOML.

use crate::error::DesignError;
use crate::integral::IntegralGains;
use crate::scalar::GainScalar;
use serde::{Deserialize, Serialize};

/// The embedded default gains file.
pub const DEFAULT_GAINS_TOML: &str = include_str!("../data/default-gains.toml");

/// Gains of the guidance (29)–(32) and backstepping (33)–(40) laws.
///
/// Generic over the scalar `G` (default `f64`): with `G = DualSVec64<N>` the gains carry
/// derivative directions, and a flight on them gives exact sensitivities (see
/// [`Gains::map`] to seed them). Files, defaults and validation are `f64`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains<G = f64> {
    /// k_h: slope of the altitude saturation ψ'(s) = sat(k_h s, ±h̄) (default 8e-5).
    pub k_h: G,
    /// h̄: level of the altitude saturation (default 0.04).
    pub h_bar: G,
    /// k_γ: flight-path damping in θ_c (32a), rad/rad (default 2.0).
    pub k_gamma: G,
    /// k_η: throttle gain in (32b), e = −k_η X (default 1.0).
    pub k_eta: G,
    /// k_e: slope of the energy saturation ψ_e'(s) = sat(k_e s, ±Ē) (default 2e-8).
    pub k_e: G,
    /// Ē: level of the energy saturation (default 2e-3).
    pub e_bar: G,
    /// k_θ: attitude gain in q_c (37), 1/s (default 1.0).
    pub k_theta_per_s: G,
    /// q̄: saturation of k_θ(θ − θ_c) in q_c (37), deg/s (default 5).
    pub q_bar_deg_s: G,
    /// c_θ: weight of (θ − θ_c)² in W₁ (35) (default 1e4).
    pub c_theta: G,
    /// c_q: weight of (q − q_c)² in W₂ (38) (default 1e4).
    pub c_q: G,
    /// k_q: pitch-rate gain in (40), 1/s (default 5.0).
    pub k_q_per_s: G,
}

impl Default for Gains {
    fn default() -> Self {
        Gains::from_toml_str(DEFAULT_GAINS_TOML, "embedded default")
            .expect("the embedded default gains are valid")
    }
}

/// The gain names, in file order.
pub const GAIN_NAMES: [&str; 11] = [
    "k_h",
    "h_bar",
    "k_gamma",
    "k_eta",
    "k_e",
    "e_bar",
    "k_theta_per_s",
    "q_bar_deg_s",
    "c_theta",
    "c_q",
    "k_q_per_s",
];

impl<G: Copy> Gains<G> {
    /// Every gain through `f(name, value)`, e.g. to seed a dual-number direction per free
    /// gain: `gains.map(|name, v| if name == "k_q_per_s" { seeded(v) } else { constant(v) })`.
    pub fn map<H>(&self, mut f: impl FnMut(&'static str, G) -> H) -> Gains<H> {
        Gains {
            k_h: f("k_h", self.k_h),
            h_bar: f("h_bar", self.h_bar),
            k_gamma: f("k_gamma", self.k_gamma),
            k_eta: f("k_eta", self.k_eta),
            k_e: f("k_e", self.k_e),
            e_bar: f("e_bar", self.e_bar),
            k_theta_per_s: f("k_theta_per_s", self.k_theta_per_s),
            q_bar_deg_s: f("q_bar_deg_s", self.q_bar_deg_s),
            c_theta: f("c_theta", self.c_theta),
            c_q: f("c_q", self.c_q),
            k_q_per_s: f("k_q_per_s", self.k_q_per_s),
        }
    }
}

impl<G: GainScalar> Gains<G> {
    /// The values (real parts) of the gains.
    pub fn re(&self) -> Gains<f64> {
        self.map(|_, g| g.re())
    }
}

/// Which law a gains file selects (`law = "…"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// The paper's guidance (29)–(32) and backstepping (33)–(40) (the default).
    #[default]
    Paper,
    /// The paper's law with model-error estimates and integral action
    /// ([`crate::IntegralLaw`], `docs/integral-law.md`).
    Integral,
    /// The gain-scheduled LQR with integral action of the `waverider-lqr` crate, a law
    /// written only through the public traits (its weights are the gains file's `[lqr]`
    /// table, read by that crate).
    Lqr,
}

impl LawKind {
    /// Every law, in the order of [`LawKind::NAMES`].
    pub const ALL: [LawKind; 3] = [LawKind::Paper, LawKind::Integral, LawKind::Lqr];
    /// The names as written in files and on the command line.
    pub const NAMES: [&'static str; 3] = ["paper", "integral", "lqr"];

    /// `"paper"`, `"integral"` or `"lqr"`.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The law of a name, or `None`.
    pub fn from_name(name: &str) -> Option<LawKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// A gains file: the law it selects, the paper's gains and the integral law's
/// (`[integral]`, defaults for the keys it leaves out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainsFile {
    /// The law (`law = "paper" | "integral" | "lqr"`, default `"paper"`).
    pub law: LawKind,
    /// The paper's gains (every law uses them).
    pub gains: Gains,
    /// The integral law's gains and bounds (`[integral]`).
    pub integral: IntegralGains,
}

impl Default for GainsFile {
    fn default() -> Self {
        GainsFile::from_toml_str(DEFAULT_GAINS_TOML, "embedded default")
            .expect("the embedded default gains file is valid")
    }
}

impl GainsFile {
    /// Parses and validates a gains file: unknown keys, a wrong type, an unknown law,
    /// non-positive gains or bounds are refused by name.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<GainsFile, DesignError> {
        let parse_error = |message: String| DesignError::Parse {
            source_name: source_name.into(),
            message,
        };
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e: toml::de::Error| parse_error(e.message().into()))?;
        let law = match table.remove("law") {
            None => LawKind::Paper,
            Some(toml::Value::String(name)) => LawKind::from_name(&name).ok_or_else(|| {
                parse_error(format!(
                    "law = \"{name}\": must be one of {}",
                    LawKind::NAMES.map(|n| format!("\"{n}\"")).join(", ")
                ))
            })?,
            Some(other) => {
                return Err(parse_error(format!(
                    "law = {other}: must be a string, one of {}",
                    LawKind::NAMES.map(|n| format!("\"{n}\"")).join(", ")
                )))
            }
        };
        let integral = match table.remove("integral") {
            None => IntegralGains::default(),
            Some(toml::Value::Table(user)) => {
                // The user's keys over the defaults; unknown keys are refused by serde.
                let mut merged = toml::Table::try_from(IntegralGains::default())
                    .expect("integral gains serialise");
                merged.extend(user);
                toml::Value::Table(merged)
                    .try_into::<IntegralGains>()
                    .map_err(|e| parse_error(format!("[integral]: {}", e.message())))?
            }
            Some(other) => {
                return Err(parse_error(format!(
                    "integral = {other}: must be a table ([integral])"
                )))
            }
        };
        // The LQR's weights are its own crate's to read (waverider_lqr::LqrWeights); the
        // paper's gains are not used by the LQR, so its file may leave them out.
        table.remove("lqr");
        if law == LawKind::Lqr {
            let mut merged =
                toml::Table::try_from(Gains::default()).expect("the default gains serialise");
            merged.extend(table);
            table = merged;
        }
        let gains: Gains = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| parse_error(e.message().into()))?;
        gains.validate()?;
        integral.validate()?;
        Ok(GainsFile {
            law,
            gains,
            integral,
        })
    }

    /// Reads a gains file from disk.
    pub fn from_file(path: &std::path::Path) -> Result<GainsFile, DesignError> {
        let text = GainsFile::read_text(path)?;
        GainsFile::from_toml_str(&text, &path.display().to_string())
    }

    /// The text of the gains file `path`, bounded by
    /// [`waverider_model::input::MAX_CONFIG_BYTES`]; an error names the file. For a reader of
    /// a table of its own (a law's weights) beside [`GainsFile::from_toml_str`].
    pub fn read_text(path: &std::path::Path) -> Result<String, DesignError> {
        waverider_model::input::read_text(path, waverider_model::input::MAX_CONFIG_BYTES).map_err(
            |e| DesignError::Parse {
                source_name: path.display().to_string(),
                message: format!("cannot read the file: {e}"),
            },
        )
    }

    /// The file as TOML (the law, the paper's gains, then `[integral]`).
    pub fn to_toml_string(&self) -> String {
        let integral = toml::to_string(&self.integral).expect("integral gains serialise");
        format!(
            "law = \"{}\"\n{}\n[integral]\n{}",
            self.law.name(),
            self.gains.to_toml_string(),
            integral
        )
    }
}

impl Gains {
    /// Parses and validates the paper's gains from a gains file. A file that selects
    /// another law (`law = "integral"`) is refused: the caller flies the paper's law only
    /// (use [`GainsFile`] where the law is a choice).
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Gains, DesignError> {
        let file = GainsFile::from_toml_str(text, source_name)?;
        if file.law != LawKind::Paper {
            return Err(DesignError::Parse {
                source_name: source_name.into(),
                message: format!(
                    "law = \"{}\" is not accepted here: this workflow takes the paper's gains (the commands with --law fly the other laws: simulate, montecarlo, verify, tune, schedule --closed-loop)",
                    file.law.name()
                ),
            });
        }
        Ok(file.gains)
    }

    /// Reads a gains file from disk.
    pub fn from_file(path: &std::path::Path) -> Result<Gains, DesignError> {
        let text = GainsFile::read_text(path)?;
        Gains::from_toml_str(&text, &path.display().to_string())
    }

    /// The gains as a TOML file.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("gains serialise")
    }

    /// Every gain and saturation level must be finite and positive.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (name, v) in [
            ("k_h", self.k_h),
            ("h_bar", self.h_bar),
            ("k_gamma", self.k_gamma),
            ("k_eta", self.k_eta),
            ("k_e", self.k_e),
            ("e_bar", self.e_bar),
            ("k_theta_per_s", self.k_theta_per_s),
            ("q_bar_deg_s", self.q_bar_deg_s),
            ("c_theta", self.c_theta),
            ("c_q", self.c_q),
            ("k_q_per_s", self.k_q_per_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::InvalidSetting {
                    name: name.into(),
                    value: v,
                    reason: "gains and saturation levels must be finite and positive".into(),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_documented_table() {
        // docs/control-law.md §9, the gains table.
        let g = Gains::default();
        assert_eq!((g.k_h, g.h_bar, g.k_gamma, g.k_eta), (8e-5, 0.04, 2.0, 1.0));
        assert_eq!(
            (g.k_e, g.e_bar, g.k_theta_per_s, g.q_bar_deg_s),
            (2e-8, 2e-3, 1.0, 5.0)
        );
        assert_eq!((g.c_theta, g.c_q, g.k_q_per_s), (1e4, 1e4, 5.0));
        assert_eq!(Gains::from_toml_str(&g.to_toml_string(), "rt").unwrap(), g);
    }

    #[test]
    fn bad_gains_are_refused_by_name() {
        let e = Gains::from_toml_str(
            &DEFAULT_GAINS_TOML.replace("k_q_per_s = 5.0", "k_q_per_s = -1"),
            "t",
        )
        .unwrap_err();
        assert!(e.to_string().contains("k_q_per_s = -1"), "{e}");
        let e = Gains::from_toml_str(
            &DEFAULT_GAINS_TOML.replace("h_bar = 0.04", "h_bar = nan"),
            "t",
        )
        .unwrap_err();
        assert!(e.to_string().contains("h_bar"), "{e}");
        let e = Gains::from_toml_str(&format!("{DEFAULT_GAINS_TOML}\nk_z = 1\n"), "t").unwrap_err();
        assert!(e.to_string().contains("k_z"), "{e}");
        let e =
            Gains::from_toml_str(&DEFAULT_GAINS_TOML.replace("c_q = 1e4", ""), "t").unwrap_err();
        assert!(e.to_string().contains("c_q"), "{e}");
    }
}
