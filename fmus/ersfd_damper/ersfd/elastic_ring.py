"""The ERSFD with an elastic ring: the ring a structure between compliant boss contacts, loaded by both films.

The source's kinematic ring (:class:`ersfd.ERSFD`, ``ring = "kinematic"``) prescribes every inner boss
deflection as ``max(0, x cos theta_k + y sin theta_k)`` and holds the outer bosses still; its rate
jumps where a boss starts or stops being pushed, and the film forces with it. Here the ring is the thin
ring of :class:`ersfd.ring_structure.RingStructure` (coordinates ``d``: radial displacements at
``2 n_boss n_per`` nodes, the bosses among them) and:

* **Contacts.** Inner boss ``k`` touches the journal, outer boss ``k`` the housing, each a unilateral
  contact of stiffness ``k_contact`` (N/m) with the assembly interference ``interference`` (m):
  penetrations ``s_in,k = x cos theta_k + y sin theta_k - d(theta_k) + interference`` and
  ``s_out,k = d(phi_k) + interference`` (``phi_k = theta_k + gamma``), forces ``k_contact max(s, 0)``
  (outward on the ring at an inner boss, inward at an outer one). Continuous in the state: a boss that
  starts or stops touching changes the force's slope, not its value.
* **Films.** ``h1 = c1 - x cos theta - y sin theta + w(theta)``, ``h2 = c2 - w(theta)``, squeeze
  velocities ``g1 = -vx cos theta - vy sin theta + w'(theta)``, ``g2 = -w'(theta)`` (``w = psi d``,
  ``w' = psi ddot``): the films load the ring on both sides (two-way coupling).
* **The ring's motion: with its mass (default), or massless.** The films' forces are linear in the
  ring's rate ``ddot`` for a given geometry: ``Q_inner + Q_outer = Q_0 + D ddot``
  (:func:`ersfd.ring_films.film_matrices`). With its mass (``inertia = True``; the state is the node
  displacements and velocities) ``M_d ddot' = Q_contact + Q_0 + D ddot - K_d d``: second order, the
  ring's velocity a state that cannot jump. Massless (``inertia = False``; the state is ``d``):
  ``K_d d = Q_contact + Q_0 + D ddot`` fixes ``ddot`` by one small linear solve. The mass matters:
  the ring (0.05 kg) has an inertial stiffness ``m w^2`` of 2e6 N/m at 1 kHz, as large as its elastic
  stiffness, so the massless ring is a low-frequency model (docs/ersfd.md "Elastic ring").
* **Films: 2pi only.** The films are full (the 2pi rule); the pi film's clipped balance has states
  with no ring rate at all (:mod:`ersfd.ring_films` says why) and is refused.

The force on the journal: ``journal_force = "inner"`` (the source's) is the inner film force;
``"total"`` adds the contact forces of the inner bosses (the whole force the damper puts on the journal:
with a massless ring, the outer film and housing contacts reach the journal through it).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg

from .ersfd_model import ERSFD
from .params import ERSFDParams, Grid
from .result import ContactError, DamperResult
from .reynolds import modes_to_field
from .ring_films import (
    film_matrices,
    film_response_modes,
    film_response_one,
    matmul,
    matvec,
    modal_solutions,
    solve_dense,
)
from .ring_structure import RingStructure

__all__ = ["ElasticERSFD", "ElasticRingParams", "RingRate"]


def _positive(name: str, v: float) -> None:
    if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0 (SI units); got {v!r}")


@dataclass(frozen=True)
class ElasticRingParams:
    """Structure and contacts of the elastic ring (SI units).

    Parameters
    ----------
    k_contact : float
        Stiffness of one boss contact, N/m (the boss, the contact and the local deformation of the
        race or housing behind it, in series). Default 1e8 N/m: a 5 mm wall, 20 mm wide bearing outer
        race loaded at 8 points deflects locally like a ring of 125x our ring's bending stiffness,
        ~1.4e8 N/m per boss; the boss land itself (3.5 x 20 mm, 0.2 mm high) and its flat contact are
        stiffer (1e9-1e10 N/m). docs/ersfd.md "Elastic ring" gives the derivation and the range.
    interference : float
        Radial interference of every boss contact at assembly, m (>= 0; 0: a line-to-line fit, the
        source's geometry). Default 0.
    n_per : int
        Ring nodes per gap between an inner and the next outer boss (the ring's discretisation,
        1-8). Default 4: the film force is within ~1 % of ``n_per = 8`` (docs/ersfd.md "Elastic
        ring", convergence).
    inertia : bool
        Keep the ring's mass (default; second order: the state is the node displacements and
        velocities); False: the massless ring (first order: the displacements; the rate from the film
        balance), a low-frequency model (module docstring).
    density : float
        Ring material density, kg/m^3 (with ``inertia``). Default 7850 (steel).
    """

    k_contact: float = 1.0e8
    interference: float = 0.0
    n_per: int = 4
    inertia: bool = True
    density: float = 7850.0

    def __post_init__(self) -> None:
        _positive("k_contact", self.k_contact)
        v = self.interference
        if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v >= 0):
            raise ValueError(f"interference must be a finite number >= 0 (m); got {v!r}")
        if not isinstance(self.inertia, bool):
            raise ValueError(f"inertia must be True or False; got {self.inertia!r}")
        _positive("density", self.density)
        if not (isinstance(self.n_per, int) and not isinstance(self.n_per, bool) and 1 <= self.n_per <= 8):
            raise ValueError(
                f"n_per (ring nodes per boss gap) must be an integer in [1, 8]; got {self.n_per!r}"
            )


@dataclass(frozen=True)
class RingRate:
    """The balance at one state: the ring's rate, the forces, the contacts.

    Attributes
    ----------
    result : DamperResult
        Forces on the journal and film measures (``Fx_ring, Fy_ring``: the inner boss contacts' force
        on the journal).
    state_rate : ndarray (n_state,)
        Time derivative of the ring's state (massless: the node velocities, m/s; with inertia: the
        node velocities and accelerations, m/s and m/s^2).
    velocity : ndarray (n_nodes,)
        Ring node velocities, m/s.
    contact_inner, contact_outer : ndarray (n_boss,)
        Boss contact forces, N (>= 0).
    D : ndarray (n_nodes, n_nodes) or None
        The films' damping on the ring, ``dQ_film / dddot``, N s/m (None: not formed, the rate
        was evaluated with ``linearise = False``).
    jacobian : ndarray (n_state, n_state) or None
        ``d state_rate / d state`` with the films' geometry held (the films' damping, the ring's and
        the active contacts' stiffness, the mass): the Newton matrix of the implicit ring step (None
        as ``D``).
    cavity_h_min : tuple of ndarray
        Smallest thickness in each cavity of the inner and of the outer film over the nodes and half
        nodes their Reynolds operators use, over the film's clearance (dimensionless):
        :meth:`ElasticERSFD.rate_bound` without ``D``.
    """

    result: DamperResult
    state_rate: np.ndarray
    velocity: np.ndarray
    contact_inner: np.ndarray
    contact_outer: np.ndarray
    D: np.ndarray | None
    jacobian: np.ndarray | None
    cavity_h_min: tuple[np.ndarray, np.ndarray] | None = None


@dataclass
class _Balance:
    """The ring's balance at one state before the films are solved (:meth:`ElasticERSFD.rate`).

    Attributes
    ----------
    x, y : float
        Journal position after the admission rule, m.
    h_min : float
        Smallest film thickness, m.
    saturated : bool
        The journal or a film is at the contact limit (``contact = "saturate"``).
    inner, outer : (ndarray, ndarray)
        Film thickness at the nodes and half nodes of the inner and the outer film, m.
    g0 : ndarray
        The journal's squeeze velocity at the inner film's nodes, m/s.
    fin, fout : ndarray (n_boss,)
        Boss contact forces, N.
    b : ndarray (n_nodes,)
        ``K d - Q_contact``: the ring's elastic force less the contacts' on it, N.
    cavity_h_min : tuple of ndarray
        As :attr:`RingRate.cavity_h_min`.
    """

    x: float
    y: float
    h_min: float
    saturated: bool
    inner: tuple[np.ndarray, np.ndarray]
    outer: tuple[np.ndarray, np.ndarray]
    g0: np.ndarray
    fin: np.ndarray
    fout: np.ndarray
    b: np.ndarray
    cavity_h_min: tuple[np.ndarray, np.ndarray]


class ElasticERSFD:
    """ERSFD with the elastic ring (module docstring); the ring state ``d`` is the caller's.

    Parameters
    ----------
    params : ERSFDParams, optional
        Geometry, material, oil.
    ring : ElasticRingParams, optional
        Contacts and discretisation of the ring.
    grid : Grid, optional
        Film grid (as :class:`ersfd.ERSFD`).
    film : {"2pi"}
        Cavitation rule: the full film only (the pi and reynolds films are refused, see
        :mod:`ersfd.ring_films`).
    journal_force : {"inner", "total"}
    contact : {"error", "saturate"}
        Policy at the film contact limit (as :class:`ersfd.ERSFD`).
    """

    #: The damper has internal state (the ring): hosts carry ``n_state`` entries of it and advance them
    #: with :meth:`rate` (the native engine appends them to its ODE state).
    has_state = True

    def __init__(
        self,
        params: ERSFDParams | None = None,
        ring: ElasticRingParams | None = None,
        grid: Grid | None = None,
        film: str = "2pi",
        journal_force: str = "inner",
        contact: str = "error",
    ) -> None:
        if film != "2pi":
            raise ValueError(
                f"the elastic ring takes film '2pi' only; got {film!r} (with a clipped pressure some states "
                "have no ring rate that balances the films: see the module ersfd.ring_films)"
            )
        self._films = ERSFD(params, grid, film, journal_force, contact)
        self.params = self._films.params
        self.grid = self._films.grid
        self.film = film
        self.journal_force = journal_force
        self.contact = contact
        self.ring_params = ring if ring is not None else ElasticRingParams()
        p = self.params
        self.ring = RingStructure.from_params(p, n_per=self.ring_params.n_per)
        self.K = self.ring.stiffness
        self.n_nodes = self.ring.n_nodes
        rp = self.ring_params
        M = self.ring.mass(rp.density * p.L * p.t)
        self.M_inv = np.linalg.inv(M) if rp.inertia else None  # (kg)^-1
        kc = np.zeros(self.ring.n_nodes)
        kc[self.ring.inner_nodes] = kc[self.ring.outer_nodes] = rp.k_contact
        self._Kt_closed = self.K + np.diag(kc)  # every boss contact closed (rate_bound)
        if rp.inertia:
            self._M_isqrt = np.linalg.inv(np.linalg.cholesky(M))  # L^-1, M = L L^T
            self._omega2_closed = float(scipy.linalg.eigh(self._Kt_closed, M, eigvals_only=True).max())
        self.n_state = 2 * self.n_nodes if rp.inertia else self.n_nodes
        fi, fo = self._films.inner, self._films.outer
        li, lo = fi.layout, fo.layout
        self._psi = {
            "in_node": self.ring.shapes(li.interior.ravel()),
            "in_mid": self.ring.shapes(li.theta_mid.ravel()),
            "in_full": self.ring.shapes(li.theta_node.ravel()),
            "out_node": self.ring.shapes(lo.interior.ravel()),
            "out_mid": self.ring.shapes(lo.theta_mid.ravel()),
            "out_full": self.ring.shapes(lo.theta_node.ravel()),
        }
        th_i = li.interior.ravel()
        self._cos_in, self._sin_in = np.cos(th_i), np.sin(th_i)
        self._cos_in_mid, self._sin_in_mid = np.cos(li.theta_mid.ravel()), np.sin(li.theta_mid.ravel())
        self._cos_in_full, self._sin_in_full = np.cos(li.theta_node.ravel()), np.sin(li.theta_node.ravel())
        th_b = self.ring.node_theta[self.ring.inner_nodes]
        self._boss_cos, self._boss_sin = np.cos(th_b), np.sin(th_b)
        # signed scales of the generalised film forces: + outward on the ring
        self._s1 = -fi.f_scale  # inner film pressure pushes the ring outward
        self._s2 = fo.f_scale  # outer film pressure pushes it inward
        if rp.inertia:
            self._cavity_unit = self._cavity_unit_damping()  # rate_bound without the films' damping

    # -- identity ----------------------------------------------------------------------------
    def describe(self) -> dict:
        """JSON-able identity (parameters, ring, grid, options) for caches and manifests."""
        out = self._films.describe()
        out.update({"model": "ersfd", "ring": "elastic", "ring_params": asdict(self.ring_params)})
        return out

    def kernel_parts(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """The arrays and scalars the compiled rate (:mod:`ersfd.ring_nb`) evaluates: the shape functions
        at the films' interior nodes, half nodes and cavity edges, the node angles' cosines and sines,
        the axial modes, the force weights, ``K_d``, ``M_d^-1`` and the bosses; the films' sizes, scales
        and clearances, the contacts and the options (SI)."""
        p = self.params
        fi, fo = self._films.inner, self._films.outer
        if fi.c != p.c1 or fo.c != p.c2:
            raise ValueError("the films' reference clearances must be c1 and c2")
        ps = self._psi
        n_cav1, n_i1 = fi.layout.interior.shape
        n_cav2, n_i2 = fo.layout.interior.shape
        # the cavities' edge nodes: with the interior nodes, the film's full nodes (for h_min only)
        e1 = np.zeros((n_cav1, n_i1 + 2), dtype=bool)
        e1[:, [0, -1]] = True
        e2 = np.zeros((n_cav2, n_i2 + 2), dtype=bool)
        e2[:, [0, -1]] = True
        e1, e2 = e1.ravel(), e2.ravel()
        arrays = {
            "psi_in_node": ps["in_node"],
            "psi_in_mid": ps["in_mid"],
            "psi_in_edge": ps["in_full"][e1],
            "psi_out_node": ps["out_node"],
            "psi_out_mid": ps["out_mid"],
            "psi_out_edge": ps["out_full"][e2],
            "cos_in": self._cos_in,
            "sin_in": self._sin_in,
            "cos_in_mid": self._cos_in_mid,
            "sin_in_mid": self._sin_in_mid,
            "cos_in_edge": self._cos_in_full[e1],
            "sin_in_edge": self._sin_in_full[e1],
            "lam_in": fi.lam * fi.modes.eig,
            "src_in": fi.modes.src,
            "wint_in": fi.modes.wint,
            "lam_out": fo.lam * fo.modes.eig,
            "src_out": fo.modes.src,
            "wint_out": fo.modes.wint,
            "fcos_in": fi.cos,
            "fsin_in": fi.sin,
            "K": self.K,
            "M_inv": self.M_inv if self.M_inv is not None else np.zeros_like(self.K),
            "boss_cos": self._boss_cos,
            "boss_sin": self._boss_sin,
            "inner_nodes": self.ring.inner_nodes.astype(float),
            "outer_nodes": self.ring.outer_nodes.astype(float),
        }
        scalars = {
            "n_nodes": self.n_nodes,
            "n_boss": p.n_boss,
            "n_cav_inner": n_cav1,
            "n_i_inner": n_i1,
            "n_cav_outer": n_cav2,
            "n_i_outer": n_i2,
            "saturate": float(self.contact == "saturate"),
            "total": float(self.journal_force == "total"),
            "c1": p.c1,
            "c2": p.c2,
            "eps_limit": p.eps_limit,
            "k_contact": self.ring_params.k_contact,
            "interference": self.ring_params.interference,
            "s_inner": self._s1,
            "s_outer": self._s2,
            "inv_dth2_inner": fi.inv_dth2,
            "inv_dth2_outer": fo.inv_dth2,
            "f_scale_inner": fi.f_scale,
            "f_scale_outer": fo.f_scale,
        }
        return arrays, scalars

    def host_parts(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """What a host that runs the ring outside this package needs besides :meth:`kernel_parts` (the
        standalone C FMU): the films' axial mode shapes (``phi_inner``, ``phi_outer``: values at the
        axial nodes, one column per mode) and the outer film's node cosines and sines (its force on the
        ring), the cavities' unit damping ``S_c`` of :meth:`cheap_rate_bound` (``cavity_unit``,
        1/s) and ``M^-1/2`` (``M_isqrt``, kg^-1/2); the films' pressure scales (Pa per unit of the
        normalised pressure) and the ring's squared closed-contact frequency (``omega2_closed``,
        1/s^2)."""
        fi, fo = self._films.inner, self._films.outer
        arrays = {
            "phi_inner": fi.modes.phi,
            "phi_outer": fo.modes.phi,
            "cos_outer": fo.cos,
            "sin_outer": fo.sin,
            "cavity_unit": self._cavity_unit,
            "M_isqrt": self._M_isqrt,
        }
        scalars = {
            "p_scale_inner": fi.p_scale,
            "p_scale_outer": fo.p_scale,
            "omega2_closed": self._omega2_closed,
        }
        return arrays, scalars

    def packed(self) -> np.ndarray:
        """The model as one float64 array for compiled loops (:func:`ersfd.ring_nb.pack`; the ring with
        its mass only), built once."""
        if getattr(self, "_packed", None) is None:
            from .ring_nb import pack

            self._packed = pack(self)
        return self._packed

    def state_rate(self, x: float, y: float, vx: float, vy: float, state: np.ndarray) -> np.ndarray:
        """The ring's state rate alone (:meth:`rate`'s ``state_rate``) at journal ``(x, y, vx, vy)``
        (m, m/s): for the ring with its mass the compiled rate (:mod:`ersfd.ring_nb`; the same
        arithmetic to ~1e-13, ~1/6 of the cost of ``rate(..., linearise=False)``), what explicit stages
        need; massless, :meth:`rate`'s.

        Raises
        ------
        ContactError
            As :meth:`rate` (the compiled function's message is a fixed one, without the numbers).
        """
        if self.M_inv is None:
            return self.rate(x, y, vx, vy, state).state_rate
        return self.state_rate_hmin(x, y, vx, vy, state)[0]

    # -- statics -----------------------------------------------------------------------------
    def displacements(self, state: np.ndarray) -> np.ndarray:
        """The node displacements (m) of a ring state (the first ``n_nodes`` entries)."""
        return np.asarray(state, dtype=float)[: self.n_nodes]

    def admit(self, x: float, y: float) -> tuple[float, float, bool]:
        """The journal's admission rule of the films (:meth:`ersfd.ERSFD.admit`: the contact limit on
        ``(x, y)`` under the ``contact`` policy), before the ring's state is looked at."""
        return self._films.admit(x, y)

    def boss_deflections(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ring radial displacement (m, outward) at the inner and at the outer bosses of a ring ``state``."""
        d = self.displacements(state)
        return d[self.ring.inner_nodes].copy(), d[self.ring.outer_nodes].copy()

    def penetrations(self, x: float, y: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inner and outer boss penetrations (m; > 0 in contact) at journal ``(x, y)`` (m), ring ``state``."""
        d = self.displacements(state)
        i = self.ring_params.interference
        s_in = x * self._boss_cos + y * self._boss_sin - d[self.ring.inner_nodes] + i
        return s_in, d[self.ring.outer_nodes] + i

    def contact_forces(self, x: float, y: float, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inner and outer boss contact forces (N, >= 0) at journal ``(x, y)`` (m), ring ``state``."""
        s_in, s_out = self.penetrations(x, y, state)
        k = self.ring_params.k_contact
        return k * np.maximum(s_in, 0.0), k * np.maximum(s_out, 0.0)

    def _contact_q(self, x: float, y: float, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        fin, fout = self.contact_forces(x, y, d)
        q = np.zeros(self.n_nodes)
        q[self.ring.inner_nodes] += fin
        q[self.ring.outer_nodes] -= fout
        return q, fin, fout

    def static_ring(self, x: float = 0.0, y: float = 0.0, tol: float = 1e-13) -> np.ndarray:
        """The ring's state at rest in static equilibrium with the journal held at ``(x, y)`` (m):
        ``K_d d = Q_contact(x, y, d)`` (no film force at rest), by Newton on the contact set; with
        inertia the node velocities (zero) follow the displacements."""
        n = self.n_nodes
        d = np.zeros(n)
        rp = self.ring_params
        for _ in range(100):
            q, fin, fout = self._contact_q(x, y, d)
            r = self.K @ d - q
            J = self.K + np.diag(self._contact_stiffness(fin, fout))
            # a ring touching nothing floats: hold its translation where the contacts leave it free
            J = J + 1e-9 * rp.k_contact * np.eye(n)
            step = np.linalg.solve(J, r)
            d = d - step
            if np.max(np.abs(step)) <= tol * max(self.params.c1, 1e-300):
                return np.r_[d, np.zeros(n)] if rp.inertia else d
        raise RuntimeError(f"static ring equilibrium at x = {x!r}, y = {y!r} did not converge")

    def fastest_rate(self, x: float = 0.0, y: float = 0.0) -> float:
        """Spectral radius (1/s) of the ring's rate Jacobian at rest with the journal at ``(x, y)`` (m)
        and every boss contact closed (:meth:`rate_bound` of the ring at rest there)."""
        return self.rate_bound(self.rate(x, y, 0.0, 0.0, self.static_ring(x, y)))

    def rate_bound(self, rr: RingRate) -> float:
        """Bound (1/s) on the spectral radius of the ring's rate Jacobian at the state of ``rr`` (its
        films' damping ``rr.D``) with every boss contact closed: the fastest ring dynamics an explicit
        integrator must resolve there, whichever contacts close within its step (classical RK4 is
        stable for ``h * rate`` up to about 2.8 on the real and the imaginary axis).

        With the mass, an eigenvalue ``lambda`` of the ring (``lambda^2 M v = lambda D v - K_t v``, ``D``
        and ``K_t`` symmetric) obeys ``|lambda|^2 <= |lambda| beta + omega^2`` in the mass-weighted norm,
        ``beta = ||M^-1/2 D M^-1/2||``, ``omega^2`` the largest eigenvalue of ``M^-1 K_t`` with every
        contact closed (a constant of the ring): the bound is
        ``(beta + sqrt(beta^2 + 4 omega^2)) / 2``, within 1.0-1.3x of the spectral radius (measured at
        eps 0-0.9) at the cost of one 64 x 64 symmetric eigenvalue problem. Massless, the exact radius of
        ``D^-1 K_t`` (a symmetric-definite pencil).

        Without ``rr.D`` (a rate evaluated with ``linearise = False``), ``beta`` is bounded from each
        cavity's thinnest point instead: a film's normalised Reynolds operator per axial mode is a sum,
        over its cavities (which do not couple across the bosses), of positive semi-definite terms
        weighted by ``H^3`` at nodes and half nodes, so a cavity's operator dominates ``H_min,c^3`` times
        that of the cavity at its clearance (Loewner order), its inverse is dominated by ``H_min,c^-3``
        times that one's, and ``beta <= || sum_c S_c / H_min,c^3 ||_inf`` with ``S_c`` the mass-weighted
        damping of cavity ``c`` (of both films) at its clearance, computed once (the largest absolute
        row sum bounds the 2-norm of a symmetric matrix). Rigorous, and cheap (~1/50 of forming ``D``),
        but loose where a cavity is thin in part only, the film's V under an inner boss pushed by the
        journal: the bound is 1.06x the one with ``D`` at the centre, 1.3x at eps 0.3, 3.2x at eps 0.6,
        9-17x at eps 0.8-0.9 (tests/ersfd/test_ring_stepping.py); :func:`ersfd.ring_dynamics.advance`
        forms ``D`` where this bound asks for more than a few RK4 steps.
        """
        if self.M_inv is None:
            return float(np.max(np.abs(scipy.linalg.eigh(self._Kt_closed, -rr.D, eigvals_only=True))))
        if rr.D is None:
            return self.cheap_rate_bound(np.concatenate(rr.cavity_h_min))
        beta = self._mass_norm(rr.D)
        return 0.5 * (beta + math.sqrt(beta * beta + 4.0 * self._omega2_closed))

    def cheap_rate_bound(self, cavity_h_min: np.ndarray) -> float:
        """:meth:`rate_bound` without the films' damping, from each cavity's smallest normalised film
        thickness (inner cavities, then outer; :meth:`state_rate_hmin`), 1/s (the ring with its mass)."""
        w = 1.0 / np.asarray(cavity_h_min, dtype=float) ** 3
        S = np.tensordot(w, self._cavity_unit, axes=1)
        beta = float(np.abs(S).sum(axis=1).max())  # ||S||_2 <= ||S||_inf (S symmetric)
        return 0.5 * (beta + math.sqrt(beta * beta + 4.0 * self._omega2_closed))

    def state_rate_hmin(
        self, x: float, y: float, vx: float, vy: float, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`state_rate` (the ring with its mass) and each cavity's smallest normalised film
        thickness (for :meth:`cheap_rate_bound`), compiled."""
        from .ring_nb import ring_rate_hmin_nb

        z = np.ascontiguousarray(state, dtype=float)
        if z.shape != (self.n_state,):
            raise ValueError(f"ring state must have shape ({self.n_state},); got {z.shape}")
        out = np.empty(self.n_state)
        hmin = np.empty(self._cavity_unit.shape[0])
        ring_rate_hmin_nb(float(x), float(y), float(vx), float(vy), z, self.packed(), out, hmin)
        return out, hmin

    def _mass_norm(self, D: np.ndarray) -> float:
        """``||M^-1/2 D M^-1/2||_2`` of a symmetric ``D`` (N s/m): 1/s."""
        S = matmul(self._M_isqrt, matmul(D, self._M_isqrt.T))
        return float(np.max(np.abs(np.linalg.eigvalsh(0.5 * (S + S.T)))))

    def _cavity_unit_damping(self) -> np.ndarray:
        """``S_c`` (:meth:`rate_bound`): per cavity of the inner, then of the outer film, the
        mass-weighted damping ``M^-1/2 D_c M^-1/2`` (1/s) on the ring with the cavity at its clearance:
        ``(n_cav_inner + n_cav_outer, n_nodes, n_nodes)``, symmetric negative semi-definite."""
        out = []
        for film, psi, sign, s in (
            (self._films.inner, self._psi["in_node"], 1.0, self._s1),
            (self._films.outer, self._psi["out_node"], -1.0, self._s2),
        ):
            n_cav, n_i = film.layout.interior.shape
            h = np.full((n_cav, n_i), film.c)
            hm = np.full(film.layout.theta_mid.shape, film.c)
            G = np.ascontiguousarray(sign * psi.T)
            modes = film.modes
            X = film_response_modes(h, hm, G, film.c, film.inv_dth2, film.lam * modes.eig, modes.src)
            Z = np.einsum("rkn,k->rn", X, modes.wint)
            for c in range(n_cav):
                rows = slice(c * n_i, (c + 1) * n_i)
                Dc = s * (psi[rows].T @ Z[:, rows].T)
                S = self._M_isqrt @ Dc @ self._M_isqrt.T
                out.append(0.5 * (S + S.T))
        return np.array(out)

    def _contact_stiffness(self, fin: np.ndarray, fout: np.ndarray) -> np.ndarray:
        """Diagonal stiffness (N/m) of the active boss contacts on the ring coordinates."""
        kc = np.zeros(self.n_nodes)
        kc[self.ring.inner_nodes] = self.ring_params.k_contact * (fin > 0)
        kc[self.ring.outer_nodes] = self.ring_params.k_contact * (fout > 0)
        return kc

    # -- the balance -------------------------------------------------------------------------
    def _films_at(self, x: float, y: float, d: np.ndarray):
        p = self.params
        ps = self._psi
        fi, fo = self._films.inner, self._films.outer
        n_cav, n_i = fi.layout.interior.shape
        h1 = p.c1 - x * self._cos_in - y * self._sin_in + ps["in_node"] @ d
        h1m = p.c1 - x * self._cos_in_mid - y * self._sin_in_mid + ps["in_mid"] @ d
        h1f = p.c1 - x * self._cos_in_full - y * self._sin_in_full + ps["in_full"] @ d
        h2 = p.c2 - ps["out_node"] @ d
        h2m = p.c2 - ps["out_mid"] @ d
        h2f = p.c2 - ps["out_full"] @ d
        h_min = float(min(h1f.min(), h1m.min(), h2f.min(), h2m.min()))
        no, nm = (n_cav, n_i), fi.layout.theta_mid.shape
        no2, nm2 = fo.layout.interior.shape, fo.layout.theta_mid.shape
        return (h1.reshape(no), h1m.reshape(nm)), (h2.reshape(no2), h2m.reshape(nm2)), h_min

    def rate(
        self, x: float, y: float, vx: float, vy: float, state: np.ndarray, *, linearise: bool = True
    ) -> RingRate:
        """The ring's state rate and the forces at journal ``(x, y, vx, vy)`` (m, m/s) and ring
        ``state`` (node displacements, m; with inertia followed by the node velocities, m/s).

        ``linearise = False`` (the ring with its mass): the films are solved once each, for the
        squeeze velocity of the state's own ring rate (the pressure is linear in it), without the
        films' damping matrix ``D`` and the Jacobian (``None`` in the result): the same rate and forces
        to rounding at ~1/9 of the cost (181 against 1680 us), what explicit steps and outputs need.
        The massless ring's rate is the balance's solution and always forms ``D``.

        Raises
        ------
        ContactError
            A film closes (``h_min <= (1 - eps_limit)`` of its clearance) or the journal is at the
            contact limit, under ``contact = "error"``.
        """
        state = np.asarray(state, dtype=float)
        if state.shape != (self.n_state,):
            raise ValueError(f"ring state must have shape ({self.n_state},); got {state.shape}")
        bal = self._balance(x, y, vx, vy, state[: self.n_nodes])
        if self.M_inv is not None and not linearise:
            return self._rate_one_pattern(bal, state)
        return self._rate_linearised(bal, state)

    def _balance(self, x: float, y: float, vx: float, vy: float, d: np.ndarray) -> _Balance:
        """The films' geometry, the journal's squeeze and the ring's elastic and contact forces at
        journal ``(x, y, vx, vy)`` (m, m/s) and ring node displacements ``d`` (m) (:meth:`rate`).

        Raises
        ------
        ContactError
            As :meth:`rate`.
        """
        p = self.params
        x, y, saturated = self.admit(x, y)
        (h1, h1m), (h2, h2m), h_min = self._films_at(x, y, d)
        if not h_min > (1.0 - p.eps_limit) * min(p.c1, p.c2):
            if self.contact == "error" or not h_min > 0:
                raise ContactError(
                    f"a film closes with the elastic ring: h_min = {h_min:.6g} m at x = {x!r}, y = {y!r} "
                    f"(limit (1 - eps_limit) min(c1, c2) = {(1 - p.eps_limit) * min(p.c1, p.c2):.6g} m)"
                )
            saturated = True
        cavity_h_min = (
            np.minimum(h1.min(axis=1), h1m.min(axis=1)) / p.c1,
            np.minimum(h2.min(axis=1), h2m.min(axis=1)) / p.c2,
        )
        g0 = -(vx * self._cos_in + vy * self._sin_in)
        q_c, fin, fout = self._contact_q(x, y, d)
        b = self.K @ d - q_c
        return _Balance(x, y, h_min, saturated, (h1, h1m), (h2, h2m), g0, fin, fout, b, cavity_h_min)

    def _rate_one_pattern(self, bal: _Balance, state: np.ndarray) -> RingRate:
        """The massive ring's rate with one squeeze pattern per film, the journal's and the ring's own
        rate together (``linearise = False`` of :meth:`rate`: no ``D``, no Jacobian)."""
        fi, fo = self._films.inner, self._films.outer
        mi, mo = fi.modes, fo.modes
        ps = self._psi
        (h1, h1m), (h2, h2m) = bal.inner, bal.outer
        u = state[self.n_nodes :]
        G1 = bal.g0 + matvec(ps["in_node"], u)
        G2 = -matvec(ps["out_node"], u)
        x1 = film_response_one(h1, h1m, G1, fi.c, fi.inv_dth2, fi.lam * mi.eig, mi.src)
        x2 = film_response_one(h2, h2m, G2, fo.c, fo.inv_dth2, fo.lam * mo.eig, mo.src)
        q = self._s1 * (mi.wint @ x1) @ ps["in_node"] + self._s2 * (mo.wint @ x2) @ ps["out_node"]
        rate = np.r_[u, matvec(self.M_inv, q - bal.b)]
        res = self._film_result(bal.x, bal.y, bal.h_min, bal.saturated, x1, x2, bal.fin)
        return RingRate(res, rate, u, bal.fin, bal.fout, None, None, bal.cavity_h_min)

    def _rate_linearised(self, bal: _Balance, state: np.ndarray) -> RingRate:
        """The ring's rate with the films' damping matrix ``D`` and the Jacobian (:meth:`rate`): the
        massless ring's balance solved for its velocity, or the massive ring's acceleration."""
        n = self.n_nodes
        fi, fo = self._films.inner, self._films.outer
        mi, mo = fi.modes, fo.modes
        ps = self._psi
        (h1, h1m), (h2, h2m) = bal.inner, bal.outer
        G1 = np.vstack([bal.g0[None, :], ps["in_node"].T])
        G2 = -ps["out_node"].T
        X1 = film_response_modes(
            h1, h1m, np.ascontiguousarray(G1), fi.c, fi.inv_dth2, fi.lam * mi.eig, mi.src
        )
        X2 = film_response_modes(
            h2, h2m, np.ascontiguousarray(G2), fo.c, fo.inv_dth2, fo.lam * mo.eig, mo.src
        )
        q0, D = film_matrices(X1, X2, ps["in_node"], ps["out_node"], mi.wint, mo.wint, self._s1, self._s2)
        Kt = self.K + np.diag(self._contact_stiffness(bal.fin, bal.fout))
        # small dense algebra in compiled loops (ring_films.film_matrices' note on threaded BLAS)
        if self.M_inv is None:  # massless: the films balance the ring, D u = K d - Q_contact - q0
            sol = solve_dense(D, np.column_stack([bal.b - q0, Kt]))
            u = sol[:, 0].copy()
            rate = u
            jac = sol[:, 1:]
        else:  # M w' = Q_contact + q0 + D w - K d
            u = state[n:]
            force = (q0 - bal.b + matmul(D, u[:, None])[:, 0])[:, None]
            MK = matmul(self.M_inv, np.column_stack([force, Kt, D]))
            rate = np.r_[u, MK[:, 0]]
            jac = np.zeros((2 * n, 2 * n))
            jac[:n, n:] = np.eye(n)
            jac[n:, :n] = -MK[:, 1 : n + 1]
            jac[n:, n:] = MK[:, n + 1 :]
        x1, x2 = modal_solutions(X1, X2, u)
        res = self._film_result(bal.x, bal.y, bal.h_min, bal.saturated, x1, x2, bal.fin)
        return RingRate(res, rate, u, bal.fin, bal.fout, D, jac, bal.cavity_h_min)

    def _film_result(self, x, y, h_min, saturated, x1, x2, fin) -> DamperResult:
        """Forces and film measures of the films' modal solutions ``x1``, ``x2`` ((M, N) each) and the
        inner boss contact forces ``fin`` (N), the journal at ``(x, y)`` (m)."""
        p = self.params
        fi, fo = self._films.inner, self._films.outer
        mi, mo = fi.modes, fo.modes
        zi = mi.wint @ x1
        zo = mo.wint @ x2
        Pi = modes_to_field(x1, mi.phi)
        Po = modes_to_field(x2, mo.phi)
        fx_in = fi.f_scale * float(zi @ fi.cos)
        fy_in = fi.f_scale * float(zi @ fi.sin)
        fx_out = fo.f_scale * float(zo @ fo.cos)
        fy_out = fo.f_scale * float(zo @ fo.sin)
        frx = -float(fin @ self._boss_cos)
        fry = -float(fin @ self._boss_sin)
        fx, fy = fx_in, fy_in
        if self.journal_force == "total":
            fx, fy = fx + frx, fy + fry
        return DamperResult(
            Fx=fx,
            Fy=fy,
            eps=math.hypot(x, y) / p.c1,
            beta=math.atan2(y, x),
            h_min=h_min,
            p_max_inner=fi.p_scale * max(float(Pi.max()), 0.0),
            p_max_outer=fo.p_scale * max(float(Po.max()), 0.0),
            Fx_outer=fx_out,
            Fy_outer=fy_out,
            Fx_ring=frx,
            Fy_ring=fry,
            saturated=bool(saturated),
        )
