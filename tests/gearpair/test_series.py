"""The series support (gearpair.series): closed forms, energy, statics; the parallel topology untouched."""

from __future__ import annotations

import numpy as np
import pytest
from gearpair import GearPair, GearParams, integrate, modal_analysis, step_interpolated_series
from gearpair.layout import P_SER
from gearpair.linear import matrices

QUIET = {"ste_sin": (), "kh_cos": (), "e_p": 0.0, "e_g": 0.0, "speed_rpm": 0.0}


def _two_mass(m: float, k_b: float, m_j: float, k_2: float, c_2: float = 0.0) -> np.ndarray:
    """Eigenvalues s (Im > 0) of body m -- k_b -- journal m_j -- (k_2, c_2) -- ground."""
    M = np.diag([m, m_j])
    K = np.array([[k_b, -k_b], [-k_b, k_b + k_2]])
    C = np.array([[0.0, 0.0], [0.0, c_2]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    s = np.linalg.eigvals(A)
    return np.sort_complex(s[s.imag > 0])


@pytest.mark.parametrize("c_d", [0.0, 800.0])
def test_journal_modes_match_the_two_mass_closed_form(c_d: float) -> None:
    """Lateral motion orthogonal to the line of action (no mesh force): each body on its bearing, the
    journal on centring spring + linear damper (k_d, c_d): the two-mass chain's eigenvalues, exactly."""
    k_d = 2.165e6
    pair = GearPair(GearParams(support="series", zeta_support=0.0))
    res = modal_analysis(pair, k_d * np.eye(4), c_d * np.eye(4))
    p = pair.params
    s_model = res.f_hz * 2 * np.pi * np.exp(1j * np.arccos(-res.zeta))  # |s| e^{i (pi - acos zeta)}
    for m, m_j, k_c in ((p.m_p, p.m_jp, p.k_cp), (p.m_g, p.m_jg, p.k_cg)):
        for s in _two_mass(m, p.k_px, m_j, k_c + k_d, c_d):
            f, zeta = abs(s) / (2 * np.pi), -s.real / abs(s)
            i = int(np.argmin(np.abs(res.f_hz - f)))
            assert res.f_hz[i] == pytest.approx(f, rel=1e-9)
            assert res.zeta[i] == pytest.approx(zeta, rel=1e-7, abs=1e-12)
            assert res.mesh_energy[i] < 1e-12
    assert np.all(np.isfinite(s_model))


def test_series_support_modes_fall_far_below_parallel() -> None:
    par = modal_analysis(GearPair())
    ser = modal_analysis(GearPair(GearParams(support="series")), 2.165e6 * np.eye(4))
    # parallel: support modes sqrt(k_b / m) (2251, 3082 Hz); series: the ring + centring spring carry
    # body and journal together, sqrt((k_c + k_d) / (m + m_j)) ~ 285 Hz (gear), 368 Hz (pinion)
    assert ser.f_hz.min() < 0.15 * par.f_hz.min()
    k = 3.5e6 + 2.165e6
    assert np.min(np.abs(ser.f_hz - np.sqrt(k / 1.75) / (2 * np.pi))) < 2.0


def test_jacobian_and_modal_eigenvalues_agree() -> None:
    pair = GearPair(GearParams(support="series"))
    y = pair.static_equilibrium() + 1e-7 * np.random.default_rng(1).standard_normal(24)
    J = pair.jacobian(1e-3, y)
    Jn = np.empty((24, 24))
    for i in range(24):
        d = np.zeros(24)
        d[i] = 1e-7 * max(1.0, abs(y[i]))
        Jn[:, i] = (pair.rhs(1e-3, y + d) - pair.rhs(1e-3, y - d)) / (2 * d[i])
    assert np.abs(J - Jn).max() <= 1e-6 * np.abs(J).max()
    # eigenvalues of the Jacobian at equilibrium (mean mesh stiffness: no ripple) = the modes
    quiet = GearPair(GearParams(support="series", **QUIET))
    lam = np.linalg.eigvals(quiet.jacobian(0.0, quiet.static_equilibrium()))
    f = np.sort(np.abs(lam[lam.imag > 1.0]) / (2 * np.pi))
    assert np.allclose(f, np.sort(modal_analysis(quiet).f_hz), rtol=1e-8)


@pytest.mark.parametrize("T_p", [500.0, 20.0, 0.0])
def test_static_equilibrium_and_offset(T_p: float) -> None:
    on = GearPair(GearParams(support="series", T_p=T_p, **QUIET))
    y = on.static_equilibrium()
    assert np.abs(y[16:20]).max() < 1e-15  # journals centred under the static load
    assert np.abs(on.rhs(0.0, y)).max() < 1e-6
    off = GearPair(GearParams(support="series", T_p=T_p, static_offset=False, **QUIET))
    y_off = off.static_equilibrium()
    assert np.abs(off.rhs(0.0, y_off)).max() < 1e-6
    # without the offset the centring spring alone carries what the offset took (load / k_c)
    assert np.allclose(
        y_off[16:20], -on.static_offset_force / 3.5e6 + 0.0 * y_off[16:20], rtol=1e-9, atol=1e-15
    )
    # the bodies sit as in parallel (journal held): the bearing deflection is the parallel deflection
    par = GearPair(GearParams(T_p=T_p, **QUIET)).static_equilibrium()
    assert np.allclose(y[:16], par, rtol=1e-9, atol=1e-18)


def test_energy_balance_with_a_linear_damper() -> None:
    """No excitation, no mesh or support damping: the total energy falls by exactly the work of the
    linear damper on the journals (RK4, trapezoid in time)."""
    params = GearParams(support="series", zeta_support=0.0, xi_h=0.0, **QUIET)
    pair = GearPair(params)
    c_d, k_d = 900.0, 2.165e6

    def force(t: float, y: np.ndarray) -> np.ndarray:
        return -k_d * y[16:20] - c_d * y[20:24]

    lin = matrices(pair.packed)
    K, M = lin["K"], lin["M"]
    f = lin["f0"] + lin["k_mesh"] * pair.packed[42] * lin["g"]  # constant loads + k b_c g (drive contact)
    y0 = pair.static_equilibrium()
    y0[20:24] = [0.02, -0.01, 0.015, 0.03]  # journal velocities (m/s)
    dt, n = 2e-6, 3000
    _, Y = integrate(pair, 0.0, y0, dt, n, force_fn=force)

    def energy(y: np.ndarray) -> float:
        q = np.concatenate([y[:8], y[16:20]])
        v = np.concatenate([y[8:16], y[20:24]])
        return 0.5 * v @ M @ v + 0.5 * q @ (K + np.diag([0] * 8 + [k_d] * 4)) @ q - f @ q

    E = np.array([energy(y) for y in Y])
    power = -c_d * np.sum(Y[:, 20:24] ** 2, axis=1)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * dt)])
    lam = Y[:, :8] @ lin["g"][:8]
    assert np.all(lam > pair.packed[42])  # stayed in drive contact (linear mesh)
    assert work[-1] < -0.5 * (E[0] - E.min()) and E[-1] < E[0]
    assert np.abs(E - E[0] - work).max() < 2e-3 * abs(work[-1])
    assert np.all(np.diff(E) < 1e-9 * np.ptp(E))  # the damper only dissipates


def test_parallel_topology_ignores_the_series_parameters() -> None:
    base = GearPair(GearParams())
    other = GearPair(GearParams(m_jp=0.1, m_jg=0.3, k_cp=1e7, k_cg=0.0, static_offset=False))
    assert base.packed[P_SER] == 0.0 and base.n_state == 16
    assert np.array_equal(base.packed[:P_SER], other.packed[:P_SER])
    y = base.static_equilibrium()
    assert np.array_equal(y, other.static_equilibrium())
    F = np.array([1.0, -2.0, 3.0, -4.0])
    assert np.array_equal(
        base.step_interpolated(0.0, y, 1e-5, 4, F, 2 * F), other.step_interpolated(0.0, y, 1e-5, 4, F, 2 * F)
    )


def test_series_step_matches_the_python_rk4() -> None:
    pair = GearPair(GearParams(support="series"))
    y0 = pair.static_equilibrium()
    y0[20:24] = [0.01, 0.0, -0.01, 0.005]
    F0, F1 = np.array([1.0, 2.0, -3.0, 4.0]), np.array([-2.0, 1.0, 0.5, 3.0])
    dt, n_sub = 2e-5, 8
    y1 = step_interpolated_series(0.0, y0, dt, n_sub, F0, F1, pair.packed)
    _, Y = integrate(pair, 0.0, y0, dt / n_sub, n_sub, force_fn=lambda t, y: F0 + (F1 - F0) * t / dt)
    assert np.allclose(y1, Y[-1], rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"support": "serial"}, "GearParams.support"),
        ({"m_jp": 0.0}, "GearParams.m_jp"),
        ({"k_cg": -1.0}, "GearParams.k_cg"),
        ({"static_offset": 1}, "GearParams.static_offset"),
    ],
)
def test_series_parameters_are_validated_by_name(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        GearParams(**change)


def test_from_mapping_reads_booleans_strictly() -> None:
    assert GearParams.from_mapping({"static_offset": "false"}).static_offset is False
    assert GearParams.from_mapping({"support": "series"}).support == "series"
    with pytest.raises(ValueError, match="static_offset"):
        GearParams.from_mapping({"static_offset": "maybe"})
