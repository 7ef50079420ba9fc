"""The elastic ring in runs: the damper with state in the block iteration (rollback) and in the native
engine (its ring state appended to the ODE), against each other, and the scenario's refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from gearcosim.native import CoupledSystem
from gearcosim.run import run_scenario
from gearcosim.scenario import ScenarioError, load_scenario

REPO = Path(__file__).resolve().parents[2]
ELASTIC = REPO / "scenarios" / "quickstart_series.toml"
BOTH = ("damper_p", "damper_g")


def _both(key: str, value: str) -> list[str]:
    return [f"{u}.{key}={value}" for u in BOTH]


@pytest.fixture(scope="module")
def system() -> CoupledSystem:
    s = load_scenario(ELASTIC, backend="native")
    return CoupledSystem.from_scenario(s)[0]


def test_the_native_state_carries_both_rings(system) -> None:
    assert system.has_state and system.n_gear == 24
    n_ring = system.damper_p.n_state
    assert n_ring == 2 * system.damper_p.n_nodes  # displacements and velocities (the ring's mass)
    assert system.ring_p == slice(24, 24 + n_ring) and system.ring_g == slice(24 + n_ring, 24 + 2 * n_ring)
    assert system.n_state == 24 + 2 * n_ring
    assert system.compiled_dampers() is None  # no force-only evaluator: the rings' loop instead
    packs = system.compiled_rings()
    assert packs is not None and packs[0] is system.damper_p.packed()


def test_the_compiled_ring_loop_is_the_callback_rk4(system) -> None:
    """The compiled loop of gear and rings (ersfd.ring_nb) integrates what the Python rhs does: the same
    RK4 to rounding, forces recorded at the states."""
    from gearcosim.native.loops import integrate_with_forces
    from gearpair.integrate import rk4

    rng = np.random.default_rng(5)
    y0 = system.equilibrium()
    for idx in (system.journal_p, system.journal_g):
        y0[list(idx)] += [2e-6, -1e-6, 0.01, 0.02] * rng.uniform(0.5, 1.5, 4)
    h = system.mesh_period / 256
    t, y, F, path = integrate_with_forces(system, 0.0, y0, h, 40, 4)
    assert path == "compiled"
    tc, yc = rk4(system.rhs, 0.0, y0, h, 40, 4)
    np.testing.assert_allclose(t, tc, rtol=1e-14)
    scale = np.abs(yc).max(axis=0) + 1e-300
    assert (np.abs(y - yc) / scale).max() < 1e-11
    np.testing.assert_allclose(
        F, [system.forces(ti, yi) for ti, yi in zip(t, y, strict=True)], rtol=1e-10, atol=1e-9
    )


def test_a_contact_in_the_compiled_ring_loop_raises_the_rings_own_error(system) -> None:
    """The compiled kernel stops at a closing film with a fixed message; the loop re-runs the steps in
    Python, which raise the ring's ContactError with its numbers."""
    from ersfd import ContactError
    from gearcosim.native.loops import integrate_with_forces

    y0 = system.equilibrium()
    y0[system.journal_p[0]] = 0.995 * system.damper_p.params.c1
    with pytest.raises(ContactError, match=r"eps = e/c1 = 0\.995"):
        integrate_with_forces(system, 0.0, y0, system.mesh_period / 256, 2)


def test_the_equilibrium_puts_each_ring_at_rest_where_its_journal_is(system) -> None:
    y = system.equilibrium()
    for damper, idx, ring in ((system.damper_p, system.journal_p, system.ring_p),):
        np.testing.assert_array_equal(y[ring], damper.static_ring(y[idx[0]], y[idx[1]]))
    rate = system.rhs(0.0, y)
    # at rest on the centre (the static offset) the rings stay put: zero velocity, an acceleration of
    # the static solve's rounding (the ring's own scale K c / m is ~7e3 m/s^2)
    n = system.damper_p.n_nodes
    for ring in (system.ring_p, system.ring_g):
        assert np.abs(rate[ring][:n]).max() == 0.0
        assert np.abs(rate[ring][n:]).max() < 1e-6


def test_rhs_is_the_pair_with_the_ring_forces_and_the_rings_own_rates(system) -> None:
    rng = np.random.default_rng(3)
    y = system.equilibrium()
    for body in ("p", "g"):
        idx = getattr(system, f"journal_{body}")
        y[list(idx)] = [3e-5, -2e-5, 0.04, -0.03] * rng.uniform(0.5, 1.5, 4)
    rp = system.damper_p.rate(*y[list(system.journal_p)], y[system.ring_p], linearise=False)
    rg = system.damper_g.rate(*y[list(system.journal_g)], y[system.ring_g], linearise=False)
    F = np.array([rp.result.Fx, rp.result.Fy, rg.result.Fx, rg.result.Fy])
    assert np.abs(F).max() > 1.0  # the films and the contacts carry something here
    out = system.rhs(0.0, y)
    np.testing.assert_array_equal(out[:24], system.pair.rhs(0.0, y[:24], F))
    np.testing.assert_array_equal(out[system.ring_p], rp.state_rate)
    np.testing.assert_array_equal(out[system.ring_g], rg.state_rate)
    np.testing.assert_array_equal(system.forces(0.0, y), F)


def test_the_default_ring_fits_the_native_rk4_step_and_the_massless_ring_is_refused(system) -> None:
    h = system.mesh_period / 64 / 4  # the scenario's communication step over gear.n_substeps
    assert system.ring_step_refusal(h) is None
    rate = system.damper_p.fastest_rate()
    assert h * rate < system.RING_RK4_LIMIT and 32 * h * rate > system.RING_RK4_LIMIT  # it binds
    s = load_scenario(ELASTIC, _both("ring_inertia", "false"), backend="native")
    massless = CoupledSystem.from_scenario(s)[0]
    msg = massless.ring_step_refusal(h)
    assert msg is not None and "too stiff for explicit RK4" in msg and "ring_inertia = false" in msg


@pytest.mark.fmu  # validation describes the damper FMU (built on first use after a change of its sources)
@pytest.mark.parametrize(
    ("extra", "key", "words"),
    [
        (_both("memoryless", "true"), "units.damper_p.memoryless", "has state"),
        (_both("backend", "surrogate"), "units.damper_p.parameters.backend", "no surrogate"),
        (_both("film", "pi"), "units.damper_g.parameters.film", "allowed: '2pi'"),
    ],
)
def test_the_scenario_refuses_what_the_elastic_ring_cannot_do(extra, key, words) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(ELASTIC, extra)
    assert key in str(err.value) and words in str(err.value)


@pytest.mark.fmu  # validated through the built-in FMUs (built on first use in a session)
def test_the_elastic_damper_takes_part_in_the_rollback() -> None:
    s = load_scenario(ELASTIC)
    assert not s.units["damper_p"].memoryless and not s.units["damper_g"].memoryless
    kinematic = load_scenario(REPO / "scenarios" / "quickstart_series_kinematic.toml")
    assert kinematic.units["damper_p"].memoryless  # the kinematic ring stays memoryless


def _open(folder: Path) -> xr.Dataset:
    with xr.open_dataset(folder / "timeseries.nc", engine="h5netcdf") as ds:
        return ds.load()


@pytest.mark.slow
def test_cosimulation_with_the_elastic_ring_converges_and_agrees_with_the_native_engine(tmp_path) -> None:
    """Two mesh periods from the centre: every step converges (on_nonconvergence = "error"), and the
    block iteration (the damper's own ring steps, rollback) and the monolithic RK4 of the whole state
    agree; the recorded ring deflections too (20 periods: within 0.34 % of each body's p-p, docs)."""
    got = {}
    for backend in ("inprocess", "native"):
        s = load_scenario(ELASTIC, ["time.n_mesh_periods=2"], backend=backend)
        r = run_scenario(s, tmp_path / backend, progress=False, figures=False)
        assert r.status == "complete", r.manifest
        got[backend] = _open(r.folder)
    co, nat = got["inprocess"], got["native"]
    np.testing.assert_allclose(co["time"].values, nat["time"].values, rtol=1e-12)
    # measured: bodies and journals 0.04-0.15 %, the damper force and the ring 0.8-0.9 % (its ~30 kHz
    # boss-contact modes, which the 4 us coupling step resolves less well than the gear's motion)
    for v, tol in (
        ("gear.x_p", 5e-3),
        ("gear.y_p", 5e-3),
        ("gear.yj_p", 5e-3),
        ("gear.xj_g", 5e-3),
        ("damper_p.Fy", 0.02),
        ("damper_g.ring_in_0", 0.02),
    ):
        a, b = nat[v].values, co[v].values
        assert np.ptp(a) > 0, v
        assert np.abs(a - b).max() <= tol * np.ptp(a), (v, np.abs(a - b).max() / np.ptp(a))


def test_a_native_blow_up_near_contact_names_the_rings_stiffness() -> None:
    """A chunk that blows up after a state with a journal at eps 0.9 (where the films make the ring
    stiff): the message gives the ring's rate against the RK4 step, not only the gear's limit."""
    from gearcosim.run.backends import NativeBackend

    backend = NativeBackend(load_scenario(ELASTIC, backend="native"))
    backend.setup()
    y0 = backend.system.equilibrium()
    y0[backend.system.journal_p[0]] = 0.9 * 2e-4
    t = np.array([0.0, 4e-6])
    y = np.vstack([y0, np.full_like(y0, np.nan)])
    t_c, _, message = backend._check_blow_up(t, y)
    assert len(t_c) == 1 and message is not None
    assert "blew up" in message and "too stiff for explicit RK4 steps" in message


def test_the_native_engine_divides_each_step_for_the_rings() -> None:
    """At 1000 rpm a 64th of a mesh period (20 us) is 6x what the rings' RK4 allows: the sweep's engine
    takes each step in the sub-steps :meth:`CoupledSystem.ring_substeps` gives, and stays finite."""
    from gearcosim.native import NativeEngine

    s = load_scenario(ELASTIC, ["gear.speed_rpm=1000.0"], backend="native")
    system = CoupledSystem.from_scenario(s)[0]
    engine = NativeEngine(system)
    y0 = system.equilibrium()
    h = system.mesh_period / 64
    n_sub = system.ring_substeps(h, y0)
    rate = max(system.damper_p.fastest_rate(0.0, 0.0), system.damper_g.fastest_rate(0.0, 0.0))
    assert n_sub >= 1.5 * h * rate / system.RING_RK4_LIMIT >= 5
    assert system.ring_step_refusal(h / n_sub, y0) is None
    t, Y, P = engine.advance(y0, 1, 64, 8)
    assert engine.substeps == n_sub and len(t) == 9 and len(P) == 2
    assert np.isfinite(Y).all()


def test_a_sweep_takes_the_ring_with_its_mass_only() -> None:
    import gearcosim

    study = REPO / "scenarios" / "paper_boss_thickness_elastic.toml"
    assert gearcosim.load_scenario(study).sweep is not None  # with the [sweep] table's checks
    with pytest.raises(ScenarioError, match=r"ring_inertia = false .*damper_p"):
        gearcosim.load_scenario(study, set={"damper_p.ring_inertia": False})


@pytest.mark.slow
def test_the_lyapunov_exponent_of_the_rings_system_by_a_shadow_trajectory(system) -> None:
    """The compiled loops have no variational equations with the ring's state: the exponent is the
    shadow trajectory's (two RK4 runs a mesh period); on the series point's settled orbit at 5000 rpm
    it is negative (measured lambda T = -0.08 at 7000 rpm over 32 periods)."""
    from gearcosim.native import simulate
    from gearcosim.native.engine import coupled_lyapunov

    y0 = simulate(system, 60, 64).y_final
    r = coupled_lyapunov(system, y0, 24, 64, 60 * system.mesh_period)
    assert np.isfinite(r.lam) and r.lam < 0
