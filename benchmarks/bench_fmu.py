"""FMI overhead: one damper and one gear doStep through fmpy against the same slave called in-process.

Run: ``.venv/bin/python -m benchmarks fmu``. Both FMUs are built (if needed) into the user cache and loaded
with fmpy in this process, so the FMU runs exactly the in-process slave's code (shared ``sys.modules``)
and the difference is the FMI path: ctypes call, pythonfmu's C++ wrapper, its Python list building and
the slave's ``set_real``/``do_step``/``get_real``.

Cases: the damper with the full model, the damper with the surrogate backend (the shipped surrogate,
or, while none is shipped, one trained at start into a temporary cache on a coarse grid: the RBF
evaluation costs the same, only ``h_min`` on the grid is cheaper), the gear with 8 RK4 sub-steps.
Per communication step, each side sets the inputs, steps and reads the outputs:

- ``inprocess``: attribute writes, ``slave.do_step``, attribute reads;
- ``fmpy_buffers``: ``fmi2SetReal``/``fmi2DoStep``/``fmi2GetReal`` on ctypes arrays allocated once
  (what ``gearcosim.cosim.fmu_unit.FmuUnit`` does);
- ``fmpy_lists``: fmpy's convenience ``setReal(list)``/``getReal(list)`` (allocates per call), for
  comparison.

Repeated blocks of steps (the three variants interleaved in every repeat), medians; ratios
``fmpy / inprocess`` and the FMI overhead ``fmpy - inprocess`` against the model's own cost (the
in-process step).

Start-up (:func:`startup`): each FMU in a fresh Python host that has the dependencies but not the
project (a subprocess, ``python -S``), timed inside the host from the extraction of the FMU through
``fmi2Instantiate``, initialisation and the first ``fmi2DoStep``: the *first* fresh extraction with an
empty compile cache (``GEARCOSIM_NUMBA_CACHE``: numba compiles every kernel) against a *second* fresh
extraction, in another new process, with the cache the first left (the kernels are loaded). The two
alternate within each of ``STARTUP_REPEATS`` repeats, each repeat with a new empty cache; medians and
the ratio second/first.

Writes ``benchmarks/results/fmu.json`` (per-step rows and the start-up rows).
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import platform
import shutil
import site
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = 15
STARTUP_REPEATS = 3
STEPS = {"ErsfdDamper": 200, "Gear8Dof": 200}
H = {"ErsfdDamper": 1e-4, "Gear8Dof": 2e-5}
IO = {
    "ErsfdDamper": (
        ["x", "y", "vx", "vy"],
        ["Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer"],
    ),
    "Gear8Dof": (
        ["Fpx", "Fpy", "Fgx", "Fgy"],
        [
            "x_p",
            "y_p",
            "z_p",
            "theta_p",
            "x_g",
            "y_g",
            "z_g",
            "theta_g",
            "vx_p",
            "vy_p",
            "vz_p",
            "dtheta_p",
            "vx_g",
            "vy_g",
            "vz_g",
            "dtheta_g",
            "dte",
            "mesh_force",
            "lambda_n",
        ],
    ),
}


def _inputs(name: str, k: int) -> list[float]:
    """Input values of step k (a journal orbit at eps ~ 0.4, or damper-like forces)."""
    a = 0.37 * k
    if name == "ErsfdDamper":
        return [8e-5 * math.cos(a), 8e-5 * math.sin(a), -0.03 * math.sin(a), 0.03 * math.cos(a)]
    return [30.0 * math.cos(a), 30.0 * math.sin(a), -20.0 * math.cos(a), 10.0 * math.sin(a)]


def _interleaved_medians(blocks: dict, n: int) -> dict[str, float]:
    """Median time per step of each block; the blocks alternate within every repeat so that load from
    other processes on a shared machine affects all of them alike."""
    times: dict[str, list[float]] = {k: [] for k in blocks}
    for _ in range(REPEATS):
        for key, block in blocks.items():
            t = time.perf_counter()
            block(n)
            times[key].append((time.perf_counter() - t) / n)
    return {k: statistics.median(v) for k, v in times.items()}


def _inprocess(name: str, cls, params: dict):
    slave = cls(instance_name=f"bench_{name}")
    for key, value in params.items():
        setattr(slave, key, value)
    slave.setup_experiment(0.0, None, None)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    problems = [m.msg for m in slave.log_queue if int(m.status) >= 1]
    if problems:
        raise RuntimeError(f"{name} {params}: {problems}")
    ins, outs = IO[name]
    h = H[name]
    state = {"t": 0.0, "k": 0, "last": []}

    def block(n: int) -> None:
        for _ in range(n):
            for var, value in zip(ins, _inputs(name, state["k"]), strict=True):
                setattr(slave, var, value)
            if not slave.do_step(state["t"], h):
                raise RuntimeError(f"{name}: in-process step failed: {slave.log_queue[-1].msg}")
            state["last"] = [getattr(slave, v) for v in outs]
            state["t"] += h
            state["k"] += 1

    block(3)  # warm up (compile)
    return block, state, None


def _fmpy(name: str, unzipdir: str, buffers: bool, params: dict):
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(unzipdir)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=f"bench_{name}_{'buf' if buffers else 'list'}",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for key, value in params.items():
        v = next(v for v in md.modelVariables if v.name == key)
        {"Real": fmu.setReal, "Integer": fmu.setInteger, "String": fmu.setString}[v.type]([vr[key]], [value])
    fmu.exitInitializationMode()
    ins, outs = IO[name]
    h = H[name]
    vr_in_list = [vr[v] for v in ins]
    vr_out_list = [vr[v] for v in outs]
    vr_in = (ctypes.c_uint32 * len(ins))(*vr_in_list)
    vr_out = (ctypes.c_uint32 * len(outs))(*vr_out_list)
    u = (ctypes.c_double * len(ins))()
    y = (ctypes.c_double * len(outs))()
    comp = fmu.component
    set_real, get_real, do_step = fmu.fmi2SetReal, fmu.fmi2GetReal, fmu.fmi2DoStep
    state = {"t": 0.0, "k": 0, "last": []}

    def block_buffers(n: int) -> None:
        for _ in range(n):
            u[:] = _inputs(name, state["k"])
            set_real(comp, vr_in, len(ins), u)
            do_step(comp, state["t"], h, 1)
            get_real(comp, vr_out, len(outs), y)
            state["t"] += h
            state["k"] += 1
        state["last"] = list(y)

    def block_lists(n: int) -> None:
        for _ in range(n):
            fmu.setReal(vr_in_list, _inputs(name, state["k"]))
            fmu.doStep(state["t"], h)
            state["last"] = fmu.getReal(vr_out_list)
            state["t"] += h
            state["k"] += 1

    block = block_buffers if buffers else block_lists
    block(3)

    def close() -> None:
        fmu.terminate()
        fmu.fmi2FreeInstance(fmu.component)  # library kept loaded: docs/fmus.md, known issues

    return block, state, close


def _surrogate_case() -> tuple[str, dict]:
    """The surrogate backend: the shipped file for the defaults, else one trained now into a temporary
    cache (coarse grid 8 x 4, small training set: same evaluation cost per call, shape of the RBF
    window aside)."""

    from ersfd import ERSFDParams, Grid, surrogate

    if surrogate.shipped_path(0.20e-3, "pi").exists():
        return "surrogate (shipped, default grid)", {"backend": "surrogate"}
    os.environ["GEARCOSIM_CACHE"] = tempfile.mkdtemp(prefix="bench_fmu_cache_")
    spec = surrogate.TrainSpec(
        n_eps=8, n_b=5, n_phi=16, n_val_pos=4, n_val_dir=3, widths=(1.7,), taus=(1e-9,)
    )
    surrogate.for_params(ERSFDParams(), film="pi", grid=Grid(8, 4), retrain=True, spec=spec)
    return "surrogate (trained here, grid 8x4)", {"backend": "surrogate", "n_theta": 8, "n_z": 4}


_STARTUP_CHILD = """
import json, sys, time
t0 = time.perf_counter()
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path, name = sys.argv[1], sys.argv[2]
t1 = time.perf_counter()
d = extract(path)
md = read_model_description(d)
t2 = time.perf_counter()
f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=name, instanceName="startup")
f.instantiate()
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
f.exitInitializationMode()
vr = {v.name: v.valueReference for v in md.modelVariables}
ins = [v.name for v in md.modelVariables if v.causality == "input"]
f.setReal([vr[n] for n in ins], [1e-5 * (k + 1) for k in range(len(ins))])
f.doStep(0.0, 1e-5)
t3 = time.perf_counter()
out = f.getReal([vr[v.name] for v in md.modelVariables if v.causality == "output"][:2])
print("STARTUP " + json.dumps({"fmpy_import_s": t1 - t0, "extract_s": t2 - t1, "first_step_s": t3 - t2,
                               "outputs": out}))
"""


def _startup_run(fmu: Path, name: str, cache: Path) -> dict:
    """One fresh host (subprocess) loading ``fmu``: times in the host; see the module docstring."""

    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "GEARCOSIM", "NUMBA"))}
    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages())  # no .pth: not the project
    env["GEARCOSIM_NUMBA_CACHE"] = str(cache)
    r = subprocess.run(
        [sys.executable, "-S", "-c", _STARTUP_CHILD, str(fmu), name],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    if r.returncode != 0:
        raise RuntimeError(f"start-up run of {name} failed (rc {r.returncode}): {r.stderr[-2000:]}")
    line = next(x for x in r.stdout.splitlines() if x.startswith("STARTUP "))
    return json.loads(line[len("STARTUP ") :])


def startup(fmus: dict[str, Path]) -> list[dict]:
    """First step of a first and a second fresh extraction (cold and warm compile cache), per FMU."""

    rows = []
    print(f"{'FMU':12} {'first extraction [s]':>21} {'second extraction [s]':>22} {'second/first':>13}")
    for name, fmu in fmus.items():
        first, second, same = [], [], True
        for _ in range(STARTUP_REPEATS):
            cache = Path(tempfile.mkdtemp(prefix="bench_fmu_numba_"))
            try:
                cold = _startup_run(fmu, name, cache)
                warm = _startup_run(fmu, name, cache)
            finally:
                shutil.rmtree(cache, ignore_errors=True)
            first.append(cold["first_step_s"])
            second.append(warm["first_step_s"])
            same = same and cold["outputs"] == warm["outputs"]
        row = {
            "fmu": name,
            "repeats": STARTUP_REPEATS,
            "first_extraction_first_step_s": statistics.median(first),
            "second_extraction_first_step_s": statistics.median(second),
            "ratio_second_over_first": statistics.median(second) / statistics.median(first),
            "first_all_s": first,
            "second_all_s": second,
            "same_outputs": same,
        }
        rows.append(row)
        t1, t2 = row["first_extraction_first_step_s"], row["second_extraction_first_step_s"]
        print(
            f"{name:12} {t1:21.2f} {t2:22.2f} {row['ratio_second_over_first']:13.3f}"
            + ("" if same else "  OUTPUTS DIFFER")
        )
    return rows


def main() -> dict:
    """Run the benchmark, print a table and write ``benchmarks/results/fmu.json``."""
    from fmpy import extract
    from gearcosim.builtin import build_all
    from gearcosim.builtin.catalog import REPO_ROOT

    for sub in ("ersfd_damper", "gear_8dof"):
        path = str(REPO_ROOT / "fmus" / sub)
        if path not in sys.path:
            sys.path.append(path)
    from ersfd_damper_slave import ErsfdDamper
    from gear_8dof_slave import Gear8Dof

    fmus = build_all()
    cases = [
        ("ErsfdDamper", ErsfdDamper, "full model, default grid", {"backend": "full"}),
        ("ErsfdDamper", ErsfdDamper, *_surrogate_case()),
        ("Gear8Dof", Gear8Dof, "8 RK4 sub-steps", {}),
    ]
    rows = []
    print(
        f"{'FMU':12} {'case':34} {'in-process [us]':>16} {'fmpy buffers [us]':>18} {'ratio':>6} "
        f"{'overhead/model':>15} {'fmpy lists [us]':>16} {'ratio':>6}"
    )
    unzipped = {name: extract(str(path)) for name, path in fmus.items()}
    for name, cls, label, params in cases:
        unzipdir = unzipped[name]
        runners = {
            "in": _inprocess(name, cls, params),
            "buf": _fmpy(name, unzipdir, True, params),
            "list": _fmpy(name, unzipdir, False, params),
        }
        try:
            med = _interleaved_medians({k: r[0] for k, r in runners.items()}, STEPS[name])
        finally:
            for _, _, close in runners.values():
                if close is not None:
                    close()
        t_in, t_buf, t_list = med["in"], med["buf"], med["list"]
        last = {k: r[1]["last"] for k, r in runners.items()}
        same = last["in"] == last["buf"] == last["list"]
        row = {
            "fmu": name,
            "case": label,
            "parameters": params,
            "steps_per_block": STEPS[name],
            "repeats": REPEATS,
            "inprocess_s": t_in,
            "fmpy_buffers_s": t_buf,
            "fmpy_lists_s": t_list,
            "ratio_buffers": t_buf / t_in,
            "ratio_lists": t_list / t_in,
            "overhead_buffers_s": t_buf - t_in,
            "overhead_over_model": (t_buf - t_in) / t_in,
            "same_outputs": same,
        }
        rows.append(row)
        print(
            f"{name:12} {label:34} {t_in * 1e6:16.1f} {t_buf * 1e6:18.1f} {row['ratio_buffers']:6.2f} "
            f"{row['overhead_over_model']:15.2f} {t_list * 1e6:16.1f} {row['ratio_lists']:6.2f}"
            + ("" if same else "  OUTPUTS DIFFER")
        )
    print("start-up: first fmi2DoStep of a fresh extraction in a fresh Python host")
    startup_rows = startup(fmus)
    result = {
        "benchmark": "fmu",
        "python": sys.version.split()[0],
        "machine": platform.machine(),
        "load_average_1_5_15_min": list(os.getloadavg()),  # other jobs on the machine, at the end
        "cpus": os.cpu_count(),
        "rows": rows,
        "startup": startup_rows,
    }
    out = Path(__file__).parent / "results" / "fmu.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(result, indent=2))
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
