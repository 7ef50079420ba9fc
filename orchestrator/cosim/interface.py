"""What a unit offers, read before it is instantiated: its variables and capabilities.

:func:`describe_fmu` reads an FMI 2.0 co-simulation FMU's model description (fmpy);
:func:`describe_slave` reads an instantiated pythonfmu slave (the in-process path). Both give an
:class:`Interface` of :class:`Variable` entries, the one description the scenario validator and
the master use.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gearcosim.cosim.fmi3_types import FMI3_RANGES, FMI3_TYPES

__all__ = [
    "FMI_TYPES",
    "Interface",
    "UnitError",
    "Variable",
    "describe_fmu",
    "describe_fmu3",
    "describe_slave",
    "description_problems",
    "physical_unit",
]

#: The FMI 2.0 value types as the master handles them; an ``Enumeration`` is an ``Integer``
#: (``fmi2SetInteger`` / ``fmi2GetInteger``, FMI 2.0 section 2.2.7).
FMI_TYPES = ("Real", "Integer", "Boolean", "String")


class UnitError(RuntimeError):
    """A unit refused a call (bad parameter, failed step, missing capability)."""


class UnitTerminated(UnitError):
    """A unit asked to end the simulation: its ``doStep`` returned ``fmi2Discard`` and
    ``fmi2GetBooleanStatus(fmi2Terminated)`` is true (FMI 2.0, section 4.2.3), e.g. a model that
    reached its own end. Not a failure: the results up to the last communication point stand.

    Not raised for an FMU whose generator reports ``fmi2Terminated = true`` after every discard
    (:data:`TERMINATED_AFTER_EVERY_DISCARD`, PythonFMU): there the flag says nothing and a discard is a
    refused step (:class:`UnitError`).

    Attributes
    ----------
    unit : str
        The unit's name.
    time : float
        The communication point (s) from which the refused step started.
    last_time : float or None
        How far the unit got in that step (``fmi2GetRealStatus(fmi2LastSuccessfulTime)``), where it
        says and got past ``time``: its outputs are then those of that time (a model that reached its
        own end inside the step), and the master records them there.
    """

    def __init__(self, unit: str, time: float, message: str, last_time: float | None = None) -> None:
        super().__init__(message)
        self.unit, self.time, self.last_time = unit, time, last_time


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a unit (FMI 2.0 ``ScalarVariable``).

    Attributes
    ----------
    name : str
    value_reference : int
    causality : str
        ``parameter``, ``calculatedParameter``, ``input``, ``output``, ``local``, ``independent``.
    variability : str
        ``constant``, ``fixed``, ``tunable``, ``discrete``, ``continuous``.
    type : str
        ``Real``, ``Integer``, ``Boolean``, ``String`` or ``Enumeration``.
    start : Any
        Start value, or None.
    description : str
    min, max : float or None
        Declared range, when the FMU declares one (on the variable or on its declared type).
    items : tuple of (int, str)
        Enumeration items ``(value, name)``; empty for the other types.
    unit : str
        The declared unit (the variable's ``unit``, else its declared type's); ``""`` if none.
    fmi_type : str
        The FMI 3.0 type (``Float64``, ``Float32``, ``Int8`` ... ``UInt64``, ``Boolean``, ``String``,
        ``Enumeration``) of a variable of an FMI 3.0 FMU; ``""`` for FMI 2.0 and in-process units,
        where :attr:`type` is the FMI type. :attr:`type` is the master's value type either way
        (FMI 3.0 floats are ``Real``, its integers ``Integer``:
        :data:`gearcosim.cosim.fmi3_types.FMI3_TYPES`).
    """

    name: str
    value_reference: int
    causality: str
    variability: str
    type: str
    start: Any = None
    description: str = ""
    min: float | None = None
    max: float | None = None
    items: tuple[tuple[int, str], ...] = ()
    unit: str = ""
    fmi_type: str = ""

    @property
    def base_type(self) -> str:
        """The value type the master sets and gets: :attr:`type`, with ``Enumeration`` as ``Integer``."""
        return "Integer" if self.type == "Enumeration" else self.type

    @property
    def label(self) -> str:
        """``Real``, ``Integer``, ``Boolean``, ``String`` or ``Enumeration (an Integer)``, for messages;
        an FMI 3.0 variable's own type with the master's (``Float32 (a Real)``, ``Int8 (an Integer)``)."""
        if self.fmi_type and self.fmi_type != self.type and self.fmi_type not in ("Boolean", "String"):
            return f"{self.fmi_type} ({'an' if self.base_type[0] in 'AEIOU' else 'a'} {self.base_type})"
        return "Enumeration (an Integer)" if self.type == "Enumeration" else self.type


#: ``generationTool`` prefixes of FMU generators whose ``fmi2GetBooleanStatus(fmi2Terminated)`` is
#: true after every ``fmi2Discard``, whatever the model meant: PythonFMU's C wrapper sets it in
#: ``fmi2DoStep`` whenever the slave's ``do_step`` returns False (``wantsToTerminate = true``), and a
#: slave cannot set it otherwise (docs/fmus.md, "Refused steps and the end of a simulation").
TERMINATED_AFTER_EVERY_DISCARD = ("PythonFMU",)


@dataclass(frozen=True)
class Interface:
    """What a unit offers, known before instantiating it (model description).

    ``generation_tool`` is the model description's ``generationTool`` ("" if absent or in-process).
    ``can_serialize_state`` is ``canSerializeFMUstate``: the unit's state can be written to bytes and
    read back in another process (what a run's resume file needs, :mod:`gearcosim.run.resume`).
    """

    model_name: str
    variables: dict[str, Variable]
    can_get_and_set_state: bool
    fmi_version: str = "2.0"
    generation_tool: str = ""
    can_serialize_state: bool = False

    @property
    def reports_termination(self) -> bool:
        """Whether ``fmi2Terminated`` after a discard says the model ended the simulation (False for
        a generator that reports it after every discard, :data:`TERMINATED_AFTER_EVERY_DISCARD`)."""
        return not self.generation_tool.strip().startswith(TERMINATED_AFTER_EVERY_DISCARD)

    def names(self, causality: str) -> list[str]:
        """Names of the variables of one causality, in declaration order."""
        return [v.name for v in self.variables.values() if v.causality == causality]


def describe_fmu(path: str | Path) -> Interface:
    """Read an FMU's interface from its model description (FMI 2.0 or 3.0 co-simulation).

    Raises
    ------
    UnitError
        If the file is not an FMI 2.0 or 3.0 co-simulation FMU, or an FMI 3.0 one with a variable the
        master cannot exchange (:func:`describe_fmu3`).
    """
    from fmpy import read_model_description

    path = Path(path)
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises many kinds; the user needs the file and the reason
        raise UnitError(f"{path}: not a readable FMU ({exc})") from exc
    if str(md.fmiVersion).startswith("3."):
        return describe_fmu3(path, md)
    if not str(md.fmiVersion).startswith("2."):
        raise UnitError(
            f"{path}: FMI version {md.fmiVersion}: only FMI 2.0 and 3.0 co-simulation FMUs run here"
        )
    if md.coSimulation is None:
        raise UnitError(f"{path}: not a co-simulation FMU (model exchange only)")
    lies = description_problems(md.modelVariables)
    if lies:
        raise UnitError(f"{path}: its modelDescription.xml contradicts itself: {'; '.join(lies)}")
    variables = {}
    for v in md.modelVariables:
        declared = getattr(v, "declaredType", None)
        variables[v.name] = Variable(
            name=v.name,
            value_reference=int(v.valueReference),
            causality=v.causality or "local",
            variability=_variability(v.type, v.variability),
            type=v.type,
            start=_parse_start(v.type, v.start),
            description=v.description or "",
            min=_to_float(_declared(v, declared, "min")),
            max=_to_float(_declared(v, declared, "max")),
            items=_items(declared) if v.type == "Enumeration" else (),
            unit=str(_declared(v, declared, "unit") or ""),
        )
    return Interface(
        model_name=md.modelName,
        variables=variables,
        can_get_and_set_state=bool(md.coSimulation.canGetAndSetFMUstate),
        can_serialize_state=bool(md.coSimulation.canSerializeFMUstate),
        fmi_version=str(md.fmiVersion),
        generation_tool=str(getattr(md, "generationTool", None) or ""),
    )


#: FMI 2.0 value-reference namespaces: one per group of types read by one fmi2Get function.
_VR_SPACE = {
    "Real": "Real",
    "Integer": "Integer",
    "Enumeration": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}


def description_problems(model_variables: Sequence[Any]) -> list[str]:
    """What in a model description would make a master record the wrong variable, one line each.

    - a variable name declared twice (FMI 2.0 section 2.2.7: names are unique; fmpy's validator flags it
      too): a scenario key or a recorded name would mean one of them, undefined which;
    - an output sharing the value reference of an input or a parameter of its type (an FMI 2.0 alias:
      ``fmi2GetReal`` of the output returns the input, so recording the output records the input).
      Aliases among outputs and locals are allowed.

    Parameters
    ----------
    model_variables : sequence
        fmpy's ``ModelDescription.modelVariables``.
    """
    problems = []
    first: dict[str, Any] = {}
    for v in model_variables:
        if v.name in first:
            problems.append(
                f"the variable name {v.name!r} is declared twice (lines {first[v.name].sourceline} and "
                f"{v.sourceline}): names must be unique (FMI 2.0 section 2.2.7)"
            )
        else:
            first[v.name] = v
    settable: dict[tuple[str, int], Any] = {}
    for v in model_variables:
        if v.causality in ("input", "parameter"):
            settable.setdefault((_VR_SPACE.get(v.type, v.type), int(v.valueReference)), v)
    for v in model_variables:
        if v.causality != "output":
            continue
        other = settable.get((_VR_SPACE.get(v.type, v.type), int(v.valueReference)))
        if other is not None:
            problems.append(
                f"output {v.name!r} has the value reference {v.valueReference} of {other.causality} "
                f"{other.name!r} (lines {v.sourceline} and {other.sourceline}): it would be recorded as "
                f"the {other.causality}'s value, not a result; give the output its own value reference"
            )
    return problems


def _variability(vtype: str, variability: str | None) -> str:
    """FMI 2.0 default variability: ``continuous`` is for Reals only; fmpy gives it to every type."""
    if variability is None or (variability == "continuous" and vtype != "Real"):
        return "continuous" if vtype == "Real" else "discrete"
    return variability


def _declared(v: Any, declared: Any, attr: str) -> Any:
    """An attribute of a variable, else of its declared type (FMI 2.0 ``TypeDefinitions``)."""
    value = getattr(v, attr, None)
    return getattr(declared, attr, None) if value is None and declared is not None else value


def _items(declared: Any) -> tuple[tuple[int, str], ...]:
    out = []
    for item in getattr(declared, "items", None) or ():
        try:
            out.append((int(item.value), str(item.name)))
        except (TypeError, ValueError):
            continue
    return tuple(out)


def _to_float(value: Any) -> float | None:
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None


def _parse_start(vtype: str, start: Any) -> Any:
    if start is None:
        return None
    try:
        if vtype == "Real":
            return float(start)
        if vtype in ("Integer", "Enumeration"):
            return int(start)
        if vtype == "Boolean":
            return str(start).lower() in ("true", "1")
    except (TypeError, ValueError):
        return start
    return str(start)


#: Causalities whose variables the master sets or reads.
_EXCHANGED = ("parameter", "structuralParameter", "calculatedParameter", "input", "output")


def describe_fmu3(path: Path, md: Any) -> Interface:
    """The :class:`Interface` of an FMI 3.0 FMU from fmpy's model description ``md``.

    Parameters
    ----------
    path : Path
        The ``.fmu`` file (for messages).
    md : fmpy.model_description.ModelDescription
        Its model description, read with ``validate=False``.

    Raises
    ------
    UnitError
        No ``<CoSimulation>`` (the message says what the FMU offers), a Binary, Clock or array
        variable that is a parameter, input or output, or a model description that contradicts itself.
    """
    cs = md.coSimulation
    if cs is None:
        offers = [
            kind
            for kind, element in (
                ("model exchange", md.modelExchange),
                ("scheduled execution", md.scheduledExecution),
            )
            if element is not None
        ]
        raise UnitError(
            f"{path}: FMI 3.0 FMU without <CoSimulation> (it offers "
            f"{' and '.join(offers) or 'no interface'}): only co-simulation FMUs run here (fixed step, "
            "without event mode)"
        )
    refused = []
    kept = []
    for v in md.modelVariables:
        exchanged = (v.causality or "local") in _EXCHANGED
        why = None
        if v.type not in FMI3_TYPES:
            why = f"a {v.type} variable"
        elif getattr(v, "dimensions", None) or getattr(v, "dimensionValueReferences", None):
            why = f"an array ({v.type} with <Dimension>)"
        if why is None:
            kept.append(v)
        elif exchanged:
            refused.append(
                f"{v.causality} {v.name!r} (line {v.sourceline}) is {why}: the master exchanges scalar "
                "Float64/Float32, Int8..UInt64, Enumeration, Boolean and String variables only"
            )
    if refused:
        raise UnitError(f"{path}: {'; '.join(refused)}")
    lies = description_problems(kept)
    if lies:
        raise UnitError(f"{path}: its modelDescription.xml contradicts itself: {'; '.join(lies)}")
    variables = {}
    for v in kept:
        declared = getattr(v, "declaredType", None)
        vtype = FMI3_TYPES[v.type]
        variables[v.name] = Variable(
            name=v.name,
            value_reference=int(v.valueReference),
            causality=_causality3(v.causality),
            variability=v.variability or ("continuous" if vtype == "Real" else "discrete"),
            type=vtype,
            start=_start3(v.type, v.start),
            description=v.description or "",
            min=_to_float(_declared(v, declared, "min")),
            max=_to_float(_declared(v, declared, "max")),
            items=_items(declared) if v.type == "Enumeration" else (),
            unit=str(_declared(v, declared, "unit") or ""),
            fmi_type=v.type,
        )
    return Interface(
        model_name=md.modelName,
        variables=variables,
        can_get_and_set_state=bool(cs.canGetAndSetFMUstate),
        can_serialize_state=bool(cs.canSerializeFMUstate),
        fmi_version=str(md.fmiVersion),
        generation_tool=str(getattr(md, "generationTool", None) or ""),
    )


def _causality3(causality: str | None) -> str:
    """FMI 3.0's ``structuralParameter`` is set as a parameter is (before initialization)."""
    return "parameter" if causality == "structuralParameter" else causality or "local"


def _start3(fmi_type: str, start: Any) -> Any:
    """A start value as the master's type (``None`` if absent or not one value)."""
    if start is None:
        return None
    text = str(start).strip()
    try:
        if fmi_type.startswith("Float"):
            return float(text)
        if fmi_type in FMI3_RANGES:
            return int(text)
        if fmi_type == "Boolean":
            return text.lower() in ("true", "1")
    except (TypeError, ValueError):
        return start
    return str(start)


def describe_slave(slave: Any) -> Interface:
    """Interface of an instantiated pythonfmu ``Fmi2Slave`` (in-process path)."""
    from pythonfmu.variables import Boolean, Integer, Real, String

    kinds = ((Real, "Real"), (Integer, "Integer"), (Boolean, "Boolean"), (String, "String"))
    variables = {}
    for vr, var in slave.vars.items():
        vtype = next(name for cls, name in kinds if isinstance(var, cls))
        causality = var.causality.name if var.causality is not None else "local"
        variability = (
            var.variability.name
            if var.variability is not None
            else ("continuous" if vtype == "Real" else "discrete")
        )
        try:
            start = var.getter()
        except Exception:
            start = var.start
        variables[var.name] = Variable(
            name=var.name,
            value_reference=int(vr),
            causality=causality,
            variability=variability,
            type=vtype,
            start=start,
            description=var.description or "",
        )
    return Interface(
        model_name=getattr(slave, "modelName", type(slave).__name__) or type(slave).__name__,
        variables=variables,
        can_get_and_set_state=True,
        can_serialize_state=True,  # pythonfmu's _fmu_state_to_bytes / _fmu_state_from_bytes
    )


def physical_unit(description: str) -> str:
    """The physical unit (m, N, rad/s) in a variable description ending in ``[unit]`` (our FMUs'
    convention), else ``""``; not to be confused with a *unit* of the co-simulation (a simulator)."""
    m = re.search(r"\[([^\]]*)\]\s*$", description or "")
    return m.group(1) if m else ""
