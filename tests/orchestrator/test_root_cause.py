"""Root cause once: a unit that cannot be built or loaded gives one problem plus a count of the problems
that only follow from it (gearcosim.scenario.dependents), and every problem with a cause of its own
is still listed."""

from __future__ import annotations

import dataclasses
import re
import shutil
import sys
from pathlib import Path

import pytest
from gearcosim.builtin import FMU_SOURCES
from gearcosim.scenario import ScenarioError, load_scenario
from gearcosim.scenario import validator as validator_module
from gearcosim.study import sweep_problems

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
STUDY = REPO / "scenarios" / "study_h020.toml"
CHECKS = {"sweep": sweep_problems}


def _break(monkeypatch, *names: str) -> None:
    """The built-in FMUs ``names`` lose their slave module (as an installation without the sources)."""
    for name in names:
        src = FMU_SOURCES[name]
        missing = Path("/nonexistent/fmus") / src.script.parent.name / src.script.name
        monkeypatch.setitem(FMU_SOURCES, name, dataclasses.replace(src, script=missing))
        monkeypatch.delitem(sys.modules, src.script.stem, raising=False)


def _issues(path: Path, overrides=(), **kw) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, list(overrides), table_checks=CHECKS, **kw)
    return err.value.issues


def _unfolded(monkeypatch, path: Path, overrides=(), **kw) -> list[tuple[str, str]]:
    """The problems as the checks report them, before the dependent ones are folded."""
    with monkeypatch.context() as m:
        m.setattr(validator_module, "root_causes_once", lambda issues, data, units: issues)
        return _issues(path, overrides, **kw)


def _count(reason: str) -> int:
    found = re.search(r"; and (\d+) dependent problems? not listed \(", reason)
    return int(found.group(1)) if found else 0


@pytest.mark.parametrize("backend", ["fmu", "inprocess", "native"])
def test_a_gear_that_cannot_be_built_or_loaded_is_one_problem(monkeypatch, backend):
    _break(monkeypatch, "Gear8Dof")
    unfolded = _unfolded(monkeypatch, QUICKSTART, backend=backend)
    issues = _issues(QUICKSTART, backend=backend)
    assert len(issues) == 1, issues
    (key, reason) = issues[0]
    assert key == "units.gear.fmu"
    verb = "build Gear8Dof" if backend == "fmu" else "load the built-in unit 'gear_8dof'"
    assert f"cannot {verb}: missing /nonexistent/fmus/gear_8dof/gear_8dof_slave.py" in reason
    # every other problem of the unfolded list is counted: 12 connections, 8 damper inputs left
    # unconnected, 12 gear outputs, the two mesh-period time forms (and the native topology)
    assert _count(reason) == len(unfolded) - 1 == 34 + (backend == "native")
    assert "(coupling.connections, " in reason and "outputs.variables" in reason


@pytest.mark.fmu
def test_units_failing_alike_are_one_problem_and_each_keeps_its_own_dependents(monkeypatch):
    _break(monkeypatch, "Gear8Dof", "ErsfdDamper")
    unfolded = _unfolded(monkeypatch, QUICKSTART)
    issues = _issues(QUICKSTART)
    assert [k for k, _ in issues] == ["units.gear.fmu", "units.damper_p.fmu"]
    gear, damper = (r for _, r in issues)
    assert "cannot build ErsfdDamper" in damper and damper.count("(the same for units.damper_g)") == 1
    # gear: 8 connections it feeds, 12 outputs, 2 time forms; dampers: 4 connections, 6 outputs
    assert (_count(gear), _count(damper)) == (22, 10)
    assert _count(gear) + _count(damper) + 3 == len(unfolded)  # + the three units' own problems


@pytest.mark.fmu
def test_a_user_fmu_file_that_is_not_there_is_one_problem(tmp_path):
    scenario = tmp_path / "scenarios" / "user_bearing.toml"  # its ../build/user_fmus is not there
    scenario.parent.mkdir()
    shutil.copy(REPO / "scenarios" / "user_bearing.toml", scenario)
    issues = _issues(scenario)
    assert len(issues) == 1, issues
    key, reason = issues[0]
    assert key == "units.damper_p.fmu"
    assert reason.startswith(f"FMU file not found: {tmp_path / 'build' / 'user_fmus' / 'LinearBearing.fmu'}")
    # 12 connections, 4 damper outputs, the 4 gear force inputs left unconnected
    assert "(the same for units.damper_g)" in reason and _count(reason) == 12 + 4 + 4


@pytest.mark.fmu
def test_a_unit_without_fmu_counts_its_dependents(tmp_path):
    text = QUICKSTART.read_text().replace('[units.damper_g]\nfmu = "ersfd_damper"\n', "[units.damper_g]\n")
    assert text != QUICKSTART.read_text()
    path = tmp_path / "s.toml"
    path.write_text(text)
    issues = _issues(path)
    assert len(issues) == 1 and issues[0][0] == "units.damper_g.fmu"
    # its 6 connections, the gear's 2 force inputs it fed, its 3 outputs
    assert issues[0][1].startswith("missing: a built-in") and _count(issues[0][1]) == 6 + 2 + 3


@pytest.mark.fmu
def test_a_sweep_over_a_broken_unit_is_counted_on_it(monkeypatch):
    _break(monkeypatch, "Gear8Dof")
    issues = _issues(STUDY)
    assert len(issues) == 1 and "sweep.parameter" in issues[0][1]


@pytest.mark.fmu
def test_problems_with_a_cause_of_their_own_stay_listed(monkeypatch, tmp_path):
    _break(monkeypatch, "Gear8Dof")
    text = QUICKSTART.read_text()
    text = text.replace('"damper_p.Fx -> gear.Fpx"', '"damper_p.Fxx -> gear.Fpx"')  # a typo on a good unit
    text = text.replace('"damper_g.eps",', '"damper_g.epsx",')
    text = text.replace(
        'mode = "iterative"', 'mode = "iterative"\norder = ["gear", "damper_p", "damper_g", "bogus"]'
    )
    path = tmp_path / "s.toml"
    path.write_text(text)
    issues = dict(_issues(path, ["master.rtol=-1"]))
    assert set(issues) == {
        "units.gear.fmu",
        "master.order",
        "master.rtol",
        "coupling.connections[4]",
        "outputs.variables[17]",
    }, issues
    assert "'bogus'" in issues["master.order"]
    assert "'damper_p.Fxx'" in issues["coupling.connections[4]"]
    assert "'epsx'" in issues["outputs.variables[17]"]


def test_native_with_a_user_fmu_keeps_its_topology_problem(monkeypatch, tmp_path):
    _break(monkeypatch, "Gear8Dof")
    path = tmp_path / "s.toml"
    path.write_text(
        QUICKSTART.read_text().replace(
            '[units.damper_g]\nfmu = "ersfd_damper"', '[units.damper_g]\nfmu = "x.fmu"'
        )
    )
    issues = dict(_issues(path, backend="native"))
    assert "native needs exactly one gear_8dof" in issues["scenario.backend"]
    assert set(issues) == {"units.gear.fmu", "units.damper_g.fmu", "scenario.backend"}


@pytest.mark.fmu
def test_a_scenario_without_broken_units_is_reported_as_before(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(QUICKSTART.read_text().replace("rtol = 1e-6", "rtol = -1"))
    assert [k for k, _ in _issues(path)] == ["master.rtol"]
