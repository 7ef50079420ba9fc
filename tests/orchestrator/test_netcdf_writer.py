"""The NetCDF writer of runs, sweeps and continuations (``gearcosim.netcdf.netcdf_bytes``): h5netcdf
alone, the bytes of xarray's own ``Dataset.to_netcdf`` (so every reader sees what xarray would have
written), without importing xarray or dask (~0.7 s of every run's process: issue 23)."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
from gearcosim.netcdf import netcdf_bytes


def _run_like() -> tuple[dict, dict, dict]:
    """A run's records: every column type, the master's step statistics beside a non-dim coordinate."""
    t = np.linspace(0.0, 1e-2, 257)
    data_vars = {
        "gear.x_p": ("time", 1e-5 * np.sin(3e3 * t), {"units": "m", "long_name": "pinion x"}),
        "unit.count": ("time", np.arange(257, dtype=np.int32), {"units": "", "long_name": ""}),
        "unit.flag": ("time", t > 5e-3, {"units": "", "long_name": "a flag"}),
        "unit.label": ("time", np.array(["a", "bc"] * 128 + ["dé"], dtype=object)),
        "unit.nan": ("time", np.where(t > 5e-3, np.nan, t), {"units": "s"}),
        "iterations": ("step", np.arange(4, dtype=np.int64), {"long_name": "iterations"}),
        "converged": ("step", np.array([1, 0, 1, 1], dtype=np.int8), {"long_name": "1 if met"}),
    }
    coords = {
        "time": ("time", t, {"units": "s", "long_name": "time"}),
        "step_time": ("step", np.arange(4.0), {"units": "s", "long_name": "end time of the step"}),
    }
    return data_vars, coords, {"scenario": "toy", "mesh_period": 1e-3, "n": 3}


def _sweep_like() -> tuple[dict, dict, dict]:
    """A sweep's table: several dimensions, text coordinates, float32, booleans."""
    shape = (2, 2, 3)
    dims = ("case", "direction", "value")
    data_vars = {
        "label": (dims, np.full(shape, "P1", dtype=object).astype(str)),
        "lam_T": (dims, np.full(shape, np.nan), {"long_name": "largest Lyapunov exponent x T"}),
        "ptp": ((*dims, "coord"), np.ones((*shape, 4)), {"long_name": "peak-to-peak"}),
        "settled": (dims, np.ones(shape, bool)),
        "poincare": ((*dims, "n"), np.zeros((*shape, 5), np.float32), {"long_name": "Poincaré"}),
    }
    coords = {
        "case": ["h_boss = 0.15 mm", "h_boss = 0.20 mm"],
        "direction": ["up", "down"],
        "value": np.array([1000.0, 1050.0, 1100.0]),
        "coord": [0, 1, 8, 9],
    }
    return data_vars, coords, {"parameter": "gear.speed_rpm", "observable": 0}


def _continuation_like() -> tuple[dict, dict, dict]:
    """A continuation's branch: no coordinates, and an empty dimension (no bifurcation found)."""
    data_vars = {
        "segment": ("point", np.array(["a", "a", "b"], dtype=str)),
        "stable": ("point", np.array([True, True, False])),
        "multiplier_re": (("point", "multiplier"), np.zeros((3, 2))),
        "bifurcation_type": ("bifurcation", np.array([], dtype=str)),
        "bifurcation_value": ("bifurcation", np.array([], float)),
    }
    return data_vars, {}, {"parameter": "gear.speed_rpm", "coverage": 1.0}


def _lone_coordinate() -> tuple[dict, dict, dict]:
    """A non-dimension coordinate that no data variable spans: named in the global attributes."""
    return {"a": ("x", np.zeros(3))}, {"x": np.arange(3.0), "b": ("y", np.ones(2))}, {}


CASES = {"run": _run_like, "sweep": _sweep_like, "continuation": _continuation_like, "lone": _lone_coordinate}


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_bytes_are_xarrays_own(case):
    data_vars, coords, attrs = CASES[case]()
    ours = bytes(netcdf_bytes(data_vars, coords=coords, attrs=attrs))
    theirs = bytes(xr.Dataset(data_vars, coords=coords, attrs=attrs).to_netcdf(engine="h5netcdf"))
    assert ours == theirs


@pytest.mark.parametrize("case", sorted(CASES))
def test_xarray_reads_back_the_dataset_it_would_have_held(case):
    data_vars, coords, attrs = CASES[case]()
    back = xr.load_dataset(io.BytesIO(bytes(netcdf_bytes(data_vars, coords=coords, attrs=attrs))))
    xr.testing.assert_identical(back, xr.Dataset(data_vars, coords=coords, attrs=attrs))
    for name, spec in data_vars.items():
        assert back[name].dtype == np.asarray(spec[1]).dtype or np.asarray(spec[1]).dtype.kind in "UO"


@pytest.mark.parametrize(
    ("data_vars", "coords", "match"),
    [
        ({"z": ("x", np.zeros(2, complex))}, {}, "dtype complex128 is not written"),
        ({"d": ("x", np.array(["2026-01-01"], "datetime64[D]"))}, {}, "datetime64"),
        ({"o": ("x", np.array([1, "a"], dtype=object))}, {}, "dtype object"),
        ({"a": ("x", np.zeros(2)), "b": ("x", np.zeros(3))}, {}, "'b': dimension 'x' has length 3"),
        ({"a": ("x", np.zeros((2, 2)))}, {}, "2-d data for the dimensions"),
        ({"a/b": ("x", np.zeros(2))}, {}, "may not contain '/'"),
        ({"x": ("x", np.zeros(2))}, {"x": np.zeros(2)}, "both as data variables and as coordinates"),
        ({"a": np.zeros(2)}, {}, "give \\(dims, data\\)"),
    ],
)
def test_what_cannot_be_written_is_refused_by_name(data_vars, coords, match):
    with pytest.raises((TypeError, ValueError), match=match):
        netcdf_bytes(data_vars, coords=coords)


def test_writing_imports_neither_xarray_nor_dask():
    script = textwrap.dedent(
        """
        import json, sys
        import numpy as np
        from gearcosim.netcdf import netcdf_bytes
        data = netcdf_bytes({"a": ("time", np.zeros(8), {"units": "m"})}, coords={"time": np.arange(8.0)})
        loaded = [m in sys.modules for m in ("xarray", "pandas", "dask", "dask.array")]
        print(json.dumps([*loaded, len(bytes(data)) > 0]))
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == [False, False, False, False, True]
