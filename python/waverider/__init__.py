"""waverider: a control-design workbench for the nonlinear flight control of an
airbreathing hypersonic vehicle (Poulain, Piet-Lahanier, Serre, AIAA 2009-7290), from Python.

The same Rust library as the ``waverider`` command line, with its numbers to the last
digit: trims, linearisations (NumPy arrays, ``to_control()`` for python-control), the
paper's guidance (29)–(32) and backstepping autopilot (33)–(40) flown in closed loop, and
the Lyapunov checks along flights.

Units are in the names: metres (``_m``), Mach numbers, kilograms (``_kg``), seconds
(``_s``); angles in radians in matrices and ``*_rad`` fields, in degrees in ``*_deg``
fields. Bad input raises :class:`ValueError` with the CLI's one-line message (the quantity,
its value and the limit); a computation that fails on a valid request raises
:class:`WaveriderError` (a :class:`RuntimeError`). Long calls (``simulate``,
``verify_flight``) release the GIL, accept ``progress=callable(done, total)`` and stop on
Ctrl-C with :class:`KeyboardInterrupt`, leaving no output file behind.

>>> import waverider as wr
>>> t = wr.trim(24_000, 5.0)
>>> round(t.alpha_deg, 3)  # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import Gains, Vehicle, WaveriderError
from ._records import Record, complex_array

__version__: str = _native.__version__

__all__ = [
    "Vehicle",
    "Gains",
    "WaveriderError",
    "Record",
    "Trim",
    "Lever",
    "Linearization",
    "Simulation",
    "FlightVerification",
    "trim",
    "lever",
    "linearize",
    "manifold",
    "reference_altitude_m",
    "scenario",
    "embedded_scenarios",
    "simulate",
    "verify_flight",
]

Progress = Callable[[float, float], Any]
"""``progress(done, total)``: simulated seconds of a flight, runs of a campaign, …"""

PathArg = Union[str, "PathLike[str]"]


# --------------------------------------------------------------------------- files


def scenario(name_or_path: str, *, vehicle: Optional[Vehicle] = None) -> Record:
    """A scenario (an embedded name: ``paper-cruise``, ``altitude-step``,
    ``unhealthy-launch``, or a TOML file), validated against the vehicle's envelope:
    its start, reference schedule, duration and model-error cases
    (``waverider scenario NAME --json``)."""
    return Record(_native.scenario(str(name_or_path), vehicle))


def embedded_scenarios() -> Dict[str, str]:
    """The embedded scenarios' TOML texts by name, to copy and edit."""
    return dict(_native.embedded_scenarios())


# --------------------------------------------------------------------------- points


class Trim(Record):
    """A level-flight trim (γ = 0, q = 0; V̇ = γ̇ = q̇ = 0 solved for α, η, δ by Newton's
    method with exact Jacobians): ``alpha_rad`` (= θ), ``eta``, ``delta_rad``, the state
    ``altitude_m``, ``speed_mps``, ``mass_kg``, the forces ``lift_n``, ``drag_n``,
    ``thrust_n``, ``lift_to_drag``, the air data ``mach``, ``dynamic_pressure_pa``, and the
    solver's ``residual_norm`` and ``iterations``."""

    @property
    def alpha_deg(self) -> float:
        """Angle of attack (= pitch attitude θ at γ = 0), deg."""
        return float(np.degrees(self._data["alpha_rad"]))

    @property
    def theta_deg(self) -> float:
        """Pitch attitude θ = α (level flight), deg."""
        return self.alpha_deg

    @property
    def delta_deg(self) -> float:
        """Elevator δ, deg."""
        return float(np.degrees(self._data["delta_rad"]))


def trim(
    altitude_m: float,
    mach: float,
    *,
    mass_kg: Optional[float] = None,
    model: str = "design",
    vehicle: Optional[Vehicle] = None,
) -> Trim:
    """Trims the vehicle in level flight at ``altitude_m`` and ``mach``
    (``waverider trim``).

    ``model``: ``"design"`` (the control-oriented model the controller knows) or
    ``"truth"`` (tables, nonlinear inlet, thrust moment). ``mass_kg`` defaults to the
    vehicle's initial mass. A request outside the envelope raises ``ValueError``; a trim that
    needs a throttle above 1 or an elevator beyond its travel raises ``WaveriderError``.
    """
    d = _native.trim(float(altitude_m), float(mach), mass_kg, model, vehicle)
    flat = dict(d.pop("point"))
    flat.update(d)
    return Trim(flat)


class Lever(Record):
    """The lever l_e of point D (``lever.lever_m``, positive ahead of the centre of mass)
    that cancels the elevator's effect on γ̇_D, with the partials it comes from
    (``lever.dlift_ddelta_n_per_rad``, …, ``lever.dgamma_d_dot_ddelta`` ≈ 0), at the
    equilibrium ``point`` (solved even beyond a limit; the ``violations`` are listed)."""

    @property
    def lever_m(self) -> float:
        """l_e, m."""
        return float(self._data["lever"]["lever_m"])

    @property
    def trim_feasible(self) -> bool:
        """Whether the equilibrium respects the throttle and elevator limits."""
        return not self._data["violations"]


def lever(
    mach: float,
    *,
    altitude_m: Optional[float] = None,
    mass_kg: Optional[float] = None,
    model: str = "design",
    vehicle: Optional[Vehicle] = None,
) -> Lever:
    """The lever of point D at Mach ``mach`` (``waverider lever``), at ``altitude_m`` or,
    when it is ``None``, on the paper's reference schedule (``altitude_source`` says
    which)."""
    return Lever(_native.lever(float(mach), altitude_m, mass_kg, model, vehicle))


class Linearization(Record):
    """δẋ = A δx + B δu, δy = C δx + D δu about a level-flight trim, from one dual-number
    evaluation (no finite differences). State (h, V, γ, θ, q), inputs (η, δ), SI units,
    angles in rad; outputs h and h_D = h + l_e sin θ (point D).

    ``A``, ``B``, ``C``, ``D`` are float64 arrays; ``eigenvalues`` a complex array (sorted by
    modulus, descending); ``modes`` the named modes (short period, phugoid, height mode);
    ``zeros`` the transmission zeros of δ → h and δ → h_D with the throttle held.
    """

    @property
    def A(self) -> np.ndarray:  # noqa: N802 - the control convention
        """∂f/∂x at the trim, 5×5."""
        return np.array(self._data["a"], dtype=np.float64)

    @property
    def B(self) -> np.ndarray:  # noqa: N802
        """∂f/∂u at the trim, 5×2."""
        return np.array(self._data["b"], dtype=np.float64)

    @property
    def C(self) -> np.ndarray:  # noqa: N802
        """Output matrix, p×5 (rows: ``output_names``)."""
        return np.array(self._data["c"], dtype=np.float64).reshape(-1, 5)

    @property
    def D(self) -> np.ndarray:  # noqa: N802
        """Feedthrough, p×2."""
        return np.array(self._data["d"], dtype=np.float64).reshape(-1, 2)

    @property
    def eigenvalues(self) -> np.ndarray:  # type: ignore[override]
        """Eigenvalues of A, 1/s."""
        return complex_array(self._data["eigenvalues"])

    def mode(self, name: str) -> Record:
        """The first mode named ``name`` (``"short_period"``, ``"phugoid"``,
        ``"height"``, …)."""
        for m in self._data["modes"]:
            if m["name"] == name:
                return Record(m)
        names = sorted({m["name"] for m in self._data["modes"]})
        raise KeyError(f"no mode {name!r} (modes: {', '.join(names)})")

    def zeros_of(self, output: str) -> np.ndarray:
        """The transmission zeros of δ → ``output`` (``"h"`` or ``"h_D"``), 1/s."""
        for z in self._data["zeros"]:
            if z["output"] == output:
                return complex_array(z["zeros"])
        raise KeyError(f"no zeros for output {output!r}")

    def to_control(self) -> Any:
        """The linearisation as a ``control.StateSpace`` (python-control), with the state,
        input and output names. Raises ``ImportError`` naming the package when
        python-control is not installed."""
        try:
            import control  # type: ignore[import-not-found]
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError(
                "Linearization.to_control() needs python-control: "
                "pip install control (or pip install 'waverider[control]')"
            ) from e
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=list(self._data["state_names"]),
            inputs=list(self._data["input_names"]),
            outputs=list(self._data["output_names"]),
        )


def linearize(
    altitude_m: float,
    mach: float,
    *,
    mass_kg: Optional[float] = None,
    model: str = "design",
    vehicle: Optional[Vehicle] = None,
) -> Linearization:
    """Linearises about the level-flight trim at ``altitude_m`` and ``mach``
    (``waverider linearize``)."""
    return Linearization(
        _native.linearize(float(altitude_m), float(mach), mass_kg, model, vehicle)
    )


def manifold(
    alpha_deg: Union[float, Sequence[float]],
    *,
    mach_min: float = 4.0,
    mach_max: float = 8.0,
    points: int = 17,
    mass_kg: Optional[float] = None,
    vehicle: Optional[Vehicle] = None,
) -> List[Record]:
    """The trim manifold ρ(h₀)φ(V₀) = g/ᾱ₀ of the design model for each body-axis trim
    AoA in ``alpha_deg`` (``waverider manifold``): one curve per angle, its ``points``
    (Mach, altitude, δ, η, feasibility)."""
    angles = [float(alpha_deg)] if np.isscalar(alpha_deg) else [float(a) for a in alpha_deg]  # type: ignore[arg-type]
    curves = _native.manifold(angles, mach_min, mach_max, points, mass_kg, vehicle)
    return [Record(c) for c in curves]


def reference_altitude_m(mach: float, *, vehicle: Optional[Vehicle] = None) -> float:
    """The paper's reference schedule h = 20 000 + 2 500 (M − 4) m, clamped to
    [20, 30] km and the vehicle's envelope."""
    return _native.reference_altitude_m(float(mach), vehicle)


# --------------------------------------------------------------------------- flights


@dataclass(frozen=True)
class Simulation:
    """A closed-loop flight: the ``summary`` (tracking at the end of every segment, peaks,
    saturation fractions, fuel, events), the ``trajectory`` as 1-D arrays with
    ``trajectory.csv``'s column names (``pandas.DataFrame(sim.trajectory)``), and the
    ``files`` written under ``out``."""

    summary: Record
    trajectory: Dict[str, np.ndarray] = field(repr=False)
    files: List[str] = field(default_factory=list)

    @property
    def completed(self) -> bool:
        """Whether the flight reached the scenario's end."""
        return bool(self.summary["completed"])

    def to_dict(self) -> Dict[str, Any]:
        """The summary as ``waverider simulate --json`` prints it (with ``files``)."""
        d = self.summary.to_dict()
        d["files"] = list(self.files)
        return d


def simulate(
    scenario: str,
    case: str = "nominal",
    *,
    plant: str = "truth",
    truth_aero: str = "tables",
    gains: Optional[Gains] = None,
    law: Optional[str] = None,
    dt_s: float = 0.01,
    lever: str = "reference",
    mass_refresh_s: float = 10.0,
    sample_s: Optional[float] = None,
    integrator: str = "rk4",
    tolerance: float = 1e-10,
    record: bool = True,
    out: Optional[PathArg] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
) -> Simulation:
    """Flies the paper's controller (or ``law="integral"``) in closed loop against the
    simulated vehicle (``waverider simulate``).

    ``scenario``: an embedded name or a TOML file; ``case``: the model-error case of the
    controller's model (``nominal``, ``paper-low-torque``, ``paper-high-torque`` or one of
    the scenario file's); ``plant``: ``"truth"`` or ``"design"``; ``gains``: a
    :class:`Gains` (its ``law`` is used unless ``law`` is given); ``dt_s``: the control
    period and RK4 step; ``sample_s``: one trajectory sample every so many seconds;
    ``integrator``: ``"rk4"`` or ``"dopri5"`` (with ``tolerance``); ``out``: a directory for
    trajectory.csv, summary.json and the figures. A flight that stops early is returned with
    ``completed`` false (its events say why), not raised.
    """
    summary, trajectory, files = _native.simulate(
        str(scenario),
        case,
        plant=plant,
        truth_aero=truth_aero,
        gains=gains,
        law=law,
        dt_s=dt_s,
        lever=lever,
        mass_refresh_s=mass_refresh_s,
        sample_s=sample_s,
        integrator=integrator,
        tolerance=tolerance,
        record=record,
        out=None if out is None else str(out),
        vehicle=vehicle,
        progress=progress,
    )
    return Simulation(Record(summary), dict(trajectory), list(files))


@dataclass(frozen=True)
class FlightVerification:
    """The Lyapunov functions W₀ (29), W₁ (35), W₂ (38) (and the integral law's W_I) along
    a flight: the ``result`` (increase intervals with their causes, the decomposition's
    residual, per-function summaries), the recorded instants ``samples`` with
    ``lyapunov_terms.csv``'s columns, and the ``files`` written under ``out``."""

    result: Record
    samples: Dict[str, np.ndarray] = field(repr=False)
    files: List[str] = field(default_factory=list)

    def to_dict(self) -> Dict[str, Any]:
        """As ``waverider verify flight --json`` prints it (with ``files``)."""
        d = self.result.to_dict()
        d["files"] = list(self.files)
        return d


def verify_flight(
    scenario: str,
    case: str = "nominal",
    *,
    plant: str = "truth",
    truth_aero: str = "tables",
    gains: Optional[Gains] = None,
    law: Optional[str] = None,
    dt_s: float = 0.01,
    lever: str = "reference",
    mass_refresh_s: float = 10.0,
    relative_rate_per_s: Optional[float] = None,
    sample_s: Optional[float] = None,
    out: Optional[PathArg] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
) -> FlightVerification:
    """Flies the scenario (RK4) and checks W₀, W₁, W₂ along the plant's flow, the model's
    and the feedback form (15), naming the cause of every increase
    (``waverider verify flight``). Options as :func:`simulate`; ``relative_rate_per_s``: the
    rate Ẇ/W above which W counts as increasing."""
    result, samples, files = _native.verify_flight(
        str(scenario),
        case,
        plant=plant,
        truth_aero=truth_aero,
        gains=gains,
        law=law,
        dt_s=dt_s,
        lever=lever,
        mass_refresh_s=mass_refresh_s,
        relative_rate_per_s=relative_rate_per_s,
        sample_s=sample_s,
        out=None if out is None else str(out),
        vehicle=vehicle,
        progress=progress,
    )
    return FlightVerification(Record(result), dict(samples), list(files))
