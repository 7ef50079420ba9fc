"""Typed values in a scenario: a TOML value for an FMU variable of any FMI type, and the messages that
name a variable's type and causality.

One rule per type, for parameters, constant inputs and (through :func:`cell_value`) the cells of an
input table:

| FMI type | TOML value | checked |
| --- | --- | --- |
| Real | number (integer or float, not a boolean) | finite, the FMU's declared ``min``/``max`` |
| Integer | integer | 32-bit (``fmi2Integer``), declared ``min``/``max`` |
| Enumeration | integer (the item's value) | one of the declared items, declared ``min``/``max`` |
| Boolean | ``true`` / ``false`` | |
| String | string | |
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from typing import Any

from gearcosim.cosim.fmi3_types import FMI3_RANGES
from gearcosim.cosim.interface import Variable

__all__ = [
    "INT32",
    "causality_problem",
    "cell_value",
    "checked_value",
    "describe",
    "input_setter",
    "kind_name",
    "number_text",
    "type_problem",
]

#: Range of an ``fmi2Integer`` (a C ``int``, 32 bits on every FMI 2.0 platform).
INT32 = (-(2**31), 2**31 - 1)
_KIND = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_ARTICLE = {"input": "an input", "output": "an output", "independent": "the independent variable"}


#: A number as CSV files write it: decimal digits, an optional point and exponent (or inf / nan).
#: Python's ``float`` also reads ``8_0e-6`` (as 8e-5), other scripts' digits and inner spaces.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|infinity|nan)", re.I)


def number_text(text: str) -> float:
    """The number a CSV cell holds (surrounding spaces ignored), read as CSV files write numbers.

    Raises
    ------
    ValueError
        Not a decimal number: the message says what is allowed (``float`` alone would read
        ``8_0e-6`` as 8e-5).
    """
    t = text.strip()
    if not _NUMBER.fullmatch(t):
        hint = " (an underscore is not allowed in a number)" if "_" in t else ""
        raise ValueError(f"{text!r} is not a decimal number{hint}")
    return float(t)


def kind_name(kind: type) -> str:
    """How an error message names a schema type."""
    return {
        float: "a number",
        int: "an integer",
        bool: "true or false",
        str: "a string",
        list: "an array",
        dict: "a table",
    }[kind]


def type_problem(value: Any, kind: type) -> str | None:
    """Why ``value`` is not of schema type ``kind`` (``float`` admits integers, never booleans), or None."""
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, kind)
    return None if ok else f"expected {kind_name(kind)}, got {type(value).__name__} {value!r}"


def describe(var: Variable) -> str:
    """``an Integer output``, ``a Real parameter``, ``an Enumeration (an Integer) input``..."""
    label = var.label
    role = var.causality if var.causality != "independent" else "independent variable"
    return f"{'an' if label[0] in 'AEIOU' else 'a'} {label} {role}"


def causality_problem(unit: str, var: Variable, wanted: str, allowed: list[str]) -> str:
    """Message for a variable that exists with another causality than ``wanted``."""
    want = _ARTICLE.get(wanted, f"a {wanted}")
    return (
        f"{var.name!r} of unit {unit!r} is {describe(var)}, not {want} "
        f"({wanted}s of {unit!r}: {', '.join(allowed) or 'none'})"
    )


def checked_value(var: Variable, value: Any) -> Any:
    """``value`` (as written in TOML) as a value of ``var``'s type, checked.

    Parameters
    ----------
    var : Variable
        The FMU variable it is for.
    value : any
        The TOML value (Reals already in SI).

    Returns
    -------
    float, int, bool or str

    Raises
    ------
    ValueError
        Wrong type (the message names the variable's type), not finite, outside the 32-bit Integer
        range, the declared range or the enumeration's items.
    """
    problem = type_problem(value, _KIND[var.base_type])
    if problem:
        raise ValueError(f"{problem} ({var.name!r} is {describe(var)})")
    return _in_range(var, value)


def _in_range(var: Variable, value: Any) -> Any:
    if var.base_type == "Real":
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{value!r} is not finite")
    elif var.base_type == "Integer":
        value = int(value)
        lo, hi = FMI3_RANGES.get(var.fmi_type, INT32)
        if not lo <= value <= hi:
            kind = (
                f"an FMI 3.0 {var.fmi_type}" if var.fmi_type in FMI3_RANGES else "an FMI Integer has 32 bits"
            )
            raise ValueError(f"{value} out of range: {kind} ({lo}..{hi})")
        if var.items and value not in {v for v, _ in var.items}:
            items = ", ".join(f"{v} = {n}" for v, n in var.items)
            raise ValueError(f"{value} is not an item of the enumeration {var.name!r} ({items})")
    else:
        return value
    if (var.min is not None and value < var.min) or (var.max is not None and value > var.max):
        raise ValueError(f"{value!r} out of range [{var.min}, {var.max}] declared by the FMU")
    return value


def cell_value(var: Variable, text: str) -> Any:
    """One cell of an input table (CSV text) as a value of ``var``'s type.

    Reals and Integers are numbers (an Integer cell may be written ``3.0``, as tools that write
    every column as floats do, but not ``2.5``); Booleans are ``true``/``false`` or ``1``/``0`` (any
    case); Strings are the text as it stands (CSV quoting removed).

    Raises
    ------
    ValueError
        The text is not a value of the type, or out of range (message names the type).
    """
    vtype = var.base_type
    if vtype == "String":
        return text
    t = text.strip()
    if vtype == "Boolean":
        value = _BOOLEANS.get(t.lower())
        if value is None:
            raise ValueError(f"{text!r} is not a Boolean (true/false or 1/0) for {describe(var)}")
        return value
    try:
        number = number_text(t)
    except ValueError:
        hint = " (an underscore is not allowed in a number)" if "_" in t else ""
        raise ValueError(f"{text!r} is not a number{hint}, for {describe(var)}") from None
    if vtype == "Integer":
        if not (math.isfinite(number) and number == int(number)):
            raise ValueError(f"{text!r} is not an integer, for {describe(var)}")
        number = int(number)
    return _in_range(var, number)


_BOOLEANS: Mapping[str, bool] = {"true": True, "false": False, "1": True, "0": False}


def input_setter(inputs: Mapping[str, Any]) -> Callable[[Any], None]:
    """An ``in_initialization`` for :meth:`gearcosim.cosim.units.Unit.initialize`: sets ``inputs``
    (name -> value) on the unit."""

    def set_inputs(unit: Any) -> None:
        for name, value in inputs.items():
            unit.set_value(name, value)

    return set_inputs
