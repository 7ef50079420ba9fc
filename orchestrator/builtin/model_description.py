"""What pythonfmu 0.7 cannot write into an FMU, added after it built the zip.

pythonfmu writes variables with descriptions but no ``unit`` attribute, lists the outputs in
``ModelStructure`` without ``dependencies`` (which FMI 2.0 reads as "depends on every input"), and
knows nothing of the Python packages the FMU needs. :func:`finish_fmu` rewrites the zip once:

- ``UnitDefinitions`` (FMI 2.0 section 2.2.2) for every unit in use, and ``unit="..."`` on every Real
  variable, read from the bracket that ends its description (``"... [N s/m]"``, the slaves'
  convention; :data:`UNITS` maps it to an FMI unit with SI base-unit exponents). A Real whose bracket
  is not in :data:`UNITS` stops the build (a new variable must say its unit);
- ``dependencies`` / ``dependenciesKind`` on each output ``Unknown``: the slave class declares them
  in ``OUTPUT_DEPENDENCIES`` (output -> the inputs it depends on directly; an empty tuple = none, the
  gear's state outputs); outputs it does not list depend on every input;
- ``resources/requirements.txt``: the packages the FMU imports, with the ranges of ``pyproject.toml``
  (one source of truth; an installed gearcosim reads the same ranges from its metadata), read by the
  FMU's host check and by ``pythonfmu deploy``;
- the checked FMI binary in place of pythonfmu's (``binaries``, from
  :func:`gearcosim.builtin.pythonfmu_export.wrapper_binaries`).

Enumerations are not written: see docs/fmus.md ("Choices are Strings").
"""

from __future__ import annotations

import io
import math
import re
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path

__all__ = ["UNITS", "dependency_ranges", "finish_fmu", "requirements_text", "unit_of"]

#: Bracket unit of a description -> (FMI unit name, SI base-unit exponents, factor to SI).
UNITS: dict[str, tuple[str, dict[str, int], float]] = {
    "1": ("1", {}, 1.0),
    "s": ("s", {"s": 1}, 1.0),
    "m": ("m", {"m": 1}, 1.0),
    "m/s": ("m/s", {"m": 1, "s": -1}, 1.0),
    "m/s^2": ("m/s2", {"m": 1, "s": -2}, 1.0),
    "rad": ("rad", {"rad": 1}, 1.0),
    "rad/s": ("rad/s", {"rad": 1, "s": -1}, 1.0),
    "deg": ("deg", {"rad": 1}, math.pi / 180.0),
    "rpm": ("rpm", {"rad": 1, "s": -1}, 2.0 * math.pi / 60.0),
    "N": ("N", {"kg": 1, "m": 1, "s": -2}, 1.0),
    "N m": ("N.m", {"kg": 1, "m": 2, "s": -2}, 1.0),
    "N/m": ("N/m", {"kg": 1, "s": -2}, 1.0),
    "N s/m": ("N.s/m", {"kg": 1, "s": -1}, 1.0),
    "Pa": ("Pa", {"kg": 1, "m": -1, "s": -2}, 1.0),
    "Pa s": ("Pa.s", {"kg": 1, "m": -1, "s": -1}, 1.0),
    "kg": ("kg", {"kg": 1}, 1.0),
    "kg m^2": ("kg.m2", {"kg": 1, "m": 2}, 1.0),
}
#: Order of the schema's elements inside ``fmiModelDescription`` (FMI 2.0).
_ORDER = (
    "ModelExchange",
    "CoSimulation",
    "UnitDefinitions",
    "TypeDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "VendorAnnotations",
    "ModelVariables",
    "ModelStructure",
)


def unit_of(description: str) -> str | None:
    """The bracket unit that ends a description (``"mesh damping [N s/m]" -> "N s/m"``), or None."""
    m = re.search(r"\[([^\]]*)\]\s*$", description or "")
    return m.group(1).strip() if m else None


def dependency_ranges(pyproject: Path) -> dict[str, str]:
    """gearcosim's dependency ranges by package name: from ``pyproject.toml`` in a checkout, else
    from the installed distribution's metadata (``importlib.metadata``; extras left out)."""
    if pyproject.is_file():
        deps = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]["dependencies"]
    else:
        deps = [d for d in (metadata.requires("gearcosim") or []) if "extra ==" not in d]
    ranges = {}
    for dep in deps:
        m = re.match(r"^([A-Za-z0-9_.\-]+)(\[[^\]]*\])?\s*([^;]*)", dep)
        if m:
            ranges[m.group(1).lower()] = m.group(3).replace(" ", "").strip("()")
    return ranges


def requirements_text(packages: Sequence[str], pyproject: Path) -> str:
    """``requirements.txt`` for ``packages``, with their ranges (:func:`dependency_ranges`).

    Raises
    ------
    KeyError
        A package that gearcosim does not declare (the FMU would need an undeclared dependency).
    """
    ranges = dependency_ranges(pyproject)
    lines = [
        "# Python packages this FMU imports (ranges of gearcosim's pyproject.toml).",
        "# Install into the Python of your simulator: python -m pip install -r requirements.txt",
    ]
    for name in packages:
        if name.lower() not in ranges:
            raise KeyError(f"{name} is not a dependency of gearcosim ({pyproject} or its metadata)")
        lines.append(f"{name}{ranges[name.lower()]}")
    return "\n".join(lines) + "\n"


def _add_units(root: ET.Element, fmu_name: str) -> None:
    used: dict[str, tuple[dict[str, int], float]] = {}
    for sv in root.iter("ScalarVariable"):
        real = sv.find("Real")
        if real is None:
            continue
        bracket = unit_of(sv.get("description", ""))
        if bracket not in UNITS:
            raise ValueError(
                f"{fmu_name}: Real variable {sv.get('name')!r} has no known unit (description "
                f"{sv.get('description')!r}; known: {', '.join(UNITS)})"
            )
        name, base, factor = UNITS[bracket]
        real.set("unit", name)
        used[name] = (base, factor)
    defs = ET.Element("UnitDefinitions")
    for name, (base, factor) in sorted(used.items()):
        unit = ET.SubElement(defs, "Unit", {"name": name})
        attrs = {k: str(v) for k, v in base.items()}
        if factor != 1.0:
            attrs["factor"] = repr(factor)
        ET.SubElement(unit, "BaseUnit", attrs)
    _insert(root, defs)


def _insert(root: ET.Element, element: ET.Element) -> None:
    """Insert ``element`` at its schema position (replacing one of the same tag)."""
    old = root.find(element.tag)
    if old is not None:
        root.remove(old)
    rank = _ORDER.index(element.tag)
    pos = 0
    for i, child in enumerate(list(root)):
        if child.tag in _ORDER and _ORDER.index(child.tag) < rank:
            pos = i + 1
    root.insert(pos, element)


def _add_dependencies(root: ET.Element, dependencies: Mapping[str, Sequence[str]]) -> None:
    model_variables = root.find("ModelVariables")
    assert model_variables is not None  # in every modelDescription.xml
    variables = list(model_variables)
    index = {sv.get("name"): i + 1 for i, sv in enumerate(variables)}
    inputs = [sv.attrib["name"] for sv in variables if sv.get("causality") == "input"]
    unknown_names = set(dependencies) - set(index)
    if unknown_names:
        raise ValueError(f"OUTPUT_DEPENDENCIES names unknown outputs {sorted(unknown_names)}")
    outputs = root.find("ModelStructure/Outputs")
    for unknown in [] if outputs is None else outputs.findall("Unknown"):
        name = variables[int(unknown.attrib["index"]) - 1].attrib["name"]
        deps = list(dependencies.get(name, inputs))
        bad = [d for d in deps if d not in inputs]
        if bad:
            raise ValueError(f"output {name}: dependencies {bad} are not inputs")
        unknown.set("dependencies", " ".join(str(index[d]) for d in deps))  # "": none (FMI 2.0)
        if deps:
            unknown.set("dependenciesKind", " ".join("dependent" for _ in deps))


def finish_fmu(
    fmu: Path,
    out: Path,
    *,
    dependencies: Mapping[str, Sequence[str]],
    requirements: str,
    binaries: Mapping[str, bytes] | None = None,
) -> Path:
    """Write ``out``: the zip ``fmu`` with units, output dependencies, ``resources/requirements.txt``
    and, when given, other binaries.

    Parameters
    ----------
    fmu : Path
        The FMU pythonfmu built.
    out : Path
        Where to write the finished FMU (may not be ``fmu``).
    dependencies : mapping
        Output name -> the inputs it depends on directly (outputs not listed: every input).
    requirements : str
        Text of ``resources/requirements.txt``.
    binaries : mapping of str to bytes, optional
        Archive entries (``binaries/linux64/<id>.so``) that replace (or add to) the binaries pythonfmu put.

    Returns
    -------
    Path
        ``out``.
    """
    with zipfile.ZipFile(fmu) as src:
        infos = src.infolist()
        data = {info.filename: src.read(info) for info in infos}
    root = ET.fromstring(data["modelDescription.xml"])
    _add_units(root, fmu.stem)
    _add_dependencies(root, dependencies)
    ET.indent(root, space="  ")
    buf = io.BytesIO()
    ET.ElementTree(root).write(buf, encoding="UTF-8", xml_declaration=True)
    data["modelDescription.xml"] = buf.getvalue() + b"\n"
    data["resources/requirements.txt"] = requirements.encode("utf-8")
    names = [i.filename for i in infos if i.filename != "resources/requirements.txt"]
    for name, content in (binaries or {}).items():
        if name not in data:
            names.append(name)
        data[name] = content
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as dst:
        for name in [*names, "resources/requirements.txt"]:
            dst.writestr(name, data[name])
    return out
