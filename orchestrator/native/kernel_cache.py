"""The disk cache of the native kernels, kept in step with every source their compiled code comes from.

The one place in ``gearcosim`` that talks to numba's cache machinery (numba's locator protocol,
0.59-0.69): :func:`watch_sources` before a kernel module's first ``@numba.njit(cache=True)``; the list
of locators numba consults is reached through :func:`numba_locator_classes` only.

numba checks only the file of the cached function itself (its content hash in 0.68), yet a cached
function carries the compiled code of every function it calls, from other files too (the native
kernels compile in ``gearpair``'s equations and ``ersfd``'s surrogate evaluator). After an edit of such
a file, numba's own check would keep serving the old code. :class:`SourceTreeStamp` wraps the locator
numba would choose for a watched file (so the cache stays where numba, or the FMUs' locator of
``fmus/common/gcs_fmu_env.py``, puts it) and adds a digest of the watched packages' sources to the
file's stamp: any change to them and the stored kernels are compiled again on next use.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

__all__ = ["SourceTreeStamp", "numba_locator_classes", "source_digest", "watch_sources"]

#: Watched kernel files (absolute paths) -> digest of the sources their compiled code depends on.
_WATCHED: dict[str, str] = {}


def source_digest(paths: Iterable[str | os.PathLike]) -> str:
    """sha256 (hex) over the path and bytes of every ``.py`` file under ``paths`` (files or folders).

    Parameters
    ----------
    paths : iterable of path
        Source files and package folders (``__pycache__`` folders are skipped).

    Returns
    -------
    str
        Hex digest: the same sources give the same digest in any checkout or install folder.
    """
    h = hashlib.sha256()
    for root in map(Path, paths):
        if root.is_file():
            found = [(root.name, root)]
        else:
            found = [
                (f.relative_to(root.parent).as_posix(), f)
                for f in sorted(root.rglob("*.py"))
                if "__pycache__" not in f.parts
            ]
        for name, f in found:
            h.update(name.encode())
            h.update(b"\0")
            h.update(f.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


def numba_locator_classes() -> list[Any]:
    """numba's cache locator classes, the live list numba tries in order for every ``cache=True``
    function: gearcosim's one reach into numba's private caching machinery (the adapter).

    numba has no public way to add a cache locator: 0.59-0.69 keep the list as the class attribute
    ``_locator_classes`` of ``numba.core.caching.CacheImpl`` (``_CacheImpl`` before 0.61). A change of
    numba there is mended here alone. Its twin is ``numba_locator_classes`` of
    ``fmus/common/gcs_fmu_env.py``, the FMUs' runtime: that module runs inside an FMU in any host's
    Python, where gearcosim is not installed, so it cannot import this one (standard library only at
    its import), and gearcosim's kernels do not depend on the FMUs' runtime module.

    Returns
    -------
    list
        numba's own list: insert into it to register a locator (first wins).
    """
    from numba.core import caching

    # numba before 0.61 names it _CacheImpl, which the installed numba's types no longer have
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # type: ignore[attr-defined]
    return impl._locator_classes


class SourceTreeStamp:
    """numba cache locator of a watched kernel file: numba's own locator, the stamp extended.

    Parameters
    ----------
    inner : locator
        The locator that numba (or another registered locator) chose for the file.
    digest : str
        :func:`source_digest` of the sources the file's compiled code depends on.
    """

    def __init__(self, inner: Any, digest: str) -> None:
        self._inner = inner
        self._digest = digest

    def ensure_cache_path(self) -> None:
        """Create the cache folder (numba's protocol)."""
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        """The folder numba's locator chose."""
        return self._inner.get_cache_path()

    def get_source_stamp(self) -> tuple[Any, str]:
        """The file's own stamp and the dependency digest: a change to either invalidates the index."""
        return (self._inner.get_source_stamp(), self._digest)

    def get_disambiguator(self) -> str:
        """numba's disambiguator (the function's first line)."""
        return self._inner.get_disambiguator()

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> SourceTreeStamp | None:
        """A locator for a function of a watched file, else None (numba's other locators decide)."""
        digest = _WATCHED.get(os.path.abspath(py_file))
        if digest is None:
            return None
        for other in numba_locator_classes():
            if other is cls:
                continue
            inner = other.from_function(py_func, py_file)
            if inner is not None:
                return cls(inner, digest)
        return None


def watch_sources(kernel_file: str, sources: Iterable[str | os.PathLike]) -> str:
    """Key the numba disk cache of ``kernel_file``'s functions by ``sources`` as well as by the file.

    Call in the kernel module before its first ``@numba.njit(cache=True)`` (numba picks a function's
    locator when it is decorated). Idempotent.

    Parameters
    ----------
    kernel_file : str
        The kernel module's ``__file__``.
    sources : iterable of path
        Files and package folders whose code the cached kernels compile in (the module's own file is
        always included).

    Returns
    -------
    str
        The digest the stored kernels are keyed by.
    """
    path = os.path.abspath(kernel_file)
    digest = source_digest([path, *sources])
    _WATCHED[path] = digest
    classes = numba_locator_classes()
    if SourceTreeStamp not in classes:
        classes.insert(0, SourceTreeStamp)
    return digest
