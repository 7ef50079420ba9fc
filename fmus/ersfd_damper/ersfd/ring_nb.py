"""The elastic ring's rate as one compiled function of a packed array: what compiled loops call.

:func:`ring_rate_nb` is :meth:`ersfd.elastic_ring.ElasticERSFD.rate` with ``linearise = False`` for the
ring with its mass (the only ring an explicit loop integrates): the journal admitted onto the contact
limit, the two films' thickness from the ring's shape functions, one Reynolds solve per film for the
squeeze velocity of the journal and the state's own ring rate, the boss contacts, and the ring's
acceleration ``M_d^-1 (Q_contact + Q_film - K_d d)``. It writes the state rate and returns the force on
the journal. Everything it needs is one float64 array (:func:`pack`), so a numba loop passes it like
the surrogate's packed weights and caches the compiled code on disk.

The arithmetic is the Python method's, operation for operation except the order of a few sums (the
results agree to ~1e-15 relative, tests/ersfd/test_ring_nb.py). Where the Python method raises
:class:`ersfd.ContactError` (``contact = "error"``: the journal at the contact limit, or a film closing),
the compiled function raises it too, with a fixed message; a host that wants the full message re-runs
the failing step through the Python method.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .result import ContactError
from .ring_films import film_response_one

__all__ = ["RING_FORMAT", "RING_N", "pack", "ring_rate_hmin_nb", "ring_rate_nb"]

#: Version of the packed layout below.
RING_FORMAT = 1

# Header (float64 slots holding integers and scalars), then the arrays at the offsets of the header.
_FORMAT, _N, _NB, _NCAV1, _NI1, _NCAV2, _NI2, _M1, _M2, _SAT, _TOTAL = range(11)
_C1, _C2, _EPSLIM, _KC, _INTERF, _S1, _S2, _IDTH1, _IDTH2, _FS1, _FS2 = range(11, 22)
_ARRAYS = (
    "psi_in_node",
    "psi_in_mid",
    "psi_in_edge",
    "psi_out_node",
    "psi_out_mid",
    "psi_out_edge",
    "cos_in",
    "sin_in",
    "cos_in_mid",
    "sin_in_mid",
    "cos_in_edge",
    "sin_in_edge",
    "lam_in",
    "src_in",
    "wint_in",
    "lam_out",
    "src_out",
    "wint_out",
    "fcos_in",
    "fsin_in",
    "K",
    "M_inv",
    "boss_cos",
    "boss_sin",
    "inner_nodes",
    "outer_nodes",
)
#: Header slot of the number of ring nodes (the state has twice as many entries).
RING_N = _N
_OFF = 22  # the offsets of the arrays, in the order of _ARRAYS
_HEADER = _OFF + len(_ARRAYS)


def pack(model) -> np.ndarray:
    """The packed array of an :class:`ersfd.elastic_ring.ElasticERSFD` with its mass (float64), from
    its :meth:`~ersfd.elastic_ring.ElasticERSFD.kernel_parts`.

    Raises
    ------
    ValueError
        For the massless ring (its rate is the films' balance: no explicit loop integrates it).
    """
    if model.M_inv is None:
        raise ValueError("the compiled ring rate is for the ring with its mass (inertia = True)")
    arrays, sc = model.kernel_parts()
    head = np.zeros(_HEADER)
    head[_FORMAT] = RING_FORMAT
    for slot, name in (
        (_N, "n_nodes"),
        (_NB, "n_boss"),
        (_NCAV1, "n_cav_inner"),
        (_NI1, "n_i_inner"),
        (_NCAV2, "n_cav_outer"),
        (_NI2, "n_i_outer"),
        (_SAT, "saturate"),
        (_TOTAL, "total"),
        (_C1, "c1"),
        (_C2, "c2"),
        (_EPSLIM, "eps_limit"),
        (_KC, "k_contact"),
        (_INTERF, "interference"),
        (_S1, "s_inner"),
        (_S2, "s_outer"),
        (_IDTH1, "inv_dth2_inner"),
        (_IDTH2, "inv_dth2_outer"),
        (_FS1, "f_scale_inner"),
        (_FS2, "f_scale_outer"),
    ):
        head[slot] = float(sc[name])
    head[_M1], head[_M2] = arrays["src_in"].size, arrays["src_out"].size
    chunks, at = [], _HEADER
    for k, name in enumerate(_ARRAYS):
        a = np.ascontiguousarray(arrays[name], dtype=float).ravel()
        head[_OFF + k] = at
        chunks.append(a)
        at += a.size
    return np.concatenate([head, *chunks])


@numba.njit(cache=True, inline="always")
def _arr(data, k, size):  # pragma: no cover - compiled
    o = int(data[_OFF + k])
    return data[o : o + size]


#: Reassociation lets the compiler vectorise the dot products below (they sum 64 terms: the order changes
#: the result in the last bits only; no other fast-math assumption is made, NaN stays NaN).
_FAST = {"reassoc", "contract"}


@numba.njit(cache=True, fastmath=_FAST)
def _thickness(base, sign, xc, yc, cosv, sinv, psi, d, n):  # pragma: no cover - compiled
    """``base - xc cos - yc sin + sign psi d`` at the rows of ``psi`` (flattened, (m, n))."""
    m = cosv.size
    out = np.empty(m)
    for i in range(m):
        acc = 0.0
        row = i * n
        for j in range(n):
            acc += psi[row + j] * d[j]
        out[i] = base - xc * cosv[i] - yc * sinv[i] + sign * acc
    return out


@numba.njit(cache=True, fastmath=_FAST)
def _surface_rate(psi, u, n, m):  # pragma: no cover - compiled
    """``psi @ u`` for ``psi`` flattened (m, n)."""
    out = np.empty(m)
    for i in range(m):
        acc = 0.0
        row = i * n
        for j in range(n):
            acc += psi[row + j] * u[j]
        out[i] = acc
    return out


@numba.njit(cache=True)
def ring_rate_nb(x, y, vx, vy, z, data, zdot):  # pragma: no cover - compiled
    """The ring's state rate into ``zdot`` (2 n_nodes: velocities m/s, accelerations m/s^2) and the
    force ``(Fx, Fy)`` (N) on the journal at ``(x, y, vx, vy)`` (m, m/s), ring state ``z`` (node
    displacements m, velocities m/s), packed model ``data`` (:func:`pack`).

    Raises
    ------
    ContactError
        ``contact = "error"`` and the journal at the contact limit or a film closing.
    """
    return _rate(x, y, vx, vy, z, data, zdot, np.empty(0))


@numba.njit(cache=True)
def ring_rate_hmin_nb(x, y, vx, vy, z, data, zdot, hmin):  # pragma: no cover - compiled
    """:func:`ring_rate_nb`, and each cavity's smallest normalised film thickness into ``hmin``
    (inner cavities, then outer: the :class:`ersfd.elastic_ring.RingRate` ``cavity_h_min`` of
    :meth:`ersfd.elastic_ring.ElasticERSFD.rate`), what the ring's cheap stability bound needs."""
    return _rate(x, y, vx, vy, z, data, zdot, hmin)


@numba.njit(cache=True, inline="always")
def _rate(x, y, vx, vy, z, data, zdot, hmin):  # pragma: no cover - compiled
    n = int(data[_N])
    nb = int(data[_NB])
    nc1, ni1, nc2, ni2 = int(data[_NCAV1]), int(data[_NI1]), int(data[_NCAV2]), int(data[_NI2])
    m1, m2 = int(data[_M1]), int(data[_M2])
    c1, c2, eps_lim = data[_C1], data[_C2], data[_EPSLIM]
    N1, N1m, N1e = nc1 * ni1, nc1 * (ni1 + 1), 2 * nc1
    N2, N2m, N2e = nc2 * ni2, nc2 * (ni2 + 1), 2 * nc2
    boss_cos, boss_sin = _arr(data, 22, nb), _arr(data, 23, nb)
    # the journal's admission (ERSFD.admit): the limit along its direction
    e = math.hypot(x, y)
    beta = math.atan2(y, x)
    cb, sb = math.cos(beta), math.sin(beta)
    maxcos = -2.0
    for k in range(nb):
        v = cb * boss_cos[k] + sb * boss_sin[k]
        if v > maxcos:
            maxcos = v
    e_lim = eps_lim * c1
    if maxcos > 0:
        e_lim = min(e_lim, eps_lim * c2 / maxcos)
    saturated = data[_SAT] != 0.0
    if not e < e_lim:
        if not saturated:
            raise ContactError("journal at the contact limit (compiled ring rate)")
        s = e_lim / e
        x, y = x * s, y * s
    d = z[:n]
    u = z[n : 2 * n]
    h1 = _thickness(c1, 1.0, x, y, _arr(data, 6, N1), _arr(data, 7, N1), _arr(data, 0, N1 * n), d, n)
    h1m = _thickness(c1, 1.0, x, y, _arr(data, 8, N1m), _arr(data, 9, N1m), _arr(data, 1, N1m * n), d, n)
    h1e = _thickness(c1, 1.0, x, y, _arr(data, 10, N1e), _arr(data, 11, N1e), _arr(data, 2, N1e * n), d, n)
    zero2 = np.zeros(N2)
    zero2m, zero2e = np.zeros(N2m), np.zeros(N2e)
    h2 = _thickness(c2, -1.0, 0.0, 0.0, zero2, zero2, _arr(data, 3, N2 * n), d, n)
    h2m = _thickness(c2, -1.0, 0.0, 0.0, zero2m, zero2m, _arr(data, 4, N2m * n), d, n)
    h2e = _thickness(c2, -1.0, 0.0, 0.0, zero2e, zero2e, _arr(data, 5, N2e * n), d, n)
    h_min = min(min(h1.min(), h1e.min()), h1m.min(), min(h2.min(), h2e.min()), h2m.min())
    if hmin.size:  # per cavity, over the nodes and half nodes the film operators use
        for c in range(nc1):
            v = min(h1[c * ni1 : (c + 1) * ni1].min(), h1m[c * (ni1 + 1) : (c + 1) * (ni1 + 1)].min())
            hmin[c] = v / c1
        for c in range(nc2):
            v = min(h2[c * ni2 : (c + 1) * ni2].min(), h2m[c * (ni2 + 1) : (c + 1) * (ni2 + 1)].min())
            hmin[nc1 + c] = v / c2
    if not h_min > (1.0 - eps_lim) * min(c1, c2):
        if not saturated or not h_min > 0:
            raise ContactError("a film closes with the elastic ring (compiled ring rate)")
    # one squeeze pattern per film: the journal's and the ring's own rate
    cos_in, sin_in = _arr(data, 6, N1), _arr(data, 7, N1)
    G1 = _surface_rate(_arr(data, 0, N1 * n), u, n, N1)
    for i in range(N1):
        G1[i] -= vx * cos_in[i] + vy * sin_in[i]
    G2 = -_surface_rate(_arr(data, 3, N2 * n), u, n, N2)
    X1 = film_response_one(
        h1.reshape((nc1, ni1)),
        h1m.reshape((nc1, ni1 + 1)),
        G1,
        c1,
        data[_IDTH1],
        _arr(data, 12, m1),
        _arr(data, 13, m1),
    )
    X2 = film_response_one(
        h2.reshape((nc2, ni2)),
        h2m.reshape((nc2, ni2 + 1)),
        G2,
        c2,
        data[_IDTH2],
        _arr(data, 15, m2),
        _arr(data, 16, m2),
    )
    wint1, wint2 = _arr(data, 14, m1), _arr(data, 17, m2)
    zi = np.zeros(N1)
    zo = np.zeros(N2)
    for k in range(m1):
        for i in range(N1):
            zi[i] += wint1[k] * X1[k, i]
    for k in range(m2):
        for i in range(N2):
            zo[i] += wint2[k] * X2[k, i]
    # generalised forces on the ring: films, then contacts, minus the ring's stiffness
    s1, s2 = data[_S1], data[_S2]
    psi1, psi2 = _arr(data, 0, N1 * n), _arr(data, 3, N2 * n)
    q = np.zeros(n)
    for i in range(N1):
        a = s1 * zi[i]
        row = i * n
        for j in range(n):
            q[j] += psi1[row + j] * a
    for i in range(N2):
        a = s2 * zo[i]
        row = i * n
        for j in range(n):
            q[j] += psi2[row + j] * a
    kc, interf = data[_KC], data[_INTERF]
    inner, outer = _arr(data, 24, nb), _arr(data, 25, nb)
    frx = 0.0
    fry = 0.0
    for k in range(nb):
        a = int(inner[k])
        s_in = x * boss_cos[k] + y * boss_sin[k] - d[a] + interf
        fin = kc * max(s_in, 0.0)
        q[a] += fin
        frx -= fin * boss_cos[k]
        fry -= fin * boss_sin[k]
        b = int(outer[k])
        q[b] -= kc * max(d[b] + interf, 0.0)
    Kd = _surface_rate(_arr(data, 20, n * n), d, n, n)
    for i in range(n):
        q[i] -= Kd[i]
    acc = _surface_rate(_arr(data, 21, n * n), q, n, n)
    for i in range(n):
        zdot[i] = u[i]
        zdot[n + i] = acc[i]
    fcos, fsin = _arr(data, 18, N1), _arr(data, 19, N1)
    fx = 0.0
    fy = 0.0
    for i in range(N1):
        fx += zi[i] * fcos[i]
        fy += zi[i] * fsin[i]
    fx *= data[_FS1]
    fy *= data[_FS1]
    if data[_TOTAL] != 0.0:
        fx += frx
        fy += fry
    return fx, fy
