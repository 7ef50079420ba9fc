"""Typed signals between units: the connection rule for FMI types, Strings as numbers, timed inputs.

The master carries every coupled value in one float64 vector: Reals as they are, Integers (and
Enumerations) and Booleans exactly (every ``fmi2Integer``, a 32-bit int, is exact in a double;
Booleans are 0 and 1), Strings as their index in a :class:`StringTable` (equal texts, equal numbers,
so a String that did not change compares equal). This module holds what the master and the scenario
validator share about types, so both apply one rule:

- :func:`connection_problem`: an output feeds an input of the same value type (an Enumeration is an
  Integer, FMI 2.0 section 2.2.7), or an Integer feeds a Real (the one widening: exact, since every
  32-bit integer is a double). Real -> Integer would round and Boolean or String -> number would
  invent a coding, so they are refused;
- :func:`by_type`: variables of a unit grouped per value type, in :data:`FMI_TYPES` order;
- :class:`TimedInputs`: what the master needs from an input table (values of some inputs as a
  function of time; :mod:`gearcosim.scenario.input_table` implements it).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, Protocol

from gearcosim.cosim.interface import FMI_TYPES, Variable

__all__ = ["WIDENINGS", "StringTable", "TimedInputs", "by_type", "connection_problem"]

#: ``(source type, target type)`` pairs of different value types that a connection may join.
WIDENINGS = frozenset({("Integer", "Real")})


def connection_problem(source: Variable, target: Variable) -> str | None:
    """Why output ``source`` cannot feed input ``target`` because of their types, or None.

    Parameters
    ----------
    source, target : Variable
        The output and the input.

    Returns
    -------
    str or None
        A sentence naming both types and the rule.
    """
    a, b = source.base_type, target.base_type
    if a == b or (a, b) in WIDENINGS:
        return None
    return (
        f"types differ: {source.name!r} is {source.label}, {target.name!r} is {target.label}; a connection "
        "joins variables of one type (an Enumeration counts as an Integer), and the one widening is "
        "Integer -> Real"
    )


def by_type(variables: dict[str, Variable], names: Iterable[str]) -> dict[str, list[str]]:
    """``names`` grouped by value type (``Real``, ``Integer``, ``Boolean``, ``String`` order; empty
    groups left out; the order of ``names`` kept inside a group)."""
    names = list(names)
    groups = {t: [n for n in names if variables[n].base_type == t] for t in FMI_TYPES}
    return {t: g for t, g in groups.items() if g}


class StringTable:
    """Texts as numbers: each distinct text gets the next index, so a String can sit in a float vector.

    Attributes
    ----------
    texts : list of str
        Index -> text.
    """

    def __init__(self) -> None:
        self.texts: list[str] = []
        self._ids: dict[str, int] = {}

    def encode(self, values: Iterable[str]) -> list[int]:
        """Indices of ``values``, adding texts not seen before."""
        out = []
        for v in values:
            i = self._ids.get(v)
            if i is None:
                i = self._ids[v] = len(self.texts)
                self.texts.append(v)
            out.append(i)
        return out

    def decode(self, ids: Iterable[float]) -> list[str]:
        """The texts of indices (floats from the signal vector)."""
        return [self.texts[int(i)] for i in ids]


class TimedInputs(Protocol):
    """Values of some inputs of one unit as functions of time (an input table).

    Attributes
    ----------
    names : sequence of str
        The inputs, FMU variable names.
    """

    @property
    def names(self) -> Sequence[str]: ...

    def values_at(self, t: float, after_event: bool) -> Sequence[Any]:
        """The values at time ``t`` (s), one per name, of the variable's type. At a time listed twice
        (a jump), ``after_event`` chooses the value after the jump, else the one before it."""
        ...
