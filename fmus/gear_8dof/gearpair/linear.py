"""Linear(ised) matrices of the 8-DOF model read from the packed array, and the rigid-body mode.

``M q'' + (C_s + xi_h g g^T) q' + (K_s + k g g^T) q = f0 + k b_c g`` is the model linearised in drive
contact with the mesh stiffness at ``k`` (the mean ``k_m`` by default), excitations and unbalance at
their zero mean. The rotations have no support, so the stiffness has one zero eigenvalue: the rigid
rotation of the pair ``theta_p = lambda_g, theta_g = -lambda_p`` (``g . phi = 0``), which leaves the mesh
undeformed. Both ``C`` and ``K`` annihilate it, so it decouples exactly from the 7 flexible modes.

With ``support = "series"`` the matrices are 12 x 12 over ``[q (8), xj_p, yj_p, xj_g, yj_g]``: each
journal is joined to its body coordinate by the bearing (``k_b``, ``c_b``: the body's support entries)
and to the housing by the centring spring ``k_c``; ``f0`` carries the journals' constant loads. The
rigid rotation has no journal component, so it still decouples (11 flexible modes).
"""

from __future__ import annotations

import numpy as np

from .layout import JOURNAL_BODY_DOF, P_C, P_F0, P_FJ, P_G, P_K, P_KC, P_KM, P_M, P_MJ, P_SER, P_XIH


def matrices(p: np.ndarray, k_mesh: float | None = None) -> dict[str, np.ndarray]:
    """Linear matrices (8, 8) and vectors (8,) of the model (SI).

    Returns a dict with ``M`` (mass), ``K_s``, ``C_s`` (supports), ``g`` (mesh direction, DTE = g.q),
    ``f0`` (constant loads), ``K`` and ``C`` (supports + mesh at ``k_mesh`` and ``xi_h``), and the
    scalar ``k_mesh`` (N/m) used.
    """
    k = p[P_KM] if k_mesh is None else float(k_mesh)
    if p[P_SER] == 1.0:
        return _series_matrices(p, k)
    g = p[P_G : P_G + 8].copy()
    M = np.diag(p[P_M : P_M + 8])
    K_s = np.diag(p[P_K : P_K + 8])
    C_s = np.diag(p[P_C : P_C + 8])
    return {
        "M": M,
        "K_s": K_s,
        "C_s": C_s,
        "g": g,
        "f0": p[P_F0 : P_F0 + 8].copy(),
        "K": K_s + k * np.outer(g, g),
        "C": C_s + p[P_XIH] * np.outer(g, g),
        "k_mesh": k,
    }


def _series_matrices(p: np.ndarray, k: float) -> dict[str, np.ndarray]:
    """12 x 12 matrices of the series topology (see the module docstring)."""
    n = 12
    g = np.zeros(n)
    g[:8] = p[P_G : P_G + 8]
    M = np.diag(np.concatenate([p[P_M : P_M + 8], p[P_MJ : P_MJ + 4]]))
    K_s = np.zeros((n, n))
    C_s = np.zeros((n, n))
    K_s[:8, :8] = np.diag(p[P_K : P_K + 8])
    C_s[:8, :8] = np.diag(p[P_C : P_C + 8])
    for j, d in enumerate(JOURNAL_BODY_DOF):
        kb, cb = p[P_K + d], p[P_C + d]
        K_s[d, 8 + j] = K_s[8 + j, d] = -kb
        C_s[d, 8 + j] = C_s[8 + j, d] = -cb
        K_s[8 + j, 8 + j] = kb + p[P_KC + j]
        C_s[8 + j, 8 + j] = cb
    f0 = np.concatenate([p[P_F0 : P_F0 + 8], p[P_FJ : P_FJ + 4]])
    return {
        "M": M,
        "K_s": K_s,
        "C_s": C_s,
        "g": g,
        "f0": f0,
        "K": K_s + k * np.outer(g, g),
        "C": C_s + p[P_XIH] * np.outer(g, g),
        "k_mesh": k,
    }


def rigid_mode(p: np.ndarray) -> np.ndarray:
    """Mass-normalised rigid rotation mode (8,): theta_p prop. lambda_g, theta_g prop. -lambda_p."""
    g = p[P_G : P_G + 8]
    phi = np.zeros(8)
    phi[3], phi[7] = g[7], -g[3]
    m = p[P_M : P_M + 8]
    return phi / np.sqrt(phi @ (m * phi))
