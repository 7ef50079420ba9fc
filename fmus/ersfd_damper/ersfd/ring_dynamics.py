"""Time integration of the elastic ring's state: an L-stable implicit step, and driven orbits.

The ring's state rate ``z' = f(x, y, vx, vy, z)`` (:meth:`ersfd.elastic_ring.ElasticERSFD.rate`; ``z``
the node displacements, with inertia also their velocities) is stiff:
a boss in contact relaxes at ``k_contact / c`` (~1e5-1e6 1/s for the default contact stiffness
against the local film damping), far faster than the journal moves. The step is Alexander's
two-stage, second-order, L-stable SDIRK (``gamma = 1 - 1/sqrt 2``; stiff modes are damped, not
amplified, at any step) with a Newton iteration per stage whose Jacobian ``df/dz`` is the model's
(``RingRate.jacobian``: massless ``D^-1 (K_d + K_contact)``, ``D = dQ_film/dd'`` the films' damping on
the ring; with inertia the second-order system's; the film geometry's own dependence on ``d`` left
out), formed at every iterate.

With its mass the ring is stiff only near contact (the films' damping grows as ``h^-3``): elsewhere
:func:`advance` with a ``max_step`` takes explicit RK4 steps within the ring's stability bound
(:meth:`ersfd.elastic_ring.ElasticERSFD.rate_bound`), fourth order and resolving the ring's fast
boss-contact modes, and the implicit step where the bound would need too many of them.

The journal's motion over a step is the caller's: a function ``journal(tau) -> (x, y, vx, vy)`` for
``tau`` in ``[0, h]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .result import ContactError
from .ring_films import solve_dense

__all__ = ["RingStep", "advance", "drive", "ring_step", "rk4_step"]

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
#: Simplified-Newton iterations per stage before the step is refused.
MAX_STAGE_NEWTON = 12
#: Stage convergence: largest node update below this fraction of the inner clearance.
STAGE_TOL = 5e-8

Journal = Callable[[float], tuple[float, float, float, float]]


@dataclass
class RingStep:
    """Result of one ring step: the new state, its rate, and the work done."""

    state: np.ndarray
    state_rate: np.ndarray
    newton: int


def ring_step(model, d: np.ndarray, h: float, journal: Journal) -> RingStep:
    """Advance the ring state ``d`` (m) by ``h`` (s) with the journal moving as ``journal(tau)``.

    Parameters
    ----------
    model : ersfd.elastic_ring.ElasticERSFD
    d : ndarray (n_state,)
        Ring node displacements at the step's start, m.
    h : float
        Step, s (> 0).
    journal : callable
        ``tau -> (x, y, vx, vy)`` (m, m/s) over ``[0, h]``.

    Raises
    ------
    RingStepError
        A stage's Newton iteration does not converge (the step is too long for the contacts'
        switching: :func:`advance` halves it).
    ContactError
        The journal itself, or the ring at the stage's base point, closes a film.
    """
    if not (h > 0 and math.isfinite(h)):
        raise ValueError(f"ring step h must be a finite number > 0 (s); got {h!r}")
    d = np.asarray(d, dtype=float)
    tol = STAGE_TOL * model.params.c1
    rr0 = model.rate(*journal(0.0), d)
    stages = []
    guess_rate = rr0.state_rate
    total = 0
    for i, c in enumerate((GAMMA, 1.0)):
        base = d.copy()
        if i == 1:
            base += (1.0 - GAMMA) * h * stages[0]
        state = journal(c * h)
        # predictor: the last rate carried over the stage; where it closes a film (a stiff start, a
        # jump of the journal) the stage's base point, from which Newton's first step is the
        # linearly implicit Euler step
        try:
            z = d + c * h * guess_rate
            rr = model.rate(*state, z)
        except ContactError:
            z = base.copy()
            rr = model.rate(*state, z)
        z, rr, it = _solve_stage(model, state, z, rr, base=base, h=h, tol=tol, stage=i + 1)
        total += it
        stages.append(rr.state_rate)
        guess_rate = rr.state_rate
    return RingStep(z, stages[1], total)


def _solve_stage(model, state, z: np.ndarray, rr, *, base: np.ndarray, h: float, tol: float, stage: int):
    """Newton's iteration on the SDIRK stage ``z = base + GAMMA h f(z)`` from ``z`` (m) and its rate
    ``rr`` (:class:`ersfd.elastic_ring.RingRate`), the journal at ``state`` (m, m/s); ``tol`` (m) on
    the residual's largest entry. Returns the stage, its rate and the iterations.

    Raises
    ------
    RingStepError
        No convergence in :data:`MAX_STAGE_NEWTON` iterations, or no descent.
    """
    g = z - base - GAMMA * h * rr.state_rate
    gn = float(np.linalg.norm(g))
    it = 0
    while np.max(np.abs(g)) > tol:
        it += 1
        if it > MAX_STAGE_NEWTON:
            raise RingStepError(
                f"elastic ring: stage {stage} of a {h:.6g} s step did not converge in {MAX_STAGE_NEWTON} "
                f"iterations (residual {np.max(np.abs(g)):.3g} m); take a shorter step"
            )
        # Newton with the contact set and film damping where the iterate is, and a backtracking
        # line search on the stage residual: a contact that opens or closes makes the rate
        # piecewise smooth, and full steps can cycle across the kink
        A = np.eye(model.n_state) - GAMMA * h * rr.jacobian
        dz = solve_dense(A, g[:, None])[:, 0]
        z, rr, g, gn = _line_search(model, state, z, dz, g, gn, base=base, h=h, stage=stage)
    return z, rr, it


def _line_search(
    model,
    state,
    z: np.ndarray,
    dz: np.ndarray,
    g: np.ndarray,
    gn: float,
    *,
    base: np.ndarray,
    h: float,
    stage: int,
):
    """The backtracking step ``z - alpha dz`` (m) of a stage's Newton iteration (:func:`_solve_stage`)
    that lowers the residual norm ``gn`` of ``g``: the new iterate, its rate, residual and norm.

    Raises
    ------
    RingStepError
        No descent in 20 halvings.
    """
    alpha = 1.0
    for _ in range(20):
        zt = z - alpha * dz
        try:
            rrt = model.rate(*state, zt)
        except ContactError:  # the trial closes a film: a shorter step along dz
            alpha *= 0.5
            continue
        gt = zt - base - GAMMA * h * rrt.state_rate
        gtn = float(np.linalg.norm(gt))
        if gtn < (1.0 - 1e-4 * alpha) * gn:
            return zt, rrt, gt, gtn
        alpha *= 0.5
    raise RingStepError(
        f"elastic ring: stage {stage} of a {h:.6g} s step: no descent (residual "
        f"{np.max(np.abs(g)):.3g} m); take a shorter step"
    )


#: Halvings of a step whose stage Newton fails before the failure is reported.
MAX_HALVINGS = 10


class RingStepError(RuntimeError):
    """A ring step's stage Newton failed (see :func:`ring_step`)."""


#: Largest ``h * rate`` of an explicit ring step (:meth:`ersfd.elastic_ring.ElasticERSFD.rate_bound`;
#: classical RK4's stability boundary is about 2.8 on the real and the imaginary axis).
RK4_LIMIT = 2.0
#: Explicit steps per sub-step of ``max_step`` beyond which the implicit step is taken instead (where
#: the films' damping makes the ring stiff: near contact).
EXPLICIT_FACTOR = 4
#: RK4 steps a sub-step takes on the bound without the films' damping before the tight bound (which
#: forms the damping, ~9 film evaluations, the cost of ~2 RK4 steps) is asked for a smaller number.
CHEAP_STEPS = 3


def rk4_step(model, d: np.ndarray, h: float, journal: Journal, k1: np.ndarray | None = None) -> RingStep:
    """One classical RK4 step of the ring state over ``h`` (s), the journal moving as ``journal(tau)``;
    ``k1`` the state rate at the start if the caller has it. ``RingStep.state_rate`` is the last
    stage's rate (at ``d + h k3``). Stable for ``h * model.rate_bound(...) <=`` :data:`RK4_LIMIT`: the
    caller's check (:func:`advance`).

    Raises
    ------
    ContactError
        A stage closes a film.
    """
    if k1 is None:
        k1 = model.state_rate(*journal(0.0), d)
    k2 = model.state_rate(*journal(0.5 * h), d + 0.5 * h * k1)
    k3 = model.state_rate(*journal(0.5 * h), d + 0.5 * h * k2)
    k4 = model.state_rate(*journal(h), d + h * k3)
    return RingStep(d + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), k4, 0)


def advance(model, d: np.ndarray, h: float, journal: Journal, max_step: float | None = None) -> RingStep:
    """Advance the ring state ``d`` over ``h`` (s), the journal moving as ``journal(tau)``.

    Without ``max_step``: one implicit step (:func:`ring_step`), halved (recursively, up to
    :data:`MAX_HALVINGS` times) where a stage's Newton iteration fails: a contact that opens or closes
    within the step, or a transient faster than the step, is resolved by shorter steps rather than
    refused.

    With ``max_step`` (s): ``h`` in ``n = ceil(h / max_step)`` equal sub-steps. A ring with its mass takes
    each sub-step in explicit RK4 steps, as many as its fastest rate there needs
    (``h_rk4 * rate_bound <=`` :data:`RK4_LIMIT`, the bound with every contact closed, at the sub-step's
    start: the cheap bound of a rate without the films' damping, the tight one with it where the cheap
    one asks for more than :data:`CHEAP_STEPS`),
    fourth order and resolving the ring's boss-contact modes (~30 kHz at the defaults) that
    the L-stable implicit step damps; where that takes more than :data:`EXPLICIT_FACTOR` of them (the
    films near contact make the ring stiff), or a stage closes a film, the sub-step is the implicit
    one. The massless ring is stiff by nature: implicit sub-steps.
    """

    def go(d, t0, h, depth):
        try:
            return ring_step(model, d, h, lambda tau: journal(t0 + tau))
        except RingStepError:
            if depth >= MAX_HALVINGS:
                raise
            a = go(d, t0, 0.5 * h, depth + 1)
            b = go(a.state, t0 + 0.5 * h, 0.5 * h, depth + 1)
            return RingStep(b.state, b.state_rate, a.newton + b.newton)

    d = np.asarray(d, dtype=float)
    if max_step is None:
        return go(d, 0.0, h, 0)
    if not (math.isfinite(max_step) and max_step > 0):
        raise ValueError(f"max_step must be a finite number > 0 (s) or None; got {max_step!r}")
    n = max(1, math.ceil(h / max_step * (1.0 - 1e-12)))
    hs = h / n
    step = RingStep(d, np.zeros_like(d), 0)
    newton = 0
    for i in range(n):
        t0 = i * hs
        step = None if model.M_inv is None else _explicit(model, d, t0, hs, journal)
        if step is None:
            step = go(d, t0, hs, 0)
        d, newton = step.state, newton + step.newton
    return RingStep(d, step.state_rate, newton)


def _explicit(model, d: np.ndarray, t0: float, h: float, journal: Journal) -> RingStep | None:
    """The sub-step ``[t0, t0 + h]`` in RK4 steps (:func:`advance`), or None where it must be implicit."""
    try:
        k1, hmin = model.state_rate_hmin(*journal(t0), d)
    except ContactError:
        return None
    m = max(1, math.ceil(h * model.cheap_rate_bound(hmin) / RK4_LIMIT))
    if m > CHEAP_STEPS:  # the bound without the films' damping is loose near contact: the tight one
        m = max(1, math.ceil(h * model.rate_bound(model.rate(*journal(t0), d)) / RK4_LIMIT))
    if m > EXPLICIT_FACTOR:
        return None
    he = h / m
    try:
        for j in range(m):
            tj = t0 + j * he
            if j:
                k1 = model.state_rate(*journal(tj), d)
            step = rk4_step(model, d, he, lambda tau, tj=tj: journal(tj + tau), k1)
            d = step.state
    except ContactError:
        return None
    return step


def drive(
    model,
    orbit: Callable[[float], tuple[float, float, float, float]],
    t: np.ndarray,
    d0: np.ndarray | None = None,
    substeps: int = 1,
) -> dict[str, np.ndarray]:
    """Drive the damper along a prescribed journal orbit and record forces and ring states.

    Parameters
    ----------
    model : ersfd.elastic_ring.ElasticERSFD
    orbit : callable
        ``t -> (x, y, vx, vy)`` (s -> m, m/s).
    t : ndarray
        Sample times, s (increasing); the ring is integrated between them in ``substeps`` steps.
    d0 : ndarray, optional
        Ring state at ``t[0]`` (default: the static ring at the orbit's first position).
    substeps : int
        Ring steps between two samples.

    Returns
    -------
    dict
        ``t`` (s), ``Fx, Fy`` (N, the model's journal force), ``Fx_ring, Fy_ring`` (N), ``state``
        ((n, n_state)), ``d`` (m, (n, n_nodes)), ``d_dot`` (m/s, (n, n_nodes)), ``contact_inner`` (N,
        (n, n_boss)), ``power`` (W, the power the journal puts into the damper, ``-(Fx vx + Fy vy)``
        of the total force).
    """
    t = np.asarray(t, dtype=float)
    x0, y0, _, _ = orbit(float(t[0]))
    d = model.static_ring(x0, y0) if d0 is None else np.asarray(d0, dtype=float).copy()
    keys = ("Fx", "Fy", "Fx_ring", "Fy_ring", "state", "d", "d_dot", "contact_inner", "power")
    out = {k: [] for k in keys}
    for k in range(len(t)):
        if k:
            h = (t[k] - t[k - 1]) / substeps
            for j in range(substeps):
                t0 = t[k - 1] + j * h
                d = advance(model, d, h, lambda tau, t0=t0: orbit(t0 + tau)).state
        x, y, vx, vy = orbit(float(t[k]))
        rr = model.rate(x, y, vx, vy, d, linearise=False)
        r = rr.result
        fin_x = r.Fx if model.journal_force == "total" else r.Fx + r.Fx_ring
        fin_y = r.Fy if model.journal_force == "total" else r.Fy + r.Fy_ring
        out["Fx"].append(r.Fx)
        out["Fy"].append(r.Fy)
        out["Fx_ring"].append(r.Fx_ring)
        out["Fy_ring"].append(r.Fy_ring)
        out["state"].append(d.copy())
        out["d"].append(model.displacements(d).copy())
        out["d_dot"].append(rr.velocity)
        out["contact_inner"].append(rr.contact_inner)
        out["power"].append(-(fin_x * vx + fin_y * vy))
    res = {k: np.asarray(v) for k, v in out.items()}
    res["t"] = t
    return res
