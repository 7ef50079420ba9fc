"""The compiled RK4 loops of the coupled system (numba, built on first use).

Three loop kinds over the gear kernels (``gearpair.dynamics.forcing`` / ``rhs_forced``) and two
numba damper evaluators ``fn(x, y, vx, vy, data) -> (Fx, Fy)``:

- the state loop (:func:`integrate_with_forces`): RK4 of the 16-state system (24 states with the
  series support, ``gearpair.series``) with both dampers evaluated at every stage;
- the Benettin loop (:func:`benettin`): the state and one tangent vector of the variational
  equation, for the largest Lyapunov exponent;
- the monodromy loop (:func:`tangent_flow`): the state and any number of tangent vectors at once
  (16 for the monodromy matrix of a periodic orbit, docs/analysis.md "Continuation").

All take their RK4 stage of the state from one function (``state_stage``), so the arithmetic of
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

__all__ = ["FD_STEP", "benettin", "integrate_system", "integrate_with_forces", "tangent_flow"]

#: Relative step of the forward difference of the damper force along the tangent (compiled Benettin):
#: truncation ~1e-7 relative, round-off ~1e-16 / 1e-7 ~ 1e-9 relative (well below the halves' error).
FD_STEP = 1e-7

_KERNELS: dict[bool, tuple[Any, Any]] = {}
_STAGES: dict[bool, Any] = {}
_MONODROMY: Any = None


def _topology(series: bool) -> tuple[int, tuple[int, ...], tuple[int, ...]]:
    """State size and the (x, y, vx, vy) indices of the pinion and gear journals (the dampers' inputs):
    the bodies themselves in parallel, the journal DOFs of ``gearpair.series`` in series."""
    if series:
        return 24, (16, 17, 20, 21), (18, 19, 22, 23)
    return 16, (0, 1, 8, 9), (4, 5, 12, 13)


def _state_stage(series: bool = False) -> Any:
    """The one RK4 stage of the state of one topology that every loop kind uses (compiled inline into
    each loop)."""
    if series not in _STAGES:
        import numba
        from gearpair.dynamics import rhs_forced
        from gearpair.series import rhs_series_forced

        _, (px, py, pvx, pvy), (gx, gy, gvx, gvy) = _topology(series)
        body_rhs = rhs_series_forced if series else rhs_forced

        @numba.njit(cache=False, inline="always")
        def state_stage(ys, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k):
            """One RK4 stage of the state: damper forces at ``ys``, then ``k = f(ys)``; returns the forces."""
            f0, f1 = fp(ys[px], ys[py], ys[pvx], ys[pvy], dp)
            f2, f3 = fg(ys[gx], ys[gy], ys[gvx], ys[gvy], dg)
            body_rhs(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
            return f0, f1, f2, f3

        _STAGES[series] = state_stage
    return _STAGES[series]


def _build_kernels(series: bool = False) -> tuple[Any, Any]:
    """Compile the state loop and the Benettin loop (one shared state stage) of one topology."""
    import numba
    from gearpair.dynamics import forcing, jvp_forced
    from gearpair.series import jvp_series_forced

    N, (px, py, pvx, pvy), (gx, gy, gvx, gvy) = _topology(series)
    body_jvp = jvp_series_forced if series else jvp_forced
    state_stage = _state_stage(series)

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


def _build_monodromy() -> Any:
    """Compile the monodromy loop: the state and m tangent vectors (rows of V), one shared state stage,
    optionally with the backlash switching located inside the steps."""
    import numba
    from gearpair.dynamics import forcing, jvp_forced
    from gearpair.layout import P_BC, P_G, P_MINV
    from gearpair.mesh import backlash, backlash_slope

    state_stage = _state_stage()

    @numba.njit(cache=False, inline="always")
    def damper_jacobian(fn, data, x, y, vx, vy, f0, f1, J):
        """d(Fx, Fy)/d(x, y, vx, vy) (2 x 4) into J by forward differences from the stage's forces."""
        hx = FD_STEP * max(math.hypot(x, y), 1e-7)
        hv = FD_STEP * max(math.hypot(vx, vy), 1e-4)
        g0, g1 = fn(x + hx, y, vx, vy, data)
        J[0, 0], J[1, 0] = (g0 - f0) / hx, (g1 - f1) / hx
        g0, g1 = fn(x, y + hx, vx, vy, data)
        J[0, 1], J[1, 1] = (g0 - f0) / hx, (g1 - f1) / hx
        g0, g1 = fn(x, y, vx + hv, vy, data)
        J[0, 2], J[1, 2] = (g0 - f0) / hv, (g1 - f1) / hv
        g0, g1 = fn(x, y, vx, vy + hv, data)
        J[0, 3], J[1, 3] = (g0 - f0) / hv, (g1 - f1) / hv

    @numba.njit(cache=False)
    def stage(ys, Vs, mode, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k, L, Jp, Jg):
        """One RK4 stage of the state and of every tangent row of ``Vs`` (``L[j] = J(ys) Vs[j]``).

        ``mode`` 2: the mesh force as the model has it (plain RK4); -1 / 0 / +1: the mesh contact held
        in that mode (back flank / inside the backlash / drive flank), the force of that piece extended
        across the switch (the sub-steps of a located switching).
        """
        f0, f1, f2, f3 = state_stage(ys, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k)
        m = Vs.shape[0]
        if m:
            damper_jacobian(fp, dp, ys[0], ys[1], ys[8], ys[9], f0, f1, Jp)
            damper_jacobian(fg, dg, ys[4], ys[5], ys[12], ys[13], f2, f3, Jg)
        for j in range(m):
            v = Vs[j]
            d0 = Jp[0, 0] * v[0] + Jp[0, 1] * v[1] + Jp[0, 2] * v[8] + Jp[0, 3] * v[9]
            d1 = Jp[1, 0] * v[0] + Jp[1, 1] * v[1] + Jp[1, 2] * v[8] + Jp[1, 3] * v[9]
            d2 = Jg[0, 0] * v[4] + Jg[0, 1] * v[5] + Jg[0, 2] * v[12] + Jg[0, 3] * v[13]
            d3 = Jg[1, 0] * v[4] + Jg[1, 1] * v[5] + Jg[1, 2] * v[12] + Jg[1, 3] * v[13]
            jvp_forced(ys, v, d0, d1, d2, d3, p, kh, en, L[j])
        if mode == 2:
            return
        bc = p[P_BC]
        lam = -en
        for i in range(8):
            lam += p[P_G + i] * ys[i]
        piece = lam - bc if mode == 1 else (lam + bc if mode == -1 else 0.0)
        dfn = kh * (piece - backlash(lam, bc))
        if dfn != 0.0:
            for i in range(8):
                k[8 + i] -= p[P_G + i] * dfn * p[P_MINV + i]
        dslope = (0.0 if mode == 0 else 1.0) - backlash_slope(lam, bc)
        if dslope != 0.0:
            for j in range(m):
                dl = 0.0
                for i in range(8):
                    dl += p[P_G + i] * Vs[j, i]
                c = kh * dslope * dl
                for i in range(8):
                    L[j, 8 + i] -= p[P_G + i] * c * p[P_MINV + i]

    @numba.njit(cache=False)  # neither it nor the stage inlined: compiled once each (compile time)
    def rk4(t, y, V, h, mode, p, fp, dp, fg, dg, yo, Vo, k1, k2, k3, k4, tmp, L1, L2, L3, L4, Vt, Jp, Jg):
        """One RK4 step of size h from (t, y, V) into (yo, Vo) (the state arithmetic of the state loop)."""
        m = V.shape[0]
        h2 = 0.5 * h
        h6 = h / 6.0
        kh, en, den, cp, sp, cg, sg = forcing(t, p)
        stage(y, V, mode, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k1, L1, Jp, Jg)
        for i in range(16):
            tmp[i] = y[i] + h2 * k1[i]
            for j in range(m):
                Vt[j, i] = V[j, i] + h2 * L1[j, i]
        kh, en, den, cp, sp, cg, sg = forcing(t + h2, p)
        stage(tmp, Vt, mode, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k2, L2, Jp, Jg)
        for i in range(16):
            tmp[i] = y[i] + h2 * k2[i]
            for j in range(m):
                Vt[j, i] = V[j, i] + h2 * L2[j, i]
        stage(tmp, Vt, mode, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k3, L3, Jp, Jg)
        for i in range(16):
            tmp[i] = y[i] + h * k3[i]
            for j in range(m):
                Vt[j, i] = V[j, i] + h * L3[j, i]
        kh, en, den, cp, sp, cg, sg = forcing(t + h, p)
        stage(tmp, Vt, mode, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k4, L4, Jp, Jg)
        for i in range(16):
            yo[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            for j in range(m):
                Vo[j, i] = V[j, i] + h6 * (L1[j, i] + 2.0 * L2[j, i] + 2.0 * L3[j, i] + L4[j, i])

    @numba.njit(cache=False, inline="always")
    def mesh_lam(t, y, p):
        en = forcing(t, p)[1]
        lam = -en
        for i in range(8):
            lam += p[P_G + i] * y[i]
        return lam

    @numba.njit(cache=False, inline="always")
    def mode_of(lam, bc):
        return 1 if lam > bc else (-1 if lam < -bc else 0)

    @numba.njit(cache=False)
    def monodromy_loop(t0, y0, V0, dt, n_steps, locate, p, fp, dp, fg, dg):
        m = V0.shape[0]
        bc = p[P_BC]
        y = y0.copy()
        V = V0.copy()
        ys = np.empty((n_steps + 1, 16))
        ys[0] = y
        k1, k2, k3, k4, tmp = np.empty(16), np.empty(16), np.empty(16), np.empty(16), np.empty(16)
        L1, L2, L3, L4 = np.empty((m, 16)), np.empty((m, 16)), np.empty((m, 16)), np.empty((m, 16))
        Vt = np.empty((m, 16))
        Jp, Jg = np.empty((2, 4)), np.empty((2, 4))
        ya, yc, ye = np.empty(16), np.empty(16), np.empty(16)
        Va, Vc, Ve = np.empty((m, 16)), np.empty((m, 16)), np.empty((m, 16))
        none = np.empty((0, 16))
        n0 = np.empty((0, 16))
        n_events = 0
        for k in range(n_steps):
            t = t0 + k * dt
            if not locate:
                rk4(
                    t, y, V, dt, 2, p, fp, dp, fg, dg, ya, Va, k1, k2, k3, k4, tmp, L1, L2, L3, L4, Vt, Jp, Jg
                )
                y[:] = ya
                V[:, :] = Va
                ys[k + 1] = y
                continue
            # the switching of the backlash located inside the step: sub-steps in one contact mode each
            tc, hrem = t, dt
            yc[:] = y
            Vc[:, :] = V
            mc = mode_of(mesh_lam(t, y, p), bc)
            for _ in range(8):
                rk4(
                    tc,
                    yc,
                    Vc,
                    hrem,
                    mc,
                    p,
                    fp,
                    dp,
                    fg,
                    dg,
                    ya,
                    Va,
                    k1,
                    k2,
                    k3,
                    k4,
                    tmp,
                    L1,
                    L2,
                    L3,
                    L4,
                    Vt,
                    Jp,
                    Jg,
                )
                m1 = mode_of(mesh_lam(tc + hrem, ya, p), bc)
                if m1 == mc:
                    break
                b = bc if (mc == 1 or (mc == 0 and m1 == 1)) else -bc
                lo, hi = 0.0, 1.0
                glo = mesh_lam(tc, yc, p) - b
                ghi = mesh_lam(tc + hrem, ya, p) - b
                th, side = 0.5, 0
                for _it in range(60):
                    th = (lo * ghi - hi * glo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
                    if not lo < th < hi:
                        th = 0.5 * (lo + hi)
                    rk4(
                        tc,
                        yc,
                        none,
                        th * hrem,
                        mc,
                        p,
                        fp,
                        dp,
                        fg,
                        dg,
                        ye,
                        n0,
                        k1,
                        k2,
                        k3,
                        k4,
                        tmp,
                        L1,
                        L2,
                        L3,
                        L4,
                        Vt,
                        Jp,
                        Jg,
                    )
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
                rk4(
                    tc,
                    yc,
                    Vc,
                    th * hrem,
                    mc,
                    p,
                    fp,
                    dp,
                    fg,
                    dg,
                    ye,
                    Ve,
                    k1,
                    k2,
                    k3,
                    k4,
                    tmp,
                    L1,
                    L2,
                    L3,
                    L4,
                    Vt,
                    Jp,
                    Jg,
                )
                n_events += 1
                if b > 0.0:
                    mc = 0 if mc == 1 else 1
                else:
                    mc = 0 if mc == -1 else -1
                tc += th * hrem
                hrem -= th * hrem
                yc[:] = ye
                Vc[:, :] = Ve
            y[:] = ya
            V[:, :] = Va
            ys[k + 1] = y
        return ys, V, n_events

    return monodromy_loop


def tangent_flow(
    system: Any,
    t0: float,
    y0: np.ndarray,
    V0: np.ndarray,
    dt: float,
    n_steps: int,
    locate_switches: bool = False,
) -> tuple[np.ndarray, np.ndarray, int]:
    """RK4 of the state and of the tangent vectors ``V0`` (rows) of the coupled system, compiled.

    The tangent rows take the same stages as the state, of the variational equation
    ``v' = J_gear v + M^-1 dF(v)``: ``J_gear v`` by ``gearpair.dynamics.jvp_forced`` (analytic,
    piecewise in the backlash), ``dF = J_damper v`` with each damper's 2 x 4 Jacobian by forward
    differences at every stage (8 extra damper evaluations per stage whatever the number of rows;
    step :data:`FD_STEP` of ``max(|e|, 0.1 um)`` in position and of ``max(|v|, 0.1 mm/s)`` in velocity).
    The rows are therefore the derivative of the discrete map applied to ``V0`` (up to the damper's
    forward difference). With 0 rows it is a state-only integration.

    ``locate_switches`` False: plain RK4, the state bit-identical to :func:`integrate_with_forces`. True:
    where the mesh's contact mode changes over a step (the DTE crossing +-b_c: the teeth separate or
    close), the crossing time is located (Illinois iteration on state-only sub-steps, to 1e-13 b_c) and
    the step is split there, each sub-step in one contact mode; the discrete map is then smooth
    between grazing contacts (plain RK4 puts the switch inside a stage, and its Jacobian jumps each
    time a stage crosses it). The vector field is continuous across the switch (the backlash function
    is), so the tangents need no saltation term. A switch entered and left within one step is missed.

    Parameters
    ----------
    system : CoupledSystem
        With compiled dampers (:meth:`~gearcosim.native.system.CoupledSystem.compiled_dampers`).
    t0 : float
        Start time (s).
    y0 : ndarray (16,)
        Start state (SI).
    V0 : ndarray (m, 16)
        Tangent vectors at the start (rows; SI units of the state); m may be 0.
    dt : float
        Step (s).
    n_steps : int
        Number of steps.
    locate_switches : bool
        Split the steps at the backlash switching.

    Returns
    -------
    ys, V, n_switches
        States after every step, the start first (n_steps + 1, 16), the tangent rows at the end
        (m, 16): ``V[j] = Phi V0[j]`` with ``Phi`` the derivative of the map over ``n_steps``, and the
        number of located switchings.

    Raises
    ------
    ValueError
        When a damper offers no numba evaluator (use finite differences of the map instead).
    """
    global _MONODROMY
    hooks = system.compiled_dampers()
    if hooks is None:
        raise ValueError("tangent_flow: both dampers need a numba evaluator (compiled path)")
    if _MONODROMY is None:
        _MONODROMY = _build_monodromy()
    V0 = np.ascontiguousarray(np.asarray(V0, dtype=float).reshape(-1, 16))
    return _MONODROMY(
        float(t0),
        np.ascontiguousarray(y0, dtype=float),
        V0,
        float(dt),
        int(n_steps),
        bool(locate_switches),
        system.pair.packed,
        *hooks,
    )


def integrate_with_forces(
    system: Any,
    t0: float,
    y0: np.ndarray,
    dt: float,
    n_steps: int,
    record_every: int = 1,
    n_substeps: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, str]:
    """RK4 of a :class:`~gearcosim.native.system.CoupledSystem`, damper at every stage.

    With ``n_substeps`` > 1 each step of ``dt`` is ``n_substeps`` RK4 steps of ``dt / n_substeps``, as
    the gear FMU sub-steps a communication step (``gear.n_substeps``); the records stay at the steps of
    ``dt``. The sub-step times are ``t0 + j dt / n_substeps`` (the FMU's ``t + i dt / n_substeps``:
    equal to rounding). ``n_substeps = 1`` is the plain loop, bit for bit.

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
    n_substeps : int
        RK4 steps per step (>= 1).

    Returns
    -------
    t, y, F, path
        Times (s), states, the damper forces ``[Fpx, Fpy, Fgx, Fgy]`` (N) at the recorded states
        (None on the callback path, where they are not computed), and ``"compiled"`` or
        ``"callback"``.
    """
    n_substeps = int(n_substeps)
    if n_substeps < 1:
        raise ValueError(f"integrate_with_forces: n_substeps = {n_substeps} must be >= 1")
    if n_substeps > 1:  # the same loop on the sub-steps, recording at the steps
        dt, n_steps, record_every = dt / n_substeps, n_steps * n_substeps, record_every * n_substeps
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
    system: Any,
    t0: float,
    y0: np.ndarray,
    dt: float,
    n_steps: int,
    record_every: int = 1,
    n_substeps: int = 1,
) -> tuple[np.ndarray, np.ndarray, str]:
    """:func:`integrate_with_forces` without the forces; returns ``(t, y, path)``."""
    t, y, _, path = integrate_with_forces(system, t0, y0, dt, n_steps, record_every, n_substeps)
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
