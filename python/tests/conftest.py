"""Fixtures: the `waverider` command line (the independent reference of every number the
Python package returns) and a comparison of nested results to 1e-12 relative."""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path
from typing import Any, List, Sequence

import pytest

REPO = Path(__file__).resolve().parents[2]

# Relative agreement asked of every number (the issue: 1e-12). Both sides run the same Rust
# functions, so most agree to the bit; the bound leaves room for nothing else.
RTOL = 1e-12


def cli_path() -> Path:
    """The CLI binary: $WAVERIDER_CLI, else the workspace's release build."""
    env = os.environ.get("WAVERIDER_CLI")
    return Path(env) if env else REPO / "target" / "release" / "waverider"


@pytest.fixture(scope="session")
def cli_bin() -> Path:
    path = cli_path()
    if not path.exists():
        message = (
            f"the waverider CLI is not built at {path} (cargo build --release, "
            "or set WAVERIDER_CLI): the comparisons need it"
        )
        if os.environ.get("WAVERIDER_REQUIRE_CLI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


class Cli:
    def __init__(self, path: Path):
        self.path = path

    def run(self, args: Sequence[str], check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run(
            [str(self.path), *args], capture_output=True, text=True, timeout=600
        )
        if check and p.returncode != 0:
            raise AssertionError(
                f"waverider {' '.join(args)} exited {p.returncode}: {p.stderr.strip()}"
            )
        return p

    def json(self, args: Sequence[str], ok_codes: Sequence[int] = (0,)) -> Any:
        p = self.run([*args, "--json"], check=False)
        assert p.returncode in ok_codes, (
            f"waverider {' '.join(args)} --json exited {p.returncode}: {p.stderr.strip()}"
        )
        return json.loads(p.stdout)

    def error(self, args: Sequence[str]) -> tuple[int, str]:
        """(exit code, the message after `error: `) of a command that must fail."""
        p = self.run(args, check=False)
        assert p.returncode in (1, 2), (p.returncode, p.stderr)
        lines = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
        assert len(lines) == 1, p.stderr
        return p.returncode, lines[0][len("error: ") :]


@pytest.fixture(scope="session")
def cli(cli_bin: Path) -> Cli:
    return Cli(cli_bin)


def _is_missing(x: Any) -> bool:
    # serde_json writes a non-finite number as null; pythonize hands Python the float.
    return x is None or (isinstance(x, float) and not math.isfinite(x))


def assert_same(got: Any, want: Any, path: str = "", ignore: Sequence[str] = ()) -> int:
    """Asserts that `got` (from Python) equals `want` (the CLI's JSON): the same keys, the
    same lengths, strings and booleans equal, numbers within RTOL. Returns how many numbers
    were compared (a test that compared none proves nothing)."""
    if isinstance(want, dict):
        assert isinstance(got, dict), f"{path}: {type(got).__name__}, want a dict"
        keys = set(want) - set(ignore)
        assert set(got) - set(ignore) == keys, (
            f"{path}: keys differ: only in Python {sorted(set(got) - keys - set(ignore))}, "
            f"only in the CLI {sorted(keys - set(got))}"
        )
        return sum(assert_same(got[k], want[k], f"{path}.{k}", ignore) for k in keys)
    if isinstance(want, list):
        got = list(got)
        assert len(got) == len(want), f"{path}: {len(got)} items, want {len(want)}"
        return sum(assert_same(g, w, f"{path}[{i}]", ignore) for i, (g, w) in enumerate(zip(got, want)))
    if _is_missing(want):
        assert _is_missing(got), f"{path}: {got!r}, want a non-finite number (null)"
        return 0
    if isinstance(want, bool) or isinstance(want, str):
        assert got == want, f"{path}: {got!r}, want {want!r}"
        return 0
    if isinstance(want, (int, float)):
        assert isinstance(got, (int, float)) and not isinstance(got, bool), f"{path}: {got!r}"
        assert close(float(got), float(want)), f"{path}: {got!r}, want {want!r}"
        return 1
    raise AssertionError(f"{path}: unexpected {want!r}")


def close(a: float, b: float, rtol: float = RTOL) -> bool:
    if a == b:
        return True
    return abs(a - b) <= rtol * max(abs(a), abs(b))


def read_csv_columns(path: Path) -> dict[str, List[float]]:
    """A CSV written by the CLI, by column (numbers parsed as Python floats)."""
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [float(r[i]) for r in body] for i, name in enumerate(header)}
