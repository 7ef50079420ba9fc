"""The built-in units: where each built-in FMU's sources are, and its slave class.

Two built-in units, each a pythonfmu slave over one physics package: ``ersfd_damper``
(``ErsfdDamper``, bundling ``ersfd`` and its shipped surrogates) and ``gear_8dof`` (``Gear8Dof``,
bundling ``gearpair``). :func:`load_slave_class` imports a slave class from its source file for the
in-process and native backends; :mod:`gearcosim.builtin.build` packages the same files as FMUs.
All Python FMUs loaded into one process share ``sys.modules`` (docs/design.md section 2), so the
bundled module names must never collide.

Where the sources are (:func:`locate_sources`), in this order:

- an installed ``gearcosim`` (wheel or ``pip install .``) carries the checkout's ``fmus/`` folder as
  package data in ``gearcosim/builtin/fmus/`` (the slave modules and ``common/gcs_fmi_slave.py``, same
  relative paths, so a slave still finds the plumbing in ``../common``); its physics packages are the
  installed ``ersfd`` and ``gearpair`` (with ``ersfd/data/*.npz``), found without importing them;
- a checkout (editable install, or ``orchestrator/`` on the path): ``fmus/`` beside ``orchestrator/``,
  each physics package inside the folder of the FMU that bundles it.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "BUILTIN_UNITS",
    "COMMON_MODULES",
    "FMU_SOURCES",
    "PYPROJECT",
    "REINSTALL_HINT",
    "REPO_ROOT",
    "SOURCES_ROOT",
    "BuiltinError",
    "FmuSource",
    "is_fmu_only",
    "load_slave_class",
    "locate_sources",
]

_HERE = Path(__file__).resolve().parent

#: Repository root when ``gearcosim`` runs from a checkout (``orchestrator/`` is the package); in an
#: installed package this is a folder of the environment and holds no sources.
REPO_ROOT = _HERE.parents[1]

#: The FMI plumbing module both slaves import, relative to the sources' root (bundled into both FMUs).
_PLUMBING = Path("common") / "gcs_fmi_slave.py"


class BuiltinError(RuntimeError):
    """A built-in unit cannot be built or loaded (sources missing, build failed, import failed)."""


#: What to do when sources are missing (said in the messages).
REINSTALL_HINT = "reinstall gearcosim, or run from a source checkout"


def locate_sources(package_dir: Path = _HERE, repo_root: Path = REPO_ROOT) -> Path:
    """The folder holding ``common/``, ``ersfd_damper/`` and ``gear_8dof/`` (the slaves' sources).

    Parameters
    ----------
    package_dir : Path
        The ``gearcosim.builtin`` folder; an installed package has the sources in its ``fmus/``.
    repo_root : Path
        The checkout root; a checkout has them in its ``fmus/``.

    Returns
    -------
    Path
        ``package_dir / "fmus"`` when it holds the plumbing module, else ``repo_root / "fmus"`` (which
        may not exist: :func:`gearcosim.builtin.build_fmu` then names the missing files).
    """
    installed = package_dir / "fmus"
    return installed if (installed / _PLUMBING).is_file() else repo_root / "fmus"


def _physics_package(unit_dir: Path, name: str) -> Path:
    """The physics package an FMU bundles: beside its slave (checkout), else the installed one."""
    beside = unit_dir / name
    if beside.is_dir():
        return beside
    try:
        spec = importlib.util.find_spec(name)  # a top-level name: found, not imported
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations))).resolve()
    return beside  # missing: named by build_fmu


#: Root of the slaves' sources, see :func:`locate_sources`.
SOURCES_ROOT = locate_sources()


@dataclass(frozen=True)
class FmuSource:
    """What goes into one FMU.

    Attributes
    ----------
    name : str
        Model identifier and FMU file stem (the slave class name).
    script : Path
        The slave module (its file stem is the unique module name inside the host's ``sys.modules``).
    packages : tuple of Path
        Package folders bundled next to the slave module in ``resources/``.
    modules : tuple of Path
        Single-file modules bundled next to the slave module in ``resources/`` (unique names too), such
        as the FMI plumbing both slaves import, ``fmus/common/gcs_fmi_slave.py``.
    requirements : tuple of str
        Python packages the FMU imports (numpy, numba, ...): ``resources/requirements.txt`` lists them
        with the ranges of ``pyproject.toml``, and the FMU checks the host's Python against it.
    """

    name: str
    script: Path
    packages: tuple[Path, ...]
    modules: tuple[Path, ...] = ()
    requirements: tuple[str, ...] = ()

    def source_files(self) -> list[Path]:
        """Every file whose change must trigger a rebuild (``__pycache__`` excluded)."""
        here = Path(__file__).resolve()
        files = [
            self.script,
            *self.modules,
            here,
            here.with_name("build.py"),
            here.with_name("model_description.py"),
        ]
        if self.requirements and PYPROJECT.is_file():  # the ranges (an installed package: its metadata)
            files.append(PYPROJECT)
        for pkg in self.packages:
            files.extend(p for p in pkg.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
        return files


#: The FMI plumbing both slaves import (its docstring says how a slave finds it), in both FMUs.
SLAVE_PLUMBING = SOURCES_ROOT / _PLUMBING
#: Every module of ``fmus/common`` both FMUs bundle: the plumbing, the host checks, the state format.
COMMON_MODULES = (
    SOURCES_ROOT / "common" / "gcs_fmu_env.py",
    SLAVE_PLUMBING,
    SOURCES_ROOT / "common" / "gcs_fmu_state.py",
)
#: Where the dependency ranges of the requirements files come from in a checkout (an installed package
#: has none: the ranges then come from its metadata).
PYPROJECT = REPO_ROOT / "pyproject.toml"

FMU_SOURCES: dict[str, FmuSource] = {
    "ErsfdDamper": FmuSource(
        name="ErsfdDamper",
        script=SOURCES_ROOT / "ersfd_damper" / "ersfd_damper_slave.py",
        packages=(_physics_package(SOURCES_ROOT / "ersfd_damper", "ersfd"),),
        modules=COMMON_MODULES,
        requirements=("numpy", "numba"),
    ),
    "Gear8Dof": FmuSource(
        name="Gear8Dof",
        script=SOURCES_ROOT / "gear_8dof" / "gear_8dof_slave.py",
        packages=(_physics_package(SOURCES_ROOT / "gear_8dof", "gearpair"),),
        modules=COMMON_MODULES,
        requirements=("numpy", "scipy", "numba"),
    ),
}

#: Built-in unit names -> (FMU model name in :data:`FMU_SOURCES`, memoryless by default).
BUILTIN_UNITS: dict[str, tuple[str, bool]] = {
    "gear_8dof": ("Gear8Dof", False),
    "ersfd_damper": ("ErsfdDamper", True),  # memoryless by design (docs/design.md section 3), tested
    # the C FMU over the same surrogates (docs/standalone_fmu.md): no slave class, runs through fmpy
    "ersfd_damper_standalone": ("ErsfdDamperStandalone", True),
}


def is_fmu_only(builtin: str) -> bool:
    """True for a built-in unit without a Python slave class (``ersfd_damper_standalone``): every
    backend but ``native`` runs its FMU through fmpy."""
    return BUILTIN_UNITS[builtin][0] not in FMU_SOURCES


def load_slave_class(builtin: str) -> type:
    """The pythonfmu slave class of a built-in unit, imported from its source file.

    The module is registered under its file stem (``gear_8dof_slave``), the name it has inside its
    FMU, so an FMU of the same model loaded later in this process shares it (same code).

    Parameters
    ----------
    builtin : str
        A key of :data:`BUILTIN_UNITS`.

    Raises
    ------
    BuiltinError
        The source file is missing, or importing it fails (the message names the file and the cause).
    """
    model = BUILTIN_UNITS[builtin][0]
    script = FMU_SOURCES[model].script
    module = sys.modules.get(script.stem)
    if module is None or not hasattr(module, model):
        if not script.is_file():
            raise BuiltinError(
                f"cannot load the built-in unit {builtin!r}: missing {script} ({REINSTALL_HINT})"
            )
        spec = importlib.util.spec_from_file_location(script.stem, script)
        assert spec is not None and spec.loader is not None  # a .py file: the source loader
        module = importlib.util.module_from_spec(spec)
        sys.modules[script.stem] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:
            sys.modules.pop(script.stem, None)
            raise BuiltinError(
                f"cannot load the built-in unit {builtin!r} from {script}: {type(exc).__name__}: {exc}"
            ) from exc
    cls = getattr(module, model)
    # where the built-in's own files are (its shipped surrogates): the module registered under the
    # stem may be an FMU's, loaded from an extraction folder that is deleted when that unit ends
    cls.builtin_source_dir = str(script.parent)
    return cls
