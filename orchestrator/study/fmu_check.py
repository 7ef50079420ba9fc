"""The FMU cross-check of a native sweep: a few points re-run through the FMU co-simulation."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.native import simulate
from gearcosim.run import RunFolderError, run_scenario
from gearcosim.scenario import ScenarioError, scenario_from_data
from gearcosim.study.points import native_engine, native_setup
from gearcosim.study.spec import SweepSpec

__all__ = ["FMU_CHECK_MESH_PERIODS", "fmu_check"]

FMU_CHECK_MESH_PERIODS = 100


def fmu_check(spec: SweepSpec, out: Path, n_mesh_periods: int = FMU_CHECK_MESH_PERIODS) -> dict[str, Any]:
    """Re-run ``fmu_check_points`` points through the FMU co-simulation and record the agreement.

    Points are spread evenly over the first case's first chain. Each is run from the static
    equilibrium for ``n_mesh_periods`` by both the native engine (the sweep's settings) and the
    scenario's FMU co-simulation (backend ``fmu``, the scenario's master and ``[time]`` step), and
    pinion x is compared over the second half: peak-to-peak of each and the largest difference
    relative to the native peak-to-peak; and the largest difference over the first tenth of the run
    (relative to the same peak-to-peak), the co-simulation error before a chaotic motion could
    separate the two orbits. Co-simulation run folders go to ``fmu_check/<i>/`` (replaced each time).
    A point the FMU co-simulation refuses (``refused``: the scenario or its folder) or does not finish
    (``failed``, ``interrupted``) is recorded with its ``message``, the reason the report prints. The
    units' log messages of a check run (at the default log level, :mod:`gearcosim.cosim.unit_log`) are
    its ``unit_messages`` (the manifest notes' form), which ``gearcosim run`` prints for a sweep.
    """
    t0 = time.perf_counter()
    idx = np.unique(np.linspace(0, len(spec.values) - 1, spec.fmu_check_points + 2).round().astype(int)[1:-1])
    case = SweepSpec.case_parameters(spec.cases[0])
    rows = []
    for j, i in enumerate(idx):
        value = spec.values[i]
        settings = {**case, spec.parameter: float(value)}
        eng = native_engine(native_setup(spec), settings)
        spp = spec.analysis.steps_per_period
        nat = simulate(eng.system, n_mesh_periods, spp, record_every=1)
        overrides = [f"{k}={v!r}" for k, v in case.items()] + [
            f"{spec.parameter}={float(value)!r}",
            f"time.n_mesh_periods={float(n_mesh_periods)!r}",
        ]
        row = {"case": SweepSpec.case_label(spec.cases[0]), "value": value, "n_mesh_periods": n_mesh_periods}
        try:
            sc = scenario_from_data(spec.base, overrides, backend="fmu")
        except ScenarioError as exc:  # the FMU backend refuses what the native engine takes
            rows.append({**row, "status": "refused", "message": _one_line(exc)})
            continue
        if "gear.x_p" not in sc.outputs:
            return {"status": "not run", "reason": "the scenario's outputs.variables must include gear.x_p"}
        try:
            res = run_scenario(sc, out / "fmu_check" / f"{j}", progress=False, figures=False, overwrite=True)
        except RunFolderError as exc:
            rows.append({**row, "status": "refused", "message": _one_line(exc)})
            continue
        if res.unit_messages:  # the units' log (unit, status, category, time): shown by the command line
            row["unit_messages"] = [m.note() for m in res.unit_messages]
        if res.status != "complete":  # failed or interrupted: say why, compare nothing
            rows.append({**row, "status": res.status, "message": _one_line(res.message or "no message")})
            continue
        tf = res.arrays["t"]
        xf = res.arrays["values"][:, res.names.index("gear.x_p")]
        half = tf >= tf[-1] / 2
        xn = np.interp(tf[half], nat.t, nat.y[:, 0])
        ptp_n, ptp_f = float(np.ptp(xn)), float(np.ptp(xf[half]))
        early = tf <= tf[-1] / 10  # before a chaotic motion could separate the two orbits
        d_early = float(np.max(np.abs(xf[early] - np.interp(tf[early], nat.t, nat.y[:, 0]))))
        rows.append(
            {
                **row,
                "status": res.status,
                "ptp_native": ptp_n,
                "ptp_fmu": ptp_f,
                "ptp_rel_diff": abs(ptp_f - ptp_n) / ptp_n if ptp_n > 0 else None,
                "max_diff_rel_ptp": float(np.max(np.abs(xf[half] - xn)) / ptp_n) if ptp_n > 0 else None,
                "max_diff_rel_ptp_first_tenth": d_early / ptp_n if ptp_n > 0 else None,
            }
        )
    return {"status": "done", "points": rows, "seconds": time.perf_counter() - t0}


def _one_line(message: object) -> str:
    """A failure's message on one line (a table cell of the report), at most 300 characters."""
    text = " ".join(str(message).split())
    return text if len(text) <= 300 else text[:297] + "..."
