"""Master algorithm on toy linear units with closed-form / monolithic references.

System A (memoryless follower): a 2-D mass on springs (leader) + a linear spring-damper bearing
(follower): m x'' = -(kx + k) x - c x', closed form per axis.
System B (follower with state): the same leader tied to a second mass by a spring-damper; monolithic
reference by the matrix exponential of the 8-state linear system.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from gearcosim.cosim import FmuUnit, InProcessUnit
from gearcosim.cosim.master import Connection, Master, MasterSettings, NonConvergenceError
from orch_toys import load_slave_class

LEADER_P = {"m": 1.0, "kx": 400.0, "ky": 900.0, "x0": 1e-3, "y0": 0.0, "vx0": 0.0, "vy0": 0.05, "n_sub": 8}
BEARING_P = {"k": 300.0, "c": 2.0}
COUPLED_P = {"m2": 0.5, "k2": 300.0, "kc": 200.0, "cc": 0.8, "x20": -5e-4, "y20": 2e-4}
MOTION = ("x", "y", "vx", "vy")


def connections(follower: str = "b") -> list[Connection]:
    conns = [Connection(f"a.{v}", f"{follower}.{v}") for v in MOTION]
    conns += [Connection(f"{follower}.Fx", "a.Fx"), Connection(f"{follower}.Fy", "a.Fy")]
    return conns


def damped_closed_form(m, k, c, x0, v0, t):
    """x(t) of m x'' + c x' + k x = 0 (under-damped)."""
    wn = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    a = x0
    b = (v0 + zeta * wn * x0) / wd
    return np.exp(-zeta * wn * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))


def run_bearing(h, settings, t_end=0.3, backend="inprocess", fmus=None):
    if backend == "inprocess":
        a = InProcessUnit("a", load_slave_class("GcsToyMass"))
        b = InProcessUnit("b", load_slave_class("LinearBearing"), memoryless=True)
    else:
        a = FmuUnit("a", fmus["GcsToyMass"])
        b = FmuUnit("b", fmus["LinearBearing"], memoryless=True)
    master = Master([a, b], connections(), settings, record=["a.x", "a.y", "b.Fx"])
    master.initialize(0.0, t_end, {"a": LEADER_P, "b": BEARING_P})
    rec = master.run(t_end, h)
    master.terminate()
    return rec.as_arrays(), rec


def bearing_error(h, settings):
    arr, _ = run_bearing(h, settings)
    t = arr["t"]
    ref_x = damped_closed_form(1.0, 400.0 + 300.0, 2.0, 1e-3, 0.0, t)
    ref_y = damped_closed_form(1.0, 900.0 + 300.0, 2.0, 0.0, 0.05, t)
    return max(
        np.max(np.abs(arr["values"][:, 0] - ref_x)) / 1e-3,
        np.max(np.abs(arr["values"][:, 1] - ref_y)) / np.max(np.abs(ref_y)),
    )


def observed_order(errors, hs):
    return np.polyfit(np.log(hs), np.log(errors), 1)[0]


def test_iterative_coupling_is_second_order_against_closed_form():
    s = MasterSettings(rtol=1e-10, atol_force=1e-12, atol_displacement=1e-14, max_iterations=50)
    hs = np.array([4e-3, 2e-3, 1e-3])
    errs = np.array([bearing_error(h, s) for h in hs])
    order = observed_order(errs, hs)
    assert 1.8 < order < 2.3, (errs, order)
    assert errs[-1] < 1e-3


def test_explicit_coupling_is_first_order_and_worse():
    s = MasterSettings(mode="explicit")
    hs = np.array([2e-3, 1e-3, 5e-4])
    errs = np.array([bearing_error(h, s) for h in hs])
    order = observed_order(errs, hs)
    assert 0.8 < order < 1.3, (errs, order)
    it = MasterSettings(rtol=1e-10, atol_force=1e-12, atol_displacement=1e-14)
    assert bearing_error(1e-3, it) < 0.1 * errs[1]


def test_records_iterations_and_residuals_within_tolerance():
    s = MasterSettings(rtol=1e-8, atol_force=1e-10, atol_displacement=1e-14)
    arr, rec = run_bearing(1e-3, s, t_end=0.05)
    assert arr["iterations"].shape == (50,)
    assert np.all(arr["iterations"] >= 2) and np.all(arr["converged"])
    forces = np.abs(arr["values"][1:, 2])
    assert np.all(arr["residual_force"] <= 1e-10 + 1e-8 * np.maximum(forces, 1e-300) * 10)
    stats = rec.statistics()
    assert stats["steps"] == 50 and stats["nonconverged_steps"] == 0


def strong_coupling(relaxation, max_iterations=60, **extra):
    # c h / (2 m) = 3: the plain Gauss-Seidel fixed point map has gain ~3 and diverges.
    s = MasterSettings(
        relaxation=relaxation,
        omega0=1.0 if relaxation == "constant" else 0.5,
        rtol=1e-9,
        atol_force=1e-12,
        atol_displacement=1e-15,
        max_iterations=max_iterations,
        on_nonconvergence="error",
        **extra,
    )
    a = InProcessUnit("a", load_slave_class("GcsToyMass"))
    b = InProcessUnit("b", load_slave_class("LinearBearing"), memoryless=True)
    master = Master([a, b], connections(), s, record=["a.x", "a.y"])
    master.initialize(0.0, 0.1, {"a": {**LEADER_P, "m": 0.01}, "b": {"k": 300.0, "c": 6.0}})
    try:
        master.run(0.02, 1e-2)
    finally:
        master.terminate()
    return master.recording


def test_aitken_and_iqn_converge_where_plain_gauss_seidel_diverges():
    with pytest.raises(NonConvergenceError):
        strong_coupling("constant")
    ait = strong_coupling("aitken")
    iqn = strong_coupling("iqn-ils")
    assert all(ait.converged) and all(iqn.converged)
    np.testing.assert_allclose(ait.as_arrays()["values"], iqn.as_arrays()["values"], rtol=1e-6, atol=1e-12)
    # the tear is 2-D and the map linear: IQN-ILS is exact after 2 secant columns
    assert max(iqn.iterations) <= 5


def test_nonconvergence_error_says_where_and_keeps_accepted_steps():
    s = MasterSettings(max_iterations=2, rtol=1e-15, atol_force=0.0, atol_displacement=0.0)
    a = InProcessUnit("a", load_slave_class("GcsToyMass"))
    b = InProcessUnit("b", load_slave_class("LinearBearing"), memoryless=True)
    master = Master([a, b], connections(), s)
    master.initialize(0.0, 0.01, {"a": LEADER_P, "b": BEARING_P})
    with pytest.raises(NonConvergenceError) as err:
        master.run(0.01, 1e-3)
    msg = str(err.value)
    assert "[0, 0.001]" in msg and "force residual" in msg and "N" in msg
    assert err.value.t == 0.0 and err.value.residual_force > 0
    assert len(master.recording.t) == 1  # the initial point only: nothing unconverged accepted


def test_nonconvergence_warn_accepts_and_counts():
    s = MasterSettings(
        max_iterations=2, rtol=1e-15, atol_force=0.0, atol_displacement=0.0, on_nonconvergence="warn"
    )
    a = InProcessUnit("a", load_slave_class("GcsToyMass"))
    b = InProcessUnit("b", load_slave_class("LinearBearing"), memoryless=True)
    master = Master([a, b], connections(), s)
    master.initialize(0.0, 0.01, {"a": LEADER_P, "b": BEARING_P})
    with pytest.warns(RuntimeWarning, match="did not converge"):
        rec = master.run(0.01, 1e-3)
    assert rec.statistics()["nonconverged_steps"] == 10
    assert rec.statistics()["first_nonconverged_t"] == pytest.approx(1e-3)


def monolithic_coupled(t):
    """Exact solution of the leader + coupled second mass (8 states) by the matrix exponential."""
    m, kx, ky = 1.0, 400.0, 900.0
    m2, k2, kc, cc = 0.5, 300.0, 200.0, 0.8
    out = []
    for k1, q0 in ((kx, [1e-3, -5e-4, 0.0, 0.0]), (ky, [0.0, 2e-4, 0.05, 0.0])):
        K = np.array([[k1 + kc, -kc], [-kc, k2 + kc]])
        C = np.array([[cc, -cc], [-cc, cc]])
        M = np.diag([m, m2])
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
        out.append(np.array([(scipy.linalg.expm(A * ti) @ q0)[0] for ti in t]))
    return out


def run_coupled(h, memoryless=False, t_end=0.2):
    s = MasterSettings(
        rtol=1e-11,
        atol_force=1e-13,
        atol_displacement=1e-15,
        max_iterations=50,
        on_nonconvergence="warn" if memoryless else "error",
    )
    a = InProcessUnit("a", load_slave_class("GcsToyMass"))
    b = InProcessUnit("b", load_slave_class("GcsToyCoupledMass"), memoryless=memoryless)
    master = Master([a, b], connections(), s, record=["a.x", "a.y"])
    master.initialize(0.0, t_end, {"a": LEADER_P, "b": COUPLED_P})
    rec = master.run(t_end, h).as_arrays()
    master.terminate()
    rx, ry = monolithic_coupled(rec["t"])
    return max(
        np.max(np.abs(rec["values"][:, 0] - rx)) / 1e-3, np.max(np.abs(rec["values"][:, 1] - ry)) / 5e-3
    )


@pytest.mark.slow
def test_follower_with_state_is_rolled_back_and_converges_second_order():
    hs = np.array([4e-3, 2e-3, 1e-3])
    errs = np.array([run_coupled(h) for h in hs])
    assert 1.8 < observed_order(errs, hs) < 2.3, errs
    # declaring the stateful follower memoryless (no rollback) corrupts it: every iteration integrates
    # the second mass again
    with pytest.warns(RuntimeWarning):
        assert run_coupled(2e-3, memoryless=True) > 10 * errs[1]


@pytest.mark.fmu
def test_fmu_and_inprocess_paths_give_identical_numbers(toy_fmus):
    s = MasterSettings(rtol=1e-9, atol_force=1e-12, atol_displacement=1e-15)
    fmu, _ = run_bearing(1e-3, s, t_end=0.05, backend="fmu", fmus=toy_fmus)
    inp, _ = run_bearing(1e-3, s, t_end=0.05, backend="inprocess")
    np.testing.assert_array_equal(fmu["values"], inp["values"])
    np.testing.assert_array_equal(fmu["iterations"], inp["iterations"])


@pytest.mark.fmu
def test_fmu_state_rollback_through_fmpy(toy_fmus):
    a = FmuUnit("a", toy_fmus["GcsToyMass"])
    a.initialize(0.0, 1.0, LEADER_P)
    ch = a.channel(["x", "vy"])
    st = a.get_state()
    a.do_step(0.0, 1e-2)
    first = a.get_real(ch)
    a.set_state(st)
    a.do_step(0.0, 1e-2)
    np.testing.assert_array_equal(a.get_real(ch), first)
    a.free_state(st)
    a.terminate()


@pytest.mark.parametrize(
    "settings",
    [
        {"relaxation": "iqn-ils", "iqn_reuse": 3},
        {"relaxation": "aitken", "predictor": "linear"},
        {"relaxation": "constant", "omega0": 1.0},
    ],
)
def test_relaxation_variants_reach_the_same_solution(settings):
    tight = {"rtol": 1e-11, "atol_force": 1e-13, "atol_displacement": 1e-16, "max_iterations": 60}
    ref, _ = run_bearing(2e-3, MasterSettings(**tight), t_end=0.1)
    arr, rec = run_bearing(2e-3, MasterSettings(**tight, **settings), t_end=0.1)
    np.testing.assert_allclose(arr["values"], ref["values"], rtol=1e-8, atol=1e-13)
    assert rec.statistics()["nonconverged_steps"] == 0


def test_linear_predictor_and_iqn_reuse_save_iterations():
    tight = {"rtol": 1e-11, "atol_force": 1e-13, "atol_displacement": 1e-16, "max_iterations": 60}
    base = run_bearing(2e-3, MasterSettings(**tight), t_end=0.1)[0]["iterations"].sum()
    lin = run_bearing(2e-3, MasterSettings(**tight, predictor="linear"), t_end=0.1)[0]["iterations"].sum()
    assert lin < base
    # the quadratic predictor: closer first iterates, so fewer steps need a third iteration where
    # the tolerance allows ending at the second (rtol 1e-6, the displacement estimate)
    ending = {
        "rtol": 1e-6,
        "atol_force": 1e-8,
        "atol_displacement": 1e-11,
        "omega0": 1.0,
        "displacement_residual": "estimate",
    }
    by = {
        p: run_bearing(2e-3, MasterSettings(**ending, predictor=p), t_end=0.1)[0]
        for p in ("linear", "quadratic")
    }
    assert by["quadratic"]["iterations"].sum() < 0.9 * by["linear"]["iterations"].sum()
    ref, _ = run_bearing(2e-3, MasterSettings(**tight), t_end=0.1)
    scale = np.max(np.abs(ref["values"]), axis=0)
    assert np.all(np.max(np.abs(by["quadratic"]["values"] - ref["values"]), axis=0) <= 1e-5 * scale)
    iqn = run_bearing(2e-3, MasterSettings(**tight, relaxation="iqn-ils"), t_end=0.1)[0]["iterations"].sum()
    reuse = run_bearing(2e-3, MasterSettings(**tight, relaxation="iqn-ils", iqn_reuse=3), t_end=0.1)[0][
        "iterations"
    ].sum()
    assert reuse <= iqn


def test_the_displacement_residual_alone_keeps_a_step_iterating():
    """With a force tolerance every iterate meets (1 kN), only the displacement check keeps a step
    iterating: every accepted step has its displacement residual within tolerance, took more sweeps
    than the two a residual needs, and lands on the solution of tight force tolerances (a master that
    skipped the check would accept the second iterate of every step)."""
    loose = MasterSettings(rtol=1e-10, atol_force=1e3, atol_displacement=1e-14, max_iterations=50)
    arr, _ = run_bearing(1e-3, loose, t_end=0.05)
    tight = MasterSettings(rtol=1e-10, atol_force=1e-12, atol_displacement=1e-14, max_iterations=50)
    ref, _ = run_bearing(1e-3, tight, t_end=0.05)
    assert np.all(arr["converged"]) and np.all(arr["iterations"] > 2), arr["iterations"]
    assert np.all(arr["residual_displacement"] <= 1e-14 + 1e-10 * 0.06)
    np.testing.assert_allclose(arr["values"], ref["values"], rtol=1e-7, atol=1e-13)


def test_the_displacement_estimate_ends_steps_sooner_at_the_same_solution():
    """``displacement_residual = "estimate"`` scales the change of the leader's outputs by the force
    residual's contraction: after the predictor's large first correction a step can end at its second
    iteration, on the solution the change criterion reaches (tight tolerances on both)."""
    tight = {"rtol": 1e-10, "atol_force": 1e-12, "atol_displacement": 1e-14, "max_iterations": 60}
    common = {**tight, "predictor": "linear", "omega0": 1.0}
    ref, _ = run_bearing(1e-3, MasterSettings(**tight), t_end=0.1)
    change, _ = run_bearing(1e-3, MasterSettings(**common), t_end=0.1)
    est, rec = run_bearing(1e-3, MasterSettings(**common, displacement_residual="estimate"), t_end=0.1)
    assert rec.statistics()["nonconverged_steps"] == 0
    assert est["iterations"].sum() < change["iterations"].sum(), (est["iterations"], change["iterations"])
    np.testing.assert_allclose(est["values"], ref["values"], rtol=1e-8, atol=1e-13)
    np.testing.assert_allclose(change["values"], ref["values"], rtol=1e-8, atol=1e-13)
    # the estimate is what the step was accepted on: within tolerance, and below the plain change
    assert np.all(est["residual_displacement"] <= 1e-14 + 1e-10 * 0.06)


def test_the_displacement_estimate_keeps_a_strongly_coupled_step_iterating_to_the_same_solution():
    """The case plain Gauss-Seidel diverges on (gain ~3): the relaxation has to tame the iteration, so
    the force residual does not contract steadily; the estimate accepts no step sooner than the
    change criterion would allow to a wrong answer: the same solution, every step converged."""
    for relaxation in ("aitken", "iqn-ils"):
        change = strong_coupling(relaxation)
        est = strong_coupling(relaxation, displacement_residual="estimate")
        assert all(est.converged)
        np.testing.assert_allclose(
            est.as_arrays()["values"], change.as_arrays()["values"], rtol=1e-7, atol=1e-12
        )
