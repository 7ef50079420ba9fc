"""One oil film: normalised solve, pressure in Pa, film force and pressure maximum.

Force on the inner surface of the film (the journal, or the ring for the outer film) of radius
``R``: ``F = -int int p (cos theta, sin theta) R dtheta dz`` (source), integrated with the trapezoid
rule on the grid (pressure zero on the cavity edges and at the film ends).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import FilmLayout
from .reynolds import AxialModes, FilmSolution, film_core, solve_film

__all__ = ["Film", "FilmField", "FilmOutcome"]


@dataclass(frozen=True)
class FilmField:
    """Pressure field of one film on its full grid (edges included, where ``p = 0``).

    Attributes
    ----------
    theta : ndarray (n_cav, n_t)
        Node angles, rad (periodic films: ``n_theta + 1`` nodes, the last repeating the first).
    z : ndarray (n_zn,)
        Axial node positions, m, from ``-L/2`` to ``L/2``.
    p : ndarray (n_cav, n_t, n_zn)
        Gauge pressure, Pa.
    h : ndarray (n_cav, n_t)
        Film thickness at the nodes, m.
    """

    theta: np.ndarray
    z: np.ndarray
    p: np.ndarray
    h: np.ndarray


@dataclass(frozen=True)
class FilmOutcome:
    """Force (N), maximum pressure (Pa) and the normalised solution of one film."""

    Fx: float
    Fy: float
    p_max: float
    solution: FilmSolution


class Film:
    """A film of radius ``R``, clearance ``c``, length ``L`` and viscosity ``mu`` on a layout.

    Parameters
    ----------
    layout : FilmLayout
        Cavities and grid angles.
    n_z : int
        Axial intervals (0: long-bearing limit, axial flow dropped).
    R, c, L, mu : float
        Film radius (m), reference clearance (m), length (m), viscosity (Pa s).
    film : {"pi", "2pi", "reynolds"}
        Cavitation rule.
    pins : ndarray of int, optional
        Ambient-pressure mid-plane nodes, one per cavity.
    theta_term : bool
        Keep the circumferential flow term (False: short-bearing limit).
    """

    def __init__(
        self,
        layout: FilmLayout,
        n_z: int,
        R: float,
        c: float,
        L: float,
        mu: float,
        film: str,
        *,
        pins: np.ndarray | None = None,
        theta_term: bool = True,
    ) -> None:
        self.layout = layout
        self.modes = AxialModes.build(n_z)
        self.R, self.c, self.L, self.mu = R, c, L, mu
        self.film = film
        self.pins = pins
        self.lam = (R / L) ** 2 if n_z else 0.0
        self.inv_dth2 = 1.0 / layout.dtheta**2 if theta_term else 0.0
        th = layout.interior
        self.cos, self.sin = np.cos(th).ravel(), np.sin(th).ravel()
        self.p_scale = 12.0 * mu * R**2 / c**3
        self.f_scale = -self.p_scale * R * L * layout.dtheta

    def solve(self, h_node: np.ndarray, h_mid: np.ndarray, g: np.ndarray) -> FilmOutcome:
        """Solve for interior-node thickness ``h_node`` (m), half-node ``h_mid`` (m), ``g = dh/dt``."""
        if self.pins is None and self.film != "reynolds":  # hot path: one compiled call
            md = self.modes
            sx, sy, pm, P = film_core(
                h_node,
                h_mid,
                g,
                self.c,
                self.inv_dth2,
                self.lam * md.eig,
                md.src,
                md.phi,
                md.wz,
                md.wint,
                self.film == "pi",
                self.layout.periodic,
                self.cos,
                self.sin,
            )
            return FilmOutcome(self.f_scale * sx, self.f_scale * sy, self.p_scale * pm, FilmSolution(P, None))
        h3n = (h_node / self.c) ** 3
        h3m = (h_mid / self.c) ** 3
        sol = solve_film(
            h3n,
            h3m,
            g,
            self.inv_dth2,
            self.lam,
            self.modes,
            self.film,
            periodic=self.layout.periodic,
            pins=self.pins,
        )
        fx = self.f_scale * float(sol.zint @ self.cos)
        fy = self.f_scale * float(sol.zint @ self.sin)
        pmax = self.p_scale * max(float(sol.P.max()), 0.0)
        return FilmOutcome(fx, fy, pmax, sol)

    def field(self, outcome: FilmOutcome, h_full: np.ndarray) -> FilmField:
        """Pressure on the full grid (edges included) from a solve; ``h_full`` at all layout nodes."""
        lay = self.layout
        n_cav, n_i = lay.interior.shape
        nzn = self.modes.n_z + 1 if self.modes.n_z else 2
        P = outcome.solution.P.reshape(n_cav, n_i, -1) * self.p_scale
        if self.modes.n_z == 0:
            P = np.repeat(P, 2, axis=2)
        else:
            P = np.pad(P, ((0, 0), (0, 0), (1, 1)))
        if lay.periodic:
            P = np.concatenate([P, P[:, :1]], axis=1)
            theta = np.concatenate([lay.theta_node, lay.theta_node[:, :1] + 2 * np.pi], axis=1)
            h = np.concatenate([h_full, h_full[:, :1]], axis=1)
        else:
            P = np.pad(P, ((0, 0), (1, 1), (0, 0)))
            theta, h = lay.theta_node, h_full
        z = np.linspace(-self.L / 2, self.L / 2, nzn)
        return FilmField(theta, z, P, h)
