"""An SSD (``SystemStructure.ssd``) read into a flat system: components, links, experiment, units.

What is read, and what is refused (each with the element and the reason, all at once):

- ``ssd:Component`` of type ``application/x-fmu-sharedlibrary`` (the default) with a relative
  ``source``; other types (a nested ``.ssd``/``.ssp`` as a component) and ``implementation =
  "ModelExchange"`` are refused. Its ``ssd:Connectors`` (kind, type, unit) and
  ``ssd:ParameterBindings``: inline ``ssv:ParameterSet`` or an ``.ssv`` file (``source``, relative to
  the SSD), in order (a later binding of a name wins, as in libcosim), with ``prefix``; a
  ``ssd:ParameterMapping`` and ``sourceBase = "component"`` are refused.
- Nested ``ssd:System`` elements are flattened: their components become units named
  ``SYSTEM_COMPONENT`` and a connection through a system's connector is traced to its ends. A
  system's parameter bindings go to its components by the names' dotted prefix
  (``COMPONENT.VARIABLE``, or a binding ``prefix="COMPONENT."``), after the components' own (the
  system's value wins); an input of the top-level system is refused (nothing outside feeds it);
  connections that end at a system output only are dropped (they expose a signal, which the run
  records anyway).
- ``ssd:Connection``: a ``ssc:LinearTransformation`` (factor, offset) is kept, composed along a
  path through systems; Boolean, Integer and Enumeration mappings are refused.
- ``ssd:Units`` (and ``ssv:Units``): unit definitions, for unit checks in :mod:`.translate`.
- ``ssd:DefaultExperiment``: ``startTime``, ``stopTime``; the step from the Open Simulation Platform
  annotation (``osp:FixedStepAlgorithm baseStepSize``) or ours (``gcs:Experiment step``; also
  ``recordEvery``, ``gcs:Master`` settings, ``gcs:Order``, ``gcs:Outputs``); a component's
  ``osp:StepSizeHint`` other than the base step is refused (the master has one step for all).
- ``ssd:SignalDictionaries`` and ``ssd:SignalDictionaryReference`` are refused; geometry, graphical
  elements and other annotations are skipped.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import PurePosixPath
from typing import Any

from gearcosim.scenario.schema import SCHEMA
from gearcosim.ssp.safe_xml import GCS_ANNOTATION, OSP_ANNOTATION, Refusals, local, q

__all__ = ["Binding", "Component", "Connector", "Link", "SspSystem", "UnitDef", "read_system"]

FMU_TYPE = "application/x-fmu-sharedlibrary"
VALUE_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")
_SKIPPED = {
    "ElementGeometry",
    "ConnectorGeometry",
    "ConnectionGeometry",
    "SystemGeometry",
    "GraphicalElements",
}


@dataclass
class UnitDef:
    """An ``ssc:Unit``: SI base-unit exponents, and ``value_SI = factor * value + offset``."""

    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class Connector:
    """An ``ssd:Connector``: ``kind`` (input, output, parameter...), ``type`` (Real...), ``unit``."""

    name: str
    kind: str
    type: str
    unit: str | None = None


@dataclass
class Binding:
    """One parameter value of a binding: the text as written (typed by the FMU in :mod:`.translate`)."""

    name: str
    type: str
    text: str
    unit: str | None
    where: str


@dataclass
class Component:
    """A component: ``name`` (the unit name), ``element`` (for messages), ``source`` (the FMU's path,
    POSIX, relative to the package folder), its connectors and bindings, our and OSP annotations."""

    name: str
    element: str
    source: str
    connectors: dict[str, Connector] = field(default_factory=dict)
    bindings: list[Binding] = field(default_factory=list)
    memoryless: bool | None = None
    step_hint: float | None = None


@dataclass
class Link:
    """A connection between two component connectors, after tracing through systems."""

    source: tuple[str, str]
    target: tuple[str, str]
    element: str
    suppress_unit_conversion: bool = False
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class _Edge:
    """One ``ssd:Connection`` as written: ``(element path, connector)`` ends, its transformation."""

    start: tuple[tuple[str, ...], str]
    end: tuple[tuple[str, ...], str]
    element: str
    suppress: bool
    factor: float
    offset: float


@dataclass
class SspSystem:
    """The flat system of an SSD."""

    name: str
    description: str
    components: dict[str, Component]
    links: list[Link]
    units: dict[str, UnitDef]
    start: float | None = None
    stop: float | None = None
    step: float | None = None
    record_every: int | None = None
    master: dict[str, Any] = field(default_factory=dict)
    order: list[str] | None = None
    outputs: list[str] | None = None


def _num(text: str | None, what: str, bad: Refusals, element: str, integer: bool = False) -> Any:
    if text is None:
        return None
    try:
        value = int(text) if integer else float(text)
    except ValueError:
        bad.add(element, f"{what} = {text!r} is not {'an integer' if integer else 'a number'}")
        return None
    if not integer and not math.isfinite(value):
        bad.add(element, f"{what} = {text!r} is not finite")
        return None
    return value


def read_units(parent: Any, units: dict[str, UnitDef], bad: Refusals) -> None:
    """Add the ``ssc:Unit`` definitions under ``parent`` (an ``ssd:Units`` or ``ssv:Units``)."""
    base = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
    for u in parent.iter(q("ssc", "Unit")):
        name = u.get("name", "")
        b = u.find(q("ssc", "BaseUnit"))
        el = f"ssc:Unit {name!r}"
        if b is None:
            bad.add(el, "has no ssc:BaseUnit")
            continue
        exps = tuple(_num(b.get(k, "0"), k, bad, el, integer=True) or 0 for k in base)
        units[name] = UnitDef(exps, _num(b.get("factor", "1"), "factor", bad, el) or 1.0,
                              _num(b.get("offset", "0"), "offset", bad, el) or 0.0)  # fmt: skip


def parameter_set(
    pset: Any, where: str, prefix: str, bad: Refusals, units: dict[str, UnitDef]
) -> list[Binding]:
    """The values of an ``ssv:ParameterSet`` (names with ``prefix`` prepended)."""
    out = []
    for p in pset.iter(q("ssv", "Parameter")):
        name = p.get("name", "")
        typed = [c for c in p if isinstance(c.tag, str) and c.tag.startswith(f"{{{q('ssv', '')[1:-1]}}}")]
        el = f"{where}: ssv:Parameter {name!r}"
        if len(typed) != 1:
            bad.add(
                el,
                f"expected one value element (ssv:{', ssv:'.join(VALUE_TYPES)})",
            )
            continue
        kind = typed[0].tag.split("}", 1)[1]
        if kind not in VALUE_TYPES:
            bad.add(el, f"ssv:{kind} values are not supported (FMI 2.0 types: {', '.join(VALUE_TYPES)})")
            continue
        text = typed[0].get("value")
        if text is None:
            bad.add(el, f"ssv:{kind} has no value attribute")
            continue
        out.append(Binding(prefix + name, kind, text, typed[0].get("unit"), where))
    for u in pset.iter(q("ssv", "Units")):
        read_units(u, units, bad)
    return out


class _Reader:
    """One pass over an SSD tree (see the module docstring)."""

    def __init__(self, where: str, read_file: Callable[[str], Any], bad: Refusals) -> None:
        self.where, self.read_file, self.bad = where, read_file, bad
        self.components: dict[str, Component] = {}
        self.systems: set[tuple[str, ...]] = set()
        self.system_kinds: dict[tuple[tuple[str, ...], str], str] = {}
        self.comp_paths: dict[tuple[str, ...], str] = {}
        self.edges: list[_Edge] = []
        self.units: dict[str, UnitDef] = {}

    def connectors(self, el: Any, element: str) -> dict[str, Connector]:
        out = {}
        cons = el.find(q("ssd", "Connectors"))
        for c in cons if cons is not None else ():
            if c.tag != q("ssd", "Connector"):
                continue
            name, kind = c.get("name", ""), c.get("kind", "")
            typed = next(
                (t for t in c if isinstance(t.tag, str) and t.tag.startswith(f"{{{q('ssc', '')[1:-1]}}}")),
                None,
            )
            vtype = typed.tag.split("}", 1)[1] if typed is not None else "Real"
            if vtype not in VALUE_TYPES:
                self.bad.add(
                    f"{element}: connector {name!r}",
                    f"type ssc:{vtype} is not an FMI 2.0 type ({', '.join(VALUE_TYPES)})",
                )
                continue
            out[name] = Connector(name, kind, vtype, typed.get("unit") if typed is not None else None)
        return out

    def bindings(self, el: Any, element: str, ssd_dir: PurePosixPath) -> list[Binding]:
        out: list[Binding] = []
        pbs = el.find(q("ssd", "ParameterBindings"))
        for k, pb in enumerate(pbs if pbs is not None else ()):
            if pb.tag != q("ssd", "ParameterBinding"):
                continue
            be = f"{element}: ssd:ParameterBinding {k + 1}"
            if pb.find(q("ssd", "ParameterMapping")) is not None:
                self.bad.add(
                    be, "ssd:ParameterMapping is not supported: name the FMU variables in the parameter set"
                )
                continue
            if pb.get("sourceBase", "SSD") != "SSD":
                self.bad.add(
                    be, 'sourceBase = "component" is not supported: give the .ssv file relative to the SSD'
                )
                continue
            prefix = pb.get("prefix", "")
            source = pb.get("source")
            if source is not None:
                if "#" in source:
                    self.bad.add(be, f"source {source!r}: fragment references are not supported")
                    continue
                path = str(ssd_dir / source) if ssd_dir.parts else source
                try:
                    root = self.read_file(path)
                except (OSError, ValueError) as exc:
                    self.bad.add(be, f"source {source!r}: {exc}")
                    continue
                if root.tag != q("ssv", "ParameterSet"):
                    self.bad.add(be, f"source {source!r}: its root is {local(root)}, not ssv:ParameterSet")
                    continue
                out += parameter_set(root, f"{element}: {source}", prefix, self.bad, self.units)
                continue
            values = pb.find(q("ssd", "ParameterValues"))
            pset = values.find(q("ssv", "ParameterSet")) if values is not None else None
            if pset is None:
                self.bad.add(be, "neither a source nor inline ssd:ParameterValues/ssv:ParameterSet")
                continue
            out += parameter_set(
                pset, f"{element}: ssv:ParameterSet {pset.get('name', '')!r}", prefix, self.bad, self.units
            )
        return out

    def system(self, el: Any, path: tuple[str, ...], ssd_dir: PurePosixPath) -> None:
        self.systems.add(path)
        label = "/".join(path)
        sys_el = f"ssd:System {label!r}"
        for c in self.connectors(el, sys_el).values():
            self.system_kinds[(path, c.name)] = c.kind
        for tag in ("SignalDictionaries",):
            if el.find(q("ssd", tag)) is not None:
                self.bad.add(sys_el, f"ssd:{tag} is not supported: connect the components directly")
        elements = el.find(q("ssd", "Elements"))
        for child in elements if elements is not None else ():
            if not isinstance(child.tag, str):
                continue
            name = child.get("name", "")
            if child.tag == q("ssd", "System"):
                self.system(child, (*path, name), ssd_dir)
            elif child.tag == q("ssd", "Component"):
                self.component(child, path, ssd_dir)
            else:
                self.bad.add(
                    f"{local(child)} {name!r} in {sys_el}",
                    "not supported: only ssd:Component and ssd:System elements",
                )
        conns = el.find(q("ssd", "Connections"))
        for c in conns if conns is not None else ():
            if c.tag != q("ssd", "Connection"):
                continue
            self.connection(c, path)
        self.system_bindings(el, path, sys_el, ssd_dir)

    def system_bindings(self, el: Any, path: tuple[str, ...], sys_el: str, ssd_dir: PurePosixPath) -> None:
        """A system's parameter bindings go to its components by the names' dotted prefix
        (``crane.k`` or, with ``prefix="crane."``, ``k``: the component ``crane``), after the
        components' own bindings (the system's value wins)."""
        inner = {
            ".".join(cpath[len(path) :]): flat
            for cpath, flat in self.comp_paths.items()
            if cpath[: len(path)] == path and len(cpath) > len(path)
        }
        for b in self.bindings(el, sys_el, ssd_dir):
            rel = max((r for r in inner if b.name.startswith(r + ".")), key=len, default=None)
            if rel is None:
                self.bad.add(
                    f"{b.where}: ssv:Parameter {b.name!r}",
                    "a system's parameter names a component and its variable (COMPONENT.VARIABLE, or a "
                    f"binding prefix 'COMPONENT.'); components here: {', '.join(inner) or 'none'}",
                )
                continue
            b.name = b.name[len(rel) + 1 :]
            self.components[inner[rel]].bindings.append(b)

    def component(self, el: Any, path: tuple[str, ...], ssd_dir: PurePosixPath) -> None:
        own = el.get("name", "")
        name = "_".join((*path[1:], own))
        element = (
            f"component {name!r}"
            if len(path) == 1
            else f"component {'/'.join((*path[1:], own))!r} (unit {name!r})"
        )
        kind = el.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            self.bad.add(
                element,
                f"type {kind!r} is not supported: only FMUs ({FMU_TYPE}); "
                "a nested system goes in an ssd:System element",
            )
            return
        if el.get("implementation", "any") == "ModelExchange":
            self.bad.add(element, 'implementation = "ModelExchange": only co-simulation FMUs are run')
        source = el.get("source")
        if not source:
            self.bad.add(element, "has no source (the FMU file)")
            return
        if name in self.components:
            self.bad.add(
                element, f"a second unit named {name!r} (nested names are joined with '_'): rename one"
            )
            return
        comp = Component(name, element, str(ssd_dir / source) if ssd_dir.parts else source)
        comp.connectors = self.connectors(el, element)
        comp.bindings = self.bindings(el, element, ssd_dir)
        for ann in el.iterfind(f"{q('ssd', 'Annotations')}/{q('ssc', 'Annotation')}"):
            if ann.get("type") == OSP_ANNOTATION and (hint := ann.find(q("osp", "StepSizeHint"))) is not None:
                comp.step_hint = _num(hint.get("value"), "osp:StepSizeHint value", self.bad, element)
            if ann.get("type") == GCS_ANNOTATION and (unit := ann.find(q("gcs", "Unit"))) is not None:
                m = unit.get("memoryless")
                if m not in (None, "true", "false"):
                    self.bad.add(element, f"gcs:Unit memoryless = {m!r}: allowed true | false")
                comp.memoryless = None if m is None else m == "true"
        self.components[name] = comp
        self.comp_paths[(*path, own)] = name

    def connection(self, c: Any, path: tuple[str, ...]) -> None:
        s_el, s_con = c.get("startElement"), c.get("startConnector", "")
        e_el, e_con = c.get("endElement"), c.get("endConnector", "")
        text = f"{s_el or '/'.join(path)}.{s_con} -> {e_el or '/'.join(path)}.{e_con}"
        element = f"ssd:Connection {text}"
        factor, offset = 1.0, 0.0
        for t in c:
            if not isinstance(t.tag, str) or t.tag.split("}", 1)[-1] in _SKIPPED | {"Annotations"}:
                continue
            if t.tag == q("ssc", "LinearTransformation"):
                factor = _num(t.get("factor", "1"), "factor", self.bad, element) or 0.0
                offset = _num(t.get("offset", "0"), "offset", self.bad, element) or 0.0
            else:
                self.bad.add(
                    element,
                    f"{local(t)} is not supported: the master transforms Reals linearly only "
                    "(ssc:LinearTransformation)",
                )
        start = ((*path, s_el) if s_el else path, s_con)
        end = ((*path, e_el) if e_el else path, e_con)
        self.edges.append(
            _Edge(start, end, element, c.get("suppressUnitConversion") == "true", factor, offset)
        )

    def links(self) -> list[Link]:
        """Component-to-component links: each edge into a component connector, traced back through
        system connectors to a component output (the transformations on the way composed)."""
        into: dict[tuple[tuple[str, ...], str], list[_Edge]] = {}
        for edge in self.edges:
            if edge.end[0] in self.systems:
                into.setdefault(edge.end, []).append(edge)
        out = []
        for last in self.edges:
            if last.end[0] in self.systems:
                continue  # a link to a system connector: followed from where it ends
            if last.end[0] not in self.comp_paths:
                self.bad.add(last.element, f"endElement {last.end[0][-1]!r}: no such component or system")
                continue
            s, factor, offset, sup, seen = last.start, last.factor, last.offset, last.suppress, set()
            while s[0] in self.systems and s not in seen:
                seen.add(s)
                feeds = into.get(s, [])
                if len(feeds) != 1:
                    what = (
                        "an input of the top-level system: nothing outside the file feeds it"
                        if len(s[0]) == 1 and not feeds
                        else f"system connector {'/'.join(s[0])}.{s[1]} is fed by {len(feeds)} "
                        "connections, not 1"
                    )
                    self.bad.add(last.element, what)
                    break
                prev = feeds[0]  # applied first: factor * (prev.factor * v + prev.offset) + offset
                s, factor, offset = prev.start, factor * prev.factor, factor * prev.offset + offset
                sup = sup or prev.suppress
            else:
                if s[0] not in self.comp_paths:
                    self.bad.add(last.element, f"startElement {s[0][-1]!r}: no such component or system")
                    continue
                ends = (self.comp_paths[s[0]], s[1]), (self.comp_paths[last.end[0]], last.end[1])
                out.append(Link(*ends, last.element, sup, factor, offset))
        return out


def read_system(
    root: Any, where: str, read_file: Callable[[str], Any], bad: Refusals, ssd_dir: str = ""
) -> SspSystem:
    """The flat system of an SSD's root element (problems go to ``bad``).

    Parameters
    ----------
    root : lxml element
        ``ssd:SystemStructureDescription``.
    where : str
        The SSD in messages.
    read_file : callable
        ``read_file(path)`` -> the root element of another XML file of the package (an ``.ssv``),
        ``path`` POSIX relative to the package folder; raises ``OSError`` or ``ValueError``.
    bad : Refusals
    ssd_dir : str
        The SSD's folder inside the package (sources are relative to it).
    """
    if root.tag != q("ssd", "SystemStructureDescription"):
        bad.add(local(root), f"{where} is no SSP 1.0 system structure (root ssd:SystemStructureDescription)")
        return SspSystem("", "", {}, [], {})
    version = root.get("version", "")
    if not version.startswith("1."):
        bad.add("ssd:SystemStructureDescription", f"version {version!r}: only SSP 1.x files are read")
    reader = _Reader(where, read_file, bad)
    units_el = root.find(q("ssd", "Units"))
    if units_el is not None:
        read_units(units_el, reader.units, bad)
    system = root.find(q("ssd", "System"))
    if system is None:
        bad.add("ssd:SystemStructureDescription", "has no ssd:System")
        return SspSystem(root.get("name", ""), "", {}, [], reader.units)
    reader.system(system, (system.get("name") or "system",), PurePosixPath(ssd_dir))
    links = reader.links()
    out = SspSystem(
        name=root.get("name") or system.get("name", ""),
        description=system.get("description", ""),
        components=reader.components,
        links=links,
        units=reader.units,
    )
    experiment(root.find(q("ssd", "DefaultExperiment")), out, bad)
    return out


def experiment(exp: Any, out: SspSystem, bad: Refusals) -> None:
    """``ssd:DefaultExperiment``: times, the OSP step and our annotations, into ``out``."""
    if exp is None:
        return
    el = "ssd:DefaultExperiment"
    out.start = _num(exp.get("startTime"), "startTime", bad, el)
    out.stop = _num(exp.get("stopTime"), "stopTime", bad, el)
    for ann in exp.iterfind(f"{q('ssd', 'Annotations')}/{q('ssc', 'Annotation')}"):
        if ann.get("type") == OSP_ANNOTATION:
            for alg in ann.iterfind(q("osp", "Algorithm")):
                for a in alg:
                    if a.tag == q("osp", "FixedStepAlgorithm"):
                        out.step = out.step or _num(
                            a.get("baseStepSize"), "osp:FixedStepAlgorithm baseStepSize", bad, el
                        )
                    elif isinstance(a.tag, str):
                        bad.add(el, f"OSP algorithm {local(a)} is not supported (osp:FixedStepAlgorithm is)")
        elif ann.get("type") == GCS_ANNOTATION:
            gcs(ann, out, bad)


def gcs(ann: Any, out: SspSystem, bad: Refusals) -> None:
    """Our own annotation (written by ``gearcosim export-ssp``): step, record, master, order, outputs."""
    el = "ssd:DefaultExperiment gcs annotation"
    run = ann.find(q("gcs", "Experiment"))
    if run is None:
        return
    step = _num(run.get("step"), "gcs:Experiment step", bad, el)
    out.step = step if step is not None else out.step
    out.record_every = _num(run.get("recordEvery"), "gcs:Experiment recordEvery", bad, el, integer=True)
    ann = run
    master = ann.find(q("gcs", "Master"))
    if master is not None:
        kinds = SCHEMA["master"]
        for k, text in master.attrib.items():
            if k not in kinds or kinds[k] is list:
                bad.add(
                    el,
                    f"gcs:Master {k!r}: no such master setting "
                    f"(allowed: {', '.join(x for x in kinds if x != 'order')})",
                )
            elif kinds[k] is str:
                out.master[k] = text
            else:
                value = _num(text, f"gcs:Master {k}", bad, el, integer=kinds[k] is int)
                if value is not None:
                    out.master[k] = value
    order = ann.find(q("gcs", "Order"))
    if order is not None:
        out.order = [e.get("name", "") for e in order.iter(q("gcs", "Element"))]
    outputs = ann.find(q("gcs", "Outputs"))
    if outputs is not None:
        out.outputs = [e.get("name", "") for e in outputs.iter(q("gcs", "Variable"))]
