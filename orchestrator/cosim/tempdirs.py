"""Temporary folders of a process that the next process removes once their owner is gone.

fmpy unpacks every FMU an instance needs (validation's dry initialisation, every run) into a
temporary folder; the unit removes it when it terminates, which a process killed outright (SIGKILL,
a crash) never does. Each such folder is named ``gcs-<kind>-<pid>-...`` (``kind`` is ``fmu`` for an
unpacked FMU, ``run`` for a run's scratch folder, :mod:`gearcosim.run.scratch`) and holds a file
``.gcs-owner`` that its process keeps ``flock``-ed while it lives. :func:`remove_stale` removes the
folders of this user whose process is gone *and* whose lock is free: the pid check alone could take
a live process of another pid namespace (a container sharing ``/tmp``) for a dead one, the lock
check alone a folder still being created; a pid reused by another process keeps a folder (it is
removed later). Folders of older versions (``gcs_<unit>_*``, no pid) are left alone.

:func:`unpack_fmu` refuses an archive whose entries add up to more than
:data:`gearcosim.files.MAX_UNPACKED_BYTES` before anything is written, and removes its folder when
unpacking fails (a full disk), naming the FMU, the folder and the cause.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import shutil
import stat
import tempfile
from pathlib import Path

from gearcosim.cosim.interface import UnitError
from gearcosim.files import unpacked_size_problem

__all__ = ["OWNER_FILE", "FmuUnpackError", "OwnedDir", "remove_stale", "unpack_fmu"]

#: The file inside an owned folder that its process keeps locked.
OWNER_FILE = ".gcs-owner"
_NAME = re.compile(r"^gcs-(?:run|fmu)-(\d+)-")


class FmuUnpackError(UnitError):
    """An FMU cannot be unpacked (too large, a full disk, a damaged archive); its folder is removed."""


class OwnedDir:
    """A temporary folder ``gcs-<kind>-<pid>-<label>*`` locked by this process until :meth:`remove`.

    Parameters
    ----------
    kind : str
        ``"fmu"`` or ``"run"``.
    label : str
        Part of the name (a unit's name), made safe for a file name.
    base : path-like, optional
        Where (default: :func:`tempfile.gettempdir`).
    """

    def __init__(self, kind: str, label: str = "", base: str | os.PathLike | None = None) -> None:
        safe = re.sub(r"[^A-Za-z0-9_.]", "_", label)[:40]
        prefix = f"gcs-{kind}-{os.getpid()}-" + (f"{safe}-" if safe else "")
        self.path = Path(tempfile.mkdtemp(prefix=prefix, dir=base))
        self._fd: int | None = os.open(
            self.path / OWNER_FILE, os.O_CREAT | os.O_WRONLY | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600
        )
        fcntl.flock(self._fd, fcntl.LOCK_EX)

    def remove(self) -> None:
        """Remove the folder, then drop the lock (idempotent)."""
        shutil.rmtree(self.path, ignore_errors=True)
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._fd)
            self._fd = None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    return True


def _locked(folder: Path) -> bool:
    """True when a process holds the folder's owner lock (False when there is no owner file)."""
    try:
        fd = os.open(folder / OWNER_FILE, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)  # closing drops a lock taken here
    return False


def remove_stale(base: str | os.PathLike | None = None) -> list[Path]:
    """Remove this user's ``gcs-run-*`` and ``gcs-fmu-*`` folders in ``base`` (default: the temporary
    folder) whose process is gone and whose owner lock is free; returns them."""
    base = Path(base or tempfile.gettempdir())
    removed = []
    with contextlib.suppress(OSError):
        for p in base.iterdir():
            m = _NAME.match(p.name)
            if m is None:
                continue
            try:
                st = p.lstat()
            except OSError:
                continue
            if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid():
                continue  # a link or a file planted there, or another user's
            if _alive(int(m.group(1))) or _locked(p):
                continue
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def unpack_fmu(path: Path, unit: str) -> OwnedDir:
    """Unpack the FMU at ``path`` into a new owned folder for the unit ``unit``.

    Raises
    ------
    FmuUnpackError
        The archive would unpack to more than :data:`gearcosim.files.MAX_UNPACKED_BYTES` (nothing is
        written), or unpacking failed (the folder is removed); the message names the unit, the FMU,
        the folder and the cause.
    """
    from fmpy import extract

    too_big = unpacked_size_problem(path)
    if too_big is not None:
        raise FmuUnpackError(f"unit {unit!r}: {path}: {too_big}")
    folder = OwnedDir("fmu", unit)
    try:
        extract(str(path), unzipdir=str(folder.path))
    except BaseException as exc:
        folder.remove()
        if not isinstance(exc, Exception):
            raise
        cause = f"{exc.strerror} ({exc.filename})" if isinstance(exc, OSError) and exc.strerror else exc
        hint = (
            " (the disk is full: free space there, or set TMPDIR to a folder with room)"
            if (isinstance(exc, OSError) and exc.errno == 28)
            else ""
        )
        raise FmuUnpackError(
            f"unit {unit!r}: cannot unpack {path} into {folder.path}: {type(exc).__name__}: {cause}{hint}; "
            "the folder is removed"
        ) from exc
    return folder
