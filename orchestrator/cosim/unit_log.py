"""The log messages of the units of a run: every FMI log message a unit sends (the ``fmi2CallbackLogger``
of an FMU, the ``log_queue`` of an in-process slave), with the unit, the time, the status and the
category, kept once per distinct message with a count (a message repeated every step is one entry).

A unit records into its own :class:`UnitLog` (``Unit.log``); a backend merges those of its units
(:func:`merge`) for the terminal (:meth:`UnitMessage.line`) and the manifest (:meth:`UnitMessage.note`,
:meth:`UnitMessage.as_dict`), filtered by a level (:data:`LEVELS`):

- ``error``: the statuses fmi2Error and fmi2Fatal;
- ``warning`` (the default of ``gearcosim run`` and ``validate``): also fmi2Warning, fmi2Discard (a
  refused step) and fmi2Pending;
- ``info``: also fmi2OK messages;
- ``debug``: also fmi2OK messages of a category that says ``debug`` (``logDebug``...).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["DEFAULT_LEVEL", "LEVELS", "UnitLog", "UnitMessage", "check_level", "merge", "status_name"]

#: Levels of ``--log-level``, most verbose first.
LEVELS = ("debug", "info", "warning", "error")
#: The level of ``gearcosim run`` and ``validate`` unless told.
DEFAULT_LEVEL = "warning"
#: fmi2Status (and fmi3Status, same numbers) by value.
_STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}
_LEVEL_OF_STATUS = {
    "ok": "info",
    "warning": "warning",
    "discard": "warning",
    "pending": "warning",
    "error": "error",
    "fatal": "error",
}


def status_name(status: int | str) -> str:
    """``ok``, ``warning``, ``discard``, ``error``, ``fatal`` or ``pending`` of an FMI status (its number,
    or a pythonfmu ``Fmi2Status`` name); ``status N`` for a number FMI does not define."""
    if isinstance(status, str):
        return status.lower()
    return _STATUS.get(int(status), f"status {int(status)}")


def check_level(level: str) -> str:
    """``level`` if it is one of :data:`LEVELS` (:class:`ValueError` otherwise)."""
    if level not in LEVELS:
        raise ValueError(f"log level {level!r}: allowed {', '.join(LEVELS)}")
    return level


@dataclass
class UnitMessage:
    """One distinct message of one unit, with how often it came.

    Attributes
    ----------
    unit : str
        The unit's instance name.
    time : float
        Simulation time (s) of its first occurrence: the start of the step (or the start time in
        initialisation) during which the unit sent it.
    status : str
        ``ok``, ``warning``, ``discard``, ``error``, ``fatal`` or ``pending``.
    category : str
        The FMI log category the unit gave (``logStatusWarning``...; may be empty).
    message : str
        The text.
    count : int
        How many times the unit sent it (same status, category and text).
    last_time : float
        Simulation time (s) of its last occurrence.
    """

    unit: str
    time: float
    status: str
    category: str
    message: str
    count: int = 1
    last_time: float = math.nan

    @property
    def level(self) -> str:
        """The level it shows from (:data:`LEVELS`)."""
        level = _LEVEL_OF_STATUS.get(self.status, "warning")
        return "debug" if level == "info" and "debug" in self.category.lower() else level

    def shown_at(self, level: str) -> bool:
        """Whether ``--log-level level`` shows it."""
        return LEVELS.index(self.level) >= LEVELS.index(check_level(level))

    def _text(self) -> str:
        """The text without the unit's own name in front (our slaves start with it)."""
        head = f"{self.unit}: "
        return self.message[len(head) :] if self.message.startswith(head) else self.message

    def _times(self) -> str:
        if self.count > 1 and self.last_time != self.time:
            return f"t = {self.time:.9g} .. {self.last_time:.9g} s"
        return f"t = {self.time:.9g} s"

    def line(self) -> str:
        """One terminal line: ``gear [warning, t = 0 s] TEXT (x 640)``."""
        times = f"t = {self.time:.9g} s"
        return f"{self.unit} [{self.status}, {times}] {self._text()}" + (
            f" (x {self.count})" if self.count > 1 else ""
        )

    def note(self) -> str:
        """The manifest note: unit, status, category, time span, text and count."""
        category = f", {self.category}" if self.category else ""
        return f"{self.unit} [{self.status}{category}, {self._times()}] {self._text()}" + (
            f" (x {self.count})" if self.count > 1 else ""
        )

    def as_dict(self) -> dict[str, Any]:
        """The manifest's ``unit_messages`` entry."""
        return {
            "unit": self.unit,
            "time": self.time,
            "last_time": self.last_time,
            "status": self.status,
            "category": self.category,
            "message": self.message,
            "count": self.count,
        }


class UnitLog:
    """The distinct messages of one unit, in the order they first came.

    Parameters
    ----------
    unit : str
        The unit's instance name.
    max_distinct : int
        Distinct messages kept; later new ones are only counted (:attr:`dropped`), so a unit that
        writes a different text every step cannot fill the memory.
    """

    def __init__(self, unit: str, max_distinct: int = 200) -> None:
        self.unit = unit
        self.max_distinct = max_distinct
        self._by_key: dict[tuple[str, str, str], UnitMessage] = {}
        self.dropped = 0

    def add(self, time: float, status: int | str, category: str | None, message: str) -> None:
        """Record one message sent at ``time`` (s)."""
        name = status_name(status)
        key = (name, category or "", message.strip())
        entry = self._by_key.get(key)
        if entry is not None:
            entry.count += 1
            entry.last_time = time
        elif len(self._by_key) < self.max_distinct:
            self._by_key[key] = UnitMessage(self.unit, time, name, key[1], key[2], 1, time)
        else:
            self.dropped += 1

    def messages(self) -> list[UnitMessage]:
        """Every distinct message kept, first come first."""
        return list(self._by_key.values())

    def clear(self) -> None:
        """Forget every message (a unit initialised again)."""
        self._by_key.clear()
        self.dropped = 0


def merge(logs: Iterable[UnitLog], level: str = DEFAULT_LEVEL) -> tuple[list[UnitMessage], list[str]]:
    """The messages of several units shown at ``level``, by the time of their first occurrence, and
    a note per unit that dropped distinct messages beyond its limit.

    Raises
    ------
    ValueError
        ``level`` is not one of :data:`LEVELS`.
    """
    check_level(level)
    logs = list(logs)
    shown = [m for log in logs for m in log.messages() if m.shown_at(level)]
    shown.sort(key=lambda m: m.time if math.isfinite(m.time) else -math.inf)
    dropped = [
        f"{log.unit}: {log.dropped} more messages of other texts were counted, not kept "
        f"(the first {log.max_distinct} distinct ones are)"
        for log in logs
        if log.dropped
    ]
    return shown, dropped
