"""A scratch folder per run for the files FMUs unpack, and the removal of those a killed run left.

fmpy unpacks every FMU a run instantiates into a temporary folder (``tempfile.mkdtemp``, about 4 MB
for the built-in FMUs); the unit removes it when it terminates, which a SIGKILLed process never
does. During a run, :func:`scratch_dir` points :mod:`tempfile` at one folder of that run,
``gcs-run-<pid>-*`` in the system's temporary folder, removed when the run ends; and it removes
the folders of runs whose process no longer exists, so a killed run's unpacked FMUs are gone at
the next run.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["remove_stale_scratch", "scratch_dir"]

_NAME = re.compile(r"^gcs-run-(\d+)-")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    return True


def remove_stale_scratch(base: str | os.PathLike | None = None) -> list[Path]:
    """Remove the scratch folders of this user's runs whose process is gone; returns them."""
    base = Path(base or tempfile.gettempdir())
    removed = []
    with contextlib.suppress(OSError):
        for p in base.iterdir():
            m = _NAME.match(p.name)
            if m is None or not p.is_dir() or p.stat().st_uid != os.getuid() or _alive(int(m.group(1))):
                continue
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


@contextlib.contextmanager
def scratch_dir() -> Iterator[Path]:
    """Make :mod:`tempfile` create its folders in one scratch folder of this run, removed at the end."""
    base = tempfile.gettempdir()
    remove_stale_scratch(base)
    path = Path(tempfile.mkdtemp(prefix=f"gcs-run-{os.getpid()}-", dir=base))
    previous = tempfile.tempdir
    tempfile.tempdir = str(path)
    try:
        yield path
    finally:
        tempfile.tempdir = previous
        shutil.rmtree(path, ignore_errors=True)
