"""Native monolithic engine: the gear pair and its two dampers as one ODE, RK4 with the damper at every stage.

This is the reference the co-simulation converges to (docs/design.md section 6): the same kernels
(``gearpair``
equations of motion, ``ersfd`` damper models) without the splitting of the master. Contract
(docs/contracts.md):

- :class:`CoupledSystem` (gear parameters + one damper per journal) with ``rhs(t, y)`` and
  ``jacobian(t, y)`` (16 x 16, 24 x 24 with the series support, for Lyapunov analysis);
- :func:`simulate` ``(system, n_mesh_periods, steps_per_mesh_period=128, y0=None, record_every=1)``
  -> :class:`NativeResult` (``t, y, F, poincare_t, poincare_y, y_final, mesh_period``).

Integration paths (decisions; also in docs/orchestrator.md):

- *compiled*: when both dampers offer a numba evaluator (``damper.numba_forces() -> (fn, data)`` with
  ``fn(x, y, vx, vy, data) -> (Fx, Fy)``, the hook the surrogate provides), one njit RK4 loop calls
  the gear kernels (``gearpair.dynamics.forcing`` / ``rhs_forced``) and the damper evaluators at every
  stage, forces only, no allocation; the recorded forces come from the loop (see
  :mod:`gearcosim.native.loops`);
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
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gearcosim.analysis.measures import LyapunovResult, default_tangent, largest_lyapunov, lyapunov_result
from gearcosim.native.loops import benettin, integrate_system, integrate_with_forces
from gearcosim.native.system import CoupledSystem

__all__ = ["NativeEngine", "NativeResult", "coupled_lyapunov", "rigid_projector", "simulate"]


@dataclass
class NativeResult:
    """Output of :func:`simulate` (SI).

    Attributes
    ----------
    t : ndarray (n,)
    y : ndarray (n, n_state)
        States (16 entries, 24 with the series support: ``CoupledSystem.n_state``).
    F : ndarray (n, 4)
        Damper forces ``[Fpx, Fpy, Fgx, Fgy]`` at the recorded states (N).
    poincare_t : ndarray (m,)
    poincare_y : ndarray (m, n_state)
        States once per mesh period, the initial state first.
    y_final : ndarray (n_state,)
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


def rigid_projector(system: CoupledSystem) -> np.ndarray:
    """``P = I - R (L R)^-1 L`` (n_state square) removing the pair's rigid rotation from a tangent vector.

    R: the rigid mode (theta_p ~ lambda_g, theta_g ~ -lambda_p, mass-normalised) in positions and in
    velocities; L = R^T M (mass-weighted left basis). The rigid rotation is a symmetry of the model
    (no restoring moment): it carries a zero exponent with linear (Jordan) growth that would mask
    every negative exponent; its complement is invariant under the tangent flow, so P commutes with it.
    The rigid rotation has no journal component (series support): P is the identity on the journals.
    """
    from gearpair.layout import N_DOF, N_PARALLEL, P_M
    from gearpair.linear import rigid_mode

    packed = system.pair.packed
    n = system.n_state
    phi = rigid_mode(packed)
    m = packed[P_M : P_M + N_DOF]
    q, qdot = slice(0, N_DOF), slice(N_DOF, N_PARALLEL)  # body coordinates and velocities (state layout)
    R = np.zeros((n, 2))
    R[q, 0] = phi
    R[qdot, 1] = phi
    L = np.zeros((2, n))
    L[0, q] = m * phi
    L[1, qdot] = m * phi
    return np.eye(n) - R @ np.linalg.solve(L @ R, L)


def coupled_lyapunov(
    system: CoupledSystem,
    y0: np.ndarray,
    n_mesh_periods: int,
    steps_per_mesh_period: int = 128,
    t0: float = 0.0,
    v0: np.ndarray | None = None,
) -> LyapunovResult:
    """Largest Lyapunov exponent of the coupled system (Benettin, variational equations), 1/s.

    Renormalisation once per mesh period, tangent vector projected off the rigid rotation
    (:func:`rigid_projector`). Compiled (:func:`gearcosim.native.loops.benettin`) when both dampers offer
    numba
    evaluators; otherwise :func:`gearcosim.analysis.measures.largest_lyapunov` on :meth:`CoupledSystem.rhs` /
    :meth:`CoupledSystem.jacobian` (damper Jacobian by central differences), the same variational
    equation at Python speed.

    Parameters
    ----------
    system : CoupledSystem
    y0 : ndarray (n_state,)
        State on (or near) the attractor at ``t0`` (discard the transient first).
    n_mesh_periods : int
        Length of the run (>= 2 blocks).
    steps_per_mesh_period : int
        RK4 steps per mesh period.
    t0 : float
        Start time (s).
    v0 : ndarray (n_state,), optional
        Initial tangent (default :func:`gearcosim.analysis.measures.default_tangent`).

    Returns
    -------
    gearcosim.analysis.measures.LyapunovResult
    """

    y0 = np.ascontiguousarray(y0, dtype=float)
    T = system.mesh_period
    dt = T / steps_per_mesh_period
    P = rigid_projector(system)
    v0 = default_tangent(system.n_state) if v0 is None else np.ascontiguousarray(v0, dtype=float)
    hooks = system.compiled_dampers()
    if hooks is None and system.compiled_rings() is not None:  # elastic rings: the compiled ring loop
        return shadow_lyapunov(system, y0, n_mesh_periods, steps_per_mesh_period, t0, v0, P)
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
    y, logs = benettin(system, hooks, t0, y0, v0, dt, n_mesh_periods, steps_per_mesh_period, projector=P)
    return lyapunov_result(logs, T, y)


#: Size of the shadow trajectory's offset (Euclidean norm over the state, SI): well inside the linear
#: range (1e-8 m against um orbits and a 50 um backlash) and far above the rounding of the states
#: (1e-13 rad on shaft angles of ~1e3 rad, 1e-22 m on um displacements).
SHADOW_OFFSET = 1e-8


def shadow_lyapunov(
    system: CoupledSystem,
    y0: np.ndarray,
    n_mesh_periods: int,
    steps_per_mesh_period: int,
    t0: float = 0.0,
    v0: np.ndarray | None = None,
    projector: np.ndarray | None = None,
    offset: float = SHADOW_OFFSET,
) -> LyapunovResult:
    """Largest Lyapunov exponent by a shadow trajectory (Benettin's two-trajectory form), 1/s.

    The state and a copy offset by ``offset`` along the tangent ``v`` are integrated over each mesh
    period by the same RK4 (:func:`gearcosim.native.loops.integrate_with_forces`, with the rings'
    sub-steps); their difference over ``offset`` is the tangent after the period, projected off the
    rigid rotation, its log-growth recorded and the copy set again ``offset`` away along it. For systems
    whose variational equations the compiled loops do not carry (dampers with state: the elastic
    rings), at twice the cost of the run; against the variational Benettin loop on a system that has
    both, the exponents agree to ~1 % (tests/orchestrator/test_native.py).

    Parameters
    ----------
    system : CoupledSystem
    y0 : ndarray (n_state,)
        State on (or near) the attractor at ``t0``.
    n_mesh_periods : int
        Blocks (>= 2), one mesh period each.
    steps_per_mesh_period : int
        RK4 steps per mesh period.
    t0 : float
        Start time (s).
    v0 : ndarray (n_state,), optional
        Initial tangent (default :func:`gearcosim.analysis.measures.default_tangent`).
    projector : ndarray (n_state, n_state), optional
        Applied at every renormalisation (default :func:`rigid_projector`).
    offset : float
        The copy's distance from the state (SI, Euclidean).
    """
    if n_mesh_periods < 2:
        raise ValueError(f"shadow_lyapunov: need at least 2 mesh periods (blocks), got {n_mesh_periods}")
    T = system.mesh_period
    spp = int(steps_per_mesh_period)
    dt = T / spp
    P = rigid_projector(system) if projector is None else np.asarray(projector, dtype=float)
    y = np.ascontiguousarray(y0, dtype=float).copy()
    v = P @ (default_tangent(system.n_state) if v0 is None else np.asarray(v0, dtype=float))
    v /= np.linalg.norm(v)
    n_sub = system.ring_substeps(dt, y)
    logs = np.empty(n_mesh_periods)
    for k in range(n_mesh_periods):
        t = t0 + k * T
        y1 = integrate_with_forces(system, t, y, dt, spp, spp, n_sub)[1][-1]
        ys = integrate_with_forces(system, t, y + offset * v, dt, spp, spp, n_sub)[1][-1]
        d = P @ ((ys - y1) / offset)
        g = float(np.linalg.norm(d))
        logs[k] = math.log(g)
        v = d / g
        y = y1
    return lyapunov_result(logs, T, y)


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
        RK4 steps per mesh period (>= 4; 128 by default, docs/design.md section 5).
    y0 : ndarray (n_state,), optional
        Initial state; default the static equilibrium.
    record_every : int
        Keep every k-th step in ``t, y, F`` (must divide ``steps_per_mesh_period``).
    t0 : float
        Start time (s); the Poincaré sections are at ``t0 + k T_m``.

    Dampers with state (elastic rings) take each step in the RK4 sub-steps their rings need
    (:meth:`CoupledSystem.ring_substeps`); the records stay at the steps.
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
    t, y, F, path = integrate_with_forces(
        system, t0, y0, dt, n_mesh_periods * steps_per_mesh_period, record_every, system.ring_substeps(dt, y0)
    )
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
    """The coupled system as a sweep point engine (``gearcosim.study.steady.PointEngine`` interface).

    ``advance(y0, n_periods, steps_per_period, record_every, t0=0) -> (t, Y, P)`` integrates whole
    mesh periods from time ``t0`` (a whole number of mesh periods: mesh phase 0; the shaft phases of
    the unbalance continue); ``lyapunov`` is :func:`coupled_lyapunov` (rigid rotation projected out).
    """

    #: Doublings of the RK4 sub-steps of a system with elastic rings before a refused state is final.
    MAX_RING_DOUBLINGS = 2

    def __init__(self, system: CoupledSystem) -> None:
        self.system = system
        self.period = system.mesh_period
        #: RK4 sub-steps per step the last :meth:`advance` took (> 1 only for dampers with state).
        self.substeps = 1

    def advance(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, record_every: int, t0: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate ``n_periods`` mesh periods; returns (t, recorded states, Poincaré states).

        A system with elastic rings takes each step in the RK4 sub-steps its rings need
        (:meth:`CoupledSystem.ring_substeps` at ``y0``: the step is a mesh period's share whatever
        the speed, the rings' fastest rate is not); where a ring refuses a state (a film closing, as an
        unstable ring step does first), the span is taken again with twice the sub-steps, up to
        :attr:`MAX_RING_DOUBLINGS` times, before the refusal stands. The records are at the steps.
        """
        from ersfd import ContactError

        dt = self.period / steps_per_period
        n_sub = self.system.ring_substeps(dt, y0)
        for attempt in range(self.MAX_RING_DOUBLINGS + 1):
            try:
                t, Y, _ = integrate_system(
                    self.system, t0, y0, dt, n_periods * steps_per_period, record_every, n_sub
                )
                break
            except ContactError:
                if not self.system.has_state or attempt == self.MAX_RING_DOUBLINGS:
                    raise
                n_sub *= 2
        self.substeps = n_sub
        return t, Y, Y[:: steps_per_period // record_every]

    def lyapunov(
        self, y0: np.ndarray, n_periods: int, steps_per_period: int, t0: float = 0.0
    ) -> LyapunovResult:
        """Largest Lyapunov exponent from ``y0`` at ``t0`` (:func:`coupled_lyapunov`)."""
        return coupled_lyapunov(self.system, y0, n_periods, steps_per_period, t0)

    @classmethod
    def from_parameters(
        cls,
        gear: Mapping[str, Any],
        damper_p: Mapping[str, Any],
        damper_g: Mapping[str, Any],
    ) -> NativeEngine:
        """Engine from validated unit parameters (FMI names, SI), e.g. one sweep point's.

        Parameters
        ----------
        gear, damper_p, damper_g : mapping
            Parameters of the gear unit and of the dampers on the pinion and gear journals.
        """
        return cls(CoupledSystem.from_units(gear, damper_p, damper_g))
