"""Both FMUs in one process, two independent damper instances, FMU == in-process slave == kernel.

Platform fact (docs/design.md section 2): Python FMUs in one process share ``sys.modules``; a second FMU
whose slave
module has the same name silently runs the first one's code (shown with two tiny FMUs), hence the
unique names ``ersfd_damper_slave`` / ``gear_8dof_slave`` and ``ersfd`` / ``gearpair``.
"""

from __future__ import annotations

import sys

import ersfd
import numpy as np
import pytest
from ersfd_damper_slave import OUTPUTS
from fmpy import extract
from fmu_helpers import FmpySlave, start
from gear_8dof_slave import Gear8Dof
from source_damper import source_damper
from test_compliance import build_tiny

STATES = [  # (x, y, vx, vy): m, m/s
    (3e-5, -2e-5, 0.02, 0.01),
    (-8e-5, 6e-5, -0.05, 0.03),
    (1.2e-4, 0.0, 0.0, 0.08),
]


@pytest.mark.fmu
def test_fact_same_module_name_runs_the_first_fmus_code(tmp_path):
    fmus = []
    for sub, value in (("a", 1.0), ("b", 2.0)):
        (tmp_path / sub).mkdir()
        fmus.append(build_tiny(tmp_path / sub, "Tiny", "tiny_same_slave", value=value))
    outs = []
    try:
        for k, fmu in enumerate(fmus):
            s = FmpySlave(extract(str(fmu), str(tmp_path / f"x{k}")), f"tiny{k}")
            s.initialize()
            s.step(0.1)
            outs.append(s.get("y")[0])
            s.free()
    finally:
        sys.modules.pop("tiny_same_slave", None)
    assert outs == [1.0, 1.0]  # the second FMU (y = 2) silently ran the first one's module


def test_both_fmus_and_two_dampers_in_one_process(make_fmu):
    pinion = make_fmu("ErsfdDamper", "pinion_journal", backend="full")
    gear_journal = make_fmu("ErsfdDamper", "gear_journal", backend="full", h_boss=0.25e-3)
    gear = make_fmu("Gear8Dof", "gear")
    assert "ersfd_damper_slave" in sys.modules and "gear_8dof_slave" in sys.modules
    ref_p = source_damper("p")
    ref_p.backend = "full"
    start(ref_p)
    ref_g = source_damper("g")
    ref_g.backend, ref_g.h_boss = "full", 0.25e-3
    start(ref_g)
    for k, st in enumerate(STATES):
        other = STATES[(k + 1) % len(STATES)]
        pinion.set(**dict(zip(("x", "y", "vx", "vy"), st, strict=True)))
        gear_journal.set(**dict(zip(("x", "y", "vx", "vy"), other, strict=True)))
        gear.set(Fpx=1.0 * k)
        pinion.step(1e-4)
        gear_journal.step(1e-4)
        gear.step(2e-5)
        for ref, s, state in ((ref_p, pinion, st), (ref_g, gear_journal, other)):
            ref.x, ref.y, ref.vx, ref.vy = state
            assert ref.do_step(0.0, 1e-4)
            assert s.get(*OUTPUTS) == [getattr(ref, n) for n in OUTPUTS]
    assert pinion.get("Fx") != gear_journal.get("Fx")


def test_inprocess_damper_equals_the_kernel():
    """The slave is a thin adapter: its outputs are the kernel's, for both models."""
    for model in ("ersfd", "flsfd"):
        d = source_damper("p")
        d.backend, d.model = "full", model
        start(d)
        p = ersfd.ERSFDParams()
        kernel = ersfd.ERSFD(p) if model == "ersfd" else ersfd.FLSFD(ersfd.FLSFDParams.from_ersfd(p))
        for st in STATES:
            d.x, d.y, d.vx, d.vy = st
            assert d.do_step(0.0, 1e-4)
            res = kernel.evaluate(*st)
            assert [getattr(d, n) for n in OUTPUTS] == [float(getattr(res, n)) for n in OUTPUTS]


def test_gear_initial_state_is_the_static_equilibrium():
    import gearpair

    g = Gear8Dof(instance_name="g")
    g.T_p, g.speed_rpm = 300.0, 0.0
    start(g)
    pair = gearpair.GearPair(gearpair.GearParams(T_p=300.0, speed_rpm=0.0))
    y0 = pair.static_equilibrium()
    assert [getattr(g, n) for n in gearpair.STATE_NAMES] == list(y0)
    # equilibrium of the model at the mean mesh stiffness: accelerations vanish when k_h = k_m
    g2 = Gear8Dof(instance_name="g2")
    g2.T_p, g2.speed_rpm, g2.kh_cos_1, g2.ste_sin_1 = 300.0, 0.0, 0.0, 0.0
    start(g2)
    pair2 = g2._pair
    acc = pair2.rhs(0.0, g2._y)[8:]
    assert np.max(np.abs(acc)) < 1e-9 * np.max(np.abs(pair2.rhs(0.0, g2._y * 0)[8:]))


def _one_gear_step(step_end: bool, F1: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, object]:
    g = Gear8Dof(instance_name="g")
    g.n_substeps, g.inputs_at_step_end = 64, step_end
    start(g)
    y0 = g._y.copy()
    g.Fpx, g.Fpy, g.Fgx, g.Fgy = F1
    assert g.do_step(0.0, h)
    return y0, g._y.copy(), g._pair


def test_gear_input_timing_against_an_independent_integration():
    """One communication step from the equilibrium under zero force, inputs F1 set before it, against a
    fine integration (scipy DOP853): by default (FMI 2.0) F1 holds over the step; with
    ``inputs_at_step_end`` F1 is the value at the step's end and the force ramps 0 -> F1. Each agrees
    with its own reference and differs from the other by much more."""
    from scipy.integrate import solve_ivp

    h = 1e-4
    F1 = np.array([400.0, -300.0, 200.0, 100.0])
    y0, y_hold, pair = _one_gear_step(False, F1, h)
    _, y_ramp, _ = _one_gear_step(True, F1, h)
    opts = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-16}
    ramp = solve_ivp(lambda t, y: pair.rhs(t, y, F1 * t / h), (0.0, h), y0, **opts).y[:, -1]
    hold = solve_ivp(lambda t, y: pair.rhs(t, y, F1), (0.0, h), y0, **opts).y[:, -1]
    pos = [0, 1, 4, 5]
    assert np.abs(y_hold[pos] - hold[pos]).max() < 1e-3 * np.abs(y_hold[pos] - ramp[pos]).max()
    assert np.abs(y_ramp[pos] - ramp[pos]).max() < 1e-3 * np.abs(y_ramp[pos] - hold[pos]).max()


def test_gear_substeps_converge_at_least_at_fourth_order():
    """Halving the RK4 sub-step reduces the one-step error at least ~16x (RK4 is fourth order; from rest
    under a ramp force the observed ratio is higher, ~30, the leading error term being small)."""
    errs = []
    runs = {}
    for n in (8, 16, 32, 512):
        g = Gear8Dof(instance_name=f"g{n}")
        g.n_substeps = n
        start(g)
        g.Fpx = 300.0
        assert g.do_step(0.0, 1e-4)
        runs[n] = g._y.copy()
    for n in (8, 16, 32):
        errs.append(np.abs(runs[n] - runs[512]).max())
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(r > 12 for r in ratios), ratios
