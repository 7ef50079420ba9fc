"""Measured: the elastic ring's force continuity through the damper FMU, driven by fmpy.

Run: ``.venv/bin/python -m benchmarks.elastic_ring_fmu_continuity [--orbit circle|line|both]``. The
built ``ErsfdDamper.fmu`` with every parameter at its default (the elastic ring, ``backend = "auto"``:
its exact model, ``film = "2pi"``), run by fmpy's ``simulate_fmu`` at 20 000 steps a turn (5000 rpm,
eps 0.5) with the orbit as its input signal (FMI 2.0 input timing: the inputs at each step's start).
The circle: from the centred ring at rest through half a turn, then the eighth of a turn measured;
the line through the centre: from its turning point (at rest) to 1/80 turn past the centre, the last
1/40 turn measured. Reported: the largest change of ``Fx, Fy`` between two steps over the largest
force, as ``benchmarks.elastic_ring_continuity`` does for the kernel, and the wall time.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from fmpy import simulate_fmu
from gearcosim.builtin import build_all

RPM, EPS, C1, PER_TURN = 5000.0, 0.5, 2e-4, 20000
PARAMS: dict[str, object] = {}  # the FMU's defaults: the elastic ring


def _signal(orbit, t: np.ndarray) -> np.ndarray:
    rows = [(tk, *orbit(tk)) for tk in t]
    return np.array(rows, dtype=[("time", float), ("x", float), ("y", float), ("vx", float), ("vy", float)])


def _run(fmu: str, orbit, t0: float, t1: float, measure_from: float, period: float) -> tuple[float, float]:
    h = period / PER_TURN
    n = round((t1 - t0) / h)
    t = t0 + h * np.arange(n + 1)
    res = simulate_fmu(
        fmu,
        start_time=t0,
        stop_time=t[-1],
        step_size=h,
        output_interval=h,
        input=_signal(orbit, t),
        output=["Fx", "Fy"],
        start_values=PARAMS,
    )
    F = np.c_[res["Fx"], res["Fy"]]
    fmax = float(np.max(np.hypot(F[:, 0], F[:, 1])))
    k = res["time"] >= measure_from - 0.5 * h
    dF = np.hypot(*np.diff(F[k], axis=0).T)
    return float(dF.max()) / fmax, fmax


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orbit", choices=("circle", "line", "both"), default="both")
    a = ap.parse_args(argv)
    fmu = str(build_all()["ErsfdDamper"])
    omega = RPM * 2 * math.pi / 60
    period = 2 * math.pi / omega
    amp = EPS * C1
    if a.orbit in ("circle", "both"):

        def circle(t):
            c, s = math.cos(omega * t), math.sin(omega * t)
            return amp * c, amp * s, -amp * omega * s, amp * omega * c

        w0 = time.perf_counter()
        r, fmax = _run(fmu, circle, 0.0, period / 2 + period / 8, period / 2, period)
        wall = time.perf_counter() - w0
        print(f"circle: largest change {100 * r:.3f} % of the largest force ({fmax:.2f} N) [{wall:.0f} s]")
    if a.orbit in ("line", "both"):

        def line(t):
            return amp * math.sin(omega * t), 0.0, amp * omega * math.cos(omega * t), 0.0

        w0 = time.perf_counter()
        r, fmax = _run(fmu, line, -period / 4, period / 80, -period / 80, period)
        wall = time.perf_counter() - w0
        print(f"line  : largest change {100 * r:.3f} % of the largest force ({fmax:.2f} N) [{wall:.0f} s]")


if __name__ == "__main__":
    main()
