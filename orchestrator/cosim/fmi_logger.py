"""The FMI 2.0 callbacks of the FMU units: a logger that formats the message as FMI says (a printf
format with its arguments) and hands it to the unit it belongs to.

FMI 2.0's ``fmi2CallbackLogger`` is variadic (``message`` is a printf format, its arguments follow),
which a ctypes callback cannot read. fmpy ships a small C proxy (``fmpy/logging``) that formats with
``vsnprintf`` and calls a Python logger, but it keeps that logger in one static variable of its
library: the last callbacks given to it win, for every FMU of the process (fmpy's own default
callbacks included). So this module loads its own copy of that library (a copy of the file, so that
the dynamic loader gives it its own statics) with one Python logger that passes each message on by
the ``componentEnvironment`` of the callbacks, one number per unit: the messages of two units never
mix, and fmpy's own logging is left as it was. Where no copy can be loaded (a temporary folder
mounted ``noexec``), fmpy's own proxy is used (the dispatch by ``componentEnvironment`` still keeps the
units apart; fmpy's default callbacks then print nothing until fmpy installs them again); without any
proxy (fmpy's library missing), messages are passed on unformatted, as the format text.
"""

from __future__ import annotations

import ctypes
import itertools
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["LogSink", "make_callbacks", "release_callbacks"]

#: ``sink(status, category, message)`` of one unit.
LogSink = Callable[[int, str, str], None]

_SINKS: dict[int, LogSink] = {}
_KEYS = itertools.count(1)
_state: dict[str, Any] = {}


def _text(value: bytes | None) -> str:
    return "" if value is None else value.decode("utf-8", "replace")


def _dispatch(env: Any, instance: Any, status: int, category: bytes | None, message: bytes | None) -> None:
    sink = _SINKS.get(int(env or 0))
    if sink is not None:
        sink(int(status), _text(category), _text(message))


def _proxy() -> Callable[[Any], None] | None:
    """``addLoggerProxy`` of this module's own copy of fmpy's logging library (None without it)."""
    if "proxy" not in _state:
        _state["proxy"] = None
        try:
            import fmpy
            from fmpy import logging as fmpy_logging

            name = f"logging{fmpy.sharedLibraryExtension}"
            original = Path(fmpy_logging.__file__).parent / fmpy.platform / name
            folder = Path(tempfile.mkdtemp(prefix="gcs-fmi-logger-"))
            try:
                copy = folder / original.name
                shutil.copyfile(original, copy)
                library = ctypes.CDLL(str(copy))  # mapped: the file can go
            finally:
                shutil.rmtree(folder, ignore_errors=True)
            add = library.addLoggerProxy
            add.argtypes, add.restype = [ctypes.c_void_p], None
            _state["library"], _state["proxy"] = library, add
        except Exception:  # no private copy (a temporary folder that cannot hold a library): fmpy's
            try:  # own proxy, shared with fmpy's default callbacks (module docstring)
                from fmpy.logging import addLoggerProxy

                _state["proxy"] = lambda address: addLoggerProxy(ctypes.c_void_p(address))
            except Exception:  # no proxy at all: messages unformatted
                pass
    return _state["proxy"]


def make_callbacks(sink: LogSink) -> tuple[Any, int]:
    """FMI 2.0 callbacks whose logger formats each message and calls ``sink``.

    Parameters
    ----------
    sink : callable
        ``sink(status, category, message)``: the fmi2Status number, the category ("" for none) and
        the formatted text.

    Returns
    -------
    callbacks : fmpy.fmi2.fmi2CallbackFunctions
        To pass to ``fmi2Instantiate`` (keep it alive as long as the instance).
    key : int
        For :func:`release_callbacks` once the instance is freed.
    """
    from fmpy import fmi2

    if "logger" not in _state:
        _state["logger"] = fmi2.fmi2CallbackLoggerTYPE(_dispatch)  # one for the process, kept alive
    key = next(_KEYS)
    cb = fmi2.fmi2CallbackFunctions()
    cb.logger = _state["logger"]
    cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
    cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
    cb.componentEnvironment = key
    add = _proxy()
    if add is not None:
        add(ctypes.addressof(cb))  # the formatting C function in front of the Python logger
    _SINKS[key] = sink
    return cb, key


def release_callbacks(key: int) -> None:
    """Forget the sink of :func:`make_callbacks` ``key`` (later messages to it are dropped)."""
    _SINKS.pop(key, None)
