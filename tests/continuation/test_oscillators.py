"""Continuation against closed forms on small oscillators (the stand-in of tests/support/duffing_standin.py).

- forced hardening Duffing oscillator: the two folds of the primary resonance against the first-order
  harmonic balance in closed form (roots of a quintic), agreeing to the order of the terms it leaves
  out, and against the jumps of a brute-force sweep of the same oscillator;
- forced linear oscillator with a damping that changes sign: a Neimark-Sacker crossing at d = 0 exactly,
  with the multiplier exp(i sqrt(a) T);
- damped Mathieu-Duffing oscillator: the period-doubling of the trivial orbit at the closed-form
  threshold of the principal parametric resonance, the switch onto the period-2 branch, whose orbit
  a direct integration reproduces.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from duffing_standin import OscillatorOrbitModel
from gearcosim.analysis.floquet import crossing_multiplier, flip_test, fold_test, rk4_monodromy, torus_test
from gearcosim.analysis.measures import rk4_orbit
from gearcosim.study import load_sweep, run_sweep
from gearcosim.study.continuation import continue_orbits, load_continuation

#: Every test continues an orbit: the first in a process compiles the loops (~6 s).
pytestmark = pytest.mark.slow


def _spec(**kw):
    base = {"parameter": "x.w", "directions": ["up"], "max_period": 1, "transient_periods": 300}
    return load_continuation({**base, **kw})


def hb_folds(d: float, a: float, b: float, g: float) -> tuple[np.ndarray, np.ndarray]:
    """Folds (w, A) of the first-order harmonic balance of x'' + d x' + a x + b x^3 = g cos(w t).

    With x = A cos(w t - phi) and u = A^2: u (a - w^2 + 3/4 b u)^2 + d^2 w^2 u = g^2. The folds (where the
    response curve has a vertical tangent, dF/du = 0) are the positive roots of
    0.75 b d^2 u^5 + a d^2 u^4 - g^2 u^3 + d^2 g^2 / (1.5 b) u^2 + g^4 / (2.25 b^2) = 0, and there
    w^2 = a + 3/4 b u + g^2 / (1.5 b u^2).
    """
    r = np.roots([0.75 * b * d**2, a * d**2, -(g**2), d**2 * g**2 / (1.5 * b), 0.0, g**4 / (2.25 * b**2)])
    u = np.sort(r[(np.abs(r.imag) <= 1e-12 * np.abs(r)) & (r.real > 0)].real)
    return np.sqrt(a + 0.75 * b * u + g**2 / (1.5 * b * u**2)), np.sqrt(u)


def test_test_functions_change_sign_only_at_their_crossing():
    inside = np.array([0.5, -0.3, 0.2 + 0.4j, 0.2 - 0.4j])
    assert fold_test(inside) > 0 and flip_test(inside) > 0
    ns_sign = np.sign(torus_test(inside))
    # a real multiplier through +1 flips the fold test only
    out = np.array([1.2, -0.3, 0.2 + 0.4j, 0.2 - 0.4j])
    assert (
        fold_test(out) < 0 and flip_test(out) > 0 and np.sign(torus_test(out)) == np.sign(torus_test(inside))
    )
    # through -1: the flip test only
    pd = np.array([0.5, -1.2, 0.2 + 0.4j, 0.2 - 0.4j])
    assert fold_test(pd) > 0 and flip_test(pd) < 0 and np.sign(torus_test(pd)) == ns_sign
    # a complex pair through the unit circle: the torus test only
    ns = np.array([0.5, -0.3, 0.6 + 0.9j, 0.6 - 0.9j])
    assert fold_test(ns) > 0 and flip_test(ns) > 0 and np.sign(torus_test(ns)) == -ns_sign
    # a complex pair out while two real ones turn into a pair inside: the torus test still sees it
    before = np.array([-0.575 + 0.808j, -0.575 - 0.808j, -0.899, -0.894, 0.3])
    after = np.array([-0.543 + 0.851j, -0.543 - 0.851j, -0.897 + 0.028j, -0.897 - 0.028j, 0.3])
    assert np.sign(torus_test(before)) != np.sign(torus_test(after))
    assert np.sign(torus_test(np.array([-0.899, -0.894, 0.3]))) == np.sign(
        torus_test(np.array([-0.897 + 0.028j, -0.897 - 0.028j, 0.3]))
    )
    # two real multipliers colliding into a complex pair on the same side of -1: no flip
    assert np.sign(flip_test(np.array([-0.7, -0.8]))) == np.sign(
        flip_test(np.array([-0.75 + 0.1j, -0.75 - 0.1j]))
    )
    assert crossing_multiplier(pd, "period-doubling") == -1.2
    assert crossing_multiplier(ns, "neimark-sacker") == 0.6 + 0.9j


@pytest.mark.slow
def test_rk4_monodromy_is_the_derivative_of_the_rk4_map():
    model = OscillatorOrbitModel("w", d=0.1, b=0.3, g=0.4)
    p = model.params(1.2)
    y0 = np.array([0.3, -0.2])
    dt = model.period(1.2) / 128
    ys, Phi = rk4_monodromy(model.rhs, model.jac, y0, 0.0, dt, 128, p)
    _, Y = rk4_orbit(model.rhs, y0, 0.0, dt, 128, 1, p)
    np.testing.assert_array_equal(ys[-1], Y[-1])
    h = 1e-6
    fd = np.column_stack(
        [
            (
                rk4_orbit(model.rhs, y0 + e, 0.0, dt, 128, 128, p)[1][-1]
                - rk4_orbit(model.rhs, y0 - e, 0.0, dt, 128, 128, p)[1][-1]
            )
            / (2 * h)
            for e in np.eye(2) * h
        ]
    )
    np.testing.assert_allclose(Phi, fd, rtol=0, atol=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("g", [0.02, 0.01])
def test_duffing_folds_match_the_harmonic_balance(tmp_path, g):
    d, a, b = 0.01, 1.0, 0.1
    w_hb, A_hb = hb_folds(d, a, b, g)
    assert w_hb.size == 2  # a hysteresis band at this forcing
    model = OscillatorOrbitModel("w", d=d, a=a, b=b, g=g)
    out = continue_orbits(model, _spec(range=[0.8, 1.4], step=0.01, max_step=0.02), tmp_path, progress=False)
    folds = sorted((f for f in out["bifurcations"] if f["type"] == "fold"), key=lambda f: f["value"])
    assert [f["smooth"] for f in folds] == [True, True]
    assert [f["multiplier"][1] for f in folds] == [0.0, 0.0]
    assert all(abs(f["multiplier"][0] - 1.0) < 1e-6 for f in folds)
    w = np.array([f["value"] for f in folds])
    amp = np.array([0.5 * f["ptp"] for f in folds])
    # first-order harmonic balance leaves out O((b A^2 / a)^2) of the frequency: the second-order
    # Lindstedt-Poincare backbone differs from it by 3/256 (b A^2 / a)^2
    order = 3.0 / 256.0 * (b * A_hb**2 / a) ** 2
    assert np.all(np.abs(w / w_hb - 1) <= 2 * order + 1e-6), (w, w_hb, order)
    np.testing.assert_allclose(amp, A_hb, rtol=0.02)  # the third harmonic: ~ b A^2 / 32 of A
    assert out["coverage"] == pytest.approx(1.0)
    assert out["points"][0]["stable"] and out["points"][-1]["stable"]


@pytest.mark.slow
def test_duffing_folds_sit_at_the_jumps_of_a_brute_force_sweep(tmp_path):
    """Up and down sweeps of the stand-in point function jump where the continuation finds the folds."""
    d, b, g = 0.1, 0.3, 0.4  # the stand-in's defaults: hysteresis for w in about (1.25, 1.6)
    step = 0.025
    values = {"start": 1.0, "stop": 1.8, "step": step}
    an = {
        "transient_periods": 300,
        "max_transient_periods": 300,
        "record_periods": 128,
        "settle_block": 16,
        "lyapunov_periods": 0,
        "k_max": 4,
        "steps_per_period": 64,
        "record_every": 4,
        "orbit_periods": 2,
        "poincare_coords": [0, 1],
    }
    spec = load_sweep(
        {"parameter": "w", "values": values, "point": "duffing_standin:duffing_point", "analysis": an}
    )
    run_sweep(spec, tmp_path / "sweep", executor="serial", progress=False)
    import csv

    rows = list(csv.DictReader(open(tmp_path / "sweep" / "index.csv")))

    def jump(direction):
        r = sorted((float(x["value"]), float(x["ptp0"])) for x in rows if x["direction"] == direction)
        ratios = [(max(p1, p0) / min(p1, p0), v0, v1) for (v0, p0), (v1, p1) in itertools.pairwise(r)]
        big = max(ratios)
        assert big[0] > 2
        return big[1], big[2]

    up, down = jump("up"), jump("down")
    model = OscillatorOrbitModel("w", d=d, b=b, g=g)
    out = continue_orbits(
        model, _spec(range=[1.0, 1.8], step=0.02, max_step=0.05), tmp_path / "cont", progress=False
    )
    folds = sorted(f["value"] for f in out["bifurcations"] if f["type"] == "fold")
    assert len(folds) == 2
    low, high = folds
    # the up sweep rides the resonant branch to its fold, the down sweep the small one to the other
    assert up[0] - step <= high <= up[1] + step, (high, up)
    assert down[0] - step <= low <= down[1] + step, (low, down)


def test_neimark_sacker_where_the_damping_changes_sign(tmp_path):
    """x'' + d x' + x = g cos(w t): multipliers exp((-d/2 +- i sqrt(1 - d^2/4)) T), |mu| = 1 at d = 0."""
    w = 1.3
    T = 2 * np.pi / w
    model = OscillatorOrbitModel("d", a=1.0, b=0.0, g=0.2, w=w)
    spec = load_continuation(
        {
            "parameter": "x.d",
            "range": [-0.05, 0.05],
            "start": 0.05,
            "directions": ["down"],
            "step": 0.01,
            "max_step": 0.02,
            "transient_periods": 600,
            "max_period": 1,
        }
    )
    out = continue_orbits(model, spec, tmp_path, progress=False)
    ns = [f for f in out["bifurcations"] if f["type"] == "neimark-sacker"]
    assert len(ns) == 1 and ns[0]["smooth"]
    assert abs(ns[0]["value"]) < 1e-7
    mu = complex(*ns[0]["multiplier"])
    assert abs(mu - np.exp(1j * T)) < 1e-6 or abs(mu - np.exp(-1j * T)) < 1e-6
    assert out["points"][0]["stable"] and not out["points"][-1]["stable"]
    assert not [f for f in out["bifurcations"] if f["type"] != "neimark-sacker"]


def test_period_doubling_of_the_mathieu_duffing_oscillator_and_its_period_2_branch(tmp_path):
    """x'' + d x' + (1 + h cos 2t) x + b x^3 = 0: x = 0 loses stability by period-doubling at h ~ 2 d
    (first-order averaging of the principal parametric resonance, error O(h^2)); beyond it a stable
    period-2 orbit (b > 0: supercritical) that a direct integration settles onto."""
    d, b = 0.05, 1.0
    model = OscillatorOrbitModel("h", a=1.0, b=b, g=0.0, w=2.0, d=d)
    spec = load_continuation(
        {
            "parameter": "x.h",
            "range": [0.0, 0.2],
            "start": 0.0,
            "directions": ["up"],
            "step": 0.01,
            "max_step": 0.02,
            "transient_periods": 0,
            "max_period": 2,
        }
    )
    out = continue_orbits(model, spec, tmp_path, progress=False)
    pd = [f for f in out["bifurcations"] if f["type"] == "period-doubling" and f["period"] == 1]
    assert len(pd) == 1 and pd[0]["smooth"]
    h_c = pd[0]["value"]
    assert h_c == pytest.approx(2 * d, rel=0.02)
    # exact threshold: the linear Mathieu monodromy there has a multiplier -1
    _, Phi = rk4_monodromy(model.rhs, model.jac, np.zeros(2), 0.0, np.pi / 128, 128, model.params(h_c))
    assert np.min(np.abs(np.linalg.eigvals(Phi) + 1)) < 1e-7
    seg2 = [s for s in out["segments"] if s["period"] == 2]
    assert len(seg2) == 1 and seg2[0]["n_points"] > 3
    p2 = [p for p in out["points"] if p["period"] == 2 and p["stable"] and p["value"] > h_c + 0.02]
    assert p2, "a stable period-2 orbit beyond the period-doubling"
    pt = p2[len(p2) // 2]
    x1, x2 = pt["poincare"]
    assert abs(x1 - x2) > 1e-3  # a genuine period-2 orbit
    # brute force: from a nearby state, the sections settle onto the same two values
    y = np.array([x1 + 0.05, 0.0])
    Y = rk4_orbit(model.rhs, y, 0.0, np.pi / 128, 128 * 4000, 128, model.params(pt["value"]))[1]
    last = Y[-4:, 0]
    assert min(abs(last[-1] - x1), abs(last[-1] - x2)) < 1e-6
    assert abs(last[-1] - last[-2]) == pytest.approx(abs(x1 - x2), rel=1e-4)
