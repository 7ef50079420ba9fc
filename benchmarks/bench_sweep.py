"""Sweep throughput on 1 vs 2 workers, and the native engine vs ``solve_ivp`` on the coupled system.

Part 1 - sweep throughput (target >= 1.8x on 2 workers). The same sweep (4 independent chains:
2 cases x up/down, 6 points each) runs with ``workers = 1`` and ``workers = 2`` on local processes.
Point function: the Duffing stand-in at the study's analysis settings (500 transient, 1024 recorded
mesh periods, 128 steps per period, Lyapunov over 256 periods), so a point costs real CPU and no I/O
beyond its file. The kernels are compiled in this process before the pool forks, so no worker pays
the numba compile. Throughput = points / wall time; medians of repeats.

Part 2 - native engine vs ``scipy.integrate.solve_ivp`` (target >= 100x), same coupled system
(baseline scenario ``paper_boss_thickness.toml``, h_boss = 0.20 mm, 7600 rpm, from the static
equilibrium): the solve_ivp right-hand side is ``CoupledSystem.rhs`` (gearpair's compiled rhs + the
damper models' ``forces``), the straightforward implementation. Accuracy: error of the state after
``N`` mesh periods against DOP853 at rtol 1e-12, each component scaled by its largest magnitude on
the reference. The native engine runs at its production setting (128 RK4 steps per mesh period);
solve_ivp (RK45) runs with the loosest rtol of a ladder whose error is <= the native error (equal or
better accuracy), first step T_m / 128 (without it RK45's first trial steps throw the journal out of
the surrogate's domain, eps > 0.9, and the damper refuses). Rate = simulated mesh periods per second.

Writes ``benchmarks/results/sweep.json``. Run: ``.venv/bin/python -m benchmarks sweep``.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "sweep.json"

STUDY_ANALYSIS = {
    "transient_periods": 500,
    "max_transient_periods": 500,
    "record_periods": 1024,
    "lyapunov_periods": 256,
    "steps_per_period": 128,
    "record_every": 2,
    "poincare_coords": [0, 1],
}


def _sweep_block(workers: int) -> dict:
    return {
        "parameter": "w",
        "values": [1.0, 1.2, 1.3, 1.4, 1.5, 1.7],
        "point": "duffing",
        "workers": workers,
        "cases": {"g": [0.3, 0.4]},
        "analysis": STUDY_ANALYSIS,
    }


def sweep_throughput(repeats: int = 3) -> dict:
    """Points per second of the same sweep on 1 and 2 local worker processes."""
    from gearcosim.sweep import load_sweep, run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        # compile in the parent (the pool forks after this, workers inherit the compiled kernels)
        run_sweep(
            load_sweep({**_sweep_block(1), "values": [1.0]}), tmp / "warm", executor="serial", progress=False
        )
        res: dict[int, list[float]] = {1: [], 2: []}
        n_points = 0
        for r in range(repeats):
            for w in (1, 2):
                folder = tmp / f"w{w}_{r}"
                t0 = time.perf_counter()
                s = run_sweep(load_sweep(_sweep_block(w)), folder, progress=False)
                wall = time.perf_counter() - t0
                n_points = s["computed"]
                res[w].append(n_points / wall)
        m1, m2 = statistics.median(res[1]), statistics.median(res[2])
        return {
            "points": n_points,
            "chains": 4,
            "points_per_s_1_worker": m1,
            "points_per_s_2_workers": m2,
            "speedup": m2 / m1,
            "target": 1.8,
            "samples": {str(k): v for k, v in res.items()},
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _baseline_system(speed_rpm: float = 7600.0):
    from gearcosim.native import NativeEngine

    data = tomllib.loads((ROOT / "scenarios" / "paper_boss_thickness.toml").read_text())
    eng = NativeEngine.for_sweep_point(
        data, "gear.speed_rpm", {"damper_p.h_boss_mm": 0.20, "damper_g.h_boss_mm": 0.20}, speed_rpm
    )
    return eng.system


def native_vs_solve_ivp(n_periods: int = 40, repeats: int = 3) -> dict:
    """Mesh periods per second: native RK4 (128/period) vs solve_ivp RK45 at equal accuracy."""
    from gearcosim.native import simulate
    from scipy.integrate import solve_ivp

    system = _baseline_system()
    T = system.mesh_period
    y0 = system.equilibrium()
    span = n_periods * T
    simulate(system, 1, 128, y0=y0)  # compile
    t_nat = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        nat = simulate(system, n_periods, 128, y0=y0, record_every=128)
        t_nat.append(time.perf_counter() - t0)
    path = nat.path
    ref = solve_ivp(system.rhs, (0.0, span), y0, method="DOP853", rtol=1e-12, atol=1e-30)
    scale = np.abs(ref.y).max(axis=1)
    scale[scale == 0] = 1.0

    def err(y):
        return float(np.max(np.abs(y - ref.y[:, -1]) / scale))

    e_nat = err(nat.y_final)
    chosen = None
    ladder = []
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        t0 = time.perf_counter()
        try:
            sol = solve_ivp(
                system.rhs, (0.0, span), y0, method="RK45", rtol=rtol, atol=rtol * scale, first_step=T / 128
            )
        except Exception:  # a loose tolerance can wander out of the damper's domain: not accurate enough
            continue
        dt = time.perf_counter() - t0
        e = err(sol.y[:, -1])
        ladder.append({"rtol": rtol, "error": e, "seconds": dt, "nfev": int(sol.nfev)})
        if e <= e_nat:
            chosen = {"rtol": rtol, "error": e, "seconds": dt, "nfev": int(sol.nfev)}
            break
    if chosen is None:
        return {
            "status": "solve_ivp did not reach the native accuracy within rtol 1e-10",
            "native_error": e_nat,
        }
    tn = statistics.median(t_nat)
    r_nat, r_ivp = n_periods / tn, n_periods / chosen["seconds"]
    return {
        "n_mesh_periods": n_periods,
        "native_path": path,
        "native_steps_per_period": 128,
        "native_error": e_nat,
        "native_mesh_periods_per_s": r_nat,
        "solve_ivp": chosen,
        "solve_ivp_ladder": ladder,
        "solve_ivp_mesh_periods_per_s": r_ivp,
        "ratio": r_nat / r_ivp,
        "target": 100.0,
    }


def study_estimate(speedup_2_workers: float) -> dict:
    """Wall time of the full study on 2 workers, from one study point timed on the native engine.

    The point (h_boss = 0.20 mm, 7600 rpm, the scenario's analysis settings) is run for real when the
    compiled path is available; on the Python callback path it would take minutes, so the cost is
    extrapolated from 10 simulated mesh periods and 2 Lyapunov periods instead (said in the output).
    """
    from gearcosim.native import NativeEngine
    from gearcosim.sweep import CoupledLyapunov, load_sweep, native_point

    data = tomllib.loads((ROOT / "scenarios" / "paper_boss_thickness.toml").read_text())
    spec = load_sweep(data["sweep"], base=data)
    a = spec.analysis
    n_points = len(spec.values) * len(spec.cases) * len(spec.directions)
    r = spec.report
    n_sens = (
        len(r.sensitivity_values) * (1 + sum(len(v) for v in r.sensitivity_variations.values())) if r else 0
    )
    case = spec.case_parameters(spec.cases[1])
    eng = NativeEngine.for_sweep_point(data, spec.parameter, case, 7600.0)
    compiled = eng.system.compiled_dampers() is not None
    if compiled:
        native_point(spec, spec.cases[1], 7600.0, None)  # compile
        t0 = time.perf_counter()
        res = native_point(spec, spec.cases[1], 7600.0, None)
        sec = time.perf_counter() - t0
        how = f"one study point timed ({res['scalars']['transient_periods']} transient periods used)"
    else:
        y0 = eng.system.equilibrium()
        t0 = time.perf_counter()
        eng.advance(y0, 10, a.steps_per_period, a.record_every)
        per_sim = (time.perf_counter() - t0) / 10
        t0 = time.perf_counter()
        CoupledLyapunov(eng).lyapunov(y0, 2, a.steps_per_period)
        per_lyap = (time.perf_counter() - t0) / 2
        sec = (a.transient_periods + a.record_periods) * per_sim + a.lyapunov_periods * per_lyap
        how = "extrapolated from 10 mesh periods + 2 Lyapunov periods (callback path: no compiled damper)"
    wall = (n_points + n_sens) * sec / max(speedup_2_workers, 1.0)
    return {
        "native_compiled_path": compiled,
        "seconds_per_point": sec,
        "how": how,
        "points": n_points,
        "sensitivity_points": n_sens,
        "estimated_wall_seconds_2_workers": wall,
    }


def main() -> dict:
    out: dict = {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()}
    out["sweep_throughput"] = sweep_throughput()
    st = out["sweep_throughput"]
    print(
        f"sweep throughput: 1 worker {st['points_per_s_1_worker']:.3f} pt/s, 2 workers "
        f"{st['points_per_s_2_workers']:.3f} pt/s, speed-up {st['speedup']:.2f}x (target 1.8x)"
    )
    try:
        out["native_vs_solve_ivp"] = nv = native_vs_solve_ivp()
        if "ratio" in nv:
            print(
                f"native ({nv['native_path']}): {nv['native_mesh_periods_per_s']:.1f} mesh periods/s, "
                f"solve_ivp RK45 rtol {nv['solve_ivp']['rtol']:g}: {nv['solve_ivp_mesh_periods_per_s']:.2f}"
                f" mesh periods/s, ratio {nv['ratio']:.0f}x (target 100x)"
            )
        else:
            print(nv["status"])
    except ImportError as exc:
        out["native_vs_solve_ivp"] = {"status": f"native engine unavailable: {exc}"}
        print(out["native_vs_solve_ivp"]["status"])
    try:
        out["study_estimate"] = se = study_estimate(st["speedup"])
        print(
            f"study estimate: {se['points']} + {se['sensitivity_points']} points x "
            f"{se['seconds_per_point']:.2f} s / {max(st['speedup'], 1.0):.2f} = "
            f"{se['estimated_wall_seconds_2_workers'] / 60:.1f} min on 2 workers ({se['how']})"
        )
    except ImportError as exc:
        out["study_estimate"] = {"status": f"native engine unavailable: {exc}"}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
