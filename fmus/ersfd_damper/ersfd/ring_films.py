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

from .reynolds import cubed_ratio, film_operator

__all__ = [
    "film_matrices",
    "film_response_modes",
    "film_response_one",
    "matmul",
    "matvec",
    "modal_solutions",
    "solve_dense",
]


@numba.njit(cache=True)
def film_response_modes(h_node, h_mid, G, c, inv_dth2, lam_k, src):  # pragma: no cover
    """Axial-mode coefficients of the unclipped normalised pressure of squeeze-velocity patterns
    ``G`` (n_rhs, N) in a film of thickness ``h_node`` (n_cav, n_i) / ``h_mid`` (m): ``(n_rhs, M, N)``,
    ``N = n_cav n_i``, ``M`` the axial modes (the field is ``modes_to_field(X[r], phi)``, its axial
    integral ``wint @ X[r]``). The film operator is built once for all patterns."""
    n = h_node.shape[0] * h_node.shape[1]
    inv_c = 1.0 / c
    lo, up, dg0 = film_operator(cubed_ratio(h_mid, inv_c), inv_dth2, False)
    h3 = cubed_ratio(h_node, inv_c).reshape(n)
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


@numba.njit(cache=True)
def film_response_one(h_node, h_mid, g, c, inv_dth2, lam_k, src):  # pragma: no cover - compiled
    """:func:`film_response_modes` for one squeeze pattern ``g`` (N,): the axial-mode
    coefficients ``(M, N)`` of the unclipped normalised pressure, the same arithmetic per mode and node
    (equal bit for bit), with the modes in the inner loop (the tridiagonal sweeps run along the nodes,
    so the modes are what a vector unit can take together)."""
    n = h_node.shape[0] * h_node.shape[1]
    inv_c = 1.0 / c
    lo, up, dg0 = film_operator(cubed_ratio(h_mid, inv_c), inv_dth2, False)
    h3 = cubed_ratio(h_node, inv_c).reshape(n)
    m = src.shape[0]
    cp = np.empty((n, m))
    dp = np.empty((n, m))
    for k in range(m):
        iv = 1.0 / (dg0[0] - lam_k[k] * h3[0])
        cp[0, k] = up[0] * iv
        dp[0, k] = src[k] * g[0] * iv
    for i in range(1, n):
        a, b, u, gi, hi = lo[i], dg0[i], up[i], g[i], h3[i]
        for k in range(m):
            iv = 1.0 / (b - lam_k[k] * hi - a * cp[i - 1, k])
            cp[i, k] = u * iv
            dp[i, k] = (src[k] * gi - a * dp[i - 1, k]) * iv
    out = np.empty((m, n))
    for k in range(m):
        out[k, n - 1] = dp[n - 1, k]
    for i in range(n - 2, -1, -1):
        for k in range(m):
            out[k, i] = dp[i, k] - cp[i, k] * out[k, i + 1]
    return out


@numba.njit(cache=True)
def _film_matrices_nb(X1, X2, psi1, psi2, wint1, wint2, s1, s2):  # pragma: no cover - compiled
    nd = psi1.shape[1]
    n1, n2 = psi1.shape[0], psi2.shape[0]
    Z1 = np.zeros((nd + 1, n1))
    Z2 = np.zeros((nd, n2))
    for r in range(nd + 1):
        for k in range(wint1.shape[0]):
            wk = wint1[k]
            for i in range(n1):
                Z1[r, i] += X1[r, k, i] * wk
    for r in range(nd):
        for k in range(wint2.shape[0]):
            wk = wint2[k]
            for i in range(n2):
                Z2[r, i] += X2[r, k, i] * wk
    # D[:, b] = s1 psi1^T Z1[b + 1] + s2 psi2^T Z2[b]: rows of psi (contiguous) scaled and summed
    Dt = np.zeros((nd, nd))  # transposed: Dt[b] is column b
    q0 = np.zeros(nd)
    for i in range(n1):
        z0 = s1 * Z1[0, i]
        for a in range(nd):
            q0[a] += psi1[i, a] * z0
    for b in range(nd):
        col = Dt[b]
        for i in range(n1):
            z = s1 * Z1[b + 1, i]
            for a in range(nd):
                col[a] += psi1[i, a] * z
        for i in range(n2):
            z = s2 * Z2[b, i]
            for a in range(nd):
                col[a] += psi2[i, a] * z
    return q0, Dt.T.copy()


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

    Notes
    -----
    Compiled loops, as :func:`ersfd.reynolds.modes_to_field`: the products are small, and a threaded
    BLAS call costs more than it saves on a shared machine (measured 12 ms against 0.5 ms under load).
    """
    return _film_matrices_nb(X1, X2, psi1, psi2, wint1, wint2, float(s1), float(s2))


@numba.njit(cache=True)
def solve_dense(A, B):  # pragma: no cover - compiled
    """``A^-1 B`` for a square ``A`` (n, n) and ``B`` (n, m), Gaussian elimination with partial
    pivoting (compiled, single-threaded: the ring's systems are 16-128 unknowns). Raises
    ``ZeroDivisionError`` for a singular ``A``."""
    n = A.shape[0]
    m = B.shape[1]
    a = A.copy()
    x = B.copy()
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        if big == 0.0:
            raise ZeroDivisionError("singular matrix")
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
            for j in range(m):
                x[k, j], x[p, j] = x[p, j], x[k, j]
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            f = a[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
                for j in range(m):
                    x[i, j] -= f * x[k, j]
    for k in range(n - 1, -1, -1):
        inv = 1.0 / a[k, k]
        for j in range(m):
            acc = x[k, j]
            for i in range(k + 1, n):
                acc -= a[k, i] * x[i, j]
            x[k, j] = acc * inv
    return x


@numba.njit(cache=True)
def matmul(A, B):  # pragma: no cover - compiled
    """``A @ B`` (compiled loops; see :func:`film_matrices`' note)."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for q in range(k):
            aiq = A[i, q]
            if aiq != 0.0:
                for j in range(m):
                    out[i, j] += aiq * B[q, j]
    return out


@numba.njit(cache=True)
def matvec(A, x):  # pragma: no cover - compiled
    """``A @ x`` for ``A`` (n, k) and ``x`` (k,) (compiled row dot products; see :func:`film_matrices`'
    note)."""
    n, k = A.shape
    out = np.empty(n)
    for i in range(n):
        acc = 0.0
        for q in range(k):
            acc += A[i, q] * x[q]
        out[i] = acc
    return out


def modal_solutions(X1: np.ndarray, X2: np.ndarray, ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inner and outer films' modal solutions ((M, N) each) at ring rate ``ddot`` (m/s)."""
    return X1[0] + np.tensordot(ddot, X1[1:], axes=1), np.tensordot(ddot, X2, axes=1)
