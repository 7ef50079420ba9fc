"""Cost of the block iteration against one explicit pass, on one system, in one run.

Run: ``.venv/bin/python -m benchmarks iteration``. The system is ``scenarios/standalone_damper.toml``
(the quickstart with both dampers as the standalone C FMU, the gear as the Python FMU, 8 us steps),
run on the ``fmu`` backend over ``N_PERIODS`` mesh periods in each master setting below, interleaved,
``REPEATS`` times; the per-step time is the manifest's simulation time (no set-up, no files) over the
steps. Reported, medians:

- ``per_step_ms`` of each setting and its ``iterations_mean``;
- ``per_iteration_ms``: an iterative setting's step over its iterations;
- ``iteration_ratio``: that against the explicit pass's step (goal <= 1.5: an iteration costs at most
  half a pass more than the pass itself: saving and restoring the stateful units, relaxation and the
  convergence checks);
- ``step_ratio``: an iterative step against the explicit one.

Before this benchmark (issue 23): 0.34 ms an iteration, 2.4x an explicit pass, 80 % of the time outside
the units; the gear's FMU state was saved and restored with ``copy.deepcopy`` of ~100 values (0.4 ms a
call). Writes ``benchmarks/results/iteration.json``.
"""

from __future__ import annotations

import json
import platform
import statistics
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "standalone_damper.toml"
N_PERIODS = 40
REPEATS = 5
#: name -> overrides of the scenario's master
#: The iteration tuned for fewer iterations (docs/orchestrator.md "Fewer iterations"): the quadratic
#: predictor, a full first correction, the displacement estimate, rtol 1e-4.
FAST = [
    "master.mode=iterative",
    "master.predictor=quadratic",
    "master.omega0=1.0",
    "master.rtol=1e-4",
    "master.displacement_residual=estimate",
]
SETTINGS = {
    "explicit": ["master.mode=explicit"],
    "iterative-aitken": ["master.mode=iterative", "master.relaxation=aitken"],
    "iterative-iqn-ils": ["master.mode=iterative", "master.relaxation=iqn-ils", "master.iqn_reuse=2"],
    "fast-aitken": [*FAST, "master.relaxation=aitken"],
    "fast-iqn-ils": [*FAST, "master.relaxation=iqn-ils", "master.iqn_reuse=2"],
}


def _one(name: str, folder: Path) -> dict:
    from gearcosim.run import run_scenario
    from gearcosim.scenario import load_scenario

    sets = [f"time.n_mesh_periods={N_PERIODS}", *SETTINGS[name]]
    out = run_scenario(load_scenario(SCENARIO, sets), folder, progress=False, figures=False)
    if out.status != "complete":
        raise RuntimeError(f"{name}: {out.status}: {out.message}")
    m = json.loads((folder / "manifest.json").read_text())
    steps = m["convergence"]["steps"]
    return {
        "per_step_ms": 1e3 * m["timings"]["simulate_s"] / steps,
        "iterations_mean": m["convergence"]["iterations_mean"],
        "in_units_ms": 1e3 * sum(m["timings"]["in_units_s"].values()) / steps,
    }


def main() -> dict:
    runs: dict[str, list[dict]] = {n: [] for n in SETTINGS}
    with tempfile.TemporaryDirectory(prefix="gcs-bench-iteration-") as tmp:
        _one("explicit", Path(tmp) / "warm")  # FMU builds and unpacking, imports
        for r in range(REPEATS):
            for name in SETTINGS:
                runs[name].append(_one(name, Path(tmp) / f"{name}-{r}"))
    med = {n: {k: statistics.median(x[k] for x in v) for k in v[0]} for n, v in runs.items()}
    explicit = med["explicit"]["per_step_ms"]
    out: dict = {
        "scenario": str(SCENARIO.relative_to(REPO)),
        "mesh_periods": N_PERIODS,
        "repeats": REPEATS,
        "settings": SETTINGS,
        "median": med,
    }
    for n, m in med.items():
        if n == "explicit":
            continue
        per_it = m["per_step_ms"] / m["iterations_mean"]
        m["per_iteration_ms"] = per_it
        m["iteration_ratio"] = per_it / explicit
        m["step_ratio"] = m["per_step_ms"] / explicit
    out["machine"] = platform.platform()
    out["python"] = sys.version.split()[0]
    print(f"  explicit pass: {explicit:.3f} ms a step (in the units {med['explicit']['in_units_ms']:.3f} ms)")
    for n, m in med.items():
        if n != "explicit":
            print(
                f"  {n}: {m['per_step_ms']:.3f} ms a step, {m['iterations_mean']:.2f} iterations, "
                f"{m['per_iteration_ms']:.3f} ms an iteration = {m['iteration_ratio']:.2f}x the pass "
                f"(step {m['step_ratio']:.2f}x; in the units {m['in_units_ms']:.3f} ms)"
            )
    path = REPO / "benchmarks" / "results" / "iteration.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
