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

Implementations (each in its own module):

- :class:`~gearcosim.cosim.fmu_unit.FmuUnit` drives an ``.fmu`` file through fmpy's FMI 2.0 API
  (:class:`fmpy.fmi2.FMU2Slave`); any FMI 2.0 co-simulation FMU works, not only ours.
- :class:`~gearcosim.cosim.inprocess_unit.InProcessUnit` drives a pythonfmu ``Fmi2Slave`` subclass
  instantiated directly in this process, with the same calls the pythonfmu C wrapper makes
  (``setup_experiment``, ``enter_initialization_mode``, ``do_step``, ``_get_fmu_state`` ...), so both
  paths run the same code.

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
from typing import Any, cast

import numpy as np
from gearcosim.cosim.interface import (
    Interface,
    UnitError,
    Variable,
    describe_fmu,
    describe_slave,
)
from gearcosim.cosim.unit_log import UnitLog
from gearcosim.status import value_text

__all__ = ["Channel", "Unit", "UnitError", "Variable", "describe_fmu", "describe_slave", "fmi_text"]


#: C type of one value of each FMI 2.0 type (``fmi2TypesPlatform.h``: fmi2Integer and fmi2Boolean are
#: ``int``, fmi2String is ``const char*``).
_C_TYPES: dict[str, type[ctypes.c_double | ctypes.c_int | ctypes.c_char_p]] = {
    "Real": ctypes.c_double,
    "Integer": ctypes.c_int,
    "Boolean": ctypes.c_int,
    "String": ctypes.c_char_p,
}
_NP_TYPES: dict[str, type[np.generic]] = {"Real": np.float64, "Integer": np.intc, "Boolean": np.intc}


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
            # a ctypes array exports the buffer protocol; numpy's stubs list only bytes-like types
            buffer = cast(Any, self._c_val)
            self._np_val = np.frombuffer(buffer, dtype=_NP_TYPES[type]) if n else np.zeros(0)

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
        #: Every log message the unit sent (:mod:`gearcosim.cosim.unit_log`), counted per text.
        self.log = UnitLog(name)
        self._start_time = math.nan
        #: The start of the step being taken (or last taken): the time of the messages sent then.
        self._log_time = math.nan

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
        in_initialization: Callable[[Unit], object] | None = None,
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
        self._start_time, self.time = start_time, math.nan  # messages before the first step: at the start
        self._log_time = math.nan
        self._instantiate()
        self._setup(start_time, stop_time)
        for pname, value in parameters.items():
            self.set_value(pname, value)
        self._enter_init()
        if in_initialization is not None:
            in_initialization(self)
        self._exit_init()
        self.time = start_time

    def _record(self, status: int | str, category: str | None, message: str) -> None:
        """Keep one log message the unit sent, at the start of the step it came in (an implementation
        sets ``_log_time`` in ``do_step``; a step taken again after a restored state has the same
        start), the start time before the first step."""
        t = self._log_time if math.isfinite(self._log_time) else self._start_time
        self.log.add(t, status, category, message)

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


def fmi_text(value: bytes | str | None) -> str:
    """An ``fmi2String`` as Python text (fmpy hands out the C bytes; NULL reads as "")."""
    if value is None:
        return ""
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)
