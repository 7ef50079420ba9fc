"""The tests' one fmpy driver: an extracted FMI 2.0 or 3.0 co-simulation FMU driven by variable names,
the messages it logs kept, the FMI status of every call returned.

The suites' helpers adapt it to their conventions: ``tests/fmu/fmu_helpers.py`` (``FmpySlave``: fmpy
raises from discard on, messages as ``(status, text)``), ``tests/standalone/sa_helpers.py`` (``Fmi2``,
``Fmi3``: raises from error on, the memory callbacks counted) and ``tests/rigid_rotor/rr_helpers.py``
(``Rotor``: statuses as words, never raises).
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.fmi3 import FMU3Slave
from gearcosim.cosim.fmi_logger import make_callbacks

STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}

#: The source's damper (kinematic ring, half-Sommerfeld film, its surrogate): what a damper FMU is set to
#: right after instantiation unless the driver is made with ``source_ring=False``. The FMUs' default is
#: the elastic ring (``ring = "elastic"``, ``film = "2pi"``, ``backend = "auto"``); the suites test the
#: kinematic ring's FMI behaviour on these settings and the elastic ring's where a test says so.
SOURCE_RING = {"ring": "kinematic", "film": "pi", "backend": "surrogate"}

_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


def call_status(function, *args, raise_from: int = 3) -> int:
    """Call one of fmpy's FMI functions: its status (0 ok, 1 warning, 2 discard, ...); a status of
    ``raise_from`` or worse raises fmpy's ``FMICallException``."""
    try:
        return int(function(*args) or 0)
    except FMICallException as exc:
        if exc.status >= raise_from:
            raise
        return int(exc.status)


class FmuDriver:
    """One instance of an extracted FMU through fmpy's ``FMU2Slave`` or ``FMU3Slave``.

    Parameters
    ----------
    unzipdir : Path
        The extracted FMU.
    instance_name : str
    logging : bool
        ``loggingOn`` of the instantiation; the messages logged land in :attr:`messages` as
        ``(status, category, text)``.
    guid : str, optional
        Instead of the model description's (FMI 2.0: an instantiation with a wrong GUID).
    messages : list, optional
        The list to log into (shared between instances).
    count_memory : bool
        FMI 2.0: the host's memory callbacks are libc's ``calloc``/``free`` counted in
        :attr:`n_alloc`, :attr:`n_free` (else fmpy's defaults).
    raise_from : int
        Statuses of this or worse raise fmpy's ``FMICallException`` (fmpy's own rule is 2).
    source_ring : bool
        Set a damper FMU (one with a ``ring`` variable) to :data:`SOURCE_RING` right after
        instantiation (default); False leaves the FMU's own start values.
    """

    #: ``noSetFMUStatePriorToCurrentPoint`` of FMI 2.0's ``doStep``.
    NO_SET_PRIOR = True

    def __init__(
        self,
        unzipdir: Path,
        instance_name: str = "inst",
        *,
        logging: bool = True,
        guid: str | None = None,
        messages: list | None = None,
        count_memory: bool = False,
        raise_from: int = 3,
        source_ring: bool = True,
    ) -> None:
        self.md = read_model_description(str(unzipdir))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[str, str, str]] = [] if messages is None else messages
        self.raise_from = raise_from
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.time = 0.0
        self.n_alloc = self.n_free = 0
        self._freed = False
        cls = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = cls(
            guid=self.md.guid if guid is None else guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        if self.fmi3:
            self.fmu.instantiate(loggingOn=logging, logMessage=self._log3)
        else:
            self._instantiate2(logging, count_memory)
        if source_ring and "ring" in self.vars:
            self.set(**SOURCE_RING)

    def _instantiate2(self, logging: bool, count_memory: bool) -> None:
        # FMI 2.0's message is a printf format with arguments: formatted by the master's own logger
        # callbacks (gearcosim.cosim.fmi_logger), routed to this instance
        cb, self._log_key = make_callbacks(self._log_text)
        if count_memory:
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(self._alloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(self._free)
        else:
            cb.allocateMemory = defaultCallbacks.allocateMemory
            cb.freeMemory = defaultCallbacks.freeMemory
        self._callbacks = cb  # keep the ctypes callbacks alive
        self.fmu.instantiate(callbacks=cb, loggingOn=logging)

    # ------------------------------------------------------------------ callbacks of the instance
    def _record(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = message.decode(errors="replace") if message is not None else ""
        kind = category.decode(errors="replace") if category is not None else ""  # NULL: no category
        self.messages.append(self._entry(STATUS.get(status, str(status)), kind, text))

    def _entry(self, status: str, category: str, text: str) -> tuple:
        """One item of :attr:`messages`."""
        return (status, category, text)

    def _log_text(self, status: int, category: str, text: str) -> None:
        self._record(status, category.encode(), text.encode())

    def _log3(self, env, status, category, message) -> None:
        self._record(status, category, message)

    def _alloc(self, n, size):
        self.n_alloc += 1
        return _libc.calloc(n, size)

    def _free(self, p) -> None:
        self.n_free += 1
        _libc.free(p)

    # -------------------------------------------------------------------------------- by names
    def call(self, function, *args) -> int:
        """:func:`call_status` with this driver's :attr:`raise_from`."""
        return call_status(function, *args, raise_from=self.raise_from)

    def vr(self, *names: str) -> list[int]:
        return [self.vars[n].valueReference for n in names]

    def texts(self, status: str | None = None) -> list[str]:
        """The logged messages (of one status)."""
        return [m[-1] for m in self.messages if status is None or m[0] == status]

    def errors(self) -> list[str]:
        """The messages logged with status error so far."""
        return self.texts("error")

    def set(self, **values: Any) -> int:
        """Set variables by name, in order; the worst status (setting stops at a discard or worse)."""
        worst = 0
        for name, value in values.items():
            v = self.vars[name]
            setter, typed = self._setter(v.type)
            worst = max(worst, self.call(setter, [v.valueReference], [typed(value)]))
            if worst >= 2:
                break
        return worst

    def _setter(self, kind: str):
        f = self.fmu
        table = {
            "Real": (f.setReal, float) if not self.fmi3 else None,
            "Float64": (getattr(f, "setFloat64", None), float),
            "Integer": (f.setInteger, int) if not self.fmi3 else None,
            "Enumeration": (f.setInteger, int) if not self.fmi3 else None,
            "Int32": (getattr(f, "setInt32", None), int),
            "Boolean": (f.setBoolean, bool),
            "String": (f.setString, str),
        }
        entry = table.get(kind)
        if entry is None or entry[0] is None:  # pragma: no cover
            raise TypeError(f"variables of type {kind} are not supported here")
        return entry

    def get(self, *names: str) -> list[float]:
        """Real (FMI 2.0) or Float64 (FMI 3.0) values by name."""
        vrs = self.vr(*names)
        return self.fmu.getFloat64(vrs) if self.fmi3 else self.fmu.getReal(vrs)

    # ----------------------------------------------------------------------------- life cycle
    def enter_init(self, start_time: float = 0.0) -> None:
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=start_time)
        else:
            self.fmu.setupExperiment(startTime=start_time)
            self.fmu.enterInitializationMode()

    def initialize(self, start_time: float = 0.0, **start: Any) -> None:
        """Enter initialization mode, set ``start``, exit; the time is ``start_time``."""
        self.enter_init(start_time)
        self.set(**start)
        self.fmu.exitInitializationMode()
        self.time = start_time

    def step(self, h: float) -> int:
        """``doStep(time, h)``: the status; the time advances unless the step was refused."""
        if self.fmi3:
            flags = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
            refs = [ctypes.byref(x) for x in flags]
            status = self.call(self.fmu.fmi3DoStep, self.fmu.component, self.time, h, False, *refs)
            assert not (flags[0].value or flags[1].value or flags[2].value)  # no event, no early return
            if status <= 1:
                self.time += h
            assert flags[3].value == self.time
            return status
        status = self.call(self.fmu.fmi2DoStep, self.fmu.component, self.time, h, self.NO_SET_PRIOR)
        if status <= 1:
            self.time += h
        return status

    def free(self, terminate: bool = False) -> None:
        """Free the instance (once), optionally terminating it first, and keep the shared library
        loaded (no ``dlclose``: unloading pythonfmu's library occasionally corrupts the heap, seen as
        an abort at process exit, docs/fmus.md)."""
        if self._freed or self.fmu is None:
            return
        self._freed = True
        if terminate:
            try:
                self.fmu.terminate()
            except Exception:
                pass
        if self.fmi3:
            self.fmu.fmi3FreeInstance(self.fmu.component)
        else:
            self.fmu.fmi2FreeInstance(self.fmu.component)


__all__ = ["STATUS", "FmuDriver", "call_status"]
