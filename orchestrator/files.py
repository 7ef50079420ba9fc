"""Atomic file writes and JSON encoding shared by every layer that writes files.

A file is written to a temporary name in its folder, flushed to the disk and moved into place with
:func:`os.replace` (atomic on POSIX): a reader, or a process killed at any instant, never sees a half
file. A write that fails (a full disk: ``OSError`` ENOSPC) removes the temporary file and raises.
The file gets the mode ``open`` would give it (:func:`file_mode`: the umask decides, ``0o644``
under umask 022), not the private ``0o600`` of :func:`tempfile.mkstemp`.

NetCDF files are built in memory first (:func:`gearcosim.netcdf.netcdf_bytes`) and then written as bytes: HDF5
writing straight to a full disk does not raise a clean error but can crash the process
(h5py 3.16, h5netcdf 1.8: "file write failed ... No space left on device", then a segmentation
fault), while a plain write raises ``OSError`` and leaves nothing behind.
"""

from __future__ import annotations

import datetime as _dt
import os
import stat
import tempfile
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "MAX_UNPACKED_BYTES",
    "file_mode",
    "file_problem",
    "fmu_archive_problem",
    "json_default",
    "unpacked_size_problem",
    "write_atomic",
    "write_atomic_group",
]

#: Largest total an FMU may unpack to (bytes, the sum of its entries' sizes); the built-in FMUs
#: unpack to about 4 MB. A larger archive (a zip bomb) is refused before anything is written.
MAX_UNPACKED_BYTES = 2**30


def write_atomic(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Write a file through ``write(tmp_path)``, flush it to the disk and move it into place atomically."""
    return write_atomic_group([(path, write)])[0]


def write_atomic_group(files: Sequence[tuple[str | Path, Callable[[Path], object]]]) -> list[Path]:
    """Write several files as :func:`write_atomic` does, all or none: each is written to its temporary
    name and flushed first, and only when every one succeeded are they moved into place (a full disk
    half-way leaves the earlier versions of all of them)."""
    staged: list[tuple[Path, Path]] = []
    mode = file_mode()
    try:
        for name, write in files:
            path = Path(name)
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
        for path, staged_tmp in staged:
            os.replace(staged_tmp, path)
    finally:
        for _, staged_tmp in staged:
            if staged_tmp.exists():
                staged_tmp.unlink()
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


def json_default(obj: Any) -> Any:
    """``json.dumps(default=...)`` for numpy scalars and arrays, paths and dates."""
    import numpy as np  # here, not at the top: the command line imports this module (start-up time)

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


def fmu_archive_problem(path: str | Path) -> str | None:
    """Why the FMU file ``path`` is damaged (not a zip archive, cut short, an entry whose CRC does not
    match, no ``modelDescription.xml``), or None when it is whole.

    Every entry is read and checked against its CRC (about 25 ms for the built-in damper FMU).
    """
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            bad = z.testzip()
    except (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, ValueError, RuntimeError) as exc:
        return f"{type(exc).__name__}: {exc}"
    if bad is not None:
        return f"its entry {bad} is damaged (CRC mismatch)"
    if "modelDescription.xml" not in names:
        return "it has no modelDescription.xml"
    return None


def unpacked_size_problem(path: str | Path, limit: int | None = None) -> str | None:
    """Why the FMU (zip) at ``path`` must not be unpacked: its entries add up to more than ``limit``
    bytes (default :data:`MAX_UNPACKED_BYTES`); None when it may (or when it is no readable zip: the
    caller reports that).

    The sizes are the archive's own; :mod:`zipfile` never writes more than an entry declares, so the
    check bounds what unpacking writes.
    """
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, ValueError):
        return None
    limit = MAX_UNPACKED_BYTES if limit is None else limit
    total = sum(i.file_size for i in infos)
    if total <= limit:
        return None
    biggest = max(infos, key=lambda i: i.file_size)
    return (
        f"{Path(path).name} would unpack to {total / 2**20:.0f} MiB ({len(infos)} entries, the largest "
        f"{biggest.filename} {biggest.file_size / 2**20:.0f} MiB from {biggest.compress_size} bytes), more "
        f"than the {limit / 2**20:.0f} MiB an FMU may unpack to: refused (a damaged or hostile archive?)"
    )
