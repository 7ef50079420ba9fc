"""The standalone C damper FMU against the pythonfmu damper FMU: one step, and the quickstart through each.

Run: ``.venv/bin/python -m benchmarks standalone``. Builds the FMUs (if stale) into ``build/fmus`` and
extracts them once into ``build/bench_standalone`` (the pythonfmu damper keeps its numba cache there).
Both dampers run their shipped surrogate (backend ``surrogate``, h_boss = 0.20 mm, pi film, default grid)
and see the same journal orbit (eps ~ 0.4). Three measurements:

1. **fmpy, raw functions**: per step ``fmi2SetReal`` (4 inputs), ``fmi2DoStep``, ``fmi2GetReal`` (9
   outputs) on ctypes arrays allocated once, in this Python process, two ways:
   ``fmi2_methods`` = fmpy's ``FMU2Slave.fmi2SetReal`` etc. (what ``gearcosim.cosim.FmuUnit`` calls: a
   Python method, fmpy's status check, the ctypes call), and ``ctypes_direct`` = the ctypes function
   objects fmpy loaded (``fmu._functions``), called directly. Also the **floor** of that path: the same
   loop with the doStep replaced by a one-value ``fmi2GetReal`` (three ctypes calls, no model work), so
   ``pythonfmu / floor`` is the largest ratio any FMU could reach here and ``(pythonfmu - floor) /
   (standalone - floor)`` the ratio of what the two FMUs themselves cost.
2. **C host** (``benchmarks/c_host_bench.c``, compiled here): the same three calls from C, both FMUs in
   one process (libpython preloaded for the pythonfmu one, docs/fmus.md).
3. **quickstart**: ``scenarios/quickstart.toml`` (pythonfmu dampers) and ``scenarios/standalone_damper.toml``
   (standalone dampers), backend ``fmu``, 100 mesh periods (3200 steps), figures off; the wall time of the
   stepping (manifest ``timings.simulate_s``) and the time spent in the two dampers (``in_units_s``).

Every measurement interleaves the two FMUs within each repeat (a block of one, then of the other, so that
load from other processes on a shared machine affects both alike) and reports medians and the ratio
python / standalone. Writes ``benchmarks/results/standalone.json``.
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
import sysconfig
import tempfile
import time
from pathlib import Path

REPEATS = 15
STEPS = 2000  # steps per block (fmpy and C host)
RUN_REPEATS = 3
RUN_OVERRIDES = ["time.n_mesh_periods=100", "outputs.figures=false", "outputs.csv=false"]
INPUTS = ("x", "y", "vx", "vy")
OUTPUTS = ("Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer")
PAIR = ("ErsfdDamperStandalone", "ErsfdDamper")


def _fmpy_runner(unzipdir: Path, how: str):
    """A block runner of set + doStep + get through fmpy on preallocated ctypes arrays. ``how``:
    ``fmi2_methods`` (fmpy's ``FMU2Slave.fmi2SetReal`` ...), ``ctypes_direct`` (the ctypes functions fmpy
    loaded), or ``floor``: ``ctypes_direct`` with the doStep replaced by a one-value ``fmi2GetReal``, the
    cost of three such calls without any model work (what no FMU can go below on this path)."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(unzipdir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=str(unzipdir),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=f"bench_{how}",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([vr["backend"]], ["surrogate"])
    fmu.exitInitializationMode()
    vr_in = (ctypes.c_uint32 * 4)(*(vr[n] for n in INPUTS))
    vr_out = (ctypes.c_uint32 * 9)(*(vr[n] for n in OUTPUTS))
    vr_one = (ctypes.c_uint32 * 1)(vr["Fx"])
    u, y, y1 = (ctypes.c_double * 4)(), (ctypes.c_double * 9)(), (ctypes.c_double * 1)()
    comp = fmu.component
    if how == "fmi2_methods":
        set_real, do_step, get_real = fmu.fmi2SetReal, fmu.fmi2DoStep, fmu.fmi2GetReal
    else:
        f = fmu._functions  # the ctypes function objects (argtypes set by fmpy)
        set_real, do_step, get_real = f["fmi2SetReal"], f["fmi2DoStep"], f["fmi2GetReal"]
    state = {"t": 0.0, "k": 0, "last": []}

    def block(n: int) -> None:
        t, k = state["t"], state["k"]
        for _ in range(n):
            a = 0.37 * k
            u[0], u[1], u[2], u[3] = (
                8e-5 * math.cos(a),
                8e-5 * math.sin(a),
                -0.03 * math.sin(a),
                0.03 * math.cos(a),
            )
            if set_real(comp, vr_in, 4, u) or do_step(comp, t, 1e-4, 1) or get_real(comp, vr_out, 9, y):
                raise RuntimeError(f"{unzipdir.name}: an FMI call failed at step {k}")
            t += 1e-4
            k += 1
        state.update(t=t, k=k, last=list(y))

    def floor(n: int) -> None:
        for k in range(n):
            a = 0.37 * k
            u[0], u[1], u[2], u[3] = (
                8e-5 * math.cos(a),
                8e-5 * math.sin(a),
                -0.03 * math.sin(a),
                0.03 * math.cos(a),
            )
            set_real(comp, vr_in, 4, u)
            get_real(comp, vr_one, 1, y1)
            get_real(comp, vr_out, 9, y)

    run = floor if how == "floor" else block
    run(20)  # warm up

    def close() -> None:
        fmu.fmi2FreeInstance(fmu.component)  # library kept loaded: docs/fmus.md, known issues

    return run, state, close


def _interleaved(blocks: dict, n: int, repeats: int) -> dict[str, list[float]]:
    times: dict[str, list[float]] = {k: [] for k in blocks}
    for _ in range(repeats):
        for key, block in blocks.items():
            t = time.perf_counter()
            block(n)
            times[key].append((time.perf_counter() - t) / n)
    return times


def bench_fmpy(unzipped: dict[str, Path]) -> dict:
    """Measurement 1: both ways of calling and the floor, all five runners interleaved in every repeat."""
    keys = [(how, name) for how in ("fmi2_methods", "ctypes_direct") for name in PAIR]
    keys.append(("floor", PAIR[0]))
    runners = {k: _fmpy_runner(unzipped[k[1]], k[0]) for k in keys}
    try:
        times = _interleaved({k: r[0] for k, r in runners.items()}, STEPS, REPEATS)
    finally:
        for _, _, close in runners.values():
            close()
    floor = statistics.median(times[("floor", PAIR[0])])
    out: dict = {"floor_us": floor * 1e6, "floor_blocks_us": [t * 1e6 for t in times[("floor", PAIR[0])]]}
    for how in ("fmi2_methods", "ctypes_direct"):
        med = {name: statistics.median(times[(how, name)]) for name in PAIR}
        last = {name: runners[(how, name)][1]["last"] for name in PAIR}
        scale = max(abs(v) for v in last["ErsfdDamper"][:2])
        agree = max(abs(a - b) for a, b in zip(last[PAIR[0]], last[PAIR[1]], strict=True)) / scale
        out[how] = {
            "standalone_us": med[PAIR[0]] * 1e6,
            "pythonfmu_us": med[PAIR[1]] * 1e6,
            "ratio": med[PAIR[1]] / med[PAIR[0]],
            "last_outputs_max_rel_difference": agree,
            "blocks_us": {name: [t * 1e6 for t in times[(how, name)]] for name in PAIR},
        }
        if how == "ctypes_direct":  # the floor is measured on this path
            net = med[PAIR[0]] - floor  # the standalone FMU's own work; None within the floor's noise
            out[how]["ratio_net_of_floor"] = (med[PAIR[1]] - floor) / net if net > 0.1 * floor else None
            out[how]["ratio_ceiling"] = med[PAIR[1]] / floor
    return out


def _libpython_env() -> dict[str, str] | None:
    lib = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    if not lib.is_file():
        return None
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "LD_PRELOAD", "VIRTUAL_ENV"))}
    env.update(
        LD_PRELOAD=str(lib),
        PYTHONHOME=sys.base_prefix,
        PYTHONPATH=os.pathsep.join(site.getsitepackages()),
        PYTHONNOUSERSITE="1",
    )
    return env


def bench_c_host(unzipped: dict[str, Path], workdir: Path) -> dict:
    """Measurement 2."""
    import fmpy
    from fmpy import read_model_description

    cc = shutil.which("cc") or shutil.which("gcc")
    env = _libpython_env()
    if cc is None or env is None:
        return {"skipped": "no C compiler" if cc is None else "this Python has no shared libpython"}
    exe = workdir / "c_host_bench"
    src = Path(__file__).with_name("c_host_bench.c")
    subprocess.run(
        [cc, "-O2", "-o", str(exe), str(src), f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl", "-lm"],
        check=True,
    )
    specs = []
    for name in PAIR:
        vr = {v.name: v.valueReference for v in read_model_description(str(unzipped[name])).modelVariables}
        specs.append(",".join([str(unzipped[name]), name, *(str(vr[n]) for n in (*INPUTS, *OUTPUTS))]))
    r = subprocess.run(
        [str(exe), str(STEPS), str(REPEATS), *specs], capture_output=True, text=True, env=env, timeout=1800
    )
    if r.returncode != 0:
        raise RuntimeError(f"c_host_bench failed ({r.returncode}): {r.stderr[-2000:]}")
    blocks: dict[int, list[float]] = {0: [], 1: []}
    last = {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if parts[0] == "block":
            blocks[int(parts[1])].append(float(parts[2]) / 1e3)
        elif parts[0] == "last":
            last[int(parts[1])] = (float(parts[2]), float(parts[3]))
    med = {i: statistics.median(v) for i, v in blocks.items()}
    scale = max(abs(v) for v in last[1])
    return {
        "standalone_us": med[0],
        "pythonfmu_us": med[1],
        "ratio": med[1] / med[0],
        "last_forces_max_rel_difference": max(abs(a - b) for a, b in zip(last[0], last[1], strict=True))
        / scale,
        "blocks_us": {PAIR[i]: v for i, v in blocks.items()},
    }


def bench_quickstart(workdir: Path) -> dict:
    """Measurement 3."""
    from gearcosim.builtin.catalog import REPO_ROOT
    from gearcosim.run import read_manifest, run_scenario
    from gearcosim.scenario import load_scenario

    files = {
        "pythonfmu": REPO_ROOT / "scenarios" / "quickstart.toml",
        "standalone": REPO_ROOT / "scenarios" / "standalone_damper.toml",
    }
    rows: dict[str, list[dict]] = {k: [] for k in files}
    for rep in range(RUN_REPEATS):
        for key, path in files.items():
            s = load_scenario(path, RUN_OVERRIDES, backend="fmu")
            out = run_scenario(s, workdir / f"{key}_{rep}", progress=False)
            if out.status != "complete":
                raise RuntimeError(f"{path.name}: {out.status}")
            t = read_manifest(out.folder)["timings"]
            rows[key].append(
                {
                    "simulate_s": t["simulate_s"],
                    "dampers_s": t["in_units_s"]["damper_p"] + t["in_units_s"]["damper_g"],
                    "gear_s": t["in_units_s"]["gear"],
                }
            )
    med = {k: {m: statistics.median(r[m] for r in v) for m in v[0]} for k, v in rows.items()}
    return {
        "overrides": RUN_OVERRIDES,
        "steps": s.n_steps,
        "median": med,
        "ratio_simulate": med["pythonfmu"]["simulate_s"] / med["standalone"]["simulate_s"],
        "ratio_dampers": med["pythonfmu"]["dampers_s"] / med["standalone"]["dampers_s"],
        "runs": rows,
    }


def main() -> dict:
    """Run the benchmark, print a summary and write ``benchmarks/results/standalone.json``."""
    from fmpy import extract
    from gearcosim.builtin import build_all
    from gearcosim.builtin.catalog import REPO_ROOT

    fmus = build_all()
    root = REPO_ROOT / "build" / "bench_standalone"
    unzipped = {}
    for name in PAIR:
        target = root / name
        stamp = target / ".extracted_from"
        marker = f"{fmus[name]}:{fmus[name].stat().st_mtime_ns}"
        if not (stamp.is_file() and stamp.read_text() == marker):
            shutil.rmtree(target, ignore_errors=True)
            extract(str(fmus[name]), str(target))
            stamp.write_text(marker)
        unzipped[name] = target
    with tempfile.TemporaryDirectory(prefix="bench_standalone_") as tmp:
        result = {
            "benchmark": "standalone",
            "python": sys.version.split()[0],
            "machine": platform.machine(),
            "load_average_start": os.getloadavg(),
            "steps_per_block": STEPS,
            "repeats": REPEATS,
            "fmpy": bench_fmpy(unzipped),
            "c_host": bench_c_host(unzipped, Path(tmp)),
            "quickstart": bench_quickstart(Path(tmp)) if "--no-quickstart" not in sys.argv else None,
            "load_average_end": os.getloadavg(),
        }
    print(f"{'set + doStep + get':28} {'standalone [us]':>16} {'pythonfmu [us]':>15} {'ratio':>7}")
    for label, row in (
        ("fmpy fmi2* methods", result["fmpy"]["fmi2_methods"]),
        ("fmpy ctypes functions", result["fmpy"]["ctypes_direct"]),
        ("C host", result["c_host"]),
    ):
        if "skipped" in row:
            print(f"{label:28} skipped: {row['skipped']}")
            continue
        extra = ""
        if "ratio_net_of_floor" in row:
            net, ceiling = row["ratio_net_of_floor"], row["ratio_ceiling"]
            net_text = "n/a (the standalone FMU costs the floor)" if net is None else f"{net:.1f}"
            extra = f"   net of the host floor {net_text}, ceiling {ceiling:.1f}"
        print(
            f"{label:28} {row['standalone_us']:16.2f} {row['pythonfmu_us']:15.2f} {row['ratio']:7.1f}{extra}"
        )
    print(f"{'fmpy host floor':28} {result['fmpy']['floor_us']:16.2f}   (three ctypes calls, no model work)")
    q = result["quickstart"]
    if q is None:
        return result
    print(
        f"quickstart ({q['steps']} steps): stepping {q['median']['standalone']['simulate_s']:.2f} s vs "
        f"{q['median']['pythonfmu']['simulate_s']:.2f} s (ratio {q['ratio_simulate']:.2f}); in the dampers "
        f"{q['median']['standalone']['dampers_s']:.3f} s vs {q['median']['pythonfmu']['dampers_s']:.3f} s "
        f"(ratio {q['ratio_dampers']:.1f})"
    )
    out = Path(__file__).with_name("results") / "standalone.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return result


if __name__ == "__main__":  # pragma: no cover
    main()
