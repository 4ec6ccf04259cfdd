//! At one operating point, or along the envelope: trim, lever, linearisation, the trim
//! manifold. Quick calls: they hold the GIL (a design trim takes microseconds).

use crate::errors::{guard, Failure};
use crate::files::{choice, params_of, Vehicle};
use pyo3::prelude::*;
use waverider_analysis::operating_point::altitude_or_reference;
use waverider_analysis::{linearize as linearize_at, AnalysisError, OperatingPoint, TrimReport};
use waverider_model::{lever_at, trim_manifold, DesignVehicle, ModelKind, TrimSettings};

/// `"design"` or `"truth"`.
pub fn model_kind(model: &str) -> Result<ModelKind, Failure> {
    choice(
        "model",
        model,
        &[("design", ModelKind::Design), ("truth", ModelKind::Truth)],
    )
}

/// Level-flight trim at an altitude (m) and Mach number: `waverider trim`. Returns the
/// library's `TrimReport` as a dict (`point`: α, η, δ in rad, the Newton residual and
/// iterations; forces, L/D, Mach and q̄) with the model's name.
#[pyfunction]
#[pyo3(signature = (altitude_m, mach, mass_kg = None, model = "design", vehicle = None))]
pub fn trim<'py>(
    py: Python<'py>,
    altitude_m: f64,
    mach: f64,
    mass_kg: Option<f64>,
    model: &str,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    #[derive(serde::Serialize)]
    struct TrimOut {
        model: ModelKind,
        #[serde(flatten)]
        report: TrimReport,
    }
    guard(|| {
        let kind = model_kind(model)?;
        let params = params_of(vehicle);
        let op = OperatingPoint::new(params, altitude_m, mach, mass_kg);
        let report = op.trim_report(params, kind, &TrimSettings::default())?;
        Ok(pythonize::pythonize(
            py,
            &TrimOut {
                model: kind,
                report,
            },
        )?)
    })
}

/// The lever l_e of point D at an equilibrium (`waverider lever`): at `altitude_m`, or on
/// the reference schedule when it is `None`. The equilibrium is solved even beyond the
/// throttle or elevator limits (the violations are listed).
#[pyfunction]
#[pyo3(signature = (mach, altitude_m = None, mass_kg = None, model = "design", vehicle = None))]
pub fn lever<'py>(
    py: Python<'py>,
    mach: f64,
    altitude_m: Option<f64>,
    mass_kg: Option<f64>,
    model: &str,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    #[derive(serde::Serialize)]
    struct LeverOut {
        model: ModelKind,
        altitude_source: &'static str,
        mach: f64,
        point: waverider_model::TrimPoint,
        violations: Vec<waverider_model::LimitViolation>,
        lever: waverider_model::LeverReport,
    }
    guard(|| {
        let kind = model_kind(model)?;
        let params = params_of(vehicle);
        let (altitude, source) = altitude_or_reference(params, altitude_m, mach)?;
        let op = OperatingPoint::new(params, altitude, mach, mass_kg);
        let (v, point, violations) = op.equilibrium(params, kind, &TrimSettings::default())?;
        let lever = lever_at(&v, &point.state(), &point.input());
        Ok(pythonize::pythonize(
            py,
            &LeverOut {
                model: kind,
                altitude_source: source,
                mach,
                point,
                violations,
                lever,
            },
        )?)
    })
}

/// The linearisation about the level-flight trim (`waverider linearize`): the library's
/// `Linearization` as a dict (A, B, C, D row-major, SI, rad; eigenvalues, modes, zeros).
#[pyfunction]
#[pyo3(signature = (altitude_m, mach, mass_kg = None, model = "design", vehicle = None))]
pub fn linearize<'py>(
    py: Python<'py>,
    altitude_m: f64,
    mach: f64,
    mass_kg: Option<f64>,
    model: &str,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    #[derive(serde::Serialize)]
    struct LinearizeOut<'a> {
        model: ModelKind,
        mach: f64,
        #[serde(flatten)]
        linearization: &'a waverider_analysis::Linearization,
    }
    guard(|| {
        let kind = model_kind(model)?;
        let params = params_of(vehicle);
        let op = OperatingPoint::new(params, altitude_m, mach, mass_kg);
        let (v, point) = op.trim(params, kind, &TrimSettings::default())?;
        let lin = linearize_at(&v, &point, None)?;
        Ok(pythonize::pythonize(
            py,
            &LinearizeOut {
                model: kind,
                mach,
                linearization: &lin,
            },
        )?)
    })
}

/// The trim manifold ρ(h₀)φ(V₀) = g/ᾱ₀ of the design model for each body-axis trim AoA
/// in `alpha_deg` (`waverider manifold`): a list of the library's `ManifoldCurve` dicts.
#[pyfunction]
#[pyo3(signature = (alpha_deg, mach_min = 4.0, mach_max = 8.0, points = 17, mass_kg = None, vehicle = None))]
pub fn manifold<'py>(
    py: Python<'py>,
    alpha_deg: Vec<f64>,
    mach_min: f64,
    mach_max: f64,
    points: usize,
    mass_kg: Option<f64>,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        if alpha_deg.is_empty() {
            return Err(Failure::from(AnalysisError::refused(
                "alpha_deg",
                "give at least one trim angle of attack",
            )));
        }
        let params = params_of(vehicle);
        let mass = mass_kg.unwrap_or(params.mass.initial_kg);
        let v = DesignVehicle::new(params, mass)?;
        let curves = alpha_deg
            .iter()
            .map(|&alpha| trim_manifold(&v, alpha, mach_min, mach_max, points))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(pythonize::pythonize(py, &curves)?)
    })
}

/// The paper's reference schedule `h = 20 000 + 2 500 (M − 4)` m, clamped to [20, 30] km
/// and the envelope, at `mach` (checked against the envelope).
#[pyfunction]
#[pyo3(signature = (mach, vehicle = None))]
pub fn reference_altitude_m(mach: f64, vehicle: Option<&Vehicle>) -> PyResult<f64> {
    guard(|| Ok(altitude_or_reference(params_of(vehicle), None, mach)?.0))
}

/// The LQR's design at a reference (`waverider-lqr`): the controller's design model trimmed
/// at (h₀ m, Mach) and `mass_kg` (default: the initial mass), linearised there, augmented
/// with the altitude and speed integrators, and the Riccati equation solved with the
/// weights of `gains` (its `[lqr]` table, or the defaults). Returns a dict: `a` (7×7), `b`
/// (7×2), `q` (7×7), `r` (2×2), `k` (2×7, u = u₀ − K e), `p` (7×7, W = eᵀPe), row-major
/// lists; `state_names`, `trim`, `trim_within_limits`, `closed_loop_eigenvalues`
/// ([re, im] pairs) and `relative_residual`.
#[pyfunction]
#[pyo3(signature = (altitude_m, mach, mass_kg = None, gains = None, vehicle = None))]
pub fn lqr_design<'py>(
    py: Python<'py>,
    altitude_m: f64,
    mach: f64,
    mass_kg: Option<f64>,
    gains: Option<&crate::files::Gains>,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    #[derive(serde::Serialize)]
    struct LqrOut {
        state_names: [&'static str; waverider_lqr::N_E],
        trim: waverider_model::TrimPoint,
        trim_within_limits: bool,
        a: Vec<Vec<f64>>,
        b: Vec<Vec<f64>>,
        q: Vec<Vec<f64>>,
        r: Vec<Vec<f64>>,
        k: Vec<Vec<f64>>,
        p: Vec<Vec<f64>>,
        closed_loop_eigenvalues: Vec<[f64; 2]>,
        relative_residual: f64,
    }
    fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
        (0..R)
            .map(|i| (0..C).map(|j| m[(i, j)]).collect())
            .collect()
    }
    guard(|| {
        let params = params_of(vehicle);
        let mass = mass_kg.unwrap_or(params.mass.initial_kg);
        let model = DesignVehicle::new(params, mass).map_err(AnalysisError::from)?;
        let weights = gains.map(|g| g.lqr).unwrap_or_default();
        let speed = mach * params.environment.speed_of_sound_mps;
        let d = waverider_lqr::LqrDesignPoint::design(&model, &weights, altitude_m, speed)
            .map_err(AnalysisError::from)?;
        let q = nalgebra::SMatrix::<f64, 7, 7>::from_diagonal(&weights.state_weight());
        let r = nalgebra::SMatrix::<f64, 2, 2>::from_diagonal(&weights.input_weight());
        Ok(pythonize::pythonize(
            py,
            &LqrOut {
                state_names: waverider_lqr::STATE_NAMES,
                trim: d.trim,
                trim_within_limits: d.trim_within_limits,
                a: rows(&d.a),
                b: rows(&d.b),
                q: rows(&q),
                r: rows(&r),
                k: rows(&d.k),
                p: rows(&d.p),
                closed_loop_eigenvalues: d
                    .closed_loop_eigenvalues
                    .iter()
                    .map(|e| [e.re, e.im])
                    .collect(),
                relative_residual: d.relative_residual,
            },
        )?)
    })
}
