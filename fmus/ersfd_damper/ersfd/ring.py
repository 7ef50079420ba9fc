"""Elastic ring: circular-arc deflection between bosses, its delta-derivative, curved-beam stiffness.

The ring segment around inner boss ``k`` (angle ``alpha`` from the boss, ``|alpha| <= gamma``) is
pushed outward by ``delta >= 0`` at the boss and held at the two neighbouring outer bosses. The source
assumes it deforms into another circular arc through these three points:

    r(alpha) = b cos(alpha) + sqrt((R + delta - b)^2 - (b sin alpha)^2) - R,
    b = (2 R delta + delta^2) / (2 (R + delta - R cos gamma)),

so that ``r(0) = delta`` and ``r(+-gamma) = 0``. We evaluate the algebraically identical form

    r(alpha) = 2 b R (cos alpha - cos gamma) / (sqrt(Q) + R - b cos alpha),
    Q = (R + delta - b)^2 - (b sin alpha)^2,

which has no cancellation for ``delta << R`` and is exactly zero at the outer bosses. The ring
velocity is ``dr/dt = dr/ddelta * ddelta/dt`` (chain rule; the exact limit of the source's forward
difference, with no hidden memory).
"""

from __future__ import annotations

import numpy as np

__all__ = ["arc_b", "ring_deflection", "ring_deflection_and_rate", "ring_deflection_ddelta"]


def arc_b(delta: np.ndarray, R: float, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Offset ``b`` of the deformed arc's centre and ``db/ddelta``.

    Parameters
    ----------
    delta : array_like
        Boss displacement, m (>= 0).
    R : float
        Ring outer radius, m.
    gamma : float
        Half boss pitch, rad.

    Returns
    -------
    b, db : ndarray
        m and dimensionless.
    """
    delta = np.asarray(delta, dtype=float)
    num = delta * (2.0 * R + delta)
    den = 2.0 * (R + delta - R * np.cos(gamma))
    b = num / den
    db = (2.0 * R + 2.0 * delta) / den - 2.0 * num / den**2
    return b, db


def ring_deflection(alpha: np.ndarray, delta: np.ndarray, R: float, gamma: float) -> np.ndarray:
    """Radial (outward) deflection ``r(alpha)`` of the ring, m.

    Parameters
    ----------
    alpha : array_like
        Angle from the inner boss, rad, ``|alpha| <= gamma``.
    delta : array_like
        Boss displacement, m (>= 0), broadcast against ``alpha``.
    R : float
        Ring outer radius, m.
    gamma : float
        Half boss pitch, rad.
    """
    alpha = np.asarray(alpha, dtype=float)
    b, _ = arc_b(delta, R, gamma)
    ca, sa = np.cos(alpha), np.sin(alpha)
    q = (R + delta - b) ** 2 - (b * sa) ** 2
    return 2.0 * b * R * (ca - np.cos(gamma)) / (np.sqrt(q) + R - b * ca)


def ring_deflection_ddelta(alpha: np.ndarray, delta: np.ndarray, R: float, gamma: float) -> np.ndarray:
    """Sensitivity ``dr/ddelta`` of the ring deflection to the boss displacement (dimensionless).

    At ``delta = 0`` it equals ``(cos alpha - cos gamma) / (1 - cos gamma)``.
    """
    alpha = np.asarray(alpha, dtype=float)
    b, db = arc_b(delta, R, gamma)
    ca, sa = np.cos(alpha), np.sin(alpha)
    cg = np.cos(gamma)
    q = (R + delta - b) ** 2 - (b * sa) ** 2
    sq = np.sqrt(q)
    num = 2.0 * b * R * (ca - cg)
    dnum = 2.0 * db * R * (ca - cg)
    den = sq + R - b * ca
    dq = 2.0 * (R + delta - b) * (1.0 - db) - 2.0 * b * db * sa**2
    dden = dq / (2.0 * sq) - db * ca
    return (dnum * den - num * dden) / den**2


def ring_deflection_and_rate(alpha: np.ndarray, delta: np.ndarray, ddelta: np.ndarray, R: float,
                             gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Deflection ``r`` (m) and velocity ``dr/dt = dr/ddelta * ddelta/dt`` (m/s) in one pass.

    Same expressions as :func:`ring_deflection` and :func:`ring_deflection_ddelta`, sharing the
    intermediate terms (the hot path of a film evaluation).
    """
    b, db = arc_b(delta, R, gamma)
    ca = np.cos(alpha)
    sa2 = 1.0 - ca * ca
    dcg = ca - np.cos(gamma)
    rdb = R + delta - b
    sq = np.sqrt(rdb * rdb - b * b * sa2)
    num = 2.0 * b * R * dcg
    den = sq + R - b * ca
    dq = 2.0 * rdb * (1.0 - db) - 2.0 * b * db * sa2
    dden = 0.5 * dq / sq - db * ca
    r = num / den
    dr = (2.0 * db * R * dcg - r * dden) / den
    return r, dr * ddelta
