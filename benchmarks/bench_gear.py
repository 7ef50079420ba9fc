"""Gear pair RK4 (compiled) vs ``scipy.integrate.solve_ivp`` RK45 (rtol 1e-9) at equal accuracy.

Same model (default ``GearParams``, 3000 rpm, zero damper forces, from the static equilibrium), same
right-hand side (the compiled ``gearpair.rhs``; solve_ivp calls it through a Python lambda), same
simulated time. Accuracy: error of the final state against a tight reference (DOP853, rtol 1e-13),
each component scaled by its largest magnitude on the reference trajectory (also solve_ivp's atol
= rtol * that scale, so its tolerance is relative per component). The RK4 step is the coarsest of a
ladder (steps per mesh period) whose error is <= solve_ivp's; also timed: the production default of
128 steps per mesh period, and the Python-level ``integrate`` with a zero force callback (what a Python
damper model gets). Medians of repeats; writes ``benchmarks/results/gear.json``.
"""

from __future__ import annotations

import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from gearpair import GearPair, GearParams, integrate, rhs, simulate
from scipy.integrate import solve_ivp

N_PERIODS = 100
LADDER = tuple(range(32, 1025, 32))  # steps per mesh period tried, coarsest first
ROUNDS = 5  # interleaved rounds: the machine is shared, so both sides of a ratio see the same load
REPEATS_FAST = 9  # RK4 runs per round (median)


def _median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _reference(f, T: float, y0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tight reference (DOP853, rtol 1e-13) of ``y' = f(t, y)`` over ``T`` (s): each component's
    largest magnitude on it (1 where 0) and the final state."""
    ref = solve_ivp(f, (0.0, T), y0, method="DOP853", rtol=1e-13, atol=1e-30, dense_output=False)
    scale = np.abs(ref.y).max(axis=1)
    scale[scale == 0] = 1.0
    return scale, ref.y[:, -1]


def _choose_steps(rk4, err, e_ivp: float) -> tuple[int, list[dict]]:
    """The coarsest RK4 steps per mesh period of :data:`LADDER` whose error ``err(rk4(n))`` is at most
    solve_ivp's ``e_ivp`` (else the finest), and the ladder's errors."""
    chosen = None
    ladder = []
    for n in LADDER:
        e = err(rk4(n))
        ladder.append({"steps_per_mesh_period": n, "error": e})
        if chosen is None and e <= e_ivp:
            chosen = n
    if chosen is None:
        chosen = LADDER[-1]
    return chosen, ladder


def _timed_rounds(runs: dict) -> tuple[list[dict], dict]:
    """:data:`ROUNDS` interleaved rounds of ``runs`` (name -> (function, repeats)): each round's median
    time (s) per name, and each function's result of the last round."""
    rounds, last = [], {}
    for _ in range(ROUNDS):
        times = {}
        for key, (fn, repeats) in runs.items():
            times[key], last[key] = _median_time(fn, repeats)
        rounds.append(times)
    return rounds, last


def _results(
    *,
    T: float,
    rtol: float,
    sol,
    e_ivp: float,
    chosen: int,
    n_py: int,
    rounds: list,
    errors: dict,
    ladder: list,
) -> dict:
    """The record of gear.json: the medians of ``rounds`` (s), the final-state ``errors`` of the RK4
    runs (scaled), solve_ivp's run ``sol`` at ``rtol`` and the error ladder, over ``T`` (s)."""

    def med(key):
        return statistics.median(r[key] for r in rounds)

    def ratio(key):
        return statistics.median(r["solve_ivp"] / r[key] for r in rounds)

    t_ivp, t_rk4, t_def, t_py = med("solve_ivp"), med("rk4_equal"), med("rk4_128"), med("rk4_python")
    return {
        "model": "gearpair default, 3000 rpm, zero damper forces, from static equilibrium",
        "simulated_time_s": T,
        "mesh_periods": N_PERIODS,
        "solve_ivp_RK45": {
            "rtol": rtol,
            "atol": "rtol * per-component scale",
            "time_s": t_ivp,
            "nfev": int(sol.nfev),
            "n_steps": int(len(sol.t) - 1),
            "error": e_ivp,
        },
        "rk4_compiled_equal_accuracy": {
            "steps_per_mesh_period": chosen,
            "n_steps": N_PERIODS * chosen,
            "time_s": t_rk4,
            "steps_per_s": N_PERIODS * chosen / t_rk4,
            "error": errors["rk4_equal"],
            "speedup_vs_solve_ivp": ratio("rk4_equal"),
        },
        "rk4_compiled_default_128": {
            "time_s": t_def,
            "steps_per_s": N_PERIODS * 128 / t_def,
            "error": errors["rk4_128"],
            "speedup_vs_solve_ivp": ratio("rk4_128"),
        },
        "rk4_python_callback_equal_accuracy": {
            "time_s": t_py,
            "steps_per_s": n_py / t_py,
            "error": errors["rk4_python"],
            "speedup_vs_solve_ivp": ratio("rk4_python"),
        },
        "rk4_error_ladder": ladder,
        "rounds": rounds,
        "repeats": {
            "rounds": ROUNDS,
            "rk4_runs_per_round": REPEATS_FAST,
            "statistic": "median of per-round times and of per-round ratios",
        },
        "python": platform.python_version(),
        "machine": platform.machine(),
    }


def _print_summary(res: dict) -> None:
    """The table of :func:`main`'s results on stdout."""
    ivp = res["solve_ivp_RK45"]
    a, b, c = (
        res["rk4_compiled_equal_accuracy"],
        res["rk4_compiled_default_128"],
        res["rk4_python_callback_equal_accuracy"],
    )
    chosen = a["steps_per_mesh_period"]
    print(
        f"simulated {res['simulated_time_s'] * 1e3:.2f} ms ({N_PERIODS} mesh periods); error = max scaled "
        "final-state error"
    )
    print(
        f"solve_ivp RK45 rtol 1e-9: {ivp['time_s'] * 1e3:9.2f} ms, {ivp['n_steps']} steps, "
        f"error {ivp['error']:.2e}"
    )
    for label, r in (
        (f"RK4 compiled, {chosen}/period (equal accuracy)", a),
        ("RK4 compiled, 128/period (default)", b),
        (f"RK4 Python callback, {chosen}/period", c),
    ):
        print(
            f"{label:<42} {r['time_s'] * 1e3:9.3f} ms, {r['steps_per_s']:.3g} steps/s, "
            f"error {r['error']:.2e}, speed-up {r['speedup_vs_solve_ivp']:.1f}x"
        )


def main() -> dict:
    pair = GearPair(GearParams(speed_rpm=3000.0))
    p = pair.packed
    F0 = np.zeros(4)
    y0 = pair.static_equilibrium()
    T = N_PERIODS * pair.mesh_period

    def f(t, y):
        return rhs(t, y, F0, p)

    scale, y_ref = _reference(f, T, y0)

    def err(y):
        return float(np.max(np.abs(y - y_ref) / scale))

    rtol = 1e-9

    def ivp():
        return solve_ivp(f, (0.0, T), y0, method="RK45", rtol=rtol, atol=rtol * scale)

    sol = ivp()
    e_ivp = err(sol.y[:, -1])

    def rk4(n_per_period):
        n = N_PERIODS * n_per_period
        return simulate(0.0, y0, T / n, n, F0, p, n)[1][-1]

    rk4(8)  # compile / load the cache outside the timings
    chosen, ladder = _choose_steps(rk4, err, e_ivp)
    n_py = N_PERIODS * chosen
    zero = np.zeros(4)

    def python_callback():
        return integrate(pair, 0.0, y0, T / n_py, n_py, lambda t, y: zero, record_every=n_py)[1][-1]

    rounds, last = _timed_rounds(
        {
            "solve_ivp": (ivp, 1),
            "rk4_equal": (lambda: rk4(chosen), REPEATS_FAST),
            "rk4_128": (lambda: rk4(128), REPEATS_FAST),
            "rk4_python": (python_callback, 1),
        }
    )
    errors = {k: err(last[k]) for k in ("rk4_equal", "rk4_128", "rk4_python")}
    res = _results(
        T=T,
        rtol=rtol,
        sol=sol,
        e_ivp=e_ivp,
        chosen=chosen,
        n_py=n_py,
        rounds=rounds,
        errors=errors,
        ladder=ladder,
    )
    _print_summary(res)
    out = Path(__file__).parent / "results" / "gear.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(res, indent=2) + "\n")
    return res


if __name__ == "__main__":
    main()
