"""The film-ring balance: linear film responses to surface velocities (compiled), and the ring's rate
from the balance of the films, the contacts and its stiffness (one small linear solve).

For a given film geometry the normalised Reynolds pressure is linear in the squeeze velocity ``g``
(:mod:`ersfd.reynolds`): ``P = A(h)^-1 g``. With ``g = g_0 + sum_j ddot_j psi_j`` (``g_0`` the journal's
part, ``psi_j`` the ring's shape functions at the grid) the unclipped pressure is ``P_0 + sum_j ddot_j
P_j`` and the generalised film force on ring coordinate ``i`` is ``Q_i = s sum_nodes psi_i int_z
rule(P) dz`` (``s`` the film's force scale with its sign: + for a pressure that pushes the ring outward),
``rule`` the identity (the 2pi film, full everywhere). The balance ``Q_inner(ddot) + Q_outer(ddot) = b``
(``b = K d - Q_contact``) is linear in ``ddot``: ``D ddot = b - Q_0`` with the films' damping matrix on
the ring ``D = dQ/dddot`` (N s/m), never singular (every ring motion squeezes both films); with the
ring's mass the same ``Q_0 + D ddot`` enters its equation of motion.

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

from .reynolds import film_operator

__all__ = ["film_matrices", "film_response_modes", "modal_solutions"]


@numba.njit(cache=True)
def film_response_modes(h_node, h_mid, G, c, inv_dth2, lam_k, src):  # pragma: no cover
    """Axial-mode coefficients of the unclipped normalised pressure of squeeze-velocity patterns
    ``G`` (n_rhs, N) in a film of thickness ``h_node`` (n_cav, n_i) / ``h_mid`` (m): ``(n_rhs, M, N)``,
    ``N = n_cav n_i``, ``M`` the axial modes (the field is ``modes_to_field(X[r], phi)``, its axial
    integral ``wint @ X[r]``). The film operator is built once for all patterns."""
    n_cav, n_i = h_node.shape
    n = n_cav * n_i
    inv_c = 1.0 / c
    h3m = np.empty(h_mid.shape)
    for a in range(h_mid.shape[0]):
        for b in range(h_mid.shape[1]):
            t = h_mid[a, b] * inv_c
            h3m[a, b] = t * t * t
    lo, up, dg0 = film_operator(h3m, inv_dth2, False)
    h3 = np.empty(n)
    for a in range(n_cav):
        for b in range(n_i):
            t = h_node[a, b] * inv_c
            h3[a * n_i + b] = t * t * t
    # per axial mode: factor the tridiagonal system once (the film is not periodic: cavities have
    # edges), then a forward and a back sweep per pattern
    m = src.shape[0]
    nb = G.shape[0]
    out = np.empty((nb, m, n))
    cp = np.empty(n)
    inv = np.empty(n)
    dp = np.empty(n)
    for k in range(m):
        lk = lam_k[k]
        iv = 1.0 / (dg0[0] - lk * h3[0])
        inv[0] = iv
        cp[0] = up[0] * iv
        for i in range(1, n):
            iv = 1.0 / (dg0[i] - lk * h3[i] - lo[i] * cp[i - 1])
            inv[i] = iv
            cp[i] = up[i] * iv
        sk = src[k]
        for r in range(nb):
            dp[0] = sk * G[r, 0] * inv[0]
            for i in range(1, n):
                dp[i] = (sk * G[r, i] - lo[i] * dp[i - 1]) * inv[i]
            o = out[r, k]
            o[n - 1] = dp[n - 1]
            for i in range(n - 2, -1, -1):
                o[i] = dp[i] - cp[i] * o[i + 1]
    return out


def film_matrices(
    X1: np.ndarray,
    X2: np.ndarray,
    psi1: np.ndarray,
    psi2: np.ndarray,
    wint1: np.ndarray,
    wint2: np.ndarray,
    s1: float,
    s2: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The films' generalised force on the ring, ``Q = q0 + D ddot`` (N), for full (2pi) films.

    Parameters
    ----------
    X1 : ndarray (1 + n_d, M1, N1)
        Inner film modal solutions (:func:`film_response_modes`): the journal's squeeze, then unit
        ring-coordinate rates.
    X2 : ndarray (n_d, M2, N2)
        Outer film modal solutions of unit ring-coordinate rates.
    psi1, psi2 : ndarray (N, n_d)
        Ring shape functions at the films' interior nodes.
    wint1, wint2 : ndarray (M,)
        Axial integrals of the modes.
    s1, s2 : float
        Signed force scales (N per unit normalised pressure integral; + pushes the ring outward).

    Returns
    -------
    q0 : ndarray (n_d,)
        The force of the journal's squeeze alone (ring at rest), N.
    D : ndarray (n_d, n_d)
        ``dQ/dddot``, N s/m (symmetric negative definite: every ring motion squeezes both films).
    """
    Z1 = np.einsum("rkn,k->rn", X1, wint1)  # axial integrals of the unit responses
    Z2 = np.einsum("rkn,k->rn", X2, wint2)
    D = s1 * (psi1.T @ Z1[1:].T) + s2 * (psi2.T @ Z2.T)
    q0 = s1 * (psi1.T @ Z1[0])
    return q0, D


def modal_solutions(X1: np.ndarray, X2: np.ndarray, ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inner and outer films' modal solutions ((M, N) each) at ring rate ``ddot`` (m/s)."""
    return X1[0] + np.tensordot(ddot, X1[1:], axes=1), np.tensordot(ddot, X2, axes=1)
