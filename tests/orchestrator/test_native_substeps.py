"""The native engine sub-steps a step as the gear FMU does (``n_substeps`` RK4 steps of ``h / n``), and
both take the stability limit from one place (``GearPair.substep_refusal``)."""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest
from gearcosim.builtin import load_slave_class
from gearcosim.native import CoupledSystem, integrate_system
from gearcosim.run import run_scenario
from gearcosim.run.backends import NativeBackend
from gearcosim.scenario import load_scenario

QUICKSTART = Path(__file__).resolve().parents[2] / "scenarios" / "quickstart.toml"
#: Constant journal forces (N): pinion, gear.
F_P, F_G = (120.0, -80.0), (-60.0, 40.0)
#: A communication step of the quickstart (1/32 mesh period at 5000 rpm and 47 teeth: 8 us).
STEP = 1.0 / (5000.0 / 60.0 * 47) / 32


@numba.njit(cache=False)
def _constant_force(x, y, vx, vy, data):
    return data[0], data[1]


class _ConstantDamper:
    """A damper with a constant force, compiled (``numba_forces``) or not."""

    def __init__(self, force: tuple[float, float], compiled: bool) -> None:
        self.force = np.array(force, dtype=float)
        if compiled:
            self.numba_forces = lambda: (_constant_force, self.force)

    def forces(self, x: float, y: float, vx: float, vy: float) -> tuple[float, float]:
        return float(self.force[0]), float(self.force[1])


def _gear_fmu_run(n_substeps: int, dt: float, n_steps: int):
    """The gear slave (the FMU's code, in-process) stepped with the constant forces as inputs."""
    g = load_slave_class("gear_8dof")(instance_name="gear")
    g.n_substeps = n_substeps
    g.Fpx, g.Fpy = F_P
    g.Fgx, g.Fgy = F_G
    g.setup_experiment(0.0)
    g.enter_initialization_mode()
    g.exit_initialization_mode()
    y0 = g._y.copy()
    for m in range(n_steps):
        assert g.do_step(m * dt, dt), [x.msg for x in g.log_queue]
    return g, y0, g._y.copy()


@pytest.mark.slow
@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "callback"])
@pytest.mark.parametrize("n_substeps", [1, 4])
def test_native_sub_steps_are_the_gear_fmus(n_substeps, compiled):
    dt, n_steps = STEP, 24
    g, y0, y_fmu = _gear_fmu_run(n_substeps, dt, n_steps)
    system = CoupledSystem(g.kernel(), _ConstantDamper(F_P, compiled), _ConstantDamper(F_G, compiled))
    t, y, path = integrate_system(system, 0.0, y0, dt, n_steps, 1, n_substeps)
    assert path == ("compiled" if compiled else "callback") and len(t) == n_steps + 1
    scale = np.maximum(np.abs(y_fmu), 1e-300)
    assert np.max(np.abs(y[-1] - y_fmu) / scale) < 1e-9  # the same sub-steps: equal to rounding
    if n_substeps > 1:  # and not the one-step result
        _, _, y_one = _gear_fmu_run(1, dt, n_steps)
        assert np.max(np.abs(y_one - y_fmu) / scale) > 1e-6


def test_one_stability_limit_for_the_fmu_and_the_native_engine():
    g, _, _ = _gear_fmu_run(1, STEP, 1)
    pair = g.kernel()
    stable, recommended = pair.rk4_step_limits()
    assert stable == pytest.approx(6.668e-5, rel=1e-3) and recommended < stable
    assert pair.substep_refusal(0.9 * stable, 1) is None
    message = pair.substep_refusal(2 * stable, 1)
    assert "beyond the stability limit" in message and "raise n_substeps to at least" in message
    assert pair.substep_refusal(2 * stable, 2) is None  # the limit is on the sub-step
    g.n_substeps = 1
    assert not g.do_step(STEP, 2 * stable)  # the FMU refuses with the same words
    assert any(message in m.msg for m in g.log_queue)


def test_native_backend_with_substeps_on_differs_from_one_step(tmp_path, monkeypatch):
    """The native backend takes ``gear.n_substeps`` (``NativeBackend.HONOURS_SUBSTEPS``): n = 1 and
    n = 4 differ, and n = 4 on 16 steps per mesh period is n = 1 on 64."""
    monkeypatch.setattr(NativeBackend, "HONOURS_SUBSTEPS", True)
    runs = {}
    for name, spp, n in (("n1", 16, 1), ("n4", 16, 4), ("fine", 64, 1)):
        sets = ["time.n_mesh_periods=3", f"time.steps_per_mesh_period={spp}", f"gear.n_substeps={n}"]
        o = run_scenario(load_scenario(QUICKSTART, sets, backend="native"), tmp_path / name, figures=False)
        assert o.status == "complete", o.message
        runs[name] = np.genfromtxt(tmp_path / name / "timeseries.csv", delimiter=",", skip_header=1)
    x = 1  # gear.x_p
    assert not np.allclose(runs["n1"][:, x], runs["n4"][:, x], rtol=1e-9, atol=0)
    fine = runs["fine"][::4]
    np.testing.assert_allclose(runs["n4"][:, x], fine[:, x], rtol=1e-9, atol=1e-18)
