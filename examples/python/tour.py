"""The README's tour from Python: trim, linearise into python-control, fly the altitude step
under the three model-error cases (the paper's law and the integral law), check a region,
tune on a few iterations. Figures go to OUT (default out/python-tour).

    python examples/python/tour.py [OUT]

Needs the package (pip install ./python), python-control, SciPy and matplotlib.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only
import control  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import waverider as wr  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/python-tour")
out.mkdir(parents=True, exist_ok=True)

# 1. Trim and linearise at 24 km, Mach 5 (design model).
t = wr.trim(24_000, 5.0)
print(f"trim at 24 km, Mach 5: alpha {t.alpha_deg:.4f} deg, eta {t.eta:.5f}, "
      f"delta {t.delta_deg:.4f} deg, L/D {t.lift_to_drag:.3f}")
lin = wr.linearize(24_000, 5.0)
sp = lin.mode("short_period")
print(f"short period: {sp.eigenvalue.re:.4f} ± {sp.eigenvalue.im:.4f}i 1/s, "
      f"damping {sp.damping_ratio:.4f}, period {sp.period_s:.3f} s")
print(f"zeros of delta -> h: {np.round(lin.zeros_of('h'), 4)} (non-minimum phase: "
      f"{not lin.zeros[0].minimum_phase})")

# 2. Into python-control: the pitch-rate response to an elevator step (the short period).
plant = lin.to_control()  # control.StateSpace, states h V gamma theta q, inputs eta delta
print(f"python-control poles: {np.round(np.sort_complex(plant.poles()), 4)}")
# delta -> q (rad/s per rad, i.e. deg/s per deg), the throttle held.
q_delta = control.ss(plant.A, plant.B[:, [1]], np.eye(5)[[4]], np.zeros((1, 1)))
resp = control.step_response(q_delta, T=np.linspace(0, 8, 801))
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(resp.time, resp.outputs.squeeze())
ax.set(xlabel="t [s]", ylabel="q [deg/s] per deg of elevator",
       title="Pitch rate after a 1° elevator step (24 km, Mach 5, design model)")
ax.grid(True, alpha=0.3)
fig.tight_layout()
fig.savefig(out / "short_period_step.png", dpi=120)
plt.close(fig)

# 3. The altitude step under the three model-error cases, paper's law against integral law.
cases = ["nominal", "paper-low-torque", "paper-high-torque"]
fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
for case, colour in zip(cases, ["C0", "C1", "C3"]):
    for law, style in (("paper", "-"), ("integral", "--")):
        sim = wr.simulate("altitude-step", case, law=law, sample_s=0.5)
        tr = sim.trajectory
        end = sim.summary.segments[-1]
        print(f"altitude step, {case:18s} {law:8s}: altitude error at the end "
              f"{end.final_altitude_error_m:+9.1f} m, Mach error {end.final_mach_error:+.4f}")
        axes[0].plot(tr["t_s"], tr["altitude_m"] / 1e3, style, color=colour, label=f"{case}, {law}")
        axes[1].plot(tr["t_s"], tr["mach"], style, color=colour)
axes[0].plot(tr["t_s"], tr["reference_altitude_m"] / 1e3, ":", color="k", label="reference")
axes[1].plot(tr["t_s"], tr["reference_mach"], ":", color="k")
axes[0].set(ylabel="altitude [km]", title="Altitude step 24 km, Mach 5 → 26 km, Mach 6 (truth plant)")
axes[1].set(xlabel="t [s]", ylabel="Mach")
axes[0].legend(fontsize=7, ncol=2)
for a in axes:
    a.grid(True, alpha=0.3)
fig.tight_layout()
fig.savefig(out / "altitude_step_cases.png", dpi=120)
plt.close(fig)

# 4. The Lyapunov decrease over a region around the reference (sampling evidence).
region = wr.verify_region(24_000, 5.0, samples=1024)
print(f"region at 24 km, Mach 5: {region.outcome} ({region.violations} of {region.samples} "
      f"samples, {region.refined} refined; worst cause {region.worst.cause}), "
      f"level set c = {region.level_set_c:.4g}")

# 5. A small tuning (two SCP iterations), then the tuned gains in flight.
tuning = wr.tune(max_iterations=2, progress=lambda it, n: print(f"  tuning iteration {it:.0f}/{n:.0f}"))
print(f"tuning: {tuning.status.kind} after {tuning.iterations} iterations")
if tuning.tuned_gains is not None:
    sim = wr.simulate("altitude-step", "paper-high-torque", gains=tuning.tuned_gains, record=False)
    print(f"  with the tuned gains, paper-high-torque: final altitude error "
          f"{sim.summary.segments[-1].final_altitude_error_m:+.1f} m")
print(f"figures in {out}/")
