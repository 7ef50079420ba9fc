"""Point functions that fail or take time, for the fault-injection tests (tests/reliability).

``point = "fault_points:always_fails"`` in a ``[sweep]`` table: every point raises, as a contact at
every speed would. ``"fault_points:slow_duffing"``: the Duffing stand-in, with a sleep per point
(``case`` key ``delay_s``) so that a sweep can be killed while its workers compute.
``"fault_points:sleepy"``: only the sleep and a stored record (no model, nothing compiled: a worker
starts at once), for the tests of processes and locks.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from duffing_standin import duffing_point


def always_fails(spec: Any, case: Mapping[str, Any], value: float, state: np.ndarray | None) -> dict:
    """Raise at every point (a physical failure: stored as ``failed``, the sweep goes on)."""
    raise RuntimeError("journal touches the ring")


def slow_duffing(spec: Any, case: Mapping[str, Any], value: float, state: np.ndarray | None) -> dict:
    """The Duffing stand-in after ``case["delay_s"]`` seconds of sleep (default 0.5)."""
    time.sleep(float(case.get("delay_s", 0.5)))
    return duffing_point(spec, {k: v for k, v in case.items() if k != "delay_s"}, value, state)


def sleepy(spec: Any, case: Mapping[str, Any], value: float, state: np.ndarray | None) -> dict:
    """Sleep ``case["delay_s"]`` seconds (default 0.5) and return a record of the stored shape: the
    value as the state (continued: the previous value plus this one), no measures."""
    time.sleep(float(case.get("delay_s", 0.5)))
    y = np.array([float(value) + (0.0 if state is None else float(state[0]))])
    nothing = dict.fromkeys(("period", "lam_T", "lam_err_T", "K", "ptp", "drift_mean", "drift_spread"))
    scalars = {"label": "period-1", "family": "periodic", "reason": "stand-in", "settled": True, **nothing}
    return {"y_final": y, "scalars": {**scalars, "transient_periods": 0}}
