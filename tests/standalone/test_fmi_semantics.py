"""The standalone damper FMUs as FMUs: the FMI state machine, FMU state (get/set/serialise, versioned and
checked), logging through the host, no allocation in doStep, instantiation checks."""

from __future__ import annotations

import ctypes
import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2FMUstate
from sa_helpers import INPUTS, Fmi2, Fmi3, call_status, driver

SA = ("ErsfdDamperStandalone", "ErsfdDamperStandalone3")
A = (3e-5, -2e-5, 0.02, 0.01)
B = (-6e-5, 4e-5, -0.03, 0.05)


def _state(d):
    return d.fmu.getFMUState() if isinstance(d, Fmi3) else d.fmu.getFMUstate()


def _restore(d, s):
    return d.fmu.setFMUState(s) if isinstance(d, Fmi3) else d.fmu.setFMUstate(s)


def _serialize(d, s) -> bytes:
    return bytes(d.fmu.serializeFMUState(s) if isinstance(d, Fmi3) else d.fmu.serializeFMUstate(s))


def _deserialize(d, data: bytes):
    return d.fmu.deserializeFMUState(data)  # fmpy's name for both versions


def _refused(d, call, *args, text: str) -> None:
    with pytest.raises(FMICallException) as exc:
        call(*args)
    assert exc.value.status == 3
    assert text in d.texts("error")[-1], d.texts()


# ------------------------------------------------------------------ state machine
def test_fmi2_calls_out_of_order_are_refused_and_change_nothing(sa_unzipped):
    d = Fmi2(sa_unzipped["ErsfdDamperStandalone"], "sm")
    f, c = d.fmu, d.fmu.component
    _refused(d, f.fmi2DoStep, c, 0.0, 1e-4, 0, text="fmi2DoStep: not allowed in state instantiated")
    _refused(d, f.exitInitializationMode, text="not allowed in state instantiated")
    _refused(d, f.getReal, d.vr("Fx"), text="fmi2GetReal: not allowed in state instantiated")
    _refused(d, f.terminate, text="not allowed in state instantiated")
    d.enter_init()
    _refused(d, f.enterInitializationMode, text="not allowed in state initialization mode")
    _refused(d, f.setupExperiment, text="fmi2SetupExperiment: not allowed in state initialization mode")
    assert d.get("h_min") == [0.2e-3]  # start values: the centred journal at rest
    f.exitInitializationMode()  # the refused calls changed nothing
    _refused(d, f.setReal, d.vr("h_boss"), [0.15e-3], text="parameter h_boss is fixed")
    _refused(d, f.setInteger, d.vr("n_boss"), [4], text="parameter n_boss is fixed")
    _refused(d, f.setString, d.vr("film"), ["2pi"], text="parameter film is fixed")
    _refused(d, f.setReal, d.vr("Fx"), [1.0], text="Fx is an output and cannot be set")
    _refused(d, f.setBoolean, d.vr("saturated"), [True], text="saturated is an output")
    _refused(d, f.setReal, [999], [1.0], text="value reference 999 is not a variable of this type")
    _refused(
        d, f.getReal, d.vr("film"), text=f"value reference {d.vr('film')[0]} is not a variable of this type"
    )
    _refused(d, f.getInteger, d.vr("x"), text="is not a variable of this type")
    _refused(d, f.fmi2DoStep, c, 0.0, 0.0, 0, text="communicationStepSize > 0")
    _refused(d, f.fmi2DoStep, c, math.nan, 1e-4, 0, text="currentCommunicationPoint must be finite")
    _refused(d, f.fmi2SetRealInputDerivatives, c, None, 0, None, None, text="canInterpolateInputs = false")
    _refused(d, f.fmi2CancelStep, c, text="no asynchronous step")
    assert f.getString(d.vr("film")) == [b"pi"] or f.getString(d.vr("film")) == ["pi"]
    d.set_inputs(A)
    assert d.step() == 0
    status = fmi2_real_status(d)
    assert status == pytest.approx(1e-4)
    f.terminate()
    _refused(d, f.fmi2DoStep, c, 1e-4, 1e-4, 0, text="not allowed in state terminated")
    _refused(d, f.terminate, text="not allowed in state terminated")
    assert len(d.get("Fx")) == 1  # getters stay allowed after terminate
    f.reset()  # back to instantiated with the start values
    d.enter_init()
    assert d.get(*INPUTS) == [0.0] * 4 and d.get("Fx", "h_min") == [0.0, 0.2e-3]
    d.free()


def fmi2_real_status(d: Fmi2) -> float:
    value = ctypes.c_double()
    assert d.fmu.fmi2GetRealStatus(d.fmu.component, 2, ctypes.byref(value)) == 0  # fmi2LastSuccessfulTime
    return value.value


def test_fmi3_calls_out_of_order_are_refused_and_change_nothing(sa_unzipped):
    d = Fmi3(sa_unzipped["ErsfdDamperStandalone3"], "sm")
    f = d.fmu
    _refused(
        d, f.exitInitializationMode, text="fmi3ExitInitializationMode: not allowed in state Instantiated"
    )
    _refused(d, f.getFloat64, d.vr("Fx"), text="fmi3GetFloat64: not allowed in state Instantiated")
    _refused(d, d.step, text="fmi3DoStep: not allowed in state Instantiated")
    _refused(d, f.enterEventMode, text="no event mode")
    d.enter_init()
    _refused(d, f.enterInitializationMode, text="not allowed in state Initialization Mode")
    assert d.get("time") == [0.0]
    f.exitInitializationMode()
    _refused(d, f.enterStepMode, text="no event mode to leave")
    _refused(d, f.setFloat64, d.vr("mu"), [0.02], text="parameter mu is fixed")
    _refused(d, f.setFloat64, d.vr("time"), [1.0], text="time is the independent variable")
    _refused(d, f.setFloat64, d.vr("Fy"), [1.0], text="Fy is an output")
    _refused(d, f.getFloat32, d.vr("x"), text="the FMU has none")
    _refused(d, f.getInt32, d.vr("x"), text="is not a variable of this type")
    _refused(
        d,
        f.fmi3GetFloat64,
        f.component,
        (ctypes.c_uint32 * 1)(0),
        1,
        (ctypes.c_double * 2)(),
        2,
        text="nValues must equal nValueReferences",
    )
    assert f.getFloat32([]) == []  # an empty call of a type without variables is fine
    d.set_inputs(A)
    assert d.step(2e-4) == 0 and d.get("time") == [2e-4]
    f.terminate()
    _refused(d, d.step, text="not allowed in state Terminated")
    f.reset()
    d.enter_init()
    assert d.get("time", "x", "h_min") == [0.0, 0.0, 0.2e-3]
    d.free()


@pytest.mark.parametrize("name", SA)
def test_instantiation_checks_token_type_and_resources(sa_unzipped, name):
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(sa_unzipped[name]))
    messages = []
    resources = str(sa_unzipped[name] / "resources") + "/"
    if name.endswith("3"):
        from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3LogMessageCallback, fmi3ValueReference

        fmu = FMU3Slave(
            guid=md.guid,
            unzipDirectory=str(sa_unzipped[name]),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="t",
        )
        log = fmi3LogMessageCallback(lambda env, st, cat, msg: messages.append(msg.decode()))
        none = (fmi3ValueReference * 0)()
        for token, path, text in (
            ("{wrong}", resources, "instantiationToken is not this binary's"),
            (md.guid, "", "resourcePath is needed"),
        ):
            c = fmu.fmi3InstantiateCoSimulation(
                b"t",
                token.encode(),
                path.encode(),
                False,
                False,
                False,
                False,
                none,
                0,
                None,
                log,
                fmi3IntermediateUpdateCallback(),
            )
            assert not c and text in messages[-1], messages
        c = fmu.fmi3InstantiateModelExchange(
            b"t", md.guid.encode(), resources.encode(), False, False, None, log
        )
        assert not c and "co-simulation FMU only" in messages[-1]
        return
    fmu = FMU2Slave(
        guid="{wrong}",
        unzipDirectory=str(sa_unzipped[name]),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="t",
    )
    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, st, cat, msg: messages.append(msg.decode()))
    cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
    for guid, kind, uri, text in (
        ("{wrong}", 1, "file:///tmp", "the GUID is not this binary's"),
        (md.guid, 0, "file:///tmp", "co-simulation FMU only"),
        (md.guid, 1, "http://example.org/resources", "must be a file URI"),
    ):
        c = fmu.fmi2Instantiate(b"t", kind, guid.encode(), uri.encode(), ctypes.byref(cb), 0, 0)
        assert not c and text in messages[-1], messages
    # a resources folder without the index: refused at initialisation, naming the file
    c = fmu.fmi2Instantiate(b"t", 1, md.guid.encode(), b"file:///nonexistent%20dir", ctypes.byref(cb), 0, 0)
    assert c
    fmu.component = c
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert "cannot open the elastic ring index /nonexistent dir/rings.txt" in messages[-1]  # the default ring
    fmu.fmi2FreeInstance(c)


# ------------------------------------------------------------------ FMU state
@pytest.mark.parametrize("name", SA)
def test_fmu_state_restores_everything_any_number_of_times(sa_unzipped, name):
    d = driver(sa_unzipped[name], "st")
    d.initialize()
    d.set_inputs(A)
    assert d.step() == 0
    at_a = d.get(*INPUTS) + d.outputs()
    s = _state(d)
    d.set_inputs(B)
    assert d.step() == 0
    at_b = d.get(*INPUTS) + d.outputs()
    assert at_a != at_b
    for _ in range(3):
        _restore(d, s)
        assert d.get(*INPUTS) + d.outputs() == at_a
        d.set_inputs(B)
        assert d.step() == 0 and d.get(*INPUTS) + d.outputs() == at_b
    d.fmu.freeFMUState(s) if name.endswith("3") else d.fmu.freeFMUstate(s)
    d.free()


@pytest.mark.parametrize("name", SA)
def test_serialised_state_moves_to_another_instance_with_its_parameters(sa_unzipped, name):
    a = driver(sa_unzipped[name], "a")
    a.initialize(h_boss=0.15e-3)
    a.set_inputs(A)
    assert a.step() == 0
    data = _serialize(a, _state(a))
    size = ctypes.c_size_t()
    if name.endswith("3"):
        a.fmu.fmi3SerializedFMUStateSize(a.fmu.component, _state(a), ctypes.byref(size))
    else:
        a.fmu.fmi2SerializedFMUstateSize(a.fmu.component, _state(a), ctypes.byref(size))
    assert (
        len(data) == size.value == 8 + 4 + 4 + 64 + 59 * 8 + 4 * 4 + 7 * 64 + 3 * 4 + 4 + 512 * 8 + 4 * 8 + 4
    )  # layout in gcs_ersfd_damper.c (format 2: with the elastic ring's state and previous inputs)
    b = driver(sa_unzipped[name], "b")
    b.initialize()  # h_boss = 0.20 mm
    _restore(b, _deserialize(b, data))  # the state's parameters: the 0.15 mm surrogate is loaded
    assert b.get("h_boss") == [0.15e-3] and b.outputs() == a.outputs()
    for st in (B, A):
        a.set_inputs(st)
        b.set_inputs(st)
        assert a.step() == 0 and b.step() == 0
        assert b.outputs() == a.outputs()
    a.free()
    b.free()


@pytest.mark.parametrize("name", SA)
def test_broken_serialised_states_are_refused_with_the_reason(sa_unzipped, name):
    d = driver(sa_unzipped[name], "z")
    d.initialize()
    data = bytearray(_serialize(d, _state(d)))
    other = "ErsfdDamperStandalone" if name.endswith("3") else "ErsfdDamperStandalone3"
    o = driver(sa_unzipped[other], "o")
    o.initialize()
    foreign = _serialize(o, _state(o))
    o.free()
    flipped = bytearray(data)
    flipped[200] ^= 0x01
    version = bytearray(data)
    version[8] = 1  # this binary writes format 2
    cases = [
        (bytes(flipped), "corrupt (checksum mismatch)"),
        (bytes(version), "another format version"),
        (bytes(data[:-1]), "wrong size"),
        (b"NOTSTATE" + bytes(data[8:]), "not a serialised ErsfdDamperStandalone state"),
        (foreign, "another FMU (instantiation token differs)"),
    ]
    for blob, text in cases:
        with pytest.raises(FMICallException):
            _deserialize(d, blob)
        assert text in d.texts("error")[-1], (text, d.texts()[-1])
    _restore(d, _deserialize(d, bytes(data)))  # the good one still works
    d.free()


def test_get_fmu_state_overwrites_a_state_passed_in(sa_unzipped):
    d = Fmi2(sa_unzipped["ErsfdDamperStandalone"], "ow")
    d.initialize()
    d.set_inputs(A)
    assert d.step() == 0
    s = d.fmu.getFMUstate()
    first = s.value
    d.set_inputs(B)
    assert d.step() == 0
    at_b = d.outputs()
    reuse = fmi2FMUstate(first)
    assert d.fmu.fmi2GetFMUstate(d.fmu.component, ctypes.byref(reuse)) == 0
    assert reuse.value == first  # overwritten in place
    d.set_inputs(A)
    assert d.step() == 0
    d.fmu.setFMUstate(reuse)
    assert d.outputs() == at_b
    _refused(d, d.fmu.fmi2SetFMUstate, d.fmu.component, None, text="not an FMU state of this FMU")
    d.free()


# ------------------------------------------------------------------ memory, logging
def test_no_memory_is_allocated_in_do_step(sa_unzipped):
    d = Fmi2(sa_unzipped["ErsfdDamperStandalone"], "mem")
    assert d.n_alloc >= 1  # the instance comes from the host's allocator
    d.initialize()
    after_init = d.n_alloc
    assert after_init >= 4  # the surrogate's arrays
    for k in range(2000):
        d.set_inputs((1e-4 * math.cos(0.01 * k), 1e-4 * math.sin(0.01 * k), 0.03, -0.01))
        assert d.step() == 0
        d.outputs()
    d.set(x=math.nan)
    assert d.step() == 2  # a refused step (message formatted into the instance's buffer)
    assert d.n_alloc == after_init and d.n_free == 0
    d.free()
    assert d.n_free == d.n_alloc  # everything handed back


@pytest.mark.parametrize("name", SA)
def test_logging_goes_through_the_host_and_follows_set_debug_logging(sa_unzipped, name):
    quiet = driver(sa_unzipped[name], "q", logging=False)
    with pytest.raises(FMICallException):
        quiet.initialize(L=0.031)
    assert quiet.texts("error"), "errors reach the host even with loggingOn = false"
    quiet.free()
    d = driver(sa_unzipped[name], "v")
    d.initialize()
    f = d.fmu
    set_logging = f.fmi3SetDebugLogging if name.endswith("3") else f.fmi2SetDebugLogging
    cats = (ctypes.c_char_p * 2)(b"logStatusError", b"logAll")
    assert call_status(set_logging, f.component, False, 2, cats) == 0
    d.set(x=math.inf)
    assert d.step() == 2 and not d.texts("error")  # category switched off
    assert call_status(set_logging, f.component, True, 0, None) == 0  # every category on again
    bad = (ctypes.c_char_p * 1)(b"logEverything")
    with pytest.raises(FMICallException):
        set_logging(f.component, True, 1, bad)
    assert "unknown log category logEverything" in d.texts()[-1]
    d.free()


def test_fmi2_messages_are_printf_safe(sa_unzipped):
    d = Fmi2(sa_unzipped["ErsfdDamperStandalone"], "100%d")
    with pytest.raises(FMICallException):
        d.initialize(L=0.031)
    # the FMU doubles the '%' (the logger's message is a printf format); the host's formatting (the
    # tests' driver formats as FMI 2.0 says) gives the instance name back as it was given
    assert d.texts("error")[0].startswith("100%d initialisation:")
    d.free()
