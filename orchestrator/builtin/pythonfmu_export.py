"""The FMI binary of the two Python FMUs: PythonFMU's C++ export wrapper, built from vendored sources.

pythonfmu 0.7 puts its prebuilt ``libpythonfmu-export`` into every FMU it builds. That binary uses its
pointer arguments unchecked (``fmi2GetFMUstate(c, NULL)``, ``fmi2FreeFMUstate(c, NULL)``,
``fmi2SerializedFMUstateSize(c, s, NULL)``, ``fmi2DeSerializeFMUstate(c, b, n, NULL)`` and a NULL
component are segmentation faults), answers an undersized ``fmi2SerializeFMUstate`` buffer with fmi2OK
and a cut state, and turns any Python exception into fmi2Fatal after freeing the Python objects the
instance still uses. Our FMUs carry instead the same wrapper compiled from its sources (PythonFMU
0.7.0, MIT, vendored in ``fmus/pythonfmu_export/`` with its licence) with a small patch of ours: every
pointer argument FMI 2.0 requires is checked (NULL -> fmi2Error and a message through the host's
logger), the serialisation buffer's size is checked (too small -> fmi2Error, nothing written), FMU states
are used only when this library handed them out and has not freed them, and a Python exception (how
the slaves refuse a call: ``gcs_fmi_slave.FmiRefusal``) is fmi2Error with the instance kept and the
exception logged as ``logStatusError``. ``fmus/pythonfmu_export/README.md`` lists the changes.

:func:`export_library` compiles it (``c++ -std=c++17 -shared``, Linux x86_64) against this Python's
headers with the stable ABI of Python 3.11 (``Py_LIMITED_API``: one binary serves every Python >= 3.11,
as pythonfmu's does), without linking libpython (the host's interpreter provides it, as for pythonfmu's
binary: a Python host's own, a C host's preloaded one). The library is cached per user,
``<cache>/pythonfmu-export/<key>/libpythonfmu-export.so``, ``<key>`` a digest of the sources, the
compiler command and version and the Python headers, so a build costs one compilation (about 10 s) per
machine and source change. :func:`wrapper_binaries` gives the archive entries that replace pythonfmu's
in an FMU.

``GEARCOSIM_PYTHONFMU_WRAPPER=pythonfmu`` keeps pythonfmu's prebuilt binary (for a machine without a
C++ compiler; the FMUs then crash on the NULL arguments above, and a refused call is fmi2Fatal),
``checked`` (the default) builds ours.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
import subprocess
import sys
import sysconfig
from functools import lru_cache
from pathlib import Path

from gearcosim.builtin.catalog import SOURCES_ROOT, BuiltinError

__all__ = [
    "EXPORT_SOURCES",
    "WRAPPER_ENV",
    "ExportBuildError",
    "cxx_compiler",
    "export_library",
    "export_source_files",
    "sources_digest",
    "wrapper_binaries",
    "wrapper_choice",
]

#: The vendored PythonFMU export sources (in an installed package: package data at the same path).
EXPORT_SOURCES = SOURCES_ROOT / "pythonfmu_export"

#: Environment variable choosing the FMUs' binary: ``checked`` (default, ours) or ``pythonfmu`` (its own).
WRAPPER_ENV = "GEARCOSIM_PYTHONFMU_WRAPPER"

#: The library's file name (the FMU build renames it to ``<modelIdentifier>.so``).
LIBRARY_NAME = "libpythonfmu-export.so"

#: The translation units (relative to ``src/``).
_UNITS = ("pythonfmu/fmi2.cpp", "pythonfmu/PySlaveInstance.cpp")

#: Python's stable ABI of 3.11, the oldest Python the FMUs run in (docs/fmu_hosts.md).
_LIMITED_API = "0x030B0000"

_FLAGS = (
    "-std=c++17",
    "-O2",
    "-shared",
    "-fPIC",
    "-fvisibility=hidden",
    "-fvisibility-inlines-hidden",
    f"-DPy_LIMITED_API={_LIMITED_API}",
)

#: Shared libraries the binary may need: the C++ and C runtimes (not libpython: the host provides it).
_ALLOWED_LIBRARIES = ("libstdc++.so", "libgcc_s.so", "libc.so", "libm.so")

_HINT = f"or set {WRAPPER_ENV}=pythonfmu to ship pythonfmu's own binary (it crashes on NULL arguments)"


class ExportBuildError(BuiltinError):
    """The checked wrapper cannot be compiled: no C++ compiler, no Python headers, a compiler error."""


def wrapper_choice() -> str:
    """``"checked"`` (our binary, the default) or ``"pythonfmu"`` (its prebuilt one), from the environment.

    Raises
    ------
    ExportBuildError
        The variable has another value.
    """
    value = os.environ.get(WRAPPER_ENV, "").strip().lower() or "checked"
    if value not in ("checked", "pythonfmu"):
        raise ExportBuildError(
            f"{WRAPPER_ENV}={value!r}: allowed are 'checked' (the default) and 'pythonfmu'"
        )
    return value


def export_source_files(root: Path = EXPORT_SOURCES) -> list[Path]:
    """The vendored files that go into the binary (sources, headers, licence), sorted."""
    return [*sorted(p for p in (root / "src").rglob("*") if p.is_file()), root / "LICENSE"]


def sources_digest(root: Path = EXPORT_SOURCES) -> str:
    """Digest (16 hex digits) of the vendored sources by their paths under ``root``, and the wrapper
    choice: part of each Python FMU's cache key (:func:`gearcosim.builtin.build.source_hash`)."""
    digest = hashlib.sha256(f"wrapper {wrapper_choice()}\0".encode())
    for path in export_source_files(root):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def cxx_compiler() -> str:
    """The C++ compiler: ``$CXX``, else ``c++`` or ``g++`` on the PATH.

    Raises
    ------
    ExportBuildError
        None is found.
    """
    cxx = os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++")
    if not cxx:
        raise ExportBuildError(
            "cannot build the FMUs' checked FMI wrapper: no C++ compiler found (c++ or g++): install g++ "
            f"(Debian/Ubuntu: apt-get install g++) or set CXX, {_HINT}"
        )
    return cxx


def _python_include() -> Path:
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").is_file():
        raise ExportBuildError(
            f"cannot build the FMUs' checked FMI wrapper: Python.h is not in {include}: install this "
            f"Python's development headers (Debian/Ubuntu: apt-get install python3-dev), {_HINT}"
        )
    return include


@lru_cache(maxsize=8)
def _compiler_identity(cxx: str) -> str:
    """``cxx --version``'s first line (part of the library's cache key), or "" when it does not run."""
    try:
        r = subprocess.run([cxx, "--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return ""
    return (r.stdout.splitlines() or [""])[0]


def _command(cxx: str, src: Path, include: Path, output: Path) -> list[str]:
    return [cxx, *_FLAGS, f"-I{src}", f"-I{include}", *(str(src / u) for u in _UNITS), "-o", str(output)]


def _check_platform() -> None:
    if not sys.platform.startswith("linux") or struct.calcsize("P") != 8:
        raise ExportBuildError(
            f"the checked FMI wrapper is built on 64-bit Linux only (this is {sys.platform}); {_HINT}"
        )


def export_library(cache: Path, root: Path = EXPORT_SOURCES) -> Path:
    """The checked wrapper library, compiled into ``cache`` unless it is there already.

    Parameters
    ----------
    cache : Path
        gearcosim's per-user cache root; the library goes to ``cache/pythonfmu-export/<key>/``.
    root : Path
        The vendored sources (``fmus/pythonfmu_export``).

    Returns
    -------
    Path
        The library (``libpythonfmu-export.so``).

    Raises
    ------
    ExportBuildError
        Not 64-bit Linux, sources missing, no C++ compiler or Python headers, the compiler failed (its
        messages are in the error), the folder cannot be written, or the binary links libraries it
        should not.
    """
    from gearcosim.builtin.c_fmu import elf_needed

    _check_platform()
    missing = [str(p) for p in (root / "LICENSE", *(root / "src" / u for u in _UNITS)) if not p.is_file()]
    if missing:
        raise ExportBuildError(
            f"cannot build the FMUs' checked FMI wrapper: missing {', '.join(missing)} (reinstall gearcosim, "
            "or run from a source checkout)"
        )
    cxx = cxx_compiler()
    include = _python_include()
    key = hashlib.sha256()
    key.update(sources_digest(root).encode())
    key.update("\0".join(_command(cxx, Path("src"), include, Path("out"))).encode())
    key.update(_compiler_identity(cxx).encode())
    folder = cache / "pythonfmu-export" / key.hexdigest()[:16]
    library = folder / LIBRARY_NAME
    if library.is_file():
        return library
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportBuildError(
            f"cannot build the FMUs' checked FMI wrapper: cannot create {folder}: {exc}; set "
            "GEARCOSIM_CACHE to a writable folder"
        ) from exc
    tmp = folder / f".{LIBRARY_NAME}.{os.getpid()}.tmp"
    cmd = _command(cxx, root / "src", include, tmp)
    try:
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
        except OSError as exc:
            raise ExportBuildError(
                f"C++ compiler {cxx!r} cannot be run ({exc}): install g++ or set CXX, {_HINT}"
            ) from exc
        if r.returncode != 0:
            raise ExportBuildError(
                f"compiling the FMUs' checked FMI wrapper failed ({' '.join(cmd)}):\n{r.stderr.strip()}"
            )
        bad = [lib for lib in elf_needed(tmp) if not lib.startswith(_ALLOWED_LIBRARIES)]
        if bad:
            raise ExportBuildError(
                f"the FMUs' checked FMI wrapper needs {bad}; allowed: {list(_ALLOWED_LIBRARIES)} (it must "
                "not link libpython: the host's interpreter provides it)"
            )
        os.replace(tmp, library)
    finally:
        if tmp.exists():
            tmp.unlink()
    return library


def wrapper_binaries(model_identifier: str, cache: Path) -> dict[str, bytes]:
    """Archive entries that replace pythonfmu's binary in an FMU: ``{"binaries/linux64/<id>.so": bytes}``.

    Empty when :func:`wrapper_choice` is ``"pythonfmu"`` (pythonfmu's binaries stay). Other platforms'
    binaries pythonfmu ships (``win64``) are left as they are: they are not built here.

    Raises
    ------
    ExportBuildError
        See :func:`export_library`.
    """
    if wrapper_choice() == "pythonfmu":
        return {}
    return {f"binaries/linux64/{model_identifier}.so": export_library(cache).read_bytes()}
