"""Thin fmpy drivers of the standalone damper FMUs for the tests: names instead of value references, the log
messages captured, and (FMI 2.0) the host's memory callbacks counted."""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave

STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}
INPUTS = ("x", "y", "vx", "vy")
OUTPUTS = ("Fx", "Fy", "eps", "beta", "h_min", "p_max_inner", "p_max_outer", "Fx_outer", "Fy_outer")

_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


def call_status(function, *args) -> int:
    """Call one of fmpy's FMI functions; its status (0 ok, 1 warning, 2 discard), raising on error/fatal."""
    try:
        return int(function(*args) or 0)
    except FMICallException as exc:
        if exc.status == 2:
            return 2
        raise


class Driver:
    """Shared parts of the FMI 2.0 and 3.0 drivers."""

    fmu: Any
    vars: dict

    def __init__(self, unzipdir: Path) -> None:
        self.md = read_model_description(str(unzipdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[str, str, str]] = []  # (status, category, message)
        self.time = 0.0

    def vr(self, *names: str) -> list[int]:
        return [self.vars[n].valueReference for n in names]

    def texts(self, status: str | None = None) -> list[str]:
        """The logged messages (of one status)."""
        return [m for s, _, m in self.messages if status is None or s == status]

    def initialize(self, start_time: float = 0.0, **start: Any) -> None:
        self.enter_init(start_time)
        self.set(**start)
        self.fmu.exitInitializationMode()
        self.time = start_time

    def set_inputs(self, state) -> None:
        self.set(**dict(zip(INPUTS, state, strict=True)))

    def outputs(self) -> list[float]:
        return self.get(*OUTPUTS)


class Fmi2(Driver):
    """One instance of an FMI 2.0 FMU through fmpy's ``FMU2Slave``; ``n_alloc``/``n_free`` count the
    calls of the memory callbacks."""

    def __init__(self, unzipdir: Path, instance_name: str = "inst", logging: bool = True) -> None:
        super().__init__(unzipdir)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.n_alloc = self.n_free = 0

        def logger(env, name, status, category, message):
            self.messages.append((STATUS.get(status, str(status)), category.decode(), message.decode()))

        def alloc(n, size):
            self.n_alloc += 1
            return _libc.calloc(n, size)

        def free(p):
            self.n_free += 1
            _libc.free(p)

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(alloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = cb  # keep the ctypes callbacks alive
        self.fmu.instantiate(callbacks=cb, loggingOn=logging)

    def enter_init(self, start_time: float = 0.0) -> None:
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()

    def set(self, **values: Any) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal(self.vr(*names))

    def saturated(self) -> bool:
        return bool(self.fmu.getBoolean(self.vr("saturated"))[0])

    def step(self, h: float = 1e-4) -> int:
        """doStep; returns the status (0 ok, 2 discard), raises FMICallException on error."""
        status = call_status(self.fmu.fmi2DoStep, self.fmu.component, self.time, h, 0)
        if status == 0:
            self.time += h
        return status

    def free(self) -> None:
        if self.fmu is not None:
            self.fmu.fmi2FreeInstance(self.fmu.component)
            self.fmu = None


class Fmi3(Driver):
    """One instance of an FMI 3.0 FMU through fmpy's ``FMU3Slave``."""

    def __init__(self, unzipdir: Path, instance_name: str = "inst", logging: bool = True) -> None:
        super().__init__(unzipdir)
        self.fmu = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )

        def log(env, status, category, message):
            self.messages.append((STATUS.get(status, str(status)), category.decode(), message.decode()))

        self.fmu.instantiate(loggingOn=logging, logMessage=log)

    def enter_init(self, start_time: float = 0.0) -> None:
        self.fmu.enterInitializationMode(startTime=start_time)

    def set(self, **values: Any) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Float64":
                self.fmu.setFloat64([v.valueReference], [float(value)])
            elif v.type == "Int32":
                self.fmu.setInt32([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getFloat64(self.vr(*names))

    def saturated(self) -> bool:
        return bool(self.fmu.getBoolean(self.vr("saturated"))[0])

    def step(self, h: float = 1e-4) -> int:
        ev, term, early, last = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
        refs = (ctypes.byref(ev), ctypes.byref(term), ctypes.byref(early), ctypes.byref(last))
        status = call_status(self.fmu.fmi3DoStep, self.fmu.component, self.time, h, False, *refs)
        assert not (ev.value or term.value or early.value)
        if status == 0:
            self.time += h
        assert last.value == self.time
        return status

    def free(self) -> None:
        if self.fmu is not None:
            self.fmu.fmi3FreeInstance(self.fmu.component)
            self.fmu = None


def reference(state, **params) -> list[float]:
    """The Python damper slave's outputs at one state (in this process, the same surrogate)."""
    from ersfd_damper_slave import ErsfdDamper

    ref = ErsfdDamper(instance_name="ref")
    for k, v in params.items():
        setattr(ref, k, v)
    ref.setup_experiment(0.0, None, None)
    ref.enter_initialization_mode()
    ref.exit_initialization_mode()
    ref.x, ref.y, ref.vx, ref.vy = state
    assert ref.do_step(0.0, 1e-4)
    return [getattr(ref, n) for n in OUTPUTS]


def close(a, b, rtol=1e-9) -> bool:
    scale = max(abs(v) for v in b)
    return all(abs(x - y) <= rtol * scale for x, y in zip(a, b, strict=True))


def driver(unzipdir: Path, instance_name: str = "inst", logging: bool = True) -> Fmi2 | Fmi3:
    """The driver of the FMU's FMI version."""
    version = read_model_description(str(unzipdir)).fmiVersion
    cls = Fmi3 if version.startswith("3") else Fmi2
    return cls(unzipdir, instance_name, logging)


__all__ = ["INPUTS", "OUTPUTS", "STATUS", "Fmi2", "Fmi3", "call_status", "close", "driver", "reference"]
