"""Clean stops: SIGINT (Ctrl-C), SIGTERM and SIGHUP (terminal closed) become a flag checked between steps."""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from typing import Any

__all__ = ["STOP_SIGNALS", "RunInterrupted", "StopFlag", "interruptible"]

#: The signals that stop a run cleanly.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class RunInterrupted(KeyboardInterrupt):
    """Raised in the main thread on a second signal (and used for Ctrl-C) to stop a run cleanly."""


class StopFlag:
    """Set by SIGINT/SIGTERM/SIGHUP; the run loop checks it between steps (see :func:`interruptible`)."""

    def __init__(self) -> None:
        self.signal: str | None = None

    def __bool__(self) -> bool:
        return self.signal is not None


@contextlib.contextmanager
def interruptible() -> Iterator[StopFlag]:
    """Catch SIGINT (Ctrl-C), SIGTERM and SIGHUP as a flag, checked between communication steps.

    A signal must not raise inside a unit: the FMUs run Python code called from C, where an exception
    would turn into an FMI error instead of a clean stop. A second signal raises
    :class:`RunInterrupted` at once.
    """
    flag = StopFlag()

    def handler(signum: int, frame: Any) -> None:
        if flag:
            raise RunInterrupted(f"signal {signal.Signals(signum).name} (second)")
        flag.signal = signal.Signals(signum).name

    try:
        # a signal the process ignores stays ignored (nohup, background jobs)
        previous = {
            s: signal.signal(s, handler) for s in STOP_SIGNALS if signal.getsignal(s) != signal.SIG_IGN
        }
    except ValueError:  # not in the main thread: leave signals alone
        yield flag
        return
    try:
        yield flag
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
