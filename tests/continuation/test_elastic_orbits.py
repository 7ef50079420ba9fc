"""Periodic orbits with the elastic ring: the rings' states in the shooting unknowns and the monodromy.

- the finite-difference monodromy (the elastic ring's path: forward differences of the return map)
  against the compiled variational one on the kinematic ring, multiplier by multiplier;
- an elastic-ring orbit (scenarios/continuation_elastic.toml, 80 states): its shooting residual, a long
  native run from it that stays on it, its multipliers inside the unit circle, and the leading one
  against the decay of a perturbed trajectory (the shadow of ``native.engine.shadow_lyapunov``);
- a short continuation over speed with ``ring = "elastic"``, and the refusals (the massless ring, an
  elastic ring on one journal only).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from gearcosim.native import simulate
from gearcosim.native.engine import shadow_lyapunov
from gearcosim.scenario import ScenarioError, load_scenario
from gearcosim.study.checks import TABLE_CHECKS as CHECKS
from gearcosim.study.continuation import ContinuationError, Shooting, continue_orbits, load_continuation
from gearcosim.study.continuation.driver import gear_model
from gearcosim.study.continuation.model import RING_FD_SCHEME, RING_FD_STEP
from gearcosim.study.continuation.storage import load_segments

REPO = Path(__file__).resolve().parents[2]
ELASTIC = "continuation_elastic.toml"
MU = 5000.0


def _model(name: str, *overrides: str):
    sc = load_scenario(REPO / "scenarios" / name, list(overrides), table_checks=CHECKS)
    spec = load_continuation(sc.data["continuation"])
    return gear_model(sc, spec), spec


def _orbit(model, mu: float, transient: int):
    y = model.advance(model.start_state(mu), mu, transient)
    sh = Shooting(model, 1, y / model.scales, 1e-4)
    ev, _ = sh.newton(y / model.scales, mu, 1e-9, 12)
    return sh, ev


def _sorted(w: np.ndarray) -> np.ndarray:
    return w[np.lexsort((w.imag, w.real, -np.round(np.abs(w), 9)))]


@pytest.fixture(scope="module")
def elastic():
    model, spec = _model(ELASTIC)
    sh, ev = _orbit(model, MU, 300)
    return model, spec, sh, ev


@pytest.mark.slow
def test_fd_monodromy_gives_the_variational_multipliers_on_the_kinematic_ring():
    model, _ = _model("continuation_h020.toml")
    sh, ev = _orbit(model, MU, 1000)
    D = model.scales
    B, Bp, _ = sh.reduction(MU)
    y = sh.y(ev.z)
    fd = model.fd_monodromy(y, MU, 1, RING_FD_STEP, RING_FD_SCHEME, base=ev.flow.y)
    w = np.linalg.eigvals(Bp @ (fd * D[None, :] / D[:, None]) @ B)
    exact = ev.multipliers
    # each tangent multiplier has an FD one within 1e-6 (pairing by nearest: the spectrum is simple)
    err = max(float(np.min(np.abs(w - m))) for m in exact)
    assert err < 1e-6, err
    assert abs(np.max(np.abs(w)) - np.max(np.abs(exact))) < 1e-7


@pytest.mark.slow
def test_an_elastic_ring_orbit_is_a_fixed_point_the_native_run_stays_on(elastic):
    model, _, sh, ev = elastic
    s = model.system(MU)
    assert model.n == s.n_state == 16 + 2 * 32 and ev.z.shape == (80,)
    assert float(np.max(np.abs(ev.G))) < 1e-9  # scaled: 1e-15 m in the ring's displacements
    y = sh.y(ev.z)
    run = simulate(s, 400, 128, y0=y, record_every=128)
    drift = np.max(np.abs((run.poincare_y - y) / model.scales), axis=0)
    # the native run takes its own sub-steps (1 here, as the model's): it stays on the orbit to rounding
    assert run.poincare_y.shape == (401, 80)
    assert float(np.max(drift)) < 1e-7, float(np.max(drift))
    # a stable period-1 orbit: every multiplier inside the unit circle
    assert ev.multipliers is not None and float(np.max(np.abs(ev.multipliers))) < 1.0
    assert len(ev.multipliers) == 78  # 80 states, the rigid rotation's pair left out


@pytest.mark.slow
def test_the_leading_multiplier_is_the_decay_of_a_shadow_trajectory(elastic):
    model, _, sh, ev = elastic
    s = model.system(MU)
    assert ev.A is not None and ev.multipliers is not None
    w, V = np.linalg.eig(ev.A)
    lead = int(np.argmax(np.abs(w)))
    assert abs(w[lead].imag) == 0.0  # real here (0.969)
    v = model.scales * (sh.reduction(MU)[0] @ V[:, lead].real)  # SI, off the rigid rotation
    ly = shadow_lyapunov(s, sh.y(ev.z), 32, 128, v0=v)
    expected = math.log(abs(w[lead]))
    assert abs(ly.lam * s.mesh_period - expected) < 1e-5 * abs(expected), (ly.lam * s.mesh_period, expected)
    # a generic offset decays no slower than the leading multiplier (to the non-normal transient)
    generic = shadow_lyapunov(s, sh.y(ev.z), 32, 128)
    assert generic.lam * s.mesh_period <= expected + 1e-3


@pytest.mark.slow
def test_a_short_continuation_over_speed_carries_the_rings(elastic, tmp_path):
    model, _, _, _ = elastic
    spec = load_continuation(
        {
            "parameter": "gear.speed_rpm",
            "range": [5000.0, 5080.0],
            "start": 5000.0,
            "directions": ["up"],
            "step": 40.0,
            "max_step": 40.0,
            "transient_periods": 100,
        }
    )
    out = continue_orbits(model, spec, tmp_path, progress=False)
    assert out["model"]["n_state"] == 80 and out["model"]["monodromy"].startswith("forward differences")
    points = load_segments(tmp_path)["p1_up"]["points"]
    assert points[-1]["value"] == pytest.approx(5080.0)
    assert all(len(p["z"]) == 80 and p["stable"] for p in points)
    assert out["coverage"] == pytest.approx(1.0) and not out["bifurcations"]


@pytest.mark.slow  # validation initialises the elastic dampers (several seconds each on the 2-core machine)
@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ("units.damper_p.parameters.ring_inertia=false", "units.damper_g.parameters.ring_inertia=false"),
            "ring_inertia = false (the massless elastic ring) is not continued",
        ),
        (
            ('units.damper_g.parameters.ring="kinematic"', 'units.damper_g.parameters.backend="surrogate"'),
            "an elastic ring on one journal only is not continued",
        ),
    ],
)
def test_what_the_elastic_continuation_refuses(overrides, message):
    """Refused in validation (the parameters), and by the model built without it (the systems)."""
    with pytest.raises(ScenarioError, match="units.damper_p.parameters: " + re.escape(message)):
        _model(ELASTIC, *overrides)
    sc = load_scenario(REPO / "scenarios" / ELASTIC, list(overrides))
    with pytest.raises(ContinuationError, match="continuation: " + re.escape(message)):
        gear_model(sc, load_continuation(sc.data["continuation"]))
