"""Elastic ring: the source's circular-arc formula, its end conditions, derivative and stiffness."""

import math

import numpy as np
import pytest
from ersfd import ERSFDParams
from ersfd.geometry import ERSFDGeometry, boss_kinematics
from ersfd.ring import arc_b, ring_deflection, ring_deflection_and_rate, ring_deflection_ddelta

R = 0.0512
GAMMAS = [math.pi / 8, math.pi / 4]


def source_formula(alpha, delta, R, gamma):
    b = (2 * R * delta + delta**2) / (2 * (R + delta - R * math.cos(gamma)))
    return b * np.cos(alpha) + np.sqrt((R + delta - b) ** 2 - (b * np.sin(alpha)) ** 2) - R


@pytest.mark.parametrize("gamma", GAMMAS)
@pytest.mark.parametrize("delta", [1e-7, 5e-5, 2e-4])
def test_end_conditions_and_source_form(gamma, delta):
    assert ring_deflection(0.0, delta, R, gamma) == pytest.approx(delta, rel=1e-13)
    assert ring_deflection(gamma, delta, R, gamma) == 0.0
    assert ring_deflection(-gamma, delta, R, gamma) == 0.0
    a = np.linspace(-gamma, gamma, 41)
    r = ring_deflection(a, delta, R, gamma)
    # identical to the source's expression (which loses digits to cancellation at small delta)
    np.testing.assert_allclose(r, source_formula(a, delta, R, gamma), rtol=0, atol=1e-16 + 1e-9 * delta)
    assert np.all(r >= 0) and np.all(r <= delta * (1 + 1e-12))
    np.testing.assert_allclose(r, r[::-1], rtol=1e-13)  # even in alpha


@pytest.mark.parametrize("gamma", GAMMAS)
def test_deformed_shape_is_circular_arc(gamma):
    delta = 1.5e-4
    b, _ = arc_b(delta, R, gamma)
    a = np.linspace(-gamma, gamma, 17)
    rad = R + ring_deflection(a, delta, R, gamma)
    px, py = rad * np.cos(a) - b, rad * np.sin(a)
    np.testing.assert_allclose(np.hypot(px, py), R + delta - b, rtol=1e-14)


@pytest.mark.parametrize("gamma", GAMMAS)
@pytest.mark.parametrize("delta", [0.0, 3e-5, 1.9e-4])
def test_derivative_against_central_difference(gamma, delta):
    a = np.linspace(-gamma, gamma, 13)
    d = ring_deflection_ddelta(a, delta, R, gamma)
    if delta == 0.0:  # small-deflection limit
        np.testing.assert_allclose(d, (np.cos(a) - math.cos(gamma)) / (1 - math.cos(gamma)), atol=1e-14)
        return
    hstep = 1e-4 * delta
    up, down = ring_deflection(a, delta + hstep, R, gamma), ring_deflection(a, delta - hstep, R, gamma)
    fd = (up - down) / (2 * hstep)
    np.testing.assert_allclose(d, fd, rtol=1e-7, atol=1e-10)
    r2, dr2 = ring_deflection_and_rate(a, delta, 0.7, R, gamma)
    np.testing.assert_allclose(r2, ring_deflection(a, delta, R, gamma), rtol=1e-13, atol=1e-20)
    np.testing.assert_allclose(dr2, 0.7 * d, rtol=1e-12, atol=1e-15)


def test_ring_velocity_is_time_derivative_of_film():
    """Chain-rule ring velocity = d/dt of the film thickness along a smooth journal path."""
    geo = ERSFDGeometry(ERSFDParams(), 16)

    def films(t):
        x, y = 1e-4 * math.cos(0.3 + t), 0.6e-4 + 2e-5 * t
        vx, vy = -1e-4 * math.sin(0.3 + t), 2e-5
        f = geo.films(x, y, vx, vy)
        return f.h1, f.g1, f.h2, f.g2

    dt = 1e-6
    h1p, _, h2p, _ = films(dt)
    h1m, _, h2m, _ = films(-dt)
    _, g1, _, g2 = films(0.0)
    np.testing.assert_allclose(g1, (h1p - h1m) / (2 * dt), atol=1e-12)
    np.testing.assert_allclose(g2, (h2p - h2m) / (2 * dt), atol=1e-12)


def test_boss_film_gap_held_by_contact():
    """A boss in contact keeps its inner gap at c1; ring deflection at the boss equals delta."""
    p = ERSFDParams(boss_width=0.0)
    geo = ERSFDGeometry(p, 16)
    x, y = 1.2e-4, 0.4e-4
    d, _ = boss_kinematics(p, x, y, 0.0, 0.0)
    h1 = geo.films(x, y, 0.0, 0.0).h1
    contact = d[geo.inner.boss_node[:, 0]] > 0
    assert contact.sum() >= 3
    np.testing.assert_allclose(h1[contact, 0], p.c1, rtol=1e-12)


def test_ring_stiffness_formula():
    p = ERSFDParams()
    g = p.gamma
    i_g = g / 2 - math.sin(2 * g) / 4 - (1 - math.cos(g)) ** 2 / g
    assert i_g > 0
    assert p.ring_stiffness == pytest.approx(2 * p.E * (p.L * p.t**3 / 12) / (p.R**3 * i_g))
    # a stiffer (thicker) ring and a shorter span are stiffer
    assert ERSFDParams(t=2e-3).ring_stiffness > p.ring_stiffness
    assert p.ring_stiffness > ERSFDParams(n_boss=4).ring_stiffness
