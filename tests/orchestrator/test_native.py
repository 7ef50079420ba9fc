"""Native monolithic engine, and co-simulation converging to it as the step shrinks / tolerance tightens."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gearcosim.native import CoupledSystem, simulate
from gearcosim.run import run_scenario
from gearcosim.scenario import load_scenario
from gearcosim.study import native_engine

REPO = Path(__file__).resolve().parents[2]
QUICKSTART = REPO / "scenarios" / "quickstart.toml"
N_PERIODS = 4
REF_SPP = 256


@pytest.fixture(scope="module")
def system() -> CoupledSystem:
    s = load_scenario(QUICKSTART, backend="native")
    sys_, names = CoupledSystem.from_scenario(s)
    assert names == {"gear": "gear", "p": "damper_p", "g": "damper_g"}
    return sys_


@pytest.fixture(scope="module")
def reference(system):
    return simulate(system, N_PERIODS, REF_SPP)


def test_rhs_is_gear_rhs_with_damper_forces(system):
    rng = np.random.default_rng(1)
    y = system.equilibrium() + np.concatenate([rng.normal(0, 5e-6, 8), rng.normal(0, 5e-3, 8)])
    F = np.concatenate(
        [system.damper_p.forces(y[0], y[1], y[8], y[9]), system.damper_g.forces(y[4], y[5], y[12], y[13])]
    )
    np.testing.assert_array_equal(system.rhs(1e-4, y), system.pair.rhs(1e-4, y, F))


def test_jacobian_matches_finite_differences_of_rhs(system):
    rng = np.random.default_rng(2)
    y = system.equilibrium() + np.concatenate([rng.normal(0, 5e-6, 8), rng.normal(0, 5e-3, 8)])
    J = system.jacobian(3e-5, y)
    scale = np.concatenate([np.full(8, 1e-9), np.full(8, 1e-5)])
    for i in range(16):
        e = np.zeros(16)
        e[i] = scale[i]
        fd = (system.rhs(3e-5, y + e) - system.rhs(3e-5, y - e)) / (2 * scale[i])
        np.testing.assert_allclose(J[:, i], fd, rtol=1e-4, atol=1e-6 * np.abs(J).max())


def test_simulate_contract(system, reference):
    r = reference
    assert (
        r.t.shape == (N_PERIODS * REF_SPP + 1,) and r.y.shape == (r.t.size, 16) and r.F.shape == (r.t.size, 4)
    )
    assert r.poincare_y.shape == (N_PERIODS + 1, 16)
    np.testing.assert_allclose(r.poincare_t, np.arange(N_PERIODS + 1) * system.mesh_period, rtol=1e-12)
    np.testing.assert_array_equal(r.y_final, r.y[-1])
    assert r.path in ("compiled", "callback")
    # RK4: halving the step changes the result by ~1/16 of the previous change (order 4)
    a = simulate(system, 1, 32).y_final
    b = simulate(system, 1, 64).y_final
    c = simulate(system, 1, 128).y_final
    order = np.log2(np.abs(a - b)[:2].max() / np.abs(b - c)[:2].max())
    assert 3.3 < order < 4.7, order


def cosim_error(reference, spp: int, extra=()):
    s = load_scenario(
        QUICKSTART,
        [
            f"time.n_mesh_periods={N_PERIODS}",
            f"time.steps_per_mesh_period={spp}",
            "master.max_iterations=60",
            *extra,
        ],
        backend="inprocess",
    )
    out = run_scenario(
        s, Path(reference.tmp) / f"cosim_{spp}_{len(extra)}", progress=False, figures=False, overwrite=True
    )
    assert out.status == "complete", out.message
    names = out.names
    vals = out.arrays["values"]
    ref = reference.y[:: REF_SPP // spp]
    err = 0.0
    for var, col in (("gear.x_p", 0), ("gear.y_p", 1), ("gear.x_g", 4), ("gear.y_g", 5)):
        x = vals[:, names.index(var)]
        err = max(err, np.max(np.abs(x - ref[:, col])) / np.ptp(ref[:, col]))
    return err


TIGHT = ("master.rtol=1e-10", "master.atol_force=1e-9", "master.atol_displacement=1e-16")


def test_cosimulation_converges_to_native_second_order(reference, tmp_path, record_property):
    reference.tmp = tmp_path
    spps = np.array([8, 16, 32])
    errs = np.array([cosim_error(reference, n, TIGHT) for n in spps])
    order = -np.polyfit(np.log(spps), np.log(errs), 1)[0]
    record_property("cosim_errors", errs.tolist())
    record_property("cosim_order", order)
    print(
        f"\nco-simulation vs native, relative max error at 8/16/32 steps per mesh period: {errs}, "
        f"observed order {order:.2f}"
    )
    assert errs[-1] < errs[0] / 8
    assert 1.6 < order < 3.0, (errs, order)


def test_cosimulation_error_falls_as_tolerance_tightens(reference, tmp_path):
    reference.tmp = tmp_path
    loose = cosim_error(
        reference, 32, ("master.rtol=1e-2", "master.atol_force=5.0", "master.atol_displacement=1e-6")
    )
    tight = cosim_error(reference, 32, TIGHT)
    print(f"\nat 32 steps per mesh period: loose tolerance {loose:.3e}, tight {tight:.3e}")
    assert tight < loose / 3


def test_explicit_coupling_is_first_order(reference, tmp_path):
    reference.tmp = tmp_path
    spps = np.array([16, 32, 64])
    errs = np.array([cosim_error(reference, n, ("master.mode='explicit'",)) for n in spps])
    order = -np.polyfit(np.log(spps), np.log(errs), 1)[0]
    print(f"\nexplicit Gauss-Seidel vs native: {errs}, observed order {order:.2f}")
    assert 0.7 < order < 1.5, (errs, order)


def test_point_engine_for_sweeps(system):
    s = load_scenario(QUICKSTART, backend="native")
    # full model: a shipped surrogate exists only for the parameters it was trained for
    case = {"damper_p.h_boss_mm": 0.25, "ersfd_damper.backend": "full"}
    eng = native_engine(s.data, {**case, "gear.speed_rpm": 6000.0})
    assert eng.period == pytest.approx(60 / (6000 * 47))
    _, Y, P = eng.advance(eng.system.equilibrium(), 2, 16, 2)
    assert Y.shape == (17, 16) and P.shape == (3, 16)
    np.testing.assert_array_equal(P[-1], Y[-1])
    assert eng.system.damper_p.params.h_boss == pytest.approx(0.25e-3)


def test_native_backend_run_folder(tmp_path):
    s = load_scenario(
        QUICKSTART, ["time.n_mesh_periods=2", "time.steps_per_mesh_period=16"], backend="native"
    )
    out = run_scenario(s, tmp_path / "nat", progress=False, figures=False)
    assert out.status == "complete"
    assert out.arrays["values"].shape == (33, len(s.outputs))


class _LinearDamper:
    """Stand-in damper with a numba evaluator (the hook the surrogate offers): F = -k x - c v."""

    def __init__(self, k: float, c: float) -> None:
        import numba

        self.data = np.array([k, c])

        @numba.njit
        def fn(x, y, vx, vy, d):
            return -d[0] * x - d[1] * vx, -d[0] * y - d[1] * vy

        self._fn = fn

    def forces(self, x, y, vx, vy):
        return self._fn(x, y, vx, vy, self.data)

    def numba_forces(self):
        return self._fn, self.data


class _NoHook:
    def __init__(self, d):
        self.forces = d.forces


@pytest.mark.slow
def test_compiled_path_equals_callback_path(system):
    from gearcosim.native import integrate_system

    dp, dg = _LinearDamper(2e7, 2e3), _LinearDamper(3e7, 1e3)
    compiled = CoupledSystem(system.pair, dp, dg)
    callback = CoupledSystem(system.pair, _NoHook(dp), _NoHook(dg))
    y0 = compiled.equilibrium() + np.concatenate([np.full(8, 1e-6), np.full(8, 1e-3)])
    dt = compiled.mesh_period / 64
    t1, y1, p1 = integrate_system(compiled, 0.0, y0, dt, 200, 4)
    t2, y2, p2 = integrate_system(callback, 0.0, y0, dt, 200, 4)
    assert (p1, p2) == ("compiled", "callback")
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_allclose(y1, y2, rtol=1e-10, atol=1e-12 * np.abs(y2).max())


@pytest.mark.parametrize(
    "sets", [[], ["gear.T_p=20.0", "gear.speed_rpm=7000.0"]], ids=["period-1", "chaotic"]
)
def test_the_shadow_trajectory_exponent_is_the_variational_one(sets) -> None:
    """Benettin's two-trajectory form (for systems whose loops have no variational equations: the
    elastic rings) against the compiled variational loop on the quickstart: measured 3e-7 relative at
    500 N m (period-1, lambda T < 0) and 7e-5 at 20 N m, 7000 rpm (chaotic, lambda T > 0)."""
    from gearcosim.native import simulate
    from gearcosim.native.engine import coupled_lyapunov, shadow_lyapunov

    s = load_scenario(REPO / "scenarios" / "quickstart.toml", sets, backend="native")
    system = CoupledSystem.from_scenario(s)[0]
    y0 = simulate(system, 300, 64).y_final
    t0 = 300 * system.mesh_period
    a = coupled_lyapunov(system, y0, 64, 64, t0)
    b = shadow_lyapunov(system, y0, 64, 64, t0)
    assert abs(b.lam - a.lam) <= 1e-3 * abs(a.lam)
