"""ERSFD / FLSFD full evaluation: our DST + batched-Thomas solver against per-cavity spsolve.

Run: ``.venv/bin/python -m benchmarks ersfd``. Both sides in one run, repeated, medians and ratios;
the baseline (benchmarks/ersfd_reference.py) assembles each cavity's 5-point matrix in Python loops
and solves it with ``scipy.sparse.linalg.spsolve``; both share the film geometry. Also checks that
both give the same forces (1e-9 relative) and reports how the cost grows with the grid.
Writes ``benchmarks/results/ersfd.json``.
"""

from __future__ import annotations

import json
import math
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from ersfd import ERSFD, FLSFD, Grid

from .ersfd_reference import ersfd_reference, flsfd_reference

STATE = (1.2e-4, 5e-5, 0.012, -0.031)  # eps = 0.65, both films loaded, ring in contact at 3 bosses


def median_time(fn, repeats: int, inner: int = 1) -> float:
    """Median over ``repeats`` timings of ``inner`` calls of ``fn``, per call (s)."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t) / inner)
    return statistics.median(times)


def _rel_diff(ours, ref) -> float:
    keys = [k for k in ref if k.startswith("F")]
    scale = max(abs(ref[k]) for k in keys)
    return max(abs(getattr(ours, k) - ref[k]) for k in keys) / scale


def compare(kind: str, grid: Grid, repeats: int) -> dict:
    """Time one full evaluation of ours and of the reference on ``grid``."""
    if kind == "ersfd":
        model, ref_fn = ERSFD(grid=grid), ersfd_reference
    else:
        model, ref_fn = FLSFD(grid=grid), flsfd_reference
    model.evaluate(*STATE)  # compile / warm up
    ours = median_time(lambda: model.evaluate(*STATE), repeats, inner=20)
    base = median_time(lambda: ref_fn(model, *STATE), max(3, repeats // 3))
    diff = _rel_diff(model.evaluate(*STATE), ref_fn(model, *STATE))
    return {
        "model": kind,
        "grid": [grid.n_theta, grid.n_z],
        "ours_s": ours,
        "baseline_s": base,
        "ratio": base / ours,
        "max_rel_force_diff": diff,
    }


def main() -> dict:
    """Run the benchmark, print a table and write ``benchmarks/results/ersfd.json``."""
    rows = []
    print(f"{'model':6} {'grid':>9} {'ours [ms]':>10} {'spsolve [ms]':>13} {'ratio':>7} {'max rel diff':>13}")
    cases = [("ersfd", ERSFD.default_grid), ("flsfd", FLSFD.default_grid)]
    cases += [("ersfd", Grid(n, n // 2)) for n in (16, 64, 128)]
    cases += [("flsfd", Grid(n, n // 8)) for n in (64, 256, 512)]
    for kind, grid in cases:
        r = compare(kind, grid, repeats=7)
        rows.append(r)
        print(
            f"{kind:6} {tuple(r['grid'])!s:>9} {1e3 * r['ours_s']:10.3f} {1e3 * r['baseline_s']:13.2f} "
            f"{r['ratio']:7.1f} {r['max_rel_force_diff']:13.2e}"
        )
    # batched evaluation throughput (what the surrogate training calls)
    m = ERSFD()
    rng = np.random.default_rng(0)
    e = 0.95 * m.params.c1 * np.sqrt(rng.random(500))
    b = rng.uniform(-math.pi, math.pi, 500)
    X = np.column_stack([e * np.cos(b), e * np.sin(b), rng.normal(0, 0.05, 500), rng.normal(0, 0.05, 500)])
    t_many = median_time(lambda: m.evaluate_many(X), 3) / len(X)
    print(f"evaluate_many, default ERSFD grid: {1e6 * t_many:.0f} us per state")
    default = rows[0]
    ok = default["ratio"] >= 20 and all(r["max_rel_force_diff"] < 1e-9 for r in rows)
    print(
        f"default ERSFD grid {tuple(default['grid'])}: {1e3 * default['ours_s']:.3f} ms, "
        f"{default['ratio']:.1f}x faster than the spsolve reference "
        f"({'meets' if ok else 'MISSES'} >= 20x at <= 1e-9)"
    )
    out = {
        "benchmark": "ersfd",
        "state": STATE,
        "rows": rows,
        "evaluate_many_s_per_state": t_many,
        "target": {"ratio": 20, "rel_diff": 1e-9},
        "meets_target": ok,
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
    }
    path = Path(__file__).parent / "results" / "ersfd.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"wrote {path}")
    return out


if __name__ == "__main__":
    main()
