"""The unit of a pythonfmu ``Fmi2Slave`` subclass instantiated in this process, with the calls the
pythonfmu C wrapper makes (``setup_experiment``, ``enter_initialization_mode``, ``do_step``,
``_get_fmu_state`` ...), so the FMU and the in-process path run the same code (the interface:
:mod:`gearcosim.cosim.units`).

A refused call raises in the slave (gearcosim's slaves: ``gcs_fmi_slave.FmiRefusal``, which the FMU's
binary returns as ``fmi2Error``); here every exception of a slave's method becomes a
:class:`~gearcosim.cosim.interface.UnitError` naming the unit and the call, the outcome the FMU path
(:class:`~gearcosim.cosim.fmu_unit.FmuUnit`) gives for ``fmi2Error``. A refused step stays
``do_step() == False`` (``fmi2Discard``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gearcosim.cosim.interface import UnitError, Variable, describe_slave
from gearcosim.cosim.units import Channel, Unit

__all__ = ["InProcessUnit"]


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
        """The texts of the queued messages of at least ``min_status``; every queued message is
        recorded in :attr:`log` and the queue emptied."""
        queue = getattr(self._slave, "log_queue", None)
        if not queue:
            return []
        for m in queue:
            self._record(int(m.status), m.category, str(m.msg))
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
        try:
            self._slave.set_real(channel.value_references, [float(v) for v in values])
        except Exception as exc:  # a refusal (FmiRefusal): fmi2Error through the FMU
            raise UnitError(f"unit {self.name!r}: setReal {channel.names} failed: {exc}") from exc

    def get_real(self, channel: Channel) -> np.ndarray:
        try:
            values = self._slave.get_real(channel.value_references)
        except Exception as exc:
            raise UnitError(f"unit {self.name!r}: getReal {channel.names} failed: {exc}") from exc
        return np.array(values, dtype=np.float64)

    def do_step(self, t: float, h: float, rollback_possible: bool = True) -> None:
        self._log_time = t  # the time of the messages of this step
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
            self._take_messages()
        self.time = t + h

    def get_state(self) -> Any:
        return self._guard("_get_fmu_state")

    def set_state(self, state: Any) -> None:
        self._guard("_set_fmu_state", state)

    def serialize_state(self) -> bytes:
        return bytes(self._guard("_fmu_state_to_bytes", self.get_state()))

    def restore_serialized_state(self, data: bytes) -> None:
        self._take_messages()
        try:  # our slaves refuse foreign or damaged bytes with FmiRefusal, nothing changed
            self._slave._set_fmu_state(self._slave._fmu_state_from_bytes(bytes(data)))
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r} ({self.slave_class.__name__}): state refused: {exc}"
            ) from exc
        errors = self._take_messages(min_status=3)  # a slave that logs a refusal instead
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
            self._take_messages()
