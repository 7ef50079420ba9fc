"""The film-ring balance: linear film responses to surface velocities (compiled), and the ring's rate
from the balance of the films, the contacts and its stiffness (one small linear solve).

For a given film geometry the normalised Reynolds pressure is linear in the squeeze velocity ``g``
(:mod:`ersfd.reynolds`): ``P = A(h)^-1 g``. With ``g = g_0 + sum_j ddot_j psi_j`` (``g_0`` the journal's
part, ``psi_j`` the ring's shape functions at the grid) the unclipped pressure is ``P_0 + sum_j ddot_j
P_j`` and the generalised film force on ring coordinate ``i`` is ``Q_i = s sum_nodes psi_i int_z
rule(P) dz`` (``s`` the film's force scale with its sign: + for a pressure that pushes the ring outward),
``rule`` the identity (the 2pi film, full everywhere). The balance ``Q_inner(ddot) + Q_outer(ddot) = b``
(``b = K d - Q_contact``) is linear in ``ddot``: ``D ddot = b - Q_0`` with the films' damping matrix on
the ring ``D = dQ/dddot`` (N s/m), never singular (every ring motion squeezes both films).

Why not the pi film: with its clipped pressure the balance is piecewise linear and, measured, not
monotone: at some states no rate balances the ring (the residual's least value over the rates stays
at ~1e-3 N with a fixed active set), so the ring's rate is not a function of the state. The cavitated
problem that is well posed with a moving ring is Reynolds' complementarity problem (pressure >= 0,
flow balance where it is > 0) solved together with the ring, a convex problem in the pressure with the
ring's rate as a multiplier; that is not built here, and :class:`ersfd.elastic_ring.ElasticERSFD`
refuses the pi film with this reason.
"""

from __future__ import annotations

import numba
import numpy as np

from .reynolds import film_operator, modes_to_field, solve_modes

__all__ = ["film_response_fields", "ring_rate"]


@numba.njit(cache=True)
def film_response_fields(h_node, h_mid, G, c, inv_dth2, lam_k, src, phi, periodic):  # pragma: no cover
    """Unclipped normalised pressure fields of squeeze-velocity patterns ``G`` (n_rhs, N) at the
    interior nodes of a film of thickness ``h_node`` (n_cav, n_i) / ``h_mid`` (m).

    Returns ``(n_rhs, N, n_z_nodes)`` fields, ``N = n_cav n_i``."""
    n_cav, n_i = h_node.shape
    n = n_cav * n_i
    inv_c = 1.0 / c
    h3m = np.empty(h_mid.shape)
    for a in range(h_mid.shape[0]):
        for b in range(h_mid.shape[1]):
            t = h_mid[a, b] * inv_c
            h3m[a, b] = t * t * t
    lo, up, dg0 = film_operator(h3m, inv_dth2, periodic)
    h3 = np.empty(n)
    for a in range(n_cav):
        for b in range(n_i):
            t = h_node[a, b] * inv_c
            h3[a * n_i + b] = t * t * t
    m = src.shape[0]
    nb = G.shape[0]
    out = np.empty((nb, n, phi.shape[1]))
    rhs = np.empty((m, n))
    for r in range(nb):
        for k in range(m):
            for i in range(n):
                rhs[k, i] = src[k] * G[r, i]
        x = solve_modes(lo, up, dg0, h3, lam_k, rhs, periodic)
        out[r] = modes_to_field(x, phi)
    return out


def ring_rate(
    P1_0: np.ndarray,
    P1b: np.ndarray,
    P2b: np.ndarray,
    psi1: np.ndarray,
    psi2: np.ndarray,
    wz1: np.ndarray,
    wz2: np.ndarray,
    s1: float,
    s2: float,
    b: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ring rate ``ddot`` (m/s) with ``Q_1(ddot) + Q_2(ddot) = b`` for full (2pi) films.

    Parameters
    ----------
    P1_0 : ndarray (N1, nz1)
        The inner film's normalised pressure of the journal's squeeze alone.
    P1b, P2b : ndarray (n_d, N, nz)
        Fields of unit ring-coordinate rates (inner, outer film).
    psi1, psi2 : ndarray (N, n_d)
        Ring shape functions at the films' interior nodes.
    wz1, wz2 : ndarray (nz,)
        Axial weights.
    s1, s2 : float
        Signed force scales (N per unit normalised pressure integral; + pushes the ring outward).
    b : ndarray (n_d,)
        ``K d - Q_contact``, N.

    Returns
    -------
    ddot, P1, P2, D
        The rate (m/s), the inner and outer normalised fields at that rate, and ``D = dQ/dddot`` (N s/m).
    """
    Z1b = P1b @ wz1  # (n_d, N1): z-integrated unit responses
    Z2b = P2b @ wz2
    D = s1 * (psi1.T @ Z1b.T) + s2 * (psi2.T @ Z2b.T)
    q0 = s1 * (psi1.T @ (P1_0 @ wz1))
    u = np.linalg.solve(D, b - q0)
    P1 = P1_0 + np.tensordot(u, P1b, axes=1)
    P2 = np.tensordot(u, P2b, axes=1)
    return u, P1, P2, D
