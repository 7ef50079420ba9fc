"""The Python API: gearcosim.load_scenario / gearcosim.run and their results, as a script uses them."""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import gearcosim
import numpy as np
import pytest
from gearcosim.api import RunResult, SweepResult, _override_items
from gearcosim.scenario import ScenarioError
from gearcosim.scenario.overrides import format_value, parse_value

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"


def test_the_top_level_names_the_api() -> None:
    names = dir(gearcosim)
    for name in ("run", "load_scenario", "parameters", "RunResult", "SweepResult"):
        assert name in names and callable(getattr(gearcosim, name))


def test_a_native_run_from_python_gives_its_dataset_with_units_and_a_short_repr(tmp_path) -> None:
    r = gearcosim.run(
        QUICKSTART, set={"time.n_mesh_periods": 10}, backend="native", out=tmp_path / "o", progress=False
    )
    assert isinstance(r, RunResult) and r.status == "complete" and r.manifest["status"] == "complete"
    ds = r.dataset
    assert ds["gear.x_p"].attrs["units"] == "m" and ds.sizes["time"] == 321
    assert r.manifest["scenario"]["overrides"] == ["time.n_mesh_periods=10"]
    text = repr(r)
    assert text.startswith("<RunResult 'quickstart' (native) complete, 320/320 steps") and len(text) < 200
    # gearcosim.run stays callable once the gearcosim.run package is imported (it is, by now)
    assert isinstance(importlib.import_module("gearcosim.run"), type(gearcosim))
    again = gearcosim.run(
        QUICKSTART, set=["time.n_mesh_periods=10"], backend="native", out=tmp_path / "p", progress=False
    )
    np.testing.assert_array_equal(again.dataset["gear.x_p"].values, ds["gear.x_p"].values)


def test_a_failed_run_is_a_result_with_its_reason_not_an_exception(tmp_path) -> None:
    r = gearcosim.run(
        QUICKSTART,
        set={"time.n_mesh_periods": 20, "gear.e_p": 0.05, "gear.speed_rpm": 9000.0},
        backend="native",
        out=tmp_path / "f",
        progress=False,
    )
    assert r.status == "failed" and r.message and r.manifest["status"] == "failed"
    assert "failed" in repr(r) and len(r.dataset["time"]) >= 1


@pytest.mark.slow  # validates through the FMUs: builds them after a change of their sources (~14 s)
def test_load_scenario_takes_python_values_and_refuses_with_every_problem() -> None:
    s = gearcosim.load_scenario(
        QUICKSTART,
        set={"gear.speed_rpm": 6000, "ersfd_damper.h_boss_mm": 0.15, "master.relaxation": "constant"},
    )
    assert s.units["gear"].fmi_parameters["speed_rpm"] == 6000
    assert math.isclose(s.units["damper_p"].fmi_parameters["h_boss"], 1.5e-4)
    assert s.master.relaxation == "constant"
    with pytest.raises(ScenarioError) as err:
        gearcosim.load_scenario(QUICKSTART, set={"master.rtol": "tight", "gear.speed_rpm": -1.0})
    assert len(err.value.issues) >= 2


@pytest.mark.parametrize(
    ("value", "error"),
    [
        ("time.n_mesh_periods=3", TypeError),
        ({"a=b": 1}, ValueError),
        (["nokey"], ValueError),
        ({"k": None}, TypeError),
    ],
)
def test_bad_overrides_are_refused_with_the_form_allowed(value, error) -> None:
    with pytest.raises(error):
        _override_items(value)


def test_a_scenario_object_takes_no_overrides_in_run() -> None:
    s = gearcosim.load_scenario(QUICKSTART, backend="native")
    with pytest.raises(TypeError, match="load_scenario"):
        gearcosim.run(s, set={"time.n_mesh_periods": 1})


@pytest.mark.parametrize(
    "value", [True, False, 0, -7, 0.1, 1e-8, 1e300, -math.inf, "elastic", 'a "b" \\ é', [1, 2.5], {"x": 1}]
)
def test_python_values_round_trip_through_the_set_syntax(value) -> None:
    assert parse_value(format_value(value)) == value
    assert math.isnan(parse_value(format_value(math.nan)))


@pytest.mark.fmu
def test_a_sweep_returns_its_index_and_points(tmp_path) -> None:
    text = QUICKSTART.read_text() + (
        '\n[sweep]\nparameter = "w"\nvalues = [1.0, 1.1]\ndirections = ["up"]\n'
        'point = "duffing_standin:duffing_point"\n'
        "workers = 1\n[sweep.analysis]\ntransient_periods = 4\nmax_transient_periods = 4\n"
        "record_periods = 128\nsettle_block = 8\nk_max = 4\nlyapunov_periods = 0\nsteps_per_period = 16\n"
        "record_every = 1\norbit_periods = 2\npoincare_coords = [0, 1]\n"
    )
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    r = gearcosim.run(path, out=tmp_path / "sw", progress=False)
    assert isinstance(r, SweepResult) and r.failed == 0
    assert len(r.points) == 2 and "points" in repr(r)
    assert r.dataset.sizes and set(r.point(r.points[0]))
