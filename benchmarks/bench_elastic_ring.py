"""The elastic ring's cost against the kinematic ring's, in one run.

Run: ``.venv/bin/python -m benchmarks elastic_ring``. Per call: one evaluation of the kinematic ERSFD
(pi and 2pi films: the baseline) beside one state-rate evaluation of the elastic ring
(:meth:`ersfd.elastic_ring.ElasticERSFD.rate`, massless ``n_per`` = 1, 2, 4 and with the mass at 4:
``2 n_boss n_per + 1`` Reynolds solves per film and one small linear solve), medians of repeated
timings and their ratios to the kinematic 2pi call. Per driven sample: a quarter turn of a centred
circular orbit (eps 0.5, 5000 rpm, 400 samples a turn) through :func:`ersfd.ring_dynamics.drive`
(the default ring, with its mass), the ring's SDIRK2 steps included.
Writes ``benchmarks/results/elastic_ring.json``.
"""

from __future__ import annotations

import json
import math
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from ersfd import ERSFD
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_dynamics import drive

from .bench_ersfd import STATE, median_time  # eps = 0.65, 3 bosses pushed


def _median(fn) -> float:
    return median_time(fn, repeats=7, inner=10)


def main() -> dict:
    """Run, print a table and write ``benchmarks/results/elastic_ring.json``."""
    rows = []
    kin = {f: ERSFD(film=f) for f in ("pi", "2pi")}
    for m in kin.values():
        m.evaluate(*STATE)
    base = _median(lambda: kin["2pi"].evaluate(*STATE))
    rows.append({"model": "kinematic 2pi", "per_call_s": base, "ratio_to_kinematic_2pi": 1.0})
    t_pi = _median(lambda: kin["pi"].evaluate(*STATE))
    rows.append({"model": "kinematic pi", "per_call_s": t_pi, "ratio_to_kinematic_2pi": t_pi / base})
    for n_per, inertia in ((1, False), (2, False), (4, False), (4, True)):
        m = ElasticERSFD(ring=ElasticRingParams(n_per=n_per, inertia=inertia))
        d = m.static_ring(*STATE[:2])
        m.rate(*STATE, d)
        t = _median(lambda m=m, d=d: m.rate(*STATE, d))
        rows.append(
            {
                "model": f"elastic n_per={n_per}{' mass' if inertia else ''}",
                "n_state": m.n_state,
                "per_call_s": t,
                "ratio_to_kinematic_2pi": t / base,
            }
        )
    print(f"{'model':23} {'per call [ms]':>14} {'x kinematic 2pi':>16}")
    for r in rows:
        print(f"{r['model']:23} {1e3 * r['per_call_s']:14.3f} {r['ratio_to_kinematic_2pi']:16.1f}")
    # driven orbit: cost per sample (ring steps and evaluations)
    omega = 5000 * 2 * math.pi / 60
    c1 = kin["2pi"].params.c1
    a = 0.5 * c1

    def orbit(t):
        return (
            a * math.cos(omega * t),
            a * math.sin(omega * t),
            -a * omega * math.sin(omega * t),
            a * omega * math.cos(omega * t),
        )

    period = 2 * math.pi / omega
    t = np.linspace(0.0, period / 4, 101)
    drives = []
    for n_per in (1, 4):
        m = ElasticERSFD(ring=ElasticRingParams(n_per=n_per))
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            drive(m, orbit, t)
            times.append((time.perf_counter() - t0) / (t.size - 1))
        per = statistics.median(times)
        drives.append(
            {
                "n_per": n_per,
                "per_sample_s": per,
                "samples_per_turn": 400,
                "ratio_to_kinematic_2pi_call": per / base,
            }
        )
        print(
            f"driven orbit n_per={n_per}: {1e3 * per:.2f} ms a sample ({per / base:.0f} kinematic 2pi calls)"
        )
    out = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "calls": rows,
        "driven": drives,
    }
    path = Path(__file__).parent / "results" / "elastic_ring.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
