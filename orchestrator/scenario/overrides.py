"""``--set KEY=VALUE`` overrides of a scenario's data (the same keys serve as sweep parameters)."""

from __future__ import annotations

import copy
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from typing import Any

from gearcosim.builtin.catalog import BUILTIN_UNITS
from gearcosim.scenario.schema import SCHEMA, UNIT_KEYS

__all__ = ["apply_overrides", "format_value", "parse_value"]


def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML value, or the bare text as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def format_value(value: Any) -> str:
    """The ``--set`` text of a Python value that :func:`parse_value` reads back as that value: TOML
    syntax (booleans, integers, floats by ``repr``, quoted strings, arrays, inline tables).

    Raises
    ------
    TypeError
        A value TOML cannot hold (None, an object).
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if not math.isnan(value) else "nan"  # repr gives inf / -inf, TOML's too
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {format_value(v)}" for k, v in value.items()) + "}"
    if hasattr(value, "item") and callable(value.item):  # a numpy scalar
        return format_value(value.item())
    raise TypeError(
        f"cannot set {value!r} ({type(value).__name__}): a TOML value is a bool, number, string, "
        "list or table"
    )


#: Keys that state one thing in two forms: an override of one replaces the file's other
#: (``--set time.step=8e-6`` on a scenario that gives ``steps_per_mesh_period``).
ALTERNATIVE_FORMS: dict[tuple[str, ...], tuple[str, str]] = {
    ("time", "step"): ("time", "steps_per_mesh_period"),
    ("time", "steps_per_mesh_period"): ("time", "step"),
    ("time", "stop"): ("time", "n_mesh_periods"),
    ("time", "n_mesh_periods"): ("time", "stop"),
}


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Apply ``KEY=VALUE`` overrides to a scenario dictionary (returns a modified deep copy).

    An override of one of two forms of the same setting (:data:`ALTERNATIVE_FORMS`) removes the other
    form the file gives; overriding both forms is left to the validator to refuse."""
    data = copy.deepcopy(data)
    keys = {tuple(i.split("=", 1)[0].strip().split(".")) for i in overrides if "=" in i}
    for form in keys:
        other = ALTERNATIVE_FORMS.get(form)
        if other is not None and other not in keys and isinstance(data.get(other[0]), dict):
            data[other[0]].pop(other[1], None)
    units = data.get("units", {}) if isinstance(data.get("units"), dict) else {}
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE, e.g. gear.speed_rpm=6000")
        key, value = item.split("=", 1)
        parts = key.strip().split(".")
        if parts[0] in BUILTIN_UNITS and parts[0] not in units and len(parts) == 2:
            # a built-in type name: every unit of that type (ersfd_damper.h_boss_mm=0.15)
            matching = [
                u for u, spec in units.items() if isinstance(spec, dict) and spec.get("fmu") == parts[0]
            ]
            if not matching:
                raise ValueError(f"--set {item!r}: no unit has fmu = {parts[0]!r}")
            for u in matching:
                units[u].setdefault("parameters", {})[parts[1]] = parse_value(value.strip())
            continue
        if parts[0] in units and parts[0] not in SCHEMA:
            if len(parts) == 2 and parts[1] not in UNIT_KEYS:
                parts = ["units", parts[0], "parameters", parts[1]]
            else:
                parts = ["units", *parts]
        node = data
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ValueError(f"--set {item!r}: {p!r} is not a table")
        node[parts[-1]] = parse_value(value.strip())
    return data
