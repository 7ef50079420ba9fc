"""The elastic-ring damper as a unit with state, for co-simulation slaves and hosts (no FMI here).

:class:`RingUnit` holds the ring coordinates ``d`` of an :class:`ersfd.elastic_ring.ElasticERSFD` and
advances them over communication steps (:func:`ersfd.ring_dynamics.advance`), with the journal's
motion over a step taken from its inputs:

* ``"hold"`` (the FMI 2.0 reading: the inputs set before a step are the values at its start): the
  journal moves on with the velocity it has, ``q(tau) = q0 + v0 tau``, ``v(tau) = v0``;
* ``"ends"`` (a master that gives the inputs at the step's end, as the gearcosim master does): the cubic
  Hermite curve through the positions and velocities at both ends, ``C^1`` across steps.

Its outputs are the model's at the current inputs and ring state (direct feedthrough).
"""

from __future__ import annotations

import math

import numpy as np

from .elastic_ring import ElasticERSFD
from .result import DamperResult
from .ring_dynamics import advance

__all__ = ["JOURNAL_MOTIONS", "RingUnit", "hermite_journal"]

#: How the journal moves over a step (module docstring).
JOURNAL_MOTIONS = ("hold", "ends")


def hermite_journal(u0, u1, h: float):
    """``tau -> (x, y, vx, vy)`` on the cubic Hermite curve from ``u0`` at 0 to ``u1`` at ``h``
    (``u = (x, y, vx, vy)``, m and m/s)."""
    x0, y0, vx0, vy0 = (float(v) for v in u0)
    x1, y1, vx1, vy1 = (float(v) for v in u1)

    def journal(tau: float) -> tuple[float, float, float, float]:
        s = tau / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d10, d01, d11 = (
            (6 * s**2 - 6 * s) / h,
            3 * s**2 - 4 * s + 1,
            (-6 * s**2 + 6 * s) / h,
            3 * s**2 - 2 * s,
        )
        return (
            h00 * x0 + h10 * h * vx0 + h01 * x1 + h11 * h * vx1,
            h00 * y0 + h10 * h * vy0 + h01 * y1 + h11 * h * vy1,
            d00 * x0 + d10 * vx0 + d01 * x1 + d11 * vx1,
            d00 * y0 + d10 * vy0 + d01 * y1 + d11 * vy1,
        )

    return journal


class RingUnit:
    """An elastic-ring damper with its ring state (module docstring).

    Parameters
    ----------
    model : ElasticERSFD
    """

    def __init__(self, model: ElasticERSFD) -> None:
        self.model = model
        #: The ring's state (:meth:`ersfd.elastic_ring.ElasticERSFD.rate`).
        self.d = np.zeros(model.n_state)

    @property
    def params(self):
        """The damper's :class:`ersfd.ERSFDParams`."""
        return self.model.params

    def reset(self, x: float, y: float) -> None:
        """The ring at rest in static equilibrium with the journal at ``(x, y)`` (m)."""
        self.d = self.model.static_ring(x, y)

    def evaluate(self, x: float, y: float, vx: float, vy: float) -> DamperResult:
        """Forces at the journal state ``(x, y, vx, vy)`` (m, m/s) and the current ring state."""
        return self.model.rate(x, y, vx, vy, self.d, linearise=False).result

    def step(self, u_prev, u_now, h: float, motion: str = "hold", max_step: float | None = None) -> None:
        """Advance the ring state over ``h`` (s); ``u = (x, y, vx, vy)`` (m, m/s).

        ``motion = "hold"``: ``u_now`` (the inputs the step is taken with) are the journal's state at
        the step's start, extrapolated with its velocity; ``"ends"``: ``u_prev`` at the start, ``u_now``
        at the end, the Hermite curve between (module docstring). ``max_step`` (s): the longest ring
        step within ``h`` (:func:`ersfd.ring_dynamics.advance`; None: one implicit step).

        Raises
        ------
        ersfd.ContactError
            A film closes during the step.
        ersfd.ring_dynamics.RingStepError
            The ring's implicit step failed after every halving.
        """
        if motion not in JOURNAL_MOTIONS:
            raise ValueError(f"motion must be one of {JOURNAL_MOTIONS}; got {motion!r}")
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"step h must be a finite number > 0 (s); got {h!r}")
        if motion == "ends":
            journal = hermite_journal(u_prev, u_now, h)
        else:
            x0, y0, vx0, vy0 = (float(v) for v in u_now)

            def journal(tau: float) -> tuple[float, float, float, float]:
                return x0 + vx0 * tau, y0 + vy0 * tau, vx0, vy0

        self.d = advance(self.model, self.d, h, journal, max_step).state

    def boss_deflections(self) -> tuple[np.ndarray, np.ndarray]:
        """Ring radial displacement (m, outward) at the inner and at the outer bosses."""
        return self.model.boss_deflections(self.d)
