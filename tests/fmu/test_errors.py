"""Bad inputs and parameters: a clear status and a message naming the variable and value, never NaN.

``do_step() == False`` is ``fmi2Discard``: step-time problems discard the step (outputs and state
unchanged); rejected parameters are logged as errors at exitInitializationMode and every step is then
refused. (Refused calls other than a step are fmi2Error: tests/fmu/test_state_machine.py.)
"""

from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmu_helpers import start
from gear_8dof_slave import Gear8Dof
from source_damper import source_damper

C1 = 0.2e-3  # m, default clearance
DAMPER_OUT = ("Fx", "Fy", "eps", "h_min", "p_max_inner")


def _status(exc: FMICallException) -> int:
    return exc.status


@pytest.mark.parametrize(("name", "value"), [("x", math.nan), ("vy", math.inf), ("y", -math.inf)])
def test_damper_non_finite_input_is_discarded_with_message(make_fmu, name, value):
    d = make_fmu("ErsfdDamper", "p", backend="full")
    d.set(x=2e-5, y=1e-5, vx=0.01, vy=0.0)
    d.step(1e-4)
    good = d.get(*DAMPER_OUT)
    d.set(**{name: value})
    with pytest.raises(FMICallException) as err:
        d.step(1e-4)
    assert _status(err.value) == 2  # fmi2Discard
    status, message = d.messages[-1]
    assert status == "error" and f"input {name} = {value!r}" in message
    assert d.get(*DAMPER_OUT) == good  # outputs kept, never NaN
    d.set(x=2e-5, y=1e-5, vx=0.01, vy=0.0)
    d.time -= 1e-4
    d.step(1e-4)  # the instance is still usable
    assert d.get(*DAMPER_OUT) == good


@pytest.mark.parametrize("x", [0.995 * C1, C1, 2.5 * C1])
def test_damper_at_or_past_contact_is_discarded(make_fmu, x):
    d = make_fmu("ErsfdDamper", "p", backend="full")
    d.set(x=x, vx=0.01)
    with pytest.raises(FMICallException) as err:
        d.step(1e-4)
    assert _status(err.value) == 2
    status, message = d.messages[-1]
    assert status == "discard" and "contact" in message and f"x = {x!r} m" in message
    assert all(math.isfinite(v) for v in d.get(*DAMPER_OUT))


def test_damper_saturate_policy_steps_past_contact(make_fmu):
    d = make_fmu("ErsfdDamper", "p", backend="full", contact="saturate")
    d.set(x=1.5 * C1, vx=0.01)
    d.step(1e-4)
    assert all(math.isfinite(v) for v in d.get(*DAMPER_OUT))


@pytest.mark.parametrize(
    ("param", "value", "text"),
    [
        ("L", -0.02, "L must be a finite number > 0"),
        ("model", "bogus", "model = 'bogus'"),
        ("backend", "gpu", "backend = 'gpu'"),
        ("n_theta", 3, "n_theta must be an even integer >= 4"),
        ("c1", -1e-4, "c1 = -0.0001"),
    ],
)
def test_damper_out_of_range_parameter_refused_at_initialisation(make_fmu, param, value, text):
    d = make_fmu("ErsfdDamper", "p", initialize=False)
    d.initialize(**{param: value})  # fmi2OK: pythonfmu cannot return fmi2Error, the log says why
    assert [m for s, m in d.messages if s == "error" and text in m], d.messages
    d.set(x=1e-5, vx=0.01)
    with pytest.raises(FMICallException) as err:
        d.step(1e-4)  # every step is refused, with the same message
    assert _status(err.value) == 2 and text in d.messages[-1][1]
    assert all(math.isfinite(v) for v in d.get(*DAMPER_OUT))
    # other instances are unaffected
    ok = make_fmu("ErsfdDamper", "q", backend="full")
    ok.set(x=1e-5, vx=0.01)
    ok.step(1e-4)
    assert math.isfinite(ok.get("Fx")[0])


def test_gear_non_finite_input_is_discarded_and_state_kept(make_fmu):
    g = make_fmu("Gear8Dof", "g")
    g.step(2e-5)
    before = g.get("x_p", "theta_p", "mesh_force")
    g.set(Fgy=math.nan)
    with pytest.raises(FMICallException) as err:
        g.step(2e-5)
    assert _status(err.value) == 2
    assert "input Fgy = nan is not finite" in g.messages[-1][1]
    assert g.get("x_p", "theta_p", "mesh_force") == before


@pytest.mark.parametrize(
    ("param", "value", "text"),
    [
        ("n_teeth_p", 2, "n_teeth_p (GearParams.z_p) = 2 is out of range"),
        ("b_c", -1e-6, "GearParams.b_c = -1e-06 is out of range"),
        ("side", "left", "GearParams.side = 'left'"),
        ("n_substeps", 0, "n_substeps = 0 must be an integer >= 1"),
    ],
)
def test_gear_out_of_range_parameter_refused_at_initialisation(make_fmu, param, value, text):
    g = make_fmu("Gear8Dof", "g", initialize=False)
    g.initialize(**{param: value})
    assert [m for s, m in g.messages if s == "error" and text in m], g.messages
    with pytest.raises(FMICallException) as err:
        g.step(2e-5)
    assert _status(err.value) == 2 and text in g.messages[-1][1]
    assert all(math.isfinite(v) for v in g.get("x_p", "mesh_force"))


def test_gear_tunable_parameter_out_of_range_discards_the_step(make_fmu):
    g = make_fmu("Gear8Dof", "g")
    g.step(2e-5)
    g.set(speed_rpm=-100.0)
    with pytest.raises(FMICallException) as err:
        g.step(2e-5)
    assert _status(err.value) == 2
    assert "speed_rpm = -100.0 is out of range" in g.messages[-1][1]
    g.set(speed_rpm=4000.0)
    g.time -= 2e-5
    g.step(2e-5)  # a valid tunable change continues from the kept state


def test_inprocess_slaves_report_the_same_way():
    d = source_damper("p")
    d.backend = "full"
    start(d)
    d.x = math.nan
    assert d.do_step(0.0, 1e-4) is False
    assert "input x = nan" in d.log_queue[-1].msg
    g = Gear8Dof(instance_name="g")
    g.n_substeps = -1
    start(g)
    assert "n_substeps = -1" in g.log_queue[-1].msg
    assert g.do_step(0.0, 1e-5) is False


def test_gear_non_finite_start_input_makes_the_instance_refuse_every_step(make_fmu):
    g = make_fmu("Gear8Dof", "g", initialize=False)
    g.initialize(Fpx=math.inf)
    assert [m for s, m in g.messages if s == "error" and "Fpx = inf" in m], g.messages
    g.set(Fpx=0.0)
    with pytest.raises(FMICallException) as err:
        g.step(2e-5)  # no valid initial state: refused even with finite inputs now
    assert _status(err.value) == 2 and "initialisation failed" in g.messages[-1][1]


def test_gear_warns_once_when_the_rk4_substep_is_too_long():
    g = Gear8Dof(instance_name="g")
    g.n_substeps = 1
    start(g)
    h = 3.5 * g._pair.recommended_step()
    assert g.do_step(0.0, h) and g.do_step(h, h)
    warnings = [m.msg for m in g.log_queue if "exceeds the recommended" in m.msg]
    assert len(warnings) == 1 and "n_substeps to at least 4" in warnings[0]
    ok = Gear8Dof(instance_name="ok")
    start(ok)
    assert ok.do_step(0.0, 0.5 * ok._pair.recommended_step()) and not ok.log_queue


def test_damper_never_publishes_non_finite_kernel_outputs():
    """A kernel that returned NaN (or raised) must not reach the outputs: the step is refused."""
    from dataclasses import replace

    d = source_damper("p")
    d.backend = "full"
    start(d)
    d.x, d.vx = 2e-5, 0.01
    assert d.do_step(0.0, 1e-4)
    good = [getattr(d, n) for n in DAMPER_OUT]
    real = d._model

    class Broken:
        def evaluate(self, *state):
            return replace(real.evaluate(*state), Fy=math.nan)

    d._model = Broken()
    assert d.do_step(0.0, 1e-4) is False
    assert "non-finite outputs Fy = nan" in d.log_queue[-1].msg
    assert [getattr(d, n) for n in DAMPER_OUT] == good

    class Raising:
        def evaluate(self, *state):
            raise ZeroDivisionError("boom")

    d._model = Raising()
    assert d.do_step(0.0, 1e-4) is False
    assert "ZeroDivisionError: boom" in d.log_queue[-1].msg
