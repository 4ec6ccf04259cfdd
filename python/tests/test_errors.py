"""Errors as the CLI reports them, Ctrl-C, python-control interop."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import waverider as wr


@pytest.mark.parametrize(
    "call,args",
    [
        (lambda: wr.trim(24_000, 50), ["trim", "--altitude", "24000", "--mach", "50"]),
        (lambda: wr.trim(float("nan"), 5), ["trim", "--altitude", "nan", "--mach", "5"]),
        (lambda: wr.trim(24_000, 5, mass_kg=-1), ["trim", "--altitude", "24000", "--mach", "5", "--mass", "-1"]),
        (lambda: wr.lever(12.0), ["lever", "--mach", "12"]),
        (lambda: wr.manifold([3.0], points=1), ["manifold", "--alpha-deg", "3", "--points", "1"]),
        (lambda: wr.simulate("no-such-scenario"), ["simulate", "--scenario", "no-such-scenario"]),
        (lambda: wr.simulate("altitude-step", "no-such-case"), ["simulate", "--scenario", "altitude-step", "--case", "no-such-case"]),
        (lambda: wr.simulate("altitude-step", dt_s=-0.01), ["simulate", "--scenario", "altitude-step", "--dt", "-0.01"]),
        (lambda: wr.simulate("altitude-step", integrator="dopri5", tolerance=1.0),
         ["simulate", "--scenario", "altitude-step", "--integrator", "dopri5", "--tolerance", "1"]),
        (lambda: wr.verify_flight("altitude-step", relative_rate_per_s=float("inf")),
         ["verify", "flight", "--scenario", "altitude-step", "--relative-rate", "inf"]),
        (lambda: wr.verify_flight("altitude-step", sample_s=0.001),
         ["verify", "flight", "--scenario", "altitude-step", "--sample", "0.001"]),
    ],
)
def test_bad_input_raises_value_error_with_the_cli_message(cli, call, args):
    code, message = cli.error(args)
    assert code == 2
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == message
    assert "NaN" not in message or "nan" in " ".join(args).lower()


def test_bad_files_raise_value_error_with_the_cli_message(cli, tmp_path):
    bad = tmp_path / "gains.toml"
    bad.write_text(wr.Gains.default_toml().replace("k_h = ", "k_h_typo = ", 1))
    code, message = cli.error(["gains", str(bad)])
    assert code == 2
    with pytest.raises(ValueError) as e:
        wr.Gains.from_file(bad)
    assert str(e.value) == message
    missing = tmp_path / "missing.toml"
    code, message = cli.error(["--vehicle", str(missing), "trim", "--altitude", "24000", "--mach", "5"])
    with pytest.raises(ValueError) as e:
        wr.Vehicle.from_file(missing)
    assert code == 2 and str(e.value) == message
    with pytest.raises(ValueError, match="model"):
        wr.trim(24_000, 5, model="exact")
    with pytest.raises(ValueError, match="law"):
        wr.Gains().with_law("pid")


def test_a_failed_computation_raises_waverider_error_with_the_cli_message(cli):
    code, message = cli.error(["trim", "--altitude", "28000", "--mach", "7", "--model", "truth"])
    assert code == 1
    with pytest.raises(wr.WaveriderError) as e:
        wr.trim(28_000, 7, model="truth")
    assert str(e.value) == message
    assert isinstance(e.value, RuntimeError) and not isinstance(e.value, ValueError)


def _interrupt_after(seconds: float) -> threading.Thread:
    def fire():
        time.sleep(seconds)
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Thread(target=fire, daemon=True)
    t.start()
    return t


def test_ctrl_c_stops_a_long_call_within_a_second_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    # 4000 s of cruise at a 1 ms step: about four seconds of work.
    _interrupt_after(0.5)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        wr.simulate("paper-cruise", dt_s=0.001, out=out)
    elapsed = time.perf_counter() - start
    assert elapsed < 0.5 + 1.0, f"stopped {elapsed - 0.5:.2f} s after Ctrl-C"
    assert not out.exists(), list(out.iterdir())
    # The interrupt was withdrawn: the next call runs.
    assert wr.simulate("altitude-step", record=False).completed


def test_an_exception_in_the_progress_callback_stops_the_call(tmp_path):
    def progress(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        wr.simulate("paper-cruise", dt_s=0.001, out=tmp_path / "run", progress=progress)
    assert not (tmp_path / "run").exists()
    assert wr.simulate("altitude-step", record=False).completed


def test_long_calls_release_the_gil():
    # A Python thread keeps counting while a flight runs on the Rust side.
    count = 0
    stop = threading.Event()

    def spin():
        nonlocal count
        while not stop.is_set():
            count += 1

    t = threading.Thread(target=spin)
    t.start()
    before = count
    wr.simulate("paper-cruise", record=False)
    stop.set()
    t.join()
    assert count - before > 1000


def test_to_control_has_the_workbench_poles():
    control = pytest.importorskip("control")
    lin = wr.linearize(24_000, 5.0)
    sys = lin.to_control()
    assert isinstance(sys, control.StateSpace)
    assert sys.nstates == 5 and sys.ninputs == 2 and sys.noutputs == len(lin.output_names)
    poles = np.sort_complex(sys.poles())
    ours = np.sort_complex(lin.eigenvalues)
    np.testing.assert_allclose(poles, ours, rtol=1e-12, atol=0)
    sp = lin.mode("short_period").eigenvalue
    short = complex(sp.re, sp.im)
    nearest = poles[np.argmin(np.abs(poles - short))]
    assert abs(nearest - short) <= 1e-12 * abs(short)
    # Its transmission zeros of δ → h are the workbench's.
    h = sys[sys.output_labels.index("h"), sys.input_labels.index("delta")]
    np.testing.assert_allclose(np.sort_complex(control.zeros(h)), np.sort_complex(lin.zeros_of("h")), rtol=1e-8)
