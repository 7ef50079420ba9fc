"""Measured: the series quickstart with the elastic ring on the fmu and the native backends.

Run: ``.venv/bin/python -m benchmarks.elastic_series_agreement [--periods 20] [--set KEY=VALUE ...]
[--out DIR]`` (runs ``scenarios/quickstart_series.toml`` on both backends, every step converged
or the run fails: ``master.on_nonconvergence = "error"``), or ``--folders FMU_RUN NATIVE_RUN`` to
compare two finished runs (of any series scenario). Reported per recorded gear and damper variable: the
largest difference between the backends over the whole run, relative to the native run's
peak-to-peak; per body and journal the largest difference of its x and y over the larger of their
peak-to-peaks; the wall time and the iterations per step of each run (from its manifest). The fmu
backend steps each damper's ring inside the block iteration (rollback of the ring's state); the
native backend integrates the gear and both rings as one ODE by RK4: two different integrations of
the same model.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import xarray as xr

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "quickstart_series.toml"


def _run(backend: str, periods: int, out: Path, overrides: list[str]) -> Path:
    from gearcosim.run import run_scenario
    from gearcosim.scenario import load_scenario

    s = load_scenario(SCENARIO, [f"time.n_mesh_periods={periods}", *overrides], backend=backend)
    r = run_scenario(s, out / backend, progress=True, figures=False, overwrite=True)
    if r.status != "complete":
        raise SystemExit(f"{backend}: the run ended {r.status}: see {r.folder}/manifest.json")
    return r.folder


def compare(fmu: Path, native: Path) -> dict:
    """Largest difference per variable over the native run's peak-to-peak, and each run's costs."""
    with (
        xr.open_dataset(fmu / "timeseries.nc", engine="h5netcdf") as a,
        xr.open_dataset(native / "timeseries.nc", engine="h5netcdf") as b,
    ):
        if not np.allclose(a["time"].values, b["time"].values, rtol=1e-12, atol=0):
            raise SystemExit("the two runs are not recorded at the same times")
        rows = {}
        for v in a.data_vars:
            if v not in b.data_vars:
                continue
            x, y = a[v].values, b[v].values
            ptp = float(np.ptp(y))
            rows[v] = {"ptp": ptp, "max_diff_over_ptp": float(np.abs(x - y).max() / ptp) if ptp else None}
        bodies = {}
        for body in ("p", "g"):
            for kind, names in (
                ("body", (f"gear.x_{body}", f"gear.y_{body}")),
                ("journal", (f"gear.xj_{body}", f"gear.yj_{body}")),
            ):
                if all(n in a.data_vars and n in b.data_vars for n in names):
                    ptp = max(float(np.ptp(b[n].values)) for n in names)
                    diff = max(float(np.abs(a[n].values - b[n].values).max()) for n in names)
                    bodies[f"{kind} {body}"] = {"ptp_m": ptp, "max_diff_over_ptp": diff / ptp}
    runs = {}
    for name, folder in (("fmu", fmu), ("native", native)):
        m = json.loads((folder / "manifest.json").read_text())
        runs[name] = {
            "status": m.get("status"),
            "timings": m.get("timings"),
            "convergence": m.get("convergence"),
        }
    return {"variables": rows, "bodies": bodies, "runs": runs}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--periods", type=int, default=20, help="mesh periods of each run")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", type=Path, default=REPO / "results" / "elastic_series_agreement")
    ap.add_argument("--folders", nargs=2, type=Path, metavar=("FMU_RUN", "NATIVE_RUN"))
    ap.add_argument("--json", type=Path, help="write the figures to this file")
    args = ap.parse_args(argv)
    if args.folders:
        fmu, native = args.folders
    else:
        fmu = _run("fmu", args.periods, args.out, args.overrides)
        native = _run("native", args.periods, args.out, args.overrides)
    got = compare(fmu, native)
    print(f"{'variable':24s} {'native p-p':>12s} {'max |fmu - native| / p-p':>26s}")
    for v, r in got["variables"].items():
        rel = "-" if r["max_diff_over_ptp"] is None else f"{100 * r['max_diff_over_ptp']:.3f} %"
        print(f"{v:24s} {r['ptp']:12.4g} {rel:>26s}")
    for name, r in got["bodies"].items():
        print(f"{name:24s} {r['ptp_m'] * 1e6:10.3f} um {100 * r['max_diff_over_ptp']:24.3f} %")
    for name, r in got["runs"].items():
        print(f"{name}: {r['status']}, timings {r['timings']}, convergence {r['convergence']}")
    if args.json:
        args.json.write_text(json.dumps(got, indent=2) + "\n")


if __name__ == "__main__":
    main()
