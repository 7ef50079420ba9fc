"""The scenario schema: top-level tables, their keys and types, backends and SI key suffixes."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from gearcosim.cosim.interface import Variable
from gearcosim.intervals import Interval
from gearcosim.scenario.values import checked_value, describe, kind_name, type_problem

__all__ = [
    "BACKENDS",
    "KEY_RANGES",
    "SCHEMA",
    "SI_SUFFIXES",
    "SUFFIX_UNITS",
    "UNIT_KEYS",
    "UnknownParameter",
    "fmi_parameter_name",
    "kind_name",
    "parameter_value",
    "type_problem",
]

BACKENDS = ("fmu", "inprocess", "native")
#: Parameter key suffix -> conversion of its value to SI (division by a power of ten keeps
#: 0.2 mm -> 2e-4 m exact in print).
SI_SUFFIXES = {"_mm": lambda v: v / 1e3, "_um": lambda v: v / 1e6, "_deg": math.radians}
#: Parameter key suffix -> the SI unit of the parameter it is meant for (``h_boss_mm`` sets ``h_boss``
#: in m, ``theta0_deg`` sets ``theta0`` in rad): the forms ``gearcosim params`` lists and the JSON
#: Schema offers (:mod:`gearcosim.scenario.parameters`).
SUFFIX_UNITS = {"_mm": "m", "_um": "m", "_deg": "rad"}
#: Key suffix -> the unit its value is written in (``speed_rpm`` in rpm, ``h_boss_mm`` in mm).
KEY_SUFFIX_UNITS = {"_rpm": "rpm", "_mm": "mm", "_um": "um", "_deg": "deg", "_hz": "Hz"}


def key_unit(key: str) -> str:
    """The unit a parameter key's value is written in, from its suffix (``gear.speed_rpm``: ``rpm``,
    ``ersfd_damper.h_boss_mm``: ``mm``); ``""`` for a key without one (its value is SI)."""
    return next((u for s, u in KEY_SUFFIX_UNITS.items() if key.lower().endswith(s)), "")


SCHEMA: dict[str, Any] = {
    "scenario": {"name": str, "description": str, "backend": str},
    "time": {
        "start": float,
        "stop": float,
        "n_mesh_periods": float,
        "step": float,
        "steps_per_mesh_period": int,
        "record_every": int,
    },
    "master": {
        "mode": str,
        "order": list,
        "max_iterations": int,
        "rtol": float,
        "atol_force": float,
        "atol_displacement": float,
        "relaxation": str,
        "omega0": float,
        "iqn_reuse": int,
        "predictor": str,
        "on_nonconvergence": str,
        "displacement_residual": str,
    },
    "units": dict,
    "coupling": {"connections": list, "linear": dict},  # linear: gearcosim.scenario.linear
    "outputs": {"variables": list, "csv": bool, "figures": bool, "transient_fraction": float},
    "sweep": dict,  # validated by a table check (gearcosim.study.spec.sweep_problems; docs/analysis.md)
    "continuation": dict,  # a table check too (gearcosim.study.continuation.continuation_problems)
}
#: Ranges of the numbers of ``[time]`` and ``[outputs]`` (those of ``[master]``:
#: :data:`gearcosim.cosim.master.SETTING_RANGES`).
KEY_RANGES: dict[str, Interval] = {
    "time.n_mesh_periods": Interval(0.0, lo_open=True),
    "time.step": Interval(0.0, lo_open=True, unit="s"),
    "time.steps_per_mesh_period": Interval(1, 100000, integer=True),
    "time.record_every": Interval(1, integer=True),
    "outputs.transient_fraction": Interval(0.0, 1.0, hi_open=True),
}
UNIT_KEYS = {
    "fmu": str,
    "memoryless": bool,
    "parameters": dict,
    "inputs": dict,
    "input_table": dict,
    "surrogate": str,  # a built-in damper's trained surrogate file (gearcosim.scenario.surrogate_file)
}


def fmi_parameter_name(key: str, parameters: Any) -> tuple[str, str | None] | None:
    """The FMU parameter a scenario key sets, and the SI suffix to convert its value by.

    Parameters
    ----------
    key : str
        As written (``h_boss_mm``, ``speed_rpm``).
    parameters : container of str
        The unit's parameter names.

    Returns
    -------
    (name, suffix) or None
        ``(key, None)`` when the unit has a parameter of that name; ``(stem, suffix)`` when ``key``
        is ``stem + suffix`` with a suffix of :data:`SI_SUFFIXES` and the unit has ``stem``; None
        when neither.
    """
    if key in parameters:
        return key, None
    for suffix in SI_SUFFIXES:
        if key.endswith(suffix) and key[: -len(suffix)] in parameters:
            return key[: -len(suffix)], suffix
    return None


class UnknownParameter(KeyError):
    """A parameter key that names no parameter of the unit (with or without an SI suffix)."""


def parameter_value(parameters: Mapping[str, Variable], key: str, value: Any) -> tuple[str, Any]:
    """The FMU parameter a scenario parameter key sets, and its value converted to SI.

    One implementation for the validator and for sweep points (which set parameters point by point
    on an already validated scenario).

    Parameters
    ----------
    parameters : mapping
        The unit's parameter variables by name.
    key : str
        As written (``h_boss_mm``, ``speed_rpm``).
    value : any
        As written (TOML value).

    Returns
    -------
    (name, value)
        The FMU variable name and the value to set (Reals in SI).

    Raises
    ------
    UnknownParameter
        ``key`` names no parameter.
    ValueError
        Wrong type, not finite, outside the FMU's declared range, or a constant (the message says
        which).
    """
    resolved = fmi_parameter_name(key, parameters)
    if resolved is None:
        raise UnknownParameter(key)
    target, suffix = resolved
    var = parameters[target]
    if suffix and var.type != "Real":
        raise ValueError(
            f"the suffix {suffix!r} converts Reals to SI; {target!r} is {var.label}: write {target!r}"
        )
    kind = {"Real": float, "Integer": int, "Enumeration": int, "Boolean": bool}.get(var.type, str)
    problem = type_problem(value, kind)
    if problem:
        raise ValueError(f"{problem} ({target!r} is {describe(var)})")
    if var.type == "Real":
        value = (SI_SUFFIXES[suffix] if suffix else float)(float(value))
        if not math.isfinite(value):
            raise ValueError(f"{value!r} is not finite")
        if (var.min is not None and value < var.min) or (var.max is not None and value > var.max):
            raise ValueError(f"{value!r} out of range [{var.min}, {var.max}] declared by the FMU")
    else:
        value = checked_value(var, value)  # Integer (32 bits, enumeration items), Boolean, String
    if var.variability == "constant":
        raise ValueError("is a constant of the FMU and cannot be set")
    return target, value
