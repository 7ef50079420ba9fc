"""Study points per second in the two support topologies (issue #16): parallel against series.

The throughput slice of ``bench_sweep`` (h_boss 0.15 and 0.20 mm x up/down, 3 speeds 50 rpm apart:
4 chains, 12 real study points with the study's analysis settings, native engine, one worker) is run
from ``scenarios/paper_boss_thickness.toml`` (parallel, 16 states) and
``scenarios/paper_boss_thickness_series.toml`` (series, 24 states, ``journal_force = "total"``),
interleaved, and the medians of the repeats are compared. Throughput = points / wall time of the whole
``run_sweep``. The kernels of both topologies are compiled before the first timed run.

Writes ``benchmarks/results/topology.json``. Run: ``.venv/bin/python -m benchmarks topology``.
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

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "topology.json"
STUDIES = {
    "parallel": ROOT / "scenarios" / "paper_boss_thickness.toml",
    "series": ROOT / "scenarios" / "paper_boss_thickness_series.toml",
}
SPEEDS = [7450.0, 7500.0, 7550.0]


def _data(path: Path) -> dict:
    data = tomllib.loads(path.read_text())
    sw = data["sweep"]
    sw["values"] = SPEEDS
    sw["cases"] = sw["cases"][:2]
    sw["workers"] = 1
    sw["fmu_check_points"] = 0
    sw.pop("report", None)
    return data


def throughput(repeats: int = 3) -> dict:
    """Median points per second of each topology (interleaved repeats) and their ratio."""
    from gearcosim.study import load_sweep, native_point, run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench_topology_"))
    try:
        for path in STUDIES.values():  # compile both kernels' loops first
            d = _data(path)
            spec = load_sweep(d["sweep"], base=d)
            native_point(spec, spec.cases[0], SPEEDS[0], None)
        res: dict[str, list[float]] = {k: [] for k in STUDIES}
        n = 0
        for r in range(repeats):
            for name, path in STUDIES.items():
                d = _data(path)
                t0 = time.perf_counter()
                s = run_sweep(
                    load_sweep(d["sweep"], base=d), tmp / f"{name}_{r}", executor="serial", progress=False
                )
                n = s["computed"]
                res[name].append(n / (time.perf_counter() - t0))
        med = {k: statistics.median(v) for k, v in res.items()}
        return {
            "points": n,
            "speeds_rpm": SPEEDS,
            "points_per_s": med,
            "series_over_parallel": med["series"] / med["parallel"],
            "samples": res,
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main() -> dict:
    out = {"machine": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()}
    out["throughput"] = t = throughput()
    print(
        f"study points, 1 worker: parallel {t['points_per_s']['parallel']:.3f} pt/s, series "
        f"{t['points_per_s']['series']:.3f} pt/s, series / parallel {t['series_over_parallel']:.2f}"
    )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
