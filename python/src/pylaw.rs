//! A control law written in Python, flown by the workbench's flights (`simulate(law=obj)`).
//!
//! The object has `control(x, u_held) -> (eta, delta_rad)` — x = (h m, V m/s, γ rad, θ rad,
//! q rad/s) as a NumPy array, u_held = (η, δ rad) the inputs held over the last interval —
//! and optionally `lyapunov(x) -> float` (its W, recorded in the `w0..w2` columns),
//! `set_mass(mass_kg)` (a fuel-gauge refresh, and once before the first control),
//! `set_reference(altitude_m, speed_mps)` (a reference switch, and once before the first
//! control, after `set_mass`) and `advance(x, saturated, dt_s)` (its own states over the
//! coming interval; `saturated`: an input was clipped to its limits or α was outside its
//! limits at that instant), and for `verify_flight` `lyapunov_rate(x, xdot, saturated) ->
//! float` (the rate of its W along the plant's vector field xdot, its own states' rates
//! included).
//!
//! The workbench clips the commands to the vehicle's input limits and keeps the law's
//! reference record (the controller's design model trimmed at the reference). The GIL is
//! taken once per control instant (twice in `verify_flight`, for the rate): `advance` is delivered with the next call into Python,
//! and `lyapunov` is evaluated with `control`. An exception stops the flight (its commands
//! become NaN, which the flight reports as a divergence) and is raised by the call.

use crate::errors::Failure;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::{Arc, Mutex, MutexGuard};
use waverider_design::{ControlOutput, DesignError, FlightLaw, Reference, Saturations};
use waverider_model::{
    trim, DesignVehicle, InputLimits, InputVector, Plant, StateVector, TrimError, TrimSettings,
};

/// The name a Python law's flights carry (`summary["law"]`).
pub const PYTHON_LAW_NAME: &str = "python";

/// What the flight's copy of the law shares with the call that flies it.
#[derive(Default)]
struct Shared {
    /// The first exception the object raised.
    error: Option<PyErr>,
    /// `set_mass(m₀)`, `set_reference(h₀, V₀)` before the first control, not yet delivered.
    pending_start: Option<(f64, f64, f64)>,
    /// `advance(x, saturated, dt_s)` not yet delivered.
    pending_advance: Option<([f64; 5], bool, f64)>,
    /// W at the state of the last control instant.
    last_w: Option<([f64; 5], f64)>,
}

/// Which optional methods the object has.
#[derive(Debug, Clone, Copy)]
struct Methods {
    lyapunov: bool,
    lyapunov_rate: bool,
    set_reference: bool,
    set_mass: bool,
    advance: bool,
}

/// A Python object as a [`FlightLaw`] (module docs).
#[derive(Clone)]
pub struct PyLaw {
    object: Arc<Py<PyAny>>,
    model: DesignVehicle,
    limits: InputLimits,
    reference: Reference,
    has: Methods,
    shared: Arc<Mutex<Shared>>,
}

impl PyLaw {
    /// The object `object` flown on the controller's design model `model` (its limits and
    /// reference records), designed at (h₀ m, V₀ m/s). Refused when the object has no
    /// `control` method.
    pub fn new(
        py: Python<'_>,
        object: Py<PyAny>,
        model: DesignVehicle,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<PyLaw, Failure> {
        let o = object.bind(py);
        let has_method = |name: &str| o.hasattr(name).unwrap_or(false);
        if !has_method("control") {
            return Err(Failure::BadInput(
                "law: a Python law needs a method control(x, u_held) -> (eta, delta_rad)".into(),
            ));
        }
        let has = Methods {
            lyapunov: has_method("lyapunov"),
            lyapunov_rate: has_method("lyapunov_rate"),
            set_reference: has_method("set_reference"),
            set_mass: has_method("set_mass"),
            advance: has_method("advance"),
        };
        let reference = reference_at(&model, altitude_m, speed_mps)?;
        let shared = Shared {
            pending_start: Some((model.mass_kg(), altitude_m, speed_mps)),
            ..Shared::default()
        };
        Ok(PyLaw {
            object: Arc::new(object),
            limits: model.limits(),
            model,
            reference,
            has,
            shared: Arc::new(Mutex::new(shared)),
        })
    }

    /// The first exception the object raised during the flight, if any (taken).
    pub fn take_error(&self) -> Option<PyErr> {
        self.lock().error.take()
    }

    fn lock(&self) -> MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f` with the GIL, after delivering the pending calls (the start, `advance`); an
    /// exception is kept (the first one) and `None` returned.
    fn call<T>(&self, f: impl FnOnce(Python<'_>, &Bound<'_, PyAny>) -> PyResult<T>) -> Option<T> {
        let mut shared = self.lock();
        if shared.error.is_some() {
            return None;
        }
        let start = shared.pending_start.take();
        let advance = shared.pending_advance.take();
        let has = self.has;
        let r = Python::attach(|py| {
            let o = self.object.bind(py);
            if let Some((mass_kg, h, v)) = start {
                if has.set_mass {
                    o.call_method1("set_mass", (mass_kg,))?;
                }
                if has.set_reference {
                    o.call_method1("set_reference", (h, v))?;
                }
            }
            if let Some((x, saturated, dt)) = advance {
                o.call_method1("advance", (PyArray1::from_slice(py, &x), saturated, dt))?;
            }
            f(py, o)
        });
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                shared.error = Some(e);
                None
            }
        }
    }
}

/// The reference record of the design model trimmed at (h₀, V₀) (an equilibrium beyond
/// the limits is kept, as the laws designed at a trim keep it).
fn reference_at(model: &DesignVehicle, h: f64, v: f64) -> Result<Reference, DesignError> {
    model.check_operating_point(h, v)?;
    let t = match trim(model, h, v, &TrimSettings::default()) {
        Ok(t) => t,
        Err(TrimError::LimitViolated { point, .. }) => *point,
        Err(e) => {
            return Err(DesignError::Law {
                law: PYTHON_LAW_NAME,
                message: format!(
                    "no equilibrium of the controller's model at ({h} m, {v} m/s): {e}"
                ),
            })
        }
    };
    Ok(Reference::at_trim(model, &t))
}

fn state(x: &StateVector<f64>) -> [f64; 5] {
    [x[0], x[1], x[2], x[3], x[4]]
}

impl FlightLaw for PyLaw {
    type Gain = f64;

    fn name(&self) -> &'static str {
        PYTHON_LAW_NAME
    }

    fn control(&self, x: &StateVector<f64>, u_held: &InputVector<f64>) -> ControlOutput {
        let xs = state(x);
        let lyapunov = self.has.lyapunov;
        let answer = self.call(|py, o| {
            let xa = PyArray1::from_slice(py, &xs);
            let ua = PyArray1::from_slice(py, &[u_held[0], u_held[1]]);
            let r = o.call_method1("control", (xa.clone(), ua))?;
            let (eta, delta): (f64, f64) = r.cast::<PyTuple>().map_err(PyErr::from)?.extract()?;
            let w = if lyapunov {
                Some(o.call_method1("lyapunov", (xa,))?.extract::<f64>()?)
            } else {
                None
            };
            Ok((eta, delta, w))
        });
        let (eta_command, delta_command_rad) = match answer {
            Some((eta, delta, w)) => {
                if let Some(w) = w {
                    self.lock().last_w = Some((xs, w));
                }
                (eta, delta)
            }
            None => (f64::NAN, f64::NAN),
        };
        let clamp = |v: f64, (lo, hi): (f64, f64)| if v.is_nan() { v } else { v.clamp(lo, hi) };
        let eta = clamp(eta_command, self.limits.eta);
        let delta_rad = clamp(delta_command_rad, self.limits.delta_rad);
        let alpha = x[3] - x[2];
        let (al, ah) = self.limits.alpha_rad;
        ControlOutput {
            eta,
            delta_rad,
            eta_command,
            delta_command_rad,
            theta_c_rad: self.reference.theta0_rad,
            theta_c_dot_rad_s: 0.0,
            q_c_rad_s: 0.0,
            q_c_dot_rad_s2: 0.0,
            gamma_d_rad: x[2],
            saturations: Saturations {
                eta: eta != eta_command,
                alpha: !(al..=ah).contains(&alpha),
                pitch: false,
                delta: delta_rad != delta_command_rad,
            },
        }
    }

    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        self.reference = reference_at(&self.model, altitude_m, speed_mps)?;
        if self.has.set_reference {
            self.call(|_, o| {
                o.call_method1("set_reference", (altitude_m, speed_mps))
                    .map(|_| ())
            });
        }
        Ok(())
    }

    fn set_mass(&mut self, mass_kg: f64) {
        self.model.set_mass(mass_kg);
        let (h, v) = (self.reference.altitude_m, self.reference.speed_mps);
        if let Ok(r) = reference_at(&self.model, h, v) {
            self.reference = r;
        }
        if self.has.set_mass {
            self.call(|_, o| o.call_method1("set_mass", (mass_kg,)).map(|_| ()));
        }
    }

    fn reference(&self) -> &Reference {
        &self.reference
    }

    fn limits(&self) -> &InputLimits {
        &self.limits
    }

    fn speed_of_sound_mps(&self) -> f64 {
        self.model.environment.speed_of_sound_mps
    }

    /// The object's `lyapunov(x)`, evaluated with `control` at the same instant (NaN
    /// without one).
    fn lyapunov_values(&self, x: &StateVector<f64>, _out: &ControlOutput) -> [f64; 3] {
        let xs = state(x);
        let cached = self
            .lock()
            .last_w
            .filter(|(at, _)| *at == xs)
            .map(|(_, w)| w);
        let w = match cached {
            Some(w) => w,
            None if self.has.lyapunov => self
                .call(|py, o| {
                    o.call_method1("lyapunov", (PyArray1::from_slice(py, &xs),))?
                        .extract::<f64>()
                })
                .unwrap_or(f64::NAN),
            None => f64::NAN,
        };
        [w; 3]
    }

    fn lyapunov_labels(&self) -> [&'static str; 3] {
        ["", "", "W (the Python law's)"]
    }

    /// The object's `lyapunov_rate(x, xdot, saturated)` — the rate of its W along the
    /// plant's vector field `xdot` (with its own states' rates) — for `verify_flight`;
    /// `None` without one (the workflow then refuses the law by name).
    fn lyapunov_rate(
        &self,
        x: &StateVector<f64>,
        xdot: &StateVector<f64>,
        out: &ControlOutput,
    ) -> Option<f64> {
        if !self.has.lyapunov_rate {
            return None;
        }
        let (xs, xd) = (state(x), state(xdot));
        let saturated = out.saturations.any();
        Some(
            self.call(|py, o| {
                o.call_method1(
                    "lyapunov_rate",
                    (
                        PyArray1::from_slice(py, &xs),
                        PyArray1::from_slice(py, &xd),
                        saturated,
                    ),
                )?
                .extract::<f64>()
            })
            .unwrap_or(f64::NAN),
        )
    }

    fn advance(&mut self, x: &StateVector<f64>, out: &ControlOutput, dt_s: f64) {
        if self.has.advance {
            self.lock().pending_advance = Some((state(x), out.saturations.any(), dt_s));
        }
    }
}
