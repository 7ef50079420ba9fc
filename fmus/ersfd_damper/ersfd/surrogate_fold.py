"""Reduced coordinates of a journal state for the surrogate: the ring symmetry fold and the speed.

A state ``(x, y, vx, vy)`` is mapped to the reduced coordinates

* ``eps = |(x, y)| / c1`` and ``beta = atan2(y, x)``;
* ``b`` in ``[0, gamma]``: ``beta`` folded by the ring layout's symmetry group (rotation by the boss
  pitch ``2 gamma`` about the damper centre and mirror about every boss axis). With
  ``r = (beta - theta0) mod 2 gamma``: ``b = r`` if ``r <= gamma``, else ``b = 2 gamma - r`` and the state
  is *mirrored*;
* ``phi``: direction of the velocity relative to the eccentricity direction,
  ``atan2(v_t, v_r)`` with ``v_r, v_t`` its components on ``e_r = (cos beta, sin beta)`` and
  ``e_t = (-sin beta, cos beta)``; negated when mirrored;
* ``speed = |v|``.

By the velocity homogeneity of the film force, ``F(x, y, v) = |v| f(eps, b, phi)`` in the
eccentricity frame, where the mirror flips the tangential component. ``unfold_vector`` applies that
rule. ``eps = 0`` takes ``beta = 0`` (atan2's convention); the force per unit speed is continuous there
in the reduced chart.

Everything here is a plain scalar function compiled with numba (used by both the vectorised and the
scalar evaluation paths, and callable from other compiled code).
"""

from __future__ import annotations

import numpy as np

# The compiled fold lives in surrogate_nb.py beside every compiled caller: numba's cache is keyed on
# the defining file only, so keeping callers and callees in one file keeps the cache consistent.
from .surrogate_nb import fold_state, fold_states, unfold_vector

__all__ = ["fold_state", "fold_states", "state_from_reduced", "unfold_vector"]


def state_from_reduced(eps, b, phi, speed, c1, theta0):
    """A journal state with the given reduced coordinates (unmirrored: ``beta = theta0 + b``).

    Parameters
    ----------
    eps, b, phi, speed : array_like
        Eccentricity ratio, folded angle (rad), velocity direction (rad), speed (m/s).
    c1 : float
        Inner clearance, m.
    theta0 : float
        Angle of inner boss 0, rad.

    Returns
    -------
    x, y, vx, vy : ndarray
        m, m, m/s, m/s.
    """
    eps, b, phi, speed = np.broadcast_arrays(*(np.asarray(a, float) for a in (eps, b, phi, speed)))
    beta = theta0 + b
    e = eps * c1
    return (e * np.cos(beta), e * np.sin(beta), speed * np.cos(beta + phi), speed * np.sin(beta + phi))
