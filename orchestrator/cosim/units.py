"""Units: one interface over which the master runs, with an FMU and an in-process implementation.

A :class:`Unit` is one simulator in the coupled system (the gear, a damper, a user's bearing...). It
exposes FMI 2.0 co-simulation semantics, nothing more:

- a variable table (name, causality, variability, type, start, description);
- ``initialize`` (instantiate, set parameters, initialization mode), with a hook between entering and
  leaving initialization mode so the master can set consistent initial inputs;
- ``set_real`` / ``get_real`` through pre-resolved :class:`Channel` objects (value references and
  buffers resolved once, so the per-step cost is one call), and ``set_values`` / ``get_values`` for a
  channel of any FMI type (Integer, with Enumerations, Boolean, String; Real goes to the fast path);
- ``do_step(t, h)``;
- ``get_state`` / ``set_state`` / ``free_state`` (FMU state for rollback), and
  ``serialize_state`` / ``restore_serialized_state`` (the state as bytes, read back by a new instance
  in another process: a run's resume file, :mod:`gearcosim.run.resume`);
- ``terminate``.

Implementations:

- :class:`FmuUnit` drives an ``.fmu`` file through fmpy's FMI 2.0 API (:class:`fmpy.fmi2.FMU2Slave`);
  any FMI 2.0 co-simulation FMU works, not only ours.
- :class:`InProcessUnit` drives a pythonfmu ``Fmi2Slave`` subclass instantiated directly in this
  process, with the same calls the pythonfmu C wrapper makes (``setup_experiment``,
  ``enter_initialization_mode``, ``do_step``, ``_get_fmu_state`` ...), so both paths run the same code.

Decisions (also in docs/orchestrator.md):

- The master sets inputs before ``do_step(t, h)`` as the values at the END of the step (t + h). FMI
  2.0 reads them as values at t; a unit that offers the other reading declares the Boolean parameter
  ``inputs_at_step_end`` (our gear FMU), and the master initialises it with true
  (:data:`gearcosim.cosim.master.STEP_END_INPUTS`): the unit then interpolates between the value it
  held at t (set before the previous step or during initialization) and the new value. This is what
  makes the iterated coupling second-order.
- A unit flagged ``memoryless`` has outputs that depend only on its current inputs and parameters (our
  ERSFD damper); the master then skips saving and restoring its state. Every other unit that takes part
  in an iteration must support FMU state (``canGetAndSetFMUstate``), checked by the scenario validator.
"""

from __future__ import annotations

import ctypes
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.cosim.interface import (
    Interface,
    UnitError,
    UnitTerminated,
    Variable,
    describe_fmu,
    describe_slave,
)
from gearcosim.cosim.tempdirs import OwnedDir, unpack_fmu
from gearcosim.status import value_text

#: FMI 2.0 values (fmi2Status, fmi2StatusKind) used without importing fmpy at module load.
_FMI2_DISCARD, _FMI2_TERMINATED = 2, 3
#: fmi2StatusKind fmi2LastSuccessfulTime.
_FMI2_LAST_SUCCESSFUL_TIME = 2

__all__ = [
    "Channel",
    "FmuUnit",
    "InProcessUnit",
    "Unit",
    "UnitError",
    "Variable",
    "describe_fmu",
    "describe_slave",
]


#: C type of one value of each FMI 2.0 type (``fmi2TypesPlatform.h``: fmi2Integer and fmi2Boolean are
#: ``int``, fmi2String is ``const char*``).
_C_TYPES = {
    "Real": ctypes.c_double,
    "Integer": ctypes.c_int,
    "Boolean": ctypes.c_int,
    "String": ctypes.c_char_p,
}
_NP_TYPES = {"Real": np.float64, "Integer": np.intc, "Boolean": np.intc}


class Channel:
    """A fixed list of variables of one unit and one type, resolved once for fast repeated access.

    Attributes
    ----------
    names : tuple of str
    value_references : tuple of int
    type : str
        ``Real`` (default), ``Integer`` (Enumerations too), ``Boolean`` or ``String``.
    """

    def __init__(self, names: Sequence[str], value_references: Sequence[int], type: str = "Real") -> None:
        if type not in _C_TYPES:
            raise ValueError(f"channel type {type!r}: allowed {', '.join(_C_TYPES)}")
        self.names = tuple(names)
        self.value_references = tuple(int(v) for v in value_references)
        self.type = type
        n = len(self.names)
        self._c_vr = (ctypes.c_uint * n)(*self.value_references)
        self._c_val = (_C_TYPES[type] * n)()
        if type == "String":
            self._np_val = np.zeros(0)
        else:
            self._np_val = np.frombuffer(self._c_val, dtype=_NP_TYPES[type]) if n else np.zeros(0)

    def __len__(self) -> int:
        return len(self.names)


class Unit(ABC):
    """One simulator in the coupled system, with FMI 2.0 co-simulation semantics.

    Parameters
    ----------
    name : str
        Instance name in the scenario (``gear``, ``damper_p``...).
    interface : Interface
    memoryless : bool
        The unit's outputs depend only on its current inputs and parameters; the master does not save
        and restore its state.
    """

    def __init__(self, name: str, interface: Interface, memoryless: bool = False) -> None:
        self.name = name
        self.interface = interface
        self.memoryless = memoryless
        self.time = math.nan

    # -- description ------------------------------------------------------------------------------
    @property
    def variables(self) -> dict[str, Variable]:
        """Variable table by name."""
        return self.interface.variables

    @property
    def inputs(self) -> list[str]:
        return self.interface.names("input")

    @property
    def outputs(self) -> list[str]:
        return self.interface.names("output")

    @property
    def parameters(self) -> list[str]:
        return self.interface.names("parameter")

    def channel(self, names: Iterable[str], type: str = "Real") -> Channel:
        """Resolve variables of one FMI type (``Real`` by default; Enumerations are ``Integer``) by
        name into a :class:`Channel`."""
        names = list(names)
        refs = []
        for n in names:
            var = self.variables.get(n)
            if var is None:
                raise UnitError(f"unit {self.name!r} has no variable {n!r}")
            if var.base_type != type:
                raise UnitError(f"unit {self.name!r}: variable {n!r} is {var.label}, not {type}")
            refs.append(var.value_reference)
        return Channel(names, refs, type)

    # -- life cycle -------------------------------------------------------------------------------
    def initialize(
        self,
        start_time: float,
        stop_time: float | None,
        parameters: Mapping[str, Any],
        in_initialization: Callable[[Unit], None] | None = None,
    ) -> None:
        """Instantiate, set parameters and run initialization mode.

        Parameters
        ----------
        start_time, stop_time : float
            Simulation span (s).
        parameters : mapping
            Parameter values by FMU variable name (already converted to SI and to the variable type).
        in_initialization : callable, optional
            Called with this unit between entering and exiting initialization mode (set initial inputs,
            read initial outputs).
        """
        self._instantiate()
        self._setup(start_time, stop_time)
        for pname, value in parameters.items():
            self.set_value(pname, value)
        self._enter_init()
        if in_initialization is not None:
            in_initialization(self)
        self._exit_init()
        self.time = start_time

    def set_value(self, name: str, value: Any) -> None:
        """Set one variable of any type by name (parameters, start values)."""
        var = self.variables.get(name)
        if var is None:
            raise UnitError(f"unit {self.name!r} has no variable {name!r}")
        if var.type == "Real":
            value = float(value)
        elif var.type in ("Integer", "Enumeration"):
            value = int(value)
        elif var.type == "Boolean":
            value = bool(value)
        else:
            value = str(value)
        try:
            self._set_typed(var, value)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r} refused {name} = {value_text(value)}: {exc}") from exc

    def get_value(self, name: str) -> Any:
        """Get one variable of any type by name."""
        var = self.variables.get(name)
        if var is None:
            raise UnitError(f"unit {self.name!r} has no variable {name!r}")
        return self._get_typed(var)

    @abstractmethod
    def set_real(self, channel: Channel, values: np.ndarray) -> None:
        """Set the Real variables of ``channel`` to ``values``."""

    @abstractmethod
    def get_real(self, channel: Channel) -> np.ndarray:
        """Get the Real variables of ``channel`` (a new array)."""

    def set_values(self, channel: Channel, values: Sequence[Any]) -> None:
        """Set the variables of a channel of any type: Reals (as :meth:`set_real`), Integers,
        Booleans (any truthy value is true) or Strings."""
        if channel.type == "Real":
            self.set_real(channel, np.asarray(values, dtype=np.float64))
            return
        try:
            self._set_channel(channel, values)
        except UnitError:
            raise
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: set{channel.type} {channel.names} failed: {exc}") from exc

    def get_values(self, channel: Channel) -> np.ndarray | list[str]:
        """Get the variables of a channel of any type: float64, int32 or bool arrays, or a list of str."""
        if channel.type == "Real":
            return self.get_real(channel)
        try:
            return self._get_channel(channel)
        except UnitError:
            raise
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: get{channel.type} {channel.names} failed: {exc}") from exc

    @abstractmethod
    def _set_channel(self, channel: Channel, values: Sequence[Any]) -> None:
        """Set an Integer, Boolean or String channel."""

    @abstractmethod
    def _get_channel(self, channel: Channel) -> np.ndarray | list[str]:
        """Get an Integer, Boolean or String channel."""

    @abstractmethod
    def do_step(self, t: float, h: float, rollback_possible: bool = True) -> None:
        """Advance from ``t`` by ``h`` seconds; raise :class:`UnitError` if the unit fails."""

    @abstractmethod
    def get_state(self) -> Any:
        """Save the full unit state; the token is freed with :meth:`free_state`."""

    @abstractmethod
    def set_state(self, state: Any) -> None:
        """Restore a state saved by :meth:`get_state` (may be restored many times)."""

    def free_state(self, state: Any) -> None:
        """Release a saved state (the default keeps nothing to release)."""
        del state

    def serialize_state(self) -> bytes:
        """The unit's current state as bytes (FMI ``fmi2GetFMUstate`` + ``fmi2SerializeFMUstate``).

        Raises
        ------
        UnitError
            The unit cannot serialize its state (``canSerializeFMUstate`` false), or the call failed.
        """
        raise UnitError(f"unit {self.name!r} cannot serialize its state (canSerializeFMUstate)")

    def restore_serialized_state(self, data: bytes) -> None:
        """Restore a state from :meth:`serialize_state` of an instance of the same unit (initialised
        with the same parameters), then ``time`` is the caller's to set.

        Raises
        ------
        UnitError
            The unit refused the bytes (another FMU or version, damaged), naming the unit and why.
        """
        raise UnitError(f"unit {self.name!r} cannot restore a serialized state (canSerializeFMUstate)")

    @abstractmethod
    def terminate(self) -> None:
        """End the simulation and release every resource (idempotent)."""

    # -- implementation hooks ---------------------------------------------------------------------
    @abstractmethod
    def _instantiate(self) -> None: ...

    @abstractmethod
    def _setup(self, start_time: float, stop_time: float | None) -> None: ...

    @abstractmethod
    def _enter_init(self) -> None: ...

    @abstractmethod
    def _exit_init(self) -> None: ...

    @abstractmethod
    def _set_typed(self, var: Variable, value: Any) -> None: ...

    @abstractmethod
    def _get_typed(self, var: Variable) -> Any: ...

    def __enter__(self) -> Unit:
        return self

    def __exit__(self, *exc: object) -> None:
        self.terminate()


class FmuUnit(Unit):
    """A unit driven through fmpy's FMI 2.0 co-simulation API.

    Parameters
    ----------
    name : str
        Instance name.
    path : str or Path
        The ``.fmu`` file.
    memoryless : bool
        See :class:`Unit`.
    interface : Interface, optional
        Already-read model description (saves re-reading it).
    """

    def __init__(
        self, name: str, path: str | Path, memoryless: bool = False, interface: Interface | None = None
    ) -> None:
        self.path = Path(path)
        super().__init__(name, interface or describe_fmu(self.path), memoryless)
        self._fmu: Any = None
        self._unzipdir: str | None = None
        self._unpacked: OwnedDir | None = None

    def _instantiate(self) -> None:
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(str(self.path), validate=False)
        self._unpacked = unpack_fmu(self.path, self.name)  # removed by terminate, or by a later process
        self._unzipdir = str(self._unpacked.path)
        self._fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        from fmpy import fmi2 as _f

        self._messages: list[tuple[int, str]] = []

        def logger(component: Any, instance: Any, status: int, category: Any, message: bytes) -> None:
            if status >= 1:  # warning and worse; pythonfmu sends them only with logging on
                self._messages.append((int(status), message.decode("utf-8", "replace")))

        cb = _f.fmi2CallbackFunctions()
        cb.logger = _f.fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = _f.fmi2CallbackAllocateMemoryTYPE(_f.calloc)
        cb.freeMemory = _f.fmi2CallbackFreeMemoryTYPE(_f.free)
        self._callbacks = cb  # keep the ctypes objects alive as long as the instance
        try:
            self._fmu.instantiate(callbacks=cb, loggingOn=True)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: cannot instantiate {self.path}: {exc}") from exc
        self._set_real_fn = self._fmu.fmi2SetReal
        self._get_real_fn = self._fmu.fmi2GetReal
        self._component = self._fmu.component
        f = self._fmu
        self._typed_fn = {
            "Integer": (f.fmi2SetInteger, f.fmi2GetInteger),
            "Boolean": (f.fmi2SetBoolean, f.fmi2GetBoolean),
            "String": (f.fmi2SetString, f.fmi2GetString),
        }

    def _setup(self, start_time: float, stop_time: float | None) -> None:
        self._fmu.setupExperiment(startTime=start_time, stopTime=stop_time)

    def _enter_init(self) -> None:
        self._call("enterInitializationMode")

    def _exit_init(self) -> None:
        try:
            self._fmu.exitInitializationMode()
        except Exception as exc:  # a C FMU refuses with fmi2Error and says why in its log
            errors = [m for st, m in self._messages if st >= 3]
            self._messages.clear()
            if not errors:
                raise UnitError(
                    f"unit {self.name!r} ({self.path.name}): exitInitializationMode failed: {exc}"
                ) from exc
            raise UnitError(
                f"unit {self.name!r} ({self.path.name}): initialization: {'; '.join(errors)}"
            ) from None
        errors = [m for st, m in self._messages if st >= 3]
        self._messages.clear()
        if errors:
            raise UnitError(f"unit {self.name!r} ({self.path.name}): initialization: {'; '.join(errors)}")

    def _last_messages(self) -> str:
        text = "; ".join(m for _, m in self._messages[-3:])
        self._messages.clear()
        return f" ({text})" if text else ""

    def _call(self, method: str, *args: Any) -> Any:
        try:
            return getattr(self._fmu, method)(*args)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r} ({self.path.name}): {method} failed: {exc}") from exc

    def _set_typed(self, var: Variable, value: Any) -> None:
        vr = [var.value_reference]
        if var.type == "Real":
            self._fmu.setReal(vr, [value])
        elif var.type in ("Integer", "Enumeration"):
            self._fmu.setInteger(vr, [value])
        elif var.type == "Boolean":
            self._fmu.setBoolean(vr, [value])
        else:
            self._fmu.setString(vr, [value])

    def _get_typed(self, var: Variable) -> Any:
        vr = [var.value_reference]
        if var.type == "Real":
            return self._fmu.getReal(vr)[0]
        if var.type in ("Integer", "Enumeration"):
            return self._fmu.getInteger(vr)[0]
        if var.type == "Boolean":
            return bool(self._fmu.getBoolean(vr)[0])
        return _text(self._fmu.getString(vr)[0])

    def _set_channel(self, channel: Channel, values: Sequence[Any]) -> None:
        n = len(channel)
        if channel.type == "String":
            channel._c_val[:] = [str(v).encode("utf-8") for v in values]
        elif channel.type == "Boolean":
            channel._np_val[:] = [1 if v else 0 for v in values]
        else:
            channel._np_val[:] = values
        self._typed_fn[channel.type][0](self._component, channel._c_vr, n, channel._c_val)

    def _get_channel(self, channel: Channel) -> np.ndarray | list[str]:
        self._typed_fn[channel.type][1](self._component, channel._c_vr, len(channel), channel._c_val)
        if channel.type == "String":
            return [_text(v) for v in channel._c_val]  # copies: the FMU owns the C strings
        if channel.type == "Boolean":
            return channel._np_val != 0
        return channel._np_val.copy()

    def set_real(self, channel: Channel, values: np.ndarray) -> None:
        channel._np_val[:] = values
        try:
            self._set_real_fn(self._component, channel._c_vr, len(channel), channel._c_val)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: setReal {channel.names} failed: {exc}") from exc

    def get_real(self, channel: Channel) -> np.ndarray:
        try:
            self._get_real_fn(self._component, channel._c_vr, len(channel), channel._c_val)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: getReal {channel.names} failed: {exc}") from exc
        return channel._np_val.copy()

    def do_step(self, t: float, h: float, rollback_possible: bool = True) -> None:
        try:
            self._fmu.doStep(t, h, noSetFMUStatePriorToCurrentPoint=0 if rollback_possible else 1)
        except Exception as exc:
            discard = getattr(exc, "status", None) == _FMI2_DISCARD
            if discard and self.interface.reports_termination and self._asks_to_terminate():
                last = self._last_successful_time(t, h)
                at = last if last is not None else t
                raise UnitTerminated(
                    self.name,
                    t,
                    f"unit {self.name!r} ended the simulation at t = {at:.9g} s (its doStep from {t:.9g} to "
                    f"{t + h:.9g} s returned fmi2Discard with fmi2Terminated = true){self._last_messages()}",
                    last_time=last,
                ) from exc
            if discard:  # a refused step (the same words as the in-process path)
                raise UnitError(
                    f"unit {self.name!r}: doStep(t={t:.9g} s, h={h:.3g} s) refused (fmi2Discard)"
                    f"{self._last_messages()}"
                ) from exc
            raise UnitError(
                f"unit {self.name!r}: doStep(t={t:.9g} s, h={h:.3g} s) failed: {exc}{self._last_messages()}"
            ) from exc
        self.time = t + h

    def _last_successful_time(self, t: float, h: float) -> float | None:
        """``fmi2GetRealStatus(fmi2LastSuccessfulTime)`` after a terminating step, where the unit
        says and it lies in ``(t, t + h]`` (None otherwise: the unit did not get past ``t``)."""
        try:
            last = float(self._fmu.getRealStatus(_FMI2_LAST_SUCCESSFUL_TIME))
        except Exception:  # an FMU without the status function, or one that refuses the query
            return None
        return last if t < last <= t + h * (1 + 1e-12) else None

    def _asks_to_terminate(self) -> bool:
        """``fmi2GetBooleanStatus(fmi2Terminated)`` after a discarded step (False if it cannot say)."""
        try:
            return bool(self._fmu.getBooleanStatus(_FMI2_TERMINATED))
        except Exception:  # an FMU without the status function, or one that refuses the query
            return False

    def get_state(self) -> Any:
        if not self.interface.can_get_and_set_state:
            raise UnitError(f"unit {self.name!r} ({self.path}) cannot save its state (canGetAndSetFMUstate)")
        return self._call("getFMUstate")

    def set_state(self, state: Any) -> None:
        self._call("setFMUstate", state)

    def free_state(self, state: Any) -> None:
        self._call("freeFMUstate", state)

    def serialize_state(self) -> bytes:
        if not (self.interface.can_get_and_set_state and self.interface.can_serialize_state):
            return super().serialize_state()  # refused with the reason
        state = self.get_state()
        try:
            return bytes(self._call("serializeFMUstate", state))
        finally:
            self.free_state(state)

    def restore_serialized_state(self, data: bytes) -> None:
        if not (self.interface.can_get_and_set_state and self.interface.can_serialize_state):
            super().restore_serialized_state(data)
        self._messages.clear()
        state = self._call("deSerializeFMUstate", bytes(data))
        try:
            self.set_state(state)
        finally:
            self.free_state(state)
        errors = [m for st, m in self._messages if st >= 3]  # a refused state is logged, not raised
        self._messages.clear()
        if errors:
            raise UnitError(f"unit {self.name!r} ({self.path.name}): state refused: {'; '.join(errors)}")

    def terminate(self) -> None:
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            # Free the instance but keep the shared library loaded: unloading pythonfmu's library
            # (fmpy's ``freeInstance`` does both) occasionally aborts the process at exit inside
            # scipy's Fortran runtime (docs/fmus.md, known issues).
            for call in (fmu.terminate, lambda: fmu.fmi2FreeInstance(fmu.component)):
                try:
                    call()
                except Exception:
                    pass
        if self._unpacked is not None:
            self._unpacked.remove()
            self._unpacked = None
            self._unzipdir = None


class InProcessUnit(Unit):
    """A pythonfmu slave class run directly in this process (no FMU file, no C layer).

    Parameters
    ----------
    name : str
        Instance name.
    slave_class : type
        A ``pythonfmu.Fmi2Slave`` subclass (e.g. ``Gear8Dof``, ``ErsfdDamper``).
    memoryless : bool
        See :class:`Unit`.
    resources : str, optional
        Resources folder passed to the slave, as the FMU wrapper does.
    """

    def __init__(
        self, name: str, slave_class: type, memoryless: bool = False, resources: str | None = None
    ) -> None:
        self.slave_class = slave_class
        self._resources = resources
        self._slave = slave_class(instance_name=name, resources=resources)
        super().__init__(name, describe_slave(self._slave), memoryless)
        self._fresh = True

    @property
    def slave(self) -> Any:
        """The slave instance."""
        return self._slave

    def _instantiate(self) -> None:
        if not self._fresh:  # re-initialising: start from a new instance, as an FMU would
            self._slave = self.slave_class(instance_name=self.name, resources=self._resources)
        self._fresh = False
        self._vars = self._slave.vars

    def _setup(self, start_time: float, stop_time: float | None) -> None:
        self._guard("setup_experiment", start_time, stop_time, None)

    def _enter_init(self) -> None:
        self._guard("enter_initialization_mode")

    def _exit_init(self) -> None:
        self._guard("exit_initialization_mode")
        errors = self._take_messages(min_status=3)
        if errors:
            raise UnitError(
                f"unit {self.name!r} ({self.slave_class.__name__}): initialization: {'; '.join(errors)}"
            )

    def _take_messages(self, min_status: int = 1) -> list[str]:
        queue = getattr(self._slave, "log_queue", None)
        if not queue:
            return []
        out = [m.msg for m in queue if int(m.status) >= min_status]
        queue.clear()
        return out

    def _guard(self, method: str, *args: Any) -> Any:
        try:
            return getattr(self._slave, method)(*args)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r} ({self.slave_class.__name__}): {method}: {exc}") from exc

    def _set_typed(self, var: Variable, value: Any) -> None:
        self._slave.vars[var.value_reference].setter(value)

    def _get_typed(self, var: Variable) -> Any:
        return self._slave.vars[var.value_reference].getter()

    def _set_channel(self, channel: Channel, values: Sequence[Any]) -> None:
        vrs = channel.value_references
        if channel.type == "Integer":
            self._slave.set_integer(vrs, [int(v) for v in values])
        elif channel.type == "Boolean":
            self._slave.set_boolean(vrs, [bool(v) for v in values])
        else:
            self._slave.set_string(vrs, [str(v) for v in values])

    def _get_channel(self, channel: Channel) -> np.ndarray | list[str]:
        vrs = channel.value_references
        if channel.type == "Integer":
            return np.array(self._slave.get_integer(vrs), dtype=np.intc)
        if channel.type == "Boolean":
            return np.array(self._slave.get_boolean(vrs), dtype=bool)
        return [str(v) for v in self._slave.get_string(vrs)]

    def set_real(self, channel: Channel, values: np.ndarray) -> None:
        self._slave.set_real(channel.value_references, [float(v) for v in values])

    def get_real(self, channel: Channel) -> np.ndarray:
        return np.array(self._slave.get_real(channel.value_references), dtype=np.float64)

    def do_step(self, t: float, h: float, rollback_possible: bool = True) -> None:
        try:
            ok = self._slave.do_step(t, h)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: do_step(t={t:.9g} s, h={h:.3g} s) failed: {exc}") from exc
        if ok is False:
            text = "; ".join(self._take_messages()[-3:])
            raise UnitError(
                f"unit {self.name!r}: do_step(t={t:.9g} s, h={h:.3g} s) refused"
                + (f" ({text})" if text else "")
            )
        if self._slave.log_queue:
            self._slave.log_queue.clear()
        self.time = t + h

    def get_state(self) -> Any:
        return self._guard("_get_fmu_state")

    def set_state(self, state: Any) -> None:
        self._guard("_set_fmu_state", state)

    def serialize_state(self) -> bytes:
        return bytes(self._guard("_fmu_state_to_bytes", self.get_state()))

    def restore_serialized_state(self, data: bytes) -> None:
        self._take_messages()
        self.set_state(self._guard("_fmu_state_from_bytes", bytes(data)))
        errors = self._take_messages(min_status=3)  # our slaves log a refused state, never raise
        if errors:
            raise UnitError(
                f"unit {self.name!r} ({self.slave_class.__name__}): state refused: {'; '.join(errors)}"
            )

    def terminate(self) -> None:
        if self._slave is not None:
            try:
                self._slave.terminate()
            except Exception:
                pass


def _text(value: bytes | str | None) -> str:
    """An ``fmi2String`` as Python text (fmpy hands out the C bytes; NULL reads as "")."""
    if value is None:
        return ""
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)
