"""SSP files written by another tool: libcosim's SSP test data, run through `gearcosim run` and through
libcosim (libcosimpy) itself.

The files are libcosim's (MPL-2.0: https://github.com/open-simulation-platform/libcosim,
``tests/data``); they are not copied into this repository. Point ``GEARCOSIM_LIBCOSIM_DATA`` at a copy
of that ``tests/data`` folder (it holds ``ssp/demo/demo.ssp``, ``ssp/linear_transformation/`` and
``fmi1/identity.fmu``); the tests skip without it.

- ``ssp/demo/demo.ssp``: a knuckle-boom crane and its controller (FMI 2.0, 20-sim), in a feedback loop,
  with inline parameter bindings and the OSP step annotation. The crane is step-size sensitive, so
  the hosts are compared over the first 10 ms: libcosim's Jacobi coupling is first order in the step,
  our iterated master converges each step, and the difference must halve with the step.
- ``ssp/linear_transformation/SystemStructure.ssd``: FMI 1.0 units, refused by name, and a connection
  with a linear transformation (factor 1.3, offset 50), read.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.cli import main as cli_main
from gearcosim.scenario import ScenarioError
from gearcosim.ssp import load_ssp, read_ssp

pytest.importorskip("libcosimpy")

RUNNER = Path(__file__).with_name("libcosim_ssp_run.py")
_GIVEN = os.environ.get("GEARCOSIM_LIBCOSIM_DATA", "")
DATA = Path(_GIVEN) if _GIVEN and (Path(_GIVEN) / "ssp" / "demo" / "demo.ssp").is_file() else None
pytestmark = pytest.mark.skipif(
    DATA is None, reason="libcosim's tests/data not found (GEARCOSIM_LIBCOSIM_DATA)"
)
CRANE = [
    "KnuckleBoomCrane.p_Crane.f[2]",
    "KnuckleBoomCrane.p_Crane.f[3]",
    "CraneController.p_Crane.e[2]",
    "CraneController.p_Crane.e[3]",
]


def _difference(tmp: Path, step: float, stop: float) -> np.ndarray:
    """max |libcosim - gearcosim| / max |gearcosim| of the crane's coupled signals over the run."""
    demo = DATA / "ssp" / "demo" / "demo.ssp"
    out = tmp / f"r_{step:g}"
    sets = ["--set", f"time.stop={stop!r}", "--set", f"time.step={step!r}"]
    assert cli_main(["run", str(demo), *sets, "--out", str(out), "--no-progress", "--no-figures"]) == 0
    with xr.open_dataset(out / "timeseries.nc") as ds:
        ours = np.stack([ds[v].values[1:] for v in CRANE], axis=1)
    npy = tmp / f"lc_{step:g}.npy"
    n = round(stop / step)
    proc = subprocess.run(
        [sys.executable, str(RUNNER), f"--step={step!r}", str(demo), str(n), str(npy), *CRANE],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    theirs = np.load(npy)
    assert theirs.shape == ours.shape
    return np.max(np.abs(theirs - ours), axis=0) / np.max(np.abs(ours), axis=0)


@pytest.mark.fmu
@pytest.mark.slow
def test_libcosims_crane_demo_runs_here_as_in_libcosim(tmp_path):
    s = load_ssp(DATA / "ssp" / "demo" / "demo.ssp")
    assert s.order == ["CraneController", "KnuckleBoomCrane"] and s.step == 1e-4 and s.stop == 2e-4
    assert s.units["KnuckleBoomCrane"].fmi_parameters == {"Spring_Joint.k": 0.005, "mt0_init": 69.0}
    # the same system as an .ssd beside libcosim's FMU folder (sources ../../fmi2/X.fmu)
    loose = load_ssp(DATA / "ssp" / "demo" / "SystemStructure.ssd", ["time.stop=2e-4"])  # it has none
    assert loose.data["units"].keys() == s.data["units"].keys() and loose.connections == s.connections
    d1 = _difference(tmp_path, 1e-4, 0.01)
    d2 = _difference(tmp_path, 5e-5, 0.01)
    assert np.all(d1 < 0.08), dict(zip(CRANE, d1, strict=True))
    ratio = d2 / d1
    assert np.all((ratio > 0.4) & (ratio < 0.6)), dict(zip(CRANE, ratio, strict=True))  # first order


@pytest.mark.fmu
def test_libcosims_linear_transformation_demo_is_read_and_its_fmi1_units_refused_by_name():
    ssd = DATA / "ssp" / "linear_transformation" / "SystemStructure.ssd"
    with pytest.raises(ScenarioError) as err:
        load_ssp(ssd)
    text = "\n".join(f"{e}: {r}" for e, r in err.value.issues)
    assert "component 'identity1': identity.fmu is an FMI 1.0 FMU" in text
    assert "component 'identity2': identity.fmu is an FMI 1.0 FMU" in text
    assert "LinearTransformation" not in text  # read: the master applies it (to FMI 2.0 units)
    system, _, _, _ = read_ssp(ssd)
    (link,) = system.links
    assert (link.source, link.target) == (("identity1", "realOut"), ("identity2", "realIn"))
    assert (link.factor, link.offset) == (1.3, 50.0)
    # the two .ssv files in order: the later value wins
    assert [(b.name, b.text) for b in system.components["identity1"].bindings] == [
        ("realIn", "2"),
        ("realIn", "4"),
    ]
