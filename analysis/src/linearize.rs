//! Linearisation about a trim: `δẋ = A δx + B δu`, `δy = C δx + D δu`.
//!
//! `A = ∂f/∂x` (5×5), `B = ∂f/∂u` (5×2), `C = ∂y/∂x`, `D = ∂y/∂u` are read off **one**
//! evaluation of the vector field and of the output map on `DualSVec64<7>` seeded with the
//! unit directions of `z = (h, V, γ, θ, q, η, δ)`; no finite difference is taken. State
//! order `(h, V, γ, θ, q)`, inputs `(η, δ)`, SI units, angles in rad.
//!
//! The report adds the eigenvalues of `A`, the named modes ([`crate::modes`]) and the
//! transmission zeros of two single-input single-output channels with the throttle held:
//!
//! * `δ → h`: the centre-of-mass altitude. The elevator's lift acts against its moment, so
//!   this channel normally has a real right-half-plane zero (non-minimum phase);
//! * `δ → h_D`, `h_D = h + l_e sin θ`: the altitude of the reduction point D, with the
//!   lever `l_e` of (14) at the same trim ([`waverider_model::lever_at`]).

use crate::modes::{classify_modes, eigenvalues, transmission_zeros, Complex, Mode};
use crate::AnalysisError;
use nalgebra::{Const, DMatrix, SMatrix, SVector, U1};
use num_dual::{DualNum, DualSVec64};
use serde::{Deserialize, Serialize};
use waverider_model::plant::{
    DELTA, GAMMA, H, INPUT_NAMES, N_INPUTS, N_STATES, Q, STATE_NAMES, THETA, V,
};
use waverider_model::{lever_at, ForceMoment, InputVector, Plant, StateVector, TrimPoint};

/// Number of differentiated variables `(x, u)`.
const NZ: usize = N_STATES + N_INPUTS;

/// An output of the linearised model, as a function of `(x, u)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Output {
    /// Altitude of the centre of mass h, m.
    Altitude,
    /// Altitude of point D, `h_D = h + l_e sin θ`, m.
    AltitudeAtD {
        /// Lever l_e, m (positive ahead of the centre of mass).
        lever_m: f64,
    },
    /// Speed V, m/s.
    Speed,
    /// Flight-path angle γ, rad.
    FlightPath,
    /// Flight-path angle of point D, `γ_D = γ + l_e q / V`, rad.
    FlightPathAtD {
        /// Lever l_e, m.
        lever_m: f64,
    },
    /// Angle of attack `α = θ − γ`, rad.
    Alpha,
    /// Pitch attitude θ, rad.
    Theta,
    /// Pitch rate q, rad/s.
    PitchRate,
}

impl Output {
    /// The output's value at `(x, u)`, generic over the scalar.
    #[inline]
    pub fn eval<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        _u: &InputVector<D>,
    ) -> D {
        match *self {
            Output::Altitude => x[H],
            Output::AltitudeAtD { lever_m } => x[H] + x[THETA].sin() * lever_m,
            Output::Speed => x[V],
            Output::FlightPath => x[GAMMA],
            Output::FlightPathAtD { lever_m } => x[GAMMA] + x[Q] / x[V] * lever_m,
            Output::Alpha => x[THETA] - x[GAMMA],
            Output::Theta => x[THETA],
            Output::PitchRate => x[Q],
        }
    }

    /// Short name used in reports (`h`, `h_D`, `V`, `gamma`, `gamma_D`, `alpha`, `theta`, `q`).
    pub fn name(&self) -> &'static str {
        match self {
            Output::Altitude => "h",
            Output::AltitudeAtD { .. } => "h_D",
            Output::Speed => "V",
            Output::FlightPath => "gamma",
            Output::FlightPathAtD { .. } => "gamma_D",
            Output::Alpha => "alpha",
            Output::Theta => "theta",
            Output::PitchRate => "q",
        }
    }
}

/// The Jacobians at one point: `A` 5×5, `B` 5×2, `C` p×5, `D` p×2.
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobians {
    /// `∂f/∂x`.
    pub a: SMatrix<f64, N_STATES, N_STATES>,
    /// `∂f/∂u`.
    pub b: SMatrix<f64, N_STATES, N_INPUTS>,
    /// `∂y/∂x`, one row per output.
    pub c: DMatrix<f64>,
    /// `∂y/∂u`, one row per output.
    pub d: DMatrix<f64>,
    /// `f(x, u)` (zero at a trim, to the trim's residual).
    pub f: StateVector<f64>,
}

/// `A, B, C, D` at `(x, u)` from one evaluation on `DualSVec64<7>`.
///
/// ```
/// use waverider_analysis::linearize::{jacobians, Output};
/// use waverider_model::{trim, DesignVehicle, TrimSettings, VehicleParams};
/// let v = DesignVehicle::new(&VehicleParams::default_vehicle(), 5000.0).unwrap();
/// let t = trim(&v, 20_000.0, 1200.0, &TrimSettings::default()).unwrap();
/// let j = jacobians(&v, &t.state(), &t.input(), &[Output::Altitude]);
/// assert!((j.a[(0, 2)] - 1200.0).abs() < 1e-9); // ∂ḣ/∂γ = V cos γ
/// assert_eq!(j.c[(0, 0)], 1.0);
/// ```
pub fn jacobians<P: Plant>(
    plant: &P,
    x: &StateVector<f64>,
    u: &InputVector<f64>,
    outputs: &[Output],
) -> Jacobians {
    let seed = |value: f64, i: usize| DualSVec64::<NZ>::from_re(value).derivative(i);
    let xd: StateVector<DualSVec64<NZ>> = SVector::from_fn(|i, _| seed(x[i], i));
    let ud: InputVector<DualSVec64<NZ>> = SVector::from_fn(|i, _| seed(u[i], N_STATES + i));
    let fd = plant.derivatives(&xd, &ud);
    let grad = |v: &DualSVec64<NZ>| v.eps.unwrap_generic(Const::<NZ>, U1);
    let mut a = SMatrix::<f64, N_STATES, N_STATES>::zeros();
    let mut b = SMatrix::<f64, N_STATES, N_INPUTS>::zeros();
    for i in 0..N_STATES {
        let g = grad(&fd[i]);
        for j in 0..N_STATES {
            a[(i, j)] = g[j];
        }
        for j in 0..N_INPUTS {
            b[(i, j)] = g[N_STATES + j];
        }
    }
    let p = outputs.len();
    let mut c = DMatrix::zeros(p, N_STATES);
    let mut d = DMatrix::zeros(p, N_INPUTS);
    for (k, out) in outputs.iter().enumerate() {
        let g = grad(&out.eval(&xd, &ud));
        for j in 0..N_STATES {
            c[(k, j)] = g[j];
        }
        for j in 0..N_INPUTS {
            d[(k, j)] = g[N_STATES + j];
        }
    }
    Jacobians {
        a,
        b,
        c,
        d,
        f: fd.map(|v| v.re),
    }
}

/// The zeros of one single-input single-output channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZeroSet {
    /// Label of the channel, e.g. `delta -> h`.
    pub channel: String,
    /// Input name (`delta`).
    pub input: String,
    /// Output name (`h`, `h_D`).
    pub output: String,
    /// Lever used by the output, m (only for outputs at point D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lever_m: Option<f64>,
    /// The transmission zeros, 1/s (sorted by modulus, descending).
    pub zeros: Vec<Complex>,
    /// The zeros with a positive real part (non-minimum-phase).
    pub right_half_plane: Vec<Complex>,
    /// `true` when no zero has a positive real part.
    pub minimum_phase: bool,
}

/// A linearised model with its modal analysis, plain serialisable data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Linearization {
    /// The trim it was taken about.
    pub trim: TrimPoint,
    /// `["h", "V", "gamma", "theta", "q"]`.
    pub state_names: Vec<String>,
    /// `["eta", "delta"]`.
    pub input_names: Vec<String>,
    /// Names of the outputs (rows of C and D).
    pub output_names: Vec<String>,
    /// The outputs as requested.
    pub outputs: Vec<Output>,
    /// A, 5×5, row-major, SI.
    pub a: Vec<Vec<f64>>,
    /// B, 5×2, row-major, SI.
    pub b: Vec<Vec<f64>>,
    /// C, p×5, row-major.
    pub c: Vec<Vec<f64>>,
    /// D, p×2, row-major.
    pub d: Vec<Vec<f64>>,
    /// Eigenvalues of A, 1/s (sorted by modulus, descending).
    pub eigenvalues: Vec<Complex>,
    /// The modes of A, named (short period, phugoid, height, real).
    pub modes: Vec<Mode>,
    /// Lever l_e at the trim used for the D outputs, m (if known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lever_m: Option<f64>,
    /// Transmission zeros of `δ → h` and (if the lever is known) `δ → h_D`.
    pub zeros: Vec<ZeroSet>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

impl Linearization {
    /// A as a matrix.
    pub fn a_matrix(&self) -> DMatrix<f64> {
        from_rows(&self.a, N_STATES)
    }
    /// B as a matrix.
    pub fn b_matrix(&self) -> DMatrix<f64> {
        from_rows(&self.b, N_INPUTS)
    }
    /// C as a matrix.
    pub fn c_matrix(&self) -> DMatrix<f64> {
        from_rows(&self.c, N_STATES)
    }
    /// D as a matrix.
    pub fn d_matrix(&self) -> DMatrix<f64> {
        from_rows(&self.d, N_INPUTS)
    }
    /// The zero set of a channel by output name (`h`, `h_D`).
    pub fn zeros_of(&self, output: &str) -> Option<&ZeroSet> {
        self.zeros.iter().find(|z| z.output == output)
    }
}

fn from_rows(r: &[Vec<f64>], ncols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r.len(), ncols, |i, j| r[i][j])
}

/// Zeros of the SISO channel `input → output` with the other input held.
pub fn siso_zeros<P: Plant>(
    plant: &P,
    trim: &TrimPoint,
    input: usize,
    output: Output,
) -> Result<ZeroSet, AnalysisError> {
    let j = jacobians(plant, &trim.state(), &trim.input(), &[output]);
    let a = DMatrix::from_fn(N_STATES, N_STATES, |r, c| j.a[(r, c)]);
    let b = DMatrix::from_fn(N_STATES, 1, |r, _| j.b[(r, input)]);
    let c = j.c.clone();
    let d = DMatrix::from_element(1, 1, j.d[(0, input)]);
    let zeros = transmission_zeros(&a, &b, &c, &d)?;
    let right_half_plane: Vec<Complex> = zeros.iter().copied().filter(|z| z.re > 0.0).collect();
    let lever_m = match output {
        Output::AltitudeAtD { lever_m } | Output::FlightPathAtD { lever_m } => Some(lever_m),
        _ => None,
    };
    Ok(ZeroSet {
        channel: format!("{} -> {}", INPUT_NAMES[input], output.name()),
        input: INPUT_NAMES[input].to_string(),
        output: output.name().to_string(),
        lever_m,
        minimum_phase: right_half_plane.is_empty(),
        right_half_plane,
        zeros,
    })
}

/// Linearises any [`Plant`] about `trim` with the given outputs. The zeros of `δ → h` are
/// always computed; those of `δ → h_D` only when `lever_m` is given (a plain `Plant` has no
/// force access to compute the lever).
pub fn linearize_plant<P: Plant>(
    plant: &P,
    trim: &TrimPoint,
    outputs: &[Output],
    lever_m: Option<f64>,
) -> Result<Linearization, AnalysisError> {
    let j = jacobians(plant, &trim.state(), &trim.input(), outputs);
    let a = DMatrix::from_fn(N_STATES, N_STATES, |r, c| j.a[(r, c)]);
    let b = DMatrix::from_fn(N_STATES, N_INPUTS, |r, c| j.b[(r, c)]);
    let eig = eigenvalues(&a)?;
    let modes = classify_modes(&a)?;
    let mut zeros = vec![siso_zeros(plant, trim, DELTA, Output::Altitude)?];
    if let Some(l) = lever_m {
        zeros.push(siso_zeros(
            plant,
            trim,
            DELTA,
            Output::AltitudeAtD { lever_m: l },
        )?);
    }
    Ok(Linearization {
        trim: *trim,
        state_names: STATE_NAMES.iter().map(|s| s.to_string()).collect(),
        input_names: INPUT_NAMES.iter().map(|s| s.to_string()).collect(),
        output_names: outputs.iter().map(|o| o.name().to_string()).collect(),
        outputs: outputs.to_vec(),
        a: rows(&a),
        b: rows(&b),
        c: rows(&j.c),
        d: rows(&j.d),
        eigenvalues: eig,
        modes,
        lever_m,
        zeros,
    })
}

/// Linearises a vehicle with force access about `trim`: the lever `l_e` comes from
/// [`lever_at`] at the same trim, and is used for the outputs `h_D`, `γ_D` and the zeros of
/// `δ → h_D`. With `outputs = None` the outputs are `(h, h_D, V, γ, γ_D, α, θ, q)`.
///
/// ```
/// use waverider_analysis::linearize::linearize;
/// use waverider_model::{trim, DesignVehicle, TrimSettings, VehicleParams};
/// let v = DesignVehicle::new(&VehicleParams::default_vehicle(), 5000.0).unwrap();
/// let t = trim(&v, 20_000.0, 1200.0, &TrimSettings::default()).unwrap();
/// let lin = linearize(&v, &t, None).unwrap();
/// assert_eq!(lin.eigenvalues.len(), 5);
/// assert!(!lin.zeros_of("h").unwrap().minimum_phase);
/// ```
pub fn linearize<P: ForceMoment>(
    plant: &P,
    trim: &TrimPoint,
    outputs: Option<&[Output]>,
) -> Result<Linearization, AnalysisError> {
    let lever = lever_at(plant, &trim.state(), &trim.input()).lever_m;
    let default = default_outputs(lever);
    linearize_plant(plant, trim, outputs.unwrap_or(&default), Some(lever))
}

/// The default outputs `(h, h_D, V, γ, γ_D, α, θ, q)` with lever `lever_m`.
pub fn default_outputs(lever_m: f64) -> Vec<Output> {
    vec![
        Output::Altitude,
        Output::AltitudeAtD { lever_m },
        Output::Speed,
        Output::FlightPath,
        Output::FlightPathAtD { lever_m },
        Output::Alpha,
        Output::Theta,
        Output::PitchRate,
    ]
}
