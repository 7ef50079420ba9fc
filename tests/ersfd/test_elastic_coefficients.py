"""Frequency-dependent coefficients of the elastic-ring damper: the quasi-static limit, the Maxwell-like
trend, and the linearisation against small time-domain orbits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ersfd.elastic_coefficients import elastic_linearise, elastic_orbit_coefficients
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams


@pytest.fixture(scope="module")
def model():
    """The massless ring (the films in series with the ring, no inertia line)."""
    return ElasticERSFD(ring=ElasticRingParams(n_per=1, inertia=False))


@pytest.fixture(scope="module")
def massive():
    return ElasticERSFD(ring=ElasticRingParams(n_per=1, inertia=True))


@pytest.fixture(scope="module")
def q0(model):
    c1 = model.params.c1
    return 0.3 * c1 * math.cos(0.2), 0.3 * c1 * math.sin(0.2)


def _static_stiffness(model, x0, y0):
    """Independent: -dF/dq of the contact force with the ring in static equilibrium (no films)."""
    h = 1e-6 * model.params.c1
    cols = []
    for j in range(2):
        f = []
        for s in (1, -1):
            q = [x0, y0]
            q[j] += s * h
            fin, _ = model.contact_forces(q[0], q[1], model.static_ring(*q))
            f.append(-np.array([fin @ model._boss_cos, fin @ model._boss_sin]))
        cols.append(-(f[0] - f[1]) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("kind", ["massless", "massive"])
def test_low_frequency_limit_is_the_static_ring_stiffness(model, massive, q0, kind):
    model = model if kind == "massless" else massive
    (r,) = elastic_linearise(model, *q0, [1e-3])
    K0 = _static_stiffness(model, *q0)
    np.testing.assert_allclose(r.stiffness, K0, rtol=0, atol=1e-5 * np.abs(K0).max())
    assert r.convergence < 1e-5
    # the films carry no force at rest: the static stiffness is the ring's, all in the contacts
    np.testing.assert_allclose(r.parts["inner_film"][0], 0.0, atol=1e-6 * np.abs(K0).max())


def test_films_in_series_with_the_ring_stiffen_and_damp_less_with_frequency(model, q0):
    res = elastic_linearise(model, *q0, [10, 200, 1000, 5000, 20000])
    kxx = [r.stiffness[0, 0] for r in res]
    cxx = [r.damping[0, 0] for r in res]
    cyy = [r.damping[1, 1] for r in res]
    assert all(np.diff(kxx) > 0) and kxx[-1] > 10 * kxx[0]
    assert all(np.diff(cxx) < 0) and all(np.diff(cyy) < 0)
    for r in res:  # symmetric (a passive, non-rotating element) and dissipative
        np.testing.assert_allclose(r.stiffness, r.stiffness.T, rtol=1e-6, atol=1e-6 * abs(r.stiffness).max())
        assert np.all(np.linalg.eigvalsh(0.5 * (r.damping + r.damping.T)) > 0)


def test_the_ring_mass_is_an_inertia_line_at_high_frequency(model, massive, q0):
    """With its mass the ring's dynamic stiffness falls below the massless one as the frequency rises
    (``-w^2 m``): alike at 10 Hz, 27 % lower at 1 kHz, negative by 5 kHz."""
    f = [10.0, 1000.0, 5000.0]
    k0 = [r.stiffness[0, 0] for r in elastic_linearise(model, *q0, f)]
    k1 = [r.stiffness[0, 0] for r in elastic_linearise(massive, *q0, f)]
    assert k1[0] == pytest.approx(k0[0], rel=1e-3)
    assert 0.6 * k0[1] < k1[1] < 0.85 * k0[1]
    assert k1[2] < 0 < k0[2]


def test_refuses_a_contact_at_its_switch(model):
    with pytest.raises(ValueError, match=r"contact switch.*elastic_orbit_coefficients"):
        elastic_linearise(model, 0.0, 0.0, [100.0])
    with pytest.raises(ValueError, match="frequency"):
        elastic_linearise(model, 1e-5, 0.0, [0.0])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["massless", "massive"])
def test_linearisation_against_small_time_domain_orbits(model, massive, q0, kind):
    """Line orbits of 0.002 c1 at 2000 Hz: the orbits' equivalent coefficients converge to the
    linearisation at second order in the samples per period (the ring's SDIRK2 steps)."""
    model = model if kind == "massless" else massive
    f, a = 2000.0, 2e-3 * model.params.c1
    (lin,) = elastic_linearise(model, *q0, [f])
    err = {}
    for ns in (32, 64):
        o = elastic_orbit_coefficients(model, *q0, f, a, n_samples=ns)
        # against the dynamic stiffness |K + i w C| (the phase error of the time steps moves w C into K)
        H = np.abs(lin.stiffness + 2j * np.pi * f * lin.damping).max()
        err[ns] = (
            np.abs(o.stiffness - lin.stiffness).max() / H,
            2 * np.pi * f * np.abs(o.damping - lin.damping).max() / H,
        )
    assert err[64][0] < 0.4 * err[32][0] and err[64][1] < 0.4 * err[32][1]
    assert err[64][0] < 5e-3 and err[64][1] < 5e-3
