"""Compiled (numba) equations of the series support: each journal its own lateral DOF pair.

With ``support = "series"`` (docs/gearpair.md, "Support topology") the damper sits where an engine
has it: body centre -> rolling bearing (stiffness ``k_b``, damping ``c_b``: the body's support entries
``k_px, k_py`` / ``k_gx, k_gy`` and their ``zeta_support`` damping) -> journal (the bearing's outer race,
mass ``m_j``) -> centring spring ``k_c`` (squirrel cage) in parallel with the damper -> housing.
For each lateral journal coordinate ``xj`` joined to body coordinate ``x``:

    m   x''  = (the 8-DOF equation of :mod:`gearpair.dynamics`, support force -k_b x - c_b x')
               + k_b xj + c_b xj'                                   (so the bearing force is
                                                                     -k_b (x - xj) - c_b (x' - xj'))
    m_j xj'' = k_b (x - xj) + c_b (x' - xj') - k_c xj + F_J + F_damper(xj, yj, xj', yj')

``F_J`` is the journal's weight, plus the static-load offset when ``static_offset`` is on (the
centring spring mounted offset so that the journal's static position is the damper centre; its value
is set by :class:`gearpair.GearPair`). The axial and rotational coordinates are unchanged.

State (24,): ``[q (8), q' (8), xj_p, yj_p, xj_g, yj_g, xj_p', yj_p', xj_g', yj_g']``: the first 16
entries mean what they mean in the parallel topology (the bodies), so every index into them (the
Poincaré coordinates, the observable, the rigid rotation) is the same in both. The damper forces
``F = [Fpx, Fpy, Fgx, Fgy]`` act on the journals.

The parallel kernels are not touched by this module (the parallel topology stays bit for bit).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .dynamics import forcing, jac, jvp_forced, rhs_forced
from .layout import (
    JOURNAL_INDEX,
    N_PARALLEL,
    N_SERIES,
    P_C,
    P_FJ,
    P_K,
    P_KC,
    P_M,
    P_MJINV,
    SERIES_Q,
    SERIES_QDOT,
)

__all__ = ["N_SERIES", "SERIES_GEAR", "SERIES_PINION", "jac_series", "rhs_series", "step_interpolated_series"]

#: Indices of each journal's (x, y, vx, vy) in the series state (pinion, gear): the state layout of
#: :mod:`gearpair.layout`.
SERIES_PINION = JOURNAL_INDEX["series"]["p"]
SERIES_GEAR = JOURNAL_INDEX["series"]["g"]


@njit(cache=True, inline="always")
def rhs_series_forced(
    y: np.ndarray,
    fpx: float,
    fpy: float,
    fgx: float,
    fgy: float,
    p: np.ndarray,
    kh: float,
    en: float,
    den: float,
    cp: float,
    sp: float,
    cg: float,
    sg: float,
    out: np.ndarray,
) -> None:
    """dy/dt into out (24,) given the damper forces on the journals (N) and the terms of ``forcing``."""
    b0 = p[P_K + 0] * y[SERIES_Q] + p[P_C + 0] * y[SERIES_QDOT]
    b1 = p[P_K + 1] * y[SERIES_Q + 1] + p[P_C + 1] * y[SERIES_QDOT + 1]
    b2 = p[P_K + 4] * y[SERIES_Q + 2] + p[P_C + 4] * y[SERIES_QDOT + 2]
    b3 = p[P_K + 5] * y[SERIES_Q + 3] + p[P_C + 5] * y[SERIES_QDOT + 3]
    rhs_forced(y, b0, b1, b2, b3, p, kh, en, den, cp, sp, cg, sg, out)
    fj0, fj1, fj2, fj3 = fpx, fpy, fgx, fgy
    for j in range(4):
        d = j if j < 2 else j + 2  # body coordinate of journal coordinate j (JOURNAL_BODY_DOF)
        fd = fj0 if j == 0 else (fj1 if j == 1 else (fj2 if j == 2 else fj3))
        xj, vj = y[SERIES_Q + j], y[SERIES_QDOT + j]
        fb = p[P_K + d] * (y[d] - xj) + p[P_C + d] * (y[8 + d] - vj)
        out[SERIES_Q + j] = vj
        out[SERIES_QDOT + j] = (fb - p[P_KC + j] * xj + p[P_FJ + j] + fd) * p[P_MJINV + j]


@njit(cache=True, inline="always")
def jvp_series_forced(
    y: np.ndarray,
    v: np.ndarray,
    dfpx: float,
    dfpy: float,
    dfgx: float,
    dfgy: float,
    p: np.ndarray,
    kh: float,
    en: float,
    out: np.ndarray,
) -> None:
    """Tangent ``J(y) v + M^-1 dF`` into out (24,) of :func:`rhs_series_forced` (``dF``: the damper
    force increments along ``v``, N; ``kh``, ``en`` as in ``gearpair.dynamics.jvp_forced``)."""
    b0 = p[P_K + 0] * v[SERIES_Q] + p[P_C + 0] * v[SERIES_QDOT]
    b1 = p[P_K + 1] * v[SERIES_Q + 1] + p[P_C + 1] * v[SERIES_QDOT + 1]
    b2 = p[P_K + 4] * v[SERIES_Q + 2] + p[P_C + 4] * v[SERIES_QDOT + 2]
    b3 = p[P_K + 5] * v[SERIES_Q + 3] + p[P_C + 5] * v[SERIES_QDOT + 3]
    jvp_forced(y, v, b0, b1, b2, b3, p, kh, en, out)
    for j in range(4):
        d = j if j < 2 else j + 2
        fd = dfpx if j == 0 else (dfpy if j == 1 else (dfgx if j == 2 else dfgy))
        xj, vj = v[SERIES_Q + j], v[SERIES_QDOT + j]
        fb = p[P_K + d] * (v[d] - xj) + p[P_C + d] * (v[8 + d] - vj)
        out[SERIES_Q + j] = vj
        out[SERIES_QDOT + j] = (fb - p[P_KC + j] * xj + fd) * p[P_MJINV + j]


@njit(cache=True)
def rhs_series(t: float, y: np.ndarray, F: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Right-hand side dy/dt (24,) of the series topology at time t (s), damper forces F (4,) (N)."""
    out = np.empty(N_SERIES)
    kh, en, den, cp, sp, cg, sg = forcing(t, p)
    rhs_series_forced(y, F[0], F[1], F[2], F[3], p, kh, en, den, cp, sp, cg, sg, out)
    return out


@njit(cache=True)
def jac_series(t: float, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Analytic Jacobian d(dy/dt)/dy (24, 24) of the series topology, damper forces held fixed."""
    J = np.zeros((N_SERIES, N_SERIES))
    J[:N_PARALLEL, :N_PARALLEL] = jac(t, y, p)
    for j in range(4):
        d = j if j < 2 else j + 2
        kb, cb = p[P_K + d], p[P_C + d]
        mi = 1.0 / p[P_M + d]
        mj = p[P_MJINV + j]
        J[8 + d, SERIES_Q + j] = kb * mi
        J[8 + d, SERIES_QDOT + j] = cb * mi
        J[SERIES_Q + j, SERIES_QDOT + j] = 1.0
        J[SERIES_QDOT + j, d] = kb * mj
        J[SERIES_QDOT + j, 8 + d] = cb * mj
        J[SERIES_QDOT + j, SERIES_Q + j] = -(kb + p[P_KC + j]) * mj
        J[SERIES_QDOT + j, SERIES_QDOT + j] = -cb * mj
    return J


@njit(cache=True)
def step_interpolated_series(
    t: float, y: np.ndarray, dt: float, n_sub: int, F0: np.ndarray, F1: np.ndarray, p: np.ndarray
) -> np.ndarray:
    """Co-simulation step of the series topology: n_sub RK4 sub-steps over [t, t + dt] (s), the
    damper force linear from F0 (at t) to F1 (at t + dt) at every stage time (as
    ``gearpair.dynamics.step_interpolated``; the phases are evaluated exactly at each stage)."""
    h = dt / n_sub
    cur = y.copy()
    n = N_SERIES
    k1, k2, k3, k4, yt = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    F = np.empty(4)
    for k in range(n_sub):
        ts = t + k * h
        for stage in range(4):
            c = 0.0 if stage == 0 else (0.5 if stage < 3 else 1.0)
            w = (k + c) / n_sub
            for i in range(4):
                F[i] = F0[i] + (F1[i] - F0[i]) * w
            kh, en, den, cp, sp, cg, sg = forcing(ts + c * h, p)
            if stage == 0:
                rhs_series_forced(cur, F[0], F[1], F[2], F[3], p, kh, en, den, cp, sp, cg, sg, k1)
                for i in range(N_SERIES):
                    yt[i] = cur[i] + 0.5 * h * k1[i]
            elif stage == 1:
                rhs_series_forced(yt, F[0], F[1], F[2], F[3], p, kh, en, den, cp, sp, cg, sg, k2)
                for i in range(N_SERIES):
                    yt[i] = cur[i] + 0.5 * h * k2[i]
            elif stage == 2:
                rhs_series_forced(yt, F[0], F[1], F[2], F[3], p, kh, en, den, cp, sp, cg, sg, k3)
                for i in range(N_SERIES):
                    yt[i] = cur[i] + h * k3[i]
            else:
                rhs_series_forced(yt, F[0], F[1], F[2], F[3], p, kh, en, den, cp, sp, cg, sg, k4)
        for i in range(N_SERIES):
            cur[i] = cur[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return cur
