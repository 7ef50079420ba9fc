"""``[coupling.linear]``: linear transformations of connections (``input = factor * output + offset``).

A scenario writes one entry per transformed input, keyed by the input the connection feeds::

    [coupling.linear]
    "b.u" = { factor = 1.3, offset = 50.0 }    # b.u = 1.3 * (its source) + 50

``factor`` (default 1) and ``offset`` (default 0) are finite numbers in the input's unit per the
output's. Refused, each at its key: an input no connection feeds, an input that is not Real (a
transformed Integer would not stay an integer), another key, and ``backend = "native"`` (the
monolithic engine has no connections to transform). SSP files bring theirs here
(``ssc:LinearTransformation``, unit conversions: :mod:`gearcosim.ssp`) and ``export-ssp`` writes them
back.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

from gearcosim.cosim.master import Connection
from gearcosim.scenario.model import UnitSpec
from gearcosim.scenario.values import describe

__all__ = ["linear_connections"]

_KEYS = ("factor", "offset")


def linear_connections(
    coupling: Any, connections: Sequence[Connection], units: Mapping[str, UnitSpec], backend: str
) -> tuple[list[Connection], list[tuple[str, str]]]:
    """The connections with the transformations of ``coupling["linear"]`` applied, and the problems.

    Parameters
    ----------
    coupling : any
        The scenario's ``[coupling]`` table as written (anything: checked here).
    connections : sequence of Connection
        The validated connections.
    units : mapping
        The validated units (their interfaces give the inputs' types).
    backend : str
        The scenario's backend.

    Returns
    -------
    (connections, problems)
        ``problems`` as ``(key, reason)``.
    """
    raw = coupling.get("linear") if isinstance(coupling, dict) else None
    if raw is None:
        return list(connections), []
    if not isinstance(raw, dict):
        return list(connections), [("coupling.linear", f"expected a table, got {type(raw).__name__}")]
    problems: list[tuple[str, str]] = []
    if backend == "native" and raw:
        problems.append(
            (
                "coupling.linear",
                'the native backend has no connections to transform: use "fmu" or "inprocess"',
            )
        )
    by_target = {c.target: i for i, c in enumerate(connections)}
    out = list(connections)
    for target, entry in raw.items():
        key = f"coupling.linear.{target}" if "." not in target else f'coupling.linear."{target}"'
        if target not in by_target:
            problems.append(
                (key, f"no connection feeds {target!r} (connected inputs: {', '.join(by_target)})")
            )
            continue
        if not isinstance(entry, dict):
            problems.append(
                (key, f"expected a table {{ factor = F, offset = O }}, got {type(entry).__name__}")
            )
            continue
        bad = [k for k in entry if k not in _KEYS]
        if bad:
            problems.append((key, f"unknown key {bad[0]!r} (allowed: factor, offset)"))
            continue
        values = {}
        for k in _KEYS:
            v = entry.get(k, 1.0 if k == "factor" else 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                problems.append((f"{key}.{k}", f"expected a finite number, got {v!r}"))
            values[k] = float(v) if isinstance(v, (int, float)) else 0.0
        conn = connections[by_target[target]]
        spec = units.get(conn.target_unit)
        var = spec.interface.variables.get(conn.target_var) if spec and spec.interface else None
        if var is not None and var.type != "Real":
            problems.append(
                (key, f"{target!r} is {describe(var)}: only Real inputs take a linear transformation")
            )
            continue
        out[by_target[target]] = dataclasses.replace(conn, factor=values["factor"], offset=values["offset"])
    return out, problems
