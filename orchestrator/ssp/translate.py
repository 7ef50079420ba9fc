"""A flat SSP system -> scenario data (the tables a TOML scenario file holds), and that data as TOML.

The data is validated by the same :class:`gearcosim.scenario.validator.Validator` as a TOML file
(:mod:`gearcosim.ssp.load`); this module refuses only what has no place in a scenario, naming the
SSP element:

- an FMU that is not FMI 2.0 or 3.0 (FMI 1.0 units are refused by name) or not co-simulation, and an
  FMI 3.0 one with a Binary, Clock or array parameter, input or output
  (:func:`gearcosim.cosim.interface.describe_fmu3`);
- a parameter binding naming no variable of the FMU (SSP would ignore it; we refuse it, as a
  misspelt scenario key is refused), a value of another type than the variable's (an Integer may
  set a Real), a start value of a connected input, of an output or of a local variable (a scenario
  sets parameters and constant inputs only); an input neither connected nor bound keeps its FMU
  start value (FMI), written as a constant input, and one without a start value is refused;
- a Real value or connection whose units differ and cannot be converted: a value is converted, a
  connection gets the conversion as its linear transformation (``ssc:BaseUnit`` factor and offset of
  both units, defined in the SSD, else in an FMU's ``UnitDefinitions``; ``[coupling.linear]``);
  refused between units of different quantities or units nobody defines, and together with a
  ``ssc:LinearTransformation`` (whose order with the conversion is not defined here); a
  transformation into an input that is not Real;
- an ``osp:StepSizeHint`` other than the communication step;
- a system with no unit order in which only the first unit is fed by later units (the block
  iteration's leader).
"""

from __future__ import annotations

import json
import math
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gearcosim.cosim.interface import Interface, UnitError, describe_fmu
from gearcosim.scenario.values import describe
from gearcosim.ssp.safe_xml import Refusals, parse_xml
from gearcosim.ssp.ssd import Binding, SspSystem, UnitDef

__all__ = ["fmu_units", "leader_order", "scenario_data", "toml_text"]

_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def fmu_units(root: Any) -> dict[str, UnitDef]:
    """The ``UnitDefinitions`` of an FMI 2.0 or 3.0 model description (root element): the same base-unit
    exponents, factor and offset as SSP's ``ssc:BaseUnit``; a definition it cannot read is left out."""
    out = {}
    for u in root.iterfind("UnitDefinitions/Unit"):
        b = u.find("BaseUnit")
        try:
            exps = tuple(int(b.get(k, "0")) if b is not None else 0 for k in _BASE)
            factor, offset = (
                (float(b.get("factor", "1")), float(b.get("offset", "0"))) if b is not None else (1, 0)
            )
        except ValueError:
            continue
        out[u.get("name", "")] = UnitDef(exps, factor, offset)
    return out


def fmu_interface(
    path: Path, element: str, bad: Refusals, units: dict[str, UnitDef] | None = None
) -> Interface | None:
    """The interface of a component's FMU, or None after refusing it (FMI 1.0, unreadable...);
    ``units`` gets the FMU's unit definitions that it does not hold yet (the SSD's win)."""
    try:
        with zipfile.ZipFile(path) as z:
            root = parse_xml(z.read("modelDescription.xml"), f"{path.name}!modelDescription.xml")
    except KeyError:
        bad.add(element, f"{path.name} has no modelDescription.xml: not an FMU")
        return None
    except (OSError, zipfile.BadZipFile, ValueError) as exc:
        bad.add(element, f"{path.name}: not a readable FMU ({exc})")
        return None
    version = root.get("fmiVersion", "")
    if not version.startswith(("2.", "3.")):
        bad.add(
            element,
            f"{path.name} is an FMI {version or '(no version)'} FMU: only FMI 2.0 and 3.0 co-simulation "
            "FMUs run here",
        )
        return None
    for name, unit in fmu_units(root).items():
        if units is not None:
            units.setdefault(name, unit)
    try:
        return describe_fmu(path)
    except UnitError as exc:
        bad.add(element, str(exc))
        return None


def _converted(b: Binding, target_unit: str, units: Mapping[str, UnitDef]) -> float | str:
    """A Real binding's value in the variable's unit, or the reason it cannot be converted."""
    value = float(b.text)
    if not b.unit or not target_unit or b.unit == target_unit:
        return value
    src, dst = units.get(b.unit), units.get(target_unit)
    if src is None or dst is None:
        missing = b.unit if src is None else target_unit
        return f"is in {b.unit!r} and the variable in {target_unit!r}; the file defines no unit {missing!r}"
    if src.exponents != dst.exponents:
        return f"is in {b.unit!r}, which is no unit of the same quantity as the variable's {target_unit!r}"
    return (src.factor * value + src.offset - dst.offset) / dst.factor


def _value(b: Binding, var: Any, unit: str, units: Mapping[str, UnitDef]) -> Any:
    """The scenario value of a binding for the FMU variable ``var`` whose unit is ``unit`` (its
    connector's, else the FMU's), or ``ValueError`` (the reason)."""
    vtype = var.type
    allowed = {
        "Real": ("Real", "Integer"),
        "Integer": ("Integer",),
        "Enumeration": ("Enumeration", "Integer"),
        "Boolean": ("Boolean",),
        "String": ("String",),
    }[vtype]
    if b.type not in allowed:
        raise ValueError(f"an ssv:{b.type} value for {var.name!r}, which is {vtype}: give ssv:{allowed[0]}")
    text = b.text.strip()
    try:
        if vtype == "Real":
            got = _converted(b, unit, units)
            if isinstance(got, str):
                raise ValueError(f"the value {got}")
            if not math.isfinite(got):
                raise ValueError(f"{text!r} is not finite")
            return got
        if b.type == "Integer":
            return int(text)
        if vtype == "Enumeration":
            names = {n: v for v, n in var.items}
            if text in names:
                return names[text]
            raise ValueError(f"{text!r} is no item of {var.name!r} (items: {', '.join(names)})")
        if vtype == "Boolean":
            if text in ("true", "1", "false", "0"):
                return text in ("true", "1")
            raise ValueError(f"{text!r} is not true | false | 1 | 0")
    except ValueError as exc:
        if "invalid literal" in str(exc) or "could not convert" in str(exc):
            raise ValueError(f"{text!r} is not an ssv:{b.type} value") from None
        raise
    return b.text  # String: as written


def _unit_conversion(u1: str, u2: str, units: Mapping[str, UnitDef]) -> tuple[float, float] | str:
    """``(factor, offset)`` taking a value in unit ``u1`` to unit ``u2`` (``(1, 0)`` when either is
    not given or they are one unit), or the reason there is none."""
    if not u1 or not u2 or u1 == u2:
        return 1.0, 0.0
    d1, d2 = units.get(u1), units.get(u2)
    if d1 is None or d2 is None:
        return f"joins unit {u1!r} to {u2!r}, and the file defines no unit {(u1 if d1 is None else u2)!r}"
    if d1.exponents != d2.exponents:
        return f"joins unit {u1!r} to {u2!r}, units of different quantities"
    return d1.factor / d2.factor, (d1.offset - d2.offset) / d2.factor


def _linear(link: Any, ends: list[str], var: Any, units: Mapping[str, UnitDef]) -> tuple[float, float] | str:
    """The linear transformation of a link (its own, or its units' conversion), or why it has none."""
    conv = (1.0, 0.0) if link.suppress_unit_conversion else _unit_conversion(ends[0], ends[1], units)
    if isinstance(conv, str):
        return conv
    own = (link.factor, link.offset)
    if conv != (1.0, 0.0) and own != (1.0, 0.0):
        return (
            f"has a ssc:LinearTransformation and joins unit {ends[0]!r} to {ends[1]!r}: the order of the two "
            "is not defined here; give both ends one unit, or suppressUnitConversion"
        )
    factor, offset = conv if conv != (1.0, 0.0) else own
    if (factor, offset) != (1.0, 0.0) and var is not None and var.type != "Real":
        return (
            f"transforms into {var.name!r}, which is {var.type}: only Real inputs take a linear "
            "transformation"
        )
    return factor, offset


def leader_order(names: list[str], edges: set[tuple[str, str]]) -> list[str] | None:
    """An order of the units in which only the first is fed by units after it (the block
    iteration's leader), trying each unit as the leader in file order; None when there is none."""
    for leader in names:
        rest = {(a, b) for a, b in edges if b != leader and a != b}
        order, left = [leader], [n for n in names if n != leader]
        while left:
            ready = [n for n in left if not any(b == n and a in left for a, b in rest)]
            if not ready:
                break
            order.append(ready[0])
            left.remove(ready[0])
        if not left:
            return order
    return None


def scenario_data(
    system: SspSystem, fmus: Mapping[str, Path], bad: Refusals, fmu_text: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """The scenario tables of a flat system.

    Parameters
    ----------
    system : SspSystem
    fmus : mapping
        Component name -> its FMU file on disk (components without one were refused already).
    bad : Refusals
        Gets every problem.
    fmu_text : mapping, optional
        Component name -> the ``fmu`` value to write (default: the absolute path).
    """
    units: dict[str, dict[str, Any]] = {}
    unit_defs = dict(system.units)  # the SSD's, then those of the FMUs
    ifaces: dict[str, Interface] = {}
    for name, comp in system.components.items():
        if name not in fmus:
            continue
        iface = fmu_interface(fmus[name], comp.element, bad, unit_defs)
        if iface is None:
            continue
        ifaces[name] = iface
        fmu = (fmu_text or {}).get(name, str(fmus[name]))
        units[name] = _unit_table(system, name, iface, fmus[name], fmu, bad=bad, unit_defs=unit_defs)
    connections, linear = _coupling(system, ifaces, bad, unit_defs)
    data: dict[str, Any] = {"scenario": {"name": system.name or "ssp", "backend": "fmu"}}
    if system.description:
        data["scenario"]["description"] = system.description
    time = {
        "start": system.start,
        "stop": system.stop,
        "step": system.step,
        "record_every": system.record_every,
    }
    data["time"] = {k: v for k, v in time.items() if v is not None}
    master = _master_table(system, units, bad)
    if master:
        data["master"] = master
    data["units"] = units
    data["coupling"] = {"connections": connections, **({"linear": linear} if linear else {})}
    if system.outputs is not None:
        data["outputs"] = {"variables": system.outputs}
    return data


def _unit_table(
    system: SspSystem,
    name: str,
    iface: Interface,
    path: Path,
    fmu: str,
    *,
    bad: Refusals,
    unit_defs: dict[str, UnitDef],
) -> dict[str, Any]:
    """The ``[units.NAME]`` table of component ``name`` (its FMU file ``path`` with interface
    ``iface``, written as ``fmu``): parameters and inputs of its bindings, start values of the inputs
    nobody sets, ``memoryless``; every problem into ``bad``."""
    comp = system.components[name]
    fed = {link.target for link in system.links}
    for con in comp.connectors.values():
        if con.name not in iface.variables:
            bad.add(f"{comp.element}: connector {con.name!r}", f"no variable of that name in {path.name}")
    unit: dict[str, Any] = {"fmu": fmu}
    params, inputs = _bound_values(system, name, iface, path, bad=bad, unit_defs=unit_defs)
    for var in iface.variables.values():  # FMI: an input nobody sets keeps its start value
        if var.causality == "input" and (name, var.name) not in fed and var.name not in inputs:
            if var.start is None:
                bad.add(
                    comp.element,
                    f"input {var.name!r} is neither connected nor bound, and its FMU gives no start "
                    "value: connect it or bind a value to it",
                )
            else:
                inputs[var.name] = var.start
    if params:
        unit["parameters"] = params
    if inputs:
        unit["inputs"] = inputs
    if comp.memoryless is not None:
        unit["memoryless"] = comp.memoryless
    if comp.step_hint and system.step and not math.isclose(comp.step_hint, system.step, rel_tol=1e-9):
        bad.add(
            comp.element,
            f"osp:StepSizeHint {comp.step_hint:g} s: the master steps every unit with one "
            f"communication step ({system.step:g} s); remove the hint",
        )
    return unit


def _bound_values(
    system: SspSystem,
    name: str,
    iface: Interface,
    path: Path,
    *,
    bad: Refusals,
    unit_defs: dict[str, UnitDef],
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The parameter values and input start values the bindings of component ``name`` set (each in
    the variable's unit); a binding that cannot be set goes into ``bad``."""
    comp = system.components[name]
    fed = {link.target for link in system.links}
    params: dict[str, Any] = {}
    inputs: dict[str, Any] = {}
    for b in comp.bindings:
        el = f"{b.where}: ssv:Parameter {b.name!r}"
        var = iface.variables.get(b.name)
        if var is None:
            pnames = ", ".join(iface.names("parameter")) or "none"
            bad.add(el, f"no variable {b.name!r} in {path.name} (its parameters: {pnames})")
            continue
        try:
            connector = comp.connectors.get(b.name)
            con_unit = connector.unit if connector is not None else None
            value = _value(b, var, con_unit or var.unit, unit_defs)
        except ValueError as exc:
            bad.add(el, str(exc))
            continue
        if var.causality == "parameter":
            params[b.name] = value
        elif var.causality == "input" and (name, b.name) not in fed:
            inputs[b.name] = value
        elif var.causality == "input":
            bad.add(
                el,
                f"a start value of {b.name!r}, an input fed by a connection: the connection gives its value",
            )
        else:
            bad.add(
                el,
                f"{b.name!r} is {describe(var)}: a binding may set parameters and "
                "inputs that are not connected",
            )
    return params, inputs


def _coupling(
    system: SspSystem, ifaces: Mapping[str, Interface], bad: Refusals, unit_defs: dict[str, UnitDef]
) -> tuple[list[str], dict[str, dict[str, float]]]:
    """The ``coupling`` connections of the system's links, and the ``linear`` factor and offset of each
    link whose ends' units differ (by target); problems into ``bad``."""
    connections, linear = [], {}
    for link in system.links:
        (su, sv), (tu, tv) = link.source, link.target
        connections.append(f"{su}.{sv} -> {tu}.{tv}")
        if su not in ifaces or tu not in ifaces:
            continue
        ends = []
        for u, v in ((su, sv), (tu, tv)):
            connector = system.components[u].connectors.get(v)
            var = ifaces[u].variables.get(v)
            con_unit = connector.unit if connector is not None and connector.unit else None
            ends.append(con_unit or (var.unit if var else ""))
        got = _linear(link, ends, ifaces[tu].variables.get(tv), unit_defs)
        if isinstance(got, str):
            bad.add(link.element, got)
        elif got != (1.0, 0.0):
            linear[f"{tu}.{tv}"] = {"factor": got[0], "offset": got[1]}
    return connections, linear


def _master_table(system: SspSystem, units: Mapping[str, Any], bad: Refusals) -> dict[str, Any]:
    """The ``master`` table: the system's, with the order of the ``units`` when it is not file order
    (the block iteration's leader first; refused into ``bad`` when there is none)."""
    master = dict(system.master)
    names = [n for n in system.components if n in units]
    order = system.order
    if order is None and names:
        order = leader_order(names, {(lk.source[0], lk.target[0]) for lk in system.links})
        if order is None:
            bad.add(
                "ssd:Connections",
                "no order of the units in which only the first is fed by units after it (the master's "
                "block iteration has one leader); the connections form more than one loop",
            )
    if order and order != names:
        master["order"] = order
    return master


_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _string(v: str) -> str:
    """A TOML basic string (JSON's escapes are TOML's; DEL must be escaped too)."""
    return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")


def _key(k: str) -> str:
    return k if _BARE.match(k) else _string(k)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        if len(v) > 3:
            return "[\n" + "".join(f"    {_toml_value(x)},\n" for x in v) + "]"
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def toml_text(data: Mapping[str, Any], header: str = "") -> str:
    """Scenario data as the text of a TOML scenario file (tables of scalars and arrays, and
    ``[units.NAME]`` with its ``parameters`` and ``inputs`` sub-tables)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]

    def table(name: str, t: Mapping[str, Any]) -> None:
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict)}
        lines.extend(["", f"[{name}]"] + [f"{_key(k)} = {_toml_value(v)}" for k, v in scalars.items()])
        for k, v in t.items():
            if isinstance(v, dict):
                table(f"{name}.{_key(k)}", v)

    for name, t in data.items():
        if name == "units":
            for uname, u in t.items():
                table(f"units.{_key(uname)}", u)
        else:
            table(name, t)
    return "\n".join(lines).lstrip("\n") + "\n"
