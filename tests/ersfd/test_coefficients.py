"""Linearised damper coefficients (``ersfd.coefficients``) against closed forms, symmetry, parts and
the time-domain response of small orbits through the full model.

Closed forms (short bearing, derivation in docs/damper_coefficients.md), ``A = mu R L^3 / c^3``, journal
at rest at ``e = eps c`` along x:

* full (2pi) film: ``C_xx = A pi (1 + 2 eps^2) / (1 - eps^2)^(5/2)``, ``C_yy = A pi / (1 - eps^2)^(3/2)``,
  ``C_xy = C_yx = 0``, ``K = 0``; the pi film's central-difference value is exactly half of it;
* centred circular orbit of radius ``eps c`` at ``omega`` (forward and backward orbits): 2pi
  ``K = 0``, ``C = A pi / (1 - eps^2)^(3/2)``; pi ``K = 2 A omega eps / (1 - eps^2)^2``,
  ``C = A pi / (2 (1 - eps^2)^(3/2))``.
* the ring of ``n_boss`` (even, >= 4) bosses: ``K_ring = (n_boss / 4) k_boss I`` (isotropic, exact).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ersfd import ERSFD, FLSFD, ContactError, ERSFDParams, FLSFDParams, Grid
from ersfd.coefficients import DamperCoefficients, linearise, orbit_coefficients

P = FLSFDParams()
A = P.mu * P.Rj * P.L**3 / P.c**3


def rot(beta: float) -> np.ndarray:
    c, s = math.cos(beta), math.sin(beta)
    return np.array([[c, -s], [s, c]])


def short_static_2pi(eps: float) -> np.ndarray:
    return A * np.diag([math.pi * (1 + 2 * eps**2) / (1 - eps**2) ** 2.5, math.pi / (1 - eps**2) ** 1.5])


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# -- FLSFD against the short-bearing closed forms ------------------------------------------------
@pytest.mark.parametrize("film", ["2pi", "pi"])
@pytest.mark.parametrize("eps", [0.0, 0.3, 0.6, 0.9])
def test_short_bearing_static_eccentric(film, eps):
    beta = 0.4
    m = FLSFD(P, Grid(256, 32), film=film, approximation="short")
    co = linearise(m, eps * P.c * math.cos(beta), eps * P.c * math.sin(beta))
    exact = rot(beta) @ short_static_2pi(eps) @ rot(beta).T * (0.5 if film == "pi" else 1.0)
    # the z trapezoid of the parabolic profile: (1 - 1/n_z^2) exactly; theta quadrature much better
    assert rel(co.damping, exact * (1 - 1 / 32**2)) < 2e-4
    assert np.all(co.stiffness == 0.0)
    assert np.all(co.static_force == 0.0)
    assert set(co.parts) == {"film", "total"}


@pytest.mark.parametrize("film", ["2pi", "pi"])
def test_short_bearing_converges_at_second_order(film):
    eps = 0.6
    errs = []
    for n in (8, 16, 32):
        m = FLSFD(P, Grid(8 * n, n), film=film, approximation="short")
        errs.append(
            rel(linearise(m, eps * P.c, 0.0).damping, short_static_2pi(eps) * (0.5 if film == "pi" else 1))
        )
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 1.9) & (orders < 2.1)), (errs, orders)


@pytest.mark.parametrize("film", ["2pi", "pi"])
@pytest.mark.parametrize("eps", [0.2, 0.5, 0.8])
def test_short_bearing_centred_circular_orbit(film, eps):
    omega = 2 * math.pi * 50.0
    m = FLSFD(P, Grid(256, 32), film=film, approximation="short")
    co = orbit_coefficients(m, 0.0, 0.0, 50.0, eps * P.c, orbit="circular", n_samples=64)
    z = 1 - 1 / 32**2
    if film == "2pi":
        K, C = 0.0, A * math.pi / (1 - eps**2) ** 1.5
    else:
        K, C = 2 * A * omega * eps / (1 - eps**2) ** 2, A * math.pi / (2 * (1 - eps**2) ** 1.5)
    assert rel(co.damping, z * C * np.eye(2)) < 2e-3
    k_scale = max(K, 1e-3 * C * omega)
    assert np.max(np.abs(co.stiffness - z * K * np.eye(2))) < 2e-3 * k_scale


def test_finite_flsfd_tends_to_short_bearing_like_LD_squared():
    gaps = []
    for L in (0.010, 0.005):
        p = P.replace(L=L)
        a = p.mu * p.Rj * p.L**3 / p.c**3
        co = linearise(FLSFD(p, Grid(256, 32), film="2pi"), 0.5 * p.c, 0.0)
        exact = a / A * short_static_2pi(0.5) * (1 - 1 / 32**2)
        gaps.append(rel(co.damping, exact))
    assert gaps[1] < 0.012
    assert 3.5 < gaps[0] / gaps[1] < 4.5, gaps


# -- symmetry and the pi / 2pi relation ---------------------------------------------------------
@pytest.mark.parametrize("model", ["ersfd", "flsfd"])
@pytest.mark.parametrize("film", ["2pi", "pi", "reynolds"])
def test_centred_damper_is_isotropic(model, film):
    m = ERSFD(film=film) if model == "ersfd" else FLSFD(film=film)
    co = linearise(m)
    for M in (co.stiffness, co.damping):
        assert abs(M[0, 0] - M[1, 1]) <= 1e-6 * abs(M[0, 0]) + 1e-9
        assert abs(M[0, 1]) <= 1e-9 * abs(M[0, 0]) + 1e-9 and abs(M[1, 0]) <= 1e-9 * abs(M[0, 0]) + 1e-9
    assert co.damping[0, 0] > 0


@pytest.mark.parametrize("beta", [0.0, 0.3])
def test_pi_film_is_half_the_full_film(beta):
    c = ERSFDParams().c1
    q = (0.6 * c * math.cos(beta), 0.6 * c * math.sin(beta))
    full = linearise(ERSFD(film="2pi"), *q)
    half = linearise(ERSFD(film="pi"), *q)
    for name in ("inner_film", "outer_film", "total"):
        np.testing.assert_allclose(half.parts[name][1], 0.5 * full.parts[name][1], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("beta", [0.0, 0.3, 1.0])
def test_full_film_damping_of_the_plain_sfd_is_symmetric_positive_definite(beta):
    q = (0.7 * P.c * math.cos(beta), 0.7 * P.c * math.sin(beta))
    C = linearise(FLSFD(P, film="2pi"), *q).damping
    assert abs(C[0, 1] - C[1, 0]) < 1e-9 * C[0, 0]
    assert np.all(np.linalg.eigvalsh(C) > 0)


def test_ersfd_full_film_damping_symmetric_on_mirror_lines_only():
    """On a boss axis (mirror line) C is symmetric; elsewhere the ERSFD's total force is not reciprocal
    (the massless ring passes the whole outer-film force to the journal and the ring shape is set by the
    contact kinematics, not by virtual work): C_xy != C_yx by a fraction of a percent of C_xx."""
    p = ERSFDParams()
    m = ERSFD(p, film="2pi")
    for beta in (0.0, p.gamma):
        C = linearise(m, 0.6 * p.c1 * math.cos(beta), 0.6 * p.c1 * math.sin(beta)).damping
        assert abs(C[0, 1] - C[1, 0]) < 1e-6 * C[0, 0]
    C = linearise(m, 0.6 * p.c1 * math.cos(0.3), 0.6 * p.c1 * math.sin(0.3)).damping
    assert 1e-4 * C[0, 0] < abs(C[0, 1] - C[1, 0]) < 1e-2 * C[0, 0]
    assert np.all(np.linalg.eigvalsh(0.5 * (C + C.T)) > 0)


# -- ERSFD parts ---------------------------------------------------------------------------------
@pytest.mark.parametrize("journal_force", ["inner", "total"])
def test_ersfd_total_is_the_sum_of_the_parts(journal_force):
    c = ERSFDParams().c1
    co = linearise(ERSFD(film="pi", journal_force=journal_force), 0.4 * c, 0.1 * c)
    assert set(co.parts) == {"inner_film", "outer_film", "ring", "total"}
    for i in (0, 1):
        s = sum(co.parts[n][i] for n in ("inner_film", "outer_film", "ring"))
        np.testing.assert_allclose(s, co.parts["total"][i], rtol=1e-9, atol=1e-6)
    np.testing.assert_array_equal(co.stiffness, co.parts["total"][0])
    np.testing.assert_array_equal(co.damping, co.parts["total"][1])
    # films carry no force at rest; the ring carries no velocity-dependent force
    assert np.all(co.parts["inner_film"][0] == 0) and np.all(co.parts["outer_film"][0] == 0)
    assert np.all(co.parts["ring"][1] == 0)


def test_journal_force_setting_does_not_change_the_coefficients():
    c = ERSFDParams().c1
    a = linearise(ERSFD(film="pi", journal_force="inner"), 0.4 * c, 0.1 * c)
    b = linearise(ERSFD(film="pi", journal_force="total"), 0.4 * c, 0.1 * c)
    for name in a.parts:
        for i in (0, 1):
            np.testing.assert_allclose(a.parts[name][i], b.parts[name][i], rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("n_boss", [4, 6, 8])
@pytest.mark.parametrize("eps", [0.0, 0.5])
def test_ring_stiffness_is_the_curved_beam_closed_form(n_boss, eps):
    p = ERSFDParams(n_boss=n_boss)
    co = linearise(ERSFD(p, film="2pi"), eps * p.c1 * math.cos(0.2), eps * p.c1 * math.sin(0.2))
    K = co.parts["ring"][0]
    np.testing.assert_allclose(K, n_boss / 4 * p.ring_stiffness * np.eye(2), rtol=1e-9, atol=1e-6 * K[0, 0])
    # the static ring force: -k sum_k max(0, q . n_k) n_k, here -(n_boss / 4) k q
    np.testing.assert_allclose(co.static_force, -n_boss / 4 * p.ring_stiffness * np.array([co.x0, co.y0]))


def test_default_ring_stiffness_value():
    co = linearise(ERSFD())
    assert 2.1e6 < co.stiffness[0, 0] < 2.2e6  # 2 k_boss = 2.165e6 N/m (t = 1 mm, 8 bosses)


# -- against the time-domain response of small orbits ---------------------------------------------
def fitted_line_orbit(m, q0, j, a, f, n=200):
    """K and C column j fitted by least squares to the force along x = q0 + a cos(wt) e_j."""
    w = 2 * math.pi * f
    t = np.linspace(0.0, 1.0 / f, n, endpoint=False) + 0.123 / (f * n)
    X = np.zeros((n, 4))
    X[:, 0], X[:, 1] = q0
    X[:, j] += a * np.cos(w * t)
    X[:, 2 + j] = -a * w * np.sin(w * t)
    r = m.evaluate_many(X)
    F = np.column_stack([r.Fx + r.Fx_outer + r.Fx_ring, r.Fy + r.Fy_outer + r.Fy_ring])
    cols = [np.ones(n)] + [g(k * w * t) for k in range(1, 8) for g in (np.cos, np.sin)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), F, rcond=None)
    return -coef[1] / a, coef[2] / (a * w)


@pytest.mark.parametrize("film", ["2pi", "pi"])
def test_linearised_coefficients_are_the_small_orbit_limit(film):
    m = ERSFD(film=film)
    c = m.params.c1
    q0 = np.array([0.5 * c * math.cos(0.2), 0.5 * c * math.sin(0.2)])  # no boss at zero projection
    co = linearise(m, *q0)
    errs = []
    for a in (0.02 * c, 0.01 * c, 0.005 * c):
        K = np.zeros((2, 2))
        C = np.zeros((2, 2))
        for j in (0, 1):
            K[:, j], C[:, j] = fitted_line_orbit(m, q0, j, a, 50.0)
        errs.append((rel(K, co.stiffness), rel(C, co.damping)))
        oc = orbit_coefficients(m, *q0, 50.0, a)
        assert rel(oc.stiffness, K) < 2e-3 and rel(oc.damping, C) < 2e-3
    errs = np.array(errs)
    assert errs[-1, 1] < 2e-3 and errs[-1, 0] < 2e-3, errs
    assert np.all(errs[1:] <= errs[:-1] * 0.75 + 1e-9), errs  # falls as a -> 0


def test_centred_ersfd_line_orbit_limit_and_ring_at_rest_value():
    """About the centre the ring segments switch as the journal crosses it: the coefficient is the
    line-orbit limit (half the bosses pushed), not the value at exactly q = 0 (ring at rest)."""
    m = ERSFD(film="2pi")
    c = m.params.c1
    co = linearise(m)
    C_orbit = fitted_line_orbit(m, np.zeros(2), 0, 1e-3 * c, 50.0)[1]
    assert abs(C_orbit[0] - co.damping[0, 0]) < 1e-3 * co.damping[0, 0]
    C_rest = -(np.array(m.forces(0, 0, 1e-3, 0)) - np.array(m.forces(0, 0, -1e-3, 0))) / 2e-3
    assert C_rest[0] < 0.9 * co.damping[0, 0]  # ring at rest: no outer film, full inner squeeze


# -- the record, steps and refusals -----------------------------------------------------------------
def test_convergence_and_step():
    m = ERSFD()
    co = linearise(m, 0.3 * m.params.c1, 0.0)
    assert co.step == pytest.approx(1e-5 * m.params.c1)
    assert co.convergence < 1e-4
    fine = linearise(m, 0.3 * m.params.c1, 0.0, step=1e-7 * m.params.c1)
    assert rel(fine.damping, co.damping) < 1e-6


def test_to_json_shape():
    co = linearise(ERSFD(), 1e-5, 0.0)
    d = co.to_json()
    assert isinstance(co, DamperCoefficients)
    assert set(d) >= {"x0", "y0", "static_force", "stiffness", "damping", "parts", "step", "convergence"}
    assert np.array(d["stiffness"]).shape == (2, 2) and np.array(d["damping"]).shape == (2, 2)
    assert set(d["parts"]) == {"inner_film", "outer_film", "ring", "total"}
    assert set(d["parts"]["ring"]) == {"stiffness", "damping"}
    assert d["stiffness"] == d["parts"]["total"]["stiffness"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"x0": math.nan}, "x must be finite"),
        ({"y0": math.inf}, "y must be finite"),
        ({"step": 0.0}, "step must be a finite number > 0"),
        ({"step": -1e-9}, "step must be a finite number > 0"),
        ({"velocity_step": math.nan}, "velocity_step must be a finite number > 0"),
    ],
)
def test_linearise_refusals(kwargs, match):
    with pytest.raises(ValueError, match=match):
        linearise(ERSFD(), **kwargs)


def test_contact_is_refused_with_the_step_named():
    m = ERSFD()
    c = m.params.c1
    with pytest.raises(ContactError, match="static position"):
        linearise(m, 0.995 * c, 0.0)
    with pytest.raises(ContactError, match="linearisation step"):
        linearise(m, 0.98 * c, 0.0, step=0.02 * c)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"frequency_hz": 0.0}, "frequency_hz"),
        ({"amplitude": -1.0}, "amplitude"),
        ({"orbit": "ellipse"}, "orbit must be one of"),
        ({"n_samples": 7}, "n_samples"),
    ],
)
def test_orbit_refusals(kwargs, match):
    args = {"frequency_hz": 50.0, "amplitude": 1e-6} | kwargs
    with pytest.raises(ValueError, match=match):
        orbit_coefficients(ERSFD(), 0.0, 0.0, **args)


def test_surrogate_gives_the_full_models_coefficients():
    from ersfd import surrogate

    s = surrogate.shipped(2.0e-4, film="pi")
    m = ERSFD(s.params, film="pi")
    for q in ((0.0, 0.0), (0.25 * s.params.c1, 0.0), (0.3 * s.params.c1, 0.2 * s.params.c1)):
        a, b = linearise(s, *q), linearise(m, *q)
        assert set(a.parts) == set(b.parts)
        assert rel(a.damping, b.damping) < 1e-3 and rel(a.stiffness, b.stiffness) < 1e-9
