"""Shooting for a periodic orbit of k forcing periods: Newton on the state at the Poincaré section.

The orbit of period ``T = k T_f`` (T_f the forcing period, the mesh period for the gear pair) is a
fixed point of the return map ``y -> Phi_kT(y)`` taken at forcing phase 0. The continuation works in
scaled coordinates ``z = y / D`` (``D`` = :attr:`OrbitModel.scales`), in which every component is of
order one on the orbit.

**Symmetry** (the gear pair's rigid rotation): the model's ``symmetry(mu)`` gives the directions
``R`` the flow carries along neutrally and the coordinates ``L`` that fix them. The residual is

    G(z, mu) = [ B^T P (Phi(z) - z) ;  L_s (z - z_ref) ]       (n - r  +  r  equations)

with ``P = I - R_s (L_s R_s)^-1 L_s`` the projector off the symmetry (scaled), ``B`` an orthonormal
basis of its range; the last r rows pin the symmetry coordinates at those of the start state (the
rigid rate at 0, the rigid angle where it was). Without them the Newton matrix would be singular (a
rigid rotation of a periodic orbit is periodic too).

**Floquet multipliers**: the eigenvalues of the reduced monodromy ``A = B^T P D^-1 Phi_y D B``
(n - r of them; the symmetry's trivial multipliers, 1 and 1, are left out), ``Phi_y`` from the
model's tangent integration. Stable when every ``|mu| < 1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from gearcosim.study.continuation.model import OrbitFlow, OrbitModel

__all__ = ["ConvergenceError", "Evaluation", "Shooting"]


class ConvergenceError(RuntimeError):
    """Newton did not converge (the message says where and how far it got)."""


@dataclass
class Evaluation:
    """The shooting residual at ``(z, mu)`` and, with derivatives, its Jacobian and the multipliers.

    Attributes
    ----------
    z : ndarray (n,)
        Scaled state at the section.
    mu : float
        Parameter value.
    G : ndarray (n,)
        Residual (scaled units).
    flow : OrbitFlow
        The model's flow over the k periods.
    Gz : ndarray (n, n) or None
        dG/dz.
    Gmu : ndarray (n,) or None
        dG/dmu (forward difference), per parameter unit.
    A : ndarray (n - r, n - r) or None
        Reduced monodromy matrix.
    basis : ndarray (n, n - r)
        Orthonormal basis ``B`` of the reduced coordinates (scaled).
    multipliers : ndarray (n - r,) complex or None
        Floquet multipliers (eigenvalues of ``A``), by decreasing modulus.
    """

    z: np.ndarray
    mu: float
    G: np.ndarray
    flow: OrbitFlow
    basis: np.ndarray
    Gz: np.ndarray | None = None
    Gmu: np.ndarray | None = None
    A: np.ndarray | None = None
    multipliers: np.ndarray | None = None


class Shooting:
    """The period-k shooting problem of a model (scaled coordinates, symmetry removed).

    Parameters
    ----------
    model : OrbitModel
    k : int
        Period multiple (forcing periods per orbit period).
    z_ref : ndarray (n,)
        Scaled state whose symmetry coordinates are kept (the start state of the continuation).
    h_mu : float
        Step of the forward difference in the parameter (parameter units).
    """

    def __init__(self, model: OrbitModel, k: int, z_ref: np.ndarray, h_mu: float) -> None:
        if int(k) < 1:
            raise ValueError(f"Shooting: period multiple k must be >= 1, got {k}")
        self.model = model
        self.k = int(k)
        self.n = int(model.n)
        self.D = np.asarray(model.scales, dtype=float)
        self.z_ref = np.asarray(z_ref, dtype=float).copy()
        self.h_mu = float(h_mu)
        self._red: tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None

    def with_period(self, k: int) -> Shooting:
        """The same problem for period multiple ``k`` (branch switching)."""
        return Shooting(self.model, k, self.z_ref, self.h_mu)

    # -- coordinates -----------------------------------------------------------------------------
    def y(self, z: np.ndarray) -> np.ndarray:
        """SI state of scaled state ``z``."""
        return np.asarray(z) * self.D

    def z(self, y: np.ndarray) -> np.ndarray:
        """Scaled state of SI state ``y``."""
        return np.asarray(y) / self.D

    def reduction(self, mu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(B, B^T P, L_s)`` at ``mu``: basis of the reduced coordinates, its left inverse, the
        symmetry rows (all scaled); recomputed only when the model's symmetry changes."""
        R, L = self.model.symmetry(mu)
        if self._red is not None and np.array_equal(self._red[0], R) and np.array_equal(self._red[1], L):
            return self._red[2]
        n = self.n
        if R.shape[1] == 0:
            red = (np.eye(n), np.eye(n), np.zeros((0, n)))
        else:
            Rs = R / self.D[:, None]
            Ls = L * self.D[None, :]
            P = np.eye(n) - Rs @ np.linalg.solve(Ls @ Rs, Ls)
            B = scipy.linalg.null_space(Ls)
            red = (B, B.T @ P, Ls)
        self._red = (R.copy(), L.copy(), red)
        return red

    def _residual(self, flow: OrbitFlow, z: np.ndarray, mu: float) -> np.ndarray:
        _, Bp, Ls = self.reduction(mu)
        return np.concatenate([Bp @ (self.z(flow.y) - z), Ls @ (z - self.z_ref)])

    # -- evaluation ------------------------------------------------------------------------------
    def evaluate(self, z: np.ndarray, mu: float, derivatives: bool = True) -> Evaluation:
        """Residual at ``(z, mu)``; with ``derivatives`` also dG/dz, dG/dmu and the multipliers."""
        z = np.asarray(z, dtype=float)
        mu = float(mu)
        flow = self.model.flow(self.y(z), mu, self.k, tangents=derivatives)
        G = self._residual(flow, z, mu)
        B, Bp, Ls = self.reduction(mu)
        ev = Evaluation(z=z.copy(), mu=mu, G=G, flow=flow, basis=B)
        if not derivatives:
            return ev
        Phis = flow.Phi * self.D[None, :] / self.D[:, None]
        ev.Gz = np.vstack([Bp @ (Phis - np.eye(self.n)), Ls])
        ev.A = Bp @ Phis @ B
        mult = np.linalg.eigvals(ev.A)
        ev.multipliers = mult[np.argsort(-np.abs(mult), kind="stable")]
        flow_h = self.model.flow(self.y(z), mu + self.h_mu, self.k, tangents=False)
        ev.Gmu = (self._residual(flow_h, z, mu + self.h_mu) - G) / self.h_mu
        return ev

    def newton(self, z0: np.ndarray, mu: float, tol: float, max_iterations: int) -> tuple[Evaluation, int]:
        """Newton at fixed ``mu`` from ``z0``; returns the evaluation at the solution and the number of
        updates.

        Converged when the last update and the residual are both within ``tol`` (max-norm, scaled).

        Raises
        ------
        ConvergenceError
        """
        z = np.asarray(z0, dtype=float).copy()
        step = np.inf
        for it in range(max_iterations + 1):
            ev = self.evaluate(z, mu)
            res = float(np.max(np.abs(ev.G)))
            if step <= tol and res <= tol:
                return ev, it
            if not np.all(np.isfinite(ev.G)) or it == max_iterations:
                break
            assert ev.Gz is not None  # evaluate() with derivatives
            dz = np.linalg.solve(ev.Gz, -ev.G)
            step = float(np.max(np.abs(dz)))
            z = z + dz
        raise ConvergenceError(
            f"no period-{self.k} orbit found at {mu:g}: Newton stopped after {max_iterations} iterations "
            f"with residual {res:.3g} and last correction {step:.3g} (scaled units, tolerance {tol:g})"
        )

    def period_distance(self, ev: Evaluation, j: int) -> float:
        """Max-norm distance (scaled, symmetry removed) between the section states 0 and ``j``: zero when
        the orbit repeats after j forcing periods."""
        _, Bp, _ = self.reduction(ev.mu)
        return float(np.max(np.abs(Bp @ (self.z(ev.flow.sections[j]) - ev.z))))
