"""The compiled elastic-ring rate (ersfd.ring_nb) against the Python method it mirrors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ersfd import ContactError
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_nb import pack, ring_rate_nb


@pytest.fixture(scope="module", params=["inner", "total"])
def model(request) -> ElasticERSFD:
    return ElasticERSFD(film="2pi", journal_force=request.param)


@pytest.mark.parametrize("eps", [0.0, 0.2, 0.5, 0.8, 0.9])
def test_the_compiled_rate_is_the_methods(model, eps) -> None:
    rng = np.random.default_rng(int(10 * eps))
    c1 = model.params.c1
    x, y = eps * c1 * math.cos(2.1), eps * c1 * math.sin(2.1)
    z = model.static_ring(x, y)
    n = model.n_nodes
    z[:n] += 2e-7 * rng.standard_normal(n)
    z[n:] = 0.02 * rng.standard_normal(n)
    vx, vy = 0.03, -0.02
    want = model.rate(x, y, vx, vy, z, linearise=False)
    got = np.empty(model.n_state)
    fx, fy = ring_rate_nb(x, y, vx, vy, z, model.packed(), got)
    f = max(abs(want.result.Fx), abs(want.result.Fy))
    assert abs(fx - want.result.Fx) <= 1e-13 * f and abs(fy - want.result.Fy) <= 1e-13 * f
    np.testing.assert_array_equal(got[:n], z[n:])
    acc = want.state_rate[n:]
    assert np.abs(got[n:] - acc).max() <= 1e-11 * np.abs(acc).max()


def test_contact_raises_or_saturates_as_the_method_does() -> None:
    err = ElasticERSFD(film="2pi", contact="error")
    sat = ElasticERSFD(film="2pi", contact="saturate")
    c1 = err.params.c1
    z = err.static_ring(0.5 * c1, 0.0)
    out = np.empty(err.n_state)
    with pytest.raises(ContactError):
        ring_rate_nb(0.995 * c1, 0.0, 0.0, 0.0, z, err.packed(), out)
    with pytest.raises(ContactError):
        err.rate(0.995 * c1, 0.0, 0.0, 0.0, z)
    fx, _ = ring_rate_nb(0.995 * c1, 0.0, 0.01, 0.0, z, sat.packed(), out)
    want = sat.rate(0.995 * c1, 0.0, 0.01, 0.0, z, linearise=False)
    assert want.result.saturated
    assert fx == pytest.approx(want.result.Fx, rel=1e-12)


def test_the_massless_ring_has_no_compiled_rate() -> None:
    with pytest.raises(ValueError, match="with its mass"):
        pack(ElasticERSFD(ring=ElasticRingParams(n_per=2, inertia=False), film="2pi"))


def test_the_pack_is_built_once() -> None:
    m = ElasticERSFD(film="2pi")
    a = m.packed()
    assert m.packed() is a and a.dtype == np.float64 and np.isfinite(a).all()


def test_the_one_pattern_solve_is_the_batched_one_bit_for_bit() -> None:
    from ersfd.ring_films import film_response_modes, film_response_one

    m = ElasticERSFD(film="2pi")
    rng = np.random.default_rng(0)
    for film in (m._films.inner, m._films.outer):
        h = film.c * (0.2 + rng.random(film.layout.interior.shape))
        hm = film.c * (0.2 + rng.random(film.layout.theta_mid.shape))
        g = rng.standard_normal(h.size)
        lam = film.lam * film.modes.eig
        want = film_response_modes(h, hm, g[None, :].copy(), film.c, film.inv_dth2, lam, film.modes.src)[0]
        got = film_response_one(h, hm, g, film.c, film.inv_dth2, lam, film.modes.src)
        np.testing.assert_array_equal(got, want)


def test_the_cavities_thinnest_points_are_the_methods() -> None:
    m = ElasticERSFD(film="2pi")
    c1 = m.params.c1
    x, y = 0.7 * c1, -0.2 * c1
    z = m.static_ring(x, y)
    rate, hmin = m.state_rate_hmin(x, y, 0.01, 0.0, z)
    rr = m.rate(x, y, 0.01, 0.0, z, linearise=False)
    np.testing.assert_allclose(hmin, np.concatenate(rr.cavity_h_min), rtol=1e-13)
    assert m.cheap_rate_bound(hmin) == pytest.approx(m.rate_bound(rr), rel=1e-12)
    np.testing.assert_allclose(rate, m.state_rate(x, y, 0.01, 0.0, z), rtol=0, atol=0)
