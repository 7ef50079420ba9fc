"""Bifurcations of periodic orbits along a branch: detection, refinement, switching at period-doublings.

Detection between two consecutive points ``a, b`` (test functions of
:mod:`gearcosim.analysis.floquet`, each continuous along the branch):

- **fold** (a real multiplier through +1; a jump of the brute-force sweep): the parameter component
  of the tangent changes sign (the branch turns back);
- **branch point** (a real multiplier through +1 without a fold): :func:`fold_test` changes sign;
- **period-doubling** (a real multiplier through -1): :func:`flip_test` changes sign;
- **Neimark-Sacker** (a complex pair through the unit circle: a torus, quasi-periodic motion):
  :func:`torus_test` (the product of ``mu_i mu_j - 1`` over all pairs) changes sign; a sign change whose
  refined crossing pair is real (a neutral saddle, ``mu_i mu_j = 1``) is dropped.

Refinement: Illinois regula falsi on the arclength ``s`` between ``a`` and ``b`` (each trial point
corrected onto the branch on the hyperplane of ``a``'s tangent) until the bracket is shorter than
``REFINE_WIDTH`` (scaled arclength) or the test function vanishes. A bifurcation is **smooth** when the
test function goes to zero at the refined point (``|psi| <= SMOOTH_PSI``, or below 2 % of its value at
the nearer of ``a``, ``b``); otherwise a multiplier jumps
across the unit circle there (a discontinuity-induced bifurcation, e.g. where the orbit starts to
graze the backlash), which is reported as such.

Branch switching at a period-doubling: the eigenvector ``w`` of the reduced monodromy for the
multiplier at -1, lifted to the state, ``dz = B w``. The period-2k orbits branch off along
``(dz, 0)``: the predictor ``X* + h (dz, 0)``, corrected by the period-2k problem on the hyperplane
normal to ``(dz, 0)``, lands on the period-2k branch; it is accepted when it does not repeat after k
periods (distance > ``h / 10``), else ``h`` is raised x 4 (up to 3 times).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gearcosim.analysis.floquet import crossing_multiplier, flip_test, fold_test, torus_pair, torus_test
from gearcosim.study.continuation.arclength import BranchPoint, Continuation
from gearcosim.study.continuation.shooting import Evaluation

__all__ = ["KINDS", "Bifurcation", "detect", "refine", "switch_at_period_doubling"]

#: Bifurcation kinds, as written in ``branch.json``.
KINDS = ("fold", "branch-point", "period-doubling", "neimark-sacker")

#: Refinement stops when the bracket is shorter than this (scaled arclength).
REFINE_WIDTH = 1e-7
#: Largest refinement iterations.
REFINE_ITERATIONS = 40
#: A refined test function at most this far from zero is a smooth crossing.
SMOOTH_PSI = 1e-3


@dataclass
class Bifurcation:
    """A located bifurcation.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    point : BranchPoint
        The orbit at the refined location.
    crossing : complex
        The multiplier that crossed, at the refined location.
    smooth : bool
        The test function vanishes there (False: a multiplier jumps across the unit circle).
    psi : float
        The test function at the refined location.
    after : int
        Index of the branch point after which it lies.
    """

    kind: str
    point: BranchPoint
    crossing: complex
    smooth: bool
    psi: float
    after: int

    def to_json(self, segment: str, period: int) -> dict[str, Any]:
        return {
            "type": self.kind,
            "value": float(self.point.mu),
            "multiplier": [float(self.crossing.real), float(self.crossing.imag)],
            "abs_multiplier": float(abs(self.crossing)),
            "smooth": bool(self.smooth),
            "psi": float(self.psi),
            "ptp": float(self.point.ptp),
            "poincare": [float(x) for x in self.point.poincare],
            "segment": segment,
            "period": int(period),
            "after_point": int(self.after),
            "point": self.point.to_json(),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Bifurcation:
        return cls(
            kind=d["type"],
            point=BranchPoint.from_json(d["point"]),
            crossing=complex(*d["multiplier"]),
            smooth=bool(d["smooth"]),
            psi=float(d["psi"]),
            after=int(d["after_point"]),
        )


def _psi(kind: str) -> Callable[[BranchPoint], float]:
    if kind == "fold":
        return lambda p: float(p.tau[-1])
    if kind == "branch-point":
        return lambda p: fold_test(p.multipliers)
    if kind == "period-doubling":
        return lambda p: flip_test(p.multipliers)
    return lambda p: torus_test(p.multipliers)


def detect(a: BranchPoint, b: BranchPoint) -> list[str]:
    """Kinds of bifurcation whose test function changes sign between consecutive points ``a, b``."""
    out = []
    fold = np.sign(a.tau[-1]) * np.sign(b.tau[-1]) < 0
    if fold:
        out.append("fold")
    elif np.sign(fold_test(a.multipliers)) != np.sign(fold_test(b.multipliers)):
        out.append("branch-point")
    for kind in ("period-doubling", "neimark-sacker"):
        f = _psi(kind)
        if np.sign(f(a)) != np.sign(f(b)):
            out.append(kind)
    return out


def _crosses_circle(p: BranchPoint, q: BranchPoint) -> bool:
    """The pairs whose product is nearest 1 at ``p`` and ``q`` are complex pairs on both sides of the
    unit circle (a Neimark-Sacker crossing between them, not a neutral saddle or a collision)."""
    out = []
    for pt in (p, q):
        m1, m2 = torus_pair(pt.multipliers)
        if m1.imag == 0 or abs(m1 - np.conj(m2)) > 1e-9 * max(1.0, abs(m1)):
            return False
        out.append(abs(m1) - 1.0)
    return out[0] * out[1] <= 0


def refine(cont: Continuation, a: BranchPoint, b: BranchPoint, kind: str, after: int) -> Bifurcation | None:
    """Locate a bifurcation of ``kind`` between consecutive points ``a`` and ``b``.

    A trial point whose corrector fails (a step of the surrogate's residual) is moved by a twentieth of
    the bracket, up to four times. Returns None for a torus-test sign change that is no Neimark-Sacker
    crossing (a neutral saddle: the crossing pair is real).
    """
    f = _psi(kind)
    X0 = a.X(cont.s.mu_scale)
    lo, hi = 0.0, float(b.ds)
    f_lo, f_hi = f(a), f(b)
    f0 = min(abs(f_lo), abs(f_hi))
    p_lo, p_hi = a, b
    best, f_best = (a, f_lo) if abs(f_lo) <= abs(f_hi) else (b, f_hi)
    side = 0
    for _ in range(REFINE_ITERATIONS):
        if hi - lo <= REFINE_WIDTH or f_best == 0.0:
            break
        s = (lo * f_hi - hi * f_lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        res = None
        for shift in (0.0, 0.05, -0.05, 0.1, -0.1):
            st = min(hi - 0.01 * (hi - lo), max(lo + 0.01 * (hi - lo), s + shift * (hi - lo)))
            res = cont.correct(X0 + st * a.tau, a.tau, limit=max(b.ds, 10 * cont.s.tol))
            if res is not None:
                s = st
                break
        if res is None:
            break
        ev, it = res
        pt = cont.point(ev, cont.tangent(ev, a.tau), it, s)
        fs = f(pt)
        if abs(fs) < abs(f_best):
            best, f_best = pt, fs
        if np.sign(fs) == np.sign(f_lo):
            lo, f_lo, p_lo = s, fs, pt
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi, p_hi = s, fs, pt
            if side == 1:
                f_lo *= 0.5
            side = 1
    smooth = abs(f_best) <= SMOOTH_PSI or abs(f_best) <= 0.02 * f0
    if kind == "neimark-sacker" and not _crosses_circle(p_lo, p_hi):
        return None
    return Bifurcation(
        kind=kind,
        point=best,
        crossing=crossing_multiplier(best.multipliers, kind),
        smooth=smooth,
        psi=float(f_best),
        after=after,
    )


def flip_vector(ev: Evaluation) -> np.ndarray:
    """Unit eigenvector (scaled state) of the reduced monodromy for the multiplier nearest -1."""
    assert ev.A is not None  # an evaluation with derivatives
    vals, vecs = np.linalg.eig(ev.A)
    j = int(np.argmin(np.abs(vals + 1.0)))
    w = np.real(vecs[:, j])
    dz = ev.basis @ w
    return dz / np.linalg.norm(dz)


def switch_at_period_doubling(
    cont: Continuation, bif: Bifurcation, h: float
) -> tuple[Continuation, BranchPoint, Evaluation] | None:
    """The first point of the period-2k branch born at a period-doubling of the period-k branch.

    Parameters
    ----------
    cont : Continuation
        The period-k continuation.
    bif : Bifurcation
        A refined period-doubling of it.
    h : float
        First offset along the flip eigenvector (scaled).

    Returns
    -------
    (continuation of period 2k, its first point, its evaluation), or None when no period-2k orbit
    was found.
    """
    k = cont.shooting.k
    pt = bif.point
    ev = cont.shooting.evaluate(pt.z, pt.mu)
    dz = flip_vector(ev)
    cont2 = cont.with_shooting(cont.shooting.with_period(2 * k))
    t_ref = np.concatenate([dz, [0.0]])
    X_star = pt.X(cont.s.mu_scale)
    for trial in range(4):
        hh = h * 4.0**trial
        res = cont2.correct(X_star + hh * t_ref, t_ref, limit=10 * hh + 1.0)
        if res is None:
            continue
        ev2, it = res
        if cont2.shooting.period_distance(ev2, k) > 0.1 * hh:
            tau = cont2.tangent(ev2, t_ref)
            first = cont2.point(ev2, tau, it, hh)
            return cont2, first, ev2
    return None
