"""What the FMI 2.0 and 3.0 units through fmpy share: a call of the fmpy slave that names unit and call
when it fails, and the FMU state calls (the standard's spelling, ``getFMUstate`` in FMI 2.0,
``getFMUState`` in 3.0, a class attribute)."""

from __future__ import annotations

from abc import abstractmethod
from pathlib import Path
from typing import Any

from gearcosim.cosim.interface import UnitError
from gearcosim.cosim.units import Unit


class FmuStateUnit(Unit):
    """A unit over an fmpy slave whose FMU state it gets, sets, frees and serialises
    (``canGetAndSetFMUstate``, ``canSerializeFMUstate``); restoring serialised bytes stays each
    version's (their refusals differ)."""

    #: The standard's spelling of "FMUstate" in fmpy's method names (FMI 3.0: ``"FMUState"``).
    STATE_WORD = "FMUstate"
    path: Path
    #: The fmpy slave (``FMU2Slave`` or ``FMU3Slave``; None once terminated).
    _fmu: Any

    @abstractmethod
    def _last_messages(self) -> str:
        """The last messages the FMU logged, as `` (text)`` to append to an error ("" if none)."""

    def _call(self, method: str, *args: Any) -> Any:
        """Call one of fmpy's slave methods; a failure is a :class:`UnitError` naming unit and call."""
        try:
            return getattr(self._fmu, method)(*args)
        except Exception as exc:
            raise UnitError(
                f"unit {self.name!r} ({self.path.name}): {method} failed: {exc}{self._last_messages()}"
            ) from exc

    def get_state(self) -> Any:
        if not self.interface.can_get_and_set_state:
            raise UnitError(
                f"unit {self.name!r} ({self.path}) cannot save its state (canGetAndSet{self.STATE_WORD})"
            )
        return self._call(f"get{self.STATE_WORD}")

    def set_state(self, state: Any) -> None:
        self._call(f"set{self.STATE_WORD}", state)

    def free_state(self, state: Any) -> None:
        self._call(f"free{self.STATE_WORD}", state)

    def serialize_state(self) -> bytes:
        if not (self.interface.can_get_and_set_state and self.interface.can_serialize_state):
            return super().serialize_state()  # refused with the reason
        state = self.get_state()
        try:
            return bytes(self._call(f"serialize{self.STATE_WORD}", state))
        finally:
            self.free_state(state)
