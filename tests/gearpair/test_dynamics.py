"""Equations of motion, Jacobian, RK4 order, co-simulation step, energy, statics, normalised form."""

import math

import numpy as np
import pytest
from gearpair import (
    GearPair,
    GearParams,
    from_normalised,
    integrate,
    jac,
    normalised_parameters,
    rhs,
    rhs_normalised,
    rk4_step,
    simulate,
    step_interpolated,
    to_normalised,
)
from gearpair.linear import matrices


def _perturbed(pair, seed=0, scale=1e-6):
    """Static equilibrium plus a random perturbation (still in drive contact)."""
    rng = np.random.default_rng(seed)
    y = pair.static_equilibrium().copy()
    y[:8] += rng.normal(size=8) * scale * np.array([1, 1, 1, 1 / 0.04, 1, 1, 1, 1 / 0.045])
    y[8:] += rng.normal(size=8) * scale * 1e3 * np.array([1, 1, 1, 1 / 0.04, 1, 1, 1, 1 / 0.045])
    return y


def test_jacobian_matches_finite_differences_in_contact_and_in_backlash():
    pair = GearPair(GearParams(speed_rpm=4000.0))
    p = pair.packed
    F = np.zeros(4)
    y_contact = _perturbed(pair)
    y_free = np.zeros(16)  # lambda_n = -e_n(t), inside the backlash
    for y, t in ((y_contact, 1.3e-4), (y_free, 2.1e-4)):
        J = jac(t, y, p)
        scale = np.where(np.arange(16) % 8 == 3, 1e-6 / 0.04, 1e-6)
        scale[8:] *= 1e3
        Jfd = np.empty((16, 16))
        for j in range(16):
            h = 1e-4 * scale[j]
            dp, dm = y.copy(), y.copy()
            dp[j] += h
            dm[j] -= h
            Jfd[:, j] = (rhs(t, dp, F, p) - rhs(t, dm, F, p)) / (2 * h)
        np.testing.assert_allclose(J, Jfd, rtol=1e-6, atol=1e-6 * np.abs(Jfd).max())
    # The backlash zone really removes the mesh stiffness coupling.
    assert jac(2.1e-4, y_free, p)[8 + 3, 7] == 0.0
    assert jac(1.3e-4, y_contact, p)[8 + 3, 7] != 0.0


def test_jvp_equals_the_jacobian_times_a_vector_plus_the_force_increment():
    """``jvp_forced`` (the tangent kernel of the compiled Lyapunov loop) is ``jac @ v + M^-1 dF``, in
    contact and inside the backlash."""
    from gearpair.dynamics import forcing, jvp_forced
    from gearpair.layout import P_MINV

    pair = GearPair(GearParams(speed_rpm=4000.0))
    p = pair.packed
    rng = np.random.default_rng(3)
    dF = np.array([1.5, -2.0, 0.7, 3.1])
    for y, t in ((_perturbed(pair), 1.3e-4), (np.zeros(16), 2.1e-4)):
        v = rng.normal(size=16)
        kh, en, _, _, _, _, _ = forcing(t, p)
        out = np.empty(16)
        jvp_forced(y, v, dF[0], dF[1], dF[2], dF[3], p, kh, en, out)
        ref = jac(t, y, p) @ v
        ref[[8, 9, 12, 13]] += dF * p[P_MINV + np.array([0, 1, 4, 5])]
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


@pytest.mark.slow
def test_rk4_is_fourth_order():
    pair = GearPair(GearParams(speed_rpm=3000.0))
    p = pair.packed
    y0 = pair.static_equilibrium()
    T = 2 * pair.mesh_period
    F = np.zeros(4)

    def final(n_per_period):
        n = 2 * n_per_period
        return simulate(0.0, y0, T / n, n, F, p, n)[1][-1]

    ref = final(4096)
    errs = [np.linalg.norm(final(n) - ref) for n in (96, 192, 384)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(3.7 < o < 4.4 for o in orders), orders


@pytest.mark.slow
def test_rk4_step_and_simulate_agree_with_python_integrate():
    pair = GearPair()
    p = pair.packed
    y0 = _perturbed(pair, seed=3)
    dt = pair.mesh_period / 128
    F = np.array([12.0, -30.0, 5.0, 7.0])
    t, Y = integrate(pair, 0.0, y0, dt, 20, lambda t, y: F)
    ts, Ys = simulate(0.0, y0, dt, 20, F, p, 1)
    np.testing.assert_allclose(Ys, Y, rtol=1e-13, atol=1e-20)
    np.testing.assert_allclose(ts, t)
    y = y0.copy()
    for k in range(20):
        y = rk4_step(k * dt, y, dt, F, p)
    np.testing.assert_allclose(y, Y[-1], rtol=1e-13, atol=1e-20)


def test_step_interpolated_evaluates_the_linear_force_at_every_stage():
    pair = GearPair()
    p = pair.packed
    y0 = _perturbed(pair, seed=5)
    t0, dt, n_sub = 1.7e-3, 4 * pair.mesh_period / 128, 4
    F0 = np.array([10.0, -20.0, 30.0, 5.0])
    F1 = np.array([-15.0, 25.0, 0.0, 40.0])
    y1 = step_interpolated(t0, y0, dt, n_sub, F0, F1, p)
    seen = []

    def force(t, y):
        seen.append(t)
        return F0 + (F1 - F0) * (t - t0) / dt

    _, Y = integrate(pair, t0, y0, dt / n_sub, n_sub, force)
    np.testing.assert_allclose(y1, Y[-1], rtol=1e-13, atol=1e-20)
    assert len(seen) == 4 * n_sub and seen[0] == t0 and seen[-1] == pytest.approx(t0 + dt)
    # Constant force: the same as plain RK4 steps.
    yc = step_interpolated(t0, y0, dt, 1, F0, F0, p)
    np.testing.assert_allclose(yc, rk4_step(t0, y0, dt, F0, p), rtol=1e-14, atol=1e-20)


def _energy(pair, Y, F):
    """Mechanical energy with the constant loads (torques, gravity, damper forces F) as potentials."""
    lin = matrices(pair.packed)
    f0 = lin["f0"].copy()
    f0[[0, 1, 4, 5]] += F
    q, v = Y[:, :8], Y[:, 8:]
    lam = q @ lin["g"]
    b = pair.params.b_c
    f = np.where(lam > b, lam - b, np.where(lam < -b, lam + b, 0.0))
    kin = 0.5 * np.einsum("ni,ij,nj->n", v, lin["M"], v)
    pot = 0.5 * np.einsum("ni,ij,nj->n", q, lin["K_s"], q) + 0.5 * pair.params.k_m * f**2 - q @ f0
    return kin + pot


@pytest.mark.parametrize("T_p", [500.0, 0.0])  # in contact (smooth) / rattling through the backlash
def test_energy_is_conserved_without_damping_and_excitation(T_p):
    params = GearParams(xi_h=0.0, zeta_support=0.0, kh_cos=(), ste_sin=(), e_p=0.0, e_g=0.0, T_p=T_p)
    pair = GearPair(params)
    y0 = _perturbed(pair, seed=2)
    if T_p == 0:  # centre of the backlash, spinning: impacts on both flanks
        y0 = pair.static_equilibrium()
        y0[8 + 3] = 5.0
    F = np.array([50.0, -20.0, 10.0, 30.0])
    drifts = []
    for n in (2000, 4000):
        dt = 2e-3 / n
        _, Y = simulate(0.0, y0, dt, n, F, pair.packed, 10)
        E = _energy(pair, Y, F)
        E_eq = _energy(pair, pair.static_equilibrium(F)[None], F)[0]
        drifts.append(np.abs(E - E[0]).max() / np.abs(E[0] - E_eq))
        lam = Y[:, :8] @ matrices(pair.packed)["g"]
        if T_p == 0:
            assert lam.max() > params.b_c and lam.min() < -params.b_c
    assert drifts[1] < 1e-5
    if T_p > 0:  # smooth case: the drift falls with the RK4 order
        assert drifts[0] / drifts[1] > 12


def test_energy_balance_with_damping():
    params = GearParams(kh_cos=(), ste_sin=(), e_p=0.0, e_g=0.0)
    pair = GearPair(params)
    lin = matrices(pair.packed)
    y0 = _perturbed(pair, seed=4)
    F = np.zeros(4)
    n, dt = 4000, 1e-6
    _, Y = simulate(0.0, y0, dt, n, F, pair.packed, 1)
    E = _energy(pair, Y, F)
    v = Y[:, 8:]
    power = np.einsum("ni,ij,nj->n", v, lin["C"], v)  # supports + mesh damping (STE off)
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * dt)])
    assert E[0] - E[-1] > 0.5 * (E[0] - E.min()) > 0
    np.testing.assert_allclose(E + dissipated, E[0], rtol=0, atol=1e-4 * (E[0] - E[-1]))


def test_static_equilibrium_is_reached_from_rest():
    """Integrating the damped pair from rest (through the backlash) ends at the linear solve."""
    params = GearParams(kh_cos=(), ste_sin=(), e_p=0.0, e_g=0.0, zeta_support=0.3, xi_h=2.0e4, speed_rpm=0.0)
    pair = GearPair(params)
    y_eq = pair.static_equilibrium()
    assert pair.outputs(0.0, y_eq)["lambda_n"] > params.b_c
    scale = np.abs(pair.rhs(0.0, np.zeros(16))).max()
    np.testing.assert_allclose(pair.rhs(0.0, y_eq), 0.0, atol=1e-9 * scale)
    _, Y = simulate(0.0, np.zeros(16), 1e-6, 40000, np.zeros(4), pair.packed, 40000)
    np.testing.assert_allclose(Y[-1, :8], y_eq[:8], rtol=1e-6, atol=1e-6 * np.abs(y_eq[:8]).max())
    assert pair.outputs(0.0, y_eq)["mesh_force"] == pytest.approx(params.T_p / pair.geometry.lambda_p)
    # Coast side under negative torque, and the free-play branch at zero torque.
    coast = GearPair(params.replace(T_p=-300.0))
    assert coast.outputs(0.0, coast.static_equilibrium())["lambda_n"] < -params.b_c
    free = GearPair(params.replace(T_p=0.0))
    assert free.outputs(0.0, free.static_equilibrium())["lambda_n"] == pytest.approx(0.0, abs=1e-15)


def test_normalised_form_gives_the_same_motion():
    pair = GearPair(GearParams(speed_rpm=5200.0, kh_cos=(0.1, 0.03), ste_sin=(5e-6, 1e-6), ste_cos=(2e-6,)))
    pn = normalised_parameters(pair)
    wn = pair.omega_n
    # Right-hand sides agree at random states (in contact and in the backlash).
    rng = np.random.default_rng(7)
    for y in (_perturbed(pair, seed=8), np.zeros(16)):
        t = rng.uniform(0, 1e-3)
        F = rng.normal(size=4) * 100
        dy = rhs(t, y, F, pair.packed)
        Fb = F / (pair.params.k_m * pair.params.b_c)
        dz = rhs_normalised(wn * t, to_normalised(pair, y), Fb, pn)
        # q_bar = q / q_scale, tau = omega_n t: dz/dtau = [q' / (q_scale wn), q'' / (q_scale wn^2)].
        qs = pair.packed[24:32].copy()
        qs[:] = pair.params.b_c
        qs[3] /= pair.geometry.lambda_p
        qs[7] /= pair.geometry.lambda_g
        expected = np.r_[dy[:8] / (qs * wn), dy[8:] / (qs * wn**2)]
        np.testing.assert_allclose(dz, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    # Trajectories: RK4 in tau on the normalised kernel vs the SI kernel, through the backlash.
    y0 = np.zeros(16)
    y0[8 + 3] = 2.0  # spin the pinion against the gear: impacts through the backlash
    dt, n = pair.mesh_period / 128, 640
    _, Y = simulate(0.0, y0, dt, n, np.zeros(4), pair.packed, n)
    z, h, Fb = to_normalised(pair, y0), wn * dt, np.zeros(4)
    for k in range(n):
        tau = k * h
        k1 = rhs_normalised(tau, z, Fb, pn)
        k2 = rhs_normalised(tau + h / 2, z + h / 2 * k1, Fb, pn)
        k3 = rhs_normalised(tau + h / 2, z + h / 2 * k2, Fb, pn)
        k4 = rhs_normalised(tau + h, z + h * k3, Fb, pn)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(from_normalised(pair, z), Y[-1], rtol=1e-8, atol=1e-8 * np.abs(Y[-1]).max())
    lam = [pair.outputs(0, y)["lambda_n"] for y in simulate(0.0, y0, dt, n, np.zeros(4), pair.packed, 1)[1]]
    assert min(lam) < pair.params.b_c  # the test really crossed the backlash zone
