"""A study report says what it is (topology, ring, load, scenario file) and why an FMU cross-check point
failed (issue 25)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest
from gearcosim.report.writer import _fmu_check_lines, study_identity
from gearcosim.study import fmu_check as fmu_check_module

SERIES = {
    "scenario": {"name": "paper_boss_thickness_series"},
    "units": {
        "gear": {"fmu": "gear_8dof", "parameters": {"support": "series", "T_p": 250.0}},
        "damper_p": {"fmu": "ersfd_damper", "parameters": {"h_boss_mm": 0.2, "ring": "elastic"}},
        "damper_g": {"fmu": "ersfd_damper", "parameters": {"h_boss_mm": 0.2, "ring": "elastic"}},
    },
}


def test_the_report_opens_with_topology_ring_load_and_scenario_file():
    info = {
        "scenario": {"path": "scenarios/paper_boss_thickness_series.toml"},
        "cases": [{"ersfd_damper.h_boss_mm": 0.15}, {"ersfd_damper.h_boss_mm": 0.25}],
    }
    (line, blank) = study_identity(info, SERIES)
    assert blank == ""
    for text in (
        "`scenarios/paper_boss_thickness_series.toml`",
        "support topology **series**",
        "ring model **elastic**",
        "load T_p = **250 N m**",
        "varied by case: ersfd_damper.h_boss_mm",
    ):
        assert text in line, (text, line)


def test_unset_parameters_are_the_units_defaults():
    base = {"units": {"gear": {"fmu": "gear_8dof"}, "d": {"fmu": "ersfd_damper", "parameters": {}}}}
    line = study_identity({}, base)[0]
    assert "support topology **parallel**" in line and "ring model **elastic**" in line
    assert "load T_p = **500 N m**" in line and "scenario `not recorded`" in line


def test_a_sweep_without_built_in_units_says_so():
    assert "no built-in gear or damper unit" in study_identity({}, {})[0]


def test_failed_cross_check_points_say_why():
    check = {
        "status": "done",
        "points": [
            {
                "case": "base",
                "value": 3000.0,
                "status": "failed",
                "message": "unit 'gear': do_step | refused",
            },
            {"case": "base", "value": 7000.0, "status": "failed"},  # a sweep.json of an older version
            {
                "case": "base",
                "value": 5000.0,
                "status": "complete",
                "n_mesh_periods": 10,
                "ptp_native": 1e-6,
                "ptp_fmu": 1.01e-6,
                "max_diff_rel_ptp": 0.02,
                "max_diff_rel_ptp_first_tenth": 0.001,
            },
        ],
    }
    rows = [r for r in _fmu_check_lines(check) if r.startswith("| base")]
    assert "failed: unit 'gear': do_step / refused" in rows[0]  # a | would break the table
    assert rows[0].count("|") == rows[2].count("|") == 8
    assert "failed: no reason recorded" in rows[1]


@pytest.fixture
def stub_check(monkeypatch):
    """fmu_check with the native side and the runs stubbed: what it records for each outcome."""
    t = [0.0, 1.0, 2.0]
    monkeypatch.setattr(fmu_check_module, "native_setup", lambda spec: None)
    monkeypatch.setattr(fmu_check_module, "native_engine", lambda setup, s: SimpleNamespace(system=None))
    monkeypatch.setattr(
        fmu_check_module,
        "simulate",
        lambda *a, **k: SimpleNamespace(t=t, y=[[0.0], [1e-6], [0.0]]),
    )
    spec = SimpleNamespace(
        values=(1000.0, 2000.0, 3000.0, 4000.0),
        fmu_check_points=2,
        cases=({},),
        parameter="gear.speed_rpm",
        base={},
        analysis=SimpleNamespace(steps_per_period=32),
    )
    return spec


def test_cross_check_records_the_message_of_a_failed_run(stub_check, monkeypatch, tmp_path):
    monkeypatch.setattr(
        fmu_check_module, "scenario_from_data", lambda *a, **k: SimpleNamespace(outputs=["gear.x_p"])
    )
    outcome = SimpleNamespace(
        status="failed", message="unit 'damper_p': contact\nat t = 0.01 s", unit_messages=[]
    )
    monkeypatch.setattr(fmu_check_module, "run_scenario", lambda *a, **k: outcome)
    res = fmu_check_module.fmu_check(stub_check, Path(tmp_path), n_mesh_periods=4)
    assert [p["status"] for p in res["points"]] == ["failed", "failed"]
    assert res["points"][0]["message"] == "unit 'damper_p': contact at t = 0.01 s"
    assert "ptp_native" not in res["points"][0]


def test_cross_check_records_a_refused_scenario(stub_check, monkeypatch, tmp_path):
    from gearcosim.scenario import ScenarioError

    def refuse(*a, **k):
        raise ScenarioError("s.toml", [("units.gear.parameters.support", "series needs ...")])

    monkeypatch.setattr(fmu_check_module, "scenario_from_data", refuse)
    res = fmu_check_module.fmu_check(stub_check, Path(tmp_path), n_mesh_periods=4)
    assert all(p["status"] == "refused" and "support" in p["message"] for p in res["points"])


def test_the_elastic_rings_report_says_whose_damper_claims_it_shows():
    """Claims 1-2 (pressure field, force against eps) are measured on the kinematic ring's model: a
    report of an elastic-ring study says so beside them (the rings' models of the scenario decide)."""
    from gearcosim.report.writer import KINEMATIC_DAMPER_NOTE, _rings

    assert _rings(SERIES) == {"elastic"}
    assert _rings({"units": {"d": {"fmu": "ersfd_damper", "parameters": {}}}}) == {"elastic"}  # the default
    kinematic = {"units": {"d": {"fmu": "ersfd_damper", "parameters": {"ring": "kinematic"}}}}
    assert _rings(kinematic) == {"kinematic"}
    assert "kinematic ring's full model" in KINEMATIC_DAMPER_NOTE
