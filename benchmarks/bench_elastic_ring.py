"""The elastic ring's cost against the kinematic ring's, in one run.

Run: ``.venv/bin/python -m benchmarks elastic_ring``. Per call: one evaluation of the kinematic ERSFD
(pi and 2pi films: the baseline) beside one state-rate evaluation of the elastic ring
(:meth:`ersfd.elastic_ring.ElasticERSFD.rate`, massless ``n_per`` = 1, 2, 4 and with the mass at 4:
``2 n_boss n_per + 1`` Reynolds solves per film and one small linear solve), medians of repeated
timings and their ratios to the kinematic 2pi call. Per driven sample: a quarter turn of a centred
circular orbit (eps 0.5, 5000 rpm, 400 samples a turn) through :func:`ersfd.ring_dynamics.drive`
(the default ring, with its mass), the ring's SDIRK2 steps included.
In the compiled path (calls from a numba loop, no Python in between): the elastic ring's
:func:`ersfd.ring_nb.ring_rate_nb` (the ring with its mass, one film solve per film) beside the kinematic
ring's surrogate (:func:`ersfd.surrogate_nb.eval_forces_nb`, the study's damper) and the Python
evaluations above: what a native step costs per damper evaluation. Per mesh period of the coupled
native run: the series quickstart with the kinematic ring's surrogate (``quickstart_series_kinematic.toml``)
beside the elastic ring's compiled loop (``quickstart_series.toml``; both at 64 steps a mesh
period, the elastic one with its ring sub-steps).
Writes ``benchmarks/results/elastic_ring.json``.
"""

from __future__ import annotations

import json
import math
import platform
import statistics
import time
from pathlib import Path

import numba
import numpy as np
from ersfd import ERSFD
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_dynamics import drive
from ersfd.ring_nb import ring_rate_nb
from ersfd.surrogate import shipped
from ersfd.surrogate_nb import eval_forces_nb

from .bench_ersfd import STATE, median_time  # eps = 0.65, 3 bosses pushed


def _median(fn) -> float:
    return median_time(fn, repeats=7, inner=10)


@numba.njit(cache=False)
def _ring_loop(n, x, y, vx, vy, z, data, out):  # pragma: no cover - compiled
    acc = 0.0
    for i in range(n):
        fx, _ = ring_rate_nb(x, y, vx + 1e-9 * i, vy, z, data, out)
        acc += fx
    return acc


@numba.njit(cache=False)
def _surrogate_loop(n, x, y, vx, vy, data):  # pragma: no cover - compiled
    acc = 0.0
    for i in range(n):
        fx, _ = eval_forces_nb(x, y, vx + 1e-9 * i, vy, data)
        acc += fx
    return acc


def _compiled_rows(base: float, t_full: float) -> list[dict]:
    """Per evaluation inside a compiled loop: the elastic ring's rate, the kinematic surrogate;
    ``t_full`` the linearised rate of the same ring (the row ``elastic n_per=4 mass``)."""
    el = ElasticERSFD()
    z = el.static_ring(*STATE[:2])
    out = np.empty(el.n_state)
    data = el.packed()
    _ring_loop(2, *STATE, z, data, out)
    n = 200
    t_ring = _median(lambda: _ring_loop(n, *STATE, z, data, out)) / n
    sur = shipped(0.20e-3, "pi")
    packed = sur.packed()
    _surrogate_loop(2, *STATE, packed)
    m = 20000
    t_sur = _median(lambda: _surrogate_loop(m, *STATE, packed)) / m
    t_fast = _median(lambda: el.rate(*STATE, z, linearise=False))
    return [
        {
            "model": "elastic, one film solve (Python)",
            "per_call_s": t_fast,
            "ratio_to_kinematic_2pi": t_fast / base,
            "ratio_full_to_this": t_full / t_fast,
        },
        {
            "model": "elastic compiled rate",
            "per_call_s": t_ring,
            "ratio_to_kinematic_2pi": t_ring / base,
            "ratio_full_to_this": t_full / t_ring,
        },
        {
            "model": "kinematic surrogate compiled",
            "per_call_s": t_sur,
            "ratio_to_kinematic_2pi": t_sur / base,
            "ratio_elastic_compiled_to_this": t_ring / t_sur,
        },
    ]


def _native_per_period() -> list[dict]:
    """Wall time per mesh period of the series quickstart on native: kinematic surrogate, elastic ring."""
    from gearcosim.native import CoupledSystem, NativeEngine
    from gearcosim.scenario import load_scenario

    rows = []
    repo = Path(__file__).resolve().parents[1] / "scenarios"
    for name in ("quickstart_series_kinematic.toml", "quickstart_series.toml"):
        s = load_scenario(repo / name, backend="native")
        system = CoupledSystem.from_scenario(s)[0]
        engine = NativeEngine(system)
        y0 = system.equilibrium()
        engine.advance(y0, 1, 64, 64)  # compile or load the kernel
        t = _median(lambda engine=engine, y0=y0: engine.advance(y0, 4, 64, 64)) / 4
        rows.append({"scenario": name, "per_mesh_period_s": t, "ring_substeps": engine.substeps})
    rows[1]["ratio_to_kinematic"] = rows[1]["per_mesh_period_s"] / rows[0]["per_mesh_period_s"]
    return rows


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
    rows += _compiled_rows(base, rows[-1]["per_call_s"])
    print(f"{'model':32} {'per call [ms]':>14} {'x kinematic 2pi':>16}")
    for r in rows:
        print(f"{r['model']:32} {1e3 * r['per_call_s']:14.4f} {r['ratio_to_kinematic_2pi']:16.3f}")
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
    native = _native_per_period()
    for r in native:
        print(
            f"native {r['scenario']}: {1e3 * r['per_mesh_period_s']:.2f} ms a mesh period "
            f"(ring sub-steps {r['ring_substeps']})"
        )
    out = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "calls": rows,
        "driven": drives,
        "native_per_mesh_period": native,
    }
    path = Path(__file__).parent / "results" / "elastic_ring.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
