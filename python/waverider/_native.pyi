"""Type stubs of the extension module `waverider._native` (the Rust side). Users call the
functions of `waverider`, which wrap these in typed result objects."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

__version__: str

_Path = Union[str, "PathLike[str]"]
_Progress = Optional[Callable[[float, float], Any]]

class WaveriderError(RuntimeError):
    """A computation on a valid request failed (no trim, no convergence, I/O)."""

class Vehicle:
    """A vehicle: the embedded default, a TOML file or a TOML text, validated."""
    def __init__(self) -> None: ...
    @staticmethod
    def from_file(path: _Path) -> "Vehicle": ...
    @staticmethod
    def from_toml(text: str, source_name: str = "<string>") -> "Vehicle": ...
    @staticmethod
    def default_toml() -> str: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...

class Gains:
    """A gains file: the law it selects, the paper's gains, the integral law's table."""
    def __init__(self) -> None: ...
    @staticmethod
    def from_file(path: _Path) -> "Gains": ...
    @staticmethod
    def from_toml(text: str, source_name: str = "<string>") -> "Gains": ...
    @staticmethod
    def default_toml() -> str: ...
    @property
    def law(self) -> str: ...
    def with_law(self, law: str) -> "Gains": ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...

def embedded_scenarios() -> List[Tuple[str, str]]: ...
def scenario(name_or_path: str, vehicle: Optional[Vehicle] = None) -> Dict[str, Any]: ...
def trim(
    altitude_m: float, mach: float, mass_kg: Optional[float] = None, model: str = "design",
    vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]: ...
def lever(
    mach: float, altitude_m: Optional[float] = None, mass_kg: Optional[float] = None,
    model: str = "design", vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]: ...
def linearize(
    altitude_m: float, mach: float, mass_kg: Optional[float] = None, model: str = "design",
    vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]: ...
def lqr_design(
    altitude_m: float, mach: float, mass_kg: Optional[float] = None,
    gains: Optional[Gains] = None, vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]: ...
def manifold(
    alpha_deg: List[float], mach_min: float = 4.0, mach_max: float = 8.0, points: int = 17,
    mass_kg: Optional[float] = None, vehicle: Optional[Vehicle] = None,
) -> List[Dict[str, Any]]: ...
def reference_altitude_m(mach: float, vehicle: Optional[Vehicle] = None) -> float: ...
def simulate(
    scenario: str, case: str = "nominal", *, plant: str = "truth", truth_aero: str = "tables",
    gains: Optional[Gains] = None, law: Optional[str] = None, dt_s: float = 0.01,
    lever: str = "reference", mass_refresh_s: float = 10.0, sample_s: Optional[float] = None,
    integrator: str = "rk4", tolerance: float = 1e-10, record: bool = True,
    out: Optional[str] = None, vehicle: Optional[Vehicle] = None, progress: _Progress = None,
    law_object: Optional[Any] = None,
) -> Tuple[Dict[str, Any], Dict[str, np.ndarray], List[str]]: ...
def verify_flight(
    scenario: str, case: str = "nominal", *, plant: str = "truth", truth_aero: str = "tables",
    gains: Optional[Gains] = None, law: Optional[str] = None, dt_s: float = 0.01,
    lever: str = "reference", mass_refresh_s: float = 10.0,
    relative_rate_per_s: Optional[float] = None, sample_s: Optional[float] = None,
    out: Optional[str] = None, vehicle: Optional[Vehicle] = None, progress: _Progress = None,
    law_object: Optional[Any] = None,
) -> Tuple[Dict[str, Any], Dict[str, np.ndarray], List[str]]: ...
def region_problem(
    altitude_m: float, mach: float, mass_kg: Optional[float] = None, case: str = "nominal",
    gains: Optional[Gains] = None, vehicle: Optional[Vehicle] = None,
) -> Dict[str, Any]: ...
def verify_region(
    problem: Dict[str, Any], out: Optional[str] = None, vehicle: Optional[Vehicle] = None,
    progress: _Progress = None,
) -> Tuple[Dict[str, Any], List[str]]: ...
def verify_certify(
    problem: Dict[str, Any], *, c1: Optional[float] = None, c2: Optional[float] = None,
    cross_time_s: Optional[float] = None, max_boxes: int = 1_000_000, max_depth: int = 60,
    max_seconds: Optional[float] = None, out: Optional[str] = None,
    vehicle: Optional[Vehicle] = None, progress: _Progress = None,
) -> Tuple[Dict[str, Any], List[str]]: ...
def check_certificate(
    path: _Path, vehicle: Optional[Vehicle] = None, progress: _Progress = None
) -> Dict[str, Any]: ...
def schedule_settings(vehicle: Optional[Vehicle] = None) -> Dict[str, Any]: ...
def schedule(
    settings: Dict[str, Any], out: Optional[str] = None, vehicle: Optional[Vehicle] = None,
    progress: _Progress = None,
) -> Tuple[Dict[str, Any], List[str]]: ...
def tune_settings(vehicle: Optional[Vehicle] = None) -> Dict[str, Any]: ...
def tune(
    settings: Dict[str, Any], *, gains: Optional[Gains] = None, targets: Optional[str] = None,
    write: Optional[str] = None, out: Optional[str] = None, vehicle: Optional[Vehicle] = None,
    progress: _Progress = None,
) -> Tuple[Dict[str, Any], Optional[str], List[str]]: ...
def montecarlo(
    scenario: str, runs: int, *, seed: int = 0, threads: Optional[int] = None,
    gains: Optional[Gains] = None, law: Optional[str] = None, campaign: Optional[str] = None,
    out: Optional[str] = None, resume: Optional[str] = None, shard: Optional[str] = None,
    force: bool = False, vehicle: Optional[Vehicle] = None, progress: _Progress = None,
) -> Tuple[Dict[str, Any], List[str]]: ...
def report(
    out: str, *, quick: bool = False, gains: Optional[Gains] = None, runs: Optional[int] = None,
    threads: Optional[int] = None, vehicle: Optional[Vehicle] = None, progress: _Progress = None,
) -> Dict[str, Any]: ...
