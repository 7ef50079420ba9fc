"""What a long step is doing, said on the ``gearcosim`` logger: building FMUs, compiling kernels, training.

The library says, the command line shows: every message goes to the ``gearcosim`` logger at level
INFO (warnings at WARNING), and :func:`show_on_stderr` (called by ``gearcosim.cli.main``) prints them
on stderr as ``gearcosim: MESSAGE``. A script sees them after ``logging.basicConfig(level="INFO")``
and nothing otherwise (the warnings through Python's last-resort handler).

:func:`step` says a step only when it takes long: a cached FMU or a kernel already compiled says
nothing, a first build says what it builds and how long it took.

Number formats of messages and tables: :func:`short` (the one helper, so that a refusal reads
``0.00018``, not ``0.00017999999999999998``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

__all__ = ["LOGGER", "CountedModel", "first_call", "say", "short", "show_on_stderr", "step", "value_text"]

#: The logger of every status message and warning of the package.
LOGGER = logging.getLogger("gearcosim")

#: Seconds a step runs before it is said (a step shorter than this says nothing).
SAY_AFTER = 2.0


def say(message: str) -> None:
    """Say one status line (INFO on :data:`LOGGER`)."""
    LOGGER.info(message)


@contextlib.contextmanager
def step(what: str, *, after: float = SAY_AFTER) -> Iterator[None]:
    """Say ``WHAT ...`` when the block is still running ``after`` seconds in, and ``WHAT: done in T s``
    when it ends (only when it was said).

    Parameters
    ----------
    what : str
        What the block does, with its place and reason, e.g. ``"building ErsfdDamper.fmu into
        ~/.cache/gearcosim/fmus/0.1.0-abc (first use of these sources)"``.
    after : float
        Seconds before the step is said; 0 says it at once.
    """
    said = threading.Event()

    def announce() -> None:
        said.set()
        say(f"{what} ...")

    t0 = time.perf_counter()
    timer = None
    if after <= 0:
        announce()
    else:
        timer = threading.Timer(after, announce)
        timer.daemon = True
        timer.start()
    try:
        yield
    finally:
        if timer is not None:
            timer.cancel()
        if said.is_set():
            say(f"{what}: done in {time.perf_counter() - t0:.1f} s")


def first_call(kernel: Any, what: str) -> contextlib.AbstractContextManager[None]:
    """A :func:`step` around the first call in this process of a numba kernel, else nothing.

    The first call loads the kernel from numba's disk cache, or compiles it (a minute on a 2-core
    machine) when the cache holds none for today's sources; the step is said when that is slow, and
    its time includes the call's own work.

    Parameters
    ----------
    kernel : numba dispatcher
        The kernel (``signatures`` empty until its first call).
    what : str
        The kernel's name in the message (``"the state kernel"``).
    """
    if getattr(kernel, "signatures", True):
        return contextlib.nullcontext()
    return step(f"first call of {what} (loads it, or compiles it on first use: cached after)")


def short(value: float, digits: int = 6) -> str:
    """A number as a person reads it: ``digits`` significant digits, no float noise.

    ``short(0.00017999999999999998)`` is ``"0.00018"``, ``short(1975.4812)`` is ``"1975.48"``,
    ``short(3.0)`` is ``"3"``; infinities and NaN as ``inf``, ``-inf``, ``nan``.

    Parameters
    ----------
    value : float
        The number (an int or a numpy scalar too).
    digits : int
        Significant digits (``g`` format).
    """
    v = float(value)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def value_text(value: Any) -> str:
    """A value in a message: a float by :func:`short`, anything else by its ``repr`` (``'ersfd'``,
    ``8``, ``True``)."""
    if isinstance(value, float):
        return short(value)
    return repr(value)


class CountedModel:
    """A damper model whose ``evaluate_many`` shows its progress: a bar over states on stderr, when a
    call takes longer than :data:`SAY_AFTER`.

    Everything else is the wrapped model's (``params``, ``grid``, ``film``, ``evaluate`` ...), so it
    stands in for the full model where ``ersfd.surrogate.train`` or ``ersfd.surrogate_check`` take one.
    The states go in chunks of ``chunk`` rows; the first state alone, said as a :func:`step` when it is
    slow (the first call compiles the model's numba kernels).

    Parameters
    ----------
    model : object
        A model with ``evaluate_many(X)`` over rows ``[x, y, vx, vy]`` returning a result of arrays
        (``ersfd.ERSFD``); its result type must have ``ersfd.result.stack_results``-compatible fields.
    what : str
        What the evaluations are for (``"training states"``), the bar's label.
    chunk : int
        Rows per call of the wrapped ``evaluate_many``.
    """

    def __init__(self, model: Any, what: str, chunk: int = 64) -> None:
        self._model = model
        self._what = what
        self._chunk = int(chunk)
        self._compiled = False

    def __getattr__(self, name: str) -> Any:
        return getattr(self._model, name)

    def evaluate_many(self, X: Any) -> Any:
        """The wrapped model's ``evaluate_many(X)``, in chunks, with a progress bar on stderr."""
        import numpy as np
        from tqdm import tqdm

        X = np.asarray(X, dtype=float)
        parts = []
        start = 0
        if not self._compiled and len(X):
            with step("first full-model state (the first time: compiling the film kernels, cached after)"):
                parts.append(self._model.evaluate_many(X[:1]))
            self._compiled, start = True, 1
        with tqdm(
            total=len(X),
            initial=start,
            desc=self._what,
            unit=" states",
            file=sys.stderr,
            leave=False,
            delay=SAY_AFTER,  # a call over in less is not shown
        ) as bar:
            for i in range(start, len(X), self._chunk):
                parts.append(self._model.evaluate_many(X[i : i + self._chunk]))
                bar.update(len(X[i : i + self._chunk]))
        return _concatenate(parts)


def _concatenate(parts: list[Any]) -> Any:
    """One result of arrays from results of arrays (a dataclass: each field concatenated)."""
    import dataclasses

    import numpy as np

    if len(parts) == 1:
        return parts[0]
    first = parts[0]
    return dataclasses.replace(
        first,
        **{
            f.name: np.concatenate([np.atleast_1d(getattr(p, f.name)) for p in parts])
            for f in dataclasses.fields(first)
        },
    )


class _StderrHandler(logging.StreamHandler):
    """Writes to the ``sys.stderr`` of the moment (pytest's capture, a redirected stream), never to
    one that was replaced and closed since."""

    @property
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, value: Any) -> None:
        pass


def show_on_stderr(level: int = logging.INFO) -> None:
    """Print the package's messages on stderr as ``gearcosim: MESSAGE`` (the command line; once)."""
    if any(isinstance(h, _StderrHandler) for h in LOGGER.handlers):
        return
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("gearcosim: %(message)s"))
    LOGGER.addHandler(handler)
    LOGGER.setLevel(level)
