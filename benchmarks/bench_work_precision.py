"""Work against precision of the co-simulation masters on one system: ours (explicit, iterative, tuned)
and libcosim on the exported SSP, in one run.

Run: ``.venv/bin/python -m benchmarks work_precision``. The system is ``scenarios/standalone_damper.toml``
(the quickstart with both dampers as the standalone C FMU, the gear as the Python FMU) over
``STOP`` s, at communication steps ``STEPS`` (whole microseconds: libcosim's clock is in nanoseconds).
The error is that of the gear's velocities (``gear.vx_p, vy_p, vx_g, vy_g``) against the native
engine's run at ``REF_STEP`` (the same surrogates, every step a multiple of it, compared at the
communication points): the largest difference over the signal's peak-to-peak, the worst signal.
The work is the simulation time alone (the manifest's ``simulate_s``; libcosim: the loop of
``execution.step()``), median of ``REPEATS``. Masters:

- ``explicit``: our explicit pass (one Gauss-Seidel pass a step);
- ``iterative``: our block iteration with the scenario's settings (Aitken, rtol 1e-6);
- ``fast``: the iteration tuned for fewer iterations (:data:`benchmarks.bench_iteration.FAST`: the
  quadratic predictor, a full first correction, rtol 1e-4, the displacement estimate), Aitken;
  ``fast-iqn`` the same with IQN-ILS reusing two steps' columns;
- ``libcosim``: libcosimpy's fixed-step Jacobi-like execution of ``gearcosim export-ssp``'s file, in a
  subprocess (a host that knows nothing of ours).

Printed: a table of error (%) and time (s) per master and step; the goal of issue 23: the gear
velocities within 0.02 % in at most 3x the simulation time of our explicit 8 us run. Writes
``benchmarks/results/work_precision.json`` and ``work_precision.png``.
"""

from __future__ import annotations

import json
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.bench_iteration import FAST

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "standalone_damper.toml"
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
STOP = 0.00512
REF_STEP = 5e-7
STEPS = (1.6e-5, 1e-5, 8e-6, 4e-6, 2e-6)
REPEATS = 3
VELOCITIES = ("gear.vx_p", "gear.vy_p", "gear.vx_g", "gear.vy_g")
MASTERS = {
    "explicit": ["master.mode=explicit"],
    "iterative": [],
    "fast": [*FAST, "master.relaxation=aitken"],
    "fast-iqn": [*FAST, "master.relaxation=iqn-ils", "master.iqn_reuse=2"],
}
#: libcosim in its own process: times the step loop, saves the velocities after every step.
LIBCOSIM = """
import sys, time
import numpy as np
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
ssp, n, out, *names = sys.argv[1:]
log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_ssp_file(ssp)
obs = CosimObserver.create_last_value()
ex.add_observer(obs)
slaves = {s.name.decode(): s.index for s in ex.slave_infos()}
refs = {u: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for u, i in slaves.items()}
want = [(slaves[u], refs[u][v]) for u, v in (x.split(".", 1) for x in names)]
rows, spent = [], 0.0
for _ in range(int(n)):
    t = time.perf_counter()
    ok = ex.step()
    spent += time.perf_counter() - t
    if not ok:
        sys.exit("libcosim step failed")
    rows.append([obs.last_real_values(i, [r])[0] for i, r in want])
np.save(out, np.array(rows))
print(spent)
"""


def _timing(step: float) -> list[str]:
    """The overrides of a run over ``STOP`` at communication step ``step`` (s): ``time.stop`` and
    ``time.step`` replace the scenario's mesh-period forms."""
    return [f"time.stop={STOP!r}", f"time.step={step!r}"]


def _velocities(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    import xarray as xr

    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as d:
        return d["time"].values, np.column_stack([d[v].values for v in VELOCITIES])


def _error(t: np.ndarray, v: np.ndarray, ref: tuple[np.ndarray, np.ndarray]) -> float:
    """Largest |v - v_ref| over the reference's peak-to-peak, worst signal (-), at the times ``t``
    (each a multiple of the reference's step)."""
    tr, vr = ref
    idx = np.rint((t - tr[0]) / REF_STEP).astype(int)
    if not np.allclose(tr[idx], t, rtol=0, atol=1e-12):
        raise RuntimeError("the communication points are not points of the reference run")
    return float(np.max(np.max(np.abs(v - vr[idx]), axis=0) / np.ptp(vr, axis=0)))


def _ours(name: str, step: float, tmp: Path, r: int, ref) -> tuple[float, float, float]:
    from gearcosim.run import run_scenario
    from gearcosim.scenario import load_scenario

    folder = tmp / f"{name}-{step:g}-{r}"
    scenario = load_scenario(SCENARIO, [*_timing(step), *MASTERS[name]])
    out = run_scenario(scenario, folder, progress=False, figures=False)
    if out.status != "complete":
        raise RuntimeError(f"{name} at {step:g} s: {out.status}: {out.message}")
    m = json.loads((folder / "manifest.json").read_text())
    return _error(*_velocities(folder), ref), m["timings"]["simulate_s"], m["convergence"]["iterations_mean"]


def _libcosim(step: float, tmp: Path, ref) -> tuple[float, float, float]:
    from gearcosim.export import export_ssp
    from gearcosim.scenario import load_scenario

    ssp = tmp / f"q_{step:g}.ssp"
    if not ssp.exists():
        export_ssp(load_scenario(SCENARIO, _timing(step), check_units=False), ssp)
    n = round(STOP / step)
    out = tmp / f"libcosim_{step:g}.npy"
    proc = subprocess.run(
        [sys.executable, "-c", LIBCOSIM, str(ssp), str(n), str(out), *VELOCITIES],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"libcosim at {step:g} s: {proc.stderr[-2000:]}")
    t = step * np.arange(1, n + 1)
    return _error(t, np.load(out), ref), float(proc.stdout.split()[-1]), 1.0


def main() -> dict:
    from gearcosim.run import run_scenario
    from gearcosim.scenario import load_scenario

    try:
        import libcosimpy  # noqa: F401

        masters = [*MASTERS, "libcosim"]
    except ImportError:
        masters = list(MASTERS)
    with tempfile.TemporaryDirectory(prefix="gcs-bench-wp-") as name:
        tmp = Path(name)
        ref_scenario = load_scenario(QUICKSTART, _timing(REF_STEP), backend="native")
        run_scenario(ref_scenario, tmp / "ref", progress=False, figures=False)
        ref = _velocities(tmp / "ref")
        rows: dict[str, dict[str, dict]] = {m: {} for m in masters}
        for step in STEPS:
            runs: dict[str, list] = {m: [] for m in masters}
            for r in range(REPEATS):  # interleaved: the machine's load falls on every master alike
                for m in masters:
                    runs[m].append(
                        _libcosim(step, tmp, ref) if m == "libcosim" else _ours(m, step, tmp, r, ref)
                    )
            for m in masters:
                err, _, its = runs[m][0]
                rows[m][f"{step * 1e6:g}us"] = {
                    "step_s": step,
                    "error_pct": 100 * err,
                    "time_s": statistics.median(x[1] for x in runs[m]),
                    "iterations_mean": its,
                }
    base = rows["explicit"]["8us"]["time_s"]
    goal = [(m, k, v["time_s"] / base) for m in rows for k, v in rows[m].items() if v["error_pct"] <= 0.02]
    best = min(goal, key=lambda g: g[2]) if goal else None
    out = {
        "scenario": str(SCENARIO.relative_to(REPO)),
        "stop_s": STOP,
        "reference": {"backend": "native", "step_s": REF_STEP, "scenario": "scenarios/quickstart.toml"},
        "repeats": REPEATS,
        "masters": {m: MASTERS.get(m, "libcosimpy on export-ssp's file") for m in masters},
        "results": rows,
        "goal_0.02pct": None
        if best is None
        else {"master": best[0], "step": best[1], "time_over_explicit_8us": best[2]},
        "machine": platform.platform(),
        "python": sys.version.split()[0],
    }
    print(f"  {'master':10s} " + " ".join(f"{k:>18s}" for k in rows["explicit"]))
    for m in rows:
        cells = [f"{v['error_pct']:8.4f}% {v['time_s']:7.3f}s" for v in rows[m].values()]
        print(f"  {m:10s} " + " ".join(f"{c:>18s}" for c in cells))
    if best is not None:
        print(
            f"  cheapest within 0.02 %: {best[0]} at {best[1]}: {best[2]:.2f}x the explicit 8 us run's "
            "simulation time"
        )
    results = REPO / "benchmarks" / "results"
    (results / "work_precision.json").write_text(json.dumps(out, indent=2) + "\n")
    _figure(rows, results / "work_precision.png")
    return out


def _figure(rows: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for m, by_step in rows.items():
        x = [v["time_s"] for v in by_step.values()]
        y = [v["error_pct"] for v in by_step.values()]
        ax.loglog(x, y, "o-", label=m)
        for k, xi, yi in zip(by_step, x, y, strict=True):
            ax.annotate(k, (xi, yi), textcoords="offset points", xytext=(4, 2), fontsize=7)
    ax.axhline(0.02, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("simulation time [s]")
    ax.set_ylabel("gear velocity error [% of p-p]")
    ax.set_title(f"Work-precision, quickstart with standalone dampers, {STOP * 1e3:g} ms")
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
