"""The standalone C damper FMU (FMI 2.0) through fmpy: a refused fmi2SetFMUstate puts the instance into
the error state, and a state taken before the error restarts the simulation (FMI 2.0 section 2.1.3); a
NULL GUID is refused at instantiation (docs/reliability.md, "FMUs and the cache")."""

from __future__ import annotations

import ctypes
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from gearcosim.builtin.standalone import build_standalone

INPUTS = {"x": 2e-5, "y": -1e-5, "vx": 1e-3, "vy": 2e-3}


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("c_fmu")
    return {name: Path(extract(str(fmu), str(out / name))) for name, fmu in build_standalone(out).items()}


@pytest.fixture
def unzipped(built) -> Path:
    return built["ErsfdDamperStandalone"]


class Damper:
    """One instance of ErsfdDamperStandalone.fmu, its log captured."""

    def __init__(self, unzipdir: Path) -> None:
        self.md = read_model_description(str(unzipdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="d",
        )
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, st, cat, msg: self.messages.append(msg.decode()))
        cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
        self._cb = cb
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.t = 0.0

    def vr(self, name: str) -> list[int]:
        return [self.vars[name].valueReference]

    def step(self, h: float = 1e-4) -> list[float]:
        self.fmu.setReal([self.vars[k].valueReference for k in INPUTS], list(INPUTS.values()))
        self.fmu.doStep(self.t, h)
        self.t += h
        return self.fmu.getReal([self.vars[k].valueReference for k in ("Fx", "Fy", "eps")])

    def refused(self, call, *args) -> str:
        with pytest.raises(FMICallException) as exc:
            call(*args)
        assert exc.value.status == 3  # fmi2Error
        return self.messages[-1]


def test_a_state_taken_before_the_error_restarts_the_simulation(unzipped):
    d = Damper(unzipped)
    f = d.fmu
    f.setString(d.vr("model"), ["flsfd"])  # no surrogate for it: refused when restored after initialisation
    bad = f.getFMUstate()
    f.reset()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    d.step()
    good, t_good = f.getFMUstate(), d.t
    expected = [d.step() for _ in range(3)]
    assert "model 'flsfd' has no surrogate" in d.refused(f.setFMUstate, bad)
    assert "not allowed in state error" in d.refused(f.doStep, d.t, 1e-4)  # the instance is in error
    in_error = f.getFMUstate()  # allowed in the error state
    f.setFMUstate(good)  # FMI 2.0 2.1.3: was "fmi2SetFMUstate: not allowed in state error"
    d.t = t_good
    assert [d.step() for _ in range(3)] == expected  # the same steps again, bit for bit
    # a state taken in the error state does not bring an instance out of it
    assert "model 'flsfd' has no surrogate" in d.refused(f.setFMUstate, bad)
    text = d.refused(f.setFMUstate, in_error)
    assert "only an FMU state taken before the error restarts the simulation" in text
    assert "fmi2Reset" in text
    f.setFMUstate(good)
    d.t = t_good
    assert d.step() == expected[0]
    for s in (bad, good, in_error):
        f.freeFMUstate(s)
    f.fmi2FreeInstance(f.component)


def test_an_error_at_initialisation_is_left_for_the_state_taken_before_it(unzipped):
    d = Damper(unzipped)
    f = d.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    before = f.getFMUstate()  # initialization mode, the default parameters
    f.setString(d.vr("model"), ["flsfd"])
    assert "no surrogate" in d.refused(f.exitInitializationMode)
    f.setFMUstate(before)  # back to initialization mode with the defaults
    f.exitInitializationMode()
    assert all(abs(v) < 1e9 for v in d.step())
    f.freeFMUstate(before)
    f.fmi2FreeInstance(f.component)


def test_a_null_guid_is_refused_at_instantiation(unzipped):
    md = read_model_description(str(unzipped))
    messages: list[str] = []
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=str(unzipped), modelIdentifier=md.coSimulation.modelIdentifier
    )
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, st, cat, msg: messages.append(msg.decode()))
    cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
    uri = (unzipped / "resources").as_uri().encode()
    c = fmu.fmi2Instantiate(b"t", 1, None, uri, ctypes.byref(cb), 0, 0)
    assert not c, "a NULL GUID was accepted"
    assert "fmuGUID is NULL" in messages[-1] and md.guid in messages[-1], messages
    c = fmu.fmi2Instantiate(b"t", 1, md.guid.encode(), uri, ctypes.byref(cb), 0, 0)
    assert c
    fmu.fmi2FreeInstance(c)


def test_fmi3_a_state_taken_before_the_error_restores_the_instance(built):
    from fmpy.fmi3 import FMU3Slave

    unzipdir = built["ErsfdDamperStandalone3"]
    md = read_model_description(str(unzipdir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages: list[str] = []
    f = FMU3Slave(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=md.coSimulation.modelIdentifier)
    f.instantiate(loggingOn=True, logMessage=lambda env, st, cat, msg: messages.append(msg.decode()))

    def step(t: float) -> list[float]:
        f.setFloat64([vr[k] for k in INPUTS], list(INPUTS.values()))
        f.doStep(t, 1e-4)
        return f.getFloat64([vr["Fx"], vr["Fy"]])

    f.setString([vr["model"]], ["flsfd"])
    bad = f.getFMUState()
    f.reset()
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    good = f.getFMUState()
    expected = step(0.0)
    with pytest.raises(FMICallException):
        f.setFMUState(bad)
    assert "no surrogate" in messages[-1]
    f.setFMUState(good)  # was "fmi3SetFMUState: not allowed in state error"
    assert step(0.0) == expected
    f.freeFMUState(bad)
    f.freeFMUState(good)
    f.freeInstance()
