"""A scenario as an SSP 1.0 file: the FMUs, their parameter bindings, the wiring, the experiment.

``gearcosim export-ssp SCENARIO --out FILE.ssp`` writes one zip (the System Structure and
Parameterization standard, SSP 1.0):

- ``SystemStructure.ssd``: one ``ssd:System`` named after the scenario, with one ``ssd:Component``
  per unit (``source="resources/<file>.fmu"``, its input and output connectors typed as in the FMU,
  with their physical units where they are known), inline ``ssd:ParameterBindings`` (an
  ``ssv:ParameterSet`` with the unit's parameters in SI and FMU names, and its constant inputs as
  start values), one ``ssd:Connection`` per scenario connection (with its ``ssc:LinearTransformation``
  when ``[coupling.linear]`` gives one), ``ssd:Units`` for the units used,
  and ``ssd:DefaultExperiment`` with the scenario's start and stop time and, as an Open Simulation
  Platform annotation that libcosim reads, its communication step (``osp:FixedStepAlgorithm``), and,
  as our own annotation (type ``org.gearcosim``) that ``gearcosim run FILE.ssp`` reads back, the step,
  ``record_every``, the master settings, the unit order, the recorded outputs and each unit's
  ``memoryless`` flag (other hosts skip it, as the standard says of unknown annotations);
- ``resources/``: each FMU file once (both dampers share one file); a damper unit naming a trained
  surrogate (``surrogate = "s.npz"``) is exported as the ``ErsfdDamper.fmu`` build that carries the
  file, its ``surrogate_file`` bound to that copy, so the package does not depend on this machine.

What SSP cannot carry (decisions; also in docs/fmu_hosts.md): our master's block iteration, its
tolerances and relaxation are ours, not the standard's; a host runs the system with its own
algorithm (libcosim: fixed-step Jacobi). Recorded outputs are a host's choice, not part of the file.
"""

from __future__ import annotations

import math
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from gearcosim.builtin import build_fmu, builtin_fmu_path
from gearcosim.cosim.interface import Variable, physical_unit
from gearcosim.files import write_atomic
from gearcosim.scenario import Scenario, UnitSpec
from gearcosim.scenario.surrogate_file import PARAMETER, bundled_value

__all__ = ["PARAMETER_SET", "SI_BASE_UNITS", "export_ssp", "host_step", "system_structure"]

#: The name of every component's ``ssv:ParameterSet``: one set for the whole system, as hosts that
#: apply one named set to every component take it (Ecos: ``init(parameter_set="initialValues")``;
#: libcosim: the named set, or by default each component's first set).
PARAMETER_SET = "initialValues"

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    # our own annotation (type "org.gearcosim"), read back by gearcosim.ssp (the same URI there)
    "gcs": "urn:gearcosim:ssp-annotations:1",
}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)

#: Physical units of our variables -> SI base-unit exponents (ssc:BaseUnit attributes), for ssd:Units.
#: A unit not listed here is left off its connector rather than declared wrongly.
SI_BASE_UNITS: dict[str, dict[str, int]] = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s^2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N s/m": {"kg": 1, "s": -1},
    "N m": {"kg": 1, "m": 2, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Pa s": {"kg": 1, "m": -1, "s": -1},
    "kg": {"kg": 1},
    "kg m^2": {"kg": 1, "m": 2},
}
_TYPES = {
    "Real": "Real",
    "Integer": "Integer",
    "Enumeration": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _value_text(vtype: str, value: Any) -> str:
    if vtype == "Boolean":
        return "true" if value else "false"
    if vtype == "Real":
        return repr(float(value))
    return str(value)


def _annotation(element: ET.Element) -> ET.Element:
    """A new ``ssc:Annotation`` of ours (type ``org.gearcosim``) in the element's ``ssd:Annotations``."""
    anns = ET.SubElement(element, _q("ssd", "Annotations"))
    return ET.SubElement(anns, _q("ssc", "Annotation"), {"type": "org.gearcosim"})


def _unit_of(var: Variable) -> str | None:
    unit = physical_unit(var.description)
    return unit if unit in SI_BASE_UNITS else None


def _fmu_files(scenario: Scenario) -> dict[str, Path]:
    """Unit name -> its FMU file (built-ins built first when missing or stale)."""
    out = {}
    for name in scenario.order:
        spec = scenario.units[name]
        if bundled_value(spec) is not None:  # self-contained: the FMU carries the unit's surrogate file
            assert spec.surrogate is not None  # bundled_value is None without one
            out[name] = build_fmu("ErsfdDamper", surrogate=spec.surrogate.path)
        else:
            out[name] = spec.path if spec.path is not None else builtin_fmu_path(spec.builtin)
    return out


def system_structure(scenario: Scenario, sources: Mapping[str, str]) -> ET.ElementTree:
    """The ``SystemStructure.ssd`` of a validated scenario.

    Parameters
    ----------
    scenario : Scenario
        Validated, with the units' interfaces.
    sources : mapping
        Unit name -> the FMU's path inside the SSP (``resources/X.fmu``).
    """
    root = ET.Element(
        _q("ssd", "SystemStructureDescription"),
        {"version": "1.0", "name": scenario.name, "generationTool": "gearcosim export-ssp"},
    )
    system = ET.SubElement(root, _q("ssd", "System"), {"name": scenario.name})
    if scenario.description:
        system.set("description", scenario.description)
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    used_units: set[str] = set()
    connected = {c.source for c in scenario.connections} | {c.target for c in scenario.connections}
    for name in scenario.order:
        comp = ET.SubElement(
            elements,
            _q("ssd", "Component"),
            {"name": name, "type": "application/x-fmu-sharedlibrary", "source": sources[name]},
        )
        _component(comp, name, scenario.units[name], connected, used_units)
    _connections(ET.SubElement(system, _q("ssd", "Connections")), scenario)
    if used_units:
        units_el = ET.SubElement(root, _q("ssd", "Units"))
        for unit in sorted(used_units):
            u = ET.SubElement(units_el, _q("ssc", "Unit"), {"name": unit})
            ET.SubElement(u, _q("ssc", "BaseUnit"), {k: str(v) for k, v in SI_BASE_UNITS[unit].items()})
    _default_experiment(root, scenario)
    ET.indent(root)
    return ET.ElementTree(root)


def _component(
    comp: ET.Element, name: str, spec: UnitSpec, connected: set[str], used_units: set[str]
) -> None:
    """Fill the ``ssd:Component`` of unit ``name``: its connectors (inputs, and the outputs in
    ``connected``; their units into ``used_units``), its parameter bindings and our annotation."""
    assert spec.interface is not None  # validated, with the units' interfaces
    connectors = ET.SubElement(comp, _q("ssd", "Connectors"))
    for var in spec.interface.variables.values():
        if var.causality not in ("input", "output") or var.type not in _TYPES:
            continue
        if var.causality == "output" and f"{name}.{var.name}" not in connected:
            continue  # outputs nobody reads stay off the structure (a host may record any)
        con = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": var.name, "kind": var.causality})
        typed = ET.SubElement(con, _q("ssc", _TYPES[var.type]))
        unit = _unit_of(var) if var.type == "Real" else None
        if unit:
            typed.set("unit", unit)
            used_units.add(unit)
    values = {**spec.fmi_parameters, **spec.inputs}
    if (bundled := bundled_value(spec)) is not None:
        values[PARAMETER] = bundled  # the copy inside the exported FMU, not this machine's path
    if values:
        bindings = ET.SubElement(comp, _q("ssd", "ParameterBindings"))
        binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"))
        pv = ET.SubElement(binding, _q("ssd", "ParameterValues"))
        pset = ET.SubElement(pv, _q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
        params = ET.SubElement(pset, _q("ssv", "Parameters"))
        for vname, value in values.items():
            vtype = spec.interface.variables[vname].type
            p = ET.SubElement(params, _q("ssv", "Parameter"), {"name": vname})
            ET.SubElement(p, _q("ssv", _TYPES[vtype]), {"value": _value_text(vtype, value)})
    ann = _annotation(comp)
    ET.SubElement(ann, _q("gcs", "Unit"), {"memoryless": _value_text("Boolean", spec.memoryless)})


def _connections(conns: ET.Element, scenario: Scenario) -> None:
    """Fill ``ssd:Connections`` with the scenario's connections (and their linear transformations)."""
    for c in scenario.connections:
        conn = ET.SubElement(
            conns,
            _q("ssd", "Connection"),
            {
                "startElement": c.source_unit,
                "startConnector": c.source_var,
                "endElement": c.target_unit,
                "endConnector": c.target_var,
            },
        )
        if c.linear:  # [coupling.linear]
            lin = {"factor": repr(float(c.factor)), "offset": repr(float(c.offset))}
            ET.SubElement(conn, _q("ssc", "LinearTransformation"), lin)


def _default_experiment(root: ET.Element, scenario: Scenario) -> None:
    """Add the ``ssd:DefaultExperiment``: start and stop (s), the step as the OSP annotation gives it,
    and ours with the step, recording, master settings, order and outputs."""
    exp = ET.SubElement(
        root,
        _q("ssd", "DefaultExperiment"),
        {"startTime": repr(float(scenario.start)), "stopTime": repr(float(scenario.stop))},
    )
    annotations = ET.SubElement(exp, _q("ssd", "Annotations"))
    ann = ET.SubElement(annotations, _q("ssc", "Annotation"))
    ann.set("type", "com.opensimulationplatform")
    alg = ET.SubElement(ann, _q("osp", "Algorithm"))
    ET.SubElement(alg, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": host_step(scenario.step)[0]})
    ours = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": "org.gearcosim"})
    run = {"step": repr(float(scenario.step)), "recordEvery": str(scenario.record_every)}
    ours = ET.SubElement(ours, _q("gcs", "Experiment"), run)  # an annotation holds one element
    master = {
        k: _value_text("Real" if isinstance(v, float) else "", v) for k, v in vars(scenario.master).items()
    }
    ET.SubElement(ours, _q("gcs", "Master"), master)
    order = ET.SubElement(ours, _q("gcs", "Order"))
    for name in scenario.order:
        ET.SubElement(order, _q("gcs", "Element"), {"name": name})
    outputs = ET.SubElement(ours, _q("gcs", "Outputs"))
    for name in scenario.outputs:
        ET.SubElement(outputs, _q("gcs", "Variable"), {"name": name})


def _libcosim_ns(seconds: float) -> int:
    """The nanoseconds libcosim makes of a step (``cosim::to_duration``: a ``duration_cast`` of the
    seconds to integer nanoseconds, which truncates ``seconds * 1e9``)."""
    return int(seconds * 1e9)


def host_step(step: float) -> tuple[str, str | None]:
    """The step as the OSP annotation gives it to other hosts, and a note when that is not ``step``.

    libcosim keeps time in whole nanoseconds and truncates ``step * 1e9`` (the step of
    ``steps_per_mesh_period = 32`` at 5000 rpm, ``7.978723404255319e-06``, runs as 7978 ns; even a
    decimal of whole nanoseconds can fall one short: ``1.57e-05 * 1e9 = 15699.999999999998``). So:

    - a step of whole nanoseconds that libcosim reads as such is written as the shortest decimal that
      reads back as the same double (``8e-06`` for a step given as ``8e-6``): no note;
    - a step of whole nanoseconds that libcosim would read one short is written one unit in the last
      place above (``1.5700000000000002e-05``), with a note;
    - any other step is rounded to the nearest nanosecond (``7.979e-06``), with a note.

    Our own annotation keeps the exact step, so ``gearcosim run FILE.ssp`` runs the scenario's steps
    bit for bit.

    Parameters
    ----------
    step : float
        The scenario's communication step (s), > 0.

    Returns
    -------
    text : str
        ``osp:FixedStepAlgorithm baseStepSize``.
    note : str or None
        Why ``text`` differs from ``step``, for the user.
    """
    whole = round(step * 1e9)
    if whole < 1:
        return repr(float(step)), (
            f"the step {step!r} s is under a nanosecond: libcosim (time in whole nanoseconds) cannot run it"
        )
    exact = abs(step * 1e9 - whole) <= 1e-9 * whole
    given = float(step) if exact else whole / 1e9
    text = given
    while _libcosim_ns(text) < whole:  # truncated one short: the next double up
        text = math.nextafter(text, math.inf)
    if exact and text == step:
        return repr(float(step)), None
    why = (
        f"the step {step!r} s is not a whole number of nanoseconds: the SSP gives other hosts {text!r} s"
        if not exact
        else f"the step {step!r} s would be read by libcosim as {_libcosim_ns(step)} ns (it truncates "
        f"step * 1e9 = {step * 1e9!r}): the SSP gives other hosts {text!r} s, {whole} ns there"
    )
    return repr(text), (
        f"{why} (libcosim keeps time in whole nanoseconds and truncates), and 'gearcosim run' of the file "
        "the exact step"
        + ("" if exact else "; give --step in whole nanoseconds (e.g. --step 8e-6) for one step everywhere")
    )


def export_ssp(scenario: Scenario, out: str | os.PathLike) -> Path:
    """Write a validated scenario as an SSP 1.0 file (atomically); returns its path.

    Parameters
    ----------
    scenario : Scenario
        Validated (any backend: built-in units are exported as their FMUs).
    out : path-like
        The ``.ssp`` file to write (its folder must exist).
    """
    out = Path(out)
    files = _fmu_files(scenario)
    names: dict[Path, str] = {}
    for path in files.values():
        if path not in names:
            stem, k = path.stem, 1
            while f"resources/{stem}.fmu" in names.values():
                stem, k = f"{path.stem}_{k}", k + 1
            names[path] = f"resources/{stem}.fmu"
    sources = {unit: names[path] for unit, path in files.items()}
    tree = system_structure(scenario, sources)
    root = tree.getroot()
    assert root is not None  # system_structure builds the tree from its root element

    def write(tmp: Path) -> None:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("SystemStructure.ssd", ET.tostring(root, encoding="UTF-8", xml_declaration=True))
            for path, arc in names.items():
                z.write(path, arc)

    return write_atomic(out, write)
