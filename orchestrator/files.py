"""Atomic file writes and JSON encoding shared by every layer that writes files.

A file is written to a temporary name in its folder, flushed to the disk and moved into place with
:func:`os.replace` (atomic on POSIX): a reader, or a process killed at any instant, never sees a half
file. A write that fails (a full disk: ``OSError`` ENOSPC) removes the temporary file and raises.
The file gets the mode ``open`` would give it (:func:`file_mode`: the umask decides, ``0o644``
under umask 022), not the private ``0o600`` of :func:`tempfile.mkstemp`.

NetCDF files are built in memory first (:func:`netcdf_bytes`) and then written as bytes: HDF5
writing straight to a full disk does not raise a clean error but can crash the process
(h5py 3.16, h5netcdf 1.8: "file write failed ... No space left on device", then a segmentation
fault), while a plain write raises ``OSError`` and leaves nothing behind.
"""

from __future__ import annotations

import datetime as _dt
import os
import stat
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["file_mode", "file_problem", "json_default", "netcdf_bytes", "write_atomic", "write_atomic_group"]


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Write a file through ``write(tmp_path)``, flush it to the disk and move it into place atomically."""
    return write_atomic_group([(path, write)])[0]


def write_atomic_group(files: Sequence[tuple[str | Path, Callable[[Path], None]]]) -> list[Path]:
    """Write several files as :func:`write_atomic` does, all or none: each is written to its temporary
    name and flushed first, and only when every one succeeded are they moved into place (a full disk
    half-way leaves the earlier versions of all of them)."""
    staged: list[tuple[Path, Path]] = []
    mode = file_mode()
    try:
        for path, write in files:
            path = Path(path)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            try:
                os.fchmod(fd, mode)  # mkstemp makes it 0600; a result file is an ordinary file
            finally:
                os.close(fd)
            staged.append((path, Path(tmp)))
            try:
                write(Path(tmp))
                with open(tmp, "rb+") as fh:
                    os.fsync(fh.fileno())
            except OSError as exc:
                if exc.errno is not None and exc.filename in (None, tmp, Path(tmp)):
                    raise OSError(exc.errno, exc.strerror, str(path)) from exc
                raise
        for path, tmp in staged:
            os.replace(tmp, path)
    finally:
        for _, tmp in staged:
            if tmp.exists():
                tmp.unlink()
    return [path for path, _ in staged]


def file_mode() -> int:
    """The mode a new file gets from ``open``: ``0o666`` less this process's umask (``0o644`` under
    umask 022). Read from ``/proc/self/status`` where it can be (setting the umask to read it back is
    not thread-safe), else by setting and restoring it."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def file_problem(path: str | Path, what: str) -> str | None:
    """Why ``path`` is not a regular file to read as ``what`` (``"a CSV file"``), or None when it is.

    ``"file not found"`` only when nothing is there; a folder is ``"is a folder, not a file"`` and a
    FIFO, device or socket ``"is not a regular file (a FIFO)"``: reading those would block (a FIFO)
    or never end (``/dev/zero``). Symbolic links are followed (the user named the path).
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            return f"{path} is a symbolic link to a missing file ({os.readlink(path)}): give {what}"
        return f"file not found: {path}"
    except OSError as exc:
        return f"{path}: cannot be read: {exc.strerror or exc}"
    if stat.S_ISDIR(st.st_mode):
        return f"{path} is a folder, not a file: give {what}"
    if not stat.S_ISREG(st.st_mode):
        kind = next(
            (name for test, name in _SPECIAL if test(st.st_mode)),
            "a special file",
        )
        return f"{path} is not a regular file ({kind}): give {what}"
    return None


_SPECIAL = (
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def netcdf_bytes(ds: Any) -> memoryview:
    """An xarray Dataset as the bytes of a NetCDF4 file (h5netcdf), built in memory."""
    return ds.to_netcdf(engine="h5netcdf")


def json_default(obj: Any) -> Any:
    """``json.dumps(default=...)`` for numpy scalars and arrays, paths and dates."""
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (_dt.date, _dt.datetime)):
        return obj.isoformat()
    return str(obj)
