"""Gear mesh: time-varying stiffness, static transmission error, backlash, DTE and mesh force.

Compiled helpers (numba) that read the packed parameter array of :mod:`gearpair.layout`:

- ``k_h(t) = k_m (1 + sum_j a_j cos(j w_m t) + b_j sin(j w_m t))`` (Fourier series in the mesh phase),
- ``e_n(t) = sum_j c_j cos(j w_m t) + d_j sin(j w_m t)`` (static transmission error, m),
- DTE ``delta_e = g . q`` along the line of action, ``lambda_n = delta_e - e_n(t)``,
- backlash ``f(lambda) = lambda - b_c`` (> b_c), ``0`` (|lambda| <= b_c), ``lambda + b_c`` (< -b_c),
- ``F_n = k_h(t) f(lambda_n) + xi_h dlambda_n/dt`` (source: the mesh damping acts also inside the
  backlash zone; we keep it so).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .layout import P_BC, P_G, P_KH, P_KM, P_NH, P_STE, P_WM, P_XIH


@njit(cache=True, inline="always")
def backlash(lam: float, b_c: float) -> float:
    """Backlash function f(lambda) (m) of the relative displacement lambda (m), half backlash b_c (m)."""
    if lam > b_c:
        return lam - b_c
    if lam < -b_c:
        return lam + b_c
    return 0.0


@njit(cache=True)
def backlash_slope(lam: float, b_c: float) -> float:
    """Derivative df/dlambda (-): 1 in contact, 0 inside the backlash (piecewise; f is continuous)."""
    return 1.0 if (lam > b_c or lam < -b_c) else 0.0


@njit(cache=True, inline="always")
def excitation_phase(c1: float, s1: float, p: np.ndarray) -> tuple[float, float, float]:
    """k_h (N/m), e_n (m), de_n/dt (m/s) from the cosine and sine of the mesh phase w_m t."""
    wm = p[P_WM]
    ck, sk = c1, s1
    kh = 1.0
    en = 0.0
    den = 0.0
    for j in range(int(p[P_NH])):
        kh += p[P_KH + 2 * j] * ck + p[P_KH + 2 * j + 1] * sk
        a = p[P_STE + 2 * j]
        b = p[P_STE + 2 * j + 1]
        en += a * ck + b * sk
        den += (j + 1) * wm * (b * ck - a * sk)
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
    return kh * p[P_KM], en, den


@njit(cache=True)
def excitation(t: float, p: np.ndarray) -> tuple[float, float, float]:
    """Mesh stiffness k_h (N/m), STE e_n (m) and its rate de_n/dt (m/s) at time t (s)."""
    ph = p[P_WM] * t
    return excitation_phase(math.cos(ph), math.sin(ph), p)


@njit(cache=True)
def mesh_state(t: float, y: np.ndarray, p: np.ndarray) -> tuple[float, float, float, float, float]:
    """Mesh quantities of state y (16,) at time t (s).

    Returns
    -------
    dte, lambda_n, dlambda_n, k_h, F_n
        DTE (m), relative displacement (m), its rate (m/s), mesh stiffness (N/m), mesh force (N).
    """
    kh, en, den = excitation(t, p)
    dte = 0.0
    ddte = 0.0
    for i in range(8):
        dte += p[P_G + i] * y[i]
        ddte += p[P_G + i] * y[8 + i]
    lam = dte - en
    dlam = ddte - den
    fn = kh * backlash(lam, p[P_BC]) + p[P_XIH] * dlam
    return dte, lam, dlam, kh, fn
