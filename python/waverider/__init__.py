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
    "lqr_design",
    "manifold",
    "reference_altitude_m",
    "scenario",
    "embedded_scenarios",
    "simulate",
    "verify_flight",
    "region_problem",
    "verify_region",
    "verify_certify",
    "check_certificate",
    "schedule",
    "tune",
    "Tuning",
    "montecarlo",
    "report",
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


def lqr_design(
    altitude_m: float,
    mach: float,
    *,
    mass_kg: Optional[float] = None,
    gains: Optional[Gains] = None,
    vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]:
    """The LQR law's design at a reference (``law = "lqr"``): the augmented linearisation
    ``a`` (7x7), ``b`` (7x2), the weights ``q``, ``r``, the gain ``k`` (u = u0 - K e) and
    the Riccati solution ``p`` (W = e'Pe) as NumPy arrays, with the trim, the closed-loop
    eigenvalues (complex) and the Riccati residual."""
    d = dict(_native.lqr_design(float(altitude_m), float(mach), mass_kg, gains, vehicle))
    for key in ("a", "b", "q", "r", "k", "p"):
        d[key] = np.array(d[key], dtype=float)
    d["closed_loop_eigenvalues"] = np.array(
        [complex(re, im) for re, im in d["closed_loop_eigenvalues"]]
    )
    return d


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
    if isinstance(alpha_deg, (int, float)):
        angles = [float(alpha_deg)]
    else:
        angles = [float(a) for a in alpha_deg]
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


def _law_by_name(workflow: str, law: Any) -> None:
    """Refuses a law object where only a law's name is taken (yet)."""
    if law is not None and not isinstance(law, str):
        raise TypeError(
            f"{workflow}: law must be a law's name (\"paper\", \"integral\", \"lqr\"); "
            "a law written in Python is flown by simulate and verify_flight only"
        )


def simulate(
    scenario: str,
    case: str = "nominal",
    *,
    plant: str = "truth",
    truth_aero: str = "tables",
    gains: Optional[Gains] = None,
    law: Optional[Any] = None,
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
    """Flies the paper's controller (or ``law="integral"``, ``law="lqr"``) in closed loop against the
    simulated vehicle (``waverider simulate``).

    ``scenario``: an embedded name or a TOML file; ``case``: the model-error case of the
    controller's model (``nominal``, ``paper-low-torque``, ``paper-high-torque`` or one of
    the scenario file's); ``plant``: ``"truth"`` or ``"design"``; ``gains``: a
    :class:`Gains` (its ``law`` is used unless ``law`` is given); ``dt_s``: the control
    period and RK4 step; ``sample_s``: one trajectory sample every so many seconds;
    ``integrator``: ``"rk4"`` or ``"dopri5"`` (with ``tolerance``); ``out``: a directory for
    trajectory.csv, summary.json and the figures. A flight that stops early is returned with
    ``completed`` false (its events say why), not raised.

    ``law`` may also be a law written in Python: an object with ``control(x, u_held) ->
    (eta, delta_rad)`` (x = (h m, V m/s, γ rad, θ rad, q rad/s), u_held = (η, δ rad) held
    over the last interval, NumPy arrays) and optionally ``lyapunov(x) -> float``,
    ``set_mass(mass_kg)`` and ``set_reference(altitude_m, speed_mps)`` (each called once
    before the first control, then at every fuel-gauge refresh and reference switch),
    ``advance(x, saturated, dt_s)`` (its own states over the coming interval; ``saturated``:
    an input was clipped or α was outside its limits). It is flown on the truth plant (or
    ``plant``) with its commands clipped to the input limits; the summary's law is
    ``"python"``; an exception it raises stops the flight and is raised here.
    """
    law_object = None
    if law is not None and not isinstance(law, str):
        law_object, law = law, None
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
        law_object=law_object,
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
    rate Ẇ/W above which W counts as increasing. With ``law="lqr"`` (a law without the
    paper's structure): the law's own W = eᵀPe and its exact rate along the flight, checked
    against W's change between instants, and the intervals where W increases (samples:
    ``t_s, segment, w, w_dot, altitude_m, mach, saturated``). A law written in Python (as
    for :func:`simulate`) is checked the same way when it has ``lyapunov_rate(x, xdot,
    saturated) -> float``, the rate of its W along the plant's vector field ``xdot`` (its own
    states' rates included); without one it is refused by name."""
    law_object = None
    if law is not None and not isinstance(law, str):
        law_object, law = law, None
    result, samples, files = _native.verify_flight(
        str(scenario),
        case,
        plant=plant,
        truth_aero=truth_aero,
        gains=gains,
        law=law,
        law_object=law_object,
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


# --------------------------------------------------------------------------- regions


def region_problem(
    altitude_m: float,
    mach: float,
    *,
    mass_kg: Optional[float] = None,
    case: str = "nominal",
    gains: Optional[Gains] = None,
    law: Optional[str] = None,
    box: Optional[Dict[str, float]] = None,
    estimates: Optional[Dict[str, float]] = None,
    center: Optional[Dict[str, float]] = None,
    flow: Optional[str] = None,
    atmosphere: Optional[str] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    refine: Optional[int] = None,
    threads: Optional[int] = None,
    vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]:
    """The region problem at the reference (``altitude_m``, ``mach``): the controller's
    design model scaled by the built-in ``case``, the paper's gains of ``gains``, and the box
    of offsets (h − h₀ m, V − V₀ m/s, γ_D deg, θ − θ_c deg, q − q_c deg/s). A dict with the
    library's (and a certificate file's) field names; ``box`` and ``center`` update
    ``region.half_widths`` and ``region.center`` (keys ``altitude_m``, ``speed_mps``,
    ``gamma_deg``, ``theta_deg``, ``q_deg_s``), ``flow`` is ``"full"`` or
    ``"feedback-form"``, ``atmosphere`` ``"exponential"`` or ``"homogeneous"``. ``law`` is
    ``"paper"`` or ``"integral"`` (default: the gains' ``law``); for the integral law the
    function checked is W_I over the box extended by the estimates, whose half-widths
    ``estimates`` updates (keys ``attitude_deg``, ``specific_force_mps2``,
    ``pitch_acceleration_deg_s2``; docs/integral-law.md §9b). An unknown key is refused by
    name when the problem is used."""
    if law is not None:
        gains = (gains if gains is not None else Gains()).with_law(law)
    p = _native.region_problem(float(altitude_m), float(mach), mass_kg, case, gains, vehicle)
    r = p["region"]
    if estimates:
        r["estimates"] = {
            "attitude_deg": 4.0,
            "specific_force_mps2": 4.0,
            "pitch_acceleration_deg_s2": 120.0,
            **r.get("estimates", {}),
            **estimates,
        }
    if box:
        r["half_widths"].update(box)
    if center:
        r["center"].update(center)
    for key, value in (("flow", flow), ("atmosphere", atmosphere), ("samples", samples),
                       ("seed", seed), ("refine", refine), ("threads", threads)):
        if value is not None:
            r[key] = value
    return p


def verify_region(
    altitude_m: Optional[float] = None,
    mach: Optional[float] = None,
    *,
    problem: Optional[Dict[str, Any]] = None,
    out: Optional[PathArg] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
    **problem_options: Any,
) -> Record:
    """Ẇ₂ over a box of states around a reference (``waverider verify region``): at
    quasi-random samples (scrambled Sobol, seeded) on the controller's design model, the
    worst refined by a local search, and the largest sublevel set {W₂ < c} in the box with
    no increase found — sampling evidence, not a proof. The problem is ``problem`` (from
    :func:`region_problem`) or built from ``altitude_m``, ``mach`` and the keyword options
    of :func:`region_problem`. Returns the result (``outcome``, ``violations``, ``worst``,
    ``level_set_c``, …, ``files``)."""
    p = _problem(altitude_m, mach, problem, vehicle, problem_options)
    result, files = _native.verify_region(p, None if out is None else str(out), vehicle, progress)
    result["files"] = files
    return Record(result)


def verify_certify(
    altitude_m: Optional[float] = None,
    mach: Optional[float] = None,
    *,
    problem: Optional[Dict[str, Any]] = None,
    c1: Optional[float] = None,
    c2: Optional[float] = None,
    cross_time_s: Optional[float] = None,
    max_boxes: int = 1_000_000,
    max_depth: int = 60,
    max_seconds: Optional[float] = None,
    out: Optional[PathArg] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
    **problem_options: Any,
) -> Record:
    """A certificate of decrease by interval arithmetic (``waverider verify certify``):
    branch and bound of W = W₂ + τ C over the shell c₁ ≤ W ≤ c₂ in the box (default c₂
    from the region's level set, below θ_c's first switch; c₁ = c₂/10; τ =
    ``cross_time_s``, 0 for the paper's W₂). Returns the summary (``outcome``: certified,
    not-certified or budget-exhausted — not raised —, the leaves, the proven volume
    fraction, ``files``); with ``out`` the certificate.json that
    :func:`check_certificate` re-checks."""
    p = _problem(altitude_m, mach, problem, vehicle, problem_options)
    summary, files = _native.verify_certify(
        p, c1=c1, c2=c2, cross_time_s=cross_time_s, max_boxes=max_boxes, max_depth=max_depth,
        max_seconds=max_seconds, out=None if out is None else str(out), vehicle=vehicle,
        progress=progress,
    )
    summary["files"] = files
    return Record(summary)


def check_certificate(
    path: PathArg, *, vehicle: Optional[Vehicle] = None, progress: Optional[Progress] = None
) -> Record:
    """Re-checks a certificate file from its problem alone (``waverider verify
    check-certificate``): ``valid``, ``outcome``, ``leaves`` and the first ``problem``."""
    return Record(_native.check_certificate(str(path), vehicle, progress))


def _problem(altitude_m, mach, problem, vehicle, options) -> Dict[str, Any]:
    if problem is not None:
        if altitude_m is not None or mach is not None or options:
            raise ValueError("problem: give either a problem or altitude_m, mach and its options")
        return problem
    if altitude_m is None or mach is None:
        raise ValueError("altitude_m, mach: the reference is needed (or a problem)")
    return region_problem(altitude_m, mach, vehicle=vehicle, **options)


# --------------------------------------------------------------------------- workflows


def schedule(
    *,
    mach_min: Optional[float] = None,
    mach_max: Optional[float] = None,
    points: Optional[int] = None,
    masses_kg: Optional[Sequence[float]] = None,
    model: Optional[str] = None,
    out: Optional[PathArg] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
) -> Record:
    """Trim, lever, modes and zeros along the reference schedule
    h = 20 000 + 2 500 (M − 4) m (``waverider schedule``): ``settings`` and ``points``
    (one per Mach number, mass and model), ``files``. ``model``: ``"design"`` or
    ``"truth"`` (default both)."""
    settings = _native.schedule_settings(vehicle)
    for key, value in (("mach_min", mach_min), ("mach_max", mach_max), ("points", points)):
        if value is not None:
            settings[key] = value
    if masses_kg is not None:
        settings["masses_kg"] = [float(m) for m in masses_kg]
    if model is not None:
        settings["models"] = [model]
    doc, _ = _native.schedule(settings, None if out is None else str(out), vehicle, progress)
    return Record(doc)


class Tuning(Record):
    """A tuning (``waverider tune``): ``status``, ``law``, ``iterations``, the ``gains`` found
    (the paper's and the integral law's; every law's free ``variables``), the
    ``history``, the ``validation`` flights of the starting and the tuned gains, ``files``;
    :attr:`tuned_gains` as a :class:`Gains` (``None`` when the tuning has no gains)."""

    __slots__ = ("_tuned",)

    def __init__(self, data: Dict[str, Any], tuned_toml: Optional[str]):
        super().__init__(data)
        object.__setattr__(
            self, "_tuned", None if tuned_toml is None else Gains.from_toml(tuned_toml, "tuned gains")
        )

    def __reduce__(self) -> Any:
        return (type(self), (self._data, None if self._tuned is None else self._tuned.to_toml()))

    @property
    def tuned_gains(self) -> Optional[Gains]:
        """The tuned gains, ready for :func:`simulate` (``gains=``)."""
        return self._tuned


def tune(
    *,
    gains: Optional[Gains] = None,
    law: Optional[str] = None,
    targets: Optional[PathArg] = None,
    max_iterations: Optional[int] = None,
    cases: Optional[Sequence[str]] = None,
    alpha_min_deg: Optional[float] = None,
    alpha_max_deg: Optional[float] = None,
    q_max_deg_s: Optional[float] = None,
    margin_deg: Optional[float] = None,
    window_s: Optional[float] = None,
    write: Optional[PathArg] = None,
    out: Optional[PathArg] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
) -> Tuning:
    """Tunes the gains (``waverider tune``) by sequential convex programming (Clarabel
    QPs) with exact sensitivities from dual-number flights, under the AoA and pitch-rate
    limits (minus ``margin_deg``, after ``window_s``) on the stress scenarios × ``cases`` ×
    masses, then validates them by simulation. The law is ``law`` (``"paper"``,
    ``"integral"`` or ``"lqr"``, default: the gains' ``law``); the integral law's own gains
    are then among the free variables, and for the LQR its ten ``[lqr]`` weights but the
    speed clip. ``progress(iteration, max_iterations)``. ``write``: a path for
    the tuned gains file."""
    if law is not None:
        gains = (gains if gains is not None else Gains()).with_law(law)
    settings = _native.tune_settings(vehicle)
    for key, value in (("max_iterations", max_iterations), ("alpha_min_deg", alpha_min_deg),
                       ("alpha_max_deg", alpha_max_deg), ("q_max_deg_s", q_max_deg_s),
                       ("margin_deg", margin_deg), ("window_s", window_s)):
        if value is not None:
            settings[key] = value
    if cases is not None:
        settings["cases"] = list(cases)
    doc, tuned, _ = _native.tune(
        settings, gains=gains, targets=None if targets is None else str(targets),
        write=None if write is None else str(write), out=None if out is None else str(out),
        vehicle=vehicle, progress=progress,
    )
    return Tuning(doc, tuned)


def montecarlo(
    scenario: str,
    runs: int,
    *,
    seed: int = 0,
    threads: Optional[int] = None,
    gains: Optional[Gains] = None,
    law: Optional[str] = None,
    campaign: Optional[PathArg] = None,
    out: Optional[PathArg] = None,
    resume: Optional[PathArg] = None,
    shard: Optional[str] = None,
    force: bool = False,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
) -> Record:
    """A robustness campaign (``waverider montecarlo``): ``runs`` flights of ``scenario``
    with the controller's model-error factors and the initial offsets drawn from the
    campaign file (default: the embedded one) by ``seed`` — the same runs whatever
    ``threads``. Returns ``scenario``, ``runs``, ``seed``, ``summary`` (success rate with its
    95 % Wilson interval, spreads, worst runs), ``replay`` and ``files``. With ``out`` (or
    ``resume``) a campaign directory; an interrupted campaign keeps its finished runs in
    runs.csv and ``resume=`` carries on from them; an ``out`` that holds a campaign is
    refused unless ``force=True`` (started anew). ``shard="I/N"`` flies one slice. The
    runs are streamed to runs.csv (or a temporary file) and summarised from it: memory does
    not grow with ``runs``."""
    _law_by_name("montecarlo", law)
    doc, _ = _native.montecarlo(
        str(scenario), int(runs), gains=gains, vehicle=vehicle, progress=progress, seed=seed,
        threads=threads, law=law, campaign=None if campaign is None else str(campaign),
        out=None if out is None else str(out), resume=None if resume is None else str(resume),
        shard=shard, force=force,
    )
    return Record(doc)


def report(
    out: PathArg,
    *,
    quick: bool = False,
    gains: Optional[Gains] = None,
    runs: Optional[int] = None,
    threads: Optional[int] = None,
    vehicle: Optional[Vehicle] = None,
    progress: Optional[Progress] = None,
) -> Record:
    """The design report (``waverider report``) under ``out``: report.html (self-contained),
    report.md, report.json and the data and figures of every section. Returns the index
    (``findings``, ``timings_s``, ``files``). ``quick``: the short version; ``runs``: the
    campaign's runs."""
    return Record(
        _native.report(
            str(out), gains=gains, vehicle=vehicle, progress=progress, quick=quick, runs=runs,
            threads=threads,
        )
    )
