"""GcsTypes3, a small FMI 3.0 co-simulation test FMU (``c_fmus/gcs_types3.c`` says what it computes),
built with :func:`gearcosim.builtin.c_fmu.build_c_fmu`, and model descriptions the master must refuse
(they need no binary: the refusal comes from the model description)."""

from __future__ import annotations

import zipfile
from pathlib import Path

from gearcosim.builtin.c_fmu import build_c_fmu

C_FMUS = Path(__file__).resolve().parent / "c_fmus"
TOKEN = "{gcs-types3-0001}"

#: name, value reference, FMI 3.0 type, causality, variability, extra attributes.
VARIABLES: list[tuple[str, int, str, str, str, str]] = [
    ("time", 0, "Float64", "independent", "continuous", ""),
    ("k", 1, "Float64", "parameter", "fixed", 'start="1"'),
    ("t_end", 2, "Float64", "parameter", "fixed", 'start="1e300"'),
    ("end_mode", 3, "Int32", "parameter", "fixed", 'start="1"'),
    ("gain", 4, "Int8", "parameter", "fixed", 'start="2"'),
    ("label", 5, "String", "parameter", "fixed", ""),
    ("seed", 6, "UInt64", "parameter", "fixed", 'start="0"'),
    ("u", 10, "Float64", "input", "continuous", 'start="0"'),
    ("f32", 11, "Float32", "input", "continuous", 'start="0"'),
    ("i8", 12, "Int8", "input", "discrete", 'start="0"'),
    ("u8", 13, "UInt8", "input", "discrete", 'start="0"'),
    ("i16", 14, "Int16", "input", "discrete", 'start="0"'),
    ("u16", 15, "UInt16", "input", "discrete", 'start="0"'),
    ("i32", 16, "Int32", "input", "discrete", 'start="0"'),
    ("u32", 17, "UInt32", "input", "discrete", 'start="0"'),
    ("i64", 18, "Int64", "input", "discrete", 'start="0"'),
    ("u64", 19, "UInt64", "input", "discrete", 'start="0"'),
    ("b", 20, "Boolean", "input", "discrete", 'start="false"'),
    ("s", 21, "String", "input", "discrete", ""),
    ("e", 22, "Enumeration", "input", "discrete", 'declaredType="Mode" start="1"'),
    ("x", 30, "Float64", "output", "continuous", 'initial="exact" start="1"'),
    ("y32", 31, "Float32", "output", "continuous", ""),
    ("y8", 32, "Int8", "output", "discrete", ""),
    ("yu8", 33, "UInt8", "output", "discrete", ""),
    ("y16", 34, "Int16", "output", "discrete", ""),
    ("yu16", 35, "UInt16", "output", "discrete", ""),
    ("y32i", 36, "Int32", "output", "discrete", ""),
    ("yu32", 37, "UInt32", "output", "discrete", ""),
    ("y64", 38, "Int64", "output", "discrete", ""),
    ("yu64", 39, "UInt64", "output", "discrete", ""),
    ("yb", 40, "Boolean", "output", "discrete", ""),
    ("ys", 41, "String", "output", "discrete", ""),
    ("ye", 42, "Enumeration", "output", "discrete", 'declaredType="Mode"'),
    ("steps", 43, "Int32", "output", "discrete", 'initial="exact" start="0"'),
    ("blob", 50, "Binary", "local", "discrete", ""),  # a local Binary: left out, never read
]

#: Output value reference -> the input it depends on directly (x and steps: none).
FEEDTHROUGH = {31: 11, 32: 12, 33: 13, 34: 14, 35: 15, 36: 16, 37: 17, 38: 18, 39: 19, 40: 20, 41: 21, 42: 22}


def _variable(name: str, vr: int, fmi_type: str, causality: str, variability: str, extra: str) -> str:
    start = ""
    if fmi_type == "String":
        start = '<Start value="u"/>' if name == "label" else '<Start value=""/>'
    attrs = f'name="{name}" valueReference="{vr}" causality="{causality}" variability="{variability}" {extra}'
    return (
        f"    <{fmi_type} {attrs.strip()}>{start}</{fmi_type}>"
        if start
        else f"    <{fmi_type} {attrs.strip()}/>"
    )


def model_description(
    variables: list[tuple[str, int, str, str, str, str]] = VARIABLES,
    interfaces: str = '<CoSimulation modelIdentifier="GcsTypes3" canGetAndSetFMUState="true" '
    'canSerializeFMUState="true" canHandleVariableCommunicationStepSize="true"/>',
) -> str:
    """The ``modelDescription.xml`` of GcsTypes3 (or of a variant with other variables or interfaces)."""
    outputs = "\n".join(
        f'    <Output valueReference="{vr}" dependencies="{FEEDTHROUGH.get(vr, "")}"/>'
        for _, vr, _, causality, _, _ in variables
        if causality == "output"
    )
    body = "\n".join(_variable(*v) for v in variables)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="GcsTypes3" instantiationToken="{TOKEN}"
  generationTool="gearcosim tests">
  {interfaces}
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="off" value="1"/><Item name="on" value="2"/></EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
{body}
  </ModelVariables>
  <ModelStructure>
{outputs}
  </ModelStructure>
</fmiModelDescription>
"""


def build_types3(out_dir: Path) -> Path:
    """Compile GcsTypes3 into ``out_dir/GcsTypes3.fmu``."""
    return build_c_fmu(
        out_dir / "GcsTypes3.fmu",
        model_description=model_description(),
        model_identifier="GcsTypes3",
        fmi_version="3.0",
        sources=[C_FMUS / "gcs_types3.c", C_FMUS / "gcs_fmi3_stubs.c"],
    )


def xml_only_fmu(path: Path, description: str) -> Path:
    """An FMU of a model description only (no binary): enough for what is refused when it is read."""
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", description)
    return path
