"""Continuation of the 1000-10000 rpm branch against the brute-force sweep of the same case.

Case: ``scenarios/continuation_h020.toml`` (the study's baseline, h_boss = 0.20 mm, T_p = 500 N m,
mass eccentricity off). Both run end to end as the user runs them, each in a fresh process through
the command line, one after the other on the same machine (one run each; the numba compilation and
the imports are part of both):

- ``gearcosim continue scenarios/continuation_h020.toml``: the period-1 branch over 1000-10000 rpm,
  a Floquet analysis at every point (its ``[continuation]`` table: 20 rpm first step, 100 rpm largest);
- ``gearcosim run scenarios/continuation_h020.toml``: its ``[sweep]``, the study's grid and settings
  (181 speeds x up/down, >= 500 transient + 1024 recorded mesh periods + a 256-period Lyapunov run per
  point, 2 worker processes).

The continuation's wall time is dominated by the numba compilation of the monodromy loop at its
first call; a third run, in one fresh process, first continues a 20 rpm range (compiling) and then
times the full continuation (``continuation_after_compile_s``). Also recorded: the points of each,
and how the two agree (the sweep's classes against the branch's
stability, the sweep's peak-to-peak against the branch's at the same speed). Writes
``benchmarks/results/continuation.json``. Run: ``.venv/bin/python -m benchmarks continuation``.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "continuation.json"
SCENARIO = ROOT / "scenarios" / "continuation_h020.toml"


def _cli(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gearcosim.cli", *args], check=True, env=dict(os.environ))
    return time.perf_counter() - t0


WARM = """
import sys, time, json
from gearcosim.cli import main
scenario, out = sys.argv[1], sys.argv[2]
short = ["--set", "continuation.range=[4000.0, 4020.0]", "--set", "continuation.start=4000.0",
         "--set", "continuation.step=5.0", "--set", "continuation.max_step=10.0",
         "--set", "continuation.transient_periods=10"]
main(["continue", scenario, "--out", out + "_warm", "--no-progress", "--no-figure", *short])
t0 = time.perf_counter()
main(["continue", scenario, "--out", out, "--no-progress", "--no-figure"])
print(json.dumps({"warm": time.perf_counter() - t0}))
"""


def _warm(out: Path) -> float:
    res = subprocess.run(
        [sys.executable, "-c", WARM, str(SCENARIO), str(out)],
        check=True,
        capture_output=True,
        text=True,
        env=dict(os.environ),
    )
    return float(json.loads(res.stdout.strip().splitlines()[-1])["warm"])


def _agreement(branch: dict, sweep_dir: Path) -> dict:
    import xarray as xr

    ds = xr.load_dataset(sweep_dir / "sweep.nc", engine="h5netcdf")
    pts = sorted((p for p in branch["points"] if p["period"] == branch["period"]), key=lambda p: p["value"])
    x = np.array([p["value"] for p in pts])
    ptp = np.array([p["ptp"] for p in pts])
    labels = ds["label"].values[0].ravel().astype(str)
    rel = np.abs(ds["ptp"].values[0, :, :, 0] / np.interp(ds["value"].values, x, ptp)[None, :] - 1).ravel()
    return {
        "sweep_points": int(labels.size),
        "sweep_period_1": int(np.sum(labels == "period-1")),
        "branch_points": len(pts),
        "branch_stable": int(sum(p["stable"] for p in pts)),
        "largest_abs_multiplier": float(max(p["max_abs_multiplier"] for p in pts)),
        "ptp_sweep_vs_branch_rel_median": float(np.median(rel)),
        "ptp_sweep_vs_branch_rel_max": float(np.max(rel)),
    }


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        cont, sweep = Path(tmp) / "continuation", Path(tmp) / "sweep"
        t_cont = _cli(["continue", str(SCENARIO), "--out", str(cont), "--no-progress", "--no-figure"])
        t_sweep = _cli(["run", str(SCENARIO), "--out", str(sweep), "--no-progress"])
        t_warm = _warm(Path(tmp) / "warm")
        branch = json.loads((cont / "branch.json").read_text())
        result = {
            "machine": platform.platform(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "case": "scenarios/continuation_h020.toml (h_boss 0.20 mm, 500 N m, e_p = e_g = 0), 1000-10000 "
            "rpm",
            "continuation_wall_s": t_cont,
            "continuation_points": branch["n_points"],
            "continuation_coverage": branch["coverage"],
            "continuation_after_compile_s": t_warm,
            "sweep_wall_s": t_sweep,
            "sweep_workers": 2,
            "ratio_sweep_over_continuation": t_sweep / t_cont,
            "ratio_sweep_over_continuation_after_compile": t_sweep / t_warm,
            "agreement": _agreement(branch, sweep),
            "note": "one run each, fresh processes through the CLI, numba compilation included in both; the "
            "continuation is one process, the sweep two worker processes",
        }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
