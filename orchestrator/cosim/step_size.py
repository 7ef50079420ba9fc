"""The step size that ends a step exactly at a given time: the master's last step ends at the stop time
it gave its units (:meth:`gearcosim.cosim.master.Master.run`).

With a constant step ``h``, the last step starts at ``t = t0 + (n - 1) h`` and ``t + h`` can round one
unit in the last place past ``t0 + n h`` (``0.009 + 0.001 = 0.010000000000000002`` against ``10 *
0.001 = 0.01``). A unit that checks ``t + h <= stopTime`` (FMI 2.0: a host must not step past the stop
time of ``fmi2SetupExperiment``; libcosim's crane demo units refuse it) then refuses the last step.
"""

from __future__ import annotations

import math

__all__ = ["step_to"]


def step_to(t: float, t_end: float) -> float:
    """The step ``h`` with ``t + h == t_end`` in floating point, or where no double gives that, the
    largest with ``t + h <= t_end``.

    Parameters
    ----------
    t, t_end : float
        The step's start and end (s), ``t_end > t``.

    Returns
    -------
    float
        ``t_end - t`` (exact when ``t_end <= 2 t``, Sterbenz), stepped down to the next double while
        ``t + h`` rounds past ``t_end``.

    Raises
    ------
    ValueError
        ``t_end`` is not after ``t``, or either is not finite.
    """
    if not (math.isfinite(t) and math.isfinite(t_end) and t_end > t):
        raise ValueError(f"a step from t = {t!r} s must end after it, at a finite time; got {t_end!r} s")
    h = t_end - t
    while t + h > t_end and h > 0:
        h = math.nextafter(h, 0.0)
    return h
