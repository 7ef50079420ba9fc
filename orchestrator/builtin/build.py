"""Build the two Python FMUs (``ErsfdDamper.fmu``, ``Gear8Dof.fmu``) with pythonfmu.

One implementation, used by ``python build_fmus.py``, ``gearcosim build-fmus``, the scenario validator
and runner (built-in units on the ``fmu`` backend) and the test fixtures.

Each FMU bundles, in its ``resources/`` folder, its slave module (unique name: ``ersfd_damper_slave``,
``gear_8dof_slave``), the modules both slaves share (``gcs_fmu_env.py``: host check, compile cache,
teardown guard; ``gcs_fmi_slave.py``: FMI plumbing and state machine; ``gcs_fmu_state.py``: the state
format), its physics package (unique name: ``ersfd``, ``gearpair``, with the ``ersfd`` shipped
surrogates ``data/*.npz``) and ``requirements.txt``. All Python FMUs loaded into one process share
``sys.modules`` (docs/design.md section 2), so those names must never collide. After pythonfmu built
the zip, :func:`gearcosim.builtin.model_description.finish_fmu` adds units, output dependencies and the
requirements file, and puts the checked FMI binary (:mod:`gearcosim.builtin.pythonfmu_export`: PythonFMU's
wrapper built from its vendored sources with our argument checks) in place of pythonfmu's.

Decisions (also in docs/fmus.md):

- Where: without an output folder, an FMU goes to the per-user cache,
  ``<cache>/fmus/<version>-<hash>/<Name>.fmu`` (:func:`fmu_cache_dir`), where ``<cache>`` is
  ``$GEARCOSIM_CACHE`` (the folder the surrogate cache uses too), else ``$XDG_CACHE_HOME/gearcosim``,
  else ``~/.cache/gearcosim``; ``<version>`` is gearcosim's and ``<hash>`` a digest of every bundled
  file, of the build modules, of the requirements file and of the pythonfmu version
  (:func:`source_hash`). A cached FMU is therefore reused across runs and processes as long as it
  exists, and any change to what goes into it gives a new folder (old folders are not removed: another
  checkout or process may still use them). Never the current folder: an installed package has no build
  folder of its own.
- A trained surrogate a scenario names for a damper unit (``surrogate = "s.npz"``,
  docs/surrogate.md): the standalone C FMUs pack it into a build cached in
  ``<cache>/fmus/<version>-standalone-s<digest>`` (``<version>-standalone`` without extra surrogates),
  ``<digest>`` being the files' content digest (:func:`surrogate_key`), so a build with a surrogate is
  never reused without it, nor one without it (or with another) for it, and ``build-fmus --surrogate
  s.npz`` fills the folder a scenario naming ``s.npz`` uses. ``ErsfdDamper.fmu`` reads the file
  through its parameter ``surrogate_file`` (one shared build); its self-contained build for an FMU
  that leaves the machine (an SSP export) bundles the file as ``resources/surrogates/<file name>``,
  cached in ``<cache>/fmus/<version>-<hash>-s<digest>`` (:func:`fmu_cache_dir`).
- With an output folder (``--out``), an FMU is rebuilt only when it is missing or a bundled source file
  (slave module, physics package, the build code, ``pyproject.toml``) is newer than it; ``force=True``
  rebuilds unconditionally.
- The FMU is written to a temporary name in the output folder and moved into place with an atomic
  rename, so a concurrent reader (another test session) never sees a half-written zip.
- pythonfmu's builder imports the slave module and puts its folder on ``sys.path``; both are undone
  after the build so the caller's import state is as before.
- A damaged FMU (cut short, a bad CRC, not a zip: :func:`gearcosim.files.fmu_archive_problem`, checked
  once per process and file) counts as missing: it is rebuilt, in the cache and in an output folder,
  with a warning on the ``gearcosim`` logger naming the file and the damage; ``build-fmus`` therefore
  repairs it. Were it reused, every run would fail with "not a readable FMU" and nothing would remove it.
- Every failure (missing sources, an output folder that cannot be written, pythonfmu failing) raises
  :class:`~gearcosim.builtin.catalog.BuiltinError` naming the FMU, the file or folder and the cause.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from collections.abc import Iterable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from gearcosim import __version__
from gearcosim.builtin.catalog import (
    BUILTIN_UNITS,
    FMU_SOURCES,
    PYPROJECT,
    REINSTALL_HINT,
    REPO_ROOT,
    BuiltinError,
    FmuSource,
)
from gearcosim.builtin.model_description import finish_fmu, requirements_text
from gearcosim.builtin.pythonfmu_export import export_source_files, sources_digest, wrapper_binaries
from gearcosim.builtin.standalone import STANDALONE_FMUS, build_standalone
from gearcosim.files import fmu_archive_problem
from gearcosim.status import LOGGER, step

__all__ = [
    "CACHE_ENV",
    "DEFAULT_OUT_DIR",
    "FMU_OPTIONS",
    "SURROGATE_FOLDER",
    "build_all",
    "build_fmu",
    "builtin_fmu_path",
    "file_digest",
    "fmu_cache_dir",
    "is_stale",
    "source_hash",
    "standalone_cache_dir",
    "surrogate_key",
]

#: The checkout's build folder, default of ``python build_fmus.py`` (build output, not committed).
DEFAULT_OUT_DIR = REPO_ROOT / "build" / "fmus"

#: Folder of ``resources/`` where an ``ErsfdDamper.fmu`` build carrying a trained surrogate has it.
SURROGATE_FOLDER = "surrogates"

#: Environment variable that relocates gearcosim's per-user cache (FMUs here, surrogates in ersfd).
CACHE_ENV = "GEARCOSIM_CACHE"

#: FMI capability flags written into the ``CoSimulation`` element of both FMUs. ``needsExecutionTool``:
#: the FMU runs in a Python interpreter with numpy/numba (the host's, or libpython in a C host), a tool
#: outside the FMU. ``canInterpolateInputs`` stays false: pythonfmu 0.7's binary answers
#: ``fmi2SetRealInputDerivatives`` with fmi2Error.
FMU_OPTIONS = {
    "canGetAndSetFMUstate": True,
    "canSerializeFMUstate": True,
    "canHandleVariableCommunicationStepSize": True,
    "canBeInstantiatedOnlyOncePerProcess": False,
    "needsExecutionTool": True,
    "canInterpolateInputs": False,
}


#: FMU files found whole in this process: (path, size, mtime_ns, inode), so a run checks each once.
_WHOLE: set[tuple[str, int, int, int]] = set()


def damage(fmu: Path) -> str | None:
    """Why an existing FMU file is damaged (:func:`gearcosim.files.fmu_archive_problem`), or None;
    a file found whole is not read again in this process while it is unchanged."""
    try:
        st = fmu.stat()
    except OSError as exc:
        return f"cannot be read: {exc.strerror or exc}"
    key = (str(fmu), st.st_size, st.st_mtime_ns, st.st_ino)
    if key in _WHOLE:
        return None
    problem = fmu_archive_problem(fmu)
    if problem is None:
        _WHOLE.add(key)
    return problem


def is_stale(fmu: Path, source: FmuSource) -> bool:
    """True when ``fmu`` is missing or older than any of ``source``'s files or the wrapper's sources."""
    if not fmu.is_file():
        return True
    built = fmu.stat().st_mtime
    wrapper = [*export_source_files(), Path(__file__).resolve().with_name("pythonfmu_export.py")]
    return any(f.stat().st_mtime > built for f in [*source.source_files(), *wrapper])


def source_hash(source: FmuSource) -> str:
    """Digest (16 hex digits) of everything that goes into one FMU.

    The bundled files by their names inside the FMU (so a checkout and an installed package of the same
    sources agree), the build modules of ``gearcosim.builtin``, the requirements file's text, the
    pythonfmu version and the FMI wrapper's sources and choice
    (:func:`gearcosim.builtin.pythonfmu_export.sources_digest`).
    """
    digest = hashlib.sha256()
    try:
        digest.update(f"pythonfmu {version('pythonfmu')}\0".encode())
    except PackageNotFoundError:
        digest.update(b"pythonfmu none\0")
    here = Path(__file__).resolve()
    named = [(p.name, p) for p in (source.script, *source.modules)]
    builders = (
        here.with_name("catalog.py"),
        here.with_name("model_description.py"),
        here.with_name("pythonfmu_export.py"),
        here,
    )
    named += [(f"gearcosim.builtin/{p.name}", p) for p in builders]
    for pkg in source.packages:
        named += [
            (f"{pkg.name}/{p.relative_to(pkg).as_posix()}", p)
            for p in pkg.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts
        ]
    for name, path in sorted(named):
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    digest.update(requirements_text(source.requirements, PYPROJECT).encode())
    digest.update(f"wrapper {sources_digest()}\0".encode())
    return digest.hexdigest()[:16]


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def surrogate_key(surrogates: Iterable[str | os.PathLike] = ()) -> str:
    """The cache-folder suffix of builds with extra surrogate files: ``""`` for none, else
    ``"-s"`` and 16 hex digits of a digest of the files' contents (order and names do not matter)."""
    digests = sorted({file_digest(p) for p in surrogates})
    if not digests:
        return ""
    return "-s" + hashlib.sha256("\0".join(digests).encode()).hexdigest()[:16]


def fmu_cache_dir(name: str, surrogate: str | os.PathLike | None = None) -> Path:
    """The per-user cache folder of one built-in FMU: ``<cache>/fmus/<version>-<source hash>``.

    ``<cache>`` is ``$GEARCOSIM_CACHE``, else ``$XDG_CACHE_HOME/gearcosim``, else
    ``~/.cache/gearcosim`` (empty variables count as unset).

    Parameters
    ----------
    name : str
        ``"ErsfdDamper"`` or ``"Gear8Dof"``.
    surrogate : path-like, optional
        A surrogate file bundled in the build: the folder gets :func:`surrogate_key`'s suffix.
    """
    key = surrogate_key([surrogate] if surrogate is not None else [])
    return cache_root() / "fmus" / f"{__version__}-{source_hash(_source(name))}{key}"


def standalone_cache_dir(surrogates: Iterable[str | os.PathLike] = ()) -> Path:
    """The per-user cache folder of the standalone C FMUs shipping ``surrogates`` besides the shipped
    ones: ``<cache>/fmus/<version>-standalone`` plus :func:`surrogate_key`'s suffix."""
    return cache_root() / "fmus" / f"{__version__}-standalone{surrogate_key(surrogates)}"


def cache_root() -> Path:
    """``$GEARCOSIM_CACHE``, else ``$XDG_CACHE_HOME/gearcosim``, else ``~/.cache/gearcosim``."""
    root = os.environ.get(CACHE_ENV)
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = os.path.join(xdg or os.path.join(os.path.expanduser("~"), ".cache"), "gearcosim")
    return Path(root).expanduser()


def _source(name: str) -> FmuSource:
    if name not in FMU_SOURCES:
        raise ValueError(f"unknown FMU {name!r}; available: {', '.join(FMU_SOURCES)}")
    return FMU_SOURCES[name]


def build_fmu(
    name: str,
    out_dir: str | os.PathLike | None = None,
    force: bool = False,
    surrogate: str | os.PathLike | None = None,
) -> Path:
    """Build one FMU (if needed) and return its path.

    Parameters
    ----------
    name : str
        ``"ErsfdDamper"`` or ``"Gear8Dof"``.
    out_dir : path-like, optional
        Output folder, created if needed; the FMU is rebuilt there when it is older than a source
        file. Default: the per-user cache (:func:`fmu_cache_dir`), where an existing FMU is up to
        date by construction.
    force : bool
        Rebuild even if the FMU is up to date.
    surrogate : path-like, optional
        A trained surrogate file (``.npz``) to bundle as ``resources/surrogates/<file name>``
        (``ErsfdDamper`` only; built into the cache, :func:`fmu_cache_dir` with the file's digest).

    Returns
    -------
    Path
        ``out_dir / f"{name}.fmu"``.

    Raises
    ------
    ValueError
        ``name`` is not a built-in FMU, or a surrogate is given for another FMU or with ``out_dir``.
    BuiltinError
        The sources are missing, the surrogate file cannot be read, the folder cannot be written, or
        pythonfmu fails.
    """
    source = _source(name)
    if surrogate is not None and (name != "ErsfdDamper" or out_dir is not None):
        raise ValueError(f"a surrogate file is bundled in ErsfdDamper.fmu in the cache only, not in {name}")
    if surrogate is not None and not Path(surrogate).is_file():
        raise BuiltinError(f"cannot build {name} with the surrogate {surrogate}: file not found")
    missing = [str(p) for p in (source.script, *source.packages, *source.modules) if not p.exists()]
    if missing:
        raise BuiltinError(f"cannot build {name}: missing {', '.join(missing)} ({REINSTALL_HINT})")
    cached = out_dir is None
    out = fmu_cache_dir(name, surrogate) if out_dir is None else Path(out_dir).expanduser()
    fmu = out / f"{name}.fmu"
    damaged = None
    if not force and (fmu.is_file() if cached else not is_stale(fmu, source)):
        damaged = damage(fmu)
        if damaged is None:
            return fmu
        LOGGER.warning(f"warning: {fmu} is damaged ({damaged}); rebuilding it")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        hint = f"; set {CACHE_ENV} to a writable folder" if cached else ""
        raise BuiltinError(f"cannot build {name}: cannot create the folder {out}: {exc}{hint}") from exc

    if force:
        why = "--force"
    elif damaged is not None:
        why = "the file was damaged"
    elif not fmu.is_file():
        why = "first use of these sources; cached for the next runs" if cached else "not built yet"
    else:
        why = "older than its sources"
    what = f" with the surrogate {Path(surrogate).name}" if surrogate is not None else ""
    with step(f"building {name}.fmu{what} into {out} ({why})", after=0):
        return _build(name, source, out, fmu, surrogate)


def _build(
    name: str, source: FmuSource, out: Path, fmu: Path, surrogate: str | os.PathLike | None = None
) -> Path:
    """Build one FMU into ``out`` (:func:`build_fmu`, which decided that it must be built), with
    ``surrogate`` copied to ``resources/surrogates/``."""
    binaries = wrapper_binaries(name, cache_root())  # compiled once per machine (cached); before pythonfmu

    from pythonfmu import FmuBuilder

    extra: list[Path] = []
    bundle = None
    if surrogate is not None:  # a folder is copied into resources/ by its name
        bundle = tempfile.TemporaryDirectory(prefix="gcs-surrogate-", dir=out)
        folder = Path(bundle.name) / SURROGATE_FOLDER
        folder.mkdir()
        try:
            shutil.copy2(surrogate, folder / Path(surrogate).name)
        except OSError as exc:
            bundle.cleanup()
            raise BuiltinError(f"cannot build {name} with the surrogate {surrogate}: {exc}") from exc
        extra.append(folder)
    tmp = out / f".{name}.{os.getpid()}.tmp.fmu"
    finished = out / f".{name}.{os.getpid()}.finished.fmu"
    saved_path = list(sys.path)
    modules = [p.stem for p in (source.script, *source.modules)]  # imported by the builder
    had_modules = {m for m in modules if m in sys.modules}
    try:
        built = FmuBuilder.build_FMU(
            source.script, dest=tmp, project_files=[*source.packages, *source.modules, *extra], **FMU_OPTIONS
        )
        slave_module = sys.modules[source.script.stem]
        finish_fmu(
            Path(built),
            finished,
            dependencies=getattr(slave_module, "OUTPUT_DEPENDENCIES", {}),
            requirements=requirements_text(source.requirements, PYPROJECT),
            binaries=binaries,
        )
        os.replace(finished, fmu)
    except Exception as exc:
        raise BuiltinError(f"cannot build {name} into {out}: {type(exc).__name__}: {exc}") from exc
    finally:
        sys.path[:] = saved_path
        for module in modules:
            if module not in had_modules:
                sys.modules.pop(module, None)
        for leftover in (tmp, finished):
            if leftover.exists():
                leftover.unlink()
        if bundle is not None:
            bundle.cleanup()
    return fmu


def build_all(
    out_dir: str | os.PathLike | None = None, force: bool = False, surrogates: tuple = (), rings: tuple = ()
) -> dict[str, Path]:
    """Build both Python FMUs and the standalone C damper FMUs (each only if needed, see :func:`build_fmu`).

    Parameters
    ----------
    out_dir : path-like, optional
        Output folder; default: the per-user cache (:func:`fmu_cache_dir`, one folder per FMU).
    force : bool
        Rebuild even if up to date.
    surrogates : tuple of path-like
        Surrogate files shipped in the standalone FMUs besides the shipped ones (docs/standalone_fmu.md);
        in the cache, those FMUs go to the folder keyed by the files' digest
        (:func:`standalone_cache_dir`), the one a scenario naming them uses.
    rings : tuple of gearcosim.builtin.standalone.RingSet
        Elastic rings packed into the standalone FMUs besides one per shipped surrogate geometry; in the
        cache, those FMUs go to a folder of their own (the name keyed by the rings as well), not the one
        runs use.

    Returns
    -------
    dict of str to Path
        ``{"ErsfdDamper": .../ErsfdDamper.fmu, "Gear8Dof": .../Gear8Dof.fmu}`` and the standalone FMUs
        ``ErsfdDamperStandalone`` (FMI 2.0), ``ErsfdDamperStandalone3`` (FMI 3.0).
    """
    fmus = {name: build_fmu(name, out_dir, force=force) for name in FMU_SOURCES}
    standalone_dir = Path(out_dir) if out_dir is not None else standalone_cache_dir(surrogates)
    if rings and out_dir is None:  # not the folder runs build into (they pack no extra rings)
        key = hashlib.sha256(repr([(r.params, r.grid, r.n_per) for r in rings]).encode()).hexdigest()[:12]
        standalone_dir = standalone_dir.with_name(f"{standalone_dir.name}-rings-{key}")
    return fmus | build_standalone(standalone_dir, force=force, surrogates=surrogates, rings=rings)


def builtin_fmu_path(builtin: str, surrogate: str | os.PathLike | None = None) -> Path:
    """Path of a built-in unit's FMU (``gear_8dof``, ``ersfd_damper``, ``ersfd_damper_standalone``), built
    first when missing or stale.

    ``surrogate``: the trained surrogate file the (damper) unit runs with. The standalone C FMU packs
    it: its build keyed by the file's digest (:func:`standalone_cache_dir`). ``ErsfdDamper.fmu`` reads
    it through its parameter ``surrogate_file``: the shared build (its self-contained build, for an
    FMU that leaves the machine such as an SSP export, is ``build_fmu("ErsfdDamper",
    surrogate=...)``).
    """
    name = BUILTIN_UNITS[builtin][0]
    if name in STANDALONE_FMUS:  # rebuilt when a C source or a surrogate is newer than it
        extra = [surrogate] if surrogate is not None else []
        return build_standalone(standalone_cache_dir(extra), names=[name], surrogates=extra)[name]
    return build_fmu(name)
