"""Call an extracted Python FMU's binary with NULL and foreign arguments, straight through ctypes.

Run as a script in its own process (a segmentation fault then ends this process, not pytest):
``python wrapper_probe.py UNZIPDIR``. It instantiates the FMU with a logger that records every message,
then runs each case of :data:`CASES` in order and prints one JSON line per case, flushed at once:
``{"case": name, "status": int, "log": [messages logged during the call], ...}``; the last line is
``{"case": "done"}``. A crash shows as a missing ``done`` and the last case printed before it. The
messages are formatted as FMI 2.0 says (a printf format and its arguments: fmpy's C proxy in front of
the Python logger; the wrapper passes its text as the argument of ``"%s"``).
"""

from __future__ import annotations

import ctypes
import json
import sys
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

from fmpy import read_model_description
from fmpy.fmi2 import (
    defaultCallbacks,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

MESSAGES: list[str] = []


def _log(env, name, status, category, message) -> None:
    MESSAGES.append(message.decode(errors="replace") if message else "")


def emit(case: str, status: int | None = None, **extra) -> None:
    """Print one case's result (and the messages logged since the last one)."""
    print(json.dumps({"case": case, "status": status, "log": list(MESSAGES), **extra}), flush=True)
    MESSAGES.clear()


def main(unzipdir: Path) -> None:
    md = read_model_description(str(unzipdir))
    ident = md.coSimulation.modelIdentifier
    lib = ctypes.CDLL(str(unzipdir / "binaries" / "linux64" / f"{ident}.so"))
    for name in (
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetReal",
        "fmi2SetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetString",
        "fmi2SetDebugLogging",
        "fmi2GetBooleanStatus",
        "fmi2GetRealStatus",
        "fmi2GetStatus",
        "fmi2DoStep",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
    ):
        getattr(lib, name).restype = c_int
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]
    lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
    lib.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
    lib.fmi2SerializeFMUstate.argtypes = [c_void_p, c_void_p, c_void_p, c_size_t]
    lib.fmi2DeSerializeFMUstate.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
    lib.fmi2SerializedFMUstateSize.argtypes = [c_void_p, c_void_p, c_void_p]
    lib.fmi2GetRealStatus.argtypes = [c_void_p, c_int, c_void_p]
    lib.fmi2GetBooleanStatus.argtypes = [c_void_p, c_int, c_void_p]
    lib.fmi2GetStatus.argtypes = [c_void_p, c_int, c_void_p]
    lib.fmi2SetDebugLogging.argtypes = [c_void_p, c_int, c_size_t, c_void_p]
    for name in ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString"):
        getattr(lib, name).argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
    lib.fmi2SetString.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
    for name in ("fmi2GetFMUstate", "fmi2FreeFMUstate", "fmi2SetFMUstate"):
        getattr(lib, name).argtypes = [c_void_p, c_void_p]
    for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset"):
        getattr(lib, name).argtypes = [c_void_p]

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(_log)
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    addLoggerProxy(byref(callbacks))  # formats the message (this process has no other FMU)
    uri = (unzipdir / "resources").resolve().as_uri().encode()
    guid = md.guid.encode()
    name = b"probe"

    # fmi2Instantiate with each required pointer NULL: no instance, a message, no crash
    no_alloc = fmi2CallbackFunctions()
    no_alloc.logger = fmi2CallbackLoggerTYPE(_log)
    no_alloc.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
    no_alloc.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
    addLoggerProxy(byref(no_alloc))
    for case, args in {
        "Instantiate(functions=NULL)": (name, 1, guid, uri, None),
        "Instantiate(instanceName=NULL)": (None, 1, guid, uri, byref(callbacks)),
        "Instantiate(fmuGUID=NULL)": (name, 1, None, uri, byref(callbacks)),
        "Instantiate(fmuResourceLocation=NULL)": (name, 1, guid, None, byref(callbacks)),
        "Instantiate(allocateMemory=NULL)": (name, 1, guid, uri, byref(no_alloc)),
    }.items():
        emit(case, instance=bool(lib.fmi2Instantiate(*args, 0, 1)))

    c = lib.fmi2Instantiate(name, 1, guid, uri, byref(callbacks), 0, 1)
    if not c:
        emit("Instantiate", instance=False)
        return
    lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
    lib.fmi2EnterInitializationMode(c)
    lib.fmi2ExitInitializationMode(c)
    MESSAGES.clear()

    state = c_void_p()
    emit("GetFMUstate(valid)", lib.fmi2GetFMUstate(c, byref(state)))
    size = c_size_t()
    emit(
        "SerializedFMUstateSize(valid)",
        lib.fmi2SerializedFMUstateSize(c, state, byref(size)),
        size=size.value,
    )
    n = size.value

    # the component NULL: fmi2Error for every function that takes one
    emit("DoStep(c=NULL)", lib.fmi2DoStep(None, 0.0, 1e-5, 1))
    emit("GetFMUstate(c=NULL)", lib.fmi2GetFMUstate(None, byref(c_void_p())))
    emit("SetFMUstate(c=NULL)", lib.fmi2SetFMUstate(None, state))
    emit("Terminate(c=NULL)", lib.fmi2Terminate(None))
    emit("GetReal(c=NULL)", lib.fmi2GetReal(None, (c_uint * 1)(0), 1, (c_double * 1)()))

    # the FMU state functions
    emit("GetFMUstate(FMUstate=NULL)", lib.fmi2GetFMUstate(c, None))
    emit("FreeFMUstate(FMUstate=NULL)", lib.fmi2FreeFMUstate(c, None))
    emit("SetFMUstate(NULL)", lib.fmi2SetFMUstate(c, None))
    emit("SetFMUstate(foreign)", lib.fmi2SetFMUstate(c, c_void_p(0x1234)))
    emit("SerializedFMUstateSize(size=NULL)", lib.fmi2SerializedFMUstateSize(c, state, None))
    emit("SerializedFMUstateSize(state=NULL)", lib.fmi2SerializedFMUstateSize(c, None, byref(size)))
    buf = (ctypes.c_ubyte * (n + 64))(*([0xAB] * (n + 64)))
    status = lib.fmi2SerializeFMUstate(c, state, buf, 4)
    emit("SerializeFMUstate(size=4)", status, untouched=all(b == 0xAB for b in buf))
    status = lib.fmi2SerializeFMUstate(c, state, buf, n - 1)
    emit("SerializeFMUstate(size=n-1)", status, untouched=all(b == 0xAB for b in buf))
    emit("SerializeFMUstate(bytes=NULL)", lib.fmi2SerializeFMUstate(c, state, None, n))
    emit("SerializeFMUstate(state=NULL)", lib.fmi2SerializeFMUstate(c, None, buf, n + 64))
    status = lib.fmi2SerializeFMUstate(c, state, buf, n + 64)
    emit("SerializeFMUstate(size=n+64)", status, tail_untouched=all(b == 0xAB for b in buf[n:]))
    data = bytes(buf[:n])
    emit("DeSerializeFMUstate(FMUstate=NULL)", lib.fmi2DeSerializeFMUstate(c, data, n, None))
    emit("DeSerializeFMUstate(bytes=NULL)", lib.fmi2DeSerializeFMUstate(c, None, n, byref(c_void_p())))
    restored = c_void_p()
    emit("DeSerializeFMUstate(valid)", lib.fmi2DeSerializeFMUstate(c, data, n, byref(restored)))
    emit("SetFMUstate(deserialized)", lib.fmi2SetFMUstate(c, restored))
    emit("FreeFMUstate(valid)", lib.fmi2FreeFMUstate(c, byref(restored)), nulled=restored.value is None)
    emit("FreeFMUstate(*FMUstate=NULL)", lib.fmi2FreeFMUstate(c, byref(restored)))
    freed = c_void_p(state.value)
    lib.fmi2FreeFMUstate(c, byref(state))
    emit("SetFMUstate(freed)", lib.fmi2SetFMUstate(c, freed))
    emit("FreeFMUstate(freed)", lib.fmi2FreeFMUstate(c, byref(freed)))

    # arrays and status values
    vr = (c_uint * 1)(md.modelVariables[0].valueReference)
    emit("GetReal(vr=NULL)", lib.fmi2GetReal(c, None, 1, (c_double * 1)()))
    emit("GetReal(value=NULL)", lib.fmi2GetReal(c, vr, 1, None))
    emit("SetReal(value=NULL)", lib.fmi2SetReal(c, vr, 1, None))
    emit("GetInteger(value=NULL)", lib.fmi2GetInteger(c, vr, 1, None))
    emit("GetBoolean(vr=NULL)", lib.fmi2GetBoolean(c, None, 1, (c_int * 1)()))
    emit("GetString(value=NULL)", lib.fmi2GetString(c, vr, 1, None))
    emit("SetString(value[0]=NULL)", lib.fmi2SetString(c, vr, 1, (c_char_p * 1)(None)))
    emit("SetDebugLogging(categories=NULL)", lib.fmi2SetDebugLogging(c, 1, 2, None))
    emit("GetBooleanStatus(value=NULL)", lib.fmi2GetBooleanStatus(c, 3, None))
    emit("GetRealStatus(value=NULL)", lib.fmi2GetRealStatus(c, 2, None))
    emit("GetStatus(value=NULL)", lib.fmi2GetStatus(c, 0, None))
    emit("GetReal(nvr=0, NULL arrays)", lib.fmi2GetReal(c, None, 0, None))

    # the instance still works
    h = md.defaultExperiment.stepSize if md.defaultExperiment and md.defaultExperiment.stepSize else 1e-5
    emit("DoStep(after)", lib.fmi2DoStep(c, 0.0, float(h), 1))
    lib.fmi2Terminate(c)
    lib.fmi2FreeInstance.argtypes = [c_void_p]
    lib.fmi2FreeInstance(c)
    emit("done")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
