"""What a run recorded, as one typed object: :class:`RunData` (the variables at the recorded times)
with :class:`MasterSteps` (the co-simulation master's statistics of each step).

Every backend returns it (:meth:`gearcosim.run.backends.Backend.data`), the run folder writes it
(:meth:`gearcosim.run.folder.RunFolder.write_timeseries`) and a run's outcome carries it
(:class:`gearcosim.run.RunOutcome`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["MasterSteps", "RunData"]


@dataclass
class MasterSteps:
    """The co-simulation master's statistics, one entry per accepted step.

    Attributes
    ----------
    t : ndarray (m,)
        End time of each step (s).
    iterations : ndarray (m,) of int
        Iterations of the step (1 for an explicit pass).
    residual_force : ndarray (m,)
        Final force residual ``max |F~ - F|`` (N).
    residual_displacement : ndarray (m,)
        Final residual of the leader's coupled outputs (the SI unit of each).
    converged : ndarray (m,) of bool
        The step met the tolerances.
    """

    t: np.ndarray
    iterations: np.ndarray
    residual_force: np.ndarray
    residual_displacement: np.ndarray
    converged: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)


@dataclass
class RunData:
    """The variables a run recorded so far.

    Attributes
    ----------
    names : list of str
        Recorded variables, ``"unit.variable"``.
    t : ndarray (n,)
        Recorded times (s).
    values : ndarray (n, len(names))
        Reals, Integers and Booleans (0, 1) as float64; NaN in String columns.
    types : list of str
        FMI value type of each name (``Real``, ``Integer``, ``Boolean``, ``String``).
    text : ndarray (n, len(names)) of object, optional
        The texts of the String columns (None elsewhere); None when there is no String column.
    steps : MasterSteps, optional
        The master's statistics of each step (None for the native engine, which has no master).
    """

    names: list[str]
    t: np.ndarray
    values: np.ndarray
    types: list[str] = field(default_factory=list)
    text: np.ndarray | None = None
    steps: MasterSteps | None = None

    def __post_init__(self) -> None:
        if not self.types:
            self.types = ["Real"] * len(self.names)
        if len(self.types) != len(self.names):
            raise ValueError(f"{len(self.types)} types for {len(self.names)} recorded variables")

    @classmethod
    def from_recording(cls, recording: Any) -> RunData:
        """The data of a master's :class:`gearcosim.cosim.Recording`."""
        arr = recording.as_arrays()
        return cls(
            list(recording.names),
            arr["t"],
            arr["values"],
            [str(x) for x in arr["types"]],
            arr.get("text"),
            MasterSteps(
                arr["step_t"],
                arr["iterations"],
                arr["residual_force"],
                arr["residual_displacement"],
                arr["converged"],
            ),
        )

    def as_arrays(self) -> dict[str, np.ndarray]:
        """The arrays by name (:attr:`gearcosim.run.RunOutcome.arrays`): ``t`` and ``values``; where a
        master ran, also ``types``, ``step_t``, ``iterations``, ``residual_force``,
        ``residual_displacement``, ``converged``, and ``text`` with String columns."""
        out: dict[str, np.ndarray] = {"t": self.t, "values": self.values}
        if self.steps is not None:
            s = self.steps
            out.update(
                types=np.asarray(self.types, dtype=str),
                step_t=s.t,
                iterations=s.iterations,
                residual_force=s.residual_force,
                residual_displacement=s.residual_displacement,
                converged=s.converged,
            )
        if self.text is not None:
            out["text"] = self.text
        return out
