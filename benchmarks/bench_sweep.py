"""Sweep throughput on 1 vs 2 workers, and the native engine vs ``solve_ivp`` on the coupled system.

Part 1 - sweep throughput (target >= 1.8x on 2 workers). A slice of the study itself (4 independent
chains: h_boss 0.15 and 0.20 mm x up/down, 3 speeds each; native engine, the study's analysis
settings: >= 500 transient, 1024 recorded mesh periods, Lyapunov over 256) runs with ``workers = 1``
and ``workers = 2`` on local processes. The kernels are compiled in this process before the pool
forks, so no worker pays the numba compile. Throughput = points / wall time of the whole run_sweep;
medians of interleaved repeats.

Part 2 - native engine vs ``scipy.integrate.solve_ivp`` (target >= 100x), same coupled system
(baseline scenario ``paper_boss_thickness.toml``, h_boss = 0.20 mm, 7600 rpm, from the static
equilibrium): the solve_ivp right-hand side is ``CoupledSystem.rhs`` (gearpair's compiled rhs + the
damper models' ``forces``), the straightforward implementation. Accuracy: error of the state after
``N`` mesh periods against DOP853 at rtol 1e-12, each component scaled by its largest magnitude on
the reference. The native engine runs at its production setting (128 RK4 steps per mesh period);
solve_ivp (RK45) runs with the loosest rtol of a ladder whose error is <= the native error (equal or
better accuracy), first step T_m / 128 (without it RK45's first trial steps throw the journal out of
the surrogate's domain, eps > 0.9, and the damper refuses). Rate = simulated mesh periods per second.

A second baseline runs the same solve_ivp (same rtol) with numba switched off in a subprocess
(``NUMBA_DISABLE_JIT=1``): the same kernels interpreted, the cost of a plain-Python right-hand side.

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

STUDY = ROOT / "scenarios" / "paper_boss_thickness.toml"
#: Speeds of the throughput sweep (rpm): a slice of the study's axis, 50 rpm apart.
THROUGHPUT_SPEEDS = [7450.0, 7500.0, 7550.0]


def _study_data(workers: int) -> dict:
    """The study scenario with its sweep cut to two cases x up/down x ``THROUGHPUT_SPEEDS``, no
    report and no FMU cross-check: 4 independent chains of real study points (native engine, the
    study's analysis settings)."""
    data = tomllib.loads(STUDY.read_text())
    sw = data["sweep"]
    sw["values"] = THROUGHPUT_SPEEDS
    sw["cases"] = sw["cases"][:2]
    sw["workers"] = workers
    sw["fmu_check_points"] = 0
    sw.pop("report", None)
    return data


def sweep_throughput(repeats: int = 5) -> dict:
    """Points per second of the same study sweep on 1 and 2 local worker processes.

    Wall time of the whole ``run_sweep`` (pool start, points, their files, index, provenance), so
    the fixed costs count against the 2-worker run. 1- and 2-worker runs are interleaved; medians.
    """
    from gearcosim.study import load_sweep, native_point, run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        # compile in the parent (the pool forks after this, workers inherit the compiled kernels)
        warm = _study_data(1)
        spec = load_sweep(warm["sweep"], base=warm)
        native_point(spec, spec.cases[0], THROUGHPUT_SPEEDS[0], None)
        res: dict[int, list[float]] = {1: [], 2: []}
        n_points = 0
        for r in range(repeats):
            for w in (1, 2):
                data = _study_data(w)
                t0 = time.perf_counter()
                s = run_sweep(load_sweep(data["sweep"], base=data), tmp / f"w{w}_{r}", progress=False)
                wall = time.perf_counter() - t0
                n_points = s["computed"]
                res[w].append(n_points / wall)
        m1, m2 = statistics.median(res[1]), statistics.median(res[2])
        return {
            "points": n_points,
            "chains": 4,
            "point": "native (study scenario, analysis settings of paper_boss_thickness.toml)",
            "speeds_rpm": THROUGHPUT_SPEEDS,
            "points_per_s_1_worker": m1,
            "points_per_s_2_workers": m2,
            "speedup": m2 / m1,
            "target": 1.8,
            "samples": {str(k): v for k, v in res.items()},
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _baseline_system(speed_rpm: float = 7600.0):
    from gearcosim.study import native_engine

    data = tomllib.loads(STUDY.read_text())
    settings = {"damper_p.h_boss_mm": 0.20, "damper_g.h_boss_mm": 0.20, "gear.speed_rpm": speed_rpm}
    eng = native_engine(data, settings)
    return eng.system


RTOL_LADDER = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 1e-9, 1e-10)


def native_vs_solve_ivp(n_periods: int = 40, repeats: int = 5) -> dict:
    """Mesh periods per second: native RK4 (128/period) vs solve_ivp RK45 at equal accuracy.

    Also the decomposition of the solve_ivp time: ``nfev`` calls of ``CoupledSystem.rhs`` (timed
    alone, median per call) and the rest, scipy's own stepping (error norm, step control, array
    handling). The ratio the native engine would have against solve_ivp with a free right-hand side
    is ``native rate / (periods / stepping time)``: the bound no baseline rhs can lower.
    """
    from gearcosim.native import simulate
    from scipy.integrate import solve_ivp

    system = _baseline_system()
    T = system.mesh_period
    y0 = system.equilibrium()
    span = n_periods * T
    simulate(system, 1, 128, y0=y0)  # compile
    ref = solve_ivp(system.rhs, (0.0, span), y0, method="DOP853", rtol=1e-12, atol=1e-30)
    scale = np.abs(ref.y).max(axis=1)
    scale[scale == 0] = 1.0

    def err(y):
        return float(np.max(np.abs(y - ref.y[:, -1]) / scale))

    def ivp(rtol):
        return solve_ivp(
            system.rhs, (0.0, span), y0, method="RK45", rtol=rtol, atol=rtol * scale, first_step=T / 128
        )

    def native():
        return simulate(system, n_periods, 128, y0=y0, record_every=128)

    nat = native()
    e_nat = err(nat.y_final)
    chosen, ladder = _ivp_ladder(ivp, err, e_nat)
    if chosen is None:
        return {
            "status": f"solve_ivp did not reach the native accuracy within rtol {RTOL_LADDER[-1]:g}",
            "native_error": e_nat,
            "solve_ivp_ladder": ladder,
        }
    samples = _interleaved_times(native, lambda: ivp(chosen["rtol"]), system.rhs, nat.y_final, repeats)
    interp = interpreted_solve_ivp(y0, scale, chosen["rtol"], n_periods)
    return _comparison(
        n_periods=n_periods,
        native_path=nat.path,
        native_error=e_nat,
        chosen=chosen,
        ladder=ladder,
        samples=samples,
        interp=interp,
        err=err,
    )


def _ivp_ladder(ivp, err, e_nat: float) -> tuple[dict | None, list[dict]]:
    """The loosest rtol of :data:`RTOL_LADDER` whose solve_ivp run ``ivp(rtol)`` has an error
    ``err(y_final)`` at most the native ``e_nat`` (its rtol, error and nfev; None if none), and the
    ladder tried."""
    chosen = None
    ladder = []
    for rtol in RTOL_LADDER:
        try:
            sol = ivp(rtol)
        except Exception:  # a loose tolerance can wander out of the damper's domain: not accurate enough
            ladder.append({"rtol": rtol, "error": None, "nfev": None})
            continue
        e = err(sol.y[:, -1])
        ladder.append({"rtol": rtol, "error": e, "nfev": int(sol.nfev)})
        if e <= e_nat:
            chosen = {"rtol": rtol, "error": e, "nfev": int(sol.nfev)}
            break
    return chosen, ladder


def _interleaved_times(native, ivp, rhs, y_probe: np.ndarray, repeats: int) -> tuple[list[float], ...]:
    """``repeats`` interleaved timings (s) of the native run, the solve_ivp run and one call of the
    right-hand side ``rhs`` at ``y_probe`` (mean of 2000)."""
    t_nat, t_ivp, t_rhs = [], [], []
    for _ in range(repeats):  # interleaved
        t0 = time.perf_counter()
        native()
        t_nat.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ivp()
        t_ivp.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _k in range(2000):
            rhs(0.0, y_probe)
        t_rhs.append((time.perf_counter() - t0) / 2000)
    return t_nat, t_ivp, t_rhs


def _comparison(
    *,
    n_periods: int,
    native_path,
    native_error: float,
    chosen: dict,
    ladder: list,
    samples,
    interp: dict,
    err,
) -> dict:
    """The record of :func:`native_vs_solve_ivp` from the timing ``samples`` (s: native, solve_ivp,
    one rhs call) and the interpreted run ``interp`` (:func:`interpreted_solve_ivp`)."""
    t_nat, t_ivp, t_rhs = samples
    tn, ti, tr = statistics.median(t_nat), statistics.median(t_ivp), statistics.median(t_rhs)
    r_nat, r_ivp = n_periods / tn, n_periods / ti
    stepping = max(ti - chosen["nfev"] * tr, 1e-12)
    if "seconds" in interp:
        t_int = statistics.median(interp["seconds"])
        interp = {
            "rtol": chosen["rtol"],
            "nfev": interp["nfev"],
            "error": err(np.asarray(interp["y_final"])),
            "seconds": t_int,
            "rhs_us_per_call": interp["rhs_us_per_call"],
            "mesh_periods_per_s": n_periods / t_int,
            "ratio": r_nat / (n_periods / t_int),
            "samples_s": interp["seconds"],
        }
    return {
        "n_mesh_periods": n_periods,
        "native_path": native_path,
        "native_steps_per_period": 128,
        "native_rhs_evaluations_per_period": 4 * 128,
        "native_error": native_error,
        "native_mesh_periods_per_s": r_nat,
        "solve_ivp": {**chosen, "seconds": ti, "nfev_per_period": chosen["nfev"] / n_periods},
        "solve_ivp_ladder": ladder,
        "solve_ivp_mesh_periods_per_s": r_ivp,
        "ratio": r_nat / r_ivp,
        "target": 100.0,
        "decomposition": {
            "rhs_us_per_call": tr * 1e6,
            "native_us_per_rhs_evaluation": tn / (n_periods * 4 * 128) * 1e6,
            "solve_ivp_rhs_share": chosen["nfev"] * tr / ti,
            "solve_ivp_stepping_us_per_evaluation": stepping / chosen["nfev"] * 1e6,
            "ratio_bound_with_free_rhs": r_nat / (n_periods / stepping),
        },
        "samples_s": {"native": t_nat, "solve_ivp": t_ivp},
        "solve_ivp_interpreted": interp,
    }


def _interpreted_worker(args: dict) -> dict:
    """In a ``NUMBA_DISABLE_JIT=1`` process: the chosen solve_ivp run on the interpreted kernels."""
    from scipy.integrate import solve_ivp

    system = _baseline_system()
    T = system.mesh_period
    y0 = np.asarray(args["y0"])
    scale = np.asarray(args["scale"])
    secs = []
    for _ in range(args["repeats"]):
        t0 = time.perf_counter()
        sol = solve_ivp(
            system.rhs,
            (0.0, args["n_periods"] * T),
            y0,
            method="RK45",
            rtol=args["rtol"],
            atol=args["rtol"] * scale,
            first_step=T / 128,
        )
        secs.append(time.perf_counter() - t0)
    y = sol.y[:, -1]  # a state of the run (at rest the film force is skipped: zero squeeze velocity)
    t0 = time.perf_counter()
    for _ in range(200):
        system.rhs(0.0, y)
    return {
        "seconds": secs,
        "nfev": int(sol.nfev),
        "y_final": sol.y[:, -1].tolist(),
        "rhs_us_per_call": (time.perf_counter() - t0) / 200 * 1e6,
    }


def interpreted_solve_ivp(y0, scale, rtol: float, n_periods: int, repeats: int = 3) -> dict:
    """solve_ivp at ``rtol`` on the same equations with numba switched off (``NUMBA_DISABLE_JIT=1``):
    the kernels' own Python source run by the interpreter, i.e. what a plain-Python implementation of
    the same right-hand side costs. Run in a subprocess (the switch is read at numba's import)."""
    import subprocess
    import sys

    args = {
        "y0": list(map(float, y0)),
        "scale": list(map(float, scale)),
        "rtol": rtol,
        "n_periods": n_periods,
        "repeats": repeats,
    }
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks.bench_sweep", "--interpreted", json.dumps(args)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
        check=False,
    )
    if proc.returncode:
        return {"status": f"interpreted run failed: {proc.stderr.strip().splitlines()[-1:]}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def study_estimate(speedup_2_workers: float) -> dict:
    """Wall time of the full study on 2 workers, from one study point timed on the native engine.

    The point (h_boss = 0.20 mm, 7600 rpm, the scenario's analysis settings) is run for real when the
    compiled path is available; on the Python callback path it would take minutes, so the cost is
    extrapolated from 10 simulated mesh periods and 2 Lyapunov periods instead (said in the output).
    """
    from gearcosim.study import load_sweep, native_engine, native_point

    data = tomllib.loads(STUDY.read_text())
    spec = load_sweep(data["sweep"], base=data)
    a = spec.analysis
    n_points = len(spec.values) * len(spec.cases) * len(spec.directions)
    r = spec.report
    n_sens = (
        len(r.sensitivity_values) * (1 + sum(len(v) for v in r.sensitivity_variations.values())) if r else 0
    )
    case = spec.case_parameters(spec.cases[1])
    eng = native_engine(data, {**case, spec.parameter: 7600.0})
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
        eng.lyapunov(y0, 2, a.steps_per_period)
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
                f" mesh periods/s, ratio {nv['ratio']:.1f}x (target 100x); with a free rhs the bound is "
                f"{nv['decomposition']['ratio_bound_with_free_rhs']:.1f}x (scipy's stepping "
                f"{nv['decomposition']['solve_ivp_stepping_us_per_evaluation']:.1f} us per evaluation)"
            )
            it = nv["solve_ivp_interpreted"]
            if "ratio" in it:
                print(
                    "solve_ivp on the interpreted kernels (NUMBA_DISABLE_JIT=1, rhs "
                    f"{it['rhs_us_per_call']:.0f} us a call): {it['mesh_periods_per_s']:.2f} mesh periods/s, "
                    f"ratio {it['ratio']:.0f}x"
                )
            else:
                print(it.get("status"))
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
    import sys

    if len(sys.argv) > 2 and sys.argv[1] == "--interpreted":
        print(json.dumps(_interpreted_worker(json.loads(sys.argv[2]))))
    else:
        main()
