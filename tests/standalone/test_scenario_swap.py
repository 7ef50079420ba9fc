"""The quickstart with both dampers swapped to the standalone FMU (scenarios/standalone_damper.toml) runs and
matches the quickstart on the Python damper FMU; the built-in name works in the fmu and inprocess
backends, native refuses it, and the scenario validator reports what the FMU refuses."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.cli import main as cli_main
from gearcosim.run import run_scenario
from gearcosim.scenario import load_scenario
from gearcosim.scenario.model import ScenarioError

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
SWAPPED = REPO / "scenarios" / "standalone_damper.toml"
SHORT = ["time.n_mesh_periods=40", "outputs.figures=false"]


def _run(path: Path, out: Path, backend: str, overrides=SHORT) -> xr.Dataset:
    result = run_scenario(load_scenario(path, overrides, backend=backend), out, progress=False)
    assert result.status == "complete", result
    with xr.open_dataset(out / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


def test_the_scenario_is_the_quickstart_with_the_dampers_swapped():
    qs, sa = (tomllib.loads(p.read_text()) for p in (QUICKSTART, SWAPPED))
    assert [u["fmu"] for u in sa["units"].values()] == ["gear_8dof", *["ersfd_damper_standalone"] * 2]
    for u in sa["units"].values():
        u["fmu"] = u["fmu"].replace("ersfd_damper_standalone", "ersfd_damper")
    for t in (qs, sa):
        del t["scenario"]["name"], t["scenario"]["description"]
    assert sa == qs


@pytest.mark.slow
def test_quickstart_through_the_standalone_fmu_matches_the_python_damper(tmp_path):
    ref = _run(QUICKSTART, tmp_path / "python", "fmu")
    got = _run(SWAPPED, tmp_path / "standalone", "fmu")
    assert got.sizes == ref.sizes and got.sizes["step"] == 40 * 32
    names = [v for v in ref.data_vars if v.startswith(("gear.", "damper_"))]
    assert len(names) == 18
    for v in names:
        scale = np.abs(ref[v].values).max()
        err = np.abs(got[v].values - ref[v].values).max()
        assert err <= 1e-9 * scale, (v, err / scale)
    np.testing.assert_array_equal(got["iterations"].values, ref["iterations"].values)
    # the inprocess backend runs the same FMU through fmpy (and the gear slave in this process)
    inproc = _run(SWAPPED, tmp_path / "inprocess", "inprocess")
    for v in names:
        np.testing.assert_array_equal(inproc[v].values, got[v].values)


@pytest.mark.fmu
def test_native_backend_refuses_the_standalone_damper():
    with pytest.raises(ScenarioError) as exc:
        load_scenario(SWAPPED, backend="native")
    assert "ersfd_damper_standalone run with backend" in str(exc.value)


@pytest.mark.fmu
def test_validation_reports_the_refused_parameters_per_unit(capsys):
    code = cli_main(["validate", str(SWAPPED), "--set", "damper_g.h_boss_mm=0.3"])
    err = capsys.readouterr()
    text = err.out + err.err
    assert code != 0
    assert "units.damper_g.parameters" in text and "units.damper_p" not in text
    assert "no trained surrogate" in text and "h_boss: file" in text and "requested 0.0003" in text
    assert "Traceback" not in text


@pytest.mark.slow
@pytest.mark.fmu
def test_the_fmi3_standalone_fmu_in_place_of_the_fmi2_one_gives_the_same_run_bit_for_bit(sa_fmus, tmp_path):
    """ErsfdDamperStandalone3.fmu (FMI 3.0, by its path, ``memoryless = true`` as the built-in name
    declares) in place of the built-in ``ersfd_damper_standalone`` (FMI 2.0): the same C damper behind
    either API, so the same numbers to the last bit, and the same iterations."""
    text = SWAPPED.read_text()
    fmu3 = sa_fmus["ErsfdDamperStandalone3"]
    swapped3 = tmp_path / "standalone_damper3.toml"
    swapped3.write_text(
        text.replace('fmu = "ersfd_damper_standalone"', f'fmu = "{fmu3}"\nmemoryless = true', 2)
    )
    assert swapped3.read_text().count(str(fmu3)) == 2
    ref = _run(SWAPPED, tmp_path / "fmi2", "fmu")
    got = _run(swapped3, tmp_path / "fmi3", "fmu")
    assert got.sizes == ref.sizes and got.sizes["step"] == 40 * 32
    names = [v for v in ref.data_vars if v.startswith(("gear.", "damper_"))]
    assert len(names) == 18
    for v in names:
        np.testing.assert_array_equal(got[v].values, ref[v].values, err_msg=v)
    np.testing.assert_array_equal(got["iterations"].values, ref["iterations"].values)
