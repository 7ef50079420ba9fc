"""The elastic ring: the ring against curved-beam closed forms, the centre stiffness, the kinematic
limit, the film balance, continuity of the force in the journal motion, dissipation, convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ersfd import ERSFD, ERSFDParams
from ersfd.elastic_ring import ElasticERSFD, ElasticRingParams
from ersfd.ring_dynamics import drive
from ersfd.ring_structure import RingStructure, diametral_closed_form, fourier_basis

P = ERSFDParams()
C1 = P.c1
OMEGA = 5000 * 2 * math.pi / 60  # rad/s


@pytest.fixture(scope="module")
def model1():
    """The massless ring, n_per = 1 (the cheapest), for the properties of the film balance."""
    return ElasticERSFD(ring=ElasticRingParams(n_per=1, inertia=False))


@pytest.fixture(scope="module")
def massive1():
    """The ring with its mass (the default), n_per = 1."""
    return ElasticERSFD(ring=ElasticRingParams(n_per=1, inertia=True))


@pytest.fixture(params=["massless", "massive"])
def either(request, model1, massive1):
    return model1 if request.param == "massless" else massive1


# -- the ring alone ---------------------------------------------------------------------------
@pytest.mark.parametrize("n_per", [1, 2, 4])
def test_diametral_point_loads_match_the_curved_beam_closed_forms(n_per):
    ring = RingStructure.from_params(P, n_per=n_per)
    n = ring.n_nodes
    f = np.zeros(n)
    f[0] = f[n // 2] = -1.0  # two opposed inward unit forces at nodes 0 and 180 deg
    d = ring.static_solve(f)
    short, lengthen = diametral_closed_form(1.0, ring.R_m, ring.EI)
    # the closed forms are inextensional; the hoop strain adds ~(t/R)^2/12 ~ 3e-5
    assert -(d[0] + d[n // 2]) == pytest.approx(short, rel=1e-3)
    q = n // 4  # the node at 90 deg
    assert d[q] + d[q + n // 2] == pytest.approx(lengthen, rel=1e-3)
    # between the nodes the reduced ring is the exact ring (nodal loads: the shapes span the response)
    theta = np.linspace(0.0, 2 * math.pi, 97)
    exact = ring.point_load_deflection(ring.node_theta[[0, n // 2]], [-1.0, -1.0], theta)
    np.testing.assert_allclose(ring.deflection(theta, d), exact, rtol=0, atol=1e-6 * short)


def test_reduced_stiffness_symmetric_semidefinite_translation_free():
    ring = RingStructure.from_params(P, n_per=2)
    K = ring.stiffness
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    w = np.linalg.eigvalsh(K)
    assert abs(w[0]) < 1e-9 * w[-1] and abs(w[1]) < 1e-9 * w[-1] and w[2] > 1e-6 * w[-1]
    # the rigid translation x: w = cos(theta) at every node costs no energy
    tx = np.cos(ring.node_theta)
    assert np.linalg.norm(K @ tx) < 1e-9 * w[-1] * np.linalg.norm(tx)
    # shapes interpolate: unit node displacements are 1 at their node and 0 at the others
    np.testing.assert_allclose(ring.shapes(ring.node_theta), np.eye(ring.n_nodes), atol=1e-9)


def _exact_centre_stiffness(
    m: ElasticERSFD, x: float, inner_active: np.ndarray, outer_active: np.ndarray
) -> float:
    """Independent: the full Fourier ring (no reduction), the bosses of the given contact sets on
    springs k_c (the inner ones pushed by the journal at (x, 0)): a dense solve in the Fourier
    coefficients."""
    ring, kc = m.ring, m.ring_params.k_contact
    K = np.diag(ring._fourier_K)
    th_in = ring.node_theta[ring.inner_nodes][inner_active]
    B_in = fourier_basis(th_in, ring.n_fourier)
    B_out = fourier_basis(ring.node_theta[ring.outer_nodes][outer_active], ring.n_fourier)
    A = K + kc * (B_in.T @ B_in + B_out.T @ B_out)
    s = x * np.cos(th_in)
    a = np.linalg.solve(A, kc * B_in.T @ s)
    return float(kc * ((s - B_in @ a) @ np.cos(th_in)) / x)


def test_centre_stiffness_against_an_exact_ring_and_the_kinematic_value(model1):
    x = 1e-8
    d = model1.static_ring(x, 0.0)
    fin, fout = model1.contact_forces(x, 0.0, d)
    k = float(fin @ model1._boss_cos) / x
    assert k == pytest.approx(_exact_centre_stiffness(model1, x, fin > 0, fout > 0), rel=1e-6)
    # isotropic at the centre (8 bosses): between two bosses the same
    c, s = math.cos(math.pi / 8), math.sin(math.pi / 8)
    d2 = model1.static_ring(x * c, x * s)
    f2, _ = model1.contact_forces(x * c, x * s, d2)
    assert math.hypot(f2 @ model1._boss_cos, f2 @ model1._boss_sin) / x == pytest.approx(k, rel=1e-8)
    # the continuous ring is softer than the kinematic ring's 2 k_boss (its neighbours share the
    # bending, its arcs are free to slide tangentially there): 1.757e6 against 2.165e6 N/m
    kin = 2 * P.ring_stiffness
    assert kin == pytest.approx(2.165e6, rel=1e-3)
    assert 0.75 * kin < k < 0.85 * kin


def test_stiff_contacts_converge_to_the_rigid_contact_ring():
    ks = []
    for kc in (1e8, 1e10, 1e12):
        m = ElasticERSFD(ring=ElasticRingParams(k_contact=kc, n_per=1))
        x = 1e-8
        fin, _ = m.contact_forces(x, 0.0, m.static_ring(x, 0.0))
        ks.append(float(fin @ m._boss_cos) / x)
    assert ks[0] < ks[1] < ks[2]
    # contacts in series with the ring: the gap closes as 1 / k_c
    assert (ks[2] - ks[1]) < 0.02 * (ks[2] - ks[0])


def test_kinematic_limit_stiff_contacts_pushed_bosses_follow_the_journal():
    """The kinematic ring is the limit of rigid contacts: a pushed inner boss moves with the journal
    (delta_k = x cos theta_k + y sin theta_k), an outer boss in contact stays put."""
    m = ElasticERSFD(ring=ElasticRingParams(k_contact=1e12, n_per=1))
    x, y = 0.3 * C1 * math.cos(0.4), 0.3 * C1 * math.sin(0.4)
    d = m.static_ring(x, y)
    fin, _ = m.contact_forces(x, y, d)
    delta = x * m._boss_cos + y * m._boss_sin
    pushed = fin > 0
    assert pushed.sum() >= 2
    np.testing.assert_allclose(d[m.ring.inner_nodes][pushed], delta[pushed], rtol=0, atol=1e-4 * abs(x))
    # the outer bosses in contact stay put; the others lift off the housing (inward): the unilateral
    # housing contact lets the ring's far side follow the journal, which the kinematic ring forbids
    fin, fout = m.contact_forces(x, y, d)
    d_out = d[m.ring.outer_nodes]
    np.testing.assert_allclose(d_out[fout > 0], 0.0, atol=1e-4 * abs(x))
    assert (fout > 0).sum() >= 2 and np.all(d_out[fout == 0] < 0)


# -- the film balance -------------------------------------------------------------------------
def test_film_is_2pi_only_and_inputs_checked():
    with pytest.raises(ValueError, match="'2pi' only"):
        ElasticERSFD(film="pi")
    with pytest.raises(ValueError, match="'2pi' only"):
        ElasticERSFD(film="reynolds")
    for bad in ({"k_contact": 0.0}, {"k_contact": float("nan")}, {"interference": -1e-6}, {"n_per": 9}):
        with pytest.raises(ValueError):
            ElasticRingParams(**bad)
    m = ElasticERSFD(ring=ElasticRingParams(n_per=1))
    with pytest.raises(ValueError, match="shape"):
        m.rate(0.0, 0.0, 0.0, 0.0, np.zeros(3))


def test_rate_is_affine_in_the_journal_velocity(model1):
    """For a given geometry the full film is linear in the surface velocities: the ring's rate and the
    forces are affine in (vx, vy)."""
    x, y = 0.35 * C1, -0.1 * C1
    d = model1.static_ring(x, y) + 1e-7 * np.sin(3 * model1.ring.node_theta)
    r0, ra, rb, rab = (model1.rate(x, y, vx, vy, d) for vx, vy in [(0, 0), (0.2, 0), (0, -0.1), (0.2, -0.1)])
    np.testing.assert_allclose(
        rab.state_rate,
        ra.state_rate + rb.state_rate - r0.state_rate,
        rtol=0,
        atol=1e-9 * np.abs(rab.state_rate).max(),
    )
    f = lambda r: np.array([r.result.Fx, r.result.Fy])  # noqa: E731
    np.testing.assert_allclose(f(rab), f(ra) + f(rb) - f(r0), rtol=0, atol=1e-9 * np.abs(f(rab)).max())


def test_films_damp_the_ring(model1):
    """D = dQ_film/dddot is symmetric negative definite: every ring motion is resisted by both films."""
    r = model1.rate(0.2 * C1, 0.1 * C1, 0.05, 0.0, model1.static_ring(0.2 * C1, 0.1 * C1))
    D = r.D
    np.testing.assert_allclose(D, D.T, rtol=0, atol=1e-8 * np.abs(D).max())
    assert np.linalg.eigvalsh(D)[-1] < 0


def test_rotation_by_a_boss_pitch_permutes_the_ring(model1):
    """Symmetry: the state rotated by the boss pitch gives the ring rate permuted and the force rotated."""
    g = 2 * math.pi / P.n_boss
    x, y, vx, vy = 0.3 * C1, 0.12 * C1, -0.1, 0.25
    d = model1.static_ring(x, y)
    r = model1.rate(x, y, vx, vy, d)
    c, s = math.cos(g), math.sin(g)
    shift = model1.n_state // P.n_boss
    rr = model1.rate(c * x - s * y, s * x + c * y, c * vx - s * vy, s * vx + c * vy, np.roll(d, shift))
    np.testing.assert_allclose(
        rr.state_rate, np.roll(r.state_rate, shift), rtol=0, atol=1e-8 * np.abs(r.state_rate).max()
    )
    F = np.array([r.result.Fx, r.result.Fy])
    np.testing.assert_allclose(
        [rr.result.Fx, rr.result.Fy], [c * F[0] - s * F[1], s * F[0] + c * F[1]], atol=1e-8 * np.abs(F).max()
    )


# -- along orbits -----------------------------------------------------------------------------
def _line_orbit(amp):
    def orbit(t):
        return amp * math.sin(OMEGA * t), 0.0, amp * OMEGA * math.cos(OMEGA * t), 0.0

    return orbit


def _largest_step(F):
    return float(np.max(np.hypot(np.diff(F[:, 0]), np.diff(F[:, 1]))))


def test_force_is_continuous_through_the_centre(either):
    """A line orbit through the centre, where every boss switches, sampled at h and h/2 across the
    crossing: the elastic ring's largest force change halves with the step (no jump: the force is
    Lipschitz in time, on the contacts' time scale ``D / k_contact`` of a few us, resolved here with
    0.75 and 0.375 us); the kinematic ring's does not halve (a jump)."""
    orbit = _line_orbit(0.5 * C1)
    period = 2 * math.pi / OMEGA
    w = period / 800
    # from the turning point, where the static ring is the ring's state (no start-up transient)
    lead = np.linspace(-period / 4, -w, 12)[:-1]
    steps, kin = {}, {}
    k_model = ERSFD(film="2pi")
    for n in (40, 80):
        t = np.r_[lead, np.linspace(-w, w, n + 1)]
        out = drive(either, orbit, t)
        steps[n] = _largest_step(np.c_[out["Fx"], out["Fy"]][lead.size :])
        Fk = np.array([[(r := k_model.evaluate(*orbit(tk))).Fx, r.Fy] for tk in t[lead.size :]])
        kin[n] = _largest_step(Fk)
    assert steps[80] < 0.6 * steps[40]
    assert kin[80] > 0.9 * kin[40]  # the kinematic ring jumps at the centre, whatever the step
    assert kin[80] > 5 * steps[80]


@pytest.mark.slow
def test_work_per_cycle_is_positive_on_a_closed_orbit(either):
    """The damper dissipates: over a settled turn of a circular orbit the journal does positive work."""
    eps = 0.4
    orbit = lambda t: (  # noqa: E731
        eps * C1 * math.cos(OMEGA * t),
        eps * C1 * math.sin(OMEGA * t),
        -eps * C1 * OMEGA * math.sin(OMEGA * t),
        eps * C1 * OMEGA * math.cos(OMEGA * t),
    )
    period = 2 * math.pi / OMEGA
    n = 96
    t = np.linspace(0.0, 2 * period, 2 * n + 1)
    out = drive(either, orbit, t)
    # settled: the second turn repeats the first's end state
    d = out["d"]
    assert np.max(np.abs(d[-1] - d[n])) < 1e-3 * np.max(np.abs(d))
    pw = out["power"][n:]
    work = float(np.sum(0.5 * (pw[1:] + pw[:-1])) * (period / n))
    assert work > 0
    assert np.min(pw) > -1e-9 * np.max(np.abs(pw))  # on a centred circle it never gives energy back


@pytest.mark.slow
def test_convergence_in_the_ring_discretisation():
    """The Ritz projection of the films onto the ring's shapes converges with n_per (the differences of
    successive refinements fall by > 5 between n_per = 2, 4, 8)."""
    st = (0.4 * C1 * math.cos(0.2), 0.4 * C1 * math.sin(0.2), -0.3, 0.2)
    F = {}
    for n_per in (2, 4, 8):
        m = ElasticERSFD(ring=ElasticRingParams(n_per=n_per, inertia=False))
        r = m.rate(*st, m.static_ring(*st[:2])).result
        F[n_per] = np.array([r.Fx, r.Fy])
    d24 = np.linalg.norm(F[2] - F[4])
    d48 = np.linalg.norm(F[4] - F[8])
    assert d48 < d24 / 5
    assert d48 < 0.02 * np.linalg.norm(F[8])


# -- the ring with its mass (second order) ----------------------------------------------------


def test_mass_matrix_gives_the_ring_mass_for_a_translation():
    ring = RingStructure.from_params(P, n_per=2)
    rho_a = 7850.0 * P.L * P.t
    M = ring.mass(rho_a)
    np.testing.assert_allclose(M, M.T, atol=1e-15 * np.abs(M).max())
    assert np.linalg.eigvalsh(M)[0] > 0
    tx = np.cos(ring.node_theta)  # w = cos theta at the nodes: the rigid translation, exactly
    assert tx @ M @ tx == pytest.approx(2 * math.pi * ring.R_m * rho_a, rel=1e-9)


def test_massive_ring_state_and_its_rate(massive1):
    n = massive1.n_nodes
    assert massive1.n_state == 2 * n
    x, y = 0.3 * C1, 0.1 * C1
    z = massive1.static_ring(x, y)
    assert z.shape == (2 * n,) and np.all(z[n:] == 0)
    w = 1e-3 * np.sin(2 * massive1.ring.node_theta)
    r = massive1.rate(x, y, 0.1, -0.2, np.r_[z[:n], w])
    np.testing.assert_allclose(r.state_rate[:n], w)  # d' = w
    np.testing.assert_allclose(r.velocity, w)
    # the acceleration is affine in the journal velocity and in the ring velocity
    a = [
        massive1.rate(x, y, vx, 0.0, np.r_[z[:n], s * w]).state_rate[n:]
        for vx, s in ((0, 0), (0.1, 0), (0, 1), (0.1, 1))
    ]
    np.testing.assert_allclose(a[3], a[1] + a[2] - a[0], rtol=0, atol=1e-9 * np.abs(a[3]).max())
    # the films' damping acts through the mass: d(acc)/dw = M^-1 D
    np.testing.assert_allclose(r.jacobian[n:, n:], massive1.M_inv @ r.D, rtol=1e-12)


def test_massive_ring_matches_the_massless_at_the_orbit_frequency(model1, massive1):
    """At 83 Hz the ring's inertia (0.05 kg) is small against the films and contacts: the two models
    give the same forces on a circular orbit (median difference < 0.2 %, the power they absorb within
    1 %); they differ only just after a boss engages, where the massless ring relaxes at once and the
    massive one rings down."""
    eps = 0.4
    orbit = lambda t: (  # noqa: E731
        eps * C1 * math.cos(OMEGA * t),
        eps * C1 * math.sin(OMEGA * t),
        -eps * C1 * OMEGA * math.sin(OMEGA * t),
        eps * C1 * OMEGA * math.cos(OMEGA * t),
    )
    t = np.linspace(0.0, math.pi / OMEGA, 97)
    a, b = drive(model1, orbit, t), drive(massive1, orbit, t)
    Fa, Fb = np.c_[a["Fx"], a["Fy"]][48:], np.c_[b["Fx"], b["Fy"]][48:]
    dF = np.hypot(*(Fa - Fb).T)
    assert np.median(dF) < 2e-3 * np.max(np.hypot(*Fa.T))
    pa, pb = np.sum(a["power"][48:]), np.sum(b["power"][48:])
    assert pb > 0 and abs(pb - pa) < 1e-2 * pa  # both dissipate, alike
