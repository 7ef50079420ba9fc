"""gearcosim leaves matplotlib's backend alone (issue 25): its figures are ``Figure`` objects made
outside pyplot, so a notebook's ``plt.show()`` still shows after gearcosim drew or wrote figures."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ORCHESTRATOR = Path(__file__).resolve().parents[2] / "orchestrator"

#: Run in a fresh process whose backend is set by MPLBACKEND to one that is neither Agg nor gearcosim's
#: choice: the imports, a run folder's figures (written and returned) and a damper figure.
SCRIPT = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path

    import matplotlib
    import numpy as np
    import xarray as xr

    before = matplotlib.get_backend()
    import gearcosim
    import gearcosim.plots.damper, gearcosim.plots.gear, gearcosim.plots.run
    import gearcosim.study.continuation.figures, gearcosim.study.figures
    from gearcosim.api import RunResult
    from matplotlib.figure import Figure

    folder = Path(sys.argv[1])
    t = np.linspace(0.0, 1e-2, 400)
    ds = xr.Dataset(
        {
            "gear.x_p": ("time", 1e-5 * np.sin(2e3 * t), {"units": "m"}),
            "gear.y_p": ("time", 1e-5 * np.cos(2e3 * t), {"units": "m"}),
        },
        coords={"time": t},
        attrs={"scenario": "toy", "mesh_period": 1e-3},
    )
    ds.to_netcdf(folder / "timeseries.nc", engine="h5netcdf")
    (folder / "manifest.json").write_text(json.dumps({"status": "complete"}))
    written = gearcosim.plots.run.plot_run(folder)
    figs = RunResult(folder, "complete").figures()
    rows = [{"eps": e, "Fr": e, "Ft": 2 * e, "F": 3 * e} for e in (0.1, 0.5, 0.9)]
    curve = gearcosim.plots.damper.plot_curves({"toy": rows}, folder / "curve.png")
    import matplotlib.pyplot as plt

    print(json.dumps({
        "before": before,
        "after": matplotlib.get_backend(),
        "written": written,
        "figures": sorted(figs),
        "all_figures": all(isinstance(f, Figure) for f in [*figs.values(), curve]),
        "pyplot_figures": plt.get_fignums(),
    }))
    """
)


@pytest.mark.slow  # a fresh interpreter imports xarray and matplotlib and draws four figures: ~5 s of CPU
def test_importing_and_plotting_leaves_the_backend_unchanged(tmp_path):
    import json

    env = {**os.environ, "MPLBACKEND": "svg"}
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path)], env=env, capture_output=True, text=True, check=True
    )
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert got["before"] == got["after"] == "svg"
    assert got["written"] == ["time_histories.png", "orbits.png", "spectrum.png"]
    assert got["figures"] == ["orbits", "spectrum", "time_histories"]
    assert got["all_figures"] and got["pyplot_figures"] == []
    assert all((tmp_path / n).stat().st_size > 0 for n in [*got["written"], "curve.png"])


def test_no_module_selects_a_backend_or_uses_pyplot():
    offenders = [
        f"{p.relative_to(ORCHESTRATOR)}: {line.strip()}"
        for p in ORCHESTRATOR.rglob("*.py")
        for line in p.read_text().splitlines()
        if "matplotlib.use(" in line or "import matplotlib.pyplot" in line or "MPLBACKEND" in line
    ]
    assert offenders == []
