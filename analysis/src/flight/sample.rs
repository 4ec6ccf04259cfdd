//! The recorded trajectory: one [`Sample`] per recorded control instant. The struct's fields
//! are the CSV columns, in order — the column list lives here and nowhere else.

use crate::error::AnalysisError;
use crate::output::write_atomic_with;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// One recorded instant of a flight, in the units a user reads (deg, Mach, km).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Mach number.
    pub mach: f64,
    /// Flight-path angle γ (centre of mass), deg.
    pub gamma_deg: f64,
    /// Pitch attitude, deg.
    pub theta_deg: f64,
    /// Angle of attack, deg.
    pub alpha_deg: f64,
    /// Pitch rate, deg/s.
    pub q_deg_s: f64,
    /// Throttle applied over the following step.
    pub eta: f64,
    /// Elevator applied over the following step, deg.
    pub delta_deg: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// W₀ (29).
    pub w0: f64,
    /// W₁ (35).
    pub w1: f64,
    /// W₂ (38).
    pub w2: f64,
    /// Ground distance flown, km.
    pub distance_km: f64,
    /// Reference altitude, m.
    pub reference_altitude_m: f64,
    /// Reference Mach number.
    pub reference_mach: f64,
    /// Attitude command θ_c, deg.
    pub theta_c_deg: f64,
    /// Active saturations as bits: 1 η, 2 AoA (θ_c), 4 k_θ, 8 δ.
    pub saturation_bits: u8,
    /// The integral law's lift-error estimate b̂ (`docs/integral-law.md`, (I1)), deg; the
    /// column is absent for a law without estimates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_hat_deg: Option<f64>,
    /// The integral law's specific-force estimate d̂, m/s² (absent without estimates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_hat_mps2: Option<f64>,
    /// The integral law's pitch-acceleration estimate r̂, deg/s² (absent without estimates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_hat_deg_s2: Option<f64>,
    /// The altitude the integral law steers to, m: its climb governor's h_g
    /// (`docs/integral-law.md`, (I10)), equal to the reference altitude except while a
    /// climb is deferred (absent without estimates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub governed_altitude_m: Option<f64>,
}

impl Sample {
    /// Whether the sample carries the integral law's estimates.
    pub fn has_estimates(&self) -> bool {
        self.b_hat_deg.is_some()
    }
}

/// The recorded trajectory, one [`Sample`] per recorded instant.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Trajectory {
    /// The samples in time order.
    pub samples: Vec<Sample>,
}

impl Trajectory {
    /// An empty trajectory with room for `n` samples.
    pub fn with_capacity(n: usize) -> Trajectory {
        Trajectory {
            samples: Vec::with_capacity(n),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True if nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// One column as a vector, e.g. `traj.column(|s| s.altitude_m)` (for figures and fits).
    pub fn column(&self, field: impl Fn(&Sample) -> f64) -> Vec<f64> {
        self.samples.iter().map(field).collect()
    }

    /// The trajectory by column, in the CSV's order and with its names (the estimates'
    /// columns only when the samples carry them; `saturation_bits` as a number): what the
    /// Python package hands NumPy. A test checks the names against [`Trajectory::csv_header`].
    pub fn columns(&self) -> Vec<(&'static str, Vec<f64>)> {
        macro_rules! columns {
            ($($field:ident),+) => {
                vec![$((stringify!($field), self.column(|s| f64::from(s.$field)))),+]
            };
        }
        let mut out = columns!(
            t_s,
            altitude_m,
            speed_mps,
            mach,
            gamma_deg,
            theta_deg,
            alpha_deg,
            q_deg_s,
            eta,
            delta_deg,
            mass_kg,
            w0,
            w1,
            w2,
            distance_km,
            reference_altitude_m,
            reference_mach,
            theta_c_deg,
            saturation_bits
        );
        if self.samples.first().is_some_and(Sample::has_estimates) {
            let nan = f64::NAN;
            out.push(("b_hat_deg", self.column(|s| s.b_hat_deg.unwrap_or(nan))));
            out.push(("d_hat_mps2", self.column(|s| s.d_hat_mps2.unwrap_or(nan))));
            out.push((
                "r_hat_deg_s2",
                self.column(|s| s.r_hat_deg_s2.unwrap_or(nan)),
            ));
            out.push((
                "governed_altitude_m",
                self.column(|s| s.governed_altitude_m.unwrap_or(nan)),
            ));
        }
        out
    }

    /// The CSV header of a law without estimates: the [`Sample`] field names in order.
    pub fn csv_header() -> String {
        Trajectory::csv_header_of(&Sample::default())
    }

    /// The CSV header of rows like `sample` (with the estimates' columns when it has them).
    fn csv_header_of(sample: &Sample) -> String {
        let mut out = csv::Writer::from_writer(Vec::new());
        out.serialize(sample)
            .expect("a sample serialises into memory");
        let bytes = out.into_inner().expect("an in-memory writer flushes");
        let text = String::from_utf8(bytes).expect("the header is ASCII");
        text.lines().next().unwrap_or_default().to_string()
    }

    /// Streams the trajectory as CSV into `w`: a header of the [`Sample`] field names, then
    /// one row per sample (the `csv` crate; floats are the shortest decimal that parses back
    /// to the same `f64`, non-finite values `NaN`, `inf`, `-inf`).
    pub fn write_csv_to<W: Write>(&self, w: W) -> Result<(), csv::Error> {
        // The header is written by itself, so that an empty run gets it alone.
        let header = Trajectory::csv_header_of(&self.samples.first().copied().unwrap_or_default());
        let header: Vec<&str> = header.split(',').collect();
        crate::output::write_csv_to(w, &header, &self.samples)
    }

    /// Writes the trajectory to `path` as CSV (see [`Trajectory::write_csv_to`]), atomically.
    pub fn write_csv(&self, path: &Path) -> Result<(), AnalysisError> {
        write_atomic_with(path, |w| {
            self.write_csv_to(&mut *w).map_err(|e| match e.into_kind() {
                csv::ErrorKind::Io(io) => io,
                other => std::io::Error::other(format!("{other:?}")),
            })
        })
    }

    /// Reads a trajectory written by [`Trajectory::write_csv`] back (for tests and tools).
    pub fn read_csv<R: std::io::Read>(r: R) -> Result<Trajectory, csv::Error> {
        let mut rd = csv::Reader::from_reader(r);
        let samples = rd.deserialize().collect::<Result<Vec<Sample>, _>>()?;
        Ok(Trajectory { samples })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64) -> Sample {
        Sample {
            t_s: t,
            altitude_m: 20_000.0 + t,
            speed_mps: 1200.0,
            mach: 4.0,
            gamma_deg: -0.0,
            theta_deg: 6.244040071156647e-9,
            alpha_deg: f64::NAN,
            q_deg_s: f64::INFINITY,
            eta: 0.3,
            delta_deg: -1.5,
            mass_kg: 5000.0,
            w0: 1e-300,
            w1: 2.0,
            w2: 3.0,
            distance_km: 0.1,
            reference_altitude_m: 20_000.0,
            reference_mach: 4.0,
            theta_c_deg: 3.1,
            saturation_bits: 13,
            b_hat_deg: None,
            d_hat_mps2: None,
            r_hat_deg_s2: None,
            governed_altitude_m: None,
        }
    }

    #[test]
    fn the_columns_are_the_csv_columns_with_the_csv_values() {
        for estimates in [false, true] {
            let mut a = sample(0.25);
            a.alpha_deg = 2.5;
            if estimates {
                a.b_hat_deg = Some(1.25);
                a.d_hat_mps2 = Some(-0.5);
                a.r_hat_deg_s2 = Some(-30.0);
                a.governed_altitude_m = Some(19_500.0);
            }
            let traj = Trajectory { samples: vec![a] };
            let mut buf = Vec::new();
            traj.write_csv_to(&mut buf).unwrap();
            let text = String::from_utf8(buf).unwrap();
            let mut lines = text.lines();
            let names: Vec<&str> = lines.next().unwrap().split(',').collect();
            let values: Vec<f64> = lines
                .next()
                .unwrap()
                .split(',')
                .map(|v| v.parse().unwrap())
                .collect();
            let columns = traj.columns();
            assert_eq!(columns.iter().map(|c| c.0).collect::<Vec<_>>(), names);
            for ((name, column), value) in columns.iter().zip(&values) {
                assert_eq!(column.len(), 1);
                assert_eq!(column[0].to_bits(), value.to_bits(), "{name}");
            }
        }
    }

    #[test]
    fn the_estimates_columns_are_written_and_read_back_when_the_law_has_them() {
        let mut a = sample(0.0);
        a.b_hat_deg = Some(1.25);
        a.d_hat_mps2 = Some(-0.5);
        a.r_hat_deg_s2 = Some(-30.0);
        a.governed_altitude_m = Some(19_500.0);
        a.alpha_deg = 2.0;
        a.q_deg_s = 0.1;
        let traj = Trajectory { samples: vec![a] };
        let mut buf = Vec::new();
        traj.write_csv_to(&mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(
            text.lines().next().unwrap().ends_with(
                ",saturation_bits,b_hat_deg,d_hat_mps2,r_hat_deg_s2,governed_altitude_m"
            ),
            "{text}"
        );
        assert_eq!(Trajectory::read_csv(buf.as_slice()).unwrap(), traj);
    }

    #[test]
    fn csv_round_trips_every_bit_and_names_the_columns_in_field_order() {
        let traj = Trajectory {
            samples: vec![sample(0.0), sample(0.01)],
        };
        let mut buf = Vec::new();
        traj.write_csv_to(&mut buf).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert_eq!(
            text.lines().next().unwrap(),
            "t_s,altitude_m,speed_mps,mach,gamma_deg,theta_deg,alpha_deg,q_deg_s,eta,delta_deg,mass_kg,w0,w1,w2,distance_km,reference_altitude_m,reference_mach,theta_c_deg,saturation_bits"
        );
        assert_eq!(text.lines().count(), 3);
        let back = Trajectory::read_csv(buf.as_slice()).unwrap();
        for (a, b) in back.samples.iter().zip(&traj.samples) {
            assert!(a.alpha_deg.is_nan());
            assert_eq!(
                a.gamma_deg.to_bits(),
                b.gamma_deg.to_bits(),
                "-0.0 keeps its sign"
            );
            let (mut a, mut b) = (*a, *b);
            a.alpha_deg = 0.0;
            b.alpha_deg = 0.0;
            assert_eq!(a, b);
        }
    }

    #[test]
    fn extreme_magnitudes_round_trip_bit_for_bit() {
        let values = [
            -0.0,
            1e-300,
            -1e300,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            1.0 / 3.0,
            std::f64::consts::PI * 1e-21,
            6.244040071156647e-9,
        ];
        let traj = Trajectory {
            samples: values
                .iter()
                .enumerate()
                .map(|(i, &v)| Sample {
                    t_s: i as f64 * 0.01,
                    w0: v,
                    saturation_bits: [0, 1, 9, 10, 99, 100, 255, 7, 8][i],
                    ..sample(0.0)
                })
                .collect(),
        };
        let mut buf = Vec::new();
        traj.write_csv_to(&mut buf).unwrap();
        let back = Trajectory::read_csv(buf.as_slice()).unwrap();
        assert_eq!(back.len(), values.len());
        for (a, b) in back.samples.iter().zip(&traj.samples) {
            assert_eq!(a.w0.to_bits(), b.w0.to_bits());
            assert_eq!(a.saturation_bits, b.saturation_bits);
        }
    }

    #[test]
    fn an_empty_trajectory_still_has_its_header() {
        let mut buf = Vec::new();
        Trajectory::default().write_csv_to(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(text, format!("{}\n", Trajectory::csv_header()));
        assert!(text.starts_with("t_s,altitude_m,"), "{text}");
    }
}
