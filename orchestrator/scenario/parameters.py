"""The parameters of a unit as a scenario writes them: names, SI suffix forms, defaults, units, ranges.

One source for ``gearcosim params``, :func:`gearcosim.parameters`, the JSON Schema of scenario files
(:mod:`gearcosim.scenario.schema_json`) and the ``--set`` options of ``gearcosim gear`` / ``damper`` /
``surrogate``: the unit's own variables (the slave class of a built-in, as the validator describes it
for the ``inprocess`` and ``native`` backends; the variables the standalone C damper FMU is written
from; the model description of any other FMU file), the physical ranges the validator applies
(:data:`gearcosim.scenario.ranges.PARAMETER_RANGES`) and the scenario-key conversion
(:func:`gearcosim.scenario.schema.parameter_value`, SI suffixes ``_mm``, ``_um``, ``_deg``).

Units and allowed values come from the variables' descriptions, which end in ``[unit]`` or
``[a | b]`` in every built-in unit (the convention of :func:`gearcosim.cosim.interface.physical_unit`);
otherwise the unit an FMU declares for the variable.
"""

from __future__ import annotations

import difflib
import math
import re
import sys
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from gearcosim.builtin import BUILTIN_UNITS, BuiltinError, is_fmu_only, load_slave_class
from gearcosim.cosim.fmi3_types import FMI3_RANGES
from gearcosim.cosim.interface import Interface, UnitError, Variable, describe_fmu, describe_slave
from gearcosim.files import file_problem, unpacked_size_problem
from gearcosim.scenario.ranges import Bound, parameter_bound, parameter_problem
from gearcosim.scenario.schema import SUFFIX_UNITS, UnknownParameter, parameter_value
from gearcosim.scenario.values import causality_problem

__all__ = [
    "Parameter",
    "ParameterError",
    "UnknownUnit",
    "compact_names",
    "parameter_entries",
    "parameters",
    "slave_module",
    "unit_interface",
    "unit_parameter_values",
]


class UnknownUnit(ValueError):
    """A unit that is neither a built-in nor a readable FMI 2.0 co-simulation FMU (the message says
    which, and what is allowed)."""


class ParameterError(ValueError):
    """A parameter value a unit refuses: ``key`` as written, ``reason`` (the validator's wording)."""

    def __init__(self, key: str, reason: str) -> None:
        self.key, self.reason = key, reason
        super().__init__(f"{key}: {reason}")


@dataclass(frozen=True)
class Parameter:
    """One parameter of a unit, as a scenario sets it (``[units.NAME.parameters]``).

    Attributes
    ----------
    name : str
        The key a scenario writes (``speed_rpm``, ``n_teeth_p``, ``h_boss``): the unit's variable name.
    default : Any
        The unit's start value, in ``unit`` (SI unless the name says otherwise: ``speed_rpm``).
    unit : str
        Physical unit of the value (``m``, ``N/m``, ``rpm``; ``1`` dimensionless; ``""`` for strings and
        booleans).
    range : str
        What the validator allows, as its messages say it (``[1e-06, 0.005] m``, ``5..300``,
        ``kinematic | elastic``); ``""`` when nothing is checked beyond the type.
    description : str
        What the parameter is (the unit's description without the ``[unit]``).
    type : str
        FMI type: ``Real``, ``Integer``, ``Enumeration``, ``Boolean`` or ``String``.
    forms : tuple of str
        The SI suffix forms also accepted (``h_boss_mm``, ``h_boss_um``: the value in mm, um or deg,
        converted to SI).
    allowed : tuple
        The allowed values of a String or an Enumeration (the items' values), else empty.
    minimum, maximum : float or None
        Closed range of the value in SI (the validator's physical range of a built-in, else the FMU's
        declared ``min``/``max``).
    zero_allowed : bool
        0 is allowed besides ``[minimum, maximum]`` (``c1 = 0`` means ``h_boss``).
    variability : str
        ``fixed`` (before initialisation) or ``tunable`` (may change between steps).
    """

    name: str
    default: Any
    unit: str
    range: str
    description: str
    type: str = "Real"
    forms: tuple[str, ...] = ()
    allowed: tuple[Any, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    zero_allowed: bool = False
    variability: str = "fixed"

    def as_dict(self) -> dict[str, Any]:
        """The entry as JSON-able values (tuples as lists, non-finite numbers as None)."""
        out = asdict(self)
        for key in ("forms", "allowed"):
            out[key] = list(out[key])
        for key in ("minimum", "maximum", "default"):
            v = out[key]
            if isinstance(v, float) and not math.isfinite(v):
                out[key] = None
        return out


def unit_interface(unit: str | Path) -> tuple[str | None, Interface]:
    """The variables of a unit: a built-in name or the path of an FMU file.

    Parameters
    ----------
    unit : str or Path
        ``gear_8dof``, ``ersfd_damper``, ``ersfd_damper_standalone`` or a path to an FMI 2.0
        co-simulation FMU (relative to the working folder).

    Returns
    -------
    (builtin, interface)
        The built-in name (None for an FMU file) and its :class:`~gearcosim.cosim.interface.Interface`.

    Raises
    ------
    UnknownUnit
        Neither a built-in nor a readable FMU (missing file, a folder, not FMI 2.0 co-simulation); the
        message names the built-ins.
    """
    name = str(unit)
    builtins = ", ".join(BUILTIN_UNITS)
    if name in BUILTIN_UNITS:
        try:
            if is_fmu_only(name):
                return name, _standalone_interface()
            return name, describe_slave(load_slave_class(name)(instance_name=name))
        except (BuiltinError, RuntimeError) as exc:  # sources missing; slave and C core out of step
            raise UnknownUnit(f"cannot describe the built-in unit {name!r}: {exc}") from None
    path = Path(name).expanduser()
    if not path.exists() and not name.lower().endswith(".fmu"):
        close = difflib.get_close_matches(name, list(BUILTIN_UNITS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownUnit(f"unknown unit {name!r}{hint} (built-ins: {builtins}; or the path of an .fmu file)")
    problem = file_problem(path, "an .fmu file") or unpacked_size_problem(path)
    if problem:
        raise UnknownUnit(
            f"{'FMU ' if problem.startswith('file not found') else ''}{problem} (built-ins: {builtins})"
        )
    try:
        return None, describe_fmu(path)
    except (UnitError, OSError) as exc:
        raise UnknownUnit(f"incompatible or unreadable FMU: {exc}") from None


def _standalone_interface() -> Interface:
    """The standalone C damper FMU's variables, from the tables its model description is written from
    (:func:`gearcosim.builtin.standalone.standalone_variables`; no C compiler needed)."""
    from gearcosim.builtin.standalone import standalone_variables

    variables = {
        v.name: Variable(
            name=v.name,
            value_reference=v.vr,
            causality=v.causality,
            variability=v.variability,
            type=v.type,
            start=v.start,
            description=v.description,
        )
        for v in standalone_variables()
    }
    return Interface(model_name="ErsfdDamperStandalone", variables=variables, can_get_and_set_state=True)


def _bracket(description: str) -> tuple[str, str]:
    """``(text, bracket)`` of a description ending in ``[...]`` (``("boss thickness", "m")``)."""
    text = description.rstrip()
    if text.endswith("]") and "[" in text:
        i = text.rindex("[")
        return text[:i].rstrip(), text[i + 1 : -1].strip()
    return text, ""


def _forms(name: str, unit: str, names: Mapping[str, Any]) -> tuple[str, ...]:
    """The SI suffix forms of a Real in ``unit`` that name no other variable of the unit."""
    return tuple(f"{name}{s}" for s, si in SUFFIX_UNITS.items() if si == unit and f"{name}{s}" not in names)


def _range_text(lo: float | None, hi: float | None, unit: str, integer: bool) -> str:
    u = f" {unit}" if unit and unit != "1" and not integer else ""
    if lo is not None and hi is not None:
        return f"{lo:g}..{hi:g}" if integer else f"[{lo:g}, {hi:g}]{u}"
    if lo is not None:
        return f">= {lo:g}{u}"
    if hi is not None:
        return f"<= {hi:g}{u}"
    return ""


def _entry(builtin: str | None, var: Variable, names: Mapping[str, Any]) -> Parameter:
    text, bracket = _bracket(var.description)
    choices = tuple(s.strip() for s in bracket.split("|")) if "|" in bracket else ()
    unit = "" if choices else (bracket or var.unit)
    bound: Bound | None = parameter_bound(builtin, var.name)
    lo: float | None
    hi: float | None
    if bound is not None:
        unit = unit or bound.unit
        lo, hi, zero, text_range = bound.lo, bound.hi, bound.zero, bound.allowed()
    else:
        lo, hi, zero = var.min, var.max, False
        text_range = _range_text(lo, hi, unit, var.type in ("Integer", "Enumeration"))
        if not text_range and var.fmi_type in FMI3_RANGES and var.type == "Integer":  # an FMI 3.0 integer
            text_range = "{} {}..{}".format(var.fmi_type, *FMI3_RANGES[var.fmi_type])
    allowed: tuple[Any, ...] = ()
    if var.type == "Enumeration" and var.items:
        allowed = tuple(value for value, _ in var.items)
        text_range = ", ".join(f"{value} = {item}" for value, item in var.items)
    elif var.type == "String" and choices:
        allowed = choices
        text_range = " | ".join(choices)
    elif var.type == "Boolean":
        text_range = "true | false"
    return Parameter(
        name=var.name,
        default=var.start,
        unit=unit,
        range=text_range,
        description=text,
        type=var.type,
        forms=_forms(var.name, unit, names) if var.type == "Real" else (),
        allowed=allowed,
        minimum=lo,
        maximum=hi,
        zero_allowed=zero,
        variability=var.variability,
    )


def parameter_entries(builtin: str | None, interface: Interface) -> tuple[Parameter, ...]:
    """The parameters (causality ``parameter``, not constants) of a described unit.

    Parameters
    ----------
    builtin : str or None
        The built-in unit (its physical ranges apply), None for an FMU file (its declared ranges).
    interface : Interface
        The unit's variables (:func:`unit_interface`).

    Returns
    -------
    tuple of Parameter
        In declaration order.
    """
    return tuple(
        _entry(builtin, v, interface.variables)
        for v in interface.variables.values()
        if v.causality == "parameter" and v.variability != "constant"
    )


def parameters(unit: str | Path) -> tuple[Parameter, ...]:
    """The parameters a scenario can set on a unit, with defaults, units, ranges and descriptions.

    Parameters
    ----------
    unit : str or Path
        A built-in (``gear_8dof``, ``ersfd_damper``, ``ersfd_damper_standalone``) or the path of an
        FMI 2.0 co-simulation FMU (its parameters from the model description).

    Returns
    -------
    tuple of Parameter
        In the unit's declaration order.

    Raises
    ------
    UnknownUnit
        Not a built-in and not a readable FMU.

    Examples
    --------
    >>> speed = next(p for p in parameters("gear_8dof") if p.name == "speed_rpm")  # doctest: +SKIP
    >>> speed.default, speed.unit, speed.range  # doctest: +SKIP
    (3000.0, 'rpm', '[0, 100000] rpm')
    """
    builtin, interface = unit_interface(unit)
    return parameter_entries(builtin, interface)


def unit_parameter_values(
    builtin: str | None, interface: Interface, values: Mapping[str, Any], unit_name: str = "unit"
) -> tuple[dict[str, Any], dict[str, str]]:
    """Scenario parameter keys and values -> the unit's variables and SI values, checked as the
    validator checks them (:func:`~gearcosim.scenario.schema.parameter_value`: name, SI suffix, type,
    declared range; :func:`~gearcosim.scenario.ranges.parameter_problem`: the physical range).

    Parameters
    ----------
    builtin : str or None
        The built-in unit (for its physical ranges), None for an FMU file.
    interface : Interface
        The unit's variables (:func:`unit_interface`).
    values : mapping
        Key as a scenario writes it (``h_boss_mm``) -> value (TOML types: ``0.15``, ``"2pi"``).
    unit_name : str
        The unit's name in messages.

    Returns
    -------
    (fmi_values, keys)
        Variable name -> value (Reals in SI), and variable name -> the key as written.

    Raises
    ------
    ParameterError
        The first key refused: unknown (with the closest name and the known ones), of another
        causality, of the wrong type, or out of range.
    """
    params = {v.name: v for v in interface.variables.values() if v.causality == "parameter"}
    out: dict[str, Any] = {}
    keys: dict[str, str] = {}
    for key, value in values.items():
        try:
            target, si = parameter_value(params, key, value)
        except UnknownParameter:
            other = interface.variables.get(key)
            if other is not None:
                raise ParameterError(
                    key, causality_problem(unit_name, other, "parameter", list(params))
                ) from None
            forms = [f for v in params.values() for f in _forms(v.name, _bracket(v.description)[1], params)]
            close = difflib.get_close_matches(key, [*params, *forms], n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ParameterError(
                key,
                f"unknown parameter {key!r} of {builtin or interface.model_name}{hint} (known: "
                f"{', '.join(compact_names(params))}; SI forms: NAME_mm, NAME_um for m, NAME_deg for rad; "
                f"`gearcosim params {builtin or 'FILE.fmu'}` lists them)",
            ) from None
        except ValueError as exc:
            raise ParameterError(key, str(exc)) from None
        problem = parameter_problem(builtin, target, si)
        if problem:
            raise ParameterError(key, problem)
        if target in keys:
            raise ParameterError(key, f"sets {target!r}, which {keys[target]!r} sets already; give one")
        out[target], keys[target] = si, key
    return out, keys


def compact_names(names: Any) -> list[str]:
    """Names with runs of numbered ones shortened: ``kh_cos_1 ... kh_cos_8`` -> ``kh_cos_1..8``."""
    out: list[str] = []
    runs: dict[str, int] = {}
    for name in names:
        m = re.fullmatch(r"(.+_)(\d+)", name)
        if m and m.group(1) in runs and out[runs[m.group(1)]].startswith(m.group(1)):
            first = out[runs[m.group(1)]].split("..")[0]
            out[runs[m.group(1)]] = f"{first}..{m.group(2)}"
            continue
        if m:
            runs[m.group(1)] = len(out)
        out.append(name)
    return out


def slave_module(builtin: str) -> Any:
    """The module of a built-in's slave class (its parameter tables: ``FMI_NAMES``, ``RING_PARAMS``)."""
    return sys.modules[load_slave_class(builtin).__module__]
