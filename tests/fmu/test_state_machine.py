"""The FMI 2.0 state machine, enforced through the FMUs' C interface (fmpy) and in-process.

A call in the wrong state: ``fmi2DoStep`` -> fmi2Discard (``do_step`` -> False); any other refused call
raises ``gcs_fmi_slave.FmiRefusal``, which the FMUs' binary returns as fmi2Error with one logged
message naming the call, the state, the variable and the value; the call has no effect and the
instance stays usable (docs/fmus.md, "Errors: statuses and messages").
"""

from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmu_helpers import start
from gcs_fmi_slave import FmiRefusal
from gear_8dof_slave import Gear8Dof
from source_damper import source_damper

STATE = {"x": 4e-5, "y": -2e-5, "vx": 0.03, "vy": 0.01}


def _refused_step(s, h=1e-5) -> str:
    with pytest.raises(FMICallException) as err:
        s.step(h)
    assert err.value.status == 2  # fmi2Discard: a refused step, the master may retry
    return s.messages[-1][1]


def _refused(s, call, *args, **kwargs) -> str:
    """Call ``call``: fmi2Error with one logged error, the refusal; its message."""
    before = len(s.errors())
    with pytest.raises(FMICallException) as err:
        call(*args, **kwargs)
    assert err.value.status == 3  # fmi2Error
    (message,) = s.errors()[before:]  # logged once (by the binary), not also by the slave
    assert "FmiRefusal: " in message
    return message


@pytest.mark.parametrize("name", ["ErsfdDamper", "Gear8Dof"])
def test_do_step_before_initialisation_is_refused(make_fmu, name):
    s = make_fmu(name, "s", initialize=False)
    message = _refused_step(s)
    assert "fmi2DoStep is not allowed in state 'instantiated'" in message and "step refused" in message
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert "call fmi2ExitInitializationMode first" in _refused_step(s)
    s.fmu.exitInitializationMode()
    s.step(1e-5)  # now it steps


def test_exit_initialisation_without_enter_is_refused_and_nothing_steps(make_fmu):
    s = make_fmu("ErsfdDamper", "s", initialize=False)
    s.fmu.setupExperiment(startTime=0.0)
    message = _refused(s, s.fmu.exitInitializationMode)
    assert "fmi2ExitInitializationMode is not allowed in state 'instantiated'" in message
    assert "fmi2DoStep is not allowed in state 'instantiated'" in _refused_step(s)
    s.fmu.enterInitializationMode()  # the instance is where it was: the life cycle goes on
    s.fmu.exitInitializationMode()
    s.step(1e-5)


def test_calls_out_of_order_are_refused(make_fmu):
    s = make_fmu("Gear8Dof", "s")
    message = _refused(s, lambda: s.fmu.setupExperiment(startTime=1.0))
    assert "fmi2SetupExperiment is not allowed in state 'step mode'" in message
    message = _refused(s, s.fmu.enterInitializationMode)
    assert "fmi2EnterInitializationMode is not allowed in state 'step mode'" in message
    s.step(1e-5)  # still stepping


def test_a_start_time_that_is_not_finite_is_refused(make_fmu):
    s = make_fmu("Gear8Dof", "s", initialize=False)
    message = _refused(s, lambda: s.fmu.setupExperiment(startTime=math.nan))
    assert "fmi2SetupExperiment: startTime = nan refused: it must be finite" in message
    s.initialize(start_time=0.5)  # still instantiated: set up again
    s.step(1e-5)


def test_after_terminate_only_reads(make_fmu):
    s = make_fmu("ErsfdDamper", "s", backend="full")
    s.set(**STATE)
    s.step(1e-5)
    forces = s.get("Fx", "Fy")
    s.fmu.terminate()
    assert "the instance is terminated" in _refused_step(s)
    message = _refused(s, s.set, x=9e-5)
    assert "x (continuous Real input) = 9e-05 refused in state 'terminated'" in message
    assert s.get("Fx", "Fy") == forces and s.get("x") == [STATE["x"]]
    message = _refused(s, s.fmu.terminate)  # twice
    assert "fmi2Terminate is not allowed in state 'terminated'" in message


def test_fixed_parameters_after_initialisation_are_refused_and_not_used(make_fmu):
    s = make_fmu("ErsfdDamper", "s", backend="full")
    s.set(**STATE)
    s.step(1e-5)
    forces = s.get("Fx", "Fy")
    message = _refused(s, s.set, h_boss=0.25e-3)
    assert "h_boss (fixed Real parameter) = 0.00025 refused in state 'step mode'" in message
    assert "fixed parameter" in message and "keeps 0.0002" in message
    message = _refused(s, s.set, model="nonsense")
    assert "model (fixed String parameter) = 'nonsense' refused" in message
    assert s.get("h_boss") == [0.20e-3] and s.fmu.getString([s.vars["model"].valueReference]) == [b"ersfd"]
    vrs = [s.vars[n].valueReference for n in ("vx", "h_boss")]
    _refused(s, s.fmu.setReal, vrs, [0.5, 0.25e-3])  # an allowed input with a refused one
    assert s.get("vx", "h_boss") == [STATE["vx"], 0.20e-3]  # neither was set
    s.step(1e-5)
    assert s.get("Fx", "Fy") == forces  # the model did not change


def test_tunable_parameters_and_inputs_may_change_between_steps(make_fmu):
    g = make_fmu("Gear8Dof", "g")
    g.set(speed_rpm=3500.0, Fpx=10.0)
    assert not g.errors()
    g.step(1e-5)
    assert g.get("speed_rpm", "Fpx") == [3500.0, 10.0]


def test_outputs_cannot_be_set(make_fmu):
    s = make_fmu("ErsfdDamper", "s", backend="full")
    s.set(**STATE)
    s.step(1e-5)
    fx = s.get("Fx")
    message = _refused(s, s.set, Fx=123.0)
    assert "fmi2SetReal: Fx (continuous Real output) = 123.0 refused" in message
    assert "it is an output (computed by the FMU); only inputs and parameters can be set" in message
    assert s.get("Fx") == fx
    s.step(1e-5)
    assert s.get("Fx") == fx  # the same inputs: the same force


def test_wrong_types_and_unknown_value_references_are_refused(make_fmu):
    s = make_fmu("ErsfdDamper", "s", initialize=False)
    model_vr = s.vars["model"].valueReference
    message = _refused(s, s.fmu.setReal, [model_vr], [1.0])
    assert "model (fixed String parameter) = 1.0 refused" in message
    assert "it is a String variable, not Real" in message
    message = _refused(s, s.fmu.getReal, [9999])
    assert "fmi2GetReal: value reference 9999 (no such variable) cannot be read as Real" in message
    message = _refused(s, s.fmu.getInteger, [s.vars["x"].valueReference])
    assert "x (continuous Real input) cannot be read as Integer: it is a Real variable" in message
    assert s.fmu.getString([model_vr]) == [b"ersfd"]


@pytest.mark.parametrize("h", [0.0, -1e-4, math.nan, math.inf])
def test_damper_step_size_must_be_finite_and_positive(make_fmu, h):
    s = make_fmu("ErsfdDamper", "s", backend="full")
    s.set(**STATE)
    message = _refused_step(s, h)
    assert f"communication step size {h!r} s" in message and "must be finite and the step > 0" in message
    s.step(1e-5)  # the instance is still usable


def test_gear_refuses_a_nan_start_time(make_fmu):
    g = make_fmu("Gear8Dof", "g")
    with pytest.raises(FMICallException):
        g.fmu.doStep(currentCommunicationPoint=math.nan, communicationStepSize=1e-5)
    assert "at t = nan s" in g.messages[-1][1]


def test_huge_finite_inputs_are_named_when_refused(make_fmu):
    """1e308 is finite: the sum check overflows but no input is blamed without a name."""
    g = make_fmu("Gear8Dof", "g")
    g.set(Fpx=1e308, Fpy=1e308)
    for _ in range(3):
        try:
            g.step(1e-5)
        except FMICallException:
            break
    texts = [m for _, m in g.messages if "not finite" in m]
    assert all("input F" in m or "state became non-finite" in m for m in texts), texts
    d = make_fmu("ErsfdDamper", "d", backend="full")
    d.set(x=1e308, y=1e308)
    message = _refused_step(d)
    assert "x = 1e+308 m" in message  # contact, with the values


def test_a_gear_state_is_refused_by_the_damper(make_fmu):
    g = make_fmu("Gear8Dof", "g")
    d = make_fmu("ErsfdDamper", "d", backend="full")
    d.set(**STATE)
    d.step(1e-5)
    before = d.get("Fx", "Fy", "x")
    state = g.fmu.getFMUstate()
    with pytest.raises(FMICallException, match="status 3"):  # the binary's: not a state it handed out
        d.fmu.setFMUstate(state)
    assert "fmi2SetFMUstate: not an FMU state of this FMU" in d.errors()[-1]
    blob = g.fmu.serializeFMUstate(state)
    g.fmu.freeFMUstate(state)
    message = _refused(d, d.fmu.deSerializeFMUstate, blob)  # the slave's: another FMU's bytes
    assert (
        "ErsfdDamper fmi2DeSerializeFMUstate: state refused, no state created: a state of Gear8Dof "
        "version 2.0; this is ErsfdDamper version 2.0" in message
    )
    assert d.get("Fx", "Fy", "x") == before
    d.step(1e-5)


def test_inprocess_slaves_enforce_the_same_state_machine():
    d = source_damper("d")
    assert d.do_step(0.0, 1e-5) is False and "not allowed in state 'instantiated'" in d.log_queue[-1].msg
    d.log_queue.clear()
    with pytest.raises(FmiRefusal, match="fmi2ExitInitializationMode is not allowed"):
        d.exit_initialization_mode()
    assert not d.log_queue  # raised, not logged: the binary logs it
    d.backend = "full"
    start(d)
    h_boss = next(vr for vr, v in d.vars.items() if v.name == "h_boss")
    with pytest.raises(FmiRefusal, match=r"h_boss \(fixed Real parameter\) = 0.001 refused"):
        d.set_real([h_boss], [1e-3])
    assert d.h_boss == 0.20e-3
    g = start(Gear8Dof(instance_name="g"))
    g.terminate()
    assert g.do_step(0.0, 1e-5) is False and "terminated" in g.log_queue[-1].msg
