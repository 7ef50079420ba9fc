"""Native monolithic engine: the gear pair and its two dampers as one ODE, RK4 with the damper at every stage.

This is the reference the co-simulation converges to (DESIGN.md 6): the same kernels (``gearpair``
equations of motion, ``ersfd`` damper models) without the splitting of the master. Contract
(docs/contracts.md):

- :class:`CoupledSystem` (gear parameters + one damper per journal) with ``rhs(t, y)`` and
  ``jacobian(t, y)`` (16 x 16, for Lyapunov analysis);
- :func:`simulate` ``(system, n_mesh_periods, steps_per_mesh_period=128, y0=None, record_every=1)``
  -> :class:`NativeResult` (``t, y, F, poincare_t, poincare_y, y_final, mesh_period``).

Integration paths (decisions; also in docs/orchestrator.md):

- *compiled*: when both dampers offer a numba evaluator (``damper.numba_forces() -> (fn, data)`` with
  ``fn(x, y, vx, vy, data) -> (Fx, Fy)``, the hook the surrogate provides), one njit RK4 loop calls
  the gear kernels (``gearpair.dynamics.forcing`` / ``rhs_forced``) and the damper evaluators at every
  stage, forces only, no allocation; the recorded forces come from the loop (see
  :func:`_compiled_loop`);
- *callback*: otherwise ``gearpair.integrate`` with a Python ``force_fn`` (called at every RK4 stage),
  the same arithmetic at Python speed. ``NativeResult.path`` says which ran.

The damper Jacobian in :meth:`CoupledSystem.jacobian` is by central differences on the damper's four
inputs (relative step 1e-6 of the clearance / of the velocity scale); the gear part is
``gearpair``'s analytic Jacobian; the force-to-acceleration map is exact (the equations are linear in F).
The Poincaré section is once per mesh period, at t = t0 + k T_m (the excitation phase is
``omega_m t``, so t0 = 0 puts every section at mesh phase 0).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "CoupledSystem",
    "NativeEngine",
    "NativeResult",
    "coupled_lyapunov",
    "rigid_projector",
    "run_native_scenario",
    "simulate",
]

#: Indices of the journal states in the 16-vector: x, y, vx, vy of pinion and gear.
PINION = (0, 1, 8, 9)
GEAR = (4, 5, 12, 13)


@dataclass
class NativeResult:
    """Output of :func:`simulate` (SI).

    Attributes
    ----------
    t : ndarray (n,)
    y : ndarray (n, 16)
    F : ndarray (n, 4)
        Damper forces ``[Fpx, Fpy, Fgx, Fgy]`` at the recorded states (N).
    poincare_t : ndarray (m,)
    poincare_y : ndarray (m, 16)
        States once per mesh period, the initial state first.
    y_final : ndarray (16,)
    mesh_period : float
    path : str
        ``"compiled"`` or ``"callback"``.
    """

    t: np.ndarray
    y: np.ndarray
    F: np.ndarray
    poincare_t: np.ndarray
    poincare_y: np.ndarray
    y_final: np.ndarray
    mesh_period: float
    path: str


class CoupledSystem:
    """Gear pair with one damper on each journal, as one ODE ``dy/dt = f(t, y)``.

    Parameters
    ----------
    gear : gearpair.GearParams or gearpair.GearPair
    damper_p, damper_g : damper
        Objects with ``forces(x, y, vx, vy) -> (Fx, Fy)`` (N, on the journal), e.g. ``ersfd.ERSFD``.
        Each sees its journal's ``x, y, vx, vy`` in the body frame (docs/contracts.md).
    """

    def __init__(self, gear: Any, damper_p: Any, damper_g: Any) -> None:
        from gearpair import GearPair

        self.pair = gear if isinstance(gear, GearPair) else GearPair(gear)
        self.damper_p = damper_p
        self.damper_g = damper_g
        self.mesh_period = self.pair.mesh_period
        # Force-to-acceleration map: rhs is affine in F.
        y = np.zeros(16)
        base = self.pair.rhs(0.0, y, np.zeros(4))
        self._B = np.column_stack([self.pair.rhs(0.0, y, np.eye(4)[k]) - base for k in range(4)])

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_hooks", None)  # compiled hooks: rebuilt on first use
        return state

    def forces(self, t: float, y: np.ndarray) -> np.ndarray:
        """Damper forces ``[Fpx, Fpy, Fgx, Fgy]`` (N) at state ``y``."""
        fp = self.damper_p.forces(y[0], y[1], y[8], y[9])
        fg = self.damper_g.forces(y[4], y[5], y[12], y[13])
        return np.array([fp[0], fp[1], fg[0], fg[1]], dtype=float)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt (16,) of the coupled system."""
        y = np.asarray(y, dtype=float)
        return self.pair.rhs(t, y, self.forces(t, y))

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """d(dy/dt)/dy (16, 16): gear Jacobian + B dF/dy (damper part by central differences)."""
        y = np.asarray(y, dtype=float)
        J = np.array(self.pair.jacobian(t, y), dtype=float)
        dF = np.zeros((4, 16))
        for rows, idx, damper in ((slice(0, 2), PINION, self.damper_p), (slice(2, 4), GEAR, self.damper_g)):
            u = y[list(idx)]
            scale = max(np.hypot(u[0], u[1]), 1e-7)
            vscale = max(np.hypot(u[2], u[3]), 1e-4)
            for k, i in enumerate(idx):
                d = 1e-6 * (scale if k < 2 else vscale)
                up, um = u.copy(), u.copy()
                up[k] += d
                um[k] -= d
                dF[rows, i] = (np.asarray(damper.forces(*up)) - np.asarray(damper.forces(*um))) / (2 * d)
        return J + self._B @ dF

    def equilibrium(self) -> np.ndarray:
        """Static equilibrium of the gear pair (zero velocities: zero squeeze film force)."""
        return np.asarray(self.pair.static_equilibrium(np.zeros(4)), dtype=float)

    def compiled_dampers(self) -> tuple[Any, Any, Any, Any] | None:
        """``(fn_p, data_p, fn_g, data_g)`` when both dampers offer a numba evaluator, else None.

        Built once per pair of damper objects (a surrogate's ``packed()`` copies a few MB); when both
        dampers run the same evaluator on equal data (the same surrogate on both journals), one array
        serves both, so the RK4 loop keeps one copy of the weights in cache.
        """
        cached = getattr(self, "_hooks", None)
        if cached is not None and cached[0] is self.damper_p and cached[1] is self.damper_g:
            return cached[2]
        hooks = [_numba_hook(d) for d in (self.damper_p, self.damper_g)]
        if any(h is None for h in hooks):
            out = None
        else:
            (fp, dp), (fg, dg) = hooks
            if fp is fg and _same_array(dp, dg):
                dg = dp
            out = (fp, dp, fg, dg)
        self._hooks = (self.damper_p, self.damper_g, out)
        return out

    # -- construction from a scenario ----------------------------------------------------------------
    @classmethod
    def from_units(
        cls,
        gear_parameters: Mapping[str, Any],
        damper_p_parameters: Mapping[str, Any],
        damper_g_parameters: Mapping[str, Any],
    ) -> CoupledSystem:
        """Build from unit parameters (FMI names, SI), through the slave classes' own conversion.

        The slaves are the one place where FMI parameters become kernel objects (``GearParams``,
        the damper model with its surrogate), so the native engine and the FMUs cannot drift apart.
        """
        from gearcosim.scenario import load_slave_class
        from gearcosim.units import InProcessUnit

        def init(builtin: str, params: Mapping[str, Any]) -> Any:
            unit = InProcessUnit("native", load_slave_class(builtin))
            unit.initialize(0.0, None, params)
            return unit.slave

        gear = init("gear_8dof", gear_parameters)
        dp = init("ersfd_damper", damper_p_parameters)
        dg = init("ersfd_damper", damper_g_parameters)
        return cls(gear.kernel(), dp.kernel(), dg.kernel())

    @classmethod
    def from_scenario(cls, scenario: Any) -> tuple[CoupledSystem, dict[str, str]]:
        """Build from a validated scenario; returns the system and ``{"p": damper unit, "g": ...}``."""
        gear = next(n for n, s in scenario.units.items() if s.builtin == "gear_8dof")
        feeds = {c.target: c.source for c in scenario.connections}
        names = {}
        for body in ("p", "g"):
            src = feeds.get(f"{gear}.F{body}x")
            names[body] = src.split(".", 1)[0] if src else None
        missing = [b for b, n in names.items() if n is None]
        if missing:
            raise ValueError(f"native backend: no damper wired to the {'/'.join(missing)} journal(s)")
        system = cls.from_units(
            scenario.units[gear].fmi_parameters,
            scenario.units[names["p"]].fmi_parameters,
            scenario.units[names["g"]].fmi_parameters,
        )
        return system, {"gear": gear, **names}


def _same_array(a: Any, b: Any) -> bool:
    """True for two float64 arrays of equal shape and contents (bitwise)."""
    return (
        isinstance(a, np.ndarray)
        and isinstance(b, np.ndarray)
        and a.dtype == b.dtype == np.float64
        and a.shape == b.shape
        and bool(np.array_equal(a, b))
    )


def _numba_hook(damper: Any) -> tuple[Any, Any] | None:
    """A damper's numba evaluator ``(fn, data)``, ``fn(x, y, vx, vy, data) -> (Fx, Fy)``, or None.

    Either the damper says so (``numba_forces()``), or it is an ``ersfd`` surrogate packed into one
    float64 array (``packed()``), evaluated by ``ersfd.surrogate_nb.eval_forces_nb``.
    """
    hook = getattr(damper, "numba_forces", None)
    if hook is not None:
        return hook()
    packed = getattr(damper, "packed", None)
    if packed is not None and type(damper).__module__.startswith("ersfd"):
        try:
            from ersfd.surrogate_nb import eval_forces_nb
        except ImportError:
            return None
        data = packed() if callable(packed) else packed
        return eval_forces_nb, np.ascontiguousarray(data, dtype=np.float64)
    return None


def _compiled_loop():
    """The njit RK4 loop over the gear kernels and two numba damper evaluators (built on first use).

    Per step: 4 stage states written in place (no allocation), 8 damper evaluations (two per stage,
    nothing else: no pressures, film thickness or outer force), 3 trig sets (the two mid-step stages
    share ``t + dt/2``). The damper forces at a recorded state are the first-stage forces of the next
    step (the stage state is the recorded state), so recording them costs one extra pair of
    evaluations per call, for the last record.
    """
    import numba
    from gearpair.dynamics import forcing, rhs_forced

    @numba.njit(cache=False)
    def loop(t0, y0, dt, n_steps, record_every, p, fp, dp, fg, dg):
        n_rec = n_steps // record_every + 1
        ts = np.empty(n_rec)
        ys = np.empty((n_rec, 16))
        Fs = np.empty((n_rec, 4))
        y = y0.copy()
        k1, k2, k3, k4, tmp = np.empty(16), np.empty(16), np.empty(16), np.empty(16), np.empty(16)
        h2 = 0.5 * dt
        h6 = dt / 6.0
        ts[0] = t0
        ys[0] = y
        r = 1
        for k in range(n_steps):
            t = t0 + k * dt
            # stage 1 (at y itself)
            f0, f1 = fp(y[0], y[1], y[8], y[9], dp)
            f2, f3 = fg(y[4], y[5], y[12], y[13], dg)
            if k % record_every == 0:
                j = k // record_every
                Fs[j, 0], Fs[j, 1], Fs[j, 2], Fs[j, 3] = f0, f1, f2, f3
            kh, en, den, cp, sp, cg, sg = forcing(t, p)
            rhs_forced(y, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k1)
            # stages 2 and 3 (t + dt/2: one trig set)
            for i in range(16):
                tmp[i] = y[i] + h2 * k1[i]
            f0, f1 = fp(tmp[0], tmp[1], tmp[8], tmp[9], dp)
            f2, f3 = fg(tmp[4], tmp[5], tmp[12], tmp[13], dg)
            kh, en, den, cp, sp, cg, sg = forcing(t + h2, p)
            rhs_forced(tmp, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k2)
            for i in range(16):
                tmp[i] = y[i] + h2 * k2[i]
            f0, f1 = fp(tmp[0], tmp[1], tmp[8], tmp[9], dp)
            f2, f3 = fg(tmp[4], tmp[5], tmp[12], tmp[13], dg)
            rhs_forced(tmp, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k3)
            # stage 4
            for i in range(16):
                tmp[i] = y[i] + dt * k3[i]
            f0, f1 = fp(tmp[0], tmp[1], tmp[8], tmp[9], dp)
            f2, f3 = fg(tmp[4], tmp[5], tmp[12], tmp[13], dg)
            kh, en, den, cp, sp, cg, sg = forcing(t + dt, p)
            rhs_forced(tmp, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k4)
            for i in range(16):
                y[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if (k + 1) % record_every == 0 and r < n_rec:
                ts[r] = t0 + (k + 1) * dt
                ys[r] = y
                r += 1
        if r == n_rec and (r - 1) * record_every == n_steps:  # the last record: after the last step
            Fs[r - 1, 0], Fs[r - 1, 1] = fp(y[0], y[1], y[8], y[9], dp)
            Fs[r - 1, 2], Fs[r - 1, 3] = fg(y[4], y[5], y[12], y[13], dg)
        return ts[:r], ys[:r], Fs[:r]

    return loop


#: Relative step of the forward difference of the damper force along the tangent (compiled Benettin):
#: truncation ~1e-7 relative, round-off ~1e-16 / 1e-7 ~ 1e-9 relative (well below the halves' error).
FD_STEP = 1e-7


def _compiled_benettin():
    """The njit Benettin loop of the coupled system (built on first use).

    The state takes the RK4 stages of :func:`_compiled_loop`; the tangent vector ``v`` takes the
    same stages of the variational equation ``v' = J_gear v + M^-1 dF(v)``: ``J_gear v`` by
    ``gearpair.dynamics.jvp_forced`` (analytic, piecewise in the backlash), ``dF(v)`` by one forward
    difference of each damper along the journal part of ``v`` (step :data:`FD_STEP` of
    ``max(|e|, 0.1 um)`` in position and of ``max(|v|, 0.1 mm/s)`` in velocity, whichever binds),
    starting from the force the state stage already computed. Per step: 8 damper evaluations for
    the state, 8 for the tangent, no allocation. ``P`` (16 x 16) is applied at every renormalisation.
    """
    import numba
    from gearpair.dynamics import forcing, jvp_forced, rhs_forced

    @numba.njit(cache=False, inline="always")
    def dforce(fn, data, x, y, vx, vy, f0, f1, wx, wy, wvx, wvy):
        sx = max(math.hypot(x, y), 1e-7)
        sv = max(math.hypot(vx, vy), 1e-4)
        a = max(math.hypot(wx, wy) / sx, math.hypot(wvx, wvy) / sv)
        if a == 0.0:
            return 0.0, 0.0
        h = FD_STEP / a
        g0, g1 = fn(x + h * wx, y + h * wy, vx + h * wvx, vy + h * wvy, data)
        return (g0 - f0) / h, (g1 - f1) / h

    @numba.njit(cache=False, inline="always")
    def stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k, l):
        f0, f1 = fp(ys[0], ys[1], ys[8], ys[9], dp)
        f2, f3 = fg(ys[4], ys[5], ys[12], ys[13], dg)
        rhs_forced(ys, f0, f1, f2, f3, p, kh, en, den, cp, sp, cg, sg, k)
        d0, d1 = dforce(fp, dp, ys[0], ys[1], ys[8], ys[9], f0, f1, vs[0], vs[1], vs[8], vs[9])
        d2, d3 = dforce(fg, dg, ys[4], ys[5], ys[12], ys[13], f2, f3, vs[4], vs[5], vs[12], vs[13])
        jvp_forced(ys, vs, d0, d1, d2, d3, p, kh, en, l)

    @numba.njit(cache=False)
    def benettin(t0, y0, v0, dt, n_blocks, renorm_every, p, fp, dp, fg, dg, P):
        y = y0.copy()
        v = P @ v0
        v /= math.sqrt(np.sum(v * v))
        k1, k2, k3, k4 = np.empty(16), np.empty(16), np.empty(16), np.empty(16)
        l1, l2, l3, l4 = np.empty(16), np.empty(16), np.empty(16), np.empty(16)
        ys, vs = np.empty(16), np.empty(16)
        logs = np.zeros(n_blocks)
        h2 = 0.5 * dt
        h6 = dt / 6.0
        for b in range(n_blocks):
            for s in range(renorm_every):
                t = t0 + (b * renorm_every + s) * dt
                kh, en, den, cp, sp, cg, sg = forcing(t, p)
                stage(y, v, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k1, l1)
                for i in range(16):
                    ys[i] = y[i] + h2 * k1[i]
                    vs[i] = v[i] + h2 * l1[i]
                kh, en, den, cp, sp, cg, sg = forcing(t + h2, p)
                stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k2, l2)
                for i in range(16):
                    ys[i] = y[i] + h2 * k2[i]
                    vs[i] = v[i] + h2 * l2[i]
                stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k3, l3)
                for i in range(16):
                    ys[i] = y[i] + dt * k3[i]
                    vs[i] = v[i] + dt * l3[i]
                kh, en, den, cp, sp, cg, sg = forcing(t + dt, p)
                stage(ys, vs, p, fp, dp, fg, dg, kh, en, den, cp, sp, cg, sg, k4, l4)
                for i in range(16):
                    y[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                    v[i] += h6 * (l1[i] + 2.0 * l2[i] + 2.0 * l3[i] + l4[i])
            v = P @ v
            nv = math.sqrt(np.sum(v * v))
            logs[b] = math.log(nv)
            v /= nv
        return y, logs

    return benettin


_BENETTIN = None


def rigid_projector(system: CoupledSystem) -> np.ndarray:
    """``P = I - R (L R)^-1 L`` (16 x 16) removing the pair's rigid rotation from a tangent vector.

    R: the rigid mode (theta_p ~ lambda_g, theta_g ~ -lambda_p, mass-normalised) in positions and in
    velocities; L = R^T M (mass-weighted left basis). The rigid rotation is a symmetry of the model
    (no restoring moment): it carries a zero exponent with linear (Jordan) growth that would mask
    every negative exponent; its complement is invariant under the tangent flow, so P commutes with it.
    """
    from gearpair.linear import rigid_mode

    packed = system.pair.packed
    phi = rigid_mode(packed)
    m = packed[:8]
    R = np.zeros((16, 2))
    R[:8, 0] = phi
    R[8:, 1] = phi
    L = np.zeros((2, 16))
    L[0, :8] = m * phi
    L[1, 8:] = m * phi
    return np.eye(16) - R @ np.linalg.solve(L @ R, L)


def coupled_lyapunov(
    system: CoupledSystem,
    y0: np.ndarray,
    n_mesh_periods: int,
    steps_per_mesh_period: int = 128,
    t0: float = 0.0,
    v0: np.ndarray | None = None,
):
    """Largest Lyapunov exponent of the coupled system (Benettin, variational equations), 1/s.

    Renormalisation once per mesh period, tangent vector projected off the rigid rotation
    (:func:`rigid_projector`). Compiled (:func:`_compiled_benettin`) when both dampers offer numba
    evaluators; otherwise :func:`gearcosim.measures.largest_lyapunov` on :meth:`CoupledSystem.rhs` /
    :meth:`CoupledSystem.jacobian` (damper Jacobian by central differences), the same variational
    equation at Python speed.

    Parameters
    ----------
    system : CoupledSystem
    y0 : ndarray (16,)
        State on (or near) the attractor at ``t0`` (discard the transient first).
    n_mesh_periods : int
        Length of the run (>= 2 blocks).
    steps_per_mesh_period : int
        RK4 steps per mesh period.
    t0 : float
        Start time (s).
    v0 : ndarray (16,), optional
        Initial tangent (default :func:`gearcosim.measures.default_tangent`).

    Returns
    -------
    gearcosim.measures.LyapunovResult
    """
    from gearcosim.measures import default_tangent, largest_lyapunov, lyapunov_result

    global _BENETTIN
    y0 = np.ascontiguousarray(y0, dtype=float)
    T = system.mesh_period
    dt = T / steps_per_mesh_period
    P = rigid_projector(system)
    v0 = default_tangent(16) if v0 is None else np.ascontiguousarray(v0, dtype=float)
    hooks = system.compiled_dampers()
    if hooks is None:
        return largest_lyapunov(
            lambda t, y, p: system.rhs(t, y),
            lambda t, y, p: system.jacobian(t, y),
            y0,
            t0,
            dt,
            n_mesh_periods * steps_per_mesh_period,
            steps_per_mesh_period,
            v0=v0,
            projector=P,
        )
    if n_mesh_periods < 2:
        raise ValueError(f"coupled_lyapunov: need at least 2 mesh periods (blocks), got {n_mesh_periods}")
    if _BENETTIN is None:
        _BENETTIN = _compiled_benettin()
    y, logs = _BENETTIN(
        float(t0),
        y0,
        v0,
        float(dt),
        int(n_mesh_periods),
        int(steps_per_mesh_period),
        system.pair.packed,
        *hooks,
        P,
    )
    return lyapunov_result(logs, T, y)


_LOOP = None


def _integrate(
    system: CoupledSystem, t0: float, y0: np.ndarray, dt: float, n_steps: int, record_every: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, str]:
    """:func:`integrate_system` plus the damper forces at the recorded states (None on the callback
    path, where they are not computed)."""
    global _LOOP
    hooks = system.compiled_dampers()
    if hooks is not None:
        if _LOOP is None:
            _LOOP = _compiled_loop()
        t, y, F = _LOOP(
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
    system: CoupledSystem, t0: float, y0: np.ndarray, dt: float, n_steps: int, record_every: int = 1
) -> tuple[np.ndarray, np.ndarray, str]:
    """RK4 of the coupled system, damper at every stage; returns ``(t, y, path)``."""
    t, y, _, path = _integrate(system, t0, y0, dt, n_steps, record_every)
    return t, y, path


def simulate(
    system: CoupledSystem,
    n_mesh_periods: int,
    steps_per_mesh_period: int = 128,
    y0: np.ndarray | None = None,
    record_every: int = 1,
    t0: float = 0.0,
) -> NativeResult:
    """Integrate the coupled system over whole mesh periods.

    Parameters
    ----------
    system : CoupledSystem
    n_mesh_periods : int
        Span in mesh periods (>= 1).
    steps_per_mesh_period : int
        RK4 steps per mesh period (>= 4; 128 by default, DESIGN.md 5).
    y0 : ndarray (16,), optional
        Initial state; default the static equilibrium.
    record_every : int
        Keep every k-th step in ``t, y, F`` (must divide ``steps_per_mesh_period``).
    t0 : float
        Start time (s); the Poincaré sections are at ``t0 + k T_m``.
    """
    T = system.mesh_period
    if not math.isfinite(T):
        raise ValueError("native.simulate: speed_rpm = 0 has no mesh period; give a speed > 0")
    if n_mesh_periods < 1 or steps_per_mesh_period < 4:
        raise ValueError(
            f"native.simulate: n_mesh_periods = {n_mesh_periods} must be >= 1 and "
            f"steps_per_mesh_period = {steps_per_mesh_period} >= 4"
        )
    if record_every < 1 or steps_per_mesh_period % record_every:
        raise ValueError(
            f"native.simulate: record_every = {record_every} must divide "
            f"steps_per_mesh_period = {steps_per_mesh_period}"
        )
    y0 = system.equilibrium() if y0 is None else np.asarray(y0, dtype=float)
    dt = T / steps_per_mesh_period
    t, y, F, path = _integrate(system, t0, y0, dt, n_mesh_periods * steps_per_mesh_period, record_every)
    per = steps_per_mesh_period // record_every
    if F is None:
        F = np.array([system.forces(ti, yi) for ti, yi in zip(t, y, strict=True)])
    return NativeResult(
        t=t,
        y=y,
        F=F,
        poincare_t=t[::per].copy(),
        poincare_y=y[::per].copy(),
        y_final=y[-1].copy(),
        mesh_period=T,
        path=path,
    )


class NativeEngine:
    """The coupled system as a sweep point engine (``gearcosim.sweep.PointEngine`` interface).

    ``advance(y0, n_periods, steps_per_period, record_every, t0=0) -> (t, Y, P)`` integrates whole
    mesh periods from time ``t0`` (a whole number of mesh periods: mesh phase 0; the shaft phases of
    the unbalance continue); ``lyapunov`` is :func:`coupled_lyapunov` (rigid rotation projected out).
    """

    def __init__(self, system: CoupledSystem) -> None:
        self.system = system
        self.period = system.mesh_period

    def advance(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, record_every: int, t0: float = 0.0
    ):
        dt = self.period / steps_per_period
        t, Y, _ = integrate_system(self.system, t0, y0, dt, n_periods * steps_per_period, record_every)
        return t, Y, Y[:: steps_per_period // record_every]

    def lyapunov(self, y0: np.ndarray, n_periods: int, steps_per_period: int, t0: float = 0.0):
        return coupled_lyapunov(self.system, y0, n_periods, steps_per_period, t0)

    @classmethod
    def for_sweep_point(
        cls, base: Mapping[str, Any], parameter: str, case: Mapping[str, Any], value: float
    ) -> NativeEngine:
        """Engine for one sweep point: ``base`` scenario data with ``case`` and ``parameter = value``.

        Keys are ``unit.parameter`` (scenario spelling, e.g. ``gear.speed_rpm``,
        ``damper_p.h_boss_mm``); the scenario is re-validated with them (units not dry-initialised).
        """
        from gearcosim.scenario import scenario_from_data

        overrides = [f"{k}={v!r}" for k, v in case.items()] + [f"{parameter}={float(value)!r}"]
        scenario = scenario_from_data(base, overrides, backend="native")
        system, _ = CoupledSystem.from_scenario(scenario)
        return cls(system)


def run_native_scenario(scenario: Any, folder: Any, progress: bool = True, figures: bool | None = None):
    """Run a validated scenario with the native engine into an open :class:`gearcosim.results.RunFolder`."""
    from gearcosim.results import RunInterrupted, interruptible, now
    from gearcosim.runner import RunOutcome

    tic = _time.perf_counter()
    system, names = CoupledSystem.from_scenario(scenario)
    t_setup = _time.perf_counter() - tic
    y = system.equilibrium()
    n_total, every = scenario.n_steps, scenario.record_every
    chunk = max(every, (max(n_total // 50, 1) // every) * every)
    ts, ys = [np.array([scenario.start])], [y[None, :]]
    status, message, path = "complete", None, "callback"
    bar = None
    done = 0
    t0 = _time.perf_counter()
    try:
        with interruptible() as stop:
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=n_total, unit="step", desc=f"{scenario.name} (native)", mininterval=0.5)
            while done < n_total:
                n = min(chunk, n_total - done)
                t_c, y_c, path = integrate_system(
                    system, scenario.start + done * scenario.step, y, scenario.step, n, 1
                )
                y = y_c[-1]
                keep = [i for i in range(1, len(t_c)) if (done + i) % every == 0 or done + i == n_total]
                ts.append(t_c[keep])
                ys.append(y_c[keep])
                done += n
                if bar is not None:
                    bar.update(n)
                if stop:
                    raise RunInterrupted(f"signal {stop.signal}")
    except KeyboardInterrupt as exc:
        status, message = (
            "interrupted",
            f"interrupted ({exc or 'Ctrl-C'}) at t = {scenario.start + done * scenario.step:.9g} s",
        )
    finally:
        if bar is not None:
            bar.close()
    t_sim = _time.perf_counter() - t0
    t = np.concatenate(ts)
    Y = np.concatenate(ys)
    values, info = _native_outputs(scenario, system, names, t, Y)
    files = folder.write_timeseries(
        scenario.outputs,
        t,
        values,
        {},
        info,
        {
            "scenario": scenario.name,
            "backend": "native",
            "mesh_period": scenario.mesh_period,
            "step": scenario.step,
        },
        csv=scenario.csv,
    )
    want = scenario.figures if figures is None else figures
    if want and status == "complete" and len(t) > 2:
        from gearcosim.plots import plot_run

        files += plot_run(folder.path)
    folder.write_manifest(
        status=status,
        interrupted=status == "interrupted",
        error=message,
        finished=now(),
        completed={"steps": done, "t_reached": scenario.start + done * scenario.step},
        convergence={"steps": done, "note": "monolithic: no coupling iterations"},
        files=files,
        timings={"setup_s": t_setup, "simulate_s": t_sim, "per_step_ms": 1e3 * t_sim / max(done, 1)},
        native_path=path,
    )
    return RunOutcome(folder.path, status, message, {"t": t, "values": values}, list(scenario.outputs))


def _native_outputs(
    scenario: Any, system: CoupledSystem, names: Mapping[str, str], t: np.ndarray, Y: np.ndarray
) -> tuple[np.ndarray, dict[str, tuple[str, str]]]:
    """The scenario's recorded variables computed from the native states."""
    from gearcosim.results import units_from_description
    from gearpair import STATE_NAMES

    gear = names["gear"]
    body_of = {names["p"]: ("p", system.damper_p, PINION), names["g"]: ("g", system.damper_g, GEAR)}
    out = np.empty((len(t), len(scenario.outputs)))
    info: dict[str, tuple[str, str]] = {}
    gear_out: list[dict[str, float]] | None = None
    damper_res: dict[str, list[Any]] = {}
    for j, full in enumerate(scenario.outputs):
        unit, var = full.split(".", 1)
        desc = scenario.units[unit].interface.variables[var].description
        info[full] = (units_from_description(desc), desc)
        if unit == gear:
            if var in STATE_NAMES:
                out[:, j] = Y[:, STATE_NAMES.index(var)]
            else:
                if gear_out is None:
                    gear_out = [system.pair.outputs(ti, yi) for ti, yi in zip(t, Y, strict=True)]
                out[:, j] = [g[var] for g in gear_out]
        else:
            _, damper, idx = body_of[unit]
            if unit not in damper_res:
                damper_res[unit] = [damper.evaluate(*yi[list(idx)]) for yi in Y]
            out[:, j] = [float(getattr(r, var)) for r in damper_res[unit]]
    return out, info
