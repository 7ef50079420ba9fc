"""The unit of an ``.fmu`` file, driven through fmpy's FMI 2.0 API (:class:`fmpy.fmi2.FMU2Slave`): any
FMI 2.0 co-simulation FMU, not only ours (the interface: :mod:`gearcosim.cosim.units`).
:func:`fmu_unit` opens either version: this for FMI 2.0, :class:`~gearcosim.cosim.fmu3_unit.FmuUnit3`
for FMI 3.0."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np
from gearcosim.cosim.fmi_logger import make_callbacks, release_callbacks
from gearcosim.cosim.fmu_states import FmuStateUnit
from gearcosim.cosim.interface import Interface, UnitError, UnitTerminated, Variable, describe_fmu
from gearcosim.cosim.tempdirs import OwnedDir, unpack_fmu
from gearcosim.cosim.units import Channel, Unit, fmi_text

__all__ = ["FmuUnit", "fmu_unit"]

#: FMI 2.0 values (fmi2Status, fmi2StatusKind) used without importing fmpy at module load.
_FMI2_DISCARD, _FMI2_TERMINATED = 2, 3
#: fmi2StatusKind fmi2LastSuccessfulTime.
_FMI2_LAST_SUCCESSFUL_TIME = 2


class FmuUnit(FmuStateUnit):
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
        if not self.interface.fmi_version.startswith("2."):
            raise UnitError(
                f"unit {name!r}: {self.path} is an FMI {self.interface.fmi_version} FMU: open it with "
                "gearcosim.cosim.fmu_unit.fmu_unit (FmuUnit drives FMI 2.0 FMUs)"
            )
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
        self._messages: list[tuple[int, str]] = []

        def logger(status: int, category: str, text: str) -> None:
            self._record(status, category, text)  # every message, for the user
            if status >= 1:  # warning and worse; pythonfmu sends them only with logging on
                self._messages.append((status, text))
                del self._messages[:-100]  # the last ones say why a call failed: a bounded list

        cb, self._log_key = make_callbacks(logger)  # formats the messages (gearcosim.cosim.fmi_logger)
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
        text = "; ".join(" ".join(m.split()) for _, m in self._messages[-3:])  # one line each
        self._messages.clear()
        return f" ({text})" if text else ""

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
        return fmi_text(self._fmu.getString(vr)[0])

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
            # copies: the FMU owns the C strings (a String channel's values are c_char_p: bytes or None)
            return [fmi_text(cast("bytes | None", v)) for v in channel._c_val]
        if channel.type == "Boolean":
            return channel._np_val != 0
        return channel._np_val.copy()

    def set_real(self, channel: Channel, values: np.ndarray) -> None:
        channel._np_val[:] = values
        try:
            self._set_real_fn(self._component, channel._c_vr, len(channel), channel._c_val)
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r}: setReal {channel.names} failed: {exc}{self._last_messages()}"
            ) from exc

    def get_real(self, channel: Channel) -> np.ndarray:
        try:
            self._get_real_fn(self._component, channel._c_vr, len(channel), channel._c_val)
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r}: getReal {channel.names} failed: {exc}{self._last_messages()}"
            ) from exc
        return channel._np_val.copy()

    def do_step(self, t: float, h: float, rollback_possible: bool = True) -> None:
        self._log_time = t  # the time of the messages of this step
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

    def restore_serialized_state(self, data: bytes) -> None:
        if not (self.interface.can_get_and_set_state and self.interface.can_serialize_state):
            super().restore_serialized_state(data)
        self._messages.clear()
        try:  # our Python FMUs refuse foreign or damaged bytes with fmi2Error (deserialising or setting)
            state = self._fmu.deSerializeFMUstate(bytes(data))
            try:
                self._fmu.setFMUstate(state)
            finally:
                self._fmu.freeFMUstate(state)
        except Exception as exc:
            why = str(exc) or type(exc).__name__
        else:
            why = ""
        errors = [" ".join(m.split()) for st, m in self._messages if st >= 3]  # one line each
        self._messages.clear()
        if why or errors:
            raise UnitError(
                f"unit {self.name!r} ({self.path.name}): state refused: {'; '.join(errors) or why}"
            )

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
            release_callbacks(self._log_key)
        if self._unpacked is not None:
            self._unpacked.remove()
            self._unpacked = None
            self._unzipdir = None


def fmu_unit(
    name: str, path: str | Path, memoryless: bool = False, interface: Interface | None = None
) -> Unit:
    """The unit of an FMI 2.0 or 3.0 co-simulation FMU: :class:`FmuUnit` or
    :class:`~gearcosim.cosim.fmu3_unit.FmuUnit3`, by the FMU's ``fmiVersion``.

    Parameters
    ----------
    name : str
        Instance name.
    path : str or Path
        The ``.fmu`` file.
    memoryless : bool
        See :class:`Unit`.
    interface : Interface, optional
        Already-read model description (:func:`describe_fmu`, which is called otherwise).

    Raises
    ------
    UnitError
        Not an FMI 2.0 or 3.0 co-simulation FMU, or one whose variables the master cannot exchange.
    """
    from gearcosim.cosim.fmu3_unit import FmuUnit3

    interface = interface or describe_fmu(Path(path))
    cls = FmuUnit3 if interface.fmi_version.startswith("3.") else FmuUnit
    return cls(name, path, memoryless=memoryless, interface=interface)
