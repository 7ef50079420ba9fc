"""Resuming a single run killed before it ended (``gearcosim run --resume OUT``).

At every checkpoint a resumable run writes, with its data files and all or none with them
(:func:`gearcosim.files.write_atomic_group`), the file :data:`RESUME_FILE` (``resume_state.npz``):
the engine's state at the checkpoint's step, self-contained (the data recorded so far is in it too,
so it does not depend on which of the other files a kill left at which version):

- ``header``: a JSON text: :data:`FORMAT`, the backend, the steps done and the time reached (s), and
  the run's :func:`fingerprint`;
- the backend's arrays (:meth:`gearcosim.run.backends.Backend.get_run_state`): the native engine's
  recorded states (the last one is the state vector at the checkpoint), the steps done, its
  integration path; or the co-simulation master's state with every unit's serialized FMU state
  (:meth:`gearcosim.cosim.Master.get_run_state`); and the contact counters.

The file is a NumPy ``.npz`` (a zip with a CRC per array), read with ``allow_pickle=False``: a cut
or damaged file is refused by name, and nothing in it can run code.

A run is resumable when every unit can serialize its state (``canSerializeFMUstate``; always on the
native backend): :func:`resume_problem` says why not, and the manifest says so at the start
(``resume``). Resuming checks that the code, the packages, the units and the scenario are the ones
the run started with (:func:`fingerprint_differences`) and refuses otherwise, naming what differs.
The run is then continued by :func:`gearcosim.run.runner.resume_run`.
"""

from __future__ import annotations

import hashlib
import json
import sys
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gearcosim.run.outdir import RESUME_FILE, RunFolderError, interrupted_resumable
from gearcosim.scenario import Scenario

__all__ = [
    "FORMAT",
    "RESUME_FILE",
    "ResumeError",
    "claim_resume_folder",
    "fingerprint",
    "fingerprint_differences",
    "read_resume_state",
    "resume_problem",
    "resume_state_writer",
    "scenario_of_run",
]

#: Version of the resume file's layout.
FORMAT = 1


class ResumeError(RunFolderError):
    """A run that cannot be resumed; the message says which folder or file, why, and what to do."""


def resume_problem(scenario: Scenario) -> str | None:
    """Why a run of ``scenario`` could not be resumed from a checkpoint, or None when it can.

    The native engine's state is its state vector (always stored). On the co-simulation backends
    every unit's FMU state must be serializable (``canGetAndSetFMUstate`` and
    ``canSerializeFMUstate``); the built-in units run in this process serialize theirs.
    """
    if scenario.backend == "native":
        return None
    from gearcosim.builtin import is_fmu_only

    bad = []
    for name, spec in scenario.units.items():
        if spec.builtin is not None and scenario.backend == "inprocess" and not is_fmu_only(spec.builtin):
            continue
        iface = spec.interface
        if iface is None or not (iface.can_get_and_set_state and iface.can_serialize_state):
            bad.append(f"{name} ({spec.fmu})")
    if not bad:
        return None
    return (
        f"unit(s) {', '.join(bad)} cannot serialize their FMU state (canSerializeFMUstate is false): "
        "a killed run cannot be resumed, only run again"
    )


# ---------------------------------------------------------------------------------------------------
# what the run's results depend on
# ---------------------------------------------------------------------------------------------------
def _digest(chunks: list[tuple[str, bytes]]) -> str:
    h = hashlib.sha256()
    for name, data in sorted(chunks):
        h.update(name.encode() + b"\0" + data + b"\0")
    return h.hexdigest()[:16]


def code_digest() -> str:
    """Digest (16 hex digits) of gearcosim's Python sources (every ``.py`` file of the package)."""
    import gearcosim

    root = Path(gearcosim.__file__).resolve().parent
    files = [p for p in root.rglob("*.py") if "__pycache__" not in p.parts]
    return _digest([(p.relative_to(root).as_posix(), p.read_bytes()) for p in files])


def _unit_code(scenario: Scenario, name: str) -> str:
    """What decides a unit's code: a built-in slave's source digest (the FMU cache's
    :func:`gearcosim.builtin.source_hash`, the same for its FMU and its in-process class), else the
    digest of the FMU file."""
    from gearcosim.builtin import BUILTIN_UNITS, FMU_SOURCES, builtin_fmu_path, source_hash

    spec = scenario.units[name]
    if spec.builtin is not None:
        model = BUILTIN_UNITS[spec.builtin][0]
        if model in FMU_SOURCES:
            return f"built-in {spec.builtin}, sources {source_hash(FMU_SOURCES[model])}"
    if scenario.backend == "native":
        return f"built-in {spec.builtin} (native engine)"
    path = spec.path if spec.path is not None else builtin_fmu_path(spec.builtin)
    return f"FMU {Path(path).name}, sha256 {hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]}"


def fingerprint(scenario: Scenario) -> dict[str, Any]:
    """What a run's results depend on beyond its state: the code, the packages, the units and the
    scenario, as JSON values (compared on resume by :func:`fingerprint_differences`).

    Keys: ``gearcosim`` (version), ``code`` (:func:`code_digest`), ``python``, ``packages``
    (versions of :data:`gearcosim.run.provenance.PACKAGES`), ``units`` (:func:`_unit_code` per
    unit), ``backend``, ``scenario`` (digest of the scenario text and the overrides),
    ``input_tables`` (digest of each table's values), ``surrogates`` (each damper unit's trained
    surrogate file's SHA-256, when a unit names one). The git revision is not part of it: a commit
    that changes no source (documents, tests) does not change a result.
    """
    from gearcosim.run.provenance import environment

    env = environment()
    versions = dict(env["versions"])
    tables = {
        u: _digest(
            [("table", json.dumps([t.names, t.time, t.columns, t.interpolation], default=str).encode())]
        )
        for u, t in scenario.input_tables().items()
    }
    surrogates = {u: spec.surrogate.sha256 for u, spec in scenario.units.items() if spec.surrogate}
    return {
        "gearcosim": versions.pop("gearcosim", None),
        "code": code_digest(),
        "python": sys.version.split()[0],
        "packages": versions,
        "units": {u: _unit_code(scenario, u) for u in scenario.units},
        "backend": scenario.backend,
        "scenario": _digest(
            [("text", scenario.text.encode()), ("overrides", json.dumps(list(scenario.overrides)).encode())]
        ),
        "input_tables": tables,
        **({"surrogates": surrogates} if surrogates else {}),  # absent without: older fingerprints fit
    }


def fingerprint_differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """What differs between two :func:`fingerprint` values, one ``key: old -> new`` each (nested
    keys dotted: ``packages.numpy: 2.2.6 -> 2.3.0``)."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += [f"{key}.{d}" for d in fingerprint_differences(a, b)]
        elif a != b:
            out.append(f"{key}: {a} -> {b}")
    return out


# ---------------------------------------------------------------------------------------------------
# the resume file
# ---------------------------------------------------------------------------------------------------
def resume_state_writer(
    arrays: Mapping[str, np.ndarray], backend: str, steps: int, t: float, fp: Mapping[str, Any]
) -> Callable[[Path], None]:
    """A writer of the resume file (``write(path)``, for :func:`gearcosim.files.write_atomic_group`).

    Parameters
    ----------
    arrays : mapping
        The backend's state (:meth:`gearcosim.run.backends.Backend.get_run_state`).
    backend : str
    steps : int
        Steps done at the checkpoint.
    t : float
        Time reached (s).
    fp : mapping
        The run's :func:`fingerprint`.
    """
    header = json.dumps({"format": FORMAT, "backend": backend, "steps": steps, "t": t, "fingerprint": fp})
    if "header" in arrays:
        raise ValueError("a backend's state may not use the name 'header'")

    def write(path: Path) -> None:
        # Any: numpy's stubs check every ** keyword against savez's own allow_pickle (a bool) too
        named: dict[str, Any] = {"header": np.array(header), **arrays}
        with open(path, "wb") as fh:  # a file object: np.savez would append ".npz" to a name
            np.savez(fh, **named)

    return write


def read_resume_state(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The header and the arrays of a resume file.

    Raises
    ------
    ResumeError
        The file is missing, cut short or damaged (a CRC that does not match, an array that cannot
        be read), or not a resume file of this format; the message names the file.
    """
    if not path.is_file():
        raise ResumeError(
            f"{path.parent} has no checkpoint to resume from (no {path.name}: the run was killed before "
            "its first checkpoint, or it is not resumable); run it again with --overwrite",
            taken=True,
        )
    try:
        with zipfile.ZipFile(path) as z:  # numpy reads an array without reaching its CRC: check them all
            bad = z.testzip()
        if bad is not None:
            raise ValueError(f"its entry {bad} is damaged (CRC mismatch)")
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}  # every array read: its CRC checked
        header = json.loads(str(arrays.pop("header")))
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise ValueError(
                f"format {header.get('format') if isinstance(header, dict) else '?'}, not {FORMAT}"
            )
        for key in ("backend", "steps", "t", "fingerprint"):
            if key not in header:
                raise ValueError(f"its header has no {key!r}")
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ResumeError(
            f"{path}: damaged resume file ({type(exc).__name__}: {exc}); the run cannot be resumed from "
            "it: run it again with --overwrite",
            taken=True,
        ) from None
    return header, arrays


def scenario_of_run(manifest: Mapping[str, Any], folder: Path) -> Scenario:
    """The scenario of a run, from its manifest: the text and overrides it kept, the backend it ran
    on, validated again (relative FMU and table paths against the scenario file's folder).

    Raises
    ------
    ResumeError
        The manifest does not say, or the scenario is refused now (e.g. an FMU file it names is
        gone), with the reason.
    """
    from gearcosim.scenario import ScenarioError
    from gearcosim.scenario.load import scenario_from_text

    sc = manifest.get("scenario") or {}
    res = manifest.get("resume") or {}
    path = res.get("scenario_file") or sc.get("file")
    if not isinstance(sc.get("text"), str) or not path:
        raise ResumeError(f"{folder}/manifest.json has no scenario text to resume from", taken=True)
    try:
        return scenario_from_text(Path(path), sc["text"], sc.get("overrides") or [], sc.get("backend"))
    except ScenarioError as exc:
        reasons = "; ".join(f"{k}: {r}" if k else r for k, r in exc.issues)
        raise ResumeError(
            f"the scenario of the run in {folder} (kept in its manifest; file {path}) is refused now: "
            f"{reasons}",
            taken=True,
        ) from None


# ---------------------------------------------------------------------------------------------------
# the folder
# ---------------------------------------------------------------------------------------------------
def claim_resume_folder(out: str | Path) -> tuple[Any, dict[str, Any]]:
    """Lock the run folder ``out`` and find the killed run to resume in ``OUT.partial``, or the
    interrupted one in ``OUT`` (moved back to ``OUT.partial`` to run on there).

    The temporary files the killed process left half-written there (``.NAME.*.tmp``,
    :func:`gearcosim.files.write_atomic`) are removed.

    Returns
    -------
    (RunTarget, dict)
        The claimed folder (holding its lock: call ``release``) and the killed run's manifest.

    Raises
    ------
    RunFolderError
        The folder is in use by another process (a run still going on), or its lock file is not one
        gearcosim made.
    ResumeError
        Nothing to resume there: no run at all, a folder that is not a run, a run that ended
        (complete, failed, or interrupted without its state), ``OUT.partial`` not a folder.
    """
    import os

    from gearcosim.run.outdir import FolderLock, RunTarget, lock_path

    shown = Path(out)
    final = Path(os.path.abspath(shown))
    if final.is_symlink():
        raise ResumeError(f"run folder {shown} is a symbolic link: give the folder it points to", taken=True)
    partial = final.with_name(final.name + ".partial")
    if not final.parent.is_dir():
        raise ResumeError(
            f"no run to resume at {shown}: its folder {final.parent} does not exist", taken=True
        )
    lock = FolderLock(lock_path(final), f"run folder {shown}").acquire()
    try:
        if partial.is_symlink() or (partial.exists() and not partial.is_dir()):
            raise ResumeError(
                f"{partial} is not the temporary folder of a run (a symbolic link or not a folder): it is "
                "not followed or resumed; remove it yourself, or choose another --out",
                taken=True,
            )
        m = _take_up_interrupted(shown, final, partial) if not partial.exists() else _killed(shown, partial)
        return RunTarget(final, lock), m
    except BaseException:
        lock.release()
        raise


def _take_up_interrupted(shown: Path, final: Path, partial: Path) -> dict[str, Any]:
    """The manifest of the interrupted run in ``final`` (``OUT``, shown to the user as ``shown``),
    moved to ``partial`` (``OUT.partial``, absent) to run on there; :class:`ResumeError` when there
    is none to resume."""
    import os

    from gearcosim.run.outdir import read_run_manifest

    m = read_run_manifest(final) if final.is_dir() else None
    if m is not None and interrupted_resumable(m, final):
        # stopped by a signal at a step, its state stored there: it runs on in OUT.partial
        # again and is moved into place when it ends, as any run
        try:
            os.rename(final, partial)
        except OSError as exc:
            raise ResumeError(
                f"cannot take up the interrupted run in {shown}: cannot move it to {partial.name} "
                f"({exc.strerror or exc})",
                taken=True,
            ) from None
        return m
    if m is not None:
        raise ResumeError(
            f"run folder {shown} holds a run that ended (status {m.get('status')}): there is nothing "
            "to resume (only a run killed before it ended, left in OUT.partial, or one interrupted "
            "with its state stored, resumes); give --overwrite to run it again",
            taken=True,
        )
    if final.exists():
        raise ResumeError(
            f"{shown} is not a run folder (no gearcosim manifest.json) and there is no "
            f"{partial.name}: nothing to resume",
            taken=True,
        )
    raise ResumeError(f"no run to resume at {shown}: neither it nor {partial} exists", taken=True)


def _killed(shown: Path, partial: Path) -> dict[str, Any]:
    """The manifest of the killed run in the folder ``partial`` (``OUT.partial`` of ``shown``), its
    half-written temporary files removed; :class:`ResumeError` when it holds none to resume."""
    from gearcosim.run.outdir import read_run_manifest

    m = read_run_manifest(partial)
    if m is None:
        raise ResumeError(
            f"{partial} holds no run (no readable gearcosim manifest.json): it cannot be resumed; "
            "look at it, then delete it, or give --overwrite to discard it",
            taken=True,
        )
    if m.get("status") != "running":
        raise ResumeError(
            f"{partial} holds a run that ended (status {m.get('status')}) but was not moved into place: "
            f"there is nothing to resume; move it to {shown} yourself, or give --overwrite",
            taken=True,
        )
    for tmp in partial.glob(".*.tmp"):  # the killed process's half-written files (write_atomic)
        if tmp.is_file() and not tmp.is_symlink():
            tmp.unlink()
    return m
