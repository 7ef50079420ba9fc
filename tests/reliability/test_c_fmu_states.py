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
from fmpy_driver import FmuDriver
from gearcosim.builtin.standalone import build_standalone

INPUTS = {"x": 2e-5, "y": -1e-5, "vx": 1e-3, "vy": 2e-3}
#: Every test here builds the standalone FMUs (a C compile) and loads one (conftest's rule).
pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("c_fmu")
    return {name: Path(extract(str(fmu), str(out / name))) for name, fmu in build_standalone(out).items()}


@pytest.fixture
def unzipped(built) -> Path:
    return built["ErsfdDamperStandalone"]


class Damper(FmuDriver):
    """One instance of an extracted standalone damper FMU (FMI 2.0 or 3.0) through the tests' one fmpy
    driver (:mod:`fmpy_driver`) with fmpy's own rule (a discard or worse raises), its log captured."""

    def __init__(self, unzipdir: Path) -> None:
        super().__init__(unzipdir, "d", raise_from=2)

    def step(self, h: float = 1e-4) -> list[float]:
        """Set :data:`INPUTS`, step from :attr:`time`; the forces (and, FMI 2.0, ``eps``) after it."""
        self.set(**INPUTS)
        super().step(h)
        return self.get("Fx", "Fy") if self.fmi3 else self.get("Fx", "Fy", "eps")

    def refused(self, call, *args) -> str:
        with pytest.raises(FMICallException) as exc:
            call(*args)
        assert exc.value.status == 3  # fmi2Error / fmi3Error
        return self.texts()[-1]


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
    good, t_good = f.getFMUstate(), d.time
    expected = [d.step() for _ in range(3)]
    assert "model 'flsfd' has no surrogate" in d.refused(f.setFMUstate, bad)
    assert "not allowed in state error" in d.refused(f.doStep, d.time, 1e-4)  # the instance is in error
    in_error = f.getFMUstate()  # allowed in the error state
    f.setFMUstate(good)  # FMI 2.0 2.1.3: was "fmi2SetFMUstate: not allowed in state error"
    d.time = t_good
    assert [d.step() for _ in range(3)] == expected  # the same steps again, bit for bit
    # a state taken in the error state does not bring an instance out of it
    assert "model 'flsfd' has no surrogate" in d.refused(f.setFMUstate, bad)
    text = d.refused(f.setFMUstate, in_error)
    assert "only an FMU state taken before the error restarts the simulation" in text
    assert "fmi2Reset" in text
    f.setFMUstate(good)
    d.time = t_good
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
    d = Damper(built["ErsfdDamperStandalone3"])
    f = d.fmu

    def step(t: float) -> list[float]:
        d.time = t
        return d.step()

    f.setString(d.vr("model"), ["flsfd"])
    bad = f.getFMUState()
    f.reset()
    f.enterInitializationMode(startTime=0.0)
    f.exitInitializationMode()
    good = f.getFMUState()
    expected = step(0.0)
    with pytest.raises(FMICallException):
        f.setFMUState(bad)
    assert "no surrogate" in d.texts()[-1]
    f.setFMUState(good)  # was "fmi3SetFMUState: not allowed in state error"
    assert step(0.0) == expected
    f.freeFMUState(bad)
    f.freeFMUState(good)
    f.freeInstance()
