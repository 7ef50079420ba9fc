"""FMI 2.0 input semantics: the gear holds an input set before doStep(t, h) over the step; the damper's
outputs follow its inputs (direct feedthrough); our master asks for end-of-step inputs by parameter.
"""

from __future__ import annotations

import math

import pytest
from ersfd_damper_slave import OUTPUTS as DAMPER_OUTPUTS
from fmu_helpers import start
from gear_8dof_slave import Gear8Dof
from gearcosim.cosim import InProcessUnit
from gearcosim.cosim.master import STEP_END_INPUTS, unit_parameters
from gearpair import GearParams
from source_damper import source_damper

F = 1000.0  # N, on the pinion journal along x_p
H = 1e-6  # s, one communication step


@pytest.mark.parametrize(("step_end", "share"), [(False, 1.0), (True, 0.5)])
def test_gear_fmu_gains_f_h_over_m_of_velocity_in_one_short_step(make_fmu, step_end, share):
    """FMI 2.0 (default): the force set before doStep(t, h) acts over the whole step, dv = F h / m_p.
    With inputs_at_step_end it is the value at t + h, ramped from the previous input (0): half. The
    gain is measured against a twin instance stepped without the force (the mesh excitation moves the
    pair too)."""
    pushed = make_fmu("Gear8Dof", "pushed", inputs_at_step_end=step_end)
    free = make_fmu("Gear8Dof", "free", inputs_at_step_end=step_end)
    pushed.set(Fpx=F)
    pushed.step(H)
    free.step(H)
    dv = pushed.get("vx_p")[0] - free.get("vx_p")[0]
    expected = share * F * H / GearParams().m_p
    assert dv == pytest.approx(expected, rel=0.05), (dv, expected)


def test_gear_holds_the_input_bit_for_bit_like_a_constant_force():
    """Default timing: the step equals the ramp kernel with both ends at the input (a constant force)."""
    from gearpair.dynamics import step_interpolated

    g = start(Gear8Dof(instance_name="g"))
    y0, pair = g._y.copy(), g._pair
    g.Fpx, g.Fgy = 300.0, -40.0
    F1 = g._inputs()
    assert g.do_step(0.0, 2e-5)
    assert g._y.tolist() == step_interpolated(0.0, y0, 2e-5, 8, F1, F1, pair.packed).tolist()


def test_damper_outputs_follow_the_inputs_without_a_step(make_fmu):
    """A host reads the force of the state it has just set: the same as a step would give."""
    d = make_fmu("ErsfdDamper", "p", backend="full")
    ref = source_damper("ref")
    ref.backend = "full"
    start(ref)
    for state in ((4e-5, -2e-5, 0.03, 0.01), (-6e-5, 1e-5, -0.01, 0.04)):
        d.set(**dict(zip(("x", "y", "vx", "vy"), state, strict=True)))
        before_step = d.get(*DAMPER_OUTPUTS)
        d.step(1e-5)
        assert d.get(*DAMPER_OUTPUTS) == before_step
        ref.x, ref.y, ref.vx, ref.vy = state
        assert ref.do_step(0.0, 1e-5)
        assert before_step == [getattr(ref, n) for n in DAMPER_OUTPUTS]


def test_damper_feedthrough_refusal_keeps_outputs_and_the_next_step_says_why(make_fmu):
    d = make_fmu("ErsfdDamper", "p", backend="full")
    d.set(x=2e-5, vx=0.01)
    good = d.get("Fx", "Fy", "eps")
    d.set(x=math.nan)
    assert d.get("Fx", "Fy", "eps") == good  # never NaN
    assert any("fmi2GetReal" in m and "input x = nan" in m for m in d.errors())
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as err:
        d.step(1e-5)
    assert err.value.status == 2 and "input x = nan is not finite" in d.messages[-1][1]


def test_the_master_asks_units_that_offer_it_for_end_of_step_inputs():
    from gearcosim.builtin import load_slave_class

    gear = InProcessUnit("gear", load_slave_class("gear_8dof"))
    damper = InProcessUnit("d", load_slave_class("ersfd_damper"), memoryless=True)
    assert gear.variables[STEP_END_INPUTS].type == "Boolean"
    assert unit_parameters(gear, {"T_p": 300.0}) == {"T_p": 300.0, STEP_END_INPUTS: True}
    assert unit_parameters(gear, {STEP_END_INPUTS: False}) == {STEP_END_INPUTS: False}  # the caller's
    assert unit_parameters(damper, {"h_boss": 2e-4}) == {"h_boss": 2e-4}
    gear.initialize(0.0, None, unit_parameters(gear, {}))
    assert gear.slave.inputs_at_step_end is True


class _SineForce:
    """A table of the pinion force ``Fpx = F0 sin(w t)`` (N) (the TimedInputs protocol)."""

    names = ("Fpx",)

    def values_at(self, t: float, after_event: bool = True) -> list[float]:
        return [2000.0 * math.sin(2 * math.pi * 900.0 * t)]


def _gear_under_table(h: float, step_end: bool, t_end: float = 2e-3) -> float:
    from gearcosim.builtin import load_slave_class
    from gearcosim.cosim.master import Master, MasterSettings

    gear = InProcessUnit("gear", load_slave_class("gear_8dof"))
    master = Master(
        [gear],
        [],
        MasterSettings(mode="explicit"),
        fixed_inputs={"gear.Fpy": 0.0, "gear.Fgx": 0.0, "gear.Fgy": 0.0},
        record=["gear.vx_p"],
        input_tables={"gear": _SineForce()},
    )
    params = {"T_p": 0.0, "speed_rpm": 0.0, "gravity": 0.0, "n_substeps": 4, STEP_END_INPUTS: step_end}
    master.initialize(0.0, t_end, {"gear": params})
    rec = master.run(t_end, h)
    master.terminate()
    return float(rec.as_arrays()["values"][-1, 0])


def test_a_table_into_a_unit_reading_inputs_at_the_step_end_is_set_at_the_step_end():
    """The gear with end-of-step inputs ramps between the table's values at t and t + h: second order
    in the step; at the communication point (standard) it holds the value at t: first order."""
    ref = _gear_under_table(2.5e-6, step_end=True)
    errors = {
        mode: [abs(_gear_under_table(h, step_end=mode) - ref) for h in (4e-5, 2e-5)] for mode in (True, False)
    }
    assert errors[True][0] / errors[True][1] > 3.3  # second order (a step behind would give ~2)
    assert 1.6 < errors[False][0] / errors[False][1] < 2.5  # the standard hold: first order
    assert errors[True][1] < 0.2 * errors[False][1]
