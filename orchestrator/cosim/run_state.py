"""The run state of a :class:`~gearcosim.cosim.master.Master`: everything the rest of a run depends on,
as named arrays (``np.savez`` stores them; a run's resume file, :mod:`gearcosim.run.resume`).

What persists across communication steps, and so is saved:

- the master's own state: the time (s) and the ``run`` it is in (start time, steps done: the
  continued run steps on the same times ``t0 + n h`` and records the same steps), the tear values
  and the previous ones (the linear predictor), the signal vector, the IQN-ILS columns kept for
  reuse (``iqn_reuse``), the String table, the non-convergence warning flag, the time spent in each
  unit (s);
- the recording so far, with its per-step statistics (iterations, residuals, converged);
- every unit's serialized FMU state (``unit/<name>``, :meth:`~gearcosim.cosim.units.Unit.serialize_state`),
  memoryless or not: a damper with an elastic ring has state, and restoring a memoryless unit's
  state costs little and assumes nothing.

Within-step relaxation state (Aitken's factor, the step's own IQN-ILS columns) starts afresh every
step (:class:`~gearcosim.cosim.master._Relaxation`) and is not kept. Input tables are functions of
time and hold no state. This module is the master's companion: it reads and sets the master's
private attributes, so the master's other code need not know about resuming.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["master_run_state", "restore_master_run_state"]


def master_run_state(master: Any) -> dict[str, np.ndarray]:
    """The run state of ``master`` after its last accepted step (module docstring).

    Parameters
    ----------
    master : Master
        Typed ``Any`` here: the master imports this module (no import cycle).

    Returns
    -------
    dict of str to ndarray

    Raises
    ------
    UnitError
        A unit cannot serialize its state.
    """
    rec = master.recording
    n_tear = len(master._u)
    relax = master._relax
    seg = master._segment
    state = {
        "t": np.float64(master.t),
        "segment": np.array([seg[0], seg[1]], dtype=np.float64) if seg is not None else np.zeros(0),
        "u": master._u.copy(),
        "u_prev": master._u_prev.copy() if master._u_prev is not None else np.zeros(0),
        "has_u_prev": np.bool_(master._u_prev is not None),
        "u_prev2": master._u_prev2.copy() if master._u_prev2 is not None else np.zeros(0),
        "has_u_prev2": np.bool_(master._u_prev2 is not None),
        "signal": master._signal.copy(),
        "iqn_V": np.array(relax._old_V).reshape(len(relax._old_V), n_tear),
        "iqn_W": np.array(relax._old_W).reshape(len(relax._old_W), n_tear),
        "warned": np.bool_(master._warned),
        "strings": np.array(master._strings.texts, dtype=str),
        "time_in_units": np.array([master.time_in_units[u.name] for u in master.units]),
        "unit_time": np.array([u.time for u in master.units]),
        "rec_t": np.asarray(rec.t, dtype=np.float64),
        "rec_values": np.asarray(rec.values, dtype=np.float64).reshape(len(rec.t), len(rec.names)),
        "rec_step_t": np.asarray(rec.step_t, dtype=np.float64),
        "rec_iterations": np.asarray(rec.iterations, dtype=np.int64),
        "rec_residual_force": np.asarray(rec.residual_force, dtype=np.float64),
        "rec_residual_displacement": np.asarray(rec.residual_displacement, dtype=np.float64),
        "rec_converged": np.asarray(rec.converged, dtype=bool),
    }
    for u in master.units:
        state[f"unit/{u.name}"] = np.frombuffer(u.serialize_state(), dtype=np.uint8).copy()
    return state


def restore_master_run_state(master: Any, state: Mapping[str, np.ndarray]) -> None:
    """Restore a state from :func:`master_run_state` into ``master``, built and initialised from the
    same scenario with the same parameters; ``master.run`` then continues that run.

    Parameters
    ----------
    master : Master
    state : mapping of str to ndarray

    Raises
    ------
    UnitError
        A unit refused its saved state.
    KeyError, ValueError
        The state is not a master's (a key missing, shapes that do not fit this master).
    """
    for u in master.units:
        u.restore_serialized_state(np.asarray(state[f"unit/{u.name}"], dtype=np.uint8).tobytes())
    for u, t in zip(master.units, np.asarray(state["unit_time"], dtype=float), strict=True):
        u.time = float(t)
    if state["signal"].shape != master._signal.shape or state["u"].shape != master._u.shape:
        raise ValueError("the saved coupling signals do not fit this master (another scenario?)")
    master.t = float(state["t"])
    seg = np.asarray(state["segment"])
    master._segment = (float(seg[0]), int(seg[1])) if seg.size else None
    master._u = np.array(state["u"], dtype=np.float64)
    master._u_prev = np.array(state["u_prev"], dtype=np.float64) if bool(state["has_u_prev"]) else None
    master._u_prev2 = np.array(state["u_prev2"], dtype=np.float64) if bool(state["has_u_prev2"]) else None
    master._signal[:] = state["signal"]
    master._relax._old_V = [np.array(c) for c in state["iqn_V"]]
    master._relax._old_W = [np.array(c) for c in state["iqn_W"]]
    master._warned = bool(state["warned"])
    master._strings.texts = [str(x) for x in state["strings"]]
    master._strings._ids = {x: i for i, x in enumerate(master._strings.texts)}
    for u, spent in zip(master.units, np.asarray(state["time_in_units"], dtype=float), strict=True):
        master.time_in_units[u.name] = float(spent)
    rec = master.recording
    rec.t = [float(x) for x in state["rec_t"]]
    rec.values = [np.array(row) for row in state["rec_values"]]
    rec.step_t = [float(x) for x in state["rec_step_t"]]
    rec.iterations = [int(x) for x in state["rec_iterations"]]
    rec.residual_force = [float(x) for x in state["rec_residual_force"]]
    rec.residual_displacement = [float(x) for x in state["rec_residual_displacement"]]
    rec.converged = [bool(x) for x in state["rec_converged"]]
