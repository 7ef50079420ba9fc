"""The unit of an FMI 3.0 co-simulation ``.fmu`` file, driven through fmpy's FMI 3.0 API
(:class:`fmpy.fmi3.FMU3Slave`): any FMI 3.0 FMU with ``<CoSimulation>``, as :class:`~gearcosim.cosim.
fmu_unit.FmuUnit` is for FMI 2.0.

What the master asks of it, and how FMI 3.0 gives it:

- fixed-step co-simulation without event mode: instantiated with ``eventModeUsed = false`` and
  ``earlyReturnAllowed = false`` (an FMU that handles events does so inside ``fmi3DoStep``, as the
  Reference FMUs' BouncingBall and Stair do), ``fmi3EnterInitializationMode`` with the start and
  stop time, then ``fmi3DoStep`` over the master's communication points;
- values of every scalar FMI 3.0 type except Binary and Clock (refused by name when the FMU is
  described, :func:`gearcosim.cosim.interface.describe_fmu3`): a channel of one master type (Real, Integer,
  Boolean, String) is split into one group per FMI 3.0 type (``fmi3GetFloat32`` for its Float32
  variables, ``fmi3GetFloat64`` for its Float64 ones...), one C call per group; a channel of Float64
  only is one call into its own buffer, as the FMI 2.0 unit's Real path;
- ``fmi3GetFMUState`` / ``fmi3SetFMUState`` / ``fmi3FreeFMUState`` (rollback in the block iteration)
  and ``fmi3SerializeFMUState`` / ``fmi3DeserializeFMUState`` (a run's resume file) where the FMU
  declares ``canGetAndSetFMUState`` / ``canSerializeFMUState``;
- a step that returns ``terminateSimulation = true`` (with ``fmi3OK`` or ``fmi3Discard``) ends the
  simulation as ``fmi2Discard`` with ``fmi2Terminated`` does for FMI 2.0
  (:class:`~gearcosim.cosim.interface.UnitTerminated`, with ``lastSuccessfulTime`` when it lies inside
  the step: the unit's outputs there are the run's last row); an early return without it (which an
  FMU instantiated with ``earlyReturnAllowed = false`` may not do) and a plain ``fmi3Discard`` are
  refused steps (:class:`~gearcosim.cosim.interface.UnitError`), with the FMU's last messages;
- the FMU's log: warnings and errors are kept and said in the error that ends a call, as the FMI 2.0
  unit does.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np
from gearcosim.cosim.fmi3_types import FMI3_CTYPES, FMI3_RANGES
from gearcosim.cosim.fmu_states import FmuStateUnit
from gearcosim.cosim.interface import Interface, UnitError, UnitTerminated, Variable, describe_fmu
from gearcosim.cosim.tempdirs import OwnedDir, unpack_fmu
from gearcosim.cosim.units import Channel, fmi_text

__all__ = ["Channel3", "FmuUnit3"]

#: fmi3Status fmi3Discard.
_FMI3_DISCARD = 2
#: The C function name part of each FMI 3.0 type (an Enumeration is an Int64).
_FUNCTION_TYPE = {t: ("Int64" if t == "Enumeration" else t) for t in FMI3_CTYPES}
#: numpy dtype of each FMI 3.0 type's C buffer.
_NP_DTYPE: dict[str, Any] = {
    "Float64": np.float64,
    "Float32": np.float32,
    "Int8": np.int8,
    "UInt8": np.uint8,
    "Int16": np.int16,
    "UInt16": np.uint16,
    "Int32": np.int32,
    "UInt32": np.uint32,
    "Int64": np.int64,
    "UInt64": np.uint64,
    "Enumeration": np.int64,
    "Boolean": np.bool_,
}


class _Group:
    """The variables of a channel of one FMI 3.0 type: their places in the channel and C buffers."""

    def __init__(self, fmi_type: str, positions: Sequence[int], value_references: Sequence[int]) -> None:
        self.fmi_type = fmi_type
        self.positions = np.asarray(positions, dtype=np.intp)
        n = len(positions)
        self.n = n
        self.c_vr = (ctypes.c_uint * n)(*value_references)
        self.c_val = (FMI3_CTYPES[fmi_type] * n)()
        self.np_val = (
            np.frombuffer(cast(Any, self.c_val), dtype=_NP_DTYPE[fmi_type]) if fmi_type in _NP_DTYPE else None
        )


class Channel3(Channel):
    """A :class:`Channel` of an FMI 3.0 unit: its variables grouped per FMI 3.0 type.

    Attributes
    ----------
    groups : list of _Group
        One per FMI 3.0 type, in the order of first appearance.
    float64_only : bool
        Every variable is a Float64: the channel's own buffer is read and written in one call.
    """

    def __init__(self, names: Sequence[str], variables: Sequence[Variable], type: str) -> None:
        super().__init__(names, [v.value_reference for v in variables], type)
        by_type: dict[str, list[int]] = {}
        for i, v in enumerate(variables):
            by_type.setdefault(v.fmi_type, []).append(i)
        self.groups = [
            _Group(t, pos, [variables[i].value_reference for i in pos]) for t, pos in by_type.items()
        ]
        self.float64_only = type == "Real" and set(by_type) <= {"Float64"}


class FmuUnit3(FmuStateUnit):
    """A unit driven through fmpy's FMI 3.0 co-simulation API.

    Parameters
    ----------
    name : str
        Instance name.
    path : str or Path
        The ``.fmu`` file (FMI 3.0, with ``<CoSimulation>``).
    memoryless : bool
        See :class:`Unit`.
    interface : Interface, optional
        Already-read model description (saves re-reading it).
    """

    STATE_WORD = "FMUState"

    def __init__(
        self, name: str, path: str | Path, memoryless: bool = False, interface: Interface | None = None
    ) -> None:
        self.path = Path(path)
        super().__init__(name, interface or describe_fmu(self.path), memoryless)
        self._fmu: Any = None
        self._unpacked: OwnedDir | None = None
        self._messages: list[tuple[int, str]] = []
        self._span: tuple[float, float | None] = (0.0, None)

    # -- channels ---------------------------------------------------------------------------------
    def channel(self, names: Iterable[str], type: str = "Real") -> Channel3:
        names = list(names)
        base = super().channel(names, type)  # checks the names and the type
        return Channel3(base.names, [self.variables[n] for n in names], type)

    def _fn(self, kind: str, fmi_type: str) -> Any:
        return getattr(self._fmu, f"fmi3{kind}{_FUNCTION_TYPE[fmi_type]}")

    # -- life cycle -------------------------------------------------------------------------------
    def _instantiate(self) -> None:
        from fmpy import read_model_description
        from fmpy.fmi3 import FMU3Slave

        md = read_model_description(str(self.path), validate=False)
        self._unpacked = unpack_fmu(self.path, self.name)  # removed by terminate, or by a later process
        self._fmu = FMU3Slave(
            guid=md.guid,
            unzipDirectory=str(self._unpacked.path),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )

        def logger(env: Any, status: int, category: Any, message: bytes | None) -> None:
            text = fmi_text(message)
            self._record(int(status), fmi_text(category) if category else None, text)  # for the user
            if status >= 1:  # warnings and worse
                self._messages.append((int(status), text))
                del self._messages[:-100]  # the last ones say why a call failed: a bounded list

        try:
            self._fmu.instantiate(
                loggingOn=True, eventModeUsed=False, earlyReturnAllowed=False, logMessage=logger
            )
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r}: cannot instantiate {self.path}: {exc}{self._last_messages()}"
            ) from exc
        self._instance = self._fmu.component
        self._get_f64 = self._fmu.fmi3GetFloat64
        self._set_f64 = self._fmu.fmi3SetFloat64

    def _setup(self, start_time: float, stop_time: float | None) -> None:
        self._span = (start_time, stop_time)  # FMI 3.0 has no setupExperiment: told on entering init

    def _enter_init(self) -> None:
        start, stop = self._span
        self._call("enterInitializationMode", None, start, stop)

    def _exit_init(self) -> None:
        try:
            self._fmu.exitInitializationMode()  # eventModeUsed = false: into Step Mode
        except Exception as exc:
            errors = self._errors()
            raise UnitError(
                f"unit {self.name!r} ({self.path.name}): "
                + (f"initialization: {errors}" if errors else f"exitInitializationMode failed: {exc}")
            ) from (None if errors else exc)
        errors = self._errors()
        if errors:
            raise UnitError(f"unit {self.name!r} ({self.path.name}): initialization: {errors}")

    def _errors(self) -> str:
        """The FMU's error messages since the last look, joined ("" if none); the list is emptied."""
        errors = "; ".join(m for st, m in self._messages if st >= 3)
        self._messages.clear()
        return errors

    def _last_messages(self) -> str:
        text = "; ".join(m for _, m in self._messages[-3:])
        self._messages.clear()
        return f" ({text})" if text else ""

    # -- values -----------------------------------------------------------------------------------
    def _set_typed(self, var: Variable, value: Any) -> None:
        t = var.fmi_type
        if t == "String":
            c_val: Any = (ctypes.c_char_p * 1)(str(value).encode("utf-8"))
        else:
            if t in FMI3_RANGES:
                _check_range(var.name, t, [value])
            c_val = (FMI3_CTYPES[t] * 1)(value)
        try:
            self._fn("Set", t)(self._instance, (ctypes.c_uint * 1)(var.value_reference), 1, c_val, 1)
        except Exception as exc:
            raise UnitError(f"{exc}{self._last_messages()}") from exc

    def _get_typed(self, var: Variable) -> Any:
        t = var.fmi_type
        c_val: Any = (FMI3_CTYPES[t] * 1)()
        self._fn("Get", t)(self._instance, (ctypes.c_uint * 1)(var.value_reference), 1, c_val, 1)
        if t == "String":
            return fmi_text(c_val[0])
        return bool(c_val[0]) if t == "Boolean" else c_val[0]

    def _write(self, channel: Channel3, values: Sequence[Any] | np.ndarray) -> None:
        if channel.type == "String":
            g = channel.groups[0]
            g.c_val[:] = [str(v).encode("utf-8") for v in values]
            self._fn("Set", "String")(self._instance, g.c_vr, g.n, g.c_val, g.n)
            return
        arr = np.asarray(values)
        for g in channel.groups:
            part = arr[g.positions]
            if g.fmi_type in FMI3_RANGES:
                _check_range([channel.names[i] for i in g.positions], g.fmi_type, part)
            assert g.np_val is not None
            g.np_val[:] = part != 0 if g.fmi_type == "Boolean" else part
            self._fn("Set", g.fmi_type)(self._instance, g.c_vr, g.n, g.c_val, g.n)

    def _read(self, channel: Channel3) -> np.ndarray | list[str]:
        if channel.type == "String":
            g = channel.groups[0]
            self._fn("Get", "String")(self._instance, g.c_vr, g.n, g.c_val, g.n)
            return [fmi_text(cast("bytes | None", v)) for v in g.c_val]
        dtype: Any = {"Real": np.float64, "Boolean": np.bool_}.get(channel.type, np.int64)
        if any(g.fmi_type == "UInt64" for g in channel.groups):
            dtype = np.float64  # beyond Int64; the master's signals are float64 anyway
        out = np.empty(len(channel), dtype=dtype)
        for g in channel.groups:
            self._fn("Get", g.fmi_type)(self._instance, g.c_vr, g.n, g.c_val, g.n)
            out[g.positions] = g.np_val
        return out

    def _set_channel(self, channel: Channel, values: Sequence[Any]) -> None:
        try:
            self._write(cast(Channel3, channel), values)
        except UnitError:
            raise
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r}: set{channel.type} {channel.names} failed: {exc}{self._last_messages()}"
            ) from exc

    def _get_channel(self, channel: Channel) -> np.ndarray | list[str]:
        return self._read(cast(Channel3, channel))

    def set_real(self, channel: Channel, values: np.ndarray) -> None:
        ch = cast(Channel3, channel)
        try:
            if ch.float64_only:
                ch._np_val[:] = values
                self._set_f64(self._instance, ch._c_vr, len(ch), ch._c_val, len(ch))
            else:
                self._write(ch, values)
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r}: setFloat {channel.names} failed: {exc}{self._last_messages()}"
            ) from exc

    def get_real(self, channel: Channel) -> np.ndarray:
        ch = cast(Channel3, channel)
        try:
            if ch.float64_only:
                self._get_f64(self._instance, ch._c_vr, len(ch), ch._c_val, len(ch))
                return ch._np_val.copy()
            return cast(np.ndarray, self._read(ch))
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r}: getFloat {channel.names} failed: {exc}{self._last_messages()}"
            ) from exc

    # -- stepping ---------------------------------------------------------------------------------
    def do_step(self, t: float, h: float, rollback_possible: bool = True) -> None:
        self._log_time = t  # the time of the messages of this step
        event, terminate, early = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
        last = ctypes.c_double(t)
        status = 0
        try:
            self._fmu.fmi3DoStep(
                self._instance,
                t,
                h,
                ctypes.c_bool(not rollback_possible),
                ctypes.byref(event),
                ctypes.byref(terminate),
                ctypes.byref(early),
                ctypes.byref(last),
            )
        except Exception as exc:
            status = int(getattr(exc, "status", 3))
            if status != _FMI3_DISCARD:
                raise UnitError(
                    f"unit {self.name!r}: doStep(t={t:.9g} s, h={h:.3g} s) failed: {exc}"
                    f"{self._last_messages()}"
                ) from exc
        at = float(last.value)
        inside = t < at <= t + h * (1 + 1e-12)
        if terminate.value:
            raise UnitTerminated(
                self.name,
                t,
                f"unit {self.name!r} ended the simulation at t = {at if inside else t:.9g} s (its doStep "
                f"from {t:.9g} to {t + h:.9g} s returned terminateSimulation = true)"
                f"{self._last_messages()}",
                last_time=at if inside else None,
            )
        if status == _FMI3_DISCARD:
            raise UnitError(
                f"unit {self.name!r}: doStep(t={t:.9g} s, h={h:.3g} s) refused (fmi3Discard)"
                f"{self._last_messages()}"
            )
        if early.value and at < t + h * (1 - 1e-12):
            raise UnitError(
                f"unit {self.name!r}: doStep(t={t:.9g} s, h={h:.3g} s) returned early at t = {at:.9g} s, "
                "though instantiated with earlyReturnAllowed = false: the master steps on a fixed grid"
                f"{self._last_messages()}"
            )
        self.time = t + h

    # -- state ------------------------------------------------------------------------------------
    def restore_serialized_state(self, data: bytes) -> None:
        if not (self.interface.can_get_and_set_state and self.interface.can_serialize_state):
            super().restore_serialized_state(data)
        self._messages.clear()
        state = self._call("deserializeFMUState", bytes(data))
        try:
            self.set_state(state)
        finally:
            self.free_state(state)
        errors = self._errors()  # a refused state is logged, not raised
        if errors:
            raise UnitError(f"unit {self.name!r} ({self.path.name}): state refused: {errors}")

    def terminate(self) -> None:
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            # free the instance but keep the shared library loaded, as the FMI 2.0 unit does
            for call in (fmu.terminate, lambda: fmu.fmi3FreeInstance(fmu.component)):
                try:
                    call()
                except Exception:
                    pass
        if self._unpacked is not None:
            self._unpacked.remove()
            self._unpacked = None


def _check_range(names: str | Sequence[str], fmi_type: str, values: Iterable[Any]) -> None:
    """Refuse integers outside ``fmi_type``'s range (a C cast would wrap them silently)."""
    lo, hi = FMI3_RANGES[fmi_type]
    for i, v in enumerate(values):
        if not lo <= int(v) <= hi:
            name = names if isinstance(names, str) else names[i]
            raise UnitError(f"{name!r} is an FMI 3.0 {fmi_type}: {int(v)} is out of its range {lo}..{hi}")
