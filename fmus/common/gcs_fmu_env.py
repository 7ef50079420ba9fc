"""The host side of the gearcosim FMUs: what the host's Python must have, a compile cache that outlives
an extraction folder, and a guard against an abort at process exit in pythonfmu 0.7's binary.

Standard library only at import time: this module must load in a host whose Python lacks numpy or
numba, so that it can say so. Each slave module imports it first and calls :func:`prepare_host`
before it imports its physics package (docs/fmus.md, "Using the FMUs in your simulator":
docs/fmu_hosts.md). Bundled into both FMUs next to the slave modules, like ``gcs_fmi_slave``; a
unique name for the same reason (every Python FMU in a process shares ``sys.modules``).

Four things, each found by a test (in ``tests/fmu``, the last in ``tests/packaging``):

- **The host's Python** (:func:`check_host_python`). Inside an FMU the slave's folder holds
  ``requirements.txt`` (written by ``gearcosim.builtin`` from ``pyproject.toml``'s ranges). A missing or
  out-of-range package raises ``ImportError`` naming it, the version found, the range needed and the
  command that installs the file into exactly this Python. pythonfmu turns the exception into a failed
  ``fmi2Instantiate`` (NULL) and logs the message (with logging on).
- **The compile cache** (:func:`enable_compile_cache`). numba's default cache lives next to the
  sources, i.e. in the extraction folder, so every fresh extraction recompiled the kernels (20-28 s).
  A cache locator keyed by the *content* of the bundled package puts the compiled kernels in one
  folder per machine and user: ``$GEARCOSIM_NUMBA_CACHE``, else ``$GEARCOSIM_CACHE/numba``, else
  ``$XDG_CACHE_HOME/gearcosim/numba``, else ``~/.cache/gearcosim/numba`` (``GEARCOSIM_NUMBA_CACHE=off``
  keeps numba's default). The folder name carries a hash of every source file of the package, so an
  FMU of other code never reads these kernels (numba itself also checks each file's content hash,
  the bytecode and the CPU). The locator also keeps working after the extraction folder is deleted (a
  host that loads the FMU again from a new folder still compiles and saves).
- **Stale kernels beside the sources** (:func:`drop_stale_kernels`). Outside an FMU (a checkout, an
  installed package) numba caches the kernels in ``__pycache__`` beside the sources and checks each
  one against its own file only: a kernel that calls a function of another file compiles that
  function into itself, and kept the old one after that file changed (after an edit of
  ``ersfd/ring.py``, ``ersfd/geometry.py``'s cached film thickness still used the old ring). The hash
  of all the package's sources (the key of the FMUs' cache folders above) is stored beside the cache
  files; when it differs, every cached kernel of the package is removed before the package is
  imported, so the next call compiles from the current sources. ``gearcosim`` does this for ``ersfd``
  and ``gearpair`` when it is imported, and :func:`prepare_host` for a slave run from the sources.
- **The abort at exit** (:func:`guard_pythonfmu_teardown`). pythonfmu 0.7's binary keeps its
  interpreter guard in a static ``std::shared_ptr<PyState> pyState``. At process exit the C++ runtime
  destroys that object (freeing its 128-byte control block), and afterwards the library's
  ``__attribute__((destructor)) onLibraryUnload`` calls ``finalizePythonInterpreter()``, which assigns
  ``pyState = nullptr`` on the destroyed object and so decrements a reference count inside the freed
  block (valgrind: "Invalid read ... 8 bytes inside a block of size 128 free'd", allocated in
  ``pythonfmu::createInstance``). That write into freed memory corrupts glibc's free lists; the next
  large ``free`` (scipy's libgfortran closing its units in its own destructor) aborts with
  "corrupted double-linked list" (rc 134). Whether the write hits a live list pointer depends on the
  heap's history (hash seed, whether numba compiled in the run), hence 0-100 % of runs. The guard
  registers the library's own ``finalizePythonInterpreter`` with ``__cxa_atexit`` when the first
  instance of each loaded copy of the binary is created: exit handlers run last-in first-out, so it
  runs *before* the static destructor, while the object is alive; both later calls then see a null
  pointer and do nothing. In a C host, where pythonfmu owns the interpreter, that first call also
  finalizes Python, as the static destructor would have, a moment earlier. The guard holds one extra
  ``dlopen`` reference so the library (and the registered function) stay mapped until exit.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
from pathlib import Path

__all__ = [
    "check_host_python",
    "compile_cache_root",
    "drop_stale_kernels",
    "enable_compile_cache",
    "guard_pythonfmu_teardown",
    "install_command",
    "numba_locator_classes",
    "package_hash",
    "prepare_host",
    "read_requirements",
]

#: The requirements file inside an FMU's ``resources/`` (pip format; ``pythonfmu deploy`` reads it).
REQUIREMENTS_FILE = "requirements.txt"
#: Written by pythonfmu into ``resources/``: marks a slave module that runs from inside an FMU.
SLAVE_MARKER = "slavemodule.txt"
#: Beside numba's cache files in a package's ``__pycache__``: the hash of the sources they come from.
KERNEL_STAMP = "gcs_kernel_sources.txt"
#: Oldest Python the FMUs run on (``requires-python`` of the project).
MIN_PYTHON = (3, 11)

_CHECKED: set[str] = set()
_GUARDED: dict[str, object] = {}
_CACHE_ROOTS: dict[str, str] = {}  # package folder -> cache folder (with a trailing separator)


# ------------------------------------------------------------------------------------- host check
def read_requirements(path: str | os.PathLike) -> list[tuple[str, str]]:
    """``(name, specifier)`` pairs of a requirements file (``numpy>=1.26,<3``; comments skipped).

    Parameters
    ----------
    path : path-like
        A pip requirements file with plain ``name<spec>`` lines.
    """
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        m = re.match(r"^([A-Za-z0-9_.\-]+)\s*(.*)$", line)
        if m:
            out.append((m.group(1), m.group(2).replace(" ", "")))
    return out


def _release(version: str) -> tuple[int, ...]:
    """The numeric release of a version string: ``"2.4.6rc1" -> (2, 4, 6)``."""
    parts = []
    for piece in version.split("."):
        m = re.match(r"\d+", piece)
        if not m:
            break
        parts.append(int(m.group()))
    return tuple(parts)


def version_satisfies(version: str, specifier: str) -> bool:
    """Whether ``version`` meets a specifier of ``>=``, ``>``, ``<=``, ``<``, ``==``, ``!=`` clauses.

    Release numbers only (pre-release tags are ignored); shorter versions are padded with zeros.
    """
    have = _release(version)
    for clause in filter(None, specifier.split(",")):
        m = re.match(r"^(>=|<=|==|!=|>|<)(.+)$", clause)
        if not m:
            continue
        op, want = m.group(1), _release(m.group(2))
        n = max(len(have), len(want))
        a, b = have + (0,) * (n - len(have)), want + (0,) * (n - len(want))
        ok = {
            ">=": a >= b,
            "<=": a <= b,
            ">": a > b,
            "<": a < b,
            "==": a == b,
            "!=": a != b,
        }[op]
        if not ok:
            return False
    return True


def _python_command() -> str:
    """The command of the Python this code runs in (a C host embeds it: then its ``bin/pythonX.Y``)."""
    exe = sys.executable or ""
    if os.path.basename(exe).startswith("python"):
        return exe
    return os.path.join(sys.prefix, "bin", f"python{sys.version_info[0]}.{sys.version_info[1]}")


def install_command(requirements: str | os.PathLike) -> str:
    """The command that installs a requirements file into the Python this code runs in."""
    return f"{_python_command()} -m pip install -r {requirements}"


def check_host_python(requirements: str | os.PathLike, model: str) -> None:
    """Raise ``ImportError`` unless this Python meets the FMU's requirements file.

    Each package is imported (a package that is present but broken counts as missing) and its
    ``__version__`` is compared with the file's range.

    Parameters
    ----------
    requirements : path-like
        The FMU's ``resources/requirements.txt``.
    model : str
        The FMU's model identifier, for the message.

    Raises
    ------
    ImportError
        Naming every missing or unsuitable package (version found, range needed), this Python, and
        the command that installs the requirements.
    """
    import importlib

    problems = []
    if sys.version_info[:2] < MIN_PYTHON:
        need = ".".join(map(str, MIN_PYTHON))
        problems.append(f"Python {sys.version.split()[0]} (needs >= {need})")
    for name, spec in read_requirements(requirements):
        try:
            module = importlib.import_module(name)
        except Exception as exc:  # ImportError, or a broken installation raising anything
            problems.append(f"{name} missing ({type(exc).__name__}: {exc}; needs {name}{spec})")
            continue
        version = str(getattr(module, "__version__", ""))
        if spec and version and not version_satisfies(version, spec):
            problems.append(f"{name} {version} (needs {name}{spec})")
    if problems:
        message = (
            f"{model}.fmu cannot run in this Python ({_python_command()}, {sys.version.split()[0]}): "
            + "; ".join(problems)
            + f". Install what it needs with: {install_command(requirements)} "
            f"(or: pythonfmu deploy -f {model}.fmu)"
        )
        # pythonfmu forwards the exception's text to the host's logger only with logging on: say it
        # on stderr as well, once, so that "Failed to instantiate model" is never all a user sees
        print(message, file=sys.stderr, flush=True)
        raise ImportError(message)


# ---------------------------------------------------------------------------------- compile cache
def compile_cache_root() -> Path | None:
    """The folder of the persistent compile cache, or None when it is switched off.

    ``$GEARCOSIM_NUMBA_CACHE`` (``off``, ``0``, ``no`` or empty: off), else ``$GEARCOSIM_CACHE/numba``,
    else ``$XDG_CACHE_HOME/gearcosim/numba``, else ``~/.cache/gearcosim/numba`` (the surrogate cache's
    root, ``ersfd.surrogate``).
    """
    value = os.environ.get("GEARCOSIM_NUMBA_CACHE")
    if value is not None:
        if value.strip().lower() in ("", "0", "off", "no", "none", "false"):
            return None
        return Path(value).expanduser()
    base = os.environ.get("GEARCOSIM_CACHE")
    if not base:  # the rule of gearcosim.builtin.build.cache_root (not importable inside an FMU)
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = os.path.join(xdg or os.path.join(os.path.expanduser("~"), ".cache"), "gearcosim")
    return Path(base) / "numba"


def package_hash(package: Path) -> str:
    """sha256 over the relative path and bytes of every ``.py`` file of a package (sorted)."""
    h = hashlib.sha256()
    for f in sorted(package.rglob("*.py")):
        if "__pycache__" in f.parts:
            continue
        h.update(f.relative_to(package).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


class PackageCacheLocator:
    """numba cache locator for the kernels of a bundled package: one folder per package content.

    Implements numba's locator protocol (``from_function``, ``ensure_cache_path``, ``get_cache_path``,
    ``get_source_stamp``, ``get_disambiguator``; numba 0.59-0.69). Claims only files under a folder
    given to :func:`enable_compile_cache`; every other function keeps numba's own locators. The source
    stamp is the file's content hash, computed once, so saving still works after the file is gone.
    """

    def __init__(self, py_func, py_file: str, cache_path: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = cache_path
        with open(py_file, "rb") as f:
            self._stamp = hashlib.sha256(f.read()).digest()

    def ensure_cache_path(self) -> None:
        os.makedirs(self._cache_path, exist_ok=True)
        probe = os.path.join(self._cache_path, f".write-probe-{os.getpid()}")
        with open(probe, "wb"):
            pass
        os.remove(probe)

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> bytes:
        return self._stamp

    def get_disambiguator(self) -> str:
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func, py_file: str) -> PackageCacheLocator | None:
        path = os.path.abspath(py_file)
        for package, cache in _CACHE_ROOTS.items():
            if path.startswith(package):
                rel = os.path.dirname(os.path.relpath(path, package))
                try:
                    self = cls(py_func, path, os.path.join(cache, rel))
                    self.ensure_cache_path()
                except OSError:
                    return None  # unreadable source or unwritable cache: numba's other locators
                return self
        return None


def enable_compile_cache(package: str | os.PathLike) -> Path | None:
    """Cache the numba kernels of ``package`` (a folder) in :func:`compile_cache_root`.

    Call before the package is imported (numba picks a function's locator when it is decorated).

    Returns
    -------
    Path or None
        The cache folder of this package's content, or None (cache off, or numba not importable).
    """
    root = compile_cache_root()
    if root is None:
        return None
    try:
        import numba
        import numba.core.caching  # what numba_locator_classes reads
    except Exception:
        return None  # check_host_python says what is missing
    package = Path(package).resolve()
    py = f"py{sys.version_info[0]}{sys.version_info[1]}"
    cache = root / f"numba-{numba.__version__}-{py}" / f"{package.name}-{package_hash(package)}"
    _CACHE_ROOTS[str(package) + os.sep] = str(cache)
    classes = numba_locator_classes()
    if PackageCacheLocator not in classes:
        classes.insert(0, PackageCacheLocator)
    return cache


def numba_locator_classes() -> list:
    """numba's cache locator classes, the live list numba tries in order for every ``cache=True``
    function: the FMUs' one reach into numba's private caching machinery (the adapter).

    numba has no public way to add a cache locator: 0.59-0.69 keep the list as the class attribute
    ``_locator_classes`` of ``numba.core.caching.CacheImpl`` (``_CacheImpl`` before 0.61). Its twin on
    gearcosim's side is ``gearcosim.native.kernel_cache.numba_locator_classes``; this module cannot
    import it, because it runs inside an FMU in any host's Python, where gearcosim is not installed.
    Call only after numba imported (:func:`enable_compile_cache` checks that).

    Returns
    -------
    list
        numba's own list: insert into it to register a locator (first wins).
    """
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    return impl._locator_classes


def _numba_cache_folders(package: Path) -> set[Path]:
    """Where numba's own locators cache the kernels of a package's files (numba 0.59-0.69): the
    ``__pycache__`` beside each file, and with ``NUMBA_CACHE_DIR`` the folder numba names after the
    file's folder there (``<name>_<sha1 of its path>``)."""
    folders = {f.parent for f in package.rglob("*.py") if "__pycache__" not in f.parts}
    out = {d / "__pycache__" for d in folders}
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        for d in folders:
            out.add(Path(user) / f"{d.name}_{hashlib.sha1(str(d).encode()).hexdigest()}")
    return out


def drop_stale_kernels(package: str | os.PathLike) -> bool:
    """Remove numba's cached kernels of ``package`` (a folder) when its sources changed since.

    numba checks a cached kernel against its own file only, so a kernel that compiled in a function of
    another file of the package kept the old code after that file changed (module docstring). The
    :func:`package_hash` of the sources is kept in ``__pycache__/gcs_kernel_sources.txt``; when it
    differs (or is missing), every ``.nbi``/``.nbc`` file of the package's cache folders is removed and
    the new hash stored. Call it before the package is imported. Standard library only, a few ms; a
    folder that cannot be read or written is left as it is.

    Returns
    -------
    bool
        True when cached kernels were removed.
    """
    package = Path(package).resolve()
    stamp = package / "__pycache__" / KERNEL_STAMP
    try:
        digest = package_hash(package)
        if stamp.is_file() and stamp.read_text(encoding="utf-8").strip() == digest:
            return False
        removed = False
        for folder in _numba_cache_folders(package):
            for f in (*folder.glob("*.nbi"), *folder.glob("*.nbc")):
                f.unlink(missing_ok=True)
                removed = True
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{KERNEL_STAMP}.{os.getpid()}")
        tmp.write_text(digest + "\n", encoding="utf-8")
        os.replace(tmp, stamp)
    except OSError:
        return False
    return removed


# ------------------------------------------------------------------------------ pythonfmu teardown
def guard_pythonfmu_teardown(resources: str | None, model_identifier: str) -> bool:
    """Make pythonfmu 0.7's binary drop its interpreter guard before its static destructor runs.

    See the module docstring for the use-after-free this avoids. Linux only; once per loaded copy of
    the binary (each extraction folder has its own).

    Parameters
    ----------
    resources : str or None
        The instance's resources folder (the binary is ``../binaries/linux64/<id>.so``).
    model_identifier : str
        The FMU's model identifier (the binary's file stem).

    Returns
    -------
    bool
        True when the guard is registered for this binary (now or before).
    """
    if not sys.platform.startswith("linux") or not resources:
        return False
    so = os.path.join(
        os.path.dirname(os.path.abspath(resources)), "binaries", "linux64", f"{model_identifier}.so"
    )
    if not os.path.isfile(so):
        return False
    so = os.path.realpath(so)
    if so in _GUARDED:
        return True
    import ctypes

    try:
        lib = ctypes.CDLL(so)  # the loaded copy (same file): one more reference, kept until exit
        finalize = ctypes.cast(lib.finalizePythonInterpreter, ctypes.c_void_p)
        register = ctypes.CDLL(None).__cxa_atexit
    except (OSError, AttributeError):
        return False  # not pythonfmu 0.7's binary: nothing to guard
    register.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    register.restype = ctypes.c_int
    if register(finalize, None, None) != 0:
        return False
    _GUARDED[so] = lib
    return True


# ------------------------------------------------------------------------------------ entry point
def prepare_host(slave_file: str, model: str, packages: tuple[str, ...]) -> None:
    """What a slave module does before importing its physics package (idempotent).

    Inside an FMU (a ``slavemodule.txt`` beside ``slave_file``): check the host's Python against the
    FMU's ``requirements.txt`` (:func:`check_host_python`) and enable the compile cache for each
    bundled package. From a source tree: numba's default cache next to the sources, its kernels of
    changed sources removed (:func:`drop_stale_kernels`).

    Parameters
    ----------
    slave_file : str
        The slave module's ``__file__``.
    model : str
        Model identifier, for messages.
    packages : tuple of str
        Names of the bundled packages beside the slave module (``("ersfd",)``).

    Raises
    ------
    ImportError
        The host's Python lacks a package the FMU needs (the message says how to install it).
    """
    here = Path(slave_file).resolve().parent
    key = f"{here}:{model}"
    if key in _CHECKED:
        return
    if not (here / SLAVE_MARKER).is_file():
        for name in packages:
            if (here / name).is_dir():
                drop_stale_kernels(here / name)
        _CHECKED.add(key)
        return
    requirements = here / REQUIREMENTS_FILE
    if requirements.is_file():
        check_host_python(requirements, model)
    for name in packages:
        if (here / name).is_dir():
            enable_compile_cache(here / name)
    _CHECKED.add(key)
