"""Linearised damper coefficients: 2x2 stiffness and damping matrices about a static journal position.

Sign convention (as rotordynamics tools give bearing coefficients): for a small perturbation
``dq = (dx, dy)``, ``dv = (dvx, dvy)`` about the static position ``q0 = (x0, y0)`` at rest,

    F(q0 + dq, dv) ~ F0 - K dq - C dv,   K_ij = -dF_i/dq_j (N/m),   C_ij = -dF_i/dv_j (N s/m),

so a restoring, dissipating support has positive diagonals. Rows and columns are ``x, y`` of the
damper frame.

What the linearisation means in this model (docs/damper_coefficients.md):

* The films are inertialess Reynolds films and the ring is massless (quasi-static), so the force is
  a function of the state ``(q, v)`` alone: the small-perturbation coefficients do not depend on
  frequency. A film carries no force at rest (``p`` solves a problem whose source is ``dh/dt``), so the
  films' stiffness at rest is exactly zero and ``K`` is the ring's elastic stiffness.
* Every film force is homogeneous of degree 1 in the velocity, ``F(q, s v) = s F(q, v)`` for ``s > 0``
  (docs/design.md section 3), so the central difference in velocity, ``-(F(q, +u) - F(q, -u)) / 2``
  for a unit velocity ``u``, does not depend on the velocity step. For the 2pi film it is the exact
  derivative (the force is linear in ``v``). The pi film is not differentiable at ``v = 0``; its
  central difference is the mean of the two one-sided coefficients and equals exactly half the 2pi
  film's (the clip ``max(p, 0)`` of an antisymmetric linear pressure), which is also the equivalent
  damping of a small harmonic line orbit (the energy dissipated per cycle).
* The ERSFD ring is pushed only by the inner bosses in contact (``delta_k = max(0, q . n_k) > 0``). About
  the centre, and wherever a boss sits exactly at zero projection (for example the bosses at 90 and
  270 deg when the journal is offset along x), the film forces switch between two sets of moving ring
  segments as the journal crosses ``q0``. At exactly ``q0`` the model's value belongs to neither side
  (at the centre the whole ring is at rest). The coefficients are therefore defined as the small
  amplitude limit of the equivalent coefficients of harmonic line orbits along x and along y about
  ``q0`` (a shaker rig's two excitation directions): column ``j`` is the mean of the one-sided values at
  ``q0 +- h e_j``, which is the derivative wherever the force is smooth.

Numerics: central differences of the full model over ``q0 +- h e_j`` (K at rest; C as above), step
``h = 1e-5`` of the clearance by default (the film thickness changes by 1e-5 of the clearance: far
inside the model's smooth range, far above round-off), evaluated at ``h`` and ``h/2`` and extrapolated
(Richardson: order 1 for the one-sided means of C, order 2 for the central difference of K); the
relative change between the two steps is returned as ``convergence``.

:func:`orbit_coefficients` gives the equivalent coefficients of orbits of finite amplitude at a
frequency (in-phase part of the force's fundamental -> K, quadrature -> C), the time-domain check of
:func:`linearise` and what a test rig measures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .damper_protocol import DamperModel
from .params import FLSFDParams
from .result import ContactError, check_state

__all__ = [
    "ERSFD_PARTS",
    "FLSFD_PARTS",
    "ORBITS",
    "DamperCoefficients",
    "coefficients_of_parts",
    "linearise",
    "orbit_coefficients",
]

#: Force parts of an ERSFD (inner film on the journal, outer film on the ring, ring elastic force, sum).
ERSFD_PARTS = ("inner_film", "outer_film", "ring", "total")
#: Force parts of a plain SFD.
FLSFD_PARTS = ("film", "total")
#: Orbit pairs of :func:`orbit_coefficients`.
ORBITS = ("line", "circular")

#: Default position step as a fraction of the clearance, and velocity step per metre of position step.
STEP_FRACTION = 1.0e-5
VELOCITY_PER_STEP = 1.0e3


def _num(v: float) -> float:
    return float(v) + 0.0  # no "-0.0" in JSON


def _matrix_json(a: np.ndarray) -> list[list[float]]:
    return [[_num(a[0, 0]), _num(a[0, 1])], [_num(a[1, 0]), _num(a[1, 1])]]


@dataclass(frozen=True)
class DamperCoefficients:
    """Stiffness and damping matrices of a damper about a static journal position.

    Attributes
    ----------
    x0, y0 : float
        Static journal position about which the model is linearised, m (damper frame).
    static_force : ndarray (2,)
        Total force on the journal there (inner film + outer film + ring; the film for a plain SFD), N.
    stiffness : ndarray (2, 2)
        ``K_ij = -dF_i/dq_j`` of the total force, N/m; rows and columns x, y.
    damping : ndarray (2, 2)
        ``C_ij = -dF_i/dv_j`` of the total force, N s/m.
    parts : dict
        ``name -> (K, C)`` for each force part the model has: ``"inner_film"``, ``"outer_film"``,
        ``"ring"``, ``"total"`` (ERSFD) or ``"film"``, ``"total"`` (FLSFD).
    step : float or None
        Position step, m (:func:`linearise`); None for orbit coefficients.
    convergence : float or None
        Largest change of any coefficient between steps ``h`` and ``h/2``, relative to the largest
        coefficient of the same matrix (:func:`linearise`); None for orbit coefficients.
    frequency_hz : float or None
        Orbit frequency, Hz (:func:`orbit_coefficients`); None: the small-perturbation limit.
    amplitude : float or None
        Orbit amplitude, m (:func:`orbit_coefficients`).
    orbit : str or None
        ``"line"`` or ``"circular"`` (:func:`orbit_coefficients`).
    """

    x0: float
    y0: float
    static_force: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    parts: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    step: float | None = None
    convergence: float | None = None
    frequency_hz: float | None = None
    amplitude: float | None = None
    orbit: str | None = None

    def to_json(self) -> dict:
        """JSON-able dict: ``x0, y0, static_force, stiffness, damping, parts`` and the method fields.

        Matrices as ``[[xx, xy], [yx, yy]]``; ``parts`` as ``{name: {"stiffness": .., "damping": ..}}``.
        """
        out = {
            "x0": _num(self.x0),
            "y0": _num(self.y0),
            "static_force": [_num(self.static_force[0]), _num(self.static_force[1])],
            "stiffness": _matrix_json(self.stiffness),
            "damping": _matrix_json(self.damping),
            "parts": {
                name: {"stiffness": _matrix_json(k), "damping": _matrix_json(c)}
                for name, (k, c) in self.parts.items()
            },
        }
        for name in ("step", "convergence", "frequency_hz", "amplitude", "orbit"):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        return out


# -- the model's force parts --------------------------------------------------------------------
def _clearance(damper: DamperModel) -> float:
    p = damper.params
    return float(p.c) if isinstance(p, FLSFDParams) else float(p.c1)


def _part_names(damper: DamperModel) -> tuple[str, ...]:
    return FLSFD_PARTS if isinstance(damper.params, FLSFDParams) else ERSFD_PARTS


def _part_forces(damper: DamperModel, X: np.ndarray) -> np.ndarray:
    """Forces of every part at the states ``X`` (n, 4): array ``(n_parts, n, 2)``, N."""
    r = damper.evaluate_many(X)
    fx, fy = np.asarray(r.Fx, dtype=float), np.asarray(r.Fy, dtype=float)
    if isinstance(damper.params, FLSFDParams):
        film = np.stack([fx, fy], axis=-1)
        return np.stack([film, film])
    outer = np.stack([np.asarray(r.Fx_outer, dtype=float), np.asarray(r.Fy_outer, dtype=float)], axis=-1)
    ring = np.stack([np.asarray(r.Fx_ring, dtype=float), np.asarray(r.Fy_ring, dtype=float)], axis=-1)
    journal = np.stack([fx, fy], axis=-1)
    if getattr(damper, "journal_force", "inner") == "total":
        total, inner = journal, journal - outer - ring
    else:
        inner, total = journal, journal + outer + ring
    return np.stack([inner, outer, ring, total])


def _positive_finite(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0; got {value!r}")
    return value


def _evaluate(damper: DamperModel, X: np.ndarray, what: str) -> np.ndarray:
    try:
        return _part_forces(damper, X)
    except ContactError as exc:
        raise ContactError(f"{what}: {exc}") from None


# -- linearisation ------------------------------------------------------------------------------
def _columns(damper: DamperModel, q0: np.ndarray, h: float, u: float) -> tuple[np.ndarray, np.ndarray]:
    """K and C of every part from steps ``h`` (m) and velocity step ``u`` (m/s): ``(n_parts, 2, 2)`` each."""
    rows = []
    for j in range(2):
        for side in (1.0, -1.0):
            q = q0.copy()
            q[j] += side * h
            for vel in (0.0, u, -u):
                v = np.zeros(2)
                v[j] = vel
                rows.append([q[0], q[1], v[0], v[1]])
    F = _evaluate(
        damper, np.array(rows), f"the linearisation step h = {h:.3g} m about ({q0[0]:.6g}, {q0[1]:.6g}) m"
    ).reshape(-1, 2, 2, 3, 2)  # part, column j, side, velocity, force component
    K = -(F[:, :, 0, 0, :] - F[:, :, 1, 0, :]) / (2 * h)  # (part, j, i)
    C_side = -(F[:, :, :, 1, :] - F[:, :, :, 2, :]) / (2 * u)  # (part, j, side, i)
    C = C_side.mean(axis=2)
    return np.swapaxes(K, 1, 2), np.swapaxes(C, 1, 2)


def _rel_change(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.max(np.abs(b), axis=(-2, -1))
    diff = np.max(np.abs(a - b), axis=(-2, -1))
    rel = np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), diff)
    return float(np.max(rel))


def linearise(
    damper: DamperModel,
    x0: float = 0.0,
    y0: float = 0.0,
    *,
    step: float | None = None,
    velocity_step: float | None = None,
) -> DamperCoefficients:
    """Linearised stiffness and damping matrices of a damper model about a static journal position.

    Parameters
    ----------
    damper : DamperModel
        :class:`ersfd.ERSFD`, :class:`ersfd.FLSFD` (or the surrogate, which has the ERSFD's parts).
        Whatever its ``journal_force``, the top-level matrices are those of the total force and the
        inner film alone is in ``parts["inner_film"]``.
    x0, y0 : float
        Static journal position, m (damper frame); the journal is at rest there.
    step : float, optional
        Position step ``h``, m; default ``1e-5`` of the clearance (``c1``, or ``c`` for the FLSFD).
    velocity_step : float, optional
        Velocity step, m/s; default ``1e3 / s`` times the step. The result does not depend on it (the
        film forces are homogeneous of degree 1 in the velocity).

    Returns
    -------
    DamperCoefficients
        ``K = -dF/dq`` (N/m) and ``C = -dF/dv`` (N s/m) of the total force and of each part, with the
        step and the step-halving ``convergence``.

    Raises
    ------
    ValueError
        Non-finite position, non-positive or non-finite steps.
    ContactError
        ``q0`` or ``q0 +- step`` at or beyond the model's contact limit.

    Notes
    -----
    Sign convention, the meaning at non-smooth points (pi film at zero velocity, the ERSFD's boss
    contact switching) and the numerics: module docstring and docs/damper_coefficients.md.
    """
    x0, y0, _, _ = check_state(x0, y0, 0.0, 0.0)
    h = STEP_FRACTION * _clearance(damper) if step is None else _positive_finite("step", step)
    u = VELOCITY_PER_STEP * h if velocity_step is None else _positive_finite("velocity_step", velocity_step)
    q0 = np.array([x0, y0])
    static = _static_force(damper, x0, y0, "the static position")
    K1, C1 = _columns(damper, q0, h, u)
    K2, C2 = _columns(damper, q0, h / 2, u)
    K = (4 * K2 - K1) / 3  # central difference: error O(h^2)
    C = 2 * C2 - C1  # mean of one-sided limits: error O(h) where the contact set switches
    conv = max(_rel_change(K1, K2), _rel_change(C1, C2))
    return _coefficients(damper, x0, y0, static, K, C, step=h, convergence=conv)


def _static_force(damper: DamperModel, x0: float, y0: float, where: str) -> np.ndarray:
    """Every part's force (part, 2) at rest at ``(x0, y0)``; ``where`` names the position in messages."""
    return _evaluate(damper, np.array([[x0, y0, 0.0, 0.0]]), where)[:, 0, :]


def _coefficients(
    damper: DamperModel,
    x0: float,
    y0: float,
    static: np.ndarray,
    K: np.ndarray,
    C: np.ndarray,
    **extra: Any,
) -> DamperCoefficients:
    """The result from per-part matrices ``K``, ``C`` (part, 2, 2) and forces at rest ``static``
    (part, 2), the total last, with ``extra`` fields."""
    return coefficients_of_parts(_part_names(damper), x0, y0, static, K, C, **extra)


def coefficients_of_parts(
    names: tuple[str, ...],
    x0: float,
    y0: float,
    static: np.ndarray,
    K: np.ndarray,
    C: np.ndarray,
    **extra: Any,
) -> DamperCoefficients:
    """A :class:`DamperCoefficients` from per-part matrices ``K``, ``C`` (part, 2, 2) and forces at
    rest ``static`` (part, 2) of the parts ``names``, the total last, with ``extra`` fields."""
    parts = {name: (K[i], C[i]) for i, name in enumerate(names)}
    return DamperCoefficients(
        x0=x0,
        y0=y0,
        static_force=static[-1].copy(),
        stiffness=K[-1].copy(),
        damping=C[-1].copy(),
        parts=parts,
        **extra,
    )


# -- equivalent coefficients of finite orbits ----------------------------------------------------
def orbit_coefficients(
    damper: DamperModel,
    x0: float,
    y0: float,
    frequency_hz: float,
    amplitude: float,
    *,
    orbit: str = "line",
    n_samples: int = 256,
) -> DamperCoefficients:
    """Equivalent K and C from the force response to two harmonic orbits about ``(x0, y0)``.

    The journal is driven through the full model on two orbits of amplitude ``a`` at ``omega = 2 pi f``:
    ``"line"``: ``dq = a cos(wt) e_x`` and ``a cos(wt) e_y``; ``"circular"``: forward
    ``a (cos wt, sin wt)`` and backward ``a (cos wt, -sin wt)``. The force's fundamental (Fourier
    coefficients from ``n_samples`` midpoint samples per period) gives, for each part,
    ``F1 = -(K + i omega C) Q`` for both orbits, solved for the 2x2 ``K`` (in-phase) and ``C``
    (quadrature). For a force linear in the state both orbit pairs return it exactly.

    Parameters
    ----------
    damper : DamperModel
        As for :func:`linearise`.
    x0, y0 : float
        Orbit centre, m.
    frequency_hz : float
        Orbit frequency, Hz (> 0).
    amplitude : float
        Orbit amplitude ``a``, m (> 0).
    orbit : {"line", "circular"}
        The orbit pair.
    n_samples : int
        Samples per period (even, >= 8).

    Returns
    -------
    DamperCoefficients
        With ``frequency_hz``, ``amplitude`` and ``orbit`` set; ``static_force`` at ``(x0, y0)`` at rest.
    """
    x0, y0, _, _ = check_state(x0, y0, 0.0, 0.0)
    f = _positive_finite("frequency_hz", frequency_hz)
    a = _positive_finite("amplitude", amplitude)
    if orbit not in ORBITS:
        raise ValueError(f"orbit must be one of {ORBITS}; got {orbit!r}")
    if not (isinstance(n_samples, int) and n_samples >= 8 and n_samples % 2 == 0):
        raise ValueError(f"n_samples must be an even integer >= 8; got {n_samples!r}")
    w = 2 * math.pi * f
    phase = w * (np.arange(n_samples) + 0.5) / (n_samples * f)
    cw, sw = np.cos(phase), np.sin(phase)
    if orbit == "line":
        shapes = [(np.array([1.0, 0.0]), np.zeros(2)), (np.array([0.0, 1.0]), np.zeros(2))]
    else:  # dq = a (c cos wt + s sin wt)
        shapes = [(np.array([1.0, 0.0]), np.array([0.0, 1.0])), (np.array([1.0, 0.0]), np.array([0.0, -1.0]))]
    Q = np.empty((2, 2), dtype=complex)
    F1 = []
    for n, (c_vec, s_vec) in enumerate(shapes):
        dq = a * (np.outer(cw, c_vec) + np.outer(sw, s_vec))
        dv = a * w * (np.outer(-sw, c_vec) + np.outer(cw, s_vec))
        X = np.column_stack([x0 + dq[:, 0], y0 + dq[:, 1], dv[:, 0], dv[:, 1]])
        F = _evaluate(damper, X, f"the {orbit} orbit of amplitude {a:.3g} m about ({x0:.6g}, {y0:.6g}) m")
        Fc = 2.0 / n_samples * np.einsum("pni,n->pi", F, cw)
        Fs = 2.0 / n_samples * np.einsum("pni,n->pi", F, sw)
        F1.append(Fc - 1j * Fs)  # F ~ Re(F1 exp(i w t))
        Q[:, n] = a * (c_vec - 1j * s_vec)
    Fm = np.stack(F1, axis=-1)  # (part, i, orbit)
    H = -Fm @ np.linalg.inv(Q)
    K, C = H.real, H.imag / w
    static = _static_force(damper, x0, y0, "the orbit centre")
    return _coefficients(damper, x0, y0, static, K, C, frequency_hz=f, amplitude=a, orbit=orbit)
