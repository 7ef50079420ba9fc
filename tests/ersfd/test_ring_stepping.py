"""The elastic ring's time stepping: the stability bound against the exact spectral radius, explicit RK4
sub-steps converging at fourth order, the implicit fall-back near contact."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ersfd import ERSFDParams
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_dynamics import RK4_LIMIT, advance

P = ERSFDParams()
C1 = P.c1
F_MESH = 3917.0  # Hz: the quickstart's mesh frequency


@pytest.fixture(scope="module")
def ring() -> ElasticERSFD:
    """The default ring (with its mass, n_per = 4): the one runs take."""
    return ElasticERSFD(film="2pi", journal_force="total")


def _radius(model: ElasticERSFD, x: float, y: float) -> float:
    """The exact spectral radius of the Jacobian with every contact closed (dense eigenvalues)."""
    rr = model.rate(x, y, 0.0, 0.0, model.static_ring(x, y))
    n = model.n_nodes
    kc = np.zeros(n)
    kc[model.ring.inner_nodes] = kc[model.ring.outer_nodes] = model.ring_params.k_contact
    if model.M_inv is None:
        J = np.linalg.solve(rr.D, model.K + np.diag(kc))
    else:
        J = rr.jacobian.copy()
        J[n:, :n] = -model.M_inv @ (model.K + np.diag(kc))
    return float(np.max(np.abs(np.linalg.eigvals(J))))


@pytest.mark.parametrize("eps", [0.0, 0.5, 0.8, 0.9])
def test_the_rate_bound_bounds_the_spectral_radius_tightly(ring, eps) -> None:
    x, y = eps * C1 * math.cos(0.3), eps * C1 * math.sin(0.3)
    exact = _radius(ring, x, y)
    bound = ring.fastest_rate(x, y)
    assert exact <= bound * (1 + 1e-9)
    assert bound <= 1.5 * exact


@pytest.mark.parametrize("eps", [0.0, 0.3, 0.6, 0.85])
def test_the_rate_without_linearisation_is_the_rate(ring, eps) -> None:
    """One film solve per film with the state's own ring rate gives the rate and every output of the
    linearised evaluation (the pressure is linear in the squeeze velocity) to rounding."""
    rng = np.random.default_rng(int(eps * 100))
    x, y = eps * C1 * math.cos(1.1), eps * C1 * math.sin(1.1)
    z = ring.static_ring(x, y)
    z[: ring.n_nodes] += 1e-7 * rng.standard_normal(ring.n_nodes)
    z[ring.n_nodes :] = 0.02 * rng.standard_normal(ring.n_nodes)
    full = ring.rate(x, y, 0.03, -0.01, z)
    fast = ring.rate(x, y, 0.03, -0.01, z, linearise=False)
    assert fast.D is None and fast.jacobian is None and full.D is not None
    scale = np.abs(full.state_rate[ring.n_nodes :]).max()
    n = ring.n_nodes
    np.testing.assert_allclose(fast.state_rate[n:], full.state_rate[n:], atol=1e-12 * scale)
    f = max(abs(full.result.Fx), abs(full.result.Fy))
    for name in ("Fx", "Fy", "Fx_outer", "Fy_outer", "Fx_ring", "Fy_ring", "h_min"):
        a, b = getattr(full.result, name), getattr(fast.result, name)
        assert abs(a - b) <= 1e-12 * (f if name != "h_min" else C1), name
    for name in ("p_max_inner", "p_max_outer"):
        assert getattr(fast.result, name) == pytest.approx(getattr(full.result, name), rel=1e-12)


@pytest.mark.parametrize(("eps", "loose"), [(0.0, 1.1), (0.3, 1.5), (0.6, 3.6), (0.8, 11.0), (0.9, 20.0)])
def test_the_bound_without_the_films_damping_is_rigorous(ring, eps, loose) -> None:
    """The bound from each cavity's thinnest point (no ``D``) is never below the bound with ``D`` nor
    the exact radius, and as tight as the docstring says."""
    x, y = eps * C1 * math.cos(0.3), eps * C1 * math.sin(0.3)
    z = ring.static_ring(x, y)
    tight = ring.rate_bound(ring.rate(x, y, 0.0, 0.0, z))
    cheap = ring.rate_bound(ring.rate(x, y, 0.0, 0.0, z, linearise=False))
    assert _radius(ring, x, y) <= tight * (1 + 1e-9)
    assert tight <= cheap * (1 + 1e-12)
    assert cheap <= loose * tight


def test_the_massless_bound_is_the_exact_radius() -> None:
    m = ElasticERSFD(ring=ElasticRingParams(n_per=2, inertia=False), film="2pi")
    np.testing.assert_allclose(m.fastest_rate(2e-5, 1e-5), _radius(m, 2e-5, 1e-5), rtol=1e-8)


def _orbit(t: float) -> tuple[float, float, float, float]:
    """A journal vibrating at the mesh frequency about the centre, where the bosses switch (the series
    quickstart's journal: a few um)."""
    w = 2 * math.pi * F_MESH
    ax, ay = 1.5e-6, 5e-6
    return (
        ax * math.sin(w * t + 0.7),
        ay * math.sin(w * t),
        ax * w * math.cos(w * t + 0.7),
        ay * w * math.cos(w * t),
    )


def _drive(model: ElasticERSFD, t: np.ndarray, max_step: float | None) -> np.ndarray:
    d = model.static_ring(*_orbit(float(t[0]))[:2])
    out = []
    for k in range(len(t)):
        if k:
            t0 = float(t[k - 1])
            d = advance(model, d, float(t[k]) - t0, lambda tau, t0=t0: _orbit(t0 + tau), max_step).state
        r = model.rate(*_orbit(float(t[k])), d).result
        out.append((r.Fx, r.Fy))
    return np.array(out)


@pytest.mark.slow
def test_explicit_sub_steps_converge_at_fourth_order_and_beat_the_implicit_step(ring) -> None:
    """One mesh period at 8 us samples (the communication step): RK4 sub-steps of 2 / 1 / 0.5 us against
    0.25 us; the error falls ~16x per halving (fourth order, measured 13.6x and 6.3x: the contacts'
    switching bends the asymptote), and at 2 us it is 5x smaller than one implicit step per 8 us."""
    t = np.arange(0, 1.0 / F_MESH + 1e-12, 1.0 / F_MESH / 32)
    ref = _drive(ring, t, 0.25e-6)
    err = {}
    for ms in (2e-6, 1e-6, 0.5e-6, None):
        F = _drive(ring, t, ms)
        err[ms] = float(np.max(np.abs(F - ref)) / np.ptp(ref[:, 1]))
    assert err[1e-6] < err[2e-6] / 5 and err[0.5e-6] < err[1e-6] / 3
    assert err[2e-6] < 0.2 * err[None]
    assert err[2e-6] < 0.02


def test_the_explicit_step_respects_the_stability_bound(ring) -> None:
    """A long ``max_step`` is cut into RK4 steps within the bound, not taken in one unstable step."""
    t = np.array([0.0, 8e-6, 16e-6])
    rate = ring.fastest_rate()
    assert 8e-6 * rate > 2.8  # one RK4 step of 8 us would be unstable here
    F = _drive(ring, t, 8e-6)
    F_fine = _drive(ring, t, 1e-6)
    assert np.all(np.isfinite(F))
    np.testing.assert_allclose(F, F_fine, atol=0.05 * np.abs(F_fine).max())
    assert RK4_LIMIT < 2.8


def test_near_contact_the_step_falls_back_to_the_implicit_one() -> None:
    """At eps 0.9 the films' damping makes the ring stiff (bound x 2 us >> RK4's limit): the sub-steps
    are implicit, and the result is the implicit stepping's."""
    m = ElasticERSFD(ring=ElasticRingParams(n_per=1), film="2pi")
    e = 0.9 * C1
    assert 2e-6 * m.fastest_rate(e, 0.0) > 4 * RK4_LIMIT

    def journal(tau: float) -> tuple[float, float, float, float]:
        return e, 1e-3 * tau, 0.0, 1e-3

    d0 = m.static_ring(e, 0.0)
    sub = advance(m, d0, 4e-6, journal, max_step=2e-6).state
    a = advance(m, d0, 2e-6, journal).state
    b = advance(m, a, 2e-6, lambda tau: journal(2e-6 + tau)).state
    np.testing.assert_array_equal(sub, b)


def test_max_step_is_checked(ring) -> None:
    d0 = ring.static_ring()
    for bad in (0.0, -1e-6, math.inf, math.nan):
        with pytest.raises(ValueError, match="max_step"):
            advance(ring, d0, 1e-6, lambda tau: (0.0, 0.0, 0.0, 0.0), bad)
