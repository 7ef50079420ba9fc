"""Running and importing SSP files: ``.ssp`` (a zip) or ``.ssd`` (its FMUs beside it) -> a Scenario.

An ``.ssp`` file is unpacked once into the per-user cache, ``<cache>/ssp/<sha256 of the file>``
(``<cache>`` as for the built-in FMUs: ``$GEARCOSIM_CACHE``, ``$XDG_CACHE_HOME/gearcosim`` or
``~/.cache/gearcosim``), so that a run, and its ``--resume``, find the FMUs there. Unpacking refuses
an archive over :data:`gearcosim.files.MAX_UNPACKED_BYTES` and entries with an absolute path, a
``..`` part, a backslash or a symbolic link before anything is written, into a temporary folder moved
into place whole. Its ``SystemStructure.ssd`` is the system (the standard's name); sources and
``.ssv`` files must lie inside the archive. An ``.ssd`` file is read where it lies; its sources are
relative to its folder.

The system becomes scenario data (:mod:`gearcosim.ssp.translate`), overrides apply as to a TOML file
(``--set time.stop=...``, ``master.*``, ``UNIT.PARAMETER``), and the scenario validator checks it.
The scenario's ``text`` is the data as TOML (the FMUs by absolute path), which the run's manifest
keeps and ``--resume`` reads.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import tempfile
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import unquote, urlparse

from gearcosim.builtin.build import cache_root
from gearcosim.files import file_problem, unpacked_size_problem
from gearcosim.scenario import Scenario, ScenarioError, TableCheck, apply_overrides
from gearcosim.scenario.validator import Validator
from gearcosim.ssp.safe_xml import Refusals, parse_xml
from gearcosim.ssp.ssd import SspSystem, read_system
from gearcosim.ssp.translate import scenario_data, toml_text

__all__ = ["SSP_SUFFIXES", "import_ssp", "load_ssp", "read_ssp"]

SSP_SUFFIXES = (".ssp", ".ssd")
SSD_NAME = "SystemStructure.ssd"


def _refuse(path: Path, element: str, reason: str) -> None:
    raise ScenarioError(path, [(element, reason)])


def _entry_problem(info: zipfile.ZipInfo) -> str | None:
    name = info.filename
    parts = PurePosixPath(name).parts
    if "\\" in name or name.startswith("/") or ":" in name or ".." in parts:
        return f"entry {name!r} has an absolute path, a drive, a backslash or a '..' part"
    if stat.S_ISLNK(info.external_attr >> 16):
        return f"entry {name!r} is a symbolic link"
    return None


def unpack_ssp(path: Path) -> Path:
    """The folder the ``.ssp`` file ``path`` is unpacked in (unpacked now if it is not yet).

    Raises
    ------
    ScenarioError
        Not a zip archive, too large, or an unsafe entry (nothing is written then).
    """
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile) as exc:
        _refuse(path, "", f"not an SSP file (a zip archive): {type(exc).__name__}: {exc}")
    if problem := unpacked_size_problem(path):
        _refuse(path, "", problem.replace("an FMU", "an SSP file"))
    for info in infos:
        if problem := _entry_problem(info):
            _refuse(path, "", f"{problem}: refused (a damaged or hostile archive?)")
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    final = cache_root() / "ssp" / digest.hexdigest()[:32]
    if (final / ".complete").is_file():
        return final
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".unpacking-", dir=final.parent))
    try:
        with zipfile.ZipFile(path) as z:
            for info in infos:
                z.extract(info, tmp)
        (tmp / ".complete").write_text(str(path) + "\n")
        if (final / ".complete").is_file():
            return final  # another process unpacked it meanwhile (a folder appears whole, renamed)
        if final.exists():
            shutil.rmtree(final, ignore_errors=True)  # not ours and not whole: left by hand
        try:
            os.replace(tmp, final)
        except OSError:
            if not (final / ".complete").is_file():  # another process won the race: use its copy
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def _source_path(root: Path, source: str, inside: bool) -> Path | str:
    """A component or binding source on disk, or the reason it is refused."""
    url = urlparse(source)
    if url.scheme and url.scheme != "file" and len(url.scheme) > 1:
        return (
            f"source {source!r}: only relative paths (and file: URIs in an .ssd) are read, not {url.scheme}:"
        )
    rel = unquote(url.path if url.scheme else source)
    if inside and (url.scheme or rel.startswith("/") or ".." in PurePosixPath(rel).parts):
        return f"source {source!r} points outside the .ssp file"
    p = Path(rel) if Path(rel).is_absolute() else root / rel
    return p


def read_ssp(path: str | os.PathLike) -> tuple[SspSystem, dict[str, Path], Path, Refusals]:
    """The flat system of an ``.ssp`` or ``.ssd`` file, its components' FMU files, the package
    folder, and the problems found so far."""
    path = Path(path)
    if problem := file_problem(path, "an .ssp or .ssd file"):
        _refuse(path, "", problem)
    inside = path.suffix == ".ssp"
    if inside:
        root = unpack_ssp(path)
        ssd = root / SSD_NAME
        if not ssd.is_file():
            found = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.ssd"))
            _refuse(
                path,
                "",
                f"no {SSD_NAME} at the top of the archive (.ssd files in it: {', '.join(found) or 'none'})",
            )
    else:
        root, ssd = path.parent, path
    where = f"{path}!{SSD_NAME}" if inside else str(path)
    bad = Refusals()

    def read_file(rel: str) -> Any:
        p = _source_path(root, rel, inside)
        if isinstance(p, str):
            raise ValueError(p)
        if problem := file_problem(p, "an .ssv file"):
            raise ValueError(problem)
        return parse_xml(p.read_bytes(), str(p))

    try:
        system = read_system(parse_xml(ssd.read_bytes(), where), where, read_file, bad)
    except ValueError as exc:
        _refuse(path, "", str(exc))
    fmus = {}
    for name, comp in system.components.items():
        p = _source_path(root, comp.source, inside)
        if isinstance(p, str):
            bad.add(comp.element, p)
        elif problem := file_problem(p, "an .fmu file"):
            bad.add(comp.element, f"source {comp.source!r}: {problem}")
        else:
            fmus[name] = p.resolve()
    return system, fmus, root, bad


def _scenario(
    path: Path,
    data: dict[str, Any],
    overrides: Sequence[str],
    backend: str | None,
    check_units: bool,
    table_checks: Mapping[str, TableCheck] | None,
) -> Scenario:
    text = toml_text(data, f"scenario of {path} (gearcosim SSP import)")
    try:
        data = apply_overrides(data, overrides)
    except ValueError as exc:
        raise ScenarioError(path, [("--set", str(exc))]) from exc
    if backend is not None:
        data.setdefault("scenario", {})["backend"] = backend
    time = data.get("time", {})
    why = {
        "stop": ("n_mesh_periods", "gives no stopTime"),
        "step": (
            "steps_per_mesh_period",
            "gives no communication step (SSP 1.0 has none: the file may carry it as an "
            "osp:FixedStepAlgorithm baseStepSize annotation)",
        ),
    }
    time = time if isinstance(time, dict) else {}
    missing = [(k, msg) for k, (other, msg) in why.items() if k not in time and other not in time]
    if missing:
        raise ScenarioError(
            path,
            [("ssd:DefaultExperiment", f"{msg}: give it with --set time.{k}=SECONDS") for k, msg in missing],
        )
    return Validator(path, text, data, list(overrides), check_units, table_checks).run()


def load_ssp(
    path: str | os.PathLike,
    overrides: Sequence[str] = (),
    backend: str | None = None,
    check_units: bool = True,
    table_checks: Mapping[str, TableCheck] | None = None,
) -> Scenario:
    """Read, override and validate an SSP file (``.ssp``, or ``.ssd`` with its files beside it) as a
    scenario (parameters as :func:`gearcosim.scenario.load_scenario`'s).

    Raises
    ------
    ScenarioError
        With every problem found: the file, the SSP element (component, connector, connection,
        parameter) or the scenario key, and the reason.
    """
    path = Path(path)
    system, fmus, _, bad = read_ssp(path)
    data = scenario_data(system, fmus, bad)
    if bad.issues:
        raise ScenarioError(path, bad.issues)
    return _scenario(path, data, overrides, backend, check_units, table_checks)


def import_ssp(path: str | os.PathLike, out: str | os.PathLike, overwrite: bool = False) -> Path:
    """Write an SSP file as an editable scenario: ``OUT/<name>.toml`` and its FMUs in ``OUT/fmus/``.

    The system is validated first (as :func:`load_ssp`); nothing is written when it is refused.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` or ``.ssd`` file.
    out : path-like
        The folder to write (created; an existing non-empty folder only with ``overwrite``).
    overwrite : bool
        Replace the scenario file and FMUs of an earlier import there.

    Returns
    -------
    Path
        The scenario file.
    """
    path, out = Path(path), Path(out)
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not overwrite)):
        _refuse(path, "--out", f"{out} exists and is {'not a folder' if not out.is_dir() else 'not empty'}; "
                "give a new folder (or --overwrite)")  # fmt: skip
    system, fmus, _, bad = read_ssp(path)
    data = scenario_data(system, fmus, bad)
    if bad.issues:
        raise ScenarioError(path, bad.issues)
    _scenario(path, data, (), None, True, None)  # refused here: nothing written
    names: dict[Path, str] = {}
    for fmu in fmus.values():
        if fmu not in names:
            stem, k = fmu.stem, 1
            while f"fmus/{stem}.fmu" in names.values():
                stem, k = f"{fmu.stem}_{k}", k + 1
            names[fmu] = f"fmus/{stem}.fmu"
    (out / "fmus").mkdir(parents=True, exist_ok=True)
    for fmu, rel in names.items():
        shutil.copyfile(fmu, out / rel)
    for name, unit in data["units"].items():
        unit["fmu"] = names[fmus[name]]
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in str(data["scenario"]["name"])) or "ssp"
    target = out / f"{safe.lstrip('.') or 'ssp'}.toml"
    header = (
        f"Imported from {path.name} by gearcosim import-ssp: the FMUs are in fmus/ beside this file.\n"
        "Edit it as any scenario (docs/scenarios.md); gearcosim validate checks it."
    )
    target.write_text(toml_text(data, header))
    return target
