"""The variables a scenario records, computed from native states (the FMUs' outputs without the FMUs)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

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
        wiring["p"]: (system.damper_p, system.journal_p),
        wiring["g"]: (system.damper_g, system.journal_g),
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
            damper, idx = body_of[unit]
            if unit not in damper_res:
                damper_res[unit] = [damper.evaluate(*yi[list(idx)]) for yi in Y]
            out[:, j] = [float(getattr(r, var)) for r in damper_res[unit]]
    return out
