"""Measures against systems with known answers (docs/design.md section 8)."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from gearcosim.analysis.measures import (
    classify,
    largest_lyapunov,
    largest_lyapunov_map,
    period_k_test,
    rk4_orbit,
    zero_one_test,
)

# --- test systems: p = parameters -------------------------------------------------------------------


@numba.njit
def osc_rhs(t, y, p):  # x'' + 2 zeta w x' + w^2 x = f cos(W t); p = (zeta, w, f, W)
    return np.array([y[1], -2 * p[0] * p[1] * y[1] - p[1] ** 2 * y[0] + p[2] * np.cos(p[3] * t)])


@numba.njit
def osc_jac(t, y, p):
    return np.array([[0.0, 1.0], [-(p[1] ** 2), -2 * p[0] * p[1]]])


@numba.njit
def lorenz_rhs(t, y, p):
    return np.array([10.0 * (y[1] - y[0]), y[0] * (28.0 - y[2]) - y[1], y[0] * y[1] - 8.0 / 3.0 * y[2]])


@numba.njit
def lorenz_jac(t, y, p):
    return np.array([[-10.0, 10.0, 0.0], [28.0 - y[2], -1.0, -y[0]], [y[1], y[0], -8.0 / 3.0]])


def _osc_poincare(p, n_transient, n_record, spp=128):
    T = 2 * np.pi / p[3]
    _, y = rk4_orbit(osc_rhs, np.array([1.0, 0.0]), 0.0, T / spp, n_transient * spp, spp, p)
    t, yr = rk4_orbit(osc_rhs, y[-1], n_transient * T, T / spp, n_record * spp, 1, p)
    return t, yr, yr[::spp], T


# --- period-k ---------------------------------------------------------------------------------------


@pytest.mark.slow
def test_linear_forced_oscillator_is_period_1_with_exponent_minus_zeta_omega():
    p = np.array([0.05, 3.0, 1.0, 1.7])
    t, orbit, P, T = _osc_poincare(p, 300, 200)
    scale = np.ptp(orbit, axis=0)
    pk = period_k_test(P, scale)
    assert pk.k == 1
    # closed form: both eigenvalues have real part -zeta*omega
    lyap = largest_lyapunov(osc_rhs, osc_jac, orbit[-1], t[-1], T / 128, 128 * 400, 16, params=p)
    assert lyap.lam == pytest.approx(-p[0] * p[1], rel=0.02)
    assert lyap.err < 0.02 * abs(lyap.lam)
    # same answer with the pure-Python loop (same code, not compiled)
    slow = largest_lyapunov(
        lambda t, y, q: osc_rhs(t, y, q),
        lambda t, y, q: osc_jac(t, y, q),
        orbit[-1],
        t[-1],
        T / 64,
        64 * 40,
        16,
        params=p,
    )
    assert slow.lam == pytest.approx(-p[0] * p[1], rel=0.1)
    c = classify(pk, lyap.lam * T, lyap.err * T, zero_one_test(P[:, 0]).K)
    assert c.label == "period-1", c.reason


def test_period_3_sequence_and_tolerance_relative_to_scale():
    rng = np.random.default_rng(0)
    base = rng.standard_normal((3, 2))
    P = np.tile(base, (50, 1)) + 1e-6 * rng.standard_normal((150, 2))
    assert period_k_test(P, scale=np.ptp(base, axis=0)).k == 3
    # the same noise on a 1000x smaller attractor is no longer periodic within 1e-3
    small = np.tile(base * 1e-3, (50, 1)) + 1e-6 * rng.standard_normal((150, 2))
    assert period_k_test(small, scale=np.ptp(base * 1e-3, axis=0)).k is None


def test_period_test_refuses_too_few_points():
    with pytest.raises(ValueError, match="2\\*k_max"):
        period_k_test(np.zeros(20), k_max=16)


# --- quasi-periodic ---------------------------------------------------------------------------------


def test_two_tone_signal_is_regular_for_0_1_and_not_periodic():
    n = np.arange(2000)
    phi = np.cos(2 * np.pi * n * (np.sqrt(5) - 1) / 2) + 0.5 * np.cos(2 * np.pi * n * np.sqrt(2) / 7)
    assert zero_one_test(phi).K < 0.1
    assert period_k_test(phi, scale=np.ptp(phi)).k is None


@pytest.mark.slow
def test_undamped_oscillator_forced_off_resonance_is_quasi_periodic():
    # torus flow: free mode at w, forcing at W incommensurate; lambda = 0 exactly
    p = np.array([0.0, 1.0, 1.0, np.sqrt(2.0)])
    t, orbit, P, T = _osc_poincare(p, 0, 1200)
    pk = period_k_test(P, np.ptp(orbit, axis=0))
    K = zero_one_test(P[:, 0]).K
    lyap = largest_lyapunov(osc_rhs, osc_jac, orbit[-1], t[-1], T / 128, 128 * 400, 16, params=p)
    assert pk.k is None
    assert abs(lyap.lam * T) < 0.01
    c = classify(pk, lyap.lam * T, lyap.err * T, K)
    assert c.label == "quasi-periodic", c.reason


# --- chaos ------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_lorenz_largest_exponent_matches_published_value():
    # Sprott, Chaos and Time-Series Analysis (2003): lambda_1 = 0.9056 for (10, 28, 8/3)
    warm = largest_lyapunov(lorenz_rhs, lorenz_jac, np.array([1.0, 1.0, 1.0]), 0.0, 0.01, 2000, 10)
    res = largest_lyapunov(lorenz_rhs, lorenz_jac, warm.y_final, 0.0, 0.01, 100_000, 10)
    assert abs(res.lam - 0.9056) < max(0.03, 3 * res.err)
    assert res.err < 0.05
    # Poincare-like sampling of x every 0.5 time units: 0-1 test says chaotic
    _, y = rk4_orbit(lorenz_rhs, warm.y_final, 0.0, 0.01, 100_000, 50)
    assert zero_one_test(y[:, 0]).K > 0.9


def test_logistic_map_r4_exponent_is_ln2_and_0_1_says_chaos():
    f = lambda x: 4 * x * (1 - x)  # noqa: E731
    df = lambda x: np.array([[4 - 8 * x[0]]])  # noqa: E731
    res = largest_lyapunov_map(f, df, 0.3141, 20_000)
    assert res.lam == pytest.approx(np.log(2), abs=max(0.02, 3 * res.err))
    x = [0.3141]
    for _ in range(3000):
        x.append(f(x[-1]))
    phi = np.array(x[100:])
    assert zero_one_test(phi).K > 0.9
    c = classify(period_k_test(phi, np.ptp(phi)), res.lam, res.err, zero_one_test(phi).K)
    assert c.label == "chaotic", c.reason


def test_henon_map_exponent():
    # Sprott (2003): lambda_1 = 0.41922 for a = 1.4, b = 0.3
    f = lambda x: np.array([1 - 1.4 * x[0] ** 2 + x[1], 0.3 * x[0]])  # noqa: E731
    df = lambda x: np.array([[-2.8 * x[0], 1.0], [0.3, 0.0]])  # noqa: E731
    res = largest_lyapunov_map(f, df, [0.1, 0.1], 20_000)
    assert res.lam == pytest.approx(0.41922, abs=max(0.01, 3 * res.err))


# --- classification of disagreement ------------------------------------------------------------------


def test_disagreeing_measures_give_unclassified_with_reason():
    pk = period_k_test(np.tile([0.0, 1.0], 40), scale=1.0)
    assert pk.k == 2
    c = classify(pk, lam_T=0.5, lam_err_T=0.01, K=0.95)
    assert c.label == "unclassified"
    assert "Lyapunov positive" in c.reason
    noisy = period_k_test(np.random.default_rng(1).standard_normal(200), scale=1.0)
    c2 = classify(noisy, lam_T=-0.3, lam_err_T=0.01, K=0.95)  # contracting but 0-1 says chaos
    assert c2.label == "unclassified"
    assert "0-1 chaotic" in c2.reason


@pytest.mark.slow  # ~4 s, nearly all compiling the RK4 loop for osc_rhs (uncached: it specialises on
# the rhs), as the two other osc_rhs tests here (slow) do
def test_0_1_test_reads_a_fixed_point_with_round_off_as_regular_not_chaos():
    p = np.array([0.05, 3.0, 1.0, 1.7])
    _, orbit, P, _ = _osc_poincare(p, 300, 1024)
    scale = np.ptp(orbit[:, 0])
    assert 0 < np.ptp(P[:, 0]) < 1e-6 * scale  # a settled period-1 orbit: what is left is round-off
    assert zero_one_test(P[:, 0], scale=scale).K == 0.0
    # without the fixed-point floor the test reads the round-off and K is meaningless
    assert abs(zero_one_test(P[:, 0], fixed_point_tol=0.0).K) > 0.2


@numba.njit
def free_rotor_rhs(t, y, p):  # damped forced oscillator x plus a free rotor phi (no stiffness, no damping)
    return np.array([y[2], y[3], -0.3 * y[2] - 4.0 * y[0] + np.cos(t), 0.0])


@numba.njit
def free_rotor_jac(t, y, p):
    return np.array(
        [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [-4.0, 0.0, -0.3, 0.0], [0.0, 0.0, 0.0, 0.0]]
    )


@pytest.mark.slow
def test_projector_removes_a_neutral_rigid_mode_that_masks_the_negative_exponent():
    y0 = np.zeros(4)
    T = 2 * np.pi
    plain = largest_lyapunov(free_rotor_rhs, free_rotor_jac, y0, 0.0, T / 64, 64 * 200, 64)
    assert plain.lam * T > -0.01  # the rigid rotor's Jordan block: exponent 0+ (log t / t)
    P = np.diag([1.0, 0.0, 1.0, 0.0])  # project out (phi, dphi)
    proj = largest_lyapunov(free_rotor_rhs, free_rotor_jac, y0, 0.0, T / 64, 64 * 200, 64, projector=P)
    assert proj.lam == pytest.approx(-0.15, rel=0.02)  # -c/2 of the flexible part


@numba.njit
def two_tone_rhs(t, y, p):  # damped oscillator forced at W and at an incommensurate W2
    return np.array(
        [y[1], -2 * p[0] * p[1] * y[1] - p[1] ** 2 * y[0] + np.cos(p[3] * t) + 0.3 * np.cos(p[4] * t)]
    )


@pytest.mark.slow
def test_stable_motion_forced_at_two_incommensurate_frequencies_is_a_forced_torus():
    p = np.array([0.05, 3.0, 1.0, 1.7, 1.7 * (np.sqrt(5) - 1) / 2])
    T = 2 * np.pi / p[3]
    _, y = rk4_orbit(two_tone_rhs, np.zeros(2), 0.0, T / 128, 300 * 128, 128, p)
    t, orbit = rk4_orbit(two_tone_rhs, y[-1], 300 * T, T / 128, 1024 * 128, 1, p)
    P = orbit[::128]
    pk = period_k_test(P, np.ptp(orbit, axis=0))
    lyap = largest_lyapunov(two_tone_rhs, osc_jac, orbit[-1], t[-1], T / 128, 128 * 200, 128, params=p)
    assert pk.k is None
    assert lyap.lam == pytest.approx(-p[0] * p[1], rel=0.02)  # all exponents negative: no neutral phase
    c = classify(pk, lyap.lam * T, lyap.err * T, zero_one_test(P[:, 0], scale=np.ptp(orbit[:, 0])).K)
    assert c.label == "quasi-periodic" and "forced torus" in c.reason
