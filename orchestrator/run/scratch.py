"""A scratch folder per run for the files FMUs unpack, and the removal of those a killed run left.

fmpy unpacks every FMU a run instantiates into a temporary folder (about 4 MB for the built-in
FMUs); the unit removes it when it terminates, which a SIGKILLed process never does. During a run,
:func:`scratch_dir` points :mod:`tempfile` at one folder of that run, ``gcs-run-<pid>-*`` in the
system's temporary folder, removed when the run ends; and it removes the folders of runs (and the
unpacked FMUs of validations, ``gcs-fmu-<pid>-*``) whose process is gone and whose owner lock is free
(:mod:`gearcosim.cosim.tempdirs`), so a killed run's unpacked FMUs are gone at the next run, and a
concurrent run's are kept.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from gearcosim.cosim.tempdirs import OwnedDir, remove_stale

__all__ = ["remove_stale_scratch", "scratch_dir"]


def remove_stale_scratch(base: str | os.PathLike | None = None) -> list[Path]:
    """Remove the scratch and unpack folders of this user's processes that are gone; returns them."""
    return remove_stale(base)


@contextlib.contextmanager
def scratch_dir() -> Iterator[Path]:
    """Make :mod:`tempfile` create its folders in one scratch folder of this run, removed at the end."""
    base = tempfile.gettempdir()
    remove_stale(base)
    folder = OwnedDir("run", base=base)
    previous = tempfile.tempdir
    tempfile.tempdir = str(folder.path)
    try:
        yield folder.path
    finally:
        tempfile.tempdir = previous
        folder.remove()
