"""The steady-response analysis of one operating point, shared by every point function.

:func:`steady_point` runs one continuous trajectory on a :class:`PointEngine`: the transient
(extended block by block until the Poincaré drift settles), the recording, the measures (period-k
test, 0-1 test, largest Lyapunov exponent) and the classification.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from gearcosim.analysis.measures import LyapunovResult, classify, period_k_test, zero_one_test
from gearcosim.analysis.spectra import SettlingResult, order_spectrum, peak_to_peak, settling_check
from gearcosim.study.spec import AnalysisSettings

__all__ = ["PointEngine", "steady_point"]


class PointEngine(Protocol):
    """What :func:`steady_point` needs from a model: advance by whole forcing periods, and Lyapunov.

    Subclasses set ``period`` (s) and implement :meth:`advance` and :meth:`lyapunov`; a class with
    these members serves without subclassing (a protocol: :class:`gearcosim.native.NativeEngine`).
    """

    period: float

    def advance(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, record_every: int, t0: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate ``n_periods`` from ``y0`` at time ``t0`` (s; a whole number of periods, so at
        phase 0 of the section); returns (t, y every record_every steps including y0, Poincaré states
        once per period including y0).

        ``t0`` matters whenever the forcing has components that are not periodic in ``period`` (the
        gear pair's shaft-order unbalance beside the mesh period): restarting at 0 would jump their
        phase and start a new transient."""
        raise NotImplementedError

    def lyapunov(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, t0: float = 0.0
    ) -> LyapunovResult:
        """Largest exponent over ``n_periods`` from ``y0`` at time ``t0`` (1/s)."""
        raise NotImplementedError


def steady_point(
    engine: PointEngine,
    y0: np.ndarray,
    a: AnalysisSettings,
    check: Callable[[np.ndarray, np.ndarray], dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """Transient with settling check, recording, measures and classification of one operating point.

    ``check``, given the recorded states and those of the first transient (samples x state, both at
    the record's rate), returns more scalars to store (e.g. the journals' largest eccentricity and the
    samples beyond a damper's contact limit). The integration is the same with or without it.

    Returns a dict with ``y_final`` (state after the recording, phase 0), arrays (``poincare``,
    ``orbit_t``, ``orbit``, ``orders``, ``spectrum``, ``lyap_running``) and ``scalars`` (JSON-able:
    label, period, lam_T, lam_err_T, K, ptp per Poincaré coordinate, settled, drifts, transient used,
    timings).
    """
    t_start = time.perf_counter()
    T, spp = engine.period, a.steps_per_period
    obs = a.observable
    tr = _settle(engine, y0, a, record_transient=check is not None)
    t_sim = time.perf_counter() - t_start
    y_final = tr.P[-1].copy()
    pk = period_k_test(tr.P[:, obs], tr.scale[obs], k_max=a.k_max, rel_tol=a.period_rel_tol)
    K = zero_one_test(tr.P[:, obs], scale=tr.scale[obs]).K
    if a.lyapunov_periods:
        ly = engine.lyapunov(y_final, a.lyapunov_periods, spp, (tr.used + a.record_periods) * T)
        lam_T, err_T, running = ly.lam * T, ly.err * T, ly.running * T
    else:
        lam_T, err_T, running = float("nan"), float("nan"), np.zeros(0)
    cls = classify(pk, lam_T, err_T, K)
    arrays = _recorded_arrays(tr, a, T)
    scalars = {
        "label": cls.label,
        "family": cls.family,
        "period": cls.period,
        "lam_T": _finite_or_none(lam_T),
        "lam_err_T": _finite_or_none(err_T),
        "K": _finite_or_none(K),
        "reason": cls.reason,
        "period_residual_min": _finite_or_none(pk.residuals.min()),
        "ptp": [_finite_or_none(peak_to_peak(tr.Y[:, i])) for i in a.poincare_coords],
        "settled": tr.settling.settled,
        "drift_mean": tr.settling.drift_mean,
        "drift_spread": tr.settling.drift_spread,
        "transient_periods": tr.used,
        "mesh_period": T,
        "seconds_simulation": time.perf_counter() - t_start if not a.lyapunov_periods else t_sim,
        "seconds_total": time.perf_counter() - t_start,
    }
    if check is not None:
        scalars.update(check(tr.Y, tr.Y_transient))
    return {"y_final": y_final, **arrays, "lyap_running": np.asarray(running, np.float32), "scalars": scalars}


@dataclass
class _Trajectory:
    """The settled recording of :func:`_settle`.

    Attributes
    ----------
    t : ndarray
        The recording's times (s).
    Y : ndarray
        Its states (samples x state, SI).
    P : ndarray
        The Poincaré states after each recorded period.
    Y_transient : ndarray
        The states of the first transient (at the record's rate when asked for, else once per
        period; only ``y0`` without a transient).
    used : int
        The transient periods used.
    settling : SettlingResult
        The last settling check (:func:`gearcosim.analysis.spectra.settling_check`).
    scale : ndarray
        The peak-to-peak of each coordinate of ``Y``.
    """

    t: np.ndarray
    Y: np.ndarray
    P: np.ndarray
    Y_transient: np.ndarray
    used: int
    settling: SettlingResult
    scale: np.ndarray


def _settle(
    engine: PointEngine, y0: np.ndarray, a: AnalysisSettings, *, record_transient: bool
) -> _Trajectory:
    """The transient (at least ``transient_periods``, then blocks until the Poincaré cloud settles)
    and the recording: one continuous trajectory, every call starting where (and when) the previous
    one ended. ``record_transient``: the first transient at the record's rate (for a check)."""
    T, spp = engine.period, a.steps_per_period
    obs = a.observable
    y = np.asarray(y0, float)
    Y_transient = y[None, :]
    if a.transient_periods:  # recorded at the record's rate only when a check looks at it
        _, Y_transient, P = engine.advance(
            y, a.transient_periods, spp, a.record_every if record_transient else spp, 0.0
        )
        y = P[-1]
    used = a.transient_periods
    t, Y, P = engine.advance(y, a.record_periods, spp, a.record_every, used * T)
    P = P[1:]  # the state after each recorded period
    per = spp // a.record_every  # time-series samples per period
    while True:
        scale = np.ptp(Y, axis=0)
        st = settling_check(P[:, obs], scale[obs], n_block=a.settle_block)
        if st.settled or used + a.settle_block > a.max_transient_periods:
            break
        # not settled: slide the window one block on (the transient grows by one block)
        _, Yb, Pb = engine.advance(P[-1], a.settle_block, spp, a.record_every, (used + a.record_periods) * T)
        Y = np.concatenate([Y[a.settle_block * per :], Yb[1:]])
        P = np.concatenate([P[a.settle_block :], Pb[1:]])
        used += a.settle_block
    return _Trajectory(t, Y, P, Y_transient, used, st, scale)


def _recorded_arrays(tr: _Trajectory, a: AnalysisSettings, T: float) -> dict[str, np.ndarray]:
    """The stored arrays of a point but ``lyap_running``: the Poincaré points, the last
    ``orbit_periods`` of the orbit, and the order spectrum (mesh period ``T``, s) up to
    ``max_order``."""
    obs, spp = a.observable, a.steps_per_period
    orders, amp = order_spectrum(tr.t, tr.Y[:, obs], T)
    keep = orders <= a.max_order
    n_orb = a.orbit_periods * spp // a.record_every + 1
    coords = list(a.poincare_coords)
    return {
        "poincare": tr.P[:, coords].astype(np.float64),
        "orbit_t": (tr.t[-n_orb:] - tr.t[-n_orb]).astype(np.float32),
        "orbit": tr.Y[-n_orb:][:, coords].astype(np.float32),
        "orders": orders[keep].astype(np.float32),
        "spectrum": amp[keep].astype(np.float32),
    }


def _finite_or_none(x: float) -> float | None:
    """``x`` as a float, or None when it is not finite (JSON has no nan)."""
    x = float(x)
    return x if math.isfinite(x) else None
