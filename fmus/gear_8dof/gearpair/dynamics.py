"""Compiled (numba) equations of motion of the 8-DOF pair, its Jacobian and fixed-step RK4.

Equations (source, each body in its own frame, see :mod:`gearpair.geometry`):

    m_p x_p'' + c_px x_p' + k_px x_p = F_px - n_px F_n + m_p e_p w_p^2 cos(w_p t)
    m_p y_p'' + c_py y_p' + k_py y_p = F_py - n_py F_n + m_p g + m_p e_p w_p^2 sin(w_p t)
    m_p z_p'' + c_pz z_p' + k_pz z_p =      - n_pz F_n
    I_p theta_p''                    = T_p  - lambda_p F_n
    (gear likewise, with -m_g g, T_g = T_p lambda_g / lambda_p and the unbalance turning with the gear's
    spin, which is negative about +z_g: m_g e_g w_g^2 (cos(w_g t), -sin(w_g t)))

State ``y = [q, q']`` (16,), damper forces ``F = [Fpx, Fpy, Fgx, Fgy]`` (N, body frames).
All kernels are ``@njit(cache=True)``; ``p`` is the packed array of :func:`gearpair.layout.pack`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import P_BC, P_C, P_F0, P_G, P_K, P_M, P_SG, P_UG, P_UP, P_WG, P_WP, P_XIH
from .mesh import backlash_slope, excitation, mesh_state

#: Coordinate index of each entry of the external force vector F = [Fpx, Fpy, Fgx, Fgy].
FORCE_DOF = (0, 1, 4, 5)


@njit(cache=True)
def rhs_into(t: float, y: np.ndarray, F: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """Write dy/dt of state y (16,) at time t (s) under damper forces F (4,) into out (16,)."""
    fn = mesh_state(t, y, p)[4]
    for i in range(8):
        out[i] = y[8 + i]
        out[8 + i] = p[P_F0 + i] - p[P_K + i] * y[i] - p[P_C + i] * y[8 + i] - p[P_G + i] * fn
    wp = p[P_WP] * t
    wg = p[P_WG] * t
    out[8] += F[0] + p[P_UP] * math.cos(wp)
    out[9] += F[1] + p[P_UP] * math.sin(wp)
    out[12] += F[2] + p[P_UG] * math.cos(wg)
    out[13] += F[3] + p[P_SG] * p[P_UG] * math.sin(wg)
    for i in range(8):
        out[8 + i] /= p[P_M + i]


@njit(cache=True)
def rhs(t: float, y: np.ndarray, F: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Right-hand side dy/dt (16,) of the SI equations of motion.

    Parameters
    ----------
    t : float
        Time (s).
    y : ndarray (16,)
        State ``[q, q']`` (m, rad, m/s, rad/s).
    F : ndarray (4,)
        Damper forces ``[Fpx, Fpy, Fgx, Fgy]`` on the journals (N, body frames).
    p : ndarray
        Packed parameters (:func:`gearpair.layout.pack`).
    """
    out = np.empty(16)
    rhs_into(t, y, F, p, out)
    return out


@njit(cache=True)
def jac(t: float, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Analytic Jacobian d(dy/dt)/dy (16, 16) at (t, y), external forces held fixed.

    Piecewise: the backlash slope is 1 in contact and 0 inside the backlash (f is continuous, so the
    piecewise Jacobian is the right variational equation almost everywhere).
    """
    kh = excitation(t, p)[0]
    lam = mesh_state(t, y, p)[1]
    kf = kh * backlash_slope(lam, p[P_BC])
    J = np.zeros((16, 16))
    for i in range(8):
        J[i, 8 + i] = 1.0
        gi = p[P_G + i] / p[P_M + i]
        for j in range(8):
            J[8 + i, j] = -gi * kf * p[P_G + j]
            J[8 + i, 8 + j] = -gi * p[P_XIH] * p[P_G + j]
        J[8 + i, i] -= p[P_K + i] / p[P_M + i]
        J[8 + i, 8 + i] -= p[P_C + i] / p[P_M + i]
    return J


@njit(cache=True)
def _rk4_sub(t: float, y: np.ndarray, h: float, t_ref: float, dt: float,
             F0: np.ndarray, F1: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """One RK4 step of size h from (t, y) into out; F linear between F0 at t_ref and F1 at t_ref + dt."""
    k1 = np.empty(16)
    k2 = np.empty(16)
    k3 = np.empty(16)
    k4 = np.empty(16)
    yt = np.empty(16)
    F = np.empty(4)
    for stage in range(4):
        ts = t if stage == 0 else (t + 0.5 * h if stage < 3 else t + h)
        w = (ts - t_ref) / dt if dt != 0.0 else 0.0
        for j in range(4):
            F[j] = F0[j] + (F1[j] - F0[j]) * w
        if stage == 0:
            rhs_into(ts, y, F, p, k1)
            for i in range(16):
                yt[i] = y[i] + 0.5 * h * k1[i]
        elif stage == 1:
            rhs_into(ts, yt, F, p, k2)
            for i in range(16):
                yt[i] = y[i] + 0.5 * h * k2[i]
        elif stage == 2:
            rhs_into(ts, yt, F, p, k3)
            for i in range(16):
                yt[i] = y[i] + h * k3[i]
        else:
            rhs_into(ts, yt, F, p, k4)
    for i in range(16):
        out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def rk4_step(t: float, y: np.ndarray, dt: float, F: np.ndarray, p: np.ndarray) -> np.ndarray:
    """One classical RK4 step of size dt (s) from (t, y) with constant damper forces F (4,); returns y."""
    out = np.empty(16)
    _rk4_sub(t, y, dt, t, dt, F, F, p, out)
    return out


@njit(cache=True)
def step_interpolated(t: float, y: np.ndarray, dt: float, n_sub: int, F0: np.ndarray, F1: np.ndarray,
                      p: np.ndarray) -> np.ndarray:
    """Co-simulation step: n_sub RK4 sub-steps over [t, t + dt] (s) with F linear from F0 to F1.

    The force is evaluated at every stage time ``s`` as ``F0 + (F1 - F0) (s - t) / dt`` (second-order
    coupling of DESIGN.md 6). Returns the state at t + dt.
    """
    h = dt / n_sub
    cur = y.copy()
    nxt = np.empty(16)
    for k in range(n_sub):
        _rk4_sub(t + k * h, cur, h, t, dt, F0, F1, p, nxt)
        cur[:] = nxt
    return cur


@njit(cache=True)
def simulate(t0: float, y0: np.ndarray, dt: float, n_steps: int, F: np.ndarray, p: np.ndarray,
             record_every: int) -> tuple[np.ndarray, np.ndarray]:
    """Compiled RK4 loop with constant damper forces F (4,) (zero for the free gear pair).

    Returns the recorded times (s) and states (every ``record_every`` steps, first and last included
    when n_steps is a multiple of record_every).
    """
    n_rec = n_steps // record_every + 1
    ts = np.empty(n_rec)
    ys = np.empty((n_rec, 16))
    cur = y0.copy()
    nxt = np.empty(16)
    ts[0] = t0
    ys[0] = cur
    r = 1
    for k in range(n_steps):
        t = t0 + k * dt
        _rk4_sub(t, cur, dt, t, dt, F, F, p, nxt)
        cur[:] = nxt
        if (k + 1) % record_every == 0 and r < n_rec:
            ts[r] = t0 + (k + 1) * dt
            ys[r] = cur
            r += 1
    return ts[:r], ys[:r]
