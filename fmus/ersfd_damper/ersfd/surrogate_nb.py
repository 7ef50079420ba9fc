"""Compiled evaluation of a trained ERSFD surrogate from one packed float64 array.

A surrogate is packed into a single 1-D ``float64`` array ``model`` (header + RBF weights; built by
:meth:`ersfd.surrogate.ERSFDSurrogate.packed`), so that compiled code elsewhere (the native monolithic
engine's RK4 loop) can call::

    Fx, Fy = eval_forces_nb(x, y, vx, vy, model)          # N, on the journal

with ``x, y`` (m) and ``vx, vy`` (m/s) in the damper frame: no Python objects, no allocation, a few
hundred nanoseconds. :func:`eval_all_nb` returns every damper output of the contract; ``eval_many_nb``
loops over many states.

Outside the training range (``eps > eps_max``) the position is scaled back radially onto
``eps_max`` (velocity kept), as the full model's ``contact="saturate"``; :func:`eval_all_nb` reports it
in its ``saturated`` output. ``v = 0`` gives a zero film force exactly (homogeneity).

Layout of ``model`` (indices are the ``H_*`` constants below): a header of ``HEADER`` slots holding two
RBF block descriptors (film forces, peak pressures), each ``BLOCK`` slots: for each of 3 axes
``[n, start, step, 1/width^2, m, exp(-2/width^2)]`` then ``[n_out, offset]``. The weights of a block
are ``model[offset : offset + n_out n0 n1 n2p]`` in C order ``(n_out, n0, n1, n2p)``, the last (angle)
axis padded with ``m2`` wrapped copies before and ``m2 + 1`` after (``n2p = n2 + 2 m2 + 1``) so that
every window along it is contiguous. A block with a 2-D model (the 2pi film's damping matrix) has
``n2 = 1``, ``m2 = 0``, ``n2p = 1``.

Cost: a fixed part (fold, cosine maps, 2 exponentials per axis; no allocation on the forces path)
and ``(2 m0 + 1)(2 m1 + 1)(2 m2 + 1)`` multiply-adds per output.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .ring import ring_point_cos

__all__ = [
    "HEADER",
    "eval_all_nb",
    "eval_forces_nb",
    "eval_many_nb",
    "fold_state",
    "fold_states",
    "forces_many_nb",
    "h_min_many_nb",
    "h_min_nb",
    "unfold_vector",
]

FORMAT = 1
H_FORMAT, H_KIND, H_C1, H_GAMMA, H_THETA0, H_EPSMAX, H_ATANH = 0, 1, 2, 3, 4, 5, 6
H_Q = 7  # 4 slots: normalisation exponents of inner force, outer force, p_max_inner, p_max_outer
H_TOTAL, H_RINGK, H_NBOSS = 11, 12, 13
H_FBLK, H_PBLK = 16, 36
AXIS = 6
BLOCK = 20
HEADER = 60
KIND_HOMOGENEOUS, KIND_LINEAR = 0, 1


# -- symmetry fold (documented in surrogate_fold) ------------------------------------------------
@nb.njit(cache=True, fastmath=False)
def fold_state(x, y, vx, vy, c1, gamma, theta0):
    """Reduced coordinates of one state.

    Returns
    -------
    eps, beta, b, phi, speed, mirror, cb, sb : float
        ``mirror`` is ``-1.0`` for a mirrored state, else ``1.0``; ``cb, sb = cos(beta), sin(beta)``
        (-, rad, rad, rad, m/s, -, -, -).
    """
    e = math.sqrt(x * x + y * y)
    eps = e / c1
    beta = math.atan2(y, x)
    if e > 0.0:
        cb = x / e
        sb = y / e
    else:
        cb = 1.0
        sb = 0.0
    pitch = 2.0 * gamma
    r = beta - theta0
    r -= pitch * math.floor(r / pitch)  # in [0, pitch) (cheaper than the float %)
    if r >= pitch:
        r -= pitch
    mirror = 1.0
    b = r
    if r > gamma:
        b = pitch - r
        mirror = -1.0
    vr = vx * cb + vy * sb
    vt = -vx * sb + vy * cb
    speed = math.sqrt(vx * vx + vy * vy)
    phi = mirror * math.atan2(vt, vr)
    return eps, beta, b, phi, speed, mirror, cb, sb


@nb.njit(cache=True)
def unfold_vector(fr, ft, cb, sb, speed, mirror):
    """Damper-frame vector ``speed * (fr e_r + mirror ft e_t)``, ``e_r = (cb, sb)`` (N for a force per
    unit speed)."""
    ft = mirror * ft
    return speed * (fr * cb - ft * sb), speed * (fr * sb + ft * cb)


@nb.njit(cache=True)
def fold_states(x, y, vx, vy, c1, gamma, theta0):
    """Vectorised :func:`fold_state`; returns six arrays ``eps, beta, b, phi, speed, mirror``."""
    n = x.size
    out = np.empty((6, n))
    for i in range(n):
        r = fold_state(x[i], y[i], vx[i], vy[i], c1, gamma, theta0)
        for k in range(6):
            out[k, i] = r[k]
    return out[0], out[1], out[2], out[3], out[4], out[5]


# -- RBF blocks --------------------------------------------------------------------------------------
@nb.njit(cache=True, fastmath=True, inline="always")
def _axis_start(s, model, ax):  # pragma: no cover - compiled
    """Window start of an axis at ``s``: ``(first centre index, kernel at it, first ratio)``.

    Kernel values along the window follow ``g_{j+1} = g_j rho_j``, ``rho_{j+1} = rho_j exp(-2/w^2)``
    (the Gaussian ``exp(-((j - f)/w)^2)`` of the offset ``j - f`` from the query, in centre spacings).
    """
    winv = model[ax + 3]
    m = int(model[ax + 4])
    t = (s - model[ax + 1]) / model[ax + 2]
    i0 = math.floor(t + 0.5)
    f = t - i0
    g = math.exp(-(m + f) * (m + f) * winv)
    rho = math.exp((2.0 * (m + f) - 1.0) * winv)
    return int(i0) - m, g, rho


@nb.njit(cache=True, fastmath=True)
def _rbf_block(model, blk, s0, s1, s2, o_first, n_use):  # pragma: no cover - compiled
    """Outputs ``o_first .. o_first + n_use - 1`` (``n_use`` 2 or 4) of the RBF block at ``blk`` at
    ``(s0, s1, s2)``, as a 4-tuple (unused entries 0)."""
    a0 = blk
    a1 = blk + AXIS
    a2 = blk + 2 * AXIS
    n0 = int(model[a0])
    n1 = int(model[a1])
    n2 = int(model[a2])
    m0 = int(model[a0 + 4])
    m1 = int(model[a1 + 4])
    m2 = int(model[a2 + 4])
    q0 = model[a0 + 5]
    q1 = model[a1 + 5]
    q2 = model[a2 + 5]
    n2p = 1 if n2 == 1 else n2 + 2 * m2 + 1
    ostride = n0 * n1 * n2p
    off = int(model[blk + 3 * AXIS + 1]) + o_first * ostride
    f0, g0, r0 = _axis_start(s0, model, a0)
    f1s, g1s, r1s = _axis_start(s1, model, a1)
    if n2 == 1:
        f2, g2s, r2s = 0, 1.0, 1.0
        m2 = 0
    else:
        f2, g2s, r2s = _axis_start(s2, model, a2)
        f2 += m2  # padded index of the window start
    w2 = 2 * m2 + 1
    if n2 == 1:  # 2-D block (the 2pi damping matrix)
        return _contract2d(model, off, ostride, n0, n1, f0, g0, r0, q0, m0, f1s, g1s, r1s, q1, m1, n_use)
    if w2 <= _KT:  # the angle-axis window kernel in registers, zero-padded: unrolled 9-term sums
        k = _ktuple(g2s, r2s, q2, w2)
        return _contract9(
            model, off, ostride, n0, n1, n2p, f0, g0, r0, q0, m0, f1s, g1s, r1s, q1, m1, f2, k, w2, n_use
        )
    k2a = np.empty(w2)
    g2 = g2s
    r2 = r2s
    for k in range(w2):
        k2a[k] = g2
        g2 *= r2
        r2 *= q2
    return _contract(
        model, off, ostride, n0, n1, n2p, f0, g0, r0, q0, m0, f1s, g1s, r1s, q1, m1, f2, k2a, w2, n_use
    )


_KT = 9  # window lengths up to this keep the angle kernel in a tuple
_TAIL = 16  # zeros after the last block: the unrolled 9-term sums may read past a window


@nb.njit(cache=True, fastmath=True, inline="always")
def _ktuple(g, r, q, w):  # pragma: no cover - compiled
    """Nine successive window kernel values ``g_k`` (``g_{k+1} = g_k r_k``, ``r_{k+1} = r_k q``), those
    beyond the window length ``w`` set to 0."""
    k0 = g
    k1 = k0 * r
    r *= q
    k2 = k1 * r
    r *= q
    k3 = k2 * r
    r *= q
    k4 = k3 * r
    r *= q
    k5 = k4 * r
    r *= q
    k6 = k5 * r
    r *= q
    k7 = k6 * r
    r *= q
    k8 = k7 * r
    return (
        k0,
        k1 if w > 1 else 0.0,
        k2 if w > 2 else 0.0,
        k3 if w > 3 else 0.0,
        k4 if w > 4 else 0.0,
        k5 if w > 5 else 0.0,
        k6 if w > 6 else 0.0,
        k7 if w > 7 else 0.0,
        k8 if w > 8 else 0.0,
    )


@nb.njit(cache=True, fastmath=True, inline="always")
def _contract2d(
    model, off, ostride, n0, n1, f0, g0, r0, q0, m0, f1s, g1s, r1s, q1, m1, n_use
):  # pragma: no cover - compiled
    """The window sum of a 2-D block (no angle axis)."""
    us = np.uint64(ostride)
    acc0 = 0.0
    acc1 = 0.0
    acc2 = 0.0
    acc3 = 0.0
    i_c = f0 % n0
    for _i in range(2 * m0 + 1):
        j_c = f1s % n1
        g1 = g1s
        r1 = r1s
        for _j in range(2 * m1 + 1):
            ab = g0 * g1
            base = np.uint64(off + i_c * n1 + j_c)
            acc0 += ab * model[base]
            acc1 += ab * model[base + us]
            if n_use > 2:
                acc2 += ab * model[base + us + us]
                acc3 += ab * model[base + us + us + us]
            g1 *= r1
            r1 *= q1
            j_c += 1
            if j_c == n1:
                j_c = 0
        g0 *= r0
        r0 *= q0
        i_c += 1
        if i_c == n0:
            i_c = 0
    return acc0, acc1, acc2, acc3


# Unsigned offsets: indexing with a uint64 skips numba's negative-index wrap-around select on every
# load (the window sums are load-bound; ~20 % of an evaluation). Every index here is >= 0.
_U1, _U2, _U3, _U4, _U5, _U6, _U7, _U8 = (np.uint64(i) for i in range(1, 9))


@nb.njit(cache=True, fastmath=True, inline="always")
def _dot9(model, b, k):  # pragma: no cover - compiled
    """``sum_{i<9} k[i] model[b + i]`` (``b`` uint64)."""
    return (
        k[0] * model[b]
        + k[1] * model[b + _U1]
        + k[2] * model[b + _U2]
        + k[3] * model[b + _U3]
        + k[4] * model[b + _U4]
        + k[5] * model[b + _U5]
        + k[6] * model[b + _U6]
        + k[7] * model[b + _U7]
        + k[8] * model[b + _U8]
    )


@nb.njit(cache=True, fastmath=True, inline="always")
def _dot7(model, b, k):  # pragma: no cover - compiled
    """``sum_{i<7} k[i] model[b + i]`` (``b`` uint64): the 7-wide windows (m2 = 3) of the shipped models,
    without the two zero-padded terms of :func:`_dot9`."""
    return (
        k[0] * model[b]
        + k[1] * model[b + _U1]
        + k[2] * model[b + _U2]
        + k[3] * model[b + _U3]
        + k[4] * model[b + _U4]
        + k[5] * model[b + _U5]
        + k[6] * model[b + _U6]
    )


@nb.njit(cache=True, fastmath=True, inline="always")
def _contract9(
    model, off, ostride, n0, n1, n2p, f0, g0, r0, q0, m0, f1s, g1s, r1s, q1, m1, f2, k, w2, n_use
):  # pragma: no cover - compiled
    """The window sum of :func:`_rbf_block` with a zero-padded 9-entry angle kernel ``k`` (the packed
    array ends with ``_TAIL`` zeros, so the padded reads stay in bounds); a 7-wide window (``w2 == 7``)
    reads only its 7 entries."""
    us = np.uint64(ostride)
    acc0 = 0.0
    acc1 = 0.0
    acc2 = 0.0
    acc3 = 0.0
    i_c = f0 % n0
    for _i in range(2 * m0 + 1):
        j_c = f1s % n1
        g1 = g1s
        r1 = r1s
        for _j in range(2 * m1 + 1):
            ab = g0 * g1
            base = np.uint64(off + (i_c * n1 + j_c) * n2p + f2)
            if w2 == 7:
                acc0 += ab * _dot7(model, base, k)
                acc1 += ab * _dot7(model, base + us, k)
                if n_use > 2:
                    acc2 += ab * _dot7(model, base + us + us, k)
                    acc3 += ab * _dot7(model, base + us + us + us, k)
            else:
                acc0 += ab * _dot9(model, base, k)
                acc1 += ab * _dot9(model, base + us, k)
                if n_use > 2:
                    acc2 += ab * _dot9(model, base + us + us, k)
                    acc3 += ab * _dot9(model, base + us + us + us, k)
            g1 *= r1
            r1 *= q1
            j_c += 1
            if j_c == n1:
                j_c = 0
        g0 *= r0
        r0 *= q0
        i_c += 1
        if i_c == n0:
            i_c = 0
    return acc0, acc1, acc2, acc3


@nb.njit(cache=True, fastmath=True, inline="always")
def _contract(
    model, off, ostride, n0, n1, n2p, f0, g0, r0, q0, m0, f1s, g1s, r1s, q1, m1, f2, k2, w2, n_use
):  # pragma: no cover - compiled
    """The window sum of :func:`_rbf_block` with the angle-axis kernel ``k2`` (tuple or array)."""
    acc0 = 0.0
    acc1 = 0.0
    acc2 = 0.0
    acc3 = 0.0
    i_c = f0 % n0
    for _i in range(2 * m0 + 1):
        j_c = f1s % n1
        g1 = g1s
        r1 = r1s
        for _j in range(2 * m1 + 1):
            ab = g0 * g1
            base = off + (i_c * n1 + j_c) * n2p + f2
            t0 = 0.0
            t1 = 0.0
            t2 = 0.0
            t3 = 0.0
            if n_use <= 2:
                for k in range(w2):
                    t0 += k2[k] * model[base + k]
                    t1 += k2[k] * model[base + ostride + k]
            else:
                for k in range(w2):
                    t0 += k2[k] * model[base + k]
                    t1 += k2[k] * model[base + ostride + k]
                    t2 += k2[k] * model[base + 2 * ostride + k]
                    t3 += k2[k] * model[base + 3 * ostride + k]
            acc0 += ab * t0
            acc1 += ab * t1
            acc2 += ab * t2
            acc3 += ab * t3
            g1 *= r1
            r1 *= q1
            j_c += 1
            if j_c == n1:
                j_c = 0
        g0 *= r0
        r0 *= q0
        i_c += 1
        if i_c == n0:
            i_c = 0
    return acc0, acc1, acc2, acc3


@nb.njit(cache=True)
def _coords(eps, b, model):  # pragma: no cover - compiled
    """Axis coordinates ``(s_eps, s_b)`` of the cosine-mapped eccentricity and folded angle, and
    ``log(1 - eps^2)`` (the normalisation's argument), from the two logarithms ``log(1 +- eps)``."""
    lp = math.log1p(eps)
    lm = math.log1p(-eps)
    a = model[H_ATANH]
    xe = 0.5 * (lp - lm) / a if a > 0.0 else eps / model[H_EPSMAX]
    xb = b / model[H_GAMMA]
    return (
        math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * xe))) / math.pi,
        math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * xb))) / math.pi,
        lp + lm,
    )


@nb.njit(cache=True)
def _reduced(x, y, vx, vy, model):  # pragma: no cover - compiled
    """Fold a state, clamping it onto ``eps_max``: ``(eps, b, phi, speed, mirror, cb, sb, x, y, sat)``."""
    eps, _, b, phi, speed, mirror, cb, sb = fold_state(
        x, y, vx, vy, model[H_C1], model[H_GAMMA], model[H_THETA0]
    )
    sat = False
    emax = model[H_EPSMAX]
    if eps > emax:
        s = emax / eps
        x *= s
        y *= s
        eps = emax
        sat = True
    return eps, b, phi, speed, mirror, cb, sb, x, y, sat


@nb.njit(cache=True)
def _forces_folded(eps, b, phi, model, n_force):  # pragma: no cover - compiled
    """Folded-frame forces per unit speed ``(fr, ft, fo_r, fo_t)`` (outer ones only if ``n_force == 4``)."""
    s0, s1, lg = _coords(eps, b, model)
    if model[H_KIND] == KIND_LINEAR:
        c0, c1, c2, c3 = _rbf_block(model, H_FBLK, s0, s1, 0.0, 0, 4)
        cp = math.cos(phi)
        sp = math.sin(phi)
        fr = -(c0 * cp + c1 * sp)
        ft = -(c2 * cp + c3 * sp)
        or_ = 0.0
        ot = 0.0
        if n_force == 4:
            d0, d1, d2, d3 = _rbf_block(model, H_FBLK, s0, s1, 0.0, 4, 4)
            or_ = -(d0 * cp + d1 * sp)
            ot = -(d2 * cp + d3 * sp)
    else:
        fr, ft, or_, ot = _rbf_block(model, H_FBLK, s0, s1, phi, 0, n_force)
    gi = math.exp(model[H_Q] * lg)
    if n_force == 2:
        return fr * gi, ft * gi, 0.0, 0.0
    go = math.exp(model[H_Q + 1] * lg)
    return fr * gi, ft * gi, or_ * go, ot * go


@nb.njit(cache=True)
def _pmax_folded(eps, b, phi, model):  # pragma: no cover - compiled
    """Peak pressures per unit speed ``(p_in, p_out)`` at folded coordinates."""
    s0, s1, lg = _coords(eps, b, model)
    p0, p1, _, _ = _rbf_block(model, H_PBLK, s0, s1, phi, 0, 2)
    return p0 * math.exp(model[H_Q + 2] * lg), p1 * math.exp(model[H_Q + 3] * lg)


@nb.njit(cache=True)
def _ring_force(x, y, model):  # pragma: no cover - compiled
    """Elastic ring force on the journal ``-k sum_k delta_k (cos theta_k, sin theta_k)``, N."""
    k = model[H_RINGK]
    nb_ = int(model[H_NBOSS])
    fx = 0.0
    fy = 0.0
    for i in range(nb_):
        th = model[H_THETA0] + 2.0 * model[H_GAMMA] * i
        c = math.cos(th)
        s = math.sin(th)
        d = x * c + y * s
        if d > 0.0:
            fx -= k * d * c
            fy -= k * d * s
    return fx, fy


@nb.njit(cache=True)
def eval_forces_nb(x, y, vx, vy, model):  # pragma: no cover - compiled
    """Force on the journal ``(Fx, Fy)`` (N) of the packed surrogate ``model`` at state ``(x, y, vx, vy)``.

    Parameters
    ----------
    x, y : float
        Journal centre in the damper frame, m.
    vx, vy : float
        Journal velocity, m/s.
    model : ndarray of float64, 1-D
        :meth:`ersfd.surrogate.ERSFDSurrogate.packed`.

    Returns
    -------
    Fx, Fy : float
        N; inner film force, or inner + outer + ring when the surrogate was configured with
        ``journal_force="total"``.
    """
    eps, b, phi, speed, mirror, cb, sb, x, y, _ = _reduced(x, y, vx, vy, model)
    total = model[H_TOTAL] > 0.0
    fx = 0.0
    fy = 0.0
    if speed > 0.0:
        fr, ft, or_, ot = _forces_folded(eps, b, phi, model, 4 if total else 2)
        fx, fy = unfold_vector(fr, ft, cb, sb, speed, mirror)
        if total:
            ox, oy = unfold_vector(or_, ot, cb, sb, speed, mirror)
            fx += ox
            fy += oy
    if total:
        rx, ry = _ring_force(x, y, model)
        fx += rx
        fy += ry
    return fx, fy


@nb.njit(cache=True)
def eval_all_nb(x, y, vx, vy, model):  # pragma: no cover - compiled
    """Every surrogate output of the damper contract except ``h_min``.

    Returns
    -------
    tuple of 13 floats
        ``(Fx, Fy, eps, beta, p_max_inner, p_max_outer, Fx_outer, Fy_outer, Fx_ring, Fy_ring,
        saturated, x_used, y_used)`` (N, N, -, rad, Pa, Pa, N, N, N, N, 1.0/0.0, m, m).
    """
    beta = math.atan2(y, x)
    eps, b, phi, speed, mirror, cb, sb, x, y, sat = _reduced(x, y, vx, vy, model)
    fx = fy = ox = oy = pin = pout = 0.0
    if speed > 0.0:
        fr, ft, or_, ot = _forces_folded(eps, b, phi, model, 4)
        fx, fy = unfold_vector(fr, ft, cb, sb, speed, mirror)
        ox, oy = unfold_vector(or_, ot, cb, sb, speed, mirror)
        pin, pout = _pmax_folded(eps, b, phi, model)
        pin = speed * max(pin, 0.0)
        pout = speed * max(pout, 0.0)
    rx, ry = _ring_force(x, y, model)
    if model[H_TOTAL] > 0.0:
        fx += ox + rx
        fy += oy + ry
    return (fx, fy, eps, beta, pin, pout, ox, oy, rx, ry, 1.0 if sat else 0.0, x, y)


@nb.njit(cache=True)
def eval_many_nb(X, model):  # pragma: no cover - compiled
    """:func:`eval_all_nb` over the rows ``[x, y, vx, vy]`` of ``X``; returns an ``(n, 13)`` array."""
    n = X.shape[0]
    res = np.empty((n, 13))
    for i in range(n):
        r = eval_all_nb(X[i, 0], X[i, 1], X[i, 2], X[i, 3], model)
        for k in range(13):
            res[i, k] = r[k]
    return res


@nb.njit(cache=True)
def forces_many_nb(X, model):  # pragma: no cover - compiled
    """:func:`eval_forces_nb` over the rows of ``X``; returns an ``(n, 2)`` array, N."""
    n = X.shape[0]
    res = np.empty((n, 2))
    for i in range(n):
        res[i, 0], res[i, 1] = eval_forces_nb(X[i, 0], X[i, 1], X[i, 2], X[i, 3], model)
    return res


# Cached like the package's other kernels, though it compiles in ersfd.ring (another file): numba checks
# only this file, and a stale copy of the ring is ruled out by the package-wide key, which removes every
# cached kernel of ersfd whose sources changed (drop_stale_kernels of fmus/common/gcs_fmu_env.py, run by
# `import gearcosim` and by the FMUs' host, whose own cache folder is named by the package's hash).
# Uncached, it compiled in every process that checked a film thickness (~1.5 s of a native run's start).
@nb.njit(cache=True)
def h_min_nb(x, y, geo):  # pragma: no cover - compiled
    """Smallest film thickness over the full model's grid angles at journal position ``(x, y)``, m.

    Exact (same definition and nodes as the full model's ``h_min``): inner ``h1 = c1 - x cos - y sin
    + r``, outer ``h2 = c2 - r``, with the ring evaluated only where the bounds ``r >= 0`` (inner) and
    ``r <= delta`` (outer) cannot rule the angle out. ``geo`` is one float64 array
    ``[c1, c2, R, cos_gamma, n_boss, n_in, n_out, boss_cos (n_boss), boss_sin (n_boss), in_cos (n_in),
    in_sin (n_in), in_boss (n_in), in_cos_alpha (n_in), out_boss (n_out), out_cos_alpha (n_out)]``
    (:meth:`ersfd.surrogate.ERSFDSurrogate` builds it from the model's layouts).
    """
    c1, c2, R, cg = geo[0], geo[1], geo[2], geo[3]
    nb_, n_in, n_out = int(geo[4]), int(geo[5]), int(geo[6])
    o_bc = 7
    o_bs = o_bc + nb_
    o_ic = o_bs + nb_
    o_is = o_ic + n_in
    o_ib = o_is + n_in
    o_ia = o_ib + n_in
    o_ob = o_ia + n_in
    o_oa = o_ob + n_out
    dmax = 0.0
    delta = np.empty(nb_)
    for k in range(nb_):
        delta[k] = max(0.0, x * geo[o_bc + k] + y * geo[o_bs + k])
        dmax = max(dmax, delta[k])
    best = np.inf
    for i in range(n_in):
        lo = c1 - x * geo[o_ic + i] - y * geo[o_is + i]
        if lo < best:
            d = delta[int(geo[o_ib + i])]
            r = 0.0
            if d > 0.0:
                r = ring_point_cos(geo[o_ia + i], d, R, cg)[0]
            best = min(best, lo + r)
    if c2 - dmax < best:
        for i in range(n_out):
            d = delta[int(geo[o_ob + i])]
            if d == 0.0:
                best = min(best, c2)
            elif c2 - d < best:
                best = min(best, c2 - ring_point_cos(geo[o_oa + i], d, R, cg)[0])
    return best


@nb.njit(cache=True)  # calls h_min_nb (cached and keyed as there)
def h_min_many_nb(xs, ys, geo):  # pragma: no cover - compiled
    """:func:`h_min_nb` over arrays of positions, m."""
    out = np.empty(xs.shape[0])
    for i in range(xs.shape[0]):
        out[i] = h_min_nb(xs[i], ys[i], geo)
    return out
