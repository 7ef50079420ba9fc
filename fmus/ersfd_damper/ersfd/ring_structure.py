"""The elastic ring as a structure: a thin circular ring, reduced onto nodes at and between its bosses.

The ring is a thin, inextensional-in-bending circular ring of mean radius ``R_m = Rj + c1 + t / 2``
(neutral axis), bending stiffness ``EI = E L t^3 / 12`` and hoop stiffness ``EA = E L t``. Its radial
displacement (outward positive, the same at the inner and outer surface: ``t << R_m``) is a Fourier
series ``w(theta) = a_0 + sum_n (a_n cos n theta + b_n sin n theta)`` whose strain energy is diagonal:

* ``n = 0`` (breathing, hoop strain ``w / R_m``): ``K_0 = 2 pi EA / R_m``;
* ``n = 1`` (rigid translation of the ring): ``K_1 = 0``;
* ``n >= 2`` (inextensional bending, curvature change ``(w + w'') / R_m^2``):
  ``K_n = pi EI (n^2 - 1)^2 / R_m^3``.

A radial point force ``P`` (N, outward) at ``theta_k`` does the generalised work ``P psi_m(theta_k)``;
a pressure ``p`` (Pa) on a surface of radius ``r`` does ``int int p psi_m r dtheta dz``.

**Reduction (the ring's generalised coordinates).** The ring is loaded by point contacts at its
``2 n_boss`` bosses and by the two films between them. Its state is the radial displacement ``d`` at
``n_nodes = 2 n_boss n_per`` nodes, equally spaced, ``n_per`` per gap between an inner and an outer
boss (inner boss ``k`` at node ``2 k n_per``, outer boss ``k`` at node ``(2 k + 1) n_per``). Between the
nodes the ring takes the least-strain-energy shape through them: ``w = S d`` minimises ``a^T K a / 2``
subject to ``w(theta_i) = d_i`` (exact Fourier stiffness truncated at ``n_fourier`` harmonics). For
loads applied at the nodes (the boss contacts) this is the exact static solution of the ring, at and
between the nodes (the static shapes span the ring's response to nodal point loads); the films, which
load the ring between the bosses, are projected onto those shapes (a Ritz approximation, refined by
``n_per``). The reduced stiffness is ``K_d = S^T K S`` (N/m, symmetric, positive semi-definite, its
null space the rigid translation).

Everything here is linear, pure geometry and material: no films, no contacts, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = [
    "RingStructure",
    "diametral_closed_form",
    "fourier_basis",
    "fourier_stiffness",
]

#: Harmonics of the exact ring behind the reduction (shapes converge as n^-4: 1e-8 relative at 256).
N_FOURIER = 256


def fourier_basis(theta: np.ndarray, n_fourier: int) -> np.ndarray:
    """Basis ``[1, cos theta, sin theta, ..., cos N theta, sin N theta]`` at ``theta`` (rad):
    shape ``theta.shape + (2 N + 1,)``."""
    th = np.asarray(theta, dtype=float)[..., None]
    n = np.arange(1, n_fourier + 1)
    out = np.empty((*th.shape[:-1], 2 * n_fourier + 1))
    out[..., 0] = 1.0
    out[..., 1::2] = np.cos(n * th)
    out[..., 2::2] = np.sin(n * th)
    return out


def fourier_stiffness(EI: float, EA: float, R_m: float, n_fourier: int) -> np.ndarray:
    """Diagonal generalised stiffness (N/m) of the Fourier coefficients of :func:`fourier_basis`."""
    n = np.arange(1, n_fourier + 1, dtype=float)
    kn = math.pi * EI * (n**2 - 1.0) ** 2 / R_m**3
    out = np.empty(2 * n_fourier + 1)
    out[0] = 2.0 * math.pi * EA / R_m
    out[1::2] = kn
    out[2::2] = kn
    return out


def diametral_closed_form(P: float, R_m: float, EI: float) -> tuple[float, float]:
    """Thin inextensional ring under two opposed inward point forces ``P`` (N): the shortening of the
    loaded diameter and the lengthening of the diameter normal to it (m), the curved-beam closed forms
    ``(pi/4 - 2/pi) P R^3 / EI`` and ``(2/pi - 1/2) P R^3 / EI`` (Timoshenko, Strength of Materials I,
    art. 84; Roark, Formulas for Stress and Strain, ring case 1)."""
    s = P * R_m**3 / EI
    return (math.pi / 4 - 2 / math.pi) * s, (2 / math.pi - 0.5) * s


@dataclass(frozen=True)
class RingStructure:
    """The thin ring of an ERSFD, reduced onto ``2 n_boss n_per`` nodes (module docstring).

    Parameters
    ----------
    R_m : float
        Mean (neutral-axis) radius, m.
    EI : float
        Bending stiffness of the cross-section, N m^2.
    EA : float
        Hoop (axial) stiffness of the cross-section, N.
    n_boss : int
        Inner bosses (= outer bosses).
    theta0 : float
        Angle of inner boss 0, rad.
    n_per : int
        Nodes per gap between an inner and the next outer boss (>= 1).
    n_fourier : int
        Harmonics of the exact ring behind the reduction.
    """

    R_m: float
    EI: float
    EA: float
    n_boss: int
    theta0: float = 0.0
    n_per: int = 1
    n_fourier: int = N_FOURIER

    def __post_init__(self) -> None:
        for name in ("R_m", "EI", "EA"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"RingStructure.{name} must be a finite number > 0 (SI); got {v!r}")
        if not (isinstance(self.n_per, int) and 1 <= self.n_per <= 16):
            raise ValueError(f"ring nodes per gap n_per must be an integer in [1, 16]; got {self.n_per!r}")
        if self.n_fourier < 2 * self.n_nodes:
            raise ValueError(f"n_fourier = {self.n_fourier} must be >= 2 n_nodes = {2 * self.n_nodes}")

    @classmethod
    def from_params(cls, p, n_per: int = 1, n_fourier: int = N_FOURIER) -> RingStructure:
        """The ring of :class:`ersfd.ERSFDParams` ``p`` (``E``, ``L``, ``t``, ``Rj``, ``c1``, bosses)."""
        inertia = p.L * p.t**3 / 12.0
        return cls(
            R_m=p.Rj + p.c1 + 0.5 * p.t,
            EI=p.E * inertia,
            EA=p.E * p.L * p.t,
            n_boss=p.n_boss,
            theta0=p.theta0,
            n_per=n_per,
            n_fourier=n_fourier,
        )

    # -- nodes -------------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        """Number of ring coordinates ``2 n_boss n_per``."""
        return 2 * self.n_boss * self.n_per

    @cached_property
    def node_theta(self) -> np.ndarray:
        """Node angles, rad (inner boss ``k`` at node ``2 k n_per``)."""
        return self.theta0 + (math.pi / (self.n_boss * self.n_per)) * np.arange(self.n_nodes)

    @cached_property
    def inner_nodes(self) -> np.ndarray:
        """Node index of every inner boss."""
        return 2 * self.n_per * np.arange(self.n_boss)

    @cached_property
    def outer_nodes(self) -> np.ndarray:
        """Node index of every outer boss."""
        return self.inner_nodes + self.n_per

    # -- reduction ---------------------------------------------------------------------------
    @cached_property
    def _fourier_K(self) -> np.ndarray:
        return fourier_stiffness(self.EI, self.EA, self.R_m, self.n_fourier)

    @cached_property
    def shape_coefficients(self) -> np.ndarray:
        """``S`` (2 N + 1, n_nodes): Fourier coefficients of the least-energy shape of unit node
        displacements (column j: ``d = e_j``)."""
        K = self._fourier_K
        B = fourier_basis(self.node_theta, self.n_fourier)  # (n_nodes, M)
        m, n = K.size, self.n_nodes
        # KKT of min a^T K a / 2 s.t. B a = d; K is diagonal (rigid translation: 0), so eliminate
        # the energetic coefficients and keep the two of n = 1 with the multipliers.
        A = np.zeros((m + n, m + n))
        A[:m, :m] = np.diag(K)
        A[:m, m:] = B.T
        A[m:, :m] = B
        rhs = np.zeros((m + n, n))
        rhs[m:, :] = np.eye(n)
        return np.linalg.solve(A, rhs)[:m]

    @cached_property
    def stiffness(self) -> np.ndarray:
        """Reduced stiffness ``K_d = S^T K S`` (N/m), symmetric, its null space the rigid translation."""
        S = self.shape_coefficients
        Kd = S.T @ (self._fourier_K[:, None] * S)
        return 0.5 * (Kd + Kd.T)

    def mass(self, mass_per_length: float) -> np.ndarray:
        """Reduced (consistent) mass matrix ``M_d = S^T diag(m_n) S`` (kg) of the ring of ``rho A``
        = ``mass_per_length`` (kg/m), radial and tangential inertia: ``m_0 = 2 pi R_m rho A``
        (breathing, no tangential motion), ``m_n = pi R_m rho A (1 + 1/n^2)`` for ``n >= 1`` (the
        inextensional tangential motion ``v' = -w`` adds ``1/n^2``; ``n = 1`` gives the ring's whole
        mass for a translation)."""
        if not (math.isfinite(mass_per_length) and mass_per_length > 0):
            raise ValueError(f"mass per length must be a finite number > 0 (kg/m); got {mass_per_length!r}")
        n = np.arange(1, self.n_fourier + 1, dtype=float)
        mn = math.pi * self.R_m * mass_per_length * (1.0 + 1.0 / n**2)
        m = np.empty(2 * self.n_fourier + 1)
        m[0] = 2.0 * math.pi * self.R_m * mass_per_length
        m[1::2] = mn
        m[2::2] = mn
        S = self.shape_coefficients
        M = S.T @ (m[:, None] * S)
        return 0.5 * (M + M.T)

    def shapes(self, theta: np.ndarray) -> np.ndarray:
        """Shape functions at ``theta`` (rad): ``w(theta) = shapes(theta) @ d``, shape
        ``theta.shape + (n_nodes,)`` (dimensionless)."""
        return fourier_basis(theta, self.n_fourier) @ self.shape_coefficients

    def deflection(self, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Radial displacement (m) at ``theta`` (rad) for node displacements ``d`` (m)."""
        return self.shapes(theta) @ np.asarray(d, dtype=float)

    # -- statics (verification and equilibria) -----------------------------------------------
    def static_solve(self, node_forces: np.ndarray) -> np.ndarray:
        """Node displacements (m) under radial node forces (N, outward), the rigid translation removed
        (minimum-norm in the Fourier coefficients of n = 1). The forces must be in equilibrium
        (their resultant zero, to 1e-9 of their size), as on a free ring."""
        f = np.asarray(node_forces, dtype=float)
        th = self.node_theta
        res = np.hypot(f @ np.cos(th), f @ np.sin(th))
        if res > 1e-9 * max(np.abs(f).sum(), 1e-300):
            raise ValueError(f"node forces have a resultant of {res:.6g} N: a free ring needs equilibrium")
        # exact: Fourier compliance of the loads (K_n^-1 on n != 1), evaluated at the nodes
        B = fourier_basis(th, self.n_fourier)
        K = self._fourier_K
        inv = np.where(K > 0, 1.0 / np.where(K > 0, K, 1.0), 0.0)
        return B @ (inv * (B.T @ f))

    def point_load_deflection(self, theta_loads, forces, theta) -> np.ndarray:
        """Exact (Fourier, ``n_fourier`` harmonics) radial displacement (m) at ``theta`` of the free ring
        under radial point forces (N, outward) at ``theta_loads`` (equilibrated, translation removed):
        the independent reference of the reduced model."""
        f = np.asarray(forces, dtype=float)
        Bl = fourier_basis(np.asarray(theta_loads, dtype=float), self.n_fourier)
        K = self._fourier_K
        inv = np.where(K > 0, 1.0 / np.where(K > 0, K, 1.0), 0.0)
        return fourier_basis(theta, self.n_fourier) @ (inv * (Bl.T @ f))
