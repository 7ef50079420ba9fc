"""The compiled kernels of the native engine: module-level numba functions, cached on disk.

Three loops over the gear kernels (``gearpair.dynamics`` / ``gearpair.series``) and the two dampers'
force evaluators, all from one RK4 stage of the state (:func:`state_stage`):

- :func:`state_loop`: RK4 of the coupled system (16 states, 24 with the series support), both dampers
  evaluated at every stage, the states and damper forces recorded;
- :func:`benettin_loop`: the state and one tangent vector of the variational equation, renormalised
  every block (the largest Lyapunov exponent);
- :func:`monodromy_loop`: the state and any number of tangent vectors at once (the monodromy matrix of
  a periodic orbit), optionally with the backlash switching located inside the steps (parallel
  support only).

**Arguments, grouped.** Every loop takes the same four groups, each a fixed numba type so that one
compiled version serves every call and is stored on disk (``cache=True``):

- ``model = (p, lay, dp, dg)``: the gear's packed parameters (float64, :mod:`gearpair.layout`), the
  state layout (int64, the ``L_*`` indices below, from :func:`state_layout`) and each damper's data
  array (float64);
- ``clock``: float64 ``[t0, dt]`` (``CLOCK_T0``, ``CLOCK_DT``: start time and step, s);
- ``counts``: int64 ``[steps, every]`` (``COUNT_*``: the number of steps or blocks, then the record
  interval, the steps per block or the switch-locating flag);
- ``fp, fg``: the force evaluators of the pinion and gear dampers, ``fn(x, y, vx, vy, data) -> (Fx,
  Fy)``, or None for the surrogate's ``ersfd.surrogate_nb.eval_forces_nb``.

Why arrays and tuples of arrays, not numba structured arrays or jitclasses: arrays and tuples of arrays
are the types numba caches and passes without boxing; a jitclass cannot be cached, and a record would
mix the int64 layout into the float64 parameters that the gear kernels index by the ``P_*`` constants.
Why the evaluators stay two separate arguments (and None for the surrogate): a numba function type is
the function object of one process, so code that receives a function, as an argument or inside a
tuple, is never found in the disk cache again (and a tuple of functions turns them into experimental
first-class function pointers). The surrogate's evaluator is therefore bound at compile time
(:func:`damper_force` on ``None``); any other evaluator is passed as a function, to the same kernels
compiled without the disk cache (``*_ANY``; every helper that receives an evaluator is inlined or
uncached, so no cached function is ever compiled for a function type).

**The cache follows the sources.** numba checks only a cached function's own file; these kernels also
carry ``gearpair``'s and ``ersfd``'s compiled code, so the disk cache of this module is keyed by the
content of both packages as well (:func:`gearcosim.native.kernel_cache.watch_sources`): an edit of an
equation compiles the kernels again instead of running old code.

The arithmetic is that of the factory-built loops this module replaced, operation for operation (the
pinned results are unchanged bit for bit): 4 stage states written in place per step (no allocation),
8 damper evaluations (two per stage), 3 trig sets (the two mid-step stages share ``t + dt/2``).
"""

from __future__ import annotations

import math

import ersfd
import gearpair
import numba
import numpy as np
from ersfd.ring_nb import RING_N, ring_rate_nb
from ersfd.surrogate_nb import eval_forces_nb
from gearcosim.native.kernel_cache import watch_sources
from gearpair.dynamics import forcing, jvp_forced, rhs_forced
from gearpair.layout import N_DOF, N_PARALLEL, P_BC, P_G, P_MINV
from gearpair.mesh import backlash, backlash_slope
from gearpair.series import jvp_series_forced, rhs_series_forced
from numba import types
from numba.extending import overload

__all__ = [
    "BENETTIN_LOOP_ANY",
    "CLOCK_DT",
    "CLOCK_T0",
    "COUNT_EVERY",
    "COUNT_STEPS",
    "FD_STEP",
    "L_G",
    "L_LEN",
    "L_N",
    "L_P",
    "L_RING_G",
    "L_RING_P",
    "L_SERIES",
    "MONODROMY_LOOP_ANY",
    "STATE_LOOP_ANY",
    "benettin_loop",
    "damper_force",
    "evaluator",
    "monodromy_loop",
    "ring_state_loop",
    "state_layout",
    "state_loop",
]

#: Relative step of the forward difference of the damper force along a tangent (Benettin, monodromy):
#: truncation ~1e-7 relative, round-off ~1e-16 / 1e-7 ~ 1e-9 relative (well below the halves' error).
FD_STEP = 1e-7

# The state layout array (int64), built by state_layout from gearpair.layout's description.
L_N = 0  # number of states: 16 (parallel), 24 (series)
L_SERIES = 1  # 1 with the series support (its right-hand side and tangent), else 0
L_P = 2  # 4 entries: the state indices of x, y, vx, vy of the pinion damper's journal
L_G = 6  # 4 entries: the same for the gear damper's journal
L_RING_P = 10  # start of the pinion damper's own state (its elastic ring) in the state, -1: none
L_RING_G = 11  # the same for the gear damper
L_LEN = 12

# The clock (float64 array).
CLOCK_T0 = 0  # start time (s)
CLOCK_DT = 1  # step (s)

# The counts (int64 array).
COUNT_STEPS = 0  # steps (state and monodromy loops) or blocks (Benettin)
COUNT_EVERY = 1  # record every k-th step (state) / steps per block (Benettin) / 1: locate switches

# Every cached function below compiles in gearpair's and ersfd's code: key the cache by their sources.
watch_sources(__file__, [gearpair.__path__[0], ersfd.__path__[0]])


def state_layout(
    n_state: int,
    journal_p: tuple[int, ...],
    journal_g: tuple[int, ...],
    rings: tuple[int, int] = (-1, -1),
) -> np.ndarray:
    """The state layout array of the kernels (int64, the ``L_*`` indices).

    Parameters
    ----------
    n_state : int
        16 (parallel support) or 24 (series), ``gearpair.layout.N_PARALLEL`` / ``N_SERIES``.
    journal_p, journal_g : tuple of 4 int
        The state indices of each damper's journal motion (x, y, vx, vy), ``gearpair.JOURNAL_INDEX``.
    rings : tuple of 2 int
        Where each damper's own state starts in the state (an elastic ring's, after the gear pair's
        16 or 24 states: ``CoupledSystem.ring_p`` / ``ring_g``), -1 for a damper without state.

    Returns
    -------
    ndarray (L_LEN,), int64
    """
    lay = np.zeros(L_LEN, dtype=np.int64)
    lay[L_N] = n_state
    n_gear = min(n_state, *(r for r in rings if r >= 0)) if any(r >= 0 for r in rings) else n_state
    lay[L_SERIES] = int(n_gear != N_PARALLEL)
    lay[L_P : L_P + 4] = journal_p
    lay[L_G : L_G + 4] = journal_g
    lay[L_RING_P], lay[L_RING_G] = rings
    return lay


def evaluator(fn: object) -> object:
    """The kernels' argument for a damper evaluator: None for the surrogate's (bound at compile time,
    so the kernels are cached), the function itself otherwise."""
    return None if fn is eval_forces_nb else fn


def damper_force(fn, data, x, y, vx, vy):  # pragma: no cover - compiled through the overload below
    """Force ``(Fx, Fy)`` (N) of a damper at journal position ``x, y`` (m) and velocity ``vx, vy``
    (m/s): the surrogate's ``eval_forces_nb`` for ``fn`` None, else ``fn(x, y, vx, vy, data)``."""
    if fn is None:
        return eval_forces_nb(x, y, vx, vy, data)
    return fn(x, y, vx, vy, data)


@overload(damper_force, inline="always")
def _damper_force(fn, data, x, y, vx, vy):  # pragma: no cover - numba typing
    if isinstance(fn, types.NoneType):
        return lambda fn, data, x, y, vx, vy: eval_forces_nb(x, y, vx, vy, data)
    return lambda fn, data, x, y, vx, vy: fn(x, y, vx, vy, data)


@numba.njit(cache=False, inline="always")
def journal_of(ys, lay, at):  # pragma: no cover - compiled
    """``(x, y, vx, vy)`` of the journal whose indices start at ``lay[at]`` (``L_P`` or ``L_G``)."""
    return ys[lay[at]], ys[lay[at + 1]], ys[lay[at + 2]], ys[lay[at + 3]]


@numba.njit(cache=False, inline="always")
def journal_force(ys, lay, at, fn, data):  # pragma: no cover - compiled
    """The force ``(Fx, Fy)`` (N) of the damper on the journal ``at`` (``L_P`` or ``L_G``) at ``ys``."""
    x, y, vx, vy = journal_of(ys, lay, at)
    return damper_force(fn, data, x, y, vx, vy)


@numba.njit(cache=False, inline="always")
def state_stage(ys, tf, model, fp, fg, k):  # pragma: no cover - compiled
    """One RK4 stage of the state: damper forces at ``ys``, then ``k = f(ys)``; returns the forces.

    ``tf`` is ``gearpair.dynamics.forcing`` at the stage time (the 7 time-dependent terms).
    """
    p, lay, dp, dg = model
    kh, en, den, cp, sp, cg, sg = tf
    f0, f1 = journal_force(ys, lay, L_P, fp, dp)
    f2, f3 = journal_force(ys, lay, L_G, fg, dg)
    if lay[L_SERIES]:
        rhs_series_forced(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
    else:
        rhs_forced(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
    return f0, f1, f2, f3


@numba.njit(cache=True)
def state_loop(y0, clock, counts, model, fp, fg):  # pragma: no cover - compiled
    """RK4 of the coupled system with both dampers at every stage; returns ``(t, y, F)`` records.

    ``counts = [n_steps, record_every]``. The damper forces at a recorded state are the first-stage
    forces of the next step (the stage state is the recorded state): recording them costs one extra
    pair of evaluations per call, for the last record.
    """
    p, lay, dp, dg = model
    N = lay[L_N]
    t0, dt = clock[CLOCK_T0], clock[CLOCK_DT]
    n_steps, record_every = counts[COUNT_STEPS], counts[COUNT_EVERY]
    n_rec = n_steps // record_every + 1
    ts = np.empty(n_rec)
    ys = np.empty((n_rec, N))
    Fs = np.empty((n_rec, 4))
    y = y0.copy()
    k1, k2, k3, k4, tmp = np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    h2 = 0.5 * dt
    h6 = dt / 6.0
    ts[0] = t0
    ys[0] = y
    r = 1
    for k in range(n_steps):
        t = t0 + k * dt
        f0, f1, f2, f3 = state_stage(y, forcing(t, p), model, fp, fg, k1)
        if k % record_every == 0:
            j = k // record_every
            Fs[j, 0], Fs[j, 1], Fs[j, 2], Fs[j, 3] = f0, f1, f2, f3
        for i in range(N):
            tmp[i] = y[i] + h2 * k1[i]
        tf = forcing(t + h2, p)
        state_stage(tmp, tf, model, fp, fg, k2)
        for i in range(N):
            tmp[i] = y[i] + h2 * k2[i]
        state_stage(tmp, tf, model, fp, fg, k3)
        for i in range(N):
            tmp[i] = y[i] + dt * k3[i]
        state_stage(tmp, forcing(t + dt, p), model, fp, fg, k4)
        for i in range(N):
            y[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if (k + 1) % record_every == 0 and r < n_rec:
            ts[r] = t0 + (k + 1) * dt
            ys[r] = y
            r += 1
    if r == n_rec and (r - 1) * record_every == n_steps:  # the last record: after the last step
        Fs[r - 1, 0], Fs[r - 1, 1] = journal_force(y, lay, L_P, fp, dp)
        Fs[r - 1, 2], Fs[r - 1, 3] = journal_force(y, lay, L_G, fg, dg)
    return ts[:r], ys[:r], Fs[:r]


# ------------------------------------------------------------------------------------ Benettin loop
@numba.njit(cache=False, inline="always")
def dforce(fn, data, u, f, w):  # pragma: no cover - compiled
    """Forward difference of one damper's force ``f = (Fx, Fy)`` at journal motion ``u = (x, y, vx,
    vy)`` along the tangent ``w`` (the same four components)."""
    x, y, vx, vy = u
    wx, wy, wvx, wvy = w
    sx = max(math.hypot(x, y), 1e-7)
    sv = max(math.hypot(vx, vy), 1e-4)
    a = max(math.hypot(wx, wy) / sx, math.hypot(wvx, wvy) / sv)
    if a == 0.0:
        return 0.0, 0.0
    h = FD_STEP / a
    g0, g1 = damper_force(fn, data, x + h * wx, y + h * wy, vx + h * wvx, vy + h * wvy)
    return (g0 - f[0]) / h, (g1 - f[1]) / h


@numba.njit(cache=False, inline="always")
def tangent_stage(ys, vs, tf, model, fp, fg, k, l):  # pragma: no cover - compiled
    """One RK4 stage of state and tangent: ``k = f(ys)``, ``l = J_gear vs + M^-1 dF(vs)``."""
    p, lay, dp, dg = model
    f0, f1, f2, f3 = state_stage(ys, tf, model, fp, fg, k)
    d0, d1 = dforce(fp, dp, journal_of(ys, lay, L_P), (f0, f1), journal_of(vs, lay, L_P))
    d2, d3 = dforce(fg, dg, journal_of(ys, lay, L_G), (f2, f3), journal_of(vs, lay, L_G))
    if lay[L_SERIES]:
        jvp_series_forced(ys, vs, d0, d1, d2, d3, p, tf[0], tf[1], l)
    else:
        jvp_forced(ys, vs, d0, d1, d2, d3, p, tf[0], tf[1], l)


@numba.njit(cache=True)
def benettin_loop(y0, v0, P, clock, counts, model, fp, fg):  # pragma: no cover - compiled
    """State and tangent by RK4, the tangent projected by ``P`` and renormalised every block.

    ``counts = [n_blocks, renorm_every]``; returns the final state and the log growth of each block.
    """
    p, lay = model[0], model[1]
    N = lay[L_N]
    t0, dt = clock[CLOCK_T0], clock[CLOCK_DT]
    n_blocks, renorm_every = counts[COUNT_STEPS], counts[COUNT_EVERY]
    y = y0.copy()
    v = P @ v0
    v /= math.sqrt(np.sum(v * v))
    k1, k2, k3, k4 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    l1, l2, l3, l4 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    ys, vs = np.empty(N), np.empty(N)
    logs = np.zeros(n_blocks)
    h2 = 0.5 * dt
    h6 = dt / 6.0
    for b in range(n_blocks):
        for s in range(renorm_every):
            t = t0 + (b * renorm_every + s) * dt
            tangent_stage(y, v, forcing(t, p), model, fp, fg, k1, l1)
            for i in range(N):
                ys[i] = y[i] + h2 * k1[i]
                vs[i] = v[i] + h2 * l1[i]
            tf = forcing(t + h2, p)
            tangent_stage(ys, vs, tf, model, fp, fg, k2, l2)
            for i in range(N):
                ys[i] = y[i] + h2 * k2[i]
                vs[i] = v[i] + h2 * l2[i]
            tangent_stage(ys, vs, tf, model, fp, fg, k3, l3)
            for i in range(N):
                ys[i] = y[i] + dt * k3[i]
                vs[i] = v[i] + dt * l3[i]
            tangent_stage(ys, vs, forcing(t + dt, p), model, fp, fg, k4, l4)
            for i in range(N):
                y[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                v[i] += h6 * (l1[i] + 2.0 * l2[i] + 2.0 * l3[i] + l4[i])
        v = P @ v
        nv = math.sqrt(np.sum(v * v))
        logs[b] = math.log(nv)
        v /= nv
    return y, logs


# ----------------------------------------------------------------------------------- monodromy loop
@numba.njit(cache=False, inline="always")
def damper_jacobian(fn, data, u, f, J):  # pragma: no cover - compiled
    """d(Fx, Fy)/d(x, y, vx, vy) (2 x 4) into J by forward differences from the stage's forces ``f``
    at journal motion ``u = (x, y, vx, vy)``."""
    x, y, vx, vy = u
    f0, f1 = f
    hx = FD_STEP * max(math.hypot(x, y), 1e-7)
    hv = FD_STEP * max(math.hypot(vx, vy), 1e-4)
    g0, g1 = damper_force(fn, data, x + hx, y, vx, vy)
    J[0, 0], J[1, 0] = (g0 - f0) / hx, (g1 - f1) / hx
    g0, g1 = damper_force(fn, data, x, y + hx, vx, vy)
    J[0, 1], J[1, 1] = (g0 - f0) / hx, (g1 - f1) / hx
    g0, g1 = damper_force(fn, data, x, y, vx + hv, vy)
    J[0, 2], J[1, 2] = (g0 - f0) / hv, (g1 - f1) / hv
    g0, g1 = damper_force(fn, data, x, y, vx, vy + hv)
    J[0, 3], J[1, 3] = (g0 - f0) / hv, (g1 - f1) / hv


@numba.njit(cache=False, inline="always")
def journal_dot(J, row, v, lay, at):  # pragma: no cover - compiled
    """``J[row] . (v_x, v_y, v_vx, v_vy)`` of the journal ``at``: a damper force increment (N)."""
    return (
        J[row, 0] * v[lay[at]]
        + J[row, 1] * v[lay[at + 1]]
        + J[row, 2] * v[lay[at + 2]]
        + J[row, 3] * v[lay[at + 3]]
    )


@numba.njit(cache=False, inline="always")
def contact_mode_correction(ys, Vs, mode, tf, p, k, L):  # pragma: no cover - compiled
    """Hold the mesh in contact ``mode`` (-1 / 0 / +1: back flank / inside the backlash / drive flank):
    that piece's force and slope extended across the switch, in ``k`` and the tangent rows ``L``."""
    kh, en = tf[0], tf[1]
    bc = p[P_BC]
    lam = -en
    for i in range(N_DOF):
        lam += p[P_G + i] * ys[i]
    piece = lam - bc if mode == 1 else (lam + bc if mode == -1 else 0.0)
    dfn = kh * (piece - backlash(lam, bc))
    if dfn != 0.0:
        for i in range(N_DOF):
            k[N_DOF + i] -= p[P_G + i] * dfn * p[P_MINV + i]
    dslope = (0.0 if mode == 0 else 1.0) - backlash_slope(lam, bc)
    if dslope != 0.0:
        for j in range(Vs.shape[0]):
            dl = 0.0
            for i in range(N_DOF):
                dl += p[P_G + i] * Vs[j, i]
            c = kh * dslope * dl
            for i in range(N_DOF):
                L[j, N_DOF + i] -= p[P_G + i] * c * p[P_MINV + i]


@numba.njit(cache=False)  # not inlined: compiled once (compile time), into the cached loop's code
def rows_stage(src, mode, tf, dst, jac, model, fp, fg):  # pragma: no cover - compiled
    """One RK4 stage of the state and of every tangent row: ``dst = (k, L)`` from ``src = (ys, Vs)``,
    ``L[j] = J(ys) Vs[j]``; ``jac = (Jp, Jg)`` the damper Jacobians' scratch.

    ``mode`` 2: the mesh force as the model has it (plain RK4); -1 / 0 / +1: the mesh contact held
    in that mode (:func:`contact_mode_correction`, the sub-steps of a located switching).
    """
    ys, Vs = src
    k, L = dst
    Jp, Jg = jac
    p, lay, dp, dg = model
    f0, f1, f2, f3 = state_stage(ys, tf, model, fp, fg, k)
    m = Vs.shape[0]
    if m:
        damper_jacobian(fp, dp, journal_of(ys, lay, L_P), (f0, f1), Jp)
        damper_jacobian(fg, dg, journal_of(ys, lay, L_G), (f2, f3), Jg)
    for j in range(m):
        v = Vs[j]
        d0 = journal_dot(Jp, 0, v, lay, L_P)
        d1 = journal_dot(Jp, 1, v, lay, L_P)
        d2 = journal_dot(Jg, 0, v, lay, L_G)
        d3 = journal_dot(Jg, 1, v, lay, L_G)
        jvp_forced(ys, v, d0, d1, d2, d3, p, tf[0], tf[1], L[j])
    if mode != 2:
        contact_mode_correction(ys, Vs, mode, tf, p, k, L)


@numba.njit(cache=False)  # not inlined: compiled once (compile time), into the cached loop's code
def rk4(span, mode, src, dst, work, model, fp, fg):  # pragma: no cover - compiled
    """One RK4 step of size ``span[1]`` from ``span[0]`` and ``src = (y, V)`` into ``dst = (yo, Vo)``.

    ``work``: the scratch arrays ``(k1, k2, k3, k4, tmp, L1, L2, L3, L4, Vt, Jp, Jg)`` of
    :func:`rk4_work`. The state arithmetic is the state loop's.
    """
    t, h = span
    y, V = src
    yo, Vo = dst
    k1, k2, k3, k4, tmp, L1, L2, L3, L4, Vt, Jp, Jg = work
    p = model[0]
    n = y.shape[0]
    m = V.shape[0]
    h2 = 0.5 * h
    h6 = h / 6.0
    rows_stage((y, V), mode, forcing(t, p), (k1, L1), (Jp, Jg), model, fp, fg)
    for i in range(n):
        tmp[i] = y[i] + h2 * k1[i]
        for j in range(m):
            Vt[j, i] = V[j, i] + h2 * L1[j, i]
    tf = forcing(t + h2, p)
    rows_stage((tmp, Vt), mode, tf, (k2, L2), (Jp, Jg), model, fp, fg)
    for i in range(n):
        tmp[i] = y[i] + h2 * k2[i]
        for j in range(m):
            Vt[j, i] = V[j, i] + h2 * L2[j, i]
    rows_stage((tmp, Vt), mode, tf, (k3, L3), (Jp, Jg), model, fp, fg)
    for i in range(n):
        tmp[i] = y[i] + h * k3[i]
        for j in range(m):
            Vt[j, i] = V[j, i] + h * L3[j, i]
    rows_stage((tmp, Vt), mode, forcing(t + h, p), (k4, L4), (Jp, Jg), model, fp, fg)
    for i in range(n):
        yo[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for j in range(m):
            Vo[j, i] = V[j, i] + h6 * (L1[j, i] + 2.0 * L2[j, i] + 2.0 * L3[j, i] + L4[j, i])


@numba.njit(cache=False, inline="always")
def rk4_work(n, m):  # pragma: no cover - compiled
    """Scratch arrays of :func:`rk4` for n states and m tangent rows."""
    k = (np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n))
    L = (np.empty((m, n)), np.empty((m, n)), np.empty((m, n)), np.empty((m, n)), np.empty((m, n)))
    return k + L + (np.empty((2, 4)), np.empty((2, 4)))


@numba.njit(cache=False, inline="always")
def mesh_lam(t, y, p):  # pragma: no cover - compiled
    """The mesh's dynamic transmission error at (t, y) (m), ``g . q - e_n(t)``."""
    en = forcing(t, p)[1]
    lam = -en
    for i in range(N_DOF):
        lam += p[P_G + i] * y[i]
    return lam


@numba.njit(cache=False, inline="always")
def mode_of(lam, bc):  # pragma: no cover - compiled
    """The contact mode of a DTE ``lam`` (m) with half backlash ``bc``: +1 / 0 / -1."""
    return 1 if lam > bc else (-1 if lam < -bc else 0)


@numba.njit(cache=False)
def switch_fraction(seg, mc, bracket, scratch, work, model, fp, fg):  # pragma: no cover - compiled
    """The fraction of the sub-step ``seg = (tc, hrem)`` at which the DTE crosses ``b`` (Illinois).

    ``bracket = (b, glo, ghi)``: the level and the DTE minus it at both ends; ``scratch = (yc, ye, none,
    n0)``: the sub-step's start state, the state-only sub-step's output and two empty tangent arrays.
    State-only sub-steps in mode ``mc``, to ``1e-13 b_c`` or 60 iterations.
    """
    tc, hrem = seg
    b, glo, ghi = bracket
    yc, ye, none, n0 = scratch
    p = model[0]
    bc = p[P_BC]
    lo, hi = 0.0, 1.0
    th, side = 0.5, 0
    for _it in range(60):
        th = (lo * ghi - hi * glo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        if not lo < th < hi:
            th = 0.5 * (lo + hi)
        rk4((tc, th * hrem), mc, (yc, none), (ye, n0), work, model, fp, fg)
        g = mesh_lam(tc + th * hrem, ye, p) - b
        if g == 0.0 or hi - lo <= 1e-14:
            break
        if (g > 0.0) == (glo > 0.0):
            lo, glo = th, g
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = th, g
            if side == 1:
                glo *= 0.5
            side = 1
        if abs(g) <= 1e-13 * bc:
            break
    return th


@numba.njit(cache=False)
def located_step(span, src, dst, scratch, work, model, fp, fg):  # pragma: no cover - compiled
    """One step ``span = (t, dt)`` from ``src = (y, V)`` into ``dst = (ya, Va)``, split where the mesh's
    contact mode changes (each sub-step in one mode); returns the number of switchings located.

    ``scratch = (yc, Vc, ye, Ve, none, n0)``.
    """
    t, dt = span
    y, V = src
    ya, Va = dst
    yc, Vc, ye, Ve, none, n0 = scratch
    p = model[0]
    bc = p[P_BC]
    n_events = 0
    tc, hrem = t, dt
    yc[:] = y
    Vc[:, :] = V
    mc = mode_of(mesh_lam(t, y, p), bc)
    for _ in range(8):
        rk4((tc, hrem), mc, (yc, Vc), (ya, Va), work, model, fp, fg)
        m1 = mode_of(mesh_lam(tc + hrem, ya, p), bc)
        if m1 == mc:
            break
        b = bc if (mc == 1 or (mc == 0 and m1 == 1)) else -bc
        glo = mesh_lam(tc, yc, p) - b
        ghi = mesh_lam(tc + hrem, ya, p) - b
        th = switch_fraction((tc, hrem), mc, (b, glo, ghi), (yc, ye, none, n0), work, model, fp, fg)
        rk4((tc, th * hrem), mc, (yc, Vc), (ye, Ve), work, model, fp, fg)
        n_events += 1
        if b > 0.0:
            mc = 0 if mc == 1 else 1
        else:
            mc = 0 if mc == -1 else -1
        tc += th * hrem
        hrem -= th * hrem
        yc[:] = ye
        Vc[:, :] = Ve
    return n_events


@numba.njit(cache=True)
def monodromy_loop(y0, V0, clock, counts, model, fp, fg):  # pragma: no cover - compiled
    """The state and the tangent rows ``V0`` by RK4 (parallel support): ``(ys, V, n_switches)``.

    ``counts = [n_steps, locate]``: with ``locate`` 1 each step is split at the backlash switching
    (:func:`located_step`).
    """
    m = V0.shape[0]
    n = y0.shape[0]
    t0, dt = clock[CLOCK_T0], clock[CLOCK_DT]
    n_steps, locate = counts[COUNT_STEPS], counts[COUNT_EVERY] != 0
    y = y0.copy()
    V = V0.copy()
    ys = np.empty((n_steps + 1, n))
    ys[0] = y
    work = rk4_work(n, m)
    ya, yc, ye = np.empty(n), np.empty(n), np.empty(n)
    Va, Vc, Ve = np.empty((m, n)), np.empty((m, n)), np.empty((m, n))
    scratch = (yc, Vc, ye, Ve, np.empty((0, n)), np.empty((0, n)))
    n_events = 0
    for k in range(n_steps):
        t = t0 + k * dt
        if locate:
            n_events += located_step((t, dt), (y, V), (ya, Va), scratch, work, model, fp, fg)
        else:
            rk4((t, dt), 2, (y, V), (ya, Va), work, model, fp, fg)
        y[:] = ya
        V[:, :] = Va
        ys[k + 1] = y
    return ys, V, n_events


# --------------------------------------------------------------------------- elastic-ring state loop
@numba.njit(cache=False, inline="always")
def ring_stage(ys, tf, model, k):  # pragma: no cover - compiled
    """One RK4 stage of a state with both dampers' elastic rings (``model``'s damper data are
    :func:`ersfd.ring_nb.pack` arrays): each ring's rate into its part of ``k``, its force on the
    journal, then the gear pair's ``k``; returns the forces."""
    p, lay, dp, dg = model
    kh, en, den, cp, sp, cg, sg = tf
    a, b = lay[L_RING_P], lay[L_RING_G]
    na, nb = 2 * int(dp[RING_N]), 2 * int(dg[RING_N])
    x, y, vx, vy = journal_of(ys, lay, L_P)
    f0, f1 = ring_rate_nb(x, y, vx, vy, ys[a : a + na], dp, k[a : a + na])
    x, y, vx, vy = journal_of(ys, lay, L_G)
    f2, f3 = ring_rate_nb(x, y, vx, vy, ys[b : b + nb], dg, k[b : b + nb])
    if lay[L_SERIES]:
        rhs_series_forced(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
    else:
        rhs_forced(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
    return f0, f1, f2, f3


@numba.njit(cache=True)
def ring_state_loop(y0, clock, counts, model):  # pragma: no cover - compiled
    """:func:`state_loop` for a state with both dampers' elastic rings (:func:`ring_stage`): RK4 of the
    gear pair and the rings as one ODE; returns ``(t, y, F, failed, y_failed)``: the records (``F`` the
    first-stage forces of the next step, as :func:`state_loop`'s), then -1, or the step at which a
    ring's rate refused its state (:class:`ersfd.ContactError`: the records end before it) and the
    state at that step's start (for the caller to redo it with the ring's own message)."""
    p, lay = model[0], model[1]
    N = lay[L_N]
    t0, dt = clock[CLOCK_T0], clock[CLOCK_DT]
    n_steps, record_every = counts[COUNT_STEPS], counts[COUNT_EVERY]
    n_rec = n_steps // record_every + 1
    ts = np.empty(n_rec)
    ys = np.empty((n_rec, N))
    Fs = np.empty((n_rec, 4))
    y = y0.copy()
    k1, k2, k3, k4, tmp = np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    h2 = 0.5 * dt
    h6 = dt / 6.0
    ts[0] = t0
    ys[0] = y
    r = 1
    failed = -1
    for k in range(n_steps):
        t = t0 + k * dt
        try:
            f0, f1, f2, f3 = ring_stage(y, forcing(t, p), model, k1)
            for i in range(N):
                tmp[i] = y[i] + h2 * k1[i]
            tf = forcing(t + h2, p)
            ring_stage(tmp, tf, model, k2)
            for i in range(N):
                tmp[i] = y[i] + h2 * k2[i]
            ring_stage(tmp, tf, model, k3)
            for i in range(N):
                tmp[i] = y[i] + dt * k3[i]
            ring_stage(tmp, forcing(t + dt, p), model, k4)
        except Exception:  # a ring refused a stage state: stop before this step
            failed = k
            break
        if k % record_every == 0:
            j = k // record_every
            Fs[j, 0], Fs[j, 1], Fs[j, 2], Fs[j, 3] = f0, f1, f2, f3
        for i in range(N):
            y[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if (k + 1) % record_every == 0 and r < n_rec:
            ts[r] = t0 + (k + 1) * dt
            ys[r] = y
            r += 1
    if failed < 0 and r == n_rec and (r - 1) * record_every == n_steps:  # the last record's forces
        try:
            Fs[r - 1, 0], Fs[r - 1, 1], Fs[r - 1, 2], Fs[r - 1, 3] = ring_stage(
                y, forcing(t0 + n_steps * dt, p), model, k1
            )
        except Exception:
            for i in range(4):
                Fs[r - 1, i] = np.nan
    return ts[:r], ys[:r], Fs[:r], failed, y


#: The same loops compiled without the disk cache, for evaluators other than the surrogate's (numba
#: cannot find code compiled for a function argument in its cache again: see the module's doc).
STATE_LOOP_ANY = numba.njit(cache=False)(state_loop.py_func)
BENETTIN_LOOP_ANY = numba.njit(cache=False)(benettin_loop.py_func)
MONODROMY_LOOP_ANY = numba.njit(cache=False)(monodromy_loop.py_func)
