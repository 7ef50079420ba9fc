"""What the master records: the recorded variables at the recorded times (any FMI type), and the
outcome of every communication step."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gearcosim.cosim.signals import StringTable

__all__ = ["Recording", "StepStats"]


@dataclass
class StepStats:
    """Outcome of one communication step."""

    iterations: int
    residual_force: float
    residual_displacement: float
    converged: bool


@dataclass
class Recording:
    """What the master records: selected variables at the recorded times, and per-step statistics.

    Attributes
    ----------
    names : list of str
        Recorded variables, ``"unit.variable"``.
    t : list of float
        Recorded times (s), the start time first.
    values : list of ndarray
        One row per recorded time, in the order of ``names`` (float64: Integers and Booleans exactly,
        Strings as their index in ``strings``).
    step_t, iterations, residual_force, residual_displacement, converged : lists
        One entry per accepted step (end time of the step).
    types : list of str
        Value type of each name (``Real``, ``Integer``, ``Boolean``, ``String``); empty: all Real.
    strings : StringTable
        The texts of the String columns.
    """

    names: list[str]
    types: list[str] = field(default_factory=list)
    strings: StringTable = field(default_factory=StringTable)
    t: list[float] = field(default_factory=list)
    values: list[np.ndarray] = field(default_factory=list)
    step_t: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    residual_force: list[float] = field(default_factory=list)
    residual_displacement: list[float] = field(default_factory=list)
    converged: list[bool] = field(default_factory=list)

    def as_arrays(self) -> dict[str, np.ndarray]:
        """Copy into arrays: ``t (n,)``, ``values (n, len(names))`` and the per-step statistics.

        ``types`` gives the value type of each column. ``values`` holds Reals, Integers and Booleans
        (as 0 and 1) as float64 numbers and NaN in String columns; when there are String columns,
        ``text (n, len(names))`` (object) holds their texts, None elsewhere.
        """
        n = len(self.t)
        values = np.asarray(self.values[:n], dtype=float).reshape(n, len(self.names))
        types = self.types or ["Real"] * len(self.names)
        out = {
            "t": np.asarray(self.t[:n], dtype=float),
            "values": values,
            "types": np.asarray(types, dtype=str),
            "step_t": np.asarray(self.step_t, dtype=float),
            "iterations": np.asarray(self.iterations, dtype=np.int64),
            "residual_force": np.asarray(self.residual_force, dtype=float),
            "residual_displacement": np.asarray(self.residual_displacement, dtype=float),
            "converged": np.asarray(self.converged, dtype=bool),
        }
        text_cols = [j for j, vtype in enumerate(types) if vtype == "String"]
        if text_cols:
            text = np.full(values.shape, None, dtype=object)
            for j in text_cols:
                text[:, j] = self.strings.decode(values[:, j])
                values[:, j] = np.nan
            out["text"] = text
        return out

    def statistics(self) -> dict[str, Any]:
        """Convergence statistics for the manifest."""
        it = np.asarray(self.iterations, dtype=float)
        conv = np.asarray(self.converged, dtype=bool)
        if it.size == 0:
            return {"steps": 0}
        bad = np.flatnonzero(~conv)
        return {
            "steps": int(it.size),
            "iterations_total": int(it.sum()),
            "iterations_mean": float(it.mean()),
            "iterations_max": int(it.max()),
            "residual_force_max": float(np.max(self.residual_force)),
            "residual_displacement_max": float(np.max(self.residual_displacement)),
            "nonconverged_steps": int(bad.size),
            "first_nonconverged_t": float(self.step_t[bad[0]]) if bad.size else None,
        }
