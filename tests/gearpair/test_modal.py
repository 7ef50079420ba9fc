"""Modal analysis: closed-form limits, the rigid mode, agreement with the Jacobian, critical speeds."""

import math

import numpy as np
import pytest
from gearpair import GearPair, GearParams, critical_speeds, jac, modal_analysis
from gearpair.linear import matrices


def test_rigid_supports_leave_the_torsional_mesh_mode_at_omega_n():
    stiff = 1e15
    pair = GearPair(
        GearParams(
            k_px=stiff, k_py=stiff, k_pz=stiff, k_gx=stiff, k_gy=stiff, k_gz=stiff, zeta_support=0.0, xi_h=0.0
        )
    )
    res = modal_analysis(pair)
    assert res.f_hz[0] == pytest.approx(pair.omega_n / (2 * math.pi), rel=1e-5)
    assert res.mesh_energy[0] == pytest.approx(1.0, rel=1e-5)
    assert res.zeta[0] == pytest.approx(0.0, abs=1e-12)


def test_mesh_damping_ratio_of_the_torsional_mode():
    """1-DOF torsional limit: zeta = xi_h / (2 sqrt(k_m m_e))."""
    stiff = 1e15
    pair = GearPair(
        GearParams(k_px=stiff, k_py=stiff, k_pz=stiff, k_gx=stiff, k_gy=stiff, k_gz=stiff, zeta_support=0.0)
    )
    zeta = pair.params.xi_h / (2 * math.sqrt(pair.params.k_m * pair.equivalent_mass))
    assert modal_analysis(pair).zeta[0] == pytest.approx(zeta, rel=1e-4)


def test_support_modes_the_mesh_cannot_see():
    pair = GearPair()
    res = modal_analysis(pair)
    free = res.mesh_energy < 1e-12
    assert np.count_nonzero(free) == 4  # two directions per body are orthogonal to its line of action
    expected = sorted([math.sqrt(3e8 / 1.5)] * 2 + [math.sqrt(3e8 / 0.8)] * 2)
    np.testing.assert_allclose(np.sort(res.f_hz[free]) * 2 * math.pi, expected, rtol=1e-10)
    np.testing.assert_allclose(res.zeta[free], pair.params.zeta_support, rtol=1e-8)


def test_rigid_mode_is_decoupled_and_has_zero_frequency():
    pair = GearPair()
    lin = matrices(pair.packed)
    phi = pair.rigid_mode
    assert phi @ lin["M"] @ phi == pytest.approx(1.0)
    np.testing.assert_allclose(lin["K"] @ phi, 0.0, atol=1e-6)
    np.testing.assert_allclose(lin["C"] @ phi, 0.0, atol=1e-12)
    shapes = modal_analysis(pair).shapes
    np.testing.assert_allclose(phi @ lin["M"] @ shapes, 0.0, atol=1e-12)
    np.testing.assert_allclose(shapes.T @ lin["M"] @ shapes, np.eye(7), atol=1e-10)


def test_modes_equal_the_eigenvalues_of_the_jacobian_at_equilibrium():
    """Independent path: the compiled analytic Jacobian at the static equilibrium (excitations off)."""
    pair = GearPair(GearParams(kh_cos=(), ste_sin=(), e_p=0.0, e_g=0.0, speed_rpm=0.0))
    s = np.linalg.eigvals(jac(0.0, pair.static_equilibrium(), pair.packed))
    s = s[np.abs(s) > 1.0]  # drop the rigid mode's double zero
    s = s[s.imag > 0]
    res = modal_analysis(pair)
    np.testing.assert_allclose(np.sort(np.abs(s)) / (2 * math.pi), res.f_hz, rtol=1e-9)
    np.testing.assert_allclose(np.sort(-s.real / np.abs(s)), np.sort(res.zeta), rtol=1e-7)


def test_film_matrices_act_like_added_support_stiffness():
    kf = 1e8
    base = GearParams(zeta_support=0.0)
    added = base.replace(k_px=3e8 + kf, k_py=3e8 + kf, k_gx=3e8 + kf, k_gy=3e8 + kf)
    with_film = modal_analysis(GearPair(base), film_K=kf * np.eye(4))
    np.testing.assert_allclose(with_film.f_hz, modal_analysis(GearPair(added)).f_hz, rtol=1e-10)
    with pytest.raises(ValueError, match="film matrix"):
        modal_analysis(GearPair(base), film_K=np.eye(3))


def test_critical_speeds_are_crossings_and_the_first_mesh_critical_is_near_the_source():
    pair = GearPair()
    crits = critical_speeds(pair, (1000.0, 10000.0), orders=(1, 2, 3))
    assert crits and all(1000 <= c.rpm <= 10000 for c in crits)
    for c in crits:
        assert c.order * pair.params.z_p * c.rpm / 60.0 == pytest.approx(c.f_hz)
    first = min((c for c in crits if c.mesh_coupled and c.order == 1), key=lambda c: c.rpm)
    assert first.rpm == pytest.approx(
        2200.0, rel=0.1
    )  # docs/design.md section 5: the module was chosen for this
    with pytest.raises(ValueError, match="order"):
        critical_speeds(pair, orders=(0.0,))


def test_forced_response_peaks_at_the_predicted_critical_speeds():
    """Independent check in the time domain: the STE-driven DTE amplitude (RK4, no stiffness ripple,
    no unbalance) peaks where the order-1 mesh frequency meets a mesh-coupled mode."""
    from gearpair import simulate

    base = GearParams(kh_cos=(), e_p=0.0, e_g=0.0)
    crits = [c for c in critical_speeds(GearPair(base), (1000.0, 10000.0), orders=(1,)) if c.mesh_coupled]
    assert len(crits) == 3
    for c in crits:
        rpms = np.linspace(0.94 * c.rpm, 1.06 * c.rpm, 25)
        amp = []
        for r in rpms:
            pair = GearPair(base.replace(speed_rpm=float(r)))
            n, periods, keep = 64, 300, 60
            _, Y = simulate(
                0.0, pair.static_equilibrium(), pair.mesh_period / n, periods * n, np.zeros(4), pair.packed, 1
            )
            lam = Y[-keep * n :, :8] @ matrices(pair.packed)["g"]
            amp.append(lam.max() - lam.min())
        i = int(np.argmax(amp))
        assert 0 < i < len(rpms) - 1  # a real interior peak
        assert rpms[i] == pytest.approx(c.rpm, rel=0.015)


def test_recommended_step_resolves_mesh_and_fastest_mode():
    pair = GearPair(GearParams(speed_rpm=3000.0))
    f_max = modal_analysis(pair).f_hz.max()
    assert pair.recommended_step() == pytest.approx(min(pair.mesh_period / 128, 1 / (20 * f_max)))
    slow = GearPair(GearParams(speed_rpm=0.0))
    assert slow.recommended_step() == pytest.approx(1 / (20 * f_max))
    with pytest.raises(ValueError, match="steps_per_mesh_period"):
        pair.recommended_step(0)


def test_dominant_coordinate_is_the_largest_kinetic_energy():
    """The dominant coordinate weighs each shape entry by its mass or inertia (m_i phi_i^2): a lateral
    support mode is dominated by a translation, not by the pinion rotation whose mass-normalised shape
    entry is large in radians."""
    pair = GearPair(GearParams())
    res = modal_analysis(pair)
    M = np.diag(matrices(pair.packed)["M"])
    for k in range(len(res.f_hz)):
        energy = M * res.shapes[:, k] ** 2
        assert res.dominant_dof(k) == res.dof_names[int(np.argmax(energy))]
    support = [k for k in range(len(res.f_hz)) if res.mesh_energy[k] < 1e-12]
    assert support and all(res.dominant_dof(k) in ("x_p", "y_p", "z_p", "x_g", "y_g", "z_g") for k in support)


def test_damped_shapes_belong_to_their_eigenvalues():
    """Each damped shape solves the quadratic eigenproblem of its own eigenvalue, (s^2 M + s C + K)
    phi = 0, also where two undamped frequencies coincide (the pair's lateral x/y modes with a film):
    the undamped shapes of such a group are an arbitrary basis and need not match the damped modes."""
    from gearpair.modal import _expand

    pair = GearPair(GearParams())
    film_C = np.diag([1.3e3, 1.3e3, 0.6e3, 0.6e3])  # unequal on the two journals: a degenerate group splits
    res = modal_analysis(pair, film_C=film_C)
    lin = matrices(pair.packed)
    M, K, C = lin["M"], lin["K"], lin["C"] + _expand(film_C)
    s = -res.zeta * 2 * np.pi * res.f_hz + 1j * 2 * np.pi * res.f_hz * np.sqrt(1 - res.zeta**2)
    for k in range(len(s)):
        phi = res.damped_shapes[:, k]
        r = (s[k] ** 2 * M + s[k] * C + K) @ phi
        scale = np.abs(s[k] ** 2 * M @ phi).max()
        assert np.abs(r).max() < 1e-8 * scale
    share = res.damped_energy_share()
    assert np.allclose(share.sum(axis=0), 1.0)


def test_lowest_lateral_is_the_least_damped_of_a_degenerate_group_whatever_the_order():
    from gearcosim.native.modes import lowest_lateral

    f = np.array([1790.0, 2250.7907903, 2250.7907904, 2660.0])
    zeta = np.array([0.03, 0.051, 0.020, 0.04])
    lateral = np.array([0.4, 1.0, 0.9, 0.7])
    assert lowest_lateral(f, zeta, lateral) == 2
    swap = [0, 2, 1, 3]
    assert lowest_lateral(f[swap], zeta[swap], lateral[swap]) == 1  # the same mode, listed first
    assert lowest_lateral(f, zeta, np.array([0.4, 0.1, 0.2, 0.7])) == 3
    assert lowest_lateral(f, zeta, np.zeros(4)) is None
