"""The compiled RK4 loops of the coupled system: the Python side of :mod:`gearcosim.native.kernels`.

Three loop kinds over the gear kernels (``gearpair.dynamics`` / ``gearpair.series``) and the two
dampers' numba force evaluators ``fn(x, y, vx, vy, data) -> (Fx, Fy)``:

- the state loop (:func:`integrate_with_forces`): RK4 of the 16-state system (24 states with the
  series support, ``gearpair.series``) with both dampers evaluated at every stage;
- the Benettin loop (:func:`benettin`): the state and one tangent vector of the variational
  equation, for the largest Lyapunov exponent;
- the monodromy loop (:func:`tangent_flow`): the state and any number of tangent vectors at once
  (16 for the monodromy matrix of a periodic orbit, docs/analysis.md "Continuation").

The kernels are module-level numba functions stored in numba's disk cache (compiled once per
version of their sources, not once per process); this module groups their arguments
(:func:`kernel_arguments`) and picks the cached kernels when both dampers run the surrogate's
evaluator, the uncached copies otherwise. When a damper offers no numba evaluator, the state loop
falls back to ``gearpair.integrate`` with a Python force callback (the same arithmetic at Python
speed).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gearcosim.status import first_call

__all__ = [
    "FD_STEP",
    "benettin",
    "integrate_system",
    "integrate_with_forces",
    "kernel_arguments",
    "tangent_flow",
]

#: Relative step of the forward difference of the damper force along the tangent (compiled Benettin):
#: truncation ~1e-7 relative, round-off ~1e-16 / 1e-7 ~ 1e-9 relative (well below the halves' error).
#: The kernels' own constant (:data:`gearcosim.native.kernels.FD_STEP`), repeated here so that this
#: module imports numba only when a loop runs.
FD_STEP = 1e-7


def kernel_arguments(system: Any, hooks: tuple[Any, Any, Any, Any]) -> tuple[tuple[Any, ...], Any, Any, bool]:
    """The grouped arguments of the kernels for a system and its compiled dampers.

    Parameters
    ----------
    system : CoupledSystem
    hooks : tuple
        ``(fn_p, data_p, fn_g, data_g)`` of :meth:`CoupledSystem.compiled_dampers`.

    Returns
    -------
    model, fp, fg, cached
        ``model = (packed gear parameters, state layout, data_p, data_g)``, each evaluator as the kernels
        take it (None for the surrogate's), and whether both are the surrogate's (the cached kernels).
    """
    from gearcosim.native.kernels import evaluator, state_layout

    fn_p, data_p, fn_g, data_g = hooks
    lay = state_layout(system.n_state, system.journal_p, system.journal_g)
    model = (system.pair.packed, lay, data_p, data_g)
    fp, fg = evaluator(fn_p), evaluator(fn_g)
    return model, fp, fg, fp is None and fg is None


def _clock(t0: float, dt: float) -> np.ndarray:
    """The kernels' clock ``[t0, dt]`` (s)."""
    return np.array([t0, dt], dtype=np.float64)


def _counts(a: int, b: int) -> np.ndarray:
    """The kernels' counts ``[steps or blocks, every]`` (int64)."""
    return np.array([a, b], dtype=np.int64)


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
        When a damper offers no numba evaluator (use finite differences of the map instead), or for
        a system with the series support (the monodromy loop has the parallel stage only).
    """
    from gearcosim.native import kernels

    hooks = system.compiled_dampers()
    if hooks is None:
        raise ValueError("tangent_flow: both dampers need a numba evaluator (compiled path)")
    if system.pair.series:
        raise ValueError("tangent_flow: the parallel support only (16 states); the series support has 24")
    model, fp, fg, cached = kernel_arguments(system, hooks)
    loop = kernels.monodromy_loop if cached else kernels.MONODROMY_LOOP_ANY
    V0 = np.ascontiguousarray(np.asarray(V0, dtype=float).reshape(-1, system.n_state))
    y0 = np.ascontiguousarray(y0, dtype=float)
    clock = _clock(float(t0), float(dt))
    with first_call(loop, "the monodromy kernel"):
        return loop(y0, V0, clock, _counts(n_steps, int(bool(locate_switches))), model, fp, fg)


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
        from gearcosim.native import kernels

        model, fp, fg, cached = kernel_arguments(system, hooks)
        loop = kernels.state_loop if cached else kernels.STATE_LOOP_ANY
        y0 = np.ascontiguousarray(y0, dtype=float)
        with first_call(loop, "the state kernel"):
            t, y, F = loop(y0, _clock(float(t0), float(dt)), _counts(n_steps, record_every), model, fp, fg)
        return t, y, F, "compiled"
    rings = system.compiled_rings() if getattr(system, "has_state", False) else None
    if rings is not None:  # both dampers elastic rings: the compiled loop of gear and rings
        return _ring_loop(system, rings, (t0, dt), y0, n_steps, record_every)
    if getattr(system, "has_state", False):  # a damper with state: RK4 on the whole state
        from gearpair.integrate import rk4

        t, y = rk4(system.rhs, t0, y0, dt, n_steps, record_every)
        return t, y, None, "callback"
    from gearpair import integrate

    t, y = integrate(system.pair, t0, y0, dt, n_steps, force_fn=system.forces, record_every=record_every)
    return t, y, None, "callback"


def _ring_loop(
    system: Any,
    rings: tuple[np.ndarray, np.ndarray],
    clock: tuple[float, float],
    y0: np.ndarray,
    n_steps: int,
    every: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """The compiled loop of the gear pair and both elastic rings; where a ring refuses a state in it,
    that step again in Python, which raises the ring's own :class:`ersfd.ContactError` (its numbers)."""
    from gearcosim.native import kernels
    from gearpair.integrate import rk4

    ring_at = (system.ring_p.start, system.ring_g.start)
    lay = kernels.state_layout(system.n_state, system.journal_p, system.journal_g, ring_at)
    model = (system.pair.packed, lay, rings[0], rings[1])
    t0, dt = clock
    y0 = np.ascontiguousarray(y0, dtype=float)
    with first_call(kernels.ring_state_loop, "the elastic-ring state kernel"):
        t, y, F, failed, y_fail = kernels.ring_state_loop(
            y0, _clock(float(t0), float(dt)), _counts(n_steps, every), model
        )
    if failed >= 0:
        rk4(system.rhs, t0 + failed * dt, y_fail, dt, 1, 1)  # raises the ring's error
        from ersfd import ContactError

        raise ContactError(
            f"t = {t0 + failed * dt:.9g} s: a damper's elastic ring refused a state (compiled)"
        )
    return t, y, F, "compiled"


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
    *,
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
    from gearcosim.native import kernels

    model, fp, fg, cached = kernel_arguments(system, hooks)
    loop = kernels.benettin_loop if cached else kernels.BENETTIN_LOOP_ANY
    y0 = np.ascontiguousarray(y0, dtype=float)
    v0 = np.ascontiguousarray(v0, dtype=float)
    P = np.ascontiguousarray(projector, dtype=float)
    clock = _clock(float(t0), float(dt))
    with first_call(loop, "the Lyapunov kernel"):
        return loop(y0, v0, P, clock, _counts(n_blocks, renorm_every), model, fp, fg)
