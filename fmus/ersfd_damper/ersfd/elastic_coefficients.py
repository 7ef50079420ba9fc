"""Frequency-dependent coefficients of the ERSFD with the elastic ring (a films-in-series-with-ring element).

With the elastic ring the damper has internal state (the ring coordinates ``d``), so its small-
perturbation force is not a function of the journal's position and velocity alone: for a harmonic
journal motion ``dq e^{i w t}`` about a static position ``q0`` (journal and ring at rest there,
``d0 = static_ring(q0)``) the ring answers through its own dynamics,

    d' = f(q, v, d):      i w dd = A dd + (B_q + i w B_v) dq,
    F  = g(q, v, d):      dF     = G_d dd + (E_q + i w E_v) dq,

(``A = df/dd`` etc., from central differences of :meth:`ersfd.elastic_ring.ElasticERSFD.rate`), and
the dynamic stiffness ``H(w) = -dF/dq = -(G_d (i w I - A)^-1 (B_q + i w B_v) + E_q + i w E_v)`` gives
``K(w) = Re H`` (N/m) and ``C(w) = Im H / w`` (N s/m), in the sign convention of
:mod:`ersfd.coefficients`. At low frequency the ring follows the journal quasi-statically (``K`` the
static stiffness of ring and contacts, ``C`` the films' damping with the ring moving along); at high
frequency the films cannot move the ring, which is left in series with them (the Maxwell-like
behaviour of a damper in series with a spring).

The linearisation needs a force differentiable at ``q0``: every boss contact away from its switch
(penetration not within ``4 h`` of zero: a step moves one coordinate by ``h``).
At the centre with no interference every boss is exactly
at its switch; there the response to a small orbit is piecewise linear (positively homogeneous in the
amplitude) and its equivalent coefficients come from the orbit itself, :func:`elastic_orbit_coefficients`
(also the time-domain check of :func:`elastic_linearise`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .coefficients import STEP_FRACTION, VELOCITY_PER_STEP, DamperCoefficients, coefficients_of_parts
from .elastic_ring import ElasticERSFD, RingRate
from .result import check_state
from .ring_dynamics import drive

__all__ = ["ELASTIC_PARTS", "elastic_linearise", "elastic_orbit_coefficients"]

#: Force parts on the journal: the inner film, the inner boss contacts, their sum.
ELASTIC_PARTS = ("inner_film", "ring", "total")

#: Contacts closer to their switch than this many position steps make the force non-differentiable.
SWITCH_MARGIN = 4.0


def _parts(model: ElasticERSFD, rr: RingRate) -> np.ndarray:
    """``(3, 2)``: inner film, ring contacts, total force on the journal (N)."""
    r = rr.result
    return _split(model, np.array([r.Fx, r.Fy]), np.array([r.Fx_ring, r.Fy_ring]))


def _split(model: ElasticERSFD, journal: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """:data:`ELASTIC_PARTS` stacked on a new first axis, from the model's journal force and the ring
    contacts' force (arrays of the same shape, ``(..., 2)``, N)."""
    inner = journal - ring if model.journal_force == "total" else journal
    return np.stack([inner, ring, inner + ring])


def _outputs(model: ElasticERSFD, z: np.ndarray) -> np.ndarray:
    rr = model.rate(z[0], z[1], z[2], z[3], z[4:])
    return np.concatenate([rr.state_rate, _parts(model, rr).ravel()])


def _jacobian(model: ElasticERSFD, z0: np.ndarray, h: float, u: float) -> np.ndarray:
    """Central differences of ``(state rate, parts)`` in ``z = (x, y, vx, vy, state)``: (n_out, n_z)
    (position steps ``h`` for the displacements, velocity steps ``u`` for the ring's velocities)."""
    n = model.n_nodes
    steps = np.r_[h, h, u, u, np.full(n, h), np.full(model.n_state - n, u)]
    cols = []
    for j, s in enumerate(steps):
        zp, zm = z0.copy(), z0.copy()
        zp[j] += s
        zm[j] -= s
        cols.append((_outputs(model, zp) - _outputs(model, zm)) / (2 * s))
    return np.column_stack(cols)


def _check_contacts(model: ElasticERSFD, x0: float, y0: float, d0: np.ndarray, h: float) -> None:
    s_in, s_out = model.penetrations(x0, y0, d0)
    s = np.abs(np.r_[s_in, s_out])
    k = int(np.argmin(s))
    if s[k] <= SWITCH_MARGIN * h:
        side = "inner" if k < s_in.size else "outer"
        raise ValueError(
            f"at ({x0:.6g}, {y0:.6g}) m the {side} boss {k % s_in.size} is at its contact switch "
            f"(penetration {s[k]:.3g} m, within {SWITCH_MARGIN:g} steps of {h:.3g} m): the force is not "
            "differentiable there; use elastic_orbit_coefficients (the equivalent coefficients of a small "
            "orbit) or a position off the switch (an interference > 0 engages every boss at the centre)"
        )


def _dynamic(J: np.ndarray, n: int, w: float) -> np.ndarray:
    """``H(w)`` of every part, (3, 2, 2) complex."""
    A, Bq, Bv = J[:n, 4:], J[:n, 0:2], J[:n, 2:4]
    G, Eq, Ev = J[n:, 4:], J[n:, 0:2], J[n:, 2:4]
    dd = np.linalg.solve(1j * w * np.eye(n) - A, Bq + 1j * w * Bv)
    H = -(G @ dd + Eq + 1j * w * Ev)  # (6, 2): rows part-major (part, component)
    return H.reshape(3, 2, 2)


def elastic_linearise(
    model: ElasticERSFD,
    x0: float,
    y0: float,
    frequencies_hz: Sequence[float],
    *,
    step: float | None = None,
) -> list[DamperCoefficients]:
    """``K(w)`` and ``C(w)`` of the elastic-ring damper about a static position, per frequency.

    Parameters
    ----------
    model : ElasticERSFD
    x0, y0 : float
        Static journal position, m; journal and ring at rest there.
    frequencies_hz : sequence of float
        Frequencies, Hz (> 0).
    step : float, optional
        Position step, m (default ``1e-5 c1``); velocities step ``1e3 / s`` times it (exact: the films
        are linear in the velocities).

    Returns
    -------
    list of DamperCoefficients
        One per frequency: ``frequency_hz`` set, parts ``inner_film``, ``ring``, ``total``; ``step`` and
        ``convergence`` (the largest change of any part's K or C between steps ``h`` and ``h/2``,
        relative to the largest coefficient of the total's K or C).

    Raises
    ------
    ValueError
        A boss contact at its switch (module docstring), a bad frequency or step.
    """
    x0, y0, _, _ = check_state(x0, y0, 0.0, 0.0)
    freqs = [_positive("frequency", f) for f in frequencies_hz]
    if not freqs:
        raise ValueError("frequencies_hz must name at least one frequency (Hz)")
    h = STEP_FRACTION * model.params.c1 if step is None else _positive("step", step)
    d0 = model.static_ring(x0, y0)
    _check_contacts(model, x0, y0, d0, h)
    z0 = np.r_[x0, y0, 0.0, 0.0, d0]
    n = model.n_state
    J1 = _jacobian(model, z0, h, VELOCITY_PER_STEP * h)
    J2 = _jacobian(model, z0, h / 2, VELOCITY_PER_STEP * h / 2)
    J = (4 * J2 - J1) / 3
    static = _parts(model, model.rate(x0, y0, 0.0, 0.0, d0))
    out = []
    for f in freqs:
        w = 2 * math.pi * f
        H, H1, H2 = _dynamic(J, n, w), _dynamic(J1, n, w), _dynamic(J2, n, w)
        # against the total's matrices: a part's own scale can be zero (the films' stiffness at rest)
        dk = np.max(np.abs(H1.real - H2.real)) / max(np.max(np.abs(H2[-1].real)), 1e-300)
        dc = np.max(np.abs(H1.imag - H2.imag)) / max(np.max(np.abs(H2[-1].imag)), 1e-300)
        conv = float(max(dk, dc))
        out.append(_result(x0, y0, static, H.real, H.imag / w, frequency_hz=f, step=h, convergence=conv))
    return out


def _positive(name: str, v: float) -> float:
    v = float(v)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0; got {v!r}")
    return v


def _result(x0, y0, static, K, C, **extra) -> DamperCoefficients:
    return coefficients_of_parts(ELASTIC_PARTS, x0, y0, static, K, C, **extra)


def _period_parts(model: ElasticERSFD, orbit, t: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drive one period from ring state ``d``: the parts' forces at its samples (part, n, 2) without
    the closing sample, and the ring state at its end."""
    out = drive(model, orbit, t, d)
    journal = np.stack([out["Fx"], out["Fy"]], axis=-1)
    ring = np.stack([out["Fx_ring"], out["Fy_ring"]], axis=-1)
    return _split(model, journal, ring)[:, :-1], out["state"][-1]


#: A period is settled when it repeats the previous one to this fraction of the force's swing.
SETTLED = 1e-3


def elastic_orbit_coefficients(
    model: ElasticERSFD,
    x0: float,
    y0: float,
    frequency_hz: float,
    amplitude: float,
    *,
    n_samples: int = 64,
    max_periods: int = 400,
) -> DamperCoefficients:
    """Equivalent ``K`` and ``C`` of line orbits along x and y about ``(x0, y0)`` at one frequency.

    The journal is driven on ``dq = a sin(w t) e_j``, ``n_samples`` a period
    (:func:`ersfd.ring_dynamics.drive`), period after period until one repeats the previous to
    ``SETTLED`` of the force's swing; the fundamental of the force over that period gives
    ``F1 = -(K + i w C) Q`` per part, as :func:`ersfd.orbit_coefficients`. The ring starts on the
    linearised periodic response where the force is differentiable at ``q0`` (its slowest modes relax
    in ~7 ms), else at rest (``static_ring(q0)``).

    Raises
    ------
    RuntimeError
        Not settled in ``max_periods`` periods.
    """
    x0, y0, _, _ = check_state(x0, y0, 0.0, 0.0)
    f = _positive("frequency_hz", frequency_hz)
    a = _positive("amplitude", amplitude)
    if not (isinstance(n_samples, int) and n_samples >= 8 and n_samples % 2 == 0):
        raise ValueError(f"n_samples must be an even integer >= 8; got {n_samples!r}")
    if not (isinstance(max_periods, int) and max_periods >= 2):
        raise ValueError(f"max_periods must be an integer >= 2; got {max_periods!r}")
    w = 2 * math.pi * f
    t = np.linspace(0.0, 1.0 / f, n_samples + 1)
    d0 = model.static_ring(x0, y0)
    h = STEP_FRACTION * model.params.c1
    try:
        _check_contacts(model, x0, y0, d0, h)
        J = _jacobian(model, np.r_[x0, y0, 0.0, 0.0, d0], h, VELOCITY_PER_STEP * h)
    except ValueError:
        J = None  # a contact at its switch: start at rest
    n = model.n_state
    F1 = []
    for e in (np.array([1.0, 0.0]), np.array([0.0, 1.0])):
        d = d0
        if J is not None:  # dq = Re(-i a e^{iwt}) e: the ring's linear response at t = 0
            rhs = (J[:n, 0:2] + 1j * w * J[:n, 2:4]) @ (-1j * a * e)
            d = d0 + np.linalg.solve(1j * w * np.eye(n) - J[:n, 4:], rhs).real

        def orbit(tt, e=e):
            s, c = math.sin(w * tt), math.cos(w * tt)
            return x0 + a * s * e[0], y0 + a * s * e[1], a * w * c * e[0], a * w * c * e[1]

        prev, d = _period_parts(model, orbit, t, d)
        for _ in range(2, max_periods + 1):
            last, d = _period_parts(model, orbit, t, d)
            change = float(np.max(np.abs(last - prev)))
            swing = float(np.max(np.abs(last - last.mean(axis=1, keepdims=True))))
            if change <= SETTLED * max(swing, 1e-30):
                break
            prev = last
        else:
            raise RuntimeError(
                f"the orbit at {f:g} Hz about ({x0:.6g}, {y0:.6g}) m has not settled in {max_periods} "
                f"periods "
                f"(the last two differ by {change:.3g} N of a {swing:.3g} N swing)"
            )
        ph = w * t[:-1]
        Fc = 2.0 / n_samples * np.einsum("pni,n->pi", last, np.cos(ph))
        Fs = 2.0 / n_samples * np.einsum("pni,n->pi", last, np.sin(ph))
        F1.append(Fc - 1j * Fs)  # F ~ Re(F1 e^{iwt})
    # dq = a sin(wt) e_j = Re(-i a e^{iwt}) e_j: Q = -i a I
    Fm = np.stack(F1, axis=-1)  # (part, i, j)
    H = -Fm / (-1j * a)
    static = _parts(model, model.rate(x0, y0, 0.0, 0.0, d0))
    return _result(x0, y0, static, H.real, H.imag / w, frequency_hz=f, amplitude=a, orbit="line")
