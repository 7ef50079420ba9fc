"""The continuation with the elastic ring: its monodromy's accuracy and cost, its orbit's checks.

Case: ``scenarios/continuation_elastic.toml`` at 5000 rpm (h_boss = 0.20 mm, 500 N m, ``n_per = 1``: 80
states), and ``continuation_h020.toml`` (the same case on the kinematic ring) for the check of the
finite-difference monodromy against the compiled variational one. Measured, in one process:

- kinematic ring: the forward-difference multipliers (:data:`RING_FD_STEP`) against the tangent
  integration's, each tangent multiplier's distance to the nearest finite-difference one;
- elastic ring: the orbit's Newton updates and residual, the drift of a 400-mesh-period native run from
  it, the largest multiplier, the leading multiplier against the shadow trajectory's decay along its
  eigenvector (32 mesh periods), forward against central differences;
- cost: one return map and one monodromy (an evaluation with derivatives) at ``n_per = 1`` and
  ``n_per = 4`` (272 states).

Writes ``benchmarks/results/continuation_elastic.json``. Run:
``.venv/bin/python -m benchmarks continuation_elastic``.
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "continuation_elastic.json"
MU = 5000.0


def _model(name: str, *overrides: str):
    from gearcosim.scenario import load_scenario
    from gearcosim.study.checks import TABLE_CHECKS
    from gearcosim.study.continuation import load_continuation
    from gearcosim.study.continuation.driver import gear_model

    sc = load_scenario(ROOT / "scenarios" / name, list(overrides), table_checks=TABLE_CHECKS)
    return gear_model(sc, load_continuation(sc.data["continuation"]))


def _orbit(model, transient: int):
    from gearcosim.study.continuation import Shooting

    y = model.advance(model.start_state(MU), MU, transient)
    sh = Shooting(model, 1, y / model.scales, 1e-4)
    ev, it = sh.newton(y / model.scales, MU, 1e-9, 12)
    return sh, ev, it


def _multipliers(sh, Phi: np.ndarray) -> np.ndarray:
    D = sh.D
    B, Bp, _ = sh.reduction(MU)
    return np.linalg.eigvals(Bp @ (Phi * D[None, :] / D[:, None]) @ B)


def _nearest(a: np.ndarray, b: np.ndarray) -> float:
    return max(float(np.min(np.abs(b - m))) for m in a)


def _kinematic() -> dict:
    from gearcosim.study.continuation.model import RING_FD_SCHEME, RING_FD_STEP

    model = _model("continuation_h020.toml")
    sh, ev, _ = _orbit(model, 1000)
    fd = model.fd_monodromy(sh.y(ev.z), MU, 1, RING_FD_STEP, RING_FD_SCHEME, base=ev.flow.y)
    w = _multipliers(sh, fd)
    return {
        "multiplier_error_fd_vs_variational_max": _nearest(ev.multipliers, w),
        "largest_abs_multiplier_variational": float(np.max(np.abs(ev.multipliers))),
        "largest_abs_multiplier_fd": float(np.max(np.abs(w))),
    }


def _elastic() -> dict:
    from gearcosim.native import simulate
    from gearcosim.native.engine import shadow_lyapunov

    model = _model("continuation_elastic.toml")
    sh, ev, it = _orbit(model, 300)
    s, y = model.system(MU), sh.y(ev.z)
    run = simulate(s, 400, 128, y0=y, record_every=128)
    w, V = np.linalg.eig(ev.A)
    lead = int(np.argmax(np.abs(w)))
    v = model.scales * (sh.reduction(MU)[0] @ V[:, lead].real)
    ly = shadow_lyapunov(s, y, 32, 128, v0=v)
    central = _multipliers(sh, model.fd_monodromy(y, MU, 1, 1e-6, "central"))
    return {
        "n_state": model.n,
        "ring_substeps": model.ring_substeps,
        "newton_updates_from_300_periods": it,
        "residual_max_scaled": float(np.max(np.abs(ev.G))),
        "native_400_periods_drift_max_scaled": float(np.max(np.abs((run.poincare_y - y) / model.scales))),
        "largest_abs_multiplier": float(np.max(np.abs(ev.multipliers))),
        "leading_multiplier": [float(w[lead].real), float(w[lead].imag)],
        "log_leading_multiplier": math.log(abs(w[lead])),
        "shadow_lambda_T_along_its_eigenvector": float(ly.lam * s.mesh_period),
        "multiplier_error_forward_vs_central_max": _nearest(ev.multipliers, central),
    }


def _cost(n_per: int) -> dict:
    from gearcosim.study.continuation import Shooting

    model = _model("continuation_elastic.toml", *(f"units.damper_{b}.parameters.n_per={n_per}" for b in "pg"))
    y = model.advance(model.start_state(MU), MU, 20)
    t0 = time.perf_counter()
    model.flow(y, MU, 1, tangents=False)
    t_map = time.perf_counter() - t0
    t0 = time.perf_counter()
    Shooting(model, 1, y / model.scales, 1e-4).evaluate(y / model.scales, MU)
    return {
        "n_state": model.n,
        "return_map_s": t_map,
        "evaluation_with_monodromy_s": time.perf_counter() - t0,
    }


def main() -> None:
    result = {
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "speed_rpm": MU,
        "kinematic_ring": _kinematic(),
        "elastic_ring": _elastic(),
        "cost_n_per_1": _cost(1),
        "cost_n_per_4": _cost(4),
        "note": "one process, the numba kernels loaded from their cache; the machine's 2 cores shared",
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
