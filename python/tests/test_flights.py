"""Flights from Python against the CLI: the summary, the trajectory, the Lyapunov check."""

from __future__ import annotations

import numpy as np
import pytest

import waverider as wr
from conftest import assert_same, read_csv_columns

CASES = ["nominal", "paper-low-torque", "paper-high-torque"]


@pytest.mark.parametrize("case", CASES)
def test_simulate_is_the_cli_simulate(cli, tmp_path, case):
    out = tmp_path / "cli"
    want = cli.json(
        ["simulate", "--scenario", "altitude-step", "--case", case, "--sample", "0.5", "--out", str(out)]
    )
    sim = wr.simulate("altitude-step", case, sample_s=0.5)
    assert sim.completed and sim.files == []
    assert assert_same(sim.to_dict(), want, ignore=("files",)) > 30
    # The trajectory, column by column, against the CLI's trajectory.csv.
    csv = read_csv_columns(out / "trajectory.csv")
    assert list(sim.trajectory) == list(csv)
    for name, column in csv.items():
        got = sim.trajectory[name]
        assert got.dtype == np.float64 and got.ndim == 1
        np.testing.assert_allclose(got, column, rtol=1e-12, atol=0, err_msg=name)
    # The tracking error the summary reports is the trajectory's last sample.
    last = sim.summary.segments[-1]
    h_err = sim.trajectory["altitude_m"][-1] - sim.trajectory["reference_altitude_m"][-1]
    assert h_err == pytest.approx(last.final_altitude_error_m, rel=1e-12)


def test_the_integral_law_records_its_estimates(cli, tmp_path):
    out = tmp_path / "cli"
    want = cli.json(
        ["simulate", "--scenario", "altitude-step", "--case", "paper-high-torque", "--law", "integral",
         "--sample", "1", "--out", str(out)]
    )
    sim = wr.simulate("altitude-step", "paper-high-torque", law="integral", sample_s=1.0)
    assert assert_same(sim.to_dict(), want, ignore=("files",)) > 30
    csv = read_csv_columns(out / "trajectory.csv")
    assert {"b_hat_deg", "d_hat_mps2", "r_hat_deg_s2", "governed_altitude_m"} <= set(sim.trajectory)
    for name, column in csv.items():
        np.testing.assert_allclose(sim.trajectory[name], column, rtol=1e-12, atol=0, err_msg=name)
    # The climb governor (I10): after the step to 26 km at 10 s, the law steers to the
    # altitude it was at (about 24 km) while it gains the energy, then to the reference.
    t = np.asarray(sim.trajectory["t_s"])
    h_g = np.asarray(sim.trajectory["governed_altitude_m"])
    h_ref = np.asarray(sim.trajectory["reference_altitude_m"])
    deferred = (t > 20) & (t < 150)
    assert np.all(h_g[deferred] < 24_500) and np.all(h_ref[deferred] == 26_000)
    assert h_g[-1] == h_ref[-1] == 26_000
    # The same law chosen through the gains file.
    again = wr.simulate("altitude-step", "paper-high-torque", gains=wr.Gains().with_law("integral"), sample_s=1.0)
    assert again.to_dict() == sim.to_dict()


def test_the_lqr_is_the_clis_and_its_gain_is_python_controls(cli, tmp_path):
    """The third law (waverider-lqr) from Python: its flight is the CLI's to 1e-12, its
    weights come from a gains file's [lqr] table, and its gain and Riccati solution are
    python-control's ``lqr`` of the same augmented linearisation and weights (an
    independent Riccati solver)."""
    control = pytest.importorskip("control")
    gains_file = tmp_path / "lqr.toml"
    gains_file.write_text('law = "lqr"\n[lqr]\naltitude_m = 8.0\n')
    want = cli.json(["simulate", "--scenario", "unhealthy-launch", "--gains", str(gains_file)])
    gains = wr.Gains.from_file(str(gains_file))
    assert gains.law == "lqr"
    sim = wr.simulate("unhealthy-launch", gains=gains, record=False)
    assert sim.completed and sim.summary.law == "lqr"
    assert assert_same(sim.to_dict(), want, ignore=("files",)) > 30
    for mach, altitude_m in [(4.0, 22_000.0), (5.0, 24_000.0), (7.0, 28_000.0)]:
        d = wr.lqr_design(altitude_m, mach, gains=gains)
        k, s, e = control.lqr(d["a"], d["b"], d["q"], d["r"])
        np.testing.assert_allclose(d["k"], k, rtol=1e-7, atol=1e-12 * np.abs(k).max())
        np.testing.assert_allclose(d["p"], s, rtol=1e-7, atol=1e-12 * np.abs(s).max())
        np.testing.assert_allclose(
            np.sort_complex(d["closed_loop_eigenvalues"]), np.sort_complex(e), rtol=1e-7
        )
        assert d["relative_residual"] < 1e-12
    # A mistyped weight is refused by name.
    with pytest.raises(ValueError, match="altitud_m"):
        wr.Gains.from_toml('law = "lqr"\n[lqr]\naltitud_m = 1.0\n')


def test_files_written_under_out_are_the_clis(cli, tmp_path):
    sim = wr.simulate("altitude-step", out=tmp_path / "py")
    names = sorted(p.split("/")[-1] for p in sim.files)
    assert "trajectory.csv" in names and "summary.json" in names
    assert any(n.endswith(".png") for n in names) and any(n.endswith(".svg") for n in names)
    cli.json(["simulate", "--scenario", "altitude-step", "--out", str(tmp_path / "cli")])
    assert (tmp_path / "py" / "trajectory.csv").read_text() == (tmp_path / "cli" / "trajectory.csv").read_text()
    assert (tmp_path / "py" / "summary.json").read_text() == (tmp_path / "cli" / "summary.json").read_text()


def test_record_false_keeps_only_the_summary():
    sim = wr.simulate("altitude-step", record=False)
    assert sim.trajectory == {} and sim.completed


@pytest.mark.parametrize("case", ["nominal", "paper-high-torque"])
def test_verify_flight_is_the_cli_verify_flight(cli, tmp_path, case):
    out = tmp_path / "cli"
    want = cli.json(["verify", "flight", "--scenario", "altitude-step", "--case", case, "--sample", "0.1",
                     "--out", str(out)])
    v = wr.verify_flight("altitude-step", case, sample_s=0.1)
    assert assert_same(v.to_dict(), want, ignore=("files",)) > 30
    csv = read_csv_columns(out / "lyapunov_terms.csv")
    assert list(v.samples) == list(csv)
    for name, column in csv.items():
        np.testing.assert_allclose(v.samples[name], column, rtol=1e-12, atol=0, err_msg=name)
    # The decomposition closes along the recorded instants: Ẇ₂ along (15) minus the terms.
    assert np.max(np.abs(v.samples["residual_w2"])) <= 1e-9 * np.max(np.abs(v.samples["w2_dot_feedback_form"]))


def test_verify_flight_of_the_lqr_is_the_clis(cli, tmp_path):
    """A law without the paper's structure (``law="lqr"``): its own W = e'Pe with its exact
    rate along the flight, the CLI's to 1e-12; the rate integrates to the change of W."""
    out = tmp_path / "cli"
    want = cli.json(["verify", "flight", "--scenario", "altitude-step", "--law", "lqr", "--sample", "0.1",
                     "--out", str(out)])
    v = wr.verify_flight("altitude-step", law="lqr", sample_s=0.1)
    assert assert_same(v.to_dict(), want, ignore=("files",)) > 10
    csv = read_csv_columns(out / "lyapunov_rate.csv")
    assert list(v.samples) == list(csv)
    for name, column in csv.items():
        np.testing.assert_allclose(v.samples[name], column, rtol=1e-12, atol=0, err_msg=name)
    # After the reference switch (10 s) W is one function: its recorded change over the last
    # 300 s is the trapezoid of the recorded exact rate (0.1 s apart: second order).
    t, w, wd = (np.asarray(v.samples[k]) for k in ("t_s", "w", "w_dot"))
    late = t >= 100.0
    integral = np.trapezoid(wd[late], t[late]) if hasattr(np, "trapezoid") else np.trapz(wd[late], t[late])
    change = w[late][-1] - w[late][0]
    assert abs(integral - change) <= 2e-2 * abs(change), (integral, change)


def test_progress_is_reported_in_simulated_seconds():
    calls = []
    wr.simulate("altitude-step", record=False, progress=lambda done, total: calls.append((done, total)))
    assert calls, "no progress reported"
    assert all(total == 400.0 for _, total in calls)
    assert calls[-1][0] == 400.0
    assert all(a <= b for (a, _), (b, _) in zip(calls, calls[1:]))


def test_the_trajectory_is_a_table_for_pandas():
    pd = pytest.importorskip("pandas")
    sim = wr.simulate("altitude-step", sample_s=1.0)
    df = pd.DataFrame(sim.trajectory)
    assert list(df.columns) == list(sim.trajectory) and len(df) == 401
    assert df["t_s"].iloc[-1] == 400.0


class PythonLqr:
    """The built-in LQR (``lqr/src/lib.rs``) written again in Python, as a user would: the
    design model's linearisation at each reference and mass (``wr.linearize``), the
    augmented system with integrators on h and V, Bryson's weights, the Riccati equation by
    SciPy, the errors clipped, the integrators held while an input saturates or an error is
    clipped, W = eᵀPe."""

    W = dict(altitude_m=10.0, speed_mps=2.0, gamma_deg=0.5, theta_deg=2.0, q_deg_s=2.0,
             altitude_integral_m_s=100.0, speed_integral_m=20.0, eta=0.1, delta_deg=2.0,
             altitude_clip_m=100.0, speed_clip_mps=10.0)

    def __init__(self):
        self.sound = wr.Vehicle().to_dict()["environment"]["speed_of_sound_mps"]
        w = self.W
        e_max = [w["altitude_m"], w["speed_mps"], np.radians(w["gamma_deg"]), np.radians(w["theta_deg"]),
                 np.radians(w["q_deg_s"]), w["altitude_integral_m_s"], w["speed_integral_m"]]
        u_max = [w["eta"], np.radians(w["delta_deg"])]
        self.q = np.diag([1.0 / (m * m) for m in e_max])
        self.r = np.diag([1.0 / (m * m) for m in u_max])
        self.mass = None
        self.ref = None
        self.z = np.zeros(2)
        self.controls = 0

    def set_mass(self, mass_kg):
        self.mass = mass_kg
        if self.ref is not None:
            self._design()

    def set_reference(self, altitude_m, speed_mps):
        self.ref = (altitude_m, speed_mps)
        self._design()
        self.z[:] = 0.0

    def _design(self):
        from scipy.linalg import solve_continuous_are
        h, v = self.ref
        lin = wr.linearize(h, v / self.sound, mass_kg=self.mass)
        t = lin.to_dict()["trim"]
        self.trim = np.array([t["altitude_m"], t["speed_mps"], t["alpha_rad"]])
        self.u0 = np.array([t["eta"], t["delta_rad"]])
        a = np.zeros((7, 7))
        a[:5, :5] = lin.A
        a[5, 0] = a[6, 1] = 1.0
        b = np.zeros((7, 2))
        b[:5, :] = lin.B
        self.p = solve_continuous_are(a, b, self.q, self.r)
        self.k = np.linalg.solve(self.r, b.T @ self.p)

    def _errors(self, x):
        e = np.array([x[0] - self.trim[0], x[1] - self.trim[1], x[2], x[3] - self.trim[2], x[4],
                      self.z[0], self.z[1]])
        c = e.copy()
        c[0] = np.clip(e[0], -self.W["altitude_clip_m"], self.W["altitude_clip_m"])
        c[1] = np.clip(e[1], -self.W["speed_clip_mps"], self.W["speed_clip_mps"])
        return e, c, bool(c[0] != e[0] or c[1] != e[1])

    def control(self, x, u_held):
        self.controls += 1
        _, c, _ = self._errors(x)
        du = self.k @ c
        return float(self.u0[0] - du[0]), float(self.u0[1] - du[1])

    def lyapunov(self, x):
        e, _, _ = self._errors(x)
        return float(e @ self.p @ e)

    def lyapunov_rate(self, x, xdot, saturated):
        """Ẇ = 2 ėᵀPe with ė = (ẋ, ż), ż = (h − h₀, V − V₀) while the integrators run."""
        e, _, clipped = self._errors(x)
        running = not (saturated or clipped)
        edot = np.concatenate([xdot, e[:2] if running else np.zeros(2)])
        return float(2.0 * edot @ self.p @ e)

    def advance(self, x, saturated, dt_s):
        _, _, clipped = self._errors(x)
        if not (saturated or clipped):
            self.z[0] += dt_s * (x[0] - self.trim[0])
            self.z[1] += dt_s * (x[1] - self.trim[1])


def test_a_python_reimplementation_of_the_lqr_flies_the_built_in_lqrs_flight():
    """A law written in Python (``simulate(law=obj)``): the LQR re-implemented above flies
    the altitude step (400 s, a reference switch, 40 fuel-gauge refreshes, saturated
    throttle) as the built-in LQR does, to 1e-9 of each column's scale (its Riccati solver
    is SciPy's, not the library's: the gains agree to about 1e-12); its W is recorded, its
    name is "python", and a law without ``control`` or a raising one is refused."""
    pytest.importorskip("scipy")
    law = PythonLqr()
    mine = wr.simulate("altitude-step", law=law, sample_s=1.0)
    built_in = wr.simulate("altitude-step", law="lqr", sample_s=1.0)
    assert mine.completed and mine.summary.law == "python"
    assert law.controls == 40_001
    for column in ("altitude_m", "speed_mps", "mach", "alpha_deg", "q_deg_s", "eta", "delta_deg", "w2"):
        a, b = mine.trajectory[column], built_in.trajectory[column]
        scale = max(np.max(np.abs(b)), 1e-3)
        assert np.max(np.abs(a - b)) <= 1e-9 * scale, column
    assert mine.summary.saturation_fractions.eta > 0.1

    class NoControl:
        pass

    with pytest.raises(ValueError, match="control"):
        wr.simulate("altitude-step", law=NoControl())

    class Raising(PythonLqr):
        def control(self, x, u_held):
            if x[0] > 24_500.0:
                raise RuntimeError("the law gave up at 24.5 km")
            return super().control(x, u_held)

    with pytest.raises(RuntimeError, match="gave up"):
        wr.simulate("altitude-step", law=Raising())
    with pytest.raises(TypeError, match="simulate and verify_flight only"):
        wr.montecarlo("altitude-step", 4, law=PythonLqr())


def test_verify_flight_checks_a_python_laws_own_rate_as_the_built_in_lqrs():
    """``verify_flight(law=obj)`` with the object's ``lyapunov_rate``: the same check of W
    along the altitude step as the built-in LQR's (its rate by a dual number), to 1e-9;
    a Python law without ``lyapunov_rate`` is refused by name."""
    pytest.importorskip("scipy")
    mine = wr.verify_flight("altitude-step", law=PythonLqr(), sample_s=1.0)
    built_in = wr.verify_flight("altitude-step", law="lqr", sample_s=1.0)
    assert mine.result.law == "python"
    assert mine.result.fraction_of_time_increasing == pytest.approx(built_in.result.fraction_of_time_increasing, abs=1e-9)
    assert len(mine.result.increase_intervals) == len(built_in.result.increase_intervals)
    assert mine.result.max_ad_fd_rel_error == pytest.approx(built_in.result.max_ad_fd_rel_error, rel=1e-6)
    for column in ("w", "w_dot"):
        a, b = mine.samples[column], built_in.samples[column]
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), column

    with pytest.raises(ValueError, match="lyapunov_rate"):
        wr.verify_flight("altitude-step", law=_NoRate())


class _NoRate:
    """A Python law with W but without its rate."""

    def __init__(self):
        self.inner = PythonLqr()

    def set_mass(self, m):
        self.inner.set_mass(m)

    def set_reference(self, h, v):
        self.inner.set_reference(h, v)

    def control(self, x, u):
        return self.inner.control(x, u)

    def lyapunov(self, x):
        return self.inner.lyapunov(x)
