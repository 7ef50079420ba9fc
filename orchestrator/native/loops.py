"""The compiled RK4 loops of the coupled system (numba, built on first use).

Two loop kinds over the gear kernels (``gearpair.dynamics.forcing`` / ``rhs_forced``) and two numba
damper evaluators ``fn(x, y, vx, vy, data) -> (Fx, Fy)``:

- the state loop (:func:`integrate_with_forces`): RK4 of the 16-state system (24 states with the
  series support, ``gearpair.series``) with both dampers evaluated at every stage;
- the Benettin loop (:func:`benettin`): the state and one tangent vector of the variational
  equation, for the largest Lyapunov exponent.

Both take their RK4 stage of the state from one function (``state_stage``), so the arithmetic of
a step is written once. Per step: 4 stage states written in place (no allocation), 8 damper
evaluations (two per stage, forces only), 3 trig sets (the two mid-step stages share
``t + dt/2``). When a damper offers no numba evaluator, the state loop falls back to
``gearpair.integrate`` with a Python force callback (the same arithmetic at Python speed).

The series support has its own pair of loops, compiled from the same source with the series stage
(``gearpair.series.rhs_series_forced`` / ``jvp_series_forced``), 24 states and the dampers at the
journal coordinates; the parallel loops are compiled exactly as before (the parallel topology stays bit
for bit).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["FD_STEP", "benettin", "integrate_system", "integrate_with_forces"]

#: Relative step of the forward difference of the damper force along the tangent (compiled Benettin):
#: truncation ~1e-7 relative, round-off ~1e-16 / 1e-7 ~ 1e-9 relative (well below the halves' error).
FD_STEP = 1e-7

_KERNELS: dict[bool, tuple[Any, Any]] = {}


def _build_kernels(series: bool = False) -> tuple[Any, Any]:
    """Compile the state loop and the Benettin loop (one shared state stage) of one topology."""
    import numba
    from gearpair.dynamics import forcing, jvp_forced, rhs_forced
    from gearpair.series import jvp_series_forced, rhs_series_forced

    if series:
        N = 24
        px, py, pvx, pvy = 16, 17, 20, 21
        gx, gy, gvx, gvy = 18, 19, 22, 23
        body_rhs, body_jvp = rhs_series_forced, jvp_series_forced
    else:
        N = 16
        px, py, pvx, pvy = 0, 1, 8, 9
        gx, gy, gvx, gvy = 4, 5, 12, 13
        body_rhs, body_jvp = rhs_forced, jvp_forced

    @numba.njit(cache=False, inline="always")
    def state_stage(ys, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k):
        """One RK4 stage of the state: damper forces at ``ys``, then ``k = f(ys)``; returns the forces."""
        f0, f1 = fp(ys[px], ys[py], ys[pvx], ys[pvy], dp)
        f2, f3 = fg(ys[gx], ys[gy], ys[gvx], ys[gvy], dg)
        body_rhs(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
        return f0, f1, f2, f3

    @numba.njit(cache=False)
    def loop(t0, y0, dt, n_steps, record_every, p, fp, dp, fg, dg):
        # The damper forces at a recorded state are the first-stage forces of the next step (the
        # stage state is the recorded state): recording them costs one extra pair of evaluations
        # per call, for the last record.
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
            kh, en, den, cp, sp, cg, sg = forcing(t, p)
            f0, f1, f2, f3 = state_stage(y, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k1)
            if k % record_every == 0:
                j = k // record_every
                Fs[j, 0], Fs[j, 1], Fs[j, 2], Fs[j, 3] = f0, f1, f2, f3
            for i in range(N):
                tmp[i] = y[i] + h2 * k1[i]
            kh, en, den, cp, sp, cg, sg = forcing(t + h2, p)
            state_stage(tmp, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k2)
            for i in range(N):
                tmp[i] = y[i] + h2 * k2[i]
            state_stage(tmp, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k3)
            for i in range(N):
                tmp[i] = y[i] + dt * k3[i]
            kh, en, den, cp, sp, cg, sg = forcing(t + dt, p)
            state_stage(tmp, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k4)
            for i in range(N):
                y[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if (k + 1) % record_every == 0 and r < n_rec:
                ts[r] = t0 + (k + 1) * dt
                ys[r] = y
                r += 1
        if r == n_rec and (r - 1) * record_every == n_steps:  # the last record: after the last step
            Fs[r - 1, 0], Fs[r - 1, 1] = fp(y[px], y[py], y[pvx], y[pvy], dp)
            Fs[r - 1, 2], Fs[r - 1, 3] = fg(y[gx], y[gy], y[gvx], y[gvy], dg)
        return ts[:r], ys[:r], Fs[:r]

    @numba.njit(cache=False, inline="always")
    def dforce(fn, data, x, y, vx, vy, f0, f1, wx, wy, wvx, wvy):
        """Forward difference of one damper's force along the tangent ``(wx, wy, wvx, wvy)``."""
        sx = max(math.hypot(x, y), 1e-7)
        sv = max(math.hypot(vx, vy), 1e-4)
        a = max(math.hypot(wx, wy) / sx, math.hypot(wvx, wvy) / sv)
        if a == 0.0:
            return 0.0, 0.0
        h = FD_STEP / a
        g0, g1 = fn(x + h * wx, y + h * wy, vx + h * wvx, vy + h * wvy, data)
        return (g0 - f0) / h, (g1 - f1) / h

    @numba.njit(cache=False, inline="always")
    def tangent_stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k, l):
        """One RK4 stage of state and tangent: ``k = f(ys)``, ``l = J_gear vs + M^-1 dF(vs)``."""
        f0, f1, f2, f3 = state_stage(ys, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k)
        d0, d1 = dforce(fp, dp, ys[px], ys[py], ys[pvx], ys[pvy], f0, f1, vs[px], vs[py], vs[pvx], vs[pvy])
        d2, d3 = dforce(fg, dg, ys[gx], ys[gy], ys[gvx], ys[gvy], f2, f3, vs[gx], vs[gy], vs[gvx], vs[gvy])
        body_jvp(ys, vs, d0, d1, d2, d3, p, kh, en, l)

    @numba.njit(cache=False)
    def benettin_loop(t0, y0, v0, dt, n_blocks, renorm_every, p, fp, dp, fg, dg, P):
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
                kh, en, den, cp, sp, cg, sg = forcing(t, p)
                tangent_stage(y, v, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k1, l1)
                for i in range(N):
                    ys[i] = y[i] + h2 * k1[i]
                    vs[i] = v[i] + h2 * l1[i]
                kh, en, den, cp, sp, cg, sg = forcing(t + h2, p)
                tangent_stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k2, l2)
                for i in range(N):
                    ys[i] = y[i] + h2 * k2[i]
                    vs[i] = v[i] + h2 * l2[i]
                tangent_stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k3, l3)
                for i in range(N):
                    ys[i] = y[i] + dt * k3[i]
                    vs[i] = v[i] + dt * l3[i]
                kh, en, den, cp, sp, cg, sg = forcing(t + dt, p)
                tangent_stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k4, l4)
                for i in range(N):
                    y[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                    v[i] += h6 * (l1[i] + 2.0 * l2[i] + 2.0 * l3[i] + l4[i])
            v = P @ v
            nv = math.sqrt(np.sum(v * v))
            logs[b] = math.log(nv)
            v /= nv
        return y, logs

    return loop, benettin_loop


def _kernels(series: bool = False) -> tuple[Any, Any]:
    if series not in _KERNELS:
        _KERNELS[series] = _build_kernels(series)
    return _KERNELS[series]


def integrate_with_forces(
    system: Any, t0: float, y0: np.ndarray, dt: float, n_steps: int, record_every: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, str]:
    """RK4 of a :class:`~gearcosim.native.system.CoupledSystem`, damper at every stage.

    Parameters
    ----------
    system : CoupledSystem
    t0 : float
        Start time (s).
    y0 : ndarray (n_state,)
        Start state (SI; 16 entries, 24 with the series support).
    dt : float
        Step (s).
    n_steps : int
        Number of steps.
    record_every : int
        Keep every k-th step (the start state first).

    Returns
    -------
    t, y, F, path
        Times (s), states, the damper forces ``[Fpx, Fpy, Fgx, Fgy]`` (N) at the recorded states
        (None on the callback path, where they are not computed), and ``"compiled"`` or
        ``"callback"``.
    """
    hooks = system.compiled_dampers()
    if hooks is not None:
        loop, _ = _kernels(bool(system.pair.series))
        t, y, F = loop(
            float(t0),
            np.asarray(y0, float),
            float(dt),
            int(n_steps),
            int(record_every),
            system.pair.packed,
            *hooks,
        )
        return t, y, F, "compiled"
    from gearpair import integrate

    t, y = integrate(system.pair, t0, y0, dt, n_steps, force_fn=system.forces, record_every=record_every)
    return t, y, None, "callback"


def integrate_system(
    system: Any, t0: float, y0: np.ndarray, dt: float, n_steps: int, record_every: int = 1
) -> tuple[np.ndarray, np.ndarray, str]:
    """:func:`integrate_with_forces` without the forces; returns ``(t, y, path)``."""
    t, y, _, path = integrate_with_forces(system, t0, y0, dt, n_steps, record_every)
    return t, y, path


def benettin(
    system: Any,
    hooks: tuple[Any, Any, Any, Any],
    t0: float,
    y0: np.ndarray,
    v0: np.ndarray,
    dt: float,
    n_blocks: int,
    renorm_every: int,
    projector: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Compiled Benettin run: state and tangent by RK4, renormalised every ``renorm_every`` steps.

    The tangent takes the same stages as the state, of the variational equation
    ``v' = J_gear v + M^-1 dF(v)``: ``J_gear v`` by ``gearpair.dynamics.jvp_forced`` (analytic,
    piecewise in the backlash), ``dF(v)`` by one forward difference of each damper along the journal
    part of ``v`` (step :data:`FD_STEP` of ``max(|e|, 0.1 um)`` in position and of
    ``max(|v|, 0.1 mm/s)`` in velocity, whichever binds), from the force the state stage already
    computed. ``projector`` (n_state x n_state) is applied at every renormalisation.

    Returns
    -------
    y, logs
        Final state and the log of the tangent growth over each block.
    """
    _, loop = _kernels(bool(system.pair.series))
    return loop(
        float(t0), y0, v0, float(dt), int(n_blocks), int(renorm_every), system.pair.packed, *hooks, projector
    )
