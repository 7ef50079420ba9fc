"""The damper result record, the contact error and journal-state checks shared by both models."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["ContactError", "DamperResult", "check_state", "check_states"]

_INPUTS = ("x", "y", "vx", "vy")


class ContactError(ValueError):
    """The journal state is at or beyond contact (see the models' ``contact`` policy)."""


@dataclass(frozen=True)
class DamperResult:
    """Film forces and film measures of one journal state (floats) or of many (arrays).

    Attributes
    ----------
    Fx, Fy : float
        Force on the journal, N (inner film, or inner + outer + ring with ``journal_force="total"``).
    eps : float
        Eccentricity ratio ``e / c1`` (after clamping when saturated).
    beta : float
        Attitude angle ``atan2(y, x)``, rad.
    h_min : float
        Minimum film thickness over the grid nodes of all films, m.
    p_max_inner, p_max_outer : float
        Maximum film pressures, Pa (gauge).
    Fx_outer, Fy_outer : float
        Outer film force on the ring, N (0 for the FLSFD).
    Fx_ring, Fy_ring : float
        Elastic ring force on the journal through the inner bosses, N (0 for the FLSFD).
    saturated : bool
        The state was clamped to the contact limit (``contact="saturate"``).
    """

    Fx: float
    Fy: float
    eps: float
    beta: float
    h_min: float
    p_max_inner: float
    p_max_outer: float
    Fx_outer: float
    Fy_outer: float
    Fx_ring: float
    Fy_ring: float
    saturated: bool

    def as_dict(self) -> dict:
        """Plain ``dict`` of the fields."""
        return asdict(self)


def check_state(x: float, y: float, vx: float, vy: float) -> tuple[float, float, float, float]:
    """Convert a journal state to floats; NaN/inf/non-numbers raise ``ValueError`` naming the input."""
    out = []
    for name, v in zip(_INPUTS, (x, y, vx, vy), strict=True):
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"journal state {name} must be a real number (SI); got {v!r}") from None
        if not math.isfinite(f):
            raise ValueError(f"journal state {name} must be finite (SI); got {v!r}")
        out.append(f)
    return out[0], out[1], out[2], out[3]


def check_states(X) -> np.ndarray:
    """Validate an ``(n, 4)`` array of states ``[x, y, vx, vy]``; returns it as float64."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != 4:
        raise ValueError(f"states must have shape (n, 4) as [x, y, vx, vy]; got {X.shape}")
    bad = ~np.isfinite(X)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ValueError(f"journal state {_INPUTS[col]} in row {row} must be finite; got {X[row, col]!r}")
    return X


def stack_results(results: list[DamperResult]) -> DamperResult:
    """Combine per-state results into one result of arrays."""
    names = DamperResult.__dataclass_fields__
    cols = {n: np.array([getattr(r, n) for r in results]) for n in names}
    return DamperResult(**cols)
