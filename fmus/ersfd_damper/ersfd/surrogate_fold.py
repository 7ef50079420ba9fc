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

import math

import numba as nb
import numpy as np

__all__ = ["fold_state", "fold_states", "state_from_reduced", "unfold_vector"]


@nb.njit(cache=True, fastmath=False)
def fold_state(x, y, vx, vy, c1, gamma, theta0):
    """Reduced coordinates of one state.

    Returns
    -------
    eps, beta, b, phi, speed, mirror, cb, sb : float
        ``mirror`` is ``-1.0`` for a mirrored state, else ``1.0``; ``cb, sb = cos(beta), sin(beta)``
        (-, rad, rad, rad, m/s, -, -, -).
    """
    e = math.sqrt(x * x + y * y)
    eps = e / c1
    beta = math.atan2(y, x)
    if e > 0.0:
        cb = x / e
        sb = y / e
    else:
        cb = 1.0
        sb = 0.0
    pitch = 2.0 * gamma
    r = (beta - theta0) % pitch
    mirror = 1.0
    b = r
    if r > gamma:
        b = pitch - r
        mirror = -1.0
    vr = vx * cb + vy * sb
    vt = -vx * sb + vy * cb
    speed = math.sqrt(vx * vx + vy * vy)
    phi = mirror * math.atan2(vt, vr)
    return eps, beta, b, phi, speed, mirror, cb, sb


@nb.njit(cache=True)
def unfold_vector(fr, ft, cb, sb, speed, mirror):
    """Damper-frame vector ``speed * (fr e_r + mirror ft e_t)``, ``e_r = (cb, sb)`` (N for a force per
    unit speed)."""
    ft = mirror * ft
    return speed * (fr * cb - ft * sb), speed * (fr * sb + ft * cb)


@nb.njit(cache=True)
def fold_states(x, y, vx, vy, c1, gamma, theta0):
    """Vectorised :func:`fold_state`; returns six arrays ``eps, beta, b, phi, speed, mirror``."""
    n = x.size
    out = np.empty((6, n))
    for i in range(n):
        r = fold_state(x[i], y[i], vx[i], vy[i], c1, gamma, theta0)
        for k in range(6):
            out[k, i] = r[k]
    return out[0], out[1], out[2], out[3], out[4], out[5]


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
