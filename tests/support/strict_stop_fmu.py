"""The C test FMU ``tests/support/c_fmus/gcs_strict_stop.c`` (FMI 2.0): refuses a step past its stop
time, and logs on request (its parameter ``log_each_step``)."""

from __future__ import annotations

from pathlib import Path

from gearcosim.builtin.c_fmu import build_c_fmu

SOURCE = Path(__file__).resolve().parent / "c_fmus" / "gcs_strict_stop.c"

DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="GcsStrictStop" guid="{5e0c7a51-3f7d-4c2e-8a59-strictstop}"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="GcsStrictStop" canHandleVariableCommunicationStepSize="true"/>
  <LogCategories>
    <Category name="logStatusWarning"/>
    <Category name="logStatusError"/>
    <Category name="logEvents"/>
  </LogCategories>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="log_each_step" valueReference="1" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def build_strict_stop_fmu(folder: Path) -> Path:
    """``GcsStrictStop.fmu`` compiled into ``folder``."""
    return build_c_fmu(
        folder / "GcsStrictStop.fmu",
        model_description=DESCRIPTION,
        model_identifier="GcsStrictStop",
        fmi_version="2.0",
        sources=[SOURCE],
    )
