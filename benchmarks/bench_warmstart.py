"""Warm start of the native engine: a short native run and a sweep worker's first point, each in a new
process, against the cost of starting the command line at all.

Run: ``.venv/bin/python -m benchmarks warmstart``. One run times, each in a fresh subprocess, after one
warm-up of each (which fills numba's disk cache if a source changed since the last run):

- ``help``: ``gearcosim --help`` (the interpreter, the imports of the command line, argparse);
- ``floor``: numpy and numba imported and one trivial cached kernel loaded and called (:data:`FLOOR_SCRIPT`),
  what any process that runs a compiled kernel pays before its own work;
- ``native``: ``gearcosim run scenarios/quickstart.toml --backend native`` over ``N_PERIODS`` mesh
  periods, no figures, no progress bar (validation, the run, the NetCDF/CSV files and manifest);
- ``point``: the first point of a sweep worker: a new process builds the study's sweep
  (``scenarios/paper_boss_thickness.toml``, its analysis settings) and computes one point
  (:func:`gearcosim.study.native_point`, what a pool worker does first); the point's own time is
  reported beside the process's.

Interleaved, ``REPEATS`` times each, medians of the wall time and, beside them, of the CPU time (user +
system, which the load of the shared machine does not stretch); the ratios ``native / help`` of both
(goal <= 2.0: compiling no kernel, the run costs at most one more start of the command line), of
``floor / help`` (above 2.0 the goal is out of reach of any process with a numba kernel) and of
``native / floor`` (what gearcosim adds to that floor: validation, units, the run, its files), and the
point's time (goal < 3 s).
Before the native kernels were cached (issue 23) every process compiled them: 16.0 s against 2.2 s
(ratio 7.3) and a first point of 34 s. Writes ``benchmarks/results/warmstart.json``.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
STUDY = REPO / "scenarios" / "paper_boss_thickness.toml"
GEARCOSIM = Path(sys.executable).with_name("gearcosim")
N_PERIODS = 10
REPEATS = 5
#: A sweep worker's first point, in a fresh interpreter: prints the point's own seconds.
POINT_SCRIPT = """
import sys, time, tomllib
from pathlib import Path
from gearcosim.study import load_sweep, native_point
data = tomllib.loads(Path(sys.argv[1]).read_text())
spec = load_sweep(data["sweep"], base=data)
t = time.perf_counter()
native_point(spec, spec.cases[0], spec.values[0], None)
print(time.perf_counter() - t)
"""

#: The floor of any process that runs a compiled kernel: numpy and numba imported and one trivial
#: ``cache=True`` function loaded from numba's disk cache and called (numba's first cache load starts
#: LLVM). A native run cannot start faster than this, whatever gearcosim does.
FLOOR_SCRIPT = """
import numpy as np, numba
@numba.njit(cache=True)
def gearcosim_warmstart_floor(x):
    return x.sum()
gearcosim_warmstart_floor(np.zeros(3))
"""


def _children_cpu() -> float:
    """CPU time (user + system, s) of every finished child process so far."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _timed(cmd: list[str]) -> tuple[float, float, str]:
    """Wall time and CPU time (s) of a subprocess and its standard output; fails on a non-zero exit.

    The CPU time (user + system of the process and its children) is what the machine's load does not
    stretch: on the shared 2-core machine a process waits for a core as long as it computes.
    """
    cpu = _children_cpu()
    t = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    wall = time.perf_counter() - t
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {out.returncode}:\n{out.stderr[-2000:]}")
    return wall, _children_cpu() - cpu, out.stdout


def _commands(tmp: Path) -> dict[str, list[str]]:
    native = [
        str(GEARCOSIM),
        "run",
        str(QUICKSTART),
        "--backend",
        "native",
        "--set",
        f"time.n_mesh_periods={N_PERIODS}",
        "--out",
        str(tmp / "native"),
        "--overwrite",
        "--no-progress",
        "--no-figures",
    ]
    return {
        "help": [str(GEARCOSIM), "--help"],
        "floor": [sys.executable, str(tmp / "floor.py")],
        "native": native,
        "point": [sys.executable, "-c", POINT_SCRIPT, str(STUDY)],
    }


def main() -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="bench_warmstart_"))
    try:
        cmds = _commands(tmp)
        (tmp / "floor.py").write_text(FLOOR_SCRIPT)  # a file: numba caches functions of files only
        for cmd in cmds.values():  # warm-up: numba's disk cache filled, the OS's file cache warm
            _timed(cmd)
        walls: dict[str, list[float]] = {k: [] for k in cmds}
        cpus: dict[str, list[float]] = {k: [] for k in cmds}
        point_s: list[float] = []
        for _ in range(REPEATS):  # interleaved so drifting machine load hits every command alike
            for name, cmd in cmds.items():
                wall, cpu, stdout = _timed(cmd)
                walls[name].append(wall)
                cpus[name].append(cpu)
                if name == "point":
                    point_s.append(float(stdout.strip().splitlines()[-1]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in walls.items()}
    med_cpu = {k: statistics.median(v) for k, v in cpus.items()}
    out = {
        "scenario": str(QUICKSTART.relative_to(REPO)),
        "mesh_periods": N_PERIODS,
        "sweep_scenario": str(STUDY.relative_to(REPO)),
        "repeats": REPEATS,
        "median_s": med,
        "ratio_native_to_help": med["native"] / med["help"],
        "cpu_median_s": med_cpu,
        "ratio_native_to_help_cpu": med_cpu["native"] / med_cpu["help"],
        "ratio_goal": 2.0,
        "ratio_floor_to_help": med["floor"] / med["help"],
        "ratio_native_to_floor": med["native"] / med["floor"],
        "first_point_s": statistics.median(point_s),
        "first_point_process_s": med["point"],
        "first_point_goal_s": 3.0,
        "samples_s": {**walls, "first_point": point_s},
        "cpu_samples_s": cpus,
        "load_average_1_5_15_min": list(os.getloadavg()),  # a shared machine: the ratio is the figure
        "machine": platform.platform(),
        "python": platform.python_version(),
    }
    print(f"warm start, medians of {REPEATS} fresh processes each (after one warm-up), wall and CPU time:")
    print(f"  gearcosim --help                 {med['help']:6.2f} s   cpu {med_cpu['help']:5.2f} s")
    print(
        f"  numpy + numba + one cached kernel {med['floor']:6.2f} s   cpu {med_cpu['floor']:5.2f} s   "
        f"x{out['ratio_floor_to_help']:.2f} of --help (the floor of any native run)"
    )
    print(
        f"  native quickstart, {N_PERIODS} periods    {med['native']:6.2f} s   "
        f"cpu {med_cpu['native']:5.2f} s   x{out['ratio_native_to_help']:.2f} of --help "
        f"(cpu x{out['ratio_native_to_help_cpu']:.2f}; goal <= 2.0)"
    )
    print(
        f"  sweep worker's first point       {out['first_point_s']:6.2f} s   (goal < 3 s; the whole process "
        f"{med['point']:.2f} s)"
    )
    res = REPO / "benchmarks" / "results"
    res.mkdir(parents=True, exist_ok=True)
    (res / "warmstart.json").write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
