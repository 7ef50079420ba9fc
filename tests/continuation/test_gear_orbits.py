"""Periodic orbits of the coupled gear-damper system: monodromy, multipliers, branch against brute force.

- the compiled tangent integration (16 tangent rows through the RK4 stages of the state) against central
  differences of the return map, at 500 N m and at the light load where the teeth separate twice a
  mesh period (the switching located inside the steps), and its state against the state loop;
- the Floquet multipliers against the largest Lyapunov exponent of the same orbit
  (``log|mu_max| = lambda T``, Benettin with the rigid rotation projected out);
- a continued branch against brute-force points of the same system (transient, record, peak-to-peak).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gearcosim.native import NativeEngine, coupled_lyapunov
from gearcosim.native.loops import integrate_with_forces, tangent_flow
from gearcosim.scenario import load_scenario
from gearcosim.study import AnalysisSettings, steady_point, sweep_problems
from gearcosim.study.continuation import Shooting, continuation_problems, continue_orbits, load_continuation
from gearcosim.study.continuation.driver import gear_model
from gearcosim.study.continuation.storage import load_segments

REPO = Path(__file__).resolve().parents[2]
CHECKS = {"sweep": sweep_problems, "continuation": continuation_problems}


def _model(name: str, *overrides: str):
    sc = load_scenario(REPO / "scenarios" / name, list(overrides), table_checks=CHECKS)
    spec = load_continuation(sc.data["continuation"])
    return gear_model(sc, spec), spec


@pytest.fixture(scope="module")
def h020():
    return _model("continuation_h020.toml")


@pytest.fixture(scope="module")
def light():
    return _model("continuation_light_load.toml")


def _orbit(model, mu, transient=1000):
    y = model.advance(model.start_state(mu), mu, transient)
    sh = Shooting(model, 1, y / model.scales, 1e-4)
    ev, _ = sh.newton(y / model.scales, mu, 1e-9, 12)
    return sh, ev


@pytest.mark.slow
def test_plain_tangent_flow_integrates_the_state_bit_for_bit_as_the_state_loop(h020):
    model, _ = h020
    s = model.system(3000.0)
    y0 = s.equilibrium()
    dt = s.mesh_period / 128
    ys, V, n = tangent_flow(s, 0.0, y0, np.eye(16), dt, 256, locate_switches=False)
    _, Y, _, _ = integrate_with_forces(s, 0.0, y0, dt, 256)
    np.testing.assert_array_equal(ys, Y)
    assert n == 0 and V.shape == (16, 16)
    # with nothing to locate (the teeth stay in contact at 500 N m) the located integration is the same
    ys2, V2, n2 = tangent_flow(s, 0.0, y0, np.eye(16), dt, 256, locate_switches=True)
    assert n2 == 0
    np.testing.assert_array_equal(ys2, Y)
    np.testing.assert_array_equal(V2, V)


@pytest.mark.slow
@pytest.mark.parametrize(("case", "mu", "switches"), [("h020", 5000.0, 0), ("light", 2100.0, 2)])
def test_monodromy_matches_finite_differences_of_the_return_map(h020, light, case, mu, switches):
    model, _ = h020 if case == "h020" else light
    sh, ev = _orbit(model, mu)
    s = model.system(mu)
    _, _, n = tangent_flow(s, 0.0, sh.y(ev.z), np.zeros((0, 16)), s.mesh_period / 128, 128, True)
    assert n == switches  # light load: the teeth separate and close again every mesh period
    D = model.scales
    Phi = ev.flow.Phi * D[None, :] / D[:, None]  # scaled: every entry of order one
    errors = []
    for h in (1e-5, 1e-6):
        fd = model.fd_monodromy(sh.y(ev.z), mu, 1, step=h) * D[None, :] / D[:, None]
        errors.append(np.max(np.abs(fd - Phi)) / np.max(np.abs(Phi)))
    # central differences: truncation ~h^2, then the damper's forward difference in the tangent (~4e-7)
    assert errors[-1] < 1e-6, errors
    assert errors[0] < 5e-6, errors


@pytest.mark.slow
@pytest.mark.parametrize(("case", "mu"), [("h020", 5000.0), ("light", 2100.0)])
def test_multipliers_match_the_largest_lyapunov_exponent(h020, light, case, mu):
    """On a stable orbit the Benettin exponent is log|mu_max| per mesh period."""
    model, _ = h020 if case == "h020" else light
    sh, ev = _orbit(model, mu)
    s = model.system(mu)
    ly = coupled_lyapunov(s, sh.y(ev.z), 512, 128)
    lam_T = ly.lam * s.mesh_period
    expected = float(np.log(np.abs(ev.multipliers[0])))
    # light load: Benettin runs plain RK4 (the switch inside a step), the monodromy the located one
    tol = max(3 * ly.err * s.mesh_period, 2e-3 if case == "h020" else 5e-3)
    assert abs(lam_T - expected) <= tol, (lam_T, expected, ly.err * s.mesh_period)


@pytest.mark.slow
def test_branch_peak_to_peak_matches_brute_force_points(h020, tmp_path):
    """500 N m, 4000-4400 rpm: the branch is stable and its peak-to-peak is the one a brute-force point
    (500 transient + 512 recorded mesh periods of the same system) settles on."""
    model, _ = h020
    spec = load_continuation(
        {
            "parameter": "gear.speed_rpm",
            "range": [4000.0, 4400.0],
            "start": 4000.0,
            "directions": ["up"],
            "step": 50.0,
            "max_step": 100.0,
            "transient_periods": 500,
        }
    )
    out = continue_orbits(model, spec, tmp_path, progress=False)
    assert out["coverage"] == pytest.approx(1.0)
    assert all(p["stable"] for p in out["points"]) and not out["bifurcations"]
    a = AnalysisSettings(
        transient_periods=500,
        max_transient_periods=500,
        record_periods=512,
        lyapunov_periods=0,
        steps_per_period=128,
        record_every=1,
    )
    points = load_segments(tmp_path)["p1_up"]["points"]
    for mu in (4000.0, 4200.0, 4400.0):
        eng = NativeEngine(model.system(mu))
        bf = steady_point(eng, eng.system.equilibrium(), a)["scalars"]
        assert bf["label"] == "period-1"
        near = np.asarray(min(points, key=lambda p: abs(p["value"] - mu))["z"])
        ev, _ = Shooting(model, 1, near, 1e-4).newton(near, mu, 1e-9, 12)
        assert float(np.ptp(ev.flow.samples)) == pytest.approx(bf["ptp"][0], rel=1e-5)
