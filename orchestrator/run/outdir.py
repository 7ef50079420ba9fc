"""Output folders: the policy for an existing folder, one lock per folder, the temporary sibling.

A run folder ``OUT`` is never written in place:

1. ``OUT`` is claimed (:func:`claim_run_folder`): a lock (:class:`FolderLock`, ``flock`` on
   ``PARENT/.NAME.lock``) makes a second run on the same folder fail at once; a folder that holds
   an earlier run is refused unless ``overwrite`` is given; a folder that holds anything else
   (files that are not a run) is refused even then, so ``--overwrite`` can never delete a folder
   that a run did not write;
2. the run writes into the sibling ``OUT.partial`` (manifest, checkpoints, data, figures);
3. when the run ends (complete, failed or interrupted) the sibling is moved into place
   (:meth:`RunTarget.commit`): ``OUT`` is replaced whole, so the files of two runs never mix. The
   earlier run stays intact until that moment.

A process killed with SIGKILL cannot move anything: its last checkpoint stays in ``OUT.partial``
(manifest status ``running``) and ``OUT`` is as it was. The next run on ``OUT`` refuses to start
while that folder exists (it names it and its checkpoint), unless ``overwrite`` discards it.

The lock is an advisory ``flock``: the kernel drops it when its process dies, even by SIGKILL, so
a stale lock file never blocks anyone. Locks taken again by the process that holds them nest
(a study locks its folder, and the sweep inside it locks it again).

Names: :func:`safe_name` turns a scenario name into one path component (``"../../escape"`` cannot
leave the results folder).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import fcntl
import json
import os
import re
import shutil
import socket
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

#: The resume file of a resumable run's folder (gearcosim.run.resume writes and reads it).
RESUME_FILE = "resume_state.npz"


def interrupted_resumable(manifest: dict[str, Any], folder: Path) -> bool:
    """A run stopped by a signal (``manifest`` status ``interrupted``) that is resumable and kept its
    resume file in ``folder`` (``gearcosim run --resume`` takes it up)."""
    return (
        manifest.get("status") == "interrupted"
        and bool((manifest.get("resume") or {}).get("resumable"))
        and (folder / RESUME_FILE).is_file()
        and not (folder / RESUME_FILE).is_symlink()
    )


__all__ = [
    "FolderLock",
    "RunFolderError",
    "RunTarget",
    "claim_run_folder",
    "default_run_folder",
    "describe_os_error",
    "folder_lock",
    "interrupted_resumable",
    "safe_name",
]


class RunFolderError(ValueError):
    """An output folder that cannot be used; the message says which, why and what to do (one line).

    ``taken`` is true when the folder is in use by another process or holds something (another
    free name would do), false when it cannot be created or written at all.
    """

    def __init__(self, message: str, taken: bool = False) -> None:
        super().__init__(message)
        self.taken = taken


def describe_os_error(exc: OSError, what: str) -> str:
    """``what: reason (file)`` of an ``OSError``, for one-line messages."""
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENOSPC:
        reason += " (the disk is full: free space)"
    elif exc.errno == errno.EDQUOT:
        reason += " (disk quota exceeded)"
    elif exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        reason += " (no permission to write there: choose another folder)"
    name = getattr(exc, "filename", None)
    return f"{what}: {reason}" + (f": {name}" if name else "")


# ---------------------------------------------------------------------------------------------------
# locks
# ---------------------------------------------------------------------------------------------------
#: Locks this process holds: lock file -> [fd, depth].
_HELD: dict[str, list[int]] = {}


class FolderLock:
    """An exclusive lock on ``path`` (a lock file), refused at once when another process holds it.

    Parameters
    ----------
    path : Path
        The lock file (created; removed on release). Opened without following a symbolic link:
        anything at that path but a plain file is refused (:class:`RunFolderError`) and left alone.
    what : str
        What is locked, for the refusal message (``"run folder results/q"``).
    """

    def __init__(self, path: Path, what: str) -> None:
        self.path = Path(path)
        self.what = what
        self._key = str(self.path.absolute())
        self._held = False

    def acquire(self) -> FolderLock:
        """Take the lock; :class:`RunFolderError` naming the holder when another process has it."""
        if self._held:
            return self
        held = _HELD.get(self._key)
        if held is not None:
            held[1] += 1
            self._held = True
            return self
        while True:
            fd = self._open()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise RunFolderError(
                    f"the {self.what} is in use by another process ({holder}); wait for it to end "
                    "or choose another folder",
                    taken=True,
                ) from None
            try:  # the file locked must still be the one at path (a holder removes it on release)
                same = os.lstat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        info = {"pid": os.getpid(), "host": socket.gethostname(), "since": _now()}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(info).encode())
        _HELD[self._key] = [fd, 1]
        self._held = True
        return self

    def _open(self) -> int:
        """The lock file's descriptor, never through a symbolic link (``O_NOFOLLOW``): a link, or
        anything but a plain file with one name, planted at the lock path is refused and left alone
        (it was truncated and overwritten with the holder's pid through the link)."""
        flags = os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW | os.O_NONBLOCK
        try:
            fd = os.open(self.path, flags, 0o644)
        except OSError as exc:
            if exc.errno == errno.ELOOP or self.path.is_symlink():
                raise RunFolderError(self._refusal("is a symbolic link"), taken=True) from None
            if exc.errno == errno.EISDIR:
                raise RunFolderError(self._refusal("is a folder"), taken=True) from None
            raise RunFolderError(describe_os_error(exc, f"cannot lock the {self.what}")) from None
        st = os.fstat(fd)
        problem = None
        if not stat.S_ISREG(st.st_mode):
            problem = "is not a regular file"
        elif st.st_nlink > 1:  # 0: a holder removed it meanwhile, acquire() opens the new one
            problem = f"is a file with {st.st_nlink} names (hard links)"
        if problem:
            os.close(fd)
            raise RunFolderError(self._refusal(problem), taken=True)
        return fd

    def _refusal(self, problem: str) -> str:
        return (
            f"cannot lock the {self.what}: its lock file {self.path} {problem}, not a lock file "
            "gearcosim made; it is left as it is: remove it, or choose another folder"
        )

    def release(self) -> None:
        """Give the lock back (the lock file is removed by the last holder)."""
        if not self._held:
            return
        self._held = False
        held = _HELD[self._key]
        held[1] -= 1
        if held[1] > 0:
            return
        del _HELD[self._key]
        with contextlib.suppress(OSError):
            os.unlink(self.path)  # while still holding it: a waiter re-checks the inode
        os.close(held[0])

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _read_holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
        return f"pid {info['pid']} on {info['host']} since {info['since']}"
    except (OSError, ValueError, KeyError):
        return "pid unknown"


def lock_path(folder: Path) -> Path:
    """The lock file of a folder: ``PARENT/.NAME.lock`` (beside it, so it survives a replacement)."""
    folder = _absolute(folder)
    return folder.parent / f".{folder.name}.lock"


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike, what: str) -> Iterator[FolderLock]:
    """Hold the lock of ``folder`` (its parent is created) for the ``with`` block."""
    folder = _absolute(Path(folder))
    _make_dirs(folder.parent, what)
    lock = FolderLock(lock_path(folder), f"{what} {folder}").acquire()
    try:
        yield lock
    finally:
        lock.release()


# ---------------------------------------------------------------------------------------------------
# names
# ---------------------------------------------------------------------------------------------------
def safe_name(name: str) -> str:
    """``name`` as one safe path component: letters, digits and ``._+-`` kept, anything else ``_``.

    Separators, ``..`` and leading dots cannot survive, so a folder named after a scenario stays
    inside the results folder (``"../../escape"`` -> ``"escape"``).
    """
    text = re.sub(r"[^A-Za-z0-9._+-]+", "_", str(name)).strip("._")
    return text[:100] or "run"


def default_run_folder(
    name: str, root: str | os.PathLike = "results", stamp: str | None = None, attempt: int = 1
) -> Path:
    """``ROOT/<safe name>-<UTC time stamp>``, the run folder when none is given; ``attempt`` > 1
    appends ``-<attempt>`` (the name of the same second was taken by another run)."""
    stamp = stamp or _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    return Path(root) / (f"{safe_name(name)}-{stamp}" + (f"-{attempt}" if attempt > 1 else ""))


# ---------------------------------------------------------------------------------------------------
# the run folder
# ---------------------------------------------------------------------------------------------------
def _absolute(path: Path) -> Path:
    return Path(os.path.abspath(path))  # ".." resolved, symbolic links kept


def _make_dirs(folder: Path, what: str) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        bad = next((p for p in [folder, *folder.parents] if p.exists() and not p.is_dir()), folder)
        raise RunFolderError(f"cannot create the {what} {folder}: {bad} is a file, not a folder") from None
    except OSError as exc:
        raise RunFolderError(describe_os_error(exc, f"cannot create the {what} {folder}")) from None


def read_run_manifest(folder: Path) -> dict[str, Any] | None:
    """The manifest of a folder written by a run, or None when it holds none (or an unreadable one)."""
    try:
        m = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return m if isinstance(m, dict) and "gearcosim_manifest" in m else None


class RunTarget:
    """A claimed run folder: the run writes into :attr:`partial`; :meth:`commit` moves it to :attr:`final`.

    Attributes
    ----------
    final : Path
        The run folder asked for.
    partial : Path
        ``final`` + ``.partial``: where the run writes until it ends.
    """

    def __init__(self, final: Path, lock: FolderLock) -> None:
        self.final = final
        self.partial = final.with_name(final.name + ".partial")
        self._lock = lock

    def commit(self) -> Path:
        """Move the finished run into place (replacing an earlier run there); returns ``final``.

        Raises
        ------
        RunFolderError
            The move failed; the run's files stay in :attr:`partial` (the message says so).
        """
        old = None
        try:
            if self.final.exists() and any(self.final.iterdir()):
                old = self.final.with_name(f".{self.final.name}.replaced-{os.getpid()}")
                os.rename(self.final, old)
            os.rename(self.partial, self.final)
        except OSError as exc:
            if old is not None and not self.final.exists():
                with contextlib.suppress(OSError):
                    os.rename(old, self.final)  # put the earlier run back
            raise RunFolderError(
                describe_os_error(
                    exc, f"the run could not be moved into place; its files are in {self.partial}"
                )
            ) from None
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.final

    def discard(self) -> None:
        """Remove :attr:`partial` (a run that wrote nothing worth keeping)."""
        shutil.rmtree(self.partial, ignore_errors=True)

    def release(self) -> None:
        """Give the folder's lock back."""
        self._lock.release()


def claim_run_folder(out: str | os.PathLike, overwrite: bool = False) -> RunTarget:
    """Lock a run folder, apply the policy for what it holds, and create its temporary sibling.

    Parameters
    ----------
    out : path-like
        The run folder. It may be missing or empty; one that holds an earlier run is refused unless
        ``overwrite`` (then it is replaced when the new run ends); one that holds anything else is
        always refused. A ``OUT.partial`` left by a killed run is refused unless ``overwrite``
        (then it is removed); one that is a symbolic link or not a folder is refused even then
        (neither it nor its target is touched).
    overwrite : bool
        Replace an earlier run (the command line's ``--overwrite``).

    Returns
    -------
    RunTarget
        Holding the lock; call :meth:`RunTarget.release` when done.

    Raises
    ------
    RunFolderError
        With one line: the folder, why, and what to do.
    """
    final = _absolute(Path(out))
    shown = Path(out)
    if final.exists() and final.is_symlink():
        raise RunFolderError(f"run folder {shown} is a symbolic link: give the folder it points to")
    _make_dirs(final.parent, "run folder")
    lock = FolderLock(lock_path(final), f"run folder {shown}").acquire()
    try:
        _check_existing(final, shown, overwrite)
        partial = final.with_name(final.name + ".partial")
        if partial.is_symlink() or (partial.exists() and not partial.is_dir()):
            kind = (
                f"a symbolic link (to {os.readlink(partial)})"
                if partial.is_symlink()
                else "not a folder (a file or a special file)"
            )
            raise RunFolderError(
                f"{partial} is {kind}, not the temporary folder of a run: it is not followed or "
                "removed, even with --overwrite; remove it yourself, or choose another --out",
                taken=True,
            )
        if partial.exists():
            if not overwrite:
                m = read_run_manifest(partial) or {}
                cp = m.get("checkpoint") or {}
                when = f", last checkpoint at t = {cp['t']:.6g} s" if "t" in cp else ", no checkpoint"
                resumable = (m.get("resume") or {}).get("resumable") and "t" in cp
                what = (
                    f"continue it with gearcosim run --resume {shown}, or give --overwrite to discard it"
                    if resumable
                    else "look at it, then delete it, or give --overwrite to discard it"
                )
                raise RunFolderError(
                    f"{partial} holds a run that was killed before it ended (status "
                    f"{m.get('status', 'unknown')}{when}); {what}",
                    taken=True,
                )
            shutil.rmtree(partial)
        try:
            partial.mkdir()
        except OSError as exc:
            raise RunFolderError(describe_os_error(exc, f"cannot create {partial}")) from None
        return RunTarget(final, lock)
    except BaseException:
        lock.release()
        raise


def _check_existing(final: Path, shown: Path, overwrite: bool) -> None:
    if not final.exists():
        return
    if not final.is_dir():
        raise RunFolderError(f"run folder {shown} is a file, not a folder: choose another --out", taken=True)
    try:
        entries = list(final.iterdir())
    except OSError as exc:
        raise RunFolderError(describe_os_error(exc, f"cannot read the run folder {shown}")) from None
    if not entries:
        return
    m = read_run_manifest(final)
    if m is None:
        raise RunFolderError(
            f"run folder {shown} is not empty and holds no run (no gearcosim manifest.json): it is not "
            "replaced, even with --overwrite; choose a new or empty folder",
            taken=True,
        )
    if not overwrite:
        more = f"continue it with gearcosim run --resume {shown}, " if interrupted_resumable(m, final) else ""
        raise RunFolderError(
            f"run folder {shown} holds an earlier run (status {m.get('status')}, started "
            f"{m.get('started')}); {more}give --overwrite to replace it (it is kept until the new run "
            "ends), or choose another --out",
            taken=True,
        )
