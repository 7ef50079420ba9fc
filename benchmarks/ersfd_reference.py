"""Straightforward reference ERSFD / FLSFD solver for the benchmark (and the solver-equality test).

Per cavity: the 5-point central-difference matrix of the normalised Reynolds equation is assembled in
Python loops and solved with ``scipy.sparse.linalg.spsolve``; the cavitation rule and trapezoid
integration follow. It shares the geometry (film thickness and squeeze velocity) with :mod:`ersfd`,
so that the comparison is of the solver alone. Not used by the package.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve


def assemble_cavity(h_node, h_mid, g, dtheta, lam, n_z, c, periodic=False):
    """5-point matrix ``A`` (CSC) and right-hand side of one cavity, unknowns ordered ``(i, j)``.

    ``h_node`` (n_i,), ``h_mid`` (n_i + 1,) or, periodic, (n_i,), ``g`` (n_i,), all SI.
    """
    n_i = len(h_node)
    m = n_z - 1
    dz2 = (1.0 / n_z) ** 2
    dt2 = dtheta**2
    rows, cols, vals = [], [], []
    rhs = np.zeros(n_i * m)

    def idx(i, j):
        return i * m + j

    for i in range(n_i):
        hn = (h_node[i] / c) ** 3
        if periodic:
            hl, hr = (h_mid[i - 1] / c) ** 3, (h_mid[i] / c) ** 3
        else:
            hl, hr = (h_mid[i] / c) ** 3, (h_mid[i + 1] / c) ** 3
        for j in range(m):
            k = idx(i, j)
            diag = -(hl + hr) / dt2 - 2.0 * lam * hn / dz2
            rows.append(k)
            cols.append(k)
            vals.append(diag)
            for ii, coef in ((i - 1, hl / dt2), (i + 1, hr / dt2)):
                if periodic:
                    ii %= n_i
                if 0 <= ii < n_i:
                    rows.append(k)
                    cols.append(idx(ii, j))
                    vals.append(coef)
            for jj in (j - 1, j + 1):
                if 0 <= jj < m:
                    rows.append(k)
                    cols.append(idx(i, jj))
                    vals.append(lam * hn / dz2)
            rhs[k] = g[i]
    A = sp.csc_matrix((vals, (rows, cols)), shape=(n_i * m, n_i * m))
    return A, rhs


def solve_cavity(h_node, h_mid, g, dtheta, lam, n_z, c, periodic=False):
    """Normalised pressure on the interior nodes of one cavity, shape ``(n_i, n_z - 1)``."""
    A, rhs = assemble_cavity(h_node, h_mid, g, dtheta, lam, n_z, c, periodic)
    return spsolve(A, rhs).reshape(len(h_node), n_z - 1)


def film_force(layout, h_node, h_mid, g, R, c, L, mu, *, n_z, film):
    """Force (N) and maximum pressure (Pa) of one film, cavity by cavity: thickness ``h_node``,
    ``h_mid`` (m) and squeeze velocity ``g`` (m/s) on ``layout``; radius ``R``, clearance ``c``, length
    ``L`` (m), viscosity ``mu`` (Pa s); ``n_z`` axial intervals; cavitation rule ``film``."""
    lam = (R / L) ** 2
    fx = fy = 0.0
    pmax = 0.0
    scale = 12.0 * mu * R**2 / c**3
    for k in range(layout.theta_node.shape[0]):
        if layout.periodic:
            P = solve_cavity(h_node[k], h_mid[k], g[k], layout.dtheta, lam, n_z, c, periodic=True)
            th = layout.theta_node[k]
        else:
            P = solve_cavity(h_node[k, 1:-1], h_mid[k], g[k, 1:-1], layout.dtheta, lam, n_z, c)
            th = layout.theta_node[k, 1:-1]
        if film == "pi":
            P = np.maximum(P, 0.0)
        pmax = max(pmax, scale * P.max())
        zint = P.sum(axis=1) / n_z
        fx += -scale * R * L * layout.dtheta * float(np.sum(zint * np.cos(th)))
        fy += -scale * R * L * layout.dtheta * float(np.sum(zint * np.sin(th)))
    return fx, fy, pmax


def ersfd_reference(model, x, y, vx, vy):
    """Inner and outer film forces and pressure maxima of an :class:`ersfd.ERSFD` state."""
    p = model.params
    fs = model.geometry.films(x, y, vx, vy)
    li, lo = model.inner_layout, model.outer_layout
    h1, g1, h1m, h2, g2, h2m = fs.h1, fs.g1, fs.h1m, fs.h2, fs.g2, fs.h2m
    n_z = model.grid.n_z
    fi = film_force(li, h1, h1m, g1, p.Rj, p.c1, p.L, p.mu, n_z=n_z, film=model.film)
    fo = film_force(lo, h2, h2m, g2, p.R, p.c2, p.L, p.mu, n_z=n_z, film=model.film)
    return {
        "Fx": fi[0],
        "Fy": fi[1],
        "p_max_inner": fi[2],
        "Fx_outer": fo[0],
        "Fy_outer": fo[1],
        "p_max_outer": fo[2],
    }


def flsfd_reference(model, x, y, vx, vy):
    """Film force and pressure maximum of an :class:`ersfd.FLSFD` (``approximation="finite"``)."""
    p = model.params
    lay = model.layout
    h = p.c - x * np.cos(lay.theta_node) - y * np.sin(lay.theta_node)
    hm = p.c - x * np.cos(lay.theta_mid) - y * np.sin(lay.theta_mid)
    g = -vx * np.cos(lay.theta_node) - vy * np.sin(lay.theta_node)
    f = film_force(lay, h, hm, g, p.Rj, p.c, p.L, p.mu, n_z=model.grid.n_z, film=model.film)
    return {"Fx": f[0], "Fy": f[1], "p_max_inner": f[2]}


__all__ = ["assemble_cavity", "ersfd_reference", "film_force", "flsfd_reference", "solve_cavity"]
