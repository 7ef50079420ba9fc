"""Result files get the mode the umask gives (0644 under umask 022, 0600 under 077), as files made
with ``open`` do: the atomic writes' temporary files (``mkstemp``, 0600) made every run file private
(docs/reliability.md, "Files"). Root obeys the umask too, so nothing here depends on the user."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest
from duffing_standin import OscillatorOrbitModel
from faultkit import QUICKSTART, SHORT, cli, sets
from gearcosim.files import file_mode, write_atomic
from gearcosim.study.continuation import continue_orbits, load_continuation

UMASKS = [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)]
DUFFING = {
    "parameter": "x.w",
    "range": [0.8, 0.9],
    "start": 0.8,
    "directions": ["up"],
    "step": 0.02,
    "max_step": 0.05,
    "transient_periods": 100,
    "max_period": 1,
}


@pytest.fixture
def umask(request):
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _modes(folder: Path) -> dict[str, int]:
    return {
        str(p.relative_to(folder)): stat.S_IMODE(p.stat().st_mode)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.mark.parametrize(("umask", "mode"), UMASKS, indirect=["umask"])
def test_the_atomic_write_helper_follows_the_umask(tmp_path, umask, mode):
    assert file_mode() == mode
    path = write_atomic(tmp_path / "f.txt", lambda p: p.write_text("x"))
    assert stat.S_IMODE(path.stat().st_mode) == mode


@pytest.mark.slow
@pytest.mark.parametrize(("umask", "mode"), UMASKS[:2], indirect=["umask"])
def test_run_files_ssp_and_continuation_files_follow_the_umask(tmp_path, capsys, umask, mode):
    out = tmp_path / "run"
    run = ["run", QUICKSTART, "--backend", "inprocess", *sets(SHORT), "--no-progress", "--out", out]
    assert cli(run, capsys)[0] == 0
    modes = _modes(out)
    assert {"manifest.json", "timeseries.nc", "timeseries.csv"} <= set(modes), modes
    assert any(name.endswith(".png") for name in modes), modes
    ssp = tmp_path / "q.ssp"
    assert cli(["export-ssp", QUICKSTART, "--out", ssp], capsys)[0] == 0
    modes["q.ssp"] = stat.S_IMODE(ssp.stat().st_mode)
    cont = tmp_path / "cont"
    model = OscillatorOrbitModel("w", d=0.01, a=1.0, b=0.1, g=0.02)
    continue_orbits(model, load_continuation(DUFFING), cont, progress=False)
    cmodes = _modes(cont)
    assert {"branch.json", "branch.nc", "continuation_spec.json", "start.json"} <= set(cmodes), cmodes
    modes.update({f"cont/{k}": v for k, v in cmodes.items()})
    assert {k: oct(v) for k, v in modes.items() if v != mode} == {}
