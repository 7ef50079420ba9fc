"""Floquet multipliers of periodic orbits: the monodromy of small systems, and the multiplier tests.

- :func:`rk4_monodromy`: fixed-step RK4 of ``dy/dt = rhs(t, y, p)`` together with the variational
  matrix ``dV/dt = jac(t, y, p) V`` (V(0) = I), the tangent stages taken at the state's own stages,
  so ``V`` is the exact derivative of the discrete RK4 map (the same scheme as
  :func:`gearcosim.analysis.measures.rk4_orbit` and ``largest_lyapunov``). For the small test systems
  (Duffing-type models); the coupled gear system has its own compiled loop
  (:func:`gearcosim.native.loops.tangent_flow`).
- the test functions of the continuation (docs/analysis.md, "Continuation"): each is continuous
  along a branch and changes sign where a multiplier crosses the unit circle in one way only:
  :func:`fold_test` (a real multiplier through +1), :func:`flip_test` (through -1),
  :func:`torus_test` (a complex pair through the unit circle, Neimark-Sacker).
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
from gearcosim.analysis.measures import rk4_tangent_step, rk4_tangent_step_jit

__all__ = [
    "crossing_multiplier",
    "flip_test",
    "fold_test",
    "n_unstable",
    "rk4_monodromy",
    "torus_pair",
    "torus_test",
]


def _monodromy_loop(step, rhs, jac, y0, t0, dt, n_steps, p):
    """RK4 of the state and of the variational matrix (``step``: :func:`rk4_tangent_step` or its
    compiled twin); returns (states every step, V)."""
    n = y0.size
    y = y0.copy()
    V = np.eye(n)
    out = np.empty((n_steps + 1, n))
    out[0] = y
    t = t0
    for k in range(n_steps):
        y, V = step(rhs, jac, t, y, V, dt, p)
        t = t + dt
        out[k + 1] = y
    return out, V


_monodromy_loop_jit = numba.njit(cache=False)(_monodromy_loop)


def rk4_monodromy(
    rhs: Callable,
    jac: Callable,
    y0: np.ndarray,
    t0: float,
    dt: float,
    n_steps: int,
    params: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """States and the derivative of the RK4 map over ``n_steps`` steps of ``dy/dt = rhs(t, y, p)``.

    Parameters
    ----------
    rhs, jac : callable
        ``rhs(t, y, p) -> (n,)`` and ``jac(t, y, p) -> (n, n)``; compiled loop when both are numba
        functions.
    y0 : array (n,)
        Initial state.
    t0, dt : float
        Start time and step (s).
    n_steps : int
        Number of steps.
    params : array, optional
        Passed as ``p``.

    Returns
    -------
    y : array (n_steps + 1, n)
        The state after every step, ``y0`` first.
    Phi : array (n, n)
        ``d y(n_steps) / d y0`` of the discrete map (the monodromy matrix when the span is a period).
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    p = np.zeros(0) if params is None else np.ascontiguousarray(params, dtype=float)
    jit = all(isinstance(f, numba.core.registry.CPUDispatcher) for f in (rhs, jac))
    loop, step = (_monodromy_loop_jit, rk4_tangent_step_jit) if jit else (_monodromy_loop, rk4_tangent_step)
    return loop(step, rhs, jac, y0, float(t0), float(dt), int(n_steps), p)


def n_unstable(multipliers: np.ndarray) -> int:
    """Number of multipliers outside the unit circle."""
    return int(np.sum(np.abs(np.asarray(multipliers)) > 1.0))


def _signed_min(values: np.ndarray, sign_of: np.ndarray) -> float:
    if values.size == 0:
        return 1.0
    sign = -1.0 if np.sum(sign_of < 0) % 2 else 1.0
    return float(sign * np.min(values))


def fold_test(multipliers: np.ndarray) -> float:
    """``sign(det(A - I)) min |mu - 1|``: changes sign when a real multiplier passes +1.

    Continuous in the multipliers (the sign of the product of ``mu - 1`` only changes where one factor
    vanishes); complex pairs contribute ``|mu - 1|^2 > 0`` to the product and never change its sign.
    """
    mu = np.asarray(multipliers, dtype=complex)
    real = mu[mu.imag == 0].real
    return _signed_min(np.abs(mu - 1.0), real - 1.0)


def flip_test(multipliers: np.ndarray) -> float:
    """``sign(det(A + I)) min |mu + 1|``: changes sign when a real multiplier passes -1 (period-doubling)."""
    mu = np.asarray(multipliers, dtype=complex)
    real = mu[mu.imag == 0].real
    return _signed_min(np.abs(mu + 1.0), real + 1.0)


def torus_test(multipliers: np.ndarray) -> float:
    """``sign(prod_{i<j} (mu_i mu_j - 1)) min_{i<j} |mu_i mu_j - 1|``: changes sign when a complex pair
    passes the unit circle (Neimark-Sacker: ``mu mu* = |mu|^2`` through 1).

    The product over all pairs (the bialternate product's determinant) is real and continuous in the
    multipliers: two real multipliers that collide and turn into a complex pair leave it unchanged
    (counting complex pairs would not). It also vanishes at a neutral saddle (two real multipliers with
    ``mu_i mu_j = 1``), which the continuation drops after refinement (the crossing pair is not complex).
    """
    mu = np.asarray(multipliers, dtype=complex)
    n = mu.size
    if n < 2:
        return 1.0
    i, j = np.triu_indices(n, 1)
    prod = mu[i] * mu[j] - 1.0
    real = mu[mu.imag == 0].real
    ri, rj = np.triu_indices(real.size, 1)
    pairs = mu[mu.imag > 0]
    negative = int(np.sum(real[ri] * real[rj] < 1.0)) + int(np.sum(np.abs(pairs) < 1.0))
    return float((-1.0 if negative % 2 else 1.0) * np.min(np.abs(prod)))


def torus_pair(multipliers: np.ndarray) -> tuple[complex, complex]:
    """The pair of multipliers whose product is nearest to 1 (at a Neimark-Sacker point: ``mu, mu*``)."""
    mu = np.asarray(multipliers, dtype=complex)
    i, j = np.triu_indices(mu.size, 1)
    k = int(np.argmin(np.abs(mu[i] * mu[j] - 1.0)))
    return complex(mu[i[k]]), complex(mu[j[k]])


def crossing_multiplier(multipliers: np.ndarray, kind: str) -> complex:
    """The multiplier that crosses at a bifurcation of ``kind`` (``fold``, ``period-doubling``,
    ``neimark-sacker``): the one nearest to +1, to -1, or the complex one (Im > 0) nearest the unit
    circle."""
    mu = np.asarray(multipliers, dtype=complex)
    if kind == "neimark-sacker":
        pairs = mu[mu.imag > 0]
        if pairs.size:
            return complex(pairs[np.argmin(np.abs(np.abs(pairs) - 1.0))])
        return complex(mu[np.argmin(np.abs(np.abs(mu) - 1.0))])
    target = -1.0 if kind == "period-doubling" else 1.0
    return complex(mu[np.argmin(np.abs(mu - target))])
