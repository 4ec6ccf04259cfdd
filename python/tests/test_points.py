"""Trim, lever, linearisation, manifold, files: the Python results against the CLI's
`--json` output for the same request (the CLI is the independent reference: another
process, its own argument parsing and serialisation)."""

from __future__ import annotations

import numpy as np
import pytest

import waverider as wr
from conftest import assert_same, close

POINTS = [(24_000.0, 5.0, None, "design"), (20_000.0, 4.0, 4500.0, "truth"), (26_000.0, 6.0, None, "design")]


def point_args(h, m, mass, model):
    args = ["--altitude", repr(h), "--mach", repr(m), "--model", model]
    if mass is not None:
        args += ["--mass", repr(mass)]
    return args


@pytest.mark.parametrize("h,m,mass,model", POINTS)
def test_trim_is_the_cli_trim(cli, h, m, mass, model):
    want = cli.json(["trim", *point_args(h, m, mass, model)])
    t = wr.trim(h, m, mass_kg=mass, model=model)
    got = {
        "model": t.model,
        "altitude_m": t.altitude_m,
        "mach": t.mach,
        "speed_mps": t.speed_mps,
        "mass_kg": t.mass_kg,
        "alpha_deg": t.alpha_deg,
        "theta_deg": t.theta_deg,
        "gamma_deg": 0.0,
        "delta_deg": t.delta_deg,
        "eta": t.eta,
        "lift_to_drag": t.lift_to_drag,
        "lift_n": t.lift_n,
        "drag_n": t.drag_n,
        "thrust_n": t.thrust_n,
        "dynamic_pressure_pa": t.dynamic_pressure_pa,
        "residual_norm": t.residual_norm,
        "iterations": t.iterations,
    }
    assert assert_same(got, want) >= 14
    # The trim is an equilibrium: the lift balances weight (γ = 0, thrust along V).
    assert t.residual_norm < 1e-9
    assert t.to_dict()["alpha_rad"] == pytest.approx(np.radians(want["alpha_deg"]), rel=1e-14)


@pytest.mark.parametrize("h,m,mass,model", POINTS)
def test_linearize_is_the_cli_linearize(cli, h, m, mass, model):
    want = cli.json(["linearize", *point_args(h, m, mass, model)])
    lin = wr.linearize(h, m, mass_kg=mass, model=model)
    got = lin.to_dict()
    # The CLI adds the trim's altitude, speed and mass at the top level (from `trim`).
    for k in ("altitude_m", "speed_mps", "mass_kg"):
        got[k] = got["trim"][k]
    assert assert_same(got, want) > 50
    assert lin.A.shape == (5, 5) and lin.B.shape == (5, 2)
    assert lin.C.shape == (len(want["output_names"]), 5)
    np.testing.assert_array_equal(lin.A, np.array(want["a"]))
    ev = np.array([complex(e["re"], e["im"]) for e in want["eigenvalues"]])
    np.testing.assert_array_equal(lin.eigenvalues, ev)


def test_lever_is_the_cli_lever(cli):
    for args, kwargs in [
        (["--mach", "5"], {}),
        (["--mach", "6.5", "--altitude", "27000", "--model", "truth"], {"altitude_m": 27000.0, "model": "truth"}),
    ]:
        want = cli.json(["lever", *args])
        mach = float(args[1])
        lv = wr.lever(mach, **kwargs)
        p = lv.point
        got = {
            "model": lv.model,
            "altitude_m": p.altitude_m,
            "altitude_source": lv.altitude_source,
            "mach": lv.mach,
            "speed_mps": p.speed_mps,
            "mass_kg": p.mass_kg,
            "alpha_deg": float(np.degrees(p.alpha_rad)),
            "delta_deg": float(np.degrees(p.delta_rad)),
            "eta": p.eta,
            "trim_feasible": lv.trim_feasible,
            "violations": lv.to_dict()["violations"],
            **lv.to_dict()["lever"],
        }
        assert assert_same(got, want) >= 10
        assert abs(lv.lever.dgamma_d_dot_ddelta) < 1e-9 * abs(lv.lever.dgamma_dot_ddelta)
    assert wr.reference_altitude_m(5.0) == cli.json(["lever", "--mach", "5"])["altitude_m"]


def test_manifold_is_the_cli_manifold(cli):
    want = cli.json(["manifold", "--alpha-deg", "3,5", "--points", "9"])
    curves = wr.manifold([3.0, 5.0], points=9)
    assert assert_same([c.to_dict() for c in curves], want["curves"]) > 100
    # A single angle may be given as a number.
    assert wr.manifold(3.0, points=9)[0].to_dict() == curves[0].to_dict()


def test_files_are_the_cli_files(cli, tmp_path):
    want = cli.json(["gains"])
    assert assert_same(wr.Gains().to_dict(), want) > 10
    assert wr.Gains().law == "paper" and wr.Gains().with_law("integral").law == "integral"
    # The default vehicle written out and read back is the same vehicle: the same trim.
    path = tmp_path / "vehicle.toml"
    path.write_text(wr.Vehicle().to_toml())
    v = wr.Vehicle.from_file(path)
    assert v.to_dict() == wr.Vehicle().to_dict()
    assert wr.trim(24_000, 5, vehicle=v).to_dict() == wr.trim(24_000, 5).to_dict()
    # A heavier vehicle of one's own changes the trim as the CLI's --vehicle does.
    text = wr.Vehicle.default_toml().replace("initial_kg = 5000.0", "initial_kg = 5200.0")
    assert text != wr.Vehicle.default_toml()
    path.write_text(text)
    heavy = wr.Vehicle.from_toml(text)
    want = cli.json(["--vehicle", str(path), "trim", "--altitude", "24000", "--mach", "5"])
    t = wr.trim(24_000, 5, vehicle=heavy)
    assert t.mass_kg == 5200.0 and close(t.alpha_deg, want["alpha_deg"])
    want = cli.json(["scenario", "altitude-step"])
    assert assert_same([wr.scenario("altitude-step").to_dict()], want) > 5
    assert set(wr.embedded_scenarios()) == {"paper-cruise", "altitude-step", "unhealthy-launch"}


def test_results_copy_and_pickle():
    import copy
    import pickle

    t = wr.trim(24_000, 5.0)
    for again in (copy.copy(t), copy.deepcopy(t), pickle.loads(pickle.dumps(t))):
        assert type(again) is wr.Trim and again == t and again.alpha_deg == t.alpha_deg
    lin = wr.linearize(24_000, 5.0)
    assert pickle.loads(pickle.dumps(lin)).mode("short_period") == lin.mode("short_period")
    with pytest.raises(AttributeError, match="no field 'alpha'"):
        t.alpha
