"""The whole boss-thickness study as a user runs it, and a profile of one of its points.

Run: ``.venv/bin/python -m benchmarks study`` (about 9 minutes on the idle 2-core machine). Two parts:

- ``study``: ``gearcosim run scenarios/paper_boss_thickness.toml`` in a fresh process, as the README
  gives it (1086 native points on the scenario's 2 local workers, then the report: its figures, the
  sensitivity sweeps and the FMU cross-check). Recorded from the run's own ``sweep.json``: the sweep's
  wall time and points per second (goal >= 1.9 on 2 workers), the whole study with its report (goal
  < 600 s), and the process's wall time around it; the load average before and after says whether the
  machine was idle (a shared machine: a run under load is slower by the load, not by the code).
- ``profile``: where a point's time goes: one warm point of the study (h_boss = 0.20 mm, 7600 rpm,
  from the static equilibrium) under :mod:`cProfile`, three times after one unprofiled call; the
  cumulative time of each stage (the compiled state loop over the transient and the record, the
  Lyapunov run, the engine's set-up, the measures) as a share of the point.

``python -m benchmarks.bench_study --from OUT [--process-seconds S]`` records a study run already
made into ``OUT`` (its ``sweep.json``) instead of running one. Writes ``benchmarks/results/study.json``.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import platform
import pstats
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
STUDY = REPO / "scenarios" / "paper_boss_thickness.toml"
GEARCOSIM = Path(sys.executable).with_name("gearcosim")
OUT = REPO / "benchmarks" / "results" / "study.json"
#: The profiled point: case index (h_boss = 0.20 mm) and speed (rpm).
PROFILE_CASE, PROFILE_RPM = 1, 7600.0
#: Stages of a point: label -> (file suffix, function name) of the profiled call that is the stage.
STAGES = {
    "state loop (transient + record)": ("native/kernels.py", "state_loop"),
    "Lyapunov (Benettin)": ("native/kernels.py", "benettin_loop"),
    "engine set-up (units, surrogates)": ("study/points.py", "native_engine"),
    "0-1 test": ("analysis/measures.py", "zero_one_test"),
    "order spectrum": ("analysis/spectra.py", "order_spectrum"),
}


def record_study(
    out_dir: Path, process_seconds: float | None, loads: tuple[list[float], list[float]] | None
) -> dict:
    """The figures of a finished study run in ``out_dir`` (its ``sweep.json``); ``loads``: the load
    averages (1, 5, 15 min) just before and just after it, None where not measured."""
    sweep = json.loads((out_dir / "sweep.json").read_text())
    return {
        "points": sweep["computed"],
        "workers": sweep["workers"],
        "sweep_wall_s": sweep["wall_seconds"],
        "points_per_s": sweep["computed"] / sweep["wall_seconds"],
        "points_per_s_goal": 1.9,
        "point_seconds_total": sweep["point_seconds_total"],
        "study_with_report_s": sweep["wall_seconds_with_report"],
        "study_goal_s": 600.0,
        "process_wall_s": process_seconds,
        "failed": sweep["failed"],
        "revision": sweep["runs"][-1]["git"],
        "started": sweep["runs"][-1]["started"],
        "load_average_before_1_5_15_min": loads[0] if loads else None,
        "load_average_after_1_5_15_min": loads[1] if loads else None,
    }


def run_study() -> dict:
    """``gearcosim run`` of the study in a fresh process, into a temporary folder."""
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    try:
        load = list(os.getloadavg())
        t = time.perf_counter()
        cmd = [str(GEARCOSIM), "run", str(STUDY), "--out", str(tmp / "study"), "--no-progress"]
        subprocess.run(cmd, check=True, cwd=REPO, capture_output=True)
        seconds = time.perf_counter() - t
        return record_study(tmp / "study", seconds, (load, list(os.getloadavg())))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def profile_point(repeats: int = 3) -> dict:
    """Cumulative seconds of each stage of one warm study point, and their shares of the point."""
    from gearcosim.study import load_sweep, native_point

    data = tomllib.loads(STUDY.read_text())
    spec = load_sweep(data["sweep"], base=data)
    case = spec.cases[PROFILE_CASE]
    native_point(spec, case, PROFILE_RPM, None)  # kernels loaded, caches warm
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(repeats):
        native_point(spec, case, PROFILE_RPM, None)
    prof.disable()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    cumulative: dict[tuple[str, str], float] = {}
    for (file, _line, func), (_cc, _nc, _tt, ct, _callers) in stats.items():
        key = (file.replace(os.sep, "/"), func)
        cumulative[key] = cumulative.get(key, 0.0) + ct
    total = sum(ct for (f, fn), ct in cumulative.items() if fn == "native_point" and f.endswith("points.py"))
    seconds = {
        label: sum(ct for (f, fn), ct in cumulative.items() if fn == func and f.endswith(suffix)) / repeats
        for label, (suffix, func) in STAGES.items()
    }
    point_s = total / repeats
    seconds["rest (checks, bookkeeping)"] = point_s - sum(seconds.values())
    return {
        "case": dict(case).get("label", str(PROFILE_CASE)),
        "speed_rpm": PROFILE_RPM,
        "repeats": repeats,
        "point_s": point_s,
        "stage_s": seconds,
        "stage_share": {k: v / point_s for k, v in seconds.items()},
    }


def _write(result: dict) -> None:
    result.update(machine=platform.platform(), cpus=os.cpu_count(), python=platform.python_version())
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    s = result["study"]
    print(
        f"study: {s['points']} points in {s['sweep_wall_s']:.0f} s ({s['points_per_s']:.2f} points/s on "
        f"{s['workers']} workers), with its report {s['study_with_report_s']:.0f} s"
    )
    p = result["profile"]
    print(f"one point ({p['speed_rpm']:.0f} rpm): {p['point_s']:.3f} s")
    for label, share in p["stage_share"].items():
        print(f"  {label:36s} {p['stage_s'][label]:6.3f} s  {100 * share:5.1f} %")
    print(f"wrote {OUT.relative_to(REPO)}")


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_study")
    parser.add_argument("--from", dest="from_dir", type=Path, help="record this finished study run")
    parser.add_argument("--process-seconds", type=float, help="its process wall time, if measured")
    args = parser.parse_args([] if argv is None else argv)
    if args.from_dir is not None:
        study = record_study(args.from_dir, args.process_seconds, None)  # loads not known
    else:
        study = run_study()
    result = {"scenario": str(STUDY.relative_to(REPO)), "study": study, "profile": profile_point()}
    _write(result)
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
