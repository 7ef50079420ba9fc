"""A unit that ends the simulation itself (FMI 2.0: ``fmi2DoStep`` returns ``fmi2Discard`` and
``fmi2GetBooleanStatus(fmi2Terminated)`` is true, as the Reference FMUs' Stair does) completes the run
there, with its data and a note; a plain ``fmi2Discard`` is still a failure that names the unit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from faultkit import cli, manifest
from gearcosim.builtin.c_fmu import build_c_fmu

SOURCE = Path(__file__).resolve().parents[1] / "support" / "c_fmus" / "gcs_terminating.c"

DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="GcsTerminating" guid="{6a1f2d7e-0b1c-4e55-9d6a-terminating}"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="GcsTerminating" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="t_end" valueReference="1" causality="parameter" variability="fixed">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="say_terminated" valueReference="2" causality="parameter" variability="fixed">
      <Real start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def terminating_fmu(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cfmu") / "GcsTerminating.fmu"
    return build_c_fmu(
        out,
        model_description=DESCRIPTION,
        model_identifier="GcsTerminating",
        fmi_version="2.0",
        sources=[SOURCE],
    )


def _scenario(tmp_path: Path, fmu: Path, say_terminated: float) -> Path:
    path = tmp_path / "ends.toml"
    path.write_text(
        f"""[scenario]
name = "ends"
backend = "fmu"
[time]
start = 0.0
stop = 1.0
step = 0.01
[master]
mode = "explicit"
[units.u]
fmu = "{fmu}"
[units.u.parameters]
t_end = 0.305
say_terminated = {say_terminated}
[outputs]
variables = ["u.y"]
transient_fraction = 0.0
"""
    )
    return path


@pytest.mark.slow
def test_a_unit_that_ends_the_simulation_completes_the_run_there(tmp_path, capsys, terminating_fmu):
    scenario = _scenario(tmp_path, terminating_fmu, 1.0)
    code, out, err = cli(["run", scenario, "--out", tmp_path / "run"], capsys)
    assert code == 0, err
    m = manifest(tmp_path / "run")
    assert m["status"] == "complete" and not m["error"]
    assert m["ended_by"]["unit"] == "u" and m["ended_by"]["t"] == pytest.approx(0.30)
    assert any("fmi2Terminated = true" in n and "before time.stop = 1 s" in n for n in m["notes"])
    data = np.genfromtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", names=True)
    assert data["time"][-1] == pytest.approx(0.30) and data["uy"][-1] == pytest.approx(0.30)
    assert "ended the simulation at t = 0.3 s" in out + err


@pytest.mark.slow
def test_a_unit_that_ends_inside_its_last_step_keeps_that_row(tmp_path, capsys, terminating_fmu):
    """The unit got to its end (t_end = 0.305 s) inside the step from 0.30 s and says so through
    fmi2LastSuccessfulTime: its outputs there are the last row (fmusim and the Reference FMUs' results
    keep the Stair's row at its end, t = 9 s, counter 10)."""
    scenario = _scenario(tmp_path, terminating_fmu, 2.0)
    code, out, err = cli(["run", scenario, "--out", tmp_path / "run"], capsys)
    assert code == 0, err
    m = manifest(tmp_path / "run")
    assert m["status"] == "complete" and m["ended_by"]["t"] == pytest.approx(0.305)
    data = np.genfromtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", names=True)
    assert data["time"][-2:] == pytest.approx([0.30, 0.305]) and data["uy"][-1] == pytest.approx(0.305)
    assert "ended the simulation at t = 0.305 s" in out + err


@pytest.mark.fmu
def test_a_plain_discard_is_a_failure_naming_the_unit(tmp_path, capsys, terminating_fmu):
    scenario = _scenario(tmp_path, terminating_fmu, 0.0)
    code, _, err = cli(["run", scenario, "--out", tmp_path / "run"], capsys)
    assert code == 1, err
    m = manifest(tmp_path / "run")
    assert m["status"] == "failed" and "unit 'u': doStep(t=0.3 s" in m["error"] and "ended_by" not in m


@pytest.mark.fmu
def test_a_refused_step_of_a_pythonfmu_fmu_is_a_failure_though_it_reports_terminated():
    """pythonfmu's C wrapper reports fmi2Terminated = true after every discard (its fmi2DoStep sets
    wantsToTerminate whenever do_step returns False): for such an FMU the flag says nothing, and the
    refused step is a UnitError with the slave's reason, never UnitTerminated."""
    from gearcosim.builtin import builtin_fmu_path
    from gearcosim.cosim.fmu_unit import FmuUnit
    from gearcosim.cosim.interface import UnitError, UnitTerminated, describe_fmu

    path = builtin_fmu_path("ersfd_damper")
    assert describe_fmu(path).generation_tool.startswith("PythonFMU")
    assert not describe_fmu(path).reports_termination
    unit = FmuUnit("d", path, memoryless=True)
    try:
        unit.initialize(0.0, 1.0, {})
        unit.set_value("x", float("nan"))
        with pytest.raises(UnitError) as err:
            unit.do_step(0.0, 1e-5)
        assert not isinstance(err.value, UnitTerminated)
        assert unit._fmu.getBooleanStatus(3)  # fmi2Terminated: pythonfmu's flag, true after any discard
        assert "refused (fmi2Discard)" in str(err.value) and "input x = nan is not finite" in str(err.value)
    finally:
        unit.terminate()
