"""Pseudo-arclength continuation of periodic orbits in one parameter, with step control.

Unknowns ``X = (z, q)``: the scaled section state and the scaled parameter ``q = mu / mu_scale``
(``mu_scale`` = the largest step, so one unit of arclength is at most one largest step of the
parameter, or one state scale of the orbit). From a point ``X_i`` with unit tangent ``tau_i`` the
predictor is ``X_i + ds tau_i``; the corrector solves by Newton

    G(z, mu) = 0,    tau_i . (X - X_i - ds tau_i) = 0,

whose matrix ``[[G_z, G_q], [tau_i^T]]`` stays regular through folds (where ``G_z`` alone is
singular). The tangent at the new point solves ``[[G_z, G_q], [tau_i^T]] tau = (0, 1)``, normalised
and oriented along ``tau_i``, so the branch is followed around folds without changing direction.

Step control: a corrector that fails (no convergence in ``max_iterations``, or a correction longer
than the step) or a tangent turned by more than ``max_angle`` rejects the step and halves it, down to
``ds_min`` (where any turn is accepted: a corner of a non-smooth branch); when even ``ds_min`` fails,
longer steps are tried (2, 4, 8 ... ``ds_min`` up to ``ds_max``), which hop over the small gaps
a discontinuous residual leaves in the branch (the surrogate damper's evaluation window,
docs/analysis.md); last, a predictor with the tangent's parameter component reversed turns a corner
of more than 90 deg (a fold where the orbit starts to graze the backlash). After an accepted step
the next one grows (x 1.5 after <= 3 corrector updates, x 1.2 after <= 5) up to ``ds_max``, and
shrinks (x 0.7) after more than 7.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from gearcosim.study.continuation.shooting import ConvergenceError, Evaluation, Shooting

__all__ = ["BranchPoint", "Continuation", "StepSettings"]


@dataclass(frozen=True)
class StepSettings:
    """Corrector and step control (scaled units: ``ds`` in state scales / largest parameter steps).

    Attributes
    ----------
    tol : float
        Newton stops when the last correction and the residual are within ``tol`` (max-norm).
    max_iterations : int
        Newton updates per corrector.
    ds0, ds_min, ds_max : float
        Initial, smallest and largest arclength step.
    max_angle : float
        Largest angle between consecutive tangents (rad).
    mu_scale : float
        Parameter units per scaled unit (the largest step).
    """

    tol: float = 1e-8
    max_iterations: int = 12
    ds0: float = 0.25
    ds_min: float = 1e-4
    ds_max: float = 1.0
    max_angle: float = 0.3
    mu_scale: float = 1.0


@dataclass
class BranchPoint:
    """A converged periodic orbit on a branch.

    Attributes
    ----------
    mu : float
        Parameter value.
    z : ndarray (n,)
        Scaled state at the Poincaré section.
    tau : ndarray (n + 1,)
        Unit tangent of the branch in ``(z, q)``, oriented along the continuation.
    multipliers : ndarray complex
        Floquet multipliers (reduced), by decreasing modulus.
    ptp : float
        Peak-to-peak of the observable over the orbit (SI).
    poincare : ndarray (k,)
        The observable at the k section crossings (SI).
    iterations : int
        Newton updates of the corrector.
    ds : float
        Arclength step that reached the point (0 for a start point).
    """

    mu: float
    z: np.ndarray
    tau: np.ndarray
    multipliers: np.ndarray
    ptp: float
    poincare: np.ndarray
    iterations: int = 0
    ds: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle."""
        return bool(np.all(np.abs(self.multipliers) < 1.0))

    @property
    def n_unstable(self) -> int:
        return int(np.sum(np.abs(self.multipliers) > 1.0))

    def X(self, mu_scale: float) -> np.ndarray:
        return np.concatenate([self.z, [self.mu / mu_scale]])

    def to_json(self) -> dict[str, Any]:
        """JSON-able (floats exactly: ``json`` writes the shortest repr that reads back bit-equal)."""
        return {
            "value": float(self.mu),
            "stable": self.stable,
            "n_unstable": self.n_unstable,
            "max_abs_multiplier": float(np.max(np.abs(self.multipliers))),
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "ptp": float(self.ptp),
            "poincare": [float(x) for x in self.poincare],
            "iterations": int(self.iterations),
            "ds": float(self.ds),
            "z": [float(x) for x in self.z],
            "tau": [float(x) for x in self.tau],
            **self.extra,
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> BranchPoint:
        known = {"value", "stable", "n_unstable", "max_abs_multiplier", "multipliers", "ptp", "poincare"}
        known |= {"iterations", "ds", "z", "tau"}
        return cls(
            mu=float(d["value"]),
            z=np.asarray(d["z"], float),
            tau=np.asarray(d["tau"], float),
            multipliers=np.array([complex(a, b) for a, b in d["multipliers"]]),
            ptp=float(d["ptp"]),
            poincare=np.asarray(d["poincare"], float),
            iterations=int(d.get("iterations", 0)),
            ds=float(d.get("ds", 0.0)),
            extra={k: v for k, v in d.items() if k not in known},
        )


class Continuation:
    """Predictor-corrector along the branch of one :class:`Shooting` problem.

    Parameters
    ----------
    shooting : Shooting
    settings : StepSettings
    """

    def __init__(self, shooting: Shooting, settings: StepSettings) -> None:
        self.shooting = shooting
        self.s = settings
        self.n = shooting.n

    def with_shooting(self, shooting: Shooting) -> Continuation:
        return Continuation(shooting, self.s)

    # -- points ----------------------------------------------------------------------------------
    def point(self, ev: Evaluation, tau: np.ndarray, iterations: int = 0, ds: float = 0.0) -> BranchPoint:
        """The branch point of a converged evaluation."""
        assert ev.multipliers is not None  # an evaluation with derivatives
        obs = self.shooting.model.observable
        flow = ev.flow
        return BranchPoint(
            mu=ev.mu,
            z=ev.z.copy(),
            tau=np.asarray(tau, float).copy(),
            multipliers=ev.multipliers.copy(),
            ptp=float(np.ptp(flow.samples)),
            poincare=flow.sections[: self.shooting.k, obs].copy(),
            iterations=iterations,
            ds=ds,
        )

    def extended(self, ev: Evaluation, tau_ref: np.ndarray) -> np.ndarray:
        """``[[G_z, G_q], [tau_ref^T]]`` at an evaluation."""
        assert ev.Gz is not None and ev.Gmu is not None  # an evaluation with derivatives
        top = np.hstack([ev.Gz, (ev.Gmu * self.s.mu_scale)[:, None]])
        return np.vstack([top, tau_ref[None, :]])

    def tangent(self, ev: Evaluation, tau_ref: np.ndarray) -> np.ndarray:
        """Unit tangent at a converged evaluation, oriented along ``tau_ref``."""
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        t = np.linalg.solve(self.extended(ev, tau_ref), rhs)
        t /= np.linalg.norm(t)
        return t if t @ tau_ref >= 0 else -t

    def start(self, z0: np.ndarray, mu: float, direction: float) -> tuple[BranchPoint, Evaluation]:
        """Newton at fixed ``mu`` from ``z0``, and the tangent pointing to increasing (``direction`` > 0)
        or decreasing parameter.

        Raises
        ------
        ConvergenceError
        """
        ev, it = self.shooting.newton(z0, mu, self.s.tol, self.s.max_iterations)
        ref = np.zeros(self.n + 1)
        ref[-1] = 1.0 if direction > 0 else -1.0
        return self.point(ev, self.tangent(ev, ref), it), ev

    def correct(self, X_pred: np.ndarray, tau_ref: np.ndarray, limit: float) -> tuple[Evaluation, int] | None:
        """Corrector on the hyperplane ``tau_ref . (X - X_pred) = 0``; None when it fails.

        A chord iteration: the Jacobian (monodromy and parameter derivative) of the predictor is kept
        while the residual falls at least by half per update, and recomputed otherwise; once
        converged, the derivatives are computed at the solution (the multipliers and the tangent
        need them). ``limit``: largest total correction (max-norm, scaled) before giving up.
        """
        s = self.s
        X = X_pred.copy()
        ev = self._full(X)
        if ev is None:
            return None
        G, fresh, res_old = ev.G, True, np.inf
        step = np.inf
        try:
            lu = scipy.linalg.lu_factor(self.extended(ev, tau_ref), check_finite=False)
            for it in range(s.max_iterations + 1):
                res = float(np.max(np.abs(G)))
                if not np.isfinite(res):
                    return None
                if step <= s.tol and res <= s.tol:
                    if not fresh:
                        ev = self._full(X)
                        if ev is None or float(np.max(np.abs(ev.G))) > s.tol:
                            return None
                    return ev, it
                if it == s.max_iterations:
                    return None
                if not fresh and res > 0.5 * res_old:  # the chord stalls: a new Jacobian here
                    ev = self._full(X)
                    if ev is None:
                        return None
                    G, fresh = ev.G, True
                    lu = scipy.linalg.lu_factor(self.extended(ev, tau_ref), check_finite=False)
                H = np.concatenate([G, [tau_ref @ (X - X_pred)]])
                dX = scipy.linalg.lu_solve(lu, -H, check_finite=False)
                step = float(np.max(np.abs(dX)))
                X = X + dX
                if not np.all(np.isfinite(X)) or float(np.max(np.abs(X - X_pred))) > limit:
                    return None
                res_old = res
                G = self.shooting.evaluate(X[:-1], X[-1] * s.mu_scale, derivatives=False).G
                fresh = False
        except (np.linalg.LinAlgError, ValueError):
            return None
        return None

    def _full(self, X: np.ndarray) -> Evaluation | None:
        """Evaluation with derivatives at ``X``; None when anything is not finite."""
        ev = self.shooting.evaluate(X[:-1], X[-1] * self.s.mu_scale)
        assert ev.Gz is not None and ev.Gmu is not None  # evaluate() with derivatives
        ok = np.all(np.isfinite(ev.G)) and np.all(np.isfinite(ev.Gz)) and np.all(np.isfinite(ev.Gmu))
        return ev if ok else None

    def at_value(
        self, X_guess: np.ndarray, mu: float, tau_ref: np.ndarray
    ) -> tuple[BranchPoint, Evaluation] | None:
        """The branch point at exactly ``parameter = mu`` near ``X_guess`` (the end of a range)."""
        try:
            ev, it = self.shooting.newton(X_guess[:-1], mu, self.s.tol, self.s.max_iterations)
        except (ConvergenceError, np.linalg.LinAlgError):
            return None
        return self.point(ev, self.tangent(ev, tau_ref), it), ev

    def step(self, pt: BranchPoint, ds: float) -> tuple[BranchPoint, Evaluation, float] | None:
        """One accepted step from ``pt`` of at most ``ds``; returns the new point, its evaluation and the
        proposed next step, or None when the step fell below ``ds_min``."""
        s = self.s
        # halving down to ds_min, then (when even ds_min fails) hops of 2, 4, 8 ... ds_min up to the
        # first step: the residual of a surrogate damper has steps where its evaluation window shifts
        # (docs/analysis.md), and the branch a gap of that size that only a longer step crosses
        halving = [ds]
        while halving[-1] > s.ds_min * (1 + 1e-12):
            halving.append(max(s.ds_min, 0.5 * halving[-1]))
        hops = []
        hop = 2.0 * s.ds_min
        while hop <= s.ds_max:
            hops.append(hop)
            hop *= 2.0
        for i, ds in enumerate(halving + hops):
            res = self._try(pt, ds, accept_any_angle=i >= len(halving) - 1)
            if res is not None:
                return res
        # a corner where the branch turns back by more than 90 deg (a fold where the orbit starts to
        # graze the backlash): no point of the branch lies ahead on the hyperplane of the old tangent;
        # the parameter reverses, the state goes on: predictor along the tangent with its parameter
        # component reversed
        turned = pt.tau.copy()
        turned[-1] = -turned[-1]
        for ds in halving:
            res = self._try(pt, ds, accept_any_angle=True, direction=turned)
            if res is not None and np.max(np.abs(res[0].X(s.mu_scale) - pt.X(s.mu_scale))) > 0.25 * ds:
                return res
        return None

    def _try(
        self, pt: BranchPoint, ds: float, accept_any_angle: bool, direction: np.ndarray | None = None
    ) -> tuple[BranchPoint, Evaluation, float] | None:
        """One predictor-corrector attempt of step ``ds`` along ``direction`` (default the tangent);
        the new point and the next step, or None."""
        s = self.s
        d = pt.tau if direction is None else direction / np.linalg.norm(direction)
        res = self.correct(pt.X(s.mu_scale) + ds * d, d, limit=max(ds, 10 * s.tol))
        if res is None:
            return None
        ev, it = res
        try:
            tau = self.tangent(ev, d)
        except np.linalg.LinAlgError:
            return None
        angle = math.acos(min(1.0, max(-1.0, float(tau @ d))))
        if angle > s.max_angle and not accept_any_angle:
            return None
        grow = 1.5 if it <= 3 else 1.2 if it <= 5 else 1.0 if it <= 7 else 0.7
        if angle > 0.5 * s.max_angle:
            grow = min(grow, 1.0)
        return self.point(ev, tau, it, ds), ev, float(min(s.ds_max, max(s.ds_min, ds * grow)))
