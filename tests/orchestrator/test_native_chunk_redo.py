"""The native backend's redo of a chunk that raised: one step at a time, so that the data ends at the
last accepted step and the error is the failing step's own (orchestrator/run/backends.py,
``NativeBackend._until_failure``)."""

from __future__ import annotations

from pathlib import Path

import gearcosim.run.backends as backends
import numpy as np
import pytest
from ersfd import ContactError
from gearcosim.run import run_scenario
from gearcosim.scenario import load_scenario

pytestmark = pytest.mark.slow  # two native runs (a compile each): ~25 s

QUICKSTART = Path(__file__).resolve().parents[2] / "scenarios" / "quickstart.toml"
#: 10 mesh periods of 32 steps: 320 steps in chunks of 6 (NativeBackend.CHUNKS = 50).
SETS = ["time.n_mesh_periods=10", "time.steps_per_mesh_period=32"]
#: The step that is refused (from 1): the 4th of the 13th chunk (steps 73 to 78).
FAILING = 76


def test_a_chunk_that_raises_is_redone_step_by_step_and_keeps_every_accepted_step(tmp_path, monkeypatch):
    """A damper that refuses the state of one step inside a chunk (as the full models do on the
    callback path): the run fails with that damper's message, its data ends at the step before, equal
    to the run that did not fail; a backend that dropped the chunk (or the error) fails this."""
    s = load_scenario(QUICKSTART, SETS, backend="native")
    whole = run_scenario(s, tmp_path / "whole", progress=False, figures=False)
    assert whole.status == "complete"
    chunk = max(s.n_steps // backends.NativeBackend.CHUNKS, 1)
    assert chunk == 6 and s.record_every == 1  # the refused step is inside a chunk
    t_refused = s.start + FAILING * s.step
    real = backends.integrate_system
    calls = []

    def refuses(system, t0, y0, dt, n, *args, **kw):
        calls.append(n)
        if t0 + n * dt > t_refused - 0.5 * dt:  # this call would take the refused step
            raise ContactError(f"refused: the state at t = {t_refused:.9g} s is beyond contact")
        return real(system, t0, y0, dt, n, *args, **kw)

    monkeypatch.setattr(backends, "integrate_system", refuses)
    failed = run_scenario(s, tmp_path / "failed", progress=False, figures=False)
    assert failed.status == "failed" and "is beyond contact" in failed.message, failed.message
    assert 1 in calls  # the failing chunk was redone one step at a time
    names, t_w, v_w, _ = _series(whole.folder)
    names_f, t_f, v_f, _ = _series(failed.folder)
    assert names_f == names and len(t_f) == FAILING  # the initial state and the FAILING - 1 accepted steps
    # the redo starts each step at t_start + k h (the chunk counts its own times): equal to rounding
    np.testing.assert_allclose(t_f, t_w[:FAILING], rtol=1e-14, atol=0.0)
    scale = np.max(np.abs(v_w[:FAILING]), axis=0)
    assert np.all(np.abs(v_f - v_w[:FAILING]) <= 1e-12 * scale)


def _series(folder: Path):
    """(names, time, values, None) of a run folder's time series."""
    import xarray as xr

    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as ds:
        names = [n for n in ds.data_vars if "time" in ds[n].dims]
        return names, ds["time"].values, np.stack([ds[n].values for n in names], axis=1), None
