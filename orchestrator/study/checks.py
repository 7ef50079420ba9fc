"""The checks of the scenario tables the study layer owns (``[sweep]``, ``[continuation]``), as
``table_checks`` of :func:`gearcosim.scenario.load_scenario`.

Each check imports its module when a scenario has its table: a plain run's validation does not load
the sweep and continuation machinery (scipy's linear algebra among it, ~0.1 s of every start).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from gearcosim.scenario.model import UnitSpec

__all__ = ["TABLE_CHECKS"]


def _sweep(table: Any, data: Mapping[str, Any], units: Mapping[str, UnitSpec]) -> list[tuple[str, str]]:
    """:func:`gearcosim.study.spec.sweep_problems`."""
    from gearcosim.study.spec import sweep_problems

    return sweep_problems(table, data, units)


def _continuation(
    table: Any, data: Mapping[str, Any], units: Mapping[str, UnitSpec]
) -> list[tuple[str, str]]:
    """:func:`gearcosim.study.continuation.continuation_problems`."""
    from gearcosim.study.continuation import continuation_problems

    return continuation_problems(table, data, units)


#: Table name -> check (``gearcosim.scenario.TableCheck``).
TABLE_CHECKS = {"sweep": _sweep, "continuation": _continuation}
