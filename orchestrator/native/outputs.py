"""The variables a scenario records, computed from native states (the FMUs' outputs without the FMUs)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gearcosim.native.system import CoupledSystem

__all__ = ["recorded_values"]


def recorded_values(
    system: CoupledSystem,
    wiring: Mapping[str, str],
    outputs: Sequence[str],
    t: np.ndarray,
    Y: np.ndarray,
) -> np.ndarray:
    """Recorded variables ``"unit.variable"`` at native states, as the FMUs would output them.

    Parameters
    ----------
    system : CoupledSystem
    wiring : mapping
        :meth:`CoupledSystem.wiring` (``gear``, ``p``, ``g`` unit names).
    outputs : sequence of str
        ``"unit.variable"`` names of gear states, gear outputs and damper outputs.
    t : ndarray (n,)
        Times (s).
    Y : ndarray (n, n_state)
        States (SI).

    Returns
    -------
    ndarray (n, len(outputs))
        SI values; gear outputs by ``GearPair.outputs``, the journal outputs (``xj_p`` ...) from the
    journal DOFs (series) or the body centres (parallel), damper outputs by the damper's ``evaluate``.
    """
    from gearpair import JOURNAL_NAMES

    gear = wiring["gear"]
    state_index = {name: i for i, name in enumerate(system.pair.state_names)}
    for body, idx in (("p", system.journal_p), ("g", system.journal_g)):
        state_index.update(zip(JOURNAL_NAMES[body], idx, strict=True))
    body_of = {
        wiring["p"]: (system.damper_p, system.journal_p, system.ring_p),
        wiring["g"]: (system.damper_g, system.journal_g, system.ring_g),
    }
    out = np.empty((len(t), len(outputs)))
    gear_out: list[dict[str, float]] | None = None
    damper_res: dict[str, list] = {}
    for j, full in enumerate(outputs):
        unit, var = full.split(".", 1)
        if unit == gear:
            if var in state_index:
                out[:, j] = Y[:, state_index[var]]
            else:
                if gear_out is None:
                    gear_out = [system.pair.outputs(ti, yi) for ti, yi in zip(t, Y, strict=True)]
                out[:, j] = [g[var] for g in gear_out]
        else:
            damper, idx, ring = body_of[unit]
            if unit not in damper_res:
                damper_res[unit] = [_damper_outputs(damper, yi, list(idx), ring) for yi in Y]
            out[:, j] = [float(r[var]) for r in damper_res[unit]]
    return out


def _damper_outputs(damper: Any, y: np.ndarray, idx: list[int], ring: slice | None) -> dict[str, float]:
    """A damper's outputs at one native state: its result's fields, and with a ring state the ring's
    deflections at the bosses (``ring_in_k``, ``ring_out_k``, as the damper FMU names them)."""
    if ring is None:
        res = damper.evaluate(*y[idx])
        return _Fields(res)
    res = damper.rate(*y[idx], y[ring], linearise=False).result
    out = _Fields(res)
    inner, outer = damper.boss_deflections(y[ring])
    for k, (a, b) in enumerate(zip(inner, outer, strict=True)):
        out[f"ring_in_{k}"], out[f"ring_out_{k}"] = float(a), float(b)
    return out


class _Fields(dict):
    """A result's attributes as a mapping (``fields[name]``), with extra entries set on top."""

    def __init__(self, result: Any) -> None:
        super().__init__()
        self._result = result

    def __missing__(self, name: str) -> float:
        return float(getattr(self._result, name))
