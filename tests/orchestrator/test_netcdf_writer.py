"""The NetCDF writer of runs and sweeps (``gearcosim.files.netcdf_bytes``): the bytes of xarray's own
``to_netcdf``, without asking dask for a scheduler (which imported ``dask.distributed``, ~1.2 s of every
run's process: issue 23)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
from gearcosim.files import netcdf_bytes


def _dataset() -> xr.Dataset:
    t = np.linspace(0.0, 1e-2, 257)
    return xr.Dataset(
        {
            "gear.x_p": ("time", 1e-5 * np.sin(3e3 * t), {"units": "m", "long_name": "pinion x"}),
            "unit.flag": ("time", (t > 5e-3).astype(np.int8), {"long_name": "a flag"}),
            "unit.label": ("time", np.array(["a", "bc"] * 128 + ["d"], dtype=object)),
            "iterations": ("step", np.arange(4, dtype=np.int64), {"long_name": "iterations"}),
        },
        coords={"time": ("time", t, {"units": "s"}), "step_time": ("step", np.arange(4.0))},
        attrs={"scenario": "toy", "mesh_period": 1e-3, "n": 3},
    )


def test_the_bytes_are_xarrays_own():
    ds = _dataset()
    assert bytes(netcdf_bytes(ds)) == bytes(ds.to_netcdf(engine="h5netcdf"))


def test_a_chunked_dataset_is_refused():
    pytest.importorskip("dask.array")
    with pytest.raises(ValueError, match="chunked"):
        netcdf_bytes(_dataset().chunk({"time": 64}))


def test_writing_imports_no_dask_distributed(tmp_path):
    script = textwrap.dedent(
        """
        import json, sys
        import numpy as np, xarray as xr
        from gearcosim.files import netcdf_bytes
        ds = xr.Dataset({"a": ("time", np.zeros(8), {"units": "m"})}, coords={"time": np.arange(8.0)})
        data = netcdf_bytes(ds)
        back = xr.load_dataset(__import__("io").BytesIO(bytes(data)), engine="h5netcdf")
        loaded = [m in sys.modules for m in ("dask.distributed", "distributed")]
        print(json.dumps([*loaded, back["a"].attrs["units"]]))
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == [False, False, "m"]
